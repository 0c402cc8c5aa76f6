//! The main job (`shri repro --all`, `cargo xtask repro`): every case study
//! of the thesis (and the baselines and extensions shri adds), independent
//! cases in parallel with a progress display ([`Progress`]), then
//! `DIR/REPORT.md`: per case the thesis's claims beside the measured values
//! (ERRATA corrections stated), the plots inline, and the wall times.
//!
//! Order of work:
//! 1. the dynamics stage, alone (it times the algorithms, so nothing else
//!    runs beside it): every bundled robot sampled, evaluated
//!    (`DIR/dynamics/<robot>.{in,out}.json`, the `shri dynamics eval`
//!    format), checked and timed;
//! 2. the cases of [`crate::claims::case_specs`] and the ι sweep of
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

mod safety;
use safety::safety_section;

use crate::CaseError;
use crate::claims::{CaseSpec, Tally, case_specs, claims_table};

/// What a long run reports as it goes (the command line draws a progress
/// bar; the default prints a line per finished job).
pub trait Progress: Sync {
    /// `total` jobs are about to run.
    fn start(&self, total: usize) {
        let _ = total;
    }
    /// A job started.
    fn started(&self, name: &str) {
        let _ = name;
    }
    /// A job finished: `line` says how, `done` of `total` are finished.
    fn finished(&self, line: &str, done: usize, total: usize) {
        eprintln!("[{done}/{total}] {line}");
    }
    /// Everything finished.
    fn end(&self) {}
}

/// [`Progress`] as lines on stderr.
#[derive(Debug, Clone, Copy, Default)]
pub struct Lines;

impl Progress for Lines {}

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
        bridge_case(spec.name, rate, &path, dir)?
    } else {
        let case = crate::run_file(&path).map_err(|e| e.0)?;
        crate::write(&case, dir).map_err(|e| e.0)?;
        if let Err(e) = &case.outcome {
            out.stopped = Some(e.to_string());
        }
        if case.trace.n_rows() >= 2 {
            case.figures.iter().map(|(f, _)| f.clone()).collect()
        } else {
            vec![]
        }
    };
    for f in figures {
        let size =
            png_size(&dir.join(&f)).ok_or_else(|| format!("{}: not a readable PNG", f.as_str()))?;
        out.plots.push((f, size));
    }
    out.metrics = read_metrics(&dir.join("metrics.json"))?;
    Ok(out)
}

/// A `bridge-` case: its scenario through the zenoh bridge, lockstep at
/// `rate` (one rig per case, so that parallel runs never share keys).
#[cfg(feature = "bridge")]
fn bridge_case(name: &str, rate: f64, path: &Path, dir: &Path) -> Result<Vec<String>, String> {
    let opts = crate::bridge::BridgeOptions {
        rig: name.to_string(),
        prefix: "shri-repro".into(),
        rate: Some(rate),
        ..crate::bridge::BridgeOptions::default()
    };
    crate::bridge::demo(path, &opts, dir, 0.0).map_err(|e| e.0)?;
    Ok(vec!["positions.png".into(), "inputs.png".into()])
}

#[cfg(not(feature = "bridge"))]
fn bridge_case(name: &str, _: f64, _: &Path, _: &Path) -> Result<Vec<String>, String> {
    Err(format!(
        "{name}: shri-cases was built without its `bridge` feature (zenoh)"
    ))
}

