//! The global method for one joint (module docs, phases 0–2): the start
//! grid over `Ω₀` with its exact `(c₁, k_c)` LP, phase I (elastic, L1) and
//! phase II with restarts from diverse starts.

use super::joint::{JointOutcome, JointProblem};
use super::solver::{Nlp, run};
use super::{A, B, C1, ConstraintValue, FeasibilityError, KC, Solver};

impl JointProblem {
    /// For a given `Ω₀ = [a, b]`, (3.27) and `c₁ > 0` are linear in
    /// `(c₁, k_c)` and so is `J`: an LP in two variables, solved exactly by
    /// enumerating the intersections of its lines (and the box). The same
    /// vertices hold the exact minimum of the (convex, piecewise-linear)
    /// phase-I violation over the box, returned when the LP is infeasible.
    fn best_gains(&self, a: f64, b: f64) -> GainChoice {
        let (ta, tb) = (shri_core::math::tanh(a), shri_core::math::tanh(b));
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
    pub(super) fn solve(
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
