//! `sixdof import daveml`: the DAVE-ML models of one vehicle written as one airframe file.
//!
//! May use: [`crate::aero`], [`crate::expr`], [`crate::units`] and the rest of
//! [`crate::import`].
//!
//! Each file is read ([`super::daveml`]) and its check cases run first: a file whose shots
//! do not all pass is not imported. Then each model is placed by the AIAA S-119 standard
//! names of its outputs:
//!
//! * **aerodynamics** (`aeroBodyForceCoefficient_X/Y/Z`, `aeroBodyMomentCoefficient_Roll/
//!   Pitch/Yaw`, `referenceWingArea/Span/Chord`): `[aero]` in the function form, body axes,
//!   every variable a function `dml_<varID>` in the model's own units, the inputs converted
//!   from sixdof's SI variables once, in their definitions (`dml_vt = "tas_mps / 0.3048"`),
//!   limited as the file limits them; the reference geometry converted to SI;
//! * **mass properties** (`totalMass`, `bodyMomentOfInertia_*`, `bodyProductOfInertia_*`,
//!   `bodyPositionOfCmWrtMrc_*`): evaluated once at the inputs given (`--set NAME=VALUE`, else
//!   the file's `initialValue`) and written as `[mass]` in SI; the centre of mass relative to
//!   the moment reference centre becomes the aerodynamic model's `moment_ref_m` (MRC minus
//!   CM, body FRD);
//! * any other model (propulsion, control laws) is checked and reported, not written: the
//!   airframe file has no form for it yet.

use super::ImportError;
use super::daveml::{Model, Variable, ident};
use crate::expr::{Binary, Expr, Unary};
use crate::units::{KG_PER_SLUG, M_PER_FT};
use std::fmt::Write;

/// slug ft^2 in kg m^2.
const KGM2_PER_SLUGFT2: f64 = KG_PER_SLUG * M_PER_FT * M_PER_FT;
/// Pa per lbf/ft^2.
const PA_PER_PSF: f64 = crate::units::N_PER_LBF / (M_PER_FT * M_PER_FT);

/// What one import did, for the report.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub lines: Vec<String>,
}

/// The prefix of every imported variable's function name.
pub const PREFIX: &str = "dml_";

/// The sixdof expression (SI variables) that gives model input `v` in its declared units.
fn input_expr(file: &str, v: &Variable) -> Result<String, ImportError> {
    let angle = |rad: &str| match v.units.as_str() {
        "deg" => Some(format!("deg({rad})")),
        "rad" => Some(rad.to_string()),
        _ => None,
    };
    let rate = |rps: &str| match v.units.as_str() {
        "rad_s" => Some(rps.to_string()),
        "deg_s" => Some(format!("deg({rps})")),
        _ => None,
    };
    let e = match v.name.as_str() {
        "trueAirspeed" => match v.units.as_str() {
            "ft_s" => Some(format!("tas_mps / {M_PER_FT:?}")),
            "m_s" => Some("tas_mps".to_string()),
            _ => None,
        },
        "angleOfAttack" => match v.units.as_str() {
            "deg" => Some("alpha_deg".to_string()),
            _ => angle("alpha_rad"),
        },
        "angleOfSideslip" => match v.units.as_str() {
            "deg" => Some("beta_deg".to_string()),
            _ => angle("beta_rad"),
        },
        "bodyAngularRate_Roll" => rate("p_rps"),
        "bodyAngularRate_Pitch" => rate("q_rps"),
        "bodyAngularRate_Yaw" => rate("r_rps"),
        "elevatorDeflection" => angle("elevator_rad"),
        "aileronDeflection" => angle("aileron_rad"),
        "rudderDeflection" => angle("rudder_rad"),
        "mach" => (v.units == "nd").then(|| "mach".to_string()),
        "altitudeMSL" | "altitudeMsl" => match v.units.as_str() {
            "ft" => Some(format!("altitude_m / {M_PER_FT:?}")),
            "m" => Some("altitude_m".to_string()),
            _ => None,
        },
        "dynamicPressure" => match v.units.as_str() {
            "lbf_ft2" => Some(format!("qbar_pa / {PA_PER_PSF:?}")),
            "Pa" => Some("qbar_pa".to_string()),
            _ => None,
        },
        _ => None,
    };
    e.ok_or_else(|| {
        ImportError::new(
            file,
            v.line,
            format!(
                "input `{}` ({}) in `{}` maps to no sixdof flight variable",
                v.name, v.var_id, v.units
            ),
        )
    })
}

