//! `shri plant serve`, `shri control`, `shri bridge demo`, `shri bridge bench`:
//! case studies across zenoh (shri-bridge-zenoh).
//!
//! A case file is turned into its plant, controller, reference and initial
//! states ([`Parts`]) for scenario files (`tan-blf`, `sec-blf` and shri-plant's own
//! kinds) and chapter-6 files (`runner = "assist-as-needed"` with the
//! §6.6 human). Each node builds its own parts from the file, so nothing
//! crosses threads or processes but messages.
//!
//! Outputs of a remote run (`--out DIR`): `trace.csv` with the columns the
//! local sampled run has for `t`, the plant state, the commands and the
//! reference (same names and units), and `metrics.json` with the bridge's
//! counters and, for the demo, `max_abs_diff_vs_local` against the local
//! sampled run of the same scenario at the same rate.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use shri::cases;
use shri_aan::{AanConfig, AanController, CentreLayout, NetworkConfig, WeightLaw};
use shri_blf::{BoundSource, Bounds, Interval, TanBlfConfig, TanBlfController};
use shri_bridge_zenoh::{
    ControllerCore, ControllerOptions, Credentials, Keys, LoopMode, PlantConfig, PlantCore,
    SafeAction, SessionConfig, Simulated, open_session, run_controller, run_plant,
};
use shri_core::{Analytic, Controller, Plant, Reference, ReferenceSource, Term};
use shri_dynamics::Model;
use shri_plant::patient::ErrorNormTorque;
use shri_plant::scenario::{ModeSpec, Scenario};
use shri_plant::{Metrics, Mode, RigidArm, SimConfig, Simulation, Trace};

use crate::CliError;

/// A plant chosen at run time (shri-core implements `Plant` for boxes).
pub type DynPlant = Box<dyn Plant>;

/// A controller chosen at run time.
pub type DynController = Box<dyn Controller>;

/// A case's closed loop in pieces.
pub struct Parts {
    /// The plant.
    pub plant: DynPlant,
    /// The controller.
    pub controller: DynController,
    /// The reference.
    pub reference: Analytic,
    /// Initial plant state.
    pub x0: Vec<f64>,
    /// Initial controller state.
    pub xi0: Vec<f64>,
    /// Duration (s).
    pub duration: f64,
    /// Trace names and units of the plant states.
    pub state_names: Vec<(String, String)>,
    /// Trace names and units of the commands.
    pub input_names: Vec<(String, String)>,
}

/// A case file, loaded (built once per run: its size does not matter).
#[derive(Clone)]
#[allow(clippy::large_enum_variant)]
pub enum Case {
    /// A scenario file (`tan-blf`, `sec-blf`, or a kind shri-plant builds).
    Scenario {
        /// The scenario.
        scenario: Scenario,
        /// Its robot.
        model: Model,
    },
    /// A chapter-6 file.
    Ch6(cases::ch6::Ch6Scenario),
}

fn err(path: &Path, e: impl std::fmt::Display) -> CliError {
    CliError(format!("{}: {e}", path.display()))
}

impl Case {
    /// Reads a case file.
    pub fn load(path: &Path) -> Result<Case, CliError> {
        let text = std::fs::read_to_string(path).map_err(|e| err(path, e))?;
        let runner = toml::from_str::<toml::Table>(&text)
            .ok()
            .and_then(|t| t.get("runner").and_then(|r| r.as_str()).map(str::to_owned));
        match runner.as_deref() {
            Some("assist-as-needed") => {
                let sc: cases::ch6::Ch6Scenario =
                    toml::from_str(&text).map_err(|e| err(path, e.to_string().trim()))?;
                if !matches!(sc.human, cases::ch6::HumanToml::Thesis { .. }) {
                    return Err(err(
                        path,
                        "the bridge runs the §6.6 human (kind = \"thesis\") only",
                    ));
                }
                Ok(Case::Ch6(sc))
            }
            Some(other) => Err(err(path, format!("runner '{other}' is not bridged"))),
            None => {
                let (scenario, model) = cases::load(path).map_err(CliError::from)?;
                if scenario.noise.is_some() {
                    return Err(err(
                        path,
                        "measurement noise is not bridged (the plant publishes y as measured)",
                    ));
                }
                Ok(Case::Scenario { scenario, model })
            }
        }
    }

