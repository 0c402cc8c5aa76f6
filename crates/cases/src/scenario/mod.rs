//! Scenario files: one TOML schema for every case study.
//!
//! Every file names the robot, the duration, how the loop runs and where
//! it starts; the **controller's `kind` picks the runner** (and with it the
//! plant the case needs); every other table is optional and read only by
//! the runners that use it — a table a runner does not use is an error
//! naming it, never silently ignored. Unknown fields are errors naming the
//! field and the line.
//!
//! | table | what | read by |
//! |---|---|---|
//! | `name`, `robot`, `duration` | the case, a bundled robot or a URDF path relative to the file, `t_f` (s) | all |
//! | `[mode]` | `kind = "sampled"` (`period`, `substeps`) or `"continuous"` (`integrator = "rk4"` with `h`, or `"dormand-prince"` with `rtol`, `atol`; `output_period`) | all |
//! | `[initial]` | `q`, `qd` (joint space), `current` (motors); or `x`, `x_dot`, `elbow` (task space); or `offset` from the planned start | all |
//! | `[[reference]]` | per channel: `constant` + Σ `A e^{λt} sin/cos(ωt + φ)` | all but `idre-position` |
//! | `[controller]` | `kind` = `computed-torque-pd`, `tan-blf` (ch. 2), `sec-blf` (ch. 3), `impedance` (ch. 4), `idre-position` (ch. 5), `aan` (ch. 6) | all |
//! | `[constraints]` | `centre` + `laws` ((2.45), (3.34)), `velocity_limit` (ch. 3), `[constraints.workspace]` (intervals from geometry) | `tan-blf`, `sec-blf` |
//! | `[disturbance]`, `[[motors]]`, `torque_limit`, `torque_saturation`, `[noise]`, `plant_inertia_scale` | the plant: `d_r`, `f`, `d_a` as expressions ([`crate::expr`]), DC motors (2.2), `T_max tanh(τ/T_max)` (3.7) or a clamp, measurement noise, model error (one factor, or one per body) | joint-space runners |
//! | `[safety]` | the sampled-data safety filter on a joint-space controller's torques or motor voltages ([`crate::safety`]): `enabled`, `authority`, `relative_margin`, `absolute_margin`, `velocity_limit` (with `[constraints]` laws), `slew` (with motors) | joint-space runners, sampled, no human |
//! | `[human]` | `kind` = `limb` ((4.4)), `error-norm` (§6.6's `f_h`), `patient` (a saturated, lagged PD) | `impedance`, `aan` |
//! | `[task]` | the end-effector `frame` and the world `axes` of the task coordinates | `impedance`, `idre-position` |
//! | `[plan]` | the iDRE interaction plan of §5.5 | `idre-position` |
//! | `[feasibility]` | the §3.4 design check of the file's controller (`shri feasibility FILE`) | `sec-blf` |
//! | `[monte_carlo]` | how the runs of `shri sim --monte-carlo` differ | joint-space runners |
//! | `[case]` | runner options: `compare_barrier` (ch. 3), `fixed_impedance`, `compare_fixed` (ch. 4), `compare_without_aan`, `error_bound` (ch. 6) | as named |
//!
//! ```toml
//! name = "ct-pd-two-link"
//! robot = "two_link_ch4"
//! duration = 5.0
//! [mode]
//! kind = "sampled"
//! period = 0.001
//! substeps = 4
//! [initial]
//! q = [0.2, 0.9]
//! qd = [0.0, 0.0]
//! [[reference]]
//! constant = 0.5
//! terms = [{ fn = "sin", amplitude = 0.4, omega = 1.5 }]
//! [[reference]]
//! constant = 0.8
//! [controller]
//! kind = "computed-torque-pd"
//! kp = [25.0, 25.0]
//! kd = [10.0, 10.0]
//! ```

mod sections;

use std::path::Path;

use serde::Deserialize;
use shri_core::{Analytic, Term};
use shri_dynamics::{Model, robots};

pub use sections::{
    AanSpec, CaseOptions, ChannelSpec, ConstraintsSpec, ControllerSpec, DisturbanceSpec, Elbow,
    HumanSpec, ImpedanceSpec, InitialSpec, LawKind, ModeSpec, MonteCarloSpec, MotorSpec, NoiseSpec,
    PlanSpec, PositionSpec, RegionSpec, TaskSpec, TermSpec, TrackedSpec, WorkspaceSpec,
};

