//! The controller side: any [`shri_core::Controller`] in sampled form.
//!
//! On each state `y_k` at `t_k`: `u_k = g(t_k, ξ_k, y_k, r(t_k))` is sent
//! at once, then `ξ_{k+1} = ξ_k + Δ φ(t_k, ξ_k, y_k, r(t_k))` with
//! `Δ = (k_next − k) T` (one period unless states were skipped) — the
//! arithmetic of `shri_plant::Simulation`'s sampled mode. A state of a
//! step already answered (the plant published it again, e.g. after a
//! re-arm) gets the same command again, without touching `ξ`. Older
//! states queued behind a newer one are skipped (counted).
//!
//! [`ControllerCore`] is the transport-free part; [`run_controller`]
//! serves it over zenoh, ends normally at a state marked final (the last
//! sample of a run of set length), and stops with [`Error::PlantLost`] when no state
//! comes within its timeout (plant killed or frozen), or with
//! [`Error::Control`] when the law refuses (after telling the plant with
//! [`FLAG_REFUSE`]). A step allocates nothing.
//!
//! **A faulted plant** (its watchdog fired, the controller refused, the
//! plant failed) is seen two ways: its status message (published at the
//! fault, the re-arm, the end and every [`STATUS_PERIOD`]), which carries
//! the cause, and, in real time, [`FLAG_FAULTED`] on every state it
//! publishes while faulted, so a late or lost status message still shows
//! within one period. The two keys' messages are ordered by the plant's
//! own counts (its fault and re-arm counters, and how many states it had
//! published at each status), so a state published before a fault or a
//! re-arm is never taken for what follows it. The controller
//! then stops commanding and **freezes** `ξ`: the update pending from the
//! last healthy step is dropped and no state of a faulted plant is
//! integrated — the plant is applying its safe action, not `u`, so the
//! errors it measures are not the closed loop the adaptation laws assume,
//! and integrating them would wind the weights up on a loop that does not
//! exist. Freezing rather than resetting keeps what was learned for when
//! the plant is re-armed. By default [`run_controller`] returns
//! [`Error::PlantFaulted`] with the plant's cause;
//! [`ControllerOptions::wait_rearm`] makes it wait for the re-arm instead
//! and carry on from the frozen state.
//!
//! [`STATUS_PERIOD`]: crate::plant::STATUS_PERIOD

use std::time::{Duration, Instant};

use shri_core::{Controller, Reference, ReferenceSource};
use zenoh::Wait;
use zenoh::qos::{CongestionControl, Priority};

use crate::config::Keys;
use crate::error::{Error, zerr};
use crate::fault_watch::{FaultWatch, News};
use crate::msg::{
    self, FLAG_FAULTED, FLAG_FINAL, FLAG_REFUSE, Header, Kind, MAX_MESSAGE, MsgError,
};

/// One controller step as seen by a recorder.
#[derive(Debug)]
pub struct Row<'a> {
    /// Plant time `t_k` (s).
    pub t: f64,
    /// Period index `k`.
    pub step: u64,
    /// The plant's telemetry (a simulated plant's full state; empty for hardware).
    pub telemetry: &'a [f64],
    /// The measurement `y_k`.
    pub y: &'a [f64],
    /// The controller state `ξ_k` (before this step's update).
    pub xi: &'a [f64],
    /// The command `u_k`.
    pub u: &'a [f64],
    /// The reference at `t_k`.
    pub r: &'a Reference,
}

/// Counters of the controller node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ControllerCounters {
    /// States received.
    pub states_received: u64,
    /// Commands sent (repeats included).
    pub commands_sent: u64,
    /// Repeated commands for a step already answered.
    pub repeats: u64,
    /// States rejected by decoding (corrupt, size, non-finite, version).
    pub rejected: u64,
    /// States with a `seq` not above the last one (out of order).
    pub out_of_order: u64,
    /// States skipped: a newer one was already queued, or (after a fault
    /// or re-arm) it was published before what the controller already
    /// knew.
    pub skipped: u64,
    /// Faults of the plant seen (status or [`FLAG_FAULTED`]).
    pub plant_faults: u64,
    /// States of a faulted plant: not answered, not integrated.
    pub faulted_states: u64,
    /// Re-arms of the plant seen while waiting ([`ControllerOptions::wait_rearm`]).
    pub plant_rearms: u64,
}

