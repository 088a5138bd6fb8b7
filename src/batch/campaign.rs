//! The campaign file: a scenario, how many runs, the campaign seed, the dispersions and the
//! metrics; and the scenario of run i, a pure function of (campaign seed, i).
//!
//! May use: [`crate::sim`] (scenarios), [`crate::airframe`], [`crate::config`] and the rest
//! of [`crate::batch`]; nothing of [`crate::link`].
//!
//! Run i's draws come from ChaCha8 seeded with the campaign seed, on stream i, dispersion k
//! reading from word `k * 2^20` of that stream: a run's values do not depend on which other
//! runs are flown, in which order or on how many threads, and adding a dispersion at the end
//! leaves the draws of the others unchanged.

use super::metrics::MetricConfig;
use crate::airframe::Vehicle;
use crate::config::{self, ConfigError, ValidationError};
use crate::sim::Scenario;
use crate::sim::scenario::ScenarioConfig;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// Runs tried at load: the campaign is refused when none of them builds.
const PROBE_RUNS: u64 = 8;

/// Words of a run's stream reserved for each dispersion (a draw takes 2 to a few dozen).
const WORDS_PER_DISPERSION: u128 = 1 << 20;

/// The campaign file as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignConfig {
    /// The scenario: a path relative to the campaign file, or the scenario inline as a table.
    pub scenario: Value,
    /// Runs in the campaign (run indices 0 .. runs - 1).
    pub runs: u64,
    /// Seed of every draw of the campaign.
    #[serde(default)]
    pub seed: u64,
    /// What changes from run to run.
    #[serde(default)]
    pub disperse: Vec<DispersionConfig>,
    /// What each run's row reports.
    #[serde(default)]
    pub metric: Vec<MetricConfig>,
}

/// `[[disperse]]`: one scenario key and how its value is drawn. Exactly one of the
/// distribution keys.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DispersionConfig {
    /// Dotted path of a scenario key (`vehicle.mass_scale`, `params.SIM_WIND_SPD`,
    /// `initial.euler_deg[2]`, `environment.seed`).
    pub key: String,
    /// `[lo, hi]`: uniform on [lo, hi).
    pub uniform: Option<[f64; 2]>,
    /// `{ mean, sigma }`, optionally clipped to `clip = [lo, hi]`.
    pub normal: Option<NormalConfig>,
    /// A whole number uniform on [lo, hi] (both included).
    pub uniform_int: Option<[i64; 2]>,
    /// One of these values, each equally likely.
    pub list: Option<Vec<Value>>,
    /// Run i takes element i mod n: an enumeration, not a draw.
    pub sweep: Option<Vec<Value>>,
    /// `true`: a fresh seed for each run (a whole number in 0 .. 2^63 - 1).
    pub seed: Option<bool>,
    /// `"set"` (default): the draw is the value; `"add"`: added to the scenario's value;
    /// `"multiply"`: multiplies it (numbers only).
    #[serde(default)]
    pub mode: Mode,
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalConfig {
    pub mean: f64,
    pub sigma: f64,
    pub clip: Option<[f64; 2]>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    #[default]
    Set,
    Add,
    Multiply,
}

/// How one dispersion draws.
#[derive(Clone, Debug)]
enum Draw {
    Uniform(f64, f64),
    Normal(Normal<f64>, Option<[f64; 2]>),
    UniformInt(i64, i64),
    List(Vec<Value>),
    Sweep(Vec<Value>),
    Seed,
}

/// A validated dispersion.
#[derive(Clone, Debug)]
pub struct Dispersion {
    pub key: String,
    path: Vec<Step>,
    draw: Draw,
    mode: Mode,
}

/// One step of a key path: a table key or an array index.
#[derive(Clone, Debug, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// The type of a dispersed value in the run table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueKind {
    Real,
    Whole,
    Text,
}

