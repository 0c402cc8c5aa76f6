//! `[safety]`: shri-blf's sampled-data safety filter
//! ([`shri_blf::sampled`]) between a joint-space case's controller and its
//! plant.
//!
//! ```toml
//! [safety]
//! enabled = true                  # false: the same loop unfiltered (a negative control)
//! authority = [20.0, 40.0]        # A per joint (rad/s²): what the torque limits always deliver
//! relative_margin = 0.25          # realised q̈ within rel·|a| + abs of the command
//! absolute_margin = [3.0, 6.0]    # abs per joint (rad/s²)
//! # with [constraints] laws (the tan-BLF controller):
//! # velocity_limit = [5.0, 4.0]   # the filter's own speed limits
//! # with [[motors]]:
//! # slew = [8e4, 2.5e5]           # J per joint (rad/s³): one period changes the command by J·T
//! # current_margin = [10.0, 33.0] # the current's tracking error over a period (rad/s²)
//! # estimate = "time-delay"       # correct the model by the last period's measured residuals:
//! #                               # the margins then cover their change (see below)
//! ```
//!
//! The bounds the filter keeps: the URDF's position and velocity limits of
//! each joint (where finite) and `constraints.velocity_limit` (where given,
//! the smaller of the two velocity limits), all constant. Each sample the wrapped controller's torque `τ_nom` is
//! filtered with the controller-side model's `M(q)` and `h(q, q̇)` (the
//! robot file without `plant_inertia_scale`: the plant's error is what the
//! margins cover) and the scenario's `torque_limit`.
//!
//! The adaptive laws keep running while the filter acts: they are driven
//! by the measured state, which shows the command actually applied, and
//! their σ-modification bounds the weights; freezing them would also
//! freeze the non-adaptive controller states (chapter 3's filtered
//! acceleration), which must follow the robot.
//!
//! The realisation model of the filter is the command applied as it is: a
//! plant whose `torque_limit` is the default smooth `T tanh(τ/T)` (3.7)
//! loses torque well below its limit (17 % at `0.8 T`), far beyond any
//! useful margin, and [`check_assumptions`] says so (with arm7's numbers,
//! hundreds of rad/s² of `abs` needed). A drive's effort limit is a clamp:
//! `torque_saturation = "clamp"`, which the filter's own torque limits
//! keep it inside.
//!
//! With `[[motors]]` the filter is [`shri_blf::MotorFilter`]: it commands
//! volts, models the current lag `L/R` (the present currents, read from
//! the plant state, set the acceleration the period starts with; the
//! command moves by at most `slew·T` a period and ramps to braking),
//! computes the voltage against the back-EMF of the predicted speed and
//! inverts the motors' `u_M tanh(u/u_M)` voltage limit. Its extra
//! assumption, the voltage authority of the slew, is checked by
//! [`motor_authority_slack`]; the disturbances' share of the margin by
//! [`disturbance_margin`]. The back-EMF's residual share is added to the
//! file's `absolute_margin` here, at the run's period, as the largest
//! [`shri_blf::back_emf_margin`] over the box the bounds sweep (reported as
//! `filter_back_emf_margin_<j>`), so one table serves every rate.
//!
//! With `estimate = "time-delay"` ([`shri_blf::sampled::residual`]) the
//! last period's measured acceleration residual corrects the bias forces
//! the filter is given (`h − M r̂`) and, with motors, the measured voltage
//! residual its voltage (`MotorFilter::set_voltage_offset`): where the
//! disturbances are too large for any margin (§2.4's at their bounds),
//! `absolute_margin` and `current_margin` cover how much the residuals
//! change over a period. Each run reports the changes against the margins
//! (`filter_residual_change_ratio`, `filter_current_error_ratio`) and the
//! restarts of the estimates (`filter_estimate_restarts`, a sample not one
//! period after the last); `[noise]` with the estimate is refused.
//!
//! For the tan-BLF controller (chapter 2) the bounds are the scenario's
//! `[constraints]` laws ((2.45)), time-varying, around `x_d(t)`, with the
//! bound on their accelerations from [`accel_bounds`]; `velocity_limit`
//! adds the filter's own speed limits, which keep a disturbance that grows
//! with the speed bounded. Not yet: workspace-derived intervals and a
//! human in the loop, each refused with a message naming the table.

