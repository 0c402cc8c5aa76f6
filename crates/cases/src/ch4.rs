//! `kind = "impedance"`, the chapter-4 cases (§4.4): the neural adaptive
//! impedance controller of Theorem 4.2 (inner loop (4.20) with the NN
//! (4.11)–(4.12), reference model (4.2), outer loop Algorithm 4.1 with the
//! projection `B̂ ≥ B_min` of ERRATA ch. 4) on the §4.4 two-link arm in the
//! vertical plane, with the human limb (4.4) (`[human] kind = "limb"`,
//! relative damping, ERRATA) holding the end effector and intending the
//! file's `[[reference]]` in task space (§4.4: the circle
//! `x_d = [1 + ½cos t, 1 + ½sin t]`).
//!
//! The plant ([`TaskSpaceArm`]) takes task forces `f[x]`, `f[z]` at the
//! `[task]` frame and outputs `[x; ẋ; f_H]`; the run starts at the task
//! position `[initial] x` (on the `elbow` branch) with velocity `x_dot`.
//! The thesis leaves open (ERRATA ch. 4 "Missing") and the scenario file
//! fixes: `x_b(0)` (`controller.xb0`, so `x_m(0) = x_d(0)` and
//! `‖e₁(0)‖ = ‖x_d(0) − x(0)‖ = 0.566 m`), the barrier `κ_e` (> 0.566),
//! `t_f`, `B_min`, the elbow branch of the start configuration (the
//! inertias are in `two_link_ch4.urdf`).
//!
//! `[case] fixed_impedance = true` is the baseline the thesis lacks: the
//! same inner loop with the impedance frozen at the adaptive law's
//! `B̂_r(0)`, `K̂_r(0)` (evaluated at the start, not typed in).
//! `compare_fixed = true` also runs that baseline and reports its metrics
//! with the suffix `_fixed`.

use shri_core::{Controller, Plant, Reference, ReferenceSource};
use shri_dynamics::task_space::TaskSpace;
use shri_dynamics::{Data, FrameId, Model};
use shri_impedance::{ImpedanceConfig, ImpedanceController, ImpedanceLaw};
use shri_plant::{HumanLimb, Metrics, RigidArm, RunStats, SimError, TaskSpaceArm, Trace};
use shri_plot::XAxis;

use crate::CaseError;
use crate::figures::figure;
use crate::run::{CaseRun, column, outcome_metrics};
use crate::scenario::{ControllerSpec, HumanSpec, Scenario, Section};
use crate::system::{self, System};

/// Everything a chapter-4 run needs, checked against the robot.
struct Setup {
    cfg: ImpedanceConfig,
    xb0: [f64; 2],
    xb_dot0: [f64; 2],
    frame: FrameId,
    axes: [usize; 2],
    limb: HumanLimb,
    /// `[q(0); q̇(0)]`.
    x0: Vec<f64>,
}

/// The task-axis names of the trace (`x`, `y`, `z`).
const AXES: [&str; 3] = ["x", "y", "z"];

