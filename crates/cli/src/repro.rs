//! `shri repro --all [--out DIR]`: the main job. Every case study of the
//! thesis (and the baselines and extensions shri adds), independent cases
//! in parallel with a progress display, then `DIR/REPORT.md`: per case the
//! thesis's claims beside the measured values (ERRATA corrections stated),
//! the plots inline, and the wall times.
//!
//! Order of work:
//! 1. the dynamics stage, alone (it times the algorithms, so nothing else
//!    runs beside it): every bundled robot sampled, evaluated
//!    (`DIR/dynamics/<robot>.{in,out}.json`, the `shri dynamics eval`
//!    format), checked and timed;
//! 2. the cases of [`shri::report::case_specs`] and the ι sweep of
//!    `ch6-patient`, on `--jobs` worker threads (default: one per core),
//!    each writing `DIR/<case>/{trace.csv, metrics.json, *.png}`. The
//!    `bridge-` cases run their scenario through the zenoh bridge (plant
//!    and controller nodes on loopback TCP, lockstep), whose timing does
//!    not change the trace.
//!
//! A claim that does not hold, or a run stopped early, is a finding and is
//! reported (✗); the command fails when a case cannot run, or a metric a
//! claim names or a plot is missing (after the report is written), or when
//! the run cannot start (no case files, I/O, the dynamics stage).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use shri::report::{CaseSpec, Tally, case_specs, claims_table};
use shri_dynamics::{Model, robots};

use crate::bridge::{self, BridgeArgs};
use crate::{CliError, bench, check, eval, sim};

/// Where the sweep's table is written, under DIR.
const SWEEP_FILE: &str = "ch6-patient/iota_sweep.md";
/// ι values of the sweep (∞: the plain law (6.14)).
const SWEEP_IOTAS: [f64; 7] = [f64::INFINITY, 100.0, 1.0, 0.3, 0.1, 0.03, 0.01];

/// What one case wrote.
#[derive(Debug, Default)]
struct CaseOutput {
    /// Its metrics.json, numbers only.
    metrics: BTreeMap<String, f64>,
    /// PNG files written, in figure order, with their size (px).
    plots: Vec<(String, (u32, u32))>,
    /// Why the run stopped early (a constraint crossed, …), if it did.
    stopped: Option<String>,
}

/// One unit of work of the pool.
enum Job {
    Case(CaseSpec),
    Sweep,
}

impl Job {
    fn name(&self) -> &str {
        match self {
            Job::Case(s) => s.name,
            Job::Sweep => "ch6-patient ι sweep",
        }
    }
}

enum JobOutput {
    Case(CaseOutput),
    Sweep(String),
}

struct Done {
    wall_s: f64,
    output: Result<JobOutput, String>,
}

/// Width and height of a PNG file, from its IHDR chunk; `None` if the file
/// is not a PNG.
fn png_size(path: &Path) -> Option<(u32, u32)> {
    let bytes = std::fs::read(path).ok()?;
    if bytes.len() < 24 || &bytes[..8] != b"\x89PNG\r\n\x1a\n" || &bytes[12..16] != b"IHDR" {
        return None;
    }
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    let (w, h) = (be(&bytes[16..20]), be(&bytes[20..24]));
    (w > 0 && h > 0).then_some((w, h))
}

/// The numbers of a metrics.json.
fn read_metrics(path: &Path) -> Result<BTreeMap<String, f64>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let doc: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let obj = doc
        .as_object()
        .ok_or_else(|| format!("{}: not a JSON object", path.display()))?;
    Ok(obj
        .iter()
        .filter_map(|(k, v)| v.as_f64().map(|v| (k.clone(), v)))
        .collect())
}

