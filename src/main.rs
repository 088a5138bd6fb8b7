//! `sixdof`: the command-line front end.
//!
//! May use: the library's [`sixdof::airframe`], [`sixdof::config`], [`sixdof::earth`],
//! [`sixdof::sim`], [`sixdof::batch`], [`sixdof::import`], [`sixdof::link`] and
//! [`sixdof::view`].
//!
//! Exit codes: 0 success, 1 I/O or runtime failure (a file that cannot be read or written, a
//! socket, a trim that did not converge), 2 bad input (a configuration file or an argument),
//! 3 the simulation diverged, 4 the vehicle crashed, 130 `fly` or `batch` stopped by SIGINT
//! (Ctrl-C) and 143 by SIGTERM (128 + the signal, as shells report it; the log ends on a
//! whole row, flushed, and stderr says `interrupted at t = ... s`; a campaign's finished
//! runs stay journalled for `--resume`). A closed standard output (`| head`) ends a command
//! quietly with 0.

use clap::{Parser, Subcommand};
use sixdof::config::ConfigError;
use sixdof::sim::{self, Scenario};
use std::io::{BufWriter, IsTerminal};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "sixdof",
    version,
    about = "A software-in-the-loop 6-DOF flight plant"
)]
#[command(args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Bare `sixdof [OPTIONS]` is `sixdof run [OPTIONS]`.
    #[command(flatten)]
    run: RunArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Fly a scenario headless, as fast as possible, and write a CSV log.
    Fly {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output CSV file ("-" for standard output).
        #[arg(long, default_value = "-")]
        out: String,
        #[command(flatten)]
        view: sixdof::view::ViewArgs,
    },
    /// Turn a CSV log (`fly --out`, `run --log`) into a Rerun recording: show it in a
    /// viewer (spawned, or --view ADDR) or write it with --rrd.
    View {
        /// The CSV log.
        log: PathBuf,
        /// Record to this Rerun file instead of showing it (both with --view).
        #[arg(long, value_name = "FILE")]
        rrd: Option<PathBuf>,
        /// Show it in the viewer at ADDR (HOST:PORT); default: spawn one, unless --rrd.
        #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "")]
        view: Option<String>,
        /// Draw this airframe (default: the built-in one whose effector columns the log has).
        #[arg(long)]
        airframe: Option<String>,
    },
    /// Fly a campaign: many headless runs of a scenario with dispersed values, on all
    /// cores; one row per run in OUT/runs.csv and OUT/runs.parquet (docs/campaigns.md).
    Batch {
        /// Campaign file (TOML).
        campaign: PathBuf,
        /// Directory of the run table (and the per-run logs).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Fly only the first N runs of the campaign.
        #[arg(long, value_name = "N")]
        runs: Option<u64>,
        /// Fly only shard I of N: the runs whose index mod N is I (0-based).
        #[arg(long, value_name = "I/N", value_parser = parse_shard)]
        shard: Option<(u64, u64)>,
        /// Fly only these runs (repeatable): a re-flight of chosen runs.
        #[arg(long, value_name = "RUN")]
        only: Vec<u64>,
        /// Worker threads (default: every core).
        #[arg(long, value_name = "J")]
        jobs: Option<usize>,
        /// Go on with an interrupted campaign in OUT without redoing finished runs.
        #[arg(long)]
        resume: bool,
        /// Also write each run's CSV log, OUT/logs/run-NNNNNN.csv.
        #[arg(long)]
        logs: bool,
        /// Print run RUN's scenario (what `sixdof fly` flies as the campaign does) and exit.
        #[arg(long, value_name = "RUN")]
        print_scenario: Option<u64>,
        /// Merge the tables of these shard directories into OUT instead of flying.
        #[arg(long, value_name = "DIR", num_args = 1..)]
        merge: Vec<PathBuf>,
    },
    /// Validate an airframe file (or built-in name) and print its derived figures.
    Check {
        /// Airframe file or built-in airframe name.
        airframe: String,
    },
    /// Solve for steady flight (hover for a multirotor) and print controls and attitude.
    Trim {
        #[command(flatten)]
        condition: Condition,
        /// Print the trim as JSON instead of text.
        #[arg(long)]
        json: bool,
        /// Also write a scenario file that starts trimmed and holds the trimmed commands.
        #[arg(long)]
        write_scenario: Option<PathBuf>,
    },
    /// Trim, then linearise the full nonlinear model there: A, B and the modes (JSON on
    /// standard output unless --json or --csv says where).
    Linearize {
        #[command(flatten)]
        condition: Condition,
        /// Write the JSON document to this file ("-" for standard output).
        #[arg(long)]
        json: Option<String>,
        /// Write A.csv and B.csv into this directory (created if missing).
        #[arg(long)]
        csv: Option<PathBuf>,
    },
    /// Import a published model as an airframe file: `sixdof import daveml FILE.dml ...
    /// --out airframes/NAME.toml` (its check cases run first).
    Import {
        #[command(subcommand)]
        format: ImportFormat,
    },
    /// Be the plant a PX4 or ArduPilot SITL connects to (the default command).
    Run(RunArgs),
}

