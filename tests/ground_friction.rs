//! Friction in ground contact (src/ground/) at the pure-model level: a free wheel rolls
//! with only its rolling resistance and holds below it, a wheel resists sideways motion,
//! static friction holds skids on a slope below mu_s and they slide above it (Coulomb), and
//! the brakes stop a rolling vehicle.
//!
//! The body is integrated with the crate's equations of motion (flat, non-rotating
//! Earth, constant gravity) and RK4 at 250 Hz, the friction state advanced once per
//! step, as the world does; the vehicles (an Iris-like quad on four skids, a 2.5 kg
//! tricycle-gear trainer) are those of tests/common/ground_fixtures.rs, with every
//! stiffness and damping the model's default (2 cm static compression, damping ratio
//! 0.8), so these tests also check the defaults.

mod common;

use common::ground_fixtures::{DT, G, PLANE, QUAD, Sim, build, plane_mass, quad_mass};
use sixdof::frames::{Vec3, euler_from_quat};
use sixdof::ground::{GroundCommands, GroundModel};

/// A trainer rolling at 5 m/s along its nose with nothing but gravity decelerates by the
/// rolling resistance mu_r g = 0.02 g (every wheel has mu_r = 0.02; the normal forces add
/// up to the weight), within 2 % (the load shift between nose and mains changes nothing
/// in the sum, only the pitch transient does), and rolls dead straight.
#[test]
fn a_free_wheel_rolls_with_only_rolling_resistance() {
    let (mut sim, _) = Sim::at_rest(plane_mass(), build(PLANE, &plane_mass()), 0.0);
    let v0 = 5.0;
    sim.x.velocity_b = sim
        .x
        .attitude
        .inverse_transform_vector(&Vec3::new(v0, 0.0, 0.0));
    for _ in 0..(2.0 / DT) as usize {
        sim.step();
    }
    let v = sim.velocity_ned();
    let decel = (v0 - v.x) / 2.0;
    eprintln!("rolling: deceleration {decel} m/s^2 vs {}", 0.02 * G);
    assert!(
        (decel / (0.02 * G) - 1.0).abs() < 0.02,
        "deceleration {decel}"
    );
    assert!(sim.x.position_e.y.abs() < 1e-9 && v.y.abs() < 1e-9);
    assert!(euler_from_quat(&sim.x.attitude).psi_rad.abs() < 1e-9);
}

/// The same trainer pushed sideways at 0.5 m/s: the wheels skid at mu_k = 0.5 and stop it
/// within v^2 / (2 mu_k g) = 2.5 cm (+ 0.5 cm for the bristle deflection and the roll
/// transient), where rolling along x at the same speed would take v^2 / (2 mu_r g) = 64 cm;
/// afterwards it stays put (no creep over 5 s: < 1 um).
#[test]
fn a_wheel_resists_sideways_motion() {
    let (mut sim, _) = Sim::at_rest(plane_mass(), build(PLANE, &plane_mass()), 0.0);
    sim.x.velocity_b = sim
        .x
        .attitude
        .inverse_transform_vector(&Vec3::new(0.0, 0.5, 0.0));
    for _ in 0..(1.0 / DT) as usize {
        sim.step();
    }
    let stop_m = sim.x.position_e.y;
    eprintln!("sideways: stopped after {stop_m} m");
    assert!(stop_m > 0.0 && stop_m < 0.03, "slid {stop_m} m");
    assert!(sim.velocity_ned().norm() < 1e-3);
    for _ in 0..(3.0 / DT) as usize {
        sim.step();
    }
    let held = sim.x.position_e;
    for _ in 0..(5.0 / DT) as usize {
        sim.step();
    }
    let creep = (sim.x.position_e - held).norm();
    assert!(creep < 1e-6, "crept {creep} m");
}

