//! The Monte-Carlo classes of a `[safety]` scenario (`shri sim FILE
//! --monte-carlo N`): what the filter's guarantee survives, and what it is
//! not promised to.
//!
//! Each run draws, from its own seed:
//! * a factor per body for the plant's inertia (mass, first moment and
//!   rotational inertia): in `[1, 1 + d]` for the file's design point `d`
//!   (its `plant_inertia_scale`, or 0), or — in a share
//!   [`OUTSIDE_SHARE`] of the runs — in the wide range [`WIDE`];
//! * with `[disturbance]`, a factor on all its expressions: in `[0, 1]`,
//!   or in [`DISTURBANCE_WIDE`] for the wide runs;
//! * the initial positions uniformly in the middle 80 % of each joint's
//!   bounds at `t = 0` (the URDF limits, or the `[constraints]` laws
//!   around `x_d(0)`, drawn again while the filter refuses the start), at
//!   rest (a viable start).
//!
//! The run's class is decided by the filter's own stated assumptions, not
//! by the range it was drawn from, on the drawn plant at [`CHECK_STATES`]
//! seeded states of the box the bounds sweep: [`check_assumptions`]
//! (authority deliverable, the model error's share of the margin), plus
//! the joint-torque disturbances' share ([`super::disturbance_margin`]) —
//! together inside `abs` — and, with motors, the voltage disturbance's
//! current error with the model's drift over a period
//! ([`super::model_drift_margin`]) inside `current_margin`, and the voltage
//! authority of the slew ([`super::motor_authority_slack`], the model's,
//! for every run).
//! With `estimate = "time-delay"` (motors only) the margins cover the
//! estimates' change instead, and the checks are those of the estimate:
//! the residual's change over 1.5 periods for the run's disturbances
//! ([`super::residual_change_margin`]), plus, when the plant is not the
//! model, `2 abs_m + rel·(A + change)` (the model error the estimate
//! carries from one period into the next) inside `abs`; `d_a`'s change over
//! two periods with the model's drift inside `current_margin`; and the
//! voltage authority with the compensated currents and voltages
//! ([`super::motor_authority_slack_compensating`]).
//! *Within* when all pass, *outside* when one does not. *Crossed*: a joint
//! outside its bounds at any integrator substep (`max_joint_limit_ratio`
//! or, for laws, `max_abs_xi` ≥ 1), or a run that stopped. The largest
//! ratio of each class is taken over all its runs.

use shri_dynamics::Model;
use shri_plant::Metrics;

use shri_blf::{JointBounds, PositionBound, VelocityBound};

use super::{BoundPlan, check_assumptions};
use crate::CaseError;
use crate::scenario::{InertiaScale, ModeSpec, Scenario, TorqueSaturation};
use crate::sweep::{Sweep, monte_carlo};

/// The share of runs drawn in [`WIDE`].
pub const OUTSIDE_SHARE: f64 = 0.3;
/// The range of the wide inertia draws.
pub const WIDE: (f64, f64) = (0.6, 1.6);
/// States of the per-run assumption check.
pub const CHECK_STATES: usize = 100;
/// The range of the wide draws of the disturbance amplitudes (times the
/// file's); the narrow draws are in `[0, 1]`.
pub const DISTURBANCE_WIDE: (f64, f64) = (1.0, 20.0);
/// Times of the run at which the disturbance bound of a state is sampled.
const DISTURBANCE_TIMES: usize = 16;

