//! Monte-Carlo sweeps: `n` seeded runs on all cores ([`monte_carlo`]), and
//! the sweep of a scenario file (`shri sim FILE --monte-carlo N`,
//! [`scenario_sweep`]).
//!
//! Run `i` gets the seed [`run_seed`]`(seed, i)`, so a sweep is
//! reproducible whatever the number of threads and the order runs finish in;
//! results come back in index order.

use std::sync::atomic::{AtomicUsize, Ordering};

use std::path::Path;

use rayon::prelude::*;
use shri_core::rng::SplitMix64;
use shri_dynamics::Model;
use shri_plant::Metrics;

use crate::CaseError;
use crate::scenario::{ControllerSpec, Scenario};

/// The seed of run `index` of a sweep seeded with `seed`.
pub fn run_seed(seed: u64, index: usize) -> u64 {
    let mut g =
        SplitMix64::new(seed.wrapping_add((index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)));
    g.next_u64()
}

/// Runs `run(index, run_seed)` for `index in 0..n` in parallel; `progress`
/// is called with the number of finished runs after each one.
pub fn monte_carlo<T, E, F, P>(n: usize, seed: u64, run: F, progress: P) -> Vec<Result<T, E>>
where
    T: Send,
    E: Send,
    F: Fn(usize, u64) -> Result<T, E> + Sync,
    P: Fn(usize) + Sync,
{
    let done = AtomicUsize::new(0);
    (0..n)
        .into_par_iter()
        .map(|i| {
            let r = run(i, run_seed(seed, i));
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
            r
        })
        .collect()
}

/// A sweep's outputs: one row per run (`runs.csv`) and the summary
/// metrics (`metrics.json`).
#[derive(Debug, Clone)]
pub struct Sweep {
    /// `runs.csv`.
    pub csv: String,
    /// The summary.
    pub summary: Metrics,
    /// One line saying what ran.
    pub line: String,
}

/// `shri sim FILE --monte-carlo N`: `n` seeded variations of the scenario
/// in parallel. A `[safety]` scenario runs the classes of
/// [`crate::safety::safety_sweep`]; a `tan-blf` scenario without it the
/// §2.4.1 robustness sweep ([`crate::ch2::robustness`]: `q(0)` inside
/// `Ω_q`, disturbances ×[0, 1.5], ±20 % inertias), counting the runs that
/// cross within and outside the thesis's assumptions; any other scenario varies as its `[monte_carlo]`
/// table says (the noise seed always varies), one metrics row per run and
/// the mean and worst of each metric over the successful runs.
///
/// # Errors
/// An invalid scenario (once, up front, not `n` times).
pub fn scenario_sweep(
    scenario: &Scenario,
    model: &Model,
    n: usize,
    seed: u64,
    progress: impl Fn(usize) + Sync,
) -> Result<Sweep, CaseError> {
    if scenario.safety.is_some() {
        return crate::safety::safety_sweep(scenario, model, n, seed, progress);
    }
    if matches!(scenario.controller, ControllerSpec::TanBlf(_)) {
        return robustness_sweep(scenario, model, n, seed, progress);
    }
    // a bad file fails once, up front, not n times
    crate::build(scenario, model)?;
    let results = monte_carlo(
        n,
        seed,
        |_, run_seed| -> Result<Metrics, CaseError> {
            let r = crate::run(&scenario.varied(model, run_seed), model)?;
            r.outcome.map_err(|e| CaseError(e.to_string()))?;
            Ok(r.metrics)
        },
        progress,
    );
    let names: Vec<String> = results
        .iter()
        .find_map(|r| r.as_ref().ok())
        .map(|m| m.0.keys().cloned().collect())
        .unwrap_or_default();
    let mut csv = format!("run,seed,status,{}\n", names.join(","));
    let mut summary = Metrics::default();
    let mut ok = 0usize;
    for (i, r) in results.iter().enumerate() {
        let s = run_seed(seed, i);
        match r {
            Ok(m) => {
                ok += 1;
                let vals: Vec<String> = names
                    .iter()
                    .map(|k| format!("{}", m.get(k).unwrap_or(f64::NAN)))
                    .collect();
                csv.push_str(&format!("{i},{s},ok,{}\n", vals.join(",")));
                for k in &names {
                    let v = m.get(k).unwrap_or(0.0);
                    let mean = summary.get(&format!("mean_{k}")).unwrap_or(0.0);
                    summary.insert(format!("mean_{k}"), mean + v / n as f64);
                    let worst = summary
                        .get(&format!("max_{k}"))
                        .unwrap_or(f64::NEG_INFINITY);
                    summary.insert(format!("max_{k}"), worst.max(v));
                }
            }
            Err(e) => csv.push_str(&format!(
                "{i},{s},\"{}\",\n",
                e.to_string().replace('"', "'")
            )),
        }
    }
    if ok > 0 && ok < n {
        // means over the successful runs only
        for k in &names {
            if let Some(m) = summary.get(&format!("mean_{k}")) {
                summary.insert(format!("mean_{k}"), m * n as f64 / ok as f64);
            }
        }
    }
    summary.insert("runs", n as f64);
    summary.insert("runs_ok", ok as f64);
    Ok(Sweep {
        csv,
        summary,
        line: format!("{}: {ok}/{n} runs ok", scenario.name),
    })
}

