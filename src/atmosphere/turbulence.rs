//! Dryden turbulence, MIL-F-8785C section 3.7 (and MIL-HDBK-1797 Appendix A, 4.9.2).
//!
//! May use: [`crate::units`]; nothing above physics.
//!
//! # Spectra (MIL-F-8785C 3.7.2.2, Table V, Dryden form)
//! With spatial frequency Omega (rad/m):
//! * Phi_u(Omega) = sigma_u^2 (2 L_u / pi) / (1 + (L_u Omega)^2)
//! * Phi_v(Omega) = sigma_v^2 (L_v / pi) (1 + 3 (L_v Omega)^2) / (1 + (L_v Omega)^2)^2
//! * Phi_w(Omega) = sigma_w^2 (L_w / pi) (1 + 3 (L_w Omega)^2) / (1 + (L_w Omega)^2)^2
//!
//! The frozen field is traversed at the true airspeed V, so in time the correlation time is
//! T = L / V and the forming filters (unit-intensity white noise in) are
//! * H_u(s) = sigma_u sqrt(2 T_u) / (1 + T_u s), autocorrelation sigma^2 exp(-tau/T_u);
//! * H_v,w(s) = sigma sqrt(T) (1 + sqrt(3) T s) / (1 + T s)^2, autocorrelation
//!   sigma^2 (1 - tau / (2 T)) exp(-tau/T).
//!
//! Scale lengths follow the MIL-F-8785C convention of the spectra above (L_v, L_w in the
//! lateral/vertical spectra). MIL-HDBK-1797 writes the same spectra with 2 L_v, 2 L_w, so
//! its "L_v = L_u / 2" at medium/high altitude is this module's L_v = L_u.
//!
//! # Discretisation: exact (zero-order-hold of the noise is *not* used)
//! Each filter is realised as a linear SDE whose state is normalised to unit stationary
//! variance and sampled exactly (Van Loan / Gelb, "Applied Optimal Estimation", 4.2): with
//! r = dt / T,
//! * u: x+ = e^-r x + sqrt(1 - e^-2r) n;
//! * v, w: two cascaded lags x1 = n/(1+Ts), x2 = x1/(1+Ts), output
//!   y = sqrt(3) x1 + (1 - sqrt(3)) x2 (= (1 + sqrt(3) T s)/(1+Ts)^2 applied to n), transition
//!   Phi = e^-r [[1, 0], [r, 1]], process noise Q = P - Phi P Phi^T with the stationary
//!   covariance P = [[1/2, 1/4], [1/4, 1/4]] (for which var(y) = 1), drawn through its
//!   Cholesky factor.
//!
//! The sampled sequence therefore has exactly the Dryden autocorrelation at the sample
//! instants for any dt (no Euler or Tustin warping), and because the state has unit
//! variance whatever T is, changing sigma and L with altitude and airspeed never makes the
//! turbulence transiently too strong or too weak. The initial state is drawn from the
//! stationary distribution, so there is no start-up transient.
//!
//! # Intensities and scale lengths (MIL-F-8785C 3.7.2.1 and 3.7.2.3, Figs. 10-11)
//! h is the height above ground in feet, floored at 10 ft (as JSBSim's FGWinds does: the
//! low-altitude formulas give L -> 0 at h -> 0).
//! * Low altitude, h <= 1000 ft: L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2;
//!   sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4, with the wind
//!   speed at 20 ft W20 = 15 / 30 / 45 kt for light / moderate / severe (or `w20_mps`).
//! * Medium/high altitude, h >= 2000 ft: L_u = L_v = L_w = 1750 ft; sigma_u = sigma_v = sigma_w
//!   from the probability-of-exceedance curves of MIL-F-8785C Fig. 7 (table below, as in
//!   JSBSim's FGWinds): light = 1e-2, moderate = 1e-3, severe = 1e-5, linear in altitude
//!   between the table points and held beyond 80,000 ft.
//! * 1000 < h < 2000 ft: every sigma and L interpolated linearly between the low-altitude
//!   values at 1000 ft and the medium/high-altitude values at 2000 ft (MIL-HDBK-1797 and
//!   MATLAB's Dryden block interpolate the same end points).
//!
//! The airspeed is floored at [`MIN_AIRSPEED_MPS`] (T = L/V would be infinite at V = 0,
//! freezing the turbulence; with the floor a hovering vehicle in calm air sees it evolve
//! slowly). Non-finite inputs are replaced by the floors (airspeed, altitude)
//! and a non-positive or non-finite dt leaves the state unchanged, so the filter state can
//! never become NaN.

