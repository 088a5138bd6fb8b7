//! Unit tests of the ArduPilot link: packets, lockstep, replies, the channel map and the
//! plant, without a network.
//!
//! May use: [`crate::airframe`], [`crate::channels`], [`crate::dynamics`],
//! [`crate::frames`], [`crate::sim`] and the rest of [`crate::link`].

use super::reply::push_number;
use super::*;
use crate::airframe::Vehicle;
use crate::channels::ChannelRole;
use crate::dynamics::eom;
use crate::frames::Vec3;
use crate::link::host::{Host, HostConfig, LinkStats, Outbox};
use crate::link::{RunConfig, RunError};
use crate::sim::{CHANNELS, World};
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4};
use std::time::Duration;

fn peer(port: u16) -> SocketAddr {
    SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, port))
}

fn bytes(p: &ServoPacket) -> Vec<u8> {
    let mut v = Vec::new();
    p.encode(&mut v);
    v
}

/// The link in its host, fed datagrams without a socket.
struct TestPlant {
    host: Host<ArduPilotLink>,
    out: Outbox,
}

impl TestPlant {
    fn new(cfg: &RunConfig) -> Result<TestPlant, RunError> {
        let (link, world) = ArduPilotLink::new(cfg)?;
        let host = Host::new(world, link, &HostConfig::of(cfg), Duration::ZERO)?;
        Ok(TestPlant {
            host,
            out: Outbox::new(),
        })
    }

    /// The reply to one datagram (addressed to its source), or None.
    fn on_datagram(&mut self, now: Duration, bytes: &[u8], peer: SocketAddr) -> Option<&[u8]> {
        self.out.clear();
        self.host.receive(now, bytes, peer, &mut self.out);
        assert!(self.out.autopilot.len() <= 1, "at most one reply");
        self.out.autopilot.iter().next().map(|(d, to)| {
            assert_eq!(to, Some(peer), "answered to the source");
            d
        })
    }

    fn world(&self) -> &World {
        self.host.world()
    }

    fn stats(&self) -> LinkStats {
        self.host.stats()
    }
}

fn plant(airframe: &str) -> TestPlant {
    let cfg = RunConfig {
        airframe: airframe.into(),
        status_line: false,
        ..RunConfig::default()
    };
    TestPlant::new(&cfg).expect("plant")
}

fn text(b: &[u8]) -> String {
    String::from_utf8(b.to_vec()).expect("ASCII")
}

/// The number after `"key":` (first occurrence), as ArduPilot's classic parser finds it.
fn number_after(reply: &str, key: &str) -> f64 {
    let pat = format!("\"{key}\":");
    let i = reply.find(&pat).expect(key) + pat.len();
    let end = reply[i..]
        .find([',', '}', ']'])
        .map_or(reply.len(), |j| i + j);
    reply[i..end].parse().expect("a number")
}

#[test]
fn a_16_output_packet_parses_little_endian() {
    // SIM_JSON.h servo_packet_16: <HHI16H>, 40 bytes
    let mut b = Vec::new();
    b.extend_from_slice(&18458u16.to_le_bytes());
    b.extend_from_slice(&1200u16.to_le_bytes());
    b.extend_from_slice(&0x0102_0304u32.to_le_bytes());
    for k in 0..16u16 {
        b.extend_from_slice(&(1000 + k).to_le_bytes());
    }
    assert_eq!(b.len(), 40);
    let p = parse_servo_packet(&b).unwrap();
    assert_eq!(p.frame_rate_hz, 1200);
    assert_eq!(p.frame_count, 0x0102_0304);
    assert_eq!(p.pwm().len(), 16);
    assert_eq!(p.pwm()[0], 1000);
    assert_eq!(p.pwm()[15], 1015);
    assert_eq!(bytes(&p), b, "encode is the inverse");
}

#[test]
fn a_32_output_packet_parses_with_magic_29569() {
    let pwm: Vec<u16> = (0..32).map(|k| 1100 + k).collect();
    let p = ServoPacket::new(400, 7, &pwm);
    let b = bytes(&p);
    assert_eq!(b.len(), 72);
    assert_eq!(u16::from_le_bytes([b[0], b[1]]), 29569);
    let q = parse_servo_packet(&b).unwrap();
    assert_eq!(q.pwm(), &pwm[..]);
    assert_eq!(q.frame_count, 7);
}

