//! The PX4 link over real loopback sockets: this test plays PX4's `simulator_mavlink`
//! (the contract of docs/px4-hil.md, read from PX4's `SimulatorMavlink.cpp`) against a
//! plant started in-process with `sixdof::link::spawn`, plus one run of the `sixdof run`
//! binary.
//!
//! Every test uses its own `--instance` (40 + k), hence its own ports, so they run in
//! parallel.

mod common;

use common::KillOnDrop;
use common::px4::{FakePx4, actuators, ground_truth_request, last_ground_truth};
use mavlink::dialects::common::{
    COMMAND_LONG_DATA, HIL_SENSOR_DATA, MANUAL_CONTROL_DATA, MavCmd, MavMessage, MavResult,
};
use sixdof::link::codec::{self, CodecCounters, Encoder, StreamDecoder};
use sixdof::link::{self, LinkKind, PlantHandle, RunConfig, Speed};
use sixdof::propulsion::PropulsionInput;
use sixdof::sensors::{pressure_altitude_m, wmm_field_ned_gauss};
use std::collections::VecDeque;
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::time::{Duration, Instant};

const DT_US: u64 = 4000;
/// PX4's default SITL home.
const HOME: (f64, f64, f64) = (47.397742, 8.545594, 488.0);

/// The plant as these tests run it: as fast as the client answers, and a lockstep timeout of
/// 2 s of wall time instead of the default 100 ms, so that a loaded CI machine cannot fire it
/// in tests that assert it never fires (their quiet windows are 50 ms).
fn config(instance: u16) -> RunConfig {
    RunConfig {
        instance,
        speed: Speed::Max,
        status_line: false,
        lockstep_timeout: Duration::from_secs(2),
        ..RunConfig::default()
    }
}

fn start(cfg: RunConfig) -> PlantHandle {
    link::spawn(cfg).expect("the plant starts")
}

