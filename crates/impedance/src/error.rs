//! Errors of shri-impedance.

/// Why a configuration or an initial condition was refused, naming the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An invalid configuration value.
    #[error(transparent)]
    Config(#[from] shri_core::ConfigError),
    /// The initial model-following error is not inside the barrier of
    /// (4.20): Theorem 4.2 needs `‖e₁(0)‖ < κ_e`.
    #[error(
        "infeasible start: ‖e1(0)‖ = ‖x_m(0) − x(0)‖ = {e1_norm} is not below kappa_e = {kappa_e} (Theorem 4.2 needs ‖e1(0)‖ < kappa_e)"
    )]
    Infeasible {
        /// `‖e₁(0)‖` (m).
        e1_norm: f64,
        /// `κ_e` (m).
        kappa_e: f64,
    },
    /// A network could not be built.
    #[error("network '{which}': {source}")]
    Network {
        /// `"inner.network"` or `"outer.network"`.
        which: &'static str,
        /// Why.
        source: shri_nn::Error,
    },
    /// A slice of the wrong length or a non-finite entry in an initial
    /// condition.
    #[error("'{what}': {reason}")]
    Input {
        /// `"y0"`, `"x_b0"`, …
        what: &'static str,
        /// What is wrong.
        reason: String,
    },
}
