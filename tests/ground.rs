//! Ground contact (src/ground/) at the pure-model level: a rigid body integrated here with
//! the crate's equations of motion (flat, non-rotating Earth, constant gravity) and RK4 at
//! 250 Hz rests on, rolls over, brakes and steers on, slides down and crashes into its
//! contacts. The friction state is advanced once per step, as the world does.
//!
//! Two test vehicles:
//! - an Iris-like quad (mass and inertia of PX4's Gazebo `iris` model: 1.5 kg, Ixx = Iyy =
//!   0.029125, Izz = 0.055225 kg m^2) on four landing skids 10 cm below and 14 cm diagonal
//!   from the CG;
//! - a 2.5 kg tricycle-gear trainer: steerable nose wheel 35 cm ahead of the CG, main wheels
//!   5 cm behind it on a 40 cm track, wing-tip and tail skids that do not touch at rest.
//!
//! Every stiffness and damping is the model's default (2 cm static compression, damping
//! ratio 0.8), so these tests also check the defaults.

use serde::Deserialize;
use sixdof::config;
use sixdof::dynamics::eom::{self, MassProperties, Wrench};
use sixdof::dynamics::{Integrator, Method, RigidBodyState};
use sixdof::frames::{Vec3, euler_from_quat, quat_from_euler};
use sixdof::ground::{
    self, ContactInput, CrashReason, GroundCommands, GroundConfig, GroundModel, GroundOutput,
    GroundState, RestPose,
};

const DT: f64 = 1.0 / 250.0;
const G: f64 = 9.80665;

const QUAD: &str = r#"
[ground]
[[ground.contacts]]
name = "front_right"
kind = "skid"
position_m = [0.1, 0.1, 0.1]
[[ground.contacts]]
name = "back_left"
kind = "skid"
position_m = [-0.1, -0.1, 0.1]
[[ground.contacts]]
name = "front_left"
kind = "skid"
position_m = [0.1, -0.1, 0.1]
[[ground.contacts]]
name = "back_right"
kind = "skid"
position_m = [-0.1, 0.1, 0.1]
"#;

const PLANE: &str = r#"
[ground]
[[ground.contacts]]
name = "nose"
kind = "wheel"
position_m = [0.35, 0.0, 0.16]
max_steer_deg = 30.0
steering_channel = 3
[[ground.contacts]]
name = "left_main"
kind = "wheel"
position_m = [-0.05, -0.2, 0.17]
brake_channel = 7
[[ground.contacts]]
name = "right_main"
kind = "wheel"
position_m = [-0.05, 0.2, 0.17]
brake_channel = 7
[[ground.contacts]]
name = "left_wing_tip"
kind = "skid"
position_m = [-0.05, -0.9, 0.0]
[[ground.contacts]]
name = "right_wing_tip"
kind = "skid"
position_m = [-0.05, 0.9, 0.0]
[[ground.contacts]]
name = "tail"
kind = "skid"
position_m = [-0.8, 0.0, 0.05]
"#;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    ground: GroundConfig,
}

fn parse(text: &str) -> GroundConfig {
    config::from_str::<File>("test.toml", text)
        .unwrap_or_else(|e| panic!("{e}"))
        .ground
}

fn quad_mass() -> MassProperties {
    MassProperties::new(1.5, 0.029125, 0.029125, 0.055225, 0.0, 0.0, 0.0).unwrap()
}

fn plane_mass() -> MassProperties {
    MassProperties::new(2.5, 0.2, 0.25, 0.4, 0.0, 0.01, 0.0).unwrap()
}

fn build(text: &str, mass: &MassProperties) -> GroundModel {
    parse(text).build(mass).unwrap_or_else(|e| panic!("{e:?}"))
}

fn input_of(x: &RigidBodyState) -> ContactInput {
    ContactInput {
        position_ned_m: x.position_e,
        ground_down_m: 0.0,
        attitude: x.attitude,
        velocity_b: x.velocity_b,
        omega_b: x.omega_b,
    }
}