/// What [`ControllerCore::on_state`] produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateOutcome {
    /// A command of `len` bytes is in [`ControllerCore::command_bytes`].
    Command {
        /// Encoded length.
        len: usize,
        /// The state was the last of a lockstep run.
        last: bool,
        /// A repeat for a step already answered.
        repeat: bool,
    },
    /// The state was rejected (counted).
    Rejected,
    /// The state came from a faulted plant ([`FLAG_FAULTED`]): no command,
    /// `ξ` frozen (counted).
    PlantFaulted {
        /// Its step.
        step: u64,
        /// It was the run's last sample: the plant ended faulted.
        last: bool,
    },
}

/// The controller node without its transport.
#[derive(Debug)]
pub struct ControllerCore<C: Controller, R: ReferenceSource> {
    controller: C,
    reference: R,
    period: f64,
    xi: Vec<f64>,
    dxi: Vec<f64>,
    y: Vec<f64>,
    telemetry: Vec<f64>,
    u: Vec<f64>,
    /// What a refusal carries instead of `u`: zeros.
    u_refuse: Vec<f64>,
    r: Reference,
    seq: u64,
    pub(crate) last_state_seq: Option<u64>,
    /// The step whose update is pending (derivative not yet applied).
    pending: Option<u64>,
    last_step: Option<u64>,
    last_t: f64,
    pub(crate) counters: ControllerCounters,
    refusal_len: usize,
    buf: Box<[u8; MAX_MESSAGE]>,
}

impl<C: Controller, R: ReferenceSource> ControllerCore<C, R> {
    /// A controller from state `xi0` at `period`, for a plant with
    /// `n_outputs` measurements and `n_telemetry` telemetry entries.
    ///
    /// # Errors
    /// [`Error::Size`] / [`Error::Config`] for mismatched sizes, a
    /// non-positive period or a non-finite `xi0`.
    pub fn new(
        controller: C,
        reference: R,
        xi0: Vec<f64>,
        period: f64,
        n_outputs: usize,
        n_telemetry: usize,
    ) -> Result<Self, Error> {
        if xi0.len() != controller.n_states() {
            return Err(Error::Size {
                what: "xi0",
                expected: controller.n_states(),
                found: xi0.len(),
            });
        }
        if let Some(i) = xi0.iter().position(|v| !v.is_finite()) {
            return Err(Error::Config(shri_core::ConfigError::new(
                format!("xi0[{i}]"),
                "not finite",
            )));
        }
        if !(period.is_finite() && period > 0.0) {
            return Err(Error::Config(shri_core::ConfigError::new(
                "period",
                format!("{period} must be positive and finite"),
            )));
        }
        let nu = controller.n_outputs();
        for (what, n) in [("y", n_outputs), ("u", nu), ("telemetry", n_telemetry)] {
            if n > msg::MAX_SIGNALS {
                return Err(Error::Config(shri_core::ConfigError::new(
                    what,
                    format!("{n} entries exceed the message limit {}", msg::MAX_SIGNALS),
                )));
            }
        }
        let nr = reference.n_channels();
        Ok(Self {
            dxi: vec![0.0; xi0.len()],
            xi: xi0,
            y: vec![0.0; n_outputs],
            telemetry: vec![0.0; n_telemetry],
            u: vec![0.0; nu],
            u_refuse: vec![0.0; nu],
            r: Reference::new(nr),
            controller,
            reference,
            period,
            seq: 0,
            last_state_seq: None,
            pending: None,
            last_step: None,
            last_t: 0.0,
            counters: ControllerCounters::default(),
            refusal_len: 0,
            buf: Box::new([0u8; MAX_MESSAGE]),
        })
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }
    /// The controller state `ξ` (after the last completed update).
    pub fn state(&self) -> &[f64] {
        &self.xi
    }
    /// The counters.
    pub fn counters(&self) -> &ControllerCounters {
        &self.counters
    }
    /// The last step answered and its plant time.
    pub fn last_step(&self) -> Option<(u64, f64)> {
        self.last_step.map(|k| (k, self.last_t))
    }
    /// The encoded command of the last [`StateOutcome::Command`].
    pub fn command_bytes(&self, len: usize) -> &[u8] {
        &self.buf[..len]
    }

    /// Freezes the controller state after a plant fault: the update
    /// pending from the last step is dropped, so nothing of the faulted
    /// period is integrated.
    pub fn freeze(&mut self) {
        self.pending = None;
    }

