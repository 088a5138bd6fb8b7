//! The plant as the links see it: the world, the PX4 session (when an autopilot is
//! connected), the ground-station view, the CSV log and the status line. Pure like the
//! session: the transport passes the wall time `now` and sends what lands in the
//! [`Outbox`]; nothing here touches a socket.
//!
//! Who steps the world:
//! * an autopilot connected: its [`Px4Session`] (freewheel, then lockstep);
//! * no autopilot but a GCS configured: the plant free-runs at `dt / speed` of wall time
//!   (1 x real time with `--speed max`) with the GCS's manual commands ([`Gcs`]);
//! * neither: nobody; the world waits at home.
//!
//! Every connect and disconnect of the autopilot resets the world to home at time zero
//! (`World::reset`), so each autopilot session starts fresh. The CSV log then moves on to
//! a new file (`log.csv`, `log-2.csv`, `log-3.csv`, ...), so that time never runs backwards
//! inside one file.

use super::codec::CodecCounters;
use super::gcs::{Gcs, GcsCounters, LinkHealth};
use super::params::{self, ParamCounters};
use super::px4::{Phase, Px4Config, Px4Counters, Px4Session, Speed};
use crate::sim::World;
use crate::sim::output::SessionLog;
use mavlink::MavHeader;
use mavlink::dialects::common::MavMessage;
use std::io;
use std::path::PathBuf;
use std::time::Duration;

/// Settings of the plant besides the world.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantConfig {
    pub px4: Px4Config,
    /// The plant's system id towards the GCS; None: no GCS.
    pub gcs_system_id: Option<u8>,
    /// CSV log path (crate::sim::output columns); None: no log.
    pub log: Option<PathBuf>,
    /// CSV rows per second of simulated time.
    pub log_rate_hz: f64,
    /// Wall time between status lines; None: no status line.
    pub status_period: Option<Duration>,
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            px4: Px4Config::default(),
            gcs_system_id: None,
            log: None,
            log_rate_hz: 50.0,
            status_period: Some(Duration::from_secs(1)),
        }
    }
}

/// What the plant wants sent after a call.
#[derive(Debug, Default)]
pub struct Outbox {
    /// To the autopilot, in order.
    pub px4: Vec<MavMessage>,
    /// To the ground station, in order.
    pub gcs: Vec<MavMessage>,
    /// A status line for stderr, when one is due.
    pub status: Option<String>,
}

impl Outbox {
    pub fn clear(&mut self) {
        self.px4.clear();
        self.gcs.clear();
        self.status = None;
    }
}

/// A snapshot of everything the plant counted, over all sessions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkStats {
    /// Autopilot sessions started (connections).
    pub sessions: u64,
    /// Autopilot sessions ended.
    pub disconnects: u64,
    /// Whether an autopilot is connected now, and its phase.
    pub phase: Option<Phase>,
    pub armed: bool,
    pub px4: Px4Counters,
    pub px4_codec: CodecCounters,
    pub gcs: GcsCounters,
    /// The parameter protocol on the GCS link.
    pub params: ParamCounters,
    pub gcs_codec: CodecCounters,
    /// Steps taken without an autopilot (GCS free-run).
    pub free_run_steps: u64,
    /// Physics steps over the plant's life.
    pub total_steps: u64,
    /// Simulated time of the current session, s.
    pub sim_time_s: f64,
    /// Simulated over wall time during the last status period.
    pub real_time_factor: f64,
    pub log_rows: u64,
    /// MAVLink messages that could not be sent (socket errors).
    pub send_errors: u64,
}

/// The plant.
pub struct Plant {
    world: World,
    cfg: PlantConfig,
    session: Option<Px4Session>,
    px4_totals: Px4Counters,
    gcs: Option<Gcs>,
    params: ParamCounters,
    free_run_next: Duration,
    free_run_steps: u64,
    log: Option<SessionLog>,
    log_every: u64,
    log_rows: u64,
    sessions: u64,
    disconnects: u64,
    total_steps: u64,
    px4_codec: CodecCounters,
    gcs_codec: CodecCounters,
    send_errors: u64,
    next_status: Duration,
    status_mark: (Duration, u64),
    real_time_factor: f64,
}

