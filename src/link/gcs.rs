//! The ground-station view: the plant as a vehicle in QGroundControl or MAVProxy, over UDP
//! (`--gcs udp:HOST:PORT`, 14550 by convention). Pure: the caller passes the wall time.
//!
//! May use: [`crate::airframe`], [`crate::frames`], [`crate::propulsion`], [`crate::sim`],
//! [`crate::units`] and the rest of [`crate::link`].
//!
//! Sent, on the wall clock (so a stalled simulation still shows a live link):
//! HEARTBEAT at 1 Hz (MAV_TYPE from the airframe, [`mav_type`]: a VTOL (lift rotors and
//! control surfaces: tiltrotor with tilting rotors, else fixed-rotor, PX4's standard VTOL),
//! quad/hexa/octo/tricopter by the number of lift rotors, fixed wing with an aerodynamic
//! model and control surfaces, generic otherwise (the NESC sphere and brick); MAV_AUTOPILOT_GENERIC; SAFETY_ARMED when the motors are armed;
//! the mode MAV_MODE_MANUAL, open-loop sticks, and for a fixed wing or a VTOL also custom mode
//! 0, the number GCSes read from ArduPlane's table as MANUAL, so MAVProxy prints `MANUAL`),
//! ATTITUDE at 10 Hz, GLOBAL_POSITION_INT at 5 Hz, VFR_HUD at 4 Hz (throttle = mean motor
//! command in percent), SYS_STATUS at 1 Hz (the sensors, healthy, and the link's MAVLink
//! errors in `errors_comm` / `drop_rate_comm`; no geofence present or enabled, and its health
//! bit set, "not breached", as ArduPilot sends it, so a GCS says no "fence breach"). The
//! plant's system id is `200 + instance` (PX4's own vehicle is `1 + instance`), component 1.
//!
//! SETUP_SIGNING is never acted on (counted, said once): the plant's signing key comes only
//! from `--gcs-key FILE` ([`super::signing`]).
//!
//! Flying from the GCS. With no autopilot connected, the plant free-runs in real time and a
//! GCS can fly it open loop: `COMMAND_LONG` MAV_CMD_COMPONENT_ARM_DISARM (400, param1 1/0)
//! arms and disarms, `MANUAL_CONTROL` moves the channels (addressed to the plant's system id
//! or to 0). While an autopilot flies (PX4 connected, and always on the ArduPilot link) both
//! are refused, counted.
//!
//! The manual mapping ([`ManualMixer`]), with the sticks normalised from +-1000: x pitch
//! (forward = nose down), y roll (right = right wing down), z throttle (0..1000 -> 0..1;
//! negative = 0), r yaw (positive = nose right, as QGroundControl and PX4 use it). An axis
//! sent as INT16_MAX ("invalid") reads 0.
//!
//! * Every motor channel gets the throttle.
//! * A multirotor (three or more rotors whose thrust axis is within 45 deg of body up) also
//!   gets differential commands: each rotor's share of roll, pitch and yaw is the sign and
//!   relative size of the moment a small increase of its command produces (computed once
//!   from the propulsion model, so any rotor layout and spin works), scaled so that a full
//!   stick changes a motor command by 0.1 (roll, pitch) or 0.15 (yaw).
//! * A control surface channel gets `-roll` through its aileron mix, `pitch` through its
//!   elevator mix and `-yaw` through its rudder mix (the aerodynamic sign conventions of
//!   crate::actuators: positive aileron rolls left, positive elevator pitches nose down,
//!   positive rudder yaws left), signed by the surface's own `reversed`, full stick = full
//!   command on the axis the channel serves most (a flap that also acts as an aileron gets
//!   its share: `mix.aileron / mix.flap` of full command).
//! * No stabilisation: the mapping is open loop. After 1 s without MANUAL_CONTROL the sticks
//!   read centred with zero throttle.

