//! Case-study runners: load a scenario file, build the closed loop for its
//! controller kind, run it, and compute the metrics the thesis's claims are
//! checked against.

use std::path::{Path, PathBuf};

use shri_dynamics::{Model, robots};
use shri_plant::plot::{PlotSpec, plot_png};
use shri_plant::scenario::Scenario;
use shri_plant::{Metrics, RunStats, SimError, Trace};

/// Size of the case figures (px).
const FIGURE: (u32, u32) = (900, 450);

pub mod ch4;
pub mod ch5;
pub mod ch6;
pub mod sec_blf;
pub mod tan_blf;
pub mod workspace;

/// Why a case could not be run or written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CaseError(pub String);

impl std::fmt::Display for CaseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for CaseError {}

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

/// A scenario file and the robot it names (bundled, or a URDF path relative
/// to the file).
///
/// # Errors
/// Unreadable or invalid files, naming the path and field.
pub fn load(path: &Path) -> Result<(Scenario, Model), CaseError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| CaseError(format!("{}: {e}", path.display())))?;
    let scenario = Scenario::from_toml_str(&text)
        .map_err(|e| CaseError(format!("{}: {e}", path.display())))?;
    let model = robot_model(&scenario, path)?;
    Ok((scenario, model))
}

/// The robot a scenario names.
///
/// # Errors
/// An unknown bundled name, an unreadable or invalid URDF.
pub fn robot_model(scenario: &Scenario, scenario_path: &Path) -> Result<Model, CaseError> {
    if let Some((_, urdf)) = robots::ALL.iter().find(|(name, _)| *name == scenario.robot) {
        return Model::from_urdf_str(urdf)
            .map_err(|e| CaseError(format!("bundled robot '{}': {e}", scenario.robot)));
    }
    let dir = scenario_path.parent().unwrap_or(Path::new("."));
    let p = dir.join(&scenario.robot);
    let text =
        std::fs::read_to_string(&p).map_err(|e| CaseError(format!("{}: {e}", p.display())))?;
    Model::from_urdf_str(&text).map_err(|e| CaseError(format!("{}: {e}", p.display())))
}

/// Runs a scenario whose controller kind is handled here (`tan-blf`, with
/// workspace-derived intervals when it has a `[case.workspace]` table;
/// `sec-blf`);
/// `Ok(None)` for the kinds shri-plant builds itself.
///
/// # Errors
/// An invalid scenario (naming the field).
pub fn run(scenario: &Scenario, model: &Model) -> Result<Option<CaseRun>, CaseError> {
    match scenario.controller_kind() {
        Some("tan-blf") if workspace::is_workspace(scenario) => {
            workspace::run(scenario, model).map(Some)
        }
        Some("tan-blf") => tan_blf::run(scenario, model).map(Some),
        Some("sec-blf") => sec_blf::run(scenario, model).map(Some),
        _ => Ok(None),
    }
}

/// Runs the case file at `path` if a runner here handles it: a file with
/// its own schema (`runner = "impedance-adaptive"`: chapter 4,
/// `"idre-position"`: chapter 5, `"assist-as-needed"`: chapter 6), or a scenario of
/// a controller kind of [`run`]. `Ok(None)` for shri-plant's own kinds.
///
/// # Errors
/// Unreadable or invalid files, naming the path and field.
pub fn run_file(path: &Path) -> Result<Option<CaseRun>, CaseError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| CaseError(format!("{}: {e}", path.display())))?;
    let runner = toml::from_str::<toml::Table>(&text)
        .ok()
        .and_then(|t| t.get("runner").and_then(|r| r.as_str()).map(str::to_owned));
    match runner.as_deref() {
        Some("idre-position") => return ch5::run(&text).map(Some),
        Some("impedance-adaptive") => return ch4::run(&text).map(Some),
        Some("assist-as-needed") => return ch6::run(&text).map(Some),
        Some(other) => {
            return Err(CaseError(format!(
                "{}: unknown runner '{other}'",
                path.display()
            )));
        }
        None => {}
    }
    let (scenario, model) = load(path)?;
    run(&scenario, &model)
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

/// A figure of the case runners' size.
pub fn figure(
    title: String,
    y_label: impl Into<String>,
    series: Vec<(String, String)>,
    dashed: Vec<(String, String)>,
) -> PlotSpec {
    PlotSpec {
        title,
        y_label: y_label.into(),
        series,
        dashed,
        size: FIGURE,
        ..PlotSpec::default()
    }
}

/// `prefix[J]` of every joint, labelled `label1`, `label2`, ….
pub fn per_joint(names: &[String], prefix: &str, label: &str) -> Vec<(String, String)> {
    names
        .iter()
        .enumerate()
        .map(|(j, n)| (format!("{prefix}[{n}]"), format!("{label}{}", j + 1)))
        .collect()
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

/// `spec` with the reference lines `±limits[j]` of per-joint limits, one
/// legend entry per distinct value: `"±sym = v unit"`, naming the series
/// (`label1`, `label2`, …) it applies to when the values differ.
pub fn with_limits(
    mut spec: PlotSpec,
    limits: &[Option<f64>],
    sym: &str,
    unit: &str,
    label: &str,
) -> PlotSpec {
    let mut values: Vec<(f64, Vec<usize>)> = Vec::new();
    for (j, l) in limits.iter().enumerate() {
        // a zero or non-finite limit draws nothing (and has no digits to count)
        let Some(v) = l.filter(|v| v.is_finite() && *v != 0.0) else {
            continue;
        };
        match values.iter_mut().find(|(w, _)| *w == v) {
            Some((_, js)) => js.push(j + 1),
            None => values.push((v, vec![j + 1])),
        }
    }
    let several =
        values.len() > 1 || values.iter().map(|(_, js)| js.len()).sum::<usize>() < limits.len();
    for (v, js) in values {
        // four significant digits at most, no trailing zeros
        let d = (3 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
        let num = format!("{v:.d$}");
        let num = if num.contains('.') {
            num.trim_end_matches('0').trim_end_matches('.').to_owned()
        } else {
            num
        };
        let mut text = format!("±{sym} = {num} {unit}");
        if several {
            let names: Vec<String> = js.iter().map(|j| format!("{label}{j}")).collect();
            text = format!("{text} ({})", names.join(", "));
        }
        spec = spec.with_limit(v, text);
    }
    spec
}
