//! `kind = "electric_prop"`: Beard & McLain, *Small Unmanned Aircraft* (2012), chapter 4 as
//! revised in the 2019 supplement ("Propeller thrust and torque", uavbook.byu.edu): the
//! throttle sets the voltage `V_in = V_max delta_t`; the steady speed `W` solves the
//! motor torque balance `a W^2 + b W + c = 0` with
//! `a = rho D^5 C_Q0 / (2 pi)^2`, `b = rho D^4 C_Q1 V / (2 pi) + KQ^2 / R`,
//! `c = rho D^3 C_Q2 V^2 - KQ V_in / R + KQ i0` (positive root); then with
//! `J = 2 pi V / (W D)`, `C_T = C_T0 + C_T1 J + C_T2 J^2` (same for C_Q),
//! `T = rho n^2 D^4 C_T`, `Q = rho n^2 D^5 C_Q`. Written as
//! `T = rho (C_T0 n^2 D^4 + C_T1 V n D^3 + C_T2 V^2 D^2)` it needs no division by `n`.
//! The book uses the airspeed `Va` for `V`; here it is the inflow along the axis,
//! `V = v_p . a` (the same for axial flight, 0.4 % lower at 5 deg of angle of attack).
//! The motor is quasi-static (as in the book); the optional lag acts on the throttle.
//! The current is `i = Q / KQ + i0`. Disarmed, the motor is braked and produces nothing;
//! armed at zero throttle it windmills as the book's model says.
//!
//! Owns [`ElectricPropConfig`], its keys, and [`ElectricProp`]. May use: [`crate::config`],
//! [`crate::frames`], the checks of [`super::validate`] and the shared [`super::Load`] /
//! [`super::Flow`] of the dispatch; nothing above physics.

use super::spin::Spin;
use super::validate::{finite, non_negative, positive};
use super::{Flow, Load, PropulsorState, Shaft};
use crate::config::ValidationError;
use crate::frames::Vec3;
use serde::Deserialize;
use std::f64::consts::PI;

/// The keys of `kind = "electric_prop"` besides the common ones (module documentation).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElectricPropConfig {
    pub spin: Spin,
    pub diameter_m: f64,
    /// Motor speed constant KV from the datasheet, rpm/V.
    pub kv_rpm_per_volt: f64,
    /// Torque constant KQ, N m/A; default 60 / (2 pi KV), the SI back-emf constant.
    pub kq_nm_per_a: Option<f64>,
    /// Motor winding resistance R, ohm.
    pub resistance_ohm: f64,
    /// No-load current i0, A.
    pub no_load_current_a: f64,
    /// Voltage at throttle 1, V.
    pub max_voltage_v: f64,
    /// [C_T0, C_T1, C_T2]: C_T = C_T0 + C_T1 J + C_T2 J^2.
    pub ct_polynomial: [f64; 3],
    /// [C_Q0, C_Q1, C_Q2]: C_Q = C_Q0 + C_Q1 J + C_Q2 J^2.
    pub cq_polynomial: [f64; 3],
    /// Lag of the throttle (voltage), s; 0 = none, as the book.
    pub time_constant_s: f64,
    /// Rotor inertia about its spin axis, kg m^2; default 0.
    #[serde(default)]
    pub rotor_inertia_kgm2: f64,
}

/// A validated motor and propeller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct ElectricProp {
    /// Spin sign `s`: +1 ccw, -1 cw.
    pub(super) spin: f64,
    pub(super) diameter_m: f64,
    /// Torque constant KQ, N m/A.
    pub(super) kq: f64,
    pub(super) resistance_ohm: f64,
    /// No-load current i0, A.
    pub(super) i0: f64,
    /// Voltage at throttle 1, V.
    pub(super) v_max: f64,
    /// C_T0, C_T1, C_T2.
    pub(super) ct: [f64; 3],
    /// C_Q0, C_Q1, C_Q2.
    pub(super) cq: [f64; 3],
    /// Throttle lag, s.
    pub(super) tau: f64,
    /// Rotor inertia about the spin axis, kg m^2.
    pub(super) inertia: f64,
}

