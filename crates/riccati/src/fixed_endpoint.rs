//! Fixed end-point finite-horizon LQ by the inverse differential Riccati
//! equation (iDRE), thesis §5.3 as corrected in ERRATA ch. 5.
//!
//! Minimise (5.6) `E = ½∫_{t₀}^{t_f} (XᵀQX + 2XᵀSU + UᵀRU) dt` subject to
//! (5.7) `Ẋ = A(t)X + B(t)U` and both end points fixed (5.5),
//! `X(t₀) = X₀`, `X(t_f) = X_f`, with `[[Q, S], [Sᵀ, R]] ⪰ 0`, `R ≻ 0`.
//!
//! With `Ā = A − BR⁻¹Sᵀ`, `W = BR⁻¹Bᵀ` and `Q̄ = Q − SR⁻¹Sᵀ` the optimal
//! control (5.10) `U = −R⁻¹(SᵀX + Bᵀλ)` turns the problem into the
//! Hamiltonian system (5.11) `Ẋ = ĀX − Wλ`, `λ̇ = −Q̄X − Āᵀλ`, and the
//! inverse Riccati transformation (5.13) `X = Ξλ + Ψ` into
//!
//! * (5.17) `Ξ̇ = AΞ + ΞAᵀ + ΞQΞ − (ΞS + B)R⁻¹(SᵀΞ + Bᵀ)
//!   = ĀΞ + ΞĀᵀ + ΞQ̄Ξ − W`,
//! * (5.18) `Ψ̇ = (A − BR⁻¹Sᵀ + ΞQ − ΞSR⁻¹Sᵀ)Ψ = (Ā + ΞQ̄)Ψ`.
//!
//! # Method
//!
//! 1. **Backward pass** (ERRATA (5.20)): (5.17)–(5.18) from `Ξ(t_f) = 0`,
//!    `Ψ(t_f) = X_f` down to t₀ by classical RK4 on a uniform internal grid
//!    (`substeps` steps per output interval). `Ξ` stays exactly symmetric
//!    (the right-hand side is assembled symmetric) and positive
//!    semidefinite; going backward the `−ΞQ̄Ξ` term damps, so there is no
//!    finite escape. `Ξ`, `Ψ`, their derivatives and the system's
//!    coefficients are stored on the grid.
//! 2. `λ(t₀) = Ξ(t₀)⁻¹(X₀ − Ψ(t₀))` by Cholesky, refused with
//!    [`Error::Unreachable`] if `λ_min/λ_max` of `Ξ(t₀)` is below
//!    [`RCOND_MIN`]. `Ξ⁻¹` is used nowhere else: it is singular at t_f.
//! 3. **Forward pass** from `(X₀, λ(t₀))`, RK4 on the same grid (`Ξ`, `Ψ` at
//!    the midpoints by cubic Hermite interpolation of the stored values and
//!    derivatives, `O(h⁴)` like RK4):
//!    * the co-state by the costate equation of (5.11) with (5.13)
//!      substituted for X, `λ̇ = −Q̄(Ξλ + Ψ) − Āᵀλ`. This is the stable
//!      direction of the sweep: plain forward shooting on (5.11) amplifies
//!      errors like `e^{μ_max(G)(t_f−t₀)}`, this does not;
//!    * the state by the plant (5.7) driven by the control (5.10),
//!      `Ẋ = AX + BU`, `U = −R⁻¹(SᵀX + Bᵀλ)`: the reported `U` applied to
//!      the plant gives the reported `X`, which ends `endpoint_error` away
//!      from `X_f`;
//!    * the cost (5.6) as one more state of the same RK4 (the quadrature of
//!      matching order: Simpson's rule on the stage values).
//!
//! # Step and accuracy
//!
//! Fourth order in the internal step h. The first step is chosen from the
//! scale `ρ = max_t ‖G(t)‖_∞` of the Hamiltonian sampled on the output grid
//! (`h·ρ ≤ 0.02`, [`SolveOptions::with_step_scale`]). Every solve also
//! integrates the backward pass on a grid half as fine (no storage, a
//! quarter of the work) and reports the Richardson estimate of the relative
//! error of λ(t₀), `lambda0_error_estimate`; while it exceeds the tolerance
//! (default 1e-9, [`SolveOptions::with_tolerance`]) the substeps are doubled
//! (the previous grid then serves as the coarse one), until the estimate
//! stops improving (the rounding floor, reached when `Ξ(t₀)` is
//! ill-conditioned: the error of λ(t₀) is about that of `Ξ` over
//! `λ_min/λ_max`).
//!
//! Measured (tests): §5.5 on 2000 points (one substep, the default) gives
//! λ(t₀) to 6e-10 relative (against the halved step; the estimate says
//! 6.7e-10), the cost to 3.5e-10, `‖X(t_f) − X_f‖ = 5.8e-10`; on 24 random
//! LTI problems (n ≤ 8, general Q, R, S) the default agrees with shooting on
//! the matrix exponential of G to ≤ 2.5e-10 in λ(t₀), ≤ 7.3e-10 in the cost,
//! ≤ 3.3e-10 in the trajectories, with end points within 7.7e-10 (scaled);
//! with Q = 0 it gives the minimum-energy control of the Gramian to ≤ 1e-9.
//! Near-uncontrollable pairs lose digits in proportion to `1/rcond(Ξ(t₀))`.
//! `endpoint_error` and `sweep_defect = max ‖X − (Ξλ + Ψ)‖_∞` measure a run;
//! [`SolveOptions::with_richardson`] repeats the whole solve on the halved
//! step and estimates the error of the trajectories and the cost.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use crate::coeffs::{Coeffs, Consts, dim, grid_time, hamiltonian_scale};
use crate::dense::{
    all_finite, axpy_into, dot, mul, mul_tr_vec, mul_vec, norm_inf, norm2, quad, rk4_combine,
};
use crate::system::{LtvSystem, check_dims, check_finite_vec};
use crate::{Error, Weights};

