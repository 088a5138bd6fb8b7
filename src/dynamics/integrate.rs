//! Fixed-step integrators: RK4 (default), second-order Adams-Bashforth and forward Euler.
//!
//! May use: the rest of [`crate::dynamics`] (the state vector); nothing above physics.
//!
//! They advance any `x' = f(t, x)` and know nothing about flight. The Adams-Bashforth method
//! (the classic flight-simulator choice, one derivative evaluation per step) needs the
//! previous derivative; its first step after a (re)start is a Heun (RK2) step, which keeps
//! the method's global order 2.

use super::state::StateVector;
use serde::Deserialize;

/// Integration method, selectable per scenario (`integrator = "rk4" | "ab2" | "euler"`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Classic fourth-order Runge-Kutta: four evaluations, global error O(dt^4).
    #[default]
    Rk4,
    /// Adams-Bashforth 2: x+ = x + dt (3/2 f_n - 1/2 f_n-1), global error O(dt^2).
    Ab2,
    /// Forward Euler, global error O(dt). For comparison only.
    Euler,
}

/// A fixed-step integrator with the history a multistep method needs.
#[derive(Clone, Debug)]
pub struct Integrator {
    method: Method,
    previous_derivative: Option<StateVector>,
}

impl Integrator {
    pub fn new(method: Method) -> Self {
        Integrator {
            method,
            previous_derivative: None,
        }
    }

    pub fn method(&self) -> Method {
        self.method
    }

    /// Forget the history (after a reset of the state, e.g. a teleport to home).
    pub fn reset(&mut self) {
        self.previous_derivative = None;
    }

    /// Advance `x` at time `t` by `dt` with the derivative function `f(t, x)`. Inlined into
    /// its caller, so that the derivative function can inline into the stages.
    #[inline(always)]
    pub fn step<F>(&mut self, t: f64, x: &StateVector, dt: f64, mut f: F) -> StateVector
    where
        F: FnMut(f64, &StateVector) -> StateVector,
    {
        match self.method {
            Method::Euler => x + f(t, x) * dt,
            Method::Rk4 => {
                let k1 = f(t, x);
                let k2 = f(t + 0.5 * dt, &(x + k1 * (0.5 * dt)));
                let k3 = f(t + 0.5 * dt, &(x + k2 * (0.5 * dt)));
                let k4 = f(t + dt, &(x + k3 * dt));
                x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0)
            }
            Method::Ab2 => {
                let fn0 = f(t, x);
                let next = match self.previous_derivative {
                    Some(fp) => x + (fn0 * 1.5 - fp * 0.5) * dt,
                    None => {
                        // Heun start-up step
                        let pred = x + fn0 * dt;
                        let f1 = f(t + dt, &pred);
                        x + (fn0 + f1) * (0.5 * dt)
                    }
                };
                self.previous_derivative = Some(fn0);
                next
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x' = -x on every component; exact solution x0 e^-t.
    fn decay_error(method: Method, dt: f64) -> f64 {
        let mut integ = Integrator::new(method);
        let mut x = StateVector::from_element(1.0);
        let n = (1.0 / dt).round() as usize;
        for i in 0..n {
            x = integ.step(i as f64 * dt, &x, dt, |_, y| -y);
        }
        (x[0] - (-1.0f64).exp()).abs()
    }

    fn observed_order(method: Method) -> f64 {
        (decay_error(method, 0.01) / decay_error(method, 0.005)).log2()
    }

    #[test]
    fn euler_is_first_order() {
        assert!((observed_order(Method::Euler) - 1.0).abs() < 0.05);
    }

    #[test]
    fn ab2_is_second_order_with_its_startup_step() {
        assert!((observed_order(Method::Ab2) - 2.0).abs() < 0.1);
    }

    #[test]
    fn rk4_is_fourth_order() {
        assert!((observed_order(Method::Rk4) - 4.0).abs() < 0.1);
    }
}
