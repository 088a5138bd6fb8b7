//! The simulation parameters (src/sim/params.rs, docs/params.md) as the world applies them:
//! each one measured in what it changes, not just stored. The socket side (PX4 link, GCS
//! parameter protocol) is tests/params_link.rs.

mod common;

use sixdof::atmosphere::{DrydenParameters, Severity};
use sixdof::link::{self, RunConfig};
use sixdof::propulsion::PropulsionInput;
use sixdof::sim::params::{Kind, PARAMS, ParamSpec};
use sixdof::sim::{Param, Scenario, Source, World};
use std::path::Path;

fn scenario(text: &str) -> Scenario {
    Scenario::from_toml("test.toml", text, Path::new(".")).unwrap_or_else(|e| panic!("{e}"))
}

/// docs/params.md lists exactly the registry: name, unit, range, in index order.
#[test]
fn the_reference_table_is_the_registry() {
    let doc = std::fs::read_to_string(common::path("docs/params.md")).unwrap();
    let rows: Vec<Vec<String>> = doc
        .lines()
        .filter(|l| l.starts_with("| `SIM_"))
        .map(|l| l.split('|').map(|c| c.trim().to_string()).collect())
        .collect();
    assert_eq!(rows.len(), PARAMS.len(), "one row per parameter");
    for (row, spec) in rows.iter().zip(PARAMS.iter()) {
        assert_eq!(row[1], format!("`{}`", spec.name), "index order");
        let unit = if spec.unit.is_empty() { "-" } else { spec.unit };
        assert_eq!(row[2], unit, "{}", spec.name);
        let (lo, hi) = row[4].split_once(" .. ").expect("range LO .. HI");
        assert_eq!(lo.parse::<f64>().unwrap(), spec.min, "{} min", spec.name);
        assert_eq!(hi.parse::<f64>().unwrap(), spec.max, "{} max", spec.name);
    }
}

/// A sphere held at 100 m/s, 100 m above the ground: the Dryden model then runs at a
/// constant height and airspeed, as the MIL-F-8785C intensities are defined.
fn held_sphere(dt_s: f64, seed: u64) -> World {
    let mut w = scenario(&format!(
        "airframe = \"sphere\"\nduration_s = 1.0\ndt_s = {dt_s}\n\
         [initial]\nlat_deg = 47.4\nlon_deg = 8.5\nalt_m = 588.0\nhome_alt_m = 488.0\n\
         velocity_body_mps = [100.0, 0.0, 0.0]\n[environment]\nseed = {seed}\n"
    ))
    .world();
    w.hold_until_armed();
    w.set_sensors_enabled(false);
    w
}

/// SIM_WIND_TURB 1..3: the RMS of each turbulence component over a long run is the
/// MIL-F-8785C low-altitude intensity of the severity at that height (sigma_w = 0.1 W20,
/// sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h[ft])^0.4), within 10 %. Over 6000 s
/// at 100 m/s the longest scale length, L_u = 262 m at 100 m (L/V = 2.6 s), gives about
/// 1100 independent samples: the RMS of a component then scatters by about 2 % (1 sigma),
/// so 10 % is five sigma away for a correct model, while a wrong severity (a factor of 1.5
/// or 2 between them) or a wrong axis law fails it.
#[test]
fn turbulence_rms_per_axis_is_the_dryden_intensity_of_the_severity() {
    let dt = 0.01;
    let steps = (6000.0 / dt) as usize;
    for (level, severity) in [
        (1.0, Severity::Light),
        (2.0, Severity::Moderate),
        (3.0, Severity::Severe),
    ] {
        // a seed of its own for each severity: three independent realisations
        let mut w = held_sphere(dt, level as u64);
        w.set_param(Param::WindTurb, level, Source::Live).unwrap();
        assert_eq!(w.param(Param::WindTurb), level);
        let mut sum_sq = [0.0f64; 3];
        for _ in 0..steps {
            w.step(&[0.0; 16], false);
            let t = w.environment().wind.turbulence_ned();
            for i in 0..3 {
                sum_sq[i] += t[i] * t[i];
            }
        }
        let expected = DrydenParameters::mil_f_8785c(severity, None, 100.0).sigma_uvw_mps;
        for i in 0..3 {
            let rms = (sum_sq[i] / steps as f64).sqrt();
            let err = rms / expected[i] - 1.0;
            eprintln!(
                "{severity:?} axis {i}: RMS {rms:.4} m/s, sigma {:.4} m/s ({:+.1} %)",
                expected[i],
                100.0 * err
            );
            assert!(
                err.abs() < 0.10,
                "{severity:?} axis {i}: RMS {rms:.4} m/s vs sigma {:.4} m/s ({:+.1} %)",
                expected[i],
                100.0 * err
            );
        }
    }
}

