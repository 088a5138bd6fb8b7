//! MAVLink framing at the socket edge: finding frames in untrusted bytes, checking them,
//! decoding them with the `mavlink` crate's generated common dialect, and counting
//! everything that is wrong. Encoding is MAVLink 2 only (the extension fields
//! `HIL_SENSOR.id` and `HIL_GPS.id` exist only there).
//!
//! May use: nothing else in the crate.
//!
//! Frame layout (mavlink.io "Serialization", packet formats):
//!
//! ```text
//! v2: 0xFD len incompat compat seq sysid compid msgid[3] payload[len] crc[2] (signature[13])
//! v1: 0xFE len seq sysid compid msgid payload[len] crc[2]
//! ```
//!
//! The CRC is CRC-16/MCRF4XX over everything after the start byte, then the message's
//! CRC_EXTRA byte ([`mavlink::calculate_crc`]; here by sliced tables, [`crc16`]).
//!
//! [`parse`] is the single decoding boundary: a pure function of a byte slice that never
//! panics (the fuzz target `fuzz/fuzz_targets/decode.rs` drives it). It looks at the start
//! of the slice and says what is there:
//!
//! * garbage before the next start byte: skipped and counted ([`CodecCounters::garbage_bytes`]);
//! * a frame whose CRC fails: only its start byte is skipped, so that a real frame hidden
//!   inside it is still found (resynchronisation) ([`CodecCounters::crc_errors`]);
//! * a frame with an id the common dialect does not know: its CRC cannot be checked without
//!   the CRC_EXTRA, so it cannot be told from noise; its start byte is skipped
//!   ([`CodecCounters::unknown_ids`]);
//! * a v2 frame with incompatibility flags other than "signed": skipped as the spec says
//!   ([`CodecCounters::unsupported_flags`]);
//! * a good CRC but a payload longer than the message can have, for the messages the plant
//!   consumes ([`CodecCounters::bad_lengths`]), or a payload the crate rejects (an enum value
//!   it does not know, e.g. a COMMAND_LONG with an unknown command) ([`CodecCounters::bad_payloads`]);
//! * a frame that is not complete yet: [`Parsed::NeedMore`] (on a stream, wait; at the end
//!   of a datagram, [`CodecCounters::truncated`]).
//!
//! v2 payloads with trailing zero bytes cut off are zero-filled by the crate's decoder, as
//! the spec requires. Signatures are skipped here, not verified (PX4's simulator link does
//! not sign); the ground-station link checks them on the whole frame
//! ([`decode_datagram_frames`]) in `super::signing`. Sender system and component ids are
//! not checked (PX4 does not check them either).

use mavlink::dialects::common::{
    COMMAND_ACK_DATA, COMMAND_INT_DATA, COMMAND_LONG_DATA, HEARTBEAT_DATA,
    HIL_ACTUATOR_CONTROLS_DATA, MANUAL_CONTROL_DATA, MavMessage, MavResult,
};
use mavlink::{MavHeader, MavlinkVersion, Message, MessageData};

/// The COMMAND_ACK answering command `c` from the sender of `header` with `result`.
pub fn command_ack(header: &MavHeader, c: &COMMAND_LONG_DATA, result: MavResult) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command: c.command,
        result,
        progress: 0,
        result_param2: 0,
        target_system: header.system_id.min(255) as u8,
        target_component: header.component_id,
    })
}

/// MAVLink 2 start byte.
pub const STX_V2: u8 = 0xFD;
/// MAVLink 1 start byte.
pub const STX_V1: u8 = 0xFE;
/// v2 header length after the start byte.
const V2_HEADER: usize = 9;
/// v1 header length after the start byte.
const V1_HEADER: usize = 5;
/// v2 signature length.
const SIGNATURE: usize = 13;
/// v2 incompatibility flag: the frame is signed.
pub const IFLAG_SIGNED: u8 = 0x01;
/// The longest frame: v2, 255 payload bytes, signed.
pub const MAX_FRAME_LEN: usize = 1 + V2_HEADER + 255 + 2 + SIGNATURE;

