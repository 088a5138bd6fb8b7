//! The contact points' geometry and motion: where the vehicle is and how it moves as the
//! ground sees it ([`ContactInput`]), each contact's position, velocity and rolling axes
//! ([`kinematics`], [`wheel_axes`]), the steering and brake commands ([`GroundCommands`]),
//! and the small numeric guards both the contact forces and the friction state use.
//!
//! May use: [`crate::frames`] and the validated contact ([`super::Contact`]); nothing above
//! physics.

use super::{Contact, ContactKind, MAX_CONTACTS};
use crate::frames::{Quat, Vec3, planar_norm};
use nalgebra::Matrix3;

/// Where the vehicle is and how it moves, as the ground sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactInput {
    /// CG position, local NED at home, m.
    pub position_ned_m: Vec3,
    /// Down coordinate of the ground plane in the same frame, m (0: ground at home altitude).
    pub ground_down_m: f64,
    /// Attitude body -> local NED.
    pub attitude: Quat,
    /// Earth-relative CG velocity, body axes, m/s.
    pub velocity_b: Vec3,
    /// Body rate relative to the Earth, body axes, rad/s.
    pub omega_b: Vec3,
}

impl ContactInput {
    /// Height of the CG above the ground plane, m.
    pub fn height_agl_m(&self) -> f64 {
        self.ground_down_m - self.position_ned_m.z
    }

    /// True when every number is finite.
    pub fn is_finite(&self) -> bool {
        let q = self.attitude.quaternion();
        self.position_ned_m.iter().all(|v| v.is_finite())
            && self.ground_down_m.is_finite()
            && [q.w, q.i, q.j, q.k].iter().all(|v| v.is_finite())
            && self.velocity_b.iter().all(|v| v.is_finite())
            && self.omega_b.iter().all(|v| v.is_finite())
    }
}

/// Per-contact steering (-1..1) and brake (0..1) commands, by contact index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundCommands {
    pub steer: [f64; MAX_CONTACTS],
    pub brake: [f64; MAX_CONTACTS],
}

impl Default for GroundCommands {
    fn default() -> Self {
        GroundCommands {
            steer: [0.0; MAX_CONTACTS],
            brake: [0.0; MAX_CONTACTS],
        }
    }
}

impl GroundCommands {
    /// The same steering and brake command for every contact (only steerable wheels steer,
    /// only wheels with brake friction brake).
    pub fn uniform(steer: f64, brake: f64) -> Self {
        GroundCommands {
            steer: [steer; MAX_CONTACTS],
            brake: [brake; MAX_CONTACTS],
        }
    }
}

/// A number, or 0 if it is not finite.
pub(super) fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}

/// `x` limited to `[-limit, limit]` (limit >= 0); never panics, unlike `f64::clamp`.
pub(super) fn clamp_abs(x: f64, limit: f64) -> f64 {
    if x > limit {
        limit
    } else if x < -limit {
        -limit
    } else {
        x
    }
}

/// Where a contact is and how it moves.
pub(super) struct Kinematics {
    pub(super) position_ned: Vec3,
    pub(super) velocity_ned: Vec3,
    pub(super) compression: f64,
    pub(super) normal: f64,
}

pub(super) fn kinematics(c: &Contact, input: &ContactInput, c_nb: &Matrix3<f64>) -> Kinematics {
    let position_ned = input.position_ned_m + c_nb * c.position_b;
    let velocity_ned = c_nb * (input.velocity_b + input.omega_b.cross(&c.position_b));
    let compression = (position_ned.z - input.ground_down_m).max(0.0);
    let normal = if compression > 0.0 {
        (c.stiffness_npm * compression + c.damping_nspm * velocity_ned.z).max(0.0)
    } else {
        0.0
    };
    Kinematics {
        position_ned,
        velocity_ned,
        compression,
        normal,
    }
}

/// Rolling and lateral unit vectors in the ground plane (north, east) of a wheel at steering
/// command `steer`; `None` for a skid, or a wheel whose rolling direction is vertical.
pub(super) fn wheel_axes(
    c: &Contact,
    steer: f64,
    c_nb: &Matrix3<f64>,
) -> Option<([f64; 2], [f64; 2])> {
    if c.kind != ContactKind::Wheel {
        return None;
    }
    let angle = finite_or_zero(steer).clamp(-1.0, 1.0) * c.max_steer_rad;
    let roll_ned = c_nb * Vec3::new(angle.cos(), angle.sin(), 0.0);
    let len = planar_norm(roll_ned.x, roll_ned.y);
    if !(len > 1e-6) {
        return None;
    }
    let e_r = [roll_ned.x / len, roll_ned.y / len];
    // 90 deg to the right of e_r about NED down: z x e_r.
    let e_l = [-e_r[1], e_r[0]];
    Some((e_r, e_l))
}

pub(super) fn dot2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
