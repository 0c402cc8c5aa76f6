//! The continuous algebraic Riccati equation (CARE).
//!
//! `AᵀX + XA − (XB + S)R⁻¹(BᵀX + Sᵀ) + Q = 0`, i.e. with `Ā = A − BR⁻¹Sᵀ`,
//! `W = BR⁻¹Bᵀ`, `Q̄ = Q − SR⁻¹Sᵀ`: `ĀᵀX + XĀ − XWX + Q̄ = 0`; the
//! stabilising solution makes `A − BK`, `K = R⁻¹(BᵀX + Sᵀ)`, Hurwitz. It is
//! the infinite-horizon limit of the differential Riccati equation
//! ([`crate::dre`]) and the steady state of the LQ regulator.
//!
//! # Method
//!
//! Laub's Schur method: the Hamiltonian `H = [[Ā, −W], [−Q̄, −Āᵀ]]` (the G
//! of (5.11) for constant matrices) is brought to real Schur form and
//! reordered so that its n stable eigenvalues come first
//! ([`crate::RealSchur::reorder`]); the leading n columns `[U₁₁; U₂₁]` span
//! the stable invariant subspace and `X = U₂₁U₁₁⁻¹` (symmetrised). Then
//! Newton–Kleinman defect correction polishes it: solve
//! `(Ā − WX)ᵀΔ + Δ(Ā − WX) = −Res(X)` ([`crate::lyapunov()`]), `X ← X + Δ`,
//! while the residual decreases (at most 4 steps). Measured (tests): the
//! double integrator against its closed form to ≤ 3e-16; 24 random n ≤ 8
//! systems with relative residual `‖Res‖_F / (‖Q̄‖ + 2‖Ā‖‖X‖ + ‖W‖‖X‖²)`
//! ≤ 5e-16 (the Schur solution is usually already there; refinement steps
//! are counted in [`CareSolution::refinement_steps`]).
//!
//! Refused with [`Error::NoStabilizingSolution`] when H has eigenvalues on
//! (or within rounding of) the imaginary axis, or `U₁₁` is singular (the
//! pair is not stabilisable / not detectable).

use nalgebra::DMatrix;

use crate::lyapunov::lyapunov;
use crate::schur::RealSchur;
use crate::system::check_finite;
use crate::weights::{check_square, symmetric_part};
use crate::{Error, Weights};

/// The stabilising solution of the CARE.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct CareSolution {
    /// X (n×n, symmetric, ⪰ 0 when Q̄ ⪰ 0).
    pub x: DMatrix<f64>,
    /// The optimal gain `K = R⁻¹(BᵀX + Sᵀ)` (m×n): the control is `U = −K·state`.
    pub k: DMatrix<f64>,
    /// `‖Res(X)‖_F / (‖Q̄‖_F + 2‖Ā‖_F‖X‖_F + ‖W‖_F‖X‖_F²)`.
    pub residual: f64,
    /// The largest real part of the eigenvalues of `A − BK` (< 0).
    pub closed_loop_abscissa: f64,
    /// Newton–Kleinman refinement steps that were accepted.
    pub refinement_steps: usize,
}

