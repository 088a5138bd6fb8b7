//! Scenario files: an airframe, an initial condition, an environment, a control schedule,
//! and how long and how finely to fly. `sixdof fly SCENARIO.toml --out FILE.csv` runs one.
//!
//! May use: [`crate::airframe`], [`crate::atmosphere`], [`crate::config`],
//! [`crate::dynamics`], [`crate::earth`], [`crate::frames`], [`crate::ground`],
//! [`crate::sensors`], [`crate::variation`] and the rest of [`crate::sim`] (the parameters, the schedules, the
//! world); nothing above the simulation.

use super::params::{self, Param, ParamChangeConfig, ParamSchedule, Source};
use super::schedule::{ControlEntry, Shape};
use super::world::{CHANNELS, ChannelCommands, Environment, World};
use crate::airframe::Vehicle;
use crate::atmosphere::{AtmosphereConfig, Wind, WindConfig};
use crate::config::{self, ConfigError, ValidationError};
use crate::dynamics::{Method, RigidBodyState};
use crate::earth::{Earth, EarthConfig, Geodetic};
use crate::frames::{Vec3, quat_from_euler};
use crate::sensors::Sensors;
use crate::variation::VehicleVariation;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The scenario file as written.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioConfig {
    /// A built-in airframe name (`sphere`, `quadx`, ...) or a path to an airframe file,
    /// relative to the scenario file.
    pub airframe: String,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Integration step, s (default 1/250 s, PX4's sensor rate).
    #[serde(default = "default_dt")]
    pub dt_s: f64,
    /// `rk4` (default), `ab2` or `euler`.
    #[serde(default)]
    pub integrator: Method,
    /// CSV rows per second of simulated time (default: every step).
    pub output_rate_hz: Option<f64>,
    pub initial: InitialCondition,
    #[serde(default)]
    pub environment: EnvironmentConfig,
    /// Whether the autopilot outputs are armed (motors may run); default true.
    #[serde(default = "yes")]
    pub armed: bool,
    /// Channel commands over time.
    #[serde(default)]
    pub controls: Vec<ControlEntry>,
    /// Simulation parameters at the start ([`crate::sim::params`]), `NAME = value`.
    #[serde(default)]
    pub params: BTreeMap<String, f64>,
    /// Parameter changes at simulation times.
    #[serde(default)]
    pub param_changes: Vec<ParamChangeConfig>,
    /// The vehicle varied from its airframe file (mass, inertia, CG, aero scales).
    #[serde(default)]
    pub vehicle: VehicleVariation,
}

fn yes() -> bool {
    true
}

fn default_dt() -> f64 {
    super::DEFAULT_DT_S
}

/// `[initial]`: where the vehicle starts and how it moves.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialCondition {
    /// Geodetic latitude of the start (and of home), deg.
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// Height above the WGS-84 ellipsoid, m.
    pub alt_m: f64,
    /// Home altitude, m: the origin of the local NED frame (default: the start altitude).
    pub home_alt_m: Option<f64>,
    /// Earth-relative velocity in body axes (u, v, w), m/s. Excludes `airspeed_mps`.
    pub velocity_body_mps: Option<[f64; 3]>,
    /// True airspeed, m/s, along the direction given by `alpha_deg` and `beta_deg`.
    pub airspeed_mps: Option<f64>,
    #[serde(default)]
    pub alpha_deg: f64,
    #[serde(default)]
    pub beta_deg: f64,
    /// Euler angles 3-2-1 `[phi, theta, psi]`, deg.
    #[serde(default)]
    pub euler_deg: [f64; 3],
    /// Body rates `[p, q, r]`, deg/s, relative to the frame `rates_relative_to` names.
    #[serde(default)]
    pub rates_dps: [f64; 3],
    /// `earth` (default) or `inertial` (the NESC check cases start at zero inertial rate).
    #[serde(default)]
    pub rates_relative_to: RateFrame,
    /// Start at rest on the ground at home, in the pose the gear settles to (needs a
    /// `[ground]` in the airframe; `alt_m` must then equal the home altitude, and only the
    /// heading `euler_deg[2]` is used).
    #[serde(default)]
    pub on_ground: bool,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RateFrame {
    #[default]
    Earth,
    Inertial,
}

/// `[environment]`.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentConfig {
    #[serde(default)]
    pub earth: EarthConfig,
    #[serde(default)]
    pub atmosphere: AtmosphereConfig,
    #[serde(default)]
    pub wind: WindConfig,
    /// Seed of every random process of the run (turbulence, sensor noise).
    #[serde(default)]
    pub seed: u64,
    /// Calendar date of the flight, `YYYY-MM-DD`, for the World Magnetic Model (default:
    /// the airframe's `sensors.mag.wmm_date`).
    pub date: Option<String>,
}

