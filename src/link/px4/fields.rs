//! HIL_SENSOR.fields_updated: which of the message's fields carry a new sample at a step, from
//! the sensors' readings (MAVLink common.xml, HIL_SENSOR_UPDATED_FLAGS; PX4's
//! `SimulatorMavlink::handle_message_hil_sensor` reads each group only when its bits are set).
//!
//! May use: [`crate::sensors`] (the readings).

use crate::sensors::SensorReadings;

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
