//! rmw_zenoh's conventions on zenoh (ROS 2 Jazzy ≥ 0.2.4, Kilted,
//! Rolling ≥ 0.6, Humble ≥ 0.1.2; `docs/design.md` of ros2/rmw_zenoh and
//! its `liveliness_utils.cpp`, `attachment_helpers.cpp`):
//!
//! * data on `<domain>/<topic without its leading '/'>/<pkg>::msg::dds_::<Name>_/<type hash>`
//!   ([`topic_key`]); a subscriber of rmw_zenoh matches the hash exactly;
//! * on every sample a 33-byte attachment ([`Attachment`]): `i64` LE
//!   sequence number from 1 per publisher, `i64` LE source time (ns since
//!   the UNIX epoch, wall clock), a LEB128 length byte `0x10` and the
//!   publisher's 16-byte GID — rmw_zenoh drops a sample without it;
//! * liveliness tokens under `@ros2_lv` for the node and each endpoint
//!   ([`node_token`], [`endpoint_token`]), names mangled (`/` → `%`, an
//!   empty name `%`), so that `ros2 node list` and `ros2 topic list/info`
//!   see them; the GID is the XXH3-128 of the endpoint's token ([`gid`]).

use thiserror::Error;

use crate::msgs::MsgType;

/// The liveliness admin space.
pub const ADMIN_SPACE: &str = "@ros2_lv";

/// The QoS of rclcpp's default profile (reliable, volatile, keep last 10)
/// as rmw_zenoh writes it in a token (a field equal to rmw_zenoh's own
/// default is left empty; its default depth is 42).
pub const DEFAULT_QOS: &str = "::,10:,:,:,,";

/// The attachment's size.
pub const ATTACHMENT_LEN: usize = 33;

/// A ROS name that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("ROS 2 {what} '{name}': {why}")]
pub struct NameError {
    /// Which name (namespace, node name, topic).
    pub what: &'static str,
    /// The name given.
    pub name: String,
    /// What is wrong.
    pub why: &'static str,
}

fn check_tokens(what: &'static str, name: &str, body: &str) -> Result<(), NameError> {
    let err = |why| NameError {
        what,
        name: name.to_owned(),
        why,
    };
    for tok in body.split('/') {
        if tok.is_empty() {
            return Err(err("has an empty token ('//' or a trailing '/')"));
        }
        if tok.starts_with(|c: char| c.is_ascii_digit()) {
            return Err(err("a token starts with a digit"));
        }
        if !tok.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(err(
                "only letters, digits, '_' and '/' separators are allowed",
            ));
        }
    }
    Ok(())
}

/// A node name (one token: letters, digits, `_`, not starting with a digit).
///
/// # Errors
/// [`NameError`] saying what is wrong.
pub fn check_node_name(name: &str) -> Result<(), NameError> {
    if name.contains('/') {
        return Err(NameError {
            what: "node name",
            name: name.to_owned(),
            why: "must not contain '/'",
        });
    }
    check_tokens("node name", name, name)
}

/// A namespace: `""` or `"/"` (the root), or absolute `/a/b`.
///
/// # Errors
/// [`NameError`] saying what is wrong.
pub fn check_namespace(ns: &str) -> Result<(), NameError> {
    if ns.is_empty() || ns == "/" {
        return Ok(());
    }
    let Some(body) = ns.strip_prefix('/') else {
        return Err(NameError {
            what: "namespace",
            name: ns.to_owned(),
            why: "must start with '/'",
        });
    };
    check_tokens("namespace", ns, body)
}

/// The fully qualified name of `name` in `namespace`: an absolute name
/// (`/x`) as it is, a relative one under the namespace.
///
/// # Errors
/// [`NameError`] for an invalid namespace or name.
pub fn fully_qualified(namespace: &str, name: &str) -> Result<String, NameError> {
    check_namespace(namespace)?;
    if let Some(body) = name.strip_prefix('/') {
        check_tokens("topic", name, body)?;
        return Ok(name.to_owned());
    }
    check_tokens("topic", name, name)?;
    let ns = namespace.trim_end_matches('/');
    Ok(format!("{ns}/{name}"))
}

/// The key expression of topic `fq_topic` (fully qualified) of type `ty`
/// on `domain`, with the type's hash.
pub fn topic_key(domain: u32, fq_topic: &str, ty: &MsgType) -> String {
    topic_key_with(domain, fq_topic, ty, ty.hash)
}

