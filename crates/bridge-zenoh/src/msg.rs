//! The wire format: a versioned [`Header`], a postcard payload and a CRC-32
//! trailer, with bounded sizes.
//!
//! ```text
//! postcard(Header) ‖ postcard(payload) ‖ CRC-32 (IEEE, little endian) of everything before
//! ```
//!
//! * state: `Header ‖ y: [f64] ‖ telemetry: [f64]` (telemetry is a
//!   simulated plant's full state `x`, empty for hardware);
//! * command: `Header ‖ u: [f64]`;
//! * arm: `Header` alone; status: `Header ‖ Status`.
//!
//! Decoding checks, in this order: total size (≤ [`MAX_MESSAGE`]), the
//! CRC, the schema version, the kind, postcard's structure, the vector
//! lengths against what the receiver expects (≤ [`MAX_SIGNALS`]), no
//! trailing bytes, and every value finite. Each failure is a [`MsgError`]
//! naming what was wrong; nothing panics on any input (fuzzed in
//! `tests/it/messages.rs`). Ordering and staleness depend on the receiver's
//! state and are checked by the nodes.
//!
//! Encoding into and decoding from caller buffers allocates nothing: the
//! vectors are written by postcard from slices and read by a
//! [`serde::de::DeserializeSeed`] straight into preallocated `&mut [f64]`.

use serde::de::{DeserializeSeed, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};

/// The schema version this crate writes and accepts.
pub const SCHEMA_VERSION: u16 = 1;
/// Largest number of entries of one vector (`y`, telemetry or `u`).
pub const MAX_SIGNALS: usize = 256;
/// Largest encoded message (bytes): a header, two full vectors of
/// [`MAX_SIGNALS`] `f64` and the trailer fit.
pub const MAX_MESSAGE: usize = 64 + 2 * (3 + 8 * MAX_SIGNALS) + 4;

/// What a message is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u8)]
pub enum Kind {
    /// Plant → controller: a measurement.
    State = 1,
    /// Controller → plant: a command.
    Command = 2,
    /// Plant → anyone: the plant node's status and counters.
    Status = 3,
    /// Controller → plant: re-arm after a fault.
    Arm = 4,
}

/// State flag: the last sample of a run of set length, lockstep or real
/// time (the plant advances no further; a controller that misses it stops
/// on its plant timeout instead).
pub const FLAG_FINAL: u8 = 1;
/// Command flag: the controller refuses to command (its law returned an
/// error); the plant applies its safe action at once.
pub const FLAG_REFUSE: u8 = 2;
/// State flag: the plant node is faulted — it applies its safe action and
/// ignores commands until re-armed. Every state published while faulted
/// carries it, so in real time a controller learns of a fault from the
/// next state (within one period) even if the status message is late or
/// lost (a lockstep plant publishes no states while faulted: there the
/// status tells); the status message says why ([`FaultInfo`]).
pub const FLAG_FAULTED: u8 = 4;
/// State flag, with [`FLAG_FAULTED`]: the plant re-arms itself after a
/// number of consecutive periods answered in time
/// ([`PlantConfig::auto_rearm`](crate::PlantConfig::auto_rearm)); a
/// controller waiting for the re-arm keeps answering, its state frozen.
pub const FLAG_REARMING: u8 = 8;

/// The header every message starts with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Schema version ([`SCHEMA_VERSION`]).
    pub version: u16,
    /// What follows.
    pub kind: Kind,
    /// The sender's message counter, strictly increasing per sender and kind.
    pub seq: u64,
    /// The plant's period index `k` the message belongs to.
    pub step: u64,
    /// Commands: the `seq` of the state they answer; otherwise 0.
    pub answers: u64,
    /// Plant time `t_k` of the sample (s).
    pub t: f64,
    /// The sender's wall clock at sending (ns since the UNIX epoch).
    pub stamp_ns: u64,
    /// [`FLAG_FINAL`], [`FLAG_REFUSE`], [`FLAG_FAULTED`], [`FLAG_REARMING`].
    pub flags: u8,
}

