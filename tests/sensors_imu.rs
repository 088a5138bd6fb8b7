//! The IMU model: what the accelerometer and the gyro report for a synthetic true state
//! (and, for the coordinated turn, for the state the World flies): at rest, their turn-on
//! bias, their noise, off the CG, and PX4's quantisation check. Means are held to a few
//! sigma of their own configured noise (`mean_bound`, tests/common/sensor_fixtures.rs).
//!
//! References: PX4's default home (47.397742 N, 8.545594 E, 488 m, PX4-SITL_gazebo-classic
//! `gazebo_gps_plugin.h` / `gazebo_barometer_plugin.h`); WGS-84 normal gravity
//! (NIMA TR8350.2); IEEE Std 952-1997 for the Allan deviation of white noise. Physics step
//! 4 ms (250 Hz, the Gazebo-classic default).

mod common;

use common::sensor_fixtures::{
    DT, adis16448_config, axis, check_white_channel, g_local, level_at_rest, mean, mean_bound, run,
};
use sixdof::frames::Vec3;
use sixdof::sensors::{Sensors, SensorsConfig, TrueState};
use sixdof::sim::trim::{TrimRequest, trim, world_over};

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
