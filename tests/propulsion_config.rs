//! The `[[propulsors]]` entries of an airframe file (src/propulsion/config.rs, keys.rs):
//! every kind parses and its axis is normalised; a bad value, an unknown key, a key of
//! another kind, a missing key and a bad table are errors naming the key (a schema error its
//! line too), the power mode's keys included; the module documentation's example is valid.

mod common;

use common::parse_propulsors as parse;
use sixdof::frames::Vec3;
use sixdof::propulsion::Propulsor;

/// Every kind parses from one file, the axis is normalised, and the kinds are as written.
#[test]
fn all_kinds_parse_and_axes_are_normalised() {
    let ps = parse(
        r#"
        [[propulsors]]
        kind = "rotor"
        name = "r0"
        channel = 0
        position_m = [0.1, 0.1, 0.0]
        axis = [0.0, 0.0, -2.0]
        spin = "cw"
        thrust_coefficient_n_per_rad2ps2 = 1e-5
        moment_coefficient_m = 0.016
        max_speed_radps = 1000.0
        time_constant_up_s = 0.02
        time_constant_down_s = 0.04

        [[propulsors]]
        kind = "propeller"
        name = "p"
        channel = 1
        position_m = [0.3, 0.0, 0.0]
        axis = [1.0, 0.0, 0.0]
        spin = "ccw"
        diameter_m = 0.254
        ct = { j = [0.0], value = [0.1] }
        cp = { j = [0.0, 1.0], value = [0.05, 0.01] }
        max_speed_radps = 1000.0
        time_constant_s = 0.05

        [[propulsors]]
        kind = "jet"
        name = "j"
        channel = 2
        position_m = [0.0, 0.0, 0.0]
        axis = [3.0, 0.0, 4.0]
        static_thrust_n = 1000.0
        time_constant_s = 1.0
        "#,
    )
    .unwrap();
    let kinds: Vec<_> = ps.iter().map(|p| p.kind().as_str()).collect();
    assert_eq!(kinds, ["rotor", "propeller", "jet"]);
    assert!((ps[0].axis_b - Vec3::new(0.0, 0.0, -1.0)).norm() < 1e-15);
    assert!((ps[2].axis_b - Vec3::new(0.6, 0.0, 0.8)).norm() < 1e-15);
}

/// Semantic errors name the key of the offending entry.
#[test]
fn validation_errors_name_the_key() {
    let base = |field: &str| {
        format!(
            r#"
            [[propulsors]]
            kind = "jet"
            name = "ok"
            channel = 0
            position_m = [0.0, 0.0, 0.0]
            axis = [1.0, 0.0, 0.0]
            static_thrust_n = 1000.0
            time_constant_s = 1.0

            [[propulsors]]
            kind = "rotor"
            name = "r"
            position_m = [0.0, 0.0, 0.0]
            spin = "cw"
            thrust_coefficient_n_per_rad2ps2 = 1e-5
            moment_coefficient_m = 0.016
            time_constant_up_s = 0.02
            time_constant_down_s = 0.04
            {field}
            "#
        )
    };
    let ok = "channel = 1\naxis = [0.0, 0.0, -1.0]\nmax_speed_radps = 1000.0";
    assert!(parse(&base(ok)).is_ok());
    let cases = [
        (
            "channel = 16\naxis = [0.0, 0.0, -1.0]\nmax_speed_radps = 1000.0",
            "propulsors[1].channel",
        ),
        (
            "channel = 1\naxis = [0.0, 0.0, 0.0]\nmax_speed_radps = 1000.0",
            "propulsors[1].axis",
        ),
        (
            "channel = 1\naxis = [0.0, 0.0, -1.0]\nmax_speed_radps = -5.0",
            "propulsors[1].max_speed_radps",
        ),
        (
            "channel = 1\naxis = [0.0, 0.0, -1.0]\nmax_speed_radps = 100.0\nidle_speed_radps = 200.0",
            "propulsors[1].idle_speed_radps",
        ),
        (
            "channel = 1\naxis = [0.0, 0.0, -1.0]\nmax_speed_radps = nan",
            "propulsors[1].max_speed_radps",
        ),
    ];
    for (field, key) in cases {
        let err = parse(&base(field)).unwrap_err();
        assert!(err.starts_with(&format!("{key}:")), "{field}: {err}");
    }
}

