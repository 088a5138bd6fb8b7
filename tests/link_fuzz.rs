//! Hostile input into a running plant over real loopback sockets: random byte runs and
//! malformed MAVLink frames (bad CRC, truncated, wrong and huge lengths, random message ids,
//! valid frames with NaN/inf/out-of-range controls, random payloads of known messages, v1
//! frames). The plant must not panic, must count what it dropped, and must still serve a
//! well-behaved PX4 afterwards. Deterministic: ChaCha8 with fixed seeds.
//!
//! (The decoding boundary alone, `sixdof::link::codec::parse`, is also a cargo-fuzz target:
//! `fuzz/fuzz_targets/decode.rs`.)

mod common;

use common::ports;
use mavlink::dialects::common::{
    HIL_ACTUATOR_CONTROLS_DATA, HIL_SENSOR_DATA, HilActuatorControlsFlags, MavMessage, MavModeFlag,
};
use mavlink::{Message, MessageData};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sixdof::link::codec::{self, CodecCounters, Encoder, StreamDecoder};
use sixdof::link::{self, LinkKind, RunConfig, Speed};
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::time::{Duration, Instant};

const ITEMS: usize = 100_000;
const DT_US: u64 = 4000;

fn config(instance: u16) -> RunConfig {
    RunConfig {
        instance,
        speed: Speed::Max,
        status_line: false,
        // short, so that a fuzz stream that never answers costs little
        lockstep_timeout: Duration::from_millis(20),
        ..RunConfig::default()
    }
}

/// A v2 frame with whatever header, payload and CRC_EXTRA (the CRC itself is right for
/// them).
fn frame_v2(len_field: u8, msgid: u32, payload: &[u8], extra: u8) -> Vec<u8> {
    let id = msgid.to_le_bytes();
    let mut f = vec![codec::STX_V2, len_field, 0, 0, 7, 1, 1, id[0], id[1], id[2]];
    f.extend_from_slice(payload);
    let crc = mavlink::calculate_crc(&f[1..], extra);
    f.extend_from_slice(&crc.to_le_bytes());
    f
}

fn actuators(rng: &mut ChaCha8Rng) -> MavMessage {
    let mut controls = [0.0f32; 16];
    for c in &mut controls {
        *c = match rng.random_range(0..6) {
            0 => f32::NAN,
            1 => f32::INFINITY,
            2 => f32::NEG_INFINITY,
            3 => rng.random_range(-1e30f32..1e30),
            _ => rng.random_range(-1.5f32..1.5),
        };
    }
    // The world's channel sanitiser counts the controls it reads, at a step and armed: so
    // mostly stamps that step (0 always does, a random one is newer than any sensor
    // message), one in eight older than the plant's last sensor message (stale: the controls
    // are taken, no step); armed, but for one in eight (disarmed: the channels are not read).
    let time_usec = match rng.random_range(0..8) {
        0 => rng.random_range(1..DT_US),
        1 => rng.random(),
        _ => 0,
    };
    let mut mode = MavModeFlag::from_bits_retain(rng.random());
    mode.set(
        MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED,
        rng.random_range(0..8) != 0,
    );
    MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
        time_usec,
        flags: HilActuatorControlsFlags::from_bits_retain(rng.random()),
        controls,
        mode,
    })
}

/// `n` noise bytes: SplitMix64 (Steele, Lea & Flood, OOPSLA 2014) seeded from the ChaCha
/// stream, eight bytes per step (ChaCha per byte dominates a debug-build test).
fn random_bytes(rng: &mut ChaCha8Rng, n: usize) -> Vec<u8> {
    let mut x: u64 = rng.random();
    let mut out = Vec::with_capacity(n + 8);
    while out.len() < n {
        x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = x;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        out.extend_from_slice(&(z ^ (z >> 31)).to_le_bytes());
    }
    out.truncate(n);
    out
}

