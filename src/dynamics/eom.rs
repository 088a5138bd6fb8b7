//! Equations of motion of a rigid body over a (possibly rotating) Earth.
//!
//! May use: [`crate::frames`] and the rest of [`crate::dynamics`] (the state); nothing
//! above physics.
//!
//! Frame E is Earth-fixed: the local NED tangent plane (flat Earth) or ECEF (WGS-84). It
//! rotates with the Earth rate `omega_ie_e` relative to inertial space (zero for the flat
//! Earth and for a non-rotating ellipsoid). With `C_be` the rotation E -> body,
//! Stevens, Lewis & Johnson, *Aircraft Control and Simulation* (3rd ed.), eq. 1.7-18/1.7-21
//! ("flat-Earth" and "ECEF" forms):
//!
//! ```text
//! r_e'   = C_eb v_b
//! v_b'   = F_b / m + C_be (g_e - w_ie x (w_ie x r_e)) - (w_b + w_ie_b) x v_b
//! q'     = 1/2 q (x) [0, w_b - w_ie_b]                 (Hamilton product, body -> E)
//! w_b'   = I^-1 (M_b - w_b x (I w_b))
//! ```
//!
//! `v_b` is the Earth-relative velocity in body axes, `w_b` the inertial body rate. For a
//! non-rotating frame these reduce to the classic body-axis force equation
//! F = m (dV/dt + w x V) and Euler's moment equation M = I dw/dt + w x (I w) with the full
//! inertia tensor (products of inertia kept, solved with I^-1).

use super::state::{RigidBodyState, StateVector};
use crate::frames::Vec3;
use nalgebra::{Matrix3, Quaternion};

/// Mass, and inertia tensor about the CG in body axes.
///
/// The tensor uses the JSBSim / Stengel sign convention: products of inertia are entered as
/// positive integrals (`Ixz = int x z dm`) and appear negated off the diagonal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties {
    pub mass_kg: f64,
    pub inertia_kgm2: Matrix3<f64>,
    pub inertia_inv: Matrix3<f64>,
}

impl MassProperties {
    /// From mass and the six inertia components. Returns `None` if the tensor is singular.
    pub fn new(
        mass_kg: f64,
        ixx: f64,
        iyy: f64,
        izz: f64,
        ixy: f64,
        ixz: f64,
        iyz: f64,
    ) -> Option<Self> {
        #[rustfmt::skip]
        let inertia = Matrix3::new(
            ixx, -ixy, -ixz,
            -ixy, iyy, -iyz,
            -ixz, -iyz, izz,
        );
        let inertia_inv = inertia.try_inverse()?;
        Some(MassProperties {
            mass_kg,
            inertia_kgm2: inertia,
            inertia_inv,
        })
    }
}

/// Applied force and moment (everything but gravity), about the CG, body axes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    pub force_b: Vec3,
    pub moment_b: Vec3,
}

impl std::ops::Add for Wrench {
    type Output = Wrench;
    fn add(self, o: Wrench) -> Wrench {
        Wrench {
            force_b: self.force_b + o.force_b,
            moment_b: self.moment_b + o.moment_b,
        }
    }
}

impl std::ops::AddAssign for Wrench {
    fn add_assign(&mut self, o: Wrench) {
        self.force_b += o.force_b;
        self.moment_b += o.moment_b;
    }
}

