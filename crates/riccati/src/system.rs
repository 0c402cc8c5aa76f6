//! Linear time-varying systems `Ẋ = A(t)X + B(t)U` (5.7).
//!
//! A system fills caller buffers with `A(t)` (n×n) and `B(t)` (n×m), both
//! **row-major** (`a[i*n + j] = A_ij`, `b[i*m + j] = B_ij`), so no nalgebra
//! type crosses this trait boundary. [`Lti`] holds constant matrices;
//! [`FnSystem`] wraps a closure, which is the easy way to write a
//! time-varying one such as the environment (5.24) of §5.5.

use nalgebra::DMatrix;

use crate::Error;

/// `Ẋ = A(t)X + B(t)U`, X ∈ ℝⁿ, U ∈ ℝᵐ (5.7).
pub trait LtvSystem {
    /// The number of states n.
    fn n_states(&self) -> usize;
    /// The number of inputs m.
    fn n_inputs(&self) -> usize;
    /// Writes `A(t)` into `a` (n·n, row-major) and `B(t)` into `b` (n·m,
    /// row-major). `t` in seconds. Every entry must be written (the buffers
    /// are reused and hold the previous time's values).
    fn matrices(&self, t: f64, a: &mut [f64], b: &mut [f64]);
}

impl<T: LtvSystem + ?Sized> LtvSystem for &T {
    fn n_states(&self) -> usize {
        (**self).n_states()
    }
    fn n_inputs(&self) -> usize {
        (**self).n_inputs()
    }
    fn matrices(&self, t: f64, a: &mut [f64], b: &mut [f64]) {
        (**self).matrices(t, a, b)
    }
}

/// A linear time-invariant system: constant `A` and `B`.
#[derive(Debug, Clone, PartialEq)]
pub struct Lti {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    a_rm: Vec<f64>,
    b_rm: Vec<f64>,
}

impl Lti {
    /// A system with constant `A` (n×n) and `B` (n×m, m ≥ 1). Refuses empty,
    /// mis-shaped or non-finite matrices with an [`Error`] naming `"A"` or
    /// `"B"`.
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>) -> Result<Self, Error> {
        check_finite("A", &a)?;
        check_finite("B", &b)?;
        if a.is_empty() {
            return Err(Error::Empty { field: "A" });
        }
        if !a.is_square() {
            return Err(Error::NotSquare {
                field: "A",
                rows: a.nrows(),
                cols: a.ncols(),
            });
        }
        if b.ncols() == 0 {
            return Err(Error::Empty { field: "B" });
        }
        if b.nrows() != a.nrows() {
            return Err(Error::Shape {
                field: "B",
                rows: b.nrows(),
                cols: b.ncols(),
                expected_rows: a.nrows(),
                expected_cols: b.ncols(),
            });
        }
        let a_rm = row_major(&a);
        let b_rm = row_major(&b);
        Ok(Self { a, b, a_rm, b_rm })
    }

    /// A system from row-major slices: `a` has n·n entries, `b` has n·m.
    pub fn from_row_major(n: usize, m: usize, a: &[f64], b: &[f64]) -> Result<Self, Error> {
        if a.len() != n * n {
            return Err(Error::Length {
                field: "A",
                expected: n * n,
                actual: a.len(),
            });
        }
        if b.len() != n * m {
            return Err(Error::Length {
                field: "B",
                expected: n * m,
                actual: b.len(),
            });
        }
        Self::new(
            DMatrix::from_row_slice(n, n, a),
            DMatrix::from_row_slice(n, m, b),
        )
    }

    /// `A`.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }

    /// `B`.
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
}

impl LtvSystem for Lti {
    fn n_states(&self) -> usize {
        self.a.nrows()
    }
    fn n_inputs(&self) -> usize {
        self.b.ncols()
    }
    fn matrices(&self, _t: f64, a: &mut [f64], b: &mut [f64]) {
        a.copy_from_slice(&self.a_rm);
        b.copy_from_slice(&self.b_rm);
    }
}

/// A time-varying system given by a closure
/// `f(t, a, b)` that fills `A(t)` and `B(t)` row-major.
///
/// ```
/// use shri_riccati::{FnSystem, LtvSystem};
/// // a unit mass with a time-varying damper: ẍ = −c(t)ẋ + u
/// let sys = FnSystem::new(2, 1, |t: f64, a: &mut [f64], b: &mut [f64]| {
///     a.copy_from_slice(&[0.0, 1.0, 0.0, -(1.0 + 0.5 * t.sin())]);
///     b.copy_from_slice(&[0.0, 1.0]);
/// });
/// let (mut a, mut b) = ([0.0; 4], [0.0; 2]);
/// sys.matrices(0.0, &mut a, &mut b);
/// assert_eq!(a[3], -1.0);
/// ```
pub struct FnSystem<F> {
    n_states: usize,
    n_inputs: usize,
    f: F,
}

