//! Joint-space human models for chapter 6 (assist-as-needed control): the
//! torque `f_h` a patient applies at the robot's joints, in the thesis's
//! sign convention (6.1) `M q̈ + C q̇ + G = τ + f_h` — a positive `f_h`
//! pushes the joint the way a positive `τ` does.
//!
//! * [`ErrorNormTorque`]: the interaction torque of the §6.6 example,
//!   `f_h = 2 + 4‖e‖ + 3‖ė‖` (N·m), with `e = q − q_d` (§6.3). The thesis
//!   writes a scalar for a vector `f_h ∈ ℝⁿ`; **our reading**: the same
//!   value acts on every joint, `f_h,i = b + k_e‖e‖ + k_ė‖ė‖` for all `i`,
//!   norms Euclidean over the joints. It is a fixed function of the error,
//!   not a person trying to move: it pushes every joint positively even
//!   when the error is zero. Attach it to a [`RigidArm`] with
//!   [`ErrorNormTorque::into_joint_force`].
//! * [`Patient`] and [`PatientArm`]: a simulated patient who tries to make
//!   the movement `q_d(t)` with limited strength and a slower reaction — a
//!   PD toward the intended trajectory, saturated per joint at the
//!   patient's torque limit, through a first-order lag (muscle activation
//!   and reaction) of time constant `T_r ≥ 0`:
//!
//!   ```text
//!   τ_dem = sat_{±τ_max}( K_p (q_d − q) + K_d (q̇_d − q̇) )      (per joint, hard clamp)
//!   T_r τ̇_p = τ_dem − τ_p,   f_h = τ_p                        (T_r > 0)
//!   f_h = τ_dem                                              (T_r = 0: no lag)
//!   ```
//!
//!   The lag needs `n` extra plant states, so [`PatientArm`] is a plant of
//!   its own: state `[q; q̇; τ_p]` (`[q; q̇]` when `T_r = 0`), input the
//!   robot's `τ`, output `y = [q; q̇]` (what the robot measures). A
//!   first-order lag of a signal bounded by `τ_max` stays within `±τ_max`
//!   once inside, so the saturation also bounds the acting torque.
//!
//! The human torque is recoverable from the plant state at any time
//! ([`Patient::torque`], [`ErrorNormTorque::torque`]), so a simulation probe
//! can record it and the work the human does can be measured.
//! Allocation-free on the simulation path.

use shri_core::{Analytic, Plant};
use shri_dynamics::Model;

use crate::arm::{JointSignal, RigidArm};

/// Why a human model's parameters were refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PatientError {
    /// A per-joint list has the wrong length.
    #[error("{field} has {actual} entries, expected {expected} (one per joint)")]
    Size {
        /// The field: `"kp"`, `"kd"`, `"limit"`, `"intention"`.
        field: &'static str,
        /// One per joint of the intention (or of the model).
        expected: usize,
        /// The given length.
        actual: usize,
    },
    /// A parameter is out of its range.
    #[error("{field}{} = {value} is invalid: it must be {requirement}", index.map(|i| format!("[{i}]")).unwrap_or_default())]
    Parameter {
        /// The field: `"bias"`, `"k_e"`, `"k_ed"`, `"kp"`, `"kd"`, `"limit"`, `"lag"`.
        field: &'static str,
        /// The joint, for per-joint parameters.
        index: Option<usize>,
        /// The value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
}

fn nonneg(field: &'static str, index: Option<usize>, value: f64) -> Result<(), PatientError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(PatientError::Parameter {
            field,
            index,
            value,
            requirement: "finite and >= 0",
        })
    }
}

/// `(q_d,i(t), q̇_d,i(t))` of channel `i` of an analytic reference, without
/// allocating.
fn intended(intention: &Analytic, t: f64, i: usize) -> (f64, f64) {
    let (c, terms) = &intention.channels[i];
    let (mut pos, mut vel) = (*c, 0.0);
    for term in terms {
        let v = term.eval(t);
        pos += v[0];
        vel += v[1];
    }
    (pos, vel)
}

/// The §6.6 interaction torque `f_h,i = b + k_e‖e‖ + k_ė‖ė‖` on every joint
/// (module docs for the reading), `e = q − q_d`, `ė = q̇ − q̇_d`.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorNormTorque {
    intention: Analytic,
    bias: f64,
    k_e: f64,
    k_ed: f64,
}

impl ErrorNormTorque {
    /// `b` (N·m), `k_e` (N·m/rad), `k_ė` (N·m·s/rad) about the desired
    /// trajectory `intention` (one channel per joint).
    ///
    /// # Errors
    /// [`PatientError::Parameter`] for a non-finite `b` or a `k_e`, `k_ė`
    /// that is not finite and `≥ 0`; [`PatientError::Size`] for an empty
    /// intention.
    pub fn new(intention: Analytic, bias: f64, k_e: f64, k_ed: f64) -> Result<Self, PatientError> {
        if intention.channels.is_empty() {
            return Err(PatientError::Size {
                field: "intention",
                expected: 1,
                actual: 0,
            });
        }
        if !bias.is_finite() {
            return Err(PatientError::Parameter {
                field: "bias",
                index: None,
                value: bias,
                requirement: "finite",
            });
        }
        nonneg("k_e", None, k_e)?;
        nonneg("k_ed", None, k_ed)?;
        Ok(Self {
            intention,
            bias,
            k_e,
            k_ed,
        })
    }

