//! A scenario's `[vehicle]` table varies the airframe (src/variation.rs): what it changes is
//! seen in the flight, measured against the closed-form answer.

use sixdof::sim::Scenario;
use std::path::Path;

const HOVER: &str = include_str!("scenarios/airframe_quadx_hover.toml");
const CRUISE: &str = include_str!("scenarios/airframe_cessna172_cruise.toml");

fn scenario(text: &str, extra: &str) -> Scenario {
    Scenario::from_toml(
        "t.toml",
        &format!("{text}\n{extra}"),
        Path::new("tests/scenarios"),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// At the nominal hover commands a quad 10 % heavier sinks with a = g (1 - 1/1.1): after
/// 1 s it has fallen a t^2 / 2 = 0.4458 m (it falls 0.4457 m). Tolerance 0.5 %: the
/// descent's drag (0.45 m/s at the end) is not in the closed form; without the variation
/// the quad holds its height to 1 mm (the scenario file's comment), 0.2 % of the sink.
#[test]
fn a_heavier_quad_sinks_at_the_closed_form_rate() {
    let s = scenario(HOVER, "[vehicle]\nmass_scale = 1.1\n");
    let mut w = s.world();
    let z0 = w.aux().ned_from_home_m.z;
    let g = w.aux().gravity_mps2;
    for _ in 0..250 {
        let cmd = s.commands_at(w.time_s());
        w.step(&cmd, true);
    }
    let sink = w.aux().ned_from_home_m.z - z0;
    let expected = 0.5 * g * (1.0 - 1.0 / 1.1);
    assert!(
        (sink / expected - 1.0).abs() < 0.005,
        "sank {sink:.4} m in 1 s, closed form {expected:.4} m"
    );
}

/// CL x 0.9 is exactly nine tenths of the lift coefficient at the same condition (the
/// factor multiplies the coefficient's total), the other five untouched.
#[test]
fn an_aero_scale_multiplies_its_coefficient_only() {
    let nominal = scenario(CRUISE, "").world();
    let scaled = scenario(CRUISE, "[vehicle.aero_scale]\nCL = 0.9\n").world();
    let (a, b) = (&nominal.aux().aero, &scaled.aux().aero);
    assert!(
        (b.cl - 0.9 * a.cl).abs() <= 1e-15 * a.cl.abs(),
        "{} vs {}",
        b.cl,
        a.cl
    );
    assert_eq!(
        (b.cd, b.cy, b.croll, b.cm, b.cn),
        (a.cd, a.cy, a.croll, a.cm, a.cn)
    );
}

/// Moving the CG 5 cm forward puts the aero reference point 5 cm aft of it (r = -d): the
/// moment about the CG gains r x F of the same force (at the same air data), to rounding.
#[test]
fn a_cg_offset_transfers_the_aero_moment() {
    let nominal = scenario(CRUISE, "").world();
    let moved = scenario(CRUISE, "[vehicle]\ncg_offset_body_m = [0.05, 0.0, 0.0]\n").world();
    let (a, b) = (&nominal.aux().aero, &moved.aux().aero);
    let r = nalgebra::Vector3::new(-0.05, 0.0, 0.0);
    let expected = a.moment_b + r.cross(&a.force_b);
    assert!(
        (b.moment_b - expected).norm() <= 1e-9 * a.force_b.norm(),
        "{:?} vs {:?}",
        b.moment_b,
        expected
    );
}

/// A factor out of range is refused with file:line and the key.
#[test]
fn a_bad_variation_names_its_line_and_key() {
    let text = format!("{HOVER}\n[vehicle]\nmass_scale = 0.0\n");
    let e = Scenario::from_toml("t.toml", &text, Path::new("tests/scenarios")).unwrap_err();
    assert_eq!(e.key, "vehicle.mass_scale");
    assert_eq!(e.line as usize, text.lines().count());
    assert!(e.message.contains("0.1..10"), "{}", e.message);
}
