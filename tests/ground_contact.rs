//! Ground contact (src/ground/) at the pure-model level, made and broken: the quad dropped
//! onto its skids settles without bouncing forever, the trainer lifts off where the energy
//! balance of its take-off roll says, and lands, rolls straight and stops.
//!
//! The body is integrated with the crate's equations of motion (flat, non-rotating
//! Earth, constant gravity) and RK4 at 250 Hz, the friction state advanced once per
//! step, as the world does; the vehicles (an Iris-like quad on four skids, a 2.5 kg
//! tricycle-gear trainer) are those of tests/common/ground_fixtures.rs, with every
//! stiffness and damping the model's default (2 cm static compression, damping ratio
//! 0.8), so these tests also check the defaults.

mod common;

use common::ground_fixtures::{
    DT, G, PLANE, QUAD, Sim, build, input_of, plane_mass, quad_mass, std_dev,
};
use sixdof::dynamics::RigidBodyState;
use sixdof::dynamics::eom;
use sixdof::frames::{Vec3, euler_from_quat, quat_from_euler};
use sixdof::ground::{self, GroundCommands};

/// Dropped from 0.5 m (legs 0.5 m above the ground, touching at 3.13 m/s), the quad lands
/// and settles: mechanical energy never increases (damping, friction and the no-pull clamp
/// only dissipate; 1e-6 J allows for RK4's truncation error during the 0.1 s impact), the
/// rebound stays below 1 cm (damping ratio 0.8: restitution ~exp(-pi zeta / sqrt(1 -
/// zeta^2)) = 0.015), and after 3 s it is at its rest height within 1 um, at rest, with an
/// accelerometer spread below 0.001 m/s^2 over the next 10 s.
#[test]
fn quad_dropped_from_half_a_metre_settles_without_bouncing_forever() {
    let m = quad_mass();
    let model = build(QUAD, &m);
    let rest = model.rest_pose(m.mass_kg, G).unwrap();
    let x = RigidBodyState {
        position_e: Vec3::new(0.0, 0.0, -(0.1 + 0.5)),
        velocity_b: Vec3::zeros(),
        attitude: quat_from_euler(0.0, 0.0, 0.0),
        omega_b: Vec3::zeros(),
    };
    let mut sim = Sim::new(m, model, x);
    let mut energy = sim.energy(&sim.output());
    let mut touched = false;
    let mut compressed = false;
    let mut rebound_m: f64 = 0.0;
    let mut max_rise_j: f64 = 0.0;
    for _ in 0..(3.0 / DT) as usize {
        let out = sim.step();
        let e = sim.energy(&out);
        max_rise_j = max_rise_j.max(e - energy);
        energy = e;
        touched |= out.weight_on_wheels;
        // after the first compression (the CG moving up again), how high does it come?
        compressed |= touched && sim.velocity_ned().z < 0.0;
        if compressed {
            rebound_m = rebound_m.max(out.height_agl_m - rest.height_agl_m);
        }
    }
    assert!(touched && compressed);
    assert!(max_rise_j < 1e-6, "energy rose by {max_rise_j} J in a step");
    assert!(rebound_m < 0.01, "rebound {rebound_m} m above rest");
    let out = sim.output();
    assert!((out.height_agl_m - rest.height_agl_m).abs() < 1e-6);
    assert!(sim.x.velocity_b.norm() < 1e-4);
    let mut sf = Vec::new();
    for _ in 0..(10.0 / DT) as usize {
        sf.push(sim.step().wrench.force_b / sim.mass.mass_kg);
    }
    let spread = std_dev(&sf);
    eprintln!("drop: rebound {rebound_m:e} m, energy rise {max_rise_j:e} J, sf std {spread:?}");
    assert!(spread.max() < 1e-3, "{spread:?}");
}

/// A take-off roll at the pure-model level: the trainer pushed along the runway by a
/// constant thrust T = W / 2 (full throttle of a small electric trainer) with a lift
/// L = W (V / V_lof)^2 (V_lof = 10 m/s) acting at the CG. The wheels unload as L grows and
/// the last one leaves the ground at V_lof, after the distance of the energy balance
/// m V dV/ds = T - mu_r (W - L):  s = ln(1 + B V_lof^2 / A) / (2 B) with
/// A = (T - mu_r W) / m, B = mu_r W / (m V_lof^2), i.e. 10.3 m; within 3 % (the struts
/// extend by their 2 cm compression before the wheels leave, the pitch transient).
#[test]
fn a_take_off_roll_lifts_off_where_the_energy_balance_says() {
    let m = plane_mass();
    let model = build(PLANE, &m);
    let (mut sim, _) = Sim::at_rest(m, model, 0.0);
    let w = m.mass_kg * G;
    let (thrust, v_lof, mu_r) = (0.5 * w, 10.0, 0.02);
    let mut lift_off_m = None;
    let x0 = sim.x.position_e.x;
    for _ in 0..(10.0 / DT) as usize {
        let (model, ground, cmd, mass, g) = (
            &sim.model,
            &sim.ground,
            &sim.cmd,
            &sim.mass,
            sim.gravity_ned,
        );
        let t = sim.steps as f64 * DT;
        let x1 = sim.integrator.step(t, &sim.x.to_vector(), DT, |_, xv| {
            let s = RigidBodyState::from_vector(xv);
            let v = (s.attitude * s.velocity_b).x;
            let push_ned = Vec3::new(thrust, 0.0, -w * (v / v_lof).powi(2));
            let mut wrench = ground::forces(model, ground, &input_of(&s), cmd).wrench;
            wrench.force_b += s.attitude.inverse_transform_vector(&push_ned);
            eom::derivative(&s, &wrench, mass, &g, &Vec3::zeros())
        });
        sim.x = RigidBodyState::from_vector(&x1);
        sim.steps += 1;
        sim.ground.update(&sim.model, &input_of(&sim.x), &sim.cmd);
        if !sim.output().weight_on_wheels {
            lift_off_m = Some((sim.x.position_e.x - x0, sim.velocity_ned().x));
            break;
        }
    }
    let (s, v) = lift_off_m.expect("lifts off");
    let a = (thrust - mu_r * w) / m.mass_kg;
    let b = mu_r * w / (m.mass_kg * v_lof * v_lof);
    let expected = (1.0 + b * v_lof * v_lof / a).ln() / (2.0 * b);
    eprintln!("take-off: lift-off after {s} m at {v} m/s, energy balance {expected} m");
    assert!((s / expected - 1.0).abs() < 0.03, "lift-off after {s} m");
    assert!((v / v_lof - 1.0).abs() < 0.03, "lift-off at {v} m/s");
}

