//! The case studies across zenoh (feature `bridge`): a scenario's plant
//! served by a plant node, its controller run by a controller node, both
//! built from the file by [`crate::build`] — the same closed loop as the
//! local run, sampled at the bridge's rate — so that every runner's case
//! crosses the bridge without wiring of its own.
//!
//! Outputs of a remote run (`out`): `trace.csv` with the columns the local
//! sampled run has for `t`, the plant state, the commands and the reference
//! (same names and units), and `metrics.json` with the bridge's counters,
//! the case's own constraint judged on the remote trace ([`constraint_metrics`]) and,
//! for the demo in lockstep, `max_abs_diff_vs_local` against the local
//! sampled run of the same scenario at the same rate.

mod judge;

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use shri_bridge_zenoh::{
    ControllerCore, ControllerOptions, Credentials, Keys, LoopMode, PlantConfig, PlantCore,
    SafeAction, SessionConfig, Simulated, open_session, run_controller, run_plant,
};
use shri_core::Plant;
use shri_dynamics::Model;
use shri_plant::{Metrics, Trace};

pub use judge::{constraint_metrics, max_abs_diff};

use crate::scenario::Scenario;
use crate::system::System;
use crate::{CaseError, build};

/// How a bridged run is set up (the command line's bridge options, parsed).
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeOptions {
    /// Rig name: keys are `<prefix>/<rig>/state|command|status|arm`.
    pub rig: String,
    /// Key prefix.
    pub prefix: String,
    /// Lockstep or real time.
    pub mode: LoopMode,
    /// Controller rate (Hz); `None`: the file's sampled period.
    pub rate: Option<f64>,
    /// RK4 steps per period (`None`: the file's, else 4).
    pub substeps: Option<usize>,
    /// Watchdog deadline (s); `None`: max(10 ms, two periods) (real time), 1 s (lockstep).
    pub deadline: Option<f64>,
    /// The plant's safe action.
    pub safe: SafeSpec,
    /// Run length (s) instead of the file's.
    pub duration: Option<f64>,
    /// Controller node: on a plant fault, wait for the re-arm (not
    /// commanding, state frozen) instead of stopping with the fault.
    pub wait_rearm: bool,
    /// The real-time setup of the node's loop thread (`shri plant serve`;
    /// `shri control`: its thread items on the answering thread).
    pub rt: shri_bridge_zenoh::rt::RtSetup,
    /// Plant node, real time: re-arm by itself after a watchdog fault once
    /// this many periods in a row were answered in time
    /// (`PlantConfig::auto_rearm`); `None`: only `shri plant arm`.
    pub auto_rearm: Option<u32>,
    /// Speak ROS 2 (rmw_zenoh, ros2_control's topics) instead of shri's
    /// messages (feature `ros2`).
    pub ros2: Option<Ros2Options>,
}

/// Where the router of a ROS 2 host listens (`rmw_zenohd`'s default).
pub const DEFAULT_ROUTER: &str = "tcp/127.0.0.1:7447";

/// The endpoint of the native nodes when none is given.
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

/// A node on the ROS 2 wire (`--ros2`): its graph and its session.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Ros2Options {
    /// `ROS_DOMAIN_ID`.
    pub domain: u32,
    /// The namespace (`""`: the root).
    pub namespace: String,
    /// The forward-command controller: commands on
    /// `<namespace>/<controller>/commands`.
    pub controller: String,
    /// The zenoh router to be a client of ([`DEFAULT_ROUTER`] when no
    /// peer endpoint is given either).
    pub router: Option<String>,
}

impl Default for Ros2Options {
    fn default() -> Self {
        Self {
            domain: 0,
            namespace: String::new(),
            controller: "effort_controller".into(),
            router: None,
        }
    }
}

impl Default for BridgeOptions {
    fn default() -> Self {
        Self {
            rig: "rig".into(),
            prefix: "shri".into(),
            mode: LoopMode::Lockstep,
            rate: None,
            substeps: None,
            deadline: None,
            safe: SafeSpec::Zero,
            duration: None,
            wait_rearm: false,
            rt: shri_bridge_zenoh::rt::RtSetup::default(),
            auto_rearm: None,
            ros2: None,
        }
    }
}

