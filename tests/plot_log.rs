//! tools/plot_log.py on real logs: what it plots and how it labels it, through its `--list`
//! mode (one tab-separated line per plotted series: page, panel, y label, column, legend,
//! last plotted value, x column), which prints the layout the PNG pages are drawn from.
//!
//! Python: the interpreter in `SIXDOF_PYTHON` (default: the README's `.venv/bin/python` when it exists, else `python3`) with
//! tools/requirements.txt installed (.ci/run makes that venv). Without matplotlib the tests
//! print `SKIP:` and pass, unless `CI` is set, where it is a failure.

mod common;

use common::python_with;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sixdof-plot-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn plotter() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/plot_log.py")
}

/// One plotted series as `--list` prints it.
#[derive(Debug)]
struct Series {
    page: String,
    panel: String,
    ylabel: String,
    column: String,
    legend: String,
    last: f64,
    /// The column it is drawn against.
    x: String,
}

fn list(python: &str, csv: &Path) -> Vec<Series> {
    let out = Command::new(python)
        .arg(plotter())
        .arg(csv)
        .arg("--list")
        .output()
        .expect("run plot_log.py");
    assert!(
        out.status.success(),
        "plot_log.py --list: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            assert_eq!(f.len(), 7, "seven fields: {l}");
            Series {
                page: f[0].into(),
                panel: f[1].into(),
                ylabel: f[2].into(),
                column: f[3].into(),
                legend: f[4].into(),
                last: f[5].parse().unwrap_or_else(|_| panic!("a number: {l}")),
                x: f[6].into(),
            }
        })
        .collect()
}

fn find<'a>(series: &'a [Series], column: &str) -> &'a Series {
    series
        .iter()
        .find(|s| s.column == column)
        .unwrap_or_else(|| panic!("{column} is plotted: {series:#?}"))
}

/// `%.9g` of the plotter's last value against the log's: 1e-8 relative covers the 9 digits.
fn same(plotted: f64, expected: f64) -> bool {
    (plotted - expected).abs() <= 1e-8 * expected.abs().max(1e-300)
}

