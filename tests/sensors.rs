//! Sensor models: what the IMU, barometer, magnetometer, pitot and GPS report for a synthetic
//! true state (and, for the coordinated turn, for the state the World flies). Means are held
//! to a few sigma of their own configured noise ([`mean_bound`]).
//!
//! References: PX4's default home (47.397742 N, 8.545594 E, 488 m, PX4-SITL_gazebo-classic
//! `gazebo_gps_plugin.h` / `gazebo_barometer_plugin.h`); WGS-84 normal gravity (NIMA TR8350.2);
//! the US Standard Atmosphere 1976; the WMM2025 test values (WMM2025 Technical Report,
//! doi:10.25923/prbc-s316, as distributed in NOAA's WMM2025_TEST_VALUES.txt); an independent
//! WMM2025 implementation (pygeomag 1.1.0 with NOAA's WMM_2025.COF); IEEE Std 952-1997 for the
//! Allan deviation of white noise. Physics step 4 ms (250 Hz, the Gazebo-classic default).

use serde::Deserialize;
use sixdof::atmosphere::{AirState, us1976};
use sixdof::earth::Geodetic;
use sixdof::earth::wgs84::{A, E2, normal_gravity};
use sixdof::frames::{Quat, Vec3, quat_from_euler};
use sixdof::sensors::imu::{ACCEL_LSB_MPS2, GYRO_LSB_RADPS};
use sixdof::sensors::mag::parse_date;
use sixdof::sensors::{
    AccelConfig, AirspeedConfig, GpsConfig, GpsOutage, GyroConfig, HIL_SENSOR_ACCEL,
    HIL_SENSOR_GYRO, SensorReadings, Sensors, SensorsConfig, TrueState, pressure_altitude_m,
    wmm_field_ned_gauss,
};
use sixdof::sim::trim::{TrimRequest, trim, world_over};

const DT: f64 = 0.004;
const HOME_LAT_DEG: f64 = 47.397742;
const HOME_LON_DEG: f64 = 8.545594;
const HOME_ALT_M: f64 = 488.0;

fn home() -> Geodetic {
    Geodetic::from_degrees(HOME_LAT_DEG, HOME_LON_DEG, HOME_ALT_M)
}

fn g_local() -> f64 {
    normal_gravity(HOME_LAT_DEG.to_radians(), HOME_ALT_M)
}

fn air_at_home() -> AirState {
    us1976(HOME_ALT_M, 0.0)
}

/// At rest at home with attitude `q`: the specific force is minus gravity, in body axes.
fn at_rest(t: f64, q: Quat) -> TrueState {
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
    }
}

fn level_at_rest(t: f64) -> TrueState {
    at_rest(t, Quat::identity())
}

/// Step `seconds` of simulation time at the states `state(t)`.
fn run(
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

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn std_dev(x: &[f64]) -> f64 {
    let m = mean(x);
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() - 1) as f64).sqrt()
}

/// How many standard deviations of its own noise a mean may stray from the truth. A Gaussian
/// mean lands beyond 5 sigma with probability 5.7e-7, so none of the few dozen channels
/// checked here trips it for any seed, while a 1 % scale error on g (0.098 m/s^2) sits
/// hundreds of these bounds away on a 60-s accelerometer mean.
const K_SIGMA: f64 = 5.0;

/// The bound on the mean of `n` samples of white noise of per-sample sigma `sigma`.
fn mean_bound(sigma: f64, n: usize) -> f64 {
    K_SIGMA * sigma / (n as f64).sqrt()
}

/// Per-sample sigma of the default accelerometer at the 250 Hz IMU rate, m/s^2
/// (6.37e-4 m/s^2/sqrt(Hz) x sqrt(250 Hz) = 0.0101).
fn accel_sigma() -> f64 {
    SensorsConfig::default()
        .imu
        .accel
        .noise_density_mps2_per_rthz
        / DT.sqrt()
}

/// Per-sample sigma of the default gyro at 250 Hz, rad/s (8.727e-5 x sqrt(250) = 1.38e-3).
fn gyro_sigma() -> f64 {
    SensorsConfig::default()
        .imu
        .gyro
        .noise_density_radps_per_rthz
        / DT.sqrt()
}

/// Per-sample sigma of the default magnetometer at its 100 Hz, gauss (4e-4 x 10 = 4e-3).
fn mag_sigma() -> f64 {
    let m = SensorsConfig::default().mag;
    m.noise_density_gauss_per_rthz * m.rate_hz.sqrt()
}

