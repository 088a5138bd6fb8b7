//! The function form of `[aero]` (src/aero/functions.rs, docs/aero-expressions.md): the
//! shipped plane written both ways flies the same trajectory; each axis system, tables,
//! channels and surfaces reach the coefficients as documented; bad functions are refused at
//! their key.

mod common;

use sixdof::aero::{self, AeroConfig, AeroInput, AeroModel, Deflections};
use sixdof::airframe::Vehicle;
use sixdof::frames::Vec3;
use sixdof::sim::scenario::ScenarioConfig;
use sixdof::sim::{self, Scenario};

use common::plane_functions::plane_functions_text;

fn plane_functions() -> Vehicle {
    Vehicle::from_toml("plane (function form)", &plane_functions_text())
        .unwrap_or_else(|e| panic!("{e}"))
}

fn model(text: &str) -> AeroModel {
    let cfg: AeroConfig = toml::from_str(text).expect("parses");
    cfg.build()
        .unwrap_or_else(|e| panic!("{}: {}", e.key_path, e.message))
}

fn build_error(text: &str) -> sixdof::config::ValidationError {
    let cfg: AeroConfig = toml::from_str(text).expect("parses");
    cfg.build().expect_err("refused")
}

fn input<'a>(v_air_b: Vec3, omega_b: Vec3, d: Deflections) -> AeroInput<'a> {
    AeroInput {
        v_air_b,
        omega_b,
        alpha_dot_rps: 0.0,
        density_kgpm3: 1.1,
        speed_of_sound_mps: 336.4,
        deflections: d,
        altitude_m: 1000.0,
        channels: &[],
        surface_rad: &[],
    }
}

/// Relative difference, with a floor of 1 on the scale (so values near zero compare
/// absolutely).
fn differ(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1.0)
}

/// At 200 flight conditions spread over alpha -20..25 deg, beta +-15 deg, rates +-2 rad/s
/// and every deflection +-0.3 rad, the two forms of the plane give the same force and
/// moment to 1e-13 (they differ only in where the rate terms round: qbar (C + C_q q c/2V)
/// here, qbar C + rho V C_q q c / 4 in the derivative form).
#[test]
fn the_plane_written_as_functions_gives_the_derivative_forms_forces() {
    let plane = sixdof::airframe::resolve("plane", std::path::Path::new(".")).expect("plane");
    let functions = plane_functions();
    let (a, b) = (
        plane.aero.as_ref().expect("aero"),
        functions.aero.as_ref().expect("aero"),
    );
    assert!(b.functions().is_some() && a.functions().is_none());
    let mut worst: f64 = 0.0;
    for i in 0..200 {
        let f = i as f64;
        let s = |k: f64| (f * k).sin();
        let (alpha, beta, v) = (s(0.37) * 22.5 - 2.5, s(0.91) * 15.0, 17.0 + 8.0 * s(0.13));
        let (alpha, beta) = (alpha.to_radians(), beta.to_radians());
        let v_air_b = Vec3::new(
            alpha.cos() * beta.cos(),
            beta.sin(),
            alpha.sin() * beta.cos(),
        ) * v;
        let omega = Vec3::new(2.0 * s(0.53), 2.0 * s(0.71), 2.0 * s(1.3));
        let d = Deflections {
            aileron_rad: 0.3 * s(0.29),
            elevator_rad: 0.3 * s(0.43),
            rudder_rad: 0.3 * s(0.61),
            flap_rad: 0.3 * s(0.83),
            stabilator_rad: 0.0,
        };
        let (oa, ob) = (
            aero::forces(a, &input(v_air_b, omega, d)),
            aero::forces(b, &input(v_air_b, omega, d)),
        );
        for k in 0..3 {
            worst = worst
                .max(differ(oa.force_b[k], ob.force_b[k]))
                .max(differ(oa.moment_b[k], ob.moment_b[k]));
        }
    }
    eprintln!(
        "plane, function form against derivative form: worst relative difference {worst:.2e}"
    );
    assert!(worst < 1e-13, "{worst:e}");
}