/// CRC-16/MCRF4XX (MAVLink's X.25 checksum: the reflected polynomial 0x1021, i.e. 0x8408,
/// initial value 0xFFFF, no final XOR; mavlink.io "Serialization", checksum) of `data` then
/// `extra` (the message's CRC_EXTRA): what [`mavlink::calculate_crc`] gives.
///
/// Four bytes per step by table slicing (Kounavis & Berry 2005, "A systematic approach to
/// building high performance software-based CRC generators", as zlib's crc32 does it): the
/// one-byte step is `crc = (crc >> 8) ^ T0[(crc ^ b) & 0xFF]`, and `Tk` is `T0` followed by
/// k zero bytes, so that after the first two bytes are folded into the 16-bit register its
/// low byte passes four steps (`T3`), its high byte three (`T2`), and the other two bytes
/// two and one (`T1`, `T0`). The rest, and `extra`, one byte at a time. The one-byte chain
/// is a dependency per byte; this is one per four.
pub fn crc16(data: &[u8], extra: u8) -> u16 {
    let [t0, t1, t2, t3] = &CRC16_TABLES;
    let step = |crc: u16, b: u8| (crc >> 8) ^ t0[((crc ^ b as u16) & 0xFF) as usize];
    let mut chunks = data.chunks_exact(4);
    let mut crc = 0xFFFFu16;
    for c in &mut chunks {
        let x = crc ^ u16::from_le_bytes([c[0], c[1]]);
        crc =
            t3[(x & 0xFF) as usize] ^ t2[(x >> 8) as usize] ^ t1[c[2] as usize] ^ t0[c[3] as usize];
    }
    let crc = chunks.remainder().iter().fold(crc, |crc, &b| step(crc, b));
    step(crc, extra)
}

/// `CRC16_TABLES[0]`: the CRC-16/MCRF4XX of each byte value from a zero register, bit by
/// bit with the reflected polynomial 0x8408; `[k]`: `[k - 1]` advanced by one zero byte.
const CRC16_TABLES: [[u16; 256]; 4] = {
    let mut t = [[0u16; 256]; 4];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u16;
        let mut bit = 0;
        while bit < 8 {
            c = if c & 1 != 0 {
                (c >> 1) ^ 0x8408
            } else {
                c >> 1
            };
            bit += 1;
        }
        t[0][i] = c;
        i += 1;
    }
    let mut k = 1;
    while k < 4 {
        let mut i = 0;
        while i < 256 {
            let prev = t[k - 1][i];
            t[k][i] = (prev >> 8) ^ t[0][(prev & 0xFF) as usize];
            i += 1;
        }
        k += 1;
    }
    t
};

/// Counts of what the decoder met. All counters only grow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CodecCounters {
    /// Datagrams decoded (UDP; 0 on a stream).
    pub datagrams: u64,
    /// Frames decoded into a message.
    pub frames: u64,
    /// Bytes skipped outside any frame (noise before a start byte).
    pub garbage_bytes: u64,
    /// Frames whose checksum did not match.
    pub crc_errors: u64,
    /// Frames with a message id the common dialect does not define.
    pub unknown_ids: u64,
    /// Frames with a good checksum and a payload longer than the message allows.
    pub bad_lengths: u64,
    /// Frames with a good checksum whose payload the dialect rejects (unknown enum value).
    pub bad_payloads: u64,
    /// v2 frames with incompatibility flags the plant does not support.
    pub unsupported_flags: u64,
    /// Frames cut off by the end of a datagram.
    pub truncated: u64,
}

impl CodecCounters {
    /// Everything that was not a good frame (the "drops" of the status line).
    pub fn errors(&self) -> u64 {
        self.crc_errors
            + self.unknown_ids
            + self.bad_lengths
            + self.bad_payloads
            + self.unsupported_flags
            + self.truncated
    }

    /// Field-wise sum (totals over several decoders or sessions).
    pub fn add(&mut self, o: &CodecCounters) {
        self.datagrams += o.datagrams;
        self.frames += o.frames;
        self.garbage_bytes += o.garbage_bytes;
        self.crc_errors += o.crc_errors;
        self.unknown_ids += o.unknown_ids;
        self.bad_lengths += o.bad_lengths;
        self.bad_payloads += o.bad_payloads;
        self.unsupported_flags += o.unsupported_flags;
        self.truncated += o.truncated;
    }
}

/// What is wrong with the bytes at the start of the input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// Bytes before the next start byte.
    Garbage,
    CrcMismatch,
    UnknownId(u32),
    /// Payload longer than the message's encoded length.
    BadLength {
        id: u32,
        len: usize,
    },
    /// The dialect rejected the payload (e.g. an enum value it does not know).
    BadPayload(u32),
    UnsupportedFlags(u8),
}