use std::sync::Arc;

use serde::Deserialize;
use shri_blf::{
    BoundLaw, Centre, JointBounds, Motor, MotorFilter, PositionBound, SafetyConfig, SafetyFilter,
    VelocityBound,
};
use shri_core::{ControlError, Controller, Reference};
use shri_dynamics::{Data, Model, crba, nonlinear_effects};

use crate::CaseError;
use crate::scenario::Scenario;

mod check;
mod stats;
mod sweep;

pub use check::{
    AssumptionCheck, DisturbanceBound, DisturbanceValue, check_assumptions, disturbance_margin,
    model_drift_margin, motor_authority_slack, motor_authority_slack_compensating,
    residual_change_margin,
};
pub use stats::{Estimate, FilterStats};
pub use sweep::{SafetyRun, safety_sweep, summarise};

/// The `[safety]` table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetySpec {
    /// Whether the filter is in the loop (`false`: the same file
    /// unfiltered, its negative control). Default `true`.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Per joint, the acceleration `A` the actuators can always deliver.
    pub authority: Vec<f64>,
    /// The relative realisation error `rel ∈ [0, 1)`.
    pub relative_margin: f64,
    /// Per joint, the absolute realisation error `abs ≥ 0`.
    pub absolute_margin: Vec<f64>,
    /// Per joint, a velocity limit the filter keeps besides the scenario's
    /// bounds (rad/s or m/s): with it a disturbance that grows with the
    /// speed (§2.4's `6‖q̇‖`) has a finite bound for the margins to cover.
    #[serde(default)]
    pub velocity_limit: Option<Vec<f64>>,
    /// With `[[motors]]`, per joint, the slew `J` (rad/s³) of the commanded
    /// acceleration the motors' voltage can always deliver: one period
    /// changes it by at most `J·T` ([`shri_blf::MotorFilter`]).
    #[serde(default)]
    pub slew: Option<Vec<f64>>,
    /// With `[[motors]]`, per joint, the acceleration the current's
    /// tracking error over a period can cause (rad/s²): the voltage
    /// disturbance's `K_N |d_a| (1 − e^{−T/τₑ}) / R` through `M⁻¹`. Part of
    /// the commanded acceleration's realisation error, not of the present
    /// one's (the measured current shows it); the back-EMF's residual share
    /// is added here at the run's period. Default zero. Its parts shrink
    /// with the period (about ∝ T): size it for the slowest rate the file
    /// runs at. Run much faster, a file is refused once the slew step `J·T`
    /// no longer exceeds it (a table sized per rate is the remedy).
    #[serde(default)]
    pub current_margin: Option<Vec<f64>>,
    /// What corrects the filter's model each sample (`"none"`, default, or
    /// `"time-delay"`: the last period's measured residual, after which
    /// `absolute_margin` covers the residual's change over a period, not
    /// the residual; see [`shri_blf::sampled::residual`]).
    #[serde(default)]
    pub estimate: Estimate,
}

fn yes() -> bool {
    true
}

/// What the filter commands: joint torques (with their symmetric limits)
/// or the voltages of DC motors.
pub enum Actuator {
    /// Torques, limited symmetrically (empty: none).
    Torque(Vec<f64>),
    /// DC motors commanded in volts (their current lag in the filter).
    Motors(Vec<Motor>),
}

// one per filtered loop, built once: the size difference does not matter
#[allow(clippy::large_enum_variant)]
enum Inner {
    Torque(SafetyFilter),
    Motor(MotorFilter),
}

