//! The world's simulation parameters ([`crate::sim::params`]): reading and setting them,
//! the time schedule of changes, and the faults they put in force.
//!
//! May use: [`crate::atmosphere`], [`crate::frames`], [`crate::sensors`], [`crate::units`],
//! [`crate::sim::params`], [`crate::sim::output`] (times in messages) and the rest of the
//! world ([`super`]); nothing above the simulation.
//!
//! One source of truth: the wind parameters read and write the wind model
//! (`SIM_WIND_SPD`/`SIM_WIND_DIR` its steady horizontal wind, `SIM_WIND_TURB` its Dryden
//! severity), `SIM_GPS_NOISE` the GPS model; the rest live here. Parameters outlive a reset
//! (an autopilot reconnecting does not heal the aircraft); the schedule restarts with the
//! time. Every change is logged with its simulation time (tracing, and
//! [`World::param_changes`] for the CSV log and the links).

use super::{CHANNELS, ChannelCommands, World};
use crate::atmosphere::Severity;
use crate::frames::Vec3;
use crate::sensors::SensorFaults;
use crate::sim::output::time_text;
use crate::sim::params::{Param, ParamChange, ParamError, ParamSchedule, Source, engine_mask_max};

/// Tesla per milligauss (`SIM_MAG_OFS_*` are in milligauss, as ArduPilot's).
const TESLA_PER_MILLIGAUSS: f64 = crate::units::TESLA_PER_GAUSS / 1000.0;

/// What the parameters put in force besides the wind and the sensor models.
#[derive(Clone, Debug)]
pub(super) struct Faults {
    /// `SIM_ENGINE_FAIL`: bit i set = propulsor i failed.
    engine_fail: u32,
    /// `SIM_ENGINE_MUL`: thrust and torque factor of a failed propulsor.
    engine_mul: f64,
    /// `SIM_SERVO_STUCK`: bit i set = channel i frozen at `stuck_at[i]`.
    servo_stuck: u32,
    stuck_at: ChannelCommands,
    /// The sensor faults in force (re-applied to the sensors after a reset).
    sensors: SensorFaults,
    /// `SIM_GPS_NOISE` once set (re-applied after a reset); None: the airframe's.
    gps_noise_m: Option<f64>,
    /// `SIM_WIND_DIR` as last set: the direction of a calm.
    wind_dir_deg: f64,
    /// `SIM_SPEEDUP`.
    speedup: f64,
    schedule: ParamSchedule,
    /// The next schedule entry due.
    next: usize,
    /// Every change applied, in order.
    log: Vec<ParamChange>,
}

impl Default for Faults {
    fn default() -> Self {
        Faults {
            engine_fail: 0,
            // a failed engine is dead unless told otherwise (ArduPilot's default is 1,
            // where SIM_ENGINE_FAIL alone changes nothing)
            engine_mul: 0.0,
            servo_stuck: 0,
            stuck_at: [0.0; CHANNELS],
            sensors: SensorFaults::default(),
            gps_noise_m: None,
            wind_dir_deg: 0.0,
            speedup: 1.0,
            schedule: ParamSchedule::default(),
            next: 0,
            log: Vec::new(),
        }
    }
}

impl Faults {
    /// The thrust (and torque) factor of propulsor `i`: 1 when healthy.
    pub(super) fn propulsor_factor(&self, i: usize) -> f64 {
        if i < 32 && self.engine_fail & (1 << i) != 0 {
            self.engine_mul
        } else {
            1.0
        }
    }

    /// The channels as the stuck servos leave them.
    pub(super) fn stick<'a>(
        &self,
        channels: &'a ChannelCommands,
        scratch: &'a mut ChannelCommands,
    ) -> &'a ChannelCommands {
        if self.servo_stuck == 0 {
            return channels;
        }
        *scratch = *channels;
        for (ch, c) in scratch.iter_mut().enumerate() {
            if self.servo_stuck & (1 << ch) != 0 {
                *c = self.stuck_at[ch];
            }
        }
        scratch
    }
}

/// Wind velocity NED of a wind of `speed_mps` from `from_deg` (clockwise from north).
fn wind_from(speed_mps: f64, from_deg: f64, down_mps: f64) -> Vec3 {
    let (s, c) = from_deg.to_radians().sin_cos();
    Vec3::new(-speed_mps * c, -speed_mps * s, down_mps)
}

