//! The plant side: a [`Backend`] (a simulated [`shri_core::Plant`] or real
//! [`Hardware`]), the transport-free [`PlantCore`] (message validation,
//! ordering, staleness, the watchdog and the safe action), and
//! [`run_plant`], which serves a core over zenoh.
//!
//! **Lockstep**: publish state `k`, wait for the command answering it,
//! hold it for exactly one period (RK4, `substeps` steps of `T/substeps`
//! at `t_k + sT/substeps`, the arithmetic of `shri_plant::Simulation`'s
//! sampled mode), `k ← k + 1`.
//!
//! **Real time**: at tick `k` (wall clock `start + kT`) hold the latched
//! input from the previous tick up to `t_k`, latch the newest valid
//! command, publish state `k`; between ticks, validate commands as they
//! come. The input a command sets takes effect at the next tick.
//!
//! **Watchdog** (both modes, by wall-clock deadline, not liveliness): when
//! running and no valid command came for `deadline`, the safe action is
//! applied at once (real hardware: written at detection; a simulated
//! plant: held from the detection time), the fault is published on status
//! with the measured reaction time, and commands are ignored until an
//! explicit re-arm; after it the node waits for a first command again.
//!
//! [`PlantCore`]'s per-period work (decode, checks, hold, encode) allocates
//! nothing; zenoh's `put` copies the encoded bytes into its own buffer.

use std::time::{Duration, Instant};

use shri_core::Plant;
use zenoh::Wait;
use zenoh::qos::{CongestionControl, Priority};

use crate::config::{Keys, LoopMode, PlantConfig};
use crate::error::{Error, HardwareError, zerr};
use crate::msg::{
    self, Counters, FLAG_FINAL, FLAG_REFUSE, FaultInfo, FaultKind, Header, Kind, MAX_MESSAGE,
    MsgError, NodeState, Status,
};

/// Real hardware: read the measurement, write the command.
pub trait Hardware {
    /// Number of measured outputs `y`.
    fn n_outputs(&self) -> usize;
    /// Number of inputs `u`.
    fn n_inputs(&self) -> usize;
    /// Reads the current measurement into `y`.
    ///
    /// # Errors
    /// A sensor or bus failure.
    fn read(&mut self, y: &mut [f64]) -> Result<(), HardwareError>;
    /// Writes the command `u` to the actuators.
    ///
    /// # Errors
    /// An actuator or bus failure.
    fn write(&mut self, u: &[f64]) -> Result<(), HardwareError>;
}

/// What the plant node drives: a simulated plant ([`Simulated`]) or
/// hardware ([`Real`]).
pub trait Backend {
    /// Number of measured outputs `y`.
    fn n_outputs(&self) -> usize;
    /// Number of inputs `u`.
    fn n_inputs(&self) -> usize;
    /// Entries of the telemetry published beside `y` (a simulated plant's
    /// full state; 0 for hardware).
    fn n_telemetry(&self) -> usize;
    /// Whether time is simulated (lockstep needs it).
    fn simulated(&self) -> bool;
    /// The measurement at plant time `t` into `y` and the telemetry.
    ///
    /// # Errors
    /// A hardware failure.
    fn sample(&mut self, t: f64, y: &mut [f64], telemetry: &mut [f64]) -> Result<(), Error>;
    /// Applies `u` from plant time `t` for `dt` seconds: a simulated plant
    /// integrates, hardware writes `u` (its time passes by itself).
    ///
    /// # Errors
    /// A non-finite simulated state, a hardware failure.
    fn hold(&mut self, t: f64, dt: f64, u: &[f64]) -> Result<(), Error>;
}

/// A simulated [`Plant`] with its state, integrated by RK4.
#[derive(Debug, Clone)]
pub struct Simulated<P: Plant> {
    plant: P,
    x: Vec<f64>,
    substeps: usize,
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
}

