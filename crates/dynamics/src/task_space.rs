//! Task-space (operational-space) dynamics of one frame.
//!
//! For task coordinates `x` whose velocity is `ẋ = J q̇` (selected rows of the
//! frame's local-world-aligned Jacobian), the joint-space model
//! `M q̈ + C q̇ + G = τ` becomes `M_x ẍ + C_x ẋ + G_x = F` with `τ = Jᵀ F`:
//!
//! ```text
//! M_x = (J M⁻¹ Jᵀ)⁻¹,  J̄ = M⁻¹ Jᵀ M_x  (dynamically consistent inverse),
//! C_x = J̄ᵀ C J̄ − M_x J̇ J̄,   G_x = J̄ᵀ G.
//! ```
//!
//! For a square, invertible `J` (the thesis's case: a planar 2R arm with a
//! 2-D task) `J̄ = J⁻¹` and these are the corrected (4.1) of the ERRATA:
//! `M_x = J⁻ᵀ M J⁻¹`, `C_x = J⁻ᵀ (C − M J⁻¹ J̇) J⁻¹`, `G_x = J⁻ᵀ G`
//! (the printed `Jᵀ M J⁻¹` is not even symmetric). With these,
//! `Ṁ_x − 2 C_x` is skew-symmetric, as in joint space.
//!
//! Near a singular configuration `M_x` blows up: [`TaskSpace::compute`]
//! returns [`Error::SingularJacobian`] when the smallest singular value of `J`
//! falls below the configured threshold.

use nalgebra::{DMatrix, DVector, Matrix6};

use crate::kinematics::frame_placement_unchecked;
use crate::linalg::{cholesky_in_place, cholesky_inverse, cholesky_solve_in_place};
use crate::{
    Data, Error, FrameId, Model, ReferenceFrame, coriolis_matrix, crba,
    frame_jacobian_time_variation, gravity,
};

/// Task-space dynamics at one state (views into the [`TaskSpace`] buffers).
#[derive(Debug)]
pub struct TaskDynamics<'a> {
    /// Task position: the selected rows of `[p; 0]` (the frame origin in the
    /// world; angular rows read 0 — orientation has no global coordinates).
    pub x: &'a DVector<f64>,
    /// Task velocity `ẋ = J q̇`.
    pub xd: &'a DVector<f64>,
    /// Task Jacobian `J` (m × n).
    pub jacobian: &'a DMatrix<f64>,
    /// `J̇` (m × n).
    pub jacobian_dot: &'a DMatrix<f64>,
    /// `M_x` (m × m), symmetric positive definite.
    pub mass: &'a DMatrix<f64>,
    /// `C_x` (m × m).
    pub coriolis: &'a DMatrix<f64>,
    /// `G_x` (m).
    pub gravity: &'a DVector<f64>,
    /// Smallest singular value of `J`.
    pub sigma_min: f64,
}

/// Preallocated task-space computation for one frame and row selection.
#[derive(Debug, Clone)]
pub struct TaskSpace {
    frame: FrameId,
    rows: Vec<usize>,
    min_singular_value: f64,
    x: DVector<f64>,
    xd: DVector<f64>,
    j: DMatrix<f64>,
    jd: DMatrix<f64>,
    chol_m: DMatrix<f64>,
    y: DMatrix<f64>,
    lambda_inv: DMatrix<f64>,
    lambda: DMatrix<f64>,
    jbar: DMatrix<f64>,
    cj: DMatrix<f64>,
    jdj: DMatrix<f64>,
    cx: DMatrix<f64>,
    gx: DVector<f64>,
    g: DVector<f64>,
}

impl TaskSpace {
    /// Task coordinates = `rows` of the frame's local-world-aligned Jacobian
    /// (0, 1, 2: x, y, z of the frame origin; 3, 4, 5: angular), e.g. `[0, 2]`
    /// for a planar arm in the world x–z plane. A configuration whose `J` has
    /// a singular value below `min_singular_value` is an error.
    ///
    /// # Errors
    /// [`Error::InvalidTask`] for no rows, repeated rows, a row above 5, more
    /// rows than joints or a non-positive threshold; [`Error::UnknownFrame`].
    pub fn new(
        model: &Model,
        frame: FrameId,
        rows: &[usize],
        min_singular_value: f64,
    ) -> Result<Self, Error> {
        let n = model.nv();
        let m = rows.len();
        if model.frames().get(frame.0).is_none() {
            return Err(Error::UnknownFrame {
                name: format!("#{}", frame.0),
            });
        }
        let bad = |reason: String| Err(Error::InvalidTask { reason });
        if m == 0 || m > 6 {
            return bad(format!("{m} task rows (need 1 to 6)"));
        }
        if m > n {
            return bad(format!(
                "{m} task rows but only {n} joints: J Jᵀ would be singular"
            ));
        }
        if rows.iter().any(|&r| r > 5) {
            return bad(format!("rows {rows:?}: each must be 0..=5"));
        }
        for (k, r) in rows.iter().enumerate() {
            if rows[..k].contains(r) {
                return bad(format!("row {r} repeated"));
            }
        }
        if !(min_singular_value > 0.0 && min_singular_value.is_finite()) {
            return bad(format!(
                "min_singular_value {min_singular_value} must be positive"
            ));
        }
        Ok(Self {
            frame,
            rows: rows.to_vec(),
            min_singular_value,
            x: DVector::zeros(m),
            xd: DVector::zeros(m),
            j: DMatrix::zeros(m, n),
            jd: DMatrix::zeros(m, n),
            chol_m: DMatrix::zeros(n, n),
            y: DMatrix::zeros(n, m),
            lambda_inv: DMatrix::zeros(m, m),
            lambda: DMatrix::zeros(m, m),
            jbar: DMatrix::zeros(n, m),
            cj: DMatrix::zeros(n, m),
            jdj: DMatrix::zeros(m, m),
            cx: DMatrix::zeros(m, m),
            gx: DVector::zeros(m),
            g: DVector::zeros(n),
        })
    }