/// A loaded, validated campaign.
#[derive(Clone, Debug)]
pub struct Campaign {
    pub file: String,
    pub text: String,
    pub runs: u64,
    pub seed: u64,
    pub dispersions: Vec<Dispersion>,
    pub metrics: Vec<MetricConfig>,
    /// The scenario document the dispersions edit.
    scenario: Table,
    /// Where the scenario came from (for messages) and what its paths resolve against.
    scenario_file: String,
    scenario_text: String,
    scenario_inline: bool,
    scenario_dir: PathBuf,
    /// The airframe, loaded once (unless a dispersion changes which one).
    airframe: Option<Vehicle>,
}

/// Run i's scenario, or why it could not be built (a row with outcome `invalid`).
pub type RunScenario = Result<Scenario, String>;

impl Campaign {
    /// Load and check a campaign file: its keys, its scenario, every dispersion's key and
    /// distribution, every metric's column, and run 0's scenario. Errors name the campaign
    /// file's line and key (or the scenario file's, for a fault in the scenario itself).
    pub fn load(path: &Path) -> Result<Campaign, ConfigError> {
        let text = config::read(path)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Campaign::from_toml(&path.display().to_string(), &text, &dir)
    }

    /// Parse campaign text; a scenario path resolves against `dir`.
    pub fn from_toml(file: &str, text: &str, dir: &Path) -> Result<Campaign, ConfigError> {
        let cfg: CampaignConfig = config::from_str(file, text)?;
        let here =
            |key: &str, msg: String| config::locate(file, text, &ValidationError::new(key, msg));
        if cfg.runs == 0 {
            return Err(here("runs", "must be at least 1".into()));
        }
        let (scenario, scenario_file, scenario_text, inline, scenario_dir) = match &cfg.scenario {
            Value::String(p) => {
                let p = dir.join(p);
                let t = config::read(&p).map_err(|e| ConfigError {
                    message: format!("{}: {}", p.display(), e.message),
                    ..here("scenario", String::new())
                })?;
                let table: Table = config::from_str(&p.display().to_string(), &t)?;
                let sdir = p.parent().map(Path::to_path_buf).unwrap_or_default();
                (table, p.display().to_string(), t, false, sdir)
            }
            Value::Table(t) => (
                t.clone(),
                file.to_string(),
                text.to_string(),
                true,
                dir.into(),
            ),
            _ => {
                return Err(here(
                    "scenario",
                    "must be a path to a scenario file or a [scenario] table".into(),
                ));
            }
        };
        let mut dispersions = Vec::new();
        for (k, d) in cfg.disperse.iter().enumerate() {
            dispersions.push(d.build(k).map_err(|e| config::locate(file, text, &e))?);
        }
        let mut scenario = scenario;
        for d in &dispersions {
            write_default_array(&mut scenario, &d.path);
        }
        for (k, d) in dispersions.iter().enumerate() {
            if dispersions[..k].iter().any(|e| e.key == d.key) {
                return Err(here(
                    &format!("disperse[{k}].key"),
                    format!("`{}` is dispersed twice", d.key),
                ));
            }
        }
        let mut campaign = Campaign {
            file: file.to_string(),
            text: text.to_string(),
            runs: cfg.runs,
            seed: cfg.seed,
            dispersions,
            metrics: cfg.metric.clone(),
            scenario,
            scenario_file,
            scenario_text,
            scenario_inline: inline,
            scenario_dir,
            airframe: None,
        };
        // the nominal scenario must load as written (errors point into it)
        let nominal_cfg: ScenarioConfig = campaign
            .scenario
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| campaign.scenario_error("", e.message()))?;
        let nominal = Scenario::from_config(
            nominal_cfg,
            &campaign.scenario_file,
            &campaign.scenario_dir,
            &|e| campaign.locate_in_scenario(e),
        )?;
        if !campaign.dispersions.iter().any(|d| d.key == "airframe") {
            let airframe =
                crate::airframe::resolve(&nominal.config.airframe, &campaign.scenario_dir)
                    .map_err(|_| here("scenario", "the airframe no longer loads".into()))?;
            campaign.airframe = Some(airframe);
        }
        for (k, d) in campaign.dispersions.iter().enumerate() {
            d.check_target(&campaign.scenario)
                .map_err(|m| here(&format!("disperse[{k}].key"), m))?;
        }
        // A wrong key or type fails every run, a draw out of its range some: refused when
        // none of the first runs builds, with run 0's error at its [[disperse]].
        let mut first_error = None;
        let mut built = None;
        for i in 0..campaign.runs.min(PROBE_RUNS) {
            match campaign.build_located(i) {
                Ok(s) => {
                    built = Some(s);
                    break;
                }
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        let Some(run0) = built else {
            return Err(first_error.expect("at least one run was tried"));
        };
        for (k, m) in campaign.metrics.iter().enumerate() {
            m.check(&run0.vehicle)
                .map_err(|msg| here(&format!("metric[{k}].{}", m.column_key()), msg))?;
            if campaign.metrics[..k].iter().any(|n| n.name == m.name) {
                return Err(here(
                    &format!("metric[{k}].name"),
                    format!("`{}` names two metrics", m.name),
                ));
            }
        }
        Ok(campaign)
    }

    /// Run `i`'s scenario, an error located at the dispersion it comes from (or in the
    /// scenario, when no dispersion is at fault).
    fn build_located(&self, i: u64) -> Result<Scenario, ConfigError> {
        let cfg = self
            .scenario_config(&self.values(i))
            .map_err(|(k, m)| self.at_dispersion(k, m))?;
        self.build(cfg, &|e| match self.dispersion_of(&e.key_path) {
            Some(k) => self.at_dispersion(k, format!("{}: {}", e.key_path, e.message)),
            None => self.locate_in_scenario(e),
        })
    }

    /// A scenario of the campaign's airframe (loaded once when no dispersion changes it).
    fn build(
        &self,
        cfg: ScenarioConfig,
        locate: &dyn Fn(&ValidationError) -> ConfigError,
    ) -> Result<Scenario, ConfigError> {
        match &self.airframe {
            Some(a) => Scenario::with_airframe(cfg, a, &self.scenario_file, locate),
            None => Scenario::from_config(cfg, &self.scenario_file, &self.scenario_dir, locate),
        }
    }

    /// The dispersed values of run `i`, in the order of the dispersions (pure in
    /// (seed, i)).
    pub fn values(&self, i: u64) -> Vec<Value> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(i);
        self.dispersions
            .iter()
            .enumerate()
            .map(|(k, d)| {
                rng.set_word_pos(k as u128 * WORDS_PER_DISPERSION);
                d.draw(&mut rng, i)
            })
            .collect()
    }

