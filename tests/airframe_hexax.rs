//! The hexarotor `hexax` (airframes/hexax.toml: PX4's Typhoon H480 of PX4-SITL_gazebo-classic
//! typhoon_h480.sdf.jinja @807b67bb, flown by PX4's airframe 6011_gazebo-classic_typhoon_h480):
//! `sixdof check` counts its six rotors; its hover trim balances the weight and holds open
//! loop; each PX4 motor and each ArduPilot motor moves it as PX4's CA_ROTORn and ArduCopter's
//! hexa-X matrix say; with one motor failed (SIM_ENGINE_FAIL) the five-motor hover trim is
//! the static balance of the thrusts where one exists, and is refused where none does;
//! `sixdof trim --param` sets the failure from the command line.
//!
//! Scenario: `tests/scenarios/airframe_hexax_hover.toml`.

mod common;

use nalgebra::{Matrix4, Vector4};
use sixdof::frames::Vec3;
use sixdof::sim::trim::{self, Trim, TrimLimit, TrimRequest};
use sixdof::sim::{ChannelCommands, Source, World};
use std::process::Command;

/// gazebo_motor_model `motorConstant` of every rotor, N/(rad/s)^2 (at rho0 here).
const KF: f64 = 8.54858e-6;
/// `momentConstant`, m.
const KM: f64 = 0.06;

/// PX4-Autopilot @962db50c ROMFS/px4fmu_common/init.d-posix/airframes/
/// 6011_gazebo-classic_typhoon_h480: (CA_ROTORn_PX, CA_ROTORn_PY, CA_ROTORn_KM) of rotors
/// 0..5, which PWM_MAIN_FUNC1..6 = Motor1..6 put on channels 0..5.
const CA_ROTOR: [(f64, f64, f64); 6] = [
    (0.0, 1.0, -0.05),
    (0.0, -1.0, 0.05),
    (0.866025, -0.5, -0.05),
    (-0.866025, 0.5, 0.05),
    (0.866025, 0.5, 0.05),
    (-0.866025, -0.5, -0.05),
];

/// ArduPilot @a22e28cf libraries/AP_Motors/AP_MotorsMatrix.cpp, setup_hexa_matrix,
/// MOTOR_FRAME_TYPE_X: (angle clockwise from the nose, deg; yaw factor, +1 CCW) of MOT_1..6,
/// which SERVO1..6 drive.
const AP_HEXA_X: [(f64, f64); 6] = [
    (90.0, -1.0),
    (-90.0, 1.0),
    (-30.0, -1.0),
    (150.0, 1.0),
    (30.0, 1.0),
    (-150.0, -1.0),
];

fn hover() -> TrimRequest {
    TrimRequest::level(None)
}

/// The trim world at `alt_m` (over PX4's home, 488 m) with `SIM_ENGINE_FAIL = fail`.
fn world_with_failed(alt_m: f64, fail: u32) -> World {
    let mut world = trim::world_for("hexax", alt_m).expect("hexax builds");
    if fail != 0 {
        world
            .set_param_by_name("SIM_ENGINE_FAIL", fail as f64, Source::Live)
            .expect("a valid mask");
    }
    world
}

/// Thrust of a rotor at command `u` in `world`'s air: sigma kF w^2, w = 100 + 1500 u
/// (src/propulsion/rotor.rs; the command line of airframes/hexax.toml).
fn thrust_n(world: &World, u: f64) -> f64 {
    let sigma = world.aux().air.density_kgpm3 / sixdof::atmosphere::RHO0_KGPM3;
    let w = 100.0 + 1500.0 * u;
    sigma * KF * w * w
}

/// The body moment, N m, that adding `du` to channel `ch` of the commands `base` adds, with
/// the rotors at steady speed: I (omega_dot - omega_dot_base).
fn moment_change(world: &World, base: &ChannelCommands, ch: usize, du: f64) -> Vec3 {
    let rates_dot = |c: &ChannelCommands| {
        let d = world.steady_derivative(world.state(), c, true);
        Vec3::new(d[10], d[11], d[12])
    };
    let mut raised = *base;
    raised[ch] += du;
    world.vehicle().mass.inertia_kgm2 * (rates_dot(&raised) - rates_dot(base))
}