/// The key expression with `hash` in place of the type hash (`*`: any,
/// e.g. to accept Humble's [`HUMBLE_NO_HASH`](crate::hashes::HUMBLE_NO_HASH)).
pub fn topic_key_with(domain: u32, fq_topic: &str, ty: &MsgType, hash: &str) -> String {
    let t = fq_topic.strip_prefix('/').unwrap_or(fq_topic);
    let t = t.strip_suffix('/').unwrap_or(t);
    format!("{domain}/{t}/{}/{hash}", ty.dds_name())
}

/// Whether a sample's key carries a hash a subscriber of `ty` accepts:
/// the type's own or Humble's [`HUMBLE_NO_HASH`](crate::hashes::HUMBLE_NO_HASH).
pub fn hash_accepted(key: &str, ty: &MsgType) -> bool {
    key.rsplit('/')
        .next()
        .is_some_and(|h| h == ty.hash || h == crate::hashes::HUMBLE_NO_HASH)
}

/// rmw_zenoh's mangling of a name in a token: every `/` becomes `%`, an
/// empty name is `%`.
pub fn mangle(name: &str) -> String {
    if name.is_empty() {
        "%".into()
    } else {
        name.replace('/', "%")
    }
}

/// A node on the ROS 2 graph.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Node {
    /// `ROS_DOMAIN_ID`.
    pub domain: u32,
    /// The zenoh session's id as zenoh prints it (`session.zid().to_string()`).
    pub zid: String,
    /// The node's id in its session (entities of a session count from 0).
    pub id: u64,
    /// Its namespace (`""`/`"/"`: the root).
    pub namespace: String,
    /// Its name.
    pub name: String,
}

impl Node {
    fn prefix(&self, entity: u64, kind: &str) -> String {
        // rcl's default enclave is "/"; the root namespace is "/" too
        let ns = if self.namespace.is_empty() {
            "/"
        } else {
            &self.namespace
        };
        format!(
            "{ADMIN_SPACE}/{}/{}/{}/{entity}/{kind}/%/{}/{}",
            self.domain,
            self.zid,
            self.id,
            mangle(ns),
            mangle(&self.name)
        )
    }
}

/// The node's liveliness token (`NN`).
pub fn node_token(node: &Node) -> String {
    node.prefix(node.id, "NN")
}

/// A publisher (`MP`) or subscription (`MS`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Endpoint {
    /// `MP`.
    Publisher,
    /// `MS`.
    Subscription,
}

/// An endpoint's liveliness token: entity `id` of `node`, on `fq_topic`
/// of type `ty`, with the QoS string `qos` (e.g. [`DEFAULT_QOS`]).
pub fn endpoint_token(
    node: &Node,
    id: u64,
    kind: Endpoint,
    fq_topic: &str,
    ty: &MsgType,
    qos: &str,
) -> String {
    let k = match kind {
        Endpoint::Publisher => "MP",
        Endpoint::Subscription => "MS",
    };
    format!(
        "{}/{}/{}/{}/{qos}",
        node.prefix(id, k),
        mangle(fq_topic),
        ty.dds_name(),
        ty.hash
    )
}

/// An endpoint's GID as rmw_zenoh makes it: the XXH3-128 of its token,
/// low half first.
pub fn gid(token: &str) -> [u8; 16] {
    xxhash_rust::xxh3::xxh3_128(token.as_bytes()).to_le_bytes()
}

/// The attachment of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Attachment {
    /// Per publisher, from 1.
    pub seq: i64,
    /// Source time, ns since the UNIX epoch (wall clock).
    pub timestamp_ns: i64,
    /// The publisher's GID.
    pub gid: [u8; 16],
}

/// An attachment that is not rmw_zenoh's.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum AttachmentError {
    /// Missing (rmw_zenoh itself drops such a sample).
    #[error("rmw_zenoh attachment missing")]
    Missing,
    /// Neither the 33-byte form nor the keyed form of rmw_zenoh ≤ 0.2.3.
    #[error("rmw_zenoh attachment of {len} bytes is malformed")]
    Malformed {
        /// Its length.
        len: usize,
    },
}

impl Attachment {
    /// The 33 bytes.
    pub fn encode(&self) -> [u8; ATTACHMENT_LEN] {
        let mut b = [0u8; ATTACHMENT_LEN];
        b[..8].copy_from_slice(&self.seq.to_le_bytes());
        b[8..16].copy_from_slice(&self.timestamp_ns.to_le_bytes());
        b[16] = 16;
        b[17..].copy_from_slice(&self.gid);
        b
    }