/// The bounds the filter keeps, now or along the run.
#[derive(Debug, Clone)]
pub enum BoundPlan {
    /// Constant bounds (the URDF's limits, `constraints.velocity_limit`).
    Fixed(Vec<JointBounds>),
    /// Chapter 2's `[constraints]` laws ((2.45)): `q ∈ [c + k̲(t), c + k̄(t)]`
    /// around the centre `c` (zero or `x_d(t)`), with a bound `accel[i]` on
    /// `|c̈ + k̈|` over the whole run ([`accel_bounds`]).
    Laws {
        /// One law per joint.
        laws: Vec<BoundLaw>,
        /// Their centre.
        centre: Centre,
        /// Per joint, the bound on the bounds' accelerations.
        accel: Vec<f64>,
        /// Per joint, `[safety] velocity_limit` (constant, symmetric).
        velocity: Option<Vec<f64>>,
    },
}

impl BoundPlan {
    /// The bounds at `t` for the reference `r`, into `out`.
    fn at(&self, t: f64, r: &Reference, out: &mut [JointBounds]) {
        match self {
            BoundPlan::Fixed(b) => out.copy_from_slice(b),
            BoundPlan::Laws {
                laws,
                centre,
                accel,
                velocity,
            } => {
                for (i, law) in laws.iter().enumerate() {
                    let (lo, hi, dlo, dhi) = law.offsets(t);
                    let (c, cd) = match centre {
                        Centre::Zero => (0.0, 0.0),
                        Centre::ReferencePosition => (r.pos[i], r.vel[i]),
                    };
                    out[i] = JointBounds {
                        position: Some(PositionBound {
                            lower: c + lo,
                            upper: c + hi,
                            d_lower: cd + dlo,
                            d_upper: cd + dhi,
                            accel_bound: accel[i],
                        }),
                        velocity: velocity
                            .as_ref()
                            .map(|v| VelocityBound::constant(-v[i], v[i])),
                    };
                }
            }
        }
    }

    /// The configured bound on the bounds' accelerations, per joint.
    fn accel_max(&self, n: usize) -> Vec<f64> {
        match self {
            BoundPlan::Fixed(_) => vec![0.0; n],
            BoundPlan::Laws { accel, .. } => accel.clone(),
        }
    }
}

/// A controller with the safety filter on its output: torques
/// ([`SafetyFilter::filter_torque`]) or motor voltages
/// ([`MotorFilter::filter_voltage`]).
pub struct Filtered<C> {
    inner: C,
    filter: Inner,
    model: Model,
    data: Data,
    plan: BoundPlan,
    bounds: Vec<JointBounds>,
    nominal: Vec<f64>,
    m: Vec<f64>,
    h: Vec<f64>,
    stats: Arc<FilterStats>,
    /// With `estimate = "time-delay"`: the residual's estimate, and the
    /// torque that acted.
    tde: Option<(stats::Tde, Vec<f64>)>,
}

impl<C> std::fmt::Debug for Filtered<C> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let cfg = match &self.filter {
            Inner::Torque(f) => f.config(),
            Inner::Motor(f) => f.inner().config(),
        };
        f.debug_struct("Filtered").field("config", cfg).finish()
    }
}

