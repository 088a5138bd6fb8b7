//! The propeller (src/propulsion/propeller.rs, engine.rs, shaft.rs) against its defining
//! equations: thrust and torque coefficients over the advance ratio at a commanded speed,
//! and the propeller driven by shaft power, whose speed the engine's and the propeller's
//! torques set through the shaft equation (McCormick's definitions); the shipped Ultra
//! Stick's shaft time constant against UMN's engine pole and the shipped Cessna's idle.

mod common;

use common::propulsion_fixtures::{RHO0, at_speed, still_air};
use common::propulsor as one;
use sixdof::atmosphere::us1976;
use sixdof::frames::Vec3;
use sixdof::propulsion::{PropulsionInput, Propulsor, PropulsorState};
use std::f64::consts::PI;

fn prop(spin: &str) -> Propulsor {
    // An APC-like 10 in propeller: the CT/CP shape of the UIUC database, round numbers.
    one(&format!(
        r#"
        [[propulsors]]
        kind = "propeller"
        name = "prop"
        channel = 4
        position_m = [0.3, 0.0, 0.0]
        axis = [1.0, 0.0, 0.0]
        spin = "{spin}"
        diameter_m = 0.254
        ct = {{ j = [0.0, 0.2, 0.4, 0.6, 0.8], value = [0.110, 0.102, 0.088, 0.064, 0.030] }}
        cp = {{ j = [0.0, 0.2, 0.4, 0.6, 0.8], value = [0.052, 0.051, 0.047, 0.039, 0.024] }}
        max_speed_radps = 1047.0
        time_constant_s = 0.05
        "#
    ))
}

/// Static thrust T = CT(0) rho n^2 D^4 at full speed (n = 1047 / 2 pi = 166.6 rev/s:
/// 0.110 * 1.225 * 166.6^2 * 0.254^4 = 15.6 N).
#[test]
fn propeller_static_thrust_is_ct0_rho_n2_d4() {
    let p = prop("ccw");
    let out = p.wrench(&p.steady_state(1.0, true), &still_air(RHO0));
    let n = 1047.0 / (2.0 * PI);
    let expected = 0.110 * RHO0 * n * n * 0.254f64.powi(4);
    assert!(
        (out.thrust_n - expected).abs() < 1e-12 * expected,
        "{}",
        out.thrust_n
    );
    assert!((out.wrench.force_b - Vec3::new(expected, 0.0, 0.0)).norm() < 1e-12);
    assert!((p.max_static_thrust_n(RHO0) - expected).abs() < 1e-12 * expected);
}

/// Thrust falls as the advance ratio grows, and at J = 0.4 exactly (a breakpoint) it is
/// CT(0.4) rho n^2 D^4.
#[test]
fn propeller_thrust_decreases_with_airspeed() {
    let p = prop("ccw");
    let s = p.steady_state(1.0, true);
    let n = 1047.0 / (2.0 * PI);
    let thrust_at = |v: f64| {
        p.wrench(
            &s,
            &PropulsionInput {
                v_air_b: Vec3::new(v, 0.0, 0.0),
                ..still_air(RHO0)
            },
        )
        .thrust_n
    };
    let speeds = [0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0];
    for pair in speeds.windows(2) {
        assert!(thrust_at(pair[1]) < thrust_at(pair[0]), "{pair:?}");
    }
    let v04 = 0.4 * n * 0.254;
    let expected = 0.088 * RHO0 * n * n * 0.254f64.powi(4);
    // J is 0.4 to one rounding; the interpolation error is then ~1e-16 relative.
    assert!((thrust_at(v04) - expected).abs() < 1e-12 * expected);
}

/// Torque Q = CP rho n^2 D^5 / (2 pi) reacts on the airframe opposite the spin: "ccw" from
/// ahead (clockwise as the pilot sees it) rolls the airplane left (-x); "cw" rolls right.
/// Power = Q w = CP rho n^3 D^5.
#[test]
fn propeller_torque_reaction_opposes_the_spin() {
    let n = 1047.0 / (2.0 * PI);
    let q = 0.052 * RHO0 * n * n * 0.254f64.powi(5) / (2.0 * PI);
    for (spin, sign) in [("ccw", -1.0), ("cw", 1.0)] {
        let p = prop(spin);
        let out = p.wrench(&p.steady_state(1.0, true), &still_air(RHO0));
        assert!((out.torque_nm - q).abs() < 1e-12 * q);
        // At (0.3, 0, 0) on the thrust line: r x F = 0, only the reaction remains.
        assert!(
            (out.wrench.moment_b - Vec3::new(sign * q, 0.0, 0.0)).norm() < 1e-12,
            "{spin}: {:?}",
            out.wrench.moment_b
        );
        let power = 0.052 * RHO0 * n.powi(3) * 0.254f64.powi(5);
        assert!((out.power_w - power).abs() < 1e-10 * power);
    }
}

