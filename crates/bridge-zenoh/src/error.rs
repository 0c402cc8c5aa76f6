//! The bridge's errors.

use std::time::Duration;

use crate::msg::{FaultInfo, MsgError};

/// A failure of real hardware behind [`crate::Hardware`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("hardware: {0}")]
pub struct HardwareError(pub String);

/// Why a bridge node could not start or stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A configuration field is invalid.
    #[error(transparent)]
    Config(#[from] shri_core::ConfigError),
    /// zenoh refused an operation (`what`: open, declare publisher, …).
    #[error("zenoh {what}: {reason}")]
    Zenoh {
        /// The operation.
        what: &'static str,
        /// zenoh's message.
        reason: String,
    },
    /// The peer's liveliness token did not appear: not connected, or the
    /// authentication failed (a session that fails to authenticate opens
    /// anyway and reaches nobody).
    #[error("no peer holds '{key}' after {waited:?}: not connected or not authenticated")]
    NotConnected {
        /// The token looked for.
        key: String,
        /// How long it was looked for.
        waited: Duration,
    },
    /// The controller received no state within its timeout: the plant is
    /// gone or frozen.
    #[error("plant lost: no state for {waited:?} after step {last_step:?}")]
    PlantLost {
        /// The last step received (`None`: none at all).
        last_step: Option<u64>,
        /// How long it waited.
        waited: Duration,
    },
    /// The plant reported a fault (status message or
    /// [`FLAG_FAULTED`](crate::msg::FLAG_FAULTED) on a state) and the
    /// controller stopped commanding.
    #[error("plant faulted (seen at step {step}): {}", match fault {
        Some(f) => f.to_string(),
        None => "cause unknown (the plant's status message did not arrive)".to_string(),
    })]
    PlantFaulted {
        /// The plant's period index at which the controller saw the fault
        /// (the status message's, or the first flagged state's).
        step: u64,
        /// The plant's fault, from its status message.
        fault: Option<FaultInfo>,
    },
    /// The controller's law refused at plant time `t`.
    #[error("controller refused at t = {t} s: {source}")]
    Control {
        /// Plant time (s).
        t: f64,
        /// The controller's reason.
        source: shri_core::ControlError,
    },
    /// A simulated plant's derivative or state became non-finite.
    #[error("simulated plant: {what}[{index}] is not finite at t = {t} s")]
    PlantNonFinite {
        /// `"dx"` or `"x"`.
        what: &'static str,
        /// Entry.
        index: usize,
        /// Time (s).
        t: f64,
    },
    /// A signal of the wrong size.
    #[error("{what} has {found} entries, expected {expected}")]
    Size {
        /// Which signal.
        what: &'static str,
        /// Expected.
        expected: usize,
        /// Given.
        found: usize,
    },
    /// The plant faulted and was not re-armed within its timeout.
    #[error("faulted and not re-armed: {fault}")]
    NotRearmed {
        /// The fault.
        fault: FaultInfo,
    },
    /// Hardware failure.
    #[error(transparent)]
    Hardware(#[from] HardwareError),
    /// A message could not be encoded.
    #[error(transparent)]
    Message(#[from] MsgError),
}

/// Maps a zenoh error into [`Error::Zenoh`].
pub(crate) fn zerr(what: &'static str) -> impl FnOnce(zenoh::Error) -> Error {
    move |e| Error::Zenoh {
        what,
        reason: e.to_string(),
    }
}
