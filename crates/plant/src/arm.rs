//! A rigid robot arm as a [`Plant`]: `x = [q; q̇]`, `u = τ`, `y = [q; q̇]`.
//!
//! Equation of motion (thesis (2.1)/(2.4), with the disturbance and the
//! interaction force on the left-hand side as there):
//!
//! ```text
//! M(q) q̈ + C(q, q̇) q̇ + G(q) + d_r(t, q, q̇) + f(t, q, q̇) = τ
//! ```
//!
//! solved for `q̈` by ABA. `f` may be given in joint space or as a wrench
//! on a frame, mapped through the frame's Jacobian: `f = Jᵀ w`.

use shri_core::Plant;

use crate::{Saturation, SimError};
use shri_dynamics::{Data, FrameId, Model, ReferenceFrame, aba, frame_jacobian, frame_placement};

/// A joint-space signal `(t, q, q̇, out)` such as `d_r` or `f`.
pub type JointSignal = Box<dyn Fn(f64, &[f64], &[f64], &mut [f64]) + Send + Sync>;
/// Where a frame is and how it moves (world-aligned axes at the frame origin).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameMotion {
    /// Origin in the world (m).
    pub position: [f64; 3],
    /// `[ṗ; ω]`: linear (m/s) then angular (rad/s) velocity.
    pub velocity: [f64; 6],
}

/// A wrench `(t, frame motion) -> [f; n]` on a frame, in world-aligned axes
/// at the frame origin (linear first), e.g. a human limb's force law.
pub type WrenchSignal = Box<dyn Fn(f64, &FrameMotion) -> [f64; 6] + Send + Sync>;

/// A rigid arm with optional disturbance and external force.
pub struct RigidArm {
    model: Model,
    data: Data,
    disturbance: Option<JointSignal>,
    force: Option<JointSignal>,
    wrench: Option<(FrameId, WrenchSignal)>,
    saturation: Option<Vec<Saturation>>,
    rhs: Vec<f64>,
    tmp: Vec<f64>,
    /// The last dynamics error met by `derivative` (the trait has no error
    /// channel): the derivative is then NaN and the simulator stops on it.
    last_error: Option<shri_dynamics::Error>,
}

impl std::fmt::Debug for RigidArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RigidArm")
            .field("robot", &self.model.name())
            .field("n_joints", &self.model.nv())
            .finish()
    }
}

impl RigidArm {
    /// The arm of `model`, without disturbance or external force.
    pub fn new(model: Model) -> Self {
        let n = model.nv();
        let data = Data::new(&model);
        Self {
            model,
            data,
            disturbance: None,
            force: None,
            wrench: None,
            saturation: None,
            rhs: vec![0.0; n],
            tmp: vec![0.0; n],
            last_error: None,
        }
    }

    /// Adds the disturbance `d_r(t, q, q̇)` (joint space, N·m or N).
    pub fn with_disturbance(mut self, d: JointSignal) -> Self {
        self.disturbance = Some(d);
        self
    }

    /// Adds the interaction force `f(t, q, q̇)` in joint space.
    pub fn with_joint_force(mut self, f: JointSignal) -> Self {
        self.force = Some(f);
        self
    }

    /// Adds an interaction wrench on `frame`; it enters as `f = Jᵀ w`
    /// (local-world-aligned Jacobian), with the sign of `f` above.
    pub fn with_wrench(mut self, frame: FrameId, w: WrenchSignal) -> Self {
        self.wrench = Some((frame, w));
        self
    }

    /// Saturates the joint torques per channel before they act, `T(τ)` of
    /// (3.7) (`Saturation::Tanh`) or a hard clamp.
    ///
    /// # Errors
    /// [`SimError::Config`] when there is not one entry per joint or a limit
    /// is not positive and finite.
    pub fn with_input_saturation(mut self, s: Vec<Saturation>) -> Result<Self, SimError> {
        Saturation::validate_all(&s, self.model.nv(), "torque_limit")?;
        self.saturation = Some(s);
        Ok(self)
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The dynamics error that made the last derivative NaN, if any.
    pub fn last_error(&self) -> Option<&shri_dynamics::Error> {
        self.last_error.as_ref()
    }

    /// Joint accelerations for torques `tau` at `(q, q̇)` with the disturbance
    /// and force applied, into `qdd`.
    pub fn accelerations(&mut self, t: f64, q: &[f64], qd: &[f64], tau: &[f64], qdd: &mut [f64]) {
        let n = self.model.nv();
        self.rhs.copy_from_slice(tau);
        if let Some(s) = &self.saturation {
            Saturation::apply_all(s, &mut self.rhs);
        }
        if let Some(d) = &self.disturbance {
            d(t, q, qd, &mut self.tmp);
            for i in 0..n {
                self.rhs[i] -= self.tmp[i];
            }
        }
        if let Some(f) = &self.force {
            f(t, q, qd, &mut self.tmp);
            for i in 0..n {
                self.rhs[i] -= self.tmp[i];
            }
        }
        if let Some((frame, w)) = &self.wrench {
            if let Err(e) = frame_jacobian(
                &self.model,
                &mut self.data,
                q,
                *frame,
                ReferenceFrame::LocalWorldAligned,
            ) {
                self.last_error = Some(e);
                qdd.fill(f64::NAN);
                return;
            }
            let mut motion = FrameMotion::default();
            if let Ok(pose) = frame_placement(&self.model, &self.data, *frame) {
                motion.position = [pose.trans.x, pose.trans.y, pose.trans.z];
            }
            let j = self.data.jacobian();
            for r in 0..6 {
                motion.velocity[r] = (0..n).map(|c| j[(r, c)] * qd[c]).sum();
            }
            let wr = w(t, &motion);
            for i in 0..n {
                let mut s = 0.0;
                for (r, wr_r) in wr.iter().enumerate() {
                    s += j[(r, i)] * wr_r;
                }
                self.rhs[i] -= s;
            }
        }
        match aba(&self.model, &mut self.data, q, qd, &self.rhs) {
            Ok(a) => qdd.copy_from_slice(a),
            Err(e) => {
                self.last_error = Some(e);
                qdd.fill(f64::NAN);
            }
        }
    }
}

impl Plant for RigidArm {
    fn n_states(&self) -> usize {
        2 * self.model.nv()
    }
    fn n_inputs(&self) -> usize {
        self.model.nv()
    }
    fn n_outputs(&self) -> usize {
        2 * self.model.nv()
    }
    fn derivative(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let n = self.model.nv();
        let (q, qd) = x.split_at(n);
        let (dq, dqd) = dx.split_at_mut(n);
        dq.copy_from_slice(qd);
        self.accelerations(t, q, qd, u, dqd);
    }
    fn output(&mut self, _t: f64, x: &[f64], y: &mut [f64]) {
        y.copy_from_slice(x);
    }
}
