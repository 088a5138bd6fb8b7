//! The plant as every link protocol sees it: the world and what is recorded of it, the CSV
//! session log (a new file per autopilot session, one row every so many steps), the step,
//! session and disconnect counts, and the counts of the world's channel sanitiser summed
//! over resets; plus the wall-clock policy the links share: the pace ([`Speed`], the
//! world's `SIM_SPEEDUP`), the re-anchoring of a paced schedule that fell behind
//! ([`pace`]) and the lockstep timeout.
//!
//! A protocol steps the world only through [`Plant::step`], so every step is counted and
//! logged in one place, and resets it only through [`Plant::reset`], so the log moves on to
//! the next file and the sanitiser's counts survive. Pure: no sockets, no clock.
//!
//! May use: [`crate::sim`] (the world, its log, its parameters, a front end's probe) and
//! [`crate::channels`].

use crate::channels::{CHANNELS, ChannelCommands};
use crate::sim::output::SessionLog;
use crate::sim::{Param, Probe, Source, World};
use std::io;
use std::path::PathBuf;
use std::time::Duration;

/// The default lockstep timeout: after this much wall time without the autopilot's answer a
/// lockstep link steps anyway.
pub const DEFAULT_LOCKSTEP_TIMEOUT: Duration = Duration::from_millis(100);

/// A paced schedule more than this far behind re-anchors at the present instead of
/// bursting.
pub const MAX_LAG: Duration = Duration::from_millis(50);

/// The slot after `next`, `period` later, re-anchored at `now` when more than [`MAX_LAG`]
/// behind.
pub fn pace(next: Duration, period: Duration, now: Duration) -> Duration {
    let t = next + period;
    if t + MAX_LAG < now { now } else { t }
}

/// How fast the simulation may run against the wall clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Speed {
    /// A multiple of real time (1.0 = real time), > 0.
    Factor(f64),
    /// As fast as the autopilot answers (freewheeling at 1 x real time).
    Max,
}

impl Default for Speed {
    fn default() -> Self {
        Speed::Factor(1.0)
    }
}

impl std::str::FromStr for Speed {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s.eq_ignore_ascii_case("max") {
            return Ok(Speed::Max);
        }
        match s.parse::<f64>() {
            Ok(f) if f > 0.0 && f.is_finite() => Ok(Speed::Factor(f)),
            _ => Err(format!("expected a speed factor > 0 or `max`, got `{s}`")),
        }
    }
}

impl std::fmt::Display for Speed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Speed::Factor(x) => write!(f, "{x}"),
            Speed::Max => write!(f, "max"),
        }
    }
}

impl Speed {
    /// The speed a world's `SIM_SPEEDUP` asks for: a factor, or `max` for 0.
    pub fn of(world: &World) -> Speed {
        match world.param(Param::Speedup) {
            k if k > 0.0 && k.is_finite() => Speed::Factor(k),
            _ => Speed::Max,
        }
    }

    /// The value of `SIM_SPEEDUP` for this speed (0 for `max`).
    pub fn as_param(self) -> f64 {
        match self {
            Speed::Factor(k) => k,
            Speed::Max => 0.0,
        }
    }

    /// Wall time per step of `dt_s` while freewheeling (or free-running for a GCS), at most
    /// [`MAX_STEP_PERIOD`].
    pub fn freewheel_period(self, dt_s: f64) -> Duration {
        match self {
            Speed::Factor(k) => step_period(dt_s / k),
            Speed::Max => step_period(dt_s),
        }
    }

    /// Wall time per step in lockstep, at most [`MAX_STEP_PERIOD`]; None: no pacing.
    pub fn lockstep_period(self, dt_s: f64) -> Option<Duration> {
        match self {
            Speed::Factor(k) => Some(step_period(dt_s / k)),
            Speed::Max => None,
        }
    }
}

/// The longest wall time a paced step waits, however slow the pace asked: `SIM_SPEEDUP`
/// takes any number in its range, a subnormal one too, whose `dt / k` is no representable
/// duration (4e42 s at 1.4e-45), and a pace slower than a step a second would keep the
/// next change of speed waiting for the slot already scheduled.
pub const MAX_STEP_PERIOD: Duration = Duration::from_secs(1);

/// `seconds` of wall time per step, capped at [`MAX_STEP_PERIOD`] (infinity too).
fn step_period(seconds: f64) -> Duration {
    if seconds < MAX_STEP_PERIOD.as_secs_f64() {
        Duration::from_secs_f64(seconds.max(0.0))
    } else {
        MAX_STEP_PERIOD
    }
}

