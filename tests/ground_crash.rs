//! Crashes and bad numbers in ground contact (src/ground/) at the pure-model level: a sink
//! rate beyond the limit and a CG below the ground are crashes; a NaN or infinite input
//! gives a finite zero output marked invalid, and no panic.
//!
//! The body is integrated with the crate's equations of motion (flat, non-rotating
//! Earth, constant gravity) and RK4 at 250 Hz, the friction state advanced once per
//! step, as the world does; the vehicles (an Iris-like quad on four skids, a 2.5 kg
//! tricycle-gear trainer) are those of tests/common/ground_fixtures.rs, with every
//! stiffness and damping the model's default (2 cm static compression, damping ratio
//! 0.8), so these tests also check the defaults.

mod common;

use common::ground_fixtures::{DT, G, PLANE, QUAD, Sim, build, plane_mass, quad_mass};
use sixdof::dynamics::RigidBodyState;
use sixdof::dynamics::eom::Wrench;
use sixdof::frames::{Vec3, quat_from_euler};
use sixdof::ground::{self, CrashReason, GroundCommands, GroundState};

/// Crash detection: landing at 10 m/s sink rate (beyond the 3.048 m/s limit) is reported at
/// the first contact, naming a contact; at 1 m/s nothing is reported while it lands and
/// settles (3 s). A CG below the ground is a crash of its own.
#[test]
fn a_10_mps_vertical_impact_is_a_crash_and_1_mps_is_not() {
    let land = |sink: f64| {
        let m = quad_mass();
        let model = build(QUAD, &m);
        let x = RigidBodyState {
            position_e: Vec3::new(0.0, 0.0, -0.101),
            velocity_b: Vec3::new(0.0, 0.0, sink),
            attitude: quat_from_euler(0.0, 0.0, 0.0),
            omega_b: Vec3::zeros(),
        };
        let mut sim = Sim::new(m, model, x);
        for i in 0..(3.0 / DT) as usize {
            let out = sim.step();
            if let Some(reason) = sim.model.impact(&out) {
                return Some((i, reason, sim.model.crash_message(&reason)));
            }
        }
        None
    };
    let crash = land(10.0).expect("10 m/s is a crash");
    eprintln!("10 m/s: step {} {:?}: {}", crash.0, crash.1, crash.2);
    assert!(crash.0 <= 1, "reported at step {}", crash.0);
    assert!(
        matches!(crash.1, CrashReason::SinkRate { sink_rate_mps, .. } if sink_rate_mps >= 10.0)
    );
    assert!(crash.2.contains("sinking"));
    assert!(land(1.0).is_none());

    let model = build(QUAD, &quad_mass());
    let mut input = model.rest_pose(1.5, G).unwrap().input(0.0, 0.0, 0.0, 0.0);
    input.position_ned_m.z = 0.01;
    let out = ground::forces(
        &model,
        &GroundState::default(),
        &input,
        &GroundCommands::default(),
    );
    assert!(matches!(
        model.impact(&out),
        Some(CrashReason::BelowGround { .. })
    ));
}

/// Bad numbers: a NaN or infinity anywhere in the input gives a zero, finite output marked
/// invalid (never a panic), is reported as a non-finite crash, and leaves the friction
/// state unchanged; NaN commands count as 0.
#[test]
fn a_nan_input_gives_a_finite_zero_output_and_no_panic() {
    let model = build(PLANE, &plane_mass());
    let good = model.rest_pose(2.5, G).unwrap().input(0.0, 0.0, 0.0, 0.0);
    let state = GroundState::anchored_at(&model, &good);
    let mut bad_inputs = Vec::new();
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut i = good;
        i.position_ned_m.z = v;
        bad_inputs.push(i);
        let mut i = good;
        i.velocity_b.x = v;
        bad_inputs.push(i);
        let mut i = good;
        i.omega_b.y = v;
        bad_inputs.push(i);
        let mut i = good;
        i.ground_down_m = v;
        bad_inputs.push(i);
        let mut i = good;
        i.attitude = sixdof::frames::quat_from_wxyz([v, 0.0, 0.0, 0.0]);
        bad_inputs.push(i);
    }
    let cmd = GroundCommands::uniform(0.0, 0.0);
    for input in &bad_inputs {
        let out = ground::forces(&model, &state, input, &cmd);
        assert!(!out.valid);
        assert_eq!(out.wrench, Wrench::default());
        assert_eq!(model.impact(&out), Some(CrashReason::NonFinite));
        let mut s = state;
        s.update(&model, input, &cmd);
        assert_eq!(s, state);
        assert_eq!(
            GroundState::anchored_at(&model, input),
            GroundState::default()
        );
    }
    // NaN commands: finite output, as with zero commands
    let nan_cmd = GroundCommands::uniform(f64::NAN, f64::NAN);
    let out = ground::forces(&model, &state, &good, &nan_cmd);
    assert!(out.valid);
    assert_eq!(out, ground::forces(&model, &state, &good, &cmd));
    let channels = [f64::NAN; 16];
    assert_eq!(model.commands(&channels), GroundCommands::default());
    // a huge but finite input overflows to infinity inside: still zero and invalid
    let mut huge = good;
    huge.position_ned_m.z = 1e308;
    let out = ground::forces(&model, &state, &huge, &cmd);
    assert!(!out.valid && out.wrench == Wrench::default());
}
