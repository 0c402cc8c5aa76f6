//! The system builder: a scenario turned into its closed loop — plant,
//! controller, reference, initial states, mode and signal names — once,
//! for `shri sim`, `shri repro`, the bridge nodes and the tests alike.
//!
//! [`build`] dispatches on the controller's `kind`; each runner module
//! (`ch2` … `ch6`, [`crate::baseline`]) owns its wiring. The joint-space
//! plant every joint-space runner shares (a rigid arm or a DC-motor arm,
//! with disturbances, torque limits, model error and a human) is built
//! here by [`joint_plant`], and named here: states `q[J]`, `qd[J]`, `i[J]`
//! (motors), `tau_p[J]` (a lagged patient), commands `u[J]`, with `J` the
//! URDF joint name.
//!
//! A [`System`] is a value: [`System::simulation`] makes the local
//! [`Simulation`]; the bridge's plant node takes `plant` and `x0`, its
//! controller node `controller`, `reference` and `xi0`.

use shri_core::{Analytic, Controller, Plant, ReferenceSource};
use shri_dynamics::{JointType, Model};
use shri_plant::patient::{ErrorNormTorque, Patient, PatientArm};
use shri_plant::{
    DormandPrinceConfig, Integrator, JointSignal, Mode, MotorArm, MotorParams, Noise, RigidArm,
    Saturation, SimConfig, Simulation,
};

use crate::CaseError;
use crate::expr::Expr;
use crate::scenario::{ControllerSpec, InertiaScale, ModeSpec, Scenario, TorqueSaturation};

/// A closed loop taken apart: what a simulation, or the two nodes of the
/// bridge, need.
pub struct System {
    /// The plant.
    pub plant: Box<dyn Plant>,
    /// The controller.
    pub controller: Box<dyn Controller + Send>,
    /// The reference the controller tracks.
    pub reference: Box<dyn ReferenceSource + Send>,
    /// Initial plant state.
    pub x0: Vec<f64>,
    /// Initial controller state.
    pub xi0: Vec<f64>,
    /// Duration (s).
    pub duration: f64,
    /// How the loop is integrated.
    pub mode: Mode,
    /// Measurement noise (sampled mode).
    pub noise: Option<Noise>,
    /// Trace names and units of the plant states.
    pub state_names: Vec<(String, String)>,
    /// Trace names and units of the commands.
    pub input_names: Vec<(String, String)>,
    /// The safety filter's counters, when `[safety]` put it in the loop.
    pub safety: Option<std::sync::Arc<crate::safety::FilterStats>>,
}

/// The local closed loop of a [`System`].
pub type Sim =
    Simulation<Box<dyn Plant>, Box<dyn Controller + Send>, Box<dyn ReferenceSource + Send>>;

impl System {
    /// The same loop sampled at `period` with `substeps` RK4 steps.
    #[must_use]
    pub fn sampled(mut self, period: f64, substeps: usize) -> Self {
        self.mode = Mode::Sampled { period, substeps };
        self
    }

    /// The local simulation of the loop.
    ///
    /// # Errors
    /// Sizes that do not fit (a bug of the runner) or an invalid mode.
    pub fn simulation(self) -> Result<Sim, CaseError> {
        let cfg = SimConfig {
            duration: self.duration,
            mode: self.mode,
            x0: self.x0,
            xi0: self.xi0,
            noise: self.noise,
            state_names: Some(self.state_names),
            input_names: Some(self.input_names),
        };
        Simulation::new(self.plant, self.controller, self.reference, cfg)
            .map_err(|e| CaseError(e.to_string()))
    }
}

