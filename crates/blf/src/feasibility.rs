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

use std::cell::{Cell, RefCell};
use std::fmt;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::mpsc;
use std::time::Duration;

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

/// The §3.4 design problem: the data of Theorem 3.1's conditions (3.27) for
/// an `n`-joint robot. Every vector has one entry per joint.
///
/// Read from a `[feasibility]` TOML table with the `serde` feature (unknown
/// keys are rejected). Call [`FeasibilityProblem::validate`] (done by
/// [`FeasibilityProblem::solve`] and [`FeasibilityProblem::check`]) before
/// trusting the numbers.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct FeasibilityProblem {
    /// `k_vi > 0`: the velocity constraint `|q̇_i| < k_vi` (rad/s), (3.27)
    /// and the set `Ω_v` of §3.2.2.
    pub kv: Vec<f64>,
    /// `x̄_d1i ≥ 0`: the bound `|ẋ_di(t)| ≤ x̄_d1i` of Assumption 3.2 (rad/s);
    /// enters (3.27) through `ᾱ_i = c_1i + x̄_d1i`.
    pub xd1_bar: Vec<f64>,
    /// `k_bi > 0`: the bound `−k_bi < a_i < b_i < k_bi` of §3.4 on the
    /// initial-error interval (rad). Not given by the thesis.
    pub kb: Vec<f64>,
    /// `q̇_i(0)` (rad/s), which enters `z_i(0)` (Theorem 3.1, `Z_i`).
    pub qd0: Vec<f64>,
    /// `ẋ_di(0)` (rad/s), which enters `z_i(0)` through (3.11).
    pub xd_dot0: Vec<f64>,
    /// The run's initial error `e_i(0) = q_i(0) − x_di(0)` (rad), optional:
    /// when given, `a_i ≤ e_i(0) ≤ b_i` is required (our addition).
    #[cfg_attr(feature = "serde", serde(default))]
    pub e0: Option<Vec<f64>>,
    /// `γ₁ > 0`: weight of `Σ c_1i` in the objective of §3.4.
    pub gamma1: f64,
    /// `γ₂ > 0`: weight of `Σ k_ci` in the objective of §3.4.
    pub gamma2: f64,
    /// `≥ 0`: every strict inequality of (3.27) and §3.4 is enforced as
    /// `value ≥ strict_margin`. `0` gives the supremum of the open problem.
    pub strict_margin: f64,
    /// Design variables held at given values instead of optimised.
    #[cfg_attr(feature = "serde", serde(default))]
    pub fixed: FixedDesign,
}

/// Design variables of (3.30) held at given values (one entry per joint);
/// `None` leaves that variable free. The default fixes nothing.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct FixedDesign {
    /// Fixed lower ends `a_i` of `Ω₀` (rad).
    #[cfg_attr(feature = "serde", serde(default))]
    pub a: Option<Vec<f64>>,
    /// Fixed upper ends `b_i` of `Ω₀` (rad).
    #[cfg_attr(feature = "serde", serde(default))]
    pub b: Option<Vec<f64>>,
    /// Fixed gains `c_1i` of the virtual control (3.11) (rad/s).
    #[cfg_attr(feature = "serde", serde(default))]
    pub c1: Option<Vec<f64>>,
    /// Fixed `z`-barrier bounds `k_ci` of (3.13) (rad/s).
    #[cfg_attr(feature = "serde", serde(default))]
    pub kc: Option<Vec<f64>>,
}

impl FixedDesign {
    fn get(&self, var: usize) -> Option<&Vec<f64>> {
        match var {
            A => self.a.as_ref(),
            B => self.b.as_ref(),
            C1 => self.c1.as_ref(),
            _ => self.kc.as_ref(),
        }
    }
}

/// A value of the design vector `𝔗 = [a_i, b_i, c_1i, k_ci]` of (3.30), one
/// entry per joint in each field.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignPoint {
    /// Lower ends `a_i` of the initial-error interval `Ω₀` (rad).
    pub a: Vec<f64>,
    /// Upper ends `b_i` of `Ω₀` (rad).
    pub b: Vec<f64>,
    /// Gains `c_1i` of the virtual control (3.11) (rad/s).
    pub c1: Vec<f64>,
    /// Bounds `k_ci` on `|z_i|` of the secant BLF (3.13) (rad/s).
    pub kc: Vec<f64>,
}

impl DesignPoint {
    /// The same `[a, b, c₁, k_c]` (3.30) for every one of `n_joints` joints.
    pub fn uniform(n_joints: usize, a: f64, b: f64, c1: f64, kc: f64) -> Self {
        Self {
            a: vec![a; n_joints],
            b: vec![b; n_joints],
            c1: vec![c1; n_joints],
            kc: vec![kc; n_joints],
        }
    }

    /// The optimum printed in §3.6.1: `c₁* = 1.0704`, `k_c* = 1.0820`,
    /// `a* = −1.2931`, `b* = 1.2931`, both joints. It violates (3.27):
    /// `c₁ + x̄_d1 + k_c = 3.1524 > k_v = 3`.
    pub fn thesis_3_6_1_printed() -> Self {
        Self::uniform(2, -1.2931, 1.2931, 1.0704, 1.0820)
    }

    /// Case study §3.6.3: `k_c = 2.5`, `c₁ = 2`, both joints; `Ω₀` is not
    /// stated ("other parameters the same as the first simulation"), so the
    /// §3.6.1 interval `[−1.2931, 1.2931]` is used. It violates (3.27) by
    /// `3 − (2 + 1) − 2.5 = −2.5`.
    pub fn thesis_3_6_3() -> Self {
        Self::uniform(2, -1.2931, 1.2931, 2.0, 2.5)
    }

    /// Number of joints (length of [`DesignPoint::a`]).
    pub fn n_joints(&self) -> usize {
        self.a.len()
    }

    fn joint(&self, i: usize) -> [f64; 4] {
        [self.a[i], self.b[i], self.c1[i], self.kc[i]]
    }

    fn from_joints(joints: &[[f64; 4]]) -> Self {
        Self {
            a: joints.iter().map(|v| v[A]).collect(),
            b: joints.iter().map(|v| v[B]).collect(),
            c1: joints.iter().map(|v| v[C1]).collect(),
            kc: joints.iter().map(|v| v[KC]).collect(),
        }
    }
}