use crate::CaseError;

/// A scenario file (see the module docs for the tables).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name (used in outputs).
    pub name: String,
    /// A bundled robot name (`rrp`, `two_link_ch4`, …) or a URDF path
    /// relative to the scenario file. With `plant_inertia_scale`, the
    /// controller's nominal model.
    pub robot: String,
    /// Duration `t_f` (s).
    pub duration: f64,
    /// How plant and controller are integrated.
    pub mode: ModeSpec,
    /// The initial state.
    #[serde(default)]
    pub initial: InitialSpec,
    /// Per channel (joint, or task coordinate for `impedance`): the desired
    /// trajectory.
    #[serde(default)]
    pub reference: Vec<ChannelSpec>,
    /// The controller; its `kind` picks the runner.
    pub controller: ControllerSpec,
    /// Constraint intervals of a constrained controller.
    #[serde(default)]
    pub constraints: Option<ConstraintsSpec>,
    /// Disturbances and interaction forces as expressions of `t`, `q`, `qd`
    /// ([`crate::expr`]).
    #[serde(default)]
    pub disturbance: Option<DisturbanceSpec>,
    /// DC motors per joint (thesis (2.2)); without them the input is the
    /// joint torque.
    #[serde(default)]
    pub motors: Option<Vec<MotorSpec>>,
    /// Smooth joint-torque limits `T_max tanh(τ/T_max)` of (3.7) per joint
    /// (torque-driven plants only; N m or N).
    #[serde(default)]
    pub torque_limit: Option<Vec<f64>>,
    /// How `torque_limit` limits: `"tanh"` (the default, the thesis's
    /// smooth (3.7)) or `"clamp"` (a drive's hard effort limit).
    #[serde(default)]
    pub torque_saturation: Option<TorqueSaturation>,
    /// The simulated plant is the robot with every body inertia (mass,
    /// first moment, rotational inertia) times this factor; the controllers
    /// that use a model keep the robot as their nominal model (§6.6: 0.8).
    /// Or one factor per body (`[1.1, 0.9, …]`, a Monte-Carlo draw).
    #[serde(default)]
    pub plant_inertia_scale: Option<InertiaScale>,
    /// The human coupled to the robot.
    #[serde(default)]
    pub human: Option<HumanSpec>,
    /// Task coordinates: the end-effector frame and world axes.
    #[serde(default)]
    pub task: Option<TaskSpec>,
    /// The chapter-5 interaction plan.
    #[serde(default)]
    pub plan: Option<PlanSpec>,
    /// The §3.4 design feasibility problem of the file's chapter-3
    /// controller (read by `shri feasibility`).
    #[serde(default)]
    pub feasibility: Option<shri_blf::feasibility::FeasibilityProblem>,
    /// Measurement noise (sampled mode).
    #[serde(default)]
    pub noise: Option<NoiseSpec>,
    /// Variations for Monte-Carlo sweeps.
    #[serde(default)]
    pub monte_carlo: Option<MonteCarloSpec>,
    /// The sampled-data safety filter ([`crate::safety`]).
    #[serde(default)]
    pub safety: Option<crate::safety::SafetySpec>,
    /// Runner options.
    #[serde(default)]
    pub case: CaseOptions,
}

/// `torque_saturation`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TorqueSaturation {
    /// `T tanh(τ/T)` (3.7).
    Tanh,
    /// `clamp(τ, −T, T)`.
    Clamp,
}

/// `plant_inertia_scale`: one factor for every body, or one per body
/// (body `i + 1` is joint `i`'s child link).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum InertiaScale {
    /// The same factor for every body.
    Uniform(f64),
    /// One factor per moving body.
    PerBody(Vec<f64>),
}

/// A section of a scenario file, for [`Scenario::only`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Section {
    /// `[[reference]]`.
    Reference,
    /// `[constraints]`.
    Constraints,
    /// `[disturbance]`.
    Disturbance,
    /// `[[motors]]`.
    Motors,
    /// `torque_limit`.
    TorqueLimit,
    /// `plant_inertia_scale`.
    PlantInertiaScale,
    /// `[human]`.
    Human,
    /// `[task]`.
    Task,
    /// `[plan]`.
    Plan,
    /// `[feasibility]`.
    Feasibility,
    /// `[noise]`.
    Noise,
    /// `[monte_carlo]`.
    MonteCarlo,
    /// `[safety]`.
    Safety,
}