/// SIM_WIND_TURB 0 switches the turbulence off: the wind is the steady wind again.
#[test]
fn turbulence_level_zero_is_still_air_again() {
    let mut w = held_sphere(0.01, 7);
    w.set_param(Param::WindTurb, 3.0, Source::Live).unwrap();
    w.step(&[0.0; 16], false);
    assert!(w.environment().wind.turbulence_ned().norm() > 0.0);
    w.set_param(Param::WindTurb, 0.0, Source::Live).unwrap();
    w.step(&[0.0; 16], false);
    assert_eq!(w.environment().wind.turbulence_ned().norm(), 0.0);
}

/// SIM_WIND_SPD/DIR are the steady wind of the environment, both ways: a file's
/// `steady_ned_mps` reads back as speed and the direction it comes from, and setting them
/// writes the vector (8 m/s from the east: the air moves west, [0, -8, 0]).
#[test]
fn wind_parameters_are_the_steady_wind_read_and_written() {
    let mut w = scenario(
        "airframe = \"sphere\"\nduration_s = 1.0\n[initial]\nlat_deg = 47.4\nlon_deg = 8.5\n\
         alt_m = 600.0\n[environment.wind]\nsteady_ned_mps = [-3.0, -4.0, 0.5]\n",
    )
    .world();
    assert!((w.param(Param::WindSpd) - 5.0).abs() < 1e-12);
    // from north-east-ish: the air moves south-west, so it comes from atan2(4, 3)
    let from = 4.0f64.atan2(3.0).to_degrees();
    assert!((w.param(Param::WindDir) - from).abs() < 1e-9);
    w.set_param(Param::WindDir, 90.0, Source::Live).unwrap();
    w.set_param(Param::WindSpd, 8.0, Source::Live).unwrap();
    let v = w.environment().wind.steady_ned();
    assert!(v.x.abs() < 1e-12 && (v.y + 8.0).abs() < 1e-12, "{v:?}");
    assert_eq!(v.z, 0.5, "the vertical component is kept");
}

