//! Configuration: key expressions, sessions (endpoints, authentication,
//! access control), the loop (lockstep or real time, period) and the
//! watchdog with its safe action. Every `*Config` is serde-deserialisable
//! and checked by `validate` with an [`Error::Config`] naming the field.

use std::path::PathBuf;
use std::time::Duration;

use serde::Deserialize;

use crate::Error;

fn config_err(field: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::Config(shri_core::ConfigError::new(field, reason))
}

/// The key expressions of one rig, under a prefix:
/// `<prefix>/<rig>/state`, `…/command`, `…/status`, `…/arm`, and the
/// liveliness tokens `…/alive/plant`, `…/alive/controller`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Keys {
    base: String,
}

impl Keys {
    /// Keys under `prefix/rig` (default prefix `shri`).
    ///
    /// # Errors
    /// [`Error::Config`] for an empty chunk or one with a zenoh wildcard or
    /// reserved character (`* $ # ? @` or whitespace).
    pub fn new(prefix: &str, rig: &str) -> Result<Self, Error> {
        for (field, v) in [("prefix", prefix), ("rig", rig)] {
            if v.is_empty() || v.starts_with('/') || v.ends_with('/') {
                return Err(config_err(field, format!("'{v}' must be a non-empty key")));
            }
            for chunk in v.split('/') {
                if chunk.is_empty()
                    || chunk
                        .chars()
                        .any(|c| matches!(c, '*' | '$' | '#' | '?' | '@') || c.is_whitespace())
                {
                    return Err(config_err(
                        field,
                        format!("'{v}': chunk '{chunk}' is empty or has a reserved character"),
                    ));
                }
            }
        }
        Ok(Self {
            base: format!("{prefix}/{rig}"),
        })
    }

    /// `<prefix>/<rig>`.
    pub fn base(&self) -> &str {
        &self.base
    }
    /// Plant → controller measurements.
    pub fn state(&self) -> String {
        format!("{}/state", self.base)
    }
    /// Controller → plant commands.
    pub fn command(&self) -> String {
        format!("{}/command", self.base)
    }
    /// The plant node's status.
    pub fn status(&self) -> String {
        format!("{}/status", self.base)
    }
    /// Re-arm requests.
    pub fn arm(&self) -> String {
        format!("{}/arm", self.base)
    }
    /// The plant node's liveliness token.
    pub fn alive_plant(&self) -> String {
        format!("{}/alive/plant", self.base)
    }
    /// The controller node's liveliness token.
    pub fn alive_controller(&self) -> String {
        format!("{}/alive/controller", self.base)
    }
}

/// A user and password for zenoh's user/password authentication.
#[derive(Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Credentials {
    /// User name.
    pub user: String,
    /// Password.
    pub password: String,
}

impl std::fmt::Debug for Credentials {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Credentials")
            .field("user", &self.user)
            .field("password", &"…")
            .finish()
    }
}

/// One zenoh session: peer mode, multicast and gossip scouting off, the
/// endpoints given, optionally user/password authentication and, on the
/// plant, access control.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionConfig {
    /// Endpoints to listen on, e.g. `tcp/127.0.0.1:7447`.
    #[serde(default)]
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    #[serde(default)]
    pub connect: Vec<String>,
    /// This node's credentials (sent when it opens a transport).
    #[serde(default)]
    pub credentials: Option<Credentials>,
    /// A `user:password` file per line: the peers this node accepts. With
    /// it, a peer that does not authenticate opens no transport to us.
    #[serde(default)]
    pub dictionary_file: Option<PathBuf>,
    /// Access control on this node: only these users may put on
    /// `…/command` and `…/arm`; everything else stays allowed for
    /// everyone. Needs `dictionary_file` (users are known by their
    /// authentication).
    #[serde(default)]
    pub authorised_users: Option<Vec<String>>,
    /// A zenoh **client** of the router at `connect` instead of a peer
    /// (how a process outside ROS attaches to `rmw_zenohd`, which relays
    /// to and from clients but not between foreign peers); no `listen`.
    #[serde(default)]
    pub client: bool,
}

