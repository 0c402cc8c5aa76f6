//! `kind = "idre-position"`, the chapter-5 case (§5.5, Algorithm 5.1 with
//! ERRATA ch. 5): plan the robot–environment interaction (`[plan]`) with
//! the inverse differential Riccati equation on the environment
//! (5.4)/(5.24) (corrected `A`), map the optimal `x_d(t)` to `q_d(t)` by
//! inverse kinematics (ERRATA: "inverse dynamics" in Alg. 5.1 is inverse
//! kinematics) on the branch nearest `plan.ik_near`, and track it with the
//! position controller (5.28) corrected
//! ([`shri_riccati::tracking::PositionController`]) on the two-link arm,
//! which feels the planned interaction force `f_e(t)` at its end effector
//! (the `[task]` frame, in the world x–z plane). The run starts on the
//! plan, `initial.offset` away from `q_d(0)` if given.

use std::sync::Arc;

use nalgebra::DMatrix;
use shri_core::reference::Tabulated;
use shri_dynamics::{Data, FrameId, Model, ReferenceFrame, frame_jacobian_time_variation};
use shri_plant::{Environment, FrameMotion, Metrics, RigidArm};
use shri_riccati::tracking::{PositionController, PositionGains};
use shri_riccati::{FixedEndpointProblem, FnSystem, Weights};

use crate::CaseError;
use crate::figures::{figure, per_joint};
use crate::run::{CaseRun, column, max_abs_from, outcome_metrics};
use crate::scenario::{ControllerSpec, Scenario, Section};
use crate::system::{self, System};

/// The plan in joint space: `q_d`, `q̇_d`, `q̈_d` on the planning grid, and
/// the planned force `f_e` (linear between the nodes).
struct JointPlan {
    /// The end-effector frame the plan is for.
    frame: FrameId,
    table: Arc<Tabulated>,
    fe: Arc<Vec<[f64; 2]>>,
    /// Cost, end-point error, `λ(t₀)`, max `|f_e|` and max `‖f_e‖` of the plan.
    summary: (f64, f64, Vec<f64>, f64, f64),
}

impl JointPlan {
    /// `f_e(t)`.
    fn force(table: &Tabulated, fe: &[[f64; 2]], t: f64) -> [f64; 2] {
        let (k, s) = table.locate(t);
        [0, 1].map(|i| fe[k][i] * (1.0 - s) + fe[k + 1][i] * s)
    }
}

