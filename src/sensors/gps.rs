//! GPS receiver: WGS-84 position, NED velocity, accuracy estimates and fix status, as
//! MAVLink HIL_GPS carries them.
//!
//! May use: [`crate::config`], [`crate::earth`], [`crate::frames`] and the rest of
//! [`crate::sensors`]; nothing above physics.
//!
//! * Samples at `rate_hz`, each computed from the true state at its sample time and released
//!   `latency_s` later (a fixed-size delay line built once; no allocation per step).
//! * Position error per axis (north, east, down): a first-order Gauss-Markov drift of
//!   stationary standard deviation `*_drift_sigma_m` and correlation time
//!   `drift_correlation_time_s`, started from its stationary distribution, plus white noise
//!   `*_noise_sigma_m`. The reported accuracies are the 1-sigma of that error per axis, as
//!   PX4's EKF2 reads them: `eph = sqrt(h_noise^2 + h_drift^2)`, `epv` likewise (metres here;
//!   HIL_GPS carries cm). PX4 needs eph < 3 m and epv < 5 m (EKF2_REQ_EPH / EKF2_REQ_EPV).
//! * Velocity: the antenna velocity plus white noise. Course over ground `atan2(v_e, v_n)` in
//!   [0, 360) deg (meaningless at rest, as on a real receiver).
//! * Antenna lever arm `r`: position `+ q r`, velocity `+ q (omega x r)`.
//! * Fix-loss windows `[start_s, end_s)` (simulation time of the sample): fix type 1
//!   (GPS_FIX_TYPE_NO_FIX), `outage_satellites` satellites, eph = epv = 99.99 m, and the position
//!   and velocity of the last good fix (zeros if there was none). Messages keep coming.
//! * Altitude: `Geodetic::alt_m` is used as MSL altitude (the crate does not model the geoid).
//!
//! Sources of the defaults: rate 10 Hz (ours, between the peers: Gazebo-classic `models/gps/gps.sdf` uses
//! 5 Hz, jMAVSim `Simulator.java` 20 Hz); latency 0.01 s, the GPS delay PX4's EKF compensates in
//! SITL (`SENS_GPS0_DELAY 10` in PX4's `px4-rc.mavlinksim`; PX4 stamps HIL_GPS on arrival, so
//! any extra latency is uncompensated: Gazebo's 0.12 s `gps_delay_` showed as a 120 ms lag
//! and a 1.7 m position error in a real PX4 plane flight);
//! drift correlation time 60 s (gazebo_gps_plugin.h `gps_corellation_time_`); drift sigmas
//! 0.3 m / 0.4 m (the final eph/epv of jMAVSim `SimpleSensors.java`, `ephLow`/`epvLow`);
//! 10 satellites and a 3D fix (gazebo_mavlink_interface.cpp). The white position noise
//! (0.1 m / 0.2 m) and velocity noise (0.05 m/s / 0.1 m/s, the u-blox M8 class) are ours:
//! Gazebo's `gpsXYNoiseDensity` etc. act per physics step as `density * sqrt(dt)`, i.e.
//! sub-millimetre, and carry no usable level.

use super::noise::{GaussMarkov, STREAM_GPS, Schedule, standard_normal, stream_rng};
use super::{TrueState, check_finite, check_non_negative, check_positive};
use crate::config::ValidationError;
use crate::earth::wgs84;
use crate::frames::Vec3;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// Accuracy reported without a fix, m (HIL_GPS eph/epv 9999 cm).
pub const NO_FIX_ACCURACY_M: f64 = 99.99;
/// MAVLink GPS_FIX_TYPE_NO_FIX.
pub const FIX_TYPE_NO_FIX: u8 = 1;

/// A window of fix loss, simulation time `[start_s, end_s)`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GpsOutage {
    pub start_s: f64,
    pub end_s: f64,
}

