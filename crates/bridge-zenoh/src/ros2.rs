//! ROS 2 over zenoh (feature `ros2`): the plant and controller nodes on
//! the wire of rmw_zenoh, ROS 2's zenoh middleware, with the messages of
//! ros2_control — so that a shri controller drives a ros2_control robot,
//! and a shri plant is a robot ROS 2 tools see. No ROS installation:
//! [`shri_ros2`] has the wire.
//!
//! * The **plant** ([`run_plant`]) behaves like a ros2_control robot with
//!   a `joint_state_broadcaster` and a forward-command effort controller:
//!   it publishes `sensor_msgs/msg/JointState` on `<ns>/joint_states`
//!   each period (names from the URDF; position and velocity the
//!   measurement `y = [q; q̇]`, effort the input held) and takes
//!   `std_msgs/msg/Float64MultiArray` on `<ns>/<controller>/commands`,
//!   one effort per joint (another length, a non-finite value or bytes
//!   that do not decode: rejected and counted). The watchdog, the safe
//!   action and the re-arm are the native bridge's
//!   ([`PlantCore::on_input`](crate::PlantCore::on_input)). A ROS command
//!   carries no state it answers: the plant takes it as answering the
//!   newest state, so a "late period" is one in which no command came,
//!   the round trip is from the newest state to the command's arrival,
//!   and a command delayed in transit is not recognised as stale (the
//!   watchdog counts from its arrival). The node's status stays on the
//!   rig's native status key.
//! * The **controller** ([`run_controller`]) subscribes to
//!   `<ns>/joint_states` of any robot — joints matched by name, in any
//!   order, extra joints ignored; finite position and velocity required,
//!   else the sample is rejected and counted, and a robot whose samples
//!   are all rejected is lost — runs the law in zenoh's callback and
//!   publishes the efforts on `<ns>/<controller>/commands` (on Humble's
//!   key for a robot whose states carry Humble's). A sample that is not a
//!   new step at the controller's rate (a robot publishing faster) is
//!   skipped, counted. A forward-command controller holds its last
//!   command: when the run ends (its duration, a stop, a refusal, the
//!   robot lost) the node publishes zero effort once.
//!
//! Every sample carries rmw_zenoh's attachment; the node and its
//! endpoints declare rmw_zenoh's liveliness tokens (`ros2 node list`,
//! `ros2 topic info`); a subscriber accepts its type's REP-2016 hash and
//! Humble's `TypeHashNotSupported`. Sessions: a client of the
//! `rmw_zenohd` router ([`SessionConfig::client_of`](crate::SessionConfig::client_of)),
//! or a peer.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use shri_core::{Controller, ReferenceSource};
use shri_ros2::CdrError;
use shri_ros2::msgs::{
    FLOAT64_MULTI_ARRAY, JOINT_STATE, JointState, JointStateView, MultiArrayDimension, Time,
    decode_float64_array_into, encode_float64_array,
};
use shri_ros2::wire::{self, Attachment, Endpoint, Node};
use zenoh::Wait;

use crate::config::{Keys, LoopMode};
use crate::controller::serve::{
    CommandSink, StateIn, Translated, Wire, command_publisher, run_controller_on,
};
use crate::controller::{ControllerCore, ControllerOptions, ControllerReport, DropHook, Row};
use crate::error::{Error, zerr};
use crate::msg::{self, FLAG_FINAL, FLAG_REFUSE, Header, Kind};
use crate::plant::run::{PlantReport, PlantWire, run_plant_on};
use crate::plant::{Backend, CommandOutcome, PlantCore};

/// Where a node sits on the ROS 2 graph and which topics it uses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Ros2Config {
    /// `ROS_DOMAIN_ID` (0–232, ROS's range).
    pub domain: u32,
    /// The namespace (`""` or `"/"`: the root; else absolute, `/robot1`).
    pub namespace: String,
    /// The forward-command controller: commands on
    /// `<namespace>/<controller>/commands`.
    pub controller: String,
    /// This node's name.
    pub node: String,
    /// The joints, in the order of the plant's `q` (and of `u`).
    pub joints: Vec<String>,
}

