//! Serving a [`ControllerCore`] over zenoh: [`run_controller`] (see the
//! [module docs](super)).

use std::sync::atomic::Ordering;
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

use shri_core::{Controller, ReferenceSource};
use zenoh::Wait;

use super::handoff::{Beacon, Channels, RowBuf};
pub(crate) use super::wire::{CommandSink, StateIn, Translated, Wire, command_publisher};
use super::{ControllerCore, Row, StateOutcome, peek_state};
use crate::config::Keys;
use crate::error::{Error, zerr};
use crate::fault_watch::{FaultWatch, News};
use crate::msg::{self, FLAG_FAULTED, FLAG_FINAL, FLAG_REARMING, FaultInfo, Header, Kind};
use crate::rt::{Histogram, ProcessStats};

/// Rows preallocated between the answering callback and the caller's
/// `record` (4 s at 1 kHz).
pub const ROW_POOL: usize = 4096;

/// Asked, in the answering callback, before each command is sent, whether
/// to drop it instead (tests, fault injection); sees the command's `seq`.
pub type DropHook = Box<dyn FnMut(u64) -> bool + Send>;

/// Waits until some peer holds the liveliness token `key`.
///
/// # Errors
/// [`Error::NotConnected`] after `timeout`.
pub fn wait_for_token(session: &zenoh::Session, key: &str, timeout: Duration) -> Result<(), Error> {
    wait_for_token_or(session, key, timeout, &|| false)
}

/// [`wait_for_token`], or until `present` says the peer has been heard
/// from otherwise.
fn wait_for_token_or(
    session: &zenoh::Session,
    key: &str,
    timeout: Duration,
    present: &dyn Fn() -> bool,
) -> Result<(), Error> {
    let start = Instant::now();
    loop {
        if present() {
            return Ok(());
        }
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
            .timeout(left.min(Duration::from_millis(200)))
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
    pub counters: super::ControllerCounters,
    /// The last step answered and its time.
    pub last_step: Option<(u64, f64)>,
    /// Whether the plant signalled the end of a lockstep run.
    pub finished: bool,
    /// From a state's arrival in zenoh's callback to its command put (the
    /// controller's share of the round trip), from the first command on.
    pub compute: Histogram,
    /// This process's threads and context switches at the first command
    /// sent (`None`: none, or not on Linux) …
    pub process_start: Option<ProcessStats>,
    /// … and at the end.
    pub process_end: Option<ProcessStats>,
    /// Commands the [`DropHook`] dropped.
    pub dropped: u64,
    /// Steps not handed to `record` because it fell [`ROW_POOL`] steps
    /// behind (0 in a healthy run; logged when not).
    pub rows_lost: u64,
    /// What [`ControllerOptions::rt`] did on the answering thread (`None`:
    /// nothing asked, or no state came).
    pub rt_setup: Option<String>,
}

/// Options of [`run_controller`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerOptions {
    /// How long to wait for the plant's liveliness token at start.
    pub connect_timeout: Duration,
    /// No state for this long: the plant is lost.
    pub plant_timeout: Duration,
    /// Lockstep: the command publisher blocks rather than drops under
    /// congestion (every state is answered, in order, in both modes).
    pub lockstep: bool,
    /// On a plant fault, wait (not commanding, `ξ` frozen) for the plant
    /// to be re-armed and go on, instead of stopping with
    /// [`Error::PlantFaulted`]. The plant timeout still applies: a
    /// faulted plant publishes its status every
    /// [`STATUS_PERIOD`](crate::plant::STATUS_PERIOD).
    pub wait_rearm: bool,
    /// The real-time setup of the thread that answers the states: its
    /// [`RtSetup::thread_part`](crate::rt::RtSetup::thread_part) is applied
    /// to the zenoh thread that delivers the first state (with the `shri`
    /// binary's one-worker runtime, zenoh's only worker, which then
    /// answers every state) and left on it; reported in
    /// [`ControllerReport::rt_setup`]. With a runtime of several workers
    /// zenoh may deliver later states on another one.
    pub rt: crate::rt::RtSetup,
}

