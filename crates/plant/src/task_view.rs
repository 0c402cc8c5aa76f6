//! A task-space view of an arm (chapter 4): the controller sees the end
//! effector's task coordinates and commands a task-space force.
//!
//! `x = [q; q̇]` (the arm's own state), `u = F` (m task forces, N), `τ = Jᵀ F`,
//! `y = [x_task; ẋ_task]` with `x_task` the selected world coordinates of the
//! frame origin and `ẋ_task = J q̇` (rows of the local-world-aligned Jacobian).
//!
//! With a [`HumanLimb`] attached ([`TaskSpaceArm::with_human`]) the arm is the
//! chapter-4 plant (4.1) corrected (ERRATA ch. 4): the human's force `f_H`
//! (4.4), computed from the same task coordinates, acts at the frame,
//! `τ̄ = Jᵀ(F + f_H)`, and the force sensor's reading is appended to the
//! output, `y = [x_task; ẋ_task; f_H]`.

use shri_core::Plant;
use shri_dynamics::{Data, FrameId, ReferenceFrame, frame_jacobian, frame_placement};

use crate::arm::RigidArm;
use crate::error::SimError;
use crate::human::HumanLimb;

/// The arm seen from one frame's task coordinates.
pub struct TaskSpaceArm {
    arm: RigidArm,
    data: Data,
    frame: FrameId,
    rows: Vec<usize>,
    tau: Vec<f64>,
    human: Option<HumanLimb>,
    /// Task position, velocity and human force scratch (length m each).
    x: Vec<f64>,
    xd: Vec<f64>,
    f_h: Vec<f64>,
}

impl std::fmt::Debug for TaskSpaceArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TaskSpaceArm")
            .field("arm", &self.arm)
            .field("rows", &self.rows)
            .field("human", &self.human)
            .finish()
    }
}

impl TaskSpaceArm {
    /// Task coordinates = linear `rows` (0, 1, 2 = world x, y, z) of `frame`.
    ///
    /// # Errors
    /// [`SimError::Config`] for an unknown frame, no rows, or rows outside 0..=2.
    pub fn new(arm: RigidArm, frame: FrameId, rows: Vec<usize>) -> Result<Self, SimError> {
        let cfg = |reason: String| SimError::Config(shri_core::ConfigError::new("task", reason));
        if frame.0 >= arm.model().frames().len() {
            return Err(cfg(format!("no frame #{}", frame.0)));
        }
        if rows.is_empty() || rows.iter().any(|&r| r > 2) {
            return Err(cfg(format!(
                "rows {rows:?}: need 1 to 3 linear rows in 0..=2"
            )));
        }
        let data = Data::new(arm.model());
        let n = arm.model().nv();
        let m = rows.len();
        Ok(Self {
            arm,
            data,
            frame,
            rows,
            tau: vec![0.0; n],
            human: None,
            x: vec![0.0; m],
            xd: vec![0.0; m],
            f_h: vec![0.0; m],
        })
    }

    /// Attaches a human limb (4.4) at the frame: its force `f_H` acts on the
    /// arm (`τ̄ = Jᵀ(F + f_H)`) and is appended to the output.
    ///
    /// # Errors
    /// [`SimError::Config`] (field `human`) when the limb's intention does not
    /// have one channel per task coordinate, or its parameters are not finite.
    pub fn with_human(mut self, limb: HumanLimb) -> Result<Self, SimError> {
        let cfg = |reason: String| SimError::Config(shri_core::ConfigError::new("human", reason));
        let m = self.rows.len();
        if limb.intention.channels.len() != m {
            return Err(cfg(format!(
                "intention has {} channels, the task has {m} coordinates",
                limb.intention.channels.len()
            )));
        }
        let (c0, c1) = limb.damping;
        let (g0, g1) = limb.stiffness;
        if ![c0, c1, g0, g1, limb.ramp].iter().all(|v| v.is_finite()) {
            return Err(cfg("damping, stiffness and ramp must be finite".into()));
        }
        self.human = Some(limb);
        Ok(self)
    }

    /// The attached human limb, if any.
    pub fn human(&self) -> Option<&HumanLimb> {
        self.human.as_ref()
    }

    /// Fills `x`, `ẋ` (task coordinates) from `data` after a Jacobian call,
    /// and `f_H` (zero without a human).
    fn task_motion(&mut self, t: f64, qd: &[f64]) {
        let n = self.tau.len();
        let p = frame_placement(self.arm.model(), &self.data, self.frame)
            .map(|p| p.trans)
            .unwrap_or_default();
        let j = self.data.jacobian();
        for (k, &r) in self.rows.iter().enumerate() {
            self.x[k] = p[r];
            self.xd[k] = (0..n).map(|c| j[(r, c)] * qd[c]).sum();
        }
        match &self.human {
            Some(h) => h.force(t, &self.x, &self.xd, &mut self.f_h),
            None => self.f_h.fill(0.0),
        }
    }

    /// The underlying arm.
    pub fn arm(&self) -> &RigidArm {
        &self.arm
    }
}

impl Plant for TaskSpaceArm {
    fn n_states(&self) -> usize {
        self.arm.n_states()
    }
    fn n_inputs(&self) -> usize {
        self.rows.len()
    }
    fn n_outputs(&self) -> usize {
        if self.human.is_some() {
            3 * self.rows.len()
        } else {
            2 * self.rows.len()
        }
    }
    fn derivative(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let n = self.tau.len();
        if frame_jacobian(
            self.arm.model(),
            &mut self.data,
            &x[..n],
            self.frame,
            ReferenceFrame::LocalWorldAligned,
        )
        .is_err()
        {
            dx.fill(f64::NAN);
            return;
        }
        if self.human.is_some() {
            self.task_motion(t, &x[n..2 * n]);
        }
        // without a human f_h stays zero (set so at construction)
        let j = self.data.jacobian();
        for c in 0..n {
            self.tau[c] = self
                .rows
                .iter()
                .zip(u)
                .zip(&self.f_h)
                .map(|((&r, f), fh)| j[(r, c)] * (f + fh))
                .sum();
        }
        self.arm.derivative(t, x, &self.tau, dx);
    }
    fn output(&mut self, t: f64, x: &[f64], y: &mut [f64]) {
        let n = self.tau.len();
        let m = self.rows.len();
        if frame_jacobian(
            self.arm.model(),
            &mut self.data,
            &x[..n],
            self.frame,
            ReferenceFrame::LocalWorldAligned,
        )
        .is_err()
        {
            y.fill(f64::NAN);
            return;
        }
        self.task_motion(t, &x[n..2 * n]);
        y[..m].copy_from_slice(&self.x);
        y[m..2 * m].copy_from_slice(&self.xd);
        if self.human.is_some() {
            y[2 * m..3 * m].copy_from_slice(&self.f_h);
        }
    }
}