impl<P: Plant> Simulated<P> {
    /// `plant` from state `x0`, with `substeps` RK4 steps per hold.
    ///
    /// # Errors
    /// [`Error::Size`] for an `x0` of the wrong length, [`Error::Config`]
    /// for zero substeps or a non-finite `x0`.
    pub fn new(plant: P, x0: Vec<f64>, substeps: usize) -> Result<Self, Error> {
        let n = plant.n_states();
        if x0.len() != n {
            return Err(Error::Size {
                what: "x0",
                expected: n,
                found: x0.len(),
            });
        }
        if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
            return Err(Error::Config {
                field: format!("x0[{i}]"),
                reason: "not finite".into(),
            });
        }
        if substeps == 0 {
            return Err(Error::Config {
                field: "substeps".into(),
                reason: "must be at least 1".into(),
            });
        }
        Ok(Self {
            plant,
            x: x0,
            substeps,
            k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            tmp: vec![0.0; n],
        })
    }

    /// The current state.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    fn check(what: &'static str, t: f64, v: &[f64]) -> Result<(), Error> {
        match v.iter().position(|x| !x.is_finite()) {
            Some(index) => Err(Error::PlantNonFinite { what, index, t }),
            None => Ok(()),
        }
    }

    /// One classical RK4 step, with exactly the operations of
    /// `shri_plant::Rk4::step` (so a lockstep run is bit-identical).
    #[allow(clippy::needless_range_loop)] // indexed as in shri_plant::Rk4, on purpose
    fn rk4(&mut self, t: f64, h: f64, u: &[f64]) -> Result<(), Error> {
        let n = self.x.len();
        let [k1, k2, k3, k4] = &mut self.k;
        self.plant.derivative(t, &self.x, u, k1);
        Self::check("dx", t, k1)?;
        for i in 0..n {
            self.tmp[i] = self.x[i] + 0.5 * h * k1[i];
        }
        self.plant.derivative(t + 0.5 * h, &self.tmp, u, k2);
        Self::check("dx", t + 0.5 * h, k2)?;
        for i in 0..n {
            self.tmp[i] = self.x[i] + 0.5 * h * k2[i];
        }
        self.plant.derivative(t + 0.5 * h, &self.tmp, u, k3);
        Self::check("dx", t + 0.5 * h, k3)?;
        for i in 0..n {
            self.tmp[i] = self.x[i] + h * k3[i];
        }
        self.plant.derivative(t + h, &self.tmp, u, k4);
        Self::check("dx", t + h, k4)?;
        for i in 0..n {
            self.x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        Self::check("x", t + h, &self.x)
    }
}

impl<P: Plant> Backend for Simulated<P> {
    fn n_outputs(&self) -> usize {
        self.plant.n_outputs()
    }
    fn n_inputs(&self) -> usize {
        self.plant.n_inputs()
    }
    fn n_telemetry(&self) -> usize {
        self.x.len()
    }
    fn simulated(&self) -> bool {
        true
    }
    fn sample(&mut self, t: f64, y: &mut [f64], telemetry: &mut [f64]) -> Result<(), Error> {
        self.plant.output(t, &self.x, y);
        telemetry.copy_from_slice(&self.x);
        Self::check("y", t, y)
    }
    fn hold(&mut self, t: f64, dt: f64, u: &[f64]) -> Result<(), Error> {
        if dt <= 0.0 {
            return Ok(());
        }
        let h = dt / self.substeps as f64;
        for s in 0..self.substeps {
            self.rk4(t + s as f64 * h, h, u)?;
        }
        Ok(())
    }
}

/// Hardware as a [`Backend`].
#[derive(Debug, Clone)]
pub struct Real<H: Hardware>(pub H);

impl<H: Hardware> Backend for Real<H> {
    fn n_outputs(&self) -> usize {
        self.0.n_outputs()
    }
    fn n_inputs(&self) -> usize {
        self.0.n_inputs()
    }
    fn n_telemetry(&self) -> usize {
        0
    }
    fn simulated(&self) -> bool {
        false
    }
    fn sample(&mut self, _t: f64, y: &mut [f64], _telemetry: &mut [f64]) -> Result<(), Error> {
        Ok(self.0.read(y)?)
    }
    fn hold(&mut self, _t: f64, _dt: f64, u: &[f64]) -> Result<(), Error> {
        Ok(self.0.write(u)?)
    }
}