/// The quad hovering at its trim, then SIM_ENGINE_FAIL = 1 (SIM_ENGINE_MUL 0 by default):
/// at the same state the first propulsor's wrench is gone, and nothing else changed. The
/// change of angular acceleration is -I^-1 M0 and of the specific force -F0/m (M0, F0: the
/// front-right rotor's moment and force), to 1e-9 relative (the rates are the same, so the
/// gyroscopic terms cancel; what is left is rounding). Its signs: the front-right rotor
/// lifted the right front corner and turned the body left by its CCW drag torque, so without
/// it the quad rolls right (p' > 0), pitches nose down (q' < 0) and yaws left (r' < 0).
#[test]
fn a_failed_engine_removes_its_thrust_and_the_torque_it_made() {
    let s = common::scenario("airframe_quadx_hover.toml");
    let mut w = s.world();
    w.step(&s.commands_at(0.0), true);
    let before = w.evaluate_auxiliary();
    let p0 = &w.vehicle().propulsors[0];
    let input = PropulsionInput {
        v_air_b: before.air_velocity_b,
        omega_b: before.omega_earth_b,
        density_kgpm3: before.air.density_kgpm3,
        altitude_m: before.geodetic.alt_m,
    };
    let out0 = p0.wrench(&w.propulsor_states()[0], &input);
    assert!(
        out0.thrust_n > 3.0,
        "the rotor carries a quarter of the weight"
    );
    w.set_param(Param::EngineFail, 1.0, Source::Live).unwrap();
    let after = w.evaluate_auxiliary();
    let mass = &w.vehicle().mass;
    let d_omega_dot = after.omega_dot_b - before.omega_dot_b;
    let expected = -(mass.inertia_inv * out0.wrench.moment_b);
    assert!(
        (d_omega_dot - expected).norm() < 1e-9 * expected.norm(),
        "{d_omega_dot:?} vs {expected:?}"
    );
    let d_f = after.specific_force_b - before.specific_force_b;
    let expected_f = -out0.wrench.force_b / mass.mass_kg;
    assert!((d_f - expected_f).norm() < 1e-9 * expected_f.norm());
    assert!(d_omega_dot.x > 0.0 && d_omega_dot.y < 0.0 && d_omega_dot.z < 0.0);
    // half power: SIM_ENGINE_MUL 0.5 leaves half of it
    w.set_param(Param::EngineMul, 0.5, Source::Live).unwrap();
    let half = w.evaluate_auxiliary();
    let d_half = half.omega_dot_b - before.omega_dot_b;
    assert!((d_half - 0.5 * expected).norm() < 1e-9 * expected.norm());
}

/// A mask naming a propulsor the vehicle has not got is refused and changes nothing.
#[test]
fn an_engine_mask_beyond_the_vehicle_is_refused() {
    let mut w = common::scenario("airframe_quadx_hover.toml").world();
    let e = w
        .set_param(Param::EngineFail, 16.0, Source::Live)
        .unwrap_err();
    assert!(e.to_string().contains("0..15"), "{e}");
    assert_eq!(w.param(Param::EngineFail), 0.0);
    assert!(
        w.param_changes().is_empty(),
        "a refused value is not a change"
    );
}

/// SIM_SERVO_STUCK: the plane's elevator (channel 7) frozen at its trim while the
/// autopilot commands full down; the aileron (channel 5), not stuck, follows its command.
/// Clearing the bit frees it.
#[test]
fn a_stuck_servo_holds_its_value_while_the_others_move() {
    let s = common::scenario("airframe_plane_cruise.toml");
    let mut w = s.world();
    let trim = s.commands_at(0.0);
    w.step(&trim, true);
    let index = |ch: usize| {
        w.actuators()
            .surfaces()
            .iter()
            .position(|s| s.channel == ch)
            .unwrap()
    };
    let (elevator, aileron) = (index(7), index(5));
    let held = w.actuators().surface_deflections_rad()[elevator];
    w.set_param(Param::ServoStuck, 128.0, Source::Live).unwrap();
    let mut cmd = trim;
    cmd[7] = 1.0;
    cmd[5] = 0.5;
    for _ in 0..100 {
        w.step(&cmd, true);
    }
    let d = w.actuators().surface_deflections_rad();
    assert!(
        (d[elevator] - held).abs() < 1e-12,
        "elevator stuck at {held}"
    );
    let aileron_target = w.actuators().surface_targets_rad()[aileron];
    assert!(
        (d[aileron] - aileron_target).abs() < 1e-3,
        "aileron follows: {} rad, target {aileron_target} rad",
        d[aileron]
    );
    w.set_param(Param::ServoStuck, 0.0, Source::Live).unwrap();
    for _ in 0..100 {
        w.step(&cmd, true);
    }
    let d = w.actuators().surface_deflections_rad()[elevator];
    assert!(
        (d - held).abs() > 0.05,
        "freed, the elevator moves ({d} rad)"
    );
}