    /// §6.6: `f_h = 2 + 4‖e‖ + 3‖ė‖`.
    pub fn thesis_6_6(intention: Analytic) -> Result<Self, PatientError> {
        Self::new(intention, 2.0, 4.0, 3.0)
    }

    /// Number of joints.
    pub fn n_joints(&self) -> usize {
        self.intention.channels.len()
    }

    /// `f_h` at `(t, q, q̇)` into `f_h` (N·m, thesis sign). Allocates
    /// nothing.
    ///
    /// # Panics
    /// When a slice is shorter than [`ErrorNormTorque::n_joints`].
    pub fn torque(&self, t: f64, q: &[f64], qd: &[f64], f_h: &mut [f64]) {
        let n = self.n_joints();
        let (mut e2, mut ed2) = (0.0, 0.0);
        for i in 0..n {
            let (p, v) = intended(&self.intention, t, i);
            e2 += (q[i] - p) * (q[i] - p);
            ed2 += (qd[i] - v) * (qd[i] - v);
        }
        let value = self.bias + self.k_e * e2.sqrt() + self.k_ed * ed2.sqrt();
        f_h[..n].fill(value);
    }

    /// The torque as [`RigidArm::with_joint_force`]'s signal: that arm
    /// writes the force on the left-hand side (`M q̈ + … + f = τ`), so the
    /// signal is `f = −f_h`.
    pub fn into_joint_force(self) -> JointSignal {
        Box::new(move |t: f64, q: &[f64], qd: &[f64], out: &mut [f64]| {
            self.torque(t, q, qd, out);
            for v in out.iter_mut() {
                *v = -*v;
            }
        })
    }
}

/// A patient who tries to follow `q_d(t)` with limited strength and a
/// slower reaction (module docs): per joint `K_p,i`, `K_d,i`, the torque
/// limit `τ_max,i` and one reaction time constant `T_r`.
#[derive(Debug, Clone, PartialEq)]
pub struct Patient {
    intention: Analytic,
    kp: Vec<f64>,
    kd: Vec<f64>,
    limit: Vec<f64>,
    lag: f64,
}

impl Patient {
    /// A patient intending `intention` (one channel per joint) with
    /// stiffness `kp` (N·m/rad), damping `kd` (N·m·s/rad), strength `limit`
    /// (N·m; `+∞` for unlimited) and reaction time constant `lag = T_r`
    /// (s; 0 for none).
    ///
    /// # Errors
    /// [`PatientError::Size`] unless every list has one entry per channel
    /// (and there is at least one); [`PatientError::Parameter`] for a `kp`,
    /// `kd` that is not finite and `≥ 0`, a `limit` that is not `> 0` (NaN
    /// included), a `lag` that is not finite and `≥ 0`.
    pub fn new(
        intention: Analytic,
        kp: Vec<f64>,
        kd: Vec<f64>,
        limit: Vec<f64>,
        lag: f64,
    ) -> Result<Self, PatientError> {
        let n = intention.channels.len();
        if n == 0 {
            return Err(PatientError::Size {
                field: "intention",
                expected: 1,
                actual: 0,
            });
        }
        for (field, v) in [("kp", &kp), ("kd", &kd), ("limit", &limit)] {
            if v.len() != n {
                return Err(PatientError::Size {
                    field,
                    expected: n,
                    actual: v.len(),
                });
            }
        }
        for i in 0..n {
            nonneg("kp", Some(i), kp[i])?;
            nonneg("kd", Some(i), kd[i])?;
            // `+∞` is "unlimited"; NaN fails the comparison
            if limit[i].is_nan() || limit[i] <= 0.0 {
                return Err(PatientError::Parameter {
                    field: "limit",
                    index: Some(i),
                    value: limit[i],
                    requirement: "> 0 (may be +inf)",
                });
            }
        }
        nonneg("lag", None, lag)?;
        Ok(Self {
            intention,
            kp,
            kd,
            limit,
            lag,
        })
    }

    /// Number of joints.
    pub fn n_joints(&self) -> usize {
        self.intention.channels.len()
    }

    /// The intended trajectory.
    pub fn intention(&self) -> &Analytic {
        &self.intention
    }

    /// `K_p` per joint (N·m/rad).
    pub fn kp(&self) -> &[f64] {
        &self.kp
    }

    /// `K_d` per joint (N·m·s/rad).
    pub fn kd(&self) -> &[f64] {
        &self.kd
    }

    /// `τ_max` per joint (N·m).
    pub fn limit(&self) -> &[f64] {
        &self.limit
    }

    /// `T_r` (s).
    pub fn lag(&self) -> f64 {
        self.lag
    }

    /// Whether the patient torque is a plant state (`T_r > 0`).
    pub fn has_lag(&self) -> bool {
        self.lag > 0.0
    }

