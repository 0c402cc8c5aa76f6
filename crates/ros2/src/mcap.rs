//! MCAP files with the `ros2` profile (feature `mcap`), as rosbag2 writes
//! them: schemas `ros2msg` ([`MsgType::definition`]), channels `cdr`,
//! messages the CDR bytes of [`crate::msgs`], times in ns. Foxglove, the
//! ros2 bag tools (`ros2 bag info/play`) and Rerun read them.
//!
//! [`write_trace`] writes a run's columns — `t` in s, then columns named
//! `group[entry]` or `scalar` with their units, as shri's `trace.csv`
//! has them — as topics, each message stamped with the row's time (the
//! run's own clock, from 0):
//!
//! | topic | type | from the columns |
//! |---|---|---|
//! | `/joint_states` | `sensor_msgs/msg/JointState` | `q[j]` (position), `qd[j]` (velocity, if its entries are `q`'s), `u[j]` (effort, if its entries are `q`'s and every unit is `N m` or `N`); names `j` |
//! | `/commands` | `std_msgs/msg/Float64MultiArray` | `u[…]` |
//! | `/reference` | `std_msgs/msg/Float64MultiArray` | `r[…]` |
//! | `/signals/<group>` | `std_msgs/msg/Float64MultiArray` | every other group `<group>[…]` (`q` and `qd` too, with their units), and each scalar column alone |
//!
//! A `Float64MultiArray` has one dimension labelled with its group, of
//! size and stride its number of entries, `data_offset` 0; its channel's
//! metadata says what each entry is: `columns` (the entries, comma
//! separated), `units` (theirs), and `topic_type_hash`. A group name that
//! is not a valid ROS name token has its other characters replaced by `_`.

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use thiserror::Error;

use crate::msgs::{
    FLOAT64_MULTI_ARRAY, JOINT_STATE, JointState, MsgType, MultiArrayDimension, Time,
    encode_float64_array,
};

/// Why an MCAP file could not be written.
#[derive(Debug, Error)]
pub enum McapError {
    /// The writer failed (I/O included).
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    /// The columns are not a run's (no leading `t`, a row of another
    /// length, a non-finite or negative time).
    #[error("MCAP trace: {0}")]
    Columns(String),
}

/// An MCAP file with the `ros2` profile being written.
pub struct Writer<W: Write + Seek> {
    w: mcap::Writer<W>,
    buf: Vec<u8>,
    seq: u32,
}

impl<W: Write + Seek> std::fmt::Debug for Writer<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Writer").field("seq", &self.seq).finish()
    }
}

