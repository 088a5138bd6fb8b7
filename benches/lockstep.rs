//! The PX4 lockstep cycle over loopback TCP, next to what the sockets alone cost.
//!
//! * `plant_cycle_tcp`: a client that plays an instant PX4 (answers each HIL_SENSOR with a
//!   HIL_ACTUATOR_CONTROLS at once) against a plant started with `sixdof::link::spawn`
//!   (`--speed max`, quadx, disarmed on the ground). One iteration = one lockstep step:
//!   actuators out, the plant decodes them, steps the physics, encodes and sends
//!   HIL_SENSOR (+ HIL_GPS at 10 Hz), the client decodes it.
//! * `raw_pingpong_tcp`: the same message sizes (93 B out, 74 B back) echoed by a bare
//!   blocking TCP thread with TCP_NODELAY: the floor the sockets set.
//! * `world_step`: the physics step alone, in-process.
//!
//! The plant cycle minus the ping-pong is what the plant adds (codec, tokio, physics).
//! Run: `cargo bench --bench lockstep`.

use criterion::{Criterion, criterion_group, criterion_main};
use mavlink::dialects::common::{
    HIL_ACTUATOR_CONTROLS_DATA, HilActuatorControlsFlags, MavMessage, MavModeFlag,
};
use sixdof::link::codec::{Encoder, StreamDecoder};
use sixdof::link::{self, RunConfig, Speed};
use std::collections::VecDeque;
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::time::Duration;

fn actuators(time_usec: u64) -> MavMessage {
    MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
        time_usec,
        flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
        controls: [0.0; 16],
        mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    })
}

struct Client {
    stream: TcpStream,
    decoder: StreamDecoder,
    inbox: VecDeque<MavMessage>,
    encoder: Encoder,
    buf: Vec<u8>,
    out: Vec<u8>,
}

impl Client {
    /// Block until the next HIL_SENSOR; its time_usec.
    fn sensor(&mut self) -> u64 {
        loop {
            while let Some(m) = self.inbox.pop_front() {
                if let MavMessage::HIL_SENSOR(d) = m {
                    return d.time_usec;
                }
            }
            let n = self.stream.read(&mut self.buf).expect("plant alive");
            assert!(n > 0, "plant closed");
            let inbox = &mut self.inbox;
            self.decoder.push(&self.buf[..n], |_, m| inbox.push_back(m));
        }
    }

    fn answer(&mut self, t: u64) {
        self.out.clear();
        self.encoder.encode(&actuators(t), &mut self.out);
        self.stream.write_all(&self.out).unwrap();
    }
}

fn lockstep(c: &mut Criterion) {
    let mut g = c.benchmark_group("lockstep");
    g.measurement_time(Duration::from_secs(5));

    // the plant with an instant echo client
    let plant = link::spawn(RunConfig {
        instance: 60,
        speed: Speed::Max,
        status_line: false,
        ..RunConfig::default()
    })
    .expect("plant");
    let stream = TcpStream::connect(plant.endpoints.px4_local).unwrap();
    stream.set_nodelay(true).unwrap();
    let mut client = Client {
        stream,
        decoder: StreamDecoder::new(),
        inbox: VecDeque::new(),
        encoder: Encoder::new(1, 1),
        buf: vec![0; 65536],
        out: Vec::with_capacity(128),
    };
    let mut t = client.sensor();
    g.bench_function("plant_cycle_tcp", |b| {
        b.iter(|| {
            client.answer(t);
            t = client.sensor();
        })
    });
    let stats = plant.stop().unwrap();
    eprintln!(
        "plant: {} lockstep steps, {} timeouts, {} stale",
        stats.px4().counters.lockstep_steps,
        stats.px4().counters.lockstep_timeouts,
        stats.px4().counters.stale_actuators
    );

    // raw loopback ping-pong with the same sizes
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let echo = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        s.set_nodelay(true).unwrap();
        let mut inb = [0u8; 93];
        let reply = [0u8; 74];
        while s.read_exact(&mut inb).is_ok() {
            if s.write_all(&reply).is_err() {
                break;
            }
        }
    });
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_nodelay(true).unwrap();
    let msg = [0u8; 93];
    let mut back = [0u8; 74];
    g.bench_function("raw_pingpong_tcp", |b| {
        b.iter(|| {
            s.write_all(&msg).unwrap();
            s.read_exact(&mut back).unwrap();
        })
    });
    drop(s);
    echo.join().unwrap();

    // the physics step alone
    let mut world = link::world_for(&RunConfig::default()).unwrap();
    let channels = [0.0; 16];
    g.bench_function("world_step", |b| b.iter(|| world.step(&channels, false)));
    g.finish();
}

criterion_group!(benches, lockstep);
criterion_main!(benches);
