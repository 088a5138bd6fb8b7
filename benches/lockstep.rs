//! The lockstep cycle over loopback, and the plant's own share of it: what a cycle costs
//! beyond the sockets.
//!
//! Two instant autopilots play against plants started with `sixdof::link::spawn` (`--speed
//! max`, quadx, disarmed on the ground): a PX4 over TCP, answering each HIL_SENSOR with a
//! HIL_ACTUATOR_CONTROLS at once (the plant decodes it, steps the physics with the sensors,
//! encodes HIL_SENSOR and every 25th step HIL_GPS), and an ArduPilot over UDP, answering
//! each JSON line with the next servo packet. Beside each, the same autopilot plays against
//! a bare echo thread on the same kind of socket (TCP_NODELAY on TCP) that answers every
//! message with a reply the plant sent (a HIL_SENSOR, a JSON line): the floor the sockets
//! and the autopilot's own encoding and decoding set.
//!
//! The loopback's cost moves with the machine's load by more than the plant's share (a
//! figure from two separate runs is the difference of two noisy numbers), so the two are
//! measured interleaved: in each round one batch of plant cycles and one batch of raw
//! ping-pongs run back to back, in alternating order, and the round's plant share is the
//! difference of the two batch means. The figures are medians over the rounds, with a
//! distribution-free 95 % confidence interval of the median (the order statistics at
//! n/2 -+ 1.96 sqrt(n)/2, the binomial's normal approximation).
//!
//! The wall-clock share also holds the wake-ups of the threads, which depend on where the
//! scheduler puts them: a thread woken on another core than its waker waits for that core
//! to wake, and the waker pays for the cross-core wake-up (on a virtual machine both are
//! hypervisor round trips, several microseconds). Left to the scheduler, the plant's thread
//! and the echo's can land differently (one beside the autopilot, the other across), and the
//! difference then measures the placement, not the plant. So the link is measured in three
//! placements, each applied to the plant's thread and the echo's alike:
//! - the scheduler's: nothing pinned, as a plant runs by default;
//! - one core: the autopilot, the plant's thread and the echo's pinned to CPU 0, so that no
//!   wake-up crosses cores;
//! - two cores: the autopilot on CPU 0, the plant's thread and the echo's on CPU 1, so that
//!   every wake-up crosses (skipped on a single-CPU machine).
//!
//! The pinned placements compare like with like; the scheduler's shows what an unpinned run
//! can see. The same rounds also give the CPU time the serving thread (the plant's, the
//! echo's) spent per cycle, from Linux's per-thread `schedstat`, kernel time (the sockets,
//! the wake-ups it sends) included, which says where the time goes.
//!
//! In-process, without sockets, the same way (median of batch means): the plant's own work
//! of one cycle as the link host does it (decode, step, encode), and the physics step
//! alone; these do not depend on the placement.
//!
//! Run: `cargo bench --bench lockstep`.

use mavlink::dialects::common::{
    HIL_ACTUATOR_CONTROLS_DATA, HilActuatorControlsFlags, MavMessage, MavModeFlag,
};
use sixdof::link::ardupilot::{ArduPilotLink, ServoPacket};
use sixdof::link::codec::{Encoder, StreamDecoder};
use sixdof::link::host::{Host, HostConfig, Outbox};
use sixdof::link::px4::Px4Tcp;
use sixdof::link::{self, LinkKind, RunConfig, Speed};
use std::collections::VecDeque;
use std::hint::black_box;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::time::{Duration, Instant};

/// Interleaved rounds, and cycles in each batch of a round.
const ROUNDS: usize = 300;
const BATCH: usize = 100;
/// Cycles before the measurement (connections, caches, the plant's first steps).
const WARM_UP: usize = 2000;
/// PX4 instance (TCP port 4560 + N) and ArduPilot instance (UDP port 9002 + 10 N) of the
/// bench's first plants; each placement's plants take the next pair.
const PX4_INSTANCE: u16 = 60;
const ARDUPILOT_INSTANCE: u16 = 61;
/// ArduPilot's physics rate in the servo packets: the plant's 250 Hz.
const ARDUPILOT_RATE_HZ: u16 = 250;
/// Step of the in-process cycles, the plant's 250 Hz.
const DT: Duration = Duration::from_millis(4);