/// The highest domain id ROS 2 accepts.
pub const MAX_DOMAIN: u32 = 232;

fn cfg_err(field: &str, why: impl Into<String>) -> Error {
    Error::Config(shri_core::ConfigError::new(field, why))
}

impl Ros2Config {
    /// Checks the names and the domain.
    ///
    /// # Errors
    /// [`Error::Config`] naming the field.
    pub fn validate(&self) -> Result<(), Error> {
        if self.domain > MAX_DOMAIN {
            return Err(cfg_err(
                "domain",
                format!(
                    "{} is above ROS 2's highest domain id {MAX_DOMAIN}",
                    self.domain
                ),
            ));
        }
        wire::check_namespace(&self.namespace).map_err(|e| cfg_err("namespace", e.to_string()))?;
        wire::check_node_name(&self.node).map_err(|e| cfg_err("node", e.to_string()))?;
        wire::check_node_name(&self.controller)
            .map_err(|e| cfg_err("controller", e.to_string()))?;
        if self.joints.is_empty() {
            return Err(cfg_err("joints", "no joints"));
        }
        if self.joints.len() > shri_ros2::cdr::MAX_SEQUENCE {
            return Err(cfg_err("joints", "more joints than a message may carry"));
        }
        for (i, j) in self.joints.iter().enumerate() {
            if j.is_empty() || self.joints[..i].contains(j) {
                return Err(cfg_err("joints", format!("'{j}' is empty or repeated")));
            }
        }
        Ok(())
    }

    /// `<namespace>/joint_states`.
    pub fn joint_states_topic(&self) -> String {
        wire::fully_qualified(&self.namespace, "joint_states").unwrap_or_default()
    }

    /// `<namespace>/<controller>/commands`.
    pub fn commands_topic(&self) -> String {
        wire::fully_qualified(&self.namespace, &format!("{}/commands", self.controller))
            .unwrap_or_default()
    }

    /// The node's and its endpoints' liveliness tokens; the GID of the
    /// publisher (entity 1).
    fn declare(
        &self,
        session: &zenoh::Session,
        publishes: &str,
        pub_type: &shri_ros2::msgs::MsgType,
        subscribes: &str,
        sub_type: &shri_ros2::msgs::MsgType,
    ) -> Result<(Vec<zenoh::liveliness::LivelinessToken>, [u8; 16]), Error> {
        let node = Node {
            domain: self.domain,
            zid: session.zid().to_string(),
            id: 0,
            namespace: self.namespace.clone(),
            name: self.node.clone(),
        };
        let mp = wire::endpoint_token(
            &node,
            1,
            Endpoint::Publisher,
            publishes,
            pub_type,
            wire::DEFAULT_QOS,
        );
        let ms = wire::endpoint_token(
            &node,
            2,
            Endpoint::Subscription,
            subscribes,
            sub_type,
            wire::DEFAULT_QOS,
        );
        let mut tokens = Vec::new();
        for t in [wire::node_token(&node), mp.clone(), ms] {
            tokens.push(
                session
                    .liveliness()
                    .declare_token(t)
                    .wait()
                    .map_err(zerr("declare ROS 2 liveliness token"))?,
            );
        }
        Ok((tokens, wire::gid(&mp)))
    }
}

/// A sample's attachment: the next sequence number of this publisher.
#[derive(Debug)]
struct Stamper {
    seq: i64,
    gid: [u8; 16],
}

impl Stamper {
    fn next(&mut self) -> [u8; wire::ATTACHMENT_LEN] {
        self.seq += 1;
        Attachment {
            seq: self.seq,
            timestamp_ns: wire::wall_ns(),
            gid: self.gid,
        }
        .encode()
    }
}