/// A stopped propeller in a 30 m/s airflow: J is undefined; everything is exactly zero and
/// finite (no division by n). Also at a vanishing speed just above zero.
#[test]
fn propeller_at_zero_speed_gives_zero_and_finite() {
    let p = prop("ccw");
    let input = PropulsionInput {
        v_air_b: Vec3::new(30.0, 0.0, 0.0),
        ..still_air(RHO0)
    };
    let stopped = p.wrench(&at_speed(0.0), &input);
    assert_eq!(stopped.thrust_n, 0.0);
    assert_eq!(stopped.torque_nm, 0.0);
    assert_eq!(stopped.wrench.force_b, Vec3::zeros());
    assert_eq!(stopped.wrench.moment_b, Vec3::zeros());
    let creeping = p.wrench(&at_speed(1e-300), &input);
    assert!(creeping.thrust_n.is_finite() && creeping.torque_nm.is_finite());
    assert!(creeping.thrust_n.abs() < 1e-20);
}

// ------------------------------------------------------------------------------------------
// Power-driven propeller (power mode)

/// The same propeller as [`prop`], driven by a constant 250 W at command 1 (power mode),
/// rotor inertia 1.3e-4 kg m^2, with `extra` keys.
fn power_prop(extra: &str) -> Propulsor {
    power_prop_with_inertia(I_TEST, extra)
}

/// [`power_prop`] with the rotor inertia `inertia` kg m^2.
fn power_prop_with_inertia(inertia: f64, extra: &str) -> Propulsor {
    one(&format!(
        r#"
        [[propulsors]]
        kind = "propeller"
        name = "prop"
        channel = 4
        position_m = [0.3, 0.0, 0.0]
        axis = [1.0, 0.0, 0.0]
        spin = "ccw"
        diameter_m = 0.254
        ct = {{ j = [0.0, 0.2, 0.4, 0.6, 0.8], value = [0.110, 0.102, 0.088, 0.064, 0.030] }}
        cp = {{ j = [0.0, 0.2, 0.4, 0.6, 0.8], value = [0.052, 0.051, 0.047, 0.039, 0.024] }}
        max_power_w = 250.0
        rotor_inertia_kgm2 = {inertia:e}
        {extra}
        "#
    ))
}

/// The test propeller's tables (as in [`power_prop`]) and diameter.
const J_BREAKS: [f64; 5] = [0.0, 0.2, 0.4, 0.6, 0.8];

const CT_VALUES: [f64; 5] = [0.110, 0.102, 0.088, 0.064, 0.030];

const CP_VALUES: [f64; 5] = [0.052, 0.051, 0.047, 0.039, 0.024];

const D_TEST: f64 = 0.254;

const P_TEST: f64 = 250.0;

const I_TEST: f64 = 1.3e-4;

/// The linear segment of a table at J: (intercept, slope) with C(J) = c0 + c1 J.
fn segment(values: &[f64; 5], j: f64) -> (f64, f64) {
    let i = J_BREAKS.iter().rposition(|b| *b <= j).unwrap().min(3);
    let c1 = (values[i + 1] - values[i]) / (J_BREAKS[i + 1] - J_BREAKS[i]);
    (values[i] - c1 * J_BREAKS[i], c1)
}

/// Axial flight at `v` m/s in sea-level air.
fn axial(v: f64) -> PropulsionInput {
    PropulsionInput {
        v_air_b: Vec3::new(v, 0.0, 0.0),
        ..still_air(RHO0)
    }
}

