//! Sensor faults: a lost GPS, a silent barometer or magnetometer, a drifting baro, offsets
//! and biases, a blocked pitot. Applied by [`super::Sensors::step`] after each model has
//! sampled, so a model's own noise streams draw the same numbers with and without a fault
//! (a run that clears a fault goes on exactly as the run without it would have).
//!
//! May use: [`crate::atmosphere`], [`crate::frames`] and the rest of [`crate::sensors`];
//! nothing above physics.
//!
//! What each does to [`super::SensorReadings`]:
//! * `gps_disabled`: no report is released (`gps.updated` false; the receiver keeps
//!   tracking, so re-enabling resumes at the next report), as ArduPilot's `SIM_GPS_DISABLE`.
//! * `baro_disabled`, `mag_disabled`: the sensor stops updating (the last value held,
//!   `updated` false), so HIL_SENSOR's `fields_updated` drops its bits.
//! * `baro_drift_mps`: the barometric altitude moves away from the truth at this rate from
//!   when it is set (the offset accumulates step by step and survives a change of rate);
//!   the pressure reported is the US-1976 pressure at the drifted pressure altitude, so the
//!   pressure altitude reads exactly the true one plus the offset.
//! * `mag_offset_b_t`, `accel_bias_b_mps2`, `gyro_bias_b_radps`: added to every sample,
//!   body axes.
//! * `airspeed_blocked`: the differential pressure is frozen at the last value before the
//!   blockage (a pitot blocked by ice or an insect keeps its trapped pressure).
//!
//! The GPS horizontal noise (`SIM_GPS_NOISE`) changes the GPS model itself
//! ([`super::Gps::set_horizontal_noise_sigma_m`]), since it shapes the reported accuracy.

use super::{SensorReadings, pressure_altitude_m};
use crate::atmosphere::us1976;
use crate::frames::Vec3;

/// The sensor faults in force. The default is a healthy set of sensors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorFaults {
    pub gps_disabled: bool,
    pub baro_disabled: bool,
    /// Barometric altitude drift rate, m/s.
    pub baro_drift_mps: f64,
    pub mag_disabled: bool,
    /// Added to the magnetometer, body axes, T.
    pub mag_offset_b_t: Vec3,
    /// Added to the accelerometer, body axes, m/s^2.
    pub accel_bias_b_mps2: Vec3,
    /// Added to the gyroscope, body axes, rad/s.
    pub gyro_bias_b_radps: Vec3,
    pub airspeed_blocked: bool,
}

/// A probe that can be blocked: blocked, it reads what it read last before the blockage
/// (the pressure trapped in it); clear, it reads through. Used for the synthesized pitot
/// here and for the true airspeed the ArduPilot link sends.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Blockage {
    last: f64,
    trapped: Option<f64>,
}

impl Blockage {
    /// What the probe reads at this step when its true reading is `value`.
    pub fn read(&mut self, blocked: bool, value: f64) -> f64 {
        if blocked {
            *self.trapped.get_or_insert(self.last)
        } else {
            self.trapped = None;
            self.last = value;
            value
        }
    }
}

/// The state a fault carries from step to step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct FaultState {
    /// Accumulated barometric altitude offset, m.
    pub baro_offset_m: f64,
    /// The pitot's differential pressure through a blockage, Pa.
    pub pitot: Blockage,
}

impl SensorFaults {
    /// Apply the faults to the readings of one step, `dt_s` long.
    pub(super) fn apply(&self, state: &mut FaultState, readings: &mut SensorReadings, dt_s: f64) {
        let imu = &mut readings.imu.value;
        imu.accel_b_mps2 += self.accel_bias_b_mps2;
        imu.gyro_b_radps += self.gyro_bias_b_radps;

        if readings.mag.updated {
            readings.mag.value.field_b_t += self.mag_offset_b_t;
        }
        if self.mag_disabled {
            readings.mag.updated = false;
        }

        if self.baro_drift_mps.is_finite() {
            state.baro_offset_m += self.baro_drift_mps * dt_s;
        }
        if readings.baro.updated && state.baro_offset_m != 0.0 {
            let b = &mut readings.baro.value;
            let alt = pressure_altitude_m(b.pressure_pa) + state.baro_offset_m;
            let p = us1976(alt, 0.0).pressure_pa;
            b.pressure_pa = p;
            b.pressure_alt_m = pressure_altitude_m(p);
        }
        if self.baro_disabled {
            readings.baro.updated = false;
        }

        if let Some(a) = readings.airspeed.as_mut() {
            a.value.diff_pressure_pa = state
                .pitot
                .read(self.airspeed_blocked, a.value.diff_pressure_pa);
        }

        if self.gps_disabled {
            readings.gps.updated = false;
        }
    }
}
