//! The engine of a power-driven propeller ("power mode", [`super::shaft`]): its torque
//!
//! `Q_e = min(P(w', u) / w', max_torque_nm)` with `w' = max(w, 1 rad/s)`,
//! `P(w, u) = P_full(w) (f_idle + (1 - f_idle) h(u))` when armed, 0 disarmed,
//!
//! with `P_full` = `max_power_w` (constant: an electric drive as UMN's Ultra Stick model,
//! `Propulsion_Lib.mdl`, where the throttle sets the shaft power) or the `power_curve` over
//! the shaft speed (linear, held at its ends: e.g. power proportional to speed, constant
//! torque, a piston engine at a fixed manifold pressure, whose air and fuel flow, and so
//! power, scale with rpm: JSBSim `FGPiston.cpp` `doAirFlow`, `doEnginePower`);
//! `f_idle` = `idle_power_fraction` (the power at command 0 when armed); `h(u)` = `u`, or
//! the `throttle_curve` over the command (linear, held at its ends). Below 1 rad/s the
//! torque is held at its value at 1 rad/s (UMN's own speed saturation in
//! `Propulsion_Lib.mdl`; so a stopped engine starts, with no starter modelled), which with
//! the optional torque limit (an electric motor's current-limited stall torque) keeps it
//! finite at `w = 0`. The engine never brakes (`Q_e >= 0`).
//!
//! Owns [`Engine`] and the shapes of its curves ([`PowerCurveConfig`],
//! [`ThrottleCurveConfig`]); the propeller that it drives validates its keys
//! ([`super::propeller`]). May use: [`super::table`]; nothing above physics.

use super::table::Table;
use serde::Deserialize;

/// A propeller's full-command shaft power over its speed,
/// `{ speed_radps = [...], value_w = [...] }`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowerCurveConfig {
    /// Shaft speeds, rad/s, strictly increasing, >= 0.
    pub speed_radps: Vec<f64>,
    /// Shaft power at command 1, W, >= 0.
    pub value_w: Vec<f64>,
}

/// The fraction of the full-command power over the command,
/// `{ command = [...], value = [...] }`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThrottleCurveConfig {
    /// Normalised commands, strictly increasing (0..1 is what the actuators send).
    pub command: Vec<f64>,
    /// Fraction of the full-command power, >= 0.
    pub value: Vec<f64>,
}

/// The engine of a power-mode propeller (module documentation).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Engine {
    pub(super) full_power: FullPower,
    pub(super) idle_fraction: f64,
    pub(super) throttle: Option<Table>,
    /// N m; infinite when not given.
    pub(super) max_torque_nm: f64,
}

/// The shaft power at command 1: the same at every speed, or over the speed.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum FullPower {
    Constant(f64),
    Curve(Table),
}

/// Below this speed the engine torque is held at its value here, P(1 rad/s) / (1 rad/s):
/// UMN's speed saturation at 1 rad/s (`Propulsion_Lib.mdl`); JSBSim's `FGPropeller`
/// divides by 1 below 0.01 rad/s.
const MIN_ENGINE_SPEED_RADPS: f64 = 1.0;

impl Engine {
    /// Engine torque `Q_e(w, u)`, N m, >= 0, finite for finite `w` (module documentation).
    pub(super) fn torque(&self, w: f64, command: f64, armed: bool) -> f64 {
        if !armed {
            return 0.0;
        }
        self.torque_slope(w, self.power_fraction(command, armed)).0
    }

    /// The share of full power at `command`, `f_idle + (1 - f_idle) h(u)`; 0 disarmed.
    pub(super) fn power_fraction(&self, command: f64, armed: bool) -> f64 {
        if !armed {
            return 0.0;
        }
        let h = match &self.throttle {
            Some(t) => t.eval(command),
            None => command,
        };
        self.idle_fraction + (1.0 - self.idle_fraction) * h
    }

    /// Engine torque at `w` with the power share `fraction` ([`Engine::power_fraction`]),
    /// and its slope `dQ_e/dw` (0 where the torque is held: below the speed floor, at the
    /// torque limit, at 0).
    pub(super) fn torque_slope(&self, w: f64, fraction: f64) -> (f64, f64) {
        // Below the floor the torque is held at its value there (no division by ~0).
        let held = !(w > MIN_ENGINE_SPEED_RADPS);
        let w = w.max(MIN_ENGINE_SPEED_RADPS);
        let (full, full_slope) = match &self.full_power {
            FullPower::Constant(p) => (*p, 0.0),
            FullPower::Curve(t) => t.eval_slope(w),
        };
        let q = fraction * full / w;
        let torque = q.min(self.max_torque_nm).max(0.0);
        let slope = if held || torque != q {
            0.0
        } else {
            fraction * (full_slope - full / w) / w
        };
        (torque, slope)
    }
}
