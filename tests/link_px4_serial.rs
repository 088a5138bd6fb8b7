//! `--link px4-serial` (HITL) against a stand-in flight controller on a pseudo-terminal pair
//! (tests/common/fc.rs), which speaks PX4's HITL side: HIL_SENSOR and HIL_GPS in,
//! HIL_ACTUATOR_CONTROLS and its own MAVLink (HEARTBEAT, STATUSTEXT, ...) out, no lockstep.
//! A real PX4 SITL cannot run HITL (it runs lockstep over a socket), so the pty is the proof
//! on a machine without a board; docs/px4-hil.md says what a user with a Pixhawk sets.
//!
//! One long test: 60 s of a hover at real time, which also gives the HIL_SENSOR rate and
//! jitter and the HIL_GPS rate. Every other test flies a few seconds.
#![cfg(target_os = "linux")]

mod common;

use common::Table;
use common::fc::{Cable, FakeFc, Hover, Received};
use common::ports::{free_udp_port, instance};
use common::px4::actuators;
use common::px4_plant::hover_command;
use mavlink::dialects::common::{
    COMMAND_LONG_DATA, HIL_SENSOR_DATA, MavCmd, MavMessage, MavSeverity, PARAM_REQUEST_READ_DATA,
    STATUSTEXT_DATA,
};
use sixdof::link::codec::encode_v2;
use sixdof::link::serial::SerialPort;
use sixdof::link::{self, LinkKind, Phase, PlantHandle, RunConfig};
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The step, s, and PX4's HITL sensor interval at 921600 baud: one HIL_SENSOR per step.
const DT_S: f64 = 0.004;

/// A directory of its own for one test's device and log.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sixdof-hitl-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// quadx at rest 10 m above PX4's home, held until the flight controller arms.
fn airborne_world(dir: &Path) -> PathBuf {
    let world = dir.join("world.toml");
    std::fs::write(
        &world,
        "[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 498.0\n\
         home_alt_m = 488.0\non_ground = false\nvelocity_body_mps = [0.0, 0.0, 0.0]\n\
         euler_deg = [0.0, 0.0, 0.0]\n",
    )
    .unwrap();
    world
}

fn hitl(device: &Path) -> RunConfig {
    RunConfig {
        link: LinkKind::Px4Serial,
        serial: Some(device.to_path_buf()),
        instance: instance(),
        status_line: false,
        ..RunConfig::default()
    }
}

fn start(cfg: RunConfig) -> PlantHandle {
    link::spawn(cfg).expect("the plant opens the pty")
}

/// A plant holding quadx in the air (logged), the board on its cable, its hover controller.
fn airborne(name: &str) -> (PlantHandle, FakeFc, Hover, PathBuf) {
    let dir = scratch(name);
    let cable = Cable::plugged(&dir);
    let log = dir.join("flight.csv");
    let plant = start(RunConfig {
        world: Some(airborne_world(&dir)),
        log: Some(log.clone()),
        ..hitl(&cable.device)
    });
    (plant, FakeFc::new(cable), Hover::new(hover_command()), log)
}

/// What one stretch of flying saw.
#[derive(Default)]
struct Flight {
    /// Arrival time and time_usec of every HIL_SENSOR.
    sensors: Vec<(Instant, u64)>,
    gps: usize,
    /// Every frame that was not HIL_SENSOR or HIL_GPS.
    others: Vec<Received>,
}

/// Fly for `wall` as the flight controller does: each HIL_SENSOR answered with the hover
/// controller's HIL_ACTUATOR_CONTROLS, HIL_GPS taken in, a HEARTBEAT a second.
fn fly(fc: &mut FakeFc, hover: &mut Hover, wall: Duration, flight: &mut Flight) {
    let end = Instant::now() + wall;
    while Instant::now() < end {
        fc.heartbeat_if_due(hover.armed);
        let Some(r) = fc.recv(Duration::from_millis(50)) else {
            continue;
        };
        match &r.message {
            Some(MavMessage::HIL_SENSOR(s)) => {
                flight.sensors.push((r.at, s.time_usec));
                let answer = hover.on_sensor(s);
                fc.send(&answer);
            }
            Some(MavMessage::HIL_GPS(g)) => {
                flight.gps += 1;
                hover.on_gps(g);
            }
            _ => flight.others.push(r),
        }
    }
}

