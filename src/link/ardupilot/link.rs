//! The ArduPilot plant: the world, the channel map, the lockstep, the CSV session log and
//! the status line; it turns each datagram into at most one step and one reply.
//!
//! Uses the link's shared parts ([`crate::link::RunConfig`], [`crate::link::plant::LinkStats`],
//! the world builder), [`crate::sim`] (the world and its log) and its siblings here.

use super::packet::{FrameKind, FrameTracker, PacketError, ServoPacket, parse_servo_packet};
use super::reply::{ReplyFields, ReplyValues, write_reply};
use super::servo_map::ServoMap;
use super::{DEFAULT_RATE_HZ, MIN_RATE_HZ, RATE_TOLERANCE_HZ, TABLE};
use crate::config::ConfigError;
use crate::link::plant::LinkStats;
use crate::link::{RunConfig, RunError};
use crate::sim::output::SessionLog;
use crate::sim::{CHANNELS, ChannelCommands, Param, World};
use std::net::SocketAddr;
use std::time::Duration;

/// What the ArduPilot link counted over the plant's life. All counters only grow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ArduPilotCounters {
    /// Datagrams received.
    pub datagrams: u64,
    /// New frames: physics steps.
    pub frames: u64,
    /// Repeated frame counts answered again without a step.
    pub repeats: u64,
    /// Frame counts that went back: ArduPilot restarted, the vehicle went home.
    pub restarts: u64,
    /// Frame counts skipped over (gaps between new frames).
    pub missed_frames: u64,
    /// Datagrams with a known magic but the wrong length, too short, or frame rate 0.
    pub malformed: u64,
    /// Datagrams with another magic.
    pub wrong_magic: u64,
    /// Frames whose rate differs from the session's by more than 2 Hz (stepped anyway).
    pub rate_mismatches: u64,
    /// PWM values outside 1000..2000 us on mapped outputs (clamped).
    pub out_of_range_pwm: u64,
    /// Mapped outputs a 16-output packet does not carry.
    pub missing_outputs: u64,
    /// Non-finite values replaced in replies.
    pub non_finite_outputs: u64,
    /// Packets from another source address than the previous one.
    pub peer_changes: u64,
    /// Worlds rebuilt for a new frame rate.
    pub rebuilds: u64,
    /// Rebuilds that failed (the old rate kept).
    pub rebuild_failures: u64,
}

/// A snapshot of the ArduPilot plant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArduPilotStats {
    pub counters: ArduPilotCounters,
    /// ArduPilot sessions: the first frame, then one per restart.
    pub sessions: u64,
    /// Whether the last stepped frame had active outputs.
    pub armed: bool,
    /// The physics rate of the current session, Hz.
    pub rate_hz: f64,
    pub last_frame_count: Option<u32>,
    /// Simulated time of the current session, s.
    pub sim_time_s: f64,
    /// Physics steps over the plant's life.
    pub total_steps: u64,
    /// Simulated over wall time during the last status period.
    pub real_time_factor: f64,
    pub log_rows: u64,
    /// Replies that could not be sent.
    pub send_errors: u64,
    /// Where the last packet came from.
    pub peer: Option<SocketAddr>,
}

impl ArduPilotStats {
    /// Datagrams ignored: malformed or of another magic.
    pub fn bad_packets(&self) -> u64 {
        self.counters.malformed + self.counters.wrong_magic
    }

    /// The figures [`LinkStats`] has room for (the PX4 and GCS counters stay zero).
    pub fn link_stats(&self) -> LinkStats {
        LinkStats {
            sessions: self.sessions,
            disconnects: self.counters.restarts,
            armed: self.armed,
            total_steps: self.total_steps,
            sim_time_s: self.sim_time_s,
            real_time_factor: self.real_time_factor,
            log_rows: self.log_rows,
            send_errors: self.send_errors,
            ..LinkStats::default()
        }
    }
}

/// The physics rate for a packet's frame rate, Hz.
fn physics_rate(frame_rate_hz: u16) -> f64 {
    (frame_rate_hz as f64).max(MIN_RATE_HZ)
}

