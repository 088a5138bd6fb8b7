//! The 13-element rigid-body state.
//!
//! May use: [`crate::frames`]; nothing above physics.

use crate::frames::{Quat, Vec3, quat_from_wxyz};
use nalgebra::SVector;

/// Number of integrated rigid-body states.
pub const STATE_LEN: usize = 13;

/// The rigid-body state as the integrators see it:
/// `[r_e (3), v_b (3), q (w, x, y, z) (4), omega_b (3)]`.
pub type StateVector = SVector<f64, STATE_LEN>;

/// Rigid-body state of the vehicle (centre of gravity).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidBodyState {
    /// Position of the CG in frame E (NED from home for the flat Earth, ECEF for WGS-84), m.
    pub position_e: Vec3,
    /// Velocity of the CG relative to the Earth, in body axes (u, v, w), m/s.
    pub velocity_b: Vec3,
    /// Attitude, body -> E.
    pub attitude: Quat,
    /// Angular velocity of the body relative to inertial space, body axes (p, q, r), rad/s.
    pub omega_b: Vec3,
}

impl RigidBodyState {
    pub fn to_vector(&self) -> StateVector {
        let q = self.attitude.quaternion();
        let mut x = StateVector::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&self.position_e);
        x.fixed_rows_mut::<3>(3).copy_from(&self.velocity_b);
        x[6] = q.w;
        x[7] = q.i;
        x[8] = q.j;
        x[9] = q.k;
        x.fixed_rows_mut::<3>(10).copy_from(&self.omega_b);
        x
    }

    /// Unpack a state vector; the quaternion is renormalised here, once per step.
    pub fn from_vector(x: &StateVector) -> Self {
        RigidBodyState {
            position_e: x.fixed_rows::<3>(0).into_owned(),
            velocity_b: x.fixed_rows::<3>(3).into_owned(),
            attitude: quat_from_wxyz([x[6], x[7], x[8], x[9]]),
            omega_b: x.fixed_rows::<3>(10).into_owned(),
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.to_vector().iter().all(|v| v.is_finite())
    }
}
