//! Magnetometer: the main geomagnetic field of the World Magnetic Model at the vehicle and the
//! simulation date, in body axes, gauss.
//!
//! May use: [`crate::config`], [`crate::earth`], [`crate::frames`], [`crate::units`] and
//! the rest of [`crate::sensors`]; nothing above physics.
//!
//! * Field: WMM2025 (WMM2020 for dates in 2020-2024) through the `world_magnetic_model` crate
//!   (NOAA/BGS WMM2025 Technical Report, doi:10.25923/prbc-s316): north, east, down
//!   components `X, Y, Z` at the geodetic position, rotated into the body:
//!   `B_b = q^-1 * (X, Y, Z)`. The model is evaluated at the first sample and again only when
//!   the vehicle has moved more than `wmm_recompute_distance_m` from where it was last
//!   evaluated (the field changes by < 0.03 nT/m near the ground, so 100 m is < 3 nT = 3e-5
//!   gauss, a hundredth of the sample noise). The crate computes in f32 with no allocation.
//!   Height enters as height above the ellipsoid; the crate accepts -1 km to 850 km and the
//!   height is clamped to that range. A NaN position keeps the last field.
//! * Errors: `m = S B_b + h + b(t) + n`, soft-iron matrix `S`, hard-iron offset `h`, Gauss-Markov
//!   bias `b(t)`, white noise `n` from the noise density at the sample rate.
//!
//! Defaults: PX4-SITL_gazebo-classic `include/gazebo_magnetometer_plugin.h`: 100 Hz, noise
//! density 0.4e-3 gauss/sqrt(Hz), random walk 6.4e-6 gauss/s/sqrt(Hz) ("gauss * sqrt(hz)"),
//! bias correlation time 600 s. (That plugin takes its field from PX4's WMM tables; here the
//! field is the full WMM, which PX4 compares with its tables.)

use super::noise::{NoisyTriad, STREAM_MAG, Schedule, stream_rng, white_sigma};
use super::{TrueState, check_finite, check_non_negative, check_positive};
use crate::config::ValidationError;
use crate::earth::Geodetic;
use crate::frames::Vec3;
use crate::units::TESLA_PER_GAUSS;
use nalgebra::Matrix3;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use world_magnetic_model::GeomagneticField;
use world_magnetic_model::time::{Date, Month};
use world_magnetic_model::uom::si::angle::degree;
use world_magnetic_model::uom::si::f32::{Angle, Length};
use world_magnetic_model::uom::si::length::meter;
use world_magnetic_model::uom::si::magnetic_flux_density::nanotesla;

/// The date of the simulation when none is given (ISO 8601).
pub const DEFAULT_WMM_DATE: &str = "2026-06-01";

/// `[sensors.mag]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MagConfig {
    /// Sample rate, Hz. Default 100 (gazebo_magnetometer_plugin.h `kDefaultPubRate`).
    pub rate_hz: f64,
    /// White-noise density, gauss/sqrt(Hz). Default 0.4e-3 (`kDefaultNoiseDensity`).
    pub noise_density_gauss_per_rthz: f64,
    /// Bias random walk, gauss/s/sqrt(Hz). Default 6.4e-6 (`kDefaultRandomWalk`).
    pub bias_random_walk_gauss_per_s_per_rthz: f64,
    /// Bias correlation time, s (`inf`: pure random walk). Default 600
    /// (`kDefaultBiasCorrelationTime`).
    pub bias_correlation_time_s: f64,
    /// Hard-iron offset, body axes, gauss. Default 0.
    pub hard_iron_gauss: [f64; 3],
    /// Soft-iron matrix, rows (`[[1,0,0],[0,1,0],[0,0,1]]` = none). Default identity.
    pub soft_iron: [[f64; 3]; 3],
    /// Date of the simulation for the WMM, "YYYY-MM-DD". Default 2026-06-01.
    pub wmm_date: String,
    /// Re-evaluate the WMM when the vehicle has moved this far, m. Default 100.
    pub wmm_recompute_distance_m: f64,
}