/// One piece of hostile input.
fn item(rng: &mut ChaCha8Rng) -> Vec<u8> {
    let seq = rng.random();
    match rng.random_range(0..10) {
        // random bytes
        0 => {
            let n = rng.random_range(1..300);
            random_bytes(rng, n)
        }
        // a valid frame with NaN / inf / huge controls
        1 => codec::encode_v2(1, 1, seq, &actuators(rng)),
        // one flipped bit: CRC error
        2 => {
            let mut f = codec::encode_v2(1, 1, seq, &actuators(rng));
            let i = rng.random_range(1..f.len());
            f[i] ^= 1 << rng.random_range(0..8);
            f
        }
        // truncated
        3 => {
            let f = codec::encode_v2(1, 1, seq, &actuators(rng));
            let n = rng.random_range(1..f.len());
            f[..n].to_vec()
        }
        // wrong length (longer than HIL_ACTUATOR_CONTROLS can be) with a right CRC
        4 => {
            let n = rng.random_range(HIL_ACTUATOR_CONTROLS_DATA::ENCODED_LEN + 1..=255);
            let p = random_bytes(rng, n);
            frame_v2(
                n as u8,
                HIL_ACTUATOR_CONTROLS_DATA::ID,
                &p,
                HIL_ACTUATOR_CONTROLS_DATA::EXTRA_CRC,
            )
        }
        // huge length field with few bytes behind it
        5 => {
            let mut f = codec::encode_v2(1, 1, seq, &actuators(rng));
            f[1] = 255;
            f
        }
        // random message id, right CRC for "unknown" (extra 0)
        6 => {
            let n = rng.random_range(0..64);
            let p = random_bytes(rng, n);
            frame_v2(n as u8, rng.random_range(0..1 << 24), &p, 0)
        }
        // a random payload for a known message id, with its right CRC_EXTRA
        7 => {
            let id = rng.random_range(0..400);
            let n = rng.random_range(0..=255);
            let p = random_bytes(rng, n);
            frame_v2(n as u8, id, &p, MavMessage::extra_crc(id))
        }
        // a well-formed message of another kind (ignored)
        8 => {
            let id = rng.random_range(0..400);
            match MavMessage::default_message_from_id(id) {
                Some(m) => codec::encode_v2(1, 1, seq, &m),
                None => vec![codec::STX_V1, 0, 0, 0, 0, 0, 0, 0],
            }
        }
        // a MAVLink 1 frame with a random body
        _ => {
            let n = rng.random_range(0..40);
            let mut f = vec![codec::STX_V1, n as u8, seq, 1, 1, rng.random()];
            f.extend(random_bytes(rng, n));
            f.extend(random_bytes(rng, 2));
            f
        }
    }
}

/// The last message of a hostile stream: answered with a COMMAND_ACK to its sender.
fn end_marker() -> MavMessage {
    MavMessage::COMMAND_LONG(mavlink::dialects::common::COMMAND_LONG_DATA {
        command: mavlink::dialects::common::MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        param1: 115.0,
        param2: -1.0,
        ..mavlink::dialects::common::COMMAND_LONG_DATA::DEFAULT
    })
}

fn sensor_of(m: MavMessage) -> Option<HIL_SENSOR_DATA> {
    match m {
        MavMessage::HIL_SENSOR(d) => Some(d),
        _ => None,
    }
}

fn finite(d: &HIL_SENSOR_DATA) -> bool {
    [
        d.xacc,
        d.yacc,
        d.zacc,
        d.xgyro,
        d.ygyro,
        d.zgyro,
        d.xmag,
        d.ymag,
        d.zmag,
        d.abs_pressure,
        d.diff_pressure,
        d.pressure_alt,
        d.temperature,
    ]
    .iter()
    .all(|v| v.is_finite())
}

/// A well-behaved PX4 on a fresh TCP connection: sensors from 4000 us, then lockstep.
fn good_tcp_client(addr: SocketAddr) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let mut dec = StreamDecoder::new();
    let mut enc = Encoder::new(1, 1);
    let mut buf = [0u8; 4096];
    let mut inbox = std::collections::VecDeque::new();
    let mut next_sensor = |s: &mut TcpStream| loop {
        if let Some(d) = inbox.pop_front().and_then(sensor_of) {
            return d;
        }
        let n = s.read(&mut buf).expect("the plant still talks");
        assert!(n > 0, "the plant closed the connection");
        dec.push(&buf[..n], |_, m| inbox.push_back(m));
    };
    let first = next_sensor(&mut s);
    assert_eq!(first.time_usec, DT_US, "a fresh session");
    let mut last = first.time_usec;
    let mut sent = 0;
    for _ in 0..50 {
        let mut out = Vec::new();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let MavMessage::HIL_ACTUATOR_CONTROLS(mut a) = actuators(&mut rng) else {
            unreachable!()
        };
        a.controls = [0.0; 16];
        a.mode = MavModeFlag::empty();
        a.time_usec = last;
        enc.encode(&MavMessage::HIL_ACTUATOR_CONTROLS(a), &mut out);
        s.write_all(&out).unwrap();
        sent += 1;
        let d = next_sensor(&mut s);
        assert_eq!(d.time_usec, last + DT_US);
        assert!(finite(&d));
        last = d.time_usec;
    }
    assert_eq!(sent, 50);
}