/// `[sensors.gps]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GpsConfig {
    /// Sample rate, Hz. Default 10.
    pub rate_hz: f64,
    /// Delay from sample to report, s. Default 0.01: what PX4 SITL compensates
    /// (`SENS_GPS0_DELAY` = 10 ms, px4-rc.mavlinksim). Raise it together with PX4's
    /// `SENS_GPS0_DELAY` to study a slower receiver.
    pub latency_s: f64,
    /// Antenna position from the CG, body FRD, m. Default at the CG.
    pub position_b_m: [f64; 3],
    /// White position noise per sample, north and east each, m. Default 0.1.
    pub horizontal_noise_sigma_m: f64,
    /// White position noise per sample, down, m. Default 0.2.
    pub vertical_noise_sigma_m: f64,
    /// Stationary sigma of the Gauss-Markov position drift, north and east each, m. Default 0.3.
    pub horizontal_drift_sigma_m: f64,
    /// Stationary sigma of the Gauss-Markov position drift, down, m. Default 0.4.
    pub vertical_drift_sigma_m: f64,
    /// Correlation time of the drift, s. Default 60 (gazebo_gps_plugin.h).
    pub drift_correlation_time_s: f64,
    /// White velocity noise, north and east each, m/s. Default 0.05.
    pub velocity_horizontal_noise_sigma_mps: f64,
    /// White velocity noise, down, m/s. Default 0.1.
    pub velocity_vertical_noise_sigma_mps: f64,
    /// Satellites visible with a fix. Default 10 (gazebo_mavlink_interface.cpp).
    pub satellites: u8,
    /// MAVLink GPS_FIX_TYPE with a fix (3 = 3D). Default 3.
    pub fix_type: u8,
    /// Satellites visible during a fix loss. Default 3.
    pub outage_satellites: u8,
    /// Fix-loss windows. Default none.
    pub outages: Vec<GpsOutage>,
}

impl Default for GpsConfig {
    fn default() -> Self {
        GpsConfig {
            rate_hz: 10.0,
            latency_s: 0.01,
            position_b_m: [0.0; 3],
            horizontal_noise_sigma_m: 0.1,
            vertical_noise_sigma_m: 0.2,
            horizontal_drift_sigma_m: 0.3,
            vertical_drift_sigma_m: 0.4,
            drift_correlation_time_s: 60.0,
            velocity_horizontal_noise_sigma_mps: 0.05,
            velocity_vertical_noise_sigma_mps: 0.1,
            satellites: 10,
            fix_type: 3,
            outage_satellites: 3,
            outages: Vec::new(),
        }
    }
}

impl GpsConfig {
    pub fn validate(&self, path: &str) -> Result<(), ValidationError> {
        check_positive(&format!("{path}.rate_hz"), self.rate_hz)?;
        check_non_negative(&format!("{path}.latency_s"), self.latency_s)?;
        if !self.latency_s.is_finite() {
            return Err(ValidationError::new(
                format!("{path}.latency_s"),
                "must be finite",
            ));
        }
        for (i, v) in self.position_b_m.iter().enumerate() {
            check_finite(&format!("{path}.position_b_m[{i}]"), *v)?;
        }
        for (key, v) in [
            ("horizontal_noise_sigma_m", self.horizontal_noise_sigma_m),
            ("vertical_noise_sigma_m", self.vertical_noise_sigma_m),
            ("horizontal_drift_sigma_m", self.horizontal_drift_sigma_m),
            ("vertical_drift_sigma_m", self.vertical_drift_sigma_m),
            (
                "velocity_horizontal_noise_sigma_mps",
                self.velocity_horizontal_noise_sigma_mps,
            ),
            (
                "velocity_vertical_noise_sigma_mps",
                self.velocity_vertical_noise_sigma_mps,
            ),
        ] {
            check_non_negative(&format!("{path}.{key}"), v)?;
            check_finite(&format!("{path}.{key}"), v)?;
        }
        check_positive(
            &format!("{path}.drift_correlation_time_s"),
            self.drift_correlation_time_s,
        )?;
        if self.fix_type > 8 {
            return Err(ValidationError::new(
                format!("{path}.fix_type"),
                format!(
                    "must be a MAVLink GPS_FIX_TYPE (0..=8), got {}",
                    self.fix_type
                ),
            ));
        }
        for (i, o) in self.outages.iter().enumerate() {
            let key = format!("{path}.outages[{i}]");
            check_finite(&format!("{key}.start_s"), o.start_s)?;
            check_finite(&format!("{key}.end_s"), o.end_s)?;
            if o.end_s <= o.start_s {
                return Err(ValidationError::new(
                    format!("{key}.end_s"),
                    format!("must be after start_s = {}, got {}", o.start_s, o.end_s),
                ));
            }
        }
        Ok(())
    }
}