/// The closed loop of `scenario` on `model` (the robot it names).
///
/// # Errors
/// An invalid scenario, naming the field.
pub fn build(scenario: &Scenario, model: &Model) -> Result<System, CaseError> {
    match &scenario.controller {
        ControllerSpec::ComputedTorquePd { .. } => crate::baseline::system(scenario, model),
        ControllerSpec::TanBlf(_) => crate::ch2::system(scenario, model),
        ControllerSpec::SecBlf(_) => {
            crate::ch3::Ch3Setup::new(scenario, model, None)?.system(scenario, model)
        }
        ControllerSpec::Impedance(_) => crate::ch4::system(scenario, model),
        ControllerSpec::IdrePosition(_) => crate::ch5::system(scenario, model),
        ControllerSpec::Aan(_) => crate::ch6::Setup::new(scenario, model)?.system(None),
    }
}

/// The scenario's `[mode]`.
///
/// # Errors
/// An unknown integrator, or RK4 without its step.
pub fn mode(scenario: &Scenario) -> Result<Mode, CaseError> {
    Ok(match &scenario.mode {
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
                    h: h.ok_or_else(|| scenario.err("mode.h: required for rk4"))?,
                },
                "dormand-prince" => {
                    Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(
                        rtol.unwrap_or(1e-8),
                        atol.unwrap_or(1e-8),
                    ))
                }
                other => {
                    return Err(scenario.err(format!(
                        "mode.integrator: '{other}' (expected \"rk4\" or \"dormand-prince\")"
                    )));
                }
            };
            Mode::Continuous {
                integrator,
                output_period: *output_period,
            }
        }
    })
}

/// `(name, unit)` of `prefix[J]` for every joint `J`, the unit by joint
/// type: `(revolute, prismatic)`.
pub fn joint_columns(model: &Model, prefix: &str, units: (&str, &str)) -> Vec<(String, String)> {
    model
        .joints()
        .iter()
        .map(|j| {
            let unit = if j.joint_type == JointType::Prismatic {
                units.1
            } else {
                units.0
            };
            (format!("{prefix}[{}]", j.name), unit.to_string())
        })
        .collect()
}

/// A joint-space plant and how to name and start it.
pub struct JointPlant {
    /// The plant.
    pub plant: Box<dyn Plant>,
    /// Its initial state.
    pub x0: Vec<f64>,
    /// State names and units.
    pub state_names: Vec<(String, String)>,
    /// Command names and units.
    pub input_names: Vec<(String, String)>,
    /// The model the plant simulates (the robot with
    /// `plant_inertia_scale` applied).
    pub truth: Model,
}

/// `v` has one finite entry per joint.
pub(crate) fn sized(sc: &Scenario, name: &str, v: &[f64], n: usize) -> Result<(), CaseError> {
    if v.len() != n {
        return Err(sc.err(format!(
            "{name}: has {} entries, the robot has {n} joints",
            v.len()
        )));
    }
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(sc.err(format!("{name}[{i}]: not finite"))),
        None => Ok(()),
    }
}

/// Parses `n` expressions; `state` says whether they may read `q`/`qd`
/// (then every joint index must be below `n`).
fn parse_exprs(
    sc: &Scenario,
    name: &str,
    src: &[String],
    n: usize,
    state: bool,
) -> Result<Vec<Expr>, CaseError> {
    if src.len() != n {
        return Err(sc.err(format!(
            "{name}: has {} entries, the robot has {n} joints",
            src.len()
        )));
    }
    src.iter()
        .enumerate()
        .map(|(i, s)| {
            let e = Expr::parse(s).map_err(|e| sc.err(format!("{name}[{i}]: {e}")))?;
            match e.max_joint() {
                Some(_) if !state => {
                    Err(sc.err(format!("{name}[{i}]: may depend on t only (no q or qd)")))
                }
                Some(j) if j >= n => Err(sc.err(format!(
                    "{name}[{i}]: joint index {j} for a robot with {n} joints"
                ))),
                _ => Ok(e),
            }
        })
        .collect()
}

/// A joint-space signal from expressions of `t`, `q`, `qd`.
fn joint_signal(exprs: Vec<Expr>) -> JointSignal {
    Box::new(move |t, q: &[f64], qd: &[f64], out: &mut [f64]| {
        for (o, e) in out.iter_mut().zip(&exprs) {
            *o = e.eval(t, q, qd);
        }
    })
}

