//! # shri-riccati
//!
//! Linear-quadratic optimal control for the thesis's chapter 5 and the
//! classical tools around it:
//!
//! * [`fixed_endpoint`]: the **fixed end-point** finite-horizon LQ problem
//!   (5.5)–(5.7) for linear time-varying systems by the inverse differential
//!   Riccati equation (5.17)–(5.18), integrated backward from
//!   `Ξ(t_f) = 0, Ψ(t_f) = X_f` (ERRATA (5.20)), `λ(t₀) = Ξ(t₀)⁻¹(X₀ − Ψ(t₀))`,
//!   then the optimal state, co-state and control (5.10) forward, without
//!   ever inverting `Ξ` (singular at t_f): [`solve_fixed_endpoint`];
//! * [`dre`]: the free end-point differential Riccati equation with terminal
//!   cost, backward: [`solve_dre`];
//! * [`care()`]: the algebraic Riccati equation by the ordered real Schur
//!   form of the Hamiltonian ([`RealSchur`]) with Newton–Kleinman
//!   refinement;
//! * [`lyapunov()`]: `AᵀP + PA = −Q` by Bartels–Stewart;
//! * [`expm()`]: the matrix exponential (scaling and squaring, Padé 13);
//! * [`transition`]: state-transition matrices `Φ(t, t₀)` of LTV systems and
//!   reachability Gramians (RK4, or Van Loan's exponential for LTI);
//! * [`json`] (feature `json`): the problem/solution files of
//!   `shri riccati solve`, [`solve_json`];
//! * [`tracking`] (feature `tracking`): the position controller (5.28) that
//!   tracks a plan's joint trajectory with the planned force fed forward,
//!   [`tracking::PositionController`].
//!
//! Systems implement [`LtvSystem`] (fill row-major `A(t)`, `B(t)` buffers);
//! [`Lti`] and [`FnSystem`] (a closure) cover the usual cases. Matrices in
//! the API are nalgebra `DMatrix<f64>` (re-exported as [`nalgebra`]). Every
//! solver validates its input and returns an [`Error`] naming the field.
//!
//! ```
//! use shri_riccati::{FixedEndpointProblem, Lti, Weights, nalgebra::DMatrix};
//!
//! // double integrator from rest at 1 to rest at 0 in 2 s, Q = 0, R = 1
//! let sys = Lti::new(
//!     DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]),
//!     DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
//! )?;
//! let weights = Weights::new(DMatrix::zeros(2, 2), DMatrix::identity(1, 1), None)?;
//! let problem = FixedEndpointProblem {
//!     t0: 0.0, tf: 2.0, n_steps: 200,
//!     x0: vec![1.0, 0.0], xf: vec![0.0, 0.0], weights,
//! };
//! let sol = problem.solve(&sys)?;
//! // the minimum-energy control is linear: u(t) = (6d/T²)(1 − 2t/T), d = −1,
//! // so u(0) = −1.5, u(T) = +1.5 and the cost ½∫u² dt = 6d²/T³ = 0.75
//! assert!((sol.u(0)[0] + 1.5).abs() < 1e-10 && (sol.u(200)[0] - 1.5).abs() < 1e-10);
//! assert!((sol.cost - 0.75).abs() < 1e-10 && sol.endpoint_error < 1e-10);
//! # Ok::<(), shri_riccati::Error>(())
//! ```

// numerical kernels index several arrays in step; iterators would obscure them
#![allow(clippy::needless_range_loop)]

pub mod care;
mod coeffs;
mod dense;
pub mod dre;
mod error;
pub mod expm;
pub mod fixed_endpoint;
#[cfg(feature = "json")]
pub mod json;
pub mod lyapunov;
pub mod schur;
pub mod system;
#[cfg(feature = "tracking")]
pub mod tracking;
pub mod transition;
pub mod weights;

/// The nalgebra version of this crate's API (re-exported so that callers use the same one).
pub use nalgebra;

pub use care::{CareSolution, care};
pub use dre::{DreProblem, DreSolution, solve_dre};
pub use error::Error;
pub use expm::expm;
pub use fixed_endpoint::{
    FixedEndpointProblem, FixedEndpointSolution, MAX_STEPS, MAX_STORED, RCOND_MIN,
    RichardsonEstimate, SolveOptions, solve_fixed_endpoint,
};
#[cfg(feature = "json")]
pub use json::solve_json;
pub use lyapunov::lyapunov;
pub use schur::RealSchur;
pub use system::{FnSystem, Lti, LtvSystem};
pub use transition::{reachability_gramian, reachability_gramian_lti, transition_matrix};
pub use weights::Weights;

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
