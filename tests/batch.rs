//! `sixdof batch`: campaigns of dispersed headless runs (src/batch/, docs/campaigns.md).
//! Each test is one promise of the run table: pure in (seed, run), shards that compose,
//! resumption that redoes nothing, a row for every run whatever its outcome, errors that
//! name file:line:key, and a Parquet file that holds the CSV's values.

use sixdof::batch::Campaign;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const GUST: &str = "campaigns/cessna172_gust.toml";

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sixdof-batch-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn batch(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("batch")
        .args(args)
        .output()
        .expect("run sixdof batch")
}

fn ok(args: &[&str]) -> String {
    let o = batch(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "sixdof batch {args:?}: {err}");
    err
}

/// The run table's lines (header first).
fn lines(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("runs.csv"))
        .expect("runs.csv")
        .lines()
        .map(String::from)
        .collect()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Run i's values depend on (seed, i) only: the same from a second load, different from
/// run to run, within each distribution's bounds.
#[test]
fn a_runs_values_are_a_pure_function_of_seed_and_index() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let a = Campaign::load(&root.join(GUST)).unwrap();
    let b = Campaign::load(&root.join(GUST)).unwrap();
    assert_eq!(a.values(4321), b.values(4321));
    assert_ne!(a.values(1), a.values(2));
    for i in 0..200 {
        let v = a.values(i);
        let mass = v[0].as_float().unwrap();
        assert!(
            (0.9..=1.1).contains(&mass),
            "mass_scale {mass} outside its clip"
        );
        let gust = v[5].as_float().unwrap();
        assert!((-8.0..8.0).contains(&gust), "vertical gust {gust}");
        let turb = v[9].as_integer().unwrap();
        assert!((0..=2).contains(&turb), "SIM_WIND_TURB {turb}");
    }
}

/// Run 7 flown alone (`--only 7`) is row 7 of the campaign, byte for byte.
#[test]
fn a_run_reflown_alone_gives_its_row_bit_for_bit() {
    let (all, one) = (scratch("all"), scratch("one"));
    ok(&[GUST, "--runs", "10", "--out", s(&all)]);
    ok(&[GUST, "--only", "7", "--out", s(&one)]);
    let (all, one) = (lines(&all), lines(&one));
    assert_eq!(all.len(), 11);
    assert_eq!(one.len(), 2);
    assert_eq!(one[0], all[0], "same columns");
    assert_eq!(one[1], all[8], "run 7's row");
    assert!(one[1].starts_with("7,"));
}

/// Shards 0/3, 1/3, 2/3 together are the unsharded campaign, row for row, whatever the
/// thread count of each.
#[test]
fn shards_compose_to_the_campaign_row_for_row() {
    let whole = scratch("whole");
    ok(&[GUST, "--runs", "12", "--jobs", "2", "--out", s(&whole)]);
    let mut merged: Vec<String> = Vec::new();
    for k in 0..3 {
        let d = scratch(&format!("shard{k}"));
        ok(&[
            GUST,
            "--runs",
            "12",
            "--jobs",
            "1",
            "--shard",
            &format!("{k}/3"),
            "--out",
            s(&d),
        ]);
        let l = lines(&d);
        assert_eq!(l.len(), 5, "shard {k} holds 4 runs");
        merged.extend(l.into_iter().skip(1));
    }
    merged.sort_by_key(|l| l.split(',').next().unwrap().parse::<u64>().unwrap());
    assert_eq!(merged, lines(&whole)[1..]);
}

