//! Inertial measurement unit: accelerometer (specific force) and gyroscope (body rates) at a
//! point of the body, sampled every physics step.
//!
//! May use: [`crate::config`], [`crate::frames`], [`crate::units`] and the rest of
//! [`crate::sensors`]; nothing above physics.
//!
//! * Accelerometer: the specific force (non-gravitational acceleration) at the IMU, body FRD,
//!   so a level vehicle at rest reads (0, 0, -g). At a lever arm `r` from the CG, by the
//!   acceleration of a body-fixed point of a rigid body (the "lever-arm" or "size effect" term
//!   of strapdown navigation, e.g. Titterton & Weston, *Strapdown Inertial Navigation
//!   Technology*, 2nd ed.): `f_imu = f_cg + omega_dot x r + omega x (omega x r)`.
//! * Gyroscope: the body angular velocity relative to inertial space, the same at every point
//!   of a rigid body.
//! * Errors per axis ([`NoisyTriad`]): scale factor, turn-on bias, Gauss-Markov bias (random
//!   walk with a correlation time), white noise from the noise density at the step rate, and
//!   saturation at the range. The IMU axes are the body axes (no misalignment).
//!
//! Defaults: the TDK IIM-42653 that PX4-SITL_gazebo-classic `include/gazebo_imu_plugin.h`
//! models since its PR #1065 (2025-03), as noise *densities*. That header takes the part's
//! total RMS noise, 0.05 deg/s-rms and 0.65 mg-rms (its own comments), as densities per
//! sqrt(Hz). Taking those RMS figures over a 100 Hz noise bandwidth (OURS: the bandwidth TDK's
//! datasheets state RMS noise at, not read from the IIM-42653's own sheet), the densities are
//! ten times smaller: gyro 0.005 deg/s/sqrt(Hz) = 8.727e-5 rad/s/sqrt(Hz), accel
//! 65 ug/sqrt(Hz) = 6.37e-4 m/s^2/sqrt(Hz), the order of the family's published densities
//! (ICM-42688-P: 0.0028 deg/s/sqrt(Hz), 75 ug/sqrt(Hz)). Flown by real PX4 (hovering quadx,
//! tools/px4_sitl_flight.py), EKF2's attitude error against the truth was 2.35 deg RMS with
//! the header's figures (yaw wandering 2-4 deg), 0.45-0.87 deg with these (three seeds), and
//! 0.24 deg with no noise. No random walk, no turn-on bias, correlation times 1000 s / 300 s
//! (the header's).
//! Ranges: +-16 g and +-2000 deg/s, the full scales PX4 sets on its primary IMUs, which give
//! the LSBs of [`ACCEL_LSB_MPS2`] and [`GYRO_LSB_RADPS`].

use super::noise::{NoisyTriad, STREAM_ACCEL, STREAM_GYRO, stream_rng, white_sigma};
use super::{TrueState, check_finite, check_non_negative, check_positive};
use crate::config::ValidationError;
use crate::frames::Vec3;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

use crate::units::G0_MPS2 as G0;

/// PX4's accelerometer quantisation on its primary IMU: g/2048 (16-bit, +-16 g).
pub const ACCEL_LSB_MPS2: f64 = G0 / 2048.0;
/// PX4's gyroscope quantisation on its primary IMU: 2000/32768 deg/s (16-bit, +-2000 deg/s).
pub const GYRO_LSB_RADPS: f64 = 2000.0 / 32768.0 * std::f64::consts::PI / 180.0;

/// `[sensors.imu.accel]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AccelConfig {
    /// White-noise density, m/s^2/sqrt(Hz). Default 6.37e-4 (IIM-42653, 0.65 mg-rms over 100 Hz).
    pub noise_density_mps2_per_rthz: f64,
    /// Bias random walk, m/s^2/s/sqrt(Hz) (= m/s^3/sqrt(Hz)). Default 0 (gazebo_imu_plugin.h).
    pub bias_random_walk_mps3_per_rthz: f64,
    /// Bias correlation time, s (`inf`: pure random walk). Default 300 (gazebo_imu_plugin.h).
    pub bias_correlation_time_s: f64,
    /// Standard deviation of the turn-on bias, m/s^2. Default 0 (gazebo_imu_plugin.h).
    pub turn_on_bias_sigma_mps2: f64,
    /// Scale-factor error per axis (0.01 = +1 %). Default 0.
    pub scale_factor_error: [f64; 3],
    /// Saturation, m/s^2. Default 16 g = 156.9 m/s^2.
    pub range_mps2: f64,
}

impl Default for AccelConfig {
    fn default() -> Self {
        AccelConfig {
            noise_density_mps2_per_rthz: 6.37e-4,
            bias_random_walk_mps3_per_rthz: 0.0,
            bias_correlation_time_s: 300.0,
            turn_on_bias_sigma_mps2: 0.0,
            scale_factor_error: [0.0; 3],
            range_mps2: 16.0 * G0,
        }
    }
}