use crate::airframe::Vehicle;
use crate::propulsion::PropulsionInput;
use crate::sim::{CHANNELS, ChannelCommands, World};
use crate::units;
use mavlink::MavHeader;
use mavlink::dialects::common::{
    ATTITUDE_DATA, GLOBAL_POSITION_INT_DATA, HEARTBEAT_DATA, MANUAL_CONTROL_DATA, MavAutopilot,
    MavCmd, MavMessage, MavModeFlag, MavResult, MavState, MavSysStatusSensor,
    MavSysStatusSensorExtended, MavType, SYS_STATUS_DATA, VFR_HUD_DATA,
};
use std::time::Duration;

/// The plant's GCS system id is this plus the instance number.
pub const GCS_SYSTEM_ID_BASE: u8 = 200;

/// The plant's GCS system id for a PX4 instance: 200 + instance, wrapping within 200..=254
/// (255 is the ground station's own id by convention).
pub fn system_id(instance: u16) -> u8 {
    GCS_SYSTEM_ID_BASE + (instance % 55) as u8
}

/// Sticks read centred (throttle 0) this long after the last MANUAL_CONTROL.
pub const MANUAL_TIMEOUT: Duration = Duration::from_secs(1);

const HEARTBEAT_PERIOD: Duration = Duration::from_secs(1);
const ATTITUDE_PERIOD: Duration = Duration::from_millis(100);
const POSITION_PERIOD: Duration = Duration::from_millis(200);
const VFR_HUD_PERIOD: Duration = Duration::from_millis(250);
const SYS_STATUS_PERIOD: Duration = Duration::from_secs(1);

/// Differential motor command at full roll or pitch stick.
const ROTOR_ROLL_PITCH_GAIN: f64 = 0.1;
/// Differential motor command at full yaw stick.
const ROTOR_YAW_GAIN: f64 = 0.15;

/// Normalised stick positions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sticks {
    /// -1..1, forward = nose down.
    pub pitch: f64,
    /// -1..1, right = right wing down.
    pub roll: f64,
    /// 0..1.
    pub throttle: f64,
    /// -1..1, positive = nose right.
    pub yaw: f64,
}

impl Sticks {
    /// From MANUAL_CONTROL (see the module documentation).
    pub fn from_manual_control(m: &MANUAL_CONTROL_DATA) -> Sticks {
        let axis = |v: i16| {
            if v == i16::MAX {
                0.0
            } else {
                (v as f64 / 1000.0).clamp(-1.0, 1.0)
            }
        };
        Sticks {
            pitch: axis(m.x),
            roll: axis(m.y),
            throttle: axis(m.z).max(0.0),
            yaw: axis(m.r),
        }
    }
}

/// From sticks to channel commands, built once from the airframe.
#[derive(Clone, Debug, PartialEq)]
pub struct ManualMixer {
    throttle: [f64; CHANNELS],
    roll: [f64; CHANNELS],
    pitch: [f64; CHANNELS],
    yaw: [f64; CHANNELS],
    motor: [bool; CHANNELS],
    lift_rotors: usize,
}

