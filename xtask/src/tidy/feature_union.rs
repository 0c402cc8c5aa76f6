//! The default-feature test runs of CI share the workspace's dependencies:
//! for every group of [`crate::ci::default_groups`], each third-party
//! package `cargo test -p A -p B …` compiles is one the all-features
//! workspace build compiled, with the same features. A package whose
//! features differ is compiled again, and with it every package above it
//! (a proc-macro crate's dependants: nearly all of them, for syn). The
//! cure is a feature in `crates/workspace-hack/Cargo.toml`.

use std::collections::BTreeSet;
use std::path::Path;

use crate::Result;
use crate::workspace::Workspace;

/// Each third-party package of the build `cargo tree <args>` resolves, as
/// `name vX.Y.Z [feature,…]` (test builds: normal, build and dev edges;
/// a package built for the host and for the target with different
/// features gives two lines).
fn resolved(root: &Path, ws: &Workspace, args: &[&str]) -> Result<BTreeSet<String>> {
    let out = crate::cargo()
        .arg("tree")
        .args(args)
        .args([
            "-e",
            "normal,build,dev",
            "--prefix",
            "none",
            "-f",
            "{p} [{f}]",
        ])
        .current_dir(root)
        .output()
        .map_err(|e| format!("cargo tree: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "cargo tree {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let members: BTreeSet<&str> = ws.members.iter().map(|m| m.package.as_str()).collect();
    Ok(String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| l.trim_end().trim_end_matches(" (*)").to_string())
        .filter(|l| {
            let name = l.split(' ').next().unwrap_or("");
            !name.is_empty() && !members.contains(name)
        })
        .collect())
}

/// What `group` compiles that `all` does not have: one line per package,
/// naming what the all-features build has for the same package.
pub(super) fn unshared(all: &BTreeSet<String>, group: &BTreeSet<String>, run: &str) -> Vec<String> {
    let package = |l: &str| l.split(" [").next().unwrap_or(l).to_string();
    group
        .difference(all)
        .map(|l| {
            let p = package(l);
            let there: Vec<&str> = all
                .iter()
                .filter(|a| package(a) == p)
                .map(String::as_str)
                .collect();
            format!(
                "`{run}` compiles `{l}`, the all-features workspace has {}: \
                 add the missing features to crates/workspace-hack/Cargo.toml",
                if there.is_empty() {
                    "no such package".to_string()
                } else {
                    format!("`{}`", there.join("`, `"))
                }
            )
        })
        .collect()
}

/// [`unshared`] for every default-feature group of the CI plan.
pub(super) fn problems(ws: &Workspace) -> Result<Vec<String>> {
    // the workspace as CI builds it: without the Python packages, which
    // maturin builds on their own (`cargo xtask python`)
    let mut args = vec!["--workspace", "--all-features"];
    for p in crate::ci::python_packages(ws) {
        args.extend(["--exclude", p]);
    }
    let all = resolved(&ws.root, ws, &args)?;
    let mut problems = Vec::new();
    for group in crate::ci::default_groups(ws) {
        let mut args = Vec::new();
        for m in &group {
            args.extend(["-p", m.package.as_str()]);
        }
        let run = format!("cargo test {}", args.join(" "));
        problems.extend(unshared(&all, &resolved(&ws.root, ws, &args)?, &run));
    }
    Ok(problems)
}