/// A slope by tilted gravity: the quad with mu_s = 0.5, mu_k = 0.4 skids stays put on a
/// 20 deg slope (tan 20 = 0.36 < mu_s) for 60 s: after settling in the first 5 s (< 3 cm:
/// bristle deflection W sin 20 / sum k_t = 7 mm, pitching 4 deg onto the downhill legs,
/// and a short slip of the unloaded uphill skids in the transient of the sudden tilt), it
/// creeps by less than 1 um in 55 s (a regularised Coulomb law with v_eps = 0.01 m/s would
/// creep at 7 mm/s); on a 30 deg slope
/// (tan 30 = 0.58 > mu_s) it slides with a = g (sin 30 - mu_k cos 30) = 1.507 m/s^2
/// (Coulomb), within 1 %.
#[test]
fn static_friction_holds_skids_on_a_slope_below_mu_s_and_they_slide_above() {
    let text = QUAD.replace(
        "kind = \"skid\"",
        "kind = \"skid\"\nstatic_friction = 0.5\ndynamic_friction = 0.4",
    );
    let slope = |deg: f64| {
        let a = f64::to_radians(deg);
        Vec3::new(G * a.sin(), 0.0, G * a.cos())
    };
    // The slope tilts gravity about the east axis: the "ground" is still the NED plane.
    let (mut sim, _) = Sim::at_rest(quad_mass(), build(&text, &quad_mass()), 0.0);
    sim.gravity_ned = slope(20.0);
    for _ in 0..(5.0 / DT) as usize {
        sim.step();
    }
    let settled = sim.x.position_e;
    for _ in 0..(55.0 / DT) as usize {
        sim.step();
    }
    let creep = (sim.x.position_e - settled).norm();
    eprintln!(
        "20 deg slope: settled {:?} m, then crept {creep:e} m",
        settled.x
    );
    assert!(
        settled.x > 0.0 && settled.x < 0.03,
        "elastic settling {}",
        settled.x
    );
    assert!(creep < 1e-6, "creep {creep} m");
    assert!(!(0..4).any(|i| sim.ground.is_sliding(i)));

    let (mut sim, _) = Sim::at_rest(quad_mass(), build(&text, &quad_mass()), 0.0);
    sim.gravity_ned = slope(30.0);
    for _ in 0..(1.0 / DT) as usize {
        sim.step();
    }
    let v1 = sim.velocity_ned().x;
    for _ in 0..(1.0 / DT) as usize {
        sim.step();
    }
    let a = sim.velocity_ned().x - v1;
    let expected = G * (30f64.to_radians().sin() - 0.4 * 30f64.to_radians().cos());
    eprintln!("30 deg slope: a = {a} m/s^2 vs {expected}");
    assert!((a / expected - 1.0).abs() < 0.01);
    assert!((0..4).all(|i| sim.ground.is_sliding(i)));
}

/// A free wheel resists a push below its rolling resistance (a 0.5 deg slope:
/// tan 0.5 = 0.0087 < mu_r = 0.02, held: after 5 s of settling, creep < 1 um over 15 s)
/// and rolls downhill above it (3 deg: a = g (sin 3 - mu_r cos 3) = 0.317 m/s^2, measured
/// over 5-6 s, within 2 %); with the brakes on
/// (all three wheels, mu_r + mu_b = mu_s = 0.8) it holds on 3 deg as well.
#[test]
fn a_free_wheel_holds_below_its_rolling_resistance_and_rolls_above() {
    let slope = |deg: f64| {
        let a = f64::to_radians(deg);
        Vec3::new(G * a.sin(), 0.0, G * a.cos())
    };
    let run = |deg: f64, brake: f64| {
        let (mut sim, _) = Sim::at_rest(plane_mass(), build(PLANE, &plane_mass()), 0.0);
        sim.gravity_ned = slope(deg);
        sim.cmd = GroundCommands::uniform(0.0, brake);
        for _ in 0..(5.0 / DT) as usize {
            sim.step();
        }
        let (p5, v5) = (sim.x.position_e, sim.velocity_ned());
        for _ in 0..(1.0 / DT) as usize {
            sim.step();
        }
        let a = sim.velocity_ned().x - v5.x;
        for _ in 0..(14.0 / DT) as usize {
            sim.step();
        }
        ((sim.x.position_e - p5).norm(), a)
    };
    let (creep, _) = run(0.5, 0.0);
    assert!(creep < 1e-6, "0.5 deg: crept {creep} m");
    let (_, a) = run(3.0, 0.0);
    let expected = G * (3f64.to_radians().sin() - 0.02 * 3f64.to_radians().cos());
    eprintln!("3 deg: a = {a} vs {expected}");
    assert!((a / expected - 1.0).abs() < 0.02, "3 deg: a = {a}");
    let (creep, _) = run(3.0, 1.0);
    assert!(creep < 1e-6, "3 deg braked: crept {creep} m");
}

