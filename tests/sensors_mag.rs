//! The magnetometer model and the World Magnetic Model under it: what the magnetometer
//! reports for a synthetic true state at rest, yawed, and with hard and soft iron; the
//! bundled WMM2025 against its test values and an independent implementation; the dates the
//! bundled models cover. Means are held to a few sigma of their own configured noise.
//!
//! References: PX4's default home (47.397742 N, 8.545594 E, 488 m, PX4-SITL_gazebo-classic
//! `gazebo_gps_plugin.h` / `gazebo_barometer_plugin.h`); the WMM2025 test values
//! (WMM2025 Technical Report, doi:10.25923/prbc-s316, as distributed in NOAA's
//! WMM2025_TEST_VALUES.txt); an independent WMM2025 implementation (pygeomag 1.1.0 with
//! NOAA's WMM_2025.COF). Physics step 4 ms (250 Hz, the Gazebo-classic default).

mod common;

use common::sensor_fixtures::{DT, K_SIGMA, at_rest, axis, home, level_at_rest, mean, run};
use sixdof::earth::Geodetic;
use sixdof::frames::{Vec3, quat_from_euler};
use sixdof::sensors::mag::parse_date;
use sixdof::sensors::{Sensors, SensorsConfig, wmm_field_ned_gauss};

/// Per-sample sigma of the default magnetometer at its 100 Hz, gauss (4e-4 x 10 = 4e-3).
fn mag_sigma() -> f64 {
    let m = SensorsConfig::default().mag;
    m.noise_density_gauss_per_rthz * m.rate_hz.sqrt()
}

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
            s.mag
                .updated
                .then_some(sixdof::units::tesla_to_gauss(s.mag.value.field_b_t[i]))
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
fn yawing_90_degrees_rotates_the_magnetometer_x_y() {
    // Nose east: body x is east (reads Y), body y is south (reads -X), z unchanged.
    // 2 s at 100 Hz per heading: mean good to 0.004/sqrt(200) = 3e-4 gauss; 2e-3 allowed.
    let cfg = SensorsConfig::default();
    let mean_field = |psi_deg: f64| {
        let q = quat_from_euler(0.0, 0.0, psi_deg.to_radians());
        let r = run(&cfg, 10, 2.0, |t| at_rest(t, q));
        Vec3::from_fn(|i, _| {
            mean(&axis(&r, |s| {
                s.mag
                    .updated
                    .then_some(sixdof::units::tesla_to_gauss(s.mag.value.field_b_t[i]))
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
            s.mag
                .updated
                .then_some(sixdof::units::tesla_to_gauss(s.mag.value.field_b_t[i]))
        }))
    });
    assert!((m - expected).abs().max() < 1e-3, "{m:?} vs {expected:?}");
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