impl Setup {
    fn new(sc: &Scenario, model: &Model) -> Result<Self, CaseError> {
        let ControllerSpec::Impedance(spec) = &sc.controller else {
            return Err(sc.err("not an impedance scenario"));
        };
        sc.only(&[Section::Reference, Section::Human, Section::Task])?;
        sc.case
            .only(&["fixed_impedance", "compare_fixed"])
            .map_err(|e| sc.err(e))?;
        let task = sc
            .task
            .as_ref()
            .ok_or_else(|| sc.err("[task] (frame, axes) is required by the impedance runner"))?;
        if task.axes.iter().any(|a| *a > 2) || task.axes[0] == task.axes[1] {
            return Err(sc.err("task.axes: two different world axes among 0, 1, 2"));
        }
        let Some(HumanSpec::Limb {
            damping,
            stiffness,
            ramp,
            relative_damping,
        }) = &sc.human
        else {
            return Err(sc.err("[human] kind = \"limb\" is required by the impedance runner"));
        };
        for (field, v) in [("duration", sc.duration)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(sc.err(format!("{field} = {v} must be finite and > 0")));
            }
        }
        let init = &sc.initial;
        if !init.q.is_empty()
            || !init.qd.is_empty()
            || init.current.is_some()
            || init.offset.is_some()
        {
            return Err(
                sc.err("initial: the impedance runner starts in task space (x, x_dot, elbow)")
            );
        }
        let (Some(x0), Some(x_dot0), Some(elbow)) = (init.x, init.x_dot, init.elbow) else {
            return Err(sc.err("initial: x, x_dot and elbow are required"));
        };
        let all = x0
            .iter()
            .chain(&x_dot0)
            .chain(&spec.xb0)
            .chain(&spec.xb_dot0)
            .chain([ramp])
            .chain(damping)
            .chain(stiffness);
        if all.into_iter().any(|v| !v.is_finite()) {
            return Err(sc.err(
                "initial.x, initial.x_dot, controller.xb0, controller.xb_dot0 and human must be finite",
            ));
        }
        if sc.reference.len() != 2 {
            return Err(sc.err("reference: two task-space channels"));
        }
        let cfg = ImpedanceConfig {
            inner: spec.inner.clone(),
            impedance: spec.impedance.clone(),
        };
        if cfg.n_task() != 2 {
            return Err(sc.err("controller: two task coordinates (k1 of length 2)"));
        }
        cfg.validate().map_err(|e| sc.err(e))?;
        if model.nv() != 2 {
            return Err(sc.err("a planar two-link robot is required"));
        }
        let frame = model.require_frame(&task.frame).map_err(|e| sc.err(e))?;
        let x = start(sc, model, frame, task.axes, x0, x_dot0, elbow.into())?;
        let limb = HumanLimb {
            axes: task.axes.to_vec(),
            intention: sc.analytic_reference()?,
            damping: (damping[0], damping[1]),
            stiffness: (stiffness[0], stiffness[1]),
            ramp: *ramp,
            relative_damping: *relative_damping,
        };
        Ok(Self {
            cfg,
            xb0: spec.xb0,
            xb_dot0: spec.xb_dot0,
            frame,
            axes: task.axes,
            limb,
            x0: x,
        })
    }

    fn plant(&self, model: &Model, sc: &Scenario) -> Result<TaskSpaceArm, CaseError> {
        TaskSpaceArm::new(RigidArm::new(model.clone()), self.frame, self.axes.to_vec())
            .and_then(|p| p.with_human(self.limb.clone()))
            .map_err(|e| sc.err(e))
    }

    /// The controller (frozen at its start impedance when `fixed`) and its
    /// initial state.
    fn controller(
        &self,
        sc: &Scenario,
        model: &Model,
        fixed: bool,
    ) -> Result<(ImpedanceController, Vec<f64>), CaseError> {
        let mut p = self.plant(model, sc)?;
        let mut r0 = Reference::new(2);
        self.limb.intention.eval(0.0, &mut r0);
        let mut y0 = vec![0.0; 6];
        p.output(0.0, &self.x0, &mut y0);
        let mut ctrl = ImpedanceController::new(self.cfg.clone()).map_err(|e| sc.err(e))?;
        let mut xi0 = ctrl
            .initial_state(&y0, &r0, &self.xb0, &self.xb_dot0)
            .map_err(|e| sc.err(e))?;
        if fixed {
            let mut u = [0.0; 2];
            ctrl.output(0.0, &xi0, &y0, &r0, &mut u)
                .map_err(|e| sc.err(e))?;
            let s = ctrl.signals();
            let mut cfg = ctrl.config().clone();
            cfg.impedance = ImpedanceLaw::Fixed {
                b: s.b.clone(),
                k: s.k.clone(),
            };
            ctrl = ImpedanceController::new(cfg).map_err(|e| sc.err(e))?;
            xi0 = ctrl
                .initial_state(&y0, &r0, &self.xb0, &self.xb_dot0)
                .map_err(|e| sc.err(e))?;
        }
        Ok((ctrl, xi0))
    }

    fn input_names(&self) -> Vec<String> {
        input_names(self.axes).into_iter().map(|(n, _)| n).collect()
    }

    fn system(&self, sc: &Scenario, model: &Model, fixed: bool) -> Result<System, CaseError> {
        let (ctrl, xi0) = self.controller(sc, model, fixed)?;
        let mut state_names = system::joint_columns(model, "q", ("rad", "m"));
        state_names.extend(system::joint_columns(model, "qd", ("rad/s", "m/s")));
        Ok(System {
            plant: Box::new(self.plant(model, sc)?),
            controller: Box::new(ctrl),
            reference: Box::new(self.limb.intention.clone()),
            x0: self.x0.clone(),
            xi0,
            duration: sc.duration,
            mode: system::mode(sc)?,
            noise: None,
            state_names,
            input_names: input_names(self.axes),
            safety: None,
        })
    }
}

