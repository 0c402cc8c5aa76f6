//! JSON problem and solution files (feature `json`), for
//! `shri riccati solve --problem P.json --out S.json`.
//!
//! A [`Problem`] is a fixed end-point LQ problem (5.5)–(5.7) with constant
//! matrices, each given as an array of rows:
//!
//! ```json
//! {"t0": 0, "tf": 1, "n_steps": 100,
//!  "A": [[0, 1], [0, 0]], "B": [[0], [1]],
//!  "Q": [[1, 0], [0, 0]], "R": [[1]], "S": [[0], [0]],
//!  "x0": [1, 0], "xf": [0, 0]}
//! ```
//!
//! (`S` optional, zero if absent; unknown fields are refused). The
//! [`Solution`] holds the output grid `t` (`n_steps + 1` uniform times, the
//! last `tf`), the state `x` and control `u` per time, `lambda0 = λ(t₀)`,
//! the `cost` (5.6) and `endpoint_error = ‖X(t_f) − X_f‖₂`. Every problem
//! that cannot be solved is an [`Error`] naming the field.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::{
    Error, FixedEndpointProblem, FixedEndpointSolution, Lti, SolveOptions, Weights,
    solve_fixed_endpoint,
};

/// A fixed end-point problem with constant matrices (row arrays).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Problem {
    /// Initial time t₀ (s).
    pub t0: f64,
    /// Final time t_f > t₀ (s).
    pub tf: f64,
    /// Output intervals (≥ 1).
    pub n_steps: usize,
    /// `A` (n×n).
    #[serde(rename = "A")]
    pub a: Vec<Vec<f64>>,
    /// `B` (n×m).
    #[serde(rename = "B")]
    pub b: Vec<Vec<f64>>,
    /// `Q` (n×n, symmetric).
    #[serde(rename = "Q")]
    pub q: Vec<Vec<f64>>,
    /// `R` (m×m, symmetric positive definite).
    #[serde(rename = "R")]
    pub r: Vec<Vec<f64>>,
    /// `S` (n×m), zero if absent; `[[Q, S], [Sᵀ, R]] ⪰ 0`.
    #[serde(rename = "S", default, skip_serializing_if = "Option::is_none")]
    pub s: Option<Vec<Vec<f64>>>,
    /// `X(t₀)` (n).
    pub x0: Vec<f64>,
    /// `X(t_f)` (n).
    pub xf: Vec<f64>,
}

/// The optimal trajectory on the output grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solution {
    /// The `n_steps + 1` output times (s).
    pub t: Vec<f64>,
    /// `X(t_k)`, one row of n per time.
    pub x: Vec<Vec<f64>>,
    /// `U(t_k)` (5.10), one row of m per time.
    pub u: Vec<Vec<f64>>,
    /// `λ(t₀)`.
    pub lambda0: Vec<f64>,
    /// The cost (5.6).
    pub cost: f64,
    /// `‖X(t_f) − X_f‖₂`.
    pub endpoint_error: f64,
}

impl From<&FixedEndpointSolution> for Solution {
    fn from(s: &FixedEndpointSolution) -> Self {
        Self {
            t: s.t.clone(),
            x: (0..s.n_points()).map(|k| s.x(k).to_vec()).collect(),
            u: (0..s.n_points()).map(|k| s.u(k).to_vec()).collect(),
            lambda0: s.lambda0.clone(),
            cost: s.cost,
            endpoint_error: s.endpoint_error,
        }
    }
}

/// A matrix from an array of rows; refuses an empty or ragged array and
/// non-finite entries, naming `field`.
fn matrix_from_rows(field: &'static str, rows: &[Vec<f64>]) -> Result<DMatrix<f64>, Error> {
    let n_rows = rows.len();
    let n_cols = rows.first().map_or(0, Vec::len);
    if n_rows == 0 || n_cols == 0 {
        return Err(Error::Empty { field });
    }
    for (i, row) in rows.iter().enumerate() {
        if row.len() != n_cols {
            return Err(Error::Ragged {
                field,
                row: i,
                expected: n_cols,
                actual: row.len(),
            });
        }
        for (j, &v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    field,
                    location: format!("[{i}][{j}]"),
                    value: v,
                });
            }
        }
    }
    Ok(DMatrix::from_fn(n_rows, n_cols, |i, j| rows[i][j]))
}

fn expect_shape(
    field: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), Error> {
    if m.nrows() == rows && m.ncols() == cols {
        return Ok(());
    }
    if rows == cols && !m.is_square() {
        return Err(Error::NotSquare {
            field,
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    Err(Error::Shape {
        field,
        rows: m.nrows(),
        cols: m.ncols(),
        expected_rows: rows,
        expected_cols: cols,
    })
}

impl Problem {
    /// Validates the problem and converts it to the typed form.
    pub fn to_typed(&self) -> Result<(Lti, FixedEndpointProblem), Error> {
        let a = matrix_from_rows("A", &self.a)?;
        if !a.is_square() {
            return Err(Error::NotSquare {
                field: "A",
                rows: a.nrows(),
                cols: a.ncols(),
            });
        }
        let n = a.nrows();
        let b = matrix_from_rows("B", &self.b)?;
        let m = b.ncols();
        expect_shape("B", &b, n, m)?;
        let q = matrix_from_rows("Q", &self.q)?;
        expect_shape("Q", &q, n, n)?;
        let r = matrix_from_rows("R", &self.r)?;
        expect_shape("R", &r, m, m)?;
        let s = match &self.s {
            Some(rows) => {
                let s = matrix_from_rows("S", rows)?;
                expect_shape("S", &s, n, m)?;
                Some(s)
            }
            None => None,
        };
        let sys = Lti::new(a, b)?;
        let weights = Weights::new(q, r, s)?;
        let problem = FixedEndpointProblem {
            t0: self.t0,
            tf: self.tf,
            n_steps: self.n_steps,
            x0: self.x0.clone(),
            xf: self.xf.clone(),
            weights,
        };
        Ok((sys, problem))
    }

    /// Solves with the default [`SolveOptions`].
    pub fn solve(&self) -> Result<Solution, Error> {
        let (sys, problem) = self.to_typed()?;
        let sol = solve_fixed_endpoint(&sys, &problem, &SolveOptions::default())?;
        Ok(Solution::from(&sol))
    }
}

/// Parses a [`Problem`], solves it and returns the [`Solution`] as JSON.
///
/// ```
/// let p = r#"{"t0": 0, "tf": 1, "n_steps": 10, "A": [[0]], "B": [[1]],
///             "Q": [[0]], "R": [[1]], "x0": [0], "xf": [1]}"#;
/// let s: shri_riccati::json::Solution = serde_json::from_str(&shri_riccati::solve_json(p)?).unwrap();
/// // ẋ = u from 0 to 1 in 1 s at least energy: u ≡ 1, cost ½
/// assert!(s.u.iter().all(|u| (u[0] - 1.0).abs() < 1e-12));
/// assert!((s.cost - 0.5).abs() < 1e-12);
/// # Ok::<(), shri_riccati::Error>(())
/// ```
pub fn solve_json(problem: &str) -> Result<String, Error> {
    let p: Problem = serde_json::from_str(problem).map_err(|e| Error::Json {
        message: e.to_string(),
    })?;
    let s = p.solve()?;
    serde_json::to_string(&s).map_err(|e| Error::Json {
        message: e.to_string(),
    })
}