impl Section {
    /// The name in the file.
    pub fn name(self) -> &'static str {
        match self {
            Section::Reference => "[[reference]]",
            Section::Constraints => "[constraints]",
            Section::Disturbance => "[disturbance]",
            Section::Motors => "[[motors]]",
            Section::TorqueLimit => "torque_limit",
            Section::PlantInertiaScale => "plant_inertia_scale",
            Section::Human => "[human]",
            Section::Task => "[task]",
            Section::Plan => "[plan]",
            Section::Feasibility => "[feasibility]",
            Section::Noise => "[noise]",
            Section::MonteCarlo => "[monte_carlo]",
            Section::Safety => "[safety]",
        }
    }
}

/// The sections a joint-space runner reads (the plant of
/// [`crate::system`]'s joint-space builder).
pub const JOINT_PLANT: &[Section] = &[
    Section::Reference,
    Section::Disturbance,
    Section::Motors,
    Section::TorqueLimit,
    Section::PlantInertiaScale,
    Section::Noise,
    Section::MonteCarlo,
    Section::Safety,
];

impl Scenario {
    /// Parses a scenario.
    ///
    /// # Errors
    /// The TOML parser's message (which names the line, the key and, for an
    /// unknown field, the accepted ones).
    pub fn from_toml_str(text: &str) -> Result<Scenario, CaseError> {
        toml::from_str(text).map_err(|e| CaseError(format!("scenario: {}", e.to_string().trim())))
    }

    /// The `kind` of the controller table (the runner).
    pub fn kind(&self) -> &'static str {
        self.controller.kind()
    }

    /// `Err` naming the first section present that is not in `allowed`
    /// (the runner of this file's controller does not read it).
    ///
    /// # Errors
    /// The section and the runner.
    pub fn only(&self, allowed: &[Section]) -> Result<(), CaseError> {
        let present = [
            (Section::Reference, !self.reference.is_empty()),
            (Section::Constraints, self.constraints.is_some()),
            (Section::Disturbance, self.disturbance.is_some()),
            (Section::Motors, self.motors.is_some()),
            (Section::TorqueLimit, self.torque_limit.is_some()),
            (
                Section::PlantInertiaScale,
                self.plant_inertia_scale.is_some(),
            ),
            (Section::Human, self.human.is_some()),
            (Section::Task, self.task.is_some()),
            (Section::Plan, self.plan.is_some()),
            (Section::Feasibility, self.feasibility.is_some()),
            (Section::Noise, self.noise.is_some()),
            (Section::MonteCarlo, self.monte_carlo.is_some()),
            (Section::Safety, self.safety.is_some()),
        ];
        match present
            .iter()
            .find(|(s, here)| *here && !allowed.contains(s))
        {
            Some((s, _)) => Err(self.err(format!(
                "{} is not read by the '{}' runner: remove it",
                s.name(),
                self.kind()
            ))),
            None => Ok(()),
        }
    }

    /// The same scenario with its controller sampled at `hz` (`[mode]`
    /// `period = 1/hz`, the substeps kept).
    ///
    /// # Errors
    /// A rate that is not positive and finite, or a continuous scenario.
    pub fn at_rate(mut self, hz: f64) -> Result<Scenario, CaseError> {
        if !(hz.is_finite() && hz > 0.0) {
            return Err(self.err(format!("--rate {hz}: must be positive and finite")));
        }
        match &mut self.mode {
            ModeSpec::Sampled { period, .. } => *period = 1.0 / hz,
            ModeSpec::Continuous { .. } => {
                return Err(self.err(
                    "--rate: the scenario is continuous ([mode] kind = \"continuous\" has no period)",
                ));
            }
        }
        Ok(self)
    }

    /// An error of this scenario: its name, then `e`.
    pub fn err(&self, e: impl std::fmt::Display) -> CaseError {
        CaseError(format!("{}: {e}", self.name))
    }

    /// The scenario of run `seed` of a sweep: `q(0)` drawn in
    /// `q(0) ± q0_spread` (within the joint limits) and the noise seed
    /// replaced by `seed`.
    pub fn varied(&self, model: &Model, seed: u64) -> Scenario {
        let mut s = self.clone();
        let spread = self.monte_carlo.as_ref().map_or(0.0, |m| m.q0_spread);
        let mut rng = shri_core::rng::SplitMix64::new(seed);
        for (q, j) in s.initial.q.iter_mut().zip(model.joints()) {
            *q = (*q + rng.range(-spread, spread)).clamp(j.limits.lower, j.limits.upper);
        }
        if let Some(n) = &mut s.noise {
            n.seed = seed;
        }
        s
    }

    /// The `[[reference]]` channels as an [`Analytic`] reference.
    ///
    /// # Errors
    /// An unknown term function or a non-finite coefficient, naming the field.
    pub fn analytic_reference(&self) -> Result<Analytic, CaseError> {
        let mut channels = Vec::with_capacity(self.reference.len());
        for (i, ch) in self.reference.iter().enumerate() {
            let mut terms = Vec::with_capacity(ch.terms.len());
            if !ch.constant.is_finite() {
                return Err(self.err(format!("reference[{i}].constant: not finite")));
            }
            for (k, t) in ch.terms.iter().enumerate() {
                let sine = match t.function.as_str() {
                    "sin" => true,
                    "cos" => false,
                    other => {
                        return Err(self.err(format!(
                            "reference[{i}].terms[{k}].fn: '{other}' (expected \"sin\" or \"cos\")"
                        )));
                    }
                };
                for (name, v) in [
                    ("amplitude", t.amplitude),
                    ("omega", t.omega),
                    ("phase", t.phase),
                    ("rate", t.rate),
                ] {
                    if !v.is_finite() {
                        return Err(
                            self.err(format!("reference[{i}].terms[{k}].{name}: not finite"))
                        );
                    }
                }
                terms.push(Term {
                    sine,
                    amplitude: t.amplitude,
                    omega: t.omega,
                    phase: t.phase,
                    rate: t.rate,
                });
            }
            channels.push((ch.constant, terms));
        }
        Ok(Analytic { channels })
    }

    /// The sampling period and substeps of a sampled scenario.
    pub fn sampled_period(&self) -> Option<(f64, usize)> {
        match self.mode {
            ModeSpec::Sampled { period, substeps } => Some((period, substeps)),
            ModeSpec::Continuous { .. } => None,
        }
    }
}