impl Header {
    /// A header of `kind` with the current wall-clock stamp.
    pub fn new(kind: Kind, seq: u64, step: u64, answers: u64, t: f64, flags: u8) -> Self {
        Self {
            version: SCHEMA_VERSION,
            kind,
            seq,
            step,
            answers,
            t,
            stamp_ns: wall_ns(),
            flags,
        }
    }
}

/// Nanoseconds since the UNIX epoch (0 if the clock is before it).
pub fn wall_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// Why a message was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MsgError {
    /// Longer than [`MAX_MESSAGE`] (or than the encoder's buffer).
    #[error("message of {len} bytes exceeds the limit of {max}")]
    Oversized {
        /// Its length.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// Too short to hold a header and the trailer.
    #[error("message of {len} bytes is truncated")]
    Truncated {
        /// Its length.
        len: usize,
    },
    /// The CRC does not match: corrupted in transit or not ours.
    #[error("checksum mismatch: computed {computed:#010x}, carried {carried:#010x}")]
    Checksum {
        /// CRC of the received bytes.
        computed: u32,
        /// CRC in the trailer.
        carried: u32,
    },
    /// Another schema version.
    #[error("schema version {found}, this node speaks {expected}")]
    Version {
        /// Version in the header.
        found: u16,
        /// [`SCHEMA_VERSION`].
        expected: u16,
    },
    /// A message of another kind where `expected` was due.
    #[error("a {found:?} message where a {expected:?} was expected")]
    WrongKind {
        /// Kind in the header.
        found: Kind,
        /// The kind the receiver takes.
        expected: Kind,
    },
    /// postcard could not read the structure (`what`: header, a vector, status).
    #[error("malformed {what}: {reason}")]
    Malformed {
        /// The part that failed.
        what: &'static str,
        /// postcard's reason.
        reason: String,
    },
    /// A vector of another length than the receiver's.
    #[error("{field} has {found} entries, expected {expected}")]
    Size {
        /// `"y"`, `"telemetry"` or `"u"`.
        field: &'static str,
        /// Entries carried.
        found: usize,
        /// Entries expected.
        expected: usize,
    },
    /// Bytes after the payload.
    #[error("{extra} trailing bytes after the payload")]
    Trailing {
        /// How many.
        extra: usize,
    },
    /// A NaN or infinite value.
    #[error("{field}[{index}] = {value} is not finite")]
    NonFinite {
        /// `"t"`, `"y"`, `"telemetry"` or `"u"`.
        field: &'static str,
        /// Entry (0 for `t`).
        index: usize,
        /// The value.
        value: f64,
    },
}

/// CRC-32 (IEEE 802.3, reflected, as zlib's `crc32`), by `crc32fast`.
fn crc32(bytes: &[u8]) -> u32 {
    crc32fast::hash(bytes)
}

fn malformed(what: &'static str, e: postcard::Error) -> MsgError {
    MsgError::Malformed {
        what,
        reason: e.to_string(),
    }
}

/// Encodes `value` then appends the CRC; returns the length written.
fn finish<T: Serialize>(value: &T, buf: &mut [u8]) -> Result<usize, MsgError> {
    let cap = buf.len().min(MAX_MESSAGE);
    if cap < 4 {
        return Err(MsgError::Oversized { len: 4, max: cap });
    }
    let n = postcard::to_slice(value, &mut buf[..cap - 4])
        .map_err(|_| MsgError::Oversized {
            len: cap + 1,
            max: cap,
        })?
        .len();
    let crc = crc32(&buf[..n]);
    buf[n..n + 4].copy_from_slice(&crc.to_le_bytes());
    Ok(n + 4)
}

