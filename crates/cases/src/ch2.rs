//! `kind = "tan-blf"`: the chapter-2 controller
//! ([`shri_blf::TanBlfController`]) on a DC-motor arm, with the
//! `[constraints]` table giving the joint intervals ((2.45) or constant
//! laws around a centre; with `[constraints.workspace]`, intersected with
//! intervals derived from workspace geometry, [`crate::workspace`]).
//!
//! Extra trace columns per joint `J`: `lower[J]`, `upper[J]` (the interval),
//! `e1[J]`, `e1_lo[J] = −k_lo`, `e1_hi[J] = k_hi` (the error's bounds),
//! `xi[J] = e₁/k_b`, `tau[J] = K_N I` (joint torque), `dr_hat[J]`,
//! `da_hat[J]`, `tau_d[J]`, `t_d[J]` (the current reference before and after
//! its saturation, A), `v_applied[J]` (the voltage after the plant's limiter);
//! and `w1_norm`, `w2_norm` (Frobenius norms of Ŵ₁, Ŵ₂).

use shri_blf::{BoundLaw, BoundSource, Bounds, Centre, Interval, TanBlfConfig, TanBlfController};
use shri_core::{Controller, ReferenceSource};
use shri_dynamics::Model;
use shri_plant::{Metrics, Probe};
use shri_plot::PlotSpec;

use crate::CaseError;
use crate::figures::{figure, per_joint, with_limits};
use crate::run::{CaseRun, column, max_abs_from, outcome_metrics};
use crate::scenario::{ControllerSpec, JOINT_PLANT, Scenario, Section};
use crate::substeps::Worst;
use crate::system::{self, System};

/// The scenario's controller configuration and `[constraints]` laws,
/// checked against the robot.
///
/// # Errors
/// A table the runner does not read, a wrong size, no motors, constraints
/// without one law per joint around a centre.
pub fn config(
    sc: &Scenario,
    model: &Model,
) -> Result<(TanBlfConfig, Centre, Vec<BoundLaw>), CaseError> {
    let ControllerSpec::TanBlf(cfg) = &sc.controller else {
        return Err(sc.err("not a tan-blf scenario"));
    };
    let mut allowed = JOINT_PLANT.to_vec();
    allowed.push(Section::Constraints);
    sc.only(&allowed)?;
    sc.case.only(&[]).map_err(|e| sc.err(e))?;
    crate::run::controller_sized(sc, cfg.n_joints(), model.nv())?;
    if sc.motors.is_none() {
        return Err(sc.err("the tan-blf controller drives DC motors: [[motors]] is required"));
    }
    let cons = sc
        .constraints
        .as_ref()
        .ok_or_else(|| sc.err("[constraints] is required by the tan-blf controller"))?;
    if cons.velocity_limit.is_some() {
        return Err(sc.err("constraints.velocity_limit: a chapter-3 option"));
    }
    let (Some(centre), Some(laws)) = (cons.centre, cons.laws.clone()) else {
        return Err(sc.err("constraints: give a centre and one law per joint"));
    };
    Ok((cfg.clone(), centre, laws))
}

/// The chapter-2 closed loop (intervals from the laws, or from workspace
/// geometry with `[constraints.workspace]`).
///
/// # Errors
/// As [`config`], the bounds' and the plant's errors.
pub fn system(sc: &Scenario, model: &Model) -> Result<System, CaseError> {
    let (cfg, centre, laws) = config(sc, model)?;
    if sc
        .constraints
        .as_ref()
        .is_some_and(|c| c.workspace.is_some())
    {
        let bounds = crate::workspace::bounds(sc, model)?;
        return system_with(sc, model, &cfg, bounds);
    }
    let bounds = Bounds::new(laws, centre).map_err(|e| sc.err(e))?;
    system_with(sc, model, &cfg, bounds)
}

fn system_with<B: BoundSource + Send + 'static>(
    sc: &Scenario,
    model: &Model,
    cfg: &TanBlfConfig,
    bounds: B,
) -> Result<System, CaseError> {
    let controller = TanBlfController::new(cfg.clone(), bounds).map_err(|e| sc.err(e))?;
    let xi0 = controller.initial_state();
    let plant = system::joint_plant(sc, model, None)?;
    system::joint_system(sc, model, plant, controller, xi0)
}

