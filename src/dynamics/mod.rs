//! Rigid-body dynamics: the state, its derivative (the equations of motion) and the
//! fixed-step integrators that advance it. The derivative is a pure function; the
//! integrators know nothing about flight and can be tested alone.
//!
//! May use: [`crate::frames`]; nothing above physics.

pub mod eom;
pub mod integrate;
pub mod state;

pub use eom::{MassProperties, Wrench};
pub use integrate::{Integrator, Method};
pub use state::{RigidBodyState, StateVector};

/// The default integration step, s: 1/250 s, PX4's sensor rate. The world steps at it
/// unless a scenario or link says otherwise; the airframe validates its sensors at it.
pub const DEFAULT_DT_S: f64 = 1.0 / 250.0;
