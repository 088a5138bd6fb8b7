//! The viewer front end: a live 3-D view and replayable recordings of a flight, with Rerun
//! (rerun.io; the `rerun` crate logs, the viewer is the `rerun` program of the `rerun-sdk`
//! wheel, pinned to the same release in tools/requirements.txt).
//!
//! ```text
//! sixdof run ... --view [ADDR] [--rrd FILE] [--view-rate HZ]
//! sixdof fly SCENARIO --out LOG.csv --view [ADDR] [--rrd FILE] [--view-rate HZ]
//! sixdof view LOG.csv [--rrd FILE] [--view [ADDR]] [--airframe NAME|FILE]
//! ```
//!
//! `--view` spawns a viewer (the `rerun` on the PATH, its gRPC server on 127.0.0.1:9876,
//! loopback only) or uses the one already there; `--view ADDR` (`HOST:PORT` or a
//! `rerun+http://` URL) connects to a running one. `--rrd FILE` records to a file that
//! `rerun FILE` replays; both may be given. The plant samples the world at `--view-rate`
//! samples per simulated second (default 50) and at every event.
//!
//! The plant never waits for the view: the world's [`crate::sim::Probe`] hands each sample
//! to a bounded queue ([`QUEUE`] samples) and a thread of its own logs them; a full queue
//! drops the sample and counts it. A headless flight (`fly`, `sixdof view`) waits instead
//! ([`ViewConfig::wait`]): it keeps pace with nobody, and its recording is whole. A viewer that never answers, or goes away, is said once
//! on stderr, and from then on what was meant for it is dropped (the file goes on); the
//! plant runs on at its pace. Each autopilot session is a recording of its own (the file
//! of the second is `FILE-2.rrd`, as the CSV log's), since the world starts again at time
//! 0; a reset before any step keeps the recording it has.
//!
//! | module | job |
//! |---|---|
//! | [`paths`] | the entity paths, per vehicle (`/vehicle/<name>/...`) |
//! | [`geometry`] | the vehicle's shape from its airframe file |
//! | `record` | one recording: the static scene, each sample and event |
//! | `blueprint` | the layout sent with the data |
//! | `sessions` | the queue, its thread, a recording per session, the viewer's health |
//! | `csv_log` | `sixdof view LOG.csv`: a CSV log as samples and events |
//!
//! Built with the `view` feature (on by default); without it, `--view`, `--rrd` and
//! `sixdof view` say so and stop.
//!
//! May use: [`crate::sim`] (samples, events, the probe's sink, the log's numbering),
//! [`crate::airframe`], [`crate::config`] and [`crate::frames`]; a front end on top, beside
//! [`crate::link`] and [`crate::batch`], which it never uses.

pub mod geometry;
pub mod paths;

#[cfg(feature = "view")]
mod blueprint;
#[cfg(feature = "view")]
mod csv_log;
#[cfg(feature = "view")]
mod record;
#[cfg(feature = "view")]
mod sessions;

use crate::sim::Observer;
use std::path::PathBuf;

/// Samples the queue to the view's thread holds (5 s at 50 samples per second).
pub const QUEUE: usize = 256;

/// The default samples per simulated second.
pub const DEFAULT_RATE_HZ: f64 = 50.0;

/// Rerun's default port for a spawned viewer's gRPC server.
pub const DEFAULT_PORT: u16 = 9876;

/// `--view`, `--rrd`, `--view-rate` of `run` and `fly`.
#[derive(Clone, Debug, Default, PartialEq, clap::Args)]
pub struct ViewArgs {
    /// Show the flight in a Rerun viewer: spawn one (or use the one on 127.0.0.1:9876), or
    /// connect to the viewer at ADDR (HOST:PORT or rerun+http://HOST:PORT/proxy).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "")]
    pub view: Option<String>,
    /// Record the flight to a Rerun file (replay: `rerun FILE`).
    #[arg(long, value_name = "FILE")]
    pub rrd: Option<PathBuf>,
    /// Samples per simulated second for the view and the recording.
    #[arg(long, value_name = "HZ", default_value_t = DEFAULT_RATE_HZ)]
    pub view_rate: f64,
}

/// Where the samples go.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewConfig {
    /// The viewer: spawn one, or connect to a running one.
    pub viewer: Option<Viewer>,
    pub rrd: Option<PathBuf>,
    pub rate_hz: f64,
    /// The flight waits for the view when its queue is full instead of dropping samples: a
    /// headless flight (`fly`), which keeps pace with no one, so that its recording is
    /// whole. A link's plant never waits (false).
    pub wait: bool,
}

/// Which viewer.
#[derive(Clone, Debug, PartialEq)]
pub enum Viewer {
    /// Spawn `rerun` (or use the one already on the port), gRPC on 127.0.0.1:port.
    Spawn { port: u16 },
    /// Connect to the viewer at this `rerun+http://` URL.
    Connect(String),
}

