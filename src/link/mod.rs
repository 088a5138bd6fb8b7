//! The autopilot and ground-station links: the plant that a real PX4 SITL or ArduPilot SITL
//! connects to.
//!
//! May use: [`crate::sim`] and the physics modules ([`crate::airframe`],
//! [`crate::channels`], [`crate::config`], [`crate::dynamics`], [`crate::frames`],
//! [`crate::output_map`], [`crate::propulsion`], [`crate::sensors`], [`crate::units`]); it
//! is the top layer.
//!
//! # `sixdof run`
//!
//! ```text
//! sixdof run [--airframe NAME|FILE] [--instance N]
//!            [--link px4-tcp|px4-udp|ardupilot-json|px4-serial] [--serial DEVICE] [--baud RATE]
//!            [--speed FACTOR|max] [--home LAT,LON,ALT_M] [--world FILE] [--seed N] [--gcs ADDR]
//!            [--gcs-key FILE | --gcs-insecure] [--log FILE.csv] [--bind IP]
//!            [--lockstep-timeout-ms MS] [--quiet] [--view [ADDR]] [--rrd FILE.rrd]
//!            [--view-rate HZ]
//! ```
//!
//! Bare `sixdof` is `sixdof run` with the defaults: the built-in `quadx` airframe, on the
//! ground at PX4's default SITL home (47.397742 N, 8.545594 E, 488 m), PX4 over TCP,
//! instance 0, real time. `sixdof [OPTIONS]` takes the same options as `sixdof run`.
//!
//! | option | default | meaning |
//! |---|---|---|
//! | `--airframe` | `quadx` | a built-in airframe (embedded in the binary, `sixdof check NAME` lists its figures) or a path to an airframe file |
//! | `--instance N` | 0 | PX4's `-i N`: TCP port 4560+N, UDP port 14560+N, GCS system id 200+N (instances from 55 on wrap round, 255 is the GCS's own id); ArduPilot's `-I N`: UDP port 9002+10N |
//! | `--link` | `px4-tcp` | `px4-tcp`: the plant listens on 4560+N and PX4 connects (PX4's default). `px4-udp`: PX4 binds 14560+N (`simulator_mavlink start -u`), the plant sends to it (log and status line: "sending to 14560+N, waiting for PX4" until PX4's first message, then connected). `ardupilot-json`: the plant binds UDP 9002+10N for ArduPilot's `--model JSON` and answers each servo packet to its source (see [`ardupilot`]). `px4-serial`: HITL, PX4 on a flight controller at `--serial`, in real time (no lockstep), the plant its gateway to `--gcs` ([`px4::Px4Serial`], docs/px4-hil.md, Hardware in the loop) |
//! | `--serial` | none | `px4-serial`: the flight controller's serial device (`/dev/ttyACM0` for its USB port, a UART adapter's `/dev/ttyUSB0` on a TELEM port), opened raw and exclusive ([`serial`]); a missing or busy device stops the run with exit 1, naming it and the OS error; one that goes away holds the world until it is back |
//! | `--baud` | 921600 | `px4-serial`: the device's rate, one of [`serial::BAUD_RATES`] (PX4's `SER_TELn_BAUD` values among them; a USB port ignores it). HIL_SENSOR goes every step (250 Hz) when it fits half the line, else every n-th step ([`px4::sensor_interval_steps`]) |
//! | `--speed` | 1 | a multiple of real time, or `max`: as fast as PX4 answers. Give PX4 the same factor (`PX4_SIM_SPEED_FACTOR`) so its failsafe timeouts scale. ArduPilot paces its own lockstep (`SIM_SPEEDUP`): ignored with `ardupilot-json` |
//! | `--home` | `47.397742,8.545594,488` | start position, deg, deg, m above the WGS-84 ellipsoid; the vehicle starts at rest on its gear (or launch cradle) there (flat Earth) |
//! | `--world` | none | a world file: the environment (wind, ...) and parameters, and where and how the vehicle starts (in the air too) when it has an `[initial]` (else at `--home`); a scenario file works too; see below |
//! | `--seed` | 0 | seed of the sensor noise and turbulence (default: the world file's `[environment] seed`, else 0) |
//! | `--gcs` | none | `udp:HOST:PORT` (or `HOST:PORT`; UDP only: `tcp:` and other schemes are refused with these forms): the plant as a MAVLink system of its own (id 200 + N), e.g. `udp:127.0.0.1:14551` for QGroundControl or MAVProxy: telemetry and the simulation parameters ([`params`], docs/params.md) on every link; with no PX4 connected, MANUAL_CONTROL and arming fly it ([`gcs`]). With `ardupilot-json` ArduPilot flies: manual control and arming are refused, and the ground station that flies the vehicle connects to ArduPilot's own ports |
//! | `--gcs-key` | none | a key file for MAVLink 2 signing on the `--gcs` link ([`signing`], docs/security.md): 64 hex digits (the 32-byte key) or a passphrase (its SHA-256, as MAVProxy's `signing setup` derives it); refused when others than its owner have any permission on it. Every message sent to the GCS is then signed, and only messages signed with the key are acted on; the rest are dropped and counted (status line), and said on stderr once per source |
//! | `--gcs-insecure` | off | accept the risk of a keyless `--gcs` link on an address that is not the loopback address 127.0.0.1 or ::1 (a LAN address, 0.0.0.0, 127.0.0.2, ... in `--bind` or `--gcs`), which is refused at start-up otherwise (exit 2) |
//! | `--log` | none | CSV log (the columns of `sixdof fly`) at 50 rows per simulated second; a new file per autopilot session (`log.csv`, `log-2.csv`, ...) |
//! | `--bind` | `127.0.0.1` | the address the plant binds (loopback unless told otherwise) |
//! | `--lockstep-timeout-ms` | 100 | step anyway after this much wall time without HIL_ACTUATOR_CONTROLS (PX4 links; ArduPilot's lockstep never steps without a frame) |
//! | `--quiet` | off | no status line |
//! | `--view [ADDR]`, `--rrd FILE`, `--view-rate HZ` | off, off, 50 | the flight shown in a Rerun viewer and recorded (a recording per autopilot session), sampled at HZ per simulated second: the viewer front end (`sixdof::view`, docs/view.md), which reaches the plant only through the world's probe ([`run_observed`], [`spawn_observed`]) |
//!
//! # World files (`--world FILE`)
//!
//! A TOML file with the tables of a scenario file that describe a world, each optional:
//! `[initial]`, `[environment]`, `[params]`, `[[param_changes]]` and `[vehicle]`, read by the
//! same parser ([`crate::sim::WorldFile`]); unknown keys are refused with file:line:column
//! and the key, as in any configuration file. Without `[initial]` the vehicle rests on its
//! gear at `--home` (PX4's home without it): a world file may hold only wind. `--home` with a
//! world file that has `[initial]` is refused (both say where to start). A scenario file is
//! taken as a world file: its own keys (`airframe`, `duration_s`, `dt_s`, `integrator`,
//! `output_rate_hz`, `armed`, `[[controls]]`) are ignored, and the run says so once at
//! start-up (`--airframe` flies, the autopilot controls, PX4's step is the default 1/250 s).
//! `[initial]` gives `lat_deg`, `lon_deg`, `alt_m` (above the WGS-84 ellipsoid) and
//! `home_alt_m` (the ground, default `alt_m`); `on_ground = true` starts at rest on the
//! gear there, `on_ground = false` (the default) starts in the air with `airspeed_mps` (or
//! `velocity_body_mps`), `alpha_deg`, `beta_deg`, `euler_deg` and `rates_dps`:
//!
//! ```toml
//! [initial]
//! lat_deg = 47.397742
//! lon_deg = 8.545594
//! alt_m = 1000.0          # 512 m above the ground at home_alt_m
//! home_alt_m = 488.0
//! on_ground = false
//! airspeed_mps = 25.0
//! alpha_deg = 3.6
//! euler_deg = [0.0, 3.6, 90.0]
//!
//! [environment]
//! seed = 1
//! [environment.wind]
//! ...                      # as in a scenario file
//! ```
//!
//! An airborne start is held until the autopilot arms (the first step whose outputs are
//! armed: PX4's HIL_ACTUATOR_CONTROLS with `MAV_MODE_FLAG_SAFETY_ARMED`, ArduPilot's first
//! active servo output): meanwhile the vehicle flies on unaccelerated at its initial body
//! velocity and rates, as JSBSim's `forces/hold-down` holds it, and the sensors report that
//! motion (GPS moving on, airspeed and baro steady, the accelerometer reading the holding
//! force, 1 g up in level flight), so the autopilot boots, aligns its estimator and arms
//! without the vehicle falling; from the armed step on the full dynamics run. Every
//! reconnect starts held again ([`crate::sim::World::hold_until_armed`]). An airframe with
//! neither gear nor a launcher (sphere, brick) cannot start on the ground: `run` says so and
//! asks for a world file with `on_ground = false`.
//!
//! Once a second a status line goes to stderr: simulated time, real-time factor, who drives
//! (freewheel, lockstep, GCS), the link's figures (PX4: lockstep timeouts, stale actuator
//! messages, MAVLink frames dropped), the GCS's dropped frames, the controls the world's
//! channel sanitiser rejected, the last parameter change. Logs use `tracing`
//! (`RUST_LOG=sixdof=debug` for more). Ctrl-C stops the plant. Exit codes: 0 stopped, 1 a
//! socket or the serial device failed (missing or busy too), 2 bad input.
//!
//! Starting PX4 against it (docs/px4-hil.md, Starting PX4 against sixdof):
//! `cd PX4-Autopilot/build/px4_sitl_default/rootfs && PX4_SYS_AUTOSTART=10016 ../bin/px4 -d`
//! (10016 = `none_iris`: a quad for an external simulator).
//!
//! Starting ArduPilot against it (`sixdof run --link ardupilot-json [--airframe plane]`;
//! docs/ardupilot-json.md, Starting ArduPilot against sixdof): `sim_vehicle.py -v
//! ArduCopter -f X --model JSON:127.0.0.1` (quadx is an X frame; or `-v ArduPlane -f
//! plane`), with ArduPilot's home the plant's
//! (`--custom-location LAT,LON,ALT,HDG` or `-O`), since the plant reports positions from its
//! own home. The airframe needs an `[ardupilot]` channel map (quadx and plane have one). The
//! status line then shows frames, repeats, restarts, bad packets and rate mismatches.
//!
//! # Layout
//!
//! Physics never touches a socket, the link never does physics; units change only at the
//! edge ([`crate::units`]).
//!
//! | module | job |
//! |---|---|
//! | [`host`] | the link host: one [`Protocol`] around the [`Plant`], the ground station, the status line and real-time factor, the statistics ([`LinkStats`]), pure |
//! | [`plant`] | the world as the protocols step it: the CSV session log and its stride, the step and session counts, the sanitiser's counts over resets, the pace ([`Speed`]) and the lockstep timeout, pure |
//! | [`protocol`] | the [`Protocol`] trait an autopilot link implements, its outgoing [`protocol::Datagrams`] |
//! | [`px4`] | PX4's `simulator_mavlink` protocol: the lockstep state machine of one connection, and its protocols over TCP and UDP, pure (fake time in tests) |
//! | [`ardupilot`] | ArduPilot's JSON interface: servo packets, channel map, lockstep, JSON reply, its protocol, pure |
//! | [`codec`] | MAVLink frames in and out: framing, CRC, decoding, counting bad input |
//! | [`gcs`] | the ground-station view and the manual (MANUAL_CONTROL) mapping, pure |
//! | [`params`] | the MAVLink parameter protocol for the simulation parameters, pure |
//! | [`signing`] | MAVLink 2 signing on the ground-station link: the key file, signatures, replay protection, the binding policy |
//! | [`registry`] | the list of protocols: `--link` names, statistics and start-up generated from it |
//! | [`transport`] | the sockets, thin: bytes in and out, blocking on the autopilot's |
//! | [`serial`] | a flight controller's serial device: raw, exclusive, non-blocking writes, reopened after a hang-up |
//!
//! A new autopilot protocol is one module implementing [`Protocol`], [`Hosted`] and
//! [`Registered`] (its `--link` name, socket, and the world it drives), and its line in the
//! list of [`registry`], which makes its [`LinkKind`], its [`AutopilotStats`] and its start-up.
//!
//! Library use: [`spawn`] starts a plant on its own thread (tests, tools), [`run`] runs one
//! in the calling thread until Ctrl-C (the CLI); both take the same path (bind, host,
//! serve).

