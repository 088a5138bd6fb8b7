//! The shipped airframes (`airframes/*.toml`): every one passes `sixdof check` and flies a
//! minute headless without diverging; each fixed wing holds level flight at the near-trim
//! controls written in its scenario (and its comments); the quadrotor hovers at the command
//! its rotor constants give and answers roll, pitch and yaw commands with the signs of PX4's
//! quad-X numbering; the surfaces answer the autopilot's commands with the documented signs;
//! the Ultra Stick takes off from a runway.
//!
//! Scenarios: `tests/scenarios/airframe_*.toml`.

mod common;

use sixdof::dynamics::{RigidBodyState, StateVector};
use sixdof::frames::{Vec3, quat_from_euler};
use sixdof::sim::solve::least_squares;
use sixdof::sim::{CHANNELS, ChannelCommands, Scenario, World};
use std::process::Command;

/// The airframes this file is about.
const SHIPPED: [&str; 5] = ["quadx", "plane", "aerosonde", "bizjet", "cessna172"];

/// Fly `world` for `seconds` with the scenario's schedule.
fn fly_for(scenario: &Scenario, world: &mut World, seconds: f64) {
    let steps = (seconds / scenario.config.dt_s).round() as u64;
    for _ in 0..steps {
        let cmd = scenario.commands_at(world.time_s());
        world.step(&cmd, scenario.config.armed);
    }
}

/// The scenario's world with servos and motors already at their commanded steady state, so a
/// trimmed start has no spin-up transient.
fn settled_world(scenario: &Scenario) -> World {
    let mut world = scenario.world();
    world.settle_effectors(&scenario.commands_at(0.0), scenario.config.armed);
    world
}

fn altitude_m(world: &World) -> f64 {
    world.aux().geodetic.alt_m
}

// ------------------------------------------------------------------------------------------
// 1. sixdof check and a minute headless

/// `sixdof check NAME` succeeds for every shipped airframe and reports the mass written in
/// its file (to the 4 decimals the report prints).
#[test]
fn every_shipped_airframe_passes_sixdof_check() {
    for name in SHIPPED {
        assert!(
            sixdof::airframe::builtin_names().contains(&name),
            "{name} is registered as a built-in airframe"
        );
        let out = Command::new(env!("CARGO_BIN_EXE_sixdof"))
            .args(["check", name])
            .output()
            .expect("run sixdof");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "check {name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let vehicle = sixdof::airframe::Vehicle::from_toml(
            name,
            sixdof::airframe::builtin(name).expect("text"),
        )
        .expect("builds");
        let mass_line = format!("mass: {:.4} kg", vehicle.mass.mass_kg);
        assert!(
            text.contains(&mass_line),
            "check {name} reports `{mass_line}`: {text}"
        );
    }
}

/// Fly an airframe's minute-long scenario (fixed wings at 1000 m near trim, the quad on its
/// skids at command 0) and check that it ends without a crash or a divergence, with a finite
/// state, near where it started: a fixed wing within `max_alt_change_m` of its start
/// altitude and 20 % of its start airspeed, the quad within 1 mm (resting on its skids at
/// idle thrust, 1.5 % of its weight). Returns (altitude change m, airspeed change m/s, roll
/// deg) at the end.
fn flies_a_minute(name: &str, file: &str, max_alt_change_m: f64) -> (f64, f64, f64) {
    let scenario = common::scenario(file);
    assert_eq!(scenario.config.airframe, name);
    assert!(scenario.config.duration_s >= 60.0);
    let mut world = scenario.world();
    let (alt0, tas0) = (altitude_m(&world), world.aux().aero.tas_mps);
    fly_for(&scenario, &mut world, scenario.config.duration_s);
    assert!(
        world.stop().is_none(),
        "{name}: stopped: {:?}",
        world.stop()
    );
    assert!(world.state().is_finite(), "{name}: state finite");
    let (alt, tas) = (altitude_m(&world), world.aux().aero.tas_mps);
    let roll = world.aux().euler.phi_rad.to_degrees();
    eprintln!(
        "{name}: 60 s: altitude {:+.3} m, airspeed {:+.3} m/s, roll {roll:.2} deg",
        alt - alt0,
        tas - tas0
    );
    assert!(
        (alt - alt0).abs() < max_alt_change_m,
        "{name}: altitude {alt0:.3} -> {alt:.3} m"
    );
    if tas0 > 0.0 {
        assert!(
            (tas / tas0 - 1.0).abs() < 0.2,
            "{name}: airspeed {tas0:.2} -> {tas:.2} m/s"
        );
    }
    (alt - alt0, tas - tas0, roll)
}

