//! The adaptive laws of the thesis as pure functions.
//!
//! Each law computes a rate — `Ŵ̇`, `D̂̇`, `B̂`-weight rates — from the current
//! estimate and the signals, and writes it into the caller's buffer. The
//! estimates themselves are states of the controller (its `ξ`), integrated by
//! the simulator or the sampled runtime like any other state. None of these
//! functions allocates; a buffer of the wrong length is a caller bug and
//! panics with a message naming it. Gains are not re-validated on every call:
//! the `*Gains` types check theirs once, the slice-gain laws document theirs.
//!
//! | law | equation | module, functions |
//! |---|---|---|
//! | σ-modification gradient | (2.24) lines 1–2, (3.21), (4.12) | [`sigma`]: [`sigma_modification`], [`sigma_modification_matrix_gain`] |
//! | bound estimator | (2.24) lines 3–4, (3.22) | [`estimator`]: [`bound_estimator`] |
//! | assist-as-needed forgetting | (6.19) as corrected | [`aan`]: [`assist_as_needed`], [`aan_learning_signal`], [`basis_projection`] |
//! | impedance backpropagation | (4.26)–(4.30), Alg. 4.1 | [`impedance`]: [`impedance_backprop`], [`impedance_estimate`] |
//!
//! Each module's documentation derives its law from the thesis's proof and
//! states the errata correction it implements.
//!
//! Weights are row-major `l × n` everywhere (`l` nodes, `n` outputs), as in
//! [`RbfNetwork::output`](crate::RbfNetwork::output): column `k` is the weight
//! vector of output `k`.

pub mod aan;
pub mod estimator;
pub mod impedance;
pub mod sigma;

pub use aan::{AanGains, aan_learning_signal, assist_as_needed, basis_projection};
pub use estimator::{bound_estimator, bound_estimator_given_tanh};
pub use impedance::{ImpedanceGains, impedance_backprop, impedance_estimate};
pub use sigma::{sigma_modification, sigma_modification_matrix_gain};