/// Checks the scenario and plans the interaction.
fn plan(sc: &Scenario, model: &Model) -> Result<(JointPlan, PositionGains), CaseError> {
    let ControllerSpec::IdrePosition(gains) = &sc.controller else {
        return Err(sc.err("not an idre-position scenario"));
    };
    sc.only(&[Section::Plan, Section::Task, Section::PlantInertiaScale])?;
    sc.case.only(&[]).map_err(|e| sc.err(e))?;
    let p = sc
        .plan
        .as_ref()
        .ok_or_else(|| sc.err("[plan] is required by the idre-position runner"))?;
    let task = sc
        .task
        .as_ref()
        .ok_or_else(|| sc.err("[task] (frame, axes) is required by the idre-position runner"))?;
    if task.axes != [0, 2] {
        return Err(sc.err("task.axes: the §5.5 environment acts in the world x–z plane, [0, 2]"));
    }
    if model.nv() != 2
        || p.x0.len() != 4
        || p.xf.len() != 4
        || p.q.len() != 16
        || p.r.len() != 4
        || p.ik_near.len() != 2
    {
        return Err(sc.err(
            "a two-link arm, 4-state plan.x0/plan.xf, 4×4 plan.q, 2×2 plan.r and two plan.ik_near entries are required",
        ));
    }
    let init = &sc.initial;
    if !init.q.is_empty()
        || !init.qd.is_empty()
        || init.current.is_some()
        || init.x.is_some()
        || init.x_dot.is_some()
        || init.elbow.is_some()
    {
        return Err(
            sc.err("initial: the run starts on the plan (only initial.offset may be given)")
        );
    }
    let frame = model.require_frame(&task.frame).map_err(|e| sc.err(e))?;
    // 1. plan on the environment (5.24), corrected
    let env = std::sync::Mutex::new(Environment::thesis_5_5());
    let sys = FnSystem::new(4, 2, |t: f64, a: &mut [f64], b: &mut [f64]| {
        if let Ok(mut e) = env.lock()
            && e.state_space(t, a, b).is_err()
        {
            a.fill(f64::NAN);
        }
    });
    let weights = Weights::new(
        DMatrix::from_row_slice(4, 4, &p.q),
        DMatrix::from_row_slice(2, 2, &p.r),
        None,
    )
    .map_err(|e| sc.err(e))?;
    let problem = FixedEndpointProblem {
        t0: 0.0,
        tf: sc.duration,
        n_steps: p.n_steps,
        x0: p.x0.clone(),
        xf: p.xf.clone(),
        weights,
    };
    let plan = problem
        .solve(&sys)
        .map_err(|e| sc.err(format!("planning: {e}")))?;
    // 2. inverse kinematics along the plan: q_d, q̇_d = J⁻¹ẋ_d, q̈_d = J⁻¹(ẍ_d − J̇q̇_d)
    let mut data = Data::new(model);
    let l1 = 1.5;
    let l2 = 1.5;
    let mut env2 = Environment::thesis_5_5();
    let (mut q, mut qd, mut qdd, mut fe) = (vec![], vec![], vec![], vec![]);
    let mut prev: Option<[f64; 2]> = None;
    for k in 0..plan.t.len() {
        let t = plan.t[k];
        let x = plan.x(k);
        let f = plan.u(k);
        let mut dx = [0.0; 4];
        shri_core::Plant::derivative(&mut env2, t, x, f, &mut dx);
        let pick = |a: [f64; 2], b: [f64; 2], near: [f64; 2]| {
            let d = |p: [f64; 2]| (p[0] - near[0]).powi(2) + (p[1] - near[1]).powi(2);
            if d(a) <= d(b) { a } else { b }
        };
        let near = prev.unwrap_or([p.ik_near[0], p.ik_near[1]]);
        let qa =
            shri_dynamics::ik::two_link_ik(l1, l2, x[0], x[1], shri_dynamics::ik::Elbow::Positive)
                .map_err(|e| sc.err(format!("IK at t = {t}: {e}")))?;
        let qb =
            shri_dynamics::ik::two_link_ik(l1, l2, x[0], x[1], shri_dynamics::ik::Elbow::Negative)
                .map_err(|e| sc.err(format!("IK at t = {t}: {e}")))?;
        let qk = pick(qa, qb, near);
        prev = Some(qk);
        // the closed-form IK assumes the §5.5 link lengths: check it on the model
        shri_dynamics::forward_kinematics(model, &mut data, &qk).map_err(|e| sc.err(e))?;
        let pl = shri_dynamics::frame_placement(model, &data, frame).map_err(|e| sc.err(e))?;
        if (pl.trans.x - x[0]).abs() + (pl.trans.z - x[1]).abs() > 1e-9 {
            return Err(sc.err(format!(
                "the IK (L1 = L2 = 1.5 m) does not fit robot '{}' at t = {t}",
                sc.robot
            )));
        }
        let (j, _) = frame_jacobian_time_variation(
            model,
            &mut data,
            &qk,
            &[0.0, 0.0],
            frame,
            ReferenceFrame::LocalWorldAligned,
        )
        .map_err(|e| sc.err(e))?;
        let jm = nalgebra::Matrix2::new(j[(0, 0)], j[(0, 1)], j[(2, 0)], j[(2, 1)]);
        let ji = jm
            .try_inverse()
            .ok_or_else(|| sc.err(format!("singular Jacobian at t = {t}")))?;
        let v = ji * nalgebra::Vector2::new(x[2], x[3]);
        let qdk = [v[0], v[1]];
        let (_, jd) = frame_jacobian_time_variation(
            model,
            &mut data,
            &qk,
            &qdk,
            frame,
            ReferenceFrame::LocalWorldAligned,
        )
        .map_err(|e| sc.err(e))?;
        let jdq = nalgebra::Vector2::new(
            jd[(0, 0)] * qdk[0] + jd[(0, 1)] * qdk[1],
            jd[(2, 0)] * qdk[0] + jd[(2, 1)] * qdk[1],
        );
        let a = ji * (nalgebra::Vector2::new(dx[2], dx[3]) - jdq);
        q.extend(qk);
        qd.extend(qdk);
        qdd.extend([a[0], a[1]]);
        fe.push([f[0], f[1]]);
    }
    let dt = sc.duration / p.n_steps as f64;
    let table = Tabulated::new(0.0, dt, 2, q, qd, qdd).map_err(|e| sc.err(format!("plan: {e}")))?;
    let summary = (
        plan.cost,
        plan.endpoint_error,
        plan.lambda0.clone(),
        plan.max_control_abs(),
        plan.max_control_norm(),
    );
    Ok((
        JointPlan {
            frame,
            table: Arc::new(table),
            fe: Arc::new(fe),
            summary,
        },
        PositionGains {
            mu: gains.mu,
            kappa_p: gains.kappa_p,
            kappa_i: gains.kappa_i,
        },
    ))
}

