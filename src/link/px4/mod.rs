//! PX4's `simulator_mavlink` protocol: the lockstep state machine of one connection, pure
//! (no sockets, no clock: the caller passes the wall time `now` as a [`Duration`] since an
//! epoch of its choice), so that it can be driven in unit tests with fake time.
//!
//! The contract (docs/px4-hil.md, Start-up and Lockstep; PX4's
//! `src/modules/simulation/simulator_mavlink/SimulatorMavlink.cpp`):
//!
//! 1. **Freewheel.** From the moment PX4 connects, the plant steps the world and sends
//!    `HIL_SENSOR` (id 0) at the nominal rate (one step per `dt` of wall time, or per
//!    `dt / speed` with a speed factor), without waiting for anything: PX4's boot blocks
//!    until the first `HIL_SENSOR`, and its clock *is* `HIL_SENSOR.time_usec`.
//! 2. **Lockstep.** From the first `HIL_ACTUATOR_CONTROLS` on, one physics step per actuator
//!    message: the world steps with those controls and the next `HIL_SENSOR` goes out.
//!    `time_usec` is `steps * dt`: it starts at `dt` (> 0) and grows by exactly `dt` per
//!    message. If no actuator message comes within the lockstep timeout (default 100 ms of
//!    wall time, Gazebo uses 10 ms to 1 s) the plant steps anyway with the last controls and
//!    counts a timeout.
//! 3. **Stale actuators.** PX4 stamps each `HIL_ACTUATOR_CONTROLS` with the time of the
//!    sensor message it answers. One stamped earlier than the last sensor sent answers an
//!    older step (after a timeout, or the sensors queued while freewheeling): its controls
//!    are taken, but it does not step the world again (counted as stale). A stamp of 0
//!    always steps (for simple stand-ins that do not echo the time).
//! 4. **Pacing.** `--speed FACTOR` holds the lockstep to FACTOR x real time (a step waits
//!    for its wall-clock slot; a plant more than 50 ms behind re-anchors instead of
//!    bursting); `--speed max` steps as soon as PX4 answers. Freewheeling with `max` runs at
//!    1 x real time.
//! 5. **Real time (HITL).** PX4 on a flight controller runs on its own clock, with no
//!    lockstep ([`Phase::RealTime`], [`Px4Session::real_time`]): the wall clock steps the
//!    world, one `HIL_SENSOR` per `emit_every` steps, and each `HIL_ACTUATOR_CONTROLS` only
//!    sets the controls of the steps to come. PX4 stamps every `HIL_SENSOR` on arrival
//!    (`MavlinkReceiver::handle_message_hil_sensor`, `hrt_absolute_time()`) and integrates
//!    its accelerometer and gyro over the time since the previous one, so the world's time
//!    follows the wall clock without drifting: a wake-up late by whole intervals steps the
//!    world through them and sends **one** `HIL_SENSOR` carrying the mean accelerometer and
//!    gyro over all those steps ([`fields::Interval`]), never a burst of messages; lateness
//!    beyond [`MAX_CATCH_UP`] (a suspended machine, not a latency spike) is not simulated:
//!    the schedule re-anchors at the present and the steps skipped are counted
//!    ([`Px4Counters::dropped_steps`]). `HIL_STATE_QUATERNION` is refused in real time: on
//!    a board PX4 takes it as its attitude and position estimate
//!    (`MavlinkReceiver::handle_message_hil_state_quaternion` publishes `vehicle_attitude`
//!    and `vehicle_global_position`), not as ground truth.
//!
//! Per step the plant sends, in this order: `HIL_GPS` when the receiver released a fix,
//! `HIL_STATE_QUATERNION` when its interval is due, `DISTANCE_SENSOR` when the airframe's
//! rangefinder sampled (with or without a return: [`fields::distance_sensor`]), and
//! `HIL_SENSOR` last (so a client can treat `HIL_SENSOR` as the end of a step). `HIL_STATE_QUATERNION` goes out only after
//! `COMMAND_LONG` `MAV_CMD_SET_MESSAGE_INTERVAL` (511) with param1 = 115 (PX4 sends that,
//! 5000 us, right after connecting); param2 < 0 stops it, 0 means every step.
//!
//! Units at the edge (crate::units): accelerations m/s^2, rates rad/s, field gauss,
//! pressures hPa, temperature deg C, positions degE7 and mm, speeds cm/s, course cdeg,
//! distances cm.
//! `HIL_SENSOR.fields_updated` carries exactly the sensors sampled at this step
//! ([`hil_sensor_fields_updated`]): accel 0x7 and gyro 0x38
//! every step, mag 0x1C0, baro 0x1A00 (abs pressure, pressure altitude, temperature),
//! diff pressure 0x400 with a pitot; never bit 31 (HIL_SENSOR_UPDATED_RESET).
//!
//! Robustness: controls are passed on as sent; the world's channel sanitiser
//! ([`crate::channels`]) holds a non-finite one, clamps an out-of-range one and counts both
//! as it reads them at the step (armed only: disarmed, every channel is 0), and the host
//! reports those counts ([`super::plant::ControlCounters`]). A non-finite value about to be
//! sent is replaced (NaN -> 0, out of f32 range -> +-f32::MAX) and counted, so NaN never
//! goes on the wire.
//!
//! # Files
//!
//! | file | owns |
//! |---|---|
//! | `mod.rs` | the session state machine of one connection ([`Px4Session`]) and the messages of a step |
//! | `protocol.rs` | the [`super::protocol::Protocol`] of PX4 over TCP ([`Px4Tcp`]) and over UDP ([`Px4Udp`]): decoding, encoding, connections and sessions, the statistics ([`Px4Stats`]) |
//!
//! May use: the link's plant ([`super::plant`]: stepping, pacing, the lockstep timeout),
//! its codec and protocol trait, [`crate::sim`], [`crate::sensors`] (the readings),
//! [`crate::frames`] and [`crate::units`]; nothing here touches a socket.