/// Runs one case into `dir`.
fn run_case(spec: &CaseSpec, scenarios: &Path, dir: &Path) -> Result<CaseOutput, String> {
    let file_name = spec.scenario_stem();
    let path = scenarios.join(format!("{file_name}.toml"));
    let mut out = CaseOutput::default();
    let figures: Vec<String> = if let Some(rate) = spec.bridge_rate_hz {
        let args = BridgeArgs {
            // one rig per case: parallel bridge runs never share keys
            rig: spec.name.to_string(),
            prefix: "shri-repro".into(),
            mode: "lockstep".into(),
            rate: Some(rate),
            substeps: None,
            deadline: None,
            safe: "zero".into(),
            duration: None,
        };
        bridge::demo(&path, &args, dir, 0.0).map_err(|e| e.0)?;
        vec!["positions.png".into(), "inputs.png".into()]
    } else if let Some(case) = shri::cases::run_file(&path).map_err(|e| e.0)? {
        shri::cases::write(&case, dir).map_err(|e| e.0)?;
        if let Err(e) = &case.outcome {
            out.stopped = Some(e.to_string());
        }
        if case.trace.n_rows() >= 2 {
            case.figures.iter().map(|(f, _)| f.clone()).collect()
        } else {
            vec![]
        }
    } else {
        sim::run(&path, dir).map_err(|e| e.0)?;
        vec!["positions.png".into(), "inputs.png".into()]
    };
    for f in figures {
        let size =
            png_size(&dir.join(&f)).ok_or_else(|| format!("{}: not a readable PNG", f.as_str()))?;
        out.plots.push((f, size));
    }
    out.metrics = read_metrics(&dir.join("metrics.json"))?;
    Ok(out)
}

fn run_job(job: &Job, scenarios: &Path, out: &Path) -> Result<JobOutput, String> {
    match job {
        Job::Case(spec) => run_case(spec, scenarios, &out.join(spec.name)).map(JobOutput::Case),
        Job::Sweep => {
            let path = scenarios.join("ch6-patient.toml");
            let text =
                std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            let rows = shri::cases::ch6::iota_sweep(&text, &SWEEP_IOTAS)
                .map_err(|e| format!("{}: {e}", path.display()))?;
            let table = shri::cases::ch6::sweep_table(&rows);
            let file = out.join(SWEEP_FILE);
            if let Some(parent) = file.parent() {
                std::fs::create_dir_all(parent)
                    .map_err(|e| format!("{}: {e}", parent.display()))?;
            }
            std::fs::write(&file, &table).map_err(|e| format!("{}: {e}", file.display()))?;
            Ok(JobOutput::Sweep(table))
        }
    }
}

/// Runs the jobs on `workers` threads, with a progress bar; results in job
/// order.
fn run_pool(jobs: &[Job], workers: usize, scenarios: &Path, out: &Path) -> Vec<Done> {
    let bar = indicatif::ProgressBar::new(jobs.len() as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] {pos}/{len} cases · running: {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    let next = AtomicUsize::new(0);
    let running: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let results: Vec<Mutex<Option<Done>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
    let set_running = |f: &dyn Fn(&mut Vec<String>)| {
        let mut r = running.lock().unwrap_or_else(|e| e.into_inner());
        f(&mut r);
        bar.set_message(r.join(", "));
    };
    std::thread::scope(|s| {
        for _ in 0..workers.max(1) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(job) = jobs.get(i) else { break };
                    let name = job.name().to_string();
                    set_running(&|r| r.push(name.clone()));
                    let t0 = Instant::now();
                    // a panic is a bug; it must not take the other cases' results with it
                    let output = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        run_job(job, scenarios, out)
                    }))
                    .unwrap_or_else(|_| Err("panicked (a bug: please report it)".into()));
                    let wall_s = t0.elapsed().as_secs_f64();
                    let line = match &output {
                        Ok(JobOutput::Case(c)) if c.stopped.is_some() => {
                            format!("{name}: stopped early ({wall_s:.1} s)")
                        }
                        Ok(_) => format!("{name}: done ({wall_s:.1} s)"),
                        Err(e) => format!("{name}: FAILED ({wall_s:.1} s): {e}"),
                    };
                    set_running(&|r| r.retain(|n| *n != name));
                    if bar.is_hidden() {
                        eprintln!("[{}/{}] {line}", bar.position() + 1, jobs.len());
                    } else {
                        bar.println(line);
                    }
                    bar.inc(1);
                    *results[i].lock().unwrap_or_else(|e| e.into_inner()) =
                        Some(Done { wall_s, output });
                }
            });
        }
    });
    bar.finish_and_clear();
    results
        .into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .unwrap_or(Done {
                    wall_s: 0.0,
                    output: Err("not run".into()),
                })
        })
        .collect()
}

