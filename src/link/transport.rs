//! The sockets: thin. They only move bytes: what arrives goes to the [`Host`] (and through it
//! to the link's [`super::protocol::Protocol`]), what lands in the host's [`Outbox`] goes out; the timing
//! decisions are the host's ([`Host::next_deadline`]). Three kinds of autopilot socket, one
//! per way a simulator protocol connects:
//!
//! * TCP server (`px4-tcp`, PX4's default): the plant listens on `BIND:4560+N`; PX4
//!   connects as the client. One autopilot at a time (a second connection waits in the
//!   backlog, as with Gazebo), `TCP_NODELAY` on the accepted socket, what the host has to
//!   send after each read or poll in one write.
//! * UDP to a peer (`px4-udp`, `simulator_mavlink start -u`): PX4 binds `14560+N` and waits
//!   for the first datagram; the plant sends from an ephemeral port on `BIND` to
//!   `HOST:14560+N` (HOST = BIND, or 127.0.0.1 when BIND is unspecified) and takes PX4's
//!   replies on that socket. There is no connection: the protocol's session starts with
//!   the transport.
//! * UDP server (`ardupilot-json`, ArduPilot's `--model JSON`): one socket on
//!   `BIND:9002+10N`; each reply goes to the source of the datagram it answers.
//!
//! The ground station (any link): one UDP socket on `BIND:0`, telemetry to the `--gcs`
//! address, messages accepted from any sender.
//!
//! One current-thread tokio runtime runs it all; the physics step happens inline, between
//! socket events (it takes microseconds). A new protocol adds its [`LinkKind`], its port
//! and, if none of the three fits, its socket kind here.
//!
//! May use: the rest of [`crate::link`] (the host).

use super::host::{Host, Hosted, LinkStats, Outbox};
use std::io;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream, UdpSocket};
use tokio::sync::watch;
use tokio::time::Instant;

/// PX4's simulator TCP port for instance 0 (`px4-rc.mavlinksim`: 4560 + instance).
pub const PX4_TCP_PORT_BASE: u16 = 4560;
/// PX4's simulator UDP port for instance 0 (`SimulatorMavlink.hpp`: `_port{14560}`).
pub const PX4_UDP_PORT_BASE: u16 = 14560;
/// ArduPilot's JSON physics port for instance 0 (`SITL_cmdline.cpp` `--sim-port-out`,
/// `SIM_OUT_PORT` 9002).
pub const ARDUPILOT_JSON_PORT_BASE: u16 = 9002;
/// ArduPilot moves its ports by this much per instance (`-I N`).
pub const ARDUPILOT_INSTANCE_STRIDE: u16 = 10;
/// Datagrams taken from a socket per wake-up.
const RECV_BATCH: usize = 64;
/// How often the shared statistics are refreshed (a lock and a copy of ~400 bytes).
const STATS_PERIOD: Duration = Duration::from_millis(1);

/// Which autopilot transport.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LinkKind {
    /// PX4's default: the plant is the TCP server on 4560 + instance.
    #[default]
    Px4Tcp,
    /// PX4 binds UDP 14560 + instance; the plant sends to it.
    Px4Udp,
    /// ArduPilot's JSON back end: the plant binds UDP 9002 + 10 x instance and answers
    /// every servo packet to its source.
    ArduPilotJson,
}

impl std::str::FromStr for LinkKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "px4-tcp" => Ok(LinkKind::Px4Tcp),
            "px4-udp" => Ok(LinkKind::Px4Udp),
            "ardupilot-json" => Ok(LinkKind::ArduPilotJson),
            _ => Err(format!(
                "expected px4-tcp, px4-udp or ardupilot-json, got `{s}`"
            )),
        }
    }
}

impl std::fmt::Display for LinkKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LinkKind::Px4Tcp => "px4-tcp",
            LinkKind::Px4Udp => "px4-udp",
            LinkKind::ArduPilotJson => "ardupilot-json",
        })
    }
}