/// Closed-form shaft-equation terms of the test propeller at shaft rate n (rev/s) and
/// inflow V, within one linear segment of the tables (CT = a + b J, CP = c + d J, so
/// T = rho (a D^4 n^2 + b D^3 n V), Q_p = rho (c D^5 n^2 + d D^4 n V) / (2 pi)), driven by
/// the constant power P (Q_e = P / (2 pi n)): returns (dT/dV at constant n, dT/dn,
/// dF/dn, dF/dV) with F = Q_e - Q_p.
fn shaft_partials(n: f64, v: f64, power: f64) -> (f64, f64, f64, f64) {
    let j = v / (n * D_TEST);
    let (a, b) = segment(&CT_VALUES, j);
    let (c, d) = segment(&CP_VALUES, j);
    let dd = D_TEST;
    let t_v = RHO0 * b * dd.powi(3) * n;
    let t_n = RHO0 * (2.0 * a * dd.powi(4) * n + b * dd.powi(3) * v);
    let f_n = -power / (2.0 * PI * n * n)
        - RHO0 * (2.0 * c * dd.powi(5) * n + d * dd.powi(4) * v) / (2.0 * PI);
    let f_v = -RHO0 * d * dd.powi(4) * n / (2.0 * PI);
    (t_v, t_n, f_n, f_v)
}

/// At its steady state the power-driven propeller absorbs the engine's power: statically
/// CP(0) rho n^3 D^5 = P, so n = (P / (CP(0) rho D^5))^(1/3) = 155.1 rev/s for 250 W
/// (McCormick sec. 6.2 definitions); at 20 m/s the speed found balances the torques,
/// Q_p w = P (to the bisection's 1e-13 relative, checked at 1e-10), and the thrust is
/// CT(J) rho n^2 D^4 at that speed.
#[test]
fn power_mode_speed_balances_engine_and_propeller_torque() {
    let p = power_prop("");
    let s = p.steady_state_at(1.0, true, &still_air(RHO0));
    assert!(!s.quasi_static);
    let n_static = (P_TEST / (0.052 * RHO0 * D_TEST.powi(5))).cbrt();
    assert!(
        (s.value / (2.0 * PI) / n_static - 1.0).abs() < 1e-10,
        "{} rev/s vs {n_static}",
        s.value / (2.0 * PI)
    );
    let at20 = p.steady_state_at(1.0, true, &axial(20.0));
    let out = p.wrench(&at20, &axial(20.0));
    assert!(
        (out.power_w / P_TEST - 1.0).abs() < 1e-10,
        "{} W",
        out.power_w
    );
    let n = at20.value / (2.0 * PI);
    let j = 20.0 / (n * D_TEST);
    let (a, b) = segment(&CT_VALUES, j);
    let thrust = (a + b * j) * RHO0 * n * n * D_TEST.powi(4);
    assert!((out.thrust_n / thrust - 1.0).abs() < 1e-12);
    // At steady state the spin-up term is zero: the reaction is the aerodynamic torque.
    assert!((out.wrench.moment_b.x + out.torque_nm).abs() < 1e-9 * out.torque_nm);
}

/// At a constant command the propeller unloads as the airspeed rises: its speed goes up
/// and its thrust falls less steeply than at a constant speed. At 25 m/s (J = 0.50, inside
/// the 0.4..0.6 segment of both tables) the numerical dT/dV of the power mode (central
/// difference of steady states, +-0.01 m/s) matches the closed form
/// dT/dV = T_V + T_n dn/dV, dn/dV = -F_V / F_n (implicit-function theorem on the torque
/// balance F = 0; [`shaft_partials`]) to 1e-6 relative (the difference error is ~1e-9, the
/// bisection's 1e-13 over 0.02 m/s ~1e-9 more), and is less steep than the constant-speed
/// slope T_V by more than a third (measured: -0.215 vs -0.408 N/(m/s)).
#[test]
fn power_mode_thrust_falls_less_with_airspeed_than_at_constant_speed() {
    let p = power_prop("");
    let (v, dv) = (25.0, 0.01);
    let state = |v: f64| p.steady_state_at(1.0, true, &axial(v));
    let thrust = |v: f64| p.wrench(&state(v), &axial(v)).thrust_n;
    let (w_lo, w_hi) = (state(v - dv).value, state(v + dv).value);
    assert!(
        w_hi > w_lo,
        "the speed rises with airspeed: {w_lo} -> {w_hi}"
    );
    let slope_power = (thrust(v + dv) - thrust(v - dv)) / (2.0 * dv);
    let n = state(v).value / (2.0 * PI);
    let j = v / (n * D_TEST);
    assert!(j > 0.4 && j < 0.6, "J = {j}");
    let (t_v, t_n, f_n, f_v) = shaft_partials(n, v, P_TEST);
    let closed = t_v + t_n * (-f_v / f_n);
    eprintln!(
        "dT/dV: power mode {slope_power:.4} (closed form {closed:.4}), constant speed {t_v:.4} N/(m/s)"
    );
    assert!((slope_power / closed - 1.0).abs() < 1e-6);
    assert!(t_v < 0.0 && slope_power < 0.0 && slope_power > (2.0 / 3.0) * t_v);
}

