//! Limits that agree: a wind a file asks for is capped where the live `SIM_WIND_SPD` is
//! (100 m/s, `sixdof::atmosphere::wind::MAX_WIND_SPEED_MPS`), refused with file:line:column:
//! key in a scenario file and in a `run --world` file alike; a step far too small for the
//! duration (1e-9 s for a minute, 6e10 steps) is warned of before flying.

mod common;

use std::process::{Command, Stdio};
use std::time::Duration;

fn sixdof() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sixdof"))
}

fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("sixdof-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const SPHERE: &str = "airframe = \"sphere\"\nduration_s = 1.0\n\n[initial]\nlat_deg = 0.0\n\
    lon_deg = 0.0\nalt_m = 1000.0\nvelocity_body_mps = [0.0, 0.0, 0.0]\n";

/// `SIM_WIND_SPD` takes 0..100 m/s; so does every wind of a file: `steady_ned_mps = [0, 1e5,
/// 0]` (which diverged at 0.012 s) is refused at its line, in a scenario and in a world
/// file; a gust's peak and a shear's end likewise; 100 m/s itself flies.
#[test]
fn winds_beyond_sim_wind_spds_cap_are_refused_at_their_line() {
    let cap = sixdof::atmosphere::wind::MAX_WIND_SPEED_MPS;
    let spec = sixdof::sim::params::PARAMS
        .iter()
        .find(|p| p.name == "SIM_WIND_SPD")
        .unwrap();
    assert_eq!(spec.max, cap, "one cap");
    for (key, table) in [
        (
            "steady_ned_mps",
            "[environment.wind]\nsteady_ned_mps = [0.0, 1e5, 0.0]\n",
        ),
        (
            "gust.amplitude_ned_mps",
            "[environment.wind.gust]\nstart_s = 0.1\nduration_s = 0.2\n\
             amplitude_ned_mps = [0.0, 0.0, -150.0]\n",
        ),
        (
            "shear.wind_at_ref_ned_mps",
            "[environment.wind.shear]\nref_alt_agl_m = 100.0\n\
             wind_at_ref_ned_mps = [120.0, 0.0, 0.0]\n",
        ),
    ] {
        let path = temp_file("wind.toml", &format!("{SPHERE}\n{table}"));
        let out = sixdof()
            .args(["fly", path.to_str().unwrap(), "--out", "-"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{key}: {err}");
        assert!(
            err.contains(&format!("{}:", path.display()))
                && err.contains(&format!("environment.wind.{key}:"))
                && err.contains("100 m/s"),
            "{key}: {err}"
        );
    }
    let world = temp_file(
        "world.toml",
        "[initial]\nlat_deg = 0.0\nlon_deg = 0.0\nalt_m = 1000.0\nairspeed_mps = 20.0\n\n\
         [environment.wind]\nsteady_ned_mps = [0.0, 1e5, 0.0]\n",
    );
    let out = sixdof()
        .args([
            "run",
            "--airframe",
            "sphere",
            "--world",
            world.to_str().unwrap(),
        ])
        .args([
            "--instance",
            &common::ports::instance().to_string(),
            "--quiet",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "{}:8:18: environment.wind.steady_ned_mps:",
            world.display()
        )),
        "{err}"
    );
    let ok = temp_file(
        "wind_ok.toml",
        &format!("{SPHERE}\n[environment.wind]\nsteady_ned_mps = [0.0, {cap}, 0.0]\n"),
    );
    let out = sixdof()
        .args(["fly", ok.to_str().unwrap(), "--out", "-"])
        .stdout(Stdio::null())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `dt_s = 1e-9` over 60 s is 6e10 steps: `fly` says so before the first step (then it is
/// stopped, SIGTERM).
#[test]
fn a_step_far_too_small_warns_of_its_step_count() {
    let path = temp_file(
        "tiny_dt.toml",
        &SPHERE.replace("duration_s = 1.0", "duration_s = 60.0\ndt_s = 1e-9"),
    );
    let mut child = common::KillOnDrop {
        child: sixdof()
            .args(["fly", path.to_str().unwrap(), "--out", "/dev/null"])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
        name: "sixdof fly",
    };
    let lines = common::child_io::lines_of(child.child.stderr.take().unwrap());
    let mut seen = String::new();
    let warned =
        common::child_io::wait_for_line(&lines, "warning:", Duration::from_secs(10), &mut seen);
    assert!(warned, "{seen}");
    assert!(
        seen.contains("6.000e10 steps") && seen.contains("dt_s = 0.000000001 s"),
        "{seen}"
    );
}
