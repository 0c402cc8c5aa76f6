//! TOML scenario files (feature `scenario`): a robot, its plant options, a
//! reference made of sin/cos/exp terms, a controller, a duration and rates.
//! Unknown fields, wrong sizes, non-positive physical constants and an
//! initial state outside the joint limits are errors naming the field.
//!
//! ```toml
//! name = "ct-pd-two-link"
//! robot = "two_link_ch4"          # a bundled robot, or a URDF path relative to the file
//! duration = 5.0
//! [mode]
//! kind = "sampled"                # or "continuous" (integrator = "rk4" | "dormand-prince")
//! period = 0.001
//! substeps = 4
//! [initial]
//! q = [0.2, 0.9]
//! qd = [0.0, 0.0]
//! [[reference]]                   # one table per joint: constant + Σ A e^{λt} sin|cos(ωt + φ)
//! constant = 0.5
//! terms = [{ fn = "sin", amplitude = 0.4, omega = 1.5 }]
//! [[reference]]
//! constant = 0.8
//! [controller]
//! kind = "computed-torque-pd"
//! kp = [25.0, 25.0]
//! kd = [10.0, 10.0]
//! ```

use serde::Deserialize;
use shri_core::{Analytic, ControlError, Controller, Plant, Reference, Term};
use shri_dynamics::Model;

use crate::{
    ComputedTorquePd, DormandPrinceConfig, Integrator, Metrics, Mode, MotorArm, MotorParams, Noise,
    RigidArm, Saturation, SimConfig, SimError, Simulation, Trace,
};

/// A scenario file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name (used in outputs).
    pub name: String,
    /// A bundled robot name (`rrp`, `two_link_ch4`, …) or a URDF path relative to the scenario file.
    pub robot: String,
    /// Duration (s).
    pub duration: f64,
    /// Execution mode.
    pub mode: ModeSpec,
    /// Initial state.
    pub initial: InitialSpec,
    /// Per joint: the desired trajectory.
    pub reference: Vec<ChannelSpec>,
    /// The controller: a table with a `kind`. shri-plant builds its own
    /// ([`ControllerSpec`]) with [`Scenario::build`]; other crates' controllers
    /// are built by their users and attached with [`Scenario::build_with`].
    pub controller: toml::Table,
    /// Options for the case runner that runs this file (e.g. a comparison
    /// run); shri-plant ignores it.
    #[serde(default)]
    pub case: Option<toml::Table>,
    /// Constraint intervals for a constrained controller (read by that
    /// controller's crate, e.g. shri-blf's bounds; shri-plant ignores it).
    #[serde(default)]
    pub constraints: Option<toml::Table>,
    /// Disturbances and interaction forces as expressions of `t`, `q`, `qd`
    /// ([`crate::expr`]).
    #[serde(default)]
    pub disturbance: Option<DisturbanceSpec>,
    /// DC motors per joint (thesis (2.2)); without them the input is the joint torque.
    #[serde(default)]
    pub motors: Option<Vec<MotorSpec>>,
    /// Smooth joint-torque limits `T_max tanh(τ/T_max)` of (3.7) per joint
    /// (torque-driven plants only; N m or N).
    #[serde(default)]
    pub torque_limit: Option<Vec<f64>>,
    /// Measurement noise (sampled mode).
    #[serde(default)]
    pub noise: Option<NoiseSpec>,
    /// Variations for Monte-Carlo sweeps.
    #[serde(default)]
    pub monte_carlo: Option<MonteCarloSpec>,
}

/// `[disturbance]`: per joint, expressions of `t`, `q[i]`, `qd[i]`,
/// `norm(q)`, `norm(qd)` ([`crate::expr`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSpec {
    /// `d_r(t, q, q̇)` of (2.1) (N m or N), subtracted from the joint torques.
    #[serde(default)]
    pub joint: Option<Vec<String>>,
    /// `f` of (2.1), the environmental force on the joints, subtracted like `d_r`.
    #[serde(default)]
    pub force: Option<Vec<String>>,
    /// `d_a(t)` of (2.2) (V), subtracted from the armature voltages (motors only).
    #[serde(default)]
    pub voltage: Option<Vec<String>>,
}