/// The safe action, before the plant's size is known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SafeSpec {
    /// Zero command.
    Zero,
    /// `u = −g q̇` on the joint velocities.
    Damping(f64),
    /// A linear ramp of the last command to zero over this time (s).
    Brake(f64),
}

impl SafeSpec {
    /// Parses `zero`, `damping:G`, `brake:RAMP_S`.
    ///
    /// # Errors
    /// Anything else, naming what is accepted.
    pub fn parse(s: &str) -> Result<Self, CaseError> {
        let bad = || {
            CaseError(format!(
                "safe action '{s}': expected zero, damping:G, brake:S"
            ))
        };
        match s.split_once(':') {
            None if s == "zero" => Ok(SafeSpec::Zero),
            Some(("damping", g)) => Ok(SafeSpec::Damping(g.parse().map_err(|_| bad())?)),
            Some(("brake", r)) => Ok(SafeSpec::Brake(r.parse().map_err(|_| bad())?)),
            _ => Err(bad()),
        }
    }

    fn action(self, n_joints: usize) -> SafeAction {
        match self {
            SafeSpec::Zero => SafeAction::Zero,
            SafeSpec::Damping(g) => SafeAction::Damping {
                velocity_offset: n_joints,
                gains: vec![g; n_joints],
            },
            SafeSpec::Brake(ramp) => SafeAction::Brake { ramp },
        }
    }
}

/// A scenario file loaded for the bridge.
#[derive(Clone)]
pub struct Case {
    /// The scenario.
    pub scenario: Scenario,
    /// Its robot.
    pub model: Model,
}

impl Case {
    /// Reads a case file.
    ///
    /// # Errors
    /// An invalid file; measurement noise (the plant publishes `y` as it is).
    pub fn load(path: &Path) -> Result<Case, CaseError> {
        let (scenario, model) = crate::load(path)?;
        if scenario.noise.is_some() {
            return Err(CaseError(format!(
                "{}: measurement noise is not bridged (the plant publishes y as measured)",
                path.display()
            )));
        }
        // refuse an invalid file here, not in a node
        build(&scenario, &model)?;
        Ok(Case { scenario, model })
    }

    /// The case's name.
    pub fn name(&self) -> &str {
        &self.scenario.name
    }

    /// The loop sampled at `period` with `substeps`.
    ///
    /// # Errors
    /// As [`crate::build`].
    pub fn system(&self, period: f64, substeps: usize) -> Result<System, CaseError> {
        Ok(build(&self.scenario, &self.model)?.sampled(period, substeps))
    }
}

impl BridgeOptions {
    fn keys(&self) -> Result<Keys, CaseError> {
        Keys::new(&self.prefix, &self.rig).map_err(|e| CaseError(e.to_string()))
    }

    fn duration(&self, file: f64) -> Result<f64, CaseError> {
        match self.duration {
            Some(d) if d.is_finite() && d > 0.0 => Ok(d),
            Some(d) => Err(CaseError(format!("duration {d} must be positive"))),
            None => Ok(file),
        }
    }

    /// The sampling period and substeps of `case` under these options.
    ///
    /// # Errors
    /// A non-positive rate, or no rate for a file that is not sampled.
    pub fn period(&self, case: &Case) -> Result<(f64, usize), CaseError> {
        let file = case.scenario.sampled_period();
        let period = match (self.rate, file) {
            (Some(r), _) if r.is_finite() && r > 0.0 => 1.0 / r,
            (Some(r), _) => return Err(CaseError(format!("rate {r} must be positive"))),
            (None, Some((p, _))) => p,
            (None, None) => {
                return Err(CaseError(format!(
                    "{}: the file is not sampled: give a rate (Hz)",
                    case.name()
                )));
            }
        };
        let substeps = self.substeps.or(file.map(|f| f.1)).unwrap_or(4);
        Ok((period, substeps))
    }
}

fn bridge_err(e: shri_bridge_zenoh::Error) -> CaseError {
    CaseError(e.to_string())
}

