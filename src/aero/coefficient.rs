//! One aerodynamic coefficient term: a constant, or a table over the angle of attack or over
//! the Mach number, linearly interpolated and clamped at the ends.
//!
//! May use: [`crate::config`]; nothing above physics.
//!
//! Written in TOML as a number (`cm_alpha = -0.38`) or an inline table
//! (`cm_alpha = { alpha_deg = [-10, 0, 10], value = [-0.4, -0.38, -0.2] }`,
//! `cl_alpha = { mach = [0, 0.5, 0.8], value = [5.6, 6.1, 7.2] }`). Tables are checked and
//! converted once at build time ([`CoefficientConfig::build`]); evaluating one
//! ([`Coefficient::eval`]) is a binary search and one interpolation, with no allocation.

use crate::config::ValidationError;
use serde::Deserialize;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use std::fmt;

/// A coefficient term as written in the airframe file.
#[derive(Clone, Debug, PartialEq)]
pub enum CoefficientConfig {
    /// The same value at every flight condition.
    Constant(f64),
    /// `{ alpha_deg = [...], value = [...] }`: a function of the angle of attack, deg.
    AlphaTable {
        alpha_deg: Vec<f64>,
        value: Vec<f64>,
    },
    /// `{ mach = [...], value = [...] }`: a function of the Mach number.
    MachTable { mach: Vec<f64>, value: Vec<f64> },
}

impl Default for CoefficientConfig {
    fn default() -> Self {
        CoefficientConfig::Constant(0.0)
    }
}

impl CoefficientConfig {
    /// True unless the term is the constant 0 (an omitted key).
    pub fn is_given(&self) -> bool {
        !matches!(self, CoefficientConfig::Constant(c) if *c == 0.0)
    }

    /// Check the numbers and build the evaluable term. `key_path` is the dotted path of the
    /// key (`aero.cm_alpha`); errors name `key_path.alpha_deg`, `key_path.value`, ...
    ///
    /// Rules: every number finite; a table has at least 2 points, as many values as
    /// breakpoints, strictly increasing breakpoints; alpha breakpoints within
    /// [-180, 180] deg, Mach breakpoints >= 0.
    pub fn build(&self, key_path: &str) -> Result<Coefficient, ValidationError> {
        match self {
            CoefficientConfig::Constant(c) => {
                if !c.is_finite() {
                    return Err(ValidationError::new(
                        key_path,
                        format!("must be a finite number, got {c}"),
                    ));
                }
                Ok(Coefficient::Constant(*c))
            }
            CoefficientConfig::AlphaTable { alpha_deg, value } => {
                let axis_path = format!("{key_path}.alpha_deg");
                check_table(&axis_path, &format!("{key_path}.value"), alpha_deg, value)?;
                if let Some(a) = alpha_deg.iter().find(|a| a.abs() > 180.0) {
                    return Err(ValidationError::new(
                        axis_path,
                        format!("breakpoints must lie within [-180, 180] deg, found {a}"),
                    ));
                }
                Ok(Coefficient::Alpha(Table {
                    x: alpha_deg.iter().map(|a| a.to_radians()).collect(),
                    y: value.clone(),
                }))
            }
            CoefficientConfig::MachTable { mach, value } => {
                let axis_path = format!("{key_path}.mach");
                check_table(&axis_path, &format!("{key_path}.value"), mach, value)?;
                if let Some(m) = mach.iter().find(|m| **m < 0.0) {
                    return Err(ValidationError::new(
                        axis_path,
                        format!("Mach breakpoints must be >= 0, found {m}"),
                    ));
                }
                Ok(Coefficient::Mach(Table {
                    x: mach.clone(),
                    y: value.clone(),
                }))
            }
        }
    }
}

