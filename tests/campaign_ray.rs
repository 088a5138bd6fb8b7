//! tools/campaign.py as CI can run it (no PX4): a campaign of stand-in flights
//! (tools/autopilot_standin.py's hover against `sixdof run --speed max`) in dispersed winds
//! and masses, scheduled by a local Ray with 2 CPUs; one of its flights flown again alone
//! with `--only`; `sixdof batch` in two shards through Ray, merged; and specs it must refuse
//! before any flight starts (docs/campaigns.md).
//!
//! Python: the interpreter in `SIXDOF_PYTHON` (default: the README's `.venv/bin/python` when it exists, else `python3`) with tools/requirements.txt
//! installed (ray, pyarrow, pymavlink). Without them the tests print `SKIP:` and pass, unless
//! `CI` is set, where a missing package is a failure.
//!
//! The flights' instances: `FLIGHTS` consecutive ones from `common::ports`.

mod common;

use common::python_with;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::Mutex;

/// One local Ray at a time: two starting together on a 2-core machine only slow each other.
static RAY: Mutex<()> = Mutex::new(());

const FLIGHTS: usize = 4;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sixdof-campaign-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn campaign(python: &str, args: &[&str]) -> Output {
    Command::new(python)
        .arg(common::path("tools/campaign.py"))
        .args(args)
        .args(["--sixdof", env!("CARGO_BIN_EXE_sixdof")])
        .stdin(Stdio::null())
        .output()
        .expect("run tools/campaign.py")
}

