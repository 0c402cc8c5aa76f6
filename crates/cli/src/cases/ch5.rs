//! The chapter-5 case (§5.5, Algorithm 5.1 with ERRATA ch. 5): plan the
//! robot–environment interaction with the inverse differential Riccati
//! equation on the environment (5.4)/(5.24) (corrected `A`), map the optimal
//! `x_d(t)` to `q_d(t)` by inverse kinematics (ERRATA: "inverse dynamics" in
//! Alg. 5.1 is inverse kinematics), and track it with the position
//! controller (5.28) corrected (`−Jᵀf_e`, `q̈_y = q̈_d + μė`) on the two-link
//! arm, which feels the planned interaction force `f_e(t)` at its end
//! effector.
//!
//! The scenario file has its own table (`runner = "idre-position"`), read by
//! [`Ch5Scenario`].

use nalgebra::DMatrix;
use shri_core::{ControlError, Controller, Reference, ReferenceSource, check_finite_output};
use shri_dynamics::{Data, FrameId, Model, ReferenceFrame, crba, frame_jacobian_time_variation};
use shri_plant::{
    DormandPrinceConfig, Environment, FrameMotion, Integrator, Metrics, Mode, RigidArm, SimConfig,
    Simulation,
};
use shri_riccati::{FixedEndpointProblem, FnSystem, Weights};

use super::{CaseError, CaseRun, column, figure, max_abs_from, outcome_metrics, per_joint};

/// `scenarios/ch5.toml`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch5Scenario {
    /// Must be `"idre-position"`.
    pub runner: String,
    /// Name.
    pub name: String,
    /// A bundled planar two-link robot.
    pub robot: String,
    /// Its end-effector frame.
    pub ee_frame: String,
    /// Horizon (s).
    pub t0: f64,
    /// Horizon (s).
    pub tf: f64,
    /// Planning grid intervals.
    pub n_steps: usize,
    /// `X₀ = [x, z, ẋ, ż]` (m, m/s), world x–z plane.
    pub x0: Vec<f64>,
    /// `X_f`.
    pub xf: Vec<f64>,
    /// `Q` of (5.25), row-major 4×4.
    pub q: Vec<f64>,
    /// `R` of (5.25), row-major 2×2.
    pub r: Vec<f64>,
    /// `μ` of (5.26).
    pub mu: f64,
    /// `κ_p` of (5.28).
    pub kappa_p: f64,
    /// `κ_i` of (5.28).
    pub kappa_i: f64,
    /// The IK branch nearest this configuration is used (§5.5: 30°, 60°).
    pub q_near: Vec<f64>,
    /// Start the arm this far from `q_d(0)` (rad; default 0: ERRATA starts on
    /// the IK of `X₀`) to watch the tracking error converge.
    #[serde(default)]
    pub q0_offset: Option<Vec<f64>>,
}

fn err(name: &str, e: impl std::fmt::Display) -> CaseError {
    CaseError(format!("{name}: {e}"))
}

/// A joint reference tabulated on a uniform grid (cubic Hermite in position
/// and velocity, linear in acceleration), and the planned force.
struct Table {
    t0: f64,
    dt: f64,
    q: Vec<[f64; 2]>,
    qd: Vec<[f64; 2]>,
    qdd: Vec<[f64; 2]>,
    fe: Vec<[f64; 2]>,
}

impl Table {
    fn locate(&self, t: f64) -> (usize, f64) {
        let s = ((t - self.t0) / self.dt).clamp(0.0, (self.q.len() - 1) as f64);
        let k = (s.floor() as usize).min(self.q.len() - 2);
        (k, s - k as f64)
    }
    fn hermite(p0: f64, p1: f64, m0: f64, m1: f64, h: f64, s: f64) -> (f64, f64) {
        let (s2, s3) = (s * s, s * s * s);
        let p = (2.0 * s3 - 3.0 * s2 + 1.0) * p0
            + (s3 - 2.0 * s2 + s) * h * m0
            + (-2.0 * s3 + 3.0 * s2) * p1
            + (s3 - s2) * h * m1;
        let dp = ((6.0 * s2 - 6.0 * s) * p0
            + (3.0 * s2 - 4.0 * s + 1.0) * h * m0
            + (-6.0 * s2 + 6.0 * s) * p1
            + (3.0 * s2 - 2.0 * s) * h * m1)
            / h;
        (p, dp)
    }
    fn force(&self, t: f64) -> [f64; 2] {
        let (k, s) = self.locate(t);
        [0, 1].map(|i| self.fe[k][i] * (1.0 - s) + self.fe[k + 1][i] * s)
    }
}

