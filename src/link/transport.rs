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
//! The ground station (any link): one UDP socket on `BIND:0` (`[::1]:0` or `[::]:0` for an
//! IPv6 ground station, [`gcs_local_ip`]), telemetry to the `--gcs` address, messages taken
//! from any sender (with `--gcs-key`, the host acts only on those signed with the key).
//!
//! One thread serves the autopilot on a blocking socket, so that a lockstep cycle is one
//! read and one write system call; the physics step happens inline, between them (it
//! takes microseconds). The read's timeout is the host's next deadline
//! ([`Host::next_deadline`]: the lockstep timeout, the freewheel pace, telemetry, the
//! status line), set in power-of-two steps so that it is changed only when the deadline
//! moves by a step, not every cycle; a read that times out is followed by the host's poll
//! as a message is. The ground-station socket is read on a thread of its own, which hands
//! each datagram over a channel: the serving thread takes them (without a system call)
//! between steps, and its read timeout is capped at [`GCS_LATENCY`] while a GCS is
//! configured, so a GCS message waits at most that long when nothing else happens. The TCP
//! listener is polled while no autopilot is connected. A protocol names its socket kind
//! and port in its [`super::registry::Registered`] facts; a new kind of socket would be
//! added here.
//!
//! May use: the rest of [`crate::link`] (the host).

use super::host::{Host, Hosted, LinkStats, Outbox};
use super::registry::{LinkKind, SocketKind};
use std::io::{self, Read, Write};
use std::net::{IpAddr, Ipv4Addr, SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};
use tokio::sync::watch;

/// PX4's simulator TCP port for instance 0 (`px4-rc.mavlinksim`: 4560 + instance).
pub const PX4_TCP_PORT_BASE: u16 = 4560;
/// PX4's simulator UDP port for instance 0 (`SimulatorMavlink.hpp`: `_port{14560}`).
pub const PX4_UDP_PORT_BASE: u16 = 14560;
/// ArduPilot's JSON physics port for instance 0 (`SITL_cmdline.cpp` `--sim-port-out`,
/// `SIM_OUT_PORT` 9002).
pub const ARDUPILOT_JSON_PORT_BASE: u16 = 9002;
/// ArduPilot moves its ports by this much per instance (`-I N`).
pub const ARDUPILOT_INSTANCE_STRIDE: u16 = 10;
/// The longest a blocking read waits before the serving thread looks at the stop signal
/// and the statistics again.
const MAX_WAIT: Duration = Duration::from_millis(50);
/// The longest a GCS datagram waits for the serving thread when nothing else happens.
pub const GCS_LATENCY: Duration = Duration::from_millis(5);
/// The shortest read timeout (a nearer deadline is polled for without waiting).
const MIN_WAIT: Duration = Duration::from_micros(50);
/// Ground-station datagrams queued between steps; beyond it more are dropped uncounted, as
/// a full socket buffer drops them.
const GCS_QUEUE: usize = 256;
/// How often the shared statistics are refreshed (a lock and a copy of ~400 bytes).
const STATS_PERIOD: Duration = Duration::from_millis(1);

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
    let (autopilot, px4_local, px4_remote) = match kind.socket() {
        SocketKind::TcpServer { base, stride } => {
            let p = port(kind, base, stride, instance)?;
            let l = std::net::TcpListener::bind((bind_ip, p))
                .map_err(|e| in_use(e, "TCP", SocketAddr::new(bind_ip, p), kind, instance))?;
            l.set_nonblocking(true)?;
            let local = l.local_addr()?;
            (AutopilotSocket::TcpServer(l), local, None)
        }
        SocketKind::UdpPeer { base, stride } => {
            let s = std::net::UdpSocket::bind((bind_ip, 0))?;
            s.set_nonblocking(true)?;
            let host = if bind_ip.is_unspecified() {
                IpAddr::V4(Ipv4Addr::LOCALHOST)
            } else {
                bind_ip
            };
            let target = SocketAddr::new(host, port(kind, base, stride, instance)?);
            let local = s.local_addr()?;
            (
                AutopilotSocket::UdpPeer { socket: s, target },
                local,
                Some(target),
            )
        }
        SocketKind::UdpServer { base, stride } => {
            let p = port(kind, base, stride, instance)?;
            let s = std::net::UdpSocket::bind((bind_ip, p))
                .map_err(|e| in_use(e, "UDP", SocketAddr::new(bind_ip, p), kind, instance))?;
            s.set_nonblocking(true)?;
            let local = s.local_addr()?;
            (AutopilotSocket::UdpServer(s), local, None)
        }
    };
    let gcs = match gcs {
        Some(remote) => {
            let s = std::net::UdpSocket::bind((gcs_local_ip(bind_ip, remote), 0))?;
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

/// The address the ground-station socket binds to talk to `remote`: `bind_ip`, or for an
/// IPv6 ground station with an IPv4 `bind_ip` its IPv6 counterpart: ::1 for 127.0.0.1,
/// else the unspecified address `::` (every interface).
pub fn gcs_local_ip(bind_ip: IpAddr, remote: SocketAddr) -> IpAddr {
    match bind_ip {
        IpAddr::V4(ip) if remote.is_ipv6() => IpAddr::V6(if ip == Ipv4Addr::LOCALHOST {
            std::net::Ipv6Addr::LOCALHOST
        } else {
            std::net::Ipv6Addr::UNSPECIFIED
        }),
        _ => bind_ip,
    }
}

/// A bind error of the autopilot socket that says which protocol, address and port, and,
/// when another process holds the port, what to do: another `--instance`, with the
/// autopilot's matching one.
fn in_use(e: io::Error, proto: &str, addr: SocketAddr, kind: LinkKind, instance: u16) -> io::Error {
    let why = if e.kind() == io::ErrorKind::AddrInUse {
        let (formula, autopilot) = match kind {
            LinkKind::ArduPilotJson => ("9002+10N", "ArduPilot's -I N"),
            _ => ("4560+N", "PX4's px4 -i N"),
        };
        format!(
            "is already in use (another plant or simulator holds it): start this one as \
             another instance, --instance N (port {formula}), and the autopilot with \
             {autopilot}"
        )
    } else {
        format!("cannot be bound: {e}")
    };
    io::Error::new(
        e.kind(),
        format!("{proto} {addr} ({kind}, instance {instance}) {why}"),
    )
}

/// The port of `kind` for `instance`: `base + stride x instance`, or an error naming it
/// when that is beyond 65535.
fn port(kind: LinkKind, base: u16, stride: u16, instance: u16) -> io::Result<u16> {
    instance
        .checked_mul(stride)
        .and_then(|o| base.checked_add(o))
        .ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "instance {instance} puts the {kind} port {base} + {stride} x {instance} \
                     beyond 65535"
                ),
            )
        })
}

