//! `kind = "aan"`, the chapter-6 cases (§6.6, ERRATA ch. 6): the assist-as-needed
//! controller (6.10) with the law (6.19) as corrected — or the plain law
//! (6.14), both with σ-modification — on the two-link arm whose nominal
//! model is the ERRATA `M₀, C₀, G₀` (`two_link_ch6`) and whose true model
//! has every body inertia scaled by 0.8 (`ΔM = M₀ − M = 0.2M₀`,
//! `ΔC = 0.2C₀`, `ΔG = 0.2G₀`, as §6.6 assumes).
//!
//! The human is either the §6.6 interaction torque `f_h = 2 + 4‖e‖ + 3‖ė‖`
//! on every joint ([`ErrorNormTorque`], `[human] kind = "error-norm"`), or a
//! simulated patient ([`Patient`], `kind = "patient"`): a PD toward `q_d(t)` saturated
//! at a torque limit set as a fraction of the peak torque the movement
//! needs (the true model's inverse dynamics along `q_d`), through a
//! first-order reaction lag.
//!
//! The nominal model is the file's `robot`, the true plant that robot with
//! `plant_inertia_scale` (§6.6: 0.8). The thesis gives neither the RBF
//! centres and width nor a σ: the files choose them and say why.
//!
//! **Signals** (trace columns per joint `J`, units in the header): `q`, `qd`
//! (states), `tau_p` (the patient's lagged torque, a plant state), `u`
//! (the command τ),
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
//! everything else) and reports both sides (`*_no_aan`, `*_change`),
//! unless `[case] compare_without_aan = false`; `[case] error_bound` is the
//! tube the tracking error is reported on.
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
//! **What the AAN term can and cannot do here** (measured by the
//! end-to-end tests, `tests/it/ch6.rs`): the forgetting term drives `f̂ → 0`, i.e.
//! the robot back to its *nominal* computed torque — not to zero
//! assistance. §6.6's nominal model is `1/0.8 = 1.25` times the true arm,
//! so with a patient and a small `ι` the robot's share of the work falls
//! and the error grows, but the robot's own work does not fall (it rises
//! at `ι = 0.01`): the share falls because the patient's PD works against
//! the offset the over-compensating nominal model leaves, much of it as
//! braking. With a nominal model lighter than the arm the same term does
//! make the robot work less. With §6.6's own `ι = 100` the term has no
//! measurable effect (ERRATA: the rate `γ‖E‖/ι` is ~1e-3 s⁻¹).

mod figures;
mod metrics;

use shri_aan::{AanConfig, AanController, WeightLaw};
use shri_core::{Analytic, Reference, ReferenceSource};
use shri_dynamics::{Data, Model, aba, mass_matrix_solve, rnea};
use shri_plant::patient::{ErrorNormTorque, Patient};
use shri_plant::{Probe, RunStats, SimError, Trace};

use crate::CaseError;
use crate::run::CaseRun;
use crate::scenario::{AanSpec, ControllerSpec, HumanSpec, LawKind, Scenario, Section};
use crate::system::{self, JointHuman, System};

pub use figures::figures;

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
pub struct Setup {
    sc: Scenario,
    spec: AanSpec,
    nominal: Model,
    truth: Model,
    human: Human,
    n: usize,
    error_bound: f64,
    /// Peak `|τᵢ|` along `q_d` (true model), and the patient's limits.
    peak_needed: Vec<f64>,
    patient_limit: Option<Vec<f64>>,
}

fn positive(sc: &Scenario, field: &str, v: f64) -> Result<(), CaseError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(sc.err(format!("{field} = {v} must be finite and > 0")))
    }
}

