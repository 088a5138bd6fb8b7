//! What an autopilot protocol is to the link host: the [`Protocol`] trait, the
//! [`Datagrams`] its replies are written into, and its part of the status line
//! ([`Status`]).
//!
//! May use: the rest of [`crate::link`] (the plant, the link health).
//!
//! A protocol owns its wire format and its lockstep: it turns the bytes the transport
//! received into steps of the [`Plant`] and reply bytes, and says when it next has
//! something to do. The host ([`super::host`]) owns everything else: the world's log and
//! counts (through the [`Plant`]), the ground station, the status line, the statistics.
//! The transport ([`super::transport`]) only moves bytes. Implementations:
//! [`super::px4::Px4Tcp`], [`super::px4::Px4Udp`], [`super::px4::Px4Serial`] (HITL, which
//! also relays MAVLink between the flight controller and the ground station),
//! [`super::ardupilot::ArduPilotLink`].
//!
//! Pure: the caller passes the wall time `now` (a [`Duration`] since an epoch of its
//! choice); nothing here touches a socket or a clock.

use super::gcs::LinkHealth;
use super::plant::Plant;
use mavlink::dialects::common::MavMessage;
use std::net::SocketAddr;
use std::time::Duration;

/// An autopilot protocol (module documentation). Every method that may step the world
/// takes the [`Plant`]; replies are appended to `out`.
pub trait Protocol {
    /// The transport is up, before anything was received. A connectionless link, whose
    /// autopilot may be talking already, starts its session here.
    fn start(&mut self, _now: Duration, _plant: &mut Plant) {}

    /// A stream transport's autopilot connected.
    fn connected(&mut self, _now: Duration, _plant: &mut Plant) {}

    /// A stream transport's autopilot went away (`reason` for the log).
    fn disconnected(&mut self, _now: Duration, _reason: &str, _plant: &mut Plant) {}

    /// Bytes from the autopilot at `now`: one read of a stream, or one datagram from
    /// `peer`.
    fn receive(
        &mut self,
        now: Duration,
        bytes: &[u8],
        peer: SocketAddr,
        plant: &mut Plant,
        out: &mut Datagrams,
    );

    /// Do what is due at `now` (a paced step, a step after the lockstep timeout, ...).
    fn poll(&mut self, now: Duration, plant: &mut Plant, out: &mut Datagrams);

    /// The autopilot's own MAVLink for the ground station, gathered since the last call:
    /// a relaying link (HITL passes the flight controller's telemetry on, as jMAVSim does)
    /// appends it to `out`, one frame per datagram. Others have none.
    fn relay_to_gcs(&mut self, _out: &mut Datagrams) {}

    /// One frame from the ground station: `frame` its bytes (checksum verified), `message`
    /// its message when the dialect decodes it, `plant_id` the plant's own system id (what
    /// is addressed to it stays with the plant). A relaying link appends what goes on to
    /// the autopilot to `out`; others relay nothing.
    fn relay_from_gcs(
        &mut self,
        _frame: &[u8],
        _message: Option<&MavMessage>,
        _plant_id: u8,
        _out: &mut Datagrams,
    ) {
    }

    /// The earliest wall time at which [`Protocol::poll`] has something to do
    /// (`Duration::MAX`: nothing until bytes arrive).
    fn next_deadline(&self) -> Duration;

    /// Whether a ground station may fly the world now: no autopilot drives it.
    fn manual_control(&self) -> bool;

    /// Whether the autopilot's last outputs were armed.
    fn armed(&self) -> bool;

    /// Good frames and errors on the autopilot link (for the ground station's SYS_STATUS).
    fn health(&self) -> LinkHealth;

    /// The protocol's own statistics type (the host gathers every protocol's into its
    /// `AutopilotStats`).
    type Stats;

    /// What the protocol counted, over all sessions.
    fn stats(&self) -> Self::Stats;

    /// Its part of the once-a-second status line.
    fn status(&self, plant: &Plant) -> Status;
}

/// A protocol's part of the status line: who drives the world and the protocol's figures.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Status {
    /// E.g. "PX4 lockstep", "waiting for ArduPilot (--model JSON)".
    pub who: String,
    /// `|`-separated figures, e.g. "lockstep timeouts 0 stale 0".
    pub figures: String,
}

/// Outgoing bytes cut into datagrams (one MAVLink message, one JSON reply), each for the
/// transport's own peer or for a given address. A stream transport writes them all at once
/// ([`Datagrams::bytes`]). The buffers are kept between uses: after warm-up pushing
/// allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct Datagrams {
    bytes: Vec<u8>,
    /// End offset and address of each datagram.
    ends: Vec<(usize, Option<SocketAddr>)>,
}

impl Datagrams {
    pub fn new() -> Datagrams {
        Datagrams {
            bytes: Vec::with_capacity(4096),
            ends: Vec::with_capacity(16),
        }
    }

    /// Append one datagram written by `write`, for `to` (None: the transport's peer).
    pub fn push(&mut self, to: Option<SocketAddr>, write: impl FnOnce(&mut Vec<u8>)) {
        write(&mut self.bytes);
        self.ends.push((self.bytes.len(), to));
    }

    /// Every byte, in order (what a stream sends).
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// The datagrams, in order, with their addresses.
    pub fn iter(&self) -> impl Iterator<Item = (&[u8], Option<SocketAddr>)> {
        let mut start = 0;
        self.ends.iter().map(move |&(end, to)| {
            let d = &self.bytes[start..end];
            start = end;
            (d, to)
        })
    }

    /// How many datagrams.
    pub fn len(&self) -> usize {
        self.ends.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ends.is_empty()
    }

    /// Forget the datagrams (keeping the buffers).
    pub fn clear(&mut self) {
        self.bytes.clear();
        self.ends.clear();
    }
}
