//! Rangefinder: the distance along a fixed beam from the sensor to the ground plane.
//!
//! May use: [`crate::config`], [`crate::frames`] and the rest of [`crate::sensors`];
//! nothing above physics.
//!
//! * Geometry: the ground is the plane the world's ground contact uses (the horizontal plane
//!   through home, [`TrueState::height_agl_m`] is the CG's height above it). With `R` the
//!   attitude body -> NED, `r` the sensor's position and `b` its unit beam direction in body
//!   axes, the sensor is `h = height_agl - (R r)_down` above the ground and the beam makes
//!   the angle `theta` with NED down, `cos theta = (R b)_down`. The beam meets the plane at
//!   the slant distance `d = h / cos theta` (a ray-plane intersection). A flat, endless
//!   ground: no terrain, no obstacles.
//! * No return: a beam that does not point below the horizon (`cos theta <= 0`, inverted or
//!   level), a tilt beyond `max_tilt_deg`, or a measured distance beyond `max_range_m`
//!   ([`RangefinderReading::NoReturn`]); a measured distance below `min_range_m`, the sensor
//!   below the ground included, is [`RangefinderReading::TooClose`]. The range limits apply
//!   to the measured distance (true distance plus noise), as a real sensor can only judge
//!   what it measures; the geometric ones to the truth.
//! * Errors: white Gaussian noise of `noise_sigma_m` per sample on the distance, one number
//!   drawn per sample whether there is a return or not, so the stream's layout never depends
//!   on the flight.
//! * NaN in: no return (a NaN distance is never reported).
//!
//! Defaults: PX4-SITL_gazebo-classic `models/lidar/model.sdf` @807b67bb, the downward lidar
//! of its `iris_opt_flow` (PX4 airframe 1010_gazebo-classic_iris_opt_flow): `update_rate`
//! 20 Hz, Gaussian `stddev` 0.02 m; `LaserPlugin` `min_distance` 0.2 m (what PX4 receives as
//! DISTANCE_SENSOR.min_distance); the ray's `range max` 35 m (the plugin's `max_distance`
//! 50 m is capped at `kSensorMaxDistance` 35 m, `include/gazebo_lidar_plugin.h`); the field
//! of view `kDefaultFOV` 3 deg of `gazebo_lidar_plugin.h`; laser type
//! (`gazebo_mavlink_interface.cpp` `LidarCallback`: `type = 0`, MAV_DISTANCE_SENSOR_LASER).
//! Gazebo's ray sensor has no limit on the angle of incidence, so `max_tilt_deg` defaults
//! to 90 (a return until the beam is level).

use super::noise::{STREAM_RANGEFINDER, Schedule, standard_normal, stream_rng};
use super::{TrueState, check_finite, check_non_negative, check_positive};
use crate::config::ValidationError;
use crate::frames::Vec3;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// The longest `max_range_m` the PX4 link can report ([`RangefinderConfig::check_px4_range`]).
pub const PX4_MAX_RANGE_M: f64 = 654.35;

/// What the sensor is: MAVLink's MAV_DISTANCE_SENSOR (common.xml), for the autopilot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RangefinderKind {
    #[default]
    Laser,
    Ultrasound,
    Infrared,
    Radar,
}