/// The result of looking at the start of a byte slice.
///
/// The decoded message is held inline, not boxed: moving it costs less than an allocation
/// per received frame, and the lockstep decodes one frame per step.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum Parsed {
    /// A good frame of `len` bytes.
    Frame {
        header: MavHeader,
        version: MavlinkVersion,
        message: MavMessage,
        len: usize,
    },
    /// Something to skip: `skip` bytes (at least 1).
    Skip { error: FrameError, skip: usize },
    /// The input ends inside a frame (or is empty): more bytes are needed.
    NeedMore,
}

/// Look at the start of `buf` (see the module documentation). Never panics, allocates
/// nothing.
pub fn parse(buf: &[u8]) -> Parsed {
    let Some(first) = buf.first() else {
        return Parsed::NeedMore;
    };
    if *first != STX_V2 && *first != STX_V1 {
        let skip = buf
            .iter()
            .position(|b| *b == STX_V2 || *b == STX_V1)
            .unwrap_or(buf.len());
        return Parsed::Skip {
            error: FrameError::Garbage,
            skip,
        };
    }
    let v2 = *first == STX_V2;
    let header_len = if v2 { V2_HEADER } else { V1_HEADER };
    if buf.len() < 1 + header_len {
        return Parsed::NeedMore;
    }
    let payload_len = buf[1] as usize;
    let (incompat, signed) = if v2 {
        let f = buf[2];
        (f, f & IFLAG_SIGNED != 0)
    } else {
        (0, false)
    };
    if incompat & !IFLAG_SIGNED != 0 {
        return Parsed::Skip {
            error: FrameError::UnsupportedFlags(incompat),
            skip: 1,
        };
    }
    let crc_end = 1 + header_len + payload_len + 2;
    let total = crc_end + if signed { SIGNATURE } else { 0 };
    if buf.len() < total {
        return Parsed::NeedMore;
    }
    let (seq, sysid, compid, msgid) = if v2 {
        (
            buf[4],
            buf[5],
            buf[6],
            u32::from_le_bytes([buf[7], buf[8], buf[9], 0]),
        )
    } else {
        (buf[2], buf[3], buf[4], buf[5] as u32)
    };
    let payload = &buf[1 + header_len..1 + header_len + payload_len];
    let crc_got = u16::from_le_bytes([buf[crc_end - 2], buf[crc_end - 1]]);
    let extra = MavMessage::extra_crc(msgid);
    let crc_want = crc16(&buf[1..crc_end - 2], extra);
    if crc_got != crc_want {
        // An id unknown to the dialect has no CRC_EXTRA (the crate answers 0), so a real
        // frame of another dialect and a false start byte in noise look the same. Only the
        // start byte is skipped: skipping the whole claimed length could swallow good
        // frames behind a false start (the body of a real unknown frame is then rescanned
        // and may add CRC errors; it never hides a good frame).
        if MavMessage::default_message_from_id(msgid).is_none() {
            return Parsed::Skip {
                error: FrameError::UnknownId(msgid),
                skip: 1,
            };
        }
        return Parsed::Skip {
            error: FrameError::CrcMismatch,
            skip: 1,
        };
    }
    if let Some(max) = encoded_len(msgid)
        && payload_len > max
    {
        return Parsed::Skip {
            error: FrameError::BadLength {
                id: msgid,
                len: payload_len,
            },
            skip: total,
        };
    }
    let version = if v2 {
        MavlinkVersion::V2
    } else {
        MavlinkVersion::V1
    };
    match MavMessage::parse(version, msgid, payload) {
        Ok(message) => Parsed::Frame {
            header: MavHeader {
                system_id: sysid as u32,
                component_id: compid,
                sequence: seq,
            },
            version,
            message,
            len: total,
        },
        Err(mavlink::error::ParserError::UnknownMessage { id }) => Parsed::Skip {
            error: FrameError::UnknownId(id),
            skip: total,
        },
        Err(_) => Parsed::Skip {
            error: FrameError::BadPayload(msgid),
            skip: total,
        },
    }
}

