//! The home, the true states and the statistics the sensor tests (tests/sensors_*.rs)
//! share: PX4's default home (47.397742 N, 8.545594 E, 488 m, PX4-SITL_gazebo-classic
//! `gazebo_gps_plugin.h` / `gazebo_barometer_plugin.h`), WGS-84 normal gravity (NIMA
//! TR8350.2), the US Standard Atmosphere 1976 there, and the Allan deviation of white noise
//! (IEEE Std 952-1997). Physics step 4 ms (250 Hz, the Gazebo-classic default).

use sixdof::atmosphere::{AirState, us1976};
use sixdof::earth::Geodetic;
use sixdof::earth::wgs84::normal_gravity;
use sixdof::frames::{Quat, Vec3};
use sixdof::sensors::{
    AccelConfig, AirspeedConfig, GyroConfig, SensorReadings, Sensors, SensorsConfig, TrueState,
};

pub const DT: f64 = 0.004;

pub const HOME_LAT_DEG: f64 = 47.397742;

pub const HOME_LON_DEG: f64 = 8.545594;

pub const HOME_ALT_M: f64 = 488.0;

pub fn home() -> Geodetic {
    Geodetic::from_degrees(HOME_LAT_DEG, HOME_LON_DEG, HOME_ALT_M)
}

pub fn g_local() -> f64 {
    normal_gravity(HOME_LAT_DEG.to_radians(), HOME_ALT_M)
}

pub fn air_at_home() -> AirState {
    us1976(HOME_ALT_M, 0.0)
}

/// At rest at home with attitude `q`: the specific force is minus gravity, in body axes; the
/// CG on the ground plane.
pub fn at_rest(t: f64, q: Quat) -> TrueState {
    TrueState {
        time_s: t,
        position: home(),
        velocity_ned: Vec3::zeros(),
        attitude: q,
        omega_b: Vec3::zeros(),
        omega_dot_b: Vec3::zeros(),
        specific_force_b: q.inverse_transform_vector(&Vec3::new(0.0, 0.0, -g_local())),
        air_velocity_b: Vec3::zeros(),
        air: air_at_home(),
        height_agl_m: 0.0,
    }
}

pub fn level_at_rest(t: f64) -> TrueState {
    at_rest(t, Quat::identity())
}

/// Step `seconds` of simulation time at the states `state(t)`.
pub fn run(
    cfg: &SensorsConfig,
    seed: u64,
    seconds: f64,
    state: impl Fn(f64) -> TrueState,
) -> Vec<SensorReadings> {
    let mut sensors = Sensors::new(cfg, seed, DT).expect("valid sensor configuration");
    let steps = (seconds / DT).round() as usize;
    (0..steps)
        .map(|k| sensors.step(&state(k as f64 * DT)))
        .collect()
}

pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

pub fn std_dev(x: &[f64]) -> f64 {
    let m = mean(x);
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() - 1) as f64).sqrt()
}

/// How many standard deviations of its own noise a mean may stray from the truth. A Gaussian
/// mean lands beyond 5 sigma with probability 5.7e-7, so none of the few dozen channels
/// checked here trips it for any seed, while a 1 % scale error on g (0.098 m/s^2) sits
/// hundreds of these bounds away on a 60-s accelerometer mean.
pub const K_SIGMA: f64 = 5.0;

/// The bound on the mean of `n` samples of white noise of per-sample sigma `sigma`.
pub fn mean_bound(sigma: f64, n: usize) -> f64 {
    K_SIGMA * sigma / (n as f64).sqrt()
}

/// Overlapping Allan deviation of rate samples `y` at `tau = m tau0`, from the integrated
/// signal ("phase") `x_k = tau0 sum_{i<k} y_i`:
/// `avar = sum_k (x_{k+2m} - 2 x_{k+m} + x_k)^2 / (2 tau^2 (N - 2m))`, N phase points
/// (W. J. Riley, NIST Special Publication 1065, *Handbook of Frequency Stability Analysis*,
/// 2008, overlapping Allan variance; IEEE Std 952-1997 Annex C for inertial sensors).
pub fn allan_deviation(y: &[f64], tau0: f64, m: usize) -> f64 {
    let mut x = Vec::with_capacity(y.len() + 1);
    x.push(0.0);
    for v in y {
        x.push(x.last().unwrap() + v * tau0);
    }
    let n = x.len();
    let tau = m as f64 * tau0;
    let terms = n - 2 * m;
    let sum: f64 = (0..terms)
        .map(|k| (x[k + 2 * m] - 2.0 * x[k + m] + x[k]).powi(2))
        .sum();
    (sum / (2.0 * tau * tau * terms as f64)).sqrt()
}

