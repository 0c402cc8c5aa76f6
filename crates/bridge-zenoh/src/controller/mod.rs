//! The controller side: any [`shri_core::Controller`] in sampled form.
//!
//! On each state `y_k` at `t_k`: `u_k = g(t_k, ξ_k, y_k, r(t_k))` is sent
//! at once, then `ξ_{k+1} = ξ_k + Δ φ(t_k, ξ_k, y_k, r(t_k))` with
//! `Δ = (k_next − k) T` (one period unless states were skipped) — the
//! arithmetic of `shri_plant::Simulation`'s sampled mode. A state of a
//! step already answered (the plant published it again, e.g. after a
//! re-arm) gets the same command again, without touching `ξ`.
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
//! then stops commanding (except, while waiting for the re-arm, to a plant
//! that re-arms itself on periods answered in time: it answers those
//! states from the frozen `ξ`, [`ControllerCore::probe`]) and **freezes** `ξ`: the update pending from the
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
//! **Each state is answered in zenoh's callback**, on the thread that
//! received it, as zenoh's own `z_pong` answers a ping: the state is
//! decoded, the law run, the command encoded and put before the callback
//! returns, with no channel and no thread between the network and the law.
//! Measured between two processes on a 2-core VM, paced at 1 kHz: the
//! state → command round trip's median went from 1.33–1.45× raw zenoh's
//! median ping-pong (the same law answering on its own thread, woken
//! through zenoh's FIFO channel) to 0.92–1.06× (six runs of `shri bridge
//! bench --cross-process` each, interleaved), and the controller process's
//! wake-ups per period from 3.0 to 1.1. The plant's status is taken in
//! zenoh's callback as well, so a fault stops the commands one hop after
//! the plant published it. The caller's thread supervises: it watches for
//! a lost plant and the stop flag,
//! and hands each step to `record`, copied out of the callback through a
//! pool of [`ROW_POOL`] preallocated rows (nothing allocated per step). The
//! callback never waits for the caller, so the lock they share is held
//! only for one step's computation: a caller whose `record` falls more
//! than [`ROW_POOL`] steps behind loses rows, counted in
//! [`ControllerReport::rows_lost`] and logged, rather than delay a
//! command.
//!
//! States are answered in the order they arrive. In real time a state
//! queued behind a newer one is still answered (the callback cannot see
//! the queue); its command answers an older state and the plant, which
//! applies the newest command it has, counts its age. The thread items of
//! [`ControllerOptions::rt`] (SCHED_FIFO, pinning) apply to the answering
//! thread.
//!
//! [`STATUS_PERIOD`]: crate::plant::STATUS_PERIOD

mod handoff;
pub(crate) mod serve;
mod wire;

use shri_core::{Controller, Reference, ReferenceSource};

use crate::error::Error;
use crate::msg::{
    self, FLAG_FAULTED, FLAG_FINAL, FLAG_REFUSE, Header, Kind, MAX_MESSAGE, MsgError,
};

pub use serve::{
    ControllerOptions, ControllerReport, DropHook, ROW_POOL, run_controller, send_arm,
    wait_for_token,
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
    /// Commands sent (repeats, refusals and [`probes`](Self::probes)
    /// included).
    pub commands_sent: u64,
    /// Repeated commands for a step already answered.
    pub repeats: u64,
    /// States rejected by decoding (corrupt, size, non-finite, version).
    pub rejected: u64,
    /// States with a `seq` not above the last one (out of order).
    pub out_of_order: u64,
    /// States skipped: (after a fault or re-arm) published before what
    /// the controller already knew; or, by [`ControllerCore::count_skipped`],
    /// for a newer one.
    pub skipped: u64,
    /// Faults of the plant seen (status or [`FLAG_FAULTED`]).
    pub plant_faults: u64,
    /// States of a faulted plant: not answered, not integrated.
    pub faulted_states: u64,
    /// Re-arms of the plant seen while waiting ([`ControllerOptions::wait_rearm`]).
    pub plant_rearms: u64,
    /// Commands answering a faulted plant that re-arms itself
    /// ([`FLAG_REARMING`](crate::msg::FLAG_REARMING); [`ControllerCore::probe`]): from the frozen
    /// `ξ`, not integrated, not recorded.
    pub probes: u64,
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

    /// The sampling period (s).
    pub fn period(&self) -> f64 {
        self.period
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

    /// Counts a state rejected before it reached the core (another wire's
    /// sample that did not translate).
    pub(crate) fn count_rejected(&mut self) {
        self.counters.rejected += 1;
        self.counters.states_received += 1;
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
        let len = self.command(&h)?;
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

    /// Answers a state of a faulted plant that re-arms itself once enough
    /// periods in a row were answered in time ([`FLAG_REARMING`](crate::msg::FLAG_REARMING)): the
    /// command from the frozen `ξ` and this `y`, nothing integrated (no
    /// update pending) and nothing recorded — the plant ignores it while
    /// faulted and applies the newest one when it re-arms. `None`: the
    /// state was rejected (counted).
    ///
    /// # Errors
    /// [`Error::Control`] when the law refuses (a refusal command is then
    /// in the buffer, as for [`on_state`](Self::on_state)).
    pub fn probe(&mut self, bytes: &[u8]) -> Result<Option<usize>, Error> {
        self.counters.states_received += 1;
        let Ok(h) = peek_state(bytes) else {
            self.counters.rejected += 1;
            return Ok(None);
        };
        if self.last_state_seq.is_some_and(|s| h.seq <= s) {
            self.counters.out_of_order += 1;
            return Ok(None);
        }
        if msg::decode_state(bytes, &mut self.y, &mut self.telemetry).is_err() {
            self.counters.rejected += 1;
            return Ok(None);
        }
        self.last_state_seq = Some(h.seq);
        self.pending = None;
        let len = self.command(&h)?;
        self.counters.probes += 1;
        Ok(Some(len))
    }

    /// `u = g(t, ξ, y, r(t))` for the state of `h` (already decoded),
    /// encoded as the command answering it; the length.
    ///
    /// # Errors
    /// [`Error::Control`] when the law refuses or its output is not
    /// finite; a refusal command is then in the buffer.
    fn command(&mut self, h: &Header) -> Result<usize, Error> {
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
        self.encode(h.seq, h.step, t, 0)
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