/// The quad rests on its skids for a minute, armed at command 0, and moves less than 1 mm
/// (the idle thrust, 4 x 0.058 N, unloads the 4 x 190 N/m skids by 0.3 mm).
#[test]
fn quadx_rests_on_its_skids_for_a_minute_at_idle() {
    flies_a_minute("quadx", "airframe_quadx_ground.toml", 1e-3);
}

/// The Ultra Stick cruises a minute from its near trim: within 5 m of its altitude (measured
/// 0.14 m; its modes are all stable: `sixdof trim plane --altitude 1000`, and UMN's own
/// linearisation, docs/airframe-data.md).
#[test]
fn plane_cruises_a_minute_from_its_trim() {
    flies_a_minute("plane", "airframe_plane_cruise.toml", 5.0);
}

/// The Aerosonde flies a minute from its near trim without diverging numerically, but it is
/// spirally unstable (the 2019 set's spiral pole +0.093 1/s at 1000 m, time to double
/// 7.4 s; `sixdof trim aerosonde --altitude 1000`): the 1e-4 rounding of the written trim
/// grows to a 35 deg bank and a 15 m loss of height by 60 s. Bound: 100 m and 20 % of
/// airspeed, a spiral, not a dive.
#[test]
fn aerosonde_flies_a_minute_from_its_trim_into_its_slow_spiral() {
    let (_, _, roll) = flies_a_minute("aerosonde", "airframe_aerosonde_cruise.toml", 100.0);
    assert!(roll.abs() < 60.0, "bank {roll} deg");
}

/// The business jet cruises a minute from its near trim: within 5 m of its altitude
/// (measured 0.02 m; its spiral mode is slow: +0.007 1/s, time to double about 100 s,
/// `sixdof trim bizjet --altitude 1000 --airspeed 98.5`).
#[test]
fn bizjet_cruises_a_minute_from_its_trim() {
    flies_a_minute("bizjet", "airframe_bizjet_cruise.toml", 5.0);
}

/// The Cessna cruises a minute from its near trim: within 5 m of its altitude (measured
/// 0.09 m; all its modes are stable: `sixdof trim cessna172 --altitude 1000`).
#[test]
fn cessna172_cruises_a_minute_from_its_trim() {
    flies_a_minute("cessna172", "airframe_cessna172_cruise.toml", 5.0);
}

// ------------------------------------------------------------------------------------------
// 2. Fixed-wing trim

/// How an airframe's channels map to aileron, elevator, throttle and rudder.
#[derive(Clone, Copy, Debug)]
enum Layout {
    /// PX4 1030_gazebo-classic_plane: ch2 rudder, ch4 throttle, ch5/ch6 left/right aileron
    /// (PX4 sends -a/+a for a roll demand a), ch7 elevator.
    Px4Plane,
    /// ArduPlane's SITL order: ch0 aileron, ch1 elevator, ch2 throttle, ch3 rudder.
    ArduPlane,
}

impl Layout {
    fn channels(self, elevator: f64, throttle: f64, aileron: f64, rudder: f64) -> ChannelCommands {
        let mut ch = [0.0; CHANNELS];
        match self {
            Layout::Px4Plane => {
                ch[2] = rudder;
                ch[4] = throttle;
                ch[5] = -aileron;
                ch[6] = aileron;
                ch[7] = elevator;
            }
            Layout::ArduPlane => {
                ch[0] = aileron;
                ch[1] = elevator;
                ch[2] = throttle;
                ch[3] = rudder;
            }
        }
        ch
    }

