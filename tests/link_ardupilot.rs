//! The ArduPilot JSON link over real loopback UDP: this test plays ArduPilot's SITL JSON
//! back end (`libraries/SITL/SIM_JSON.cpp`: binary servo packets out from an ephemeral port,
//! one JSON line back, the classic parser that turns `\n` into NUL and `strstr`s its keys)
//! against a plant started in-process with `sixdof::link::spawn`, plus runs of the
//! `sixdof run` binary.
//!
//! Every test takes its own `--instance` from `common::ports`, hence its own port 9002 + 10 N
//! (free when handed out), so they run in parallel beside an ArduPilot SITL on 9002.

mod common;

use common::ports;
use sixdof::link::ardupilot::{MAGIC_16, MAGIC_32, ServoPacket};
use sixdof::link::{self, LinkKind, LinkStats, PlantHandle, RunConfig};
use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

/// WGS-84 normal gravity, m/s^2: Somigliana's formula with the second-order free-air
/// correction (NIMA TR8350.2 eq. 4-1 and 4-3), written out here as the reference.
fn normal_gravity(lat_deg: f64, h_m: f64) -> f64 {
    let (a, f, m) = (6_378_137.0, 1.0 / 298.257_223_563, 0.003_449_786_506_84);
    let (gamma_e, k, e2) = (9.780_325_335_9, 0.001_931_852_652_41, 0.006_694_379_990_14);
    let s2 = lat_deg.to_radians().sin().powi(2);
    let g0 = gamma_e * (1.0 + k * s2) / (1.0 - e2 * s2).sqrt();
    g0 * (1.0 - 2.0 / a * (1.0 + f + m - 2.0 * f * s2) * h_m + 3.0 * h_m * h_m / (a * a))
}

/// About 9.80686 m/s^2 at the default home, 47.397742 N, 488 m.
fn g_home() -> f64 {
    normal_gravity(47.397742, 488.0)
}

fn config(instance: u16, airframe: &str) -> RunConfig {
    RunConfig {
        airframe: airframe.into(),
        instance,
        link: LinkKind::ArduPilotJson,
        status_line: false,
        ..RunConfig::default()
    }
}

fn start(cfg: RunConfig) -> PlantHandle {
    link::spawn(cfg).expect("the plant starts")
}

/// ArduPilot's classic JSON reader (SIM_JSON.cpp `recv_fdm` + `parse_sensors`, the version
/// every release up to 4.6 ships): the datagram is appended to a buffer with every `\n`
/// turned into NUL; the text between the last two NULs is parsed (nothing if the buffer holds
/// fewer than two, or the last is at its start); the buffer keeps what follows the first of
/// them. Keys are found with `strstr` (section first, then the key after it), the value
/// starts `strlen(key) + 2` bytes on (past `key":`), scalars are read with `atof` and
/// vectors with `sscanf("[%f, %f, %f]")`.
#[derive(Default)]
struct ClassicParser {
    buffer: Vec<u8>,
}

/// What ArduPilot took from one reply.
#[derive(Clone, Debug, Default, PartialEq)]
struct Fdm {
    timestamp: f64,
    gyro: [f64; 3],
    accel_body: [f64; 3],
    position: [f64; 3],
    velocity: [f64; 3],
    quaternion: [f64; 4],
    airspeed: Option<f64>,
}

/// `strtod` on the longest numeric prefix after leading whitespace (as `atof`).
fn strtod(s: &[u8]) -> Option<(f64, usize)> {
    let ws = s.iter().take_while(|c| c.is_ascii_whitespace()).count();
    let n = s[ws..]
        .iter()
        .take_while(|c| c.is_ascii_digit() || matches!(c, b'-' | b'+' | b'.' | b'e' | b'E'))
        .count();
    let text = std::str::from_utf8(&s[ws..ws + n]).ok()?;
    text.parse().ok().map(|v| (v, ws + n))
}