    /// The case's name.
    pub fn name(&self) -> &str {
        match self {
            Case::Scenario { scenario, .. } => &scenario.name,
            Case::Ch6(sc) => &sc.name,
        }
    }

    /// The sampling period a file asks for (sampled scenarios), if any.
    pub fn file_period(&self) -> Option<(f64, usize)> {
        match self {
            Case::Scenario { scenario, .. } => match scenario.mode {
                ModeSpec::Sampled { period, substeps } => Some((period, substeps)),
                _ => None,
            },
            Case::Ch6(_) => None,
        }
    }

    /// The scenario with its mode set to sampled at `period`.
    fn sampled(&self, period: f64, substeps: usize) -> Case {
        let mut c = self.clone();
        if let Case::Scenario { scenario, .. } = &mut c {
            scenario.mode = ModeSpec::Sampled { period, substeps };
        }
        c
    }

    /// Builds the closed loop's pieces.
    pub fn parts(&self, period: f64, substeps: usize) -> Result<Parts, CliError> {
        match self.sampled(period, substeps) {
            Case::Scenario { scenario, model } => scenario_parts(&scenario, &model),
            Case::Ch6(sc) => ch6_parts(&sc),
        }
    }
}

fn names_of(trace: &Trace, from: usize, n: usize) -> Vec<(String, String)> {
    (from..from + n)
        .map(|i| (trace.names()[i].clone(), trace.units()[i].clone()))
        .collect()
}

/// A built simulation taken apart for the bridge's two nodes.
fn split<P: Plant, C: Controller + 'static>(
    sim: Simulation<P, C, Analytic>,
    xi0: Vec<f64>,
) -> (P, DynController, Analytic, Vec<f64>, Trace) {
    let trace = sim.trace().clone();
    let Simulation {
        plant,
        controller,
        reference,
        ..
    } = sim;
    (plant, Box::new(controller), reference, xi0, trace)
}

fn scenario_parts(s: &Scenario, model: &Model) -> Result<Parts, CliError> {
    let e = |e: &dyn std::fmt::Display| CliError(format!("{}: {e}", s.name));
    let n = model.n_joints();
    let (plant, controller, reference, xi0, trace) = match s.controller_kind() {
        Some("tan-blf") => {
            let cfg: TanBlfConfig = s.controller_as().map_err(|x| e(&x))?;
            let spec: cases::tan_blf::ConstraintsSpec = s.constraints_as().map_err(|x| e(&x))?;
            let bounds = Bounds::new(spec.laws, spec.centre).map_err(|x| e(&x))?;
            let c = TanBlfController::new(cfg, bounds).map_err(|x| e(&x))?;
            let xi0 = c.initial_state();
            split(s.build_with(model, c, xi0.clone()).map_err(|x| e(&x))?, xi0)
        }
        Some("sec-blf") => {
            let setup = cases::sec_blf::Ch3Setup::new(s, model, None).map_err(|x| e(&x))?;
            let c = setup.controller(model).map_err(|x| e(&x))?;
            let xi0 = c.initial_state(&s.initial.qd);
            split(s.build_with(model, c, xi0.clone()).map_err(|x| e(&x))?, xi0)
        }
        _ => {
            let sim = s.build(model).map_err(|x| e(&x))?;
            let xi0 = vec![0.0; sim.controller.n_states()];
            split(sim, xi0)
        }
    };
    let nx = plant.n_states();
    let nu = plant.n_inputs();
    let mut x0 = s.initial.q.clone();
    x0.extend(&s.initial.qd);
    if s.motors.is_some() {
        x0.extend(s.initial.current.clone().unwrap_or_else(|| vec![0.0; n]));
    }
    if x0.len() != nx {
        return Err(e(&format!("x0 has {} entries for {nx} states", x0.len())));
    }
    Ok(Parts {
        state_names: names_of(&trace, 1, nx),
        input_names: names_of(&trace, 1 + nx, nu),
        plant: Box::new(plant),
        controller,
        reference,
        x0,
        xi0,
        duration: s.duration,
    })
}