#[test]
fn wrong_magics_lengths_and_rates_are_errors_not_panics() {
    let good = bytes(&ServoPacket::new(1200, 1, &[1500; 16]));
    assert_eq!(parse_servo_packet(&[]), Err(PacketError::Short { len: 0 }));
    assert_eq!(
        parse_servo_packet(&[0x1a]),
        Err(PacketError::Short { len: 1 })
    );
    let mut m = good.clone();
    m[0] ^= 1;
    assert!(matches!(
        parse_servo_packet(&m),
        Err(PacketError::WrongMagic { .. })
    ));
    // every truncation and one extra byte
    for n in 2..good.len() {
        assert_eq!(
            parse_servo_packet(&good[..n]),
            Err(PacketError::WrongLength {
                magic: MAGIC_16,
                len: n
            })
        );
    }
    let mut long = good.clone();
    long.push(0);
    assert!(matches!(
        parse_servo_packet(&long),
        Err(PacketError::WrongLength { len: 41, .. })
    ));
    // a 16-output body behind the 32-output magic
    let mut m32 = good.clone();
    m32[..2].copy_from_slice(&MAGIC_32.to_le_bytes());
    assert!(matches!(
        parse_servo_packet(&m32),
        Err(PacketError::WrongLength { len: 40, .. })
    ));
    let zero = bytes(&ServoPacket::new(0, 1, &[1500; 16]));
    assert_eq!(parse_servo_packet(&zero), Err(PacketError::ZeroFrameRate));
}

#[test]
fn frame_counts_classify_as_first_next_repeat_and_restart() {
    // robot.py's rules: < last restarts, == last is a duplicate, > last + 1 missed frames
    let mut t = FrameTracker::default();
    assert_eq!(t.classify(5), FrameKind::First);
    assert_eq!(t.classify(6), FrameKind::Next { missed: 0 });
    assert_eq!(t.classify(6), FrameKind::Repeat);
    assert_eq!(t.classify(9), FrameKind::Next { missed: 2 });
    assert_eq!(t.classify(0), FrameKind::Restart);
    assert_eq!(t.classify(1), FrameKind::Next { missed: 0 });
    assert_eq!(
        t.classify(u32::MAX),
        FrameKind::Next {
            missed: u32::MAX - 2
        }
    );
    assert_eq!(t.last(), Some(u32::MAX));
}

#[test]
fn the_reply_bytes_are_exactly_the_documented_format() {
    // the example frame of ArduPilot's libraries/SITL/examples/JSON/readme.md, with the
    // required fields only
    let v = ReplyValues {
        timestamp_s: 1.234,
        gyro_b_radps: [0.0; 3],
        accel_b_mps2: [0.0, 0.0, -9.81],
        position_ned_m: [0.0; 3],
        velocity_ned_mps: [0.0; 3],
        quaternion_wxyz: [1.0, 0.0, 0.0, 0.0],
        airspeed_mps: None,
        rangefinder_m: None,
    };
    let mut out = Vec::new();
    assert_eq!(write_reply(&v, &mut out), 0);
    assert_eq!(
        text(&out),
        "\n{\"timestamp\":1.234,\"imu\":{\"gyro\":[0,0,0],\"accel_body\":[0,0,-9.81]},\"position\":[0,0,0],\"velocity\":[0,0,0],\"quaternion\":[1,0,0,0]}\n"
    );
    // with an airspeed, negative, tiny and huge numbers
    let v = ReplyValues {
        timestamp_s: 0.0008333333333333334,
        gyro_b_radps: [-0.5, 1.5e-7, 0.0],
        accel_b_mps2: [2.0e16, -0.0, 123.456],
        airspeed_mps: Some(17.25),
        rangefinder_m: None,
        ..v
    };
    write_reply(&v, &mut out);
    assert_eq!(
        text(&out),
        "\n{\"timestamp\":0.0008333333333333334,\"imu\":{\"gyro\":[-0.5,1.5e-7,0],\"accel_body\":[2e16,-0,123.456]},\"position\":[0,0,0],\"velocity\":[0,0,0],\"quaternion\":[1,0,0,0],\"airspeed\":17.25}\n"
    );
}