fn robustness_sweep(
    scenario: &Scenario,
    model: &Model,
    n: usize,
    seed: u64,
    progress: impl Fn(usize) + Sync,
) -> Result<Sweep, CaseError> {
    use crate::ch2::{RobustnessConfig, robustness};
    let cfg = RobustnessConfig {
        runs: n,
        seed,
        ..RobustnessConfig::default()
    };
    let runs = robustness(scenario, model, cfg, progress)?;
    let mut csv =
        String::from("run,seed,disturbance_scale,within_assumptions,completed,max_abs_xi,stop\n");
    let mut m = Metrics::default();
    let (mut inside, mut inside_crossed, mut outside, mut outside_crossed) = (0, 0, 0, 0);
    let (mut worst_in, mut worst_out) = (0.0f64, 0.0f64);
    for (i, r) in runs.iter().enumerate() {
        csv.push_str(&format!(
            "{i},{},{},{},{},{},\"{}\"\n",
            r.seed,
            r.disturbance_scale,
            r.within_assumptions,
            r.completed,
            r.max_abs_xi,
            r.stop.as_deref().unwrap_or("").replace('"', "'")
        ));
        if r.within_assumptions {
            inside += 1;
            inside_crossed += usize::from(!r.completed);
            if r.completed {
                worst_in = worst_in.max(r.max_abs_xi);
            }
        } else {
            outside += 1;
            outside_crossed += usize::from(!r.completed);
            if r.completed {
                worst_out = worst_out.max(r.max_abs_xi);
            }
        }
    }
    m.insert("runs", n as f64);
    m.insert("runs_within_assumptions", inside as f64);
    m.insert("crossed_within_assumptions", inside_crossed as f64);
    m.insert("max_abs_xi_within_assumptions", worst_in);
    m.insert("runs_outside_assumptions", outside as f64);
    m.insert("crossed_outside_assumptions", outside_crossed as f64);
    m.insert("max_abs_xi_outside_assumptions", worst_out);
    Ok(Sweep {
        csv,
        summary: m,
        line: format!(
            "{}: {n} runs; within the assumptions {inside} ({inside_crossed} crossed, max |ξ| {worst_in:.4}); outside {outside} ({outside_crossed} crossed)",
            scenario.name
        ),
    })
}

impl Sweep {
    /// Writes `runs.csv` and `metrics.json` into `out`.
    ///
    /// # Errors
    /// I/O failures, a non-finite summary metric.
    pub fn write(&self, out: &Path) -> Result<(), CaseError> {
        let io = |e: std::io::Error| CaseError(format!("{}: {e}", out.display()));
        std::fs::create_dir_all(out).map_err(io)?;
        std::fs::write(out.join("runs.csv"), &self.csv).map_err(io)?;
        let json = self
            .summary
            .to_json()
            .map_err(|name| CaseError(format!("metric '{name}' is not finite")))?;
        std::fs::write(out.join("metrics.json"), json).map_err(io)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweeps_are_reproducible_and_ordered() {
        let f = |i: usize, s: u64| -> Result<(usize, u64), ()> { Ok((i, s)) };
        let a = monte_carlo(64, 7, f, |_| {});
        let b = monte_carlo(64, 7, f, |_| {});
        assert_eq!(a, b);
        for (i, r) in a.iter().enumerate() {
            assert_eq!(r.as_ref().unwrap().0, i);
        }
        let seeds: std::collections::HashSet<u64> =
            a.iter().map(|r| r.as_ref().unwrap().1).collect();
        assert_eq!(seeds.len(), 64);
        let count = AtomicUsize::new(0);
        let _ = monte_carlo(10, 1, f, |k| {
            count.fetch_max(k, Ordering::Relaxed);
        });
        assert_eq!(count.load(Ordering::Relaxed), 10);
    }
}