pub mod fields;
mod hitl;
mod protocol;

pub use hitl::{Px4Serial, SerialCounters, sensor_interval_steps};
pub use protocol::{Px4Stats, Px4Tcp, Px4Udp, UDP_PEER_TIMEOUT};

use super::plant::{Plant, Speed, pace};
use crate::frames::quat_wxyz;
use crate::sensors::SensorReadings;
use crate::sim::{CHANNELS, ChannelCommands, World};
use crate::units;
pub use fields::hil_sensor_fields_updated;
use mavlink::dialects::common::{
    COMMAND_LONG_DATA, HIL_ACTUATOR_CONTROLS_DATA, HIL_GPS_DATA, HIL_SENSOR_DATA,
    HIL_STATE_QUATERNION_DATA, HilSensorUpdatedFlags, MavCmd, MavMessage, MavModeFlag, MavResult,
};
use mavlink::{MavHeader, MessageData};
use std::time::Duration;

/// The HIL_SENSOR_UPDATED bits the plant may set (bits 0..12; never 31, "reset").
const FIELDS_MASK: u32 = 0x1FFF;

/// Real time: the most lateness one `HIL_SENSOR` makes up for (module documentation, 5).
/// A USB or scheduling latency spike lasts milliseconds to tens of milliseconds; a stall
/// longer than this is a suspended or debugged process, whose time is not simulated.
pub const MAX_CATCH_UP: Duration = Duration::from_millis(250);

/// Where the session is in the start-up sequence.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Streaming sensors at the nominal rate until the first actuator message.
    Freewheel,
    /// One step per actuator message.
    Lockstep,
    /// HITL: stepped by the wall clock; actuator messages only set the controls.
    RealTime,
}

