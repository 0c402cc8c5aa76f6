//! # shri-impedance
//!
//! Chapter 4 of the thesis, *neural adaptive impedance control for assistive
//! human–robot interaction*, as corrected in its errata: a robot arm that
//! learns its own dynamics online while it adapts the impedance it shows the
//! human so as to minimise the human's effort.
//!
//! * **Inner loop** (§4.3.2): the control (4.10), or its barrier form (4.20)
//!   that keeps the model-following error `‖e₁(t)‖ < κ_e` (Theorem 4.2), with
//!   an RBF network learning `Mẍ_r + Cẋ_r + G` (4.11) by the σ-modification
//!   law (4.12). Model-free: no `M`, `C`, `G`, no human model.
//! * **Reference model** (4.2) `ẍ_b + B_r ẋ_b + K_r x_b = f_H` (`M_r = 1`),
//!   integrated in the controller's state: it turns the human's force into
//!   the reference trajectory `x_m = x_d + x_b`.
//! * **Outer loop** (§4.3.3), Algorithm 4.1 as one type,
//!   [`ImpedanceAdaptation`]: damping by a second RBF network (4.26),
//!   `K̂ = B̂²/4` (4.25), weights by backpropagation on
//!   `½r₁f_H² + ½r₂e₂²` (4.27)–(4.30), with the projection `B̂ ≥ B_min > 0`
//!   of ERRATA ch. 4. Or a fixed impedance ([`ImpedanceLaw::Fixed`]), the
//!   baseline the thesis lacks.
//!
//! [`ImpedanceController`] implements [`shri_core::Controller`]: measurement
//! `y = [x; ẋ; f_H]` (task space, the force sensor's reading of the human),
//! reference `x_d(t)` (the human's intended motion), command `τ` (task
//! force; the joint torque is `Jᵀτ`, (4.1) corrected). Configurations are
//! validated ([`ImpedanceConfig::validate`]), a start outside the barrier is
//! refused ([`ImpedanceController::initial_state`]), the controller never
//! emits a non-finite command, and a control step allocates nothing.
//!
//! ```
//! use shri_core::{Controller, Reference};
//! use shri_impedance::{ImpedanceConfig, ImpedanceController};
//!
//! // §4.4's gains, the barrier κ_e = 0.8 m, damping floor 0.5 N·s/m
//! let mut c = ImpedanceController::new(ImpedanceConfig::thesis_4_4(Some(0.8), 0.5))?;
//! let mut r = Reference::new(2);
//! r.pos.copy_from_slice(&[1.5, 1.0]); // x_d(0) of §4.4
//! r.vel.copy_from_slice(&[0.0, 0.5]);
//! let y0 = [1.1, 0.6, 0.0, 0.0, 0.0, 0.0]; // x(0), ẋ(0), f_H(0)
//! let xi0 = c.initial_state(&y0, &r, &[0.0, 0.0], &[0.0, 0.0])?; // x_b(0) = 0
//! let mut tau = [0.0; 2];
//! c.output(0.0, &xi0, &y0, &r, &mut tau)?;
//! // e₁(0) = x_d(0) − x(0) = [0.4, 0.4]: the command pulls towards x_m
//! assert!(tau.iter().all(|&f| f > 0.0));
//! assert!((c.signals().e1_norm - 0.32f64.sqrt()).abs() < 1e-12);
//! assert!(c.signals().b.iter().all(|&b| b >= 0.5)); // B̂ ≥ B_min
//! // a start outside the barrier is refused before the run
//! let far = [0.5, 0.2, 0.0, 0.0, 0.0, 0.0];
//! assert!(c.initial_state(&far, &r, &[0.0, 0.0], &[0.0, 0.0]).is_err());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod config;
mod controller;
mod error;
mod outer;

pub use config::{ImpedanceConfig, ImpedanceLaw, InnerLoopConfig, OuterLoopConfig, thesis_network};
pub use controller::{ImpedanceController, ImpedanceSignals};
pub use error::Error;
pub use outer::ImpedanceAdaptation;

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
