//! A catapult or hand launch: a force along a body direction, through the CG, for a fixed
//! time once the autopilot arms and opens the throttle.
//!
//! May use: [`crate::config`] and [`crate::frames`]; nothing above physics.
//!
//! # The `[launcher]` table of an airframe file
//!
//! ```toml
//! [launcher]
//! force_n = 450.0              # magnitude of the launch force, N
//! duration_s = 0.5             # how long it pushes, s
//! direction_b = [1.0, 0.0, 0.0]  # optional, body FRD, normalised (default body x)
//! trigger_channel = 2          # the autopilot output that fires it (the throttle)
//! trigger_threshold = 0.0286   # optional: fires once armed and the command exceeds this
//! ```
//!
//! # Model
//!
//! PX4's Gazebo-classic catapult (PX4-SITL_gazebo-classic `src/gazebo_catapult_plugin.cpp`,
//! used by the `plane_catapult` model of PX4's `1032_gazebo-classic_plane_catapult`): three
//! states, standby -> in launch -> launched. It fires when the commanded speed of the
//! plane's pusher motor exceeds `arm_rot_vel_` = 100 rad/s (of `max_rot_velocity_` =
//! 3500 rad/s, i.e. a command above 100 / 3500 = 0.0286: PX4 only spins the motor when
//! armed), pushes with `force` (50 N in `plane_catapult.sdf`) for `duration` (0.5 s), and
//! never again. Here:
//! - the trigger is the same: armed and the command on `trigger_channel` above
//!   `trigger_threshold` (default 0.0286, the plugin's 100 / 3500), checked once per step,
//!   and only while the vehicle sits on the ground (in its cradle: some contact carries
//!   load). The plugin fires wherever the vehicle is; a catapult can only throw what sits on
//!   it, and an aircraft started in the air with its motor running must not be thrown;
//! - the force acts along `direction_b` in body axes, through the CG, so it adds no moment.
//!   The plugin applies it along the fixed world direction (1, 0, 2) / sqrt 5 (a throw up
//!   and forward); a body-fixed direction follows the vehicle as a rail or a launch cradle
//!   guides it, and a cradle at rest on level ground points it along the ground;
//! - it is on from the step that fires it for `duration_s` of simulated time, then off for
//!   good (until the world resets).
//!
//! The force is held over each step, like the servo positions (the world holds both).
//! Nothing here panics; the configuration is validated at load.

use crate::config::ValidationError;
use crate::frames::Vec3;
use serde::Deserialize;

/// The default trigger: the Gazebo plugin's `arm_rot_vel_ / max_rot_velocity_`.
pub const DEFAULT_TRIGGER_THRESHOLD: f64 = 100.0 / 3500.0;

/// `[launcher]` as written.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LauncherConfig {
    pub force_n: f64,
    pub duration_s: f64,
    #[serde(default = "body_x")]
    pub direction_b: [f64; 3],
    pub trigger_channel: usize,
    #[serde(default = "default_threshold")]
    pub trigger_threshold: f64,
}

fn body_x() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}

fn default_threshold() -> f64 {
    DEFAULT_TRIGGER_THRESHOLD
}

/// The validated launcher.
#[derive(Clone, Debug, PartialEq)]
pub struct Launcher {
    pub force_n: f64,
    pub duration_s: f64,
    /// Unit vector, body axes.
    pub direction_b: Vec3,
    pub trigger_channel: usize,
    pub trigger_threshold: f64,
}

/// Where a launch is.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum LaunchState {
    /// Waiting for the trigger.
    #[default]
    Standby,
    /// Pushing since `t0_s`.
    InLaunch { t0_s: f64 },
    /// Done; the launcher stays off.
    Launched,
}

impl LauncherConfig {
    /// Check the numbers; `channels` is the number of autopilot output channels.
    pub fn build(&self, channels: usize) -> Result<Launcher, ValidationError> {
        let positive = |key: &str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(ValidationError::new(
                    format!("launcher.{key}"),
                    format!("must be > 0 and finite (got {v})"),
                ))
            }
        };
        positive("force_n", self.force_n)?;
        positive("duration_s", self.duration_s)?;
        let d = Vec3::from(self.direction_b);
        if !d.iter().all(|v| v.is_finite()) || d.norm() < 1e-9 {
            return Err(ValidationError::new(
                "launcher.direction_b",
                "must be a finite, non-zero vector",
            ));
        }
        if self.trigger_channel >= channels {
            return Err(ValidationError::new(
                "launcher.trigger_channel",
                format!("must be 0..{} (got {})", channels - 1, self.trigger_channel),
            ));
        }
        if !(0.0..1.0).contains(&self.trigger_threshold) {
            return Err(ValidationError::new(
                "launcher.trigger_threshold",
                format!("must be in 0..1 (got {})", self.trigger_threshold),
            ));
        }
        Ok(Launcher {
            force_n: self.force_n,
            duration_s: self.duration_s,
            direction_b: d.normalize(),
            trigger_channel: self.trigger_channel,
            trigger_threshold: self.trigger_threshold,
        })
    }
}

