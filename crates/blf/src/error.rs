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
    #[error("invalid configuration '{field}': {reason}")]
    Config {
        /// The field, e.g. `"bounds[1].a_o"` or `"k1[0]"`.
        field: String,
        /// What is wrong.
        reason: String,
    },
}

/// One gain per joint, finite, and `> 0` (`strict`) or `≥ 0`: the check every
/// controller configuration runs, naming the field and entry.
pub(crate) fn check_gains(name: &str, v: &[f64], n: usize, strict: bool) -> Result<(), BlfError> {
    if v.len() != n {
        return Err(BlfError::Config {
            field: name.into(),
            reason: format!("{} entries for {n} joints", v.len()),
        });
    }
    for (i, &x) in v.iter().enumerate() {
        if !x.is_finite() || x < 0.0 || (strict && x == 0.0) {
            return Err(BlfError::Config {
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
