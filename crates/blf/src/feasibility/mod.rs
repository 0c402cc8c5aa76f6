//! The feasibility check of §3.4: choosing the design parameters of the
//! secant-BLF velocity-constrained controller (§3.3) by a constrained
//! optimisation, so that the conditions (3.27) of Theorem 3.1 hold.
//!
//! # The reading implemented
//!
//! As printed, §3.4 is underdefined: it never says what the set `Ω₀` of
//! Theorem 3.1 is, what `k_bi` is, or how `Z_i(𝔗)` depends on the design
//! variables. Following the project's ERRATA (chapter 3, row "§3.4"):
//!
//! * **`Ω₀`** is, for each joint `i`, the interval `[a_i, b_i]` of initial
//!   position errors `e_i(0) = q_i(0) − x_di(0)` the design must cover.
//! * **`Z_i`** (Theorem 3.1) is `max over e_i(0) ∈ [a_i, b_i] of |z_i(0)|`.
//!   With `z = x₂ − α` and the virtual control (3.11),
//!   `α_i = −c_1i tanh(e_i) + ẋ_di`,
//!   `z_i(0) = q̇_i(0) + c_1i tanh(e_i(0)) − ẋ_di(0)`. This is increasing in
//!   `e_i(0)` (`c_1i > 0`), so `Z_i = max(z_i(0)|_{e=b_i}, −z_i(0)|_{e=a_i})`
//!   exactly, and `k_ci > Z_i` is the pair of smooth inequalities
//!   [`ConstraintKind::ZBarrierUpper`] and [`ConstraintKind::ZBarrierLower`].
//!   `q̇_i(0)` and `ẋ_di(0)` are problem data ([`FeasibilityProblem::qd0`],
//!   [`FeasibilityProblem::xd_dot0`]); they are zero in §3.6.1, which gives
//!   `Z_i = c_1i tanh(max(|a_i|, |b_i|))`.
//! * **Variables** (3.30): `𝔗 = [a_i, b_i, c_1i, k_ci]`, `i = 1, …, n`. Any of
//!   them may be fixed to a given value ([`FixedDesign`]), for instance `k_c`
//!   of case study §3.6.3.
//! * **Objective** (§3.4, unnumbered, after (3.30)), minimised:
//!   `J(𝔗) = −(γ₁ Σ c_1i + γ₂ Σ k_ci + Σ (b_i − a_i))`, `γ₁, γ₂ > 0`:
//!   large gains, a large admissible `z`-bound and a large initial-error set.
//! * **Constraints**, per joint, each reported by name as `kind[joint]`
//!   (see [`ConstraintKind`]):
//!   1. `velocity_bound`, (3.27) first line: `k_vi − ᾱ_i − k_ci > 0` with
//!      `ᾱ_i = c_1i + x̄_d1i` (Theorem 3.1, bound of (3.11));
//!   2. `z_barrier_upper`, (3.27) second line at `e = b_i`: `k_ci − z_i(0)|_{e=b_i} > 0`;
//!   3. `z_barrier_lower`, (3.27) second line at `e = a_i`: `k_ci + z_i(0)|_{e=a_i} > 0`;
//!   4. `interval_lower`, §3.4: `a_i + k_bi > 0` (`−k_bi < a_i`);
//!   5. `interval_order`, §3.4: `b_i − a_i > 0` (`a_i < b_i`);
//!   6. `interval_upper`, §3.4: `k_bi − b_i > 0` (`b_i < k_bi`);
//!   7. `c1_positive`, §3.4: `c_1i > 0`;
//!   8. (ours, only when [`FeasibilityProblem::e0`] is given) `initial_error_lower`
//!      `e_i(0) − a_i ≥ 0` and `initial_error_upper` `b_i − e_i(0) ≥ 0`: the run's
//!      actual initial error lies in `Ω₀`, without which Theorem 3.1 says
//!      nothing about that run.
//!
//! `k_bi`, the bound on the initial-error interval, is data the thesis never
//! gives. For §3.6.1 we take `k_b = 1.2931`, the printed `|a*| = |b*|`
//! (as the ERRATA's independent implementation does); the optimum moves with
//! it (see below).
//!
//! **Strict inequalities.** The thesis's `>` are enforced as
//! `value ≥ strict_margin` ([`FeasibilityProblem::strict_margin`]). With
//! `strict_margin = 0` the solver returns the supremum of the open problem:
//! a point on the boundary of the open feasible set, any point strictly
//! inside a neighbourhood of which is a valid design. Use a positive margin
//! to get a point that satisfies every strict inequality with room to spare.
//!
//! # Solution method
//!
//! The problem is separable: the objective is a sum over joints and every
//! constraint involves one joint only, so each joint's 4-variable problem is
//! solved on its own and the results are summed (exact, not an
//! approximation). Per joint:
//!
//! 0. **Start grid.** For a fixed `Ω₀ = [a, b]` the constraints (3.27) and
//!    `c₁ > 0` are *linear* in `(c₁, k_c)`, and so is `J`: a two-variable LP,
//!    solved exactly by enumerating the intersections of its lines and box.
//!    This LP is solved for every `[a, b]` of a grid (65 points per free end,
//!    `b ≥ a + δ`, narrowest intervals included), giving feasible starts and,
//!    for infeasible cells, the exact least-violating `(c₁, k_c)`.
//! 1. **Phase I** (only if no grid cell is feasible; elastic, L1): minimise
//!    `Σ_j w_j s_j` subject to `value_j − shift_j + s_j ≥ 0`, `s_j ≥ 0`, with
//!    weight `w_j = 1` for the thesis's conditions (3.27) and `w_j = 10` for
//!    the domain constraints (interval, `c₁ > 0`, `e(0) ∈ Ω₀`), so that a
//!    violation is attributed to (3.27) where possible, from the four
//!    least-violating grid points, always with SLSQP (NLopt's COBYLA can loop
//!    forever on this degenerate problem; we hit it, see upstream nlopt#118
//!    and #370). If no run reaches a feasible point, the problem is
//!    declared infeasible and [`FeasibilityError::Infeasible`] names every
//!    constraint violated at the least-violating point found, with its
//!    margin. Never a silent wrong point.
//! 2. **Phase II**: the problem proper, from the eight best grid points at
//!    least four grid steps apart (distinct basins), each run restarted from
//!    its own result until `J` stops decreasing (by `1e-12` relative). The problem is not convex: for §3.6.1 the design
//!    `a = b = 0, c₁ = 2, k_c = 0` is a strict *local* optimum with `J = −6`
//!    per joint, and with `q̇(0) ≠ ẋ_d(0)` the optimum can be a degenerate
//!    `Ω₀` (`a = b`) at the error where `z(0) = 0`; the grid is what finds
//!    the right basin. The best feasible point wins; feasibility is judged by
//!    evaluating the constraints here, never by the solver's status (see
//!    below).
//!
//! [`FeasibilityProblem::solve_local`] skips the grid and runs phases I and
//! II from a given design.
//!
//! **Solver quirks handled.** Both crates translate NLopt, which counts a
//! point as feasible only if every constraint holds *exactly* (tolerance 0,
//! not settable through the crates). SLSQP's iterates reach active
//! constraints from outside by ~1e-16, so it often returns its *starting*
//! point with `RoundoffLimited` although it walked to the optimum (it does
//! so on a plain 2-variable LP). Every point a solver evaluates is therefore
//! scored here (feasible within `1e-12`, then by `J`; in phase I by the
//! violation), and the best one is kept. Non-finite iterates (SLSQP can
//! produce NaN after a degenerate step) are ignored; a panic inside a
//! solver becomes [`FeasibilityError::SolverFailed`]. COBYLA runs on a
//! watchdog thread and is abandoned after 20 s with
//! [`FeasibilityError::SolverFailed`] (the abandoned thread spins until the
//! process exits); no such hang has been seen in phase II.
//!
//! The solver is SLSQP ([`slsqp`], sequential quadratic programming with the
//! analytic gradients below) by default, or COBYLA ([`cobyla`],
//! derivative-free linear approximations) on request
//! ([`FeasibilityProblem::solve_with`]); the tests solve with both and compare.
//!
//! # Result for §3.6.1 (D)
//!
//! With `q̇(0) = ẋ_d(0) = 0` and `γ₁ > γ₂`, the optimum is in closed form:
//! `a_i = −k_bi`, `b_i = k_bi`, `c_1i = (k_vi − x̄_d1i)/(1 + tanh k_bi)`,
//! `k_ci = c_1i tanh k_bi`, with (3.27) active on both lines. For
//! `k_v = 3`, `x̄_d1 = 1`, `k_b = 1.2931`: `c₁ ≈ 1.075306`, `k_c ≈ 0.924694`,
//! `J ≈ −13.47362` (two joints), as the ERRATA says. The answer is set by
//! `k_b`, which the thesis never gives: `k_b = 1, 1.5, 2` give
//! `c₁ ≈ 1.1353, 1.0498, 1.0183`. Without `k_b` the problem is unbounded
//! (`J` decreases without limit as `Ω₀` grows, since `tanh` saturates while
//! `b − a` does not), so the printed `a* = −b* = −1.2931` can only be `∓k_b`.
//!
//! The printed optimum `c₁* = 1.0704, k_c* = 1.0820` violates `velocity_bound` by `0.1524` (`c₁ + x̄_d1 + k_c = 3.1524 > 3`),
//! and case study §3.6.3 (`c₁ = 2, k_c = 2.5`) by `2.5`; with `k_c = 2.5`
//! fixed no `c₁ ≥ 0` is feasible (best margin `−0.5`, at `c₁ = 0`).
//!
//! ```
//! use shri_blf::feasibility::{DesignPoint, FeasibilityProblem};
//!
//! let problem = FeasibilityProblem::thesis_3_6_1();
//! let result = problem.solve()?;
//! assert!((result.point.c1[0] - 1.0753).abs() < 1e-3);
//! assert!((result.point.kc[0] - 0.9247).abs() < 1e-3);
//! assert!(result.min_margin() > -1e-8);
//!
//! // The thesis's printed optimum breaks its own condition (3.27).
//! let printed = problem.check(&DesignPoint::thesis_3_6_1_printed())?;
//! let worst = printed.iter().min_by(|x, y| x.margin.total_cmp(&y.margin)).unwrap();
//! assert_eq!(worst.name(), "velocity_bound[0]");
//! assert!((worst.margin + 0.1524).abs() < 1e-9);
//! # Ok::<(), shri_blf::feasibility::FeasibilityError>(())
//! ```

