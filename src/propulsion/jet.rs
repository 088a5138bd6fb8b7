//! `kind = "jet"`: Stengel, *Flight Dynamics* (2004), the business-jet model of his FLIGHT
//! program (`AeroModel.m`): `T = delta_t T_static (rho / rho0)^0.7 (1 - exp((h - 17000) /
//! 2000))`. The exponent, reference density (default [`RHO0_KGPM3`]; FLIGHT's 1.225) and
//! the optional ceiling factor are configurable; the ceiling factor is held at 0 above the
//! ceiling (FLIGHT lets it go negative). `delta_t` is the spool, the throttle command
//! followed with the spool lag.
//!
//! Owns [`Jet`]; uses the US-1976 sea-level density and the shared [`super::Load`] /
//! [`super::Flow`] of the dispatch.

#[cfg(doc)]
use crate::atmosphere::us1976::RHO0_KGPM3;

use super::{Flow, Load, PropulsorState};
use crate::frames::Vec3;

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