impl Plant {
    /// A plant around `world` (at its initial condition) at wall time `now`; opens the log.
    pub fn new(world: World, cfg: PlantConfig, now: Duration) -> io::Result<Plant> {
        let log = match &cfg.log {
            Some(p) => Some(SessionLog::open(p, 1, world.vehicle())?),
            None => None,
        };
        let steps_per_row = 1.0 / (cfg.log_rate_hz * world.dt_s());
        let log_every = if steps_per_row.is_finite() {
            steps_per_row.round().max(1.0) as u64
        } else {
            1
        };
        let gcs = cfg
            .gcs_system_id
            .map(|id| Gcs::new(world.vehicle(), id, now));
        let next_status = now + cfg.status_period.unwrap_or(Duration::ZERO);
        Ok(Plant {
            world,
            session: None,
            px4_totals: Px4Counters::default(),
            gcs,
            params: ParamCounters::default(),
            free_run_next: now,
            free_run_steps: 0,
            log,
            log_every,
            log_rows: 0,
            sessions: 0,
            disconnects: 0,
            total_steps: 0,
            px4_codec: CodecCounters::default(),
            gcs_codec: CodecCounters::default(),
            send_errors: 0,
            next_status,
            status_mark: (now, 0),
            real_time_factor: 0.0,
            cfg,
        })
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    pub fn session(&self) -> Option<&Px4Session> {
        self.session.as_ref()
    }

    pub fn gcs(&self) -> Option<&Gcs> {
        self.gcs.as_ref()
    }

    /// An autopilot connected at `now`: reset to home, start a session (its first sensor
    /// message goes out on the next [`Plant::poll`]).
    pub fn px4_connected(&mut self, now: Duration) {
        if let Some(s) = self.session.take() {
            self.px4_totals.add(&s.counters);
        }
        self.reset_world();
        if let Some(g) = &mut self.gcs {
            g.disarm();
        }
        self.sessions += 1;
        self.session = Some(Px4Session::new(self.cfg.px4, &self.world, now));
        tracing::info!(
            session = self.sessions,
            "autopilot connected: streaming HIL_SENSOR from home"
        );
    }

    /// The autopilot went away at `now`: log it, reset to home, wait for the next one.
    pub fn px4_disconnected(&mut self, now: Duration, reason: &str) {
        let Some(s) = self.session.take() else {
            return;
        };
        self.disconnects += 1;
        tracing::warn!(
            reason,
            sim_time_s = self.world.time_s(),
            steps = s.counters.sensors_sent,
            lockstep_timeouts = s.counters.lockstep_timeouts,
            "autopilot disconnected: back to home, waiting for the next connection"
        );
        self.px4_totals.add(&s.counters);
        self.reset_world();
        self.free_run_next = now;
    }

    fn reset_world(&mut self) {
        self.world.reset();
        SessionLog::next_session(&mut self.log);
    }

    /// A message from the autopilot.
    pub fn px4_message(
        &mut self,
        now: Duration,
        header: &MavHeader,
        message: &MavMessage,
        out: &mut Outbox,
    ) {
        let Some(s) = &mut self.session else {
            return;
        };
        if s.on_message(&mut self.world, now, header, message, &mut out.px4) {
            self.after_step();
        }
    }

    /// A message from the ground station.
    pub fn gcs_message(
        &mut self,
        now: Duration,
        header: &MavHeader,
        message: &MavMessage,
        out: &mut Outbox,
    ) {
        let px4 = self.session.is_some();
        if let Some(g) = &mut self.gcs {
            let id = g.system_id();
            if !params::on_message(&mut self.world, id, message, &mut self.params, &mut out.gcs) {
                g.on_message(now, header, message, px4, &mut out.gcs);
            }
        }
    }

    /// The transport's decoders' counters (shown in the status line and the stats).
    pub fn set_codec_counters(&mut self, px4: CodecCounters, gcs: CodecCounters) {
        self.px4_codec = px4;
        self.gcs_codec = gcs;
    }

    /// Count messages the transport could not send.
    pub fn count_send_errors(&mut self, n: u64) {
        self.send_errors += n;
    }

    /// The earliest wall time at which [`Plant::poll`] has something to do.
    pub fn next_deadline(&self) -> Duration {
        let mut t = match &self.session {
            Some(s) => s.next_deadline(),
            None if self.gcs.is_some() => self.free_run_next,
            None => Duration::MAX,
        };
        if let Some(g) = &self.gcs {
            t = t.min(g.next_deadline());
        }
        if self.cfg.status_period.is_some() {
            t = t.min(self.next_status);
        }
        t
    }

    /// Do what is due at `now`: at most one step, telemetry, the status line.
    pub fn poll(&mut self, now: Duration, out: &mut Outbox) {
        let stepped = match &mut self.session {
            Some(s) => s.poll(&mut self.world, now, &mut out.px4),
            None => match &self.gcs {
                Some(g) if now >= self.free_run_next => {
                    let (channels, armed) = g.manual_channels(now);
                    self.world.step(&channels, armed);
                    self.free_run_steps += 1;
                    let period = Speed::of(&self.world).freewheel_period(self.world.dt_s());
                    self.free_run_next += period;
                    if self.free_run_next + Duration::from_millis(50) < now {
                        self.free_run_next = now;
                    }
                    true
                }
                _ => false,
            },
        };
        if stepped {
            self.after_step();
        }
        let armed = self.armed();
        let health = LinkHealth {
            frames: self.px4_codec.frames + self.gcs_codec.frames,
            errors: self.px4_codec.errors() + self.gcs_codec.errors(),
        };
        if let Some(g) = &mut self.gcs {
            g.telemetry(now, &self.world, armed, health, &mut out.gcs);
        }
        if let Some(period) = self.cfg.status_period
            && now >= self.next_status
        {
            self.next_status = (self.next_status + period).max(now);
            let (t0, steps0) = self.status_mark;
            let wall = now.saturating_sub(t0).as_secs_f64();
            if wall > 0.0 {
                self.real_time_factor =
                    (self.total_steps - steps0) as f64 * self.world.dt_s() / wall;
            }
            self.status_mark = (now, self.total_steps);
            out.status = Some(self.status_line());
        }
    }

    /// Whether the motors are armed (by the autopilot or the GCS).
    pub fn armed(&self) -> bool {
        match &self.session {
            Some(s) => s.armed(),
            None => self.gcs.as_ref().is_some_and(|g| g.armed()),
        }
    }

    fn after_step(&mut self) {
        self.total_steps += 1;
        self.log_rows += SessionLog::log_step(&mut self.log, &self.world, self.log_every);
    }

    /// Flush the log (at shutdown).
    pub fn finish(&mut self) {
        SessionLog::flush(&mut self.log);
    }

    /// Everything counted so far.
    pub fn stats(&self) -> LinkStats {
        let mut px4 = self.px4_totals;
        if let Some(s) = &self.session {
            px4.add(&s.counters);
        }
        LinkStats {
            sessions: self.sessions,
            disconnects: self.disconnects,
            phase: self.session.as_ref().map(|s| s.phase()),
            armed: self.armed(),
            px4,
            px4_codec: self.px4_codec,
            gcs: self.gcs.as_ref().map(|g| g.counters).unwrap_or_default(),
            params: self.params,
            gcs_codec: self.gcs_codec,
            free_run_steps: self.free_run_steps,
            total_steps: self.total_steps,
            sim_time_s: self.world.time_s(),
            real_time_factor: self.real_time_factor,
            log_rows: self.log_rows,
            send_errors: self.send_errors,
        }
    }

    /// The once-a-second status line.
    pub fn status_line(&self) -> String {
        let s = self.stats();
        let who = match s.phase {
            Some(Phase::Freewheel) => "PX4 connected, freewheeling",
            Some(Phase::Lockstep) => "PX4 lockstep",
            None if self.gcs.is_some() => "no autopilot, GCS free-run",
            None => "waiting for PX4",
        };
        let bad_controls = s.px4.non_finite_controls + s.px4.out_of_range_controls;
        let last_param = match self.world.param_changes().last() {
            Some(c) => format!(
                " | last param {}={} at {:.2} s ({})",
                c.param.name(),
                c.value,
                c.t_s,
                c.source
            ),
            None => String::new(),
        };
        format!(
            "sixdof: t {:.2} s | {:.2}x real time | {who}{}{} | steps {} | lockstep timeouts {} stale {} | drops px4 {} gcs {} | bad controls {} | NaN out {}{last_param}",
            s.sim_time_s,
            s.real_time_factor,
            if s.armed { ", ARMED" } else { "" },
            if self.world.held() {
                ", held in the air until armed"
            } else {
                ""
            },
            self.world.steps(),
            s.px4.lockstep_timeouts,
            s.px4.stale_actuators,
            s.px4_codec.errors(),
            s.gcs_codec.errors(),
            bad_controls,
            s.px4.non_finite_outputs,
        )
    }
}