/// A viable start: positions uniformly in the middle 80 % of each joint's
/// bounds at `t = 0` (the URDF limits, or the laws around `x_d(0)`), at
/// rest. With time-varying laws a start that cannot stop is drawn again
/// (up to 50 times, then the file's own start).
fn draw_start(
    s: &mut Scenario,
    model: &Model,
    plan: &BoundPlan,
    rng: &mut shri_core::rng::SplitMix64,
) {
    let file_q = s.initial.q.clone();
    s.initial.qd.iter_mut().for_each(|v| *v = 0.0);
    match plan {
        BoundPlan::Fixed(_) => {
            for (q, j) in s.initial.q.iter_mut().zip(model.joints()) {
                let (lo, hi) = (j.limits.lower, j.limits.upper);
                if lo.is_finite() && hi.is_finite() {
                    let (c, w) = (0.5 * (lo + hi), 0.4 * (hi - lo));
                    *q = rng.range(c - w, c + w);
                }
            }
        }
        BoundPlan::Laws { laws, centre, .. } => {
            let x0: Vec<f64> = match s.analytic_reference() {
                Ok(r) => r
                    .channels
                    .iter()
                    .map(|(c, t)| c + t.iter().map(|t| t.eval(0.0)[0]).sum::<f64>())
                    .collect(),
                Err(_) => return,
            };
            for _ in 0..50 {
                for (i, law) in laws.iter().enumerate() {
                    let (lo, hi, _, _) = law.offsets(0.0);
                    let c = if *centre == shri_blf::Centre::Zero {
                        0.0
                    } else {
                        x0[i]
                    };
                    let (m, w) = (c + 0.5 * (lo + hi), 0.4 * (hi - lo));
                    s.initial.q[i] = rng.range(m - w, m + w);
                }
                if crate::build(s, model).is_ok() {
                    return;
                }
            }
            s.initial.q = file_q;
        }
    }
}

/// The run's `[disturbance]` expressions, parsed: joint torques, forces
/// (as joint torques) and motor voltages (empty where absent).
struct Expressions {
    joint: Vec<crate::expr::Expr>,
    force: Vec<crate::expr::Expr>,
    voltage: Vec<crate::expr::Expr>,
}

impl Expressions {
    fn of(s: &Scenario) -> Result<Self, CaseError> {
        let parse = |v: Option<&Vec<String>>| -> Result<Vec<crate::expr::Expr>, CaseError> {
            v.into_iter()
                .flatten()
                .map(|e| {
                    crate::expr::Expr::parse(e).map_err(|e| s.err(format!("disturbance: {e}")))
                })
                .collect()
        };
        let d = s.disturbance.as_ref();
        Ok(Self {
            joint: parse(d.and_then(|d| d.joint.as_ref()))?,
            force: parse(d.and_then(|d| d.force.as_ref()))?,
            voltage: parse(d.and_then(|d| d.voltage.as_ref()))?,
        })
    }
}

/// The value of `v[j]` at `(t, q, q̇)` (0 where there is none).
fn at(v: &[crate::expr::Expr], j: usize, t: f64, q: &[f64], qd: &[f64]) -> f64 {
    v.get(j).map_or(0.0, |e| e.eval(t, q, qd))
}

/// [`DISTURBANCE_TIMES`] times spread over the run.
fn sample_times(s: &Scenario) -> Vec<f64> {
    (0..DISTURBANCE_TIMES)
        .map(|k| s.duration * k as f64 / (DISTURBANCE_TIMES - 1) as f64)
        .collect()
}

/// Per motor, the current's torque error at a period's end per volt of
/// voltage error, `K_N (1 − e^{−T/τₑ}) / R` (empty without motors).
fn current_gain(s: &Scenario, period: f64) -> Vec<f64> {
    s.motors
        .iter()
        .flatten()
        .map(|m| {
            let e = (-period * m.resistance / m.inductance).exp();
            m.torque_constant * (1.0 - e) / m.resistance
        })
        .collect()
}

/// The disturbances' shares of the realisation error of the run `s` on its
/// plant `truth` ([`super::disturbance_margin`]), sampled over
/// [`DISTURBANCE_TIMES`] times of the run at each state: the joint
/// torques' (`|d_r| + |f|`), for `absolute_margin`, and, with motors, the
/// voltage disturbance's current error over one period
/// (`K_N |d_a| (1 − e^{−T/τₑ}) / R`), for `current_margin`. Zeros without
/// `[disturbance]`.
fn disturbance_need(
    s: &Scenario,
    truth: &Model,
    q_box: &[(f64, f64)],
    qd_max: &[f64],
    period: f64,
    seed: u64,
) -> Result<(Vec<f64>, Vec<f64>), CaseError> {
    let n = truth.nv();
    if s.disturbance.is_none() {
        return Ok((vec![0.0; n], vec![0.0; n]));
    }
    let Expressions {
        joint,
        force,
        voltage,
    } = Expressions::of(s)?;
    let gain = current_gain(s, period);
    let times = sample_times(s);
    let e =
        |v: &[crate::expr::Expr], j: usize, t: f64, q: &[f64], qd: &[f64]| at(v, j, t, q, qd).abs();
    // per joint, the largest |…| over the sampled times
    let largest = |f: &dyn Fn(usize, f64) -> f64| -> Vec<f64> {
        (0..n)
            .map(|j| times.iter().map(|&t| f(j, t)).fold(0.0, f64::max))
            .collect()
    };
    let torque =
        |q: &[f64], qd: &[f64]| largest(&|j, t| e(&joint, j, t, q, qd) + e(&force, j, t, q, qd));
    let current = |q: &[f64], qd: &[f64]| {
        largest(&|j, t| gain.get(j).copied().unwrap_or(0.0) * e(&voltage, j, t, q, qd))
    };
    Ok((
        super::disturbance_margin(truth, q_box, qd_max, &torque, CHECK_STATES, seed)?,
        super::disturbance_margin(truth, q_box, qd_max, &current, CHECK_STATES, seed)?,
    ))
}

