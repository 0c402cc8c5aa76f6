//! Inverse kinematics: closed form for planar 2R arms, damped least squares
//! for general chains.

use nalgebra::{Matrix6, Vector6};

use crate::kinematics::{forward_kinematics, frame_placement_unchecked};
use crate::spatial::{Mat3, Vec3, log3};
use crate::{Data, Error, FrameId, Model, ReferenceFrame, frame_jacobian};

/// Elbow branch of a planar 2R arm, by the sign of the elbow angle `q₂`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Elbow {
    /// `q₂ ≥ 0` (with counter-clockwise-positive angles: elbow to the right
    /// of the shoulder–wrist line, "elbow down" for a target above the shoulder).
    Positive,
    /// `q₂ ≤ 0`.
    Negative,
}

/// Joint angles `[q₁, q₂]` (rad) that put the tip of a planar 2R arm with
/// link lengths `l1`, `l2` (m) at `(x, y)` in the arm's plane, measured from
/// the shoulder, angles counter-clockwise from the x axis:
/// `x = l₁ cos q₁ + l₂ cos(q₁ + q₂)`, `y = l₁ sin q₁ + l₂ sin(q₁ + q₂)`.
///
/// For the bundled two-link URDFs the plane is the world x–z plane: pass
/// `(x_world, z_world)`.
///
/// # Errors
/// [`Error::Unreachable`] when `|l₁ − l₂| ≤ √(x² + y²) ≤ l₁ + l₂` fails (a
/// relative slack of 1e-12 absorbs round-off at the boundary);
/// [`Error::NonFiniteInput`] for a non-finite argument.
pub fn two_link_ik(l1: f64, l2: f64, x: f64, y: f64, elbow: Elbow) -> Result<[f64; 2], Error> {
    for (k, (name, v)) in [("l1", l1), ("l2", l2), ("x", x), ("y", y)]
        .into_iter()
        .enumerate()
    {
        if !v.is_finite() {
            return Err(Error::NonFiniteInput {
                argument: "two_link_ik",
                index: k,
                joint: name.into(),
                value: v,
            });
        }
    }
    let r2 = x * x + y * y;
    let (min_reach, max_reach) = ((l1 - l2).abs(), l1 + l2);
    let c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    if c2.is_nan() || c2.abs() > 1.0 + 1e-12 || l1 <= 0.0 || l2 <= 0.0 {
        return Err(Error::Unreachable {
            distance: r2.sqrt(),
            min_reach,
            max_reach,
        });
    }
    let c2 = c2.clamp(-1.0, 1.0);
    let s2 = (1.0 - c2 * c2).sqrt() * if elbow == Elbow::Positive { 1.0 } else { -1.0 };
    let q2 = s2.atan2(c2);
    let q1 = y.atan2(x) - (l2 * s2).atan2(l1 + l2 * c2);
    Ok([q1, q2])
}

/// Settings of [`DlsIk`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DlsConfig {
    /// Iteration limit.
    pub max_iterations: usize,
    /// Converged when the error norm (m, and rad if orientation is on) is below this.
    pub tolerance: f64,
    /// Damping `λ` of `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e` (m or rad).
    pub damping: f64,
    /// Largest `‖Δq‖` of one iteration.
    pub max_step: f64,
    /// Also match the target orientation.
    pub orientation: bool,
}

impl Default for DlsConfig {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            tolerance: 1e-10,
            damping: 1e-3,
            max_step: 0.5,
            orientation: false,
        }
    }
}

/// What [`DlsIk::solve`] aims for: a frame at a world position and,
/// optionally (with [`DlsConfig::orientation`]), a world orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkTarget {
    /// The frame to place.
    pub frame: FrameId,
    /// Target origin in the world (m).
    pub position: Vec3,
    /// Target rotation (columns: the frame's axes in the world).
    pub rotation: Option<Mat3>,
}

/// The outcome of a converged [`DlsIk::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkReport {
    /// Iterations used.
    pub iterations: usize,
    /// Final error norm.
    pub residual: f64,
}

/// Damped-least-squares IK for a frame of a general chain; allocates only in
/// [`DlsIk::new`]. Joint position limits are respected by clamping.
#[derive(Debug, Clone)]
pub struct DlsIk {
    config: DlsConfig,
    q: Vec<f64>,
}

