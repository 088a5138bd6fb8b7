//! The link host: one autopilot [`Protocol`] around the [`Plant`], with what every link
//! shares: the ground-station side ([`Gcs`] telemetry, MANUAL_CONTROL free-run, the
//! parameter protocol of [`super::params`]), the once-a-second status line and its
//! real-time factor, the statistics ([`LinkStats`]) and the shutdown. The transport hands
//! it bytes and the wall time, and sends what lands in the [`Outbox`]; nothing here
//! touches a socket.
//!
//! Who steps the world:
//! * an autopilot: its protocol (PX4's freewheel then lockstep, ArduPilot's frames);
//! * no autopilot driving (the protocol allows [`Protocol::manual_control`]) but a GCS
//!   configured: the host free-runs at `dt / speed` of wall time (1 x real time with
//!   `--speed max`) with the GCS's manual commands;
//! * neither: nobody; the world waits at home.
//!
//! A GCS works beside every protocol: telemetry and the simulation parameters always;
//! manual control only while the protocol allows it (PX4 with no autopilot connected;
//! never on the ArduPilot link, where ArduPilot flies). A relaying protocol (HITL) also
//! passes MAVLink between the autopilot and the GCS ([`Protocol::relay_to_gcs`],
//! [`Protocol::relay_from_gcs`]).
//!
//! With a key (`--gcs-key`), every frame sent to the GCS is signed and every frame received
//! is checked before the GCS view or the parameter protocol sees it ([`super::signing`]):
//! one that is not signed with the key is dropped and counted (the status line, SYS_STATUS's
//! `errors_comm`), and said on stderr once per source.
//!
//! May use: [`crate::sim`] (the world), the link's parts ([`super::protocol`],
//! [`super::plant`], [`super::gcs`], [`super::params`], [`super::codec`],
//! [`super::signing`]) and the protocols' statistics types; does no physics.

use super::RunConfig;
use super::ardupilot::ArduPilotStats;
use super::codec::{self, CodecCounters, Encoder};
use super::gcs::{self, Gcs, GcsCounters};
use super::params::{self, ParamCounters};
use super::plant::{ControlCounters, DEFAULT_LOCKSTEP_TIMEOUT, Plant, Speed, pace};
use super::protocol::{Datagrams, Protocol};
use super::px4::Px4Stats;
use super::registry::AutopilotStats;
use super::signing::{self, Key, Signer, SigningCounters, Verdict, Verifier};
use crate::sim::World;
use mavlink::dialects::common::MavMessage;
use std::io;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// Settings of the host besides the world and the protocol.
#[derive(Clone, Debug, PartialEq)]
pub struct HostConfig {
    /// The plant's system id towards the GCS; None: no GCS.
    pub gcs_system_id: Option<u8>,
    /// CSV log path (crate::sim::output columns); None: no log.
    pub log: Option<PathBuf>,
    /// CSV rows per second of simulated time.
    pub log_rate_hz: f64,
    /// Wall time between status lines; None: no status line.
    pub status_period: Option<Duration>,
    /// Wall time a lockstep protocol waits for the autopilot before stepping anyway.
    pub lockstep_timeout: Duration,
    /// The ground-station link's signing key; None: unsigned.
    pub gcs_key: Option<Key>,
}

impl Default for HostConfig {
    fn default() -> Self {
        HostConfig {
            gcs_system_id: None,
            log: None,
            log_rate_hz: 50.0,
            status_period: Some(Duration::from_secs(1)),
            lockstep_timeout: DEFAULT_LOCKSTEP_TIMEOUT,
            gcs_key: None,
        }
    }
}

impl HostConfig {
    /// The host settings of a run, but the key (read from the `--gcs-key` file at start-up).
    pub fn of(cfg: &RunConfig) -> HostConfig {
        HostConfig {
            gcs_system_id: cfg.gcs.map(|_| gcs::system_id(cfg.instance)),
            log: cfg.log.clone(),
            log_rate_hz: cfg.log_rate_hz,
            status_period: cfg.status_line.then_some(Duration::from_secs(1)),
            lockstep_timeout: cfg.lockstep_timeout,
            gcs_key: None,
        }
    }
}

/// What the host wants sent after a call.
#[derive(Debug, Default)]
pub struct Outbox {
    /// To the autopilot, in order.
    pub autopilot: Datagrams,
    /// To the ground station, one MAVLink message per datagram.
    pub gcs: Datagrams,
    /// A status line for stderr, when one is due.
    pub status: Option<String>,
}

impl Outbox {
    pub fn new() -> Outbox {
        Outbox {
            autopilot: Datagrams::new(),
            gcs: Datagrams::new(),
            status: None,
        }
    }

    pub fn clear(&mut self) {
        self.autopilot.clear();
        self.gcs.clear();
        self.status = None;
    }
}