/// Least-squares slope of log(adev) against log(tau) over the cluster sizes `ms`.
pub fn allan_slope(y: &[f64], tau0: f64, ms: &[usize]) -> f64 {
    let pts: Vec<(f64, f64)> = ms
        .iter()
        .map(|&m| ((m as f64 * tau0).ln(), allan_deviation(y, tau0, m).ln()))
        .collect();
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / pts.len() as f64;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// Check a white-noise channel sampled at `rate_hz`: standard deviation within 10 % of
/// `sigma`, Allan deviation within 10 % of `sigma / sqrt(rate tau)` = `N / sqrt(tau)` at the
/// short cluster sizes, and Allan slope within 10 % of -1/2 over `slope_ms`.
///
/// Tolerances: with 15 000 samples the standard deviation estimate has a relative sd of
/// 1/sqrt(2 * 15 000) = 0.6 %; the overlapping Allan deviation of white noise at cluster size m
/// has about 3N/(2m) degrees of freedom (the white-FM approximation in NIST SP 1065, after
/// Howe, Allan & Barnes 1981), i.e.
/// a relative sd of sqrt(m / 3N): 1.5 % at m = 8 of N = 15 000 and 6 % at m = 64, whose error
/// moves the fitted slope by about 0.06 / ln(64) = 0.015, against the 0.05 allowed.
pub fn check_white_channel(name: &str, y: &[f64], rate_hz: f64, sigma: f64, slope_ms: &[usize]) {
    let sd = std_dev(y);
    assert!(
        (sd / sigma - 1.0).abs() < 0.1,
        "{name}: sd {sd:.5e}, configured {sigma:.5e}"
    );
    let tau0 = 1.0 / rate_hz;
    for m in [1usize, 2, 4, 8] {
        let tau = m as f64 * tau0;
        let adev = allan_deviation(y, tau0, m);
        let expected = sigma / (rate_hz * tau).sqrt();
        assert!(
            (adev / expected - 1.0).abs() < 0.1,
            "{name}: adev({tau} s) = {adev:.5e}, N/sqrt(tau) = {expected:.5e}"
        );
    }
    let slope = allan_slope(y, tau0, slope_ms);
    assert!(
        (slope + 0.5).abs() < 0.05,
        "{name}: Allan slope {slope:.4}, white noise -0.5"
    );
    eprintln!("{name}: sd {sd:.5e} (configured {sigma:.5e}), Allan slope {slope:.4}");
}

pub fn axis(readings: &[SensorReadings], f: impl Fn(&SensorReadings) -> Option<f64>) -> Vec<f64> {
    readings.iter().filter_map(f).collect()
}

/// The IMU of Gazebo-classic's plane.sdf before its PR #1065 (ADIS16448 class): a real
/// turn-on bias and bias random walk.
pub fn adis16448_config() -> SensorsConfig {
    let mut cfg = SensorsConfig::default();
    cfg.imu.gyro = GyroConfig {
        noise_density_radps_per_rthz: 0.0003394,
        bias_random_walk_radps2_per_rthz: 3.8785e-5,
        bias_correlation_time_s: 1000.0,
        turn_on_bias_sigma_radps: 0.0087,
        ..GyroConfig::default()
    };
    cfg.imu.accel = AccelConfig {
        noise_density_mps2_per_rthz: 0.004,
        bias_random_walk_mps3_per_rthz: 0.006,
        bias_correlation_time_s: 300.0,
        turn_on_bias_sigma_mps2: 0.196,
        ..AccelConfig::default()
    };
    cfg
}

/// Default sensors plus a default pitot along body x.
pub fn with_pitot() -> SensorsConfig {
    SensorsConfig {
        airspeed: Some(AirspeedConfig::default()),
        ..SensorsConfig::default()
    }
}
