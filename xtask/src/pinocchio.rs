//! `cargo xtask pinocchio`: shri's dynamics beside Pinocchio's, in one run
//! on the machine at hand — `shri dynamics bench --json` and the C++
//! Pinocchio baseline of `tools/pinocchio-bench` on the same URDF and end
//! frame, round after round (the two alternate within a round, and which
//! goes first alternates between rounds), so that a drift of the machine
//! hits both. Per robot and algorithm: each side's median over the rounds,
//! the median of the per-round ratios shri / Pinocchio and their range. A
//! row is a lead only when every round's ratio is below 1.
//!
//! Opt-in: without the Pinocchio binary (built by
//! `tools/pinocchio-bench/build.sh`) or the robots it prints one line
//! saying so and succeeds, so that `cargo xtask bench` needs no Python or
//! C++ toolchain.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::workspace::Workspace;
use crate::{Result, render, shri_release};

/// The algorithms both programs time, in their JSON keys.
const ALGORITHMS: [&str; 7] = [
    "fk", "jacobian", "rnea", "crba", "coriolis", "gravity", "aba",
];

/// The robots of issue 17, in `../shared/robots`.
const ROBOTS: [&str; 4] = ["iiwa14", "ur5", "panda", "g1_29dof"];

/// Options of `cargo xtask pinocchio`.
pub(crate) struct Options {
    rounds: usize,
    robots: PathBuf,
    pinocchio: Option<PathBuf>,
    shri: Option<PathBuf>,
    label: String,
    out: PathBuf,
}

fn options(ws: &Workspace, args: &[String]) -> Result<Options> {
    let mut o = Options {
        rounds: 5,
        robots: ws.root.join("../shared/robots"),
        pinocchio: std::env::var_os("PINOCCHIO_BENCH").map(PathBuf::from),
        shri: None,
        label: "native".into(),
        out: ws.root.join("out/bench"),
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{name} needs a value"))
        };
        match a.as_str() {
            "--rounds" => {
                o.rounds = value("--rounds")?
                    .parse()
                    .ok()
                    .filter(|n| *n >= 1)
                    .ok_or("--rounds needs a whole number ≥ 1")?;
            }
            "--robots" => o.robots = value("--robots")?.into(),
            "--pinocchio" => o.pinocchio = Some(value("--pinocchio")?.into()),
            "--shri" => o.shri = Some(value("--shri")?.into()),
            "--label" => o.label = value("--label")?,
            "--out" => o.out = value("--out")?.into(),
            other => {
                return Err(format!(
                    "pinocchio: unknown option '{other}' (--rounds N, --robots DIR, --pinocchio BIN, \
                     --shri BIN, --label NAME, --out DIR)"
                ));
            }
        }
    }
    Ok(o)
}

/// The Pinocchio binary: the option, `$PINOCCHIO_BENCH`, or build.sh's default.
fn pinocchio_binary(o: &Options) -> Option<PathBuf> {
    o.pinocchio
        .clone()
        .or_else(|| Some(PathBuf::from("/tmp/pinocchio-bench/bench")))
        .filter(|p| p.is_file())
}