/// One constraint of the §3.4 problem, for one joint. Each is written
/// `value > 0` (strict, enforced as `value ≥ strict_margin`) or `value ≥ 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ConstraintKind {
    /// (3.27) first line: `k_vi − ᾱ_i − k_ci > 0`, `ᾱ_i = c_1i + x̄_d1i`.
    VelocityBound,
    /// (3.27) second line, upper end of `Ω₀`: `k_ci − z_i(0)|_{e=b_i} > 0`,
    /// `z_i(0) = q̇_i(0) + c_1i tanh(e) − ẋ_di(0)` ((3.11), `z = x₂ − α`).
    ZBarrierUpper,
    /// (3.27) second line, lower end of `Ω₀`: `k_ci + z_i(0)|_{e=a_i} > 0`.
    ZBarrierLower,
    /// §3.4: `−k_bi < a_i`, as `a_i + k_bi > 0`.
    IntervalLower,
    /// §3.4: `a_i < b_i`, as `b_i − a_i > 0` (`Ω₀` not empty).
    IntervalOrder,
    /// §3.4: `b_i < k_bi`, as `k_bi − b_i > 0`.
    IntervalUpper,
    /// §3.4: `c_1i > 0`.
    C1Positive,
    /// Ours: `e_i(0) ∈ Ω₀`, lower end: `e_i(0) − a_i ≥ 0`.
    InitialErrorLower,
    /// Ours: `e_i(0) ∈ Ω₀`, upper end: `b_i − e_i(0) ≥ 0`.
    InitialErrorUpper,
}

impl ConstraintKind {
    /// The constraint's name, e.g. `"velocity_bound"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::VelocityBound => "velocity_bound",
            Self::ZBarrierUpper => "z_barrier_upper",
            Self::ZBarrierLower => "z_barrier_lower",
            Self::IntervalLower => "interval_lower",
            Self::IntervalOrder => "interval_order",
            Self::IntervalUpper => "interval_upper",
            Self::C1Positive => "c1_positive",
            Self::InitialErrorLower => "initial_error_lower",
            Self::InitialErrorUpper => "initial_error_upper",
        }
    }

    /// Where the constraint comes from in the thesis.
    pub fn equation(self) -> &'static str {
        match self {
            Self::VelocityBound | Self::ZBarrierUpper | Self::ZBarrierLower => "(3.27)",
            Self::IntervalLower | Self::IntervalOrder | Self::IntervalUpper | Self::C1Positive => {
                "§3.4"
            }
            Self::InitialErrorLower | Self::InitialErrorUpper => "ours (e(0) ∈ Ω₀)",
        }
    }

    /// Whether the thesis writes it as a strict inequality.
    pub fn is_strict(self) -> bool {
        !matches!(self, Self::InitialErrorLower | Self::InitialErrorUpper)
    }

    fn phase1_weight(self) -> f64 {
        match self {
            Self::VelocityBound | Self::ZBarrierUpper | Self::ZBarrierLower => 1.0,
            _ => DOMAIN_WEIGHT,
        }
    }
}

impl fmt::Display for ConstraintKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A constraint evaluated at a design point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstraintValue {
    /// Which constraint.
    pub kind: ConstraintKind,
    /// Which joint (0-based).
    pub joint: usize,
    /// The left-hand side as written in [`ConstraintKind`]: `> 0` (or `≥ 0`)
    /// when the thesis's inequality holds.
    pub value: f64,
    /// `value − strict_margin` for strict constraints, `value` otherwise:
    /// `≥ 0` (within [`MARGIN_TOLERANCE`]) is what the solver enforces.
    pub margin: f64,
}

impl ConstraintValue {
    /// `kind[joint]`, e.g. `"velocity_bound[0]"`.
    pub fn name(&self) -> String {
        format!("{}[{}]", self.kind.name(), self.joint)
    }

    /// `margin ≥ −MARGIN_TOLERANCE`.
    pub fn is_satisfied(&self) -> bool {
        self.margin >= -MARGIN_TOLERANCE
    }
}

impl fmt::Display for ConstraintValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} {}: margin {:.6e}",
            self.name(),
            self.kind.equation(),
            self.margin
        )
    }
}

/// The optimiser used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Solver {
    /// SLSQP (Kraft), crate `slsqp`, with analytic gradients. The default.
    Slsqp,
    /// COBYLA (Powell), crate `cobyla`, derivative-free.
    Cobyla,
}

impl fmt::Display for Solver {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Slsqp => "SLSQP",
            Self::Cobyla => "COBYLA",
        })
    }
}

/// The solution of the §3.4 problem.
#[derive(Debug, Clone, PartialEq)]
pub struct FeasibilityResult {
    /// The optimal design `𝔗*` of (3.30).
    pub point: DesignPoint,
    /// `J(𝔗*)` of §3.4 (summed over joints; lower is better).
    pub objective: f64,
    /// Every constraint at `𝔗*`, joint by joint in [`ConstraintKind`] order.
    pub constraints: Vec<ConstraintValue>,
    /// `ᾱ_i = c_1i + x̄_d1i` at `𝔗*` (Theorem 3.1, bound of (3.11)).
    pub alpha_bar: Vec<f64>,
    /// `Z_i = max over Ω₀ of |z_i(0)|` at `𝔗*` (Theorem 3.1).
    pub z_max: Vec<f64>,
    /// The solver used.
    pub solver: Solver,
    /// Objective evaluations over all solver runs (phase I and II, every
    /// start, every joint; the start grid's exact LPs are not counted).
    /// Neither crate reports SQP or simplex iterations, so evaluations are
    /// what is counted.
    pub evaluations: usize,
    /// Number of solver runs (starts × phases × joints).
    pub solver_runs: usize,
}

impl FeasibilityResult {
    /// The smallest margin over all constraints (`≥ −MARGIN_TOLERANCE`).
    pub fn min_margin(&self) -> f64 {
        self.constraints
            .iter()
            .map(|c| c.margin)
            .fold(f64::INFINITY, f64::min)
    }

    /// The constraint called `name` (as [`ConstraintValue::name`]).
    pub fn constraint(&self, name: &str) -> Option<&ConstraintValue> {
        self.constraints.iter().find(|c| c.name() == name)
    }
}

fn list_constraints(list: &[ConstraintValue]) -> String {
    list.iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

/// What can go wrong setting up or solving the §3.4 problem. Every input
/// error names the offending field, e.g. `kv[1]` or `fixed.kc[0]`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FeasibilityError {
    /// A per-joint vector with no entries (`kv` fixes the joint count).
    #[error("field '{field}' is empty: at least one joint is needed")]
    Empty {
        /// The field.
        field: String,
    },
    /// A per-joint vector whose length differs from `kv`'s.
    #[error("field '{field}' has {len} entries, expected {expected} (one per joint, as 'kv')")]
    LengthMismatch {
        /// The field.
        field: String,
        /// Its length.
        len: usize,
        /// The number of joints.
        expected: usize,
    },
    /// A NaN or infinite value.
    #[error("field '{field}' = {value} is not finite")]
    NonFinite {
        /// The field, with the joint index, e.g. `"kb[0]"`.
        field: String,
        /// The value.
        value: f64,
    },
    /// A value outside its admissible range (a non-positive bound, …).
    #[error("field '{field}' = {value} is out of range: {requirement}")]
    OutOfRange {
        /// The field, with the joint index.
        field: String,
        /// The value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// An empty interval: `k_bi ≤ 0` (no `−k_bi < a_i < b_i < k_bi`, §3.4),
    /// or fixed `a_i ≥ b_i`.
    #[error("field '{field}': empty interval [{lower}, {upper}]")]
    EmptyInterval {
        /// The field, with the joint index.
        field: String,
        /// Lower end.
        lower: f64,
        /// Upper end.
        upper: f64,
    },
    /// No design satisfies the constraints: the best point found (smallest
    /// weighted violation, phase I) and every constraint it violates.
    #[error(
        "the §3.4 feasibility problem has no solution; best point found violates: {}",
        list_constraints(violated)
    )]
    Infeasible {
        /// The constraints violated at `best`, with their (negative) margins.
        violated: Vec<ConstraintValue>,
        /// The least-violating design found.
        best: DesignPoint,
    },
    /// A solver panicked (caught; the transpiled C code is not ours).
    #[error("solver {solver} failed on joint {joint}: {reason}")]
    SolverFailed {
        /// The solver.
        solver: Solver,
        /// The joint.
        joint: usize,
        /// What happened.
        reason: String,
    },
}

