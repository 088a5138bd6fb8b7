//! Sensors: what a real IMU, barometer, magnetometer, pitot, GPS and rangefinder would report,
//! synthesized from the true state, in SI units (Pa, K, T, m/s^2, rad/s, m) and the frames of
//! MAVLink's HIL_SENSOR, HIL_GPS and DISTANCE_SENSOR (body FRD, NED). The wire's units (hPa, deg C, gauss) and the
//! HIL_SENSOR bit flags belong to the PX4 link (`crate::link::px4`), which converts at the edge.
//!
//! May use: [`crate::atmosphere`], [`crate::config`], [`crate::earth`], [`crate::frames`]
//! and [`crate::units`]; nothing above physics.
//!
//! Each sensor is a pure function of the true state ([`TrueState`], what the world knows at
//! the CG each step) and of its own noise state. [`Sensors::step`] is called once per physics
//! step and returns [`SensorReadings`]: every sensor's latest value and whether it updated at
//! this step, so the link can set HIL_SENSOR.fields_updated exactly and send HIL_GPS only on
//! a new fix. The magnetometer's noise and iron settings are given in gauss in the airframe
//! file (the unit of the sources they come from) and its reading is in tesla.
//!
//! Rates: the IMU samples every step; barometer, magnetometer, pitot, GPS and rangefinder at
//! their own rates (the step nearest each multiple of the period, see [`noise::Schedule`]).
//!
//! Randomness: one ChaCha8 generator per sensor, all keyed by the run seed and told apart by
//! their stream number ([`noise::stream_rng`]): same seed, same numbers, bit for bit; a sensor
//! drawing more or fewer numbers never shifts another sensor's noise.
//!
//! Behaviour on bad numbers: no function here panics. A NaN or infinite input gives NaN
//! readings on the channels it feeds (NaN in, NaN out); the magnetometer keeps the last good
//! WMM field when the position is NaN.
//!
//! # `[sensors]` in the airframe file
//!
//! Every key is optional; the defaults (and their sources) are:
//!
//! ```toml
//! [sensors.imu]                 # every step
//! position_b_m = [0.0, 0.0, 0.0]          # from the CG, body FRD
//! [sensors.imu.accel]           # TDK IIM-42653 (see sensors::imu)
//! noise_density_mps2_per_rthz = 6.37e-4
//! bias_random_walk_mps3_per_rthz = 0.0
//! bias_correlation_time_s = 300.0         # inf = pure random walk
//! turn_on_bias_sigma_mps2 = 0.0
//! scale_factor_error = [0.0, 0.0, 0.0]
//! range_mps2 = 156.9064                   # 16 g, PX4 primary-IMU full scale
//! [sensors.imu.gyro]            # TDK IIM-42653 (see sensors::imu)
//! noise_density_radps_per_rthz = 8.727e-5
//! bias_random_walk_radps2_per_rthz = 0.0
//! bias_correlation_time_s = 1000.0
//! turn_on_bias_sigma_radps = 0.0
//! scale_factor_error = [0.0, 0.0, 0.0]
//! range_radps = 34.906585                 # 2000 deg/s
//!
//! [sensors.baro]                # gazebo_barometer_plugin.h/.cpp
//! rate_hz = 50.0
//! position_b_m = [0.0, 0.0, 0.0]
//! noise_sigma_pa = 1.0                    # "1 Pa RMS noise"
//! drift_pa_per_s = 0.0                    # baroDriftPaPerSec
//! bias_random_walk_pa_per_s_per_rthz = 0.0
//! bias_correlation_time_s = inf
//! temperature_noise_sigma_k = 0.01        # ours (MS5611-class resolution)
//!
//! [sensors.mag]                 # gazebo_magnetometer_plugin.h
//! rate_hz = 100.0
//! noise_density_gauss_per_rthz = 0.0004
//! bias_random_walk_gauss_per_s_per_rthz = 6.4e-6
//! bias_correlation_time_s = 600.0
//! hard_iron_gauss = [0.0, 0.0, 0.0]
//! soft_iron = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
//! wmm_date = "2026-06-01"                 # date of the simulation for WMM2025
//! wmm_recompute_distance_m = 100.0
//!
//! [sensors.airspeed]            # only if the airframe has a pitot; gazebo_airspeed_plugin.cpp
//! rate_hz = 5.0                           # models/airspeed/airspeed.sdf
//! noise_sigma_pa = 1.0                    # diff_pressure_stddev_ 0.01 hPa
//! axis_b = [1.0, 0.0, 0.0]
//! position_b_m = [0.0, 0.0, 0.0]
//!
//! [sensors.gps]
//! rate_hz = 10.0                          # ours (Gazebo gps.sdf 5 Hz, jMAVSim 20 Hz)
//! latency_s = 0.01                        # PX4 SITL's SENS_GPS0_DELAY (px4-rc.mavlinksim)
//! position_b_m = [0.0, 0.0, 0.0]
//! horizontal_noise_sigma_m = 0.1          # ours
//! vertical_noise_sigma_m = 0.2            # ours
//! horizontal_drift_sigma_m = 0.3          # jMAVSim SimpleSensors.java ephLow
//! vertical_drift_sigma_m = 0.4            # jMAVSim epvLow
//! drift_correlation_time_s = 60.0         # gazebo_gps_plugin.h gps_corellation_time_
//! velocity_horizontal_noise_sigma_mps = 0.05   # ours (u-blox M8 class)
//! velocity_vertical_noise_sigma_mps = 0.1      # ours
//! satellites = 10                         # gazebo_mavlink_interface.cpp
//! fix_type = 3                            # 3D
//! outage_satellites = 3
//! outages = [{ start_s = 30.0, end_s = 40.0 }]  # default: none
//!
//! [sensors.rangefinder]         # only if the airframe has one; models/lidar/model.sdf
//! rate_hz = 20.0                          # update_rate
//! position_b_m = [0.0, 0.0, 0.0]
//! beam_b = [0.0, 0.0, 1.0]                # body FRD: down
//! min_range_m = 0.2                       # LaserPlugin min_distance
//! max_range_m = 35.0                      # ray range max (kSensorMaxDistance)
//! noise_sigma_m = 0.02                    # ray noise stddev
//! max_tilt_deg = 90.0                     # from the vertical; ours (a ray has no limit)
//! kind = "laser"                          # laser | ultrasound | infrared | radar
//! id = 0                                  # DISTANCE_SENSOR.id
//! field_of_view_deg = 3.0                 # gazebo_lidar_plugin.h kDefaultFOV; reported only
//! ```
//!
//! The rangefinder measures along its beam to the ground plane of the ground contact (the
//! horizontal plane through home): `d = h / cos theta`, `h` the sensor's height, `theta` the
//! beam's angle from the local vertical; outside its range, tilted past `max_tilt_deg` or
//! pointing up it has no return (see [`rangefinder`]).
//!
//! The IMU defaults are Gazebo-classic's since its PR #1065 (2025-03, "Remove random walk
//! from IMU noise model"). The earlier ADIS16448-class values of its `plane.sdf` are
//! gyro 0.0003394 rad/s/sqrt(Hz), random walk 3.8785e-5 rad/s^2/sqrt(Hz), turn-on 0.0087 rad/s,
//! tau 1000 s; accel 0.004 m/s^2/sqrt(Hz), random walk 0.006 m/s^3/sqrt(Hz), turn-on
//! 0.196 m/s^2, tau 300 s; write them in `[sensors.imu.*]` to fly a biased IMU.
//!
//! Noise discretisation: a noise density `N` sampled at `f` Hz gives a per-sample sigma
//! `N sqrt(f)`; a bias random walk `K` gives `K sqrt(T)` per interval `T` (exactly
//! `K sqrt(tau/2 (1 - exp(-2T/tau)))` with a correlation time), see [`noise`].
//! The IMU noise must be at least one PX4 LSB per sample (g/2048, 2000/32768 deg/s), or PX4
//! marks it stale after 100 identical samples: the PX4 link refuses a quieter IMU
//! ([`SensorsConfig::check_px4_quantisation`]); a headless run flies it at any step.

