//! One lockstep cycle through the link host allocates nothing once warmed up: a PX4
//! HIL_ACTUATOR_CONTROLS frame (armed, the motors spinning below hover, so the quadx stays
//! on its gear) handed to the host as the transport hands it (a TCP read, a UDP datagram),
//! decoded by the protocol, the world stepped, the HIL_SENSOR (and every 25th step
//! HIL_GPS) reply encoded into the host's outbox; and an ArduPilot servo packet answered
//! with its JSON line. No sockets. Counted by a global allocator that counts every
//! allocation of this test binary (one test, so no other thread allocates meanwhile).

#[path = "common/counting_alloc.rs"]
mod counting_alloc;

use counting_alloc::allocations as count;
use mavlink::MessageData;
use mavlink::dialects::common::{
    HIL_ACTUATOR_CONTROLS_DATA, HIL_GPS_DATA, HIL_SENSOR_DATA, HilActuatorControlsFlags,
    MavMessage, MavModeFlag,
};
use sixdof::link::ardupilot::{ArduPilotLink, ServoPacket};
use sixdof::link::codec::{self, Encoder, Parsed};
use sixdof::link::host::{Host, HostConfig, Outbox};
use sixdof::link::px4::{Px4Session, Px4Tcp, Px4Udp};
use sixdof::link::{self, Hosted, LinkKind, RunConfig, Speed};
use std::net::SocketAddr;
use std::time::Duration;

const DT: Duration = Duration::from_millis(4);

/// A PX4 link in its host, the actuator frame's buffers, and what the replies held.
struct Cycle<P> {
    host: Host<P>,
    out: Outbox,
    encoder: Encoder,
    frame: Vec<u8>,
    now: Duration,
    sensors: u64,
    gps: u64,
}

impl<P: Hosted> Cycle<P> {
    fn new(protocol: P) -> Cycle<P> {
        let cfg = RunConfig {
            speed: Speed::Max,
            status_line: false,
            ..RunConfig::default()
        };
        let world = link::world_for(&cfg).expect("quadx at home");
        let host = Host::new(world, protocol, &HostConfig::of(&cfg), Duration::ZERO)
            .expect("no log to open");
        Cycle {
            host,
            out: Outbox::new(),
            encoder: Encoder::new(1, 1),
            frame: Vec::with_capacity(codec::MAX_FRAME_LEN),
            now: Duration::ZERO,
            sensors: 0,
            gps: 0,
        }
    }

    /// The first sensor message, freewheeling.
    fn boot(&mut self) {
        self.host.poll(self.now, &mut self.out);
        self.read_replies();
        assert_eq!(self.sensors, 1, "the first HIL_SENSOR goes out at once");
    }

    /// One lockstep cycle answering the last sensor message at `time_usec`.
    fn cycle(&mut self, time_usec: u64) {
        self.now += DT;
        let m = MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
            time_usec,
            flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
            controls: [
                0.3, 0.3, 0.3, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            ],
            mode: MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
                | MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
        });
        self.frame.clear();
        self.encoder.encode(&m, &mut self.frame);
        let peer = SocketAddr::from(([127, 0, 0, 1], 14560));
        self.host
            .receive(self.now, &self.frame, peer, &mut self.out);
        self.host.poll(self.now, &mut self.out);
        self.read_replies();
    }

    /// Decode what went out (the codec allocates nothing either) and forget it.
    fn read_replies(&mut self) {
        for (d, _) in self.out.autopilot.iter() {
            match codec::parse(d) {
                Parsed::Frame { message, len, .. } => {
                    assert_eq!(len, d.len(), "one message per datagram");
                    match message {
                        MavMessage::HIL_SENSOR(_) => self.sensors += 1,
                        MavMessage::HIL_GPS(_) => self.gps += 1,
                        _ => {}
                    }
                }
                other => panic!("the plant sent a bad frame: {other:?}"),
            }
        }
        self.out.clear();
    }
}

/// Allocations in `n` cycles after `warm_up`; the sensor and GPS messages of those cycles.
fn measure<P: Hosted>(
    mut c: Cycle<P>,
    session: impl Fn(&P) -> &Px4Session,
    warm_up: u64,
    n: u64,
) -> (u64, u64, u64) {
    c.boot();
    for _ in 0..warm_up {
        let t = session(c.host.protocol()).last_sensor_time_us();
        c.cycle(t);
    }
    let (sensors, gps) = (c.sensors, c.gps);
    let before = count();
    for _ in 0..n {
        let t = session(c.host.protocol()).last_sensor_time_us();
        c.cycle(t);
    }
    let allocations = count() - before;
    let stats = c.host.stats();
    assert_eq!(stats.px4().counters.lockstep_timeouts, 0);
    assert_eq!(stats.px4().counters.stale_actuators, 0);
    assert!(c.host.armed(), "the armed path was exercised");
    (allocations, c.sensors - sensors, c.gps - gps)
}

#[test]
fn lockstep_cycles_through_the_host_allocate_nothing_after_warm_up() {
    counting_alloc::assert_counting();
    assert_eq!(HIL_SENSOR_DATA::ID, 107);
    assert_eq!(HIL_GPS_DATA::ID, 113);

    let mut tcp = Cycle::new(Px4Tcp::new());
    tcp.host.connected(Duration::ZERO);
    let (n, sensors, gps) = measure(tcp, |p| p.session().expect("connected"), 1000, 2000);
    assert_eq!(sensors, 2000, "one HIL_SENSOR per actuator frame");
    assert!((79..=81).contains(&gps), "HIL_GPS at 10 Hz: {gps}");
    assert_eq!(n, 0, "TCP: {n} allocations in 2000 lockstep cycles");

    let mut udp = Cycle::new(Px4Udp::default());
    udp.host.start(Duration::ZERO);
    let (n, sensors, _) = measure(udp, |p| p.session().expect("started"), 1000, 2000);
    assert_eq!(sensors, 2000);
    assert_eq!(n, 0, "UDP: {n} allocations in 2000 lockstep cycles");

    let n = ardupilot(1000, 2000);
    assert_eq!(n, 0, "ArduPilot JSON: {n} allocations in 2000 frames");
}

/// Allocations in `n` ArduPilot frames after `warm_up` (the quadx's motors below hover).
fn ardupilot(warm_up: u32, n: u32) -> u64 {
    let cfg = RunConfig {
        link: LinkKind::ArduPilotJson,
        status_line: false,
        ..RunConfig::default()
    };
    let (protocol, world) = ArduPilotLink::new(&cfg).expect("quadx has a channel map");
    let mut host =
        Host::new(world, protocol, &HostConfig::of(&cfg), Duration::ZERO).expect("no log to open");
    let mut out = Outbox::new();
    let mut packet = Vec::with_capacity(128);
    let peer = SocketAddr::from(([127, 0, 0, 1], 50000));
    let mut frame = |k: u32, host: &mut Host<ArduPilotLink>| {
        packet.clear();
        ServoPacket::new(1200, k, &[1300; 4]).encode(&mut packet);
        host.receive(Duration::ZERO, &packet, peer, &mut out);
        let (reply, to) = out.autopilot.iter().next().expect("a reply");
        assert!(reply.starts_with(b"\n{\"timestamp\":") && to == Some(peer));
        out.clear();
    };
    for k in 0..warm_up {
        frame(k, &mut host);
    }
    let before = count();
    for k in warm_up..warm_up + n {
        frame(k, &mut host);
    }
    let allocations = count() - before;
    assert!(host.armed());
    assert_eq!(
        host.stats().ardupilot().counters.frames,
        (warm_up + n) as u64
    );
    allocations
}
