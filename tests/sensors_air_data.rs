//! The air-data sensors: what the barometer and the pitot report for a synthetic true state:
//! the barometer at rest and its noise, the pressure altitude it implies, the pitot's
//! differential pressure along its axis, and none without a pitot. Means are held to a few
//! sigma of their own configured noise (`mean_bound`, tests/common/sensor_fixtures.rs).
//!
//! References: PX4's default home (47.397742 N, 8.545594 E, 488 m, PX4-SITL_gazebo-classic
//! `gazebo_gps_plugin.h` / `gazebo_barometer_plugin.h`); the US Standard
//! Atmosphere 1976; IEEE Std 952-1997 for the Allan deviation of white noise. Physics step
//! 4 ms (250 Hz, the Gazebo-classic default).

mod common;

use common::sensor_fixtures::{
    HOME_ALT_M, air_at_home, axis, check_white_channel, level_at_rest, mean, mean_bound, run,
    with_pitot,
};
use sixdof::atmosphere::us1976;
use sixdof::frames::Vec3;
use sixdof::sensors::{AirspeedConfig, SensorsConfig, TrueState, pressure_altitude_m};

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
    let p = axis(&r, |s| {
        s.baro
            .updated
            .then_some(sixdof::units::pa_to_hpa(s.baro.value.pressure_pa))
    });
    let t = axis(&r, |s| {
        s.baro
            .updated
            .then_some(sixdof::units::kelvin_to_degc(s.baro.value.temperature_k))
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
fn barometer_noise_std_and_allan_deviation_match_the_configuration() {
    // 300 s at 50 Hz = 15 000 samples, as for the IMU channels.
    let cfg = SensorsConfig::default();
    let r = run(&cfg, 8, 300.0, level_at_rest);
    let y = axis(&r, |s| s.baro.updated.then_some(s.baro.value.pressure_pa));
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
            .map(|a| a.value.diff_pressure_pa)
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
            .map(|a| a.value.diff_pressure_pa)
    });
    assert!((mean(&dp) - 0.5 * rho * 9.0).abs() < 0.5);
}

#[test]
fn no_pitot_no_diff_pressure() {
    let r = run(&SensorsConfig::default(), 16, 0.1, level_at_rest);
    assert!(r.iter().all(|s| s.airspeed.is_none()));
}