/// What one session counted. All counters only grow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Px4Counters {
    /// HIL_SENSOR messages sent (= physics steps).
    pub sensors_sent: u64,
    pub gps_sent: u64,
    pub ground_truth_sent: u64,
    /// DISTANCE_SENSOR messages sent (rangefinder samples).
    pub distance_sensors_sent: u64,
    /// Steps taken while freewheeling.
    pub freewheel_steps: u64,
    /// Steps taken on an actuator message.
    pub lockstep_steps: u64,
    /// Steps taken because no actuator message came within the timeout.
    pub lockstep_timeouts: u64,
    /// HIL_ACTUATOR_CONTROLS received.
    pub actuators: u64,
    /// Actuator messages that answered an older step (or duplicated one): no step.
    pub stale_actuators: u64,
    pub commands: u64,
    pub heartbeats: u64,
    /// Messages PX4 has no business sending on this link, ignored.
    pub ignored_messages: u64,
    /// Non-finite or out-of-f32-range values replaced before sending.
    pub non_finite_outputs: u64,
    /// Real time: steps taken by the wall clock.
    pub real_time_steps: u64,
    /// Real time: `HIL_SENSOR` messages that made up for a late wake-up (more steps than
    /// the nominal interval in one message).
    pub late_wakeups: u64,
    /// Real time: the extra steps those messages carried.
    pub catch_up_steps: u64,
    /// Real time: steps of lateness beyond [`MAX_CATCH_UP`], not simulated.
    pub dropped_steps: u64,
}

impl Px4Counters {
    /// Field-wise sum (totals over sessions).
    pub fn add(&mut self, o: &Px4Counters) {
        self.sensors_sent += o.sensors_sent;
        self.gps_sent += o.gps_sent;
        self.ground_truth_sent += o.ground_truth_sent;
        self.distance_sensors_sent += o.distance_sensors_sent;
        self.freewheel_steps += o.freewheel_steps;
        self.lockstep_steps += o.lockstep_steps;
        self.lockstep_timeouts += o.lockstep_timeouts;
        self.actuators += o.actuators;
        self.stale_actuators += o.stale_actuators;
        self.commands += o.commands;
        self.heartbeats += o.heartbeats;
        self.ignored_messages += o.ignored_messages;
        self.non_finite_outputs += o.non_finite_outputs;
        self.real_time_steps += o.real_time_steps;
        self.late_wakeups += o.late_wakeups;
        self.catch_up_steps += o.catch_up_steps;
        self.dropped_steps += o.dropped_steps;
    }
}

/// The state of one PX4 connection.
#[derive(Clone, Debug)]
pub struct Px4Session {
    lockstep_timeout: Duration,
    dt_s: f64,
    dt_us: u64,
    phase: Phase,
    /// Earliest wall time of the next step (pacing).
    next_step_at: Duration,
    /// Lockstep: when the last sensor went out and no actuator has answered it yet.
    awaiting_since: Option<Duration>,
    /// Lockstep: an actuator message arrived, the step waits for its pacing slot.
    pending: bool,
    channels: ChannelCommands,
    armed: bool,
    last_sensor_us: u64,
    ground_truth_interval_us: Option<u64>,
    next_ground_truth_us: u64,
    last_timeout_warning: Option<Duration>,
    /// Real time: steps per HIL_SENSOR, and the wall time they take.
    emit_every: u64,
    emit_period: Duration,
    last_drop_warning: Option<Duration>,
    pub counters: Px4Counters,
}

/// Replaces non-finite values on their way out and counts them.
struct Guard<'a>(&'a mut u64);

impl Guard<'_> {
    /// A finite f32: NaN -> 0, beyond f32 -> +-f32::MAX.
    fn f32(&mut self, v: f64) -> f32 {
        if !v.is_finite() {
            *self.0 += 1;
            return 0.0;
        }
        let y = v as f32;
        if y.is_finite() {
            y
        } else {
            *self.0 += 1;
            y.clamp(f32::MIN, f32::MAX)
        }
    }

    /// A finite f64 for an integer conversion (NaN/inf -> 0).
    fn f64(&mut self, v: f64) -> f64 {
        if v.is_finite() {
            v
        } else {
            *self.0 += 1;
            0.0
        }
    }
}