fn ch6_parts(sc: &cases::ch6::Ch6Scenario) -> Result<Parts, CliError> {
    let e = |e: &dyn std::fmt::Display| CliError(format!("{}: {e}", sc.name));
    let urdf = shri_dynamics::robots::ALL
        .iter()
        .find(|(n, _)| *n == sc.robot)
        .map(|(_, u)| *u)
        .ok_or_else(|| e(&format!("unknown bundled robot '{}'", sc.robot)))?;
    let nominal = Model::from_urdf_str(urdf).map_err(|x| e(&x))?;
    let n = nominal.n_joints();
    if sc.q0.len() != n || sc.qd0.len() != n || sc.reference.len() != n {
        return Err(e(&format!("q0, qd0 and reference need {n} entries")));
    }
    let mut truth = nominal.clone();
    for body in 1..=n {
        truth
            .scale_body_inertia(body, sc.plant_inertia_scale)
            .map_err(|x| e(&x))?;
    }
    let reference = Analytic {
        channels: sc
            .reference
            .iter()
            .map(|r| {
                (
                    r.offset,
                    vec![Term {
                        sine: true,
                        amplitude: r.amplitude,
                        omega: r.omega,
                        phase: r.phase,
                        rate: 0.0,
                    }],
                )
            })
            .collect(),
    };
    let cases::ch6::HumanToml::Thesis { bias, k_e, k_ed } = sc.human else {
        return Err(e(&"only the §6.6 human is bridged"));
    };
    let human = ErrorNormTorque::new(reference.clone(), bias, k_e, k_ed).map_err(|x| e(&x))?;
    let plant = RigidArm::new(truth).with_joint_force(human.into_joint_force());
    let law = match sc.law {
        cases::ch6::LawKind::AssistAsNeeded => WeightLaw::AssistAsNeeded {
            gamma: sc.gamma,
            iota: sc.iota,
            sigma: sc.sigma,
        },
        cases::ch6::LawKind::Plain => WeightLaw::Plain {
            gamma: sc.gamma,
            sigma: sc.sigma,
        },
    };
    let network = NetworkConfig {
        n_nodes: sc.network.n_nodes,
        width: sc.network.width,
        layout: CentreLayout::Diagonal {
            lo: sc.network.lo,
            hi: sc.network.hi,
        },
    };
    let cfg = AanConfig::with_scalar_gains(n, sc.k, sc.q_weight, law, network);
    let ctrl = AanController::new(nominal, cfg).map_err(|x| e(&x))?;
    let xi0 = ctrl.initial_state();
    Ok(Parts {
        plant: Box::new(plant),
        controller: Box::new(ctrl),
        reference,
        x0: [sc.q0.clone(), sc.qd0.clone()].concat(),
        xi0,
        duration: sc.tf,
        state_names: (1..=n)
            .map(|j| (format!("q[{j}]"), "rad".to_string()))
            .chain((1..=n).map(|j| (format!("qd[{j}]"), "rad/s".to_string())))
            .collect(),
        input_names: (1..=n)
            .map(|j| (format!("tau[{j}]"), "N m".to_string()))
            .collect(),
    })
}

/// The columns of a remote trace: `t`, states, commands, `r[i]`.
fn columns(p: &Parts) -> Vec<(String, String)> {
    let mut c = vec![("t".to_string(), "s".to_string())];
    c.extend(p.state_names.iter().cloned());
    c.extend(p.input_names.iter().cloned());
    c.extend((0..p.reference.channels.len()).map(|i| (format!("r[{i}]"), "-".to_string())));
    c
}

/// The local sampled run of the same parts (`shri_plant::Simulation`).
pub fn local_sampled(
    case: &Case,
    period: f64,
    substeps: usize,
) -> Result<(Trace, Result<(), String>), CliError> {
    let p = case.parts(period, substeps)?;
    let cfg = SimConfig {
        duration: p.duration,
        mode: Mode::Sampled { period, substeps },
        x0: p.x0,
        xi0: p.xi0,
        noise: None,
        state_names: Some(p.state_names),
        input_names: Some(p.input_names),
    };
    let mut sim = Simulation::new(p.plant, p.controller, p.reference, cfg)
        .map_err(|e| CliError(e.to_string()))?;
    let outcome = sim.run().map(|_| ()).map_err(|e| e.to_string());
    Ok((sim.trace().clone(), outcome))
}