/// `[sensors.imu.gyro]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GyroConfig {
    /// White-noise density, rad/s/sqrt(Hz). Default 8.727e-5 (IIM-42653, 0.05 deg/s-rms over
    /// 100 Hz).
    pub noise_density_radps_per_rthz: f64,
    /// Bias random walk, rad/s/s/sqrt(Hz) (= rad/s^2/sqrt(Hz)). Default 0 (gazebo_imu_plugin.h).
    pub bias_random_walk_radps2_per_rthz: f64,
    /// Bias correlation time, s (`inf`: pure random walk). Default 1000 (gazebo_imu_plugin.h).
    pub bias_correlation_time_s: f64,
    /// Standard deviation of the turn-on bias, rad/s. Default 0 (gazebo_imu_plugin.h).
    pub turn_on_bias_sigma_radps: f64,
    /// Scale-factor error per axis. Default 0.
    pub scale_factor_error: [f64; 3],
    /// Saturation, rad/s. Default 2000 deg/s = 34.9 rad/s.
    pub range_radps: f64,
}

impl Default for GyroConfig {
    fn default() -> Self {
        GyroConfig {
            noise_density_radps_per_rthz: 8.727e-5,
            bias_random_walk_radps2_per_rthz: 0.0,
            bias_correlation_time_s: 1000.0,
            turn_on_bias_sigma_radps: 0.0,
            scale_factor_error: [0.0; 3],
            range_radps: 2000.0_f64.to_radians(),
        }
    }
}

/// `[sensors.imu]`.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuConfig {
    /// IMU position from the CG, body FRD, m. Default at the CG.
    pub position_b_m: [f64; 3],
    pub accel: AccelConfig,
    pub gyro: GyroConfig,
}

impl ImuConfig {
    /// Semantic checks (any physics step: see [`ImuConfig::check_px4_quantisation`] for
    /// the one PX4 adds).
    pub fn validate(&self, path: &str) -> Result<(), ValidationError> {
        for (i, v) in self.position_b_m.iter().enumerate() {
            check_finite(&format!("{path}.position_b_m[{i}]"), *v)?;
        }
        let a = &self.accel;
        let ap = format!("{path}.accel");
        check_non_negative(
            &format!("{ap}.noise_density_mps2_per_rthz"),
            a.noise_density_mps2_per_rthz,
        )?;
        check_non_negative(
            &format!("{ap}.bias_random_walk_mps3_per_rthz"),
            a.bias_random_walk_mps3_per_rthz,
        )?;
        check_correlation_time(
            &format!("{ap}.bias_correlation_time_s"),
            a.bias_correlation_time_s,
        )?;
        check_non_negative(
            &format!("{ap}.turn_on_bias_sigma_mps2"),
            a.turn_on_bias_sigma_mps2,
        )?;
        check_scale(&format!("{ap}.scale_factor_error"), &a.scale_factor_error)?;
        check_positive(&format!("{ap}.range_mps2"), a.range_mps2)?;
        let g = &self.gyro;
        let gp = format!("{path}.gyro");
        check_non_negative(
            &format!("{gp}.noise_density_radps_per_rthz"),
            g.noise_density_radps_per_rthz,
        )?;
        check_non_negative(
            &format!("{gp}.bias_random_walk_radps2_per_rthz"),
            g.bias_random_walk_radps2_per_rthz,
        )?;
        check_correlation_time(
            &format!("{gp}.bias_correlation_time_s"),
            g.bias_correlation_time_s,
        )?;
        check_non_negative(
            &format!("{gp}.turn_on_bias_sigma_radps"),
            g.turn_on_bias_sigma_radps,
        )?;
        check_scale(&format!("{gp}.scale_factor_error"), &g.scale_factor_error)?;
        check_positive(&format!("{gp}.range_radps"), g.range_radps)?;
        Ok(())
    }

