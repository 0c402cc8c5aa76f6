//! `cargo xtask bench`: every crate's criterion benches and the zenoh
//! bridge's round trip, into `BENCH.md` and `bench.json`.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::workspace::Workspace;
use crate::{Result, cargo, render, run, shri_release};

/// Options of `cargo xtask bench`.
struct BenchOptions {
    out: PathBuf,
    compare: Option<PathBuf>,
    save: Option<PathBuf>,
    quick: bool,
}

fn bench_options(ws: &Workspace, args: &[String]) -> Result<BenchOptions> {
    let mut o = BenchOptions {
        out: ws.root.join("out/bench"),
        compare: None,
        save: None,
        quick: false,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .map(PathBuf::from)
                .ok_or_else(|| format!("{name} needs a value"))
        };
        match a.as_str() {
            "--out" => o.out = value("--out")?,
            "--compare" => o.compare = Some(value("--compare")?),
            "--save" => o.save = Some(value("--save")?),
            "--quick" => o.quick = true,
            other => {
                return Err(format!(
                    "bench: unknown option '{other}' (--out DIR, --compare BASELINE.json, --save BASELINE.json, --quick)"
                ));
            }
        }
    }
    Ok(o)
}

/// One measured benchmark: its id and median (ns).
type Medians = Vec<(String, f64)>;

/// Median estimates of the criterion benchmarks under `dir` written since
/// `since` (older results of benches that no longer exist are ignored).
fn criterion_medians(dir: &Path, since: std::time::SystemTime) -> Result<Medians> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n == "new") {
                    found.push(p);
                } else {
                    stack.push(p);
                }
            }
        }
    }
    let mut out = Vec::new();
    for d in found {
        let est = d.join("estimates.json");
        let fresh = std::fs::metadata(&est)
            .and_then(|m| m.modified())
            .is_ok_and(|t| t >= since);
        if !fresh {
            continue;
        }
        let read = |p: &Path| -> Result<serde_json::Value> {
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
        };
        let id = read(&d.join("benchmark.json"))?["full_id"]
            .as_str()
            .map(str::to_owned)
            .ok_or_else(|| format!("{}: no full_id", d.display()))?;
        let median = read(&est)?["median"]["point_estimate"]
            .as_f64()
            .ok_or_else(|| format!("{}: no median", est.display()))?;
        out.push((id, median));
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// A time in ns with a readable unit.
fn human_time(ns: f64) -> (String, &'static str) {
    if ns >= 1e9 {
        (format!("{:.3}", ns / 1e9), "s")
    } else if ns >= 1e6 {
        (format!("{:.3}", ns / 1e6), "ms")
    } else if ns >= 1e3 {
        (format!("{:.3}", ns / 1e3), "µs")
    } else {
        (format!("{ns:.1}"), "ns")
    }
}

/// The CPU model (`/proc/cpuinfo`), or the architecture.
pub(crate) fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// The machine, for BENCH.md: CPU model and logical cores.
fn machine() -> String {
    let cpu = cpu_model();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next().map(str::to_owned))
        .unwrap_or_else(|| "?".into());
    format!("{cpu}, {cores} logical cores, load average {load} at the start")
}

/// The BENCH.md table of `medians` (ns), against `baseline` if given, and
/// the benches more than 10 % slower than their baseline.
fn bench_table(
    medians: &[(String, f64)],
    baseline: Option<&std::collections::BTreeMap<String, f64>>,
) -> (String, Vec<String>) {
    let mut md = String::from(match baseline {
        None => "| bench | median | unit |\n|---|---|---|\n",
        Some(_) => "| bench | median | unit | baseline | change | |\n|---|---|---|---|---|---|\n",
    });
    let mut regressions = Vec::new();
    for (id, ns) in medians {
        let (v, unit) = human_time(*ns);
        match baseline.map(|b| b.get(id)) {
            None => md.push_str(&format!("| {id} | {v} | {unit} |\n")),
            Some(None) => md.push_str(&format!("| {id} | {v} | {unit} | — | new | |\n")),
            Some(Some(b)) => {
                let change = ns / b - 1.0;
                // tail latencies over loopback are too noisy for a 10 % rule
                let flag = if change > 0.10 && !id.ends_with("(p99)") {
                    regressions.push(format!("{id}: {:+.1} %", 100.0 * change));
                    "⚠ regression"
                } else {
                    ""
                };
                let (bv, bu) = human_time(*b);
                md.push_str(&format!(
                    "| {id} | {v} | {unit} | {bv} {bu} | {:+.1} % | {flag} |\n",
                    100.0 * change
                ));
            }
        }
    }
    if let Some(b) = baseline {
        for id in b.keys().filter(|k| !medians.iter().any(|(m, _)| m == *k)) {
            md.push_str(&format!(
                "| {id} | — | | | gone (in the baseline only) | |\n"
            ));
        }
    }
    (md, regressions)
}

