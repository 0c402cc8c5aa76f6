//! The finite-horizon differential Riccati equation (free end point, terminal
//! cost), integrated backward.
//!
//! Minimise `½X(t_f)ᵀFX(t_f) + ½∫ (XᵀQX + 2XᵀSU + UᵀRU) dt` subject to
//! (5.7): the Riccati transformation (5.12) `λ = PX` gives
//!
//! `−Ṗ = AᵀP + PA − (PB + S)R⁻¹(BᵀP + Sᵀ) + Q = ĀᵀP + PĀ − PWP + Q̄`,
//! `P(t_f) = F`,
//!
//! and the feedback `U = −K(t)X`, `K = R⁻¹(BᵀP + Sᵀ)`. Integrated from t_f
//! down to t₀ by RK4 on a uniform grid (the step chosen as for the iDRE,
//! [`crate::SolveOptions`]), P assembled exactly symmetric. Over a long
//! horizon an LTI `P(t₀)` converges to the stabilising CARE solution
//! ([`crate::care()`]); measured in the tests to ≤ 1e-13, and 8e-11 against
//! the closed form of a scalar DRE. (No automatic refinement here: use
//! [`SolveOptions::with_richardson`] to measure, `with_substeps` to refine.)

use nalgebra::DMatrix;

use crate::coeffs::{Coeffs, Consts, grid_time, hamiltonian_scale};
use crate::dense::{all_finite, axpy_into, mul, rk4_combine};
use crate::fixed_endpoint::auto_substeps;
use crate::system::{LtvSystem, check_dims, check_finite};
use crate::weights::{PSD_TOL, check_square, min_max, symmetrised};
use crate::{Error, SolveOptions, Weights};

/// A free end-point LQ problem on `[t0, tf]` with terminal weight `F`.
#[derive(Debug, Clone, PartialEq)]
pub struct DreProblem {
    /// Initial time t₀ (s).
    pub t0: f64,
    /// Final time t_f > t₀ (s).
    pub tf: f64,
    /// Output intervals (`n_steps + 1` uniform times, the last t_f).
    pub n_steps: usize,
    /// `Q`, `R`, `S`.
    pub weights: Weights,
    /// The terminal weight `F = P(t_f)` (n×n, symmetric, ⪰ 0).
    pub terminal: DMatrix<f64>,
}

/// `P(t)` and `K(t)` on the output grid.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DreSolution {
    /// The output times (s), `t[0] = t₀`, last `t_f`.
    pub t: Vec<f64>,
    /// `P(t_k)`.
    pub p: Vec<DMatrix<f64>>,
    /// `K(t_k) = R⁻¹(B(t_k)ᵀP(t_k) + Sᵀ)` (m×n).
    pub k: Vec<DMatrix<f64>>,
    /// RK4 steps per output interval used.
    pub substeps: usize,
    /// With [`SolveOptions::with_richardson`]: the Richardson estimate of
    /// the relative error of P, `max_k ‖P_{h/2} − P_h‖_F / (15 max_k ‖P‖_F)`.
    pub richardson: Option<f64>,
}

/// Integrates the DRE backward from `P(t_f) = F` (see the module docs).
pub fn solve_dre<S: LtvSystem + ?Sized>(
    system: &S,
    problem: &DreProblem,
    options: &SolveOptions,
) -> Result<DreSolution, Error> {
    crate::system::check_horizon(problem.t0, problem.tf, problem.n_steps)?;
    let (n, m) = check_dims(system, true)?;
    problem.weights.check_dims(n, m)?;
    check_finite("F", &problem.terminal)?;
    check_square("F", &problem.terminal)?;
    if problem.terminal.nrows() != n {
        return Err(Error::Shape {
            field: "F",
            rows: problem.terminal.nrows(),
            cols: problem.terminal.ncols(),
            expected_rows: n,
            expected_cols: n,
        });
    }
    let f = symmetrised("F", &problem.terminal)?;
    let eig = f.clone().symmetric_eigenvalues();
    let (lo, hi) = min_max(eig.as_slice());
    if lo < -PSD_TOL * hi.abs().max(f64::MIN_POSITIVE) {
        return Err(Error::NotPositiveSemidefinite {
            field: "F",
            min_eigenvalue: lo,
        });
    }
    if options.substeps == Some(0) {
        return Err(Error::Zero { field: "substeps" });
    }
    let c = Consts::new(&problem.weights);
    let per_out = 2 * n * n + n * m;
    let factor = if options.richardson { 2 } else { 1 };
    if (problem.n_steps + 1).saturating_mul(per_out) > crate::MAX_STORED {
        return Err(Error::TooLarge {
            field: "n_steps",
            value: problem.n_steps,
            max: crate::MAX_STORED,
        });
    }
    let substeps = match options.substeps {
        Some(s) => s,
        None => {
            if !(options.step_scale.is_finite() && options.step_scale > 0.0) {
                return Err(Error::Invalid {
                    field: "step_scale",
                    value: options.step_scale,
                    requirement: "finite and > 0",
                });
            }
            let rho = hamiltonian_scale(system, &c, problem.t0, problem.tf, problem.n_steps)?;
            // time, not storage, limits the DRE: P is kept at the outputs only
            let (s, _) = auto_substeps(
                rho,
                problem.tf - problem.t0,
                problem.n_steps,
                options.step_scale,
                |s| problem.n_steps.saturating_mul(s.saturating_mul(factor)) <= crate::MAX_STEPS,
            )?;
            s
        }
    };
    if problem
        .n_steps
        .checked_mul(substeps)
        .and_then(|v| v.checked_mul(2 * factor))
        .is_none()
    {
        return Err(Error::TooLarge {
            field: "n_steps × substeps",
            value: usize::MAX,
            max: crate::MAX_STEPS,
        });
    }
    let sol = dre_core(system, &c, problem, &f, substeps)?;
    if !options.richardson {
        return Ok(sol);
    }
    let fine = dre_core(system, &c, problem, &f, 2 * substeps)?;
    let (mut dmax, mut pmax) = (0.0f64, 0.0f64);
    for (pf, pc) in fine.p.iter().zip(&sol.p) {
        dmax = dmax.max((pf - pc).norm());
        pmax = pmax.max(pf.norm());
    }
    Ok(DreSolution {
        richardson: Some(dmax / (15.0 * pmax.max(f64::MIN_POSITIVE))),
        ..fine
    })
}

