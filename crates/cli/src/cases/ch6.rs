//! The chapter-6 cases (§6.6, ERRATA ch. 6): the assist-as-needed
//! controller (6.10) with the law (6.19) as corrected — or the plain law
//! (6.14), both with σ-modification — on the two-link arm whose nominal
//! model is the ERRATA `M₀, C₀, G₀` (`two_link_ch6`) and whose true model
//! has every body inertia scaled by 0.8 (`ΔM = M₀ − M = 0.2M₀`,
//! `ΔC = 0.2C₀`, `ΔG = 0.2G₀`, as §6.6 assumes).
//!
//! The human is either the §6.6 interaction torque `f_h = 2 + 4‖e‖ + 3‖ė‖`
//! on every joint ([`ErrorNormTorque`], `kind = "thesis"`), or a simulated
//! patient ([`Patient`], `kind = "patient"`): a PD toward `q_d(t)` saturated
//! at a torque limit set as a fraction of the peak torque the movement
//! needs (the true model's inverse dynamics along `q_d`), through a
//! first-order reaction lag.
//!
//! The scenario file has its own table (`runner = "assist-as-needed"`),
//! read by [`Ch6Scenario`]. The thesis gives neither the RBF centres and
//! width nor a σ: the files choose them and say why.
//!
//! **Signals** (trace columns, units in the header): `q`, `qd` (states),
//! `tau_p` (the patient's lagged torque, a plant state), `tau` (command),
//! `r` (desired position), and from a probe: `qd_d` (desired velocity),
//! `e = q − q_d`, `ed = q̇ − q̇_d`, the true uncertainty `f` of (6.8) and its
//! estimate `fhat = ω̂ᵀh` (6.9), the human torque `fh`, the actual
//! acceleration `qdd`, `norm_w = ‖ω̂‖_F`, `norm_E = ‖[e; ė]‖` and the
//! powers. `f = M₀⁻¹(F − f_h)` needs the plant's actual `q̈`: the probe
//! takes it from the true model's forward dynamics, and since
//! `M q̈ + C q̇ + G = τ + f_h`, `F − f_h = τ − (M₀q̈ + C₀q̇ + G₀)`.
//!
//! **Work** (metrics): `W_r = ∫Σᵢ|τᵢ q̇ᵢ|dt`, `W_h = ∫Σᵢ|f_h,i q̇ᵢ|dt` — the
//! mechanical work each side does, counting braking as work too — and the
//! robot's share `W_r/(W_r + W_h)`; the human's work is also split into
//! its positive part (pushing along the motion) and its negative part
//! (braking it), so that a falling robot share can be told apart from a
//! patient who has to fight the robot. `robot_effort_share` uses
//! `∫‖τ‖²dt` and `∫‖f_h‖²dt`. Integrals are trapezoidal over the trace
//! rows.
//!
//! An AAN case also runs its twin with the plain law (same `γ`, `σ`, same
//! everything else) and reports both sides (`*_no_aan`, `*_change`).
//! [`iota_sweep`] runs the AAN law over a list of `ι` (`ι = ∞` is the
//! plain law, the limit of (6.19)).
//!
//! **Choices the thesis leaves open** (stated in the scenario files too):
//! 30 Gaussian nodes on the diagonal of `Z`-space from −1 to 1 (ERRATA
//! ch. 2's layout; node `j` has every component `−1 + 2j/29`), width
//! `ψ = 1`, so that the errors of these runs (`|e(0)| ≤ 0.2`,
//! `|ė(0)| ≤ 0.4`, then a few 0.01) sit among active nodes; `σ = 1e-3`
//! (leak rate `γσ = 0.01 s⁻¹`, time constant five times `t_f`);
//! `ω̂(0) = 0`; the §6.6 human torque read as the same scalar on every
//! joint; the patient's parameters (see `ch6-patient.toml`).
//!
//! **What the AAN term can and cannot do here** (measured by
//! `crates/cli/tests/ch6.rs`): the forgetting term drives `f̂ → 0`, i.e.
//! the robot back to its *nominal* computed torque — not to zero
//! assistance. §6.6's nominal model is `1/0.8 = 1.25` times the true arm,
//! so with a patient and a small `ι` the robot's share of the work falls
//! and the error grows, but the robot's own work does not fall (it rises
//! at `ι = 0.01`): the share falls because the patient's PD works against
//! the offset the over-compensating nominal model leaves, much of it as
//! braking. With a nominal model lighter than the arm the same term does
//! make the robot work less. With §6.6's own `ι = 100` the term has no
//! measurable effect (ERRATA: the rate `γ‖E‖/ι` is ~1e-3 s⁻¹).

use nalgebra::DMatrix;
use shri_aan::{AanConfig, AanController, CentreLayout, NetworkConfig, WeightLaw};
use shri_core::{Analytic, Plant, Reference, ReferenceSource, Term};
use shri_dynamics::{Data, Model, aba, crba, rnea};
use shri_plant::patient::{ErrorNormTorque, Patient, PatientArm};
use shri_plant::{
    DormandPrinceConfig, Integrator, Metrics, Mode, Probe, RigidArm, RunStats, SimConfig, SimError,
    Simulation, Trace,
};

