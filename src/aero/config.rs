//! `[aero]` of an airframe file: the schema and its validation. The model it builds and the
//! equations are in the parent module ([`crate::aero`]); the key list is documented there.
//!
//! May use: [`crate::config`], [`crate::frames`] and the rest of [`crate::aero`]; nothing
//! above physics.

use super::coefficient::{Coefficient, CoefficientConfig};
use super::functions::{FunctionModel, References, TableConfig};
use super::{AeroModel, Drag, Lateral, Lift, MachModel, Pitch, Polar, Stall};
use crate::config::ValidationError;
use crate::frames::Vec3;
use serde::Deserialize;
use std::collections::BTreeMap;

/// Axes of the aerodynamic force coefficients CL, CD, CY.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForceAxes {
    /// Drag along -V, side force along the wind y axis, lift along -z of the stability
    /// axes (JSBSim's DRAG/SIDE/LIFT; Stevens & Lewis 3rd ed. sec. 2.3). Exact for any beta.
    #[default]
    Wind,
    /// Drag along -x and lift along -z of the stability axes, side force along body y
    /// (Beard & McLain eq. 4.19); equal to `wind` at beta = 0.
    Stability,
    /// Body axes: CX forward, CY right, CZ down (NASA's F-16, Stevens & Lewis sec. 2.3).
    /// Function form only (`cx`, `cy`, `cz` in `[aero.functions]`).
    Body,
}

/// Axes of the moment coefficients Cl (roll), Cm, Cn, and of the rates p, r in their
/// rate terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MomentAxes {
    /// Stability axes (Etkin, Roskam, Stengel, NASA derivative tables): the moments are
    /// rotated by alpha into body axes, and p, r are the stability-axis rates.
    Stability,
    /// Body axes (Beard & McLain ch. 4, NESC brick): body moments and body rates.
    Body,
}

/// Compressibility correction of the derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MachCorrection {
    #[default]
    None,
    /// Prandtl-Glauert: derivatives scaled by sqrt(1 - M_ref^2) / sqrt(1 - M^2).
    PrandtlGlauert,
}

/// Which lift coefficient the drag polar squares.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PolarLift {
    /// The model's lift without its rate terms: stall blend, deflections and all.
    #[default]
    Total,
    /// `cl0 + cl_alpha * alpha` only, as Beard & McLain eq. 4.11 (no stall blend).
    LinearAlpha,
}

/// `[aero.cd_polar]`: induced drag `k (CL - cl_min_drag)^2`, added to the drag terms.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CdPolarConfig {
    /// Induced-drag factor k; or give `oswald_e` instead.
    pub k: Option<f64>,
    /// Oswald efficiency e: k = 1 / (pi e AR), AR = b_ref^2 / s_ref (needs `b_ref_m`).
    pub oswald_e: Option<f64>,
    /// Lift coefficient of minimum drag (default 0).
    #[serde(default)]
    pub cl_min_drag: f64,
    #[serde(default)]
    pub lift: PolarLift,
}

/// `[aero.stall]`: Beard & McLain eq. 4.9-4.10 blend of the linear lift into flat-plate
/// lift 2 sign(alpha) sin^2(alpha) cos(alpha).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StallConfig {
    /// Stall angle alpha0, deg, in (0, 90).
    pub alpha0_deg: f64,
    /// Transition rate M of the sigmoid, per rad (Beard & McLain's Aerosonde: 50).
    pub transition_rate_per_rad: f64,
}