/// State derivative, given the applied wrench, the gravitational acceleration at the CG in
/// frame E and the Earth's rotation rate in frame E.
pub fn derivative(
    x: &RigidBodyState,
    wrench: &Wrench,
    mass: &MassProperties,
    gravity_e: &Vec3,
    omega_ie_e: &Vec3,
) -> StateVector {
    let q_eb = x.attitude; // body -> E
    let omega_ie_b = q_eb.inverse_transform_vector(omega_ie_e);
    let centrifugal_e = omega_ie_e.cross(&omega_ie_e.cross(&x.position_e));

    let r_dot = q_eb.transform_vector(&x.velocity_b);
    let v_dot = wrench.force_b / mass.mass_kg
        + q_eb.inverse_transform_vector(&(gravity_e - centrifugal_e))
        - (x.omega_b + omega_ie_b).cross(&x.velocity_b);

    let w_be = x.omega_b - omega_ie_b;
    let q = q_eb.quaternion();
    let q_dot = q * Quaternion::new(0.0, w_be.x, w_be.y, w_be.z) * 0.5;

    let h = mass.inertia_kgm2 * x.omega_b;
    let w_dot = mass.inertia_inv * (wrench.moment_b - x.omega_b.cross(&h));

    let mut d = StateVector::zeros();
    d.fixed_rows_mut::<3>(0).copy_from(&r_dot);
    d.fixed_rows_mut::<3>(3).copy_from(&v_dot);
    d[6] = q_dot.w;
    d[7] = q_dot.i;
    d[8] = q_dot.j;
    d[9] = q_dot.k;
    d.fixed_rows_mut::<3>(10).copy_from(&w_dot);
    d
}

/// Body angular acceleration of a state derivative (rad/s^2, body axes).
pub fn omega_dot(d: &StateVector) -> Vec3 {
    d.fixed_rows::<3>(10).into_owned()
}

/// Body-axis acceleration dv_b/dt of a state derivative (m/s^2).
pub fn velocity_dot(d: &StateVector) -> Vec3 {
    d.fixed_rows::<3>(3).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::{Quat, quat_from_euler};

    fn body() -> MassProperties {
        MassProperties::new(2.0, 0.1, 0.2, 0.25, 0.0, 0.01, 0.0).unwrap()
    }

    #[test]
    fn level_body_at_rest_falls_with_g() {
        let x = RigidBodyState {
            position_e: Vec3::zeros(),
            velocity_b: Vec3::zeros(),
            attitude: Quat::identity(),
            omega_b: Vec3::zeros(),
        };
        let d = derivative(
            &x,
            &Wrench::default(),
            &body(),
            &Vec3::new(0.0, 0.0, 9.8),
            &Vec3::zeros(),
        );
        assert_eq!(velocity_dot(&d), Vec3::new(0.0, 0.0, 9.8));
    }

    #[test]
    fn gravity_is_resolved_into_body_axes() {
        // pitched up 30 deg: gravity has a -x body component g sin(theta)
        let x = RigidBodyState {
            position_e: Vec3::zeros(),
            velocity_b: Vec3::zeros(),
            attitude: quat_from_euler(0.0, 30f64.to_radians(), 0.0),
            omega_b: Vec3::zeros(),
        };
        let d = derivative(
            &x,
            &Wrench::default(),
            &body(),
            &Vec3::new(0.0, 0.0, 9.8),
            &Vec3::zeros(),
        );
        let a = velocity_dot(&d);
        assert!((a.x + 9.8 * 0.5).abs() < 1e-12);
        assert!((a.z - 9.8 * 30f64.to_radians().cos()).abs() < 1e-12);
    }

    #[test]
    fn product_of_inertia_couples_roll_into_yaw() {
        // Roll moment alone on a body with Ixz != 0 gives r_dot != 0 (I^-1 is not diagonal).
        let x = RigidBodyState {
            position_e: Vec3::zeros(),
            velocity_b: Vec3::zeros(),
            attitude: Quat::identity(),
            omega_b: Vec3::zeros(),
        };
        let w = Wrench {
            force_b: Vec3::zeros(),
            moment_b: Vec3::new(1.0, 0.0, 0.0),
        };
        let m = body();
        let wd = omega_dot(&derivative(&x, &w, &m, &Vec3::zeros(), &Vec3::zeros()));
        // I wd = M must hold exactly
        assert!((m.inertia_kgm2 * wd - w.moment_b).norm() < 1e-12);
        assert!(wd.z > 0.0);
    }
}