fn system_of(
    sc: &Scenario,
    model: &Model,
    plan: &JointPlan,
    gains: PositionGains,
) -> Result<System, CaseError> {
    let frame = plan.frame;
    // 3. the arm feels the planned force at its end effector (w = −f_e in RigidArm's convention)
    let (ft, ff) = (plan.table.clone(), plan.fe.clone());
    let arm = RigidArm::new(system::truth(sc, model)?).with_wrench(
        frame,
        Box::new(move |t: f64, _m: &FrameMotion| {
            let f = JointPlan::force(&ft, &ff, t);
            [-f[0], 0.0, -f[1], 0.0, 0.0, 0.0]
        }),
    );
    let (ct, cf) = (plan.table.clone(), plan.fe.clone());
    let ctrl = PositionController::new(
        model.clone(),
        frame,
        vec![0, 2],
        gains,
        Box::new(move |t, f: &mut [f64]| f.copy_from_slice(&JointPlan::force(&ct, &cf, t))),
    )
    .map_err(|e| sc.err(format!("controller: {e}")))?;
    let off = sc.initial.offset.clone().unwrap_or_else(|| vec![0.0, 0.0]);
    if off.len() != 2 || off.iter().any(|v| !v.is_finite()) {
        return Err(sc.err("initial.offset: two finite entries"));
    }
    let mut r0 = shri_core::Reference::new(2);
    shri_core::ReferenceSource::eval(&*plan.table, 0.0, &mut r0);
    let mut state_names = system::joint_columns(model, "q", ("rad", "m"));
    state_names.extend(system::joint_columns(model, "qd", ("rad/s", "m/s")));
    Ok(System {
        plant: Box::new(arm),
        controller: Box::new(ctrl),
        reference: Box::new(TableRef(plan.table.clone())),
        x0: vec![r0.pos[0] + off[0], r0.pos[1] + off[1], r0.vel[0], r0.vel[1]],
        xi0: vec![0.0, 0.0],
        duration: sc.duration,
        mode: system::mode(sc)?,
        noise: None,
        state_names,
        input_names: system::joint_columns(model, "u", ("N m", "N")),
        safety: None,
    })
}

/// The shared table as a reference.
struct TableRef(Arc<Tabulated>);

impl shri_core::ReferenceSource for TableRef {
    fn n_channels(&self) -> usize {
        self.0.n_channels()
    }
    fn order(&self) -> usize {
        self.0.order()
    }
    fn eval(&self, t: f64, r: &mut shri_core::Reference) {
        self.0.eval(t, r);
    }
}

/// The chapter-5 closed loop: the plan, then the tracking loop.
///
/// # Errors
/// As [`run`].
pub fn system(sc: &Scenario, model: &Model) -> Result<System, CaseError> {
    let (plan, gains) = plan(sc, model)?;
    system_of(sc, model, &plan, gains)
}