/// A rigid body on the ground model, integrated with RK4; gravity may be tilted (a slope).
struct Sim {
    mass: MassProperties,
    model: GroundModel,
    x: RigidBodyState,
    ground: GroundState,
    integrator: Integrator,
    gravity_ned: Vec3,
    cmd: GroundCommands,
    steps: u64,
}

impl Sim {
    fn new(mass: MassProperties, model: GroundModel, x: RigidBodyState) -> Sim {
        let ground = GroundState::anchored_at(&model, &input_of(&x));
        Sim {
            mass,
            model,
            x,
            ground,
            integrator: Integrator::new(Method::Rk4),
            gravity_ned: Vec3::new(0.0, 0.0, G),
            cmd: GroundCommands::default(),
            steps: 0,
        }
    }

    /// At the rest pose under standard gravity at heading `heading_rad`, at home.
    fn at_rest(mass: MassProperties, model: GroundModel, heading_rad: f64) -> (Sim, RestPose) {
        let pose = model.rest_pose(mass.mass_kg, G).unwrap();
        let input = pose.input(0.0, 0.0, 0.0, heading_rad);
        let x = RigidBodyState {
            position_e: input.position_ned_m,
            velocity_b: input.velocity_b,
            attitude: input.attitude,
            omega_b: input.omega_b,
        };
        (Sim::new(mass, model, x), pose)
    }

    fn output(&self) -> GroundOutput {
        ground::forces(&self.model, &self.ground, &input_of(&self.x), &self.cmd)
    }

    /// One step; returns the ground output at the new state.
    fn step(&mut self) -> GroundOutput {
        let (model, ground, cmd, mass, g) = (
            &self.model,
            &self.ground,
            &self.cmd,
            &self.mass,
            self.gravity_ned,
        );
        let t = self.steps as f64 * DT;
        let x1 = self.integrator.step(t, &self.x.to_vector(), DT, |_, xv| {
            let s = RigidBodyState::from_vector(xv);
            let w: Wrench = ground::forces(model, ground, &input_of(&s), cmd).wrench;
            eom::derivative(&s, &w, mass, &g, &Vec3::zeros())
        });
        self.x = RigidBodyState::from_vector(&x1);
        self.steps += 1;
        self.ground
            .update(&self.model, &input_of(&self.x), &self.cmd);
        self.output()
    }

    fn velocity_ned(&self) -> Vec3 {
        self.x.attitude * self.x.velocity_b
    }

    /// Mechanical energy: kinetic, potential in the (possibly tilted) gravity, and the
    /// energy stored in the normal springs and the friction bristles.
    fn energy(&self, out: &GroundOutput) -> f64 {
        let x = &self.x;
        let kinetic = 0.5 * self.mass.mass_kg * x.velocity_b.norm_squared()
            + 0.5 * x.omega_b.dot(&(self.mass.inertia_kgm2 * x.omega_b));
        let potential = -self.mass.mass_kg * self.gravity_ned.dot(&x.position_e);
        let springs: f64 = self
            .model
            .contacts
            .iter()
            .zip(out.contacts.iter())
            .map(|(c, i)| {
                0.5 * c.stiffness_npm * i.compression_m.powi(2)
                    + 0.5 * c.tangential_stiffness_npm * i.deflection_ned_m.norm_squared()
            })
            .sum();
        kinetic + potential + springs
    }
}

/// Standard deviation of each component of a series of vectors.
fn std_dev(samples: &[Vec3]) -> Vec3 {
    let n = samples.len() as f64;
    let mean = samples.iter().fold(Vec3::zeros(), |a, s| a + s) / n;
    let var = samples.iter().fold(Vec3::zeros(), |a, s| {
        a + (s - mean).component_mul(&(s - mean))
    }) / n;
    var.map(f64::sqrt)
}

