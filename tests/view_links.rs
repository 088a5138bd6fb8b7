//! `sixdof run --rrd` on every link: PX4 over TCP and UDP, ArduPilot's JSON, and no
//! autopilot (a ground station's free-run): the plant in-process with a recording, driven
//! by the stand-ins the link tests use, the file read back with Rerun's Python SDK
//! (tools/rrd_check.py). Each shows the samples at the chosen rate and the autopilot's
//! sessions as events. Instances 100..103 (ports 4660, 14661, 10022, GCS 14550+...: none
//! another test uses).
//!
//! Python: `SIXDOF_PYTHON` with tools/requirements.txt; without the Rerun SDK, `SKIP:`
//! (a failure under `CI`).
#![cfg(feature = "view")]

mod common;

use common::px4::{FakePx4, actuators};
use common::px4_plant::{self, hover_command};
use common::python_with;
use serde_json::Value;
use sixdof::link::ardupilot::ServoPacket;
use sixdof::link::codec::{self, CodecCounters, Encoder};
use sixdof::link::{self, LinkKind, RunConfig, Speed};
use sixdof::view::{ViewConfig, observer};
use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sixdof-view-link-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn recording(rrd: &Path) -> sixdof::sim::Observer {
    observer(&ViewConfig {
        viewer: None,
        rrd: Some(rrd.to_path_buf()),
        rate_hz: 50.0,
        wait: false,
    })
    .expect("a recording")
}

fn read_back(python: &str, rrd: &Path) -> Value {
    let out = Command::new(python)
        .arg(common::path("tools/rrd_check.py"))
        .arg(rrd)
        .output()
        .expect("run rrd_check.py");
    assert!(
        out.status.success(),
        "rrd_check.py: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

/// Samples of a session of `steps` steps at one per `every`: the start, each stride, and
/// the last state when it fell between strides.
fn expected(steps: u64, every: u64) -> u64 {
    steps / every + 1 + u64::from(!steps.is_multiple_of(every))
}

fn events(r: &Value) -> Vec<String> {
    r["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e[1].as_str().unwrap().to_string())
        .collect()
}

/// PX4 over TCP: 1000 lockstep steps (4 s at 250 Hz) hovering, one sample per 5 steps
/// from the start (201), the connection and its end as events.
#[test]
fn a_px4_tcp_session_is_recorded_at_the_chosen_rate() {
    let Some(python) = python_with("rerun.experimental", "Rerun SDK") else {
        return;
    };
    let rrd = scratch("tcp").join("px4.rrd");
    let plant = link::spawn_observed(px4_plant::config(100), recording(&rrd)).expect("plant");
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    px4_plant::fly(&mut px4, 1000, hover_command() as f32);
    drop(px4);
    std::thread::sleep(Duration::from_millis(200));
    plant.stop().expect("stops");
    let r = read_back(&python, &rrd);
    assert_eq!(
        r["entities"]["/vehicle/quadx/body"],
        expected(1000, 5),
        "{}",
        r["entities"]
    );
    let e = events(&r);
    assert!(
        e.contains(&"autopilot connected (session 1)".to_string()),
        "{e:?}"
    );
    assert!(
        e.contains(&"autopilot disconnected (session 1)".to_string()),
        "{e:?}"
    );
    assert_eq!(
        r["recordings"], 1,
        "the reset after the end opens no empty recording"
    );
}

/// PX4 over UDP: 500 lockstep replies after the freewheel, all recorded at 50 per second.
#[test]
fn a_px4_udp_session_is_recorded() {
    let Some(python) = python_with("rerun.experimental", "Rerun SDK") else {
        return;
    };
    let rrd = scratch("udp").join("px4.rrd");
    let instance = 101;
    let px4 = UdpSocket::bind(("127.0.0.1", 14560 + instance)).expect("PX4's UDP port");
    px4.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let cfg = RunConfig {
        link: LinkKind::Px4Udp,
        ..px4_plant::config(instance)
    };
    let plant = link::spawn_observed(cfg, recording(&rrd)).expect("plant");
    let (mut enc, mut counters, mut buf) =
        (Encoder::new(1, 1), CodecCounters::default(), [0u8; 2048]);
    let mut last = 0;
    let mut peer = None;
    for i in 0..504 {
        let (n, from) = px4.recv_from(&mut buf).expect("a sensor");
        peer = Some(from);
        codec::decode_datagram(&buf[..n], &mut counters, |_, m| {
            if let mavlink::dialects::common::MavMessage::HIL_SENSOR(d) = m {
                last = d.time_usec;
            }
        });
        if i >= 3 {
            let mut out = Vec::new();
            enc.encode(&actuators(last, 0.0, false), &mut out);
            px4.send_to(&out, from).unwrap();
        }
    }
    assert!(peer.is_some());
    let steps = plant.stop().expect("stops").total_steps;
    assert!(steps >= 400, "{steps} steps");
    let r = read_back(&python, &rrd);
    let rows = r["entities"]["/vehicle/quadx/body"].as_u64().unwrap();
    assert_eq!(rows, expected(steps, 5), "steps {steps}");
}

/// ArduPilot's JSON link at 400 frames per second: the world rebuilt at 1/400 s, one
/// sample per 8 frames; the session's start an event.
#[test]
fn an_ardupilot_session_is_recorded_at_the_chosen_rate() {
    let Some(python) = python_with("rerun.experimental", "Rerun SDK") else {
        return;
    };
    let rrd = scratch("ap").join("ap.rrd");
    let instance = 102;
    let cfg = RunConfig {
        link: LinkKind::ArduPilotJson,
        ..px4_plant::config(instance)
    };
    let plant = link::spawn_observed(cfg, recording(&rrd)).expect("plant");
    let ap = UdpSocket::bind("127.0.0.1:0").unwrap();
    ap.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let to = plant.endpoints.px4_local;
    let mut buf = [0u8; 4096];
    for frame in 0..800u32 {
        let mut b = Vec::new();
        ServoPacket::new(400, frame, &[1000; 16]).encode(&mut b);
        ap.send_to(&b, to).unwrap();
        ap.recv_from(&mut buf).expect("a reply");
    }
    let stats = plant.stop().expect("stops");
    let r = read_back(&python, &rrd);
    let rows = r["entities"]["/vehicle/quadx/body"].as_u64().unwrap();
    assert_eq!(
        rows,
        expected(stats.total_steps, 8),
        "{} steps",
        stats.total_steps
    );
    assert!(stats.total_steps >= 799);
    assert!(events(&r).contains(&"autopilot connected (session 1)".to_string()));
}

/// No autopilot, a ground station configured: the host free-runs at real time; the
/// recording has 50 samples per simulated second of it.
#[test]
fn a_free_run_without_an_autopilot_is_recorded() {
    let Some(python) = python_with("rerun.experimental", "Rerun SDK") else {
        return;
    };
    let rrd = scratch("free").join("free.rrd");
    let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
    let cfg = RunConfig {
        gcs: Some(gcs.local_addr().unwrap()),
        speed: Speed::Factor(1.0),
        ..px4_plant::config(103)
    };
    let plant = link::spawn_observed(cfg, recording(&rrd)).expect("plant");
    std::thread::sleep(Duration::from_millis(1500));
    let stats = plant.stop().expect("stops");
    assert!(stats.free_run_steps > 250, "{} steps", stats.free_run_steps);
    let r = read_back(&python, &rrd);
    let rows = r["entities"]["/vehicle/quadx/body"].as_u64().unwrap();
    assert_eq!(
        rows,
        expected(stats.total_steps, 5),
        "{} steps",
        stats.total_steps
    );
}
