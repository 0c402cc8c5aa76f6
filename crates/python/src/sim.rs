//! Whole runs: `simulate` (one scenario, as `shri sim`) and `monte_carlo`
//! (its seeded variations, as `shri sim --monte-carlo`), with the GIL
//! released while they run. The Python layer (`shri.simulate`) turns
//! their raw results into a `Run` (columns as arrays, the metrics, a
//! pandas DataFrame on request) and raises `shri.SimulationError` for a run
//! that stopped, with the partial run attached.

use numpy::{PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict};

use crate::errors::scenario_error;
use crate::scenario::scenario_arg;

/// What `_simulate` hands the Python layer: name, column names, units,
/// the rows × columns values (Fortran order: each column contiguous), the
/// metrics, and the reason the run stopped (`None`: it ran to its end).
type RawRun<'py> = (
    String,
    Vec<String>,
    Vec<String>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyDict>,
    Option<String>,
);

/// Runs `scenario` (a path, TOML text or a dict of tables) as `shri sim`
/// does, the GIL released; see `shri.simulate`.
#[pyfunction]
fn _simulate<'py>(py: Python<'py>, scenario: &Bound<'py, PyAny>) -> PyResult<RawRun<'py>> {
    let l = scenario_arg(scenario)?;
    let run = py
        .detach(|| shri_cases::run(&l.scenario, &l.model))
        .map_err(|e| scenario_error(format!("{}: {e}", l.source)))?;
    let trace = &run.trace;
    let (rows, cols) = (trace.n_rows(), trace.n_columns());
    let values = PyArray2::<f64>::zeros(py, (rows, cols), true);
    {
        let mut rw = values.readwrite();
        let mut a = rw.as_array_mut();
        for r in 0..rows {
            for (c, v) in trace.row(r).iter().enumerate() {
                a[(r, c)] = *v;
            }
        }
    }
    let metrics = PyDict::new(py);
    for (k, v) in &run.metrics.0 {
        metrics.set_item(k, v)?;
    }
    let stopped = run
        .outcome
        .as_ref()
        .err()
        .map(|e| format!("{}: {e}", run.name));
    Ok((
        run.name.clone(),
        trace.names().to_vec(),
        trace.units().to_vec(),
        values,
        metrics,
        stopped,
    ))
}

/// The most runs one `monte_carlo` call makes (its results are held in
/// memory at once).
const MAX_RUNS: usize = 1_000_000;

/// `n` seeded variations of `scenario` in parallel (rayon, one worker per
/// core), the GIL released: `(csv, summary, line)` — one row per run, the
/// mean and worst of each metric, the one-line summary of `shri sim
/// --monte-carlo`. See `shri.monte_carlo`.
#[pyfunction]
#[pyo3(signature = (scenario, n, seed = 1))]
fn _monte_carlo<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    n: usize,
    seed: u64,
) -> PyResult<(String, Bound<'py, PyDict>, String)> {
    if !(1..=MAX_RUNS).contains(&n) {
        return Err(crate::errors::value_error(format!(
            "argument 'n' must be in 1..={MAX_RUNS}, got {n}"
        )));
    }
    let l = scenario_arg(scenario)?;
    let sweep = py
        .detach(|| shri_cases::sweep::scenario_sweep(&l.scenario, &l.model, n, seed, |_| {}))
        .map_err(|e| scenario_error(format!("{}: {e}", l.source)))?;
    let summary = PyDict::new(py);
    for (k, v) in &sweep.summary.0 {
        summary.set_item(k, v)?;
    }
    Ok((sweep.csv, summary, sweep.line))
}

/// Adds the functions to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(_monte_carlo, m)?)?;
    Ok(())
}