/// One GPS report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpsReading {
    /// Simulation time at which this report was sampled (it is released `latency_s` later), s;
    /// 0 in the placeholder before the first report.
    pub sample_time_s: f64,
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// Altitude above mean sea level, m.
    pub alt_msl_m: f64,
    /// Velocity over ground, NED, m/s.
    pub vel_ned_mps: Vec3,
    pub ground_speed_mps: f64,
    /// Course over ground, [0, 360) deg.
    pub course_deg: f64,
    /// Horizontal accuracy (1 sigma per axis), m.
    pub eph_m: f64,
    /// Vertical accuracy (1 sigma), m.
    pub epv_m: f64,
    pub satellites: u8,
    /// MAVLink GPS_FIX_TYPE.
    pub fix_type: u8,
}

impl Default for GpsReading {
    /// No receiver output yet: GPS_FIX_TYPE_NO_GPS.
    fn default() -> Self {
        GpsReading {
            sample_time_s: 0.0,
            lat_deg: 0.0,
            lon_deg: 0.0,
            alt_msl_m: 0.0,
            vel_ned_mps: Vec3::zeros(),
            ground_speed_mps: 0.0,
            course_deg: 0.0,
            eph_m: NO_FIX_ACCURACY_M,
            epv_m: NO_FIX_ACCURACY_M,
            satellites: 0,
            fix_type: 0,
        }
    }
}

/// The GPS model of a run.
#[derive(Clone, Debug)]
pub struct Gps {
    schedule: Schedule,
    latency_s: f64,
    position_b: Vec3,
    sigma_pos: Vec3,
    sigma_drift: Vec3,
    sigma_vel: Vec3,
    drift: [GaussMarkov; 3],
    drift_started: bool,
    eph_m: f64,
    epv_m: f64,
    satellites: u8,
    fix_type: u8,
    outage_satellites: u8,
    outages: Vec<GpsOutage>,
    last_good: Option<GpsReading>,
    /// Delay line: fixed capacity, `len` entries from `head`.
    line: Vec<GpsReading>,
    head: usize,
    len: usize,
    rng: ChaCha8Rng,
}

impl Gps {
    pub fn new(cfg: &GpsConfig, seed: u64, dt_s: f64) -> Self {
        let interval = (1.0 / cfg.rate_hz).max(dt_s);
        let tau = cfg.drift_correlation_time_s;
        let sigma_drift = Vec3::new(
            cfg.horizontal_drift_sigma_m,
            cfg.horizontal_drift_sigma_m,
            cfg.vertical_drift_sigma_m,
        );
        let capacity = if cfg.latency_s.is_finite() && interval.is_finite() {
            ((cfg.latency_s / interval).ceil().max(0.0) as usize)
                .saturating_add(2)
                .min(100_000)
        } else {
            2
        };
        Gps {
            schedule: Schedule::new(cfg.rate_hz),
            latency_s: cfg.latency_s,
            position_b: Vec3::from(cfg.position_b_m),
            sigma_pos: Vec3::new(
                cfg.horizontal_noise_sigma_m,
                cfg.horizontal_noise_sigma_m,
                cfg.vertical_noise_sigma_m,
            ),
            sigma_drift,
            sigma_vel: Vec3::new(
                cfg.velocity_horizontal_noise_sigma_mps,
                cfg.velocity_horizontal_noise_sigma_mps,
                cfg.velocity_vertical_noise_sigma_mps,
            ),
            drift: [
                GaussMarkov::from_stationary_sigma(sigma_drift.x, tau, interval),
                GaussMarkov::from_stationary_sigma(sigma_drift.y, tau, interval),
                GaussMarkov::from_stationary_sigma(sigma_drift.z, tau, interval),
            ],
            drift_started: false,
            eph_m: cfg
                .horizontal_noise_sigma_m
                .hypot(cfg.horizontal_drift_sigma_m),
            epv_m: cfg.vertical_noise_sigma_m.hypot(cfg.vertical_drift_sigma_m),
            satellites: cfg.satellites,
            fix_type: cfg.fix_type,
            outage_satellites: cfg.outage_satellites,
            outages: cfg.outages.clone(),
            last_good: None,
            line: vec![GpsReading::default(); capacity],
            head: 0,
            len: 0,
            rng: stream_rng(seed, STREAM_GPS),
        }
    }

    /// Horizontal position noise, 1 sigma per axis, m.
    pub fn horizontal_noise_sigma_m(&self) -> f64 {
        self.sigma_pos.x
    }

