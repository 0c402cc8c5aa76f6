//! What a controller node's run is wired to ([`Wire`]): the key its
//! states come on, their translation from another wire ([`StateIn`], e.g.
//! ROS 2's `JointState`), and where its commands go ([`CommandSink`]).

use zenoh::Wait;
use zenoh::qos::{CongestionControl, Priority};

use crate::error::{Error, zerr};

/// Where the answering callback puts its commands (zenoh's publisher; a
/// translating publisher for another wire, e.g. ROS 2; a buffer in the
/// tests): `bytes` is the encoded command.
pub(crate) trait CommandSink: Send {
    fn put(&mut self, bytes: &[u8]) -> Result<(), Error>;
}

/// What a sample of another wire is to the controller.
#[cfg_attr(not(feature = "ros2"), allow(dead_code))]
pub(crate) enum Translated<'a> {
    /// The state message the core reads.
    State(&'a [u8]),
    /// A valid sample of a live plant that is not a new step (e.g. a robot
    /// publishing faster than the controller's rate): skipped, counted.
    Skip,
    /// Not for this run (another type's hash): ignored.
    Ignore,
    /// Not a usable state: rejected, counted; it does not show the plant
    /// alive (a plant whose every state is rejected is lost).
    Reject,
}

/// A wire whose states are not shri's messages (ROS 2): turns a sample
/// into the state message the core reads.
pub(crate) trait StateIn: Send {
    fn translate(&mut self, sample: &zenoh::sample::Sample) -> Translated<'_>;
}

/// Where states come from and commands go.
pub(crate) struct Wire<S> {
    /// The key of the states.
    pub state_key: String,
    /// The commands' sink.
    pub sink: S,
    /// The states' translation (`None`: shri's own messages).
    pub state_in: Option<Box<dyn StateIn>>,
}

impl CommandSink for zenoh::pubsub::Publisher<'static> {
    fn put(&mut self, bytes: &[u8]) -> Result<(), Error> {
        zenoh::pubsub::Publisher::put(self, bytes)
            .wait()
            .map_err(zerr("put command"))
    }
}

/// The command publisher of a controller node on `key`.
pub(crate) fn command_publisher(
    session: &zenoh::Session,
    key: String,
    lockstep: bool,
) -> Result<zenoh::pubsub::Publisher<'static>, Error> {
    session
        .declare_publisher(key)
        .congestion_control(if lockstep {
            CongestionControl::Block
        } else {
            CongestionControl::Drop
        })
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .map_err(zerr("declare command publisher"))
}