/// Runs the scenario (see the module docs).
///
/// # Errors
/// An invalid controller or constraints table, or a plant/controller size
/// mismatch, naming the field.
pub fn run(scenario: &Scenario, model: &Model) -> Result<CaseRun, CaseError> {
    let (_, centre, laws) = config(scenario, model)?;
    let bounds = Bounds::new(laws.clone(), centre).map_err(|e| scenario.err(e))?;
    run_with(scenario, model, bounds, &laws)
}

/// Probe columns per joint.
const COLS: usize = 12;

/// Runs the scenario's chapter-2 closed loop with the given joint
/// intervals (e.g. [`shri_blf::workspace::WorkspaceBounds`]); `laws` (one
/// per joint, or empty) only name each joint's `a_o` for the settle-time
/// metrics.
///
/// # Errors
/// As [`run`].
pub fn run_with<B: BoundSource + Clone + Send + 'static>(
    scenario: &Scenario,
    model: &Model,
    bounds: B,
    laws: &[BoundLaw],
) -> Result<CaseRun, CaseError> {
    let n = model.nv();
    let (cfg, _, _) = config(scenario, model)?;
    let sys = system_with(scenario, model, &cfg, bounds.clone())?;
    let safety = sys.safety.clone();
    let sim = sys.simulation()?;
    let names = model.joint_names();
    let unit = |j: usize| {
        if model.joints()[j].joint_type == shri_dynamics::JointType::Prismatic {
            ("m", "N")
        } else {
            ("rad", "N m")
        }
    };
    let mut columns = Vec::new();
    for (j, name) in names.iter().enumerate() {
        let (u, f) = unit(j);
        for (c, unit) in [
            ("lower", u),
            ("upper", u),
            ("e1", u),
            ("e1_lo", u),
            ("e1_hi", u),
            ("xi", "-"),
            ("tau", f),
            ("dr_hat", f),
            ("da_hat", "V"),
            ("tau_d", "A"),
            ("t_d", "A"),
            ("v_applied", "V"),
        ] {
            columns.push((format!("{c}[{name}]"), unit.to_string()));
        }
    }
    columns.push(("w1_norm".into(), "-".into()));
    columns.push(("w2_norm".into(), "-".into()));
    let kn = cfg.torque_constant.clone();
    let limits = voltage_limits(scenario);
    let probe_bounds = bounds.clone();
    let mut intervals = vec![Interval::default(); n];
    // a twin controller re-evaluates the law at each row for its signals
    // (τ_d, T_d); the bounds and ξ come from the same laws
    let mut twin =
        TanBlfController::new(cfg.clone(), bounds.clone()).map_err(|e| scenario.err(e))?;
    let (_, o_w2, o_dr, o_da, w) = twin.state_layout();
    let mut u_tmp = vec![0.0; n];
    let probe: Probe = Box::new(move |t, x, xi, u, r, out| {
        probe_bounds.eval(t, r, &mut intervals);
        let ok = twin.output(t, xi, x, r, &mut u_tmp).is_ok();
        let s = twin.signals();
        for j in 0..n {
            let iv = intervals[j];
            let d = iv.distances(r.pos[j], r.vel[j]);
            let e1 = x[j] - r.pos[j];
            let kb = if e1 >= 0.0 { d.k_hi } else { d.k_lo };
            let o = &mut out[COLS * j..COLS * (j + 1)];
            o[0] = iv.lower;
            o[1] = iv.upper;
            o[2] = e1;
            o[3] = -d.k_lo;
            o[4] = d.k_hi;
            o[5] = e1 / kb;
            o[6] = kn[j] * x[2 * n + j];
            o[7] = xi[o_dr + j];
            o[8] = xi[o_da + j];
            o[9] = if ok { s.tau_d[j] } else { f64::NAN };
            o[10] = if ok { s.t_d[j] } else { f64::NAN };
            o[11] = match limits.get(j).copied().flatten() {
                Some(m) => m * shri_core::math::tanh(u[j] / m),
                None => u[j],
            };
        }
        let norm = |s: &[f64]| s.iter().map(|v| v * v).sum::<f64>().sqrt();
        out[COLS * n] = norm(&xi[..w]);
        out[COLS * n + 1] = norm(&xi[o_w2..o_w2 + w]);
    });
    // |ξ| at every integrator step of the plant, not only at the rows
    let worst = Worst::new(n);
    let (step_bounds, step_reference) = (bounds.clone(), scenario.analytic_reference()?);
    let mut r = shri_core::Reference::new(n);
    let mut step_intervals = vec![Interval::default(); n];
    let monitor = worst.monitor(move |t, x, out| {
        step_reference.eval(t, &mut r);
        step_bounds.eval(t, &r, &mut step_intervals);
        for j in 0..n {
            let d = step_intervals[j].distances(r.pos[j], r.vel[j]);
            let e1 = x[j] - r.pos[j];
            out[j] = e1 / if e1 >= 0.0 { d.k_hi } else { d.k_lo };
        }
    });
    let mut sim = sim.with_probe(columns, probe).with_monitor(monitor);
    let outcome = sim.run();
    let trace = sim.trace().clone();
    let mut metrics = metrics(&trace, model, laws, &outcome);
    worst.fold_into(&mut metrics, "max_abs_xi");
    if let Some(s) = &safety {
        s.insert_into(&mut metrics);
    }
    let figures = figures(scenario, model, &cfg);
    Ok(CaseRun {
        name: scenario.name.clone(),
        trace,
        metrics,
        figures,
        outcome,
    })
}

