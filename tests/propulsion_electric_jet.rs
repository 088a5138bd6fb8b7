//! The electric propeller and the jet (src/propulsion/electric_prop.rs, jet.rs) against
//! their defining equations: Beard & McLain's motor + propeller model (2019 supplement to
//! *Small Unmanned Aircraft*, chapter 4, with mavsim's Aerosonde) and Stengel's FLIGHT jet
//! thrust with its density lapse, ceiling factor and spool lag.

mod common;

use common::propulsion_fixtures::{RHO0, still_air};
use common::propulsor as one;
use sixdof::atmosphere::us1976;
use sixdof::frames::Vec3;
use sixdof::propulsion::{PropulsionInput, Propulsor};
use std::f64::consts::PI;

fn aerosonde_prop() -> Propulsor {
    one(common::AEROSONDE_PROP)
}

/// Against the book's own formulas (mavsim `_motor_thrust_torque`, 2019 supplement),
/// evaluated in Python with rho = 1.2682 kg/m^3 (mavsim's value), KQ = KV = 60 / (2 pi 145):
///
/// ```text
/// Va = 25, delta_t = 0.8: Omega 531.0262253630966, T 13.14620632221255, Q 0.7606355027468125
/// Va = 25, delta_t = 0.0: Omega 15.52289214295543, T -22.64312634713388 (windmilling)
/// Va = 10, delta_t = 1.0: Omega 648.5602515146709, T 70.29797590604153, Q 2.547461050986659
/// ```
///
/// The root is computed here in a cancellation-free form and T without dividing by n, so
/// the numbers agree to rounding only: 1e-9 relative.
#[test]
fn electric_prop_matches_beard_and_mclain() {
    let p = aerosonde_prop();
    let cases = [
        (
            25.0,
            0.8,
            531.0262253630966,
            13.14620632221255,
            0.7606355027468125,
        ),
        (
            25.0,
            0.0,
            15.52289214295543,
            -22.64312634713388,
            -1.701773228285651,
        ),
        (
            10.0,
            1.0,
            648.5602515146709,
            70.29797590604153,
            2.547461050986659,
        ),
    ];
    for (va, throttle, omega, thrust, torque) in cases {
        let out = p.wrench(
            &p.steady_state(throttle, true),
            &PropulsionInput {
                v_air_b: Vec3::new(va, 0.0, 0.0),
                ..still_air(1.2682)
            },
        );
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(
            rel(out.speed_radps, omega) < 1e-9,
            "{va} {throttle}: {}",
            out.speed_radps
        );
        assert!(
            rel(out.thrust_n, thrust) < 1e-9,
            "{va} {throttle}: {}",
            out.thrust_n
        );
        assert!(
            rel(out.torque_nm, torque) < 1e-9,
            "{va} {throttle}: {}",
            out.torque_nm
        );
    }
}

/// The solved speed balances the motor torque KQ ((V_in - KV w) / R - i0) and the
/// propeller torque (DC-motor model, Beard & McLain 2019 supplement eq. for Q_m).
#[test]
fn electric_prop_speed_balances_motor_and_propeller_torque() {
    let p = aerosonde_prop();
    let kv = 60.0 / (2.0 * PI * 145.0);
    let out = p.wrench(
        &p.steady_state(0.6, true),
        &PropulsionInput {
            v_air_b: Vec3::new(18.0, 0.0, 0.0),
            ..still_air(RHO0)
        },
    );
    let motor = kv * ((0.6 * 44.4 - kv * out.speed_radps) / 0.042 - 1.5);
    // The quadratic's residual is rounding of terms of size ~1e2 N m: 1e-9 N m.
    assert!(
        (motor - out.torque_nm).abs() < 1e-9,
        "{motor} vs {}",
        out.torque_nm
    );
    // i = Q / KQ + i0.
    assert!((out.current_a - (out.torque_nm / kv + 1.5)).abs() < 1e-9);
}