/// `sscanf(p, "[%f, %f, ...]")` with `N` conversions: `[` must be the first byte; each `%f`
/// skips whitespace; each `, ` is a literal comma then optional whitespace.
fn scan_vector<const N: usize>(p: &[u8]) -> Option<[f64; N]> {
    if p.first() != Some(&b'[') {
        return None;
    }
    let mut i = 1;
    let mut out = [0.0; N];
    for (k, slot) in out.iter_mut().enumerate() {
        if k > 0 {
            if p.get(i) != Some(&b',') {
                return None;
            }
            i += 1;
        }
        let (v, used) = strtod(&p[i..])?;
        *slot = v;
        i += used;
    }
    Some(out)
}

/// `strstr`: an empty needle is found at the start.
fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    if needle.is_empty() {
        return Some(0);
    }
    hay.windows(needle.len()).position(|w| w == needle)
}

/// `parse_sensors`' lookup of `section` then `key`: the bytes after `key":`.
fn classic_value<'a>(json: &'a [u8], section: &str, key: &str) -> Option<&'a [u8]> {
    let s = find(json, section.as_bytes())?;
    let p = (s + section.len() + 1).min(json.len());
    let k = find(&json[p..], key.as_bytes())?;
    json.get(p + k + key.len() + 2..)
}

impl ClassicParser {
    /// Feed one datagram; the fields parsed from it, or None when ArduPilot would have
    /// dropped it (no complete line, or a required field missing: its time then stands still).
    fn feed(&mut self, datagram: &[u8]) -> Option<Fdm> {
        self.buffer
            .extend(datagram.iter().map(|&c| if c == b'\n' { 0 } else { c }));
        let p2 = self.buffer.iter().rposition(|&c| c == 0)?;
        if p2 == 0 {
            return None;
        }
        let p1 = self.buffer[..p2].iter().rposition(|&c| c == 0)?;
        let json = self.buffer[p1 + 1..p2].to_vec();
        self.buffer.drain(..p2);
        let vec3 = |section: &str, key: &str| scan_vector::<3>(classic_value(&json, section, key)?);
        Some(Fdm {
            timestamp: strtod(classic_value(&json, "", "timestamp")?)?.0,
            gyro: vec3("imu", "gyro")?,
            accel_body: vec3("imu", "accel_body")?,
            position: vec3("", "position")?,
            velocity: vec3("", "velocity")?,
            quaternion: scan_vector::<4>(classic_value(&json, "", "quaternion")?)?,
            airspeed: classic_value(&json, "", "airspeed").and_then(|v| strtod(v).map(|x| x.0)),
        })
    }
}

/// ArduPilot's side: servo packets from an ephemeral port to 9002 + 10 N, replies read back
/// through the classic parser.
struct FakeArduPilot {
    socket: UdpSocket,
    plant: SocketAddr,
    rate_hz: u16,
    frame_count: u32,
    parser: ClassicParser,
}

impl FakeArduPilot {
    fn new(instance: u16, rate_hz: u16) -> FakeArduPilot {
        let socket = UdpSocket::bind("127.0.0.1:0").expect("an ephemeral port");
        socket
            .set_read_timeout(Some(Duration::from_secs(5)))
            .unwrap();
        FakeArduPilot {
            socket,
            plant: ([127, 0, 0, 1], 9002 + 10 * instance).into(),
            rate_hz,
            frame_count: 0,
            parser: ClassicParser::default(),
        }
    }

    fn send_raw(&self, bytes: &[u8]) {
        self.socket.send_to(bytes, self.plant).expect("send");
    }

    fn send(&self, frame_count: u32, pwm: &[u16]) {
        let mut b = Vec::new();
        ServoPacket::new(self.rate_hz, frame_count, pwm).encode(&mut b);
        self.send_raw(&b);
    }

    /// The next datagram from the plant, None after `timeout`.
    fn recv(&self, timeout: Duration) -> Option<Vec<u8>> {
        self.socket.set_read_timeout(Some(timeout)).unwrap();
        let mut buf = [0u8; 4096];
        match self.socket.recv_from(&mut buf) {
            Ok((n, from)) => {
                assert_eq!(from, self.plant, "replies come from the plant's port");
                Some(buf[..n].to_vec())
            }
            Err(_) => None,
        }
    }