/// `[aero]` of an airframe file. See [`crate::aero`] for the meaning of every key.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AeroConfig {
    pub s_ref_m2: f64,
    pub b_ref_m: Option<f64>,
    pub cbar_ref_m: Option<f64>,
    /// Aerodynamic reference point minus CG, body FRD, m.
    #[serde(default)]
    pub moment_ref_m: [f64; 3],
    #[serde(default)]
    pub force_axes: ForceAxes,
    pub moment_axes: Option<MomentAxes>,
    #[serde(default)]
    pub mach_correction: MachCorrection,
    pub mach_reference: Option<f64>,
    pub mach_limit: Option<f64>,

    // lift CL
    #[serde(default)]
    pub cl0: CoefficientConfig,
    #[serde(default)]
    pub cl_alpha: CoefficientConfig,
    #[serde(default)]
    pub cl_q: CoefficientConfig,
    #[serde(default)]
    pub cl_alpha_dot: CoefficientConfig,
    #[serde(default)]
    pub cl_elevator: CoefficientConfig,
    #[serde(default)]
    pub cl_flap: CoefficientConfig,
    #[serde(default)]
    pub cl_stabilator: CoefficientConfig,

    // drag CD
    #[serde(default)]
    pub cd0: CoefficientConfig,
    #[serde(default)]
    pub cd_alpha: CoefficientConfig,
    #[serde(default)]
    pub cd_alpha2: CoefficientConfig,
    #[serde(default)]
    pub cd_beta2: CoefficientConfig,
    #[serde(default)]
    pub cd_q: CoefficientConfig,
    #[serde(default)]
    pub cd_elevator: CoefficientConfig,
    #[serde(default)]
    pub cd_flap: CoefficientConfig,
    pub cd_polar: Option<CdPolarConfig>,

    // side force CY
    #[serde(default)]
    pub cy0: CoefficientConfig,
    #[serde(default)]
    pub cy_beta: CoefficientConfig,
    #[serde(default)]
    pub cy_p: CoefficientConfig,
    #[serde(default)]
    pub cy_r: CoefficientConfig,
    #[serde(default)]
    pub cy_aileron: CoefficientConfig,
    #[serde(default)]
    pub cy_rudder: CoefficientConfig,

    // rolling moment Cl ("croll", never to be confused with lift "cl")
    #[serde(default)]
    pub croll0: CoefficientConfig,
    #[serde(default)]
    pub croll_beta: CoefficientConfig,
    #[serde(default)]
    pub croll_p: CoefficientConfig,
    #[serde(default)]
    pub croll_r: CoefficientConfig,
    #[serde(default)]
    pub croll_aileron: CoefficientConfig,
    #[serde(default)]
    pub croll_rudder: CoefficientConfig,

    // pitching moment Cm
    #[serde(default)]
    pub cm0: CoefficientConfig,
    #[serde(default)]
    pub cm_alpha: CoefficientConfig,
    #[serde(default)]
    pub cm_q: CoefficientConfig,
    #[serde(default)]
    pub cm_alpha_dot: CoefficientConfig,
    #[serde(default)]
    pub cm_elevator: CoefficientConfig,
    #[serde(default)]
    pub cm_flap: CoefficientConfig,
    #[serde(default)]
    pub cm_stabilator: CoefficientConfig,

    // yawing moment Cn
    #[serde(default)]
    pub cn0: CoefficientConfig,
    #[serde(default)]
    pub cn_beta: CoefficientConfig,
    #[serde(default)]
    pub cn_p: CoefficientConfig,
    #[serde(default)]
    pub cn_r: CoefficientConfig,
    #[serde(default)]
    pub cn_aileron: CoefficientConfig,
    #[serde(default)]
    pub cn_rudder: CoefficientConfig,

    pub stall: Option<StallConfig>,

    /// The function form: coefficients as expressions (see [`super::functions`]); when
    /// given, it replaces every derivative term.
    #[serde(default)]
    pub functions: BTreeMap<String, String>,
    /// Gridded tables the functions call by name.
    #[serde(default)]
    pub tables: BTreeMap<String, TableConfig>,
}

/// Default upper limit of the Mach number in the Prandtl-Glauert factor: at 0.95 the factor
/// is 3.2, and linear theory is already far outside its range (transonic flow from about
/// M = 0.7 on); the limit only keeps the factor finite up to and beyond M = 1.
pub const DEFAULT_MACH_LIMIT: f64 = 0.95;

fn positive(key_path: &str, v: f64) -> Result<f64, ValidationError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ValidationError::new(
            key_path,
            format!("must be a finite number > 0, got {v}"),
        ))
    }
}

