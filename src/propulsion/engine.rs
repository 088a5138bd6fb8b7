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
//! Owns [`Engine`], the shapes of its curves and the validation of a power-mode
//! propeller's keys; uses [`super::table`], the checks of [`super::validate`] and
//! [`crate::config::ValidationError`].

use super::propeller::{Drive, PropellerConfig};
use super::table::Table;
use super::validate::{non_negative, positive};
use crate::config::ValidationError;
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
    full_power: FullPower,
    idle_fraction: f64,
    throttle: Option<Table>,
    /// N m; infinite when not given.
    max_torque_nm: f64,
}

/// The shaft power at command 1: the same at every speed, or over the speed.
#[derive(Clone, Debug, PartialEq)]
enum FullPower {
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

/// The engine of a power-mode propeller entry `prefix` (and its rotor inertia), validated:
/// `max_power_w` > 0 or a `power_curve` (not both) with speeds >= 0, powers >= 0 and
/// some power > 0; `idle_power_fraction` in 0..1; `throttle_curve` values >= 0; `max_torque_nm` > 0;
/// `rotor_inertia_kgm2` given and > 0; CP(0) > 0; no speed-command keys.
pub(super) fn power_drive(
    cfg: &PropellerConfig,
    prefix: &str,
    cp: &Table,
) -> Result<(Drive, f64), ValidationError> {
    let k = |key: &str| format!("{prefix}.{key}");
    for (key, given) in [
        ("max_speed_radps", cfg.max_speed_radps.is_some()),
        ("idle_speed_radps", cfg.idle_speed_radps.is_some()),
        ("time_constant_s", cfg.time_constant_s.is_some()),
    ] {
        if given {
            return Err(ValidationError::new(
                k(key),
                format!(
                    "`{key}` does not apply to a power-driven propeller (max_power_w or \
                     power_curve given): its speed follows from the torque balance"
                ),
            ));
        }
    }
    let full_power = match (cfg.max_power_w, &cfg.power_curve) {
        (Some(_), Some(_)) => {
            return Err(ValidationError::new(
                k("power_curve"),
                "give max_power_w or power_curve, not both",
            ));
        }
        (Some(w), None) => FullPower::Constant(positive(k("max_power_w"), w)?),
        (None, Some(c)) => {
            let key = k("power_curve");
            let t = Table::non_negative_points(
                &c.speed_radps,
                &c.value_w,
                &key,
                ("speed_radps", "value_w"),
            )?;
            if t.x[0] < 0.0 {
                return Err(ValidationError::new(
                    format!("{key}.speed_radps"),
                    format!("must be >= 0, found {}", t.x[0]),
                ));
            }
            if !t.y.iter().any(|v| *v > 0.0) {
                return Err(ValidationError::new(
                    format!("{key}.value_w"),
                    "needs a power > 0 somewhere",
                ));
            }
            FullPower::Curve(t)
        }
        (None, None) => unreachable!("power mode is selected by one of the two keys"),
    };
    let idle_fraction = non_negative(
        k("idle_power_fraction"),
        cfg.idle_power_fraction.unwrap_or(0.0),
    )?;
    if idle_fraction > 1.0 {
        return Err(ValidationError::new(
            k("idle_power_fraction"),
            format!("must be 0..1, got {idle_fraction}"),
        ));
    }
    let throttle = cfg
        .throttle_curve
        .as_ref()
        .map(|c| {
            Table::non_negative_points(
                &c.command,
                &c.value,
                &k("throttle_curve"),
                ("command", "value"),
            )
        })
        .transpose()?;
    let max_torque_nm = match cfg.max_torque_nm {
        Some(q) => positive(k("max_torque_nm"), q)?,
        None => f64::INFINITY,
    };
    let inertia = match cfg.rotor_inertia_kgm2 {
        Some(i) => positive(k("rotor_inertia_kgm2"), i)?,
        None => {
            return Err(ValidationError::new(
                k("rotor_inertia_kgm2"),
                "missing key `rotor_inertia_kgm2`, required for a power-driven propeller \
                 (max_power_w or power_curve given)",
            ));
        }
    };
    let cp0 = cp.eval(0.0);
    if !(cp0 > 0.0) {
        return Err(ValidationError::new(
            k("cp.value"),
            format!(
                "CP at J = 0 must be > 0 for a power-driven propeller (else nothing bounds \
                 its static speed), got {cp0}"
            ),
        ));
    }
    Ok((
        Drive::Power(Engine {
            full_power,
            idle_fraction,
            throttle,
            max_torque_nm,
        }),
        inertia,
    ))
}
