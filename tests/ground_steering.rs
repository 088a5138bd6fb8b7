//! Ground contact (src/ground/) at the pure-model level: nose-wheel steering turns the
//! rolling direction, at the kinematic (Ackermann) yaw rate.
//!
//! The body is integrated with the crate's equations of motion (flat, non-rotating
//! Earth, constant gravity) and RK4 at 250 Hz, the friction state advanced once per
//! step, as the world does; the vehicles (an Iris-like quad on four skids, a 2.5 kg
//! tricycle-gear trainer) are those of tests/common/ground_fixtures.rs, with every
//! stiffness and damping the model's default (2 cm static compression, damping ratio
//! 0.8), so these tests also check the defaults.

mod common;

use common::ground_fixtures::{DT, G, PLANE, Sim, build, plane_mass};
use sixdof::frames::Vec3;
use sixdof::ground::{self, GroundCommands, GroundState};

/// Nose-wheel steering: the friction of a steered wheel acts across its steered rolling
/// direction. Pure: a nose wheel rolling straight ahead at 2 m/s and steered right
/// (command +1, 30 deg) is pushed to the right. Dynamic: steered +0.5 (15 deg) at 2 m/s
/// the trainer turns right at the kinematic (Ackermann) yaw rate r = V tan(delta) / L,
/// V the speed of the main-axle midpoint and L = 0.40 m the wheelbase, within 3 % (the
/// bristles' elastic slip); steered -0.5 it turns left as fast.
#[test]
fn steering_turns_the_rolling_direction() {
    let m = plane_mass();
    let model = build(PLANE, &m);
    let pose = model.rest_pose(m.mass_kg, G).unwrap();
    let mut input = pose.input(0.0, 0.0, 0.0, 0.0);
    input.velocity_b = input
        .attitude
        .inverse_transform_vector(&Vec3::new(2.0, 0.0, 0.0));
    let state = GroundState::anchored_at(&model, &input);
    let mut cmd = GroundCommands::default();
    cmd.steer[0] = 1.0;
    let out = ground::forces(&model, &state, &input, &cmd);
    assert!(
        out.contacts[0].friction_ned_n.y > 0.0,
        "{:?}",
        out.contacts[0].friction_ned_n
    );
    // the mains are not steerable: their friction is along -x only
    assert!(out.contacts[1].friction_ned_n.y.abs() < 1e-12);

    for sense in [1.0, -1.0] {
        let (mut sim, _) = Sim::at_rest(plane_mass(), build(PLANE, &plane_mass()), 0.0);
        sim.x.velocity_b = sim
            .x
            .attitude
            .inverse_transform_vector(&Vec3::new(2.0, 0.0, 0.0));
        let mut channels = [0.0; 16];
        channels[3] = 0.5 * sense;
        sim.cmd = sim.model.commands(&channels);
        for _ in 0..(1.5 / DT) as usize {
            sim.step();
        }
        let r = (sim.x.attitude * sim.x.omega_b).z;
        let main_mid_b = Vec3::new(-0.05, 0.0, 0.17);
        let v_main = sim.x.attitude * (sim.x.velocity_b + sim.x.omega_b.cross(&main_mid_b));
        let expected = sense * v_main.xy().norm() * 15f64.to_radians().tan() / 0.40;
        eprintln!("steer {sense}: yaw rate {r} rad/s vs kinematic {expected}");
        assert!(
            (r / expected - 1.0).abs() < 0.03,
            "yaw rate {r} vs {expected}"
        );
    }
}