/// The trace names of the task forces: `f[x]`, `f[z]` (N).
fn input_names(axes: [usize; 2]) -> Vec<(String, String)> {
    // (a free function: the names are also the columns the metrics read)
    axes.iter()
        .map(|a| (format!("f[{}]", AXES[*a]), "N".to_string()))
        .collect()
}

/// The chapter-4 closed loop (frozen impedance with `[case]
/// fixed_impedance = true`).
///
/// # Errors
/// An invalid scenario or controller configuration, a start outside the
/// barrier, naming the field.
pub fn system(sc: &Scenario, model: &Model) -> Result<System, CaseError> {
    Setup::new(sc, model)?.system(sc, model, sc.case.fixed_impedance == Some(true))
}

/// `[q(0); q̇(0)]` of the task-space start `x(0)`, `ẋ(0)`: the planar
/// two-link inverse kinematics on the elbow branch (link lengths read off
/// the model), checked by forward kinematics, and `q̇(0) = J⁻¹ ẋ(0)`.
fn start(
    sc: &Scenario,
    model: &Model,
    frame: FrameId,
    axes: [usize; 2],
    x0: [f64; 2],
    x_dot0: [f64; 2],
    elbow: shri_dynamics::ik::Elbow,
) -> Result<Vec<f64>, CaseError> {
    // link lengths from the model's zero configuration: the tip is at l₁ + l₂
    let mut data = Data::new(model);
    let tip = |data: &mut Data, q: &[f64]| -> Result<[f64; 2], CaseError> {
        shri_dynamics::forward_kinematics(model, data, q).map_err(|e| sc.err(e))?;
        let p = shri_dynamics::frame_placement(model, data, frame).map_err(|e| sc.err(e))?;
        Ok([p.trans[axes[0]], p.trans[axes[1]]])
    };
    let l1 = {
        // the elbow's position at q = 0 is l₁ along the first axis: the tip
        // at q = (0, π) is at l₁ − l₂, at q = 0 at l₁ + l₂
        let a = tip(&mut data, &[0.0, 0.0])?[0];
        let b = tip(&mut data, &[0.0, std::f64::consts::PI])?[0];
        ((a + b) / 2.0, (a - b) / 2.0)
    };
    let q0 = shri_dynamics::ik::two_link_ik(l1.0, l1.1, x0[0], x0[1], elbow)
        .map_err(|e| sc.err(format!("initial.x: {e}")))?;
    let p = tip(&mut data, &q0)?;
    if (p[0] - x0[0]).abs() + (p[1] - x0[1]).abs() > 1e-9 {
        return Err(sc.err(format!(
            "the planar IK does not fit robot '{}' (tip at {p:?})",
            sc.robot
        )));
    }
    // q̇(0) = J⁻¹ ẋ(0)
    let j = shri_dynamics::frame_jacobian(
        model,
        &mut data,
        &q0,
        frame,
        shri_dynamics::ReferenceFrame::LocalWorldAligned,
    )
    .map_err(|e| sc.err(e))?;
    let (a, b) = (axes[0], axes[1]);
    let jm = nalgebra::Matrix2::new(j[(a, 0)], j[(a, 1)], j[(b, 0)], j[(b, 1)]);
    let ji = jm
        .try_inverse()
        .ok_or_else(|| sc.err("singular Jacobian at initial.x"))?;
    let v = ji * nalgebra::Vector2::new(x_dot0[0], x_dot0[1]);
    Ok(vec![q0[0], q0[1], v[0], v[1]])
}

/// Probe columns, in order.
const PROBE: [(&str, &str); 27] = [
    ("x[1]", "m"),
    ("x[2]", "m"),
    ("xdot[1]", "m/s"),
    ("xdot[2]", "m/s"),
    ("xd_dot[1]", "m/s"),
    ("xd_dot[2]", "m/s"),
    ("xm[1]", "m"),
    ("xm[2]", "m"),
    ("e1[1]", "m"),
    ("e1[2]", "m"),
    ("e1_norm", "m"),
    ("kappa_e", "m"),
    ("es[1]", "m/s"),
    ("es[2]", "m/s"),
    ("e2[1]", "m"),
    ("e2[2]", "m"),
    ("B[1]", "N s/m"),
    ("B[2]", "N s/m"),
    ("K[1]", "N/m"),
    ("K[2]", "N/m"),
    ("fh[1]", "N"),
    ("fh[2]", "N"),
    ("fh_norm", "N"),
    ("fhat[1]", "N"),
    ("fhat[2]", "N"),
    ("nn_target_err", "N"),
    ("w1_norm", "1"),
];