/// `Ξ(t₀)` with `λ_min/λ_max` below this is refused as singular
/// ([`Error::Unreachable`]). The relative error of λ(t₀) is roughly the
/// relative integration error of `Ξ` divided by this ratio.
pub const RCOND_MIN: f64 = 1e-12;

/// The most numbers (f64) a solve may store (400 MB); a finer grid is
/// refused with [`Error::TooLarge`] (an automatic step is clamped instead).
pub const MAX_STORED: usize = 50_000_000;

/// The most internal RK4 steps an automatic step may take; a system whose
/// time scale needs more is refused with [`Error::Stiff`].
pub const MAX_STEPS: usize = 10_000_000;

/// A fixed end-point LQ problem (5.5)–(5.7) on `[t0, tf]`.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedEndpointProblem {
    /// Initial time t₀ (s).
    pub t0: f64,
    /// Final time t_f > t₀ (s).
    pub tf: f64,
    /// Output intervals: the solution is reported at the `n_steps + 1`
    /// uniform times `t₀ + k(t_f − t₀)/n_steps`, the last being t_f.
    pub n_steps: usize,
    /// `X(t₀) = X₀` (n).
    pub x0: Vec<f64>,
    /// `X(t_f) = X_f` (n).
    pub xf: Vec<f64>,
    /// `Q`, `R`, `S` of (5.6).
    pub weights: Weights,
}

/// How finely to integrate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveOptions {
    pub(crate) substeps: Option<usize>,
    pub(crate) step_scale: f64,
    pub(crate) tolerance: f64,
    pub(crate) richardson: bool,
    pub(crate) cache: bool,
}

impl Default for SolveOptions {
    /// Automatic step: `h·ρ ≤ 0.02`, refined until the estimated relative
    /// error of λ(t₀) is ≤ 1e-9; no full Richardson check.
    fn default() -> Self {
        Self {
            substeps: None,
            step_scale: 0.02,
            tolerance: 1e-9,
            richardson: false,
            cache: true,
        }
    }
}

impl SolveOptions {
    /// A fixed number of RK4 steps per output interval (≥ 1) instead of the
    /// automatic choice (no refinement; the error estimate is still
    /// reported).
    pub fn with_substeps(mut self, substeps: usize) -> Self {
        self.substeps = Some(substeps);
        self
    }

    /// The first automatic step: the fewest substeps with
    /// `h·ρ ≤ step_scale`, `ρ = max_t ‖G(t)‖_∞` (default 0.02).
    pub fn with_step_scale(mut self, step_scale: f64) -> Self {
        self.step_scale = step_scale;
        self
    }

    /// The automatic step is refined (substeps doubled) while the Richardson
    /// estimate of the relative error of λ(t₀) exceeds `tolerance` (default
    /// 1e-9; `f64::INFINITY` never refines).
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Also solve with twice the substeps and report Richardson estimates
    /// of the error of the trajectories (the finer solution is returned;
    /// costs about 3×).
    pub fn with_richardson(mut self, richardson: bool) -> Self {
        self.richardson = richardson;
        self
    }

