//! How a remote run is judged and reported: the case's own constraint
//! recomputed from the remote trace, the comparison with the local run,
//! the nodes' counters, and the demo's figures.

use std::path::Path;

use shri_blf::Interval;
use shri_core::Reference;
use shri_plant::{Metrics, Trace};
use shri_plot::{PlotSpec, plot_png};

use super::Case;
use crate::CaseError;
use crate::scenario::ControllerSpec;
use crate::system::System;

/// The plant node's status as JSON (what `shri plant serve` prints).
pub(super) fn status_json(s: &shri_bridge_zenoh::msg::Status) -> serde_json::Value {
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
        "first_command_step": c.first_command_step,
    })
}

/// A latency histogram as JSON (µs): count, mean, quantile bounds,
/// maximum, and the buckets as `[upper edge or null, count]`.
pub(super) fn histogram_json(h: &shri_bridge_zenoh::rt::Histogram) -> serde_json::Value {
    serde_json::json!({
        "count": h.count(),
        "mean": h.mean_us(),
        "p50_at_most": h.quantile_us(0.5),
        "p99_at_most": h.quantile_us(0.99),
        "p999_at_most": h.quantile_us(0.999),
        "max": h.max_us(),
        "buckets": h.buckets().map(|(e, c)| serde_json::json!([e, c])).collect::<Vec<_>>(),
    })
}

/// A node's threads and context switches per period between two
/// snapshots, as JSON (`null` when either is missing).
pub(super) fn process_json(
    start: Option<shri_bridge_zenoh::rt::ProcessStats>,
    end: Option<shri_bridge_zenoh::rt::ProcessStats>,
    periods: u64,
) -> serde_json::Value {
    match (start, end) {
        (Some(a), Some(b)) => {
            let (vol, inv) = b.per_period_since(&a, periods);
            serde_json::json!({
                "threads_at_first_command": a.threads, "threads_at_end": b.threads,
                "wakeups_per_period": vol, "preemptions_per_period": inv,
                "periods": periods,
            })
        }
        _ => serde_json::Value::Null,
    }
}

/// The controller node's counters as metrics.
pub(super) fn counters_metrics(m: &mut Metrics, c: &shri_bridge_zenoh::ControllerCounters) {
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
/// intervals (laws or workspace-derived) and reference at each row; for a
/// `sec-blf` scenario with a constant velocity limit `max_velocity_ratio`
/// and `max_velocity_ratio_<j>`, the largest `|q̇ᵢ|/k_vᵢ`. Nothing for
/// other cases. A non-finite value counts as a crossing (`∞`).
///
/// # Errors
/// A column of the plant state missing from the trace, invalid constraints.
pub fn constraint_metrics(
    case: &Case,
    sys: &System,
    trace: &Trace,
    m: &mut Metrics,
) -> Result<(), CaseError> {
    let (scenario, model) = (&case.scenario, &case.model);
    let n = model.nv();
    let col = |name: &str| -> Result<Vec<f64>, CaseError> {
        let i = trace
            .column_index(name)
            .ok_or_else(|| scenario.err(format!("no column '{name}' in the remote trace")))?;
        Ok(trace.column(i).collect())
    };
    let worse = |w: f64, v: f64| {
        if v.is_finite() {
            w.max(v)
        } else {
            f64::INFINITY
        }
    };
    let (key, worst) = match &scenario.controller {
        ControllerSpec::TanBlf(_) => {
            let bounds = crate::ch2::bound_source(scenario, model)?;
            let t = col("t")?;
            let q = (0..n)
                .map(|j| col(&sys.state_names[j].0))
                .collect::<Result<Vec<_>, _>>()?;
            let mut r = Reference::new(n);
            let mut iv = vec![Interval::default(); n];
            let mut worst = vec![0.0f64; n];
            for (k, &tk) in t.iter().enumerate() {
                sys.reference.eval(tk, &mut r);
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
        ControllerSpec::SecBlf(_) => {
            let setup = crate::ch3::Ch3Setup::new(scenario, model, None)?;
            let (Some(kv), None) = (setup.cons.velocity_limit, setup.cons.laws) else {
                return Ok(());
            };
            let mut worst = vec![0.0f64; n];
            for (j, w) in worst.iter_mut().enumerate() {
                for v in col(&sys.state_names[n + j].0)? {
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

/// `positions.png` (the first `n` state columns against the reference) and
/// `inputs.png` (the commands) of a remote run, as the baseline draws them.
pub(super) fn demo_figures(
    name: &str,
    trace: &Trace,
    n: usize,
    out: &Path,
) -> Result<(), CaseError> {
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
        plot_png(trace, spec, &out.join(file)).map_err(|e| CaseError(e.to_string()))?;
    }
    Ok(())
}