/// `[monte_carlo]`: how the runs of a sweep differ.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloSpec {
    /// Initial joint positions drawn uniformly in `q(0) ± q0_spread` (rad, m),
    /// clamped to the joint limits.
    #[serde(default)]
    pub q0_spread: f64,
}

/// `[mode]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ModeSpec {
    /// Controller every `period` s (zero-order hold), plant by RK4 `substeps`.
    Sampled {
        /// s.
        period: f64,
        /// RK4 steps per period.
        substeps: usize,
    },
    /// Plant and controller integrated together.
    Continuous {
        /// `"rk4"` or `"dormand-prince"`.
        integrator: String,
        /// RK4 step (s).
        #[serde(default)]
        h: Option<f64>,
        /// Dormand–Prince tolerances.
        #[serde(default)]
        rtol: Option<f64>,
        /// Dormand–Prince tolerances.
        #[serde(default)]
        atol: Option<f64>,
        /// Trace row spacing (s).
        output_period: f64,
    },
}

/// `[initial]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// Joint positions (rad, m).
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
    /// Armature currents (A), with motors; zero if absent.
    #[serde(default)]
    pub current: Option<Vec<f64>>,
}

/// One `[[reference]]` channel.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelSpec {
    /// Constant offset.
    #[serde(default)]
    pub constant: f64,
    /// Terms `A e^{λt} fn(ωt + φ)`.
    #[serde(default)]
    pub terms: Vec<TermSpec>,
}

/// One term.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermSpec {
    /// `"sin"` or `"cos"`.
    #[serde(rename = "fn")]
    pub function: String,
    /// `A`.
    pub amplitude: f64,
    /// `ω` (rad/s).
    #[serde(default)]
    pub omega: f64,
    /// `φ` (rad).
    #[serde(default)]
    pub phase: f64,
    /// `λ` (1/s).
    #[serde(default)]
    pub rate: f64,
}

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ControllerSpec {
    /// [`ComputedTorquePd`].
    ComputedTorquePd {
        /// `K_p` per joint (1/s²).
        kp: Vec<f64>,
        /// `K_d` per joint (1/s).
        kd: Vec<f64>,
        /// Current-loop gain (Ω), with motors.
        #[serde(default)]
        current_gain: Option<f64>,
    },
}

/// One `[[motors]]` entry.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorSpec {
    /// L (H).
    pub inductance: f64,
    /// R (Ω).
    pub resistance: f64,
    /// K_e (V s/rad).
    pub back_emf: f64,
    /// K_N (N m/A).
    pub torque_constant: f64,
    /// Smooth voltage limit (V), `T_max tanh(u/T_max)`; none if absent.
    #[serde(default)]
    pub voltage_limit: Option<f64>,
}

/// `[noise]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Standard deviation per output.
    pub sigma: Vec<f64>,
    /// Seed.
    pub seed: u64,
}

/// A plant of either kind.
#[derive(Debug)]
pub enum AnyPlant {
    /// Torque-driven.
    Rigid(RigidArm),
    /// Voltage-driven.
    Motors(MotorArm),
}

impl Plant for AnyPlant {
    fn n_states(&self) -> usize {
        match self {
            AnyPlant::Rigid(p) => p.n_states(),
            AnyPlant::Motors(p) => p.n_states(),
        }
    }
    fn n_inputs(&self) -> usize {
        match self {
            AnyPlant::Rigid(p) => p.n_inputs(),
            AnyPlant::Motors(p) => p.n_inputs(),
        }
    }
    fn n_outputs(&self) -> usize {
        match self {
            AnyPlant::Rigid(p) => p.n_outputs(),
            AnyPlant::Motors(p) => p.n_outputs(),
        }
    }
    fn derivative(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        match self {
            AnyPlant::Rigid(p) => p.derivative(t, x, u, dx),
            AnyPlant::Motors(p) => p.derivative(t, x, u, dx),
        }
    }
    fn output(&mut self, t: f64, x: &[f64], y: &mut [f64]) {
        match self {
            AnyPlant::Rigid(p) => p.output(t, x, y),
            AnyPlant::Motors(p) => p.output(t, x, y),
        }
    }
}

