//! Campaigns: many headless flights of one scenario with dispersed values, on all cores,
//! shardable across machines (`sixdof batch CAMPAIGN.toml --out DIR`). The file format,
//! the run table and the cluster recipes are in docs/campaigns.md.
//!
//! May use: [`crate::sim`] (scenarios, flights, the CSV log) and the rest of
//! [`crate::batch`]; nothing of [`crate::link`] (campaigns sit beside the links, above the
//! simulation).
//!
//! - Run i's scenario is a pure function of (campaign seed, i) ([`campaign`]); its flight is
//!   deterministic (`sim`), so a run re-flown alone (`--only I`) gives its row again, bit
//!   for bit, and shard I of N (the runs with index mod N = I) flies exactly those runs of
//!   the unsharded campaign: the shards' rows together are the campaign's, row for row.
//! - A run that diverges, crashes or whose draw the scenario refuses is a row with that
//!   outcome; nothing stops the campaign but a bad campaign file or an I/O failure.
//! - Each finished run is journalled (`DIR/runs.partial.csv`, flushed per row); `--resume`
//!   reads it back and flies only what is missing. A signal ([`crate::sim::interrupt`])
//!   stops the campaign between steps: the runs in flight are dropped unjournalled (they
//!   are flown again on `--resume`), no new run starts, and the journal keeps every
//!   finished run as a whole row. At the end the table is written in run
//!   order as `DIR/runs.csv` and `DIR/runs.parquet` and the journal removed.

pub mod campaign;
pub mod metrics;
pub mod table;

pub use campaign::{Campaign, ValueKind};

use crate::sim::Scenario;
use crate::sim::fly::{FlightSummary, fly_world};
use crate::sim::interrupt;
use crate::sim::output::{CsvLog, number_text, time_text};
use metrics::Tracker;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Instant;
use table::{Column, Journal, Row};

/// What `sixdof batch` is asked to do.
#[derive(Clone, Debug)]
pub struct BatchOptions {
    pub out: PathBuf,
    /// Fly only runs 0 .. n - 1 (default: the campaign's `runs`).
    pub runs: Option<u64>,
    /// `(i, n)`: only the runs whose index mod n is i.
    pub shard: Option<(u64, u64)>,
    /// Only these runs (a re-flight of chosen runs).
    pub only: Vec<u64>,
    /// Worker threads (default: every core).
    pub jobs: Option<usize>,
    /// Go on with a journal or table already in `out`.
    pub resume: bool,
    /// Write each run's CSV log to `out/logs/run-NNNNNN.csv`.
    pub logs: bool,
    /// Draw a progress bar on stderr (when it is a terminal).
    pub progress: bool,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    Completed,
    Crashed,
    Diverged,
    /// The scenario refused the run's draw (a value out of its range, ...).
    Invalid,
}

impl Outcome {
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Crashed => "crashed",
            Outcome::Diverged => "diverged",
            Outcome::Invalid => "invalid",
        }
    }
}

/// What a campaign did.
#[derive(Clone, Debug)]
pub struct BatchSummary {
    /// Runs flown now (not those found finished in the journal).
    pub flown: u64,
    /// Runs in the table.
    pub rows: u64,
    pub resumed: u64,
    pub outcomes: BTreeMap<&'static str, u64>,
    pub wall_s: f64,
    pub threads: usize,
    pub sim_s: f64,
    /// Whether a signal stopped the campaign (the table is then not written: the journal
    /// holds the finished runs for `--resume`).
    pub interrupted: bool,
}

/// The table's columns after `run`.
pub fn columns(c: &Campaign) -> Vec<Column> {
    let mut cols: Vec<Column> = c
        .dispersions
        .iter()
        .zip(c.value_kinds())
        .map(|(d, kind)| Column {
            name: d.key.clone(),
            kind,
            optional: false,
        })
        .collect();
    cols.push(Column {
        name: "outcome".into(),
        kind: ValueKind::Text,
        optional: false,
    });
    cols.push(Column {
        name: "end_t_s".into(),
        kind: ValueKind::Real,
        optional: false,
    });
    cols.push(Column {
        name: "message".into(),
        kind: ValueKind::Text,
        optional: false,
    });
    for m in &c.metrics {
        cols.push(Column {
            name: m.name.clone(),
            kind: ValueKind::Real,
            optional: true,
        });
    }
    cols
}

/// The runs these options select, ascending.
pub fn selected_runs(c: &Campaign, o: &BatchOptions) -> Vec<u64> {
    let n = o.runs.unwrap_or(c.runs).min(c.runs);
    let in_shard = |i: &u64| o.shard.is_none_or(|(k, of)| i % of == k);
    if o.only.is_empty() {
        (0..n).filter(in_shard).collect()
    } else {
        let mut v: Vec<u64> = o.only.iter().copied().filter(|i| *i < c.runs).collect();
        v.sort_unstable();
        v.dedup();
        v
    }
}