/// One closed-loop run (frozen impedance when `fixed`).
fn simulate(
    sc: &Scenario,
    model: &Model,
    setup: &Setup,
    fixed: bool,
) -> Result<(Trace, Result<RunStats, SimError>, ImpedanceConfig), CaseError> {
    let name = &sc.name;
    let sys = setup.system(sc, model, fixed)?;
    let (ctrl, _) = setup.controller(sc, model, fixed)?;
    let frame = setup.frame;
    let used = ctrl.config().clone();
    // the probe re-evaluates the controller on its own copy, and the
    // task-space dynamics (4.1) for the NN's target Mẍ_r + Cẋ_r + G (4.11)
    let mut pctrl = ctrl.clone();
    let mut pplant = setup.plant(model, sc)?;
    let mut ts = TaskSpace::new(model, frame, &setup.axes, 1e-6).map_err(|e| sc.err(e))?;
    let mut pdata = Data::new(model);
    let pmodel = model.clone();
    let kappa = used.inner.kappa_e.unwrap_or(f64::NAN);
    let mut py = [0.0; 6];
    let mut pu = [0.0; 2];
    let probe: shri_plant::Probe = Box::new(move |t, x, xi, _u, r, out| {
        pplant.output(t, x, &mut py);
        out[..4].copy_from_slice(&py[..4]);
        out[4] = r.vel[0];
        out[5] = r.vel[1];
        if pctrl.output(t, xi, &py, r, &mut pu).is_err() {
            out[6..].fill(f64::NAN);
            return;
        }
        let s = pctrl.signals();
        out[6..8].copy_from_slice(&s.xm);
        out[8..10].copy_from_slice(&s.e1);
        out[10] = s.e1_norm;
        out[11] = kappa;
        out[12..14].copy_from_slice(&s.es);
        out[14..16].copy_from_slice(&s.e2);
        out[16..18].copy_from_slice(&s.b);
        out[18..20].copy_from_slice(&s.k);
        out[20..22].copy_from_slice(&py[4..6]);
        out[22] = py[4].hypot(py[5]);
        out[23..25].copy_from_slice(&s.f_hat);
        out[25] = match ts.compute(&pmodel, &mut pdata, &x[..2], &x[2..4]) {
            Ok(d) => {
                let mut e2 = 0.0;
                for i in 0..2 {
                    let mut target = d.gravity[i];
                    for j in 0..2 {
                        target += d.mass[(i, j)] * s.xr_ddot[j] + d.coriolis[(i, j)] * s.xr_dot[j];
                    }
                    e2 += (s.f_hat[i] - target).powi(2);
                }
                e2.sqrt()
            }
            Err(_) => f64::NAN,
        };
        out[26] = s.w1_norm;
    });
    let columns = PROBE
        .iter()
        .map(|(n, u)| (n.to_string(), u.to_string()))
        .collect();
    let _ = name;
    let mut sim = sys.simulation()?.with_probe(columns, probe);
    let outcome = sim.run();
    Ok((sim.trace().clone(), outcome, used))
}

/// RMS of a column over the rows with `from ≤ t ≤ to`.
fn rms_between(trace: &Trace, name: &str, from: f64, to: f64) -> f64 {
    let t = column(trace, "t");
    let v = column(trace, name);
    let (mut s, mut k) = (0.0, 0usize);
    for (x, t) in v.iter().zip(&t) {
        if *t >= from && *t <= to {
            s += x * x;
            k += 1;
        }
    }
    if k == 0 {
        f64::NAN
    } else {
        (s / k as f64).sqrt()
    }
}

fn extreme(trace: &Trace, name: &str, from: f64, max: bool) -> f64 {
    let t = column(trace, "t");
    let it = column(trace, name)
        .into_iter()
        .zip(t)
        .filter(|(_, t)| *t >= from)
        .map(|(v, _)| v);
    if max {
        it.fold(f64::NEG_INFINITY, f64::max)
    } else {
        it.fold(f64::INFINITY, f64::min)
    }
}