/// The columns of a remote trace: `t`, states, commands, `r[i]`.
fn columns(p: &System) -> Vec<(String, String)> {
    let mut c = vec![("t".to_string(), "s".to_string())];
    c.extend(p.state_names.iter().cloned());
    c.extend(p.input_names.iter().cloned());
    c.extend((0..p.reference.n_channels()).map(|i| (format!("r[{i}]"), "-".to_string())));
    c
}

/// The local sampled run of the same loop, for comparison.
///
/// # Errors
/// As [`crate::build`].
pub fn local_sampled(
    case: &Case,
    period: f64,
    substeps: usize,
) -> Result<(Trace, Result<(), String>), CaseError> {
    let mut sim = case.system(period, substeps)?.simulation()?;
    let outcome = sim.run().map(|_| ()).map_err(|e| e.to_string());
    Ok((sim.trace().clone(), outcome))
}

/// The plant node's core of a simulated case.
type SimulatedCore = PlantCore<Simulated<Box<dyn Plant>>>;

fn plant_core(case: &Case, opts: &BridgeOptions) -> Result<(SimulatedCore, f64, usize), CaseError> {
    let (period, substeps) = opts.period(case)?;
    let p = case.system(period, substeps)?;
    let mut cfg = PlantConfig::new(opts.mode, period, substeps);
    cfg.duration = Some(opts.duration(p.duration)?);
    cfg.deadline = opts.deadline;
    cfg.auto_rearm = opts.auto_rearm;
    cfg.safe_action = opts.safe.action(p.input_names.len());
    let core = PlantCore::new(
        Simulated::new(p.plant, p.x0, substeps).map_err(bridge_err)?,
        cfg,
    )
    .map_err(bridge_err)?;
    Ok((core, period, substeps))
}

/// The session of a node: on the ROS 2 wire without an endpoint of its
/// own, a client of the router; else a peer on `endpoint` (listening,
/// or connecting with `connect`).
fn session_config(opts: &BridgeOptions, endpoint: Option<&str>, connect: bool) -> SessionConfig {
    match (&opts.ros2, endpoint) {
        (Some(r), None) => SessionConfig::client_of(r.router.as_deref().unwrap_or(DEFAULT_ROUTER)),
        (_, e) if connect => SessionConfig::connect_to(e.unwrap_or(DEFAULT_ENDPOINT)),
        (_, e) => SessionConfig::listen_on(e.unwrap_or(DEFAULT_ENDPOINT)),
    }
}

/// What the endpoint line says of a session.
fn session_text(s: &SessionConfig) -> String {
    if s.client {
        format!("a client of the router {}", s.connect.join(", "))
    } else if s.listen.is_empty() {
        s.connect.join(", ")
    } else {
        s.listen.join(", ")
    }
}

#[cfg(feature = "ros2")]
fn ros2_config(case: &Case, r: &Ros2Options, node: &str) -> shri_bridge_zenoh::ros2::Ros2Config {
    shri_bridge_zenoh::ros2::Ros2Config {
        domain: r.domain,
        namespace: r.namespace.clone(),
        controller: r.controller.clone(),
        node: node.into(),
        joints: case.model.joint_names().to_vec(),
    }
}

#[cfg(not(feature = "ros2"))]
fn no_ros2() -> CaseError {
    CaseError("--ros2: this build has no ROS 2 wire (shri-cases feature ros2)".into())
}