use super::{
    CaseError, CaseRun, column, figure, max_abs_from, outcome_metrics, per_joint, with_limits,
};

/// `scenarios/ch6*.toml`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch6Scenario {
    /// Must be `"assist-as-needed"`.
    pub runner: String,
    /// Name.
    pub name: String,
    /// A bundled robot: the **nominal** model `M₀, C₀, G₀` the controller uses.
    pub robot: String,
    /// The true plant is the nominal one with every body inertia (mass,
    /// first moment, rotational inertia) times this factor (§6.6: 0.8, so
    /// `ΔM = 0.2M₀`, `ΔC = 0.2C₀`, `ΔG = 0.2G₀`).
    pub plant_inertia_scale: f64,
    /// Final time `t_f` (s) (§6.6: 20).
    pub tf: f64,
    /// `q(0)` (rad) (§6.6: [0.2, 0.1]).
    pub q0: Vec<f64>,
    /// `q̇(0)` (rad/s) (§6.6: [0.8, 0.6]).
    pub qd0: Vec<f64>,
    /// `q_d,i(t) = offset + amplitude sin(omega t + phase)`, one per joint
    /// (§6.6: `sin t` on both).
    pub reference: Vec<SineReference>,
    /// `k`: `k_p = k²I`, `k_v = 2kI` (§6.6: 3).
    pub k: f64,
    /// `Q = q_weight · I` of (6.14) (§6.6: 50).
    pub q_weight: f64,
    /// The weight law.
    pub law: LawKind,
    /// `γ` of (6.14), (6.19) (§6.6: 10).
    pub gamma: f64,
    /// `ι` of (6.19) (§6.6: 100); ignored by the plain law.
    pub iota: f64,
    /// σ-modification leakage (ERRATA ch. 6; not in the thesis).
    pub sigma: f64,
    /// Also run the plain-law twin (default: yes for the AAN law).
    #[serde(default)]
    pub compare_without_aan: Option<bool>,
    /// The tracking-error tube reported on: the time after which
    /// `maxᵢ |eᵢ|` stays below it (rad).
    pub error_bound: f64,
    /// The RBF network on `Z = [e; ė]`.
    pub network: NetworkToml,
    /// The human.
    pub human: HumanToml,
    /// The integrator.
    pub solver: SolverToml,
}

/// One joint's desired trajectory.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineReference {
    /// Amplitude (rad).
    pub amplitude: f64,
    /// Angular frequency (rad/s).
    pub omega: f64,
    /// Phase (rad).
    #[serde(default)]
    pub phase: f64,
    /// Offset (rad).
    #[serde(default)]
    pub offset: f64,
}

/// `law = "assist-as-needed"` ((6.19) corrected) or `"plain"` ((6.14)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LawKind {
    /// (6.19) as corrected, with σ-modification.
    AssistAsNeeded,
    /// (6.14) with σ-modification.
    Plain,
}

/// The network: `n_nodes` Gaussians of width `width` on the diagonal
/// `[lo, hi]` of `Z`-space (ERRATA ch. 2's layout).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkToml {
    /// Nodes (§6.6: 30).
    pub n_nodes: usize,
    /// Width `ψ`.
    pub width: f64,
    /// First node's components.
    pub lo: f64,
    /// Last node's components.
    pub hi: f64,
}

/// The human model.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "kebab-case")]
pub enum HumanToml {
    /// §6.6: `f_h,i = bias + k_e‖e‖ + k_ed‖ė‖` on every joint.
    Thesis {
        /// N·m (§6.6: 2).
        bias: f64,
        /// N·m/rad (§6.6: 4).
        k_e: f64,
        /// N·m·s/rad (§6.6: 3).
        k_ed: f64,
    },
    /// The saturated, lagged PD patient.
    Patient {
        /// Stiffness per joint (N·m/rad).
        kp: Vec<f64>,
        /// Damping per joint (N·m·s/rad).
        kd: Vec<f64>,
        /// Torque limit per joint as a fraction of the peak `|τᵢ|` the
        /// movement needs (true model's inverse dynamics along `q_d`).
        limit_fraction: f64,
        /// Reaction time constant `T_r` (s), 0 for none.
        lag: f64,
    },
}

/// Dormand–Prince 5(4) settings and the trace period.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverToml {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Time between trace rows (s).
    pub output_period: f64,
}