/// A landing at the pure-model level: the trainer touches down main wheels first (pitch
/// +4 deg) at 12 m/s with a 1 m/s sink rate, lift L = W (V / 12.5 m/s)^2 fading as it
/// slows; after 1 s the brakes go on. Nothing is reported as a crash (1 m/s < 3.048 m/s),
/// it stays on the ground after the touchdown (hops < 1 cm), the nose wheel comes down
/// (all three wheels loaded), it rolls straight (symmetric: heading and lateral offset
/// stay zero to 1e-9) and stops, ending in its rest pose (pitch within 0.01 deg).
#[test]
fn a_landing_touches_down_rolls_straight_and_stops() {
    let m = plane_mass();
    let model = build(PLANE, &m);
    let rest = model.rest_pose(m.mass_kg, G).unwrap();
    let w = m.mass_kg * G;
    // mains 2 mm above the ground at pitch +4 deg
    let q = quat_from_euler(0.0, 4f64.to_radians(), 0.0);
    let mains_down = (q * model.contacts[1].position_b).z;
    let x = RigidBodyState {
        position_e: Vec3::new(0.0, 0.0, -(mains_down + 0.002)),
        velocity_b: q.inverse_transform_vector(&Vec3::new(12.0, 0.0, 1.0)),
        attitude: q,
        omega_b: Vec3::zeros(),
    };
    let mut sim = Sim::new(m, model, x);
    let mut touched_at = None;
    let mut max_hop_m: f64 = 0.0;
    for i in 0..(12.0 / DT) as usize {
        if touched_at.is_some_and(|t| i > t + (1.0 / DT) as usize) {
            sim.cmd = GroundCommands::uniform(0.0, 1.0);
        }
        let (model, ground, cmd, mass, g) = (
            &sim.model,
            &sim.ground,
            &sim.cmd,
            &sim.mass,
            sim.gravity_ned,
        );
        let t = sim.steps as f64 * DT;
        let x1 = sim.integrator.step(t, &sim.x.to_vector(), DT, |_, xv| {
            let s = RigidBodyState::from_vector(xv);
            let v = (s.attitude * s.velocity_b).x;
            let lift_ned = Vec3::new(0.0, 0.0, -w * (v / 12.5).powi(2));
            let mut wrench = ground::forces(model, ground, &input_of(&s), cmd).wrench;
            wrench.force_b += s.attitude.inverse_transform_vector(&lift_ned);
            eom::derivative(&s, &wrench, mass, &g, &Vec3::zeros())
        });
        sim.x = RigidBodyState::from_vector(&x1);
        sim.steps += 1;
        sim.ground.update(&sim.model, &input_of(&sim.x), &sim.cmd);
        let out = sim.output();
        assert_eq!(sim.model.impact(&out), None, "step {i}");
        if out.weight_on_wheels && touched_at.is_none() {
            touched_at = Some(i);
        }
        if touched_at.is_some() && !out.weight_on_wheels {
            let clearance = out.contacts[..3]
                .iter()
                .map(|c| -c.position_ned_m.z)
                .fold(f64::MAX, f64::min);
            max_hop_m = max_hop_m.max(clearance);
        }
    }
    let out = sim.output();
    let e = euler_from_quat(&sim.x.attitude);
    eprintln!(
        "landing: touchdown at step {:?}, largest hop {max_hop_m} m, stopped at {} m, pitch {} deg",
        touched_at,
        sim.x.position_e.x,
        e.theta_rad.to_degrees()
    );
    assert!(touched_at.is_some_and(|t| t < 5));
    assert!(max_hop_m < 0.01, "hop {max_hop_m} m");
    assert!(out.contacts[..3].iter().all(|c| c.normal_force_n > 0.0));
    assert!(sim.velocity_ned().norm() < 1e-3, "still rolling");
    assert!(e.psi_rad.abs() < 1e-9 && sim.x.position_e.y.abs() < 1e-9);
    assert!((e.theta_rad - rest.pitch_rad).abs() < 0.01f64.to_radians());
}
