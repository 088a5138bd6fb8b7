//! Flight conditions and states the propulsion tests (tests/propulsion_*.rs) share.

use sixdof::frames::Vec3;
use sixdof::propulsion::{PropulsionInput, PropulsorState};

/// US-1976 sea-level density, the reference of the rotor's and the jet's density ratios.
pub const RHO0: f64 = sixdof::atmosphere::RHO0_KGPM3;

pub fn still_air(density_kgpm3: f64) -> PropulsionInput {
    PropulsionInput {
        v_air_b: Vec3::zeros(),
        omega_b: Vec3::zeros(),
        density_kgpm3,
        altitude_m: 0.0,
    }
}

pub fn at_speed(w: f64) -> PropulsorState {
    PropulsorState {
        value: w,
        target: w,
        armed: true,
        quasi_static: false,
    }
}
