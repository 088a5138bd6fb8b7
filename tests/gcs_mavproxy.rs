//! The plant's ground-station link as MAVProxy sees it: `sixdof run --gcs udp:127.0.0.1:PORT`
//! with no autopilot connected (the plant free-runs in real time on the ground), and
//! tools/check_gcs_mavproxy.py running MAVProxy non-interactively on that port with a check
//! module loaded into it. Through MAVProxy's own bookkeeping it checks that MAVProxy detects
//! the vehicle from its HEARTBEAT (a quadrotor, not a GCS, with a system id that is not
//! MAVProxy's own), that ATTITUDE, GLOBAL_POSITION_INT, VFR_HUD and SYS_STATUS arrive at
//! their rates with finite, plausible values at the home we gave, and that MAVProxy's
//! `arm throttle` / `disarm` are acknowledged and show in the HEARTBEAT.
//!
//! Python: `SIXDOF_PYTHON` (default: the README's `.venv/bin/python` when it exists, else `python3`) with tools/requirements.txt installed (MAVProxy
//! included). Without it the test prints `SKIP:` and passes, unless `CI` is set.
//!
//! Ports and instances from `common::ports` (the tests' range; the plant's GCS system id
//! 200 + N mod 55 is never 255, MAVProxy's own, which the check rejects).

mod common;

use common::ports::{free_udp_port, instance};
use common::{KillOnDrop, python_with};
use std::fs::File;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

/// The Python with MAVProxy, or None after a loud SKIP line (a panic in CI).
fn python_with_mavproxy() -> Option<String> {
    python_with(
        "pymavlink, MAVProxy.modules.lib.mp_module",
        "MAVProxy/pymavlink",
    )
}

