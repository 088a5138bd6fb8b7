//! The shaft of a power-driven propeller ("power mode": `max_power_w` or `power_curve`
//! given). A fixed-pitch propeller on a piston engine or an electric motor does not hold
//! its speed: at a given throttle the speed settles where the engine's torque equals the
//! propeller's, so when the airspeed rises the propeller unloads, speeds up, and its thrust
//! falls much less than at constant speed (a speed command makes dT/dV far too negative and
//! over-damps the phugoid). The propeller's speed follows the shaft equation (as JSBSim's
//! `FGPropeller::Calculate`: the excess torque, `PowerAvailable / omega` there, accelerates
//! the engine and propeller inertia `Ixx`)
//!
//! `I_r dw/dt = Q_e(w, u) - Q_p(w, V, rho)`, `Q_p = CP(J) rho n^2 D^5 / (2 pi)`,
//!
//! with the engine torque `Q_e` of [`super::engine`]. The shaft never turns backwards
//! (`w >= 0`). The rotor inertia `rotor_inertia_kgm2` (> 0) is required; `max_speed_radps`,
//! `idle_speed_radps` and `time_constant_s` do not apply. The state's `value` is the speed,
//! its `target` the command `u` (0 disarmed). CP at `J = 0` must be > 0 (so the static
//! propeller absorbs power and the speed is bounded).
//!
//! * **Integration** ([`super::Propulsor::advance_at`], once per step, the flight condition
//!   held over it): backward (implicit) Euler in equal substeps,
//!   `w1 = w0 + h (Q_e(w1) - Q_p(w1)) / I_r`, each solved for `w1 >= 0` by Newton's method
//!   from `w0` with the torques' analytic slopes (the tables are piecewise linear), to
//!   1e-13 relative; where Newton is not safe (a non-positive slope, an iterate beyond 0 or
//!   on the wrong side of `w0`, no convergence in 12 iterations) by bracketing from `w0`
//!   outwards and the Illinois secant. It is L-stable, so it neither oscillates nor
//!   overshoots the equilibrium whatever the ratio of the step to the shaft's time constant
//!   `tau = I_r / (dQ_p/dw - dQ_e/dw)` (0.17 s for the Ultra Stick's 1.3e-4 kg m^2 at its
//!   cruise, 0.75 s for the Cessna's); its error in `tau` is `h / (2 tau)`. The substeps
//!   are as long as keeps that error at 0.3 % with `tau` from the slopes at the step's
//!   start, but no shorter than 1 ms (1 ms is 0.3 % at the Ultra Stick's 0.17 s; the
//!   Cessna's 0.75 s allows 4.5 ms, one substep of a 1/250 s step).
//! * **Equilibrium** ([`super::Propulsor::steady_state_at`]): the lowest speed at which the
//!   torques balance, `Q_e = Q_p` (the one a propeller spinning up from rest reaches):
//!   scanned upward from 1e-3 rad/s by doubling, then bisected to 1e-13 relative. With no
//!   engine torque it is a windmilling speed where the table's CP crosses zero, or 0 (the
//!   stopped propeller, itself an equilibrium: it has no torque). It depends on the
//!   airspeed and density, which [`super::Propulsor::steady_state`] does not have: the
//!   state it returns is *quasi-static* (`quasi_static = true`):
//!   [`super::Propulsor::wrench`] then uses the equilibrium at the flight condition it is
//!   given (so trim and linearisations evaluated through it hold the propeller at its
//!   equilibrium speed at every perturbed state, as the reference linearisations of
//!   docs/linear-modes.md hold it), and the first [`super::Propulsor::advance_at`] starts the shaft equation
//!   from that equilibrium. [`super::Propulsor::advance`], which has no flight condition,
//!   keeps the state quasi-static (the propeller's speed lag is then left out, as
//!   `electric_prop` leaves it out).
//!
//! Owns the solves on [`Propeller`] with its [`Engine`]. May use: the engine, the propeller
//! and the root finders of [`super::roots`]; nothing above physics.

use super::engine::Engine;
use super::propeller::Propeller;
use super::roots::{bisect, illinois};

/// Relative tolerance of the shaft-speed solves (Newton's last step, the bracket's width).
const SHAFT_SOLVE_TOLERANCE: f64 = 1e-13;

/// Newton iterations of one shaft-speed substep before it falls back to bracketing.
const NEWTON_MAX_ITERATIONS: usize = 12;

/// Error in the shaft's time constant, `h / (2 tau)`, that sets the substep of the implicit
/// shaft-speed update: 0.3 %, the error of a 1 ms substep at the Ultra Stick's cruise
/// `tau` of 0.17 s.
const SHAFT_TAU_ERROR: f64 = 3e-3;