/// The table as a reference (shared with the plant and the controller).
struct TableRef(std::sync::Arc<Table>);

impl ReferenceSource for TableRef {
    fn n_channels(&self) -> usize {
        2
    }
    fn eval(&self, t: f64, r: &mut Reference) {
        r.t = t;
        let (k, s) = self.0.locate(t);
        for i in 0..2 {
            let (p, _) = Table::hermite(
                self.0.q[k][i],
                self.0.q[k + 1][i],
                self.0.qd[k][i],
                self.0.qd[k + 1][i],
                self.0.dt,
                s,
            );
            let (v, _) = Table::hermite(
                self.0.qd[k][i],
                self.0.qd[k + 1][i],
                self.0.qdd[k][i],
                self.0.qdd[k + 1][i],
                self.0.dt,
                s,
            );
            r.pos[i] = p;
            r.vel[i] = v;
            r.acc[i] = self.0.qdd[k][i] * (1.0 - s) + self.0.qdd[k + 1][i] * s;
            r.jerk[i] = 0.0;
        }
    }
}

/// The position controller (5.28), ERRATA: `τ = M(q̈_d + μė) + C(q̇_d + μe) + G
/// − Jᵀf_e + κ_p σ + κ_i ∫σ`, `e = q_d − q`, `σ = ė + μe`; state `∫σ`.
struct PositionControl {
    model: Model,
    data: Data,
    frame: FrameId,
    table: std::sync::Arc<Table>,
    mu: f64,
    kp: f64,
    ki: f64,
}

impl Controller for PositionControl {
    fn n_states(&self) -> usize {
        2
    }
    fn n_outputs(&self) -> usize {
        2
    }
    fn output(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        let (q, qd) = y.split_at(2);
        let e = [r.pos[0] - q[0], r.pos[1] - q[1]];
        let ed = [r.vel[0] - qd[0], r.vel[1] - qd[1]];
        let sigma = [ed[0] + self.mu * e[0], ed[1] + self.mu * e[1]];
        let qy_d = [r.vel[0] + self.mu * e[0], r.vel[1] + self.mu * e[1]];
        let qy_dd = [r.acc[0] + self.mu * ed[0], r.acc[1] + self.mu * ed[1]];
        let fail = |e: shri_dynamics::Error| ControlError::Infeasible {
            what: format!("dynamics: {e}"),
            value: f64::NAN,
            bound: 0.0,
            t,
        };
        // C q̇_y + G = nle(q, q̇) − C q̇ + C q̇_y: use M and the Coriolis matrix
        let m = crba(&self.model, &mut self.data, q).map_err(fail)?.clone();
        let c = shri_dynamics::coriolis_matrix(&self.model, &mut self.data, q, qd)
            .map_err(fail)?
            .clone();
        let g = shri_dynamics::gravity(&self.model, &mut self.data, q)
            .map_err(fail)?
            .to_vec();
        let (j, _) = frame_jacobian_time_variation(
            &self.model,
            &mut self.data,
            q,
            qd,
            self.frame,
            ReferenceFrame::LocalWorldAligned,
        )
        .map_err(fail)?;
        let fe = self.table.force(t);
        for i in 0..2 {
            let jt_fe = j[(0, i)] * fe[0] + j[(2, i)] * fe[1];
            u[i] = (0..2)
                .map(|k| m[(i, k)] * qy_dd[k] + c[(i, k)] * qy_d[k])
                .sum::<f64>()
                + g[i]
                - jt_fe
                + self.kp * sigma[i]
                + self.ki * xi[i];
        }
        check_finite_output(t, u)
    }
    fn derivative(&mut self, _t: f64, _xi: &[f64], y: &[f64], r: &Reference, dxi: &mut [f64]) {
        for i in 0..2 {
            dxi[i] = (r.vel[i] - y[2 + i]) + self.mu * (r.pos[i] - y[i]);
        }
    }
}

