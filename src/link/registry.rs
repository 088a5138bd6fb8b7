//! The autopilot protocols the plant speaks, one line each, as ArduPilot's SITL lists its
//! models in one table: the `--link` names ([`LinkKind`]), the statistics the host gathers
//! ([`AutopilotStats`]) and the start-up of each are generated from the list at the end of
//! this file. A protocol's own facts (its `--link` name, its socket, how it builds its world)
//! are in its module, as its [`Registered`] implementation.
//!
//! A new autopilot protocol is one module implementing [`super::Protocol`] and
//! [`Registered`], and its line in the list.
//!
//! May use: the rest of [`crate::link`] (the protocols, the host, the run configuration) and
//! [`crate::sim`] (the world a protocol builds).

use super::host::Hosted;
use super::{RunConfig, RunError};
use crate::sim::World;

/// How a protocol's autopilot connects (the transport binds it; ports are `base + stride x
/// instance`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SocketKind {
    /// The plant listens; the autopilot connects (PX4's default).
    TcpServer { base: u16, stride: u16 },
    /// The autopilot binds; the plant sends to it from an ephemeral port (PX4 `-u`).
    UdpPeer { base: u16, stride: u16 },
    /// The plant binds; each reply goes to the source of the datagram it answers
    /// (ArduPilot's JSON back end).
    UdpServer { base: u16, stride: u16 },
    /// A serial device (`--serial DEVICE --baud RATE`): a flight controller's USB or
    /// TELEM port, no port number.
    Serial,
}

/// What a protocol tells the registry about itself.
pub trait Registered: Hosted + Send + Sized + 'static {
    /// Its `--link` name.
    const NAME: &'static str;
    /// Its socket.
    const SOCKET: SocketKind;
    /// The protocol and the world it drives, for a run.
    fn for_run(cfg: &RunConfig) -> Result<(Self, World), RunError>;
}

/// Generates [`LinkKind`], [`AutopilotStats`] and the start-up dispatch from the list of
/// protocols.
macro_rules! protocols {
    ($($(#[$attr:meta])* $kind:ident => $protocol:ty),+ $(,)?) => {
        /// Which autopilot protocol (`--link`).
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
        pub enum LinkKind {
            $($(#[$attr])* $kind),+
        }

        impl LinkKind {
            /// Every protocol, in the list's order.
            pub const ALL: &'static [LinkKind] = &[$(LinkKind::$kind),+];

            /// Its `--link` name.
            pub fn name(self) -> &'static str {
                match self {
                    $(LinkKind::$kind => <$protocol as Registered>::NAME),+
                }
            }

            /// How its autopilot connects.
            pub fn socket(self) -> SocketKind {
                match self {
                    $(LinkKind::$kind => <$protocol as Registered>::SOCKET),+
                }
            }
        }

        /// A protocol's own statistics, by protocol.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub enum AutopilotStats {
            $($kind(<$protocol as super::Protocol>::Stats)),+
        }

        /// Build the protocol `cfg.link` names and its world, then hand both to `with`.
        pub(super) fn start<L: super::Launch>(
            cfg: &RunConfig,
            with: L,
            observer: Option<crate::sim::Observer>,
        ) -> Result<L::Output, RunError> {
            match cfg.link {
                $(LinkKind::$kind => {
                    let (protocol, world) = <$protocol as Registered>::for_run(cfg)?;
                    super::start_with(cfg, protocol, world, with, observer)
                }),+
            }
        }
    };
}

impl std::str::FromStr for LinkKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        LinkKind::ALL
            .iter()
            .copied()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = LinkKind::ALL.iter().map(|k| k.name()).collect();
                format!("expected one of {}, got `{s}`", names.join(", "))
            })
    }
}

impl std::fmt::Display for LinkKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

protocols! {
    /// PX4's default: the plant is the TCP server on 4560 + instance.
    #[default]
    Px4Tcp => super::px4::Px4Tcp,
    /// PX4 binds UDP 14560 + instance; the plant sends to it.
    Px4Udp => super::px4::Px4Udp,
    /// ArduPilot's JSON back end: the plant binds UDP 9002 + 10 x instance and answers
    /// every servo packet to its source.
    ArduPilotJson => super::ardupilot::ArduPilotLink,
    /// PX4 on a flight controller (HITL): the serial device of `--serial`, real time.
    Px4Serial => super::px4::Px4Serial,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every listed protocol is found by its `--link` name, and no two share a name or a
    /// port of instance 0 (a serial link has none).
    #[test]
    fn every_protocol_is_found_by_its_name_and_has_its_own_port() {
        for k in LinkKind::ALL {
            assert_eq!(k.name().parse::<LinkKind>(), Ok(*k));
        }
        let names: std::collections::BTreeSet<&str> =
            LinkKind::ALL.iter().map(|k| k.name()).collect();
        assert_eq!(names.len(), LinkKind::ALL.len());
        let base = |k: &LinkKind| match k.socket() {
            SocketKind::TcpServer { base, .. }
            | SocketKind::UdpPeer { base, .. }
            | SocketKind::UdpServer { base, .. } => Some(base),
            SocketKind::Serial => None,
        };
        let with_port: Vec<u16> = LinkKind::ALL.iter().filter_map(base).collect();
        let ports: std::collections::BTreeSet<u16> = with_port.iter().copied().collect();
        assert_eq!(ports.len(), with_port.len());
        assert!(
            "mavlink-hil"
                .parse::<LinkKind>()
                .unwrap_err()
                .contains("px4-tcp")
        );
    }
}
