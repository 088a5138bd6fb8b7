//! Mass properties from the airframe file: mass and inertia tensor about the CG, validated.
//!
//! May use: [`crate::config`] and [`crate::dynamics`]; nothing above physics.
//!
//! ```toml
//! [mass]
//! mass_kg = 1.5
//! ixx_kgm2 = 0.029
//! iyy_kgm2 = 0.029
//! izz_kgm2 = 0.055
//! ixz_kgm2 = 0.0      # optional, like ixy_kgm2 and iyz_kgm2 (default 0)
//! ```
//!
//! Products of inertia follow the JSBSim / Stengel convention of
//! [`MassProperties::new`](crate::dynamics::MassProperties::new) (JSBSim's `<ixz>` in
//! `FGMassBalance`): they are entered as positive integrals, `ixz_kgm2 = int x z dm`, and
//! appear negated off the diagonal of the tensor
//!
//! ```text
//!     [  Ixx  -Ixy  -Ixz ]
//! I = [ -Ixy   Iyy  -Iyz ]      body FRD axes, about the CG
//!     [ -Ixz  -Iyz   Izz ]
//! ```
//!
//! **No CG field.** Every body position elsewhere in an airframe file (rotors, sensors,
//! surfaces) is measured from the CG in body FRD axes, so the CG is the origin by
//! definition and has no coordinates to give. A CG shift is modelled by moving those
//! positions, not by a field here.
//!
//! Validation ([`MassConfig::build`]), each failure naming the key concerned:
//! - `mass_kg` finite and > 0 (and 1/mass finite);
//! - every inertia component finite; the moments `ixx/iyy/izz_kgm2` > 0;
//! - the tensor symmetric positive definite: its eigenvalues (the principal moments
//!   I1 <= I2 <= I3) satisfy I1 > 1e-12 I3 (positive, and not singular to working
//!   precision);
//! - the triangle inequality of a physical mass distribution, I1 + I2 >= I3 (which with
//!   ordered moments covers every permutation), to a relative tolerance of 1e-9 of I3 so a
//!   thin flat plate (I3 = I1 + I2 exactly in theory) passes despite rounding.
//!
//! Both conditions hold for every real mass distribution, from the definition
//! `I = int (|r|^2 E - r r^T) dm`:
//! - `v^T I v = int |v x r|^2 dm >= 0`, zero only if all mass lies on one line through the
//!   CG (an ideal rod), so I is positive definite;
//! - in principal axes `I1 + I2 = int (y^2 + z^2) + (x^2 + z^2) dm = I3 + 2 int z^2 dm >= I3`,
//!   with equality for a flat body in the x-y plane (the perpendicular-axis theorem).

use crate::config::ValidationError;
use crate::dynamics::MassProperties;
use nalgebra::{Matrix3, SymmetricEigen};
use serde::Deserialize;

/// Relative tolerance of the triangle inequality I1 + I2 >= I3 (fraction of I3): a few
/// thousand times the rounding of entering and diagonalising the tensor, far below any
/// physically meaningful violation.
const TRIANGLE_RELATIVE_TOLERANCE: f64 = 1e-9;

/// The smallest principal moment must exceed this fraction of the largest: below it the
/// tensor is singular to working precision (I^-1 would amplify rounding by > 1e12). The
/// thinnest physical rod of interest (length/radius ~ 1e4) has a ratio of ~1e-8.
const MIN_PRINCIPAL_RATIO: f64 = 1e-12;

/// `[mass]` of an airframe file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassConfig {
    pub mass_kg: f64,
    pub ixx_kgm2: f64,
    pub iyy_kgm2: f64,
    pub izz_kgm2: f64,
    /// Product of inertia `int x y dm` (positive integral; negated in the tensor).
    #[serde(default)]
    pub ixy_kgm2: f64,
    /// Product of inertia `int x z dm` (positive integral; negated in the tensor).
    #[serde(default)]
    pub ixz_kgm2: f64,
    /// Product of inertia `int y z dm` (positive integral; negated in the tensor).
    #[serde(default)]
    pub iyz_kgm2: f64,
}

impl MassConfig {
    /// Name of the table in the airframe file; [`MassConfig::build`] reports key paths
    /// under it (`mass.mass_kg`).
    pub const TABLE: &'static str = "mass";

