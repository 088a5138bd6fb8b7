//! The GPS model: what the receiver reports for a synthetic true state: at rest, the spread
//! of its position error against the eph/epv it reports, its antenna's lever arm, its
//! latency and its fix loss in an outage window.
//!
//! References: PX4's default home (47.397742 N, 8.545594 E, 488 m, PX4-SITL_gazebo-classic
//! `gazebo_gps_plugin.h` / `gazebo_barometer_plugin.h`); WGS-84 (NIMA TR8350.2) for
//! the metres of a degree. Physics step 4 ms (250 Hz, the Gazebo-classic default).

mod common;

use common::sensor_fixtures::{
    DT, HOME_ALT_M, HOME_LAT_DEG, HOME_LON_DEG, home, level_at_rest, run,
};
use sixdof::earth::Geodetic;
use sixdof::earth::wgs84::{A, E2};
use sixdof::frames::Vec3;
use sixdof::sensors::{GpsConfig, GpsOutage, SensorsConfig, TrueState};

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
