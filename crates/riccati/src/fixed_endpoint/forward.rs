//! The forward pass (module docs, step 3): the co-state, the state under
//! the control (5.10) and the cost, by RK4 on the stored sweep, and the
//! solution with its end-point error and sweep defect.

use super::backward::{Sweep, coeff_len, pack};
use super::{FixedEndpointProblem, FixedEndpointSolution};
use crate::Error;
use crate::coeffs::{Coeffs, Consts, dim, grid_time};
use crate::dense::{all_finite, axpy_into, dot, mul_tr_vec, mul_vec, norm2, quad, rk4_combine};
use crate::system::LtvSystem;

/// Scratch for the forward right-hand side.
struct FwdWork {
    v: Vec<f64>,
    u: Vec<f64>,
    z: Vec<f64>,
    tmp: Vec<f64>,
}

/// `U = −R⁻¹(SᵀX + Bᵀλ)` (5.10) into `w.u`.
#[inline(always)]
fn control<const N: usize>(c: &Consts, b: &[f64], x: &[f64], lam: &[f64], w: &mut FwdWork) {
    let (n, m) = (dim::<N>(c.n), c.m);
    mul_tr_vec(n, m, b, lam, &mut w.v);
    if c.has_s {
        mul_tr_vec(n, m, &c.s, x, &mut w.u);
        for (v, &s) in w.v.iter_mut().zip(&w.u) {
            *v += s;
        }
    }
    mul_vec(m, m, &c.r_inv, &w.v, &mut w.u);
    for u in w.u.iter_mut() {
        *u = -*u;
    }
}

/// Right-hand side of the forward pass for `z = [X, λ, cost]` given the
/// sweep `y = [Ξ, Ψ]` and `co = [A, B, Ā]` at the same time.
#[inline(always)]
fn forward_rhs<const N: usize>(
    c: &Consts,
    co: &[f64],
    y: &[f64],
    z: &[f64],
    dz: &mut [f64],
    w: &mut FwdWork,
) {
    let (n, m) = (dim::<N>(c.n), c.m);
    let nn = n * n;
    let (a, rest) = co.split_at(nn);
    let (b, rest) = rest.split_at(n * m);
    let abar = if c.has_s { &rest[..nn] } else { a };
    let (xi, psi) = (&y[..nn], &y[nn..nn + n]);
    let x = &z[..n];
    let lam = &z[n..2 * n];
    control::<N>(c, b, x, lam, w);
    let (dx, rest) = dz.split_at_mut(n);
    // Ẋ = AX + BU
    mul_vec(n, n, a, x, dx);
    mul_vec(n, m, b, &w.u, &mut w.tmp);
    for (d, &t) in dx.iter_mut().zip(&w.tmp) {
        *d += t;
    }
    // λ̇ = −Q̄(Ξλ + Ψ) − Āᵀλ
    let dlam = &mut rest[..n];
    mul_tr_vec(n, n, abar, lam, dlam);
    if !c.q_bar_zero {
        mul_vec(n, n, xi, lam, &mut w.z);
        for (zz, &p) in w.z.iter_mut().zip(psi) {
            *zz += p;
        }
        if let Some(d) = &c.q_bar_diag {
            for i in 0..n {
                dlam[i] += d[i] * w.z[i];
            }
        } else {
            mul_vec(n, n, &c.q_bar, &w.z, &mut w.tmp);
            for (d, &t) in dlam.iter_mut().zip(&w.tmp) {
                *d += t;
            }
        }
    }
    for d in dlam.iter_mut() {
        *d = -*d;
    }
    // ½(XᵀQX + 2XᵀSU + UᵀRU)
    let mut e = quad(n, n, &c.q, x, x) + quad(m, m, &c.r, &w.u, &w.u);
    if c.has_s {
        e += 2.0 * quad(n, m, &c.s, x, &w.u);
    }
    dz[2 * n] = 0.5 * e;
}