/// Runs the §5.5 case.
///
/// # Errors
/// An invalid file, a planning failure (unreachable end point, singular
/// `M_e`), an unreachable IK point, naming what and when.
pub fn run(text: &str) -> Result<CaseRun, CaseError> {
    let sc: Ch5Scenario = toml::from_str(text)
        .map_err(|e| CaseError(format!("ch5 scenario: {}", e.to_string().trim())))?;
    let name = sc.name.clone();
    let urdf = shri_dynamics::robots::ALL
        .iter()
        .find(|(n, _)| *n == sc.robot)
        .map(|(_, u)| *u)
        .ok_or_else(|| err(&name, format!("unknown bundled robot '{}'", sc.robot)))?;
    let model = Model::from_urdf_str(urdf).map_err(|e| err(&name, e))?;
    if model.n_joints() != 2
        || sc.x0.len() != 4
        || sc.xf.len() != 4
        || sc.q.len() != 16
        || sc.r.len() != 4
        || sc.q_near.len() != 2
    {
        return Err(err(
            &name,
            "a two-link arm, 4-state X₀/X_f, 4×4 Q, 2×2 R and two q_near entries are required",
        ));
    }
    let frame = model
        .require_frame(&sc.ee_frame)
        .map_err(|e| err(&name, e))?;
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
        DMatrix::from_row_slice(4, 4, &sc.q),
        DMatrix::from_row_slice(2, 2, &sc.r),
        None,
    )
    .map_err(|e| err(&name, e))?;
    let problem = FixedEndpointProblem {
        t0: sc.t0,
        tf: sc.tf,
        n_steps: sc.n_steps,
        x0: sc.x0.clone(),
        xf: sc.xf.clone(),
        weights,
    };
    let plan = problem
        .solve(&sys)
        .map_err(|e| err(&name, format!("planning: {e}")))?;
    // 2. inverse kinematics along the plan: q_d, q̇_d = J⁻¹ẋ_d, q̈_d = J⁻¹(ẍ_d − J̇q̇_d)
    let mut data = Data::new(&model);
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
        let near = prev.unwrap_or([sc.q_near[0], sc.q_near[1]]);
        let qa =
            shri_dynamics::ik::two_link_ik(l1, l2, x[0], x[1], shri_dynamics::ik::Elbow::Positive)
                .map_err(|e| err(&name, format!("IK at t = {t}: {e}")))?;
        let qb =
            shri_dynamics::ik::two_link_ik(l1, l2, x[0], x[1], shri_dynamics::ik::Elbow::Negative)
                .map_err(|e| err(&name, format!("IK at t = {t}: {e}")))?;
        let qk = pick(qa, qb, near);
        prev = Some(qk);
        // the closed-form IK assumes the §5.5 link lengths: check it on the model
        shri_dynamics::forward_kinematics(&model, &mut data, &qk).map_err(|e| err(&name, e))?;
        let p = shri_dynamics::frame_placement(&model, &data, frame).map_err(|e| err(&name, e))?;
        if (p.trans.x - x[0]).abs() + (p.trans.z - x[1]).abs() > 1e-9 {
            return Err(err(
                &name,
                format!(
                    "the IK (L1 = L2 = 1.5 m) does not fit robot '{}' at t = {t}",
                    sc.robot
                ),
            ));
        }
        let (j, _) = frame_jacobian_time_variation(
            &model,
            &mut data,
            &qk,
            &[0.0, 0.0],
            frame,
            ReferenceFrame::LocalWorldAligned,
        )
        .map_err(|e| err(&name, e))?;
        let jm = nalgebra::Matrix2::new(j[(0, 0)], j[(0, 1)], j[(2, 0)], j[(2, 1)]);
        let ji = jm
            .try_inverse()
            .ok_or_else(|| err(&name, format!("singular Jacobian at t = {t}")))?;
        let v = ji * nalgebra::Vector2::new(x[2], x[3]);
        let qdk = [v[0], v[1]];
        let (_, jd) = frame_jacobian_time_variation(
            &model,
            &mut data,
            &qk,
            &qdk,
            frame,
            ReferenceFrame::LocalWorldAligned,
        )
        .map_err(|e| err(&name, e))?;
        let jdq = nalgebra::Vector2::new(
            jd[(0, 0)] * qdk[0] + jd[(0, 1)] * qdk[1],
            jd[(2, 0)] * qdk[0] + jd[(2, 1)] * qdk[1],
        );
        let a = ji * (nalgebra::Vector2::new(dx[2], dx[3]) - jdq);
        q.push(qk);
        qd.push(qdk);
        qdd.push([a[0], a[1]]);
        fe.push([f[0], f[1]]);
    }
    let dt = (sc.tf - sc.t0) / sc.n_steps as f64;
    let table = std::sync::Arc::new(Table {
        t0: sc.t0,
        dt,
        q,
        qd,
        qdd,
        fe,
    });
    // 3. the arm feels the planned force at its end effector (w = −f_e in RigidArm's convention)
    let ft = table.clone();
    let arm = RigidArm::new(model.clone()).with_wrench(
        frame,
        Box::new(move |t: f64, _m: &FrameMotion| {
            let f = ft.force(t);
            [-f[0], 0.0, -f[1], 0.0, 0.0, 0.0]
        }),
    );
    let ctrl = PositionControl {
        model: model.clone(),
        data: Data::new(&model),
        frame,
        table: table.clone(),
        mu: sc.mu,
        kp: sc.kappa_p,
        ki: sc.kappa_i,
    };
    let cfg = SimConfig {
        duration: sc.tf - sc.t0,
        mode: Mode::Continuous {
            integrator: Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(1e-9, 1e-9)),
            output_period: 0.005,
        },
        x0: {
            let off = sc.q0_offset.clone().unwrap_or_else(|| vec![0.0, 0.0]);
            if off.len() != 2 || off.iter().any(|v| !v.is_finite()) {
                return Err(err(&name, "q0_offset: two finite entries"));
            }
            vec![
                table.q[0][0] + off[0],
                table.q[0][1] + off[1],
                table.qd[0][0],
                table.qd[0][1],
            ]
        },
        xi0: vec![0.0, 0.0],
        noise: None,
        state_names: Some(vec![
            ("q[1]".into(), "rad".into()),
            ("q[2]".into(), "rad".into()),
            ("qd[1]".into(), "rad/s".into()),
            ("qd[2]".into(), "rad/s".into()),
        ]),
        input_names: Some(vec![
            ("tau[1]".into(), "N m".into()),
            ("tau[2]".into(), "N m".into()),
        ]),
    };
    let ptable = table.clone();
    let mut pdata = Data::new(&model);
    let pmodel = model.clone();
    let probe: shri_plant::Probe = Box::new(move |t, x, _xi, _u, r, out| {
        out[0] = r.pos[0] - x[0];
        out[1] = r.pos[1] - x[1];
        let f = ptable.force(t);
        out[2] = f[0];
        out[3] = f[1];
        if shri_dynamics::forward_kinematics(&pmodel, &mut pdata, &x[..2]).is_ok()
            && let Ok(p) = shri_dynamics::frame_placement(&pmodel, &pdata, frame)
        {
            out[4] = p.trans.x;
            out[5] = p.trans.z;
        }
    });
    let columns = vec![
        ("e[1]".into(), "rad".into()),
        ("e[2]".into(), "rad".into()),
        ("fe[x]".into(), "N".into()),
        ("fe[z]".into(), "N".into()),
        ("ee[x]".into(), "m".into()),
        ("ee[z]".into(), "m".into()),
    ];
    let mut sim = Simulation::new(arm, ctrl, TableRef(table.clone()), cfg)
        .map_err(|e| err(&name, e))?
        .with_probe(columns, probe);
    let outcome = sim.run();
    let trace = sim.trace().clone();
    let mut m = Metrics::default();
    outcome_metrics(&mut m, &trace, &outcome);
    for (i, l) in plan.lambda0.iter().enumerate() {
        m.insert(format!("lambda0_{i}"), *l);
    }
    m.insert("cost", plan.cost);
    m.insert("endpoint_error", plan.endpoint_error);
    m.insert("max_fe", plan.max_control_abs());
    m.insert("max_fe_norm", plan.max_control_norm());
    let t_end = column(&trace, "t").last().copied().unwrap_or(0.0);
    let tail =
        (max_abs_from(&trace, "e[1]", t_end - 1.0)).max(max_abs_from(&trace, "e[2]", t_end - 1.0));
    m.insert("max_abs_tracking_error_last_1s", tail);
    m.insert(
        "max_abs_tracking_error",
        max_abs_from(&trace, "e[1]", 0.0).max(max_abs_from(&trace, "e[2]", 0.0)),
    );
    let names = vec!["1".to_string(), "2".to_string()];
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