fn json_str(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn json_list(v: &[String]) -> String {
    let items: Vec<String> = v.iter().map(|s| json_str(s)).collect();
    format!("[{}]", items.join(","))
}

impl SessionConfig {
    /// A peer listening on `endpoint` (the plant side).
    pub fn listen_on(endpoint: impl Into<String>) -> Self {
        Self {
            listen: vec![endpoint.into()],
            ..Self::default()
        }
    }

    /// A peer connecting to `endpoint` (the controller side).
    pub fn connect_to(endpoint: impl Into<String>) -> Self {
        Self {
            connect: vec![endpoint.into()],
            ..Self::default()
        }
    }

    /// A client of the zenoh router at `endpoint` (e.g. `rmw_zenohd` on
    /// a ROS 2 host, `tcp/127.0.0.1:7447`).
    pub fn client_of(endpoint: impl Into<String>) -> Self {
        Self {
            connect: vec![endpoint.into()],
            client: true,
            ..Self::default()
        }
    }

    /// Checks the fields.
    ///
    /// # Errors
    /// [`Error::Config`]: no endpoint at all, an empty user or password,
    /// `authorised_users` without `dictionary_file` or empty, a client
    /// with no router or with listen endpoints.
    pub fn validate(&self) -> Result<(), Error> {
        if self.client && (self.connect.is_empty() || !self.listen.is_empty()) {
            return Err(config_err(
                "client",
                "a client connects to a router (connect) and listens on nothing",
            ));
        }
        if self.listen.is_empty() && self.connect.is_empty() {
            return Err(config_err(
                "listen/connect",
                "multicast scouting is off: give at least one endpoint",
            ));
        }
        if let Some(c) = &self.credentials
            && (c.user.is_empty() || c.password.is_empty())
        {
            return Err(config_err(
                "credentials",
                "user and password must be non-empty",
            ));
        }
        if let Some(users) = &self.authorised_users {
            if self.dictionary_file.is_none() {
                return Err(config_err(
                    "authorised_users",
                    "needs dictionary_file: users are known only through authentication",
                ));
            }
            if users.is_empty() || users.iter().any(String::is_empty) {
                return Err(config_err(
                    "authorised_users",
                    "must list non-empty user names",
                ));
            }
        }
        Ok(())
    }

    /// The zenoh configuration for this session on `keys`.
    ///
    /// # Errors
    /// [`Error::Config`] from [`validate`](Self::validate), or naming the
    /// key zenoh refused (e.g. a malformed endpoint).
    pub fn to_zenoh(&self, keys: &Keys) -> Result<zenoh::Config, Error> {
        self.validate()?;
        let mut c = zenoh::Config::default();
        let mut set = |key: &str, value: String| {
            c.insert_json5(key, &value)
                .map_err(|e| config_err(key, format!("{value}: {e}")))
        };
        set(
            "mode",
            json_str(if self.client { "client" } else { "peer" }),
        )?;
        set("scouting/multicast/enabled", "false".into())?;
        set("scouting/gossip/enabled", "false".into())?;
        set("listen/endpoints", json_list(&self.listen))?;
        set("connect/endpoints", json_list(&self.connect))?;
        // states and commands (RealTime priority, express: one batch
        // each) queue behind a stalled transmit task instead of waiting
        // 1 ms in `put` and then being dropped: zenoh's default of 2
        // batches lost 0.06-0.14 % of the states and commands of a 60 s
        // two-process run at 1 kHz here, 16 (zenoh's maximum) none
        set(
            "transport/link/tx/queue/size/real_time",
            REAL_TIME_QUEUE_BATCHES.to_string(),
        )?;
        if let Some(cr) = &self.credentials {
            set("transport/auth/usrpwd/user", json_str(&cr.user))?;
            set("transport/auth/usrpwd/password", json_str(&cr.password))?;
        }
        if let Some(d) = &self.dictionary_file {
            set(
                "transport/auth/usrpwd/dictionary_file",
                json_str(&d.to_string_lossy()),
            )?;
        }
        if let Some(users) = &self.authorised_users {
            set("access_control", acl_json(keys, users))?;
        }
        Ok(c)
    }
}

/// Batches in the transmit queue of the RealTime priority (zenoh's
/// `transport/link/tx/queue/size/real_time`, 1–16, default 2; allocated
/// lazily, one batch per queued express message).
pub const REAL_TIME_QUEUE_BATCHES: usize = 16;

/// Default deny; everyone may do everything except put/delete on the
/// command and arm keys, which only `users` may (zenoh: a subject's deny
/// rule wins over its own allow rules; any subject that allows, allows).
fn acl_json(keys: &Keys, users: &[String]) -> String {
    let guarded = json_list(&[keys.command(), keys.arm()]);
    let all_messages = r#"["put","delete","declare_subscriber","query","reply","declare_queryable","liveliness_token","liveliness_query","declare_liveliness_subscriber"]"#;
    format!(
        r#"{{
  enabled: true,
  default_permission: "deny",
  rules: [
    {{ id: "everything", permission: "allow", flows: ["ingress", "egress"], messages: {all_messages}, key_exprs: ["**"] }},
    {{ id: "no-commands", permission: "deny", flows: ["ingress"], messages: ["put", "delete"], key_exprs: {guarded} }},
  ],
  subjects: [
    {{ id: "anyone" }},
    {{ id: "commanders", usernames: {users} }},
  ],
  policies: [
    {{ id: "others", rules: ["everything", "no-commands"], subjects: ["anyone"] }},
    {{ id: "controllers", rules: ["everything"], subjects: ["commanders"] }},
  ],
}}"#,
        users = json_list(users)
    )
}