/// The forward pass on the stored sweep, and the solution.
#[allow(clippy::too_many_arguments)]
pub(super) fn forward_n<const N: usize, S: LtvSystem + ?Sized>(
    sys: &S,
    c: &Consts,
    p: &FixedEndpointProblem,
    sweep: &Sweep,
    substeps: usize,
    lambda0: Vec<f64>,
    rcond: f64,
    estimate: f64,
) -> Result<FixedEndpointSolution, Error> {
    let (n, m) = (dim::<N>(c.n), c.m);
    let nn = n * n;
    let d = nn + n;
    let per = coeff_len(c, n);
    let n_int = sweep.n_int;
    let (ys, dys) = (&sweep.ys, &sweep.dys);
    let t_at = |k: usize| grid_time(p.t0, p.tf, k, n_int);
    let dz = 2 * n + 1;
    let n_out = p.n_steps + 1;
    let mut sol = FixedEndpointSolution {
        n_states: n,
        n_inputs: m,
        t: (0..n_out)
            .map(|j| grid_time(p.t0, p.tf, j, p.n_steps))
            .collect(),
        x: vec![0.0; n_out * n],
        u: vec![0.0; n_out * m],
        lambda: vec![0.0; n_out * n],
        xi: vec![0.0; n_out * nn],
        psi: vec![0.0; n_out * n],
        lambda0: lambda0.clone(),
        xi0_rcond: rcond,
        cost: 0.0,
        cost_from_costate: 0.0,
        endpoint_error: 0.0,
        sweep_defect: 0.0,
        lambda0_error_estimate: estimate,
        substeps,
        richardson: None,
    };
    let mut z = vec![0.0; dz];
    z[..n].copy_from_slice(&p.x0);
    z[n..2 * n].copy_from_slice(&lambda0);
    let mut w = FwdWork {
        v: vec![0.0; m],
        u: vec![0.0; m],
        z: vec![0.0; n],
        tmp: vec![0.0; n],
    };
    let (mut j1, mut j2, mut j3, mut j4) =
        (vec![0.0; dz], vec![0.0; dz], vec![0.0; dz], vec![0.0; dz]);
    let mut ztmp = vec![0.0; dz];
    let mut ymid = vec![0.0; d];
    let mut defect = vec![0.0; n];
    // coefficients: from the cache, or evaluated again into these buffers
    let mut own = [vec![0.0; per], vec![0.0; per], vec![0.0; per]];
    let mut co = Coeffs::new(n, m);
    let mut fetch = |t: f64, slot: usize, own: &mut [Vec<f64>; 3]| -> Result<(), Error> {
        if sweep.cache.is_none() {
            co.eval_n::<N, S>(sys, t, c)?;
            pack(c, n, &co, &mut own[slot]);
        }
        Ok(())
    };
    let mut record = |j: usize, k: usize, z: &[f64], b: &[f64], w: &mut FwdWork| -> f64 {
        let y = &ys[k * d..(k + 1) * d];
        control::<N>(c, b, &z[..n], &z[n..2 * n], w);
        sol.x[j * n..(j + 1) * n].copy_from_slice(&z[..n]);
        sol.lambda[j * n..(j + 1) * n].copy_from_slice(&z[n..2 * n]);
        sol.u[j * m..(j + 1) * m].copy_from_slice(&w.u);
        sol.xi[j * nn..(j + 1) * nn].copy_from_slice(&y[..nn]);
        sol.psi[j * n..(j + 1) * n].copy_from_slice(&y[nn..]);
        mul_vec(n, n, &y[..nn], &z[n..2 * n], &mut defect);
        (0..n).fold(0.0f64, |mx, i| mx.max((z[i] - defect[i] - y[nn + i]).abs()))
    };
    // slots: 0 = t_k, 1 = midpoint, 2 = t_{k+1}
    fetch(p.t0, 0, &mut own)?;
    let mut sweep_defect = {
        let co0: &[f64] = match &sweep.cache {
            Some(cv) => &cv[..per],
            None => &own[0],
        };
        record(0, 0, &z, &co0[nn..nn + n * m], &mut w)
    };
    for k in 0..n_int {
        let (t_lo, t_hi) = (t_at(k), t_at(k + 1));
        let h = t_hi - t_lo;
        let y_lo = &ys[k * d..(k + 1) * d];
        let y_hi = &ys[(k + 1) * d..(k + 2) * d];
        let dy_lo = &dys[k * d..(k + 1) * d];
        let dy_hi = &dys[(k + 1) * d..(k + 2) * d];
        for i in 0..d {
            ymid[i] = 0.5 * (y_lo[i] + y_hi[i]) + 0.125 * h * (dy_lo[i] - dy_hi[i]);
        }
        fetch(t_lo + 0.5 * h, 1, &mut own)?;
        fetch(t_hi, 2, &mut own)?;
        let (c_lo, c_mid, c_hi): (&[f64], &[f64], &[f64]) = match &sweep.cache {
            Some(cv) => (
                &cv[2 * k * per..(2 * k + 1) * per],
                &cv[(2 * k + 1) * per..(2 * k + 2) * per],
                &cv[(2 * k + 2) * per..(2 * k + 3) * per],
            ),
            None => (&own[0], &own[1], &own[2]),
        };
        forward_rhs::<N>(c, c_lo, y_lo, &z, &mut j1, &mut w);
        axpy_into(&mut ztmp, &z, 0.5 * h, &j1);
        forward_rhs::<N>(c, c_mid, &ymid, &ztmp, &mut j2, &mut w);
        axpy_into(&mut ztmp, &z, 0.5 * h, &j2);
        forward_rhs::<N>(c, c_mid, &ymid, &ztmp, &mut j3, &mut w);
        axpy_into(&mut ztmp, &z, h, &j3);
        forward_rhs::<N>(c, c_hi, y_hi, &ztmp, &mut j4, &mut w);
        rk4_combine(&mut z, h, &j1, &j2, &j3, &j4);
        if !all_finite(&z) {
            return Err(Error::Diverged {
                what: "X, lambda",
                t: t_hi,
            });
        }
        if (k + 1) % substeps == 0 {
            let dfc = record((k + 1) / substeps, k + 1, &z, &c_hi[nn..nn + n * m], &mut w);
            sweep_defect = sweep_defect.max(dfc);
        }
        if sweep.cache.is_none() {
            own.swap(0, 2);
        }
    }
    let x_end = &z[..n];
    let lam_end = &z[n..2 * n];
    let err: Vec<f64> = x_end.iter().zip(&p.xf).map(|(a, b)| a - b).collect();
    sol.endpoint_error = norm2(&err);
    sol.cost = z[2 * n];
    sol.cost_from_costate = 0.5 * (dot(&lambda0, &p.x0) - dot(lam_end, x_end));
    sol.sweep_defect = sweep_defect;
    Ok(sol)
}