impl<C: Controller> Filtered<C> {
    /// The filter of `spec` around `inner` for `model` (the controller's
    /// model), sampled at `period`, keeping `plan`, commanding `actuator`.
    /// Refuses a configuration the filter refuses and a start — the plant
    /// state `x0` (`q`, `q̇` and, with motors, the currents) at `t = 0`
    /// against the reference `r0` — that cannot stop inside the bounds.
    ///
    /// # Errors
    /// A [`CaseError`] naming the `[safety]` field or the start.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        sc: &Scenario,
        spec: &SafetySpec,
        inner: C,
        model: &Model,
        period: f64,
        plan: BoundPlan,
        actuator: Actuator,
        x0: &[f64],
        r0: &Reference,
    ) -> Result<Self, CaseError> {
        let n = model.nv();
        crate::system::sized(sc, "safety.authority", &spec.authority, n)?;
        crate::system::sized(sc, "safety.absolute_margin", &spec.absolute_margin, n)?;
        let torque_limits = match &actuator {
            Actuator::Torque(l) => l.iter().map(|&l| (-l, l)).collect(),
            Actuator::Motors(_) => vec![],
        };
        let cfg = SafetyConfig {
            period,
            authority: spec.authority.clone(),
            relative_margin: spec.relative_margin,
            absolute_margin: spec.absolute_margin.clone(),
            bound_accel_max: plan.accel_max(n),
            torque_limits,
        };
        let e = |e: shri_blf::BlfError| sc.err(format!("safety: {e}"));
        let stats = Arc::new(FilterStats::default());
        let filter = match actuator {
            Actuator::Torque(_) => Inner::Torque(SafetyFilter::new(cfg).map_err(e)?),
            Actuator::Motors(motors) => {
                let slew = spec.slew.clone().ok_or_else(|| {
                    sc.err("safety.slew: needed with [[motors]] (rad/s³ per joint: what one period's voltage can swing)")
                })?;
                crate::system::sized(sc, "safety.slew", &slew, n)?;
                let mut current = spec.current_margin.clone().unwrap_or_else(|| vec![0.0; n]);
                crate::system::sized(sc, "safety.current_margin", &current, n)?;
                // the voltage authority of the slew over the bounds' box, and
                // the back-EMF's share at this period: a constant, added to
                // the current margin
                let (q_box, qd_box) = check_box(sc, model, &plan)?;
                let slack = motor_authority_slack(
                    model,
                    &motors,
                    &spec.authority,
                    &slew,
                    period,
                    &q_box,
                    &qd_box,
                    AUTHORITY_STATES,
                    0x5afe,
                )?;
                if let Some((j, s)) = slack.iter().enumerate().find(|(_, s)| **s < 0.0) {
                    return Err(sc.err(format!(
                        "safety: motor {j} cannot deliver the slew: one period's voltage exceeds its limit by {:.3} V somewhere in the bounds' box (lower safety.slew or safety.authority)",
                        -s
                    )));
                }
                let emf = back_emf_over_box(sc, model, &q_box, &motors, &cfg, &current)?;
                for (c, e) in current.iter_mut().zip(&emf) {
                    *c += e;
                }
                stats.back_emf.set(emf).ok();
                Inner::Motor(MotorFilter::new(cfg, motors, slew, current).map_err(e)?)
            }
        };
        let mut me = Self {
            inner,
            filter,
            data: Data::new(model),
            model: model.clone(),
            bounds: vec![JointBounds::default(); n],
            plan,
            nominal: vec![0.0; n],
            m: vec![0.0; n * n],
            h: vec![0.0; n],
            stats,
            tde: None,
        };
        if spec.estimate == Estimate::TimeDelay {
            // the estimate differentiates the measured speed: sensor noise
            // σ would enter it as about √2 σ/T, which no margin here covers
            if sc.noise.is_some() {
                return Err(sc.err(
                    "safety.estimate: \"time-delay\" differentiates the measured speed, and the margins do not cover [noise] (about √2 σ/T of it): not supported together",
                ));
            }
            let cm = spec.current_margin.clone().unwrap_or_else(|| vec![0.0; n]);
            let motors = match &me.filter {
                Inner::Motor(f) => Some((f.motors(), f.decay(), &cm[..])),
                Inner::Torque(_) => None,
            };
            let tde = stats::Tde::new(n, period, &spec.absolute_margin, motors).map_err(e)?;
            tde.publish(&me.stats);
            me.tde = Some((tde, vec![0.0; n]));
        }
        me.plan.at(0.0, r0, &mut me.bounds);
        let (q, qd) = (&x0[..n], &x0[n..2 * n]);
        me.model_at(q, qd)
            .map_err(|_| sc.err("safety: the model at the initial state"))?;
        let viable = match &mut me.filter {
            Inner::Torque(f) => f.viable(q, qd, &me.bounds).map_err(e)?,
            Inner::Motor(f) => {
                let current = x0
                    .get(2 * n..3 * n)
                    .ok_or_else(|| sc.err("safety: the plant state has no motor currents"))?;
                f.viable(q, qd, current, &me.bounds, &me.m, &me.h)
                    .map_err(e)?
            }
        };
        if !viable {
            return Err(sc.err(
                "safety: the initial state cannot stop inside its bounds with this authority and these margins",
            ));
        }
        Ok(me)
    }

    /// The counters the runner reads after the run.
    pub fn stats(&self) -> Arc<FilterStats> {
        Arc::clone(&self.stats)
    }

    /// `M(q)` and `h(q, q̇)` of the controller's model into `m`, `h`.
    fn model_at(&mut self, q: &[f64], qd: &[f64]) -> Result<(), shri_dynamics::Error> {
        let n = self.h.len();
        let m = crba(&self.model, &mut self.data, q)?;
        for i in 0..n {
            for j in 0..n {
                self.m[i * n + j] = m[(i, j)];
            }
        }
        let h = nonlinear_effects(&self.model, &mut self.data, q, qd)?;
        self.h.copy_from_slice(h);
        Ok(())
    }
}