/// Encoded payload length (with extensions) of the messages the plant consumes, for the
/// length check; None for the others (the crate reads what it needs and ignores the rest).
fn encoded_len(msgid: u32) -> Option<usize> {
    Some(match msgid {
        HIL_ACTUATOR_CONTROLS_DATA::ID => HIL_ACTUATOR_CONTROLS_DATA::ENCODED_LEN,
        COMMAND_LONG_DATA::ID => COMMAND_LONG_DATA::ENCODED_LEN,
        COMMAND_INT_DATA::ID => COMMAND_INT_DATA::ENCODED_LEN,
        HEARTBEAT_DATA::ID => HEARTBEAT_DATA::ENCODED_LEN,
        MANUAL_CONTROL_DATA::ID => MANUAL_CONTROL_DATA::ENCODED_LEN,
        _ => return None,
    })
}

fn count(c: &mut CodecCounters, error: FrameError, skip: usize) {
    match error {
        FrameError::Garbage => c.garbage_bytes += skip as u64,
        FrameError::CrcMismatch => c.crc_errors += 1,
        FrameError::UnknownId(_) => c.unknown_ids += 1,
        FrameError::BadLength { .. } => c.bad_lengths += 1,
        FrameError::BadPayload(_) => c.bad_payloads += 1,
        FrameError::UnsupportedFlags(_) => c.unsupported_flags += 1,
    }
    if error != FrameError::Garbage {
        tracing::debug!(?error, "dropped a MAVLink frame");
    }
}

/// Decode every frame of one datagram; a frame cut off at its end counts as truncated.
/// Frames do not continue across datagrams (each UDP datagram stands alone).
#[inline]
pub fn decode_datagram(
    data: &[u8],
    counters: &mut CodecCounters,
    mut on_message: impl FnMut(MavHeader, MavMessage),
) {
    decode_datagram_frames(data, counters, |h, m, _| on_message(h, m));
}

/// [`decode_datagram`], handing over each message's whole frame too (start byte to
/// signature), for the signature check of the ground-station link.
pub fn decode_datagram_frames(
    data: &[u8],
    counters: &mut CodecCounters,
    mut on_message: impl FnMut(MavHeader, MavMessage, &[u8]),
) {
    counters.datagrams += 1;
    let mut at = 0;
    while at < data.len() {
        match parse(&data[at..]) {
            Parsed::Frame {
                header,
                message,
                len,
                ..
            } => {
                counters.frames += 1;
                on_message(header, message, &data[at..at + len]);
                at += len;
            }
            Parsed::Skip { error, skip } => {
                count(counters, error, skip);
                at += skip.max(1);
            }
            Parsed::NeedMore => {
                counters.truncated += 1;
                break;
            }
        }
    }
}

/// A decoder for a byte stream (TCP): bytes arrive in arbitrary pieces, frames may span
/// pieces. The buffer never holds more than one read plus one partial frame.
#[derive(Clone, Debug, Default)]
pub struct StreamDecoder {
    buf: Vec<u8>,
    start: usize,
    pub counters: CodecCounters,
}

impl StreamDecoder {
    pub fn new() -> Self {
        StreamDecoder {
            buf: Vec::with_capacity(8192),
            start: 0,
            counters: CodecCounters::default(),
        }
    }

    /// Append received bytes and hand every complete frame to `on_message`.
    pub fn push(&mut self, data: &[u8], mut on_message: impl FnMut(MavHeader, MavMessage)) {
        if self.start > 0 {
            self.buf.drain(..self.start);
            self.start = 0;
        }
        self.buf.extend_from_slice(data);
        loop {
            match parse(&self.buf[self.start..]) {
                Parsed::Frame {
                    header,
                    message,
                    len,
                    ..
                } => {
                    self.counters.frames += 1;
                    self.start += len;
                    on_message(header, message);
                }
                Parsed::Skip { error, skip } => {
                    count(&mut self.counters, error, skip);
                    self.start += skip.max(1);
                }
                Parsed::NeedMore => break,
            }
        }
    }

    /// Bytes held back as the start of an incomplete frame.
    pub fn pending(&self) -> usize {
        self.buf.len() - self.start
    }

    /// Forget buffered bytes (a new connection).
    pub fn clear(&mut self) {
        self.buf.clear();
        self.start = 0;
    }
}

/// MAVLink 2 encoder of one link: our system/component id and the sequence counter.
#[derive(Clone, Debug)]
pub struct Encoder {
    pub system_id: u8,
    pub component_id: u8,
    sequence: u8,
}

