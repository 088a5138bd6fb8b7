//! Interrupting headless runs with real signals sent to a real `sixdof` process (POSIX
//! `kill`): SIGINT and SIGTERM stop `sixdof fly` on a whole CSV row, flushed, say
//! `interrupted at t = ... s` and exit 130 / 143 (128 + the signal, README "Exit codes");
//! a `fly` started with SIGINT ignored, as a non-interactive shell starts `cmd &`, keeps
//! ignoring it and still stops on SIGTERM; `sixdof batch` stopped by a signal keeps its
//! finished runs as whole journal rows and `--resume` completes the table an uninterrupted
//! campaign writes.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// One hour of quadx resting on its skids, 3601 rows: about two seconds of wall time, long
/// enough to be interrupted mid-flight.
const HOUR: &str = "benches/scenarios/quadx_ground_hour.toml";

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sixdof-intr-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Send `signal` (`INT`, `TERM`) to the child.
fn kill(child: &Child, signal: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .expect("run kill")
        .success();
    assert!(ok, "kill -{signal}");
}

/// Wait until `path` holds at least `lines` lines (the child is under way).
fn wait_for_lines(path: &Path, lines: usize) {
    let t0 = Instant::now();
    while std::fs::read_to_string(path).map_or(0, |t| t.lines().count()) < lines {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "{path:?} stays short"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// `sixdof fly HOUR --out out` under `sh -c` with `prelude` before it (`trap '' INT` to
/// start it with SIGINT ignored), its stderr piped.
fn fly(out: &Path, prelude: &str) -> Child {
    let bin = env!("CARGO_BIN_EXE_sixdof");
    let scenario = common::path(HOUR);
    Command::new("sh")
        .args([
            "-c",
            &format!(
                "{prelude} exec '{bin}' fly '{}' --out '{}'",
                scenario.display(),
                out.display()
            ),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start sixdof fly")
}

/// The log is whole rows: every line ends in a newline, has the header's cells, and every
/// cell is a number; returns the rows' times.
fn whole_rows(csv: &str) -> Vec<f64> {
    assert!(csv.ends_with('\n'), "the log ends on a whole row");
    let mut lines = csv.lines();
    let width = lines.next().expect("header").split(',').count();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), width, "a whole row: {l}");
            for c in &cells {
                c.parse::<f64>()
                    .unwrap_or_else(|_| panic!("`{c}` is a number: {l}"));
            }
            cells[0].parse().unwrap()
        })
        .collect()
}

/// Interrupt a `fly` with `signal` once it has written some rows: it exits with `code`, says
/// where it stopped and how many rows it wrote, and the log holds exactly those rows,
/// whole, the last within one output period (1 s) of the time said.
fn interrupted_fly_ends_on_a_whole_row(signal: &str, name: &str, code: i32) {
    let dir = scratch(signal);
    let out = dir.join("hour.csv");
    let mut child = fly(&out, "");
    wait_for_lines(&out, 50);
    kill(&child, signal);
    let status = child.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(code), "{err}");
    let line = err
        .lines()
        .find(|l| l.starts_with("interrupted at t = "))
        .unwrap_or_else(|| panic!("no `interrupted at t = ` line: {err}"));
    assert!(line.contains(&format!("({name})")), "{line}");
    let t: f64 = line["interrupted at t = ".len()..]
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(t > 0.0 && t < 3600.0, "stopped mid-flight: {line}");
    let times = whole_rows(&std::fs::read_to_string(&out).unwrap());
    assert!(
        line.contains(&format!("{} whole rows written", times.len())),
        "{line}: the log has {} rows",
        times.len()
    );
    let last = *times.last().unwrap();
    assert!(
        last <= t && t - last <= 1.0,
        "last row at {last} s, stopped at {t} s"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sigint_stops_fly_on_a_whole_row_with_exit_130() {
    interrupted_fly_ends_on_a_whole_row("INT", "SIGINT", 130);
}

#[test]
fn sigterm_stops_fly_on_a_whole_row_with_exit_143() {
    interrupted_fly_ends_on_a_whole_row("TERM", "SIGTERM", 143);
}

/// Started with SIGINT ignored (`trap '' INT`, as `cmd &` in a script), `fly` ignores
/// SIGINT (still running 300 ms later, the log growing) and stops on SIGTERM.
#[test]
fn a_fly_started_with_sigint_ignored_ignores_it_and_stops_on_sigterm() {
    let dir = scratch("ignored");
    let out = dir.join("hour.csv");
    let mut child = fly(&out, "trap '' INT;");
    wait_for_lines(&out, 50);
    kill(&child, "INT");
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        child.try_wait().unwrap().is_none(),
        "SIGINT ignored: still flying"
    );
    kill(&child, "TERM");
    let status = child.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(143), "{err}");
    assert!(
        err.contains("interrupted at t = ") && err.contains("(SIGTERM)"),
        "{err}"
    );
    whole_rows(&std::fs::read_to_string(&out).unwrap());
    std::fs::remove_dir_all(&dir).ok();
}

/// `sixdof batch` stopped by SIGTERM exits 143, says it was interrupted and how to go on,
/// writes no table, and its journal holds whole rows only; `--resume` then writes the table
/// of an uninterrupted campaign, row for row.
#[test]
fn a_campaign_stopped_by_sigterm_keeps_whole_rows_and_resumes() {
    let gust = "campaigns/cessna172_gust.toml";
    let (fresh, cut) = (scratch("fresh"), scratch("cut"));
    let batch = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_sixdof"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .arg("batch")
            .arg(gust)
            .args(["--runs", "30"])
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start sixdof batch")
    };
    let whole = batch(&["--out", fresh.to_str().unwrap()])
        .wait_with_output()
        .unwrap();
    assert!(whole.status.success());
    let child = batch(&["--jobs", "1", "--out", cut.to_str().unwrap()]);
    let journal = cut.join("runs.partial.csv");
    wait_for_lines(&journal, 4);
    kill(&child, "TERM");
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(143), "{err}");
    assert!(
        err.contains("interrupted at t = ") && err.contains("--resume"),
        "{err}"
    );
    assert!(
        !cut.join("runs.csv").exists(),
        "no table of an unfinished campaign"
    );
    let text = std::fs::read_to_string(&journal).unwrap();
    assert!(text.ends_with('\n'), "whole rows");
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let width = reader.headers().unwrap().len();
    let mut finished = 0;
    for r in reader.records() {
        assert_eq!(r.unwrap().len(), width, "a whole journal row");
        finished += 1;
    }
    assert!((3..30).contains(&finished), "{finished} runs finished");
    let resumed = batch(&["--resume", "--out", cut.to_str().unwrap()])
        .wait_with_output()
        .unwrap();
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    let table = |d: &Path| std::fs::read_to_string(d.join("runs.csv")).unwrap();
    assert_eq!(table(&cut), table(&fresh));
    std::fs::remove_dir_all(&fresh).ok();
    std::fs::remove_dir_all(&cut).ok();
}