/// The cruise scenario of the plane (60 s at 250 Hz, RK4, PX4's propeller and servos)
/// flown with either form: every CSV column within 1e-12 (relative, floor 1) at every row.
#[test]
fn the_plane_written_as_functions_flies_the_derivative_forms_trajectory() {
    let path = common::path("tests/scenarios/airframe_plane_cruise.toml");
    let text = std::fs::read_to_string(&path).expect("scenario");
    let fly = |vehicle: Option<&Vehicle>| {
        let scenario = match vehicle {
            None => Scenario::load(&path).expect("loads"),
            Some(v) => {
                let cfg: ScenarioConfig = toml::from_str(&text).expect("parses");
                Scenario::with_airframe(cfg, v, "plane (function form)", &|e| {
                    panic!("{}: {}", e.key_path, e.message)
                })
                .expect("builds")
            }
        };
        let mut csv = Vec::new();
        let summary = sim::fly(&scenario, &mut csv, false).expect("flies");
        assert!(summary.diverged_at_s.is_none() && summary.crashed.is_none());
        common::Table::parse(std::str::from_utf8(&csv).expect("utf-8"))
    };
    let derivatives = fly(None);
    let functions = fly(Some(&plane_functions()));
    assert_eq!(derivatives.rows.len(), functions.rows.len());
    assert_eq!(derivatives.rows.len(), 601);
    let mut worst = (0.0f64, String::new(), 0.0);
    for (ra, rb) in derivatives.rows.iter().zip(&functions.rows) {
        for (k, name) in derivatives.header.iter().enumerate() {
            let d = differ(ra[k], rb[k]);
            if d > worst.0 {
                worst = (d, name.clone(), ra[0]);
            }
        }
    }
    eprintln!(
        "plane cruise, function form against derivative form: worst {:.2e} ({} at t = {} s)",
        worst.0, worst.1, worst.2
    );
    assert!(worst.0 < 1e-12, "{worst:?}");
}

/// Body axes (NASA's F-16 convention): F = qbar S (CX, CY, CZ) directly, and the reported
/// CL, CD are the stability-axis lift and drag of CX, CZ.
#[test]
fn body_axis_coefficients_are_forces_along_the_body_axes() {
    let m = model(
        "s_ref_m2 = 2.0\nforce_axes = \"body\"\n[functions]\ncx = \"-0.05\"\ncy = \"0.1 * beta_rad\"\ncz = \"-2 * alpha_rad\"\n",
    );
    let (alpha, v) = (0.1f64, 30.0);
    let out = aero::forces(
        &m,
        &input(
            Vec3::new(alpha.cos(), 0.0, alpha.sin()) * v,
            Vec3::zeros(),
            Deflections::default(),
        ),
    );
    let qs = 0.5 * 1.1 * v * v * 2.0;
    assert!((out.force_b.x - qs * -0.05).abs() < 1e-12 * qs);
    assert!(out.force_b.y.abs() < 1e-12 * qs);
    assert!((out.force_b.z - qs * -0.2).abs() < 1e-12 * qs);
    let (cl, cd) = (
        -0.05 * alpha.sin() + 0.2 * alpha.cos(),
        0.05 * alpha.cos() + 0.2 * alpha.sin(),
    );
    assert!(
        (out.cl - cl).abs() < 1e-14 && (out.cd - cd).abs() < 1e-14,
        "{out:?}"
    );
}

/// A coefficient may read another (`cd` reads `cl`), and a table by name; the table holds
/// its end values beyond its breakpoints.
#[test]
fn functions_read_other_coefficients_and_tables() {
    let m = model(
        "s_ref_m2 = 1.0\n[functions]\ncl = \"cl_alpha(alpha_deg)\"\ncd = \"0.02 + 0.1 * cl^2\"\n\
         [tables.cl_alpha]\nbreakpoints = [[-10.0, 0.0, 10.0]]\nvalues = [-0.8, 0.2, 1.2]\n",
    );
    let at = |alpha_deg: f64| {
        let a = alpha_deg.to_radians();
        aero::forces(
            &m,
            &input(
                Vec3::new(a.cos(), 0.0, a.sin()) * 20.0,
                Vec3::zeros(),
                Deflections::default(),
            ),
        )
    };
    let o = at(5.0);
    assert!((o.cl - 0.7).abs() < 1e-12, "{o:?}");
    assert!((o.cd - (0.02 + 0.1 * 0.49)).abs() < 1e-12, "{o:?}");
    assert!((at(30.0).cl - 1.2).abs() < 1e-12);
}

/// Channels and the deflections of named surfaces are variables of the function form.
#[test]
fn channels_and_surfaces_reach_the_functions() {
    let cfg: AeroConfig = toml::from_str(
        "s_ref_m2 = 1.0\ncbar_ref_m = 1.0\n[functions]\ncm = \"channel_3 + 2 * flap_left_deflection_rad\"\n",
    )
    .expect("parses");
    let m = cfg.build_for(&["rudder", "flap_left"]).expect("builds");
    let channels = [0.0, 0.0, 0.0, 0.25];
    let surfaces = [0.7, -0.1];
    let mut i = input(
        Vec3::new(10.0, 0.0, 0.0),
        Vec3::zeros(),
        Deflections::default(),
    );
    i.channels = &channels;
    i.surface_rad = &surfaces;
    let out = aero::forces(&m, &i);
    assert!((out.cm - (0.25 - 0.2)).abs() < 1e-15, "{out:?}");
    // and an unknown surface is an unknown name
    let e = cfg.build_for(&["rudder"]).unwrap_err();
    assert_eq!(e.key_path, "aero.functions.cm");
    assert!(
        e.message.contains("flap_left_deflection_rad"),
        "{}",
        e.message
    );
}

