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
//! Not yet: motor-driven plants (the filter takes torques; a DC motor's
//! current lag `L/R` is not in its realisation model), time-varying bounds
//! from `[constraints]` laws, and a human in the loop. Each is refused
//! with a message naming the table.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use serde::Deserialize;
use shri_blf::{JointBounds, PositionBound, SafetyConfig, SafetyFilter, Status, VelocityBound};
use shri_core::{ControlError, Controller, Reference};
use shri_dynamics::{Data, Model, crba, nonlinear_effects};

use crate::CaseError;
use crate::scenario::Scenario;

mod check;
mod sweep;

pub use check::{AssumptionCheck, check_assumptions};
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
}

fn yes() -> bool {
    true
}

/// What the filter did over a run (shared with the runner, which reads it
/// into the metrics).
#[derive(Debug, Default)]
pub struct FilterStats {
    calls: AtomicU64,
    active: AtomicU64,
    not_viable: AtomicU64,
    saturated: AtomicU64,
}

impl FilterStats {
    fn count(&self, s: Status) {
        self.calls.fetch_add(1, Ordering::Relaxed);
        if s.active() {
            self.active.fetch_add(1, Ordering::Relaxed);
        }
        match s {
            Status::NotViable(_) => {
                self.not_viable.fetch_add(1, Ordering::Relaxed);
            }
            Status::Saturated(_) => {
                self.saturated.fetch_add(1, Ordering::Relaxed);
            }
            _ => {}
        }
    }

    /// `filter_active_fraction` (the share of controller outputs the filter
    /// changed), `filter_calls`, `filter_not_viable` and `filter_saturated`
    /// (samples where an assumption failed) into `m`.
    pub fn insert_into(&self, m: &mut shri_plant::Metrics) {
        let calls = self.calls.load(Ordering::Relaxed);
        let active = self.active.load(Ordering::Relaxed);
        m.insert("filter_calls", calls as f64);
        m.insert(
            "filter_active_fraction",
            if calls == 0 {
                0.0
            } else {
                active as f64 / calls as f64
            },
        );
        m.insert(
            "filter_not_viable",
            self.not_viable.load(Ordering::Relaxed) as f64,
        );
        m.insert(
            "filter_saturated",
            self.saturated.load(Ordering::Relaxed) as f64,
        );
    }
}

/// A torque-commanding controller with the safety filter on its output.
pub struct Filtered<C> {
    inner: C,
    filter: SafetyFilter,
    model: Model,
    data: Data,
    bounds: Vec<JointBounds>,
    tau_nominal: Vec<f64>,
    m: Vec<f64>,
    h: Vec<f64>,
    stats: Arc<FilterStats>,
}

impl<C> std::fmt::Debug for Filtered<C> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Filtered")
            .field("config", self.filter.config())
            .finish()
    }
}

impl<C: Controller> Filtered<C> {
    /// The filter of `spec` around `inner` for `model` (the controller's
    /// model), sampled at `period`, keeping `bounds`, with symmetric
    /// `torque_limits` (empty: none). Refuses a configuration the filter
    /// refuses and a start `(q0, q̇0)` that cannot stop inside the bounds.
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
        bounds: Vec<JointBounds>,
        torque_limits: &[f64],
        start: (&[f64], &[f64]),
    ) -> Result<Self, CaseError> {
        let n = model.n_joints();
        crate::system::sized(sc, "safety.authority", &spec.authority, n)?;
        crate::system::sized(sc, "safety.absolute_margin", &spec.absolute_margin, n)?;
        let filter = SafetyFilter::new(SafetyConfig {
            period,
            authority: spec.authority.clone(),
            relative_margin: spec.relative_margin,
            absolute_margin: spec.absolute_margin.clone(),
            bound_accel_max: vec![0.0; n],
            torque_limits: torque_limits.iter().map(|&l| (-l, l)).collect(),
        })
        .map_err(|e| sc.err(format!("safety: {e}")))?;
        let viable = filter
            .viable(start.0, start.1, &bounds)
            .map_err(|e| sc.err(format!("safety: {e}")))?;
        if !viable {
            return Err(sc.err(
                "safety: the initial state cannot stop inside the joint limits with this authority and these margins",
            ));
        }
        Ok(Self {
            inner,
            filter,
            data: Data::new(model),
            model: model.clone(),
            bounds,
            tau_nominal: vec![0.0; n],
            m: vec![0.0; n * n],
            h: vec![0.0; n],
            stats: Arc::new(FilterStats::default()),
        })
    }

    /// The counters the runner reads after the run.
    pub fn stats(&self) -> Arc<FilterStats> {
        Arc::clone(&self.stats)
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
        self.inner.output(t, xi, y, r, &mut self.tau_nominal)?;
        let n = self.h.len();
        let (q, qd) = (&y[..n], &y[n..2 * n]);
        let fault = |index: usize| ControlError::NonFiniteInput {
            signal: "y",
            index,
            value: f64::NAN,
            t,
        };
        let m = crba(&self.model, &mut self.data, q).map_err(|_| fault(0))?;
        for i in 0..n {
            for j in 0..n {
                self.m[i * n + j] = m[(i, j)];
            }
        }
        let h = nonlinear_effects(&self.model, &mut self.data, q, qd).map_err(|_| fault(0))?;
        self.h.copy_from_slice(h);
        let status = self
            .filter
            .filter_torque(q, qd, &self.bounds, &self.m, &self.h, &self.tau_nominal, u)
            .map_err(|e| match e {
                shri_blf::BlfError::FilterInput { joint, .. } => fault(joint),
                _ => fault(0),
            })?;
        self.stats.count(status);
        Ok(())
    }

    fn derivative(&mut self, t: f64, xi: &[f64], y: &[f64], r: &Reference, dxi: &mut [f64]) {
        self.inner.derivative(t, xi, y, r, dxi);
    }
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