/// The machine, for the report: CPU model and logical cores.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{cpu}, {cores} logical cores, {}", std::env::consts::OS)
}

/// The dynamics stage: tables of timings and self-consistency residuals.
fn dynamics_stage(out: &Path) -> Result<String, CliError> {
    let dir = out.join("dynamics");
    std::fs::create_dir_all(&dir).map_err(|e| CliError(format!("{}: {e}", dir.display())))?;
    let mut timing = String::from(
        "| robot | DoF | fk (ns) | jacobian (ns) | rnea (ns) | crba (ns) | coriolis (ns) | gravity (ns) | aba (ns) |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut checks = String::from(
        "| robot | min λ(M) ratio | RNEA∘ABA residual | Ṁ − 2C skew residual | power balance residual |\n|---|---|---|---|---|\n",
    );
    for (name, urdf) in robots::ALL {
        let ctx = |e: String| CliError(format!("bundled robot '{name}': {e}"));
        let mut model = Model::from_urdf_str(urdf).map_err(|e| ctx(e.to_string()))?;
        let input = eval::sample_doc(&model, &format!("bundled:{name}"), 20, 1);
        let output = eval::evaluate(&mut model, &input).map_err(|e| ctx(e.0))?;
        for (file, doc) in [("in", &input), ("out", &output)] {
            let p = dir.join(format!("{name}.{file}.json"));
            std::fs::write(&p, serde_json::to_string_pretty(doc)? + "\n")
                .map_err(|e| CliError(format!("{}: {e}", p.display())))?;
        }
        let c = check::report(&model, 20, 1).map_err(|e| ctx(e.0))?;
        let (_, times) = bench::measure(&model, 20_000, None, 42).map_err(|e| ctx(e.0))?;
        timing.push_str(&format!("| {name} | {} |", model.nv()));
        for (_, ns) in &times {
            timing.push_str(&format!(" {ns:.0} |"));
        }
        timing.push('\n');
        let sci = |k: &str| {
            c[k].as_f64()
                .map_or_else(|| "?".to_string(), |v| format!("{v:.2e}"))
        };
        checks.push_str(&format!(
            "| {name} | {} | {} | {} | {} |\n",
            sci("min_mass_eigen_ratio"),
            sci("max_rnea_aba_rel"),
            sci("max_skew_rel"),
            sci("max_power_rel")
        ));
    }
    Ok(format!(
        "## Dynamics (every bundled robot)\n\n\
         Each robot sampled (20 seeded states, seed 1) and evaluated in the `shri dynamics eval` format \
         (`dynamics/<robot>.in.json`, `.out.json`: FK, Jacobians, M, C, G, RNEA, ABA), checked as \
         `shri dynamics check` does, and timed as `shri dynamics bench` does (mean ns per call over \
         20 000 calls, seed 42; this stage runs alone). For statistically careful numbers see \
         `cargo xtask bench`.\n\n{timing}\n\
         Residuals are relative; the skew and power residuals use central differences with h = 1e-6, \
         so about 1e-9 is their floor. M must be positive definite (ratio > 0); RNEA∘ABA should be \
         at rounding level.\n\n{checks}\n"
    ))
}

/// A case's section of the report.
fn case_section(spec: &CaseSpec, done: &Done) -> (String, Option<Tally>) {
    let mut md = format!(
        "\n### `{}` — {}\n\n*ERRATA and choices:* {}.\n\n",
        spec.name, spec.title, spec.errata
    );
    let out = match &done.output {
        Ok(JobOutput::Case(c)) => c,
        Ok(JobOutput::Sweep(_)) => return (md, None),
        Err(e) => {
            md.push_str(&format!(
                "**The case could not run:** {}\n",
                e.replace('\n', " ")
            ));
            return (md, None);
        }
    };
    if let Some(why) = &out.stopped {
        md.push_str(&format!(
            "**The run stopped early:** {why} (trace, metrics and plots up to then).\n\n"
        ));
    }
    let (table, tally) = claims_table(&spec.claims, &out.metrics);
    md.push_str(&table);
    if !spec.notes.is_empty() {
        md.push_str(&format!("\n*Notes:* {}\n", spec.notes));
    }
    md.push_str(&format!(
        "\nOutputs: `{0}/trace.csv`, `{0}/metrics.json` ({1} metrics); wall time {2:.1} s.\n\n",
        spec.name,
        out.metrics.len(),
        done.wall_s
    ));
    for (p, _) in &out.plots {
        md.push_str(&format!("![{} {p}]({}/{p})\n", spec.name, spec.name));
    }
    (md, Some(tally))
}