impl Default for ControllerOptions {
    fn default() -> Self {
        Self {
            connect_timeout: Duration::from_secs(10),
            plant_timeout: Duration::from_secs(2),
            lockstep: true,
            wait_rearm: false,
            rt: crate::rt::RtSetup::default(),
        }
    }
}

/// How often the supervisor looks at the rows, the status and the clock
/// when nothing wakes it (a step does not: one wake-up less per period).
const POLL: Duration = Duration::from_millis(10);

/// A fault first seen on a state (its cause still to come on the status
/// key).
#[derive(Debug, Clone, Copy)]
struct FaultSeen {
    step: u64,
    last: bool,
}

/// What the callback shares with the supervising thread (under one lock).
struct Answering<C: Controller, R: ReferenceSource, S> {
    core: ControllerCore<C, R>,
    watch: FaultWatch,
    lockstep: bool,
    wait_rearm: bool,
    pub_cmd: S,
    drop_command: Option<DropHook>,
    dropped: u64,
    rows: SyncSender<RowBuf>,
    wake: SyncSender<()>,
    free: Receiver<RowBuf>,
    scratch: RowBuf,
    rows_lost: u64,
    compute: Histogram,
    process_start: Option<ProcessStats>,
    beacon: Arc<Beacon>,
    /// Set (under the lock) when the run ends: later callbacks do nothing.
    ended: bool,
    /// How the callback ended the run.
    done: Option<Result<bool, Error>>,
    fault_seen: Option<FaultSeen>,
    /// A fault seen on a state whose cause (a status) has not come yet:
    /// that state's `seq`.
    awaiting_cause: Option<u64>,
    /// The run is ending on a fault seen on a state (not waiting for a
    /// re-arm): no state is answered any more; statuses still are read.
    halted: bool,
    /// The answering thread's real-time setup, until applied.
    rt: Option<crate::rt::RtSetup>,
    rt_setup: Option<String>,
    /// The states' translation of another wire.
    state_in: Option<Box<dyn StateIn>>,
}

impl<C: Controller, R: ReferenceSource, S: CommandSink> Answering<C, R, S> {
    /// The answering state of `core`, with the rows' channels: the
    /// supervisor's ends are returned.
    fn new(
        core: ControllerCore<C, R>,
        opts: &ControllerOptions,
        pub_cmd: S,
        drop_command: Option<DropHook>,
    ) -> (Self, Channels) {
        // every row there is: ROW_POOL free ones and the scratch
        let (rows_tx, rows_rx) = mpsc::sync_channel(ROW_POOL + 1);
        let (free_tx, free_rx) = mpsc::sync_channel(ROW_POOL + 1);
        let (wake_tx, wake_rx) = mpsc::sync_channel(1);
        for _ in 0..ROW_POOL {
            let _ = free_tx.try_send(RowBuf::like(&core));
        }
        let a = Self {
            scratch: RowBuf::like(&core),
            core,
            watch: FaultWatch::default(),
            lockstep: opts.lockstep,
            wait_rearm: opts.wait_rearm,
            pub_cmd,
            drop_command,
            dropped: 0,
            rows: rows_tx,
            wake: wake_tx,
            free: free_rx,
            rows_lost: 0,
            compute: Histogram::default(),
            process_start: None,
            beacon: Arc::new(Beacon::new()),
            ended: false,
            done: None,
            fault_seen: None,
            awaiting_cause: None,
            halted: false,
            rt: Some(opts.rt.thread_part()).filter(|r| *r != crate::rt::RtSetup::default()),
            rt_setup: None,
            state_in: None,
        };
        (
            a,
            Channels {
                rows: rows_rx,
                free: free_tx,
                wake: wake_rx,
            },
        )
    }

    /// One sample of the state key, in zenoh's callback: translated
    /// first on another wire.
    fn on_sample(&mut self, sample: &zenoh::sample::Sample, received: Instant) {
        match self.state_in.take() {
            None => self.on_state(&sample.payload().to_bytes(), received),
            Some(mut t) => {
                match t.translate(sample) {
                    Translated::State(bytes) => self.on_state(bytes, received),
                    Translated::Skip if !self.ended => {
                        self.beacon.heard_from_plant(received);
                        self.core.count_skipped();
                    }
                    Translated::Reject if !self.ended => self.core.count_rejected(),
                    Translated::Skip | Translated::Reject | Translated::Ignore => {}
                }
                self.state_in = Some(t);
            }
        }
    }

