//! The `[ground]` section of an airframe file (src/ground/): bad values are reported at
//! their key path, a vehicle that cannot stand is rejected, unknown keys and kinds are
//! rejected, explicit values are kept and the defaults follow their documented rules, and
//! the module documentation's example builds and stands.
//!
//! The body is integrated with the crate's equations of motion (flat, non-rotating
//! Earth, constant gravity) and RK4 at 250 Hz, the friction state advanced once per
//! step, as the world does; the vehicles (an Iris-like quad on four skids, a 2.5 kg
//! tricycle-gear trainer) are those of tests/common/ground_fixtures.rs, with every
//! stiffness and damping the model's default (2 cm static compression, damping ratio
//! 0.8), so these tests also check the defaults.

mod common;

use common::ground_fixtures::{File, G, PLANE, QUAD, build, parse, plane_mass, quad_mass};
use sixdof::config;
use sixdof::frames::Vec3;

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