/// The plant's model: `model` with `plant_inertia_scale` applied.
///
/// # Errors
/// A non-positive scale.
pub fn truth(sc: &Scenario, model: &Model) -> Result<Model, CaseError> {
    let mut truth = model.clone();
    let n = model.nv();
    let factors = match &sc.plant_inertia_scale {
        None => return Ok(truth),
        Some(InertiaScale::Uniform(s)) => vec![*s; n],
        Some(InertiaScale::PerBody(v)) => {
            sized(sc, "plant_inertia_scale", v, n)?;
            v.clone()
        }
    };
    for (i, s) in factors.iter().enumerate() {
        if !(s.is_finite() && *s > 0.0) {
            return Err(sc.err(format!(
                "plant_inertia_scale = {s} (body {}) must be finite and > 0",
                i + 1
            )));
        }
        truth
            .scale_body_inertia(i + 1, *s)
            .map_err(|e| sc.err(format!("plant_inertia_scale: {e}")))?;
    }
    Ok(truth)
}

/// The rigid arm of `truth` with the file's joint disturbance and force.
fn rigid_arm(sc: &Scenario, truth: &Model) -> Result<RigidArm, CaseError> {
    let n = truth.nv();
    let mut arm = RigidArm::new(truth.clone());
    if let Some(d) = &sc.disturbance {
        if let Some(v) = &d.joint {
            arm = arm.with_disturbance(joint_signal(parse_exprs(
                sc,
                "disturbance.joint",
                v,
                n,
                true,
            )?));
        }
        if let Some(v) = &d.force {
            arm = arm.with_joint_force(joint_signal(parse_exprs(
                sc,
                "disturbance.force",
                v,
                n,
                true,
            )?));
        }
    }
    Ok(arm)
}

/// The human of a joint-space plant, built by its runner (the patient's
/// strength depends on the movement).
pub enum JointHuman {
    /// §6.6's torque, added to the joint torques.
    ErrorNorm(ErrorNormTorque),
    /// A patient, its reaction lag as extra plant states.
    Patient(Patient),
}

