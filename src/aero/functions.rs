//! The function form of `[aero]`: each coefficient an expression over named flight
//! variables (`[aero.functions]`) and gridded tables (`[aero.tables]`), compiled once when
//! the airframe loads into a flat program ([`crate::expr`]). The reference is
//! `docs/aero-expressions.md`.
//!
//! May use: [`crate::config`], [`crate::expr`] and the rest of [`crate::aero`]; nothing
//! above physics.
//!
//! The program's inputs are the variables of [`INPUTS`], in that order (so each has a
//! fixed slot the model writes before a run), then one `<surface>_deflection_rad` per
//! `[[surfaces]]` entry; the reference lengths `s_ref_m2`, `b_ref_m`, `cbar_ref_m` are
//! constants (folded where they meet other constants). Its outputs
//! are the force coefficients of `force_axes` (`cl cd cy` in wind or stability axes, `cx cy
//! cz` in body axes) and the moment coefficients `croll cm cn` of `moment_axes`, about the
//! reference point; one not defined is 0. Every other definition is an intermediate any
//! definition may read, the outputs too (`cd` may read `cl`).

use super::config::ForceAxes;
use crate::config::ValidationError;
use crate::expr::{self, Compiler, GriddedTable, Program};
use serde::Deserialize;
use std::collections::BTreeMap;

/// `[aero.tables.NAME]`: a gridded table, called in an expression as `NAME(x1, ...)`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableConfig {
    /// One strictly increasing list per dimension, in the order of the call's arguments.
    pub breakpoints: Vec<Vec<f64>>,
    /// Row-major, the last dimension fastest (AIAA S-119's `dataTable` order).
    pub values: Vec<f64>,
}

/// The flight variables a function may read, in slot order.
pub const INPUTS: [&str; 39] = [
    "alpha_rad",
    "beta_rad",
    "alpha_deg",
    "beta_deg",
    "alpha_dot_rps",
    "tas_mps",
    "mach",
    "qbar_pa",
    "rho_kgpm3",
    "speed_of_sound_mps",
    "altitude_m",
    "p_rps",
    "q_rps",
    "r_rps",
    "p_hat",
    "q_hat",
    "r_hat",
    "alpha_dot_hat",
    "aileron_rad",
    "elevator_rad",
    "rudder_rad",
    "flap_rad",
    "stabilator_rad",
    "channel_0",
    "channel_1",
    "channel_2",
    "channel_3",
    "channel_4",
    "channel_5",
    "channel_6",
    "channel_7",
    "channel_8",
    "channel_9",
    "channel_10",
    "channel_11",
    "channel_12",
    "channel_13",
    "channel_14",
    "channel_15",
];

/// Slot of the first channel input.
pub(crate) const CHANNEL_0: usize = 23;
/// Slot of the first surface input (after [`INPUTS`]).
pub(crate) const SURFACE_0: usize = INPUTS.len();

/// The flight condition as the function model reads it, in [`INPUTS`] order up to the
/// deflections (the channels and surfaces are written separately).
pub(crate) struct Variables {
    pub(crate) values: [f64; CHANNEL_0],
}

/// The names of the force coefficients of each axis system.
fn force_names(axes: ForceAxes) -> [&'static str; 3] {
    match axes {
        ForceAxes::Wind | ForceAxes::Stability => ["cl", "cd", "cy"],
        ForceAxes::Body => ["cx", "cy", "cz"],
    }
}

const MOMENTS: [&str; 3] = ["croll", "cm", "cn"];

/// A compiled function model.
#[derive(Clone, Debug, PartialEq)]
pub struct FunctionModel {
    program: Program,
    /// Slots of the six coefficients in [force x, y, z or CL CD CY order, Croll, Cm, Cn];
    /// `None`: not defined, 0.
    outputs: [Option<u32>; 6],
    surfaces: usize,
    reads_channels: bool,
    reads_surfaces: bool,
}

/// The reference lengths as the function model's constants.
/// The reference lengths as the function model's constants (one not given is no name).
pub(crate) struct References {
    pub(crate) s_ref_m2: f64,
    pub(crate) b_ref_m: Option<f64>,
    pub(crate) cbar_ref_m: Option<f64>,
}

