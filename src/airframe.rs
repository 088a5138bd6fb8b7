//! The airframe file: one TOML per vehicle under `airframes/`, SI units, the unit in every
//! key name, unknown keys rejected. It builds the validated [`Vehicle`] the world flies. A
//! file with `extends = "BASE"` is a variant of another airframe: its tables merged over the
//! base's ([`extends`]).
//!
//! May use: [`crate::actuators`], [`crate::aero`], [`crate::atmosphere`],
//! [`crate::channels`], [`crate::config`], [`crate::dynamics`], [`crate::ground`],
//! [`crate::launcher`], [`crate::mass`], [`crate::output_map`], [`crate::propulsion`],
//! [`crate::sensors`] and [`crate::units`]: the parts of the vehicle; nothing above physics.

use crate::actuators::{Actuators, ChannelRole, SurfaceConfig};
use crate::aero::{AeroConfig, AeroModel};
use crate::channels::CHANNELS;
use crate::config::{self, ConfigError, ValidationError};
use crate::dynamics::MassProperties;
use crate::ground::{GroundConfig, GroundModel};
use crate::launcher::{Launcher, LauncherConfig};
use crate::mass::MassConfig;
use crate::output_map::{ArduPilotConfig, ArduPilotOutputs};
use crate::propulsion::{self, Propulsor, PropulsorConfig};
use crate::sensors::SensorsConfig;
use serde::Deserialize;
use std::path::Path;

mod extends;
use extends::{Document, Origin};

/// The airframe file as written.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AirframeConfig {
    /// Short name (`quadx`, `plane`, ...).
    pub name: String,
    /// Where the numbers come from: the published source, cited.
    pub source: String,
    pub mass: MassConfig,
    /// Stability-derivative aerodynamics (see [`crate::aero`]).
    pub aero: Option<AeroConfig>,
    /// Rotors, propellers and jets (see [`crate::propulsion`]).
    #[serde(default)]
    pub propulsors: Vec<PropulsorConfig>,
    /// Control surfaces and their servos (see [`crate::actuators`]).
    #[serde(default)]
    pub surfaces: Vec<SurfaceConfig>,
    /// Landing gear and hard points (see [`crate::ground`]).
    pub ground: Option<GroundConfig>,
    /// A catapult or hand launch (see [`crate::launcher`]).
    pub launcher: Option<LauncherConfig>,
    /// Sensor models and noise levels (see [`crate::sensors`]); all optional.
    #[serde(default)]
    pub sensors: SensorsConfig,
    /// ArduPilot's outputs (SERVOn) to channels, for `--link ardupilot-json` (see
    /// [`crate::output_map`]); optional.
    pub ardupilot: Option<ArduPilotConfig>,
    /// What `sixdof trim` needs to know besides the physics; optional.
    pub trim: Option<TrimConfig>,
}

/// `[trim]` of an airframe file.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrimConfig {
    /// True airspeed of the trim when none is asked for, m/s (> 0; needs `[aero]`).
    pub cruise_airspeed_mps: Option<f64>,
    /// Name of the surface trim moves for pitch (a stabilator or trim tab): trim solves for
    /// its channel and holds at zero every channel whose surfaces move only the elevator.
    pub pitch_surface: Option<String>,
    /// Channels a hover trim holds at a given command instead of solving for them (a
    /// VTOL's pusher off, its tilt servos upright).
    #[serde(default)]
    pub hover_hold: Vec<HoldConfig>,
    /// Channels a flight trim holds (a VTOL's lift rotors off, its tilt servos forward).
    #[serde(default)]
    pub cruise_hold: Vec<HoldConfig>,
}

/// One `{ channel = N, command = u }` of `[trim] hover_hold` / `cruise_hold`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoldConfig {
    pub channel: usize,
    /// The channel's command: 0..1 for a motor, -1..1 for a servo.
    pub command: f64,
}