    #[cfg(test)]
    pub(crate) fn set_pending_for_test(&mut self, k: Option<u64>) {
        self.pending = k;
    }
    #[cfg(test)]
    pub(crate) fn pending_for_test(&self) -> Option<u64> {
        self.pending
    }

    /// Counts a state that was skipped for a newer one.
    pub fn count_skipped(&mut self) {
        self.counters.skipped += 1;
        self.counters.states_received += 1;
    }

    /// Applies the pending controller-state update (forward Euler over
    /// `(k_next − k) T`); call before the next step's output, or let
    /// [`on_state`](Self::on_state) do it.
    fn settle(&mut self, next_step: u64) -> Result<(), Error> {
        if let Some(k) = self.pending.take() {
            let dt = if next_step == k + 1 {
                self.period
            } else {
                (next_step.saturating_sub(k)) as f64 * self.period
            };
            self.controller
                .derivative(self.last_t, &self.xi, &self.y, &self.r, &mut self.dxi);
            for (xi, d) in self.xi.iter_mut().zip(&self.dxi) {
                *xi += dt * d;
            }
            if let Some(i) = self.xi.iter().position(|v| !v.is_finite()) {
                return Err(Error::Control {
                    t: self.last_t,
                    source: shri_core::ControlError::NonFiniteInput {
                        signal: "xi",
                        index: i,
                        value: self.xi[i],
                        t: self.last_t + dt,
                    },
                });
            }
        }
        Ok(())
    }

