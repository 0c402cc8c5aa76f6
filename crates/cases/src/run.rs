//! A finished run ([`CaseRun`]), the one entry point that runs any
//! scenario ([`run`], dispatching on the controller's `kind`), writing a
//! run's folder ([`write()`]), and the metric helpers the runners share.

use std::path::{Path, PathBuf};

use shri_dynamics::Model;
use shri_plant::{Metrics, RunStats, SimError, Trace};
use shri_plot::{PlotSpec, plot_png};

use crate::scenario::{ControllerSpec, Scenario};

/// Why a case could not be run or written: a message naming the file,
/// the case, the field or the time.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CaseError(pub String);

impl std::fmt::Display for CaseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for CaseError {}

impl From<shri_dynamics::Error> for CaseError {
    fn from(e: shri_dynamics::Error) -> Self {
        CaseError(e.to_string())
    }
}

impl From<serde_json::Error> for CaseError {
    fn from(e: serde_json::Error) -> Self {
        CaseError(e.to_string())
    }
}

/// A finished (or stopped) run.
#[derive(Debug)]
pub struct CaseRun {
    /// The scenario's name.
    pub name: String,
    /// Every recorded signal, up to where the run ended.
    pub trace: Trace,
    /// Scalar results.
    pub metrics: Metrics,
    /// Figures: file name and what to draw.
    pub figures: Vec<(String, PlotSpec)>,
    /// How the run ended: its statistics, or the error that stopped it
    /// (e.g. a constraint crossed); the trace holds the rows until then.
    pub outcome: Result<RunStats, SimError>,
}

/// Runs a scenario with the runner of its controller's `kind`: the loop,
/// the runner's extra trace columns, its metrics and figures (and the
/// comparison runs its `[case]` options ask for).
///
/// # Errors
/// An invalid scenario, naming the field.
pub fn run(scenario: &Scenario, model: &Model) -> Result<CaseRun, CaseError> {
    match &scenario.controller {
        ControllerSpec::ComputedTorquePd { .. } => crate::baseline::run(scenario, model),
        ControllerSpec::TanBlf(_)
            if scenario
                .constraints
                .as_ref()
                .is_some_and(|c| c.workspace.is_some()) =>
        {
            crate::workspace::run(scenario, model)
        }
        ControllerSpec::TanBlf(_) => crate::ch2::run(scenario, model),
        ControllerSpec::SecBlf(_) => crate::ch3::run(scenario, model),
        ControllerSpec::Impedance(_) => crate::ch4::run(scenario, model),
        ControllerSpec::IdrePosition(_) => crate::ch5::run(scenario, model),
        ControllerSpec::Aan(_) => crate::ch6::run(scenario, model),
    }
}

/// Loads and runs the scenario file at `path`.
///
/// # Errors
/// Unreadable or invalid files, naming the path and field.
pub fn run_file(path: &Path) -> Result<CaseRun, CaseError> {
    let (scenario, model) = crate::scenario::load(path)?;
    run(&scenario, &model).map_err(|e| CaseError(format!("{}: {e}", path.display())))
}

/// Writes `trace.csv`, `metrics.json` and the figures into `out`.
///
/// # Errors
/// I/O failures, non-finite metrics, plot failures, naming the file.
pub fn write(run: &CaseRun, out: &Path) -> Result<Vec<PathBuf>, CaseError> {
    std::fs::create_dir_all(out).map_err(|e| CaseError(format!("{}: {e}", out.display())))?;
    let trace_path = out.join("trace.csv");
    let file = std::fs::File::create(&trace_path)
        .map_err(|e| CaseError(format!("{}: {e}", trace_path.display())))?;
    run.trace
        .write_csv(std::io::BufWriter::new(file))
        .map_err(|e| CaseError(format!("{}: {e}", trace_path.display())))?;
    let json = run
        .metrics
        .to_json()
        .map_err(|name| CaseError(format!("metric '{name}' is not finite")))?;
    let metrics_path = out.join("metrics.json");
    std::fs::write(&metrics_path, json)
        .map_err(|e| CaseError(format!("{}: {e}", metrics_path.display())))?;
    let mut written = vec![trace_path, metrics_path];
    // a run stopped before its second row has nothing to plot (its metrics
    // and the stop reason still say what happened)
    if run.trace.n_rows() >= 2 {
        for (file, spec) in &run.figures {
            let p = out.join(file);
            plot_png(&run.trace, spec, &p).map_err(|e| CaseError(e.to_string()))?;
            written.push(p);
        }
    }
    Ok(written)
}

/// A controller table sized for the robot: `controller.k1` (whose length
/// fixes the joint count of the chapter-2 and -3 configurations) has
/// `found` entries for `n` joints.
///
/// # Errors
/// The scenario and both counts when they differ.
pub fn controller_sized(scenario: &Scenario, found: usize, n: usize) -> Result<(), CaseError> {
    if found == n {
        return Ok(());
    }
    Err(CaseError(format!(
        "{}: controller.k1 has {found} entries for {n} joints",
        scenario.name
    )))
}

/// The values of a named column (empty if absent).
pub fn column(trace: &Trace, name: &str) -> Vec<f64> {
    trace
        .column_index(name)
        .map(|c| trace.column(c).collect())
        .unwrap_or_default()
}

/// Largest absolute value of a column over the rows with `t ≥ t_from`.
pub fn max_abs_from(trace: &Trace, name: &str, t_from: f64) -> f64 {
    let t = column(trace, "t");
    column(trace, name)
        .iter()
        .zip(&t)
        .filter(|(_, t)| **t >= t_from)
        .fold(0.0f64, |m, (v, _)| m.max(v.abs()))
}

/// `duration`, `completed`, and how a stopped run stopped (`stopped_at`,
/// `stop_value` for a barrier crossed) or `controller_calls`.
pub fn outcome_metrics(m: &mut Metrics, trace: &Trace, outcome: &Result<RunStats, SimError>) {
    m.insert(
        "duration",
        column(trace, "t").last().copied().unwrap_or(0.0),
    );
    m.insert("completed", if outcome.is_ok() { 1.0 } else { 0.0 });
    match outcome {
        Ok(s) => m.insert("controller_calls", s.controller_calls as f64),
        Err(SimError::Control { t, source }) => {
            m.insert("stopped_at", *t);
            if let shri_core::ControlError::Infeasible { value, .. } = source {
                m.insert("stop_value", *value);
            }
        }
        Err(_) => {}
    }
}
