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
//! Joint indices are 0-based. Parsing allocates; evaluation does not: the
//! parse is a postfix program (its subtrees of constants already folded)
//! run on a stack of at most [`MAX_DEPTH`] values, so a disturbance costs
//! one pass over a few instructions per evaluation, not a recursive walk.
//! Nesting is bounded (an expression nested deeper than [`MAX_DEPTH`] is
//! refused when parsed, with the column), so no file can overflow a stack.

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

/// The deepest an expression may nest: the whole expression, each
/// parenthesis and call, each unary minus and each `^` count a level (so
/// 31 parentheses fit), and no more operands than this may wait on the
/// evaluation stack at once.
pub const MAX_DEPTH: usize = 32;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

/// One instruction of the postfix program: leaves push a value, operators
/// replace the top one or two.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Node {
    Num(f64),
    Time,
    Q(usize),
    Qd(usize),
    NormQ,
    NormQd,
    Neg,
    Bin(Bin),
    Call(Func),
}

/// A parsed expression `f(t, q, q̇)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    /// Postfix: every operand's instructions come right before its operator.
    nodes: Vec<Node>,
    max_joint: Option<usize>,
}

struct Parser<'a> {
    src: &'a str,
    pos: usize,
    nodes: Vec<Node>,
    max_joint: Option<usize>,
    depth: usize,
}

#[inline]
fn binary(op: Bin, a: f64, b: f64) -> f64 {
    match op {
        Bin::Add => a + b,
        Bin::Sub => a - b,
        Bin::Mul => a * b,
        Bin::Div => a / b,
        Bin::Pow => a.powf(b),
    }
}