/// With `estimate = "time-delay"`, what the run `s` on its plant `truth`
/// needs ([`super::residual_change_margin`]): per joint, the joint-torque
/// disturbances' residual change over 1.5 periods (for `absolute_margin`),
/// the voltage disturbance's change over two periods as the current's
/// error at a period's end (for `current_margin`, besides the model's
/// drift), and the bounds the compensated currents and voltages must also
/// deliver (`|d_r| + |f|` per state, N m, and `|d_a|`, V), all over
/// [`DISTURBANCE_TIMES`] times of the run.
#[allow(clippy::type_complexity)]
fn estimated_need(
    s: &Scenario,
    truth: &Model,
    q_box: &[(f64, f64)],
    qd_max: &[f64],
    accel: &[f64],
    period: f64,
    seed: u64,
) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>), CaseError> {
    let n = truth.nv();
    if s.disturbance.is_none() {
        return Ok((vec![0.0; n], vec![0.0; n], vec![0.0; n]));
    }
    let Expressions {
        joint,
        force,
        voltage,
    } = Expressions::of(s)?;
    let value = |t: f64, q: &[f64], qd: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|j| at(&joint, j, t, q, qd) + at(&force, j, t, q, qd))
            .collect()
    };
    let change = super::residual_change_margin(
        truth,
        q_box,
        qd_max,
        &value,
        accel,
        period,
        s.duration,
        CHECK_STATES,
        seed,
    )?;
    let times = sample_times(s);
    let gain = current_gain(s, period);
    // d_a's change over two periods as a current error, and its size, at
    // the box's centre (d_a of §2.4 is a function of time)
    let centre: Vec<f64> = q_box.iter().map(|(lo, hi)| 0.5 * (lo + hi)).collect();
    let still = vec![0.0; n];
    let mut da_size = vec![0.0f64; n];
    let mut da_change = vec![0.0f64; n];
    for &t in &times {
        for j in 0..n {
            let v0 = at(&voltage, j, t, &centre, &still);
            let v1 = at(&voltage, j, t + 2.0 * period, &centre, &still);
            da_size[j] = da_size[j].max(v0.abs());
            da_change[j] = da_change[j].max(gain.get(j).copied().unwrap_or(0.0) * (v1 - v0).abs());
        }
    }
    let current = |_: &[f64], _: &[f64]| da_change.clone();
    let current = super::disturbance_margin(truth, q_box, qd_max, &current, CHECK_STATES, seed)?;
    Ok((change, current, da_size))
}

