//! The text syntax of expressions, as an airframe file writes them:
//!
//! ```text
//! 0.1095 + (5.6575 * alpha_rad + 4.231 * q_hat) * wing_mach
//! if(mach < 1, cd_sub(mach), cd_super(mach)) + k * (cl - 0.23)^2
//! ```
//!
//! Numbers (`2`, `-0.5`, `1.2e-3`), names (`[A-Za-z_][A-Za-z0-9_]*`: inputs, other
//! definitions), the constant `pi`, operators by increasing precedence `||`; `&&`; `<`
//! `<=` `>` `>=` `==` `!=` (non-associative); `+` `-`; `*` `/`; unary `-` `!`; `^`
//! (right-associative, binding tighter than a unary minus on its left: `-x^2` is
//! `-(x^2)`); parentheses; calls of the built-in functions (`abs sqrt exp ln log10 sin
//! cos tan asin acos atan sinh cosh tanh floor ceil trunc sign deg rad`, `atan2(y, x)`,
//! `rem(a, b)`, `pow(a, b)`, `min(a, b, ...)`, `max(a, b, ...)`, `clamp(x, lo, hi)`,
//! `if(condition, then, otherwise)`) and of gridded tables by name, one argument per
//! dimension (`cx0(alpha_deg, elevator_deg)`). Comparisons and logical operators give 1 or
//! 0; a condition is true where it is non-zero.
//!
//! May use: nothing outside [`crate::expr`].

use super::ExprError;
use super::ast::{Binary, Builtin, Expr, Unary, builtin};

/// Parse one expression. Errors give the 0-based character offset in `text`.
pub fn parse(text: &str) -> Result<Expr, ExprError> {
    let mut p = Parser {
        chars: text.chars().collect(),
        at: 0,
    };
    let e = p.or()?;
    p.skip_space();
    if p.at < p.chars.len() {
        return Err(p.error(format!("unexpected `{}`", p.chars[p.at])));
    }
    Ok(e)
}

struct Parser {
    chars: Vec<char>,
    at: usize,
}

impl Parser {
    fn error(&self, message: impl Into<String>) -> ExprError {
        ExprError::at(self.at, message)
    }

    fn skip_space(&mut self) {
        while self.chars.get(self.at).is_some_and(|c| c.is_whitespace()) {
            self.at += 1;
        }
    }

    fn peek(&mut self) -> Option<char> {
        self.skip_space();
        self.chars.get(self.at).copied()
    }

    /// Consume `token` if it comes next (after white space).
    fn eat(&mut self, token: &str) -> bool {
        self.skip_space();
        let t: Vec<char> = token.chars().collect();
        if self.chars[self.at..].starts_with(&t) {
            self.at += t.len();
            true
        } else {
            false
        }
    }

    fn expect(&mut self, token: &str) -> Result<(), ExprError> {
        if self.eat(token) {
            Ok(())
        } else {
            let found = match self.peek() {
                Some(c) => format!("`{c}`"),
                None => "the end".to_string(),
            };
            Err(self.error(format!("expected `{token}`, found {found}")))
        }
    }

    fn or(&mut self) -> Result<Expr, ExprError> {
        let mut e = self.and()?;
        while self.eat("||") {
            e = Expr::binary(Binary::Or, e, self.and()?);
        }
        Ok(e)
    }

    fn and(&mut self) -> Result<Expr, ExprError> {
        let mut e = self.comparison()?;
        while self.eat("&&") {
            e = Expr::binary(Binary::And, e, self.comparison()?);
        }
        Ok(e)
    }

    fn comparison(&mut self) -> Result<Expr, ExprError> {
        let a = self.sum()?;
        // two-character operators first
        let op = [
            ("<=", Binary::Le),
            (">=", Binary::Ge),
            ("==", Binary::Eq),
            ("!=", Binary::Ne),
            ("<", Binary::Lt),
            (">", Binary::Gt),
        ]
        .into_iter()
        .find(|(t, _)| self.eat(t));
        let Some((_, op)) = op else {
            return Ok(a);
        };
        let b = self.sum()?;
        if ["<=", ">=", "==", "!=", "<", ">"].iter().any(|t| {
            self.skip_space();
            self.chars[self.at..].starts_with(&t.chars().collect::<Vec<_>>())
        }) {
            return Err(self
                .error("comparisons do not chain: write `a < b && b < c` instead of `a < b < c`"));
        }
        Ok(Expr::binary(op, a, b))
    }

    fn sum(&mut self) -> Result<Expr, ExprError> {
        let mut e = self.term()?;
        loop {
            if self.eat("+") {
                e = Expr::binary(Binary::Add, e, self.term()?);
            } else if self.peek() == Some('-') {
                self.at += 1;
                e = Expr::binary(Binary::Sub, e, self.term()?);
            } else {
                return Ok(e);
            }
        }
    }

    fn term(&mut self) -> Result<Expr, ExprError> {
        let mut e = self.unary()?;
        loop {
            if self.eat("*") {
                e = Expr::binary(Binary::Mul, e, self.unary()?);
            } else if self.eat("/") {
                e = Expr::binary(Binary::Div, e, self.unary()?);
            } else {
                return Ok(e);
            }
        }
    }

