//! # shri-blf
//!
//! Barrier Lyapunov functions and the constrained neural-adaptive
//! controllers of the thesis's chapters 2 and 3:
//!
//! * [`barrier`]: log, tangent (2.5), secant (3.1) and quadratic barriers
//!   with their derivatives in the constrained variable and in the bound, and
//!   the asymmetric form of ERRATA ch. 2;
//! * [`bounds`]: time-varying asymmetric intervals and the generators (2.45)
//!   and (3.34);
//! * [`ch2`]: the chapter-2 controller (tangent barrier, DC-motor
//!   backstepping, two RBF networks), [`TanBlfController`];
//! * [`ch3`]: the chapter-3 controller (secant or log barrier on the
//!   velocity error, constant or time-varying bounds, two acceleration
//!   options), [`SecBlfController`];
//! * [`feasibility`]: the design-parameter feasibility problem of §3.4,
//!   solved with a constrained optimiser;
//! * [`sampled`]: a sampled-data safety filter that keeps position and
//!   velocity bounds between samples, under a zero-order hold and model
//!   error, on top of any controller ([`SafetyFilter`]; behind DC motors'
//!   current lag, [`MotorFilter`]; on the time-delay estimates of the last
//!   period's residuals, [`ResidualEstimate`], [`VoltageEstimate`]).
//!
//! The equations are the thesis's as corrected in its errata; each item
//! cites the equation it implements.

// numerical kernels index several arrays in step; iterators would obscure them
#![allow(clippy::needless_range_loop)]

pub mod barrier;
pub mod bounds;
pub mod ch2;
pub mod ch3;
mod error;
pub mod feasibility;
pub mod sampled;
#[cfg(feature = "workspace-limits")]
pub mod workspace;

pub use barrier::{
    Asymmetric, AsymmetricValue, Barrier, BarrierValue, LogBarrier, QuadBarrier, SecBarrier,
    TanBarrier,
};
pub use bounds::{BoundLaw, BoundSource, Bounds, Centre, Distances, Interval};
pub use ch2::{TanBlfConfig, TanBlfController, TanBlfSignals};
pub use ch3::{
    Acceleration, InertiaFn, SecBlfConfig, SecBlfController, SecBlfSignals, VelocityBarrier,
};
pub use error::BlfError;
pub use sampled::motor::{InputLimit, Motor, MotorFilter, back_emf_margin};
pub use sampled::residual::{ResidualEstimate, VoltageEstimate};
pub use sampled::{
    JointBounds, Lagged, PositionBound, SafetyConfig, SafetyFilter, Status, VelocityBound,
};

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