/// Bridge options shared by the subcommands.
#[derive(Debug, Clone, clap::Args)]
pub struct BridgeArgs {
    /// Rig name: keys are `<prefix>/<rig>/state|command|status|arm`.
    #[arg(long, default_value = "rig")]
    pub rig: String,
    /// Key prefix.
    #[arg(long, default_value = "shri")]
    pub prefix: String,
    /// lockstep or real-time.
    #[arg(long, default_value = "lockstep")]
    pub mode: String,
    /// Controller rate (Hz); default: the file's sampled period.
    #[arg(long)]
    pub rate: Option<f64>,
    /// RK4 steps per period (default: the file's, else 4).
    #[arg(long)]
    pub substeps: Option<usize>,
    /// Watchdog deadline (s); default two periods (real time), 1 s (lockstep).
    #[arg(long)]
    pub deadline: Option<f64>,
    /// Safe action: zero, damping:GAIN (on the joint velocities), brake:RAMP_S.
    #[arg(long, default_value = "zero")]
    pub safe: String,
    /// Run length (s) instead of the file's.
    #[arg(long)]
    pub duration: Option<f64>,
}

impl BridgeArgs {
    fn keys(&self) -> Result<Keys, CliError> {
        Keys::new(&self.prefix, &self.rig).map_err(CliError::from)
    }
    fn mode(&self) -> Result<LoopMode, CliError> {
        match self.mode.as_str() {
            "lockstep" => Ok(LoopMode::Lockstep),
            "real-time" | "realtime" => Ok(LoopMode::RealTime),
            m => Err(CliError(format!(
                "--mode '{m}': expected lockstep or real-time"
            ))),
        }
    }
    fn duration(&self, file: f64) -> Result<f64, CliError> {
        match self.duration {
            Some(d) if d.is_finite() && d > 0.0 => Ok(d),
            Some(d) => Err(CliError(format!("--duration {d} must be positive"))),
            None => Ok(file),
        }
    }
    fn period(&self, case: &Case) -> Result<(f64, usize), CliError> {
        let file = case.file_period();
        let period = match (self.rate, file) {
            (Some(r), _) if r.is_finite() && r > 0.0 => 1.0 / r,
            (Some(r), _) => return Err(CliError(format!("--rate {r} must be positive"))),
            (None, Some((p, _))) => p,
            (None, None) => {
                return Err(CliError(format!(
                    "{}: the file is not sampled: give --rate HZ",
                    case.name()
                )));
            }
        };
        let substeps = self.substeps.or(file.map(|f| f.1)).unwrap_or(4);
        Ok((period, substeps))
    }
    fn safe_action(&self, n_joints: usize) -> Result<SafeAction, CliError> {
        let bad = || {
            CliError(format!(
                "--safe '{}': expected zero, damping:G, brake:S",
                self.safe
            ))
        };
        match self.safe.split_once(':') {
            None if self.safe == "zero" => Ok(SafeAction::Zero),
            Some(("damping", g)) => Ok(SafeAction::Damping {
                velocity_offset: n_joints,
                gains: vec![g.parse().map_err(|_| bad())?; n_joints],
            }),
            Some(("brake", s)) => Ok(SafeAction::Brake {
                ramp: s.parse().map_err(|_| bad())?,
            }),
            _ => Err(bad()),
        }
    }
}

fn plant_core(
    case: &Case,
    args: &BridgeArgs,
) -> Result<(PlantCore<Simulated<DynPlant>>, f64, usize), CliError> {
    let (period, substeps) = args.period(case)?;
    let p = case.parts(period, substeps)?;
    let mut cfg = PlantConfig::new(args.mode()?, period, substeps);
    cfg.duration = Some(args.duration(p.duration)?);
    cfg.deadline = args.deadline;
    cfg.safe_action = args.safe_action(p.input_names.len())?;
    let core = PlantCore::new(Simulated::new(p.plant, p.x0, substeps)?, cfg)?;
    Ok((core, period, substeps))
}

/// `shri plant serve`.
pub fn serve(
    file: &Path,
    args: &BridgeArgs,
    listen: &str,
    dictionary: Option<PathBuf>,
    allow: Vec<String>,
) -> Result<(), CliError> {
    let case = Case::load(file)?;
    let keys = args.keys()?;
    let (mut core, period, _) = plant_core(&case, args)?;
    let mut s = SessionConfig::listen_on(listen);
    s.dictionary_file = dictionary;
    if !allow.is_empty() {
        s.authorised_users = Some(allow);
    }
    let session = open_session(s.to_zenoh(&keys)?)?;
    eprintln!(
        "plant '{}' serving {} on {listen} at {} Hz ({})",
        case.name(),
        keys.base(),
        1.0 / period,
        args.mode
    );
    let report = run_plant(&session, &keys, &mut core, None)?;
    println!(
        "{}",
        serde_json::to_string(&status_json(&report.status)).map_err(CliError::from)?
    );
    Ok(())
}