pub mod address;
pub mod ardupilot;
pub mod codec;
pub mod gcs;
pub mod host;
pub mod params;
pub mod plant;
pub mod protocol;
pub mod px4;
pub mod registry;
pub mod serial;
pub mod signing;
pub mod transport;

pub use address::{parse_gcs, parse_home};
pub use ardupilot::{ArduPilotLink, ArduPilotStats};
pub use host::{Host, HostConfig, Hosted, LinkStats};
pub use plant::{ControlCounters, Plant, Speed};
pub use protocol::Protocol;
pub use px4::{Phase, Px4Stats};
pub use registry::{AutopilotStats, LinkKind, Registered, SocketKind};
pub use transport::Endpoints;

use crate::config::{self, ConfigError, ValidationError};
use crate::sim::scenario::{EnvironmentConfig, InitialCondition};
use crate::sim::{Observer, Param, Scenario, Source, World, WorldBuilder, WorldFile};
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// PX4's default SITL home (Zurich; `PX4_HOME_LAT/LON/ALT` defaults of the Gazebo-classic
/// and jMAVSim launch scripts): latitude deg, longitude deg, altitude m.
pub const DEFAULT_HOME: (f64, f64, f64) = (47.397742, 8.545594, 488.0);

/// The default airframe of `sixdof run`.
pub const DEFAULT_AIRFRAME: &str = "quadx";

