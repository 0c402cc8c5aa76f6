//! The data of the §3.4 problem ([`FeasibilityProblem`], with the design
//! variables a caller may fix, [`FixedDesign`]) and a value of the design
//! vector (3.30) ([`DesignPoint`]).

use super::{A, B, C1, KC};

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
    pub(super) fn get(&self, var: usize) -> Option<&Vec<f64>> {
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

    pub(super) fn joint(&self, i: usize) -> [f64; 4] {
        [self.a[i], self.b[i], self.c1[i], self.kc[i]]
    }

    pub(super) fn from_joints(joints: &[[f64; 4]]) -> Self {
        Self {
            a: joints.iter().map(|v| v[A]).collect(),
            b: joints.iter().map(|v| v[B]).collect(),
            c1: joints.iter().map(|v| v[C1]).collect(),
            kc: joints.iter().map(|v| v[KC]).collect(),
        }
    }
}