/// The joint-space plant of a scenario: `[initial]` `q`, `qd` (inside the
/// joint limits), `current`; `[disturbance]`, `[[motors]]`,
/// `torque_limit`, `plant_inertia_scale`; and the `human`, if any.
///
/// # Errors
/// Sizes, an initial position outside the joint limits, non-positive motor
/// constants, combinations that do not exist (a voltage disturbance
/// without motors, a torque limit with motors, a human with motors), each
/// naming the field.
pub fn joint_plant(
    sc: &Scenario,
    model: &Model,
    human: Option<JointHuman>,
) -> Result<JointPlant, CaseError> {
    let n = model.nv();
    sized(sc, "initial.q", &sc.initial.q, n)?;
    sized(sc, "initial.qd", &sc.initial.qd, n)?;
    for (i, (q, j)) in sc.initial.q.iter().zip(model.joints()).enumerate() {
        if *q < j.limits.lower || *q > j.limits.upper {
            return Err(sc.err(format!(
                "initial.q[{i}]: {q} is outside the limits [{}, {}] of joint '{}'",
                j.limits.lower, j.limits.upper, j.name
            )));
        }
    }
    if sc.initial.x.is_some() || sc.initial.x_dot.is_some() || sc.initial.elbow.is_some() {
        return Err(sc.err("initial: x, x_dot, elbow are for a task-space start; give q, qd"));
    }
    if sc.initial.offset.is_some() {
        return Err(sc.err("initial.offset: only a planned start has an offset"));
    }
    if sc.torque_saturation.is_some() && sc.torque_limit.is_none() {
        return Err(sc.err("torque_saturation: given without a torque_limit"));
    }
    if sc.motors.is_some() && sc.torque_limit.is_some() {
        return Err(
            sc.err("torque_limit: a motor-driven plant is limited by its motors' voltage_limit")
        );
    }
    if sc.motors.is_none() && sc.disturbance.as_ref().is_some_and(|d| d.voltage.is_some()) {
        return Err(sc.err("disturbance.voltage: a voltage disturbance needs [[motors]]"));
    }
    if sc.motors.is_none() && sc.initial.current.is_some() {
        return Err(sc.err("initial.current: armature currents need [[motors]]"));
    }
    let truth = truth(sc, model)?;
    let mut state_names = joint_columns(model, "q", ("rad", "m"));
    state_names.extend(joint_columns(model, "qd", ("rad/s", "m/s")));
    let mut x0 = sc.initial.q.clone();
    x0.extend(&sc.initial.qd);
    let limited = |arm: RigidArm| -> Result<RigidArm, CaseError> {
        match &sc.torque_limit {
            None => Ok(arm),
            Some(l) => {
                sized(sc, "torque_limit", l, n)?;
                let clamp = sc.torque_saturation == Some(TorqueSaturation::Clamp);
                arm.with_input_saturation(
                    l.iter()
                        .map(|&max| {
                            if clamp {
                                Saturation::Clamp { max }
                            } else {
                                Saturation::Tanh { max }
                            }
                        })
                        .collect(),
                )
                .map_err(|e| sc.err(e))
            }
        }
    };
    let plant: Box<dyn Plant> = match (&sc.motors, human) {
        (None, None) => Box::new(limited(rigid_arm(sc, &truth)?)?),
        (None, Some(JointHuman::ErrorNorm(h))) => {
            if sc.disturbance.as_ref().is_some_and(|d| d.force.is_some()) {
                return Err(sc.err(
                    "disturbance.force: the [human] torque is the joint force of this plant",
                ));
            }
            Box::new(limited(
                rigid_arm(sc, &truth)?.with_joint_force(h.into_joint_force()),
            )?)
        }
        (None, Some(JointHuman::Patient(p))) => {
            if sc.disturbance.is_some() || sc.torque_limit.is_some() {
                return Err(sc.err(
                    "a patient plant takes no [disturbance] or torque_limit (it is its own force)",
                ));
            }
            let lag = p.has_lag();
            let arm = PatientArm::new(truth.clone(), p).map_err(|e| sc.err(e))?;
            x0 = arm.initial_state(&sc.initial.q, &sc.initial.qd);
            if lag {
                state_names.extend(joint_columns(model, "tau_p", ("N m", "N")));
            }
            Box::new(arm)
        }
        (Some(_), Some(_)) => {
            return Err(sc.err("[human] acts on a torque-driven arm, not on [[motors]]"));
        }
        (Some(motors), None) => {
            if motors.len() != n {
                return Err(sc.err(format!("motors: {} motors for {n} joints", motors.len())));
            }
            let params = motor_params(sc)?;
            let limits = motors
                .iter()
                .map(|m| {
                    m.voltage_limit
                        .map_or(Saturation::None, |max| Saturation::Tanh { max })
                })
                .collect();
            let mut plant =
                MotorArm::new(rigid_arm(sc, &truth)?, params, limits).map_err(|e| sc.err(e))?;
            if let Some(v) = sc.disturbance.as_ref().and_then(|d| d.voltage.as_ref()) {
                let exprs = parse_exprs(sc, "disturbance.voltage", v, n, false)?;
                plant = plant.with_voltage_disturbance(Box::new(move |t, out: &mut [f64]| {
                    for (o, e) in out.iter_mut().zip(&exprs) {
                        *o = e.eval(t, &[], &[]);
                    }
                }));
            }
            let current = sc.initial.current.clone().unwrap_or_else(|| vec![0.0; n]);
            sized(sc, "initial.current", &current, n)?;
            x0.extend(current);
            state_names.extend(joint_columns(model, "i", ("A", "A")));
            Box::new(plant)
        }
    };
    let input_names = if sc.motors.is_some() {
        joint_columns(model, "u", ("V", "V"))
    } else {
        joint_columns(model, "u", ("N m", "N"))
    };
    Ok(JointPlant {
        plant,
        x0,
        state_names,
        input_names,
        truth,
    })
}

