//! The viewer front end (src/view/): recordings written by `sixdof fly --rrd` and
//! `sixdof view LOG.csv` read back with Rerun's own Python SDK (tools/rrd_check.py, the
//! `rerun-sdk` pinned in tools/requirements.txt), and a viewer that never answers.
//!
//! Python: `SIXDOF_PYTHON` with tools/requirements.txt installed. Without the Rerun SDK the
//! tests print `SKIP:` and pass, unless `CI` is set, where it is a failure.
#![cfg(feature = "view")]

mod common;

use common::KillOnDrop;
use common::rrd::{read_back, rerun_python};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

fn scratch(name: &str) -> PathBuf {
    common::rrd::scratch("view", name)
}

fn sixdof(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .expect("run sixdof")
}

fn ok(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "sixdof failed: {err}");
    err
}

const SCENARIO: &str = "tests/scenarios/view_tiltrotor_faults.toml";

/// `sixdof fly SCENARIO --out csv --rrd rrd` and `more`.
fn fly(csv: &Path, rrd: &Path, more: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sixdof"));
    c.arg("fly")
        .arg(common::path(SCENARIO))
        .arg("--out")
        .arg(csv)
        .arg("--rrd")
        .arg(rrd)
        .args(more)
        .env("NO_COLOR", "1");
    c
}

/// The CSV of a flight as rows of numbers by column name.
fn csv_table(path: &Path) -> common::Table {
    common::Table::parse(&std::fs::read_to_string(path).expect("the CSV"))
}

