//! PX4's simulator protocol as the link host runs it: [`Px4Tcp`] (PX4's default, the plant
//! the TCP server) and [`Px4Udp`] (`simulator_mavlink start -u`), each a
//! [`Protocol`] around the [`Px4Session`] of the connected autopilot.
//!
//! * A TCP connection is a session: its start resets the world to home (a new log file),
//!   its end resets it again and waits for the next. Bytes arrive as a stream
//!   ([`StreamDecoder`]: frames may span reads).
//! * UDP has no connection: the session starts with the transport, each datagram stands
//!   alone ([`codec::decode_datagram`]), and [`UDP_PEER_TIMEOUT`] of silence after the
//!   lockstep began counts as a disconnect (back to home, a new freewheeling session).
//!
//! Every message of a step is encoded (MAVLink 2, system 1, component 200) into its own
//! datagram of the host's outbox; a stream sends them in one write.
//!
//! May use: its session ([`super`]), the rest of [`crate::link`] (the codec, the plant, the
//! protocol trait, the registry) and [`crate::sim`] (the world it drives).

use super::{Phase, Px4Counters, Px4Session};
use crate::link::codec::{self, CodecCounters, Encoder, StreamDecoder};
use crate::link::gcs::LinkHealth;
use crate::link::host::Hosted;
use crate::link::plant::Plant;
use crate::link::protocol::{Datagrams, Protocol, Status};
use crate::link::registry::{AutopilotStats, Registered, SocketKind};
use crate::link::transport::{PX4_TCP_PORT_BASE, PX4_UDP_PORT_BASE, px4_udp_port};
use crate::link::{RunConfig, RunError, world_for};
use crate::sim::World;
use mavlink::MavHeader;
use mavlink::dialects::common::MavMessage;
use std::net::SocketAddr;
use std::time::Duration;

/// Silence after which a UDP autopilot counts as gone.
pub const UDP_PEER_TIMEOUT: Duration = Duration::from_secs(3);
/// System and component id on the PX4 link (Gazebo-classic's mavlink_interface sends as
/// 1/200; PX4 does not check them).
pub const PX4_LINK_SYSTEM_ID: u8 = 1;
pub const PX4_LINK_COMPONENT_ID: u8 = 200;

/// A snapshot of the PX4 link.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Px4Stats {
    /// Whether an autopilot is connected now, and its phase.
    pub phase: Option<Phase>,
    /// The sessions' counters, summed over all sessions.
    pub counters: Px4Counters,
    /// The decoder's counters, over all connections.
    pub codec: CodecCounters,
}

/// What both transports share: the session of the connected autopilot, the counters of
/// the ended ones, the encoder and a reused message buffer.
#[derive(Debug)]
struct Px4Link {
    session: Option<Px4Session>,
    totals: Px4Counters,
    encoder: Encoder,
    messages: Vec<MavMessage>,
}

impl Px4Link {
    fn new() -> Px4Link {
        Px4Link {
            session: None,
            totals: Px4Counters::default(),
            encoder: Encoder::new(PX4_LINK_SYSTEM_ID, PX4_LINK_COMPONENT_ID),
            messages: Vec::with_capacity(16),
        }
    }

    /// An autopilot connected at `now`: back to home, a new session (its first sensor
    /// message goes out on the next poll).
    fn connect(&mut self, now: Duration, plant: &mut Plant) {
        if let Some(s) = self.session.take() {
            self.totals.add(&s.counters);
        }
        plant.reset();
        plant.begin_session();
        self.session = Some(Px4Session::new(plant, now));
    }

    /// The autopilot went away: log it, back to home, wait for the next one.
    fn disconnect(&mut self, reason: &str, plant: &mut Plant) {
        let Some(s) = self.session.take() else {
            return;
        };
        plant.end_session();
        tracing::warn!(
            reason,
            sim_time_s = plant.world().time_s(),
            steps = s.counters.sensors_sent,
            lockstep_timeouts = s.counters.lockstep_timeouts,
            "autopilot disconnected: back to home, waiting for the next connection"
        );
        self.totals.add(&s.counters);
        plant.reset();
    }

    fn on_message(
        &mut self,
        now: Duration,
        header: &MavHeader,
        message: &MavMessage,
        plant: &mut Plant,
    ) {
        if let Some(s) = &mut self.session {
            s.on_message(plant, now, header, message, &mut self.messages);
        }
    }

    fn poll(&mut self, now: Duration, plant: &mut Plant, out: &mut Datagrams) {
        if let Some(s) = &mut self.session {
            s.poll(plant, now, &mut self.messages);
        }
        self.flush(out);
    }