fn actuators(time_usec: u64) -> MavMessage {
    MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
        time_usec,
        flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
        controls: [0.0; 16],
        mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    })
}

/// An instant PX4 on a TCP port (the plant's, or an echo's).
struct Px4Client {
    stream: TcpStream,
    decoder: StreamDecoder,
    inbox: VecDeque<MavMessage>,
    encoder: Encoder,
    buf: Vec<u8>,
    out: Vec<u8>,
    /// The last HIL_SENSOR's time, what the next actuator frame answers.
    t_us: u64,
    /// What the last cycle read, and the messages in it.
    last_read: Vec<u8>,
    last_messages: usize,
}

impl Px4Client {
    fn connect(addr: SocketAddr) -> Px4Client {
        let stream = TcpStream::connect(addr).expect("the PX4 port");
        stream.set_nodelay(true).unwrap();
        let mut c = Px4Client {
            stream,
            decoder: StreamDecoder::new(),
            inbox: VecDeque::new(),
            encoder: Encoder::new(1, 1),
            buf: vec![0; 65536],
            out: Vec::with_capacity(128),
            t_us: 0,
            last_read: Vec::with_capacity(1024),
            last_messages: 0,
        };
        c.t_us = c.sensor();
        c
    }

    /// Block until the next HIL_SENSOR; its time_usec.
    fn sensor(&mut self) -> u64 {
        loop {
            while let Some(m) = self.inbox.pop_front() {
                self.last_messages += 1;
                if let MavMessage::HIL_SENSOR(d) = m {
                    return d.time_usec;
                }
            }
            let n = self.stream.read(&mut self.buf).expect("peer alive");
            assert!(n > 0, "peer closed");
            self.last_read.extend_from_slice(&self.buf[..n]);
            let inbox = &mut self.inbox;
            self.decoder.push(&self.buf[..n], |_, m| inbox.push_back(m));
        }
    }

    /// One lockstep cycle: the actuators answering the last sensor message, the next one.
    fn cycle(&mut self) {
        self.out.clear();
        self.encoder.encode(&actuators(self.t_us), &mut self.out);
        self.stream.write_all(&self.out).unwrap();
        self.last_read.clear();
        self.last_messages = 0;
        self.t_us = self.sensor();
    }

    /// The bytes of a cycle that brought the HIL_SENSOR alone (no HIL_GPS), and the length
    /// of its actuator frame.
    fn sample_reply(&mut self) -> (Vec<u8>, usize) {
        loop {
            self.cycle();
            if self.last_messages == 1 {
                return (self.last_read.clone(), self.out.len());
            }
        }
    }
}

/// An instant ArduPilot on a UDP port (the plant's, or an echo's).
struct ArduPilotClient {
    socket: UdpSocket,
    peer: SocketAddr,
    frame_count: u32,
    packet: Vec<u8>,
    buf: Vec<u8>,
    /// The length of the last reply.
    last: usize,
}

impl ArduPilotClient {
    fn connect(peer: SocketAddr) -> ArduPilotClient {
        let socket = UdpSocket::bind("127.0.0.1:0").expect("an ephemeral port");
        socket
            .set_read_timeout(Some(Duration::from_secs(5)))
            .unwrap();
        ArduPilotClient {
            socket,
            peer,
            frame_count: 0,
            packet: Vec::with_capacity(128),
            buf: vec![0; 65536],
            last: 0,
        }
    }

    /// One frame: the next servo packet (disarmed ArduCopter: every motor at 1000 us), the
    /// JSON line it answers.
    fn cycle(&mut self) {
        self.packet.clear();
        ServoPacket::new(ARDUPILOT_RATE_HZ, self.frame_count, &[1000; 4]).encode(&mut self.packet);
        self.frame_count += 1;
        self.socket.send_to(&self.packet, self.peer).unwrap();
        let (n, _) = self
            .socket
            .recv_from(&mut self.buf)
            .expect("a reply within 5 s");
        assert!(
            self.buf[..n].starts_with(b"\n{\"timestamp\":"),
            "a JSON line"
        );
        self.last = n;
    }
}

/// The name of the bench's echo threads.
const ECHO_THREAD: &str = "lockstep-echo";

