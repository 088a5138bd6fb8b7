//! The plant against an independent MAVLink implementation: `sixdof run` serves
//! tools/autopilot_standin.py, a PX4 stand-in written with pymavlink, which connects the way
//! PX4's simulator_mavlink does (TCP client of 4560 + N, SET_MESSAGE_INTERVAL for
//! HIL_STATE_QUATERNION, one HEARTBEAT, silence while "booting", then one
//! HIL_ACTUATOR_CONTROLS per HIL_SENSOR). The stand-in decodes every frame with pymavlink's
//! own CRC and length checks, checks the fields (time_usec +4000 us per HIL_SENSOR,
//! complete fields_updated groups, no NaN, accel at rest ~ (0, 0, -9.8) m/s^2, GPS fix and
//! accuracy, unit quaternion, gyro = true body rates) and flies quadx to 5 m with its hover
//! script (reference: docs/px4-hil.md, Transport, Start-up, Lockstep, HIL_SENSOR and
//! HIL_ACTUATOR_CONTROLS).
//!
//! Python: the interpreter in `SIXDOF_PYTHON` (default: the README's `.venv/bin/python` when it exists, else `python3`) with
//! tools/requirements.txt installed (.ci/run makes that venv). Without it the tests print
//! `SKIP:` and pass, unless `CI` is set, where a missing pymavlink is a failure.
//!
//! Each flight takes its instance from `common::ports`.

mod common;

use common::{KillOnDrop, python_with};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::Duration;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sixdof-interop-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn tool(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tools")
        .join(rel)
}

fn start_plant(instance: u16, dir: &Path) -> KillOnDrop {
    let log = File::create(dir.join("plant.log")).expect("plant log");
    let child = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args([
            "run",
            "--airframe",
            "quadx",
            "--instance",
            &instance.to_string(),
            "--speed",
            "max",
            "--quiet",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(log)
        .spawn()
        .expect("start sixdof run");
    KillOnDrop {
        child,
        name: "sixdof run",
    }
}

/// Run the stand-in against a fresh plant; (exit status, stand-in output, plant log).
fn fly_standin(args: &[&str]) -> Option<(Option<ExitStatus>, String, String)> {
    let python = python_with("pymavlink.dialects.v20.common", "pymavlink")?;
    let instance = common::ports::instance();
    let dir = scratch(&format!("i{instance}"));
    let mut plant = start_plant(instance, &dir);
    let out = File::create(dir.join("standin.log")).expect("stand-in log");
    let err = out.try_clone().expect("dup log");
    let standin = Command::new(&python)
        .arg(tool("autopilot_standin.py"))
        .args(["--instance", &instance.to_string()])
        .args(["--connect-timeout", "15", "--wall-timeout", "40"])
        .args(args)
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err)
        .spawn()
        .expect("start the stand-in");
    let mut standin = KillOnDrop {
        child: standin,
        name: "autopilot_standin.py",
    };
    let status = standin.wait_for(Duration::from_secs(50));
    let plant_exit = plant.exited();
    drop(plant);
    let text = std::fs::read_to_string(dir.join("standin.log")).unwrap_or_default();
    let mut plant_log = std::fs::read_to_string(dir.join("plant.log")).unwrap_or_default();
    if let Some(s) = plant_exit {
        plant_log.push_str(&format!("\n(the plant had exited on its own: {s})"));
    }
    std::fs::remove_dir_all(&dir).ok();
    Some((status, text, plant_log))
}

/// The headline check: pymavlink decodes every frame of a 20 s (simulated) lockstep session
/// with no CRC or framing error, every field check passes, and the hover script holds
/// quadx at 5 m. Tolerance: the mean altitude over the last 5 s within 0.5 m of 5 m. The
/// script's climb-rate loop has an integrator, so with a correct plant it settles on 5 m
/// (measured error below 0.01 m; the 5 s window starts 10 s after the climb ends). What
/// 0.5 m catches is a closed loop that does not settle: a wrong sign or motor order tips
/// the vehicle over, altitude or speed in the wrong unit (mm, cm/s) or frame (NED vs up)
/// winds it off, a plant that drops actuator messages oscillates.
#[test]
fn pymavlink_standin_decodes_every_frame_and_hovers_quadx_at_5_m() {
    let Some((status, out, plant_log)) = fly_standin(&[
        "--airframe-kind",
        "quad",
        "--target-alt",
        "5",
        "--duration",
        "20",
        "--expect-alt",
        "5",
        "--tol",
        "0.5",
    ]) else {
        return;
    };
    eprintln!("{out}");
    let ok = status.is_some_and(|s| s.success());
    assert!(
        ok,
        "the stand-in failed ({status:?}):\n{out}\n--- plant log ---\n{plant_log}"
    );
    // Belt and braces: the verdict line and the counts the stand-in printed.
    assert!(out.contains("standin: RESULT PASS"), "{out}");
    let figures = out
        .lines()
        .find(|l| l.starts_with("standin-figures:"))
        .expect("figures line");
    let field = |key: &str| -> f64 {
        figures
            .split_whitespace()
            .find_map(|kv| kv.strip_prefix(&format!("{key}=")))
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{key} in {figures}"))
    };
    assert_eq!(field("bad_frames"), 0.0, "{figures}");
    assert_eq!(field("errors"), 0.0, "{figures}");
    // 20 s at 250 Hz, plus the step that ends the run
    assert!(field("hil_sensor") >= 5000.0, "{figures}");
    assert!(field("hil_gps") >= 100.0, "{figures}");
    assert!(field("hil_state_quaternion") >= 1000.0, "{figures}");
    assert!((field("alt_mean_last5s_m") - 5.0).abs() <= 0.5, "{figures}");
}

/// The check above can fail: the same flight judged against 5 m while the script holds 3 m
/// must exit 1 with an altitude failure (and nothing else wrong).
#[test]
fn the_standin_fails_a_hover_outside_its_tolerance() {
    let Some((status, out, plant_log)) = fly_standin(&[
        "--target-alt",
        "3",
        "--duration",
        "12",
        "--expect-alt",
        "5",
        "--tol",
        "0.5",
    ]) else {
        return;
    };
    eprintln!("{out}");
    assert_eq!(
        status.and_then(|s| s.code()),
        Some(1),
        "expected exit 1:\n{out}\n--- plant log ---\n{plant_log}"
    );
    assert!(out.contains("standin: FAIL altitude: 1 x"), "{out}");
    assert_eq!(
        out.lines()
            .filter(|l| l.starts_with("standin: FAIL"))
            .count(),
        1,
        "only the altitude check fails:\n{out}"
    );
}
