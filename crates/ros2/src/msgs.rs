//! The ROS 2 messages shri speaks, in CDR ([`crate::cdr`]):
//! `sensor_msgs/msg/JointState` (what a ros2_control robot publishes on
//! `/joint_states`) and `std_msgs/msg/Float64MultiArray` (what its
//! forward-command controllers take), with their type names, REP-2016
//! type hashes and `ros2msg` definitions ([`MsgType`]).
//!
//! Encoding takes borrowed slices and appends to a reused buffer; decoding
//! borrows the bytes ([`JointStateView`]) or writes into the caller's
//! slice ([`decode_float64_array_into`]): neither allocates.

use crate::cdr::{CdrError, MAX_SEQUENCE, MAX_STRING, Reader, Writer};

/// A ROS 2 message type: its name, its REP-2016 type hash and its
/// definition as rosbag2 writes it in MCAP (`ros2msg`, the type's `.msg`
/// followed by each dependency's, separated by `=` lines and `MSG:`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MsgType {
    /// `package/msg/Name`.
    pub name: &'static str,
    /// `RIHS01_` and the SHA-256 of the type description, in hex.
    pub hash: &'static str,
    /// The `ros2msg` schema text.
    pub definition: &'static str,
}

impl MsgType {
    /// The DDS-mangled name rmw_zenoh puts in key expressions:
    /// `package::msg::dds_::Name_`.
    pub fn dds_name(&self) -> String {
        let mut parts = self.name.split('/');
        let (pkg, kind, name) = (
            parts.next().unwrap_or(""),
            parts.next().unwrap_or("msg"),
            parts.next().unwrap_or(""),
        );
        format!("{pkg}::{kind}::dds_::{name}_")
    }
}

/// `sensor_msgs/msg/JointState`.
pub const JOINT_STATE: MsgType = MsgType {
    name: "sensor_msgs/msg/JointState",
    hash: crate::hashes::JOINT_STATE,
    definition: crate::hashes::JOINT_STATE_DEFINITION,
};

/// `std_msgs/msg/Float64MultiArray`.
pub const FLOAT64_MULTI_ARRAY: MsgType = MsgType {
    name: "std_msgs/msg/Float64MultiArray",
    hash: crate::hashes::FLOAT64_MULTI_ARRAY,
    definition: crate::hashes::FLOAT64_MULTI_ARRAY_DEFINITION,
};

/// `builtin_interfaces/msg/Time`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, `0..1e9`.
    pub nanosec: u32,
}

impl Time {
    /// From nanoseconds (since the epoch of the clock used); saturates
    /// outside `i32` seconds.
    pub fn from_nanos(ns: i64) -> Self {
        let sec = ns.div_euclid(1_000_000_000);
        Self {
            sec: i32::try_from(sec).unwrap_or(if sec < 0 { i32::MIN } else { i32::MAX }),
            nanosec: ns.rem_euclid(1_000_000_000) as u32,
        }
    }

    /// In nanoseconds.
    pub fn as_nanos(&self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }

    /// In seconds.
    pub fn as_secs_f64(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

/// A `sensor_msgs/msg/JointState` to encode, borrowed. ROS allows
/// `position`, `velocity` and `effort` to be empty when not measured;
/// otherwise each has one entry per name.
#[derive(Debug, Clone, Copy)]
pub struct JointState<'a, S: AsRef<str> = &'a str> {
    /// `header.stamp`.
    pub stamp: Time,
    /// `header.frame_id`.
    pub frame_id: &'a str,
    /// Joint names.
    pub name: &'a [S],
    /// Positions (rad or m).
    pub position: &'a [f64],
    /// Velocities.
    pub velocity: &'a [f64],
    /// Efforts (N·m or N).
    pub effort: &'a [f64],
}

impl<S: AsRef<str>> JointState<'_, S> {
    /// Encodes into `buf` (cleared first).
    pub fn encode(&self, buf: &mut Vec<u8>) {
        let mut w = Writer::new(buf);
        w.i32(self.stamp.sec);
        w.u32(self.stamp.nanosec);
        w.string(self.frame_id);
        w.string_seq(self.name);
        w.f64_seq(self.position);
        w.f64_seq(self.velocity);
        w.f64_seq(self.effort);
    }
}

/// A decoded `sensor_msgs/msg/JointState`, borrowing its bytes: parsed
/// and checked once (every length against the bytes, each of position,
/// velocity and effort empty or one per name), read by index.
#[derive(Debug, Clone)]
pub struct JointStateView<'a> {
    bytes: &'a [u8],
    /// `header.stamp`.
    pub stamp: Time,
    /// `header.frame_id`.
    pub frame_id: &'a str,
    names: Reader<'a>,
    n: usize,
    position: (usize, usize),
    velocity: (usize, usize),
    effort: (usize, usize),
}