fn run_job(job: &Job, scenarios: &Path, out: &Path) -> Result<JobOutput, String> {
    match job {
        Job::Case(spec) => run_case(spec, scenarios, &out.join(spec.name)).map(JobOutput::Case),
        Job::Sweep => {
            let path = scenarios.join("ch6-patient.toml");
            let (sc, model) = crate::load(&path).map_err(|e| e.0)?;
            let rows = crate::ch6::iota_sweep(&sc, &model, &SWEEP_IOTAS)
                .map_err(|e| format!("{}: {e}", path.display()))?;
            let table = crate::ch6::sweep_table(&rows);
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

/// Runs the jobs on `workers` threads, reporting to `progress`; results
/// in job order.
fn run_pool(
    jobs: &[Job],
    workers: usize,
    scenarios: &Path,
    out: &Path,
    progress: &dyn Progress,
) -> Vec<Done> {
    progress.start(jobs.len());
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let results: Vec<Mutex<Option<Done>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..workers.max(1) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(job) = jobs.get(i) else { break };
                    let name = job.name().to_string();
                    progress.started(&name);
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
                    let done = finished.fetch_add(1, Ordering::SeqCst) + 1;
                    progress.finished(&line, done, jobs.len());
                    *results[i].lock().unwrap_or_else(|e| e.into_inner()) =
                        Some(Done { wall_s, output });
                }
            });
        }
    });
    progress.end();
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
pub fn run_all(
    scenarios: Option<&Path>,
    out: &Path,
    jobs: Option<usize>,
    progress: &dyn Progress,
) -> Result<(), CaseError> {
    let started = Instant::now();
    let dirs = scenario_dirs(scenarios);
    let scenarios = dirs
        .iter()
        .find(|d| d.join("ch2-case1.toml").exists())
        .cloned()
        .ok_or_else(|| {
            CaseError(format!(
                "no folder of case files (looked for ch2-case1.toml in {}); give --scenarios DIR",
                dirs.iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
    std::fs::create_dir_all(out).map_err(|e| CaseError(format!("{}: {e}", out.display())))?;
    let workers = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    eprintln!("shri repro --all: dynamics stage (alone: it times the algorithms)");
    let t_dyn = Instant::now();
    let dynamics = crate::dynamics::stage(out)?;
    let dyn_s = t_dyn.elapsed().as_secs_f64();
    let specs = case_specs();
    let mut jobs: Vec<Job> = vec![Job::Sweep];
    jobs.extend(specs.iter().cloned().map(Job::Case));
    eprintln!(
        "shri repro --all: {} cases and the ι sweep on {workers} worker threads",
        specs.len()
    );
    let t_cases = Instant::now();
    let done = run_pool(&jobs, workers, &scenarios, out, progress);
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
    report.push_str(&safety_section(&scenarios, out, &specs, &done[1..]));
    report.push_str("## Case studies\n");
    report.push_str(&sections);
    let path = out.join("REPORT.md");
    std::fs::write(&path, &report).map_err(|e| CaseError(format!("{}: {e}", path.display())))?;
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
        Err(CaseError(format!(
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
pub fn run_one(name: &str, scenarios: Option<&Path>, out: &Path) -> Result<(), CaseError> {
    let Some(spec) = case_specs().into_iter().find(|s| s.name == name) else {
        let line = sim(&case_path(name, scenarios)?, out)?;
        println!("{line}");
        return Ok(());
    };
    let file = spec.scenario_stem();
    let path = case_path(file, scenarios)?;
    let dir: PathBuf = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let t0 = Instant::now();
    let output = run_case(&spec, &dir, out).map_err(CaseError)?;
    let (table, tally) = claims_table(&spec.claims, &output.metrics);
    println!(
        "{}: {} -> {} ({:.1} s)\n\n{table}",
        spec.name,
        spec.title,
        out.display(),
        t0.elapsed().as_secs_f64()
    );
    if let Some(why) = &output.stopped {
        return Err(CaseError(format!(
            "{}: the run stopped: {why} (trace, metrics and plots up to then are in {})",
            spec.name,
            out.display()
        )));
    }
    if !tally.missing.is_empty() {
        return Err(CaseError(format!(
            "{}: metrics missing: {}",
            spec.name,
            tally.missing.join(", ")
        )));
    }
    Ok(())
}

/// `shri sim FILE --out DIR`: runs the scenario file, writes its folder;
/// a line saying what was written.
///
/// # Errors
/// An invalid file, an I/O failure, or a run that stopped (after writing
/// the trace, metrics and plots up to then).
pub fn sim(path: &Path, out: &Path) -> Result<String, CaseError> {
    sim_at(path, out, None)
}

/// [`sim`], the controller sampled at `rate` Hz instead of the file's
/// period when given ([`Scenario::at_rate`](crate::Scenario::at_rate)).
///
/// # Errors
/// As [`sim`]; a rate for a continuous scenario.
pub fn sim_at(path: &Path, out: &Path, rate: Option<f64>) -> Result<String, CaseError> {
    let (sc, model) = crate::load(path)?;
    let sc = match rate {
        Some(hz) => sc.at_rate(hz)?,
        None => sc,
    };
    let case =
        crate::run(&sc, &model).map_err(|e| CaseError(format!("{}: {e}", path.display())))?;
    let files = crate::write(&case, out)?;
    match &case.outcome {
        Ok(stats) => Ok(format!(
            "{}: {} rows -> {} ({} files)",
            case.name,
            stats.rows,
            out.display(),
            files.len()
        )),
        Err(e) => Err(CaseError(format!(
            "{}: the run stopped: {e} (trace, metrics and plots up to then are in {})",
            case.name,
            out.display()
        ))),
    }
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
///
/// # Errors
/// No such file, naming the cases that exist.
pub fn case_path(name: &str, dir: Option<&Path>) -> Result<PathBuf, CaseError> {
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
    Err(CaseError(format!(
        "no case study '{name}' (known: {})",
        known.join(", ")
    )))
}
