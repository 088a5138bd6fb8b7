//! WGS-84 ellipsoid (NIMA TR8350.2): geodetic <-> ECEF, the local NED frame, J2 gravity and
//! normal gravity.
//!
//! May use: [`crate::frames`] and the rest of [`crate::earth`]; nothing above physics.

use super::Geodetic;
use crate::frames::{Quat, Vec3, planar_norm};
use nalgebra::{Matrix3, Rotation3};

/// Semi-major axis, m.
pub const A: f64 = 6_378_137.0;
/// Flattening.
pub const F: f64 = 1.0 / 298.257_223_563;
/// Semi-minor axis, m.
pub const B: f64 = A * (1.0 - F);
/// First eccentricity squared.
pub const E2: f64 = F * (2.0 - F);
/// Second eccentricity squared.
pub const EP2: f64 = E2 / (1.0 - E2);
/// Earth's gravitational constant (with atmosphere), m^3/s^2.
pub const GM: f64 = 3.986_004_418e14;
/// Second zonal harmonic (unnormalised), the value JSBSim and the NESC check cases use.
pub const J2: f64 = 1.082_629_82e-3;
/// Earth rotation rate, rad/s.
pub const OMEGA_E: f64 = 7.292_115e-5;

/// ECEF position of a geodetic point.
pub fn geodetic_to_ecef(g: &Geodetic) -> Vec3 {
    let (sl, cl) = g.lat_rad.sin_cos();
    let (so, co) = g.lon_rad.sin_cos();
    let n = A / (1.0 - E2 * sl * sl).sqrt();
    Vec3::new(
        (n + g.alt_m) * cl * co,
        (n + g.alt_m) * cl * so,
        (n * (1.0 - E2) + g.alt_m) * sl,
    )
}

/// Geodetic position of an ECEF point: Bowring's method (Bowring 1976, Survey Review 23),
/// three iterations on the parametric latitude (sub-nanometre near the Earth's surface), and
/// the height from h = p cos(lat) + z sin(lat) - a sqrt(1 - e^2 sin^2 lat), which is well
/// conditioned at every latitude, poles included.
///
/// The iteration carries each angle as its sine and cosine, not as the angle: Bowring's
/// tan(lat) = (z + e'^2 b sin^3 beta) / (p - e^2 a cos^3 beta) and tan(beta) = (1 - f)
/// tan(lat) give the next pair by normalising the numerator and denominator, so the
/// latitude needs one arctangent at the end instead of one in each step, and no sine or
/// cosine is evaluated. (Normalising keeps the pole, p = 0, and the equator exact: the
/// pairs are (1, 0) and (0, 1) there.)
pub fn ecef_to_geodetic(r: &Vec3) -> Geodetic {
    let p = planar_norm(r.x, r.y);
    let lon = r.y.atan2(r.x);
    // the centre of the Earth: no direction; latitude 0 as atan2(0, 0) gives it
    let (mut sb, mut cb) = unit_pair(r.z, (1.0 - F) * p).unwrap_or((0.0, 1.0));
    let (mut num, mut den) = (0.0, 1.0);
    let (mut sl, mut cl) = (0.0, 1.0);
    for _ in 0..3 {
        num = r.z + EP2 * B * sb * sb * sb;
        den = p - E2 * A * cb * cb * cb;
        (sl, cl) = unit_pair(num, den).unwrap_or((0.0, 1.0));
        (sb, cb) = unit_pair((1.0 - F) * sl, cl).unwrap_or((0.0, 1.0));
    }
    let alt = p * cl + r.z * sl - A * (1.0 - E2 * sl * sl).sqrt();
    Geodetic {
        lat_rad: num.atan2(den),
        lon_rad: lon,
        alt_m: alt,
    }
}

/// The sine and cosine of the angle atan2(y, x); None for (0, 0).
#[inline]
fn unit_pair(y: f64, x: f64) -> Option<(f64, f64)> {
    let n = planar_norm(y, x);
    (n > 0.0).then(|| (y / n, x / n))
}

