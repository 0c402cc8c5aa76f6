//! `kind = "sec-blf"`: the chapter-3 controller
//! ([`shri_blf::SecBlfController`]) on a torque-driven arm. An optional
//! `[constraints]` table gives time-varying bounds on the velocity error `z`
//! ((3.34), `centre = "zero"`); without one the controller uses its constant
//! `k_c`. `velocity_limit` (the `k_v` of §3.6.1) is what `max_velocity_ratio`
//! is measured against. `[feasibility]`, if present, is the §3.4 design
//! check of the controller's `c₁`, `k_c` (read by `shri feasibility`).
//! `[case] compare_barrier` runs the scenario again with the other barrier
//! (§3.6.3).
//!
//! Extra trace columns per joint `J`: `e[J]`, `z[J]`, `alpha[J]`,
//! `z_lo[J]`, `z_hi[J]` (the bounds on z), `v_lo[J]`, `v_hi[J]` (the
//! velocity bounds they imply, `α + z bounds`, or `±k_v`), `z_ratio[J]`,
//! `barrier[J]` (the barrier term of the control), `f_hat[J]`; and `w_norm`.

use shri_blf::{Acceleration, BoundLaw, Bounds, Centre, SecBlfConfig, SecBlfController};
use shri_core::Controller;
use shri_dynamics::{Data, Model, crba};
use shri_plant::{Metrics, Probe};
use shri_plot::PlotSpec;

use crate::CaseError;
use crate::figures::{figure, per_joint, with_limits};
use crate::run::{CaseRun, column, max_abs_from, outcome_metrics};
use crate::scenario::{ControllerSpec, JOINT_PLANT, Scenario, Section};
use crate::substeps::Worst;
use crate::system::{self, System};

/// The `[constraints]` of a chapter-3 scenario.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Ch3Constraints {
    /// The velocity limit `k_v` per joint (§3.6.1: 3 rad/s), for the report.
    pub velocity_limit: Option<Vec<f64>>,
    /// Time-varying bounds on `z` ((3.34), centre `zero`); none: constant `k_c`.
    pub centre: Option<Centre>,
    /// One law per joint, with `centre`.
    pub laws: Option<Vec<BoundLaw>>,
}

/// `M(q)` from the model, for the inertia-weighted option.
fn inertia_fn(model: &Model) -> shri_blf::InertiaFn {
    let model = model.clone();
    let mut data = Data::new(&model);
    let n = model.nv();
    Box::new(
        move |q: &[f64], m: &mut [f64]| match crba(&model, &mut data, q) {
            Ok(mm) => {
                for r in 0..n {
                    for c in 0..n {
                        m[r * n + c] = mm[(r, c)];
                    }
                }
            }
            Err(_) => m.fill(f64::NAN),
        },
    )
}

fn controller(
    cfg: &SecBlfConfig,
    bounds: &Option<Bounds>,
    model: &Model,
) -> Result<SecBlfController<Bounds>, shri_blf::BlfError> {
    let c = match bounds {
        None => SecBlfController::new(cfg.clone())?,
        Some(b) => SecBlfController::with_bounds(cfg.clone(), b.clone())?,
    };
    Ok(match cfg.acceleration {
        Acceleration::InertiaWeighted { .. } => c.with_inertia(inertia_fn(model)),
        Acceleration::Filtered { .. } => c,
    })
}

/// Runs the scenario (see the module docs); with `[case] compare_barrier`,
/// runs it a second time with that barrier (§3.6.3) and reports both, the
/// second run's columns prefixed `cmp_` in the trace and `cmp_` in the
/// metrics, plus the ratio of the barrier terms (ERRATA ch. 3: the sBLF
/// needs less effort than the log-BLF only for `|z| < 0.486 k_c`).
///
/// # Errors
/// An invalid controller, constraints or case table, naming the field.
pub fn run(scenario: &Scenario, model: &Model) -> Result<CaseRun, CaseError> {
    let setup = Ch3Setup::new(scenario, model, None)?;
    let mut main = run_one(scenario, model, None)?;
    let Some(other) = scenario.case.compare_barrier else {
        return Ok(main);
    };
    let cmp = run_one(scenario, model, Some(other))?;
    compare(
        &mut main,
        &cmp,
        model,
        (setup.cfg.barrier, other),
        setup.cons.velocity_limit.as_deref(),
    );
    Ok(main)
}