/// A world file (`sixdof run --world FILE`): where and how a vehicle starts, and the
/// environment, without the scenario's airframe, duration and control schedule. The
/// `[initial]` and `[environment]` tables are those of a scenario file, parsed by the same
/// types; unknown keys are rejected. `[initial]` may be left out (the vehicle then rests on
/// its gear at the run's home): a world file may hold only wind. A scenario file is a world
/// file too: its scenario-only keys ([`WorldFile::SCENARIO_ONLY`]) are read and ignored
/// ([`WorldFile::ignored_scenario_keys`] says which, for the run to say once).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldFile {
    #[serde(default)]
    pub initial: Option<InitialCondition>,
    #[serde(default)]
    pub environment: EnvironmentConfig,
    /// As a scenario file's `[params]`.
    #[serde(default)]
    pub params: BTreeMap<String, f64>,
    /// As a scenario file's `[[param_changes]]`.
    #[serde(default)]
    pub param_changes: Vec<ParamChangeConfig>,
    /// As a scenario file's `[vehicle]`.
    #[serde(default)]
    pub vehicle: VehicleVariation,
    // A scenario file's own keys: accepted, unused (the run has its own airframe, no end,
    // the autopilot's controls and step).
    #[serde(default)]
    airframe: Option<toml::Value>,
    #[serde(default)]
    duration_s: Option<toml::Value>,
    #[serde(default)]
    dt_s: Option<toml::Value>,
    #[serde(default)]
    integrator: Option<toml::Value>,
    #[serde(default)]
    output_rate_hz: Option<toml::Value>,
    #[serde(default)]
    armed: Option<toml::Value>,
    #[serde(default)]
    controls: Option<toml::Value>,
}

impl WorldFile {
    /// The keys of a scenario file that a world file reads and ignores.
    pub const SCENARIO_ONLY: [&'static str; 7] = [
        "airframe",
        "duration_s",
        "dt_s",
        "integrator",
        "output_rate_hz",
        "armed",
        "controls",
    ];

    /// Parse world-file text; `file` names it in messages.
    pub fn from_toml(file: &str, text: &str) -> Result<WorldFile, ConfigError> {
        config::from_str(file, text)
    }

    /// A world of these tables (no scenario-only keys).
    pub fn new(
        initial: Option<InitialCondition>,
        environment: EnvironmentConfig,
        params: BTreeMap<String, f64>,
        param_changes: Vec<ParamChangeConfig>,
        vehicle: VehicleVariation,
    ) -> WorldFile {
        WorldFile {
            initial,
            environment,
            params,
            param_changes,
            vehicle,
            airframe: None,
            duration_s: None,
            dt_s: None,
            integrator: None,
            output_rate_hz: None,
            armed: None,
            controls: None,
        }
    }

    /// The scenario-only keys the file gives (it is a scenario file), in
    /// [`WorldFile::SCENARIO_ONLY`] order.
    pub fn ignored_scenario_keys(&self) -> Vec<&'static str> {
        let given = [
            self.airframe.is_some(),
            self.duration_s.is_some(),
            self.dt_s.is_some(),
            self.integrator.is_some(),
            self.output_rate_hz.is_some(),
            self.armed.is_some(),
            self.controls.is_some(),
        ];
        Self::SCENARIO_ONLY
            .iter()
            .zip(given)
            .filter_map(|(k, g)| g.then_some(*k))
            .collect()
    }

    /// The airframe a scenario file names (for the note that `--airframe` flies instead).
    pub fn scenario_airframe(&self) -> Option<&str> {
        self.airframe.as_ref().and_then(|v| v.as_str())
    }
}

