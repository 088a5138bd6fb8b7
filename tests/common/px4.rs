//! A stand-in for PX4's `simulator_mavlink` over TCP (docs/px4-hil.md): what the link tests
//! play against the plant.

use mavlink::dialects::common::{
    COMMAND_LONG_DATA, HIL_ACTUATOR_CONTROLS_DATA, HIL_SENSOR_DATA, HIL_STATE_QUATERNION_DATA,
    HilActuatorControlsFlags, MavCmd, MavMessage, MavModeFlag,
};
use sixdof::link::codec::{Encoder, StreamDecoder};
use std::collections::VecDeque;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

/// A client that speaks MAVLink 2 over TCP, as PX4 does.
pub struct FakePx4 {
    pub stream: TcpStream,
    pub decoder: StreamDecoder,
    pub inbox: VecDeque<MavMessage>,
    pub encoder: Encoder,
}

impl FakePx4 {
    pub fn connect(addr: SocketAddr) -> FakePx4 {
        let stream = TcpStream::connect(addr).expect("connect to the plant");
        stream.set_nodelay(true).unwrap();
        FakePx4 {
            stream,
            decoder: StreamDecoder::new(),
            inbox: VecDeque::new(),
            encoder: Encoder::new(1, 1),
        }
    }

    /// The next message, or None after `timeout` without one.
    pub fn recv(&mut self, timeout: Duration) -> Option<MavMessage> {
        let deadline = Instant::now() + timeout;
        let mut buf = [0u8; 4096];
        while self.inbox.is_empty() {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return None;
            }
            self.stream.set_read_timeout(Some(left)).unwrap();
            match self.stream.read(&mut buf) {
                Ok(0) => return None,
                Ok(n) => {
                    let inbox = &mut self.inbox;
                    self.decoder.push(&buf[..n], |_, m| inbox.push_back(m));
                }
                Err(_) => return None,
            }
        }
        self.inbox.pop_front()
    }

    /// The next HIL_SENSOR (other messages go to `others`).
    pub fn sensor(&mut self, others: &mut Vec<MavMessage>) -> HIL_SENSOR_DATA {
        loop {
            match self.recv(Duration::from_secs(5)) {
                Some(MavMessage::HIL_SENSOR(d)) => return d,
                Some(m) => others.push(m),
                None => panic!("no HIL_SENSOR within 5 s"),
            }
        }
    }

    pub fn send(&mut self, m: &MavMessage) {
        let mut out = Vec::new();
        self.encoder.encode(m, &mut out);
        self.stream.write_all(&out).unwrap();
    }
}

pub fn actuators(time_usec: u64, motors: f32, armed: bool) -> MavMessage {
    let mut controls = [0.0f32; 16];
    controls[..4].fill(motors);
    let mut mode = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
    if armed {
        mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
        time_usec,
        flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
        controls,
        mode,
    })
}

/// What PX4 sends first: SET_MESSAGE_INTERVAL for HIL_STATE_QUATERNION at 200 Hz.
pub fn ground_truth_request() -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        param1: 115.0,
        param2: 5000.0,
        target_system: 0,
        target_component: 0,
        ..COMMAND_LONG_DATA::DEFAULT
    })
}

pub fn last_ground_truth(msgs: &[MavMessage]) -> Option<HIL_STATE_QUATERNION_DATA> {
    msgs.iter().rev().find_map(|m| match m {
        MavMessage::HIL_STATE_QUATERNION(d) => Some(d.clone()),
        _ => None,
    })
}