/// Fly run `i` and give its row (and its simulated seconds); None when a signal stopped it
/// ([`crate::sim::interrupt`]): the run is not finished and has no row.
pub fn fly_run(c: &Campaign, i: u64, log_dir: Option<&Path>) -> Option<(Row, f64)> {
    let drawn = c.values(i);
    let values: Vec<String> = drawn.iter().map(cell_of).collect();
    let nothing = vec![String::new(); c.metrics.len()];
    let row = |outcome: Outcome, t: f64, msg: &str, metrics: Vec<String>| -> Row {
        let mut cells = values.clone();
        cells.push(outcome.as_str().into());
        cells.push(number_text(t));
        cells.push(msg.into());
        cells.extend(metrics);
        (i, cells)
    };
    let scenario: Scenario = match c.scenario_with(&drawn) {
        Ok(s) => s,
        Err(msg) => return Some((row(Outcome::Invalid, 0.0, &msg, nothing), 0.0)),
    };
    let mut tracker = match Tracker::new(&c.metrics, &scenario.vehicle) {
        Ok(t) => t,
        Err(msg) => return Some((row(Outcome::Invalid, 0.0, &msg, nothing), 0.0)),
    };
    let mut world = scenario.world();
    let flown: io::Result<FlightSummary> = match log_dir {
        None => fly_world(&scenario, &mut world, false, None, &mut |w| {
            tracker.row(w);
            Ok(())
        }),
        Some(dir) => (|| {
            let f = std::fs::File::create(dir.join(format!("run-{i:06}.csv")))?;
            let mut log = CsvLog::new(BufWriter::new(f), world.vehicle())?;
            let s = fly_world(&scenario, &mut world, false, None, &mut |w| {
                tracker.row(w);
                log.row(w)
            })?;
            log.flush()?;
            Ok(s)
        })(),
    };
    let summary = match flown {
        Ok(s) => s,
        Err(e) => {
            let msg = format!("writing the run's log failed: {e}");
            return Some((row(Outcome::Invalid, world.time_s(), &msg, nothing), 0.0));
        }
    };
    if summary.interrupted_at_s.is_some() {
        return None;
    }
    let metrics = tracker
        .finish()
        .iter()
        .map(|m| m.map(number_text).unwrap_or_default())
        .collect();
    let (outcome, msg) = match (&summary.crashed, summary.diverged_at_s) {
        (Some(c), _) => (Outcome::Crashed, c.message.clone()),
        (None, Some(t)) => (
            Outcome::Diverged,
            format!(
                "the state stopped being finite at t = {} s",
                time_text(t, scenario.config.dt_s)
            ),
        ),
        (None, None) => (Outcome::Completed, String::new()),
    };
    let end = summary
        .crashed
        .as_ref()
        .map_or(summary.sim_time_s, |c| c.t_s);
    Some((row(outcome, end, &msg, metrics), summary.sim_time_s))
}

