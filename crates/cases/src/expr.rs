//! Small arithmetic expressions of time and state for scenario files:
//! the thesis's disturbances and forces, e.g. §2.4's
//! `d_r = [2 sin(t), 3‖q‖, 6‖q̇‖]` is `["2*sin(t)", "3*norm(q)", "6*norm(qd)"]`.
//!
//! Grammar (usual precedence, `^` right-associative, unary minus):
//!
//! ```text
//! expr   := term (('+' | '-') term)*
//! term   := unary (('*' | '/') unary)*
//! unary  := '-' unary | power
//! power  := atom ('^' unary)?
//! atom   := number | 'pi' | 't' | 'q[' i ']' | 'qd[' i ']' | 'norm(q)' | 'norm(qd)'
//!         | func '(' expr ')' | '(' expr ')'
//! func   := sin | cos | tan | exp | ln | sqrt | abs | tanh | sign
//! ```
//!
//! Joint indices are 0-based. Parsing allocates; evaluation does not (a
//! tree in a flat arena, walked recursively).

use shri_plant::SimError;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Func {
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Sqrt,
    Abs,
    Tanh,
    Sign,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Node {
    Num(f64),
    Time,
    Q(usize),
    Qd(usize),
    NormQ,
    NormQd,
    Neg(usize),
    Add(usize, usize),
    Sub(usize, usize),
    Mul(usize, usize),
    Div(usize, usize),
    Pow(usize, usize),
    Call(Func, usize),
}

/// A parsed expression `f(t, q, q̇)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    nodes: Vec<Node>,
    root: usize,
    max_joint: Option<usize>,
}

struct Parser<'a> {
    src: &'a str,
    pos: usize,
    nodes: Vec<Node>,
    max_joint: Option<usize>,
}

impl Parser<'_> {
    fn err(&self, what: &str) -> SimError {
        SimError::Config(shri_core::ConfigError::new(
            "expression",
            format!("{what} at column {} of '{}'", self.pos + 1, self.src),
        ))
    }
    fn skip_ws(&mut self) {
        while self.src[self.pos..].starts_with(|c: char| c.is_whitespace()) {
            self.pos += 1;
        }
    }
    fn eat(&mut self, s: &str) -> bool {
        self.skip_ws();
        if self.src[self.pos..].starts_with(s) {
            self.pos += s.len();
            true
        } else {
            false
        }
    }
    fn push(&mut self, n: Node) -> usize {
        self.nodes.push(n);
        self.nodes.len() - 1
    }
    fn expr(&mut self) -> Result<usize, SimError> {
        let mut a = self.term()?;
        loop {
            if self.eat("+") {
                let b = self.term()?;
                a = self.push(Node::Add(a, b));
            } else if self.eat("-") {
                let b = self.term()?;
                a = self.push(Node::Sub(a, b));
            } else {
                return Ok(a);
            }
        }
    }
    fn term(&mut self) -> Result<usize, SimError> {
        let mut a = self.unary()?;
        loop {
            if self.eat("*") {
                let b = self.unary()?;
                a = self.push(Node::Mul(a, b));
            } else if self.eat("/") {
                let b = self.unary()?;
                a = self.push(Node::Div(a, b));
            } else {
                return Ok(a);
            }
        }
    }
    fn unary(&mut self) -> Result<usize, SimError> {
        if self.eat("-") {
            let a = self.unary()?;
            return Ok(self.push(Node::Neg(a)));
        }
        self.eat("+");
        let a = self.atom()?;
        if self.eat("^") {
            let b = self.unary()?;
            return Ok(self.push(Node::Pow(a, b)));
        }
        Ok(a)
    }
    fn index(&mut self) -> Result<usize, SimError> {
        self.skip_ws();
        let start = self.pos;
        while self.src[self.pos..].starts_with(|c: char| c.is_ascii_digit()) {
            self.pos += 1;
        }
        let i: usize = self.src[start..self.pos]
            .parse()
            .map_err(|_| self.err("expected a joint index"))?;
        if !self.eat("]") {
            return Err(self.err("expected ']'"));
        }
        self.max_joint = Some(self.max_joint.map_or(i, |m| m.max(i)));
        Ok(i)
    }
    fn atom(&mut self) -> Result<usize, SimError> {
        self.skip_ws();
        let rest = &self.src[self.pos..];
        if rest.starts_with(|c: char| c.is_ascii_digit() || c == '.') {
            let mut end = 0;
            let b = rest.as_bytes();
            while end < b.len()
                && (b[end].is_ascii_digit()
                    || b[end] == b'.'
                    || ((b[end] == b'e' || b[end] == b'E')
                        && end + 1 < b.len()
                        && (b[end + 1].is_ascii_digit()
                            || b[end + 1] == b'-'
                            || b[end + 1] == b'+'))
                    || ((b[end] == b'-' || b[end] == b'+')
                        && end > 0
                        && (b[end - 1] == b'e' || b[end - 1] == b'E')))
            {
                end += 1;
            }
            let v: f64 = rest[..end]
                .parse()
                .map_err(|_| self.err("malformed number"))?;
            self.pos += end;
            return Ok(self.push(Node::Num(v)));
        }
        if self.eat("(") {
            let a = self.expr()?;
            if !self.eat(")") {
                return Err(self.err("expected ')'"));
            }
            return Ok(a);
        }
        let word_len = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        let word = &rest[..word_len];
        self.pos += word_len;
        match word {
            "t" => Ok(self.push(Node::Time)),
            "pi" => Ok(self.push(Node::Num(std::f64::consts::PI))),
            "q" | "qd" => {
                if !self.eat("[") {
                    return Err(self.err("expected '[' after q or qd"));
                }
                let i = self.index()?;
                Ok(self.push(if word == "q" { Node::Q(i) } else { Node::Qd(i) }))
            }
            "norm" => {
                let n = if self.eat("(") && self.eat("qd") {
                    Node::NormQd
                } else if self.eat("q") {
                    Node::NormQ
                } else {
                    return Err(self.err("norm takes q or qd"));
                };
                if !self.eat(")") {
                    return Err(self.err("expected ')'"));
                }
                self.max_joint = Some(self.max_joint.unwrap_or(0));
                Ok(self.push(n))
            }
            _ => {
                let f = match word {
                    "sin" => Func::Sin,
                    "cos" => Func::Cos,
                    "tan" => Func::Tan,
                    "exp" => Func::Exp,
                    "ln" => Func::Ln,
                    "sqrt" => Func::Sqrt,
                    "abs" => Func::Abs,
                    "tanh" => Func::Tanh,
                    "sign" => Func::Sign,
                    "" => return Err(self.err("expected a number, variable or function")),
                    other => return Err(self.err(&format!("unknown name '{other}'"))),
                };
                if !self.eat("(") {
                    return Err(self.err("expected '(' after a function name"));
                }
                let a = self.expr()?;
                if !self.eat(")") {
                    return Err(self.err("expected ')'"));
                }
                Ok(self.push(Node::Call(f, a)))
            }
        }
    }
}

