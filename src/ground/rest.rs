//! The rest pose: the CG height, pitch and roll at which the contacts' springs carry the
//! weight with zero moment, found as the minimum of the potential energy.
//!
//! May use: [`crate::config`] (validation errors), [`crate::frames`] and the validated
//! model ([`super::GroundModel`]); nothing above physics.

use super::{ContactInput, GroundModel, MAX_CONTACTS};
use crate::config::ValidationError;
use crate::frames::{Quat, Vec3, quat_from_euler};
use nalgebra::{Matrix3, Vector3};

/// The pose in which the vehicle rests on its contacts: springs carry the weight with zero
/// moment. Independent of the heading.
///
/// Initial state at rest, heading psi, ground at `ground_down_m` of the local NED at home:
/// `position_ned = (north, east, ground_down_m - height_agl_m)` (for WGS-84: altitude =
/// ground altitude + `height_agl_m`), `attitude = pose.attitude(psi)`, zero velocity and
/// body rate relative to the Earth, and [`super::GroundState::anchored_at`] that input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestPose {
    /// Height of the CG above the ground, m.
    pub height_agl_m: f64,
    pub pitch_rad: f64,
    pub roll_rad: f64,
    /// Normal force of each contact at rest, N.
    pub normal_forces_n: [f64; MAX_CONTACTS],
    /// Compression of each contact at rest, m.
    pub compressions_m: [f64; MAX_CONTACTS],
    /// Iterations of the energy descent used.
    pub iterations: usize,
}

impl RestPose {
    /// The attitude body -> NED at rest with heading `heading_rad`.
    pub fn attitude(&self, heading_rad: f64) -> Quat {
        quat_from_euler(self.roll_rad, self.pitch_rad, heading_rad)
    }

    /// The contact input of the vehicle at rest at `north_m`, `east_m`, heading
    /// `heading_rad`, over the ground plane at `ground_down_m`.
    pub fn input(
        &self,
        north_m: f64,
        east_m: f64,
        ground_down_m: f64,
        heading_rad: f64,
    ) -> ContactInput {
        ContactInput {
            position_ned_m: Vec3::new(north_m, east_m, ground_down_m - self.height_agl_m),
            ground_down_m,
            attitude: self.attitude(heading_rad),
            velocity_b: Vec3::zeros(),
            omega_b: Vec3::zeros(),
        }
    }
}