fn status_json(s: &shri_bridge_zenoh::msg::Status) -> serde_json::Value {
    let c = &s.counters;
    serde_json::json!({
        "state": format!("{:?}", s.state),
        "fault": s.fault.map(|f| serde_json::json!({
            "kind": format!("{:?}", f.kind), "step": f.step, "t": f.t,
            "since_last_command_ms": f.since_last_command_ns as f64 / 1e6,
        })),
        "states_published": c.states_published,
        "commands_received": c.commands_received,
        "commands_applied": c.commands_applied,
        "rejected": c.rejected(),
        "rejected_corrupt": c.rejected_corrupt,
        "rejected_size": c.rejected_size,
        "rejected_non_finite": c.rejected_non_finite,
        "rejected_out_of_order": c.rejected_out_of_order,
        "rejected_stale": c.rejected_stale,
        "ignored_while_faulted": c.ignored_while_faulted,
        "refusals": c.refusals,
        "faults": c.faults,
        "rearms": c.rearms,
        "late_periods": c.late_periods,
        "late_over_one_period": c.late_over_one_period,
        "tick_overruns": c.tick_overruns,
        "retries": c.retries,
    })
}

/// What a controller run gives.
struct ControlRun {
    trace: Trace,
    /// Commands withheld on purpose (`--drop-rate`).
    dropped: u64,
    report: Result<shri_bridge_zenoh::ControllerReport, shri_bridge_zenoh::Error>,
}

fn control_run(
    case: &Case,
    args: &BridgeArgs,
    session: &shri_bridge_zenoh::zenoh::Session,
    drop_rate: f64,
    seed: u64,
) -> Result<ControlRun, CliError> {
    let keys = args.keys()?;
    let (period, substeps) = args.period(case)?;
    let p = case.parts(period, substeps)?;
    let cols = columns(&p);
    let rows = (args.duration(p.duration)? / period).ceil() as usize + 2;
    let mut trace = Trace::new(cols, rows);
    let ny = p.plant.n_outputs();
    let nt = p.plant.n_states();
    let mut core = ControllerCore::new(p.controller, p.reference, p.xi0, period, ny, nt)?;
    let lockstep = args.mode()? == LoopMode::Lockstep;
    let opts = ControllerOptions {
        lockstep,
        plant_timeout: if lockstep {
            Duration::from_secs(3)
        } else {
            Duration::from_millis(500).max(Duration::from_secs_f64(20.0 * period))
        },
        connect_timeout: Duration::from_secs(10),
    };
    let mut row = vec![0.0; trace.n_columns()];
    let mut rng = shri_core::rng::SplitMix64::new(seed);
    let mut dropped = 0u64;
    let report = run_controller(
        session,
        &keys,
        &mut core,
        opts,
        None,
        &mut |r| {
            row[0] = r.t;
            for (slot, v) in row[1..]
                .iter_mut()
                .zip(r.telemetry.iter().chain(r.u).chain(&r.r.pos))
            {
                *slot = *v;
            }
            trace.push_row(&row);
        },
        &mut |_| {
            let d = drop_rate > 0.0 && rng.uniform() < drop_rate;
            dropped += u64::from(d);
            d
        },
    );
    Ok(ControlRun {
        trace,
        dropped,
        report,
    })
}

fn write_outputs(out: &Path, trace: &Trace, metrics: &Metrics) -> Result<(), CliError> {
    std::fs::create_dir_all(out).map_err(|e| err(out, e))?;
    let p = out.join("trace.csv");
    let f = std::fs::File::create(&p).map_err(|e| err(&p, e))?;
    trace
        .write_csv(std::io::BufWriter::new(f))
        .map_err(|e| err(&p, e))?;
    let json = metrics
        .to_json()
        .map_err(|name| CliError(format!("metric '{name}' is not finite")))?;
    let p = out.join("metrics.json");
    std::fs::write(&p, json).map_err(|e| err(&p, e))
}