/// The addresses a running plant uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Endpoints {
    /// The autopilot socket (PX4's or ArduPilot's): TCP, the listening address; UDP, the
    /// plant's own socket.
    pub px4_local: SocketAddr,
    /// UDP to a peer: where the plant sends (PX4's port). Otherwise None.
    pub px4_remote: Option<SocketAddr>,
    /// The plant's GCS socket and the GCS address.
    pub gcs_local: Option<SocketAddr>,
    pub gcs_remote: Option<SocketAddr>,
}

/// The autopilot's socket, by how its protocol connects (module documentation).
enum AutopilotSocket {
    TcpServer(std::net::TcpListener),
    UdpPeer {
        socket: std::net::UdpSocket,
        target: SocketAddr,
    },
    UdpServer(std::net::UdpSocket),
}

/// Sockets bound before the runtime starts (so that bind errors come back at once and a
/// client may connect as soon as [`bind`] returns).
pub struct BoundSockets {
    autopilot: AutopilotSocket,
    gcs: Option<(std::net::UdpSocket, SocketAddr)>,
    pub endpoints: Endpoints,
}

/// Bind the plant's sockets for `instance`.
pub fn bind(
    kind: LinkKind,
    bind_ip: IpAddr,
    instance: u16,
    gcs: Option<SocketAddr>,
) -> io::Result<BoundSockets> {
    let port_of = |base: u16| {
        base.checked_add(instance).ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("instance {instance} puts the port beyond 65535"),
            )
        })
    };
    let (autopilot, px4_local, px4_remote) = match kind {
        LinkKind::Px4Tcp => {
            let l = std::net::TcpListener::bind((bind_ip, port_of(PX4_TCP_PORT_BASE)?))?;
            l.set_nonblocking(true)?;
            let local = l.local_addr()?;
            (AutopilotSocket::TcpServer(l), local, None)
        }
        LinkKind::Px4Udp => {
            let s = std::net::UdpSocket::bind((bind_ip, 0))?;
            s.set_nonblocking(true)?;
            let host = if bind_ip.is_unspecified() {
                IpAddr::V4(Ipv4Addr::LOCALHOST)
            } else {
                bind_ip
            };
            let target = SocketAddr::new(host, port_of(PX4_UDP_PORT_BASE)?);
            let local = s.local_addr()?;
            (
                AutopilotSocket::UdpPeer { socket: s, target },
                local,
                Some(target),
            )
        }
        LinkKind::ArduPilotJson => {
            let s = std::net::UdpSocket::bind((bind_ip, ardupilot_port(instance)?))?;
            s.set_nonblocking(true)?;
            let local = s.local_addr()?;
            (AutopilotSocket::UdpServer(s), local, None)
        }
    };
    let gcs = match gcs {
        Some(remote) => {
            let local_ip = if remote.is_ipv6() && bind_ip.is_ipv4() {
                IpAddr::V6(std::net::Ipv6Addr::UNSPECIFIED)
            } else {
                bind_ip
            };
            let s = std::net::UdpSocket::bind((local_ip, 0))?;
            s.set_nonblocking(true)?;
            Some((s, remote))
        }
        None => None,
    };
    let endpoints = Endpoints {
        px4_local,
        px4_remote,
        gcs_local: match &gcs {
            Some((s, _)) => Some(s.local_addr()?),
            None => None,
        },
        gcs_remote: gcs.as_ref().map(|(_, r)| *r),
    };
    Ok(BoundSockets {
        autopilot,
        gcs,
        endpoints,
    })
}

/// ArduPilot's JSON port for `instance`: 9002 + 10 x instance.
pub fn ardupilot_port(instance: u16) -> io::Result<u16> {
    instance
        .checked_mul(ARDUPILOT_INSTANCE_STRIDE)
        .and_then(|o| ARDUPILOT_JSON_PORT_BASE.checked_add(o))
        .ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("instance {instance} puts the ArduPilot port 9002 + 10 x {instance} beyond 65535"),
            )
        })
}

async fn read_some(
    conn: &mut Option<(TcpStream, SocketAddr)>,
    buf: &mut [u8],
) -> io::Result<usize> {
    match conn {
        Some((s, _)) => s.read(buf).await,
        None => std::future::pending().await,
    }
}

