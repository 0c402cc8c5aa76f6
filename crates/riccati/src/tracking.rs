//! Chapter 5's tracking side (feature `tracking`): the position controller
//! (5.28) that tracks an interaction plan's joint trajectory while feeding
//! the planned interaction force forward.
//!
//! With `e = q_d − q`, `σ = ė + μe` (5.26), `q̇_y = q̇_d + μe` and
//! `q̈_y = q̈_d + μė` (ERRATA ch. 5: the printed `q̈_y = q̈_d − μė` has the
//! wrong sign), the control is
//!
//! ```text
//! τ = M(q) q̈_y + C(q, q̇) q̇_y + G(q) − Jᵀ f_e(t) + κ_p σ + κ_i ∫σ dt     (5.28), ERRATA
//! ```
//!
//! (ERRATA: `−Jᵀf_e`, the force the environment applies being `−f_e`),
//! where `J` is the linear part of the end-effector Jacobian in the plan's
//! task axes and `f_e(t)` the planned force, supplied by the caller. The
//! controller state is `ξ = ∫σ dt`. A step allocates nothing.

use nalgebra::DMatrix;
use shri_core::{ControlError, Controller, Reference, check_finite_output};
use shri_dynamics::{
    Data, FrameId, Model, ReferenceFrame, coriolis_matrix, crba, frame_jacobian_time_variation,
    gravity,
};

/// The planned interaction force `f_e(t)` in the task axes.
pub type ForcePlan = Box<dyn Fn(f64, &mut [f64]) + Send>;

/// The gains of (5.26), (5.28).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionGains {
    /// `μ` of (5.26) (1/s; §5.5: 100).
    pub mu: f64,
    /// `κ_p` of (5.28) (§5.5: 10).
    pub kappa_p: f64,
    /// `κ_i` of (5.28) (§5.5: 0.2).
    pub kappa_i: f64,
}

/// The position controller (5.28), ERRATA ch. 5 (see the module docs).
pub struct PositionController {
    model: Model,
    data: Data,
    frame: FrameId,
    axes: Vec<usize>,
    gains: PositionGains,
    force: ForcePlan,
    m: DMatrix<f64>,
    c: DMatrix<f64>,
    g: Vec<f64>,
    fe: Vec<f64>,
    e: Vec<f64>,
    ed: Vec<f64>,
    sigma: Vec<f64>,
    qy_d: Vec<f64>,
    qy_dd: Vec<f64>,
}

impl std::fmt::Debug for PositionController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PositionController")
            .field("frame", &self.frame)
            .field("axes", &self.axes)
            .field("gains", &self.gains)
            .finish_non_exhaustive()
    }
}

impl PositionController {
    /// The controller for `model` with the end effector `frame`, the planned
    /// force `force` acting along the world `axes` (`[0, 2]`: the x–z plane).
    ///
    /// # Errors
    /// [`crate::Error::Invalid`] for a gain that is not finite and `≥ 0` or
    /// an axis outside `0..3`, [`crate::Error::Empty`] for no axis.
    pub fn new(
        model: Model,
        frame: FrameId,
        axes: Vec<usize>,
        gains: PositionGains,
        force: ForcePlan,
    ) -> Result<Self, crate::Error> {
        for (what, v) in [
            ("mu", gains.mu),
            ("kappa_p", gains.kappa_p),
            ("kappa_i", gains.kappa_i),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(crate::Error::Invalid {
                    field: what,
                    value: v,
                    requirement: "finite and ≥ 0",
                });
            }
        }
        if axes.is_empty() {
            return Err(crate::Error::Empty { field: "axes" });
        }
        if let Some(a) = axes.iter().find(|a| **a > 2) {
            return Err(crate::Error::Invalid {
                field: "axes",
                value: *a as f64,
                requirement: "a world axis 0, 1 or 2",
            });
        }
        let n = model.nv();
        let data = Data::new(&model);
        Ok(Self {
            data,
            frame,
            gains,
            force,
            m: DMatrix::zeros(n, n),
            c: DMatrix::zeros(n, n),
            g: vec![0.0; n],
            fe: vec![0.0; axes.len()],
            e: vec![0.0; n],
            ed: vec![0.0; n],
            sigma: vec![0.0; n],
            qy_d: vec![0.0; n],
            qy_dd: vec![0.0; n],
            axes,
            model,
        })
    }

    /// The gains.
    pub fn gains(&self) -> PositionGains {
        self.gains
    }
}

impl Controller for PositionController {
    fn n_states(&self) -> usize {
        self.model.nv()
    }
    fn n_outputs(&self) -> usize {
        self.model.nv()
    }
    fn output(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        let n = self.model.nv();
        let (q, qd) = (&y[..n], &y[n..2 * n]);
        let mu = self.gains.mu;
        for i in 0..n {
            self.e[i] = r.pos[i] - q[i];
            self.ed[i] = r.vel[i] - qd[i];
            self.sigma[i] = self.ed[i] + mu * self.e[i];
            self.qy_d[i] = r.vel[i] + mu * self.e[i];
            self.qy_dd[i] = r.acc[i] + mu * self.ed[i];
        }
        let fail = |e: shri_dynamics::Error| ControlError::Infeasible {
            what: format!("dynamics: {e}"),
            value: f64::NAN,
            bound: 0.0,
            t,
        };
        // C q̇_y + G = nle(q, q̇) − C q̇ + C q̇_y: use M and the Coriolis matrix
        self.m
            .copy_from(crba(&self.model, &mut self.data, q).map_err(fail)?);
        self.c
            .copy_from(coriolis_matrix(&self.model, &mut self.data, q, qd).map_err(fail)?);
        self.g
            .copy_from_slice(gravity(&self.model, &mut self.data, q).map_err(fail)?);
        let (j, _) = frame_jacobian_time_variation(
            &self.model,
            &mut self.data,
            q,
            qd,
            self.frame,
            ReferenceFrame::LocalWorldAligned,
        )
        .map_err(fail)?;
        (self.force)(t, &mut self.fe);
        for i in 0..n {
            let mut jt_fe = j[(self.axes[0], i)] * self.fe[0];
            for (a, f) in self.axes.iter().zip(&self.fe).skip(1) {
                jt_fe += j[(*a, i)] * f;
            }
            u[i] = (0..n)
                .map(|k| self.m[(i, k)] * self.qy_dd[k] + self.c[(i, k)] * self.qy_d[k])
                .sum::<f64>()
                + self.g[i]
                - jt_fe
                + self.gains.kappa_p * self.sigma[i]
                + self.gains.kappa_i * xi[i];
        }
        check_finite_output(t, u)
    }
    fn derivative(&mut self, _t: f64, _xi: &[f64], y: &[f64], r: &Reference, dxi: &mut [f64]) {
        let n = self.model.nv();
        for i in 0..n {
            dxi[i] = (r.vel[i] - y[n + i]) + self.gains.mu * (r.pos[i] - y[i]);
        }
    }
}