    /// Encode the queued messages into `out`, one datagram each.
    fn flush(&mut self, out: &mut Datagrams) {
        for m in &self.messages {
            out.push(None, |b| {
                self.encoder.encode(m, b);
            });
        }
        self.messages.clear();
    }

    fn lockstep(&self) -> bool {
        self.session
            .as_ref()
            .is_some_and(|s| s.phase() == Phase::Lockstep)
    }

    fn next_deadline(&self) -> Duration {
        self.session
            .as_ref()
            .map_or(Duration::MAX, |s| s.next_deadline())
    }

    fn armed(&self) -> bool {
        self.session.as_ref().is_some_and(|s| s.armed())
    }

    fn stats(&self, codec: CodecCounters) -> Px4Stats {
        let mut counters = self.totals;
        if let Some(s) = &self.session {
            counters.add(&s.counters);
        }
        Px4Stats {
            phase: self.session.as_ref().map(|s| s.phase()),
            counters,
            codec,
        }
    }

    /// The status line's part; `unanswered`: the UDP port the plant sends to while PX4 has
    /// not answered yet.
    fn status(&self, plant: &Plant, codec: CodecCounters, unanswered: Option<u16>) -> Status {
        let s = self.stats(codec);
        let who = match (s.phase, unanswered) {
            (Some(_), Some(port)) => format!("sending to {port}, waiting for PX4"),
            (Some(Phase::Freewheel), None) => "PX4 connected, freewheeling".to_string(),
            (Some(Phase::Lockstep), None) => "PX4 lockstep".to_string(),
            (None, _) => "waiting for PX4".to_string(),
        };
        Status {
            who,
            figures: format!(
                "steps {} | lockstep timeouts {} stale {} | drops px4 {} | NaN out {}",
                plant.world().steps(),
                s.counters.lockstep_timeouts,
                s.counters.stale_actuators,
                codec.errors(),
                s.counters.non_finite_outputs,
            ),
        }
    }
}

/// The [`Protocol`] queries both transports answer alike: from the session, and from the
/// counts of their decoder (`self.codec()`).
macro_rules! px4_queries {
    () => {
        fn next_deadline(&self) -> Duration {
            self.link.next_deadline()
        }

        fn manual_control(&self) -> bool {
            self.link.session.is_none()
        }

        fn armed(&self) -> bool {
            self.link.armed()
        }

        fn health(&self) -> LinkHealth {
            let c = self.codec();
            LinkHealth {
                frames: c.frames,
                errors: c.errors(),
            }
        }

        type Stats = Px4Stats;

        fn stats(&self) -> Px4Stats {
            self.link.stats(self.codec())
        }

        fn status(&self, plant: &Plant) -> Status {
            self.link.status(plant, self.codec(), self.unanswered())
        }
    };
}

/// PX4 over TCP: the plant is the server on `4560 + N`, one connection at a time.
#[derive(Debug)]
pub struct Px4Tcp {
    link: Px4Link,
    decoder: StreamDecoder,
    /// The decoder's counters of the ended connections.
    codec_total: CodecCounters,
}

impl Default for Px4Tcp {
    fn default() -> Self {
        Px4Tcp::new()
    }
}

impl Px4Tcp {
    pub fn new() -> Px4Tcp {
        Px4Tcp {
            link: Px4Link::new(),
            decoder: StreamDecoder::new(),
            codec_total: CodecCounters::default(),
        }
    }

    /// The connected autopilot's session.
    pub fn session(&self) -> Option<&Px4Session> {
        self.link.session.as_ref()
    }

    fn codec(&self) -> CodecCounters {
        let mut c = self.codec_total;
        c.add(&self.decoder.counters);
        c
    }

    /// A TCP connection is PX4 answering.
    fn unanswered(&self) -> Option<u16> {
        None
    }
}

impl Hosted for Px4Tcp {
    fn gathered(stats: Px4Stats) -> AutopilotStats {
        AutopilotStats::Px4Tcp(stats)
    }
}

impl Registered for Px4Tcp {
    const NAME: &'static str = "px4-tcp";
    const SOCKET: SocketKind = SocketKind::TcpServer {
        base: PX4_TCP_PORT_BASE,
        stride: 1,
    };

    fn for_run(cfg: &RunConfig) -> Result<(Self, World), RunError> {
        Ok((Px4Tcp::new(), world_for(cfg)?))
    }
}