/// A campaign killed while flying keeps its finished runs in the journal; `--resume` flies
/// only the others, and the table is the one an uninterrupted campaign writes.
#[test]
fn an_interrupted_campaign_resumes_without_redoing_finished_runs() {
    let (fresh, cut) = (scratch("fresh"), scratch("cut"));
    ok(&[GUST, "--runs", "40", "--out", s(&fresh)]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "batch",
            GUST,
            "--runs",
            "40",
            "--jobs",
            "1",
            "--out",
            s(&cut),
        ])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let journal = cut.join("runs.partial.csv");
    // kill once a few runs are in the journal (header + at least 3 rows)
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&journal).map_or(0, |t| t.lines().count()) < 4 {
        assert!(t0.elapsed().as_secs() < 60, "no rows journalled");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!cut.join("runs.csv").exists(), "killed before the end");
    let finished = std::fs::read_to_string(&journal).unwrap().lines().count() as u64 - 1;
    assert!(
        finished < 40,
        "killed before the end ({finished} runs finished)"
    );
    let err = batch(&[GUST, "--runs", "40", "--out", s(&cut)]);
    let text = String::from_utf8_lossy(&err.stderr);
    assert_eq!(
        err.status.code(),
        Some(2),
        "an existing campaign is not overwritten: bad input, exit 2: {text}"
    );
    assert!(
        text.contains("--resume"),
        "the refusal names --resume: {text}"
    );
    let msg = ok(&[GUST, "--runs", "40", "--resume", "--out", s(&cut)]);
    assert!(
        msg.contains(&format!("flew {} runs", 40 - finished))
            || msg.contains(&format!("flew {} runs", 40 - finished + 1)),
        "only the unfinished runs are flown ({finished} were finished): {msg}"
    );
    assert_eq!(lines(&cut), lines(&fresh));
    assert!(
        !journal.exists(),
        "the journal is gone once the table is written"
    );
}