async fn accept_if(
    listener: Option<&TcpListener>,
    enabled: bool,
) -> io::Result<(TcpStream, SocketAddr)> {
    match listener {
        Some(l) if enabled => l.accept().await,
        _ => std::future::pending().await,
    }
}

async fn recv_if(socket: Option<&UdpSocket>, buf: &mut [u8]) -> io::Result<(usize, SocketAddr)> {
    match socket {
        Some(s) => s.recv_from(buf).await,
        None => std::future::pending().await,
    }
}

/// The autopilot side of a running transport.
struct AutopilotIo {
    listener: Option<TcpListener>,
    /// The accepted TCP connection and its peer.
    conn: Option<(TcpStream, SocketAddr)>,
    udp: Option<UdpSocket>,
    /// UDP to a peer: where datagrams without an address go.
    target: Option<SocketAddr>,
}

impl AutopilotIo {
    /// Send what the host queued for the autopilot, then forget it. A failed write closes a
    /// TCP connection; every datagram (message) that could not go is counted.
    async fn flush<P: Hosted>(&mut self, t0: Instant, host: &mut Host<P>, out: &mut Outbox) {
        if out.autopilot.is_empty() {
            return;
        }
        if let Some((s, _)) = &mut self.conn {
            if let Err(e) = s.write_all(out.autopilot.bytes()).await {
                host.count_send_errors(out.autopilot.len() as u64);
                out.autopilot.clear();
                let reason = format!("write error: {e}");
                self.drop_connection(host, t0.elapsed(), &reason);
            }
        } else if let Some(s) = &self.udp {
            let mut errors = 0;
            for (d, to) in out.autopilot.iter() {
                match to.or(self.target) {
                    Some(to) if s.send_to(d, to).await.is_ok() => {}
                    _ => errors += 1,
                }
            }
            host.count_send_errors(errors);
        }
        out.autopilot.clear();
    }

    fn drop_connection<P: Hosted>(&mut self, host: &mut Host<P>, now: Duration, reason: &str) {
        self.conn = None;
        host.disconnected(now, reason);
    }
}

