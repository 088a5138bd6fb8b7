//! PX4's hardware in the loop (`--link px4-serial`): the PX4 HIL protocol of the other PX4
//! links on a flight controller's serial port, in real time, and the plant as the gateway
//! between the flight controller and the ground station, the role jMAVSim and
//! Gazebo-classic play in PX4's HITL set-up (docs/px4-hil.md, Hardware in the loop).
//!
//! * **Real time, no lockstep.** A flight controller runs its firmware on its own clock:
//!   the wall clock steps the world ([`Px4Session::real_time`], module documentation of
//!   [`super`], 5), one `HIL_SENSOR` every [`sensor_interval_steps`] steps (every step, 250
//!   Hz for PX4's default 4 ms, at the 921600 baud PX4's HITL set-up uses; fewer on a slow
//!   UART), `HIL_GPS` when the GPS model has a fix (its own rate), `HIL_ACTUATOR_CONTROLS`
//!   taken as the controls of the steps to come.
//! * **A gateway.** Every frame of the flight controller that is not a HIL message
//!   (HEARTBEAT, ATTITUDE, PARAM_VALUE, STATUSTEXT, ...) goes to the ground station byte for
//!   byte, its own system id and sequence kept ([`Protocol::relay_to_gcs`]); every frame
//!   of the ground station goes to the flight controller except what is addressed to the
//!   plant's own system id (its simulation parameters, [`crate::link::params`])
//!   ([`Protocol::relay_from_gcs`]). Broadcasts go to both. Frames whose checksum fails are
//!   dropped and counted by the codec ([`crate::link::codec`]): a serial line's noise never
//!   reaches the ground station.
//! * **A device that goes away** (the USB cable pulled, the flight controller rebooted):
//!   the world holds where it is (the session stays, nothing steps, the vehicle waits in
//!   the air), the transport looks for the device again at its path; when it is back the
//!   world goes on from where it held, its schedule anchored at the present (the time
//!   away is not owed, so no burst of catch-up steps).
//! * Bytes lost or corrupted on the line are counted ([`CodecCounters::skipped_bytes`],
//!   [`CodecCounters::crc_errors`]); the decoder resynchronises on the next STX.
//!
//! May use: its session ([`super`]), the rest of [`crate::link`] (the codec, the plant, the
//! protocol trait, the registry, the serial device's rates in [`crate::link::serial`]),
//! [`crate::config`] (the error of a missing `--serial`) and [`crate::sim`] (the world it
//! drives).

use super::protocol::{Px4Link, px4_queries};
use super::{Px4Counters, Px4Session, Px4Stats};
use crate::config::ConfigError;
use crate::link::codec::{self, CodecCounters, StreamDecoder};
use crate::link::gcs::LinkHealth;
use crate::link::host::Hosted;
use crate::link::plant::Plant;
use crate::link::protocol::{Datagrams, Protocol, Status};
use crate::link::registry::{AutopilotStats, Registered, SocketKind};
use crate::link::serial::{self, REOPEN_PERIOD};
use crate::link::{RunConfig, RunError, world_for};
use crate::sim::World;
use mavlink::dialects::common::{
    HIL_ACTUATOR_CONTROLS_DATA, HIL_CONTROLS_DATA, HIL_GPS_DATA, HIL_OPTICAL_FLOW_DATA,
    HIL_RC_INPUTS_RAW_DATA, HIL_SENSOR_DATA, HIL_STATE_QUATERNION_DATA, MavMessage,
};
use mavlink::{Message, MessageData};

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// The HIL messages (common.xml): what the plant and the flight controller exchange and
/// never show the ground station.
const HIL_IDS: [u32; 8] = [
    90, // HIL_STATE (deprecated: Euler angles)
    HIL_CONTROLS_DATA::ID,
    HIL_RC_INPUTS_RAW_DATA::ID,
    HIL_ACTUATOR_CONTROLS_DATA::ID,
    HIL_SENSOR_DATA::ID,
    HIL_GPS_DATA::ID,
    HIL_OPTICAL_FLOW_DATA::ID,
    HIL_STATE_QUATERNION_DATA::ID,
];

/// The message id of a whole frame (MAVLink 2: bytes 7..10; MAVLink 1: byte 5), decoded
/// or not: a HIL frame the dialect refuses still never goes to the ground station.
fn frame_id(frame: &[u8]) -> u32 {
    match frame {
        [codec::STX_V2, _, _, _, _, _, _, a, b, c, ..] => u32::from_le_bytes([*a, *b, *c, 0]),
        [_, _, _, _, _, id, ..] => u32::from(*id),
        _ => u32::MAX,
    }
}