/// PX4's simulator UDP port for `instance`: 14560 + instance (`simulator_mavlink start -u`).
pub fn px4_udp_port(instance: u16) -> io::Result<u16> {
    port(LinkKind::Px4Udp, PX4_UDP_PORT_BASE, 1, instance)
}

/// ArduPilot's JSON port for `instance`: 9002 + 10 x instance.
pub fn ardupilot_port(instance: u16) -> io::Result<u16> {
    port(
        LinkKind::ArduPilotJson,
        ARDUPILOT_JSON_PORT_BASE,
        ARDUPILOT_INSTANCE_STRIDE,
        instance,
    )
}

/// The autopilot side of a running transport.
struct AutopilotIo {
    listener: Option<TcpListener>,
    /// The accepted TCP connection and its peer.
    conn: Option<(TcpStream, SocketAddr)>,
    udp: Option<UdpSocket>,
    /// UDP to a peer: where datagrams without an address go.
    target: Option<SocketAddr>,
    /// The read timeout the reading socket has now.
    timeout: Option<Duration>,
    /// Whether the last wait timed out: only then is a short timeout made longer (while
    /// messages flow, a shorter one than needed costs nothing and a change costs a call).
    idle: bool,
}

/// What one wait on the autopilot socket brought.
enum Event {
    /// Bytes (a read, or a datagram) from a peer, in the receive buffer.
    Bytes(usize, SocketAddr),
    Accepted(TcpStream, SocketAddr),
    Closed(String),
    /// Nothing before the timeout.
    Idle,
}

/// Whether a socket whose read timeout is `now` needs `step` set.
fn needs(now: Option<Duration>, step: Duration, idle: bool) -> bool {
    match now {
        None => true,
        Some(t) => t > step || (idle && t < step),
    }
}

/// The read timeout for a wait of `wait`: the largest power-of-two multiple of
/// [`MIN_WAIT`] not beyond it, so that it is the same from cycle to cycle while the
/// deadline is far and shorter, never longer, than the wait.
fn timeout_step(wait: Duration) -> Duration {
    let ratio = (wait.as_nanos() / MIN_WAIT.as_nanos()).max(1) as u64;
    let step = 1u64 << (63 - ratio.leading_zeros());
    MIN_WAIT * step as u32
}

