//! The PX4 link over real loopback sockets, from a ground station and from the binary: a
//! ground station sees a plant started in-process with `sixdof::link::spawn` (its
//! telemetry, and MANUAL_CONTROL moving the motors once armed), and one run of the
//! `sixdof run` binary serves PX4's `simulator_mavlink` (the contract of docs/px4-hil.md)
//! on TCP 4560 + instance.
//!
//! Every test takes its own `--instance` from `common::ports` (ports free when handed out), so
//! they run in parallel.

mod common;

use common::KillOnDrop;
use common::ports;
use common::px4::{FakePx4, actuators};
use common::px4_plant::{DT_US, config, start};
use mavlink::dialects::common::{
    COMMAND_LONG_DATA, MANUAL_CONTROL_DATA, MavCmd, MavMessage, MavResult,
};
use sixdof::link::codec::{self, CodecCounters, Encoder, StreamDecoder};
use sixdof::link::{RunConfig, Speed};
use std::collections::VecDeque;
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::time::{Duration, Instant};

#[test]
fn a_ground_station_sees_the_plant_and_manual_control_moves_the_motors() {
    let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
    gcs.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let instance = ports::instance();
    let plant = start(RunConfig {
        gcs: Some(gcs.local_addr().unwrap()),
        speed: Speed::Factor(1.0),
        ..config(instance)
    });
    let mut counters = CodecCounters::default();
    let mut buf = [0u8; 2048];
    let mut seen: Vec<(u32, MavMessage)> = Vec::new();
    let mut plant_addr = None;
    let mut listen = |gcs: &UdpSocket, seen: &mut Vec<(u32, MavMessage)>, for_: Duration| {
        let end = Instant::now() + for_;
        while Instant::now() < end {
            if let Ok((n, from)) = gcs.recv_from(&mut buf) {
                plant_addr = Some(from);
                codec::decode_datagram(&buf[..n], &mut counters, |h, m| {
                    seen.push((h.system_id, m))
                });
            }
        }
        plant_addr
    };
    let addr = listen(&gcs, &mut seen, Duration::from_millis(1500)).expect("telemetry");
    let has = |seen: &[(u32, MavMessage)], id: u32| {
        seen.iter()
            .any(|(_, m)| mavlink::Message::message_id(m) == id)
    };
    assert!(has(&seen, 0), "HEARTBEAT");
    assert!(has(&seen, 30), "ATTITUDE");
    assert!(has(&seen, 33), "GLOBAL_POSITION_INT");
    assert!(has(&seen, 74), "VFR_HUD");
    assert!(has(&seen, 1), "SYS_STATUS");
    let sysid = seen[0].0;
    assert_eq!(
        sysid,
        u32::from(sixdof::link::gcs::system_id(instance)),
        "system id 200 + instance"
    );
    let hb = seen.iter().find_map(|(_, m)| match m {
        MavMessage::HEARTBEAT(h) => Some(h.clone()),
        _ => None,
    });
    assert_eq!(
        hb.unwrap().mavtype,
        mavlink::dialects::common::MavType::MAV_TYPE_QUADROTOR
    );

    // arm, then full throttle for a second, at 20 Hz like a joystick
    let mut enc = Encoder::new(255, 190);
    let mut send = |m: &MavMessage| {
        let mut out = Vec::new();
        enc.encode(m, &mut out);
        gcs.send_to(&out, addr).unwrap();
    };
    send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        param1: 1.0,
        target_system: sysid as u8,
        target_component: 1,
        ..COMMAND_LONG_DATA::DEFAULT
    }));
    seen.clear();
    for _ in 0..20 {
        send(&MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
            x: 0,
            y: 0,
            z: 1000,
            r: 0,
            target: sysid as u8,
            ..MANUAL_CONTROL_DATA::DEFAULT
        }));
        listen(&gcs, &mut seen, Duration::from_millis(50));
    }
    assert!(
        seen.iter().any(|(_, m)| matches!(m, MavMessage::COMMAND_ACK(a) if a.result == MavResult::MAV_RESULT_ACCEPTED)),
        "arming accepted"
    );
    let throttle = seen.iter().rev().find_map(|(_, m)| match m {
        MavMessage::VFR_HUD(v) => Some(v.throttle),
        _ => None,
    });
    assert_eq!(
        throttle,
        Some(100),
        "VFR_HUD shows the motors at full throttle"
    );
    let rel_alt = seen.iter().rev().find_map(|(_, m)| match m {
        MavMessage::GLOBAL_POSITION_INT(p) => Some(p.relative_alt),
        _ => None,
    });
    // full throttle: thrust 1.86 x weight; about 1 s after spin-up it is metres up
    assert!(rel_alt.unwrap() > 500, "relative altitude {rel_alt:?} mm");
    let stats = plant.stop().unwrap();
    assert!(stats.gcs.manual_controls >= 20);
    assert!(stats.free_run_steps > 200);
    assert_eq!(counters.errors(), 0);
}