/// Full brakes on all three wheels (mu_r + mu_b = mu_s = 0.8, the JSBSim anti-skid
/// convention) from 10 m/s: the deceleration is mu_s g whatever the load shift, so the
/// trainer stops in v^2 / (2 mu_s g) = 6.37 m, within 3 % (pitch transient), and stays
/// stopped. Through the channels: channel 7 brakes the mains only; then each main wheel
/// pulls back with exactly mu_s N and the nose wheel with mu_r N (the braked wheels
/// transfer load to the nose, 1/8 -> ~0.4 of the weight, so it stops later than with
/// every wheel braked, but long before the free roll-out of 255 m).
#[test]
fn brakes_stop_a_rolling_vehicle() {
    let start = |cmd: &dyn Fn(&GroundModel) -> GroundCommands| {
        let (mut sim, _) = Sim::at_rest(plane_mass(), build(PLANE, &plane_mass()), 0.0);
        sim.cmd = cmd(&sim.model);
        sim.x.velocity_b = sim
            .x
            .attitude
            .inverse_transform_vector(&Vec3::new(10.0, 0.0, 0.0));
        sim
    };
    let stop = |mut sim: Sim| {
        for _ in 0..(5.0 / DT) as usize {
            sim.step();
        }
        assert!(sim.velocity_ned().norm() < 1e-3);
        let held = sim.x.position_e;
        for _ in 0..(3.0 / DT) as usize {
            sim.step();
        }
        assert!((sim.x.position_e - held).norm() < 1e-6, "brakes hold");
        sim.x.position_e.x
    };
    let all = stop(start(&|_| GroundCommands::uniform(0.0, 1.0)));
    let expected = 100.0 / (2.0 * 0.8 * G);
    eprintln!("braked on all wheels: {all} m vs {expected} m");
    assert!((all / expected - 1.0).abs() < 0.03, "stopped after {all} m");

    let mut channels = [0.0; 16];
    channels[7] = 1.0;
    let mut sim = start(&|m| m.commands(&channels));
    let mut out = sim.output();
    for _ in 0..(1.0 / DT) as usize {
        out = sim.step();
    }
    // the law, to rounding: saturated friction is mu N along -x
    let c = &out.contacts;
    assert!((c[0].friction_ned_n.x + 0.02 * c[0].normal_force_n).abs() < 1e-9);
    assert!((c[1].friction_ned_n.x + 0.8 * c[1].normal_force_n).abs() < 1e-9);
    assert!((c[2].friction_ned_n.x + 0.8 * c[2].normal_force_n).abs() < 1e-9);
    let nose_share = c[0].normal_force_n / (2.5 * G);
    let mains = stop(sim);
    eprintln!("braked on the mains: {mains} m, nose share while braking {nose_share}");
    assert!(nose_share > 0.25, "load transfer to the nose: {nose_share}");
    assert!(mains > all && mains < 20.0, "mains only: {mains} m");
}