impl DlsIk {
    /// A solver for `model`.
    pub fn new(model: &Model, config: DlsConfig) -> Self {
        Self {
            config,
            q: vec![0.0; model.nv()],
        }
    }

    /// Finds `q` (written into `q_out`) that places the target frame at the
    /// target pose, starting from `q0`.
    ///
    /// # Errors
    /// [`Error::NotConverged`] with the residual when the tolerance is not
    /// reached; bad `q0`; an unknown frame.
    pub fn solve(
        &mut self,
        model: &Model,
        data: &mut Data,
        target: &IkTarget,
        q0: &[f64],
        q_out: &mut [f64],
    ) -> Result<IkReport, Error> {
        let (frame, target_position, target_rotation) =
            (target.frame, &target.position, target.rotation.as_ref());
        let n = model.nv();
        if self.q.len() != n {
            return Err(Error::SolverMismatch {
                solver: "DlsIk",
                built_for: self.q.len(),
                model_joints: n,
            });
        }
        let finite = target
            .position
            .iter()
            .chain(target.rotation.iter().flat_map(|r| r.iter()))
            .position(|v| !v.is_finite());
        if let Some(index) = finite {
            return Err(Error::NonFiniteInput {
                argument: "target",
                index,
                joint: "IkTarget position (0..3) then rotation (3..12)".into(),
                value: f64::NAN,
            });
        }
        forward_kinematics(model, data, q0)?;
        if q_out.len() != n {
            return Err(Error::InputSize {
                argument: "q_out",
                expected: n,
                actual: q_out.len(),
            });
        }
        let rows = if self.config.orientation && target_rotation.is_some() {
            6
        } else {
            3
        };
        self.q.copy_from_slice(q0);
        let mut residual = f64::INFINITY;
        for it in 0..self.config.max_iterations {
            frame_jacobian(
                model,
                data,
                &self.q,
                frame,
                ReferenceFrame::LocalWorldAligned,
            )?;
            let pose = frame_placement_unchecked(model, data, frame);
            let j = data.jacobian();
            let mut e = Vector6::zeros();
            let dp = target_position - pose.trans;
            e.fixed_rows_mut::<3>(0).copy_from(&dp);
            if let (6, Some(rt)) = (rows, target_rotation) {
                {
                    e.fixed_rows_mut::<3>(3)
                        .copy_from(&log3(&(rt * pose.rot.transpose())));
                }
            }
            residual = e.norm();
            if residual < self.config.tolerance {
                q_out.copy_from_slice(&self.q);
                return Ok(IkReport {
                    iterations: it,
                    residual,
                });
            }
            // A = J Jᵀ + λ² I on the used rows, identity elsewhere
            let mut a = Matrix6::<f64>::identity();
            let lam2 = self.config.damping * self.config.damping;
            for r in 0..rows {
                for c in 0..rows {
                    let s: f64 = (0..n).map(|k| j[(r, k)] * j[(c, k)]).sum();
                    a[(r, c)] = s + if r == c { lam2 } else { 0.0 };
                }
            }
            let Some(chol) = a.cholesky() else { break };
            let y = chol.solve(&e);
            let mut norm2 = 0.0;
            for k in 0..n {
                let dq: f64 = (0..rows).map(|r| j[(r, k)] * y[r]).sum();
                self.q[k] += dq;
                norm2 += dq * dq;
            }
            let norm = norm2.sqrt();
            if norm > self.config.max_step {
                // undo part of the step
                let scale = self.config.max_step / norm;
                for k in 0..n {
                    let dq: f64 = (0..rows).map(|r| j[(r, k)] * y[r]).sum();
                    self.q[k] -= dq * (1.0 - scale);
                }
            }
            for (k, qk) in self.q.iter_mut().enumerate() {
                if let Some(jt) = model.coordinate_joint(k) {
                    *qk = qk.clamp(jt.limits.lower, jt.limits.upper);
                }
            }
        }
        Err(Error::NotConverged {
            iterations: self.config.max_iterations,
            residual,
        })
    }
}
