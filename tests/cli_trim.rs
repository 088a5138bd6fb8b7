//! `sixdof trim` as a user runs it: what it refuses, what it says when no steady flight
//! exists, and how it names what it prints.

use std::process::{Command, Output, Stdio};

fn sixdof() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sixdof"))
}

fn trim(args: &[&str]) -> Output {
    sixdof()
        .arg("trim")
        .args(args)
        .output()
        .expect("run sixdof")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// No Rust panic message on stderr (a panic exits 101 and prints `panicked at`).
fn assert_no_panic(out: &Output) {
    let err = text(&out.stderr);
    assert!(
        out.status.code() != Some(101) && !err.contains("panicked"),
        "a panic: {err}"
    );
}

/// The NESC sphere and brick have no motor and no surface: nothing to trim, said plainly
/// (exit 2, bad input), not a panic inside the solver.
#[test]
fn trim_of_an_airframe_without_controls_is_refused_by_name() {
    for name in ["sphere", "brick"] {
        let out = trim(&[name]);
        assert_no_panic(&out);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains(&format!("{name} has no controls to trim")),
            "{name}: {err}"
        );
    }
}

/// A reader that has gone (`sixdof trim ... | head -0`) is no error: exit 0, no panic. The
/// pipe's read end is closed before the process starts, so every write meets EPIPE.
#[test]
fn trim_into_a_closed_pipe_ends_quietly() {
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let out = sixdof()
        .args([
            "trim",
            "cessna172",
            "--airspeed",
            "55",
            "--altitude",
            "1000",
        ])
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .expect("run sixdof");
    assert_no_panic(&out);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(out.stderr.is_empty(), "quiet: {}", text(&out.stderr));
}

/// quadx has no aerodynamic model, so its only trim is hover: an airspeed cannot be
/// honoured and is refused (exit 2) instead of printing a hover trim as if it were one.
#[test]
fn trim_refuses_an_airspeed_for_a_hover_only_airframe() {
    let out = trim(&["quadx", "--airspeed", "10"]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--airspeed 10") && err.contains("hover only"),
        "{err}"
    );
    assert!(
        out.stdout.is_empty(),
        "no trim printed: {}",
        text(&out.stdout)
    );
}

/// A hover is level and at rest: a climb angle or a turn rate without an airspeed is
/// refused, naming both options.
#[test]
fn trim_refuses_a_climb_or_turn_in_hover() {
    let out = trim(&["quadx", "--turn-rate", "10", "--climb-deg", "5"]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--climb-deg") && err.contains("--turn-rate"),
        "{err}"
    );
}

