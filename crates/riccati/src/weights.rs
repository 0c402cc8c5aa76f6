//! The quadratic weights of the cost (5.6).
//!
//! `E = ½∫ (XᵀQX + 2XᵀSU + UᵀRU) dt` with, as ERRATA ch. 5 corrects the
//! thesis's "0 ≤ S", `[[Q, S], [Sᵀ, R]] ⪰ 0` and `R ≻ 0`. [`Weights::new`]
//! checks exactly that (and symmetry), and precomputes the matrices every
//! solver uses: `R⁻¹`, `R⁻¹Sᵀ` and the Schur complement
//! `Q̄ = Q − SR⁻¹Sᵀ ⪰ 0`, so that with `Ā = A − BR⁻¹Sᵀ` and
//! `W = BR⁻¹Bᵀ` the Hamiltonian matrix of (5.11) is
//! `G = [[Ā, −W], [−Q̄, −Āᵀ]]`.

use nalgebra::{DMatrix, SymmetricEigen};

use crate::Error;
use crate::system::check_finite;

/// Relative asymmetry above which `Q`, `R` or `F` is refused.
const SYMMETRY_TOL: f64 = 1e-10;
/// `[[Q, S], [Sᵀ, R]]` is accepted if `λ_min ≥ −PSD_TOL·λ_max`.
pub(crate) const PSD_TOL: f64 = 1e-12;

/// Validated weights `Q` (n×n), `R` (m×m) and `S` (n×m) of (5.6).
#[derive(Debug, Clone, PartialEq)]
pub struct Weights {
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    s: DMatrix<f64>,
    has_s: bool,
    r_inv: DMatrix<f64>,
    r_inv_st: DMatrix<f64>,
    q_bar: DMatrix<f64>,
}

impl Weights {
    /// Validates `Q` (n×n), `R` (m×m) and the optional cross weight `S`
    /// (n×m; `None` is `S = 0`): finite, `Q` and `R` symmetric (to 1e-10
    /// relative; they are then symmetrised), `R ≻ 0`, and
    /// `[[Q, S], [Sᵀ, R]] ⪰ 0` (to `1e-12·λ_max`).
    pub fn new(q: DMatrix<f64>, r: DMatrix<f64>, s: Option<DMatrix<f64>>) -> Result<Self, Error> {
        check_finite("Q", &q)?;
        check_finite("R", &r)?;
        if let Some(s) = &s {
            check_finite("S", s)?;
        }
        check_square("Q", &q)?;
        check_square("R", &r)?;
        let (n, m) = (q.nrows(), r.nrows());
        let has_s = s.is_some();
        let s = s.unwrap_or_else(|| DMatrix::zeros(n, m));
        if s.nrows() != n || s.ncols() != m {
            return Err(Error::Shape {
                field: "S",
                rows: s.nrows(),
                cols: s.ncols(),
                expected_rows: n,
                expected_cols: m,
            });
        }
        let q = symmetrised("Q", &q)?;
        let r = symmetrised("R", &r)?;
        let r_eig = SymmetricEigen::new(r.clone()).eigenvalues;
        let (r_min, r_max) = min_max(r_eig.as_slice());
        if !(r_min > 0.0 && r_min > m as f64 * f64::EPSILON * r_max) {
            return Err(Error::NotPositiveDefinite {
                field: "R",
                min_eigenvalue: r_min,
            });
        }
        let mut block = DMatrix::zeros(n + m, n + m);
        block.view_mut((0, 0), (n, n)).copy_from(&q);
        block.view_mut((0, n), (n, m)).copy_from(&s);
        block.view_mut((n, 0), (m, n)).copy_from(&s.transpose());
        block.view_mut((n, n), (m, m)).copy_from(&r);
        let b_eig = SymmetricEigen::new(block).eigenvalues;
        let (b_min, b_max) = min_max(b_eig.as_slice());
        if b_min < -PSD_TOL * b_max.abs() {
            return Err(Error::NotPositiveSemidefinite {
                field: "[[Q, S], [Sᵀ, R]]",
                min_eigenvalue: b_min,
            });
        }
        let r_inv = match r.clone().cholesky() {
            Some(c) => symmetric_part(&c.inverse()),
            None => {
                return Err(Error::NotPositiveDefinite {
                    field: "R",
                    min_eigenvalue: r_min,
                });
            }
        };
        let r_inv_st = &r_inv * s.transpose();
        let q_bar = if has_s {
            symmetric_part(&(&q - &s * &r_inv_st))
        } else {
            q.clone()
        };
        Ok(Self {
            q,
            r,
            s,
            has_s,
            r_inv,
            r_inv_st,
            q_bar,
        })
    }