/// Everything `sixdof run` takes.
#[derive(Clone, Debug, PartialEq)]
pub struct RunConfig {
    /// Built-in airframe name or path to an airframe file.
    pub airframe: String,
    pub instance: u16,
    pub link: LinkKind,
    pub speed: Speed,
    /// Latitude deg, longitude deg, altitude m (WGS-84 ellipsoid): the start, at rest on
    /// the gear, when no world file's `[initial]` says otherwise; None: PX4's default home
    /// ([`DEFAULT_HOME`]).
    pub home: Option<(f64, f64, f64)>,
    /// A world file (`[initial]`, `[environment]` as in a scenario file); its `[initial]`,
    /// when it has one, replaces `home`.
    pub world: Option<PathBuf>,
    /// Seed of the noise and turbulence; None: the world file's `environment.seed`, or 0.
    pub seed: Option<u64>,
    pub gcs: Option<SocketAddr>,
    /// `--gcs-key`: the file of the ground-station link's signing key ([`signing`]).
    pub gcs_key: Option<PathBuf>,
    /// `--gcs-insecure`: a keyless ground-station link off the loopback address is accepted.
    pub gcs_insecure: bool,
    pub log: Option<PathBuf>,
    pub bind: IpAddr,
    pub lockstep_timeout: Duration,
    /// `px4-serial`: the flight controller's serial device and its baud rate.
    pub serial: Option<PathBuf>,
    pub baud: u32,
    /// Print the status line once a second.
    pub status_line: bool,
    /// CSV rows per simulated second.
    pub log_rate_hz: f64,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            airframe: DEFAULT_AIRFRAME.to_string(),
            instance: 0,
            link: LinkKind::Px4Tcp,
            speed: Speed::default(),
            home: None,
            world: None,
            seed: None,
            gcs: None,
            gcs_key: None,
            gcs_insecure: false,
            log: None,
            bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
            lockstep_timeout: plant::DEFAULT_LOCKSTEP_TIMEOUT,
            serial: None,
            baud: serial::DEFAULT_BAUD,
            status_line: true,
            log_rate_hz: 50.0,
        }
    }
}