impl Encoder {
    pub fn new(system_id: u8, component_id: u8) -> Self {
        Encoder {
            system_id,
            component_id,
            sequence: 0,
        }
    }

    /// Append the v2 frame of `message` to `out`; returns its length. The frame is the
    /// crate's (`MAVLinkV2MessageRaw::serialize_message`): no flags, the payload as the
    /// dialect serialises it for v2 (trailing zeros trimmed), the [`crc16`].
    #[inline]
    pub fn encode(&mut self, message: &MavMessage, out: &mut Vec<u8>) -> usize {
        self.encode_with_flags(message, 0, out)
    }

    /// [`Encoder::encode`] with the incompatibility flags `incompat` in the header (and so
    /// in the CRC): [`IFLAG_SIGNED`] for a frame whose signature block follows.
    #[inline(always)]
    pub fn encode_with_flags(
        &mut self,
        message: &MavMessage,
        incompat: u8,
        out: &mut Vec<u8>,
    ) -> usize {
        let start = out.len();
        let id = message.message_id().to_le_bytes();
        out.extend_from_slice(&[
            STX_V2,
            0, // payload length, below
            incompat,
            0, // compatibility flags
            self.sequence,
            self.system_id,
            self.component_id,
            id[0],
            id[1],
            id[2],
        ]);
        self.sequence = self.sequence.wrapping_add(1);
        let payload_at = out.len();
        out.resize(payload_at + 255, 0);
        let len = message.ser(MavlinkVersion::V2, &mut out[payload_at..]);
        out.truncate(payload_at + len);
        out[start + 1] = len as u8;
        let crc = crc16(
            &out[start + 1..],
            MavMessage::extra_crc(message.message_id()),
        );
        out.extend_from_slice(&crc.to_le_bytes());
        out.len() - start
    }
}

