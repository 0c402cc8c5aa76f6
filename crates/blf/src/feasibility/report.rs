//! What a check or a solve reports: each constraint of §3.4 by kind
//! ([`ConstraintKind`]) and evaluated at a design point with its margin
//! ([`ConstraintValue`]), and the solution ([`FeasibilityResult`]).

use std::fmt;

use super::{DOMAIN_WEIGHT, DesignPoint, MARGIN_TOLERANCE, Solver};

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

    pub(super) fn phase1_weight(self) -> f64 {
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