/// The shaft's response to a small step of the command (0.5 -> 0.51) at 20 m/s in
/// sea-level air, stepped with `advance_at` at `dt`: the time it covers 1 - 1/e of the way
/// to its new equilibrium (interpolated within the step), the time constant
/// tau = I_r / (-dF/dw) of the linearised shaft equation I_r dw/dt = F(w) at the new
/// equilibrium (dF/dw = F_n / (2 pi) in closed form, [`shaft_partials`],
/// P = 0.51 * 250 W), and the state then.
fn spin_up_after_command_step(
    p: &Propulsor,
    inertia: f64,
    dt: f64,
) -> (f64, f64, PropulsorState, f64) {
    let input = axial(20.0);
    let mut s = p.steady_state_at(0.5, true, &input);
    let w0 = s.value;
    let w1 = p.steady_state_at(0.51, true, &input).value;
    let (_, _, f_n, _) = shaft_partials(w1 / (2.0 * PI), 20.0, 0.51 * P_TEST);
    let tau = inertia / (-f_n / (2.0 * PI));
    let goal = w0 + (1.0 - (-1.0f64).exp()) * (w1 - w0);
    let mut t = 0.0;
    for _ in 0..100_000 {
        let before = s.value;
        p.advance_at(&mut s, 0.51, true, dt, &input);
        t += dt;
        if s.value >= goal {
            let t63 = t - dt * (s.value - goal) / (s.value - before);
            return (t63, tau, s, w1);
        }
    }
    panic!("the shaft never reaches 63 % of its step");
}

/// The spin-up follows the shaft's time constant, tau = I_r / (-dF/dw) = 0.206 s at
/// 20 m/s: stepped at the world's 1/250 s, it covers 1 - 1/e of the way in tau to 1 %
/// (backward Euler's error h / (2 tau) with 1 ms substeps, 0.25 %, and the 0.5 % change
/// of speed along the response, which shifts the linearisation; measured 0.3 %). Then it
/// settles on the new equilibrium (to 1e-9 after 40 tau) without overshooting it.
#[test]
fn power_mode_spin_up_time_constant_is_inertia_over_torque_slope() {
    let p = power_prop("");
    let dt = 1.0 / 250.0;
    let (t63, tau, mut s, w1) = spin_up_after_command_step(&p, I_TEST, dt);
    eprintln!("spin-up: 63 % after {t63:.4} s, tau = I / (dQ/dw) = {tau:.4} s");
    assert!((t63 / tau - 1.0).abs() < 0.01, "{t63} vs {tau}");
    // and it settles on the equilibrium, without overshoot
    for _ in 0..2000 {
        p.advance_at(&mut s, 0.51, true, dt, &axial(20.0));
        assert!(s.value <= w1 * (1.0 + 1e-12));
    }
    assert!((s.value / w1 - 1.0).abs() < 1e-9, "{} vs {w1}", s.value);
}

/// The substeps are sized by the shaft's time constant, not by the step: a shaft ten times
/// heavier (tau = 2.06 s) stepped at 0.1 s gets substeps of at most 2 * 0.3 % * tau
/// = 12 ms, so its time constant is still right to 1 % (backward Euler's h / (2 tau)
/// = 0.27 % and the linearisation's 0.5 %), where one 0.1 s substep per step would make it
/// 2.4 % slow.
#[test]
fn power_mode_substeps_follow_the_shaft_time_constant() {
    let inertia = 10.0 * I_TEST;
    let p = power_prop_with_inertia(inertia, "");
    let (t63, tau, _, _) = spin_up_after_command_step(&p, inertia, 0.1);
    eprintln!("heavy shaft at 0.1 s steps: 63 % after {t63:.4} s, tau {tau:.4} s");
    assert!((t63 / tau - 1.0).abs() < 0.01, "{t63} vs {tau}");
}

