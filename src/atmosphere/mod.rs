//! The air: US Standard Atmosphere 1976 and wind (steady, shear, Dryden turbulence, gusts).
//!
//! May use: [`crate::config`], [`crate::frames`] and [`crate::units`]; nothing above
//! physics.
//!
//! * [`us1976()`]: still-air properties at a geometric altitude, ISA + dT (module
//!   [`us1976`](mod@us1976)).
//! * [`Wind`]: velocity of the air relative to the Earth, NED, as steady + linear shear +
//!   Dryden turbulence (MIL-F-8785C, module [`turbulence`]) + a 1 - cosine gust (module
//!   [`gust`]); see module [`wind`] for how the parts combine and which axes they use.
//!
//! Scenario tables: `[environment.atmosphere]` ([`AtmosphereConfig`]) and
//! `[environment.wind]` ([`WindConfig`]) with the sub-tables `shear`, `turbulence`, `gust`.

pub mod gust;
pub mod turbulence;
pub mod us1976;
pub mod wind;

pub use gust::{GustConfig, one_minus_cosine};
pub use turbulence::{DrydenParameters, Severity, TurbulenceAxes, TurbulenceConfig};
pub use us1976::{
    AirState, AtmosphereConfig, RHO0_KGPM3, altitude_from_pressure, geometric_from_geopotential,
    geopotential_from_geometric, sutherland_viscosity, us1976,
};
pub use wind::{ShearConfig, TURBULENCE_RNG_STREAM, Wind, WindConfig, WindInput};