/// The pointwise ratio of the secant to the log barrier gain at the same
/// `ξ = z/k`: `π (1 − ξ²) sec(πξ²/2) tan(πξ²/2)`.
pub fn sec_over_log_gain(xi: f64) -> f64 {
    let u = std::f64::consts::FRAC_PI_2 * xi * xi;
    std::f64::consts::PI * (1.0 - xi * xi) * u.tan() / u.cos()
}

/// The name of a barrier in the figures.
fn barrier_name(b: shri_blf::VelocityBarrier) -> &'static str {
    match b {
        shri_blf::VelocityBarrier::Sec => "sBLF",
        shri_blf::VelocityBarrier::Log => "log-BLF",
    }
}

fn compare(
    main: &mut CaseRun,
    cmp: &CaseRun,
    model: &Model,
    barriers: (shri_blf::VelocityBarrier, shri_blf::VelocityBarrier),
    kv: Option<&[f64]>,
) {
    let (this, other) = (barrier_name(barriers.0), barrier_name(barriers.1));
    let names = model.joint_names();
    for (k, v) in cmp.metrics.0.clone() {
        main.metrics.insert(format!("cmp_{k}"), v);
    }
    let mut ratio_peak = 0.0f64;
    for (j, name) in names.iter().enumerate() {
        let a = main
            .metrics
            .get(&format!("max_abs_barrier_term_{j}"))
            .unwrap_or(0.0);
        let b = cmp
            .metrics
            .get(&format!("max_abs_barrier_term_{j}"))
            .unwrap_or(0.0);
        if b > 0.0 {
            main.metrics
                .insert(format!("barrier_term_peak_ratio_{j}"), a / b);
            ratio_peak = ratio_peak.max(a / b);
        }
        // along the main run: where would the other barrier have needed more?
        let zr = column(&main.trace, &format!("z_ratio[{name}]"));
        let r: Vec<f64> = zr
            .iter()
            .filter(|x| x.is_finite())
            .map(|x| sec_over_log_gain(*x))
            .collect();
        if !r.is_empty() {
            let max = r.iter().copied().fold(0.0f64, f64::max);
            let below = r.iter().filter(|x| **x < 1.0).count() as f64 / r.len() as f64;
            main.metrics
                .insert(format!("max_sec_over_log_gain_{j}"), max);
            main.metrics
                .insert(format!("fraction_sec_gain_below_log_{j}"), below);
        }
    }
    main.metrics.insert("barrier_term_peak_ratio", ratio_peak);
    // the comparison run's key columns beside the main run's (same grid when both completed)
    if cmp.trace.n_rows() == main.trace.n_rows() {
        let mut cols: Vec<(String, String)> = main
            .trace
            .names()
            .iter()
            .cloned()
            .zip(main.trace.units().iter().cloned())
            .collect();
        let extra: Vec<String> = names
            .iter()
            .flat_map(|n| {
                [
                    format!("qd[{n}]"),
                    format!("barrier[{n}]"),
                    format!("z[{n}]"),
                ]
            })
            .collect();
        let idx: Vec<usize> = extra
            .iter()
            .filter_map(|c| cmp.trace.column_index(c))
            .collect();
        for c in &idx {
            cols.push((
                format!("cmp_{}", cmp.trace.names()[*c]),
                cmp.trace.units()[*c].clone(),
            ));
        }
        let mut t = shri_plant::Trace::new(cols, main.trace.n_rows());
        let mut row = Vec::new();
        for r in 0..main.trace.n_rows() {
            row.clear();
            row.extend_from_slice(main.trace.row(r));
            row.extend(idx.iter().map(|c| cmp.trace.row(r)[*c]));
            t.push_row(&row);
        }
        main.trace = t;
        for (j, name) in names.iter().enumerate() {
            let k = j + 1;
            main.figures.push((
                format!("compare_barrier_term_{k}.png"),
                figure(
                    format!("{}: barrier terms of the control, joint {k}", main.name),
                    "τ_b (N m)",
                    vec![
                        (format!("barrier[{name}]"), this.into()),
                        (format!("cmp_barrier[{name}]"), other.into()),
                    ],
                    vec![],
                ),
            ));
            main.figures.push((
                format!("compare_velocity_{k}.png"),
                with_limits(
                    figure(
                        format!("{}: joint velocity dq{k}/dt under both barriers", main.name),
                        format!("dq{k}/dt (rad/s)"),
                        vec![
                            (format!("qd[{name}]"), this.into()),
                            (format!("cmp_qd[{name}]"), other.into()),
                        ],
                        vec![],
                    ),
                    &[kv.and_then(|kv| kv.get(j).copied())],
                    "k_v",
                    "rad/s",
                    "",
                ),
            ));
        }
    }
}