fn severity_of(level: f64) -> Option<Severity> {
    match level as u8 {
        1 => Some(Severity::Light),
        2 => Some(Severity::Moderate),
        3 => Some(Severity::Severe),
        _ => None,
    }
}

fn bit(flag: bool) -> f64 {
    if flag { 1.0 } else { 0.0 }
}

impl World {
    /// The value of a parameter now.
    pub fn param(&self, p: Param) -> f64 {
        let f = &self.faults;
        let s = &f.sensors;
        let wind = self.env.wind.steady_ned();
        match p {
            Param::WindSpd => wind.x.hypot(wind.y),
            Param::WindDir => {
                if wind.x == 0.0 && wind.y == 0.0 {
                    f.wind_dir_deg
                } else {
                    (-wind.y).atan2(-wind.x).to_degrees().rem_euclid(360.0)
                }
            }
            Param::WindTurb => match self.env.wind.turbulence_severity() {
                None => 0.0,
                Some(Severity::Light) => 1.0,
                Some(Severity::Moderate) => 2.0,
                Some(Severity::Severe) => 3.0,
            },
            Param::GpsDisable => bit(s.gps_disabled),
            Param::GpsNoise => self.sensors.gps().horizontal_noise_sigma_m(),
            Param::EngineFail => f.engine_fail as f64,
            Param::EngineMul => f.engine_mul,
            Param::ServoStuck => f.servo_stuck as f64,
            Param::BaroDisable => bit(s.baro_disabled),
            Param::BaroDrift => s.baro_drift_mps,
            Param::MagDisable => bit(s.mag_disabled),
            Param::MagOfsX => s.mag_offset_b_t.x / TESLA_PER_MILLIGAUSS,
            Param::MagOfsY => s.mag_offset_b_t.y / TESLA_PER_MILLIGAUSS,
            Param::MagOfsZ => s.mag_offset_b_t.z / TESLA_PER_MILLIGAUSS,
            Param::AccBiasX => s.accel_bias_b_mps2.x,
            Param::AccBiasY => s.accel_bias_b_mps2.y,
            Param::AccBiasZ => s.accel_bias_b_mps2.z,
            Param::GyrBiasX => s.gyro_bias_b_radps.x,
            Param::GyrBiasY => s.gyro_bias_b_radps.y,
            Param::GyrBiasZ => s.gyro_bias_b_radps.z,
            Param::ArspdFail => bit(s.airspeed_blocked),
            Param::Speedup => f.speedup,
        }
    }

    /// Set a parameter from the next step on, after checking it against the registry (and,
    /// for `SIM_ENGINE_FAIL`, the vehicle's propulsor count); a refused value changes
    /// nothing. The change is logged with the simulation time and its source.
    pub fn set_param(&mut self, p: Param, value: f64, source: Source) -> Result<(), ParamError> {
        let max = (p == Param::EngineFail).then(|| engine_mask_max(self.vehicle.propulsors.len()));
        p.spec().check(value, max)?;
        self.apply_param(p, value);
        let change = ParamChange {
            t_s: self.time_s(),
            param: p,
            value,
            source,
        };
        tracing::info!(
            %source,
            "parameter {} set to {} at t = {} s",
            p.name(),
            value,
            time_text(change.t_s, self.dt_s)
        );
        self.faults.log.push(change);
        Ok(())
    }

    /// Set a parameter by name ([`World::set_param`]).
    pub fn set_param_by_name(
        &mut self,
        name: &str,
        value: f64,
        source: Source,
    ) -> Result<Param, ParamError> {
        let p = Param::from_name(name).ok_or_else(|| ParamError::UnknownName(name.into()))?;
        self.set_param(p, value, source).map(|_| p)
    }

    /// True when channel `ch` drives propulsors only and every one of them has failed
    /// outright (`SIM_ENGINE_FAIL` with `SIM_ENGINE_MUL` 0): its command moves nothing.
    pub fn channel_dead(&self, ch: usize) -> bool {
        let mut on_ch = self
            .vehicle
            .propulsors
            .iter()
            .enumerate()
            .filter(|(_, p)| p.channel == ch)
            .peekable();
        on_ch.peek().is_some()
            && self
                .vehicle
                .actuators
                .surfaces()
                .iter()
                .all(|s| s.channel != ch)
            && on_ch.all(|(i, _)| self.faults.propulsor_factor(i) == 0.0)
    }