/// Why a run could not start or stopped.
#[derive(Debug)]
pub enum RunError {
    /// The airframe or the start condition is invalid.
    Config(ConfigError),
    /// A socket (or the log file) failed.
    Io(std::io::Error),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Config(e) => write!(f, "{e}"),
            RunError::Io(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for RunError {}

impl From<ConfigError> for RunError {
    fn from(e: ConfigError) -> Self {
        RunError::Config(e)
    }
}

impl From<std::io::Error> for RunError {
    fn from(e: std::io::Error) -> Self {
        RunError::Io(e)
    }
}

/// Where a run's errors point: at the world file for `[initial]` and `[environment]`, at
/// the command line for the rest (the airframe, the link's step).
fn run_error(cfg: &RunConfig, world: Option<(&str, &str)>, e: &ValidationError) -> ConfigError {
    let in_world_file = ["initial", "environment", "params", "param_changes"]
        .iter()
        .any(|k| e.key_path.starts_with(k));
    if world.is_none() && e.key_path == "initial.on_ground" && e.message.contains("no [ground]") {
        return no_gear_error(cfg);
    }
    match world {
        Some((file, text)) if in_world_file => config::locate(file, text, e),
        _ => {
            let key = match e.key_path.as_str() {
                "airframe" => "--airframe".to_string(),
                k if k.starts_with("initial") => "--home".to_string(),
                k if k.starts_with("environment") => "--seed".to_string(),
                k => k.to_string(),
            };
            let message = if e.key_path == "airframe" {
                e.message.clone()
            } else {
                format!("{} ({}: {})", e.message, cfg.airframe, e.key_path)
            };
            ConfigError {
                file: "<command line>".into(),
                line: 0,
                column: 0,
                key,
                message,
            }
        }
    }
}

/// The scenario of a run: the airframe at the start of the `--world` file (or disarmed at
/// rest on its gear at `--home`), flat Earth unless the world file says otherwise, an
/// open-ended duration, the step `dt_s` (default 1/250 s). Built as a value, so that every
/// error names the user's world file (file:line:column: key) or the command-line option.
pub fn scenario_for(cfg: &RunConfig, dt_s: Option<f64>) -> Result<Scenario, ConfigError> {
    let world_text = match &cfg.world {
        Some(p) => Some((p.display().to_string(), config::read(p)?)),
        None => None,
    };
    let world_ref = world_text.as_ref().map(|(f, t)| (f.as_str(), t.as_str()));
    let w = match world_ref {
        Some((file, text)) => WorldFile::from_toml(file, text)?,
        None => WorldFile::new(
            None,
            EnvironmentConfig::default(),
            Default::default(),
            Vec::new(),
            Default::default(),
        ),
    };
    let from_home = w.initial.is_none();
    let initial = match (w.initial, cfg.home) {
        (Some(_), Some(_)) => {
            return Err(ConfigError {
                file: "<command line>".into(),
                line: 0,
                column: 0,
                key: "--home".into(),
                message: format!(
                    "both --home and the [initial] table of {} say where to start: give one",
                    start_of(cfg)
                ),
            });
        }
        (Some(initial), None) => initial,
        (None, home) => {
            let (lat, lon, alt) = home.unwrap_or(DEFAULT_HOME);
            InitialCondition::on_ground_at(lat, lon, alt)
        }
    };
    let mut environment = w.environment;
    if let Some(seed) = cfg.seed {
        environment.seed = seed;
    }
    let file = world_ref.map_or("<command line>", |(f, _)| f);
    // a start at --home is the command line's, whatever the world file holds besides
    let locate = |e: &ValidationError| {
        let at_home = from_home && e.key_path.starts_with("initial");
        run_error(cfg, world_ref.filter(|_| !at_home), e)
    };
    WorldBuilder::new(cfg.airframe.clone(), initial)
        .environment(environment)
        .dt_s(dt_s.unwrap_or(crate::sim::DEFAULT_DT_S))
        .armed(false)
        .params(w.params)
        .param_changes(w.param_changes)
        .vehicle(w.vehicle)
        .airframe_dir(Path::new("."))
        .scenario_located(file, &locate)
}

/// `--home` (on the ground) for an airframe without gear: say what to do instead.
fn no_gear_error(cfg: &RunConfig) -> ConfigError {
    ConfigError {
        file: "<command line>".into(),
        line: 0,
        column: 0,
        key: "--airframe".into(),
        message: format!(
            "{} has no [ground] contacts to rest on at --home: start it in the air with \
             --world FILE, a TOML file whose [initial] table has lat_deg, lon_deg, alt_m, \
             on_ground = false, airspeed_mps and euler_deg (the [initial] of a scenario file)",
            cfg.airframe
        ),
    }
}

/// Where a run starts, for its first log line.
fn start_of(cfg: &RunConfig) -> String {
    match (&cfg.world, cfg.home) {
        (Some(p), None) => format!("the start of {}", p.display()),
        (Some(p), Some(home)) => format!("{home:?} in the world of {}", p.display()),
        (None, home) => format!("{:?}", home.unwrap_or(DEFAULT_HOME)),
    }
}

/// Say once, at start-up, that a `--world` file is a scenario file whose scenario-only keys
/// the run ignores (and which airframe flies).
fn note_scenario_keys(cfg: &RunConfig) {
    let Some(path) = &cfg.world else {
        return;
    };
    let Ok(text) = config::read(path) else {
        return;
    };
    let Ok(w) = WorldFile::from_toml(&path.display().to_string(), &text) else {
        return;
    };
    let ignored = w.ignored_scenario_keys();
    if ignored.is_empty() {
        return;
    }
    let airframe = match w.scenario_airframe() {
        Some(a) if a != cfg.airframe => {
            format!("; --airframe {} flies, not its airframe {a}", cfg.airframe)
        }
        _ => String::new(),
    };
    tracing::warn!(
        "{} is a scenario file: run takes its [initial], [environment], [params], \
         [[param_changes]] and [vehicle] and ignores {}{airframe}",
        path.display(),
        ignored.join(", ")
    );
}

/// The world of a run (airframe paths resolve against the current directory). An airborne
/// start is held until the autopilot arms ([`World::hold_until_armed`]).
pub fn world_for(cfg: &RunConfig) -> Result<World, ConfigError> {
    let scenario = scenario_for(cfg, None)?;
    // PX4 reads the IMU quantised: a quieter IMU repeats its samples and PX4 marks it stale.
    let sensors = &scenario.vehicle.sensors;
    if let Err(e) = sensors.check_px4_quantisation(scenario.config.dt_s) {
        return Err(run_error(cfg, None, &e));
    }
    let mut world = world_of(&scenario)?;
    // `--speed` is SIM_SPEEDUP; given on the command line it wins over the world file
    if cfg.speed != Speed::default()
        && let Err(e) = world.set_param(Param::Speedup, cfg.speed.as_param(), Source::CommandLine)
    {
        return Err(run_error(
            cfg,
            None,
            &ValidationError::new("--speed", e.to_string()),
        ));
    }
    Ok(world)
}

/// The world of a run stepping at `rate_hz` (dt = 1 / rate_hz, at most 0.1 s), as
/// ArduPilot's frame rate asks, with its sensors off (ArduPilot is sent the true state).
pub fn world_at_rate(cfg: &RunConfig, rate_hz: f64) -> Result<World, ConfigError> {
    let mut world = world_of(&scenario_for(cfg, Some(1.0 / rate_hz))?)?;
    // ArduPilot's JSON interface takes the true state; nothing reads the sensors.
    world.set_sensors_enabled(false);
    Ok(world)
}

fn world_of(scenario: &Scenario) -> Result<World, ConfigError> {
    let mut world = scenario.world();
    if !scenario.config.initial.on_ground {
        world.hold_until_armed();
    }
    Ok(world)
}

/// A plant running on its own thread.
pub struct PlantHandle {
    stop: tokio::sync::watch::Sender<bool>,
    thread: Option<std::thread::JoinHandle<Result<LinkStats, RunError>>>,
    stats: Arc<Mutex<LinkStats>>,
    /// The addresses it uses.
    pub endpoints: Endpoints,
}

impl PlantHandle {
    /// The latest statistics (refreshed every millisecond by the plant).
    pub fn stats(&self) -> LinkStats {
        match self.stats.lock() {
            Ok(s) => *s,
            Err(poisoned) => *poisoned.into_inner(),
        }
    }

    /// Stop the plant and wait for it; returns its final statistics.
    pub fn stop(mut self) -> Result<LinkStats, RunError> {
        self.shutdown()
    }

    fn shutdown(&mut self) -> Result<LinkStats, RunError> {
        let _ = self.stop.send(true);
        match self.thread.take() {
            Some(t) => t.join().unwrap_or_else(|_| {
                Err(RunError::Io(std::io::Error::other(
                    "the plant thread panicked",
                )))
            }),
            None => Ok(self.stats()),
        }
    }
}

impl Drop for PlantHandle {
    fn drop(&mut self) {
        let _ = self.shutdown();
    }
}

/// What to do with a host once its sockets are bound: run it on a thread of its own
/// ([`spawn`]) or in the calling thread ([`run`]).
pub(crate) trait Launch {
    type Output;
    fn launch<P: Hosted + Send + 'static>(
        self,
        cfg: &RunConfig,
        host: Host<P>,
        sockets: transport::BoundSockets,
    ) -> Result<Self::Output, RunError>;
}

/// The one start-up path of every link: the protocol and its world for `cfg.link`
/// ([`registry`]), the sockets, the host; then `how`.
fn start<L: Launch>(
    cfg: &RunConfig,
    how: L,
    observer: Option<Observer>,
) -> Result<L::Output, RunError> {
    registry::start(cfg, how, observer)
}

pub(crate) fn start_with<P: Hosted + Send + 'static, L: Launch>(
    cfg: &RunConfig,
    protocol: P,
    world: World,
    how: L,
    observer: Option<Observer>,
) -> Result<L::Output, RunError> {
    note_scenario_keys(cfg);
    let gcs_key = gcs_key(cfg)?;
    let serial = cfg.serial.as_deref().map(|path| (path, cfg.baud));
    let sockets = transport::bind(cfg.link, cfg.bind, cfg.instance, cfg.gcs, serial)?;
    let host_cfg = HostConfig {
        gcs_key,
        ..HostConfig::of(cfg)
    };
    let mut host = Host::new(world, protocol, &host_cfg, Duration::ZERO)?;
    if let Some(o) = observer {
        host.observe(o);
    }
    how.launch(cfg, host, sockets)
}