/// The robot a scenario names: a bundled one, or a URDF file relative to
/// the scenario's folder `dir` (mimic joints independent; the file's
/// warnings printed on stderr, `warning: FILE: …`).
///
/// # Errors
/// An unreadable or invalid URDF, naming the file.
pub fn robot_model(robot: &str, dir: &Path) -> Result<Model, CaseError> {
    if let Some((_, urdf)) = robots::ALL.iter().find(|(name, _)| *name == robot) {
        return Model::from_urdf_str(urdf)
            .map_err(|e| CaseError(format!("bundled robot '{robot}': {e}")));
    }
    // a user's URDF: its warnings (what was ignored or accepted within a
    // tolerance) on stderr, as `shri dynamics info` prints them
    let p = dir.join(robot);
    Ok(crate::dynamics::load_model_with(&p, shri_dynamics::UrdfOptions::default())?.model)
}

/// A scenario file and the robot it names.
///
/// # Errors
/// Unreadable or invalid files, naming the path and field.
pub fn load(path: &Path) -> Result<(Scenario, Model), CaseError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| CaseError(format!("{}: {e}", path.display())))?;
    let scenario = Scenario::from_toml_str(&text)
        .map_err(|e| CaseError(format!("{}: {e}", path.display())))?;
    let model = robot_model(&scenario.robot, path.parent().unwrap_or(Path::new(".")))?;
    Ok((scenario, model))
}

/// A scenario's text and the bundled robot it names (a URDF path is read
/// relative to the working directory).
///
/// # Errors
/// Invalid text or robot, naming the field.
pub fn parse(text: &str) -> Result<(Scenario, Model), CaseError> {
    let scenario = Scenario::from_toml_str(text)?;
    let model = robot_model(&scenario.robot, Path::new("."))?;
    Ok((scenario, model))
}
