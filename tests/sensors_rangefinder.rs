//! The rangefinder (src/sensors/rangefinder.rs): the slant distance along its beam to the
//! ground plane, `d = h / cos theta`, checked against the closed form of the 3-2-1 Euler
//! direction cosines (Stevens & Lewis, *Aircraft Control and Simulation*, eq. 1.3-20: the
//! third row of the body -> NED matrix is `[-sin th, sin ph cos th, cos ph cos th]`); no
//! return past its range, tilted past its limit or pointing up; its rate, noise and seed;
//! and what the links make of it: PX4's DISTANCE_SENSOR over a real socket (the fields
//! PX4's `SimulatorMavlink::publish_distance_topic` reads) and ArduPilot's `rng_1`.
//!
//! Link tests take their own `--instance` from `common::ports`, hence their own ports.

mod common;

use common::ports;
use common::px4::{FakePx4, actuators};
use common::px4_plant::{config, start};
use common::sensor_fixtures::{DT, level_at_rest, mean, std_dev};
use mavlink::dialects::common::{
    DISTANCE_SENSOR_DATA, MavDistanceSensor, MavMessage, MavSensorOrientation,
};
use sixdof::frames::quat_from_euler;
use sixdof::link::ardupilot::ServoPacket;
use sixdof::link::{LinkKind, RunConfig};
use sixdof::sensors::{
    Rangefinder, RangefinderConfig, RangefinderReading, Sensors, SensorsConfig, TrueState,
};
use std::net::UdpSocket;
use std::time::Duration;

/// A rangefinder below and ahead of the CG, so the lever arm enters the height.
const POSITION: [f64; 3] = [0.1, -0.05, 0.05];

fn noiseless() -> RangefinderConfig {
    RangefinderConfig {
        noise_sigma_m: 0.0,
        position_b_m: POSITION,
        ..RangefinderConfig::default()
    }
}

/// The CG `height` m above the ground, at roll `phi` and pitch `theta` (deg).
fn state(t: f64, height: f64, phi_deg: f64, theta_deg: f64) -> TrueState {
    TrueState {
        attitude: quat_from_euler(phi_deg.to_radians(), theta_deg.to_radians(), 0.7),
        height_agl_m: height,
        ..level_at_rest(t)
    }
}

/// `h / cos theta` from the Euler closed form: the sensor's depth below the CG is the third
/// DCM row times its position, the beam (body +z) is `cos ph cos th` from the vertical.
fn expected_distance(height: f64, phi_deg: f64, theta_deg: f64) -> f64 {
    let (ph, th) = (phi_deg.to_radians(), theta_deg.to_radians());
    let row = [-th.sin(), ph.sin() * th.cos(), ph.cos() * th.cos()];
    let depth: f64 = row.iter().zip(POSITION).map(|(r, p)| r * p).sum();
    (height - depth) / (ph.cos() * th.cos())
}

const GEOMETRIES: [(f64, f64, f64); 8] = [
    (0.5, 0.0, 0.0),
    (2.0, 10.0, 0.0),
    (5.0, 0.0, -25.0),
    (10.0, 30.0, 15.0),
    (20.0, -40.0, 20.0),
    (20.0, 5.0, 50.0),
    (1.0, -60.0, 0.0),
    (3.0, 20.0, -20.0),
];

/// Without noise the reading is the geometry: exactly, to rounding (1e-12 relative).
#[test]
fn without_noise_the_distance_is_the_slant_range_to_the_ground_plane() {
    let rf = Rangefinder::new(&noiseless(), 1);
    for (h, phi, theta) in GEOMETRIES {
        let d = rf
            .true_reading(&state(0.0, h, phi, theta))
            .distance_m()
            .unwrap_or_else(|| panic!("a return at h {h}, roll {phi}, pitch {theta}"));
        let e = expected_distance(h, phi, theta);
        assert!(
            (d / e - 1.0).abs() < 1e-12,
            "h {h} {phi} {theta}: {d} vs {e}"
        );
    }
}