    fn unary(&mut self) -> Result<Expr, ExprError> {
        if self.peek() == Some('-') {
            self.at += 1;
            let a = self.unary()?;
            // a literal's sign belongs to the literal
            return Ok(match a {
                Expr::Number(v) => Expr::Number(-v),
                a => Expr::unary(Unary::Neg, a),
            });
        }
        if self.peek() == Some('!') && self.chars.get(self.at + 1) != Some(&'=') {
            self.at += 1;
            return Ok(Expr::unary(Unary::Not, self.unary()?));
        }
        self.power()
    }

    fn power(&mut self) -> Result<Expr, ExprError> {
        let base = self.primary()?;
        if self.eat("^") {
            let exponent = self.unary()?;
            return Ok(Expr::binary(Binary::Pow, base, exponent));
        }
        Ok(base)
    }

    fn primary(&mut self) -> Result<Expr, ExprError> {
        match self.peek() {
            Some('(') => {
                self.at += 1;
                let e = self.or()?;
                self.expect(")")?;
                Ok(e)
            }
            Some(c) if c.is_ascii_digit() || c == '.' => self.number(),
            Some(c) if c.is_ascii_alphabetic() || c == '_' => {
                let start = self.at;
                while self
                    .chars
                    .get(self.at)
                    .is_some_and(|c| c.is_ascii_alphanumeric() || *c == '_')
                {
                    self.at += 1;
                }
                let name: String = self.chars[start..self.at].iter().collect();
                if self.peek() == Some('(') {
                    self.at += 1;
                    let args = self.arguments()?;
                    return call(&name, args).map_err(|m| ExprError::at(start, m));
                }
                if name == "pi" {
                    return Ok(Expr::Number(std::f64::consts::PI));
                }
                if builtin(&name).is_some() {
                    return Err(ExprError::at(
                        start,
                        format!("`{name}` is a function: write `{name}(...)`"),
                    ));
                }
                Ok(Expr::Var(name))
            }
            Some(c) => Err(self.error(format!("unexpected `{c}`"))),
            None => Err(self.error("unexpected end: an operand is missing")),
        }
    }

    /// The arguments of a call, after its `(`, through its `)`.
    fn arguments(&mut self) -> Result<Vec<Expr>, ExprError> {
        let mut args = Vec::new();
        if self.eat(")") {
            return Ok(args);
        }
        loop {
            args.push(self.or()?);
            if self.eat(")") {
                return Ok(args);
            }
            if !self.eat(",") {
                let found = match self.peek() {
                    Some(c) => format!("`{c}`"),
                    None => "the end".to_string(),
                };
                return Err(self.error(format!("expected `,` or `)`, found {found}")));
            }
        }
    }

    fn number(&mut self) -> Result<Expr, ExprError> {
        let start = self.at;
        let digits = |p: &mut Parser| {
            let from = p.at;
            while p.chars.get(p.at).is_some_and(|c| c.is_ascii_digit()) {
                p.at += 1;
            }
            p.at > from
        };
        let whole = digits(self);
        let mut fraction = false;
        if self.chars.get(self.at) == Some(&'.') {
            self.at += 1;
            fraction = digits(self);
        }
        if !whole && !fraction {
            return Err(ExprError::at(start, "a number needs digits"));
        }
        if matches!(self.chars.get(self.at), Some('e') | Some('E')) {
            let mark = self.at;
            self.at += 1;
            if matches!(self.chars.get(self.at), Some('+') | Some('-')) {
                self.at += 1;
            }
            if !digits(self) {
                self.at = mark;
                return Err(ExprError::at(mark, "an exponent needs digits (`1e-3`)"));
            }
        }
        let text: String = self.chars[start..self.at].iter().collect();
        text.parse::<f64>()
            .map(Expr::Number)
            .map_err(|_| ExprError::at(start, format!("`{text}` is not a number")))
    }
}

