//! The PX4 link over real loopback sockets, its lockstep and its sessions: these tests play
//! PX4's `simulator_mavlink` (the contract of docs/px4-hil.md, read from PX4's
//! `SimulatorMavlink.cpp`) against a plant started in-process with `sixdof::link::spawn`:
//! the sensors freewheel until PX4 answers, then lockstep one for one over TCP and over
//! UDP, and a new client after a disconnect gets a fresh session from home and a log file
//! of its own.
//!
//! Every test takes its own `--instance` from `common::ports` (the tests' range, ports free
//! when handed out), so they run in parallel beside any PX4 or ArduPilot SITL.

mod common;

use common::ports;
use common::px4::{FakePx4, actuators, ground_truth_request, last_ground_truth};
use common::px4_plant::{DT_US, HOME, config, fly, hover_command, start};
use mavlink::dialects::common::{HIL_SENSOR_DATA, MavMessage};
use sixdof::link::codec::{self, CodecCounters, Encoder};
use sixdof::link::{LinkKind, RunConfig, Speed};
use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

#[test]
fn px4_receives_hil_sensor_before_sending_anything_at_250_hz_of_sim_time() {
    // Real-time freewheel: 25 sensors take 24 periods of 4 ms of wall time.
    let plant = start(RunConfig {
        speed: Speed::Factor(1.0),
        ..config(ports::instance())
    });
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    let mut others = Vec::new();
    let first = px4.sensor(&mut others);
    let t0 = Instant::now();
    assert_eq!(first.time_usec, DT_US, "time starts at dt, > 0");
    let mut last = first.time_usec;
    for _ in 0..24 {
        let s = px4.sensor(&mut others);
        assert_eq!(
            s.time_usec,
            last + DT_US,
            "sim time grows by exactly 4000 us"
        );
        last = s.time_usec;
    }
    let wall = t0.elapsed();
    // Pacing can only make it slower: 24 x 4 ms = 96 ms (less 10 % for timer granularity);
    // the upper bound only guards against a stall on a loaded machine.
    assert!(
        wall >= Duration::from_millis(86) && wall < Duration::from_millis(1500),
        "{wall:?}"
    );
    let stats = plant.stop().unwrap();
    assert_eq!(
        stats.px4().counters.lockstep_steps,
        0,
        "no actuators were sent"
    );
    assert!(stats.px4().counters.freewheel_steps >= 25);
}

#[test]
fn lockstep_answers_each_actuator_message_with_exactly_one_sensor() {
    let plant = start(config(ports::instance()));
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    let mut others = Vec::new();
    // boot: a few freewheeling sensors before PX4 answers
    let mut times = Vec::new();
    for _ in 0..5 {
        times.push(px4.sensor(&mut others).time_usec);
    }
    let mut last = *times.last().unwrap();
    px4.send(&actuators(last, 0.0, false));
    // answer every sensor (those already on the way, then one per actuator)
    for _ in 0..300 {
        let s = px4.sensor(&mut others);
        times.push(s.time_usec);
        last = s.time_usec;
        px4.send(&actuators(last, 0.0, false));
    }
    // exactly one: the answer to the last actuator message, then nothing (the timeout is
    // 2 s, the quiet window 50 ms)
    let s = px4.sensor(&mut others);
    assert_eq!(s.time_usec, last + DT_US);
    assert!(
        !matches!(
            px4.recv(Duration::from_millis(50)),
            Some(MavMessage::HIL_SENSOR(_))
        ),
        "a second sensor without an actuator message"
    );
    assert!(
        times.windows(2).all(|w| w[1] == w[0] + DT_US),
        "strictly increasing by dt across freewheel and lockstep"
    );
    let stats = plant.stop().unwrap();
    assert_eq!(stats.px4().counters.lockstep_timeouts, 0);
    assert_eq!(stats.px4().counters.actuators, 301);
    // every actuator message steps once, except those answering sensors that were already
    // in flight when the lockstep began
    assert_eq!(
        stats.px4().counters.lockstep_steps + stats.px4().counters.stale_actuators,
        stats.px4().counters.actuators
    );
    assert!(
        stats.px4().counters.stale_actuators <= 5,
        "{:?}",
        stats.px4().counters
    );
    assert_eq!(stats.px4().codec.errors(), 0);
}

