//! The rotor (src/propulsion/rotor.rs) against its defining equations: Gazebo's multicopter
//! motor model (PX4-SITL_gazebo-classic `gazebo_motor_model.cpp`, the Iris of `iris.sdf`):
//! the command mapping, thrust, the up and down speed lags, the reaction, drag, rolling,
//! gyroscopic and spin-up moments, and a rotor's state under a disarm, a bad command or a
//! bad step.

mod common;

use common::propulsion_fixtures::{RHO0, at_speed, still_air};
use common::propulsor as one;
use sixdof::frames::Vec3;
use sixdof::propulsion::{PropulsionInput, Propulsor, PropulsorState};

/// PX4 Gazebo Iris rotor 0 (iris.sdf: motorConstant 5.84e-06, momentConstant 0.06,
/// timeConstantUp 0.0125, timeConstantDown 0.025, maxRotVelocity 1100, rotorDragCoefficient
/// 0.000175, rollingMomentCoefficient 1e-06; gazebo_mavlink_interface input_scaling 1000,
/// zero_position_armed 100), with position, spin and moment coefficient set per test.
fn iris_rotor(position: &str, spin: &str, km: f64, extra: &str) -> Propulsor {
    one(&format!(
        r#"
        [[propulsors]]
        kind = "rotor"
        name = "r"
        channel = 0
        position_m = {position}
        axis = [0.0, 0.0, -1.0]
        spin = "{spin}"
        thrust_coefficient_n_per_rad2ps2 = 5.84e-6
        moment_coefficient_m = {km}
        max_speed_radps = 1100.0
        idle_speed_radps = 100.0
        time_constant_up_s = 0.0125
        time_constant_down_s = 0.025
        rotor_drag_coefficient = 1.75e-4
        rolling_moment_coefficient = 1e-6
        {extra}
        "#
    ))
}

/// The Gazebo command mapping: armed, w = u * 1000 + 100 (Iris); disarmed, 0.
#[test]
fn rotor_speed_command_maps_idle_to_max_as_gazebo_iris() {
    let r = iris_rotor("[0.0, 0.0, 0.0]", "ccw", 0.06, "");
    // Exact in binary arithmetic up to one rounding of 100 + u * 1000.
    assert!((r.steady_state(0.0, true).value - 100.0).abs() < 1e-12);
    assert!((r.steady_state(0.5, true).value - 600.0).abs() < 1e-12);
    assert!((r.steady_state(1.0, true).value - 1100.0).abs() < 1e-12);
    assert_eq!(r.steady_state(0.7, false).value, 0.0);
}

/// Gazebo: thrust = motorConstant * w^2 at the steady speed for a command.
#[test]
fn rotor_thrust_is_kf_w_squared_at_steady_state() {
    let r = iris_rotor("[0.0, 0.0, 0.0]", "ccw", 0.06, "");
    let s = r.steady_state(0.7, true);
    let out = r.wrench(&s, &still_air(RHO0));
    let w = 100.0 + 0.7 * 1000.0;
    let expected = 5.84e-6 * w * w; // 3.7376 N
    // A handful of roundings: 1e-12 relative.
    assert!(
        (out.thrust_n - expected).abs() < 1e-12 * expected,
        "{}",
        out.thrust_n
    );
    // Along the axis (up = -z body), nothing else at the CG in still air.
    assert!((out.wrench.force_b - Vec3::new(0.0, 0.0, -expected)).norm() < 1e-12);
    assert!((out.speed_radps - w).abs() < 1e-12);
}

/// Step 100 -> 1100 rad/s: after time_constant_up_s (12.5 ms) the speed has covered
/// 1 - 1/e = 63.21 % of the step. Bound: 1 %; the discretisation is exact, so the
/// 100 steps of 0.125 ms match 1 - exp(-1) to rounding, and 1e-9 is asserted as well.
#[test]
fn rotor_spin_up_reaches_63_percent_after_the_up_time_constant() {
    let r = iris_rotor("[0.0, 0.0, 0.0]", "ccw", 0.06, "");
    let mut s = r.steady_state(0.0, true);
    let dt = 0.0125 / 100.0;
    for _ in 0..100 {
        r.advance(&mut s, 1.0, true, dt);
    }
    let fraction = (s.value - 100.0) / 1000.0;
    assert!((fraction - 0.632).abs() < 0.01 * 0.632, "{fraction}");
    assert!(
        (fraction - (1.0 - (-1.0f64).exp())).abs() < 1e-9,
        "{fraction}"
    );
}

