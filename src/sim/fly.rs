//! Headless flight of a scenario: as fast as it can, CSV out.
//!
//! May use: the rest of [`crate::sim`] (the scenario, the CSV log, the probe of a front
//! end); nothing above the simulation.

use super::output::CsvLog;
use super::probe::{Observer, Probe};
use super::scenario::Scenario;
use super::world::World;
use std::io::{self, Write};
use std::time::Instant;

/// How a headless run ended.
#[derive(Clone, Debug)]
pub struct FlightSummary {
    pub steps: u64,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub rows: u64,
    /// Set when the state stopped being finite: the time of the first bad step.
    pub diverged_at_s: Option<f64>,
    /// Set when the vehicle crashed: the time and what happened. The log's last row is the
    /// state at the impact.
    pub crashed: Option<Crash>,
    /// Set when a signal stopped the flight ([`super::interrupt`]): the simulated time it
    /// stopped at. The log ends with the last whole row before it.
    pub interrupted_at_s: Option<f64>,
}

/// A crash that ended a flight.
#[derive(Clone, Debug, PartialEq)]
pub struct Crash {
    pub t_s: f64,
    /// What happened, in one line (the ground model's description).
    pub message: String,
}

/// Which steps get a CSV row: every `stride` steps when the output period is a whole number
/// of steps, otherwise the first step at or after each output time.
struct OutputClock {
    stride: Option<u64>,
    period_s: f64,
    next_row: u64,
}

impl OutputClock {
    fn new(dt_s: f64, rate_hz: Option<f64>) -> Self {
        let Some(rate) = rate_hz else {
            return OutputClock {
                stride: Some(1),
                period_s: dt_s,
                next_row: 0,
            };
        };
        let per = 1.0 / (rate * dt_s);
        let stride =
            (per.round() >= 1.0 && (per - per.round()).abs() < 1e-9).then(|| per.round() as u64);
        OutputClock {
            stride,
            period_s: 1.0 / rate,
            next_row: 0,
        }
    }

    fn due(&mut self, step: u64, t_s: f64) -> bool {
        match self.stride {
            Some(s) => step.is_multiple_of(s),
            None => {
                if t_s + 1e-9 >= self.next_row as f64 * self.period_s {
                    while t_s + 1e-9 >= self.next_row as f64 * self.period_s {
                        self.next_row += 1;
                    }
                    true
                } else {
                    false
                }
            }
        }
    }
}

/// Fly `scenario`, writing CSV rows to `out`. A progress bar is drawn on stderr when
/// `progress` is set and stderr is a terminal.
pub fn fly<W: Write>(scenario: &Scenario, out: W, progress: bool) -> io::Result<FlightSummary> {
    fly_observed(scenario, out, progress, None)
}

/// [`fly`], shown to a front end (a viewer, a recording) as it flies: its probe samples the
/// world at the observer's rate ([`super::probe`]). The sensors run, so that the front end
/// sees what an autopilot would be told; the log is the same as without.
pub fn fly_observed<W: Write>(
    scenario: &Scenario,
    out: W,
    progress: bool,
    observer: Option<Observer>,
) -> io::Result<FlightSummary> {
    let mut world = scenario.world();
    let mut log = CsvLog::new(out, world.vehicle())?;
    let mut probe = observer.map(|o| {
        world.set_sensors_enabled(true);
        o.probe(&world)
    });
    let summary = fly_world(scenario, &mut world, progress, probe.as_mut(), &mut |w| {
        log.row(w)
    });
    if let Some(p) = &mut probe {
        p.finish(&world);
    }
    log.flush()?;
    summary
}

/// Fly `world` (built from `scenario`) to the scenario's end, a crash, a divergence or an
/// interrupt ([`super::interrupt::requested`], looked at before each step), handing it to
/// `on_row` at each output time of the scenario (and at a crash's impact), and to `probe`
/// after every step. The sensors run only with a probe.
pub fn fly_world(
    scenario: &Scenario,
    world: &mut World,
    progress: bool,
    mut probe: Option<&mut Probe>,
    on_row: &mut dyn FnMut(&World) -> io::Result<()>,
) -> io::Result<FlightSummary> {
    // The rows have no sensor columns: only a front end reads the sensors.
    world.set_sensors_enabled(probe.is_some());
    let steps = scenario.steps();
    let mut clock = OutputClock::new(scenario.config.dt_s, scenario.config.output_rate_hz);
    let bar = (progress && steps > 50_000).then(|| {
        let b = indicatif::ProgressBar::new(steps);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} steps {elapsed_precise} eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let start = Instant::now();
    let mut rows = 0;
    let mut diverged_at_s = None;
    let mut crashed = None;
    let mut interrupted_at_s = None;
    for i in 0..=steps {
        if clock.due(i, world.time_s()) {
            on_row(world)?;
            rows += 1;
        }
        if i == steps {
            break;
        }
        if super::interrupt::requested() {
            interrupted_at_s = Some(world.time_s());
            break;
        }
        let cmd = scenario.commands_at(world.time_s());
        world.step(&cmd, scenario.config.armed);
        if let Some(p) = probe.as_deref_mut() {
            p.after_step(world, scenario.config.armed);
        }
        match world.stop() {
            Some(super::Stop::Diverged { t_s }) => {
                diverged_at_s = Some(t_s);
                break;
            }
            Some(super::Stop::Crashed { t_s, reason }) => {
                on_row(world)?;
                rows += 1;
                let message = match &world.vehicle().ground {
                    Some(g) => g.crash_message(&reason),
                    None => format!("{reason:?}"),
                };
                crashed = Some(Crash { t_s, message });
                break;
            }
            None => {}
        }
        if let Some(b) = &bar
            && i % 10_000 == 0
        {
            b.set_position(i);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(FlightSummary {
        steps: world.steps(),
        sim_time_s: world.time_s(),
        wall_time_s: start.elapsed().as_secs_f64(),
        rows,
        diverged_at_s,
        crashed,
        interrupted_at_s,
    })
}