/// One row of an [`iota_sweep`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepRow {
    /// `ι` (`+∞`: the plain law (6.14)).
    pub iota: f64,
    /// `W_r/(W_r + W_h)`.
    pub robot_work_share: f64,
    /// `∫‖τ‖²/(∫‖τ‖² + ∫‖f_h‖²)`.
    pub robot_effort_share: f64,
    /// `W_r` (J).
    pub robot_work: f64,
    /// `W_h` (J).
    pub human_work: f64,
    /// The human's braking part of `W_h` (J).
    pub human_negative_work: f64,
    /// `maxᵢ max_t |eᵢ|` over the run (rad).
    pub max_abs_e: f64,
    /// `maxᵢ max_{t ≥ t_f − 5} |eᵢ|` (rad).
    pub max_abs_e_last_5s: f64,
    /// Whether the run reached `t_f`.
    pub completed: bool,
}

fn err(name: &str, e: impl std::fmt::Display) -> CaseError {
    CaseError(format!("{name}: {e}"))
}

/// The human on the plant side, and how to read its torque from the plant
/// state.
#[derive(Debug, Clone)]
enum Human {
    Thesis(ErrorNormTorque),
    Patient(Patient),
}

impl Human {
    fn torque(&self, t: f64, x: &[f64], n: usize, out: &mut [f64]) {
        match self {
            Human::Thesis(h) => h.torque(t, &x[..n], &x[n..2 * n], out),
            Human::Patient(p) => p.torque(t, x, out),
        }
    }
}

/// Everything a run needs that does not depend on the law.
struct Setup {
    sc: Ch6Scenario,
    nominal: Model,
    truth: Model,
    reference: Analytic,
    human: Human,
    n: usize,
    /// Peak `|τᵢ|` along `q_d` (true model), and the patient's limits.
    peak_needed: Vec<f64>,
    patient_limit: Option<Vec<f64>>,
}

fn parse(text: &str) -> Result<Ch6Scenario, CaseError> {
    let sc: Ch6Scenario = toml::from_str(text)
        .map_err(|e| CaseError(format!("ch6 scenario: {}", e.to_string().trim())))?;
    if sc.runner != "assist-as-needed" {
        return Err(err(
            &sc.name,
            format!("runner = '{}', expected 'assist-as-needed'", sc.runner),
        ));
    }
    Ok(sc)
}

fn finite(name: &str, field: &str, v: &[f64]) -> Result<(), CaseError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(err(name, format!("{field}[{i}] = {} is not finite", v[i]))),
        None => Ok(()),
    }
}

fn positive(name: &str, field: &str, v: f64) -> Result<(), CaseError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(err(name, format!("{field} = {v} must be finite and > 0")))
    }
}

/// Checks the file and builds the models, the reference and the human.
fn setup(sc: Ch6Scenario) -> Result<Setup, CaseError> {
    let name = sc.name.clone();
    let urdf = shri_dynamics::robots::ALL
        .iter()
        .find(|(n, _)| *n == sc.robot)
        .map(|(_, u)| *u)
        .ok_or_else(|| err(&name, format!("unknown bundled robot '{}'", sc.robot)))?;
    let nominal = Model::from_urdf_str(urdf).map_err(|e| err(&name, e))?;
    let n = nominal.n_joints();
    for (field, len) in [
        ("q0", sc.q0.len()),
        ("qd0", sc.qd0.len()),
        ("reference", sc.reference.len()),
    ] {
        if len != n {
            return Err(err(
                &name,
                format!(
                    "{field} has {len} entries, the robot '{}' has {n} joints",
                    sc.robot
                ),
            ));
        }
    }
    finite(&name, "q0", &sc.q0)?;
    finite(&name, "qd0", &sc.qd0)?;
    for (i, r) in sc.reference.iter().enumerate() {
        finite(
            &name,
            &format!("reference[{i}] (amplitude, omega, phase, offset)"),
            &[r.amplitude, r.omega, r.phase, r.offset],
        )?;
    }
    positive(&name, "tf", sc.tf)?;
    positive(&name, "plant_inertia_scale", sc.plant_inertia_scale)?;
    positive(&name, "error_bound", sc.error_bound)?;
    positive(&name, "solver.rtol", sc.solver.rtol)?;
    positive(&name, "solver.atol", sc.solver.atol)?;
    positive(&name, "solver.output_period", sc.solver.output_period)?;
    let mut truth = nominal.clone();
    for body in 1..=n {
        truth
            .scale_body_inertia(body, sc.plant_inertia_scale)
            .map_err(|e| err(&name, format!("plant_inertia_scale: {e}")))?;
    }
    let reference = Analytic {
        channels: sc
            .reference
            .iter()
            .map(|r| {
                (
                    r.offset,
                    vec![Term {
                        sine: true,
                        amplitude: r.amplitude,
                        omega: r.omega,
                        phase: r.phase,
                        rate: 0.0,
                    }],
                )
            })
            .collect(),
    };
    // the peak torque the movement needs: true inverse dynamics along q_d
    let peak_needed = peak_torque(&truth, &reference, sc.tf, n).map_err(|e| err(&name, e))?;
    let (human, patient_limit) = match &sc.human {
        HumanToml::Thesis { bias, k_e, k_ed } => (
            Human::Thesis(
                ErrorNormTorque::new(reference.clone(), *bias, *k_e, *k_ed)
                    .map_err(|e| err(&name, format!("human: {e}")))?,
            ),
            None,
        ),
        HumanToml::Patient {
            kp,
            kd,
            limit_fraction,
            lag,
        } => {
            positive(&name, "human.limit_fraction", *limit_fraction)?;
            let limit: Vec<f64> = peak_needed.iter().map(|p| limit_fraction * p).collect();
            let p = Patient::new(
                reference.clone(),
                kp.clone(),
                kd.clone(),
                limit.clone(),
                *lag,
            )
            .map_err(|e| err(&name, format!("human: {e}")))?;
            (Human::Patient(p), Some(limit))
        }
    };
    Ok(Setup {
        sc,
        nominal,
        truth,
        reference,
        human,
        n,
        peak_needed,
        patient_limit,
    })
}