/// The static balance of vertical thrusts (sum, roll L = -sum y T, pitch M = sum x T, yaw
/// N = sum s kM T) solved for the four rotors other than `dead` and `fixed`, rotor `fixed`
/// carrying `t_fixed`: the thrusts, N, in channel order of the four (None if singular).
fn thrust_balance(world: &World, dead: usize, fixed: usize, t_fixed: f64) -> Option<Vec<f64>> {
    let v = world.vehicle();
    let weight = v.mass.mass_kg * world.aux().gravity_mps2;
    let row = |i: usize| {
        let p = v.propulsors[i].position_b;
        Vector4::new(1.0, -p.y, p.x, CA_ROTOR[i].2.signum() * KM)
    };
    let free: Vec<usize> = (0..6).filter(|&i| i != dead && i != fixed).collect();
    let a = Matrix4::from_columns(&[row(free[0]), row(free[1]), row(free[2]), row(free[3])]);
    let b = Vector4::new(weight, 0.0, 0.0, 0.0) - row(fixed) * t_fixed;
    a.lu().solve(&b).map(|t| t.iter().copied().collect())
}

// ------------------------------------------------------------------------------------------
// sixdof check, hover

/// `sixdof check hexax` lists six rotors of 19.23 N each (kF (1500 rad/s)^2 at sea level) and
/// counts them together: 115.41 N, 4.39 x the weight of 2.68 kg at g0 (26.28 N); the hover
/// line is the trim at 588 m.
#[test]
fn check_counts_six_rotors_lifting_five_times_the_weight() {
    let out = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(["check", "hexax"])
        .output()
        .expect("run sixdof");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        text.matches("max static thrust 19.23 N at sea level (0.73 x weight)")
            .count(),
        6,
        "{text}"
    );
    for line in [
        "mass: 2.6800 kg",
        "lift: 6 propulsors lift 115.41 N together at sea level (4.39 x weight)",
        "hover at 588 m (`sixdof trim hexax`): 6 motors at",
        "channel  5: motor6_rear_left throttle [ArduPilot SERVO6]",
    ] {
        assert!(text.contains(line), "missing `{line}` in\n{text}");
    }
}

/// The scenario's commands are the hover trim at 508 m (to the 1e-12 of two solves of the
/// same problem), their six thrusts sum to the weight to 1e-6 (the trim's residual, 9e-8
/// m/s^2, is 1e-8 g), and their mean is the equal-motor command of the header,
/// u = (sqrt(m g / (6 sigma kF)) - 100) / 1500 = 0.4224, to 2e-4 (thrust goes with the
/// square of the speed, so unequal commands average a little lower: 0.42234).
#[test]
fn hexax_hover_trim_balances_the_weight() {
    let scenario = common::scenario("airframe_hexax_hover.toml");
    let world = scenario.world();
    let written = scenario.commands_at(0.0);
    let t = trim::trim(&world, &hover());
    assert!(t.converged, "residual {}", t.residual);
    for (ch, (w, u)) in written.iter().zip(&t.channels).take(6).enumerate() {
        assert!((w - u).abs() < 1e-12, "channel {ch}: written {w} trim {u}");
    }
    let weight = world.vehicle().mass.mass_kg * world.aux().gravity_mps2;
    let thrust: f64 = written[..6].iter().map(|&u| thrust_n(&world, u)).sum();
    assert!(
        (thrust / weight - 1.0).abs() < 1e-6,
        "{thrust} N vs {weight} N"
    );
    let sigma = world.aux().air.density_kgpm3 / sixdof::atmosphere::RHO0_KGPM3;
    let u_equal = ((weight / (6.0 * sigma * KF)).sqrt() - 100.0) / 1500.0;
    assert!((u_equal - 0.4224).abs() < 1e-4, "{u_equal}");
    let mean = written[..6].iter().sum::<f64>() / 6.0;
    assert!((mean - u_equal).abs() < 2e-4, "mean {mean} vs {u_equal}");
}