/// Step 1100 -> 100 rad/s: after time_constant_down_s (25 ms) 63.21 % of the way down. Had
/// the up constant been used, the fraction would be 1 - exp(-2) = 86.5 %.
#[test]
fn rotor_spin_down_uses_the_down_time_constant() {
    let r = iris_rotor("[0.0, 0.0, 0.0]", "ccw", 0.06, "");
    let mut s = r.steady_state(1.0, true);
    let dt = 0.025 / 100.0;
    for _ in 0..100 {
        r.advance(&mut s, 0.0, true, dt);
    }
    let fraction = (1100.0 - s.value) / 1000.0;
    assert!((fraction - 0.632).abs() < 0.01 * 0.632, "{fraction}");
    assert!(
        (fraction - (1.0 - (-1.0f64).exp())).abs() < 1e-9,
        "{fraction}"
    );
}

/// Reaction torque = -(rotor angular velocity direction) * kM * T: a rotor turning ccw seen
/// from above twists the airframe cw from above, which is +yaw (nose right) in FRD; cw gives
/// -yaw. (PX4 CA_ROTORn_KM > 0 for ccw rotors; Gazebo drag torque -turningDirection kM T.)
#[test]
fn rotor_yaw_reaction_is_positive_for_ccw_and_negative_for_cw() {
    let s = at_speed(800.0);
    let t = 5.84e-6 * 800.0 * 800.0;
    let ccw = iris_rotor("[0.0, 0.0, 0.0]", "ccw", 0.06, "").wrench(&s, &still_air(RHO0));
    let cw = iris_rotor("[0.0, 0.0, 0.0]", "cw", 0.06, "").wrench(&s, &still_air(RHO0));
    // Rounding only: 1e-12 N m.
    assert!((ccw.wrench.moment_b - Vec3::new(0.0, 0.0, 0.06 * t)).norm() < 1e-12);
    assert!((cw.wrench.moment_b - Vec3::new(0.0, 0.0, -0.06 * t)).norm() < 1e-12);
    assert!((ccw.torque_nm - 0.06 * t).abs() < 1e-12);
}

/// The Iris front-right rotor at (0.13, 0.22, -0.023) m: M = r x F with F = (0, 0, -T) is
/// (-0.22 T, +0.13 T, 0): thrust on the right rolls left, thrust ahead pitches up.
#[test]
fn rotor_thrust_moment_is_r_cross_f() {
    let r = iris_rotor("[0.13, 0.22, -0.023]", "ccw", 0.0, "");
    let t = 5.84e-6 * 800.0 * 800.0;
    let out = r.wrench(&at_speed(800.0), &still_air(RHO0));
    let expected = Vec3::new(-0.22 * t, 0.13 * t, 0.0);
    assert!(
        (out.wrench.moment_b - expected).norm() < 1e-12,
        "{:?}",
        out.wrench.moment_b
    );
}

/// Rotor drag (Martin & Salaün 2010, Gazebo): F = -w c v_perp. Flying with
/// v_air = (5, 0, 2) m/s the in-plane part is (5, 0, 0): drag (-w c 5, 0, 0), nothing from
/// the axial 2 m/s; doubling w doubles it.
#[test]
fn rotor_drag_opposes_in_plane_air_velocity_and_scales_with_speed() {
    let r = iris_rotor("[0.0, 0.0, 0.0]", "ccw", 0.06, "");
    let input = PropulsionInput {
        v_air_b: Vec3::new(5.0, 0.0, 2.0),
        ..still_air(RHO0)
    };
    let slow = r.wrench(&at_speed(400.0), &input);
    let fast = r.wrench(&at_speed(800.0), &input);
    let c = 1.75e-4;
    // Rounding only: 1e-12 N.
    assert!((slow.wrench.force_b.x - (-400.0 * c * 5.0)).abs() < 1e-12);
    assert!((fast.wrench.force_b.x - (-800.0 * c * 5.0)).abs() < 1e-12);
    assert!(slow.wrench.force_b.y.abs() < 1e-15);
    assert!((fast.wrench.force_b.z + 5.84e-6 * 800.0 * 800.0).abs() < 1e-12);
}