fn check_table(
    axis_path: &str,
    value_path: &str,
    x: &[f64],
    y: &[f64],
) -> Result<(), ValidationError> {
    if x.len() < 2 {
        return Err(ValidationError::new(
            axis_path,
            format!("a table needs at least 2 breakpoints, got {}", x.len()),
        ));
    }
    if y.len() != x.len() {
        return Err(ValidationError::new(
            value_path,
            format!(
                "has {} entries but the table has {} breakpoints",
                y.len(),
                x.len()
            ),
        ));
    }
    if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ValidationError::new(
            axis_path,
            format!("entry {i} is not a finite number ({v})"),
        ));
    }
    if let Some((i, v)) = y.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ValidationError::new(
            value_path,
            format!("entry {i} is not a finite number ({v})"),
        ));
    }
    if let Some(i) = (1..x.len()).find(|&i| x[i] <= x[i - 1]) {
        return Err(ValidationError::new(
            axis_path,
            format!(
                "breakpoints must be strictly increasing: entry {i} ({}) does not exceed entry {} ({})",
                x[i],
                i - 1,
                x[i - 1]
            ),
        ));
    }
    Ok(())
}

/// Breakpoints and values of a validated table (`x` strictly increasing, equal lengths >= 2).
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Breakpoints: alpha in rad (converted from the file's degrees) or Mach.
    x: Vec<f64>,
    y: Vec<f64>,
}

impl Table {
    /// Linear interpolation, clamped to the end values outside the breakpoints. NaN in, NaN
    /// out. No allocation.
    pub fn lookup(&self, x: f64) -> f64 {
        let (xs, ys) = (&self.x, &self.y);
        let n = xs.len();
        if x.is_nan() {
            return f64::NAN;
        }
        if x <= xs[0] {
            return ys[0];
        }
        if x >= xs[n - 1] {
            return ys[n - 1];
        }
        // First breakpoint strictly above x: 1 <= i <= n - 1 here.
        let i = xs.partition_point(|&xi| xi <= x);
        let t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
        ys[i - 1] + t * (ys[i] - ys[i - 1])
    }
}

/// A built coefficient term.
#[derive(Clone, Debug, PartialEq)]
pub enum Coefficient {
    Constant(f64),
    /// Over alpha, breakpoints in rad.
    Alpha(Table),
    /// Over Mach.
    Mach(Table),
}

impl Coefficient {
    /// Value at angle of attack `alpha_rad` and Mach number `mach`.
    pub fn eval(&self, alpha_rad: f64, mach: f64) -> f64 {
        match self {
            Coefficient::Constant(c) => *c,
            Coefficient::Alpha(t) => t.lookup(alpha_rad),
            Coefficient::Mach(t) => t.lookup(mach),
        }
    }

    /// Value times the Prandtl-Glauert factor `pg`, except for a Mach table, which already
    /// holds its Mach dependence and is never scaled again.
    pub fn eval_scaled(&self, alpha_rad: f64, mach: f64, pg: f64) -> f64 {
        match self {
            Coefficient::Mach(t) => t.lookup(mach),
            _ => pg * self.eval(alpha_rad, mach),
        }
    }

    /// The constant value, if the term is a constant.
    pub fn constant(&self) -> Option<f64> {
        match self {
            Coefficient::Constant(c) => Some(*c),
            _ => None,
        }
    }
}

impl<'de> Deserialize<'de> for CoefficientConfig {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(CoefficientVisitor)
    }
}

struct CoefficientVisitor;

const TABLE_FIELDS: &[&str] = &["alpha_deg", "mach", "value"];