/// The `rerun+http://` URL of `--view ADDR`.
pub fn viewer_url(addr: &str) -> Result<String, String> {
    if addr.starts_with("rerun+http://") || addr.starts_with("rerun+https://") {
        return Ok(addr.to_string());
    }
    match addr.rsplit_once(':') {
        Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok() => {
            Ok(format!("rerun+http://{addr}/proxy"))
        }
        _ => Err(format!(
            "--view {addr}: expected HOST:PORT (e.g. 127.0.0.1:9876) or a rerun+http:// URL"
        )),
    }
}

impl ViewArgs {
    /// The configuration these options ask for; None: no view, no recording.
    pub fn config(&self) -> Result<Option<ViewConfig>, String> {
        if !(self.view_rate > 0.0 && self.view_rate.is_finite()) {
            return Err(format!(
                "--view-rate {}: must be a number of samples per second > 0",
                self.view_rate
            ));
        }
        let viewer = match self.view.as_deref() {
            None => None,
            Some("") => Some(Viewer::Spawn { port: DEFAULT_PORT }),
            Some(addr) => Some(Viewer::Connect(viewer_url(addr)?)),
        };
        if viewer.is_none() && self.rrd.is_none() {
            return Ok(None);
        }
        Ok(Some(ViewConfig {
            viewer,
            rrd: self.rrd.clone(),
            rate_hz: self.view_rate,
            wait: false,
        }))
    }
}

/// Why a view could not start.
#[derive(Debug)]
pub struct ViewError(pub String);

impl std::fmt::Display for ViewError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ViewError {}

/// The front end for a flight: spawns the viewer if asked (so that a missing `rerun` is
/// an error before the flight starts), then hands the world's probe a sink that queues to
/// the view's thread ([`crate::sim::Observer`]).
#[cfg(feature = "view")]
pub fn observer(cfg: &ViewConfig) -> Result<Observer, ViewError> {
    sessions::observer(cfg)
}

/// Without the `view` feature: the error that says how to get it.
#[cfg(not(feature = "view"))]
pub fn observer(_cfg: &ViewConfig) -> Result<Observer, ViewError> {
    Err(not_built())
}

#[cfg(not(feature = "view"))]
fn not_built() -> ViewError {
    ViewError(
        "this sixdof was built without its viewer (cargo build --no-default-features): \
         --view, --rrd and `sixdof view` need the `view` feature (cargo build --release, \
         the default)"
            .into(),
    )
}

/// What `sixdof view LOG.csv` did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Converted {
    pub rows: u64,
    /// The airframe drawn (None: a plain box, no airframe matched the log).
    pub airframe: Option<String>,
    /// What the log lacks and so is not drawn, one line each.
    pub missing: Vec<String>,
}

/// `sixdof view LOG.csv`: the CSV log as a recording ([`ViewConfig`] says where),
/// the vehicle drawn as `airframe` (a built-in name or a file; default: the built-in
/// airframe whose effector columns the log has).
#[cfg(feature = "view")]
pub fn convert_csv(
    log: &std::path::Path,
    airframe: Option<&str>,
    cfg: &ViewConfig,
) -> Result<Converted, crate::config::ConfigError> {
    csv_log::convert(log, airframe, cfg)
}

/// Without the `view` feature: says how to get it.
#[cfg(not(feature = "view"))]
pub fn convert_csv(
    log: &std::path::Path,
    _airframe: Option<&str>,
    _cfg: &ViewConfig,
) -> Result<Converted, crate::config::ConfigError> {
    Err(crate::config::ConfigError {
        file: log.display().to_string(),
        line: 0,
        column: 0,
        key: "view".into(),
        message: not_built().0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn view_addresses_become_grpc_urls() {
        assert_eq!(
            viewer_url("127.0.0.1:9877").unwrap(),
            "rerun+http://127.0.0.1:9877/proxy"
        );
        let url = "rerun+http://localhost:9876/proxy";
        assert_eq!(viewer_url(url).unwrap(), url);
        assert!(
            viewer_url("scenario.toml")
                .unwrap_err()
                .contains("HOST:PORT")
        );
    }

    #[test]
    fn no_view_and_no_recording_is_no_front_end() {
        let none = ViewArgs {
            view_rate: 50.0,
            ..ViewArgs::default()
        };
        assert_eq!(none.config(), Ok(None));
        let spawn = ViewArgs {
            view: Some(String::new()),
            ..none.clone()
        };
        assert_eq!(
            spawn.config().unwrap().unwrap().viewer,
            Some(Viewer::Spawn { port: DEFAULT_PORT })
        );
        let bad = ViewArgs {
            rrd: Some("x.rrd".into()),
            view_rate: 0.0,
            ..none
        };
        assert!(bad.config().unwrap_err().contains("--view-rate"));
    }
}