/// The ground-station link's key (`--gcs-key`, read now), after the binding policy
/// ([`signing::check_exposure`]): a keyless link off the loopback address needs
/// `--gcs-insecure`. Both options, or either without `--gcs`, are refused.
fn gcs_key(cfg: &RunConfig) -> Result<Option<signing::Key>, ConfigError> {
    let refuse = |key: &str, message: String| ConfigError {
        file: "<command line>".into(),
        line: 0,
        column: 0,
        key: key.into(),
        message,
    };
    let Some(remote) = cfg.gcs else {
        return match (&cfg.gcs_key, cfg.gcs_insecure) {
            (None, false) => Ok(None),
            (Some(_), _) => Err(refuse(
                "--gcs-key",
                "signs the ground-station link: give --gcs too".into(),
            )),
            (None, true) => Err(refuse(
                "--gcs-insecure",
                "is about the ground-station link: give --gcs too".into(),
            )),
        };
    };
    if cfg.gcs_key.is_some() && cfg.gcs_insecure {
        return Err(refuse(
            "--gcs-insecure",
            "and --gcs-key say opposite things (a key makes the link secure): give one".into(),
        ));
    }
    let key = cfg.gcs_key.as_deref().map(signing::Key::read).transpose()?;
    let local = transport::gcs_local_ip(cfg.bind, remote);
    signing::check_exposure(local, remote, key.is_some(), cfg.gcs_insecure)
        .map_err(|m| refuse("--gcs", m))?;
    if cfg.gcs_insecure {
        tracing::warn!(
            "--gcs-insecure: the ground-station link on {local} acts on unsigned messages from \
             whoever reaches it"
        );
    }
    if key.is_some() {
        tracing::info!("ground-station link signed (MAVLink 2 signing, --gcs-key)");
    }
    Ok(key)
}

