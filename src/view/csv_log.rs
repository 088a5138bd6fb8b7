//! `sixdof view LOG.csv`: a CSV log (`fly --out`, `run --log`, of this release or an older
//! one) as a recording. Each row is a [`Sample`] with what the log has: it needs `t_s`,
//! `north_m`, `east_m`, `down_m` and `q0..q3` (the pose); every other column is optional
//! and what is missing is said once and left out of the drawing (a log has no thrust, no
//! GPS fix, no barometer, no mean wind; the oldest logs call the altitude `alt_msl_m` and
//! have no effector or `param_changes` columns). The effector columns (`<surface>_rad`,
//! `<propulsor>_cmd`) name the vehicle: without `--airframe`, the built-in airframe whose
//! effector columns the log has exactly is drawn, else a plain box. A step of the
//! `param_changes` count is a text event (the log does not say which parameter).
//!
//! Errors name the file, the line, the column and its key: a missing required column, a
//! cell that is not a number; never a panic.
//!
//! May use: [`crate::airframe`], [`crate::config`], [`crate::sim`] (the log's columns,
//! samples) and the rest of [`crate::view`].

use super::record::Scene;
use super::sessions::{Sessions, Targets};
use super::{Converted, ViewConfig};
use crate::airframe::{self, Vehicle};
use crate::config::ConfigError;
use crate::sim::Sample;
use crate::sim::output::effector_columns;
use crate::sim::probe::MAX_EFFECTORS;
use std::path::Path;

const REQUIRED: &[&str] = &["t_s", "north_m", "east_m", "down_m", "q0", "q1", "q2", "q3"];

/// Optional columns and what is not drawn without them.
const OPTIONAL: &[(&[&str], &str)] = &[
    (&["v_north_mps", "v_east_mps", "v_down_mps"], "velocity"),
    (&["p_rps", "q_rps", "r_rps"], "the body-rates series"),
    (&["phi_rad", "theta_rad", "psi_rad"], "the attitude series"),
    (&["alpha_rad", "beta_rad"], "the alpha and beta series"),
    (&["tas_mps"], "the airspeed series"),
    (
        &["wind_north_mps", "wind_east_mps", "wind_down_mps"],
        "the wind arrow and series",
    ),
    (&["param_changes"], "the parameter-change events"),
];

fn error(file: &str, line: usize, column: usize, key: &str, message: String) -> ConfigError {
    ConfigError {
        file: file.to_string(),
        line,
        column,
        key: key.to_string(),
        message,
    }
}

/// The columns of the header: index of each name.
struct Header {
    names: Vec<String>,
}

