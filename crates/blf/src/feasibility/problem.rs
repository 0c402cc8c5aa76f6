//! Validation of the §3.4 data and the entry points: checking a design,
//! its objective, and solving (globally or from a start), joint by joint.

use super::joint::{JointOutcome, JointProblem};
use super::{
    A, B, C1, ConstraintValue, DesignPoint, FeasibilityError, FeasibilityProblem,
    FeasibilityResult, FixedDesign, KC, Solver, VARIABLE_NAMES,
};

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
    ///
    /// [`ConstraintKind`]: super::ConstraintKind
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