/// Checks size and CRC; returns the body without the trailer.
fn body(bytes: &[u8]) -> Result<&[u8], MsgError> {
    if bytes.len() > MAX_MESSAGE {
        return Err(MsgError::Oversized {
            len: bytes.len(),
            max: MAX_MESSAGE,
        });
    }
    // smallest header: 2 + 1 + 5 × 1-byte varints + 8-byte t + 1 flag = 17
    if bytes.len() < 17 + 4 {
        return Err(MsgError::Truncated { len: bytes.len() });
    }
    let (body, trailer) = bytes.split_at(bytes.len() - 4);
    let carried = u32::from_le_bytes([trailer[0], trailer[1], trailer[2], trailer[3]]);
    let computed = crc32(body);
    if computed != carried {
        return Err(MsgError::Checksum { computed, carried });
    }
    Ok(body)
}

fn check_header(h: &Header, expected: Kind) -> Result<(), MsgError> {
    if h.version != SCHEMA_VERSION {
        return Err(MsgError::Version {
            found: h.version,
            expected: SCHEMA_VERSION,
        });
    }
    if h.kind != expected {
        return Err(MsgError::WrongKind {
            found: h.kind,
            expected,
        });
    }
    if !h.t.is_finite() {
        return Err(MsgError::NonFinite {
            field: "t",
            index: 0,
            value: h.t,
        });
    }
    Ok(())
}

/// Reads the header of any message after checking size and CRC (e.g. to
/// dispatch on [`Header::kind`]).
///
/// # Errors
/// Size, CRC, version or structure errors.
pub fn peek_header(bytes: &[u8]) -> Result<Header, MsgError> {
    let body = body(bytes)?;
    let h: Header = postcard::from_bytes(body).map_err(|e| malformed("header", e))?;
    if h.version != SCHEMA_VERSION {
        return Err(MsgError::Version {
            found: h.version,
            expected: SCHEMA_VERSION,
        });
    }
    Ok(h)
}

/// Reads a sequence of exactly `out.len()` values into `out`.
struct SliceInto<'a> {
    out: &'a mut [f64],
    field: &'static str,
}

impl<'de> DeserializeSeed<'de> for SliceInto<'_> {
    type Value = Result<(), MsgError>;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for SliceInto<'_> {
    type Value = Result<(), MsgError>;
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "a sequence of {} f64", self.out.len())
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let found = seq.size_hint().unwrap_or(usize::MAX);
        if found != self.out.len() {
            return Ok(Err(MsgError::Size {
                field: self.field,
                found,
                expected: self.out.len(),
            }));
        }
        for (index, slot) in self.out.iter_mut().enumerate() {
            match seq.next_element::<f64>()? {
                Some(v) if v.is_finite() => *slot = v,
                Some(value) => {
                    return Ok(Err(MsgError::NonFinite {
                        field: self.field,
                        index,
                        value,
                    }));
                }
                None => {
                    return Ok(Err(MsgError::Size {
                        field: self.field,
                        found: index,
                        expected: self.out.len(),
                    }));
                }
            }
        }
        Ok(Ok(()))
    }
}

fn read_vec<'de>(
    de: &mut postcard::Deserializer<'de, postcard::de_flavors::Slice<'de>>,
    out: &mut [f64],
    field: &'static str,
) -> Result<(), MsgError> {
    SliceInto { out, field }
        .deserialize(de)
        .map_err(|e| malformed(field, e))?
}