    /// Handles a state message: decodes it, computes and encodes the
    /// command, calls `record` with the step. The controller-state update
    /// of this step is applied lazily when the next step arrives (so the
    /// command goes out first), or by [`finish_step`](Self::finish_step).
    ///
    /// # Errors
    /// [`Error::Control`] when the law refuses; a refusal command is then
    /// in the buffer ([`refusal`](Self::refusal)).
    pub fn on_state(
        &mut self,
        bytes: &[u8],
        record: &mut dyn FnMut(&Row<'_>),
    ) -> Result<StateOutcome, Error> {
        self.counters.states_received += 1;
        // decode into scratch first: the pending update needs the old y
        let h = match peek_state(bytes) {
            Ok(h) => h,
            Err(_) => {
                self.counters.rejected += 1;
                return Ok(StateOutcome::Rejected);
            }
        };
        if self.last_state_seq.is_some_and(|s| h.seq <= s) {
            self.counters.out_of_order += 1;
            return Ok(StateOutcome::Rejected);
        }
        let last = h.flags & FLAG_FINAL != 0;
        if h.flags & FLAG_FAULTED != 0 {
            self.last_state_seq = Some(h.seq);
            self.freeze();
            self.counters.faulted_states += 1;
            return Ok(StateOutcome::PlantFaulted { step: h.step, last });
        }
        if self.last_step == Some(h.step) {
            // the plant published this step again (same sample): the same
            // command, answering the new seq
            self.last_state_seq = Some(h.seq);
            let len = self.encode(h.seq, h.step, h.t, 0)?;
            self.counters.repeats += 1;
            return Ok(StateOutcome::Command {
                len,
                last,
                repeat: true,
            });
        }
        if self.last_step.is_some_and(|k| h.step < k) {
            self.counters.out_of_order += 1;
            return Ok(StateOutcome::Rejected);
        }
        if let Err(e) = self.settle(h.step) {
            // the controller state went non-finite: refuse (not a silent
            // stop, and not an empty message the plant would count as corrupt)
            self.encode(h.seq, h.step, h.t, FLAG_REFUSE)?;
            return Err(e);
        }
        if msg::decode_state(bytes, &mut self.y, &mut self.telemetry).is_err() {
            self.counters.rejected += 1;
            return Ok(StateOutcome::Rejected);
        }
        self.last_state_seq = Some(h.seq);
        let t = h.t;
        self.reference.eval(t, &mut self.r);
        if let Err(source) = self
            .controller
            .output(t, &self.xi, &self.y, &self.r, &mut self.u)
        {
            self.encode(h.seq, h.step, t, FLAG_REFUSE)?;
            return Err(Error::Control { t, source });
        }
        if let Some(i) = self.u.iter().position(|v| !v.is_finite()) {
            self.encode(h.seq, h.step, t, FLAG_REFUSE)?;
            return Err(Error::Control {
                t,
                source: shri_core::ControlError::NonFiniteOutput {
                    channel: i,
                    value: self.u[i],
                    t,
                },
            });
        }
        let len = self.encode(h.seq, h.step, t, 0)?;
        record(&Row {
            t,
            step: h.step,
            telemetry: &self.telemetry,
            y: &self.y,
            xi: &self.xi,
            u: &self.u,
            r: &self.r,
        });
        self.last_step = Some(h.step);
        self.last_t = t;
        if !last {
            self.pending = Some(h.step);
        }
        Ok(StateOutcome::Command {
            len,
            last,
            repeat: false,
        })
    }

    /// Applies the pending controller-state update now, as if the next
    /// state were one period later (e.g. while waiting idle).
    ///
    /// # Errors
    /// A non-finite controller state.
    pub fn finish_step(&mut self) -> Result<(), Error> {
        match self.pending {
            Some(k) => self.settle(k + 1),
            None => Ok(()),
        }
    }

    /// The length of the refusal command encoded by a failed
    /// [`on_state`](Self::on_state).
    pub fn refusal(&self) -> usize {
        self.refusal_len
    }

    /// Encodes a command; a refusal ([`FLAG_REFUSE`]) carries zeros: its
    /// values mean nothing, and a non-finite one (a law that failed midway)
    /// would make the plant reject the message as non-finite before it
    /// read the flag.
    fn encode(&mut self, answers: u64, step: u64, t: f64, flags: u8) -> Result<usize, Error> {
        self.seq += 1;
        let h = Header::new(Kind::Command, self.seq, step, answers, t, flags);
        let u = if flags & FLAG_REFUSE != 0 {
            &self.u_refuse
        } else {
            &self.u
        };
        let n = msg::encode_command(&h, u, &mut self.buf[..])?;
        self.counters.commands_sent += 1;
        if flags & FLAG_REFUSE != 0 {
            self.refusal_len = n;
        }
        Ok(n)
    }
}

fn peek_state(bytes: &[u8]) -> Result<Header, MsgError> {
    let h = msg::peek_header(bytes)?;
    if h.kind != Kind::State {
        return Err(MsgError::WrongKind {
            found: h.kind,
            expected: Kind::State,
        });
    }
    Ok(h)
}

/// Waits until some peer holds the liveliness token `key`.
///
/// # Errors
/// [`Error::NotConnected`] after `timeout`.
pub fn wait_for_token(session: &zenoh::Session, key: &str, timeout: Duration) -> Result<(), Error> {
    let start = Instant::now();
    loop {
        let left = timeout.saturating_sub(start.elapsed());
        if left.is_zero() {
            return Err(Error::NotConnected {
                key: key.into(),
                waited: timeout,
            });
        }
        let replies = session
            .liveliness()
            .get(key)
            .timeout(left.min(Duration::from_millis(500)))
            .wait()
            .map_err(zerr("liveliness get"))?;
        while let Ok(reply) = replies.recv() {
            if reply.result().is_ok() {
                return Ok(());
            }
        }
        std::thread::sleep(Duration::from_millis(20).min(left));
    }
}

/// How a controller node's run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerReport {
    /// The counters.
    pub counters: ControllerCounters,
    /// The last step answered and its time.
    pub last_step: Option<(u64, f64)>,
    /// Whether the plant signalled the end of a lockstep run.
    pub finished: bool,
    /// From handing a state to the loop to its command put (the
    /// controller's share of the round trip), from the first command on.
    pub compute: crate::rt::Histogram,
    /// This process's threads and context switches at the first command
    /// sent (`None`: none, or not on Linux) …
    pub process_start: Option<crate::rt::ProcessStats>,
    /// … and at the end.
    pub process_end: Option<crate::rt::ProcessStats>,
}

/// Options of [`run_controller`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerOptions {
    /// How long to wait for the plant's liveliness token at start.
    pub connect_timeout: Duration,
    /// No state for this long: the plant is lost.
    pub plant_timeout: Duration,
    /// Lockstep: take every state in order (never skip to the newest).
    pub lockstep: bool,
    /// On a plant fault, wait (not commanding, `ξ` frozen) for the plant
    /// to be re-armed and go on, instead of stopping with
    /// [`Error::PlantFaulted`]. The plant timeout still applies: a
    /// faulted plant publishes its status every
    /// [`STATUS_PERIOD`](crate::plant::STATUS_PERIOD).
    pub wait_rearm: bool,
}