/// 60 s untouched at the rest pose: position drift, attitude drift, accelerometer spread.
fn rest_for_60_s(sim: &mut Sim) -> (f64, f64, Vec3) {
    let x0 = sim.x;
    let mut specific_force = Vec::with_capacity(15_000);
    for _ in 0..15_000 {
        let out = sim.step();
        specific_force.push(out.wrench.force_b / sim.mass.mass_kg);
    }
    (
        (sim.x.position_e - x0.position_e).norm(),
        sim.x.attitude.angle_to(&x0.attitude).to_degrees(),
        std_dev(&specific_force),
    )
}

/// At rest for 60 s nothing may creep or ring: position drift < 1 mm, attitude drift
/// < 0.01 deg, no oscillation above accelerometer noise (0.001 m/s^2 here, a tenth of a
/// good MEMS accelerometer's noise at 250 Hz). Started at the rest pose, the body is in
/// equilibrium to rounding, so the measured figures are ~1e-12 of these limits.
#[test]
fn quad_rests_60_s_at_its_rest_pose_without_drift() {
    let (mut sim, _) = Sim::at_rest(quad_mass(), build(QUAD, &quad_mass()), 0.3);
    let (drift_m, attitude_deg, sf_std) = rest_for_60_s(&mut sim);
    eprintln!("quad at rest 60 s: drift {drift_m:e} m, {attitude_deg:e} deg, sf std {sf_std:?}");
    assert!(drift_m < 1e-3, "position drift {drift_m} m");
    assert!(attitude_deg < 0.01, "attitude drift {attitude_deg} deg");
    assert!(sf_std.max() < 1e-3, "specific force std {sf_std:?}");
    // it does rest on its skids, weight carried
    let out = sim.output();
    assert!((out.total_normal_force_n - 1.5 * G).abs() < 1e-9);
}

/// The same for the trainer, whose rest pose is pitched (nose gear 1 cm shorter) and whose
/// weight shares are unequal (statically determinate: 1/8 on the nose), at heading 40 deg
/// (the rest pose must not depend on the heading).
#[test]
fn plane_rests_60_s_at_its_rest_pose_without_drift() {
    let (mut sim, pose) = Sim::at_rest(
        plane_mass(),
        build(PLANE, &plane_mass()),
        40f64.to_radians(),
    );
    assert!(
        pose.pitch_rad < -0.01,
        "nose-down rest pitch {}",
        pose.pitch_rad
    );
    let (drift_m, attitude_deg, sf_std) = rest_for_60_s(&mut sim);
    eprintln!("plane at rest 60 s: drift {drift_m:e} m, {attitude_deg:e} deg, sf std {sf_std:?}");
    assert!(drift_m < 1e-3, "position drift {drift_m} m");
    assert!(attitude_deg < 0.01, "attitude drift {attitude_deg} deg");
    assert!(sf_std.max() < 1e-3, "specific force std {sf_std:?}");
    let e = euler_from_quat(&sim.x.attitude);
    assert!((e.psi_rad - 40f64.to_radians()).abs() < 1e-9);
}

