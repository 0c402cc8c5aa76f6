//! `cargo xtask`: the project's automation, as plain functions over
//! processes (no dependency on the project's crates). The members, their
//! targets, features and dependencies come from `cargo metadata`
//! ([`workspace`]); no crate is named here.
//!
//! ```text
//! cargo xtask ci [--print]
//!                      fmt check; clippy -D warnings on the workspace (all
//!                      features) and on every crate alone with each of its
//!                      distinct feature sets; `test`; docs -D warnings; then
//!                      the wall time per stage (--print: the commands only)
//! cargo xtask test [--print]
//!                      every test with all features (workspace: unit,
//!                      integration, bench targets in test mode, doc), then
//!                      `cargo test -p X` where X's default features differ,
//!                      then `python`
//! cargo xtask python [--release] [-- PYTEST_ARGS]
//!                      the Python module (crates/python) built by maturin into
//!                      target/python-venv (made and provisioned with its pinned
//!                      requirements: needs python3 with venv and pip, and the
//!                      network once), then pytest on its tests
//! cargo xtask bench [--out DIR] [--compare BASELINE.json] [--save FILE] [--quick]
//!                      every crate's criterion benches → DIR/BENCH.md, DIR/bench.json
//!                      (default out/bench); --compare flags > 10 % regressions
//! cargo xtask repro [--out DIR] [--jobs N]
//!                      the main job: `shri repro --all` → out/repro/REPORT.md
//! cargo xtask sweep [--runs N] [--out DIR] [SCENARIO.toml]
//!                      opt-in: `shri sim --monte-carlo N --rate R` at 500 Hz,
//!                      1 kHz and 2 kHz (default 10⁴ runs each of
//!                      scenarios/safety-arm7-1khz.toml) → DIR/<R>hz/, and the
//!                      classes of each rate printed (default out/sweep)
//! cargo xtask conformance [--corpus DIR] [--out DIR] [--mimic M] …
//!                      opt-in: compare `shri dynamics eval` with Pinocchio
//!                      (needs Python and `pip install pin numpy`)
//! cargo xtask pinocchio [--rounds 5] [--robots DIR] [--pinocchio BIN] [--shri BIN] [--label L] [--out DIR]
//!                      opt-in: shri's dynamics beside the C++ Pinocchio bench of
//!                      tools/pinocchio-bench, interleaved rounds on iiwa14, ur5,
//!                      panda, g1_29dof → DIR/PINOCCHIO-<L>.md|json (default
//!                      out/bench, label native); a skip line without the binary.
//!                      `bench` runs it too.
//! cargo xtask soak [--minutes 10] [--rate 1000] [--out DIR] [--only RUN,..]
//!                  [--reference-samples 20000]
//!                      opt-in: first raw zenoh's and the bridge's round trip
//!                      between two processes (the reference), then the bridge
//!                      across two processes for M minutes each idle (late
//!                      periods judged against the reference), with a
//!                      two-period deadline re-armed by an operator and by
//!                      the plant itself (--auto-rearm), beside a CPU
//!                      hog (re-armed after each fault), and with the
//!                      controller killed half-way and replaced → DIR/SOAK.md,
//!                      soak.json, the logs (default out/soak)
//! ```

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

mod bench;
mod ci;
mod conformance;
mod pinocchio;
mod python;
mod soak;
#[cfg(test)]
mod tidy;
mod workspace;

use workspace::Workspace;

type Result<T> = std::result::Result<T, String>;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn run(cmd: &mut Command) -> Result<()> {
    eprintln!("$ {}", render(cmd));
    let status = cmd
        .current_dir(root())
        .status()
        .map_err(|e| format!("{}: {e}", render(cmd)))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("`{}` failed ({status})", render(cmd)))
    }
}

fn render(cmd: &Command) -> String {
    let mut s = cmd.get_program().to_string_lossy().into_owned();
    for a in cmd.get_args() {
        s.push(' ');
        s.push_str(&a.to_string_lossy());
    }
    s
}

fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

/// Builds the `shri` binary with cargo profile `profile` from the member
/// that has it; its path.
pub(crate) fn shri_binary(ws: &Workspace, profile: &str) -> Result<PathBuf> {
    let owner = ws.bin_owner("shri")?;
    run(cargo().args([
        "build",
        "--profile",
        profile,
        "-p",
        &owner.package,
        "--bin",
        "shri",
    ]))?;
    Ok(ws.target_dir.join(profile).join("shri"))
}