/// Unknown keys are rejected inside the `kind`-tagged entries too.
#[test]
fn unknown_keys_are_rejected() {
    let err = parse(
        r#"
        [[propulsors]]
        kind = "jet"
        name = "j"
        channel = 2
        position_m = [0.0, 0.0, 0.0]
        axis = [1.0, 0.0, 0.0]
        static_thrust_n = 1000.0
        time_constant_s = 1.0
        static_thrust_lbf = 200.0
        "#,
    )
    .unwrap_err();
    assert!(err.contains("static_thrust_lbf"), "{err}");
}

/// Tables: breakpoints must increase strictly; values and breakpoints must pair up.
#[test]
fn propeller_tables_are_checked() {
    let with = |ct: &str| {
        parse(&format!(
            r#"
            [[propulsors]]
            kind = "propeller"
            name = "p"
            channel = 1
            position_m = [0.3, 0.0, 0.0]
            axis = [1.0, 0.0, 0.0]
            spin = "ccw"
            diameter_m = 0.254
            ct = {ct}
            cp = {{ j = [0.0, 1.0], value = [0.05, 0.01] }}
            max_speed_radps = 1000.0
            time_constant_s = 0.05
            "#
        ))
    };
    let err = with("{ j = [0.0, 0.5, 0.5], value = [0.1, 0.09, 0.08] }").unwrap_err();
    assert!(err.starts_with("propulsors[0].ct.j:"), "{err}");
    let err = with("{ j = [0.0, 0.5], value = [0.1] }").unwrap_err();
    assert!(err.starts_with("propulsors[0].ct.value:"), "{err}");
}

/// Power-mode keys are checked: a speed-command key with `max_power_w` is an error naming
/// it, as are both power keys together, a missing or zero rotor inertia, an engine key
/// without a power key, an idle fraction above 1, a negative power, and a CP(0) <= 0.
#[test]
fn power_mode_keys_are_checked() {
    let base = |extra: &str, power: &str, inertia: &str| {
        parse(&format!(
            r#"
            [[propulsors]]
            kind = "propeller"
            name = "p"
            channel = 1
            position_m = [0.3, 0.0, 0.0]
            axis = [1.0, 0.0, 0.0]
            spin = "ccw"
            diameter_m = 0.254
            ct = {{ j = [0.0, 1.0], value = [0.1, 0.0] }}
            cp = {{ j = [0.0, 1.0], value = [0.05, 0.01] }}
            {power}
            {inertia}
            {extra}
            "#
        ))
    };
    let (pw, inertia) = ("max_power_w = 250.0", "rotor_inertia_kgm2 = 1e-4");
    assert!(base("", pw, inertia).is_ok());
    let cases = [
        (
            base("max_speed_radps = 1000.0", pw, inertia),
            "propulsors[0].max_speed_radps",
        ),
        (
            base("time_constant_s = 0.1", pw, inertia),
            "propulsors[0].time_constant_s",
        ),
        (
            base(
                "power_curve = { speed_radps = [0.0], value_w = [1.0] }",
                pw,
                inertia,
            ),
            "propulsors[0].power_curve",
        ),
        (base("", pw, ""), "propulsors[0].rotor_inertia_kgm2"),
        (
            base("", pw, "rotor_inertia_kgm2 = 0.0"),
            "propulsors[0].rotor_inertia_kgm2",
        ),
        (
            base(
                "max_speed_radps = 1000.0\ntime_constant_s = 0.1\nmax_torque_nm = 1.0",
                "",
                "",
            ),
            "propulsors[0].max_torque_nm",
        ),
        (
            base("idle_power_fraction = 1.5", pw, inertia),
            "propulsors[0].idle_power_fraction",
        ),
        (
            base("", "max_power_w = -1.0", inertia),
            "propulsors[0].max_power_w",
        ),
        (
            base(
                "",
                "power_curve = { speed_radps = [0.0, 100.0], value_w = [0.0, -5.0] }",
                inertia,
            ),
            "propulsors[0].power_curve.value_w",
        ),
        (
            base(
                "throttle_curve = { command = [0.0, 1.0], value = [0.0, -1.0] }",
                pw,
                inertia,
            ),
            "propulsors[0].throttle_curve.value",
        ),
    ];
    for (result, key) in cases {
        let err = result.unwrap_err();
        assert!(err.starts_with(&format!("{key}:")), "{key}: {err}");
    }
    let err = base("", pw, inertia)
        .map(|_| ())
        .and_then(|_| {
            parse(
                r#"
                [[propulsors]]
                kind = "propeller"
                name = "p"
                channel = 1
                position_m = [0.3, 0.0, 0.0]
                axis = [1.0, 0.0, 0.0]
                spin = "ccw"
                diameter_m = 0.254
                ct = { j = [0.0, 1.0], value = [0.1, 0.0] }
                cp = { j = [0.0, 1.0], value = [0.0, 0.01] }
                max_power_w = 250.0
                rotor_inertia_kgm2 = 1e-4
                "#,
            )
            .map(|_| ())
        })
        .unwrap_err();
    assert!(err.starts_with("propulsors[0].cp.value:"), "{err}");
}

