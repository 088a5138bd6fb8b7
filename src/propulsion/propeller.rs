//! `kind = "propeller"`: a fixed-pitch propeller from thrust and power coefficients over
//! the advance ratio `J = V / (n D)` (`n` rev/s, `V = v_p . a`, the inflow along the axis),
//! linearly interpolated and held at the table ends: `T = CT(J) rho n^2 D^4`,
//! `P = CP(J) rho n^3 D^5`, `Q = P / (2 pi n) = CP rho n^2 D^5 / (2 pi)` (McCormick,
//! *Aerodynamics, Aeronautics and Flight Mechanics*, 2nd ed., sec. 6.2; UIUC propeller
//! database definitions). Below `n = 1e-9` rev/s thrust and torque are zero (no division
//! by `n`). The shaft is driven either by a speed command with the lag of [`super::lag`]
//! or, when `max_power_w` or `power_curve` is given, by an engine's shaft power ("power
//! mode": [`super::engine`] for the engine, [`super::shaft`] for the shaft equation).
//!
//! Owns [`Propeller`] and its aerodynamics; uses [`super::table`], [`super::lag`],
//! [`super::engine`] and the shared [`super::Load`] / [`super::Flow`] of the dispatch.

use super::engine::Engine;
use super::lag::SpeedLag;
use super::table::Table;
use super::{Flow, Load, PropulsorState, Shaft};
use crate::frames::Vec3;
use std::f64::consts::PI;

/// Below this rotation rate (rev/s) a propeller produces nothing (J is undefined).
const MIN_REV_PER_S: f64 = 1e-9;

/// A validated propeller.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Propeller {
    /// Spin sign `s`: +1 ccw, -1 cw.
    pub(super) spin: f64,
    pub(super) diameter_m: f64,
    /// CT over J.
    pub(super) ct: Table,
    /// CP over J.
    pub(super) cp: Table,
    pub(super) drive: Drive,
    /// Propeller (and, in power mode, engine) inertia about the spin axis, kg m^2.
    pub(super) inertia: f64,
}

/// What turns a propeller: a speed command with a lag, or an engine's shaft power.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Drive {
    Speed(SpeedLag),
    Power(Engine),
}

impl Propeller {
    /// Thrust and aerodynamic shaft torque at speed `w` (rad/s) and axial inflow `v`
    /// (module documentation); zero below `n = 1e-9` rev/s.
    #[inline]
    pub(super) fn thrust_torque(&self, w: f64, v: f64, rho: f64) -> (f64, f64) {
        let n = w / (2.0 * PI);
        let d = self.diameter_m;
        if n > MIN_REV_PER_S {
            let j = v / (n * d);
            let (ct, cp) = (self.ct.eval(j), self.cp.eval(j));
            (
                ct * rho * n * n * d.powi(4),
                cp * rho * n * n * d.powi(5) / (2.0 * PI),
            )
        } else {
            (0.0, 0.0)
        }
    }

    /// The aerodynamic shaft torque `Q_p` (as [`Propeller::thrust_torque`]) and its slope
    /// `dQ_p/dw = rho D^5 (2 n CP - CP'(J) V / D) / (2 pi)^2`.
    #[inline]
    pub(super) fn shaft_torque_slope(&self, w: f64, v: f64, rho: f64) -> (f64, f64) {
        let n = w / (2.0 * PI);
        let d = self.diameter_m;
        if n > MIN_REV_PER_S {
            let j = v / (n * d);
            let (cp, cp_slope) = self.cp.eval_slope(j);
            let d5 = d.powi(5);
            (
                cp * rho * n * n * d5 / (2.0 * PI),
                rho * d5 * (2.0 * n * cp - cp_slope * v / d) / (4.0 * PI * PI),
            )
        } else {
            (0.0, 0.0)
        }
    }

    /// Thrust and torque at `state` in `flow`: at the state's speed, or for a quasi-static
    /// power-mode state at the equilibrium speed in `flow` ([`super::shaft`]). The spin
    /// acceleration of the shaft terms is the speed lag's, the shaft equation's, or 0 when
    /// the speed is at its equilibrium (quasi-static).
    #[inline]
    pub(super) fn load(&self, state: &PropulsorState, flow: &Flow) -> Load {
        let (v_axial, rho) = (flow.v_axial, flow.rho);
        let (w, engine) = match &self.drive {
            Drive::Speed(_) => (state.value.max(0.0), None),
            Drive::Power(e) if state.quasi_static => (
                self.equilibrium(e, state.target, state.armed, v_axial, rho),
                None,
            ),
            Drive::Power(e) => (state.value.max(0.0), Some(e)),
        };
        let (thrust, torque) = self.thrust_torque(w, v_axial, rho);
        let w_dot = match (&self.drive, engine) {
            (Drive::Speed(lag), _) => lag.acceleration(state),
            (Drive::Power(_), Some(e)) => {
                (e.torque(w, state.target, state.armed) - torque) / self.inertia
            }
            (Drive::Power(_), None) => 0.0,
        };
        Load {
            force_b: flow.axis * thrust,
            moment_b: Vec3::zeros(),
            thrust_n: thrust,
            torque_nm: torque,
            speed_radps: w,
            current_a: 0.0,
            shaft: Some(Shaft {
                spin: self.spin,
                inertia: self.inertia,
                acceleration: w_dot,
            }),
        }
    }
}
