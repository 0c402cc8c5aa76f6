//! The transport-free plant node, [`PlantCore`]: command validation,
//! ordering and staleness, the watchdog and the safe action, holding the
//! input, and the state and status messages.

use std::time::{Duration, Instant};

use super::Backend;
use crate::config::{LoopMode, PlantConfig};
use crate::error::Error;
use crate::msg::{
    self, Counters, FLAG_FAULTED, FLAG_FINAL, FLAG_REARMING, FLAG_REFUSE, FaultInfo, FaultKind,
    Header, Kind, MAX_MESSAGE, MsgError, NodeState, Status,
};
use crate::rt::Histogram;

/// What [`PlantCore::on_command`] did with a message.
#[derive(Debug, Clone, PartialEq)]
pub enum CommandOutcome {
    /// Valid and latched (it will be held).
    Applied,
    /// Valid, but the node is faulted: ignored until re-armed.
    Ignored,
    /// The controller refused; the node faulted and applies the safe action
    /// (a refusal to a node already faulted is [`Ignored`](Self::Ignored),
    /// counted in the refusals).
    Refused,
    /// Rejected (counted).
    Rejected(Rejection),
}

/// Why a command was rejected.
#[derive(Debug, Clone, PartialEq)]
pub enum Rejection {
    /// The bytes failed to decode.
    Message(MsgError),
    /// `seq` not above the last accepted command's.
    OutOfOrder {
        /// Its seq.
        seq: u64,
        /// The last accepted.
        last: u64,
    },
    /// It answers a state that is no longer current.
    Stale {
        /// The state it answers.
        answers: u64,
        /// The last state published.
        current: u64,
    },
}

/// The plant node without its transport: feed it messages and wall-clock
/// instants, it says what to publish. Used by [`run_plant`] and directly by
/// tests.
///
/// [`run_plant`]: super::run_plant
#[derive(Debug)]
pub struct PlantCore<B: Backend> {
    backend: B,
    pub(super) cfg: PlantConfig,
    deadline: Duration,
    pub(super) retry: Duration,
    max_age: u64,
    n_periods: Option<u64>,
    pub(super) step: u64,
    pub(super) t: f64,
    /// Simulated time the backend has been held to (real time).
    t_held: f64,
    state_seq: u64,
    status_seq: u64,
    last_cmd_seq: Option<u64>,
    y: Vec<f64>,
    telemetry: Vec<f64>,
    u_cmd: Vec<f64>,
    u_before: Vec<f64>,
    u_hold: Vec<f64>,
    u_rx: Vec<f64>,
    pub(super) node: NodeState,
    pub(super) fault: Option<FaultInfo>,
    fault_t: f64,
    pub(super) counters: Counters,
    last_valid: Option<Instant>,
    /// Bit `i`: the state of step `step − i` has been answered.
    answered: u64,
    /// When each of the last [`PUBLISHED`] states was encoded (ns since
    /// `epoch`), by `seq % PUBLISHED`.
    published_ns: [u64; PUBLISHED],
    epoch: Instant,
    timing: LoopTiming,
    /// Consecutive periods answered in time while faulted (auto re-arm).
    good_streak: u32,
    /// When the newest command received while faulted arrived (it becomes
    /// the applied one at an automatic re-arm).
    fresh_at: Option<Instant>,
    auto_rearms: u64,
    buf: Box<[u8; MAX_MESSAGE]>,
}

/// How many publication instants the plant keeps, for the round trips
/// (a command answering an older state is stale anyway).
const PUBLISHED: usize = 64;

/// The plant loop's timing from its first applied command on
/// ([`PlantCore::timing`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LoopTiming {
    /// State→command round trip as the plant sees it: from encoding a
    /// state to receiving the valid command that answers it.
    pub round_trip: Histogram,
    /// How late each real-time tick started after its nominal instant
    /// `start + kT`.
    pub tick_lateness: Histogram,
}