fn decode_with(
    bytes: &[u8],
    kind: Kind,
    vectors: &mut [(&mut [f64], &'static str)],
) -> Result<Header, MsgError> {
    let body = body(bytes)?;
    let mut de = postcard::Deserializer::from_bytes(body);
    let h = Header::deserialize(&mut de).map_err(|e| malformed("header", e))?;
    check_header(&h, kind)?;
    for (out, field) in vectors.iter_mut() {
        read_vec(&mut de, out, field)?;
    }
    let rest = de.finalize().map_err(|e| malformed("payload", e))?;
    if !rest.is_empty() {
        return Err(MsgError::Trailing { extra: rest.len() });
    }
    Ok(h)
}

/// Encodes a state message into `buf`; returns its length.
///
/// # Errors
/// [`MsgError::Size`] for a vector longer than [`MAX_SIGNALS`],
/// [`MsgError::Oversized`] if `buf` is too small.
pub fn encode_state(
    h: &Header,
    y: &[f64],
    telemetry: &[f64],
    buf: &mut [u8],
) -> Result<usize, MsgError> {
    bounded("y", y)?;
    bounded("telemetry", telemetry)?;
    finish(&(h, y, telemetry), buf)
}

/// Decodes a state message into `y` and `telemetry` (their lengths are
/// the ones expected).
///
/// # Errors
/// See the module docs.
pub fn decode_state(
    bytes: &[u8],
    y: &mut [f64],
    telemetry: &mut [f64],
) -> Result<Header, MsgError> {
    decode_with(
        bytes,
        Kind::State,
        &mut [(y, "y"), (telemetry, "telemetry")],
    )
}

/// Encodes a command message into `buf`; returns its length.
///
/// # Errors
/// As [`encode_state`].
pub fn encode_command(h: &Header, u: &[f64], buf: &mut [u8]) -> Result<usize, MsgError> {
    bounded("u", u)?;
    finish(&(h, u), buf)
}

/// Decodes a command message into `u` (its length is the one expected).
///
/// # Errors
/// See the module docs.
pub fn decode_command(bytes: &[u8], u: &mut [f64]) -> Result<Header, MsgError> {
    decode_with(bytes, Kind::Command, &mut [(u, "u")])
}

/// Encodes an arm request.
///
/// # Errors
/// [`MsgError::Oversized`] if `buf` is too small.
pub fn encode_arm(h: &Header, buf: &mut [u8]) -> Result<usize, MsgError> {
    finish(h, buf)
}

/// Decodes an arm request.
///
/// # Errors
/// See the module docs.
pub fn decode_arm(bytes: &[u8]) -> Result<Header, MsgError> {
    decode_with(bytes, Kind::Arm, &mut [])
}

fn bounded(field: &'static str, v: &[f64]) -> Result<(), MsgError> {
    if v.len() > MAX_SIGNALS {
        return Err(MsgError::Size {
            field,
            found: v.len(),
            expected: MAX_SIGNALS,
        });
    }
    Ok(())
}

/// Where the plant node's loop is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum NodeState {
    /// Waiting for the first valid command (the safe action is applied).
    Armed,
    /// Applying the controller's commands.
    Running,
    /// A fault latched: the safe action is applied until an explicit re-arm.
    Faulted,
    /// The run ended (lockstep: the final sample was published).
    Finished,
}

/// Why the plant went to its safe action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FaultKind {
    /// No valid command within the watchdog deadline.
    Deadline,
    /// The controller said it cannot command ([`FLAG_REFUSE`]).
    ControllerRefused,
    /// The hardware (or the simulated plant) failed.
    Plant,
}

impl std::fmt::Display for FaultKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FaultKind::Deadline => "no valid command within the watchdog deadline",
            FaultKind::ControllerRefused => "the controller refused to command",
            FaultKind::Plant => "the plant (hardware or simulation) failed",
        })
    }
}

/// The latched fault.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FaultInfo {
    /// What happened.
    pub kind: FaultKind,
    /// The plant's period index when it was detected.
    pub step: u64,
    /// Plant time at detection (s).
    pub t: f64,
    /// Wall time from the last valid command to the safe action being
    /// applied (ns): the watchdog's measured reaction.
    pub since_last_command_ns: u64,
}

impl std::fmt::Display for FaultInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} (detected at step {}, t = {} s, {:.3} ms after the last valid command)",
            self.kind,
            self.step,
            self.t,
            self.since_last_command_ns as f64 / 1e6
        )
    }
}

