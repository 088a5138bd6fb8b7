//! `kind = "jet"`: Stengel, *Flight Dynamics* (2004), the business-jet model of his FLIGHT
//! program (`AeroModel.m`): `T = delta_t T_static (rho / rho0)^0.7 (1 - exp((h - 17000) /
//! 2000))`. The exponent, reference density (default [`RHO0_KGPM3`]; FLIGHT's 1.225) and
//! the optional ceiling factor are configurable; the ceiling factor is held at 0 above the
//! ceiling (FLIGHT lets it go negative). `delta_t` is the spool, the throttle command
//! followed with the spool lag.
//!
//! Owns [`JetConfig`], its keys and their defaults, and [`Jet`]. May use: the US-1976
//! sea-level density of [`crate::atmosphere`], [`crate::config`], [`crate::frames`], the
//! checks of [`super::validate`] and the shared [`super::Load`] / [`super::Flow`] of the
//! dispatch; nothing above physics.

use super::validate::{finite, non_negative, positive};
use super::{Flow, Load, PropulsorState};
use crate::atmosphere::us1976::RHO0_KGPM3;
use crate::config::ValidationError;
use crate::frames::Vec3;
use serde::Deserialize;

/// The keys of `kind = "jet"` (module documentation); they have no spin.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JetConfig {
    /// Full-throttle thrust at the reference density, N.
    pub static_thrust_n: f64,
    /// Exponent n of (rho / rho0)^n; default 0.7.
    #[serde(default = "default_lapse_exponent")]
    pub lapse_exponent: f64,
    /// Reference density rho0, kg/m^3; default [`RHO0_KGPM3`], 1.2250.
    #[serde(default = "default_density_ref")]
    pub density_ref_kgpm3: f64,
    /// Spool lag, s; 0 = none, as FLIGHT.
    pub time_constant_s: f64,
    /// Altitude h_c, m, where the factor `1 - exp((h - h_c) / d)` reaches 0; no ceiling
    /// factor when absent.
    pub ceiling_altitude_m: Option<f64>,
    /// The decay length d of the ceiling factor, m; default 2000.
    #[serde(default = "default_ceiling_decay")]
    pub ceiling_decay_m: f64,
}

/// Stengel's FLIGHT business jet's lapse exponent.
fn default_lapse_exponent() -> f64 {
    0.7
}

fn default_density_ref() -> f64 {
    RHO0_KGPM3
}

/// FLIGHT's decay length of the ceiling factor, m.
fn default_ceiling_decay() -> f64 {
    2000.0
}

/// A validated jet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Jet {
    /// Full-throttle thrust at the reference density, N.
    pub(super) static_thrust_n: f64,
    /// n of `(rho / rho0)^n`.
    pub(super) lapse_exponent: f64,
    /// rho0, kg/m^3.
    pub(super) density_ref: f64,
    /// Spool lag, s.
    pub(super) tau: f64,
    /// h_c, m, where the ceiling factor `1 - exp((h - h_c) / d)` reaches 0; none: no factor.
    pub(super) ceiling_m: Option<f64>,
    /// d, m.
    pub(super) ceiling_decay_m: f64,
}

impl Jet {
    /// Validate the keys of entry `prefix`: the static thrust, the lapse exponent and the
    /// lag >= 0; rho0 and the decay length > 0; the ceiling finite.
    pub(super) fn build(cfg: &JetConfig, prefix: &str) -> Result<Jet, ValidationError> {
        let k = |key: &str| format!("{prefix}.{key}");
        Ok(Jet {
            static_thrust_n: non_negative(k("static_thrust_n"), cfg.static_thrust_n)?,
            lapse_exponent: non_negative(k("lapse_exponent"), cfg.lapse_exponent)?,
            density_ref: positive(k("density_ref_kgpm3"), cfg.density_ref_kgpm3)?,
            tau: non_negative(k("time_constant_s"), cfg.time_constant_s)?,
            ceiling_m: cfg
                .ceiling_altitude_m
                .map(|h| finite(k("ceiling_altitude_m"), h))
                .transpose()?,
            ceiling_decay_m: positive(k("ceiling_decay_m"), cfg.ceiling_decay_m)?,
        })
    }

    /// Thrust at the spool of `state` in `flow` (module documentation).
    #[inline]
    pub(super) fn load(&self, state: &PropulsorState, flow: &Flow) -> Load {
        let sigma = (flow.rho / self.density_ref).max(0.0);
        let ceiling = match self.ceiling_m {
            Some(h_c) => (1.0 - ((flow.altitude_m - h_c) / self.ceiling_decay_m).exp()).max(0.0),
            None => 1.0,
        };
        let thrust = state.value * self.static_thrust_n * sigma.powf(self.lapse_exponent) * ceiling;
        Load {
            force_b: flow.axis * thrust,
            moment_b: Vec3::zeros(),
            thrust_n: thrust,
            torque_nm: 0.0,
            speed_radps: 0.0,
            current_a: 0.0,
            shaft: None,
        }
    }
}