/// Bytes of one `HIL_SENSOR` frame on the line, at most: MAVLink 2's 10-byte header and
/// 2-byte checksum around the payload.
const HIL_SENSOR_FRAME_BYTES: u64 = HIL_SENSOR_DATA::ENCODED_LEN as u64 + 12;

/// The share of the line's bytes per second the sensor stream may take; the rest carries
/// `HIL_GPS` and the ground station's messages to the flight controller.
const SENSOR_SHARE: f64 = 0.5;

/// Physics steps per `HIL_SENSOR` at step `dt_s` on a line of `baud` (8N1: ten bits a
/// byte): every step when the line carries it within [`SENSOR_SHARE`], else the fewest
/// steps that fit (57600 baud, 4 ms steps: every 7th step, 36 Hz). A USB CDC port ignores
/// the baud rate and runs at USB speed; its nominal rate still sets the stream, as
/// jMAVSim's `-b` and `-r` do.
pub fn sensor_interval_steps(dt_s: f64, baud: u32) -> u64 {
    let bytes_per_s = f64::from(baud) / 10.0 * SENSOR_SHARE;
    let wanted = HIL_SENSOR_FRAME_BYTES as f64 / dt_s.max(1e-6);
    ((wanted / bytes_per_s).ceil() as u64).max(1)
}

/// What the HITL link counted besides the session and the codec.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SerialCounters {
    /// Frames of the flight controller passed on to the ground station.
    pub frames_to_gcs: u64,
    /// Frames of the ground station passed on to the flight controller.
    pub frames_from_gcs: u64,
    /// Times the device went away (hang-up, read or write error).
    pub hangups: u64,
    /// Times it came back.
    pub reopens: u64,
}

impl SerialCounters {
    /// The HITL link's part of the status line.
    pub fn figures(&self, session: &Px4Counters, codec: &CodecCounters) -> String {
        format!(
            " | serial gone {} back {} | skipped bytes {} | relayed fc>gcs {} gcs>fc {} | \
             late {} dropped steps {}",
            self.hangups,
            self.reopens,
            codec.skipped_bytes,
            self.frames_to_gcs,
            self.frames_from_gcs,
            session.late_wakeups,
            session.dropped_steps,
        )
    }
}

/// PX4 on a flight controller's serial port (module documentation).
#[derive(Debug)]
pub struct Px4Serial {
    link: Px4Link,
    decoder: StreamDecoder,
    /// Physics steps per HIL_SENSOR.
    emit_every: u64,
    /// The flight controller's frames for the ground station, since the last relay.
    to_gcs: Datagrams,
    /// The device's path, for the log.
    device: PathBuf,
}

impl Px4Serial {
    /// The protocol for the device at `device`, one HIL_SENSOR every `emit_every` steps.
    pub fn new(device: PathBuf, emit_every: u64) -> Px4Serial {
        Px4Serial {
            link: Px4Link::new(),
            decoder: StreamDecoder::new(),
            emit_every: emit_every.max(1),
            to_gcs: Datagrams::new(),
            device,
        }
    }

    /// The flight controller's session (there is one from the start).
    pub fn session(&self) -> Option<&Px4Session> {
        self.link.session.as_ref()
    }

    fn codec(&self) -> CodecCounters {
        self.decoder.counters
    }

    fn waiting(&self) -> Option<String> {
        self.link.held.then(|| {
            format!(
                "serial device {} away, the world held",
                self.device.display()
            )
        })
    }
}

impl Hosted for Px4Serial {
    fn gathered(stats: Px4Stats) -> AutopilotStats {
        AutopilotStats::Px4Serial(stats)
    }
}

impl Registered for Px4Serial {
    const NAME: &'static str = "px4-serial";
    const SOCKET: SocketKind = SocketKind::Serial;

    fn for_run(cfg: &RunConfig) -> Result<(Self, World), RunError> {
        let command_line = |key: &str, message: String| ConfigError {
            file: "<command line>".into(),
            line: 0,
            column: 0,
            key: key.into(),
            message,
        };
        let Some(device) = &cfg.serial else {
            let why = "--link px4-serial needs the flight controller's serial device, \
                       --serial DEVICE (e.g. /dev/ttyACM0)";
            return Err(command_line("--serial", why.into()).into());
        };
        serial::check_baud(cfg.baud).map_err(|why| command_line("--baud", why))?;
        let world = world_for(cfg)?;
        let emit_every = sensor_interval_steps(world.dt_s(), cfg.baud);
        Ok((Px4Serial::new(device.clone(), emit_every), world))
    }
}