/// `shri control`.
pub fn control(
    file: &Path,
    args: &BridgeArgs,
    connect: &str,
    credentials: Option<(String, String)>,
    out: Option<&Path>,
    drop_rate: f64,
) -> Result<(), CliError> {
    let case = Case::load(file)?;
    let keys = args.keys()?;
    let mut s = SessionConfig::connect_to(connect);
    s.credentials = credentials.map(|(user, password)| Credentials { user, password });
    let session = open_session(s.to_zenoh(&keys)?)?;
    let run = control_run(&case, args, &session, drop_rate, 1)?;
    let mut m = Metrics::default();
    m.insert("rows", run.trace.n_rows() as f64);
    if let Ok(r) = &run.report {
        counters_metrics(&mut m, &r.counters);
        m.insert("controller_dropped", run.dropped as f64);
    }
    if let Some(out) = out {
        let (period, substeps) = args.period(&case)?;
        constraint_metrics(&case, &case.parts(period, substeps)?, &run.trace, &mut m)?;
        write_outputs(out, &run.trace, &m)?;
    }
    let r = run.report?;
    eprintln!(
        "controller: {} steps, last {:?}, finished {}",
        r.counters.commands_sent, r.last_step, r.finished
    );
    Ok(())
}

fn counters_metrics(m: &mut Metrics, c: &shri_bridge_zenoh::ControllerCounters) {
    m.insert("controller_states_received", c.states_received as f64);
    m.insert("controller_commands_sent", c.commands_sent as f64);
    m.insert("controller_repeats", c.repeats as f64);
    m.insert("controller_rejected", c.rejected as f64);
    m.insert("controller_skipped", c.skipped as f64);
}

/// The largest difference between the shared columns of two traces
/// (by name), over the rows both have; the row counts; how many of `a`'s
/// columns `b` has (all of them, for the comparison to mean anything).
/// A non-finite difference counts as `∞`.
pub fn max_abs_diff(a: &Trace, b: &Trace) -> (f64, usize, usize, usize) {
    let mut d = 0.0f64;
    let mut shared = 0;
    let rows = a.n_rows().min(b.n_rows());
    for (ca, name) in a.names().iter().enumerate() {
        if let Some(cb) = b.column_index(name) {
            shared += 1;
            for (x, y) in a.column(ca).zip(b.column(cb)).take(rows) {
                let e = (x - y).abs();
                d = if e.is_nan() { f64::INFINITY } else { d.max(e) };
            }
        }
    }
    (d, a.n_rows(), b.n_rows(), shared)
}

