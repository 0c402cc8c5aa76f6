//! `shri sim SCENARIO.toml --out DIR` and `shri repro --case NAME --out DIR`:
//! run a scenario file, write `trace.csv` and `metrics.json`.

use std::path::{Path, PathBuf};

use shri_dynamics::Model;
use shri_plant::plot::{PlotSpec, plot_png};
use shri_plant::scenario::{Scenario, tracking_metrics};

use crate::CliError;

/// Runs the scenario at `path`, writing into `out`; a line saying what was
/// written.
pub fn run(path: &Path, out: &Path) -> Result<String, CliError> {
    if let Some(case) = shri::cases::run_file(path).map_err(|e| CliError(e.0))? {
        let files = shri::cases::write(&case, out).map_err(|e| CliError(e.0))?;
        return match &case.outcome {
            Ok(stats) => Ok(format!(
                "{}: {} rows -> {} ({} files)",
                case.name,
                stats.rows,
                out.display(),
                files.len()
            )),
            Err(e) => Err(CliError(format!(
                "{}: the run stopped: {e} (trace, metrics and plots up to then are in {})",
                case.name,
                out.display()
            ))),
        };
    }
    let ctx = |e: shri_plant::SimError| CliError(format!("{}: {e}", path.display()));
    let (scenario, model) = shri::cases::load(path).map_err(|e| CliError(e.0))?;
    let mut sim = scenario.build(&model).map_err(ctx)?;
    let stats = sim.run().map_err(ctx)?;
    std::fs::create_dir_all(out).map_err(|e| CliError(format!("{}: {e}", out.display())))?;
    let trace_path = out.join("trace.csv");
    let file = std::fs::File::create(&trace_path)
        .map_err(|e| CliError(format!("{}: {e}", trace_path.display())))?;
    sim.trace()
        .write_csv(std::io::BufWriter::new(file))
        .map_err(|e| CliError(format!("{}: {e}", trace_path.display())))?;
    let mut metrics = tracking_metrics(sim.trace(), model.n_joints());
    metrics.insert("controller_calls", stats.controller_calls as f64);
    let json = metrics
        .to_json()
        .map_err(|name| CliError(format!("metric '{name}' is not finite")))?;
    let metrics_path = out.join("metrics.json");
    std::fs::write(&metrics_path, json)
        .map_err(|e| CliError(format!("{}: {e}", metrics_path.display())))?;
    let names = model.joint_names();
    let unit = |j: usize| {
        if model.joints()[j].joint_type == shri_dynamics::JointType::Prismatic {
            "m"
        } else {
            "rad"
        }
    };
    let any_prismatic = (0..names.len()).any(|j| unit(j) == "m");
    let figures = [
        PlotSpec {
            title: format!("{}: joint positions and references", scenario.name),
            y_label: if any_prismatic {
                "q (rad, m)".into()
            } else {
                "q (rad)".into()
            },
            series: names
                .iter()
                .map(|n| (format!("q[{n}]"), format!("q {n}")))
                .collect(),
            dashed: (0..names.len())
                .map(|j| (format!("r[{j}]"), format!("q_d {}", names[j])))
                .collect(),
            size: (900, 500),
            x_axis: None,
            hlines: vec![],
        },
        PlotSpec {
            title: format!("{}: control inputs", scenario.name),
            y_label: if scenario.motors.is_some() {
                "u (V)".into()
            } else if any_prismatic && (0..names.len()).all(|j| unit(j) == "m") {
                "f (N)".into()
            } else if any_prismatic {
                "τ (N m, N)".into()
            } else {
                "τ (N m)".into()
            },
            series: names
                .iter()
                .enumerate()
                .map(|(j, n)| {
                    let sym = if scenario.motors.is_some() {
                        "u"
                    } else if unit(j) == "m" {
                        "f"
                    } else {
                        "τ"
                    };
                    (format!("u[{n}]"), format!("{sym} {n}"))
                })
                .collect(),
            dashed: vec![],
            size: (900, 500),
            x_axis: None,
            hlines: vec![],
        },
    ];
    for (file, spec) in ["positions.png", "inputs.png"].iter().zip(&figures) {
        plot_png(sim.trace(), spec, &out.join(file)).map_err(|e| CliError(e.to_string()))?;
    }
    Ok(format!(
        "{}: {} rows -> {} (trace.csv, metrics.json, positions.png, inputs.png)",
        scenario.name,
        stats.rows,
        out.display()
    ))
}

/// Where scenario files are looked for: `dir` if given, else `./scenarios`,
/// then the repository's.
pub fn scenario_dirs(dir: Option<&Path>) -> Vec<PathBuf> {
    match dir {
        Some(d) => vec![d.to_path_buf()],
        None => vec![
            PathBuf::from("scenarios"),
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios"),
        ],
    }
}