#[test]
fn the_sixdof_run_binary_serves_px4_on_4560_plus_instance() {
    let instance = ports::instance();
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args([
            "run",
            "--instance",
            &instance.to_string(),
            "--speed",
            "max",
            "--quiet",
        ])
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("start sixdof run");
    // killed and reaped on every way out of this test, a failed assert included
    let mut plant = KillOnDrop {
        child,
        name: "sixdof run",
    };
    let addr: SocketAddr = ([127, 0, 0, 1], 4560 + instance).into();
    let start = Instant::now();
    let stream = loop {
        match TcpStream::connect(addr) {
            Ok(s) => break s,
            Err(e) => {
                assert!(
                    plant.exited().is_none(),
                    "sixdof run exited before listening on {addr}"
                );
                assert!(
                    start.elapsed() < Duration::from_secs(20),
                    "sixdof run did not listen on {addr}: {e}"
                );
                std::thread::sleep(Duration::from_millis(20))
            }
        }
    };
    let mut px4 = FakePx4 {
        stream,
        decoder: StreamDecoder::new(),
        inbox: VecDeque::new(),
        encoder: Encoder::new(1, 1),
    };
    let mut others = Vec::new();
    let s = px4.sensor(&mut others);
    let t = s.time_usec;
    px4.send(&actuators(t, 0.0, false));
    assert_eq!(t, DT_US);
}

/// Each built-in airframe's HEARTBEAT type (MAVLink minimal.xml MAV_TYPE): the multirotors
/// by their lift rotors, the fixed wings, PX4's standard VTOL as a fixed-rotor VTOL (22,
/// as PX4 reports it), the tiltrotor as a tiltrotor (21), the check-case bodies generic.
#[test]
fn every_builtin_airframe_heartbeats_its_mav_type() {
    use mavlink::dialects::common::MavType;
    let expected = [
        ("quadx", MavType::MAV_TYPE_QUADROTOR),
        ("quadx_rangefinder", MavType::MAV_TYPE_QUADROTOR),
        ("hexax", MavType::MAV_TYPE_HEXAROTOR),
        ("plane", MavType::MAV_TYPE_FIXED_WING),
        ("aerosonde", MavType::MAV_TYPE_FIXED_WING),
        ("bizjet", MavType::MAV_TYPE_FIXED_WING),
        ("cessna172", MavType::MAV_TYPE_FIXED_WING),
        ("quadplane", MavType::MAV_TYPE_VTOL_FIXEDROTOR),
        ("tiltrotor", MavType::MAV_TYPE_VTOL_TILTROTOR),
        ("sphere", MavType::MAV_TYPE_GENERIC),
        ("brick", MavType::MAV_TYPE_GENERIC),
    ];
    let names = sixdof::airframe::builtin_names();
    for (name, t) in expected {
        assert!(names.contains(&name), "{name} is built in");
        let v = sixdof::airframe::resolve(name, std::path::Path::new(".")).unwrap();
        assert_eq!(sixdof::link::gcs::mav_type(&v), t, "{name}");
    }
    assert_eq!(
        names.len(),
        expected.len(),
        "every built-in checked: {names:?}"
    );
}