/// The chapter-2 metrics: constraint margins (`max_abs_xi`, per joint and
/// overall, over the rows and the value that stopped the run, then
/// [`Worst::fold_into`] adds every integrator step; `min_margin_*` in joint
/// units, over the rows), errors (`max_abs_e1_after_2s`; `rms_e1_*` over
/// the rows of a completed run),
/// when the error enters `a_o` for good (`settle_time_*`, (2.45) laws only),
/// adaptive-parameter sizes (`max_weight_norm`, `max_dr_hat`, `max_da_hat`)
/// and efforts (`peak_input` = largest |u| commanded, `peak_torque`).
fn metrics(
    trace: &shri_plant::Trace,
    model: &Model,
    laws: &[BoundLaw],
    outcome: &Result<shri_plant::RunStats, shri_plant::SimError>,
) -> Metrics {
    let mut m = Metrics::default();
    let names = model.joint_names();
    let t = column(trace, "t");
    let reached_2s = t.last().is_some_and(|&t| t >= 2.0);
    outcome_metrics(&mut m, trace, outcome);
    let (mut xi_all, mut e_all, mut u_all, mut tau_all, mut dr, mut da) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (j, name) in names.iter().enumerate() {
        let xi = max_abs_from(trace, &format!("xi[{name}]"), 0.0);
        m.insert(format!("max_abs_xi_{j}"), xi);
        xi_all = xi_all.max(xi);
        let q = column(trace, &format!("q[{name}]"));
        let lo = column(trace, &format!("lower[{name}]"));
        let hi = column(trace, &format!("upper[{name}]"));
        let margin = q
            .iter()
            .zip(lo.iter().zip(&hi))
            .map(|(q, (l, h))| (q - l).min(h - q))
            .fold(f64::INFINITY, f64::min);
        if margin.is_finite() {
            m.insert(format!("min_margin_{j}"), margin);
        }
        // a window the run never reached has no maximum (the metric is
        // left out, and a claim on it is missing, not held)
        if reached_2s {
            let e = max_abs_from(trace, &format!("e1[{name}]"), 2.0);
            m.insert(format!("max_abs_e1_after_2s_{j}"), e);
            e_all = e_all.max(e);
        }
        // the RMS tracking error over the rows, of a completed run only
        if outcome.is_ok() {
            let e1 = column(trace, &format!("e1[{name}]"));
            let ss = e1.iter().map(|e| e * e).sum::<f64>();
            m.insert(format!("rms_e1_{j}"), (ss / e1.len().max(1) as f64).sqrt());
        }
        if let Some(BoundLaw::Relaxed { a_o, .. }) = laws.get(j) {
            // the last time |e₁| ≥ a_o (0 if never)
            let e1 = column(trace, &format!("e1[{name}]"));
            let settle = e1
                .iter()
                .zip(&t)
                .filter(|(e, _)| e.abs() >= *a_o)
                .map(|(_, t)| *t)
                .fold(0.0f64, f64::max);
            m.insert(format!("settle_time_{j}"), settle);
        }
        let u = max_abs_from(trace, &format!("u[{name}]"), 0.0);
        m.insert(format!("peak_input_{j}"), u);
        u_all = u_all.max(u);
        let tau = max_abs_from(trace, &format!("tau[{name}]"), 0.0);
        m.insert(format!("peak_torque_{j}"), tau);
        tau_all = tau_all.max(tau);
        dr = dr.max(max_abs_from(trace, &format!("dr_hat[{name}]"), 0.0));
        da = da.max(max_abs_from(trace, &format!("da_hat[{name}]"), 0.0));
    }
    // the value that stopped the run is part of the constraint metric: the
    // rows before the stop are all inside, the barrier was crossed after
    if let Err(shri_plant::SimError::Control {
        source: shri_core::ControlError::Infeasible { what, value, .. },
        ..
    }) = outcome
        && let Some(j) = what
            .strip_prefix("xi[")
            .and_then(|r| r.split(']').next())
            .and_then(|i| i.parse::<usize>().ok())
    {
        let key = format!("max_abs_xi_{j}");
        let prev = m.get(&key).unwrap_or(0.0);
        m.insert(key, prev.max(value.abs()));
        xi_all = xi_all.max(value.abs());
    }
    m.insert("max_abs_xi", xi_all);
    if reached_2s {
        m.insert("max_abs_e1_after_2s", e_all);
    }
    m.insert("peak_input", u_all);
    m.insert("peak_torque", tau_all);
    m.insert("max_dr_hat", dr);
    m.insert("max_da_hat", da);
    let w1 = max_abs_from(trace, "w1_norm", 0.0);
    let w2 = max_abs_from(trace, "w2_norm", 0.0);
    m.insert("max_w1_norm", w1);
    m.insert("max_w2_norm", w2);
    m.insert("max_weight_norm", w1.max(w2));
    m
}