#[derive(Subcommand)]
enum ImportFormat {
    /// AIAA S-119 (DAVE-ML 2.0): the aerodynamic and mass-properties models of one vehicle.
    Daveml {
        /// The model files (.dml).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// The airframe file to write.
        #[arg(long)]
        out: PathBuf,
        /// The airframe's name (default: the output file's stem).
        #[arg(long)]
        name: Option<String>,
        /// An input of a static model (the mass properties' CG position), NAME=VALUE.
        #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_param,
              allow_negative_numbers = true)]
        set: Vec<(String, f64)>,
        /// Where the files come from and their licence (the airframe's `source`; default:
        /// the files' names, titles and versions).
        #[arg(long)]
        source: Option<String>,
    },
}

/// The flight condition of `trim` and `linearize`.
#[derive(clap::Args)]
struct Condition {
    /// Airframe file or built-in airframe name.
    airframe: String,
    /// True airspeed, m/s (default: the airframe's cruise speed, else hover).
    #[arg(long, allow_negative_numbers = true)]
    airspeed: Option<f64>,
    /// Altitude above the WGS-84 ellipsoid, m (default: 100 m above PX4's home, 588 m).
    #[arg(long, default_value_t = 588.0, allow_negative_numbers = true)]
    altitude: f64,
    /// Flight-path angle, deg (climb positive).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    climb_deg: f64,
    /// Turn rate, deg/s (right positive).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    turn_rate: f64,
    /// Gravity of the flat Earth: `normal` (WGS-84 normal gravity at PX4's home latitude
    /// and the altitude, as an accelerometer there reads it) or `constant` (g0 =
    /// 9.80665 m/s^2 everywhere, as Stengel's FLIGHT has it).
    #[arg(long, value_enum, default_value_t = Gravity::Normal)]
    gravity: Gravity,
    /// A simulation parameter in force for the trim, as a world file's `[params]` sets it
    /// (repeatable): `--param SIM_ENGINE_FAIL=1` trims with propulsor 0 failed.
    #[arg(long = "param", value_name = "NAME=VALUE", value_parser = parse_param,
          allow_negative_numbers = true)]
    params: Vec<(String, f64)>,
}

/// `--gravity` of trim and linearize.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Gravity {
    Normal,
    Constant,
}

/// `NAME=VALUE` with a finite value (the name is checked against the registry later).
fn parse_param(s: &str) -> Result<(String, f64), String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: a parameter is NAME=VALUE (e.g. SIM_ENGINE_FAIL=1)"))?;
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: the value is not a number"))?;
    if !v.is_finite() {
        return Err(format!("`{s}`: the value must be finite"));
    }
    Ok((name.trim().to_string(), v))
}