/// On a `sixdof fly` log (NESC dropped sphere, 30 s): legends name the quantity with the
/// unit it is drawn in (`phi (deg)`, not `phi_rad (deg)`), angles are drawn in degrees, the
/// quaternion's axis says it is unitless, the vertical speed is drawn as the climb rate (up
/// positive: the falling sphere's is negative, minus its `v_down_mps`), time is not drawn
/// as data, and the PNG pages are written.
#[test]
fn plot_log_labels_a_fly_log_by_quantity_and_plotted_unit() {
    let Some(python) = python_with("matplotlib", "matplotlib") else {
        return;
    };
    let dir = scratch("fly");
    let csv = dir.join("sphere.csv");
    let status = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args([
            "fly",
            common::path("tests/scenarios/nesc_sphere_norot.toml")
                .to_str()
                .unwrap(),
        ])
        .arg("--out")
        .arg(&csv)
        .status()
        .expect("run sixdof fly");
    assert!(status.success());
    let log = common::Table::read(csv.to_str().unwrap());
    let last = log.rows.last().unwrap().clone();
    let series = list(&python, &csv);

    let phi = find(&series, "phi_rad");
    assert_eq!(
        (phi.legend.as_str(), phi.ylabel.as_str()),
        ("phi (deg)", "deg")
    );
    let p = find(&series, "p_rps");
    assert_eq!(
        (p.legend.as_str(), p.ylabel.as_str()),
        ("p (deg/s)", "deg/s")
    );
    let alpha = find(&series, "alpha_rad");
    assert!(
        same(alpha.last, last[log.col("alpha_rad")].to_degrees()),
        "{alpha:?}"
    );
    for s in &series {
        // A legend with a unit names the quantity without the column's unit suffix; one
        // without (q0, mach) is the column's name. No axis is labelled "-" or nothing.
        if s.legend.contains(" (") {
            assert!(
                !s.legend.contains(&s.column),
                "a unit suffix in the legend: {s:?}"
            );
        } else {
            assert_eq!(s.legend, s.column);
        }
        assert!(!s.ylabel.is_empty() && s.ylabel != "-", "{s:?}");
    }
    assert_eq!(find(&series, "mach").ylabel, "unitless");
    for q in ["q0", "q1", "q2", "q3"] {
        assert_eq!(find(&series, q).ylabel, "quaternion component (unitless)");
    }

    let climb = find(&series, "v_down_mps");
    assert_eq!(climb.panel, "climb rate (up positive)");
    assert_eq!(climb.legend, "climb rate = -v_down (m/s)");
    let v_down = last[log.col("v_down_mps")];
    assert!(v_down > 200.0, "the sphere falls: v_down {v_down}");
    assert!(same(climb.last, -v_down), "{climb:?} vs v_down {v_down}");

    assert!(
        series.iter().all(|s| s.column != "t_s"),
        "time is the x axis"
    );

    let out = Command::new(&python)
        .arg(plotter())
        .arg(&csv)
        .arg("--out")
        .arg(dir.join("plots"))
        .output()
        .expect("run plot_log.py");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let pages: std::collections::BTreeSet<&str> = series.iter().map(|s| s.page.as_str()).collect();
    for page in pages {
        let png = dir.join("plots").join(format!("{page}.png"));
        let size = std::fs::metadata(&png).map(|m| m.len()).unwrap_or(0);
        assert!(size > 1000, "{} written ({size} bytes)", png.display());
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// On a log with the stand-in's columns (tools/autopilot_standin.py --log): the clock
/// `time_usec_us` is not plotted against `t_s`, and a climb rate that is already up positive
/// (`climb_state_mps`) is drawn as it is.
#[test]
fn plot_log_draws_no_time_column_as_data() {
    let Some(python) = python_with("matplotlib", "matplotlib") else {
        return;
    };
    let dir = scratch("standin");
    let csv = dir.join("standin.csv");
    std::fs::write(
        &csv,
        "t_s,time_usec_us,armed_bool,alt_state_rel_m,climb_state_mps,phi_rad,motor1_norm\n\
         0.000,4000,1,0.0,0.00,0.0,0.70\n\
         0.004,8000,1,0.1,0.50,0.1,0.71\n",
    )
    .unwrap();
    let series = list(&python, &csv);
    std::fs::remove_dir_all(&dir).ok();
    let columns: Vec<&str> = series.iter().map(|s| s.column.as_str()).collect();
    assert!(
        !columns.contains(&"time_usec_us") && !columns.contains(&"t_s"),
        "{columns:?}"
    );
    assert_eq!(
        columns.len(),
        5,
        "every other column is plotted: {columns:?}"
    );
    let climb = find(&series, "climb_state_mps");
    assert_eq!(climb.legend, "climb_state (m/s)");
    assert_eq!(climb.last, 0.5);
    assert_eq!(find(&series, "motor1_norm").legend, "motor1 (normalised)");
}

/// `sixdof fly` of `scenario` (a path, or TOML text written to `dir`) into `dir/name.csv`;
/// a crash (exit 4) keeps its log.
fn fly_log(dir: &Path, name: &str, scenario: &str) -> PathBuf {
    let scenario = if scenario.ends_with(".toml") {
        common::path(scenario)
    } else {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, scenario).unwrap();
        file
    };
    let csv = dir.join(format!("{name}.csv"));
    let status = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .arg("fly")
        .arg(&scenario)
        .arg("--out")
        .arg(&csv)
        .stderr(Stdio::null())
        .status()
        .expect("run sixdof fly");
    assert!(matches!(status.code(), Some(0 | 4)), "fly {name}: {status}");
    csv
}

/// On the quadplane's transition (tests/scenarios/vtol_quadplane_transition.toml): every
/// propulsor command is on the controls page, the pusher's (`pusher_cmd`, which no motor
/// name pattern matches) too; the ground track is a page of its own, north drawn over
/// east; and the ECEF coordinates are drawn as offsets from the start, which the legend
/// gives (a 4.3e6 m coordinate moving 100 m is a flat line on its own axis).
#[test]
fn plot_log_draws_every_command_the_ground_track_and_ecef_offsets() {
    let Some(python) = python_with("matplotlib", "matplotlib") else {
        return;
    };
    let dir = scratch("vtol");
    let csv = fly_log(
        &dir,
        "vtol",
        "tests/scenarios/vtol_quadplane_transition.toml",
    );
    let log = common::Table::read(csv.to_str().unwrap());
    let series = list(&python, &csv);
    std::fs::remove_dir_all(&dir).ok();
    let commands: Vec<&String> = log.header.iter().filter(|h| h.ends_with("_cmd")).collect();
    assert_eq!(commands.len(), 5, "{commands:?}");
    for c in commands {
        let s = find(&series, c);
        assert_eq!(
            (s.page.as_str(), s.panel.as_str(), s.ylabel.as_str()),
            ("controls", "motors / throttle", "command, 0..1"),
            "{s:?}"
        );
    }
    let first = log.rows.first().unwrap();
    let last = log.rows.last().unwrap();

    let track = find(&series, "north_m");
    let track = series
        .iter()
        .find(|s| s.page == "ground_track")
        .unwrap_or_else(|| panic!("a ground track page: {track:?}"));
    assert_eq!(
        (track.column.as_str(), track.x.as_str()),
        ("north_m", "east_m")
    );
    assert!(same(track.last, last[log.col("north_m")]), "{track:?}");
    assert!(track.last > 100.0, "the transition flies north: {track:?}");

    for axis in ["x", "y", "z"] {
        let column = format!("ecef_{axis}_m");
        let s = find(&series, &column);
        let (start, end) = (first[log.col(&column)], last[log.col(&column)]);
        assert_eq!(s.panel, "ECEF, offset from the start");
        assert_eq!(s.legend, format!("ecef_{axis} - {start:.1} (m)"));
        assert!(
            (s.last - (end - start)).abs() < 1e-6,
            "{s:?}: {start} -> {end}"
        );
        assert_eq!(s.x, "t_s");
    }
}

/// A quadx hovering open loop in a 5 m/s wind with moderate turbulence tumbles within
/// seconds (`fly` stops at the crash, 3.5 s): its heading passes 180 deg, which the log
/// writes wrapped (a step of about -360 deg). The plot unwraps it: the last plotted value
/// is the log's plus the whole turns the log wrapped.
#[test]
fn plot_log_unwraps_the_heading_of_a_tumbling_quad() {
    let Some(python) = python_with("matplotlib", "matplotlib") else {
        return;
    };
    let dir = scratch("tumble");
    let mut scenario = String::from(
        "airframe = \"quadx\"\nduration_s = 10.0\n[initial]\nlat_deg = 47.397742\n\
         lon_deg = 8.545594\nalt_m = 508.0\nhome_alt_m = 488.0\n\
         [params]\nSIM_WIND_SPD = 5.0\nSIM_WIND_TURB = 2.0\n",
    );
    for (ch, u) in [(0, 0.728216), (1, 0.725164), (2, 0.728216), (3, 0.725164)] {
        scenario += &format!("[[controls]]\nchannel = {ch}\nkind = \"constant\"\nvalue = {u}\n");
    }
    let csv = fly_log(&dir, "tumble", &scenario);
    let log = common::Table::read(csv.to_str().unwrap());
    let series = list(&python, &csv);
    std::fs::remove_dir_all(&dir).ok();
    let psi: Vec<f64> = log
        .column("psi_rad")
        .iter()
        .map(|v| v.to_degrees())
        .collect();
    let turns: f64 = psi
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| d.abs() > 180.0)
        .map(|d| -360.0 * (d / 360.0).round())
        .sum();
    assert!(turns != 0.0, "the heading wraps in this log");
    let s = find(&series, "psi_rad");
    let expected = psi.last().unwrap() + turns;
    assert!(
        (s.last - expected).abs() < 1e-6,
        "{s:?}: expected {expected}"
    );
}

