//! Simulation errors.

use shri_core::ControlError;

/// Why a simulation stopped early. Every variant names the signal and the
/// time, so that a run never steps silently through a NaN.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A state (plant `x` or controller `ξ`) or its derivative became non-finite.
    #[error("non-finite {signal}[{index}] = {value} at t = {t} s")]
    NonFinite {
        /// `"x"`, `"xi"`, `"dx"`, `"dxi"`, `"y"`, `"u"`.
        signal: &'static str,
        /// Entry index.
        index: usize,
        /// The value.
        value: f64,
        /// Time (s).
        t: f64,
    },
    /// The controller refused to produce a command.
    #[error("controller error at t = {t} s: {source}")]
    Control {
        /// Time (s).
        t: f64,
        /// What the controller said.
        source: ControlError,
    },
    /// The adaptive integrator needed a step below its minimum.
    #[error(
        "step size {h:e} s below the minimum {h_min:e} s at t = {t} s (stiff or discontinuous system)"
    )]
    StepTooSmall {
        /// Time (s).
        t: f64,
        /// The step it wanted.
        h: f64,
        /// The configured minimum.
        h_min: f64,
    },
    /// An invalid configuration value.
    #[error(transparent)]
    Config(#[from] shri_core::ConfigError),
    /// The dynamics refused the state (e.g. a singular mass matrix).
    #[error("dynamics error at t = {t} s: {source}")]
    Dynamics {
        /// Time (s).
        t: f64,
        /// What shri-dynamics said.
        source: shri_dynamics::Error,
    },
}

/// `Err(NonFinite)` naming the first non-finite entry of `v`.
pub(crate) fn check_finite(signal: &'static str, t: f64, v: &[f64]) -> Result<(), SimError> {
    match shri_core::math::first_non_finite(v) {
        None => Ok(()),
        Some(index) => Err(SimError::NonFinite {
            signal,
            index,
            value: v[index],
            t,
        }),
    }
}