/// Runs `cmd` and parses the JSON object it prints.
fn json_of(cmd: &mut Command) -> Result<serde_json::Value> {
    let out = cmd.output().map_err(|e| format!("{}: {e}", render(cmd)))?;
    if !out.status.success() {
        return Err(format!(
            "`{}` failed: {}",
            render(cmd),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| format!("{}: {e}", render(cmd)))
}

/// ns per call of every algorithm in `doc`, in [`ALGORITHMS`] order.
fn times(doc: &serde_json::Value, who: &str) -> Result<[f64; 7]> {
    let mut t = [0.0; 7];
    for (k, name) in ALGORITHMS.iter().enumerate() {
        t[k] = doc[*name]
            .as_f64()
            .filter(|v| *v > 0.0)
            .ok_or_else(|| format!("{who}: no '{name}' time"))?;
    }
    Ok(t)
}

/// The median of `v` (not empty).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// One table row: per-round times of both sides.
struct Row {
    robot: String,
    algorithm: &'static str,
    shri: Vec<f64>,
    pin: Vec<f64>,
}

impl Row {
    /// (shri median, Pinocchio median, ratio median, ratio min, ratio max).
    fn summary(&self) -> (f64, f64, f64, f64, f64) {
        let mut ratios: Vec<f64> = self
            .shri
            .iter()
            .zip(&self.pin)
            .map(|(s, p)| s / p)
            .collect();
        let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ratios.iter().copied().fold(0.0, f64::max);
        let r = median(&mut ratios);
        (
            median(&mut self.shri.clone()),
            median(&mut self.pin.clone()),
            r,
            lo,
            hi,
        )
    }
}

/// The verdict of a ratio range: a lead only when every round is below 1.
fn verdict(lo: f64, hi: f64) -> &'static str {
    if hi < 1.0 {
        "ahead"
    } else if lo > 1.0 {
        "**behind**"
    } else {
        "level (range spans 1)"
    }
}

/// `cargo xtask pinocchio`: the side-by-side table → `OUT/PINOCCHIO-<label>.md`
/// and `.json`; the table on stdout. Returns the Markdown (empty when skipped).
pub(crate) fn compare(ws: &Workspace, args: &[String]) -> Result<String> {
    let o = options(ws, args)?;
    let Some(pin) = pinocchio_binary(&o) else {
        println!(
            "pinocchio: skipped — no Pinocchio bench binary (build it with tools/pinocchio-bench/build.sh, \
             or point --pinocchio / $PINOCCHIO_BENCH at it)"
        );
        return Ok(String::new());
    };
    let robots: Vec<(String, PathBuf)> = ROBOTS
        .iter()
        .map(|r| (r.to_string(), o.robots.join(format!("{r}.urdf"))))
        .filter(|(_, p)| p.is_file())
        .collect();
    if robots.is_empty() {
        println!(
            "pinocchio: skipped — none of {ROBOTS:?} under {}",
            o.robots.display()
        );
        return Ok(String::new());
    }
    let shri = match &o.shri {
        Some(p) => p.clone(),
        None => shri_release(ws)?,
    };
    let mut rows: Vec<Row> = Vec::new();
    let mut frames = Vec::new();
    for (name, urdf) in &robots {
        // the end frame shri picks (the leaf moved by most joints), for both
        let doc = json_of(
            Command::new(&shri)
                .args(["dynamics", "bench", "--json", "--calls", "100", "--urdf"])
                .arg(urdf),
        )?;
        let ee = doc["ee_link"]
            .as_str()
            .ok_or("shri dynamics bench: no ee_link")?
            .to_string();
        frames.push((name.clone(), ee));
        for algorithm in ALGORITHMS {
            rows.push(Row {
                robot: name.clone(),
                algorithm,
                shri: Vec::new(),
                pin: Vec::new(),
            });
        }
    }
    for round in 0..o.rounds {
        for (r, ((_, urdf), (_, ee))) in robots.iter().zip(&frames).enumerate() {
            let run_shri = || -> Result<[f64; 7]> {
                let doc = json_of(
                    Command::new(&shri)
                        .args([
                            "dynamics", "bench", "--json", "--calls", "500000", "--ee", ee,
                        ])
                        .arg("--urdf")
                        .arg(urdf),
                )?;
                times(&doc, "shri")
            };
            let run_pin = || -> Result<[f64; 7]> {
                let doc =
                    json_of(
                        Command::new(&pin)
                            .arg(urdf)
                            .args(["--frame", ee, "--min-time", "1"]),
                    )?;
                times(&doc, "pinocchio")
            };
            let (s, p) = if round % 2 == 0 {
                let s = run_shri()?;
                (s, run_pin()?)
            } else {
                let p = run_pin()?;
                (run_shri()?, p)
            };
            for k in 0..ALGORITHMS.len() {
                let row = &mut rows[r * ALGORITHMS.len() + k];
                row.shri.push(s[k]);
                row.pin.push(p[k]);
            }
        }
        eprintln!("pinocchio: round {} of {} done", round + 1, o.rounds);
    }
    let md = table(&o, &rows, &frames, &shri, &pin);
    let json = serde_json::json!({
        "label": o.label,
        "rounds": o.rounds,
        "rows": rows.iter().map(|r| {
            let (s, p, m, lo, hi) = r.summary();
            serde_json::json!({"robot": r.robot, "algorithm": r.algorithm, "shri_ns": s,
                "pinocchio_ns": p, "ratio": m, "ratio_min": lo, "ratio_max": hi,
                "shri_rounds_ns": r.shri, "pinocchio_rounds_ns": r.pin})
        }).collect::<Vec<_>>(),
    });
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let base = o.out.join(format!("PINOCCHIO-{}", o.label));
    let write = |p: PathBuf, text: String| -> Result<()> {
        std::fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))
    };
    write(base.with_extension("md"), md.clone())?;
    write(
        base.with_extension("json"),
        serde_json::to_string_pretty(&json).map_err(|e| e.to_string())? + "\n",
    )?;
    println!("{md}");
    Ok(md)
}

