//! `cargo xtask`: the project's automation, as plain functions over
//! processes (no dependency on the project's crates).
//!
//! ```text
//! cargo xtask ci       fmt check, clippy -D warnings, `test`, docs -D warnings
//! cargo xtask test     the workspace's tests with all features (unit, integration,
//!                      doc), then every crate built and tested on its own
//! cargo xtask bench [--out DIR] [--compare BASELINE.json] [--save FILE] [--quick]
//!                      every crate's criterion benches → DIR/BENCH.md, DIR/bench.json
//!                      (default out/bench); --compare flags > 10 % regressions
//! cargo xtask repro [--out DIR] [--jobs N]
//!                      the main job: `shri repro --all` → out/repro/REPORT.md
//! cargo xtask conformance [ROBOTS_DIR]
//!                      opt-in: compare `shri dynamics eval` with Pinocchio
//!                      (needs Python and `pip install pin numpy`)
//! ```

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

mod bench;

type Result<T> = std::result::Result<T, String>;

/// Every member but xtask: each is built and tested on its own by `test`
/// (with its default features, and with `--no-default-features` when its
/// defaults are not empty).
const CRATES: &[&str] = &[
    "shri-core",
    "shri-dynamics",
    "shri-nn",
    "shri-blf",
    "shri-riccati",
    "shri-impedance",
    "shri-aan",
    "shri-plant",
    "shri-bridge-zenoh",
    "shri",
];
/// Crates with criterion benches (`cargo xtask bench`).
const BENCHED: &[&str] = &[
    "shri-dynamics",
    "shri-nn",
    "shri-blf",
    "shri-riccati",
    "shri-impedance",
    "shri-aan",
    "shri-plant",
];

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

/// The member's folder (`shri` is `crates/cli`).
fn crate_dir(krate: &str) -> PathBuf {
    let short = match krate {
        "shri" => "cli",
        k => k.strip_prefix("shri-").unwrap_or(k),
    };
    root().join("crates").join(short)
}

/// The `[features]` of a manifest: whether `default` is non-empty, and
/// whether there are features besides `default`.
fn manifest_features(text: &str) -> (bool, bool) {
    let (mut default, mut others) = (false, false);
    let mut in_features = false;
    for line in text.lines().map(str::trim) {
        if line.starts_with('[') && !line.starts_with("[\"") {
            in_features = line == "[features]";
            continue;
        }
        if !in_features || line.is_empty() || line.starts_with('#') {
            continue;
        }
        let Some((key, value)) = line.split_once('=') else {
            continue; // a continuation line of a multi-line list
        };
        if key.trim() == "default" {
            let v = value.trim();
            default = !(v.starts_with('[') && v[1..].trim_start().starts_with(']'));
        } else {
            others = true;
        }
    }
    (default, others)
}

fn crate_features(krate: &str) -> Result<(bool, bool)> {
    let path = crate_dir(krate).join("Cargo.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(manifest_features(&text))
}

/// All tests: the workspace with every feature of every crate (unit,
/// integration, bench targets in test mode, doctests), then each crate
/// alone, as a user who depends on it gets it: its default features (and
/// no default features when those differ), its own dependency features,
/// and all its features when it has optional ones (a feature missing one
/// of its own dependencies shows only there).
fn test() -> Result<()> {
    run(cargo().args(["test", "--workspace", "--all-targets", "--all-features"]))?;
    run(cargo().args(["test", "--workspace", "--doc", "--all-features"]))?;
    for krate in CRATES {
        let (default, optional) = crate_features(krate)?;
        run(cargo().args(["test", "-p", krate]))?;
        if default {
            run(cargo().args(["test", "-p", krate, "--no-default-features"]))?;
        } else {
            eprintln!(
                "xtask: {krate} has no default features: the run above is also its --no-default-features run"
            );
        }
        if optional {
            run(cargo().args(["test", "-p", krate, "--all-features"]))?;
        }
    }
    Ok(())
}

/// What CI runs (`.ci/run`): fmt, clippy `-D warnings` (default and all
/// features), every test of [`test()`], docs with `-D warnings`.
fn ci() -> Result<()> {
    run(cargo().args(["fmt", "--all", "--", "--check"]))?;
    for features in [None, Some("--all-features")] {
        let mut clippy = cargo();
        clippy.args(["clippy", "--workspace", "--all-targets"]);
        clippy.args(features);
        run(clippy.args(["--", "-D", "warnings"]))?;
    }
    test()?;
    run(cargo()
        .args(["doc", "--workspace", "--no-deps", "--all-features"])
        .env("RUSTDOCFLAGS", "-D warnings"))?;
    Ok(())
}

/// Cargo's target folder (`CARGO_TARGET_DIR`, relative to the workspace, or
/// `target/`).
fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(|t| root().join(t))
        .unwrap_or_else(|| root().join("target"))
}

fn shri_release() -> Result<PathBuf> {
    run(cargo().args(["build", "--release", "-p", "shri"]))?;
    Ok(target_dir().join("release/shri"))
}

/// `cargo xtask repro [--out DIR] [--jobs N]`: `shri repro --all` (release
/// build) into out/repro/ by default.
fn repro(args: &[String]) -> Result<()> {
    let shri = shri_release()?;
    let mut cmd = Command::new(&shri);
    cmd.args(["repro", "--all", "--scenarios"])
        .arg(root().join("scenarios"));
    if !args.iter().any(|a| a == "--out") {
        cmd.arg("--out").arg(root().join("out/repro"));
    }
    run(cmd.args(args))
}

fn conformance(dir: Option<String>) -> Result<()> {
    let shri = shri_release()?;
    let dir = dir.unwrap_or_else(|| "../shared/robots".into());
    run(Command::new("bash")
        .arg("tools/conformance/run.sh")
        .arg(dir)
        .env("SHRI", shri))
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let task = args.next().unwrap_or_default();
    let rest: Vec<String> = args.collect();
    let r = match task.as_str() {
        "ci" => ci(),
        "test" => test(),
        "bench" => bench::bench(&rest),
        "repro" => repro(&rest),
        "conformance" => conformance(rest.first().cloned()),
        _ => Err("usage: cargo xtask <ci|test|bench|repro|conformance [ROBOTS_DIR]>".into()),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn features_are_read_from_the_manifest() {
        let m = |t: &str| manifest_features(t);
        assert_eq!(m("[package]\nname = \"x\"\n"), (false, false));
        assert_eq!(m("[features]\ndefault = []\n"), (false, false));
        assert_eq!(
            m("[features]\ndefault = [ ]\nserde = [\"dep:serde\"]\n"),
            (false, true)
        );
        assert_eq!(
            m("[features]\ndefault = [\"plot\"]\nplot = []\n"),
            (true, true)
        );
        assert_eq!(
            m("[features]\ndefault = [\n  \"a\",\n]\na = []\n[dependencies]\nb = \"1\"\n"),
            (true, true)
        );
        // keys of other tables are not features
        assert_eq!(
            m("[dependencies]\nserde = \"1\"\n[features]\n"),
            (false, false)
        );
        // the workspace's own manifests are found and read
        for krate in CRATES {
            crate_features(krate).unwrap();
        }
        assert_eq!(crate_features("shri-plant").unwrap(), (false, true));
    }
}
