//! Autopilot output maps as the airframe file gives them: plain, validated tables of which
//! autopilot output drives which channel. Today one: ArduPilot's `[ardupilot]
//! servo_channels` (SERVOn -> channel); PX4 writes the channels themselves and needs none.
//!
//! Owns the `[ardupilot]` schema ([`ArduPilotConfig`]), its validation against the
//! airframe's channel roles, and the validated routes ([`ArduPilotOutputs`]). May use:
//! [`crate::channels`] (the channel count and roles), [`crate::actuators`] (which channel
//! drives what) and [`crate::config`] (validation errors); nothing above physics. The link
//! that speaks ArduPilot's protocol builds its PWM conversion from [`ArduPilotOutputs`];
//! the file format and the conversion are documented with that link.

use crate::actuators::Actuators;
use crate::channels::{CHANNELS, ChannelRole};
use crate::config::ValidationError;
use serde::Deserialize;

/// The name of ArduPilot's airframe table.
pub const ARDUPILOT_TABLE: &str = "ardupilot";

/// Most outputs an ArduPilot servo packet carries (SERVO1..SERVO32).
pub const ARDUPILOT_MAX_SERVOS: usize = 32;

/// `[ardupilot]` of an airframe file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArduPilotConfig {
    /// ArduPilot outputs to channels, in any order.
    pub servo_channels: Vec<ServoChannelConfig>,
}

/// One entry of `[ardupilot] servo_channels`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoChannelConfig {
    /// ArduPilot's output SERVOn, 1-based (1..32).
    pub servo: usize,
    /// The airframe channel it drives (0..15).
    pub channel: usize,
    /// Flip the sign of a surface channel's command.
    #[serde(default)]
    pub reversed: bool,
}

/// One validated route from an ArduPilot output to a channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoRoute {
    /// Index into the packet's PWM values (SERVOn - 1).
    pub servo_index: usize,
    pub channel: usize,
    /// [`ChannelRole::Motor`] or [`ChannelRole::Servo`].
    pub role: ChannelRole,
    /// +1, or -1 for a reversed surface channel.
    pub sign: f64,
}

/// The validated ArduPilot output map of an airframe: at least one route, each channel
/// driven by at most one output.
#[derive(Clone, Debug, PartialEq)]
pub struct ArduPilotOutputs {
    routes: Vec<ServoRoute>,
}

impl ArduPilotConfig {
    /// Validate against the airframe's actuators (which channel drives what). Errors name
    /// `ardupilot.servo_channels[i].key`.
    pub fn build(&self, actuators: &Actuators) -> Result<ArduPilotOutputs, ValidationError> {
        let base = format!("{ARDUPILOT_TABLE}.servo_channels");
        if self.servo_channels.is_empty() {
            return Err(ValidationError::new(
                base,
                "is empty: give at least one { servo = N, channel = C }",
            ));
        }
        let mut routes: Vec<ServoRoute> = Vec::with_capacity(self.servo_channels.len());
        for (i, e) in self.servo_channels.iter().enumerate() {
            let key = |k: &str| format!("{base}[{i}].{k}");
            if !(1..=ARDUPILOT_MAX_SERVOS).contains(&e.servo) {
                return Err(ValidationError::new(
                    key("servo"),
                    format!(
                        "must be an ArduPilot output 1..{ARDUPILOT_MAX_SERVOS} (SERVOn, 1-based), got {}",
                        e.servo
                    ),
                ));
            }
            if e.channel >= CHANNELS {
                return Err(ValidationError::new(
                    key("channel"),
                    format!("must be 0..{}, got {}", CHANNELS - 1, e.channel),
                ));
            }
            let role = actuators.role(e.channel);
            if role == ChannelRole::Unused {
                return Err(ValidationError::new(
                    key("channel"),
                    format!(
                        "channel {} drives no propulsor or surface of this airframe",
                        e.channel
                    ),
                ));
            }
            if e.reversed && role == ChannelRole::Motor {
                return Err(ValidationError::new(
                    key("reversed"),
                    format!(
                        "channel {} is a motor channel (0..1); only surface channels reverse",
                        e.channel
                    ),
                ));
            }
            if let Some(other) = routes.iter().find(|r| r.channel == e.channel) {
                return Err(ValidationError::new(
                    key("channel"),
                    format!(
                        "channel {} is already driven by SERVO{}",
                        e.channel,
                        other.servo_index + 1
                    ),
                ));
            }
            routes.push(ServoRoute {
                servo_index: e.servo - 1,
                channel: e.channel,
                role,
                sign: if e.reversed { -1.0 } else { 1.0 },
            });
        }
        Ok(ArduPilotOutputs { routes })
    }
}

impl ArduPilotOutputs {
    pub fn routes(&self) -> &[ServoRoute] {
        &self.routes
    }

    /// The highest output number (SERVOn, 1-based) the map reads.
    pub fn max_servo(&self) -> usize {
        max_servo(&self.routes)
    }
}

/// The highest output number (SERVOn, 1-based) that `routes` read; 0 for none.
pub fn max_servo(routes: &[ServoRoute]) -> usize {
    routes.iter().map(|r| r.servo_index + 1).max().unwrap_or(0)
}