/// The plant's side of the ROS 2 wire.
struct PlantSide {
    cfg: Ros2Config,
    n: usize,
    buf: Vec<u8>,
    u: Vec<f64>,
    stamp: Stamper,
    /// Wall clock (ns since the epoch) at plant time 0.
    t0_ns: Option<i64>,
}

impl PlantWire for PlantSide {
    fn state_key(&self, _keys: &Keys) -> String {
        wire::topic_key(
            self.cfg.domain,
            &self.cfg.joint_states_topic(),
            &JOINT_STATE,
        )
    }
    fn command_key(&self, _keys: &Keys) -> String {
        wire::topic_key_with(
            self.cfg.domain,
            &self.cfg.commands_topic(),
            &FLOAT64_MULTI_ARRAY,
            "*",
        )
    }
    fn command_filter(&self) -> Option<fn(&str) -> bool> {
        Some(|k| wire::hash_accepted(k, &FLOAT64_MULTI_ARRAY))
    }
    fn declare(
        &mut self,
        session: &zenoh::Session,
    ) -> Result<Vec<zenoh::liveliness::LivelinessToken>, Error> {
        let (tokens, gid) = self.cfg.declare(
            session,
            &self.cfg.joint_states_topic(),
            &JOINT_STATE,
            &self.cfg.commands_topic(),
            &FLOAT64_MULTI_ARRAY,
        )?;
        self.stamp.gid = gid;
        Ok(tokens)
    }
    fn put_state<B: Backend>(
        &mut self,
        p: &zenoh::pubsub::Publisher<'_>,
        core: &mut PlantCore<B>,
    ) -> Result<(), Error> {
        core.state_message()?;
        let t = core.time();
        let t0 = *self
            .t0_ns
            .get_or_insert_with(|| wire::wall_ns() - (t * 1e9) as i64);
        let y = core.measurement();
        JointState {
            stamp: Time::from_nanos(t0 + (t * 1e9).round() as i64),
            frame_id: "",
            name: &self.cfg.joints,
            position: &y[..self.n],
            velocity: &y[self.n..2 * self.n],
            effort: core.held_input(),
        }
        .encode(&mut self.buf);
        p.put(&self.buf[..])
            .attachment(&self.stamp.next()[..])
            .wait()
            .map_err(zerr("put joint_states"))
    }
    fn on_command<B: Backend>(
        &mut self,
        core: &mut PlantCore<B>,
        bytes: &[u8],
        at: Instant,
    ) -> CommandOutcome {
        // the receive ring keeps a message's first MAX_MESSAGE + 1 bytes:
        // a longer one is oversized, not a command
        let decoded = if bytes.len() > msg::MAX_MESSAGE {
            Err(CdrError::Oversized {
                len: bytes.len(),
                max: msg::MAX_MESSAGE,
            })
        } else {
            decode_float64_array_into(bytes, |_| {}, &mut self.u)
        };
        match decoded {
            Ok(_) => core.on_input(&self.u, at),
            Err(e) => {
                core.reject_undecodable(matches!(
                    e,
                    CdrError::Length { .. } | CdrError::Oversized { .. } | CdrError::TooLong { .. }
                ));
                CommandOutcome::Rejected(crate::plant::Rejection::Message(
                    msg::MsgError::Malformed {
                        what: "ROS 2 Float64MultiArray",
                        reason: e.to_string(),
                    },
                ))
            }
        }
    }
}