/// A chapter-3 scenario's controller configuration, constraints and bounds,
/// checked against its robot.
pub struct Ch3Setup {
    /// The controller's configuration.
    pub cfg: SecBlfConfig,
    /// The `[constraints]` table.
    pub cons: Ch3Constraints,
    /// Time-varying bounds on `z`, if the table gives laws.
    pub bounds: Option<Bounds>,
}

impl Ch3Setup {
    /// Reads and checks the scenario's `[controller]` and `[constraints]`
    /// (`barrier` replaces the file's barrier, for comparison runs).
    ///
    /// # Errors
    /// Sizes against the robot, motors (the controller commands torques),
    /// inconsistent constraints, naming the field.
    pub fn new(
        scenario: &Scenario,
        model: &Model,
        barrier: Option<shri_blf::VelocityBarrier>,
    ) -> Result<Self, CaseError> {
        let n = model.nv();
        let ControllerSpec::SecBlf(cfg) = &scenario.controller else {
            return Err(scenario.err("not a sec-blf scenario"));
        };
        let mut allowed = JOINT_PLANT.to_vec();
        allowed.extend([Section::Constraints, Section::Feasibility]);
        scenario.only(&allowed)?;
        scenario
            .case
            .only(&["compare_barrier"])
            .map_err(|e| scenario.err(e))?;
        let mut cfg = cfg.clone();
        if let Some(b) = barrier {
            cfg.barrier = b;
        }
        crate::run::controller_sized(scenario, cfg.n_joints(), n)?;
        if scenario.motors.is_some() {
            return Err(
                scenario.err("the sec-blf controller commands joint torques: no [[motors]]")
            );
        }
        let cons = match &scenario.constraints {
            Some(c) => {
                if c.workspace.is_some() {
                    return Err(scenario.err(
                        "constraints.workspace: joint intervals from geometry are a tan-blf option",
                    ));
                }
                Ch3Constraints {
                    velocity_limit: c.velocity_limit.clone(),
                    centre: c.centre,
                    laws: c.laws.clone(),
                }
            }
            None => Ch3Constraints::default(),
        };
        let bounds = match (&cons.centre, &cons.laws) {
            (Some(c), Some(l)) => Some(Bounds::new(l.clone(), *c).map_err(|e| scenario.err(e))?),
            (None, None) => None,
            _ => {
                return Err(scenario.err("constraints: give both centre and laws, or neither"));
            }
        };
        if let Some(kv) = &cons.velocity_limit
            && (kv.len() != n || kv.iter().any(|k| !(*k > 0.0 && k.is_finite())))
        {
            return Err(scenario.err("constraints.velocity_limit: one positive entry per joint"));
        }
        Ok(Self { cfg, cons, bounds })
    }

    /// The closed loop of this setup on the scenario's plant.
    ///
    /// # Errors
    /// An invalid configuration or plant.
    pub fn system(&self, scenario: &Scenario, model: &Model) -> Result<System, CaseError> {
        let ctrl = self.controller(model)?;
        let xi0 = ctrl.initial_state(&scenario.initial.qd);
        let plant = system::joint_plant(scenario, model, None)?;
        system::joint_system(scenario, model, plant, ctrl, xi0)
    }

    /// A controller of this setup on `model` (the inertia-weighted option
    /// reads `M(q)` from it).
    ///
    /// # Errors
    /// An invalid configuration.
    pub fn controller(&self, model: &Model) -> Result<SecBlfController<Bounds>, CaseError> {
        controller(&self.cfg, &self.bounds, model)
            .map_err(|e| CaseError(format!("sec-blf controller: {e}")))
    }
}