/// Every angle of the Euler and alpha/beta panels is unwrapped, in radians or degrees: a
/// roll, heading and angle of attack that go on through 180 deg are drawn going on (the
/// last values 190, 200 and 185 deg), not jumping to -170, -160, -175 deg; pitch, which
/// never wraps, is drawn as it is.
#[test]
fn plot_log_unwraps_euler_angles_and_alpha_in_any_unit() {
    let Some(python) = python_with("matplotlib", "matplotlib") else {
        return;
    };
    let dir = scratch("wrap");
    let csv = dir.join("wrap.csv");
    let (d170, d175) = (170f64.to_radians(), 175f64.to_radians());
    let (dm170, dm175) = (-170f64.to_radians(), -175f64.to_radians());
    std::fs::write(
        &csv,
        format!(
            "t_s,phi_rad,theta_rad,heading_deg,alpha_rad\n\
             0.0,{d170},0.1,170.0,{d175}\n\
             0.1,{dm170},0.2,-170.0,{dm175}\n\
             0.2,{dm170},0.3,-160.0,{dm175}\n"
        ),
    )
    .unwrap();
    let series = list(&python, &csv);
    std::fs::remove_dir_all(&dir).ok();
    for (column, last) in [
        ("phi_rad", 190.0),
        ("heading_deg", 200.0),
        ("alpha_rad", 185.0),
        ("theta_rad", 0.3f64.to_degrees()),
    ] {
        let s = find(&series, column);
        assert!(same(s.last, last), "{s:?}: expected {last}");
    }
}

