//! Message fields made from the sensors: HIL_SENSOR.fields_updated, which of the message's
//! fields carry a new sample at a step (MAVLink common.xml, HIL_SENSOR_UPDATED_FLAGS; PX4's
//! `SimulatorMavlink::handle_message_hil_sensor` reads each group only when its bits are set),
//! the readings of one HIL_SENSOR that stands for several steps ([`Interval`]), and
//! DISTANCE_SENSOR of a rangefinder sample ([`distance_sensor`]).
//!
//! May use: [`crate::sensors`] (the readings), [`crate::frames`] and [`crate::units`].

use crate::frames::{Quat, Vec3, quat_wxyz};
use crate::sensors::{RangefinderConfig, RangefinderKind, RangefinderReading, SensorReadings};
use crate::units;
use mavlink::dialects::common::{DISTANCE_SENSOR_DATA, MavDistanceSensor, MavSensorOrientation};

/// HIL_SENSOR_UPDATED_FLAGS bits (MAVLink common.xml): accel x/y/z.
pub const HIL_SENSOR_ACCEL: u32 = 0b111;
/// Gyro x/y/z.
pub const HIL_SENSOR_GYRO: u32 = 0b111 << 3;
/// Mag x/y/z.
pub const HIL_SENSOR_MAG: u32 = 0b111 << 6;
/// Absolute pressure.
pub const HIL_SENSOR_ABS_PRESSURE: u32 = 1 << 9;
/// Differential pressure.
pub const HIL_SENSOR_DIFF_PRESSURE: u32 = 1 << 10;
/// Pressure altitude.
pub const HIL_SENSOR_PRESSURE_ALT: u32 = 1 << 11;
/// Temperature.
pub const HIL_SENSOR_TEMPERATURE: u32 = 1 << 12;

/// HIL_SENSOR.fields_updated for this step: accel and gyro every step, mag with a new
/// magnetometer sample, abs pressure + pressure altitude + temperature with a new barometer
/// sample (PX4 reads these three together as "baro"), diff pressure with a new pitot sample.
pub fn hil_sensor_fields_updated(r: &SensorReadings) -> u32 {
    let mut bits = 0;
    if r.imu.updated {
        bits |= HIL_SENSOR_ACCEL | HIL_SENSOR_GYRO;
    }
    if r.mag.updated {
        bits |= HIL_SENSOR_MAG;
    }
    if r.baro.updated {
        bits |= HIL_SENSOR_ABS_PRESSURE | HIL_SENSOR_PRESSURE_ALT | HIL_SENSOR_TEMPERATURE;
    }
    if r.airspeed.is_some_and(|a| a.updated) {
        bits |= HIL_SENSOR_DIFF_PRESSURE;
    }
    bits
}

/// The readings one HIL_SENSOR carries when it stands for several physics steps (the
/// real-time link of HITL: a serial line too slow for every step, or a late wake-up made
/// up for). PX4 on a board stamps each HIL_SENSOR on arrival and integrates its
/// accelerometer and gyro over the time since the previous one
/// (`MavlinkReceiver::handle_message_hil_sensor`, `hrt_absolute_time()`; the sensors
/// module's integrator), so the message carries their mean over the steps, which is what an
/// IMU's decimation filter outputs and makes PX4's integral the simulated one; every other
/// sensor its latest sample, marked updated when any of the steps sampled it. Over one
/// step the readings are that step's, bit for bit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Interval {
    imu_samples: u32,
    accel_sum_mps2: Vec3,
    gyro_sum_radps: Vec3,
    mag: bool,
    baro: bool,
    airspeed: bool,
    gps: bool,
    rangefinder: bool,
}

impl Interval {
    /// Take in the readings of one more step.
    pub fn add(&mut self, r: &SensorReadings) {
        if r.imu.updated {
            self.imu_samples += 1;
            self.accel_sum_mps2 += r.imu.value.accel_b_mps2;
            self.gyro_sum_radps += r.imu.value.gyro_b_radps;
        }
        self.mag |= r.mag.updated;
        self.baro |= r.baro.updated;
        self.airspeed |= r.airspeed.is_some_and(|a| a.updated);
        self.gps |= r.gps.updated;
        self.rangefinder |= r.rangefinder.is_some_and(|a| a.updated);
    }

    /// The readings of the interval: `latest` (the last step's) with the mean IMU sample
    /// and every sensor sampled in the interval marked updated.
    pub fn readings(&self, latest: &SensorReadings) -> SensorReadings {
        let mut r = *latest;
        r.imu.updated = self.imu_samples > 0;
        if self.imu_samples > 0 {
            let n = f64::from(self.imu_samples);
            r.imu.value.accel_b_mps2 = self.accel_sum_mps2 / n;
            r.imu.value.gyro_b_radps = self.gyro_sum_radps / n;
        }
        r.mag.updated = self.mag;
        r.baro.updated = self.baro;
        if let Some(a) = &mut r.airspeed {
            a.updated = self.airspeed;
        }
        r.gps.updated = self.gps;
        if let Some(a) = &mut r.rangefinder {
            a.updated = self.rangefinder;
        }
        r
    }
}