/// Statics of the rest pose (Newton's laws for a body at rest): the normal forces add up to
/// the weight and have zero moment about the CG, to 1e-9 of the weight. With default
/// stiffness each loaded contact is compressed by the default 2 cm; the trainer's
/// statically determinate shares are x_main / (x_main - x_nose) = 1/8 on the nose, 7/16 on
/// each main; the wing tips and the tail stay clear of the ground.
#[test]
fn rest_pose_carries_the_weight_with_zero_moment() {
    let m = plane_mass();
    let model = build(PLANE, &m);
    let pose = model.rest_pose(m.mass_kg, G).unwrap();
    let w = m.mass_kg * G;
    let c_nb = sixdof::frames::dcm(&pose.attitude(0.0));
    let (mut sum, mut moment) = (0.0, Vec3::zeros());
    for (i, c) in model.contacts.iter().enumerate() {
        let n = pose.normal_forces_n[i];
        sum += n;
        moment += (c_nb * c.position_b).cross(&Vec3::new(0.0, 0.0, -n));
    }
    assert!((sum - w).abs() < 1e-9 * w, "sum N {sum} vs W {w}");
    assert!(moment.norm() < 1e-9 * w, "moment {moment:?}");
    // Lever rule with the contacts' horizontal positions at the rest pose: 1/8 on the nose
    // for the unpitched geometry, 0.135 at the rest pitch of -1.4 deg (the struts' 16-17 cm
    // length tilts the lever arms by 4 mm).
    let x_nose = (c_nb * model.contacts[0].position_b).x;
    let x_main = (c_nb * model.contacts[1].position_b).x;
    let nose_share = -x_main / (x_nose - x_main);
    assert!((pose.normal_forces_n[0] / w - nose_share).abs() < 1e-9);
    assert!((pose.normal_forces_n[1] / w - (1.0 - nose_share) / 2.0).abs() < 1e-9);
    assert!((pose.normal_forces_n[2] / w - (1.0 - nose_share) / 2.0).abs() < 1e-9);
    assert!(
        (nose_share - 0.125).abs() < 0.015,
        "nose share {nose_share}"
    );
    for i in 0..3 {
        assert!(
            (pose.compressions_m[i] - 0.02).abs() < 1e-3,
            "{:?}",
            pose.compressions_m
        );
    }
    for i in 3..6 {
        assert_eq!(
            pose.normal_forces_n[i], 0.0,
            "{} touches",
            model.contacts[i].name
        );
    }
    // and the same for the quad: a quarter each, 2 cm, level
    let mq = quad_mass();
    let quad = build(QUAD, &mq);
    let pq = quad.rest_pose(mq.mass_kg, G).unwrap();
    for i in 0..4 {
        assert!((pq.normal_forces_n[i] - mq.mass_kg * G / 4.0).abs() < 1e-9);
        assert!((pq.compressions_m[i] - 0.02).abs() < 1e-12);
    }
    assert!(pq.pitch_rad.abs() < 1e-12 && pq.roll_rad.abs() < 1e-12);
    assert!((pq.height_agl_m - 0.08).abs() < 1e-12);
}

/// At rest on flat ground the contacts neither move nor are displaced from their anchors,
/// so friction is exactly zero: the only force is vertical in NED.
#[test]
fn at_rest_the_horizontal_force_is_exactly_zero() {
    let m = plane_mass();
    let model = build(PLANE, &m);
    let pose = model.rest_pose(m.mass_kg, G).unwrap();
    let input = pose.input(12.0, -3.0, 0.0, 1.0);
    let state = GroundState::anchored_at(&model, &input);
    let out = ground::forces(&model, &state, &input, &GroundCommands::default());
    let f_ned = input.attitude * out.wrench.force_b;
    assert!(out.valid && out.weight_on_wheels);
    for c in &out.contacts[..out.count] {
        assert_eq!(c.friction_ned_n, Vec3::zeros());
    }
    // the body-axis rotation back to NED leaves only rounding (1e-15 of the weight)
    assert!(f_ned.x.abs() < 1e-13 && f_ned.y.abs() < 1e-13, "{f_ned:?}");
    assert!((f_ned.z + m.mass_kg * G).abs() < 1e-9);
}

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