/// `maxₜ |τᵢ(t)|` of `τ = rnea(q_d, q̇_d, q̈_d)` on 4001 points of `[0, t_f]`.
fn peak_torque(
    model: &Model,
    reference: &Analytic,
    tf: f64,
    n: usize,
) -> Result<Vec<f64>, shri_dynamics::Error> {
    let mut data = Data::new(model);
    let mut r = Reference::new(n);
    let mut peak = vec![0.0f64; n];
    let steps = 4000;
    for k in 0..=steps {
        reference.eval(tf * k as f64 / steps as f64, &mut r);
        let tau = rnea(model, &mut data, &r.pos, &r.vel, &r.acc)?;
        for i in 0..n {
            peak[i] = peak[i].max(tau[i].abs());
        }
    }
    Ok(peak)
}

fn law_of(sc: &Ch6Scenario) -> WeightLaw {
    match sc.law {
        LawKind::AssistAsNeeded => WeightLaw::AssistAsNeeded {
            gamma: sc.gamma,
            iota: sc.iota,
            sigma: sc.sigma,
        },
        LawKind::Plain => WeightLaw::Plain {
            gamma: sc.gamma,
            sigma: sc.sigma,
        },
    }
}

fn controller(s: &Setup, law: WeightLaw) -> Result<AanController, CaseError> {
    let net = &s.sc.network;
    let network = NetworkConfig {
        n_nodes: net.n_nodes,
        width: net.width,
        layout: CentreLayout::Diagonal {
            lo: net.lo,
            hi: net.hi,
        },
    };
    let cfg = AanConfig::with_scalar_gains(s.n, s.sc.k, s.sc.q_weight, law, network);
    AanController::new(s.nominal.clone(), cfg).map_err(|e| err(&s.sc.name, e))
}

/// Names of the probe columns, per joint `J` (1-based): `qd_d[J]`, `e[J]`,
/// `ed[J]`, `f[J]`, `fhat[J]`, `fh[J]`, `qdd[J]`, then `norm_w`, `norm_E`,
/// `power_robot`, `power_human`, `power_human_signed`.
fn probe_columns(n: usize) -> Vec<(String, String)> {
    let mut c = vec![];
    for (prefix, unit) in [
        ("qd_d", "rad/s"),
        ("e", "rad"),
        ("ed", "rad/s"),
        ("f", "rad/s^2"),
        ("fhat", "rad/s^2"),
        ("fh", "N m"),
        ("qdd", "rad/s^2"),
    ] {
        for j in 1..=n {
            c.push((format!("{prefix}[{j}]"), unit.to_string()));
        }
    }
    for (name, unit) in [
        ("norm_w", "-"),
        ("norm_E", "-"),
        ("power_robot", "W"),
        ("power_human", "W"),
        ("power_human_signed", "W"),
    ] {
        c.push((name.into(), unit.into()));
    }
    c
}

