//! The solvers (SLSQP and COBYLA) on one joint's nonlinear program: the
//! program in the free variables ([`Nlp`]), and the runs that keep the best
//! point any solver evaluated, catch panics and abandon a hung COBYLA.

use std::cell::{Cell, RefCell};
use std::fmt;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::mpsc;
use std::time::Duration;

use super::joint::JointProblem;
use super::{ConstraintKind, FeasibilityError, SOLVER_TOLERANCE};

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

/// How long a COBYLA run may take before it is abandoned (see [`run`]).
/// Normal runs take milliseconds.
const COBYLA_DEADLINE: Duration = Duration::from_secs(20);

/// One joint's nonlinear program in the free variables, owned (so that a
/// COBYLA run can be moved to a watchdog thread). Phase II: the §3.4
/// problem. Phase I: `[free variables, slacks s_j]`, minimise `Σ w_j s_j`
/// subject to `value_j − shift_j + s_j ≥ 0`. Constraints are `≥ 0`.
#[derive(Debug, Clone)]
pub(super) struct Nlp {
    jp: JointProblem,
    free: Vec<usize>,
    kinds: Vec<ConstraintKind>,
    phase1: bool,
    bounds: Vec<(f64, f64)>,
}

impl Nlp {
    pub(super) fn new(jp: JointProblem, free: Vec<usize>, phase1: bool) -> Self {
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
    pub(super) fn to_free(&self, v: &[f64; 4]) -> Vec<f64> {
        self.free
            .iter()
            .zip(&self.bounds)
            .map(|(&k, &(lo, hi))| v[k].clamp(lo, hi))
            .collect()
    }

    /// The design `[a, b, c₁, k_c]` of `x` (its free part clamped into the
    /// box, fixed entries filled in).
    pub(super) fn design(&self, x: &[f64]) -> [f64; 4] {
        let x: Vec<f64> = x
            .iter()
            .zip(&self.bounds)
            .map(|(xi, &(lo, hi))| xi.clamp(lo, hi))
            .collect();
        self.jp.full(&self.free, &x)
    }

    /// Phase-I start: the design's free variables and the slacks that make
    /// every elastic constraint hold.
    pub(super) fn phase1_start(&self, v: &[f64; 4]) -> Vec<f64> {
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

pub(super) struct RunOutcome {
    pub(super) x: Vec<f64>,
    pub(super) evaluations: usize,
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
pub(super) fn run(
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
