//! A stand-in for PX4 on a flight controller in HITL (`SYS_HITL = 1`), on a pseudo-terminal
//! pair: what tests/link_px4_serial.rs plays against `--link px4-serial`.
//!
//! * [`Cable`]: the "USB cable": a pty pair whose slave the plant opens through a symlink
//!   (as udev's `/dev/serial/by-id/...` names a board), unplugged (the symlink removed, the
//!   master closed: the plant's side hangs up) and plugged again (a new pair, the symlink
//!   pointed at it).
//! * [`FakeFc`]: PX4's HITL side over it: MAVLink 2 as system 1, component 1 (a board's
//!   autopilot), every frame received with its bytes and arrival time.
//! * [`Hover`]: what PX4's estimator and controllers do in a hover, cut down: attitude from
//!   the integrated gyro (levelled from the accelerometer while held before arming),
//!   height from the barometer blended with the accelerometer, horizontal velocity from
//!   HIL_GPS; a PD attitude loop, a PID height loop and a velocity damper on the quadx
//!   mixer of tests/common/px4_plant.rs. Nothing from the plant's truth: in HITL the
//!   flight controller has only its sensors.

use super::px4::actuators;
use mavlink::dialects::common::{
    HEARTBEAT_DATA, HIL_GPS_DATA, HIL_SENSOR_DATA, MavAutopilot, MavMessage, MavModeFlag, MavState,
    MavType,
};
use sixdof::link::codec::{Encoder, StreamDecoder};
use std::collections::VecDeque;
use std::os::fd::{AsRawFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A pseudo-terminal pair: the master (the flight controller's end) and the slave's path.
pub fn openpty() -> (OwnedFd, PathBuf) {
    sixdof::link::serial::openpty().expect("a pseudo-terminal pair")
}

/// The cable between the flight controller and the plant (module documentation).
pub struct Cable {
    /// The master of the plugged pair (None: unplugged).
    master: Option<OwnedFd>,
    /// What the plant opens: a symlink to the slave.
    pub device: PathBuf,
}

impl Cable {
    /// A plugged cable whose device is `dir/ttyFC`.
    pub fn plugged(dir: &Path) -> Cable {
        let mut c = Cable {
            master: None,
            device: dir.join("ttyFC"),
        };
        c.plug();
        c
    }

    /// A new pty pair, the device's symlink pointed at its slave.
    pub fn plug(&mut self) {
        let (master, slave) = openpty();
        let tmp = self.device.with_extension("new");
        let _ = std::fs::remove_file(&tmp);
        std::os::unix::fs::symlink(&slave, &tmp).expect("symlink the pty");
        std::fs::rename(&tmp, &self.device).expect("point the device at the pty");
        self.master = Some(master);
    }

    /// The device's name gone, then the master closed: the plant's end hangs up (and its
    /// path does not come back at another pty's number).
    pub fn unplug(&mut self) {
        let _ = std::fs::remove_file(&self.device);
        self.master = None;
    }

    fn fd(&self) -> Option<i32> {
        self.master.as_ref().map(|m| m.as_raw_fd())
    }

    /// Write all of `bytes` to the plant (nothing while unplugged).
    pub fn write(&self, bytes: &[u8]) {
        let Some(fd) = self.fd() else {
            return;
        };
        let mut at = 0;
        while at < bytes.len() {
            let rest = &bytes[at..];
            // SAFETY: writing from a slice of its own length.
            let n = unsafe { libc::write(fd, rest.as_ptr().cast(), rest.len()) };
            if n > 0 {
                at += n as usize;
            } else {
                let e = std::io::Error::last_os_error();
                if e.kind() != std::io::ErrorKind::Interrupted {
                    std::thread::sleep(Duration::from_millis(1));
                    if e.raw_os_error() == Some(libc::EIO) {
                        return;
                    }
                }
            }
        }
    }

    /// Wait at most `wait` and read what the plant sent into `buf` (0: nothing).
    pub fn read(&self, wait: Duration, buf: &mut [u8]) -> usize {
        let Some(fd) = self.fd() else {
            std::thread::sleep(wait);
            return 0;
        };
        let mut pfd = libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one pollfd.
        let n = unsafe { libc::poll(&mut pfd, 1, wait.as_millis().max(1) as i32) };
        if n <= 0 || pfd.revents & libc::POLLIN == 0 {
            if pfd.revents & libc::POLLHUP != 0 {
                // the plant's end is not open (yet, or any more)
                std::thread::sleep(wait.min(Duration::from_millis(5)));
            }
            return 0;
        }
        // SAFETY: reading into a buffer of its own length.
        let r = unsafe { libc::read(fd, buf.as_mut_ptr().cast(), buf.len()) };
        r.max(0) as usize
    }
}

/// One frame the flight controller received: when, its bytes, its message.
pub struct Received {
    pub at: Instant,
    pub bytes: Vec<u8>,
    pub message: Option<MavMessage>,
}

/// PX4's HITL side (module documentation).
pub struct FakeFc {
    pub cable: Cable,
    pub decoder: StreamDecoder,
    pub encoder: Encoder,
    pub inbox: VecDeque<Received>,
    last_heartbeat: Option<Instant>,
}

impl FakeFc {
    pub fn new(cable: Cable) -> FakeFc {
        FakeFc {
            cable,
            decoder: StreamDecoder::new(),
            encoder: Encoder::new(1, 1),
            inbox: VecDeque::new(),
            last_heartbeat: None,
        }
    }

    /// Read for at most `wait`: every frame that came into the inbox.
    pub fn pump(&mut self, wait: Duration) {
        let mut buf = [0u8; 4096];
        let n = self.cable.read(wait, &mut buf);
        let at = Instant::now();
        let inbox = &mut self.inbox;
        self.decoder.push_frames(&buf[..n], |bytes, frame| {
            inbox.push_back(Received {
                at,
                bytes: bytes.to_vec(),
                message: frame.map(|(_, m)| m),
            })
        });
    }

    /// The next frame, or None after `timeout` without one.
    pub fn recv(&mut self, timeout: Duration) -> Option<Received> {
        let end = Instant::now() + timeout;
        while self.inbox.is_empty() {
            let left = end.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return None;
            }
            self.pump(left.min(Duration::from_millis(20)));
        }
        self.inbox.pop_front()
    }

    pub fn send(&mut self, m: &MavMessage) {
        let mut out = Vec::new();
        self.encoder.encode(m, &mut out);
        self.cable.write(&out);
    }

    /// PX4's HEARTBEAT, once a second (the ground station's view of the board).
    pub fn heartbeat_if_due(&mut self, armed: bool) {
        if self
            .last_heartbeat
            .is_some_and(|t| t.elapsed() < Duration::from_secs(1))
        {
            return;
        }
        self.last_heartbeat = Some(Instant::now());
        self.send(&heartbeat(armed));
    }
}

/// A PX4 board's HEARTBEAT in HITL (HIL_ENABLED set, as PX4 sets it with SYS_HITL = 1).
pub fn heartbeat(armed: bool) -> MavMessage {
    let mut mode =
        MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MavModeFlag::MAV_MODE_FLAG_HIL_ENABLED;
    if armed {
        mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_QUADROTOR,
        autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
        base_mode: mode,
        system_status: MavState::MAV_STATE_STANDBY,
        mavlink_version: 3,
    })
}