impl Default for ControllerOptions {
    fn default() -> Self {
        Self {
            connect_timeout: Duration::from_secs(10),
            plant_timeout: Duration::from_secs(2),
            lockstep: true,
            wait_rearm: false,
        }
    }
}

/// Runs `core` over `session` until the plant ends the run, the plant is
/// lost or faults (see the [module docs](self)), the law refuses, or
/// `stop` is set. `record` sees every step.
/// `drop_command` (tests, fault injection) is asked before each send
/// whether to drop that command instead.
///
/// # Errors
/// [`Error::NotConnected`] when the plant's token does not appear (not
/// connected, not authenticated), [`Error::PlantLost`], [`Error::Control`],
/// [`Error::PlantFaulted`] (the plant faulted; with `wait_rearm`, only when
/// its run ended faulted), zenoh failures.
pub fn run_controller<C: Controller, R: ReferenceSource>(
    session: &zenoh::Session,
    keys: &Keys,
    core: &mut ControllerCore<C, R>,
    opts: ControllerOptions,
    stop: Option<crate::StopFlag>,
    record: &mut dyn FnMut(&Row<'_>),
    drop_command: &mut dyn FnMut(u64) -> bool,
) -> Result<ControllerReport, Error> {
    let sub_state = session
        .declare_subscriber(keys.state())
        .wait()
        .map_err(zerr("declare state subscriber"))?;
    let sub_status = session
        .declare_subscriber(keys.status())
        .wait()
        .map_err(zerr("declare status subscriber"))?;
    let pub_cmd = session
        .declare_publisher(keys.command())
        .congestion_control(if opts.lockstep {
            CongestionControl::Block
        } else {
            CongestionControl::Drop
        })
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .map_err(zerr("declare command publisher"))?;
    let _token = session
        .liveliness()
        .declare_token(keys.alive_controller())
        .wait()
        .map_err(zerr("declare liveliness token"))?;
    wait_for_token(session, &keys.alive_plant(), opts.connect_timeout)?;
    tracing::info!(key = keys.base(), "controller connected to the plant");
    let mut watch = FaultWatch::default();
    let mut last_rx: Option<Instant> = None;
    let mut waiting_since = Instant::now();
    let mut last_turn = Instant::now();
    let mut compute = crate::rt::Histogram::default();
    let mut process_start = None;
    let report =
        |core: &ControllerCore<C, R>,
         finished: bool,
         compute: crate::rt::Histogram,
         process_start: Option<crate::rt::ProcessStats>| ControllerReport {
            counters: core.counters,
            last_step: core.last_step(),
            finished,
            compute,
            process_end: process_start.and_then(|_| crate::rt::ProcessStats::read()),
            process_start,
        };
    loop {
        if stop
            .as_ref()
            .is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed))
        {
            break;
        }
        let now = Instant::now();
        if now.duration_since(last_turn) > Duration::from_millis(200) {
            // this process itself was stalled (stopped, descheduled): the
            // plant's silence is measured from now, not from before
            last_rx = Some(now);
        }
        last_turn = now;
        // the plant's status first: a fault stops the commands at once
        while let Ok(Some(smp)) = sub_status.try_recv() {
            last_rx = Some(Instant::now());
            let Ok((_, st)) = msg::decode_status(&smp.payload().to_bytes()) else {
                continue;
            };
            let news = watch.on_status(core, &st, opts.lockstep);
            // a fault stops the run unless told to wait; a run that ended
            // faulted always does
            if news == News::EndedFaulted || (news == News::Fault && !opts.wait_rearm) {
                let last_step = core.last_step().map_or(0, |(k, _)| k);
                return Err(Error::PlantFaulted {
                    step: st.fault.map_or(last_step, |f| f.step),
                    fault: watch.last,
                });
            }
        }
        let wait = Duration::from_millis(if watch.faulted { 5 } else { 20 });
        let sample = match sub_state.recv_timeout(wait) {
            Ok(Some(s)) => s,
            Ok(None) => {
                if watch.plant_finished && sub_state.is_empty() {
                    // the plant ended its run (its last state was lost)
                    return Ok(report(core, true, compute, process_start));
                }
                let since = last_rx.unwrap_or(waiting_since);
                if since.elapsed() < opts.plant_timeout || !sub_status.is_empty() {
                    continue;
                }
                tracing::error!(
                    last_step = ?core.last_step().map(|(k, _)| k),
                    waited_ms = opts.plant_timeout.as_secs_f64() * 1e3,
                    "plant lost: no state within the timeout"
                );
                return Err(Error::PlantLost {
                    last_step: core.last_step().map(|(k, _)| k),
                    waited: opts.plant_timeout,
                });
            }
            Err(e) => {
                return Err(Error::Zenoh {
                    what: "receive state",
                    reason: e.to_string(),
                });
            }
        };
        let mut sample = sample;
        if !opts.lockstep {
            // real time: act on the newest state only
            while let Ok(Some(newer)) = sub_state.try_recv() {
                core.count_skipped();
                sample = newer;
            }
        }
        let received = Instant::now();
        last_rx = Some(received);
        waiting_since = received;
        let bytes = sample.payload().to_bytes();
        if let Ok(h) = peek_state(&bytes) {
            let flagged = h.flags & FLAG_FAULTED != 0;
            if watch.faulted && !flagged {
                if h.seq <= watch.fault_seq {
                    // published before the fault, delivered after its
                    // status: neither the re-arm nor to be answered
                    core.count_skipped();
                    continue;
                }
                // a state published after the fault without the flag: the
                // plant was re-armed (its status may still be on the way)
                watch.rearmed_on_state(core, h.seq);
            } else if !watch.faulted && flagged && h.seq <= watch.rearm_seq {
                // published before the re-arm the controller already saw
                core.count_skipped();
                continue;
            }
        }
        match core.on_state(&bytes, record) {
            Ok(StateOutcome::Command { len, last, .. }) => {
                let seq = core.seq;
                if !drop_command(seq) {
                    pub_cmd
                        .put(core.command_bytes(len))
                        .wait()
                        .map_err(zerr("put command"))?;
                }
                if process_start.is_some() {
                    compute.record(received.elapsed());
                }
                if core.counters.commands_sent == 1
                    && let Some((k, t)) = core.last_step()
                {
                    process_start = crate::rt::ProcessStats::read();
                    tracing::info!(step = k, t, "controller: first command at plant step {k}");
                }
                if last {
                    let c = &core.counters;
                    tracing::info!(
                        states = c.states_received,
                        commands = c.commands_sent,
                        skipped = c.skipped,
                        rejected = c.rejected,
                        plant_faults = c.plant_faults,
                        plant_rearms = c.plant_rearms,
                        "controller run finished with the plant's last sample"
                    );
                    return Ok(report(core, true, compute, process_start));
                }
            }
            Ok(StateOutcome::PlantFaulted { step, last }) => {
                if !watch.faulted {
                    let seq = core.last_state_seq.unwrap_or(0);
                    // seen first on the state: stop at once, then give the
                    // status (the cause) a moment to arrive
                    watch.fault_on_state(core, seq, opts.lockstep);
                    let until = Instant::now() + Duration::from_millis(100);
                    while let Ok(Some(smp)) = sub_status.recv_deadline(until) {
                        if let Ok((_, st)) = msg::decode_status(&smp.payload().to_bytes())
                            && watch.cause_from(&st, seq)
                        {
                            break;
                        }
                    }
                    match watch.last {
                        Some(f) => tracing::warn!("plant fault cause: {f}"),
                        None => tracing::warn!("plant fault cause: its status did not arrive"),
                    }
                    if !opts.wait_rearm {
                        return Err(Error::PlantFaulted {
                            step,
                            fault: watch.last,
                        });
                    }
                }
                if last {
                    // the run ended with the plant still faulted
                    return Err(Error::PlantFaulted {
                        step,
                        fault: watch.last,
                    });
                }
            }
            Ok(StateOutcome::Rejected) => {}
            Err(e @ Error::Control { .. }) => {
                let len = core.refusal();
                let _ = pub_cmd.put(core.command_bytes(len)).wait();
                tracing::error!("controller refused, the plant told: {e}");
                return Err(e);
            }
            Err(e) => return Err(e),
        }
    }
    Ok(report(core, false, compute, process_start))
}

/// Sends a re-arm request to the plant of `keys`.
///
/// # Errors
/// zenoh failures.
pub fn send_arm(session: &zenoh::Session, keys: &Keys, seq: u64) -> Result<(), Error> {
    let mut buf = [0u8; 64];
    let n = msg::encode_arm(&Header::new(Kind::Arm, seq, 0, 0, 0.0, 0), &mut buf)?;
    session
        .put(keys.arm(), &buf[..n])
        .wait()
        .map_err(zerr("put arm"))
}