/// `shri plant serve`: serves the case's simulated plant on `listen` (or,
/// on the ROS 2 wire without it, as a client of the router) until the run
/// ends or `stop` is set (at the next period); the final status as JSON.
///
/// # Errors
/// An invalid file or options, a session that cannot open.
pub fn serve(
    file: &Path,
    opts: &BridgeOptions,
    listen: Option<&str>,
    dictionary: Option<std::path::PathBuf>,
    allow: Vec<String>,
    stop: Option<shri_bridge_zenoh::StopFlag>,
) -> Result<serde_json::Value, CaseError> {
    let case = Case::load(file)?;
    let keys = opts.keys()?;
    let (mut core, period, _) = plant_core(&case, opts)?;
    if let Some(d) = &dictionary {
        // it holds every user's password
        shri_bridge_zenoh::secret::check_private(d)
            .map_err(|e| CaseError(format!("--dictionary: {e}")))?;
    }
    let mut s = session_config(opts, listen, false);
    s.dictionary_file = dictionary;
    if !allow.is_empty() {
        s.authorised_users = Some(allow);
    }
    let session = open_session(s.to_zenoh(&keys).map_err(bridge_err)?).map_err(bridge_err)?;
    eprintln!(
        "plant '{}' serving {} on {} at {} Hz ({:?}{})",
        case.name(),
        keys.base(),
        session_text(&s),
        1.0 / period,
        opts.mode,
        if opts.ros2.is_some() { ", ROS 2" } else { "" }
    );
    let rt = opts.rt.apply();
    let report = match &opts.ros2 {
        None => run_plant(&session, &keys, &mut core, stop.clone()),
        #[cfg(feature = "ros2")]
        Some(r) => shri_bridge_zenoh::ros2::run_plant(
            &session,
            &keys,
            &ros2_config(&case, r, "shri_plant"),
            &mut core,
            stop.clone(),
        ),
        #[cfg(not(feature = "ros2"))]
        Some(_) => return Err(no_ros2()),
    }
    .map_err(bridge_err)?;
    let stopped = stop.is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed));
    let mut j = judge::status_json(&report.status);
    j["final_step"] = report.step.into();
    let periods = report
        .status
        .counters
        .first_command_step
        .map_or(0, |s| report.step.saturating_sub(s));
    j["timing_us"] = serde_json::json!({
        "round_trip": judge::histogram_json(&report.timing.round_trip),
        "tick_lateness": judge::histogram_json(&report.timing.tick_lateness),
    });
    j["process"] = judge::process_json(report.process_start, report.process_end, periods);
    j["inbox_overwritten"] = report.inbox_overwritten.into();
    j["auto_rearms"] = report.auto_rearms.into();
    j["rt_setup"] = rt.to_string().into();
    // ended by `stop` (SIGINT/SIGTERM in `shri plant serve`) before its end
    j["stopped_early"] = stopped.into();
    Ok(j)
}

/// What a controller run gives.
struct ControlRun {
    trace: Trace,
    /// Commands withheld on purpose (`drop_rate`).
    dropped: u64,
    report: Result<shri_bridge_zenoh::ControllerReport, shri_bridge_zenoh::Error>,
}