impl<C: Controller> Controller for Filtered<C> {
    fn n_states(&self) -> usize {
        self.inner.n_states()
    }

    fn n_outputs(&self) -> usize {
        self.inner.n_outputs()
    }

    fn output(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        self.inner.output(t, xi, y, r, &mut self.nominal)?;
        let n = self.h.len();
        let (q, qd) = (&y[..n], &y[n..2 * n]);
        let fault = |index: usize| ControlError::NonFiniteInput {
            signal: "y",
            index,
            value: f64::NAN,
            t,
        };
        self.model_at(q, qd).map_err(|_| fault(0))?;
        self.plan.at(t, r, &mut self.bounds);
        let blf_fault = |e| match e {
            shri_blf::BlfError::FilterInput { joint, .. } => fault(joint),
            _ => fault(0),
        };
        let current = match &self.filter {
            Inner::Motor(_) => Some(y.get(2 * n..3 * n).ok_or(fault(2 * n))?),
            Inner::Torque(_) => None,
        };
        // the torque that acted up to now: the held command, or K_N I
        if let Some((tde, tau)) = &mut self.tde {
            if let (Inner::Motor(f), Some(c)) = (&self.filter, current) {
                for (i, m) in f.motors().iter().enumerate() {
                    tau[i] = m.torque_constant * c[i];
                }
            }
            tde.step(t, qd, tau, current, &self.m, &self.h, &self.stats)
                .map_err(blf_fault)?;
            if let (Inner::Motor(f), Some(o)) = (&mut self.filter, tde.offset()) {
                f.set_voltage_offset(o).map_err(blf_fault)?;
            }
        }
        let h = self.tde.as_ref().map_or(&self.h, |(t, _)| &t.h_c);
        let status = match &mut self.filter {
            Inner::Motor(f) => {
                let c = current.ok_or(fault(2 * n))?;
                f.filter_voltage(q, qd, c, &self.bounds, &self.m, h, &self.nominal, u)
            }
            Inner::Torque(f) => f.filter_torque(q, qd, &self.bounds, &self.m, h, &self.nominal, u),
        }
        .map_err(blf_fault)?;
        if let Some((tde, tau)) = &mut self.tde {
            if matches!(self.filter, Inner::Torque(_)) {
                tau.copy_from_slice(u);
            }
            tde.applied(tau, u).map_err(blf_fault)?;
        }
        self.stats.count(status);
        Ok(())
    }

    fn derivative(&mut self, t: f64, xi: &[f64], y: &[f64], r: &Reference, dxi: &mut [f64]) {
        self.inner.derivative(t, xi, y, r, dxi);
    }
}