/// A protocol the host can run: a [`Protocol`] whose statistics it gathers into
/// [`AutopilotStats`] (each protocol's module says how, beside its [`Registered`] facts).
///
/// [`Registered`]: super::registry::Registered
pub trait Hosted: Protocol {
    /// The protocol's statistics as the host gathers them.
    fn gathered(stats: Self::Stats) -> AutopilotStats;
}

/// A snapshot of everything the host counted, over all sessions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkStats {
    /// Autopilot sessions begun (PX4: connections; ArduPilot: the first frame, then one
    /// per restart).
    pub sessions: u64,
    /// Autopilot sessions ended (PX4: disconnects; ArduPilot: restarts).
    pub disconnects: u64,
    /// Whether the motors are armed (by the autopilot or the GCS).
    pub armed: bool,
    /// Physics steps over the plant's life.
    pub total_steps: u64,
    /// Simulated time of the current session, s.
    pub sim_time_s: f64,
    /// Simulated over wall time during the last status period.
    pub real_time_factor: f64,
    pub log_rows: u64,
    /// Datagrams (messages on a stream) that could not be sent (socket errors).
    pub send_errors: u64,
    /// Control values the world's channel sanitiser rejected, over all sessions.
    pub controls: ControlCounters,
    /// The GCS view.
    pub gcs: GcsCounters,
    /// The parameter protocol on the GCS link.
    pub params: ParamCounters,
    pub gcs_codec: CodecCounters,
    /// The signature check of the GCS link (all zero without a key).
    pub gcs_signing: SigningCounters,
    /// Steps taken with no autopilot driving (GCS free-run).
    pub free_run_steps: u64,
    /// The protocol's own figures.
    pub autopilot: AutopilotStats,
}

impl LinkStats {
    /// The PX4 link's figures (all zero on another link).
    pub fn px4(&self) -> Px4Stats {
        match self.autopilot {
            AutopilotStats::Px4Tcp(s)
            | AutopilotStats::Px4Udp(s)
            | AutopilotStats::Px4Serial(s) => s,
            _ => Px4Stats::default(),
        }
    }

    /// The ArduPilot link's figures (all zero on another link).
    pub fn ardupilot(&self) -> ArduPilotStats {
        match self.autopilot {
            AutopilotStats::ArduPilotJson(s) => s,
            _ => ArduPilotStats::default(),
        }
    }
}

/// The ground-station side: the view, the parameter protocol, the decoder's and encoder's
/// state, the signing, and a reused message buffer.
struct GcsLink {
    gcs: Gcs,
    params: ParamCounters,
    codec: CodecCounters,
    encoder: Encoder,
    /// With a key: the signer of what is sent, the check of what arrives.
    signing: Option<(Signer, Verifier)>,
    messages: Vec<MavMessage>,
}

impl GcsLink {
    /// Encode the queued messages into `out`, one datagram each, signed with a key.
    fn flush(&mut self, out: &mut Datagrams) {
        if self.messages.is_empty() {
            return;
        }
        let wall = match self.signing {
            Some(_) => signing::wall_timestamp(),
            None => 0,
        };
        for m in &self.messages {
            out.push(None, |b| match &mut self.signing {
                Some((signer, _)) => {
                    signer.encode(&mut self.encoder, m, b, wall);
                }
                None => {
                    self.encoder.encode(m, b);
                }
            });
        }
        self.messages.clear();
    }

    /// Frames dropped: the decoder's and the signature check's.
    fn errors(&self) -> u64 {
        self.codec.errors() + self.signing_counters().dropped()
    }

    fn signing_counters(&self) -> SigningCounters {
        self.signing
            .as_ref()
            .map(|(_, v)| v.counters)
            .unwrap_or_default()
    }
}

/// The status line's clock and the real-time factor it measures.
struct StatusClock {
    period: Option<Duration>,
    next: Duration,
    /// Wall time and total steps at the last status line.
    mark: (Duration, u64),
    real_time_factor: f64,
}

/// The host (module documentation).
pub struct Host<P> {
    plant: Plant,
    protocol: P,
    gcs: Option<GcsLink>,
    free_run_next: Duration,
    free_run_steps: u64,
    send_errors: u64,
    status: StatusClock,
    /// The plant's session and disconnect counts the host has acted on.
    seen: (u64, u64),
}