/// Control values the world's channel sanitiser rejected ([`crate::channels::Sanitiser`]):
/// each channel of each step counts once.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ControlCounters {
    /// NaN or infinite values (held at the channel's last good value).
    pub non_finite: u64,
    /// Values outside the channel's range (clamped).
    pub out_of_range: u64,
}

impl ControlCounters {
    /// The counts of `world`'s sanitiser since its last reset.
    pub fn of(world: &World) -> ControlCounters {
        let a = world.actuators();
        ControlCounters {
            non_finite: (0..CHANNELS).map(|c| a.non_finite_count(c)).sum(),
            out_of_range: (0..CHANNELS).map(|c| a.out_of_range_count(c)).sum(),
        }
    }

    /// Field-wise sum.
    pub fn add(&mut self, o: &ControlCounters) {
        self.non_finite += o.non_finite;
        self.out_of_range += o.out_of_range;
    }

    /// Every rejected value.
    pub fn total(&self) -> u64 {
        self.non_finite + self.out_of_range
    }
}

/// The world, its CSV session log and its counts (module documentation).
pub struct Plant {
    world: World,
    log: Option<SessionLog>,
    log_rate_hz: f64,
    log_every: u64,
    log_rows: u64,
    total_steps: u64,
    sessions: u64,
    disconnects: u64,
    /// The sanitiser's counts of the worlds before the last reset or rebuild.
    banked: ControlCounters,
    lockstep_timeout: Duration,
    /// A front end's probe ([`crate::sim::probe`]): told every step, reset and session.
    probe: Option<Probe>,
}

/// Steps per CSV row for `rate_hz` rows per simulated second at step `dt_s` (at least 1).
fn log_stride(rate_hz: f64, dt_s: f64) -> u64 {
    let steps_per_row = 1.0 / (rate_hz * dt_s);
    if steps_per_row.is_finite() {
        steps_per_row.round().max(1.0) as u64
    } else {
        1
    }
}

impl Plant {
    /// A plant around `world` (at its initial condition): opens the log at `log` (None: no
    /// log), `log_rate_hz` rows per simulated second.
    pub fn new(
        world: World,
        log: Option<&PathBuf>,
        log_rate_hz: f64,
        lockstep_timeout: Duration,
    ) -> io::Result<Plant> {
        let log = match log {
            Some(p) => Some(SessionLog::open(p, 1, world.vehicle())?),
            None => None,
        };
        Ok(Plant {
            log_every: log_stride(log_rate_hz, world.dt_s()),
            world,
            log,
            log_rate_hz,
            log_rows: 0,
            total_steps: 0,
            sessions: 0,
            disconnects: 0,
            banked: ControlCounters::default(),
            lockstep_timeout,
            probe: None,
        })
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    /// The world for what changes it besides a step (the parameter protocol).
    pub(crate) fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// Show the world to a front end from now on (its probe was made of this world).
    pub fn observe(&mut self, probe: Probe) {
        self.probe = Some(probe);
    }

    /// One physics step with these channel commands; counted, logged and shown to the front
    /// end.
    pub fn step(&mut self, channels: &ChannelCommands, armed: bool) {
        let running = self.world.stop().is_none();
        self.world.step(channels, armed);
        if running && let Some(why) = self.world.stop_message() {
            tracing::error!("{why}");
        }
        self.total_steps += 1;
        self.log_rows += SessionLog::log_step(&mut self.log, &self.world, self.log_every);
        if let Some(p) = &mut self.probe {
            p.after_step(&self.world, armed);
        }
    }

    /// Back to the initial condition at time zero: the sanitiser's counts are kept, the log
    /// moves on to its next file (created with its first row).
    pub fn reset(&mut self) {
        self.banked.add(&ControlCounters::of(&self.world));
        self.world.reset();
        self.next_log_file();
        if let Some(p) = &mut self.probe {
            p.reset(&self.world);
        }
    }

    /// Rows from now on go to the next log file (when this one has rows).
    pub fn next_log_file(&mut self) {
        SessionLog::next_session(&mut self.log);
    }

    /// Put another world in place (the same vehicle at another step): the sanitiser's counts
    /// are kept, the log stride follows the new step, and the parameters set live on the old
    /// world are set again on the new one (they outlive a reset, and so a rebuild).
    pub fn replace_world(&mut self, mut world: World) {
        self.banked.add(&ControlCounters::of(&self.world));
        for c in self.world.param_changes() {
            if c.source == Source::Live
                && let Err(e) = world.set_param(c.param, c.value, Source::Live)
            {
                tracing::warn!(
                    "{} not carried over to the rebuilt world: {e}",
                    c.param.name()
                );
            }
        }
        self.log_every = log_stride(self.log_rate_hz, world.dt_s());
        self.world = world;
        if let Some(p) = &mut self.probe {
            p.rebuilt(&self.world);
        }
    }

    /// Count a new autopilot session; returns its number (from 1).
    pub fn begin_session(&mut self) -> u64 {
        self.sessions += 1;
        if let Some(p) = &mut self.probe {
            p.connected(self.world.time_s());
        }
        self.sessions
    }

    /// Count the end of an autopilot session (a disconnect, a restart).
    pub fn end_session(&mut self) {
        self.disconnects += 1;
        if let Some(p) = &mut self.probe {
            p.disconnected(self.world.time_s());
        }
    }

    /// Autopilot sessions begun.
    pub fn sessions(&self) -> u64 {
        self.sessions
    }

    /// Autopilot sessions ended.
    pub fn disconnects(&self) -> u64 {
        self.disconnects
    }

    /// Physics steps over the plant's life.
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }

