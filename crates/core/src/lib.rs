//! # shri-core
//!
//! The small vocabulary every other shri crate speaks: continuous-time
//! [`Plant`]s and [`Controller`]s with their own state, the [`Reference`] a
//! controller tracks, the [`ControlError`] a controller returns instead of
//! ever emitting a non-finite command, and the [`ConfigError`] every crate's
//! configuration checks ([`config`]) return.
//!
//! Signals cross these traits as `&[f64]` slices, so no crate's linear-algebra
//! types (or their versions) leak into another crate's API.
//!
//! ```
//! use shri_core::{Controller, ControlError, Plant, Reference};
//!
//! /// A unit mass: x = [position, velocity], u = [force], y = x.
//! struct Mass;
//! impl Plant for Mass {
//!     fn n_states(&self) -> usize { 2 }
//!     fn n_inputs(&self) -> usize { 1 }
//!     fn n_outputs(&self) -> usize { 2 }
//!     fn derivative(&mut self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
//!         dx[0] = x[1];
//!         dx[1] = u[0];
//!     }
//!     fn output(&mut self, _t: f64, x: &[f64], y: &mut [f64]) { y.copy_from_slice(x); }
//! }
//!
//! /// PD control with no state of its own.
//! struct Pd { kp: f64, kd: f64 }
//! impl Controller for Pd {
//!     fn n_states(&self) -> usize { 0 }
//!     fn n_outputs(&self) -> usize { 1 }
//!     fn output(&mut self, t: f64, _xi: &[f64], y: &[f64], r: &Reference, u: &mut [f64])
//!         -> Result<(), ControlError> {
//!         u[0] = self.kp * (r.pos[0] - y[0]) + self.kd * (r.vel[0] - y[1]);
//!         shri_core::check_finite_output(t, u)
//!     }
//!     fn derivative(&mut self, _t: f64, _xi: &[f64], _y: &[f64], _r: &Reference, _dxi: &mut [f64]) {}
//! }
//!
//! let (mut plant, mut ctrl) = (Mass, Pd { kp: 4.0, kd: 4.0 });
//! let mut r = Reference::new(1);
//! r.pos[0] = 1.0;
//! let (mut x, mut y, mut u, mut dx) = ([0.0; 2], [0.0; 2], [0.0; 1], [0.0; 2]);
//! let dt = 1e-3;
//! for k in 0..5000 {
//!     let t = k as f64 * dt;
//!     plant.output(t, &x, &mut y);
//!     ctrl.output(t, &[], &y, &r, &mut u)?;
//!     plant.derivative(t, &x, &u, &mut dx);
//!     for i in 0..2 { x[i] += dt * dx[i]; }
//! }
//! assert!((x[0] - 1.0).abs() < 1e-3);
//! # Ok::<(), ControlError>(())
//! ```

pub mod config;
mod error;
pub mod math;
pub mod reference;
pub mod rng;
mod step;
mod system;
#[cfg(feature = "testing")]
pub mod testing;

pub use config::ConfigError;
pub use error::{ControlError, check_finite_output};
pub use reference::{Analytic, Reference, ReferenceSource, Term};
pub use step::{StepMemo, check_step_inputs};
pub use system::{Controller, Plant};

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