struct OnItsThread;

impl Launch for OnItsThread {
    type Output = PlantHandle;
    fn launch<P: Hosted + Send + 'static>(
        self,
        cfg: &RunConfig,
        host: Host<P>,
        sockets: transport::BoundSockets,
    ) -> Result<PlantHandle, RunError> {
        let endpoints = sockets.endpoints;
        let stats = Arc::new(Mutex::new(host.stats()));
        let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
        let shared = stats.clone();
        let print_status = cfg.status_line;
        let thread = std::thread::Builder::new()
            .name(format!("sixdof-plant-{}", cfg.instance))
            .spawn(move || {
                Ok(transport::serve(
                    host,
                    sockets,
                    stop_rx,
                    shared,
                    print_status,
                )?)
            })?;
        Ok(PlantHandle {
            stop: stop_tx,
            thread: Some(thread),
            stats,
            endpoints,
        })
    }
}

struct UntilCtrlC;

impl Launch for UntilCtrlC {
    type Output = LinkStats;
    fn launch<P: Hosted + Send + 'static>(
        self,
        cfg: &RunConfig,
        host: Host<P>,
        sockets: transport::BoundSockets,
    ) -> Result<LinkStats, RunError> {
        tracing::info!(
            airframe = %cfg.airframe,
            instance = cfg.instance,
            speed = %cfg.speed,
            "sixdof run: {} at {}, {} on {}",
            host.world().vehicle().name,
            start_of(cfg),
            cfg.link,
            match (&cfg.serial, cfg.link.socket()) {
                (Some(device), SocketKind::Serial) => device.display().to_string(),
                _ => sockets.endpoints.px4_local.to_string(),
            }
        );
        let stats = Arc::new(Mutex::new(host.stats()));
        let print_status = cfg.status_line;
        let stop_rx = stop_on_ctrl_c()?;
        Ok(transport::serve(
            host,
            sockets,
            stop_rx,
            stats,
            print_status,
        )?)
    }
}