/// Armed at command 0 the engine gives its idle power (here idle_power_fraction 0.1:
/// 25 W, absorbed by the static propeller at its steady speed); disarmed it gives none:
/// the steady state is the stopped propeller, and a propeller still turning (a dynamic
/// state) gets no engine torque, so the airframe feels no reaction torque (only the
/// aerodynamic torque slowing the rotor: -s (Q_p + I dw/dt) = -s Q_e = 0).
#[test]
fn power_mode_idle_power_when_armed_and_none_when_disarmed() {
    let p = power_prop("idle_power_fraction = 0.1");
    let idle = p.steady_state_at(0.0, true, &still_air(RHO0));
    let out = p.wrench(&idle, &still_air(RHO0));
    assert!((out.power_w - 25.0).abs() < 1e-9, "{} W", out.power_w);
    let off = p.steady_state_at(1.0, false, &still_air(RHO0));
    assert_eq!(off.value, 0.0);
    assert_eq!(p.wrench(&off, &still_air(RHO0)).thrust_n, 0.0);
    let mut spinning = p.steady_state_at(1.0, true, &axial(10.0));
    p.advance_at(&mut spinning, 1.0, false, 0.004, &axial(10.0));
    assert!(spinning.value > 0.0 && !spinning.armed);
    let out = p.wrench(&spinning, &axial(10.0));
    assert!(out.torque_nm > 0.0);
    assert!(
        out.wrench.moment_b.x.abs() < 1e-12,
        "{:?}",
        out.wrench.moment_b
    );
}

/// Without a flight condition the state is quasi-static: `steady_state` and `advance`
/// leave it at the equilibrium of whatever condition `wrench` is given (so trim and
/// linearisations see the equilibrium speed at each state), and the first `advance_at`
/// starts the shaft equation there (one step at the same command stays on it, 1e-9).
#[test]
fn power_mode_without_flight_condition_is_quasi_static() {
    let p = power_prop("");
    let mut s = p.steady_state(0.7, true);
    p.advance(&mut s, 0.7, true, 0.004);
    assert!(s.quasi_static);
    for v in [0.0, 12.0, 30.0] {
        let q = p.wrench(&s, &axial(v));
        let at = p.steady_state_at(0.7, true, &axial(v));
        assert_eq!(q.speed_radps, at.value);
        assert_eq!(q.thrust_n, p.wrench(&at, &axial(v)).thrust_n);
    }
    let w = p.steady_state_at(0.7, true, &axial(12.0)).value;
    p.advance_at(&mut s, 0.7, true, 0.004, &axial(12.0));
    assert!(!s.quasi_static);
    assert!((s.value / w - 1.0).abs() < 1e-9, "{} vs {w}", s.value);
    // A speed-commanded propeller ignores the flight condition in advance_at.
    let sp = prop("ccw");
    let (mut a, mut b) = (sp.steady_state(0.2, true), sp.steady_state(0.2, true));
    sp.advance(&mut a, 0.9, true, 0.004);
    sp.advance_at(&mut b, 0.9, true, 0.004, &axial(40.0));
    assert_eq!(a, b);
}

/// Never NaN: from a stopped propeller (the engine torque limited at w -> 0, here by the
/// 1 rad/s floor or max_torque_nm), at V = 0, in reverse flow, at a huge airspeed, in
/// vacuum, with long steps; a NaN flight condition leaves the state unchanged.
#[test]
fn power_mode_never_nan() {
    for p in [power_prop(""), power_prop("max_torque_nm = 0.3")] {
        for v in [0.0, 30.0, -50.0, 1e6, 1e300] {
            for dt in [1.0 / 250.0, 10.0, 1e300] {
                let input = axial(v);
                let mut s = p.steady_state_at(0.0, false, &still_air(RHO0));
                for _ in 0..20 {
                    p.advance_at(&mut s, 1.0, true, dt, &input);
                    let out = p.wrench(&s, &input);
                    assert!(
                        s.value.is_finite() && s.value >= 0.0,
                        "v {v} dt {dt}: {s:?}"
                    );
                    assert!(
                        out.thrust_n.is_finite()
                            && out.wrench.force_b.iter().all(|x| x.is_finite())
                            && out.wrench.moment_b.iter().all(|x| x.is_finite()),
                        "v {v} dt {dt}: {out:?}"
                    );
                }
                let eq = p.steady_state_at(1.0, true, &input);
                assert!(eq.value.is_finite(), "v {v}");
            }
        }
        let mut s = p.steady_state_at(1.0, true, &axial(10.0));
        let s0 = s;
        p.advance_at(&mut s, 1.0, true, 0.004, &axial(f64::NAN));
        assert_eq!(s, s0);
        let vacuum = still_air(0.0);
        p.advance_at(&mut s, 1.0, true, 0.004, &vacuum);
        assert!(s.value.is_finite() && s.value > s0.value);
        assert!(p.steady_state_at(1.0, true, &vacuum).value.is_finite());
    }
}