impl FunctionModel {
    /// Compile `functions` and `tables` (keys `aero.functions.NAME`, `aero.tables.NAME`)
    /// for a model in `axes`, with the surfaces `surfaces` of the airframe.
    pub(crate) fn build(
        functions: &BTreeMap<String, String>,
        tables: &BTreeMap<String, TableConfig>,
        axes: ForceAxes,
        refs: &References,
        surfaces: &[&str],
    ) -> Result<FunctionModel, ValidationError> {
        let mut c = Compiler::new();
        for name in INPUTS {
            c.input(name).expect("the inputs are distinct names");
        }
        for (name, v) in [
            ("s_ref_m2", Some(refs.s_ref_m2)),
            ("b_ref_m", refs.b_ref_m),
            ("cbar_ref_m", refs.cbar_ref_m),
        ] {
            if let Some(v) = v {
                c.define(name, expr::Expr::Number(v))
                    .expect("distinct names");
            }
        }
        for (i, s) in surfaces.iter().enumerate() {
            c.input(&format!("{s}_deflection_rad"))
                .map_err(|e| ValidationError::new(format!("surfaces[{i}].name"), e.message))?;
        }
        for (name, t) in tables {
            let key = format!("aero.tables.{name}");
            let table = GriddedTable::new(t.breakpoints.clone(), t.values.clone())
                .map_err(|e| ValidationError::new(&key, e.message))?;
            c.table(name, table)
                .map_err(|e| ValidationError::new(&key, e.message))?;
        }
        for (name, text) in functions {
            let key = format!("aero.functions.{name}");
            let e = expr::parse(text).map_err(|e| ValidationError::new(&key, e.to_string()))?;
            c.define(name, e)
                .map_err(|e| ValidationError::new(&key, e.message))?;
        }
        let forces = force_names(axes);
        let other_axes = match axes {
            ForceAxes::Body => ["cl", "cd"],
            _ => ["cx", "cz"],
        };
        let defined = |n: &str| functions.contains_key(n);
        if !forces.iter().any(|n| defined(n) && *n != "cy")
            && let Some(n) = other_axes.iter().find(|n| defined(n))
        {
            return Err(ValidationError::new(
                format!("aero.functions.{n}"),
                format!(
                    "with force_axes = {axes:?} the force coefficients are {}: `{n}` alone \
                     defines none of them (set force_axes = {} or define {})",
                    forces.join(", "),
                    if axes == ForceAxes::Body {
                        "\"wind\" or \"stability\""
                    } else {
                        "\"body\""
                    },
                    forces.join(" and ")
                ),
            ));
        }
        let wanted: Vec<&str> = forces
            .iter()
            .chain(MOMENTS.iter())
            .copied()
            .filter(|n| defined(n))
            .collect();
        let compiled = c.compile(&wanted).map_err(|e| match &e.definition {
            Some(d) => ValidationError::new(format!("aero.functions.{d}"), e.to_string()),
            None => ValidationError::new("aero.functions", e.message),
        })?;
        let mut outputs = [None; 6];
        for (k, name) in forces.iter().chain(MOMENTS.iter()).enumerate() {
            if let Some(i) = wanted.iter().position(|w| w == name) {
                outputs[k] = Some(compiled.outputs[i].index() as u32);
            }
        }
        let program = compiled.program;
        let reads = |from: usize, to: usize| {
            program.reads_any(from, to)
                || outputs
                    .iter()
                    .flatten()
                    .any(|&s| (from..to).contains(&(s as usize)))
        };
        let reads_channels = reads(CHANNEL_0, CHANNEL_0 + 16);
        let reads_surfaces = reads(SURFACE_0, SURFACE_0 + surfaces.len());
        Ok(FunctionModel {
            program,
            outputs,
            surfaces: surfaces.len(),
            reads_channels,
            reads_surfaces,
        })
    }

    /// Whether the compiled program reads the flight variable `name` (one of [`INPUTS`]).
    pub fn reads_input(&self, name: &str) -> bool {
        INPUTS.iter().position(|n| *n == name).is_some_and(|i| {
            self.program.reads_any(i, i + 1)
                || self.outputs.iter().flatten().any(|&s| s as usize == i)
        })
    }

    /// A register file for [`FunctionModel::coefficients`].
    pub fn registers(&self) -> Vec<f64> {
        self.program.registers()
    }

    /// Number of instructions of the compiled program.
    pub fn instructions(&self) -> usize {
        self.program.len()
    }

    /// The six coefficients at `v`, with the channel commands and surface deflections
    /// given (missing entries read as 0). No allocation.
    pub(crate) fn coefficients(
        &self,
        r: &mut [f64],
        v: &Variables,
        channels: &[f64],
        surfaces: &[f64],
    ) -> [f64; 6] {
        r[..CHANNEL_0].copy_from_slice(&v.values);
        if self.reads_channels {
            for k in 0..16 {
                r[CHANNEL_0 + k] = channels.get(k).copied().unwrap_or(0.0);
            }
        }
        if self.reads_surfaces {
            for k in 0..self.surfaces {
                r[SURFACE_0 + k] = surfaces.get(k).copied().unwrap_or(0.0);
            }
        }
        self.program.run(r);
        self.outputs.map(|slot| slot.map_or(0.0, |s| r[s as usize]))
    }
}