impl ManualMixer {
    pub fn new(vehicle: &Vehicle) -> ManualMixer {
        let mut m = ManualMixer {
            throttle: [0.0; CHANNELS],
            roll: [0.0; CHANNELS],
            pitch: [0.0; CHANNELS],
            yaw: [0.0; CHANNELS],
            motor: [false; CHANNELS],
            lift_rotors: 0,
        };
        for p in &vehicle.propulsors {
            if p.channel < CHANNELS {
                m.throttle[p.channel] = 1.0;
                m.motor[p.channel] = true;
            }
        }
        let lift: Vec<_> = vehicle
            .propulsors
            .iter()
            .filter(|p| p.channel < CHANNELS && p.axis_b.z < -std::f64::consts::FRAC_1_SQRT_2)
            .collect();
        m.lift_rotors = lift.len();
        if lift.len() >= 3 {
            let input = PropulsionInput {
                v_air_b: crate::frames::Vec3::zeros(),
                omega_b: crate::frames::Vec3::zeros(),
                density_kgpm3: 1.225,
                altitude_m: 0.0,
            };
            let dm: Vec<_> = lift
                .iter()
                .map(|p| {
                    let hi = p.wrench(&p.steady_state(0.6, true), &input).wrench.moment_b;
                    let lo = p.wrench(&p.steady_state(0.5, true), &input).wrench.moment_b;
                    (p.channel, hi - lo)
                })
                .collect();
            let max_abs = |k: usize| {
                dm.iter()
                    .map(|(_, d)| d[k].abs())
                    .fold(0.0, f64::max)
                    .max(f64::MIN_POSITIVE)
            };
            let (mx, my, mz) = (max_abs(0), max_abs(1), max_abs(2));
            for (c, d) in &dm {
                m.roll[*c] += ROTOR_ROLL_PITCH_GAIN * d.x / mx;
                // stick forward asks for nose down: a negative pitching moment
                m.pitch[*c] -= ROTOR_ROLL_PITCH_GAIN * d.y / my;
                m.yaw[*c] += ROTOR_YAW_GAIN * d.z / mz;
            }
        }
        let mut surface_channel = [false; CHANNELS];
        for s in vehicle.actuators.surfaces() {
            let dir = (s.target_rad(1.0) - s.target_rad(0.0)).signum();
            if s.channel >= CHANNELS || dir == 0.0 || dir.is_nan() {
                continue;
            }
            m.roll[s.channel] -= s.mix[0] * dir;
            m.pitch[s.channel] += s.mix[1] * dir;
            m.yaw[s.channel] -= s.mix[2] * dir;
            surface_channel[s.channel] = true;
        }
        // full stick = full command on the axis the channel serves most (a flap's share of
        // roll stays a share)
        let mut flap = [0.0f64; CHANNELS];
        for s in vehicle.actuators.surfaces() {
            if s.channel < CHANNELS {
                flap[s.channel] = flap[s.channel].max(s.mix[3].abs());
            }
        }
        for (c, is_surface) in surface_channel.iter().enumerate() {
            let k = m.roll[c]
                .abs()
                .max(m.pitch[c].abs())
                .max(m.yaw[c].abs())
                .max(flap[c]);
            if *is_surface && k > 0.0 {
                m.roll[c] /= k;
                m.pitch[c] /= k;
                m.yaw[c] /= k;
            }
        }
        m
    }

    /// Lift rotors found (three or more make it a multirotor).
    pub fn lift_rotors(&self) -> usize {
        self.lift_rotors
    }

    /// Channel commands for the sticks: motors clamped to 0..1, servos to -1..1.
    pub fn channels(&self, s: &Sticks) -> ChannelCommands {
        let mut ch = [0.0; CHANNELS];
        for (c, out) in ch.iter_mut().enumerate() {
            let u = self.throttle[c] * s.throttle
                + self.roll[c] * s.roll
                + self.pitch[c] * s.pitch
                + self.yaw[c] * s.yaw;
            *out = if self.motor[c] {
                u.clamp(0.0, 1.0)
            } else {
                u.clamp(-1.0, 1.0)
            };
        }
        ch
    }
}

/// What the GCS counted. All counters only grow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GcsCounters {
    pub messages_sent: u64,
    pub manual_controls: u64,
    /// MANUAL_CONTROL or arm commands refused because an autopilot flies (PX4 connected,
    /// or the ArduPilot link).
    pub refused_while_px4: u64,
    pub commands: u64,
    /// Messages for another system, or of a kind the plant does not handle.
    pub ignored: u64,
    /// SETUP_SIGNING messages, never acted on.
    pub setup_signing: u64,
}

/// Link health the GCS reports in SYS_STATUS.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkHealth {
    pub frames: u64,
    pub errors: u64,
}

/// The ground-station side of the plant.
#[derive(Clone, Debug)]
pub struct Gcs {
    system_id: u8,
    mav_type: MavType,
    has_pitot: bool,
    mixer: ManualMixer,
    sticks: Sticks,
    last_manual: Option<Duration>,
    armed: bool,
    next_heartbeat: Duration,
    next_attitude: Duration,
    next_position: Duration,
    next_vfr_hud: Duration,
    next_sys_status: Duration,
    pub counters: GcsCounters,
}

