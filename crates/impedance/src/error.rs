//! Errors of shri-impedance.

/// Why a configuration or an initial condition was refused, naming the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An invalid configuration value.
    #[error("invalid configuration '{field}': {reason}")]
    Config {
        /// The field, e.g. `"inner.k1[0]"` or `"outer.b_min"`.
        field: String,
        /// What is wrong.
        reason: String,
    },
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

/// One value per task coordinate, finite, and `> 0` (`strict`) or `≥ 0`.
pub(crate) fn check_gains(name: &str, v: &[f64], n: usize, strict: bool) -> Result<(), Error> {
    if v.len() != n {
        return Err(Error::Config {
            field: name.into(),
            reason: format!("{} entries for {n} task coordinates", v.len()),
        });
    }
    for (i, &x) in v.iter().enumerate() {
        if !x.is_finite() || x < 0.0 || (strict && x == 0.0) {
            return Err(Error::Config {
                field: format!("{name}[{i}]"),
                reason: format!(
                    "{x} must be finite and {}",
                    if strict { "> 0" } else { "≥ 0" }
                ),
            });
        }
    }
    Ok(())
}

/// A finite (and, if `positive`, `> 0`) scalar.
pub(crate) fn check_scalar(name: &str, x: f64, positive: bool) -> Result<(), Error> {
    if !x.is_finite() || (positive && x <= 0.0) {
        return Err(Error::Config {
            field: name.into(),
            reason: format!(
                "{x} must be finite{}",
                if positive { " and > 0" } else { "" }
            ),
        });
    }
    Ok(())
}