/// A scenario's `[[param_changes]]` fire at their times, in order, logged with the time and
/// the source; the CSV's `param_changes` column steps there; two runs give identical bytes.
#[test]
fn scheduled_changes_fire_at_their_time_and_show_in_the_log() {
    let text = "airframe = \"sphere\"\nduration_s = 2.0\n\
                [initial]\nlat_deg = 47.4\nlon_deg = 8.5\nalt_m = 1000.0\nhome_alt_m = 488.0\n\
                [params]\nSIM_WIND_SPD = 3.0\n\
                [[param_changes]]\nt_s = 1.0\nSIM_WIND_SPD = 9.0\nSIM_WIND_DIR = 180.0\n";
    let s = scenario(text);
    let mut a = Vec::new();
    sixdof::sim::fly(&s, &mut a, false).unwrap();
    let mut b = Vec::new();
    sixdof::sim::fly(&s, &mut b, false).unwrap();
    assert_eq!(a, b, "deterministic");
    let t = common::Table::parse(std::str::from_utf8(&a).unwrap());
    let before = t.at(0.996);
    let after = t.at(1.004);
    let (c, wn) = (t.col("param_changes"), t.col("wind_north_mps"));
    assert_eq!(before[c], 1.0, "the file's [params] is one change");
    assert_eq!(after[c], 3.0, "two more at 1 s");
    assert!((before[wn] + 3.0).abs() < 1e-12, "3 m/s from the north");
    assert!((after[wn] - 9.0).abs() < 1e-12, "9 m/s from the south");
}

/// A bad name or value in a file is refused with file:line:key before anything flies.
#[test]
fn bad_parameters_in_a_file_name_the_line_and_key() {
    let text = "airframe = \"sphere\"\nduration_s = 2.0\n\
                [initial]\nlat_deg = 47.4\nlon_deg = 8.5\nalt_m = 1000.0\n\
                [params]\nSIM_WIND_TURB = 5\n";
    let e = Scenario::from_toml("w.toml", text, Path::new(".")).unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("w.toml:8:"), "{msg}");
    assert!(msg.contains("params.SIM_WIND_TURB"), "{msg}");
    let text = text.replace("SIM_WIND_TURB = 5", "SIM_WIND_SPEED = 5");
    let msg = Scenario::from_toml("w.toml", &text, Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("unknown parameter `SIM_WIND_SPEED`"), "{msg}");
}

/// quadx at rest at PX4's home, with `tail` (a `[params]` table or a `[[param_changes]]`
/// entry) after its `[initial]`: the text of a world file.
fn world_text(tail: &str) -> String {
    format!(
        "[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 488.0\n\
         on_ground = true\n{tail}"
    )
}

/// The two files that set parameters, each through the door that reads it: a world file
/// (`sixdof run --world`, [`link::world_for`]) and a scenario file (`sixdof fly`); the
/// world, or the error with the file and the line of the text it was given.
fn through_files(
    tag: &str,
    tail: &str,
) -> [(String, String, Result<World, sixdof::config::ConfigError>); 2] {
    let world = world_text(tail);
    let dir = std::env::temp_dir().join(format!("sixdof-params-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{tag}.toml"));
    std::fs::write(&path, &world).unwrap();
    let from_world_file = link::world_for(&RunConfig {
        world: Some(path.clone()),
        ..RunConfig::default()
    });
    std::fs::remove_file(&path).ok();
    let scenario = format!("airframe = \"quadx\"\nduration_s = 2.0\n{world}");
    let name = format!("{tag}.toml");
    let from_scenario = Scenario::from_toml(&name, &scenario, Path::new(".")).map(|s| s.world());
    [
        (path.display().to_string(), world, from_world_file),
        (name, scenario, from_scenario),
    ]
}

/// The real-valued parameters of the registry.
fn real_params() -> Vec<&'static ParamSpec> {
    let real: Vec<_> = PARAMS.iter().filter(|s| s.kind == Kind::Real).collect();
    assert!(real.len() >= 10, "the registry's real-valued parameters");
    real
}

/// The 1-based line of `text` that sets `name`.
fn line_of(text: &str, name: &str) -> usize {
    1 + text
        .lines()
        .position(|l| l.starts_with(&format!("{name} =")))
        .unwrap()
}

