//! State-transition matrices and reachability Gramians.
//!
//! * [`transition_matrix`]: `Φ(t₁, t₀)` of an LTV system,
//!   `∂Φ(t, t₀)/∂t = A(t)Φ(t, t₀)`, `Φ(t₀, t₀) = I`, by RK4 with `n_steps`
//!   uniform steps (t₁ < t₀ integrates backward). For LTI systems
//!   `Φ(t₁, t₀) = e^{A(t₁−t₀)}` ([`crate::expm()`]).
//! * [`reachability_gramian`]: `W(t₀, t_f) = ∫_{t₀}^{t_f} Φ(t_f, s)B(s)B(s)ᵀΦ(t_f, s)ᵀ ds`
//!   by RK4 on the Lyapunov differential equation `Ẇ = AW + WAᵀ + BBᵀ`,
//!   `W(t₀) = 0`. The pair is controllable on `[t₀, t_f]` iff W ≻ 0; the
//!   minimum-energy control from X₀ to X_f is
//!   `U(t) = B(t)ᵀΦ(t_f, t)ᵀW⁻¹(X_f − Φ(t_f, t₀)X₀)`.
//! * [`reachability_gramian_lti`]: the same for constant A, B in closed form
//!   by Van Loan's block exponential (1978): with
//!   `C = [[−A, BBᵀ], [0, Aᵀ]]T`, `e^C = [[·, G], [0, F]]` and `W = FᵀG`.
//!
//! The iDRE's `Ξ(t₀)` for `Q = 0` (S = 0) is
//! `Φ(t₀, t_f) W_R Φ(t₀, t_f)ᵀ`, with `W_R` this Gramian for `BR^{−½}`: it
//! is congruent to the reachability Gramian (ERRATA ch. 5 calls it "the"
//! Gramian; they coincide only when `Φ = I`).
//!
//! RK4 is fourth order: the tests measure 3e-15 against the exponential
//! (2000 steps per unit of t, ‖A‖ ≈ 1.5), 2e-13 against a time-varying
//! closed form, and the RK4 Gramian against Van Loan's to ≤ 1e-13.

use nalgebra::DMatrix;

use crate::Error;
use crate::dense::{all_finite, axpy_into, mul, rk4_combine};
use crate::expm::expm;
use crate::system::{LtvSystem, check_dims, check_finite, check_finite_scalar, eval_checked};
use crate::weights::{check_square, symmetric_part};

/// `Φ(t1, t0)` by RK4 with `n_steps` uniform steps.
pub fn transition_matrix<S: LtvSystem + ?Sized>(
    system: &S,
    t0: f64,
    t1: f64,
    n_steps: usize,
) -> Result<DMatrix<f64>, Error> {
    check_finite_scalar("t0", t0)?;
    check_finite_scalar("t1", t1)?;
    if n_steps == 0 {
        return Err(Error::Zero { field: "n_steps" });
    }
    let (n, m) = check_dims(system, false)?;
    let nn = n * n;
    let (mut a_lo, mut a_mid, mut a_hi) = (vec![0.0; nn], vec![0.0; nn], vec![0.0; nn]);
    let mut b = vec![0.0; n * m];
    let mut phi = vec![0.0; nn];
    for i in 0..n {
        phi[i * n + i] = 1.0;
    }
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; nn],
        vec![0.0; nn],
        vec![0.0; nn],
        vec![0.0; nn],
        vec![0.0; nn],
    );
    let t_at = |k: usize| {
        if k == n_steps {
            t1
        } else {
            t0 + (t1 - t0) * (k as f64 / n_steps as f64)
        }
    };
    eval_checked(system, t0, &mut a_lo, &mut b)?;
    for k in 0..n_steps {
        let (ta, tb) = (t_at(k), t_at(k + 1));
        let h = tb - ta;
        eval_checked(system, ta + 0.5 * h, &mut a_mid, &mut b)?;
        eval_checked(system, tb, &mut a_hi, &mut b)?;
        mul(n, n, n, &a_lo, &phi, &mut k1);
        axpy_into(&mut tmp, &phi, 0.5 * h, &k1);
        mul(n, n, n, &a_mid, &tmp, &mut k2);
        axpy_into(&mut tmp, &phi, 0.5 * h, &k2);
        mul(n, n, n, &a_mid, &tmp, &mut k3);
        axpy_into(&mut tmp, &phi, h, &k3);
        mul(n, n, n, &a_hi, &tmp, &mut k4);
        rk4_combine(&mut phi, h, &k1, &k2, &k3, &k4);
        if !all_finite(&phi) {
            return Err(Error::Diverged { what: "Phi", t: tb });
        }
        std::mem::swap(&mut a_lo, &mut a_hi);
    }
    Ok(DMatrix::from_row_slice(n, n, &phi))
}

