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
//!
//! [`Error::Unreachable`]: crate::Error::Unreachable

mod backward;
mod forward;
mod problem;
mod solve;

pub use problem::{FixedEndpointProblem, FixedEndpointSolution, RichardsonEstimate, SolveOptions};
pub(crate) use solve::auto_substeps;
pub use solve::solve_fixed_endpoint;

/// `Ξ(t₀)` with `λ_min/λ_max` below this is refused as singular
/// ([`Error::Unreachable`]). The relative error of λ(t₀) is roughly the
/// relative integration error of `Ξ` divided by this ratio.
///
/// [`Error::Unreachable`]: crate::Error::Unreachable
pub const RCOND_MIN: f64 = 1e-12;

/// The most numbers (f64) a solve may store (400 MB); a finer grid is
/// refused with [`Error::TooLarge`] (an automatic step is clamped instead).
///
/// [`Error::TooLarge`]: crate::Error::TooLarge
pub const MAX_STORED: usize = 50_000_000;

/// The most internal RK4 steps an automatic step may take; a system whose
/// time scale needs more is refused with [`Error::Stiff`].
///
/// [`Error::Stiff`]: crate::Error::Stiff
pub const MAX_STEPS: usize = 10_000_000;
