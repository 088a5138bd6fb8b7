//! sixdof: a software-in-the-loop 6-DOF flight plant.
//!
//! One module per physical concern, as JSBSim splits its models:
//!
//! | module | concern |
//! |---|---|
//! | [`frames`] | NED/FRD conventions, quaternion, DCM and Euler helpers |
//! | [`units`] | the only place where non-SI units (deg, ft, hPa, gauss, MAVLink integers) appear |
//! | [`earth`] | WGS-84 geodesy, gravity, Earth rotation; flat or ellipsoidal |
//! | [`atmosphere`] | US Standard Atmosphere 1976, wind, shear, Dryden turbulence, gusts |
//! | [`expr`] | expressions over named signals compiled to flat programs; gridded tables |
//! | [`aero`] | aerodynamics: stability derivatives, or coefficients as functions |
//! | [`channels`] | the 16 normalised output channels, their roles and ranges, the sanitiser |
//! | [`mass`] | mass, CG and inertia, validated |
//! | [`dynamics`] | rigid-body state, equations of motion, integrators |
//! | [`sensors`] | IMU, barometer, magnetometer, airspeed, GPS from the true state |
//! | [`airframe`] | the airframe file: schema, validation, the vehicle it builds |
//! | [`output_map`] | the autopilots' output maps (ArduPilot's SERVOn -> channel), validated |
//! | [`variation`] | a vehicle varied from its airframe file: mass, inertia, CG, aero scales |
//! | [`config`] | TOML loading with errors that name file, line, column and key |
//! | [`sim`] | the world (owner of time and the step), scenarios, CSV output |
//! | [`batch`] | campaigns: many headless runs with dispersed values, on all cores, sharded |
//! | [`import`] | model importers: AIAA S-119 (DAVE-ML) files to airframe files, their check cases run |
//! | [`link`] | the PX4 SITL (`simulator_mavlink`) and ground-station links over MAVLink: `sixdof run` |
//! | [`view`] | the viewer: a live 3-D view and replayable recordings with Rerun (`--view`, `--rrd`, `sixdof view`) |
//!
//! # Layers
//!
//! Physics (every module above but [`sim`], [`batch`], [`link`] and [`view`]) uses none of
//! those four; the simulation ([`sim`]) may use the physics but none of the three on top:
//! [`link`] (autopilots), [`batch`] (campaigns of headless runs) and [`view`] (the viewer,
//! fed from the simulation's probe) are on top, side by side, none using another. Each
//! module's documentation says what it may use in a sentence that starts "May use:", and
//! `tests/layering.rs` checks those sentences against the code and the layers. This root
//! only declares the modules. May use: nothing.

// `!(x > 0.0)` is how this crate rejects NaN together with out-of-range values; the lint's
// suggested `partial_cmp` spelling would hide that intent.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod actuators;
pub mod aero;
pub mod airframe;
pub mod atmosphere;
pub mod batch;
pub mod channels;
pub mod config;
pub mod dynamics;
pub mod earth;
pub mod expr;
pub mod frames;
pub mod ground;
pub mod import;
pub mod launcher;
pub mod link;
pub mod mass;
pub mod output_map;
pub mod propulsion;
pub mod sensors;
pub mod sim;
pub mod units;
pub mod variation;
pub mod view;