/// A bare TCP echo thread: `reply` on connection (the first sensor message), then, for
/// every `len_in` bytes received, `reply` again, until the client closes. Its address.
fn tcp_echo(len_in: usize, reply: Vec<u8>) -> (SocketAddr, std::thread::JoinHandle<()>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let echo = std::thread::Builder::new()
        .name(ECHO_THREAD.into())
        .spawn(move || {
            let (mut s, _) = listener.accept().unwrap();
            s.set_nodelay(true).unwrap();
            let mut inb = vec![0u8; len_in];
            if s.write_all(&reply).is_err() {
                return;
            }
            while s.read_exact(&mut inb).is_ok() {
                if s.write_all(&reply).is_err() {
                    break;
                }
            }
        });
    (addr, echo.unwrap())
}

/// A bare UDP echo thread: each datagram answered with `reply`, until an empty one. Its
/// address.
fn udp_echo(reply: Vec<u8>) -> (SocketAddr, std::thread::JoinHandle<()>) {
    let server = UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = server.local_addr().unwrap();
    let echo = std::thread::Builder::new()
        .name(ECHO_THREAD.into())
        .spawn(move || {
            let mut inb = vec![0u8; 65536];
            while let Ok((n, from)) = server.recv_from(&mut inb) {
                if n == 0 || server.send_to(&reply, from).is_err() {
                    break;
                }
            }
        });
    (addr, echo.unwrap())
}

/// Mean time of one call of `f` over `n` calls, us.
fn batch_us(n: usize, f: &mut dyn FnMut()) -> f64 {
    let t = Instant::now();
    for _ in 0..n {
        f();
    }
    t.elapsed().as_secs_f64() * 1e6 / n as f64
}

/// CPU time a thread of this process named `name` has spent on a CPU, ns (the first
/// field of Linux's `/proc/self/task/TID/schedstat`); None where that is not available.
fn thread_cpu_ns(name: &str) -> Option<u64> {
    for entry in std::fs::read_dir("/proc/self/task").ok()? {
        let path = entry.ok()?.path();
        if std::fs::read_to_string(path.join("comm")).ok()?.trim() == name {
            let stat = std::fs::read_to_string(path.join("schedstat")).ok()?;
            return stat.split_whitespace().next()?.parse().ok();
        }
    }
    None
}

/// The Linux thread id of the thread of this process named `name`.
fn thread_id(name: &str) -> Option<i32> {
    for entry in std::fs::read_dir("/proc/self/task").ok()? {
        let path = entry.ok()?.path();
        if std::fs::read_to_string(path.join("comm")).ok()?.trim() == name {
            return path.file_name()?.to_str()?.parse().ok();
        }
    }
    None
}

/// Where the autopilot (the bench's own thread) and the serving threads run.
#[derive(Clone, Copy, PartialEq)]
enum Placement {
    /// Nothing pinned: the scheduler's choice.
    Scheduler,
    /// The autopilot and the serving thread on CPU 0.
    OneCore,
    /// The autopilot on CPU 0, the serving thread on CPU 1.
    TwoCores,
}

impl Placement {
    fn name(self) -> &'static str {
        match self {
            Placement::Scheduler => "scheduler's placement (nothing pinned)",
            Placement::OneCore => "one core (autopilot, plant, echo on CPU 0)",
            Placement::TwoCores => "two cores (autopilot on CPU 0, plant and echo on CPU 1)",
        }
    }

    /// The CPUs of the autopilot and of the serving thread; None where nothing is pinned.
    fn cpus(self) -> Option<(usize, usize)> {
        match self {
            Placement::Scheduler => None,
            Placement::OneCore => Some((0, 0)),
            Placement::TwoCores => Some((0, 1)),
        }
    }

    /// Pin the calling thread (the autopilot) for this placement, or unpin it.
    fn pin_autopilot(self) {
        pin::set_affinity(0, self.cpus().map(|c| c.0));
    }

    /// Pin the thread named `name` as this placement's serving thread. A new thread takes
    /// its name once it runs, so it is looked for for up to a second.
    fn pin_server(self, name: &str) {
        if let Some(cpus) = self.cpus() {
            let tid = (0..100)
                .find_map(|_| {
                    thread_id(name).or_else(|| {
                        std::thread::sleep(Duration::from_millis(10));
                        None
                    })
                })
                .unwrap_or_else(|| panic!("no thread named {name}"));
            pin::set_affinity(tid, Some(cpus.1));
        }
    }
}