/// Solves the CARE for constant `a` (n×n), `b` (n×m) and `weights`
/// (fields `"A"`, `"B"`, `"Q"`, `"R"` in errors).
///
/// ```
/// use shri_riccati::{care, nalgebra::DMatrix, Weights};
/// // double integrator, Q = I, R = 1: X = [[√3, 1], [1, √3]]
/// let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
/// let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
/// let w = Weights::new(DMatrix::identity(2, 2), DMatrix::identity(1, 1), None)?;
/// let sol = care(&a, &b, &w)?;
/// let s3 = 3f64.sqrt();
/// assert!((sol.x[(0, 0)] - s3).abs() < 1e-13 && (sol.x[(0, 1)] - 1.0).abs() < 1e-13);
/// # Ok::<(), shri_riccati::Error>(())
/// ```
pub fn care(a: &DMatrix<f64>, b: &DMatrix<f64>, weights: &Weights) -> Result<CareSolution, Error> {
    check_finite("A", a)?;
    check_finite("B", b)?;
    check_square("A", a)?;
    let n = a.nrows();
    if b.nrows() != n || b.ncols() == 0 {
        return Err(if b.ncols() == 0 {
            Error::Empty { field: "B" }
        } else {
            Error::Shape {
                field: "B",
                rows: b.nrows(),
                cols: b.ncols(),
                expected_rows: n,
                expected_cols: b.ncols(),
            }
        });
    }
    weights.check_dims(n, b.ncols())?;
    let abar = a - b * weights.r_inv_st();
    let w = symmetric_part(&(b * weights.r_inv() * b.transpose()));
    let qbar = weights.q_bar();

    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&abar);
    h.view_mut((0, n), (n, n)).copy_from(&(-&w));
    h.view_mut((n, 0), (n, n)).copy_from(&(-qbar));
    h.view_mut((n, n), (n, n)).copy_from(&(-abar.transpose()));
    let mut schur = RealSchur::new(&h)?;
    let tol = 1e2 * f64::EPSILON * h.norm();
    if let Some(&(re, im)) = schur.eigenvalues().iter().find(|(re, _)| re.abs() <= tol) {
        return Err(Error::NoStabilizingSolution {
            reason: format!(
                "the Hamiltonian has the eigenvalue {re} + {im}i on the imaginary axis (to working precision)"
            ),
        });
    }
    let n_stable = schur.reorder(|re, _| re < 0.0)?;
    if n_stable != n {
        return Err(Error::NoStabilizingSolution {
            reason: format!("the Hamiltonian has {n_stable} stable eigenvalues, expected {n}"),
        });
    }
    let u11 = schur.u.view((0, 0), (n, n)).clone_owned();
    let u21 = schur.u.view((n, 0), (n, n)).clone_owned();
    let sv = u11.clone().singular_values();
    let (smin, smax) = crate::weights::min_max(sv.as_slice());
    if smin.is_nan() || smin <= 1e-12 * smax {
        return Err(Error::NoStabilizingSolution {
            reason: format!(
                "U11 is singular (σ_min/σ_max = {:e}): (A, B) is not stabilisable or (Q̄, A) not detectable",
                smin / smax
            ),
        });
    }
    // X = U₂₁U₁₁⁻¹  ⇔  U₁₁ᵀXᵀ = U₂₁ᵀ
    let xt = u11
        .transpose()
        .lu()
        .solve(&u21.transpose())
        .ok_or_else(|| Error::NoStabilizingSolution {
            reason: "U11 is singular".into(),
        })?;
    let mut x = symmetric_part(&xt.transpose());

    let scale = |x: &DMatrix<f64>| {
        let nx = x.norm();
        (qbar.norm() + 2.0 * abar.norm() * nx + w.norm() * nx * nx).max(f64::MIN_POSITIVE)
    };
    let res = |x: &DMatrix<f64>| abar.transpose() * x + x * &abar - x * &w * x + qbar;
    let mut r = res(&x);
    let mut rel = r.norm() / scale(&x);
    let mut steps = 0;
    for _ in 0..4 {
        if rel <= 4.0 * f64::EPSILON {
            break;
        }
        let ac = &abar - &w * &x;
        let Ok(delta) = lyapunov(&ac, &r) else {
            break;
        };
        let xn = symmetric_part(&(&x + delta));
        let rn = res(&xn);
        let reln = rn.norm() / scale(&xn);
        if reln.is_nan() || reln >= rel {
            break;
        }
        x = xn;
        r = rn;
        rel = reln;
        steps += 1;
    }
    let k = weights.r_inv() * (b.transpose() * &x + weights.s().transpose());
    let acl = a - b * &k;
    let abscissa = RealSchur::new(&acl)?
        .eigenvalues()
        .iter()
        .fold(f64::NEG_INFINITY, |m, &(re, _)| m.max(re));
    if !x.iter().all(|v| v.is_finite()) {
        return Err(Error::NoStabilizingSolution {
            reason: "non-finite solution".into(),
        });
    }
    Ok(CareSolution {
        x,
        k,
        residual: rel,
        closed_loop_abscissa: abscissa,
        refinement_steps: steps,
    })
}
