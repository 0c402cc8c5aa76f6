//! # shri-nn
//!
//! Gaussian radial-basis-function networks and the adaptive laws that tune
//! them, as the thesis uses them in every chapter:
//!
//! * [`RbfNetwork`]: `l` Gaussian nodes on an `m`-dimensional input, the
//!   basis (1.2) `h_j(Z) = exp(−|Z − ϑ_j|²/ψ_j²)` and the output (1.3)
//!   `Ŵᵀh`, with centres from a [`Layout`] (the diagonal one of ERRATA ch. 2,
//!   a full lattice, seeded random, or explicit). The network holds no
//!   weights: a controller keeps `Ŵ` in its integrated state `ξ` and passes
//!   it in.
//! * [`RbfNetwork::sigma_rbf`]: the bound `‖h(Z)‖ ≤ σ_rbf` of Lemma 3.5
//!   ([`kurdila_bound`]).
//! * [`laws`]: the adaptive laws as pure functions writing a rate into a
//!   caller's buffer — the σ-modification gradient ((2.24), (3.21), (4.12)),
//!   the bound estimators ((2.24), (3.22)), the assist-as-needed forgetting
//!   law ((6.19) as corrected) and the impedance backpropagation
//!   ((4.26)–(4.30)) with its projection `B̂ ≥ B_min > 0`.
//!
//! Nothing on the control path allocates: [`RbfNetwork::basis`],
//! [`RbfNetwork::output`] and every law take preallocated slices, and a slice
//! of the wrong length is a caller bug that panics with a message naming it.
//! Building a network or a gain set validates its input and returns an
//! [`Error`] naming the field.
//!
//! ```
//! use shri_nn::{Layout, RbfNetwork, sigma_modification};
//!
//! // §2.4: 10 nodes, centres "uniformly distributed in [−3, 3]", ψ = 10
//! let net = RbfNetwork::new(9, 10, &Layout::Diagonal { lo: -3.0, hi: 3.0 }, 10.0)?;
//! let n_out = 3;
//! let w = vec![0.1; net.n_nodes() * n_out]; // Ŵ(0) = 0.1, kept by the controller
//! let (mut h, mut y) = (vec![0.0; net.n_nodes()], vec![0.0; n_out]);
//! let z = [0.1, -0.2, 0.3, 0.0, 0.1, 0.2, 0.1, -0.2, 0.3];
//! net.basis(&z, &mut h);
//! net.output(&w, &h, &mut y);
//! assert!(h.iter().all(|&v| v > 0.0 && v <= 1.0));
//! assert!(h.iter().map(|v| v * v).sum::<f64>().sqrt() <= net.sigma_rbf());
//!
//! // (2.24): Ŵ̇_i = −Γ_i (e_{2i} h + σ_i Ŵ_i), Γ = 100, σ = 0.05
//! let e2 = [0.01, -0.02, 0.0];
//! let mut dw = vec![0.0; w.len()];
//! sigma_modification(&[100.0; 3], &[0.05; 3], &e2, &h, &w, &mut dw);
//! assert!(dw[2] < 0.0); // output 2 has no error: its weights only leak
//! # Ok::<(), shri_nn::Error>(())
//! ```

// numerical kernels index several arrays in step; iterators would obscure them
#![allow(clippy::needless_range_loop)]

pub mod config;
mod error;
pub mod laws;
mod layout;
mod network;
mod norm_bound;

pub use config::{Bound, CentreLayout, MAX_NODES, NetworkConfig};
pub use error::Error;
pub use laws::{
    AanGains, ImpedanceGains, aan_learning_signal, assist_as_needed, basis_projection,
    bound_estimator, impedance_backprop, impedance_estimate, sigma_modification,
    sigma_modification_matrix_gain,
};
pub use layout::Layout;
pub use network::{MAX_CENTRE_ENTRIES, RbfNetwork};
pub use norm_bound::kurdila_bound;

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
