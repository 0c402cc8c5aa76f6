//! Errors of shri-blf.

/// What went wrong, naming the barrier, field or signal.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BlfError {
    /// `|χ| ≥ k`: the constrained variable is at or beyond its barrier.
    #[error("{barrier} barrier: |χ| = {} is not below its bound k = {k}", chi.abs())]
    OutsideBarrier {
        /// Which barrier.
        barrier: &'static str,
        /// The constrained variable.
        chi: f64,
        /// The bound.
        k: f64,
    },
    /// A bound that is not positive and finite, or a non-finite `χ`.
    #[error(
        "{barrier} barrier: invalid arguments χ = {chi}, k = {k} (k must be positive and finite, χ finite)"
    )]
    InvalidBound {
        /// Which barrier.
        barrier: &'static str,
        /// The constrained variable.
        chi: f64,
        /// The bound.
        k: f64,
    },
    /// An invalid configuration value.
    #[error(transparent)]
    Config(#[from] shri_core::ConfigError),
    /// A run-time input of the safety filter ([`crate::sampled`]) that is
    /// non-finite, of the wrong length, or beyond what the filter was
    /// configured for.
    #[error("safety filter: {what} (joint {joint})")]
    FilterInput {
        /// What is wrong.
        what: &'static str,
        /// The joint (or, for a length, the expected length).
        joint: usize,
    },
}

/// One gain per joint, finite, and `> 0` (`strict`) or `≥ 0`: the check of
/// every controller configuration of the crate ([`shri_core::config`]).
pub(crate) fn joint_gains(
    name: &str,
    v: &[f64],
    n: usize,
    strict: bool,
) -> Result<(), shri_core::ConfigError> {
    use shri_core::config::{Sign, check_gains};
    let sign = if strict {
        Sign::Positive
    } else {
        Sign::NonNegative
    };
    check_gains(name, v, n, "joints", sign)
}
