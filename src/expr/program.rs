//! The compiled form: a flat list of instructions over a register file of f64 slots, run
//! top to bottom.
//!
//! Every instruction reads slots and writes one slot (inputs first, then the constants,
//! then one slot per instruction), so a program is a straight line with no jumps and no
//! names: a piecewise choice evaluates both branches and selects. Running it is one pass
//! over the list with no allocation; the caller owns the registers ([`Program::registers`])
//! and writes the inputs into their slots before each run.
//!
//! Arithmetic is IEEE f64 as Rust does it. NaN is never hidden: a NaN operand makes `min`,
//! `max`, a comparison, a logical operator and the condition of a choice NaN too (Rust's
//! `f64::min` would drop it; an IEEE comparison would call it false).
//!
//! May use: nothing outside [`crate::expr`].

use super::ast::{Binary, Unary};
use super::table::GriddedTable;

/// A register of a program: an index into its register file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Slot(pub(crate) u32);

impl Slot {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One instruction: it writes slot `d` from the slots it names.
///
/// The four arithmetic operators and the sums and differences of a product (`a + b * c`,
/// `a - b * c`, rounded twice, as written: no fused multiply-add) have their own
/// instructions, the bulk of a coefficient build-up; the rest go through [`binary`] and
/// [`unary`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Op {
    Add {
        d: u32,
        a: u32,
        b: u32,
    },
    Sub {
        d: u32,
        a: u32,
        b: u32,
    },
    Mul {
        d: u32,
        a: u32,
        b: u32,
    },
    Div {
        d: u32,
        a: u32,
        b: u32,
    },
    /// `r[d] = r[a] + r[b] * r[c]`.
    MulAdd {
        d: u32,
        a: u32,
        b: u32,
        c: u32,
    },
    /// `r[d] = r[a] + k * r[c]`: a term with its constant factor in the instruction.
    MulAddK {
        d: u32,
        a: u32,
        k: f64,
        c: u32,
    },
    /// `r[d] = k * r[a]`.
    MulK {
        d: u32,
        k: f64,
        a: u32,
    },
    /// `r[d] = r[a] + k`.
    AddK {
        d: u32,
        a: u32,
        k: f64,
    },
    /// `r[d] = r[a] - r[b] * r[c]`.
    MulSub {
        d: u32,
        a: u32,
        b: u32,
        c: u32,
    },
    Neg {
        d: u32,
        a: u32,
    },
    Binary {
        f: Binary,
        d: u32,
        a: u32,
        b: u32,
    },
    Unary {
        f: Unary,
        d: u32,
        a: u32,
    },
    /// `r[d] = if r[c] != 0 { r[a] } else { r[b] }` (a NaN condition gives NaN).
    Select {
        d: u32,
        c: u32,
        a: u32,
        b: u32,
    },
    /// `r[d] = tables[table].lookup(r[args[at..at + dimensions]])`.
    Table {
        d: u32,
        table: u32,
        at: u32,
    },
}

impl Op {
    /// The slots the instruction reads, other than a table's arguments.
    fn operands(&self) -> [Option<u32>; 3] {
        match *self {
            Op::Add { a, b, .. }
            | Op::Sub { a, b, .. }
            | Op::Mul { a, b, .. }
            | Op::Div { a, b, .. }
            | Op::Binary { a, b, .. } => [Some(a), Some(b), None],
            Op::MulAdd { a, b, c, .. } | Op::MulSub { a, b, c, .. } => [Some(a), Some(b), Some(c)],
            Op::MulAddK { a, c, .. } => [Some(a), Some(c), None],
            Op::MulK { a, .. } | Op::AddK { a, .. } => [Some(a), None, None],
            Op::Select { c, a, b, .. } => [Some(c), Some(a), Some(b)],
            Op::Neg { a, .. } | Op::Unary { a, .. } => [Some(a), None, None],
            Op::Table { .. } => [None; 3],
        }
    }
}

/// A compiled program.
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    pub(crate) ops: Vec<Op>,
    pub(crate) tables: Vec<GriddedTable>,
    /// The argument slots of the table lookups, `d` per lookup.
    pub(crate) table_args: Vec<u32>,
    /// Constant slots and their values, written once into fresh registers.
    pub(crate) constants: Vec<(u32, f64)>,
    pub(crate) slots: usize,
    pub(crate) inputs: usize,
}

impl Program {
    /// A register file for this program: zeros, the constants in their slots.
    pub fn registers(&self) -> Vec<f64> {
        let mut r = vec![0.0; self.slots];
        for &(s, v) in &self.constants {
            r[s as usize] = v;
        }
        r
    }

    /// Number of registers.
    pub fn slots(&self) -> usize {
        self.slots
    }

