//! Controller errors.

/// Why a controller produced no command.
///
/// A controller never emits a non-finite command: it returns one of these and
/// the runtime applies its configured safe action.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// The command on `channel` would have been non-finite at time `t`.
    #[error("non-finite command u[{channel}] = {value} at t = {t} s")]
    NonFiniteOutput {
        /// Command index.
        channel: usize,
        /// The offending value.
        value: f64,
        /// Time (s).
        t: f64,
    },
    /// An input signal (`y`, `ξ` or `r`) had a non-finite entry.
    #[error("non-finite input {signal}[{index}] = {value} at t = {t} s")]
    NonFiniteInput {
        /// Which signal: `"y"`, `"xi"`, `"r.pos"`, …
        signal: &'static str,
        /// Entry index.
        index: usize,
        /// The offending value.
        value: f64,
        /// Time (s).
        t: f64,
    },
    /// The state is outside the set where the control law is defined, for
    /// instance an error at or beyond its barrier.
    #[error("infeasible at t = {t} s: {what} = {value} is outside its bound {bound}")]
    Infeasible {
        /// What left its set, e.g. `"e1[2]"`.
        what: String,
        /// Its value.
        value: f64,
        /// The bound it crossed.
        bound: f64,
        /// Time (s).
        t: f64,
    },
    /// A slice had the wrong length.
    #[error("{signal} has length {actual}, expected {expected}")]
    Size {
        /// Which signal.
        signal: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        actual: usize,
    },
}

/// Returns `Err(ControlError::NonFiniteOutput)` for the first non-finite
/// entry of `u`, `Ok(())` otherwise. Controllers call it as their last step.
///
/// # Errors
/// When some `u[i]` is NaN or infinite.
pub fn check_finite_output(t: f64, u: &[f64]) -> Result<(), ControlError> {
    match u.iter().position(|v| !v.is_finite()) {
        Some(channel) => Err(ControlError::NonFiniteOutput {
            channel,
            value: u[channel],
            t,
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finite_output_passes_and_nan_is_named() {
        assert_eq!(check_finite_output(0.0, &[1.0, -2.0]), Ok(()));
        let err = check_finite_output(1.5, &[1.0, f64::NAN, f64::INFINITY]).unwrap_err();
        match err {
            ControlError::NonFiniteOutput { channel, t, .. } => {
                assert_eq!(channel, 1);
                assert_eq!(t, 1.5);
            }
            other => panic!("wrong error {other:?}"),
        }
    }
}