#[test]
fn over_udp_the_plant_sends_to_px4s_port_and_locksteps_on_the_replies() {
    let instance = ports::instance();
    // PX4 binds 14560 + N and waits for the first datagram
    let px4 = UdpSocket::bind(("127.0.0.1", 14560 + instance)).expect("bind PX4's UDP port");
    px4.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let plant = start(RunConfig {
        link: LinkKind::Px4Udp,
        ..config(instance)
    });
    let mut enc = Encoder::new(1, 1);
    let mut counters = CodecCounters::default();
    let mut buf = [0u8; 2048];
    let mut recv_sensor = |sock: &UdpSocket| -> (HIL_SENSOR_DATA, SocketAddr) {
        loop {
            let (n, from) = sock.recv_from(&mut buf).expect("a datagram from the plant");
            let mut got = None;
            codec::decode_datagram(&buf[..n], &mut counters, |_, m| {
                if let MavMessage::HIL_SENSOR(d) = m {
                    got = Some(d)
                }
            });
            if let Some(d) = got {
                return (d, from);
            }
        }
    };
    let (first, plant_addr) = recv_sensor(&px4);
    assert_eq!(first.time_usec, DT_US);
    assert_eq!(
        plant_addr, plant.endpoints.px4_local,
        "replies go to the sender"
    );
    // freewheel: a few more, then lockstep on our replies
    let mut last = first.time_usec;
    for _ in 0..3 {
        let (s, _) = recv_sensor(&px4);
        assert_eq!(s.time_usec, last + DT_US);
        last = s.time_usec;
    }
    for _ in 0..200 {
        let mut out = Vec::new();
        enc.encode(&actuators(last, 0.0, false), &mut out);
        px4.send_to(&out, plant_addr).unwrap();
        let (s, _) = recv_sensor(&px4);
        assert_eq!(s.time_usec, last + DT_US);
        last = s.time_usec;
    }
    // lockstep: after the answer to the last one, nothing more for 50 ms
    let mut out = Vec::new();
    enc.encode(&actuators(last, 0.0, false), &mut out);
    px4.send_to(&out, plant_addr).unwrap();
    let (s, _) = recv_sensor(&px4);
    assert_eq!(s.time_usec, last + DT_US);
    px4.set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let mut quiet = true;
    while let Ok((n, _)) = px4.recv_from(&mut buf) {
        codec::decode_datagram(&buf[..n], &mut counters, |_, m| {
            if matches!(m, MavMessage::HIL_SENSOR(_)) {
                quiet = false
            }
        });
    }
    assert!(quiet, "a sensor without an actuator message");
    let stats = plant.stop().unwrap();
    assert_eq!(stats.px4().counters.lockstep_timeouts, 0);
    assert_eq!(counters.errors(), 0);
}

#[test]
fn a_second_client_after_a_disconnect_gets_a_fresh_session_from_home() {
    let plant = start(config(ports::instance()));
    let u = hover_command() as f32 * 1.3;
    {
        let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
        px4.send(&ground_truth_request());
        let msgs = fly(&mut px4, 400, u);
        let gt = last_ground_truth(&msgs).unwrap();
        assert!(
            gt.alt as f64 / 1000.0 > HOME.2 + 1.0,
            "the first session flew away"
        );
    } // PX4 goes away
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    let mut others = Vec::new();
    let first = px4.sensor(&mut others);
    assert_eq!(first.time_usec, DT_US, "time restarts");
    px4.send(&ground_truth_request());
    let msgs = fly(&mut px4, 10, 0.0);
    let gt = last_ground_truth(&msgs).expect("ground truth");
    let alt = gt.alt as f64 / 1000.0;
    assert!(
        (alt - HOME.2).abs() < 0.2,
        "back on the ground at home: {alt} m"
    );
    assert!((gt.lat as f64 / 1e7 - HOME.0).abs() < 1e-6);
    let stats = plant.stop().unwrap();
    assert_eq!((stats.sessions, stats.disconnects), (2, 1));
}

/// The log moves to a new file per autopilot session, created with the session's first row:
/// after a disconnect with no second session there is no `log-2.csv` (an empty file the
/// plotter would reject); a second session then writes its rows there. Each file has the
/// quadx's four motor-command columns.
#[test]
fn a_disconnect_leaves_no_empty_log_file_and_the_next_session_fills_the_next() {
    let dir = std::env::temp_dir().join(format!("sixdof-sessions-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("run.csv");
    let second = dir.join("run-2.csv");
    let plant = start(RunConfig {
        log: Some(log.clone()),
        ..config(ports::instance())
    });
    {
        let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
        fly(&mut px4, 100, 0.0);
    } // PX4 goes away
    let disconnected = Instant::now();
    while plant.stats().disconnects == 0 && disconnected.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(100));
    let second_after_disconnect = second.exists();
    {
        let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
        fly(&mut px4, 100, 0.0);
    }
    let stats = plant.stop().unwrap();
    let first = std::fs::read_to_string(&log).unwrap();
    let next = std::fs::read_to_string(&second).unwrap_or_default();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(stats.sessions, 2);
    assert!(
        !second_after_disconnect,
        "run-2.csv created before a session stepped"
    );
    for (name, text) in [("run.csv", &first), ("run-2.csv", &next)] {
        let header = text.lines().next().unwrap_or_default();
        for motor in 1..=4 {
            assert!(
                header.contains(&format!(",motor{motor}_")) && header.contains("_cmd"),
                "{name}: no motor {motor} command column in `{header}`"
            );
        }
        // 100 steps at 250 Hz = 0.4 s at 50 rows per second: 20 rows
        assert!(
            (19..=21).contains(&(text.lines().count() - 1)),
            "{name}: {} rows",
            text.lines().count() - 1
        );
    }
}