fn table(
    o: &Options,
    rows: &[Row],
    frames: &[(String, String)],
    shri: &Path,
    pin: &Path,
) -> String {
    let cpu = crate::bench::cpu_model();
    let mut md = format!(
        "## shri beside Pinocchio ({label})\n\n{cpu}; {rounds} interleaved rounds of `{shri} dynamics bench \
         --json --calls 500000` and `{pin} URDF --frame EE --min-time 1` (ns per call, mean over the \
         calls of a round); shown: each side's median over the rounds, the median of the rounds' \
         ratios shri / Pinocchio and their range. A row is \"ahead\" only when every round's ratio is \
         below 1. Same work on both sides: fixed base, the same end frame (below), `jacobian` = \
         forward kinematics + that frame's Jacobian (shri in the world frame, Pinocchio \
         LOCAL_WORLD_ALIGNED, both over the frame's supporting joints only), `crba` = the joint-space \
         inertia matrix (Pinocchio fills the upper triangle only; shri computes each entry once \
         and writes it into both triangles, so shri does slightly more), `coriolis` = the matrix `C(q, q̇)`.\n\nEnd frames: {frames}.\n\n\
         | robot | algorithm | shri (ns) | Pinocchio (ns) | ratio | range | |\n|---|---|---|---|---|---|---|\n",
        label = o.label,
        rounds = o.rounds,
        shri = shri.display(),
        pin = pin.display(),
        frames = frames
            .iter()
            .map(|(r, f)| format!("{r} `{f}`"))
            .collect::<Vec<_>>()
            .join(", "),
    );
    for r in rows {
        let (s, p, m, lo, hi) = r.summary();
        md.push_str(&format!(
            "| {} | {} | {s:.0} | {p:.0} | {m:.2} | {lo:.2}–{hi:.2} | {} |\n",
            r.robot,
            r.algorithm,
            verdict(lo, hi)
        ));
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lead_needs_every_round_below_one() {
        assert_eq!(verdict(0.5, 0.99), "ahead");
        assert_eq!(verdict(0.9, 1.01), "level (range spans 1)");
        assert_eq!(verdict(1.01, 1.2), "**behind**");
        let row = Row {
            robot: "r".into(),
            algorithm: "fk",
            shri: vec![1.0, 3.0, 2.0],
            pin: vec![2.0, 2.0, 2.0],
        };
        let (s, p, m, lo, hi) = row.summary();
        assert_eq!((s, p, m, lo, hi), (2.0, 2.0, 1.0, 0.5, 1.5));
    }
}