    /// Whether the forward pass reuses `A(t)`, `B(t)` evaluated by the
    /// backward pass (default `true`: half the calls to the system, for
    /// `(2N + 1)(2n² + nm)` more stored numbers, N the internal steps; it is
    /// dropped anyway beyond a quarter of [`MAX_STORED`]).
    pub fn with_coefficient_cache(mut self, cache: bool) -> Self {
        self.cache = cache;
        self
    }
}

/// Richardson estimates of the relative error of a returned solution:
/// `‖y_{h/2} − y_h‖ / (15‖y_{h/2}‖)` for RK4's fourth order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RichardsonEstimate {
    /// Of λ(t₀) (2-norm).
    pub lambda0: f64,
    /// Of the cost.
    pub cost: f64,
    /// Of the state trajectory (max over the grid, ∞-norm, relative to
    /// `max ‖X‖_∞`).
    pub x: f64,
    /// Of the control (as `x`).
    pub u: f64,
}

/// The optimal trajectory of a [`FixedEndpointProblem`] on its output grid.
///
/// Time-major arrays: `x[k*n..(k+1)*n]` is `X(t_k)`; use [`Self::x`],
/// [`Self::u`], [`Self::lambda`], [`Self::xi`], [`Self::psi`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct FixedEndpointSolution {
    /// The number of states n.
    pub n_states: usize,
    /// The number of inputs m.
    pub n_inputs: usize,
    /// The `n_steps + 1` output times (s), `t[0] = t₀`, `t[n_steps] = t_f`.
    pub t: Vec<f64>,
    /// The optimal state `X*` (n per time).
    pub x: Vec<f64>,
    /// The optimal control (5.10) `U* = −R⁻¹(SᵀX* + Bᵀλ*)` (m per time).
    pub u: Vec<f64>,
    /// The co-state `λ*` (n per time).
    pub lambda: Vec<f64>,
    /// `Ξ(t)` of (5.17) (n·n per time, row-major; zero at t_f).
    pub xi: Vec<f64>,
    /// `Ψ(t)` of (5.18) (n per time; `X_f` at t_f).
    pub psi: Vec<f64>,
    /// `λ(t₀) = Ξ(t₀)⁻¹(X₀ − Ψ(t₀))`.
    pub lambda0: Vec<f64>,
    /// `λ_min/λ_max` of `Ξ(t₀)`.
    pub xi0_rcond: f64,
    /// The cost (5.6), integrated along the trajectory.
    pub cost: f64,
    /// The cost from the co-state, `½(λ(t₀)ᵀX(t₀) − λ(t_f)ᵀX(t_f))`, which
    /// equals (5.6) at the optimum (`d(λᵀX)/dt` is minus the integrand): a
    /// check on `cost`.
    pub cost_from_costate: f64,
    /// `‖X(t_f) − X_f‖₂` of the integrated state.
    pub endpoint_error: f64,
    /// `max_k ‖X(t_k) − (Ξ(t_k)λ(t_k) + Ψ(t_k))‖_∞`, the defect of (5.13).
    pub sweep_defect: f64,
    /// Richardson estimate of the relative discretisation error of λ(t₀)
    /// (from the backward pass on this grid and one twice as coarse).
    pub lambda0_error_estimate: f64,
    /// RK4 steps per output interval used.
    pub substeps: usize,
    /// Full error estimates, if asked for ([`SolveOptions::with_richardson`]).
    pub richardson: Option<RichardsonEstimate>,
}

impl FixedEndpointSolution {
    /// The number of output points, `n_steps + 1`.
    pub fn n_points(&self) -> usize {
        self.t.len()
    }

    /// `X(t_k)`.
    pub fn x(&self, k: usize) -> &[f64] {
        &self.x[k * self.n_states..(k + 1) * self.n_states]
    }

    /// `U(t_k)`.
    pub fn u(&self, k: usize) -> &[f64] {
        &self.u[k * self.n_inputs..(k + 1) * self.n_inputs]
    }

    /// `λ(t_k)`.
    pub fn lambda(&self, k: usize) -> &[f64] {
        &self.lambda[k * self.n_states..(k + 1) * self.n_states]
    }

    /// `Ξ(t_k)` (row-major n×n).
    pub fn xi(&self, k: usize) -> &[f64] {
        let nn = self.n_states * self.n_states;
        &self.xi[k * nn..(k + 1) * nn]
    }

