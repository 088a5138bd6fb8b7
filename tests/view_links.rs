//! `sixdof run --rrd` on every link: PX4 over TCP and UDP, ArduPilot's JSON, and no
//! autopilot (a ground station's free-run): the plant in-process with a recording, driven
//! by the stand-ins the link tests use, the file read back with Rerun's Python SDK
//! (tools/rrd_check.py). Each shows the samples at the chosen rate and the autopilot's
//! sessions as events. Each plant on an instance of the tests' range (tests/common/ports.rs).
//!
//! Python: `SIXDOF_PYTHON` with tools/requirements.txt; without the Rerun SDK, `SKIP:`
//! (a failure under `CI`).
#![cfg(feature = "view")]

mod common;

use common::px4::{FakePx4, actuators};
use common::px4_plant::{self, hover_command};
use common::rrd::{read_back, rerun_python};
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
    common::rrd::scratch("view-link", name)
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
    let Some(python) = rerun_python() else { return };
    let rrd = scratch("tcp").join("px4.rrd");
    let plant = link::spawn_observed(
        px4_plant::config(common::ports::instance()),
        recording(&rrd),
    )
    .expect("plant");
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
    let Some(python) = rerun_python() else { return };
    let rrd = scratch("udp").join("px4.rrd");
    let instance = common::ports::instance();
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
    let Some(python) = rerun_python() else { return };
    let rrd = scratch("ap").join("ap.rrd");
    let instance = common::ports::instance();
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
    let Some(python) = rerun_python() else { return };
    let rrd = scratch("free").join("free.rrd");
    let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
    let cfg = RunConfig {
        gcs: Some(gcs.local_addr().unwrap()),
        speed: Speed::Factor(1.0),
        ..px4_plant::config(common::ports::instance())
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

/// `sixdof run --speed 5 --view ADDR --rrd FILE` of PX4 over TCP, flown by the stand-in:
/// `before` lockstep steps, then `between` (the viewer goes away, say: it must not make
/// the stand-in wait, or the plant's lockstep times out), then `after` steps; then SIGINT.
/// At 5 times real time the view keeps up (250 samples a second of wall time; at `max`,
/// thousands, and the queue drops, as it should). Returns the plant's stderr, the
/// recording read back and the flight's wall time.
fn run_with_viewer_at(
    python: &str,
    addr: &str,
    name: &str,
    (before, after): (usize, usize),
    between: impl FnOnce(),
) -> (String, Value, Duration) {
    use common::KillOnDrop;
    use common::child_io::{lines_of, wait_for_line};
    let rrd = scratch(name).join("px4.rrd");
    let instance = common::ports::instance();
    let child = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(["run", "--instance", &instance.to_string(), "--speed", "5"])
        .args(["--quiet", "--view", addr, "--rrd", rrd.to_str().unwrap()])
        .env("NO_COLOR", "1")
        .env("RUST_LOG", "info")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("sixdof run");
    let mut plant = KillOnDrop {
        child,
        name: "sixdof run",
    };
    let err = lines_of(plant.child.stderr.take().unwrap());
    let mut seen = String::new();
    let listening = wait_for_line(
        &err,
        "listening for the autopilot",
        Duration::from_secs(60),
        &mut seen,
    );
    assert!(listening, "the plant did not start: {seen}");
    let to = std::net::SocketAddr::from(([127, 0, 0, 1], 4560 + instance));
    let mut px4 = FakePx4::connect(to);
    let motors = hover_command() as f32;
    let t0 = std::time::Instant::now();
    px4_plant::fly(&mut px4, before, motors);
    between();
    px4_plant::fly(&mut px4, after, motors);
    let wall = t0.elapsed();
    drop(px4);
    std::thread::sleep(Duration::from_millis(300));
    let ok = Command::new("kill")
        .args(["-INT", &plant.child.id().to_string()])
        .status()
        .expect("kill");
    assert!(ok.success());
    let status = plant.wait_for(Duration::from_secs(60)).expect("it stops");
    let text: String = seen + &err.iter().map(|l| l + "\n").collect::<String>();
    assert!(status.success(), "{text}");
    let last = (2..10)
        .map(|n| sixdof::sim::output::numbered(&rrd, n))
        .take_while(|p| p.exists())
        .last()
        .unwrap_or(rrd);
    (text, read_back(python, &last), wall)
}

/// What a flight that the viewer at `addr` did not stall shows: more than `steps` steps
/// (the freewheel's first among them) and no lockstep timeout, from the plant's last line
/// (`plant stopped ...`); every one of them sampled in the recording `r`; and one notice on
/// stderr about that viewer, saying `notice`.
fn flown_through(stderr: &str, r: &Value, addr: &str, steps: u64, notices: &[&str]) {
    let last = stderr
        .lines()
        .rfind(|l| l.contains("plant stopped"))
        .unwrap_or_else(|| panic!("no `plant stopped`: {stderr}"));
    let figure = |key: &str| -> u64 {
        let at = last.find(key).unwrap_or_else(|| panic!("{key} in {last}")) + key.len();
        let digits: String = last[at..]
            .chars()
            .take_while(char::is_ascii_digit)
            .collect();
        digits.parse().unwrap()
    };
    let (flown, timeouts) = (figure(" steps="), figure(" lockstep_timeouts="));
    assert!(flown > steps && timeouts == 0, "{stderr}");
    assert_eq!(
        r["entities"]["/vehicle/quadx/body"],
        expected(flown, 5),
        "{stderr}"
    );
    let said: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("view:") && l.contains(addr))
        .collect();
    assert_eq!(said.len(), 1, "said once: {stderr}");
    assert!(notices.iter().any(|n| said[0].contains(n)), "{stderr}");
}