fn control_run(
    case: &Case,
    opts: &BridgeOptions,
    session: &shri_bridge_zenoh::zenoh::Session,
    drop_rate: f64,
    seed: u64,
    keep_trace: bool,
    stop: Option<shri_bridge_zenoh::StopFlag>,
) -> Result<ControlRun, CaseError> {
    let keys = opts.keys()?;
    let (period, substeps) = opts.period(case)?;
    let p = case.system(period, substeps)?;
    let cols = columns(&p);
    // the rows are allocated here, not in the loop (a run longer than the
    // file's says so with --duration); none when nothing is written
    let rows = if keep_trace {
        (opts.duration(p.duration)? / period).ceil() as usize + 2
    } else {
        0
    };
    let mut trace = Trace::new(cols, rows);
    let ny = p.plant.n_outputs();
    let nt = p.plant.n_states();
    if opts.ros2.is_some() && !(nt == ny && ny == 2 * case.model.nv()) {
        return Err(CaseError(format!(
            "{}: the ROS 2 wire drives joint-effort robots: a plant whose state and \
             measurement are [q; q̇] ({} entries); this one has {nt} states and {ny} outputs",
            case.name(),
            2 * case.model.nv()
        )));
    }
    let core = ControllerCore::new(p.controller, p.reference, p.xi0, period, ny, nt)
        .map_err(bridge_err)?;
    let lockstep = opts.mode == LoopMode::Lockstep;
    let copts = ControllerOptions {
        lockstep,
        plant_timeout: if lockstep {
            Duration::from_secs(3)
        } else {
            Duration::from_millis(500).max(Duration::from_secs_f64(20.0 * period))
        },
        connect_timeout: Duration::from_secs(10),
        wait_rearm: opts.wait_rearm,
        // SCHED_FIFO and pinning for the thread that runs the law (zenoh's
        // callback thread), at its first state
        rt: opts.rt.thread_part(),
    };
    let mut row = vec![0.0; trace.n_columns()];
    let mut rng = shri_core::rng::SplitMix64::new(seed);
    // counted here, not from the report: a run that stopped (a refusal,
    // a fault) dropped commands too
    let dropped = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
    let counter = dropped.clone();
    let drop_hook: Option<shri_bridge_zenoh::DropHook> = (drop_rate > 0.0).then(|| {
        Box::new(move |_| {
            let d = rng.uniform() < drop_rate;
            counter.fetch_add(u64::from(d), std::sync::atomic::Ordering::Relaxed);
            d
        }) as shri_bridge_zenoh::DropHook
    });
    let mut record = |r: &shri_bridge_zenoh::Row<'_>| {
        if !keep_trace {
            return;
        }
        row[0] = r.t;
        for (slot, v) in row[1..]
            .iter_mut()
            .zip(r.telemetry.iter().chain(r.u).chain(&r.r.pos))
        {
            *slot = *v;
        }
        trace.push_row(&row);
    };
    let (_, report) = match &opts.ros2 {
        None => run_controller(session, &keys, core, copts, stop, &mut record, drop_hook),
        #[cfg(feature = "ros2")]
        Some(r) => shri_bridge_zenoh::ros2::run_controller(
            session,
            &keys,
            &ros2_config(case, r, "shri_controller"),
            core,
            opts.duration(p.duration)?,
            copts,
            stop,
            &mut record,
            drop_hook,
        ),
        #[cfg(not(feature = "ros2"))]
        Some(_) => return Err(no_ros2()),
    };
    let dropped = dropped.load(std::sync::atomic::Ordering::Relaxed);
    Ok(ControlRun {
        trace,
        dropped,
        report,
    })
}

fn write_outputs(out: &Path, trace: &Trace, metrics: &Metrics) -> Result<(), CaseError> {
    let io = |p: &Path, e: std::io::Error| CaseError(format!("{}: {e}", p.display()));
    std::fs::create_dir_all(out).map_err(|e| io(out, e))?;
    let p = out.join("trace.csv");
    let f = std::fs::File::create(&p).map_err(|e| io(&p, e))?;
    trace
        .write_csv(std::io::BufWriter::new(f))
        .map_err(|e| io(&p, e))?;
    let json = metrics
        .to_json()
        .map_err(|name| CaseError(format!("metric '{name}' is not finite")))?;
    let p = out.join("metrics.json");
    std::fs::write(&p, json).map_err(|e| io(&p, e))
}

