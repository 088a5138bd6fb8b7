//! Checks of single configuration values shared by every kind: finite, positive or
//! non-negative numbers, finite vectors, a non-zero thrust axis (normalised), an output
//! channel in range. Each error names the key it was given.
//!
//! Owns nothing but the checks. May use: [`crate::config::ValidationError`],
//! [`crate::frames::Vec3`] and [`crate::channels::CHANNELS`]; nothing above physics.

use crate::channels::CHANNELS;
use crate::config::ValidationError;
use crate::frames::Vec3;

/// Thrust axes shorter than this (before normalisation) are rejected.
const MIN_AXIS_NORM: f64 = 1e-9;

pub(super) fn finite(key: String, v: f64) -> Result<f64, ValidationError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ValidationError::new(
            key,
            format!("must be finite, got {v}"),
        ))
    }
}

pub(super) fn positive(key: String, v: f64) -> Result<f64, ValidationError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ValidationError::new(key, format!("must be > 0, got {v}")))
    }
}

pub(super) fn non_negative(key: String, v: f64) -> Result<f64, ValidationError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(ValidationError::new(key, format!("must be >= 0, got {v}")))
    }
}

pub(super) fn vector(key: String, v: [f64; 3]) -> Result<Vec3, ValidationError> {
    if let Some(c) = v.iter().find(|c| !c.is_finite()) {
        return Err(ValidationError::new(
            key,
            format!("components must be finite, found {c}"),
        ));
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}

pub(super) fn axis(key: String, v: [f64; 3]) -> Result<Vec3, ValidationError> {
    let a = vector(key.clone(), v)?;
    let n = a.norm();
    if !(n > MIN_AXIS_NORM) {
        return Err(ValidationError::new(
            key,
            "must be a non-zero direction (it is normalised)",
        ));
    }
    Ok(a / n)
}

pub(super) fn channel(key: String, c: usize) -> Result<usize, ValidationError> {
    if c < CHANNELS {
        Ok(c)
    } else {
        Err(ValidationError::new(
            key,
            format!("must be 0..{}, got {c}", CHANNELS - 1),
        ))
    }
}