impl Protocol for Px4Serial {
    fn start(&mut self, now: Duration, plant: &mut Plant) {
        let every = self.emit_every;
        self.link
            .begin_with(plant, |p| Px4Session::real_time(p, now, every));
        let rate_hz = 1.0 / (plant.world().dt_s() * every as f64);
        tracing::info!(
            session = plant.sessions(),
            "streaming HIL_SENSOR to {} at {rate_hz:.1} Hz (every {every} steps), HIL_GPS at \
             the GPS rate: real time, no lockstep",
            self.device.display()
        );
    }

    /// The device is back: the world goes on from where it held.
    fn connected(&mut self, now: Duration, plant: &mut Plant) {
        self.link.held = false;
        self.link.serial.reopens += 1;
        self.decoder.clear();
        if let Some(s) = &mut self.link.session {
            s.resume(now);
        }
        tracing::info!(
            sim_time_s = plant.world().time_s(),
            "serial device {} back: the world goes on",
            self.device.display()
        );
    }

    /// The device went away: the world holds.
    fn disconnected(&mut self, _now: Duration, reason: &str, plant: &mut Plant) {
        if self.link.held {
            return;
        }
        self.link.held = true;
        self.link.serial.hangups += 1;
        tracing::warn!(
            reason,
            sim_time_s = plant.world().time_s(),
            "serial device {} gone: the world holds, looking for it again every {} ms",
            self.device.display(),
            REOPEN_PERIOD.as_millis()
        );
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
        let to_gcs = &mut self.to_gcs;
        let mut relayed = 0;
        self.decoder.push_frames(bytes, |frame, decoded| {
            let hil = HIL_IDS.contains(&frame_id(frame));
            if let Some((h, m)) = &decoded
                && (hil || matches!(m, MavMessage::HEARTBEAT(_)))
            {
                link.on_message(now, h, m, plant);
            }
            if !hil {
                to_gcs.push(None, |b| b.extend_from_slice(frame));
                relayed += 1;
            }
        });
        link.serial.frames_to_gcs += relayed;
        link.flush(out);
    }

    fn poll(&mut self, now: Duration, plant: &mut Plant, out: &mut Datagrams) {
        self.link.poll(now, plant, out);
    }

    fn relay_to_gcs(&mut self, out: &mut Datagrams) {
        for (frame, _) in self.to_gcs.iter() {
            out.push(None, |b| b.extend_from_slice(frame));
        }
        self.to_gcs.clear();
    }

    fn relay_from_gcs(
        &mut self,
        frame: &[u8],
        message: Option<&MavMessage>,
        plant_id: u8,
        out: &mut Datagrams,
    ) {
        let for_the_plant = message.and_then(|m| m.target_system_id()) == Some(plant_id);
        if for_the_plant || self.link.held {
            return;
        }
        out.push(None, |b| b.extend_from_slice(frame));
        self.link.serial.frames_from_gcs += 1;
    }

    px4_queries!();
}

#[cfg(test)]
mod tests {
    use super::*;

    /// PX4's HITL rate (250 Hz, jMAVSim's `-r 250` at `-b 921600`) fits a 921600-baud
    /// line; slower UARTs get every n-th step, within half the line.
    #[test]
    fn the_sensor_stream_fits_half_the_line() {
        let dt = 0.004;
        assert_eq!(sensor_interval_steps(dt, 921600), 1);
        for baud in [57600, 115200, 230400, 460800] {
            let n = sensor_interval_steps(dt, baud);
            let load = HIL_SENSOR_FRAME_BYTES as f64 / (dt * n as f64);
            let line = f64::from(baud) / 10.0;
            assert!(load <= SENSOR_SHARE * line, "{baud}: {load} B/s");
            let faster = HIL_SENSOR_FRAME_BYTES as f64 / (dt * (n - 1).max(1) as f64);
            assert!(
                n == 1 || faster > SENSOR_SHARE * line,
                "{baud}: {n} is not the fewest"
            );
        }
        assert_eq!(sensor_interval_steps(dt, 57600), 7);
    }
}