    /// What PX4 needs of an IMU sampled every `dt_s`: a per-sample noise of at least one of
    /// its LSBs (g/2048, 2000/32768 deg/s), or it sees identical quantised samples and marks
    /// the IMU stale after 100 of them. A check of the PX4 link, not of the model: a
    /// headless run or ArduPilot (sent the true state) flies a quieter IMU at any step.
    pub fn check_px4_quantisation(&self, path: &str, dt_s: f64) -> Result<(), ValidationError> {
        let rate = 1.0 / dt_s;
        let a = &self.accel;
        let ap = format!("{path}.accel");
        let sigma = white_sigma(a.noise_density_mps2_per_rthz, rate);
        if sigma < ACCEL_LSB_MPS2 {
            return Err(ValidationError::new(
                format!("{ap}.noise_density_mps2_per_rthz"),
                format!(
                    "per-sample accelerometer noise {sigma:.3e} m/s^2 at {rate:.0} Hz is below PX4's \
                     quantisation g/2048 = {ACCEL_LSB_MPS2:.3e} m/s^2; PX4 would mark the IMU stale \
                     (need noise density >= {:.3e})",
                    ACCEL_LSB_MPS2 / rate.sqrt()
                ),
            ));
        }
        let g = &self.gyro;
        let gp = format!("{path}.gyro");
        let sigma = white_sigma(g.noise_density_radps_per_rthz, rate);
        if sigma < GYRO_LSB_RADPS {
            return Err(ValidationError::new(
                format!("{gp}.noise_density_radps_per_rthz"),
                format!(
                    "per-sample gyroscope noise {sigma:.3e} rad/s at {rate:.0} Hz is below PX4's \
                     quantisation 2000/32768 deg/s = {GYRO_LSB_RADPS:.3e} rad/s; PX4 would mark the \
                     IMU stale (need noise density >= {:.3e})",
                    GYRO_LSB_RADPS / rate.sqrt()
                ),
            ));
        }
        Ok(())
    }
}

/// A correlation time is positive; `inf` means a pure random walk.
pub(crate) fn check_correlation_time(key: &str, tau_s: f64) -> Result<(), ValidationError> {
    if tau_s > 0.0 {
        Ok(())
    } else {
        Err(ValidationError::new(
            key,
            format!("must be > 0 s (inf for a pure random walk), got {tau_s}"),
        ))
    }
}

fn check_scale(key: &str, s: &[f64; 3]) -> Result<(), ValidationError> {
    for (i, v) in s.iter().enumerate() {
        if !(v.is_finite() && *v > -1.0) {
            return Err(ValidationError::new(
                format!("{key}[{i}]"),
                format!("must be finite and > -1, got {v}"),
            ));
        }
    }
    Ok(())
}

/// One IMU sample, body FRD.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImuReading {
    /// Specific force at the IMU, m/s^2 (level at rest: (0, 0, -g)).
    pub accel_b_mps2: Vec3,
    /// Angular velocity relative to inertial space, rad/s.
    pub gyro_b_radps: Vec3,
}

/// The IMU model of a run.
#[derive(Clone, Debug)]
pub struct Imu {
    position_b: Vec3,
    accel: NoisyTriad,
    gyro: NoisyTriad,
    rng_accel: ChaCha8Rng,
    rng_gyro: ChaCha8Rng,
}

impl Imu {
    /// Build (the turn-on biases are drawn here). `dt_s` is the sample interval (every step).
    pub fn new(cfg: &ImuConfig, seed: u64, dt_s: f64) -> Self {
        let rate = 1.0 / dt_s;
        let mut rng_accel = stream_rng(seed, STREAM_ACCEL);
        let mut rng_gyro = stream_rng(seed, STREAM_GYRO);
        let a = &cfg.accel;
        let accel = NoisyTriad::new(
            white_sigma(a.noise_density_mps2_per_rthz, rate),
            a.bias_random_walk_mps3_per_rthz,
            a.bias_correlation_time_s,
            a.turn_on_bias_sigma_mps2,
            a.scale_factor_error,
            a.range_mps2,
            dt_s,
            &mut rng_accel,
        );
        let g = &cfg.gyro;
        let gyro = NoisyTriad::new(
            white_sigma(g.noise_density_radps_per_rthz, rate),
            g.bias_random_walk_radps2_per_rthz,
            g.bias_correlation_time_s,
            g.turn_on_bias_sigma_radps,
            g.scale_factor_error,
            g.range_radps,
            dt_s,
            &mut rng_gyro,
        );
        Imu {
            position_b: Vec3::from(cfg.position_b_m),
            accel,
            gyro,
            rng_accel,
            rng_gyro,
        }
    }

    /// The error-free specific force at the IMU, body axes.
    pub fn true_specific_force(&self, s: &TrueState) -> Vec3 {
        let r = &self.position_b;
        s.specific_force_b + s.omega_dot_b.cross(r) + s.omega_b.cross(&s.omega_b.cross(r))
    }

    /// One sample (called every step).
    pub fn sample(&mut self, s: &TrueState) -> ImuReading {
        let f = self.true_specific_force(s);
        ImuReading {
            accel_b_mps2: self.accel.measure(&f, &mut self.rng_accel),
            gyro_b_radps: self.gyro.measure(&s.omega_b, &mut self.rng_gyro),
        }
    }

    /// The turn-on biases drawn for this run (accelerometer m/s^2, gyroscope rad/s).
    pub fn turn_on_biases(&self) -> (Vec3, Vec3) {
        (self.accel.turn_on_bias(), self.gyro.turn_on_bias())
    }
}