/// The rolling moment -s w c_r v_perp flips with the spin (the advancing blade changes
/// side), so a mirrored pair cancels.
#[test]
fn rotor_rolling_moment_flips_with_spin() {
    let input = PropulsionInput {
        v_air_b: Vec3::new(5.0, 0.0, 0.0),
        ..still_air(RHO0)
    };
    let s = at_speed(800.0);
    let ccw = iris_rotor("[0.0, 0.0, 0.0]", "ccw", 0.0, "").wrench(&s, &input);
    let cw = iris_rotor("[0.0, 0.0, 0.0]", "cw", 0.0, "").wrench(&s, &input);
    let m = 800.0 * 1e-6 * 5.0;
    // ccw from above, flying forward: advancing blade on the right, rolls left (-x).
    assert!((ccw.wrench.moment_b - Vec3::new(-m, 0.0, 0.0)).norm() < 1e-15);
    assert!((cw.wrench.moment_b - Vec3::new(m, 0.0, 0.0)).norm() < 1e-15);
}

/// Gyroscopic moment -omega x h with h = I w a (ccw about a = -z): rolling at p = 1 rad/s
/// with I = 1e-4 kg m^2, w = 800 rad/s gives (0, -p I w, 0) = (0, -0.08, 0) N m.
#[test]
fn rotor_gyroscopic_moment_is_minus_omega_cross_h() {
    let r = iris_rotor("[0.0, 0.0, 0.0]", "ccw", 0.0, "rotor_inertia_kgm2 = 1e-4");
    let input = PropulsionInput {
        omega_b: Vec3::new(1.0, 0.0, 0.0),
        ..still_air(RHO0)
    };
    let out = r.wrench(&at_speed(800.0), &input);
    assert!(
        (out.wrench.moment_b - Vec3::new(0.0, -0.08, 0.0)).norm() < 1e-15,
        "{:?}",
        out.wrench.moment_b
    );
}

/// Spinning a rotor up takes torque I dw/dt from the motor, which reacts on the airframe
/// like the drag torque: for a ccw rotor (a = -z) +I dw/dt about z. dw/dt of the model is
/// (w_cmd - w) / tau_up = 1000 / 0.0125 = 8e4 rad/s^2; with I = 1e-5: 0.8 N m.
#[test]
fn rotor_spin_up_reaction_is_inertia_times_acceleration() {
    let r = iris_rotor("[0.0, 0.0, 0.0]", "ccw", 0.0, "rotor_inertia_kgm2 = 1e-5");
    let state = PropulsorState {
        value: 100.0,
        target: 1100.0,
        armed: true,
        quasi_static: false,
    };
    let out = r.wrench(&state, &still_air(RHO0));
    assert!(
        (out.wrench.moment_b.z - 0.8).abs() < 1e-12,
        "{}",
        out.wrench.moment_b.z
    );
}

/// A disarmed rotor runs down to a stop with its down constant and stays stopped.
#[test]
fn disarmed_rotor_runs_down_to_zero() {
    let r = iris_rotor("[0.0, 0.0, 0.0]", "ccw", 0.06, "");
    let mut s = r.steady_state(1.0, true);
    for _ in 0..1000 {
        r.advance(&mut s, 1.0, false, 0.001);
    }
    // 40 down time constants: exp(-40) * 1100 = 5e-15 rad/s.
    assert!(s.value < 1e-12, "{}", s.value);
    assert!(!s.armed);
}

/// A NaN command, or a NaN / zero / negative dt, leaves the state as it was.
#[test]
fn bad_command_or_step_leaves_the_state_unchanged() {
    let r = iris_rotor("[0.0, 0.0, 0.0]", "ccw", 0.06, "");
    let s0 = r.steady_state(0.5, true);
    let mut s = s0;
    r.advance(&mut s, f64::NAN, true, 0.001);
    assert_eq!(s, s0);
    for dt in [f64::NAN, 0.0, -0.001, f64::INFINITY] {
        r.advance(&mut s, 1.0, true, dt);
        assert_eq!(s, s0, "dt {dt}");
    }
}