/// `sixdof run`: the options of `sixdof::link::RunConfig`.
#[derive(clap::Args)]
struct RunArgs {
    /// Built-in airframe name or path to an airframe file.
    #[arg(long, default_value = sixdof::link::DEFAULT_AIRFRAME)]
    airframe: String,
    /// Autopilot instance: PX4's `px4 -i N` (TCP port 4560+N, UDP port 14560+N) or
    /// ArduPilot's `-I N` (UDP port 9002+10N).
    #[arg(long, default_value_t = 0)]
    instance: u16,
    /// px4-tcp (the plant listens, PX4 connects), px4-udp (PX4 binds 14560+N),
    /// ardupilot-json (the plant binds UDP 9002+10N for ArduPilot's `--model JSON`) or
    /// px4-serial (HITL: PX4 on a flight controller at --serial, in real time).
    #[arg(long, default_value = "px4-tcp")]
    link: sixdof::link::LinkKind,
    /// A multiple of real time, or `max` (as fast as PX4 answers); ArduPilot paces itself.
    #[arg(long, default_value = "1")]
    speed: sixdof::link::Speed,
    /// Home (start on the ground): LAT,LON,ALT_M (deg, deg, m above the WGS-84 ellipsoid).
    #[arg(long, value_parser = sixdof::link::parse_home, allow_negative_numbers = true)]
    home: Option<(f64, f64, f64)>,
    /// A world file: its [environment] (wind, ...), [params] and, when it has one, its
    /// [initial] (in the air with on_ground = false) instead of --home, as in a scenario
    /// file (a scenario file itself works: its other keys are ignored, said once).
    #[arg(long)]
    world: Option<PathBuf>,
    /// Seed of the sensor noise and turbulence (default: the world file's, or 0).
    #[arg(long)]
    seed: Option<u64>,
    /// Ground-station telemetry, MAVLink over UDP: udp:HOST:PORT or HOST:PORT (e.g.
    /// udp:127.0.0.1:14550).
    #[arg(long, value_parser = sixdof::link::parse_gcs)]
    gcs: Option<std::net::SocketAddr>,
    /// MAVLink 2 signing on the --gcs link: a key file (64 hex digits, or a passphrase as
    /// MAVProxy's `signing setup` takes), readable by its owner only.
    #[arg(long, value_name = "FILE")]
    gcs_key: Option<PathBuf>,
    /// Accept a keyless --gcs link off the loopback address 127.0.0.1 / ::1.
    #[arg(long)]
    gcs_insecure: bool,
    /// Write a CSV log (50 rows per simulated second; a new file per PX4 session).
    #[arg(long)]
    log: Option<PathBuf>,
    /// Address to bind (loopback unless told otherwise).
    #[arg(long, default_value = "127.0.0.1")]
    bind: std::net::IpAddr,
    /// px4-serial: the flight controller's serial device (e.g. /dev/ttyACM0).
    #[arg(long)]
    serial: Option<PathBuf>,
    /// px4-serial: the device's baud rate (PX4's SER_TELn_BAUD rates; USB ignores it).
    #[arg(long, default_value_t = sixdof::link::serial::DEFAULT_BAUD,
          value_parser = sixdof::link::serial::parse_baud)]
    baud: u32,
    /// Step anyway after this many ms of wall time without HIL_ACTUATOR_CONTROLS.
    #[arg(long, default_value_t = 100)]
    lockstep_timeout_ms: u64,
    /// No status line on stderr.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    view: sixdof::view::ViewArgs,
}