/// Rotation ECEF -> local NED at a geodetic point.
pub fn ned_from_ecef(g: &Geodetic) -> Quat {
    let (sl, cl) = g.lat_rad.sin_cos();
    let (so, co) = g.lon_rad.sin_cos();
    #[rustfmt::skip]
    let m = Matrix3::new(
        -sl * co, -sl * so, cl,
        -so,       co,      0.0,
        -cl * co, -cl * so, -sl,
    );
    Quat::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// Gravitational acceleration (no centrifugal part) of the J2 field at an ECEF point, m/s^2.
///
/// Standard zonal-harmonic expansion to J2 (e.g. Vallado, *Fundamentals of Astrodynamics*,
/// eq. 8-30), with s = z/r the sine of the geocentric latitude:
/// `g = -GM/r^2 [ (1 + 3/2 J2 (a/r)^2 (1 - 5 s^2)) r/|r| + 3 J2 (a/r)^2 s z_hat ]`.
#[inline]
pub fn gravity_j2(r: &Vec3) -> Vec3 {
    let rn = r.norm();
    let s = r.z / rn;
    let ar2 = (A / rn) * (A / rn);
    let radial = 1.0 + 1.5 * J2 * ar2 * (1.0 - 5.0 * s * s);
    let gm_r2 = GM / (rn * rn);
    -gm_r2 * (r / rn * radial + Vec3::new(0.0, 0.0, 3.0 * J2 * ar2 * s))
}

/// WGS-84 normal gravity magnitude (includes the centrifugal part) at a geodetic latitude and
/// height: Somigliana's formula with the second-order free-air correction (TR8350.2 eq. 4-1
/// and 4-3).
pub fn normal_gravity(lat_rad: f64, alt_m: f64) -> f64 {
    NormalGravity::at_latitude(lat_rad).at_height(alt_m)
}

/// [`normal_gravity`] at one latitude, its latitude terms computed once: Somigliana's
/// `g0 = gamma_e (1 + k s^2) / sqrt(1 - e^2 s^2)` (s = sin lat) and the free-air factor
/// `c = 1 + f + m - 2 f s^2`, so that `g(h) = g0 (1 - 2 c h / a + 3 h^2 / a^2)`
/// (TR8350.2 eq. 4-1 and 4-3), the same operations as [`normal_gravity`] in the same
/// order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalGravity {
    g0: f64,
    c: f64,
}

impl NormalGravity {
    /// The latitude terms at `lat_rad`.
    pub fn at_latitude(lat_rad: f64) -> Self {
        const GAMMA_E: f64 = 9.780_325_335_9;
        const K: f64 = 0.001_931_852_652_41;
        const M: f64 = 0.003_449_786_506_84;
        let s2 = lat_rad.sin().powi(2);
        NormalGravity {
            g0: GAMMA_E * (1.0 + K * s2) / (1.0 - E2 * s2).sqrt(),
            c: 1.0 + F + M - 2.0 * F * s2,
        }
    }

    /// Normal gravity at the height `alt_m` above the ellipsoid, m/s^2.
    #[inline]
    pub fn at_height(&self, alt_m: f64) -> f64 {
        self.g0 * (1.0 - 2.0 / A * self.c * alt_m + 3.0 * alt_m * alt_m / (A * A))
    }
}

/// The WGS-84 Earth model: frame E = ECEF.
#[derive(Clone, Debug)]
pub struct Wgs84Earth {
    frame: super::EarthFixed,
}

impl Wgs84Earth {
    pub fn new(home: Geodetic, rotating: bool) -> Self {
        Wgs84Earth {
            frame: super::EarthFixed::new(
                home,
                geodetic_to_ecef(&home),
                ned_from_ecef(&home),
                rotating,
            ),
        }
    }

    pub fn home(&self) -> Geodetic {
        self.frame.home()
    }

    pub fn omega_ie_e(&self) -> Vec3 {
        self.frame.omega_ie_e()
    }

    pub fn ned_from_home(&self, r_e: &Vec3) -> Vec3 {
        self.frame.ned_from_home(r_e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geodetic_round_trip_is_sub_micrometre() {
        for &(lat, lon, h) in &[
            (0.0, 0.0, 9144.0),
            (47.397742, 8.545594, 488.0),
            (-89.9999, 120.0, 100.0),
            (90.0, 0.0, -50.0),
            (-33.9, -151.2, 20_000.0),
        ] {
            let g = Geodetic::from_degrees(lat, lon, h);
            let back = ecef_to_geodetic(&geodetic_to_ecef(&g));
            assert!((back.lat_rad - g.lat_rad).abs() < 1e-12, "lat at {lat}");
            assert!(
                (back.alt_m - h).abs() < 1e-6,
                "alt at {lat}: {}",
                back.alt_m
            );
        }
    }

    #[test]
    fn ned_axes_at_the_equator_and_prime_meridian() {
        let q = ned_from_ecef(&Geodetic::from_degrees(0.0, 0.0, 0.0));
        // ECEF +x points up (= -down), +z points north
        assert!((q * Vec3::x() - Vec3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        assert!((q * Vec3::z() - Vec3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn j2_gravity_matches_jsbsim_at_30000_ft_over_the_equator() {
        // dropped_sphere_nesc06.csv, t = 0: gravity_mps2 = 9.78607215812 (JSBSim 1.3.3)
        let r = geodetic_to_ecef(&Geodetic::from_degrees(0.0, 0.0, 9144.0));
        assert!((gravity_j2(&r).norm() - 9.786_072_158_12).abs() < 1e-9);
    }

    #[test]
    fn normal_gravity_at_equator_and_pole() {
        // TR8350.2: gamma_e = 9.7803253359, gamma_p = 9.8321849378
        assert!((normal_gravity(0.0, 0.0) - 9.780_325_335_9).abs() < 1e-9);
        assert!((normal_gravity(std::f64::consts::FRAC_PI_2, 0.0) - 9.832_184_937_8).abs() < 1e-8);
    }
}