    /// The kind of each dispersion's column.
    pub fn value_kinds(&self) -> Vec<ValueKind> {
        let v0 = self.values(0);
        self.dispersions
            .iter()
            .zip(&v0)
            .map(|(d, v)| d.kind(v))
            .collect()
    }

    /// The scenario document with `values` (a run's [`Campaign::values`]) written in; an
    /// error names the dispersion (index) at fault.
    fn document(&self, values: &[Value]) -> Result<Table, (usize, String)> {
        let mut doc = self.scenario.clone();
        for (k, (d, v)) in self.dispersions.iter().zip(values).enumerate() {
            d.apply(&mut doc, v.clone()).map_err(|m| (k, m))?;
        }
        Ok(doc)
    }

    /// The scenario configuration with `values`; an error names the dispersion at fault.
    fn scenario_config(&self, values: &[Value]) -> Result<ScenarioConfig, (usize, String)> {
        Value::Table(self.document(values)?)
            .try_into()
            .map_err(|e: toml::de::Error| {
                let msg = e.message().to_string();
                let k = self
                    .dispersions
                    .iter()
                    .position(|d| msg.contains(d.leaf()))
                    .unwrap_or(0);
                (k, msg)
            })
    }

    /// Run `i`'s scenario, ready to fly; a draw the scenario refuses is the reason, in one
    /// line naming the key.
    pub fn scenario(&self, i: u64) -> RunScenario {
        self.scenario_with(&self.values(i))
    }

    /// The scenario with `values` (a run's [`Campaign::values`]).
    pub fn scenario_with(&self, values: &[Value]) -> RunScenario {
        let cfg = self
            .scenario_config(values)
            .map_err(|(k, m)| format!("{}: {m}", self.dispersions[k].key))?;
        self.build(cfg, &|e| self.locate_in_scenario(e))
            .map_err(|e| format!("{}: {}", e.key, e.message))
    }