/// What [`PlantCore::on_command`] did with a message.
#[derive(Debug, Clone, PartialEq)]
pub enum CommandOutcome {
    /// Valid and latched (it will be held).
    Applied,
    /// Valid, but the node is faulted: ignored until re-armed.
    Ignored,
    /// The controller refused; the node faulted and applies the safe action.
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
#[derive(Debug)]
pub struct PlantCore<B: Backend> {
    backend: B,
    cfg: PlantConfig,
    deadline: Duration,
    retry: Duration,
    max_age: u64,
    n_periods: Option<u64>,
    step: u64,
    t: f64,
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
    node: NodeState,
    fault: Option<FaultInfo>,
    fault_t: f64,
    counters: Counters,
    last_valid: Option<Instant>,
    /// Bit `i`: the state of step `step − i` has been answered.
    answered: u64,
    buf: Box<[u8; MAX_MESSAGE]>,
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
                return Err(Error::Config {
                    field: what.into(),
                    reason: format!("{n} entries exceed the message limit {}", msg::MAX_SIGNALS),
                });
            }
        }
        if cfg.mode == LoopMode::Lockstep && !backend.simulated() {
            return Err(Error::Config {
                field: "mode".into(),
                reason: "lockstep needs a simulated plant (hardware runs in real time)".into(),
            });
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
        let flags = if self.is_final() { FLAG_FINAL } else { 0 };
        let h = Header::new(Kind::State, self.state_seq, self.step, 0, self.t, flags);
        let n = msg::encode_state(&h, &self.y, &self.telemetry, &mut self.buf[..])?;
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
            }
            return CommandOutcome::Refused;
        }
        if self.node == NodeState::Faulted {
            self.counters.ignored_while_faulted += 1;
            return CommandOutcome::Ignored;
        }
        self.u_cmd.copy_from_slice(&self.u_rx);
        self.last_valid = Some(now);
        self.node = NodeState::Running;
        self.counters.commands_applied += 1;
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
        self.counters.rearms += 1;
        Ok(true)
    }

    /// The input to hold now: the latched command when running, otherwise
    /// the safe action (from the latest measurement).
    fn select_input(&mut self) {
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
        self.select_input();
        if !self.backend.simulated() {
            self.backend.hold(self.t, 0.0, &self.u_hold)?;
        }
        Ok(())
    }

    /// Marks the run finished.
    pub fn finish(&mut self) {
        self.node = NodeState::Finished;
    }
}

/// How a plant node's run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantReport {
    /// The final status.
    pub status: Status,
    /// The final step.
    pub step: u64,
}

fn open_for(what: &'static str, cfg: zenoh::Config) -> Result<zenoh::Session, Error> {
    zenoh::open(cfg).wait().map_err(zerr(what))
}

/// Opens a zenoh session with `config` (see [`crate::SessionConfig`]).
///
/// # Errors
/// [`Error::Zenoh`] when zenoh cannot open it (e.g. the port is taken).
pub fn open_session(config: zenoh::Config) -> Result<zenoh::Session, Error> {
    open_for("open", config)
}

/// A stop flag shared with the caller: set it to end a run at the next
/// period.
pub type StopFlag = std::sync::Arc<std::sync::atomic::AtomicBool>;