impl Expr {
    /// Parses `src`.
    ///
    /// # Errors
    /// [`SimError::Config`] naming the column and what was expected.
    pub fn parse(src: &str) -> Result<Self, SimError> {
        let mut p = Parser {
            src,
            pos: 0,
            nodes: Vec::new(),
            max_joint: None,
        };
        let root = p.expr()?;
        p.skip_ws();
        if p.pos != src.len() {
            return Err(p.err("unexpected text"));
        }
        Ok(Self {
            nodes: p.nodes,
            root,
            max_joint: p.max_joint,
        })
    }

    /// The largest joint index used (`norm` counts as joint 0), if any.
    pub fn max_joint(&self) -> Option<usize> {
        self.max_joint
    }

    /// Whether it reads the state (`q`, `qd`).
    pub fn uses_state(&self) -> bool {
        self.max_joint.is_some()
    }

    /// `f(t, q, q̇)`; `q` and `qd` must be longer than [`Expr::max_joint`].
    pub fn eval(&self, t: f64, q: &[f64], qd: &[f64]) -> f64 {
        self.node(self.root, t, q, qd)
    }

    fn node(&self, k: usize, t: f64, q: &[f64], qd: &[f64]) -> f64 {
        let v = |i: usize| self.node(i, t, q, qd);
        match self.nodes[k] {
            Node::Num(x) => x,
            Node::Time => t,
            Node::Q(i) => q[i],
            Node::Qd(i) => qd[i],
            Node::NormQ => q.iter().map(|x| x * x).sum::<f64>().sqrt(),
            Node::NormQd => qd.iter().map(|x| x * x).sum::<f64>().sqrt(),
            Node::Neg(a) => -v(a),
            Node::Add(a, b) => v(a) + v(b),
            Node::Sub(a, b) => v(a) - v(b),
            Node::Mul(a, b) => v(a) * v(b),
            Node::Div(a, b) => v(a) / v(b),
            Node::Pow(a, b) => v(a).powf(v(b)),
            Node::Call(f, a) => {
                let x = v(a);
                match f {
                    Func::Sin => x.sin(),
                    Func::Cos => x.cos(),
                    Func::Tan => x.tan(),
                    Func::Exp => x.exp(),
                    Func::Ln => x.ln(),
                    Func::Sqrt => x.sqrt(),
                    Func::Abs => x.abs(),
                    Func::Tanh => x.tanh(),
                    Func::Sign => {
                        if x > 0.0 {
                            1.0
                        } else if x < 0.0 {
                            -1.0
                        } else {
                            0.0
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluates_the_thesis_disturbances() {
        let q = [0.3, -0.4, 0.0];
        let qd = [1.0, 2.0, 2.0];
        let t = 0.7f64;
        let cases: [(&str, f64); 9] = [
            ("2*sin(t)", 2.0 * t.sin()),
            ("3*norm(q)", 3.0 * 0.5),
            ("6 * norm(qd)", 18.0),
            ("exp(-2*t)", (-2.0 * t).exp()),
            ("0.5*exp(-5*t)", 0.5 * (-5.0 * t).exp()),
            ("2*cos(q[1])", 2.0 * (-0.4f64).cos()),
            ("-2^2 + 1e-1 + 2.5E+1", -4.0 + 0.1 + 25.0),
            ("2^3^2", 512.0),
            (
                "(1 - sign(qd[0])) / sqrt(abs(-4)) + tanh(0) + ln(exp(pi))",
                std::f64::consts::PI,
            ),
        ];
        for (src, want) in cases {
            let e = Expr::parse(src).unwrap();
            assert!(
                (e.eval(t, &q, &qd) - want).abs() < 1e-14,
                "{src}: {}",
                e.eval(t, &q, &qd)
            );
        }
        assert_eq!(Expr::parse("q[2] + qd[1]").unwrap().max_joint(), Some(2));
        assert!(!Expr::parse("sin(t)").unwrap().uses_state());
    }

    #[test]
    fn malformed_expressions_name_the_column() {
        for (src, what) in [
            ("2*", "expected a number"),
            ("sin t", "expected '('"),
            ("foo(t)", "unknown name 'foo'"),
            ("q[x]", "joint index"),
            ("(1 + 2", "expected ')'"),
            ("1 2", "unexpected text"),
            ("norm(t)", "norm takes q or qd"),
        ] {
            let e = Expr::parse(src).unwrap_err().to_string();
            assert!(e.contains(what) && e.contains("column"), "{src}: {e}");
        }
    }
}