    /// `Ψ(t_k)`.
    pub fn psi(&self, k: usize) -> &[f64] {
        &self.psi[k * self.n_states..(k + 1) * self.n_states]
    }

    /// `max_k ‖U(t_k)‖₂` over the grid.
    pub fn max_control_norm(&self) -> f64 {
        (0..self.n_points())
            .map(|k| norm2(self.u(k)))
            .fold(0.0, f64::max)
    }

    /// `max_k ‖U(t_k)‖_∞` (the largest |component|) over the grid.
    pub fn max_control_abs(&self) -> f64 {
        norm_inf(&self.u)
    }
}

impl FixedEndpointProblem {
    /// Solves with the default options.
    pub fn solve<S: LtvSystem + ?Sized>(&self, system: &S) -> Result<FixedEndpointSolution, Error> {
        solve_fixed_endpoint(system, self, &SolveOptions::default())
    }
}

/// Solves the fixed end-point problem (5.5)–(5.7) for `system` by the iDRE
/// (see the [module docs](self) for the method and its accuracy).
pub fn solve_fixed_endpoint<S: LtvSystem + ?Sized>(
    system: &S,
    problem: &FixedEndpointProblem,
    options: &SolveOptions,
) -> Result<FixedEndpointSolution, Error> {
    crate::system::check_horizon(problem.t0, problem.tf, problem.n_steps)?;
    let (n, m) = check_dims(system, true)?;
    problem.weights.check_dims(n, m)?;
    for (field, v) in [("x0", &problem.x0), ("xf", &problem.xf)] {
        if v.len() != n {
            return Err(Error::Length {
                field,
                expected: n,
                actual: v.len(),
            });
        }
        check_finite_vec(field, v)?;
    }
    if options.substeps == Some(0) {
        return Err(Error::Zero { field: "substeps" });
    }
    if !(options.step_scale.is_finite() && options.step_scale > 0.0) {
        return Err(Error::Invalid {
            field: "step_scale",
            value: options.step_scale,
            requirement: "finite and > 0",
        });
    }
    if options.tolerance.is_nan() || options.tolerance <= 0.0 {
        return Err(Error::Invalid {
            field: "tolerance",
            value: options.tolerance,
            requirement: "> 0 (infinity: no refinement)",
        });
    }
    let c = Consts::new(&problem.weights);
    let layout = Layout::new(n, m, problem.n_steps);
    let factor = if options.richardson { 2 } else { 1 };
    let (substeps, max_substeps) = match options.substeps {
        Some(s) => (s, s),
        None => {
            let rho = hamiltonian_scale(system, &c, problem.t0, problem.tf, problem.n_steps)?;
            let (s, max) = auto_substeps(
                rho,
                problem.tf - problem.t0,
                problem.n_steps,
                options.step_scale,
                |s| layout.stored(s.saturating_mul(factor)) <= MAX_STORED,
            )?;
            (s, max)
        }
    };
    if layout.stored(substeps.saturating_mul(factor)) > MAX_STORED {
        return Err(Error::TooLarge {
            field: if options.substeps.is_some() {
                "n_steps × substeps"
            } else {
                "n_steps"
            },
            value: problem
                .n_steps
                .saturating_mul(substeps.saturating_mul(factor)),
            max: MAX_STORED,
        });
    }
    let sol = solve_refined(
        system,
        &c,
        problem,
        &layout,
        substeps,
        max_substeps,
        options.tolerance,
    )?;
    if !options.richardson {
        return Ok(sol);
    }
    let s2 = sol.substeps.saturating_mul(2);
    let fine = solve_refined(system, &c, problem, &layout, s2, s2, f64::INFINITY)?;
    let coarse = sol;
    let rel = |fine: &[f64], coarse: &[f64]| {
        let d: Vec<f64> = fine.iter().zip(coarse).map(|(a, b)| a - b).collect();
        norm2(&d) / (15.0 * norm2(fine).max(f64::MIN_POSITIVE))
    };
    let rel_inf = |fine: &[f64], coarse: &[f64]| {
        let d = fine
            .iter()
            .zip(coarse)
            .fold(0.0f64, |mx, (a, b)| mx.max((a - b).abs()));
        d / (15.0 * norm_inf(fine).max(f64::MIN_POSITIVE))
    };
    let est = RichardsonEstimate {
        lambda0: rel(&fine.lambda0, &coarse.lambda0),
        cost: (fine.cost - coarse.cost).abs() / (15.0 * fine.cost.abs().max(f64::MIN_POSITIVE)),
        x: rel_inf(&fine.x, &coarse.x),
        u: rel_inf(&fine.u, &coarse.u),
    };
    Ok(FixedEndpointSolution {
        richardson: Some(est),
        ..fine
    })
}