/// The bounds `sc` asks the filter to keep: chapter 2's `[constraints]`
/// laws where the controller is the tan-BLF one (a [`BoundPlan::Laws`]),
/// else the constant [`bounds`].
///
/// # Errors
/// As [`bounds`], workspace-derived intervals (not kept yet), and a
/// reference the acceleration bound cannot be taken of.
pub fn plan(sc: &Scenario, model: &Model) -> Result<BoundPlan, CaseError> {
    let cons = sc.constraints.as_ref();
    let tan_blf = matches!(sc.controller, crate::scenario::ControllerSpec::TanBlf(_));
    match cons {
        Some(c) if tan_blf && c.workspace.is_some() => Err(sc.err(
            "safety: workspace-derived intervals are not kept by the filter yet (give the [constraints] laws alone)",
        )),
        Some(c) if tan_blf => {
            let (Some(centre), Some(laws)) = (c.centre, c.laws.clone()) else {
                return Err(sc.err("safety: [constraints] needs a centre and one law per joint"));
            };
            if laws.len() != model.nv() {
                return Err(sc.err(format!(
                    "constraints.laws: {} laws for {} joints",
                    laws.len(),
                    model.nv()
                )));
            }
            let accel = accel_bounds(sc, &laws, centre)?;
            let velocity = sc.safety.as_ref().and_then(|s| s.velocity_limit.clone());
            if let Some(v) = &velocity {
                crate::system::sized(sc, "safety.velocity_limit", v, model.nv())?;
                if let Some(i) = v.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                    return Err(sc.err(format!(
                        "safety.velocity_limit[{i}]: must be finite and > 0"
                    )));
                }
            }
            let plan = BoundPlan::Laws {
                laws,
                centre,
                accel,
                velocity,
            };
            bounds_compatible(sc, &plan, model.nv())?;
            Ok(plan)
        }
        _ => {
            if sc.safety.as_ref().is_some_and(|s| s.velocity_limit.is_some()) {
                return Err(sc.err(
                    "safety.velocity_limit: for [constraints] laws; give constraints.velocity_limit here",
                ));
            }
            Ok(BoundPlan::Fixed(bounds(sc, model)?))
        }
    }
}

/// The offline check of a necessary condition for the bounds of `plan`
/// not to conflict, on a 1 ms
/// grid of the run (at most 10⁶ samples): at every time each joint's
/// position interval is non-empty and, where the joint also has a
/// velocity bound, both position bounds move slower than it allows
/// (`|ḃ| < w`), so that the gap to a closing bound can be kept by matching
/// the bound's speed (with the net braking authority against the bounds'
/// acceleration, `A(1 − rel) − abs − B > 0`, checked by the filter). Not
/// shown sufficient under sampling and a lag: the run's `filter_not_viable`
/// counts what is left.
/// Returns, per joint, the least `w − |ḃ|` (`+∞` without a velocity bound).
///
/// # Errors
/// The first conflict, naming the joint, the time and the speeds.
pub fn bounds_compatible(sc: &Scenario, plan: &BoundPlan, n: usize) -> Result<Vec<f64>, CaseError> {
    let reference = sc.analytic_reference()?;
    let mut r = Reference::new(n);
    let mut b = vec![JointBounds::default(); n];
    let mut slack = vec![f64::INFINITY; n];
    let steps = (sc.duration * 1000.0).ceil().clamp(1.0, 1e6) as usize;
    for k in 0..=steps {
        let t = sc.duration * k as f64 / steps as f64;
        shri_core::ReferenceSource::eval(&reference, t, &mut r);
        plan.at(t, &r, &mut b);
        for (i, bi) in b.iter().enumerate() {
            let Some(p) = bi.position else { continue };
            if p.lower >= p.upper {
                return Err(sc.err(format!(
                    "safety: joint {i}'s position bounds cross at t = {t} s ([{}, {}])",
                    p.lower, p.upper
                )));
            }
            if let Some(v) = bi.velocity {
                let speed = p.d_lower.abs().max(p.d_upper.abs());
                let w = v.upper.min(-v.lower);
                if speed >= w {
                    return Err(sc.err(format!(
                        "safety: joint {i}'s position bound moves at {speed} at t = {t} s, not slower than its velocity bound {w}: the two bounds conflict"
                    )));
                }
                slack[i] = slack[i].min(w - speed);
            }
        }
        if matches!(plan, BoundPlan::Fixed(_)) {
            break;
        }
    }
    Ok(slack)
}