/// The sampled distance scatters about the geometry with the configured sigma (0.02 m,
/// models/lidar/model.sdf): over 200 samples (10 s at 20 Hz) its mean within 4 sigma of the
/// mean (4 x 0.02 / sqrt(200) = 5.7 mm; a Gaussian mean strays that far with probability
/// 6e-5) and its standard deviation within 15 % (3 of its 5 % relative sd, 1/sqrt(2 x 200)).
#[test]
fn with_noise_the_distance_scatters_about_the_geometry_with_its_sigma() {
    let cfg = SensorsConfig {
        rangefinder: Some(RangefinderConfig {
            position_b_m: POSITION,
            ..RangefinderConfig::default()
        }),
        ..SensorsConfig::default()
    };
    let sigma = 0.02;
    for (k, (h, phi, theta)) in GEOMETRIES.into_iter().enumerate() {
        let r =
            common::sensor_fixtures::run(&cfg, 20 + k as u64, 10.0, |t| state(t, h, phi, theta));
        let d: Vec<f64> = r
            .iter()
            .filter_map(|s| s.rangefinder.filter(|x| x.updated))
            .map(|x| x.value.distance_m().expect("a return"))
            .collect();
        assert_eq!(d.len(), 200, "10 s at 20 Hz");
        let e = expected_distance(h, phi, theta);
        let bound = 4.0 * sigma / (d.len() as f64).sqrt();
        assert!(
            (mean(&d) - e).abs() < bound,
            "h {h}: mean {} vs {e}",
            mean(&d)
        );
        assert!(
            (std_dev(&d) / sigma - 1.0).abs() < 0.15,
            "sd {}",
            std_dev(&d)
        );
    }
}

/// Past `max_range_m` (35 m) there is no return; just inside it there is.
#[test]
fn past_its_maximum_range_there_is_no_return() {
    let rf = Rangefinder::new(&noiseless(), 1);
    let far = state(0.0, 35.2, 0.0, 0.0);
    assert_eq!(rf.true_reading(&far), RangefinderReading::NoReturn);
    let near = state(0.0, 34.9, 0.0, 0.0);
    assert!(rf.true_reading(&near).distance_m().is_some());
    // the slant range counts, not the height: 30 m at 40 deg of roll is 39 m along the beam
    let tilted = state(0.0, 30.0, 40.0, 0.0);
    assert_eq!(rf.true_reading(&tilted), RangefinderReading::NoReturn);
}

/// Nearer than `min_range_m` (0.2 m), the sensor below the ground included, it is too close.
#[test]
fn below_its_minimum_range_it_is_too_close() {
    let rf = Rangefinder::new(&noiseless(), 1);
    // 0.15 m CG height, 0.05 m lever arm down: 0.10 m
    assert_eq!(
        rf.true_reading(&state(0.0, 0.15, 0.0, 0.0)),
        RangefinderReading::TooClose
    );
    // the CG 3 cm up: the sensor 2 cm below the ground
    assert_eq!(
        rf.true_reading(&state(0.0, 0.03, 0.0, 0.0)),
        RangefinderReading::TooClose
    );
    assert!(
        rf.true_reading(&state(0.0, 0.26, 0.0, 0.0))
            .distance_m()
            .is_some()
    );
}

/// Tilted past `max_tilt_deg` from the vertical there is no return; inside it the slant
/// range is reported.
#[test]
fn beyond_its_maximum_tilt_there_is_no_return() {
    let cfg = RangefinderConfig {
        max_tilt_deg: 30.0,
        ..noiseless()
    };
    let rf = Rangefinder::new(&cfg, 1);
    assert_eq!(
        rf.true_reading(&state(0.0, 5.0, 31.0, 0.0)),
        RangefinderReading::NoReturn
    );
    assert_eq!(
        rf.true_reading(&state(0.0, 5.0, 0.0, -31.0)),
        RangefinderReading::NoReturn
    );
    // roll 20, pitch 20: the beam is acos(cos 20 cos 20) = 28.0 deg from the vertical
    let d = rf.true_reading(&state(0.0, 5.0, 20.0, 20.0)).distance_m();
    assert!((d.expect("a return") / expected_distance(5.0, 20.0, 20.0) - 1.0).abs() < 1e-12);
}

/// Inverted, or with the beam level, it points at no ground: no return.
#[test]
fn inverted_or_level_it_sees_no_ground() {
    let rf = Rangefinder::new(&noiseless(), 1);
    for (phi, theta) in [(180.0, 0.0), (0.0, 180.0), (120.0, 10.0), (90.0, 0.0)] {
        assert_eq!(
            rf.true_reading(&state(0.0, 5.0, phi, theta)),
            RangefinderReading::NoReturn,
            "roll {phi} pitch {theta}"
        );
    }
    // an upward beam (beam_b = -z) on a level vehicle
    let up = Rangefinder::new(
        &RangefinderConfig {
            beam_b: [0.0, 0.0, -1.0],
            ..noiseless()
        },
        1,
    );
    assert_eq!(
        up.true_reading(&state(0.0, 5.0, 0.0, 0.0)),
        RangefinderReading::NoReturn
    );
}

