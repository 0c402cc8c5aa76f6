//! `cargo xtask ci` and `cargo xtask test`: the plan as data (a list of
//! cargo commands built from the workspace's metadata), run in order with
//! the wall time of each stage, or printed (`--print`).

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use crate::workspace::{Features, Member, Workspace};
use crate::{Result, cargo};

/// One command of the plan: `cargo <args>` with `env`, in a named stage.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Step {
    pub(crate) stage: &'static str,
    pub(crate) args: Vec<String>,
    pub(crate) env: Vec<(&'static str, &'static str)>,
}

impl Step {
    fn cargo(stage: &'static str, args: &[&str]) -> Step {
        Step {
            stage,
            args: args.iter().map(|a| a.to_string()).collect(),
            env: Vec::new(),
        }
    }

    /// The same command with `var=value` in its environment.
    fn with(mut self, var: (&'static str, &'static str)) -> Step {
        self.env.push(var);
        self
    }

    /// The command as a shell would take it (`RUSTDOCFLAGS='-D warnings' cargo doc …`).
    pub(crate) fn render(&self) -> String {
        let mut parts: Vec<String> = self
            .env
            .iter()
            .map(|(k, v)| format!("{k}={}", quote(v)))
            .collect();
        parts.push("cargo".into());
        parts.extend(self.args.iter().map(|a| quote(a)));
        parts.join(" ")
    }

    /// The process: `cargo <args>`, except that a `cargo xtask …` step runs
    /// this very binary (cargo would build xtask again under the step's
    /// `RUSTFLAGS`).
    fn command(&self, root: &Path) -> Command {
        let mut cmd = match (
            self.args.first().map(String::as_str),
            std::env::current_exe(),
        ) {
            (Some("xtask"), Ok(me)) => {
                let mut c = Command::new(me);
                c.args(&self.args[1..]);
                c
            }
            _ => {
                let mut c = cargo();
                c.args(&self.args);
                c
            }
        };
        cmd.current_dir(root);
        for (k, v) in &self.env {
            cmd.env(k, v);
        }
        cmd
    }
}