/// The cut-down hover controller (module documentation). Gains: the attitude loop of
/// tests/common/px4_plant.rs (Kp 0.3, Kd 0.05 per rad; omega_n ~ 9 rad/s); the height loop
/// on ~24 m/s^2 per unit of collective (4 x 9.4 N / 1.55 kg): Kp 0.094 /m, Kd 0.1 /(m/s)
/// (omega_n 1.5 rad/s, zeta 0.8), Ki 0.02 /(m s) for the hover command's error; 0.05 rad of
/// tilt per m/s of horizontal velocity.
pub struct Hover {
    u_hover: f64,
    /// Roll, pitch, yaw estimates, rad.
    euler: [f64; 3],
    /// Height estimate and its rate (up), m and m/s.
    h: f64,
    vz: f64,
    h_ref: f64,
    integral: f64,
    /// Horizontal velocity from HIL_GPS, m/s north and east.
    v_ne: [f64; 2],
    /// Samples while held before arming: sums of accel and baro, and how many.
    level: ([f64; 3], f64, u32),
    gravity: f64,
    last_us: u64,
    pub armed: bool,
}

/// Sensor messages averaged while held before arming.
const LEVELLING_SAMPLES: u32 = 100;

impl Hover {
    pub fn new(u_hover: f64) -> Hover {
        Hover {
            u_hover,
            euler: [0.0; 3],
            h: 0.0,
            vz: 0.0,
            h_ref: 0.0,
            integral: 0.0,
            v_ne: [0.0; 2],
            level: ([0.0; 3], 0.0, 0),
            gravity: 9.80665,
            last_us: 0,
            armed: false,
        }
    }