    /// The inertia tensor about the CG in body axes, kg m^2 (products negated off the
    /// diagonal, see the module documentation). Not validated.
    pub fn inertia_tensor_kgm2(&self) -> Matrix3<f64> {
        #[rustfmt::skip]
        let tensor = Matrix3::new(
            self.ixx_kgm2, -self.ixy_kgm2, -self.ixz_kgm2,
            -self.ixy_kgm2, self.iyy_kgm2, -self.iyz_kgm2,
            -self.ixz_kgm2, -self.iyz_kgm2, self.izz_kgm2,
        );
        tensor
    }

    /// The principal moments of inertia (eigenvalues of the tensor), ascending, kg m^2.
    /// `None` if a component is not finite. Not validated: they may be <= 0.
    pub fn principal_moments_kgm2(&self) -> Option<[f64; 3]> {
        eigenvalues_ascending(&self.inertia_tensor_kgm2())
    }

    /// Validate and build, reporting key paths under `mass.`.
    pub fn build(&self) -> Result<MassProperties, ValidationError> {
        self.build_in(Self::TABLE)
    }

    /// Validate and build, reporting key paths under `table.` (for a `[mass]`-like table
    /// at another place of a file).
    pub fn build_in(&self, table: &str) -> Result<MassProperties, ValidationError> {
        let key = |name: &str| format!("{table}.{name}");

        if !(self.mass_kg.is_finite() && self.mass_kg > 0.0) {
            return Err(ValidationError::new(
                key("mass_kg"),
                format!("must be a finite number > 0 (got {})", self.mass_kg),
            ));
        }
        if !(1.0 / self.mass_kg).is_finite() {
            return Err(ValidationError::new(
                key("mass_kg"),
                format!(
                    "must be > 0 and large enough that 1/mass is finite (got {})",
                    self.mass_kg
                ),
            ));
        }

        let components = [
            ("ixx_kgm2", self.ixx_kgm2),
            ("iyy_kgm2", self.iyy_kgm2),
            ("izz_kgm2", self.izz_kgm2),
            ("ixy_kgm2", self.ixy_kgm2),
            ("ixz_kgm2", self.ixz_kgm2),
            ("iyz_kgm2", self.iyz_kgm2),
        ];
        for (name, value) in components {
            if !value.is_finite() {
                return Err(ValidationError::new(
                    key(name),
                    format!("must be a finite number (got {value})"),
                ));
            }
        }
        for (name, value) in &components[..3] {
            if *value <= 0.0 {
                return Err(ValidationError::new(
                    key(name),
                    format!("a moment of inertia must be > 0 (got {value})"),
                ));
            }
        }

        let Some([i1, i2, i3]) = self.principal_moments_kgm2() else {
            return Err(ValidationError::new(
                table,
                "inertia tensor: eigenvalue computation did not converge",
            ));
        };
        if i1 <= MIN_PRINCIPAL_RATIO * i3 {
            return Err(self.not_positive_definite(table, [i1, i2, i3]));
        }
        if i1 + i2 < i3 - TRIANGLE_RELATIVE_TOLERANCE * i3 {
            // Without products the principal moments are the diagonal ones: name the
            // largest. Otherwise no single key is to blame.
            let products_zero =
                self.ixy_kgm2 == 0.0 && self.ixz_kgm2 == 0.0 && self.iyz_kgm2 == 0.0;
            let at = if products_zero {
                let (name, _) = components[..3]
                    .iter()
                    .max_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap_or(&components[2]);
                key(name)
            } else {
                table.to_string()
            };
            return Err(ValidationError::new(
                at,
                format!(
                    "principal moments violate the triangle inequality: I1 + I2 = {} + {} = {} \
                     < I3 = {} kg m^2 (expected every principal moment <= the sum of the \
                     other two)",
                    g(i1),
                    g(i2),
                    g(i1 + i2),
                    g(i3)
                ),
            ));
        }

        let props = MassProperties::new(
            self.mass_kg,
            self.ixx_kgm2,
            self.iyy_kgm2,
            self.izz_kgm2,
            self.ixy_kgm2,
            self.ixz_kgm2,
            self.iyz_kgm2,
        )
        .filter(|p| p.inertia_inv.iter().all(|x| x.is_finite()));
        props.ok_or_else(|| {
            ValidationError::new(
                table,
                format!(
                    "inertia tensor cannot be inverted in floating point (principal moments \
                     {}, {}, {} kg m^2); expected moments of a physical size",
                    g(i1),
                    g(i2),
                    g(i3)
                ),
            )
        })
    }

