//! The backward pass (module docs, step 1): (5.17)–(5.18) from t_f down to
//! t₀ by RK4, stored on the grid, and λ(t₀) from `Ξ(t₀)` (step 2).

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::{FixedEndpointProblem, RCOND_MIN};
use crate::Error;
use crate::coeffs::{Coeffs, Consts, dim, grid_time};
use crate::dense::{all_finite, axpy_into, dot, mul, mul_vec, rk4_combine};
use crate::system::LtvSystem;

/// The stored backward pass.
pub(super) struct Sweep {
    pub(super) n_int: usize,
    /// `[Ξ, Ψ]` at `t_k` (if stored).
    pub(super) ys: Vec<f64>,
    /// Their derivatives (if stored).
    pub(super) dys: Vec<f64>,
    /// `[A, B, Ā]` at `t_k` (index 2k) and `t_k + h/2` (2k + 1), if cached.
    pub(super) cache: Option<Vec<f64>>,
    /// `[Ξ(t₀), Ψ(t₀)]`.
    pub(super) y0: Vec<f64>,
}

/// Right-hand side of (5.17)–(5.18) for `y = [Ξ (n·n), Ψ (n)]`.
#[inline(always)]
fn sweep_rhs<const N: usize>(
    c: &Consts,
    co: &Coeffs,
    y: &[f64],
    dy: &mut [f64],
    m1: &mut [f64],
    m2: &mut [f64],
) {
    let n = dim::<N>(c.n);
    let nn = n * n;
    let (xi, psi) = (&y[..nn], &y[nn..nn + n]);
    let (dxi, dpsi) = dy[..nn + n].split_at_mut(nn);
    let (m1, m2) = (&mut m1[..nn], &mut m2[..nn]);
    let (abar, w) = (&co.abar(c)[..nn], &co.w[..nn]);
    mul(n, n, n, abar, xi, m1); // ĀΞ
    let with_q = !c.q_bar_zero;
    if with_q {
        // ΞQ̄
        if let Some(d) = &c.q_bar_diag {
            let d = &d[..n];
            for i in 0..n {
                for j in 0..n {
                    m2[i * n + j] = xi[i * n + j] * d[j];
                }
            }
        } else {
            mul(n, n, n, xi, &c.q_bar[..nn], m2);
        }
    }
    for i in 0..n {
        for j in i..n {
            let mut v = m1[i * n + j] + m1[j * n + i] - w[i * n + j];
            if with_q {
                let mut s = 0.0;
                for l in 0..n {
                    s += m2[i * n + l] * xi[l * n + j];
                }
                v += s;
            }
            dxi[i * n + j] = v;
            dxi[j * n + i] = v;
        }
    }
    mul_vec(n, n, abar, psi, dpsi);
    if with_q {
        for i in 0..n {
            dpsi[i] += dot(&m2[i * n..(i + 1) * n], psi);
        }
    }
}