use crate::units::{M_PER_FT, MPS_PER_KT};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::Deserialize;

/// Floor of the airspeed used for T = L/V, m/s.
pub const MIN_AIRSPEED_MPS: f64 = 1.0;
/// Floor of the height above ground used for the scale lengths and intensities, m (10 ft).
pub const MIN_ALT_AGL_M: f64 = 10.0 * M_PER_FT;
/// Scale length at medium/high altitude, m (1750 ft, MIL-F-8785C 3.7.2.1).
pub const HIGH_ALT_LENGTH_M: f64 = 1750.0 * M_PER_FT;

/// Altitudes of the probability-of-exceedance table, ft (MIL-F-8785C Fig. 7).
const POE_ALT_FT: [f64; 12] = [
    500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0, 65000.0, 75000.0,
    80000.0,
];
/// RMS turbulence, ft/s, exceeded with probability 1e-2 ("light", JSBSim index 3).
const POE_LIGHT_FTPS: [f64; 12] = [6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0];
/// RMS turbulence, ft/s, exceeded with probability 1e-3 ("moderate", JSBSim index 4).
const POE_MODERATE_FTPS: [f64; 12] = [8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0];
/// RMS turbulence, ft/s, exceeded with probability 1e-5 ("severe", JSBSim index 6).
const POE_SEVERE_FTPS: [f64; 12] = [
    15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1,
];

/// Turbulence severity of MIL-F-8785C 3.7.2.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Severity {
    /// W20 = 15 kt; high altitude: probability of exceedance 1e-2.
    #[default]
    Light,
    /// W20 = 30 kt; high altitude: probability of exceedance 1e-3.
    Moderate,
    /// W20 = 45 kt; high altitude: probability of exceedance 1e-5.
    Severe,
}

impl Severity {
    /// Wind speed at 20 ft of the low-altitude model, m/s (MIL-F-8785C 3.7.2.3).
    pub fn w20_mps(self) -> f64 {
        let kt = match self {
            Severity::Light => 15.0,
            Severity::Moderate => 30.0,
            Severity::Severe => 45.0,
        };
        kt * MPS_PER_KT
    }

    /// RMS intensity of the medium/high-altitude model at `alt_ft`, m/s (Fig. 7, linear
    /// interpolation, held constant outside 500..80,000 ft).
    pub fn high_altitude_sigma_mps(self, alt_ft: f64) -> f64 {
        let row = match self {
            Severity::Light => &POE_LIGHT_FTPS,
            Severity::Moderate => &POE_MODERATE_FTPS,
            Severity::Severe => &POE_SEVERE_FTPS,
        };
        interp(&POE_ALT_FT, row, alt_ft) * M_PER_FT
    }
}

/// Linear interpolation in a table with increasing `x`, end values held outside.
fn interp(x: &[f64], y: &[f64], xq: f64) -> f64 {
    if xq.is_nan() || xq <= x[0] {
        return y[0];
    }
    for i in 1..x.len() {
        if xq <= x[i] {
            let f = (xq - x[i - 1]) / (x[i] - x[i - 1]);
            return y[i - 1] + f * (y[i] - y[i - 1]);
        }
    }
    y[y.len() - 1]
}