impl<'a> JointStateView<'a> {
    /// Parses `bytes`.
    ///
    /// # Errors
    /// A [`CdrError`] naming the field: truncated, too long, a bad
    /// string, or an array neither empty nor one entry per name
    /// ([`CdrError::Mismatch`]).
    pub fn parse(bytes: &'a [u8]) -> Result<Self, CdrError> {
        let mut r = Reader::new(bytes)?;
        let stamp = Time {
            sec: r.i32("header.stamp.sec")?,
            nanosec: r.u32("header.stamp.nanosec")?,
        };
        let frame_id = r.string("header.frame_id", MAX_STRING)?;
        let n = r.count("name", MAX_SEQUENCE, 4)?;
        let names = r.clone();
        for _ in 0..n {
            r.string("name[]", MAX_STRING)?;
        }
        let mut array = |what: &'static str| -> Result<(usize, usize), CdrError> {
            let mut at = 0;
            let k = r.f64_seq(what, MAX_SEQUENCE, |_, _| {})?;
            if k > 0 {
                // the values end where the reader is now
                at = r.position() - 8 * k;
            }
            if k != 0 && k != n {
                return Err(CdrError::Mismatch {
                    what,
                    expected: n,
                    found: k,
                });
            }
            Ok((at, k))
        };
        let position = array("position")?;
        let velocity = array("velocity")?;
        let effort = array("effort")?;
        Ok(Self {
            bytes,
            stamp,
            frame_id,
            names,
            n,
            position,
            velocity,
            effort,
        })
    }

    /// The number of joints (names).
    pub fn len(&self) -> usize {
        self.n
    }

    /// No joints.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The joint names, in order.
    pub fn names(&self) -> impl Iterator<Item = &'a str> + '_ {
        let mut r = self.names.clone();
        // checked by parse: every name decodes
        (0..self.n).map(move |_| r.string("name[]", MAX_STRING).unwrap_or(""))
    }

    fn at(&self, (off, k): (usize, usize), i: usize) -> Option<f64> {
        (i < k).then(|| {
            let mut a = [0u8; 8];
            a.copy_from_slice(&self.bytes[off + 8 * i..off + 8 * i + 8]);
            f64::from_le_bytes(a)
        })
    }

    /// Position of joint `i` (`None`: not measured, or `i` out of range).
    pub fn position(&self, i: usize) -> Option<f64> {
        self.at(self.position, i)
    }

    /// Velocity of joint `i`.
    pub fn velocity(&self, i: usize) -> Option<f64> {
        self.at(self.velocity, i)
    }

    /// Effort of joint `i`.
    pub fn effort(&self, i: usize) -> Option<f64> {
        self.at(self.effort, i)
    }

    /// Whether positions, velocities and efforts are present (non-empty).
    pub fn has(&self) -> [bool; 3] {
        [self.position.1 > 0, self.velocity.1 > 0, self.effort.1 > 0]
    }
}

/// One `std_msgs/msg/MultiArrayDimension`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MultiArrayDimension<'a> {
    /// Its label.
    pub label: &'a str,
    /// Its size.
    pub size: u32,
    /// Its stride.
    pub stride: u32,
}

