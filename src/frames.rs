//! Frames and attitude conventions, one set for the whole crate.
//!
//! May use: nothing else in the crate.
//!
//! * Earth frame: local NED (north, east, down) at the home point for the flat Earth, or
//!   ECEF for the WGS-84 Earth; both are called "frame E" by the equations of motion.
//! * Body frame: FRD (forward, right, down), origin at the centre of gravity.
//! * Attitude: unit quaternion body -> E, Hamilton convention, scalar first when written out
//!   (`[q0, q1, q2, q3]` = `[w, x, y, z]`, as MAVLink's `attitude_quaternion`). Its rotation
//!   matrix maps body vectors into frame E: `v_e = q * v_b`.
//! * Euler angles 3-2-1 (yaw psi, pitch theta, roll phi), derived for output only: the state
//!   never holds them, so theta = 90 deg is no singularity of the dynamics.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// A 3-vector of SI quantities; the frame is named by the variable (`_b`, `_ned`, `_e`).
pub type Vec3 = Vector3<f64>;
/// Attitude quaternion (body -> reference frame), Hamilton.
pub type Quat = UnitQuaternion<f64>;

/// 3-2-1 Euler angles in radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Euler321 {
    pub phi_rad: f64,
    pub theta_rad: f64,
    pub psi_rad: f64,
}

/// Quaternion body -> NED from 3-2-1 Euler angles: R = Rz(psi) Ry(theta) Rx(phi).
pub fn quat_from_euler(phi_rad: f64, theta_rad: f64, psi_rad: f64) -> Quat {
    UnitQuaternion::from_euler_angles(phi_rad, theta_rad, psi_rad)
}

/// 3-2-1 Euler angles of a body -> NED quaternion (Stevens & Lewis, eq. 1.8-15).
///
/// At theta = +-90 deg roll and yaw are not separable; the asin argument is clamped so the
/// result is always finite.
pub fn euler_from_quat(q: &Quat) -> Euler321 {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let phi = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let theta = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let psi = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    Euler321 {
        phi_rad: phi,
        theta_rad: theta,
        psi_rad: psi,
    }
}

/// The length sqrt(x^2 + y^2) of a plane vector.
///
/// Not `f64::hypot`: that scales its arguments to survive overflow and underflow of the
/// squares (beyond 1e154 or below 1e-154), which costs about ten times the square root, and
/// no length in a flight simulation comes near those magnitudes. The two agree to a unit in
/// the last place.
#[inline]
pub fn planar_norm(x: f64, y: f64) -> f64 {
    (x * x + y * y).sqrt()
}

/// `[q0, q1, q2, q3]` = `[w, x, y, z]`, the MAVLink / oracle order.
pub fn quat_wxyz(q: &Quat) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Quaternion from `[w, x, y, z]`, normalised.
pub fn quat_from_wxyz(q: [f64; 4]) -> Quat {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// Direction-cosine matrix body -> reference (columns are the body axes in the reference).
pub fn dcm(q: &Quat) -> Matrix3<f64> {
    q.to_rotation_matrix().into_inner()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_round_trip_away_from_gimbal_lock() {
        let q = quat_from_euler(0.3, -0.7, 2.9);
        let e = euler_from_quat(&q);
        assert!((e.phi_rad - 0.3).abs() < 1e-12);
        assert!((e.theta_rad + 0.7).abs() < 1e-12);
        assert!((e.psi_rad - 2.9).abs() < 1e-12);
    }

    #[test]
    fn body_x_axis_points_north_east_down_as_expected() {
        // pitch up 90 deg: the nose points up (-down)
        let q = quat_from_euler(0.0, std::f64::consts::FRAC_PI_2, 0.0);
        let nose = q * Vec3::x();
        assert!((nose - Vec3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        // yaw 90 deg: the nose points east
        let q = quat_from_euler(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert!((q * Vec3::x() - Vec3::y()).norm() < 1e-12);
    }

    #[test]
    fn pitch_of_ninety_degrees_is_finite() {
        let q = quat_from_euler(0.2, std::f64::consts::FRAC_PI_2, 0.1);
        let e = euler_from_quat(&q);
        assert!(e.phi_rad.is_finite() && e.psi_rad.is_finite());
        assert!((e.theta_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-6);
    }
}
