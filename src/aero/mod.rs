//! Aerodynamics: the stability-derivative model, written as data in `[aero]`; or, in its
//! function form (`[aero.functions]`, [`functions`], docs/aero-expressions.md), any
//! coefficient as an expression over named flight variables, compiled once at load.
//!
//! May use: [`crate::config`], [`crate::expr`], [`crate::frames`] and [`crate::units`];
//! nothing above physics.
//!
//! # Model
//!
//! Six coefficients, each a sum of named terms (Etkin & Reid, *Dynamics of Flight*, ch. 5;
//! Beard & McLain, *Small Unmanned Aircraft*, 2012, sec. 4.2, eq. 4.12-4.15):
//!
//! ```text
//! CL    = cl0 + cl_alpha a + cl_q q^ + cl_alpha_dot a_dot^ + cl_elevator de + cl_flap df
//!         + cl_stabilator ds
//! CD    = cd0 + cd_alpha a + cd_alpha2 a^2 + cd_beta2 b^2 + cd_q q^ + cd_elevator de
//!         + cd_flap df [+ k (CL' - cl_min_drag)^2]                      (cd_polar)
//! CY    = cy0 + cy_beta b + cy_p p^ + cy_r r^ + cy_aileron da + cy_rudder dr
//! Croll = croll0 + croll_beta b + croll_p p^ + croll_r r^ + croll_aileron da + croll_rudder dr
//! Cm    = cm0 + cm_alpha a + cm_q q^ + cm_alpha_dot a_dot^ + cm_elevator de + cm_flap df
//!         + cm_stabilator ds
//! Cn    = cn0 + cn_beta b + cn_p p^ + cn_r r^ + cn_aileron da + cn_rudder dr
//! ```
//!
//! with a = alpha, b = beta (rad), the nondimensional rates p^ = p b_ref / 2V,
//! q^ = q cbar / 2V, r^ = r b_ref / 2V, a_dot^ = alpha_dot cbar / 2V, and the deflections
//! of [`Deflections`] (rad). **Every derivative is per radian** (per unit of the
//! nondimensional rate for the rate terms). `Croll` is the rolling moment coefficient
//! (the texts' C_l, Beard's C_ell); the key prefix `croll` keeps it apart from lift `cl`.
//!
//! Any term may be a number, a table over alpha `{ alpha_deg = [...], value = [...] }` or a
//! table over Mach `{ mach = [...], value = [...] }` (linear interpolation, clamped at the
//! ends; see [`coefficient`]). A table term is still multiplied by its variable: for a whole
//! static curve CL(alpha) use a table in `cl0`, as Stengel's high-alpha business jet does
//! (Stengel, *Flight Dynamics*, 2004, FLIGHT `AeroModelAlpha.m`).
//!
//! * **Stall** (`[aero.stall]`, Beard & McLain eq. 4.9-4.10): the linear part
//!   `CL_lin = cl0 + cl_alpha a` is blended into flat-plate lift,
//!   `(1 - sigma) CL_lin + sigma 2 sign(a) sin^2 a cos a`, with
//!   `sigma = (1 + e^{-M(a - a0)} + e^{M(a + a0)}) / ((1 + e^{-M(a - a0)})(1 + e^{M(a + a0)}))`,
//!   evaluated as `1 - s1 s2`, `s1 = 1/(1 + e^{M(a - a0)})`, `s2 = 1/(1 + e^{-M(a + a0)})`
//!   (algebraically equal, and no inf/inf for any alpha or M).
//! * **Drag polar** (`[aero.cd_polar]`): adds `k (CL' - cl_min_drag)^2`, k given or
//!   `1/(pi e AR)` with AR = b_ref^2/s_ref. CL' is the model's lift without its rate terms
//!   (`lift = "total"`, default) or `cl0 + cl_alpha a` (`lift = "linear_alpha"`, Beard &
//!   McLain eq. 4.11 with `cd0` = their C_D_p). The rate terms are left out of CL' because
//!   their square would not vanish as V -> 0.
//! * **Prandtl-Glauert** (`mach_correction = "prandtl_glauert"`): every *derivative* of CL,
//!   CY, Croll, Cm, Cn (the alpha, beta, rate and deflection terms) is multiplied by
//!   `sqrt(1 - M_ref^2) / sqrt(1 - min(M, mach_limit)^2)` (Anderson, *Modern Compressible
//!   Flow*, eq. 9.36). Not scaled: the constant terms (`cl0`, `cy0`, `croll0`, `cm0`,
//!   `cn0`, so a `cl0` table holding a whole lift curve stays as written), all drag terms
//!   and any term given as a Mach table (it holds its Mach dependence already). `M_ref`
//!   (`mach_reference`, default 0) is the Mach number of the data: Stengel's business jet
//!   normalises to M = 0.1734. `mach_limit` (default 0.95, factor 3.2) keeps the factor
//!   finite up to and beyond M = 1; the correction is meaningless above about M = 0.7.
//!   Stengel's own Mach model uses Helmbold factors per surface; write it with Mach tables.
//!
//! # Forces and moments (body axes, about the CG)
//!
//! With S, b, c the reference area, span and chord and qbar = rho V^2 / 2:
//!
//! * `force_axes = "wind"` (default): drag along -V, lift along -z of the stability axes,
//!   side force along the wind y axis (Stevens, Lewis & Johnson, *Aircraft Control and
//!   Simulation*, 3rd ed., sec. 2.3; JSBSim DRAG/SIDE/LIFT):
//!   `F = qbar S (-CD x_w + CY y_w - CL z_s)`, x_w = (ca cb, sb, sa cb),
//!   y_w = (-ca sb, cb, -sa sb), z_s = (-sa, 0, ca).
//! * `force_axes = "stability"`: Beard & McLain eq. 4.19,
//!   `X = qbar S (-CD ca + CL sa)`, `Y = qbar S CY`, `Z = qbar S (-CD sa - CL ca)`.
//!   Both agree at beta = 0.
//! * Moments `(qbar S b Croll, qbar S c Cm, qbar S b Cn)` in `moment_axes`; stability-axis
//!   moments are rotated into body axes, `L_b = L_s ca - N_s sa`, `N_b = L_s sa + N_s ca`
//!   (Stevens & Lewis eq. 2.3-1); then the moment of the force applied at the reference
//!   point, `moment_ref_m x F`, is added.
//! * The rates p, r in the rate terms are taken in the same axes as the moments:
//!   `p_s = p ca + r sa`, `r_s = r ca - p sa` for stability axes; body p, q, r otherwise.
//!
//! **No division by V.** The rate terms enter the forces as
//! `qbar * (w l / 2V) = rho V w l / 4`, so they fade out linearly as V -> 0 and at V = 0
//! every output force and moment is exactly zero; alpha and beta come from atan2 and are 0
//! there. A caller-supplied alpha-dot enters the same way (`rho V alpha_dot c / 4`).
//! Beyond stall, at any alpha in (-180, 180] deg and any beta, every output is finite
//! (tables clamp; the linear terms merely grow). NaN inputs give NaN outputs, never a panic.
//!
//! # `[aero]` keys
//!
//! | key | meaning |
//! |---|---|
//! | `s_ref_m2` | reference area, m^2 (required, > 0) |
//! | `b_ref_m` | reference span, m (required by `croll_*`, `cn_*`, `*_p`, `*_r`, `cd_polar.oswald_e`) |
//! | `cbar_ref_m` | reference chord, m (required by `cm_*`, `*_q`, `*_alpha_dot`) |
//! | `moment_ref_m` | `[x, y, z]` aero reference point minus CG, body FRD, m (default 0) |
//! | `force_axes` | `"wind"` (default) or `"stability"` |
//! | `moment_axes` | `"stability"` or `"body"`; required once a roll/yaw or p/r term is given |
//! | `mach_correction` | `"none"` (default) or `"prandtl_glauert"` |
//! | `mach_reference`, `mach_limit` | Prandtl-Glauert only: Mach of the data (0), upper limit (0.95) |
//! | `cl0 cl_alpha cl_q cl_alpha_dot cl_elevator cl_flap cl_stabilator` | lift |
//! | `cd0 cd_alpha cd_alpha2 cd_beta2 cd_q cd_elevator cd_flap` | drag (`cd_alpha2` x alpha^2, `cd_beta2` x beta^2) |
//! | `cy0 cy_beta cy_p cy_r cy_aileron cy_rudder` | side force |
//! | `croll0 croll_beta croll_p croll_r croll_aileron croll_rudder` | rolling moment |
//! | `cm0 cm_alpha cm_q cm_alpha_dot cm_elevator cm_flap cm_stabilator` | pitching moment |
//! | `cn0 cn_beta cn_p cn_r cn_aileron cn_rudder` | yawing moment |
//! | `[aero.cd_polar]` | `k` or `oswald_e`; `cl_min_drag` (0); `lift = "total"` or `"linear_alpha"` |
//! | `[aero.stall]` | `alpha0_deg`, `transition_rate_per_rad` |
//!
//! Every coefficient key defaults to 0. Signs follow [`Deflections`]: positive aileron is
//! right aileron trailing edge down, which rolls *left*. Beard & McLain's delta_a rolls
//! right (their C_ell_delta_a > 0), so their aileron derivatives enter with the sign
//! flipped (`croll_aileron = -C_ell_delta_a`, `cn_aileron = -C_n_delta_a`,
//! `cy_aileron = -C_Y_delta_a`); their elevator and rudder match ours.