impl RunArgs {
    fn config(&self) -> sixdof::link::RunConfig {
        sixdof::link::RunConfig {
            airframe: self.airframe.clone(),
            instance: self.instance,
            link: self.link,
            speed: self.speed,
            home: self.home,
            world: self.world.clone(),
            seed: self.seed,
            gcs: self.gcs,
            gcs_key: self.gcs_key.clone(),
            gcs_insecure: self.gcs_insecure,
            log: self.log.clone(),
            bind: self.bind,
            lockstep_timeout: std::time::Duration::from_millis(self.lockstep_timeout_ms),
            serial: self.serial.clone(),
            baud: self.baud,
            status_line: !self.quiet,
            ..sixdof::link::RunConfig::default()
        }
    }
}

/// Colour on stderr only for a terminal, and never with `NO_COLOR` set (no-color.org).
fn colour() -> bool {
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
}

/// Write `text` to standard output. A closed pipe (the reader went away, `| head`) is not an
/// error: the command ends quietly with 0. Any other failure is an I/O error (1).
fn emit(text: &str) -> Result<(), ExitCode> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(ExitCode::SUCCESS),
        Err(e) => {
            eprintln!("error: writing to standard output failed: {e}");
            Err(ExitCode::from(1))
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // a campaign's runs would log each run's parameters: warnings only, unless RUST_LOG
    let default_level = if matches!(cli.command, Some(Command::Batch { .. })) {
        "warn"
    } else {
        "info"
    };
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(colour())
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| default_level.into()),
        )
        .init();
    if matches!(
        cli.command,
        Some(Command::Fly { .. } | Command::Batch { .. })
    ) {
        sim::interrupt::install();
    }
    match cli.command {
        Some(Command::Fly {
            scenario,
            out,
            view,
        }) => match front_end(&view, true) {
            Ok(observer) => fly(&scenario, &out, observer),
            Err(code) => code,
        },
        Some(Command::View {
            log,
            rrd,
            view,
            airframe,
        }) => view_log(&log, rrd, view, airframe.as_deref()),
        Some(Command::Batch {
            campaign,
            out,
            runs,
            shard,
            only,
            jobs,
            resume,
            logs,
            print_scenario,
            merge,
        }) => match print_scenario {
            Some(i) => print_run_scenario(&campaign, i),
            None if !merge.is_empty() => merge_shards(&campaign, &merge, out, runs),
            None => batch(
                &campaign,
                out.map(|out| sixdof::batch::BatchOptions {
                    out,
                    runs,
                    shard,
                    only,
                    jobs,
                    resume,
                    logs,
                    progress: true,
                }),
            ),
        },
        Some(Command::Check { airframe }) => check(&airframe),
        Some(Command::Trim {
            condition,
            json,
            write_scenario,
        }) => trim(&condition, json, write_scenario.as_deref()),
        Some(Command::Import {
            format:
                ImportFormat::Daveml {
                    files,
                    out,
                    name,
                    set,
                    source,
                },
        }) => {
            let name = name.unwrap_or_else(|| {
                out.file_stem()
                    .map_or("imported".into(), |s| s.to_string_lossy().into_owned())
            });
            match sixdof::import::import_daveml(&files, &out, &name, &set, source.as_deref()) {
                Ok(report) => match emit(&report) {
                    Ok(()) => ExitCode::SUCCESS,
                    Err(code) => code,
                },
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(if e.line == 0 { 1 } else { 2 })
                }
            }
        }
        Some(Command::Linearize {
            condition,
            json,
            csv,
        }) => linearize(&condition, json.as_deref(), csv.as_deref()),
        Some(Command::Run(args)) => run(args),
        None => run(cli.run),
    }
}

/// The viewer and recording `--view`, `--rrd` ask for (None: neither), `wait`ing for the
/// view (a headless flight) or not (a plant); an error is printed and its exit code
/// returned (2 bad options, 1 no viewer to start).
fn front_end(args: &sixdof::view::ViewArgs, wait: bool) -> Result<Option<sim::Observer>, ExitCode> {
    let cfg = args.config().map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })?;
    let cfg = cfg.map(|c| sixdof::view::ViewConfig { wait, ..c });
    match cfg.map(|c| sixdof::view::observer(&c)).transpose() {
        Ok(o) => Ok(o),
        Err(e) => {
            eprintln!("error: {e}");
            Err(ExitCode::from(1))
        }
    }
}