/// The substep is never shorter than this, s (a faster shaft is integrated with a larger
/// error in `tau`, still stable).
const MIN_SHAFT_SUBSTEP_S: f64 = 1e-3;

/// At most this many substeps per step (a step longer than 1 s uses longer substeps, still
/// stable: backward Euler is L-stable).
const MAX_SHAFT_SUBSTEPS: f64 = 1000.0;

/// The equilibrium scan starts here, rad/s, and doubles this many times at most
/// (1e-3 * 2^50 = 1.1e12 rad/s, where the scan stops and returns its top).
const EQUILIBRIUM_SCAN_START_RADPS: f64 = 1e-3;
const EQUILIBRIUM_SCAN_DOUBLINGS: usize = 50;

impl Propeller {
    /// The speed after `dt_s` seconds (finite, > 0) of the shaft equation from `w0` with
    /// the command `target` (`u`) held, at the axial inflow `v` and the density `rho`
    /// (finite, not negative): backward Euler in substeps sized by the shaft's time
    /// constant (module documentation). A substep that overflows (an absurd step, dt ~ 1e300) ends it at the
    /// last finite speed.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn integrate(
        &self,
        engine: &Engine,
        w0: f64,
        target: f64,
        armed: bool,
        dt_s: f64,
        v: f64,
        rho: f64,
    ) -> f64 {
        let mut w = w0;
        let fraction = engine.power_fraction(target, armed);
        let at_w0 = self.net_torque_slope(engine, fraction, w0, v, rho);
        let substeps = (dt_s / self.longest_substep(at_w0.1))
            .ceil()
            .clamp(1.0, MAX_SHAFT_SUBSTEPS);
        let h = dt_s / substeps;
        let mut at_w = Some(at_w0);
        for _ in 0..substeps as usize {
            let at = at_w.unwrap_or_else(|| self.net_torque_slope(engine, fraction, w, v, rho));
            let (next, at_next) =
                self.implicit_step(engine, w, target, armed, fraction, at, v, rho, h);
            if !next.is_finite() {
                break; // an absurd step (dt ~ 1e300) overflowed: keep the last finite speed
            }
            w = next;
            at_w = at_next;
        }
        w
    }

    /// The longest backward-Euler substep, s, at the net torque slope `slope`
    /// (`dQ_e/dw - dQ_p/dw`, N m s/rad) at the step's start: the one whose error in the
    /// shaft's time constant, `h / (2 tau)` with `tau = I_r / -slope`, is
    /// [`SHAFT_TAU_ERROR`], but never shorter than 1 ms (where the slope is not negative,
    /// so `tau` is undefined, or the shaft is faster than 0.17 s, 1 ms itself).
    fn longest_substep(&self, slope: f64) -> f64 {
        let accurate = 2.0 * SHAFT_TAU_ERROR * self.inertia / -slope;
        if slope < 0.0 && accurate > MIN_SHAFT_SUBSTEP_S {
            accurate
        } else {
            MIN_SHAFT_SUBSTEP_S
        }
    }

    /// Net shaft torque `Q_e - Q_p`, N m.
    fn excess_torque(&self, e: &Engine, w: f64, u: f64, armed: bool, v: f64, rho: f64) -> f64 {
        e.torque(w, u, armed) - self.thrust_torque(w, v, rho).1
    }

    /// Net shaft torque `Q_e - Q_p` at `w` with the power share `fraction`
    /// ([`Engine::power_fraction`]), and its slope.
    fn net_torque_slope(&self, e: &Engine, fraction: f64, w: f64, v: f64, rho: f64) -> (f64, f64) {
        let (qe, dqe) = e.torque_slope(w, fraction);
        let (qp, dqp) = self.shaft_torque_slope(w, v, rho);
        (qe - qp, dqe - dqp)
    }

    /// The backward-Euler root by Newton's method from `w0` on
    /// `g(w) = w - w0 - k (Q_e(w) - Q_p(w))` with its analytic slope, given the net torque
    /// and its slope at `w0`: the first iterate whose Newton correction is below 1e-13
    /// relative (the bracket's own tolerance), with the net torque there (the next
    /// substep starts from it): one or two torque evaluations where bracketing takes a
    /// dozen. Safeguarded: `None` (the caller brackets instead) when the slope is not
    /// positive, an iterate leaves `w >= 0` or the side of `w0` where the root lies (the
    /// sign of `g(w0)` says which), or no correction gets that small within 12 iterations
    /// (a table breakpoint between the iterates can make Newton cycle).
    #[allow(clippy::too_many_arguments)]
    fn newton_step(
        &self,
        e: &Engine,
        fraction: f64,
        w0: f64,
        at_w0: (f64, f64),
        k: f64,
        v: f64,
        rho: f64,
    ) -> Option<(f64, (f64, f64))> {
        let g0 = -(k * at_w0.0);
        let (mut w, mut at) = (w0, at_w0);
        for _ in 0..NEWTON_MAX_ITERATIONS {
            let g = w - w0 - k * at.0;
            let dg = 1.0 - k * at.1;
            if !(dg > 0.0) {
                return None;
            }
            let correction = g / dg;
            if correction.abs() <= SHAFT_SOLVE_TOLERANCE * w {
                return Some((w, at));
            }
            let next = w - correction;
            let right_side = if g0 < 0.0 { next > w0 } else { next < w0 };
            if !(next >= 0.0 && right_side) {
                return None;
            }
            w = next;
            at = self.net_torque_slope(e, fraction, w, v, rho);
        }
        None
    }

    /// The lowest speed >= 0 at which `Q_e = Q_p` (module documentation): a doubling scan
    /// from 1e-3 rad/s for the first speed where the net torque is no longer positive, then
    /// bisection. NaN for a non-finite inflow or density.
    pub(super) fn equilibrium(&self, e: &Engine, u: f64, armed: bool, v: f64, rho: f64) -> f64 {
        if !(v.is_finite() && rho.is_finite()) {
            return f64::NAN;
        }
        let rho = rho.max(0.0);
        let f = |w: f64| self.excess_torque(e, w, u, armed, v, rho);
        let mut lo = EQUILIBRIUM_SCAN_START_RADPS;
        if !(f(lo) > 0.0) {
            return 0.0;
        }
        for _ in 0..EQUILIBRIUM_SCAN_DOUBLINGS {
            let hi = 2.0 * lo;
            if !(f(hi) > 0.0) {
                return bisect(f, lo, hi);
            }
            lo = hi;
        }
        lo
    }

    /// One backward-Euler step of `I dw/dt = Q_e - Q_p` over `h` seconds from `w0`: the
    /// root `w1 >= 0` of `g(w) = w - w0 - (h / I) (Q_e(w) - Q_p(w))`, bracketed from `w0`
    /// outwards (so it is the root next to `w0`), then bisected. `g(0) <= 0` always
    /// (`Q_p(0) = 0`, `Q_e >= 0`), so a root in `[0, ...)` exists.
    /// `fraction` is `e.power_fraction(u, armed)`, the same for every substep of a step,
    /// `at_w0` the net torque and its slope at `w0` ([`Propeller::net_torque_slope`]).
    /// Returns the new speed, with the net torque and slope there when the solve has them.
    #[allow(clippy::too_many_arguments)]
    fn implicit_step(
        &self,
        e: &Engine,
        w0: f64,
        u: f64,
        armed: bool,
        fraction: f64,
        at_w0: (f64, f64),
        v: f64,
        rho: f64,
        h: f64,
    ) -> (f64, Option<(f64, f64)>) {
        let k = h / self.inertia;
        let g0 = -(k * at_w0.0);
        if g0 == 0.0 || !g0.is_finite() {
            return (w0, Some(at_w0));
        }
        if let Some((w, at)) = self.newton_step(e, fraction, w0, at_w0, k, v, rho) {
            return (w, Some(at));
        }
        (self.bracketed_step(e, w0, u, armed, g0, k, v, rho), None)
    }

    /// [`Propeller::implicit_step`] by bracketing: `g(w0) = g0`, `k = h / I`.
    #[allow(clippy::too_many_arguments)]
    fn bracketed_step(
        &self,
        e: &Engine,
        w0: f64,
        u: f64,
        armed: bool,
        g0: f64,
        k: f64,
        v: f64,
        rho: f64,
    ) -> f64 {
        let g = |w: f64| w - w0 - k * self.excess_torque(e, w, u, armed, v, rho);
        // First try the explicit step's size, then double it.
        let mut step = g0.abs().max(1e-9 * w0.max(1.0));
        if g0 < 0.0 {
            // accelerating: the root is above w0
            let mut lo = w0;
            for _ in 0..200 {
                let hi = w0 + step;
                if !(g(hi) < 0.0) {
                    return illinois(|w| -g(w), lo, hi);
                }
                lo = hi;
                step *= 2.0;
            }
            lo
        } else {
            // decelerating: the root is below w0, at worst 0 (g(0) <= 0)
            let mut hi = w0;
            loop {
                let lo = w0 - step;
                if lo <= 0.0 {
                    return if g(0.0) >= 0.0 {
                        0.0
                    } else {
                        illinois(|w| -g(w), 0.0, hi)
                    };
                }
                if !(g(lo) > 0.0) {
                    return illinois(|w| -g(w), lo, hi);
                }
                hi = lo;
                step *= 2.0;
            }
        }
    }
}
