//! CSV output: one header row, SI units, the unit in every column name, using the column
//! names of the reference oracles where they exist. Numbers are written in Rust's shortest
//! round-trip form, so a value read back is bit-identical and two runs give identical bytes.
//!
//! May use: [`crate::airframe`], [`crate::frames`] and the rest of [`crate::sim`] (the
//! world); nothing above the simulation.

use super::world::World;
use crate::airframe::Vehicle;
use crate::frames::quat_wxyz;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Column names, in order. `alt_ellipsoid_m` is the height above the WGS-84 ellipsoid
/// (MAVLink's `alt_ellipsoid`); no geoid is modelled, so there is no mean-sea-level column.
/// `param_changes` counts the simulation-parameter changes applied so far
/// ([`World::param_changes`]): it steps at each one, whose name, value and time the
/// status line and the log (tracing) give.
pub const COLUMNS: &[&str] = &[
    "t_s",
    "lat_geod_deg",
    "lon_deg",
    "alt_ellipsoid_m",
    "north_m",
    "east_m",
    "down_m",
    "ecef_x_m",
    "ecef_y_m",
    "ecef_z_m",
    "u_mps",
    "v_mps",
    "w_mps",
    "v_north_mps",
    "v_east_mps",
    "v_down_mps",
    "p_rps",
    "q_rps",
    "r_rps",
    "pi_rps",
    "qi_rps",
    "ri_rps",
    "q0",
    "q1",
    "q2",
    "q3",
    "phi_rad",
    "theta_rad",
    "psi_rad",
    "alpha_rad",
    "beta_rad",
    "tas_mps",
    "mach",
    "qbar_pa",
    "rho_kgpm3",
    "temp_k",
    "press_pa",
    "sound_mps",
    "gravity_mps2",
    "specific_force_x_mps2",
    "specific_force_y_mps2",
    "specific_force_z_mps2",
    "wind_north_mps",
    "wind_east_mps",
    "wind_down_mps",
    "param_changes",
];

/// The columns after [`COLUMNS`] that depend on the vehicle, in order: each control
/// surface's deflection (`<surface>_rad`), then each propulsor's sanitised command
/// (`<propulsor>_cmd`, 0..1, what the autopilot's motor output asks after arming and range
/// checks).
pub fn effector_columns(vehicle: &Vehicle) -> Vec<String> {
    let surfaces = vehicle.actuators.surfaces().iter();
    let surfaces = surfaces.map(|s| format!("{}_rad", s.name));
    let motors = vehicle.propulsors.iter().map(|p| format!("{}_cmd", p.name));
    surfaces.chain(motors).collect()
}

/// Writes a world's state as CSV rows: [`COLUMNS`], then [`effector_columns`].
pub struct CsvLog<W: Write> {
    out: W,
}

impl<W: Write> CsvLog<W> {
    /// Start a log of `vehicle`: writes the header row.
    pub fn new(mut out: W, vehicle: &Vehicle) -> io::Result<Self> {
        write!(out, "{}", COLUMNS.join(","))?;
        for c in effector_columns(vehicle) {
            write!(out, ",{c}")?;
        }
        writeln!(out)?;
        Ok(CsvLog { out })
    }