/// The reachability Gramian `W(t0, tf)` of an LTV system by RK4 with
/// `n_steps` steps (tf > t0).
pub fn reachability_gramian<S: LtvSystem + ?Sized>(
    system: &S,
    t0: f64,
    tf: f64,
    n_steps: usize,
) -> Result<DMatrix<f64>, Error> {
    crate::system::check_horizon(t0, tf, n_steps)?;
    let (n, m) = check_dims(system, true)?;
    let nn = n * n;
    let mut a = [vec![0.0; nn], vec![0.0; nn], vec![0.0; nn]];
    let mut bbt = [vec![0.0; nn], vec![0.0; nn], vec![0.0; nn]];
    let mut b = vec![0.0; n * m];
    let mut w = vec![0.0; nn];
    let (mut k1, mut k2, mut k3, mut k4, mut tmp, mut aw) = (
        vec![0.0; nn],
        vec![0.0; nn],
        vec![0.0; nn],
        vec![0.0; nn],
        vec![0.0; nn],
        vec![0.0; nn],
    );
    let eval = |t: f64, a: &mut [f64], bbt: &mut [f64], b: &mut [f64]| -> Result<(), Error> {
        eval_checked(system, t, a, b)?;
        for i in 0..n {
            for j in i..n {
                let s: f64 = (0..m).map(|l| b[i * m + l] * b[j * m + l]).sum();
                bbt[i * n + j] = s;
                bbt[j * n + i] = s;
            }
        }
        Ok(())
    };
    // Ẇ = AW + WAᵀ + BBᵀ, assembled symmetric
    let rhs = |a: &[f64], bbt: &[f64], w: &[f64], dw: &mut [f64], aw: &mut [f64]| {
        mul(n, n, n, a, w, aw);
        for i in 0..n {
            for j in i..n {
                let v = aw[i * n + j] + aw[j * n + i] + bbt[i * n + j];
                dw[i * n + j] = v;
                dw[j * n + i] = v;
            }
        }
    };
    let t_at = |k: usize| {
        if k == n_steps {
            tf
        } else {
            t0 + (tf - t0) * (k as f64 / n_steps as f64)
        }
    };
    {
        let [a0, _, _] = &mut a;
        let [b0, _, _] = &mut bbt;
        eval(t0, a0, b0, &mut b)?;
    }
    for k in 0..n_steps {
        let (ta, tb) = (t_at(k), t_at(k + 1));
        let h = tb - ta;
        let [a_lo, a_mid, a_hi] = &mut a;
        let [q_lo, q_mid, q_hi] = &mut bbt;
        eval(ta + 0.5 * h, a_mid, q_mid, &mut b)?;
        eval(tb, a_hi, q_hi, &mut b)?;
        rhs(a_lo, q_lo, &w, &mut k1, &mut aw);
        axpy_into(&mut tmp, &w, 0.5 * h, &k1);
        rhs(a_mid, q_mid, &tmp, &mut k2, &mut aw);
        axpy_into(&mut tmp, &w, 0.5 * h, &k2);
        rhs(a_mid, q_mid, &tmp, &mut k3, &mut aw);
        axpy_into(&mut tmp, &w, h, &k3);
        rhs(a_hi, q_hi, &tmp, &mut k4, &mut aw);
        rk4_combine(&mut w, h, &k1, &k2, &k3, &k4);
        if !all_finite(&w) {
            return Err(Error::Diverged { what: "W", t: tb });
        }
        std::mem::swap(a_lo, a_hi);
        std::mem::swap(q_lo, q_hi);
    }
    Ok(DMatrix::from_row_slice(n, n, &w))
}

/// The reachability Gramian `∫₀^T e^{As}BBᵀe^{Aᵀs} ds` of constant `a`
/// (n×n), `b` (n×m) over a horizon `t > 0`, by Van Loan's block
/// exponential.
///
/// ```
/// use shri_riccati::{reachability_gramian_lti, nalgebra::DMatrix};
/// // integrator ẋ = u: W = T
/// let w = reachability_gramian_lti(&DMatrix::zeros(1, 1), &DMatrix::identity(1, 1), 2.5)?;
/// assert!((w[(0, 0)] - 2.5).abs() < 1e-15);
/// # Ok::<(), shri_riccati::Error>(())
/// ```
pub fn reachability_gramian_lti(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    t: f64,
) -> Result<DMatrix<f64>, Error> {
    check_finite("A", a)?;
    check_finite("B", b)?;
    check_finite_scalar("t", t)?;
    check_square("A", a)?;
    let n = a.nrows();
    if b.nrows() != n {
        return Err(Error::Shape {
            field: "B",
            rows: b.nrows(),
            cols: b.ncols(),
            expected_rows: n,
            expected_cols: b.ncols(),
        });
    }
    if t <= 0.0 {
        return Err(Error::Horizon { t0: 0.0, tf: t });
    }
    let mut c = DMatrix::zeros(2 * n, 2 * n);
    c.view_mut((0, 0), (n, n)).copy_from(&(-a * t));
    c.view_mut((0, n), (n, n))
        .copy_from(&(b * b.transpose() * t));
    c.view_mut((n, n), (n, n)).copy_from(&(a.transpose() * t));
    let e = expm(&c)?;
    let g = e.view((0, n), (n, n));
    let f = e.view((n, n), (n, n));
    Ok(symmetric_part(&(f.transpose() * g)))
}
