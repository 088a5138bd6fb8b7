//! The Earth: geodesy (WGS-84), gravity and rotation, behind one type the equations of
//! motion can use without caring which model is chosen.
//!
//! May use: [`crate::frames`] and [`crate::units`]; nothing above physics.
//!
//! * [`Earth::Flat`]: the SITL default. Frame E is the local NED tangent plane at the home
//!   point; the plane does not rotate. Latitude, longitude and altitude are computed from it
//!   for output through WGS-84 (ECEF of home + the NED offset). Gravity is WGS-84 normal
//!   gravity at the home latitude, varying with altitude, or a constant.
//! * [`Earth::Wgs84`]: frame E is ECEF, gravity is the J2 gravitational field and the frame
//!   rotates at the Earth rate (or not, for the non-rotating NESC variants).
//! * [`Earth::Round`]: frame E is Earth-centred, Earth-fixed on a sphere, gravity inverse
//!   square (NESC check cases 4 and 5), rotating or not ([`round`]).

pub mod flat;
pub mod round;
pub mod wgs84;

use crate::frames::{Quat, Vec3};
use serde::Deserialize;

pub use flat::FlatEarth;
pub use round::RoundEarth;
pub use wgs84::Wgs84Earth;

/// Geodetic position on the WGS-84 ellipsoid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geodetic {
    pub lat_rad: f64,
    pub lon_rad: f64,
    /// Height above the WGS-84 ellipsoid, m (the CSV column `alt_ellipsoid_m`; no geoid is
    /// modelled, so there is no height above mean sea level).
    pub alt_m: f64,
}

impl Geodetic {
    pub fn from_degrees(lat_deg: f64, lon_deg: f64, alt_m: f64) -> Self {
        Geodetic {
            lat_rad: lat_deg.to_radians(),
            lon_rad: lon_deg.to_radians(),
            alt_m,
        }
    }
}

/// How gravity is modelled on the flat Earth.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlatGravity {
    /// WGS-84 normal gravity (Somigliana) at the home latitude with the free-air altitude
    /// correction: what an accelerometer at rest reads there.
    #[default]
    Normal,
    /// The standard value g0 = 9.80665 m/s^2 everywhere.
    Constant,
}

/// What the Earth-centred models share: frame E is Earth-centred, Earth-fixed, the home
/// point and its local NED frame, and whether the frame rotates at the WGS-84 Earth rate.
#[derive(Clone, Debug)]
pub struct EarthFixed {
    home: Geodetic,
    home_e: Vec3,
    ned_from_e_home: Quat,
    rotating: bool,
}

impl EarthFixed {
    /// `home_e` is the home's position in frame E, `ned_from_e_home` the rotation E -> NED
    /// there.
    pub fn new(home: Geodetic, home_e: Vec3, ned_from_e_home: Quat, rotating: bool) -> Self {
        EarthFixed {
            home,
            home_e,
            ned_from_e_home,
            rotating,
        }
    }

    pub fn home(&self) -> Geodetic {
        self.home
    }

    /// Earth rate about the polar axis (WGS-84's value), or zero when not rotating.
    pub fn omega_ie_e(&self) -> Vec3 {
        if self.rotating {
            Vec3::new(0.0, 0.0, wgs84::OMEGA_E)
        } else {
            Vec3::zeros()
        }
    }

    /// Position relative to home in the home's NED frame, m.
    pub fn ned_from_home(&self, r_e: &Vec3) -> Vec3 {
        self.ned_from_e_home * (r_e - self.home_e)
    }
}

/// Earth model as written in a scenario's `[environment.earth]` table.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum EarthConfig {
    Flat {
        #[serde(default)]
        gravity: FlatGravity,
    },
    Wgs84 {
        /// Earth rotation on (ECEF propagation with Coriolis and centrifugal terms) or off.
        #[serde(default = "yes")]
        rotation: bool,
    },
    /// A sphere with inverse-square gravity (NESC check cases 4 and 5).
    Round {
        /// Earth rotation on or off, as for `wgs84`.
        #[serde(default = "yes")]
        rotation: bool,
        /// Radius of the sphere, m (default the WGS-84 authalic radius, 6,371,007.181 m).
        #[serde(default = "authalic")]
        radius_m: f64,
    },
}

fn authalic() -> f64 {
    round::AUTHALIC_RADIUS_M
}

fn yes() -> bool {
    true
}

impl Default for EarthConfig {
    fn default() -> Self {
        EarthConfig::Flat {
            gravity: FlatGravity::Normal,
        }
    }
}