/// Axes along which the turbulence components u, v, w are defined; w is always down.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TurbulenceAxes {
    /// u along the horizontal mean wind (steady + shear at the current altitude, the
    /// direction it blows towards), v to its right, w down: the low-altitude frame of
    /// MIL-HDBK-1797 and JSBSim's choice at all altitudes. Falls back to the heading
    /// (`WindInput::heading_rad`) when the horizontal mean wind is exactly
    /// zero; note the frame turns by 180 deg where a shear reverses the wind.
    #[default]
    MeanWind,
    /// u along the vehicle heading (`WindInput::heading_rad`) in the horizontal plane, v to its
    /// right, w down: the body axes of a level vehicle, the frame MIL-F-8785C uses at
    /// medium/high altitude.
    Heading,
}

/// `[environment.wind.turbulence]`: Dryden turbulence. All keys optional.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurbulenceConfig {
    /// `"light"` (default), `"moderate"` or `"severe"`: picks W20 at low altitude and the
    /// probability-of-exceedance curve at medium/high altitude.
    #[serde(default)]
    pub severity: Severity,
    /// Wind speed at 20 ft (6.1 m) above ground, W20, m/s; overrides the severity's value
    /// (15/30/45 kt) in the low-altitude intensities. Must be >= 0.
    #[serde(default)]
    pub w20_mps: Option<f64>,
    /// Explicit RMS intensities [sigma_u, sigma_v, sigma_w], m/s, used at every altitude
    /// instead of the MIL-F-8785C values. Each >= 0.
    #[serde(default)]
    pub sigma_mps: Option<[f64; 3]>,
    /// Explicit scale lengths [L_u, L_v, L_w], m (MIL-F-8785C convention, see the module
    /// docs), used at every altitude instead of the MIL-F-8785C values. Each > 0.
    #[serde(default)]
    pub length_m: Option<[f64; 3]>,
    /// Axes of u, v, w: `"mean_wind"` (default) or `"heading"`.
    #[serde(default)]
    pub axes: TurbulenceAxes,
}

/// RMS intensities and scale lengths of the three components at one altitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrydenParameters {
    /// [sigma_u, sigma_v, sigma_w], m/s.
    pub sigma_uvw_mps: [f64; 3],
    /// [L_u, L_v, L_w], m.
    pub length_uvw_m: [f64; 3],
}

impl DrydenParameters {
    /// MIL-F-8785C values at height `alt_agl_m` above ground (floored at 10 ft; NaN -> floor).
    /// `w20_mps` overrides the severity's wind speed at 20 ft.
    pub fn mil_f_8785c(severity: Severity, w20_mps: Option<f64>, alt_agl_m: f64) -> Self {
        let h_ft = alt_agl_m.max(MIN_ALT_AGL_M) / M_PER_FT;
        let w20 = w20_mps.unwrap_or_else(|| severity.w20_mps());
        let low = |h: f64| {
            let k = 0.177 + 0.000823 * h; // MIL-F-8785C Figs. 10 and 11
            let l_uv = h / k.powf(1.2) * M_PER_FT;
            let sigma_w = 0.1 * w20;
            let sigma_uv = sigma_w / k.powf(0.4);
            DrydenParameters {
                sigma_uvw_mps: [sigma_uv, sigma_uv, sigma_w],
                length_uvw_m: [l_uv, l_uv, h * M_PER_FT],
            }
        };
        let high = |h: f64| {
            let s = severity.high_altitude_sigma_mps(h);
            DrydenParameters {
                sigma_uvw_mps: [s; 3],
                length_uvw_m: [HIGH_ALT_LENGTH_M; 3],
            }
        };
        if h_ft <= 1000.0 {
            low(h_ft)
        } else if h_ft >= 2000.0 {
            high(h_ft)
        } else {
            let f = (h_ft - 1000.0) / 1000.0;
            let (a, b) = (low(1000.0), high(2000.0));
            let mut p = a;
            for i in 0..3 {
                p.sigma_uvw_mps[i] =
                    a.sigma_uvw_mps[i] + f * (b.sigma_uvw_mps[i] - a.sigma_uvw_mps[i]);
                p.length_uvw_m[i] = a.length_uvw_m[i] + f * (b.length_uvw_m[i] - a.length_uvw_m[i]);
            }
            p
        }
    }
}