/// `s` quoted for a POSIX shell where it needs it.
fn quote(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_=./:,+@%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// The stages of [`ci_plan`] and [`test_plan`].
const BUILD_WORKSPACE: &str = "build and lint (workspace, all features, all targets)";
const TEST_WORKSPACE: &str = "test (workspace, all features)";
const TEST_DOC: &str = "doctest (workspace, all features)";
const TEST_DEFAULT: &str = "test (each crate, default features)";
const TEST_PYTHON: &str = "test (the Python module, pytest)";

/// Every test, once with all features and once more under default features
/// where those differ:
///
/// * the workspace with `--all-features` (unit, integration and binary
///   tests), then its doctests. Bench targets are not run (in CI they are
///   built and linted by the first stage of [`ci_plan`]);
/// * `cargo test -p X` for each member whose default features are not all
///   of its features. Needed because in the workspace run Cargo unifies
///   features: every member is built with all its features, and a
///   dependency with the union of what all its dependents ask for, so a
///   test that fails (or does not compile) without an optional feature
///   never shows there. A member without optional features was already run
///   as it is; compiling every member alone with each of its feature sets
///   is the job of clippy in [`ci_plan`]. Members that do not widen each
///   other's features ([`Member::widens`]) share one `cargo test -p A -p B
///   …` (one build of what they share), each still with its own default
///   features;
/// * `cargo xtask python` when a member is a Python package (has a
///   `pyproject.toml`): the module built by maturin, then pytest
///   ([`crate::python`]).
pub(crate) fn test_plan(ws: &Workspace) -> Vec<Step> {
    let mut plan = vec![
        Step::cargo(
            TEST_WORKSPACE,
            &with_excluded(
                ws,
                &[
                    "test",
                    "--workspace",
                    "--all-features",
                    "--lib",
                    "--bins",
                    "--tests",
                ],
            ),
        ),
        Step::cargo(
            TEST_DOC,
            &with_excluded(ws, &["test", "--workspace", "--all-features", "--doc"]),
        ),
    ];
    for group in default_groups(ws) {
        let mut args = vec!["test"];
        for m in group {
            args.extend(["-p", m.package.as_str()]);
        }
        plan.push(Step::cargo(TEST_DEFAULT, &args));
    }
    if !python_packages(ws).is_empty() {
        plan.push(Step::cargo(TEST_PYTHON, &["xtask", "python"]));
    }
    plan
}

/// The members that are Python packages (a `pyproject.toml` beside the
/// manifest): their tests are pytest's, and their library links against
/// libpython unless maturin builds it, so the workspace's `cargo test`
/// commands leave them out (Cargo builds a library's unit-test binary for
/// `--lib` even with `test = false`).
pub(crate) fn python_packages(ws: &Workspace) -> Vec<&str> {
    ws.members
        .iter()
        .filter(|m| m.dir.join("pyproject.toml").is_file())
        .map(|m| m.package.as_str())
        .collect()
}

/// `args` with `--exclude P` for each of [`python_packages`].
fn with_excluded<'a>(ws: &'a Workspace, args: &[&'a str]) -> Vec<&'a str> {
    let mut out = args.to_vec();
    for p in python_packages(ws) {
        out.extend(["--exclude", p]);
    }
    out
}

/// The members whose default features are not all of their features, in
/// groups that can be tested in one run: no member of a group asks another
/// for features beyond its default (greedily, in path order).
pub(crate) fn default_groups(ws: &Workspace) -> Vec<Vec<&Member>> {
    let mut groups: Vec<Vec<&Member>> = Vec::new();
    for m in ws
        .members
        .iter()
        .filter(|m| m.default_features() != m.all_features())
    {
        let fits = |g: &Vec<&Member>| g.iter().all(|o| !o.widens(m) && !m.widens(o));
        match groups.iter_mut().find(|g| fits(g)) {
            Some(g) => g.push(m),
            None => groups.push(vec![m]),
        }
    }
    groups
}

/// The compiler wrapper under which CI builds the workspace's own crates:
/// Clippy's driver is rustc with Clippy's lints added, and it compiles as
/// rustc does (code generation included) when it is not asked to stop after
/// checking — the Linux kernel builds its Rust this way (`make CLIPPY=1`).
/// Cargo applies `RUSTC_WORKSPACE_WRAPPER` to workspace members only, so
/// the dependencies are the same artifacts as without it.
const LINT_WRAPPER: (&str, &str) = ("RUSTC_WORKSPACE_WRAPPER", "clippy-driver");

/// Warnings are errors in every CI command: lints of our crates (rustc's
/// and, under [`LINT_WRAPPER`], Clippy's); dependencies are compiled with
/// `--cap-lints allow` whatever the flags. The same flags for every command,
/// so that none rebuilds what another built.
const DENY_WARNINGS: (&str, &str) = ("RUSTFLAGS", "-D warnings");

/// What CI runs (`.ci/run`):
///
/// * `cargo fmt --check`;
/// * the workspace with all features, every target (libraries, binaries,
///   tests, benches), built once for testing under Clippy's driver
///   ([`LINT_WRAPPER`]): one compilation both lints our crates and
///   produces the test binaries. (A separate `cargo clippy --workspace
///   --all-targets` would type-check every crate a second time, in check
///   mode, beside the build.) Benches are built, not run: a criterion
///   bench in test mode only checks that it starts;
/// * [`test_plan`], under the same wrapper (nothing is rebuilt; the
///   default-feature runs lint what they compile);
/// * clippy `-D warnings` on every member alone — its library and
///   binaries, what a user who depends on it compiles — once per distinct
///   feature set among default, `--no-default-features` and
///   `--all-features`: check mode, which finds what the workspace's feature
///   unification hides (a `#[cfg(feature)]` item used without its feature,
///   a dependency feature a crate needs but does not ask for) without
///   building test binaries;
/// * `cargo doc` with `RUSTDOCFLAGS=-D warnings` (it shares the checked
///   dependencies of the clippy runs before it).
///
/// Every command has [`DENY_WARNINGS`].
pub(crate) fn ci_plan(ws: &Workspace) -> Vec<Step> {
    let mut plan = vec![
        Step::cargo("fmt", &["fmt", "--all", "--", "--check"]),
        Step::cargo(
            BUILD_WORKSPACE,
            &with_excluded(
                ws,
                &[
                    "test",
                    "--workspace",
                    "--all-features",
                    "--all-targets",
                    "--no-run",
                ],
            ),
        )
        .with(LINT_WRAPPER),
    ];
    plan.extend(test_plan(ws).into_iter().map(|s| s.with(LINT_WRAPPER)));
    for m in &ws.members {
        for set in m.feature_sets() {
            let mut args = vec!["clippy", "-p", &m.package];
            args.extend(set.flags());
            args.extend(["--", "-D", "warnings"]);
            let stage = match set {
                Features::Default => "clippy (each crate, default features)",
                Features::None => "clippy (each crate, no default features)",
                Features::All => "clippy (each crate, all features)",
            };
            plan.push(Step::cargo(stage, &args));
        }
    }
    plan.push(
        Step::cargo(
            "doc",
            &["doc", "--workspace", "--no-deps", "--all-features"],
        )
        .with(("RUSTDOCFLAGS", "-D warnings")),
    );
    for step in &mut plan[1..] {
        step.env.insert(0, DENY_WARNINGS);
    }
    plan
}

/// The wall time of each stage, in the order the stages first ran.
#[derive(Default)]
struct Timings(Vec<(&'static str, usize, Duration)>);

impl Timings {
    fn add(&mut self, stage: &'static str, took: Duration) {
        match self.0.iter_mut().find(|(s, _, _)| *s == stage) {
            Some((_, n, t)) => {
                *n += 1;
                *t += took;
            }
            None => self.0.push((stage, 1, took)),
        }
    }

    fn table(&self) -> String {
        let width = self.0.iter().map(|(s, _, _)| s.len()).max().unwrap_or(0);
        let mut out = format!("{:width$}  commands  seconds\n", "stage");
        let (mut n_all, mut t_all) = (0, Duration::ZERO);
        for (stage, n, t) in &self.0 {
            out.push_str(&format!(
                "{stage:width$}  {n:>8}  {:>7.1}\n",
                t.as_secs_f64()
            ));
            n_all += n;
            t_all += *t;
        }
        out.push_str(&format!(
            "{:width$}  {n_all:>8}  {:>7.1}\n",
            "total",
            t_all.as_secs_f64()
        ));
        out
    }
}

/// Runs `plan` in `root` in order (each command echoed as `$ cmd` on
/// stderr), stops at the first failure, and prints the wall time per stage
/// either way.
pub(crate) fn execute(root: &Path, plan: &[Step]) -> Result<()> {
    let mut timings = Timings::default();
    let mut result = Ok(());
    for step in plan {
        let line = step.render();
        eprintln!("$ {line}");
        let start = Instant::now();
        let status = step.command(root).status();
        timings.add(step.stage, start.elapsed());
        match status {
            Ok(s) if s.success() => {}
            Ok(s) => {
                result = Err(format!("`{line}` failed ({s})"));
                break;
            }
            Err(e) => {
                result = Err(format!("{line}: {e}"));
                break;
            }
        }
    }
    eprintln!("\nxtask: wall time per stage\n{}", timings.table());
    result
}

/// `cargo xtask ci|test [--print]`: runs `plan` in the workspace, or
/// prints it (one command a line, on stdout) with `--print`.
pub(crate) fn run_or_print(ws: &Workspace, plan: &[Step], args: &[String]) -> Result<()> {
    match args {
        [] => execute(&ws.root, plan),
        [p] if p == "--print" => {
            for step in plan {
                println!("{}", step.render());
            }
            Ok(())
        }
        _ => Err(format!("unknown arguments {args:?} (only --print)")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::workspace::Member;
    use std::path::PathBuf;

    fn member(package: &str, features: &[(&str, &[&str])]) -> Member {
        let mut m = Member::new(package, &format!("crates/{package}"));
        m.features = features
            .iter()
            .map(|(k, v)| (k.to_string(), v.iter().map(|s| s.to_string()).collect()))
            .collect();
        m
    }

    fn synthetic() -> Workspace {
        Workspace {
            root: PathBuf::from("/ws"),
            target_dir: PathBuf::from("/ws/target"),
            members: vec![
                member("plain", &[]),
                member("opt", &[("default", &[]), ("serde", &["dep:serde"])]),
                member(
                    "full",
                    &[("default", &["plot"]), ("plot", &[]), ("json", &[])],
                ),
            ],
        }
    }

    #[test]
    fn the_ci_plan_covers_each_crate_with_each_distinct_feature_set() {
        let plan: Vec<String> = ci_plan(&synthetic()).iter().map(Step::render).collect();
        let deny = "RUSTFLAGS='-D warnings'";
        let lint = "RUSTC_WORKSPACE_WRAPPER=clippy-driver";
        let expected = [
            "cargo fmt --all -- --check".to_string(),
            format!("{deny} {lint} cargo test --workspace --all-features --all-targets --no-run"),
            format!("{deny} {lint} cargo test --workspace --all-features --lib --bins --tests"),
            format!("{deny} {lint} cargo test --workspace --all-features --doc"),
            format!("{deny} {lint} cargo test -p opt -p full"),
            format!("{deny} cargo clippy -p plain -- -D warnings"),
            format!("{deny} cargo clippy -p opt -- -D warnings"),
            format!("{deny} cargo clippy -p opt --all-features -- -D warnings"),
            format!("{deny} cargo clippy -p full -- -D warnings"),
            format!("{deny} cargo clippy -p full --no-default-features -- -D warnings"),
            format!("{deny} cargo clippy -p full --all-features -- -D warnings"),
            format!(
                "{deny} RUSTDOCFLAGS='-D warnings' cargo doc --workspace --no-deps --all-features"
            ),
        ];
        assert_eq!(plan, expected);
        // `cargo xtask test` alone: the same test commands, as a user runs them
        let tests: Vec<String> = test_plan(&synthetic()).iter().map(Step::render).collect();
        let bare: Vec<String> = expected[2..5]
            .iter()
            .map(|s| s.replace(&format!("{deny} {lint} "), ""))
            .collect();
        assert_eq!(tests, bare);
    }

    /// A member that asks another for a non-default feature is not tested
    /// in the same run (the other would be tested with that feature on).
    #[test]
    fn members_that_widen_each_other_are_tested_apart() {
        let mut ws = synthetic();
        let dep = |package: &str, features: &[&str]| crate::workspace::Dep {
            package: package.into(),
            key: package.into(),
            kind: crate::workspace::DepKind::Normal,
            optional: false,
            default_features: true,
            features: features.iter().map(|f| f.to_string()).collect(),
        };
        ws.members[2].deps.push(dep("opt", &["serde"]));
        let tests: Vec<String> = test_plan(&ws).iter().map(Step::render).collect();
        assert_eq!(tests[2..], ["cargo test -p opt", "cargo test -p full"]);
        // asking only for what the default gives does not widen
        ws.members[2].deps[0].features.clear();
        let tests: Vec<String> = test_plan(&ws).iter().map(Step::render).collect();
        assert_eq!(tests[2..], ["cargo test -p opt -p full"]);
    }

    #[test]
    fn the_real_plan_has_every_member() {
        let ws = Workspace::load().unwrap();
        let plan: Vec<String> = ci_plan(&ws).iter().map(Step::render).collect();
        for m in &ws.members {
            let alone = format!("cargo clippy -p {} -- -D warnings", m.package);
            assert!(
                plan.iter().any(|s| s.ends_with(&alone)),
                "{alone} is not in {plan:#?}"
            );
        }
        assert!(
            plan.iter()
                .filter(|s| s.contains("cargo test --workspace")
                    && s.ends_with("--exclude shri-python"))
                .count()
                == 3
        );
        // the Python package's suite, with the Rust suite's flags
        assert!(
            plan.iter()
                .any(|s| s == "RUSTFLAGS='-D warnings' RUSTC_WORKSPACE_WRAPPER=clippy-driver cargo xtask python"),
            "{plan:#?}"
        );
    }

    #[test]
    fn stage_times_add_up() {
        let mut t = Timings::default();
        t.add("fmt", Duration::from_millis(400));
        t.add("clippy", Duration::from_secs(10));
        t.add("clippy", Duration::from_secs(5));
        let table = t.table();
        assert_eq!(
            table,
            "stage   commands  seconds\n\
             fmt            1      0.4\n\
             clippy         2     15.0\n\
             total          3     15.4\n"
        );
    }

    #[test]
    fn a_plan_runs_in_order_and_stops_at_the_first_failure() {
        let ok = Step::cargo("version", &["--version"]);
        let root = crate::root();
        assert_eq!(execute(&root, &[ok.clone(), ok.clone()]), Ok(()));
        let bad = Step::cargo("bad", &["no-such-subcommand-of-cargo"]);
        let err = execute(&root, &[ok, bad.clone(), bad]).unwrap_err();
        assert!(
            err.starts_with("`cargo no-such-subcommand-of-cargo` failed"),
            "{err}"
        );
    }

    #[test]
    fn arguments_are_quoted_for_the_shell() {
        assert_eq!(quote("--all"), "--all");
        assert_eq!(quote("-D warnings"), "'-D warnings'");
        assert_eq!(quote("*"), "'*'");
        assert_eq!(quote("it's"), r"'it'\''s'");
        assert_eq!(quote(""), "''");
    }
}