/// `fly --rrd` of the tiltrotor transition with sensor faults, read back: every entity a
/// recording has; one sample per 1/50 s of its 25 s (1251, t = 0 to 25 s); the pose
/// (position f64 series and quaternion) equal to the CSV's at every common time to 1e-6
/// (both are the world's f64 values, the CSV's printed shortest round-trip, so the
/// difference is 0; the body's Transform3D holds float32, within 1e-6 relative); one
/// event per parameter change, each at its time.
#[test]
fn a_fly_recording_holds_the_csvs_flight_at_the_chosen_rate() {
    let Some(python) = rerun_python() else { return };
    let dir = scratch("fly");
    let (csv, rrd) = (dir.join("f.csv"), dir.join("f.rrd"));
    let out = fly(&csv, &rrd, &["--view-rate", "50"])
        .output()
        .expect("sixdof fly");
    ok(&out);
    let r = read_back(&python, &rrd);
    assert_eq!(r["recordings"], 1);
    assert_eq!(r["blueprints"], 1, "the layout is sent with the data");
    let v = "/vehicle/tiltrotor";
    let entities = r["entities"].as_object().expect("entities");
    for leaf in [
        "body",
        "body/surfaces",
        "body/rotors",
        "body/thrust",
        "trajectory",
        "wind",
        "gps",
        "events",
        "series/position",
        "series/quaternion",
        "series/altitude/true",
        "series/altitude/gps",
        "series/altitude/baro",
        "series/airspeed/tas",
        "series/angles",
        "series/attitude",
        "series/rates",
        "series/surfaces",
        "series/motors",
        "series/thrust",
        "series/wind/north",
    ] {
        assert!(
            entities.contains_key(&format!("{v}/{leaf}")),
            "{v}/{leaf} in {:?}",
            entities.keys()
        );
    }
    let statics: Vec<&str> = r["static"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    for p in [
        "/",
        "/world/ground",
        "/world/home",
        &format!("{v}/body/hull"),
    ] {
        assert!(statics.contains(&p), "{p} static in {statics:?}");
    }
    // 25 s at 50 samples per second, both ends
    assert_eq!(entities[&format!("{v}/body")], 1251);
    assert_eq!(r["position"].as_array().unwrap().len(), 1251);

    let t = csv_table(&csv);
    let cols = ["north_m", "east_m", "down_m", "q0", "q1", "q2", "q3"];
    let idx: Vec<usize> = cols.iter().map(|c| t.col(c)).collect();
    let tc = t.col("t_s");
    let by_ns: std::collections::HashMap<i64, &Vec<f64>> = t
        .rows
        .iter()
        .map(|row| ((row[tc] * 1e9).round() as i64, row))
        .collect();
    let (mut common_times, mut worst) = (0, 0.0f64);
    let pos = r["position"].as_array().unwrap();
    let quat = r["quaternion"].as_array().unwrap();
    let body = r["body"].as_array().unwrap();
    for ((p, q), b) in pos.iter().zip(quat).zip(body) {
        let f = |v: &Value, k: usize| v[k].as_f64().expect("a number");
        let ns = p[0].as_i64().unwrap();
        let Some(row) = by_ns.get(&ns) else { continue };
        common_times += 1;
        for k in 0..3 {
            worst = worst.max((f(p, k + 1) - row[idx[k]]).abs());
            let x = row[idx[k]];
            assert!(
                (f(b, k + 1) - x).abs() <= 1e-6 * x.abs().max(1.0),
                "body translation {k} at {ns} ns: {} vs {x}",
                f(b, k + 1)
            );
        }
        for k in 0..4 {
            worst = worst.max((f(q, k + 1) - row[idx[3 + k]]).abs());
        }
        // the body's rotation, xyzw in float32
        let (w, x, y, z) = (row[idx[3]], row[idx[4]], row[idx[5]], row[idx[6]]);
        for (k, want) in [x, y, z, w].iter().enumerate() {
            assert!(
                (f(b, 4 + k) - want).abs() <= 1e-6,
                "body rotation at {ns} ns"
            );
        }
    }
    assert_eq!(common_times, 1251, "every sample at a CSV row (100 rows/s)");
    assert!(worst <= 1e-6, "position and quaternion differ by {worst:e}");

    // [params] SIM_GPS_NOISE at 0 s, then the three scheduled changes
    let events: Vec<(i64, String)> = r["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| (e[0].as_i64().unwrap(), e[1].as_str().unwrap().to_string()))
        .collect();
    let params: Vec<&(i64, String)> = events.iter().filter(|e| e.1.starts_with("SIM_")).collect();
    let want = [
        (0.0, "SIM_GPS_NOISE = 0.3 (file)"),
        (6.0, "SIM_BARO_DRIFT = 0.5 (schedule)"),
        (10.0, "SIM_GPS_DISABLE = 1 (schedule)"),
        (16.0, "SIM_GPS_DISABLE = 0 (schedule)"),
    ];
    assert_eq!(params.len(), want.len(), "one event per change: {events:?}");
    for ((ns, text), (t_s, w)) in params.iter().zip(want) {
        assert_eq!(text, w);
        assert!((*ns as f64 / 1e9 - t_s).abs() < 0.005, "{w} at {ns} ns");
    }
}

/// A CSV of the first release's writer (its header: `alt_msl_m`, no `param_changes`, no
/// effector columns; the sphere, 2 s at 10 rows/s): `sixdof view` records every row, as a
/// plain box, and says what the log lacks.
#[test]
fn view_turns_an_old_csv_into_a_recording() {
    let Some(python) = rerun_python() else { return };
    let dir = scratch("old");
    let rrd = dir.join("old.rrd");
    let log = common::path("tests/data/view/first_release_sphere.csv");
    let out = sixdof(&[
        "view",
        log.to_str().unwrap(),
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    let err = ok(&out);
    assert!(err.contains("no param_changes"), "{err}");
    assert!(err.contains("plain box"), "{err}");
    let rows = std::fs::read_to_string(&log).unwrap().lines().count() - 1;
    let r = read_back(&python, &rrd);
    let body = "/vehicle/first_release_sphere/body";
    assert_eq!(r["entities"][body].as_u64(), Some(rows as u64), "{r}");
    assert!(r["entities"]["/vehicle/first_release_sphere/series/altitude/true"].is_u64());
}

/// A log of today's writer with optional columns cut away (wind, alpha and beta, the
/// effectors): recorded, what is missing said; the airframe given draws its rotors.
#[test]
fn view_records_a_csv_with_missing_optional_columns_and_says_what_it_lacks() {
    let Some(python) = rerun_python() else { return };
    let dir = scratch("partial");
    let full = dir.join("full.csv");
    ok(&sixdof(&[
        "fly",
        common::path("tests/scenarios/airframe_quadx_hover.toml")
            .to_str()
            .unwrap(),
        "--out",
        full.to_str().unwrap(),
    ]));
    let text = std::fs::read_to_string(&full).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| {
            let h = header[i];
            !(h.starts_with("wind_") || h == "alpha_rad" || h == "beta_rad" || h.ends_with("_cmd"))
        })
        .collect();
    let cut: String = text
        .lines()
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| cells[i]).collect::<Vec<_>>().join(",") + "\n"
        })
        .collect();
    let partial = dir.join("partial.csv");
    std::fs::write(&partial, cut).unwrap();
    let rrd = dir.join("partial.rrd");
    let out = sixdof(&[
        "view",
        partial.to_str().unwrap(),
        "--rrd",
        rrd.to_str().unwrap(),
        "--airframe",
        "quadx",
    ]);
    let err = ok(&out);
    for lack in ["wind_north_mps", "alpha_rad"] {
        assert!(err.contains(lack), "says {lack} is missing: {err}");
    }
    let r = read_back(&python, &rrd);
    let e = r["entities"].as_object().unwrap();
    assert!(e.contains_key("/vehicle/quadx/body/rotors"), "{e:?}");
    assert!(
        !e.contains_key("/vehicle/quadx/wind"),
        "no wind drawn: {e:?}"
    );
    assert!(!e.contains_key("/vehicle/quadx/series/angles"));
}