    /// One state, answered in zenoh's callback.
    fn on_state(&mut self, bytes: &[u8], received: Instant) {
        if self.ended || self.halted {
            return;
        }
        if let Some(rt) = self.rt.take() {
            // the answering thread's setup (held for the thread's life)
            self.rt_setup = Some(rt.apply().to_string());
        }
        // a state that does not even have a header does not show the plant
        // alive (one whose every state is garbage is lost)
        if peek_state(bytes).is_ok() {
            self.beacon.heard_from_plant(received);
        }
        if let Ok(h) = peek_state(bytes) {
            let flagged = h.flags & FLAG_FAULTED != 0;
            if self.watch.faulted && !flagged {
                if h.seq <= self.watch.fault_seq {
                    // published before the fault, delivered after its
                    // status: neither the re-arm nor to be answered
                    self.core.count_skipped();
                    return;
                }
                // a state published after the fault without the flag: the
                // plant was re-armed (its status may still be on the way)
                self.watch.rearmed_on_state(&mut self.core, h.seq);
            } else if !self.watch.faulted && flagged && h.seq <= self.watch.rearm_seq {
                // published before the re-arm the controller already saw
                self.core.count_skipped();
                return;
            }
        }
        if self.wait_rearm
            && self.watch.faulted
            && let Ok(h) = peek_state(bytes)
            && h.flags & FLAG_FAULTED != 0
            && h.flags & FLAG_REARMING != 0
        {
            if h.flags & FLAG_FINAL != 0 {
                // the run ended with the plant still faulted
                self.end(Err(Error::PlantFaulted {
                    step: h.step,
                    fault: self.watch.last,
                }));
                return;
            }
            // the plant re-arms itself on periods answered in time: answer
            // from the frozen state, integrate and record nothing
            self.answer_probe(bytes);
            return;
        }
        let scratch = &mut self.scratch;
        let mut recorded = false;
        let outcome = self.core.on_state(bytes, &mut |row| {
            scratch.fill(row);
            recorded = true;
        });
        match outcome {
            Ok(StateOutcome::Command { len, last, .. }) => {
                if !self.send(len) {
                    return;
                }
                if self.process_start.is_some() {
                    self.compute.record(received.elapsed());
                }
                if self.core.counters.commands_sent == 1
                    && let Some((k, t)) = self.core.last_step()
                {
                    self.process_start = ProcessStats::read();
                    tracing::info!(step = k, t, "controller: first command at plant step {k}");
                }
                if recorded {
                    self.hand_over_row();
                }
                if last {
                    let c = &self.core.counters;
                    tracing::info!(
                        states = c.states_received,
                        commands = c.commands_sent,
                        skipped = c.skipped,
                        rejected = c.rejected,
                        plant_faults = c.plant_faults,
                        plant_rearms = c.plant_rearms,
                        "controller run finished with the plant's last sample"
                    );
                    self.end(Ok(true));
                }
            }
            Ok(StateOutcome::PlantFaulted { step, last }) => {
                if !self.watch.faulted {
                    let seq = self.core.last_state_seq.unwrap_or(0);
                    // seen first on the state: stop at once; the supervisor
                    // gives the status (the cause) a moment to arrive
                    self.watch
                        .fault_on_state(&mut self.core, seq, self.lockstep);
                    self.fault_seen = Some(FaultSeen { step, last });
                    self.awaiting_cause = Some(seq);
                    // not waiting for a re-arm: no state is answered while
                    // the supervisor gives the cause its moment to come
                    self.halted = !self.wait_rearm;
                    self.wake();
                } else if last {
                    // the run ended with the plant still faulted
                    self.end(Err(Error::PlantFaulted {
                        step,
                        fault: self.watch.last,
                    }));
                }
            }
            Ok(StateOutcome::Rejected) => {}
            Err(e) => self.refuse(e),
        }
    }

    /// Puts the command of `len` bytes, unless the drop hook drops it;
    /// `false`: the put failed and the run ended.
    fn send(&mut self, len: usize) -> bool {
        let seq = self.core.seq;
        let drop = self.drop_command.as_mut().is_some_and(|d| d(seq));
        self.dropped += u64::from(drop);
        if !drop && let Err(e) = self.pub_cmd.put(self.core.command_bytes(len)) {
            self.end(Err(e));
            return false;
        }
        true
    }