/// Binding a thread to a CPU: Linux's `sched_setaffinity`. Elsewhere the pinned placements
/// are skipped.
#[cfg(target_os = "linux")]
mod pin {
    pub const AVAILABLE: bool = true;

    /// Bind thread `tid` (0: the calling thread) to `cpu`, or to every CPU for None.
    pub fn set_affinity(tid: i32, cpu: Option<usize>) {
        // SAFETY: cpu_set_t is plain data, zeroed is the empty set; the macros and the call
        // only read and write the set passed by reference.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            match cpu {
                Some(c) => libc::CPU_SET(c, &mut set),
                None => (0..libc::CPU_SETSIZE as usize).for_each(|c| libc::CPU_SET(c, &mut set)),
            }
            let rc = libc::sched_setaffinity(tid, std::mem::size_of::<libc::cpu_set_t>(), &set);
            assert!(
                rc == 0 || cpu.is_none(),
                "pinning thread {tid} to CPU {cpu:?}: {}",
                std::io::Error::last_os_error()
            );
        }
    }
}

#[cfg(not(target_os = "linux"))]
mod pin {
    pub const AVAILABLE: bool = false;

    pub fn set_affinity(_tid: i32, _cpu: Option<usize>) {}
}

/// One side of a round: the cycle, and the name of the thread that serves it.
struct Side<'a> {
    cycle: &'a mut dyn FnMut(),
    thread: String,
}

/// What one round measured, us per cycle: wall time of the plant's and the raw batch, and
/// the CPU time of their serving threads (None where not available).
#[derive(Clone, Copy)]
struct Round {
    plant: f64,
    raw: f64,
    plant_cpu: Option<f64>,
    raw_cpu: Option<f64>,
}

/// A batch of `side`: wall and serving-thread CPU time per cycle, us.
fn side_batch(side: &mut Side) -> (f64, Option<f64>) {
    let before = thread_cpu_ns(&side.thread);
    let wall = batch_us(BATCH, side.cycle);
    let cpu = before
        .zip(thread_cpu_ns(&side.thread))
        .map(|(a, b)| (b - a) as f64 / 1e3 / BATCH as f64);
    (wall, cpu)
}

/// `ROUNDS` rounds of a batch of `plant` and a batch of `raw` back to back, the order
/// alternating.
fn interleaved(mut plant: Side, mut raw: Side) -> Vec<Round> {
    (0..ROUNDS)
        .map(|r| {
            let ((p, p_cpu), (q, q_cpu)) = if r % 2 == 0 {
                let p = side_batch(&mut plant);
                (p, side_batch(&mut raw))
            } else {
                let q = side_batch(&mut raw);
                (side_batch(&mut plant), q)
            };
            Round {
                plant: p,
                raw: q,
                plant_cpu: p_cpu,
                raw_cpu: q_cpu,
            }
        })
        .collect()
}

/// Median and distribution-free 95 % confidence interval of the median (module
/// documentation).
#[derive(Clone, Copy)]
struct Estimate {
    median: f64,
    lo: f64,
    hi: f64,
}

fn estimate(values: impl IntoIterator<Item = f64>) -> Estimate {
    let mut v: Vec<f64> = values.into_iter().collect();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let half_width = 1.96 * (n as f64).sqrt() / 2.0;
    let lo = ((n as f64 / 2.0 - half_width).floor().max(0.0)) as usize;
    let hi = ((n as f64 / 2.0 + half_width).ceil() as usize).min(n - 1);
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    };
    Estimate {
        median,
        lo: v[lo],
        hi: v[hi],
    }
}

impl std::fmt::Display for Estimate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = format!("{:.2} [{:.2}, {:.2}]", self.median, self.lo, self.hi);
        f.pad(&s)
    }
}

/// The three figures of a link in wall time: total cycle, raw ping-pong, plant share
/// (paired by round); and in CPU time of the serving threads.
fn report(name: &str, rounds: &[Round]) -> String {
    let total = estimate(rounds.iter().map(|r| r.plant));
    let raw = estimate(rounds.iter().map(|r| r.raw));
    let share = estimate(rounds.iter().map(|r| r.plant - r.raw));
    println!("  {name:<22} {total:<22} {raw:<22} {share}");
    let cpu: Option<Vec<(f64, f64)>> = rounds.iter().map(|r| r.plant_cpu.zip(r.raw_cpu)).collect();
    match cpu {
        Some(c) if !c.is_empty() => {
            let plant = estimate(c.iter().map(|c| c.0));
            let raw = estimate(c.iter().map(|c| c.1));
            let share = estimate(c.iter().map(|c| c.0 - c.1));
            format!("  {name:<22} {plant:<22} {raw:<22} {share}")
        }
        _ => format!("  {name:<22} (no per-thread CPU time on this system)"),
    }
}