/// Validation names the offending key (so the loader can point at the line).
#[test]
fn bad_values_are_reported_at_their_key_path() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "position_m = [0.1, 0.1, 0.1]\n[[ground.contacts]]\nname = \"back_left\"",
            "position_m = [0.1, 0.1, 0.1]\nstiffness_npm = -5.0\n[[ground.contacts]]\nname = \"back_left\"",
            "ground.contacts[0].stiffness_npm",
        ),
        (
            "name = \"back_left\"\nkind = \"skid\"",
            "name = \"back_left\"\nkind = \"skid\"\ndamping_nspm = -1.0",
            "ground.contacts[1].damping_nspm",
        ),
        (
            "name = \"front_left\"\nkind = \"skid\"",
            "name = \"front_left\"\nkind = \"skid\"\nstatic_friction = 0.3\ndynamic_friction = 0.5",
            "ground.contacts[2].dynamic_friction",
        ),
        (
            "name = \"front_left\"\nkind = \"skid\"",
            "name = \"front_left\"\nkind = \"skid\"\nrolling_friction = 0.02",
            "ground.contacts[2].rolling_friction",
        ),
        (
            "position_m = [-0.1, 0.1, 0.1]",
            "position_m = [nan, 0.1, 0.1]",
            "ground.contacts[3].position_m",
        ),
        (
            "name = \"back_left\"",
            "name = \"front_right\"",
            "ground.contacts[1].name",
        ),
        (
            "[ground]",
            "[ground]\ncrash_sink_rate_mps = 0.0",
            "ground.crash_sink_rate_mps",
        ),
        (
            "[ground]",
            "[ground]\nmax_load_factor = 0.5",
            "ground.max_load_factor",
        ),
    ];
    for (from, to, key) in cases {
        assert!(QUAD.contains(from), "{from}");
        let cfg = parse(&QUAD.replacen(from, to, 1));
        let err = cfg.build(&quad_mass()).expect_err(key);
        assert_eq!(&err.key_path, key, "{}", err.message);
    }
    let wheel_cases: &[(&str, &str, &str)] = &[
        (
            "steering_channel = 3",
            "steering_channel = 16",
            "ground.contacts[0].steering_channel",
        ),
        (
            "max_steer_deg = 30.0",
            "max_steer_deg = 120.0",
            "ground.contacts[0].max_steer_deg",
        ),
        (
            "max_steer_deg = 30.0\n",
            "",
            "ground.contacts[0].steering_channel",
        ),
        (
            "brake_channel = 7\n[[ground.contacts]]\nname = \"right_main\"",
            "brake_channel = 16\n[[ground.contacts]]\nname = \"right_main\"",
            "ground.contacts[1].brake_channel",
        ),
        (
            "name = \"tail\"\nkind = \"skid\"",
            "name = \"tail\"\nkind = \"skid\"\nmax_steer_deg = 10.0",
            "ground.contacts[5].max_steer_deg",
        ),
        (
            "brake_channel = 7\n[[ground.contacts]]\nname = \"right_main\"",
            "brake_channel = 7\nbrake_friction = 0.0\n[[ground.contacts]]\nname = \"right_main\"",
            "ground.contacts[1].brake_channel",
        ),
    ];
    for (from, to, key) in wheel_cases {
        assert!(PLANE.contains(from), "{from}");
        let cfg = parse(&PLANE.replacen(from, to, 1));
        let err = cfg.build(&plane_mass()).expect_err(key);
        assert_eq!(&err.key_path, key, "{}", err.message);
    }
}

/// A vehicle that cannot stand is rejected at load time: the trainer with its CG behind
/// the main wheels and its tail skid out of reach (2 m above the CG: touching only at 67 deg
/// of pitch, beyond the 60 deg the rest pose accepts) tips over backwards; with the tail
/// skid in its place it rests on mains and tail, nose wheel in the air (and not in some far
/// pose with the nose strut compressed 34 cm, which a plain Newton search found). Two
/// wheels in line alone cannot hold roll.
#[test]
fn a_vehicle_that_cannot_stand_is_rejected() {
    let tail_heavy = PLANE
        .replace("[0.35, 0.0, 0.16]", "[0.5, 0.0, 0.16]")
        .replace("[-0.05, -0.2, 0.17]", "[0.1, -0.2, 0.17]")
        .replace("[-0.05, 0.2, 0.17]", "[0.1, 0.2, 0.17]")
        .replace("[-0.8, 0.0, 0.05]", "[-0.8, 0.0, -2.0]");
    let err = parse(&tail_heavy).build(&plane_mass()).unwrap_err();
    assert_eq!(err.key_path, "ground.contacts", "{}", err.message);
    assert!(err.message.contains("cannot rest"), "{}", err.message);
    // with its tail skid within reach it rests on the tail: valid
    let on_tail = tail_heavy.replace("[-0.8, 0.0, -2.0]", "[-0.8, 0.0, 0.05]");
    let model = parse(&on_tail).build(&plane_mass()).unwrap();
    let pose = model.rest_pose(2.5, G).unwrap();
    eprintln!("on its tail: pitch {:.2} deg", pose.pitch_rad.to_degrees());
    assert!(pose.normal_forces_n[5] > 0.0 && pose.normal_forces_n[0] == 0.0);
    // tail and mains on the ground: tan(theta) ~ (0.17 - 0.05) / 0.9 -> 7.6 deg nose-up
    assert!(
        pose.pitch_rad > 0.1 && pose.pitch_rad < 0.16,
        "{}",
        pose.pitch_rad
    );

    let bicycle = r#"
        [ground]
        [[ground.contacts]]
        name = "front"
        kind = "wheel"
        position_m = [0.3, 0.0, 0.2]
        [[ground.contacts]]
        name = "rear"
        kind = "wheel"
        position_m = [-0.3, 0.0, 0.2]
    "#;
    let err = parse(bicycle).build(&quad_mass()).unwrap_err();
    assert_eq!(err.key_path, "ground.contacts");
}