/// Figures like Figs. 2.4–2.11: per joint the position with its bounds and
/// the error with its bounds; the commanded voltages; the joint torques;
/// the weight norms; the disturbance-bound estimates.
fn figures(scenario: &Scenario, model: &Model, cfg: &TanBlfConfig) -> Vec<(String, PlotSpec)> {
    let names = model.joint_names();
    let s = &scenario.name;
    let mut f = Vec::new();
    for (j, name) in names.iter().enumerate() {
        let u = if model.joints()[j].joint_type == shri_dynamics::JointType::Prismatic {
            "m"
        } else {
            "rad"
        };
        f.push((
            format!("position_{}.png", j + 1),
            figure(
                format!("{s}: q{} with its bounds", j + 1),
                format!("q{} ({u})", j + 1),
                vec![(format!("q[{name}]"), format!("q{}", j + 1))],
                vec![
                    (format!("r[{j}]"), format!("x_d{}", j + 1)),
                    (format!("lower[{name}]"), "lower bound".into()),
                    (format!("upper[{name}]"), "upper bound".into()),
                ],
            ),
        ));
        f.push((
            format!("error_{}.png", j + 1),
            figure(
                format!("{s}: tracking error e1,{} with its bounds", j + 1),
                format!("e1,{} ({u})", j + 1),
                vec![(format!("e1[{name}]"), format!("e1,{}", j + 1))],
                vec![
                    (format!("e1_lo[{name}]"), "−k_lo".into()),
                    (format!("e1_hi[{name}]"), "k_hi".into()),
                ],
            ),
        ));
    }
    f.push((
        "xi.png".into(),
        figure(
            format!("{s}: normalised errors ξ = e1/k_b (k_b = k_hi or k_lo by the sign of e1)"),
            "ξ (-)",
            per_joint(names, "xi", "ξ"),
            vec![],
        )
        .with_limit(1.0, "ξ = ±1 (the bounds)"),
    ));
    let u_max = voltage_limits(scenario);
    let limited = u_max.iter().any(Option::is_some);
    f.push((
        "voltages.png".into(),
        with_limits(
            figure(
                format!("{s}: armature voltages (commanded)"),
                "u (V)",
                per_joint(names, "u", "u"),
                vec![],
            ),
            &u_max,
            "u_M",
            "V",
            "u",
        ),
    ));
    // without a limiter the applied voltages are the commanded ones: no
    // second figure
    if limited {
        let mut v = per_joint(names, "v_applied", "U(u)");
        v.truncate(names.len());
        f.push((
            "voltages_applied.png".into(),
            with_limits(
                figure(
                    format!("{s}: armature voltages after the limiter U(u) = u_M tanh(u/u_M)"),
                    "U(u) (V)",
                    v,
                    vec![],
                ),
                &u_max,
                "u_M",
                "V",
                "U(u)",
            ),
        ));
    }
    let tau_m: Vec<Option<f64>> = match &cfg.current_limit {
        Some(l) => l.iter().map(|v| Some(*v)).collect(),
        None => vec![],
    };
    let current_title = if tau_m.is_empty() {
        format!("{s}: current reference τ_d (no saturation in this case: T_d = τ_d)")
    } else {
        format!("{s}: current reference τ_d before its saturation at ±τ_M")
    };
    f.push((
        "current_reference.png".into(),
        with_limits(
            figure(
                current_title,
                "τ_d (A)",
                per_joint(names, "tau_d", "τ_d"),
                vec![],
            ),
            &tau_m,
            "τ_M",
            "A",
            "τ_d",
        ),
    ));
    f.push((
        "torques.png".into(),
        figure(
            format!("{s}: joint torques K_N I"),
            "τ (N m, N)",
            per_joint(names, "tau", "τ"),
            vec![],
        ),
    ));
    f.push((
        "weights.png".into(),
        figure(
            format!("{s}: norms of the RBF network weights"),
            "|W| (-)",
            vec![
                ("w1_norm".into(), "|W1|".into()),
                ("w2_norm".into(), "|W2|".into()),
            ],
            vec![],
        ),
    ));
    let mut est = per_joint(names, "dr_hat", "Dr_hat ");
    est.extend(per_joint(names, "da_hat", "Da_hat "));
    f.push((
        "estimates.png".into(),
        figure(
            format!("{s}: disturbance-bound estimates"),
            "estimate (N m, V)",
            est,
            vec![],
        ),
    ));
    f
}

