//! The compiler: named inputs, named definitions (expressions over the inputs, the tables
//! and each other) and gridded tables in; one flat [`Program`] out, with every name
//! resolved to its slot once.
//!
//! * Inputs take slots `0..n` in the order they are declared ([`Compiler::input`]).
//! * Definitions may come in any order: each is emitted after the ones it reads (a
//!   depth-first topological order, ties in the order they were given); a cycle is an
//!   error naming it (`cl -> cd -> cl`).
//! * Every definition is checked (a name that is neither an input, a definition nor a
//!   table is an error, in that definition), but only those an output needs are emitted.
//! * Constant subexpressions are folded with the same arithmetic the program runs, so a
//!   folded value is the value the program would have computed. A constant exponent 2 or
//!   3 becomes a product (`x * x`), as a hand-written model writes it; every other operation
//!   is kept exactly as written (no reassociation), so the program rounds as its source
//!   reads.
//!
//! May use: nothing outside [`crate::expr`].

use super::ExprError;
use super::ast::{Binary, Expr, Unary, is_reserved};
use super::program::{Op, Program, Slot, binary, select, unary};
use super::table::GriddedTable;
use std::collections::HashMap;

/// Collects inputs, tables and definitions, then compiles them ([`Compiler::compile`]).
#[derive(Clone, Debug, Default)]
pub struct Compiler {
    inputs: Vec<String>,
    tables: Vec<(String, GriddedTable)>,
    definitions: Vec<(String, Expr)>,
}

/// A compiled program and the slots of the outputs asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct Compiled {
    pub program: Program,
    /// One slot per requested output, in the order asked.
    pub outputs: Vec<Slot>,
}

/// What a name stands for while compiling.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Value {
    Slot(u32),
    Constant(f64),
}

impl Compiler {
    pub fn new() -> Self {
        Compiler::default()
    }

    fn check_new_name(&self, name: &str) -> Result<(), ExprError> {
        let valid = name
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !valid {
            return Err(ExprError::new(format!(
                "`{name}` is not a name: letters, digits and `_`, not starting with a digit"
            )));
        }
        if is_reserved(name) {
            return Err(ExprError::new(format!(
                "`{name}` is a built-in function or constant; choose another name"
            )));
        }
        let taken = if self.inputs.iter().any(|n| n == name) {
            Some("an input")
        } else if self.tables.iter().any(|(n, _)| n == name) {
            Some("a table")
        } else if self.definitions.iter().any(|(n, _)| n == name) {
            Some("defined")
        } else {
            None
        };
        match taken {
            Some(what) => Err(ExprError::new(format!("`{name}` is already {what}"))),
            None => Ok(()),
        }
    }

    /// Declare an input; its slot is the number of inputs declared before it.
    pub fn input(&mut self, name: &str) -> Result<Slot, ExprError> {
        self.check_new_name(name)?;
        self.inputs.push(name.to_string());
        Ok(Slot(self.inputs.len() as u32 - 1))
    }

    /// Add a gridded table, called in expressions as `name(x1, ..., xd)`.
    pub fn table(&mut self, name: &str, table: GriddedTable) -> Result<(), ExprError> {
        self.check_new_name(name)?;
        self.tables.push((name.to_string(), table));
        Ok(())
    }

    /// Add a definition `name = expr`.
    pub fn define(&mut self, name: &str, expr: Expr) -> Result<(), ExprError> {
        self.check_new_name(name)?;
        self.definitions.push((name.to_string(), expr));
        Ok(())
    }

    /// Whether `name` is an input, a table or a definition.
    pub fn knows(&self, name: &str) -> bool {
        self.inputs.iter().any(|n| n == name)
            || self.tables.iter().any(|(n, _)| n == name)
            || self.definitions.iter().any(|(n, _)| n == name)
    }