    /// Decodes the 33-byte form, or the keyed 77-byte form of rmw_zenoh
    /// Jazzy ≤ 0.2.3 / Humble ≤ 0.1.1 (each value after its name).
    ///
    /// # Errors
    /// [`AttachmentError::Malformed`].
    pub fn decode(b: &[u8]) -> Result<Self, AttachmentError> {
        let bad = AttachmentError::Malformed { len: b.len() };
        let i64_at = |o: usize| -> Option<i64> {
            b.get(o..o + 8)
                .map(|s| i64::from_le_bytes([s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7]]))
        };
        if b.len() == ATTACHMENT_LEN && b[16] == 16 {
            let mut gid = [0u8; 16];
            gid.copy_from_slice(&b[17..]);
            return Ok(Self {
                seq: i64_at(0).ok_or(bad.clone())?,
                timestamp_ns: i64_at(8).ok_or(bad)?,
                gid,
            });
        }
        // the keyed form: each value after its name (a LEB128 length
        // byte and the bytes)
        let after = |at: usize, name: &[u8]| -> Option<usize> {
            let n = usize::from(*b.get(at)?);
            (b.get(at + 1..at + 1 + n)? == name).then_some(at + 1 + n)
        };
        let seq_at = after(0, b"sequence_number").ok_or(bad.clone())?;
        let seq = i64_at(seq_at).ok_or(bad.clone())?;
        let ts_at = after(seq_at + 8, b"source_timestamp").ok_or(bad.clone())?;
        let timestamp_ns = i64_at(ts_at).ok_or(bad.clone())?;
        let gid_at = after(ts_at + 8, b"source_gid").ok_or(bad.clone())?;
        if b.get(gid_at) != Some(&16) || b.len() != gid_at + 17 {
            return Err(bad);
        }
        let mut gid = [0u8; 16];
        gid.copy_from_slice(&b[gid_at + 1..]);
        Ok(Self {
            seq,
            timestamp_ns,
            gid,
        })
    }
}

/// Nanoseconds since the UNIX epoch now (the attachment's clock; 0 before
/// the epoch).
pub fn wall_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::{FLOAT64_MULTI_ARRAY, JOINT_STATE};

    #[test]
    fn names_are_checked_and_qualified() {
        assert_eq!(
            fully_qualified("", "joint_states").unwrap(),
            "/joint_states"
        );
        assert_eq!(
            fully_qualified("/", "joint_states").unwrap(),
            "/joint_states"
        );
        assert_eq!(
            fully_qualified("/robot1", "effort_controller/commands").unwrap(),
            "/robot1/effort_controller/commands"
        );
        assert_eq!(fully_qualified("/r", "/abs").unwrap(), "/abs");
        for (ns, n) in [
            ("r", "x"),
            ("/r/", "x"),
            ("/", "a//b"),
            ("/", "1a"),
            ("/", "a-b"),
        ] {
            assert!(fully_qualified(ns, n).is_err(), "{ns} {n}");
        }
        assert!(check_node_name("shri_plant").is_ok());
        assert!(check_node_name("a/b").is_err());
        assert!(check_node_name("").is_err());
    }

    #[test]
    fn keys_and_humble_hashes() {
        let k = topic_key(0, "/robot1/joint_states", &JOINT_STATE);
        assert!(k.starts_with("0/robot1/joint_states/sensor_msgs::msg::dds_::JointState_/RIHS01_"));
        assert!(hash_accepted(&k, &JOINT_STATE));
        assert!(!hash_accepted(&k, &FLOAT64_MULTI_ARRAY));
        let humble = topic_key_with(0, "/x", &JOINT_STATE, crate::hashes::HUMBLE_NO_HASH);
        assert!(hash_accepted(&humble, &JOINT_STATE));
    }

    #[test]
    fn malformed_attachments() {
        let a = Attachment {
            seq: 7,
            timestamp_ns: -3,
            gid: [9; 16],
        };
        assert_eq!(Attachment::decode(&a.encode()).unwrap(), a);
        for n in 0..ATTACHMENT_LEN {
            assert!(Attachment::decode(&a.encode()[..n]).is_err(), "{n}");
        }
        let mut b = a.encode();
        b[16] = 15;
        assert!(Attachment::decode(&b).is_err());
    }
}