/// One v2 frame of `message` with the given header fields (tests, tools, the fuzz corpus).
pub fn encode_v2(system_id: u8, component_id: u8, sequence: u8, message: &MavMessage) -> Vec<u8> {
    let mut e = Encoder {
        system_id,
        component_id,
        sequence,
    };
    let mut out = Vec::with_capacity(MAX_FRAME_LEN);
    e.encode(message, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{HIL_SENSOR_DATA, HilSensorUpdatedFlags};

    fn sensor() -> MavMessage {
        MavMessage::HIL_SENSOR(HIL_SENSOR_DATA {
            time_usec: 4000,
            zacc: -9.80665,
            abs_pressure: 955.0,
            fields_updated: HilSensorUpdatedFlags::from_bits_retain(0x1FFF),
            ..HIL_SENSOR_DATA::DEFAULT
        })
    }

    #[test]
    fn an_encoded_frame_decodes_to_the_same_message() {
        let bytes = encode_v2(1, 200, 7, &sensor());
        // HIL_SENSOR: 64 B payload + 1 B extension; MAVLink 2 trims the trailing zeros
        // (id = 0 and the two high bytes of fields_updated = 0x1FFF): 10 + 62 + 2 bytes.
        assert_eq!(bytes.len(), 74);
        match parse(&bytes) {
            Parsed::Frame {
                header,
                message,
                len,
                version,
            } => {
                assert_eq!(len, bytes.len());
                assert_eq!(version, MavlinkVersion::V2);
                assert_eq!(
                    (header.system_id, header.component_id, header.sequence),
                    (1, 200, 7)
                );
                assert_eq!(message, sensor());
            }
            other => panic!("expected a frame, got {other:?}"),
        }
    }

    /// Frames of every kind the plant sends, and then some: the crate's serialiser gives the
    /// same bytes (header, trimmed payload, CRC).
    #[test]
    fn frames_are_the_crates_byte_for_byte() {
        use mavlink::MAVLinkV2MessageRaw;
        use mavlink::dialects::common::{HEARTBEAT_DATA, HIL_GPS_DATA, MavAutopilot, MavType};
        let messages = [
            sensor(),
            MavMessage::HIL_SENSOR(HIL_SENSOR_DATA::DEFAULT),
            MavMessage::HIL_GPS(HIL_GPS_DATA {
                time_usec: 123_456_789,
                lat: 473_977_420,
                lon: 85_455_940,
                alt: 488_000,
                satellites_visible: 10,
                ..HIL_GPS_DATA::DEFAULT
            }),
            MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                mavtype: MavType::MAV_TYPE_QUADROTOR,
                autopilot: MavAutopilot::MAV_AUTOPILOT_GENERIC,
                ..HEARTBEAT_DATA::DEFAULT
            }),
            MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
                time_usec: 4000,
                controls: [0.5; 16],
                ..HIL_ACTUATOR_CONTROLS_DATA::DEFAULT
            }),
        ];
        let mut e = Encoder::new(1, 200);
        for (k, m) in messages.iter().enumerate() {
            let mut out = vec![0xAA]; // appended after what is there
            let len = e.encode(m, &mut out);
            let mut raw = MAVLinkV2MessageRaw::new();
            raw.serialize_message(
                MavHeader {
                    system_id: 1,
                    component_id: 200,
                    sequence: k as u8,
                },
                m,
            );
            assert_eq!(&out[1..], raw.raw_bytes(), "{m:?}");
            assert_eq!(len, out.len() - 1);
        }
    }

    /// The table-driven CRC is the crate's on every length and content (a fixed
    /// pseudo-random stream; lengths 0..300, every CRC_EXTRA value in turn).
    #[test]
    fn crc16_is_mavlinks() {
        let mut x = 0x2545_F491_4F6C_DD1Du64;
        let bytes: Vec<u8> = (0..300)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x as u8
            })
            .collect();
        for n in 0..bytes.len() {
            let extra = n as u8;
            assert_eq!(
                crc16(&bytes[..n], extra),
                mavlink::calculate_crc(&bytes[..n], extra),
                "{n} bytes"
            );
        }
    }

    #[test]
    fn a_flipped_payload_bit_is_a_crc_error_and_skips_one_byte() {
        let mut bytes = encode_v2(1, 1, 0, &sensor());
        bytes[20] ^= 0x10;
        assert!(matches!(
            parse(&bytes),
            Parsed::Skip {
                error: FrameError::CrcMismatch,
                skip: 1
            }
        ));
    }

    #[test]
    fn a_frame_after_garbage_and_a_broken_frame_is_still_found() {
        let good = encode_v2(1, 1, 0, &sensor());
        let mut broken = good.clone();
        broken[15] ^= 0xFF;
        let mut stream = vec![0x00, 0x13, 0x37];
        stream.extend_from_slice(&broken[..40]); // a cut-off frame, then a good one
        stream.extend_from_slice(&good);
        let mut c = CodecCounters::default();
        let mut got = Vec::new();
        decode_datagram(&stream, &mut c, |_, m| got.push(m));
        assert_eq!(got, vec![sensor()]);
        assert_eq!(c.frames, 1);
        assert!(c.crc_errors >= 1, "{c:?}");
        assert!(c.garbage_bytes >= 3, "{c:?}");
    }

    #[test]
    fn a_stream_split_into_single_bytes_decodes_every_frame() {
        let mut bytes = encode_v2(1, 1, 0, &sensor());
        bytes.extend(encode_v2(1, 1, 1, &sensor()));
        let mut d = StreamDecoder::new();
        let mut n = 0;
        for b in &bytes {
            d.push(std::slice::from_ref(b), |_, _| n += 1);
        }
        assert_eq!(n, 2);
        assert_eq!(d.pending(), 0);
        assert_eq!(d.counters.errors(), 0);
    }

    #[test]
    fn a_datagram_ending_inside_a_frame_counts_as_truncated() {
        let bytes = encode_v2(1, 1, 0, &sensor());
        let mut c = CodecCounters::default();
        decode_datagram(&bytes[..30], &mut c, |_, _| panic!("no frame"));
        assert_eq!(c.truncated, 1);
    }

    #[test]
    fn an_unknown_message_id_is_skipped_whole() {
        // id 0x00ABCD is not in common.xml
        let mut f = vec![STX_V2, 3, 0, 0, 0, 1, 1, 0xCD, 0xAB, 0x00, 1, 2, 3];
        let crc = mavlink::calculate_crc(&f[1..], 0);
        f.extend_from_slice(&crc.to_le_bytes());
        assert!(matches!(
            parse(&f),
            Parsed::Skip {
                error: FrameError::UnknownId(0xABCD),
                skip: 15
            }
        ));
    }
}