impl ElectricProp {
    /// Validate the keys of entry `prefix`: KV, KQ, D, R, V_max and C_Q0 > 0; i0, the lag
    /// and the inertia >= 0; every polynomial coefficient finite.
    pub(super) fn build(
        cfg: &ElectricPropConfig,
        prefix: &str,
    ) -> Result<ElectricProp, ValidationError> {
        let k = |key: &str| format!("{prefix}.{key}");
        let kv = positive(k("kv_rpm_per_volt"), cfg.kv_rpm_per_volt)?;
        let kq = match cfg.kq_nm_per_a {
            Some(v) => positive(k("kq_nm_per_a"), v)?,
            None => 60.0 / (2.0 * PI * kv),
        };
        let (ct, cq) = (cfg.ct_polynomial, cfg.cq_polynomial);
        for (j, v) in ct.iter().enumerate() {
            finite(format!("{prefix}.ct_polynomial[{j}]"), *v)?;
        }
        for (j, v) in cq.iter().enumerate() {
            finite(format!("{prefix}.cq_polynomial[{j}]"), *v)?;
        }
        positive(format!("{prefix}.cq_polynomial[0]"), cq[0])?;
        Ok(ElectricProp {
            spin: cfg.spin.sign(),
            diameter_m: positive(k("diameter_m"), cfg.diameter_m)?,
            kq,
            resistance_ohm: positive(k("resistance_ohm"), cfg.resistance_ohm)?,
            i0: non_negative(k("no_load_current_a"), cfg.no_load_current_a)?,
            v_max: positive(k("max_voltage_v"), cfg.max_voltage_v)?,
            ct,
            cq,
            tau: non_negative(k("time_constant_s"), cfg.time_constant_s)?,
            inertia: non_negative(k("rotor_inertia_kgm2"), cfg.rotor_inertia_kgm2)?,
        })
    }

    /// Thrust, torque, speed and current at the lagged throttle of `state` in `flow`;
    /// nothing while disarmed (module documentation).
    #[inline]
    pub(super) fn load(&self, state: &PropulsorState, flow: &Flow) -> Load {
        if !state.armed {
            return Load {
                force_b: Vec3::zeros(),
                moment_b: Vec3::zeros(),
                thrust_n: 0.0,
                torque_nm: 0.0,
                speed_radps: 0.0,
                current_a: 0.0,
                shaft: None,
            };
        }
        let v_in = self.v_max * state.value.clamp(0.0, 1.0);
        let w = self.speed_radps(v_in, flow.v_axial, flow.rho);
        let (thrust, torque) = self.thrust_torque(w, flow.v_axial, flow.rho);
        Load {
            force_b: flow.axis * thrust,
            moment_b: Vec3::zeros(),
            thrust_n: thrust,
            torque_nm: torque,
            speed_radps: w,
            current_a: torque / self.kq + self.i0,
            shaft: Some(Shaft {
                spin: self.spin,
                inertia: self.inertia,
                acceleration: 0.0,
            }),
        }
    }

    /// Steady shaft speed from the torque balance (Beard & McLain 2019 supplement, eq. 4.4
    /// of the revised chapter): the positive root of `a W^2 + b W + c = 0`, 0 if none.
    fn speed_radps(&self, v_in: f64, v: f64, rho: f64) -> f64 {
        let d = self.diameter_m;
        let two_pi = 2.0 * PI;
        let a = rho * d.powi(5) * self.cq[0] / (two_pi * two_pi);
        let b = rho * d.powi(4) * self.cq[1] * v / two_pi + self.kq * self.kq / self.resistance_ohm;
        let c = rho * d.powi(3) * self.cq[2] * v * v - self.kq * v_in / self.resistance_ohm
            + self.kq * self.i0;
        let disc = b * b - 4.0 * a * c;
        if !(disc >= 0.0) {
            return 0.0;
        }
        let root = disc.sqrt();
        // The positive root, in the form without cancellation.
        let w = if b >= 0.0 {
            if b + root > 0.0 {
                -2.0 * c / (b + root)
            } else {
                0.0
            }
        } else if a > 0.0 {
            (-b + root) / (2.0 * a)
        } else {
            0.0
        };
        w.max(0.0)
    }

    /// Thrust and shaft torque at speed `w`, inflow `v`: the polynomial in J multiplied out,
    /// so no division by the speed.
    fn thrust_torque(&self, w: f64, v: f64, rho: f64) -> (f64, f64) {
        let n = w / (2.0 * PI);
        let d = self.diameter_m;
        let thrust = rho
            * (self.ct[0] * n * n * d.powi(4)
                + self.ct[1] * v * n * d.powi(3)
                + self.ct[2] * v * v * d * d);
        let torque = rho
            * (self.cq[0] * n * n * d.powi(5)
                + self.cq[1] * v * n * d.powi(4)
                + self.cq[2] * v * v * d.powi(3));
        (thrust, torque)
    }
}
