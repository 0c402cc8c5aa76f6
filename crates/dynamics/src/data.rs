//! The preallocated workspace of one model.

use nalgebra::{DMatrix, Matrix6};

use crate::spatial::{Force, Inertia, Mat3, Motion, Transform, Vec3};
use crate::{Error, Model};

/// Rate of change of a world-frame spatial inertia, `İ = (v×*) I − I (v×)`,
/// stored like [`Inertia`] without the (constant) mass: `ḣ` and `İ_o`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct InertiaRate {
    pub(crate) first_moment: Vec3,
    pub(crate) rot_origin: Mat3,
}

impl InertiaRate {
    pub(crate) const ZERO: Self = Self {
        first_moment: Vec3::new(0.0, 0.0, 0.0),
        rot_origin: Mat3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };
}

/// Workspace for the algorithms of one [`Model`]: every buffer an algorithm
/// writes is allocated here, once, so that no algorithm allocates.
///
/// Results are read through the algorithms' return values or the accessors
/// below; each accessor documents which algorithm fills it.
#[derive(Debug, Clone)]
pub struct Data {
    /// Moving joints (bodies but the world).
    pub(crate) n: usize,
    /// Degrees of freedom.
    pub(crate) n_dof: usize,
    pub(crate) n_frames: usize,
    /// Per body: placement in the parent body frame at the current `q`.
    pub(crate) li_mi: Vec<Transform>,
    /// Per body: placement in the world.
    pub(crate) o_mi: Vec<Transform>,
    /// Per frame: placement in the world.
    pub(crate) o_mf: Vec<Transform>,
    pub(crate) v: Vec<Motion>,
    pub(crate) a: Vec<Motion>,
    pub(crate) f: Vec<Force>,
    pub(crate) tau: Vec<f64>,
    pub(crate) g: Vec<f64>,
    pub(crate) nle: Vec<f64>,
    pub(crate) qdd: Vec<f64>,
    pub(crate) mass: DMatrix<f64>,
    /// The Cholesky factor of `mass` ([`crate::mass_matrix_solve`]).
    pub(crate) chol: DMatrix<f64>,
    /// The right-hand side of [`crate::mass_matrix_solve`].
    pub(crate) rhs: DMatrix<f64>,
    pub(crate) coriolis: DMatrix<f64>,
    pub(crate) jac: DMatrix<f64>,
    pub(crate) jdot: DMatrix<f64>,
    // articulated-body algorithm
    pub(crate) ia: Vec<Matrix6<f64>>,
    pub(crate) pa: Vec<Force>,
    pub(crate) u_aba: Vec<Force>,
    pub(crate) d_aba: Vec<f64>,
    pub(crate) uu_aba: Vec<f64>,
    pub(crate) c_aba: Vec<Motion>,
    // world-frame quantities (CRBA, Coriolis, Jacobians)
    pub(crate) s_w: Vec<Motion>,
    pub(crate) sdot_w: Vec<Motion>,
    pub(crate) v_w: Vec<Motion>,
    /// Composite inertias: world frame in the Coriolis matrix, body frames in CRBA.
    pub(crate) ic_w: Vec<Inertia>,
    pub(crate) icdot_w: Vec<InertiaRate>,
    pub(crate) mu_w: Vec<Force>,
    /// Bodies supporting the frame of the last Jacobian, root first: the
    /// first `chain_len` entries (fixed length, so a cloned `Data` needs no
    /// allocation either).
    pub(crate) chain: Vec<usize>,
    pub(crate) chain_len: usize,
    /// The degree-of-freedom buffers of a model with coupled mimic joints
    /// (every buffer above is then per joint).
    pub(crate) dof: Option<Box<crate::mimic::DofData>>,
}