impl FeasibilityError {
    /// The offending field for an input error, `None` otherwise.
    pub fn field(&self) -> Option<&str> {
        match self {
            Self::Empty { field }
            | Self::LengthMismatch { field, .. }
            | Self::NonFinite { field, .. }
            | Self::OutOfRange { field, .. }
            | Self::EmptyInterval { field, .. } => Some(field),
            Self::Infeasible { .. } | Self::SolverFailed { .. } => None,
        }
    }
}

fn check_len(field: &str, v: &[f64], n: usize) -> Result<(), FeasibilityError> {
    if v.is_empty() {
        return Err(FeasibilityError::Empty {
            field: field.to_owned(),
        });
    }
    if v.len() != n {
        return Err(FeasibilityError::LengthMismatch {
            field: field.to_owned(),
            len: v.len(),
            expected: n,
        });
    }
    Ok(())
}

fn check_finite(field: &str, v: &[f64]) -> Result<(), FeasibilityError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(FeasibilityError::NonFinite {
            field: format!("{field}[{i}]"),
            value: v[i],
        }),
        None => Ok(()),
    }
}

fn check_vec(field: &str, v: &[f64], n: usize) -> Result<(), FeasibilityError> {
    check_len(field, v, n)?;
    check_finite(field, v)
}

fn check_each(
    field: &str,
    v: &[f64],
    ok: impl Fn(f64) -> bool,
    requirement: &'static str,
) -> Result<(), FeasibilityError> {
    match v.iter().position(|&x| !ok(x)) {
        Some(i) => Err(FeasibilityError::OutOfRange {
            field: format!("{field}[{i}]"),
            value: v[i],
            requirement,
        }),
        None => Ok(()),
    }
}

fn check_scalar(
    field: &str,
    x: f64,
    ok: impl Fn(f64) -> bool,
    requirement: &'static str,
) -> Result<(), FeasibilityError> {
    if !x.is_finite() {
        return Err(FeasibilityError::NonFinite {
            field: field.to_owned(),
            value: x,
        });
    }
    if !ok(x) {
        return Err(FeasibilityError::OutOfRange {
            field: field.to_owned(),
            value: x,
            requirement,
        });
    }
    Ok(())
}

impl FeasibilityProblem {
    /// The data of case study §3.6.1 (two joints), with the choices the
    /// thesis leaves open marked "ours":
    ///
    /// * `k_v = [3, 3]` rad/s ("`k_vi = 3`");
    /// * `x̄_d1 = [1, 1]`: `x_d = [cos t, −cos t]` gives `|ẋ_di| ≤ 1` (Asm 3.2);
    /// * `k_b = [1.2931, 1.2931]` (ours: the printed `|a*| = |b*|`);
    /// * `q̇(0) = [0, 0]`; `ẋ_d(0) = [−sin 0, sin 0] = [0, 0]`;
    /// * `e(0) = q(0) − x_d(0) = [π/4 − 1, −π/4 + 1]` (`q(0) = [π/4, −π/4]`);
    /// * `γ₁ = 3`, `γ₂ = 1`;
    /// * `strict_margin = 0` (ours: the supremum, to compare with the thesis);
    /// * nothing fixed.
    ///
    /// `scenarios/feasibility-ch3.toml` holds the same data.
    pub fn thesis_3_6_1() -> Self {
        let e0 = std::f64::consts::FRAC_PI_4 - 1.0;
        Self {
            kv: vec![3.0, 3.0],
            xd1_bar: vec![1.0, 1.0],
            kb: vec![1.2931, 1.2931],
            qd0: vec![0.0, 0.0],
            xd_dot0: vec![0.0, 0.0],
            e0: Some(vec![e0, -e0]),
            gamma1: 3.0,
            gamma2: 1.0,
            strict_margin: 0.0,
            fixed: FixedDesign::default(),
        }
    }

    /// Number of joints (length of [`FeasibilityProblem::kv`]).
    pub fn n_joints(&self) -> usize {
        self.kv.len()
    }

    /// Checks the data: every per-joint vector has `kv`'s length (≥ 1) and
    /// finite entries; `k_vi > 0`, `x̄_d1i ≥ 0`, `k_bi > 0` (else the
    /// interval `(−k_bi, k_bi)` of §3.4 is empty); `γ₁, γ₂ > 0` (§3.4);
    /// `strict_margin ≥ 0`; `e_i(0)` inside `(−k_bi, k_bi)`; fixed `a_i < b_i`
    /// when both are fixed. Errors name the field.
    pub fn validate(&self) -> Result<(), FeasibilityError> {
        let n = self.kv.len();
        check_vec("kv", &self.kv, n)?;
        check_vec("xd1_bar", &self.xd1_bar, n)?;
        check_vec("kb", &self.kb, n)?;
        check_vec("qd0", &self.qd0, n)?;
        check_vec("xd_dot0", &self.xd_dot0, n)?;
        check_each("kv", &self.kv, |x| x > 0.0, "k_v must be positive")?;
        check_each(
            "xd1_bar",
            &self.xd1_bar,
            |x| x >= 0.0,
            "x̄_d1 bounds |ẋ_d| and must be non-negative",
        )?;
        if let Some(i) = self.kb.iter().position(|&kb| kb <= 0.0) {
            // −k_b < a < b < k_b (§3.4) has no solution
            return Err(FeasibilityError::EmptyInterval {
                field: format!("kb[{i}]"),
                lower: -self.kb[i],
                upper: self.kb[i],
            });
        }
        check_scalar(
            "gamma1",
            self.gamma1,
            |x| x > 0.0,
            "γ₁ must be positive (§3.4)",
        )?;
        check_scalar(
            "gamma2",
            self.gamma2,
            |x| x > 0.0,
            "γ₂ must be positive (§3.4)",
        )?;
        check_scalar(
            "strict_margin",
            self.strict_margin,
            |x| x >= 0.0,
            "the margin on strict inequalities must be non-negative",
        )?;
        if let Some(e0) = &self.e0 {
            check_vec("e0", e0, n)?;
            for (i, (&e, &kb)) in e0.iter().zip(&self.kb).enumerate() {
                if e.abs() >= kb {
                    return Err(FeasibilityError::OutOfRange {
                        field: format!("e0[{i}]"),
                        value: e,
                        requirement: "e(0) must lie inside (−k_b, k_b), else no Ω₀ of §3.4 contains it",
                    });
                }
            }
        }
        for (var, name) in VARIABLE_NAMES.iter().enumerate() {
            if let Some(v) = self.fixed.get(var) {
                check_vec(&format!("fixed.{name}"), v, n)?;
            }
        }
        if let (Some(a), Some(b)) = (&self.fixed.a, &self.fixed.b) {
            for (i, (&lo, &hi)) in a.iter().zip(b).enumerate() {
                if lo >= hi {
                    return Err(FeasibilityError::EmptyInterval {
                        field: format!("fixed.a[{i}]"),
                        lower: lo,
                        upper: hi,
                    });
                }
            }
        }
        Ok(())
    }