impl Default for MagConfig {
    fn default() -> Self {
        MagConfig {
            rate_hz: 100.0,
            noise_density_gauss_per_rthz: 0.4e-3,
            bias_random_walk_gauss_per_s_per_rthz: 6.4e-6,
            bias_correlation_time_s: 600.0,
            hard_iron_gauss: [0.0; 3],
            soft_iron: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            wmm_date: DEFAULT_WMM_DATE.to_string(),
            wmm_recompute_distance_m: 100.0,
        }
    }
}

impl MagConfig {
    pub fn validate(&self, path: &str) -> Result<(), ValidationError> {
        check_positive(&format!("{path}.rate_hz"), self.rate_hz)?;
        check_non_negative(
            &format!("{path}.noise_density_gauss_per_rthz"),
            self.noise_density_gauss_per_rthz,
        )?;
        check_non_negative(
            &format!("{path}.bias_random_walk_gauss_per_s_per_rthz"),
            self.bias_random_walk_gauss_per_s_per_rthz,
        )?;
        super::imu::check_correlation_time(
            &format!("{path}.bias_correlation_time_s"),
            self.bias_correlation_time_s,
        )?;
        for (i, v) in self.hard_iron_gauss.iter().enumerate() {
            check_finite(&format!("{path}.hard_iron_gauss[{i}]"), *v)?;
        }
        for (i, row) in self.soft_iron.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                check_finite(&format!("{path}.soft_iron[{i}][{j}]"), *v)?;
            }
        }
        check_non_negative(
            &format!("{path}.wmm_recompute_distance_m"),
            self.wmm_recompute_distance_m,
        )?;
        let key = format!("{path}.wmm_date");
        let date = parse_date(&self.wmm_date).map_err(|m| ValidationError::new(&key, m))?;
        // the bundled models cover a fixed range of dates: try one evaluation
        wmm_field_ned_gauss(&Geodetic::from_degrees(0.0, 0.0, 0.0), date)
            .map_err(|e| ValidationError::new(&key, format!("{}: {e}", self.wmm_date)))?;
        Ok(())
    }

    /// The parsed WMM date (falls back to [`DEFAULT_WMM_DATE`] if it does not parse; validate
    /// first to get an error instead).
    pub fn date(&self) -> Date {
        parse_date(&self.wmm_date)
            .or_else(|_| parse_date(DEFAULT_WMM_DATE))
            .unwrap_or(Date::MIN)
    }
}

/// Parse an ISO 8601 calendar date "YYYY-MM-DD".
pub fn parse_date(text: &str) -> Result<Date, String> {
    let bad = || format!("expected a date \"YYYY-MM-DD\", got {text:?}");
    let mut parts = text.trim().split('-');
    let (Some(y), Some(m), Some(d), None) =
        (parts.next(), parts.next(), parts.next(), parts.next())
    else {
        return Err(bad());
    };
    let y: i32 = y.parse().map_err(|_| bad())?;
    let m: u8 = m.parse().map_err(|_| bad())?;
    let d: u8 = d.parse().map_err(|_| bad())?;
    let month = Month::try_from(m).map_err(|_| bad())?;
    Date::from_calendar_date(y, month, d).map_err(|e| format!("{text:?}: {e}"))
}

/// The WMM main field at a geodetic point and date, north-east-down, gauss.
///
/// Latitude is clamped to +-90 deg, longitude wrapped into [-180, 180), height clamped to the
/// model's -1 km .. 850 km. Errors (date outside the bundled models, NaN position) are the
/// crate's.
pub fn wmm_field_ned_gauss(
    pos: &Geodetic,
    date: Date,
) -> Result<Vec3, world_magnetic_model::Error> {
    let lat = pos.lat_rad.to_degrees().clamp(-90.0, 90.0);
    let lon = (pos.lon_rad.to_degrees() + 180.0).rem_euclid(360.0) - 180.0;
    let h = pos.alt_m.clamp(-1000.0, 850_000.0);
    let f = GeomagneticField::new(
        Length::new::<meter>(h as f32),
        Angle::new::<degree>(lat as f32),
        Angle::new::<degree>(lon as f32),
        date,
    )?;
    let gauss_per_nt = 1e-9 / TESLA_PER_GAUSS;
    Ok(Vec3::new(
        f.x().get::<nanotesla>() as f64,
        f.y().get::<nanotesla>() as f64,
        f.z().get::<nanotesla>() as f64,
    ) * gauss_per_nt)
}