/// `plot_log.py --list | head` ends quietly when the reader has gone: exit 0 and nothing
/// on stderr (no BrokenPipeError traceback). The pipe's read end is closed before the
/// script starts, so every write meets EPIPE.
#[test]
fn plot_log_into_a_closed_pipe_ends_quietly() {
    let Some(python) = python_with("matplotlib", "matplotlib") else {
        return;
    };
    let dir = scratch("pipe");
    let csv = fly_log(&dir, "sphere", "tests/scenarios/nesc_sphere_norot.toml");
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let out = Command::new(&python)
        .arg(plotter())
        .arg(&csv)
        .arg("--list")
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .expect("run plot_log.py");
    std::fs::remove_dir_all(&dir).ok();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.is_empty(), "quiet: {err}");
}

/// `--out DIR/` (a trailing slash, as the README writes it): the pages it reports are
/// `DIR/page.png`, no doubled slash, and each exists. (A two-column log: two pages to draw.)
#[test]
fn plot_log_reports_its_pages_without_doubled_slashes() {
    let Some(python) = python_with("matplotlib", "matplotlib") else {
        return;
    };
    let dir = scratch("slash");
    let csv = dir.join("small.csv");
    std::fs::write(
        &csv,
        "t_s,alt_ellipsoid_m,phi_rad\n0.0,500.0,0.0\n0.1,501.0,0.1\n",
    )
    .unwrap();
    let out = Command::new(&python)
        .arg(plotter())
        .arg(&csv)
        .arg("--out")
        .arg(format!("{}/", dir.join("plots").display()))
        .output()
        .expect("run plot_log.py");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!stdout.contains("//"), "{stdout}");
    let pages: Vec<&str> = stdout.lines().skip(1).map(str::trim).collect();
    assert_eq!(pages.len(), 2, "{stdout}");
    for page in pages {
        assert!(Path::new(page).is_file(), "{page} written: {stdout}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
