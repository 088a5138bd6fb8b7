//! Flat Earth: a non-rotating NED tangent plane at the home point.
//!
//! May use: [`crate::frames`], [`crate::units`] and the rest of [`crate::earth`]; nothing
//! above physics.

use super::{FlatGravity, Geodetic, wgs84};
use crate::frames::{Quat, Vec3};

/// The flat-Earth model. Frame E is NED at home; geodetic output goes through WGS-84.
#[derive(Clone, Debug)]
pub struct FlatEarth {
    home: Geodetic,
    home_ecef: Vec3,
    ned_from_ecef: Quat,
    gravity: FlatGravity,
    /// Normal gravity at home's latitude (used with [`FlatGravity::Normal`]).
    normal: wgs84::NormalGravity,
}

impl FlatEarth {
    pub fn new(home: Geodetic, gravity: FlatGravity) -> Self {
        FlatEarth {
            home,
            home_ecef: wgs84::geodetic_to_ecef(&home),
            ned_from_ecef: wgs84::ned_from_ecef(&home),
            gravity,
            normal: wgs84::NormalGravity::at_latitude(home.lat_rad),
        }
    }

    pub fn home(&self) -> Geodetic {
        self.home
    }

    /// Gravity straight down the local vertical; its magnitude depends on altitude.
    #[inline]
    pub fn gravity_ned(&self, r_ned: &Vec3) -> Vec3 {
        let g = match self.gravity {
            FlatGravity::Constant => crate::units::G0_MPS2,
            FlatGravity::Normal => self.normal.at_height(self.home.alt_m - r_ned.z),
        };
        Vec3::new(0.0, 0.0, g)
    }

    /// Geodetic position of a NED offset from home.
    ///
    /// Latitude and longitude are those of the tangent-plane point (north, east, 0) mapped
    /// through ECEF (exact WGS-84); altitude is `home_alt - down`, so that level flight over
    /// the flat Earth is level flight for the GPS and barometer too (the tangent plane rises
    /// d^2 / 2R above the ellipsoid, 8 cm at 1 km, which a flat-Earth model ignores).
    pub fn geodetic(&self, r_ned: &Vec3) -> Geodetic {
        let horizontal = Vec3::new(r_ned.x, r_ned.y, 0.0);
        let ecef = self.home_ecef + self.ned_from_ecef.inverse_transform_vector(&horizontal);
        let g = wgs84::ecef_to_geodetic(&ecef);
        Geodetic {
            alt_m: self.home.alt_m - r_ned.z,
            ..g
        }
    }

    /// NED offset from home of a geodetic point (the inverse of [`FlatEarth::geodetic`]).
    pub fn ned_of(&self, g: &Geodetic) -> Vec3 {
        let on_home_height = Geodetic {
            alt_m: self.home.alt_m,
            ..*g
        };
        let ned = self.ned_from_ecef * (wgs84::geodetic_to_ecef(&on_home_height) - self.home_ecef);
        Vec3::new(ned.x, ned.y, self.home.alt_m - g.alt_m)
    }
}
