//! Barometer: static pressure and temperature at the sensor, and the pressure altitude.
//!
//! May use: [`crate::atmosphere`], [`crate::config`], [`crate::frames`], [`crate::units`]
//! and the rest of [`crate::sensors`]; nothing above physics.
//!
//! * Pressure: the world's atmosphere at the CG ([`TrueState::air`], US-1976 with the run's
//!   temperature offset) carried to the sensor height by the hydrostatic equation
//!   `dp = -rho g dh` (the lever arm is centimetres, so the linear form is exact to < 1e-4 Pa).
//! * Errors: white noise of `noise_sigma_pa` per sample, a linear drift `drift_pa_per_s` and an
//!   optional Gauss-Markov drift (`bias_random_walk_pa_per_s_per_rthz`,
//!   `bias_correlation_time_s`); a small white noise on the temperature.
//! * Pressure altitude: the geometric altitude at which the US Standard Atmosphere 1976 (no
//!   offset) has the measured pressure: the atmosphere module's exact inverse of the
//!   standard's layer equations — see [`pressure_altitude_m`].
//!
//! Defaults: PX4-SITL_gazebo-classic `include/gazebo_barometer_plugin.h` /
//! `src/gazebo_barometer_plugin.cpp`: 50 Hz, 1 Pa RMS white noise, drift 0 Pa/s.

use super::noise::{GaussMarkov, STREAM_BARO, Schedule, standard_normal, stream_rng};
use super::{TrueState, check_finite, check_non_negative, check_positive};
use crate::config::ValidationError;
use crate::frames::Vec3;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// Pressure altitude, m (geometric): the altitude at which the US-1976 standard day has the
/// pressure `pressure_pa` ([`crate::atmosphere::altitude_from_pressure`], the exact inverse
/// of the standard's layer equations, clamped to -5..86 km). NaN or non-positive pressure
/// gives NaN: a barometer reading no pressure has no altitude.
pub fn pressure_altitude_m(pressure_pa: f64) -> f64 {
    if !(pressure_pa > 0.0) {
        return f64::NAN;
    }
    crate::atmosphere::altitude_from_pressure(pressure_pa)
}

/// `[sensors.baro]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BaroConfig {
    /// Sample rate, Hz. Default 50 (gazebo_barometer_plugin.h `DEFAULT_PUB_RATE`).
    pub rate_hz: f64,
    /// Sensor position from the CG, body FRD, m. Default at the CG.
    pub position_b_m: [f64; 3],
    /// White pressure noise per sample, Pa. Default 1 (gazebo_barometer_plugin.cpp "1 Pa RMS").
    pub noise_sigma_pa: f64,
    /// Linear drift, Pa/s. Default 0 (gazebo_barometer_plugin.cpp `baroDriftPaPerSec`).
    pub drift_pa_per_s: f64,
    /// Random walk of a Gauss-Markov pressure bias, Pa/s/sqrt(Hz). Default 0.
    pub bias_random_walk_pa_per_s_per_rthz: f64,
    /// Its correlation time, s (`inf`: pure random walk). Default `inf`.
    pub bias_correlation_time_s: f64,
    /// White temperature noise per sample, K. Default 0.01 (the resolution of an MS5611-class
    /// sensor; keeps the temperature channel from repeating one value).
    pub temperature_noise_sigma_k: f64,
}

impl Default for BaroConfig {
    fn default() -> Self {
        BaroConfig {
            rate_hz: 50.0,
            position_b_m: [0.0; 3],
            noise_sigma_pa: 1.0,
            drift_pa_per_s: 0.0,
            bias_random_walk_pa_per_s_per_rthz: 0.0,
            bias_correlation_time_s: f64::INFINITY,
            temperature_noise_sigma_k: 0.01,
        }
    }
}

impl BaroConfig {
    pub fn validate(&self, path: &str) -> Result<(), ValidationError> {
        check_positive(&format!("{path}.rate_hz"), self.rate_hz)?;
        for (i, v) in self.position_b_m.iter().enumerate() {
            check_finite(&format!("{path}.position_b_m[{i}]"), *v)?;
        }
        check_non_negative(&format!("{path}.noise_sigma_pa"), self.noise_sigma_pa)?;
        check_finite(&format!("{path}.drift_pa_per_s"), self.drift_pa_per_s)?;
        check_non_negative(
            &format!("{path}.bias_random_walk_pa_per_s_per_rthz"),
            self.bias_random_walk_pa_per_s_per_rthz,
        )?;
        super::imu::check_correlation_time(
            &format!("{path}.bias_correlation_time_s"),
            self.bias_correlation_time_s,
        )?;
        check_non_negative(
            &format!("{path}.temperature_noise_sigma_k"),
            self.temperature_noise_sigma_k,
        )?;
        Ok(())
    }
}