/// The schema rejects unknown keys and kinds (serde `deny_unknown_fields`), naming the key.
#[test]
fn unknown_keys_and_kinds_are_rejected() {
    let typo = QUAD.replacen(
        "kind = \"skid\"",
        "kind = \"skid\"\nstifness_npm = 100.0",
        1,
    );
    let err = config::from_str::<File>("quad.toml", &typo).unwrap_err();
    assert!(err.message.contains("stifness_npm"), "{err}");
    let kind = QUAD.replacen("kind = \"skid\"", "kind = \"ski\"", 1);
    assert!(config::from_str::<File>("quad.toml", &kind).is_err());
}

/// Explicit values are taken as given; defaults follow the documented rules (JSBSim's
/// tyre coefficients, brake = mu_s - mu_r; skid mu_s = mu_k = 1; tangential = normal).
#[test]
fn explicit_values_are_kept_and_defaults_documented() {
    let text = PLANE.replacen(
        "brake_channel = 7",
        "brake_channel = 7\nstiffness_npm = 900.0\ndamping_nspm = 25.0\nstatic_friction = 0.9\nrolling_friction = 0.05",
        1,
    );
    let model = parse(&text).build(&plane_mass()).unwrap();
    let left = &model.contacts[1];
    assert_eq!((left.stiffness_npm, left.damping_nspm), (900.0, 25.0));
    // the bristle takes the strut's stiffness; its damping follows the damping rule with
    // the apparent mass 1 / (1/m + (r x t)^T I^-1 (r x t)), t = north or east at rest
    assert_eq!(left.tangential_stiffness_npm, 900.0);
    let m = plane_mass();
    let pose = model.rest_pose(2.5, G).unwrap();
    let c_bn = sixdof::frames::dcm(&pose.attitude(0.0)).transpose();
    let apparent = |t: Vec3| {
        let arm = left.position_b.cross(&(c_bn * t));
        1.0 / (1.0 / m.mass_kg + arm.dot(&(m.inertia_inv * arm)))
    };
    let m_t = apparent(Vec3::x()).min(apparent(Vec3::y()));
    let expected = 2.0 * 0.8 * (900.0 * m_t).sqrt();
    assert!((left.tangential_damping_nspm - expected).abs() < 1e-9 * expected);
    assert_eq!(
        (
            left.static_friction,
            left.dynamic_friction,
            left.rolling_friction
        ),
        (0.9, 0.5, 0.05)
    );
    assert!((left.brake_friction - 0.85).abs() < 1e-15);
    let nose = &model.contacts[0];
    assert_eq!(
        (
            nose.static_friction,
            nose.dynamic_friction,
            nose.rolling_friction
        ),
        (0.8, 0.5, 0.02)
    );
    assert!((nose.max_steer_rad - 30f64.to_radians()).abs() < 1e-15);
    assert_eq!(nose.steering_channel, Some(3));
    let tip = &model.contacts[3];
    assert_eq!((tip.static_friction, tip.dynamic_friction), (1.0, 1.0));
    // a hard point gets the stiffness of a contact carrying half the weight at 2 cm
    assert!((tip.stiffness_npm - 0.5 * 2.5 * G / 0.02).abs() < 1e-9);
    assert_eq!(model.crash_sink_rate_mps, 3.048);
    let mut report = String::new();
    model.report_into(&mut report);
    assert!(
        report.contains("left_main") && report.contains("at rest"),
        "{report}"
    );
}