    /// Run `i`'s scenario as a scenario file (`sixdof fly` flies it as the campaign does).
    pub fn scenario_text(&self, i: u64) -> Result<String, String> {
        let doc = self
            .document(&self.values(i))
            .map_err(|(k, m)| format!("{}: {m}", self.dispersions[k].key))?;
        toml::to_string(&doc).map_err(|e| e.to_string())
    }

    fn locate_in_scenario(&self, e: &ValidationError) -> ConfigError {
        if self.scenario_inline {
            let key = format!("scenario.{}", e.key_path);
            config::locate(
                &self.file,
                &self.text,
                &ValidationError::new(key, e.message.clone()),
            )
        } else {
            config::locate(&self.scenario_file, &self.scenario_text, e)
        }
    }

    fn scenario_error(&self, key: &str, msg: &str) -> ConfigError {
        self.locate_in_scenario(&ValidationError::new(key, msg))
    }

    fn at_dispersion(&self, k: usize, msg: String) -> ConfigError {
        config::locate(
            &self.file,
            &self.text,
            &ValidationError::new(format!("disperse[{k}].key"), msg),
        )
    }

    /// The dispersion whose key is `key` or contains it.
    fn dispersion_of(&self, key: &str) -> Option<usize> {
        let norm = |s: &str| s.replace('[', ".").replace(']', "");
        let key = norm(key);
        self.dispersions.iter().position(|d| {
            let dk = norm(&d.key);
            key == dk || key.starts_with(&format!("{dk}.")) || dk.starts_with(&format!("{key}."))
        })
    }
}

impl DispersionConfig {
    fn build(&self, k: usize) -> Result<Dispersion, ValidationError> {
        let at =
            |name: &str, msg: String| ValidationError::new(format!("disperse[{k}].{name}"), msg);
        let path = parse_path(&self.key).map_err(|m| at("key", m))?;
        let given = [
            self.uniform.is_some(),
            self.normal.is_some(),
            self.uniform_int.is_some(),
            self.list.is_some(),
            self.sweep.is_some(),
            self.seed.is_some(),
        ];
        if given.iter().filter(|g| **g).count() != 1 {
            return Err(at(
                "key",
                "give exactly one of uniform, normal, uniform_int, list, sweep, seed".into(),
            ));
        }
        let draw = if let Some([lo, hi]) = self.uniform {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(at(
                    "uniform",
                    format!("must be [lo, hi], finite, lo <= hi (got [{lo}, {hi}])"),
                ));
            }
            Draw::Uniform(lo, hi)
        } else if let Some(n) = self.normal {
            if !(n.mean.is_finite() && n.sigma.is_finite() && n.sigma >= 0.0) {
                return Err(at(
                    "normal",
                    format!("mean finite and sigma >= 0 (got {}, {})", n.mean, n.sigma),
                ));
            }
            if let Some([lo, hi]) = n.clip
                && !(lo.is_finite() && hi.is_finite() && lo <= hi)
            {
                return Err(at(
                    "normal.clip",
                    format!("must be [lo, hi], finite, lo <= hi (got [{lo}, {hi}])"),
                ));
            }
            let normal = Normal::new(n.mean, n.sigma).map_err(|e| at("normal", e.to_string()))?;
            Draw::Normal(normal, n.clip)
        } else if let Some([lo, hi]) = self.uniform_int {
            if lo > hi {
                return Err(at(
                    "uniform_int",
                    format!("must be [lo, hi] with lo <= hi (got [{lo}, {hi}])"),
                ));
            }
            Draw::UniformInt(lo, hi)
        } else if let Some(l) = &self.list {
            Draw::List(check_values(l).map_err(|m| at("list", m))?)
        } else if let Some(l) = &self.sweep {
            Draw::Sweep(check_values(l).map_err(|m| at("sweep", m))?)
        } else if self.seed == Some(true) {
            Draw::Seed
        } else {
            return Err(at("seed", "must be true (or leave it out)".into()));
        };
        let numeric = matches!(
            draw,
            Draw::Uniform(..) | Draw::Normal(..) | Draw::UniformInt(..)
        );
        if self.mode != Mode::Set && !numeric {
            return Err(at(
                "mode",
                "add and multiply need a numeric draw (uniform, normal, uniform_int)".into(),
            ));
        }
        Ok(Dispersion {
            key: self.key.clone(),
            path,
            draw,
            mode: self.mode,
        })
    }
}