/// Cycles of the PX4 TCP plant (instance `instance`) against its raw ping-pong, in
/// `placement`.
fn px4_tcp(placement: Placement, instance: u16) -> Vec<Round> {
    placement.pin_autopilot();
    let plant = link::spawn(RunConfig {
        instance,
        speed: Speed::Max,
        status_line: false,
        ..RunConfig::default()
    })
    .expect("the PX4 plant");
    let plant_thread = format!("sixdof-plant-{instance}");
    placement.pin_server(&plant_thread);
    let mut client = Px4Client::connect(plant.endpoints.px4_local);
    for _ in 0..WARM_UP {
        client.cycle();
    }
    let (reply, len_in) = client.sample_reply();
    let len_out = reply.len();
    let (addr, echo) = tcp_echo(len_in, reply);
    placement.pin_server(ECHO_THREAD);
    let mut raw = Px4Client::connect(addr);
    for _ in 0..WARM_UP {
        raw.cycle();
    }
    let rounds = interleaved(
        Side {
            cycle: &mut || client.cycle(),
            thread: plant_thread,
        },
        Side {
            cycle: &mut || raw.cycle(),
            thread: ECHO_THREAD.into(),
        },
    );
    drop(raw);
    echo.join().unwrap();
    let stats = plant.stop().unwrap();
    let c = stats.px4().counters;
    eprintln!(
        "PX4 plant: {} lockstep steps, {} timeouts, {} stale; raw ping-pong {len_in} B out, {len_out} B back",
        c.lockstep_steps, c.lockstep_timeouts, c.stale_actuators
    );
    rounds
}

/// Frames of the ArduPilot JSON plant (instance `instance`) against its raw ping-pong, in
/// `placement`.
fn ardupilot_json(placement: Placement, instance: u16) -> Vec<Round> {
    placement.pin_autopilot();
    let plant = link::spawn(RunConfig {
        instance,
        link: LinkKind::ArduPilotJson,
        speed: Speed::Max,
        status_line: false,
        ..RunConfig::default()
    })
    .expect("the ArduPilot plant");
    let plant_thread = format!("sixdof-plant-{instance}");
    placement.pin_server(&plant_thread);
    let mut client = ArduPilotClient::connect(plant.endpoints.px4_local);
    for _ in 0..WARM_UP {
        client.cycle();
    }
    let reply = client.buf[..client.last].to_vec();
    let (len_in, len_out) = (client.packet.len(), reply.len());
    let (addr, echo) = udp_echo(reply);
    placement.pin_server(ECHO_THREAD);
    let mut raw = ArduPilotClient::connect(addr);
    for _ in 0..WARM_UP {
        raw.cycle();
    }
    let rounds = interleaved(
        Side {
            cycle: &mut || client.cycle(),
            thread: plant_thread,
        },
        Side {
            cycle: &mut || raw.cycle(),
            thread: ECHO_THREAD.into(),
        },
    );
    raw.socket.send_to(&[], addr).unwrap();
    echo.join().unwrap();
    let stats = plant.stop().unwrap();
    eprintln!(
        "ArduPilot plant: {} frames, {} bad packets; raw ping-pong {len_in} B out, {len_out} B back",
        stats.ardupilot().counters.frames,
        stats.ardupilot().bad_packets()
    );
    rounds
}

/// Batch means of `f`, us: `ROUNDS` batches after a warm-up.
fn batches(f: &mut dyn FnMut()) -> Estimate {
    for _ in 0..WARM_UP {
        f();
    }
    estimate((0..ROUNDS).map(|_| batch_us(BATCH, f)))
}