/// Each of the 16 channels is its own variable: a function of `channel_N` alone reads
/// command N (values k / 32, exact in binary), the last channel included.
#[test]
fn every_channel_reaches_the_functions_by_its_index() {
    let channels: Vec<f64> = (1..=16).map(|k| k as f64 / 32.0).collect();
    for n in 0..16 {
        let cfg: AeroConfig = toml::from_str(&format!(
            "s_ref_m2 = 1.0\ncbar_ref_m = 1.0\n[functions]\ncm = \"channel_{n}\"\n"
        ))
        .expect("parses");
        let m = cfg.build_for(&[]).expect("builds");
        let mut i = input(
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::zeros(),
            Deflections::default(),
        );
        i.channels = &channels;
        assert_eq!(aero::forces(&m, &i).cm, channels[n], "channel_{n}");
    }
}

/// The rates enter through p_hat = p b / 2V, ..., which are 0 at V = 0, where every force
/// and moment is exactly 0.
#[test]
fn at_zero_airspeed_the_function_forms_forces_are_zero() {
    let m = model(
        "s_ref_m2 = 1.0\nb_ref_m = 2.0\ncbar_ref_m = 0.5\nmoment_axes = \"body\"\n[functions]\ncl = \"1 + q_hat\"\ncroll = \"-0.5 * p_hat\"\ncm = \"-10 * q_hat\"\n",
    );
    let out = aero::forces(
        &m,
        &input(
            Vec3::zeros(),
            Vec3::new(1.0, 2.0, 3.0),
            Deflections::default(),
        ),
    );
    assert_eq!(out.force_b, Vec3::zeros());
    assert_eq!(out.moment_b, Vec3::zeros());
    // p_hat at 10 m/s: 1 * 2 / 20 = 0.1; L = qbar S b (-0.05)
    let out = aero::forces(
        &m,
        &input(
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Deflections::default(),
        ),
    );
    let qbar = 0.5 * 1.1 * 100.0;
    assert!(
        (out.moment_b.x - qbar * 2.0 * -0.05).abs() < 1e-12,
        "{out:?}"
    );
    // NaN in, NaN out
    let out = aero::forces(
        &m,
        &input(
            Vec3::new(f64::NAN, 0.0, 0.0),
            Vec3::zeros(),
            Deflections::default(),
        ),
    );
    assert!(out.force_b.x.is_nan());
}

#[test]
fn derivative_keys_beside_functions_are_refused_at_the_key() {
    let e = build_error("s_ref_m2 = 1.0\ncl_alpha = 5.0\n[functions]\ncl = \"1\"\n");
    assert_eq!(e.key_path, "aero.cl_alpha");
    let e = build_error("s_ref_m2 = 1.0\n[functions]\ncl = \"1\"\n[cd_polar]\nk = 0.1\n");
    assert_eq!(e.key_path, "aero.cd_polar");
    let e = build_error("s_ref_m2 = 1.0\nforce_axes = \"body\"\ncl0 = 0.2\n");
    assert_eq!(e.key_path, "aero.force_axes");
}

#[test]
fn bad_functions_are_refused_at_their_key() {
    let e = build_error("s_ref_m2 = 1.0\n[functions]\ncl = \"2 * alpha_rad +\"\n");
    assert_eq!(e.key_path, "aero.functions.cl");
    assert!(e.message.contains("at character"), "{}", e.message);
    let e = build_error("s_ref_m2 = 1.0\n[functions]\ncl = \"2 * alfa\"\n");
    assert_eq!(e.key_path, "aero.functions.cl");
    assert!(e.message.contains("unknown name `alfa`"), "{}", e.message);
    let e = build_error("s_ref_m2 = 1.0\n[functions]\ncl = \"cd\"\ncd = \"cl * 0.1\"\n");
    assert!(e.message.contains("cycle"), "{}", e.message);
    let e = build_error("s_ref_m2 = 1.0\n[functions]\ncm = \"q_hat\"\n");
    assert_eq!(e.key_path, "aero.cbar_ref_m");
    let e = build_error("s_ref_m2 = 1.0\nb_ref_m = 1.0\n[functions]\ncn = \"-0.1 * r_hat\"\n");
    assert_eq!(e.key_path, "aero.moment_axes");
    let e = build_error("s_ref_m2 = 1.0\n[functions]\ncx = \"-0.02\"\n");
    assert_eq!(e.key_path, "aero.functions.cx");
    assert!(e.message.contains("force_axes"), "{}", e.message);
    let e = build_error(
        "s_ref_m2 = 1.0\n[functions]\ncl = \"t(alpha_deg)\"\n[tables.t]\nbreakpoints = [[0.0, 1.0]]\nvalues = [1.0]\n",
    );
    assert_eq!(e.key_path, "aero.tables.t");
    let e = build_error("s_ref_m2 = 1.0\n[functions]\nalpha_rad = \"1\"\n");
    assert!(e.message.contains("already an input"), "{}", e.message);
}