    /// Compile the definitions the `outputs` (inputs or definitions, by name) need. Errors
    /// name the definition they are in ([`ExprError::definition`]).
    pub fn compile(&self, outputs: &[&str]) -> Result<Compiled, ExprError> {
        let index: HashMap<&str, usize> = self
            .definitions
            .iter()
            .enumerate()
            .map(|(i, (n, _))| (n.as_str(), i))
            .collect();
        let table_index: HashMap<&str, usize> = self
            .tables
            .iter()
            .enumerate()
            .map(|(i, (n, _))| (n.as_str(), i))
            .collect();
        let is_input = |n: &str| self.inputs.iter().any(|i| i == n);

        // check every reference of every definition, and collect its dependencies
        let mut deps: Vec<Vec<usize>> = Vec::with_capacity(self.definitions.len());
        for (name, expr) in &self.definitions {
            check_references(expr, &|n| index.contains_key(n) || is_input(n), &|t| {
                table_index.get(t).map(|&i| self.tables[i].1.dimensions())
            })
            .map_err(|e| e.in_definition(name))?;
            let mut names = Vec::new();
            expr.names(&mut names);
            let mut d: Vec<usize> = names
                .iter()
                .filter_map(|n| index.get(n.as_str()).copied())
                .collect();
            d.dedup();
            deps.push(d);
        }
        for &o in outputs {
            if !index.contains_key(o) && !is_input(o) {
                return Err(ExprError::new(format!(
                    "`{o}` is asked for but neither defined nor an input"
                )));
            }
        }

        // depth-first order of the definitions the outputs need, cycles reported
        let mut order = Vec::new();
        let mut state = vec![Visit::New; self.definitions.len()];
        let mut path = Vec::new();
        for &o in outputs {
            if let Some(&i) = index.get(o) {
                self.visit(i, &deps, &mut state, &mut path, &mut order)?;
            }
        }

        let mut g = Gen {
            ops: Vec::new(),
            constants: Vec::new(),
            constant_slots: HashMap::new(),
            table_args: Vec::new(),
            next: self.inputs.len() as u32,
            values: HashMap::new(),
            table_index: &table_index,
        };
        for (i, n) in self.inputs.iter().enumerate() {
            g.values.insert(n.as_str(), Value::Slot(i as u32));
        }
        for &i in &order {
            let (name, expr) = &self.definitions[i];
            let v = g.expr(expr).map_err(|e| e.in_definition(name))?;
            g.values.insert(name.as_str(), v);
        }
        let outputs: Vec<Slot> = outputs
            .iter()
            .map(|o| {
                let v = g.values[o];
                Slot(g.slot(v))
            })
            .collect();
        let slots = g.next as usize;
        Ok(Compiled {
            program: Program {
                ops: g.ops,
                tables: self.tables.iter().map(|(_, t)| t.clone()).collect(),
                table_args: g.table_args,
                constants: g.constants,
                slots,
                inputs: self.inputs.len(),
            },
            outputs,
        })
    }

