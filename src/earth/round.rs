//! A round (spherical) Earth with inverse-square gravity: the planet of NESC atmospheric
//! check cases 4 and 5 (NASA/TM-2015-218675), rotating or not.
//!
//! May use: [`crate::frames`] and the rest of [`crate::earth`] (the WGS-84 constants and
//! NED frame); nothing above physics.
//!
//! Frame E is Earth-centred, Earth-fixed (x through latitude 0, longitude 0, z through the
//! north pole), as for WGS-84. On a sphere the geocentric and geodetic latitudes are the same
//! angle, so [`Geodetic`] here holds the geocentric latitude, the longitude and the height
//! above the sphere `|r| - R`. Gravitation is `g = -GM r / |r|^3` (no J2, no centrifugal
//! part: the equations of motion add the frame's rotation themselves).
//!
//! The radius is the WGS-84 authalic radius (the sphere of the ellipsoid's area), 6,371,007.181
//! m (NIMA TR8350.2, 3rd ed., table 3.5): the NESC sims start cases 4 and 5 at an inertial
//! x of 20,932,254.53 ft = 6,380,151.181 m, 30,000 ft above it.

use super::wgs84::{GM, ned_from_ecef};
use super::{EarthFixed, Geodetic};
use crate::frames::{Vec3, planar_norm};

/// WGS-84 authalic radius, m.
pub const AUTHALIC_RADIUS_M: f64 = 6_371_007.181;

/// Position in frame E of a point at geocentric latitude, longitude and height above the
/// sphere of radius `radius_m`.
pub fn position_e(g: &Geodetic, radius_m: f64) -> Vec3 {
    let (sl, cl) = g.lat_rad.sin_cos();
    let (so, co) = g.lon_rad.sin_cos();
    (radius_m + g.alt_m) * Vec3::new(cl * co, cl * so, sl)
}

/// Geocentric latitude, longitude and height above the sphere of a point of frame E.
pub fn geocentric(r: &Vec3, radius_m: f64) -> Geodetic {
    let horizontal = planar_norm(r.x, r.y);
    Geodetic {
        lat_rad: r.z.atan2(horizontal),
        lon_rad: r.y.atan2(r.x),
        alt_m: r.norm() - radius_m,
    }
}

/// Inverse-square gravitation at `r` (frame E), m/s^2.
#[inline]
pub fn gravity_inverse_square(r: &Vec3) -> Vec3 {
    let rn = r.norm();
    -GM / (rn * rn * rn) * r
}

/// The round Earth of a run.
#[derive(Clone, Debug)]
pub struct RoundEarth {
    frame: EarthFixed,
    radius_m: f64,
}

impl RoundEarth {
    pub fn new(home: Geodetic, rotating: bool, radius_m: f64) -> Self {
        RoundEarth {
            frame: EarthFixed::new(
                home,
                position_e(&home, radius_m),
                ned_from_ecef(&home),
                rotating,
            ),
            radius_m,
        }
    }

    pub fn radius_m(&self) -> f64 {
        self.radius_m
    }

    /// The frame's home, rotation and local NED.
    pub fn frame(&self) -> &EarthFixed {
        &self.frame
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The NESC case 4 and 5 start (lat 0, lon 0, 30,000 ft): x = 20,932,254.5305 ft in the
    /// sims' output (Atmos_04 sim 04), and local gravity 32.1263120705 ft/s^2 there.
    #[test]
    fn nesc_round_earth_start_position_and_gravity() {
        let g = Geodetic::from_degrees(0.0, 0.0, 9144.0);
        let r = position_e(&g, AUTHALIC_RADIUS_M);
        assert!((r.x - 20_932_254.530_5 * 0.3048).abs() < 1e-3, "{}", r.x);
        let g_ftps2 = gravity_inverse_square(&r).norm() / 0.3048;
        assert!((g_ftps2 - 32.126_312_070_5).abs() < 1e-8, "{g_ftps2}");
    }

    #[test]
    fn geocentric_round_trip() {
        for &(lat, lon, h) in &[
            (0.0, 0.0, 9144.0),
            (45.0, -120.0, 10.0),
            (-89.0, 179.0, 0.0),
        ] {
            let g = Geodetic::from_degrees(lat, lon, h);
            let back = geocentric(&position_e(&g, AUTHALIC_RADIUS_M), AUTHALIC_RADIUS_M);
            assert!((back.lat_rad - g.lat_rad).abs() < 1e-14);
            assert!((back.lon_rad - g.lon_rad).abs() < 1e-14);
            assert!((back.alt_m - h).abs() < 1e-8);
        }
    }
}