/// Stationary covariance of the normalised second-order Dryden state (x1, x2).
const P11: f64 = 0.5;
const P12: f64 = 0.25;
const P22: f64 = 0.25;
/// Output weights of the second-order filter: y = C1 x1 + C2 x2 has unit variance.
const C1: f64 = 1.732_050_807_568_877_2; // sqrt(3)
const C2: f64 = 1.0 - C1;
/// Below this r = dt/T the noise covariance is summed as a series (the closed forms lose
/// digits to cancellation: q22 ~ r^3/3 from 1 - e^-2r (1 + 2r + 2r^2)).
const SERIES_BELOW_R: f64 = 0.05;
/// Above this r the previous state is forgotten to double precision (e^-50 ~ 2e-22).
const MAX_R: f64 = 50.0;

/// Process-noise covariance [q11, q12, q22] of the normalised second-order filter over one
/// step of r = dt/T: Q = P - Phi P Phi^T, i.e. q11 = (1 - e^-2r)/2,
/// q12 = (1 - e^-2r (1 + 2r))/4, q22 = (1 - e^-2r (1 + 2r + 2r^2))/4; equivalently
/// q_k = int_0^r u^k e^-2u du (k = 0, 1, 2), which for small r is summed as
/// sum_n (-2)^n r^(n+k+1) / (n! (n+k+1)).
fn second_order_noise_cov(r: f64) -> [f64; 3] {
    if r < SERIES_BELOW_R {
        let mut q = [0.0; 3];
        let mut term = r; // (-2r)^n / n! * r, starting at n = 0
        for n in 0..14 {
            let nf = n as f64;
            q[0] += term / (nf + 1.0);
            q[1] += term * r / (nf + 2.0);
            q[2] += term * r * r / (nf + 3.0);
            term *= -2.0 * r / (nf + 1.0);
        }
        q
    } else {
        let e = (-2.0 * r).exp();
        [
            -(-2.0 * r).exp_m1() / 2.0,
            (1.0 - e * (1.0 + 2.0 * r)) / 4.0,
            (1.0 - e * (1.0 + 2.0 * r + 2.0 * r * r)) / 4.0,
        ]
    }
}

/// One exact step of the normalised first-order (u) filter.
#[inline]
fn step_first_order(x: f64, r: f64, n: f64) -> f64 {
    (-r).exp() * x + (-(-2.0 * r).exp_m1()).sqrt() * n
}

/// One exact step of the normalised second-order (v, w) filter.
#[inline]
fn step_second_order(x: [f64; 2], r: f64, n: [f64; 2]) -> [f64; 2] {
    let a = (-r).exp();
    let [q11, q12, q22] = second_order_noise_cov(r);
    let l11 = q11.sqrt();
    let l21 = if l11 > 0.0 { q12 / l11 } else { 0.0 };
    let schur = if q11 > 0.0 {
        (q11 * q22 - q12 * q12) / q11
    } else {
        0.0
    };
    let l22 = schur.max(0.0).sqrt();
    [
        a * x[0] + l11 * n[0],
        a * (r * x[0] + x[1]) + l21 * n[0] + l22 * n[1],
    ]
}

/// Dryden turbulence state of a run: three forming filters and their noise source.
#[derive(Clone, Debug)]
pub struct Dryden {
    cfg: TurbulenceConfig,
    rng: ChaCha8Rng,
    x_u: f64,
    x_v: [f64; 2],
    x_w: [f64; 2],
    /// Last output along the turbulence axes [u, v, w], m/s.
    uvw_mps: [f64; 3],
}