/// Counters of the plant node, published on status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Counters {
    /// State messages published.
    pub states_published: u64,
    /// Command messages received (valid or not).
    pub commands_received: u64,
    /// Commands applied to the plant.
    pub commands_applied: u64,
    /// Rejected: size, checksum, version, kind or structure.
    pub rejected_corrupt: u64,
    /// Rejected: a vector of the wrong length.
    pub rejected_size: u64,
    /// Rejected: a NaN or infinite value.
    pub rejected_non_finite: u64,
    /// Rejected: a command `seq` not above the last accepted one.
    pub rejected_out_of_order: u64,
    /// Rejected: answering a state that is no longer current (lockstep:
    /// not the last published one; real time: older than the staleness
    /// limit).
    pub rejected_stale: u64,
    /// Ignored: valid commands that arrived while faulted.
    pub ignored_while_faulted: u64,
    /// Commands with [`FLAG_REFUSE`].
    pub refusals: u64,
    /// Faults latched.
    pub faults: u64,
    /// Accepted re-arm requests.
    pub rearms: u64,
    /// Real time: states whose command had not arrived by the next tick.
    pub late_periods: u64,
    /// Real time: states whose command had not arrived two ticks later
    /// (late by more than one period, or lost).
    pub late_over_one_period: u64,
    /// Real time: ticks that started more than one period late.
    pub tick_overruns: u64,
    /// Lockstep: states published again because their command did not come
    /// within the retry interval (lost commands, or a late controller).
    pub retries: u64,
    /// The period index at which the first command was applied (`None`:
    /// none yet): what a run's counts are measured from, not the node's
    /// start, which includes the controller's start-up.
    pub first_command_step: Option<u64>,
}

impl Counters {
    /// All rejections.
    pub fn rejected(&self) -> u64 {
        self.rejected_corrupt
            + self.rejected_size
            + self.rejected_non_finite
            + self.rejected_out_of_order
            + self.rejected_stale
    }
}

/// A plant node's status message.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Status {
    /// Where the loop is.
    pub state: NodeState,
    /// The latched fault, if any (kept after a re-arm as the last fault).
    pub fault: Option<FaultInfo>,
    /// The counters.
    pub counters: Counters,
}

/// Encodes a status message.
///
/// # Errors
/// [`MsgError::Oversized`] if `buf` is too small.
pub fn encode_status(h: &Header, s: &Status, buf: &mut [u8]) -> Result<usize, MsgError> {
    finish(&(h, s), buf)
}

