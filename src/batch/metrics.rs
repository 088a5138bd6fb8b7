//! What a run's row reports about its flight: the minimum, maximum, largest magnitude, mean
//! or final value of a CSV column (the columns of `sixdof fly`), or the time a column first
//! crosses a threshold, over the scenario's output rows (its `output_rate_hz`, every step
//! without it). A metric never reached (an event that did not happen) is empty.
//!
//! May use: [`crate::sim`] (the CSV columns and the world) and [`crate::airframe`]; nothing
//! of [`crate::link`].
//!
//! ```toml
//! [[metric]]
//! name = "max_bank_rad"
//! max_abs = "phi_rad"
//!
//! [[metric]]
//! name = "t_below_900m_s"
//! first_time = { column = "alt_ellipsoid_m", below = 900.0 }
//! ```

use crate::airframe::Vehicle;
use crate::sim::World;
use crate::sim::output::{COLUMNS, effector_columns, effector_value, values};
use serde::Deserialize;

/// `[[metric]]` of a campaign file: a name and exactly one statistic.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricConfig {
    /// The run table's column name.
    pub name: String,
    pub min: Option<String>,
    pub max: Option<String>,
    /// The largest |value|.
    pub max_abs: Option<String>,
    /// The mean over the rows.
    pub mean: Option<String>,
    /// The value at the last row (the end, or the impact of a crash).
    #[serde(rename = "final")]
    pub last: Option<String>,
    /// The time of the first row at which `column` is below or above a value.
    pub first_time: Option<EventConfig>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EventConfig {
    pub column: String,
    pub below: Option<f64>,
    pub above: Option<f64>,
}

#[derive(Clone, Copy, Debug)]
enum Stat {
    Min,
    Max,
    MaxAbs,
    Mean,
    Last,
    Below(f64),
    Above(f64),
}

/// Where a column's value comes from.
#[derive(Clone, Copy, Debug)]
enum Source {
    Common(usize),
    Effector(usize),
}

/// The metrics of one run, accumulated row by row (no allocation per row).
#[derive(Clone, Debug)]
pub struct Tracker {
    items: Vec<(Source, Stat, f64, u64)>,
    t_index: usize,
}

impl MetricConfig {
    fn stat(&self) -> Result<(&str, Stat), String> {
        let mut found = Vec::new();
        let pairs = [
            (&self.min, Stat::Min),
            (&self.max, Stat::Max),
            (&self.max_abs, Stat::MaxAbs),
            (&self.mean, Stat::Mean),
            (&self.last, Stat::Last),
        ];
        for (c, s) in pairs {
            if let Some(c) = c {
                found.push((c.as_str(), s));
            }
        }
        if let Some(e) = &self.first_time {
            let s = match (e.below, e.above) {
                (Some(b), None) if b.is_finite() => Stat::Below(b),
                (None, Some(a)) if a.is_finite() => Stat::Above(a),
                _ => return Err("first_time needs exactly one of below, above (finite)".into()),
            };
            found.push((e.column.as_str(), s));
        }
        match found.as_slice() {
            [one] => Ok(*one),
            _ => Err("give exactly one of min, max, max_abs, mean, final, first_time".into()),
        }
    }

    /// The key of the campaign file an error of this metric points at.
    pub fn column_key(&self) -> &'static str {
        match () {
            _ if self.min.is_some() => "min",
            _ if self.max.is_some() => "max",
            _ if self.max_abs.is_some() => "max_abs",
            _ if self.mean.is_some() => "mean",
            _ if self.last.is_some() => "final",
            _ if self.first_time.is_some() => "first_time",
            _ => "name",
        }
    }

    /// The statistic and its column exist for `vehicle`.
    pub fn check(&self, vehicle: &Vehicle) -> Result<(), String> {
        let (column, _) = self.stat()?;
        source(column, vehicle).map(|_| ())
    }
}

fn source(column: &str, vehicle: &Vehicle) -> Result<Source, String> {
    if let Some(i) = COLUMNS.iter().position(|c| *c == column) {
        return Ok(Source::Common(i));
    }
    let eff = effector_columns(vehicle);
    match eff.iter().position(|c| c == column) {
        Some(j) => Ok(Source::Effector(j)),
        None => Err(format!(
            "`{column}` is not a column of `sixdof fly`'s CSV for {} (docs/campaigns.md \
             lists them; this vehicle's own: {})",
            vehicle.name,
            eff.join(", ")
        )),
    }
}

impl Tracker {
    /// The trackers of `metrics` for a run of `vehicle` (checked at load for run 0; a run
    /// whose vehicle lacks a column gets the reason).
    pub fn new(metrics: &[MetricConfig], vehicle: &Vehicle) -> Result<Tracker, String> {
        let mut items = Vec::with_capacity(metrics.len());
        for m in metrics {
            let (column, stat) = m.stat()?;
            let init = match stat {
                Stat::Min => f64::INFINITY,
                Stat::Max | Stat::MaxAbs => f64::NEG_INFINITY,
                Stat::Mean => 0.0,
                Stat::Last | Stat::Below(_) | Stat::Above(_) => f64::NAN,
            };
            items.push((source(column, vehicle)?, stat, init, 0));
        }
        Ok(Tracker { items, t_index: 0 })
    }

    /// Take one output row of `world`.
    pub fn row(&mut self, world: &World) {
        let common = values(world);
        let t = common[self.t_index];
        for (src, stat, acc, n) in &mut self.items {
            let v = match *src {
                Source::Common(i) => common[i],
                Source::Effector(j) => effector_value(world, j),
            };
            match *stat {
                Stat::Min => *acc = acc.min(v),
                Stat::Max => *acc = acc.max(v),
                Stat::MaxAbs => *acc = acc.max(v.abs()),
                Stat::Mean => *acc += v,
                Stat::Last => *acc = v,
                Stat::Below(x) => {
                    if acc.is_nan() && v < x {
                        *acc = t;
                    }
                }
                Stat::Above(x) => {
                    if acc.is_nan() && v > x {
                        *acc = t;
                    }
                }
            }
            *n += 1;
        }
    }

    /// The metrics' values; `None` where there is none (no row, or an event not reached).
    pub fn finish(&self) -> Vec<Option<f64>> {
        self.items
            .iter()
            .map(|&(_, stat, acc, n)| {
                let v = match stat {
                    Stat::Mean if n > 0 => acc / n as f64,
                    _ if n == 0 => f64::NAN,
                    _ => acc,
                };
                v.is_finite().then_some(v)
            })
            .collect()
    }
}