/// A viewer address where a socket listens but never answers: the lockstep flight of
/// PX4 runs through (2000 steps at 5x, every HIL_SENSOR answered, no lockstep timeout), the
/// recording file is whole, and stderr says once that no viewer answered.
#[test]
fn a_viewer_that_never_answers_stalls_no_lockstep() {
    let Some(python) = rerun_python() else { return };
    let deaf = std::net::TcpListener::bind("127.0.0.1:0").expect("a port");
    let addr = deaf.local_addr().unwrap().to_string();
    let (err, r, wall) = run_with_viewer_at(&python, &addr, "deaf", (1000, 1000), || {});
    eprintln!("2000 steps (8 s) at 5x in {wall:?}");
    flown_through(&err, &r, &addr, 2000, &["no viewer answered"]);
    drop(deaf);
}

/// A running viewer (Rerun's own gRPC server, headless: `rerun --serve-grpc`) killed in
/// the middle of a PX4 lockstep flight: the flight runs through as above, the file is
/// whole, and stderr says once that the viewer went away.
#[test]
fn a_viewer_that_goes_away_mid_flight_stalls_no_lockstep() {
    let Some(python) = rerun_python() else { return };
    // the wheel's binary itself: `python -m rerun` runs it as a child, which killing the
    // Python would leave running
    let bin = Command::new(&python)
        .args([
            "-c",
            "import os, rerun_cli; print(os.path.dirname(rerun_cli.__file__))",
        ])
        .output()
        .expect("the rerun-sdk wheel's directory");
    let bin = Path::new(String::from_utf8_lossy(&bin.stdout).trim()).join("rerun");
    let port = common::ports::free_tcp_port();
    let server = Command::new(&bin)
        .args(["--serve-grpc", "--bind", "127.0.0.1"])
        .args(["--port", &port.to_string()])
        .env("RERUN_ANALYTICS", "false")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("rerun --serve-grpc");
    let mut server = common::KillOnDrop {
        child: server,
        name: "rerun --serve-grpc",
    };
    let lines = common::child_io::lines_of(server.child.stderr.take().unwrap());
    let mut seen = String::new();
    let listening = common::child_io::wait_for_line(
        &lines,
        "Listening for gRPC",
        Duration::from_secs(60),
        &mut seen,
    );
    assert!(listening, "the viewer's server did not start: {seen}");
    let addr = format!("127.0.0.1:{port}");
    // the view's thread reaches the viewer at once: 1000 steps are 0.8 s of wall time
    let (err, r, wall) = run_with_viewer_at(&python, &addr, "gone", (1000, 1500), || {
        let _ = server.child.kill();
        let _ = server.child.wait();
    });
    eprintln!("2500 steps (10 s) at 5x in {wall:?}");
    // which of the two the plant notices first depends on the scheduler: Rerun's client
    // marking its connection lost, or the view's queue filling while the client retries
    flown_through(
        &err,
        &r,
        &addr,
        2500,
        &["the viewer went away", "the viewer takes no data"],
    );
}