impl<F: Fn(f64, &mut [f64], &mut [f64])> FnSystem<F> {
    /// A system of `n_states` states and `n_inputs` inputs whose matrices
    /// `f(t, a, b)` writes (row-major).
    pub fn new(n_states: usize, n_inputs: usize, f: F) -> Self {
        Self {
            n_states,
            n_inputs,
            f,
        }
    }
}

impl<F> std::fmt::Debug for FnSystem<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FnSystem")
            .field("n_states", &self.n_states)
            .field("n_inputs", &self.n_inputs)
            .finish_non_exhaustive()
    }
}

impl<F: Fn(f64, &mut [f64], &mut [f64])> LtvSystem for FnSystem<F> {
    fn n_states(&self) -> usize {
        self.n_states
    }
    fn n_inputs(&self) -> usize {
        self.n_inputs
    }
    fn matrices(&self, t: f64, a: &mut [f64], b: &mut [f64]) {
        (self.f)(t, a, b)
    }
}

/// Checks a system's dimensions (n ≥ 1, m ≥ 1 where inputs are needed).
pub(crate) fn check_dims<S: LtvSystem + ?Sized>(
    sys: &S,
    need_inputs: bool,
) -> Result<(usize, usize), Error> {
    let (n, m) = (sys.n_states(), sys.n_inputs());
    if n == 0 {
        return Err(Error::Empty { field: "A" });
    }
    if need_inputs && m == 0 {
        return Err(Error::Empty { field: "B" });
    }
    Ok((n, m))
}

/// Evaluates `A(t)`, `B(t)` into the buffers (n·n and n·m) and refuses
/// non-finite entries.
pub(crate) fn eval_checked<S: LtvSystem + ?Sized>(
    sys: &S,
    t: f64,
    a: &mut [f64],
    b: &mut [f64],
) -> Result<(), Error> {
    sys.matrices(t, a, b);
    if a.iter().chain(b.iter()).all(|v| v.is_finite()) {
        return Ok(());
    }
    let n = sys.n_states().max(1);
    let m = sys.n_inputs().max(1);
    if let Some(k) = a.iter().position(|v| !v.is_finite()) {
        return Err(Error::SystemNonFinite {
            matrix: "A",
            t,
            row: k / n,
            col: k % n,
            value: a[k],
        });
    }
    if let Some(k) = b.iter().position(|v| !v.is_finite()) {
        return Err(Error::SystemNonFinite {
            matrix: "B",
            t,
            row: k / m,
            col: k % m,
            value: b[k],
        });
    }
    Ok(())
}

/// The row-major entries of `m`.
pub(crate) fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(m.len());
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            v.push(m[(i, j)]);
        }
    }
    v
}

/// Refuses a matrix with a non-finite entry, naming the entry.
pub(crate) fn check_finite(field: &'static str, m: &DMatrix<f64>) -> Result<(), Error> {
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            let v = m[(i, j)];
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    field,
                    location: format!("[{i}][{j}]"),
                    value: v,
                });
            }
        }
    }
    Ok(())
}

/// Refuses a vector with a non-finite entry, naming the entry.
pub(crate) fn check_finite_vec(field: &'static str, v: &[f64]) -> Result<(), Error> {
    for (i, &x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(Error::NonFinite {
                field,
                location: format!("[{i}]"),
                value: x,
            });
        }
    }
    Ok(())
}

/// Refuses a non-finite scalar.
pub(crate) fn check_finite_scalar(field: &'static str, x: f64) -> Result<(), Error> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite {
            field,
            location: String::new(),
            value: x,
        })
    }
}

/// A horizon `t0 < tf` (both finite) split into `n_steps ≥ 1` intervals.
pub(crate) fn check_horizon(t0: f64, tf: f64, n_steps: usize) -> Result<(), Error> {
    check_finite_scalar("t0", t0)?;
    check_finite_scalar("tf", tf)?;
    if tf <= t0 {
        return Err(Error::Horizon { t0, tf });
    }
    if n_steps == 0 {
        return Err(Error::Zero { field: "n_steps" });
    }
    Ok(())
}