impl Protocol for Px4Tcp {
    fn connected(&mut self, now: Duration, plant: &mut Plant) {
        self.decoder.clear();
        self.link.connect(now, plant);
        tracing::info!(
            session = plant.sessions(),
            "PX4 connected: streaming HIL_SENSOR from home"
        );
    }

    fn disconnected(&mut self, _now: Duration, reason: &str, plant: &mut Plant) {
        self.codec_total.add(&self.decoder.counters);
        self.decoder.counters = CodecCounters::default();
        self.decoder.clear();
        self.link.disconnect(reason, plant);
    }

    fn receive(
        &mut self,
        now: Duration,
        bytes: &[u8],
        _peer: SocketAddr,
        plant: &mut Plant,
        out: &mut Datagrams,
    ) {
        let link = &mut self.link;
        self.decoder
            .push(bytes, |h, m| link.on_message(now, &h, &m, plant));
        link.flush(out);
    }

    fn poll(&mut self, now: Duration, plant: &mut Plant, out: &mut Datagrams) {
        self.link.poll(now, plant, out);
    }

    px4_queries!();
}

/// PX4 over UDP: PX4 binds `14560 + N`, the plant sends to it and takes its replies.
#[derive(Debug)]
pub struct Px4Udp {
    link: Px4Link,
    codec: CodecCounters,
    /// When the last datagram came.
    last_rx: Duration,
    /// PX4's port, where the plant sends.
    port: u16,
    /// Whether PX4 has answered this session with a MAVLink message (until then the plant
    /// only sends: nothing says PX4 is there).
    answered: bool,
}

impl Default for Px4Udp {
    fn default() -> Self {
        Px4Udp::new(PX4_UDP_PORT_BASE)
    }
}

impl Px4Udp {
    /// The protocol sending to PX4's UDP `port` (14560 + instance).
    pub fn new(port: u16) -> Px4Udp {
        Px4Udp {
            link: Px4Link::new(),
            codec: CodecCounters::default(),
            last_rx: Duration::ZERO,
            port,
            answered: false,
        }
    }

    /// Whether PX4 has answered this session.
    pub fn answered(&self) -> bool {
        self.answered
    }

    fn unanswered(&self) -> Option<u16> {
        (!self.answered).then_some(self.port)
    }

    /// A new session: sending, and waiting for PX4 to answer.
    fn begin(&mut self, now: Duration, plant: &mut Plant) {
        self.last_rx = now;
        self.answered = false;
        self.link.connect(now, plant);
        tracing::info!(
            session = plant.sessions(),
            "sending HIL_SENSOR to UDP port {}, waiting for PX4",
            self.port
        );
    }

    /// The autopilot's session (there is always one once started).
    pub fn session(&self) -> Option<&Px4Session> {
        self.link.session.as_ref()
    }

    fn codec(&self) -> CodecCounters {
        self.codec
    }
}

impl Hosted for Px4Udp {
    fn gathered(stats: Px4Stats) -> AutopilotStats {
        AutopilotStats::Px4Udp(stats)
    }
}

impl Registered for Px4Udp {
    const NAME: &'static str = "px4-udp";
    const SOCKET: SocketKind = SocketKind::UdpPeer {
        base: PX4_UDP_PORT_BASE,
        stride: 1,
    };

    fn for_run(cfg: &RunConfig) -> Result<(Self, World), RunError> {
        let port = px4_udp_port(cfg.instance)?;
        Ok((Px4Udp::new(port), world_for(cfg)?))
    }
}

impl Protocol for Px4Udp {
    fn start(&mut self, now: Duration, plant: &mut Plant) {
        self.begin(now, plant);
    }

    fn receive(
        &mut self,
        now: Duration,
        bytes: &[u8],
        peer: SocketAddr,
        plant: &mut Plant,
        out: &mut Datagrams,
    ) {
        self.last_rx = now;
        let link = &mut self.link;
        let mut messages = 0u32;
        codec::decode_datagram(bytes, &mut self.codec, |h, m| {
            messages += 1;
            link.on_message(now, &h, &m, plant)
        });
        link.flush(out);
        if messages > 0 && !self.answered {
            self.answered = true;
            tracing::info!(%peer, "PX4 answered: connected, streaming HIL_SENSOR from home");
        }
    }

    fn poll(&mut self, now: Duration, plant: &mut Plant, out: &mut Datagrams) {
        if self.link.lockstep() && now > self.last_rx + UDP_PEER_TIMEOUT {
            self.link
                .disconnect("no datagram from the autopilot for 3 s", plant);
            self.begin(now, plant);
        }
        self.link.poll(now, plant, out);
    }

    px4_queries!();
}