/// The metrics of one run (names with `suffix`).
fn metrics_of(
    m: &mut Metrics,
    trace: &Trace,
    outcome: &Result<RunStats, SimError>,
    cfg: &ImpedanceConfig,
    f: &[String],
    suffix: &str,
) {
    let key = |k: &str| format!("{k}{suffix}");
    let t_end = column(trace, "t").last().copied().unwrap_or(0.0);
    let q1 = 0.25 * t_end;
    let q3 = 0.75 * t_end;
    let max_e1 = extreme(trace, "e1_norm", 0.0, true);
    m.insert(key("max_e1_norm"), max_e1);
    if let Some(kappa) = cfg.inner.kappa_e {
        m.insert(key("kappa_e"), kappa);
        m.insert(key("max_e1_over_kappa"), max_e1 / kappa);
        m.insert(key("min_barrier_margin"), kappa - max_e1);
    }
    m.insert(
        key("max_e1_norm_last_quarter"),
        extreme(trace, "e1_norm", q3, true),
    );
    let es = |from| {
        crate::run::max_abs_from(trace, "es[1]", from)
            .max(crate::run::max_abs_from(trace, "es[2]", from))
    };
    m.insert(key("max_abs_es"), es(0.0));
    m.insert(key("max_abs_es_last_quarter"), es(q3));
    let e2 = |from| {
        crate::run::max_abs_from(trace, "e2[1]", from)
            .max(crate::run::max_abs_from(trace, "e2[2]", from))
    };
    m.insert(key("max_abs_e2"), e2(0.0));
    m.insert(key("max_abs_e2_last_quarter"), e2(q3));
    // trajectory following x − x_d (what the human intends)
    let (x1, x2, r1, r2) = (
        column(trace, "x[1]"),
        column(trace, "x[2]"),
        column(trace, "r[0]"),
        column(trace, "r[1]"),
    );
    let t = column(trace, "t");
    let track = (0..t.len())
        .filter(|&k| t[k] >= q3)
        .map(|k| (x1[k] - r1[k]).hypot(x2[k] - r2[k]))
        .fold(0.0f64, f64::max);
    m.insert(key("max_tracking_error_last_quarter"), track);
    m.insert(
        key("human_force_rms_first_quarter"),
        rms_between(trace, "fh_norm", 0.0, q1),
    );
    m.insert(
        key("human_force_rms_last_quarter"),
        rms_between(trace, "fh_norm", q3, t_end),
    );
    m.insert(
        key("human_force_rms_second_quarter"),
        rms_between(trace, "fh_norm", q1, 0.5 * t_end),
    );
    m.insert(
        key("human_force_rms_last_over_first_quarter"),
        rms_between(trace, "fh_norm", q3, t_end) / rms_between(trace, "fh_norm", 0.0, q1),
    );
    m.insert(
        key("human_force_rms"),
        rms_between(trace, "fh_norm", 0.0, t_end),
    );
    m.insert(key("max_human_force"), extreme(trace, "fh_norm", 0.0, true));
    let both = |n: &str, max: bool| {
        let a = extreme(trace, &format!("{n}[1]"), 0.0, max);
        let b = extreme(trace, &format!("{n}[2]"), 0.0, max);
        if max { a.max(b) } else { a.min(b) }
    };
    m.insert(key("min_damping"), both("B", false));
    m.insert(key("max_damping"), both("B", true));
    m.insert(key("min_stiffness"), both("K", false));
    m.insert(key("max_stiffness"), both("K", true));
    m.insert(key("max_w1_norm"), extreme(trace, "w1_norm", 0.0, true));
    m.insert(
        key("max_abs_tau"),
        crate::run::max_abs_from(trace, &f[0], 0.0)
            .max(crate::run::max_abs_from(trace, &f[1], 0.0)),
    );
    m.insert(
        key("nn_error_rms_last_quarter"),
        rms_between(trace, "nn_target_err", q3, t_end),
    );
    let mut om = Metrics::default();
    outcome_metrics(&mut om, trace, outcome);
    for (k, v) in om.0 {
        m.insert(key(&k), v);
    }
}