pub mod coefficient;
pub mod config;
pub mod functions;

pub use coefficient::{Coefficient, CoefficientConfig, Table};
pub use config::{
    AeroConfig, CdPolarConfig, DEFAULT_MACH_LIMIT, ForceAxes, MachCorrection, MomentAxes,
    PolarLift, StallConfig,
};
pub use functions::{FunctionModel, TableConfig};

use crate::frames::{Vec3, planar_norm};

/// Control-surface deflections the aerodynamic model sees, rad (positive by the usual
/// conventions: trailing edge down for elevator and flaps, right aileron trailing edge down
/// for positive aileron (rolls left), trailing edge left for positive rudder (yaws left)).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Deflections {
    pub aileron_rad: f64,
    pub elevator_rad: f64,
    pub rudder_rad: f64,
    pub flap_rad: f64,
    /// All-moving tail (stabilator or trim surface), trailing edge down positive.
    pub stabilator_rad: f64,
}

/// What the aerodynamic model needs to know about the flight condition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AeroInput<'a> {
    /// Velocity of the CG relative to the air, body axes, m/s.
    pub v_air_b: Vec3,
    /// Body angular rate relative to the air mass (~ the Earth), rad/s.
    pub omega_b: Vec3,
    /// Rate of change of the angle of attack, rad/s.
    pub alpha_dot_rps: f64,
    pub density_kgpm3: f64,
    /// Speed of sound, m/s; if not > 0, the Mach number is taken as 0.
    pub speed_of_sound_mps: f64,
    pub deflections: Deflections,
    /// Height above the WGS-84 ellipsoid, m (read by the function form only).
    pub altitude_m: f64,
    /// The sanitised channel commands (the function form's `channel_N`; missing: 0).
    pub channels: &'a [f64],
    /// Each `[[surfaces]]` entry's deflection, rad, in airframe order (the function form's
    /// `<surface>_deflection_rad`; missing: 0).
    pub surface_rad: &'a [f64],
}