impl<B: Backend> PlantCore<B> {
    /// Checks the configuration against the backend and allocates every buffer.
    ///
    /// # Errors
    /// [`Error::Config`] naming the field (lockstep on hardware included).
    pub fn new(backend: B, cfg: PlantConfig) -> Result<Self, Error> {
        let (ny, nu, nt) = (
            backend.n_outputs(),
            backend.n_inputs(),
            backend.n_telemetry(),
        );
        cfg.validate(ny, nu)?;
        for (what, n) in [("y", ny), ("u", nu), ("telemetry", nt)] {
            if n > msg::MAX_SIGNALS {
                return Err(Error::Config(shri_core::ConfigError::new(
                    what,
                    format!("{n} entries exceed the message limit {}", msg::MAX_SIGNALS),
                )));
            }
        }
        if cfg.mode == LoopMode::Lockstep && !backend.simulated() {
            return Err(Error::Config(shri_core::ConfigError::new(
                "mode",
                "lockstep needs a simulated plant (hardware runs in real time)",
            )));
        }
        Ok(Self {
            deadline: cfg.deadline(),
            retry: Duration::from_secs_f64(cfg.retry.unwrap_or(0.005)),
            max_age: cfg.max_age.unwrap_or(2),
            n_periods: cfg.n_periods(),
            backend,
            cfg,
            step: 0,
            t: 0.0,
            t_held: 0.0,
            state_seq: 0,
            status_seq: 0,
            last_cmd_seq: None,
            y: vec![0.0; ny],
            telemetry: vec![0.0; nt],
            u_cmd: vec![0.0; nu],
            u_before: vec![0.0; nu],
            u_hold: vec![0.0; nu],
            u_rx: vec![0.0; nu],
            node: NodeState::Armed,
            fault: None,
            fault_t: 0.0,
            counters: Counters::default(),
            last_valid: None,
            answered: 0,
            published_ns: [0; PUBLISHED],
            epoch: Instant::now(),
            timing: LoopTiming::default(),
            good_streak: 0,
            fresh_at: None,
            auto_rearms: 0,
            buf: Box::new([0u8; MAX_MESSAGE]),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PlantConfig {
        &self.cfg
    }
    /// The backend (e.g. a simulated plant's state).
    pub fn backend(&self) -> &B {
        &self.backend
    }
    /// The counters.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }
    /// The loop's timing since the first applied command.
    pub fn timing(&self) -> &LoopTiming {
        &self.timing
    }
    /// Counts a real-time tick that started `late` after its instant
    /// (from the first applied command on).
    pub fn record_tick_lateness(&mut self, late: Duration) {
        if self.counters.first_command_step.is_some() {
            self.timing.tick_lateness.record(late);
        }
    }
    /// Automatic re-arms ([`PlantConfig::auto_rearm`]; also counted in
    /// the counters' `rearms`).
    pub fn auto_rearms(&self) -> u64 {
        self.auto_rearms
    }
    /// Whether the node is faulted and will re-arm itself (a watchdog
    /// fault with [`PlantConfig::auto_rearm`] set).
    pub fn rearming(&self) -> bool {
        self.node == NodeState::Faulted
            && self.cfg.auto_rearm.is_some()
            && self.fault.is_some_and(|f| f.kind == FaultKind::Deadline)
    }
    /// Where the loop is.
    pub fn node_state(&self) -> NodeState {
        self.node
    }
    /// The last fault.
    pub fn fault(&self) -> Option<FaultInfo> {
        self.fault
    }
    /// The current period index.
    pub fn step(&self) -> u64 {
        self.step
    }
    /// The current plant time (s).
    pub fn time(&self) -> f64 {
        self.t
    }
    /// The input held now (the command, or the safe action).
    pub fn held_input(&self) -> &[f64] {
        &self.u_hold
    }
    /// The latest measurement.
    pub fn measurement(&self) -> &[f64] {
        &self.y
    }
    /// Whether the run has reached its last sample.
    pub fn is_final(&self) -> bool {
        self.n_periods.is_some_and(|n| self.step >= n)
    }
    /// The watchdog deadline.
    pub fn deadline(&self) -> Duration {
        self.deadline
    }
    /// When the watchdog fires if no valid command comes (`None`: not armed).
    pub fn watchdog_at(&self) -> Option<Instant> {
        match self.node {
            NodeState::Running => self.last_valid.map(|t| t + self.deadline),
            _ => None,
        }
    }

    /// Samples the plant at the current step and encodes the state message.
    ///
    /// # Errors
    /// A hardware failure.
    pub fn state_message(&mut self) -> Result<&[u8], Error> {
        self.backend
            .sample(self.t, &mut self.y, &mut self.telemetry)?;
        self.state_seq += 1;
        let mut flags = if self.is_final() { FLAG_FINAL } else { 0 };
        if self.node == NodeState::Faulted {
            flags |= FLAG_FAULTED;
        }
        if self.rearming() {
            flags |= FLAG_REARMING;
        }
        let h = Header::new(Kind::State, self.state_seq, self.step, 0, self.t, flags);
        let n = msg::encode_state(&h, &self.y, &self.telemetry, &mut self.buf[..])?;
        self.published_ns[self.state_seq as usize % PUBLISHED] =
            u64::try_from(self.epoch.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.counters.states_published += 1;
        self.answered <<= 1;
        Ok(&self.buf[..n])
    }

    /// The `seq` of the last state published.
    pub fn last_state_seq(&self) -> u64 {
        self.state_seq
    }

    /// Encodes the status message.
    ///
    /// # Errors
    /// Never in practice (the buffer fits a status).
    pub fn status_message(&mut self) -> Result<&[u8], Error> {
        self.status_seq += 1;
        let h = Header::new(Kind::Status, self.status_seq, self.step, 0, self.t, 0);
        let n = msg::encode_status(&h, &self.status(), &mut self.buf[..])?;
        Ok(&self.buf[..n])
    }

    /// The status.
    pub fn status(&self) -> Status {
        Status {
            state: self.node,
            fault: self.fault,
            counters: self.counters,
        }
    }

    /// Validates a command message received at `now`.
    pub fn on_command(&mut self, bytes: &[u8], now: Instant) -> CommandOutcome {
        self.counters.commands_received += 1;
        let h = match msg::decode_command(bytes, &mut self.u_rx) {
            Ok(h) => h,
            Err(e) => {
                match e {
                    MsgError::Size { .. } => self.counters.rejected_size += 1,
                    MsgError::NonFinite { .. } => self.counters.rejected_non_finite += 1,
                    _ => self.counters.rejected_corrupt += 1,
                }
                return CommandOutcome::Rejected(Rejection::Message(e));
            }
        };
        self.accept(&h, now)
    }

    /// A command without a header, as a wire that has none carries it
    /// (ROS 2's `Float64MultiArray`: no sequence number, no state it
    /// answers): `u`, received at `now`, validated (length, finite) and
    /// taken as answering the newest state — so it is never stale, a late
    /// period is one without any command, and the round trip is from the
    /// newest state to its arrival; the watchdog, the fault and the safe
    /// action are as for [`on_command`](Self::on_command).
    pub fn on_input(&mut self, u: &[f64], now: Instant) -> CommandOutcome {
        self.counters.commands_received += 1;
        if u.len() != self.u_rx.len() {
            self.counters.rejected_size += 1;
            return CommandOutcome::Rejected(Rejection::Message(MsgError::Size {
                field: "u",
                expected: self.u_rx.len(),
                found: u.len(),
            }));
        }
        if let Some(i) = u.iter().position(|v| !v.is_finite()) {
            self.counters.rejected_non_finite += 1;
            return CommandOutcome::Rejected(Rejection::Message(MsgError::NonFinite {
                field: "u",
                index: i,
                value: u[i],
            }));
        }
        self.u_rx.copy_from_slice(u);
        let seq = self.last_cmd_seq.map_or(1, |s| s + 1);
        let h = Header::new(Kind::Command, seq, self.step, self.state_seq, self.t, 0);
        self.accept(&h, now)
    }

    /// A counted rejection of a command that did not decode on a wire of
    /// its own (`size`: of the wrong length, else corrupt).
    pub fn reject_undecodable(&mut self, size: bool) {
        self.counters.commands_received += 1;
        if size {
            self.counters.rejected_size += 1;
        } else {
            self.counters.rejected_corrupt += 1;
        }
    }

    /// A decoded command (`u` in `u_rx`): ordering, staleness, refusal,
    /// the faulted node, then latched.
    fn accept(&mut self, h: &Header, now: Instant) -> CommandOutcome {
        if let Some(last) = self.last_cmd_seq
            && h.seq <= last
        {
            self.counters.rejected_out_of_order += 1;
            return CommandOutcome::Rejected(Rejection::OutOfOrder { seq: h.seq, last });
        }
        let current = self.state_seq;
        let stale = match self.cfg.mode {
            LoopMode::Lockstep => h.answers != current,
            LoopMode::RealTime => h.answers > current || current - h.answers > self.max_age,
        };
        if stale {
            self.counters.rejected_stale += 1;
            return CommandOutcome::Rejected(Rejection::Stale {
                answers: h.answers,
                current,
            });
        }
        self.last_cmd_seq = Some(h.seq);
        // which published state it answers, for the late-period counts
        let age = current - h.answers;
        if age < 64 {
            self.answered |= 1 << age;
        }
        if h.flags & FLAG_REFUSE != 0 {
            self.counters.refusals += 1;
            if self.node != NodeState::Faulted {
                self.trip(FaultKind::ControllerRefused, now);
                return CommandOutcome::Refused;
            }
            // already faulted: the safe action goes on as it was; a plant
            // that was re-arming itself no longer does (a refusal needs an
            // explicit re-arm); its states stop carrying FLAG_REARMING at
            // once, its status says so at the next one
            if self.rearming()
                && let Some(f) = &mut self.fault
            {
                f.kind = FaultKind::ControllerRefused;
                self.good_streak = 0;
                self.fresh_at = None;
                tracing::warn!(
                    step = self.step,
                    "plant: the controller refused while the plant re-armed itself; \
                     an explicit re-arm is needed"
                );
            }
            self.counters.ignored_while_faulted += 1;
            return CommandOutcome::Ignored;
        }
        if self.node == NodeState::Faulted {
            self.counters.ignored_while_faulted += 1;
            if self.rearming() {
                // the command an automatic re-arm would apply
                self.u_cmd.copy_from_slice(&self.u_rx);
                self.fresh_at = Some(now);
            }
            return CommandOutcome::Ignored;
        }
        if self.counters.first_command_step.is_some() && age < PUBLISHED as u64 {
            let sent = self.published_ns[h.answers as usize % PUBLISHED];
            let at = now.saturating_duration_since(self.epoch).as_nanos();
            let rt = u64::try_from(at).unwrap_or(u64::MAX).saturating_sub(sent);
            self.timing.round_trip.record(Duration::from_nanos(rt));
        }
        self.u_cmd.copy_from_slice(&self.u_rx);
        self.last_valid = Some(now);
        self.node = NodeState::Running;
        self.counters.commands_applied += 1;
        if self.counters.first_command_step.is_none() {
            self.counters.first_command_step = Some(self.step);
            tracing::info!(step = self.step, "plant running: first command applied");
        }
        CommandOutcome::Applied
    }

    /// Fires the watchdog if its deadline has passed at `now`; returns
    /// whether it did (the safe action is then held).
    pub fn check_watchdog(&mut self, now: Instant) -> bool {
        match self.watchdog_at() {
            Some(at) if now >= at => {
                self.trip(FaultKind::Deadline, now);
                true
            }
            _ => false,
        }
    }

    /// Latches a fault: the safe action from now on.
    pub fn trip(&mut self, kind: FaultKind, now: Instant) {
        let since = self
            .last_valid
            .map(|t| now.saturating_duration_since(t).as_nanos() as u64)
            .unwrap_or(0);
        self.u_before.copy_from_slice(&self.u_hold);
        self.node = NodeState::Faulted;
        self.fault_t = self.t;
        self.fault = Some(FaultInfo {
            kind,
            step: self.step,
            t: self.t,
            since_last_command_ns: since,
        });
        self.counters.faults += 1;
        self.good_streak = 0;
        self.fresh_at = None;
    }

    /// Logs the latched fault: called once the safe action is applied and
    /// the status published (a log write must not delay either).
    pub(super) fn log_fault(&self) {
        if let Some(f) = &self.fault {
            tracing::warn!(
                kind = ?f.kind,
                step = f.step,
                t = f.t,
                since_last_command_ms = f.since_last_command_ns as f64 / 1e6,
                faults = self.counters.faults,
                "plant faulted: {}; safe action applied, commands ignored until re-armed",
                f.kind
            );
        }
    }

    /// Accepts a re-arm request: from a fault back to waiting for a first
    /// command. Returns whether the node was faulted.
    pub fn on_arm(&mut self, bytes: &[u8]) -> Result<bool, MsgError> {
        msg::decode_arm(bytes)?;
        if self.node != NodeState::Faulted {
            return Ok(false);
        }
        self.node = NodeState::Armed;
        self.last_valid = None;
        self.good_streak = 0;
        // a new command stream: a restarted controller counts its seq from
        // 1 again (the staleness check still refuses old commands)
        self.last_cmd_seq = None;
        self.counters.rearms += 1;
        tracing::info!(
            step = self.step,
            rearms = self.counters.rearms,
            "plant re-armed: waiting for a first command"
        );
        Ok(true)
    }

    /// The input to hold now: the latched command when running, otherwise
    /// the safe action (from the latest measurement).
    pub(super) fn select_input(&mut self) {
        match self.node {
            NodeState::Running => self.u_hold.copy_from_slice(&self.u_cmd),
            _ => {
                let elapsed = (self.t_held - self.fault_t).max(0.0);
                self.cfg
                    .safe_action
                    .input(elapsed, &self.y, &self.u_before, &mut self.u_hold);
            }
        }
    }

    /// Lockstep: holds the input for exactly one period and moves to the
    /// next step (`t_{k+1} = (k+1) T`).
    ///
    /// # Errors
    /// A non-finite simulated state, a hardware failure.
    pub fn advance_period(&mut self) -> Result<(), Error> {
        self.select_input();
        self.backend.hold(self.t, self.cfg.period, &self.u_hold)?;
        self.step += 1;
        self.t = self.step as f64 * self.cfg.period;
        self.t_held = self.t;
        Ok(())
    }

    /// Real time: holds the current input from where the backend is up to
    /// `t_target` (plant time), e.g. the fault instant inside a period.
    ///
    /// # Errors
    /// As [`advance_period`](Self::advance_period).
    pub fn hold_until(&mut self, t_target: f64) -> Result<(), Error> {
        let dt = t_target - self.t_held;
        if dt > 0.0 {
            self.backend.hold(self.t_held, dt, &self.u_hold)?;
            self.t_held = t_target;
        }
        Ok(())
    }

    /// Real time: applies the safe action at once (after a fault): holds
    /// the old input up to `t_now` and switches.
    ///
    /// # Errors
    /// As [`advance_period`](Self::advance_period).
    pub fn apply_now(&mut self, t_now: f64) -> Result<(), Error> {
        self.hold_until(t_now)?;
        self.fault_t = self.t_held;
        self.select_input();
        // hardware: write the safe action now
        if !self.backend.simulated() {
            self.backend.hold(self.t_held, 0.0, &self.u_hold)?;
        }
        Ok(())
    }

    /// Real time: the tick that starts step `k + 1`: holds the input to
    /// `t_{k+1}`, latches the newest command (or the safe action) and
    /// counts late answers. `overrun`: the tick started more than a period
    /// late.
    ///
    /// # Errors
    /// As [`advance_period`](Self::advance_period).
    pub fn tick(&mut self, overrun: bool) -> Result<(), Error> {
        let t_next = (self.step + 1) as f64 * self.cfg.period;
        self.hold_until(t_next)?;
        self.step += 1;
        self.t = t_next;
        if overrun {
            self.counters.tick_overruns += 1;
        }
        // bit 0: the state just superseded; bit 1: the one before it
        if self.state_seq >= 1 && self.answered & 1 == 0 && self.node == NodeState::Running {
            self.counters.late_periods += 1;
        }
        if self.state_seq >= 2 && self.answered & 2 == 0 && self.node == NodeState::Running {
            self.counters.late_over_one_period += 1;
        }
        if self.rearming() {
            self.count_good_period();
        }
        self.select_input();
        if !self.backend.simulated() {
            self.backend.hold(self.t, 0.0, &self.u_hold)?;
        }
        Ok(())
    }

    /// Auto re-arm: one more period answered in time (the state just
    /// superseded answered before this tick), or the streak broken; at
    /// [`PlantConfig::auto_rearm`] in a row the node runs again on the
    /// newest command, its watchdog counting from that command's arrival.
    fn count_good_period(&mut self) {
        let answered = self.state_seq >= 1 && self.answered & 1 != 0;
        self.good_streak = if answered { self.good_streak + 1 } else { 0 };
        let (Some(m), Some(at)) = (self.cfg.auto_rearm, self.fresh_at) else {
            return;
        };
        if self.good_streak >= m {
            self.node = NodeState::Running;
            self.last_valid = Some(at);
            self.good_streak = 0;
            self.fresh_at = None;
            self.counters.rearms += 1;
            self.auto_rearms += 1;
        }
    }

    /// Marks the run finished.
    pub fn finish(&mut self) {
        self.node = NodeState::Finished;
    }
}