fn run_one(
    scenario: &Scenario,
    model: &Model,
    barrier: Option<shri_blf::VelocityBarrier>,
) -> Result<CaseRun, CaseError> {
    let n = model.nv();
    let setup = Ch3Setup::new(scenario, model, barrier)?;
    let sys = setup.system(scenario, model)?;
    let safety = sys.safety.clone();
    let sim = sys.simulation()?;
    let Ch3Setup { cfg, cons, bounds } = setup;
    // the probe re-evaluates a twin controller to read its internal signals
    let mut twin = controller(&cfg, &bounds, model).map_err(|e| scenario.err(e))?;
    let names = model.joint_names();
    let mut columns = Vec::new();
    for name in names {
        for (c, unit) in [
            ("e", "rad"),
            ("z", "rad/s"),
            ("alpha", "rad/s"),
            ("z_lo", "rad/s"),
            ("z_hi", "rad/s"),
            ("v_lo", "rad/s"),
            ("v_hi", "rad/s"),
            ("z_ratio", "-"),
            ("barrier", "N m"),
            ("f_hat", "N m"),
        ] {
            columns.push((format!("{c}[{name}]"), unit.to_string()));
        }
    }
    columns.push(("w_norm".into(), "-".into()));
    let kv = cons.velocity_limit.clone();
    let time_varying = bounds.is_some();
    let (_, o_f, _, w) = twin.state_layout();
    let mut u_tmp = vec![0.0; n];
    let probe: Probe = Box::new(move |t, x, xi, _u, r, out| {
        let ok = twin.output(t, xi, &x[..2 * n], r, &mut u_tmp).is_ok();
        let s = twin.signals();
        for j in 0..n {
            let o = &mut out[10 * j..10 * j + 10];
            if !ok {
                o.fill(f64::NAN);
                continue;
            }
            let (lo, hi) = (-s.k_lo[j], s.k_hi[j]);
            o[0] = s.e[j];
            o[1] = s.z[j];
            o[2] = s.alpha[j];
            o[3] = lo;
            o[4] = hi;
            let (vlo, vhi) = match (&kv, time_varying) {
                (_, true) => (s.alpha[j] + lo, s.alpha[j] + hi),
                (Some(kv), false) => (-kv[j], kv[j]),
                (None, false) => (s.alpha[j] - s.k[j], s.alpha[j] + s.k[j]),
            };
            o[5] = vlo;
            o[6] = vhi;
            o[7] = s.z_ratio[j];
            o[8] = s.barrier_term[j];
            o[9] = xi[o_f + j];
        }
        out[10 * n] = xi[..w].iter().map(|v| v * v).sum::<f64>().sqrt();
    });
    let mut sim = sim.with_probe(columns, probe);
    // with a constant velocity limit, |q̇|/k_v at every integrator step of
    // the plant too (time-varying bounds are judged on z, a controller
    // signal: at the rows)
    let worst = match (&cons.velocity_limit, time_varying) {
        (Some(kv), false) => {
            let w = Worst::new(n);
            let kv = kv.clone();
            sim = sim.with_monitor(w.monitor(move |_, x, out| {
                for j in 0..n {
                    out[j] = x[n + j] / kv[j];
                }
            }));
            Some(w)
        }
        _ => None,
    };
    let outcome = sim.run();
    let trace = sim.trace().clone();
    let mut metrics = metrics(&trace, model, &cons, &outcome);
    if let Some(w) = &worst {
        w.fold_into(&mut metrics, "max_velocity_ratio");
    }
    if let Some(s) = &safety {
        s.insert_into(&mut metrics);
    }
    metrics.insert("time_varying_bounds", if time_varying { 1.0 } else { 0.0 });
    let figures = figures(
        scenario,
        model,
        cons.velocity_limit.is_some() || time_varying,
    );
    Ok(CaseRun {
        name: scenario.name.clone(),
        trace,
        metrics,
        figures,
        outcome,
    })
}