/// Disarmed, the motor is braked: nothing, even in a 25 m/s airflow where the armed model
/// windmills.
#[test]
fn electric_prop_disarmed_produces_nothing() {
    let p = aerosonde_prop();
    let out = p.wrench(
        &p.steady_state(0.8, false),
        &PropulsionInput {
            v_air_b: Vec3::new(25.0, 0.0, 0.0),
            ..still_air(RHO0)
        },
    );
    assert_eq!(out.thrust_n, 0.0);
    assert_eq!(out.wrench.force_b, Vec3::zeros());
    assert_eq!(out.wrench.moment_b, Vec3::zeros());
}

fn bizjet(time_constant_s: f64, extra: &str) -> Propulsor {
    // Stengel, FLIGHT AeroModel.m: StaticThrust = 26243.2 N, exponent 0.7 (the default).
    one(&format!(
        r#"
        [[propulsors]]
        kind = "jet"
        name = "engines"
        channel = 4
        position_m = [0.0, 0.0, 0.0]
        axis = [1.0, 0.0, 0.0]
        static_thrust_n = 26243.2
        time_constant_s = {time_constant_s}
        {extra}
        "#
    ))
}

/// T = throttle T_static (rho / rho0)^0.7 at 10 km, with the US-1976 density there: the
/// published table value is 0.41351 kg/m^3 (U.S. Standard Atmosphere 1976, table I), so the
/// lapse factor is (0.41351 / 1.225)^0.7 = 0.46757. Tolerances: the table's 5 digits
/// (1.2e-5 relative in rho, 1e-4 asserted) and rounding for the model's own formula.
#[test]
fn jet_thrust_lapses_as_density_ratio_to_the_0_7() {
    let jet = bizjet(0.0, "");
    let rho = us1976(10_000.0, 0.0).density_kgpm3;
    assert!(
        (rho - 0.41351).abs() < 1e-4 * 0.41351,
        "US-1976 at 10 km: {rho}"
    );
    let s = jet.steady_state(0.8, true);
    let out = jet.wrench(
        &s,
        &PropulsionInput {
            altitude_m: 10_000.0,
            ..still_air(rho)
        },
    );
    let expected = 0.8 * 26243.2 * (rho / RHO0).powf(0.7);
    assert!((out.thrust_n - expected).abs() < 1e-12 * expected);
    let from_table = 0.8 * 26243.2 * 0.4675681817801749;
    assert!(
        (out.thrust_n - from_table).abs() < 1e-4 * from_table,
        "{}",
        out.thrust_n
    );
}

/// FLIGHT's ceiling factor 1 - exp((h - 17000) / 2000): 0.96980 at 10 km, 0 at 17 km, and
/// held at 0 above (FLIGHT's formula would go negative).
#[test]
fn jet_ceiling_factor_follows_flight() {
    let jet = bizjet(0.0, "ceiling_altitude_m = 17000.0");
    let s = jet.steady_state(1.0, true);
    let thrust = |h: f64| {
        jet.wrench(
            &s,
            &PropulsionInput {
                altitude_m: h,
                ..still_air(RHO0)
            },
        )
        .thrust_n
    };
    let factor = 1.0 - (-3.5f64).exp();
    assert!((thrust(10_000.0) - 26243.2 * factor).abs() < 1e-9);
    assert!(thrust(17_000.0).abs() < 1e-9);
    assert_eq!(thrust(20_000.0), 0.0);
}

/// The spool follows the throttle with its time constant: 63.2 % of a step after tau.
#[test]
fn jet_spool_lags_with_its_time_constant() {
    let jet = bizjet(2.0, "");
    let mut s = jet.steady_state(0.0, true);
    for _ in 0..200 {
        jet.advance(&mut s, 1.0, true, 0.01);
    }
    // Exact discretisation: 1e-9 of 1 - exp(-1).
    assert!(
        (s.value - (1.0 - (-1.0f64).exp())).abs() < 1e-9,
        "{}",
        s.value
    );
}
