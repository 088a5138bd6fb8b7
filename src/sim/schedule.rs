//! Control schedules: what a scenario commands on each channel as a function of time.
//!
//! May use: [`crate::config`]; nothing above the simulation.

use crate::config::ValidationError;
use serde::Deserialize;

/// One `[[controls]]` entry of a scenario, as written. Entries on the same channel add up,
/// so a doublet can ride on a constant trim value.
///
/// ```toml
/// [[controls]]
/// channel = 7
/// kind = "doublet"      # constant | step | doublet | ramp | table
/// t_s = 5.0             # constant: value; step: t_s, before (0), after;
/// half_period_s = 0.5   # doublet: t_s, half_period_s, amplitude;
/// amplitude = 0.1       # ramp: t_start_s, t_end_s, from, to; table: times_s, values
/// ```
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlEntry {
    /// Autopilot output channel, 0..15 (normalised: motors 0..1, servos -1..1).
    pub channel: usize,
    pub kind: ShapeKind,
    pub value: Option<f64>,
    pub t_s: Option<f64>,
    pub before: Option<f64>,
    pub after: Option<f64>,
    pub half_period_s: Option<f64>,
    pub amplitude: Option<f64>,
    pub t_start_s: Option<f64>,
    pub t_end_s: Option<f64>,
    pub from: Option<f64>,
    pub to: Option<f64>,
    pub times_s: Option<Vec<f64>>,
    pub values: Option<Vec<f64>>,
}

/// The `kind` of a control entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeKind {
    Constant,
    Step,
    Doublet,
    Ramp,
    Table,
}

impl ControlEntry {
    /// The shape this entry describes; `path` is its key path (`controls[2]`) for messages.
    pub fn shape(&self, path: &str) -> Result<Shape, ValidationError> {
        let need = |key: &str, v: Option<f64>| {
            v.ok_or_else(|| {
                ValidationError::new(
                    format!("{path}.{key}"),
                    format!("missing key `{key}`, required for kind = {:?}", self.kind),
                )
            })
        };
        let given: [(&str, bool); 13] = [
            ("value", self.value.is_some()),
            ("t_s", self.t_s.is_some()),
            ("before", self.before.is_some()),
            ("after", self.after.is_some()),
            ("half_period_s", self.half_period_s.is_some()),
            ("amplitude", self.amplitude.is_some()),
            ("t_start_s", self.t_start_s.is_some()),
            ("t_end_s", self.t_end_s.is_some()),
            ("from", self.from.is_some()),
            ("to", self.to.is_some()),
            ("times_s", self.times_s.is_some()),
            ("values", self.values.is_some()),
            ("channel", true),
        ];
        let allowed: &[&str] = match self.kind {
            ShapeKind::Constant => &["value"],
            ShapeKind::Step => &["t_s", "before", "after"],
            ShapeKind::Doublet => &["t_s", "half_period_s", "amplitude"],
            ShapeKind::Ramp => &["t_start_s", "t_end_s", "from", "to"],
            ShapeKind::Table => &["times_s", "values"],
        };
        if let Some((key, _)) = given
            .iter()
            .find(|(k, g)| *g && *k != "channel" && !allowed.contains(k))
        {
            return Err(ValidationError::new(
                format!("{path}.{key}"),
                format!(
                    "`{key}` does not apply to kind = {:?} (expected {})",
                    self.kind,
                    allowed.join(", ")
                ),
            ));
        }
        let shape = match self.kind {
            ShapeKind::Constant => Shape::Constant {
                value: need("value", self.value)?,
            },
            ShapeKind::Step => Shape::Step {
                t_s: need("t_s", self.t_s)?,
                before: self.before.unwrap_or(0.0),
                after: need("after", self.after)?,
            },
            ShapeKind::Doublet => Shape::Doublet {
                t_s: need("t_s", self.t_s)?,
                half_period_s: need("half_period_s", self.half_period_s)?,
                amplitude: need("amplitude", self.amplitude)?,
            },
            ShapeKind::Ramp => Shape::Ramp {
                t_start_s: need("t_start_s", self.t_start_s)?,
                t_end_s: need("t_end_s", self.t_end_s)?,
                from: need("from", self.from)?,
                to: need("to", self.to)?,
            },
            ShapeKind::Table => Shape::Table {
                t_s: self.times_s.clone().ok_or_else(|| {
                    ValidationError::new(
                        format!("{path}.times_s"),
                        "missing key `times_s`, required for kind = Table",
                    )
                })?,
                value: self.values.clone().ok_or_else(|| {
                    ValidationError::new(
                        format!("{path}.values"),
                        "missing key `values`, required for kind = Table",
                    )
                })?,
            },
        };
        shape.validate(path)?;
        Ok(shape)
    }
}

/// The shape of a command over time (normalised units).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// `value` for all time.
    Constant { value: f64 },
    /// `before` until `t_s`, `after` from then on.
    Step { t_s: f64, before: f64, after: f64 },
    /// +amplitude for `half_period_s` from `t_s`, then -amplitude for as long, then 0.
    Doublet {
        t_s: f64,
        half_period_s: f64,
        amplitude: f64,
    },
    /// Linear from `from` at `t_start_s` to `to` at `t_end_s`, held outside.
    Ramp {
        t_start_s: f64,
        t_end_s: f64,
        from: f64,
        to: f64,
    },
    /// Linear interpolation in a time/value table, held at the ends.
    Table { t_s: Vec<f64>, value: Vec<f64> },
}