/// Aerodynamic force and moment about the CG in body axes, with the air data and the
/// coefficients behind them.
///
/// The coefficients are those of the model's own axes (CL, CD, CY in `force_axes`; Croll,
/// Cm, Cn in `moment_axes`, about the aero reference point), rate terms included:
/// `C = (force or moment) / (qbar S [b or c])`. At qbar = 0 they are the values without
/// the rate terms (which are then undefined); as V -> 0 their rate part grows like 1/V
/// while the forces it stands for vanish.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AeroOutput {
    pub force_b: Vec3,
    pub moment_b: Vec3,
    pub alpha_rad: f64,
    pub beta_rad: f64,
    pub tas_mps: f64,
    pub qbar_pa: f64,
    pub mach: f64,
    /// Lift coefficient CL.
    pub cl: f64,
    /// Drag coefficient CD.
    pub cd: f64,
    /// Side-force coefficient CY.
    pub cy: f64,
    /// Rolling-moment coefficient (C_l).
    pub croll: f64,
    /// Pitching-moment coefficient Cm.
    pub cm: f64,
    /// Yawing-moment coefficient Cn.
    pub cn: f64,
}

/// Terms of CL and Cm (longitudinal, with alpha-dot).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Lift {
    pub(crate) c0: Coefficient,
    pub(crate) alpha: Coefficient,
    pub(crate) q: Coefficient,
    pub(crate) alpha_dot: Coefficient,
    pub(crate) elevator: Coefficient,
    pub(crate) flap: Coefficient,
    pub(crate) stabilator: Coefficient,
}

/// The pitching-moment terms have the same shape as the lift terms.
pub(crate) type Pitch = Lift;

/// Terms of CD.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Drag {
    pub(crate) c0: Coefficient,
    pub(crate) alpha: Coefficient,
    pub(crate) alpha2: Coefficient,
    pub(crate) beta2: Coefficient,
    pub(crate) q: Coefficient,
    pub(crate) elevator: Coefficient,
    pub(crate) flap: Coefficient,
    pub(crate) polar: Option<Polar>,
}

