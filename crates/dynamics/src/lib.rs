//! # shri-dynamics
//!
//! Rigid-body dynamics of fixed-base robots described by URDF: forward
//! kinematics, frame Jacobians and their time variation, inverse dynamics
//! (RNEA), the mass matrix (CRBA), the Christoffel-form Coriolis matrix,
//! generalized gravity, forward dynamics (ABA), energies, task-space dynamics
//! and inverse kinematics.
//!
//! Design (as Pinocchio): a [`Model`] is the immutable description, a
//! [`Data`] the preallocated workspace for one model, and the algorithms are
//! free functions that write into the `Data` and return a view of the result.
//! No algorithm allocates once the `Data` exists. Bad input — a malformed
//! URDF, a `q` of the wrong length or with a NaN — is an [`Error`] naming what
//! and where, never a panic.
//!
//! Equation of motion, SI units throughout:
//!
//! ```text
//! M(q) q̈ + C(q, q̇) q̇ + G(q) = τ
//! ```
//!
//! ```
//! use shri_dynamics::{aba, crba, rnea, robots, Data, Model};
//! let model = Model::from_urdf_str(robots::TWO_LINK_CH4)?;
//! let mut data = Data::new(&model);
//! let (q, qd, qdd) = ([0.3, -0.5], [0.1, 0.2], [1.0, -1.0]);
//! let tau = rnea(&model, &mut data, &q, &qd, &qdd)?.to_vec();
//! let back = aba(&model, &mut data, &q, &qd, &tau)?;
//! assert!((back[0] - qdd[0]).abs() < 1e-12 && (back[1] - qdd[1]).abs() < 1e-12);
//! let m = crba(&model, &mut data, &q)?;
//! assert!(m[(0, 0)] > 0.0);
//! # Ok::<(), shri_dynamics::Error>(())
//! ```

mod aba;
mod coriolis;
mod crba;
mod data;
mod energy;
mod error;
mod gravity;
pub mod ik;
mod jacobian;
mod kinematics;
mod linalg;
mod mimic;
mod model;
mod rnea;
pub mod robots;
pub mod spatial;
pub mod task_space;
mod urdf;

/// The nalgebra version of this crate's API (re-exported so that callers use the same one).
pub use nalgebra;

pub use aba::aba;
pub use coriolis::coriolis_matrix;
pub use crba::{crba, mass_matrix_solve};
pub use data::Data;
pub use energy::{kinetic_energy, potential_energy};
pub use error::Error;
pub use gravity::{gravity, nonlinear_effects};
pub use jacobian::{ReferenceFrame, frame_jacobian, frame_jacobian_time_variation};
pub use kinematics::{forward_kinematics, frame_placement, update_frame_placements};
pub use mimic::MimicMode;
pub use model::{Frame, FrameId, Joint, JointLimits, JointType, Mimic, Model, ModelBuilder};
pub use rnea::rnea;
pub use spatial::{Force, Inertia, Mat3, Motion, Transform, Vec3};
pub use urdf::{INERTIA_TOLERANCE, LoadedUrdf, UrdfOptions, UrdfWarning};

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