    /// Ends the run on `e`; a refusal of the law is told to the plant
    /// first (the refusal command is in the core's buffer).
    fn refuse(&mut self, e: Error) {
        if matches!(e, Error::Control { .. }) {
            let len = self.core.refusal();
            let _ = self.pub_cmd.put(self.core.command_bytes(len));
            tracing::error!("controller refused, the plant told: {e}");
        }
        self.end(Err(e));
    }

    /// A state of a faulted plant that re-arms itself: answered from the
    /// frozen `ξ` ([`ControllerCore::probe`]).
    fn answer_probe(&mut self, bytes: &[u8]) {
        match self.core.probe(bytes) {
            Ok(Some(len)) => {
                self.send(len);
            }
            Ok(None) => {}
            Err(e) => self.refuse(e),
        }
    }

    /// A plant status, in zenoh's callback: a fault the states have not
    /// shown yet stops the commands here (and the run, unless waiting for
    /// the re-arm); the cause of one they showed is recorded.
    fn on_status(&mut self, st: &msg::Status) {
        if self.ended {
            return;
        }
        self.beacon.heard_from_plant(Instant::now());
        if let Some(seq) = self.awaiting_cause
            && self.watch.cause_from(st, seq)
        {
            self.awaiting_cause = None;
            self.wake();
        }
        let finished = self.watch.plant_finished;
        let news = self.watch.on_status(&mut self.core, st, self.lockstep);
        // a fault stops the run unless told to wait; a run that ended
        // faulted always does
        if news == News::EndedFaulted || (news == News::Fault && !self.wait_rearm) {
            let last_step = self.core.last_step().map_or(0, |(k, _)| k);
            self.end(Err(Error::PlantFaulted {
                step: st.fault.map_or(last_step, |f| f.step),
                fault: self.watch.last,
            }));
        } else if self.watch.plant_finished && !finished {
            self.wake();
        }
    }

    /// Hands the step in `scratch` to the supervisor, swapped with a free
    /// row; never waits (with no free row the step is lost, counted).
    fn hand_over_row(&mut self) {
        let Ok(mut row) = self.free.try_recv() else {
            self.rows_lost += 1;
            if self.rows_lost.is_power_of_two() {
                tracing::warn!(
                    lost = self.rows_lost,
                    "controller: the recorder is {ROW_POOL} steps behind, rows lost"
                );
            }
            return;
        };
        std::mem::swap(&mut row, &mut self.scratch);
        // never full: the channel holds every row there is
        let _ = self.rows.try_send(row);
    }

    /// Wakes the supervisor: a fault seen, or the end.
    fn wake(&mut self) {
        self.beacon.attention.store(true, Ordering::Release);
        // full: a wake-up is already pending
        let _ = self.wake.try_send(());
    }