impl Px4Session {
    /// A new session at wall time `now`: freewheeling, the first step due at once, the
    /// plant's lockstep timeout. The caller resets the world first (a new connection
    /// starts at home at time zero).
    pub fn new(plant: &Plant, now: Duration) -> Self {
        let dt_s = plant.world().dt_s();
        let dt_us = (dt_s * 1e6).round().max(1.0) as u64;
        let dt_ns = (dt_s * 1e9).round().max(1.0) as u64;
        Px4Session {
            lockstep_timeout: plant.lockstep_timeout(),
            dt_s,
            dt_us,
            phase: Phase::Freewheel,
            next_step_at: now,
            awaiting_since: None,
            pending: false,
            channels: [0.0; CHANNELS],
            armed: false,
            last_sensor_us: 0,
            ground_truth_interval_us: None,
            next_ground_truth_us: 0,
            last_timeout_warning: None,
            emit_every: 1,
            emit_period: Duration::from_nanos(dt_ns),
            last_drop_warning: None,
            counters: Px4Counters::default(),
        }
    }

    /// A HITL session at wall time `now` (module documentation, 5): the wall clock steps
    /// the world, one HIL_SENSOR every `emit_every` steps (at least 1), the first at once.
    pub fn real_time(plant: &Plant, now: Duration, emit_every: u64) -> Self {
        let mut s = Px4Session::new(plant, now);
        s.phase = Phase::RealTime;
        s.emit_every = emit_every.max(1);
        s.emit_period *= s.emit_every as u32;
        s
    }

    /// Go on at `now` after the world was held (the autopilot was away): the schedule
    /// starts again from the present, and the time away is not owed.
    pub fn resume(&mut self, now: Duration) {
        self.next_step_at = now;
        self.awaiting_since = None;
    }

