//! Named simulation parameters: the one registry that a world or scenario file (`[params]`,
//! `[[param_changes]]`), a time schedule and the MAVLink parameter protocol all set.
//!
//! May use: [`crate::config`] and [`crate::atmosphere`] (the wind cap); nothing above the
//! simulation.
//!
//! Names follow ArduPilot's SITL parameters (`libraries/SITL/SITL.cpp`, `SIM_*`) where one
//! exists, with their meaning; the units are SI except where ArduPilot's name fixes
//! another (degrees for `SIM_WIND_DIR`, milligauss for `SIM_MAG_OFS_*`). Every value is a
//! number (MAVLink's PARAM_VALUE carries them as REAL32); flags are 0 or 1 and masks are
//! whole numbers.
//!
//! This module only names and checks; what a value does is the world's
//! ([`crate::sim::World::set_param`]): the wind parameters are views of the wind model
//! (reading `SIM_WIND_SPD` after a file set `steady_ned_mps` reports that wind), the sensor
//! faults go to [`crate::sensors::SensorFaults`], the propulsor and servo faults act in the
//! world's step, and `SIM_SPEEDUP` paces the links.

use crate::config::ValidationError;
use serde::Deserialize;
use std::collections::BTreeMap;

/// One simulation parameter. The order is the registry's (the MAVLink `param_index`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Param {
    WindSpd,
    WindDir,
    WindTurb,
    GpsDisable,
    GpsNoise,
    EngineFail,
    EngineMul,
    ServoStuck,
    BaroDisable,
    BaroDrift,
    MagDisable,
    MagOfsX,
    MagOfsY,
    MagOfsZ,
    AccBiasX,
    AccBiasY,
    AccBiasZ,
    GyrBiasX,
    GyrBiasY,
    GyrBiasZ,
    ArspdFail,
    Speedup,
}

/// What kind of number a parameter takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Any number in the range.
    Real,
    /// 0 or 1.
    Flag,
    /// A whole number in the range: a choice or a bit mask.
    Whole,
}

/// A parameter's name, unit, range and meaning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    pub param: Param,
    /// The MAVLink name (at most 16 characters).
    pub name: &'static str,
    /// The unit of the value ("" for flags, masks and choices).
    pub unit: &'static str,
    pub kind: Kind,
    pub min: f64,
    /// Upper bound; for `SIM_ENGINE_FAIL` the vehicle's propulsor count lowers it further
    /// ([`crate::sim::World::set_param`]).
    pub max: f64,
    pub doc: &'static str,
}

const fn spec(
    param: Param,
    name: &'static str,
    unit: &'static str,
    kind: Kind,
    min: f64,
    max: f64,
    doc: &'static str,
) -> ParamSpec {
    ParamSpec {
        param,
        name,
        unit,
        kind,
        min,
        max,
        doc,
    }
}

/// Largest bias, offset or drift a parameter takes: beyond any real sensor error, inside
/// what the sensors' ranges and MAVLink's fields carry.
const MAX_ACC_BIAS_MPS2: f64 = 50.0;
const MAX_GYR_BIAS_RADPS: f64 = 10.0;
const MAX_MAG_OFS_MGAUSS: f64 = 5000.0;