    /// Task dimension `m`.
    pub fn dim(&self) -> usize {
        self.rows.len()
    }

    /// Computes `M_x`, `C_x`, `G_x` (and `x`, `ẋ`, `J`, `J̇`) at `(q, q̇)`.
    ///
    /// # Errors
    /// [`Error::SingularJacobian`] near a singularity; bad `q`, `q̇`; a
    /// `data` of another model.
    pub fn compute<'a>(
        &'a mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        qd: &[f64],
    ) -> Result<TaskDynamics<'a>, Error> {
        let n = model.nv();
        let m = self.rows.len();
        if self.j.ncols() != n || self.frame.0 >= model.frames().len() {
            return Err(Error::SolverMismatch {
                solver: "TaskSpace",
                built_for: self.j.ncols(),
                model_joints: n,
            });
        }
        {
            let (j6, jd6) = frame_jacobian_time_variation(
                model,
                data,
                q,
                qd,
                self.frame,
                ReferenceFrame::LocalWorldAligned,
            )?;
            for (k, &r) in self.rows.iter().enumerate() {
                for c in 0..n {
                    self.j[(k, c)] = j6[(r, c)];
                    self.jd[(k, c)] = jd6[(r, c)];
                }
            }
        }
        let p = frame_placement_unchecked(model, data, self.frame).trans;
        for (k, &r) in self.rows.iter().enumerate() {
            self.x[k] = if r < 3 { p[r] } else { 0.0 };
            self.xd[k] = (0..n).map(|c| self.j[(k, c)] * qd[c]).sum();
        }
        // σ_min(J) from the eigenvalues of J Jᵀ, padded to 6 × 6 with its trace
        let mut jjt = Matrix6::<f64>::zeros();
        let mut trace = 0.0;
        for a in 0..m {
            for b in 0..m {
                let s: f64 = (0..n).map(|c| self.j[(a, c)] * self.j[(b, c)]).sum();
                jjt[(a, b)] = s;
            }
            trace += jjt[(a, a)];
        }
        for a in m..6 {
            jjt[(a, a)] = trace.max(1.0);
        }
        let sigma_min = jjt.symmetric_eigenvalues().min().max(0.0).sqrt();
        if sigma_min.is_nan() || sigma_min < self.min_singular_value {
            return Err(Error::SingularJacobian {
                frame: model.frames()[self.frame.0].name.clone(),
                sigma_min,
                threshold: self.min_singular_value,
            });
        }
        self.chol_m.copy_from(crba(model, data, q)?);
        if let Err(k) = cholesky_in_place(&mut self.chol_m) {
            return Err(Error::SingularMassMatrix {
                joint: model.joint_names()[k].clone(),
                value: f64::NAN,
            });
        }
        // Y = M⁻¹ Jᵀ, M_x⁻¹ = J Y, M_x, J̄ = Y M_x
        for a in 0..n {
            for b in 0..m {
                self.y[(a, b)] = self.j[(b, a)];
            }
        }
        cholesky_solve_in_place(&self.chol_m, &mut self.y);
        self.lambda_inv.gemm(1.0, &self.j, &self.y, 0.0);
        // symmetrise against round-off, then invert
        for a in 0..m {
            for b in 0..a {
                let s = 0.5 * (self.lambda_inv[(a, b)] + self.lambda_inv[(b, a)]);
                self.lambda_inv[(a, b)] = s;
                self.lambda_inv[(b, a)] = s;
            }
        }
        if cholesky_in_place(&mut self.lambda_inv).is_err() {
            return Err(Error::SingularJacobian {
                frame: model.frames()[self.frame.0].name.clone(),
                sigma_min,
                threshold: self.min_singular_value,
            });
        }
        cholesky_inverse(&self.lambda_inv, &mut self.lambda);
        self.jbar.gemm(1.0, &self.y, &self.lambda, 0.0);
        // G_x = J̄ᵀ G
        self.g.copy_from_slice(gravity(model, data, q)?);
        self.gx.gemv_tr(1.0, &self.jbar, &self.g, 0.0);
        // C_x = J̄ᵀ C J̄ − M_x J̇ J̄
        let c = coriolis_matrix(model, data, q, qd)?;
        self.cj.gemm(1.0, c, &self.jbar, 0.0);
        self.cx.gemm_tr(1.0, &self.jbar, &self.cj, 0.0);
        self.jdj.gemm(1.0, &self.jd, &self.jbar, 0.0);
        self.cx.gemm(-1.0, &self.lambda, &self.jdj, 1.0);
        Ok(TaskDynamics {
            x: &self.x,
            xd: &self.xd,
            jacobian: &self.j,
            jacobian_dot: &self.jd,
            mass: &self.lambda,
            coriolis: &self.cx,
            gravity: &self.gx,
            sigma_min,
        })
    }
}