#[inline]
fn call(f: Func, x: f64) -> f64 {
    match f {
        Func::Sin => x.sin(),
        Func::Cos => x.cos(),
        Func::Tan => x.tan(),
        Func::Exp => shri_core::math::exp(x),
        Func::Ln => x.ln(),
        Func::Sqrt => x.sqrt(),
        Func::Abs => x.abs(),
        Func::Tanh => shri_core::math::tanh(x),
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
    /// Appends an instruction, folding it into a constant when its operands
    /// are constants (the last one or two instructions), computed by the
    /// same code evaluation runs.
    fn push(&mut self, n: Node) {
        let len = self.nodes.len();
        let last = |k: usize| match self.nodes.get(len.wrapping_sub(k)) {
            Some(Node::Num(x)) => Some(*x),
            _ => None,
        };
        let folded = match n {
            Node::Neg => last(1).map(|x| (1, -x)),
            Node::Call(f) => last(1).map(|x| (1, call(f, x))),
            Node::Bin(op) => match (last(2), last(1)) {
                (Some(a), Some(b)) => Some((2, binary(op, a, b))),
                _ => None,
            },
            _ => None,
        };
        match folded {
            Some((k, v)) => {
                self.nodes.truncate(len - k);
                self.nodes.push(Node::Num(v));
            }
            None => self.nodes.push(n),
        }
    }
    /// Enters one level of nesting; refused beyond [`MAX_DEPTH`].
    fn nest(&mut self) -> Result<(), SimError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.err(&format!("nested deeper than {MAX_DEPTH} levels")));
        }
        Ok(())
    }
    fn expr(&mut self) -> Result<(), SimError> {
        self.nest()?;
        self.term()?;
        loop {
            if self.eat("+") {
                self.term()?;
                self.push(Node::Bin(Bin::Add));
            } else if self.eat("-") {
                self.term()?;
                self.push(Node::Bin(Bin::Sub));
            } else {
                self.depth -= 1;
                return Ok(());
            }
        }
    }
    fn term(&mut self) -> Result<(), SimError> {
        self.unary()?;
        loop {
            if self.eat("*") {
                self.unary()?;
                self.push(Node::Bin(Bin::Mul));
            } else if self.eat("/") {
                self.unary()?;
                self.push(Node::Bin(Bin::Div));
            } else {
                return Ok(());
            }
        }
    }
    fn unary(&mut self) -> Result<(), SimError> {
        if self.eat("-") {
            self.nest()?;
            self.unary()?;
            self.depth -= 1;
            self.push(Node::Neg);
        } else {
            self.eat("+");
            self.atom()?;
            if self.eat("^") {
                self.nest()?;
                self.unary()?;
                self.depth -= 1;
                self.push(Node::Bin(Bin::Pow));
            }
        }
        Ok(())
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
    fn atom(&mut self) -> Result<(), SimError> {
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
            self.push(Node::Num(v));
            return Ok(());
        }
        if self.eat("(") {
            self.expr()?;
            if !self.eat(")") {
                return Err(self.err("expected ')'"));
            }
            return Ok(());
        }
        let word_len = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        let word = &rest[..word_len];
        self.pos += word_len;
        match word {
            "t" => {
                self.push(Node::Time);
                Ok(())
            }
            "pi" => {
                self.push(Node::Num(std::f64::consts::PI));
                Ok(())
            }
            "q" | "qd" => {
                if !self.eat("[") {
                    return Err(self.err("expected '[' after q or qd"));
                }
                let i = self.index()?;
                self.push(if word == "q" { Node::Q(i) } else { Node::Qd(i) });
                Ok(())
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
                self.push(n);
                Ok(())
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
                self.expr()?;
                if !self.eat(")") {
                    return Err(self.err("expected ')'"));
                }
                self.push(Node::Call(f));
                Ok(())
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
            depth: 0,
        };
        p.expr()?;
        p.skip_ws();
        if p.pos != src.len() {
            return Err(p.err("unexpected text"));
        }
        // the evaluation stack's high-water mark
        let (mut sp, mut deepest) = (0usize, 0usize);
        for n in &p.nodes {
            match n {
                Node::Neg | Node::Call(_) => {}
                Node::Bin(_) => sp -= 1,
                _ => sp += 1,
            }
            deepest = deepest.max(sp);
        }
        if deepest > MAX_DEPTH {
            return Err(p.err(&format!("more than {MAX_DEPTH} operands pending at once")));
        }
        Ok(Self {
            nodes: p.nodes,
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
        let mut st = [0.0f64; MAX_DEPTH];
        let mut sp = 0;
        for n in &self.nodes {
            let leaf = match *n {
                Node::Num(x) => x,
                Node::Time => t,
                Node::Q(i) => q[i],
                Node::Qd(i) => qd[i],
                Node::NormQ => q.iter().map(|x| x * x).sum::<f64>().sqrt(),
                Node::NormQd => qd.iter().map(|x| x * x).sum::<f64>().sqrt(),
                Node::Neg => {
                    st[sp - 1] = -st[sp - 1];
                    continue;
                }
                Node::Call(f) => {
                    st[sp - 1] = call(f, st[sp - 1]);
                    continue;
                }
                Node::Bin(op) => {
                    sp -= 1;
                    st[sp - 1] = binary(op, st[sp - 1], st[sp]);
                    continue;
                }
            };
            st[sp] = leaf;
            sp += 1;
        }
        st[0]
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
    fn constants_are_folded_and_the_rest_kept_in_order() {
        // −2·t: the constant folded into one instruction, then t, then ·
        let e = Expr::parse("-2*t").unwrap();
        assert_eq!(e.nodes, [Node::Num(-2.0), Node::Time, Node::Bin(Bin::Mul)]);
        let e = Expr::parse("(1 + 2) * sqrt(4) - q[0] / 2^3").unwrap();
        assert_eq!(e.nodes.len(), 5, "{:?}", e.nodes);
        assert_eq!(e.eval(0.0, &[8.0], &[]), 5.0);
        // 1 − 2 − 3 is (1 − 2) − 3; 2^3^2 is 2^(3^2)
        assert_eq!(Expr::parse("t - 2 - 3").unwrap().eval(1.0, &[], &[]), -4.0);
        assert_eq!(Expr::parse("t^3^2").unwrap().eval(2.0, &[], &[]), 512.0);
        // an expression may nest up to the limit, and evaluates there
        let deep = format!("{}t{}", "(".repeat(31), ")".repeat(31));
        assert_eq!(Expr::parse(&deep).unwrap().eval(0.5, &[], &[]), 0.5);
        // 31 levels but 46 operands pending at once: refused by the stack
        // bound, not the nesting one
        let wide = format!("{}t{}", "t+t*t^(".repeat(15), ")".repeat(15));
        let e = Expr::parse(&wide).unwrap_err().to_string();
        assert!(e.contains("operands pending"), "{e}");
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
            (&"(".repeat(40), "nested deeper than 32"),
            (&"-".repeat(100_000), "nested deeper than 32"),
        ] {
            let e = Expr::parse(src).unwrap_err().to_string();
            assert!(e.contains(what) && e.contains("column"), "{src}: {e}");
        }
    }
}