/// Run `host` on its sockets until `stop` turns true. Returns the final statistics.
/// `stats` is refreshed every millisecond; `print_status` prints the status line to stderr.
pub async fn serve<P: Hosted>(
    mut host: Host<P>,
    sockets: BoundSockets,
    mut stop: watch::Receiver<bool>,
    stats: Arc<Mutex<LinkStats>>,
    print_status: bool,
) -> io::Result<LinkStats> {
    let t0 = Instant::now();
    let endpoints = sockets.endpoints;
    let mut ap = match sockets.autopilot {
        AutopilotSocket::TcpServer(l) => {
            tracing::info!(
                "listening for the autopilot on tcp://{}",
                endpoints.px4_local
            );
            AutopilotIo {
                listener: Some(TcpListener::from_std(l)?),
                conn: None,
                udp: None,
                target: None,
            }
        }
        AutopilotSocket::UdpPeer { socket, target } => {
            tracing::info!(
                "sending to the autopilot on udp://{target} from {}",
                endpoints.px4_local
            );
            AutopilotIo {
                listener: None,
                conn: None,
                udp: Some(UdpSocket::from_std(socket)?),
                target: Some(target),
            }
        }
        AutopilotSocket::UdpServer(socket) => {
            tracing::info!(
                "listening for the autopilot on udp://{}, answering each datagram to its source",
                endpoints.px4_local
            );
            AutopilotIo {
                listener: None,
                conn: None,
                udp: Some(UdpSocket::from_std(socket)?),
                target: None,
            }
        }
    };
    let gcs = match sockets.gcs {
        Some((s, remote)) => Some((UdpSocket::from_std(s)?, remote)),
        None => None,
    };
    if let (Some(l), Some(r)) = (endpoints.gcs_local, endpoints.gcs_remote) {
        tracing::info!("ground station telemetry to udp://{r} from {l}");
    }

    let mut rx = vec![0u8; 65536];
    let mut urx = vec![0u8; 65536];
    let mut grx = vec![0u8; 65536];
    let mut out = Outbox::new();
    let mut next_stats = Duration::ZERO;
    host.start(t0.elapsed());

    let timer = tokio::time::sleep(Duration::ZERO);
    tokio::pin!(timer);
    let mut stats_dirty = false;
    loop {
        let mut deadline = host
            .next_deadline()
            .min(t0.elapsed() + Duration::from_secs(3600));
        if stats_dirty {
            deadline = deadline.min(next_stats);
        }
        timer.as_mut().reset(t0 + deadline);
        let accepting = ap.conn.is_none();
        tokio::select! {
            biased;
            r = stop.changed() => {
                if r.is_err() || *stop.borrow() {
                    break;
                }
            }
            r = read_some(&mut ap.conn, &mut rx) => {
                let now = t0.elapsed();
                match r {
                    Ok(0) => ap.drop_connection(&mut host, now, "connection closed by the autopilot"),
                    Ok(n) => {
                        if let Some((_, peer)) = ap.conn {
                            host.receive(now, &rx[..n], peer, &mut out);
                        }
                        ap.flush(t0, &mut host, &mut out).await;
                    }
                    Err(e) => {
                        let reason = format!("read error: {e}");
                        ap.drop_connection(&mut host, now, &reason);
                    }
                }
            }
            r = accept_if(ap.listener.as_ref(), accepting) => {
                match r {
                    Ok((s, peer)) => {
                        if let Err(e) = s.set_nodelay(true) {
                            tracing::warn!("cannot set TCP_NODELAY: {e}");
                        }
                        tracing::info!(%peer, "autopilot connected over TCP");
                        ap.conn = Some((s, peer));
                        host.connected(t0.elapsed());
                    }
                    Err(e) => {
                        tracing::warn!("accept failed: {e}");
                        tokio::time::sleep(Duration::from_millis(10)).await;
                    }
                }
            }
            r = recv_if(ap.udp.as_ref(), &mut urx) => {
                // take what else is queued (up to a batch) before going round the loop;
                // every datagram read is handled (none is read past the batch) and
                // answered before the next is read
                let mut first = Some(r);
                for _ in 0..RECV_BATCH {
                    let r = match (first.take(), &ap.udp) {
                        (Some(r), _) => r,
                        (None, Some(s)) => s.try_recv_from(&mut urx),
                        (None, None) => break,
                    };
                    match r {
                        Ok((n, peer)) => {
                            host.receive(t0.elapsed(), &urx[..n], peer, &mut out);
                            ap.flush(t0, &mut host, &mut out).await;
                        }
                        Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
                        Err(e) => {
                            tracing::debug!("receive error on the autopilot socket: {e}");
                            break;
                        }
                    }
                }
            }
            r = recv_if(gcs.as_ref().map(|(s, _)| s), &mut grx) => {
                let now = t0.elapsed();
                let mut first = Some(r);
                for _ in 0..RECV_BATCH {
                    let r = match (first.take(), &gcs) {
                        (Some(r), _) => r,
                        (None, Some((s, _))) => s.try_recv_from(&mut grx),
                        (None, None) => break,
                    };
                    let Ok((n, _peer)) = r else { break };
                    host.gcs_receive(now, &grx[..n], &mut out);
                }
            }
            _ = &mut timer => {}
        }

        let now = t0.elapsed();
        host.poll(now, &mut out);
        ap.flush(t0, &mut host, &mut out).await;
        if let Some((s, target)) = &gcs {
            let mut errors = 0;
            for (d, _) in out.gcs.iter() {
                if s.send_to(d, *target).await.is_err() {
                    errors += 1;
                }
            }
            host.count_send_errors(errors);
        }
        if let Some(line) = out.status.take()
            && print_status
        {
            eprintln!("{line}");
        }
        out.clear();

        if now >= next_stats {
            next_stats = now + STATS_PERIOD;
            stats_dirty = false;
            publish(&host, &stats);
        } else {
            stats_dirty = true;
        }
    }
    host.finish();
    publish(&host, &stats);
    Ok(host.stats())
}

fn publish<P: Hosted>(host: &Host<P>, stats: &Arc<Mutex<LinkStats>>) {
    let s = host.stats();
    match stats.lock() {
        Ok(mut g) => *g = s,
        Err(poisoned) => *poisoned.into_inner() = s,
    }
}