/// The registry, in `param_index` order.
pub const PARAMS: [ParamSpec; 22] = [
    spec(
        Param::WindSpd,
        "SIM_WIND_SPD",
        "m/s",
        Kind::Real,
        0.0,
        crate::atmosphere::wind::MAX_WIND_SPEED_MPS,
        "steady horizontal wind speed",
    ),
    spec(
        Param::WindDir,
        "SIM_WIND_DIR",
        "deg",
        Kind::Real,
        0.0,
        360.0,
        "direction the steady wind comes from, clockwise from north (0 = from north)",
    ),
    spec(
        Param::WindTurb,
        "SIM_WIND_TURB",
        "",
        Kind::Whole,
        0.0,
        3.0,
        "Dryden turbulence of MIL-F-8785C: 0 none, 1 light, 2 moderate, 3 severe",
    ),
    spec(
        Param::GpsDisable,
        "SIM_GPS_DISABLE",
        "",
        Kind::Flag,
        0.0,
        1.0,
        "1: the GPS receiver is lost (no reports)",
    ),
    spec(
        Param::GpsNoise,
        "SIM_GPS_NOISE",
        "m",
        Kind::Real,
        0.0,
        100.0,
        "GPS horizontal position noise, 1 sigma per axis",
    ),
    spec(
        Param::EngineFail,
        "SIM_ENGINE_FAIL",
        "",
        Kind::Whole,
        0.0,
        65535.0,
        "bit mask of failed propulsors, bit 0 the first of the airframe file",
    ),
    spec(
        Param::EngineMul,
        "SIM_ENGINE_MUL",
        "",
        Kind::Real,
        0.0,
        1.0,
        "thrust and torque factor of the failed propulsors (0 = dead)",
    ),
    spec(
        Param::ServoStuck,
        "SIM_SERVO_STUCK",
        "",
        Kind::Whole,
        0.0,
        65535.0,
        "bit mask of output channels frozen at their value when set, bit 0 channel 0",
    ),
    spec(
        Param::BaroDisable,
        "SIM_BARO_DISABLE",
        "",
        Kind::Flag,
        0.0,
        1.0,
        "1: the barometer stops reporting",
    ),
    spec(
        Param::BaroDrift,
        "SIM_BARO_DRIFT",
        "m/s",
        Kind::Real,
        -10.0,
        10.0,
        "rate at which the barometric altitude drifts away from the truth",
    ),
    spec(
        Param::MagDisable,
        "SIM_MAG_DISABLE",
        "",
        Kind::Flag,
        0.0,
        1.0,
        "1: the magnetometer stops reporting",
    ),
    spec(
        Param::MagOfsX,
        "SIM_MAG_OFS_X",
        "mGauss",
        Kind::Real,
        -MAX_MAG_OFS_MGAUSS,
        MAX_MAG_OFS_MGAUSS,
        "magnetometer offset, body x",
    ),
    spec(
        Param::MagOfsY,
        "SIM_MAG_OFS_Y",
        "mGauss",
        Kind::Real,
        -MAX_MAG_OFS_MGAUSS,
        MAX_MAG_OFS_MGAUSS,
        "magnetometer offset, body y",
    ),
    spec(
        Param::MagOfsZ,
        "SIM_MAG_OFS_Z",
        "mGauss",
        Kind::Real,
        -MAX_MAG_OFS_MGAUSS,
        MAX_MAG_OFS_MGAUSS,
        "magnetometer offset, body z",
    ),
    spec(
        Param::AccBiasX,
        "SIM_ACC_BIAS_X",
        "m/s^2",
        Kind::Real,
        -MAX_ACC_BIAS_MPS2,
        MAX_ACC_BIAS_MPS2,
        "accelerometer bias, body x",
    ),
    spec(
        Param::AccBiasY,
        "SIM_ACC_BIAS_Y",
        "m/s^2",
        Kind::Real,
        -MAX_ACC_BIAS_MPS2,
        MAX_ACC_BIAS_MPS2,
        "accelerometer bias, body y",
    ),
    spec(
        Param::AccBiasZ,
        "SIM_ACC_BIAS_Z",
        "m/s^2",
        Kind::Real,
        -MAX_ACC_BIAS_MPS2,
        MAX_ACC_BIAS_MPS2,
        "accelerometer bias, body z",
    ),
    spec(
        Param::GyrBiasX,
        "SIM_GYR_BIAS_X",
        "rad/s",
        Kind::Real,
        -MAX_GYR_BIAS_RADPS,
        MAX_GYR_BIAS_RADPS,
        "gyro bias, body x",
    ),
    spec(
        Param::GyrBiasY,
        "SIM_GYR_BIAS_Y",
        "rad/s",
        Kind::Real,
        -MAX_GYR_BIAS_RADPS,
        MAX_GYR_BIAS_RADPS,
        "gyro bias, body y",
    ),
    spec(
        Param::GyrBiasZ,
        "SIM_GYR_BIAS_Z",
        "rad/s",
        Kind::Real,
        -MAX_GYR_BIAS_RADPS,
        MAX_GYR_BIAS_RADPS,
        "gyro bias, body z",
    ),
    spec(
        Param::ArspdFail,
        "SIM_ARSPD_FAIL",
        "",
        Kind::Flag,
        0.0,
        1.0,
        "1: the pitot is blocked, the differential pressure frozen at its value when set",
    ),
    spec(
        Param::Speedup,
        "SIM_SPEEDUP",
        "",
        Kind::Real,
        0.0,
        1000.0,
        "multiple of real time the PX4 links pace at (as --speed); 0 = as fast as the autopilot answers",
    ),
];

