//! The simulation parameters over real sockets: a plant started with `sixdof::link::spawn`,
//! this test playing PX4's `simulator_mavlink` on TCP (tests/common/px4.rs) and a ground
//! station on UDP that changes parameters with PARAM_SET while the lockstep waits. Each
//! parameter is measured in what PX4 would receive (HIL_SENSOR, HIL_GPS, the ground truth
//! HIL_STATE_QUATERNION), not read back from where it is stored.
//!
//! Each test takes its own instance from `common::ports`.

mod common;

use common::ports;
use common::px4::{FakePx4, actuators, ground_truth_request, last_ground_truth};
use mavlink::dialects::common::{HIL_SENSOR_DATA, MavMessage, MavParamType, PARAM_SET_DATA};
use sixdof::link::codec::{self, CodecCounters, Encoder};
use sixdof::link::{self, PlantHandle, RunConfig, Speed};
use sixdof::sim::params::{Kind, PARAMS};
use std::net::{SocketAddr, UdpSocket};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// HIL_SENSOR_UPDATED_FLAGS (MAVLink common.xml).
const MAG_BITS: u32 = 0b111 << 6;
const BARO_BITS: u32 = (1 << 9) | (1 << 11) | (1 << 12);
const DIFF_PRESSURE_BIT: u32 = 1 << 10;

/// A plane 512 m above home, flying north at 17 m/s, level, held until armed.
const PLANE_AIRBORNE: &str = "[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\n\
    alt_m = 1000.0\nhome_alt_m = 488.0\non_ground = false\nairspeed_mps = 17.0\n\
    euler_deg = [0.0, 0.0, 0.0]\n";