/// Serves `core` as a ros2_control robot on the ROS 2 wire (see the
/// [module docs](self)), real time only; its status on `keys`' status key.
///
/// # Errors
/// [`Error::Config`]: an invalid `ros`, lockstep, a plant whose
/// measurement is not `[q; q̇]` of `ros.joints` or whose input is not one
/// effort per joint; then as [`crate::run_plant`].
pub fn run_plant<B: Backend>(
    session: &zenoh::Session,
    keys: &Keys,
    ros: &Ros2Config,
    core: &mut PlantCore<B>,
    stop: Option<crate::StopFlag>,
) -> Result<PlantReport, Error> {
    ros.validate()?;
    if core.config().mode == LoopMode::Lockstep {
        return Err(cfg_err(
            "mode",
            "the ROS 2 wire runs in real time (ROS 2 messages carry no step to lock to)",
        ));
    }
    let n = ros.joints.len();
    let (ny, nu) = (core.measurement().len(), core.held_input().len());
    if ny != 2 * n || nu != n {
        return Err(cfg_err(
            "joints",
            format!(
                "{n} joints need a measurement [q; q̇] of {} and {n} efforts; the plant has {ny} and {nu}",
                2 * n
            ),
        ));
    }
    let side = PlantSide {
        cfg: ros.clone(),
        n,
        buf: Vec::with_capacity(256 + 40 * n),
        u: vec![0.0; n],
        stamp: Stamper {
            seq: 0,
            gid: [0; 16],
        },
        t0_ns: None,
    };
    tracing::info!(
        joint_states = %side.state_key(keys),
        commands = %side.command_key(keys),
        "plant node on the ROS 2 wire"
    );
    run_plant_on(session, keys, core, stop, side)
}

/// The controller's side of the ROS 2 wire: `JointState` → the state
/// message the core reads.
struct StatesIn {
    /// Per scenario joint, its index in the messages (from the first).
    map: Vec<usize>,
    joints: Vec<String>,
    y: Vec<f64>,
    telemetry: Vec<f64>,
    /// The state message ([`msg::MAX_MESSAGE`] bytes) and its length (0:
    /// rejected).
    buf: Vec<u8>,
    len: usize,
    seq: u64,
    period: f64,
    duration: f64,
    /// The first sample: its stamp (ns; 0: the robot does not stamp, its
    /// arrival times are used) and its arrival.
    first: Option<(i64, Instant)>,
    last_step: Option<u64>,
    warned: bool,
    /// The robot's states carry Humble's `TypeHashNotSupported`.
    humble: Arc<AtomicBool>,
}

/// Why a `JointState` is not a state of this run.
#[derive(Debug, Clone, PartialEq)]
enum Unusable {
    /// The bytes are not a `JointState`.
    Cdr(CdrError),
    /// Position or velocity is empty.
    NoPositionOrVelocity,
    /// One of the scenario's joints is missing.
    MissingJoint,
    /// A position or velocity is NaN or infinite.
    NonFinite,
}

impl std::fmt::Display for Unusable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Cdr(e) => write!(f, "{e}"),
            Self::NoPositionOrVelocity => f.write_str("no position or no velocity"),
            Self::MissingJoint => f.write_str("a joint of the scenario is missing"),
            Self::NonFinite => f.write_str("a position or velocity is not finite"),
        }
    }
}

