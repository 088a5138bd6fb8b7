//! What `sixdof run` says while it starts and waits: a port another process holds (named
//! with its protocol, address and port, and the `--instance` way out), the `--gcs` forms it
//! takes and those it refuses, and over `--link px4-udp` that it only sends until PX4
//! answers. Ports and instances from `common::ports`.

mod common;

use common::child_io::{lines_for, lines_of};
use common::ports;
use std::net::{TcpListener, UdpSocket};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

fn sixdof() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sixdof"))
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A port held by another process (here the test): PX4's TCP port, ArduPilot's UDP port.
/// The plant exits 1 naming the protocol, the address and port and the link, and suggests
/// `--instance N` with the autopilot's matching option.
#[test]
fn a_port_in_use_is_named_with_its_protocol_and_another_instance_suggested() {
    // (link, protocol, the port of instance N, its formula, the autopilot's option)
    type Case = (
        &'static str,
        &'static str,
        fn(u16) -> u16,
        &'static str,
        &'static str,
    );
    let cases: [Case; 2] = [
        ("px4-tcp", "TCP", |n| 4560 + n, "4560+N", "px4 -i N"),
        (
            "ardupilot-json",
            "UDP",
            |n| 9002 + 10 * n,
            "9002+10N",
            "-I N",
        ),
    ];
    for (link, proto, port, formula, option) in cases {
        let n = ports::instance();
        let addr = ("127.0.0.1", port(n));
        // held as the other process holds it: a listener, or a bound datagram socket
        let _held = match proto {
            "TCP" => (Some(TcpListener::bind(addr).expect("hold the port")), None),
            _ => (None, Some(UdpSocket::bind(addr).expect("hold the port"))),
        };
        let out = sixdof()
            .args(["run", "--link", link, "--quiet"])
            .args(["--instance", &n.to_string()])
            .output()
            .expect("run sixdof");
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{err}");
        let says = format!(
            "error: {proto} 127.0.0.1:{} ({link}, instance {n}) is already in use",
            port(n)
        );
        assert!(err.contains(&says), "expected {says:?} in {err}");
        assert!(
            err.contains(&format!("--instance N (port {formula})")) && err.contains(option),
            "{err}"
        );
    }
}

/// `--gcs` takes what the docs give, `udp:HOST:PORT` and `HOST:PORT` (the plant then
/// serves), and refuses `tcp:` (the link is UDP only) and other schemes with the supported
/// forms, exit 2, never a resolver's "failed to lookup address information".
#[test]
fn gcs_takes_the_documented_forms_and_refuses_tcp_with_what_it_takes() {
    for form in ["udp:127.0.0.1:PORT", "127.0.0.1:PORT"] {
        let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
        gcs.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        let port = gcs.local_addr().unwrap().port().to_string();
        let mut plant = common::KillOnDrop {
            child: sixdof()
                .args([
                    "run",
                    "--quiet",
                    "--instance",
                    &ports::instance().to_string(),
                ])
                .args(["--gcs", &form.replace("PORT", &port)])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("start sixdof run"),
            name: "sixdof run",
        };
        let mut buf = [0u8; 512];
        let got = gcs.recv(&mut buf);
        assert!(
            got.is_ok(),
            "--gcs {form}: no telemetry ({got:?}; exited: {:?})",
            plant.exited()
        );
    }
    for (bad, why) in [
        ("tcp:127.0.0.1:14551", "UDP only"),
        ("udpin:0.0.0.0:14550", "`udpin:` is not a scheme of --gcs"),
        ("udp://127.0.0.1:14550", "not a URL"),
        ("udp:127.0.0.1", "expected"),
    ] {
        let out = sixdof()
            .args(["run", "--quiet", "--gcs", bad])
            .args(["--instance", &ports::instance().to_string()])
            .output()
            .expect("run sixdof");
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "--gcs {bad}: {err}");
        assert!(
            err.contains(why) && err.contains("udp:HOST:PORT or HOST:PORT"),
            "--gcs {bad}: {err}"
        );
        assert!(!err.contains("lookup"), "--gcs {bad}: {err}");
    }
}