impl Param {
    /// Every parameter, in registry order.
    pub fn all() -> impl Iterator<Item = Param> {
        PARAMS.iter().map(|s| s.param)
    }

    /// The registry entry.
    pub fn spec(self) -> &'static ParamSpec {
        &PARAMS[self.index()]
    }

    /// Position in the registry (MAVLink `param_index`).
    pub fn index(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// The parameter of a name (exact, upper case as the registry writes it).
    pub fn from_name(name: &str) -> Option<Param> {
        PARAMS.iter().find(|s| s.name == name).map(|s| s.param)
    }

    /// Whether the parameter acts on the synthesized sensors only (GPS, barometer,
    /// magnetometer, IMU): what a link that sends the true state cannot carry.
    pub fn acts_on_sensors_only(self) -> bool {
        use Param::*;
        matches!(
            self,
            GpsDisable
                | GpsNoise
                | BaroDisable
                | BaroDrift
                | MagDisable
                | MagOfsX
                | MagOfsY
                | MagOfsZ
                | AccBiasX
                | AccBiasY
                | AccBiasZ
                | GyrBiasX
                | GyrBiasY
                | GyrBiasZ
        )
    }

    /// The parameter at a registry index.
    pub fn from_index(index: usize) -> Option<Param> {
        PARAMS.get(index).map(|s| s.param)
    }
}

/// Why a value was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamError {
    UnknownName(String),
    OutOfRange {
        name: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
    NotWhole {
        name: &'static str,
        value: f64,
    },
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamError::UnknownName(n) => write!(
                f,
                "unknown parameter `{n}` (known: {})",
                PARAMS.map(|s| s.name).join(", ")
            ),
            ParamError::OutOfRange {
                name,
                value,
                min,
                max,
            } => write!(f, "{name} = {value} is outside {min}..{max}"),
            ParamError::NotWhole { name, value } => {
                write!(f, "{name} = {value} must be a whole number")
            }
        }
    }
}

impl std::error::Error for ParamError {}

impl ParamSpec {
    /// Check a value against the registry's range and kind, with `max` lowered to
    /// `max_override` where the vehicle bounds it.
    pub fn check(&self, value: f64, max_override: Option<f64>) -> Result<(), ParamError> {
        let max = max_override.map_or(self.max, |m| m.min(self.max));
        if !(value >= self.min && value <= max) {
            return Err(ParamError::OutOfRange {
                name: self.name,
                value,
                min: self.min,
                max,
            });
        }
        if self.kind != Kind::Real && value.fract() != 0.0 {
            return Err(ParamError::NotWhole {
                name: self.name,
                value,
            });
        }
        Ok(())
    }
}

/// Who changed a parameter (for the log).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// The world or scenario file's `[params]`, at the start.
    File,
    /// A `[[param_changes]]` entry at its time.
    Schedule,
    /// The MAVLink parameter protocol (PARAM_SET) or a library caller.
    Live,
    /// A command-line option (`--speed` is `SIM_SPEEDUP`).
    CommandLine,
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Source::File => "file",
            Source::Schedule => "schedule",
            Source::Live => "live",
            Source::CommandLine => "command line",
        })
    }
}

/// One applied change, as logged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamChange {
    /// Simulation time of the change, s.
    pub t_s: f64,
    pub param: Param,
    pub value: f64,
    pub source: Source,
}

/// `[[param_changes]]`: parameter values that take effect at a simulation time.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct ParamChangeConfig {
    /// When the values take effect, s of simulation time (at the first step starting at or
    /// after it).
    pub t_s: f64,
    /// The parameters and their new values.
    #[serde(flatten)]
    pub values: BTreeMap<String, f64>,
}

/// The validated time schedule of parameter changes, in time order (ties in file order).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParamSchedule {
    entries: Vec<(f64, Param, f64)>,
}