/// The vehicle's MAV_TYPE (module documentation).
pub fn mav_type(vehicle: &Vehicle) -> MavType {
    let lift_rotors = ManualMixer::new(vehicle).lift_rotors();
    let surfaces = !vehicle.actuators.surfaces().is_empty();
    let tilting = vehicle.propulsors.iter().any(|p| p.tilt.is_some());
    match lift_rotors {
        n if n >= 3 && surfaces && tilting => MavType::MAV_TYPE_VTOL_TILTROTOR,
        n if n >= 3 && surfaces => MavType::MAV_TYPE_VTOL_FIXEDROTOR,
        3 => MavType::MAV_TYPE_TRICOPTER,
        4 => MavType::MAV_TYPE_QUADROTOR,
        6 => MavType::MAV_TYPE_HEXAROTOR,
        8 => MavType::MAV_TYPE_OCTOROTOR,
        _ if vehicle.aero.is_some() && surfaces => MavType::MAV_TYPE_FIXED_WING,
        _ => MavType::MAV_TYPE_GENERIC,
    }
}

/// Whether GCSes read the vehicle's custom modes from ArduPlane's table (fixed wing, VTOL).
fn plane_modes(t: MavType) -> bool {
    matches!(
        t,
        MavType::MAV_TYPE_FIXED_WING
            | MavType::MAV_TYPE_VTOL_TILTROTOR
            | MavType::MAV_TYPE_VTOL_FIXEDROTOR
    )
}

impl Gcs {
    pub fn new(vehicle: &Vehicle, system_id: u8, now: Duration) -> Gcs {
        let mixer = ManualMixer::new(vehicle);
        let mav_type = mav_type(vehicle);
        Gcs {
            system_id,
            mav_type,
            has_pitot: vehicle.sensors.airspeed.is_some(),
            mixer,
            sticks: Sticks::default(),
            last_manual: None,
            armed: false,
            next_heartbeat: now,
            next_attitude: now,
            next_position: now,
            next_vfr_hud: now,
            next_sys_status: now,
            counters: GcsCounters::default(),
        }
    }

    pub fn system_id(&self) -> u8 {
        self.system_id
    }

    pub fn mixer(&self) -> &ManualMixer {
        &self.mixer
    }

    /// Whether the GCS armed the vehicle (free-run mode only).
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// Forget arming and sticks (an autopilot took over, or the world was reset).
    pub fn disarm(&mut self) {
        self.armed = false;
        self.sticks = Sticks::default();
        self.last_manual = None;
    }

    /// The sticks at `now` (centred, zero throttle once MANUAL_CONTROL stopped).
    pub fn sticks(&self, now: Duration) -> Sticks {
        match self.last_manual {
            Some(t) if now < t + MANUAL_TIMEOUT => self.sticks,
            _ => Sticks::default(),
        }
    }

    /// Channel commands and arming for free-run flight at `now`.
    pub fn manual_channels(&self, now: Duration) -> (ChannelCommands, bool) {
        if !self.armed {
            return ([0.0; CHANNELS], false);
        }
        (self.mixer.channels(&self.sticks(now)), true)
    }

    fn for_us(&self, target: u8) -> bool {
        target == 0 || target == self.system_id
    }

    /// Handle one message from the GCS. `px4_connected`: an autopilot flies, manual
    /// control and arming are refused.
    pub fn on_message(
        &mut self,
        now: Duration,
        header: &MavHeader,
        message: &MavMessage,
        px4_connected: bool,
        out: &mut Vec<MavMessage>,
    ) {
        match message {
            MavMessage::MANUAL_CONTROL(m) if self.for_us(m.target) => {
                if px4_connected {
                    self.counters.refused_while_px4 += 1;
                    return;
                }
                self.counters.manual_controls += 1;
                self.sticks = Sticks::from_manual_control(m);
                self.last_manual = Some(now);
            }
            MavMessage::COMMAND_LONG(c) if self.for_us(c.target_system) => {
                self.counters.commands += 1;
                let result = match c.command {
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM if px4_connected => {
                        self.counters.refused_while_px4 += 1;
                        MavResult::MAV_RESULT_TEMPORARILY_REJECTED
                    }
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM if c.param1 == 1.0 => {
                        if !self.armed {
                            tracing::info!("armed from the GCS");
                        }
                        self.armed = true;
                        MavResult::MAV_RESULT_ACCEPTED
                    }
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM if c.param1 == 0.0 => {
                        if self.armed {
                            tracing::info!("disarmed from the GCS");
                        }
                        self.armed = false;
                        MavResult::MAV_RESULT_ACCEPTED
                    }
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => MavResult::MAV_RESULT_DENIED,
                    _ => MavResult::MAV_RESULT_UNSUPPORTED,
                };
                out.push(super::codec::command_ack(header, c, result));
            }
            MavMessage::SETUP_SIGNING(_) => {
                if self.counters.setup_signing == 0 {
                    tracing::warn!(
                        "SETUP_SIGNING from the ground station ignored: the plant's signing \
                         key is set only with --gcs-key FILE (docs/security.md)"
                    );
                }
                self.counters.setup_signing += 1;
            }
            _ => self.counters.ignored += 1,
        }
    }