/// The Earth model of a run.
#[derive(Clone, Debug)]
pub enum Earth {
    Flat(FlatEarth),
    Wgs84(Wgs84Earth),
    Round(RoundEarth),
}

impl Earth {
    pub fn new(cfg: &EarthConfig, home: Geodetic) -> Self {
        match *cfg {
            EarthConfig::Flat { gravity } => Earth::Flat(FlatEarth::new(home, gravity)),
            EarthConfig::Wgs84 { rotation } => Earth::Wgs84(Wgs84Earth::new(home, rotation)),
            EarthConfig::Round { rotation, radius_m } => {
                Earth::Round(RoundEarth::new(home, rotation, radius_m))
            }
        }
    }

    /// Gravitational acceleration at `r_e`, in frame E, m/s^2. (For the flat Earth this is
    /// normal gravity, which already includes the centrifugal part.)
    #[inline]
    pub fn gravity_e(&self, r_e: &Vec3) -> Vec3 {
        match self {
            Earth::Flat(f) => f.gravity_ned(r_e),
            Earth::Wgs84(_) => wgs84::gravity_j2(r_e),
            Earth::Round(_) => round::gravity_inverse_square(r_e),
        }
    }

    /// Rotation rate of frame E relative to inertial space, in frame E, rad/s.
    #[inline]
    pub fn omega_ie_e(&self) -> Vec3 {
        match self {
            Earth::Flat(_) => Vec3::zeros(),
            Earth::Wgs84(w) => w.omega_ie_e(),
            Earth::Round(w) => w.frame().omega_ie_e(),
        }
    }

    /// Geodetic position of a point of frame E.
    pub fn geodetic(&self, r_e: &Vec3) -> Geodetic {
        match self {
            Earth::Flat(f) => f.geodetic(r_e),
            Earth::Wgs84(_) => wgs84::ecef_to_geodetic(r_e),
            Earth::Round(w) => round::geocentric(r_e, w.radius_m()),
        }
    }

    /// Height above the ellipsoid of a point of frame E, m (cheaper than [`Earth::geodetic`]
    /// on the flat Earth, where it is `home_alt - down`).
    #[inline]
    pub fn altitude(&self, r_e: &Vec3) -> f64 {
        match self {
            Earth::Flat(f) => f.home().alt_m - r_e.z,
            Earth::Wgs84(_) => wgs84::ecef_to_geodetic(r_e).alt_m,
            Earth::Round(w) => r_e.norm() - w.radius_m(),
        }
    }

    /// Position in frame E of a geodetic point.
    pub fn position_e(&self, g: &Geodetic) -> Vec3 {
        match self {
            Earth::Flat(f) => f.ned_of(g),
            Earth::Wgs84(_) => wgs84::geodetic_to_ecef(g),
            Earth::Round(w) => round::position_e(g, w.radius_m()),
        }
    }

    /// Rotation E -> local NED at the point `r_e` (identity on the flat Earth).
    pub fn ned_from_e(&self, r_e: &Vec3) -> Quat {
        match self {
            Earth::Flat(_) => Quat::identity(),
            Earth::Wgs84(_) => wgs84::ned_from_ecef(&wgs84::ecef_to_geodetic(r_e)),
            Earth::Round(w) => wgs84::ned_from_ecef(&round::geocentric(r_e, w.radius_m())),
        }
    }

    /// The geodetic home point (origin of the local NED frame).
    pub fn home(&self) -> Geodetic {
        match self {
            Earth::Flat(f) => f.home(),
            Earth::Wgs84(w) => w.home(),
            Earth::Round(w) => w.frame().home(),
        }
    }

    /// Position relative to home in the home's NED frame, m.
    pub fn ned_from_home(&self, r_e: &Vec3) -> Vec3 {
        match self {
            Earth::Flat(_) => *r_e,
            Earth::Wgs84(w) => w.ned_from_home(r_e),
            Earth::Round(w) => w.frame().ned_from_home(r_e),
        }
    }

    /// Earth-centred, Earth-fixed position of a point of frame E, m (on the flat Earth, the
    /// WGS-84 ECEF of its geodetic position; on the round Earth, frame E itself).
    pub fn ecef(&self, r_e: &Vec3) -> Vec3 {
        match self {
            Earth::Flat(f) => wgs84::geodetic_to_ecef(&f.geodetic(r_e)),
            Earth::Wgs84(_) | Earth::Round(_) => *r_e,
        }
    }
}