    /// Replace the horizontal position noise, 1 sigma per axis, m (negative or NaN reads 0);
    /// the reported horizontal accuracy follows.
    pub fn set_horizontal_noise_sigma_m(&mut self, sigma_m: f64) {
        let s = if sigma_m > 0.0 && sigma_m.is_finite() {
            sigma_m
        } else {
            0.0
        };
        self.sigma_pos.x = s;
        self.sigma_pos.y = s;
        self.eph_m = s.hypot(self.sigma_drift.x);
    }

    /// Horizontal and vertical accuracy reported with a fix, m.
    pub fn accuracy_m(&self) -> (f64, f64) {
        (self.eph_m, self.epv_m)
    }

    fn in_outage(&self, t_s: f64) -> bool {
        self.outages
            .iter()
            .any(|o| t_s >= o.start_s && t_s < o.end_s)
    }

    /// The report sampled now (before the delay line).
    fn measure(&mut self, s: &TrueState) -> GpsReading {
        // same number of draws in every case: drift (3), position (3), velocity (3)
        let mut drift = Vec3::zeros();
        for i in 0..3 {
            if self.drift_started {
                drift[i] = self.drift[i].step(&mut self.rng);
            } else {
                self.drift[i].start_stationary(self.sigma_drift[i], &mut self.rng);
                drift[i] = self.drift[i].value;
            }
        }
        self.drift_started = true;
        let mut white = Vec3::zeros();
        for i in 0..3 {
            white[i] = self.sigma_pos[i] * standard_normal(&mut self.rng);
        }
        let mut vel_noise = Vec3::zeros();
        for i in 0..3 {
            vel_noise[i] = self.sigma_vel[i] * standard_normal(&mut self.rng);
        }

        let offset_ned = s.attitude * self.position_b + drift + white;
        let v = s.velocity_ned + s.attitude * s.omega_b.cross(&self.position_b) + vel_noise;

        if self.in_outage(s.time_s) {
            let held = self.last_good.unwrap_or_default();
            return GpsReading {
                sample_time_s: s.time_s,
                eph_m: NO_FIX_ACCURACY_M,
                epv_m: NO_FIX_ACCURACY_M,
                satellites: self.outage_satellites,
                fix_type: FIX_TYPE_NO_FIX,
                ..held
            };
        }

        // small NED offset -> geodetic (meridian and prime-vertical radii of curvature)
        let (sl, cl) = s.position.lat_rad.sin_cos();
        let w = (1.0 - wgs84::E2 * sl * sl).sqrt();
        let m = wgs84::A * (1.0 - wgs84::E2) / (w * w * w);
        let n = wgs84::A / w;
        let h = s.position.alt_m;
        let lat = s.position.lat_rad + offset_ned.x / (m + h);
        let lon = s.position.lon_rad + offset_ned.y / ((n + h) * cl);
        let lon_deg = (lon.to_degrees() + 180.0).rem_euclid(360.0) - 180.0;
        let course = v.y.atan2(v.x).to_degrees();
        let reading = GpsReading {
            sample_time_s: s.time_s,
            lat_deg: lat.to_degrees(),
            lon_deg,
            alt_msl_m: h - offset_ned.z,
            vel_ned_mps: v,
            ground_speed_mps: v.x.hypot(v.y),
            course_deg: if course < 0.0 { course + 360.0 } else { course },
            eph_m: self.eph_m,
            epv_m: self.epv_m,
            satellites: self.satellites,
            fix_type: self.fix_type,
        };
        self.last_good = Some(reading);
        reading
    }

    fn push(&mut self, r: GpsReading) {
        let cap = self.line.len();
        if self.len == cap {
            // full (cannot happen with the capacity chosen in new): drop the oldest
            self.head = (self.head + 1) % cap;
            self.len -= 1;
        }
        self.line[(self.head + self.len) % cap] = r;
        self.len += 1;
    }

    /// Sample if due, then release the newest report whose latency has elapsed, if any.
    pub fn step(&mut self, s: &TrueState, dt_s: f64) -> Option<GpsReading> {
        if self.schedule.due(s.time_s, dt_s) {
            let r = self.measure(s);
            self.push(r);
        }
        let horizon = s.time_s + 0.5 * dt_s;
        let mut out = None;
        while self.len > 0 {
            let front = self.line[self.head];
            if front.sample_time_s + self.latency_s <= horizon {
                out = Some(front);
                self.head = (self.head + 1) % self.line.len();
                self.len -= 1;
            } else {
                break;
            }
        }
        out
    }
}