    /// (elevator, throttle, aileron, rudder) of a channel set.
    fn controls(self, ch: &ChannelCommands) -> [f64; 4] {
        match self {
            Layout::Px4Plane => [ch[7], ch[4], 0.5 * (ch[6] - ch[5]), ch[2]],
            Layout::ArduPlane => [ch[1], ch[2], ch[0], ch[3]],
        }
    }
}

/// A level, wings-level, straight trim.
#[derive(Clone, Copy, Debug)]
struct Trim {
    alpha_deg: f64,
    beta_deg: f64,
    /// elevator, throttle, aileron, rudder (normalised commands).
    controls: [f64; 4],
    residual: f64,
}

/// Body -> NED for flat-Earth level flight with pitch = alpha and heading `psi`: the flight
/// path is horizontal for any sideslip when the wings are level.
fn level_state(world: &World, tas: f64, alpha: f64, beta: f64, psi: f64) -> RigidBodyState {
    let x0 = world.state();
    RigidBodyState {
        position_e: x0.position_e,
        velocity_b: tas
            * Vec3::new(
                alpha.cos() * beta.cos(),
                beta.sin(),
                alpha.sin() * beta.cos(),
            ),
        attitude: quat_from_euler(0.0, alpha, psi),
        omega_b: Vec3::zeros(),
    }
}

/// Residual of the six force and moment equations: body accelerations (m/s^2) and angular
/// accelerations (rad/s^2).
fn accelerations(d: &StateVector) -> [f64; 6] {
    [d[3], d[4], d[5], d[10], d[11], d[12]]
}

/// Solve for alpha, beta, elevator, throttle, aileron and rudder that zero all six body
/// accelerations at the scenario's start airspeed and altitude (flat Earth, still air), with
/// the effectors at steady state: a damped least-squares search from a generic start.
fn trim(scenario: &Scenario, layout: Layout) -> Trim {
    let world = scenario.world();
    let tas = scenario.config.initial.airspeed_mps.expect("airspeed");
    let psi = scenario.config.initial.euler_deg[2].to_radians();
    let residual = |z: &[f64]| -> Vec<f64> {
        let x = level_state(&world, tas, z[0], z[1], psi);
        let ch = layout.channels(z[2], z[3], z[4], z[5]);
        accelerations(&world.steady_derivative(&x, &ch, true)).to_vec()
    };
    let s = least_squares(
        residual,
        &[0.05, 0.0, 0.0, 0.5, 0.0, 0.0],
        &[-0.3, -0.2, -1.0, 0.0, -1.0, -1.0],
        &[0.3, 0.2, 1.0, 1.0, 1.0, 1.0],
        1e-10,
        200,
    );
    Trim {
        alpha_deg: s.x[0].to_degrees(),
        beta_deg: s.x[1].to_degrees(),
        controls: [s.x[2], s.x[3], s.x[4], s.x[5]],
        residual: s.residual_norm,
    }
}

const FIXED_WINGS: [(&str, &str, Layout); 4] = [
    ("plane", "airframe_plane_cruise.toml", Layout::Px4Plane),
    (
        "aerosonde",
        "airframe_aerosonde_cruise.toml",
        Layout::ArduPlane,
    ),
    ("bizjet", "airframe_bizjet_cruise.toml", Layout::ArduPlane),
    (
        "cessna172",
        "airframe_cessna172_cruise.toml",
        Layout::ArduPlane,
    ),
];

