//! Differential pressure of a pitot-static probe.
//!
//! May use: [`crate::config`], [`crate::frames`] and the rest of [`crate::sensors`];
//! nothing above physics.
//!
//! `dp = sign(V_p) 1/2 rho V_p^2`, with `V_p` the air-relative velocity at the probe along its
//! axis: `V_p = a . (v_air_b + omega x r)` (the incompressible Bernoulli relation; the
//! compressibility correction is below 0.3 % up to Mach 0.1 and is left out, as PX4 leaves it
//! out of its IAS). The sign follows PX4-SITL_gazebo-classic `src/gazebo_airspeed_plugin.cpp`:
//! air from behind gives a negative reading. PX4 computes IAS = sqrt(2 dp / 1.225) with dp in
//! Pa; the reading here is in hPa, as HIL_SENSOR.diff_pressure.
//!
//! Defaults: gazebo_airspeed_plugin.cpp `diff_pressure_stddev_` 0.01 hPa = 1 Pa, and the rate
//! of PX4-SITL_gazebo-classic `models/airspeed/airspeed.sdf` (`update_rate` 5 Hz).

use super::noise::{STREAM_AIRSPEED, Schedule, standard_normal, stream_rng};
use super::{TrueState, check_finite, check_non_negative, check_positive};
use crate::config::ValidationError;
use crate::frames::Vec3;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// `[sensors.airspeed]`; its presence means the airframe has a pitot.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AirspeedConfig {
    /// Sample rate, Hz. Default 5 (airspeed.sdf).
    pub rate_hz: f64,
    /// White noise per sample, Pa. Default 1 (gazebo_airspeed_plugin.cpp, 0.01 hPa).
    pub noise_sigma_pa: f64,
    /// Direction of the probe (where it points), body FRD; normalised. Default +x.
    pub axis_b: [f64; 3],
    /// Probe position from the CG, body FRD, m. Default at the CG.
    pub position_b_m: [f64; 3],
}

impl Default for AirspeedConfig {
    fn default() -> Self {
        AirspeedConfig {
            rate_hz: 5.0,
            noise_sigma_pa: 1.0,
            axis_b: [1.0, 0.0, 0.0],
            position_b_m: [0.0; 3],
        }
    }
}

impl AirspeedConfig {
    pub fn validate(&self, path: &str) -> Result<(), ValidationError> {
        check_positive(&format!("{path}.rate_hz"), self.rate_hz)?;
        check_non_negative(&format!("{path}.noise_sigma_pa"), self.noise_sigma_pa)?;
        for (i, v) in self.position_b_m.iter().enumerate() {
            check_finite(&format!("{path}.position_b_m[{i}]"), *v)?;
        }
        for (i, v) in self.axis_b.iter().enumerate() {
            check_finite(&format!("{path}.axis_b[{i}]"), *v)?;
        }
        if !(Vec3::from(self.axis_b).norm() > 1e-9) {
            return Err(ValidationError::new(
                format!("{path}.axis_b"),
                "must not be the zero vector",
            ));
        }
        Ok(())
    }
}

/// One differential-pressure sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AirspeedReading {
    /// Pitot minus static pressure, Pa.
    pub diff_pressure_pa: f64,
}

/// The pitot-static model of a run.
#[derive(Clone, Debug)]
pub struct Airspeed {
    schedule: Schedule,
    noise_sigma_pa: f64,
    axis_b: Vec3,
    position_b: Vec3,
    rng: ChaCha8Rng,
}

impl Airspeed {
    pub fn new(cfg: &AirspeedConfig, seed: u64) -> Self {
        let axis = Vec3::from(cfg.axis_b);
        let n = axis.norm();
        Airspeed {
            schedule: Schedule::new(cfg.rate_hz),
            noise_sigma_pa: cfg.noise_sigma_pa,
            axis_b: if n > 0.0 { axis / n } else { Vec3::x() },
            position_b: Vec3::from(cfg.position_b_m),
            rng: stream_rng(seed, STREAM_AIRSPEED),
        }
    }

    /// The error-free differential pressure, Pa.
    pub fn true_diff_pressure_pa(&self, s: &TrueState) -> f64 {
        let v = s.air_velocity_b + s.omega_b.cross(&self.position_b);
        let vp = self.axis_b.dot(&v);
        vp.signum() * 0.5 * s.air.density_kgpm3 * vp * vp
    }

    /// A sample if one is due at this step.
    pub fn sample(&mut self, s: &TrueState, dt_s: f64) -> Option<AirspeedReading> {
        if !self.schedule.due(s.time_s, dt_s) {
            return None;
        }
        let dp =
            self.true_diff_pressure_pa(s) + self.noise_sigma_pa * standard_normal(&mut self.rng);
        Some(AirspeedReading {
            diff_pressure_pa: dp,
        })
    }
}