/// One barometer sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BaroReading {
    /// Absolute (static) pressure, Pa.
    pub pressure_pa: f64,
    /// Temperature, K.
    pub temperature_k: f64,
    /// Pressure altitude (US-1976 standard day) of the measured pressure, m.
    pub pressure_alt_m: f64,
}

/// The barometer model of a run.
#[derive(Clone, Debug)]
pub struct Baro {
    schedule: Schedule,
    position_b: Vec3,
    noise_sigma_pa: f64,
    drift_pa_per_s: f64,
    bias: GaussMarkov,
    temperature_noise_sigma_k: f64,
    t_first_s: Option<f64>,
    rng: ChaCha8Rng,
}

impl Baro {
    pub fn new(cfg: &BaroConfig, seed: u64, dt_s: f64) -> Self {
        let interval = (1.0 / cfg.rate_hz).max(dt_s);
        Baro {
            schedule: Schedule::new(cfg.rate_hz),
            position_b: Vec3::from(cfg.position_b_m),
            noise_sigma_pa: cfg.noise_sigma_pa,
            drift_pa_per_s: cfg.drift_pa_per_s,
            bias: GaussMarkov::from_random_walk(
                cfg.bias_random_walk_pa_per_s_per_rthz,
                cfg.bias_correlation_time_s,
                interval,
            ),
            temperature_noise_sigma_k: cfg.temperature_noise_sigma_k,
            t_first_s: None,
            rng: stream_rng(seed, STREAM_BARO),
        }
    }

    /// The error-free static pressure at the sensor, Pa.
    pub fn true_pressure_pa(&self, s: &TrueState) -> f64 {
        // sensor depth below the CG along the local vertical (NED down), m
        let down = (s.attitude * self.position_b).z;
        s.air.pressure_pa + s.air.density_kgpm3 * crate::units::G0_MPS2 * down
    }

    /// A sample if one is due at this step.
    pub fn sample(&mut self, s: &TrueState, dt_s: f64) -> Option<BaroReading> {
        if !self.schedule.due(s.time_s, dt_s) {
            return None;
        }
        let t0 = *self.t_first_s.get_or_insert(s.time_s);
        let bias = self.bias.step(&mut self.rng);
        let noise = self.noise_sigma_pa * standard_normal(&mut self.rng);
        let t_noise = self.temperature_noise_sigma_k * standard_normal(&mut self.rng);
        let p = self.true_pressure_pa(s) + noise + bias + self.drift_pa_per_s * (s.time_s - t0);
        Some(BaroReading {
            pressure_pa: p,
            temperature_k: s.air.temperature_k + t_noise,
            pressure_alt_m: pressure_altitude_m(p),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pressure_altitude_of_the_us1976_table_values() {
        // US-1976 Table I (geometric altitude, pressure): 0 m 101325 Pa, 500 m 95461 Pa,
        // 5000 m 54048 Pa, 11 000 m 22700 Pa, 20 000 m 5529.3 Pa, 32 000 m 889.06 Pa.
        // The table prints 5 significant figures: 0.5 unit in the last place is at most
        // 0.005 % of p, i.e. dz = 0.00005 p / (rho g) < 0.5 m at these heights: tolerance 1 m.
        for &(z, p) in &[
            (0.0, 101_325.0),
            (500.0, 95_461.0),
            (5_000.0, 54_048.0),
            (11_000.0, 22_700.0),
            (20_000.0, 5_529.3),
            (32_000.0, 889.06),
        ] {
            let h = pressure_altitude_m(p);
            assert!((h - z).abs() < 1.0, "p = {p}: {h} m, table {z} m");
        }
    }

    #[test]
    fn pressure_altitude_of_nonsense_is_nan() {
        assert!(pressure_altitude_m(f64::NAN).is_nan());
        assert!(pressure_altitude_m(-5.0).is_nan());
        assert!(pressure_altitude_m(0.0).is_nan());
    }
}