/// The validated vehicle.
#[derive(Clone, Debug)]
pub struct Vehicle {
    pub name: String,
    pub source: String,
    pub mass: MassProperties,
    pub aero: Option<AeroModel>,
    pub propulsors: Vec<Propulsor>,
    /// The channel map and servos, at rest (every world gets its own copy).
    pub actuators: Actuators,
    pub ground: Option<GroundModel>,
    pub launcher: Option<Launcher>,
    pub sensors: SensorsConfig,
    /// The ArduPilot channel map, when the airframe has one.
    pub ardupilot: Option<ArduPilotOutputs>,
    /// Trim's airspeed when none is asked for (`[trim] cruise_airspeed_mps`), m/s.
    pub cruise_airspeed_mps: Option<f64>,
    /// The channel trim moves for pitch instead of the elevator (`[trim] pitch_surface`).
    pub pitch_trim_channel: Option<usize>,
    /// `(channel, command)` a hover trim holds (`[trim] hover_hold`).
    pub hover_hold: Vec<(usize, f64)>,
    /// `(channel, command)` a flight trim holds (`[trim] cruise_hold`).
    pub cruise_hold: Vec<(usize, f64)>,
}

/// The holds of `[trim] key`, each channel one the airframe drives and its command in the
/// channel's range.
fn holds(
    key: &str,
    given: &[HoldConfig],
    actuators: &Actuators,
) -> Result<Vec<(usize, f64)>, ValidationError> {
    let mut out: Vec<(usize, f64)> = Vec::with_capacity(given.len());
    for (i, h) in given.iter().enumerate() {
        let at = |k: &str| format!("trim.{key}[{i}].{k}");
        if h.channel >= CHANNELS {
            return Err(ValidationError::new(
                at("channel"),
                format!("must be 0..{}, got {}", CHANNELS - 1, h.channel),
            ));
        }
        let lowest = match actuators.role(h.channel) {
            ChannelRole::Motor => 0.0,
            ChannelRole::Servo => -1.0,
            _ => {
                return Err(ValidationError::new(
                    at("channel"),
                    format!("channel {} drives no motor and no surface", h.channel),
                ));
            }
        };
        if !(h.command.is_finite() && (lowest..=1.0).contains(&h.command)) {
            return Err(ValidationError::new(
                at("command"),
                format!("must be in {lowest}..1 for this channel, got {}", h.command),
            ));
        }
        if out.iter().any(|&(ch, _)| ch == h.channel) {
            return Err(ValidationError::new(
                at("channel"),
                format!("channel {} is held twice", h.channel),
            ));
        }
        out.push((h.channel, h.command));
    }
    Ok(out)
}

impl Vehicle {
    /// Build from airframe text; `file` names it in messages (a relative `extends` path
    /// resolves against the current directory).
    pub fn from_toml(file: &str, text: &str) -> Result<Vehicle, ConfigError> {
        Vehicle::from_document(&Document::load(file, text, Origin::Dir(Path::new(".")))?)
    }

    /// Build from a (merged) document, errors located in the file that has the key.
    fn from_document(doc: &Document) -> Result<Vehicle, ConfigError> {
        Vehicle::build(&doc.parse()?).map_err(|e| doc.locate(&e))
    }