/// How the plant and controller advance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LoopMode {
    /// The plant advances exactly one period per command: a deterministic
    /// remote simulation (simulated plants only).
    Lockstep,
    /// The plant runs at its own rate against the wall clock and holds the
    /// latest valid command; the controller must keep up.
    RealTime,
}

/// What the plant applies when it has no valid command.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SafeAction {
    /// `u = 0` (zero torque, or zero voltage on a motor).
    Zero,
    /// Hold with damping: `u_i = −gains_i · y[velocity_offset + i]`.
    Damping {
        /// Where the velocities start in the measurement `y`.
        velocity_offset: usize,
        /// Damping per input (≥ 0).
        gains: Vec<f64>,
    },
    /// A braking profile: from the last applied command linearly down to
    /// zero over `ramp` seconds, then zero.
    Brake {
        /// Ramp duration (s, > 0).
        ramp: f64,
    },
}

impl SafeAction {
    /// Checks the action against the plant's sizes.
    ///
    /// # Errors
    /// [`Error::Config`] naming the field.
    pub fn validate(&self, n_outputs: usize, n_inputs: usize) -> Result<(), Error> {
        match self {
            SafeAction::Zero => Ok(()),
            SafeAction::Damping {
                velocity_offset,
                gains,
            } => {
                if gains.len() != n_inputs {
                    return Err(config_err(
                        "safe_action.gains",
                        format!("{} gains for {n_inputs} inputs", gains.len()),
                    ));
                }
                if let Some(i) = gains.iter().position(|g| !(g.is_finite() && *g >= 0.0)) {
                    return Err(config_err(
                        format!("safe_action.gains[{i}]"),
                        "must be finite and non-negative",
                    ));
                }
                if velocity_offset + n_inputs > n_outputs {
                    return Err(config_err(
                        "safe_action.velocity_offset",
                        format!(
                            "{velocity_offset} + {n_inputs} velocities exceed the {n_outputs} outputs"
                        ),
                    ));
                }
                Ok(())
            }
            SafeAction::Brake { ramp } => {
                if ramp.is_finite() && *ramp > 0.0 {
                    Ok(())
                } else {
                    Err(config_err(
                        "safe_action.ramp",
                        format!("{ramp} must be > 0"),
                    ))
                }
            }
        }
    }

    /// The safe input at `elapsed` seconds after the fault, from the
    /// measurement `y` and the command applied before it.
    pub fn input(&self, elapsed: f64, y: &[f64], before: &[f64], u: &mut [f64]) {
        match self {
            SafeAction::Zero => u.fill(0.0),
            SafeAction::Damping {
                velocity_offset,
                gains,
            } => {
                for (i, (ui, g)) in u.iter_mut().zip(gains).enumerate() {
                    *ui = -g * y[velocity_offset + i];
                }
            }
            SafeAction::Brake { ramp } => {
                let s = (1.0 - elapsed / ramp).clamp(0.0, 1.0);
                for (ui, b) in u.iter_mut().zip(before) {
                    *ui = s * b;
                }
            }
        }
    }
}