/// The box the bounds of `plan` sweep over the run (laws sampled every
/// millisecond of `sc.duration`; constant bounds as they are, `±π` where a
/// joint has none): where the offline checks sample positions.
///
/// # Errors
/// A reference that is not analytic.
pub fn plan_box(sc: &Scenario, plan: &BoundPlan, n: usize) -> Result<Vec<(f64, f64)>, CaseError> {
    let mut out = vec![(f64::INFINITY, f64::NEG_INFINITY); n];
    let reference = sc.analytic_reference()?;
    let mut r = Reference::new(n);
    let mut b = vec![JointBounds::default(); n];
    // every millisecond, at most 10⁶ samples (a long run more coarsely)
    let steps = (sc.duration * 1000.0).ceil().clamp(1.0, 1e6) as usize;
    for k in 0..=steps {
        let t = sc.duration * k as f64 / steps as f64;
        shri_core::ReferenceSource::eval(&reference, t, &mut r);
        plan.at(t, &r, &mut b);
        for i in 0..n {
            let (lo, hi) = b[i]
                .position
                .map_or((-std::f64::consts::PI, std::f64::consts::PI), |p| {
                    (p.lower, p.upper)
                });
            out[i] = (out[i].0.min(lo), out[i].1.max(hi));
        }
        if matches!(plan, BoundPlan::Fixed(_)) {
            break;
        }
    }
    Ok(out)
}

/// Per joint, a bound on `|c̈ + k̈|` over `[0, duration]` for the laws
/// around `centre`: for each reference term `A e^{λt} sin(ωt + φ)`,
/// `|A| (λ² + ω²) max(1, e^{λ·duration})` (its second derivative is
/// `A |s|² e^{λt}` in modulus, `s = λ + iω`), and for a relaxed law
/// `max(a_u, a_l) λ²`.
///
/// # Errors
/// A reference that is not analytic.
pub fn accel_bounds(
    sc: &Scenario,
    laws: &[BoundLaw],
    centre: Centre,
) -> Result<Vec<f64>, CaseError> {
    let reference = sc.analytic_reference()?;
    Ok(laws
        .iter()
        .enumerate()
        .map(|(i, law)| {
            let k = match *law {
                BoundLaw::Constant { .. } => 0.0,
                BoundLaw::Relaxed { a_u, a_l, rate, .. } => a_u.max(a_l) * rate * rate,
            };
            let c = match centre {
                Centre::Zero => 0.0,
                Centre::ReferencePosition => reference.channels.get(i).map_or(0.0, |(_, terms)| {
                    terms
                        .iter()
                        .map(|t| {
                            t.amplitude.abs()
                                * (t.rate * t.rate + t.omega * t.omega)
                                * (t.rate * sc.duration).exp().max(1.0)
                        })
                        .sum()
                }),
            };
            k + c
        })
        .collect())
}

/// The box the offline checks sample: per joint, the position interval and
/// the speed bound.
pub type CheckBox = (Vec<(f64, f64)>, Vec<f64>);

/// States of the back-EMF margin's and the voltage authority's samples of
/// the bounds' box.
const AUTHORITY_STATES: usize = 400;

