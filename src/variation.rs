//! A vehicle varied from its airframe file: the `[vehicle]` table of a scenario or world
//! file, what a dispersed campaign changes run by run. Mass and inertia scaled, the CG moved,
//! the aerodynamic coefficients scaled; the airframe file itself is untouched.
//!
//! May use: [`crate::airframe`], [`crate::aero`], [`crate::config`] and [`crate::frames`];
//! nothing above physics.
//!
//! ```toml
//! [vehicle]
//! mass_scale = 1.08              # mass and inertia tensor x 1.08 (same mass distribution)
//! inertia_scale = 1.0            # the inertia tensor alone, on top of mass_scale
//! cg_offset_body_m = [0.02, 0.0, 0.0]   # the CG 2 cm forward of the airframe's
//! [vehicle.aero_scale]
//! CL = 0.95                      # every term of CL x 0.95 (rate terms included)
//! Cm = 1.1
//! ```
//!
//! - `mass_scale` multiplies the mass and the whole inertia tensor: a heavier vehicle of the
//!   same shape and mass distribution (I = int (|r|^2 E - r r^T) dm scales with dm).
//! - `inertia_scale` multiplies the tensor only (a mass distributed further out).
//! - `cg_offset_body_m` is where the CG moves, body FRD, from the airframe's CG. Every body
//!   position of an airframe file is measured from the CG, so each of them moves by the
//!   opposite: the aero reference point (its moment transfer `r x F`, the aero module's
//!   `moment_ref_m`), the propulsors, the ground contacts and the sensors. The inertia
//!   about the new CG is kept as given (the parallel-axis change m d^2 of a few cm is below
//!   the data's accuracy; a caller who wants it sets `inertia_scale`). A launcher's force
//!   still acts through the CG.
//! - `aero_scale` multiplies each aerodynamic coefficient's total (CL, CD, CY, Cl, Cm, Cn),
//!   the uncertainty factors of a Monte Carlo study of the aero database.
//!
//! Each key is checked (scales finite and within 0.1..10, each offset component finite and
//! within 1 m); an error names the key under `vehicle.`.

use crate::aero::AeroScale;
use crate::airframe::Vehicle;
use crate::config::ValidationError;
use crate::frames::Vec3;
use serde::Deserialize;

/// Smallest and largest scale a `[vehicle]` key accepts: an order of magnitude either way
/// is far past any dispersion and keeps a typo (15 for 1.5) out.
pub const SCALE_RANGE: (f64, f64) = (0.1, 10.0);

/// Largest CG offset component accepted, m: beyond the size of every shipped airframe's CG
/// envelope (a Cessna 172's is about 0.5 m long).
pub const MAX_CG_OFFSET_M: f64 = 1.0;

/// `[vehicle]` of a scenario or world file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleVariation {
    /// Mass and inertia tensor factor.
    #[serde(default = "one")]
    pub mass_scale: f64,
    /// Inertia tensor factor on top of `mass_scale`.
    #[serde(default = "one")]
    pub inertia_scale: f64,
    /// CG displacement from the airframe's CG, body FRD, m.
    #[serde(default)]
    pub cg_offset_body_m: [f64; 3],
    /// Aerodynamic coefficient factors.
    #[serde(default)]
    pub aero_scale: AeroScaleConfig,
}

/// `[vehicle.aero_scale]`: a factor on each aerodynamic coefficient, default 1.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AeroScaleConfig {
    #[serde(rename = "CL", default = "one")]
    pub cl: f64,
    #[serde(rename = "CD", default = "one")]
    pub cd: f64,
    #[serde(rename = "CY", default = "one")]
    pub cy: f64,
    #[serde(rename = "Cl", default = "one")]
    pub croll: f64,
    #[serde(rename = "Cm", default = "one")]
    pub cm: f64,
    #[serde(rename = "Cn", default = "one")]
    pub cn: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for AeroScaleConfig {
    fn default() -> Self {
        AeroScaleConfig {
            cl: 1.0,
            cd: 1.0,
            cy: 1.0,
            croll: 1.0,
            cm: 1.0,
            cn: 1.0,
        }
    }
}

impl Default for VehicleVariation {
    fn default() -> Self {
        VehicleVariation {
            mass_scale: 1.0,
            inertia_scale: 1.0,
            cg_offset_body_m: [0.0; 3],
            aero_scale: AeroScaleConfig::default(),
        }
    }
}

fn check_scale(key: &str, v: f64) -> Result<(), ValidationError> {
    let (lo, hi) = SCALE_RANGE;
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(ValidationError::new(
            format!("vehicle.{key}"),
            format!("must be a factor within {lo}..{hi} (got {v})"),
        ))
    }
}

impl VehicleVariation {
    /// True when it changes nothing (the airframe as its file gives it).
    pub fn is_identity(&self) -> bool {
        *self == VehicleVariation::default()
    }