/// Runs the §5.5 case.
///
/// # Errors
/// An invalid file, a planning failure (unreachable end point, singular
/// `M_e`), an unreachable IK point, naming what and when.
pub fn run(sc: &Scenario, model: &Model) -> Result<CaseRun, CaseError> {
    let name = sc.name.clone();
    let (plan, gains) = plan(sc, model)?;
    let frame = plan.frame;
    let sys = system_of(sc, model, &plan, gains)?;
    let names = model.joint_names().to_vec();
    let (ptable, pfe) = (plan.table.clone(), plan.fe.clone());
    let mut pdata = Data::new(model);
    let pmodel = model.clone();
    let probe: shri_plant::Probe = Box::new(move |t, x, _xi, _u, r, out| {
        out[0] = r.pos[0] - x[0];
        out[1] = r.pos[1] - x[1];
        let f = JointPlan::force(&ptable, &pfe, t);
        out[2] = f[0];
        out[3] = f[1];
        if shri_dynamics::forward_kinematics(&pmodel, &mut pdata, &x[..2]).is_ok()
            && let Ok(p) = shri_dynamics::frame_placement(&pmodel, &pdata, frame)
        {
            out[4] = p.trans.x;
            out[5] = p.trans.z;
        }
    });
    let e = [format!("e[{}]", names[0]), format!("e[{}]", names[1])];
    let columns = vec![
        (e[0].clone(), "rad".into()),
        (e[1].clone(), "rad".into()),
        ("fe[x]".into(), "N".into()),
        ("fe[z]".into(), "N".into()),
        ("ee[x]".into(), "m".into()),
        ("ee[z]".into(), "m".into()),
    ];
    let mut sim = sys.simulation()?.with_probe(columns, probe);
    let outcome = sim.run();
    let trace = sim.trace().clone();
    let mut m = Metrics::default();
    outcome_metrics(&mut m, &trace, &outcome);
    let (cost, endpoint_error, lambda0, max_fe, max_fe_norm) = &plan.summary;
    for (i, l) in lambda0.iter().enumerate() {
        m.insert(format!("lambda0_{i}"), *l);
    }
    m.insert("cost", *cost);
    m.insert("endpoint_error", *endpoint_error);
    m.insert("max_fe", *max_fe);
    m.insert("max_fe_norm", *max_fe_norm);
    let t_end = column(&trace, "t").last().copied().unwrap_or(0.0);
    let tail =
        (max_abs_from(&trace, &e[0], t_end - 1.0)).max(max_abs_from(&trace, &e[1], t_end - 1.0));
    m.insert("max_abs_tracking_error_last_1s", tail);
    m.insert(
        "max_abs_tracking_error",
        max_abs_from(&trace, &e[0], 0.0).max(max_abs_from(&trace, &e[1], 0.0)),
    );
    let figures = vec![
        (
            "positions.png".into(),
            figure(
                format!("{name}: joint positions, desired (dashed) and actual"),
                "q (rad)",
                per_joint(&names, "q", "q"),
                vec![
                    ("r[0]".into(), "q_d1".into()),
                    ("r[1]".into(), "q_d2".into()),
                ],
            ),
        ),
        (
            "errors.png".into(),
            figure(
                format!("{name}: joint tracking errors"),
                "e (rad)",
                per_joint(&names, "e", "e"),
                vec![],
            ),
        ),
        (
            "force.png".into(),
            figure(
                format!("{name}: optimal interaction force f_e"),
                "f_e (N)",
                vec![
                    ("fe[x]".into(), "f_e,x".into()),
                    ("fe[z]".into(), "f_e,z".into()),
                ],
                vec![],
            ),
        ),
        (
            "end_effector.png".into(),
            figure(
                format!("{name}: end-effector coordinates"),
                "x, z (m)",
                vec![("ee[x]".into(), "x".into()), ("ee[z]".into(), "z".into())],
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