/// The p-th fraction of `v` (sorted in place), nearest rank.
fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
}

/// Height above the held start and tilt, over the log's rows after `from_s`: (the largest
/// height error, m; the largest tilt, deg; the horizontal distance at the end, m).
fn held(log: &Table, from_s: f64) -> (f64, f64, f64) {
    let (t, down) = (log.col("t_s"), log.col("down_m"));
    let (phi, theta) = (log.col("phi_rad"), log.col("theta_rad"));
    let (n, e) = (log.col("north_m"), log.col("east_m"));
    let start = log.rows[0][down];
    let mut worst = (0.0f64, 0.0f64);
    for r in log.rows.iter().filter(|r| r[t] >= from_s) {
        worst.0 = worst.0.max((r[down] - start).abs());
        let tilt = (r[phi].cos() * r[theta].cos())
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        worst.1 = worst.1.max(tilt);
    }
    let last = log.rows.last().unwrap();
    (worst.0, worst.1, last[n].hypot(last[e]))
}

/// 60 s of a hover over the serial link at real time, the flight controller closing its
/// loops on the sensors alone: the world's clock keeps the wall clock's (within 0.2 %:
/// 120 ms over a minute, less than a loaded CI machine's scheduling can shift it and far
/// below the 250 ms one message may make up for); HIL_SENSOR every 4 ms on average within
/// 5 % (a wake-up late by whole steps carries them in one message, so on a busy machine
/// the message rate sits under 250 Hz while the world's clock does not lose a step: 4.008
/// ms on an idle machine, 4.072 ms with three other builds running), its 99th-percentile
/// interval under 12 ms (three periods: a 2-core CI machine shared with the rest of the
/// suite); HIL_GPS at the GPS model's 10 Hz (+-1 %); no step dropped; the vehicle within
/// 0.5 m of its start height and 3 deg of level from 5 s after arming on (the height loop
/// settles in ~3 s). That a late wake-up sends one message, not a burst, is the unit test
/// `a_late_wake_up_catches_up_in_one_sensor_message_without_a_burst` (fake time): here the
/// intervals under 1 ms are reported, not bounded, since the stand-in's own late reads
/// make them too. Figures go to stderr.
#[test]
fn a_hover_holds_60_s_at_real_time_with_hil_sensor_at_250_hz_and_hil_gps_at_10_hz() {
    let (plant, mut fc, mut hover, log) = airborne("hover");
    let mut flight = Flight::default();
    let t0 = Instant::now();
    fly(&mut fc, &mut hover, Duration::from_secs(60), &mut flight);
    let wall_s = t0.elapsed().as_secs_f64();
    let stats = plant.stop().expect("the plant stops cleanly");

    let (first, last) = (flight.sensors[0], *flight.sensors.last().unwrap());
    let wall = (last.0 - first.0).as_secs_f64();
    let sim = (last.1 - first.1) as f64 * 1e-6;
    let mut intervals: Vec<f64> = flight
        .sensors
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).as_secs_f64() * 1e3)
        .collect();
    let mean_ms = intervals.iter().sum::<f64>() / intervals.len() as f64;
    let bunched = intervals.iter().filter(|&&i| i < 1.0).count() as f64 / intervals.len() as f64;
    let p50 = percentile(&mut intervals, 0.5);
    let p99 = percentile(&mut intervals, 0.99);
    let max = *intervals.last().unwrap();
    let gps_hz = flight.gps as f64 / wall_s;
    let px4 = stats.px4();
    let table = Table::parse(&std::fs::read_to_string(&log).unwrap());
    let (dh, tilt, drift) = held(&table, 5.0);
    eprintln!(
        "HITL hover {wall_s:.1} s: HIL_SENSOR {} msgs, interval mean {mean_ms:.4} ms p50 \
         {p50:.3} p99 {p99:.3} max {max:.3}, under 1 ms {:.2} %; sim/wall {:.5}; HIL_GPS {gps_hz:.2} Hz; late \
         wake-ups {} (+{} steps), dropped steps {}; height error {dh:.3} m, tilt {tilt:.2} \
         deg, drift {drift:.2} m",
        flight.sensors.len(),
        bunched * 100.0,
        sim / wall,
        px4.counters.late_wakeups,
        px4.counters.catch_up_steps,
        px4.counters.dropped_steps,
    );
    assert!(
        (sim / wall - 1.0).abs() < 2e-3,
        "sim {sim} s over wall {wall} s"
    );
    assert!(
        (mean_ms / (DT_S * 1e3) - 1.0).abs() < 5e-2,
        "mean interval {mean_ms} ms"
    );
    assert!(p99 < 12.0, "p99 interval {p99} ms");
    assert!((gps_hz / 10.0 - 1.0).abs() < 0.01, "HIL_GPS at {gps_hz} Hz");
    assert_eq!(px4.counters.dropped_steps, 0);
    assert_eq!(px4.phase, Some(Phase::RealTime));
    assert!(stats.armed || hover.armed, "the flight controller armed");
    assert_eq!(px4.counters.lockstep_steps, 0, "no lockstep in HITL");
    assert!(table.rows.last().unwrap()[table.col("t_s")] > 59.0);
    assert!(
        dh < 0.5 && tilt < 3.0,
        "height error {dh} m, tilt {tilt} deg"
    );
}