impl Dryden {
    /// A Dryden model whose initial state is drawn from its stationary distribution with
    /// `rng`. The output is zero until the first [`Dryden::update`].
    pub fn new(cfg: &TurbulenceConfig, mut rng: ChaCha8Rng) -> Self {
        let n: [f64; 5] = std::array::from_fn(|_| rng.sample(StandardNormal));
        // Cholesky factor of P = [[1/2, 1/4], [1/4, 1/4]]: [[sqrt(1/2), 0], [sqrt(2)/4, sqrt(1/8)]].
        let l11 = P11.sqrt();
        let l21 = P12 / l11;
        let l22 = (P22 - l21 * l21).sqrt();
        Dryden {
            cfg: *cfg,
            rng,
            x_u: n[0],
            x_v: [l11 * n[1], l21 * n[1] + l22 * n[2]],
            x_w: [l11 * n[3], l21 * n[3] + l22 * n[4]],
            uvw_mps: [0.0; 3],
        }
    }

    /// Intensities and scale lengths in effect at `alt_agl_m` (overrides applied).
    pub fn parameters(&self, alt_agl_m: f64) -> DrydenParameters {
        let mut p = DrydenParameters::mil_f_8785c(self.cfg.severity, self.cfg.w20_mps, alt_agl_m);
        if let Some(s) = self.cfg.sigma_mps {
            p.sigma_uvw_mps = s.map(|v| if v.is_finite() { v.max(0.0) } else { 0.0 });
        }
        if let Some(l) = self.cfg.length_m {
            p.length_uvw_m = l.map(|v| {
                if v > 0.0 && v.is_finite() {
                    v
                } else {
                    MIN_ALT_AGL_M
                }
            });
        }
        p
    }

    /// Advance the filters by `dt_s` at airspeed `airspeed_mps` and height `alt_agl_m`
    /// (both floored, see the module docs) and compute the new output. Draws exactly five
    /// standard normal numbers per call with dt_s > 0.
    pub fn update(&mut self, dt_s: f64, airspeed_mps: f64, alt_agl_m: f64) {
        let p = self.parameters(alt_agl_m);
        let v = airspeed_mps.max(MIN_AIRSPEED_MPS);
        let v = if v.is_finite() { v } else { MIN_AIRSPEED_MPS };
        if dt_s > 0.0 && dt_s.is_finite() {
            let r = |l: f64| (dt_s * v / l).min(MAX_R);
            let n: [f64; 5] = std::array::from_fn(|_| self.rng.sample(StandardNormal));
            self.x_u = step_first_order(self.x_u, r(p.length_uvw_m[0]), n[0]);
            self.x_v = step_second_order(self.x_v, r(p.length_uvw_m[1]), [n[1], n[2]]);
            self.x_w = step_second_order(self.x_w, r(p.length_uvw_m[2]), [n[3], n[4]]);
        }
        self.uvw_mps = [
            p.sigma_uvw_mps[0] * self.x_u,
            p.sigma_uvw_mps[1] * (C1 * self.x_v[0] + C2 * self.x_v[1]),
            p.sigma_uvw_mps[2] * (C1 * self.x_w[0] + C2 * self.x_w[1]),
        ];
    }

    /// Last output along the turbulence axes [u, v, w], m/s.
    pub fn uvw_mps(&self) -> [f64; 3] {
        self.uvw_mps
    }

    /// The MIL-F-8785C severity the model was configured with.
    pub fn severity(&self) -> Severity {
        self.cfg.severity
    }

    /// Fly on at another severity: its W20 and MIL-F-8785C intensities and scale lengths
    /// (explicit overrides dropped, the axes kept), from the present filter state.
    pub fn set_severity(&mut self, severity: Severity) {
        self.cfg = TurbulenceConfig {
            severity,
            axes: self.cfg.axes,
            ..TurbulenceConfig::default()
        };
    }