/// The constraint metrics of a remote trace, under the names the case's
/// own run writes, so that a run across zenoh is judged as the local one:
/// for a `tan-blf` scenario `max_abs_xi` and `max_abs_xi_<j>`, with
/// `ξ = e/k_hi` for `e ≥ 0` and `e/k_lo` below (ERRATA ch. 2), from its
/// bounds and reference at each row; for a `sec-blf` scenario with a
/// constant velocity limit `max_velocity_ratio` and `max_velocity_ratio_<j>`,
/// the largest `|q̇ᵢ|/k_vᵢ`. Nothing for other cases. A non-finite value
/// counts as a crossing (`∞`).
///
/// # Errors
/// A column of the plant state missing from the trace, invalid constraints.
pub fn constraint_metrics(
    case: &Case,
    parts: &Parts,
    trace: &Trace,
    m: &mut Metrics,
) -> Result<(), CliError> {
    let Case::Scenario { scenario, model } = case else {
        return Ok(());
    };
    let e = |x: &dyn std::fmt::Display| CliError(format!("{}: {x}", scenario.name));
    let n = model.n_joints();
    let col = |name: &str| -> Result<Vec<f64>, CliError> {
        let i = trace
            .column_index(name)
            .ok_or_else(|| e(&format!("no column '{name}' in the remote trace")))?;
        Ok(trace.column(i).collect())
    };
    let worse = |w: f64, v: f64| {
        if v.is_finite() {
            w.max(v)
        } else {
            f64::INFINITY
        }
    };
    let (key, worst) = match scenario.controller_kind() {
        Some("tan-blf") => {
            let spec: cases::tan_blf::ConstraintsSpec =
                scenario.constraints_as().map_err(|x| e(&x))?;
            let bounds = Bounds::new(spec.laws, spec.centre).map_err(|x| e(&x))?;
            let t = col("t")?;
            let q = (0..n)
                .map(|j| col(&parts.state_names[j].0))
                .collect::<Result<Vec<_>, _>>()?;
            let mut r = Reference::new(n);
            let mut iv = vec![Interval::default(); n];
            let mut worst = vec![0.0f64; n];
            for (k, &tk) in t.iter().enumerate() {
                parts.reference.eval(tk, &mut r);
                bounds.eval(tk, &r, &mut iv);
                for j in 0..n {
                    let err = q[j][k] - r.pos[j];
                    let d = iv[j].distances(r.pos[j], r.vel[j]);
                    let xi = if err >= 0.0 {
                        err / d.k_hi
                    } else {
                        -err / d.k_lo
                    };
                    worst[j] = worse(worst[j], xi);
                }
            }
            ("max_abs_xi", worst)
        }
        Some("sec-blf") => {
            let setup = cases::sec_blf::Ch3Setup::new(scenario, model, None).map_err(|x| e(&x))?;
            let (Some(kv), None) = (setup.cons.velocity_limit, setup.cons.laws) else {
                return Ok(());
            };
            let mut worst = vec![0.0f64; n];
            for (j, w) in worst.iter_mut().enumerate() {
                for v in col(&parts.state_names[n + j].0)? {
                    *w = worse(*w, v.abs() / kv[j]);
                }
            }
            ("max_velocity_ratio", worst)
        }
        _ => return Ok(()),
    };
    for (j, w) in worst.iter().enumerate() {
        m.insert(format!("{key}_{j}"), *w);
    }
    m.insert(key, worst.iter().copied().fold(0.0, worse));
    Ok(())
}