    /// Check every key; errors name it under `vehicle.`.
    pub fn validate(&self) -> Result<(), ValidationError> {
        check_scale("mass_scale", self.mass_scale)?;
        check_scale("inertia_scale", self.inertia_scale)?;
        let a = &self.aero_scale;
        for (k, v) in [
            ("CL", a.cl),
            ("CD", a.cd),
            ("CY", a.cy),
            ("Cl", a.croll),
            ("Cm", a.cm),
            ("Cn", a.cn),
        ] {
            check_scale(&format!("aero_scale.{k}"), v)?;
        }
        for (i, v) in self.cg_offset_body_m.iter().enumerate() {
            if !(v.is_finite() && v.abs() <= MAX_CG_OFFSET_M) {
                return Err(ValidationError::new(
                    "vehicle.cg_offset_body_m",
                    format!(
                        "component {i} must be finite and within +-{MAX_CG_OFFSET_M} m \
                         (got {v})"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// `vehicle` varied (validated first). The identity returns an exact copy, so a file
    /// without `[vehicle]` flies bit for bit as before.
    pub fn apply(&self, vehicle: &Vehicle) -> Result<Vehicle, ValidationError> {
        self.validate()?;
        let mut v = vehicle.clone();
        if self.is_identity() {
            return Ok(v);
        }
        let k_inertia = self.mass_scale * self.inertia_scale;
        v.mass.mass_kg *= self.mass_scale;
        v.mass.inertia_kgm2 *= k_inertia;
        v.mass.inertia_inv /= k_inertia;
        let d = Vec3::from(self.cg_offset_body_m);
        if d != Vec3::zeros() {
            if let Some(aero) = &mut v.aero {
                aero.shift_origin(&d);
            }
            for p in &mut v.propulsors {
                p.position_b -= d;
            }
            if let Some(g) = &mut v.ground {
                for c in &mut g.contacts {
                    c.position_b -= d;
                }
            }
            v.sensors.shift_origin(&d);
        }
        let a = &self.aero_scale;
        if let Some(aero) = &mut v.aero {
            aero.set_scale(AeroScale {
                cl: a.cl,
                cd: a.cd,
                cy: a.cy,
                croll: a.croll,
                cm: a.cm,
                cn: a.cn,
            });
        }
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quadx() -> Vehicle {
        crate::airframe::resolve("quadx", std::path::Path::new(".")).unwrap()
    }

    /// The identity changes nothing: mass, inertia and positions are the airframe's.
    #[test]
    fn the_default_variation_is_the_airframe() {
        let q = quadx();
        let v = VehicleVariation::default().apply(&q).unwrap();
        assert_eq!(v.mass, q.mass);
        assert_eq!(v.propulsors[0].position_b, q.propulsors[0].position_b);
    }

    /// mass_scale 1.1 multiplies mass and tensor by 1.1 and the inverse tensor by 1/1.1
    /// (to rounding: 4 ulp of the products).
    #[test]
    fn mass_scale_scales_mass_and_inertia_together() {
        let q = quadx();
        let var = VehicleVariation {
            mass_scale: 1.1,
            ..Default::default()
        };
        let v = var.apply(&q).unwrap();
        assert_eq!(v.mass.mass_kg, q.mass.mass_kg * 1.1);
        let product = v.mass.inertia_kgm2 * v.mass.inertia_inv;
        assert!((product - nalgebra::Matrix3::identity()).norm() < 1e-14);
        assert!((v.mass.inertia_kgm2[(0, 0)] / q.mass.inertia_kgm2[(0, 0)] - 1.1).abs() < 1e-15);
    }

    /// A CG 5 cm forward puts every rotor 5 cm further aft of it.
    #[test]
    fn a_cg_offset_moves_every_body_position_the_other_way() {
        let q = quadx();
        let var = VehicleVariation {
            cg_offset_body_m: [0.05, 0.0, 0.0],
            ..Default::default()
        };
        let v = var.apply(&q).unwrap();
        for (a, b) in v.propulsors.iter().zip(&q.propulsors) {
            assert_eq!(a.position_b.x, b.position_b.x - 0.05);
            assert_eq!(a.position_b.y, b.position_b.y);
        }
        let g0 = q.ground.as_ref().unwrap();
        let g1 = v.ground.as_ref().unwrap();
        assert_eq!(
            g1.contacts[0].position_b.x,
            g0.contacts[0].position_b.x - 0.05
        );
    }

    /// Out-of-range factors and offsets are refused with their key.
    #[test]
    fn bad_factors_are_refused_with_their_key() {
        let q = quadx();
        let bad = VehicleVariation {
            mass_scale: 15.0,
            ..Default::default()
        };
        assert_eq!(bad.apply(&q).unwrap_err().key_path, "vehicle.mass_scale");
        let mut bad = VehicleVariation::default();
        bad.aero_scale.cm = f64::NAN;
        assert_eq!(bad.apply(&q).unwrap_err().key_path, "vehicle.aero_scale.Cm");
        let bad = VehicleVariation {
            cg_offset_body_m: [0.0, 2.0, 0.0],
            ..Default::default()
        };
        assert_eq!(
            bad.apply(&q).unwrap_err().key_path,
            "vehicle.cg_offset_body_m"
        );
    }
}