pub mod airspeed;
pub mod baro;
pub mod faults;
pub mod gps;
pub mod imu;
pub mod mag;
pub mod noise;
pub mod rangefinder;

pub use airspeed::{Airspeed, AirspeedConfig, AirspeedReading};
pub use baro::{Baro, BaroConfig, BaroReading, pressure_altitude_m};
pub use faults::{Blockage, SensorFaults};
pub use gps::{Gps, GpsConfig, GpsOutage, GpsReading};
pub use imu::{AccelConfig, GyroConfig, Imu, ImuConfig, ImuReading};
pub use mag::{Mag, MagConfig, MagReading, wmm_field_ned_gauss};
pub use rangefinder::{Rangefinder, RangefinderConfig, RangefinderKind, RangefinderReading};

use crate::atmosphere::AirState;
use crate::config::ValidationError;
use crate::earth::Geodetic;
use crate::frames::{Quat, Vec3};
use serde::Deserialize;

/// What the world knows at the CG at one instant: the input of every sensor. SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrueState {
    /// Simulation time, s.
    pub time_s: f64,
    /// Geodetic position of the CG (altitude taken as MSL).
    pub position: Geodetic,
    /// Velocity of the CG over the ground, local NED, m/s.
    pub velocity_ned: Vec3,
    /// Attitude, body -> local NED.
    pub attitude: Quat,
    /// Angular velocity relative to inertial space, body axes, rad/s.
    pub omega_b: Vec3,
    /// Angular acceleration, body axes, rad/s^2.
    pub omega_dot_b: Vec3,
    /// Specific force (non-gravitational acceleration) at the CG, body axes, m/s^2.
    pub specific_force_b: Vec3,
    /// Velocity of the CG relative to the air, body axes, m/s.
    pub air_velocity_b: Vec3,
    /// The still air at the vehicle.
    pub air: AirState,
    /// Height of the CG above the ground plane (the horizontal plane through home that the
    /// ground contact uses), m.
    pub height_agl_m: f64,
}