    /// The next wall time at which telemetry is due.
    pub fn next_deadline(&self) -> Duration {
        self.next_heartbeat
            .min(self.next_attitude)
            .min(self.next_position)
            .min(self.next_vfr_hud)
            .min(self.next_sys_status)
    }

    /// Queue the telemetry due at `now`. `armed`: the motors are armed (by PX4 or the GCS).
    pub fn telemetry(
        &mut self,
        now: Duration,
        world: &World,
        armed: bool,
        health: LinkHealth,
        out: &mut Vec<MavMessage>,
    ) {
        let a = world.aux();
        let time_boot_ms = now.as_millis().min(u32::MAX as u128) as u32;
        let before = out.len();
        if due(&mut self.next_heartbeat, now, HEARTBEAT_PERIOD) {
            let mut mode = MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED;
            if plane_modes(self.mav_type) {
                // custom mode 0: MANUAL in the table GCSes read plane modes from
                mode |= MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
            }
            if armed {
                mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
            }
            out.push(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: self.mav_type,
                autopilot: MavAutopilot::MAV_AUTOPILOT_GENERIC,
                base_mode: mode,
                system_status: if armed {
                    MavState::MAV_STATE_ACTIVE
                } else {
                    MavState::MAV_STATE_STANDBY
                },
                mavlink_version: 3,
            }));
        }
        if due(&mut self.next_attitude, now, ATTITUDE_PERIOD) {
            out.push(MavMessage::ATTITUDE(ATTITUDE_DATA {
                time_boot_ms,
                roll: finite(a.euler.phi_rad),
                pitch: finite(a.euler.theta_rad),
                yaw: finite(a.euler.psi_rad),
                rollspeed: finite(a.omega_earth_b.x),
                pitchspeed: finite(a.omega_earth_b.y),
                yawspeed: finite(a.omega_earth_b.z),
            }));
        }
        let heading_deg = a.euler.psi_rad.to_degrees();
        if due(&mut self.next_position, now, POSITION_PERIOD) {
            let v = &a.velocity_ned_mps;
            out.push(MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                time_boot_ms,
                lat: units::deg_to_dege7(a.geodetic.lat_rad.to_degrees()),
                lon: units::deg_to_dege7(a.geodetic.lon_rad.to_degrees()),
                alt: units::m_to_mm(a.geodetic.alt_m),
                relative_alt: units::m_to_mm(-a.ned_from_home_m.z),
                vx: units::mps_to_cmps_i16(v.x),
                vy: units::mps_to_cmps_i16(v.y),
                vz: units::mps_to_cmps_i16(v.z),
                hdg: units::deg_to_cdeg_heading(heading_deg),
            }));
        }
        if due(&mut self.next_vfr_hud, now, VFR_HUD_PERIOD) {
            let v = &a.velocity_ned_mps;
            let propulsors = &world.vehicle().propulsors;
            let sum: f64 = propulsors
                .iter()
                .map(|p| world.actuators().motor_command(p.channel))
                .sum();
            let throttle = sum / propulsors.len().max(1) as f64;
            out.push(MavMessage::VFR_HUD(VFR_HUD_DATA {
                airspeed: finite(a.aero.tas_mps),
                groundspeed: finite(v.x.hypot(v.y)),
                alt: finite(a.geodetic.alt_m),
                climb: finite(-v.z),
                heading: (units::deg_to_cdeg_heading(heading_deg) / 100) as i16,
                throttle: (throttle * 100.0).round().clamp(0.0, 100.0) as u16,
            }));
        }
        if due(&mut self.next_sys_status, now, SYS_STATUS_PERIOD) {
            let mut sensors = MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_GYRO
                | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_ACCEL
                | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_MAG
                | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
                | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_GPS;
            if self.has_pitot {
                sensors |= MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE;
            }
            let total = health.frames + health.errors;
            let drop_rate = if total == 0 {
                0
            } else {
                (health.errors as f64 / total as f64 * 10_000.0).round() as u16
            };
            // no fence: not present, not enabled, and healthy (not breached), as ArduPilot
            // reports a vehicle without one
            let healthy = sensors | MavSysStatusSensor::MAV_SYS_STATUS_GEOFENCE;
            out.push(MavMessage::SYS_STATUS(SYS_STATUS_DATA {
                onboard_control_sensors_present: sensors,
                onboard_control_sensors_enabled: sensors,
                onboard_control_sensors_health: healthy,
                load: 0,
                voltage_battery: u16::MAX,
                current_battery: -1,
                drop_rate_comm: drop_rate,
                errors_comm: health.errors.min(u16::MAX as u64) as u16,
                errors_count1: 0,
                errors_count2: 0,
                errors_count3: 0,
                errors_count4: 0,
                battery_remaining: -1,
                onboard_control_sensors_present_extended: MavSysStatusSensorExtended::empty(),
                onboard_control_sensors_enabled_extended: MavSysStatusSensorExtended::empty(),
                onboard_control_sensors_health_extended: MavSysStatusSensorExtended::empty(),
            }));
        }
        self.counters.messages_sent += (out.len() - before) as u64;
    }
}