    fn build(cfg: &AirframeConfig) -> Result<Vehicle, ValidationError> {
        let mass = cfg.mass.build()?;
        let surface_names: Vec<&str> = cfg.surfaces.iter().map(|s| s.name.as_str()).collect();
        let propulsors = propulsion::build_propulsors(&cfg.propulsors, &surface_names)?;
        let motor_channels: Vec<usize> = propulsors.iter().map(|p| p.channel).collect();
        let ground = cfg.ground.as_ref().map(|g| g.build(&mass)).transpose()?;
        let contacts = ground.iter().flat_map(|g| g.contacts.iter().enumerate());
        let steering: Vec<(usize, usize)> = contacts
            .clone()
            .filter_map(|(i, c)| c.steering_channel.map(|ch| (i, ch)))
            .collect();
        let brakes: Vec<(usize, usize)> = contacts
            .filter_map(|(i, c)| c.brake_channel.map(|ch| (i, ch)))
            .collect();
        let tilt_servos: Vec<&str> = propulsors
            .iter()
            .filter_map(|p| p.tilt.map(|t| surface_names[t.surface]))
            .collect();
        let actuators = Actuators::with_servos(&cfg.surfaces, &motor_channels, &tilt_servos)?
            .with_ground_channels(&steering, &brakes)?;
        let launcher = cfg
            .launcher
            .as_ref()
            .map(|l| l.build(crate::channels::CHANNELS))
            .transpose()?;
        let ardupilot = cfg
            .ardupilot
            .as_ref()
            .map(|a| a.build(&actuators))
            .transpose()?;
        cfg.sensors.validate(crate::dynamics::DEFAULT_DT_S)?;
        let trim = cfg.trim.clone().unwrap_or_default();
        let cruise_airspeed_mps = match trim.cruise_airspeed_mps {
            Some(v) if !(v.is_finite() && v > 0.0) => {
                return Err(ValidationError::new(
                    "trim.cruise_airspeed_mps",
                    format!("must be a finite number > 0, got {v}"),
                ));
            }
            Some(_) if cfg.aero.is_none() => {
                return Err(ValidationError::new(
                    "trim.cruise_airspeed_mps",
                    "needs an [aero] table: without aerodynamics the only trim is hover",
                ));
            }
            v => v,
        };
        let pitch_trim_channel = match &trim.pitch_surface {
            None => None,
            Some(name) => {
                let surface = actuators
                    .surfaces()
                    .iter()
                    .find(|s| &s.name == name)
                    .ok_or_else(|| {
                        ValidationError::new(
                            "trim.pitch_surface",
                            format!("names no surface: there is no [[surfaces]] entry {name:?}"),
                        )
                    })?;
                if surface.mix[1] == 0.0 && surface.mix[4] == 0.0 {
                    return Err(ValidationError::new(
                        "trim.pitch_surface",
                        format!("{name:?} moves neither the elevator nor the stabilator"),
                    ));
                }
                Some(surface.channel)
            }
        };
        let hover_hold = holds("hover_hold", &trim.hover_hold, &actuators)?;
        let cruise_hold = holds("cruise_hold", &trim.cruise_hold, &actuators)?;
        Ok(Vehicle {
            cruise_airspeed_mps,
            pitch_trim_channel,
            hover_hold,
            cruise_hold,
            name: cfg.name.clone(),
            source: cfg.source.clone(),
            mass,
            aero: cfg
                .aero
                .as_ref()
                .map(|a| a.build_for(&surface_names))
                .transpose()?,
            propulsors,
            actuators,
            ground,
            launcher,
            sensors: cfg.sensors.clone(),
            ardupilot,
        })
    }

    /// Derived figures for `sixdof check`: mass, inertia, wing loading, static margin.
    pub fn report(&self) -> String {
        use std::fmt::Write;
        let mut r = String::new();
        let m = &self.mass;
        let i = &m.inertia_kgm2;
        let _ = writeln!(r, "airframe: {}", self.name);
        let _ = writeln!(r, "source: {}", self.source);
        let _ = writeln!(
            r,
            "mass: {:.4} kg (weight {:.3} N at g0)",
            m.mass_kg,
            m.mass_kg * crate::units::G0_MPS2
        );
        let _ = writeln!(
            r,
            "inertia about CG: Ixx {:.6} Iyy {:.6} Izz {:.6} Ixy {:.6} Ixz {:.6} Iyz {:.6} kg m^2",
            i[(0, 0)],
            i[(1, 1)],
            i[(2, 2)],
            -i[(0, 1)],
            -i[(0, 2)],
            -i[(1, 2)]
        );
        let mut principal: Vec<f64> = i.symmetric_eigen().eigenvalues.iter().copied().collect();
        principal.sort_by(f64::total_cmp);
        let _ = writeln!(
            r,
            "principal moments: {:.6} {:.6} {:.6} kg m^2",
            principal[0], principal[1], principal[2]
        );
        if let Some(a) = &self.aero {
            a.report_into(&mut r, m.mass_kg);
        }
        for p in &self.propulsors {
            let t = p.max_static_thrust_n(crate::atmosphere::RHO0_KGPM3);
            let _ = writeln!(
                r,
                "propulsor {} on channel {}: max static thrust {:.2} N at sea level ({:.2} x weight)",
                p.name,
                p.channel,
                t,
                t / (m.mass_kg * crate::units::G0_MPS2)
            );
        }
        if let Some(g) = &self.ground {
            g.report_into(&mut r);
        }
        if let Some(l) = &self.launcher {
            let _ = writeln!(
                r,
                "launcher: {:.1} N for {:.3} s (impulse {:.1} N s, {:.2} m/s on this mass), fired by channel {} above {:.4} when armed",
                l.force_n,
                l.duration_s,
                l.force_n * l.duration_s,
                l.force_n * l.duration_s / m.mass_kg,
                l.trigger_channel,
                l.trigger_threshold
            );
        }
        self.channels_into(&mut r);
        r
    }