/// The plant as the flight controller's gateway (jMAVSim's role): the board's STATUSTEXT
/// reaches the ground station byte for byte (its system id 1 and sequence kept) and its
/// HIL_ACTUATOR_CONTROLS never do; the ground station's COMMAND_LONG to system 1 reaches
/// the board byte for byte, and its PARAM_REQUEST_READ to the plant's own system id stays
/// with the plant (answered by the plant, not passed on). The GCS port is one the OS gave.
#[test]
fn the_flight_controller_and_the_ground_station_talk_through_the_plant_both_ways() {
    let dir = scratch("gcs");
    let cable = Cable::plugged(&dir);
    let gcs = UdpSocket::bind(("127.0.0.1", free_udp_port())).expect("the GCS port");
    gcs.set_read_timeout(Some(Duration::from_millis(20)))
        .unwrap();
    let cfg = RunConfig {
        gcs: Some(gcs.local_addr().unwrap()),
        ..hitl(&cable.device)
    };
    let plant_id = sixdof::link::gcs::system_id(cfg.instance);
    let plant = start(cfg);
    let plant_gcs: SocketAddr = plant.endpoints.gcs_local.unwrap();
    let mut fc = FakeFc::new(cable);

    let text = MavMessage::STATUSTEXT(STATUSTEXT_DATA {
        severity: MavSeverity::MAV_SEVERITY_INFO,
        text: "HITL: hello from the board".into(),
        ..STATUSTEXT_DATA::DEFAULT
    });
    let board_text = encode_v2(1, 1, 77, &text);
    let command = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_REQUEST_MESSAGE,
        param1: 148.0, // AUTOPILOT_VERSION
        target_system: 1,
        target_component: 1,
        ..COMMAND_LONG_DATA::DEFAULT
    });
    let gcs_command = encode_v2(255, 190, 5, &command);
    let for_plant = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        target_system: plant_id,
        target_component: 1,
        param_id: "SIM_SPEEDUP".into(),
        param_index: -1,
    });
    let gcs_param = encode_v2(255, 190, 6, &for_plant);

    let (mut gcs_got_text, mut gcs_got_hil, mut gcs_got_param) = (false, false, false);
    let (mut fc_got_command, mut fc_got_param) = (false, false);
    let mut buf = [0u8; 2048];
    let end = Instant::now() + Duration::from_secs(10);
    while Instant::now() < end && !(gcs_got_text && fc_got_command && gcs_got_param) {
        fc.send(&actuators(0, 0.0, false));
        fc.cable.write(&board_text);
        gcs.send_to(&gcs_command, plant_gcs).unwrap();
        gcs.send_to(&gcs_param, plant_gcs).unwrap();
        while let Ok((n, _)) = gcs.recv_from(&mut buf) {
            let d = &buf[..n];
            gcs_got_text |= d == &board_text[..];
            gcs_got_hil |= d.len() > 9 && d[7] == 93; // HIL_ACTUATOR_CONTROLS
            gcs_got_param |= d.len() > 9 && d[5] == plant_id && d[7] == 22; // PARAM_VALUE
        }
        let stop = Instant::now() + Duration::from_millis(50);
        while let Some(r) = fc.recv(stop.saturating_duration_since(Instant::now())) {
            fc_got_command |= r.bytes == gcs_command;
            fc_got_param |= r.bytes == gcs_param;
        }
    }
    let stats = plant.stop().unwrap();
    let serial = stats.px4().serial;
    eprintln!(
        "relayed fc>gcs {} gcs>fc {}",
        serial.frames_to_gcs, serial.frames_from_gcs
    );
    assert!(
        gcs_got_text,
        "the board's STATUSTEXT reached the GCS unchanged"
    );
    assert!(
        fc_got_command,
        "the GCS's COMMAND_LONG reached the board unchanged"
    );
    assert!(
        gcs_got_param,
        "the plant answered its own parameter request"
    );
    assert!(!gcs_got_hil, "a HIL message went to the GCS");
    assert!(
        !fc_got_param,
        "the plant's own parameter request went to the board"
    );
    assert!(serial.frames_to_gcs > 0 && serial.frames_from_gcs > 0);
}