/// A sensor's latest value and whether it was sampled at this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<T> {
    /// The latest value (held between updates; the default before the first one).
    pub value: T,
    /// True when `value` was produced at this step.
    pub updated: bool,
}

impl<T: Default> Default for Sample<T> {
    fn default() -> Self {
        Sample {
            value: T::default(),
            updated: false,
        }
    }
}

/// Everything the sensors report at one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorReadings {
    /// Simulation time of this step, s.
    pub time_s: f64,
    /// Accelerometer and gyroscope (updated every step).
    pub imu: Sample<ImuReading>,
    pub mag: Sample<MagReading>,
    pub baro: Sample<BaroReading>,
    /// Differential pressure; None when the airframe has no pitot.
    pub airspeed: Option<Sample<AirspeedReading>>,
    /// GPS report; `updated` when a report is released at this step (after its latency).
    pub gps: Sample<GpsReading>,
    /// Distance along the rangefinder's beam; None when the airframe has no rangefinder.
    pub rangefinder: Option<Sample<RangefinderReading>>,
}

/// `[sensors]`: all sections optional; `airspeed` present only for an airframe with a pitot,
/// `rangefinder` only for one with a rangefinder.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorsConfig {
    pub imu: ImuConfig,
    pub baro: BaroConfig,
    pub mag: MagConfig,
    pub airspeed: Option<AirspeedConfig>,
    pub gps: GpsConfig,
    pub rangefinder: Option<RangefinderConfig>,
}

impl SensorsConfig {
    /// Semantic checks; key paths start with `sensors.`. `dt_s` is the physics step.
    pub fn validate(&self, dt_s: f64) -> Result<(), ValidationError> {
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return Err(ValidationError::new(
                "sensors",
                format!("physics step must be > 0 s, got {dt_s}"),
            ));
        }
        self.imu.validate("sensors.imu")?;
        self.baro.validate("sensors.baro")?;
        self.mag.validate("sensors.mag")?;
        if let Some(a) = &self.airspeed {
            a.validate("sensors.airspeed")?;
        }
        self.gps.validate("sensors.gps")?;
        if let Some(r) = &self.rangefinder {
            r.validate("sensors.rangefinder")?;
        }
        Ok(())
    }
}

impl SensorsConfig {
    /// What the PX4 link adds to [`SensorsConfig::validate`] for a physics step `dt_s`:
    /// the IMU noise must survive PX4's quantisation ([`ImuConfig::check_px4_quantisation`]),
    /// and the rangefinder's range must fit DISTANCE_SENSOR's centimetres
    /// ([`RangefinderConfig::check_px4_range`]).
    pub fn check_px4_quantisation(&self, dt_s: f64) -> Result<(), ValidationError> {
        self.imu.check_px4_quantisation("sensors.imu", dt_s)?;
        if let Some(r) = &self.rangefinder {
            r.check_px4_range("sensors.rangefinder")?;
        }
        Ok(())
    }

    /// Move the origin the sensors' positions are measured from (the CG) by `d`, body FRD,
    /// m: each sensor is then at `position - d`.
    pub fn shift_origin(&mut self, d: &Vec3) {
        let shift = |p: &mut [f64; 3]| {
            for (x, dx) in p.iter_mut().zip(d.iter()) {
                *x -= dx;
            }
        };
        shift(&mut self.imu.position_b_m);
        shift(&mut self.baro.position_b_m);
        shift(&mut self.gps.position_b_m);
        if let Some(a) = &mut self.airspeed {
            shift(&mut a.position_b_m);
        }
        if let Some(r) = &mut self.rangefinder {
            shift(&mut r.position_b_m);
        }
    }
}