/// The plant ArduPilot's JSON back end talks to: the world, the channel map, the lockstep,
/// the CSV log and the status line. The transport hands it datagrams and sends back what
/// [`ArduPilotPlant::on_datagram`] returns, to the datagram's source.
pub struct ArduPilotPlant {
    cfg: RunConfig,
    world: World,
    rate_hz: f64,
    map: ServoMap,
    fields: ReplyFields,
    tracker: FrameTracker,
    channels: ChannelCommands,
    armed: bool,
    reply: Vec<u8>,
    has_reply: bool,
    counters: ArduPilotCounters,
    sessions: u64,
    total_steps: u64,
    peer: Option<SocketAddr>,
    log: Option<SessionLog>,
    log_every: u64,
    log_rows: u64,
    send_errors: u64,
    next_status: Duration,
    status_period: Option<Duration>,
    status_mark: (Duration, u64),
    real_time_factor: f64,
    last_warning: Option<Duration>,
    /// The pitot airspeed of the last reply before a blockage (`SIM_ARSPD_FAIL`), m/s.
    last_airspeed_mps: f64,
    /// The airspeed a blocked pitot is frozen at, m/s.
    trapped_airspeed_mps: Option<f64>,
}

/// Say once, at start-up, which of the file's parameters this link cannot carry: ArduPilot
/// is sent the true state and simulates its sensors itself, so the sensor faults are
/// ArduPilot's own parameters to set (docs/params.md).
fn warn_sensor_parameters(world: &World) {
    let mut names: Vec<&str> = world
        .param_changes()
        .iter()
        .map(|c| c.param)
        .chain(world.param_schedule().entries().iter().map(|e| e.1))
        .filter(|p| p.acts_on_sensors_only())
        .map(|p| p.name())
        .collect();
    names.sort_unstable();
    names.dedup();
    if !names.is_empty() {
        tracing::warn!(
            "{} act on the sensors the plant synthesizes for PX4 and have no effect on the ArduPilot JSON link, \
             which sends the true state: set ArduPilot's own parameters of the same names instead \
             (wind, turbulence, engine, servo and airspeed faults do apply)",
            names.join(", ")
        );
    }
}

fn missing_map(cfg: &RunConfig) -> RunError {
    RunError::Config(ConfigError {
        file: format!("<run: airframe {}>", cfg.airframe),
        line: 0,
        column: 0,
        key: format!("{TABLE}.servo_channels"),
        message: format!(
            "the airframe has no [{TABLE}] table: give its ArduPilot channel map (SERVOn -> channel) to fly it with --link ardupilot-json"
        ),
    })
}