/// What `sixdof view` cannot draw at all is a clear error (file:line:column: key), exit
/// 2: a log without the pose's columns, a cell that is not a number.
#[test]
fn view_refuses_a_csv_without_the_pose_or_with_garbage() {
    let dir = scratch("bad");
    let refused = |name: &str, text: &str| -> String {
        let csv = dir.join(name);
        std::fs::write(&csv, text).unwrap();
        let rrd = csv.with_extension("rrd");
        let out = sixdof(&[
            "view",
            csv.to_str().unwrap(),
            "--rrd",
            rrd.to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(2));
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let err = refused("no_q.csv", "t_s,north_m,east_m,down_m,q0,q1\n0,0,0,0,1,0\n");
    assert!(err.contains("no_q.csv:1:1: q2, q3"), "{err}");
    let err = refused(
        "garbage.csv",
        "t_s,north_m,east_m,down_m,q0,q1,q2,q3\n0,0,0,0,1,0,0,0\n0.1,0,x7,0,1,0,0,0\n",
    );
    assert!(
        err.contains("garbage.csv:3:7: east_m: `x7` is not a number"),
        "{err}"
    );
}

/// A viewer address where a socket is bound but nobody answers (a listener that never
/// accepts): the flight runs to its end, the recording file is whole, and stderr says
/// once that no viewer answered.
#[test]
fn a_viewer_that_never_answers_stalls_nothing() {
    let Some(python) = rerun_python() else { return };
    let dir = scratch("deaf");
    let deaf = std::net::TcpListener::bind("127.0.0.1:0").expect("a port");
    let addr = deaf.local_addr().unwrap().to_string();
    let (csv, rrd) = (dir.join("f.csv"), dir.join("f.rrd"));
    let child = fly(&csv, &rrd, &["--view", &addr])
        .stderr(Stdio::piped())
        .spawn()
        .expect("sixdof");
    let mut child = KillOnDrop {
        child,
        name: "sixdof fly",
    };
    // a hang guard, not a speed limit: the flight takes about a second
    let status = child.wait_for(Duration::from_secs(120)).expect("it ends");
    let mut err = String::new();
    use std::io::Read;
    child
        .child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(status.success(), "{err}");
    assert_eq!(
        err.matches("no viewer answered").count(),
        1,
        "said once: {err}"
    );
    let r = read_back(&python, &rrd);
    assert_eq!(r["entities"]["/vehicle/tiltrotor/body"], 1251);
    drop(deaf);
}