pub(crate) fn check_finite(key: &str, v: f64) -> Result<(), ValidationError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ValidationError::new(
            key,
            format!("must be finite, got {v}"),
        ))
    }
}

pub(crate) fn check_non_negative(key: &str, v: f64) -> Result<(), ValidationError> {
    if v >= 0.0 {
        Ok(())
    } else {
        Err(ValidationError::new(key, format!("must be >= 0, got {v}")))
    }
}

pub(crate) fn check_positive(key: &str, v: f64) -> Result<(), ValidationError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(ValidationError::new(
            key,
            format!("must be finite and > 0, got {v}"),
        ))
    }
}

/// All sensors of a run.
#[derive(Clone, Debug)]
pub struct Sensors {
    dt_s: f64,
    imu: Imu,
    baro: Baro,
    mag: Mag,
    airspeed: Option<Airspeed>,
    gps: Gps,
    rangefinder: Option<Rangefinder>,
    last: SensorReadings,
    faults: SensorFaults,
    fault_state: faults::FaultState,
}

impl Sensors {
    /// Validate `cfg` ([`SensorsConfig::validate`]) and build the sensors of a run with the
    /// run `seed` and physics step `dt_s`. Turn-on biases are drawn here.
    pub fn new(cfg: &SensorsConfig, seed: u64, dt_s: f64) -> Result<Sensors, ValidationError> {
        cfg.validate(dt_s)?;
        Ok(Sensors {
            dt_s,
            imu: Imu::new(&cfg.imu, seed, dt_s),
            baro: Baro::new(&cfg.baro, seed, dt_s),
            mag: Mag::new(&cfg.mag, seed, dt_s),
            airspeed: cfg.airspeed.as_ref().map(|a| Airspeed::new(a, seed)),
            gps: Gps::new(&cfg.gps, seed, dt_s),
            rangefinder: cfg.rangefinder.as_ref().map(|r| Rangefinder::new(r, seed)),
            last: SensorReadings {
                time_s: f64::NAN,
                imu: Sample::default(),
                mag: Sample::default(),
                baro: Sample::default(),
                airspeed: cfg.airspeed.as_ref().map(|_| Sample::default()),
                gps: Sample::default(),
                rangefinder: cfg.rangefinder.as_ref().map(|_| Sample::default()),
            },
            faults: SensorFaults::default(),
            fault_state: faults::FaultState::default(),
        })
    }

    /// The physics step the sensors were built for, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The IMU model (for its turn-on biases and error-free specific force).
    pub fn imu(&self) -> &Imu {
        &self.imu
    }

    /// The GPS model (for its reported accuracies).
    pub fn gps(&self) -> &Gps {
        &self.gps
    }

    /// The GPS model, to change its noise ([`Gps::set_horizontal_noise_sigma_m`]).
    pub fn gps_mut(&mut self) -> &mut Gps {
        &mut self.gps
    }

    /// The faults in force ([`faults`]).
    pub fn faults(&self) -> &SensorFaults {
        &self.faults
    }

    /// Put faults in force from the next step on (a drift goes on from its offset so far).
    pub fn set_faults(&mut self, faults: SensorFaults) {
        self.faults = faults;
    }

    /// Advance every sensor by one physics step at the true state `s`. Deterministic; no
    /// allocation.
    pub fn step(&mut self, s: &TrueState) -> SensorReadings {
        let dt = self.dt_s;
        let r = &mut self.last;
        r.time_s = s.time_s;
        r.imu = Sample {
            value: self.imu.sample(s),
            updated: true,
        };
        update(&mut r.mag, self.mag.sample(s, dt));
        update(&mut r.baro, self.baro.sample(s, dt));
        if let (Some(a), Some(out)) = (self.airspeed.as_mut(), r.airspeed.as_mut()) {
            update(out, a.sample(s, dt));
        }
        update(&mut r.gps, self.gps.step(s, dt));
        if let (Some(rf), Some(out)) = (self.rangefinder.as_mut(), r.rangefinder.as_mut()) {
            update(out, rf.sample(s, dt));
        }
        if self.faults != SensorFaults::default() || self.fault_state.baro_offset_m != 0.0 {
            self.faults.apply(&mut self.fault_state, r, dt);
        } else {
            if let Some(a) = r.airspeed {
                self.fault_state.pitot.read(false, a.value.diff_pressure_pa);
            }
        }
        *r
    }
}

/// Hold the last value; mark whether a new one came.
fn update<T>(slot: &mut Sample<T>, new: Option<T>) {
    match new {
        Some(v) => {
            slot.value = v;
            slot.updated = true;
        }
        None => slot.updated = false,
    }
}