    pub fn on_gps(&mut self, g: &HIL_GPS_DATA) {
        self.v_ne = [f64::from(g.vn) / 100.0, f64::from(g.ve) / 100.0];
    }

    /// One HIL_SENSOR: the HIL_ACTUATOR_CONTROLS to answer with (disarmed until levelled).
    pub fn on_sensor(&mut self, s: &HIL_SENSOR_DATA) -> MavMessage {
        let dt = if self.last_us == 0 {
            0.0
        } else {
            (s.time_usec.saturating_sub(self.last_us)) as f64 * 1e-6
        };
        self.last_us = s.time_usec;
        let f = [f64::from(s.xacc), f64::from(s.yacc), f64::from(s.zacc)];
        let w = [f64::from(s.xgyro), f64::from(s.ygyro), f64::from(s.zgyro)];
        let baro = f64::from(s.pressure_alt);
        if !self.armed {
            let (sum, baro_sum, n) = &mut self.level;
            for (a, b) in sum.iter_mut().zip(f) {
                *a += b;
            }
            *baro_sum += baro;
            *n += 1;
            if *n < LEVELLING_SAMPLES {
                return actuators(s.time_usec, 0.0, false);
            }
            let m = sum.map(|x| x / f64::from(*n));
            self.euler = [(-m[1]).atan2(-m[2]), m[0].atan2(m[1].hypot(m[2])), 0.0];
            self.gravity = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
            self.h_ref = *baro_sum / f64::from(*n);
            self.h = self.h_ref;
            self.armed = true;
        }
        // attitude: small-angle integration of the body rates (a hover stays near level)
        for (e, r) in self.euler.iter_mut().zip(w) {
            *e += r * dt;
        }
        let [phi, theta, psi] = self.euler;
        // height: baro blended with the vertical specific force (complementary, 1.5 rad/s)
        let f_down =
            -theta.sin() * f[0] + phi.sin() * theta.cos() * f[1] + phi.cos() * theta.cos() * f[2];
        let a_up = -f_down - self.gravity;
        let (k1, k2) = (3.0, 2.25);
        let err = baro - self.h;
        self.h += (self.vz + k1 * err) * dt;
        self.vz += (a_up + k2 * err) * dt;
        let e_h = self.h_ref - self.h;
        self.integral = (self.integral + e_h * dt).clamp(-5.0, 5.0);
        let collective = (self.u_hover + 0.094 * e_h - 0.1 * self.vz + 0.02 * self.integral)
            / (phi.cos() * theta.cos()).max(0.7);
        // horizontal velocity into the heading frame, damped by tilting against it
        let [vn, ve] = self.v_ne;
        let v_fwd = vn * psi.cos() + ve * psi.sin();
        let v_right = -vn * psi.sin() + ve * psi.cos();
        let (phi_cmd, theta_cmd) = (-0.05 * v_right, 0.05 * v_fwd);
        let (kp, kd) = (0.3, 0.05);
        let roll = kp * (phi_cmd - phi) - kd * w[0];
        let pitch = kp * (theta_cmd - theta) - kd * w[1];
        let yaw = -kd * w[2];
        let mix = |r: f64, p: f64, y: f64| {
            (collective + r * roll + p * pitch + y * yaw).clamp(0.0, 1.0) as f32
        };
        let mut m = actuators(s.time_usec, 0.0, true);
        if let MavMessage::HIL_ACTUATOR_CONTROLS(d) = &mut m {
            d.controls[0] = mix(-1.0, 1.0, 1.0);
            d.controls[1] = mix(1.0, -1.0, 1.0);
            d.controls[2] = mix(1.0, 1.0, -1.0);
            d.controls[3] = mix(-1.0, -1.0, -1.0);
        }
        m
    }
}