/// Open loop at the trimmed commands the scenario holds its position within 1 mm and its tilt
/// within 1e-3 rad for its 10 s. Measured: 6.7e-6 m (mostly the climb of the trim's 9e-8
/// m/s^2 residual over 10 s) and 1.7e-5 rad, so the bounds are 150 and 60 times that; they
/// can fail: the hover's
/// oscillation grows at +1.62 1/s (`sixdof linearize hexax --altitude 508`), and the same
/// commands rounded to 6 decimals (5e-7) tumble it by 1.5 rad and drop it 8 m by 10 s.
#[test]
fn hexax_hover_scenario_holds_position_and_attitude_open_loop() {
    let scenario = common::scenario("airframe_hexax_hover.toml");
    let mut world = scenario.world();
    world.settle_effectors(&scenario.commands_at(0.0), true);
    let p0 = world.state().position_e;
    let (mut drift, mut tilt) = (0.0f64, 0.0f64);
    while world.time_s() < scenario.config.duration_s - 1e-9 {
        world.step(&scenario.commands_at(world.time_s()), true);
        drift = drift.max((world.state().position_e - p0).norm());
        let e = world.aux().euler;
        tilt = tilt.max(e.phi_rad.abs().max(e.theta_rad.abs()));
    }
    eprintln!("hexax hover 10 s: drift {drift:.3e} m, tilt {tilt:.3e} rad");
    assert!(world.stop().is_none(), "{:?}", world.stop());
    assert!(drift < 1e-3, "moved {drift} m");
    assert!(tilt < 1e-3, "tilted {tilt} rad");
}

// ------------------------------------------------------------------------------------------
// The channel maps

/// Raising PX4's motor k alone (channel k - 1, +0.05 from hover) gives the moment signs its
/// CA_ROTOR(k-1) implies: roll L opposite to PY (a rotor on the right rolls it left), pitch M
/// with PX (a front rotor pitches up), yaw N with KM (a CCW rotor yaws right). Motors 1 and 2
/// (PX 0) sit 3.5 mm ahead of the CG: their pitch stays below 3 % of their roll (3.5 mm
/// against 243 mm of arm).
#[test]
fn each_px4_motor_gives_the_moment_signs_of_its_ca_rotor() {
    let world = world_with_failed(508.0, 0);
    let t = trim::trim(&world, &hover());
    for (i, &(px, py, km)) in CA_ROTOR.iter().enumerate() {
        let m = moment_change(&world, &t.channels, i, 0.05);
        let motor = i + 1;
        assert_eq!(m.x.signum(), -py.signum(), "Motor{motor} roll: {m:?}");
        assert_eq!(m.z.signum(), km.signum(), "Motor{motor} yaw: {m:?}");
        if px == 0.0 {
            assert!(m.y.abs() < 0.03 * m.x.abs(), "Motor{motor} pitch: {m:?}");
        } else {
            assert_eq!(m.y.signum(), px.signum(), "Motor{motor} pitch: {m:?}");
        }
    }
}