    fn joint(&self, i: usize) -> JointProblem {
        let fixed = [A, B, C1, KC].map(|var| self.fixed.get(var).map(|v| v[i]));
        JointProblem {
            kv: self.kv[i],
            xd1_bar: self.xd1_bar[i],
            kb: self.kb[i],
            s: self.qd0[i] - self.xd_dot0[i],
            e0: self.e0.as_ref().map(|e| e[i]),
            gamma1: self.gamma1,
            gamma2: self.gamma2,
            delta: self.strict_margin,
            fixed,
        }
    }

    /// Evaluates every constraint of the §3.4 problem ((3.27) and the
    /// interval and sign constraints; see [`ConstraintKind`]) at `point`,
    /// joint by joint. Validates the problem and the point first (lengths,
    /// finite values; errors name the field, e.g. `point.kc[1]`). Fixed
    /// variables are ignored here: the point's values are used.
    pub fn check(&self, point: &DesignPoint) -> Result<Vec<ConstraintValue>, FeasibilityError> {
        self.validate()?;
        self.check_point(point)?;
        let n = self.n_joints();
        Ok((0..n)
            .flat_map(|i| self.joint(i).evaluate(i, &point.joint(i)))
            .collect())
    }

    /// `J(𝔗) = −(γ₁ Σ c_1i + γ₂ Σ k_ci + Σ (b_i − a_i))` of §3.4 at `point`,
    /// after the same validation as [`FeasibilityProblem::check`].
    pub fn objective(&self, point: &DesignPoint) -> Result<f64, FeasibilityError> {
        self.check(point)?;
        Ok((0..self.n_joints())
            .map(|i| self.joint(i).objective(&point.joint(i), None))
            .sum())
    }

    /// Solves the §3.4 problem with SLSQP (see the module docs for the
    /// reading and the method).
    pub fn solve(&self) -> Result<FeasibilityResult, FeasibilityError> {
        self.solve_with(Solver::Slsqp)
    }

    /// Solves the §3.4 problem with the given solver.
    ///
    /// Returns [`FeasibilityError::Infeasible`] naming the violated
    /// constraints when no design satisfies them, an input error naming the
    /// field for bad data, and [`FeasibilityError::SolverFailed`] if a
    /// solver panics. A feasible result is the best feasible point found
    /// (module docs, phases 0–2); it is never worse than the best grid start.
    pub fn solve_with(&self, solver: Solver) -> Result<FeasibilityResult, FeasibilityError> {
        self.solve_impl(solver, None)
    }

    /// A *local* solve from `start` (fixed variables keep their fixed
    /// values): phase I from `start` if it is infeasible, then phase II with
    /// restarts, no grid. For refining a given design, and for testing a
    /// solver on its own. [`FeasibilityError::Infeasible`] here only means
    /// that no feasible point was found from `start`; [`FeasibilityProblem::solve`]
    /// is the global answer.
    pub fn solve_local(
        &self,
        solver: Solver,
        start: &DesignPoint,
    ) -> Result<FeasibilityResult, FeasibilityError> {
        self.validate()?;
        self.check_point(start)?;
        self.solve_impl(solver, Some(start))
    }

    fn check_point(&self, point: &DesignPoint) -> Result<(), FeasibilityError> {
        let n = self.n_joints();
        check_vec("point.a", &point.a, n)?;
        check_vec("point.b", &point.b, n)?;
        check_vec("point.c1", &point.c1, n)?;
        check_vec("point.kc", &point.kc, n)
    }

    fn solve_impl(
        &self,
        solver: Solver,
        start: Option<&DesignPoint>,
    ) -> Result<FeasibilityResult, FeasibilityError> {
        self.validate()?;
        let n = self.n_joints();
        let mut joints = Vec::with_capacity(n);
        let mut violated = Vec::new();
        let mut best_points = Vec::with_capacity(n);
        let mut evaluations = 0;
        let mut solver_runs = 0;
        for i in 0..n {
            let jp = self.joint(i);
            let start = start.map(|p| p.joint(i));
            match jp.solve(i, solver, start, &mut evaluations, &mut solver_runs)? {
                JointOutcome::Optimal(v) => {
                    best_points.push(v);
                    joints.push(v);
                }
                JointOutcome::Infeasible(v, list) => {
                    best_points.push(v);
                    violated.extend(list);
                }
            }
        }
        if !violated.is_empty() {
            return Err(FeasibilityError::Infeasible {
                violated,
                best: DesignPoint::from_joints(&best_points),
            });
        }
        let point = DesignPoint::from_joints(&joints);
        let constraints = (0..n)
            .flat_map(|i| self.joint(i).evaluate(i, &joints[i]))
            .collect();
        let objective = (0..n)
            .map(|i| self.joint(i).objective(&joints[i], None))
            .sum();
        let alpha_bar = (0..n).map(|i| joints[i][C1] + self.xd1_bar[i]).collect();
        let z_max = (0..n).map(|i| self.joint(i).z_max(&joints[i])).collect();
        Ok(FeasibilityResult {
            point,
            objective,
            constraints,
            alpha_bar,
            z_max,
            solver,
            evaluations,
            solver_runs,
        })
    }
}

/// One joint's data (the problem is separable over joints).
#[derive(Debug, Clone, Copy)]
struct JointProblem {
    kv: f64,
    xd1_bar: f64,
    kb: f64,
    /// `q̇_i(0) − ẋ_di(0)`: `z_i(0) = s + c_1i tanh(e_i(0))`.
    s: f64,
    e0: Option<f64>,
    gamma1: f64,
    gamma2: f64,
    delta: f64,
    fixed: [Option<f64>; 4],
}

enum JointOutcome {
    Optimal([f64; 4]),
    Infeasible([f64; 4], Vec<ConstraintValue>),
}