/// `--link px4-udp` with nothing on 14560+N: the log and the status line say the plant
/// sends there and waits for PX4, and never "connected", for 2.5 s (two status lines);
/// once PX4 answers (here a HEARTBEAT from 14560+N to the plant's source port) both say
/// connected.
#[test]
fn px4_udp_says_it_waits_for_px4_until_px4_answers() {
    let n = ports::instance();
    let port = 14560 + n;
    let mut plant = common::KillOnDrop {
        child: sixdof()
            .args(["run", "--link", "px4-udp", "--instance", &n.to_string()])
            .env("NO_COLOR", "1")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start sixdof run"),
        name: "sixdof run",
    };
    let rx = lines_of(plant.child.stderr.take().expect("piped stderr"));
    let before = lines_for(&rx, Duration::from_millis(2500)).join("\n");
    assert!(
        before.contains(&format!(
            "sending HIL_SENSOR to UDP port {port}, waiting for PX4"
        )),
        "{before}"
    );
    let status_lines = before
        .lines()
        .filter(|l| l.contains(&format!("sending to {port}, waiting for PX4")))
        .count();
    assert!(status_lines >= 2, "two status lines waiting:\n{before}");
    assert!(!before.contains("connected"), "{before}");

    // PX4 binds its port and answers the first HIL_SENSOR with a HEARTBEAT
    let px4 = UdpSocket::bind(("127.0.0.1", port)).expect("bind PX4's UDP port");
    px4.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let mut buf = [0u8; 1024];
    let (_, plant_addr) = px4.recv_from(&mut buf).expect("HIL_SENSOR");
    let mut enc = sixdof::link::codec::Encoder::new(1, 1);
    let mut frame = Vec::new();
    enc.encode(
        &mavlink::dialects::common::MavMessage::HEARTBEAT(Default::default()),
        &mut frame,
    );
    px4.send_to(&frame, plant_addr).unwrap();
    let after = lines_for(&rx, Duration::from_millis(2500)).join("\n");
    assert!(after.contains("PX4 answered: connected"), "{after}");
    assert!(
        after.contains("PX4 connected, freewheeling"),
        "the status line:\n{after}"
    );
}

fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("sixdof-cli-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A world file may hold only wind: without `[initial]` the vehicle rests on its gear at
/// `--home` (PX4's home without it), in the file's wind.
#[test]
fn a_world_file_without_initial_rests_at_home_in_its_wind() {
    let wind = temp_file(
        "wind_only.toml",
        "[environment.wind]\nsteady_ned_mps = [5.0, 0.0, 0.0]\n",
    );
    let at = |home: Option<(f64, f64, f64)>| {
        let cfg = sixdof::link::RunConfig {
            world: Some(wind.clone()),
            home,
            ..Default::default()
        };
        let w = sixdof::link::world_for(&cfg).unwrap_or_else(|e| panic!("{e}"));
        let a = w.aux();
        (
            a.geodetic.lat_rad.to_degrees(),
            a.geodetic.lon_rad.to_degrees(),
            a.geodetic.alt_m,
            a.wind_ned_mps.x,
            w.held(),
        )
    };
    let (lat, lon, alt, north, held) = at(Some((10.0, 20.0, 100.0)));
    assert!(
        (lat - 10.0).abs() < 1e-9 && (lon - 20.0).abs() < 1e-9,
        "{lat} {lon}"
    );
    assert!(
        (100.0..101.0).contains(&alt),
        "on its skids at 100 m: {alt}"
    );
    assert_eq!(north, 5.0, "the file's wind");
    assert!(!held, "at rest on the ground, not held in the air");
    let (lat, lon, alt, _, _) = at(None);
    let (hlat, hlon, halt) = sixdof::link::DEFAULT_HOME;
    assert!((lat - hlat).abs() < 1e-9 && (lon - hlon).abs() < 1e-9);
    assert!((halt..halt + 1.0).contains(&alt), "{alt}");
}

/// A scenario file given as a world is taken: the plant serves, and says once that it is
/// a scenario file whose scenario-only keys it ignores. A world file with `[initial]` and
/// `--home` both say where to start: refused, exit 2.
#[test]
fn a_scenario_file_as_world_is_taken_and_its_scenario_keys_said_ignored_once() {
    let scenario = common::path("tests/scenarios/airframe_quadx_hover.toml");
    let mut plant = common::KillOnDrop {
        child: sixdof()
            .args(["run", "--world", scenario.to_str().unwrap(), "--quiet"])
            .args(["--instance", &ports::instance().to_string()])
            .env("NO_COLOR", "1")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start sixdof run"),
        name: "sixdof run",
    };
    let rx = lines_of(plant.child.stderr.take().unwrap());
    let seen = lines_for(&rx, Duration::from_millis(1500)).join("\n");
    assert!(plant.exited().is_none(), "serving: {seen}");
    let note = "is a scenario file: run takes its [initial], [environment], [params], \
                [[param_changes]] and [vehicle] and ignores airframe, duration_s, dt_s, armed";
    assert_eq!(seen.matches(note).count(), 1, "said once:\n{seen}");

    let out = sixdof()
        .args(["run", "--world", scenario.to_str().unwrap()])
        .args(["--home", "47.0,8.0,400", "--quiet"])
        .args(["--instance", &ports::instance().to_string()])
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("both --home and the [initial] table"), "{err}");
}
