//! U.S. Standard Atmosphere, 1976 (NOAA/NASA/USAF, NOAA-S/T 76-1562), 0-86 km geometric
//! altitude, with the ISA + dT convention of JSBSim's `FGStandardAtmosphere`.
//!
//! May use: [`crate::config`] and [`crate::units`]; nothing above physics.
//!
//! Method (US-1976 Part 1, section 1.2 and 1.3):
//! * geometric altitude z -> geopotential altitude H = r0 z / (r0 + z), r0 = 6,356,766 m
//!   (eq. 18);
//! * molecular-scale temperature linear in H in seven layers, T_M = T_b + L_b (H - H_b)
//!   (eq. 23), base heights H_b = 0, 11, 20, 32, 47, 51, 71 km and lapse rates
//!   L_b = -6.5, 0, +1, +2.8, 0, -2.8, -2.0 K/km (Table 4);
//! * hydrostatic pressure, eq. 33a (L_b != 0): p = p_b (T_b / T_M)^(g0 M0 / (R* L_b)),
//!   eq. 33b (L_b = 0): p = p_b exp(-g0 M0 (H - H_b) / (R* T_b));
//! * density rho = p M0 / (R* T_M) (eq. 42), speed of sound a = sqrt(gamma R* T_M / M0)
//!   (eq. 50, gamma = 1.4), dynamic viscosity mu = beta T^1.5 / (T + S) (Sutherland, eq. 51,
//!   beta = 1.458e-6 kg/(m s K^0.5), S = 110.4 K).
//!
//! Temperature: the value reported is the molecular-scale temperature T_M. Below 80 km it is
//! the kinetic temperature; from 80 to 86 km US-1976 corrects the kinetic temperature by the
//! molecular-weight ratio M/M0 (Table 8, down to 0.999579 at 86 km: 186.87 K instead of
//! 186.946 K). That correction changes neither p nor rho nor a, which US-1976 defines with
//! T_M; it is ignored here, so `temperature_k` and the viscosity are off by at most 0.042 %
//! (temperature) and 0.03 % (viscosity) above 80 km. JSBSim reports T_M too.
//!
//! Outside the standard's range the properties are **clamped**: above 86 km geometric the
//! 86 km values are returned, below -5 km the -5 km values (the first layer extended downwards,
//! as the US-1976 tables do). A NaN altitude gives NaN properties (a NaN state is already
//! broken; hiding it would mask the fault); +-inf are clamped like any other altitude. The
//! function never panics and never allocates.
//!
//! ISA + dT (JSBSim `FGStandardAtmosphere::SetTemperatureBias`): at a given geopotential
//! altitude the temperature is T_M + dT, the pressure is the standard pressure (unchanged),
//! and the density follows from the gas law with the shifted temperature. The temperature is
//! floored at [`MIN_TEMPERATURE_K`] so that an absurd offset cannot give a negative density
//! or a NaN speed of sound.

use crate::config::ValidationError;
use serde::Deserialize;

/// Universal gas constant of US-1976, R*, J/(mol K) (Table 2; the 1976 value, not CODATA).
pub const R_STAR_J_PER_MOL_K: f64 = 8.31432;
/// Mean molecular weight of sea-level air, M0, kg/mol (28.9644 g/mol).
pub const M0_KG_PER_MOL: f64 = 28.9644e-3;
/// Standard acceleration of gravity g0, m/s^2 (defines the geopotential metre).
pub const G0_MPS2: f64 = crate::units::G0_MPS2;
/// Sea-level pressure p0, Pa.
pub const P0_PA: f64 = 101_325.0;
/// Sea-level temperature T0, K.
pub const T0_K: f64 = 288.15;
/// Ratio of specific heats of air, gamma.
pub const GAMMA: f64 = 1.4;
/// Effective Earth radius for geopotential altitude, r0, m (US-1976 eq. 18).
pub const R0_M: f64 = 6_356_766.0;
/// Sutherland constant beta, kg/(m s K^0.5).
pub const SUTHERLAND_BETA: f64 = 1.458e-6;
/// Sutherland temperature S, K.
pub const SUTHERLAND_S_K: f64 = 110.4;
/// Specific gas constant of air R* / M0, J/(kg K) (= 287.0531...).
pub const R_AIR_J_PER_KG_K: f64 = R_STAR_J_PER_MOL_K / M0_KG_PER_MOL;
/// Sea-level density rho0 = p0 M0 / (R* T0), kg/m^3 (eq. 42 at H = 0: 1.2249992; Table I
/// prints 1.2250), written as [`us1976()`] computes it, so that the sea-level state has
/// exactly this density. The reference of the density ratios rho / rho0 in the crate.
pub const RHO0_KGPM3: f64 = P0_PA / (R_AIR_J_PER_KG_K * T0_K);
/// Upper end of the model, geometric altitude, m (US-1976 lower atmosphere ends at 86 km).
pub const MAX_ALT_GEOMETRIC_M: f64 = 86_000.0;
/// Lower end of the model, geometric altitude, m (the US-1976 tables start at -5 km).
pub const MIN_ALT_GEOMETRIC_M: f64 = -5_000.0;
/// Floor of the (offset) temperature, K; reached only with an absurd `delta_t_k`.
pub const MIN_TEMPERATURE_K: f64 = 1.0;