/// A list's values: at least one, all of one TOML type.
fn check_values(l: &[Value]) -> Result<Vec<Value>, String> {
    let Some(first) = l.first() else {
        return Err("needs at least one value".into());
    };
    if let Some(v) = l.iter().find(|v| v.type_str() != first.type_str()) {
        return Err(format!(
            "values must be of one type: {} and {}",
            first.type_str(),
            v.type_str()
        ));
    }
    Ok(l.to_vec())
}

/// `a.b[2].c` -> [Key a, Key b, Index 2, Key c].
fn parse_path(key: &str) -> Result<Vec<Step>, String> {
    let mut out = Vec::new();
    for part in key.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(format!("`{key}` is not a dotted key path (a.b[2].c)"));
        }
        out.push(Step::Key(name.to_string()));
        while let Some(r) = rest.strip_prefix('[') {
            let end = r.find(']').ok_or_else(|| format!("`{key}`: unclosed ["))?;
            let i = r[..end]
                .parse()
                .map_err(|_| format!("`{key}`: bad index"))?;
            out.push(Step::Index(i));
            rest = &r[end + 1..];
        }
        if !rest.is_empty() {
            return Err(format!("`{key}` is not a dotted key path (a.b[2].c)"));
        }
    }
    Ok(out)
}

impl Dispersion {
    fn draw(&self, rng: &mut ChaCha8Rng, i: u64) -> Value {
        match &self.draw {
            Draw::Uniform(lo, hi) => Value::Float(lo + (hi - lo) * rng.random::<f64>()),
            Draw::Normal(n, clip) => {
                let x = n.sample(rng);
                Value::Float(match clip {
                    Some([lo, hi]) => x.clamp(*lo, *hi),
                    None => x,
                })
            }
            Draw::UniformInt(lo, hi) => Value::Integer(rng.random_range(*lo..=*hi)),
            Draw::List(l) => l[rng.random_range(0..l.len())].clone(),
            Draw::Sweep(l) => l[(i % l.len() as u64) as usize].clone(),
            Draw::Seed => Value::Integer((rng.random::<u64>() >> 1) as i64),
        }
    }

    /// The last key of the path (what a type error names).
    fn leaf(&self) -> &str {
        self.path
            .iter()
            .rev()
            .find_map(|s| match s {
                Step::Key(k) => Some(k.as_str()),
                Step::Index(_) => None,
            })
            .unwrap_or("")
    }

    fn kind(&self, v: &Value) -> ValueKind {
        match (&self.draw, self.mode, v) {
            (Draw::Seed | Draw::UniformInt(..), Mode::Set, _) => ValueKind::Whole,
            (_, Mode::Set, Value::Integer(_)) => ValueKind::Whole,
            (_, _, Value::Float(_) | Value::Integer(_)) => ValueKind::Real,
            _ => ValueKind::Text,
        }
    }

    /// For add and multiply: the scenario's value must be there and a number.
    fn check_target(&self, doc: &Table) -> Result<(), String> {
        if self.mode == Mode::Set {
            return Ok(());
        }
        match get(doc, &self.path) {
            Some(Value::Float(_) | Value::Integer(_)) => Ok(()),
            Some(v) => Err(format!(
                "`{}` is a {}, not a number to {:?}",
                self.key,
                v.type_str(),
                self.mode
            )),
            None => Err(format!(
                "`{}` is not written in the scenario: nothing to {:?}",
                self.key, self.mode
            )),
        }
    }

    /// Write the drawn value `v` into the scenario document (creating tables as needed).
    fn apply(&self, doc: &mut Table, v: Value) -> Result<(), String> {
        let v = match self.mode {
            Mode::Set => v,
            mode => {
                let base = match get(doc, &self.path) {
                    Some(Value::Float(x)) => *x,
                    Some(Value::Integer(n)) => *n as f64,
                    _ => return Err("the scenario's value is not a number".into()),
                };
                let x = match v {
                    Value::Float(x) => x,
                    Value::Integer(n) => n as f64,
                    _ => return Err("the draw is not a number".into()),
                };
                Value::Float(if mode == Mode::Add {
                    base + x
                } else {
                    base * x
                })
            }
        };
        set(doc, &self.path, v)
    }
}