/// Terms of CY, Croll and Cn.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Lateral {
    pub(crate) c0: Coefficient,
    pub(crate) beta: Coefficient,
    pub(crate) p: Coefficient,
    pub(crate) r: Coefficient,
    pub(crate) aileron: Coefficient,
    pub(crate) rudder: Coefficient,
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Polar {
    pub(crate) k: f64,
    pub(crate) cl_min_drag: f64,
    pub(crate) lift: PolarLift,
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Stall {
    pub(crate) alpha0_rad: f64,
    pub(crate) transition_rate_per_rad: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum MachModel {
    None,
    /// `reference_beta` = sqrt(1 - M_ref^2).
    PrandtlGlauert {
        reference_beta: f64,
        limit: f64,
    },
}

/// Validated aerodynamic model (built by [`AeroConfig::build`]).
#[derive(Clone, Debug, PartialEq)]
pub struct AeroModel {
    pub(crate) s_ref_m2: f64,
    /// 0 when not given (then no term uses it).
    pub(crate) b_ref_m: f64,
    /// 0 when not given (then no term uses it).
    pub(crate) cbar_ref_m: f64,
    pub(crate) moment_ref_m: Vec3,
    pub(crate) force_axes: ForceAxes,
    pub(crate) moment_axes: MomentAxes,
    pub(crate) mach: MachModel,
    pub(crate) lift: Lift,
    pub(crate) drag: Drag,
    pub(crate) side: Lateral,
    pub(crate) roll: Lateral,
    pub(crate) pitch: Pitch,
    pub(crate) yaw: Lateral,
    pub(crate) stall: Option<Stall>,
    /// Factors on the six coefficients' totals (CL, CD, CY, Cl, Cm, Cn), 1 as the file gives
    /// them; a varied vehicle ([`crate::variation`]) sets them.
    pub(crate) scale: [f64; 6],
    /// The function form ([`functions`]): when set, its coefficients replace the terms above
    /// (which are then all zero).
    pub(crate) functions: Option<Box<FunctionModel>>,
}

/// Factors on the aerodynamic coefficients' totals, as a Monte Carlo study of an aero
/// database disperses them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AeroScale {
    pub cl: f64,
    pub cd: f64,
    pub cy: f64,
    pub croll: f64,
    pub cm: f64,
    pub cn: f64,
}

/// Beard & McLain eq. 4.10 stall blending function sigma(alpha) in [0, 1]: ~0 below the
/// stall angle `alpha0_rad`, ~1 beyond it (on either side), transition rate `m_per_rad`.
/// Written as `1 - s1 s2` (see the module docs) so it is finite for every input.
pub fn stall_sigma(alpha_rad: f64, alpha0_rad: f64, m_per_rad: f64) -> f64 {
    let s1 = 1.0 / (1.0 + (m_per_rad * (alpha_rad - alpha0_rad)).exp());
    let s2 = 1.0 / (1.0 + (-m_per_rad * (alpha_rad + alpha0_rad)).exp());
    1.0 - s1 * s2
}

/// Flat-plate lift coefficient 2 sign(alpha) sin^2(alpha) cos(alpha)
/// (Beard & McLain eq. 4.9).
pub fn flat_plate_cl(alpha_rad: f64) -> f64 {
    let (s, c) = alpha_rad.sin_cos();
    2.0 * alpha_rad.signum() * s * s * c
}

/// Coefficients split into the part multiplied by qbar (`stat`) and the dimensional rate
/// part multiplied by rho V / 4 (`rate`, coefficient x rad/s x m), order
/// CL, CD, CY, Croll, Cm, Cn.
struct Terms {
    stat: [f64; 6],
    rate: [f64; 6],
}

impl AeroModel {
    /// Scale the coefficients' totals (1 for each leaves the model as built).
    pub fn set_scale(&mut self, k: AeroScale) {
        self.scale = [k.cl, k.cd, k.cy, k.croll, k.cm, k.cn];
    }

    /// Move the origin the reference point is measured from (the CG) by `d`, body FRD, m:
    /// the aero reference point is then `d` closer, its moment transfer `r x F` changes.
    pub fn shift_origin(&mut self, d: &Vec3) {
        self.moment_ref_m -= d;
    }

    /// Reference area S, m^2.
    pub fn s_ref_m2(&self) -> f64 {
        self.s_ref_m2
    }

    /// Reference span b, m (None if the file gave none).
    pub fn b_ref_m(&self) -> Option<f64> {
        (self.b_ref_m > 0.0).then_some(self.b_ref_m)
    }

    /// Reference chord cbar, m (None if the file gave none).
    pub fn cbar_ref_m(&self) -> Option<f64> {
        (self.cbar_ref_m > 0.0).then_some(self.cbar_ref_m)
    }

    /// Aspect ratio b^2 / S (None without a span).
    pub fn aspect_ratio(&self) -> Option<f64> {
        self.b_ref_m().map(|b| b * b / self.s_ref_m2)
    }

    /// Axes of the moment coefficients and of the rates in the rate terms.
    pub fn moment_axes(&self) -> MomentAxes {
        self.moment_axes
    }

    /// Axes of the force coefficients.
    pub fn force_axes(&self) -> ForceAxes {
        self.force_axes
    }

    /// Stall angle of `[aero.stall]`, rad.
    pub fn stall_alpha_rad(&self) -> Option<f64> {
        self.stall.as_ref().map(|s| s.alpha0_rad)
    }

    /// The factor multiplying the derivatives at Mach `mach` (1 without a Mach correction).
    pub fn mach_factor(&self, mach: f64) -> f64 {
        match self.mach {
            MachModel::None => 1.0,
            MachModel::PrandtlGlauert {
                reference_beta,
                limit,
            } => {
                let m = mach.min(limit);
                reference_beta / (1.0 - m * m).sqrt()
            }
        }
    }

    /// Whether the model lifts at all: a lift term is given, or the stall blend's flat-plate
    /// lift. A drag-only body (a multirotor's fuselage) does not, and has no neutral point.
    pub fn has_lift(&self) -> bool {
        let l = &self.lift;
        let terms = [
            &l.c0,
            &l.alpha,
            &l.q,
            &l.alpha_dot,
            &l.elevator,
            &l.flap,
            &l.stabilator,
        ];
        self.stall.is_some() || terms.iter().any(|c| c.constant() != Some(0.0))
    }

    /// Static margin as a fraction of cbar, `-cm_alpha/cl_alpha - x_ref/cbar` (Etkin & Reid
    /// eq. 2.3,14 with the aero reference point `x_ref` ahead of the CG counted
    /// destabilising; small-angle, lift only). Some only when `cm_alpha` and `cl_alpha` are
    /// constants, `cl_alpha > 0` and a chord is given. The Prandtl-Glauert factor scales
    /// both derivatives alike and cancels.
    pub fn static_margin(&self) -> Option<f64> {
        let cm_alpha = self.pitch.alpha.constant()?;
        let cl_alpha = self.lift.alpha.constant()?;
        let cbar = self.cbar_ref_m()?;
        (cl_alpha > 0.0).then(|| -cm_alpha / cl_alpha - self.moment_ref_m.x / cbar)
    }

    /// Static margin from the whole model at one flight condition: `-dCm_cg/dCL` by central
    /// differences in alpha (+-1e-4 rad) of the moment about the CG (reference offset,
    /// drag and tables included), zero rates and deflections, beta = 0. None without a
    /// chord or where dCL/dalpha <= 0 (e.g. beyond stall).
    pub fn static_margin_at(&self, alpha_rad: f64, mach: f64) -> Option<f64> {
        let cbar = self.cbar_ref_m()?;
        let h = 1e-4;
        let at = |a: f64| {
            // rho = 2, V = 1: qbar = 1, so the outputs are coefficients times S (and cbar).
            let out = forces(
                self,
                &AeroInput {
                    v_air_b: Vec3::new(a.cos(), 0.0, a.sin()),
                    omega_b: Vec3::zeros(),
                    alpha_dot_rps: 0.0,
                    density_kgpm3: 2.0,
                    speed_of_sound_mps: if mach > 0.0 {
                        1.0 / mach
                    } else {
                        f64::INFINITY
                    },
                    deflections: Deflections::default(),
                    altitude_m: 0.0,
                    channels: &[],
                    surface_rad: &[],
                },
            );
            (out.cl, out.moment_b.y / (self.s_ref_m2 * cbar))
        };
        let (cl_plus, cm_plus) = at(alpha_rad + h);
        let (cl_minus, cm_minus) = at(alpha_rad - h);
        let dcl = cl_plus - cl_minus;
        (dcl > 0.0).then(|| -(cm_plus - cm_minus) / dcl)
    }

    /// Append derived figures (reference geometry, wing loading, axes, static margin,
    /// stall) to a report for `sixdof check`.
    pub fn report_into(&self, out: &mut String, mass_kg: f64) {
        use std::fmt::Write;
        let lifts = self.has_lift();
        if lifts {
            let _ = writeln!(
                out,
                "reference area: {:.4} m^2, loading {:.2} kg/m^2 ({:.1} N/m^2)",
                self.s_ref_m2,
                mass_kg / self.s_ref_m2,
                mass_kg * crate::units::G0_MPS2 / self.s_ref_m2
            );
        } else {
            let _ = writeln!(
                out,
                "reference area: {:.4} m^2 (no lift terms: drag, side force and moments only)",
                self.s_ref_m2
            );
        }
        if let (Some(b), Some(ar)) = (self.b_ref_m(), self.aspect_ratio()) {
            let _ = writeln!(out, "reference span: {b:.4} m, aspect ratio {ar:.2}");
        }
        if let Some(c) = self.cbar_ref_m() {
            let _ = writeln!(out, "reference chord: {c:.4} m");
        }
        let r = self.moment_ref_m;
        let _ = writeln!(
            out,
            "aero axes: forces {:?}, moments {:?}; reference point {:.4} {:.4} {:.4} m from the CG",
            self.force_axes, self.moment_axes, r.x, r.y, r.z
        );
        if let MachModel::PrandtlGlauert {
            reference_beta,
            limit,
        } = self.mach
        {
            let m_ref = (1.0 - reference_beta * reference_beta).max(0.0).sqrt();
            let _ = writeln!(
                out,
                "Mach correction: Prandtl-Glauert, reference M {m_ref:.4}, limited to M {limit:.3} (factor {:.3})",
                self.mach_factor(limit)
            );
        }
        match (self.static_margin(), self.static_margin_at(0.0, 0.0)) {
            _ if !lifts => {
                let _ = writeln!(
                    out,
                    "static margin: n/a (no lift terms: a body with drag only, such as a \
                     sphere or a multirotor's fuselage, has no neutral point)"
                );
            }
            _ if self.cbar_ref_m().is_none() => {
                let _ = writeln!(
                    out,
                    "static margin: n/a (no reference chord, cbar_ref_m, to measure it in)"
                );
            }
            (Some(sm), _) => {
                let _ = writeln!(
                    out,
                    "static margin: {:.1} % of cbar (-cm_alpha/cl_alpha - x_ref/cbar)",
                    100.0 * sm
                );
            }
            (None, Some(sm)) => {
                let _ = writeln!(
                    out,
                    "static margin at alpha 0: {:.1} % of cbar (from the tables)",
                    100.0 * sm
                );
            }
            (None, None) => {
                let _ = writeln!(
                    out,
                    "static margin: n/a (the lift does not rise with alpha at alpha 0: no \
                     neutral point there)"
                );
            }
        }
        if let Some(s) = &self.stall {
            let _ = writeln!(
                out,
                "stall blend: alpha0 {:.2} deg, transition rate {:.1} /rad",
                s.alpha0_rad.to_degrees(),
                s.transition_rate_per_rad
            );
        }
    }

    /// Evaluate all terms. `pqr` are the rates in the moment axes; no allocation.
    #[allow(clippy::too_many_arguments)]
    fn terms(
        &self,
        alpha: f64,
        beta: f64,
        mach: f64,
        pqr: &Vec3,
        alpha_dot: f64,
        d: &Deflections,
    ) -> Terms {
        let pg = self.mach_factor(mach);
        let (b, c) = (self.b_ref_m, self.cbar_ref_m);
        let (p, q, r) = (pqr.x, pqr.y, pqr.z);
        let e = |k: &Coefficient| k.eval(alpha, mach);
        let s = |k: &Coefficient| k.eval_scaled(alpha, mach, pg);

        let lf = &self.lift;
        let cl_linear = e(&lf.c0) + s(&lf.alpha) * alpha;
        let cl_attached = match &self.stall {
            None => cl_linear,
            Some(st) => {
                let sigma = stall_sigma(alpha, st.alpha0_rad, st.transition_rate_per_rad);
                (1.0 - sigma) * cl_linear + sigma * flat_plate_cl(alpha)
            }
        };
        let cl_stat = cl_attached
            + s(&lf.elevator) * d.elevator_rad
            + s(&lf.flap) * d.flap_rad
            + s(&lf.stabilator) * d.stabilator_rad;
        let cl_rate = (s(&lf.q) * q + s(&lf.alpha_dot) * alpha_dot) * c;

        let dr = &self.drag;
        let mut cd_stat = e(&dr.c0)
            + e(&dr.alpha) * alpha
            + e(&dr.alpha2) * alpha * alpha
            + e(&dr.beta2) * beta * beta
            + e(&dr.elevator) * d.elevator_rad
            + e(&dr.flap) * d.flap_rad;
        if let Some(polar) = &dr.polar {
            let cl_polar = match polar.lift {
                PolarLift::Total => cl_stat,
                PolarLift::LinearAlpha => cl_linear,
            };
            let dcl = cl_polar - polar.cl_min_drag;
            cd_stat += polar.k * dcl * dcl;
        }
        let cd_rate = e(&dr.q) * q * c;

        let lateral = |t: &Lateral| -> (f64, f64) {
            let stat = e(&t.c0)
                + s(&t.beta) * beta
                + s(&t.aileron) * d.aileron_rad
                + s(&t.rudder) * d.rudder_rad;
            let rate = (s(&t.p) * p + s(&t.r) * r) * b;
            (stat, rate)
        };
        let (cy_stat, cy_rate) = lateral(&self.side);
        let (croll_stat, croll_rate) = lateral(&self.roll);
        let (cn_stat, cn_rate) = lateral(&self.yaw);

        let pt = &self.pitch;
        let cm_stat = e(&pt.c0)
            + s(&pt.alpha) * alpha
            + s(&pt.elevator) * d.elevator_rad
            + s(&pt.flap) * d.flap_rad
            + s(&pt.stabilator) * d.stabilator_rad;
        let cm_rate = (s(&pt.q) * q + s(&pt.alpha_dot) * alpha_dot) * c;

        Terms {
            stat: [cl_stat, cd_stat, cy_stat, croll_stat, cm_stat, cn_stat],
            rate: [cl_rate, cd_rate, cy_rate, croll_rate, cm_rate, cn_rate],
        }
    }
}

/// Air data of an air-relative velocity: (alpha, beta, V). alpha = atan2(w, u),
/// beta = atan2(v, sqrt(u^2 + w^2)) (Stevens & Lewis eq. 2.3-6 in its atan2 form, valid at
/// every attitude); both 0 at V = 0.
pub fn air_data(v_air_b: &Vec3) -> (f64, f64, f64) {
    let v = v_air_b.norm();
    let alpha = v_air_b.z.atan2(v_air_b.x);
    let beta = v_air_b.y.atan2(planar_norm(v_air_b.x, v_air_b.z));
    (alpha, beta, v)
}

/// Aerodynamic force and moment about the CG, body axes (see the module docs for the
/// equations). Pure; finite for every finite input, zero at V = 0. A function-form model
/// gets fresh registers here (an allocation); a simulation keeps its own
/// ([`AeroModel::registers`], [`forces_in`]).
pub fn forces(model: &AeroModel, input: &AeroInput) -> AeroOutput {
    forces_with_air_data(model, input, air_data(&input.v_air_b))
}

/// [`forces`] with the air data `(alpha, beta, V)` of `input.v_air_b` ([`air_data`])
/// already known.
pub fn forces_with_air_data(
    model: &AeroModel,
    input: &AeroInput,
    air: (f64, f64, f64),
) -> AeroOutput {
    forces_in(model, input, air, &mut model.registers())
}

impl AeroModel {
    /// Registers for [`forces_in`]: the function form's register file (empty for the
    /// derivative form, which needs none).
    pub fn registers(&self) -> Vec<f64> {
        self.functions
            .as_ref()
            .map_or_else(Vec::new, |f| f.registers())
    }

    /// The function form, when the model is written as functions.
    pub fn functions(&self) -> Option<&FunctionModel> {
        self.functions.as_deref()
    }
}

/// [`forces_with_air_data`] in `registers` (from [`AeroModel::registers`] of the same model):
/// no allocation.
pub fn forces_in(
    model: &AeroModel,
    input: &AeroInput,
    (alpha, beta, v): (f64, f64, f64),
    registers: &mut [f64],
) -> AeroOutput {
    let rho = input.density_kgpm3;
    let qbar = 0.5 * rho * v * v;
    let mach = if input.speed_of_sound_mps > 0.0 {
        v / input.speed_of_sound_mps
    } else {
        0.0
    };
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    let w = &input.omega_b;
    let pqr = match model.moment_axes {
        MomentAxes::Body => *w,
        MomentAxes::Stability => Vec3::new(w.x * ca + w.z * sa, w.y, w.z * ca - w.x * sa),
    };
    let k = &model.scale;
    // "Pressures" qbar C (Pa): force = S x this, moment = S x length x this; and the
    // coefficients where qbar = 0.
    let (pressure, at_rest): ([f64; 6], [f64; 6]) = match &model.functions {
        None => {
            let t = model.terms(
                alpha,
                beta,
                mach,
                &pqr,
                input.alpha_dot_rps,
                &input.deflections,
            );
            // qbar (w l / 2V) = rho V w l / 4: the rate terms without a division by V.
            let rate_pressure = 0.25 * rho * v;
            (
                std::array::from_fn(|i| k[i] * (qbar * t.stat[i] + rate_pressure * t.rate[i])),
                std::array::from_fn(|i| k[i] * t.stat[i]),
            )
        }
        Some(f) => {
            let c = function_coefficients(
                model,
                f,
                input,
                [alpha, beta, v, qbar, mach],
                &pqr,
                registers,
            );
            let c = scaled(model.force_axes, k, c, sa, ca);
            let p = if qbar == 0.0 {
                [0.0; 6]
            } else {
                c.map(|ci| qbar * ci)
            };
            (p, c)
        }
    };
    let s = model.s_ref_m2;
    let (f0, f1, f2) = (s * pressure[0], s * pressure[1], s * pressure[2]);
    let z_s = Vec3::new(-sa, 0.0, ca);
    let force_b = match model.force_axes {
        ForceAxes::Wind => {
            // lift, drag, side
            let x_w = Vec3::new(ca * cb, sb, sa * cb);
            let y_w = Vec3::new(-ca * sb, cb, -sa * sb);
            -f1 * x_w + f2 * y_w - f0 * z_s
        }
        ForceAxes::Stability => {
            let x_s = Vec3::new(ca, 0.0, sa);
            -f1 * x_s + f2 * Vec3::y() - f0 * z_s
        }
        ForceAxes::Body => Vec3::new(f0, f1, f2),
    };
    let roll = s * model.b_ref_m * pressure[3];
    let pitch = s * model.cbar_ref_m * pressure[4];
    let yaw = s * model.b_ref_m * pressure[5];
    let moment_ref = match model.moment_axes {
        MomentAxes::Body => Vec3::new(roll, pitch, yaw),
        MomentAxes::Stability => Vec3::new(roll * ca - yaw * sa, pitch, roll * sa + yaw * ca),
    };
    let moment_b = moment_ref + model.moment_ref_m.cross(&force_b);

    let mut coefficient: [f64; 6] = if qbar > 0.0 {
        std::array::from_fn(|i| pressure[i] / qbar)
    } else {
        at_rest
    };
    if model.force_axes == ForceAxes::Body {
        // report lift and drag (stability axes) and side force, as for the other axes
        let (cx, cy, cz) = (coefficient[0], coefficient[1], coefficient[2]);
        coefficient[0] = cx * sa - cz * ca;
        coefficient[1] = -cx * ca - cz * sa;
        coefficient[2] = cy;
    }
    AeroOutput {
        force_b,
        moment_b,
        alpha_rad: alpha,
        beta_rad: beta,
        tas_mps: v,
        qbar_pa: qbar,
        mach,
        cl: coefficient[0],
        cd: coefficient[1],
        cy: coefficient[2],
        croll: coefficient[3],
        cm: coefficient[4],
        cn: coefficient[5],
    }
}

/// The function form's six coefficients at one flight condition; `air` is alpha, beta, V,
/// qbar, Mach and `pqr` the rates in the moment axes.
fn function_coefficients(
    model: &AeroModel,
    f: &FunctionModel,
    input: &AeroInput,
    air: [f64; 5],
    pqr: &Vec3,
    registers: &mut [f64],
) -> [f64; 6] {
    let [alpha, beta, v, qbar, mach] = air;
    let (b, c) = (model.b_ref_m, model.cbar_ref_m);
    // nondimensional rates w l / 2V, 0 at V = 0 where they are not defined
    let half_over_v = if v > 0.0 { 0.5 / v } else { 0.0 };
    let hat = |rate: f64, length: f64| rate * length * half_over_v;
    let d = &input.deflections;
    let values = [
        alpha,
        beta,
        alpha.to_degrees(),
        beta.to_degrees(),
        input.alpha_dot_rps,
        v,
        mach,
        qbar,
        input.density_kgpm3,
        input.speed_of_sound_mps,
        input.altitude_m,
        pqr.x,
        pqr.y,
        pqr.z,
        hat(pqr.x, b),
        hat(pqr.y, c),
        hat(pqr.z, b),
        hat(input.alpha_dot_rps, c),
        d.aileron_rad,
        d.elevator_rad,
        d.rudder_rad,
        d.flap_rad,
        d.stabilator_rad,
    ];
    f.coefficients(
        registers,
        &functions::Variables { values },
        input.channels,
        input.surface_rad,
    )
}

/// The coefficient factors of a varied vehicle applied: directly to lift, drag, side force
/// and the moments; a body-axis model's CX, CZ are turned into stability-axis lift and drag
/// (`CL = CX sin a - CZ cos a`, `CD = -CX cos a - CZ sin a`), scaled and turned back.
fn scaled(axes: ForceAxes, k: &[f64; 6], c: [f64; 6], sa: f64, ca: f64) -> [f64; 6] {
    if *k == [1.0; 6] {
        return c;
    }
    let mut out: [f64; 6] = std::array::from_fn(|i| k[i] * c[i]);
    if axes == ForceAxes::Body {
        let (cx, cz) = (c[0], c[2]);
        let cl = k[0] * (cx * sa - cz * ca);
        let cd = k[1] * (-cx * ca - cz * sa);
        out[0] = -cd * ca + cl * sa;
        out[1] = k[2] * c[1];
        out[2] = -cd * sa - cl * ca;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(toml_text: &str) -> AeroModel {
        let cfg: AeroConfig = toml::from_str(toml_text).expect("parse");
        cfg.build().expect("build")
    }

    fn input(v_air_b: Vec3, omega_b: Vec3) -> AeroInput<'static> {
        AeroInput {
            v_air_b,
            omega_b,
            alpha_dot_rps: 0.0,
            density_kgpm3: 1.225,
            speed_of_sound_mps: 340.294,
            deflections: Deflections::default(),
            altitude_m: 0.0,
            channels: &[],
            surface_rad: &[],
        }
    }

    #[test]
    fn stable_sigma_equals_beard_mclain_eq_4_10_as_written() {
        // Where eq. 4.10 as printed does not overflow, the rewritten form must agree to
        // rounding (1e-12 absolute on a quantity in [0, 1]).
        let (a0, m) = (0.4712, 50.0);
        for deg in [-40.0f64, -27.0, -10.0, 0.0, 5.0, 20.0, 27.0, 30.0, 60.0] {
            let a: f64 = deg.to_radians();
            let e1 = (-m * (a - a0)).exp();
            let e2 = (m * (a + a0)).exp();
            let printed = (1.0 + e1 + e2) / ((1.0 + e1) * (1.0 + e2));
            assert!(
                (stall_sigma(a, a0, m) - printed).abs() < 1e-12,
                "alpha {deg} deg"
            );
        }
    }

    #[test]
    fn sigma_is_finite_where_the_printed_form_is_inf_over_inf() {
        // M = 1000 /rad at alpha = 180 deg: e^{M(a + a0)} = e^3600 overflows in eq. 4.10.
        let s = stall_sigma(std::f64::consts::PI, 0.4712, 1000.0);
        assert_eq!(s, 1.0);
        let s = stall_sigma(-std::f64::consts::PI, 0.4712, 1000.0);
        assert_eq!(s, 1.0);
        assert!(stall_sigma(0.0, 0.4712, 1000.0) < 1e-100);
    }

    #[test]
    fn stability_axis_rates_feed_the_rate_terms() {
        // Pure body roll p = 1 rad/s at alpha = 30 deg, stability axes, croll_p = -1 only:
        // p_s = p cos(a) = 0.8660; L_s = qbar S b croll_p p_s b/2V; body
        // L_b = L_s cos(a), N_b = L_s sin(a) (Stevens & Lewis eq. 2.3-1). Rounding: 1e-12.
        let m = model("s_ref_m2 = 2.0\nb_ref_m = 4.0\nmoment_axes = \"stability\"\ncroll_p = -1.0");
        let a = 30f64.to_radians();
        let v = 20.0;
        let out = forces(
            &m,
            &input(
                v * Vec3::new(a.cos(), 0.0, a.sin()),
                Vec3::new(1.0, 0.0, 0.0),
            ),
        );
        let qbar = 0.5 * 1.225 * v * v;
        let croll_p = -1.0;
        let l_s = qbar * 2.0 * 4.0 * croll_p * (a.cos() * 4.0 / (2.0 * v));
        assert!((out.moment_b.x - l_s * a.cos()).abs() < 1e-12 * l_s.abs());
        assert!((out.moment_b.z - l_s * a.sin()).abs() < 1e-12 * l_s.abs());
        assert!(out.moment_b.y.abs() < 1e-15);
    }

    #[test]
    fn flat_plate_lift_peaks_near_54_7_deg() {
        // max of 2 sin^2 a cos a at tan^2 a = 2, a = 54.7356 deg, value 4/(3 sqrt 3) = 0.7698.
        let a = 2f64.sqrt().atan();
        assert!((flat_plate_cl(a) - 4.0 / (3.0 * 3f64.sqrt())).abs() < 1e-15);
        assert!((flat_plate_cl(-a) + 4.0 / (3.0 * 3f64.sqrt())).abs() < 1e-15);
    }
}