impl InitialCondition {
    /// At rest on the ground at a point (the gear's rest pose, heading north).
    pub fn on_ground_at(lat_deg: f64, lon_deg: f64, alt_m: f64) -> Self {
        InitialCondition {
            lat_deg,
            lon_deg,
            alt_m,
            home_alt_m: None,
            velocity_body_mps: None,
            airspeed_mps: None,
            alpha_deg: 0.0,
            beta_deg: 0.0,
            euler_deg: [0.0; 3],
            rates_dps: [0.0; 3],
            rates_relative_to: RateFrame::Earth,
            on_ground: true,
        }
    }
}

/// Steps beyond which a run is warned of ([`Scenario::step_count_warning`]): about a minute
/// of computing for the cheapest vehicle (a quadx on the ground runs ~1.8 million steps a
/// second), far beyond a sensible step for any duration a file asks.
pub const LARGE_RUN_STEPS: u64 = 100_000_000;

/// A loaded, validated scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub config: ScenarioConfig,
    /// The control schedule: (channel, shape) per `[[controls]]` entry.
    pub schedule: Vec<(usize, Shape)>,
    pub vehicle: Vehicle,
    /// The sensors at rest, built and validated at load.
    pub sensors: Sensors,
    /// `[params]`, checked against the registry and the vehicle.
    pub params: Vec<(Param, f64)>,
    /// `[[param_changes]]`, checked and in time order.
    pub param_schedule: ParamSchedule,
    /// Where the scenario came from (for messages).
    pub file: String,
}

impl Scenario {
    /// Load a scenario file and the airframe it names.
    pub fn load(path: &Path) -> Result<Scenario, ConfigError> {
        let text = config::read(path)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Scenario::from_toml(&path.display().to_string(), &text, &dir)
    }

    /// Parse scenario text; airframe paths resolve against `dir`.
    pub fn from_toml(file: &str, text: &str, dir: &Path) -> Result<Scenario, ConfigError> {
        let cfg: ScenarioConfig = config::from_str(file, text)?;
        Scenario::from_config(cfg, file, dir, &|e| config::locate(file, text, e))
    }

    /// A scenario from its parsed configuration (built in code, or read from a file):
    /// validates it and loads the airframe, whose path resolves against `dir`. `file` names
    /// the scenario in messages; `locate` turns an error at a dotted key into a
    /// [`ConfigError`] that points at where the user wrote that value.
    pub fn from_config(
        cfg: ScenarioConfig,
        file: &str,
        dir: &Path,
        locate: &dyn Fn(&ValidationError) -> ConfigError,
    ) -> Result<Scenario, ConfigError> {
        // the scenario's own keys first, then the airframe file (the order of the messages)
        cfg.validate().map_err(|e| locate(&e))?;
        let airframe = crate::airframe::resolve(&cfg.airframe, dir).map_err(|e| match e {
            crate::airframe::AirframeError::Unknown(msg) => {
                locate(&ValidationError::new("airframe", msg))
            }
            crate::airframe::AirframeError::Config(c) => c,
        })?;
        Scenario::with_airframe(cfg, &airframe, file, locate)
    }

    /// As [`Scenario::from_config`], with the airframe `cfg.airframe` names already loaded
    /// (a campaign loads it once for all its runs).
    pub fn with_airframe(
        cfg: ScenarioConfig,
        airframe: &Vehicle,
        file: &str,
        locate: &dyn Fn(&ValidationError) -> ConfigError,
    ) -> Result<Scenario, ConfigError> {
        let schedule = cfg.validate().map_err(|e| locate(&e))?;
        let vehicle = cfg.vehicle.apply(airframe).map_err(|e| locate(&e))?;
        let mut sensors_cfg = vehicle.sensors.clone();
        if let Some(d) = &cfg.environment.date {
            sensors_cfg.mag.wmm_date = d.clone();
        }
        let sensors = Sensors::new(&sensors_cfg, cfg.environment.seed, cfg.dt_s).map_err(|e| {
            let key = if e.key_path.ends_with("wmm_date") && cfg.environment.date.is_some() {
                "environment.date".to_string()
            } else {
                "dt_s".to_string()
            };
            locate(&ValidationError::new(
                key,
                format!("{}: {}", e.key_path, e.message),
            ))
        })?;
        if cfg.initial.on_ground {
            let Some(g) = &vehicle.ground else {
                return Err(locate(&ValidationError::new(
                    "initial.on_ground",
                    format!(
                        "{} has no [ground] contacts to rest on: start it in the air \
                         (on_ground = false, with alt_m, airspeed_mps and euler_deg)",
                        vehicle.name
                    ),
                )));
            };
            let lat = cfg.initial.lat_deg.to_radians();
            g.rest_pose(
                vehicle.mass.mass_kg,
                crate::earth::wgs84::normal_gravity(lat, cfg.initial.alt_m),
            )
            .map_err(|e| locate(&ValidationError::new("initial.on_ground", e.message)))?;
        }
        let engines = vehicle.propulsors.len();
        let params = params::validate_params(&cfg.params, engines).map_err(|e| locate(&e))?;
        let param_schedule =
            params::validate_schedule(&cfg.param_changes, engines).map_err(|e| locate(&e))?;
        Ok(Scenario {
            config: cfg,
            schedule,
            vehicle,
            sensors,
            params,
            param_schedule,
            file: file.to_string(),
        })
    }