/// DISTANCE_SENSOR.signal_quality of a return: 100, "perfect signal" (MAVLink common.xml;
/// the model has no signal strength). PX4's `SimulatorMavlink::publish_distance_topic`
/// maps 1..100 to the uORB 0..100.
pub const SIGNAL_QUALITY_RETURN: u8 = 100;
/// DISTANCE_SENSOR.signal_quality without a return: 1, "invalid signal" (MAVLink common.xml),
/// which PX4 maps to the uORB `signal_quality` 0 that EKF2's `SensorRangeFinder` rejects.
pub const SIGNAL_QUALITY_INVALID: u8 = 1;

/// The direction a beam faces as MAVLink names it (MAV_SENSOR_ORIENTATION: the rotation
/// that turns body x into the beam; DISTANCE_SENSOR.orientation): down PITCH_270, up
/// PITCH_90, forward NONE, backward PITCH_180, right YAW_90, left YAW_270 (the six PX4's
/// `publish_distance_topic` knows), any other direction CUSTOM. With the quaternion of that
/// rotation, `[w, x, y, z]` (DISTANCE_SENSOR.quaternion, required for CUSTOM).
pub fn beam_orientation(beam_b: &Vec3) -> (MavSensorOrientation, [f32; 4]) {
    use MavSensorOrientation::*;
    let b = beam_b.normalize();
    let named = [
        (Vec3::z(), MAV_SENSOR_ROTATION_PITCH_270),
        (-Vec3::z(), MAV_SENSOR_ROTATION_PITCH_90),
        (Vec3::x(), MAV_SENSOR_ROTATION_NONE),
        (-Vec3::x(), MAV_SENSOR_ROTATION_PITCH_180),
        (Vec3::y(), MAV_SENSOR_ROTATION_YAW_90),
        (-Vec3::y(), MAV_SENSOR_ROTATION_YAW_270),
    ];
    let orientation = named
        .iter()
        .find(|(axis, _)| (b - axis).norm() < 1e-9)
        .map_or(MAV_SENSOR_ROTATION_CUSTOM, |(_, o)| *o);
    // body x turned onto the beam; x itself reversed: half a turn in pitch (PITCH_180)
    let q = Quat::rotation_between(&Vec3::x(), &b)
        .unwrap_or_else(|| Quat::from_axis_angle(&Vec3::y_axis(), std::f64::consts::PI));
    let q = quat_wxyz(&q);
    (
        orientation,
        [q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32],
    )
}

/// MAV_DISTANCE_SENSOR of a sensor kind.
pub fn distance_sensor_type(kind: RangefinderKind) -> MavDistanceSensor {
    match kind {
        RangefinderKind::Laser => MavDistanceSensor::MAV_DISTANCE_SENSOR_LASER,
        RangefinderKind::Ultrasound => MavDistanceSensor::MAV_DISTANCE_SENSOR_ULTRASOUND,
        RangefinderKind::Infrared => MavDistanceSensor::MAV_DISTANCE_SENSOR_INFRARED,
        RangefinderKind::Radar => MavDistanceSensor::MAV_DISTANCE_SENSOR_RADAR,
    }
}

/// DISTANCE_SENSOR of one rangefinder sample at `time_boot_ms` (MAVLink common.xml; PX4's
/// `SimulatorMavlink::publish_distance_topic` reads cm as m / 100, covariance cm^2 as
/// variance m^2 x 1e-4, the orientation, the id into the device id): min and max distance
/// from the configuration; a return as its distance, signal quality
/// [`SIGNAL_QUALITY_RETURN`]; no return, as PX4's drivers report one (`PX4Rangefinder`:
/// a distance outside min..max with signal quality 0), with signal quality
/// [`SIGNAL_QUALITY_INVALID`] and the distance 0 when too close, `max_range_m` + 1 m beyond
/// (the out-of-range value of ArduPilot's and LightWare's drivers, `OUT_OF_RANGE_ADD_CM`);
/// covariance `noise_sigma_m^2` in cm^2 (at most 254: 255 is "unknown"); both fields of
/// view the configured beam width, rad.
pub fn distance_sensor(
    cfg: &RangefinderConfig,
    reading: &RangefinderReading,
    time_boot_ms: u32,
) -> DISTANCE_SENSOR_DATA {
    let (current_m, signal_quality) = match *reading {
        RangefinderReading::Distance(d) => (d, SIGNAL_QUALITY_RETURN),
        RangefinderReading::TooClose => (0.0, SIGNAL_QUALITY_INVALID),
        RangefinderReading::NoReturn => (cfg.max_range_m + 1.0, SIGNAL_QUALITY_INVALID),
    };
    let (orientation, quaternion) = beam_orientation(&cfg.unit_beam_b());
    let sigma_cm = cfg.noise_sigma_m * units::CM_PER_M;
    let fov_rad = cfg.field_of_view_deg.to_radians() as f32;
    DISTANCE_SENSOR_DATA {
        time_boot_ms,
        min_distance: units::m_to_cm_u16(cfg.min_range_m),
        max_distance: units::m_to_cm_u16(cfg.max_range_m),
        current_distance: units::m_to_cm_u16(current_m),
        mavtype: distance_sensor_type(cfg.kind),
        id: cfg.id,
        orientation,
        covariance: (sigma_cm * sigma_cm).round().min(254.0) as u8,
        horizontal_fov: fov_rad,
        vertical_fov: fov_rad,
        quaternion,
        signal_quality,
    }
}