/// The automatic substeps: the fewest with `h·ρ ≤ step_scale`, clamped to
/// what `fits` in storage, and the most the refinement may double to (6
/// doublings, within storage and [`MAX_STEPS`]).
pub(crate) fn auto_substeps(
    rho: f64,
    horizon: f64,
    n_steps: usize,
    step_scale: f64,
    fits: impl Fn(usize) -> bool,
) -> Result<(usize, usize), Error> {
    let need = (horizon * rho / step_scale).ceil();
    if !need.is_finite() || need > MAX_STEPS as f64 {
        return Err(Error::Stiff {
            time_scale: 1.0 / rho,
            horizon,
            steps: need,
            max: MAX_STEPS,
        });
    }
    let mut s = ((need as usize).div_ceil(n_steps)).max(1);
    while s > 1 && !fits(s) {
        s /= 2;
    }
    let mut max = s;
    for _ in 0..6 {
        let next = max * 2;
        if !fits(next) || n_steps.saturating_mul(next) > MAX_STEPS {
            break;
        }
        max = next;
    }
    Ok((s, max))
}

/// What a solve stores, per internal grid point and per output point.
struct Layout {
    n_steps: usize,
    per_internal: usize,
    per_output: usize,
    /// Coefficients `[A, B, Ā]` per half step (cached for the forward pass).
    per_coeff: usize,
    cache_enabled: bool,
}

impl Layout {
    fn new(n: usize, m: usize, n_steps: usize) -> Self {
        Self {
            n_steps,
            per_internal: 2 * (n * n + n),
            per_output: n * n + 4 * n + m,
            per_coeff: 2 * n * n + n * m, // at most (Ā is dropped when S = 0)
            cache_enabled: true,
        }
    }

    /// Whether the coefficients are cached (at most a quarter of the limit).
    fn cache(&self, substeps: usize) -> bool {
        let half_steps = self
            .n_steps
            .saturating_mul(substeps)
            .saturating_mul(2)
            .saturating_add(1);
        self.cache_enabled && half_steps.saturating_mul(self.per_coeff) <= MAX_STORED / 4
    }

    /// Numbers stored by a solve with `substeps`.
    fn stored(&self, substeps: usize) -> usize {
        let n_int = self.n_steps.saturating_mul(substeps);
        let sweep = n_int.saturating_add(1).saturating_mul(self.per_internal);
        let out = (self.n_steps + 1).saturating_mul(self.per_output);
        // the coefficient cache is dropped rather than refused
        sweep.saturating_add(out)
    }
}

/// Solves with `substeps`, doubling them (up to `max_substeps`) while the
/// estimated relative error of λ(t₀) exceeds `tolerance`.
fn solve_refined<S: LtvSystem + ?Sized>(
    sys: &S,
    c: &Consts,
    p: &FixedEndpointProblem,
    layout: &Layout,
    substeps: usize,
    max_substeps: usize,
    tolerance: f64,
) -> Result<FixedEndpointSolution, Error> {
    match c.n {
        1 => refined_n::<1, S>(sys, c, p, layout, substeps, max_substeps, tolerance),
        2 => refined_n::<2, S>(sys, c, p, layout, substeps, max_substeps, tolerance),
        3 => refined_n::<3, S>(sys, c, p, layout, substeps, max_substeps, tolerance),
        4 => refined_n::<4, S>(sys, c, p, layout, substeps, max_substeps, tolerance),
        5 => refined_n::<5, S>(sys, c, p, layout, substeps, max_substeps, tolerance),
        6 => refined_n::<6, S>(sys, c, p, layout, substeps, max_substeps, tolerance),
        7 => refined_n::<7, S>(sys, c, p, layout, substeps, max_substeps, tolerance),
        8 => refined_n::<8, S>(sys, c, p, layout, substeps, max_substeps, tolerance),
        _ => refined_n::<0, S>(sys, c, p, layout, substeps, max_substeps, tolerance),
    }
}

