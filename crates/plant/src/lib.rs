//! # shri-plant
//!
//! Simulated plants and the simulation loop of shri:
//!
//! * plants implementing [`shri_core::Plant`]: [`RigidArm`] (a shri-dynamics
//!   model with disturbance and interaction force, joint-space or as a
//!   wrench through the Jacobian) and [`MotorArm`] (the arm driven by DC
//!   motors, thesis (2.2)–(2.4)); the human limb of (4.4) ([`HumanLimb`]) as a
//!   force law coupled to an arm's end effector; a [`TaskSpaceArm`] view
//!   (task coordinates out, task forces in: `τ = Jᵀ F`) for chapter 4; the
//!   time-varying environment of (5.4) ([`Environment`]) as a plant in the
//!   corrected state-space form (5.24), or as a massless contact wrench;
//! * per-channel [`Saturation`] (smooth `tanh`, (3.7), or hard clamp);
//! * integrators: fixed-step [`Rk4`] and adaptive [`DormandPrince54`];
//! * the closed loop [`Simulation`] in continuous or sampled mode, with
//!   seeded measurement noise, recording a [`Trace`] (CSV) and [`Metrics`];
//! * a baseline [`ComputedTorquePd`] controller.
//!
//! A run never steps silently through a NaN: a non-finite state, output or
//! command ends it with a [`SimError`] naming the signal and the time.

// numerical kernels index several arrays in step; iterators would obscure them
#![allow(clippy::needless_range_loop)]

mod arm;
mod control;
mod environment;
mod error;
mod human;
mod integrate;
mod motor;
pub mod patient;
mod saturation;
mod sim;
mod task_view;
mod trace;

pub use arm::{FrameMotion, JointSignal, RigidArm, WrenchSignal};
pub use control::{ComputedTorquePd, FnController, Passive};
pub use environment::Environment;
pub use error::SimError;
pub use human::HumanLimb;
pub use integrate::{DormandPrince54, DormandPrinceConfig, Rk4, Stats};
pub use motor::{MotorArm, MotorParams, TimeSignal};
pub use saturation::Saturation;
pub use sim::{
    Integrator, MAX_TRACE_VALUES, MONITOR_POINTS, Mode, Monitor, Noise, Probe, RunStats, SimConfig,
    Simulation,
};
pub use task_view::TaskSpaceArm;
pub use trace::{Metrics, Trace};

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