    pub fn log_rows(&self) -> u64 {
        self.log_rows
    }

    /// Every control value the sanitiser rejected, over all sessions.
    pub fn controls(&self) -> ControlCounters {
        let mut c = self.banked;
        c.add(&ControlCounters::of(&self.world));
        c
    }

    /// Wall time a lockstep link waits for the autopilot before stepping anyway.
    pub fn lockstep_timeout(&self) -> Duration {
        self.lockstep_timeout
    }

    /// Flush the log and hand the front end what it has queued (at shutdown).
    pub fn finish(&mut self) {
        SessionLog::flush(&mut self.log);
        if let Some(p) = &mut self.probe {
            p.finish(&self.world);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::{RunConfig, world_at_rate, world_for};

    fn plant(world: World) -> Plant {
        Plant::new(world, None, 50.0, DEFAULT_LOCKSTEP_TIMEOUT).expect("no log")
    }

    /// quadx: channels 0..3 are motors. A NaN and a 7 on armed motor channels count once
    /// each per step; disarmed, nothing is read; a reset keeps the counts.
    #[test]
    fn the_sanitisers_counts_survive_resets_and_rebuilds() {
        let mut p = plant(world_for(&RunConfig::default()).expect("quadx"));
        let mut ch = [0.0; CHANNELS];
        ch[0] = f64::NAN;
        ch[1] = 7.0;
        p.step(&ch, true);
        p.step(&ch, false);
        assert_eq!(
            p.controls(),
            ControlCounters {
                non_finite: 1,
                out_of_range: 1
            }
        );
        p.reset();
        assert_eq!(p.world().steps(), 0);
        p.step(&ch, true);
        assert_eq!(p.controls().total(), 4);
        p.replace_world(world_for(&RunConfig::default()).expect("quadx"));
        p.step(&ch, true);
        assert_eq!(p.controls().total(), 6);
        assert_eq!(p.total_steps(), 4);
    }

    /// Any factor in SIM_SPEEDUP's range has a period: dt / k, capped at one step a second
    /// (a subnormal factor, whose dt / k overflows a duration, included).
    #[test]
    fn every_speed_factor_in_range_paces_at_most_a_step_a_second() {
        let dt = 0.004;
        let at = |k: f64| Speed::Factor(k).freewheel_period(dt);
        assert_eq!(at(2.0), Duration::from_millis(2));
        assert_eq!(
            Speed::Factor(0.5).lockstep_period(dt),
            Some(Duration::from_millis(8))
        );
        for k in [
            0.004,
            1e-9,
            1e-30,
            f64::from_bits(1),
            f64::from(f32::from_bits(1)),
        ] {
            assert_eq!(at(k), MAX_STEP_PERIOD, "k = {k:e}");
            assert_eq!(Speed::Factor(k).lockstep_period(dt), Some(MAX_STEP_PERIOD));
        }
        assert_eq!(at(1000.0), Duration::from_micros(4));
    }

    /// A parameter set live outlives a rebuild at another step; one from the file is the
    /// new world's own.
    #[test]
    fn a_rebuilt_world_keeps_the_parameters_set_live() {
        let cfg = RunConfig::default();
        let mut p = plant(world_at_rate(&cfg, 1200.0).expect("quadx"));
        p.world_mut()
            .set_param(Param::WindSpd, 8.0, Source::Live)
            .expect("in range");
        p.replace_world(world_at_rate(&cfg, 400.0).expect("quadx"));
        assert_eq!(p.world().dt_s(), 1.0 / 400.0);
        assert!((p.world().param(Param::WindSpd) - 8.0).abs() < 1e-12);
        assert_eq!(p.log_every, 8, "50 rows per second at 400 Hz");
    }
}