mod design;
mod error;
mod joint;
mod problem;
mod report;
mod search;
mod solver;

pub use design::{DesignPoint, FeasibilityProblem, FixedDesign};
pub use error::FeasibilityError;
pub use report::{ConstraintKind, ConstraintValue, FeasibilityResult};
pub use solver::Solver;

/// Absolute tolerance on a constraint margin: a margin `≥ −MARGIN_TOLERANCE`
/// counts as satisfied. Solver results satisfy every constraint to `1e-12`
/// (points are recorded only within that, see the module docs), the start
/// grid's LP vertices to round-off; `1e-8` is what a caller's own check or
/// another tool's point may need, and is far below any value of engineering
/// meaning (gains in rad/s, errors in rad).
pub const MARGIN_TOLERANCE: f64 = 1e-8;

/// The margin below which a point the solver visits is not recorded as
/// feasible (see `run`): far tighter than [`MARGIN_TOLERANCE`], so that
/// results do not sit at the edge of the reporting tolerance.
const SOLVER_TOLERANCE: f64 = 1e-12;

/// Weight of the domain constraints in the phase-I violation (see the
/// module docs): violations are attributed to (3.27) where possible.
const DOMAIN_WEIGHT: f64 = 10.0;

/// Indices of the per-joint design variables in (3.30) order.
const A: usize = 0;
const B: usize = 1;
const C1: usize = 2;
const KC: usize = 3;
const VARIABLE_NAMES: [&str; 4] = ["a", "b", "c1", "kc"];