/// g0 M0 / R*, K/m: the hydrostatic constant of eqs. 33a/33b.
const GMR_K_PER_M: f64 = G0_MPS2 * M0_KG_PER_MOL / R_STAR_J_PER_MOL_K;

/// Base geopotential heights H_b of the seven layers, m (US-1976 Table 4).
pub const LAYER_BASE_H_M: [f64; 7] = [
    0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0,
];
/// Lapse rates L_b of the seven layers, K/m (US-1976 Table 4).
pub const LAYER_LAPSE_K_PER_M: [f64; 7] = [-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3];
/// Molecular-scale temperature at the layer bases, K: T_b+1 = T_b + L_b (H_b+1 - H_b).
/// (Exact sums of the table above; `layer_bases_follow_from_the_standard` recomputes them.)
pub const LAYER_BASE_T_K: [f64; 7] = [288.15, 216.65, 216.65, 228.65, 270.65, 270.65, 214.65];
/// Pressure at the layer bases, Pa, from eqs. 33a/33b with the constants above (computed
/// once offline in double precision, recomputed by the unit test
/// `layer_bases_follow_from_the_standard`; US-1976 Table I prints 22632.06, 5474.889,
/// 868.0187, 110.9063, 66.93887, 3.956420).
pub const LAYER_BASE_P_PA: [f64; 7] = [
    101_325.0,
    22_632.063_973_462_926,
    5_474.888_669_677_778,
    868.018_684_755_228_8,
    110.906_305_554_966_05,
    66.938_873_118_687_37,
    3.956_420_428_040_732_7,
];

/// Properties of the still air at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirState {
    /// Temperature, K (molecular-scale temperature of US-1976, plus the ISA offset).
    pub temperature_k: f64,
    /// Static pressure, Pa.
    pub pressure_pa: f64,
    /// Density, kg/m^3.
    pub density_kgpm3: f64,
    /// Speed of sound, m/s.
    pub speed_of_sound_mps: f64,
    /// Dynamic viscosity, Pa s.
    pub viscosity_pas: f64,
}

/// `[environment.atmosphere]`: the standard day, optionally offset.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AtmosphereConfig {
    /// ISA + dT: temperature offset from the standard day, K (pressure at a given altitude
    /// unchanged, density from the gas law). Default 0. Valid range -100..+100 K.
    #[serde(default)]
    pub delta_t_k: f64,
}

impl AtmosphereConfig {
    /// Largest accepted |delta_t_k|, K (ISA +- 100 K covers every real day on Earth).
    pub const MAX_ABS_DELTA_T_K: f64 = 100.0;

    /// Semantic checks; key paths are absolute (`environment.atmosphere.delta_t_k`).
    pub fn validate(&self) -> Result<(), ValidationError> {
        if !self.delta_t_k.is_finite() || self.delta_t_k.abs() > Self::MAX_ABS_DELTA_T_K {
            return Err(ValidationError::new(
                "environment.atmosphere.delta_t_k",
                format!(
                    "temperature offset must be finite and within +-{} K, got {}",
                    Self::MAX_ABS_DELTA_T_K,
                    self.delta_t_k
                ),
            ));
        }
        Ok(())
    }
}

/// Geopotential altitude H of a geometric altitude z, m: H = r0 z / (r0 + z) (US-1976 eq. 18).
#[inline]
pub fn geopotential_from_geometric(alt_geometric_m: f64) -> f64 {
    R0_M * alt_geometric_m / (R0_M + alt_geometric_m)
}

/// Geometric altitude z of a geopotential altitude H, m: z = r0 H / (r0 - H) (inverse of eq. 18).
#[inline]
pub fn geometric_from_geopotential(alt_geopotential_m: f64) -> f64 {
    R0_M * alt_geopotential_m / (R0_M - alt_geopotential_m)
}