impl AutopilotIo {
    /// Wait at most about `wait` for the autopilot: one blocking read (TCP, UDP), or, while
    /// no TCP autopilot is connected, a look at the listener and a sleep.
    fn wait(&mut self, wait: Duration, buf: &mut [u8]) -> Event {
        let step = timeout_step(wait);
        if let Some((s, peer)) = &mut self.conn {
            if needs(self.timeout, step, self.idle) {
                if let Err(e) = s.set_read_timeout(Some(step)) {
                    return Event::Closed(format!("cannot set the read timeout: {e}"));
                }
                self.timeout = Some(step);
            }
            let r = s.read(buf);
            self.idle = matches!(&r, Err(e) if is_timeout(e));
            return match r {
                Ok(0) => Event::Closed("connection closed by the autopilot".into()),
                Ok(n) => Event::Bytes(n, *peer),
                Err(e) if is_timeout(&e) => Event::Idle,
                Err(e) => Event::Closed(format!("read error: {e}")),
            };
        }
        if let Some(l) = &self.listener {
            return match l.accept() {
                Ok((s, peer)) => Event::Accepted(s, peer),
                Err(e) => {
                    if !is_timeout(&e) {
                        tracing::warn!("accept failed: {e}");
                    }
                    std::thread::sleep(step.min(Duration::from_millis(10)));
                    Event::Idle
                }
            };
        }
        if let Some(s) = &self.udp {
            if needs(self.timeout, step, self.idle) {
                if let Err(e) = s.set_read_timeout(Some(step)) {
                    tracing::warn!("cannot set the read timeout: {e}");
                    std::thread::sleep(step);
                    return Event::Idle;
                }
                self.timeout = Some(step);
            }
            let r = s.recv_from(buf);
            self.idle = r.is_err();
            return match r {
                Ok((n, peer)) => Event::Bytes(n, peer),
                Err(e) => {
                    if !is_timeout(&e) {
                        tracing::debug!("receive error on the autopilot socket: {e}");
                    }
                    Event::Idle
                }
            };
        }
        std::thread::sleep(step);
        Event::Idle
    }

    /// Send what the host queued for the autopilot, then forget it. A failed write closes a
    /// TCP connection; every datagram (message) that could not go is counted.
    fn flush<P: Hosted>(&mut self, t0: Instant, host: &mut Host<P>, out: &mut Outbox) {
        if out.autopilot.is_empty() {
            return;
        }
        if let Some((s, _)) = &mut self.conn {
            if let Err(e) = s.write_all(out.autopilot.bytes()) {
                host.count_send_errors(out.autopilot.len() as u64);
                out.autopilot.clear();
                let reason = format!("write error: {e}");
                self.drop_connection(host, t0.elapsed(), &reason);
            }
        } else if let Some(s) = &self.udp {
            let mut errors = 0;
            for (d, to) in out.autopilot.iter() {
                match to.or(self.target) {
                    Some(to) if s.send_to(d, to).is_ok() => {}
                    _ => errors += 1,
                }
            }
            host.count_send_errors(errors);
        }
        out.autopilot.clear();
    }

    fn drop_connection<P: Hosted>(&mut self, host: &mut Host<P>, now: Duration, reason: &str) {
        self.conn = None;
        self.timeout = None;
        host.disconnected(now, reason);
    }
}

/// A timed-out blocking read (Linux: EAGAIN; others: ETIMEDOUT).
fn is_timeout(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
    )
}

/// The ground station's reading thread: every datagram and its source into `queue` until
/// `done`.
fn gcs_reader(
    socket: UdpSocket,
    queue: mpsc::SyncSender<(Vec<u8>, SocketAddr)>,
    done: Arc<AtomicBool>,
) -> io::Result<std::thread::JoinHandle<()>> {
    socket.set_read_timeout(Some(MAX_WAIT))?;
    std::thread::Builder::new()
        .name("sixdof-gcs".into())
        .spawn(move || {
            let mut buf = vec![0u8; 65536];
            while !done.load(Ordering::Relaxed) {
                match socket.recv_from(&mut buf) {
                    Ok((n, peer)) => {
                        // a full queue drops the datagram, as a full socket buffer would
                        if let Err(mpsc::TrySendError::Disconnected(_)) =
                            queue.try_send((buf[..n].to_vec(), peer))
                        {
                            break;
                        }
                    }
                    Err(e) if is_timeout(&e) => {}
                    Err(e) => {
                        tracing::debug!("receive error on the GCS socket: {e}");
                        std::thread::sleep(Duration::from_millis(1));
                    }
                }
            }
        })
}