/// A dispersed value as its table cell.
fn cell_of(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => number_text(*x),
        toml::Value::Integer(n) => n.to_string(),
        toml::Value::String(s) => s.clone(),
        toml::Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

/// Fly the selected runs of `c` into `o.out`.
pub fn run(c: &Campaign, o: &BatchOptions) -> io::Result<BatchSummary> {
    std::fs::create_dir_all(&o.out)?;
    let cols = columns(c);
    let journal_path = o.out.join("runs.partial.csv");
    let csv_path = o.out.join("runs.csv");
    let parquet_path = o.out.join("runs.parquet");
    let copy_path = o.out.join("campaign.toml");
    if !o.resume && (journal_path.exists() || csv_path.exists()) {
        return Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            format!(
                "{} already holds a campaign's runs: --resume to go on with it, or another --out",
                o.out.display()
            ),
        ));
    }
    if o.resume && copy_path.exists() && std::fs::read_to_string(&copy_path)? != c.text {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "{} holds the runs of another campaign file (its campaign.toml differs): \
                 nothing resumed; give another --out",
                o.out.display()
            ),
        ));
    }
    std::fs::write(&copy_path, &c.text)?;
    // rows already finished: a finished table first, then the journal
    let mut done: BTreeMap<u64, Vec<String>> = BTreeMap::new();
    if o.resume && csv_path.exists() && !journal_path.exists() {
        // a finished table goes back into a journal to be extended
        std::fs::copy(&csv_path, &journal_path)?;
    }
    let (mut journal, old) = Journal::open(&journal_path, &cols)?;
    done.extend(old);
    let resumed = done.len() as u64;
    let todo: Vec<u64> = selected_runs(c, o)
        .into_iter()
        .filter(|i| !done.contains_key(i))
        .collect();
    let log_dir = o.out.join("logs");
    if o.logs {
        std::fs::create_dir_all(&log_dir)?;
    }
    let threads = o
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(io::Error::other)?;
    let bar = progress_bar(o.progress, todo.len() as u64);
    let start = Instant::now();
    let (tx, rx) = mpsc::channel::<(Row, f64)>();
    let log_dir = o.logs.then_some(log_dir.as_path());
    let mut sim_s = 0.0;
    let mut journal_error = None;
    std::thread::scope(|scope| {
        scope.spawn(|| {
            pool.install(|| {
                todo.par_iter().for_each_with(tx, |tx, &i| {
                    if interrupt::requested() {
                        return;
                    }
                    if let Some(done) = fly_run(c, i, log_dir) {
                        let _ = tx.send(done);
                    }
                });
            });
        });
        for (row, t) in rx {
            sim_s += t;
            if journal_error.is_none()
                && let Err(e) = journal.append(&row)
            {
                journal_error = Some(e);
            }
            done.insert(row.0, row.1);
            if let Some(b) = &bar {
                b.inc(1);
            }
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if let Some(e) = journal_error {
        return Err(e);
    }
    let wall_s = start.elapsed().as_secs_f64();
    if interrupt::requested() {
        let flown = (done.len() as u64).saturating_sub(resumed);
        return Ok(BatchSummary {
            flown,
            rows: done.len() as u64,
            resumed,
            outcomes: BTreeMap::new(),
            wall_s,
            threads,
            sim_s,
            interrupted: true,
        });
    }
    let rows: Vec<Row> = done.into_iter().collect();
    table::write_csv(&csv_path, &cols, &rows)?;
    table::write_parquet(&parquet_path, &cols, &rows)?;
    drop(journal);
    std::fs::remove_file(&journal_path)?;
    let outcome_col = c.dispersions.len();
    let mut outcomes = BTreeMap::new();
    for (_, cells) in &rows {
        let name = match cells[outcome_col].as_str() {
            "completed" => "completed",
            "crashed" => "crashed",
            "diverged" => "diverged",
            _ => "invalid",
        };
        *outcomes.entry(name).or_insert(0) += 1;
    }
    Ok(BatchSummary {
        flown: todo.len() as u64,
        rows: rows.len() as u64,
        resumed,
        outcomes,
        wall_s,
        threads,
        sim_s,
        interrupted: false,
    })
}

/// Merge the tables of shards (each directory's `runs.csv`, flown from this campaign) into
/// `out`: rows in run order, as CSV and Parquet. A run found twice with different rows, or a
/// shard of another campaign, is an error; runs of `0 .. runs` that no shard holds are
/// returned (the table is written without them).
pub fn merge(
    c: &Campaign,
    shards: &[PathBuf],
    out: &Path,
    runs: Option<u64>,
) -> io::Result<Vec<u64>> {
    let cols = columns(c);
    let mut all: BTreeMap<u64, Vec<String>> = BTreeMap::new();
    for dir in shards {
        let copy = dir.join("campaign.toml");
        if std::fs::read_to_string(&copy).map_or(true, |t| t != c.text) {
            return Err(io::Error::other(format!(
                "{}: not a shard of this campaign (its campaign.toml is missing or differs)",
                dir.display()
            )));
        }
        for (run, cells) in table::read_csv(&dir.join("runs.csv"), &cols)? {
            if let Some(prev) = all.insert(run, cells.clone())
                && prev != cells
            {
                return Err(io::Error::other(format!(
                    "run {run} is in two shards with different rows ({})",
                    dir.display()
                )));
            }
        }
    }
    std::fs::create_dir_all(out)?;
    std::fs::write(out.join("campaign.toml"), &c.text)?;
    let rows: Vec<Row> = all.into_iter().collect();
    table::write_csv(&out.join("runs.csv"), &cols, &rows)?;
    table::write_parquet(&out.join("runs.parquet"), &cols, &rows)?;
    let n = runs.unwrap_or(c.runs).min(c.runs);
    let have: std::collections::BTreeSet<u64> = rows.iter().map(|r| r.0).collect();
    Ok((0..n).filter(|i| !have.contains(i)).collect())
}

fn progress_bar(on: bool, n: u64) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    (on && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(n);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} runs  {per_sec}  elapsed {elapsed_precise}  eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    })
}
