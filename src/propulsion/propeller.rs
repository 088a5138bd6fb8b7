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
//! Owns [`PropellerConfig`], the propeller's keys, and [`Propeller`] with its aerodynamics.
//! May use: [`crate::config`], [`crate::frames`], [`super::table`], [`super::lag`],
//! [`super::engine`], the checks of [`super::validate`] and the shared [`super::Load`] /
//! [`super::Flow`] of the dispatch; nothing above physics.

use super::engine::{Engine, FullPower, PowerCurveConfig, ThrottleCurveConfig};
use super::lag::{SpeedLag, speed_lag};
use super::spin::Spin;
use super::table::Table;
use super::validate::{non_negative, positive};
use super::{Flow, Load, PropulsorState, Shaft};
use crate::config::ValidationError;
use crate::frames::Vec3;
use serde::Deserialize;
use std::f64::consts::PI;

/// Below this rotation rate (rev/s) a propeller produces nothing (J is undefined).
const MIN_REV_PER_S: f64 = 1e-9;

/// A coefficient over the advance ratio, `{ j = [...], value = [...] }`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdvanceRatioTableConfig {
    /// Advance ratios J = V / (n D), strictly increasing.
    pub j: Vec<f64>,
    pub value: Vec<f64>,
}

/// The keys of `kind = "propeller"` besides the common ones (module documentation). The
/// drive is a speed command (`max_speed_radps`, `time_constant_s`) unless `max_power_w` or
/// `power_curve` is given (power mode: the shaft power of an engine); the keys of the other
/// drive are errors.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropellerConfig {
    pub spin: Spin,
    pub diameter_m: f64,
    /// Thrust coefficient over the advance ratio.
    pub ct: AdvanceRatioTableConfig,
    /// Power coefficient over the advance ratio.
    pub cp: AdvanceRatioTableConfig,
    /// Speed command: speed at command 1, rad/s (required).
    pub max_speed_radps: Option<f64>,
    /// Speed command: speed when armed at command 0, rad/s; default 0.
    pub idle_speed_radps: Option<f64>,
    /// Speed command: lag of the speed, s (required); 0 = none.
    pub time_constant_s: Option<f64>,
    /// Propeller (and engine) inertia about the spin axis, kg m^2: default 0 with a speed
    /// command, required (> 0) in power mode.
    pub rotor_inertia_kgm2: Option<f64>,
    /// Power mode: shaft power at command 1, W, the same at every speed (this or
    /// `power_curve` selects the power mode).
    pub max_power_w: Option<f64>,
    /// Power mode: shaft power at command 1 over the shaft speed (this or `max_power_w`
    /// selects the power mode).
    pub power_curve: Option<PowerCurveConfig>,
    /// Power mode: fraction of the full-command power at command 0 when armed, 0..1;
    /// default 0.
    pub idle_power_fraction: Option<f64>,
    /// Power mode: fraction of the full-command power over the command; default the
    /// command itself.
    pub throttle_curve: Option<ThrottleCurveConfig>,
    /// Power mode: engine torque limit, N m (an electric motor's current-limited stall
    /// torque); default none besides the 1 rad/s floor.
    pub max_torque_nm: Option<f64>,
}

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
    /// Validate the keys of entry `prefix`: D > 0; the tables as [`Table::from_points`]
    /// checks them; a speed command's lag as [`speed_lag`] checks it and its inertia >= 0,
    /// or the engine as [`power_drive`] checks it; no key of the other drive.
    pub(super) fn build(cfg: &PropellerConfig, prefix: &str) -> Result<Propeller, ValidationError> {
        let k = |key: &str| format!("{prefix}.{key}");
        let table = |t: &AdvanceRatioTableConfig, key: &str| {
            Table::from_points(&t.j, &t.value, &k(key), ("j", "value"))
        };
        let diameter_m = positive(k("diameter_m"), cfg.diameter_m)?;
        let ct = table(&cfg.ct, "ct")?;
        let cp = table(&cfg.cp, "cp")?;
        let (drive, inertia) = if cfg.max_power_w.is_some() || cfg.power_curve.is_some() {
            power_drive(cfg, prefix, &cp)?
        } else {
            for (key, given) in [
                ("idle_power_fraction", cfg.idle_power_fraction.is_some()),
                ("throttle_curve", cfg.throttle_curve.is_some()),
                ("max_torque_nm", cfg.max_torque_nm.is_some()),
            ] {
                if given {
                    return Err(ValidationError::new(
                        k(key),
                        format!(
                            "`{key}` belongs to a power-driven propeller: give max_power_w or \
                             power_curve"
                        ),
                    ));
                }
            }
            let required = |key: &str, v: Option<f64>| {
                v.ok_or_else(|| {
                    ValidationError::new(
                        k(key),
                        format!(
                            "missing key `{key}`, required for kind = \"propeller\" unless \
                             max_power_w or power_curve is given"
                        ),
                    )
                })
            };
            let tau = required("time_constant_s", cfg.time_constant_s)?;
            let lag = speed_lag(
                prefix,
                required("max_speed_radps", cfg.max_speed_radps)?,
                cfg.idle_speed_radps.unwrap_or(0.0),
                None,
                ("time_constant_s", tau),
                ("time_constant_s", tau),
            )?;
            let inertia = non_negative(
                k("rotor_inertia_kgm2"),
                cfg.rotor_inertia_kgm2.unwrap_or(0.0),
            )?;
            (Drive::Speed(lag), inertia)
        };
        Ok(Propeller {
            spin: cfg.spin.sign(),
            diameter_m,
            ct,
            cp,
            drive,
            inertia,
        })
    }

    /// Thrust and aerodynamic shaft torque at speed `w` (rad/s) and axial inflow `v`
    /// (module documentation); zero below `n = 1e-9` rev/s.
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

/// The engine of a power-mode propeller entry `prefix` (and its rotor inertia), validated:
/// `max_power_w` > 0 or a `power_curve` (not both) with speeds >= 0, powers >= 0 and
/// some power > 0; `idle_power_fraction` in 0..1; `throttle_curve` values >= 0; `max_torque_nm` > 0;
/// `rotor_inertia_kgm2` given and > 0; CP(0) > 0; no speed-command keys.
fn power_drive(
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
