//! The ArduPilot JSON protocol as the link host runs it ([`ArduPilotLink`]): the channel
//! map, the frame tracker and the lockstep, the rebuild of the world at ArduPilot's rate,
//! the JSON reply; it turns each datagram into at most one step of the [`Plant`] and one
//! reply to the datagram's source.
//!
//! May use: the link's shared parts ([`crate::link::RunConfig`] and the world builder, the
//! [`Plant`], the [`Protocol`] trait), [`crate::sim`] (the world and its parameters),
//! [`crate::sensors`] (the pitot blockage), [`crate::config`] (the error of a bad rate) and
//! its siblings here.

use super::packet::{FrameKind, FrameTracker, PacketError, ServoPacket, parse_servo_packet};
use super::reply::{ReplyFields, ReplyValues, write_reply};
use super::servo_map::ServoMap;
use super::{DEFAULT_RATE_HZ, MIN_RATE_HZ, RATE_TOLERANCE_HZ, TABLE};
use crate::config::ConfigError;
use crate::link::gcs::LinkHealth;
use crate::link::plant::Plant;
use crate::link::protocol::{Datagrams, Protocol, Status};
use crate::link::{RunConfig, RunError};
use crate::sensors::Blockage;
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

/// A snapshot of the ArduPilot link (the sessions, steps and time are the host's,
/// [`crate::link::LinkStats`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArduPilotStats {
    pub counters: ArduPilotCounters,
    /// The physics rate of the current session, Hz.
    pub rate_hz: f64,
    pub last_frame_count: Option<u32>,
    /// Where the last packet came from.
    pub peer: Option<SocketAddr>,
}

impl ArduPilotStats {
    /// Datagrams ignored: malformed or of another magic.
    pub fn bad_packets(&self) -> u64 {
        self.counters.malformed + self.counters.wrong_magic
    }
}

/// The physics rate for a packet's frame rate, Hz.
fn physics_rate(frame_rate_hz: u16) -> f64 {
    (frame_rate_hz as f64).max(MIN_RATE_HZ)
}

/// ArduPilot's JSON back end as a [`Protocol`]: the channel map, the lockstep, the
/// reply. [`Protocol::receive`] answers each datagram with at most one reply, to the
/// datagram's source.
pub struct ArduPilotLink {
    /// The run, to rebuild the world at another rate.
    cfg: RunConfig,
    rate_hz: f64,
    map: ServoMap,
    fields: ReplyFields,
    tracker: FrameTracker,
    channels: ChannelCommands,
    armed: bool,
    reply: Vec<u8>,
    has_reply: bool,
    counters: ArduPilotCounters,
    peer: Option<SocketAddr>,
    last_warning: Option<Duration>,
    /// The pitot airspeed through a blockage (`SIM_ARSPD_FAIL`), m/s.
    pitot: Blockage,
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

impl ArduPilotLink {
    /// The link for `cfg` and its world: at home, built at [`DEFAULT_RATE_HZ`] until the
    /// first frame gives the rate. Fails when the airframe is invalid or has no
    /// `[ardupilot]` map.
    pub fn new(cfg: &RunConfig) -> Result<(ArduPilotLink, World), RunError> {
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
        warn_sensor_parameters(&world);
        let link = ArduPilotLink {
            fields: ReplyFields::for_world(&world),
            cfg: cfg.clone(),
            rate_hz: DEFAULT_RATE_HZ,
            map,
            tracker: FrameTracker::default(),
            channels: [0.0; CHANNELS],
            armed: false,
            reply: Vec::with_capacity(512),
            has_reply: false,
            counters: ArduPilotCounters::default(),
            peer: None,
            last_warning: None,
            pitot: Blockage::default(),
        };
        Ok((link, world))
    }

