//! A tilting propulsor: a rotor or propeller whose thrust axis a servo turns about a hinge,
//! as on a tiltrotor (PX4-SITL_gazebo-classic `models/tiltrotor`: each front motor link
//! turns about a revolute joint on the wing, the rotor riding on it).
//!
//! ```toml
//! [[propulsors]]
//! # ... the keys of the kind ...
//! position_m = [0.35, 0.35, -0.07]   # where the rotor is with the servo at 0 rad
//! axis = [0.0, 0.0, -1.0]            # its thrust axis with the servo at 0 rad
//! tilt = { servo = "tilt_front_right", hinge_axis = [0.0, -1.0, 0.0], hinge_m = [0.35, 0.35, -0.02] }
//! ```
//!
//! `servo` names a `[[surfaces]]` entry (a servo with no aerodynamic mix): its deflection
//! `theta` (rad, with the servo's travel, rate limit and lag, [`crate::actuators`]) turns
//! the thrust axis and the rotor's position about the hinge line through `hinge_m` (body
//! FRD, m from the CG; default: the propulsor's position, a rotor turning in place) along
//! `hinge_axis` (body, normalised), right-handed, by Rodrigues' rotation formula:
//! `R(n, theta) v = v cos(theta) + (n x v) sin(theta) + n (n . v)(1 - cos(theta))`.
//! With `n = -y` (a hinge along the left wing) a positive angle turns an upward thrust axis
//! `[0, 0, -1]` forward: `[sin(theta), 0, -cos(theta)]`.
//!
//! The rotor is taken as rigid with the airframe at every angle (the mass and inertia do
//! not move with it; Gazebo's tiltrotor motor links are 1 % of its mass), and the tilting
//! adds no gyroscopic moment of its own (the rotors' inertia is 0 in the Gazebo models).
//!
//! Owns [`TiltConfig`] and [`Tilt`]. May use: [`crate::config::ValidationError`],
//! [`crate::frames::Vec3`] and the checks of [`super::validate`]; nothing above physics.

use super::validate::{axis, vector};
use crate::config::ValidationError;
use crate::frames::Vec3;
use serde::Deserialize;

/// `tilt = { ... }` of a `[[propulsors]]` entry (module documentation).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TiltConfig {
    /// Name of the `[[surfaces]]` entry whose deflection is the tilt angle.
    pub servo: String,
    /// Direction of the hinge line, body (normalised at build).
    pub hinge_axis: [f64; 3],
    /// A point of the hinge line, body FRD from the CG, m; default the propulsor's position.
    #[serde(default)]
    pub hinge_m: Option<[f64; 3]>,
}

/// A validated tilt: which surface's deflection turns the propulsor, and about what line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tilt {
    /// Index of the servo in the airframe's `[[surfaces]]`.
    pub surface: usize,
    /// Unit hinge direction, body.
    pub hinge_axis_b: Vec3,
    /// A point of the hinge line, body FRD from the CG, m.
    pub hinge_b: Vec3,
}

impl Tilt {
    /// Validate `cfg` of entry `prefix` (errors name `prefix.tilt.key`); `surfaces` are the
    /// airframe's surface names in order, `position_b` the propulsor's position.
    pub(super) fn build(
        cfg: &TiltConfig,
        prefix: &str,
        surfaces: &[&str],
        position_b: Vec3,
    ) -> Result<Tilt, ValidationError> {
        let k = |key: &str| format!("{prefix}.tilt.{key}");
        let surface = surfaces
            .iter()
            .position(|s| *s == cfg.servo)
            .ok_or_else(|| {
                ValidationError::new(
                    k("servo"),
                    format!(
                        "no [[surfaces]] entry is named `{}` (the servo must be one; surfaces: {})",
                        cfg.servo,
                        if surfaces.is_empty() {
                            "none".to_string()
                        } else {
                            surfaces.join(", ")
                        }
                    ),
                )
            })?;
        Ok(Tilt {
            surface,
            hinge_axis_b: axis(k("hinge_axis"), cfg.hinge_axis)?,
            hinge_b: match cfg.hinge_m {
                Some(h) => vector(k("hinge_m"), h)?,
                None => position_b,
            },
        })
    }

    /// `R(n, theta) v` (Rodrigues, module documentation).
    #[inline]
    fn rotate(&self, v: &Vec3, cos: f64, sin: f64) -> Vec3 {
        let n = &self.hinge_axis_b;
        v * cos + n.cross(v) * sin + n * (n.dot(v) * (1.0 - cos))
    }

    /// Position and thrust axis of the propulsor with the servo at `theta_rad`, given them
    /// at 0 rad.
    #[inline]
    pub fn pose(&self, position_b: &Vec3, axis_b: &Vec3, theta_rad: f64) -> (Vec3, Vec3) {
        let (sin, cos) = theta_rad.sin_cos();
        let arm = position_b - self.hinge_b;
        (
            self.hinge_b + self.rotate(&arm, cos, sin),
            self.rotate(axis_b, cos, sin),
        )
    }
}
