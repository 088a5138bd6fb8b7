//! The PX4 link over real loopback sockets, what the plant senses and how it flies: these
//! tests play PX4's `simulator_mavlink` (the contract of docs/px4-hil.md, read from PX4's
//! `SimulatorMavlink.cpp`) against a plant started in-process with `sixdof::link::spawn`:
//! the HIL_SENSOR and HIL_GPS values at rest against the sensor models, HIL_GPS's velocity
//! in flight against the truth, the quadx holding altitude at the hover command and
//! climbing above it, and a world file starting the vehicle in the air.
//!
//! Every test takes its own `--instance` from `common::ports` (the tests' range, ports free
//! when handed out), so they run in parallel beside any PX4 or ArduPilot SITL.

mod common;

use common::ports;
use common::px4::{FakePx4, actuators, ground_truth_request, last_ground_truth};
use common::px4_plant::{DT_US, HOME, config, fly, hover_command, start};
use mavlink::dialects::common::{HIL_GPS_DATA, HIL_SENSOR_DATA, MavMessage, MavResult};
use sixdof::link::{self, RunConfig};
use sixdof::sensors::{pressure_altitude_m, wmm_field_ned_gauss};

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

/// The HIL_GPS messages among `msgs`.
fn hil_gps(msgs: &[MavMessage]) -> Vec<HIL_GPS_DATA> {
    msgs.iter()
        .filter_map(|m| match m {
            MavMessage::HIL_GPS(g) => Some(g.clone()),
            _ => None,
        })
        .collect()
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
    let cfg = config(ports::instance());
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
    let gps = hil_gps(&others);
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
        ..config(ports::instance())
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
        ..config(ports::instance())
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

/// HIL_GPS in flight, moving north, east and down at three different speeds: the plane of a
/// world file, 25 m/s along its nose, pitched 5 deg up on a heading of 300 deg, flies that
/// straight line while PX4 is disarmed (held, unaccelerated), so the truth is the start's
/// velocity, written out here from the file's numbers: 25 [cos 5 cos 300, cos 5 sin 300,
/// -sin 5] = [12.45, -21.57, -2.18] m/s NED, ground speed 24.90 m/s, course 300 deg. The
/// ground truth the plant sends (HIL_STATE_QUATERNION, cm/s) is that to its resolution.
/// Over 4 s (40 fixes), each of HIL_GPS vn, ve, vd, vel and cog is checked as the sensor
/// fields are ([`check_field`]): sigma the receiver's velocity noise (0.05 m/s north and
/// east, 0.1 m/s down; the course sigma / V in rad) with the cm/s (cdeg) rounding in
/// quadrature. Swapped north and east would be 34 m/s off, a sign 25 to 43 m/s.
#[test]
fn hil_gps_velocity_in_flight_is_the_truth_north_east_and_down() {
    let dir = std::env::temp_dir().join(format!("sixdof-gps-motion-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("climbing.toml");
    std::fs::write(
        &path,
        "[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 1000.0\n\
         home_alt_m = 488.0\non_ground = false\nvelocity_body_mps = [25.0, 0.0, 0.0]\n\
         euler_deg = [0.0, 5.0, 300.0]\n",
    )
    .unwrap();
    let cfg = RunConfig {
        airframe: "plane".into(),
        world: Some(path),
        ..config(ports::instance())
    };
    let gps = link::world_for(&cfg).unwrap().vehicle().sensors.gps.clone();
    let plant = start(cfg);
    std::fs::remove_dir_all(&dir).ok();
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    px4.send(&ground_truth_request());
    let mut others = Vec::new();
    for _ in 0..1000 {
        let d = px4.sensor(&mut others);
        px4.send(&actuators(d.time_usec, 0.0, false));
    }
    let (theta, psi) = (5f64.to_radians(), 300f64.to_radians());
    let truth = [
        25.0 * theta.cos() * psi.cos(),
        25.0 * theta.cos() * psi.sin(),
        -25.0 * theta.sin(),
    ];
    let speed = truth[0].hypot(truth[1]);
    let truths: Vec<_> = others
        .iter()
        .filter_map(|m| match m {
            MavMessage::HIL_STATE_QUATERNION(g) => Some([g.vx, g.vy, g.vz]),
            _ => None,
        })
        .collect();
    assert!(truths.len() > 10, "ground truth requested");
    for t in &truths {
        for i in 0..3 {
            assert!(
                (t[i] as f64 / 100.0 - truth[i]).abs() <= 0.005 + 1e-9,
                "{t:?}"
            );
        }
    }
    let fixes = hil_gps(&others);
    assert!(
        (38..=41).contains(&fixes.len()),
        "{} fixes in 4 s",
        fixes.len()
    );
    let rounding = 0.01 / 12f64.sqrt(); // a uniform error of one unit: 1/sqrt(12) of it
    let sigma_h = gps.velocity_horizontal_noise_sigma_mps.hypot(rounding);
    let sigma_v = gps.velocity_vertical_noise_sigma_mps.hypot(rounding);
    let sigma_cog = (gps.velocity_horizontal_noise_sigma_mps / speed)
        .to_degrees()
        .hypot(rounding);
    let column = |f: fn(&HIL_GPS_DATA) -> f64| fixes.iter().map(f).collect::<Vec<f64>>();
    let check = |name: &str, f: fn(&HIL_GPS_DATA) -> f64, want: f64, sigma: f64, unit: &str| {
        check_field(name, &column(f), &vec![want; fixes.len()], sigma, unit)
    };
    check(
        "HIL_GPS vn",
        |g| g.vn as f64 / 100.0,
        truth[0],
        sigma_h,
        "m/s",
    );
    check(
        "HIL_GPS ve",
        |g| g.ve as f64 / 100.0,
        truth[1],
        sigma_h,
        "m/s",
    );
    check(
        "HIL_GPS vd",
        |g| g.vd as f64 / 100.0,
        truth[2],
        sigma_v,
        "m/s",
    );
    check(
        "HIL_GPS vel",
        |g| g.vel as f64 / 100.0,
        speed,
        sigma_h,
        "m/s",
    );
    check(
        "HIL_GPS cog",
        |g| g.cog as f64 / 100.0,
        300.0,
        sigma_cog,
        "deg",
    );
    plant.stop().unwrap();
}
