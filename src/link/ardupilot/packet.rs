//! ArduPilot's servo packets: parsing and encoding (module documentation of [`super`],
//! "Servo packets"), and what a packet's frame count means for the lockstep
//! ([`FrameTracker`], "Lockstep").
//!
//! May use: only the packet constants of [`super`].

use super::{HEADER_LEN, MAGIC_16, MAGIC_32, MAX_SERVOS, PACKET_16_LEN, PACKET_32_LEN};

/// One servo packet from ArduPilot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ServoPacket {
    /// ArduPilot's physics rate, Hz (> 0).
    pub frame_rate_hz: u16,
    pub frame_count: u32,
    /// 16 or 32.
    pub servos: usize,
    /// PWM values, us; entries from `servos` on are 0.
    pub pwm: [u16; MAX_SERVOS],
}

/// Why a datagram is not a servo packet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PacketError {
    /// Shorter than the 2-byte magic.
    Short { len: usize },
    /// Neither 18458 nor 29569.
    WrongMagic { magic: u16 },
    /// A known magic with the wrong length for it.
    WrongLength { magic: u16, len: usize },
    /// `frame_rate` 0: no step size.
    ZeroFrameRate,
}

impl std::fmt::Display for PacketError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PacketError::Short { len } => write!(f, "{len}-byte datagram, no magic"),
            PacketError::WrongMagic { magic } => {
                write!(f, "magic {magic}, expected {MAGIC_16} or {MAGIC_32}")
            }
            PacketError::WrongLength { magic, len } => {
                let want = if *magic == MAGIC_32 {
                    PACKET_32_LEN
                } else {
                    PACKET_16_LEN
                };
                write!(f, "magic {magic} with {len} bytes, expected {want}")
            }
            PacketError::ZeroFrameRate => write!(f, "frame_rate 0"),
        }
    }
}

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}

/// Parse one datagram (module documentation, "Servo packets"). Never panics.
pub fn parse_servo_packet(bytes: &[u8]) -> Result<ServoPacket, PacketError> {
    if bytes.len() < 2 {
        return Err(PacketError::Short { len: bytes.len() });
    }
    let magic = u16_at(bytes, 0);
    let servos = match magic {
        MAGIC_16 => 16,
        MAGIC_32 => 32,
        _ => return Err(PacketError::WrongMagic { magic }),
    };
    if bytes.len() != HEADER_LEN + 2 * servos {
        return Err(PacketError::WrongLength {
            magic,
            len: bytes.len(),
        });
    }
    let frame_rate_hz = u16_at(bytes, 2);
    if frame_rate_hz == 0 {
        return Err(PacketError::ZeroFrameRate);
    }
    let frame_count = u32::from_le_bytes([bytes[4], bytes[5], bytes[6], bytes[7]]);
    let mut pwm = [0u16; MAX_SERVOS];
    for (k, slot) in pwm.iter_mut().take(servos).enumerate() {
        *slot = u16_at(bytes, HEADER_LEN + 2 * k);
    }
    Ok(ServoPacket {
        frame_rate_hz,
        frame_count,
        servos,
        pwm,
    })
}

impl ServoPacket {
    /// A packet as ArduPilot would send it: 16 outputs when `pwm` has at most 16 values
    /// (missing ones 0), else 32 (values beyond 32 are dropped).
    pub fn new(frame_rate_hz: u16, frame_count: u32, pwm: &[u16]) -> ServoPacket {
        let servos = if pwm.len() <= 16 { 16 } else { 32 };
        let mut p = [0u16; MAX_SERVOS];
        for (slot, v) in p.iter_mut().zip(pwm.iter().take(servos)) {
            *slot = *v;
        }
        ServoPacket {
            frame_rate_hz,
            frame_count,
            servos,
            pwm: p,
        }
    }

    /// The PWM values the packet carried.
    pub fn pwm(&self) -> &[u16] {
        &self.pwm[..self.servos.min(MAX_SERVOS)]
    }

    /// The packet's bytes (for stand-ins and tests).
    pub fn encode(&self, out: &mut Vec<u8>) {
        let magic = if self.servos > 16 { MAGIC_32 } else { MAGIC_16 };
        out.extend_from_slice(&magic.to_le_bytes());
        out.extend_from_slice(&self.frame_rate_hz.to_le_bytes());
        out.extend_from_slice(&self.frame_count.to_le_bytes());
        let n = if self.servos > 16 { 32 } else { 16 };
        for v in &self.pwm[..n] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
}

/// What a packet's `frame_count` means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    /// The first frame since the plant started.
    First,
    /// One (or, after a gap, several) above the last: step once.
    Next { missed: u32 },
    /// The same as the last: answer again, no step.
    Repeat,
    /// Below the last: ArduPilot restarted; back to home, then step.
    Restart,
}

/// Follows ArduPilot's frame counter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameTracker {
    last: Option<u32>,
}

impl FrameTracker {
    /// Classify `frame_count` and remember it.
    pub fn classify(&mut self, frame_count: u32) -> FrameKind {
        let kind = match self.last {
            None => FrameKind::First,
            Some(last) if frame_count == last => FrameKind::Repeat,
            Some(last) if frame_count < last => FrameKind::Restart,
            Some(last) => FrameKind::Next {
                missed: frame_count - last - 1,
            },
        };
        self.last = Some(frame_count);
        kind
    }

    /// The last frame count seen.
    pub fn last(&self) -> Option<u32> {
        self.last
    }
}