const BASE_KINDS: [ConstraintKind; 7] = [
    ConstraintKind::VelocityBound,
    ConstraintKind::ZBarrierUpper,
    ConstraintKind::ZBarrierLower,
    ConstraintKind::IntervalLower,
    ConstraintKind::IntervalOrder,
    ConstraintKind::IntervalUpper,
    ConstraintKind::C1Positive,
];

impl JointProblem {
    fn kinds(&self) -> Vec<ConstraintKind> {
        let mut k = BASE_KINDS.to_vec();
        if self.e0.is_some() {
            k.push(ConstraintKind::InitialErrorLower);
            k.push(ConstraintKind::InitialErrorUpper);
        }
        k
    }

    /// The left-hand side of `kind` at `v = [a, b, c₁, k_c]` and its
    /// gradient (see [`ConstraintKind`] for the equations).
    fn value(&self, kind: ConstraintKind, v: &[f64; 4], grad: Option<&mut [f64; 4]>) -> f64 {
        let [a, b, c1, kc] = *v;
        let (val, g) = match kind {
            // (3.27): k_v − (c₁ + x̄_d1) − k_c
            ConstraintKind::VelocityBound => {
                (self.kv - (c1 + self.xd1_bar) - kc, [0.0, 0.0, -1.0, -1.0])
            }
            // (3.27): k_c − z(0)|_{e=b}, z(0) = s + c₁ tanh e
            ConstraintKind::ZBarrierUpper => {
                let t = b.tanh();
                (kc - (self.s + c1 * t), [0.0, -c1 * (1.0 - t * t), -t, 1.0])
            }
            // (3.27): k_c + z(0)|_{e=a}
            ConstraintKind::ZBarrierLower => {
                let t = a.tanh();
                (kc + (self.s + c1 * t), [c1 * (1.0 - t * t), 0.0, t, 1.0])
            }
            ConstraintKind::IntervalLower => (a + self.kb, [1.0, 0.0, 0.0, 0.0]),
            ConstraintKind::IntervalOrder => (b - a, [-1.0, 1.0, 0.0, 0.0]),
            ConstraintKind::IntervalUpper => (self.kb - b, [0.0, -1.0, 0.0, 0.0]),
            ConstraintKind::C1Positive => (c1, [0.0, 0.0, 1.0, 0.0]),
            ConstraintKind::InitialErrorLower => (self.e0.unwrap_or(a) - a, [-1.0, 0.0, 0.0, 0.0]),
            ConstraintKind::InitialErrorUpper => (b - self.e0.unwrap_or(b), [0.0, 1.0, 0.0, 0.0]),
        };
        if let Some(gr) = grad {
            *gr = g;
        }
        val
    }

    fn shift(&self, kind: ConstraintKind) -> f64 {
        if kind.is_strict() { self.delta } else { 0.0 }
    }

    /// The joint's share of `J(𝔗)` (§3.4) and its gradient.
    fn objective(&self, v: &[f64; 4], grad: Option<&mut [f64; 4]>) -> f64 {
        if let Some(g) = grad {
            *g = [1.0, -1.0, -self.gamma1, -self.gamma2];
        }
        -(self.gamma1 * v[C1] + self.gamma2 * v[KC] + (v[B] - v[A]))
    }

    /// `Z_i = max over [a, b] of |z_i(0)|` (Theorem 3.1).
    fn z_max(&self, v: &[f64; 4]) -> f64 {
        let za = self.s + v[C1] * v[A].tanh();
        let zb = self.s + v[C1] * v[B].tanh();
        za.abs().max(zb.abs())
    }

    fn evaluate(&self, joint: usize, v: &[f64; 4]) -> Vec<ConstraintValue> {
        self.kinds()
            .into_iter()
            .map(|kind| {
                let value = self.value(kind, v, None);
                ConstraintValue {
                    kind,
                    joint,
                    value,
                    margin: value - self.shift(kind),
                }
            })
            .collect()
    }

    fn free(&self) -> Vec<usize> {
        (0..4).filter(|&k| self.fixed[k].is_none()).collect()
    }

    /// Box for the free variables: `a, b ∈ [−k_b, k_b]` (§3.4),
    /// `c₁ ∈ [0, k_v]` (3.27 implies `c₁ < k_v`), `k_c ∈ [0, k_v + |s|]`
    /// (wide enough for phase I to trade violations).
    fn bound(&self, var: usize) -> (f64, f64) {
        match var {
            A | B => (-self.kb, self.kb),
            C1 => (0.0, self.kv),
            _ => (0.0, self.kv + self.s.abs()),
        }
    }

    fn full(&self, free: &[usize], x: &[f64]) -> [f64; 4] {
        let mut v = self.fixed.map(|f| f.unwrap_or(0.0));
        for (k, &var) in free.iter().enumerate() {
            v[var] = x[k];
        }
        v
    }

    /// The phase-I measure: `Σ_j w_j max(0, −margin_j)` at `v`.
    fn violation(&self, v: &[f64; 4]) -> f64 {
        if !v.iter().all(|x| x.is_finite()) {
            return f64::INFINITY;
        }
        self.kinds()
            .into_iter()
            .map(|k| k.phase1_weight() * (self.shift(k) - self.value(k, v, None)).max(0.0))
            .sum()
    }

    fn is_feasible(&self, v: &[f64; 4]) -> bool {
        self.is_feasible_within(v, MARGIN_TOLERANCE)
    }

    fn is_feasible_within(&self, v: &[f64; 4], tol: f64) -> bool {
        self.kinds()
            .into_iter()
            .all(|k| self.value(k, v, None) - self.shift(k) >= -tol)
    }

    /// The range of `c₁` (`k_c` for `var = KC`): the box, or the fixed value.
    fn range(&self, var: usize) -> (f64, f64) {
        match self.fixed[var] {
            Some(f) => (f, f),
            None => self.bound(var),
        }
    }

