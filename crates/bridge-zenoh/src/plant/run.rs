//! Serving a [`PlantCore`] over zenoh ([`run_plant`]): the lockstep and
//! real-time loops, publishing state and status, the re-arm wait.

use std::time::{Duration, Instant};

use zenoh::Wait;
use zenoh::qos::{CongestionControl, Priority};

use super::inbox::{Batch, Inbox};
use super::{Backend, CommandOutcome, LoopTiming, PlantCore};
use crate::config::{Keys, LoopMode};
use crate::error::{Error, zerr};
use crate::msg::{FaultInfo, FaultKind, NodeState, Status};
use crate::rt::{ProcessStats, sleep_until};

/// How a plant node's run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantReport {
    /// The final status.
    pub status: Status,
    /// The final step.
    pub step: u64,
    /// The loop's timing from the first applied command.
    pub timing: LoopTiming,
    /// This process's threads and context switches at the first applied
    /// command (`None`: none came, or not on Linux).
    pub process_start: Option<ProcessStats>,
    /// … and at the end.
    pub process_end: Option<ProcessStats>,
    /// Commands overwritten in the real-time receive ring before the loop
    /// took them (a flood of more than its slots within one period).
    pub inbox_overwritten: u64,
    /// Automatic re-arms ([`PlantConfig::auto_rearm`](crate::PlantConfig::auto_rearm)).
    pub auto_rearms: u64,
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

/// Where commands arrive: a channel (lockstep) or the callback's ring
/// (real time).
enum Commands {
    Channel(zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>),
    Inbox {
        /// Kept: undeclared when dropped.
        _sub: zenoh::pubsub::Subscriber<()>,
        inbox: Inbox,
        batch: std::cell::RefCell<Batch>,
    },
}

impl Commands {
    /// Hands every command waiting to `f`, with when it arrived.
    fn drain(&self, mut f: impl FnMut(&[u8], Instant)) {
        match self {
            Self::Channel(sub) => {
                while let Ok(Some(s)) = sub.try_recv() {
                    f(&s.payload().to_bytes(), Instant::now());
                }
            }
            Self::Inbox { inbox, batch, .. } => {
                inbox.drain(&mut batch.borrow_mut(), f);
            }
        }
    }
}

/// How often a plant node publishes its status besides at its start,
/// every fault, every re-arm and its end (wall time, s; in real time, and
/// in lockstep while waiting for a re-arm): a controller that missed a
/// change (or connected late) learns the node's state within this, and a
/// faulted node waiting for its re-arm stays visibly alive.
pub const STATUS_PERIOD: f64 = 0.1;

/// A stop flag shared with the caller: set it to end a run at the next
/// period.
pub type StopFlag = std::sync::Arc<std::sync::atomic::AtomicBool>;

/// Serves `core` over `session` until the run ends: lockstep or real time
/// as configured. Publishes state every period, status at start, on every
/// fault and re-arm, every [`STATUS_PERIOD`] (real time; lockstep while
/// waiting for a re-arm) and at the end; declares the plant's liveliness
/// token.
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
    run_plant_on(session, keys, core, stop, Native)
}

/// How a plant node's states go out and its commands come in: shri's own
/// messages on the rig's keys ([`Native`]), or another wire's (ROS 2).
pub(crate) trait PlantWire {
    /// The key states are put on.
    fn state_key(&self, keys: &Keys) -> String;
    /// The key commands are subscribed on.
    fn command_key(&self, keys: &Keys) -> String;
    /// Which command samples are taken, by their key (`None`: all).
    fn command_filter(&self) -> Option<fn(&str) -> bool> {
        None
    }
    /// Declares what the wire shows of the node (liveliness tokens).
    ///
    /// # Errors
    /// zenoh failures.
    fn declare(
        &mut self,
        _session: &zenoh::Session,
    ) -> Result<Vec<zenoh::liveliness::LivelinessToken>, Error> {
        Ok(Vec::new())
    }
    /// Samples the plant (`core.state_message()`) and puts the state.
    ///
    /// # Errors
    /// zenoh failures, a hardware failure.
    fn put_state<B: Backend>(
        &mut self,
        p: &zenoh::pubsub::Publisher<'_>,
        core: &mut PlantCore<B>,
    ) -> Result<(), Error>;
    /// A command's bytes, received at `at`.
    fn on_command<B: Backend>(
        &mut self,
        core: &mut PlantCore<B>,
        bytes: &[u8],
        at: Instant,
    ) -> CommandOutcome;
}