/// The cable pulled in flight: the plant sees the hang-up, the world holds (its clock stops,
/// the vehicle waits in the air) for the second the device is away, and when the device
/// is back at its path the stream goes on from where it held: the next HIL_SENSOR is
/// stamped within 0.1 s of simulated time of the last one before (the time away is not
/// owed), and the hover goes on within 0.5 m of its height.
#[test]
fn a_cable_pulled_mid_flight_holds_the_world_and_it_goes_on_when_plugged_again() {
    let (plant, mut fc, mut hover, log) = airborne("replug");
    let mut before = Flight::default();
    fly(&mut fc, &mut hover, Duration::from_secs(3), &mut before);
    assert!(hover.armed);

    fc.cable.unplug();
    std::thread::sleep(Duration::from_millis(300));
    let away = plant.stats();
    std::thread::sleep(Duration::from_secs(1));
    let still = plant.stats();
    assert_eq!(away.px4().serial.hangups, 1, "the hang-up seen");
    assert_eq!(
        still.total_steps, away.total_steps,
        "the world held while away"
    );
    assert_eq!(
        still.px4().phase,
        Some(Phase::RealTime),
        "the session stays"
    );

    fc.cable.plug();
    fc.decoder.clear();
    let mut after = Flight::default();
    fly(&mut fc, &mut hover, Duration::from_secs(3), &mut after);
    let stats = plant.stop().unwrap();
    let last_before = before.sensors.last().unwrap().1;
    let first_after = after
        .sensors
        .first()
        .expect("sensors again after the replug")
        .1;
    let gap_s = (first_after - last_before) as f64 * 1e-6;
    let px4 = stats.px4();
    eprintln!(
        "replug: {} sensors before, {} after, simulated gap {gap_s:.3} s; late wake-ups {}, \
         dropped steps {}",
        before.sensors.len(),
        after.sensors.len(),
        px4.counters.late_wakeups,
        px4.counters.dropped_steps,
    );
    assert_eq!(
        px4.counters.dropped_steps, 0,
        "the time away is not owed, nor dropped"
    );
    assert_eq!(stats.px4().serial.reopens, 1);
    assert!(gap_s < 0.1, "the world jumped {gap_s} s across the replug");
    assert!(
        after.sensors.len() > 600,
        "{} sensors in 3 s",
        after.sensors.len()
    );
    let table = Table::parse(&std::fs::read_to_string(&log).unwrap());
    let (dh, tilt, _) = held(&table, 0.0);
    assert!(
        dh < 0.5 && tilt < 5.0,
        "height error {dh} m, tilt {tilt} deg"
    );
}