    /// One row for the world's current state.
    pub fn row(&mut self, world: &World) -> io::Result<()> {
        for (i, v) in values(world).iter().enumerate() {
            if i > 0 {
                self.out.write_all(b",")?;
            }
            write_number(&mut self.out, *v)?;
        }
        for v in world.actuators().surface_deflections_rad() {
            self.out.write_all(b",")?;
            write_number(&mut self.out, *v)?;
        }
        for p in &world.vehicle().propulsors {
            self.out.write_all(b",")?;
            write_number(&mut self.out, world.actuators().motor_command(p.channel))?;
        }
        self.out.write_all(b"\n")
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// The values of [`COLUMNS`] for the world's current state, in order (the CSV row without
/// the effector columns).
pub fn values(world: &World) -> [f64; COLUMNS.len()] {
    let a = world.aux();
    let x = world.state();
    let ecef = world.environment().earth.ecef(&x.position_e);
    let q = quat_wxyz(&a.attitude_ned);
    // one value per column, checked by the compiler (the array's type has COLUMNS' length)
    [
        world.time_s(),
        a.geodetic.lat_rad.to_degrees(),
        a.geodetic.lon_rad.to_degrees(),
        a.geodetic.alt_m,
        a.ned_from_home_m.x,
        a.ned_from_home_m.y,
        a.ned_from_home_m.z,
        ecef.x,
        ecef.y,
        ecef.z,
        x.velocity_b.x,
        x.velocity_b.y,
        x.velocity_b.z,
        a.velocity_ned_mps.x,
        a.velocity_ned_mps.y,
        a.velocity_ned_mps.z,
        a.omega_earth_b.x,
        a.omega_earth_b.y,
        a.omega_earth_b.z,
        x.omega_b.x,
        x.omega_b.y,
        x.omega_b.z,
        q[0],
        q[1],
        q[2],
        q[3],
        a.euler.phi_rad,
        a.euler.theta_rad,
        a.euler.psi_rad,
        a.aero.alpha_rad,
        a.aero.beta_rad,
        a.aero.tas_mps,
        a.aero.mach,
        a.aero.qbar_pa,
        a.air.density_kgpm3,
        a.air.temperature_k,
        a.air.pressure_pa,
        a.air.speed_of_sound_mps,
        a.gravity_mps2,
        a.specific_force_b.x,
        a.specific_force_b.y,
        a.specific_force_b.z,
        a.wind_ned_mps.x,
        a.wind_ned_mps.y,
        a.wind_ned_mps.z,
        world.param_changes().len() as f64,
    ]
}

/// The value of effector column `j` ([`effector_columns`]) for the world's current state.
pub fn effector_value(world: &World, j: usize) -> f64 {
    let surfaces = world.actuators().surface_deflections_rad();
    match surfaces.get(j) {
        Some(v) => *v,
        None => {
            let p = &world.vehicle().propulsors[j - surfaces.len()];
            world.actuators().motor_command(p.channel)
        }
    }
}

/// A number as the CSV writes it ([`write_number`]).
pub fn number_text(v: f64) -> String {
    let mut s = Vec::with_capacity(24);
    let _ = write_number(&mut s, v);
    String::from_utf8(s).unwrap_or_default()
}

/// A simulated time `t_s` for a message, with the decimals of the step `dt_s`: as many as
/// the step has (3 for 0.004 s: `6.528`, never `6.5280000000000005`), or, for a step
/// without a short decimal form (1/1200 s), enough to tell two steps apart; at most 9.
pub fn time_text(t_s: f64, dt_s: f64) -> String {
    let exact = (0..=9).find(|&d| {
        let scaled = dt_s * 10f64.powi(d);
        scaled.round() >= 1.0 && (scaled - scaled.round()).abs() < 1e-6
    });
    let decimals = exact.unwrap_or_else(|| (-dt_s.log10()).ceil().clamp(0.0, 9.0) as i32);
    format!("{t_s:.*}", decimals.clamp(0, 9) as usize)
}

/// Shortest round-trip decimal form; scientific notation for very small or large magnitudes
/// so that a row stays readable (`6.6871e-19`, not 19 zeros).
fn write_number<W: Write>(out: &mut W, v: f64) -> io::Result<()> {
    let m = v.abs();
    if v == 0.0 || (1e-5..1e16).contains(&m) || !v.is_finite() {
        write!(out, "{v}")
    } else {
        write!(out, "{v:e}")
    }
}

/// A CSV log that starts a new file for each life of the world (a link resets the world
/// when its autopilot reconnects or restarts), so time never goes back inside one file:
/// `log.csv`, then `log-2.csv`, `log-3.csv`, ... The next file is created with its first row,
/// so a session that never steps (an autopilot that disconnects and does not come back)
/// leaves no empty file behind.
pub struct SessionLog {
    base: PathBuf,
    file_number: u32,
    rows_in_file: u64,
    csv: CsvLog<BufWriter<File>>,
    /// A new session began after rows in this file: the next row opens the next file.
    next_pending: bool,
}

impl SessionLog {
    /// Create file number `file_number` of the series named by `base`, for `vehicle`.
    pub fn open(base: &Path, file_number: u32, vehicle: &Vehicle) -> io::Result<SessionLog> {
        let path = numbered(base, file_number);
        let f = File::create(&path)?;
        tracing::info!(path = %path.display(), "CSV log");
        Ok(SessionLog {
            base: base.to_path_buf(),
            file_number,
            rows_in_file: 0,
            csv: CsvLog::new(BufWriter::with_capacity(256 * 1024, f), vehicle)?,
            next_pending: false,
        })
    }

    /// The world was reset (a new autopilot session): flush this file; rows from now on go
    /// to the next file, which is created when the first of them is written. A file with no
    /// rows yet is kept for the new session.
    pub fn next_session(log: &mut Option<SessionLog>) {
        if let Some(l) = log
            && l.rows_in_file > 0
        {
            if let Err(e) = l.csv.flush() {
                tracing::error!("writing the CSV log failed: {e}; logging stops");
                *log = None;
                return;
            }
            l.next_pending = true;
        }
    }

    /// Flush what is buffered (at shutdown); an error is reported and ends the logging.
    pub fn flush(log: &mut Option<SessionLog>) {
        if let Some(l) = log
            && let Err(e) = l.csv.flush()
        {
            tracing::error!("writing the CSV log failed: {e}; logging stops");
            *log = None;
        }
    }

    /// Write a row of `world` when its step count is a multiple of `every`; a write error is
    /// reported once and ends the logging. Returns the rows written (0 or 1).
    pub fn log_step(log: &mut Option<SessionLog>, world: &World, every: u64) -> u64 {
        let Some(l) = log else { return 0 };
        if !world.steps().is_multiple_of(every) {
            return 0;
        }
        if l.next_pending {
            match SessionLog::open(&l.base, l.file_number + 1, world.vehicle()) {
                Ok(next) => *l = next,
                Err(e) => {
                    tracing::error!("cannot open the next CSV log: {e}; logging stops");
                    *log = None;
                    return 0;
                }
            }
        }
        match l.csv.row(world) {
            Ok(()) => {
                l.rows_in_file += 1;
                1
            }
            Err(e) => {
                tracing::error!("writing the CSV log failed: {e}; logging stops");
                *log = None;
                0
            }
        }
    }
}

/// `log.csv`, then `log-2.csv`, `log-3.csv`, ... (also the recordings of a front end).
pub fn numbered(base: &Path, n: u32) -> PathBuf {
    if n <= 1 {
        return base.to_path_buf();
    }
    let stem = base
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "log".into());
    let name = match base.extension() {
        Some(ext) => format!("{stem}-{n}.{}", ext.to_string_lossy()),
        None => format!("{stem}-{n}"),
    };
    base.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::time_text;

    /// Times print with the step's decimals, never a binary fraction's tail.
    #[test]
    fn times_print_with_the_steps_precision() {
        assert_eq!(time_text(1632.0 * 0.004, 0.004), "6.528");
        assert_eq!(time_text(6.5280000000000005, 0.004), "6.528");
        assert_eq!(time_text(10.0, 0.004), "10.000");
        assert_eq!(time_text(2.0 / 1200.0, 1.0 / 1200.0), "0.0017");
        assert_eq!(time_text(0.5, 0.5), "0.5");
        assert_eq!(time_text(3.0, 1.0), "3");
        assert_eq!(time_text(1e-9, 1e-9), "0.000000001");
    }
}