/// The shortest default watchdog deadline in real time (s): see
/// [`PlantConfig::deadline`].
pub const DEFAULT_HOLD: f64 = 0.010;

/// The plant node's loop.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    /// Lockstep or real time.
    pub mode: LoopMode,
    /// The control period `T` (s): one command per period.
    pub period: f64,
    /// RK4 steps per period for a simulated plant (≥ 1).
    pub substeps: usize,
    /// Run length (s); the last sample is at `⌈duration/T⌉ T`. `None`: until stopped.
    #[serde(default)]
    pub duration: Option<f64>,
    /// The watchdog deadline (s): the longest wall time without a valid
    /// command before the safe action — the hold policy: a late command's
    /// period keeps the last command for at most this long, then the safe
    /// action latches. Default in real time: [`DEFAULT_HOLD`] (10 ms) or
    /// two periods, whichever is longer — 10 periods at 1 kHz, where this
    /// machine's raw zenoh round trip between two processes has a p99.9 of
    /// 1.6–4.5 ms (issue 18), so a two-period deadline faults on the
    /// transport's own tail; 40 ms at 50 Hz. One second in lockstep, whose
    /// simulated period has no wall-clock meaning. A two-period deadline
    /// stays available by setting it.
    #[serde(default)]
    pub deadline: Option<f64>,
    /// The safe action.
    pub safe_action: SafeAction,
    /// Real time: a command answering a state more than this many periods
    /// old is stale (default 2).
    #[serde(default)]
    pub max_age: Option<u64>,
    /// Lockstep: publish the state again after this long without its
    /// command (s; default 0.005). The watchdog still fires at `deadline`.
    #[serde(default)]
    pub retry: Option<f64>,
    /// How long a faulted node waits for a re-arm before giving up (s;
    /// `None`: forever).
    #[serde(default)]
    pub rearm_timeout: Option<f64>,
    /// Real time: after a watchdog fault, re-arm by itself once this many
    /// consecutive periods were answered in time (each state's command in
    /// before the next tick), counted in
    /// [`PlantCore::auto_rearms`](crate::PlantCore::auto_rearms) and
    /// reported on the status key as a re-arm. Its faulted states carry
    /// [`FLAG_REARMING`](crate::msg::FLAG_REARMING), so that a controller
    /// waiting for the re-arm keeps answering (its state frozen). A
    /// refusal or a plant failure still needs an explicit re-arm. `None`
    /// (the default): only an explicit re-arm (`shri plant arm`).
    #[serde(default)]
    pub auto_rearm: Option<u32>,
}

/// The most consecutive good periods [`PlantConfig::auto_rearm`] may ask for.
pub const MAX_AUTO_REARM: u32 = 1_000_000;

impl PlantConfig {
    /// A configuration with the defaults: zero torque, a deadline of
    /// max(10 ms, two periods) (real time) or one second (lockstep), no
    /// duration.
    pub fn new(mode: LoopMode, period: f64, substeps: usize) -> Self {
        Self {
            mode,
            period,
            substeps,
            duration: None,
            deadline: None,
            safe_action: SafeAction::Zero,
            max_age: None,
            retry: None,
            rearm_timeout: None,
            auto_rearm: None,
        }
    }

    /// The deadline in effect.
    pub fn deadline(&self) -> Duration {
        let d = self.deadline.unwrap_or(match self.mode {
            LoopMode::Lockstep => 1.0,
            LoopMode::RealTime => (2.0 * self.period).max(DEFAULT_HOLD),
        });
        Duration::from_secs_f64(d)
    }

    /// The number of periods of the run (`None`: unbounded).
    pub fn n_periods(&self) -> Option<u64> {
        self.duration
            .map(|d| (d / self.period - 1e-9).ceil().max(1.0) as u64)
    }

