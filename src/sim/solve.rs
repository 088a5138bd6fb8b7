//! A small damped least-squares (Levenberg-Marquardt) solver with a finite-difference
//! Jacobian, for trim and static-equilibrium problems of a handful of unknowns.
//!
//! May use: nothing else in the crate.
//!
//! Under-determined problems (more unknowns than independent residuals, e.g. two ailerons
//! for one roll equation) converge to the solution nearest the start, which is what a trim
//! wants: symmetric surfaces stay symmetric. An unknown the descent presses against its
//! bound is held there while the others move.

use nalgebra::{DMatrix, DVector};

/// Outcome of a solve.
#[derive(Clone, Debug)]
pub struct Solution {
    pub x: Vec<f64>,
    /// Euclidean norm of the scaled residual at `x`.
    pub residual_norm: f64,
    pub iterations: usize,
    pub converged: bool,
}

/// Minimise |f(x)|^2 from `x0`. `lower`/`upper` bound every unknown; `tolerance` is on the
/// residual norm.
pub fn least_squares<F>(
    mut f: F,
    x0: &[f64],
    lower: &[f64],
    upper: &[f64],
    tolerance: f64,
    max_iter: usize,
) -> Solution
where
    F: FnMut(&[f64]) -> Vec<f64>,
{
    let n = x0.len();
    let clamp = |x: &mut DVector<f64>| {
        for i in 0..n {
            x[i] = x[i].clamp(lower[i], upper[i]);
        }
    };
    let mut x = DVector::from_column_slice(x0);
    clamp(&mut x);
    let eval = |f: &mut F, x: &DVector<f64>| DVector::from_vec(f(x.as_slice()));
    let mut r = eval(&mut f, &x);
    let m = r.len();
    let mut cost = r.norm_squared();
    let mut lambda = 1e-3;
    let mut iterations = 0;
    while iterations < max_iter && cost.sqrt() > tolerance && cost.is_finite() {
        iterations += 1;
        // forward-difference Jacobian
        let mut jac = DMatrix::zeros(m, n);
        for j in 0..n {
            // step inward at an upper bound, so the model is never evaluated outside it
            let h0 = 1e-6 * (1.0 + x[j].abs());
            let h = if x[j] + h0 > upper[j] { -h0 } else { h0 };
            let mut xp = x.clone();
            xp[j] += h;
            let rp = eval(&mut f, &xp);
            for i in 0..m {
                jac[(i, j)] = (rp[i] - r[i]) / h;
            }
        }
        let jt = jac.transpose();
        let jtj = &jt * &jac;
        let g = &jt * &r;
        // an unknown on a bound that the descent direction -g pushes out of it is held there
        // for this step (the active set of projected Newton methods, Kelley, *Iterative
        // Methods for Optimization*, SIAM 1999, sec. 5.5): the others take the step of the
        // reduced problem, where a full step clamped afterwards would leave a narrow valley
        let held: Vec<bool> = (0..n)
            .map(|i| (x[i] <= lower[i] && g[i] > 0.0) || (x[i] >= upper[i] && g[i] < 0.0))
            .collect();
        let mut rhs = -&g;
        let mut improved = false;
        for _ in 0..20 {
            let mut a = jtj.clone();
            for i in 0..n {
                a[(i, i)] += lambda * (1.0 + jtj[(i, i)]);
            }
            for i in (0..n).filter(|&i| held[i]) {
                a.row_mut(i).fill(0.0);
                a.column_mut(i).fill(0.0);
                a[(i, i)] = 1.0;
                rhs[i] = 0.0;
            }
            let Some(step) = a.lu().solve(&rhs) else {
                lambda *= 10.0;
                continue;
            };
            let mut xn = &x + step;
            clamp(&mut xn);
            let rn = eval(&mut f, &xn);
            let cn = rn.norm_squared();
            if cn.is_finite() && cn < cost {
                x = xn;
                r = rn;
                cost = cn;
                lambda = (lambda * 0.3).max(1e-12);
                improved = true;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    Solution {
        x: x.as_slice().to_vec(),
        residual_norm: cost.sqrt(),
        iterations,
        converged: cost.sqrt() <= tolerance,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_nonlinear_square_system() {
        // x^2 + y^2 = 4, x = y  ->  x = y = sqrt(2)
        let s = least_squares(
            |v| vec![v[0] * v[0] + v[1] * v[1] - 4.0, v[0] - v[1]],
            &[1.0, 0.5],
            &[-10.0, -10.0],
            &[10.0, 10.0],
            1e-12,
            100,
        );
        assert!(s.converged);
        assert!((s.x[0] - 2f64.sqrt()).abs() < 1e-9 && (s.x[1] - 2f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn an_underdetermined_problem_keeps_the_symmetric_solution() {
        // a + b = 1 from a = b = 0: the nearest solution is a = b = 0.5
        let s = least_squares(
            |v| vec![v[0] + v[1] - 1.0],
            &[0.0, 0.0],
            &[-1.0, -1.0],
            &[1.0, 1.0],
            1e-10,
            100,
        );
        assert!(s.converged);
        assert!((s.x[0] - 0.5).abs() < 1e-6 && (s.x[1] - 0.5).abs() < 1e-6);
    }

    /// A hexarotor's hover balance with rotor 0 dead (airframes/hexax.toml's positions and
    /// constants, commands u -> thrust 8.155e-6 (100 + 1500 u)^2 N): lift, roll, pitch and yaw
    /// over five commands. Roll and yaw together press rotor 1 (opposite the dead one) onto
    /// its bound 0, and the rest of the solution lies along a narrow valley (the other four
    /// at 0.72, 0.73, 0.21, 0.25, far from the start). Holding rotor 1 on its bound, the
    /// others walk it in a few tens of steps; stepping all five and clamping rotor 1 after
    /// stalls at a residual of 0.56 within the 200 iterations.
    #[test]
    fn an_unknown_pressed_on_its_bound_lets_the_others_walk_a_narrow_valley() {
        let pos = [
            (0.003482, 0.242705),
            (0.003482, -0.242705),
            (0.216757, -0.119762),
            (-0.204035, 0.122762),
            (0.216757, 0.119762),
            (-0.204035, -0.122762),
        ];
        let spin = [-1.0, 1.0, -1.0, 1.0, 1.0, -1.0];
        let balance = |u: &[f64]| {
            let mut r = [-26.28, 0.0, 0.0, 0.0];
            for (k, &uk) in u.iter().enumerate() {
                let i = k + 1;
                let t = 8.155e-6 * (100.0 + 1500.0 * uk).powi(2);
                r[0] += t;
                r[1] -= pos[i].1 * t;
                r[2] += pos[i].0 * t;
                r[3] += spin[i] * 0.06 * t;
            }
            vec![r[0] / 2.68, r[1] / 0.0355, r[2] / 0.036, r[3] / 0.035]
        };
        let s = least_squares(balance, &[0.5; 5], &[0.0; 5], &[1.0; 5], 1e-7, 200);
        assert!(s.converged, "{s:?}");
        assert_eq!(s.x[0], 0.0);
        assert!(s.x[1] > 0.7 && s.x[3] < 0.3, "{:?}", s.x);
    }

    #[test]
    fn bounds_are_respected() {
        let s = least_squares(|v| vec![v[0] - 5.0], &[0.0], &[0.0], &[1.0], 1e-10, 50);
        assert!(!s.converged);
        assert!(s.x[0] <= 1.0);
    }
}