/// ArduCopter's SERVOk drives MOT_k (AP_MotorsMatrix, hexa X): the channel airframes/
/// hexax.toml routes it to holds a rotor at MOT_k's angle (to 2 deg: Gazebo's front rotors sit
/// at -28.9 and +28.9 deg from the CG, the rear ones at +-149.0) whose yaw moment, when its
/// command rises, has the sign of MOT_k's yaw factor.
#[test]
fn each_ardupilot_motor_drives_the_rotor_at_its_angle_with_its_spin() {
    let world = world_with_failed(508.0, 0);
    let t = trim::trim(&world, &hover());
    let v = world.vehicle();
    let map = v.ardupilot.as_ref().expect("an ArduPilot map");
    for (k, &(angle_deg, yaw_factor)) in AP_HEXA_X.iter().enumerate() {
        let route = map
            .routes()
            .iter()
            .find(|r| r.servo_index == k)
            .unwrap_or_else(|| panic!("SERVO{} routed", k + 1));
        let rotor = v
            .propulsors
            .iter()
            .find(|p| p.channel == route.channel)
            .expect("a rotor on the channel");
        let at = rotor.position_b.y.atan2(rotor.position_b.x).to_degrees();
        assert!(
            (at - angle_deg).abs() < 2.0,
            "SERVO{}: rotor {} at {at:.1} deg, MOT_{} at {angle_deg}",
            k + 1,
            rotor.name,
            k + 1
        );
        let n = moment_change(&world, &t.channels, route.channel, 0.05).z;
        assert_eq!(n.signum(), yaw_factor, "SERVO{}: yaw moment {n}", k + 1);
    }
}

// ------------------------------------------------------------------------------------------
// One motor failed

/// The five-motor hover trim with `SIM_ENGINE_FAIL = fail` at 508 m.
fn five_motor_trim(fail: u32) -> (World, Trim) {
    let world = world_with_failed(508.0, fail);
    let t = trim::trim(&world, &hover());
    (world, t)
}

/// With PX4's motor 1 (right, CW) failed (`SIM_ENGINE_FAIL = 1`) the hover trim converges
/// with five unknowns (the dead channel is none, and stays at 0), every command in 0..1. It
/// is the static balance of the thrusts: for an ideal hexagon, roll minus twice yaw leaves
/// the opposite motor 2 (left, CCW) at zero thrust, and the four others then pair off on the
/// diagonals; so the trim holds motor 2 at 0 (idle, 100 rad/s) and its other four thrusts
/// solve the four balance equations with motor 2 at idle thrust, to 1e-4 relative (the
/// trim's residual is 3e-11).
#[test]
fn with_motor_1_failed_the_five_motor_hover_trim_is_the_thrust_balance() {
    let (world, t) = five_motor_trim(1);
    assert!(t.converged, "residual {}", t.residual);
    assert!(t.residual < trim::TOLERANCE);
    assert_eq!(t.trimmed_channels, vec![1, 2, 3, 4, 5]);
    assert_eq!(t.channels[0], 0.0);
    assert!(
        t.channels[..6].iter().all(|u| (0.0..=1.0).contains(u)),
        "{:?}",
        &t.channels[..6]
    );
    assert!(t.channels[1] < 0.01, "motor 2 at {}", t.channels[1]);
    let balance = thrust_balance(&world, 0, 1, thrust_n(&world, t.channels[1])).expect("solves");
    for (k, ch) in [2, 3, 4, 5].into_iter().enumerate() {
        let got = thrust_n(&world, t.channels[ch]);
        assert!(
            (got / balance[k] - 1.0).abs() < 1e-4,
            "motor {}: trim {got} N, balance {} N",
            ch + 1,
            balance[k]
        );
    }
}

/// Open loop from that trim, motor 1 dead, the hexa holds for 5 s: position within 1e-6 m,
/// tilt and heading within 1e-6 rad. Measured: 2.1e-10 m and 8.3e-10 rad; its hover
/// oscillation grows at +1.59 1/s (`sixdof linearize hexax --altitude 508 --param
/// SIM_ENGINE_FAIL=1`), so from the trim's 3e-11 residual the 1e-6 bounds are reached near
/// 10 s, not 5. The healthy hover's commands with motor 1 merely switched off roll it by
/// 0.54 rad within 0.2 s and tumble it within 0.5 s.
#[test]
fn the_five_motor_hover_trim_holds_open_loop_for_five_seconds() {
    let (mut world, t) = five_motor_trim(1);
    world.set_initial_state(t.state);
    world.settle_effectors(&t.channels, true);
    let p0 = world.state().position_e;
    let (mut drift, mut tilt) = (0.0f64, 0.0f64);
    while world.time_s() < 5.0 - 1e-9 {
        world.step(&t.channels, true);
        drift = drift.max((world.state().position_e - p0).norm());
        let e = world.aux().euler;
        tilt = tilt.max(e.phi_rad.abs().max(e.theta_rad.abs()).max(e.psi_rad.abs()));
    }
    eprintln!("five motors 5 s: drift {drift:.3e} m, tilt/heading {tilt:.3e} rad");
    assert!(world.stop().is_none(), "{:?}", world.stop());
    assert!(drift < 1e-6, "moved {drift} m");
    assert!(tilt < 1e-6, "tilted {tilt} rad");
}