/// Runs a chapter-4 case file's text.
///
/// # Errors
/// An invalid scenario or controller configuration, a start outside the
/// barrier, naming the field.
pub fn run(sc: &Scenario, model: &Model) -> Result<CaseRun, CaseError> {
    let setup = Setup::new(sc, model)?;
    let name = sc.name.clone();
    let fixed = sc.case.fixed_impedance == Some(true);
    let (trace, outcome, used) = simulate(sc, model, &setup, fixed)?;
    let f = &setup.input_names();
    let mut m = Metrics::default();
    metrics_of(&mut m, &trace, &outcome, &used, f, "");
    if sc.case.compare_fixed == Some(true) && !fixed {
        let (tr, out, cfg) = simulate(sc, model, &setup, true)?;
        metrics_of(&mut m, &tr, &out, &cfg, f, "_fixed");
        let k = "human_force_rms_last_quarter";
        if let (Some(a), Some(f)) = (m.get(k), m.get(&format!("{k}_fixed"))) {
            m.insert("human_force_rms_last_quarter_adaptive_over_fixed", a / f);
        }
    }
    let figures = vec![
        (
            "positions.png".into(),
            figure(
                format!("{name}: end-effector position x (solid) and intention x_d (dashed)"),
                "x (m)",
                vec![("x[1]".into(), "x1".into()), ("x[2]".into(), "x2".into())],
                vec![
                    ("r[0]".into(), "x_d1".into()),
                    ("r[1]".into(), "x_d2".into()),
                ],
            ),
        ),
        (
            "velocities.png".into(),
            figure(
                format!("{name}: end-effector velocity (solid) and desired (dashed)"),
                "ẋ (m/s)",
                vec![
                    ("xdot[1]".into(), "ẋ1".into()),
                    ("xdot[2]".into(), "ẋ2".into()),
                ],
                vec![
                    ("xd_dot[1]".into(), "ẋ_d1".into()),
                    ("xd_dot[2]".into(), "ẋ_d2".into()),
                ],
            ),
        ),
        ("path.png".into(), {
            let mut f = figure(
                format!("{name}: end-effector path in the plane"),
                "x2 (m)",
                vec![("x[2]".into(), "actual".into())],
                vec![("r[1]".into(), "desired x_d".into())],
            );
            f.x_axis = Some(XAxis {
                label: "x1 (m)".into(),
                columns: vec!["x[1]".into(), "r[0]".into()],
            });
            f.size = (700, 650);
            f
        }),
        (
            "model_following_error.png".into(),
            figure(
                format!("{name}: model-following error e1 = x_m − x and its barrier κ_e"),
                "e1 (m)",
                vec![
                    ("e1[1]".into(), "e1,1".into()),
                    ("e1[2]".into(), "e1,2".into()),
                    ("e1_norm".into(), "‖e1‖".into()),
                ],
                if used.inner.kappa_e.is_some() {
                    vec![("kappa_e".into(), "κ_e".into())]
                } else {
                    vec![]
                },
            ),
        ),
        (
            "damping.png".into(),
            figure(
                format!("{name}: target impedance damping B_r"),
                "B_r (N s/m)",
                vec![
                    ("B[1]".into(), "B_r,1".into()),
                    ("B[2]".into(), "B_r,2".into()),
                ],
                vec![],
            ),
        ),
        (
            "stiffness.png".into(),
            figure(
                format!("{name}: target impedance stiffness K_r = B_r²/4"),
                "K_r (N/m)",
                vec![
                    ("K[1]".into(), "K_r,1".into()),
                    ("K[2]".into(), "K_r,2".into()),
                ],
                vec![],
            ),
        ),
        (
            "human_force.png".into(),
            figure(
                format!("{name}: human force f_H"),
                "f_H (N)",
                vec![
                    ("fh[1]".into(), "f_H,1".into()),
                    ("fh[2]".into(), "f_H,2".into()),
                ],
                vec![],
            ),
        ),
        (
            "nn.png".into(),
            figure(
                format!("{name}: NN estimate Ŵ1ᵀh1 of Mẍ_r + Cẋ_r + G"),
                "force (N)",
                vec![
                    ("fhat[1]".into(), "Ŵ1ᵀh1 (1)".into()),
                    ("fhat[2]".into(), "Ŵ1ᵀh1 (2)".into()),
                ],
                vec![],
            ),
        ),
        (
            "nn_error.png".into(),
            figure(
                format!("{name}: norm of the NN estimate's error against Mẍ_r + Cẋ_r + G"),
                "force (N)",
                vec![("nn_target_err".into(), "‖Ŵ1ᵀh1 − (Mẍ_r + Cẋ_r + G)‖".into())],
                vec![],
            ),
        ),
    ];
    Ok(CaseRun {
        name,
        trace,
        metrics: m,
        figures,
        outcome,
    })
}
