//! A task-space view of an arm (chapter 4): the controller sees the end
//! effector's task coordinates and commands a task-space force.
//!
//! `x = [q; q̇]` (the arm's own state), `u = F` (m task forces, N), `τ = Jᵀ F`,
//! `y = [x_task; ẋ_task]` with `x_task` the selected world coordinates of the
//! frame origin and `ẋ_task = J q̇` (rows of the local-world-aligned Jacobian).

use shri_core::Plant;
use shri_dynamics::{Data, FrameId, ReferenceFrame, frame_jacobian, frame_placement};

use crate::arm::RigidArm;
use crate::error::SimError;

/// The arm seen from one frame's task coordinates.
pub struct TaskSpaceArm {
    arm: RigidArm,
    data: Data,
    frame: FrameId,
    rows: Vec<usize>,
    tau: Vec<f64>,
}

impl std::fmt::Debug for TaskSpaceArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TaskSpaceArm")
            .field("arm", &self.arm)
            .field("rows", &self.rows)
            .finish()
    }
}

impl TaskSpaceArm {
    /// Task coordinates = linear `rows` (0, 1, 2 = world x, y, z) of `frame`.
    ///
    /// # Errors
    /// [`SimError::Config`] for an unknown frame, no rows, or rows outside 0..=2.
    pub fn new(arm: RigidArm, frame: FrameId, rows: Vec<usize>) -> Result<Self, SimError> {
        let cfg = |reason: String| SimError::Config {
            field: "task".into(),
            reason,
        };
        if frame.0 >= arm.model().frames().len() {
            return Err(cfg(format!("no frame #{}", frame.0)));
        }
        if rows.is_empty() || rows.iter().any(|&r| r > 2) {
            return Err(cfg(format!(
                "rows {rows:?}: need 1 to 3 linear rows in 0..=2"
            )));
        }
        let data = Data::new(arm.model());
        let n = arm.model().n_joints();
        Ok(Self {
            arm,
            data,
            frame,
            rows,
            tau: vec![0.0; n],
        })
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
        2 * self.rows.len()
    }
    fn derivative(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let n = self.tau.len();
        match frame_jacobian(
            self.arm.model(),
            &mut self.data,
            &x[..n],
            self.frame,
            ReferenceFrame::LocalWorldAligned,
        ) {
            Ok(j) => {
                for c in 0..n {
                    self.tau[c] = self.rows.iter().zip(u).map(|(&r, f)| j[(r, c)] * f).sum();
                }
                self.arm.derivative(t, x, &self.tau, dx);
            }
            Err(_) => dx.fill(f64::NAN),
        }
    }
    fn output(&mut self, _t: f64, x: &[f64], y: &mut [f64]) {
        let n = self.tau.len();
        let (q, qd) = x.split_at(n);
        let m = self.rows.len();
        if frame_jacobian(
            self.arm.model(),
            &mut self.data,
            q,
            self.frame,
            ReferenceFrame::LocalWorldAligned,
        )
        .is_err()
        {
            y.fill(f64::NAN);
            return;
        }
        let p = frame_placement(self.arm.model(), &self.data, self.frame)
            .map(|p| p.trans)
            .unwrap_or_default();
        let j = self.data.jacobian();
        for (k, &r) in self.rows.iter().enumerate() {
            y[k] = p[r];
            y[m + k] = (0..n).map(|c| j[(r, c)] * qd[c]).sum();
        }
    }
}