/// A NaN state is no return, never a NaN distance.
#[test]
fn a_nan_state_is_no_return() {
    let rf = Rangefinder::new(&noiseless(), 1);
    assert_eq!(
        rf.true_reading(&state(0.0, f64::NAN, 0.0, 0.0)),
        RangefinderReading::NoReturn
    );
    assert_eq!(
        rf.true_reading(&state(0.0, 5.0, f64::NAN, 0.0)),
        RangefinderReading::NoReturn
    );
}

/// 20 Hz on 250 Hz steps: 200 samples in 10 s, each 12 or 13 steps after the last (the
/// step nearest each 50 ms, noise::Schedule), 50 ms apart on average.
#[test]
fn it_samples_at_its_rate() {
    let cfg = SensorsConfig {
        rangefinder: Some(RangefinderConfig::default()),
        ..SensorsConfig::default()
    };
    let r = common::sensor_fixtures::run(&cfg, 3, 10.0, |t| state(t, 5.0, 0.0, 0.0));
    let times: Vec<f64> = r
        .iter()
        .filter(|s| s.rangefinder.is_some_and(|x| x.updated))
        .map(|s| s.time_s)
        .collect();
    assert_eq!(times.len(), 200);
    for w in times.windows(2) {
        let steps = ((w[1] - w[0]) / DT).round();
        assert!(steps == 12.0 || steps == 13.0, "{w:?}");
    }
    let span = times.last().unwrap() - times[0];
    assert!((span / 199.0 - 0.05).abs() < DT / 199.0, "{span}");
}

/// The same seed gives the same readings bit for bit; another seed other noise.
#[test]
fn its_noise_is_a_function_of_the_seed() {
    let cfg = SensorsConfig {
        rangefinder: Some(RangefinderConfig::default()),
        ..SensorsConfig::default()
    };
    let distances = |seed: u64| -> Vec<u64> {
        let mut sensors = Sensors::new(&cfg, seed, DT).unwrap();
        (0..1000)
            .filter_map(|k| {
                let r = sensors.step(&state(k as f64 * DT, 5.0, 3.0, 0.0));
                r.rangefinder
                    .filter(|x| x.updated)
                    .and_then(|x| x.value.distance_m())
                    .map(f64::to_bits)
            })
            .collect()
    };
    assert_eq!(distances(7), distances(7));
    assert_ne!(distances(7), distances(8));
    assert_eq!(distances(7).len(), 80, "4 s at 20 Hz");
}

/// An airframe without `[sensors.rangefinder]` has no rangefinder readings.
#[test]
fn without_the_table_there_is_no_rangefinder() {
    let r = common::sensor_fixtures::run(&SensorsConfig::default(), 1, 0.2, level_at_rest);
    assert!(r.iter().all(|s| s.rangefinder.is_none()));
}

// ------------------------------------------------------------------------------------------
// The links

/// A world file: quadx_rangefinder 10 m above PX4's home, level, held until armed.
fn airborne_world(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("sixdof-rng-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(
        &path,
        "[initial]\nlat_deg = 47.397742\nlon_deg = 8.545594\nalt_m = 498.0\nhome_alt_m = 488.0\n\
         on_ground = false\nairspeed_mps = 0.0\neuler_deg = [0.0, 0.0, 0.0]\n",
    )
    .unwrap();
    path
}

/// The sensor's height held 10 m up: the CG's 10 m less quadx_rangefinder's lever arm
/// (airframes/quadx_rangefinder.toml, 0.05088 m below the CG).
const HELD_RANGE_M: f64 = 10.0 - 0.05088;

/// `steps` freewheeling steps from a fresh PX4 connection, disarmed: the DISTANCE_SENSOR
/// messages, each with the time of the HIL_SENSOR that closes its step.
fn distance_sensors(cfg: RunConfig, steps: usize) -> Vec<(DISTANCE_SENSOR_DATA, u64)> {
    let plant = start(cfg);
    let mut px4 = FakePx4::connect(plant.endpoints.px4_local);
    let mut out = Vec::new();
    for _ in 0..steps {
        let mut others = Vec::new();
        let s = px4.sensor(&mut others);
        for m in others {
            if let MavMessage::DISTANCE_SENSOR(d) = m {
                out.push((d, s.time_usec));
            }
        }
        px4.send(&actuators(s.time_usec, 0.0, false));
    }
    plant.stop().unwrap();
    out
}