/// The box the offline checks sample: the positions the bounds of `plan`
/// sweep ([`plan_box`]) and the speeds inside the velocity bounds (the
/// filter's or the URDF's).
///
/// # Errors
/// A joint without a finite speed bound (its disturbances and back-EMF
/// would have no bound), a reference that is not analytic.
pub fn check_box(sc: &Scenario, model: &Model, plan: &BoundPlan) -> Result<CheckBox, CaseError> {
    let n = model.nv();
    let q_box = plan_box(sc, plan, n)?;
    let qd: Vec<f64> = match plan {
        BoundPlan::Laws {
            velocity: Some(v), ..
        } => v.clone(),
        BoundPlan::Fixed(b) => b
            .iter()
            .zip(model.joints())
            .map(|(b, j)| {
                b.velocity
                    .map_or(j.limits.velocity, |v| v.upper.min(-v.lower))
            })
            .collect(),
        BoundPlan::Laws { .. } => model.joints().iter().map(|j| j.limits.velocity).collect(),
    };
    if let Some(j) = qd.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(sc.err(format!(
            "safety: joint {j} has no finite speed bound for the offline checks (give safety.velocity_limit)"
        )));
    }
    Ok((q_box, qd))
}

/// The largest [`shri_blf::back_emf_margin`] over [`AUTHORITY_STATES`]
/// seeded positions of the box (the controller's model; the margin's
/// `1 + rel` covers the plant's). A sampled maximum, like the other
/// offline checks.
fn back_emf_over_box(
    sc: &Scenario,
    model: &Model,
    q_box: &[(f64, f64)],
    motors: &[Motor],
    cfg: &SafetyConfig,
    current_margin: &[f64],
) -> Result<Vec<f64>, CaseError> {
    let n = model.nv();
    let mut data = Data::new(model);
    let mut rng = shri_core::rng::SplitMix64::new(0x5afe);
    let (mut q, mut m) = (vec![0.0; n], vec![0.0; n * n]);
    let mut worst = vec![0.0f64; n];
    for _ in 0..AUTHORITY_STATES {
        for (j, (lo, hi)) in q_box.iter().enumerate() {
            q[j] = rng.range(*lo, *hi);
        }
        let mm = crba(model, &mut data, &q).map_err(|e| sc.err(format!("safety: {e}")))?;
        for i in 0..n {
            for j in 0..n {
                m[i * n + j] = mm[(i, j)];
            }
        }
        let e = shri_blf::back_emf_margin(motors, cfg, current_margin, &m)
            .map_err(|e| sc.err(format!("safety: {e}")))?;
        for (w, e) in worst.iter_mut().zip(e) {
            *w = w.max(e);
        }
    }
    Ok(worst)
}

/// The bounds the filter keeps for `sc` on `model`: URDF position limits
/// where finite; velocity limits from the URDF and
/// `constraints.velocity_limit`, the smaller where both are given.
///
/// # Errors
/// Time-varying `[constraints]` laws (not supported yet), or no bound at
/// all.
pub fn bounds(sc: &Scenario, model: &Model) -> Result<Vec<JointBounds>, CaseError> {
    let cons = sc.constraints.as_ref();
    if cons.is_some_and(|c| c.laws.is_some() || c.workspace.is_some()) {
        return Err(sc.err(
            "safety: time-varying [constraints] laws are not kept by the filter yet (only URDF position limits and constraints.velocity_limit)",
        ));
    }
    let kv = cons.and_then(|c| c.velocity_limit.clone());
    let out: Vec<JointBounds> = model
        .joints()
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let l = joint.limits;
            JointBounds {
                position: (l.lower.is_finite() && l.upper.is_finite())
                    .then(|| PositionBound::constant(l.lower, l.upper)),
                velocity: {
                    let k = kv
                        .as_ref()
                        .and_then(|k| k.get(j))
                        .map_or(l.velocity, |&k| k.min(l.velocity));
                    k.is_finite().then(|| VelocityBound::constant(-k, k))
                },
            }
        })
        .collect();
    if out
        .iter()
        .all(|b| b.position.is_none() && b.velocity.is_none())
    {
        return Err(sc.err(
            "safety: nothing to keep (no finite URDF position limit, no constraints.velocity_limit)",
        ));
    }
    Ok(out)
}
