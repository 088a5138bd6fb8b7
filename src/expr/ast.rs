//! The expression tree: what a parser (the text syntax of [`super::parse`], or an importer's
//! reading of MathML) hands to the compiler ([`super::compile`]). Names are still strings
//! here; the compiler resolves each one to a slot once.
//!
//! May use: nothing outside [`crate::expr`].

/// A unary operator or one-argument function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unary {
    Neg,
    /// Logical not: 1 where the operand is 0, else 0.
    Not,
    Abs,
    Sqrt,
    Exp,
    /// Natural logarithm.
    Ln,
    Log10,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Floor,
    Ceil,
    /// Toward zero.
    Trunc,
    /// -1, 0 or +1 (0 at 0, NaN at NaN).
    Sign,
    /// Radians to degrees ([`f64::to_degrees`]).
    Deg,
    /// Degrees to radians ([`f64::to_radians`]).
    Rad,
}

/// A binary operator or two-argument function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Binary {
    Add,
    Sub,
    Mul,
    Div,
    /// `a ^ b` ([`f64::powf`]; a constant exponent 2 or 3 is compiled as the product
    /// `a * a` or `a * a * a`, as a hand-written model would write it).
    Pow,
    Min,
    Max,
    /// Four-quadrant arctangent of `a / b`.
    Atan2,
    /// Remainder with the sign of `a` (C's `fmod`, MathML's `rem`).
    Rem,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    /// Logical and: 1 where both operands are non-zero, else 0.
    And,
    Or,
    Xor,
}

/// An expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    Number(f64),
    /// A named signal: an input, another definition or (called) a table.
    Var(String),
    Unary(Unary, Box<Expr>),
    Binary(Binary, Box<Expr>, Box<Expr>),
    /// `if(condition, then, otherwise)`: `then` where `condition` is non-zero. Both
    /// branches are evaluated (they have no side effects); the condition picks one.
    Select(Box<Expr>, Box<Expr>, Box<Expr>),
    /// A gridded table by name, looked up at the arguments (one per dimension).
    Table(String, Vec<Expr>),
}

impl Expr {
    pub fn var(name: &str) -> Expr {
        Expr::Var(name.to_string())
    }

    pub fn unary(op: Unary, a: Expr) -> Expr {
        Expr::Unary(op, Box::new(a))
    }

    pub fn binary(op: Binary, a: Expr, b: Expr) -> Expr {
        Expr::Binary(op, Box::new(a), Box::new(b))
    }

    pub fn select(condition: Expr, then: Expr, otherwise: Expr) -> Expr {
        Expr::Select(Box::new(condition), Box::new(then), Box::new(otherwise))
    }

    /// `lo <= x <= hi` enforced: `min(max(x, lo), hi)`.
    pub fn clamp(x: Expr, lo: f64, hi: f64) -> Expr {
        Expr::binary(
            Binary::Min,
            Expr::binary(Binary::Max, x, Expr::Number(lo)),
            Expr::Number(hi),
        )
    }

    /// A left-to-right chain `((a op b) op c) ...` of one operator over the terms (the
    /// first term alone for one term); `None` for none.
    pub fn chain(op: Binary, terms: Vec<Expr>) -> Option<Expr> {
        let mut it = terms.into_iter();
        let first = it.next()?;
        Some(it.fold(first, |acc, t| Expr::binary(op, acc, t)))
    }

    /// Every name the expression refers to (variables and tables), in order of appearance,
    /// repeats included.
    pub fn names(&self, out: &mut Vec<String>) {
        match self {
            Expr::Number(_) => {}
            Expr::Var(n) => out.push(n.clone()),
            Expr::Unary(_, a) => a.names(out),
            Expr::Binary(_, a, b) => {
                a.names(out);
                b.names(out);
            }
            Expr::Select(c, a, b) => {
                c.names(out);
                a.names(out);
                b.names(out);
            }
            Expr::Table(n, args) => {
                out.push(n.clone());
                for a in args {
                    a.names(out);
                }
            }
        }
    }
}

/// The built-in functions of the text syntax and their arity: a unary or binary operation,
/// or `if`. `min` and `max` take two or more arguments.
pub(crate) fn builtin(name: &str) -> Option<Builtin> {
    use Builtin::*;
    Some(match name {
        "abs" => U(Unary::Abs),
        "sqrt" => U(Unary::Sqrt),
        "exp" => U(Unary::Exp),
        "ln" => U(Unary::Ln),
        "log10" => U(Unary::Log10),
        "sin" => U(Unary::Sin),
        "cos" => U(Unary::Cos),
        "tan" => U(Unary::Tan),
        "asin" => U(Unary::Asin),
        "acos" => U(Unary::Acos),
        "atan" => U(Unary::Atan),
        "sinh" => U(Unary::Sinh),
        "cosh" => U(Unary::Cosh),
        "tanh" => U(Unary::Tanh),
        "floor" => U(Unary::Floor),
        "ceil" => U(Unary::Ceil),
        "trunc" => U(Unary::Trunc),
        "sign" => U(Unary::Sign),
        "deg" => U(Unary::Deg),
        "rad" => U(Unary::Rad),
        "atan2" => B(Binary::Atan2),
        "rem" => B(Binary::Rem),
        "pow" => B(Binary::Pow),
        "min" => N(Binary::Min),
        "max" => N(Binary::Max),
        "if" => If,
        "clamp" => Clamp,
        _ => return None,
    })
}

/// How a built-in function name is applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Builtin {
    U(Unary),
    B(Binary),
    /// Two or more arguments, folded left to right.
    N(Binary),
    If,
    /// `clamp(x, lo, hi)` = `min(max(x, lo), hi)`.
    Clamp,
}

/// Names the text syntax reserves: the built-in functions and the constant `pi`.
pub fn is_reserved(name: &str) -> bool {
    name == "pi" || builtin(name).is_some()
}