/// The inner loops are compiled for fixed n ≤ 8 (`N`, unrolled) and for a
/// runtime n (`N = 0`).
fn refined_n<const N: usize, S: LtvSystem + ?Sized>(
    sys: &S,
    c: &Consts,
    p: &FixedEndpointProblem,
    layout: &Layout,
    mut substeps: usize,
    max_substeps: usize,
    tolerance: f64,
) -> Result<FixedEndpointSolution, Error> {
    let mut previous: Option<(Vec<f64>, usize, f64)> = None; // (λ₀, n_int, estimate)
    let mut previous_endpoint: Option<f64> = None;
    let scale = norm2(&p.x0).max(norm2(&p.xf)).max(1.0);
    loop {
        let n_int = p.n_steps * substeps;
        let can_refine = 2 * substeps <= max_substeps;
        let sweep = backward_n::<N, S>(sys, c, p, n_int, true, layout.cache(substeps))?;
        let (lambda0, rcond) = lambda0_from(c.n, &sweep.y0, &p.x0)?;
        // the coarse λ₀: the previous (half as fine) grid, or a fresh pass
        let (coarse, n_coarse, previous_estimate) = match previous.take() {
            Some((l, ni, e)) if 2 * ni == n_int => (Ok(l), ni, Some(e)),
            _ => {
                let nc = if n_int >= 2 { n_int.div_ceil(2) } else { 2 };
                let y0 = backward_n::<N, S>(sys, c, p, nc, false, false).map(|s| s.y0);
                (
                    y0.and_then(|y0| lambda0_from(c.n, &y0, &p.x0).map(|l| l.0)),
                    nc,
                    None,
                )
            }
        };
        let estimate = match coarse {
            Ok(lc) => {
                let ratio = n_int as f64 / n_coarse as f64; // H/h
                let d: Vec<f64> = lambda0.iter().zip(&lc).map(|(a, b)| a - b).collect();
                norm2(&d) / ((ratio.powi(4) - 1.0).abs() * norm2(&lambda0).max(f64::MIN_POSITIVE))
            }
            Err(_) => f64::INFINITY,
        };
        // 1. λ(t₀) not yet converged: refine before the forward pass
        let stagnated = previous_estimate.is_some_and(|e| estimate > 0.25 * e);
        if estimate > tolerance && !stagnated && can_refine {
            previous = Some((lambda0, n_int, estimate));
            substeps *= 2;
            continue;
        }
        // 2. the end point is the direct measure: refine while it is above
        //    the tolerance (scaled) and still improving
        let sol = forward_n::<N, S>(
            sys,
            c,
            p,
            &sweep,
            substeps,
            lambda0.clone(),
            rcond,
            estimate,
        )?;
        let endpoint = sol.endpoint_error / scale;
        let end_stagnated = previous_endpoint.is_some_and(|e| endpoint > 0.25 * e);
        if endpoint <= tolerance || end_stagnated || !can_refine {
            return Ok(sol);
        }
        previous = Some((lambda0, n_int, estimate));
        previous_endpoint = Some(endpoint);
        substeps *= 2;
    }
}

/// The stored backward pass.
struct Sweep {
    n_int: usize,
    /// `[Ξ, Ψ]` at `t_k` (if stored).
    ys: Vec<f64>,
    /// Their derivatives (if stored).
    dys: Vec<f64>,
    /// `[A, B, Ā]` at `t_k` (index 2k) and `t_k + h/2` (2k + 1), if cached.
    cache: Option<Vec<f64>>,
    /// `[Ξ(t₀), Ψ(t₀)]`.
    y0: Vec<f64>,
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
fn backward_n<const N: usize, S: LtvSystem + ?Sized>(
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
fn coeff_len(c: &Consts, n: usize) -> usize {
    n * n + n * c.m + if c.has_s { n * n } else { 0 }
}

#[inline(always)]
fn pack(c: &Consts, n: usize, co: &Coeffs, dst: &mut [f64]) {
    let (nn, nm) = (n * n, n * c.m);
    dst[..nn].copy_from_slice(&co.a[..nn]);
    dst[nn..nn + nm].copy_from_slice(&co.b[..nm]);
    if c.has_s {
        dst[nn + nm..nn + nm + nn].copy_from_slice(&co.abar[..nn]);
    }
}

/// `λ(t₀) = Ξ(t₀)⁻¹(X₀ − Ψ(t₀))` and `λ_min/λ_max` of `Ξ(t₀)`.
fn lambda0_from(n: usize, y0: &[f64], x0: &[f64]) -> Result<(Vec<f64>, f64), Error> {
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
fn forward_n<const N: usize, S: LtvSystem + ?Sized>(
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