    /// Checks the fields.
    ///
    /// # Errors
    /// [`Error::Config`] naming the field.
    pub fn validate(&self, n_outputs: usize, n_inputs: usize) -> Result<(), Error> {
        let pos = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(config_err(
                    field,
                    format!("{v} must be positive and finite"),
                ))
            }
        };
        pos("period", self.period)?;
        if self.substeps == 0 {
            return Err(config_err("substeps", "must be at least 1"));
        }
        if let Some(d) = self.duration {
            pos("duration", d)?;
        }
        if let Some(d) = self.deadline {
            pos("deadline", d)?;
        }
        if let Some(d) = self.retry {
            pos("retry", d)?;
        }
        if let Some(d) = self.rearm_timeout {
            pos("rearm_timeout", d)?;
        }
        match (self.auto_rearm, self.mode) {
            (Some(0), _) => return Err(config_err("auto_rearm", "must be at least 1 period")),
            (Some(m), _) if m > MAX_AUTO_REARM => {
                return Err(config_err(
                    "auto_rearm",
                    format!("{m} periods exceed the limit {MAX_AUTO_REARM}"),
                ));
            }
            (Some(_), LoopMode::Lockstep) => {
                return Err(config_err(
                    "auto_rearm",
                    "is for real time (a lockstep plant waits for its command)",
                ));
            }
            _ => {}
        }
        if self.max_age == Some(0) {
            return Err(config_err("max_age", "must be at least 1 period"));
        }
        self.safe_action.validate(n_outputs, n_inputs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_refuse_wildcards_and_empty_chunks() {
        assert!(Keys::new("shri", "rig1").is_ok());
        assert!(Keys::new("shri", "lab/rig1").is_ok());
        for bad in ["", "a//b", "a/*", "r$", "/a", "a b"] {
            assert!(Keys::new("shri", bad).is_err(), "{bad}");
        }
        assert_eq!(Keys::new("p", "r").unwrap().command(), "p/r/command");
    }

    #[test]
    fn session_configs_are_checked_and_accepted_by_zenoh() {
        let keys = Keys::new("shri", "r").unwrap();
        assert!(SessionConfig::default().validate().is_err());
        let mut s = SessionConfig::listen_on("tcp/127.0.0.1:7447");
        s.authorised_users = Some(vec!["ctl".into()]);
        assert!(s.validate().is_err()); // no dictionary
        s.dictionary_file = Some("/nonexistent-but-only-read-at-open".into());
        s.credentials = Some(Credentials {
            user: "plant".into(),
            password: "pw".into(),
        });
        let c = s
            .to_zenoh(&keys)
            .expect("zenoh accepts the ACL and auth keys");
        // the real-time queue zenoh would otherwise drop states from
        assert_eq!(
            c.get_json("transport/link/tx/queue/size/real_time")
                .unwrap(),
            REAL_TIME_QUEUE_BATCHES.to_string()
        );
        let bad = SessionConfig::listen_on("not-an-endpoint");
        assert!(matches!(bad.to_zenoh(&keys), Err(Error::Config(_))));
    }

    #[test]
    fn safe_actions() {
        let mut u = [9.0; 2];
        SafeAction::Zero.input(0.0, &[], &[], &mut u);
        assert_eq!(u, [0.0, 0.0]);
        let d = SafeAction::Damping {
            velocity_offset: 2,
            gains: vec![2.0, 3.0],
        };
        d.validate(4, 2).unwrap();
        assert!(d.validate(3, 2).is_err());
        d.input(0.0, &[0.0, 0.0, 1.0, -1.0], &[], &mut u);
        assert_eq!(u, [-2.0, 3.0]);
        let b = SafeAction::Brake { ramp: 0.1 };
        b.input(0.05, &[], &[4.0, -2.0], &mut u);
        assert!((u[0] - 2.0).abs() < 1e-12 && (u[1] + 1.0).abs() < 1e-12);
        b.input(0.2, &[], &[4.0, -2.0], &mut u);
        assert_eq!(u, [0.0, 0.0]);
        assert!(SafeAction::Brake { ramp: 0.0 }.validate(1, 1).is_err());
    }
}