impl<P: Hosted> Host<P> {
    /// A host of `protocol` around `world` (at its initial condition) at wall time `now`;
    /// opens the log.
    pub fn new(world: World, protocol: P, cfg: &HostConfig, now: Duration) -> io::Result<Self> {
        let gcs = cfg.gcs_system_id.map(|id| GcsLink {
            gcs: Gcs::new(world.vehicle(), id, now),
            params: ParamCounters::default(),
            codec: CodecCounters::default(),
            encoder: Encoder::new(id, 1),
            signing: cfg
                .gcs_key
                .clone()
                .map(|k| (Signer::new(k.clone(), signing::LINK_ID), Verifier::new(k))),
            messages: Vec::with_capacity(64),
        });
        let plant = Plant::new(
            world,
            cfg.log.as_ref(),
            cfg.log_rate_hz,
            cfg.lockstep_timeout,
        )?;
        Ok(Host {
            plant,
            protocol,
            gcs,
            free_run_next: now,
            free_run_steps: 0,
            send_errors: 0,
            status: StatusClock {
                period: cfg.status_period,
                next: now + cfg.status_period.unwrap_or(Duration::ZERO),
                mark: (now, 0),
                real_time_factor: 0.0,
            },
            seen: (0, 0),
        })
    }

    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Show the world to a front end ([`Plant::observe`]).
    pub fn observe(&mut self, observer: crate::sim::Observer) {
        let probe = observer.probe(self.plant.world());
        self.plant.observe(probe);
    }

    pub fn world(&self) -> &World {
        self.plant.world()
    }

    pub fn protocol(&self) -> &P {
        &self.protocol
    }

    pub fn gcs(&self) -> Option<&Gcs> {
        self.gcs.as_ref().map(|g| &g.gcs)
    }

    /// The transport is up (see [`Protocol::start`]).
    pub fn start(&mut self, now: Duration) {
        self.protocol.start(now, &mut self.plant);
        self.after_protocol(now);
    }

    /// A stream transport's autopilot connected at `now`.
    pub fn connected(&mut self, now: Duration) {
        self.protocol.connected(now, &mut self.plant);
        self.after_protocol(now);
    }

    /// A stream transport's autopilot went away at `now`.
    pub fn disconnected(&mut self, now: Duration, reason: &str) {
        self.protocol.disconnected(now, reason, &mut self.plant);
        self.after_protocol(now);
    }

    /// Bytes from the autopilot (one read, or one datagram from `peer`).
    pub fn receive(&mut self, now: Duration, bytes: &[u8], peer: SocketAddr, out: &mut Outbox) {
        self.protocol
            .receive(now, bytes, peer, &mut self.plant, &mut out.autopilot);
        self.protocol.relay_to_gcs(&mut out.gcs);
        self.after_protocol(now);
    }

    /// A session began or ended inside the protocol: a new session disarms the GCS (the
    /// autopilot takes over), an ended one re-anchors the free-run at `now`.
    fn after_protocol(&mut self, now: Duration) {
        let now_seen = (self.plant.sessions(), self.plant.disconnects());
        if now_seen.1 != self.seen.1 {
            self.free_run_next = now;
        }
        if now_seen.0 != self.seen.0
            && let Some(g) = &mut self.gcs
        {
            g.gcs.disarm();
        }
        self.seen = now_seen;
    }

    /// One datagram from the ground station at `peer`.
    pub fn gcs_receive(&mut self, now: Duration, bytes: &[u8], peer: SocketAddr, out: &mut Outbox) {
        let flying = !self.protocol.manual_control();
        let Some(link) = &mut self.gcs else {
            return;
        };
        let world = self.plant.world_mut();
        let id = link.gcs.system_id();
        // the plant's clock for a new stream's window: the wall clock, or the last sent
        let local = match &link.signing {
            Some((signer, _)) => signing::wall_timestamp().max(signer.last()),
            None => 0,
        };
        let protocol = &mut self.protocol;
        codec::decode_datagram_frames(bytes, &mut link.codec, |frame, decoded| {
            if let Some((_, check)) = &mut link.signing {
                let verdict = check.check(frame, local);
                if verdict != Verdict::Accepted {
                    check.report(peer, verdict);
                    return;
                }
            }
            // only what the signature check let through goes on to a relaying link
            let message = decoded.as_ref().map(|(_, m)| m);
            protocol.relay_from_gcs(frame, message, id, &mut out.autopilot);
            let Some((h, m)) = decoded else {
                return;
            };
            if !params::on_message(world, id, &m, &mut link.params, &mut link.messages) {
                link.gcs.on_message(now, &h, &m, flying, &mut link.messages);
            }
        });
        link.flush(&mut out.gcs);
    }

    /// Count datagrams (messages) the transport could not send.
    pub fn count_send_errors(&mut self, n: u64) {
        self.send_errors += n;
    }

    /// The earliest wall time at which [`Host::poll`] has something to do.
    pub fn next_deadline(&self) -> Duration {
        let mut t = self.protocol.next_deadline();
        if let Some(g) = &self.gcs {
            if self.protocol.manual_control() {
                t = t.min(self.free_run_next);
            }
            t = t.min(g.gcs.next_deadline());
        }
        if self.status.period.is_some() {
            t = t.min(self.status.next);
        }
        t
    }