/// Run `host` on its sockets until `stop` turns true (looked at at least every
/// [`MAX_WAIT`]). Returns the final statistics. `stats` is refreshed every millisecond
/// while the plant works; `print_status` prints the status line to stderr.
pub fn serve<P: Hosted>(
    mut host: Host<P>,
    sockets: BoundSockets,
    stop: watch::Receiver<bool>,
    stats: Arc<Mutex<LinkStats>>,
    print_status: bool,
) -> io::Result<LinkStats> {
    let t0 = Instant::now();
    let endpoints = sockets.endpoints;
    let mut ap = AutopilotIo {
        listener: None,
        conn: None,
        udp: None,
        target: None,
        timeout: None,
        idle: true,
    };
    match sockets.autopilot {
        AutopilotSocket::TcpServer(l) => {
            tracing::info!(
                "listening for the autopilot on tcp://{}",
                endpoints.px4_local
            );
            ap.listener = Some(l);
        }
        AutopilotSocket::UdpPeer { socket, target } => {
            tracing::info!(
                "sending to the autopilot on udp://{target} from {}; it has not answered yet",
                endpoints.px4_local
            );
            socket.set_nonblocking(false)?;
            ap.udp = Some(socket);
            ap.target = Some(target);
        }
        AutopilotSocket::UdpServer(socket) => {
            tracing::info!(
                "listening for the autopilot on udp://{}, answering each datagram to its source",
                endpoints.px4_local
            );
            socket.set_nonblocking(false)?;
            ap.udp = Some(socket);
        }
    }
    let done = Arc::new(AtomicBool::new(false));
    let mut gcs_thread = None;
    let gcs = match sockets.gcs {
        Some((s, remote)) => {
            s.set_nonblocking(false)?;
            let (tx, rx) = mpsc::sync_channel(GCS_QUEUE);
            gcs_thread = Some(gcs_reader(s.try_clone()?, tx, done.clone())?);
            Some((s, remote, rx))
        }
        None => None,
    };
    if let (Some(l), Some(r)) = (endpoints.gcs_local, endpoints.gcs_remote) {
        tracing::info!("ground station telemetry to udp://{r} from {l}");
    }
    let cap = if gcs.is_some() { GCS_LATENCY } else { MAX_WAIT };

    let mut rx = vec![0u8; 65536];
    let mut out = Outbox::new();
    let mut next_stats = Duration::ZERO;
    host.start(t0.elapsed());
    let mut stats_dirty = false;
    while !*stop.borrow() {
        let deadline = host.next_deadline();
        let now = t0.elapsed();
        if deadline > now + MIN_WAIT {
            let mut wait = (deadline - now).min(cap);
            if stats_dirty {
                wait = wait.min(STATS_PERIOD);
            }
            match ap.wait(wait, &mut rx) {
                Event::Bytes(n, peer) => {
                    host.receive(t0.elapsed(), &rx[..n], peer, &mut out);
                    ap.flush(t0, &mut host, &mut out);
                }
                Event::Accepted(s, peer) => {
                    if let Err(e) = s.set_nonblocking(false) {
                        tracing::warn!("cannot make the connection blocking: {e}");
                    }
                    if let Err(e) = s.set_nodelay(true) {
                        tracing::warn!("cannot set TCP_NODELAY: {e}");
                    }
                    tracing::info!(%peer, "autopilot connected over TCP");
                    ap.conn = Some((s, peer));
                    ap.timeout = None;
                    host.connected(t0.elapsed());
                }
                Event::Closed(reason) => {
                    let now = t0.elapsed();
                    ap.drop_connection(&mut host, now, &reason);
                }
                Event::Idle => {}
            }
        }
        if let Some((_, _, queue)) = &gcs {
            let now = t0.elapsed();
            while let Ok((d, peer)) = queue.try_recv() {
                host.gcs_receive(now, &d, peer, &mut out);
            }
        }

        let now = t0.elapsed();
        host.poll(now, &mut out);
        ap.flush(t0, &mut host, &mut out);
        if let Some((s, target, _)) = &gcs {
            let mut errors = 0;
            for (d, _) in out.gcs.iter() {
                if s.send_to(d, *target).is_err() {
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
    done.store(true, Ordering::Relaxed);
    if let Some(t) = gcs_thread {
        let _ = t.join();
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