    fn visit(
        &self,
        i: usize,
        deps: &[Vec<usize>],
        state: &mut [Visit],
        path: &mut Vec<usize>,
        order: &mut Vec<usize>,
    ) -> Result<(), ExprError> {
        match state[i] {
            Visit::Done => return Ok(()),
            Visit::Open => {
                let from = path.iter().position(|&p| p == i).unwrap_or(0);
                let mut names: Vec<&str> = path[from..]
                    .iter()
                    .map(|&p| self.definitions[p].0.as_str())
                    .collect();
                names.push(self.definitions[i].0.as_str());
                return Err(ExprError::new(format!(
                    "the definitions depend on each other in a cycle: {}",
                    names.join(" -> ")
                ))
                .in_definition(&self.definitions[i].0));
            }
            Visit::New => {}
        }
        state[i] = Visit::Open;
        path.push(i);
        for &d in &deps[i] {
            self.visit(d, deps, state, path, order)?;
        }
        path.pop();
        state[i] = Visit::Done;
        order.push(i);
        Ok(())
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Visit {
    New,
    Open,
    Done,
}

/// Every variable known (`known`), every table known with as many arguments as it has
/// dimensions (`dimensions`).
fn check_references(
    e: &Expr,
    known: &dyn Fn(&str) -> bool,
    dimensions: &dyn Fn(&str) -> Option<usize>,
) -> Result<(), ExprError> {
    match e {
        Expr::Number(v) if !v.is_finite() => {
            Err(ExprError::new(format!("{v} is not a finite number")))
        }
        Expr::Number(_) => Ok(()),
        Expr::Var(n) => {
            if known(n) {
                Ok(())
            } else if dimensions(n).is_some() {
                Err(ExprError::new(format!(
                    "`{n}` is a table: look it up with its arguments, `{n}(...)`"
                )))
            } else {
                Err(ExprError::new(format!(
                    "unknown name `{n}`: neither an input, a definition nor a table"
                )))
            }
        }
        Expr::Unary(_, a) => check_references(a, known, dimensions),
        Expr::Binary(_, a, b) => {
            check_references(a, known, dimensions)?;
            check_references(b, known, dimensions)
        }
        Expr::Select(c, a, b) => {
            check_references(c, known, dimensions)?;
            check_references(a, known, dimensions)?;
            check_references(b, known, dimensions)
        }
        Expr::Table(n, args) => {
            match dimensions(n) {
                Some(d) if d == args.len() => {}
                Some(d) => {
                    return Err(ExprError::new(format!(
                        "table `{n}` has {d} dimension{}, called with {} argument{}",
                        if d == 1 { "" } else { "s" },
                        args.len(),
                        if args.len() == 1 { "" } else { "s" }
                    )));
                }
                None if known(n) => {
                    return Err(ExprError::new(format!(
                        "`{n}` is not a table or a function: it cannot be called"
                    )));
                }
                None => {
                    return Err(ExprError::new(format!("unknown function or table `{n}`")));
                }
            }
            args.iter()
                .try_for_each(|a| check_references(a, known, dimensions))
        }
    }
}

struct Gen<'a> {
    ops: Vec<Op>,
    constants: Vec<(u32, f64)>,
    /// Constant slots by bit pattern.
    constant_slots: HashMap<u64, u32>,
    table_args: Vec<u32>,
    next: u32,
    values: HashMap<&'a str, Value>,
    table_index: &'a HashMap<&'a str, usize>,
}

impl Gen<'_> {
    /// The slot holding `v` (a constant gets one, shared by equal constants).
    fn slot(&mut self, v: Value) -> u32 {
        match v {
            Value::Slot(s) => s,
            Value::Constant(c) => *self.constant_slots.entry(c.to_bits()).or_insert_with(|| {
                let s = self.next;
                self.next += 1;
                self.constants.push((s, c));
                s
            }),
        }
    }

    /// A fresh slot for an instruction's result.
    fn fresh(&mut self) -> u32 {
        let d = self.next;
        self.next += 1;
        d
    }

    fn push(&mut self, op: Op) -> Value {
        let d = match op {
            Op::Add { d, .. }
            | Op::Sub { d, .. }
            | Op::Mul { d, .. }
            | Op::Div { d, .. }
            | Op::MulAdd { d, .. }
            | Op::MulAddK { d, .. }
            | Op::MulK { d, .. }
            | Op::AddK { d, .. }
            | Op::MulSub { d, .. }
            | Op::Neg { d, .. }
            | Op::Binary { d, .. }
            | Op::Unary { d, .. }
            | Op::Select { d, .. }
            | Op::Table { d, .. } => d,
        };
        self.ops.push(op);
        Value::Slot(d)
    }

    fn unary(&mut self, f: Unary, a: Value) -> Value {
        match a {
            Value::Constant(x) => Value::Constant(unary(f, x)),
            a => {
                let a = self.slot(a);
                let d = self.fresh();
                self.push(match f {
                    Unary::Neg => Op::Neg { d, a },
                    f => Op::Unary { f, d, a },
                })
            }
        }
    }