/// Start a plant on its own thread. The sockets are bound before this returns, so a client
/// may connect at once.
pub fn spawn(cfg: RunConfig) -> Result<PlantHandle, RunError> {
    start(&cfg, OnItsThread, None)
}

/// [`spawn`], the world shown to a front end (a viewer, a recording) as it flies
/// ([`crate::sim::probe`]).
pub fn spawn_observed(cfg: RunConfig, observer: Observer) -> Result<PlantHandle, RunError> {
    start(&cfg, OnItsThread, Some(observer))
}

/// A stop channel that turns true on Ctrl-C (a thread of its own waits for the signal on
/// a tokio runtime).
fn stop_on_ctrl_c() -> std::io::Result<tokio::sync::watch::Receiver<bool>> {
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    std::thread::Builder::new()
        .name("sixdof-ctrl-c".into())
        .spawn(move || {
            rt.block_on(async move {
                match tokio::signal::ctrl_c().await {
                    Ok(()) => {
                        tracing::info!("Ctrl-C: stopping");
                        let _ = stop_tx.send(true);
                    }
                    Err(e) => {
                        tracing::warn!(
                            "cannot listen for Ctrl-C ({e}); stop the plant with a signal"
                        );
                        // keep the sender alive: the plant runs until the process ends
                        std::future::pending::<()>().await;
                        drop(stop_tx);
                    }
                }
            })
        })?;
    Ok(stop_rx)
}