const JET_ENTRY: &str = r#"
[[propulsors]]
kind = "jet"
name = "j"
channel = 2
position_m = [0.0, 0.0, 0.0]
axis = [1.0, 0.0, 0.0]
static_thrust_n = 1000.0
time_constant_s = 1.0
"#;

/// A schema error in the second entry is reported on its line (line 19 here: each entry is
/// a blank line and 8 lines of keys), keyed `propulsors[1]`: the entries are plain
/// tables, not serde-tagged enums (which lose the position).
#[test]
fn parse_errors_point_at_the_entry_and_line() {
    let text = format!("{JET_ENTRY}{JET_ENTRY}static_thrust_lbf = 2.0\n");
    let err = parse(&text).unwrap_err();
    assert!(
        err.starts_with("test.toml:19:1: propulsors[1].static_thrust_lbf:"),
        "{err}"
    );
}

/// A key of another kind is an error naming it (spin means nothing for a jet).
#[test]
fn keys_of_another_kind_are_rejected() {
    let err = parse(&format!("{JET_ENTRY}spin = \"cw\"\n")).unwrap_err();
    assert!(err.starts_with("propulsors[0].spin:"), "{err}");
    assert!(err.contains("does not apply to kind = \"jet\""), "{err}");
}

/// A key the kind requires is missing: named in full.
#[test]
fn missing_required_keys_are_named() {
    let text = JET_ENTRY.replace("static_thrust_n = 1000.0\n", "");
    let err = parse(&text).unwrap_err();
    assert!(err.starts_with("propulsors[0].static_thrust_n:"), "{err}");
    assert!(err.contains("missing key"), "{err}");
}

/// The TOML example in the module documentation of src/propulsion/config.rs is a valid file: every
/// kind builds (the example names repeat across kinds, so each entry is built alone).
#[test]
fn documented_example_parses() {
    let source = include_str!("../src/propulsion/config.rs");
    let toml = doc_block(source, "//! ```toml");
    let f: common::PropulsorsFile = sixdof::config::from_str("doc.toml", &toml).unwrap();
    assert_eq!(f.propulsors.len(), 5);
    for (i, cfg) in f.propulsors.iter().enumerate() {
        Propulsor::from_config(cfg, i).unwrap();
    }
}

/// The lines of the first fenced block opened by `fence` in a file's `//!` documentation.
fn doc_block(source: &str, fence: &str) -> String {
    source
        .lines()
        .skip_while(|l| l.trim() != fence)
        .skip(1)
        .take_while(|l| l.trim() != "//! ```")
        .map(|l| l.trim_start_matches("//!").trim_start_matches(' '))
        .collect::<Vec<_>>()
        .join("\n")
}