impl Shape {
    /// Command at time `t`.
    pub fn value_at(&self, t: f64) -> f64 {
        match self {
            Shape::Constant { value } => *value,
            Shape::Step { t_s, before, after } => {
                if t < *t_s {
                    *before
                } else {
                    *after
                }
            }
            Shape::Doublet {
                t_s,
                half_period_s,
                amplitude,
            } => {
                if t < *t_s || t >= t_s + 2.0 * half_period_s {
                    0.0
                } else if t < t_s + half_period_s {
                    *amplitude
                } else {
                    -*amplitude
                }
            }
            Shape::Ramp {
                t_start_s,
                t_end_s,
                from,
                to,
            } => {
                if t <= *t_start_s {
                    *from
                } else if t >= *t_end_s {
                    *to
                } else {
                    from + (to - from) * (t - t_start_s) / (t_end_s - t_start_s)
                }
            }
            Shape::Table { t_s, value } => interpolate(t_s, value, t),
        }
    }

    /// Check the numbers; `path` is this entry's key path for messages.
    pub fn validate(&self, path: &str) -> Result<(), ValidationError> {
        let finite = |key: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(ValidationError::new(
                    format!("{path}.{key}"),
                    format!("must be finite (got {v})"),
                ))
            }
        };
        match self {
            Shape::Constant { value } => finite("value", *value),
            Shape::Step { t_s, before, after } => {
                finite("t_s", *t_s)?;
                finite("before", *before)?;
                finite("after", *after)
            }
            Shape::Doublet {
                t_s,
                half_period_s,
                amplitude,
            } => {
                finite("t_s", *t_s)?;
                finite("amplitude", *amplitude)?;
                if !(*half_period_s > 0.0 && half_period_s.is_finite()) {
                    return Err(ValidationError::new(
                        format!("{path}.half_period_s"),
                        format!("must be > 0 (got {half_period_s})"),
                    ));
                }
                Ok(())
            }
            Shape::Ramp {
                t_start_s,
                t_end_s,
                from,
                to,
            } => {
                finite("from", *from)?;
                finite("to", *to)?;
                if !(t_end_s > t_start_s && t_start_s.is_finite() && t_end_s.is_finite()) {
                    return Err(ValidationError::new(
                        format!("{path}.t_end_s"),
                        format!(
                            "must be finite and after t_start_s (got {t_start_s} .. {t_end_s})"
                        ),
                    ));
                }
                Ok(())
            }
            Shape::Table { t_s, value } => {
                if t_s.len() != value.len() || t_s.is_empty() {
                    return Err(ValidationError::new(
                        format!("{path}.values"),
                        format!(
                            "must have as many entries as times_s, at least one (got {} and {})",
                            value.len(),
                            t_s.len()
                        ),
                    ));
                }
                if t_s.iter().chain(value.iter()).any(|v| !v.is_finite()) {
                    return Err(ValidationError::new(
                        format!("{path}.t_s"),
                        "entries must be finite",
                    ));
                }
                if t_s.windows(2).any(|w| w[1] <= w[0]) {
                    return Err(ValidationError::new(
                        format!("{path}.times_s"),
                        "times must be strictly increasing",
                    ));
                }
                Ok(())
            }
        }
    }
}

/// Linear interpolation in `(x, y)`, clamped to the end values. `x` strictly increasing.
pub fn interpolate(x: &[f64], y: &[f64], at: f64) -> f64 {
    let n = x.len();
    if n == 0 {
        return 0.0;
    }
    if at <= x[0] {
        return y[0];
    }
    if at >= x[n - 1] {
        return y[n - 1];
    }
    let i = x.partition_point(|&v| v <= at);
    let (x0, x1, y0, y1) = (x[i - 1], x[i], y[i - 1], y[i]);
    y0 + (y1 - y0) * (at - x0) / (x1 - x0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doublet_is_plus_then_minus_then_zero() {
        let d = Shape::Doublet {
            t_s: 1.0,
            half_period_s: 0.5,
            amplitude: 0.2,
        };
        assert_eq!(d.value_at(0.99), 0.0);
        assert_eq!(d.value_at(1.2), 0.2);
        assert_eq!(d.value_at(1.7), -0.2);
        assert_eq!(d.value_at(2.0), 0.0);
    }

    #[test]
    fn ramp_and_table_interpolate_linearly_and_hold_at_the_ends() {
        let r = Shape::Ramp {
            t_start_s: 0.0,
            t_end_s: 2.0,
            from: 0.0,
            to: 1.0,
        };
        assert_eq!(r.value_at(-1.0), 0.0);
        assert_eq!(r.value_at(0.5), 0.25);
        assert_eq!(r.value_at(3.0), 1.0);
        let t = Shape::Table {
            t_s: vec![0.0, 1.0, 3.0],
            value: vec![0.0, 1.0, -1.0],
        };
        assert_eq!(t.value_at(2.0), 0.0);
        assert_eq!(t.value_at(10.0), -1.0);
    }

    #[test]
    fn a_table_with_unsorted_times_is_refused_with_its_key() {
        let t = Shape::Table {
            t_s: vec![0.0, 2.0, 1.0],
            value: vec![0.0, 1.0, 2.0],
        };
        let e = t.validate("controls[0]").unwrap_err();
        assert_eq!(e.key_path, "controls[0].times_s");
    }
}