    /// What channel `ch` drives, one entry each: the surfaces, the propulsors and the gear's
    /// steering and brakes on it (empty when nothing reads it).
    pub fn channel_uses(&self, ch: usize) -> Vec<String> {
        let mut uses: Vec<String> = self
            .actuators
            .surfaces()
            .iter()
            .filter(|s| s.channel == ch)
            .map(|s| s.name.clone())
            .collect();
        uses.extend(
            self.propulsors
                .iter()
                .filter(|p| p.channel == ch)
                .map(|p| format!("{} throttle", p.name)),
        );
        if let Some(l) = &self.launcher
            && l.trigger_channel == ch
        {
            uses.push("launcher trigger".to_string());
        }
        if let Some(g) = &self.ground {
            for c in &g.contacts {
                if c.steering_channel == Some(ch) {
                    uses.push(format!("{} steering", c.name));
                }
                if c.brake_channel == Some(ch) {
                    uses.push(format!("{} brake", c.name));
                }
            }
        }
        uses
    }

    /// [`Vehicle::channel_uses`] as one label: `elevator`, `ailerons, nose steering`, or
    /// `unused`.
    pub fn channel_label(&self, ch: usize) -> String {
        let uses = self.channel_uses(ch);
        if uses.is_empty() {
            "unused".to_string()
        } else {
            uses.join(", ")
        }
    }

    /// The channel map: every channel something reads, with its range and what it moves.
    fn channels_into(&self, r: &mut String) {
        use std::fmt::Write;
        let mut used: Vec<usize> = self
            .actuators
            .surfaces()
            .iter()
            .map(|s| s.channel)
            .collect();
        used.extend(self.propulsors.iter().map(|p| p.channel));
        if let Some(g) = &self.ground {
            used.extend(
                g.contacts
                    .iter()
                    .flat_map(|c| [c.steering_channel, c.brake_channel])
                    .flatten(),
            );
        }
        used.extend(self.launcher.iter().map(|l| l.trigger_channel));
        used.sort_unstable();
        used.dedup();
        if used.is_empty() {
            let _ = writeln!(r, "channels: none (nothing to command)");
            return;
        }
        let _ = writeln!(
            r,
            "channels (normalised autopilot outputs: servos -1..1, motors and brakes 0..1):"
        );
        for ch in used {
            let uses = self.channel_uses(ch);
            let servos: Vec<String> = self
                .ardupilot
                .iter()
                .flat_map(|m| m.routes())
                .filter(|route| route.channel == ch)
                .map(|route| {
                    let rev = if route.sign < 0.0 { " reversed" } else { "" };
                    format!("SERVO{}{rev}", route.servo_index + 1)
                })
                .collect();
            let ardupilot = if servos.is_empty() {
                String::new()
            } else {
                format!(" [ArduPilot {}]", servos.join(", "))
            };
            let _ = writeln!(r, "  channel {ch:2}: {}{ardupilot}", uses.join(", "));
            for s in self.actuators.surfaces().iter().filter(|s| s.channel == ch) {
                let moves: Vec<&str> = ["aileron", "elevator", "rudder", "flap", "stabilator"]
                    .iter()
                    .zip(s.mix)
                    .filter(|(_, m)| *m != 0.0)
                    .map(|(n, _)| *n)
                    .collect();
                let _ = writeln!(
                    r,
                    "    surface {}: {:+.1}..{:+.1} deg{}, acts as {}",
                    s.name,
                    s.min_rad.to_degrees(),
                    s.max_rad.to_degrees(),
                    if s.reversed { ", reversed" } else { "" },
                    moves.join(" + ")
                );
            }
        }
    }