/// Run a plant in the calling thread until Ctrl-C; returns its final statistics.
pub fn run(cfg: RunConfig) -> Result<LinkStats, RunError> {
    start(&cfg, UntilCtrlC, None)
}

/// [`run`], the world shown to a front end as it flies (None: as [`run`]).
pub fn run_observed(cfg: RunConfig, observer: Option<Observer>) -> Result<LinkStats, RunError> {
    start(&cfg, UntilCtrlC, observer)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `--gcs` takes the documented forms and refuses the rest with what it takes.
    #[test]
    fn gcs_takes_udp_host_port_and_host_port_and_refuses_other_forms() {
        let addr: SocketAddr = "127.0.0.1:14551".parse().unwrap();
        assert_eq!(parse_gcs("udp:127.0.0.1:14551"), Ok(addr));
        assert_eq!(parse_gcs("127.0.0.1:14551"), Ok(addr));
        assert_eq!(
            parse_gcs("udp:[::1]:14551"),
            Ok("[::1]:14551".parse().unwrap())
        );
        assert!(parse_gcs("localhost:14551").is_ok());
        for bad in [
            "tcp:127.0.0.1:14551",
            "udpin:0.0.0.0:14550",
            "udp://127.0.0.1:14550",
            "127.0.0.1",
            "udp:127.0.0.1:0",
            "udp:127.0.0.1:99999",
            "udp::14550",
        ] {
            let e = parse_gcs(bad).unwrap_err();
            assert!(
                e.contains(super::address::GCS_FORMS) && e.contains(bad),
                "{bad}: {e}"
            );
        }
        assert!(
            parse_gcs("tcp:127.0.0.1:14551")
                .unwrap_err()
                .contains("UDP only")
        );
    }
}