impl ArduPilotPlant {
    /// A plant for `cfg` at wall time `now`: the world at home, built at
    /// [`DEFAULT_RATE_HZ`] until the first frame gives the rate; opens the log. Fails when
    /// the airframe is invalid or has no `[ardupilot]` map, or the log cannot be created.
    pub fn new(cfg: &RunConfig, now: Duration) -> Result<ArduPilotPlant, RunError> {
        let world = crate::link::world_at_rate(cfg, DEFAULT_RATE_HZ)?;
        let Some(map) = world.vehicle().ardupilot.as_ref().map(ServoMap::new) else {
            return Err(missing_map(cfg));
        };
        if map.max_servo() > 16 {
            tracing::info!(
                max_servo = map.max_servo(),
                "the channel map reads outputs beyond SERVO16: set SERVO_32_ENABLE = 1 in ArduPilot"
            );
        }
        let log = match &cfg.log {
            Some(p) => Some(SessionLog::open(p, 1, world.vehicle())?),
            None => None,
        };
        let status_period = cfg.status_line.then_some(Duration::from_secs(1));
        let mut plant = ArduPilotPlant {
            fields: ReplyFields::for_world(&world),
            cfg: cfg.clone(),
            world,
            rate_hz: DEFAULT_RATE_HZ,
            map,
            tracker: FrameTracker::default(),
            channels: [0.0; CHANNELS],
            armed: false,
            reply: Vec::with_capacity(512),
            has_reply: false,
            counters: ArduPilotCounters::default(),
            sessions: 0,
            total_steps: 0,
            peer: None,
            log,
            log_every: 1,
            log_rows: 0,
            send_errors: 0,
            next_status: now + status_period.unwrap_or(Duration::ZERO),
            status_period,
            status_mark: (now, 0),
            real_time_factor: 0.0,
            last_warning: None,
            last_airspeed_mps: 0.0,
            trapped_airspeed_mps: None,
        };
        plant.set_log_rate();
        warn_sensor_parameters(&plant.world);
        Ok(plant)
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    /// The physics rate of the current session, Hz.
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// The channel commands of the last stepped frame.
    pub fn channels(&self) -> &ChannelCommands {
        &self.channels
    }

    pub fn armed(&self) -> bool {
        self.armed
    }

    fn set_log_rate(&mut self) {
        let steps_per_row = 1.0 / (self.cfg.log_rate_hz * self.world.dt_s());
        self.log_every = if steps_per_row.is_finite() {
            steps_per_row.round().max(1.0) as u64
        } else {
            1
        };
    }

    /// A warning at most once per second of wall time.
    fn warn_due(&mut self, now: Duration) -> bool {
        let due = self
            .last_warning
            .is_none_or(|t| now >= t + Duration::from_secs(1));
        if due {
            self.last_warning = Some(now);
        }
        due
    }

    /// One datagram from `peer` at wall time `now`: the reply to send back to `peer`, or
    /// None (the datagram was ignored and counted).
    pub fn on_datagram(&mut self, now: Duration, bytes: &[u8], peer: SocketAddr) -> Option<&[u8]> {
        self.counters.datagrams += 1;
        let packet = match parse_servo_packet(bytes) {
            Ok(p) => p,
            Err(e) => {
                match e {
                    PacketError::WrongMagic { .. } => self.counters.wrong_magic += 1,
                    _ => self.counters.malformed += 1,
                }
                if self.warn_due(now) {
                    tracing::warn!(
                        %peer,
                        malformed = self.counters.malformed,
                        wrong_magic = self.counters.wrong_magic,
                        "ignored a datagram that is no ArduPilot servo packet: {e}"
                    );
                }
                return None;
            }
        };
        if self.peer != Some(peer) {
            if let Some(old) = self.peer {
                self.counters.peer_changes += 1;
                tracing::info!(%old, new = %peer, "ArduPilot now sends from another address");
            } else {
                tracing::info!(%peer, "first servo packet from ArduPilot");
            }
            self.peer = Some(peer);
        }
        match self.tracker.classify(packet.frame_count) {
            FrameKind::Repeat if self.has_reply => {
                self.counters.repeats += 1;
                return Some(&self.reply);
            }
            FrameKind::Repeat | FrameKind::First => self.start_session(&packet, false),
            FrameKind::Restart => self.start_session(&packet, true),
            FrameKind::Next { missed } => {
                self.counters.missed_frames += missed as u64;
                if missed > 0 && self.warn_due(now) {
                    tracing::warn!(
                        missed,
                        total = self.counters.missed_frames,
                        "frame counts skipped (lost servo packets)"
                    );
                }
                let r = physics_rate(packet.frame_rate_hz);
                if (r - self.rate_hz).abs() > RATE_TOLERANCE_HZ {
                    self.counters.rate_mismatches += 1;
                    if self.warn_due(now) {
                        tracing::warn!(
                            frame_rate_hz = packet.frame_rate_hz,
                            physics_rate_hz = self.rate_hz,
                            mismatches = self.counters.rate_mismatches,
                            "ArduPilot's frame rate changed within a session: the physics keeps its step (restart ArduPilot to change it)"
                        );
                    }
                }
            }
        }
        Some(self.step(&packet))
    }

    /// A new ArduPilot session: its first frame, or the first after a restart.
    fn start_session(&mut self, packet: &ServoPacket, restart: bool) {
        self.sessions += 1;
        self.trapped_airspeed_mps = None;
        if restart {
            self.counters.restarts += 1;
            tracing::warn!(
                frame_count = packet.frame_count,
                sim_time_s = self.world.time_s(),
                "ArduPilot's frame count went back: it restarted; the vehicle goes back to home"
            );
        }
        let rate = physics_rate(packet.frame_rate_hz);
        if (rate - self.rate_hz).abs() > 0.0 {
            match crate::link::world_at_rate(&self.cfg, rate) {
                Ok(w) => {
                    self.world = w;
                    self.rate_hz = rate;
                    self.counters.rebuilds += 1;
                    self.set_log_rate();
                }
                Err(e) => {
                    self.counters.rebuild_failures += 1;
                    tracing::error!(
                        "cannot build the world at {rate} Hz ({e}); the physics stays at {} Hz",
                        self.rate_hz
                    );
                }
            }
        }
        if self.world.steps() > 0 {
            self.world.reset();
        }
        self.rotate_log();
        self.armed = false;
        self.has_reply = false;
        tracing::info!(
            session = self.sessions,
            frame_rate_hz = packet.frame_rate_hz,
            physics_rate_hz = self.rate_hz,
            "ArduPilot lockstep: one {:.3} ms step per frame from home",
            1e3 / self.rate_hz
        );
    }

    fn rotate_log(&mut self) {
        SessionLog::next_session(&mut self.log);
    }

    /// Step once with the packet's outputs and write the reply.
    fn step(&mut self, packet: &ServoPacket) -> &[u8] {
        let c = self.map.commands(packet.pwm(), &mut self.channels);
        self.counters.out_of_range_pwm += c.out_of_range as u64;
        self.counters.missing_outputs += c.beyond_packet as u64;
        if c.armed != self.armed {
            tracing::info!(
                sim_time_s = self.world.time_s(),
                "ArduPilot outputs {}",
                if c.armed {
                    "active (ARMED)"
                } else {
                    "idle (disarmed)"
                }
            );
        }
        self.armed = c.armed;
        self.world.step(&self.channels, c.armed);
        self.counters.frames += 1;
        self.total_steps += 1;
        self.log_rows += SessionLog::log_step(&mut self.log, &self.world, self.log_every);
        let mut values = ReplyValues::from_world(&self.world, &self.fields);
        if let Some(v) = values.airspeed_mps {
            if self.world.param(Param::ArspdFail) != 0.0 {
                let trapped = *self
                    .trapped_airspeed_mps
                    .get_or_insert(self.last_airspeed_mps);
                values.airspeed_mps = Some(trapped);
            } else {
                self.trapped_airspeed_mps = None;
                self.last_airspeed_mps = v;
            }
        }
        self.counters.non_finite_outputs += write_reply(&values, &mut self.reply) as u64;
        self.has_reply = true;
        &self.reply
    }

    /// Count a reply the transport could not send.
    pub fn count_send_error(&mut self) {
        self.send_errors += 1;
    }

    /// The earliest wall time at which [`ArduPilotPlant::poll`] has something to do.
    pub fn next_deadline(&self) -> Duration {
        match self.status_period {
            Some(_) => self.next_status,
            None => Duration::MAX,
        }
    }

    /// The status line, when one is due at `now`.
    pub fn poll(&mut self, now: Duration) -> Option<String> {
        let period = self.status_period?;
        if now < self.next_status {
            return None;
        }
        self.next_status = (self.next_status + period).max(now);
        let (t0, steps0) = self.status_mark;
        let wall = now.saturating_sub(t0).as_secs_f64();
        if wall > 0.0 {
            self.real_time_factor = (self.total_steps - steps0) as f64 * self.world.dt_s() / wall;
        }
        self.status_mark = (now, self.total_steps);
        Some(self.status_line())
    }

    /// Everything counted so far.
    pub fn stats(&self) -> ArduPilotStats {
        ArduPilotStats {
            counters: self.counters,
            sessions: self.sessions,
            armed: self.armed,
            rate_hz: self.rate_hz,
            last_frame_count: self.tracker.last(),
            sim_time_s: self.world.time_s(),
            total_steps: self.total_steps,
            real_time_factor: self.real_time_factor,
            log_rows: self.log_rows,
            send_errors: self.send_errors,
            peer: self.peer,
        }
    }

    /// The once-a-second status line.
    pub fn status_line(&self) -> String {
        let s = self.stats();
        let c = &s.counters;
        let who = if s.sessions == 0 {
            "waiting for ArduPilot (--model JSON)".to_string()
        } else {
            format!(
                "ArduPilot lockstep {} Hz{}",
                s.rate_hz,
                if s.armed { ", ARMED" } else { "" }
            )
        };
        format!(
            "sixdof: t {:.2} s | {:.2}x real time | {who} | frames {} | repeats {} restarts {} missed {} | bad packets {} (wrong magic {}) | rate mismatches {} | PWM out of range {} | NaN out {}",
            s.sim_time_s,
            s.real_time_factor,
            c.frames,
            c.repeats,
            c.restarts,
            c.missed_frames,
            s.bad_packets(),
            c.wrong_magic,
            c.rate_mismatches,
            c.out_of_range_pwm,
            c.non_finite_outputs,
        )
    }

    /// Flush the log (at shutdown).
    pub fn finish(&mut self) {
        SessionLog::flush(&mut self.log);
    }
}