    /// Number of input slots (slots `0..inputs`, in the order the compiler was given them).
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// Number of instructions.
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    /// Whether any instruction reads a slot in `from..to` (an input the program needs).
    pub fn reads_any(&self, from: usize, to: usize) -> bool {
        let within = |s: u32| (from..to).contains(&(s as usize));
        self.ops.iter().any(|op| match *op {
            Op::Table { table, at, .. } => {
                let n = self.tables[table as usize].dimensions();
                self.table_args[at as usize..at as usize + n]
                    .iter()
                    .any(|&s| within(s))
            }
            _ => op.operands().iter().flatten().any(|&s| within(s)),
        })
    }

    /// Run every instruction over `r` (a register file of [`Program::registers`], inputs
    /// written). No allocation.
    pub fn run(&self, r: &mut [f64]) {
        assert!(r.len() >= self.slots, "a register file of this program");
        let r = &mut r[..self.slots];
        for op in &self.ops {
            let (d, value) = match *op {
                Op::Add { d, a, b } => (d, r[a as usize] + r[b as usize]),
                Op::Sub { d, a, b } => (d, r[a as usize] - r[b as usize]),
                Op::Mul { d, a, b } => (d, r[a as usize] * r[b as usize]),
                Op::Div { d, a, b } => (d, r[a as usize] / r[b as usize]),
                Op::MulAdd { d, a, b, c } => (d, r[a as usize] + r[b as usize] * r[c as usize]),
                Op::MulAddK { d, a, k, c } => (d, r[a as usize] + k * r[c as usize]),
                Op::MulK { d, k, a } => (d, k * r[a as usize]),
                Op::AddK { d, a, k } => (d, r[a as usize] + k),
                Op::MulSub { d, a, b, c } => (d, r[a as usize] - r[b as usize] * r[c as usize]),
                Op::Neg { d, a } => (d, -r[a as usize]),
                Op::Binary { f, d, a, b } => (d, binary(f, r[a as usize], r[b as usize])),
                Op::Unary { f, d, a } => (d, unary(f, r[a as usize])),
                Op::Select { d, c, a, b } => {
                    (d, select(r[c as usize], r[a as usize], r[b as usize]))
                }
                Op::Table { d, table, at } => {
                    let t = &self.tables[table as usize];
                    let n = t.dimensions();
                    let mut x = [0.0; super::table::MAX_DIMENSIONS];
                    for (xi, &s) in x
                        .iter_mut()
                        .zip(&self.table_args[at as usize..at as usize + n])
                    {
                        *xi = r[s as usize];
                    }
                    (d, t.lookup(&x[..n]))
                }
            };
            r[d as usize] = value;
        }
    }
}

fn truth(v: bool) -> f64 {
    if v { 1.0 } else { 0.0 }
}

/// A binary operation (the same function folds constants at compile time).
#[inline]
pub(crate) fn binary(f: Binary, a: f64, b: f64) -> f64 {
    let nan = a.is_nan() || b.is_nan();
    match f {
        Binary::Add => a + b,
        Binary::Sub => a - b,
        Binary::Mul => a * b,
        Binary::Div => a / b,
        Binary::Pow => a.powf(b),
        Binary::Atan2 => a.atan2(b),
        Binary::Rem => a % b,
        _ if nan => f64::NAN,
        Binary::Min => a.min(b),
        Binary::Max => a.max(b),
        Binary::Lt => truth(a < b),
        Binary::Le => truth(a <= b),
        Binary::Gt => truth(a > b),
        Binary::Ge => truth(a >= b),
        Binary::Eq => truth(a == b),
        Binary::Ne => truth(a != b),
        Binary::And => truth(a != 0.0 && b != 0.0),
        Binary::Or => truth(a != 0.0 || b != 0.0),
        Binary::Xor => truth((a != 0.0) != (b != 0.0)),
    }
}

/// A unary operation (the same function folds constants at compile time).
#[inline]
pub(crate) fn unary(f: Unary, a: f64) -> f64 {
    match f {
        Unary::Neg => -a,
        Unary::Not if a.is_nan() => f64::NAN,
        Unary::Not => truth(a == 0.0),
        Unary::Abs => a.abs(),
        Unary::Sqrt => a.sqrt(),
        Unary::Exp => a.exp(),
        Unary::Ln => a.ln(),
        Unary::Log10 => a.log10(),
        Unary::Sin => a.sin(),
        Unary::Cos => a.cos(),
        Unary::Tan => a.tan(),
        Unary::Asin => a.asin(),
        Unary::Acos => a.acos(),
        Unary::Atan => a.atan(),
        Unary::Sinh => a.sinh(),
        Unary::Cosh => a.cosh(),
        Unary::Tanh => a.tanh(),
        Unary::Floor => a.floor(),
        Unary::Ceil => a.ceil(),
        Unary::Trunc => a.trunc(),
        Unary::Sign if a == 0.0 || a.is_nan() => a,
        Unary::Sign => a.signum(),
        Unary::Deg => a.to_degrees(),
        Unary::Rad => a.to_radians(),
    }
}

/// A piecewise choice.
#[inline]
pub(crate) fn select(condition: f64, then: f64, otherwise: f64) -> f64 {
    if condition.is_nan() {
        f64::NAN
    } else if condition != 0.0 {
        then
    } else {
        otherwise
    }
}