    /// Number of steps in the run.
    pub fn steps(&self) -> u64 {
        (self.config.duration_s / self.config.dt_s).round() as u64
    }

    /// A warning when the run has more than [`LARGE_RUN_STEPS`] steps (a `dt_s` far below
    /// what the duration needs, `1e-9` for a minute): what it asks and what it costs.
    pub fn step_count_warning(&self) -> Option<String> {
        let steps = self.steps();
        (steps > LARGE_RUN_STEPS).then(|| {
            let c = &self.config;
            format!(
                "{}: duration_s = {} s at dt_s = {} s is {steps:.3e} steps, hours of computing \
                 at a few million steps a second (more than {LARGE_RUN_STEPS:.0e} steps warns); \
                 the default dt_s is 1/250 s",
                self.file, c.duration_s, c.dt_s
            )
        })
    }

    /// The world at the initial condition.
    pub fn world(&self) -> World {
        let c = &self.config;
        let ic = &c.initial;
        let home =
            Geodetic::from_degrees(ic.lat_deg, ic.lon_deg, ic.home_alt_m.unwrap_or(ic.alt_m));
        let earth = Earth::new(&c.environment.earth, home);
        let rest = self.rest_pose(&earth);
        let start_alt = match &rest {
            Some(r) => home.alt_m + r.height_agl_m,
            None => ic.alt_m,
        };
        let start = Geodetic::from_degrees(ic.lat_deg, ic.lon_deg, start_alt);
        let position_e = earth.position_e(&start);
        let psi = ic.euler_deg[2].to_radians();
        let attitude_ned = match &rest {
            Some(r) => r.attitude(psi),
            None => quat_from_euler(
                ic.euler_deg[0].to_radians(),
                ic.euler_deg[1].to_radians(),
                psi,
            ),
        };
        let ned_from_e = earth.ned_from_e(&position_e);
        let attitude = ned_from_e.inverse() * attitude_ned; // body -> E
        let wind = Wind::new(&c.environment.wind, c.environment.seed);
        // the start's velocity over the ground, from its airspeed in the wind at the start
        let velocity_in = |wind: &Wind| match (ic.velocity_body_mps, ic.airspeed_mps) {
            _ if rest.is_some() => Vec3::zeros(),
            (Some(v), _) => Vec3::from(v),
            (None, Some(tas)) => {
                let (a, b) = (ic.alpha_deg.to_radians(), ic.beta_deg.to_radians());
                let v_air_b = Vec3::new(a.cos() * b.cos(), b.sin(), a.sin() * b.cos()) * tas;
                let wind_b =
                    attitude_ned.inverse_transform_vector(&wind.wind_ned(ic.alt_m - home.alt_m));
                v_air_b + wind_b
            }
            (None, None) => Vec3::zeros(),
        };
        let velocity_b = velocity_in(&wind);
        let rates =
            Vec3::new(ic.rates_dps[0], ic.rates_dps[1], ic.rates_dps[2]).map(f64::to_radians);
        let rates = if rest.is_some() { Vec3::zeros() } else { rates };
        let omega_b = match ic.rates_relative_to {
            RateFrame::Inertial => rates,
            RateFrame::Earth => rates + attitude.inverse_transform_vector(&earth.omega_ie_e()),
        };
        let initial = RigidBodyState {
            position_e,
            velocity_b,
            attitude,
            omega_b,
        };
        let env = Environment {
            earth,
            atmosphere: c.environment.atmosphere,
            wind,
        };
        let mut world = World::new(
            self.vehicle.clone(),
            env,
            initial,
            c.integrator,
            c.dt_s,
            self.sensors.clone(),
        );
        for &(p, v) in &self.params {
            // checked at load against the same registry and vehicle
            if let Err(e) = world.set_param(p, v, Source::File) {
                tracing::error!("{}: [params] {e}", self.file);
            }
        }
        if self
            .params
            .iter()
            .any(|(p, _)| matches!(p, Param::WindSpd | Param::WindDir))
        {
            // the start's airspeed is relative to the wind the parameters set
            let mut x = *world.state();
            x.velocity_b = velocity_in(&world.environment().wind);
            world.set_initial_state(x);
        }
        world.set_param_schedule(self.param_schedule.clone());
        // start with the servos and motors where the schedule puts them at t = 0, so a
        // trimmed scenario starts trimmed rather than with spinning-up motors
        world.settle_effectors(&self.commands_at(0.0), c.armed);
        world
    }