/// The near-trim numbers written in each cruise scenario (and in the airframe's comments) are
/// a trim of the model: a least-squares search from a generic start finds all six body
/// accelerations below 1e-8 and lands within rounding of the written values (alpha and beta
/// written to 0.001 deg, controls to 1e-4; tolerance twice that, the rounding plus the
/// solver's convergence).
#[test]
fn cruise_scenarios_start_at_a_trim_of_the_model() {
    let mut failures = Vec::new();
    for (name, file, layout) in FIXED_WINGS {
        let scenario = common::scenario(file);
        let t = trim(&scenario, layout);
        let ic = &scenario.config.initial;
        let written = layout.controls(&scenario.commands_at(0.0));
        let found = format!(
            "{name}: trim alpha {:.3} deg, beta {:.3} deg, elevator {:.4}, throttle {:.4}, aileron {:.4}, rudder {:.4} (residual {:.1e})",
            t.alpha_deg,
            t.beta_deg,
            t.controls[0],
            t.controls[1],
            t.controls[2],
            t.controls[3],
            t.residual
        );
        eprintln!("{found}");
        let ok = t.residual < 1e-8
            && (ic.alpha_deg - t.alpha_deg).abs() < 2e-3
            && (ic.beta_deg - t.beta_deg).abs() < 2e-3
            && (ic.euler_deg[1] - t.alpha_deg).abs() < 2e-3
            && written
                .iter()
                .zip(t.controls)
                .all(|(w, f)| (w - f).abs() < 2e-4);
        if !ok {
            failures.push(format!("written {written:?}; {found}"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// At its written near-trim controls each fixed wing holds its altitude within 1 m and its
/// airspeed within 0.5 m/s over 10 s of level cruise, servos and motors settled at the start.
/// Measured: 0.02-0.05 m, from the rounding of the written numbers to 1e-4; an elevator
/// command off by 0.01 instead climbs 1.9 m (Aerosonde) to 17 m (bizjet) in those 10 s.
#[test]
fn fixed_wings_hold_level_flight_for_ten_seconds_at_their_trim() {
    for (name, file, _) in FIXED_WINGS {
        let scenario = common::scenario(file);
        let mut world = settled_world(&scenario);
        let (alt0, tas0) = (altitude_m(&world), world.aux().aero.tas_mps);
        fly_for(&scenario, &mut world, 10.0);
        let (alt, tas) = (altitude_m(&world), world.aux().aero.tas_mps);
        eprintln!(
            "{name}: 10 s: altitude {:+.3} m, airspeed {:+.3} m/s, roll {:.3} deg",
            alt - alt0,
            tas - tas0,
            world.aux().euler.phi_rad.to_degrees()
        );
        assert!(world.stop().is_none());
        assert!((alt - alt0).abs() < 1.0, "{name}: {alt0} -> {alt} m");
        assert!((tas - tas0).abs() < 0.5, "{name}: {tas0} -> {tas} m/s");
    }
}

/// A positive roll, pitch and yaw command on each fixed wing's channels (as its comments
/// document: PX4's left/right ailerons -a/+a, elevator +, rudder +; ArduPlane order aileron +,
/// elevator +, rudder +) accelerates it about body x, y and z the positive way (roll right,
/// nose up, nose right) from its trim; the roll and pitch commands each by more than their
/// cross-coupling into the other axes. Not so the rudder: its side force acts on a fin above
/// the CG and rolls the aircraft the other way, which on the Cessna (aero reference 0.55 m
/// above the CG, Cl_dr 0.0147) outweighs its yaw acceleration. Evaluated with the servos at
/// steady state, 0.1 of full command.
#[test]
fn positive_surface_commands_give_positive_body_moments() {
    for (name, file, layout) in FIXED_WINGS {
        let scenario = common::scenario(file);
        let world = scenario.world();
        let x = *world.state();
        let trim_ch = scenario.commands_at(0.0);
        let [e, t, a, r] = layout.controls(&trim_ch);
        let base = accelerations(&world.steady_derivative(&x, &trim_ch, true));
        let commands = [
            layout.channels(e, t, a + 0.1, r),
            layout.channels(e + 0.1, t, a, r),
            layout.channels(e, t, a, r + 0.1),
        ];
        for (axis, ch) in commands.iter().enumerate() {
            let d = accelerations(&world.steady_derivative(&x, ch, true));
            let dw = [d[3] - base[3], d[4] - base[4], d[5] - base[5]];
            assert!(
                dw[axis] > 0.0,
                "{name}: axis {axis}: angular acceleration change {dw:?}"
            );
            if axis < 2 {
                assert!(
                    (0..3).all(|k| k == axis || dw[k].abs() < dw[axis]),
                    "{name}: axis {axis} dominates: {dw:?}"
                );
            }
        }
    }
}

// ------------------------------------------------------------------------------------------
// 3. quadx

/// Hover command from the rotor constants of airframes/quadx.toml (Gazebo iris.sdf.jinja),
/// with the rotor's density ratio sigma = rho / rho0 (src/propulsion/rotor.rs):
/// w = sqrt(m g / (4 sigma kF)), u = (w - 100) / 1000.
fn quadx_hover_command(world: &World) -> f64 {
    let m = world.vehicle().mass.mass_kg;
    let g = world.aux().gravity_mps2;
    let sigma = world.aux().air.density_kgpm3 / sixdof::atmosphere::RHO0_KGPM3;
    let w = (m * g / (4.0 * sigma * 5.84e-6)).sqrt();
    (w - 100.0) / 1000.0
}

/// With all four motors at the hover command computed from the constants (0.7267 at the
/// scenario's 508 m: Gazebo's motor model, which has no density, gives 0.7067 for 1.55 kg,
/// which is ours at sea level, docs/airframe-data.md, quadx; 1 / sqrt(sigma) = 1.0248 at
/// 508 m), the vertical acceleration is zero to 1e-9 m/s^2 (the thrust balances the weight
/// exactly; what is left is rounding). The scenario's written commands are the trim's (to
/// their 6 decimals), whose mean is that command to 1e-4 (front and rear differ by 0.4 % to
/// balance the CG's 0.48 mm offset from the rotors' centre).
#[test]
fn quadx_hovers_at_the_command_its_rotor_constants_give() {
    let scenario = common::scenario("airframe_quadx_hover.toml");
    let world = scenario.world();
    let u = quadx_hover_command(&world);
    assert!((u - 0.7267).abs() < 5e-4, "hover command {u}");
    let mut ch = [0.0; CHANNELS];
    ch[..4].fill(u);
    let d = world.steady_derivative(world.state(), &ch, true);
    assert!(d[5].abs() < 1e-9, "w_dot {} m/s^2", d[5]);

    let trim = sixdof::sim::trim::trim(
        &world,
        &sixdof::sim::trim::TrimRequest {
            airspeed_mps: None,
            climb_rad: 0.0,
            turn_rate_rps: 0.0,
            heading_rad: 0.0,
        },
    );
    assert!(trim.converged);
    let written = scenario.commands_at(0.0);
    for (c, (w, t)) in written.iter().zip(&trim.channels).take(4).enumerate() {
        assert!((w - t).abs() < 5e-7, "motor {c}: written {w} trim {t}");
    }
    let mean = written[..4].iter().sum::<f64>() / 4.0;
    assert!((mean - u).abs() < 1e-4, "mean {mean} vs {u}");
}

/// The scenario that says it hovers, hovers: open loop at the trimmed commands, the height
/// stays within 1 mm and the tilt within 0.01 rad (0.57 deg) over its 10 s, about 5x and 3x
/// what is seen (0.21 mm, 0.0035 rad at 9 s). Without a rate loop the hover is an unstable
/// equilibrium and a pitch oscillation grows from rounding; a real imbalance (1e-3 of one
/// motor's command) tilts it by tens of degrees within those 10 s.
#[test]
fn quadx_hover_scenario_holds_height_and_attitude_open_loop() {
    let scenario = common::scenario("airframe_quadx_hover.toml");
    let mut world = settled_world(&scenario);
    let alt0 = altitude_m(&world);
    let (mut worst_dh, mut worst_tilt) = (0.0f64, 0.0f64);
    while world.time_s() < scenario.config.duration_s - 1e-9 {
        fly_for(&scenario, &mut world, 0.1);
        worst_dh = worst_dh.max((altitude_m(&world) - alt0).abs());
        let e = world.aux().euler;
        worst_tilt = worst_tilt.max(e.phi_rad.abs().max(e.theta_rad.abs()));
    }
    assert!(world.stop().is_none(), "{:?}", world.stop());
    assert!(worst_dh < 1e-3, "height moved {worst_dh} m");
    assert!(worst_tilt < 0.01, "tilted {worst_tilt} rad");
}

/// Angular acceleration change (p_dot, q_dot, r_dot) when motor `m` (PX4 motor numbers 1..4 =
/// channels 0..3) gets `du` added to the hover command, for each `(m, du)`; rotors at steady
/// speed. Also returns the hover speed, rad/s.
fn quadx_response(changes: &[(usize, f64)]) -> ([f64; 3], f64) {
    let scenario = common::scenario("airframe_quadx_hover.toml");
    let world = scenario.world();
    let u = quadx_hover_command(&world);
    let mut ch = [0.0; CHANNELS];
    ch[..4].fill(u);
    let base = accelerations(&world.steady_derivative(world.state(), &ch, true));
    for (m, du) in changes {
        ch[m - 1] += du;
    }
    let d = accelerations(&world.steady_derivative(world.state(), &ch, true));
    (
        [d[3] - base[3], d[4] - base[4], d[5] - base[5]],
        100.0 + 1000.0 * u,
    )
}

/// PX4 quad-X: motors 2 (rear left) and 3 (front left) are the left side; raising them rolls
/// right (+p_dot), with pitch and yaw below 5 % of it (the front and rear rotors sit 1 mm
/// off symmetric in x about the CG, and a CCW/CW pair cancels in yaw).
#[test]
fn quadx_left_motors_roll_it_right() {
    let ([p, q, r], _) = quadx_response(&[(2, 0.05), (3, 0.05)]);
    assert!(p > 0.0, "p_dot {p}");
    assert!(q.abs() < 0.05 * p && r.abs() < 0.05 * p, "{p} {q} {r}");
}

/// Motors 1 (front right) and 3 (front left) are the front; raising them pitches up
/// (+q_dot), roll and yaw below 5 % of it.
#[test]
fn quadx_front_motors_pitch_it_up() {
    let ([p, q, r], _) = quadx_response(&[(1, 0.05), (3, 0.05)]);
    assert!(q > 0.0, "q_dot {q}");
    assert!(p.abs() < 0.05 * q && r.abs() < 0.05 * q, "{p} {q} {r}");
}

/// Motors 1 and 2 turn CCW seen from above; their reaction torque twists the airframe
/// clockwise seen from above, which is +r (nose right) about body z (down): src/propulsion/mod.rs,
/// and PX4's CA_ROTORn_KM > 0 for CCW rotors. A PX4-style yaw command (1 + 2 up, 3 + 4 down,
/// 0.05 each) yaws right with r_dot = kM (dT_up + dT_down) 2 / Izz, dT from sigma kF w^2 at
/// w = w_hover +- 50 rad/s, to 1 % (the product of inertia Ixz = -2.9e-5 couples 0.05 %).
/// Its roll coupling is the Iris's own: the front arms reach 0.22 m sideways, the rear ones
/// 0.20 m, so the thrust changes leave a rolling moment of 0.02 m x (dT_up + dT_down), a
/// third of the yaw acceleration; pitch stays below 5 %.
#[test]
fn quadx_ccw_motors_yaw_it_right() {
    let ([p, q, r], w) = quadx_response(&[(1, 0.05), (2, 0.05), (3, -0.05), (4, -0.05)]);
    assert!(r > 0.0, "r_dot {r}");
    let world = common::scenario("airframe_quadx_hover.toml").world();
    let kf = 5.84e-6 * world.aux().air.density_kgpm3 / sixdof::atmosphere::RHO0_KGPM3;
    let dt_sum = kf * ((w + 50.0).powi(2) - w * w) + kf * (w * w - (w - 50.0).powi(2));
    let expected = 2.0 * 0.06 * dt_sum / 0.057590;
    assert!((r / expected - 1.0).abs() < 0.01, "{r} vs {expected}");
    let roll = -0.02 * dt_sum / 0.030062;
    assert!((p / roll - 1.0).abs() < 0.05, "p_dot {p} vs {roll}");
    assert!(q.abs() < 0.05 * r, "{p} {q} {r}");
}

// ------------------------------------------------------------------------------------------
// 4. Take-off

/// The Ultra Stick from rest on the runway at full throttle, elevator at PX4 +0.2 (5 deg
/// trailing edge up), leaves the ground (no contact carries load for 1 s) within 4 s and
/// 30 m: a 2 kg trainer with T/W 0.74 (UMN's 240 W shaft power at full throttle, 14.2 N
/// static, 10.5 N at 12 m/s) accelerates at 4-7 m/s^2 less drag and rolling friction and
/// flies at about 12 m/s (CL 0.75 at its 8 deg ground attitude), so it needs 15-25 m
/// (measured: 22 m, 2.7 s, 14.8 m/s); R/C trainers of its class take off in 10-30 m.
#[test]
fn plane_takes_off_from_the_runway_at_full_throttle() {
    let scenario = common::scenario("airframe_plane_takeoff.toml");
    let mut world = scenario.world();
    assert!(
        world.ground_contact().weight_on_wheels,
        "starts on its wheels"
    );
    let north0 = world.aux().ned_from_home_m.x;
    let mut airborne_since: Option<(f64, f64, f64)> = None;
    let mut liftoff = None;
    while world.time_s() < scenario.config.duration_s {
        let cmd = scenario.commands_at(world.time_s());
        world.step(&cmd, scenario.config.armed);
        assert!(world.stop().is_none(), "{:?}", world.stop());
        let aux = world.aux();
        if world.ground_contact().weight_on_wheels {
            airborne_since = None;
        } else if airborne_since.is_none() {
            airborne_since = Some((
                world.time_s(),
                aux.ned_from_home_m.x - north0,
                aux.aero.tas_mps,
            ));
        }
        if let Some((t, d, v)) = airborne_since
            && world.time_s() - t >= 1.0
        {
            liftoff = Some((t, d, v));
            break;
        }
    }
    let (t, d, v) = liftoff.expect("lifted off");
    eprintln!("plane: lift-off at t = {t:.2} s, {d:.1} m, {v:.2} m/s");
    assert!(t < 4.0 && d < 30.0, "lift-off at {t} s, {d} m");
}

/// On the ground a positive rudder command (yaw right) turns the aircraft right: the
/// Cessna's nose wheel steers with the rudder channel (+10 deg = right), the Ultra Stick's
/// tailwheel the other way round (max_steer_deg -30: the tail swings left, the nose right).
/// Taxiing from rest at part throttle with rudder +0.5 for 5 s, each turns right
/// by more than 10 deg (measured 16-30 deg and 240-260 deg, with the propeller speed
/// quasi-static or integrated) with a positive yaw rate.
#[test]
fn positive_rudder_steers_right_on_the_ground() {
    for (name, throttle_ch, rudder_ch, throttle) in
        [("plane", 4, 2, 0.35), ("cessna172", 2, 3, 0.5)]
    {
        let text = format!(
            "airframe = \"{name}\"\nduration_s = 5.0\n[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 0.0\non_ground = true\n"
        );
        let scenario =
            Scenario::from_toml("taxi", &text, std::path::Path::new(".")).expect("scenario");
        let mut world = scenario.world();
        let mut ch = [0.0; CHANNELS];
        ch[throttle_ch] = throttle;
        ch[rudder_ch] = 0.5;
        // heading change, unwrapped step by step (the Ultra Stick turns through 150 deg)
        let mut turned = 0.0;
        let mut psi = world.aux().euler.psi_rad;
        for _ in 0..scenario.steps() {
            world.step(&ch, true);
            let now = world.aux().euler.psi_rad;
            turned += (now - psi + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            psi = now;
        }
        let aux = world.aux();
        eprintln!("{name}: turned {:.1} deg", turned.to_degrees());
        assert!(
            world.stop().is_none() && world.ground_contact().weight_on_wheels,
            "{name}: taxiing"
        );
        assert!(
            turned.to_degrees() > 10.0 && aux.omega_earth_b.z > 0.0,
            "{name}: turned {} deg, yaw rate {}",
            turned.to_degrees(),
            aux.omega_earth_b.z
        );
    }
}