/// Serves `core` over `session` until the run ends: lockstep or real time
/// as configured. Publishes state every period, status at start, on every
/// fault and re-arm, and at the end; declares the plant's liveliness token.
///
/// # Errors
/// zenoh failures, plant failures, and [`Error::NotRearmed`] when a fault
/// was not re-armed within `rearm_timeout`.
pub fn run_plant<B: Backend>(
    session: &zenoh::Session,
    keys: &Keys,
    core: &mut PlantCore<B>,
    stop: Option<StopFlag>,
) -> Result<PlantReport, Error> {
    let lockstep = core.cfg.mode == LoopMode::Lockstep;
    let cc = if lockstep {
        CongestionControl::Block
    } else {
        CongestionControl::Drop
    };
    let pub_state = session
        .declare_publisher(keys.state())
        .congestion_control(cc)
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .map_err(zerr("declare state publisher"))?;
    let pub_status = session
        .declare_publisher(keys.status())
        .congestion_control(CongestionControl::Block)
        .express(true)
        .wait()
        .map_err(zerr("declare status publisher"))?;
    let sub_cmd = session
        .declare_subscriber(keys.command())
        .wait()
        .map_err(zerr("declare command subscriber"))?;
    let sub_arm = session
        .declare_subscriber(keys.arm())
        .wait()
        .map_err(zerr("declare arm subscriber"))?;
    let _token = session
        .liveliness()
        .declare_token(keys.alive_plant())
        .wait()
        .map_err(zerr("declare liveliness token"))?;
    let stopped = || {
        stop.as_ref()
            .is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed))
    };
    let publish =
        |p: &zenoh::pubsub::Publisher<'_>, bytes: &[u8]| p.put(bytes).wait().map_err(zerr("put"));
    publish(&pub_status, core.status_message()?)?;

    // waits for a re-arm after a fault, counting commands meanwhile
    let wait_rearm = |core: &mut PlantCore<B>| -> Result<bool, Error> {
        let give_up = core
            .cfg
            .rearm_timeout
            .map(|s| Instant::now() + Duration::from_secs_f64(s));
        loop {
            if stopped() {
                return Ok(false);
            }
            while let Ok(Some(s)) = sub_cmd.try_recv() {
                core.on_command(&s.payload().to_bytes(), Instant::now());
            }
            if let Ok(Some(s)) = sub_arm.recv_timeout(Duration::from_millis(5))
                && let Ok(true) = core.on_arm(&s.payload().to_bytes())
            {
                return Ok(true);
            }
            if give_up.is_some_and(|g| Instant::now() >= g) {
                return Err(Error::NotRearmed {
                    fault: core.fault.unwrap_or(FaultInfo {
                        kind: FaultKind::Deadline,
                        step: core.step,
                        t: core.t,
                        since_last_command_ns: 0,
                    }),
                });
            }
        }
    };

    if lockstep {
        'run: loop {
            let fin = core.is_final();
            publish(&pub_state, core.state_message()?)?;
            if fin {
                break;
            }
            // wait for the command answering this state
            let mut wait_from = Instant::now();
            loop {
                if stopped() {
                    break 'run;
                }
                // no answer within the retry interval: publish the state
                // again (the controller may have subscribed late, or the
                // command was lost); the controller answers a repeated step
                // with the same command, so the run stays deterministic
                let retry_at = wait_from + core.retry;
                let at = core.watchdog_at().map_or(retry_at, |w| w.min(retry_at));
                match sub_cmd.recv_deadline(at) {
                    Ok(Some(s)) => match core.on_command(&s.payload().to_bytes(), Instant::now()) {
                        CommandOutcome::Applied => {
                            core.advance_period()?;
                            continue 'run;
                        }
                        CommandOutcome::Refused => {
                            publish(&pub_status, core.status_message()?)?;
                            if !wait_rearm(core)? {
                                break 'run;
                            }
                            publish(&pub_status, core.status_message()?)?;
                            continue 'run;
                        }
                        _ => {}
                    },
                    Ok(None) => {
                        if core.check_watchdog(Instant::now()) {
                            publish(&pub_status, core.status_message()?)?;
                            if !wait_rearm(core)? {
                                break 'run;
                            }
                            publish(&pub_status, core.status_message()?)?;
                            continue 'run;
                        }
                        if Instant::now() >= retry_at {
                            core.counters.retries += 1;
                            publish(&pub_state, core.state_message()?)?;
                            wait_from = Instant::now();
                        }
                    }
                    Err(e) => {
                        return Err(Error::Zenoh {
                            what: "receive command",
                            reason: e.to_string(),
                        });
                    }
                }
            }
        }
    } else {
        let period = Duration::from_secs_f64(core.cfg.period);
        let start = Instant::now();
        let wall_t = |now: Instant| now.saturating_duration_since(start).as_secs_f64();
        core.select_input();
        publish(&pub_state, core.state_message()?)?;
        let mut k: u32 = 0;
        'rt: loop {
            let next = start + period * (k + 1);
            loop {
                if stopped() {
                    break 'rt;
                }
                let until = core.watchdog_at().map_or(next, |w| w.min(next));
                match sub_cmd.recv_deadline(until) {
                    Ok(Some(s)) => {
                        let now = Instant::now();
                        if core.on_command(&s.payload().to_bytes(), now) == CommandOutcome::Refused
                        {
                            core.apply_now(wall_t(now).min(core.t + core.cfg.period))?;
                            publish(&pub_status, core.status_message()?)?;
                        }
                    }
                    Ok(None) => {}
                    Err(e) => {
                        return Err(Error::Zenoh {
                            what: "receive command",
                            reason: e.to_string(),
                        });
                    }
                }
                let now = Instant::now();
                if core.check_watchdog(now) {
                    core.apply_now(wall_t(now).min(core.t + core.cfg.period))?;
                    publish(&pub_status, core.status_message()?)?;
                }
                if core.node == NodeState::Faulted
                    && let Ok(Some(s)) = sub_arm.try_recv()
                    && let Ok(true) = core.on_arm(&s.payload().to_bytes())
                {
                    publish(&pub_status, core.status_message()?)?;
                }
                if now >= next {
                    break;
                }
            }
            let late = Instant::now().saturating_duration_since(next) > period;
            core.tick(late)?;
            k += 1;
            publish(&pub_state, core.state_message()?)?;
            if core.is_final() {
                break;
            }
            if core.node == NodeState::Faulted
                && core
                    .cfg
                    .rearm_timeout
                    .zip(core.fault)
                    .is_some_and(|(s, f)| core.t - f.t > s)
            {
                core.finish();
                publish(&pub_status, core.status_message()?)?;
                return Err(Error::NotRearmed {
                    fault: core.fault.unwrap_or(FaultInfo {
                        kind: FaultKind::Deadline,
                        step: core.step,
                        t: core.t,
                        since_last_command_ns: 0,
                    }),
                });
            }
        }
    }
    core.finish();
    publish(&pub_status, core.status_message()?)?;
    Ok(PlantReport {
        status: core.status(),
        step: core.step,
    })
}
