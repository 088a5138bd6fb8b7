//! The sense of rotation of a propulsor, shared by the models that spin (rotor, propeller,
//! electric prop) and the configuration that reads it.
//!
//! May use: nothing else in the crate.

use serde::Deserialize;

/// Sense of rotation seen from the tip of the thrust axis (see [`crate::propulsion`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Spin {
    /// Clockwise seen from the tip of the thrust axis: angular velocity `-w a`.
    Cw,
    /// Counter-clockwise seen from the tip of the thrust axis: angular velocity `+w a`.
    Ccw,
}

impl Spin {
    /// `s`: +1 for ccw (right-handed about the thrust axis), -1 for cw.
    pub fn sign(self) -> f64 {
        match self {
            Spin::Ccw => 1.0,
            Spin::Cw => -1.0,
        }
    }
}
