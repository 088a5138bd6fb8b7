//! A typed builder of worlds: the airframe, where and how it starts, the air, the step, the
//! integrator and the simulation parameters, as values, checked by the same validation as a
//! scenario file (`Scenario::from_config`), with no text in between. Trim and the links
//! build their worlds with it; a library caller does the same:
//!
//! ```no_run
//! use sixdof::sim::WorldBuilder;
//! use sixdof::sim::scenario::InitialCondition;
//! let mut start = InitialCondition::on_ground_at(47.397742, 8.545594, 488.0);
//! start.on_ground = false;
//! start.alt_m = 600.0;
//! start.airspeed_mps = Some(17.0);
//! let world = WorldBuilder::new("plane", start)
//!     .dt_s(0.002)
//!     .param("SIM_WIND_SPD", 5.0)
//!     .build()
//!     .expect("a valid world");
//! ```
//!
//! Errors name the key as a scenario file would (`initial.lat_deg`, `params.SIM_WIND_TURB`),
//! at line 0 of `<world builder>` (there is no file to point into).
//!
//! May use: [`crate::config`], [`crate::dynamics`], [`crate::variation`] and the rest of [`crate::sim`] (the
//! scenario, the parameters, the world); nothing above the simulation.

use super::params::ParamChangeConfig;
use super::scenario::{EnvironmentConfig, InitialCondition, ScenarioConfig};
use super::{Scenario, World};
use crate::config::{ConfigError, ValidationError};
use crate::dynamics::Method;
use crate::variation::VehicleVariation;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What errors of a built world are attributed to.
const SOURCE: &str = "<world builder>";

/// A world under construction (see the module documentation).
#[derive(Clone, Debug)]
pub struct WorldBuilder {
    cfg: ScenarioConfig,
    dir: PathBuf,
}

impl WorldBuilder {
    /// `airframe` (a built-in name or a path) starting at `initial`; still air over a flat
    /// Earth, the default step (1/250 s) and RK4, armed, no parameters.
    pub fn new(airframe: impl Into<String>, initial: InitialCondition) -> WorldBuilder {
        WorldBuilder {
            cfg: ScenarioConfig {
                airframe: airframe.into(),
                duration_s: 1.0,
                dt_s: super::DEFAULT_DT_S,
                integrator: Method::default(),
                output_rate_hz: None,
                initial,
                environment: EnvironmentConfig::default(),
                armed: true,
                controls: Vec::new(),
                params: Default::default(),
                param_changes: Vec::new(),
                vehicle: VehicleVariation::default(),
            },
            dir: std::env::current_dir().unwrap_or_default(),
        }
    }

    /// The earth, atmosphere, wind, seed and date.
    pub fn environment(mut self, environment: EnvironmentConfig) -> Self {
        self.cfg.environment = environment;
        self
    }

    /// The integration step, s.
    pub fn dt_s(mut self, dt_s: f64) -> Self {
        self.cfg.dt_s = dt_s;
        self
    }

    pub fn integrator(mut self, method: Method) -> Self {
        self.cfg.integrator = method;
        self
    }

    /// Whether the outputs start armed (the scenario's `armed`; settles the effectors).
    pub fn armed(mut self, armed: bool) -> Self {
        self.cfg.armed = armed;
        self
    }

    /// A simulation parameter at the start (`[params]`).
    pub fn param(mut self, name: &str, value: f64) -> Self {
        self.cfg.params.insert(name.to_string(), value);
        self
    }

    /// Simulation parameters at the start, as a file's `[params]` table gives them.
    pub fn params(mut self, params: BTreeMap<String, f64>) -> Self {
        self.cfg.params.extend(params);
        self
    }

    /// Parameter changes, as a file's `[[param_changes]]` gives them.
    pub fn param_changes(mut self, changes: Vec<ParamChangeConfig>) -> Self {
        self.cfg.param_changes.extend(changes);
        self
    }

    /// A simulation parameter change at `t_s` (`[[param_changes]]`).
    pub fn param_change(mut self, t_s: f64, name: &str, value: f64) -> Self {
        self.cfg.param_changes.push(ParamChangeConfig {
            t_s,
            values: [(name.to_string(), value)].into_iter().collect(),
        });
        self
    }

    /// The vehicle varied from its airframe file (a file's `[vehicle]`).
    pub fn vehicle(mut self, variation: VehicleVariation) -> Self {
        self.cfg.vehicle = variation;
        self
    }

    /// Where a relative airframe path resolves (default: the current directory).
    pub fn airframe_dir(mut self, dir: &Path) -> Self {
        self.dir = dir.to_path_buf();
        self
    }

    /// The validated scenario behind the world, errors attributed to `file` and placed by
    /// `locate` (a caller with a file to point into passes its own).
    pub fn scenario_located(
        self,
        file: &str,
        locate: &dyn Fn(&ValidationError) -> ConfigError,
    ) -> Result<Scenario, ConfigError> {
        Scenario::from_config(self.cfg, file, &self.dir, locate)
    }

    /// The validated scenario behind the world.
    pub fn scenario(self) -> Result<Scenario, ConfigError> {
        self.scenario_located(SOURCE, &|e| ConfigError {
            file: SOURCE.into(),
            line: 0,
            column: 0,
            key: e.key_path.clone(),
            message: e.message.clone(),
        })
    }

    /// The world at its initial condition.
    pub fn build(self) -> Result<World, ConfigError> {
        Ok(self.scenario()?.world())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A built world is the one the same scenario file gives, bit for bit after a second of
    /// flight; a bad value is refused with the key a file would name.
    #[test]
    fn a_built_world_is_the_scenario_files_world() {
        let mut start = InitialCondition::on_ground_at(47.4, 8.5, 600.0);
        start.on_ground = false;
        start.home_alt_m = Some(488.0);
        start.airspeed_mps = Some(17.0);
        let mut built = WorldBuilder::new("plane", start.clone())
            .param("SIM_WIND_SPD", 3.0)
            .build()
            .unwrap();
        let text = "airframe = \"plane\"\nduration_s = 1.0\n[initial]\nlat_deg = 47.4\n\
                    lon_deg = 8.5\nalt_m = 600.0\nhome_alt_m = 488.0\nairspeed_mps = 17.0\n\
                    [params]\nSIM_WIND_SPD = 3.0\n";
        let mut parsed = Scenario::from_toml("t.toml", text, Path::new("."))
            .unwrap()
            .world();
        for _ in 0..250 {
            built.step(&[0.0; 16], true);
            parsed.step(&[0.0; 16], true);
        }
        assert_eq!(built.state(), parsed.state());
        let e = WorldBuilder::new("plane", start)
            .param("SIM_WIND_TURB", 7.0)
            .build()
            .unwrap_err();
        assert_eq!(e.key, "params.SIM_WIND_TURB");
    }
}