    /// The torque the patient aims for, `sat(K_p(q_d − q) + K_d(q̇_d − q̇))`,
    /// into `out` (N·m). Allocates nothing.
    ///
    /// # Panics
    /// When a slice is shorter than [`Patient::n_joints`].
    pub fn demand(&self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        for i in 0..self.n_joints() {
            let (p, v) = intended(&self.intention, t, i);
            let raw = self.kp[i] * (p - q[i]) + self.kd[i] * (v - qd[i]);
            out[i] = raw.clamp(-self.limit[i], self.limit[i]);
        }
    }

    /// The torque acting on the robot, `f_h`, at plant state `x` of a
    /// [`PatientArm`] (`[q; q̇; τ_p]`, or `[q; q̇]` without lag), into `out`.
    ///
    /// # Panics
    /// When `x` or `out` is too short.
    pub fn torque(&self, t: f64, x: &[f64], out: &mut [f64]) {
        let n = self.n_joints();
        if self.has_lag() {
            out[..n].copy_from_slice(&x[2 * n..3 * n]);
        } else {
            self.demand(t, &x[..n], &x[n..2 * n], out);
        }
    }
}

/// A rigid arm with a [`Patient`] attached at its joints:
/// `M q̈ + C q̇ + G = τ + f_h` (6.1), `f_h` from the patient's PD, limit and
/// lag. State `x = [q; q̇; τ_p]` (`3n`; `[q; q̇]`, `2n`, when `T_r = 0`),
/// input `u = τ` (`n`), output `y = [q; q̇]` (`2n`).
pub struct PatientArm {
    arm: RigidArm,
    patient: Patient,
    n: usize,
    rhs: Vec<f64>,
    f_h: Vec<f64>,
    demand: Vec<f64>,
}

impl std::fmt::Debug for PatientArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PatientArm")
            .field("arm", &self.arm)
            .field("patient", &self.patient)
            .finish()
    }
}

impl PatientArm {
    /// The arm of `model` (no other force, no input saturation) with
    /// `patient`.
    ///
    /// # Errors
    /// [`PatientError::Size`] when the patient's joint count differs from
    /// the model's.
    pub fn new(model: Model, patient: Patient) -> Result<Self, PatientError> {
        let n = model.nv();
        if patient.n_joints() != n {
            return Err(PatientError::Size {
                field: "intention",
                expected: n,
                actual: patient.n_joints(),
            });
        }
        Ok(Self {
            arm: RigidArm::new(model),
            patient,
            n,
            rhs: vec![0.0; n],
            f_h: vec![0.0; n],
            demand: vec![0.0; n],
        })
    }

    /// The patient.
    pub fn patient(&self) -> &Patient {
        &self.patient
    }

    /// The arm (e.g. for its last dynamics error).
    pub fn arm(&self) -> &RigidArm {
        &self.arm
    }

    /// The initial plant state for `q(0)`, `q̇(0)`: the patient starts
    /// relaxed, `τ_p(0) = 0`.
    ///
    /// # Panics
    /// When `q0` or `qd0` does not have one entry per joint.
    pub fn initial_state(&self, q0: &[f64], qd0: &[f64]) -> Vec<f64> {
        assert_eq!(q0.len(), self.n, "PatientArm::initial_state: q0");
        assert_eq!(qd0.len(), self.n, "PatientArm::initial_state: qd0");
        let mut x = Vec::with_capacity(self.n_states());
        x.extend_from_slice(q0);
        x.extend_from_slice(qd0);
        if self.patient.has_lag() {
            x.extend(std::iter::repeat_n(0.0, self.n));
        }
        x
    }

    /// `f_h` at `(t, x)` (see [`Patient::torque`]).
    pub fn human_torque(&self, t: f64, x: &[f64], out: &mut [f64]) {
        self.patient.torque(t, x, out);
    }
}

impl Plant for PatientArm {
    fn n_states(&self) -> usize {
        if self.patient.has_lag() {
            3 * self.n
        } else {
            2 * self.n
        }
    }
    fn n_inputs(&self) -> usize {
        self.n
    }
    fn n_outputs(&self) -> usize {
        2 * self.n
    }
    fn derivative(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let n = self.n;
        let (q, qd) = (&x[..n], &x[n..2 * n]);
        self.patient.torque(t, x, &mut self.f_h);
        for i in 0..n {
            self.rhs[i] = u[i] + self.f_h[i];
        }
        dx[..n].copy_from_slice(qd);
        self.arm
            .accelerations(t, q, qd, &self.rhs, &mut dx[n..2 * n]);
        if self.patient.has_lag() {
            self.patient.demand(t, q, qd, &mut self.demand);
            let inv = 1.0 / self.patient.lag;
            for i in 0..n {
                dx[2 * n + i] = (self.demand[i] - x[2 * n + i]) * inv;
            }
        }
    }
    fn output(&mut self, _t: f64, x: &[f64], y: &mut [f64]) {
        y.copy_from_slice(&x[..2 * self.n]);
    }
}