fn make_probe(s: &Setup, ctrl: AanController) -> Probe {
    let n = s.n;
    let truth = s.truth.clone();
    let nominal = s.nominal.clone();
    let mut tdata = Data::new(&truth);
    let mut ndata = Data::new(&nominal);
    let human = s.human.clone();
    let mut ctrl = ctrl;
    let (mut fh, mut rhs, mut qdd, mut fhat) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut m0 = DMatrix::<f64>::zeros(n, n);
    let mut b = DMatrix::<f64>::zeros(n, 1);
    Box::new(move |t, x, xi, u, r, out| {
        out.fill(f64::NAN);
        let (q, qd) = (&x[..n], &x[n..2 * n]);
        human.torque(t, x, n, &mut fh);
        for i in 0..n {
            rhs[i] = u[i] + fh[i];
        }
        let Ok(a) = aba(&truth, &mut tdata, q, qd, &rhs) else {
            return;
        };
        qdd.copy_from_slice(a);
        // f = M₀⁻¹(F − f_h) = M₀⁻¹(τ − M₀q̈ − C₀q̇ − G₀)   (6.8)
        let Ok(b0) = rnea(&nominal, &mut ndata, q, qd, &qdd) else {
            return;
        };
        for i in 0..n {
            b[(i, 0)] = u[i] - b0[i];
        }
        let Ok(m) = crba(&nominal, &mut ndata, q) else {
            return;
        };
        m0.copy_from(m);
        if shri_dynamics::linalg::cholesky_in_place(&mut m0).is_err() {
            return;
        }
        shri_dynamics::linalg::cholesky_solve_in_place(&m0, &mut b);
        if ctrl.estimate(t, xi, &x[..2 * n], r, &mut fhat).is_err() {
            fhat.fill(f64::NAN);
        }
        let (mut e2, mut p_r, mut p_h, mut p_hs) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            let e = q[i] - r.pos[i];
            let ed = qd[i] - r.vel[i];
            e2 += e * e + ed * ed;
            out[i] = r.vel[i];
            out[n + i] = e;
            out[2 * n + i] = ed;
            out[3 * n + i] = b[(i, 0)];
            out[4 * n + i] = fhat[i];
            out[5 * n + i] = fh[i];
            out[6 * n + i] = qdd[i];
            p_r += (u[i] * qd[i]).abs();
            p_h += (fh[i] * qd[i]).abs();
            p_hs += fh[i] * qd[i];
        }
        out[7 * n] = AanController::weight_norm(xi);
        out[7 * n + 1] = e2.sqrt();
        out[7 * n + 2] = p_r;
        out[7 * n + 3] = p_h;
        out[7 * n + 4] = p_hs;
    })
}

/// One simulation's trace and outcome.
struct RunOut {
    trace: Trace,
    outcome: Result<RunStats, SimError>,
    zeta: f64,
}

fn run_loop<P: Plant>(
    s: &Setup,
    plant: P,
    ctrl: AanController,
    x0: Vec<f64>,
    state_names: Vec<(String, String)>,
) -> Result<RunOut, CaseError> {
    let n = s.n;
    let zeta = ctrl.zeta();
    let probe = make_probe(s, ctrl.clone());
    let cfg = SimConfig {
        duration: s.sc.tf,
        mode: Mode::Continuous {
            integrator: Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(
                s.sc.solver.rtol,
                s.sc.solver.atol,
            )),
            output_period: s.sc.solver.output_period,
        },
        x0,
        xi0: ctrl.initial_state(),
        noise: None,
        state_names: Some(state_names),
        input_names: Some(
            (1..=n)
                .map(|j| (format!("tau[{j}]"), "N m".to_string()))
                .collect(),
        ),
    };
    let mut sim = Simulation::new(plant, ctrl, s.reference.clone(), cfg)
        .map_err(|e| err(&s.sc.name, e))?
        .with_probe(probe_columns(n), probe);
    let outcome = sim.run();
    Ok(RunOut {
        trace: sim.trace().clone(),
        outcome,
        zeta,
    })
}

fn simulate(s: &Setup, law: WeightLaw) -> Result<RunOut, CaseError> {
    let n = s.n;
    let ctrl = controller(s, law)?;
    let mut names: Vec<(String, String)> = (1..=n)
        .map(|j| (format!("q[{j}]"), "rad".to_string()))
        .chain((1..=n).map(|j| (format!("qd[{j}]"), "rad/s".to_string())))
        .collect();
    match &s.human {
        Human::Thesis(h) => {
            let arm = RigidArm::new(s.truth.clone()).with_joint_force(h.clone().into_joint_force());
            let x0 = [s.sc.q0.clone(), s.sc.qd0.clone()].concat();
            run_loop(s, arm, ctrl, x0, names)
        }
        Human::Patient(p) => {
            let arm =
                PatientArm::new(s.truth.clone(), p.clone()).map_err(|e| err(&s.sc.name, e))?;
            let x0 = arm.initial_state(&s.sc.q0, &s.sc.qd0);
            if p.has_lag() {
                names.extend((1..=n).map(|j| (format!("tau_p[{j}]"), "N m".to_string())));
            }
            run_loop(s, arm, ctrl, x0, names)
        }
    }
}

/// Trapezoidal `∫ g dt` over the rows.
fn integral(t: &[f64], g: &[f64]) -> f64 {
    t.windows(2)
        .zip(g.windows(2))
        .map(|(t, g)| 0.5 * (g[0] + g[1]) * (t[1] - t[0]))
        .sum()
}

/// Pearson correlation; 0 when either side has no variance.
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()) as f64;
    if n < 2.0 {
        return 0.0;
    }
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa > 0.0 && sbb > 0.0 {
        sab / (saa * sbb).sqrt()
    } else {
        0.0
    }
}