/// Without --airspeed a fixed wing trims at the cruise speed its airframe file gives
/// (`[trim] cruise_airspeed_mps`; the Ultra Stick's is UMN's 17 m/s), not a hover it cannot
/// do: a converged flight trim at exactly that speed.
#[test]
fn trim_of_a_fixed_wing_without_airspeed_flies_at_its_cruise_speed() {
    let out = trim(&["plane"]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(stdout.starts_with("flight trim of plane"), "{stdout}");
    assert!(stdout.contains("airspeed 17.000 m/s"), "{stdout}");
    assert!(stdout.contains("(converged)"), "{stdout}");
}

/// A fixed wing whose file gives no cruise speed (the Cessna 172 without its `[trim]`
/// table) and whose propeller points forward cannot hover: without --airspeed the trim is
/// refused with the upward thrust it has (none) against its weight and the missing key,
/// instead of a failed hover solve.
#[test]
fn trim_of_a_fixed_wing_without_a_cruise_speed_says_it_cannot_hover() {
    let text_c172 = include_str!("../airframes/cessna172.toml");
    let stripped = &text_c172[..text_c172.find("\n[trim]").expect("a [trim] table")];
    let dir = std::env::temp_dir().join(format!("sixdof-nocruise-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("c172_no_cruise.toml");
    std::fs::write(&file, stripped).unwrap();
    let out = trim(&[file.to_str().unwrap()]);
    std::fs::remove_dir_all(&dir).ok();
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("cessna172 cannot hover")
            && err.contains("--airspeed")
            && err.contains("cruise_airspeed_mps"),
        "{err}"
    );
}

/// The business jet trims pitch with its stabilator, as Stengel's FLIGHT does (its
/// AeroModelMach CLdS, CmdS): at FLIGHT's example condition, 98.5 m/s at 3052 m, the
/// stabilator (channel 4) is solved for and the elevator (channel 1) stays at exactly zero.
#[test]
fn bizjet_trims_with_its_stabilator_and_the_elevator_at_zero() {
    let out = trim(&["bizjet", "--airspeed", "98.5", "--altitude", "3052"]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(stdout.contains("(converged)"), "{stdout}");
    let line = |prefix: &str| {
        stdout
            .lines()
            .find(|l| l.trim_start().starts_with(prefix))
            .unwrap_or_else(|| panic!("no `{prefix}` in\n{stdout}"))
            .to_string()
    };
    let stab = line("channel  4 (stabilator):");
    let value: f64 = stab.split(':').nth(1).unwrap().trim().parse().unwrap();
    assert!(value > 0.05, "the stabilator trims nose up: {stab}");
    assert!(
        line("channel  1 (elevator):").contains("+0.000000 (held"),
        "{stdout}"
    );
}

/// The Cessna 172's service ceiling is 4,100 m (13,500 ft, Cessna 172S POH sec. 5): at
/// 20,000 m, 55 m/s it cannot fly. The trim says it found no steady flight, names the
/// controls it ran out of (the elevator at full deflection, the throttle at full power) and
/// the envelope, exits 1, and writes no scenario.
#[test]
fn trim_beyond_the_ceiling_names_the_limits_and_writes_nothing() {
    let dir = std::env::temp_dir().join(format!("sixdof-ceiling-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("trimmed.toml");
    let out = trim(&[
        "cessna172",
        "--airspeed",
        "55",
        "--altitude",
        "20000",
        "--write-scenario",
        scenario.to_str().unwrap(),
    ]);
    let written = scenario.exists();
    std::fs::remove_dir_all(&dir).ok();
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("no steady flight found"), "{err}");
    assert!(
        err.contains("(elevator) at -1") && err.contains("(prop throttle) at +1"),
        "names what ran out: {err}"
    );
    assert!(err.contains("ceiling"), "{err}");
    assert!(
        err.contains("(the vehicle's own limits)"),
        "whose limit: {err}"
    );
    assert!(!written, "an unconverged trim wrote {}", scenario.display());
}

/// The Ultra Stick at 5 m/s (it would need CL = 2 m g / (rho V^2 S) = 4.3 there, three
/// times what a wing gives before it stalls) runs alpha to the top of trim's search range
/// with no control at its end: the message says the bound is the solver's search range,
/// with the range, and what that means for a wing, and not that the vehicle's controls
/// ran out.
#[test]
fn trim_out_of_its_search_range_says_the_range_is_the_solvers() {
    let out = trim(&["plane", "--airspeed", "5"]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains(
            "alpha at +25 deg, the bound of trim's search (a fixed wing's range, -15..+25 deg)"
        ),
        "{err}"
    );
    assert!(
        err.contains("what ran out is the solver's search range, not the vehicle")
            && err.contains("below its stall speed"),
        "{err}"
    );
    assert!(!err.contains("the vehicle's own limits"), "{err}");
}

/// A multirotor with body drag (the quadx with an `[aero]` table of 0.01 m^2 drag area)
/// flies forward by tilting its thrust nose down, atan(drag / weight): at 10 m/s its rotor
/// drag (4 x 1.75e-4 N s^2/(rad m) x ~830 rad/s x 10 m/s cos(alpha) = 5.4 N) and body drag
/// (qbar S CD = 0.58 N at 588 m) against its weight (15.2 N) give 21.5 deg, past a fixed
/// wing's -15 deg bound. Its trim searches a rotorcraft's range and converges there (within
/// 2 deg of the hand figure: the rotor speeds differ from the hover's).
#[test]
fn a_multirotor_with_body_drag_trims_nose_down_past_a_wings_alpha_range() {
    let dir = std::env::temp_dir().join(format!("sixdof-dragquad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("dragquad.toml");
    std::fs::write(
        &file,
        "extends = \"quadx\"\nname = \"dragquad\"\n[aero]\ns_ref_m2 = 0.01\ncd0 = 1.0\n",
    )
    .unwrap();
    let out = trim(&[file.to_str().unwrap(), "--airspeed", "10"]);
    std::fs::remove_dir_all(&dir).ok();
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(stdout.contains("(converged)"), "{stdout}");
    let alpha: f64 = stdout
        .split("alpha ")
        .nth(1)
        .and_then(|r| r.split(" deg").next())
        .and_then(|a| a.trim().parse().ok())
        .unwrap_or_else(|| panic!("an alpha in {stdout}"));
    assert!((alpha + 21.5).abs() < 2.0, "alpha {alpha} deg: {stdout}");
}

/// `trim hexax --param SIM_ENGINE_FAIL=1`: with PX4's motor 1 (channel 0) dead, the hover
/// of the other five leaves motor 2 (channel 1, opposite it) at 0, a limit the JSON lists in
/// `at_limits`; the text flags that channel and names the failed one, which is no unknown.
#[test]
fn trim_text_flags_a_motor_at_its_limit_and_names_the_failed_one() {
    let out = trim(&["hexax", "--param", "SIM_ENGINE_FAIL=1"]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(
        stdout.contains("channel  1 (motor2_left throttle): +0.000000 (AT ITS LIMIT)"),
        "{stdout}"
    );
    assert!(
        stdout.contains("channel  0 (motor1_right throttle): failed (SIM_ENGINE_FAIL)"),
        "{stdout}"
    );
    assert_eq!(stdout.matches("AT ITS LIMIT").count(), 1, "{stdout}");
}

/// A near miss of a built-in airframe's name is answered with the name meant, by every
/// command that takes one, and with no internal names in the message.
#[test]
fn a_near_miss_airframe_name_gets_the_builtin_meant() {
    for args in [
        &["trim", "quadxx"][..],
        &["linearize", "hexa"],
        &["check", "quadxx"],
    ] {
        let out = sixdof().args(args).output().expect("run sixdof");
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        let meant = if args[1] == "hexa" { "hexax" } else { "quadx" };
        assert!(
            err.contains(&format!(
                "unknown airframe `{}` (did you mean `{meant}`?)",
                args[1]
            )),
            "{args:?}: {err}"
        );
        assert!(!err.contains("world builder"), "{args:?}: {err}");
    }
}

/// Each trimmed channel is printed with what it drives (cessna172: 0 ailerons, 1 elevator,
/// 2 the propeller's throttle, 3 rudder and nose-wheel steering), so a reader need not open
/// the airframe file.
#[test]
fn trim_names_each_channel_by_what_it_drives() {
    let out = trim(&["cessna172", "--airspeed", "55", "--altitude", "1000"]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    for line in [
        "channel  0 (ailerons):",
        "channel  1 (elevator):",
        "channel  2 (prop throttle):",
        "channel  3 (rudder, nose steering):",
    ] {
        assert!(stdout.contains(line), "missing `{line}` in\n{stdout}");
    }
}

/// A negative number is a value, not an option: `--altitude -100` reaches the altitude check
/// (under the ground) instead of clap's "unexpected argument".
#[test]
fn trim_takes_negative_numbers_as_values() {
    let out = trim(&["plane", "--airspeed", "17", "--altitude", "-100"]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--altitude -100 m is at or below the ground"),
        "{err}"
    );
}

/// `sixdof trim --json` is the printed trim in machine form: it parses as JSON, says it
/// converged, and names every channel it solved for or held, with its command (the
/// business jet: the stabilator trimmed, the elevator held at exactly 0).
#[test]
fn trim_json_is_the_trim_in_machine_form() {
    let out = trim(&[
        "bizjet",
        "--airspeed",
        "98.5",
        "--altitude",
        "3052",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(doc["converged"], true);
    assert_eq!(doc["kind"], "flight");
    assert_eq!(doc["airspeed_mps"], 98.5);
    assert!(doc["residual"].as_f64().unwrap() < 1e-7);
    let channel = |label: &str| {
        doc["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["label"] == label)
            .unwrap_or_else(|| panic!("no {label} in {doc:#}"))
            .clone()
    };
    assert_eq!(channel("stabilator")["role"], "trimmed");
    assert_eq!(channel("elevator")["role"], "held for the pitch trim");
    assert_eq!(channel("elevator")["command"], 0.0);
    for key in [
        "alpha_deg",
        "beta_deg",
        "euler_deg",
        "rates_rps",
        "at_limits",
        "modes",
    ] {
        assert!(!doc[key].is_null(), "{key} in {doc:#}");
    }
}

/// `sixdof linearize` writes the named 12-state A and the B of the trimmed and held channels
/// as JSON and as CSV with header rows, and lists all 12 eigenvalues, each named and given to
/// 5 significant digits: on the business jet the height root and three neutral roots
/// (north, east, heading) among them.
#[test]
fn linearize_writes_named_matrices_and_modes() {
    let dir = std::env::temp_dir().join(format!("sixdof-linearize-{}", std::process::id()));
    let out = sixdof()
        .args([
            "linearize",
            "bizjet",
            "--airspeed",
            "98.5",
            "--altitude",
            "3052",
        ])
        .args(["--json", "-", "--csv", dir.to_str().unwrap()])
        .output()
        .expect("run sixdof");
    let a_csv = std::fs::read_to_string(dir.join("A.csv")).unwrap_or_default();
    let b_csv = std::fs::read_to_string(dir.join("B.csv")).unwrap_or_default();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let names: Vec<&str> = doc["states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    let order = "u v w north east down p q r phi theta psi";
    assert_eq!(names.join(" "), order);
    let a = doc["a"].as_array().unwrap();
    assert!(a.len() == 12 && a.iter().all(|r| r.as_array().unwrap().len() == 12));
    let controls: Vec<&str> = doc["controls"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["label"].as_str().unwrap())
        .collect();
    assert!(controls.contains(&"stabilator") && controls.contains(&"elevator"));
    assert!(doc["b"].as_array().unwrap()[0].as_array().unwrap().len() == controls.len());
    let modes = doc["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 12);
    let count = |m: &str| modes.iter().filter(|r| r["mode"] == m).count();
    assert_eq!(
        (count("short period"), count("phugoid"), count("dutch roll")),
        (2, 2, 2)
    );
    assert_eq!((count("roll"), count("spiral"), count("height")), (1, 1, 1));
    assert_eq!(count("neutral"), 3);
    for r in modes {
        let x = r["omega_n_rps"].as_f64().unwrap();
        assert_eq!(
            x,
            format!("{x:.4e}").parse::<f64>().unwrap(),
            "5 digits: {r}"
        );
    }
    assert_eq!(
        a_csv.lines().next().unwrap_or(""),
        format!("state,{}", order.replace(' ', ","))
    );
    assert_eq!(a_csv.lines().count(), 13);
    assert!(
        b_csv
            .lines()
            .next()
            .unwrap_or("")
            .contains("ch4 stabilator")
    );
}