impl StatesIn {
    /// Reads `bytes` into the state message; `Ok(false)`: a valid sample
    /// that is not after the last step (skipped).
    fn read(&mut self, bytes: &[u8]) -> Result<bool, Unusable> {
        let js = JointStateView::parse(bytes).map_err(Unusable::Cdr)?;
        let [p, v, _] = js.has();
        if !(p && v) {
            return Err(Unusable::NoPositionOrVelocity);
        }
        // the mapping from the first message, checked on every one
        let ok = self.map.len() == self.joints.len()
            && self
                .map
                .iter()
                .zip(&self.joints)
                .all(|(&i, j)| js.names().nth(i) == Some(j.as_str()));
        if !ok {
            self.map.clear();
            for j in &self.joints {
                let i = js
                    .names()
                    .position(|n| n == j)
                    .ok_or(Unusable::MissingJoint)?;
                self.map.push(i);
            }
        }
        let n = self.joints.len();
        for (k, &i) in self.map.iter().enumerate() {
            self.y[k] = js.position(i).unwrap_or(f64::NAN);
            self.y[n + k] = js.velocity(i).unwrap_or(f64::NAN);
        }
        if !self.y.iter().all(|v| v.is_finite()) {
            return Err(Unusable::NonFinite);
        }
        let stamp = js.stamp.as_nanos();
        let (t0, wall0) = *self.first.get_or_insert_with(|| (stamp, Instant::now()));
        // the robot's time from its first sample; one that does not stamp
        // (0): the arrival times
        let t = if t0 != 0 {
            (stamp - t0) as f64 * 1e-9
        } else {
            wall0.elapsed().as_secs_f64()
        };
        let step = (t / self.period).round();
        // before the first sample (a clock stepped back), or no newer step
        if step.is_nan() || step < 0.0 || self.last_step.is_some_and(|k| step as u64 <= k) {
            return Ok(false);
        }
        let step = step as u64;
        self.last_step = Some(step);
        let flags = if t + 0.5 * self.period >= self.duration {
            FLAG_FINAL
        } else {
            0
        };
        self.seq += 1;
        self.telemetry.copy_from_slice(&self.y);
        let h = Header::new(
            Kind::State,
            self.seq,
            step,
            0,
            step as f64 * self.period,
            flags,
        );
        self.len = msg::encode_state(&h, &self.y, &self.telemetry, &mut self.buf)
            .map_err(|_| Unusable::NonFinite)?;
        Ok(true)
    }
}

impl StateIn for StatesIn {
    fn translate(&mut self, sample: &zenoh::sample::Sample) -> Translated<'_> {
        let key = sample.key_expr().as_str();
        if !wire::hash_accepted(key, &JOINT_STATE) {
            return Translated::Ignore;
        }
        // a Humble robot: its subscribers match Humble's key only
        if key.ends_with(shri_ros2::hashes::HUMBLE_NO_HASH)
            && !self.humble.swap(true, Ordering::Relaxed)
        {
            tracing::info!(
                "controller: the robot is ROS 2 Humble (no type hashes): commands on Humble's key"
            );
        }
        match self.read(&sample.payload().to_bytes()) {
            Ok(true) => Translated::State(&self.buf[..self.len]),
            Ok(false) => Translated::Skip,
            Err(why) => {
                if !self.warned {
                    self.warned = true;
                    tracing::warn!(
                        "controller: a ROS 2 joint_states rejected (logged once): {why}"
                    );
                }
                Translated::Reject
            }
        }
    }
}

/// The controller's commands on the ROS 2 wire: the core's command →
/// `Float64MultiArray` (a refusal: zero effort).
struct CommandsOut {
    inner: Arc<Mutex<CommandsInner>>,
}

struct CommandsInner {
    publisher: zenoh::pubsub::Publisher<'static>,
    /// On Humble's key (`TypeHashNotSupported`), for a Humble robot.
    humble_publisher: zenoh::pubsub::Publisher<'static>,
    humble: Arc<AtomicBool>,
    u: Vec<f64>,
    buf: Vec<u8>,
    stamp: Stamper,
}

impl CommandsInner {
    fn put_efforts(&mut self, zero: bool) -> Result<(), Error> {
        if zero {
            self.u.fill(0.0);
        }
        let n = u32::try_from(self.u.len()).unwrap_or(u32::MAX);
        encode_float64_array(
            &mut self.buf,
            &[MultiArrayDimension {
                label: "joints",
                size: n,
                stride: n,
            }],
            0,
            &self.u,
        );
        let p = if self.humble.load(Ordering::Relaxed) {
            &self.humble_publisher
        } else {
            &self.publisher
        };
        p.put(&self.buf[..])
            .attachment(&self.stamp.next()[..])
            .wait()
            .map_err(zerr("put ROS 2 command"))
    }
}

impl CommandSink for CommandsOut {
    fn put(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let mut c = self.inner.lock().unwrap_or_else(PoisonError::into_inner);
        let h = msg::decode_command(bytes, &mut c.u)?;
        c.put_efforts(h.flags & FLAG_REFUSE != 0)
    }
}