/// The scenario's arrays that default to zeros when left out (each an `[f64; 3]` of the
/// scenario file with `#[serde(default)]`; docs/scenario.md gives these defaults), so that a
/// dispersion may index one the scenario does not write: `vehicle.cg_offset_body_m[0]` of
/// an airframe's own CG.
const ZERO_DEFAULT_ARRAYS: &[(&str, usize)] = &[
    ("initial.euler_deg", 3),
    ("initial.rates_dps", 3),
    ("environment.wind.steady_ned_mps", 3),
    ("vehicle.cg_offset_body_m", 3),
];

/// Write the default of a zero-default array that `path` indexes and `doc` leaves out.
fn write_default_array(doc: &mut Table, path: &[Step]) {
    let Some(at) = path.iter().position(|s| matches!(s, Step::Index(_))) else {
        return;
    };
    let keys: Vec<&str> = path[..at]
        .iter()
        .filter_map(|s| match s {
            Step::Key(k) => Some(k.as_str()),
            Step::Index(_) => None,
        })
        .collect();
    let dotted = keys.join(".");
    let Some(&(_, len)) = ZERO_DEFAULT_ARRAYS.iter().find(|(k, _)| *k == dotted) else {
        return;
    };
    if get(doc, &path[..at]).is_none() {
        let zeros = Value::Array(vec![Value::Float(0.0); len]);
        let _ = set(doc, &path[..at], zeros);
    }
}

fn get<'a>(doc: &'a Table, path: &[Step]) -> Option<&'a Value> {
    let (Step::Key(first), rest) = path.split_first()? else {
        return None;
    };
    let mut cur = doc.get(first)?;
    for s in rest {
        cur = match (s, cur) {
            (Step::Key(k), Value::Table(t)) => t.get(k)?,
            (Step::Index(i), Value::Array(a)) => a.get(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// Write `v` at `path` of table `t`, creating the tables (and empty arrays) on the way.
fn set(t: &mut Table, path: &[Step], v: Value) -> Result<(), String> {
    let Some((Step::Key(k), rest)) = path.split_first() else {
        return Err("a key path starts with a key".into());
    };
    if rest.is_empty() {
        t.insert(k.clone(), v);
        return Ok(());
    }
    let next = t.entry(k.clone()).or_insert_with(|| match rest[0] {
        Step::Key(_) => Value::Table(Table::new()),
        Step::Index(_) => Value::Array(Vec::new()),
    });
    set_in(next, rest, v)
}

/// Write `v` at `path` below the value `cur` (a table step goes through [`set`]).
fn set_in(cur: &mut Value, path: &[Step], v: Value) -> Result<(), String> {
    match (path.first(), cur) {
        (None, cur) => {
            *cur = v;
            Ok(())
        }
        (Some(Step::Key(_)), Value::Table(t)) => set(t, path, v),
        (Some(Step::Index(i)), Value::Array(a)) => {
            let len = a.len();
            match a.get_mut(*i) {
                Some(e) => set_in(e, &path[1..], v),
                None => Err(format!(
                    "index {i} is past the end of an array of {len} (write the array in the \
                     scenario)"
                )),
            }
        }
        (Some(Step::Key(k)), other) => Err(format!(
            "`{k}` is inside a {}, not a table",
            other.type_str()
        )),
        (Some(Step::Index(i)), other) => Err(format!(
            "[{i}] indexes a {}, not an array",
            other.type_str()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_paths_parse_with_indices() {
        assert_eq!(
            parse_path("initial.euler_deg[2]").unwrap(),
            vec![
                Step::Key("initial".into()),
                Step::Key("euler_deg".into()),
                Step::Index(2)
            ]
        );
        assert!(parse_path("a..b").is_err());
        assert!(parse_path("a[x]").is_err());
    }
}