/// A controller of any kind a scenario can name.
#[derive(Debug)]
pub enum AnyController {
    /// [`ComputedTorquePd`].
    ComputedTorquePd(ComputedTorquePd),
}

impl Controller for AnyController {
    fn n_states(&self) -> usize {
        match self {
            AnyController::ComputedTorquePd(c) => c.n_states(),
        }
    }
    fn n_outputs(&self) -> usize {
        match self {
            AnyController::ComputedTorquePd(c) => c.n_outputs(),
        }
    }
    fn output(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        match self {
            AnyController::ComputedTorquePd(c) => c.output(t, xi, y, r, u),
        }
    }
    fn derivative(&mut self, t: f64, xi: &[f64], y: &[f64], r: &Reference, dxi: &mut [f64]) {
        match self {
            AnyController::ComputedTorquePd(c) => c.derivative(t, xi, y, r, dxi),
        }
    }
}

fn field(field: impl Into<String>, reason: impl Into<String>) -> SimError {
    SimError::Config {
        field: field.into(),
        reason: reason.into(),
    }
}

/// Parses `n` expressions; `state` says whether they may read `q`/`qd`
/// (then every joint index must be below `n`).
fn parse_exprs(
    name: &str,
    src: &[String],
    n: usize,
    state: bool,
) -> Result<Vec<crate::expr::Expr>, SimError> {
    if src.len() != n {
        return Err(field(
            name,
            format!("has {} entries, the robot has {n} joints", src.len()),
        ));
    }
    src.iter()
        .enumerate()
        .map(|(i, s)| {
            let e = crate::expr::Expr::parse(s).map_err(|e| match e {
                SimError::Config { reason, .. } => field(format!("{name}[{i}]"), reason),
                other => other,
            })?;
            match e.max_joint() {
                Some(_) if !state => Err(field(
                    format!("{name}[{i}]"),
                    "may depend on t only (no q or qd)",
                )),
                Some(j) if j >= n => Err(field(
                    format!("{name}[{i}]"),
                    format!("joint index {j} for a robot with {n} joints"),
                )),
                _ => Ok(e),
            }
        })
        .collect()
}

/// A joint-space signal from expressions of `t`, `q`, `qd`.
fn joint_signal(exprs: Vec<crate::expr::Expr>) -> crate::JointSignal {
    Box::new(move |t, q: &[f64], qd: &[f64], out: &mut [f64]| {
        for (o, e) in out.iter_mut().zip(&exprs) {
            *o = e.eval(t, q, qd);
        }
    })
}

fn sized(name: &str, v: &[f64], n: usize) -> Result<(), SimError> {
    if v.len() != n {
        return Err(field(
            name,
            format!("has {} entries, the robot has {n} joints", v.len()),
        ));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(field(format!("{name}[{i}]"), "not finite"));
    }
    Ok(())
}