#[test]
fn non_finite_values_are_sent_as_zero_or_identity_and_counted() {
    let v = ReplyValues {
        timestamp_s: f64::NAN,
        gyro_b_radps: [f64::INFINITY, 0.0, 0.0],
        accel_b_mps2: [0.0; 3],
        position_ned_m: [0.0; 3],
        velocity_ned_mps: [0.0, f64::NEG_INFINITY, 0.0],
        quaternion_wxyz: [f64::NAN, 0.0, 0.0, 0.0],
        airspeed_mps: Some(f64::NAN),
        rangefinder_m: None,
    };
    let mut out = Vec::new();
    assert_eq!(write_reply(&v, &mut out), 5);
    let s = text(&out);
    assert!(!s.contains("NaN") && !s.contains("inf"), "{s}");
    assert!(s.contains("\"quaternion\":[1,0,0,0]"), "{s}");
    assert!(s.starts_with("\n{\"timestamp\":0,"), "{s}");
}

#[test]
fn numbers_stay_within_the_field_parsers_40_characters() {
    // AP_JSON_FieldParser keeps a number in char[40]
    let mut out = Vec::new();
    let mut r = 0;
    for v in [
        -1.2345678901234567e-300,
        -9.876543210987654e15,
        -0.000012345678901234567,
        f64::MIN,
        f64::MIN_POSITIVE,
        -5e-324,
    ] {
        out.clear();
        push_number(&mut out, v, &mut r);
        assert!(out.len() <= 24, "{}", text(&out));
        let back: f64 = text(&out).parse().unwrap();
        assert_eq!(back, v, "round trip");
    }
}

