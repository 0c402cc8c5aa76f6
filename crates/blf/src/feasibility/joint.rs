//! One joint's problem (the §3.4 problem is separable over joints): its
//! constraints and their gradients, the objective, the box and the phase-I
//! violation.

use super::{A, B, C1, ConstraintKind, ConstraintValue, KC, MARGIN_TOLERANCE};

/// One joint's data (the problem is separable over joints).
#[derive(Debug, Clone, Copy)]
pub(super) struct JointProblem {
    pub(super) kv: f64,
    pub(super) xd1_bar: f64,
    pub(super) kb: f64,
    /// `q̇_i(0) − ẋ_di(0)`: `z_i(0) = s + c_1i tanh(e_i(0))`.
    pub(super) s: f64,
    pub(super) e0: Option<f64>,
    pub(super) gamma1: f64,
    pub(super) gamma2: f64,
    pub(super) delta: f64,
    pub(super) fixed: [Option<f64>; 4],
}

pub(super) enum JointOutcome {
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
    pub(super) fn kinds(&self) -> Vec<ConstraintKind> {
        let mut k = BASE_KINDS.to_vec();
        if self.e0.is_some() {
            k.push(ConstraintKind::InitialErrorLower);
            k.push(ConstraintKind::InitialErrorUpper);
        }
        k
    }

    /// The left-hand side of `kind` at `v = [a, b, c₁, k_c]` and its
    /// gradient (see [`ConstraintKind`] for the equations).
    pub(super) fn value(
        &self,
        kind: ConstraintKind,
        v: &[f64; 4],
        grad: Option<&mut [f64; 4]>,
    ) -> f64 {
        let [a, b, c1, kc] = *v;
        let (val, g) = match kind {
            // (3.27): k_v − (c₁ + x̄_d1) − k_c
            ConstraintKind::VelocityBound => {
                (self.kv - (c1 + self.xd1_bar) - kc, [0.0, 0.0, -1.0, -1.0])
            }
            // (3.27): k_c − z(0)|_{e=b}, z(0) = s + c₁ tanh e
            ConstraintKind::ZBarrierUpper => {
                let t = shri_core::math::tanh(b);
                (kc - (self.s + c1 * t), [0.0, -c1 * (1.0 - t * t), -t, 1.0])
            }
            // (3.27): k_c + z(0)|_{e=a}
            ConstraintKind::ZBarrierLower => {
                let t = shri_core::math::tanh(a);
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

    pub(super) fn shift(&self, kind: ConstraintKind) -> f64 {
        if kind.is_strict() { self.delta } else { 0.0 }
    }

    /// The joint's share of `J(𝔗)` (§3.4) and its gradient.
    pub(super) fn objective(&self, v: &[f64; 4], grad: Option<&mut [f64; 4]>) -> f64 {
        if let Some(g) = grad {
            *g = [1.0, -1.0, -self.gamma1, -self.gamma2];
        }
        -(self.gamma1 * v[C1] + self.gamma2 * v[KC] + (v[B] - v[A]))
    }

    /// `Z_i = max over [a, b] of |z_i(0)|` (Theorem 3.1).
    pub(super) fn z_max(&self, v: &[f64; 4]) -> f64 {
        let za = self.s + v[C1] * shri_core::math::tanh(v[A]);
        let zb = self.s + v[C1] * shri_core::math::tanh(v[B]);
        za.abs().max(zb.abs())
    }

    pub(super) fn evaluate(&self, joint: usize, v: &[f64; 4]) -> Vec<ConstraintValue> {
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

    pub(super) fn free(&self) -> Vec<usize> {
        (0..4).filter(|&k| self.fixed[k].is_none()).collect()
    }

    /// Box for the free variables: `a, b ∈ [−k_b, k_b]` (§3.4),
    /// `c₁ ∈ [0, k_v]` (3.27 implies `c₁ < k_v`), `k_c ∈ [0, k_v + |s|]`
    /// (wide enough for phase I to trade violations).
    pub(super) fn bound(&self, var: usize) -> (f64, f64) {
        match var {
            A | B => (-self.kb, self.kb),
            C1 => (0.0, self.kv),
            _ => (0.0, self.kv + self.s.abs()),
        }
    }

    pub(super) fn full(&self, free: &[usize], x: &[f64]) -> [f64; 4] {
        let mut v = self.fixed.map(|f| f.unwrap_or(0.0));
        for (k, &var) in free.iter().enumerate() {
            v[var] = x[k];
        }
        v
    }

    /// The phase-I measure: `Σ_j w_j max(0, −margin_j)` at `v`.
    pub(super) fn violation(&self, v: &[f64; 4]) -> f64 {
        if !v.iter().all(|x| x.is_finite()) {
            return f64::INFINITY;
        }
        self.kinds()
            .into_iter()
            .map(|k| k.phase1_weight() * (self.shift(k) - self.value(k, v, None)).max(0.0))
            .sum()
    }

    pub(super) fn is_feasible(&self, v: &[f64; 4]) -> bool {
        self.is_feasible_within(v, MARGIN_TOLERANCE)
    }

    pub(super) fn is_feasible_within(&self, v: &[f64; 4], tol: f64) -> bool {
        self.kinds()
            .into_iter()
            .all(|k| self.value(k, v, None) - self.shift(k) >= -tol)
    }

    /// The range of `c₁` (`k_c` for `var = KC`): the box, or the fixed value.
    pub(super) fn range(&self, var: usize) -> (f64, f64) {
        match self.fixed[var] {
            Some(f) => (f, f),
            None => self.bound(var),
        }
    }
}