/// Encodes a `std_msgs/msg/Float64MultiArray` into `buf` (cleared first).
pub fn encode_float64_array(
    buf: &mut Vec<u8>,
    dim: &[MultiArrayDimension<'_>],
    data_offset: u32,
    data: &[f64],
) {
    let mut w = Writer::new(buf);
    w.u32(u32::try_from(dim.len()).unwrap_or(u32::MAX));
    for d in dim {
        w.string(d.label);
        w.u32(d.size);
        w.u32(d.stride);
    }
    w.u32(data_offset);
    w.f64_seq(data);
}

/// Decodes a `std_msgs/msg/Float64MultiArray`, handing each dimension to
/// `dim` and its data to `out` (which must have the data's length: a
/// command of the wrong length is [`CdrError::Length`]); returns
/// `data_offset`.
///
/// # Errors
/// A [`CdrError`] naming the field.
pub fn decode_float64_array_into(
    bytes: &[u8],
    mut dim: impl FnMut(MultiArrayDimension<'_>),
    out: &mut [f64],
) -> Result<u32, CdrError> {
    let mut r = Reader::new(bytes)?;
    let nd = r.count("layout.dim", MAX_SEQUENCE, 12)?;
    for _ in 0..nd {
        let label = r.string("layout.dim[].label", MAX_STRING)?;
        let size = r.u32("layout.dim[].size")?;
        let stride = r.u32("layout.dim[].stride")?;
        dim(MultiArrayDimension {
            label,
            size,
            stride,
        });
    }
    let data_offset = r.u32("layout.data_offset")?;
    r.f64_seq_into("data", out)?;
    Ok(data_offset)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dds_names() {
        assert_eq!(
            JOINT_STATE.dds_name(),
            "sensor_msgs::msg::dds_::JointState_"
        );
        assert_eq!(
            FLOAT64_MULTI_ARRAY.dds_name(),
            "std_msgs::msg::dds_::Float64MultiArray_"
        );
    }

    #[test]
    fn time_from_nanos() {
        let t = Time::from_nanos(12_345_000_000);
        assert_eq!((t.sec, t.nanosec), (12, 345_000_000));
        assert_eq!(t.as_nanos(), 12_345_000_000);
        let t = Time::from_nanos(-1);
        assert_eq!((t.sec, t.nanosec), (-1, 999_999_999));
    }

    #[test]
    fn joint_state_round_trip_and_mismatch() {
        let mut buf = Vec::new();
        JointState {
            stamp: Time { sec: 1, nanosec: 2 },
            frame_id: "base",
            name: &["a", "b"],
            position: &[0.5, -1.0],
            velocity: &[],
            effort: &[3.0, 4.0],
        }
        .encode(&mut buf);
        let v = JointStateView::parse(&buf).unwrap();
        assert_eq!(v.names().collect::<Vec<_>>(), ["a", "b"]);
        assert_eq!(v.position(1), Some(-1.0));
        assert_eq!(v.velocity(0), None);
        assert_eq!(v.effort(0), Some(3.0));
        assert_eq!(v.has(), [true, false, true]);
        JointState {
            stamp: Time::default(),
            frame_id: "",
            name: &["a", "b"],
            position: &[0.5],
            velocity: &[],
            effort: &[],
        }
        .encode(&mut buf);
        assert!(matches!(
            JointStateView::parse(&buf),
            Err(CdrError::Mismatch {
                what: "position",
                ..
            })
        ));
        // every truncation is an error, never a panic
        JointState {
            stamp: Time::default(),
            frame_id: "f",
            name: &["a"],
            position: &[1.0],
            velocity: &[2.0],
            effort: &[3.0],
        }
        .encode(&mut buf);
        for n in 0..buf.len() {
            assert!(JointStateView::parse(&buf[..n]).is_err(), "{n}");
        }
    }

    #[test]
    fn float64_array_lengths() {
        let mut buf = Vec::new();
        encode_float64_array(&mut buf, &[], 0, &[1.0, 2.0]);
        let mut out = [0.0; 2];
        decode_float64_array_into(&buf, |_| {}, &mut out).unwrap();
        assert_eq!(out, [1.0, 2.0]);
        let mut three = [0.0; 3];
        assert_eq!(
            decode_float64_array_into(&buf, |_| {}, &mut three).unwrap_err(),
            CdrError::Length {
                what: "data",
                expected: 3,
                found: 2
            }
        );
        for n in 0..buf.len() {
            assert!(decode_float64_array_into(&buf[..n], |_| {}, &mut out).is_err());
        }
    }
}