/// The §2.4.1 robustness sweep (issue 4): how the runs vary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustnessConfig {
    /// Number of runs.
    pub runs: usize,
    /// Seed of the sweep (run `i` uses `crate::sweep::run_seed(seed, i)`).
    pub seed: u64,
    /// Every disturbance and force expression is multiplied by a factor
    /// drawn uniformly in this range.
    pub disturbance_scale: (f64, f64),
    /// Each link's inertia is scaled by `1 + δ`, `δ` uniform in `±mass_error`
    /// (the controller is model-free, so this changes the plant only).
    pub mass_error: f64,
    /// `q(0)` is drawn with `ξ(0)` uniform in `±xi0_max` of the `t = 0`
    /// interval (inside `Ω_q`).
    pub xi0_max: f64,
}

impl Default for RobustnessConfig {
    fn default() -> Self {
        Self {
            runs: 200,
            seed: 1,
            disturbance_scale: (0.0, 1.5),
            mass_error: 0.2,
            xi0_max: 0.95,
        }
    }
}

/// One run of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustRun {
    /// Its seed.
    pub seed: u64,
    /// The disturbance factor.
    pub disturbance_scale: f64,
    /// The inertia factor per link.
    pub mass_factors: Vec<f64>,
    /// `q(0)`.
    pub q0: Vec<f64>,
    /// Within the thesis's assumptions: the interaction force stays within the
    /// controller's known bound `f̄` (Assumption 2.1), i.e. a factor ≤ 1.
    pub within_assumptions: bool,
    /// Whether the run completed (no barrier crossed, nothing non-finite).
    pub completed: bool,
    /// The largest `|ξ|` recorded.
    pub max_abs_xi: f64,
    /// Why it stopped, if it did.
    pub stop: Option<String>,
}