    /// Every parameter change applied so far, in order (they outlive resets).
    pub fn param_changes(&self) -> &[ParamChange] {
        &self.faults.log
    }

    /// The schedule of changes in force ([`World::set_param_schedule`]).
    pub fn param_schedule(&self) -> &ParamSchedule {
        &self.faults.schedule
    }

    /// Changes that take effect at their simulation times (replacing any earlier schedule;
    /// entries already due fire at the next step).
    pub fn set_param_schedule(&mut self, schedule: ParamSchedule) {
        self.faults.next = 0;
        self.faults.schedule = schedule;
    }

    /// Fire the schedule entries due at the start of a step at time `t_s`.
    pub(super) fn apply_param_schedule(&mut self, t_s: f64) {
        // entries are checked at load; the time of a step is k dt, compared with a
        // tolerance of half a step so an entry at a multiple of dt fires on that step
        while let Some(&(at, p, v)) = self.faults.schedule.entries().get(self.faults.next) {
            if at > t_s + 0.5 * self.dt_s {
                break;
            }
            self.faults.next += 1;
            if let Err(e) = self.set_param(p, v, Source::Schedule) {
                tracing::error!(
                    "scheduled parameter change at t = {} s refused: {e}",
                    time_text(t_s, self.dt_s)
                );
            }
        }
    }

    /// After a reset: the schedule starts again, the sensor faults go back on the fresh
    /// sensors.
    pub(super) fn reapply_faults(&mut self) {
        self.faults.next = 0;
        self.sensors.set_faults(self.faults.sensors);
        if let Some(s) = self.faults.gps_noise_m {
            self.sensors.gps_mut().set_horizontal_noise_sigma_m(s);
        }
    }

    /// Put a checked value in force.
    fn apply_param(&mut self, p: Param, v: f64) {
        let steady = self.env.wind.steady_ned();
        let dir_now = self.param(Param::WindDir);
        let f = &mut self.faults;
        let s = &mut f.sensors;
        match p {
            Param::WindSpd => {
                self.env
                    .wind
                    .set_steady_ned(wind_from(v, dir_now, steady.z));
            }
            Param::WindDir => {
                let speed = steady.x.hypot(steady.y);
                f.wind_dir_deg = v;
                self.env.wind.set_steady_ned(wind_from(speed, v, steady.z));
            }
            Param::WindTurb => self.env.wind.set_turbulence_severity(severity_of(v)),
            Param::GpsDisable => s.gps_disabled = v != 0.0,
            Param::GpsNoise => {
                f.gps_noise_m = Some(v);
                self.sensors.gps_mut().set_horizontal_noise_sigma_m(v);
            }
            Param::EngineFail => f.engine_fail = v as u32,
            Param::EngineMul => f.engine_mul = v,
            Param::ServoStuck => {
                let mask = v as u32;
                for ch in 0..CHANNELS {
                    let newly = mask & (1 << ch) != 0 && f.servo_stuck & (1 << ch) == 0;
                    if newly {
                        f.stuck_at[ch] = self.actuators.held(ch);
                    }
                }
                f.servo_stuck = mask;
            }
            Param::BaroDisable => s.baro_disabled = v != 0.0,
            Param::BaroDrift => s.baro_drift_mps = v,
            Param::MagDisable => s.mag_disabled = v != 0.0,
            Param::MagOfsX => s.mag_offset_b_t.x = v * TESLA_PER_MILLIGAUSS,
            Param::MagOfsY => s.mag_offset_b_t.y = v * TESLA_PER_MILLIGAUSS,
            Param::MagOfsZ => s.mag_offset_b_t.z = v * TESLA_PER_MILLIGAUSS,
            Param::AccBiasX => s.accel_bias_b_mps2.x = v,
            Param::AccBiasY => s.accel_bias_b_mps2.y = v,
            Param::AccBiasZ => s.accel_bias_b_mps2.z = v,
            Param::GyrBiasX => s.gyro_bias_b_radps.x = v,
            Param::GyrBiasY => s.gyro_bias_b_radps.y = v,
            Param::GyrBiasZ => s.gyro_bias_b_radps.z = v,
            Param::ArspdFail => s.airspeed_blocked = v != 0.0,
            Param::Speedup => f.speedup = v,
        }
        let faults = self.faults.sensors;
        self.sensors.set_faults(faults);
    }
}