/// A small deterministic generator for the noise (xorshift64).
fn noise(state: &mut u64) -> u8 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 24) as u8
}

/// 10,000 corrupted bytes on the line: random bytes (one in eight an STX of MAVLink 2 or 1,
/// so that the decoder takes false starts) and real HIL_ACTUATOR_CONTROLS frames with one
/// byte flipped. Every one of the 10,000 bytes is counted as skipped, the frames after
/// them decode (the stream resynchronised on the next STX), HIL_SENSOR keeps coming, and
/// the plant stops cleanly (no panic).
#[test]
fn ten_thousand_corrupted_bytes_are_counted_and_the_stream_resynchronises() {
    let dir = scratch("noise");
    let cable = Cable::plugged(&dir);
    let plant = start(hitl(&cable.device));
    let mut fc = FakeFc::new(cable);
    let good = |fc: &mut FakeFc, n: usize| {
        let mut sensors = 0;
        while sensors < n {
            if let Some(Received {
                message: Some(MavMessage::HIL_SENSOR(HIL_SENSOR_DATA { time_usec, .. })),
                ..
            }) = fc.recv(Duration::from_secs(2))
            {
                fc.send(&actuators(time_usec, 0.0, false));
                sensors += 1;
            }
        }
    };
    good(&mut fc, 250);
    let before = plant.stats().px4();

    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut injected = Vec::with_capacity(10_000);
    let frame = encode_v2(1, 1, 0, &actuators(0, 0.5, false));
    while injected.len() < 10_000 {
        if noise(&mut state) < 32 {
            let mut f = frame.clone();
            let at = 1 + noise(&mut state) as usize % (f.len() - 1);
            f[at] ^= 1 << (noise(&mut state) % 8);
            injected.extend_from_slice(&f);
        } else {
            let b = match noise(&mut state) % 8 {
                0 => 0xFD,
                1 => 0xFE,
                _ => noise(&mut state),
            };
            injected.push(b);
        }
    }
    injected.truncate(10_000);
    for chunk in injected.chunks(500) {
        fc.cable.write(chunk);
    }
    good(&mut fc, 500);
    let stats = plant.stop().expect("no panic: the plant stops cleanly");
    let after = stats.px4();
    let skipped = after.codec.skipped_bytes - before.codec.skipped_bytes;
    let actuators_after = after.counters.actuators - before.counters.actuators;
    eprintln!(
        "noise: skipped {skipped} bytes, crc errors {}, garbage {}, actuators after {}",
        after.codec.crc_errors - before.codec.crc_errors,
        after.codec.garbage_bytes - before.codec.garbage_bytes,
        actuators_after
    );
    assert_eq!(skipped, 10_000, "every corrupted byte counted, no good one");
    assert!(after.codec.crc_errors > before.codec.crc_errors);
    assert!(
        actuators_after >= 499,
        "{actuators_after} of the 500 good frames after the noise decoded"
    );
}

/// `sixdof run --link px4-serial` with a device that does not exist, one another program
/// holds, or none: exit 1 naming the device and the OS error for the first two, exit 2
/// (bad input) saying what is needed for the last.
#[test]
fn a_missing_or_busy_device_exits_1_naming_it_and_the_os_error() {
    let run = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_sixdof"))
            .args(["run", "--link", "px4-serial", "--quiet"])
            .args(args)
            .output()
            .expect("sixdof runs");
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    let (code, err) = run(&["--serial", "/dev/ttyACM_NO_SUCH_BOARD"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("/dev/ttyACM_NO_SUCH_BOARD") && err.contains("(os error 2)"),
        "{err}"
    );

    let (_master, slave) = common::fc::openpty();
    let _held = SerialPort::open(&slave, 921600).expect("the pty opens");
    let (code, err) = run(&["--serial", slave.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains(slave.to_str().unwrap()) && err.contains("busy"),
        "{err}"
    );

    let (code, err) = run(&[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--serial"), "{err}");
    let (code, err) = run(&["--serial", "/dev/null", "--baud", "12345"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("921600"), "{err}");
}