/// `sixdof view LOG.csv`.
fn view_log(
    log: &std::path::Path,
    rrd: Option<PathBuf>,
    view: Option<String>,
    airframe: Option<&str>,
) -> ExitCode {
    let spawn = view.is_none() && rrd.is_none();
    let args = sixdof::view::ViewArgs {
        view: if spawn { Some(String::new()) } else { view },
        rrd,
        view_rate: sixdof::view::DEFAULT_RATE_HZ,
    };
    let cfg = match args.config() {
        Ok(Some(c)) => sixdof::view::ViewConfig { wait: true, ..c },
        Ok(None) => return ExitCode::from(2),
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    match sixdof::view::convert_csv(log, airframe, &cfg) {
        Ok(c) => {
            for m in &c.missing {
                eprintln!("view: {}: {m}", log.display());
            }
            eprintln!(
                "view: {} rows of {} recorded, drawn as {}",
                c.rows,
                log.display(),
                c.airframe.as_deref().unwrap_or("a plain box")
            );
            ExitCode::SUCCESS
        }
        Err(e) => config_error(&e),
    }
}

fn run(args: RunArgs) -> ExitCode {
    let observer = match front_end(&args.view, false) {
        Ok(o) => o,
        Err(code) => return code,
    };
    match sixdof::link::run_observed(args.config(), observer) {
        Ok(stats) => {
            tracing::info!(
                sessions = stats.sessions,
                steps = stats.total_steps,
                lockstep_timeouts = stats.px4().counters.lockstep_timeouts,
                "plant stopped"
            );
            ExitCode::SUCCESS
        }
        Err(sixdof::link::RunError::Config(e)) => config_error(&e),
        Err(sixdof::link::RunError::Io(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// A configuration error: exit 2, or 1 when the file could not be read (an I/O failure).
fn config_error(e: &ConfigError) -> ExitCode {
    eprintln!("error: {e}");
    if e.is_unreadable() {
        ExitCode::from(1)
    } else {
        ExitCode::from(2)
    }
}

fn fly(path: &std::path::Path, out: &str, observer: Option<sim::Observer>) -> ExitCode {
    let scenario = match Scenario::load(path) {
        Ok(s) => s,
        Err(e) => return config_error(&e),
    };
    if let Some(w) = scenario.step_count_warning() {
        eprintln!("warning: {w}");
    }
    let progress = std::io::stderr().is_terminal();
    let result = if out == "-" {
        let stdout = BufWriter::new(std::io::stdout().lock());
        sim::fly_observed(&scenario, stdout, progress, observer)
    } else {
        match std::fs::File::create(out) {
            Ok(f) => sim::fly_observed(&scenario, BufWriter::new(f), progress, observer),
            Err(e) => {
                eprintln!("error: cannot create {out}: {e}");
                return ExitCode::from(1);
            }
        }
    };
    let dt = scenario.config.dt_s;
    match result {
        Ok(summary) => {
            if let (Some(t), Some(signal)) = (summary.interrupted_at_s, sim::interrupt::signal()) {
                eprintln!(
                    "interrupted at t = {} s ({}): {} whole rows written{}",
                    sim::output::time_text(t, dt),
                    sim::interrupt::name(signal),
                    summary.rows,
                    if out == "-" {
                        String::new()
                    } else {
                        format!(" to {out}")
                    }
                );
                return ExitCode::from(sim::interrupt::exit_code(signal));
            }
            if let Some(c) = &summary.crashed {
                eprintln!(
                    "error: the vehicle CRASHED at t = {} s: {}; the log stops there",
                    sim::output::time_text(c.t_s, dt),
                    c.message
                );
                return ExitCode::from(4);
            }
            if let Some(t) = summary.diverged_at_s {
                eprintln!(
                    "error: the simulation DIVERGED at t = {} s (state no longer finite); the log stops there",
                    sim::output::time_text(t, dt)
                );
                return ExitCode::from(3);
            }
            tracing::info!(
                steps = summary.steps,
                sim_time_s = summary.sim_time_s,
                wall_time_s = summary.wall_time_s,
                rows = summary.rows,
                "flown {}: {:.0} x real time",
                path.display(),
                summary.sim_time_s / summary.wall_time_s.max(1e-9)
            );
            ExitCode::SUCCESS
        }
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: writing the log failed: {e}");
            ExitCode::from(1)
        }
    }
}

/// `I/N` with I < N.
fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("`{s}`: a shard is I/N (e.g. 0/4)"))?;
    let (i, n): (u64, u64) = (
        i.trim()
            .parse()
            .map_err(|_| format!("`{s}`: I is not a whole number"))?,
        n.trim()
            .parse()
            .map_err(|_| format!("`{s}`: N is not a whole number"))?,
    );
    if n == 0 || i >= n {
        return Err(format!("`{s}`: needs 0 <= I < N"));
    }
    Ok((i, n))
}

fn load_campaign(path: &std::path::Path) -> Result<sixdof::batch::Campaign, ExitCode> {
    sixdof::batch::Campaign::load(path).map_err(|e| config_error(&e))
}

fn print_run_scenario(path: &std::path::Path, i: u64) -> ExitCode {
    let c = match load_campaign(path) {
        Ok(c) => c,
        Err(code) => return code,
    };
    if i >= c.runs {
        eprintln!(
            "error: --print-scenario {i}: the campaign has runs 0..{}",
            c.runs - 1
        );
        return ExitCode::from(2);
    }
    match c.scenario_text(i) {
        Ok(text) => match emit(&text) {
            Ok(()) => ExitCode::SUCCESS,
            Err(code) => code,
        },
        Err(e) => {
            eprintln!("error: run {i}: {e}");
            ExitCode::from(2)
        }
    }
}

fn merge_shards(
    path: &std::path::Path,
    shards: &[PathBuf],
    out: Option<PathBuf>,
    runs: Option<u64>,
) -> ExitCode {
    let Some(out) = out else {
        eprintln!("error: --merge needs --out DIR (where the merged table goes)");
        return ExitCode::from(2);
    };
    let c = match load_campaign(path) {
        Ok(c) => c,
        Err(code) => return code,
    };
    match sixdof::batch::merge(&c, shards, &out, runs) {
        Ok(missing) if missing.is_empty() => {
            eprintln!(
                "merged {} shards into {}/runs.csv and runs.parquet",
                shards.len(),
                out.display()
            );
            ExitCode::SUCCESS
        }
        Ok(missing) => {
            let first: Vec<String> = missing.iter().take(10).map(u64::to_string).collect();
            eprintln!(
                "error: merged {} shards into {}, but {} runs are in none of them (first: {})",
                shards.len(),
                out.display(),
                missing.len(),
                first.join(", ")
            );
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// `options` is None without `--out`.
fn batch(path: &std::path::Path, options: Option<sixdof::batch::BatchOptions>) -> ExitCode {
    let Some(options) = options else {
        eprintln!("error: sixdof batch needs --out DIR (where the run table goes)");
        return ExitCode::from(2);
    };
    let c = match load_campaign(path) {
        Ok(c) => c,
        Err(code) => return code,
    };
    if let Some(w) = c.scenario(0).ok().and_then(|s| s.step_count_warning()) {
        eprintln!("warning: each run: {w}");
    }
    match sixdof::batch::run(&c, &options) {
        Ok(s) if s.interrupted => {
            let signal = sim::interrupt::signal().unwrap_or(sim::interrupt::SIGINT);
            eprintln!(
                "interrupted at t = {:.2} s of wall time ({}): {} runs finished, journalled as \
                 whole rows in {}/runs.partial.csv; the same command with --resume flies the rest",
                s.wall_s,
                sim::interrupt::name(signal),
                s.rows,
                options.out.display()
            );
            ExitCode::from(sim::interrupt::exit_code(signal))
        }
        Ok(s) => {
            let outcomes: Vec<String> =
                s.outcomes.iter().map(|(k, n)| format!("{n} {k}")).collect();
            eprintln!(
                "flew {} runs in {:.2} s ({:.1} runs/s, {:.0} x real time, {} threads){}; \
                 {} rows in {}/runs.csv and runs.parquet: {}",
                s.flown,
                s.wall_s,
                s.flown as f64 / s.wall_s.max(1e-9),
                s.sim_s / s.wall_s.max(1e-9),
                s.threads,
                if s.resumed > 0 {
                    format!(", {} found finished", s.resumed)
                } else {
                    String::new()
                },
                s.rows,
                options.out.display(),
                outcomes.join(", ")
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            // an --out that holds another campaign's runs is bad input, not an I/O failure
            if matches!(
                e.kind(),
                std::io::ErrorKind::AlreadyExists | std::io::ErrorKind::InvalidInput
            ) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

fn check(airframe: &str) -> ExitCode {
    let vehicle = match sixdof::airframe::resolve(airframe, std::path::Path::new(".")) {
        Ok(v) => v,
        Err(sixdof::airframe::AirframeError::Config(e)) => return config_error(&e),
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let text = vehicle.report() + &sim::hover::figures(airframe, &vehicle);
    match emit(&text) {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}

/// The world, the request as honoured and the trim of a condition; on a bad condition the
/// error is printed and the exit code returned.
fn solve_trim(
    c: &Condition,
) -> Result<(sim::World, sim::trim::TrimRequest, sim::trim::Trim), ExitCode> {
    use sixdof::sim::trim;
    let (airspeed, altitude) = (c.airspeed, c.altitude);
    let bad = [airspeed.unwrap_or(0.0), altitude, c.climb_deg, c.turn_rate];
    if bad.iter().any(|v| !v.is_finite()) || airspeed.is_some_and(|v| v < 0.0) {
        eprintln!("error: trim arguments must be finite, and the airspeed >= 0");
        return Err(ExitCode::from(2));
    }
    if altitude <= trim::PX4_HOME.2 {
        eprintln!(
            "error: --altitude {altitude} m is at or below the ground: trim flies over PX4's \
             home, whose ground is {} m above the WGS-84 ellipsoid (--altitude is above the \
             ellipsoid too; default {} m)",
            trim::PX4_HOME.2,
            trim::PX4_HOME.2 + 100.0
        );
        return Err(ExitCode::from(2));
    }
    let gravity = match c.gravity {
        Gravity::Normal => sixdof::earth::FlatGravity::Normal,
        Gravity::Constant => sixdof::earth::FlatGravity::Constant,
    };
    let mut world = trim::world_with_gravity(&c.airframe, altitude, trim::PX4_HOME.2, gravity)
        .map_err(|e| config_error(&e))?;
    for (name, value) in &c.params {
        world
            .set_param_by_name(name, *value, sim::params::Source::CommandLine)
            .map_err(|e| {
                eprintln!("error: --param {name}={value}: {e}");
                ExitCode::from(2)
            })?;
    }
    let req = trim::TrimRequest {
        airspeed_mps: airspeed,
        climb_rad: c.climb_deg.to_radians(),
        turn_rate_rps: c.turn_rate.to_radians(),
        heading_rad: 0.0,
    };
    let req = trim::check_request(&world, &req).map_err(|why| {
        eprintln!("error: {why}");
        ExitCode::from(2)
    })?;
    let t = trim::trim(&world, &req);
    Ok((world, req, t))
}

fn trim(c: &Condition, json: bool, write_scenario: Option<&std::path::Path>) -> ExitCode {
    use sixdof::sim::trim;
    use std::fmt::Write;
    let (airframe, altitude) = (c.airframe.as_str(), c.altitude);
    let (world, req, t) = match solve_trim(c) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let vehicle = world.vehicle();
    // the parameters in force: the last value given for each name
    let params: std::collections::BTreeMap<&str, f64> =
        c.params.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    let mut r = sim::machine::trim_text(&world, altitude, &t, &params);
    if json {
        let doc = sim::machine::trim_json(&world, &req, altitude, &t);
        r = format!("{doc:#}\n");
    }
    if let Err(code) = emit(&r) {
        return code;
    }
    if !t.converged {
        eprintln!(
            "error: no steady flight found for {} at {altitude} m{}: {}",
            vehicle.name,
            req.airspeed_mps
                .map_or(String::new(), |v| format!(", {v} m/s")),
            sixdof::sim::trim::failure_text(vehicle, &t)
        );
        if let Some(path) = write_scenario {
            eprintln!(
                "error: {} not written (the trim did not converge)",
                path.display()
            );
        }
        return ExitCode::from(1);
    }
    if let Some(path) = write_scenario {
        let home = world.environment().earth.home();
        let mut text = trim::scenario_toml(&t, airframe, &home, altitude, 60.0);
        if !params.is_empty() {
            text.push_str("\n[params]\n");
            for (name, value) in &params {
                let _ = writeln!(text, "{name} = {value:?}");
            }
        }
        if let Err(e) = std::fs::write(path, text) {
            eprintln!("error: cannot write {}: {e}", path.display());
            return ExitCode::from(1);
        }
        if json {
            eprintln!("wrote {}", path.display());
        } else if let Err(code) = emit(&format!("  wrote {}\n", path.display())) {
            return code;
        }
    }
    ExitCode::SUCCESS
}

fn linearize(c: &Condition, json: Option<&str>, csv: Option<&std::path::Path>) -> ExitCode {
    use sixdof::sim::{linearize, machine};
    let (world, req, t) = match solve_trim(c) {
        Ok(x) => x,
        Err(code) => return code,
    };
    if !t.converged {
        eprintln!(
            "error: no steady flight found for {} at {} m: {}; nothing to linearise about",
            world.vehicle().name,
            c.altitude,
            sixdof::sim::trim::failure_text(world.vehicle(), &t)
        );
        return ExitCode::from(1);
    }
    let lin = linearize::linearize(&world, &t);
    let roots = linearize::roots(&lin.a, t.hover);
    let trim_doc = machine::trim_json(&world, &req, c.altitude, &t);
    let doc = machine::linear_json(trim_doc, &world, &lin, &roots);
    let json_text = format!("{doc:#}\n");
    if let Some(dir) = csv {
        let states: Vec<String> = linearize::STATE_NAMES
            .iter()
            .map(|s| s.to_string())
            .collect();
        let files = [
            ("A.csv", machine::matrix_csv(&lin.a, &states)),
            (
                "B.csv",
                machine::matrix_csv(&lin.b, &machine::control_names(&world, &lin)),
            ),
        ];
        if let Err(e) = std::fs::create_dir_all(dir) {
            eprintln!("error: cannot create {}: {e}", dir.display());
            return ExitCode::from(1);
        }
        for (name, text) in files {
            let path = dir.join(name);
            if let Err(e) = std::fs::write(&path, text) {
                eprintln!("error: cannot write {}: {e}", path.display());
                return ExitCode::from(1);
            }
        }
    }
    match json {
        Some(path) if path != "-" => {
            if let Err(e) = std::fs::write(path, &json_text) {
                eprintln!("error: cannot write {path}: {e}");
                return ExitCode::from(1);
            }
        }
        None if csv.is_some() => {}
        _ => {
            if let Err(code) = emit(&json_text) {
                return code;
            }
        }
    }
    ExitCode::SUCCESS
}