/// The `shri` binary of the benchmarks: the release profile.
pub(crate) fn shri_release(ws: &Workspace) -> Result<PathBuf> {
    shri_binary(ws, "release")
}

/// `cargo xtask repro [--out DIR] [--jobs N]`: `shri repro --all` into
/// out/repro/ by default, built with the `repro` profile (the release
/// optimisations without debug info: the workspace's `Cargo.toml` says
/// why).
fn repro(ws: &Workspace, args: &[String]) -> Result<()> {
    let shri = shri_binary(ws, "repro")?;
    let mut cmd = Command::new(&shri);
    cmd.args(["repro", "--all", "--scenarios"])
        .arg(ws.root.join("scenarios"));
    if !args.iter().any(|a| a == "--out") {
        cmd.arg("--out").arg(ws.root.join("out/repro"));
    }
    run(cmd.args(args))
}

/// `cargo xtask sweep`: the Monte-Carlo classes of a `[safety]` scenario
/// at the rates of issue 16, with the release `shri`.
fn sweep(ws: &Workspace, args: &[String]) -> Result<()> {
    let (mut runs, mut out, mut file) = (
        10_000usize,
        ws.root.join("out/sweep"),
        ws.root.join("scenarios/safety-arm7-1khz.toml"),
    );
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--runs" => {
                runs = it
                    .next()
                    .and_then(|v| v.parse().ok())
                    .ok_or("--runs needs a number")?;
            }
            "--out" => out = PathBuf::from(it.next().ok_or("--out needs a folder")?),
            f if !f.starts_with('-') => file = PathBuf::from(f),
            other => return Err(format!("sweep: unknown argument {other}")),
        }
    }
    let shri = shri_binary(ws, "repro")?;
    let mut table = String::from(
        "| rate | runs | within | crossed within | largest within | outside | crossed outside | wall (s) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for rate in [500, 1000, 2000] {
        let dir = out.join(format!("{rate}hz"));
        let start = std::time::Instant::now();
        run(Command::new(&shri)
            .arg("sim")
            .arg(&file)
            .args([
                "--monte-carlo",
                &runs.to_string(),
                "--rate",
                &rate.to_string(),
            ])
            .arg("--out")
            .arg(&dir))?;
        let wall = start.elapsed().as_secs_f64();
        let text = std::fs::read_to_string(dir.join("metrics.json"))
            .map_err(|e| format!("{}: {e}", dir.display()))?;
        let m: serde_json::Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
        let v = |k: &str| m[k].as_f64().unwrap_or(f64::NAN);
        table.push_str(&format!(
            "| {rate} Hz | {} | {} | {} | {:.6} | {} | {} | {wall:.0} |\n",
            v("runs"),
            v("runs_within_assumptions"),
            v("crossed_within_assumptions"),
            // the ratio of a URDF-limit case, or max |ξ| of a (2.45) case
            [
                "max_joint_limit_ratio_within_assumptions",
                "max_abs_xi_within_assumptions"
            ]
            .iter()
            .map(|k| v(k))
            .find(|x| !x.is_nan())
            .unwrap_or(f64::NAN),
            v("runs_outside_assumptions"),
            v("crossed_outside_assumptions"),
        ));
    }
    std::fs::write(out.join("SWEEP.md"), &table).map_err(|e| e.to_string())?;
    println!("{table}");
    Ok(())
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let task = args.next().unwrap_or_default();
    let rest: Vec<String> = args.collect();
    let r = Workspace::load().and_then(|ws| match task.as_str() {
        "ci" => ci::run_or_print(&ws, &ci::ci_plan(&ws), &rest),
        "test" => ci::run_or_print(&ws, &ci::test_plan(&ws), &rest),
        "bench" => bench::bench(&ws, &rest),
        "repro" => repro(&ws, &rest),
        "sweep" => sweep(&ws, &rest),
        "conformance" => conformance::conformance(&ws, &rest),
        "pinocchio" => pinocchio::compare(&ws, &rest).map(|_| ()),
        "soak" => soak::soak(&ws, &rest),
        "python" => python::python(&ws, &rest),
        _ => Err(
            "usage: cargo xtask <ci [--print]|test [--print]|python [--release] [-- PYTEST_ARGS]|bench|repro|sweep|conformance [--corpus DIR] [--out DIR] [--mimic independent|coupled|both]|pinocchio|soak [--minutes M] [--rate HZ] [--only RUN,..]>"
                .into(),
        ),
    });
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}