/// The `[[motors]]` as shri-plant's parameters.
///
/// # Errors
/// None today (the plant checks the values); kept fallible for the callers.
pub fn motor_params(sc: &Scenario) -> Result<Vec<MotorParams>, CaseError> {
    Ok(sc
        .motors
        .iter()
        .flatten()
        .map(|m| MotorParams {
            inductance: m.inductance,
            resistance: m.resistance,
            back_emf: m.back_emf,
            torque_constant: m.torque_constant,
        })
        .collect())
}

/// The `[[motors]]` as the safety filter models them (their voltage limit
/// the plant's `u_M tanh(u/u_M)`, as [`joint_plant`] builds it); `None`
/// without motors.
pub fn filter_motors(sc: &Scenario) -> Option<Vec<shri_blf::Motor>> {
    sc.motors.as_ref().map(|motors| {
        motors
            .iter()
            .map(|m| shri_blf::Motor {
                inductance: m.inductance,
                resistance: m.resistance,
                back_emf: m.back_emf,
                torque_constant: m.torque_constant,
                limit: m.voltage_limit.map_or(shri_blf::InputLimit::None, |max| {
                    shri_blf::InputLimit::Tanh { max }
                }),
            })
            .collect()
    })
}

/// The scenario's measurement noise.
pub fn noise(sc: &Scenario) -> Option<Noise> {
    sc.noise.as_ref().map(|nz| Noise {
        sigma: nz.sigma.clone(),
        seed: nz.seed,
    })
}

/// A joint-space [`System`]: `plant` with `controller` tracking the
/// file's `[[reference]]`, in the file's mode.
///
/// # Errors
/// A reference that is not one channel per joint, or invalid.
pub fn joint_system<C: Controller + Send + 'static>(
    sc: &Scenario,
    model: &Model,
    plant: JointPlant,
    controller: C,
    xi0: Vec<f64>,
) -> Result<System, CaseError> {
    let n = model.nv();
    if sc.reference.len() != n {
        return Err(sc.err(format!(
            "reference: {} channels for {n} joints",
            sc.reference.len()
        )));
    }
    let reference: Analytic = sc.analytic_reference()?;
    let mode = mode(sc)?;
    let (controller, safety): (Box<dyn Controller + Send>, _) = match &sc.safety {
        Some(spec) if spec.enabled => {
            let Mode::Sampled { period, .. } = mode else {
                return Err(sc.err(
                    "safety: needs [mode] kind = \"sampled\" (the filter holds a command over the period)",
                ));
            };
            if sc.human.is_some() {
                return Err(sc.err("safety: a [human] in the loop is not supported by the filter"));
            }
            let actuator = match &sc.motors {
                None => {
                    crate::safety::Actuator::Torque(sc.torque_limit.clone().unwrap_or_default())
                }
                Some(_) => crate::safety::Actuator::Motors(filter_motors(sc).unwrap_or_default()),
            };
            let mut r0 = shri_core::Reference::new(n);
            shri_core::ReferenceSource::eval(&reference, 0.0, &mut r0);
            let filtered = crate::safety::Filtered::new(
                sc,
                spec,
                controller,
                model,
                period,
                crate::safety::plan(sc, model)?,
                actuator,
                &plant.x0,
                &r0,
            )?;
            let stats = filtered.stats();
            (Box::new(filtered), Some(stats))
        }
        _ => (Box::new(controller), None),
    };
    Ok(System {
        plant: plant.plant,
        controller,
        reference: Box::new(reference),
        x0: plant.x0,
        xi0,
        duration: sc.duration,
        mode,
        noise: noise(sc),
        state_names: plant.state_names,
        input_names: plant.input_names,
        safety,
    })
}