impl AeroConfig {
    fn coefficient_keys(&self) -> [(&'static str, &CoefficientConfig); 39] {
        [
            ("cl0", &self.cl0),
            ("cl_alpha", &self.cl_alpha),
            ("cl_q", &self.cl_q),
            ("cl_alpha_dot", &self.cl_alpha_dot),
            ("cl_elevator", &self.cl_elevator),
            ("cl_flap", &self.cl_flap),
            ("cl_stabilator", &self.cl_stabilator),
            ("cd0", &self.cd0),
            ("cd_alpha", &self.cd_alpha),
            ("cd_alpha2", &self.cd_alpha2),
            ("cd_beta2", &self.cd_beta2),
            ("cd_q", &self.cd_q),
            ("cd_elevator", &self.cd_elevator),
            ("cd_flap", &self.cd_flap),
            ("cy0", &self.cy0),
            ("cy_beta", &self.cy_beta),
            ("cy_p", &self.cy_p),
            ("cy_r", &self.cy_r),
            ("cy_aileron", &self.cy_aileron),
            ("cy_rudder", &self.cy_rudder),
            ("croll0", &self.croll0),
            ("croll_beta", &self.croll_beta),
            ("croll_p", &self.croll_p),
            ("croll_r", &self.croll_r),
            ("croll_aileron", &self.croll_aileron),
            ("croll_rudder", &self.croll_rudder),
            ("cm0", &self.cm0),
            ("cm_alpha", &self.cm_alpha),
            ("cm_q", &self.cm_q),
            ("cm_alpha_dot", &self.cm_alpha_dot),
            ("cm_elevator", &self.cm_elevator),
            ("cm_flap", &self.cm_flap),
            ("cm_stabilator", &self.cm_stabilator),
            ("cn0", &self.cn0),
            ("cn_beta", &self.cn_beta),
            ("cn_p", &self.cn_p),
            ("cn_r", &self.cn_r),
            ("cn_aileron", &self.cn_aileron),
            ("cn_rudder", &self.cn_rudder),
        ]
    }

    /// Validate and build the model. Errors carry the dotted key path (`aero.cm_alpha.value`).
    ///
    /// Beyond the per-key rules (positive reference lengths, finite numbers, valid tables):
    /// `b_ref_m` is required once a rolling- or yawing-moment term, a p or r rate term or
    /// `cd_polar.oswald_e` is given; `cbar_ref_m` once a pitching-moment term or a q or
    /// alpha-dot term is given; `moment_axes` once a rolling- or yawing-moment term or a p
    /// or r term is given (there is no safe default: texts differ; pitch is the same in
    /// both).
    pub fn build(&self) -> Result<AeroModel, ValidationError> {
        self.build_for(&[])
    }

    /// As [`AeroConfig::build`], for an airframe with the `[[surfaces]]` named `surfaces`
    /// (their deflections are variables of the function form).
    pub fn build_for(&self, surfaces: &[&str]) -> Result<AeroModel, ValidationError> {
        let s_ref_m2 = positive("aero.s_ref_m2", self.s_ref_m2)?;
        if !self.functions.is_empty() || !self.tables.is_empty() {
            return self.build_functions(s_ref_m2, surfaces);
        }
        if self.force_axes == ForceAxes::Body {
            return Err(ValidationError::new(
                "aero.force_axes",
                "body-axis force coefficients are given as functions: cx, cy, cz in \
                 [aero.functions]; the derivative form is in \"wind\" or \"stability\" axes",
            ));
        }
        let keys = self.coefficient_keys();
        // The first given term (as "aero.<key>") whose key satisfies `wanted`.
        let first_given = |wanted: &dyn Fn(&str) -> bool| {
            keys.iter()
                .find(|(k, c)| wanted(k) && c.is_given())
                .map(|(k, _)| format!("aero.{k}"))
        };
        // Which reference lengths and axes the given terms need.
        let uses_b_or_axes = |k: &str| {
            k.starts_with("croll") || k.starts_with("cn") || k.ends_with("_p") || k.ends_with("_r")
        };
        let needs_b = first_given(&uses_b_or_axes);
        let needs_c = first_given(&|k: &str| {
            k.starts_with("cm") || k.ends_with("_q") || k.ends_with("_alpha_dot")
        });
        let needs_axes = first_given(&uses_b_or_axes);

        let b_ref_m = match self.b_ref_m {
            Some(b) => positive("aero.b_ref_m", b)?,
            None => {
                let polar_e = self.cd_polar.as_ref().is_some_and(|p| p.oswald_e.is_some());
                if let Some(user) =
                    needs_b.or_else(|| polar_e.then(|| "aero.cd_polar.oswald_e".to_string()))
                {
                    return Err(ValidationError::new(
                        "aero.b_ref_m",
                        format!("the reference span is required because {user} is given"),
                    ));
                }
                0.0
            }
        };
        let cbar_ref_m = match self.cbar_ref_m {
            Some(c) => positive("aero.cbar_ref_m", c)?,
            None => {
                if let Some(user) = needs_c {
                    return Err(ValidationError::new(
                        "aero.cbar_ref_m",
                        format!("the reference chord is required because {user} is given"),
                    ));
                }
                0.0
            }
        };
        let moment_axes = match (self.moment_axes, needs_axes) {
            (Some(a), _) => a,
            (None, None) => MomentAxes::Body, // no moment or p/r term: the choice is moot
            (None, Some(user)) => {
                return Err(ValidationError::new(
                    "aero.moment_axes",
                    format!(
                        "required because {user} is given: \"stability\" (moments and p, r in stability \
                         axes, as most derivative tables) or \"body\" (as Beard & McLain)"
                    ),
                ));
            }
        };

        if let Some(i) = (0..3).find(|&i| !self.moment_ref_m[i].is_finite()) {
            return Err(ValidationError::new(
                "aero.moment_ref_m",
                format!("component {i} is not a finite number"),
            ));
        }

        let mach = match self.mach_correction {
            MachCorrection::None => {
                if self.mach_reference.is_some() || self.mach_limit.is_some() {
                    let key = if self.mach_reference.is_some() {
                        "aero.mach_reference"
                    } else {
                        "aero.mach_limit"
                    };
                    return Err(ValidationError::new(
                        key,
                        "only meaningful with mach_correction = \"prandtl_glauert\"",
                    ));
                }
                MachModel::None
            }
            MachCorrection::PrandtlGlauert => {
                let limit = self.mach_limit.unwrap_or(DEFAULT_MACH_LIMIT);
                if !(limit > 0.0 && limit < 1.0) {
                    return Err(ValidationError::new(
                        "aero.mach_limit",
                        format!("must lie in (0, 1), got {limit}"),
                    ));
                }
                let reference = self.mach_reference.unwrap_or(0.0);
                if !(reference >= 0.0 && reference < limit) {
                    return Err(ValidationError::new(
                        "aero.mach_reference",
                        format!("must lie in [0, mach_limit = {limit}), got {reference}"),
                    ));
                }
                MachModel::PrandtlGlauert {
                    reference_beta: (1.0 - reference * reference).sqrt(),
                    limit,
                }
            }
        };

        let polar = match &self.cd_polar {
            None => None,
            Some(p) => {
                let k = match (p.k, p.oswald_e) {
                    (Some(k), None) => {
                        if !(k.is_finite() && k >= 0.0) {
                            return Err(ValidationError::new(
                                "aero.cd_polar.k",
                                format!("must be finite and >= 0, got {k}"),
                            ));
                        }
                        k
                    }
                    (None, Some(e)) => {
                        let e = positive("aero.cd_polar.oswald_e", e)?;
                        let aspect_ratio = b_ref_m * b_ref_m / s_ref_m2;
                        1.0 / (std::f64::consts::PI * e * aspect_ratio)
                    }
                    _ => {
                        return Err(ValidationError::new(
                            "aero.cd_polar",
                            "give exactly one of `k` (induced-drag factor) or `oswald_e` (k = 1/(pi e AR))",
                        ));
                    }
                };
                if !p.cl_min_drag.is_finite() {
                    return Err(ValidationError::new(
                        "aero.cd_polar.cl_min_drag",
                        "must be a finite number",
                    ));
                }
                Some(Polar {
                    k,
                    cl_min_drag: p.cl_min_drag,
                    lift: p.lift,
                })
            }
        };

        let stall = match &self.stall {
            None => None,
            Some(s) => {
                if !(s.alpha0_deg.is_finite() && s.alpha0_deg > 0.0 && s.alpha0_deg < 90.0) {
                    return Err(ValidationError::new(
                        "aero.stall.alpha0_deg",
                        format!("must lie in (0, 90) deg, got {}", s.alpha0_deg),
                    ));
                }
                Some(Stall {
                    alpha0_rad: s.alpha0_deg.to_radians(),
                    transition_rate_per_rad: positive(
                        "aero.stall.transition_rate_per_rad",
                        s.transition_rate_per_rad,
                    )?,
                })
            }
        };

        let b = |name: &str, c: &CoefficientConfig| -> Result<Coefficient, ValidationError> {
            c.build(&format!("aero.{name}"))
        };
        Ok(AeroModel {
            s_ref_m2,
            b_ref_m,
            cbar_ref_m,
            moment_ref_m: Vec3::new(
                self.moment_ref_m[0],
                self.moment_ref_m[1],
                self.moment_ref_m[2],
            ),
            force_axes: self.force_axes,
            scale: [1.0; 6],
            moment_axes,
            mach,
            lift: Lift {
                c0: b("cl0", &self.cl0)?,
                alpha: b("cl_alpha", &self.cl_alpha)?,
                q: b("cl_q", &self.cl_q)?,
                alpha_dot: b("cl_alpha_dot", &self.cl_alpha_dot)?,
                elevator: b("cl_elevator", &self.cl_elevator)?,
                flap: b("cl_flap", &self.cl_flap)?,
                stabilator: b("cl_stabilator", &self.cl_stabilator)?,
            },
            drag: Drag {
                c0: b("cd0", &self.cd0)?,
                alpha: b("cd_alpha", &self.cd_alpha)?,
                alpha2: b("cd_alpha2", &self.cd_alpha2)?,
                beta2: b("cd_beta2", &self.cd_beta2)?,
                q: b("cd_q", &self.cd_q)?,
                elevator: b("cd_elevator", &self.cd_elevator)?,
                flap: b("cd_flap", &self.cd_flap)?,
                polar,
            },
            side: Lateral {
                c0: b("cy0", &self.cy0)?,
                beta: b("cy_beta", &self.cy_beta)?,
                p: b("cy_p", &self.cy_p)?,
                r: b("cy_r", &self.cy_r)?,
                aileron: b("cy_aileron", &self.cy_aileron)?,
                rudder: b("cy_rudder", &self.cy_rudder)?,
            },
            roll: Lateral {
                c0: b("croll0", &self.croll0)?,
                beta: b("croll_beta", &self.croll_beta)?,
                p: b("croll_p", &self.croll_p)?,
                r: b("croll_r", &self.croll_r)?,
                aileron: b("croll_aileron", &self.croll_aileron)?,
                rudder: b("croll_rudder", &self.croll_rudder)?,
            },
            pitch: Pitch {
                c0: b("cm0", &self.cm0)?,
                alpha: b("cm_alpha", &self.cm_alpha)?,
                q: b("cm_q", &self.cm_q)?,
                alpha_dot: b("cm_alpha_dot", &self.cm_alpha_dot)?,
                elevator: b("cm_elevator", &self.cm_elevator)?,
                flap: b("cm_flap", &self.cm_flap)?,
                stabilator: b("cm_stabilator", &self.cm_stabilator)?,
            },
            yaw: Lateral {
                c0: b("cn0", &self.cn0)?,
                beta: b("cn_beta", &self.cn_beta)?,
                p: b("cn_p", &self.cn_p)?,
                r: b("cn_r", &self.cn_r)?,
                aileron: b("cn_aileron", &self.cn_aileron)?,
                rudder: b("cn_rudder", &self.cn_rudder)?,
            },
            stall,
            functions: None,
        })
    }
}

impl AeroConfig {
    /// The function form: `[aero.functions]` and `[aero.tables]`, with the reference
    /// geometry and axes of the derivative form; every derivative key, the polar, the stall
    /// blend and the Mach correction are refused (a function writes them).
    fn build_functions(
        &self,
        s_ref_m2: f64,
        surfaces: &[&str],
    ) -> Result<AeroModel, ValidationError> {
        let refused = |key: &str| {
            ValidationError::new(
                format!("aero.{key}"),
                "the function form ([aero.functions]) replaces the derivative terms: write this \
                 term into a function, or leave out [aero.functions]",
            )
        };
        if let Some((k, _)) = self.coefficient_keys().iter().find(|(_, c)| c.is_given()) {
            return Err(refused(k));
        }
        for (given, key) in [
            (self.cd_polar.is_some(), "cd_polar"),
            (self.stall.is_some(), "stall"),
            (
                self.mach_correction != MachCorrection::None,
                "mach_correction",
            ),
            (self.mach_reference.is_some(), "mach_reference"),
            (self.mach_limit.is_some(), "mach_limit"),
        ] {
            if given {
                return Err(refused(key));
            }
        }
        if self.functions.is_empty() {
            return Err(ValidationError::new(
                "aero.tables",
                "tables are read by functions: give [aero.functions] too",
            ));
        }
        let b_ref_m = self
            .b_ref_m
            .map(|b| positive("aero.b_ref_m", b))
            .transpose()?;
        let cbar_ref_m = self
            .cbar_ref_m
            .map(|c| positive("aero.cbar_ref_m", c))
            .transpose()?;
        if let Some(i) = (0..3).find(|&i| !self.moment_ref_m[i].is_finite()) {
            return Err(ValidationError::new(
                "aero.moment_ref_m",
                format!("component {i} is not a finite number"),
            ));
        }
        let model = FunctionModel::build(
            &self.functions,
            &self.tables,
            self.force_axes,
            &References {
                s_ref_m2,
                b_ref_m,
                cbar_ref_m,
            },
            surfaces,
        )?;
        // which reference lengths and axes the model needs
        let defines = |n: &str| self.functions.contains_key(n);
        let lateral = ["croll", "cn"].into_iter().find(|n| defines(n));
        let lateral_rate = ["p_rps", "r_rps", "p_hat", "r_hat"]
            .into_iter()
            .find(|n| model.reads_input(n));
        let need = |length: Option<f64>, key: &str, users: &[Option<&str>]| match (
            length,
            users.iter().flatten().next(),
        ) {
            (None, Some(user)) => Err(ValidationError::new(
                format!("aero.{key}"),
                format!("the reference length is required because the functions use `{user}`"),
            )),
            (l, _) => Ok(l.unwrap_or(0.0)),
        };
        let b_ref_m = need(
            b_ref_m,
            "b_ref_m",
            &[
                lateral,
                ["p_hat", "r_hat"]
                    .into_iter()
                    .find(|n| model.reads_input(n)),
            ],
        )?;
        let cbar_ref_m = need(
            cbar_ref_m,
            "cbar_ref_m",
            &[
                defines("cm").then_some("cm"),
                ["q_hat", "alpha_dot_hat"]
                    .into_iter()
                    .find(|n| model.reads_input(n)),
            ],
        )?;
        let moment_axes = match (self.moment_axes, lateral.or(lateral_rate)) {
            (Some(a), _) => a,
            (None, None) => MomentAxes::Body,
            (None, Some(user)) => {
                return Err(ValidationError::new(
                    "aero.moment_axes",
                    format!(
                        "required because the functions use `{user}`: \"stability\" (moments and \
                         the rates p, r in stability axes) or \"body\""
                    ),
                ));
            }
        };
        let zero = || Coefficient::Constant(0.0);
        let lift = || Lift {
            c0: zero(),
            alpha: zero(),
            q: zero(),
            alpha_dot: zero(),
            elevator: zero(),
            flap: zero(),
            stabilator: zero(),
        };
        let lateral_terms = || Lateral {
            c0: zero(),
            beta: zero(),
            p: zero(),
            r: zero(),
            aileron: zero(),
            rudder: zero(),
        };
        Ok(AeroModel {
            s_ref_m2,
            b_ref_m,
            cbar_ref_m,
            moment_ref_m: Vec3::from(self.moment_ref_m),
            force_axes: self.force_axes,
            moment_axes,
            mach: MachModel::None,
            lift: lift(),
            drag: Drag {
                c0: zero(),
                alpha: zero(),
                alpha2: zero(),
                beta2: zero(),
                q: zero(),
                elevator: zero(),
                flap: zero(),
                polar: None,
            },
            side: lateral_terms(),
            roll: lateral_terms(),
            pitch: lift(),
            yaw: lateral_terms(),
            stall: None,
            scale: [1.0; 6],
            functions: Some(Box::new(model)),
        })
    }
}