/// `shri bridge demo`: the plant node and the controller node in one
/// process over loopback TCP (two zenoh peer sessions), then the local
/// sampled run of the same scenario at the same rate for comparison.
pub fn demo(file: &Path, args: &BridgeArgs, out: &Path, drop_rate: f64) -> Result<(), CliError> {
    let case = Case::load(file)?;
    let keys = args.keys()?;
    let port = shri_bridge_zenoh::free_local_port().map_err(CliError::from)?;
    let ep = format!("tcp/127.0.0.1:{port}");
    let (mut core, period, substeps) = plant_core(&case, args)?;
    let plant_session = open_session(SessionConfig::listen_on(ep.clone()).to_zenoh(&keys)?)?;
    let ctrl_session = open_session(SessionConfig::connect_to(ep.clone()).to_zenoh(&keys)?)?;
    let started = std::time::Instant::now();
    let stop = Arc::new(AtomicBool::new(false));
    let (plant_report, run) = std::thread::scope(|s| {
        let (case_c, args_c, cs) = (case.clone(), args.clone(), &ctrl_session);
        let ctl = s.spawn(move || control_run(&case_c, &args_c, cs, drop_rate, 7));
        let p = run_plant(&plant_session, &keys, &mut core, Some(stop.clone()));
        let c = ctl.join();
        (p, c)
    });
    let wall = started.elapsed().as_secs_f64();
    let run = run.map_err(|_| CliError("the controller thread panicked".into()))??;
    let mut m = Metrics::default();
    m.insert("rate_hz", 1.0 / period);
    m.insert("substeps", substeps as f64);
    m.insert("wall_time_s", wall);
    m.insert("rows", run.trace.n_rows() as f64);
    let completed = matches!(&run.report, Ok(r) if r.finished);
    m.insert("completed", if completed { 1.0 } else { 0.0 });
    if let Ok(r) = &run.report {
        counters_metrics(&mut m, &r.counters);
        m.insert("controller_dropped", run.dropped as f64);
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
    if args.mode()? == LoopMode::Lockstep && args.duration.is_none() {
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
    constraint_metrics(&case, &case.parts(period, substeps)?, &run.trace, &mut m)?;
    // the tracking metrics and figures `shri sim` writes for a scenario
    let n = run
        .trace
        .names()
        .iter()
        .filter(|c| c.starts_with("r["))
        .count();
    for (k, v) in shri_plant::scenario::tracking_metrics(&run.trace, n).0 {
        m.insert(k, v);
    }
    write_outputs(out, &run.trace, &m)?;
    demo_figures(case.name(), &run.trace, n, out)?;
    if let Err(e) = &run.report {
        eprintln!("controller stopped: {e}");
    }
    plant_report?;
    Ok(())
}

/// `positions.png` (the first `n` state columns against the reference) and
/// `inputs.png` (the commands) of a remote run, as `shri sim` draws them.
fn demo_figures(name: &str, trace: &Trace, n: usize, out: &Path) -> Result<(), CliError> {
    use shri_plant::plot::{PlotSpec, plot_png};
    let names = trace.names();
    let units = trace.units();
    let n_states = names.len().saturating_sub(1 + 2 * n);
    if n == 0 || trace.n_rows() < 2 {
        return Ok(());
    }
    let cols = |from: usize| -> Vec<(String, String)> {
        (from..from + n)
            .map(|c| (names[c].clone(), names[c].clone()))
            .collect()
    };
    let unit = |from: usize| -> String {
        let mut u: Vec<&str> = (from..from + n).map(|c| units[c].as_str()).collect();
        u.dedup();
        u.join(", ")
    };
    // the joint of column `c` (`q[joint1]` → `joint1`), to name the
    // references `r[j]` (which are indexed from 0) after the same joints
    let joint = |c: usize| -> String {
        let s = names[c].as_str();
        match (s.find('['), s.rfind(']')) {
            (Some(a), Some(b)) if b > a => s[a + 1..b].to_owned(),
            _ => s.to_owned(),
        }
    };
    let refs: Vec<(String, String)> = (0..n)
        .map(|j| {
            (
                names[1 + n_states + n + j].clone(),
                format!("q_d[{}]", joint(1 + j)),
            )
        })
        .collect();
    let figures = [
        (
            "positions.png",
            PlotSpec {
                title: format!("{name} (over zenoh): positions (solid) and references (dashed)"),
                y_label: format!("q ({})", unit(1)),
                series: cols(1),
                dashed: refs,
                size: (900, 500),
                x_axis: None,
                hlines: vec![],
            },
        ),
        (
            "inputs.png",
            PlotSpec {
                title: format!("{name} (over zenoh): commands"),
                y_label: format!("u ({})", unit(1 + n_states)),
                series: cols(1 + n_states),
                dashed: vec![],
                size: (900, 500),
                x_axis: None,
                hlines: vec![],
            },
        ),
    ];
    for (file, spec) in &figures {
        plot_png(trace, spec, &out.join(file)).map_err(|e| CliError(e.to_string()))?;
    }
    Ok(())
}

/// `shri bridge bench`.
pub fn bench(
    samples: usize,
    realtime_seconds: f64,
    rate: f64,
    channels: usize,
    json: bool,
) -> Result<(), CliError> {
    let rt = shri_bridge_zenoh::bench::round_trip(samples, samples / 20 + 100, channels)?;
    let live = if realtime_seconds > 0.0 {
        Some(shri_bridge_zenoh::bench::real_time(rate, realtime_seconds, channels)?.0)
    } else {
        None
    };
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let doc = serde_json::json!({
        "round_trip": rt,
        "real_time": live,
        "cores": cores,
        "note": "loopback TCP, two zenoh peer sessions in one process; latency in µs",
    });
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(CliError::from)?
        );
    } else {
        println!(
            "state {} B / command {} B, {} samples each (load {:?} → {:?})",
            rt.state_bytes, rt.command_bytes, rt.bridge.samples, rt.load_before, rt.load_after
        );
        println!("|          | median | p99 | p99.9 | max | mean |");
        println!("|---|---|---|---|---|---|");
        for (name, s) in [("bridge", rt.bridge), ("raw zenoh", rt.raw)] {
            println!(
                "| {name} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} |",
                s.median_us, s.p99_us, s.p999_us, s.max_us, s.mean_us
            );
        }
        println!("median ratio bridge/raw {:.3}", rt.median_ratio);
        if let Some(l) = live {
            println!(
                "real time {} Hz for {} s: {} periods, {} late, {} late by more than one period ({:.4} %), {} tick overruns",
                l.rate_hz,
                l.duration_s,
                l.periods,
                l.late_periods,
                l.late_over_one_period,
                100.0 * l.late_over_one_period_fraction,
                l.tick_overruns
            );
        }
    }
    Ok(())
}