/// The quadx motor command at which the four rotors' steady thrust equals the weight at
/// home (bisection on the propulsion model the plant flies; ISA density at 488 m).
fn hover_command() -> f64 {
    let world = link::world_for(&config(0)).unwrap();
    let v = world.vehicle();
    let weight = v.mass.mass_kg * world.aux().gravity_mps2;
    let input = PropulsionInput {
        v_air_b: Default::default(),
        omega_b: Default::default(),
        density_kgpm3: world.aux().air.density_kgpm3,
        altitude_m: HOME.2,
    };
    let thrust = |u: f64| -> f64 {
        v.propulsors
            .iter()
            .map(|p| p.wrench(&p.steady_state(u, true), &input).thrust_n)
            .sum()
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if thrust(mid) < weight {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

/// Lockstep for `steps` steps, armed, answering every sensor with its time as PX4 does;
/// returns every other message received. `motors` is the collective command; the four
/// quadx motors get a PD attitude loop on top (open loop, equal motors, the quad would
/// tumble in seconds: the front and rear arms differ by 1 mm, and nothing holds it level),
/// the job PX4's attitude controller does. Attitude and rates from the ground truth
/// (HIL_STATE_QUATERNION, requested as PX4 does), not the noisy gyro: command noise through
/// the rotors' asymmetric spin-up/spin-down lags (12.5 ms / 25 ms) raises the mean thrust
/// (0.1 % for +-0.003 of jitter), which PX4's altitude loop would absorb and this test has
/// not got. quadx motor layout
/// (airframes/quadx.toml): ch0 front right CCW, ch1 rear left CCW, ch2 front left CW,
/// ch3 rear right CW. Gains: dT/du ~ 9.4 N per motor at hover, arms ~ 0.21 m, I ~ 0.03 kg
/// m^2, so 1 unit of differential command gives ~ 260 rad/s^2; Kp 0.3, Kd 0.05 give
/// omega_n ~ 9 rad/s, zeta ~ 0.7.
fn fly(px4: &mut FakePx4, steps: usize, motors: f32) -> Vec<MavMessage> {
    let mut others = Vec::new();
    let (kp, kd) = (0.3f32, 0.05f32);
    for _ in 0..steps {
        let s = px4.sensor(&mut others);
        let (phi, theta, p, q, r) = match last_ground_truth(&others) {
            Some(g) => {
                let [w, x, y, z] = g.attitude_quaternion;
                (
                    (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y)),
                    (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin(),
                    g.rollspeed,
                    g.pitchspeed,
                    g.yawspeed,
                )
            }
            None => (0.0, 0.0, 0.0, 0.0, 0.0),
        };
        let roll = -kp * phi - kd * p;
        let pitch = -kp * theta - kd * q;
        let yaw = -kd * r;
        let mix =
            |r: f32, p: f32, y: f32| (motors + r * roll + p * pitch + y * yaw).clamp(0.0, 1.0);
        let mut m = actuators(s.time_usec, motors, true);
        if let MavMessage::HIL_ACTUATOR_CONTROLS(d) = &mut m {
            d.controls[0] = mix(-1.0, 1.0, 1.0);
            d.controls[1] = mix(1.0, -1.0, 1.0);
            d.controls[2] = mix(1.0, 1.0, -1.0);
            d.controls[3] = mix(-1.0, -1.0, -1.0);
        }
        px4.send(&m);
    }
    others
}

#[test]
fn px4_receives_hil_sensor_before_sending_anything_at_250_hz_of_sim_time() {
    // Real-time freewheel: 25 sensors take 24 periods of 4 ms of wall time.
    let plant = start(RunConfig {
        speed: Speed::Factor(1.0),
        ..config(40)
    });
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    let mut others = Vec::new();
    let first = px4.sensor(&mut others);
    let t0 = Instant::now();
    assert_eq!(first.time_usec, DT_US, "time starts at dt, > 0");
    let mut last = first.time_usec;
    for _ in 0..24 {
        let s = px4.sensor(&mut others);
        assert_eq!(
            s.time_usec,
            last + DT_US,
            "sim time grows by exactly 4000 us"
        );
        last = s.time_usec;
    }
    let wall = t0.elapsed();
    // Pacing can only make it slower: 24 x 4 ms = 96 ms (less 10 % for timer granularity);
    // the upper bound only guards against a stall on a loaded machine.
    assert!(
        wall >= Duration::from_millis(86) && wall < Duration::from_millis(1500),
        "{wall:?}"
    );
    let stats = plant.stop().unwrap();
    assert_eq!(
        stats.px4().counters.lockstep_steps,
        0,
        "no actuators were sent"
    );
    assert!(stats.px4().counters.freewheel_steps >= 25);
}

#[test]
fn lockstep_answers_each_actuator_message_with_exactly_one_sensor() {
    let plant = start(config(41));
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    let mut others = Vec::new();
    // boot: a few freewheeling sensors before PX4 answers
    let mut times = Vec::new();
    for _ in 0..5 {
        times.push(px4.sensor(&mut others).time_usec);
    }
    let mut last = *times.last().unwrap();
    px4.send(&actuators(last, 0.0, false));
    // answer every sensor (those already on the way, then one per actuator)
    for _ in 0..300 {
        let s = px4.sensor(&mut others);
        times.push(s.time_usec);
        last = s.time_usec;
        px4.send(&actuators(last, 0.0, false));
    }
    // exactly one: the answer to the last actuator message, then nothing (the timeout is
    // 2 s, the quiet window 50 ms)
    let s = px4.sensor(&mut others);
    assert_eq!(s.time_usec, last + DT_US);
    assert!(
        !matches!(
            px4.recv(Duration::from_millis(50)),
            Some(MavMessage::HIL_SENSOR(_))
        ),
        "a second sensor without an actuator message"
    );
    assert!(
        times.windows(2).all(|w| w[1] == w[0] + DT_US),
        "strictly increasing by dt across freewheel and lockstep"
    );
    let stats = plant.stop().unwrap();
    assert_eq!(stats.px4().counters.lockstep_timeouts, 0);
    assert_eq!(stats.px4().counters.actuators, 301);
    // every actuator message steps once, except those answering sensors that were already
    // in flight when the lockstep began
    assert_eq!(
        stats.px4().counters.lockstep_steps + stats.px4().counters.stale_actuators,
        stats.px4().counters.actuators
    );
    assert!(
        stats.px4().counters.stale_actuators <= 5,
        "{:?}",
        stats.px4().counters
    );
    assert_eq!(stats.px4().codec.errors(), 0);
}

/// One HIL_SENSOR field over the wire against the model's truth: the mean of its `n` updated
/// samples within 5 sigma / sqrt(n) of the truth's mean, and every sample within 6 sigma.
/// Gaussian noise leaves 5 sigma with probability 5.7e-7 and 6 sigma with 2e-9 per sample
/// (< 1e-5 over the ~2000 samples checked), so no seed trips them; a 1 % scale error or a
/// units slip is many bounds away (for g, 0.098 m/s^2 against 3.2e-3).
fn check_field(name: &str, wire: &[f64], truth: &[f64], sigma: f64, unit: &str) {
    assert_eq!(wire.len(), truth.len());
    let n = wire.len() as f64;
    assert!(n > 0.0, "{name}: no samples");
    let mean_err = wire.iter().zip(truth).map(|(w, t)| w - t).sum::<f64>() / n;
    let bound = 5.0 * sigma / n.sqrt();
    let worst = wire
        .iter()
        .zip(truth)
        .map(|(w, t)| (w - t).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "{name}: mean - truth {mean_err:.3e} {unit} (bound {bound:.3e}), worst sample {worst:.3e} \
         (bound {:.3e}), n {n}",
        6.0 * sigma
    );
    assert!(
        mean_err.abs() < bound,
        "{name}: mean over the wire is {mean_err:.3e} {unit} off the model's truth (bound {bound:.3e})"
    );
    assert!(
        worst < 6.0 * sigma,
        "{name}: a sample {worst:.3e} {unit} off the model's truth (bound {:.3e})",
        6.0 * sigma
    );
}

/// One simulated second at rest, disarmed in lockstep: every field of every HIL_SENSOR group
/// (accel, gyro, mag, baro: abs pressure, pressure altitude, temperature; diff pressure) is
/// the model's noise-free truth plus the configured noise, in HIL_SENSOR's units (m/s^2,
/// rad/s, gauss, hPa, m, deg C). The truth comes from a replica of the plant's world
/// (`link::world_for`, same airframe and seed) stepped as the plant steps, at the same step
/// as each sample: the specific force and inertial body rate of the state, WMM2025 at the
/// position turned into body axes, and US-1976 static pressure and temperature there. Every
/// sensor sits at the CG on quadx, so no lever arm enters. Noise, per sample, from the
/// airframe's configuration: accel N sqrt(250 Hz), gyro likewise, mag N sqrt(100 Hz) (its
/// bias random walk adds 6.4e-6 x sqrt(1 s / 3), 4e-6 gauss, in quadrature), baro 1 Pa (as a
/// height 1 Pa / (rho g)), temperature 0.01 K.
#[test]
fn sensor_values_at_rest_are_those_of_the_sensor_models() {
    let cfg = config(42);
    let mut replica = link::world_for(&cfg).expect("the plant's world");
    let plant = start(cfg);
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    let mut others = Vec::new();
    let mut s = Vec::new();
    for _ in 0..250 {
        let d = px4.sensor(&mut others);
        px4.send(&actuators(d.time_usec, 0.0, false));
        s.push(d);
    }
    let sensors = replica.vehicle().sensors.clone();
    assert_eq!(sensors.imu.position_b_m, [0.0; 3]);
    assert_eq!(sensors.baro.position_b_m, [0.0; 3]);
    assert!(sensors.airspeed.is_none(), "quadx has no pitot");
    let date = sensors.mag.date();
    let dt = replica.dt_s();
    assert_eq!(dt, DT_US as f64 * 1e-6);

    // the truth at each sample's step: [f_b (3), w_b (3), B_b (3), p hPa, h_p m, T deg C]
    let truth: Vec<[f64; 12]> = s
        .iter()
        .map(|d| {
            let step = d.time_usec / DT_US;
            while replica.steps() < step {
                replica.step(&[0.0; 16], false);
            }
            let a = replica.aux();
            let f = a.specific_force_b;
            let w = replica.state().omega_b;
            let b = a
                .attitude_ned
                .inverse_transform_vector(&wmm_field_ned_gauss(&a.geodetic, date).unwrap());
            let p = a.air.pressure_pa;
            [
                f.x,
                f.y,
                f.z,
                w.x,
                w.y,
                w.z,
                b.x,
                b.y,
                b.z,
                p / 100.0,
                pressure_altitude_m(p),
                a.air.temperature_k - 273.15,
            ]
        })
        .collect();
    assert!(replica.stop().is_none());

    let accel = sensors.imu.accel.noise_density_mps2_per_rthz / dt.sqrt();
    let gyro = sensors.imu.gyro.noise_density_radps_per_rthz / dt.sqrt();
    let mag = (sensors.mag.noise_density_gauss_per_rthz.powi(2) * sensors.mag.rate_hz
        + sensors.mag.bias_random_walk_gauss_per_s_per_rthz.powi(2) / 3.0)
        .sqrt();
    let rho_g = replica.aux().air.density_kgpm3 * 9.80665;
    let baro_pa = sensors.baro.noise_sigma_pa;
    type Field = fn(&HIL_SENSOR_DATA) -> f32;
    let fields: [(&str, u32, Field, usize, f64, &str); 12] = [
        ("xacc", 0x7, |d| d.xacc, 0, accel, "m/s^2"),
        ("yacc", 0x7, |d| d.yacc, 1, accel, "m/s^2"),
        ("zacc", 0x7, |d| d.zacc, 2, accel, "m/s^2"),
        ("xgyro", 0x38, |d| d.xgyro, 3, gyro, "rad/s"),
        ("ygyro", 0x38, |d| d.ygyro, 4, gyro, "rad/s"),
        ("zgyro", 0x38, |d| d.zgyro, 5, gyro, "rad/s"),
        ("xmag", 0x1C0, |d| d.xmag, 6, mag, "gauss"),
        ("ymag", 0x1C0, |d| d.ymag, 7, mag, "gauss"),
        ("zmag", 0x1C0, |d| d.zmag, 8, mag, "gauss"),
        (
            "abs_pressure",
            0x200,
            |d| d.abs_pressure,
            9,
            baro_pa / 100.0,
            "hPa",
        ),
        (
            "pressure_alt",
            0x800,
            |d| d.pressure_alt,
            10,
            baro_pa / rho_g,
            "m",
        ),
        (
            "temperature",
            0x1000,
            |d| d.temperature,
            11,
            sensors.baro.temperature_noise_sigma_k,
            "degC",
        ),
    ];
    for (name, flag, field, k, sigma, unit) in fields {
        let (wire, want): (Vec<f64>, Vec<f64>) = s
            .iter()
            .zip(&truth)
            .filter(|(d, _)| d.fields_updated.bits() & flag == flag)
            .map(|(d, t)| (field(d) as f64, t[k]))
            .unzip();
        check_field(name, &wire, &want, sigma, unit);
    }
    // no pitot: diff_pressure is exactly zero and never flagged
    assert!(s.iter().all(|d| d.diff_pressure == 0.0));
    assert!(s.iter().all(|d| d.fields_updated.bits() & 0x400 == 0));
    // fields_updated: exactly the groups, never the reset bit, no pitot on quadx
    for d in &s {
        let f = d.fields_updated.bits();
        assert_eq!(f & 0x3F, 0x3F);
        assert!(matches!(f & 0x1C0, 0 | 0x1C0) && matches!(f & 0x1A00, 0 | 0x1A00));
        assert_eq!(f & !0x1BFF, 0, "{f:#x}");
    }
    let mags = s
        .iter()
        .filter(|d| d.fields_updated.bits() & 0x1C0 != 0)
        .count();
    let baros = s
        .iter()
        .filter(|d| d.fields_updated.bits() & 0x1A00 != 0)
        .count();
    assert!(
        (99..=101).contains(&mags) && (49..=51).contains(&baros),
        "{mags} {baros}"
    );
    // GPS: 10 Hz, 3D fix, >= 6 satellites, accuracies in cm, at home
    let gps: Vec<_> = others
        .iter()
        .filter_map(|m| match m {
            MavMessage::HIL_GPS(g) => Some(g.clone()),
            _ => None,
        })
        .collect();
    assert!(
        (8..=10).contains(&gps.len()),
        "{} GPS fixes in 1 s (latency 0.12 s)",
        gps.len()
    );
    for g in &gps {
        assert_eq!(g.fix_type, 3);
        assert!(g.satellites_visible >= 6);
        assert!(
            g.eph > 0 && g.eph < 300 && g.epv > 0 && g.epv < 500,
            "{g:?}"
        );
        assert!((g.lat as f64 / 1e7 - HOME.0).abs() < 1e-4);
        assert!((g.lon as f64 / 1e7 - HOME.1).abs() < 1e-4);
        assert!((g.alt as f64 / 1000.0 - HOME.2).abs() < 3.0);
        assert!(
            g.vn.abs() < 100 && g.ve.abs() < 100 && g.vd.abs() < 100,
            "cm/s"
        );
        assert!(g.cog < 36000);
    }
    plant.stop().unwrap();
}

#[test]
fn armed_quadx_at_the_hover_command_holds_altitude_and_above_it_climbs() {
    let dir = std::env::temp_dir().join(format!("sixdof-link-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("hover.csv");
    let plant = start(RunConfig {
        log: Some(log.clone()),
        ..config(43)
    });
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    px4.send(&ground_truth_request());
    let u_hover = hover_command() as f32;
    // quadx.toml states the hover command at home, 488 m, as 0.7259 (m = 1.55 kg,
    // kF = 5.84e-6, density ratio 0.9540); 1e-3 covers its 4 digits and the f32
    assert!((u_hover - 0.7259).abs() < 1e-3, "hover command {u_hover}");

    let msgs = fly(&mut px4, 50, 0.0); // a moment on the ground, disarmed
    let acks = msgs
        .iter()
        .filter(|m| matches!(m, MavMessage::COMMAND_ACK(a) if a.result == MavResult::MAV_RESULT_ACCEPTED))
        .count();
    assert_eq!(acks, 1, "the SET_MESSAGE_INTERVAL request is accepted");
    let alt0 = last_ground_truth(&msgs)
        .expect("ground truth after the request")
        .alt;

    // Spool up to the hover command over 2 s (as PX4's takeoff ramp does), so the gear
    // springs release their 2 cm static compression slowly: the vehicle floats off at
    // ~1 cm/s (2 cm over the ramp) instead of being launched. Then 3 s at the hover
    // command: thrust = weight, no vertical acceleration. Tolerances: vertical speed change
    // < 2 cm/s (0.15 m/s at 15 % more thrust would take 0.1 s), altitude change over the
    // hold < 0.1 m (the float-off speed gives 3 cm).
    let mut msgs = Vec::new();
    for k in 1..=500 {
        msgs = fly(&mut px4, 1, u_hover * k as f32 / 500.0);
    }
    let start = last_ground_truth(&msgs).unwrap();
    let msgs = fly(&mut px4, 750, u_hover);
    let gt = last_ground_truth(&msgs).unwrap();
    assert!(
        (gt.alt - start.alt).abs() < 100 && (gt.vz - start.vz).abs() < 2,
        "at the hover command: altitude moved {} mm, vz went from {} to {} cm/s",
        gt.alt - start.alt,
        start.vz,
        gt.vz
    );
    // 2 s at 15 % more: net 0.32 g up once the rotors spun up; about 5 m (> 2 m)
    let msgs = fly(&mut px4, 500, u_hover * 1.15);
    let gt = last_ground_truth(&msgs).unwrap();
    assert!(gt.alt - alt0 > 2000, "climbed only {} mm", gt.alt - alt0);
    assert!(gt.vz < -100, "climbing: vz {} cm/s", gt.vz);
    let stats = plant.stop().unwrap();
    assert_eq!(stats.px4().counters.lockstep_timeouts, 0);

    // The CSV log: 50 rows per simulated second, 1800 steps = 7.2 s -> 360 rows
    let text = std::fs::read_to_string(&log).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let rows: Vec<&str> = text.lines().collect();
    assert!(rows[0].starts_with("t_s,"));
    assert!(
        (355..=362).contains(&(rows.len() - 1)),
        "{} rows",
        rows.len() - 1
    );
    let t = |r: &str| r.split(',').next().unwrap().parse::<f64>().unwrap();
    assert!((t(rows[2]) - t(rows[1]) - 0.02).abs() < 1e-9);
}

#[test]
fn a_second_client_after_a_disconnect_gets_a_fresh_session_from_home() {
    let plant = start(config(44));
    let u = hover_command() as f32 * 1.3;
    {
        let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
        px4.send(&ground_truth_request());
        let msgs = fly(&mut px4, 400, u);
        let gt = last_ground_truth(&msgs).unwrap();
        assert!(
            gt.alt as f64 / 1000.0 > HOME.2 + 1.0,
            "the first session flew away"
        );
    } // PX4 goes away
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    let mut others = Vec::new();
    let first = px4.sensor(&mut others);
    assert_eq!(first.time_usec, DT_US, "time restarts");
    px4.send(&ground_truth_request());
    let msgs = fly(&mut px4, 10, 0.0);
    let gt = last_ground_truth(&msgs).expect("ground truth");
    let alt = gt.alt as f64 / 1000.0;
    assert!(
        (alt - HOME.2).abs() < 0.2,
        "back on the ground at home: {alt} m"
    );
    assert!((gt.lat as f64 / 1e7 - HOME.0).abs() < 1e-6);
    let stats = plant.stop().unwrap();
    assert_eq!((stats.sessions, stats.disconnects), (2, 1));
}

/// The log moves to a new file per autopilot session, created with the session's first row:
/// after a disconnect with no second session there is no `log-2.csv` (an empty file the
/// plotter would reject); a second session then writes its rows there. Each file has the
/// quadx's four motor-command columns.
#[test]
fn a_disconnect_leaves_no_empty_log_file_and_the_next_session_fills_the_next() {
    let dir = std::env::temp_dir().join(format!("sixdof-sessions-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("run.csv");
    let second = dir.join("run-2.csv");
    let plant = start(RunConfig {
        log: Some(log.clone()),
        ..config(48)
    });
    {
        let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
        fly(&mut px4, 100, 0.0);
    } // PX4 goes away
    let disconnected = Instant::now();
    while plant.stats().disconnects == 0 && disconnected.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(100));
    let second_after_disconnect = second.exists();
    {
        let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
        fly(&mut px4, 100, 0.0);
    }
    let stats = plant.stop().unwrap();
    let first = std::fs::read_to_string(&log).unwrap();
    let next = std::fs::read_to_string(&second).unwrap_or_default();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(stats.sessions, 2);
    assert!(
        !second_after_disconnect,
        "run-2.csv created before a session stepped"
    );
    for (name, text) in [("run.csv", &first), ("run-2.csv", &next)] {
        let header = text.lines().next().unwrap_or_default();
        for motor in 1..=4 {
            assert!(
                header.contains(&format!(",motor{motor}_")) && header.contains("_cmd"),
                "{name}: no motor {motor} command column in `{header}`"
            );
        }
        // 100 steps at 250 Hz = 0.4 s at 50 rows per second: 20 rows
        assert!(
            (19..=21).contains(&(text.lines().count() - 1)),
            "{name}: {} rows",
            text.lines().count() - 1
        );
    }
}

#[test]
fn over_udp_the_plant_sends_to_px4s_port_and_locksteps_on_the_replies() {
    let instance = 45;
    // PX4 binds 14560 + N and waits for the first datagram
    let px4 = UdpSocket::bind(("127.0.0.1", 14560 + instance)).expect("bind PX4's UDP port");
    px4.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let plant = start(RunConfig {
        link: LinkKind::Px4Udp,
        ..config(instance)
    });
    let mut enc = Encoder::new(1, 1);
    let mut counters = CodecCounters::default();
    let mut buf = [0u8; 2048];
    let mut recv_sensor = |sock: &UdpSocket| -> (HIL_SENSOR_DATA, SocketAddr) {
        loop {
            let (n, from) = sock.recv_from(&mut buf).expect("a datagram from the plant");
            let mut got = None;
            codec::decode_datagram(&buf[..n], &mut counters, |_, m| {
                if let MavMessage::HIL_SENSOR(d) = m {
                    got = Some(d)
                }
            });
            if let Some(d) = got {
                return (d, from);
            }
        }
    };
    let (first, plant_addr) = recv_sensor(&px4);
    assert_eq!(first.time_usec, DT_US);
    assert_eq!(
        plant_addr, plant.endpoints.px4_local,
        "replies go to the sender"
    );
    // freewheel: a few more, then lockstep on our replies
    let mut last = first.time_usec;
    for _ in 0..3 {
        let (s, _) = recv_sensor(&px4);
        assert_eq!(s.time_usec, last + DT_US);
        last = s.time_usec;
    }
    for _ in 0..200 {
        let mut out = Vec::new();
        enc.encode(&actuators(last, 0.0, false), &mut out);
        px4.send_to(&out, plant_addr).unwrap();
        let (s, _) = recv_sensor(&px4);
        assert_eq!(s.time_usec, last + DT_US);
        last = s.time_usec;
    }
    // lockstep: after the answer to the last one, nothing more for 50 ms
    let mut out = Vec::new();
    enc.encode(&actuators(last, 0.0, false), &mut out);
    px4.send_to(&out, plant_addr).unwrap();
    let (s, _) = recv_sensor(&px4);
    assert_eq!(s.time_usec, last + DT_US);
    px4.set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let mut quiet = true;
    while let Ok((n, _)) = px4.recv_from(&mut buf) {
        codec::decode_datagram(&buf[..n], &mut counters, |_, m| {
            if matches!(m, MavMessage::HIL_SENSOR(_)) {
                quiet = false
            }
        });
    }
    assert!(quiet, "a sensor without an actuator message");
    let stats = plant.stop().unwrap();
    assert_eq!(stats.px4().counters.lockstep_timeouts, 0);
    assert_eq!(counters.errors(), 0);
}

#[test]
fn a_ground_station_sees_the_plant_and_manual_control_moves_the_motors() {
    let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
    gcs.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let plant = start(RunConfig {
        gcs: Some(gcs.local_addr().unwrap()),
        speed: Speed::Factor(1.0),
        ..config(46)
    });
    let mut counters = CodecCounters::default();
    let mut buf = [0u8; 2048];
    let mut seen: Vec<(u32, MavMessage)> = Vec::new();
    let mut plant_addr = None;
    let mut listen = |gcs: &UdpSocket, seen: &mut Vec<(u32, MavMessage)>, for_: Duration| {
        let end = Instant::now() + for_;
        while Instant::now() < end {
            if let Ok((n, from)) = gcs.recv_from(&mut buf) {
                plant_addr = Some(from);
                codec::decode_datagram(&buf[..n], &mut counters, |h, m| {
                    seen.push((h.system_id, m))
                });
            }
        }
        plant_addr
    };
    let addr = listen(&gcs, &mut seen, Duration::from_millis(1500)).expect("telemetry");
    let has = |seen: &[(u32, MavMessage)], id: u32| {
        seen.iter()
            .any(|(_, m)| mavlink::Message::message_id(m) == id)
    };
    assert!(has(&seen, 0), "HEARTBEAT");
    assert!(has(&seen, 30), "ATTITUDE");
    assert!(has(&seen, 33), "GLOBAL_POSITION_INT");
    assert!(has(&seen, 74), "VFR_HUD");
    assert!(has(&seen, 1), "SYS_STATUS");
    let sysid = seen[0].0;
    assert_eq!(sysid, 200 + 46, "system id 200 + instance");
    let hb = seen.iter().find_map(|(_, m)| match m {
        MavMessage::HEARTBEAT(h) => Some(h.clone()),
        _ => None,
    });
    assert_eq!(
        hb.unwrap().mavtype,
        mavlink::dialects::common::MavType::MAV_TYPE_QUADROTOR
    );

    // arm, then full throttle for a second, at 20 Hz like a joystick
    let mut enc = Encoder::new(255, 190);
    let mut send = |m: &MavMessage| {
        let mut out = Vec::new();
        enc.encode(m, &mut out);
        gcs.send_to(&out, addr).unwrap();
    };
    send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        param1: 1.0,
        target_system: sysid as u8,
        target_component: 1,
        ..COMMAND_LONG_DATA::DEFAULT
    }));
    seen.clear();
    for _ in 0..20 {
        send(&MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
            x: 0,
            y: 0,
            z: 1000,
            r: 0,
            target: sysid as u8,
            ..MANUAL_CONTROL_DATA::DEFAULT
        }));
        listen(&gcs, &mut seen, Duration::from_millis(50));
    }
    assert!(
        seen.iter().any(|(_, m)| matches!(m, MavMessage::COMMAND_ACK(a) if a.result == MavResult::MAV_RESULT_ACCEPTED)),
        "arming accepted"
    );
    let throttle = seen.iter().rev().find_map(|(_, m)| match m {
        MavMessage::VFR_HUD(v) => Some(v.throttle),
        _ => None,
    });
    assert_eq!(
        throttle,
        Some(100),
        "VFR_HUD shows the motors at full throttle"
    );
    let rel_alt = seen.iter().rev().find_map(|(_, m)| match m {
        MavMessage::GLOBAL_POSITION_INT(p) => Some(p.relative_alt),
        _ => None,
    });
    // full throttle: thrust 1.86 x weight; about 1 s after spin-up it is metres up
    assert!(rel_alt.unwrap() > 500, "relative altitude {rel_alt:?} mm");
    let stats = plant.stop().unwrap();
    assert!(stats.gcs.manual_controls >= 20);
    assert!(stats.free_run_steps > 200);
    assert_eq!(counters.errors(), 0);
}

#[test]
fn the_sixdof_run_binary_serves_px4_on_4560_plus_instance() {
    let instance = 47u16;
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_sixdof"))
        .args([
            "run",
            "--instance",
            &instance.to_string(),
            "--speed",
            "max",
            "--quiet",
        ])
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("start sixdof run");
    // killed and reaped on every way out of this test, a failed assert included
    let mut plant = KillOnDrop {
        child,
        name: "sixdof run",
    };
    let addr: SocketAddr = ([127, 0, 0, 1], 4560 + instance).into();
    let start = Instant::now();
    let stream = loop {
        match TcpStream::connect(addr) {
            Ok(s) => break s,
            Err(e) => {
                assert!(
                    plant.exited().is_none(),
                    "sixdof run exited before listening on {addr}"
                );
                assert!(
                    start.elapsed() < Duration::from_secs(20),
                    "sixdof run did not listen on {addr}: {e}"
                );
                std::thread::sleep(Duration::from_millis(20))
            }
        }
    };
    let mut px4 = FakePx4 {
        stream,
        decoder: StreamDecoder::new(),
        inbox: VecDeque::new(),
        encoder: Encoder::new(1, 1),
    };
    let mut others = Vec::new();
    let s = px4.sensor(&mut others);
    let t = s.time_usec;
    px4.send(&actuators(t, 0.0, false));
    assert_eq!(t, DT_US);
}

/// `run --world FILE` with an airborne `[initial]`: PX4's first HIL_SENSOR already reads the
/// altitude asked, and while PX4 boots disarmed the plant holds the vehicle in
/// unaccelerated flight (the world module's hold, after JSBSim's `forces/hold-down`): after
/// 2.5 s of disarmed lockstep the barometer still reads it and the accelerometer 1 g up.
/// The aerosonde at 1000 m above the ellipsoid, 25 m/s, level, heading east. Tolerances:
/// the barometer's pressure altitude is ISA's (geopotential, 0.16 m below the geometric
/// 1000 m) with 1 Pa (~0.1 m) of noise, so 1 m; the accelerometer's noise is 0.01 m/s^2 a
/// sample, so 0.1 m/s^2.
#[test]
fn a_world_file_starts_the_vehicle_in_the_air_at_the_altitude_asked() {
    let dir = std::env::temp_dir().join(format!("sixdof-world-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("airborne.toml");
    std::fs::write(
        &path,
        "[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 1000.0\nhome_alt_m = 488.0\non_ground = false\nairspeed_mps = 25.0\nalpha_deg = 3.6\neuler_deg = [0.0, 3.6, 90.0]\n",
    )
    .unwrap();
    let plant = start(RunConfig {
        airframe: "aerosonde".into(),
        world: Some(path),
        ..config(48)
    });
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    let mut others = Vec::new();
    let first = px4.sensor(&mut others);
    assert_eq!(first.time_usec, DT_US);
    let mut baro = Vec::new();
    let mut last = first.clone();
    for i in 0..625 {
        let d = if i == 0 {
            first.clone()
        } else {
            px4.sensor(&mut others)
        };
        if d.fields_updated.bits() & 0x1A00 == 0x1A00 {
            baro.push(d.pressure_alt as f64);
        }
        px4.send(&actuators(d.time_usec, 0.0, false));
        last = d;
    }
    std::fs::remove_dir_all(&dir).ok();
    let first_alt = baro.first().copied().expect("a barometer sample");
    let last_alt = baro.last().copied().unwrap();
    assert!((first_alt - 1000.0).abs() < 1.0, "first baro {first_alt} m");
    assert!(
        (last_alt - 1000.0).abs() < 1.0,
        "held: baro {last_alt} m after 2.5 s"
    );
    assert!(
        (last.zacc as f64 + 9.8).abs() < 0.1,
        "held: zacc {}",
        last.zacc
    );
    let _ = plant.stop().unwrap();
}