/// An airframe file with a bad function names the file, line and key.
#[test]
fn a_bad_function_in_an_airframe_file_is_located_in_the_file() {
    let text = plane_functions_text().replace("6.1639 * q_hat", "6.1639 * q_hatt");
    let e = Vehicle::from_toml("plane_functions.toml", &text).unwrap_err();
    assert_eq!(e.key, "aero.functions.cl");
    assert!(e.line > 1, "{e}");
    assert!(e.to_string().starts_with("plane_functions.toml:"), "{e}");
}

const DOC: &str = include_str!("../docs/aero-expressions.md");

/// docs/aero-expressions.md names every variable the function form reads, and its example
/// is the shipped function-form plane.
#[test]
fn the_reference_lists_every_variable_and_shows_the_shipped_example() {
    for name in sixdof::aero::functions::INPUTS {
        if let Some(k) = name.strip_prefix("channel_") {
            assert!(
                k == "0" || DOC.contains("`channel_0` .. `channel_15`"),
                "{name}"
            );
        } else {
            assert!(
                DOC.contains(&format!("`{name}`")),
                "docs/aero-expressions.md lacks `{name}`"
            );
        }
    }
    let example = DOC
        .rsplit("```toml\n")
        .next()
        .and_then(|b| b.split("```").next())
        .expect("an example block");
    let shown: toml::Table = toml::from_str(example).expect("the example parses");
    let file: toml::Table = toml::from_str(
        &std::fs::read_to_string(common::path(
            "tests/data/airframes/plane_functions_aero.toml",
        ))
        .expect("readable"),
    )
    .expect("parses");
    assert_eq!(
        shown, file,
        "the example of docs/aero-expressions.md is not the shipped file"
    );
}

/// The business jet's Mach factors, read back from its coefficients at M 0.6: Stengel's
/// modified Helmbold lift-slope factors (wing 1.1283, horizontal tail 1.1063, vertical tail
/// 1.0100) and the Prandtl factor on CD0 (1.2315), as evaluated independently when the
/// airframe held them as Mach tables (to the 5 digits printed then: 1e-4).
#[test]
#[allow(clippy::approx_constant)] // 1.1283 is Stengel's wing factor, not 2/sqrt(pi)
fn the_bizjets_mach_factors_are_stengels_at_mach_0_6() {
    let bizjet = sixdof::airframe::resolve("bizjet", std::path::Path::new(".")).expect("bizjet");
    let m = bizjet.aero.as_ref().expect("aero");
    let at = |alpha: f64, beta: f64| {
        let v = 200.0;
        let mut i = input(
            Vec3::new(
                alpha.cos() * beta.cos(),
                beta.sin(),
                alpha.sin() * beta.cos(),
            ) * v,
            Vec3::zeros(),
            Deflections::default(),
        );
        i.speed_of_sound_mps = v / 0.6;
        aero::forces(m, &i)
    };
    let (a, b) = (0.05, 0.05);
    let wing = (at(a, 0.0).cl - 0.1095) / (5.6575 * a);
    let htail = at(a, 0.0).cm / (-1.231 * a);
    let vtail = at(0.0, b).cy / (-0.7162 * b);
    let prandtl = (at(0.0, 0.0).cd - 0.0718 * 0.1095 * 0.1095) / 0.0255;
    eprintln!(
        "bizjet at M 0.6: wing {wing:.5}, horizontal tail {htail:.5}, vertical tail {vtail:.5}, Prandtl {prandtl:.5}"
    );
    for (got, want) in [
        (wing, 1.1283),
        (htail, 1.1063),
        (vtail, 1.0100),
        (prandtl, 1.2315),
    ] {
        assert!((got - want).abs() < 1e-4, "{got} against {want}");
    }
}