impl Launcher {
    /// Advance the launch state at time `t_s` (start of a step) with the arming state, the
    /// channel commands of the step and whether the vehicle sits on the ground.
    pub fn update(
        &self,
        state: &mut LaunchState,
        t_s: f64,
        armed: bool,
        channels: &[f64],
        on_ground: bool,
    ) {
        match *state {
            LaunchState::Standby => {
                let u = channels.get(self.trigger_channel).copied().unwrap_or(0.0);
                if armed && on_ground && u.is_finite() && u > self.trigger_threshold {
                    tracing::info!(t_s, "launcher fired");
                    *state = LaunchState::InLaunch { t0_s: t_s };
                }
            }
            LaunchState::InLaunch { t0_s } => {
                if t_s - t0_s >= self.duration_s - 1e-9 {
                    *state = LaunchState::Launched;
                }
            }
            LaunchState::Launched => {}
        }
    }

    /// The launch force in body axes, N (zero unless in launch).
    pub fn force_b(&self, state: &LaunchState) -> Vec3 {
        match state {
            LaunchState::InLaunch { .. } => self.direction_b * self.force_n,
            _ => Vec3::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn launcher() -> Launcher {
        LauncherConfig {
            force_n: 100.0,
            duration_s: 0.5,
            direction_b: [2.0, 0.0, 0.0],
            trigger_channel: 2,
            trigger_threshold: DEFAULT_TRIGGER_THRESHOLD,
        }
        .build(16)
        .unwrap()
    }

    #[test]
    fn fires_only_on_the_ground_armed_above_the_threshold_and_pushes_for_its_duration() {
        let l = launcher();
        let mut s = LaunchState::Standby;
        let mut ch = [0.0; 16];
        ch[2] = 1.0;
        l.update(&mut s, 0.0, false, &ch, true);
        assert_eq!(s, LaunchState::Standby, "disarmed: no launch");
        l.update(&mut s, 0.05, true, &ch, false);
        assert_eq!(s, LaunchState::Standby, "in the air: no launch");
        ch[2] = 0.02;
        l.update(&mut s, 0.1, true, &ch, true);
        assert_eq!(s, LaunchState::Standby, "below 100/3500: no launch");
        ch[2] = 0.5;
        l.update(&mut s, 0.2, true, &ch, true);
        assert_eq!(s, LaunchState::InLaunch { t0_s: 0.2 });
        assert_eq!(l.force_b(&s), Vec3::new(100.0, 0.0, 0.0));
        l.update(&mut s, 0.696, true, &ch, false);
        assert!(matches!(s, LaunchState::InLaunch { .. }));
        l.update(&mut s, 0.7, true, &ch, false);
        assert_eq!(s, LaunchState::Launched);
        assert_eq!(l.force_b(&s), Vec3::zeros());
        l.update(&mut s, 0.8, true, &ch, true);
        assert_eq!(s, LaunchState::Launched, "one launch only");
    }

    #[test]
    fn bad_numbers_are_refused_with_their_key() {
        let mut c = LauncherConfig {
            force_n: -1.0,
            duration_s: 0.5,
            direction_b: [1.0, 0.0, 0.0],
            trigger_channel: 2,
            trigger_threshold: 0.1,
        };
        assert_eq!(c.build(16).unwrap_err().key_path, "launcher.force_n");
        c.force_n = 1.0;
        c.direction_b = [0.0; 3];
        assert_eq!(c.build(16).unwrap_err().key_path, "launcher.direction_b");
        c.direction_b = [1.0, 0.0, 0.0];
        c.trigger_channel = 16;
        assert_eq!(
            c.build(16).unwrap_err().key_path,
            "launcher.trigger_channel"
        );
    }
}