/// `shri control`: the case's controller node, connected to a plant node
/// at `connect`, with `trace.csv` and `metrics.json` into `out` if given,
/// until the run ends or `stop` is set; a line saying how it ended.
///
/// # Errors
/// An invalid file or options, a session that cannot open, a controller
/// that stopped (plant lost, refused, …).
pub fn control(
    file: &Path,
    opts: &BridgeOptions,
    connect: Option<&str>,
    credentials: Option<(String, String)>,
    out: Option<&Path>,
    drop_rate: f64,
    stop: Option<shri_bridge_zenoh::StopFlag>,
) -> Result<String, CaseError> {
    let case = Case::load(file)?;
    let keys = opts.keys()?;
    let mut s = session_config(opts, connect, true);
    s.credentials = credentials.map(|(user, password)| Credentials { user, password });
    let session = open_session(s.to_zenoh(&keys).map_err(bridge_err)?).map_err(bridge_err)?;
    // locked memory and idle latency for the process; the thread items go
    // to the answering thread (control_run)
    let rt = opts.rt.process_part().apply();
    let run = control_run(&case, opts, &session, drop_rate, 1, out.is_some(), stop)?;
    let mut m = Metrics::default();
    m.insert("rows", run.trace.n_rows() as f64);
    if let Ok(r) = &run.report {
        judge::counters_metrics(&mut m, &r.counters);
        m.insert("controller_dropped", run.dropped as f64);
    }
    if let Some(out) = out {
        let (period, substeps) = opts.period(&case)?;
        constraint_metrics(&case, &case.system(period, substeps)?, &run.trace, &mut m)?;
        write_outputs(out, &run.trace, &m)?;
    }
    let r = run.report.map_err(bridge_err)?;
    let mut line = format!(
        "controller: {} steps, last {:?}, finished {}",
        r.counters.commands_sent, r.last_step, r.finished
    );
    if r.counters.plant_faults > 0 {
        line += &format!(
            "; plant faults seen {}, re-arms {}, commands to a re-arming plant {}",
            r.counters.plant_faults, r.counters.plant_rearms, r.counters.probes
        );
    }
    let p = judge::process_json(r.process_start, r.process_end, r.counters.commands_sent);
    if !p.is_null() {
        line += &format!(
            "; process: {} threads, {:.2} wake-ups and {:.2} preemptions per period",
            p["threads_at_end"],
            p["wakeups_per_period"].as_f64().unwrap_or(f64::NAN),
            p["preemptions_per_period"].as_f64().unwrap_or(f64::NAN)
        );
    }
    if r.compute.count() > 0 {
        line += &format!(
            "; state to command: median ≤ {} µs, p99.9 ≤ {} µs, max {:.0} µs",
            r.compute.quantile_us(0.5),
            r.compute.quantile_us(0.999),
            r.compute.max_us()
        );
    }
    if opts.rt.process_part() != shri_bridge_zenoh::rt::RtSetup::default() {
        line += &format!("; process: {rt}");
    }
    if let Some(t) = &r.rt_setup {
        line += &format!("; answering thread: {t}");
    }
    Ok(line)
}

/// `shri plant arm`: re-arms the faulted plant node of `opts`' rig at
/// `connect` (an operator's decision after a fault: the plant then waits
/// for a first command again); a line saying what the plant reported.
///
/// # Errors
/// A session that cannot open, no plant on the rig, no status within 2 s.
pub fn arm(
    opts: &BridgeOptions,
    connect: &str,
    credentials: Option<(String, String)>,
) -> Result<String, CaseError> {
    use shri_bridge_zenoh::msg::{self, NodeState};
    use shri_bridge_zenoh::zenoh::Wait;
    let keys = opts.keys()?;
    let mut s = SessionConfig::connect_to(connect);
    s.credentials = credentials.map(|(user, password)| Credentials { user, password });
    let session = open_session(s.to_zenoh(&keys).map_err(bridge_err)?).map_err(bridge_err)?;
    let sub = session
        .declare_subscriber(keys.status())
        .wait()
        .map_err(|e| CaseError(format!("zenoh: {e}")))?;
    shri_bridge_zenoh::wait_for_token(&session, &keys.alive_plant(), Duration::from_secs(10))
        .map_err(bridge_err)?;
    let until = std::time::Instant::now() + Duration::from_secs(2);
    let mut sent = false;
    let mut last = None;
    while let Ok(Some(smp)) = sub.recv_deadline(until) {
        let Ok((_, st)) = msg::decode_status(&smp.payload().to_bytes()) else {
            continue;
        };
        match st.state {
            NodeState::Faulted if !sent => {
                shri_bridge_zenoh::send_arm(&session, &keys, msg::wall_ns()).map_err(bridge_err)?;
                sent = true;
            }
            NodeState::Armed | NodeState::Running if sent => {
                return Ok(format!(
                    "plant {} re-armed (last fault: {})",
                    keys.base(),
                    st.fault.map_or("none".into(), |f| f.to_string())
                ));
            }
            _ => {}
        }
        last = Some(st.state);
        if !sent && last != Some(NodeState::Faulted) {
            return Ok(format!(
                "plant {} is {:?}: nothing to re-arm",
                keys.base(),
                st.state
            ));
        }
    }
    Err(CaseError(format!(
        "plant {}: {} (last status {last:?})",
        keys.base(),
        if sent {
            "re-arm sent, but no status said the plant took it within 2 s"
        } else {
            "no status within 2 s"
        }
    )))
}