/// Decodes a status message.
///
/// # Errors
/// See the module docs.
pub fn decode_status(bytes: &[u8]) -> Result<(Header, Status), MsgError> {
    let body = body(bytes)?;
    let mut de = postcard::Deserializer::from_bytes(body);
    let h = Header::deserialize(&mut de).map_err(|e| malformed("header", e))?;
    check_header(&h, Kind::Status)?;
    let s = Status::deserialize(&mut de).map_err(|e| malformed("status", e))?;
    let rest = de.finalize().map_err(|e| malformed("payload", e))?;
    if !rest.is_empty() {
        return Err(MsgError::Trailing { extra: rest.len() });
    }
    Ok((h, s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_matches_the_standard_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    /// A state header with every field set (no wall clock).
    fn pinned_state_header() -> Header {
        Header {
            version: SCHEMA_VERSION,
            kind: Kind::State,
            seq: 7,
            step: 3,
            answers: 0,
            t: 0.25,
            stamp_ns: 1_700_000_000_123_456_789,
            flags: FLAG_FINAL,
        }
    }

    /// A command header answering [`pinned_state_header`].
    fn pinned_command_header() -> Header {
        Header {
            version: SCHEMA_VERSION,
            kind: Kind::Command,
            seq: 8,
            step: 3,
            answers: 7,
            t: 0.25,
            stamp_ns: 1_700_000_000_223_456_789,
            flags: 0,
        }
    }

    /// The wire format of a state, byte for byte (obtained from the
    /// encoder with its hand-written CRC-32 and checked against postcard's
    /// format and zlib's `crc32`): any change of the encoding, the field
    /// order or the checksum breaks it.
    #[test]
    fn state_bytes_are_pinned() {
        #[rustfmt::skip]
        const BYTES: [u8; 69] = [
            // header: version 1, kind State (variant 0), seq 7, step 3, answers 0
            0x01, 0x00, 0x07, 0x03, 0x00,
            // t = 0.25 (f64, little endian)
            0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xd0, 0x3f,
            // stamp_ns = 1_700_000_000_123_456_789 (varint), flags = FLAG_FINAL
            0x95, 0x9a, 0x97, 0xec, 0xe3, 0x9f, 0xe7, 0xcb, 0x17, 0x01,
            // y: length 2, 1.0, -2.5
            0x02,
            0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf0, 0x3f,
            0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x04, 0xc0,
            // telemetry: length 3, 0.5, 3.0, -0.125
            0x03,
            0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xe0, 0x3f,
            0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x08, 0x40,
            0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xc0, 0xbf,
            // CRC-32 (IEEE) of the above, little endian
            0x44, 0x9d, 0x98, 0x5c,
        ];
        let h = pinned_state_header();
        let mut buf = [0u8; MAX_MESSAGE];
        let n = encode_state(&h, &[1.0, -2.5], &[0.5, 3.0, -0.125], &mut buf).unwrap();
        assert_eq!(&buf[..n], &BYTES[..]);
        let (mut y, mut x) = ([0.0; 2], [0.0; 3]);
        assert_eq!(decode_state(&BYTES, &mut y, &mut x).unwrap(), h);
        assert_eq!((y, x), ([1.0, -2.5], [0.5, 3.0, -0.125]));
    }

    /// The wire format of a command, byte for byte (as the state's).
    #[test]
    fn command_bytes_are_pinned() {
        #[rustfmt::skip]
        const BYTES: [u8; 44] = [
            // header: version 1, kind Command (variant 1), seq 8, step 3, answers 7
            0x01, 0x01, 0x08, 0x03, 0x07,
            // t = 0.25
            0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xd0, 0x3f,
            // stamp_ns = 1_700_000_000_223_456_789, flags = 0
            0x95, 0xdc, 0xee, 0x9b, 0xe4, 0x9f, 0xe7, 0xcb, 0x17, 0x00,
            // u: length 2, 0.75, -1.5
            0x02,
            0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xe8, 0x3f,
            0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf8, 0xbf,
            // CRC-32
            0x98, 0x1f, 0xac, 0xe8,
        ];
        let h = pinned_command_header();
        let mut buf = [0u8; MAX_MESSAGE];
        let n = encode_command(&h, &[0.75, -1.5], &mut buf).unwrap();
        assert_eq!(&buf[..n], &BYTES[..]);
        let mut u = [0.0; 2];
        assert_eq!(decode_command(&BYTES, &mut u).unwrap(), h);
        assert_eq!(u, [0.75, -1.5]);
    }

    #[test]
    fn state_round_trip() {
        let h = Header::new(Kind::State, 7, 3, 0, 0.25, FLAG_FINAL);
        let mut buf = [0u8; MAX_MESSAGE];
        let n = encode_state(&h, &[1.0, -2.5], &[0.5, 1e-300, 3.0], &mut buf).unwrap();
        let (mut y, mut x) = ([0.0; 2], [0.0; 3]);
        let back = decode_state(&buf[..n], &mut y, &mut x).unwrap();
        assert_eq!(back, h);
        assert_eq!(y, [1.0, -2.5]);
        assert_eq!(x, [0.5, 1e-300, 3.0]);
        // the receiver expecting other sizes refuses
        let mut y3 = [0.0; 3];
        assert!(matches!(
            decode_state(&buf[..n], &mut y3, &mut x),
            Err(MsgError::Size { field: "y", .. })
        ));
        // a command decoder refuses a state
        let mut u = [0.0; 2];
        assert!(matches!(
            decode_command(&buf[..n], &mut u),
            Err(MsgError::WrongKind { .. })
        ));
    }
}