/// The stall torque limit holds the spin-up from rest to Q_max / I (here 0.3 N m on
/// 1.3e-4 kg m^2: 2308 rad/s^2, the propeller's own torque still negligible after the
/// first 4 ms step: 9.2 rad/s, checked to 1 %).
#[test]
fn power_mode_torque_limit_sets_the_spin_up_from_rest() {
    let p = power_prop("max_torque_nm = 0.3");
    let mut s = p.steady_state_at(0.0, false, &still_air(RHO0));
    p.advance_at(&mut s, 1.0, true, 0.004, &still_air(RHO0));
    let expected = 0.3 / I_TEST * 0.004;
    assert!(
        (s.value / expected - 1.0).abs() < 0.01,
        "{} vs {expected}",
        s.value
    );
}

/// One 1 ms step of the power mode (a single backward-Euler substep) lands on the root of
/// `w1 = w0 + h (Q_e(w1) - Q_p(w1)) / I` to round-off (1e-12 relative), spinning up and
/// down, at inflows whose advance ratios fall in every segment of the tables, with and
/// without the torque limit: Q_p read back through `wrench`, Q_e = P / w1 (or the limit).
#[test]
fn power_mode_step_solves_the_backward_euler_equation() {
    let h = 1e-3;
    for (p, limit) in [
        (power_prop(""), f64::INFINITY),
        (power_prop("max_torque_nm = 0.3"), 0.3),
    ] {
        for v in [0.0, 5.0, 12.0, 20.0, 28.0, 36.0] {
            let input = axial(v);
            let w_eq = p.steady_state_at(1.0, true, &input).value;
            for factor in [0.3, 0.8, 0.99, 1.01, 1.2, 2.0] {
                let mut s = p.steady_state_at(1.0, true, &input);
                s.value = factor * w_eq;
                let w0 = s.value;
                p.advance_at(&mut s, 1.0, true, h, &input);
                let w1 = s.value;
                let q_p = p.wrench(&s, &input).torque_nm;
                let q_e = (P_TEST / w1).min(limit);
                let residual = w1 - w0 - h * (q_e - q_p) / I_TEST;
                assert!(
                    residual.abs() <= 1e-12 * w1,
                    "v {v}, w0 {w0}: w1 {w1}, residual {residual:e}"
                );
                assert!(
                    (w1 - w0) * (w_eq - w0) > 0.0,
                    "moves towards the equilibrium"
                );
            }
        }
    }
}