/// `cargo xtask bench [--out DIR] [--compare BASELINE.json] [--save FILE] [--quick]`:
/// every crate's criterion benches, then `DIR/BENCH.md` (bench, median,
/// unit, machine) and `DIR/bench.json` (the medians in ns: a baseline for
/// `--compare`, which flags benches more than 10 % slower and then fails).
pub(crate) fn bench(ws: &Workspace, args: &[String]) -> Result<()> {
    let o = bench_options(ws, args)?;
    let baseline: Option<std::collections::BTreeMap<String, f64>> = match &o.compare {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            let doc: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?;
            let benches = doc["median_ns"]
                .as_object()
                .ok_or_else(|| format!("{}: no median_ns object", p.display()))?;
            Some(
                benches
                    .iter()
                    .filter_map(|(k, v)| v.as_f64().map(|v| (k.clone(), v)))
                    .collect(),
            )
        }
        None => None,
    };
    let machine = machine();
    let started = std::time::SystemTime::now();
    let mut cmd = cargo();
    cmd.arg("bench");
    // the members with bench targets
    for m in ws.members.iter().filter(|m| m.benches) {
        cmd.args(["-p", &m.package]);
    }
    // the bench targets only: the libtest harness of lib targets knows no --noplot
    // every feature, so feature-gated benches (shri-blf workspace-limits) run too
    cmd.args(["--all-features", "--bench", "*", "--", "--noplot"]);
    if o.quick {
        cmd.args(["--warm-up-time", "0.5", "--measurement-time", "1"]);
    }
    run(&mut cmd)?;
    let mut medians = criterion_medians(&ws.target_dir.join("criterion"), started)?;
    if medians.is_empty() {
        return Err("no criterion results were written".into());
    }
    let n_criterion = medians.len();
    // the bridge's round trip is a latency distribution over loopback, not a
    // criterion bench: `shri bridge bench` measures it beside raw zenoh
    let shri = shri_release(ws)?;
    let samples = if o.quick { "5000" } else { "20000" };
    let mut cmd = Command::new(&shri);
    cmd.args([
        "bridge",
        "bench",
        "--json",
        "--realtime-seconds",
        "0",
        "--samples",
        samples,
        "--cross-process",
        "--rate",
        "1000",
    ])
    .current_dir(&ws.root);
    eprintln!("$ {}", render(&cmd));
    let out = cmd
        .output()
        .map_err(|e| format!("{}: {e}", shri.display()))?;
    if !out.status.success() {
        return Err(format!(
            "shri bridge bench failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let doc: serde_json::Value =
        serde_json::from_slice(&out.stdout).map_err(|e| format!("shri bridge bench: {e}"))?;
    // two processes paced at 1 kHz (the path users run), and in one
    // process back to back
    for (path, label) in [
        ("/round_trip", "two processes, 1 kHz"),
        ("/in_process/round_trip", "one process"),
    ] {
        for (side, name) in [
            ("bridge", "bridge round trip"),
            ("raw", "raw zenoh ping-pong"),
        ] {
            for stat in ["median", "p99"] {
                let us = doc
                    .pointer(&format!("{path}/{side}/{stat}_us"))
                    .and_then(serde_json::Value::as_f64)
                    .ok_or_else(|| format!("shri bridge bench: no {path}/{side}/{stat}_us"))?;
                medians.push((format!("zenoh/{name}, {label} ({stat})"), us * 1e3));
            }
        }
    }
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let mut md = format!(
        "# shri benchmarks\n\nMachine: {machine}. `cargo xtask bench{}`: {n_criterion} criterion benches \
         ({}; seeded inputs; the median of criterion's samples), and the zenoh bridge's state→command \
         round trip over loopback TCP beside a raw zenoh ping-pong of the same payload (`shri bridge \
         bench --cross-process`, {samples} samples: between two processes paced at 1 kHz, and in \
         one process back to back; median and p99).\n\n",
        if o.quick { " --quick" } else { "" },
        if o.quick {
            "--warm-up-time 0.5 --measurement-time 1"
        } else {
            "each bench's own settings"
        },
    );
    let (table, regressions) = bench_table(&medians, baseline.as_ref());
    if baseline.is_some() {
        md.push_str(&format!(
            "Compared with `{}`; ⚠ marks a median more than 10 % above the baseline's (p99 rows \
             are shown, not flagged).\n\n",
            o.compare.as_deref().unwrap_or(Path::new("?")).display()
        ));
    }
    md.push_str(&table);
    // Pinocchio side by side, when its bench is built (a skip line otherwise)
    let mut pin_args = vec!["--out".to_string(), o.out.display().to_string()];
    if o.quick {
        pin_args.extend(["--rounds".to_string(), "1".to_string()]);
    }
    let pin = crate::pinocchio::compare(ws, &pin_args)?;
    md.push_str(if pin.is_empty() {
        "\nPinocchio: not compared (no `tools/pinocchio-bench` binary; `cargo xtask pinocchio` says how).\n"
    } else {
        "\n"
    });
    md.push_str(&pin);
    let doc = serde_json::json!({
        "machine": machine,
        "quick": o.quick,
        "median_ns": medians.iter().map(|(k, v)| (k.clone(), serde_json::json!(v))).collect::<serde_json::Map<String, serde_json::Value>>(),
    });
    let json = serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())? + "\n";
    let md_path = o.out.join("BENCH.md");
    std::fs::write(&md_path, md).map_err(|e| format!("{}: {e}", md_path.display()))?;
    let json_path = o.out.join("bench.json");
    std::fs::write(&json_path, &json).map_err(|e| format!("{}: {e}", json_path.display()))?;
    if let Some(save) = &o.save {
        std::fs::write(save, &json).map_err(|e| format!("{}: {e}", save.display()))?;
    }
    println!(
        "wrote {} and {} ({} benches)",
        md_path.display(),
        json_path.display(),
        medians.len()
    );
    if regressions.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{} regression(s) over 10 %: {}",
            regressions.len(),
            regressions.join(", ")
        ))
    }
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn benches_over_ten_percent_slower_are_flagged() {
        let medians = vec![
            ("a".to_string(), 1099.0),
            ("b".to_string(), 1111.0),
            ("c".to_string(), 500.0),
            ("d".to_string(), 2.5e6),
        ];
        let baseline = [("a", 1000.0), ("b", 1000.0), ("c", 1000.0), ("e", 1.0)]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect();
        let (md, regressions) = bench_table(&medians, Some(&baseline));
        assert_eq!(regressions, vec!["b: +11.1 %".to_string()]);
        assert!(
            md.contains("| a | 1.099 | µs | 1.000 µs | +9.9 % |  |"),
            "{md}"
        );
        assert!(
            md.contains("| c | 500.0 | ns | 1.000 µs | -50.0 % |  |"),
            "{md}"
        );
        assert!(md.contains("| d | 2.500 | ms | — | new | |"), "{md}");
        assert!(
            md.contains("| e | — | | | gone (in the baseline only) | |"),
            "{md}"
        );
        let (plain, none) = bench_table(&medians, None);
        assert!(none.is_empty() && plain.starts_with("| bench | median | unit |\n"));
    }
}