/// MAVProxy sees a quadrotor at the home we gave, level and still, with all five telemetry
/// messages at their rates, can arm and disarm it, and fetch, set and refuse its simulation
/// parameters (`param fetch`, `param set`). Tolerances (in the script's
/// defaults): position within 5 m and altitude within 5 m of home (the vehicle rests on its
/// skids, its CG 3.6 cm above the home point; 5 m would catch a degE7/deg or mm/m slip),
/// tilt under 10 deg (it stands level), rates at least 80 % of half the nominal ones over a
/// 4 s window (slack for the first and last periods and MAVProxy's start-up).
#[test]
fn mavproxy_sees_the_vehicle_attitude_and_position_arms_it_and_sets_its_parameters() {
    let Some(python) = python_with_mavproxy() else {
        return;
    };
    let port = free_udp_port();
    let instance = instance();
    let home = "47.397742,8.545594,488";
    let dir = std::env::temp_dir().join(format!("sixdof-gcs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let plant_log = File::create(dir.join("plant.log")).expect("plant log");
    let plant = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args([
            "run",
            "--airframe",
            "quadx",
            "--instance",
            &instance.to_string(),
            "--home",
            home,
            "--gcs",
            &format!("udp:127.0.0.1:{port}"),
            "--quiet",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(plant_log)
        .spawn()
        .expect("start sixdof run");
    let mut plant = KillOnDrop {
        child: plant,
        name: "sixdof run",
    };
    let out = File::create(dir.join("check.log")).expect("check log");
    let err = out.try_clone().expect("dup log");
    let check = Command::new(&python)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/check_gcs_mavproxy.py"))
        .args(["--port", &port.to_string(), "--home", home])
        .args([
            "--mav-type",
            "2",
            "--arm",
            "--params",
            &sixdof::sim::params::PARAMS.len().to_string(),
            "--watch",
            "4",
            "--timeout",
            "40",
        ])
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err)
        .spawn()
        .expect("start check_gcs_mavproxy.py");
    let mut check = KillOnDrop {
        child: check,
        name: "check_gcs_mavproxy.py",
    };
    let status = check.wait_for(Duration::from_secs(50));
    let plant_exit = plant.child.try_wait().ok().flatten();
    drop(plant);
    let text = std::fs::read_to_string(dir.join("check.log")).unwrap_or_default();
    let plant_text = std::fs::read_to_string(dir.join("plant.log")).unwrap_or_default();
    std::fs::remove_dir_all(&dir).ok();
    eprintln!("{text}");
    assert!(
        status.is_some_and(|s| s.success()),
        "the MAVProxy check failed ({status:?}; plant exited on its own: {plant_exit:?}):\n{text}\n\
         --- plant log ---\n{plant_text}"
    );
    assert!(text.contains("check_gcs_mavproxy: RESULT PASS"), "{text}");
    let id = sixdof::link::gcs::system_id(instance);
    assert!(
        text.contains(&format!("Detected vehicle {id}:1")),
        "MAVProxy detected the plant as system {id} (200 + instance {instance}):\n{text}"
    );
}

/// pymavlink against the plant's parameters (tools/check_params.py): list (count, every
/// index once), read by name and by index, set and read back, refuse an out-of-range value
/// (STATUSTEXT, the value in force sent back) and an unknown name (STATUSTEXT).
#[test]
fn pymavlink_lists_reads_sets_and_is_refused_parameters() {
    let Some(python) = python_with("pymavlink.dialects.v20.common", "pymavlink") else {
        return;
    };
    let port = free_udp_port();
    let plant = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(["run", "--airframe", "quadx", "--quiet"])
        .args(["--instance", &instance().to_string()])
        .args(["--gcs", &format!("udp:127.0.0.1:{port}")])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start sixdof run");
    let _plant = KillOnDrop {
        child: plant,
        name: "sixdof run",
    };
    let out = Command::new(&python)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/check_params.py"))
        .args(["--port", &port.to_string(), "--timeout", "20"])
        .args(["--count", &sixdof::sim::params::PARAMS.len().to_string()])
        .stdin(Stdio::null())
        .output()
        .expect("run check_params.py");
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{text}");
    assert!(text.contains("check_params: RESULT PASS"), "{text}");
}

/// The plant as MAVProxy (all its default modules, the fence module's watch of SYS_STATUS
/// included) shows it: a fixed wing (`--airframe plane`) in `MANUAL`, no "fence breach",
/// and a refusal longer than STATUSTEXT's 50 bytes (an unknown parameter's, naming every
/// known one) printed whole, reassembled from its MAVLink 2 chunks, never cut mid-word. The
/// PARAM_SET comes from this test (MAVProxy itself refuses unknown names): the plant
/// answers on its GCS link, to MAVProxy.
#[test]
fn mavproxy_shows_the_plants_mode_no_fence_breach_and_whole_statustexts() {
    use common::child_io::{lines_for, lines_of, mavproxy, sixdof_run, wait_for_line};
    use mavlink::dialects::common::{MavMessage, MavParamType, PARAM_SET_DATA};
    let Some(python) = python_with_mavproxy() else {
        return;
    };
    let port = free_udp_port();
    let instance = instance();
    let (plant, plant_lines) = sixdof_run(&[
        "--airframe",
        "plane",
        "--quiet",
        "--instance",
        &instance.to_string(),
        "--gcs",
        &format!("udp:127.0.0.1:{port}"),
    ]);
    let mut plant_seen = String::new();
    assert!(
        wait_for_line(
            &plant_lines,
            "ground station telemetry to",
            Duration::from_secs(10),
            &mut plant_seen
        ),
        "{plant_seen}"
    );
    // "... telemetry to udp://127.0.0.1:PORT from 127.0.0.1:LOCAL"
    let plant_gcs: std::net::SocketAddr = plant_seen
        .lines()
        .find_map(|l| l.split(" from ").nth(1))
        .and_then(|a| a.trim().parse().ok())
        .expect("the plant's GCS address");
    let mut mp = KillOnDrop {
        child: mavproxy(&python, &["--master", &format!("udp:127.0.0.1:{port}")]),
        name: "MAVProxy",
    };
    let mp_lines = lines_of(mp.child.stdout.take().unwrap());
    let mut seen = String::new();
    let received = format!("Received {} parameters", sixdof::sim::params::PARAMS.len());
    assert!(
        wait_for_line(&mp_lines, &received, Duration::from_secs(30), &mut seen),
        "{seen}"
    );
    let mut out = Vec::new();
    sixdof::link::codec::Encoder::new(254, 190).encode(
        &MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: 1.0,
            target_system: 0,
            target_component: 0,
            param_id: "SIM_BOGUS".into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }),
        &mut out,
    );
    std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .send_to(&out, plant_gcs)
        .unwrap();
    let last = sixdof::sim::params::PARAMS.last().unwrap().name;
    let whole = wait_for_line(&mp_lines, last, Duration::from_secs(5), &mut seen);
    seen.push_str(&lines_for(&mp_lines, Duration::from_millis(1500)).join("\n"));
    drop(mp);
    drop(plant);
    assert!(
        whole,
        "MAVProxy never printed the refusal to its end (`{last}`):\n{seen}"
    );
    let refusal = seen
        .lines()
        .find(|l| l.contains("unknown parameter"))
        .unwrap_or_else(|| panic!("no refusal:\n{seen}"));
    assert!(
        refusal.contains("SIM_BOGUS") && refusal.contains(last),
        "one line, the whole text: {refusal}"
    );
    assert!(!seen.contains("fence breach"), "{seen}");
    assert!(
        seen.contains("MANUAL>") || seen.contains("Mode MANUAL"),
        "{seen}"
    );
    assert!(!seen.contains("Mode(0x"), "{seen}");
}
