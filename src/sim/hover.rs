//! The lift figures `sixdof check` prints after the airframe's own: how many propulsors lift,
//! their static thrust together against the weight, and, for a vehicle that hovers (its lift
//! rotors above its weight, with or without an aerodynamic model: a multirotor with body
//! drag, a VTOL), the hover trim `sixdof trim` finds at its default altitude (the motors'
//! commands, their spread and mean) and the command that asks for it.
//!
//! May use: [`crate::airframe`], [`crate::atmosphere`], [`crate::units`] and the rest of
//! [`crate::sim`] (the trim); nothing above the simulation.

use super::trim::{self, TrimRequest};
use crate::airframe::Vehicle;
use std::fmt::Write;

/// The figures for `vehicle`, loaded from `airframe` (a built-in name or a path, named as
/// given in the hint); empty for a vehicle none of whose propulsors lifts.
pub fn figures(airframe: &str, vehicle: &Vehicle) -> String {
    let mut r = String::new();
    let weight_n = vehicle.mass.mass_kg * crate::units::G0_MPS2;
    // the upward part of each propulsor's static thrust at sea level
    let lifts: Vec<f64> = vehicle
        .propulsors
        .iter()
        .map(|p| p.max_static_lift_n(crate::atmosphere::RHO0_KGPM3))
        .filter(|&t| t > 0.0)
        .collect();
    if lifts.is_empty() {
        return r;
    }
    let lift_n: f64 = lifts.iter().sum();
    let _ = writeln!(
        r,
        "lift: {} propulsors lift {:.2} N together at sea level ({:.2} x weight)",
        lifts.len(),
        lift_n,
        lift_n / weight_n
    );
    if lift_n < weight_n {
        return r;
    }
    let alt_m = trim::PX4_HOME.2 + 100.0;
    let Ok(world) = trim::world_for(airframe, alt_m) else {
        return r;
    };
    let t = trim::trim(&world, &TrimRequest::level(None));
    let commands: Vec<f64> = t
        .trimmed_channels
        .iter()
        .map(|&ch| t.channels[ch])
        .collect();
    let (lo, hi) = commands
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &u| {
            (lo.min(u), hi.max(u))
        });
    let mean = commands.iter().sum::<f64>() / commands.len().max(1) as f64;
    // with a cruise speed, `sixdof trim` without --airspeed trims the cruise instead
    let hover_flag = if vehicle.cruise_airspeed_mps.is_some() {
        " --airspeed 0"
    } else {
        ""
    };
    let _ = writeln!(
        r,
        "hover at {alt_m} m (`sixdof trim {airframe}{hover_flag}`): {} motors at \
         {lo:.4}..{hi:.4}, mean {mean:.4}, residual {:.1e}{}",
        commands.len(),
        t.residual,
        if t.converged { "" } else { " (NOT converged)" }
    );
    r
}