/// The PX4 link host's work of one lockstep cycle, in-process: the actuator frame decoded,
/// the world stepped with its sensors, HIL_SENSOR (and HIL_GPS) encoded.
fn px4_host_cycle() -> Estimate {
    let cfg = RunConfig {
        speed: Speed::Max,
        status_line: false,
        ..RunConfig::default()
    };
    let world = link::world_for(&cfg).expect("quadx at home");
    let mut host =
        Host::new(world, Px4Tcp::new(), &HostConfig::of(&cfg), Duration::ZERO).expect("no log");
    let mut out = Outbox::new();
    let mut encoder = Encoder::new(1, 1);
    let mut frame = Vec::with_capacity(128);
    let peer = SocketAddr::from(([127, 0, 0, 1], 50000));
    let mut now = Duration::ZERO;
    host.connected(now);
    host.poll(now, &mut out);
    out.clear();
    batches(&mut || {
        now += DT;
        let t = host
            .protocol()
            .session()
            .expect("connected")
            .last_sensor_time_us();
        frame.clear();
        encoder.encode(&actuators(t), &mut frame);
        host.receive(now, &frame, peer, &mut out);
        host.poll(now, &mut out);
        black_box(&out);
        out.clear();
    })
}

/// The ArduPilot link host's work of one frame, in-process: the servo packet parsed, the
/// world stepped, the JSON line written.
fn ardupilot_host_cycle() -> Estimate {
    let cfg = RunConfig {
        link: LinkKind::ArduPilotJson,
        status_line: false,
        ..RunConfig::default()
    };
    let (protocol, world) = ArduPilotLink::new(&cfg).expect("quadx has a channel map");
    let mut host =
        Host::new(world, protocol, &HostConfig::of(&cfg), Duration::ZERO).expect("no log");
    let mut out = Outbox::new();
    let mut packet = Vec::with_capacity(128);
    let peer = SocketAddr::from(([127, 0, 0, 1], 50000));
    let mut k = 0;
    batches(&mut || {
        packet.clear();
        ServoPacket::new(ARDUPILOT_RATE_HZ, k, &[1000; 4]).encode(&mut packet);
        k += 1;
        host.receive(Duration::ZERO, &packet, peer, &mut out);
        black_box(&out);
        out.clear();
    })
}

/// The physics step alone (quadx on its gear, sensors on, as the PX4 link runs it).
fn world_step() -> Estimate {
    let mut world = link::world_for(&RunConfig::default()).unwrap();
    let channels = [0.0; 16];
    batches(&mut || world.step(black_box(&channels), false))
}

fn main() {
    println!(
        "lockstep over loopback: {ROUNDS} rounds of {BATCH} plant cycles and {BATCH} raw ping-pongs, \
         interleaved; median [95 % CI of the median], us"
    );
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let placements = [
        Placement::Scheduler,
        Placement::OneCore,
        Placement::TwoCores,
    ];
    let mut instance = 0;
    for placement in placements {
        if placement != Placement::Scheduler && !pin::AVAILABLE {
            println!("{}: skipped, no thread pinning here", placement.name());
            continue;
        }
        if placement == Placement::TwoCores && cpus < 2 {
            println!("{}: skipped, one CPU", placement.name());
            continue;
        }
        println!("{}", placement.name());
        println!(
            "  {:<22} {:<22} {:<22} plant share",
            "link", "total cycle", "raw ping-pong"
        );
        let px4 = report("PX4 TCP", &px4_tcp(placement, PX4_INSTANCE + instance));
        let ardupilot = report(
            "ArduPilot JSON (UDP)",
            &ardupilot_json(placement, ARDUPILOT_INSTANCE + instance),
        );
        instance += 2;
        println!(
            "  the same rounds in CPU time of the serving thread (plant, echo) per cycle, sockets included; median [95 % CI], us"
        );
        println!(
            "  {:<22} {:<22} {:<22} plant share",
            "link", "plant thread", "echo thread"
        );
        println!("{px4}\n{ardupilot}");
    }
    Placement::Scheduler.pin_autopilot();
    println!("in-process, no sockets: median of {ROUNDS} batch means [95 % CI], us");
    println!(
        "  {:<50} {}",
        "PX4 host cycle (decode, step, encode)",
        px4_host_cycle()
    );
    println!(
        "  {:<50} {}",
        "ArduPilot host frame (parse, step, JSON)",
        ardupilot_host_cycle()
    );
    println!(
        "  {:<50} {}",
        "world step (quadx, sensors on)",
        world_step()
    );
}