/// Whether a periodic message is due; moves its slot on (re-anchored when far behind).
fn due(next: &mut Duration, now: Duration, period: Duration) -> bool {
    if now < *next {
        return false;
    }
    *next += period;
    if *next <= now {
        *next = now + period;
    }
    true
}

/// A finite f32 for telemetry (NaN -> 0; the world never produces NaN, this is a guard).
fn finite(v: f64) -> f32 {
    let y = v as f32;
    if y.is_finite() { y } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vehicle(name: &str) -> Vehicle {
        let text = crate::airframe::builtin(name).expect("built-in airframe");
        Vehicle::from_toml(name, text).expect("valid airframe")
    }

    fn sticks(pitch: f64, roll: f64, throttle: f64, yaw: f64) -> Sticks {
        Sticks {
            pitch,
            roll,
            throttle,
            yaw,
        }
    }

    /// airframes/quadx.toml: ch0 front right CCW, ch1 rear left CCW, ch2 front left CW,
    /// ch3 rear right CW; "raising motors 2 + 3 (left side) rolls right, raising motors
    /// 1 + 3 (front) pitches up, raising the CCW pair 1 + 2 yaws right".
    #[test]
    fn quadx_sticks_move_the_motors_as_the_airframe_file_says() {
        let m = ManualMixer::new(&vehicle("quadx"));
        assert_eq!(m.lift_rotors(), 4);
        let hover = m.channels(&sticks(0.0, 0.0, 0.5, 0.0));
        assert_eq!(&hover[..5], &[0.5, 0.5, 0.5, 0.5, 0.0]);
        let d = |s: Sticks| -> Vec<f64> {
            let c = m.channels(&s);
            (0..4).map(|i| c[i] - 0.5).collect()
        };
        let roll_right = d(sticks(0.0, 1.0, 0.5, 0.0));
        assert!(
            roll_right[1] > 0.0 && roll_right[2] > 0.0,
            "left motors up: {roll_right:?}"
        );
        assert!(roll_right[0] < 0.0 && roll_right[3] < 0.0, "{roll_right:?}");
        let nose_down = d(sticks(1.0, 0.0, 0.5, 0.0));
        assert!(
            nose_down[1] > 0.0 && nose_down[3] > 0.0,
            "rear motors up: {nose_down:?}"
        );
        assert!(nose_down[0] < 0.0 && nose_down[2] < 0.0, "{nose_down:?}");
        let yaw_right = d(sticks(0.0, 0.0, 0.5, 1.0));
        assert!(
            yaw_right[0] > 0.0 && yaw_right[1] > 0.0,
            "CCW pair up: {yaw_right:?}"
        );
        assert!(yaw_right[2] < 0.0 && yaw_right[3] < 0.0, "{yaw_right:?}");
        // full stick: 0.1 (roll, pitch) and 0.15 (yaw) of differential command
        assert!(
            roll_right.iter().all(|x| (x.abs() - 0.1).abs() < 0.02),
            "{roll_right:?}"
        );
        assert!(
            yaw_right.iter().all(|x| (x.abs() - 0.15).abs() < 1e-9),
            "{yaw_right:?}"
        );
    }

    /// airframes/plane.toml (PX4 servo conventions): rudder ch2 "+: trailing edge right",
    /// motor ch4, left aileron ch5 "+: TE up (rolls left)", right aileron ch6 "+: TE up
    /// (rolls right)", elevator ch7 "+: TE up (nose up)".
    #[test]
    fn plane_sticks_move_the_surfaces_the_px4_way() {
        let m = ManualMixer::new(&vehicle("plane"));
        assert_eq!(m.lift_rotors(), 0);
        let c = m.channels(&sticks(0.0, 1.0, 0.0, 0.0));
        assert_eq!(
            (c[5], c[6]),
            (-1.0, 1.0),
            "roll right: left TE down, right TE up"
        );
        let c = m.channels(&sticks(1.0, 0.0, 0.0, 0.0));
        assert_eq!(c[7], -1.0, "stick forward: elevator TE down, nose down");
        let c = m.channels(&sticks(0.0, 0.0, 0.0, 1.0));
        assert_eq!(c[2], 1.0, "yaw right: rudder TE right");
        let c = m.channels(&sticks(0.0, 0.0, 0.8, 0.0));
        assert_eq!(c[4], 0.8, "throttle on the motor channel");
        assert!(c.iter().enumerate().all(|(i, v)| i == 4 || *v == 0.0));
    }

    #[test]
    fn gcs_system_ids_never_take_the_ground_stations_255() {
        assert_eq!(system_id(0), 200);
        assert_eq!(system_id(54), 254);
        assert_eq!(system_id(55), 200);
        assert!((0..=u16::MAX).all(|i| system_id(i) < 255));
    }

    #[test]
    fn manual_control_axes_are_normalised_and_invalid_axes_read_zero() {
        let s = Sticks::from_manual_control(&MANUAL_CONTROL_DATA {
            x: 500,
            y: -2000,
            z: -300,
            r: i16::MAX,
            ..MANUAL_CONTROL_DATA::DEFAULT
        });
        assert_eq!(s, sticks(0.5, -1.0, 0.0, 0.0));
    }

    #[test]
    fn sticks_fall_back_to_neutral_a_second_after_the_last_manual_control() {
        let v = vehicle("quadx");
        let mut g = Gcs::new(&v, 200, Duration::ZERO);
        let hdr = MavHeader::default();
        let mut out = Vec::new();
        let arm = MavMessage::COMMAND_LONG(mavlink::dialects::common::COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            param1: 1.0,
            target_system: 200,
            ..mavlink::dialects::common::COMMAND_LONG_DATA::DEFAULT
        });
        g.on_message(Duration::ZERO, &hdr, &arm, false, &mut out);
        assert!(g.armed());
        let full = MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
            z: 1000,
            ..MANUAL_CONTROL_DATA::DEFAULT
        });
        g.on_message(Duration::ZERO, &hdr, &full, false, &mut out);
        assert_eq!(g.manual_channels(Duration::from_millis(999)).0[0], 1.0);
        assert_eq!(g.manual_channels(MANUAL_TIMEOUT).0[0], 0.0);
        // refused while an autopilot flies
        g.on_message(Duration::ZERO, &hdr, &full, true, &mut out);
        assert_eq!(g.counters.refused_while_px4, 1);
    }
}