/// The reference the reply's numbers are spelt by: Rust's `{}` inside 1e-5..1e16 (and for
/// zero), `{:e}` outside.
fn std_spelling(v: f64) -> String {
    let m = v.abs();
    if v == 0.0 || (1e-5..1e16).contains(&m) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

#[test]
fn numbers_are_spelt_as_the_standard_formatter_spells_them() {
    // byte for byte: the edges of the positional range, powers of ten, halfway-looking
    // values, the extremes, and a million random bit patterns and a million random values
    // of a flight's magnitudes (a fixed seed: the same draws every run)
    let mut values = vec![
        0.0,
        -0.0,
        1.0,
        -1.0,
        0.1,
        0.2,
        0.3,
        1e-5,
        9.999999999999999e-6,
        1e16,
        9999999999999998.0,
        1e15,
        123456789012345680.0,
        5e-324,
        f64::MIN_POSITIVE,
        f64::MAX,
        f64::MIN,
        f64::EPSILON,
        1.0 / 3.0,
        2.0 / 3.0,
        100.0,
        1e22,
        1e23,
        9.81,
        -9.80665,
        0.5,
        1.5,
        2.5,
        1e-7,
        1.5e20,
        4.35,
        0.3000000000000001,
    ];
    // exact ties between two shortest candidates, in the binades where they occur
    for k in 0..2000u64 {
        for frac in [0.25, 0.75, 0.125, 0.375, 0.0625, 0.03125] {
            for base in [1u64 << 44, 1u64 << 47, 1u64 << 49, 1u64 << 50, 1u64 << 52] {
                values.push((base + k * 7919) as f64 + frac);
            }
        }
    }
    for e in -320..=308 {
        values.push(10f64.powi(e));
        values.push(-1.7 * 10f64.powi(e));
    }
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for _ in 0..1_000_000 {
        let v = f64::from_bits(next());
        if v.is_finite() {
            values.push(v);
        }
        let u = (next() >> 11) as f64 / (1u64 << 53) as f64;
        values.push((u - 0.5) * 2000.0);
    }
    let mut out = Vec::new();
    let mut r = 0;
    for v in values {
        out.clear();
        push_number(&mut out, v, &mut r);
        assert_eq!(text(&out), std_spelling(v), "{v:?}");
    }
    assert_eq!(r, 0);
}

fn quadx_map() -> (ServoMap, World) {
    let w = super::super::world_at_rate(&RunConfig::default(), 1200.0).unwrap();
    (
        ServoMap::new(w.vehicle().ardupilot.as_ref().expect("quadx map")),
        w,
    )
}

#[test]
fn pwm_maps_to_motor_and_surface_commands_with_pwm_0_as_no_output() {
    let (map, _) = quadx_map();
    let mut ch = [0.0; CHANNELS];
    // ArduCopter booting: all 0 -> disarmed, zero
    let c = map.commands(&[0; 16], &mut ch);
    assert!(!c.armed);
    assert!(ch.iter().all(|v| *v == 0.0));
    // disarmed ArduCopter holds MOT_PWM_MIN = 1000: still disarmed
    let c = map.commands(&[1000; 16], &mut ch);
    assert!(!c.armed);
    assert!(ch.iter().all(|v| *v == 0.0));
    // spin-armed 1100, and exact quarters; SERVO5.. are not mapped on quadx
    let c = map.commands(&[1100, 1250, 1500, 2000, 1900, 0, 0, 0], &mut ch);
    assert!(c.armed);
    assert_eq!(&ch[..5], &[0.1, 0.25, 0.5, 1.0, 0.0]);
    assert_eq!(c.out_of_range, 0);
    // out of range: clamped and counted
    let c = map.commands(&[900, 2100, 1000, 1000], &mut ch);
    assert_eq!(c.out_of_range, 2);
    assert_eq!(&ch[..2], &[0.0, 1.0]);
    // a short slice: mapped outputs beyond it are counted
    let c = map.commands(&[1500, 1500], &mut ch);
    assert_eq!(c.beyond_packet, 2);
}

#[test]
fn plane_servo_channels_carry_arduplanes_signs() {
    let w = super::super::world_at_rate(
        &RunConfig {
            airframe: "plane".into(),
            ..RunConfig::default()
        },
        400.0,
    )
    .unwrap();
    let map = ServoMap::new(w.vehicle().ardupilot.as_ref().expect("plane map"));
    let mut ch = [0.0; CHANNELS];
    // SERVO1 aileron 1600 (+0.2), SERVO2 elevator 1400 (-0.2), SERVO3 throttle 1750,
    // SERVO4 rudder 2000
    let c = map.commands(&[1600, 1400, 1750, 2000], &mut ch);
    assert!(c.armed);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert!(close(ch[5], -0.2), "left aileron reversed: {}", ch[5]);
    assert!(close(ch[6], 0.2), "right aileron");
    assert!(close(ch[7], -0.2), "elevator");
    assert!(close(ch[4], 0.75), "throttle");
    assert!(close(ch[2], 1.0), "rudder");
    assert_eq!((ch[3], ch[8]), (0.0, 0.0), "flaps not mapped");
}

/// Body angular acceleration with the effectors settled at `pwm` (no lag), minus the
/// same at `base`: the moment of the change alone.
fn delta_omega_dot(
    w: &World,
    x: &crate::dynamics::RigidBodyState,
    base: &[u16],
    pwm: &[u16],
) -> Vec3 {
    let map = ServoMap::new(w.vehicle().ardupilot.as_ref().unwrap());
    let mut ch = [0.0; CHANNELS];
    let armed = map.commands(base, &mut ch).armed;
    let d0 = eom::omega_dot(&w.steady_derivative(x, &ch, armed));
    let armed = map.commands(pwm, &mut ch).armed;
    let d1 = eom::omega_dot(&w.steady_derivative(x, &ch, armed));
    d1 - d0
}

#[test]
fn arducopter_motor_1_front_right_ccw_rolls_left_pitches_up_yaws_right() {
    // AP_MotorsMatrix.cpp, MOTOR_FRAME_TYPE_X: MOT_1 45 deg (front right) CCW, MOT_2
    // -135 deg (rear left) CCW, MOT_3 -45 deg (front left) CW, MOT_4 135 deg (rear
    // right) CW. Raising one motor above the others: roll away from its side, pitch
    // away from its end, yaw towards the reaction of its spin (a CCW rotor yaws the
    // airframe clockwise seen from above: right).
    let (_, w) = quadx_map();
    let x = *w.state();
    let base = [1600u16; 4];
    // (motor, sign of p_dot, q_dot, r_dot)
    let expect = [
        ([1700, 1600, 1600, 1600], -1.0, 1.0, 1.0),
        ([1600, 1700, 1600, 1600], 1.0, -1.0, 1.0),
        ([1600, 1600, 1700, 1600], 1.0, 1.0, -1.0),
        ([1600, 1600, 1600, 1700], -1.0, -1.0, -1.0),
    ];
    for (k, (pwm, sp, sq, sr)) in expect.iter().enumerate() {
        let d = delta_omega_dot(&w, &x, &base, pwm);
        // each effect is > 0.5 rad/s^2 for 0.1 of command (dT/du ~ 9 N per motor on
        // 0.2 m arms, I ~ 0.03 kg m^2); the yaw ~ 0.06 m x 0.9 N / 0.058 ~ 1 rad/s^2
        assert!(d.x * sp > 0.5, "SERVO{} roll {d:?}", k + 1);
        assert!(d.y * sq > 0.5, "SERVO{} pitch {d:?}", k + 1);
        assert!(d.z * sr > 0.1, "SERVO{} yaw {d:?}", k + 1);
    }
}

#[test]
fn arduplane_servos_above_1500_roll_right_pitch_up_and_yaw_right() {
    // SIM_Plane.cpp: aileron = servo 1, elevator = 2, rudder = 4, each (pwm - 1500) / 500,
    // with SIM_Plane.h c_l_deltaa +0.25, c_m_deltae +1.0, c_n_deltar +0.1: positive rolls
    // right, pitches up and yaws right. Flown at 17 m/s (the plane's cruise).
    let cfg = RunConfig {
        airframe: "plane".into(),
        ..RunConfig::default()
    };
    let w = super::super::world_at_rate(&cfg, 400.0).unwrap();
    let mut x = *w.state();
    x.velocity_b = Vec3::new(17.0, 0.0, 1.0);
    x.position_e.z -= 100.0;
    let base = [1500u16, 1500, 1600, 1500];
    let d = delta_omega_dot(&w, &x, &base, &[1600, 1500, 1600, 1500]);
    // 0.2 x 25 deg of aileron at qbar 170 Pa: Cl 0.014 -> ~ 9 rad/s^2
    assert!(d.x > 1.0, "SERVO1 rolls right: {d:?}");
    let d = delta_omega_dot(&w, &x, &base, &[1500, 1600, 1600, 1500]);
    assert!(d.y > 1.0, "SERVO2 pitches up: {d:?}");
    let d = delta_omega_dot(&w, &x, &base, &[1500, 1500, 1600, 1600]);
    assert!(d.z > 0.5, "SERVO4 yaws right: {d:?}");
}

fn check_map(map: &str) -> Result<ServoMap, String> {
    let text = format!(
        "name = \"t\"\nsource = \"test\"\n[mass]\nmass_kg = 1.0\nixx_kgm2 = 0.1\niyy_kgm2 = 0.1\nizz_kgm2 = 0.1\n\n[[propulsors]]\nkind = \"rotor\"\nname = \"m\"\nchannel = 0\nposition_m = [0.0, 0.0, 0.0]\naxis = [0.0, 0.0, -1.0]\nspin = \"ccw\"\nthrust_coefficient_n_per_rad2ps2 = 1e-6\nmoment_coefficient_m = 0.01\nmax_speed_radps = 1000.0\ntime_constant_up_s = 0.01\ntime_constant_down_s = 0.01\n\n[[surfaces]]\nname = \"e\"\nchannel = 3\nmax_deflection_deg = 20.0\nmix = {{ elevator = 1.0 }}\n\n[ardupilot]\nservo_channels = {map}\n"
    );
    match Vehicle::from_toml("t.toml", &text) {
        Ok(v) => Ok(ServoMap::new(&v.ardupilot.expect("a map"))),
        Err(e) => Err(format!("{}: {}", e.key, e.message)),
    }
}

#[test]
fn channel_maps_are_validated_with_the_key_that_is_wrong() {
    let ok = check_map("[{ servo = 3, channel = 0 }, { servo = 1, channel = 3, reversed = true }]")
        .unwrap();
    assert_eq!(ok.routes()[0].servo_index, 2);
    assert_eq!(ok.routes()[0].role, ChannelRole::Motor);
    assert_eq!(ok.routes()[1].sign, -1.0);
    assert_eq!(ok.max_servo(), 3);
    let err = |m: &str| check_map(m).unwrap_err();
    assert!(err("[]").starts_with("ardupilot.servo_channels: is empty"));
    assert!(err("[{ servo = 0, channel = 0 }]").starts_with("ardupilot.servo_channels[0].servo:"));
    assert!(err("[{ servo = 33, channel = 0 }]").starts_with("ardupilot.servo_channels[0].servo:"));
    assert!(
        err("[{ servo = 1, channel = 16 }]").starts_with("ardupilot.servo_channels[0].channel:")
    );
    let unused = err("[{ servo = 1, channel = 5 }]");
    assert!(
        unused.contains("drives no propulsor or surface"),
        "{unused}"
    );
    let rev = err("[{ servo = 1, channel = 0, reversed = true }]");
    assert!(
        rev.starts_with("ardupilot.servo_channels[0].reversed:"),
        "{rev}"
    );
    let dup = err("[{ servo = 1, channel = 0 }, { servo = 2, channel = 0 }]");
    assert!(
        dup.starts_with("ardupilot.servo_channels[1].channel:") && dup.contains("SERVO1"),
        "{dup}"
    );
    let unknown = err("[{ servo = 1, channel = 0, gain = 2.0 }]");
    assert!(unknown.contains("gain"), "{unknown}");
}

#[test]
fn the_first_frame_steps_once_and_the_reply_is_framed_by_newlines() {
    let mut p = plant("quadx");
    let r = text(
        p.on_datagram(
            Duration::ZERO,
            &bytes(&ServoPacket::new(1200, 0, &[0; 16])),
            peer(50000),
        )
        .expect("a reply"),
    );
    assert!(
        r.starts_with("\n{\"timestamp\":") && r.ends_with("}\n"),
        "{r:?}"
    );
    assert_eq!(r.matches('\n').count(), 2, "one line");
    assert!(!r.contains(": ") && !r.contains(' '), "no spaces: {r}");
    assert!(!r.contains("airspeed"), "quadx has no pitot");
    assert_eq!(number_after(&r, "timestamp"), 1.0 / 1200.0);
    assert_eq!(p.world().steps(), 1);
    assert_eq!(p.stats().sessions, 1);
    assert_eq!(
        p.stats().ardupilot().counters.rebuilds,
        0,
        "built at 1200 Hz already"
    );
}

#[test]
fn the_world_runs_at_the_first_frames_rate_and_time_grows_by_exactly_one_step() {
    let mut p = plant("quadx");
    let dt = 1.0 / 400.0;
    for k in 0..100u32 {
        let r = text(
            p.on_datagram(
                Duration::ZERO,
                &bytes(&ServoPacket::new(400, k, &[1000; 16])),
                peer(50000),
            )
            .unwrap(),
        );
        // steps * dt with dt = 1/400, exactly the f64 the world computes
        assert_eq!(number_after(&r, "timestamp"), (k + 1) as f64 * dt);
    }
    assert_eq!(p.world().dt_s(), dt);
    assert_eq!(p.stats().ardupilot().counters.rebuilds, 1);
    // a rate 3 Hz off within the session is stepped at 400 Hz and counted; 2 Hz is not
    let r = text(
        p.on_datagram(
            Duration::ZERO,
            &bytes(&ServoPacket::new(398, 100, &[1000; 16])),
            peer(50000),
        )
        .unwrap(),
    );
    assert_eq!(number_after(&r, "timestamp"), 101.0 * dt);
    assert_eq!(p.stats().ardupilot().counters.rate_mismatches, 0);
    p.on_datagram(
        Duration::ZERO,
        &bytes(&ServoPacket::new(403, 101, &[1000; 16])),
        peer(50000),
    );
    assert_eq!(p.stats().ardupilot().counters.rate_mismatches, 1);
    assert_eq!(p.world().steps(), 102);
}

#[test]
fn a_repeat_is_answered_with_the_same_bytes_and_a_restart_goes_home() {
    let mut p = plant("quadx");
    let mut last = Vec::new();
    for k in 0..600u32 {
        // full throttle after a moment: the quad leaves the ground
        let u = if k < 10 { 1000 } else { 2000 };
        last = p
            .on_datagram(
                Duration::ZERO,
                &bytes(&ServoPacket::new(1200, k, &[u, u, u, u])),
                peer(50000),
            )
            .unwrap()
            .to_vec();
    }
    let steps = p.world().steps();
    let again = p
        .on_datagram(
            Duration::ZERO,
            &bytes(&ServoPacket::new(1200, 599, &[2000; 4])),
            peer(50000),
        )
        .unwrap()
        .to_vec();
    assert_eq!(again, last, "byte for byte");
    assert_eq!(p.world().steps(), steps, "no step");
    assert_eq!(p.stats().ardupilot().counters.repeats, 1);
    let z = p.world().aux().ned_from_home_m.z;
    assert!(z < -0.3, "airborne: {z}");
    // ArduPilot restarts: frame 0 again
    let r = text(
        p.on_datagram(
            Duration::ZERO,
            &bytes(&ServoPacket::new(1200, 0, &[0; 16])),
            peer(50001),
        )
        .unwrap(),
    );
    assert_eq!(number_after(&r, "timestamp"), 1.0 / 1200.0, "time restarts");
    let z = p.world().aux().ned_from_home_m.z;
    assert!(z.abs() < 0.1, "back on the ground at home: {z}");
    let s = p.stats();
    assert_eq!(
        (
            s.sessions,
            s.ardupilot().counters.restarts,
            s.ardupilot().counters.peer_changes
        ),
        (2, 1, 1)
    );
}

#[test]
fn bad_datagrams_are_ignored_counted_and_change_nothing() {
    let mut p = plant("quadx");
    let good = bytes(&ServoPacket::new(1200, 0, &[1000; 16]));
    let mut wrong = good.clone();
    wrong[1] = 0;
    let mut zero_rate = good.clone();
    zero_rate[2] = 0;
    zero_rate[3] = 0;
    for d in [
        &[][..],
        &good[..39],
        &wrong[..],
        &zero_rate[..],
        &[0xff; 200][..],
    ] {
        assert!(p.on_datagram(Duration::ZERO, d, peer(50000)).is_none());
    }
    let s = p.stats();
    let c = s.ardupilot().counters;
    assert_eq!((c.malformed, c.wrong_magic), (3, 2));
    assert_eq!((s.sessions, p.world().steps()), (0, 0));
    assert!(p.on_datagram(Duration::ZERO, &good, peer(50000)).is_some());
}

#[test]
fn the_plane_reply_carries_the_pitot_airspeed() {
    let mut p = plant("plane");
    let r = text(
        p.on_datagram(
            Duration::ZERO,
            &bytes(&ServoPacket::new(400, 0, &[1500, 1500, 1000, 1500])),
            peer(50000),
        )
        .unwrap(),
    );
    assert!(r.ends_with("}\n"), "{r}");
    // at rest on the gear (the plane sits 8 deg nose up on its tailwheel: the specific
    // force is g (sin 8 deg, 0, -cos 8 deg)); the pitot reads the settling of the gear
    // springs only, nanometres per second
    let v = number_after(&r, "airspeed");
    assert!((0.0..1e-6).contains(&v), "airspeed {v}");
}

/// SIM_ARSPD_FAIL on the JSON link: the plane held at 17 m/s, its pitot blocked at 0.05 s,
/// an 8 m/s headwind from 0.1 s: the reply's `airspeed` stays at its value before the
/// blockage, bit for bit, while the true airspeed becomes 25 m/s.
#[test]
fn a_blocked_pitot_freezes_the_json_airspeed() {
    let dir = std::env::temp_dir().join(format!("sixdof-ap-pitot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let world = dir.join("w.toml");
    std::fs::write(
        &world,
        "[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 1000.0\nhome_alt_m = 488.0\n\
         on_ground = false\nairspeed_mps = 17.0\n\
         [[param_changes]]\nt_s = 0.05\nSIM_ARSPD_FAIL = 1\n\
         [[param_changes]]\nt_s = 0.1\nSIM_WIND_SPD = 8.0\n",
    )
    .unwrap();
    let cfg = RunConfig {
        airframe: "plane".into(),
        world: Some(world),
        status_line: false,
        ..RunConfig::default()
    };
    let mut p = TestPlant::new(&cfg).expect("plant");
    std::fs::remove_dir_all(&dir).ok();
    let mut airspeeds = Vec::new();
    for k in 0..200u32 {
        // PWM 0: no output, so the outputs stay disarmed and the start held
        let packet = ServoPacket::new(400, k, &[0; 4]);
        let r = text(
            p.on_datagram(Duration::ZERO, &bytes(&packet), peer(50000))
                .unwrap(),
        );
        airspeeds.push(number_after(&r, "airspeed"));
    }
    assert!(
        airspeeds.iter().all(|&v| v == airspeeds[0]),
        "held, then frozen"
    );
    assert!((p.world().aux().aero.tas_mps - 25.0).abs() < 1e-6);
}

#[test]
fn an_airframe_without_a_map_cannot_run_the_ardupilot_link() {
    let cfg = RunConfig {
        airframe: "cessna172".into(),
        ..RunConfig::default()
    };
    match TestPlant::new(&cfg) {
        Err(RunError::Config(e)) => assert!(e.message.contains("[ardupilot]"), "{e}"),
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("sphere has no map"),
    }
}