    /// One lockstep frame: send the next frame count, wait for the reply (raw bytes and what
    /// the classic parser took from it).
    fn frame(&mut self, pwm: &[u16]) -> (Vec<u8>, Fdm) {
        self.send(self.frame_count, pwm);
        self.frame_count += 1;
        let raw = self
            .recv(Duration::from_secs(5))
            .expect("a reply within 5 s");
        let fdm = self
            .parser
            .feed(&raw)
            .unwrap_or_else(|| panic!("ArduPilot would drop this reply: {:?}", text(&raw)));
        (raw, fdm)
    }
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// The reply with every number replaced by `#`: its framing, byte for byte.
fn shape(reply: &[u8]) -> String {
    let mut out = String::new();
    let mut in_number = false;
    for &c in reply {
        let numeric = c.is_ascii_digit() || matches!(c, b'-' | b'+' | b'.' | b'e' | b'E');
        // `e` only inside a number (keys are letters too)
        if numeric && (in_number || !matches!(c, b'e' | b'E')) {
            if !in_number {
                out.push('#');
                in_number = true;
            }
        } else {
            in_number = false;
            out.push(c as char);
        }
    }
    out
}

const QUAD_SHAPE: &str = "\n{\"timestamp\":#,\"imu\":{\"gyro\":[#,#,#],\"accel_body\":[#,#,#]},\"position\":[#,#,#],\"velocity\":[#,#,#],\"quaternion\":[#,#,#,#]}\n";

fn euler(q: [f64; 4]) -> (f64, f64) {
    let [w, x, y, z] = q;
    let phi = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let theta = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    (phi, theta)
}

/// ArduCopter's quad-X mixer (AP_MotorsMatrix.cpp, MOTOR_FRAME_TYPE_X, factors normalised
/// to 0.5): MOT_1 45 deg CCW, MOT_2 -135 deg CCW, MOT_3 -45 deg CW, MOT_4 135 deg CW;
/// roll factor cos(angle + 90), pitch factor cos(angle), yaw +1 for CCW. Returns PWM for
/// SERVO1..4 (MOT_PWM_MIN 1000, MOT_PWM_MAX 2000).
fn arducopter_mix(throttle: f64, roll: f64, pitch: f64, yaw: f64) -> [u16; 4] {
    const ROLL: [f64; 4] = [-0.5, 0.5, 0.5, -0.5];
    const PITCH: [f64; 4] = [0.5, -0.5, 0.5, -0.5];
    const YAW: [f64; 4] = [0.5, 0.5, -0.5, -0.5];
    let mut pwm = [0u16; 4];
    for i in 0..4 {
        let u = (throttle + roll * ROLL[i] + pitch * PITCH[i] + yaw * YAW[i]).clamp(0.0, 1.0);
        pwm[i] = (1000.0 + 1000.0 * u).round() as u16;
    }
    pwm
}

/// A PD attitude loop on the reply's quaternion and gyro (the job ArduCopter's rate loop
/// does), through ArduCopter's mixer: open loop, equal motors, the quad would tip over in
/// seconds (quadx's CG is 0.48 mm ahead of the rotors' centre). Gains: 0.5 of mixer output
/// per motor is ~4.7 N at hover on 0.2 m arms, I ~ 0.03 kg m^2: ~30 rad/s^2 per unit; Kp 1.2
/// and Kd 0.25 give omega_n ~ 6 rad/s, zeta ~ 0.6. A wrong motor order makes this loop
/// diverge instead (the channel map is what is under test).
fn attitude_hold(fdm: &Fdm, throttle: f64) -> [u16; 4] {
    let (phi, theta) = euler(fdm.quaternion);
    let (kp, kd) = (1.2, 0.25);
    let roll = -kp * phi - kd * fdm.gyro[0];
    let pitch = -kp * theta - kd * fdm.gyro[1];
    let yaw = -kd * fdm.gyro[2];
    arducopter_mix(throttle, roll, pitch, yaw)
}

/// quadx's hover command at home, 488 m (airframes/quadx.toml: 0.7259 at m = 1.55 kg,
/// kF = 5.84e-6, density ratio 0.9540).
const U_HOVER: f64 = 0.7259;

fn wait_for(plant: &PlantHandle, what: impl Fn(&LinkStats) -> bool) -> LinkStats {
    let end = Instant::now() + Duration::from_secs(5);
    loop {
        let s = plant.stats();
        if what(&s) || Instant::now() > end {
            return s;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn the_first_reply_is_framed_for_arducopters_parser_byte_for_byte() {
    let instance = ports::instance();
    let plant = start(config(instance, "quadx"));
    assert_eq!(
        plant.endpoints.px4_local.port(),
        9002 + 10 * instance,
        "9002 + 10 x instance"
    );
    let mut ap = FakeArduPilot::new(instance, 1200);
    // ArduPilot booting: every output 0
    let (raw, fdm) = ap.frame(&[0; 16]);
    assert_eq!(shape(&raw), QUAD_SHAPE, "{:?}", text(&raw));
    assert!(
        raw.starts_with(b"\n{\"timestamp\":0.0008333333333333334,\"imu\":{\"gyro\":["),
        "timestamp = one step of 1/1200 s: {:?}",
        text(&raw)
    );
    assert!(
        !raw.contains(&b' '),
        "no space anywhere (after a colon `[` must follow)"
    );
    assert_eq!(fdm.timestamp, 1.0 / 1200.0);
    // the parser under test catches the trap: the same line without its leading newline
    // into an empty buffer is dropped
    let mut fresh = ClassicParser::default();
    assert!(
        fresh.feed(&raw[1..]).is_none(),
        "dropped without the leading \\n"
    );
    assert!(ClassicParser::default().feed(&raw).is_some());
    // every reply is framed the same way, and parses after the previous ones
    for _ in 0..20 {
        let (raw, _) = ap.frame(&[0; 16]);
        assert_eq!(shape(&raw), QUAD_SHAPE);
    }
    let s = plant.stop().unwrap();
    assert_eq!(
        (
            s.ardupilot().counters.frames,
            s.sessions,
            s.ardupilot().bad_packets()
        ),
        (21, 1, 0)
    );
    assert_eq!(s.ardupilot().rate_hz, 1200.0);
}

#[test]
fn timestamps_grow_by_exactly_one_step_per_new_frame() {
    let instance = ports::instance();
    let plant = start(config(instance, "quadx"));
    let mut ap = FakeArduPilot::new(instance, 1200);
    let dt = 1.0 / 1200.0;
    // one simulated second at ArduPilot SITL's default 1200 Hz
    for k in 1..=1200u32 {
        let (_, fdm) = ap.frame(&[1000; 16]);
        // the world's time is steps * dt with dt = 1/1200: the shortest decimal round-trips,
        // so equality is exact
        assert_eq!(fdm.timestamp, k as f64 * dt, "frame {k}");
    }
    let s = plant.stop().unwrap();
    assert_eq!(s.ardupilot().counters.frames, 1200);
    assert_eq!(
        s.ardupilot().counters.repeats + s.ardupilot().counters.missed_frames,
        0
    );
    assert!((s.sim_time_s - 1.0).abs() < 1e-12);
}

#[test]
fn at_rest_the_accelerometer_reads_minus_g_and_nothing_moves() {
    let instance = ports::instance();
    let plant = start(config(instance, "quadx"));
    let mut ap = FakeArduPilot::new(instance, 1200);
    let mut sum = [0.0; 3];
    let n = 600;
    let mut last = Fdm::default();
    for k in 0..n {
        // booting (0), then disarmed at MOT_PWM_MIN (1000): the motors stay stopped
        let pwm = if k < 100 { 0 } else { 1000 };
        let (_, fdm) = ap.frame(&[pwm; 16]);
        for (s, a) in sum.iter_mut().zip(fdm.accel_body) {
            *s += a;
        }
        last = fdm;
    }
    let mean = sum.map(|s| s / n as f64);
    // truth, no sensor noise: the gear holds the weight, specific force (0, 0, -g) with g the
    // normal gravity at home (the flat Earth's). 1e-6 m/s^2: the CG rests 3.6 cm above home
    // (1.1e-7 m/s^2 less gravity) and the gear starts in its computed rest pose, so the
    // settling is at the 1e-9 level
    assert!(mean[0].abs() < 1e-6 && mean[1].abs() < 1e-6, "{mean:?}");
    assert!(
        (mean[2] + g_home()).abs() < 1e-6,
        "{mean:?} vs g {}",
        g_home()
    );
    assert!(last.gyro.iter().all(|w| w.abs() < 1e-6), "{:?}", last.gyro);
    assert!(
        last.velocity.iter().all(|v| v.abs() < 1e-6),
        "{:?}",
        last.velocity
    );
    // level within 0.1 deg, at home, the CG 4 to 6 cm above the ground (skids 5.6 cm below it,
    // 2 cm static compression)
    let (phi, theta) = euler(last.quaternion);
    assert!(phi.abs() < 2e-3 && theta.abs() < 2e-3, "{phi} {theta}");
    assert!(last.position[0].abs() < 1e-6 && last.position[1].abs() < 1e-6);
    assert!(
        (-0.06..-0.03).contains(&last.position[2]),
        "{:?}",
        last.position
    );
    let s = plant.stop().unwrap();
    assert!(!s.armed, "1000 us on every motor is disarmed");
}

#[test]
fn the_quad_climbs_when_throttled_up_through_arducopters_motor_order() {
    let instance = ports::instance();
    let plant = start(config(instance, "quadx"));
    // SIM_RATE_HZ = 400 (ArduCopter's loop rate), 4 simulated seconds
    let mut ap = FakeArduPilot::new(instance, 400);
    let (_, mut fdm) = ap.frame(&[1000; 16]);
    // 1 s spool-up to the hover command (as a take-off ramp), 1 s at hover, 2 s at 15 % more
    let mut at_hover = Fdm::default();
    for k in 0..1600u32 {
        let throttle = match k {
            0..400 => U_HOVER * k as f64 / 400.0,
            400..800 => U_HOVER,
            _ => U_HOVER * 1.15,
        };
        fdm = ap.frame(&attitude_hold(&fdm, throttle)).1;
        if k == 799 {
            at_hover = fdm.clone();
        }
        let (phi, theta) = euler(fdm.quaternion);
        assert!(
            phi.abs() < 0.1 && theta.abs() < 0.1,
            "frame {k}: attitude held ({phi:.3}, {theta:.3}) rad"
        );
    }
    // at the hover command thrust ~ weight: the vehicle floats within 0.15 m of the ground
    // (the gear springs release their 2 cm compression over the ramp)
    assert!(
        at_hover.position[2] > -0.2 && at_hover.velocity[2].abs() < 0.1,
        "at hover: {:?} {:?}",
        at_hover.position,
        at_hover.velocity
    );
    // 15 % more command is 28 % more thrust (w = 100 + 1000 u, T ~ w^2): 0.28 g up for 2 s,
    // about 5 m; more than 2 m and still climbing at more than 1 m/s
    assert!(fdm.position[2] < -2.0, "climbed to {:?}", fdm.position);
    assert!(fdm.velocity[2] < -1.0, "climbing: {:?}", fdm.velocity);
    assert!(
        fdm.accel_body[2] < -1.2 * g_home(),
        "28 % above weight: {:?}",
        fdm.accel_body
    );
    let s = plant.stop().unwrap();
    assert!(s.armed);
    assert_eq!(s.ardupilot().counters.out_of_range_pwm, 0);
    assert_eq!(
        s.ardupilot().counters.rebuilds,
        1,
        "world rebuilt once, at 400 Hz"
    );
    assert_eq!(s.ardupilot().rate_hz, 400.0);
}

#[test]
fn a_repeated_frame_count_is_answered_again_without_a_step() {
    let instance = ports::instance();
    let plant = start(config(instance, "quadx"));
    let mut ap = FakeArduPilot::new(instance, 1200);
    let mut last = Vec::new();
    for _ in 0..10 {
        last = ap.frame(&[1100; 4]).0;
    }
    // ArduPilot got no reply (say) and re-sends frame 9 three times, about once a second
    for _ in 0..3 {
        ap.send(9, &[1100; 4]);
        let again = ap.recv(Duration::from_secs(5)).expect("answered again");
        assert_eq!(again, last, "the same bytes");
    }
    // the next frame is one step on: the repeats did not step
    let (_, fdm) = ap.frame(&[1100; 4]);
    assert_eq!(fdm.timestamp, 11.0 * (1.0 / 1200.0));
    let s = plant.stop().unwrap();
    assert_eq!(
        (
            s.ardupilot().counters.frames,
            s.ardupilot().counters.repeats
        ),
        (11, 3)
    );
}

#[test]
fn a_frame_count_that_goes_back_is_a_restart_and_the_vehicle_goes_home() {
    let dir = std::env::temp_dir().join(format!("sixdof-ardupilot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("ap.csv");
    let instance = ports::instance();
    let plant = start(RunConfig {
        log: Some(log.clone()),
        ..config(instance, "quadx")
    });
    let mut ap = FakeArduPilot::new(instance, 1200);
    let (_, mut fdm) = ap.frame(&[1000; 4]);
    for _ in 0..1800 {
        fdm = ap.frame(&attitude_hold(&fdm, 0.9)).1;
    }
    assert!(fdm.position[2] < -1.0, "flew up: {:?}", fdm.position);
    let steps_before = (fdm.timestamp * 1200.0).round();
    // ArduPilot restarts: a new process, a new ephemeral port, frame_count from 0, an empty
    // parser buffer, and here another SIM_RATE_HZ
    let mut ap = FakeArduPilot::new(instance, 400);
    let (raw, fdm) = ap.frame(&[0; 16]);
    assert_eq!(
        raw[0], b'\n',
        "the first reply of the new session parses from empty"
    );
    assert_eq!(
        fdm.timestamp,
        1.0 / 400.0,
        "time restarts at one step of the new rate"
    );
    assert!(
        fdm.position[2] > -0.07 && fdm.position[0].abs() < 1e-6,
        "back on the ground at home: {:?}",
        fdm.position
    );
    assert!(fdm.velocity.iter().all(|v| v.abs() < 0.01));
    let (_, fdm) = ap.frame(&[0; 16]);
    assert_eq!(fdm.timestamp, 2.0 / 400.0);
    let s = plant.stop().unwrap();
    assert_eq!((s.sessions, s.ardupilot().counters.restarts), (2, 1));
    assert_eq!(s.ardupilot().counters.peer_changes, 1);
    assert_eq!(s.ardupilot().rate_hz, 400.0);
    assert_eq!(s.ardupilot().counters.frames as f64, steps_before + 2.0);
    // the CSV log: 50 rows per simulated second, a new file for the new session (time never
    // runs backwards within a file): 1801 steps of 1/1200 s, a row every 24 -> 75 rows. The
    // new session's file is created with its first row, a row every 8 steps at 400 Hz: its
    // two steps wrote none, so there is no ap-2.csv yet (no header-only file left behind).
    let first = std::fs::read_to_string(&log).unwrap();
    let second_exists = dir.join("ap-2.csv").exists();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(first.lines().count() - 1, 75);
    assert!(first.starts_with("t_s,"));
    assert!(
        !second_exists,
        "ap-2.csv before the new session's first row"
    );
    let t = |r: &str| r.split(',').next().unwrap().parse::<f64>().unwrap();
    let rows: Vec<&str> = first.lines().skip(1).collect();
    assert!((t(rows[1]) - t(rows[0]) - 0.02).abs() < 1e-12);
}

#[test]
fn malformed_packets_and_wrong_magics_are_ignored_and_counted() {
    let instance = ports::instance();
    let plant = start(config(instance, "quadx"));
    let mut ap = FakeArduPilot::new(instance, 1200);
    let mut good = Vec::new();
    ServoPacket::new(1200, 0, &[1500; 16]).encode(&mut good);
    let with_magic = |magic: u16, len: usize| {
        let mut b = good.clone();
        b.resize(len, 0x11);
        b[..2].copy_from_slice(&magic.to_le_bytes());
        b
    };
    let mut zero_rate = good.clone();
    zero_rate[2..4].copy_from_slice(&0u16.to_le_bytes());
    // a pseudo-random datagram (LCG, fixed seed) and a MAVLink 2 heartbeat's first bytes
    let mut x: u32 = 12345;
    let noise: Vec<u8> = (0..1500)
        .map(|_| {
            x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
            (x >> 16) as u8
        })
        .collect();
    let malformed: Vec<Vec<u8>> = vec![
        vec![],
        vec![0x1a],
        good[..39].to_vec(),
        with_magic(MAGIC_16, 41),
        with_magic(MAGIC_16, 72),
        with_magic(MAGIC_32, 40),
        with_magic(MAGIC_32, 71),
        zero_rate,
    ];
    let wrong_magic: Vec<Vec<u8>> = vec![
        with_magic(18459, 40),
        with_magic(0, 40),
        vec![0xfd, 0x09, 0, 0, 0, 1, 1, 0, 0, 0],
        noise,
    ];
    for d in malformed.iter().chain(&wrong_magic) {
        ap.send_raw(d);
    }
    let s = wait_for(&plant, |s| s.ardupilot().counters.datagrams == 12);
    assert_eq!(s.ardupilot().counters.malformed, malformed.len() as u64);
    assert_eq!(s.ardupilot().counters.wrong_magic, wrong_magic.len() as u64);
    assert!(
        ap.recv(Duration::from_millis(100)).is_none(),
        "no reply to any of them"
    );
    // nothing stepped: the first good packet is the first step
    let (_, fdm) = ap.frame(&[1500; 16]);
    assert_eq!(fdm.timestamp, 1.0 / 1200.0);
    // a burst of 130 frames sent without waiting (they queue in the socket: the plant takes
    // up to 64 per wake-up, so this crosses two batch boundaries) is answered frame for
    // frame, in order. (Not many more: 130 datagrams of ~1 KB kernel truesize each fill
    // most of the default 208 KiB receive buffer, beyond which the kernel drops them.)
    for k in 1..=130u32 {
        ap.send(k, &[1500; 16]);
    }
    for k in 1..=130u32 {
        let raw = ap
            .recv(Duration::from_secs(5))
            .unwrap_or_else(|| panic!("reply {k}"));
        let fdm = ap.parser.feed(&raw).expect("parses");
        assert_eq!(fdm.timestamp, (k + 1) as f64 * (1.0 / 1200.0), "reply {k}");
    }
    let s = plant.stop().unwrap();
    assert_eq!(
        (s.ardupilot().counters.frames, s.ardupilot().bad_packets()),
        (131, 12)
    );
}

#[test]
fn a_32_output_packet_drives_the_same_motors() {
    // SERVO_32_ENABLE = 1: magic 29569, 72 bytes
    let instance = ports::instance();
    let plant = start(config(instance, "quadx"));
    let mut ap = FakeArduPilot::new(instance, 1200);
    let mut pwm = [0u16; 32];
    pwm[..4].fill(2000);
    pwm[20] = 1234; // an unmapped output
    let mut b = Vec::new();
    ServoPacket::new(1200, 0, &pwm).encode(&mut b);
    assert_eq!(b.len(), 72);
    let mut fdm = Fdm::default();
    for k in 0..120u32 {
        let mut b = Vec::new();
        ServoPacket::new(1200, k, &pwm).encode(&mut b);
        ap.send_raw(&b);
        fdm = ap
            .parser
            .feed(&ap.recv(Duration::from_secs(5)).unwrap())
            .unwrap();
    }
    // full command: 1.86 x weight once the rotors spin up (12.5 ms): accelerating upwards
    assert!(fdm.accel_body[2] < -1.5 * g_home(), "{:?}", fdm.accel_body);
    let s = plant.stop().unwrap();
    assert!(s.armed);
    assert_eq!(s.ardupilot().bad_packets(), 0);
}

#[test]
fn the_plane_reply_adds_the_pitot_airspeed_and_its_throttle_is_servo_3() {
    let instance = ports::instance();
    let plant = start(config(instance, "plane"));
    // ArduPlane: SERVO1 aileron, 2 elevator, 3 throttle, 4 rudder
    let mut ap = FakeArduPilot::new(instance, 400);
    let (raw, _) = ap.frame(&[1500, 1500, 1000, 1500]);
    let plane_shape = QUAD_SHAPE.replace("]}\n", "],\"airspeed\":#}\n");
    assert_eq!(shape(&raw), plane_shape, "{:?}", text(&raw));
    // full throttle for 2 s along the runway (north)
    let mut fdm = Fdm::default();
    for _ in 0..800 {
        fdm = ap.frame(&[1500, 1500, 2000, 1500]).1;
    }
    let airspeed = fdm.airspeed.expect("airspeed");
    // static thrust 14 N on 1.96 kg less rolling friction: ~5 m/s^2 at first, so several
    // m/s after 2 s (take-off at 14.8 m/s after 2.7 s, plane.toml)
    assert!(airspeed > 3.0, "airspeed {airspeed}");
    assert!(fdm.velocity[0] > 3.0, "rolling north: {:?}", fdm.velocity);
    // the pitot reads the air along the nose (8 deg up on the tailwheel): a bit under the
    // ground speed, still air
    let ground_speed = fdm.velocity[0].hypot(fdm.velocity[1]);
    assert!(airspeed <= ground_speed + 1e-6 && airspeed > 0.95 * ground_speed);
    plant.stop().unwrap();
}

/// A child process killed when the test ends, passed or not.
struct KillOnDrop(std::process::Child);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn the_sixdof_run_binary_answers_on_9002_plus_10_n() {
    let instance = ports::instance();
    let _child = KillOnDrop(
        std::process::Command::new(env!("CARGO_BIN_EXE_sixdof"))
            .args([
                "run",
                "--link",
                "ardupilot-json",
                "--instance",
                &instance.to_string(),
                "--quiet",
            ])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("start sixdof run"),
    );
    let mut ap = FakeArduPilot::new(instance, 1200);
    // ArduPilot re-sends its frame until the physics answers: so does this stand-in
    let start = Instant::now();
    let reply = loop {
        ap.send(0, &[0; 16]);
        if let Some(r) = ap.recv(Duration::from_millis(100)) {
            break r;
        }
        if start.elapsed() > Duration::from_secs(20) {
            panic!("sixdof run did not answer on port {}", 9002 + 10 * instance);
        }
    };
    // the frames sent while it started were all frame 0: repeats of the first
    assert_eq!(shape(&reply), QUAD_SHAPE);
    assert!(ap.parser.feed(&reply).is_some());
    ap.frame_count = 1;
    let (_, fdm) = ap.frame(&[0; 16]);
    assert_eq!(fdm.timestamp, 2.0 / 1200.0);
}

#[test]
fn the_binary_refuses_an_airframe_without_a_channel_map() {
    // The refusal names its cause (src/link/ardupilot/link.rs missing_map). A ground station
    // (--gcs) is served beside this link too: tests/params_link.rs.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args([
            "run",
            "--link",
            "ardupilot-json",
            "--instance",
            &ports::instance().to_string(),
            "--quiet",
            "--airframe",
            "cessna172",
        ])
        .output()
        .expect("run sixdof");
    assert_eq!(out.status.code(), Some(2), "exit code 2 (bad input)");
    let err = text(&out.stderr);
    let says = "the airframe has no [ardupilot] table";
    assert!(err.contains(says), "expected {says:?} in {err}");
}