    /// The error for a tensor whose smallest principal moment is <= 0 (not positive
    /// definite) or tiny (singular to working precision). It names the product of inertia
    /// that breaks its 2x2 bound `|Ixz| < sqrt(Ixx Izz)` worst, if one does; else, with no
    /// products, the smallest moment; else the whole table.
    fn not_positive_definite(&self, table: &str, eig: [f64; 3]) -> ValidationError {
        // (product, its value, the two moments bounding it, the bound sqrt(product of them))
        let bounds = [
            (
                "ixy_kgm2",
                self.ixy_kgm2,
                "ixx_kgm2 * iyy_kgm2",
                self.ixx_kgm2 * self.iyy_kgm2,
            ),
            (
                "ixz_kgm2",
                self.ixz_kgm2,
                "ixx_kgm2 * izz_kgm2",
                self.ixx_kgm2 * self.izz_kgm2,
            ),
            (
                "iyz_kgm2",
                self.iyz_kgm2,
                "iyy_kgm2 * izz_kgm2",
                self.iyy_kgm2 * self.izz_kgm2,
            ),
        ]
        .map(|(p, value, moments, product)| (p, value, moments, product.sqrt()));
        let worst = bounds
            .iter()
            .filter(|(_, value, _, bound)| value.abs() >= *bound)
            .max_by(|x, y| (x.1.abs() / x.3).total_cmp(&(y.1.abs() / y.3)));
        let what = if eig[0] <= 0.0 {
            "is not positive definite"
        } else {
            "is singular to working precision"
        };
        let eigenvalues = format!(
            "eigenvalues {}, {}, {} kg m^2",
            g(eig[0]),
            g(eig[1]),
            g(eig[2])
        );
        if let Some((p, value, moments, bound)) = worst {
            return ValidationError::new(
                format!("{table}.{p}"),
                format!(
                    "inertia tensor {what} ({eigenvalues}): expected |{p}| < sqrt({moments}) \
                     = {} (got {value})",
                    g(*bound)
                ),
            );
        }
        let expected =
            format!("expected the smallest eigenvalue > {MIN_PRINCIPAL_RATIO:e} times the largest");
        let products_zero = self.ixy_kgm2 == 0.0 && self.ixz_kgm2 == 0.0 && self.iyz_kgm2 == 0.0;
        if products_zero {
            let moments = [
                ("ixx_kgm2", self.ixx_kgm2),
                ("iyy_kgm2", self.iyy_kgm2),
                ("izz_kgm2", self.izz_kgm2),
            ];
            let (name, _) = moments
                .iter()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or(&moments[0]);
            return ValidationError::new(
                format!("{table}.{name}"),
                format!("inertia tensor {what} ({eigenvalues}): {expected}"),
            );
        }
        ValidationError::new(
            table,
            format!("inertia tensor {what} ({eigenvalues}): {expected}"),
        )
    }
}

/// Eigenvalues of a symmetric 3x3 matrix, ascending; `None` if an element is not finite or
/// the iteration does not converge. The matrix is scaled by its largest element first so
/// that neither huge nor tiny entries overflow inside the QR iteration (nalgebra
/// `SymmetricEigen::try_new`, the non-panicking form of `symmetric_eigen`).
fn eigenvalues_ascending(m: &Matrix3<f64>) -> Option<[f64; 3]> {
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    let scale = m.amax();
    if scale == 0.0 {
        return Some([0.0; 3]);
    }
    let eigen = SymmetricEigen::try_new(m / scale, f64::EPSILON, 1000)?;
    let mut values = [
        eigen.eigenvalues[0] * scale,
        eigen.eigenvalues[1] * scale,
        eigen.eigenvalues[2] * scale,
    ];
    values.sort_by(f64::total_cmp);
    Some(values)
}