impl Header {
    fn at(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The effector columns: `_rad` and `_cmd` columns that are not the log's own.
    fn effectors(&self) -> Vec<String> {
        let own = crate::sim::output::COLUMNS;
        self.names
            .iter()
            .filter(|n| !own.contains(&n.as_str()) && (n.ends_with("_rad") || n.ends_with("_cmd")))
            .cloned()
            .collect()
    }
}

/// The vehicle to draw: `airframe`, or the built-in one whose effector columns the log has.
fn vehicle_of(
    header: &Header,
    airframe: Option<&str>,
) -> Result<Option<(String, Vehicle)>, ConfigError> {
    if let Some(a) = airframe {
        return match airframe::resolve(a, Path::new(".")) {
            Ok(v) => Ok(Some((a.to_string(), v))),
            Err(airframe::AirframeError::Config(e)) => Err(e),
            Err(e) => Err(error("<command line>", 0, 0, "--airframe", e.to_string())),
        };
    }
    let have = header.effectors();
    if have.is_empty() {
        return Ok(None);
    }
    for name in airframe::builtin_names() {
        if let Ok(v) = airframe::resolve(name, Path::new("."))
            && effector_columns(&v) == have
        {
            return Ok(Some((name.to_string(), v)));
        }
    }
    Ok(None)
}

/// The CSV log at `path` as a recording (module documentation).
pub fn convert(
    path: &Path,
    airframe: Option<&str>,
    cfg: &ViewConfig,
) -> Result<Converted, ConfigError> {
    let file = path.display().to_string();
    let unreadable = |e: String| error(&file, 0, 0, "", e);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(false)
        .from_path(path)
        .map_err(|e| unreadable(format!("cannot read: {e}")))?;
    let header = Header {
        names: reader
            .headers()
            .map_err(|e| error(&file, 1, 1, "", format!("no header row: {e}")))?
            .iter()
            .map(|s| s.trim().to_string())
            .collect(),
    };
    let missing_required: Vec<&str> = REQUIRED
        .iter()
        .copied()
        .filter(|c| header.at(c).is_none())
        .collect();
    if !missing_required.is_empty() {
        return Err(error(
            &file,
            1,
            1,
            &missing_required.join(", "),
            format!(
                "the log has no {} column{}: a recording needs the pose ({}), as \
                 `sixdof fly --out` and `sixdof run --log` write it",
                missing_required.join(", "),
                if missing_required.len() > 1 { "s" } else { "" },
                REQUIRED.join(", ")
            ),
        ));
    }
    let mut out = Converted::default();
    let alt = header
        .at("alt_ellipsoid_m")
        .or_else(|| header.at("alt_msl_m"));
    if alt.is_none() {
        out.missing
            .push("no alt_ellipsoid_m (or alt_msl_m): no altitude series".into());
    }
    for (cols, what) in OPTIONAL {
        let absent: Vec<&str> = cols
            .iter()
            .copied()
            .filter(|c| header.at(c).is_none())
            .collect();
        if !absent.is_empty() {
            out.missing
                .push(format!("no {}: no {what}", absent.join(", ")));
        }
    }
    let vehicle = vehicle_of(&header, airframe)?;
    let scene = match &vehicle {
        Some((name, v)) => {
            out.airframe = Some(name.clone());
            Scene::of(v)
        }
        None => {
            out.missing.push(
                "no effector columns of a known airframe (give --airframe): the vehicle is a \
                 plain box, no surfaces or rotors"
                    .into(),
            );
            let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
            Scene::plain(stem.as_deref().unwrap_or("vehicle"))
        }
    };
    out.missing
        .push("a log has no thrust, GPS fix, barometer or mean wind: not drawn".into());
    // the vehicle's effectors, by the log's columns
    let (surfaces, propulsors): (Vec<Option<usize>>, Vec<Option<usize>>) = match &vehicle {
        Some((_, v)) => (
            v.actuators
                .surfaces()
                .iter()
                .map(|s| header.at(&format!("{}_rad", s.name)))
                .collect(),
            v.propulsors
                .iter()
                .map(|p| header.at(&format!("{}_cmd", p.name)))
                .collect(),
        ),
        None => (Vec::new(), Vec::new()),
    };
    let col = |name: &str| header.at(name);
    let idx = Columns {
        t: col("t_s"),
        ned: [col("north_m"), col("east_m"), col("down_m")],
        q: [col("q0"), col("q1"), col("q2"), col("q3")],
        vel: [col("v_north_mps"), col("v_east_mps"), col("v_down_mps")],
        rates: [col("p_rps"), col("q_rps"), col("r_rps")],
        euler: [col("phi_rad"), col("theta_rad"), col("psi_rad")],
        alpha: col("alpha_rad"),
        beta: col("beta_rad"),
        tas: col("tas_mps"),
        qbar: col("qbar_pa"),
        alt,
        wind: [
            col("wind_north_mps"),
            col("wind_east_mps"),
            col("wind_down_mps"),
        ],
        force: [
            col("specific_force_x_mps2"),
            col("specific_force_y_mps2"),
            col("specific_force_z_mps2"),
        ],
        params: col("param_changes"),
    };
    let targets = Targets::of(cfg).map_err(|e| unreadable(e.0))?;
    let mut sessions = Sessions::new(scene, targets);
    let mut params_seen = 0.0;
    let mut record = csv::StringRecord::new();
    let mut line = 1;
    loop {
        line += 1;
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                sessions.close();
                return Err(error(&file, line, 1, "", format!("not a CSV row: {e}")));
            }
        }
        let cell = |i: Option<usize>| -> Result<f64, ConfigError> {
            let Some(i) = i else { return Ok(f64::NAN) };
            let text = record.get(i).unwrap_or("").trim();
            if text.is_empty() {
                return Ok(f64::NAN);
            }
            text.parse::<f64>().map_err(|_| {
                let column = 1
                    + (0..i)
                        .map(|k| record.get(k).map_or(0, str::len) + 1)
                        .sum::<usize>();
                error(
                    &file,
                    line,
                    column,
                    &header.names[i],
                    format!("`{text}` is not a number"),
                )
            })
        };
        let mut s = Sample::default();
        let row = (|| -> Result<(), ConfigError> {
            s.t_s = cell(idx.t)?;
            s.steps = line as u64 - 2;
            for k in 0..3 {
                s.ned_m[k] = cell(idx.ned[k])?;
                s.velocity_ned_mps[k] = cell(idx.vel[k])?;
                s.omega_b_rps[k] = cell(idx.rates[k])?;
                s.euler_rad[k] = cell(idx.euler[k])?;
                s.wind_ned_mps[k] = cell(idx.wind[k])?;
                s.specific_force_b_mps2[k] = cell(idx.force[k])?;
            }
            for k in 0..4 {
                s.q_wxyz[k] = cell(idx.q[k])?;
            }
            s.alpha_rad = cell(idx.alpha)?;
            s.beta_rad = cell(idx.beta)?;
            s.tas_mps = cell(idx.tas)?;
            s.qbar_pa = cell(idx.qbar)?;
            s.alt_m = cell(idx.alt)?;
            let e = &mut s.effectors;
            e.surfaces = surfaces.len().min(MAX_EFFECTORS);
            for (k, c) in surfaces.iter().take(MAX_EFFECTORS).enumerate() {
                e.surface_rad[k] = cell(*c)?;
            }
            e.propulsors = propulsors.len().min(MAX_EFFECTORS);
            for (k, c) in propulsors.iter().take(MAX_EFFECTORS).enumerate() {
                e.command[k] = cell(*c)?;
            }
            Ok(())
        })();
        if let Err(e) = row {
            sessions.close();
            return Err(e);
        }
        if !s.t_s.is_finite() {
            sessions.close();
            return Err(error(&file, line, 1, "t_s", "the time is empty".into()));
        }
        if let Some((_, v)) = &vehicle {
            pose_propulsors(v, &mut s);
        }
        let changes = cell(idx.params).unwrap_or(f64::NAN);
        if changes.is_finite() && changes > params_seen {
            for k in (params_seen as u64 + 1)..=(changes as u64) {
                sessions.note(
                    s.t_s,
                    "INFO",
                    &format!(
                        "parameter change {k} (the CSV log counts them; the run's stderr and \
                         status line name them)"
                    ),
                );
            }
            params_seen = changes;
        }
        sessions.sample(&s);
        out.rows += 1;
    }
    sessions.close();
    Ok(out)
}

/// Column indices of a log.
struct Columns {
    t: Option<usize>,
    ned: [Option<usize>; 3],
    q: [Option<usize>; 4],
    vel: [Option<usize>; 3],
    rates: [Option<usize>; 3],
    euler: [Option<usize>; 3],
    alpha: Option<usize>,
    beta: Option<usize>,
    tas: Option<usize>,
    qbar: Option<usize>,
    alt: Option<usize>,
    wind: [Option<usize>; 3],
    force: [Option<usize>; 3],
    params: Option<usize>,
}

/// The propulsors' poses from the logged deflections (a tilt servo is a surface); their
/// thrust is not in a log.
fn pose_propulsors(v: &Vehicle, s: &mut Sample) {
    let e = &mut s.effectors;
    let deflections: Vec<f64> = e.surface_rad[..e.surfaces]
        .iter()
        .map(|d| if d.is_finite() { *d } else { 0.0 })
        .collect();
    for (i, p) in v.propulsors.iter().take(MAX_EFFECTORS).enumerate() {
        let (r, a) = p.pose(&deflections);
        e.position_b_m[i] = [r.x, r.y, r.z];
        e.axis_b[i] = [a.x, a.y, a.z];
    }
}
