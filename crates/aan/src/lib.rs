//! # shri-aan
//!
//! Chapter 6 of the thesis: **assist-as-needed** (AAN) neural adaptive
//! control for rehabilitation robots, as corrected in ERRATA ch. 6.
//!
//! The arm `M q̈ + C q̇ + G = τ + f_h` (6.1) is controlled with the nominal
//! model `M₀, C₀, G₀` (6.2) by computed torque plus an RBF network that
//! estimates every uncertainty, `f = M₀⁻¹(F − f_h)` (6.8):
//!
//! ```text
//! τ = M₀(q)(q̈_d − k_v ė − k_p e + ω̂ᵀh(Z)) + C₀(q, q̇)q̇ + G₀(q),   e = q − q_d, Z = [e; ė]   (6.9), (6.10)
//! ```
//!
//! with the weights `ω̂` (the controller state) tuned by one of two laws
//! ([`WeightLaw`]):
//!
//! * `Plain` — (6.14) `ω̂̇ = γ h EᵀPΓ` with σ-modification;
//! * `AssistAsNeeded` — (6.19) corrected: `ω̂̇ = γ h EᵀPΓ − (γ/ι)‖E‖Ωω̂`,
//!   `Ωω̂ = h(hᵀω̂)/(hᵀh)`, with σ-modification. The forgetting term decays
//!   the learned compensation where the network is active, at a rate that
//!   grows with the error: the robot gives up what the patient can do.
//!
//! ERRATA ch. 6 as implemented here, each cited where it is used:
//!
//! | where | as printed | here |
//! |---|---|---|
//! | (6.8)–(6.12) | `Γ = [0; −M₀⁻¹]` (counts `M₀⁻¹` twice) | `Γ = [0; −I]` |
//! | (6.19) | forgetting term with `+` (anti-damping) | `−(γ/ι)‖E‖Ωω̂`, `Ω` as a rank-one projection |
//! | after (6.20) | `tr(ω̂ᵀΩω̃) = tr(ω̂ᵀω̃)` (false, rank one) | σ-modification on both laws |
//! | Prop. 6.1 | `M₀ ≤ m₀I` | `M₀ ≥ m₀I` (only enters the printed bound, which `Γ = [0; −I]` removes) |
//! | (6.14) | `Q ≥ 0` | `Q` symmetric positive definite (checked by Cholesky) |
//!
//! `P` solves `PΠ + ΠᵀP = −Q` with `Π = [[0, I], [−k_p, −k_v]]` (6.12), by
//! [`shri_riccati::lyapunov()`]. A bad configuration is an [`Error`] naming the
//! field, before any run; a control step allocates nothing and returns a
//! [`shri_core::ControlError`] instead of a non-finite command.
//!
//! ```
//! use shri_aan::{AanConfig, AanController, WeightLaw};
//! use shri_nn::{CentreLayout, NetworkConfig};
//! use shri_core::{Controller, Reference};
//! use shri_dynamics::{robots, Model};
//!
//! let model = Model::from_urdf_str(robots::TWO_LINK_CH6)?;
//! // §6.6: k = 3, γ = 10, ι = 100, Q = 50 I, 30 nodes on Z = [e; ė]
//! let law = WeightLaw::AssistAsNeeded { gamma: 10.0, iota: 100.0, sigma: 1e-3 };
//! let network = NetworkConfig {
//!     n_nodes: 30,
//!     width: 1.0,
//!     layout: CentreLayout::Diagonal { lo: -1.0, hi: 1.0 },
//! };
//! let mut ctrl = AanController::new(model, AanConfig::with_scalar_gains(2, 3.0, 50.0, law, network))?;
//! let xi = ctrl.initial_state();
//! let r = Reference::new(2); // q_d = 0 at rest
//! let y = [0.2, 0.1, 0.0, 0.0];
//! let (mut tau, mut dxi) = ([0.0; 2], vec![0.0; xi.len()]);
//! ctrl.output(0.0, &xi, &y, &r, &mut tau)?;
//! ctrl.derivative(0.0, &xi, &y, &r, &mut dxi);
//! assert!(tau.iter().all(|t| t.is_finite()));
//! // a NaN measurement is refused, never turned into a command
//! assert!(ctrl.output(0.0, &xi, &[f64::NAN, 0.0, 0.0, 0.0], &r, &mut tau).is_err());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

// numerical kernels index several arrays in step; iterators would obscure them
#![allow(clippy::needless_range_loop)]

mod config;
mod controller;
mod error;

pub use config::{AanConfig, WeightLaw, scaled_identity};
pub use controller::AanController;
pub use error::Error;

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