    /// Load an airframe file.
    pub fn load(path: &Path) -> Result<Vehicle, ConfigError> {
        let text = config::read(path)?;
        let file = path.display().to_string();
        Vehicle::from_document(&Document::load(&file, &text, Origin::File(path))?)
    }
}

/// The airframes shipped in `airframes/`, embedded so the binary runs from any directory.
const BUILTIN: &[(&str, &str)] = &[
    ("sphere", include_str!("../airframes/sphere.toml")),
    ("brick", include_str!("../airframes/brick.toml")),
    ("quadx", include_str!("../airframes/quadx.toml")),
    (
        "quadx_rangefinder",
        include_str!("../airframes/quadx_rangefinder.toml"),
    ),
    ("hexax", include_str!("../airframes/hexax.toml")),
    ("plane", include_str!("../airframes/plane.toml")),
    ("aerosonde", include_str!("../airframes/aerosonde.toml")),
    ("bizjet", include_str!("../airframes/bizjet.toml")),
    ("cessna172", include_str!("../airframes/cessna172.toml")),
    ("quadplane", include_str!("../airframes/quadplane.toml")),
    ("tiltrotor", include_str!("../airframes/tiltrotor.toml")),
];

/// Text of a built-in airframe.
pub fn builtin(name: &str) -> Option<&'static str> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// Names of the built-in airframes.
pub fn builtin_names() -> Vec<&'static str> {
    BUILTIN.iter().map(|(n, _)| *n).collect()
}

/// ` (did you mean `quadx`?)` when `name` is a near miss of a built-in airframe's name
/// ([`config::closest`]), else nothing.
pub fn did_you_mean(name: &str) -> String {
    config::closest(name, BUILTIN.iter().map(|(n, _)| *n))
        .map_or(String::new(), |n| format!(" (did you mean `{n}`?)"))
}

/// Why [`resolve`] found no airframe.
#[derive(Clone, Debug, PartialEq)]
pub enum AirframeError {
    /// Neither a built-in name nor a file: the message lists the built-in names.
    Unknown(String),
    /// The file (or built-in text) is invalid, or the file cannot be read.
    Config(ConfigError),
}

impl std::fmt::Display for AirframeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AirframeError::Unknown(m) => write!(f, "{m}"),
            AirframeError::Config(e) => write!(f, "{e}"),
        }
    }
}

/// A built-in airframe by name, or an airframe file by path (relative to `dir`). A name
/// that is no built-in, no existing file and does not look like a path (no `/`, no `.toml`)
/// is [`AirframeError::Unknown`], whose message lists the built-in names.
pub fn resolve(name_or_path: &str, dir: &Path) -> Result<Vehicle, AirframeError> {
    if let Some(text) = builtin(name_or_path) {
        let file = format!("<built-in airframe {name_or_path}>");
        return Document::load(&file, text, Origin::Builtin)
            .and_then(|doc| Vehicle::from_document(&doc))
            .map_err(AirframeError::Config);
    }
    let path = if dir == Path::new(".") {
        Path::new(name_or_path).to_path_buf()
    } else {
        dir.join(name_or_path)
    };
    let looks_like_path = name_or_path.ends_with(".toml") || name_or_path.contains('/');
    if !looks_like_path && !path.is_file() {
        return Err(AirframeError::Unknown(format!(
            "unknown airframe `{name_or_path}`{}: the built-in airframes are {}; or give the \
             path of an airframe file (a .toml)",
            did_you_mean(name_or_path),
            builtin_names().join(", ")
        )));
    }
    Vehicle::load(&path).map_err(AirframeError::Config)
}