#[test]
fn tcp_byte_runs_and_malformed_frames_do_not_break_the_plant() {
    let plant = link::spawn(config(ports::instance())).unwrap();
    let addr = plant.endpoints.px4_local;
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0050);
    let t0 = Instant::now();
    // four hostile connections of 25,000 items each; a thread reads what the plant sends
    // until the answer to an end marker (a COMMAND_LONG from system 77, followed by
    // padding so that a false frame start just before it completes and is rejected)
    for _ in 0..4 {
        let mut s = TcpStream::connect(addr).unwrap();
        let mut r = s.try_clone().unwrap();
        let reader = std::thread::spawn(move || {
            r.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
            let mut dec = StreamDecoder::new();
            let mut buf = [0u8; 65536];
            let mut done = false;
            while !done {
                match r.read(&mut buf) {
                    Ok(n) if n > 0 => dec.push(&buf[..n], |_, m| {
                        if let MavMessage::COMMAND_ACK(a) = m {
                            done |= a.target_system == 77;
                        }
                    }),
                    _ => break,
                }
            }
            (done, dec.counters)
        });
        let mut batch = Vec::new();
        for i in 0..ITEMS / 4 {
            batch.extend(item(&mut rng));
            if i % 64 == 63 {
                s.write_all(&batch).unwrap();
                batch.clear();
            }
        }
        batch.extend(codec::encode_v2(77, 1, 0, &end_marker()));
        batch.extend([0u8; 300]);
        s.write_all(&batch).unwrap();
        let (done, from_plant) = reader.join().unwrap();
        assert!(done, "the plant answered the end marker");
        assert!(
            from_plant.frames > 0 && from_plant.errors() == 0,
            "{from_plant:?}"
        );
        s.shutdown(std::net::Shutdown::Both).ok();
    }
    // wait until the plant has noticed the last disconnect
    let deadline = Instant::now() + Duration::from_secs(5);
    while plant.stats().disconnects < 4 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    let fuzz_time = t0.elapsed();
    let stats = plant.stats();
    eprintln!(
        "TCP fuzz: {ITEMS} items in {fuzz_time:?}: {:?} {:?} {:?}",
        stats.px4().codec,
        stats.px4().counters,
        stats.controls
    );
    let c = &stats.px4().codec;
    assert_eq!(stats.disconnects, 4);
    assert!(c.frames > 10_000, "{c:?}");
    assert!(c.crc_errors > 10_000, "{c:?}");
    assert!(c.unknown_ids > 1_000, "{c:?}");
    assert!(c.bad_lengths > 1_000, "{c:?}");
    assert!(c.bad_payloads > 100, "{c:?}");
    assert!(c.garbage_bytes > 100_000, "{c:?}");
    assert!(
        stats.controls.non_finite > 10_000,
        "{:?}",
        stats.px4().counters
    );
    assert!(
        stats.controls.out_of_range > 10_000,
        "{:?}",
        stats.px4().counters
    );
    assert!(
        stats.px4().counters.ignored_messages > 1_000,
        "{:?}",
        stats.px4().counters
    );
    assert_eq!(
        stats.px4().counters.non_finite_outputs,
        0,
        "the world never produced NaN"
    );

    // and a good client is served as if nothing had happened
    good_tcp_client(addr);
    let stats = plant.stop().expect("the plant did not panic");
    assert_eq!(stats.sessions, 5);
}