/// NaN, +inf and -inf (TOML's `nan`, `inf`, `-inf`) for every real-valued parameter, in a
/// file's `[params]` and in a `[[param_changes]]` entry, of a world file and of a scenario
/// file: refused before anything flies, with file:line:column: key pointing at the line
/// that wrote the value, and the reason.
#[test]
fn non_finite_values_of_every_real_parameter_are_refused_in_files_at_their_line() {
    let mut refused = 0;
    for spec in real_params() {
        let name = spec.name;
        for literal in ["nan", "inf", "-inf"] {
            for (table, key) in [
                (
                    format!("[params]\n{name} = {literal}\n"),
                    format!("params.{name}"),
                ),
                (
                    format!("[[param_changes]]\nt_s = 1.0\n{name} = {literal}\n"),
                    format!("param_changes[0].{name}"),
                ),
            ] {
                let tag = format!("{name}-{literal}-{}", key.len());
                for (file, text, result) in through_files(&tag, &table) {
                    let Err(e) = result else {
                        panic!("{file}: {name} = {literal} was taken");
                    };
                    let line = line_of(&text, name);
                    let msg = e.to_string();
                    assert_eq!(
                        (e.file.as_str(), e.line, e.key.as_str()),
                        (file.as_str(), line, key.as_str()),
                        "{msg}"
                    );
                    assert!(msg.starts_with(&format!("{file}:{line}:")), "{msg}");
                    assert!(msg.contains("is outside"), "{msg}");
                    refused += 1;
                }
            }
        }
    }
    eprintln!("{refused} non-finite values refused at their line");
}

/// Subnormal numbers in files (the smallest, 4.9e-324, and the largest, 2.2e-308, of either
/// sign) are finite numbers like any other: for every real-valued parameter, taken where
/// its range holds them, in force from the start (`[params]`) or from their time
/// (`[[param_changes]]` at 0 s, applied by the first step), read back as set (to the
/// subnormal's own scale: a parameter stored in other units, the magnetometer's tesla,
/// may round a subnormal further); refused at their line where the range does not.
#[test]
fn subnormal_values_in_files_are_taken_where_the_range_holds_them() {
    let subnormals = [
        f64::from_bits(1),
        -f64::from_bits(1),
        f64::from_bits(0x000F_FFFF_FFFF_FFFF),
        -f64::from_bits(0x000F_FFFF_FFFF_FFFF),
    ];
    assert!(subnormals.iter().all(|v| v.is_subnormal()));
    let (mut taken, mut refused) = (0, 0);
    for spec in real_params() {
        let name = spec.name;
        for v in subnormals {
            let in_range = v >= spec.min && v <= spec.max;
            for (scheduled, table) in [
                (false, format!("[params]\n{name} = {v:e}\n")),
                (
                    true,
                    format!("[[param_changes]]\nt_s = 0.0\n{name} = {v:e}\n"),
                ),
            ] {
                let tag = format!("{name}-{}-{scheduled}", v.to_bits());
                for (file, text, result) in through_files(&tag, &table) {
                    match result {
                        Ok(mut w) => {
                            assert!(in_range, "{file}: {name} = {v:e} was taken");
                            if scheduled {
                                w.step(&[0.0; 16], false);
                            }
                            let got = w.param(spec.param);
                            assert!(
                                (got - v).abs() <= f64::MIN_POSITIVE,
                                "{file}: {name} = {v:e} reads {got:e}"
                            );
                            taken += 1;
                        }
                        Err(e) => {
                            assert!(!in_range, "{file}: {name} = {v:e} in range: {e}");
                            assert_eq!(e.line, line_of(&text, name), "{e}");
                            assert!(e.to_string().contains("is outside"), "{e}");
                            refused += 1;
                        }
                    }
                }
            }
        }
    }
    assert!(taken > 0 && refused > 0);
    eprintln!("subnormals in files: {taken} taken, {refused} refused (negative, range from 0)");
}