/// `e` in the text syntax of [`crate::expr::parse`], fully parenthesised.
pub fn to_text(e: &Expr) -> String {
    match e {
        Expr::Number(v) => {
            if *v < 0.0 {
                format!("({v:?})")
            } else {
                format!("{v:?}")
            }
        }
        Expr::Var(n) => n.clone(),
        Expr::Unary(Unary::Neg, a) => format!("(-{})", to_text(a)),
        Expr::Unary(Unary::Not, a) => format!("(!{})", to_text(a)),
        Expr::Unary(f, a) => format!("{}({})", unary_name(*f), to_text(a)),
        Expr::Binary(Binary::Xor, a, b) => {
            format!("(({} != 0) != ({} != 0))", to_text(a), to_text(b))
        }
        Expr::Binary(f, a, b) => match binary_symbol(*f) {
            Ok(op) => format!("({} {op} {})", to_text(a), to_text(b)),
            Err(name) => format!("{name}({}, {})", to_text(a), to_text(b)),
        },
        Expr::Select(c, a, b) => format!("if({}, {}, {})", to_text(c), to_text(a), to_text(b)),
        Expr::Table(n, args) => {
            let a: Vec<String> = args.iter().map(to_text).collect();
            format!("{n}({})", a.join(", "))
        }
    }
}

fn unary_name(f: Unary) -> &'static str {
    match f {
        Unary::Neg | Unary::Not => unreachable!("written as operators"),
        Unary::Abs => "abs",
        Unary::Sqrt => "sqrt",
        Unary::Exp => "exp",
        Unary::Ln => "ln",
        Unary::Log10 => "log10",
        Unary::Sin => "sin",
        Unary::Cos => "cos",
        Unary::Tan => "tan",
        Unary::Asin => "asin",
        Unary::Acos => "acos",
        Unary::Atan => "atan",
        Unary::Sinh => "sinh",
        Unary::Cosh => "cosh",
        Unary::Tanh => "tanh",
        Unary::Floor => "floor",
        Unary::Ceil => "ceil",
        Unary::Trunc => "trunc",
        Unary::Sign => "sign",
        Unary::Deg => "deg",
        Unary::Rad => "rad",
    }
}

/// The infix symbol of `f`, or the name of its function.
fn binary_symbol(f: Binary) -> Result<&'static str, &'static str> {
    Ok(match f {
        Binary::Add => "+",
        Binary::Sub => "-",
        Binary::Mul => "*",
        Binary::Div => "/",
        Binary::Pow => "^",
        Binary::Lt => "<",
        Binary::Le => "<=",
        Binary::Gt => ">",
        Binary::Ge => ">=",
        Binary::Eq => "==",
        Binary::Ne => "!=",
        Binary::And => "&&",
        Binary::Or => "||",
        Binary::Min => return Err("min"),
        Binary::Max => return Err("max"),
        Binary::Atan2 => return Err("atan2"),
        Binary::Rem => return Err("rem"),
        Binary::Xor => unreachable!("written as comparisons"),
    })
}

/// Values of a static model's outputs at `set` (input name or varID = value; other inputs
/// at their initialValue).
fn evaluate(m: &Model, set: &[(String, f64)]) -> Result<Vec<(String, f64)>, ImportError> {
    let mut c = crate::expr::Compiler::new();
    let err =
        |line: usize, e: crate::expr::ExprError| ImportError::new(&m.file, line, e.to_string());
    for v in m.variables.iter().filter(|v| v.is_input) {
        let value = set
            .iter()
            .find(|(n, _)| *n == v.name || *n == v.var_id)
            .map(|&(_, x)| x)
            .or(v.initial)
            .ok_or_else(|| {
                ImportError::new(
                    &m.file,
                    v.line,
                    format!(
                        "input `{}` has no value: give --set {}=VALUE",
                        v.name, v.name
                    ),
                )
            })?;
        c.define(
            &format!("{PREFIX}{}", ident(&v.var_id)),
            Expr::Number(value),
        )
        .map_err(|e| err(v.line, e))?;
    }
    for (n, t) in &m.tables {
        c.table(&format!("{PREFIX}{n}"), t.clone())
            .map_err(|e| err(1, e))?;
    }
    for (n, e) in m.definitions(PREFIX)? {
        c.define(&n, e).map_err(|e| err(1, e))?;
    }
    let outputs: Vec<&Variable> = m.variables.iter().filter(|v| v.is_output).collect();
    let names: Vec<String> = outputs
        .iter()
        .map(|v| format!("{PREFIX}{}", ident(&v.var_id)))
        .collect();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let compiled = c.compile(&refs).map_err(|e| err(1, e))?;
    let mut r = compiled.program.registers();
    compiled.program.run(&mut r);
    Ok(outputs
        .iter()
        .zip(&compiled.outputs)
        .map(|(v, s)| (v.name.clone(), r[s.index()]))
        .collect())
}