#[test]
fn udp_datagrams_of_noise_do_not_break_the_plant_or_its_ground_station() {
    let instance = ports::instance();
    let px4 = UdpSocket::bind(("127.0.0.1", 14560 + instance)).unwrap();
    let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
    let plant = link::spawn(RunConfig {
        link: LinkKind::Px4Udp,
        gcs: Some(gcs.local_addr().unwrap()),
        ..config(instance)
    })
    .unwrap();
    let to_px4_link = plant.endpoints.px4_local;
    let to_gcs_link = plant.endpoints.gcs_local.unwrap();
    let sender = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0051);
    let t0 = Instant::now();
    let received = |p: &link::PlantHandle| {
        let s = p.stats();
        s.px4().codec.datagrams + s.gcs_codec.datagrams
    };
    for i in 0..ITEMS {
        let d = item(&mut rng);
        let to = if i % 5 == 4 { to_gcs_link } else { to_px4_link };
        sender.send_to(&d, to).unwrap();
        if i % 64 == 63 {
            // let the plant keep up: a socket buffer holds only ~150 small datagrams
            let deadline = Instant::now() + Duration::from_secs(2);
            while received(&plant) + 64 < i as u64 && Instant::now() < deadline {
                std::thread::sleep(Duration::from_micros(200));
            }
        }
    }
    let mut last = plant.stats();
    loop {
        std::thread::sleep(Duration::from_millis(50));
        let now = plant.stats();
        if now.px4().codec == last.px4().codec && now.gcs_codec == last.gcs_codec {
            break;
        }
        last = now;
    }
    let fuzz_time = t0.elapsed();
    let s = plant.stats();
    eprintln!(
        "UDP fuzz: {ITEMS} datagrams in {fuzz_time:?}: px4 {:?} gcs {:?} {:?} {:?} {:?}",
        s.px4().codec,
        s.gcs_codec,
        s.px4().counters,
        s.gcs,
        s.controls
    );
    let (p, g) = (&s.px4().codec, &s.gcs_codec);
    // loopback drops nothing while the plant keeps up
    let seen = p.datagrams + g.datagrams;
    assert!(
        seen > ITEMS as u64 * 99 / 100,
        "datagrams that reached the plant: {seen}"
    );
    assert!(
        p.truncated > 5_000 && p.crc_errors > 5_000 && p.unknown_ids > 1_000,
        "{p:?}"
    );
    assert!(p.bad_lengths > 1_000 && p.bad_payloads > 100, "{p:?}");
    assert!(g.frames > 1_000 && g.errors() > 5_000, "{g:?}");
    assert!(s.controls.non_finite > 10_000);
    assert_eq!(s.px4().counters.non_finite_outputs, 0);

    // the PX4 side still works: drain, then lockstep on time_usec 0 (always steps)
    px4.set_nonblocking(true).unwrap();
    let mut buf = [0u8; 2048];
    while px4.recv_from(&mut buf).is_ok() {}
    px4.set_nonblocking(false).unwrap();
    px4.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    let mut enc = Encoder::new(1, 1);
    let mut counters = CodecCounters::default();
    let mut last_t = 0;
    for _ in 0..20 {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let MavMessage::HIL_ACTUATOR_CONTROLS(mut a) = actuators(&mut rng) else {
            unreachable!()
        };
        a.controls = [0.0; 16];
        a.time_usec = 0;
        let mut out = Vec::new();
        enc.encode(&MavMessage::HIL_ACTUATOR_CONTROLS(a), &mut out);
        px4.send_to(&out, to_px4_link).unwrap();
        let d = loop {
            let (n, _) = px4.recv_from(&mut buf).expect("sensors keep coming");
            let mut got = None;
            codec::decode_datagram(&buf[..n], &mut counters, |_, m| {
                if let Some(d) = sensor_of(m) {
                    got = Some(d)
                }
            });
            if let Some(d) = got {
                break d;
            }
        };
        assert!(d.time_usec > last_t && finite(&d));
        last_t = d.time_usec;
    }
    assert_eq!(
        counters.errors(),
        0,
        "what the plant sends is always well formed"
    );
    // and the GCS side still sends telemetry
    gcs.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    let (n, _) = gcs.recv_from(&mut buf).expect("GCS telemetry");
    let mut ok = 0;
    codec::decode_datagram(&buf[..n], &mut counters, |_, m| {
        ok += 1;
        let _ = m.message_id();
    });
    assert_eq!(ok, 1);
    plant.stop().expect("the plant did not panic");
}