/// A power curve over speed: power proportional to speed is a constant torque (a piston
/// engine at a fixed manifold pressure): Q_e = u P_r / w_r at any speed, so statically
/// CP(0) rho n^2 D^5 / (2 pi) = Q_e gives n = sqrt(2 pi Q_e / (CP(0) rho D^5)); and from
/// rest (where the power is 0, the torque held at its 1 rad/s value) the engine starts:
/// one 4 ms step gives Q_e dt / I (the propeller's own torque is ~1e-6 of it there; 1e-4).
#[test]
fn power_curve_proportional_to_speed_is_a_constant_torque() {
    let p = one(r#"
        [[propulsors]]
        kind = "propeller"
        name = "prop"
        channel = 2
        position_m = [0.0, 0.0, 0.0]
        axis = [1.0, 0.0, 0.0]
        spin = "ccw"
        diameter_m = 1.905
        ct = { j = [0.0, 1.0], value = [0.068, 0.019] }
        cp = { j = [0.0, 1.0], value = [0.058, 0.0202] }
        power_curve = { speed_radps = [0.0, 282.74], value_w = [0.0, 119312.0] }
        rotor_inertia_kgm2 = 2.264
    "#);
    let s = p.steady_state_at(0.6, true, &still_air(RHO0));
    let q_e = 0.6 * 119312.0 / 282.74;
    let n = (2.0 * PI * q_e / (0.058 * RHO0 * 1.905f64.powi(5))).sqrt();
    assert!(
        (s.value / (2.0 * PI * n) - 1.0).abs() < 1e-10,
        "{} vs {}",
        s.value,
        2.0 * PI * n
    );
    let out = p.wrench(&s, &still_air(RHO0));
    assert!((out.torque_nm / q_e - 1.0).abs() < 1e-10);
    let mut rest = p.steady_state_at(0.6, false, &still_air(RHO0));
    assert_eq!(rest.value, 0.0);
    p.advance_at(&mut rest, 0.6, true, 0.004, &still_air(RHO0));
    let expected = q_e * 0.004 / 2.264;
    assert!(
        (rest.value / expected - 1.0).abs() < 1e-4,
        "{} vs {expected}",
        rest.value
    );
}

/// The shipped Ultra Stick (airframes/plane.toml) at UMN's linearisation point (17 m/s,
/// 100 m: US-1976 density 1.2133 kg/m^3, throttle 0.569; UASLab/OpenFlight
/// Simulation/Config/UltraStick25e/ValidatedDynamics.txt @354a7938, docs/airframe-data.md,
/// plane): its shaft time constant, measured as in the spin-up test, is UMN's
/// engine-speed pole -6.18 1/s (tau 0.162 s) within 10 % (UMN's pole comes from its 2017
/// model; measured 0.17 s).
#[test]
fn plane_shaft_time_constant_matches_umn_engine_pole() {
    let vehicle = sixdof::airframe::Vehicle::from_toml(
        "plane",
        sixdof::airframe::builtin("plane").expect("built in"),
    )
    .expect("builds");
    let p = &vehicle.propulsors[0];
    let input = PropulsionInput {
        v_air_b: Vec3::new(17.0, 0.0, 0.0),
        ..still_air(us1976(100.0, 0.0).density_kgpm3)
    };
    let mut s = p.steady_state_at(0.569, true, &input);
    let w0 = s.value;
    let w1 = p.steady_state_at(0.574, true, &input).value;
    let goal = w0 + (1.0 - (-1.0f64).exp()) * (w1 - w0);
    let dt = 1.0 / 250.0;
    let mut t = 0.0;
    while s.value < goal && t < 5.0 {
        p.advance_at(&mut s, 0.574, true, dt, &input);
        t += dt;
    }
    let tau_umn = 1.0 / 6.18;
    eprintln!(
        "plane: shaft time constant {t:.3} s (to the step), UMN {tau_umn:.3} s, speed {w0:.1} rad/s"
    );
    assert!((t / tau_umn - 1.0).abs() < 0.10, "{t} s");
}

/// The shipped Cessna (airframes/cessna172.toml) idles, armed at command 0, static at sea
/// level, at eng_io320's idle 550 rpm (its idle fraction was chosen for that; to 0.5 rpm,
/// the 4 digits written), and turns 2314 rpm static at full throttle (the constant
/// 422 N m: n = sqrt(2 pi Q / (CP(0) rho D^5)); to 0.5 rpm).
#[test]
fn cessna172_idles_at_550_rpm_static() {
    let vehicle = sixdof::airframe::Vehicle::from_toml(
        "cessna172",
        sixdof::airframe::builtin("cessna172").expect("built in"),
    )
    .expect("builds");
    let p = &vehicle.propulsors[0];
    let rpm = |u: f64| p.steady_state_at(u, true, &still_air(RHO0)).value * 30.0 / PI;
    assert!((rpm(0.0) - 550.0).abs() < 0.5, "idle {} rpm", rpm(0.0));
    let q = 119312.0 / 282.74;
    let full = (2.0 * PI * q / (0.058 * RHO0 * 1.905f64.powi(5))).sqrt() * 60.0;
    assert!(
        (rpm(1.0) - full).abs() < 0.5 && (full - 2314.0).abs() < 1.0,
        "{} rpm",
        rpm(1.0)
    );
}