impl<'de> Visitor<'de> for CoefficientVisitor {
    type Value = CoefficientConfig;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number, or a table { alpha_deg = [...], value = [...] } or { mach = [...], value = [...] }")
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
        Ok(CoefficientConfig::Constant(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
        Ok(CoefficientConfig::Constant(v as f64))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
        Ok(CoefficientConfig::Constant(v as f64))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut alpha_deg: Option<Vec<f64>> = None;
        let mut mach: Option<Vec<f64>> = None;
        let mut value: Option<Vec<f64>> = None;
        while let Some(key) = map.next_key::<String>()? {
            let slot = match key.as_str() {
                "alpha_deg" => &mut alpha_deg,
                "mach" => &mut mach,
                "value" => &mut value,
                other => return Err(de::Error::unknown_field(other, TABLE_FIELDS)),
            };
            if slot.is_some() {
                return Err(de::Error::custom(format!("duplicate field `{key}`")));
            }
            *slot = Some(map.next_value()?);
        }
        let value = value.ok_or_else(|| de::Error::missing_field("value"))?;
        match (alpha_deg, mach) {
            (Some(alpha_deg), None) => Ok(CoefficientConfig::AlphaTable { alpha_deg, value }),
            (None, Some(mach)) => Ok(CoefficientConfig::MachTable { mach, value }),
            (None, None) => Err(de::Error::custom(
                "a coefficient table needs its breakpoints: `alpha_deg = [...]` or `mach = [...]`",
            )),
            (Some(_), Some(_)) => Err(de::Error::custom(
                "a coefficient table is over alpha or over Mach, not both: give `alpha_deg` or `mach`",
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn alpha_table(a: &[f64], v: &[f64]) -> CoefficientConfig {
        CoefficientConfig::AlphaTable {
            alpha_deg: a.to_vec(),
            value: v.to_vec(),
        }
    }

    #[test]
    fn interpolates_linearly_between_breakpoints() {
        // Hand values: halfway between (0, 1) and (10, 3) is 2; a quarter of the way from
        // (10, 3) to (20, -1) is 2. Only rounding of the deg -> rad conversion: 1e-12.
        let c = alpha_table(&[0.0, 10.0, 20.0], &[1.0, 3.0, -1.0])
            .build("aero.x")
            .unwrap();
        assert!((c.eval(5f64.to_radians(), 0.0) - 2.0).abs() < 1e-12);
        assert!((c.eval(12.5f64.to_radians(), 0.0) - 2.0).abs() < 1e-12);
        // exactly on a breakpoint
        assert!((c.eval(10f64.to_radians(), 0.0) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn clamps_to_the_end_values_outside_the_table() {
        let c = alpha_table(&[-10.0, 20.0], &[-0.5, 1.5])
            .build("aero.x")
            .unwrap();
        assert_eq!(c.eval(-std::f64::consts::PI, 0.0), -0.5);
        assert_eq!(c.eval(std::f64::consts::PI, 0.0), 1.5);
    }

    #[test]
    fn nan_alpha_gives_nan_without_panic() {
        let c = alpha_table(&[-10.0, 20.0], &[-0.5, 1.5])
            .build("aero.x")
            .unwrap();
        assert!(c.eval(f64::NAN, 0.0).is_nan());
    }

    #[test]
    fn mach_table_is_not_scaled_again_by_prandtl_glauert() {
        let c = CoefficientConfig::MachTable {
            mach: vec![0.0, 0.8],
            value: vec![1.0, 2.0],
        }
        .build("aero.x")
        .unwrap();
        // 0.4 is halfway: 1.5, whatever the factor passed.
        assert!((c.eval_scaled(0.0, 0.4, 1.25) - 1.5).abs() < 1e-15);
        let k = CoefficientConfig::Constant(2.0).build("aero.x").unwrap();
        assert_eq!(k.eval_scaled(0.0, 0.4, 1.25), 2.5);
    }

    #[test]
    fn rejects_a_table_with_one_point() {
        let e = alpha_table(&[0.0], &[1.0]).build("aero.cl0").unwrap_err();
        assert_eq!(e.key_path, "aero.cl0.alpha_deg");
    }

    #[test]
    fn rejects_breakpoints_beyond_180_deg() {
        let e = alpha_table(&[0.0, 190.0], &[1.0, 2.0])
            .build("aero.cl0")
            .unwrap_err();
        assert_eq!(e.key_path, "aero.cl0.alpha_deg");
    }

    #[test]
    fn rejects_nonfinite_values() {
        let e = alpha_table(&[0.0, 10.0], &[1.0, f64::NAN])
            .build("aero.cl0")
            .unwrap_err();
        assert_eq!(e.key_path, "aero.cl0.value");
        let e = CoefficientConfig::Constant(f64::INFINITY)
            .build("aero.cl0")
            .unwrap_err();
        assert_eq!(e.key_path, "aero.cl0");
    }

    #[test]
    fn rejects_negative_mach_breakpoints() {
        let e = CoefficientConfig::MachTable {
            mach: vec![-0.1, 0.5],
            value: vec![1.0, 1.0],
        }
        .build("aero.cd0")
        .unwrap_err();
        assert_eq!(e.key_path, "aero.cd0.mach");
    }
}
