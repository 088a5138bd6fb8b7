//! Helpers shared by the integration tests: oracle CSV reading, scenario loading and
//! propulsor snippets, the Python of the tools' tests ([`python`]). The submodules: `ports`
//! the ports and plant instances of every test that opens a socket, `px4` the fake PX4 the
//! link tests play, `px4_plant`
//! the plant as tests/link_px4_*.rs run it, `rrd` the viewer tests' reading of a recording,
//! and the fixtures of tests/ground_*.rs,
//! tests/propulsion_*.rs and tests/sensors_*.rs (`ground_fixtures`, `propulsion_fixtures`,
//! `sensor_fixtures`), and the plane written as functions (`plane_functions`).
#![allow(dead_code)]

pub mod child_io;
#[cfg(target_os = "linux")]
pub mod fc;
pub mod ground_fixtures;
pub mod plane_functions;
pub mod ports;
pub mod propulsion_fixtures;
pub mod px4;
pub mod px4_plant;
pub mod rrd;
pub mod sensor_fixtures;

use sixdof::propulsion::{Propulsor, PropulsorConfig, build_propulsors};
use sixdof::sim::Scenario;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Path below the crate root.
pub fn path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A CSV file with one header row and numeric cells.
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    pub fn read(rel: &str) -> Table {
        let text =
            std::fs::read_to_string(path(rel)).unwrap_or_else(|e| panic!("reading {rel}: {e}"));
        Table::parse(&text)
    }

    pub fn parse(text: &str) -> Table {
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .expect("header")
            .split(',')
            .map(str::to_string)
            .collect();
        let rows = lines
            .filter(|l| !l.is_empty())
            .map(|l| {
                l.split(',')
                    .map(|c| c.parse::<f64>().expect("number"))
                    .collect()
            })
            .collect();
        Table { header, rows }
    }

    pub fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    pub fn column(&self, name: &str) -> Vec<f64> {
        let c = self.col(name);
        self.rows.iter().map(|r| r[c]).collect()
    }

    /// The row whose time column `t_s` is closest to `t`.
    pub fn at(&self, t: f64) -> &Vec<f64> {
        let c = self.col("t_s");
        self.rows
            .iter()
            .min_by(|a, b| (a[c] - t).abs().total_cmp(&(b[c] - t).abs()))
            .expect("rows")
    }
}

/// Load a scenario shipped under tests/scenarios/.
pub fn scenario(name: &str) -> Scenario {
    let p = path(&format!("tests/scenarios/{name}"));
    Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"))
}

/// A child process killed (and reaped) when dropped, so that no exit path of a test, a
/// panicking assert included, leaves a plant or a stand-in running.
pub struct KillOnDrop {
    pub child: Child,
    pub name: &'static str,
}

impl KillOnDrop {
    /// Wait for the child to exit, at most `limit`; kill it after that.
    pub fn wait_for(&mut self, limit: Duration) -> Option<ExitStatus> {
        let start = Instant::now();
        loop {
            match self.child.try_wait() {
                Ok(Some(status)) => return Some(status),
                Ok(None) if start.elapsed() < limit => {
                    std::thread::sleep(Duration::from_millis(20))
                }
                _ => {
                    eprintln!("{} still running after {limit:?}: killing it", self.name);
                    let _ = self.child.kill();
                    let _ = self.child.wait();
                    return None;
                }
            }
        }
    }

    /// Whether the child has already exited (e.g. a plant that could not bind its port).
    pub fn exited(&mut self) -> Option<ExitStatus> {
        self.child.try_wait().ok().flatten()
    }
}

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Whether this runs under CI (`CI` set and not "0"/"false").
pub fn in_ci() -> bool {
    matches!(std::env::var("CI"), Ok(v) if !v.is_empty() && v != "0" && v != "false")
}

/// The Python the tests run tools/ with: `SIXDOF_PYTHON` when set, else the README's venv
/// (`.venv/bin/python` in the repository) when it exists, else `python3`.
pub fn python() -> String {
    python_of(std::env::var("SIXDOF_PYTHON").ok(), &path("."))
}

/// [`python`] for a `SIXDOF_PYTHON` value and a repository root.
pub fn python_of(sixdof_python: Option<String>, root: &Path) -> String {
    if let Some(p) = sixdof_python.filter(|p| !p.is_empty()) {
        return p;
    }
    let venv = root.join(".venv/bin/python");
    if venv.exists() {
        return venv.display().to_string();
    }
    "python3".to_string()
}

/// The Python of [`python`] if it can `import` what the test needs, or None after a loud
/// SKIP line (a panic in CI).
pub fn python_with(import: &str, what: &str) -> Option<String> {
    let python = python();
    let probe = Command::new(&python)
        .args(["-c", &format!("import {import}")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status();
    let problem = match probe {
        Ok(s) if s.success() => return Some(python),
        Ok(_) => format!("`{python}` has no {what} (`import {import}` failed)"),
        Err(e) => format!("cannot run `{python}`: {e}"),
    };
    let hint = "install it with `python3 -m venv .venv && .venv/bin/pip install -r \
                tools/requirements.txt` (found by itself), or point SIXDOF_PYTHON at one";
    if in_ci() {
        panic!("{problem}; CI must have it ({hint})");
    }
    // Straight to the process's stderr: libtest captures eprintln!, and a skip must show.
    let _ = writeln!(
        std::io::stderr(),
        "\n==================== SKIP: {problem}; {hint} ====================\n"
    );
    None
}

/// A file of `[[propulsors]]` tables only.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropulsorsFile {
    pub propulsors: Vec<PropulsorConfig>,
}

/// The propulsors of an airframe-file snippet (`[[propulsors]]` tables), validated as an
/// airframe's are; a schema error as its located message, a validation error as
/// `key: message`.
pub fn parse_propulsors(text: &str) -> Result<Vec<Propulsor>, String> {
    let f: PropulsorsFile =
        sixdof::config::from_str("test.toml", text).map_err(|e| e.to_string())?;
    build_propulsors(&f.propulsors, &[]).map_err(|e| format!("{}: {}", e.key_path, e.message))
}

/// The first propulsor of a valid snippet.
pub fn propulsor(text: &str) -> Propulsor {
    parse_propulsors(text).unwrap().remove(0)
}

/// The Aerosonde's electric propeller: uavbook (Beard & McLain) mavsim parameters, 2019
/// supplement (kq_nm_per_a left to its default 60 / (2 pi KV)).
pub const AEROSONDE_PROP: &str = r#"
    [[propulsors]]
    kind = "electric_prop"
    name = "prop"
    channel = 4
    position_m = [0.0, 0.0, 0.0]
    axis = [1.0, 0.0, 0.0]
    spin = "ccw"
    diameter_m = 0.508
    kv_rpm_per_volt = 145.0
    resistance_ohm = 0.042
    no_load_current_a = 1.5
    max_voltage_v = 44.4
    ct_polynomial = [0.09357, -0.06044, -0.1079]
    cq_polynomial = [0.005230, 0.004970, -0.01664]
    time_constant_s = 0.0
"#;