/// `shri bridge demo`: the plant node and the controller node in one
/// process over loopback TCP (two zenoh peer sessions), then the local
/// sampled run of the same scenario at the same rate for comparison.
///
/// # Errors
/// An invalid file or options, a session that cannot open, I/O failures.
pub fn demo(
    file: &Path,
    opts: &BridgeOptions,
    out: &Path,
    drop_rate: f64,
) -> Result<(), CaseError> {
    let case = Case::load(file)?;
    let keys = opts.keys()?;
    let port = shri_bridge_zenoh::free_local_port().map_err(|e| CaseError(e.to_string()))?;
    let ep = format!("tcp/127.0.0.1:{port}");
    let (mut core, period, substeps) = plant_core(&case, opts)?;
    let session = |c: SessionConfig| -> Result<_, CaseError> {
        open_session(c.to_zenoh(&keys).map_err(bridge_err)?).map_err(bridge_err)
    };
    let plant_session = session(SessionConfig::listen_on(ep.clone()))?;
    let ctrl_session = session(SessionConfig::connect_to(ep.clone()))?;
    let started = std::time::Instant::now();
    let stop = Arc::new(AtomicBool::new(false));
    let (plant_report, run) = std::thread::scope(|s| {
        let (case_c, opts_c, cs) = (case.clone(), opts.clone(), &ctrl_session);
        let ctl = s.spawn(move || control_run(&case_c, &opts_c, cs, drop_rate, 7, true, None));
        let p = run_plant(&plant_session, &keys, &mut core, Some(stop.clone()));
        let c = ctl.join();
        (p, c)
    });
    let wall = started.elapsed().as_secs_f64();
    let run = run.map_err(|_| CaseError("the controller thread panicked".into()))??;
    let mut m = Metrics::default();
    m.insert("rate_hz", 1.0 / period);
    m.insert("substeps", substeps as f64);
    m.insert("wall_time_s", wall);
    m.insert("rows", run.trace.n_rows() as f64);
    let completed = matches!(&run.report, Ok(r) if r.finished);
    m.insert("completed", if completed { 1.0 } else { 0.0 });
    // withheld on purpose: known whether or not the controller finished
    m.insert("controller_dropped", run.dropped as f64);
    if let Ok(r) = &run.report {
        judge::counters_metrics(&mut m, &r.counters);
    }
    if let Ok(p) = &plant_report {
        let c = &p.status.counters;
        m.insert("plant_states_published", c.states_published as f64);
        m.insert("plant_commands_applied", c.commands_applied as f64);
        m.insert("plant_rejected", c.rejected() as f64);
        m.insert("plant_retries", c.retries as f64);
        m.insert("plant_faults", c.faults as f64);
        m.insert("plant_late_over_one_period", c.late_over_one_period as f64);
    }
    // the local sampled run at the same rate (lockstep only: real time
    // is not meant to be identical)
    if opts.mode == LoopMode::Lockstep && opts.duration.is_none() {
        let (local, local_outcome) = local_sampled(&case, period, substeps)?;
        let (d, nr, nl, shared) = max_abs_diff(&run.trace, &local);
        m.insert("max_abs_diff_vs_local", d);
        m.insert("columns", run.trace.n_columns() as f64);
        m.insert("columns_compared_vs_local", shared as f64);
        m.insert("rows_local", nl as f64);
        m.insert(
            "local_completed",
            if local_outcome.is_ok() { 1.0 } else { 0.0 },
        );
        eprintln!(
            "{}: remote lockstep {nr} rows, local sampled {nl} rows at {} Hz: max |diff| = {d:e}",
            case.name(),
            1.0 / period
        );
    }
    constraint_metrics(&case, &case.system(period, substeps)?, &run.trace, &mut m)?;
    // the tracking metrics and figures a local run of the baseline writes
    let n = run
        .trace
        .names()
        .iter()
        .filter(|c| c.starts_with("r["))
        .count();
    for (k, v) in crate::baseline::tracking_metrics(&run.trace, n).0 {
        m.insert(k, v);
    }
    write_outputs(out, &run.trace, &m)?;
    judge::demo_figures(case.name(), &run.trace, n, out)?;
    if let Err(e) = &run.report {
        eprintln!("controller stopped: {e}");
    }
    plant_report.map_err(bridge_err)?;
    Ok(())
}