/// Runs every case into `out` and writes `out/REPORT.md`.
///
/// # Errors
/// A case that cannot run, a claim's metric or a plot missing (after the
/// report is written, so nothing is lost), or I/O failures.
pub fn run_all(scenarios: Option<&Path>, out: &Path, jobs: Option<usize>) -> Result<(), CliError> {
    let started = Instant::now();
    let dirs = sim::scenario_dirs(scenarios);
    let scenarios = dirs
        .iter()
        .find(|d| d.join("ch2-case1.toml").exists())
        .cloned()
        .ok_or_else(|| {
            CliError(format!(
                "no folder of case files (looked for ch2-case1.toml in {}); give --scenarios DIR",
                dirs.iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
    std::fs::create_dir_all(out).map_err(|e| CliError(format!("{}: {e}", out.display())))?;
    let workers = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    eprintln!("shri repro --all: dynamics stage (alone: it times the algorithms)");
    let t_dyn = Instant::now();
    let dynamics = dynamics_stage(out)?;
    let dyn_s = t_dyn.elapsed().as_secs_f64();
    let specs = case_specs();
    let mut jobs: Vec<Job> = vec![Job::Sweep];
    jobs.extend(specs.iter().cloned().map(Job::Case));
    eprintln!(
        "shri repro --all: {} cases and the ι sweep on {workers} worker threads",
        specs.len()
    );
    let t_cases = Instant::now();
    let done = run_pool(&jobs, workers, &scenarios, out);
    let cases_s = t_cases.elapsed().as_secs_f64();

    let mut summary = String::from(
        "| case | ran | claims held / checked | reported values | wall time (s) |\n|---|---|---|---|---|\n",
    );
    let mut sections = String::new();
    let mut failed_claims: Vec<String> = Vec::new();
    let mut problems: Vec<String> = Vec::new();
    let (mut held_all, mut checked_all) = (0, 0);
    let sweep = &done[0];
    for (spec, d) in specs.iter().zip(&done[1..]) {
        let (section, tally) = case_section(spec, d);
        sections.push_str(&section);
        let ran = match &d.output {
            Ok(JobOutput::Case(c)) if c.stopped.is_some() => "stopped early",
            Ok(_) => "yes",
            Err(e) => {
                problems.push(format!("{}: {e}", spec.name));
                "**no**"
            }
        };
        match tally {
            Some(t) => {
                let checked = t.held + t.failed.len();
                held_all += t.held;
                checked_all += checked;
                failed_claims.extend(t.failed.iter().map(|c| format!("`{}`: {c}", spec.name)));
                problems.extend(
                    t.missing
                        .iter()
                        .map(|m| format!("{}: metric `{m}` missing", spec.name)),
                );
                summary.push_str(&format!(
                    "| `{}` | {ran} | {} / {checked} | {} | {:.1} |\n",
                    spec.name, t.held, t.reported, d.wall_s
                ));
            }
            None => summary.push_str(&format!(
                "| `{}` | {ran} | — | — | {:.1} |\n",
                spec.name, d.wall_s
            )),
        }
        if spec.name == "ch6-patient-no-aan" {
            sections.push_str(
                "\n### `ch6-patient` — the ι sweep (`shri aan-sweep scenarios/ch6-patient.toml`)\n\n\
                 Smaller ι forgets faster ((6.19): rate γ‖E‖/ι). The robot's share of the work falls and \
                 the error grows; the forgetting pulls f̂ toward 0, i.e. back to the nominal computed torque \
                 (which over-lifts: M₀ = 1.25·M), so the patient's PD works against that offset. \
                 (`ch6-patient/iota_sweep.md`)\n\n",
            );
            match &sweep.output {
                Ok(JobOutput::Sweep(table)) => sections.push_str(table),
                Ok(JobOutput::Case(_)) => {}
                Err(e) => {
                    problems.push(format!("ι sweep: {e}"));
                    sections.push_str(&format!("**The sweep could not run:** {e}\n"));
                }
            }
            summary.push_str(&format!(
                "| `ch6-patient` ι sweep ({} values) | {} | — | table | {:.1} |\n",
                SWEEP_IOTAS.len(),
                if sweep.output.is_ok() {
                    "yes"
                } else {
                    "**no**"
                },
                sweep.wall_s
            ));
        }
    }
    let total_s = started.elapsed().as_secs_f64();
    let mut report = format!(
        "# shri reproduction report\n\n\
         `shri repro --all` (`cargo xtask repro`) on {machine}: **{total_s:.1} s** of wall time in all \
         (dynamics stage {dyn_s:.1} s alone, then {n} cases and the ι sweep in {cases_s:.1} s on \
         {workers} worker threads). Each case runs its file `scenarios/<case>.toml` and writes \
         `<case>/trace.csv`, `<case>/metrics.json` and the plots shown. Claims are the thesis's, read \
         through `ERRATA.md` (the corrections each case depends on are stated with it); a claim with a \
         threshold is checked (✓ holds, ✗ does not), the others are reported values. \
         **{held_all} of {checked_all} checked claims hold.**\n\n",
        machine = machine(),
        n = specs.len(),
    );
    if !failed_claims.is_empty() {
        report.push_str(
            "Claims that do not hold (see each case for the measured values and why):\n\n",
        );
        for c in &failed_claims {
            report.push_str(&format!("* {c}\n"));
        }
        report.push('\n');
    }
    if !problems.is_empty() {
        report.push_str("**Problems** (the run is incomplete):\n\n");
        for p in &problems {
            report.push_str(&format!("* {}\n", p.replace('\n', " ")));
        }
        report.push('\n');
    }
    report.push_str("## Summary\n\n");
    report.push_str(&summary);
    report.push('\n');
    report.push_str(&dynamics);
    report.push_str("## Case studies\n");
    report.push_str(&sections);
    let path = out.join("REPORT.md");
    std::fs::write(&path, &report).map_err(|e| CliError(format!("{}: {e}", path.display())))?;
    println!(
        "{} -> {}: {held_all} of {checked_all} checked claims hold; {total_s:.1} s",
        specs.len(),
        path.display()
    );
    for c in &failed_claims {
        println!("  does not hold: {c}");
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(CliError(format!(
            "{} problem(s), listed in {}: {}",
            problems.len(),
            path.display(),
            problems.join("; ")
        )))
    }
}

/// `shri repro --case NAME`: one case of the report into `out`, its claims
/// table printed; a scenario file that is not a case of the report runs as
/// `shri sim` does.
pub fn run_one(name: &str, scenarios: Option<&Path>, out: &Path) -> Result<(), CliError> {
    let Some(spec) = case_specs().into_iter().find(|s| s.name == name) else {
        let line = sim::run(&sim::case_path(name, scenarios)?, out)?;
        println!("{line}");
        return Ok(());
    };
    let file = spec.scenario_stem();
    let path = sim::case_path(file, scenarios)?;
    let dir: PathBuf = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let t0 = Instant::now();
    let output = run_case(&spec, &dir, out).map_err(CliError)?;
    let (table, tally) = claims_table(&spec.claims, &output.metrics);
    println!(
        "{}: {} -> {} ({:.1} s)\n\n{table}",
        spec.name,
        spec.title,
        out.display(),
        t0.elapsed().as_secs_f64()
    );
    if let Some(why) = &output.stopped {
        return Err(CliError(format!(
            "{}: the run stopped: {why} (trace, metrics and plots up to then are in {})",
            spec.name,
            out.display()
        )));
    }
    if !tally.missing.is_empty() {
        return Err(CliError(format!(
            "{}: metrics missing: {}",
            spec.name,
            tally.missing.join(", ")
        )));
    }
    Ok(())
}
