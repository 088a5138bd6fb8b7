//! The autopilot's output channels: how many there are, what each may drive, its range, and
//! the one sanitiser every command passes through before the physics sees it.
//!
//! Owns [`CHANNELS`], [`ChannelCommands`], [`ChannelRole`] and its range, the range
//! tolerance, and [`Sanitiser`]. May use: nothing else in the crate; the physics modules
//! (actuators, propulsion, ground, airframe) and the links above them build on it.
//!
//! # Sanitising
//!
//! [`Sanitiser::command`] takes one set of normalised commands. Armed, each channel with a
//! role is read: NaN or infinite values are replaced by the channel's last good value
//! (held; 0 before any), values outside the channel's range are clamped (servos and steering
//! -1..1, motors and brakes 0..1). Both are counted per channel and logged with `tracing::warn!` at most once per
//! channel per second of simulated time. Values within [`RANGE_TOLERANCE`] of the range are
//! clamped without being counted (float rounding of a full-scale command is not a fault).
//! Disarmed, the channel values are not read and the held values are reset to 0. Channels
//! with no role are never read.
//!
//! # Per-step cost
//!
//! Fixed arrays of [`CHANNELS`] entries: [`Sanitiser::command`] allocates nothing.

/// Number of autopilot output channels (MAVLink HIL_ACTUATOR_CONTROLS has 16).
pub const CHANNELS: usize = 16;

/// Normalised channel commands: motors 0..1, servos -1..1.
pub type ChannelCommands = [f64; CHANNELS];

/// Values this close outside a channel's range are clamped silently (float rounding).
pub const RANGE_TOLERANCE: f64 = 1e-6;

/// At most one warning per channel per this much simulated time, s.
const WARNING_INTERVAL_S: f64 = 1.0;

/// The log target of the sanitiser's warnings: that of the actuators, which own the
/// sanitiser, so log filters written for them keep working.
const LOG_TARGET: &str = "sixdof::actuators";

/// What an output channel drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChannelRole {
    /// Nothing: the channel is not read.
    Unused,
    /// One or more motors: range 0..1.
    Motor,
    /// One or more surfaces or steerable wheels: range -1..1.
    Servo,
    /// Wheel brakes: range 0..1.
    Brake,
}

impl ChannelRole {
    /// The channel's range, (low, high): motors and brakes 0..1, servos (and unused
    /// channels) -1..1.
    pub fn range(self) -> (f64, f64) {
        match self {
            ChannelRole::Motor | ChannelRole::Brake => (0.0, 1.0),
            ChannelRole::Unused | ChannelRole::Servo => (-1.0, 1.0),
        }
    }
}

/// The channel sanitiser of one vehicle: each channel's role, its last good value, the
/// arming state and the rejection counters (module documentation).
#[derive(Clone, Debug)]
pub struct Sanitiser {
    role: [ChannelRole; CHANNELS],
    /// Last good (sanitised) value of each channel.
    held: [f64; CHANNELS],
    armed: bool,
    non_finite: [u64; CHANNELS],
    out_of_range: [u64; CHANNELS],
    /// Rejections since the channel's last warning (reported in the next one).
    unreported: [u64; CHANNELS],
    last_warning_s: [f64; CHANNELS],
    warnings: u64,
}

impl Sanitiser {
    /// A sanitiser for channels with these roles: disarmed, nothing held, counters zero.
    pub fn new(role: [ChannelRole; CHANNELS]) -> Sanitiser {
        Sanitiser {
            role,
            held: [0.0; CHANNELS],
            armed: false,
            non_finite: [0; CHANNELS],
            out_of_range: [0; CHANNELS],
            unreported: [0; CHANNELS],
            last_warning_s: [f64::NEG_INFINITY; CHANNELS],
            warnings: 0,
        }
    }

    /// Take one set of channel commands at simulated time `time_s` (for the warning rate)
    /// and sanitise them (module documentation).
    pub fn command(&mut self, channels: &ChannelCommands, armed: bool, time_s: f64) {
        self.armed = armed;
        if !armed {
            self.held = [0.0; CHANNELS];
            return;
        }
        for (ch, &u) in channels.iter().enumerate() {
            let role = self.role[ch];
            if role == ChannelRole::Unused {
                continue;
            }
            let (lo, hi) = role.range();
            if !u.is_finite() {
                self.non_finite[ch] += 1;
                self.reject(
                    ch,
                    u,
                    "non-finite command held at its last good value",
                    time_s,
                );
            } else {
                self.held[ch] = u.clamp(lo, hi);
                if u < lo - RANGE_TOLERANCE || u > hi + RANGE_TOLERANCE {
                    self.out_of_range[ch] += 1;
                    self.reject(ch, u, "out-of-range command clamped", time_s);
                }
            }
        }
    }

    fn reject(&mut self, ch: usize, u: f64, what: &str, time_s: f64) {
        self.unreported[ch] += 1;
        if time_s - self.last_warning_s[ch] >= WARNING_INTERVAL_S {
            tracing::warn!(
                target: LOG_TARGET,
                channel = ch,
                value = u,
                held = self.held[ch],
                rejected_since_last_warning = self.unreported[ch],
                non_finite_total = self.non_finite[ch],
                out_of_range_total = self.out_of_range[ch],
                "actuator channel {ch}: {what}"
            );
            self.last_warning_s[ch] = time_s;
            self.unreported[ch] = 0;
            self.warnings += 1;
        }
    }

    /// Every channel's role.
    pub fn roles(&self) -> [ChannelRole; CHANNELS] {
        self.role
    }

    /// Back to the initial condition: disarmed, nothing held, counters zero.
    pub fn reset(&mut self) {
        *self = Sanitiser::new(self.role);
    }

    /// The last good value of `channel`, within its range; 0 when disarmed or before any
    /// good value. `channel` must be below [`CHANNELS`].
    pub fn held(&self, channel: usize) -> f64 {
        self.held[channel]
    }

    /// The sanitised motor command of `channel`, 0..1: 0 when disarmed, or when the channel
    /// is not a motor channel (or does not exist).
    pub fn motor_command(&self, channel: usize) -> f64 {
        match self.role.get(channel) {
            Some(ChannelRole::Motor) if self.armed => self.held[channel],
            _ => 0.0,
        }
    }

    pub fn armed(&self) -> bool {
        self.armed
    }

    /// What `channel` drives (Unused for a channel that does not exist).
    pub fn role(&self, channel: usize) -> ChannelRole {
        self.role
            .get(channel)
            .copied()
            .unwrap_or(ChannelRole::Unused)
    }

    /// NaN/inf commands received on `channel` (held).
    pub fn non_finite_count(&self, channel: usize) -> u64 {
        self.non_finite.get(channel).copied().unwrap_or(0)
    }

    /// Out-of-range commands received on `channel` (clamped).
    pub fn out_of_range_count(&self, channel: usize) -> u64 {
        self.out_of_range.get(channel).copied().unwrap_or(0)
    }

    /// All rejected commands (non-finite + out of range) on all channels.
    pub fn rejected_total(&self) -> u64 {
        self.non_finite.iter().sum::<u64>() + self.out_of_range.iter().sum::<u64>()
    }

    /// Warnings logged so far (at most one per channel per second of simulated time).
    pub fn warnings_logged(&self) -> u64 {
        self.warnings
    }
}