impl Data {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.n_joints();
        let nb = n + 1;
        let nf = model.frames.len();
        Self {
            n,
            n_frames: nf,
            li_mi: vec![Transform::IDENTITY; nb],
            o_mi: vec![Transform::IDENTITY; nb],
            o_mf: vec![Transform::IDENTITY; nf],
            v: vec![Motion::ZERO; nb],
            a: vec![Motion::ZERO; nb],
            f: vec![Force::ZERO; nb],
            tau: vec![0.0; n],
            g: vec![0.0; n],
            nle: vec![0.0; n],
            qdd: vec![0.0; n],
            mass: DMatrix::zeros(n, n),
            chol: DMatrix::zeros(n, n),
            rhs: DMatrix::zeros(n, 1),
            coriolis: DMatrix::zeros(n, n),
            jac: DMatrix::zeros(6, n),
            jdot: DMatrix::zeros(6, n),
            ia: vec![Matrix6::zeros(); nb],
            pa: vec![Force::ZERO; nb],
            u_aba: vec![Force::ZERO; nb],
            d_aba: vec![0.0; nb],
            uu_aba: vec![0.0; nb],
            c_aba: vec![Motion::ZERO; nb],
            s_w: vec![Motion::ZERO; nb],
            sdot_w: vec![Motion::ZERO; nb],
            v_w: vec![Motion::ZERO; nb],
            ic_w: vec![Inertia::ZERO; nb],
            icdot_w: vec![InertiaRate::ZERO; nb],
            mu_w: vec![Force::ZERO; nb],
            chain: vec![0; nb],
            chain_len: 0,
            n_dof: model.nv(),
            dof: model
                .coupling
                .as_ref()
                .map(|_| Box::new(crate::mimic::DofData::new(n, model.nv()))),
        }
    }

    pub(crate) fn check(&self, model: &Model) -> Result<(), Error> {
        // (a coupled model has fewer degrees of freedom than joints, an
        // independent one as many: the counts tell the two Data apart)
        if self.n != model.n_joints()
            || self.n_dof != model.nv()
            || self.n_frames != model.frames.len()
        {
            return Err(self.mismatch(model));
        }
        Ok(())
    }

    /// The error of a `Data` made for another model than `model`.
    pub(crate) fn mismatch(&self, model: &Model) -> Error {
        Error::DataMismatch {
            data_joints: self.n,
            data_dofs: self.n_dof,
            data_frames: self.n_frames,
            model_joints: model.n_joints(),
            model_dofs: model.nv(),
            model_frames: model.frames.len(),
        }
    }

    /// World placement of each body (index 0 = world, `i` = body of joint
    /// `i − 1`, i.e. the joint frame): filled by
    /// [`forward_kinematics`](crate::forward_kinematics),
    /// [`coriolis_matrix`](crate::coriolis_matrix),
    /// [`potential_energy`](crate::potential_energy), and, for the bodies
    /// supporting the frame, the Jacobian functions. The local-frame
    /// algorithms ([`rnea`](crate::rnea), [`crba`](crate::crba),
    /// [`aba`](crate::aba), [`gravity`](crate::gravity)) fill only
    /// [`Data::joint_placements_local`].
    pub fn body_placements(&self) -> &[Transform] {
        &self.o_mi
    }

    /// Placement of each body in its parent body's frame at the last `q`.
    pub fn joint_placements_local(&self) -> &[Transform] {
        &self.li_mi
    }

    /// World placement of every frame (link), filled by
    /// [`update_frame_placements`](crate::update_frame_placements).
    pub fn frame_placements(&self) -> &[Transform] {
        &self.o_mf
    }

    /// Spatial velocity of each body in its own frame, filled by
    /// [`rnea`](crate::rnea), [`aba`](crate::aba),
    /// [`kinetic_energy`](crate::kinetic_energy).
    pub fn body_velocities(&self) -> &[Motion] {
        &self.v
    }

    /// The last mass matrix computed by [`crba`](crate::crba) (per degree
    /// of freedom).
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        self.dof.as_ref().map_or(&self.mass, |d| &d.mass)
    }

    /// The last Coriolis matrix computed by [`coriolis_matrix`](crate::coriolis_matrix).
    pub fn coriolis(&self) -> &DMatrix<f64> {
        self.dof.as_ref().map_or(&self.coriolis, |d| &d.coriolis)
    }

    /// The last Jacobian computed by [`frame_jacobian`](crate::frame_jacobian)
    /// or [`frame_jacobian_time_variation`](crate::frame_jacobian_time_variation).
    pub fn jacobian(&self) -> &DMatrix<f64> {
        self.dof.as_ref().map_or(&self.jac, |d| &d.jac)
    }

    /// The last `J̇` computed by [`frame_jacobian_time_variation`](crate::frame_jacobian_time_variation).
    pub fn jacobian_time_variation(&self) -> &DMatrix<f64> {
        self.dof.as_ref().map_or(&self.jdot, |d| &d.jdot)
    }
}