    fn end(&mut self, result: Result<bool, Error>) {
        if !self.ended {
            self.ended = true;
            self.done = Some(result);
            self.wake();
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Runs `core` over `session` until the plant ends the run, the plant is
/// lost or faults (see the [module docs](super)), the law refuses, or
/// `stop` is set; hands the core back with the result. Each state is
/// answered in zenoh's callback (see the [module docs](super));
/// `record` sees every step, in order, in the caller's thread (unless it
/// fell [`ROW_POOL`] steps behind: [`ControllerReport::rows_lost`]).
/// `drop_command` (tests, fault injection) is asked before each send
/// whether to drop that command instead.
///
/// # Errors
/// [`Error::NotConnected`] when the plant's token does not appear (not
/// connected, not authenticated), [`Error::PlantLost`], [`Error::Control`],
/// [`Error::PlantFaulted`] (the plant faulted; with `wait_rearm`, only when
/// its run ended faulted), zenoh failures.
pub fn run_controller<C, R>(
    session: &zenoh::Session,
    keys: &Keys,
    core: ControllerCore<C, R>,
    opts: ControllerOptions,
    stop: Option<crate::StopFlag>,
    record: &mut dyn FnMut(&Row<'_>),
    drop_command: Option<DropHook>,
) -> (ControllerCore<C, R>, Result<ControllerReport, Error>)
where
    C: Controller + Send + 'static,
    R: ReferenceSource + Send + 'static,
{
    let pub_cmd = match command_publisher(session, keys.command(), opts.lockstep) {
        Ok(p) => p,
        Err(e) => return (core, Err(e)),
    };
    let wire = Wire {
        state_key: keys.state(),
        sink: pub_cmd,
        state_in: None,
    };
    run_controller_on(session, keys, core, opts, stop, record, drop_command, wire)
}

/// [`run_controller`] on `wire`'s state key and command sink.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_controller_on<C, R, S>(
    session: &zenoh::Session,
    keys: &Keys,
    core: ControllerCore<C, R>,
    opts: ControllerOptions,
    stop: Option<crate::StopFlag>,
    record: &mut dyn FnMut(&Row<'_>),
    drop_command: Option<DropHook>,
    wire: Wire<S>,
) -> (ControllerCore<C, R>, Result<ControllerReport, Error>)
where
    C: Controller + Send + 'static,
    R: ReferenceSource + Send + 'static,
    S: CommandSink + 'static,
{
    let (mut answering, channels) = Answering::new(core, &opts, wire.sink, drop_command);
    answering.state_in = wire.state_in;
    let shared = Arc::new(Mutex::new(Some(answering)));
    let result = supervise(
        session,
        keys,
        &wire.state_key,
        &shared,
        opts,
        stop,
        record,
        &channels,
    );
    // the callback is gone (or does nothing once `ended`): the core is back
    let a = lock(&shared)
        .take()
        .expect("the answering state is taken only here");
    let result = result.map(|finished| ControllerReport {
        counters: a.core.counters,
        last_step: a.core.last_step(),
        finished,
        compute: a.compute,
        process_end: a.process_start.and_then(|_| ProcessStats::read()),
        process_start: a.process_start,
        dropped: a.dropped,
        rows_lost: a.rows_lost,
        rt_setup: a.rt_setup,
    });
    (a.core, result)
}

type Shared<C, R, S> = Arc<Mutex<Option<Answering<C, R, S>>>>;

/// The caller's side of [`run_controller`]: subscribes, waits for the
/// plant, then supervises until the run ends; `Ok(finished)`.
#[allow(clippy::too_many_arguments)]
fn supervise<C, R, S>(
    session: &zenoh::Session,
    keys: &Keys,
    state_key: &str,
    shared: &Shared<C, R, S>,
    opts: ControllerOptions,
    stop: Option<crate::StopFlag>,
    record: &mut dyn FnMut(&Row<'_>),
    ch: &Channels,
) -> Result<bool, Error>
where
    C: Controller + Send + 'static,
    R: ReferenceSource + Send + 'static,
    S: CommandSink + 'static,
{
    let answering = shared.clone();
    let _sub_state = session
        .declare_subscriber(state_key.to_owned())
        .callback(move |sample| {
            let received = Instant::now();
            if let Some(a) = lock(&answering).as_mut() {
                a.on_sample(&sample, received);
            }
        })
        .wait()
        .map_err(zerr("declare state subscriber"))?;
    // the status in zenoh's callback too: a fault stops the commands one
    // hop after the plant published it, not at the supervisor's next poll
    let answering = shared.clone();
    let _sub_status = session
        .declare_subscriber(keys.status())
        .callback(move |sample| {
            if let Ok((_, st)) = msg::decode_status(&sample.payload().to_bytes())
                && let Some(a) = lock(&answering).as_mut()
            {
                a.on_status(&st);
            }
        })
        .wait()
        .map_err(zerr("declare status subscriber"))?;
    let _token = session
        .liveliness()
        .declare_token(keys.alive_controller())
        .wait()
        .map_err(zerr("declare liveliness token"))?;
    let Some(beacon) = lock(shared).as_ref().map(|a| a.beacon.clone()) else {
        return Ok(false);
    };
    // the callback may answer the plant before its token is seen here (a
    // short lockstep run may even end): heard from is connected
    wait_for_token_or(session, &keys.alive_plant(), opts.connect_timeout, &|| {
        beacon.heard_plant.load(Ordering::Relaxed)
    })?;
    tracing::info!(key = keys.base(), "controller connected to the plant");
    let with = |f: &mut dyn FnMut(&mut Answering<C, R, _>)| {
        if let Some(a) = lock(shared).as_mut() {
            f(a);
        }
    };
    // ends the run: no callback acts after this; the rows it produced are
    // all queued, and recorded
    let finish = |result: Result<bool, Error>, record: &mut dyn FnMut(&Row<'_>)| {
        // how the callback ended the run, if it did first, wins (a refusal
        // is not a clean stop)
        let mut done = None;
        with(&mut |a| {
            a.ended = true;
            done = a.done.take();
        });
        let result = done.unwrap_or(result);
        for r in ch.rows.try_iter() {
            record(&r.row());
        }
        result
    };
    let waiting_since = Instant::now();
    let mut last_turn = Instant::now();
    let mut finished_since: Option<Instant> = None;
    let mut finished = false;
    loop {
        if stop
            .as_ref()
            .is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed))
        {
            return finish(Ok(false), record);
        }
        let now = Instant::now();
        if now.duration_since(last_turn) > Duration::from_millis(200) {
            // this process itself was stalled (stopped, descheduled): the
            // plant's silence is measured from now, not from before
            beacon.heard(now);
        }
        last_turn = now;
        // woken by a fault or the end, else every POLL (the wake-up's
        // sender lives as long as `shared`: never disconnected here)
        let _ = ch.wake.recv_timeout(POLL);
        for r in ch.rows.try_iter() {
            record(&r.row());
            let _ = ch.free.try_send(r);
        }
        let (mut done, mut seen) = (None, None);
        if beacon.attention.swap(false, Ordering::Acquire) {
            with(&mut |a| {
                done = a.done.take();
                seen = a.fault_seen.take();
                finished = a.watch.plant_finished;
            });
        }
        if let Some(result) = done {
            return finish(result, record);
        }
        if let Some(f) = seen {
            let cause = wait_for_cause(shared, &beacon, &ch.wake);
            match cause {
                Some(c) => tracing::warn!("plant fault cause: {c}"),
                None => tracing::warn!("plant fault cause: its status did not arrive"),
            }
            if !opts.wait_rearm || f.last {
                return finish(
                    Err(Error::PlantFaulted {
                        step: f.step,
                        fault: cause,
                    }),
                    record,
                );
            }
            continue;
        }
        if finished {
            // the plant ended its run and its last state did not come in a
            // poll's time (lost): over
            let since = *finished_since.get_or_insert_with(Instant::now);
            if since.elapsed() >= POLL {
                return finish(Ok(true), record);
            }
        }
        if beacon.silence(waiting_since) >= opts.plant_timeout {
            let mut last_step = None;
            with(&mut |a| last_step = a.core.last_step().map(|(k, _)| k));
            tracing::error!(
                last_step = ?last_step,
                waited_ms = opts.plant_timeout.as_secs_f64() * 1e3,
                "plant lost: no state within the timeout"
            );
            return finish(
                Err(Error::PlantLost {
                    last_step,
                    waited: opts.plant_timeout,
                }),
                record,
            );
        }
    }
}

/// Up to 100 ms for the status carrying the cause of the fault first seen
/// on a state (the status callback records it and wakes the supervisor).
fn wait_for_cause<C, R, S>(
    shared: &Shared<C, R, S>,
    beacon: &Beacon,
    wake: &Receiver<()>,
) -> Option<FaultInfo>
where
    C: Controller,
    R: ReferenceSource,
{
    let until = Instant::now() + Duration::from_millis(100);
    loop {
        let mut cause = None;
        let mut waiting = false;
        if let Some(a) = lock(shared).as_ref() {
            cause = a.watch.last;
            waiting = a.awaiting_cause.is_some();
        }
        let left = until.saturating_duration_since(Instant::now());
        if !waiting || left.is_zero() {
            return cause;
        }
        let _ = wake.recv_timeout(left);
        // whatever else woke the supervisor is looked at after this
        beacon.attention.store(true, Ordering::Release);
    }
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

#[cfg(test)]
#[path = "serve_tests.rs"]
mod tests;