/// shri's own messages on the rig's keys.
pub(crate) struct Native;

impl PlantWire for Native {
    fn state_key(&self, keys: &Keys) -> String {
        keys.state()
    }
    fn command_key(&self, keys: &Keys) -> String {
        keys.command()
    }
    fn put_state<B: Backend>(
        &mut self,
        p: &zenoh::pubsub::Publisher<'_>,
        core: &mut PlantCore<B>,
    ) -> Result<(), Error> {
        p.put(core.state_message()?).wait().map_err(zerr("put"))
    }
    fn on_command<B: Backend>(
        &mut self,
        core: &mut PlantCore<B>,
        bytes: &[u8],
        at: Instant,
    ) -> CommandOutcome {
        core.on_command(bytes, at)
    }
}

/// [`run_plant`] on `wire`.
pub(crate) fn run_plant_on<B: Backend, W: PlantWire>(
    session: &zenoh::Session,
    keys: &Keys,
    core: &mut PlantCore<B>,
    stop: Option<StopFlag>,
    mut wire: W,
) -> Result<PlantReport, Error> {
    let lockstep = core.cfg.mode == LoopMode::Lockstep;
    let cc = if lockstep {
        CongestionControl::Block
    } else {
        CongestionControl::Drop
    };
    let pub_state = session
        .declare_publisher(wire.state_key(keys))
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
    // lockstep answers each command at once: a channel wakes the loop;
    // real time takes them at its own instants: the callback fills a ring
    // (commands of another type on a wire with a filter: only counted)
    let filtered = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
    let take_filtered = |core: &mut PlantCore<B>| {
        for _ in 0..filtered.swap(0, std::sync::atomic::Ordering::Relaxed) {
            core.reject_undecodable(false);
        }
    };
    let cmds = if lockstep {
        Commands::Channel(
            session
                .declare_subscriber(keys.command())
                .wait()
                .map_err(zerr("declare command subscriber"))?,
        )
    } else {
        let inbox = Inbox::new();
        let rx = inbox.clone();
        let filter = wire.command_filter();
        let refused = filtered.clone();
        let sub = session
            .declare_subscriber(wire.command_key(keys))
            .callback(move |s| {
                if filter.is_none_or(|f| f(s.key_expr().as_str())) {
                    rx.push(s.payload().slices());
                } else {
                    // not taking a slot of the ring: counted by the loop
                    refused.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                }
            })
            .wait()
            .map_err(zerr("declare command subscriber"))?;
        Commands::Inbox {
            _sub: sub,
            inbox,
            batch: std::cell::RefCell::new(Batch::new()),
        }
    };
    let sub_arm = session
        .declare_subscriber(keys.arm())
        .wait()
        .map_err(zerr("declare arm subscriber"))?;
    let _token = session
        .liveliness()
        .declare_token(keys.alive_plant())
        .wait()
        .map_err(zerr("declare liveliness token"))?;
    let _wire_tokens = wire.declare(session)?;
    let wire = std::cell::RefCell::new(wire);
    let put_state = |core: &mut PlantCore<B>| -> Result<(), Error> {
        wire.borrow_mut().put_state(&pub_state, core)
    };
    let stopped = || {
        stop.as_ref()
            .is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed))
    };
    let publish =
        |p: &zenoh::pubsub::Publisher<'_>, bytes: &[u8]| p.put(bytes).wait().map_err(zerr("put"));
    publish(&pub_status, core.status_message()?)?;
    tracing::info!(
        key = keys.base(),
        mode = ?core.cfg.mode,
        period_s = core.cfg.period,
        deadline_ms = core.deadline().as_secs_f64() * 1e3,
        "plant node serving"
    );

    let status_every = Duration::from_secs_f64(STATUS_PERIOD);
    // this process's threads and switches from the first command (read once)
    let mut process_start: Option<ProcessStats> = None;
    let mut note_start = |core: &PlantCore<B>| {
        if process_start.is_none() && core.counters.first_command_step.is_some() {
            process_start = ProcessStats::read();
        }
    };
    // waits for a re-arm after a fault, counting commands meanwhile
    let wait_rearm = |core: &mut PlantCore<B>| -> Result<bool, Error> {
        let give_up = core
            .cfg
            .rearm_timeout
            .map(|s| Instant::now() + Duration::from_secs_f64(s));
        let mut status_at = Instant::now() + status_every;
        loop {
            if stopped() {
                return Ok(false);
            }
            if Instant::now() >= status_at {
                publish(&pub_status, core.status_message()?)?;
                status_at += status_every;
            }
            take_filtered(core);
            cmds.drain(|b, at| {
                wire.borrow_mut().on_command(core, b, at);
            });
            if let Ok(Some(s)) = sub_arm.recv_timeout(Duration::from_millis(5))
                && let Ok(true) = core.on_arm(&s.payload().to_bytes())
            {
                return Ok(true);
            }
            if give_up.is_some_and(|g| Instant::now() >= g) {
                // the end, with its fault, for whoever waits on the status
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
    };

    if lockstep {
        let Commands::Channel(sub_cmd) = &cmds else {
            return Err(Error::Zenoh {
                what: "receive command",
                reason: "a lockstep node without its command channel".into(),
            });
        };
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
                            note_start(core);
                            core.advance_period()?;
                            continue 'run;
                        }
                        CommandOutcome::Refused => {
                            publish(&pub_status, core.status_message()?)?;
                            core.log_fault();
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
                            core.log_fault();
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
        put_state(core)?;
        let mut k: u32 = 0;
        let mut status_at = start + status_every;
        'rt: loop {
            let next = start + period * (k + 1);
            loop {
                if stopped() {
                    break 'rt;
                }
                // the next tick, or the watchdog's deadline if sooner
                // (absolute: no drift, no timer slack on the tick)
                let until = core.watchdog_at().map_or(next, |w| w.min(next));
                sleep_until(until);
                let mut refused = false;
                take_filtered(core);
                cmds.drain(|b, at| {
                    refused |= wire.borrow_mut().on_command(core, b, at) == CommandOutcome::Refused;
                });
                let now = Instant::now();
                // a refusal or the watchdog: the safe action at once
                if refused || core.check_watchdog(now) {
                    core.apply_now(wall_t(now).min(core.t + core.cfg.period))?;
                    publish(&pub_status, core.status_message()?)?;
                    core.log_fault();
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
            let lateness = Instant::now().saturating_duration_since(next);
            core.record_tick_lateness(lateness);
            let auto_rearms = core.auto_rearms();
            core.tick(lateness > period)?;
            k += 1;
            put_state(core)?;
            if core.auto_rearms() != auto_rearms {
                // re-armed by itself (PlantConfig::auto_rearm): said on the
                // status key, then logged (a log write must not delay either)
                publish(&pub_status, core.status_message()?)?;
                tracing::info!(
                    step = core.step,
                    rearms = core.counters.rearms,
                    auto_rearms = core.auto_rearms(),
                    "plant re-armed by itself after {} consecutive periods answered in time",
                    core.cfg.auto_rearm.unwrap_or(0)
                );
            }
            // the one read of /proc, in the period's slack after the state
            note_start(core);
            if core.is_final() {
                break;
            }
            let now = Instant::now();
            if now >= status_at {
                publish(&pub_status, core.status_message()?)?;
                while status_at <= now {
                    status_at += status_every;
                }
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
    let c = &core.counters;
    tracing::info!(
        step = core.step,
        commands_applied = c.commands_applied,
        rejected = c.rejected(),
        faults = c.faults,
        rearms = c.rearms,
        late_periods = c.late_periods,
        late_over_one_period = c.late_over_one_period,
        tick_overruns = c.tick_overruns,
        "plant run finished"
    );
    Ok(PlantReport {
        status: core.status(),
        step: core.step,
        timing: *core.timing(),
        process_end: process_start.and_then(|_| ProcessStats::read()),
        process_start,
        auto_rearms: core.auto_rearms(),
        inbox_overwritten: match &cmds {
            Commands::Inbox { inbox, .. } => inbox.overwritten(),
            Commands::Channel(_) => 0,
        },
    })
}