/// Runs `core` against a ros2_control robot on the ROS 2 wire (see the
/// [module docs](self)) until `duration` of the robot's time, `stop`, a
/// refusal or the robot lost; then publishes zero effort once. The core
/// must have been built for a measurement `[q; q̇]` of `ros.joints` and
/// telemetry of the same size (the ROS robot's state is its
/// measurement).
///
/// # Errors
/// [`Error::Config`] for an invalid `ros` or sizes, then as
/// [`crate::run_controller`] (the plant's liveliness is its first
/// `joint_states`).
#[allow(clippy::too_many_arguments)]
pub fn run_controller<C, R>(
    session: &zenoh::Session,
    keys: &Keys,
    ros: &Ros2Config,
    core: ControllerCore<C, R>,
    duration: f64,
    opts: ControllerOptions,
    stop: Option<crate::StopFlag>,
    record: &mut dyn FnMut(&Row<'_>),
    drop_command: Option<DropHook>,
) -> (ControllerCore<C, R>, Result<ControllerReport, Error>)
where
    C: Controller + Send + 'static,
    R: ReferenceSource + Send + 'static,
{
    if let Err(e) = ros.validate() {
        return (core, Err(e));
    }
    let n = ros.joints.len();
    if core.controller().n_outputs() != n {
        let e = cfg_err(
            "joints",
            format!(
                "{n} joints, but the controller gives {} efforts",
                core.controller().n_outputs()
            ),
        );
        return (core, Err(e));
    }
    let (tokens, gid) = match ros.declare(
        session,
        &ros.commands_topic(),
        &FLOAT64_MULTI_ARRAY,
        &ros.joint_states_topic(),
        &JOINT_STATE,
    ) {
        Ok(t) => t,
        Err(e) => return (core, Err(e)),
    };
    let cmd_key = wire::topic_key(ros.domain, &ros.commands_topic(), &FLOAT64_MULTI_ARRAY);
    let humble_key = wire::topic_key_with(
        ros.domain,
        &ros.commands_topic(),
        &FLOAT64_MULTI_ARRAY,
        shri_ros2::hashes::HUMBLE_NO_HASH,
    );
    let (publisher, humble_publisher) = match command_publisher(session, cmd_key.clone(), false)
        .and_then(|p| Ok((p, command_publisher(session, humble_key, false)?)))
    {
        Ok(p) => p,
        Err(e) => return (core, Err(e)),
    };
    let humble = Arc::new(AtomicBool::new(false));
    let inner = Arc::new(Mutex::new(CommandsInner {
        publisher,
        humble_publisher,
        humble: humble.clone(),
        u: vec![0.0; n],
        buf: Vec::with_capacity(128 + 8 * n),
        stamp: Stamper { seq: 0, gid },
    }));
    let states = StatesIn {
        map: Vec::with_capacity(n),
        joints: ros.joints.clone(),
        y: vec![0.0; 2 * n],
        telemetry: vec![0.0; 2 * n],
        buf: vec![0; msg::MAX_MESSAGE],
        len: 0,
        seq: 0,
        period: core.period(),
        duration,
        first: None,
        last_step: None,
        warned: false,
        humble,
    };
    let state_key = wire::topic_key_with(ros.domain, &ros.joint_states_topic(), &JOINT_STATE, "*");
    tracing::info!(joint_states = %state_key, commands = %cmd_key, "controller node on the ROS 2 wire");
    let out = run_controller_on(
        session,
        keys,
        core,
        opts,
        stop,
        record,
        drop_command,
        Wire {
            state_key,
            sink: CommandsOut {
                inner: inner.clone(),
            },
            state_in: Some(Box::new(states)),
        },
    );
    // a forward-command controller holds the last command: zero it
    let zeroed = inner
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .put_efforts(true);
    if let Err(e) = zeroed {
        tracing::error!("controller: the final zero effort was not sent: {e}");
    } else {
        tracing::info!("controller: zero effort sent to {}", ros.commands_topic());
    }
    drop(tokens);
    out
}