/// Runs the robustness sweep of a `tan-blf` scenario in parallel.
///
/// # Errors
/// An invalid scenario.
pub fn robustness(
    scenario: &Scenario,
    model: &Model,
    cfg: RobustnessConfig,
    progress: impl Fn(usize) + Sync,
) -> Result<Vec<RobustRun>, CaseError> {
    let (_, centre, laws) = config(scenario, model)?;
    let bounds = Bounds::new(laws, centre).map_err(|e| scenario.err(e))?;
    let n = model.nv();
    // the t = 0 interval around x_d(0)
    let mut r0 = shri_core::Reference::new(n);
    for (i, ch) in scenario.reference.iter().enumerate() {
        let mut p = ch.constant;
        let mut v = 0.0;
        for t in &ch.terms {
            let term = shri_core::Term {
                sine: t.function == "sin",
                amplitude: t.amplitude,
                omega: t.omega,
                phase: t.phase,
                rate: t.rate,
            };
            let d = term.eval(0.0);
            p += d[0];
            v += d[1];
        }
        r0.pos[i] = p;
        r0.vel[i] = v;
    }
    let mut iv = vec![Interval::default(); n];
    bounds.eval(0.0, &r0, &mut iv);
    let results = crate::sweep::monte_carlo(
        cfg.runs,
        cfg.seed,
        |_, seed| -> Result<RobustRun, CaseError> {
            let mut rng = shri_core::rng::SplitMix64::new(seed);
            let scale = rng.range(cfg.disturbance_scale.0, cfg.disturbance_scale.1);
            let mut m = model.clone();
            let mut factors = Vec::with_capacity(n);
            for b in 1..=n {
                let f = 1.0 + rng.range(-cfg.mass_error, cfg.mass_error);
                m.scale_body_inertia(b, f)
                    .map_err(|e| CaseError(e.to_string()))?;
                factors.push(f);
            }
            let mut s = scenario.clone();
            for (j, interval) in iv.iter().enumerate() {
                let x = rng.range(-cfg.xi0_max, cfg.xi0_max);
                let d = interval.distances(r0.pos[j], r0.vel[j]);
                s.initial.q[j] = r0.pos[j] + x * if x >= 0.0 { d.k_hi } else { d.k_lo };
            }
            if let Some(d) = &mut s.disturbance {
                for v in [&mut d.joint, &mut d.force, &mut d.voltage]
                    .into_iter()
                    .flatten()
                {
                    for e in v.iter_mut() {
                        *e = format!("{scale}*({e})");
                    }
                }
            }
            let q0 = s.initial.q.clone();
            let r = run(&s, &m)?;
            Ok(RobustRun {
                seed,
                disturbance_scale: scale,
                mass_factors: factors,
                q0,
                within_assumptions: scale <= 1.0,
                completed: r.outcome.is_ok(),
                max_abs_xi: r.metrics.get("max_abs_xi").unwrap_or(f64::NAN),
                stop: r.outcome.err().map(|e| e.to_string()),
            })
        },
        progress,
    );
    results.into_iter().collect()
}

/// Each motor's voltage limit u_M (`None`: not limited).
fn voltage_limits(scenario: &Scenario) -> Vec<Option<f64>> {
    scenario
        .motors
        .iter()
        .flatten()
        .map(|m| m.voltage_limit)
        .collect()
}

/// The joint intervals of a chapter-2 scenario as its controller sees them
/// (the laws, or the workspace-derived table), to judge a trace by.
///
/// # Errors
/// As [`system()`].
pub fn bound_source(sc: &Scenario, model: &Model) -> Result<Box<dyn BoundSource>, CaseError> {
    let (_, centre, laws) = config(sc, model)?;
    if sc
        .constraints
        .as_ref()
        .is_some_and(|c| c.workspace.is_some())
    {
        return Ok(Box::new(crate::workspace::bounds(sc, model)?));
    }
    Ok(Box::new(Bounds::new(laws, centre).map_err(|e| sc.err(e))?))
}