impl ParamSchedule {
    /// The changes, in time order.
    pub fn entries(&self) -> &[(f64, Param, f64)] {
        &self.entries
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

/// Check the `[params]` table: every name known, every value in its range (`engines`:
/// the vehicle's propulsor count, which bounds `SIM_ENGINE_FAIL`). Key paths are
/// `params.NAME`.
pub fn validate_params(
    params: &BTreeMap<String, f64>,
    engines: usize,
) -> Result<Vec<(Param, f64)>, ValidationError> {
    params
        .iter()
        .map(|(name, &v)| check_named(name, v, engines, &format!("params.{name}")))
        .collect()
}

/// Check the `[[param_changes]]` entries and sort them into a schedule. Key paths are
/// `param_changes[i].NAME`.
pub fn validate_schedule(
    changes: &[ParamChangeConfig],
    engines: usize,
) -> Result<ParamSchedule, ValidationError> {
    let mut entries = Vec::new();
    for (i, c) in changes.iter().enumerate() {
        if !(c.t_s >= 0.0 && c.t_s.is_finite()) {
            return Err(ValidationError::new(
                format!("param_changes[{i}].t_s"),
                format!("must be finite and >= 0 s, got {}", c.t_s),
            ));
        }
        if c.values.is_empty() {
            return Err(ValidationError::new(
                format!("param_changes[{i}]"),
                "names no parameter: give at least one NAME = VALUE beside t_s",
            ));
        }
        for (name, &v) in &c.values {
            let path = format!("param_changes[{i}].{name}");
            let (p, v) = check_named(name, v, engines, &path)?;
            entries.push((c.t_s, p, v));
        }
    }
    // stable: changes at the same time keep their file order
    entries.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(ParamSchedule { entries })
}

/// The largest `SIM_ENGINE_FAIL` mask a vehicle with `engines` propulsors takes.
pub fn engine_mask_max(engines: usize) -> f64 {
    ((1u64 << engines.min(16)) - 1) as f64
}

fn check_named(
    name: &str,
    v: f64,
    engines: usize,
    path: &str,
) -> Result<(Param, f64), ValidationError> {
    let p = Param::from_name(name).ok_or_else(|| {
        ValidationError::new(path, ParamError::UnknownName(name.into()).to_string())
    })?;
    let max = (p == Param::EngineFail).then(|| engine_mask_max(engines));
    p.spec()
        .check(v, max)
        .map_err(|e| ValidationError::new(path, e.to_string()))?;
    Ok((p, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registry_order_is_the_enum_order_and_names_fit_mavlink() {
        for (i, s) in PARAMS.iter().enumerate() {
            assert_eq!(s.param.index(), i, "{}", s.name);
            assert!(s.name.len() <= 16, "{} is longer than MAVLink's 16", s.name);
            assert_eq!(Param::from_name(s.name), Some(s.param));
            assert!(s.min <= s.max);
        }
    }

    #[test]
    fn values_outside_the_range_or_not_whole_are_refused() {
        let turb = Param::WindTurb.spec();
        assert!(turb.check(2.0, None).is_ok());
        assert!(matches!(
            turb.check(4.0, None),
            Err(ParamError::OutOfRange { .. })
        ));
        assert!(matches!(
            turb.check(1.5, None),
            Err(ParamError::NotWhole { .. })
        ));
        assert!(turb.check(f64::NAN, None).is_err());
        // a quad has four engines: bit 4 is not one of them
        let fail = Param::EngineFail.spec();
        assert!(fail.check(15.0, Some(engine_mask_max(4))).is_ok());
        assert!(fail.check(16.0, Some(engine_mask_max(4))).is_err());
    }

    #[test]
    fn a_schedule_is_sorted_by_time_and_keeps_file_order_at_ties() {
        let mk = |t: f64, kv: &[(&str, f64)]| ParamChangeConfig {
            t_s: t,
            values: kv.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        };
        let s = validate_schedule(
            &[
                mk(20.0, &[("SIM_GPS_DISABLE", 0.0)]),
                mk(10.0, &[("SIM_GPS_DISABLE", 1.0), ("SIM_WIND_SPD", 3.0)]),
            ],
            4,
        )
        .unwrap();
        let times: Vec<f64> = s.entries().iter().map(|e| e.0).collect();
        assert_eq!(times, [10.0, 10.0, 20.0]);
        let e = validate_schedule(&[mk(1.0, &[("SIM_WIND_SPEED", 3.0)])], 4).unwrap_err();
        assert_eq!(e.key_path, "param_changes[0].SIM_WIND_SPEED");
        assert!(e.message.contains("unknown parameter"), "{}", e.message);
    }
}
