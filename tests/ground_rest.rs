//! Ground contact (src/ground/) at the pure-model level: the quad and the trainer rest on
//! their contacts for 60 s without drift, carrying the weight at zero moment and with no
//! horizontal force; every mode at rest is damped and well inside RK4's stability.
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
use sixdof::dynamics::eom::{self, MassProperties};
use sixdof::frames::{Vec3, euler_from_quat};
use sixdof::ground::{self, GroundCommands, GroundModel, GroundState};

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