/// What PX4's `publish_distance_topic` reads, for quadx_rangefinder 10 m up: a downward
/// laser (PITCH_270, MAV_DISTANCE_SENSOR_LASER, id 0), min 20 cm and max 3500 cm, covariance
/// (2 cm)^2 = 4 cm^2, 3 deg fields of view, the quaternion that turns body x down (-90 deg
/// of pitch), signal quality 100, the distance in cm within 4 sigma + rounding (8.5 cm) of
/// the held 994.9 cm, 20 messages a second stamped with their step's time.
#[test]
fn the_px4_link_sends_distance_sensor_with_the_fields_px4_reads() {
    let msgs = distance_sensors(
        RunConfig {
            airframe: "quadx_rangefinder".into(),
            world: Some(airborne_world("px4.toml")),
            ..config(ports::instance())
        },
        250,
    );
    assert!((19..=21).contains(&msgs.len()), "{} in 1 s", msgs.len());
    let h = std::f32::consts::FRAC_1_SQRT_2;
    for (d, t_us) in &msgs {
        assert_eq!(
            d.orientation,
            MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_270
        );
        assert_eq!(d.mavtype, MavDistanceSensor::MAV_DISTANCE_SENSOR_LASER);
        assert_eq!((d.id, d.min_distance, d.max_distance), (0, 20, 3500));
        assert_eq!(d.covariance, 4);
        assert_eq!(d.signal_quality, 100);
        assert!((d.horizontal_fov - 3f32.to_radians()).abs() < 1e-6);
        assert_eq!(d.horizontal_fov, d.vertical_fov);
        let q = d.quaternion;
        assert!(
            (q[0] - h).abs() < 1e-6 && (q[2] + h).abs() < 1e-6 && q[1] == 0.0 && q[3] == 0.0,
            "{q:?}"
        );
        assert_eq!(d.time_boot_ms as u64, t_us / 1000);
        let cm = d.current_distance as f64;
        assert!((cm - 100.0 * HELD_RANGE_M).abs() < 8.5, "{cm} cm");
    }
}

/// On its skids the lidar is below the ground plane: the link sends what PX4's drivers send
/// without a return (`PX4Rangefinder::update`: a distance outside min..max, signal quality 0
/// in uORB, i.e. 1 on MAVLink), at the same rate, so EKF2 sees a sensor that keeps
/// reporting (its on-ground fallback needs that).
#[test]
fn without_a_return_the_px4_link_reports_an_invalid_distance_at_the_same_rate() {
    let msgs = distance_sensors(
        RunConfig {
            airframe: "quadx_rangefinder".into(),
            ..config(ports::instance())
        },
        250,
    );
    assert!((19..=21).contains(&msgs.len()), "{} in 1 s", msgs.len());
    for (d, _) in &msgs {
        assert_eq!(d.signal_quality, 1, "invalid signal");
        assert!(
            d.current_distance < d.min_distance,
            "{}",
            d.current_distance
        );
    }
}

/// quadx has no rangefinder: no DISTANCE_SENSOR at all.
#[test]
fn the_px4_link_sends_no_distance_sensor_for_an_airframe_without_a_rangefinder() {
    assert!(distance_sensors(config(ports::instance()), 250).is_empty());
}

/// ArduPilot's JSON reply carries `rng_1`, m: the true range of the held quadx_rangefinder
/// (ArduPilot gets truth; SIM_JSON.cpp passes `rng_1` on to `AP_RangeFinder_SITL` as it is),
/// to 1e-9 m.
#[test]
fn the_ardupilot_reply_carries_rng_1_in_metres() {
    let instance = ports::instance();
    let cfg = RunConfig {
        airframe: "quadx_rangefinder".into(),
        link: LinkKind::ArduPilotJson,
        world: Some(airborne_world("ap.toml")),
        status_line: false,
        instance,
        ..RunConfig::default()
    };
    let plant = start(cfg);
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let mut packet = Vec::new();
    ServoPacket::new(400, 0, &[0; 16]).encode(&mut packet);
    socket
        .send_to(&packet, ("127.0.0.1", 9002 + 10 * instance))
        .unwrap();
    let mut buf = [0u8; 4096];
    let n = socket.recv(&mut buf).expect("a reply");
    plant.stop().unwrap();
    let text = std::str::from_utf8(&buf[..n]).unwrap();
    let json: serde_json::Value = serde_json::from_str(text.trim()).expect("one JSON object");
    let rng = json["rng_1"]
        .as_f64()
        .unwrap_or_else(|| panic!("rng_1 in {text}"));
    assert!((rng - HELD_RANGE_M).abs() < 1e-9, "{rng}");
}
