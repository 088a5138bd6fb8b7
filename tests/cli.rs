//! The `sixdof` binary as a user runs it.

mod common;

use std::process::Command;

fn sixdof() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sixdof"))
}

fn fly_to_bytes(scenario: &str, out: &std::path::Path) -> Vec<u8> {
    let status = sixdof()
        .args([
            "fly",
            common::path(scenario).to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .status()
        .expect("run sixdof");
    assert!(status.success(), "sixdof fly {scenario} failed: {status}");
    std::fs::read(out).expect("read csv")
}

/// Same scenario, same seed: byte-identical CSV, in two separate processes.
#[test]
fn two_runs_of_one_scenario_give_byte_identical_csv() {
    let dir = std::env::temp_dir().join(format!("sixdof-det-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = fly_to_bytes("tests/scenarios/nesc_sphere_wgs84.toml", &dir.join("a.csv"));
    let b = fly_to_bytes("tests/scenarios/nesc_sphere_wgs84.toml", &dir.join("b.csv"));
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        a.len() > 100_000,
        "a real log was written ({} bytes)",
        a.len()
    );
    assert!(a == b, "the two logs differ");
}

/// The log has one header row with the oracle column names and a row per 10 ms.
#[test]
fn fly_writes_si_columns_named_like_the_oracles() {
    let dir = std::env::temp_dir().join(format!("sixdof-cols-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bytes = fly_to_bytes("tests/scenarios/nesc_sphere_norot.toml", &dir.join("s.csv"));
    std::fs::remove_dir_all(&dir).ok();
    let table = common::Table::parse(std::str::from_utf8(&bytes).unwrap());
    for name in [
        "t_s",
        "lat_geod_deg",
        "lon_deg",
        "alt_ellipsoid_m",
        "north_m",
        "east_m",
        "down_m",
        "u_mps",
        "v_mps",
        "w_mps",
        "v_north_mps",
        "v_east_mps",
        "v_down_mps",
        "p_rps",
        "q_rps",
        "r_rps",
        "q0",
        "q1",
        "q2",
        "q3",
        "phi_rad",
        "theta_rad",
        "psi_rad",
        "alpha_rad",
        "beta_rad",
        "tas_mps",
        "mach",
        "qbar_pa",
        "rho_kgpm3",
        "temp_k",
        "press_pa",
    ] {
        table.col(name);
    }
    assert_eq!(
        table.rows.len(),
        3001,
        "30 s at 100 Hz plus the row at t = 0"
    );
    let t = table.column("t_s");
    assert!((t[1] - 0.01).abs() < 1e-12 && (t[3000] - 30.0).abs() < 1e-9);
}

/// The altitude column is named for what it holds, the height above the WGS-84 ellipsoid
/// (`alt_ellipsoid_m`, MAVLink's `alt_ellipsoid`): it starts at the scenario's
/// `initial.alt_m` (9144 m, exactly: the start is written before any step), and as no geoid
/// is modelled no column claims a mean-sea-level altitude.
#[test]
fn the_altitude_column_is_the_height_above_the_ellipsoid() {
    let dir = std::env::temp_dir().join(format!("sixdof-alt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bytes = fly_to_bytes("tests/scenarios/nesc_sphere_norot.toml", &dir.join("s.csv"));
    std::fs::remove_dir_all(&dir).ok();
    let table = common::Table::parse(std::str::from_utf8(&bytes).unwrap());
    assert_eq!(table.column("alt_ellipsoid_m")[0], 9144.0);
    let msl: Vec<&String> = table.header.iter().filter(|h| h.contains("msl")).collect();
    assert!(msl.is_empty(), "no MSL column without a geoid: {msl:?}");
}

/// Every built-in airframe passes `sixdof check`.
#[test]
fn check_accepts_every_builtin_airframe() {
    for name in sixdof::airframe::builtin_names() {
        let out = sixdof().args(["check", name]).output().expect("run sixdof");
        assert!(
            out.status.success(),
            "check {name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains("mass:"),
            "check {name} prints the mass: {text}"
        );
    }
}

/// A scenario naming an airframe that does not exist: exit 2 and a located message.
#[test]
fn unknown_airframe_in_a_scenario_is_a_located_error() {
    let dir = std::env::temp_dir().join(format!("sixdof-unk-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("bad.toml");
    std::fs::write(&p, "duration_s = 1.0\nairframe = \"nosuchplane\"\n[initial]\nlat_deg = 0.0\nlon_deg = 0.0\nalt_m = 10.0\n").unwrap();
    let out = sixdof()
        .args([
            "fly",
            p.to_str().unwrap(),
            "--out",
            dir.join("o.csv").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml:2:"), "names file and line: {err}");
    assert!(
        err.contains("airframe") && err.contains("nosuchplane"),
        "{err}"
    );
}

/// `trim --altitude` is above the ellipsoid; one under PX4's home ground (488 m) used to give
/// a "NOT converged" trim wedged in the ground. Now: exit 2 and an error naming the ground.
#[test]
fn trim_below_the_ground_is_refused_with_the_ground_height() {
    let out = sixdof()
        .args(["trim", "plane", "--airspeed", "17", "--altitude", "60"])
        .output()
        .expect("run sixdof");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert!(
        err.contains("below the ground") && err.contains("488"),
        "stderr: {err}"
    );
}

/// `sixdof run --airframe NAME --instance N`, its stderr kept, killed when dropped.
fn run_plant(airframe: &str, instance: u16, extra: &[&str]) -> common::KillOnDrop {
    let child = sixdof()
        .args([
            "run",
            "--airframe",
            airframe,
            "--instance",
            &instance.to_string(),
            "--speed",
            "max",
            "--quiet",
        ])
        .args(extra)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start sixdof run");
    common::KillOnDrop {
        child,
        name: "sixdof run",
    }
}

/// Whether the plant of `instance` listens on TCP 4560+N and streams to a client (PX4's
/// `simulator_mavlink` side) within 20 s; an error with its stderr if it exited first.
fn serves_px4(plant: &mut common::KillOnDrop, instance: u16) -> Result<(), String> {
    use std::io::Read;
    let addr = std::net::SocketAddr::from(([127, 0, 0, 1], 4560 + instance));
    let start = std::time::Instant::now();
    loop {
        if let Some(status) = plant.exited() {
            let mut err = String::new();
            if let Some(e) = plant.child.stderr.as_mut() {
                let _ = e.read_to_string(&mut err);
            }
            return Err(format!("exited with {status}: {err}"));
        }
        if let Ok(mut s) = std::net::TcpStream::connect(addr) {
            s.set_read_timeout(Some(std::time::Duration::from_secs(5)))
                .unwrap();
            let mut buf = [0u8; 64];
            return match s.read(&mut buf) {
                Ok(n) if n > 0 => Ok(()),
                r => Err(format!("connected, but no HIL_SENSOR bytes: {r:?}")),
            };
        }
        if start.elapsed() > std::time::Duration::from_secs(20) {
            return Err(format!("not listening on {addr} after 20 s"));
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Every built-in airframe that can rest on the ground starts `sixdof run` at home and
/// streams sensors to PX4: the bizjet on its tricycle gear, the aerosonde in its catapult
/// cradle, and the rest as before.
#[test]
fn run_starts_every_builtin_airframe_with_gear_or_a_launcher_at_home() {
    for airframe in ["bizjet", "aerosonde", "quadx", "plane", "cessna172"] {
        let instance = common::ports::instance();
        let mut plant = run_plant(airframe, instance, &[]);
        if let Err(e) = serves_px4(&mut plant, instance) {
            panic!("run --airframe {airframe}: {e}");
        }
    }
}

/// `run --airframe sphere` (no gear, no launcher) exits 2 with a message that names the
/// airframe, says why and what to do instead, and points at the command line, not into a
/// file the user never wrote.
#[test]
fn run_with_an_airframe_without_gear_says_to_start_it_in_the_air() {
    for airframe in ["sphere", "brick"] {
        let out = sixdof()
            .args([
                "run",
                "--airframe",
                airframe,
                "--instance",
                &common::ports::instance().to_string(),
                "--quiet",
            ])
            .output()
            .expect("run sixdof");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!(
                "<command line>: --airframe: {airframe} has no [ground] contacts"
            )),
            "{err}"
        );
        assert!(
            err.contains("--world FILE") && err.contains("on_ground = false"),
            "{err}"
        );
    }
}

/// A headless flight at any step: the cessna172 cruise at 120 Hz (where the default IMU's
/// per-sample noise is below PX4's quantisation, which only the PX4 link checks) flies
/// and logs, and `run` (PX4) refuses an IMU that PX4 would see as stale.
#[test]
fn fly_runs_at_120_hz_and_the_px4_link_refuses_a_stale_imu() {
    let text = std::fs::read_to_string(common::path(
        "tests/scenarios/airframe_cessna172_cruise.toml",
    ))
    .unwrap()
    .replace("dt_s = 0.004", "dt_s = 0.008333333333333333")
    .replace("duration_s = 60.0", "duration_s = 2.0");
    let scenario = temp_file("cessna_120hz.toml", &text);
    let out = sixdof()
        .args(["fly", scenario.to_str().unwrap(), "--out", "-"])
        .output()
        .expect("run sixdof");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows = String::from_utf8_lossy(&out.stdout).lines().count();
    assert_eq!(rows, 1 + 21, "header and 2 s at 10 rows/s");

    let quadx = sixdof::airframe::builtin("quadx").expect("built in");
    let quiet = format!("{quadx}\n[sensors.imu.accel]\nnoise_density_mps2_per_rthz = 1e-5\n");
    let airframe = temp_file("quiet_imu_quadx.toml", &quiet);
    let out = sixdof()
        .args([
            "run",
            "--airframe",
            airframe.to_str().unwrap(),
            "--instance",
            &common::ports::instance().to_string(),
            "--quiet",
        ])
        .output()
        .expect("run sixdof");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("sensors.imu.accel.noise_density_mps2_per_rthz") && err.contains("stale"),
        "{err}"
    );
}

/// Write `text` as `name` in a directory of this test process.
fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("sixdof-cli-world-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// `run --world FILE` starts a gearless airframe in the air (sphere at 1000 m, 20 m/s) and
/// serves PX4.
#[test]
fn run_with_a_world_file_starts_the_sphere_in_the_air() {
    let world = temp_file(
        "sphere_air.toml",
        "[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 1000.0\non_ground = false\nairspeed_mps = 20.0\neuler_deg = [0.0, 0.0, 45.0]\n\n[environment]\nseed = 3\n",
    );
    let instance = common::ports::instance();
    let mut plant = run_plant("sphere", instance, &["--world", world.to_str().unwrap()]);
    if let Err(e) = serves_px4(&mut plant, instance) {
        panic!("run --airframe sphere --world: {e}");
    }
}

/// A world file is read like a scenario file: an unknown key is refused with
/// file:line:column, its dotted key and a suggestion; `on_ground = true` for an airframe
/// without gear is refused at that line of the user's file.
#[test]
fn a_bad_world_file_is_refused_at_its_line_and_key() {
    let typo = temp_file(
        "typo.toml",
        "[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 1000.0\nairspeed = 20.0\n",
    );
    let out = sixdof()
        .args([
            "run",
            "--world",
            typo.to_str().unwrap(),
            "--instance",
            &common::ports::instance().to_string(),
        ])
        .output()
        .expect("run sixdof");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("{}:5:1: initial.airspeed:", typo.display())),
        "{err}"
    );
    assert!(err.contains("airspeed_mps"), "{err}");

    let grounded = temp_file(
        "grounded.toml",
        "[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 488.0\non_ground = true\n",
    );
    let out = sixdof()
        .args([
            "run",
            "--airframe",
            "sphere",
            "--world",
            grounded.to_str().unwrap(),
            "--instance",
            &common::ports::instance().to_string(),
        ])
        .output()
        .expect("run sixdof");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "{}:5:13: initial.on_ground: sphere has no [ground] contacts",
            grounded.display()
        )),
        "{err}"
    );
}