    fn binary(&mut self, f: Binary, a: Value, b: Value) -> Value {
        match (a, b) {
            (Value::Constant(x), Value::Constant(y)) => Value::Constant(binary(f, x, y)),
            (a, Value::Constant(e)) if f == Binary::Pow && (e == 2.0 || e == 3.0) => {
                let square = self.binary(Binary::Mul, a, a);
                if e == 2.0 {
                    square
                } else {
                    self.binary(Binary::Mul, square, a)
                }
            }
            // a constant factor or term goes into the instruction (both commute exactly)
            (Value::Constant(k), Value::Slot(a)) | (Value::Slot(a), Value::Constant(k))
                if f == Binary::Mul || f == Binary::Add =>
            {
                let d = self.fresh();
                self.push(if f == Binary::Mul {
                    Op::MulK { d, k, a }
                } else {
                    Op::AddK { d, a, k }
                })
            }
            (a, b) => {
                let (a, b) = (self.slot(a), self.slot(b));
                let d = self.fresh();
                self.push(match f {
                    Binary::Add => Op::Add { d, a, b },
                    Binary::Sub => Op::Sub { d, a, b },
                    Binary::Mul => Op::Mul { d, a, b },
                    Binary::Div => Op::Div { d, a, b },
                    f => Op::Binary { f, d, a, b },
                })
            }
        }
    }

    /// `a + b * c` (`subtract`: `a - b * c`) as one instruction, unless the product folds
    /// to a constant. Rounded as written: the product, then the sum.
    fn sum_of_product(&mut self, a: Value, b: Value, c: Value, subtract: bool) -> Value {
        let f = if subtract { Binary::Sub } else { Binary::Add };
        if let (Value::Constant(_), Value::Constant(_)) = (b, c) {
            let p = self.binary(Binary::Mul, b, c);
            return self.binary(f, a, p);
        }
        let a = self.slot(a);
        let d = self.fresh();
        // a constant factor into the instruction (the product commutes exactly); a - k x
        // is a + (-k) x exactly
        match (b, c) {
            (Value::Constant(k), Value::Slot(c)) | (Value::Slot(c), Value::Constant(k)) => {
                let k = if subtract { -k } else { k };
                self.push(Op::MulAddK { d, a, k, c })
            }
            (b, c) => {
                let (b, c) = (self.slot(b), self.slot(c));
                self.push(if subtract {
                    Op::MulSub { d, a, b, c }
                } else {
                    Op::MulAdd { d, a, b, c }
                })
            }
        }
    }