    /// For a given `Ω₀ = [a, b]`, (3.27) and `c₁ > 0` are linear in
    /// `(c₁, k_c)` and so is `J`: an LP in two variables, solved exactly by
    /// enumerating the intersections of its lines (and the box). The same
    /// vertices hold the exact minimum of the (convex, piecewise-linear)
    /// phase-I violation over the box, returned when the LP is infeasible.
    fn best_gains(&self, a: f64, b: f64) -> GainChoice {
        let (ta, tb) = (a.tanh(), b.tanh());
        let room = self.kv - self.xd1_bar;
        let (lo1, hi1) = self.range(C1);
        let (lo2, hi2) = self.range(KC);
        // p c₁ + q k_c ≥ r
        let lines = [
            (-1.0, -1.0, self.delta - room), // (3.27) velocity_bound
            (-tb, 1.0, self.s + self.delta), // (3.27) z_barrier_upper
            (ta, 1.0, self.delta - self.s),  // (3.27) z_barrier_lower
            (1.0, 0.0, self.delta),          // c1_positive
            (1.0, 0.0, lo1),
            (1.0, 0.0, hi1),
            (0.0, 1.0, lo2),
            (0.0, 1.0, hi2),
        ];
        let tol = 1e-12 * (1.0 + hi1.abs() + hi2.abs());
        let mut choice = GainChoice {
            feasible: None,
            least: ([a, b, lo1, lo2], f64::INFINITY),
        };
        for (i, &(p1, q1, r1)) in lines.iter().enumerate() {
            for &(p2, q2, r2) in &lines[i + 1..] {
                let det = p1 * q2 - p2 * q1;
                if det.abs() < 1e-14 {
                    continue;
                }
                let c1 = (r1 * q2 - r2 * q1) / det;
                let kc = (p1 * r2 - p2 * r1) / det;
                if !(c1 >= lo1 - tol && c1 <= hi1 + tol && kc >= lo2 - tol && kc <= hi2 + tol) {
                    continue;
                }
                let v = [a, b, c1.clamp(lo1, hi1), kc.clamp(lo2, hi2)];
                let viol = self.violation(&v);
                if viol < choice.least.1 {
                    choice.least = (v, viol);
                }
                if self.is_feasible(&v) {
                    let j = self.objective(&v, None);
                    if choice.feasible.is_none_or(|(_, jb)| j < jb) {
                        choice.feasible = Some((v, j));
                    }
                }
            }
        }
        choice
    }

    /// The grid of intervals `Ω₀ = [a, b]`: each free end on `GRID` points
    /// of `[−k_b + δ, k_b − δ]`, `b ≥ a + δ`, including the narrowest
    /// intervals `b = a + δ`. Those matter: with `q̇(0) ≠ ẋ_d(0)` the optimum
    /// may be a degenerate `Ω₀` (`a = b` when `δ = 0`) at the error where
    /// `z_i(0) = 0`, so that `k_c` can drop to zero.
    fn grid_range(&self) -> (f64, f64) {
        if self.kb > self.delta {
            (-self.kb + self.delta, self.kb - self.delta)
        } else {
            (-self.kb, self.kb)
        }
    }

    fn grid_step(&self) -> f64 {
        let (lo, hi) = self.grid_range();
        (hi - lo) / (GRID - 1) as f64
    }

    fn grid(&self) -> Vec<(f64, f64)> {
        let d = self.delta;
        let (lo, hi) = self.grid_range();
        let vals: Vec<f64> = (0..GRID)
            .map(|k| lo + (hi - lo) * k as f64 / (GRID - 1) as f64)
            .collect();
        let mut out = Vec::new();
        match (self.fixed[A], self.fixed[B]) {
            (Some(a), Some(b)) => out.push((a, b)),
            (Some(a), None) => {
                out.extend(vals.iter().filter(|&&b| b > a + d).map(|&b| (a, b)));
                out.push((a, (a + d).min(hi)));
            }
            (None, Some(b)) => {
                out.extend(vals.iter().filter(|&&a| a < b - d).map(|&a| (a, b)));
                out.push(((b - d).max(lo), b));
            }
            (None, None) => {
                for &a in &vals {
                    out.extend(vals.iter().filter(|&&b| b > a + d).map(|&b| (a, b)));
                    if a + d <= hi {
                        out.push((a, a + d));
                    }
                }
            }
        }
        if out.is_empty() {
            out.push((lo, hi));
        }
        out
    }

    /// Solves the joint's problem: globally (grid starts) when `start` is
    /// `None`, else locally from `start` (fixed entries are overridden).
    fn solve(
        &self,
        joint: usize,
        solver: Solver,
        start: Option<[f64; 4]>,
        evaluations: &mut usize,
        runs: &mut usize,
    ) -> Result<JointOutcome, FeasibilityError> {
        let free = self.free();
        let violated_at = |v: &[f64; 4]| -> Vec<ConstraintValue> {
            self.evaluate(joint, v)
                .into_iter()
                .filter(|c| !c.is_satisfied())
                .collect()
        };
        if free.is_empty() {
            let v = self.full(&free, &[]);
            let violated = violated_at(&v);
            return Ok(if violated.is_empty() {
                JointOutcome::Optimal(v)
            } else {
                JointOutcome::Infeasible(v, violated)
            });
        }
        let p1 = Nlp::new(*self, free.clone(), true);
        let p2 = Nlp::new(*self, free.clone(), false);

        // 0. Grid over Ω₀ with the exact LP in (c₁, k_c), or the user's start.
        let mut feasible_starts: Vec<(f64, [f64; 4])> = Vec::new();
        let mut least: Vec<(f64, [f64; 4])> = Vec::new();
        match start {
            None => {
                for (a, b) in self.grid() {
                    let g = self.best_gains(a, b);
                    if let Some((v, j)) = g.feasible {
                        feasible_starts.push((j, v));
                    }
                    least.push((g.least.1, g.least.0));
                }
            }
            Some(v0) => {
                let v0 = p2.design(&p2.to_free(&v0));
                if self.is_feasible(&v0) {
                    feasible_starts.push((self.objective(&v0, None), v0));
                }
                least.push((self.violation(&v0), v0));
            }
        }
        feasible_starts.sort_by(|x, y| x.0.total_cmp(&y.0));
        least.sort_by(|x, y| x.0.total_cmp(&y.0));

        // 1. Phase I (elastic L1), only if no start is feasible. Always with
        //    SLSQP: NLopt's COBYLA can loop forever inside its trust-region
        //    LP (`trstlp`) on this degenerate problem (seen here; upstream
        //    nlopt#118, #370).
        if feasible_starts.is_empty() {
            let (mut best_viol, mut best_v) = (least[0].0, least[0].1);
            let mut found = None;
            for &(_, v0) in least.iter().take(PHASE1_STARTS) {
                let out = run(Solver::Slsqp, &p1, &p1.phase1_start(&v0), joint)?;
                *evaluations += out.evaluations;
                *runs += 1;
                let v = p1.design(&out.x);
                let viol = self.violation(&v);
                if viol < best_viol {
                    (best_viol, best_v) = (viol, v);
                }
                if self.is_feasible(&v) {
                    found = Some(v);
                    break;
                }
            }
            match found {
                Some(v) => feasible_starts.push((self.objective(&v, None), v)),
                None => {
                    let violated = violated_at(&best_v);
                    if !violated.is_empty() {
                        return Ok(JointOutcome::Infeasible(best_v, violated));
                    }
                    // Σ of tiny violations above the tolerance, each within it.
                    feasible_starts.push((self.objective(&best_v, None), best_v));
                }
            }
        }

        // 2. Phase II from the best starts, each restarted from its own
        //    result until it stops improving.
        let mut best = feasible_starts[0];
        let spacing = self.grid_step() * DIVERSITY_STEPS;
        for (j0, v0) in diverse(&feasible_starts, spacing, PHASE2_STARTS) {
            let (mut fx, mut vx) = (j0, v0);
            for _ in 0..MAX_RESTARTS {
                let out = run(solver, &p2, &p2.to_free(&vx), joint)?;
                *evaluations += out.evaluations;
                *runs += 1;
                let v = p2.design(&out.x);
                if !self.is_feasible(&v) {
                    break;
                }
                let f = self.objective(&v, None);
                // Accept only a real improvement: a gain at round-off level
                // bought with a 1e-12 violation is not one.
                if f >= fx - IMPROVEMENT * (1.0 + fx.abs()) {
                    break;
                }
                (fx, vx) = (f, v);
            }
            // Same rule across starts: the first (best grid) start wins ties.
            if fx < best.0 - IMPROVEMENT * (1.0 + best.0.abs()) {
                best = (fx, vx);
            }
        }
        Ok(JointOutcome::Optimal(best.1))
    }
}

