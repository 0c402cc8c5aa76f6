//! The problem (5.5)–(5.7), the options of a solve and its solution.

use super::solve_fixed_endpoint;
use crate::dense::{norm_inf, norm2};
use crate::system::LtvSystem;
use crate::{Error, Weights};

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
    ///
    /// [`MAX_STORED`]: super::MAX_STORED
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
