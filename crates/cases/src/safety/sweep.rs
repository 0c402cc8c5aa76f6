//! The Monte-Carlo classes of a `[safety]` scenario (`shri sim FILE
//! --monte-carlo N`): what the filter's guarantee survives, and what it is
//! not promised to.
//!
//! Each run draws, from its own seed:
//! * a factor per body for the plant's inertia (mass, first moment and
//!   rotational inertia): in `[1, 1 + d]` for the file's design point `d`
//!   (its `plant_inertia_scale`, or 0), or — in a share
//!   [`OUTSIDE_SHARE`] of the runs — in the wide range [`WIDE`];
//! * the initial positions uniformly in the middle 80 % of each joint's
//!   position limits, at rest (a viable start).
//!
//! The run's class is decided by the filter's own stated assumptions, not
//! by the range it was drawn from: [`check_assumptions`] on the drawn
//! plant (authority deliverable, realisation error inside the margins, at
//! [`CHECK_STATES`] seeded states). *Within* when it passes, *outside*
//! when it does not. *Crossed*: a joint outside its position limits at any
//! integrator substep (`max_joint_limit_ratio ≥ 1`), or a run that
//! stopped. The largest ratio of each class is taken over all its runs.

use shri_dynamics::Model;
use shri_plant::Metrics;

use super::check_assumptions;
use crate::CaseError;
use crate::scenario::{InertiaScale, ModeSpec, Scenario, TorqueSaturation};
use crate::sweep::{Sweep, monte_carlo};

/// The share of runs drawn in [`WIDE`].
pub const OUTSIDE_SHARE: f64 = 0.3;
/// The range of the wide inertia draws.
pub const WIDE: (f64, f64) = (0.6, 1.6);
/// States of the per-run assumption check.
pub const CHECK_STATES: usize = 100;

/// One run of a safety sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyRun {
    /// The run's seed.
    pub seed: u64,
    /// Drawn from the wide range.
    pub wide: bool,
    /// The per-run check passed.
    pub within: bool,
    /// Largest `|q − c|/w` over the substeps (stopped runs included).
    pub max_ratio: f64,
    /// The share of samples the filter changed (0 unfiltered).
    pub active: f64,
    /// Why the run stopped, if it did.
    pub stop: Option<String>,
}

impl SafetyRun {
    /// A joint outside its limits at some substep, or a stopped run.
    pub fn crossed(&self) -> bool {
        self.max_ratio >= 1.0 || self.stop.is_some()
    }
}

/// The design point's inertia error of `sc` (its uniform
/// `plant_inertia_scale` above 1, or 0).
fn design_error(sc: &Scenario) -> f64 {
    match &sc.plant_inertia_scale {
        Some(InertiaScale::Uniform(s)) if *s > 1.0 => s - 1.0,
        Some(InertiaScale::PerBody(v)) => v.iter().fold(0.0f64, |m, s| m.max(s - 1.0)),
        _ => 0.0,
    }
}