/// The scalar results of one run (flat names; see the module docs).
fn run_metrics(s: &Setup, out: &RunOut) -> Metrics {
    let (tr, n) = (&out.trace, s.n);
    let mut m = Metrics::default();
    outcome_metrics(&mut m, tr, &out.outcome);
    let t = column(tr, "t");
    let t_end = t.last().copied().unwrap_or(0.0);
    let joints = |prefix: &str| -> Vec<Vec<f64>> {
        (1..=n)
            .map(|j| column(tr, &format!("{prefix}[{j}]")))
            .collect()
    };
    let max_over = |prefix: &str, from: f64| {
        (1..=n).fold(0.0f64, |acc, j| {
            acc.max(max_abs_from(tr, &format!("{prefix}[{j}]"), from))
        })
    };
    m.insert("max_abs_e", max_over("e", 0.0));
    m.insert("max_abs_e_last_5s", max_over("e", t_end - 5.0));
    m.insert("max_abs_ed_last_5s", max_over("ed", t_end - 5.0));
    m.insert(
        "max_norm_E_last_5s",
        max_abs_from(tr, "norm_E", t_end - 5.0),
    );
    m.insert("max_abs_tau", max_over("tau", 0.0));
    m.insert("max_abs_fh", max_over("fh", 0.0));
    m.insert("max_weight_norm", max_abs_from(tr, "norm_w", 0.0));
    m.insert(
        "final_weight_norm",
        column(tr, "norm_w").last().copied().unwrap_or(0.0),
    );
    // the tracking-error tube: first entry, and the time after which it is kept
    let e = joints("e");
    let bound = s.sc.error_bound;
    let e_max: Vec<f64> = (0..t.len())
        .map(|k| e.iter().fold(0.0f64, |a, c| a.max(c[k].abs())))
        .collect();
    m.insert("error_bound", bound);
    let first_in = e_max.iter().position(|v| *v <= bound);
    let last_out = e_max.iter().rposition(|v| *v > bound);
    if let Some(k) = first_in {
        m.insert("error_bound_first_entry", t[k]);
    }
    let kept = match last_out {
        None => Some(0),
        Some(k) if k + 1 < t.len() => Some(k + 1),
        Some(_) => None,
    };
    match kept {
        Some(k) => {
            m.insert("error_bound_entered_at", t[k]);
            m.insert("error_bound_kept", 1.0);
        }
        None => m.insert("error_bound_kept", 0.0),
    }
    // exits after the first entry (0: it entered and stayed)
    if let Some(k0) = first_in {
        let exits = e_max[k0..]
            .windows(2)
            .filter(|w| w[0] <= bound && w[1] > bound)
            .count();
        m.insert("error_bound_exits_after_entry", exits as f64);
    }
    // Theorem 6.1 (i): ‖E‖ ends in the ball of radius ζ‖ε*‖, ε = f − f̂;
    // ε* measured over the last 5 s (after learning)
    let (f, fhat) = (joints("f"), joints("fhat"));
    let eps_last: f64 = (0..t.len())
        .filter(|&k| t[k] >= t_end - 5.0)
        .map(|k| {
            (0..n)
                .map(|i| (f[i][k] - fhat[i][k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    m.insert("zeta", out.zeta);
    m.insert("epsilon_star_last_5s", eps_last);
    m.insert("theory_radius_last_5s", out.zeta * eps_last);
    // f̂ against f (6.8), (6.9)
    let mut corr_min = f64::INFINITY;
    for i in 0..n {
        let c = correlation(&f[i], &fhat[i]);
        corr_min = corr_min.min(c);
        m.insert(format!("uncertainty_correlation_{}", i + 1), c);
    }
    m.insert("uncertainty_correlation", corr_min);
    let tail: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= t_end - 5.0).collect();
    let mut corr_tail = f64::INFINITY;
    for i in 0..n {
        let a: Vec<f64> = tail.iter().map(|&k| f[i][k]).collect();
        let b: Vec<f64> = tail.iter().map(|&k| fhat[i][k]).collect();
        corr_tail = corr_tail.min(correlation(&a, &b));
    }
    m.insert("uncertainty_correlation_last_5s", corr_tail);
    // work and effort
    let (tau, fh, qd) = (joints("tau"), joints("fh"), joints("qd"));
    let power = |g: &dyn Fn(usize) -> f64| -> Vec<f64> { (0..t.len()).map(g).collect() };
    let w_r = integral(&t, &column(tr, "power_robot"));
    let w_h = integral(&t, &column(tr, "power_human"));
    let w_h_pos = integral(
        &t,
        &power(&|k| (0..n).map(|i| (fh[i][k] * qd[i][k]).max(0.0)).sum()),
    );
    let w_h_neg = integral(
        &t,
        &power(&|k| (0..n).map(|i| (-fh[i][k] * qd[i][k]).max(0.0)).sum()),
    );
    let effort_r = integral(&t, &power(&|k| (0..n).map(|i| tau[i][k].powi(2)).sum()));
    let effort_h = integral(&t, &power(&|k| (0..n).map(|i| fh[i][k].powi(2)).sum()));
    m.insert("robot_work", w_r);
    m.insert("human_work", w_h);
    m.insert("human_positive_work", w_h_pos);
    m.insert("human_negative_work", w_h_neg);
    let share = |a: f64, b: f64| if a + b > 0.0 { a / (a + b) } else { 1.0 };
    m.insert("robot_work_share", share(w_r, w_h));
    m.insert("robot_effort", effort_r);
    m.insert("human_effort", effort_h);
    m.insert("robot_effort_share", share(effort_r, effort_h));
    // the configuration, for the record
    m.insert("k", s.sc.k);
    m.insert("gamma", s.sc.gamma);
    m.insert("sigma", s.sc.sigma);
    for (i, p) in s.peak_needed.iter().enumerate() {
        m.insert(format!("peak_torque_needed_{}", i + 1), *p);
    }
    if let Some(limit) = &s.patient_limit {
        for (i, lim) in limit.iter().enumerate() {
            m.insert(format!("patient_torque_limit_{}", i + 1), *lim);
        }
        // rows where some joint's torque is within 1 % of the patient's limit
        let saturated = (0..t.len())
            .filter(|&k| (0..n).any(|i| fh[i][k].abs() >= 0.99 * limit[i]))
            .count();
        m.insert(
            "patient_near_limit_fraction",
            saturated as f64 / t.len().max(1) as f64,
        );
    }
    m
}

/// The figures; `error_bound` is the bound the claims test on `|e|`,
/// `patient_limit` the simulated patient's torque limit per joint.
fn figures(
    name: &str,
    n: usize,
    error_bound: f64,
    patient_limit: Option<&[f64]>,
) -> Vec<(String, shri_plant::plot::PlotSpec)> {
    let names: Vec<String> = (1..=n).map(|j| j.to_string()).collect();
    let desired: Vec<(String, String)> = (0..n)
        .map(|i| (format!("r[{i}]"), format!("q_d{}", i + 1)))
        .collect();
    vec![
        (
            "positions.png".into(),
            figure(
                format!("{name}: desired (dashed) and real positions (Fig. 6.1)"),
                "q (rad)",
                per_joint(&names, "q", "q"),
                desired,
            ),
        ),
        (
            "velocities.png".into(),
            figure(
                format!("{name}: desired (dashed) and real velocities (Fig. 6.2)"),
                "dq/dt (rad/s)",
                velocity_labels(&names, "qd", ""),
                velocity_labels(&names, "qd_d", "_d"),
            ),
        ),
        (
            "errors.png".into(),
            figure(
                format!("{name}: position tracking errors e = q - q_d (Fig. 6.3)"),
                "e (rad)",
                per_joint(&names, "e", "e"),
                vec![],
            )
            .with_limit(
                error_bound,
                format!("±{error_bound} rad (the claims' bound)"),
            ),
        ),
        (
            "velocity_errors.png".into(),
            figure(
                format!("{name}: velocity tracking errors (Fig. 6.4)"),
                "e_dot (rad/s)",
                per_joint(&names, "ed", "e_dot"),
                vec![],
            ),
        ),
        (
            "uncertainty.png".into(),
            figure(
                format!(
                    "{name}: true uncertainty f of (6.8) and its estimate f_hat (dashed) (Fig. 6.5)"
                ),
                "f (rad/s^2)",
                per_joint(&names, "f", "f"),
                per_joint(&names, "fhat", "f_hat"),
            ),
        ),
        (
            "control.png".into(),
            figure(
                format!("{name}: control inputs (Fig. 6.6)"),
                "tau (N m)",
                per_joint(&names, "tau", "tau"),
                vec![],
            ),
        ),
        (
            "human.png".into(),
            with_limits(
                figure(
                    format!("{name}: human torque f_h"),
                    "f_h (N m)",
                    per_joint(&names, "fh", "f_h"),
                    vec![],
                ),
                &patient_limit
                    .unwrap_or_default()
                    .iter()
                    .map(|v| Some(*v))
                    .collect::<Vec<_>>(),
                "patient's limit",
                "N m",
                "f_h",
            ),
        ),
        (
            "weights.png".into(),
            figure(
                format!("{name}: Frobenius norm of the NN weights |w_hat|_F"),
                "|w_hat|_F (-)",
                vec![("norm_w".into(), "|w_hat|_F".into())],
                vec![],
            ),
        ),
        (
            "error_norm.png".into(),
            figure(
                format!("{name}: tracking error norm |E| = |[e; e_dot]|"),
                "|E| (rad, rad/s)",
                vec![("norm_E".into(), "|E|".into())],
                vec![],
            ),
        ),
    ]
}

/// `prefix[J]` of every joint, labelled `dqJ/dt` (`dq_dJ/dt` with
/// `sub = "_d"`): "qd" would read as a desired position.
fn velocity_labels(names: &[String], prefix: &str, sub: &str) -> Vec<(String, String)> {
    names
        .iter()
        .enumerate()
        .map(|(j, n)| (format!("{prefix}[{n}]"), format!("dq{sub}{}/dt", j + 1)))
        .collect()
}

/// Runs a chapter-6 case file's text: the case with its own law and, for
/// the AAN law (unless `compare_without_aan = false`), its plain-law twin,
/// whose results enter the metrics as `*_no_aan` and `*_change`
/// (AAN minus plain).
///
/// # Errors
/// An invalid file (naming the field): unknown keys, sizes of `q0`, `qd0`,
/// `reference` that do not match the robot, non-finite values, a
/// controller configuration [`AanConfig`] refuses (non-Hurwitz gains, `Q`
/// not positive definite, `γ`, `ι` ≤ 0, …), bad patient parameters.
pub fn run(text: &str) -> Result<CaseRun, CaseError> {
    let s = setup(parse(text)?)?;
    let law = law_of(&s.sc);
    // refuse a bad controller configuration before any run (twin included)
    controller(&s, law)?;
    let compare = law.iota().is_some() && s.sc.compare_without_aan.unwrap_or(true);
    let laws: Vec<WeightLaw> = if compare {
        vec![law, law.without_aan()]
    } else {
        vec![law]
    };
    // the two runs on the two cores
    let mut outs =
        shri_plant::monte_carlo::monte_carlo(laws.len(), 0, |i, _| simulate(&s, laws[i]), |_| {})
            .into_iter();
    let main = outs.next().ok_or_else(|| err(&s.sc.name, "no run"))??;
    let mut metrics = run_metrics(&s, &main);
    metrics.insert("aan", if law.iota().is_some() { 1.0 } else { 0.0 });
    if let Some(iota) = law.iota() {
        metrics.insert("iota", iota);
    }
    if let Some(twin) = outs.next() {
        let twin = twin?;
        let tm = run_metrics(&s, &twin);
        for key in [
            "robot_work_share",
            "robot_effort_share",
            "robot_work",
            "human_work",
            "human_positive_work",
            "human_negative_work",
            "max_abs_e",
            "max_abs_e_last_5s",
            "max_abs_tau",
            "max_weight_norm",
            "uncertainty_correlation",
            "completed",
        ] {
            if let (Some(a), Some(b)) = (metrics.get(key), tm.get(key)) {
                metrics.insert(format!("{key}_no_aan"), b);
                metrics.insert(format!("{key}_change"), a - b);
            }
        }
    }
    Ok(CaseRun {
        name: s.sc.name.clone(),
        figures: figures(
            &s.sc.name,
            s.n,
            s.sc.error_bound,
            s.patient_limit.as_deref(),
        ),
        trace: main.trace,
        metrics,
        outcome: main.outcome,
    })
}

/// Runs the case of `text` with the AAN law at each `ι` of `iotas`
/// (`ι = +∞`: the plain law (6.14), the limit of (6.19)), everything else
/// as in the file, on all cores; rows in the order of `iotas`.
///
/// # Errors
/// An invalid file or `ι` (neither `> 0` nor `+∞`), naming it.
pub fn iota_sweep(text: &str, iotas: &[f64]) -> Result<Vec<SweepRow>, CaseError> {
    let s = setup(parse(text)?)?;
    let laws: Vec<WeightLaw> = iotas
        .iter()
        .map(|&iota| {
            if iota == f64::INFINITY {
                WeightLaw::Plain {
                    gamma: s.sc.gamma,
                    sigma: s.sc.sigma,
                }
            } else {
                WeightLaw::AssistAsNeeded {
                    gamma: s.sc.gamma,
                    iota,
                    sigma: s.sc.sigma,
                }
            }
        })
        .collect();
    for law in &laws {
        controller(&s, *law)?;
    }
    shri_plant::monte_carlo::monte_carlo(
        laws.len(),
        0,
        |i, _| {
            let out = simulate(&s, laws[i])?;
            let m = run_metrics(&s, &out);
            let g = |k: &str| m.get(k).unwrap_or(f64::NAN);
            Ok(SweepRow {
                iota: iotas[i],
                robot_work_share: g("robot_work_share"),
                robot_effort_share: g("robot_effort_share"),
                robot_work: g("robot_work"),
                human_work: g("human_work"),
                human_negative_work: g("human_negative_work"),
                max_abs_e: g("max_abs_e"),
                max_abs_e_last_5s: g("max_abs_e_last_5s"),
                completed: out.outcome.is_ok(),
            })
        },
        |_| {},
    )
    .into_iter()
    .collect()
}

/// The sweep as a markdown table.
pub fn sweep_table(rows: &[SweepRow]) -> String {
    let mut s = String::from(
        "| ι | robot work share | robot effort share | W_r (J) | W_h (J) | of which braking (J) | max \\|e\\| (rad) | max \\|e\\| last 5 s (rad) | completed |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let iota = if r.iota.is_infinite() {
            "∞ (plain (6.14))".to_string()
        } else {
            format!("{}", r.iota)
        };
        s.push_str(&format!(
            "| {iota} | {:.4} | {:.4} | {:.1} | {:.1} | {:.1} | {:.4} | {:.4} | {} |\n",
            r.robot_work_share,
            r.robot_effort_share,
            r.robot_work,
            r.human_work,
            r.human_negative_work,
            r.max_abs_e,
            r.max_abs_e_last_5s,
            if r.completed { "yes" } else { "no" }
        ));
    }
    s
}