/// The scenario file of a named case study.
pub fn case_path(name: &str, dir: Option<&Path>) -> Result<PathBuf, CliError> {
    let candidates = scenario_dirs(dir);
    for d in &candidates {
        let p = d.join(format!("{name}.toml"));
        if p.exists() {
            return Ok(p);
        }
    }
    let mut known: Vec<String> = candidates
        .iter()
        .filter_map(|d| std::fs::read_dir(d).ok())
        .flatten()
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            e.path()
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
        })
        .collect();
    // the two candidate folders are often the same one
    known.sort_unstable();
    known.dedup();
    Err(CliError(format!(
        "no case study '{name}' (known: {})",
        known.join(", ")
    )))
}

/// `shri sim SCENARIO --monte-carlo N`: `n` seeded variations in parallel
/// (`[monte_carlo]` of the scenario says what varies; the noise seed always
/// does), one metrics row per run in `DIR/runs.csv`, and the mean and worst
/// of each metric over the successful runs in `DIR/metrics.json`.
pub fn run_monte_carlo(path: &Path, out: &Path, n: usize, seed: u64) -> Result<(), CliError> {
    let ctx = |e: shri_plant::SimError| CliError(format!("{}: {e}", path.display()));
    let (scenario, model) = shri::cases::load(path).map_err(|e| CliError(e.0))?;
    if scenario.controller_kind() == Some("tan-blf") {
        return tan_blf_sweep(&scenario, &model, out, n, seed);
    }
    // a bad file fails once, up front, not n times
    scenario.build(&model).map_err(ctx)?;
    let bar = indicatif::ProgressBar::new(n as u64);
    let results = shri_plant::monte_carlo::monte_carlo(
        n,
        seed,
        |_, run_seed| -> Result<shri_plant::Metrics, shri_plant::SimError> {
            let mut sim = scenario.varied(&model, run_seed).build(&model)?;
            sim.run()?;
            Ok(tracking_metrics(sim.trace(), model.n_joints()))
        },
        |done| bar.set_position(done as u64),
    );
    bar.finish_and_clear();
    let names: Vec<String> = results
        .iter()
        .find_map(|r| r.as_ref().ok())
        .map(|m| m.0.keys().cloned().collect())
        .unwrap_or_default();
    let mut csv = format!("run,seed,status,{}\n", names.join(","));
    let mut summary = shri_plant::Metrics::default();
    let mut ok = 0usize;
    for (i, r) in results.iter().enumerate() {
        let s = shri_plant::monte_carlo::run_seed(seed, i);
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
    write_sweep(out, &csv, &summary)?;
    println!(
        "{}: {ok}/{n} runs ok -> {}/runs.csv",
        scenario.name,
        out.display()
    );
    Ok(())
}

/// `--monte-carlo` for a chapter-2 scenario: the robustness sweep of
/// `shri::cases::tan_blf::robustness` (q(0) inside Ω_q, disturbances ×[0, 1.5],
/// ±20 % inertias), one row per run in `runs.csv`, counts in `metrics.json`.
fn tan_blf_sweep(
    scenario: &Scenario,
    model: &Model,
    out: &Path,
    n: usize,
    seed: u64,
) -> Result<(), CliError> {
    use shri::cases::tan_blf::{RobustnessConfig, robustness};
    let cfg = RobustnessConfig {
        runs: n,
        seed,
        ..RobustnessConfig::default()
    };
    let bar = indicatif::ProgressBar::new(n as u64);
    let runs = robustness(scenario, model, cfg, |done| bar.set_position(done as u64))
        .map_err(|e| CliError(e.0))?;
    bar.finish_and_clear();
    let mut csv =
        String::from("run,seed,disturbance_scale,within_assumptions,completed,max_abs_xi,stop\n");
    let mut m = shri_plant::Metrics::default();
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
    write_sweep(out, &csv, &m)?;
    println!(
        "{}: {n} runs; within the assumptions {inside} ({inside_crossed} crossed, max |ξ| {worst_in:.4}); outside {outside} ({outside_crossed} crossed) -> {}/runs.csv",
        scenario.name,
        out.display()
    );
    Ok(())
}

/// A sweep's outputs: `runs.csv` and the summary `metrics.json`.
fn write_sweep(out: &Path, csv: &str, summary: &shri_plant::Metrics) -> Result<(), CliError> {
    std::fs::create_dir_all(out).map_err(|e| CliError(format!("{}: {e}", out.display())))?;
    std::fs::write(out.join("runs.csv"), csv)
        .map_err(|e| CliError(format!("{}: {e}", out.display())))?;
    let json = summary
        .to_json()
        .map_err(|name| CliError(format!("metric '{name}' is not finite")))?;
    std::fs::write(out.join("metrics.json"), json)
        .map_err(|e| CliError(format!("{}: {e}", out.display())))
}