/// Index of the layer holding geopotential altitude `h_m` (0 below 11 km, incl. negative H).
#[inline]
fn layer_of(h_m: f64) -> usize {
    let mut i = LAYER_BASE_H_M.len() - 1;
    while i > 0 && (h_m.is_nan() || h_m < LAYER_BASE_H_M[i]) {
        i -= 1;
    }
    i
}

/// Standard (dT = 0) molecular-scale temperature and pressure at geopotential altitude H.
#[inline]
fn standard_t_p(h_m: f64) -> (f64, f64) {
    let i = layer_of(h_m);
    let (hb, lb, tb, pb) = (
        LAYER_BASE_H_M[i],
        LAYER_LAPSE_K_PER_M[i],
        LAYER_BASE_T_K[i],
        LAYER_BASE_P_PA[i],
    );
    let dh = h_m - hb;
    if lb == 0.0 {
        (tb, pb * (-GMR_K_PER_M * dh / tb).exp()) // eq. 33b
    } else {
        let t = tb + lb * dh; // eq. 23
        (t, pb * (tb / t).powf(GMR_K_PER_M / lb)) // eq. 33a
    }
}

/// US-1976 atmosphere at a geometric altitude above mean sea level, with an ISA offset.
///
/// `alt_geometric_m` is clamped to [-5 km, 86 km] (NaN stays NaN, see the module docs);
/// `delta_t_k` shifts the temperature at constant pressure.
pub fn us1976(alt_geometric_m: f64, delta_t_k: f64) -> AirState {
    let z = alt_geometric_m.clamp(MIN_ALT_GEOMETRIC_M, MAX_ALT_GEOMETRIC_M);
    let (t_std, p) = standard_t_p(geopotential_from_geometric(z));
    let t = (t_std + delta_t_k).max(MIN_TEMPERATURE_K);
    // f64::max drops a NaN operand; keep a NaN altitude or offset visible instead.
    let t = if (t_std + delta_t_k).is_nan() {
        f64::NAN
    } else {
        t
    };
    AirState {
        temperature_k: t,
        pressure_pa: p,
        density_kgpm3: p / (R_AIR_J_PER_KG_K * t),
        speed_of_sound_mps: (GAMMA * R_AIR_J_PER_KG_K * t).sqrt(),
        viscosity_pas: sutherland_viscosity(t),
    }
}

/// Dynamic viscosity of air by Sutherland's law, Pa s (US-1976 eq. 51).
#[inline]
pub fn sutherland_viscosity(temperature_k: f64) -> f64 {
    SUTHERLAND_BETA * temperature_k * temperature_k.sqrt() / (temperature_k + SUTHERLAND_S_K)
}