    fn expr(&mut self, e: &Expr) -> Result<Value, ExprError> {
        Ok(match e {
            Expr::Number(v) => Value::Constant(*v),
            Expr::Var(n) => *self
                .values
                .get(n.as_str())
                .ok_or_else(|| ExprError::new(format!("`{n}` is used before it is known")))?,
            Expr::Unary(f, a) => {
                let a = self.expr(a)?;
                self.unary(*f, a)
            }
            Expr::Binary(f @ (Binary::Add | Binary::Sub), a, b) => {
                // a + b * c, b * c + a (addition commutes exactly), a - b * c
                match (&**a, &**b) {
                    (_, Expr::Binary(Binary::Mul, x, y)) => {
                        let a = self.expr(a)?;
                        let x = self.expr(x)?;
                        let y = self.expr(y)?;
                        self.sum_of_product(a, x, y, *f == Binary::Sub)
                    }
                    (Expr::Binary(Binary::Mul, x, y), _) if *f == Binary::Add => {
                        let x = self.expr(x)?;
                        let y = self.expr(y)?;
                        let b = self.expr(b)?;
                        self.sum_of_product(b, x, y, false)
                    }
                    _ => {
                        let a = self.expr(a)?;
                        let b = self.expr(b)?;
                        self.binary(*f, a, b)
                    }
                }
            }
            Expr::Binary(f, a, b) => {
                let a = self.expr(a)?;
                let b = self.expr(b)?;
                self.binary(*f, a, b)
            }
            Expr::Select(c, a, b) => {
                let c = self.expr(c)?;
                let a = self.expr(a)?;
                let b = self.expr(b)?;
                match (c, a, b) {
                    (Value::Constant(c), Value::Constant(a), Value::Constant(b)) => {
                        Value::Constant(select(c, a, b))
                    }
                    (Value::Constant(c), a, b) if !c.is_nan() => {
                        if c != 0.0 {
                            a
                        } else {
                            b
                        }
                    }
                    (c, a, b) => {
                        let (c, a, b) = (self.slot(c), self.slot(a), self.slot(b));
                        let d = self.fresh();
                        self.push(Op::Select { d, c, a, b })
                    }
                }
            }
            Expr::Table(n, args) => {
                let t = self.table_index[n.as_str()] as u32;
                let mut slots = Vec::with_capacity(args.len());
                for a in args {
                    let v = self.expr(a)?;
                    slots.push(self.slot(v));
                }
                let at = self.table_args.len() as u32;
                self.table_args.extend(slots);
                let d = self.fresh();
                self.push(Op::Table { d, table: t, at })
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::parse;

    fn compiled(inputs: &[&str], defs: &[(&str, &str)], outputs: &[&str]) -> Compiled {
        let mut c = Compiler::new();
        for i in inputs {
            c.input(i).unwrap();
        }
        for (n, e) in defs {
            c.define(n, parse(e).unwrap()).unwrap();
        }
        c.compile(outputs).unwrap()
    }

    fn run(c: &Compiled, inputs: &[f64]) -> Vec<f64> {
        let mut r = c.program.registers();
        r[..inputs.len()].copy_from_slice(inputs);
        c.program.run(&mut r);
        c.outputs.iter().map(|s| r[s.index()]).collect()
    }

    #[test]
    fn definitions_in_any_order_are_emitted_after_what_they_read() {
        let c = compiled(&["x"], &[("b", "a * 2"), ("a", "x + 1")], &["b"]);
        assert_eq!(run(&c, &[3.0]), vec![8.0]);
    }

    #[test]
    fn constants_fold_with_the_programs_arithmetic() {
        let c = compiled(
            &["x"],
            &[
                ("k", "1 / (pi * 0.75 * (1.27 * 1.27 / 0.3097))"),
                ("y", "k * x"),
            ],
            &["y"],
        );
        // one instruction (the product): k folded
        assert_eq!(c.program.len(), 1);
        let k = 1.0 / (std::f64::consts::PI * 0.75 * (1.27 * 1.27 / 0.3097));
        assert_eq!(run(&c, &[2.0]), vec![k * 2.0]);
    }

    #[test]
    fn unused_definitions_are_checked_but_not_emitted() {
        let c = compiled(&["x"], &[("y", "x + 1"), ("z", "sin(x)")], &["y"]);
        assert_eq!(c.program.len(), 1);
        let mut k = Compiler::new();
        k.input("x").unwrap();
        k.define("y", parse("x + 1").unwrap()).unwrap();
        k.define("z", parse("sin(xx)").unwrap()).unwrap();
        let e = k.compile(&["y"]).unwrap_err();
        assert_eq!(e.definition.as_deref(), Some("z"));
        assert!(e.message.contains("unknown name `xx`"), "{e:?}");
    }

    #[test]
    fn a_cycle_is_reported_by_its_path() {
        let mut k = Compiler::new();
        k.input("x").unwrap();
        k.define("cl", parse("cd + x").unwrap()).unwrap();
        k.define("cd", parse("cl^2").unwrap()).unwrap();
        let e = k.compile(&["cl"]).unwrap_err();
        assert!(e.message.contains("cl -> cd -> cl"), "{e:?}");
    }

    #[test]
    fn names_are_checked_when_declared() {
        let mut k = Compiler::new();
        k.input("x").unwrap();
        assert!(
            k.input("x")
                .unwrap_err()
                .message
                .contains("already an input")
        );
        assert!(
            k.define("sin", Expr::Number(1.0))
                .unwrap_err()
                .message
                .contains("built-in")
        );
        assert!(
            k.define("pi", Expr::Number(1.0))
                .unwrap_err()
                .message
                .contains("built-in")
        );
        assert!(
            k.define("2x", Expr::Number(1.0))
                .unwrap_err()
                .message
                .contains("not a name")
        );
    }

    #[test]
    fn tables_are_called_with_one_argument_per_dimension() {
        let mut k = Compiler::new();
        k.input("a").unwrap();
        k.input("b").unwrap();
        k.table(
            "t",
            GriddedTable::new(
                vec![vec![0.0, 1.0], vec![0.0, 10.0]],
                vec![0.0, 10.0, 100.0, 110.0],
            )
            .unwrap(),
        )
        .unwrap();
        k.define("y", parse("t(a, b) + 1").unwrap()).unwrap();
        let c = k.compile(&["y"]).unwrap();
        assert_eq!(run(&c, &[0.5, 5.0]), vec![56.0]);
        k.define("z", parse("t(a)").unwrap()).unwrap();
        let e = k.compile(&["y"]).unwrap_err();
        assert!(
            e.message.contains("2 dimensions, called with 1 argument"),
            "{e:?}"
        );
        let mut k2 = k.clone();
        k2.define("w", parse("t + 1").unwrap()).unwrap();
        assert!(k2.compile(&["y"]).is_err());
    }

    #[test]
    fn squares_and_cubes_are_products() {
        let c = compiled(
            &["x"],
            &[("y", "x^2"), ("z", "x^3"), ("w", "x^0.5")],
            &["y", "z", "w"],
        );
        let x = 0.1f64;
        assert_eq!(run(&c, &[x]), vec![x * x, x * x * x, x.powf(0.5)]);
    }

    /// A sum or difference with a product on either side is one instruction rounded as
    /// written (the product, then the sum), so it equals the same arithmetic in Rust
    /// exactly; subtraction keeps its order whichever side the product is on.
    #[test]
    fn sums_and_differences_of_products_keep_their_order() {
        let c = compiled(
            &["x", "y", "z"],
            &[
                ("a", "z + x * y"),
                ("b", "x * y + z"),
                ("c", "z - x * y"),
                ("d", "x * y - z"),
                ("e", "z - 3 * y"),
                ("f", "3 * y - z"),
            ],
            &["a", "b", "c", "d", "e", "f"],
        );
        let (x, y, z) = (0.7f64, -1.3f64, 0.25f64);
        assert_eq!(
            run(&c, &[x, y, z]),
            vec![
                z + x * y,
                x * y + z,
                z - x * y,
                x * y - z,
                z - 3.0 * y,
                3.0 * y - z
            ]
        );
    }

    #[test]
    fn piecewise_selects_and_a_nan_condition_is_nan() {
        let c = compiled(&["x"], &[("y", "if(x < 0, -x, x) + if(1, 0, 5)")], &["y"]);
        assert_eq!(run(&c, &[-2.0]), vec![2.0]);
        assert_eq!(run(&c, &[3.0]), vec![3.0]);
        assert!(run(&c, &[f64::NAN])[0].is_nan());
    }

    #[test]
    fn min_max_and_logic_never_hide_a_nan() {
        let c = compiled(
            &["x"],
            &[
                ("a", "min(x, 1)"),
                ("b", "max(x, 1)"),
                ("c", "x > 1 || 1"),
                ("d", "clamp(x, -1, 1)"),
            ],
            &["a", "b", "c", "d"],
        );
        assert!(run(&c, &[f64::NAN]).iter().all(|v| v.is_nan()));
        assert_eq!(run(&c, &[5.0]), vec![1.0, 5.0, 1.0, 1.0]);
        assert_eq!(run(&c, &[-5.0]), vec![-5.0, 1.0, 1.0, -1.0]);
    }

    #[test]
    fn an_output_may_be_an_input_or_a_constant() {
        let c = compiled(&["x"], &[("k", "2 * 3")], &["x", "k"]);
        assert_eq!(run(&c, &[4.0]), vec![4.0, 6.0]);
    }
}