fn text(o: &Output) -> String {
    format!(
        "exit {:?}\n--- stdout ---\n{}\n--- stderr ---\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// runs.parquet as (column names in order, rows as JSON objects), read with pyarrow.
fn parquet(python: &str, path: &Path) -> (Vec<String>, Vec<Value>) {
    let out = Command::new(python)
        .args([
            "-c",
            "import json, sys, pyarrow.parquet as pq\n\
             t = pq.read_table(sys.argv[1])\n\
             print(json.dumps({'names': t.column_names, 'rows': t.to_pylist()}))",
        ])
        .arg(path)
        .output()
        .expect("read the parquet with pyarrow");
    assert!(out.status.success(), "{}", text(&out));
    let doc: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let names = doc["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap().to_string())
        .collect();
    (names, doc["rows"].as_array().unwrap().clone())
}

/// The spec file of the stand-in campaign, and its `instance_base` (free instances).
fn spec(dir: &Path, extra: &str) -> (PathBuf, u16) {
    let base = common::ports::instances(FLIGHTS as u16);
    let path = dir.join("standin.toml");
    std::fs::write(
        &path,
        format!(
            "runner = \"standin\"\nflights = {FLIGHTS}\nseed = 11\n\
             instance_base = {base}\ntimeout_s = 40.0\n\
             [mission]\ntarget_alt_m = 5.0\nduration_s = 12.0\ntol_m = 0.5\nhold_s = 4.0\n\
             [dispersions]\nSIM_WIND_SPD = {{ uniform = [1.0, 8.0] }}\n\
             SIM_WIND_DIR = {{ uniform = [0.0, 360.0] }}\n\
             mass_scale = {{ uniform = [0.9, 1.1] }}\n{extra}"
        ),
    )
    .unwrap();
    (path, base)
}

/// Four stand-in flights in winds of 1-8 m/s from any direction, on quads 10 % lighter to
/// 10 % heavier, two at a time on a local Ray: the table has one row per flight, `run` first and 0..3, then the dispersed values
/// (named with their units) inside their ranges, and every flight held its hover (the
/// stand-in's own check: mean altitude over the last 5 s within 0.5 m of 5 m; and the
/// plant's truth over the 4 s window within 0.5 m). Flight 2 flown again alone
/// (`--only 2`) draws the same wind, mass and plant seed (a pure function of the campaign seed
/// and the flight number) and passes again.
#[test]
fn a_standin_campaign_on_ray_scores_every_flight_and_reflies_one_alone() {
    let Some(python) = python_with("ray, pyarrow, pymavlink", "ray, pyarrow and pymavlink") else {
        return;
    };
    let _ray = RAY.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("standin");
    let (spec, base) = spec(&dir, "");
    let spec = spec.to_str().unwrap();
    let out = dir.join("campaign");
    let o = campaign(
        &python,
        &[spec, "--out", out.to_str().unwrap(), "--jobs", "2"],
    );
    assert!(o.status.success(), "{}", text(&o));
    let (names, rows) = parquet(&python, &out.join("runs.parquet"));
    assert_eq!(
        names[..4],
        ["run", "SIM_WIND_SPD_mps", "SIM_WIND_DIR_deg", "mass_scale"],
        "{names:?}"
    );
    for col in [
        "outcome",
        "pass",
        "hold_alt_err_max_m",
        "wall_s",
        "exit_code",
        "seed",
    ] {
        assert!(names.iter().any(|n| n == col), "no {col} in {names:?}");
    }
    assert_eq!(rows.len(), FLIGHTS, "{rows:?}");
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r["run"], i as u64, "{r}");
        let spd = r["SIM_WIND_SPD_mps"].as_f64().unwrap();
        let dir_deg = r["SIM_WIND_DIR_deg"].as_f64().unwrap();
        assert!((1.0..=8.0).contains(&spd), "{r}");
        assert!((0.0..=360.0).contains(&dir_deg), "{r}");
        let mass = r["mass_scale"].as_f64().unwrap();
        assert!((0.9..=1.1).contains(&mass), "{r}");
        assert_eq!(r["outcome"], "pass", "{r}");
        assert_eq!(r["pass"], true, "{r}");
        assert_eq!(r["exit_code"], 0, "{r}");
        assert_eq!(r["instance"], u64::from(base) + i as u64, "{r}");
        let dz = r["hold_alt_err_max_m"].as_f64().unwrap();
        assert!(dz <= 0.5, "{r}");
        // the world the flight flew holds its wind and mass (serde_json reads floats to
        // within an ulp or so, hence the tolerance)
        let world = std::fs::read_to_string(out.join(format!("runs/{i:04}/world.toml"))).unwrap();
        let value = |key: &str| -> f64 {
            world
                .lines()
                .find_map(|l| l.strip_prefix(&format!("{key} = ")))
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("no {key} in {world}"))
        };
        assert!((value("SIM_WIND_SPD") - spd).abs() <= 1e-12, "{world}");
        assert!((value("mass_scale") - mass).abs() <= 1e-12, "{world}");
        assert!(world.contains("\n[vehicle]\nmass_scale = "), "{world}");
    }
    // four different winds: the draws depend on the flight number
    let mut speeds: Vec<f64> = rows
        .iter()
        .map(|r| r["SIM_WIND_SPD_mps"].as_f64().unwrap())
        .collect();
    speeds.dedup();
    assert_eq!(speeds.len(), FLIGHTS, "{speeds:?}");
    let csv = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert!(
        csv.starts_with("run,SIM_WIND_SPD_mps,SIM_WIND_DIR_deg,mass_scale,"),
        "{csv}"
    );
    assert_eq!(csv.lines().count(), FLIGHTS + 1, "{csv}");
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("Pass rate: 4/4"), "report");
    assert!(
        report.contains("data:image/png;base64,"),
        "report without plots"
    );
    assert!(report.contains("--only"), "report without re-fly commands");

    // flight 2 alone: the same dispersed values, plant seed and outcome
    let again = dir.join("refly-2");
    let o = campaign(
        &python,
        &[spec, "--out", again.to_str().unwrap(), "--only", "2"],
    );
    assert!(o.status.success(), "{}", text(&o));
    let (_, alone) = parquet(&python, &again.join("runs.parquet"));
    assert_eq!(alone.len(), 1, "{alone:?}");
    for key in [
        "run",
        "SIM_WIND_SPD_mps",
        "SIM_WIND_DIR_deg",
        "mass_scale",
        "seed",
        "outcome",
        "pass",
    ] {
        assert_eq!(
            alone[0][key], rows[2][key],
            "{key}: {} vs {}",
            alone[0], rows[2]
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `tools/campaign.py batch`: `sixdof batch` of the shipped gust campaign (its first 8 runs)
/// in 2 shards, each a Ray task, merged: the same table as one unsharded `sixdof batch`, row
/// for row, in runs.csv (the shards' lines as they wrote them, sorted by run) and in
/// runs.parquet (pyarrow's reading of both files).
#[test]
fn a_batch_campaign_in_two_ray_shards_merges_to_the_unsharded_table() {
    let Some(python) = python_with("ray, pyarrow", "ray and pyarrow") else {
        return;
    };
    let _ray = RAY.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("batch");
    let gust = common::path("campaigns/cessna172_gust.toml");
    let gust = gust.to_str().unwrap();
    let whole = dir.join("whole");
    let o = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(["batch", gust, "--runs", "8", "--jobs", "2", "--out"])
        .arg(&whole)
        .output()
        .expect("sixdof batch");
    assert!(o.status.success(), "{}", text(&o));
    let sharded = dir.join("sharded");
    let o = campaign(
        &python,
        &[
            "batch",
            gust,
            "--shards",
            "2",
            "--runs",
            "8",
            "--jobs",
            "2",
            "--out",
            sharded.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    for k in 0..2 {
        let shard = std::fs::read_to_string(sharded.join(format!("shard-{k}/runs.csv"))).unwrap();
        assert_eq!(shard.lines().count(), 5, "shard {k} holds 4 runs:\n{shard}");
    }
    let csv = |d: &Path| std::fs::read_to_string(d.join("runs.csv")).unwrap();
    assert_eq!(csv(&sharded), csv(&whole), "runs.csv");
    assert!(csv(&whole).starts_with("run,"), "{}", csv(&whole));
    let (names, rows) = parquet(&python, &sharded.join("runs.parquet"));
    let (names_whole, rows_whole) = parquet(&python, &whole.join("runs.parquet"));
    assert_eq!(names, names_whole);
    assert_eq!(names[0], "run");
    assert_eq!(rows.len(), 8);
    assert_eq!(rows, rows_whole, "runs.parquet");
    std::fs::remove_dir_all(&dir).ok();
}

/// Specs are checked before any flight: an unknown key, a range outside the parameter's,
/// an unknown dispersion form each exit 2 naming file:line: key, and fly nothing.
#[test]
fn bad_specs_are_refused_with_file_line_and_key_before_any_flight() {
    let Some(python) = python_with("tomllib", "tomllib (Python >= 3.11)") else {
        return;
    };
    let dir = scratch("bad");
    let cases = [
        // (appended to the spec, line, key, words of the message)
        (
            "SIM_WIND_SPX = 3.0\n",
            15,
            "dispersions.SIM_WIND_SPX",
            "unknown",
        ),
        (
            "SIM_WIND_TURB = { uniform = [0, 5] }\n",
            15,
            "dispersions.SIM_WIND_TURB.uniform",
            "outside SIM_WIND_TURB's range 0 .. 3",
        ),
        (
            "inertia_scale = { triangular = [0.9, 1.1] }\n",
            15,
            "dispersions.inertia_scale.triangular",
            "unknown form",
        ),
        (
            "SIM_WIND_TURB = { normal = { mean = 1, sigma = 1 } }\n",
            15,
            "dispersions.SIM_WIND_TURB.normal",
            "whole numbers",
        ),
        ("[mission2]\n", 15, "mission2", "unknown key"),
    ];
    for (extra, line, key, words) in cases {
        let (spec, _) = spec(&dir, extra);
        let out = dir.join("out");
        let o = campaign(
            &python,
            &[spec.to_str().unwrap(), "--out", out.to_str().unwrap()],
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra}: {}", text(&o));
        let want = format!("{}:{line}: {key}: ", spec.display());
        assert!(err.contains(&want), "{extra}: wanted {want:?} in {err}");
        assert!(err.contains(words), "{extra}: wanted {words:?} in {err}");
        assert!(
            !out.exists(),
            "{extra}: a refused spec made {}",
            out.display()
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