    /// Real time: physics steps per HIL_SENSOR.
    pub fn emit_every(&self) -> u64 {
        self.emit_every
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Whether the last actuator message said armed.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// The channel commands of the last actuator message (zero while disarmed).
    pub fn channels(&self) -> &ChannelCommands {
        &self.channels
    }

    /// `time_usec` of the last HIL_SENSOR sent (0 before the first).
    pub fn last_sensor_time_us(&self) -> u64 {
        self.last_sensor_us
    }

    /// The HIL_STATE_QUATERNION interval PX4 asked for, us (None: not sent).
    pub fn ground_truth_interval_us(&self) -> Option<u64> {
        self.ground_truth_interval_us
    }

    /// The wall time at which [`Px4Session::poll`] has something to do.
    pub fn next_deadline(&self) -> Duration {
        match self.phase {
            Phase::Freewheel | Phase::RealTime => self.next_step_at,
            Phase::Lockstep if self.pending => self.next_step_at,
            Phase::Lockstep => match self.awaiting_since {
                Some(t) => (t + self.lockstep_timeout).max(self.next_step_at),
                None => self.next_step_at,
            },
        }
    }

    /// Do what is due at `now`: a freewheel step, a paced lockstep step, or a timeout step.
    /// At most one step per call; returns whether the world stepped. Messages to send are
    /// appended to `out`.
    pub fn poll(&mut self, plant: &mut Plant, now: Duration, out: &mut Vec<MavMessage>) -> bool {
        match self.phase {
            Phase::Freewheel => {
                if now < self.next_step_at {
                    return false;
                }
                self.counters.freewheel_steps += 1;
                self.step(plant, out);
                let period = Speed::of(plant.world()).freewheel_period(self.dt_s);
                self.next_step_at = pace(self.next_step_at, period, now);
                true
            }
            Phase::Lockstep => {
                if self.pending {
                    if now < self.next_step_at {
                        return false;
                    }
                    self.pending = false;
                    self.counters.lockstep_steps += 1;
                } else {
                    let Some(since) = self.awaiting_since else {
                        return false;
                    };
                    if now < (since + self.lockstep_timeout).max(self.next_step_at) {
                        return false;
                    }
                    self.counters.lockstep_timeouts += 1;
                    let quiet = self
                        .last_timeout_warning
                        .is_some_and(|t| now < t + Duration::from_secs(1));
                    if !quiet {
                        tracing::warn!(
                            sim_time_s = plant.world().time_s(),
                            timeouts = self.counters.lockstep_timeouts,
                            "no HIL_ACTUATOR_CONTROLS within {} ms: stepping anyway with the last controls",
                            self.lockstep_timeout.as_millis()
                        );
                        self.last_timeout_warning = Some(now);
                    }
                }
                self.step(plant, out);
                self.awaiting_since = Some(now);
                if let Some(p) = Speed::of(plant.world()).lockstep_period(self.dt_s) {
                    self.next_step_at = pace(self.next_step_at, p, now);
                } else {
                    self.next_step_at = now;
                }
                true
            }
            Phase::RealTime => {
                if now < self.next_step_at {
                    return false;
                }
                self.real_time_step(plant, now, out);
                true
            }
        }
    }

    /// Real time: the step due at `now` and the whole intervals it is late by, in one
    /// HIL_SENSOR (module documentation, 5).
    fn real_time_step(&mut self, plant: &mut Plant, now: Duration, out: &mut Vec<MavMessage>) {
        let period = self.emit_period.as_nanos().max(1);
        let late = now - self.next_step_at;
        let owed = (late.as_nanos() / period) as u64;
        let most = (MAX_CATCH_UP.as_nanos() / period) as u64;
        let caught = owed.min(most);
        let intervals = 1 + caught;
        if caught > 0 {
            self.counters.late_wakeups += 1;
            self.counters.catch_up_steps += caught * self.emit_every;
        }
        if owed > most {
            self.counters.dropped_steps += (owed - most) * self.emit_every;
            self.next_step_at = now + self.emit_period;
            let quiet = self
                .last_drop_warning
                .is_some_and(|t| now < t + Duration::from_secs(1));
            if !quiet {
                tracing::warn!(
                    sim_time_s = plant.world().time_s(),
                    dropped_steps = self.counters.dropped_steps,
                    "the plant woke {} ms late, more than the {} ms one HIL_SENSOR makes up \
                     for: the world's clock falls behind the wall clock by the rest",
                    late.as_millis(),
                    MAX_CATCH_UP.as_millis()
                );
                self.last_drop_warning = Some(now);
            }
        } else {
            self.next_step_at += self.emit_period * intervals as u32;
        }
        let steps = intervals * self.emit_every;
        let mut interval = fields::Interval::default();
        for _ in 0..steps {
            self.step_world(plant);
            interval.add(plant.world().sensors());
        }
        self.counters.real_time_steps += steps;
        let readings = interval.readings(plant.world().sensors());
        self.emit(plant.world(), &readings, out);
    }

    /// Handle one message from PX4 at `now`; returns whether the world stepped.
    pub fn on_message(
        &mut self,
        plant: &mut Plant,
        now: Duration,
        header: &MavHeader,
        message: &MavMessage,
        out: &mut Vec<MavMessage>,
    ) -> bool {
        match message {
            MavMessage::HIL_ACTUATOR_CONTROLS(d) => self.on_actuators(plant, now, d, out),
            MavMessage::COMMAND_LONG(c) => {
                self.counters.commands += 1;
                self.on_command(header, c, out);
                false
            }
            MavMessage::HEARTBEAT(h) => {
                self.counters.heartbeats += 1;
                if self.counters.heartbeats == 1 {
                    tracing::info!(
                        system_id = header.system_id,
                        autopilot = ?h.autopilot,
                        base_mode = h.base_mode.bits(),
                        "autopilot heartbeat"
                    );
                }
                false
            }
            _ => {
                self.counters.ignored_messages += 1;
                false
            }
        }
    }

    fn on_actuators(
        &mut self,
        plant: &mut Plant,
        now: Duration,
        d: &HIL_ACTUATOR_CONTROLS_DATA,
        out: &mut Vec<MavMessage>,
    ) -> bool {
        self.counters.actuators += 1;
        let armed = d.mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
        let mut channels = [0.0; CHANNELS];
        if armed {
            // taken as sent: the world's channel sanitiser holds non-finite values, clamps
            // out-of-range ones and counts both when it reads them at the step
            for (&u, slot) in d.controls.iter().zip(channels.iter_mut()) {
                *slot = u as f64;
            }
        }
        let world = plant.world();
        if armed != self.armed {
            tracing::info!(
                sim_time_s = world.time_s(),
                "PX4 {}",
                if armed { "ARMED" } else { "disarmed" }
            );
        }
        self.channels = channels;
        self.armed = armed;
        match self.phase {
            Phase::Freewheel => {
                tracing::info!(
                    freewheel_steps = self.counters.freewheel_steps,
                    sim_time_s = world.time_s(),
                    "first HIL_ACTUATOR_CONTROLS: lockstep from now on"
                );
                self.phase = Phase::Lockstep;
                self.pending = true;
                if Speed::of(world).lockstep_period(self.dt_s).is_none() {
                    self.next_step_at = self.next_step_at.min(now);
                }
            }
            // the wall clock steps the world; these controls hold from the next step on
            Phase::RealTime => {}
            Phase::Lockstep => {
                let stale = d.time_usec != 0 && d.time_usec < self.last_sensor_us;
                if stale || self.pending {
                    self.counters.stale_actuators += 1;
                } else {
                    self.pending = true;
                }
            }
        }
        self.poll(plant, now, out)
    }

    fn on_command(&mut self, header: &MavHeader, c: &COMMAND_LONG_DATA, out: &mut Vec<MavMessage>) {
        let result = match c.command {
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => {
                let id = c.param1;
                let interval = c.param2;
                // on a board, PX4 takes HIL_STATE_QUATERNION as its own estimate
                let ground_truth = self.phase != Phase::RealTime;
                if ground_truth
                    && id == HIL_STATE_QUATERNION_DATA::ID as f32
                    && interval.is_finite()
                {
                    self.ground_truth_interval_us = if interval < 0.0 {
                        None
                    } else if interval == 0.0 {
                        Some(self.dt_us)
                    } else {
                        Some((interval as u64).max(1))
                    };
                    self.next_ground_truth_us = self.last_sensor_us + self.dt_us;
                    tracing::info!(
                        interval_us = ?self.ground_truth_interval_us,
                        "HIL_STATE_QUATERNION interval set"
                    );
                    MavResult::MAV_RESULT_ACCEPTED
                } else {
                    MavResult::MAV_RESULT_DENIED
                }
            }
            _ => MavResult::MAV_RESULT_UNSUPPORTED,
        };
        out.push(crate::link::codec::command_ack(header, c, result));
    }

    /// Step the world once with the held controls and queue the step's messages.
    fn step(&mut self, plant: &mut Plant, out: &mut Vec<MavMessage>) {
        self.step_world(plant);
        self.emit(plant.world(), plant.world().sensors(), out);
    }

    /// Step the world once with the held controls (zero while disarmed).
    fn step_world(&mut self, plant: &mut Plant) {
        let channels = if self.armed {
            self.channels
        } else {
            [0.0; CHANNELS]
        };
        plant.step(&channels, self.armed);
    }

    /// The messages of the step just taken, from the readings `r` (the step's, or those of
    /// a real-time interval): GPS (if a fix came), ground truth (if due), the
    /// rangefinder's sample (if it sampled), HIL_SENSOR last.
    fn emit(&mut self, world: &World, r: &SensorReadings, out: &mut Vec<MavMessage>) {
        let t_us = world.steps() * self.dt_us;
        let mut g = Guard(&mut self.counters.non_finite_outputs);

        if r.gps.updated {
            let v = &r.gps.value;
            out.push(MavMessage::HIL_GPS(HIL_GPS_DATA {
                time_usec: t_us,
                lat: units::deg_to_dege7(g.f64(v.lat_deg)),
                lon: units::deg_to_dege7(g.f64(v.lon_deg)),
                alt: units::m_to_mm(g.f64(v.alt_msl_m)),
                eph: units::m_to_cm_u16(g.f64(v.eph_m)),
                epv: units::m_to_cm_u16(g.f64(v.epv_m)),
                vel: units::mps_to_cmps_u16(g.f64(v.ground_speed_mps)),
                vn: units::mps_to_cmps_i16(g.f64(v.vel_ned_mps.x)),
                ve: units::mps_to_cmps_i16(g.f64(v.vel_ned_mps.y)),
                vd: units::mps_to_cmps_i16(g.f64(v.vel_ned_mps.z)),
                cog: units::deg_to_cdeg_heading(g.f64(v.course_deg)),
                fix_type: v.fix_type,
                satellites_visible: v.satellites,
                id: 0,
                yaw: 0,
            }));
            self.counters.gps_sent += 1;
        }

        if let Some(interval) = self.ground_truth_interval_us
            && t_us >= self.next_ground_truth_us
        {
            let a = world.aux();
            let q = quat_wxyz(&a.attitude_ned);
            let tas = a.aero.tas_mps;
            let eas = tas * (a.air.density_kgpm3 / 1.225).max(0.0).sqrt();
            out.push(MavMessage::HIL_STATE_QUATERNION(
                HIL_STATE_QUATERNION_DATA {
                    time_usec: t_us,
                    attitude_quaternion: [g.f32(q[0]), g.f32(q[1]), g.f32(q[2]), g.f32(q[3])],
                    rollspeed: g.f32(a.omega_earth_b.x),
                    pitchspeed: g.f32(a.omega_earth_b.y),
                    yawspeed: g.f32(a.omega_earth_b.z),
                    lat: units::deg_to_dege7(g.f64(a.geodetic.lat_rad.to_degrees())),
                    lon: units::deg_to_dege7(g.f64(a.geodetic.lon_rad.to_degrees())),
                    alt: units::m_to_mm(g.f64(a.geodetic.alt_m)),
                    vx: units::mps_to_cmps_i16(g.f64(a.velocity_ned_mps.x)),
                    vy: units::mps_to_cmps_i16(g.f64(a.velocity_ned_mps.y)),
                    vz: units::mps_to_cmps_i16(g.f64(a.velocity_ned_mps.z)),
                    ind_airspeed: units::mps_to_cmps_u16(g.f64(eas)),
                    true_airspeed: units::mps_to_cmps_u16(g.f64(tas)),
                    xacc: units::mps2_to_mmps2(g.f64(a.specific_force_b.x)),
                    yacc: units::mps2_to_mmps2(g.f64(a.specific_force_b.y)),
                    zacc: units::mps2_to_mmps2(g.f64(a.specific_force_b.z)),
                },
            ));
            self.next_ground_truth_us += interval;
            if self.next_ground_truth_us <= t_us {
                self.next_ground_truth_us = t_us + interval;
            }
            self.counters.ground_truth_sent += 1;
        }

        if let (Some(sample), Some(cfg)) = (r.rangefinder, &world.vehicle().sensors.rangefinder)
            && sample.updated
        {
            let time_boot_ms = (t_us / 1000).min(u32::MAX as u64) as u32;
            out.push(MavMessage::DISTANCE_SENSOR(fields::distance_sensor(
                cfg,
                &sample.value,
                time_boot_ms,
            )));
            self.counters.distance_sensors_sent += 1;
        }

        let imu = &r.imu.value;
        let mag = &r.mag.value;
        let baro = &r.baro.value;
        let diff_pa = r.airspeed.map_or(0.0, |a| a.value.diff_pressure_pa);
        out.push(MavMessage::HIL_SENSOR(HIL_SENSOR_DATA {
            time_usec: t_us,
            xacc: g.f32(imu.accel_b_mps2.x),
            yacc: g.f32(imu.accel_b_mps2.y),
            zacc: g.f32(imu.accel_b_mps2.z),
            xgyro: g.f32(imu.gyro_b_radps.x),
            ygyro: g.f32(imu.gyro_b_radps.y),
            zgyro: g.f32(imu.gyro_b_radps.z),
            xmag: g.f32(units::tesla_to_gauss(mag.field_b_t.x)),
            ymag: g.f32(units::tesla_to_gauss(mag.field_b_t.y)),
            zmag: g.f32(units::tesla_to_gauss(mag.field_b_t.z)),
            abs_pressure: g.f32(units::pa_to_hpa(baro.pressure_pa)),
            diff_pressure: g.f32(units::pa_to_hpa(diff_pa)),
            pressure_alt: g.f32(baro.pressure_alt_m),
            temperature: g.f32(units::kelvin_to_degc(baro.temperature_k)),
            fields_updated: HilSensorUpdatedFlags::from_bits_retain(
                hil_sensor_fields_updated(r) & FIELDS_MASK,
            ),
            id: 0,
        }));
        self.counters.sensors_sent += 1;
        self.last_sensor_us = t_us;
    }
}

#[cfg(test)]
mod tests;