impl<W: Write + Seek> Writer<W> {
    /// Starts a file on `w` (uncompressed, chunked, indexed).
    ///
    /// # Errors
    /// The writer's.
    pub fn new(w: W) -> Result<Self, McapError> {
        let w = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("shri-ros2/", env!("CARGO_PKG_VERSION")))
            .compression(None)
            .create(w)?;
        Ok(Self {
            w,
            buf: Vec::new(),
            seq: 0,
        })
    }

    /// A channel on `topic` of type `ty`, its metadata completed with the
    /// type hash; its id.
    ///
    /// # Errors
    /// The writer's.
    pub fn channel(
        &mut self,
        topic: &str,
        ty: &MsgType,
        mut metadata: BTreeMap<String, String>,
    ) -> Result<u16, McapError> {
        let schema = self
            .w
            .add_schema(ty.name, "ros2msg", ty.definition.as_bytes())?;
        metadata.insert("topic_type_hash".into(), ty.hash.into());
        Ok(self.w.add_channel(schema, topic, "cdr", &metadata)?)
    }

    /// Writes the CDR message `cdr` on `channel` at `t_ns`.
    ///
    /// # Errors
    /// The writer's.
    pub fn write(&mut self, channel: u16, t_ns: u64, cdr: &[u8]) -> Result<(), McapError> {
        self.seq = self.seq.wrapping_add(1);
        self.w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel,
                sequence: self.seq,
                log_time: t_ns,
                publish_time: t_ns,
            },
            cdr,
        )?;
        Ok(())
    }

    /// Writes a `JointState` on `channel` stamped `t_ns`.
    ///
    /// # Errors
    /// The writer's.
    pub fn joint_state<S: AsRef<str>>(
        &mut self,
        channel: u16,
        t_ns: u64,
        js: &JointState<'_, S>,
    ) -> Result<(), McapError> {
        let mut buf = std::mem::take(&mut self.buf);
        js.encode(&mut buf);
        let r = self.write(channel, t_ns, &buf);
        self.buf = buf;
        r
    }

    /// Writes a `Float64MultiArray` of one dimension `label` on `channel`.
    ///
    /// # Errors
    /// The writer's.
    pub fn array(
        &mut self,
        channel: u16,
        t_ns: u64,
        label: &str,
        data: &[f64],
    ) -> Result<(), McapError> {
        let n = u32::try_from(data.len()).unwrap_or(u32::MAX);
        let mut buf = std::mem::take(&mut self.buf);
        encode_float64_array(
            &mut buf,
            &[MultiArrayDimension {
                label,
                size: n,
                stride: n,
            }],
            0,
            data,
        );
        let r = self.write(channel, t_ns, &buf);
        self.buf = buf;
        r
    }

    /// Ends the file (summary and index) and returns the messages written.
    ///
    /// # Errors
    /// The writer's.
    pub fn finish(mut self) -> Result<u64, McapError> {
        let s = self.w.finish()?;
        Ok(s.stats.map_or(0, |s| s.message_count))
    }
}

/// `name[entry]` → (`name`, `entry`); a scalar → (`name`, `""`).
fn split(col: &str) -> (&str, &str) {
    match col.split_once('[') {
        Some((g, rest)) if rest.ends_with(']') => (g, &rest[..rest.len() - 1]),
        _ => (col, ""),
    }
}