/// `[sensors.rangefinder]`; its presence means the airframe has a rangefinder.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RangefinderConfig {
    /// Sample rate, Hz. Default 20 (lidar `update_rate`).
    pub rate_hz: f64,
    /// Sensor position from the CG, body FRD, m. Default at the CG.
    pub position_b_m: [f64; 3],
    /// Beam direction, body FRD; normalised. Default [0, 0, 1]: straight down.
    pub beam_b: [f64; 3],
    /// Shortest distance the sensor reports, m. Default 0.2 (lidar plugin `min_distance`).
    pub min_range_m: f64,
    /// Longest distance the sensor reports, m. Default 35 (lidar ray `range max`).
    pub max_range_m: f64,
    /// White Gaussian noise per sample, m. Default 0.02 (lidar ray noise `stddev`).
    pub noise_sigma_m: f64,
    /// Largest angle between the beam and the local vertical with a return, deg (0 < x <=
    /// 90). Default 90: Gazebo's ray sensor returns at any incidence.
    pub max_tilt_deg: f64,
    /// MAV_DISTANCE_SENSOR type. Default `laser`.
    pub kind: RangefinderKind,
    /// DISTANCE_SENSOR.id: the instance the autopilot tells sensors apart by. Default 0.
    pub id: u8,
    /// Beam width (DISTANCE_SENSOR horizontal and vertical field of view), deg; reported
    /// only, the beam is one ray. Default 3 (`gazebo_lidar_plugin.h` `kDefaultFOV`).
    pub field_of_view_deg: f64,
}

impl Default for RangefinderConfig {
    fn default() -> Self {
        RangefinderConfig {
            rate_hz: 20.0,
            position_b_m: [0.0; 3],
            beam_b: [0.0, 0.0, 1.0],
            min_range_m: 0.2,
            max_range_m: 35.0,
            noise_sigma_m: 0.02,
            max_tilt_deg: 90.0,
            kind: RangefinderKind::Laser,
            id: 0,
            field_of_view_deg: 3.0,
        }
    }
}

impl RangefinderConfig {
    pub fn validate(&self, path: &str) -> Result<(), ValidationError> {
        check_positive(&format!("{path}.rate_hz"), self.rate_hz)?;
        for (i, v) in self.position_b_m.iter().enumerate() {
            check_finite(&format!("{path}.position_b_m[{i}]"), *v)?;
        }
        for (i, v) in self.beam_b.iter().enumerate() {
            check_finite(&format!("{path}.beam_b[{i}]"), *v)?;
        }
        if !(Vec3::from(self.beam_b).norm() > 1e-9) {
            return Err(ValidationError::new(
                format!("{path}.beam_b"),
                "must not be the zero vector",
            ));
        }
        check_finite(&format!("{path}.min_range_m"), self.min_range_m)?;
        check_non_negative(&format!("{path}.min_range_m"), self.min_range_m)?;
        check_positive(&format!("{path}.max_range_m"), self.max_range_m)?;
        if !(self.max_range_m > self.min_range_m) {
            return Err(ValidationError::new(
                format!("{path}.max_range_m"),
                format!(
                    "must be greater than min_range_m ({} m), got {} m",
                    self.min_range_m, self.max_range_m
                ),
            ));
        }
        check_finite(&format!("{path}.noise_sigma_m"), self.noise_sigma_m)?;
        check_non_negative(&format!("{path}.noise_sigma_m"), self.noise_sigma_m)?;
        if !(self.max_tilt_deg > 0.0 && self.max_tilt_deg <= 90.0) {
            return Err(ValidationError::new(
                format!("{path}.max_tilt_deg"),
                format!(
                    "must be in 0 < x <= 90 deg (from the vertical), got {}",
                    self.max_tilt_deg
                ),
            ));
        }
        check_finite(&format!("{path}.field_of_view_deg"), self.field_of_view_deg)?;
        check_non_negative(&format!("{path}.field_of_view_deg"), self.field_of_view_deg)?;
        Ok(())
    }

    /// What the PX4 link needs besides [`RangefinderConfig::validate`]: DISTANCE_SENSOR
    /// carries distances in u16 centimetres (MAVLink common.xml), up to 655.35 m, and the
    /// link reports no return as `max_range_m` + 1 m, so `max_range_m` may be at most
    /// [`PX4_MAX_RANGE_M`].
    pub fn check_px4_range(&self, path: &str) -> Result<(), ValidationError> {
        if self.max_range_m > PX4_MAX_RANGE_M {
            return Err(ValidationError::new(
                format!("{path}.max_range_m"),
                format!(
                    "must be at most {PX4_MAX_RANGE_M} m for PX4: DISTANCE_SENSOR carries u16 \
                     centimetres and no return is sent as max_range_m + 1 m; got {} m",
                    self.max_range_m
                ),
            ));
        }
        Ok(())
    }

