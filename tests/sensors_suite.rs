//! The sensor suite as a whole: no channel goes stale for PX4, each sensor updates at its
//! rate, the streams are deterministic in the seed and independent of each other, the
//! `[sensors]` sections of an airframe file are read with their defaults and checked
//! (naming the key), the sensors never act on the world, and bad input gives NaN readings
//! rather than a panic.
//!
//! References: PX4's default home (47.397742 N, 8.545594 E, 488 m, PX4-SITL_gazebo-classic
//! `gazebo_gps_plugin.h` / `gazebo_barometer_plugin.h`); PX4's sensor DataValidator
//! (stale after 100 identical samples) and its HIL_SENSOR quantisation. Physics step 4 ms
//! (250 Hz, the Gazebo-classic default).

mod common;

use common::sensor_fixtures::{DT, adis16448_config, axis, level_at_rest, run, with_pitot};
use serde::Deserialize;
use sixdof::frames::Vec3;
use sixdof::link::px4::fields::{HIL_SENSOR_ACCEL, HIL_SENSOR_GYRO, hil_sensor_fields_updated};
use sixdof::sensors::imu::{ACCEL_LSB_MPS2, GYRO_LSB_RADPS};
use sixdof::sensors::{
    AccelConfig, AirspeedConfig, GpsOutage, SensorReadings, Sensors, SensorsConfig,
};
use sixdof::sim::trim::{TrimRequest, trim, world_over};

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
                s.mag.updated.then_some(f32v(sixdof::units::tesla_to_gauss(
                    s.mag.value.field_b_t[i],
                )))
            }),
        ));
    }
    channels.push((
        "pressure".into(),
        axis(&r, |s| {
            s.baro
                .updated
                .then_some(f32v(sixdof::units::pa_to_hpa(s.baro.value.pressure_pa)))
        }),
    ));
    channels.push((
        "temperature".into(),
        axis(&r, |s| {
            s.baro.updated.then_some(f32v(sixdof::units::kelvin_to_degc(
                s.baro.value.temperature_k,
            )))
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
                .map(|a| f32v(sixdof::units::pa_to_hpa(a.value.diff_pressure_pa)))
        }),
    ));
    for (name, x) in channels {
        let n = x.len();
        let longest = longest_run(x);
        eprintln!("{name}: {n} samples, longest run of one value {longest}");
        assert!(n > 100 && longest < 100, "{name}");
    }
}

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
    assert_eq!(hil_sensor_fields_updated(&r[0]), 0x1FFF);
    assert_eq!(
        hil_sensor_fields_updated(&r[1]),
        HIL_SENSOR_ACCEL | HIL_SENSOR_GYRO
    );
    assert_eq!(
        hil_sensor_fields_updated(&r[5]),
        0x1FFF & !(1 << 10),
        "baro and mag, no pitot"
    );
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
    let baro = |r: &[SensorReadings]| {
        axis(r, |s| {
            s.baro
                .updated
                .then_some(sixdof::units::pa_to_hpa(s.baro.value.pressure_pa))
        })
    };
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
                sixdof::units::tesla_to_gauss(r.mag.value.field_b_t.x) > 0.2,
                "last good WMM field kept"
            );
        }
    }
    let r = last.unwrap();
    assert!(r.baro.value.pressure_pa.is_nan() && r.baro.value.pressure_alt_m.is_nan());
}