impl GroundModel {
    /// The pose in which a vehicle of `mass_kg` rests under gravity `g_mps2` (pass the
    /// world's gravity at the start point, along the local vertical) on its contacts' springs
    /// with zero net force and moment (module documentation).
    ///
    /// The rest pose is the minimum of the potential energy
    /// `U(h, theta, phi) = W h + sum k_i d_i^2 / 2` (CG height h, pitch, roll; heading does not
    /// enter), whose gradient `(W - sum N_i, sum N_i dp_i,z/dtheta, sum N_i dp_i,z/dphi)`
    /// vanishes exactly where the weight is carried with zero moment. It is found by
    /// descending from the level pose (a modified Newton method with a line search on U and
    /// at most 0.05 rad per iteration), which is what setting the vehicle down level and
    /// letting it settle does: a vehicle whose CG is behind its main wheels tips back onto
    /// its tail skid, not forward into a far-away pose. Error if the descent leaves +-60 deg
    /// of pitch or roll (the vehicle falls over: the CG is not over the polygon of its
    /// contacts), does not converge, or ends in an unstable balance (Hessian of U not
    /// positive definite).
    pub fn rest_pose(&self, mass_kg: f64, g_mps2: f64) -> Result<RestPose, ValidationError> {
        let fail = |msg: String| Err(ValidationError::new("ground.contacts", msg));
        let weight = mass_kg * g_mps2;
        if !(weight.is_finite() && weight > 0.0) {
            return fail(format!(
                "rest pose needs a finite weight > 0 (mass {mass_kg} kg, g {g_mps2} m/s^2)"
            ));
        }
        let contacts = &self.contacts[..self.contacts.len().min(MAX_CONTACTS)];
        if contacts.is_empty() {
            return fail("no contacts to rest on".to_string());
        }
        let length = contacts
            .iter()
            .map(|c| c.position_b.norm())
            .fold(0.0, f64::max)
            .max(1e-3);

        // Start level, at the height where the springs carry the weight (bisection).
        let top_z = contacts
            .iter()
            .map(|c| c.position_b.z)
            .fold(f64::MIN, f64::max);
        let k_top = contacts
            .iter()
            .filter(|c| c.position_b.z == top_z)
            .map(|c| c.stiffness_npm)
            .sum::<f64>();
        let load = |h: f64| {
            contacts
                .iter()
                .map(|c| c.stiffness_npm * (c.position_b.z - h).max(0.0))
                .sum::<f64>()
                - weight
        };
        let (mut lo, mut hi) = (top_z - weight / k_top, top_z);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if load(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let mut x = Vector3::new(0.5 * (lo + hi), 0.0, 0.0);

        // Scaled gradient: force / W and moments / (W L), so all three are comparable.
        let scale = Vector3::new(
            1.0 / weight,
            1.0 / (weight * length),
            1.0 / (weight * length),
        );
        let gradient = |x: &Vector3<f64>| self.energy(x, weight).1.component_mul(&scale);
        // Hessian of the scaled energy by central differences of the analytic gradient.
        let hessian = |x: &Vector3<f64>| {
            let mut hess = Matrix3::zeros();
            for j in 0..3 {
                let step = if j == 0 { 1e-7 * length } else { 1e-7 };
                let mut xp = *x;
                let mut xm = *x;
                xp[j] += step;
                xm[j] -= step;
                hess.set_column(j, &((gradient(&xp) - gradient(&xm)) / (2.0 * step)));
            }
            (hess + hess.transpose()) * 0.5
        };
        const TOLERANCE: f64 = 1e-13;
        const MAX_ANGLE_RAD: f64 = 1.05;
        let mut iterations = 0;
        let mut g = gradient(&x);
        while g.amax() > TOLERANCE && iterations < 500 {
            iterations += 1;
            let hess = hessian(&x);
            // Modified Newton: shift the Hessian until it is positive definite (on a
            // plateau where the vehicle tips, this turns the step into steepest descent).
            let diag_max = hess.diagonal().amax().max(1e-12);
            let mut shift = 0.0;
            let mut step = loop {
                let shifted = hess + Matrix3::identity() * shift;
                if let Some(chol) = shifted.cholesky() {
                    break -chol.solve(&g);
                }
                shift = if shift == 0.0 {
                    1e-10 * diag_max
                } else {
                    shift * 10.0
                };
                if shift > 1e12 * diag_max {
                    break -g;
                }
            };
            let largest = (step[0].abs() / length)
                .max(step[1].abs())
                .max(step[2].abs());
            if largest > 0.05 {
                step *= 0.05 / largest;
            }
            // Backtracking line search on the energy (Armijo).
            let u0 = self.energy(&x, weight).0;
            let slope = self.energy(&x, weight).1.dot(&step);
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..60 {
                let xn = x + step * t;
                let un = self.energy(&xn, weight).0;
                if un <= u0 + 1e-4 * t * slope || (un - u0).abs() <= 1e-15 * weight * length {
                    x = xn;
                    accepted = true;
                    break;
                }
                t *= 0.5;
            }
            if !accepted || x[1].abs() > MAX_ANGLE_RAD || x[2].abs() > MAX_ANGLE_RAD {
                break;
            }
            g = gradient(&x);
        }
        let converged = g.amax() <= 1e-9 && x.iter().all(|v| v.is_finite());
        if !converged || x[1].abs() > MAX_ANGLE_RAD || x[2].abs() > MAX_ANGLE_RAD {
            return fail(format!(
                "the vehicle cannot rest on its contacts: set down level it tips beyond \
                 {:.0} deg or finds no pose where the springs carry the weight with zero \
                 moment (is the CG over the polygon of the gear?); pitch {:.1} deg, roll \
                 {:.1} deg, residual {:.1e} of the weight",
                MAX_ANGLE_RAD.to_degrees(),
                x[1].to_degrees(),
                x[2].to_degrees(),
                g.amax()
            ));
        }
        // A stable rest is a minimum of U: positive definite Hessian. A symmetric vehicle on
        // two wheels in line balances at roll 0, but on a maximum of U in roll.
        if hessian(&x).cholesky().is_none() {
            return fail(format!(
                "the vehicle cannot rest on its contacts: it balances at pitch {:.1} deg, \
                 roll {:.1} deg, but unstably (the least push tips it over); expected \
                 contacts around the CG",
                x[1].to_degrees(),
                x[2].to_degrees()
            ));
        }
        let (_, _, normal_forces_n, compressions_m) = self.energy(&x, weight);
        Ok(RestPose {
            height_agl_m: x[0],
            pitch_rad: x[1],
            roll_rad: x[2],
            normal_forces_n,
            compressions_m,
            iterations,
        })
    }

    /// Potential energy `U = W h + sum k d^2 / 2` at CG height `x[0]`, pitch `x[1]`, roll
    /// `x[2]` (heading 0), its gradient `(W - sum N, sum N dp_z/dtheta, sum N dp_z/dphi)`,
    /// and the spring forces and compressions. With C = Ry(theta) Rx(phi), a contact's depth
    /// below the CG is `p_z = -sin(theta) x + cos(theta) sin(phi) y + cos(theta) cos(phi) z`.
    #[allow(clippy::type_complexity)]
    fn energy(
        &self,
        x: &Vector3<f64>,
        weight: f64,
    ) -> (f64, Vector3<f64>, [f64; MAX_CONTACTS], [f64; MAX_CONTACTS]) {
        let (h, theta, phi) = (x[0], x[1], x[2]);
        let (st, ct, sp, cp) = (theta.sin(), theta.cos(), phi.sin(), phi.cos());
        let mut normals = [0.0; MAX_CONTACTS];
        let mut compressions = [0.0; MAX_CONTACTS];
        let mut u = weight * h;
        let mut grad = Vector3::new(weight, 0.0, 0.0);
        for (i, c) in self.contacts.iter().enumerate().take(MAX_CONTACTS) {
            let r = &c.position_b;
            let p_z = -st * r.x + ct * sp * r.y + ct * cp * r.z;
            let d = (p_z - h).max(0.0);
            let n = c.stiffness_npm * d;
            normals[i] = n;
            compressions[i] = d;
            u += 0.5 * n * d;
            grad[0] -= n;
            grad[1] += n * (-ct * r.x - st * sp * r.y - st * cp * r.z);
            grad[2] += n * (ct * cp * r.y - ct * sp * r.z);
        }
        (u, grad, normals, compressions)
    }
}

#[cfg(test)]
mod tests {
    use super::super::G0_MPS2;
    use super::super::testing::three_point;
    use super::*;

    /// The rest pose rests on the analytic gradient of U: it must match central
    /// differences of U (step 1e-6: truncation ~1e-12, rounding ~1e-10 of the gradient) at a
    /// pose with all three wheels compressed, rolled and pitched.
    #[test]
    fn energy_gradient_matches_finite_differences() {
        let model = three_point();
        let w = 2.5 * G0_MPS2;
        let x = Vector3::new(0.12, 0.03, -0.02);
        let (_, grad, normals, _) = model.energy(&x, w);
        assert!(normals[..3].iter().all(|&n| n > 0.0));
        for j in 0..3 {
            let h = 1e-6;
            let (mut xp, mut xm) = (x, x);
            xp[j] += h;
            xm[j] -= h;
            let fd = (model.energy(&xp, w).0 - model.energy(&xm, w).0) / (2.0 * h);
            assert!(
                (fd - grad[j]).abs() < 1e-6 * w,
                "d/dx{j}: {fd} vs {}",
                grad[j]
            );
        }
    }
}
