//! The airframe's ArduPilot channel map for this link: PWM values to normalised channel
//! commands, and the armed rule (module documentation of [`super`], "Channel map").
//!
//! May use: [`crate::output_map`] (the validated routes), [`crate::channels`] and the PWM
//! constants of [`super`].

use super::{PWM_MAX_US, PWM_MIN_US, PWM_TRIM_US};
use crate::channels::{CHANNELS, ChannelCommands, ChannelRole};
use crate::output_map::{ArduPilotOutputs, ServoRoute};

/// The channel map of an airframe for this link: its validated output routes and the PWM
/// conversion.
#[derive(Clone, Debug, PartialEq)]
pub struct ServoMap {
    routes: Vec<ServoRoute>,
}

/// What one packet's PWM values gave.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PwmConversion {
    /// Some mapped output is active (module documentation, "Channel map").
    pub armed: bool,
    /// Non-zero PWM values outside 1000..2000 us (clamped).
    pub out_of_range: u32,
    /// Mapped outputs beyond the packet's 16 values (a 16-output packet and SERVO17+).
    pub beyond_packet: u32,
}

impl ServoMap {
    /// The map of an airframe's validated `[ardupilot]` table.
    pub fn new(outputs: &ArduPilotOutputs) -> ServoMap {
        ServoMap {
            routes: outputs.routes().to_vec(),
        }
    }

    pub fn routes(&self) -> &[ServoRoute] {
        &self.routes
    }

    /// The highest output number (SERVOn, 1-based) the map reads.
    pub fn max_servo(&self) -> usize {
        crate::output_map::max_servo(&self.routes)
    }

    /// Channel commands from one packet's PWM values (us, SERVO1 first). Unmapped channels
    /// are 0; see the module documentation for the conversion and the armed rule. Allocates
    /// nothing.
    pub fn commands(&self, pwm: &[u16], out: &mut ChannelCommands) -> PwmConversion {
        *out = [0.0; CHANNELS];
        let mut c = PwmConversion::default();
        for r in &self.routes {
            let Some(&us) = pwm.get(r.servo_index) else {
                c.beyond_packet += 1;
                continue;
            };
            if us == 0 {
                continue;
            }
            if !(PWM_MIN_US..=PWM_MAX_US).contains(&us) {
                c.out_of_range += 1;
            }
            let us = us.clamp(PWM_MIN_US, PWM_MAX_US) as f64;
            out[r.channel] = match r.role {
                ChannelRole::Motor => {
                    if us > PWM_MIN_US as f64 {
                        c.armed = true;
                    }
                    (us - PWM_MIN_US as f64) / (PWM_MAX_US - PWM_MIN_US) as f64
                }
                ChannelRole::Brake => (us - PWM_MIN_US as f64) / (PWM_MAX_US - PWM_MIN_US) as f64,
                _ => {
                    c.armed = true;
                    r.sign * (us - PWM_TRIM_US as f64) / (PWM_MAX_US - PWM_TRIM_US) as f64
                }
            };
        }
        c
    }
}
