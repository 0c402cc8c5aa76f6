//! Validation of configuration values, shared by every crate: a
//! [`ConfigError`] names the field (a dotted path with indices, such as
//! `controller.k1[2]` or `motors[0].resistance`) and what is wrong with it.
//! Each crate's error type wraps it, so a refused configuration reads the
//! same wherever it was refused.
//!
//! ```
//! use shri_core::config::{ConfigError, Sign, check_gains};
//!
//! let e = check_gains("k1", &[3.0, -1.0], 2, "joints", Sign::Positive).unwrap_err();
//! assert_eq!(e, ConfigError::new("k1[1]", "-1 must be finite and > 0"));
//! assert_eq!(e.to_string(), "invalid configuration 'k1[1]': -1 must be finite and > 0");
//! // nested configurations prefix their parent's name
//! assert_eq!(e.within("controller").field, "controller.k1[1]");
//! ```

/// A configuration value refused before any run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid configuration '{field}': {reason}")]
pub struct ConfigError {
    /// The field, e.g. `"k1[0]"`, `"inner.network"`, `"motors[1].resistance"`.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

impl ConfigError {
    /// The error for `field`.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// The same error with `parent.` before the field (for a configuration
    /// nested in another).
    #[must_use]
    pub fn within(mut self, parent: &str) -> Self {
        self.field = format!("{parent}.{}", self.field);
        self
    }
}

/// What sign a checked value must have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sign {
    /// Any finite value.
    Any,
    /// `≥ 0`.
    NonNegative,
    /// `> 0`.
    Positive,
}

impl Sign {
    fn admits(self, x: f64) -> bool {
        x.is_finite()
            && match self {
                Sign::Any => true,
                Sign::NonNegative => x >= 0.0,
                Sign::Positive => x > 0.0,
            }
    }

    fn requirement(self) -> &'static str {
        match self {
            Sign::Any => "must be finite",
            Sign::NonNegative => "must be finite and ≥ 0",
            Sign::Positive => "must be finite and > 0",
        }
    }
}

/// `v` has `n` entries, one per `per` (`"joints"`, `"task coordinates"`).
///
/// # Errors
/// [`ConfigError`] on `field` with both counts.
pub fn check_len(field: &str, v: &[f64], n: usize, per: &str) -> Result<(), ConfigError> {
    if v.len() == n {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("{} entries for {n} {per}", v.len()),
        ))
    }
}

/// A scalar of the given sign.
///
/// # Errors
/// [`ConfigError`] on `field`.
pub fn check_scalar(field: &str, x: f64, sign: Sign) -> Result<(), ConfigError> {
    if sign.admits(x) {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("{x} {}", sign.requirement()),
        ))
    }
}

/// Every entry of `v` of the given sign.
///
/// # Errors
/// [`ConfigError`] on `field[i]`, the first entry refused.
pub fn check_entries(field: &str, v: &[f64], sign: Sign) -> Result<(), ConfigError> {
    match v.iter().position(|x| !sign.admits(*x)) {
        None => Ok(()),
        Some(i) => Err(ConfigError::new(
            format!("{field}[{i}]"),
            format!("{} {}", v[i], sign.requirement()),
        )),
    }
}

/// One gain per `per` (length `n`), each of the given sign: the check
/// every controller configuration runs on its gain vectors.
///
/// # Errors
/// [`ConfigError`] on `field` (its length) or `field[i]` (an entry).
pub fn check_gains(
    field: &str,
    v: &[f64],
    n: usize,
    per: &str,
    sign: Sign,
) -> Result<(), ConfigError> {
    check_len(field, v, n, per)?;
    check_entries(field, v, sign)
}

/// A size read from a file, at most `max`: a scenario asking for 10⁸
/// network nodes is refused here, naming the field, before anything is
/// allocated.
///
/// # Errors
/// [`ConfigError`] on `field` when `n` is 0 (unless `min` is 0) or above
/// `max`.
pub fn check_size(field: &str, n: usize, min: usize, max: usize) -> Result<(), ConfigError> {
    if (min..=max).contains(&n) {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("{n} is outside the accepted range {min}..={max}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_check_names_the_field_and_entry() {
        assert!(check_gains("k", &[1.0, 0.0], 2, "joints", Sign::NonNegative).is_ok());
        assert_eq!(
            check_gains("k", &[1.0], 2, "joints", Sign::Positive).unwrap_err(),
            ConfigError::new("k", "1 entries for 2 joints")
        );
        assert_eq!(
            check_gains("k", &[1.0, 0.0], 2, "joints", Sign::Positive)
                .unwrap_err()
                .field,
            "k[1]"
        );
        assert_eq!(
            check_entries("x", &[1.0, f64::NAN], Sign::Any)
                .unwrap_err()
                .reason,
            "NaN must be finite"
        );
        assert_eq!(
            check_scalar("tf", -1.0, Sign::Positive).unwrap_err(),
            ConfigError::new("tf", "-1 must be finite and > 0")
        );
        assert!(check_scalar("x", f64::INFINITY, Sign::Any).is_err());
        assert!(check_size("n_nodes", 100_000_000, 1, 100_000).is_err());
        assert!(check_size("n_nodes", 0, 1, 10).is_err());
        assert!(check_size("n_nodes", 10, 1, 10).is_ok());
        assert_eq!(
            ConfigError::new("a", "b").within("p").to_string(),
            "invalid configuration 'p.a': b"
        );
    }
}
