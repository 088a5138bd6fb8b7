//! Piecewise-linear tables over one variable, held at their end values: a propeller's CT
//! and CP over the advance ratio, an engine's power over its speed and its throttle curve.
//! Built once, validated (breakpoints finite and strictly increasing, as many values as
//! breakpoints); evaluated with or without the slope of the segment, which the shaft's
//! Newton solve needs.
//!
//! Owns [`Table`]. May use: [`crate::config::ValidationError`] for its build errors;
//! nothing above physics.

use crate::config::ValidationError;

/// Piecewise-linear table, held at the end values. Built once.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Table {
    pub(super) x: Vec<f64>,
    pub(super) y: Vec<f64>,
}

impl Table {
    /// A table from breakpoints `x` and values `y`; errors name `key.x_name` / `key.y_name`.
    pub(super) fn from_points(
        x: &[f64],
        y: &[f64],
        key: &str,
        (x_name, y_name): (&str, &str),
    ) -> Result<Table, ValidationError> {
        if x.is_empty() {
            return Err(ValidationError::new(
                format!("{key}.{x_name}"),
                "needs at least one point",
            ));
        }
        if x.len() != y.len() {
            return Err(ValidationError::new(
                format!("{key}.{y_name}"),
                format!(
                    "has {} values for {} breakpoints in {x_name}",
                    y.len(),
                    x.len()
                ),
            ));
        }
        if let Some(v) = x.iter().find(|v| !v.is_finite()) {
            return Err(ValidationError::new(
                format!("{key}.{x_name}"),
                format!("must be finite, found {v}"),
            ));
        }
        if let Some(v) = y.iter().find(|v| !v.is_finite()) {
            return Err(ValidationError::new(
                format!("{key}.{y_name}"),
                format!("must be finite, found {v}"),
            ));
        }
        if let Some(w) = x.windows(2).find(|w| w[1] <= w[0]) {
            return Err(ValidationError::new(
                format!("{key}.{x_name}"),
                format!("must be strictly increasing, found {} then {}", w[0], w[1]),
            ));
        }
        Ok(Table {
            x: x.to_vec(),
            y: y.to_vec(),
        })
    }

    /// As [`Table::from_points`], and every value >= 0.
    pub(super) fn non_negative_points(
        x: &[f64],
        y: &[f64],
        key: &str,
        names: (&str, &str),
    ) -> Result<Table, ValidationError> {
        let t = Table::from_points(x, y, key, names)?;
        if let Some(v) = t.y.iter().find(|v| **v < 0.0) {
            return Err(ValidationError::new(
                format!("{key}.{}", names.1),
                format!("must be >= 0, found {v}"),
            ));
        }
        Ok(t)
    }

    /// As [`Table::eval`], with the slope of the segment holding `at` (0 where the table
    /// is held: beyond its ends, for one point, for NaN).
    pub(super) fn eval_slope(&self, at: f64) -> (f64, f64) {
        let n = self.x.len();
        let (Some(&x0), Some(&y0)) = (self.x.first(), self.y.first()) else {
            return (0.0, 0.0);
        };
        if !(at > x0) || n == 1 {
            return (y0, 0.0);
        }
        if at >= self.x[n - 1] {
            return (self.y[n - 1], 0.0);
        }
        let i = self.x.partition_point(|&x| x <= at).clamp(1, n - 1);
        let (xa, xb, ya, yb) = (self.x[i - 1], self.x[i], self.y[i - 1], self.y[i]);
        (
            ya + (yb - ya) * (at - xa) / (xb - xa),
            (yb - ya) / (xb - xa),
        )
    }

    /// Linear interpolation, held at the ends; NaN gives the first value.
    pub(super) fn eval(&self, at: f64) -> f64 {
        let n = self.x.len();
        let (Some(&x0), Some(&y0)) = (self.x.first(), self.y.first()) else {
            return 0.0;
        };
        if !(at > x0) || n == 1 {
            return y0;
        }
        if at >= self.x[n - 1] {
            return self.y[n - 1];
        }
        // First index with x[i] > at; 1 <= i <= n - 1 here.
        let i = self.x.partition_point(|&x| x <= at).clamp(1, n - 1);
        let (xa, xb, ya, yb) = (self.x[i - 1], self.x[i], self.y[i - 1], self.y[i]);
        ya + (yb - ya) * (at - xa) / (xb - xa)
    }
}