/// Points per free end of `Ω₀` in the start grid.
const GRID: usize = 65;
/// Phase-I runs (from the least-violating grid points) before declaring
/// the problem infeasible.
const PHASE1_STARTS: usize = 4;
/// Phase-II starts: the best grid points, at least `DIVERSITY_STEPS` grid
/// steps apart in `(a, b)` so that distinct basins are tried.
const PHASE2_STARTS: usize = 8;
/// See `PHASE2_STARTS`.
const DIVERSITY_STEPS: f64 = 4.0;

/// Up to `max` of `sorted` (best first), each at least `spacing` (max-norm
/// in `(a, b)`) from those already taken.
fn diverse(sorted: &[(f64, [f64; 4])], spacing: f64, max: usize) -> Vec<(f64, [f64; 4])> {
    let mut out: Vec<(f64, [f64; 4])> = Vec::new();
    for &(j, v) in sorted {
        if out.len() == max {
            break;
        }
        let far = out
            .iter()
            .all(|(_, w)| (v[A] - w[A]).abs().max((v[B] - w[B]).abs()) >= spacing);
        if far {
            out.push((j, v));
        }
    }
    out
}
/// Relative decrease of `J` that counts as an improvement in phase II.
const IMPROVEMENT: f64 = 1e-12;
/// Runs per phase-II start (each from the previous result).
const MAX_RESTARTS: usize = 6;

/// The exact `(c₁, k_c)` LP for one `Ω₀` (see `JointProblem::best_gains`).
struct GainChoice {
    /// The LP optimum `(v, J)`, if the LP is feasible.
    feasible: Option<([f64; 4], f64)>,
    /// The least-violating design `(v, violation)`.
    least: ([f64; 4], f64),
}

/// How long a COBYLA run may take before it is abandoned (see [`run`]).
/// Normal runs take milliseconds.
const COBYLA_DEADLINE: Duration = Duration::from_secs(20);

/// One joint's nonlinear program in the free variables, owned (so that a
/// COBYLA run can be moved to a watchdog thread). Phase II: the §3.4
/// problem. Phase I: `[free variables, slacks s_j]`, minimise `Σ w_j s_j`
/// subject to `value_j − shift_j + s_j ≥ 0`. Constraints are `≥ 0`.
#[derive(Debug, Clone)]
struct Nlp {
    jp: JointProblem,
    free: Vec<usize>,
    kinds: Vec<ConstraintKind>,
    phase1: bool,
    bounds: Vec<(f64, f64)>,
}

impl Nlp {
    fn new(jp: JointProblem, free: Vec<usize>, phase1: bool) -> Self {
        let kinds = jp.kinds();
        let mut bounds: Vec<(f64, f64)> = free.iter().map(|&k| jp.bound(k)).collect();
        if phase1 {
            let cap = 10.0 * (jp.kv + jp.kb + jp.s.abs() + jp.xd1_bar + 1.0);
            bounds.extend(std::iter::repeat_n((0.0, cap), kinds.len()));
        }
        Self {
            jp,
            free,
            kinds,
            phase1,
            bounds,
        }
    }

    fn nf(&self) -> usize {
        self.free.len()
    }

    /// The free variables of `v`, clamped into the box.
    fn to_free(&self, v: &[f64; 4]) -> Vec<f64> {
        self.free
            .iter()
            .zip(&self.bounds)
            .map(|(&k, &(lo, hi))| v[k].clamp(lo, hi))
            .collect()
    }

    /// The design `[a, b, c₁, k_c]` of `x` (its free part clamped into the
    /// box, fixed entries filled in).
    fn design(&self, x: &[f64]) -> [f64; 4] {
        let x: Vec<f64> = x
            .iter()
            .zip(&self.bounds)
            .map(|(xi, &(lo, hi))| xi.clamp(lo, hi))
            .collect();
        self.jp.full(&self.free, &x)
    }

    /// Phase-I start: the design's free variables and the slacks that make
    /// every elastic constraint hold.
    fn phase1_start(&self, v: &[f64; 4]) -> Vec<f64> {
        let mut x = self.to_free(v);
        let v = self.design(&x);
        for (kind, &(_, cap)) in self.kinds.iter().zip(&self.bounds[self.nf()..]) {
            let viol = (self.jp.shift(*kind) - self.jp.value(*kind, &v, None)).max(0.0);
            x.push(viol.min(cap));
        }
        x
    }

    fn objective(&self, x: &[f64], grad: Option<&mut [f64]>) -> f64 {
        let nf = self.nf();
        if self.phase1 {
            if let Some(g) = grad {
                g[..nf].fill(0.0);
                for (j, kind) in self.kinds.iter().enumerate() {
                    g[nf + j] = kind.phase1_weight();
                }
            }
            return self
                .kinds
                .iter()
                .enumerate()
                .map(|(j, kind)| kind.phase1_weight() * x[nf + j])
                .sum();
        }
        let v = self.jp.full(&self.free, x);
        let mut g4 = [0.0; 4];
        let f = self.jp.objective(&v, Some(&mut g4));
        if let Some(g) = grad {
            for (k, &var) in self.free.iter().enumerate() {
                g[k] = g4[var];
            }
        }
        f
    }

    fn constraint(&self, j: usize, x: &[f64], grad: Option<&mut [f64]>) -> f64 {
        let nf = self.nf();
        let kind = self.kinds[j];
        let v = self.jp.full(&self.free, &x[..nf]);
        let mut g4 = [0.0; 4];
        let mut val = self.jp.value(kind, &v, Some(&mut g4)) - self.jp.shift(kind);
        if self.phase1 {
            val += x[nf + j];
        }
        if let Some(g) = grad {
            g.fill(0.0);
            for (k, &var) in self.free.iter().enumerate() {
                g[k] = g4[var];
            }
            if self.phase1 {
                g[nf + j] = 1.0;
            }
        }
        val
    }