/// Overlapping Allan deviation of rate samples `y` at `tau = m tau0`, from the integrated
/// signal ("phase") `x_k = tau0 sum_{i<k} y_i`:
/// `avar = sum_k (x_{k+2m} - 2 x_{k+m} + x_k)^2 / (2 tau^2 (N - 2m))`, N phase points
/// (W. J. Riley, NIST Special Publication 1065, *Handbook of Frequency Stability Analysis*,
/// 2008, overlapping Allan variance; IEEE Std 952-1997 Annex C for inertial sensors).
fn allan_deviation(y: &[f64], tau0: f64, m: usize) -> f64 {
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
fn allan_slope(y: &[f64], tau0: f64, ms: &[usize]) -> f64 {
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
fn check_white_channel(name: &str, y: &[f64], rate_hz: f64, sigma: f64, slope_ms: &[usize]) {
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

fn axis(readings: &[SensorReadings], f: impl Fn(&SensorReadings) -> Option<f64>) -> Vec<f64> {
    readings.iter().filter_map(f).collect()
}

/// Metres north, east, up of a GPS fix from home.
fn gps_offset_m(lat_deg: f64, lon_deg: f64, alt_m: f64) -> Vec3 {
    let lat = HOME_LAT_DEG.to_radians();
    let w = (1.0 - E2 * lat.sin().powi(2)).sqrt();
    let m = A * (1.0 - E2) / (w * w * w) + HOME_ALT_M;
    let n = A / w + HOME_ALT_M;
    Vec3::new(
        (lat_deg - HOME_LAT_DEG).to_radians() * m,
        (lon_deg - HOME_LON_DEG).to_radians() * n * lat.cos(),
        alt_m - HOME_ALT_M,
    )
}

/// The IMU of Gazebo-classic's plane.sdf before its PR #1065 (ADIS16448 class): a real
/// turn-on bias and bias random walk.
fn adis16448_config() -> SensorsConfig {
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
fn with_pitot() -> SensorsConfig {
    SensorsConfig {
        airspeed: Some(AirspeedConfig::default()),
        ..SensorsConfig::default()
    }
}

/// A GPS without any noise, to see its timing and geometry exactly.
fn noiseless_gps() -> GpsConfig {
    GpsConfig {
        horizontal_noise_sigma_m: 0.0,
        vertical_noise_sigma_m: 0.0,
        horizontal_drift_sigma_m: 0.0,
        vertical_drift_sigma_m: 0.0,
        velocity_horizontal_noise_sigma_mps: 0.0,
        velocity_vertical_noise_sigma_mps: 0.0,
        ..GpsConfig::default()
    }
}

// ---------------------------------------------------------------------------------------------
// World Magnetic Model

#[test]
fn wmm_crate_reproduces_the_wmm2025_test_values() {
    // WMM2025 Technical Report test values (WMM2025_TEST_VALUES.txt): decimal year, height km,
    // lat, lon, X, Y, Z nT. Longitude 240 is given as such: the wrapper wraps it to -120.
    // Dates: 2025.0 = 2025-01-01; 2027.5 evaluated on 2027-07-02 (= 2027.4986, the crate's
    // resolution is a day).
    // Tolerance 0.3 nT: half the printed 0.1 nT, plus 0.0014 yr x at most 95.5 nT/yr of secular
    // variation = 0.13 nT for the day rounding, plus the crate's f32 synthesis (its own test
    // against this file allows 0.2-0.3 nT).
    #[rustfmt::skip]
    let rows: [(f64, f64, f64, f64, f64, f64, f64); 12] = [
        (2025.0,   0.0,  80.0,   0.0,  6521.6,   145.9,  54791.5),
        (2025.0,   0.0,   0.0, 120.0, 39677.8,  -109.6, -10580.2),
        (2025.0,   0.0, -80.0, 240.0,  6117.5, 15751.9, -52022.5),
        (2025.0, 100.0,  80.0,   0.0,  6216.0,    92.4,  52598.8),
        (2025.0, 100.0,   0.0, 120.0, 37688.6,   -96.2, -10152.1),
        (2025.0, 100.0, -80.0, 240.0,  5907.6, 14780.3, -49540.7),
        (2027.5,   0.0,  80.0,   0.0,  6500.8,   294.5,  54869.4),
        (2027.5,   0.0,   0.0, 120.0, 39701.6,  -167.4, -10381.8),
        (2027.5,   0.0, -80.0, 240.0,  6200.7, 15730.3, -51783.7),
        (2027.5, 100.0,  80.0,   0.0,  6196.7,   233.8,  52670.5),
        (2027.5, 100.0,   0.0, 120.0, 37711.5,  -148.7,  -9969.8),
        (2027.5, 100.0, -80.0, 240.0,  5984.0, 14760.1, -49317.7),
    ];
    for (year, h_km, lat, lon, x, y, z) in rows {
        let date = if year == 2025.0 {
            parse_date("2025-01-01")
        } else {
            parse_date("2027-07-02")
        }
        .unwrap();
        let b = wmm_field_ned_gauss(&Geodetic::from_degrees(lat, lon, h_km * 1000.0), date)
            .unwrap()
            * 1e5;
        let reference = Vec3::new(x, y, z);
        let err = (b - reference).abs().max();
        assert!(
            err < 0.3,
            "{year} {h_km} km {lat} {lon}: {b:?} nT vs {reference:?} (err {err:.3} nT)"
        );
    }
}

#[test]
fn wmm_at_px4_home_matches_an_independent_wmm2025_implementation() {
    // pygeomag 1.1.0, WMM_2025.COF, 47.397742 N 8.545594 E, 0.488 km, 2026-06-01 = 2026.41370:
    // X 21524.477, Y 1353.569, Z 43309.667 nT (F 48382.46 nT, I 63.528 deg, D 3.598 deg).
    // Tolerance 0.5 nT: both are double/single-precision syntheses of the same coefficients.
    let date = parse_date("2026-06-01").unwrap();
    let b = wmm_field_ned_gauss(&home(), date).unwrap() * 1e5;
    let reference = Vec3::new(21524.477, 1353.569, 43309.667);
    assert!(
        (b - reference).abs().max() < 0.5,
        "{b:?} nT vs {reference:?}"
    );
}

// ---------------------------------------------------------------------------------------------
// At rest at PX4's home for 60 s

#[test]
fn at_rest_accelerometer_reads_minus_local_gravity() {
    // Default IMU: no bias, white noise only, so the 15 000-sample mean of each axis is within
    // 5 sigma / sqrt(15 000) = 4.1e-4 m/s^2 of the specific force handed in.
    let r = run(&SensorsConfig::default(), 1, 60.0, level_at_rest);
    let m = Vec3::new(
        mean(&axis(&r, |s| Some(s.imu.value.accel_b_mps2.x))),
        mean(&axis(&r, |s| Some(s.imu.value.accel_b_mps2.y))),
        mean(&axis(&r, |s| Some(s.imu.value.accel_b_mps2.z))),
    );
    let expected = Vec3::new(0.0, 0.0, -g_local());
    let bound = mean_bound(accel_sigma(), r.len());
    eprintln!("accel mean {m:?}, expected {expected:?}, bound {bound:.2e}");
    assert!(
        (m - expected).abs().max() < bound,
        "accel mean {m:?} vs {expected:?}: beyond {bound:.2e} m/s^2"
    );
}

/// Gyro mean at rest against the bias spec: |mean - b0| within 4 sigma of the white-noise mean
/// and of the time-averaged random walk (variance K^2 T / 3 for a walk started at zero), and
/// |b0| within 4 turn-on sigmas.
fn check_gyro_mean_at_rest(cfg: &SensorsConfig) {
    let seconds = 60.0;
    let sensors = Sensors::new(cfg, 2, DT).unwrap();
    let (_, b0) = sensors.imu().turn_on_biases();
    let r = run(cfg, 2, seconds, level_at_rest);
    let g = &cfg.imu.gyro;
    let n = r.len() as f64;
    let sigma_white = g.noise_density_radps_per_rthz * (1.0 / DT).sqrt();
    let sigma_mean = (sigma_white.powi(2) / n
        + g.bias_random_walk_radps2_per_rthz.powi(2) * seconds / 3.0)
        .sqrt();
    for i in 0..3 {
        let m = mean(&axis(&r, |s| Some(s.imu.value.gyro_b_radps[i])));
        eprintln!(
            "gyro[{i}] mean {m:.3e} rad/s, turn-on bias {:.3e}, allowed +-{:.3e}",
            b0[i],
            4.0 * sigma_mean
        );
        assert!((m - b0[i]).abs() < 4.0 * sigma_mean);
        assert!(b0[i].abs() <= 4.0 * g.turn_on_bias_sigma_radps);
    }
}

#[test]
fn at_rest_gyro_mean_is_within_its_bias_spec() {
    check_gyro_mean_at_rest(&SensorsConfig::default());
}

#[test]
fn at_rest_gyro_mean_is_within_its_bias_spec_for_a_biased_imu() {
    check_gyro_mean_at_rest(&adis16448_config());
}

#[test]
fn gyro_turn_on_bias_spreads_as_configured() {
    // 200 runs of 0.4 s with the ADIS16448 gyro: the spread over seeds of the mean rate is the
    // turn-on sigma 0.0087 rad/s (white noise adds 0.0054/sqrt(100) = 5e-4 in quadrature,
    // +0.2 %). 600 axis samples: the sd estimate is good to 1/sqrt(1200) = 2.9 %; 10 % allowed.
    let cfg = adis16448_config();
    let mut means = Vec::new();
    for seed in 0..200 {
        let r = run(&cfg, seed, 0.4, level_at_rest);
        for i in 0..3 {
            means.push(mean(&axis(&r, |s| Some(s.imu.value.gyro_b_radps[i]))));
        }
    }
    let spread = (means.iter().map(|m| m * m).sum::<f64>() / means.len() as f64).sqrt();
    eprintln!("turn-on spread {spread:.5} rad/s (configured 0.0087)");
    assert!((spread / 0.0087 - 1.0).abs() < 0.1);
}

#[test]
fn at_rest_barometer_reads_isa_at_488_m() {
    // US-1976 eq. 33a at 488 m geometric (H = r0 z / (r0 + z) = 487.96 m geopotential):
    // T = 284.978 K, p = 95 598.7 Pa. The same formula gives 95 461.3 Pa at 500 m, the standard's
    // Table I value 95 461 Pa. The model's US-1976 gives this closed form to 3e-11 Pa (same
    // equations and constants), so the bounds are the noise alone: 5 sigma of the mean of
    // 3000 samples (50 Hz for 60 s) of the configured 1 Pa and 0.01 K per sample.
    let r0 = 6_356_766.0;
    let h = r0 * HOME_ALT_M / (r0 + HOME_ALT_M);
    let t_isa = 288.15 - 0.0065 * h;
    let gmr = 9.80665 * 28.9644 / 8314.32;
    let p_isa_hpa = 1013.25 * (t_isa / 288.15).powf(gmr / 0.0065);
    let cfg = SensorsConfig::default();
    let r = run(&cfg, 3, 60.0, level_at_rest);
    let p = axis(&r, |s| s.baro.updated.then_some(s.baro.value.pressure_hpa));
    let t = axis(&r, |s| {
        s.baro.updated.then_some(s.baro.value.temperature_degc)
    });
    let alt = axis(&r, |s| {
        s.baro.updated.then_some(s.baro.value.pressure_alt_m)
    });
    assert_eq!(p.len(), 3000);
    let p_bound_pa = mean_bound(cfg.baro.noise_sigma_pa, p.len());
    let t_bound_k = mean_bound(cfg.baro.temperature_noise_sigma_k, t.len());
    // dh = dp / (rho g): the pressure bound as a height (the inversion itself is exact to
    // 1e-11 m here)
    let rho = air_at_home().density_kgpm3;
    let alt_bound_m = p_bound_pa / (rho * 9.80665);
    eprintln!(
        "baro {:.5} hPa (ISA {p_isa_hpa:.5}, bound {p_bound_pa:.3} Pa), {:.5} degC (ISA {:.5}, \
         bound {t_bound_k:.1e} K), pressure alt {:.4} m (bound {alt_bound_m:.4} m)",
        mean(&p),
        mean(&t),
        t_isa - 273.15,
        mean(&alt)
    );
    assert!(
        (mean(&p) - p_isa_hpa).abs() * 100.0 < p_bound_pa,
        "pressure {} hPa vs ISA {p_isa_hpa} hPa: beyond {p_bound_pa:.3} Pa",
        mean(&p)
    );
    assert!(
        (mean(&t) - (t_isa - 273.15)).abs() < t_bound_k,
        "temperature {} degC vs ISA {} degC: beyond {t_bound_k:.1e} K",
        mean(&t),
        t_isa - 273.15
    );
    assert!(
        (mean(&alt) - HOME_ALT_M).abs() < alt_bound_m,
        "pressure altitude {} m vs {HOME_ALT_M} m: beyond {alt_bound_m:.4} m",
        mean(&alt)
    );
}

#[test]
fn pressure_altitude_inverts_the_us1976_atmosphere() {
    // The pressure altitude of the standard day's pressure at z is z: to 0.1 m, far below the
    // barometer noise (1 Pa = 0.08 m near the ground, 0.6 m at 30 km).
    for z in [0.0, 488.0, 5_000.0, 11_000.0, 15_000.0, 25_000.0, 40_000.0] {
        let p = us1976(z, 0.0).pressure_pa;
        let h = pressure_altitude_m(p);
        assert!((h - z).abs() < 0.1, "{z} m: p = {p} Pa -> {h} m");
    }
}

#[test]
fn at_rest_magnetometer_reads_wmm2025_at_home() {
    // Level, heading north: body axes = NED, so the reading is (X, Y, Z) of WMM2025 at home
    // on 2026-06-01 (pygeomag, see above). The mean of 6000 samples (100 Hz, 60 s) carries the
    // white noise, 4e-3 gauss per sample / sqrt(6000) = 5.2e-5, and the time-averaged bias
    // random walk started at zero, 6.4e-6 gauss/s/sqrt(Hz) x sqrt(60 s / 3) = 2.9e-5 (the
    // 600 s correlation time barely matters over 60 s): 5 sigma of their sum in quadrature,
    // plus the 3e-6 gauss (0.3 nT) by which this crate and pygeomag may differ
    // (wmm_at_px4_home_matches_an_independent_wmm2025_implementation).
    let cfg = SensorsConfig::default();
    let seconds = 60.0;
    let r = run(&cfg, 4, seconds, level_at_rest);
    let reference = Vec3::new(0.21524477, 0.01353569, 0.43309667);
    let m = Vec3::from_fn(|i, _| {
        mean(&axis(&r, |s| {
            s.mag.updated.then_some(s.mag.value.field_b_gauss[i])
        }))
    });
    let n = r.iter().filter(|s| s.mag.updated).count();
    assert_eq!(n, 6000);
    let sigma_mean = ((mag_sigma() * mag_sigma()) / n as f64
        + cfg.mag.bias_random_walk_gauss_per_s_per_rthz.powi(2) * seconds / 3.0)
        .sqrt();
    let bound = K_SIGMA * sigma_mean + 3e-6;
    eprintln!("mag mean {m:?} gauss, WMM2025 {reference:?}, bound {bound:.2e}");
    assert!(
        (m - reference).abs().max() < bound,
        "mag mean {m:?} vs WMM2025 {reference:?}: beyond {bound:.2e} gauss"
    );
}

#[test]
fn at_rest_gps_mean_is_within_1_m_of_home() {
    // Tolerance 1 m. Drift sigma 0.3 m h / 0.4 m v with tau = 60 s: the 60-s mean keeps most
    // of it (sd about 0.26 m / 0.35 m per axis), so 1 m is about 3 sigma.
    let cfg = SensorsConfig::default();
    let r = run(&cfg, 5, 60.0, level_at_rest);
    let fixes: Vec<Vec3> = r
        .iter()
        .filter(|s| s.gps.updated)
        .map(|s| {
            gps_offset_m(
                s.gps.value.lat_deg,
                s.gps.value.lon_deg,
                s.gps.value.alt_msl_m,
            )
        })
        .collect();
    let m = fixes.iter().sum::<Vec3>() / fixes.len() as f64;
    eprintln!("{} fixes, mean offset from home {m:?} m", fixes.len());
    assert!(m.norm() < 1.0);
    let last = r.last().unwrap().gps.value;
    let eph = 0.1f64.hypot(0.3);
    let epv = 0.2f64.hypot(0.4);
    eprintln!("eph {} m, epv {} m", last.eph_m, last.epv_m);
    assert!((last.eph_m - eph).abs() < 1e-12 && (last.epv_m - epv).abs() < 1e-12);
    assert!(
        last.eph_m < 3.0 && last.epv_m < 5.0,
        "PX4 EKF2 gates: eph < 3 m, epv < 5 m"
    );
    assert_eq!(last.fix_type, 3);
    assert!(last.satellites >= 6);
}

#[test]
fn gps_position_error_spread_matches_the_reported_eph_epv() {
    // The first fix of 400 runs: drift (stationary from the start) plus white noise, so each
    // axis error is N(0, eph^2) horizontally and N(0, epv^2) vertically. 800 horizontal
    // samples: sd good to 2.5 %; 400 vertical: 3.5 %; 10 % allowed.
    let cfg = SensorsConfig::default();
    let (mut h, mut v) = (Vec::new(), Vec::new());
    let mut reported = (0.0, 0.0);
    for seed in 0..400 {
        let r = run(&cfg, seed, 0.2, level_at_rest);
        let fix = r.iter().find(|s| s.gps.updated).unwrap().gps.value;
        let e = gps_offset_m(fix.lat_deg, fix.lon_deg, fix.alt_msl_m);
        h.extend([e.x, e.y]);
        v.push(e.z);
        reported = (fix.eph_m, fix.epv_m);
    }
    let rms = |x: &[f64]| (x.iter().map(|e| e * e).sum::<f64>() / x.len() as f64).sqrt();
    eprintln!(
        "gps error rms h {:.3} m (eph {:.3}), v {:.3} m (epv {:.3})",
        rms(&h),
        reported.0,
        rms(&v),
        reported.1
    );
    assert!((rms(&h) / reported.0 - 1.0).abs() < 0.1);
    assert!((rms(&v) / reported.1 - 1.0).abs() < 0.1);
}

// ---------------------------------------------------------------------------------------------
// Noise statistics

#[test]
fn accelerometer_noise_std_and_allan_deviation_match_the_density() {
    let cfg = SensorsConfig::default();
    let r = run(&cfg, 6, 60.0, level_at_rest);
    let sigma = cfg.imu.accel.noise_density_mps2_per_rthz * (1.0 / DT).sqrt();
    for i in 0..3 {
        let y = axis(&r, |s| Some(s.imu.value.accel_b_mps2[i]));
        check_white_channel(
            &format!("accel[{i}]"),
            &y,
            1.0 / DT,
            sigma,
            &[1, 2, 4, 8, 16, 32, 64],
        );
    }
}

#[test]
fn gyro_noise_std_and_allan_deviation_match_the_density() {
    let cfg = SensorsConfig::default();
    let r = run(&cfg, 7, 60.0, level_at_rest);
    let sigma = cfg.imu.gyro.noise_density_radps_per_rthz * (1.0 / DT).sqrt();
    for i in 0..3 {
        let y = axis(&r, |s| Some(s.imu.value.gyro_b_radps[i]));
        check_white_channel(
            &format!("gyro[{i}]"),
            &y,
            1.0 / DT,
            sigma,
            &[1, 2, 4, 8, 16, 32, 64],
        );
    }
}

#[test]
fn barometer_noise_std_and_allan_deviation_match_the_configuration() {
    // 300 s at 50 Hz = 15 000 samples, as for the IMU channels.
    let cfg = SensorsConfig::default();
    let r = run(&cfg, 8, 300.0, level_at_rest);
    let y = axis(&r, |s| {
        s.baro.updated.then_some(s.baro.value.pressure_hpa * 100.0)
    });
    assert_eq!(y.len(), 15_000);
    check_white_channel(
        "baro",
        &y,
        cfg.baro.rate_hz,
        cfg.baro.noise_sigma_pa,
        &[1, 2, 4, 8, 16, 32, 64],
    );
}

#[test]
fn no_channel_repeats_a_value_100_times_in_a_row() {
    // PX4 marks a sensor stale after 100 identical samples (its DataValidator). Accelerometer
    // and gyro quantised to PX4's LSBs (g/2048, 2000/32768 deg/s); the others as the f32 of
    // HIL_SENSOR, counted over their own updates.
    let cfg = with_pitot();
    let r = run(&cfg, 9, 60.0, level_at_rest);
    let longest_run = |x: Vec<f64>| {
        let (mut best, mut cur) = (1, 1);
        for w in x.windows(2) {
            cur = if w[0] == w[1] { cur + 1 } else { 1 };
            best = best.max(cur);
        }
        best
    };
    let q = |v: f64, lsb: f64| (v / lsb).round();
    let f32v = |v: f64| v as f32 as f64;
    let mut channels: Vec<(String, Vec<f64>)> = Vec::new();
    for i in 0..3 {
        channels.push((
            format!("accel[{i}]"),
            axis(&r, |s| Some(q(s.imu.value.accel_b_mps2[i], ACCEL_LSB_MPS2))),
        ));
        channels.push((
            format!("gyro[{i}]"),
            axis(&r, |s| Some(q(s.imu.value.gyro_b_radps[i], GYRO_LSB_RADPS))),
        ));
        channels.push((
            format!("mag[{i}]"),
            axis(&r, |s| {
                s.mag.updated.then_some(f32v(s.mag.value.field_b_gauss[i]))
            }),
        ));
    }
    channels.push((
        "pressure".into(),
        axis(&r, |s| {
            s.baro.updated.then_some(f32v(s.baro.value.pressure_hpa))
        }),
    ));
    channels.push((
        "temperature".into(),
        axis(&r, |s| {
            s.baro
                .updated
                .then_some(f32v(s.baro.value.temperature_degc))
        }),
    ));
    channels.push((
        "pressure_alt".into(),
        axis(&r, |s| {
            s.baro.updated.then_some(f32v(s.baro.value.pressure_alt_m))
        }),
    ));
    channels.push((
        "diff_pressure".into(),
        axis(&r, |s| {
            s.airspeed
                .filter(|a| a.updated)
                .map(|a| f32v(a.value.diff_pressure_hpa))
        }),
    ));
    for (name, x) in channels {
        let n = x.len();
        let longest = longest_run(x);
        eprintln!("{name}: {n} samples, longest run of one value {longest}");
        assert!(n > 100 && longest < 100, "{name}");
    }
}

// ---------------------------------------------------------------------------------------------
// Geometry and kinematics

#[test]
fn yawing_90_degrees_rotates_the_magnetometer_x_y() {
    // Nose east: body x is east (reads Y), body y is south (reads -X), z unchanged.
    // 2 s at 100 Hz per heading: mean good to 0.004/sqrt(200) = 3e-4 gauss; 2e-3 allowed.
    let cfg = SensorsConfig::default();
    let mean_field = |psi_deg: f64| {
        let q = quat_from_euler(0.0, 0.0, psi_deg.to_radians());
        let r = run(&cfg, 10, 2.0, |t| at_rest(t, q));
        Vec3::from_fn(|i, _| {
            mean(&axis(&r, |s| {
                s.mag.updated.then_some(s.mag.value.field_b_gauss[i])
            }))
        })
    };
    let north = mean_field(0.0);
    let east = mean_field(90.0);
    eprintln!("heading 0: {north:?}, heading 90: {east:?}");
    let expected = Vec3::new(north.y, -north.x, north.z);
    assert!((east - expected).abs().max() < 2e-3);
    assert!(north.x > 0.2, "the field points north at Zurich");
}

#[test]
fn hard_and_soft_iron_distort_the_field() {
    // m = S B + h: 5 s at 100 Hz, mean good to 0.004/sqrt(500) = 2e-4 gauss; 1e-3 allowed.
    let mut cfg = SensorsConfig::default();
    cfg.mag.hard_iron_gauss = [0.05, -0.02, 0.01];
    cfg.mag.soft_iron = [[1.1, 0.05, 0.0], [0.0, 0.9, 0.0], [0.0, 0.0, 1.0]];
    let b = Vec3::new(0.21524477, 0.01353569, 0.43309667);
    let expected = Vec3::new(1.1 * b.x + 0.05 * b.y + 0.05, 0.9 * b.y - 0.02, b.z + 0.01);
    let r = run(&cfg, 11, 5.0, level_at_rest);
    let m = Vec3::from_fn(|i, _| {
        mean(&axis(&r, |s| {
            s.mag.updated.then_some(s.mag.value.field_b_gauss[i])
        }))
    });
    assert!((m - expected).abs().max() < 1e-3, "{m:?} vs {expected:?}");
}

/// A steady level turn flown by the whole plant: the Ultra Stick (`plane`) trimmed at 17 m/s
/// for a turn rate of g tan(30 deg) / V on the flat Earth, put in the World, stepped 2 s.
/// Nothing here builds a specific force: the truth comes from the state the World integrates,
/// by kinematics only. With NED inertial (flat, non-rotating Earth), the accelerometer must
/// read f_b = C_bn (dv_ned/dt - g_ned) and the gyro the body rate of the attitude's motion,
/// both from central differences of the logged states (error ~ (w dt)^2 / 6 = 3e-7
/// relative). The acceleration of the turn, w V = g tan(30 deg), makes |f| = g / cos(30 deg),
/// "1.155 g". Bounds: 5 sigma of the 2-s mean of the configured white noise (500 samples).
#[test]
fn a_coordinated_turn_flown_by_the_world_shows_in_the_imu() {
    let (v, phi) = (17.0, 30f64.to_radians());
    let mut world = world_over("plane", 1000.0, 0.0).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        world.vehicle().sensors.imu.position_b_m,
        [0.0; 3],
        "IMU at the CG"
    );
    let earth = world.environment().earth.clone();
    let g = earth.gravity_e(&world.state().position_e).norm();
    let turn_rate = g * phi.tan() / v;
    let t = trim(
        &world,
        &TrimRequest {
            airspeed_mps: Some(v),
            climb_rad: 0.0,
            turn_rate_rps: turn_rate,
            heading_rad: 0.0,
        },
    );
    assert!(
        t.converged,
        "the plane trims in the turn ({:e})",
        t.residual
    );
    world.set_initial_state(t.state);
    world.settle_effectors(&t.channels, true);

    // states k = 0..=N+1, readings at k = 1..=N
    let n = 500;
    let mut states = vec![(*world.aux(), *world.state())];
    let mut readings = Vec::new();
    for _ in 0..=n {
        world.step(&t.channels, true);
        states.push((*world.aux(), *world.state()));
        readings.push(world.sensors().imu.value);
    }
    assert!(world.stop().is_none());
    let dt = world.dt_s();
    let (mut accel_err, mut gyro_err, mut f_norm) = (Vec3::zeros(), Vec3::zeros(), 0.0);
    for k in 1..=n {
        let (a, x) = &states[k];
        let (a_prev, a_next) = (&states[k - 1].0, &states[k + 1].0);
        let accel_ned = (a_next.velocity_ned_mps - a_prev.velocity_ned_mps) / (2.0 * dt);
        let f_b = a
            .attitude_ned
            .inverse_transform_vector(&(accel_ned - earth.gravity_e(&x.position_e)));
        // q' = 1/2 q (x) [0, w]: w = 2 q^-1 q', q' by central difference
        let (q, q_prev, q_next) = (
            *a.attitude_ned.quaternion(),
            *a_prev.attitude_ned.quaternion(),
            *a_next.attitude_ned.quaternion(),
        );
        let w_b = (q.conjugate() * ((q_next - q_prev) / (2.0 * dt))).vector() * 2.0;
        let imu = &readings[k - 1];
        accel_err += imu.accel_b_mps2 - f_b;
        gyro_err += imu.gyro_b_radps - w_b;
        f_norm += f_b.norm();
    }
    let (accel_err, gyro_err, f_norm) =
        (accel_err / n as f64, gyro_err / n as f64, f_norm / n as f64);
    let (accel_bound, gyro_bound) = (mean_bound(accel_sigma(), n), mean_bound(gyro_sigma(), n));
    eprintln!(
        "turn at {:.3} rad/s: |f| {f_norm:.5} (g / cos 30 deg = {:.5}), accel - truth \
         {accel_err:?} (bound {accel_bound:.1e}), gyro - truth {gyro_err:?} (bound {gyro_bound:.1e})",
        turn_rate,
        g / phi.cos()
    );
    // the trim is steady to 1e-7 m/s^2, so the kinematics must be those of the asked turn
    assert!(
        (f_norm / (g / phi.cos()) - 1.0).abs() < 1e-5,
        "|f| = {f_norm} m/s^2, a 30-deg turn needs {}",
        g / phi.cos()
    );
    assert!(
        accel_err.abs().max() < accel_bound,
        "accelerometer mean off the kinematic specific force by {accel_err:?} m/s^2 \
         (bound {accel_bound:.1e})"
    );
    assert!(
        gyro_err.abs().max() < gyro_bound,
        "gyro mean off the attitude's body rate by {gyro_err:?} rad/s (bound {gyro_bound:.1e})"
    );
}

#[test]
fn imu_off_the_cg_reads_the_lever_arm_accelerations() {
    // Yaw rate W and yaw acceleration alpha about the CG, IMU at r = (x, y, z):
    // omega x (omega x r) = (-W^2 x, -W^2 y, 0), omega_dot x r = (-alpha y, alpha x, 0).
    // 2 s = 500 samples: 5 sigma of the mean, 2.3e-3 m/s^2 and 3.1e-4 rad/s.
    let (big_w, alpha) = (2.0, 3.0);
    let (x, y, z) = (0.3, -0.1, 0.05);
    let mut cfg = SensorsConfig::default();
    cfg.imu.position_b_m = [x, y, z];
    let state = |t: f64| TrueState {
        omega_b: Vec3::new(0.0, 0.0, big_w),
        omega_dot_b: Vec3::new(0.0, 0.0, alpha),
        ..level_at_rest(t)
    };
    let r = run(&cfg, 13, 2.0, state);
    let a = Vec3::from_fn(|i, _| mean(&axis(&r, |s| Some(s.imu.value.accel_b_mps2[i]))));
    let expected = Vec3::new(
        -big_w * big_w * x - alpha * y,
        -big_w * big_w * y + alpha * x,
        -g_local(),
    );
    let bound = mean_bound(accel_sigma(), r.len());
    eprintln!("lever arm: accel {a:?}, expected {expected:?}, bound {bound:.1e}");
    assert!((a - expected).abs().max() < bound, "{a:?} vs {expected:?}");
    let gz = mean(&axis(&r, |s| Some(s.imu.value.gyro_b_radps.z)));
    assert!(
        (gz - big_w).abs() < mean_bound(gyro_sigma(), r.len()),
        "the gyro reads the body rate anywhere on the body: {gz} rad/s"
    );
}

#[test]
fn gps_antenna_above_the_cg_reads_higher() {
    let cfg = SensorsConfig {
        gps: GpsConfig {
            position_b_m: [0.0, 0.0, -1.0],
            ..noiseless_gps()
        },
        ..SensorsConfig::default()
    };
    let r = run(&cfg, 14, 1.0, level_at_rest);
    let fix = r.iter().find(|s| s.gps.updated).unwrap().gps.value;
    assert!((fix.alt_msl_m - (HOME_ALT_M + 1.0)).abs() < 1e-9);
}

#[test]
fn diff_pressure_is_half_rho_v_squared_along_the_pitot_axis() {
    // Air velocity (25, 3, 2) m/s in body axes: a pitot along x sees 25 m/s only. 20 s at
    // 5 Hz = 100 samples of 1 Pa noise: mean good to 0.1 Pa; 0.5 Pa allowed. PX4's IAS,
    // sqrt(2 dp / 1.225), is then 25 sqrt(rho / 1.225).
    let mut cfg = with_pitot();
    let state = |t: f64| TrueState {
        air_velocity_b: Vec3::new(25.0, 3.0, 2.0),
        ..level_at_rest(t)
    };
    let rho = air_at_home().density_kgpm3;
    let r = run(&cfg, 15, 20.0, state);
    let dp = axis(&r, |s| {
        s.airspeed
            .filter(|a| a.updated)
            .map(|a| a.value.diff_pressure_hpa * 100.0)
    });
    assert_eq!(dp.len(), 100);
    let expected = 0.5 * rho * 25.0 * 25.0;
    eprintln!("dp {:.2} Pa, 1/2 rho V^2 = {expected:.2} Pa", mean(&dp));
    assert!((mean(&dp) - expected).abs() < 0.5);
    let ias = (2.0 * mean(&dp) / 1.225).sqrt();
    assert!((ias - 25.0 * (rho / 1.225).sqrt()).abs() < 0.02);

    // the same air seen by a pitot along body y: 3 m/s
    cfg.airspeed = Some(AirspeedConfig {
        axis_b: [0.0, 2.0, 0.0],
        ..AirspeedConfig::default()
    });
    let r = run(&cfg, 15, 20.0, state);
    let dp = axis(&r, |s| {
        s.airspeed
            .filter(|a| a.updated)
            .map(|a| a.value.diff_pressure_hpa * 100.0)
    });
    assert!((mean(&dp) - 0.5 * rho * 9.0).abs() < 0.5);
}

#[test]
fn no_pitot_no_diff_pressure() {
    let r = run(&SensorsConfig::default(), 16, 0.1, level_at_rest);
    assert!(r.iter().all(|s| s.airspeed.is_none()));
}

// ---------------------------------------------------------------------------------------------
// Rates, latency, fix loss

#[test]
fn sensors_update_at_their_rates() {
    // 10 s at 250 Hz: IMU 2500, mag 100 Hz -> 1000, baro 50 Hz -> 500, pitot 5 Hz -> 50,
    // GPS 10 Hz sampled at 0.0 .. 9.9 s and released 0.01 s later (PX4's SENS_GPS0_DELAY):
    // all 100 arrive before the last step (9.996 s).
    let cfg = with_pitot();
    let r = run(&cfg, 17, 10.0, level_at_rest);
    let count = |f: &dyn Fn(&SensorReadings) -> bool| r.iter().filter(|s| f(s)).count();
    assert_eq!(count(&|s| s.imu.updated), 2500);
    assert_eq!(count(&|s| s.mag.updated), 1000);
    assert_eq!(count(&|s| s.baro.updated), 500);
    assert_eq!(count(&|s| s.airspeed.unwrap().updated), 50);
    assert_eq!(count(&|s| s.gps.updated), 100);
    // HIL_SENSOR.fields_updated: everything at the first step, accel + gyro only at the next
    assert_eq!(r[0].hil_sensor_fields_updated(), 0x1FFF);
    assert_eq!(
        r[1].hil_sensor_fields_updated(),
        HIL_SENSOR_ACCEL | HIL_SENSOR_GYRO
    );
    assert_eq!(
        r[5].hil_sensor_fields_updated(),
        0x1FFF & !(1 << 10),
        "baro and mag, no pitot"
    );
}

#[test]
fn gps_reports_arrive_after_the_latency() {
    // Flying north at 10 m/s, noise-free GPS with a slow receiver's 0.12 s latency (Gazebo's
    // gps_delay_): each report is released 0.12 s after its sample (to the nearest step)
    // and carries the position of its sample time.
    let mut gps = noiseless_gps();
    gps.latency_s = 0.12;
    let cfg = SensorsConfig {
        gps,
        ..SensorsConfig::default()
    };
    let lat0 = HOME_LAT_DEG.to_radians();
    let w = (1.0 - E2 * lat0.sin().powi(2)).sqrt();
    let m_radius = A * (1.0 - E2) / (w * w * w) + HOME_ALT_M;
    let state = |t: f64| TrueState {
        position: Geodetic {
            lat_rad: lat0 + 10.0 * t / m_radius,
            ..home()
        },
        velocity_ned: Vec3::new(10.0, 0.0, 0.0),
        ..level_at_rest(t)
    };
    let r = run(&cfg, 18, 2.0, state);
    let reports: Vec<(f64, f64, f64)> = r
        .iter()
        .filter(|s| s.gps.updated)
        .map(|s| (s.time_s, s.gps.value.sample_time_s, s.gps.value.lat_deg))
        .collect();
    assert!(
        (reports[0].0 - 0.12).abs() < DT / 2.0,
        "first report at {}",
        reports[0].0
    );
    for (t_release, t_sample, lat_deg) in reports {
        assert!((t_release - t_sample - 0.12).abs() <= DT / 2.0 + 1e-9);
        let north = (lat_deg.to_radians() - lat0) * m_radius;
        assert!(
            (north - 10.0 * t_sample).abs() < 1e-6,
            "{north} m at sample time {t_sample}"
        );
    }
    let v = r.last().unwrap().gps.value;
    assert!((v.ground_speed_mps - 10.0).abs() < 1e-12 && v.course_deg.abs() < 1e-9);
}

#[test]
fn gps_loses_its_fix_inside_an_outage_window() {
    let mut cfg = SensorsConfig::default();
    // window edges between the 10 Hz sample times, so float rounding of the step times
    // cannot move a sample across an edge
    cfg.gps.outages = vec![GpsOutage {
        start_s: 1.95,
        end_s: 2.95,
    }];
    let r = run(&cfg, 19, 5.0, level_at_rest);
    let mut lost = 0;
    for s in r.iter().filter(|s| s.gps.updated) {
        let g = s.gps.value;
        if (1.95..2.95).contains(&g.sample_time_s) {
            lost += 1;
            assert_eq!(g.fix_type, 1, "GPS_FIX_TYPE_NO_FIX at {}", g.sample_time_s);
            assert!(g.satellites < 6 && g.eph_m > 3.0 && g.epv_m > 5.0);
        } else {
            assert_eq!(g.fix_type, 3, "3D fix at {}", g.sample_time_s);
            assert!(g.satellites >= 6 && g.eph_m < 3.0 && g.epv_m < 5.0);
        }
    }
    assert_eq!(lost, 10, "10 Hz for 1 s");
}

// ---------------------------------------------------------------------------------------------
// Determinism

fn stream(cfg: &SensorsConfig, seed: u64) -> Vec<String> {
    run(cfg, seed, 10.0, level_at_rest)
        .iter()
        .map(|s| format!("{s:?}"))
        .collect()
}

#[test]
fn same_seed_gives_an_identical_sensor_stream() {
    let mut cfg = adis16448_config();
    cfg.airspeed = Some(AirspeedConfig::default());
    assert_eq!(stream(&cfg, 42), stream(&cfg, 42));
}

#[test]
fn different_seed_gives_a_different_sensor_stream() {
    let cfg = SensorsConfig::default();
    let (a, b) = (
        run(&cfg, 42, 1.0, level_at_rest),
        run(&cfg, 43, 1.0, level_at_rest),
    );
    for (x, y) in a.iter().zip(&b) {
        assert_ne!(x.imu.value.accel_b_mps2, y.imu.value.accel_b_mps2);
        assert_ne!(x.imu.value.gyro_b_radps, y.imu.value.gyro_b_radps);
    }
    let baro =
        |r: &[SensorReadings]| axis(r, |s| s.baro.updated.then_some(s.baro.value.pressure_hpa));
    assert_ne!(baro(&a), baro(&b));
}

#[test]
fn another_gps_rate_or_a_pitot_does_not_shift_the_imu_noise() {
    // Each sensor has its own ChaCha stream: changing what the GPS or pitot draw leaves the
    // IMU, barometer and magnetometer numbers bit for bit the same.
    let a = SensorsConfig::default();
    let mut b = with_pitot();
    b.gps.rate_hz = 5.0;
    let (ra, rb) = (
        run(&a, 7, 5.0, level_at_rest),
        run(&b, 7, 5.0, level_at_rest),
    );
    for (x, y) in ra.iter().zip(&rb) {
        assert_eq!(x.imu, y.imu);
        assert_eq!(x.baro, y.baro);
        assert_eq!(x.mag, y.mag);
    }
}

// ---------------------------------------------------------------------------------------------
// Configuration

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    sensors: SensorsConfig,
}

#[test]
fn toml_sections_override_defaults_and_the_rest_stays_default() {
    let f: File = toml::from_str(
        "[sensors.gps]\nrate_hz = 5.0\noutages = [{ start_s = 1.0, end_s = 2.0 }]\n\
         [sensors.imu.gyro]\nbias_correlation_time_s = inf\n\
         [sensors.airspeed]\n",
    )
    .unwrap();
    let s = f.sensors;
    assert_eq!(s.gps.rate_hz, 5.0);
    assert_eq!(
        s.gps.outages,
        vec![GpsOutage {
            start_s: 1.0,
            end_s: 2.0
        }]
    );
    assert_eq!(s.gps.latency_s, 0.01);
    assert!(s.imu.gyro.bias_correlation_time_s.is_infinite());
    assert_eq!(s.imu.accel, AccelConfig::default());
    assert_eq!(
        s.airspeed,
        Some(AirspeedConfig::default()),
        "an empty table means a default pitot"
    );
    assert_eq!(s.mag.wmm_date, "2026-06-01");
    Sensors::new(&s, 0, DT).unwrap();
}

#[test]
fn unknown_sensor_keys_are_rejected() {
    let e = toml::from_str::<File>("[sensors.imu.accel]\nnoise_density = 0.1\n")
        .err()
        .unwrap();
    assert!(e.to_string().contains("noise_density"), "{e}");
    let e = toml::from_str::<File>("[sensors.sonar]\n").err().unwrap();
    assert!(e.to_string().contains("sonar"), "{e}");
}

/// PX4's check, not the model's: the IMU quieter than PX4's quantisation is refused by the
/// check the PX4 link runs, and the sensor models themselves accept it (a headless run flies
/// it).
#[test]
fn an_imu_quieter_than_px4_quantisation_fails_the_px4_check_only() {
    // g/2048 = 4.79e-3 m/s^2 at 250 Hz needs a density of at least 3.03e-4 m/s^2/sqrt(Hz).
    let mut cfg = SensorsConfig::default();
    cfg.imu.accel.noise_density_mps2_per_rthz = 2.9e-4;
    let e = cfg.check_px4_quantisation(DT).err().unwrap();
    assert_eq!(e.key_path, "sensors.imu.accel.noise_density_mps2_per_rthz");
    assert!(Sensors::new(&cfg, 0, DT).is_ok());
    cfg.imu.accel.noise_density_mps2_per_rthz = 3.1e-4;
    assert!(cfg.check_px4_quantisation(DT).is_ok());
    // 2000/32768 deg/s = 1.065e-3 rad/s needs 6.74e-5 rad/s/sqrt(Hz)
    cfg.imu.gyro.noise_density_radps_per_rthz = 6.5e-5;
    let e = cfg.check_px4_quantisation(DT).err().unwrap();
    assert_eq!(e.key_path, "sensors.imu.gyro.noise_density_radps_per_rthz");
    assert!(Sensors::new(&cfg, 0, DT).is_ok());
    // the default IMU at 120 Hz is below the LSB for PX4, and a model like any other
    let defaults = SensorsConfig::default();
    assert!(defaults.check_px4_quantisation(1.0 / 120.0).is_err());
    assert!(Sensors::new(&defaults, 0, 1.0 / 120.0).is_ok());
}

/// The sensors read the world and never act on it: with them off the states and the
/// auxiliary outputs are bit-identical to a run with them on; and their readings do not
/// depend on whether anything else read the auxiliary outputs between steps (which are
/// evaluated when first read).
#[test]
fn sensors_off_change_nothing_else_and_readings_do_not_depend_on_other_readers() {
    let mut with = world_over("cessna172", 1000.0, 0.0).expect("builds");
    let t = trim(
        &with,
        &TrimRequest {
            airspeed_mps: Some(55.0),
            climb_rad: 0.0,
            turn_rate_rps: 0.0,
            heading_rad: 0.0,
        },
    );
    with.set_initial_state(t.state);
    with.settle_effectors(&t.channels, true);
    let mut without = with.clone();
    without.set_sensors_enabled(false);
    let mut reader = with.clone();
    for i in 0..1000 {
        with.step(&t.channels, true);
        without.step(&t.channels, true);
        let _ = reader.aux().specific_force_b;
        reader.step(&t.channels, true);
        assert_eq!(with.state(), without.state(), "step {i}");
        assert_eq!(with.sensors(), reader.sensors(), "step {i}");
        if i % 97 == 0 {
            assert_eq!(
                format!("{:?}", with.aux()),
                format!("{:?}", without.aux()),
                "step {i}"
            );
        }
    }
    assert!(with.sensors().gps.value.fix_type > 0, "the sensors ran");
    assert_eq!(without.sensors().time_s, 0.0, "no step sampled them");
}

#[test]
fn a_wmm_date_outside_the_bundled_models_or_malformed_is_rejected() {
    for bad in [
        "2031-01-01",
        "2019-12-31",
        "2026-13-01",
        "June 2026",
        "2026-02-30",
    ] {
        let mut cfg = SensorsConfig::default();
        cfg.mag.wmm_date = bad.into();
        let e = Sensors::new(&cfg, 0, DT)
            .err()
            .unwrap_or_else(|| panic!("{bad} accepted"));
        assert_eq!(e.key_path, "sensors.mag.wmm_date", "{bad}");
    }
    let mut cfg = SensorsConfig::default();
    cfg.mag.wmm_date = "2024-03-15".into();
    assert!(
        Sensors::new(&cfg, 0, DT).is_ok(),
        "WMM2020 dates are bundled too"
    );
}

#[test]
fn bad_numbers_are_rejected_with_their_key() {
    type Breakage = (&'static str, fn(&mut SensorsConfig));
    let cases: [Breakage; 5] = [
        ("sensors.baro.rate_hz", |c| c.baro.rate_hz = 0.0),
        ("sensors.gps.outages[0].end_s", |c| {
            c.gps.outages = vec![GpsOutage {
                start_s: 5.0,
                end_s: 4.0,
            }]
        }),
        ("sensors.imu.gyro.bias_correlation_time_s", |c| {
            c.imu.gyro.bias_correlation_time_s = -1.0
        }),
        ("sensors.mag.soft_iron[1][2]", |c| {
            c.mag.soft_iron[1][2] = f64::NAN
        }),
        ("sensors.airspeed.axis_b", |c| {
            c.airspeed = Some(AirspeedConfig {
                axis_b: [0.0; 3],
                ..AirspeedConfig::default()
            })
        }),
    ];
    for (key, break_it) in cases {
        let mut cfg = SensorsConfig::default();
        break_it(&mut cfg);
        assert_eq!(
            Sensors::new(&cfg, 0, DT)
                .err()
                .map(|e| e.key_path)
                .as_deref(),
            Some(key)
        );
    }
}

#[test]
fn nan_input_gives_nan_readings_and_keeps_the_last_magnetic_field() {
    let mut sensors = Sensors::new(&SensorsConfig::default(), 0, DT).unwrap();
    for k in 0..10 {
        sensors.step(&level_at_rest(k as f64 * DT));
    }
    let mut nan_state = level_at_rest(10.0 * DT);
    nan_state.specific_force_b = Vec3::new(f64::NAN, 0.0, 0.0);
    nan_state.position.lat_rad = f64::NAN;
    nan_state.air.pressure_pa = f64::NAN;
    let mut last = None;
    for k in 10..40 {
        nan_state.time_s = k as f64 * DT;
        last = Some(sensors.step(&nan_state));
        let r = last.unwrap();
        assert!(r.imu.value.accel_b_mps2.x.is_nan());
        assert!(r.imu.value.accel_b_mps2.z.is_finite());
        if r.mag.updated {
            assert!(
                r.mag.value.field_b_gauss.x > 0.2,
                "last good WMM field kept"
            );
        }
    }
    let r = last.unwrap();
    assert!(r.baro.value.pressure_hpa.is_nan() && r.baro.value.pressure_alt_m.is_nan());
}