/// With motor 4 (rear right, CCW) failed there is no hover with zero moments: the thrust
/// balance with its opposite motor 3 (front left, CW) at zero needs a negative thrust of
/// another rotor, and raising motor 3 only makes it more negative (Gazebo's rear rotors
/// sit 12.7 mm closer to the CG in x than the front ones, which tips the hexagon's balance the
/// wrong way for this pair). The trim says so: not converged, motor 3 at its 0 limit.
#[test]
fn with_motor_4_failed_no_hover_balances_the_moments() {
    let (world, t) = five_motor_trim(1 << 3);
    let at_zero = thrust_balance(&world, 3, 2, 0.0).expect("solves");
    let at_idle = thrust_balance(&world, 3, 2, thrust_n(&world, 0.0)).expect("solves");
    let lowest = |t: &[f64]| t.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(lowest(&at_zero) < 0.0, "{at_zero:?}");
    assert!(lowest(&at_idle) < lowest(&at_zero), "{at_idle:?}");
    assert!(!t.converged, "residual {}", t.residual);
    assert!(
        t.residual > 1e3 * trim::TOLERANCE,
        "residual {}",
        t.residual
    );
    assert!(
        t.at_limits.contains(&TrimLimit::Channel(2, 0.0)),
        "{:?}",
        t.at_limits
    );
}

// ------------------------------------------------------------------------------------------
// sixdof trim --param

fn sixdof(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(args)
        .output()
        .expect("run sixdof")
}

/// `sixdof trim hexax --param SIM_ENGINE_FAIL=1 --json` is the library's five-motor trim at
/// 588 m: converged, the parameter in the document, no channel 0 among the trimmed ones; the
/// written scenario carries `[params]`, so flying it fails the same motor (its world's
/// channel 0 is dead).
#[test]
fn trim_with_a_failed_motor_from_the_command_line() {
    let dir = std::env::temp_dir().join(format!("sixdof-hexa-param-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let written = dir.join("five.toml");
    let out = sixdof(&[
        "trim",
        "hexax",
        "--param",
        "SIM_ENGINE_FAIL=1",
        "--json",
        "--write-scenario",
        written.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(doc["converged"], true);
    assert_eq!(doc["params"]["SIM_ENGINE_FAIL"], 1.0);
    let channels: Vec<u64> = doc["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["channel"].as_u64().unwrap())
        .collect();
    assert_eq!(channels, vec![1, 2, 3, 4, 5]);
    let scenario = sixdof::sim::Scenario::load(&written).expect("the written scenario loads");
    std::fs::remove_dir_all(&dir).ok();
    let world = scenario.world();
    assert!(world.channel_dead(0) && !world.channel_dead(1));
}

/// A bad `--param` is bad input (exit 2) naming the option and what is wrong: an unknown
/// name, a mask with a bit beyond the six propulsors (SIM_ENGINE_FAIL <= 63), no `=`.
#[test]
fn trim_refuses_a_bad_param_by_name() {
    for (arg, says) in [
        ("SIM_NOPE=1", "unknown parameter `SIM_NOPE`"),
        (
            "SIM_ENGINE_FAIL=64",
            "SIM_ENGINE_FAIL = 64 is outside 0..63",
        ),
        ("SIM_ENGINE_FAIL", "a parameter is NAME=VALUE"),
    ] {
        let out = sixdof(&["trim", "hexax", "--param", arg]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--param {arg}: {err}");
        assert!(err.contains(says), "--param {arg}: {err}");
    }
}
