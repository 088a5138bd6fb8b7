//! The shaft-speed command and first-order lag of a rotor and of a speed-commanded
//! propeller: `w_cmd = min(w_idle + u k, w_max)` when armed, 0 disarmed, with `k` the speed
//! per unit command, by default `w_max - w_idle` (PX4 Gazebo:
//! `(u + input_offset) input_scaling + zero_position_armed` with offset 0, scaling `k`,
//! zero_position_armed `w_idle`, the motor model's reference speed capped at its
//! `maxRotVelocity`), followed with the time constant for
//! speeding up or the one for slowing down (Gazebo's `timeConstantUp`,
//! `timeConstantDown`; a propeller has one for both).
//!
//! Owns [`SpeedLag`] and its validation. May use: [`crate::config`],
//! [`super::PropulsorState`] and the checks of [`super::validate`]; nothing above physics.

use super::PropulsorState;
use super::validate::{non_negative, positive};
use crate::config::ValidationError;

/// Shaft-speed command and lag common to rotors and propellers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct SpeedLag {
    pub(super) max_speed_radps: f64,
    pub(super) idle_speed_radps: f64,
    /// Speed per unit command, rad/s.
    pub(super) speed_per_command_radps: f64,
    pub(super) time_constant_up_s: f64,
    pub(super) time_constant_down_s: f64,
}

impl SpeedLag {
    /// The commanded speed, rad/s, for the command `command` (0..1).
    pub(super) fn target(&self, command: f64, armed: bool) -> f64 {
        if armed {
            (self.idle_speed_radps + command * self.speed_per_command_radps)
                .min(self.max_speed_radps)
        } else {
            0.0
        }
    }

    /// The time constant of the lag from `state`: up when the command is above the speed.
    pub(super) fn time_constant(&self, state: &PropulsorState) -> f64 {
        if state.target > state.value {
            self.time_constant_up_s
        } else {
            self.time_constant_down_s
        }
    }

    /// Rate of change of the speed of the continuous first-order model, rad/s^2.
    #[inline]
    pub(super) fn acceleration(&self, state: &PropulsorState) -> f64 {
        let tau = self.time_constant(state);
        if tau > 0.0 {
            (state.target - state.value) / tau
        } else {
            0.0
        }
    }
}

/// A validated lag of entry `prefix`: the maximum speed > 0, the idle speed in
/// `0..=max`, the speed per unit command (`speed_per_command_radps`, default
/// `max - idle`) > 0, the time constants (`up` and `down`: key and value) >= 0.
pub(super) fn speed_lag(
    prefix: &str,
    max_speed_radps: f64,
    idle_speed_radps: f64,
    speed_per_command_radps: Option<f64>,
    up: (&str, f64),
    down: (&str, f64),
) -> Result<SpeedLag, ValidationError> {
    let max = positive(format!("{prefix}.max_speed_radps"), max_speed_radps)?;
    let idle = non_negative(format!("{prefix}.idle_speed_radps"), idle_speed_radps)?;
    if idle > max {
        return Err(ValidationError::new(
            format!("{prefix}.idle_speed_radps"),
            format!("must not exceed max_speed_radps ({max}), got {idle}"),
        ));
    }
    let per_command = match speed_per_command_radps {
        Some(k) => positive(format!("{prefix}.speed_per_command_radps"), k)?,
        // exactly the old form's product for every command
        None => max - idle,
    };
    Ok(SpeedLag {
        max_speed_radps: max,
        idle_speed_radps: idle,
        speed_per_command_radps: per_command,
        time_constant_up_s: non_negative(format!("{prefix}.{}", up.0), up.1)?,
        time_constant_down_s: non_negative(format!("{prefix}.{}", down.0), down.1)?,
    })
}