/// `dP/dt = −(ĀᵀP + PĀ − PWP + Q̄)`, assembled symmetric.
fn dre_rhs(c: &Consts, co: &Coeffs, p: &[f64], dp: &mut [f64], m1: &mut [f64], m2: &mut [f64]) {
    let n = c.n;
    mul(n, n, n, p, co.abar(c), m1); // PĀ
    mul(n, n, n, p, &co.w, m2); // PW
    for i in 0..n {
        for j in i..n {
            let mut pwp = 0.0;
            for l in 0..n {
                pwp += m2[i * n + l] * p[l * n + j];
            }
            let v = -(m1[i * n + j] + m1[j * n + i] - pwp + c.q_bar[i * n + j]);
            dp[i * n + j] = v;
            dp[j * n + i] = v;
        }
    }
}

fn dre_core<S: LtvSystem + ?Sized>(
    sys: &S,
    c: &Consts,
    pr: &DreProblem,
    f: &DMatrix<f64>,
    substeps: usize,
) -> Result<DreSolution, Error> {
    let (n, m) = (c.n, c.m);
    let nn = n * n;
    let n_int = pr.n_steps * substeps;
    let t_at = |k: usize| grid_time(pr.t0, pr.tf, k, n_int);
    let n_out = pr.n_steps + 1;
    let mut ps = vec![DMatrix::zeros(n, n); n_out];
    let mut ks = vec![DMatrix::zeros(m, n); n_out];
    let (mut co_hi, mut co_mid, mut co_lo) =
        (Coeffs::new(n, m), Coeffs::new(n, m), Coeffs::new(n, m));
    let (mut m1, mut m2) = (vec![0.0; nn], vec![0.0; nn]);
    let (mut k1, mut k2, mut k3, mut k4) =
        (vec![0.0; nn], vec![0.0; nn], vec![0.0; nn], vec![0.0; nn]);
    let mut tmp = vec![0.0; nn];
    let mut p = crate::system::row_major(f);
    let record =
        |j: usize, p: &[f64], co: &Coeffs, ps: &mut [DMatrix<f64>], ks: &mut [DMatrix<f64>]| {
            ps[j] = DMatrix::from_row_slice(n, n, p);
            // K = R⁻¹BᵀP + R⁻¹Sᵀ
            let mut kk = vec![0.0; m * n];
            mul(m, n, n, &co.rbt, p, &mut kk);
            for (kv, &s) in kk.iter_mut().zip(&c.r_inv_st) {
                *kv += s;
            }
            ks[j] = DMatrix::from_row_slice(m, n, &kk);
        };
    co_hi.eval(sys, pr.tf, c)?;
    record(pr.n_steps, &p, &co_hi, &mut ps, &mut ks);
    for k in (0..n_int).rev() {
        let (t_lo, t_hi) = (t_at(k), t_at(k + 1));
        let h = t_hi - t_lo;
        dre_rhs(c, &co_hi, &p, &mut k1, &mut m1, &mut m2);
        co_mid.eval(sys, t_lo + 0.5 * h, c)?;
        axpy_into(&mut tmp, &p, -0.5 * h, &k1);
        dre_rhs(c, &co_mid, &tmp, &mut k2, &mut m1, &mut m2);
        axpy_into(&mut tmp, &p, -0.5 * h, &k2);
        dre_rhs(c, &co_mid, &tmp, &mut k3, &mut m1, &mut m2);
        co_lo.eval(sys, t_lo, c)?;
        axpy_into(&mut tmp, &p, -h, &k3);
        dre_rhs(c, &co_lo, &tmp, &mut k4, &mut m1, &mut m2);
        rk4_combine(&mut p, -h, &k1, &k2, &k3, &k4);
        if !all_finite(&p) {
            return Err(Error::Diverged { what: "P", t: t_lo });
        }
        if k % substeps == 0 {
            record(k / substeps, &p, &co_lo, &mut ps, &mut ks);
        }
        std::mem::swap(&mut co_hi, &mut co_lo);
    }
    Ok(DreSolution {
        t: (0..n_out)
            .map(|j| grid_time(pr.t0, pr.tf, j, pr.n_steps))
            .collect(),
        p: ps,
        k: ks,
        substeps,
        richardson: None,
    })
}