/// Chapter-3 metrics: `max_velocity_ratio` (largest `|q̇ᵢ|/k_vᵢ`, or with
/// time-varying bounds the largest `|zᵢ|/k_wᵢ`, which is the asymmetric
/// equivalent since (3.34) is centred on `α`), `max_abs_z_ratio`, errors,
/// `max_weight_norm`, `max_f_hat`, `peak_input`, and the barrier term's size.
fn metrics(
    trace: &shri_plant::Trace,
    model: &Model,
    cons: &Ch3Constraints,
    outcome: &Result<shri_plant::RunStats, shri_plant::SimError>,
) -> Metrics {
    let mut m = Metrics::default();
    let names = model.joint_names();
    let t = column(trace, "t");
    outcome_metrics(&mut m, trace, outcome);
    let time_varying = cons.laws.is_some();
    let (mut ratio, mut zr, mut u, mut barrier, mut f_hat, mut e_tail) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let t_end = t.last().copied().unwrap_or(0.0);
    for (j, name) in names.iter().enumerate() {
        let z_ratio = max_abs_from(trace, &format!("z_ratio[{name}]"), 0.0);
        m.insert(format!("max_abs_z_ratio_{j}"), z_ratio);
        zr = zr.max(z_ratio);
        let vr = match (&cons.velocity_limit, time_varying) {
            (Some(kv), false) => max_abs_from(trace, &format!("qd[{name}]"), 0.0) / kv[j],
            _ => z_ratio,
        };
        m.insert(format!("max_velocity_ratio_{j}"), vr);
        ratio = ratio.max(vr);
        m.insert(
            format!("max_abs_qd_{j}"),
            max_abs_from(trace, &format!("qd[{name}]"), 0.0),
        );
        let ui = max_abs_from(trace, &format!("u[{name}]"), 0.0);
        m.insert(format!("peak_input_{j}"), ui);
        u = u.max(ui);
        let b = max_abs_from(trace, &format!("barrier[{name}]"), 0.0);
        m.insert(format!("max_abs_barrier_term_{j}"), b);
        barrier = barrier.max(b);
        f_hat = f_hat.max(max_abs_from(trace, &format!("f_hat[{name}]"), 0.0));
        let et = max_abs_from(trace, &format!("e[{name}]"), 0.8 * t_end);
        m.insert(format!("max_abs_e_last_20pct_{j}"), et);
        e_tail = e_tail.max(et);
    }
    // the value that stopped the run belongs to the constraint metrics:
    // z = q̇ − α at its barrier (|z|/k), or the inertia-weighted ratio
    if let Err(shri_plant::SimError::Control {
        source: shri_core::ControlError::Infeasible {
            what, value, bound, ..
        },
        ..
    }) = outcome
        && *bound != 0.0
        && (what.starts_with("z[") || what.starts_with("√(zᵀMz)"))
    {
        let r = (value / bound).abs();
        zr = zr.max(r);
        if time_varying || cons.velocity_limit.is_none() {
            ratio = ratio.max(r);
        }
    }
    m.insert("max_velocity_ratio", ratio);
    m.insert("max_abs_z_ratio", zr);
    m.insert("peak_input", u);
    m.insert("max_abs_barrier_term", barrier);
    m.insert("max_f_hat", f_hat);
    m.insert("max_abs_e_last_20pct", e_tail);
    m.insert("max_weight_norm", max_abs_from(trace, "w_norm", 0.0));
    m
}

/// Figures like Figs. 3.1–3.11.
fn figures(scenario: &Scenario, model: &Model, velocity_bounds: bool) -> Vec<(String, PlotSpec)> {
    let names = model.joint_names();
    let s = &scenario.name;
    let mut f = Vec::new();
    let tau_max: Vec<Option<f64>> = match &scenario.torque_limit {
        Some(l) => l.iter().map(|v| Some(*v)).collect(),
        None => vec![],
    };
    for (j, name) in names.iter().enumerate() {
        let k = j + 1;
        f.push((
            format!("position_{k}.png"),
            figure(
                format!("{s}: q{k} and x_d{k}"),
                format!("q{k} (rad)"),
                vec![(format!("q[{name}]"), format!("q{k}"))],
                vec![(format!("r[{j}]"), format!("x_d{k}"))],
            ),
        ));
        let mut dashed = vec![];
        if velocity_bounds {
            dashed.push((format!("v_lo[{name}]"), "lower velocity bound".into()));
            dashed.push((format!("v_hi[{name}]"), "upper velocity bound".into()));
        }
        f.push((
            format!("velocity_{k}.png"),
            figure(
                format!("{s}: joint velocity dq{k}/dt"),
                format!("dq{k}/dt (rad/s)"),
                vec![
                    (format!("qd[{name}]"), format!("dq{k}/dt")),
                    (format!("alpha[{name}]"), format!("α{k}")),
                ],
                dashed,
            ),
        ));
        f.push((
            format!("z_{k}.png"),
            figure(
                format!("{s}: velocity error z{k} with its bounds"),
                format!("z{k} (rad/s)"),
                vec![(format!("z[{name}]"), format!("z{k}"))],
                vec![
                    (format!("z_lo[{name}]"), "lower bound".into()),
                    (format!("z_hi[{name}]"), "upper bound".into()),
                ],
            ),
        ));
    }
    f.push((
        "torques.png".into(),
        with_limits(
            figure(
                if tau_max.iter().any(Option::is_some) {
                    format!("{s}: control input τ (before the actuator limit ±T_max)")
                } else {
                    format!("{s}: control input τ (no actuator limit in this case)")
                },
                "τ (N m)",
                per_joint(names, "u", "τ"),
                vec![],
            ),
            &tau_max,
            "T_max",
            "N m",
            "τ",
        ),
    ));
    f.push((
        "barrier_term.png".into(),
        figure(
            format!("{s}: barrier term of the control"),
            "τ_b (N m)",
            per_joint(names, "barrier", "τ_b"),
            vec![],
        ),
    ));
    f.push((
        "weights.png".into(),
        figure(
            format!("{s}: norm of the RBF network weights"),
            "|w| (-)",
            vec![("w_norm".into(), "|w|".into())],
            vec![],
        ),
    ));
    f
}