/// Eigenvalues of the linearised body on its contacts at rest (central differences of the
/// state derivative, friction anchors held).
fn rest_eigenvalues(mass: MassProperties, model: GroundModel) -> Vec<nalgebra::Complex<f64>> {
    let (sim, _) = Sim::at_rest(mass, model, 0.0);
    let f = |xv: &sixdof::dynamics::StateVector| {
        let s = RigidBodyState::from_vector(xv);
        let w = ground::forces(&sim.model, &sim.ground, &input_of(&s), &sim.cmd).wrench;
        eom::derivative(&s, &w, &sim.mass, &sim.gravity_ned, &Vec3::zeros())
    };
    let x0 = sim.x.to_vector();
    let mut jac = nalgebra::SMatrix::<f64, 13, 13>::zeros();
    for c in 0..13 {
        let h = 1e-7;
        let (mut xp, mut xm) = (x0, x0);
        xp[c] += h;
        xm[c] -= h;
        jac.set_column(c, &((f(&xp) - f(&xm)) / (2.0 * h)));
    }
    jac.complex_eigenvalues().iter().copied().collect()
}

/// The defaults' promises (module documentation): every mode of either vehicle at rest
/// is damped with zeta >= 0.5 (apparent-mass damping; share-based damping left the
/// trainer's pitch mode at 0.3), and the fastest has |lambda| dt < 0.5 at 250 Hz, far
/// inside RK4's stability region (2.78 on the real axis). The 13-state quaternion
/// parametrisation adds one zero eigenvalue (the norm direction) and the free horizontal
/// drift none (the bristles hold it), so all but one eigenvalue must be nonzero.
#[test]
fn modes_at_rest_are_damped_and_well_inside_rk4_stability() {
    for (name, mass, text) in [("quad", quad_mass(), QUAD), ("plane", plane_mass(), PLANE)] {
        let ev = rest_eigenvalues(mass, build(text, &mass));
        let moving: Vec<_> = ev.iter().filter(|z| z.norm() > 1e-6).collect();
        let zeta_min = moving
            .iter()
            .map(|z| -z.re / z.norm())
            .fold(f64::MAX, f64::min);
        let fastest = moving.iter().map(|z| z.norm()).fold(0.0, f64::max);
        eprintln!(
            "{name}: {} modes, least zeta {zeta_min:.3}, fastest |lambda| {fastest:.1} 1/s, |lambda| dt {:.3}",
            moving.len(),
            fastest * DT
        );
        assert_eq!(moving.len(), 12, "{name}: {ev:?}");
        assert!(zeta_min >= 0.5, "{name}: least damping ratio {zeta_min}");
        assert!(fastest * DT < 0.5, "{name}: |lambda| dt = {}", fastest * DT);
    }
}

/// The `[ground]` example of the module documentation (src/ground/mod.rs) is a valid, standing
/// airframe: the documented schema and the code agree.
#[test]
fn the_documented_example_builds_and_stands() {
    let source = include_str!("../src/ground/mod.rs");
    let start = source.find("//! ```toml\n").expect("example") + "//! ```toml\n".len();
    let end = start + source[start..].find("//! ```\n").expect("end of example");
    let text: String = source[start..end]
        .lines()
        .map(|l| l.strip_prefix("//!").unwrap_or(l).trim_start_matches(' '))
        .map(|l| format!("{l}\n"))
        .collect();
    let model = build(&text, &plane_mass());
    assert_eq!(model.contacts.len(), 6);
    assert_eq!(model.contacts[1].stiffness_npm, 540.0);
    assert_eq!(model.max_load_factor, Some(10.0));
    let pose = model.rest_pose(2.5, G).unwrap();
    assert!(pose.normal_forces_n[..3].iter().all(|&n| n > 0.0));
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