/// One magnetometer sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MagReading {
    /// Magnetic field, body FRD, T.
    pub field_b_t: Vec3,
}

/// The magnetometer model of a run.
#[derive(Clone, Debug)]
pub struct Mag {
    schedule: Schedule,
    date: Date,
    recompute_distance_m: f64,
    /// Field NED and where it was evaluated; None before the first successful evaluation.
    field: Option<(Vec3, Geodetic)>,
    soft_iron: Matrix3<f64>,
    hard_iron: Vec3,
    triad: NoisyTriad,
    rng: ChaCha8Rng,
}

impl Mag {
    pub fn new(cfg: &MagConfig, seed: u64, dt_s: f64) -> Self {
        let rate = cfg.rate_hz.min(1.0 / dt_s);
        let mut rng = stream_rng(seed, STREAM_MAG);
        let s = &cfg.soft_iron;
        let triad = NoisyTriad::new(
            white_sigma(cfg.noise_density_gauss_per_rthz, rate),
            cfg.bias_random_walk_gauss_per_s_per_rthz,
            cfg.bias_correlation_time_s,
            0.0,
            [0.0; 3],
            f64::INFINITY,
            1.0 / rate,
            &mut rng,
        );
        Mag {
            schedule: Schedule::new(cfg.rate_hz),
            date: cfg.date(),
            recompute_distance_m: cfg.wmm_recompute_distance_m,
            field: None,
            #[rustfmt::skip]
            soft_iron: Matrix3::new(
                s[0][0], s[0][1], s[0][2],
                s[1][0], s[1][1], s[1][2],
                s[2][0], s[2][1], s[2][2],
            ),
            hard_iron: Vec3::from(cfg.hard_iron_gauss),
            triad,
            rng,
        }
    }

    /// The WMM field (NED, gauss) at `pos`, re-evaluated only when `pos` is far enough from the
    /// last evaluation point. Zero if the model could never be evaluated.
    pub fn field_ned_gauss(&mut self, pos: &Geodetic) -> Vec3 {
        let stale = match &self.field {
            None => true,
            Some((_, at)) => approx_distance_m(at, pos) > self.recompute_distance_m,
        };
        if stale && let Ok(b) = wmm_field_ned_gauss(pos, self.date) {
            self.field = Some((b, *pos));
        }
        self.field.map(|(b, _)| b).unwrap_or_else(Vec3::zeros)
    }

    /// The error-free field in body axes, gauss.
    pub fn true_field_b_gauss(&mut self, s: &TrueState) -> Vec3 {
        let b_ned = self.field_ned_gauss(&s.position);
        s.attitude.inverse_transform_vector(&b_ned)
    }

    /// A sample if one is due at this step.
    pub fn sample(&mut self, s: &TrueState, dt_s: f64) -> Option<MagReading> {
        if !self.schedule.due(s.time_s, dt_s) {
            return None;
        }
        let b = self.soft_iron * self.true_field_b_gauss(s) + self.hard_iron;
        Some(MagReading {
            field_b_t: self.triad.measure(&b, &mut self.rng) * TESLA_PER_GAUSS,
        })
    }
}

/// Distance between two geodetic points on a sphere of the mean Earth radius, flat
/// approximation (good to < 1 % below 100 km, which is all the recompute test needs). NaN if
/// either point is NaN (then no recompute happens).
fn approx_distance_m(a: &Geodetic, b: &Geodetic) -> f64 {
    const R: f64 = 6_371_000.0;
    let dn = (b.lat_rad - a.lat_rad) * R;
    let dlon = (b.lon_rad - a.lon_rad + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
        - std::f64::consts::PI;
    let de = dlon * R * a.lat_rad.cos();
    let du = b.alt_m - a.alt_m;
    (dn * dn + de * de + du * du).sqrt()
}