/// A number with 6 significant digits, without trailing zeros (`4.16228`, `0.001`, `1e-08`).
fn g(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let exponent = x.abs().log10().floor() as i32;
    if !(-4..9).contains(&exponent) {
        let s = format!("{x:.5e}");
        let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
        return format!("{}e{exp}", trim_zeros(mantissa));
    }
    let decimals = (5 - exponent).max(0) as usize;
    trim_zeros(&format!("{x:.decimals$}"))
}

/// `1.2500` -> `1.25`, `2.000` -> `2`, `120` -> `120`.
fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn diagonal(ixx: f64, iyy: f64, izz: f64) -> MassConfig {
        MassConfig {
            mass_kg: 1.0,
            ixx_kgm2: ixx,
            iyy_kgm2: iyy,
            izz_kgm2: izz,
            ixy_kgm2: 0.0,
            ixz_kgm2: 0.0,
            iyz_kgm2: 0.0,
        }
    }

    #[test]
    fn thin_square_plate_passes_the_triangle_inequality() {
        // Thin plate in the x-y plane, side a: Ixx = Iyy = m a^2 / 12, Izz = Ixx + Iyy
        // (perpendicular-axis theorem): the equality case, must pass with rounding.
        let i = 0.1 * 0.3 * 0.3 / 12.0;
        assert!(diagonal(i, i, i + i).build().is_ok());
    }

    #[test]
    fn rotated_thin_plate_passes_too() {
        // The same plate turned 30 deg about x: products appear, eigenvalues unchanged
        // (the tolerance of 1e-9 I3 must absorb the eigen solver's rounding).
        let (ix, iy, iz) = (1.0, 2.0, 3.0);
        let (s, c) = (30f64.to_radians().sin(), 30f64.to_radians().cos());
        let cfg = MassConfig {
            iyy_kgm2: c * c * iy + s * s * iz,
            izz_kgm2: s * s * iy + c * c * iz,
            iyz_kgm2: c * s * (iy - iz),
            ..diagonal(ix, iy, iz)
        };
        assert!(cfg.build().is_ok(), "{:?}", cfg.build());
        let [i1, i2, i3] = cfg.principal_moments_kgm2().unwrap();
        // Eigenvalues of a well-conditioned 3x3: rounding ~ 1e-15 relative.
        assert!((i1 - 1.0).abs() < 1e-12 && (i2 - 2.0).abs() < 1e-12 && (i3 - 3.0).abs() < 1e-12);
    }

    #[test]
    fn huge_and_tiny_tensors_do_not_overflow_the_eigen_solver() {
        assert!(
            diagonal(1e300, 1e300, 1.5e300)
                .principal_moments_kgm2()
                .is_some()
        );
        assert!(
            diagonal(1e-300, 1e-300, 1.5e-300)
                .principal_moments_kgm2()
                .is_some()
        );
        // Tiny moments are positive definite but not invertible in f64: an error, no panic.
        assert!(diagonal(1e-300, 1e-300, 1.5e-300).build().is_err());
    }

    #[test]
    fn a_tiny_principal_moment_is_singular_to_working_precision() {
        // Ixx / Izz = 1e-14 < 1e-12: positive, but I^-1 would amplify rounding by 1e14.
        let e = diagonal(1e-14, 1.0, 1.0).build().unwrap_err();
        assert_eq!(e.key_path, "mass.ixx_kgm2");
        assert!(
            e.message
                .starts_with("inertia tensor is singular to working precision")
        );
    }

    #[test]
    fn build_in_reports_keys_under_the_given_table() {
        let e = MassConfig {
            mass_kg: -1.0,
            ..diagonal(1.0, 1.0, 1.0)
        }
        .build_in("payload.mass")
        .unwrap_err();
        assert_eq!(e.key_path, "payload.mass.mass_kg");
    }

    #[test]
    fn g_formats_six_significant_digits() {
        assert_eq!(g(4.16227766016838), "4.16228");
        assert_eq!(g(-2.0), "-2");
        assert_eq!(g(0.001), "0.001");
        assert_eq!(g(1.5e-8), "1.5e-8");
        assert_eq!(g(123456789012.0), "1.23457e11");
    }
}