    /// Do what is due at `now`: the protocol's step or a free-run step, telemetry, the
    /// status line.
    pub fn poll(&mut self, now: Duration, out: &mut Outbox) {
        self.protocol.poll(now, &mut self.plant, &mut out.autopilot);
        self.protocol.relay_to_gcs(&mut out.gcs);
        self.after_protocol(now);
        if self.protocol.manual_control()
            && let Some(g) = &self.gcs
            && now >= self.free_run_next
        {
            let (channels, armed) = g.gcs.manual_channels(now);
            self.plant.step(&channels, armed);
            self.free_run_steps += 1;
            let world = self.plant.world();
            let period = Speed::of(world).freewheel_period(world.dt_s());
            self.free_run_next = pace(self.free_run_next, period, now);
        }
        let armed = self.armed();
        let mut health = self.protocol.health();
        if let Some(g) = &mut self.gcs {
            health.frames += g.codec.frames;
            health.errors += g.errors();
            g.gcs
                .telemetry(now, self.plant.world(), armed, health, &mut g.messages);
            g.flush(&mut out.gcs);
        }
        if let Some(period) = self.status.period
            && now >= self.status.next
        {
            let s = &mut self.status;
            s.next = (s.next + period).max(now);
            let (t0, steps0) = s.mark;
            let steps = self.plant.total_steps();
            let wall = now.saturating_sub(t0).as_secs_f64();
            if wall > 0.0 {
                s.real_time_factor = (steps - steps0) as f64 * self.plant.world().dt_s() / wall;
            }
            s.mark = (now, steps);
            out.status = Some(self.status_line());
        }
    }

    /// Whether the motors are armed: by the autopilot, or by the GCS while it may fly.
    pub fn armed(&self) -> bool {
        if self.protocol.manual_control() {
            self.gcs.as_ref().is_some_and(|g| g.gcs.armed())
        } else {
            self.protocol.armed()
        }
    }

    /// Flush the log (at shutdown).
    pub fn finish(&mut self) {
        self.plant.finish();
    }

    /// Everything counted so far.
    pub fn stats(&self) -> LinkStats {
        let p = &self.plant;
        LinkStats {
            sessions: p.sessions(),
            disconnects: p.disconnects(),
            armed: self.armed(),
            total_steps: p.total_steps(),
            sim_time_s: p.world().time_s(),
            real_time_factor: self.status.real_time_factor,
            log_rows: p.log_rows(),
            send_errors: self.send_errors,
            controls: p.controls(),
            gcs: self
                .gcs
                .as_ref()
                .map(|g| g.gcs.counters)
                .unwrap_or_default(),
            params: self.gcs.as_ref().map(|g| g.params).unwrap_or_default(),
            gcs_codec: self.gcs.as_ref().map(|g| g.codec).unwrap_or_default(),
            gcs_signing: self
                .gcs
                .as_ref()
                .map(|g| g.signing_counters())
                .unwrap_or_default(),
            free_run_steps: self.free_run_steps,
            autopilot: P::gathered(self.protocol.stats()),
        }
    }

    /// The once-a-second status line: simulated time, real-time factor, who drives, the
    /// protocol's figures, the GCS's dropped frames, the rejected controls, the last
    /// parameter change.
    pub fn status_line(&self) -> String {
        let world = self.plant.world();
        let status = self.protocol.status(&self.plant);
        let who = match &self.gcs {
            Some(_) if self.protocol.manual_control() => "no autopilot, GCS free-run",
            _ => status.who.as_str(),
        };
        let gcs = match &self.gcs {
            Some(g) if g.signing.is_some() => {
                let c = g.signing_counters();
                format!(
                    " | drops gcs {} (unsigned {}, bad signature {}, replayed {}, stale {}) \
                     | signed accepted {}",
                    g.errors(),
                    c.unsigned,
                    c.bad_signature,
                    c.replayed,
                    c.stale + c.too_many_streams,
                    c.accepted
                )
            }
            Some(g) => format!(" | drops gcs {}", g.errors()),
            None => String::new(),
        };
        let last_param = match world.param_changes().last() {
            Some(c) => format!(
                " | last param {}={} at {:.2} s ({})",
                c.param.name(),
                c.value,
                c.t_s,
                c.source
            ),
            None => String::new(),
        };
        format!(
            "sixdof: t {:.2} s | {:.2}x real time | {who}{}{} | {}{gcs} | bad controls {}{last_param}",
            world.time_s(),
            self.status.real_time_factor,
            if self.armed() { ", ARMED" } else { "" },
            if world.held() {
                ", held in the air until armed"
            } else {
                ""
            },
            status.figures,
            self.plant.controls().total(),
        )
    }
}