impl Scenario {
    /// Parses a scenario.
    ///
    /// # Errors
    /// [`SimError::Config`] with the TOML parser's message (which names the
    /// line, the key and, for an unknown field, the accepted ones).
    pub fn from_toml_str(text: &str) -> Result<Scenario, SimError> {
        toml::from_str(text).map_err(|e| field("scenario", e.to_string().trim().to_owned()))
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

    /// The rigid arm with the file's joint disturbance and force.
    fn rigid_arm(&self, model: &Model) -> Result<RigidArm, SimError> {
        let n = model.n_joints();
        let mut arm = RigidArm::new(model.clone());
        if let Some(d) = &self.disturbance {
            if let Some(v) = &d.joint {
                arm = arm.with_disturbance(joint_signal(parse_exprs(
                    "disturbance.joint",
                    v,
                    n,
                    true,
                )?));
            }
            if let Some(v) = &d.force {
                arm = arm.with_joint_force(joint_signal(parse_exprs(
                    "disturbance.force",
                    v,
                    n,
                    true,
                )?));
            }
        }
        Ok(arm)
    }

    /// The `kind` of the controller table.
    pub fn controller_kind(&self) -> Option<&str> {
        self.controller.get("kind").and_then(|k| k.as_str())
    }

    /// The `[constraints]` table deserialised as `T`.
    ///
    /// # Errors
    /// [`SimError::Config`] when the table is absent or rejected.
    pub fn constraints_as<T: serde::de::DeserializeOwned>(&self) -> Result<T, SimError> {
        let t = self
            .constraints
            .clone()
            .ok_or_else(|| field("constraints", "required by this controller"))?;
        toml::Value::Table(t)
            .try_into()
            .map_err(|e| field("constraints", e.to_string().trim().to_owned()))
    }

    /// The controller table deserialised as `T` (e.g. another crate's
    /// configuration), with `kind` removed.
    ///
    /// # Errors
    /// [`SimError::Config`] naming the field the deserialiser rejected.
    pub fn controller_as<T: serde::de::DeserializeOwned>(&self) -> Result<T, SimError> {
        let mut t = self.controller.clone();
        t.remove("kind");
        toml::Value::Table(t)
            .try_into()
            .map_err(|e| field("controller", e.to_string().trim().to_owned()))
    }

    /// Builds the closed loop for `model` (the robot the file names, already
    /// loaded) with one of shri-plant's own controllers ([`ControllerSpec`]).
    ///
    /// # Errors
    /// [`SimError::Config`] naming the field: sizes, an initial position
    /// outside the joint limits, non-positive motor constants or gains, an
    /// unknown integrator, term function, controller kind or field.
    pub fn build(
        &self,
        model: &Model,
    ) -> Result<Simulation<AnyPlant, AnyController, Analytic>, SimError> {
        let spec: ControllerSpec = toml::Value::Table(self.controller.clone())
            .try_into()
            .map_err(|e| field("controller", e.to_string().trim().to_owned()))?;
        let controller = self.plant_controller(&spec, model)?;
        let xi0 = vec![0.0; controller.n_states()];
        self.build_with(model, controller, xi0)
    }

    fn plant_controller(
        &self,
        spec: &ControllerSpec,
        model: &Model,
    ) -> Result<AnyController, SimError> {
        let n = model.n_joints();
        Ok(match spec {
            ControllerSpec::ComputedTorquePd {
                kp,
                kd,
                current_gain,
            } => {
                sized("controller.kp", kp, n)?;
                sized("controller.kd", kd, n)?;
                if let Some(i) = kp.iter().chain(kd).position(|g| *g < 0.0) {
                    return Err(field(
                        if i < n {
                            format!("controller.kp[{i}]")
                        } else {
                            format!("controller.kd[{}]", i - n)
                        },
                        "gains must be non-negative",
                    ));
                }
                let c = ComputedTorquePd::new(model.clone(), kp.clone(), kd.clone())
                    .map_err(|e| field("controller", e.to_string()))?;
                let c = match (&self.motors, current_gain) {
                    (Some(m), Some(k)) => {
                        let params = m
                            .iter()
                            .map(|m| MotorParams {
                                inductance: m.inductance,
                                resistance: m.resistance,
                                back_emf: m.back_emf,
                                torque_constant: m.torque_constant,
                            })
                            .collect();
                        c.with_motors(params, *k)
                            .map_err(|e| field("controller", e.to_string()))?
                    }
                    (Some(_), None) => {
                        return Err(field(
                            "controller.current_gain",
                            "required when the plant has motors",
                        ));
                    }
                    (None, Some(_)) => {
                        return Err(field(
                            "controller.current_gain",
                            "given, but the plant has no motors",
                        ));
                    }
                    (None, None) => c,
                };
                AnyController::ComputedTorquePd(c)
            }
        })
    }

    /// The `[[reference]]` channels as an [`Analytic`] reference.
    ///
    /// # Errors
    /// An unknown term function or a non-finite coefficient, naming the field.
    pub fn analytic_reference(&self) -> Result<Analytic, SimError> {
        let mut channels = Vec::with_capacity(self.reference.len());
        for (i, ch) in self.reference.iter().enumerate() {
            let mut terms = Vec::with_capacity(ch.terms.len());
            for (k, t) in ch.terms.iter().enumerate() {
                let sine = match t.function.as_str() {
                    "sin" => true,
                    "cos" => false,
                    other => {
                        return Err(field(
                            format!("reference[{i}].terms[{k}].fn"),
                            format!("'{other}' (expected \"sin\" or \"cos\")"),
                        ));
                    }
                };
                for (name, v) in [
                    ("amplitude", t.amplitude),
                    ("omega", t.omega),
                    ("phase", t.phase),
                    ("rate", t.rate),
                ] {
                    if !v.is_finite() {
                        return Err(field(
                            format!("reference[{i}].terms[{k}].{name}"),
                            "not finite",
                        ));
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

    /// Builds the closed loop for `model` with any controller and its
    /// initial state `xi0`: the plant, disturbances, reference, mode and
    /// signal names from the file.
    ///
    /// # Errors
    /// As [`Scenario::build`], for everything but the controller.
    pub fn build_with<C: Controller>(
        &self,
        model: &Model,
        controller: C,
        xi0: Vec<f64>,
    ) -> Result<Simulation<AnyPlant, C, Analytic>, SimError> {
        let n = model.n_joints();
        sized("initial.q", &self.initial.q, n)?;
        sized("initial.qd", &self.initial.qd, n)?;
        for (i, (q, j)) in self.initial.q.iter().zip(model.joints()).enumerate() {
            if *q < j.limits.lower || *q > j.limits.upper {
                return Err(field(
                    format!("initial.q[{i}]"),
                    format!(
                        "{q} is outside the limits [{}, {}] of joint '{}'",
                        j.limits.lower, j.limits.upper, j.name
                    ),
                ));
            }
        }
        if self.reference.len() != n {
            return Err(field(
                "reference",
                format!("{} channels for {n} joints", self.reference.len()),
            ));
        }
        let reference = self.analytic_reference()?;
        let (plant, x0) = match &self.motors {
            None => {
                let mut x0 = self.initial.q.clone();
                x0.extend(&self.initial.qd);
                let mut arm = self.rigid_arm(model)?;
                if let Some(l) = &self.torque_limit {
                    sized("torque_limit", l, n)?;
                    arm = arm.with_input_saturation(
                        l.iter().map(|&max| Saturation::Tanh { max }).collect(),
                    )?;
                }
                (AnyPlant::Rigid(arm), x0)
            }
            Some(motors) => {
                if motors.len() != n {
                    return Err(field(
                        "motors",
                        format!("{} motors for {n} joints", motors.len()),
                    ));
                }
                let params: Vec<MotorParams> = motors
                    .iter()
                    .map(|m| MotorParams {
                        inductance: m.inductance,
                        resistance: m.resistance,
                        back_emf: m.back_emf,
                        torque_constant: m.torque_constant,
                    })
                    .collect();
                let limits = motors
                    .iter()
                    .map(|m| {
                        m.voltage_limit
                            .map_or(Saturation::None, |max| Saturation::Tanh { max })
                    })
                    .collect();
                let mut plant = MotorArm::new(self.rigid_arm(model)?, params, limits)?;
                if let Some(v) = self.disturbance.as_ref().and_then(|d| d.voltage.as_ref()) {
                    let exprs = parse_exprs("disturbance.voltage", v, n, false)?;
                    plant = plant.with_voltage_disturbance(Box::new(move |t, out: &mut [f64]| {
                        for (o, e) in out.iter_mut().zip(&exprs) {
                            *o = e.eval(t, &[], &[]);
                        }
                    }));
                }
                let current = self.initial.current.clone().unwrap_or_else(|| vec![0.0; n]);
                sized("initial.current", &current, n)?;
                let mut x0 = self.initial.q.clone();
                x0.extend(&self.initial.qd);
                x0.extend(current);
                (AnyPlant::Motors(plant), x0)
            }
        };
        if self.motors.is_some() && self.torque_limit.is_some() {
            return Err(field(
                "torque_limit",
                "a motor-driven plant is limited by its motors' voltage_limit",
            ));
        }
        if self.motors.is_none()
            && self
                .disturbance
                .as_ref()
                .is_some_and(|d| d.voltage.is_some())
        {
            return Err(field(
                "disturbance.voltage",
                "a voltage disturbance needs [[motors]]",
            ));
        }
        let mode = match &self.mode {
            ModeSpec::Sampled { period, substeps } => Mode::Sampled {
                period: *period,
                substeps: *substeps,
            },
            ModeSpec::Continuous {
                integrator,
                h,
                rtol,
                atol,
                output_period,
            } => {
                let integrator = match integrator.as_str() {
                    "rk4" => Integrator::Rk4 {
                        h: h.ok_or_else(|| field("mode.h", "required for rk4"))?,
                    },
                    "dormand-prince" => {
                        Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(
                            rtol.unwrap_or(1e-8),
                            atol.unwrap_or(1e-8),
                        ))
                    }
                    other => {
                        return Err(field(
                            "mode.integrator",
                            format!("'{other}' (expected \"rk4\" or \"dormand-prince\")"),
                        ));
                    }
                };
                Mode::Continuous {
                    integrator,
                    output_period: *output_period,
                }
            }
        };
        let names = model.joint_names();
        let unit = |j: usize| {
            if model.joints()[j].joint_type == shri_dynamics::JointType::Prismatic {
                "m"
            } else {
                "rad"
            }
        };
        let mut state_names: Vec<(String, String)> = (0..n)
            .map(|j| (format!("q[{}]", names[j]), unit(j).to_string()))
            .collect();
        state_names.extend((0..n).map(|j| (format!("qd[{}]", names[j]), format!("{}/s", unit(j)))));
        let input_unit = if self.motors.is_some() { "V" } else { "N m" };
        if self.motors.is_some() {
            state_names.extend((0..n).map(|j| (format!("i[{}]", names[j]), "A".to_string())));
        }
        let input_names = (0..n)
            .map(|j| (format!("u[{}]", names[j]), input_unit.to_string()))
            .collect();
        let cfg = SimConfig {
            duration: self.duration,
            mode,
            x0,
            xi0,
            noise: self.noise.as_ref().map(|nz| Noise {
                sigma: nz.sigma.clone(),
                seed: nz.seed,
            }),
            state_names: Some(state_names),
            input_names: Some(input_names),
        };
        Simulation::new(plant, controller, reference, cfg)
    }
}

/// Scalar results of a joint-space tracking run: per joint the largest
/// tracking error, the largest error over the last 20 % of the run, the RMS
/// error, and the largest command.
pub fn tracking_metrics(trace: &Trace, n_joints: usize) -> Metrics {
    let mut m = Metrics::default();
    let rows = trace.n_rows();
    if rows == 0 {
        return m;
    }
    let t_end = trace.row(rows - 1)[0];
    let n_states = trace.n_columns() - 1 - 2 * n_joints; // t, x, u, r
    let u0 = 1 + n_states;
    let r0 = u0 + n_joints;
    for j in 0..n_joints {
        let (mut max_e, mut max_tail, mut sum2, mut max_u) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for k in 0..rows {
            let row = trace.row(k);
            let e = (row[r0 + j] - row[1 + j]).abs();
            max_e = max_e.max(e);
            if row[0] >= 0.8 * t_end {
                max_tail = max_tail.max(e);
            }
            sum2 += e * e;
            max_u = max_u.max(row[u0 + j].abs());
        }
        m.insert(format!("max_abs_e_{j}"), max_e);
        m.insert(format!("max_abs_e_last_20pct_{j}"), max_tail);
        m.insert(format!("rms_e_{j}"), (sum2 / rows as f64).sqrt());
        m.insert(format!("max_abs_u_{j}"), max_u);
    }
    m.insert("duration", t_end);
    m.insert("rows", rows as f64);
    m
}