/// A ROS name token from a column's group: other characters become `_`,
/// a leading digit gets a `_` before it.
fn token(g: &str) -> String {
    let mut s: String = g
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

/// One topic of a trace: its channel, the label, the column indices.
struct Group {
    channel: u16,
    label: String,
    cols: Vec<usize>,
}

/// Writes the rows of a run (`columns`: name and unit, the first `t` in
/// s; `rows`: that many values each) to `w` as the topics of the module
/// table; the number of messages written.
///
/// # Errors
/// [`McapError::Columns`] for columns or rows that are not a run's, and
/// the writer's.
pub fn write_trace<'r, W: Write + Seek>(
    w: W,
    columns: &[(String, String)],
    rows: impl IntoIterator<Item = &'r [f64]>,
) -> Result<u64, McapError> {
    if columns.first().map(|c| c.0.as_str()) != Some("t") {
        return Err(McapError::Columns("the first column must be t [s]".into()));
    }
    // groups in the order of the columns
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, (name, _)) in columns.iter().enumerate().skip(1) {
        let (g, e) = split(name);
        let key = if e.is_empty() {
            name.clone()
        } else {
            g.to_owned()
        };
        match groups.iter_mut().find(|(k, _)| *k == key && !e.is_empty()) {
            Some((_, v)) => v.push(i),
            None => groups.push((key, vec![i])),
        }
    }
    let entries =
        |cols: &[usize]| -> Vec<&str> { cols.iter().map(|&i| split(&columns[i].0).1).collect() };
    let find = |g: &str| groups.iter().find(|(k, _)| k == g).map(|(_, v)| v.clone());
    let mut out = Writer::new(w)?;
    // /joint_states from q, qd, u
    let q = find("q");
    let joints = q.as_ref().map(|c| {
        let names: Vec<String> = entries(c).into_iter().map(str::to_owned).collect();
        let same = |g: &str| find(g).filter(|v| entries(v) == entries(c));
        let qd = same("qd");
        let effort = same("u").filter(|v| {
            v.iter()
                .all(|&i| matches!(columns[i].1.as_str(), "N m" | "N" | "Nm" | "N·m"))
        });
        (names, c.clone(), qd, effort)
    });
    let js_channel = match &joints {
        Some(_) => Some(out.channel("/joint_states", &JOINT_STATE, BTreeMap::new())?),
        None => None,
    };
    let mut arrays = Vec::new();
    for (g, cols) in &groups {
        let topic = match g.as_str() {
            "u" => "/commands".to_owned(),
            "r" => "/reference".to_owned(),
            _ => format!("/signals/{}", token(g)),
        };
        let meta = BTreeMap::from([
            ("columns".to_owned(), {
                let e = entries(cols);
                if e.iter().all(|s| s.is_empty()) {
                    g.clone()
                } else {
                    e.join(",")
                }
            }),
            (
                "units".to_owned(),
                cols.iter()
                    .map(|&i| columns[i].1.as_str())
                    .collect::<Vec<_>>()
                    .join(","),
            ),
        ]);
        arrays.push(Group {
            channel: out.channel(&topic, &FLOAT64_MULTI_ARRAY, meta)?,
            label: g.clone(),
            cols: cols.clone(),
        });
    }
    let mut scratch: Vec<f64> = Vec::new();
    let (mut p, mut v, mut e) = (Vec::new(), Vec::new(), Vec::new());
    for (k, row) in rows.into_iter().enumerate() {
        if row.len() != columns.len() {
            return Err(McapError::Columns(format!(
                "row {k} has {} values for {} columns",
                row.len(),
                columns.len()
            )));
        }
        let t = row[0];
        if !(t.is_finite() && t >= 0.0) {
            return Err(McapError::Columns(format!("row {k}: t = {t}")));
        }
        let t_ns = (t * 1e9).round() as u64;
        if let (Some(ch), Some((names, qc, qd, eff))) = (js_channel, &joints) {
            let pick = |dst: &mut Vec<f64>, cols: Option<&Vec<usize>>| {
                dst.clear();
                dst.extend(cols.into_iter().flatten().map(|&i| row[i]));
            };
            pick(&mut p, Some(qc));
            pick(&mut v, qd.as_ref());
            pick(&mut e, eff.as_ref());
            out.joint_state(
                ch,
                t_ns,
                &JointState {
                    stamp: Time::from_nanos(i64::try_from(t_ns).unwrap_or(i64::MAX)),
                    frame_id: "",
                    name: names,
                    position: &p,
                    velocity: &v,
                    effort: &e,
                },
            )?;
        }
        for g in &arrays {
            scratch.clear();
            scratch.extend(g.cols.iter().map(|&i| row[i]));
            out.array(g.channel, t_ns, &g.label, &scratch)?;
        }
    }
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_group_into_topics() {
        let cols: Vec<(String, String)> = [
            ("t", "s"),
            ("q[j1]", "rad"),
            ("q[j2]", "rad"),
            ("qd[j1]", "rad/s"),
            ("qd[j2]", "rad/s"),
            ("u[j1]", "N m"),
            ("u[j2]", "N m"),
            ("r[0]", "-"),
            ("norm_w", "-"),
            ("e[j1]", "rad"),
        ]
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
        let rows = [
            vec![0.0, 0.1, 0.2, 0.3, 0.4, 1.0, 2.0, 0.5, 9.0, 0.01],
            vec![0.002, 0.1, 0.2, 0.3, 0.4, 1.0, 2.0, 0.5, 9.0, 0.01],
        ];
        let mut file = std::io::Cursor::new(Vec::new());
        let n = write_trace(&mut file, &cols, rows.iter().map(Vec::as_slice)).unwrap();
        // per row: joint_states, q, qd, u, r, norm_w, e
        assert_eq!(n, 2 * 7);
        let bad = [vec![0.0, 1.0]];
        assert!(matches!(
            write_trace(
                std::io::Cursor::new(Vec::new()),
                &cols,
                bad.iter().map(Vec::as_slice)
            ),
            Err(McapError::Columns(_))
        ));
    }
}