/// (5.17)–(5.18) from t_f down to t₀ on `n_int` uniform steps; stores the
/// grid if `store` (and the coefficients if `cache`).
pub(super) fn backward_n<const N: usize, S: LtvSystem + ?Sized>(
    sys: &S,
    c: &Consts,
    p: &FixedEndpointProblem,
    n_int: usize,
    store: bool,
    cache: bool,
) -> Result<Sweep, Error> {
    let (n, m) = (dim::<N>(c.n), c.m);
    let nn = n * n;
    let d = nn + n;
    let t_at = |k: usize| grid_time(p.t0, p.tf, k, n_int);
    let n_store = if store { n_int + 1 } else { 0 };
    let mut ys = vec![0.0; n_store * d];
    let mut dys = vec![0.0; n_store * d];
    let per = coeff_len(c, n);
    let mut cache = (store && cache).then(|| vec![0.0; (2 * n_int + 1) * per]);
    let put = |cache: &mut Option<Vec<f64>>, idx: usize, co: &Coeffs| {
        if let Some(cv) = cache {
            pack(c, n, co, &mut cv[idx * per..(idx + 1) * per]);
        }
    };
    let (mut co_hi, mut co_mid, mut co_lo) =
        (Coeffs::new(n, m), Coeffs::new(n, m), Coeffs::new(n, m));
    let (mut m1, mut m2) = (vec![0.0; nn], vec![0.0; nn]);
    let (mut k1, mut k2, mut k3, mut k4) = (vec![0.0; d], vec![0.0; d], vec![0.0; d], vec![0.0; d]);
    let mut ytmp = vec![0.0; d];
    let mut y = vec![0.0; d];
    y[nn..].copy_from_slice(&p.xf);
    if store {
        ys[n_int * d..].copy_from_slice(&y);
    }
    co_hi.eval_n::<N, S>(sys, p.tf, c)?;
    put(&mut cache, 2 * n_int, &co_hi);
    for k in (0..n_int).rev() {
        let (t_lo, t_hi) = (t_at(k), t_at(k + 1));
        let h = t_hi - t_lo;
        sweep_rhs::<N>(c, &co_hi, &y, &mut k1, &mut m1, &mut m2);
        if store {
            dys[(k + 1) * d..(k + 2) * d].copy_from_slice(&k1);
        }
        co_mid.eval_n::<N, S>(sys, t_lo + 0.5 * h, c)?;
        axpy_into(&mut ytmp, &y, -0.5 * h, &k1);
        sweep_rhs::<N>(c, &co_mid, &ytmp, &mut k2, &mut m1, &mut m2);
        axpy_into(&mut ytmp, &y, -0.5 * h, &k2);
        sweep_rhs::<N>(c, &co_mid, &ytmp, &mut k3, &mut m1, &mut m2);
        co_lo.eval_n::<N, S>(sys, t_lo, c)?;
        axpy_into(&mut ytmp, &y, -h, &k3);
        sweep_rhs::<N>(c, &co_lo, &ytmp, &mut k4, &mut m1, &mut m2);
        rk4_combine(&mut y, -h, &k1, &k2, &k3, &k4);
        if !all_finite(&y) {
            return Err(Error::Diverged {
                what: "Xi, Psi",
                t: t_lo,
            });
        }
        put(&mut cache, 2 * k + 1, &co_mid);
        put(&mut cache, 2 * k, &co_lo);
        if store {
            ys[k * d..(k + 1) * d].copy_from_slice(&y);
        }
        std::mem::swap(&mut co_hi, &mut co_lo);
    }
    if store {
        // co_hi now holds t₀
        sweep_rhs::<N>(c, &co_hi, &y, &mut k1, &mut m1, &mut m2);
        dys[..d].copy_from_slice(&k1);
    }
    Ok(Sweep {
        n_int,
        ys,
        dys,
        cache,
        y0: y,
    })
}

/// The packed coefficients `[A, B, Ā]` (`Ā` only when S ≠ 0) at one time.
#[inline(always)]
pub(super) fn coeff_len(c: &Consts, n: usize) -> usize {
    n * n + n * c.m + if c.has_s { n * n } else { 0 }
}

#[inline(always)]
pub(super) fn pack(c: &Consts, n: usize, co: &Coeffs, dst: &mut [f64]) {
    let (nn, nm) = (n * n, n * c.m);
    dst[..nn].copy_from_slice(&co.a[..nn]);
    dst[nn..nn + nm].copy_from_slice(&co.b[..nm]);
    if c.has_s {
        dst[nn + nm..nn + nm + nn].copy_from_slice(&co.abar[..nn]);
    }
}

/// `λ(t₀) = Ξ(t₀)⁻¹(X₀ − Ψ(t₀))` and `λ_min/λ_max` of `Ξ(t₀)`.
pub(super) fn lambda0_from(n: usize, y0: &[f64], x0: &[f64]) -> Result<(Vec<f64>, f64), Error> {
    let nn = n * n;
    let xi0 = DMatrix::from_row_slice(n, n, &y0[..nn]);
    let eig = SymmetricEigen::new(xi0.clone()).eigenvalues;
    let (e_min, e_max) = crate::weights::min_max(eig.as_slice());
    let rcond = if e_max > 0.0 { e_min / e_max } else { 0.0 };
    let unreachable = Error::Unreachable {
        rcond,
        threshold: RCOND_MIN,
    };
    if rcond.is_nan() || rcond < RCOND_MIN {
        return Err(unreachable);
    }
    let rhs = DVector::from_iterator(n, (0..n).map(|i| x0[i] - y0[nn + i]));
    let lambda0 = xi0.cholesky().ok_or(unreachable)?.solve(&rhs);
    Ok((lambda0.iter().copied().collect(), rcond))
}