/// The airframe file of the models `models` (each already checked), named `name`.
pub fn airframe(
    name: &str,
    models: &[Model],
    set: &[(String, f64)],
    source: Option<&str>,
    report: &mut Report,
) -> Result<String, ImportError> {
    let is_aero = |m: &Model| m.named("aeroBodyForceCoefficient_X").is_some();
    let is_mass = |m: &Model| m.named("totalMass").is_some_and(|v| v.is_output);
    let aero = models.iter().find(|m| is_aero(m)).ok_or_else(|| {
        ImportError::new(
            models.first().map_or("", |m| m.file.as_str()),
            1,
            "no aerodynamic model among the files (outputs aeroBodyForceCoefficient_X, ...)",
        )
    })?;
    let mass_model = models.iter().find(|m| is_mass(m)).ok_or_else(|| {
        ImportError::new(
            &aero.file,
            1,
            "no mass-properties model among the files (output totalMass)",
        )
    })?;
    let mass = evaluate(mass_model, set)?;
    let get = |n: &str| {
        mass.iter()
            .find(|(k, _)| k == n)
            .map(|&(_, v)| v)
            .unwrap_or(0.0)
    };
    let mut t = String::new();
    let sources: Vec<String> = models
        .iter()
        .map(|m| format!("{} ({}, {})", m.file_name(), m.title, m.version))
        .collect();
    let _ = writeln!(
        t,
        "# Written by `sixdof import daveml` from AIAA S-119 (DAVE-ML) files:"
    );
    for s in &sources {
        let _ = writeln!(t, "#   {s}");
    }
    let _ = writeln!(
        t,
        "# Every check case of every file passed before this was written. The models' own units\n\
         # stay inside the functions (dml_<varID>); the inputs are converted from sixdof's SI\n\
         # variables in their definitions, the reference geometry and the mass properties here."
    );
    for (k, v) in set {
        let _ = writeln!(t, "# Mass-properties inputs: {k} = {v:?}");
    }
    if let Some(s) = source {
        let _ = writeln!(t, "# Source: {s}");
    }
    let _ = writeln!(t, "name = {name:?}");
    let _ = writeln!(
        t,
        "source = {:?}\n",
        source.map_or_else(|| sources.join("; "), str::to_string)
    );
    let _ = writeln!(t, "[mass]");
    let _ = writeln!(t, "mass_kg = {:?}", get("totalMass") * KG_PER_SLUG);
    for (key, s119) in [
        ("ixx_kgm2", "bodyMomentOfInertia_Roll"),
        ("iyy_kgm2", "bodyMomentOfInertia_Pitch"),
        ("izz_kgm2", "bodyMomentOfInertia_Yaw"),
        ("ixz_kgm2", "bodyProductOfInertia_ZX"),
        ("ixy_kgm2", "bodyProductOfInertia_XY"),
        ("iyz_kgm2", "bodyProductOfInertia_YZ"),
    ] {
        let _ = writeln!(t, "{key} = {:?}", get(s119) * KGM2_PER_SLUGFT2);
    }
    // the MRC relative to the CM: minus the CM relative to the MRC
    let cm = [
        get("bodyPositionOfCmWrtMrc_X"),
        get("bodyPositionOfCmWrtMrc_Y"),
        get("bodyPositionOfCmWrtMrc_Z"),
    ];
    let reference = |n: &str| -> Result<f64, ImportError> {
        aero.named(n).and_then(|v| v.initial).ok_or_else(|| {
            ImportError::new(
                &aero.file,
                1,
                format!("the aerodynamic model gives no constant {n}"),
            )
        })
    };
    let _ = writeln!(t, "\n[aero]");
    let _ = writeln!(
        t,
        "s_ref_m2 = {:?}",
        reference("referenceWingArea")? * M_PER_FT * M_PER_FT
    );
    let _ = writeln!(
        t,
        "b_ref_m = {:?}",
        reference("referenceWingSpan")? * M_PER_FT
    );
    let _ = writeln!(
        t,
        "cbar_ref_m = {:?}",
        reference("referenceWingChord")? * M_PER_FT
    );
    // 0 - x, not -x: no -0 in the file
    let mrc = cm.map(|x| 0.0 - x * M_PER_FT);
    let _ = writeln!(
        t,
        "moment_ref_m = [{:?}, {:?}, {:?}]",
        mrc[0], mrc[1], mrc[2]
    );
    let _ = writeln!(
        t,
        "force_axes = \"body\"\nmoment_axes = \"body\"\n\n[aero.functions]"
    );
    for (s119, key) in [
        ("aeroBodyForceCoefficient_X", "cx"),
        ("aeroBodyForceCoefficient_Y", "cy"),
        ("aeroBodyForceCoefficient_Z", "cz"),
        ("aeroBodyMomentCoefficient_Roll", "croll"),
        ("aeroBodyMomentCoefficient_Pitch", "cm"),
        ("aeroBodyMomentCoefficient_Yaw", "cn"),
    ] {
        let v = aero
            .named(s119)
            .ok_or_else(|| ImportError::new(&aero.file, 1, format!("no output {s119}")))?;
        let _ = writeln!(t, "{key} = \"{PREFIX}{}\"  # {s119}", ident(&v.var_id));
    }
    for v in aero.variables.iter().filter(|v| v.is_input) {
        let e = limited_text(&input_expr(&aero.file, v)?, v.min, v.max);
        let _ = writeln!(
            t,
            "{PREFIX}{} = \"{e}\"  # {} [{}]",
            ident(&v.var_id),
            v.name,
            v.units
        );
    }
    for (n, e) in aero.definitions(PREFIX)? {
        let _ = writeln!(t, "{n} = \"{}\"", to_text(&e));
    }
    for (n, table) in &aero.tables {
        let _ = writeln!(t, "\n[aero.tables.{PREFIX}{n}]");
        let bp: Vec<String> = table
            .breakpoints()
            .iter()
            .map(|b| {
                format!(
                    "[{}]",
                    b.iter()
                        .map(|x| format!("{x:?}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
            .collect();
        let _ = writeln!(t, "breakpoints = [{}]", bp.join(", "));
        let values: Vec<String> = table.values().iter().map(|x| format!("{x:?}")).collect();
        let _ = writeln!(t, "values = [{}]", values.join(", "));
    }
    report.lines.push(format!(
        "aerodynamics: {} ({} variables, {} tables) as [aero.functions]",
        aero.file_name(),
        aero.variables.len(),
        aero.tables.len()
    ));
    report.lines.push(format!(
        "mass properties: {} evaluated at {} as [mass] and aero.moment_ref_m",
        mass_model.file_name(),
        if set.is_empty() {
            "its initial values".to_string()
        } else {
            set.iter()
                .map(|(k, v)| format!("{k} = {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    ));
    for m in models.iter().filter(|m| !is_aero(m) && !is_mass(m)) {
        report.lines.push(format!(
            "{}: checked, not written (the airframe file has no form for this model yet)",
            m.file_name()
        ));
    }
    Ok(t)
}

/// `e` limited to `[min, max]` where given, as text.
fn limited_text(e: &str, min: Option<f64>, max: Option<f64>) -> String {
    match (min, max) {
        (Some(lo), Some(hi)) => format!("clamp({e}, {lo:?}, {hi:?})"),
        (Some(lo), None) => format!("max({e}, {lo:?})"),
        (None, Some(hi)) => format!("min({e}, {hi:?})"),
        (None, None) => e.to_string(),
    }
}