    /// Axes choice of this model.
    pub fn axes(&self) -> TurbulenceAxes {
        self.cfg.axes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form and series noise covariances agree where both are accurate (r = 0.05,
    /// 1e-12 relative: the closed form has lost ~3 digits to cancellation there, the series
    /// of 14 terms is exact to 1e-17).
    #[test]
    fn noise_covariance_series_matches_closed_form_at_the_switch() {
        let r = SERIES_BELOW_R;
        let e = (-2.0 * r).exp();
        let closed = [
            -(-2.0 * r).exp_m1() / 2.0,
            (1.0 - e * (1.0 + 2.0 * r)) / 4.0,
            (1.0 - e * (1.0 + 2.0 * r + 2.0 * r * r)) / 4.0,
        ];
        let series = second_order_noise_cov(r * (1.0 - 1e-15));
        for k in 0..3 {
            assert!(
                ((series[k] - closed[k]) / closed[k]).abs() < 1e-11,
                "k = {k}"
            );
        }
    }

    /// Exactness of the discretisation: the stationary covariance P is invariant under one
    /// step, Phi P Phi^T + Q = P, for small and large r (tolerance 1e-15 absolute, round-off).
    #[test]
    fn stationary_covariance_is_preserved_by_one_step() {
        for &r in &[1e-7_f64, 1e-4, 0.01, 0.049, 0.051, 0.3, 2.0, 40.0] {
            let a = (-r).exp();
            // Phi = a [[1, 0], [r, 1]]
            let (f11, f21, f22) = (a, a * r, a);
            let [q11, q12, q22] = second_order_noise_cov(r);
            let n11 = f11 * f11 * P11 + q11;
            let n12 = f11 * (f21 * P11 + f22 * P12) + q12;
            let n22 = f21 * f21 * P11 + 2.0 * f21 * f22 * P12 + f22 * f22 * P22 + q22;
            assert!((n11 - P11).abs() < 1e-15, "r = {r}");
            assert!((n12 - P12).abs() < 1e-15, "r = {r}");
            assert!((n22 - P22).abs() < 1e-15, "r = {r}");
        }
    }

    /// The output weights give unit variance: C P C^T = 1 (exact up to round-off).
    #[test]
    fn second_order_output_has_unit_variance() {
        let var = C1 * C1 * P11 + 2.0 * C1 * C2 * P12 + C2 * C2 * P22;
        assert!((var - 1.0).abs() < 1e-15);
    }

    /// The discrete autocorrelation equals the Dryden one, (1 - tau/2T) e^(-tau/T), at every
    /// lag: C Phi^n P C^T for n steps (1e-13 absolute, round-off over 200 products).
    #[test]
    fn second_order_autocorrelation_is_the_dryden_one() {
        let r: f64 = 0.02;
        let (mut m11, mut m12, mut m21, mut m22) = (1.0, 0.0, 0.0, 1.0); // Phi^n
        for n in 1..=200 {
            let a = (-r).exp();
            let (n11, n12, n21, n22) = (a * m11, a * m12, a * (r * m11 + m21), a * (r * m12 + m22));
            (m11, m12, m21, m22) = (n11, n12, n21, n22);
            // (Phi^n P)^T C^T, then C . it
            let pc1 = P11 * C1 + P12 * C2;
            let pc2 = P12 * C1 + P22 * C2;
            let rho = C1 * (m11 * pc1 + m12 * pc2) + C2 * (m21 * pc1 + m22 * pc2);
            let tau = n as f64 * r;
            let expect = (1.0 - tau / 2.0) * (-tau).exp();
            assert!((rho - expect).abs() < 1e-13, "n = {n}: {rho} vs {expect}");
        }
    }

    /// MIL-F-8785C low altitude at 1000 ft: L = 1000 ft for all, sigma = 0.1 W20 for all
    /// (k = 0.177 + 0.823 = 1); at 2000 ft the medium/high values: L = 1750 ft, light sigma
    /// = Fig. 7 interpolated between 1750 ft (6.9) and 3750 ft (7.4) = 6.9625 ft/s.
    #[test]
    fn mil_spec_parameters_at_1000_and_2000_ft() {
        let p = DrydenParameters::mil_f_8785c(Severity::Moderate, None, 1000.0 * M_PER_FT);
        for i in 0..3 {
            assert!((p.length_uvw_m[i] - 1000.0 * M_PER_FT).abs() < 1e-9);
            assert!((p.sigma_uvw_mps[i] - 3.0 * MPS_PER_KT).abs() < 1e-12);
        }
        let p = DrydenParameters::mil_f_8785c(Severity::Light, None, 2000.0 * M_PER_FT);
        for i in 0..3 {
            assert!((p.length_uvw_m[i] - HIGH_ALT_LENGTH_M).abs() < 1e-9);
            assert!((p.sigma_uvw_mps[i] - 6.9625 * M_PER_FT).abs() < 1e-12);
        }
        // halfway: the mean of the two end points
        let p = DrydenParameters::mil_f_8785c(Severity::Light, None, 1500.0 * M_PER_FT);
        let mid = 0.5 * (1.5 * MPS_PER_KT + 6.9625 * M_PER_FT);
        assert!((p.sigma_uvw_mps[0] - mid).abs() < 1e-12);
        assert!((p.length_uvw_m[2] - 1375.0 * M_PER_FT).abs() < 1e-9);
    }

    /// Low altitude at 100 ft, severe: k = 0.2593, L_u = 100 / k^1.2 = 505.1 ft, L_w = 100 ft,
    /// sigma_w = 4.5 kt, sigma_u = sigma_w / k^0.4 = 1.7158 sigma_w (MIL-F-8785C Figs. 10-11).
    #[test]
    fn mil_spec_low_altitude_formulas() {
        let p = DrydenParameters::mil_f_8785c(Severity::Severe, None, 100.0 * M_PER_FT);
        let k: f64 = 0.177 + 0.0823;
        assert!((p.length_uvw_m[0] / M_PER_FT - 100.0 / k.powf(1.2)).abs() < 1e-9);
        assert!((p.length_uvw_m[0] / M_PER_FT - 505.1).abs() < 0.1);
        assert!((p.length_uvw_m[2] / M_PER_FT - 100.0).abs() < 1e-9);
        assert!((p.sigma_uvw_mps[2] - 4.5 * MPS_PER_KT).abs() < 1e-12);
        assert!((p.sigma_uvw_mps[0] / p.sigma_uvw_mps[2] - 1.7158).abs() < 1e-4);
    }

    /// Below 10 ft, at 0 and at NaN the 10-ft values are used: finite, positive lengths.
    #[test]
    fn altitude_is_floored_at_10_ft() {
        let at_floor = DrydenParameters::mil_f_8785c(Severity::Light, None, MIN_ALT_AGL_M);
        for h in [0.0, -50.0, f64::NAN] {
            assert_eq!(
                DrydenParameters::mil_f_8785c(Severity::Light, None, h),
                at_floor
            );
        }
        assert!(at_floor.length_uvw_m.iter().all(|l| *l > 0.0));
    }

    /// Fig. 7 is held above 80,000 ft and below 500 ft; severe at 80 kft is 5.1 ft/s.
    #[test]
    fn poe_table_is_held_outside_its_range() {
        let s = Severity::Severe;
        assert!((s.high_altitude_sigma_mps(1e6) - 5.1 * M_PER_FT).abs() < 1e-12);
        assert!((s.high_altitude_sigma_mps(0.0) - 15.6 * M_PER_FT).abs() < 1e-12);
        assert_eq!(Severity::Light.high_altitude_sigma_mps(50_000.0), 0.0);
    }
}