    /// How points are ranked (lower is better, `∞` for unusable): phase I by
    /// the true violation of the design, phase II by `J` among points
    /// feasible within `SOLVER_TOLERANCE`.
    fn score(&self, x: &[f64]) -> f64 {
        if x.len() != self.bounds.len() || !x.iter().all(|xi| xi.is_finite()) {
            return f64::INFINITY;
        }
        let v = self.design(&x[..self.nf()]);
        if self.phase1 {
            self.jp.violation(&v)
        } else if self.jp.is_feasible_within(&v, SOLVER_TOLERANCE) {
            self.jp.objective(&v, None)
        } else {
            f64::INFINITY
        }
    }
}

struct RunOutcome {
    x: Vec<f64>,
    evaluations: usize,
}

/// Runs one solver on `nlp` from `x0` and returns the best point by
/// [`Nlp::score`] among every point the solver evaluated, its returned point
/// and `x0`, whatever the solver's status. This matters: NLopt's SLSQP and
/// COBYLA (which both crates translate) call a point feasible only if every
/// constraint holds *exactly* (tolerance 0, not settable through the
/// crates' API). SLSQP's iterates typically reach active constraints from
/// outside, by ~1e-16, so it may never record them and returns its starting
/// point with `RoundoffLimited`, although it did walk to the optimum.
/// Scoring every evaluated point with our own tolerance recovers the iterate.
///
/// A panic inside a solver becomes [`FeasibilityError::SolverFailed`]. COBYLA
/// runs on a separate thread and is abandoned after [`COBYLA_DEADLINE`]:
/// NLopt's COBYLA can loop forever without evaluating anything (upstream
/// nlopt#118, #370; seen here on phase-I problems, which is why phase I uses
/// SLSQP). An abandoned thread keeps spinning until the process exits; the
/// call returns [`FeasibilityError::SolverFailed`].
fn run(
    solver: Solver,
    nlp: &Nlp,
    x0: &[f64],
    joint: usize,
) -> Result<RunOutcome, FeasibilityError> {
    let failed = |reason: String| FeasibilityError::SolverFailed {
        solver,
        joint,
        reason,
    };
    match solver {
        Solver::Slsqp => catch_unwind(AssertUnwindSafe(|| run_slsqp(nlp, x0)))
            .map_err(|_| failed("the solver panicked".into())),
        Solver::Cobyla => {
            let (tx, rx) = mpsc::channel();
            let (nlp, x0) = (nlp.clone(), x0.to_vec());
            std::thread::Builder::new()
                .name("shri-blf-cobyla".into())
                .spawn(move || {
                    let out = catch_unwind(AssertUnwindSafe(|| run_cobyla(&nlp, &x0)));
                    // The receiver may have given up: nothing to do then.
                    let _ = tx.send(out.ok());
                })
                .map_err(|e| failed(format!("cannot start the solver thread: {e}")))?;
            match rx.recv_timeout(COBYLA_DEADLINE) {
                Ok(Some(out)) => Ok(out),
                Ok(None) | Err(mpsc::RecvTimeoutError::Disconnected) => {
                    Err(failed("the solver panicked".into()))
                }
                Err(mpsc::RecvTimeoutError::Timeout) => Err(failed(format!(
                    "no answer within {COBYLA_DEADLINE:?} (NLopt COBYLA can loop forever in its trust-region LP); try Solver::Slsqp"
                ))),
            }
        }
    }
}

/// Keeps the best-scored point seen.
struct Recorder<'a> {
    nlp: &'a Nlp,
    best: RefCell<(f64, Vec<f64>)>,
    count: Cell<usize>,
}

impl<'a> Recorder<'a> {
    fn new(nlp: &'a Nlp, x0: &[f64]) -> Self {
        Self {
            nlp,
            best: RefCell::new((nlp.score(x0), x0.to_vec())),
            count: Cell::new(0),
        }
    }

    fn record(&self, x: &[f64]) {
        // SLSQP may wander into NaN after a degenerate step: score = ∞.
        let sc = self.nlp.score(x);
        if sc < self.best.borrow().0 {
            *self.best.borrow_mut() = (sc, x.to_vec());
        }
    }

    fn finish(self, returned: &[f64]) -> RunOutcome {
        self.record(returned);
        RunOutcome {
            x: self.best.into_inner().1,
            evaluations: self.count.get(),
        }
    }
}

fn run_slsqp(nlp: &Nlp, x0: &[f64]) -> RunOutcome {
    let rec = Recorder::new(nlp, x0);
    let f = |x: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
        rec.count.set(rec.count.get() + 1);
        rec.record(x);
        nlp.objective(x, g)
    };
    // slsqp wants c(x) ≤ 0.
    let cons: Vec<Box<dyn slsqp::Func<()> + '_>> = (0..nlp.kinds.len())
        .map(|j| {
            Box::new(
                move |x: &[f64], g: Option<&mut [f64]>, _: &mut ()| match g {
                    Some(g) => {
                        let v = nlp.constraint(j, x, Some(&mut *g));
                        g.iter_mut().for_each(|gi| *gi = -*gi);
                        -v
                    }
                    None => -nlp.constraint(j, x, None),
                },
            ) as Box<dyn slsqp::Func<()> + '_>
        })
        .collect();
    let cons_ref: Vec<&dyn slsqp::Func<()>> = cons.iter().map(|c| c.as_ref()).collect();
    let tols = slsqp::StopTols {
        ftol_rel: 1e-15,
        ftol_abs: 1e-15,
        xtol_rel: 1e-13,
        ..slsqp::StopTols::default()
    };
    let x = match slsqp::minimize(f, x0, &nlp.bounds, &cons_ref, (), 2000, Some(tols)) {
        Ok((_, x, _)) | Err((_, x, _)) => x,
    };
    rec.finish(&x)
}

fn run_cobyla(nlp: &Nlp, x0: &[f64]) -> RunOutcome {
    let rec = Recorder::new(nlp, x0);
    let f = |x: &[f64], _: &mut ()| {
        rec.count.set(rec.count.get() + 1);
        rec.record(x);
        nlp.objective(x, None)
    };
    // cobyla wants c(x) ≥ 0.
    let cons: Vec<Box<dyn cobyla::Func<()> + '_>> = (0..nlp.kinds.len())
        .map(|j| {
            Box::new(move |x: &[f64], _: &mut ()| nlp.constraint(j, x, None))
                as Box<dyn cobyla::Func<()> + '_>
        })
        .collect();
    let cons_ref: Vec<&dyn cobyla::Func<()>> = cons.iter().map(|c| c.as_ref()).collect();
    let tols = cobyla::StopTols {
        xtol_abs: vec![1e-11; x0.len()],
        ..cobyla::StopTols::default()
    };
    let x = match cobyla::minimize(
        f,
        x0,
        &nlp.bounds,
        &cons_ref,
        (),
        4_000,
        cobyla::RhoBeg::All(0.1),
        Some(tols),
    ) {
        Ok((_, x, _)) | Err((_, x, _)) => x,
    };
    rec.finish(&x)
}