    /// The pose the gear settles to, for an `on_ground` start (validated at load).
    fn rest_pose(&self, earth: &Earth) -> Option<crate::ground::RestPose> {
        if !self.config.initial.on_ground {
            return None;
        }
        let g_local = earth.gravity_e(&earth.position_e(&earth.home())).norm();
        self.vehicle
            .ground
            .as_ref()?
            .rest_pose(self.vehicle.mass.mass_kg, g_local)
            .ok()
    }

    /// Channel commands of the schedule at time `t`.
    pub fn commands_at(&self, t: f64) -> ChannelCommands {
        let mut ch = [0.0; CHANNELS];
        for (channel, shape) in &self.schedule {
            ch[*channel] += shape.value_at(t);
        }
        ch
    }
}

impl ScenarioConfig {
    /// Check the numbers and build the control schedule.
    fn validate(&self) -> Result<Vec<(usize, Shape)>, ValidationError> {
        let positive = |key: &str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(ValidationError::new(
                    key,
                    format!("must be > 0 and finite (got {v})"),
                ))
            }
        };
        positive("duration_s", self.duration_s)?;
        positive("dt_s", self.dt_s)?;
        if self.dt_s > 0.1 {
            return Err(ValidationError::new(
                "dt_s",
                format!("must be <= 0.1 s (got {})", self.dt_s),
            ));
        }
        if let Some(r) = self.output_rate_hz {
            positive("output_rate_hz", r)?;
        }
        if let crate::earth::EarthConfig::Round { radius_m, .. } = self.environment.earth {
            positive("environment.earth.radius_m", radius_m)?;
        }
        let ic = &self.initial;
        if !(-90.0..=90.0).contains(&ic.lat_deg) {
            return Err(ValidationError::new(
                "initial.lat_deg",
                format!("must be in -90..90 (got {})", ic.lat_deg),
            ));
        }
        if !(-180.0..=360.0).contains(&ic.lon_deg) {
            return Err(ValidationError::new(
                "initial.lon_deg",
                format!("must be in -180..360 (got {})", ic.lon_deg),
            ));
        }
        if ic.velocity_body_mps.is_some() && ic.airspeed_mps.is_some() {
            return Err(ValidationError::new(
                "initial.airspeed_mps",
                "give either velocity_body_mps or airspeed_mps, not both",
            ));
        }
        let all_finite = [
            ic.alt_m,
            ic.alpha_deg,
            ic.beta_deg,
            ic.airspeed_mps.unwrap_or(0.0),
        ]
        .iter()
        .chain(ic.euler_deg.iter())
        .chain(ic.rates_dps.iter())
        .chain(ic.velocity_body_mps.iter().flatten())
        .all(|v| v.is_finite());
        if !all_finite {
            return Err(ValidationError::new(
                "initial",
                "every value must be finite",
            ));
        }
        self.environment.atmosphere.validate()?;
        self.environment.wind.validate()?;
        let mut schedule = Vec::with_capacity(self.controls.len());
        for (i, e) in self.controls.iter().enumerate() {
            if e.channel >= CHANNELS {
                return Err(ValidationError::new(
                    format!("controls[{i}].channel"),
                    format!("must be 0..{} (got {})", CHANNELS - 1, e.channel),
                ));
            }
            schedule.push((e.channel, e.shape(&format!("controls[{i}]"))?));
        }
        Ok(schedule)
    }
}