    /// The physics rate of the current session, Hz.
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// The channel commands of the last stepped frame.
    pub fn channels(&self) -> &ChannelCommands {
        &self.channels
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
    pub fn on_datagram(
        &mut self,
        now: Duration,
        bytes: &[u8],
        peer: SocketAddr,
        plant: &mut Plant,
    ) -> Option<&[u8]> {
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
            FrameKind::Repeat | FrameKind::First => self.start_session(&packet, false, plant),
            FrameKind::Restart => self.start_session(&packet, true, plant),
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
        Some(self.step(&packet, plant))
    }

    /// A new ArduPilot session: its first frame, or the first after a restart.
    fn start_session(&mut self, packet: &ServoPacket, restart: bool, plant: &mut Plant) {
        self.pitot = Blockage::default();
        if restart {
            self.counters.restarts += 1;
            plant.end_session();
            tracing::warn!(
                frame_count = packet.frame_count,
                sim_time_s = plant.world().time_s(),
                "ArduPilot's frame count went back: it restarted; the vehicle goes back to home"
            );
        }
        let session = plant.begin_session();
        let rate = physics_rate(packet.frame_rate_hz);
        if (rate - self.rate_hz).abs() > 0.0 {
            match crate::link::world_at_rate(&self.cfg, rate) {
                Ok(w) => {
                    plant.replace_world(w);
                    self.rate_hz = rate;
                    self.counters.rebuilds += 1;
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
        if plant.world().steps() > 0 {
            plant.reset();
        } else {
            plant.next_log_file();
        }
        self.armed = false;
        self.has_reply = false;
        tracing::info!(
            session,
            frame_rate_hz = packet.frame_rate_hz,
            physics_rate_hz = self.rate_hz,
            "ArduPilot lockstep: one {:.3} ms step per frame from home",
            1e3 / self.rate_hz
        );
    }

    /// Step once with the packet's outputs and write the reply.
    fn step(&mut self, packet: &ServoPacket, plant: &mut Plant) -> &[u8] {
        let c = self.map.commands(packet.pwm(), &mut self.channels);
        self.counters.out_of_range_pwm += c.out_of_range as u64;
        self.counters.missing_outputs += c.beyond_packet as u64;
        if c.armed != self.armed {
            tracing::info!(
                sim_time_s = plant.world().time_s(),
                "ArduPilot outputs {}",
                if c.armed {
                    "active (ARMED)"
                } else {
                    "idle (disarmed)"
                }
            );
        }
        self.armed = c.armed;
        plant.step(&self.channels, c.armed);
        self.counters.frames += 1;
        let world = plant.world();
        let mut values = ReplyValues::from_world(world, &self.fields);
        let blocked = world.param(Param::ArspdFail) != 0.0;
        values.airspeed_mps = values.airspeed_mps.map(|v| self.pitot.read(blocked, v));
        self.counters.non_finite_outputs += write_reply(&values, &mut self.reply) as u64;
        self.has_reply = true;
        &self.reply
    }

    fn snapshot(&self) -> ArduPilotStats {
        ArduPilotStats {
            counters: self.counters,
            rate_hz: self.rate_hz,
            last_frame_count: self.tracker.last(),
            peer: self.peer,
        }
    }
}

impl Protocol for ArduPilotLink {
    fn receive(
        &mut self,
        now: Duration,
        bytes: &[u8],
        peer: SocketAddr,
        plant: &mut Plant,
        out: &mut Datagrams,
    ) {
        if let Some(reply) = self.on_datagram(now, bytes, peer, plant) {
            out.push(Some(peer), |b| b.extend_from_slice(reply));
        }
    }

    /// Nothing is due without a frame: ArduPilot's lockstep never steps on its own.
    fn poll(&mut self, _now: Duration, _plant: &mut Plant, _out: &mut Datagrams) {}

    fn next_deadline(&self) -> Duration {
        Duration::MAX
    }

    /// Never: ArduPilot flies (and a GCS connects to ArduPilot to fly it).
    fn manual_control(&self) -> bool {
        false
    }

    fn armed(&self) -> bool {
        self.armed
    }

    fn health(&self) -> LinkHealth {
        let s = self.snapshot();
        LinkHealth {
            frames: s.counters.datagrams - s.bad_packets(),
            errors: s.bad_packets(),
        }
    }

    type Stats = ArduPilotStats;

    fn stats(&self) -> ArduPilotStats {
        self.snapshot()
    }

    fn status(&self, plant: &Plant) -> Status {
        let s = self.snapshot();
        let c = &s.counters;
        let who = if plant.sessions() == 0 {
            "waiting for ArduPilot (--model JSON)".to_string()
        } else {
            format!("ArduPilot lockstep {} Hz", s.rate_hz)
        };
        Status {
            who,
            figures: format!(
                "frames {} | repeats {} restarts {} missed {} | bad packets {} (wrong magic {}) | rate mismatches {} | PWM out of range {} | NaN out {}",
                c.frames,
                c.repeats,
                c.restarts,
                c.missed_frames,
                s.bad_packets(),
                c.wrong_magic,
                c.rate_mismatches,
                c.out_of_range_pwm,
                c.non_finite_outputs,
            ),
        }
    }
}