/// The plant's MAVLink system id on the GCS link of an instance.
fn id(instance: u16) -> u8 {
    link::gcs::system_id(instance)
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sixdof-params-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The ground station: a UDP socket the plant sends its telemetry to, which sets
/// parameters and waits for the plant's answer.
struct Gcs {
    socket: UdpSocket,
    plant: Option<SocketAddr>,
    encoder: Encoder,
    counters: CodecCounters,
}

impl Gcs {
    fn bind() -> Gcs {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        socket
            .set_read_timeout(Some(Duration::from_millis(100)))
            .unwrap();
        Gcs {
            socket,
            plant: None,
            encoder: Encoder::new(255, 190),
            counters: CodecCounters::default(),
        }
    }

    fn addr(&self) -> SocketAddr {
        self.socket.local_addr().unwrap()
    }

    /// Messages received until `done` says so, or `limit` passes.
    fn receive_until(
        &mut self,
        limit: Duration,
        mut done: impl FnMut(&MavMessage) -> bool,
    ) -> Vec<MavMessage> {
        let end = Instant::now() + limit;
        let mut buf = [0u8; 2048];
        let mut got = Vec::new();
        while Instant::now() < end {
            if let Ok((n, from)) = self.socket.recv_from(&mut buf) {
                self.plant = Some(from);
                let mut finished = false;
                codec::decode_datagram(&buf[..n], &mut self.counters, |_, m| {
                    finished |= done(&m);
                    got.push(m);
                });
                if finished {
                    break;
                }
            }
        }
        got
    }

    /// PARAM_SET to the plant (system 200 + instance); returns the answer: the PARAM_VALUE
    /// of the name and any STATUSTEXT before it.
    fn set(&mut self, system: u8, name: &str, value: f32) -> Vec<MavMessage> {
        if self.plant.is_none() {
            self.receive_until(Duration::from_secs(3), |m| {
                matches!(m, MavMessage::HEARTBEAT(_))
            });
        }
        let plant = self.plant.expect("the plant's telemetry");
        let mut out = Vec::new();
        self.encoder.encode(
            &MavMessage::PARAM_SET(PARAM_SET_DATA {
                param_value: value,
                target_system: system,
                target_component: 1,
                param_id: name.into(),
                param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
            }),
            &mut out,
        );
        self.socket.send_to(&out, plant).unwrap();
        let answer = self.receive_until(Duration::from_secs(3), |m| match m {
            MavMessage::PARAM_VALUE(v) => v.param_id.to_str().unwrap_or("") == name,
            _ => false,
        });
        answer
            .into_iter()
            .filter(|m| matches!(m, MavMessage::PARAM_VALUE(_) | MavMessage::STATUSTEXT(_)))
            .collect()
    }

    /// Set and check the plant took it.
    fn set_ok(&mut self, system: u8, name: &str, value: f32) {
        let answer = self.set(system, name, value);
        let echoed = answer.iter().any(|m| {
            matches!(m, MavMessage::PARAM_VALUE(v)
                if v.param_id.to_str().unwrap_or("") == name && v.param_value == value)
        });
        assert!(echoed, "{name} = {value}: {answer:?}");
    }
}

fn start(instance: u16, airframe: &str, world: Option<PathBuf>, gcs: &Gcs) -> PlantHandle {
    link::spawn(RunConfig {
        instance,
        airframe: airframe.into(),
        world,
        gcs: Some(gcs.addr()),
        speed: Speed::Max,
        status_line: false,
        lockstep_timeout: Duration::from_secs(10),
        ..RunConfig::default()
    })
    .expect("the plant starts")
}

/// One lockstep step as PX4 takes it: the next HIL_SENSOR (the messages before it go to
/// `others`), answered with the actuator outputs.
fn step(
    px4: &mut FakePx4,
    motors: f32,
    armed: bool,
    others: &mut Vec<MavMessage>,
) -> HIL_SENSOR_DATA {
    let s = px4.sensor(others);
    px4.send(&actuators(s.time_usec, motors, armed));
    s
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn gps_fixes(msgs: &[MavMessage]) -> usize {
    msgs.iter()
        .filter(|m| matches!(m, MavMessage::HIL_GPS(_)))
        .count()
}

/// Wind set from the ground station during a run: the held plane keeps its velocity over
/// the ground (HIL_GPS, 17 m/s north) while its airspeed becomes the wind triangle's,
/// V_air = V_ground - W = 17 - (-8) = 25 m/s in an 8 m/s headwind (from the north): the
/// ground truth's true airspeed to its 1 cm/s resolution plus 2 cm/s, the pitot's
/// differential pressure by the ratio (25/17)^2 = 2.163 within 2 % (its noise is 1 Pa on
/// about 170 Pa, averaged over the samples). The change shows in the CSV log: the wind
/// columns go from 0 to -8 m/s north and `param_changes` steps by 2.
#[test]
fn wind_set_live_gives_the_wind_triangle_and_shows_in_the_log() {
    let dir = temp_dir("wind");
    let world = dir.join("plane.toml");
    std::fs::write(&world, PLANE_AIRBORNE).unwrap();
    let log = dir.join("log.csv");
    let mut gcs = Gcs::bind();
    let instance = ports::instance();
    let plant = link::spawn(RunConfig {
        instance,
        airframe: "plane".into(),
        world: Some(world),
        gcs: Some(gcs.addr()),
        speed: Speed::Max,
        status_line: false,
        lockstep_timeout: Duration::from_secs(10),
        log: Some(log.clone()),
        ..RunConfig::default()
    })
    .unwrap();
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    px4.send(&ground_truth_request());
    let run = |px4: &mut FakePx4, n: usize| {
        let mut others = Vec::new();
        let mut dp = Vec::new();
        for _ in 0..n {
            let s = step(px4, 0.0, false, &mut others);
            if s.fields_updated.bits() & DIFF_PRESSURE_BIT != 0 {
                dp.push(s.diff_pressure as f64);
            }
        }
        (others, dp)
    };
    let (before, dp_before) = run(&mut px4, 250);
    let truth = last_ground_truth(&before).expect("HIL_STATE_QUATERNION");
    assert!((truth.true_airspeed as f64 / 100.0 - 17.0).abs() < 0.02);

    gcs.set_ok(id(instance), "SIM_WIND_DIR", 0.0);
    gcs.set_ok(id(instance), "SIM_WIND_SPD", 8.0);
    let (after, dp_after) = run(&mut px4, 250);
    let truth = last_ground_truth(&after).unwrap();
    let tas = truth.true_airspeed as f64 / 100.0;
    assert!((tas - 25.0).abs() < 0.02, "true airspeed {tas} m/s");
    let gps: Vec<(f64, f64)> = after
        .iter()
        .filter_map(|m| match m {
            MavMessage::HIL_GPS(g) => Some((g.vn as f64 / 100.0, g.ve as f64 / 100.0)),
            _ => None,
        })
        .collect();
    assert!(gps.len() >= 5, "GPS fixes after the change");
    let vn = mean(&gps.iter().map(|g| g.0).collect::<Vec<_>>());
    let ve = mean(&gps.iter().map(|g| g.1).collect::<Vec<_>>());
    assert!(
        (vn - 17.0).abs() < 0.2 && ve.abs() < 0.2,
        "ground velocity {vn}, {ve} m/s"
    );
    let ratio = mean(&dp_after) / mean(&dp_before);
    let expected = (25.0f64 / 17.0).powi(2);
    assert!(
        (ratio / expected - 1.0).abs() < 0.02,
        "diff pressure ratio {ratio:.4}, wind triangle {expected:.4}"
    );
    eprintln!(
        "wind triangle: TAS {tas:.2} m/s, ground {vn:.2}/{ve:.2} m/s, dp ratio {ratio:.4} ({expected:.4})"
    );
    let stats = plant.stop().unwrap();
    assert_eq!(stats.params.sets, 2);
    let t = common::Table::read(log.to_str().unwrap());
    let (first, last) = (t.rows.first().unwrap(), t.rows.last().unwrap());
    let (wn, pc) = (t.col("wind_north_mps"), t.col("param_changes"));
    // `--speed max` (Speed::Max) is SIM_SPEEDUP = 0 from the command line: the first change
    assert_eq!((first[wn], first[pc]), (0.0, 1.0));
    assert!((last[wn] + 8.0).abs() < 1e-9 && last[pc] == 3.0, "{last:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// SIM_GPS_DISABLE = 1: no HIL_GPS from the step after the PARAM_SET on, for 1 s (ten GPS
/// periods); back to 0, HIL_GPS resumes within one GPS period (25 steps at 10 Hz) plus the
/// receiver's 10 ms latency (3 steps).
#[test]
fn gps_disable_stops_hil_gps_and_enable_resumes_it_within_one_period() {
    let mut gcs = Gcs::bind();
    let instance = ports::instance();
    let plant = start(instance, "quadx", None, &gcs);
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    let mut others = Vec::new();
    for _ in 0..100 {
        step(&mut px4, 0.0, false, &mut others);
    }
    assert!(gps_fixes(&others) >= 3, "GPS before");
    gcs.set_ok(id(instance), "SIM_GPS_DISABLE", 1.0);
    others.clear();
    for _ in 0..250 {
        step(&mut px4, 0.0, false, &mut others);
    }
    assert_eq!(gps_fixes(&others), 0, "no HIL_GPS while disabled");
    gcs.set_ok(id(instance), "SIM_GPS_DISABLE", 0.0);
    let mut steps_to_fix = None;
    for k in 1..=50 {
        others.clear();
        step(&mut px4, 0.0, false, &mut others);
        if gps_fixes(&others) > 0 {
            steps_to_fix = Some(k);
            break;
        }
    }
    let k = steps_to_fix.expect("HIL_GPS resumes");
    assert!(k <= 28, "first HIL_GPS {k} steps after enabling");
    eprintln!("GPS: 0 fixes in 250 steps disabled; first fix {k} steps after enabling");
    let _ = plant.stop().unwrap();
}

/// Biases and offsets set live show in HIL_SENSOR at the value set: the change of the mean
/// over 1 s (250 samples) before and after. The noise bounds: accelerometer 0.01 m/s^2 per
/// sample (6.4e-4 m/s^2 of the mean), gyro 1.4e-3 rad/s (9e-5), magnetometer 0.004 gauss
/// (4e-4 over its 100 samples, plus its bias walk); tolerances are about ten times those.
/// The barometric altitude then drifts at SIM_BARO_DRIFT: the slope of its samples over 2 s
/// is 1.0 m/s within 5 % (1 Pa of noise, 0.08 m, on 2 m of drift). Disabled, the barometer
/// and the magnetometer drop their `fields_updated` bits; enabled, they come back.
#[test]
fn biases_offsets_drift_and_disabled_sensors_show_in_hil_sensor() {
    let mut gcs = Gcs::bind();
    let instance = ports::instance();
    let plant = start(instance, "quadx", None, &gcs);
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    let mut others = Vec::new();
    let mut second = |px4: &mut FakePx4| -> Vec<HIL_SENSOR_DATA> {
        (0..250)
            .map(|_| step(px4, 0.0, false, &mut others))
            .collect()
    };
    let means = |v: &[HIL_SENSOR_DATA]| {
        let mag: Vec<f64> = v
            .iter()
            .filter(|s| s.fields_updated.bits() & MAG_BITS == MAG_BITS)
            .map(|s| s.ymag as f64)
            .collect();
        (
            mean(&v.iter().map(|s| s.xacc as f64).collect::<Vec<_>>()),
            mean(&v.iter().map(|s| s.zgyro as f64).collect::<Vec<_>>()),
            mean(&mag),
        )
    };
    let _settle = second(&mut px4);
    let (ax0, gz0, my0) = means(&second(&mut px4));
    gcs.set_ok(id(instance), "SIM_ACC_BIAS_X", 0.5);
    gcs.set_ok(id(instance), "SIM_GYR_BIAS_Z", 0.02);
    gcs.set_ok(id(instance), "SIM_MAG_OFS_Y", 100.0);
    let (ax1, gz1, my1) = means(&second(&mut px4));
    assert!((ax1 - ax0 - 0.5).abs() < 0.005, "accel x {ax0} -> {ax1}");
    assert!((gz1 - gz0 - 0.02).abs() < 0.001, "gyro z {gz0} -> {gz1}");
    assert!(
        (my1 - my0 - 0.1).abs() < 0.005,
        "mag y {my0} -> {my1} gauss"
    );

    gcs.set_ok(id(instance), "SIM_BARO_DRIFT", 1.0);
    let mut baro = Vec::new();
    for _ in 0..2 {
        for s in second(&mut px4) {
            if s.fields_updated.bits() & BARO_BITS == BARO_BITS {
                baro.push((s.time_usec as f64 * 1e-6, s.pressure_alt as f64));
            }
        }
    }
    let (tm, am) = (
        mean(&baro.iter().map(|b| b.0).collect::<Vec<_>>()),
        mean(&baro.iter().map(|b| b.1).collect::<Vec<_>>()),
    );
    let slope = baro.iter().map(|(t, a)| (t - tm) * (a - am)).sum::<f64>()
        / baro.iter().map(|(t, _)| (t - tm).powi(2)).sum::<f64>();
    assert!((slope - 1.0).abs() < 0.05, "baro drift {slope} m/s");
    eprintln!(
        "biases: accel x {:+.4}, gyro z {:+.5}, mag y {:+.4} gauss; baro drift {slope:.4} m/s",
        ax1 - ax0,
        gz1 - gz0,
        my1 - my0
    );

    gcs.set_ok(id(instance), "SIM_BARO_DISABLE", 1.0);
    gcs.set_ok(id(instance), "SIM_MAG_DISABLE", 1.0);
    let quiet = second(&mut px4);
    assert!(
        quiet
            .iter()
            .all(|s| s.fields_updated.bits() & (BARO_BITS | MAG_BITS) == 0)
    );
    gcs.set_ok(id(instance), "SIM_BARO_DISABLE", 0.0);
    gcs.set_ok(id(instance), "SIM_MAG_DISABLE", 0.0);
    let back = second(&mut px4);
    let has = |bits: u32| {
        back.iter()
            .filter(|s| s.fields_updated.bits() & bits == bits)
            .count()
    };
    assert!(
        has(BARO_BITS) >= 45 && has(MAG_BITS) >= 95,
        "50 Hz baro, 100 Hz mag again"
    );
    let _ = plant.stop().unwrap();
}

/// SIM_ARSPD_FAIL: the pitot blocked in flight reads its last differential pressure, bit
/// for bit, while an 8 m/s headwind raises the true airspeed from 17 to 25 m/s.
#[test]
fn a_blocked_pitot_freezes_the_differential_pressure() {
    let dir = temp_dir("pitot");
    let world = dir.join("plane.toml");
    std::fs::write(&world, PLANE_AIRBORNE).unwrap();
    let mut gcs = Gcs::bind();
    let instance = ports::instance();
    let plant = start(instance, "plane", Some(world), &gcs);
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    px4.send(&ground_truth_request());
    let mut others = Vec::new();
    let mut last_dp = f32::NAN;
    for _ in 0..100 {
        let s = step(&mut px4, 0.0, false, &mut others);
        if s.fields_updated.bits() & DIFF_PRESSURE_BIT != 0 {
            last_dp = s.diff_pressure;
        }
    }
    gcs.set_ok(id(instance), "SIM_ARSPD_FAIL", 1.0);
    gcs.set_ok(id(instance), "SIM_WIND_SPD", 8.0);
    others.clear();
    let mut samples = 0;
    for _ in 0..250 {
        let s = step(&mut px4, 0.0, false, &mut others);
        if s.fields_updated.bits() & DIFF_PRESSURE_BIT != 0 {
            assert_eq!(s.diff_pressure, last_dp, "frozen");
            samples += 1;
        }
    }
    assert!(samples >= 4, "the pitot still reports (5 Hz)");
    let tas = last_ground_truth(&others).unwrap().true_airspeed as f64 / 100.0;
    assert!((tas - 25.0).abs() < 0.02, "true airspeed {tas} m/s");
    let _ = plant.stop().unwrap();
    std::fs::remove_dir_all(&dir).ok();
}

/// Refused over MAVLink: a value out of range gets a STATUSTEXT that says why and the value
/// still in force; an unknown name a STATUSTEXT alone. Nothing changes.
#[test]
fn out_of_range_and_unknown_parameters_are_refused_with_a_statustext() {
    let mut gcs = Gcs::bind();
    let instance = ports::instance();
    let plant = start(instance, "quadx", None, &gcs);
    let answer = gcs.set(id(instance), "SIM_WIND_TURB", 9.0);
    let text = answer.iter().find_map(|m| match m {
        MavMessage::STATUSTEXT(t) => Some(t.text.to_str().unwrap_or("").to_string()),
        _ => None,
    });
    assert!(
        text.as_deref().unwrap_or("").contains("SIM_WIND_TURB"),
        "{answer:?}"
    );
    let unchanged = answer
        .iter()
        .any(|m| matches!(m, MavMessage::PARAM_VALUE(v) if v.param_value == 0.0));
    assert!(unchanged, "{answer:?}");
    gcs.receive_until(Duration::from_millis(300), |_| false);
    let mut out = Vec::new();
    gcs.encoder.encode(
        &MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: 1.0,
            target_system: id(instance),
            target_component: 1,
            param_id: "SIM_NOT_A_PARAM".into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }),
        &mut out,
    );
    gcs.socket.send_to(&out, gcs.plant.unwrap()).unwrap();
    let got = gcs.receive_until(Duration::from_secs(2), |m| {
        matches!(m, MavMessage::STATUSTEXT(_))
    });
    assert!(got.iter().any(|m| matches!(m, MavMessage::STATUSTEXT(t)
        if t.text.to_str().unwrap_or("").contains("unknown parameter"))));
    let stats = plant.stop().unwrap();
    assert_eq!((stats.params.sets, stats.params.refused), (2, 2));
}

/// The STATUSTEXTs of an answer that name `name`.
fn refusals(answer: &[MavMessage], name: &str) -> usize {
    answer
        .iter()
        .filter(|m| {
            matches!(m, MavMessage::STATUSTEXT(t)
            if t.severity == mavlink::dialects::common::MavSeverity::MAV_SEVERITY_ERROR
                && t.text.to_str().unwrap_or("").contains(name))
        })
        .count()
}

/// The value of the PARAM_VALUE for `name` in an answer, as bits (NaN compares too).
fn echoed_bits(answer: &[MavMessage], name: &str) -> Option<u32> {
    answer.iter().rev().find_map(|m| match m {
        MavMessage::PARAM_VALUE(v) if v.param_id.to_str().unwrap_or("") == name => {
            Some(v.param_value.to_bits())
        }
        _ => None,
    })
}

/// Every real-valued parameter of the registry over a real socket. NaN, +inf and -inf
/// are refused: a STATUSTEXT (severity error) that names the parameter, and a PARAM_VALUE
/// echoing the value in force, bit for bit the one set before (a quarter of the way into
/// its range, so that "unchanged" is not the default 0). Subnormal REAL32 values (the
/// smallest, 1.4e-45, and the largest, 1.2e-38, of either sign) are finite numbers like any
/// other: taken and echoed bit for bit where the range holds them (every positive one:
/// every range starts at or below 0), refused as out of range where it does not (the
/// negative ones below a minimum of 0); a subnormal SIM_SPEEDUP paces the plant at a step
/// a second and does not stop it answering. Then PX4 connects and the plant, with the
/// subnormals in force, sends it nothing that is not finite.
#[test]
fn non_finite_values_are_refused_and_subnormal_ones_taken_in_range_over_mavlink() {
    let instance = ports::instance();
    let mut gcs = Gcs::bind();
    let plant = start(instance, "quadx", None, &gcs);
    let real: Vec<_> = PARAMS.iter().filter(|s| s.kind == Kind::Real).collect();
    assert!(real.len() >= 10, "the registry's real-valued parameters");
    let tiny = f32::from_bits(1);
    let largest_subnormal = f32::from_bits(0x007F_FFFF);
    assert!(tiny.is_subnormal() && largest_subnormal.is_subnormal());
    let (mut sets, mut refused, mut taken_negative) = (0, 0, 0);
    for spec in &real {
        let name = spec.name;
        let before = (spec.min + 0.25 * (spec.max - spec.min)) as f32;
        gcs.set_ok(id(instance), name, before);
        sets += 1;
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let answer = gcs.set(id(instance), name, bad);
            sets += 1;
            refused += 1;
            assert_eq!(refusals(&answer, name), 1, "{name} = {bad}: {answer:?}");
            assert_eq!(
                echoed_bits(&answer, name),
                Some(before.to_bits()),
                "{name} = {bad}: the value in force, unchanged: {answer:?}"
            );
        }
        let mut in_force = before;
        for sub in [tiny, -tiny, largest_subnormal, -largest_subnormal] {
            let v = f64::from(sub);
            let in_range = v >= spec.min && v <= spec.max;
            let answer = gcs.set(id(instance), name, sub);
            sets += 1;
            if in_range {
                assert_eq!(refusals(&answer, name), 0, "{name} = {sub:e}: {answer:?}");
                in_force = sub;
                taken_negative += usize::from(sub < 0.0);
            } else {
                assert_eq!(refusals(&answer, name), 1, "{name} = {sub:e}: {answer:?}");
                refused += 1;
            }
            assert_eq!(
                echoed_bits(&answer, name),
                Some(in_force.to_bits()),
                "{name} = {sub:e} (in range: {in_range}): {answer:?}"
            );
        }
    }
    assert!(
        taken_negative > 0 && taken_negative < 2 * real.len(),
        "some ranges hold the negative subnormals, some do not"
    );
    eprintln!(
        "{} real-valued parameters: {sets} PARAM_SETs, {refused} refused (NaN, +-inf, \
         negative subnormals below 0), {taken_negative} negative subnormals taken",
        real.len()
    );

    // PX4 connects with every parameter at a subnormal but the pace (1.2e-38 x real time
    // is a step a second): 1 s of lockstep, all finite
    gcs.set_ok(id(instance), "SIM_SPEEDUP", 0.0);
    sets += 1;
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    let mut others = Vec::new();
    for _ in 0..250 {
        let s = step(&mut px4, 0.0, false, &mut others);
        let fields = [
            s.xacc,
            s.yacc,
            s.zacc,
            s.xgyro,
            s.ygyro,
            s.zgyro,
            s.xmag,
            s.ymag,
            s.zmag,
            s.abs_pressure,
            s.diff_pressure,
            s.pressure_alt,
            s.temperature,
        ];
        assert!(fields.iter().all(|f| f.is_finite()), "{s:?}");
    }
    assert!(gps_fixes(&others) > 0);
    let stats = plant.stop().unwrap();
    assert_eq!((stats.params.sets, stats.params.refused), (sets, refused));
    assert_eq!(stats.px4().counters.non_finite_outputs, 0);
}

/// The ground station beside the ArduPilot JSON link (`--link ardupilot-json --gcs`): the
/// plant's telemetry arrives (HEARTBEAT of system 200 + instance, a fixed wing), a wind set
/// with PARAM_SET shows in the next JSON replies as the plane's pitot airspeed (at rest on
/// its gear, nose north and 8 deg up: an 8 m/s wind from the north reads 8 cos 8 deg =
/// 7.92 m/s along the probe), and manual control and arming are refused: ArduPilot flies.
#[test]
fn a_ground_station_beside_the_ardupilot_link_sets_the_wind_and_cannot_fly() {
    use mavlink::dialects::common::{COMMAND_LONG_DATA, MANUAL_CONTROL_DATA, MavCmd, MavType};
    use sixdof::link::LinkKind;
    use sixdof::link::ardupilot::ServoPacket;

    let instance = ports::instance();
    let mut gcs = Gcs::bind();
    let plant = link::spawn(RunConfig {
        instance,
        airframe: "plane".into(),
        link: LinkKind::ArduPilotJson,
        gcs: Some(gcs.addr()),
        status_line: false,
        ..RunConfig::default()
    })
    .expect("the plant starts");
    let heartbeat = gcs.receive_until(Duration::from_secs(3), |m| {
        matches!(m, MavMessage::HEARTBEAT(_))
    });
    let Some(MavMessage::HEARTBEAT(h)) = heartbeat.last() else {
        panic!("no HEARTBEAT: {heartbeat:?}")
    };
    assert_eq!(h.mavtype, MavType::MAV_TYPE_FIXED_WING);

    // ArduPlane: SERVO1 aileron, 2 elevator, 3 throttle, 4 rudder; 400 Hz frames
    let ap = UdpSocket::bind("127.0.0.1:0").unwrap();
    ap.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    let mut frame_count = 0;
    let mut airspeed = || {
        let mut b = Vec::new();
        ServoPacket::new(400, frame_count, &[1500, 1500, 1000, 1500]).encode(&mut b);
        frame_count += 1;
        ap.send_to(&b, plant.endpoints.px4_local).unwrap();
        let mut buf = [0u8; 4096];
        let (n, _) = ap.recv_from(&mut buf).expect("a JSON reply");
        let reply = std::str::from_utf8(&buf[..n]).expect("ASCII");
        let i = reply.find("\"airspeed\":").expect("the plane has a pitot") + 11;
        let end = i + reply[i..].find('}').unwrap();
        reply[i..end].parse::<f64>().expect("a number")
    };
    for _ in 0..10 {
        assert!(airspeed() < 0.01, "still air");
    }
    gcs.set_ok(id(instance), "SIM_WIND_SPD", 8.0);
    let mut v = 0.0;
    for _ in 0..40 {
        v = airspeed();
    }
    assert!((v - 7.92).abs() < 0.1, "pitot airspeed in the wind: {v}");

    let mut out = Vec::new();
    for m in [
        MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
            z: 1000,
            target: id(instance),
            ..MANUAL_CONTROL_DATA::DEFAULT
        }),
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            param1: 1.0,
            target_system: id(instance),
            ..COMMAND_LONG_DATA::DEFAULT
        }),
    ] {
        out.clear();
        gcs.encoder.encode(&m, &mut out);
        gcs.socket.send_to(&out, gcs.plant.unwrap()).unwrap();
    }
    gcs.receive_until(Duration::from_secs(2), |m| {
        matches!(m, MavMessage::COMMAND_ACK(_))
    });
    let stats = plant.stop().unwrap();
    assert_eq!(stats.gcs.refused_while_px4, 2, "{:?}", stats.gcs);
    assert_eq!(stats.gcs.manual_controls, 0);
    assert_eq!(
        stats.free_run_steps, 0,
        "nobody but ArduPilot steps the world"
    );
    assert_eq!(stats.params.sets, 1);
    assert_eq!(stats.ardupilot().counters.frames, 50);
}