/// The bound `|d_r| + |f|` per joint of the run `s` at a state, over
/// [`DISTURBANCE_TIMES`] times (zeros without `[disturbance]`).
fn disturbance_bound(
    s: &Scenario,
    n: usize,
) -> Result<impl Fn(&[f64], &[f64]) -> Vec<f64> + use<>, CaseError> {
    let Expressions { joint, force, .. } = Expressions::of(s)?;
    let times = sample_times(s);
    Ok(move |q: &[f64], qd: &[f64]| {
        (0..n)
            .map(|j| {
                times
                    .iter()
                    .map(|&t| {
                        joint.get(j).map_or(0.0, |e| e.eval(t, q, qd).abs())
                            + force.get(j).map_or(0.0, |e| e.eval(t, q, qd).abs())
                    })
                    .fold(0.0, f64::max)
            })
            .collect()
    })
}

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
    /// Samples where the filter found no admissible command (an assumption
    /// failed in the loop).
    pub not_viable: f64,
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
    let plan = super::plan(scenario, model)?;
    let nj = model.nv();
    // the [safety] numbers are read here even when the file runs unfiltered
    crate::system::sized(scenario, "safety.authority", &spec.authority, nj)?;
    crate::system::sized(
        scenario,
        "safety.absolute_margin",
        &spec.absolute_margin,
        nj,
    )?;
    let current_margin = spec.current_margin.clone().unwrap_or_else(|| vec![0.0; nj]);
    crate::system::sized(scenario, "safety.current_margin", &current_margin, nj)?;
    if scenario.motors.is_some() {
        let slew = spec
            .slew
            .as_deref()
            .ok_or_else(|| scenario.err("safety.slew: needed with [[motors]]"))?;
        crate::system::sized(scenario, "safety.slew", slew, nj)?;
    }
    let urdf_qd: Vec<f64> = model.joints().iter().map(|j| j.limits.velocity).collect();
    let (q_box, qd_max) = match &plan {
        BoundPlan::Fixed(b) => (
            b.iter()
                .map(|b| {
                    b.position
                        .map_or((-std::f64::consts::PI, std::f64::consts::PI), |p| {
                            (p.lower, p.upper)
                        })
                })
                .collect::<Vec<_>>(),
            urdf_qd.clone(),
        ),
        BoundPlan::Laws { velocity, .. } => (
            super::plan_box(scenario, &plan, nj)?,
            velocity.clone().unwrap_or_else(|| urdf_qd.clone()),
        ),
    };
    // the states the per-run checks sample: the box, the speeds
    let check_bounds: Vec<JointBounds> = match &plan {
        BoundPlan::Fixed(b) => b.clone(),
        BoundPlan::Laws { .. } => q_box
            .iter()
            .zip(&qd_max)
            .map(|(&(lo, hi), &v)| JointBounds {
                position: Some(PositionBound::constant(lo, hi)),
                velocity: v.is_finite().then(|| VelocityBound::constant(-v, v)),
            })
            .collect(),
    };
    let ratio_key = match plan {
        BoundPlan::Fixed(_) => "max_joint_limit_ratio",
        BoundPlan::Laws { .. } => "max_abs_xi",
    };
    // the motors' voltage authority: the model's, the same for every run
    let motors_ok = match crate::system::filter_motors(scenario) {
        None => true,
        Some(motors) => super::motor_authority_slack(
            model,
            &motors,
            &spec.authority,
            spec.slew.as_deref().unwrap_or(&[]),
            period,
            &q_box,
            &qd_max,
            4 * CHECK_STATES,
            seed,
        )?
        .iter()
        .all(|s| *s >= 0.0),
    };
    // with motors, the model's drift over a period: part of what the current
    // margin covers, the same for every run
    let drift = if scenario.motors.is_some() {
        super::model_drift_margin(
            model,
            &spec.authority,
            period,
            &q_box,
            &qd_max,
            4 * CHECK_STATES,
            seed,
        )?
    } else {
        vec![0.0; nj]
    };
    let limits = scenario.torque_limit.clone().unwrap_or_default();
    let d = design_error(scenario);
    // the largest acceleration the loop realises, for the residual's change
    let accel: Vec<f64> = (0..nj)
        .map(|j| {
            spec.authority[j] * (1.0 + spec.relative_margin)
                + spec.absolute_margin[j]
                + current_margin[j]
        })
        .collect();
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
            // the disturbances at a drawn share of the file's amplitudes
            if let Some(dist) = &mut s.disturbance {
                let k = if wide {
                    rng.range(DISTURBANCE_WIDE.0, DISTURBANCE_WIDE.1)
                } else {
                    rng.uniform()
                };
                for e in [&mut dist.joint, &mut dist.force, &mut dist.voltage]
                    .into_iter()
                    .flatten()
                    .flatten()
                {
                    *e = format!("({k})*({e})");
                }
            }
            draw_start(&mut s, model, &plan, &mut rng);
            let truth = crate::system::truth(&s, model)?;
            let check = check_assumptions(
                model,
                &truth,
                &check_bounds,
                &qd_max,
                &limits,
                scenario.torque_saturation != Some(TorqueSaturation::Clamp),
                &spec,
                period,
                CHECK_STATES,
                rng.next_u64(),
            )?;
            let within = if spec.estimate == super::Estimate::TimeDelay {
                let exact = s.plant_inertia_scale.as_ref().is_some_and(|f| match f {
                    InertiaScale::PerBody(v) => v.iter().all(|f| *f == 1.0),
                    InertiaScale::Uniform(f) => *f == 1.0,
                });
                let (change, current, da) =
                    estimated_need(&s, &truth, &q_box, &qd_max, &accel, period, rng.next_u64())?;
                // the compensated currents and voltages within the motors' reach
                let torque_bound = disturbance_bound(&s, nj)?;
                let slack_ok = match crate::system::filter_motors(scenario) {
                    None => {
                        return Err(scenario.err(
                            "a safety sweep on the time-delay estimate needs [[motors]]: the compensated torques' authority check is written for motors only",
                        ));
                    }
                    Some(motors) => super::motor_authority_slack_compensating(
                        model,
                        &motors,
                        &spec.authority,
                        spec.slew.as_deref().unwrap_or(&[]),
                        period,
                        (&q_box, &qd_max),
                        &torque_bound,
                        &da,
                        CHECK_STATES,
                        run_seed,
                    )?
                    .iter()
                    .all(|s| *s >= 0.0),
                };
                // with model error the estimate carries the last period's
                // C a′ into the next: |C a + c| ≤ rel|a| + abs_m for both
                // periods, and C acts on the estimate's change too (at most
                // rel times it), so abs must cover 2 abs_m + rel·A +
                // rel·change besides the change (none when the plant is the
                // model)
                slack_ok
                    && check.authority_slack.iter().all(|s| *s >= 0.0)
                    && (0..nj).all(|j| {
                        let model_part = if exact {
                            0.0
                        } else {
                            2.0 * check.abs_needed[j]
                                + spec.relative_margin * (spec.authority[j] + change[j])
                        };
                        model_part + change[j] <= spec.absolute_margin[j]
                            && current[j] + drift[j] <= current_margin[j]
                    })
            } else {
                let (torque, current) =
                    disturbance_need(&s, &truth, &q_box, &qd_max, period, rng.next_u64())?;
                motors_ok
                    && check.authority_slack.iter().all(|s| *s >= 0.0)
                    && check
                        .abs_needed
                        .iter()
                        .zip(&torque)
                        .zip(&spec.absolute_margin)
                        .all(|((need, dist), given)| need + dist <= *given)
                    && current
                        .iter()
                        .zip(&drift)
                        .zip(&current_margin)
                        .all(|((need, drift), given)| need + drift <= *given)
            };
            let r = crate::run(&s, model)?;
            Ok(SafetyRun {
                seed: run_seed,
                wide,
                within,
                max_ratio: r.metrics.get(ratio_key).unwrap_or(0.0),
                active: r.metrics.get("filter_active_fraction").unwrap_or(0.0),
                not_viable: r.metrics.get("filter_not_viable").unwrap_or(0.0),
                stop: r.outcome.err().map(|e| e.to_string()),
            })
        },
        progress,
    );
    let runs: Vec<SafetyRun> = results.into_iter().collect::<Result<_, _>>()?;
    Ok(summarise(scenario, ratio_key, &runs))
}

/// The table and the class metrics of `runs`.
/// The runs' table (`runs.csv`) and the class metrics of a safety sweep.
pub fn summarise(scenario: &Scenario, ratio_key: &str, runs: &[SafetyRun]) -> Sweep {
    let mut csv = format!(
        "run,seed,wide_draw,within_assumptions,{ratio_key},filter_active_fraction,filter_not_viable,crossed,stop\n",
    );
    for (i, r) in runs.iter().enumerate() {
        csv.push_str(&format!(
            "{i},{},{},{},{},{},{},{},\"{}\"\n",
            r.seed,
            r.wide as u8,
            r.within as u8,
            r.max_ratio,
            r.active,
            r.not_viable,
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
            format!("{ratio_key}_{name}_assumptions"),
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