impl Setup {
    /// Checks the file and builds the models, the reference and the human.
    ///
    /// # Errors
    /// A table this runner does not read, sizes of `initial.q`,
    /// `initial.qd`, `reference` that do not match the robot, non-finite
    /// values, a missing `[human]` or `case.error_bound`, bad patient
    /// parameters, naming the field.
    pub fn new(sc: &Scenario, model: &Model) -> Result<Setup, CaseError> {
        let ControllerSpec::Aan(spec) = &sc.controller else {
            return Err(sc.err("not an aan scenario"));
        };
        sc.only(&[
            Section::Reference,
            Section::PlantInertiaScale,
            Section::Human,
        ])?;
        sc.case
            .only(&["compare_without_aan", "error_bound"])
            .map_err(|e| sc.err(e))?;
        let nominal = model.clone();
        let n = nominal.n_joints();
        for (field, len) in [
            ("initial.q", sc.initial.q.len()),
            ("initial.qd", sc.initial.qd.len()),
            ("reference", sc.reference.len()),
        ] {
            if len != n {
                return Err(sc.err(format!(
                    "{field} has {len} entries, the robot '{}' has {n} joints",
                    sc.robot
                )));
            }
        }
        positive(sc, "duration", sc.duration)?;
        let error_bound = sc
            .case
            .error_bound
            .ok_or_else(|| sc.err("case.error_bound is required by the aan runner"))?;
        positive(sc, "case.error_bound", error_bound)?;
        let truth = system::truth(sc, &nominal)?;
        let reference = sc.analytic_reference()?;
        // the peak torque the movement needs: true inverse dynamics along q_d
        let peak_needed = peak_torque(&truth, &reference, sc.duration, n).map_err(|e| sc.err(e))?;
        let (human, patient_limit) = match &sc.human {
            Some(HumanSpec::ErrorNorm { bias, k_e, k_ed }) => (
                Human::Thesis(
                    ErrorNormTorque::new(reference.clone(), *bias, *k_e, *k_ed)
                        .map_err(|e| sc.err(format!("human: {e}")))?,
                ),
                None,
            ),
            Some(HumanSpec::Patient {
                kp,
                kd,
                limit_fraction,
                lag,
            }) => {
                positive(sc, "human.limit_fraction", *limit_fraction)?;
                let limit: Vec<f64> = peak_needed.iter().map(|p| limit_fraction * p).collect();
                let p = Patient::new(
                    reference.clone(),
                    kp.clone(),
                    kd.clone(),
                    limit.clone(),
                    *lag,
                )
                .map_err(|e| sc.err(format!("human: {e}")))?;
                (Human::Patient(p), Some(limit))
            }
            Some(HumanSpec::Limb { .. }) => {
                return Err(sc.err(
                    "human: the limb (4.4) holds a task-space end effector (the impedance runner)",
                ));
            }
            None => {
                return Err(sc.err(
                    "[human] (kind = \"error-norm\" or \"patient\") is required by the aan runner",
                ));
            }
        };
        Ok(Setup {
            sc: sc.clone(),
            spec: spec.clone(),
            nominal,
            truth,
            human,
            n,
            error_bound,
            peak_needed,
            patient_limit,
        })
    }

    /// The file's weight law.
    pub fn law(&self) -> WeightLaw {
        let s = &self.spec;
        match s.law {
            LawKind::AssistAsNeeded => WeightLaw::AssistAsNeeded {
                gamma: s.gamma,
                iota: s.iota,
                sigma: s.sigma,
            },
            LawKind::Plain => WeightLaw::Plain {
                gamma: s.gamma,
                sigma: s.sigma,
            },
        }
    }

    fn controller(&self, law: WeightLaw) -> Result<AanController, CaseError> {
        let cfg = AanConfig::with_scalar_gains(
            self.n,
            self.spec.k,
            self.spec.q_weight,
            law,
            self.spec.network.clone(),
        );
        AanController::new(self.nominal.clone(), cfg).map_err(|e| self.sc.err(e))
    }