/// Standard-day geometric altitude at which the US-1976 pressure equals `pressure_pa`, m
/// (the inverse of eqs. 33a/33b, i.e. the pressure altitude, converted to geometric).
///
/// Clamped to [-5 km, 86 km] like [`us1976`]; a NaN, zero or negative pressure gives NaN
/// for NaN and the 86 km top for p <= p(86 km).
pub fn altitude_from_pressure(pressure_pa: f64) -> f64 {
    if pressure_pa.is_nan() {
        return f64::NAN;
    }
    let h_top = geopotential_from_geometric(MAX_ALT_GEOMETRIC_M);
    let h_bottom = geopotential_from_geometric(MIN_ALT_GEOMETRIC_M);
    let mut i = LAYER_BASE_P_PA.len() - 1;
    while i > 0 && pressure_pa > LAYER_BASE_P_PA[i] {
        i -= 1;
    }
    let (hb, lb, tb, pb) = (
        LAYER_BASE_H_M[i],
        LAYER_LAPSE_K_PER_M[i],
        LAYER_BASE_T_K[i],
        LAYER_BASE_P_PA[i],
    );
    let h = if pressure_pa <= 0.0 {
        h_top
    } else if lb == 0.0 {
        hb - tb / GMR_K_PER_M * (pressure_pa / pb).ln()
    } else {
        hb + tb / lb * ((pressure_pa / pb).powf(-lb / GMR_K_PER_M) - 1.0)
    };
    geometric_from_geopotential(h.clamp(h_bottom, h_top))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hard-coded layer bases are what eqs. 23 and 33a/33b give from the constants of
    /// the standard. Tolerance 1e-13 relative: the same double-precision arithmetic, summed
    /// over at most 6 layers in a different order.
    #[test]
    fn layer_bases_follow_from_the_standard() {
        let mut t = T0_K;
        let mut p = P0_PA;
        for i in 0..LAYER_BASE_H_M.len() {
            assert!((t - LAYER_BASE_T_K[i]).abs() < 1e-10, "T layer {i}");
            assert!(((p - LAYER_BASE_P_PA[i]) / p).abs() < 1e-13, "p layer {i}");
            if i + 1 < LAYER_BASE_H_M.len() {
                let dh = LAYER_BASE_H_M[i + 1] - LAYER_BASE_H_M[i];
                let lb = LAYER_LAPSE_K_PER_M[i];
                let t_next = t + lb * dh;
                p = if lb == 0.0 {
                    p * (-GMR_K_PER_M * dh / t).exp()
                } else {
                    p * (t / t_next).powf(GMR_K_PER_M / lb)
                };
                t = t_next;
            }
        }
    }

    /// rho0 is the sea-level density of the model (bit for bit: the same expression) and the
    /// standard's printed 1.2250 kg/m^3 (Table I, 5 digits: within 5e-5).
    #[test]
    fn sea_level_density_is_the_models_and_the_tables() {
        assert_eq!(us1976(0.0, 0.0).density_kgpm3, RHO0_KGPM3);
        assert!((RHO0_KGPM3 - 1.2250).abs() < 5e-5, "{RHO0_KGPM3}");
    }

    /// Temperature and pressure are continuous across the layer boundaries (relative jump
    /// below 1e-12: both sides evaluate the same closed forms at the same H).
    #[test]
    fn properties_are_continuous_at_layer_boundaries() {
        for &hb in &LAYER_BASE_H_M[1..] {
            let below = standard_t_p(hb - 1e-9);
            let above = standard_t_p(hb);
            assert!(((below.0 - above.0) / above.0).abs() < 1e-12, "T at {hb}");
            assert!(((below.1 - above.1) / above.1).abs() < 1e-11, "p at {hb}");
        }
    }

    /// Clamping: above 86 km and below -5 km the boundary values are returned.
    #[test]
    fn altitude_is_clamped_outside_minus_5_to_86_km() {
        assert_eq!(us1976(100_000.0, 0.0), us1976(86_000.0, 0.0));
        assert_eq!(us1976(f64::INFINITY, 0.0), us1976(86_000.0, 0.0));
        assert_eq!(us1976(-10_000.0, 0.0), us1976(-5_000.0, 0.0));
        // -5 km: first layer extended down, T = 288.15 + 6.5 K/km * 5.004 km = 320.676 K
        // (US-1976 Table I at -5000 m geometric: 320.676 K).
        assert!((us1976(-5_000.0, 0.0).temperature_k - 320.676).abs() < 1e-3);
    }

    /// A NaN altitude is reported as NaN, not hidden, and does not panic.
    #[test]
    fn nan_altitude_propagates_without_panic() {
        let a = us1976(f64::NAN, 0.0);
        assert!(a.temperature_k.is_nan() && a.pressure_pa.is_nan() && a.density_kgpm3.is_nan());
    }

    /// An absurd offset is floored at 1 K: finite positive density and speed of sound.
    #[test]
    fn huge_negative_offset_is_floored() {
        let a = us1976(80_000.0, -1000.0);
        assert_eq!(a.temperature_k, MIN_TEMPERATURE_K);
        assert!(a.density_kgpm3.is_finite() && a.density_kgpm3 > 0.0);
        assert!(a.speed_of_sound_mps.is_finite() && a.speed_of_sound_mps > 0.0);
    }

    /// altitude_from_pressure inverts us1976 (round trip to 1 mm from -5 to 86 km).
    #[test]
    fn altitude_from_pressure_inverts_the_pressure_profile() {
        let mut z = -5_000.0;
        while z <= 86_000.0 {
            let back = altitude_from_pressure(us1976(z, 0.0).pressure_pa);
            assert!((back - z).abs() < 1e-3, "z = {z}, back = {back}");
            z += 1_250.0;
        }
        assert!((altitude_from_pressure(0.0) - MAX_ALT_GEOMETRIC_M).abs() < 1e-6);
        assert!((altitude_from_pressure(2.0 * P0_PA) - MIN_ALT_GEOMETRIC_M).abs() < 1e-6);
        assert!(altitude_from_pressure(f64::NAN).is_nan());
    }

    #[test]
    fn offsets_outside_100_k_are_rejected() {
        assert!(AtmosphereConfig { delta_t_k: 15.0 }.validate().is_ok());
        let e = AtmosphereConfig { delta_t_k: 150.0 }
            .validate()
            .unwrap_err();
        assert_eq!(e.key_path, "environment.atmosphere.delta_t_k");
        assert!(
            AtmosphereConfig {
                delta_t_k: f64::NAN
            }
            .validate()
            .is_err()
        );
    }
}