    /// The number of states n.
    pub fn n_states(&self) -> usize {
        self.q.nrows()
    }

    /// The number of inputs m.
    pub fn n_inputs(&self) -> usize {
        self.r.nrows()
    }

    /// `Q` (symmetrised).
    pub fn q(&self) -> &DMatrix<f64> {
        &self.q
    }

    /// `R` (symmetrised).
    pub fn r(&self) -> &DMatrix<f64> {
        &self.r
    }

    /// `S` (zero if none was given).
    pub fn s(&self) -> &DMatrix<f64> {
        &self.s
    }

    /// Whether a cross weight `S` was given.
    pub fn has_s(&self) -> bool {
        self.has_s
    }

    /// `R⁻¹`.
    pub fn r_inv(&self) -> &DMatrix<f64> {
        &self.r_inv
    }

    /// `R⁻¹Sᵀ` (m×n), the feed-through of the state into (5.10).
    pub fn r_inv_st(&self) -> &DMatrix<f64> {
        &self.r_inv_st
    }

    /// `Q̄ = Q − SR⁻¹Sᵀ ⪰ 0`, the lower-left block of `−G` in (5.11).
    pub fn q_bar(&self) -> &DMatrix<f64> {
        &self.q_bar
    }

    /// Checks that the weights fit a system of `n` states and `m` inputs.
    pub(crate) fn check_dims(&self, n: usize, m: usize) -> Result<(), Error> {
        if self.n_states() != n {
            return Err(Error::Shape {
                field: "Q",
                rows: self.q.nrows(),
                cols: self.q.ncols(),
                expected_rows: n,
                expected_cols: n,
            });
        }
        if self.n_inputs() != m {
            return Err(Error::Shape {
                field: "R",
                rows: self.r.nrows(),
                cols: self.r.ncols(),
                expected_rows: m,
                expected_cols: m,
            });
        }
        Ok(())
    }
}

pub(crate) fn check_square(field: &'static str, m: &DMatrix<f64>) -> Result<(), Error> {
    if m.is_empty() {
        return Err(Error::Empty { field });
    }
    if !m.is_square() {
        return Err(Error::NotSquare {
            field,
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    Ok(())
}

/// Refuses an asymmetric matrix (beyond `SYMMETRY_TOL` relative), returns
/// its symmetric part otherwise.
pub(crate) fn symmetrised(field: &'static str, m: &DMatrix<f64>) -> Result<DMatrix<f64>, Error> {
    let scale = m.amax().max(f64::MIN_POSITIVE);
    let mut worst = (0, 0, 0.0);
    for i in 0..m.nrows() {
        for j in i + 1..m.ncols() {
            let d = (m[(i, j)] - m[(j, i)]).abs();
            if d > worst.2 {
                worst = (i, j, d);
            }
        }
    }
    if worst.2 > SYMMETRY_TOL * scale {
        return Err(Error::NotSymmetric {
            field,
            row: worst.0,
            col: worst.1,
            difference: worst.2,
        });
    }
    Ok(symmetric_part(m))
}

/// `(M + Mᵀ)/2`.
pub(crate) fn symmetric_part(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

pub(crate) fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        })
}