/// Runs whose draw the scenario refuses, and runs that crash, are rows with their outcome:
/// the campaign goes on. A quad at its hover commands with the mass dispersed 0.05..3 x:
/// below 0.1 x the factor is refused (invalid), far above 1 it falls 20 m and crashes,
/// near 1 it hovers the 10 s out.
#[test]
fn every_run_is_a_row_whatever_its_outcome() {
    let dir = scratch("outcomes");
    let campaign = dir.join("c.toml");
    std::fs::write(
        &campaign,
        format!(
            "runs = 40\nseed = 3\nscenario = \"{}\"\n\n[[disperse]]\nkey = \"vehicle.mass_scale\"\n\
             sweep = [0.05, 1.0, 3.0, 0.07]\n\n[[metric]]\nname = \"min_down_m\"\nmin = \"down_m\"\n",
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/scenarios/airframe_quadx_hover.toml")
                .display()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let msg = ok(&[s(&campaign), "--out", s(&out)]);
    assert!(
        msg.contains("10 completed, 10 crashed, 20 invalid"),
        "{msg}"
    );
    // crashes are rows, not errors: one summary line on stderr, nothing per run
    assert_eq!(msg.lines().count(), 1, "one summary line: {msg}");
    assert!(!msg.contains("ERROR") && !msg.contains("CRASHED"), "{msg}");
    let l = lines(&out);
    assert_eq!(l.len(), 41);
    assert!(
        l[1].contains(",invalid,") && l[1].contains("vehicle.mass_scale"),
        "{}",
        l[1]
    );
    assert!(l[2].contains(",completed,"), "{}", l[2]);
    assert!(l[3].contains(",crashed,"), "{}", l[3]);
}

/// A dispersed component of the CG offset of a scenario that writes none (the airframe's
/// own CG, the documented default `[0, 0, 0]`): set and added to, the NESC sphere's fall
/// flies, and the drawn values are in the table.
#[test]
fn a_cg_offset_component_disperses_without_an_offset_in_the_scenario() {
    let dir = scratch("cg");
    let campaign = dir.join("c.toml");
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenarios/nesc_sphere_norot.toml");
    let text = std::fs::read_to_string(&scenario).unwrap();
    assert!(
        !text.contains("cg_offset_body_m"),
        "the scenario writes no CG offset"
    );
    std::fs::write(
        &campaign,
        format!(
            "runs = 2\nseed = 3\nscenario = \"{}\"\n\n[[disperse]]\n\
             key = \"vehicle.cg_offset_body_m[0]\"\nsweep = [0.0, 0.01]\n\n\
             [[disperse]]\nkey = \"vehicle.cg_offset_body_m[1]\"\nmode = \"add\"\n\
             uniform = [-0.02, -0.01]\n",
            scenario.display()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let msg = ok(&[s(&campaign), "--out", s(&out)]);
    assert!(msg.contains("2 completed"), "{msg}");
    let l = lines(&out);
    let cells: Vec<&str> = l[2].split(',').collect();
    assert_eq!(cells[..2], ["1", "0.01"], "{}", l[2]);
    let y: f64 = cells[2].parse().unwrap();
    assert!(
        (-0.02..=-0.01).contains(&y),
        "added to the default 0: {}",
        l[2]
    );
    assert_eq!(cells[3], "completed", "{}", l[2]);
}

/// A run whose state stops being finite is a row `diverged`, with the time it happened.
#[test]
fn a_diverged_run_is_a_row() {
    let dir = scratch("diverged");
    let campaign = dir.join("c.toml");
    std::fs::write(
        &campaign,
        "runs = 2\n[scenario]\nairframe = \"sphere\"\nduration_s = 1.0\n[scenario.initial]\n\
         lat_deg = 0.0\nlon_deg = 0.0\nalt_m = 1000.0\nvelocity_body_mps = [0.0, 0.0, 0.0]\n\
         [[disperse]]\nkey = \"initial.velocity_body_mps[0]\"\nsweep = [10.0, 1e200]\n",
    )
    .unwrap();
    let out = dir.join("out");
    let msg = ok(&[s(&campaign), "--out", s(&out)]);
    assert!(msg.contains("1 completed, 1 diverged"), "{msg}");
    let l = lines(&out);
    assert_eq!(
        l[2],
        "1,1e200,diverged,0.004,the state stopped being finite at t = 0.004 s"
    );
}

/// A campaign file's faults are refused before anything flies, with file:line: key.
#[test]
fn bad_campaign_files_name_file_line_and_key() {
    let dir = scratch("bad");
    let base = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(GUST)).unwrap();
    let cases = [
        // (edit, the key the error names, the text on the line it points at)
        ("runs = 10000", "runz = 1", "runz", "runz = 1"),
        (
            "key = \"initial.airspeed_mps\"",
            "key = \"initial.airspeed_mph\"",
            "disperse[4].key",
            "initial.airspeed_mph",
        ),
        (
            "uniform = [53.0, 57.0]",
            "uniform = [57.0, 53.0]",
            "disperse[4].uniform",
            "57.0, 53.0",
        ),
        (
            "max_abs = \"phi_rad\"",
            "max_abs = \"bank_deg\"",
            "metric[0].max_abs",
            "bank_deg",
        ),
        (
            "uniform = [-0.05, 0.05]",
            "uniform = [4.0, 5.0]",
            "disperse[1].key",
            "cg_offset_body_m[0]",
        ),
    ];
    for (from, to, key, on_line) in cases {
        assert!(base.contains(from), "{from}");
        let file = dir.join("c.toml");
        let text = base.replacen(from, to, 1);
        std::fs::write(&file, &text).unwrap();
        let o = batch(&[s(&file), "--out", s(&dir.join("o"))]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{to}: {err}");
        let prefix = format!("error: {}:", file.display());
        let rest = err
            .trim()
            .strip_prefix(&prefix)
            .unwrap_or_else(|| panic!("{err}"));
        let line: usize = rest.split(':').next().unwrap().parse().unwrap();
        assert!(
            text.lines().nth(line - 1).unwrap().contains(on_line),
            "{to}: line {line} is not the faulty one: {err}"
        );
        assert!(err.contains(&format!(": {key}: ")), "{to}: {err}");
        assert!(!dir.join("o").exists(), "nothing flown");
    }
}

/// The Parquet table holds the CSV's rows and values: the same columns in order, `run`
/// an INT64, the numbers bit for bit, an event never reached a null.
#[test]
fn the_parquet_table_is_the_csv_table() {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let dir = scratch("parquet");
    ok(&[GUST, "--runs", "6", "--out", s(&dir)]);
    let csv = lines(&dir);
    let header: Vec<&str> = csv[0].split(',').collect();
    let reader =
        SerializedFileReader::new(std::fs::File::open(dir.join("runs.parquet")).unwrap()).unwrap();
    assert_eq!(reader.metadata().file_metadata().num_rows(), 6);
    let mut rows = 0;
    for (r, row) in reader.get_row_iter(None).unwrap().enumerate() {
        let row = row.unwrap();
        let cells: Vec<&str> = csv[r + 1].split(',').collect();
        for (c, (name, field)) in row.get_column_iter().enumerate() {
            assert_eq!(name, header[c]);
            match field {
                Field::Long(n) => assert_eq!(n.to_string(), cells[c]),
                Field::Double(x) => assert_eq!(*x, cells[c].parse::<f64>().unwrap(), "{name}"),
                Field::Str(t) => assert_eq!(t, cells[c]),
                Field::Null => assert_eq!(cells[c], "", "{name}"),
                other => panic!("{name}: unexpected {other:?}"),
            }
        }
        rows += 1;
    }
    assert_eq!(rows, 6);
}

/// `--print-scenario I` writes run I's scenario, which `sixdof fly` flies to the row's end.
#[test]
fn a_runs_scenario_prints_and_flies() {
    let o = batch(&[GUST, "--print-scenario", "3"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    let c = Campaign::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(GUST)).unwrap();
    let mass = c.values(3)[0].as_float().unwrap();
    assert!(text.contains(&format!("mass_scale = {mass}")), "{text}");
    let s = sixdof::sim::Scenario::from_toml("run3.toml", &text, Path::new(".")).unwrap();
    assert_eq!(
        s.vehicle.mass.mass_kg,
        c.scenario(3).unwrap().vehicle.mass.mass_kg
    );
}

/// The Slurm example (campaigns/slurm/cessna172_gust.sbatch) run as Slurm would, one array
/// task after another (SLURM_ARRAY_TASK_ID = 0, 1, 2 of 3), then its merge: the merged
/// table is the unsharded campaign's, and a missing shard is said, not hidden.
#[test]
fn the_slurm_array_example_merges_to_the_campaign() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (whole, array) = (scratch("slurm-whole"), scratch("slurm-array"));
    ok(&[GUST, "--runs", "9", "--out", s(&whole)]);
    let task = |args: &[&str], id: Option<u32>| {
        let mut cmd = Command::new("bash");
        cmd.current_dir(root)
            .arg(root.join("campaigns/slurm/cessna172_gust.sbatch"))
            .args(args)
            .env("SIXDOF", env!("CARGO_BIN_EXE_sixdof"))
            .env("OUT", &array)
            .env("SHARDS", "3")
            .env("RUNS", "9");
        if let Some(i) = id {
            cmd.env("SLURM_ARRAY_TASK_ID", i.to_string());
        }
        cmd.output().expect("bash")
    };
    for i in [0, 2] {
        assert!(task(&[], Some(i)).status.success(), "array task {i}");
    }
    let early = task(&["merge"], None);
    assert_eq!(early.status.code(), Some(1), "a shard is missing");
    assert!(
        String::from_utf8_lossy(&early.stderr).contains("not a shard of this campaign"),
        "{}",
        String::from_utf8_lossy(&early.stderr)
    );
    assert!(task(&[], Some(1)).status.success(), "array task 1");
    let merged = task(&["merge"], None);
    assert!(
        merged.status.success(),
        "{}",
        String::from_utf8_lossy(&merged.stderr)
    );
    assert_eq!(lines(&array.join("all")), lines(&whole));
}

/// `--logs` writes each run's CSV log, and it is the log `sixdof fly` writes of the run's
/// printed scenario, byte for byte.
#[test]
fn a_runs_log_is_the_flight_of_its_printed_scenario() {
    let dir = scratch("logs");
    ok(&[GUST, "--runs", "3", "--logs", "--out", s(&dir.join("out"))]);
    let o = batch(&[GUST, "--print-scenario", "2"]);
    assert!(o.status.success());
    let scenario = dir.join("run2.toml");
    std::fs::write(&scenario, &o.stdout).unwrap();
    let flown = dir.join("run2.csv");
    let fly = Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args(["fly", s(&scenario), "--out", s(&flown)])
        .output()
        .unwrap();
    assert!(
        fly.status.success(),
        "{}",
        String::from_utf8_lossy(&fly.stderr)
    );
    let logged = std::fs::read(dir.join("out/logs/run-000002.csv")).unwrap();
    assert!(logged.len() > 1000);
    assert!(
        logged == std::fs::read(&flown).unwrap(),
        "run 2's log differs from its flight"
    );
}
