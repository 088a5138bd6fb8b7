//! Expressions: functions over named signals, compiled once into a flat program of f64
//! registers. The engine under the function form of the aerodynamics (`[aero.functions]`,
//! [`crate::aero`]) and of every imported model (AIAA S-119 / DAVE-ML); pure, no I/O.
//!
//! May use: nothing outside [`crate::expr`]: it knows no flight quantity, only names.
//!
//! # Pieces
//!
//! * [`ast`]: the expression tree ([`Expr`]): numbers, names, unary and binary operators,
//!   piecewise choices, table lookups.
//! * [`parse`]: the text syntax (`0.1095 + 5.6575 * alpha_rad`, `if(mach < 1, a, b)`,
//!   `cx0(alpha_deg, elevator_deg)`); an importer builds trees directly instead.
//! * [`table`]: gridded tables of 1 to 4 dimensions, multilinear, held at the ends (S-119's
//!   defaults).
//! * [`compile`]: named inputs, tables and definitions in; a [`Program`] out, with every
//!   name resolved to a register slot, the definitions in dependency order, cycles and
//!   unknown names refused, constants folded.
//! * [`program`]: the straight-line instruction list and its interpreter: one pass, no
//!   allocation, no name lookup.
//!
//! A model built on it (an aerodynamic model, a control law) declares its inputs in a
//! fixed order, so it writes each input into a known slot before a run and reads each
//! output from a known slot after it; state (filters, integrators) lives outside the
//! program, in the registers its owner writes each step.

pub mod ast;
pub mod compile;
pub mod parse;
pub mod program;
pub mod table;

pub use ast::{Binary, Expr, Unary};
pub use compile::{Compiled, Compiler};
pub use parse::parse;
pub use program::{Program, Slot};
pub use table::{GriddedTable, MAX_DIMENSIONS};

use std::fmt;

/// Why an expression, a table or a set of definitions was refused.
#[derive(Clone, Debug, PartialEq)]
pub struct ExprError {
    pub message: String,
    /// 0-based character offset in the expression's text, for a syntax error.
    pub offset: Option<usize>,
    /// The definition the error is in, when the compiler knows it.
    pub definition: Option<String>,
}

impl ExprError {
    pub fn new(message: impl Into<String>) -> Self {
        ExprError {
            message: message.into(),
            offset: None,
            definition: None,
        }
    }

    /// A syntax error at character `offset`.
    pub fn at(offset: usize, message: impl Into<String>) -> Self {
        ExprError {
            offset: Some(offset),
            ..ExprError::new(message)
        }
    }

    /// The same error, said to be in definition `name` (unless already placed).
    pub fn in_definition(mut self, name: &str) -> Self {
        if self.definition.is_none() {
            self.definition = Some(name.to_string());
        }
        self
    }
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(d) = &self.definition {
            write!(f, "{d}: ")?;
        }
        write!(f, "{}", self.message)?;
        if let Some(o) = self.offset {
            write!(f, " (at character {})", o + 1)?;
        }
        Ok(())
    }
}

impl std::error::Error for ExprError {}