    /// The closed loop with `law` (the file's when `None`).
    ///
    /// # Errors
    /// A configuration [`AanConfig`] refuses, the plant's errors.
    pub fn system(&self, law: Option<WeightLaw>) -> Result<System, CaseError> {
        let ctrl = self.controller(law.unwrap_or_else(|| self.law()))?;
        let xi0 = ctrl.initial_state();
        let human = match &self.human {
            Human::Thesis(h) => JointHuman::ErrorNorm(h.clone()),
            Human::Patient(p) => JointHuman::Patient(p.clone()),
        };
        let plant = system::joint_plant(&self.sc, &self.nominal, Some(human))?;
        system::joint_system(&self.sc, &self.nominal, plant, ctrl, xi0)
    }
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

/// Names of the probe columns, per joint `J`: `qd_d[J]`, `e[J]`,
/// `ed[J]`, `f[J]`, `fhat[J]`, `fh[J]`, `qdd[J]`, then `norm_w`, `norm_E`,
/// `power_robot`, `power_human`, `power_human_signed`.
fn probe_columns(names: &[String]) -> Vec<(String, String)> {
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
        for j in names {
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
    let mut b = vec![0.0; n];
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
            b[i] = u[i] - b0[i];
        }
        if mass_matrix_solve(&nominal, &mut ndata, q, &mut b).is_err() {
            return;
        }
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
            out[3 * n + i] = b[i];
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

fn simulate(s: &Setup, law: WeightLaw) -> Result<RunOut, CaseError> {
    let ctrl = s.controller(law)?;
    let zeta = ctrl.zeta();
    let probe = make_probe(s, ctrl);
    let names = s.nominal.joint_names().to_vec();
    let mut sim = s
        .system(Some(law))?
        .simulation()?
        .with_probe(probe_columns(&names), probe);
    let outcome = sim.run();
    Ok(RunOut {
        trace: sim.trace().clone(),
        outcome,
        zeta,
    })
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
pub fn run(sc: &Scenario, model: &Model) -> Result<CaseRun, CaseError> {
    let s = Setup::new(sc, model)?;
    let law = s.law();
    // refuse a bad controller configuration before any run (twin included)
    s.controller(law)?;
    let compare = law.iota().is_some() && sc.case.compare_without_aan.unwrap_or(true);
    let laws: Vec<WeightLaw> = if compare {
        vec![law, law.without_aan()]
    } else {
        vec![law]
    };
    // the two runs on the two cores
    let mut outs =
        crate::sweep::monte_carlo(laws.len(), 0, |i, _| simulate(&s, laws[i]), |_| {}).into_iter();
    let main = outs.next().ok_or_else(|| sc.err("no run"))??;
    let mut metrics = metrics::run_metrics(&s, &main);
    metrics.insert("aan", if law.iota().is_some() { 1.0 } else { 0.0 });
    if let Some(iota) = law.iota() {
        metrics.insert("iota", iota);
    }
    if let Some(twin) = outs.next() {
        let twin = twin?;
        let tm = metrics::run_metrics(&s, &twin);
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
        name: sc.name.clone(),
        figures: figures(
            &sc.name,
            s.nominal.joint_names(),
            s.error_bound,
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
pub fn iota_sweep(sc: &Scenario, model: &Model, iotas: &[f64]) -> Result<Vec<SweepRow>, CaseError> {
    let s = Setup::new(sc, model)?;
    let laws: Vec<WeightLaw> = iotas
        .iter()
        .map(|&iota| {
            if iota == f64::INFINITY {
                WeightLaw::Plain {
                    gamma: s.spec.gamma,
                    sigma: s.spec.sigma,
                }
            } else {
                WeightLaw::AssistAsNeeded {
                    gamma: s.spec.gamma,
                    iota,
                    sigma: s.spec.sigma,
                }
            }
        })
        .collect();
    for law in &laws {
        s.controller(*law)?;
    }
    crate::sweep::monte_carlo(
        laws.len(),
        0,
        |i, _| {
            let out = simulate(&s, laws[i])?;
            let m = metrics::run_metrics(&s, &out);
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