/// `n` seeded runs of a `[safety]` scenario in the classes of the module
/// docs.
///
/// # Errors
/// An invalid scenario (once, up front), or an assumption check that fails
/// to evaluate.
pub fn safety_sweep(
    scenario: &Scenario,
    model: &Model,
    n: usize,
    seed: u64,
    progress: impl Fn(usize) + Sync,
) -> Result<Sweep, CaseError> {
    crate::build(scenario, model)?;
    let spec = scenario
        .safety
        .clone()
        .ok_or_else(|| scenario.err("a safety sweep needs a [safety] table"))?;
    let ModeSpec::Sampled { period, .. } = scenario.mode else {
        return Err(scenario.err("a safety sweep needs a sampled [mode]"));
    };
    let bounds = super::bounds(scenario, model)?;
    let qd_max: Vec<f64> = model.joints().iter().map(|j| j.limits.velocity).collect();
    let limits = scenario.torque_limit.clone().unwrap_or_default();
    let d = design_error(scenario);
    let nj = model.n_joints();
    let results = monte_carlo(
        n,
        seed,
        |_, run_seed| -> Result<SafetyRun, CaseError> {
            let mut rng = shri_core::rng::SplitMix64::new(run_seed);
            let wide = rng.uniform() < OUTSIDE_SHARE;
            let factors: Vec<f64> = (0..nj)
                .map(|_| {
                    if wide {
                        rng.range(WIDE.0, WIDE.1)
                    } else {
                        rng.range(1.0, 1.0 + d)
                    }
                })
                .collect();
            let mut s = scenario.clone();
            s.plant_inertia_scale = Some(InertiaScale::PerBody(factors));
            for (q, j) in s.initial.q.iter_mut().zip(model.joints()) {
                let (lo, hi) = (j.limits.lower, j.limits.upper);
                if lo.is_finite() && hi.is_finite() {
                    let (c, w) = (0.5 * (lo + hi), 0.4 * (hi - lo));
                    *q = rng.range(c - w, c + w);
                }
            }
            s.initial.qd.iter_mut().for_each(|v| *v = 0.0);
            let truth = crate::system::truth(&s, model)?;
            let check = check_assumptions(
                model,
                &truth,
                &bounds,
                &qd_max,
                &limits,
                scenario.torque_saturation != Some(TorqueSaturation::Clamp),
                &spec,
                period,
                CHECK_STATES,
                rng.next_u64(),
            )?;
            let within = check.authority_slack.iter().all(|s| *s >= 0.0)
                && check
                    .abs_needed
                    .iter()
                    .zip(&spec.absolute_margin)
                    .all(|(need, given)| need <= given);
            let r = crate::run(&s, model)?;
            Ok(SafetyRun {
                seed: run_seed,
                wide,
                within,
                max_ratio: r.metrics.get("max_joint_limit_ratio").unwrap_or(0.0),
                active: r.metrics.get("filter_active_fraction").unwrap_or(0.0),
                stop: r.outcome.err().map(|e| e.to_string()),
            })
        },
        progress,
    );
    let runs: Vec<SafetyRun> = results.into_iter().collect::<Result<_, _>>()?;
    Ok(summarise(scenario, &runs))
}

/// The table and the class metrics of `runs`.
/// The runs' table (`runs.csv`) and the class metrics of a safety sweep.
pub fn summarise(scenario: &Scenario, runs: &[SafetyRun]) -> Sweep {
    let mut csv = String::from(
        "run,seed,wide_draw,within_assumptions,max_joint_limit_ratio,filter_active_fraction,crossed,stop\n",
    );
    for (i, r) in runs.iter().enumerate() {
        csv.push_str(&format!(
            "{i},{},{},{},{},{},{},\"{}\"\n",
            r.seed,
            r.wide as u8,
            r.within as u8,
            r.max_ratio,
            r.active,
            r.crossed() as u8,
            r.stop.as_deref().unwrap_or("").replace('"', "'"),
        ));
    }
    let mut m = Metrics::default();
    let class = |within: bool| runs.iter().filter(move |r| r.within == within);
    for (name, within) in [("within", true), ("outside", false)] {
        m.insert(
            format!("runs_{name}_assumptions"),
            class(within).count() as f64,
        );
        m.insert(
            format!("crossed_{name}_assumptions"),
            class(within).filter(|r| r.crossed()).count() as f64,
        );
        m.insert(
            format!("max_joint_limit_ratio_{name}_assumptions"),
            class(within).map(|r| r.max_ratio).fold(0.0, f64::max),
        );
    }
    m.insert("runs", runs.len() as f64);
    m.insert(
        "runs_drawn_wide",
        runs.iter().filter(|r| r.wide).count() as f64,
    );
    m.insert(
        "mean_filter_active_fraction",
        runs.iter().map(|r| r.active).sum::<f64>() / runs.len().max(1) as f64,
    );
    let line = format!(
        "{}: {} runs, {} within the filter's assumptions ({} crossed), {} outside ({} crossed)",
        scenario.name,
        runs.len(),
        m.get("runs_within_assumptions").unwrap_or(0.0),
        m.get("crossed_within_assumptions").unwrap_or(0.0),
        m.get("runs_outside_assumptions").unwrap_or(0.0),
        m.get("crossed_outside_assumptions").unwrap_or(0.0),
    );
    Sweep {
        csv,
        summary: m,
        line,
    }
}