/// A call of `name` with `args`: a built-in function, or a table lookup.
fn call(name: &str, mut args: Vec<Expr>) -> Result<Expr, String> {
    let arity = |n: usize| {
        if args.len() == n {
            Ok(())
        } else {
            Err(format!(
                "`{name}` takes {n} argument{}, got {}",
                if n == 1 { "" } else { "s" },
                args.len()
            ))
        }
    };
    match builtin(name) {
        Some(Builtin::U(op)) => {
            arity(1)?;
            Ok(Expr::unary(op, args.remove(0)))
        }
        Some(Builtin::B(op)) => {
            arity(2)?;
            let b = args.remove(1);
            Ok(Expr::binary(op, args.remove(0), b))
        }
        Some(Builtin::N(op)) => {
            if args.len() < 2 {
                return Err(format!(
                    "`{name}` takes two or more arguments, got {}",
                    args.len()
                ));
            }
            Ok(Expr::chain(op, args).expect("two or more"))
        }
        Some(Builtin::If) => {
            arity(3)?;
            let otherwise = args.remove(2);
            let then = args.remove(1);
            Ok(Expr::select(args.remove(0), then, otherwise))
        }
        Some(Builtin::Clamp) => {
            arity(3)?;
            let hi = args.remove(2);
            let lo = args.remove(1);
            Ok(Expr::binary(
                Binary::Min,
                Expr::binary(Binary::Max, args.remove(0), lo),
                hi,
            ))
        }
        None if name == "pi" => Err("`pi` is a constant, not a function".to_string()),
        None if args.is_empty() => Err(format!("table `{name}` needs its arguments")),
        None => Ok(Expr::Table(name.to_string(), args)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn n(v: f64) -> Expr {
        Expr::Number(v)
    }

    #[test]
    fn precedence_of_the_arithmetic_operators() {
        // 1 + 2 * 3 ^ 2 = 1 + (2 * (3 ^ 2))
        assert_eq!(
            parse("1 + 2 * 3 ^ 2").unwrap(),
            Expr::binary(
                Binary::Add,
                n(1.0),
                Expr::binary(
                    Binary::Mul,
                    n(2.0),
                    Expr::binary(Binary::Pow, n(3.0), n(2.0))
                )
            )
        );
        // a - b - c is (a - b) - c
        assert_eq!(
            parse("a - b - c").unwrap(),
            Expr::binary(
                Binary::Sub,
                Expr::binary(Binary::Sub, Expr::var("a"), Expr::var("b")),
                Expr::var("c")
            )
        );
    }

    #[test]
    fn power_is_right_associative_and_binds_over_unary_minus() {
        assert_eq!(
            parse("-x^2").unwrap(),
            Expr::unary(
                Unary::Neg,
                Expr::binary(Binary::Pow, Expr::var("x"), n(2.0))
            )
        );
        assert_eq!(
            parse("2^3^2").unwrap(),
            Expr::binary(
                Binary::Pow,
                n(2.0),
                Expr::binary(Binary::Pow, n(3.0), n(2.0))
            )
        );
        assert_eq!(
            parse("x^-1").unwrap(),
            Expr::binary(Binary::Pow, Expr::var("x"), n(-1.0))
        );
    }

    #[test]
    fn comparisons_and_logic() {
        assert_eq!(
            parse("a < 1 && !b || c >= 2").unwrap(),
            Expr::binary(
                Binary::Or,
                Expr::binary(
                    Binary::And,
                    Expr::binary(Binary::Lt, Expr::var("a"), n(1.0)),
                    Expr::unary(Unary::Not, Expr::var("b"))
                ),
                Expr::binary(Binary::Ge, Expr::var("c"), n(2.0))
            )
        );
        assert!(parse("a != b").is_ok());
        let e = parse("a < b < c").unwrap_err();
        assert!(e.message.contains("do not chain"), "{e:?}");
    }

    #[test]
    fn calls_builtins_and_tables() {
        assert_eq!(
            parse("if(x > 0, sin(x), 0)").unwrap(),
            Expr::select(
                Expr::binary(Binary::Gt, Expr::var("x"), n(0.0)),
                Expr::unary(Unary::Sin, Expr::var("x")),
                n(0.0)
            )
        );
        assert_eq!(
            parse("min(a, b, c)").unwrap(),
            Expr::binary(
                Binary::Min,
                Expr::binary(Binary::Min, Expr::var("a"), Expr::var("b")),
                Expr::var("c")
            )
        );
        assert_eq!(
            parse("cx0(alpha_deg, de)").unwrap(),
            Expr::Table(
                "cx0".to_string(),
                vec![Expr::var("alpha_deg"), Expr::var("de")]
            )
        );
        assert_eq!(parse("pi").unwrap(), n(std::f64::consts::PI));
    }

    #[test]
    fn numbers() {
        for (t, v) in [
            ("2", 2.0),
            (".5", 0.5),
            ("1.", 1.0),
            ("1.2e-3", 1.2e-3),
            ("3E2", 300.0),
        ] {
            assert_eq!(parse(t).unwrap(), n(v), "{t}");
        }
    }

    #[test]
    fn errors_point_at_the_offending_character() {
        let e = parse("1 + * 2").unwrap_err();
        assert_eq!(e.offset, Some(4));
        let e = parse("sin(x").unwrap_err();
        assert!(e.message.contains("expected `,` or `)`"), "{e:?}");
        let e = parse("(x").unwrap_err();
        assert!(e.message.contains("expected `)`"), "{e:?}");
        let e = parse("atan2(1)").unwrap_err();
        assert!(e.message.contains("takes 2 arguments"), "{e:?}");
        assert_eq!(e.offset, Some(0));
        let e = parse("2 x").unwrap_err();
        assert_eq!(e.offset, Some(2));
        let e = parse("1e+").unwrap_err();
        assert!(e.message.contains("exponent"), "{e:?}");
        let e = parse("sin + 1").unwrap_err();
        assert!(e.message.contains("is a function"), "{e:?}");
        let e = parse("").unwrap_err();
        assert!(e.message.contains("missing"), "{e:?}");
    }
}