    /// The beam as a unit vector, body FRD (+z for a zero vector, which validation refuses).
    pub fn unit_beam_b(&self) -> Vec3 {
        let b = Vec3::from(self.beam_b);
        let n = b.norm();
        if n > 0.0 && n.is_finite() {
            b / n
        } else {
            Vec3::z()
        }
    }
}

/// One rangefinder sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum RangefinderReading {
    /// A return: the measured distance along the beam, m, within the sensor's range.
    Distance(f64),
    /// The ground nearer than `min_range_m` (or the sensor below it).
    TooClose,
    /// No return: the ground beyond `max_range_m`, a tilt beyond `max_tilt_deg`, or a beam
    /// that does not point below the horizon.
    #[default]
    NoReturn,
}

impl RangefinderReading {
    /// The distance, m; None without a return.
    pub fn distance_m(&self) -> Option<f64> {
        match *self {
            RangefinderReading::Distance(d) => Some(d),
            _ => None,
        }
    }
}

/// The rangefinder model of a run.
#[derive(Clone, Debug)]
pub struct Rangefinder {
    schedule: Schedule,
    position_b: Vec3,
    beam_b: Vec3,
    cos_max_tilt: f64,
    min_range_m: f64,
    max_range_m: f64,
    noise_sigma_m: f64,
    rng: ChaCha8Rng,
}

impl Rangefinder {
    pub fn new(cfg: &RangefinderConfig, seed: u64) -> Self {
        Rangefinder {
            schedule: Schedule::new(cfg.rate_hz),
            position_b: Vec3::from(cfg.position_b_m),
            beam_b: cfg.unit_beam_b(),
            cos_max_tilt: cfg.max_tilt_deg.to_radians().cos(),
            min_range_m: cfg.min_range_m,
            max_range_m: cfg.max_range_m,
            noise_sigma_m: cfg.noise_sigma_m,
            rng: stream_rng(seed, STREAM_RANGEFINDER),
        }
    }

    /// The error-free slant distance from the sensor to the ground along the beam, m
    /// (`h / cos theta`, module documentation; negative with the sensor below the ground),
    /// or None when the beam does not point below the horizon or is tilted beyond
    /// `max_tilt_deg` (and for a NaN state).
    pub fn true_distance_m(&self, s: &TrueState) -> Option<f64> {
        let cos_theta = (s.attitude * self.beam_b).z;
        if !(cos_theta > 0.0 && cos_theta >= self.cos_max_tilt) {
            return None;
        }
        let h = s.height_agl_m - (s.attitude * self.position_b).z;
        Some(h / cos_theta)
    }

    /// A measured distance `d` as the sensor reports it: inside the range, too close or
    /// nothing (NaN: nothing).
    pub fn classify(&self, d: f64) -> RangefinderReading {
        if !(d <= self.max_range_m) {
            RangefinderReading::NoReturn
        } else if d < self.min_range_m {
            RangefinderReading::TooClose
        } else {
            RangefinderReading::Distance(d)
        }
    }

    /// What an error-free sensor would report at `s` (no noise drawn, no schedule).
    pub fn true_reading(&self, s: &TrueState) -> RangefinderReading {
        self.true_distance_m(s)
            .map_or(RangefinderReading::NoReturn, |d| self.classify(d))
    }

    /// A sample if one is due at this step.
    pub fn sample(&mut self, s: &TrueState, dt_s: f64) -> Option<RangefinderReading> {
        if !self.schedule.due(s.time_s, dt_s) {
            return None;
        }
        let noise = self.noise_sigma_m * standard_normal(&mut self.rng);
        Some(
            self.true_distance_m(s)
                .map_or(RangefinderReading::NoReturn, |d| self.classify(d + noise)),
        )
    }
}
