//! The continuous Lyapunov equation `AᵀP + PA = −Q` by Bartels–Stewart.
//!
//! `A = UTUᵀ` (real Schur, [`crate::RealSchur`]) turns the equation into
//! `TᵀP̃ + P̃T = −Q̃` with `P̃ = UᵀPU`, `Q̃ = UᵀQU`, solved block by block
//! (1×1 and 2×2 diagonal blocks of T) by forward substitution, each block a
//! Sylvester equation of size ≤ 4 solved with complete pivoting; then
//! `P = UP̃Uᵀ`, symmetrised. O(n³). Unique iff no two eigenvalues of A sum
//! to zero (for a Hurwitz A, `P = ∫₀^∞ e^{Aᵀt}Qe^{At}dt`); otherwise
//! [`Error::SingularLyapunov`]. Measured residual on random stable systems
//! up to n = 12: `‖AᵀP + PA + Q‖_F / ‖Q‖_F` ≈ 1e-15…1e-13 (tests).
//!
//! For the "controllability" form `AP + PAᵀ = −Q` call it with `Aᵀ`.

use nalgebra::DMatrix;

use crate::Error;
use crate::schur::{RealSchur, small_sylvester};
use crate::system::check_finite;
use crate::weights::{check_square, symmetric_part};

/// Solves `AᵀP + PA = −Q` (A n×n, Q n×n; fields `"A"`, `"Q"`). For
/// symmetric Q the result is symmetric.
///
/// ```
/// use shri_riccati::{lyapunov, nalgebra::DMatrix};
/// let a = DMatrix::from_row_slice(2, 2, &[-1.0, 2.0, 0.0, -3.0]);
/// let q = DMatrix::identity(2, 2);
/// let p = lyapunov(&a, &q)?;
/// let r = a.transpose() * &p + &p * &a + &q;
/// assert!(r.norm() < 1e-14);
/// # Ok::<(), shri_riccati::Error>(())
/// ```
pub fn lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, Error> {
    check_finite("A", a)?;
    check_finite("Q", q)?;
    check_square("A", a)?;
    check_square("Q", q)?;
    let n = a.nrows();
    if q.nrows() != n {
        return Err(Error::Shape {
            field: "Q",
            rows: q.nrows(),
            cols: q.ncols(),
            expected_rows: n,
            expected_cols: n,
        });
    }
    let schur = RealSchur::new(a)?;
    let p = solve_schur(&schur, q)?;
    let symmetric = (q - q.transpose()).amax() <= 1e-14 * q.amax();
    Ok(if symmetric { symmetric_part(&p) } else { p })
}

/// `AᵀP + PA = −Q` given the Schur form of A.
pub(crate) fn solve_schur(s: &RealSchur, q: &DMatrix<f64>) -> Result<DMatrix<f64>, Error> {
    let (u, t) = (&s.u, &s.t);
    let n = t.nrows();
    let qt = u.transpose() * q * u;
    let blocks = s.blocks();
    let mut pt = DMatrix::<f64>::zeros(n, n);
    // T_IIᵀ P_IJ + P_IJ T_JJ = −Q_IJ − Σ_{K<I} T_KIᵀ P_KJ − Σ_{K<J} P_IK T_KJ
    for &(j0, js) in &blocks {
        for &(i0, is) in &blocks {
            let mut c = -qt.view((i0, j0), (is, js)).clone_owned();
            for &(k0, ks) in &blocks {
                if k0 >= i0 {
                    break;
                }
                c -= t.view((k0, i0), (ks, is)).transpose() * pt.view((k0, j0), (ks, js));
            }
            for &(k0, ks) in &blocks {
                if k0 >= j0 {
                    break;
                }
                c -= pt.view((i0, k0), (is, ks)) * t.view((k0, j0), (ks, js));
            }
            let tii_t = t.view((i0, i0), (is, is)).transpose();
            let tjj = t.view((j0, j0), (js, js)).clone_owned();
            let y = small_sylvester(&tii_t, &tjj, &c).ok_or(Error::SingularLyapunov {
                lambda_i: block_re(t, i0, is),
                lambda_j: block_re(t, j0, js),
            })?;
            pt.view_mut((i0, j0), (is, js)).copy_from(&y);
        }
    }
    Ok(u * pt * u.transpose())
}

fn block_re(t: &DMatrix<f64>, i: usize, size: usize) -> f64 {
    if size == 1 {
        t[(i, i)]
    } else {
        0.5 * (t[(i, i)] + t[(i + 1, i + 1)])
    }
}
