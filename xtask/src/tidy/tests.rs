//! The tidy checks on the real repository, and on small inputs that show
//! each check fails when it should.

use super::*;
use crate::workspace::Dep;

fn workspace() -> Workspace {
    Workspace::load().expect("cargo metadata")
}

fn architecture(ws: &Workspace) -> String {
    let path = ws.root.join("ARCHITECTURE.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn assert_none(what: &str, problems: Vec<String>) {
    assert!(
        problems.is_empty(),
        "{what}: {} problem(s):\n  {}",
        problems.len(),
        problems.join("\n  ")
    );
}

// the real repository

#[test]
fn the_code_map_has_a_bullet_per_member() {
    let ws = workspace();
    assert_none(
        "ARCHITECTURE.md's code map",
        code_map_problems(&architecture(&ws), &ws.members),
    );
}

#[test]
fn the_dependency_map_is_cargos() {
    let ws = workspace();
    let problems = deps_problems(&architecture(&ws), &ws.members);
    assert!(
        problems.is_empty(),
        "ARCHITECTURE.md's deps block: {} problem(s):\n  {}\nCargo's metadata gives:\n{}",
        problems.len(),
        problems.join("\n  "),
        cargo_deps_block(&ws.members)
    );
}

#[test]
fn no_file_is_too_long() {
    assert_none("long files", file_length_problems(&workspace().root));
}

#[test]
fn every_crate_has_a_readme_with_a_doctest() {
    let read = |p: &Path| std::fs::read_to_string(p).ok();
    assert_none("READMEs", readme_problems(&workspace().members, &read));
}

// synthetic inputs: each check fails when it should

fn dep(package: &str, kind: DepKind, optional: bool) -> Dep {
    Dep {
        package: package.into(),
        key: package.into(),
        kind,
        optional,
        default_features: true,
        features: Vec::new(),
    }
}

/// core; nn <- core; blf <- core, nn, dynamics (optional, feature geo);
/// cli <- all (and a dev-dependency on plant); xtask.
fn members() -> Vec<Member> {
    let core = Member::new("shri-core", "crates/core");
    let dynamics = Member::new("shri-dynamics", "crates/dynamics");
    let mut nn = Member::new("shri-nn", "crates/nn");
    nn.deps = vec![dep("shri-core", DepKind::Normal, false)];
    let mut blf = Member::new("shri-blf", "crates/blf");
    blf.deps = vec![
        dep("shri-core", DepKind::Normal, false),
        dep("shri-nn", DepKind::Normal, false),
        dep("shri-dynamics", DepKind::Normal, true),
        dep("shri-core", DepKind::Dev, false),
    ];
    blf.features = [
        ("default".to_string(), vec![]),
        ("geo".to_string(), vec!["dep:shri-dynamics".to_string()]),
    ]
    .into();
    let plant = Member::new("shri-plant", "crates/plant");
    let mut cli = Member::new("shri", "crates/cli");
    cli.deps = ["shri-core", "shri-nn", "shri-blf", "shri-dynamics"]
        .map(|p| dep(p, DepKind::Normal, false))
        .into();
    cli.deps.push(dep("shri-plant", DepKind::Dev, false));
    let xtask = Member::new("xtask", "xtask");
    vec![core, dynamics, nn, blf, plant, cli, xtask]
}

const CODE_MAP: &str = "# Architecture\n\n## Code map\n\n\
    * `crates/core` (`shri-core`) — traits.\n\
    * `crates/dynamics` (`shri-dynamics`) — algorithms:\n  \
      * `crates/nope` (`nope`) — nested bullets do not count;\n\
    * `crates/nn` (`shri-nn`) — networks.\n\
    * `crates/blf` (`shri-blf`) — barriers.\n\
    * `crates/plant` (`shri-plant`) — plants.\n\
    * `scenarios/` — not a crate.\n\
    * `crates/cli` (`shri`) — the CLI.\n\
    * `xtask` (`xtask`) — automation.\n\n\
    ## Invariants\n\n* `crates/gone` (`gone`) — another section.\n";

#[test]
fn the_code_map_check_accepts_a_complete_map() {
    assert_eq!(
        code_map_problems(CODE_MAP, &members()),
        Vec::<String>::new()
    );
}

#[test]
fn the_code_map_check_finds_missing_extra_and_wrong_bullets() {
    let md = CODE_MAP
        .replace("* `xtask` (`xtask`)", "* `xtask`")
        .replace("* `crates/nn` (`shri-nn`)", "* `crates/nn` (`shri-net`)")
        .replace(
            "* `crates/plant` (`shri-plant`)",
            "* `crates/sim` (`shri-plant`)",
        )
        .replace("* `scenarios/`", "* `crates/python` (`shri-python`)");
    let problems = code_map_problems(&md, &members());
    assert_eq!(
        problems,
        [
            "code map: `crates/nn` is the package `shri-nn`, not `shri-net`",
            "code map: the package `shri-plant` is in `crates/plant`, not `crates/sim`",
            "code map: `crates/python` (`shri-python`) is not a workspace member",
            "code map: no bullet starting with * `crates/nn` (`shri-nn`)",
            "code map: no bullet starting with * `crates/plant` (`shri-plant`)",
            "code map: no bullet starting with * `xtask` (`xtask`) (its bullet does not start with exactly that)",
        ]
    );
    let twice = CODE_MAP.replace(
        "* `xtask` (`xtask`) — automation.",
        "* `xtask` (`xtask`) — automation.\n* `xtask` (`xtask`) — again.",
    );
    assert_eq!(
        code_map_problems(&twice, &members()),
        ["code map: 2 bullets for `xtask` (`xtask`); one is enough"]
    );
    assert_eq!(
        code_map_problems("# Architecture\n", &members()),
        ["ARCHITECTURE.md has no `## Code map` section"]
    );
}

const DEPS: &str = "# Architecture\n\n```\nnot <- this one\n```\n\n```deps\n\
    # dep <- dependents\n\
    core <- nn, blf, cli\n\
    \n\
    nn <- blf, cli\n\
    dynamics <- blf (feature geo)\n\
    dynamics <- cli\n\
    blf <- cli\n\
    ```\n";

#[test]
fn the_deps_check_accepts_the_exact_map() {
    assert_eq!(deps_problems(DEPS, &members()), Vec::<String>::new());
    // and the block it suggests
    let block = cargo_deps_block(&members());
    assert_eq!(
        block,
        "```deps\nblf <- cli\ncore <- blf, cli, nn\ndynamics <- blf (feature geo), cli\nnn <- blf, cli\n```\n"
    );
    assert_eq!(deps_problems(&block, &members()), Vec::<String>::new());
    // the same round trip on the real workspace's metadata
    let ws = workspace();
    let real = cargo_deps_block(&ws.members);
    assert_eq!(
        deps_problems(&real, &ws.members),
        Vec::<String>::new(),
        "{real}"
    );
}

#[test]
fn the_deps_check_finds_extra_missing_and_feature_mismatches() {
    let md = DEPS
        .replace("core <- nn, blf, cli", "core <- nn, blf, cli, dynamics")
        .replace("blf <- cli\n", "plant <- cli\n")
        .replace("dynamics <- blf (feature geo)", "dynamics <- blf");
    assert_eq!(
        deps_problems(&md, &members()),
        [
            "ARCHITECTURE.md names a dependency that Cargo.toml lacks: core <- dynamics",
            "feature mismatch: ARCHITECTURE.md has dynamics <- blf, but in Cargo.toml the \
             dependency is optional, enabled by feature geo (write `dynamics <- blf (feature geo)`)",
            "ARCHITECTURE.md names a dependency that Cargo.toml lacks: plant <- cli \
             (it is a dev- or build-dependency only)",
            "Cargo.toml has a dependency ARCHITECTURE.md does not name: blf <- cli",
        ]
    );
    let md = DEPS
        .replace(
            "dynamics <- blf (feature geo)",
            "dynamics <- blf (feature limits)",
        )
        .replace("blf <- cli", "blf <- cli (feature x)");
    assert_eq!(
        deps_problems(&md, &members()),
        [
            "feature mismatch: ARCHITECTURE.md has blf <- cli (feature x), but in Cargo.toml \
             the dependency is not optional (write `blf <- cli`, or make it optional under feature x)",
            "feature mismatch: ARCHITECTURE.md has dynamics <- blf (feature limits), but in \
             Cargo.toml the dependency is optional, enabled by feature geo (write \
             `dynamics <- blf (feature geo)`)",
        ]
    );
    let md = DEPS.replace(
        "blf <- cli",
        "blf <- cli, cli\nplot <- cli\nblf, nn\nnn <- blf (geo)",
    );
    assert_eq!(
        deps_problems(&md, &members()),
        [
            "deps, line 14: `blf <- cli` is listed more than once",
            "deps, line 15: `plot` is not the folder name of a workspace member",
            "deps, line 16: `blf, nn` is not `<dep> <- <dependent>, …`",
            "deps, line 17: `blf (geo)` is not `<name>` or `<name> (feature <f>)`",
        ]
    );
    let none = "```\ncore <- nn\n```\n";
    assert_eq!(
        deps_problems(none, &members()),
        ["ARCHITECTURE.md has 0 fenced blocks marked ```deps (one is wanted)"]
    );
}

/// A fresh folder under the system's temporary one.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xtask-tidy-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_length_check_finds_long_files_outside_target_folders() {
    let root = scratch("length");
    let long = "// line\n".repeat(MAX_LINES + 1);
    let files = [
        ("crates/a/src/long.rs", long.as_str()),
        ("crates/a/src/short.rs", &long[8..]),
        ("crates/a/src/notes.txt", long.as_str()),
        ("target/debug/build/gen.rs", long.as_str()),
        ("crates/a/target/gen.rs", long.as_str()),
        ("out/repro/x.rs", long.as_str()),
        ("crates/out/long.rs", long.as_str()),
        (".git/x.rs", long.as_str()),
    ];
    for (path, text) in files {
        let path = root.join(path);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    let problems = file_length_problems(&root);
    let _ = std::fs::remove_dir_all(&root);
    assert_eq!(
        problems,
        [
            "crates/a/src/long.rs: 801 lines (at most 800)",
            "crates/out/long.rs: 801 lines (at most 800)",
        ]
    );
}

#[test]
fn the_readme_check_wants_a_readme_and_a_doctest() {
    let mut lib = Member::new("shri-core", "crates/core");
    lib.lib = Some(lib.dir.join("src/lib.rs"));
    let mut bin = Member::new("xtask", "xtask");
    bin.bins = vec!["xtask".into()];
    let members = [lib, bin];
    let files = |readme: &str, lib_rs: &str| -> BTreeMap<PathBuf, String> {
        [
            ("/ws/crates/core/README.md", readme),
            ("/ws/crates/core/src/lib.rs", lib_rs),
            ("/ws/xtask/README.md", "# xtask\n"),
        ]
        .into_iter()
        .filter(|(_, text)| !text.is_empty())
        .map(|(p, t)| (PathBuf::from(p), t.to_string()))
        .collect()
    };
    let check = |files: BTreeMap<PathBuf, String>| {
        readme_problems(&members, &|p: &Path| files.get(p).cloned())
    };
    let good_readme = "# core\n\n```rust\nassert!(true);\n```\n";
    let good_lib = "#![doc = include_str!(\"../README.md\")]\n";
    assert_eq!(check(files(good_readme, good_lib)), Vec::<String>::new());
    let doctest_item =
        "#[cfg(doctest)]\n#[doc = include_str!( \"../README.md\" )]\nstruct ReadmeDoctests;\n";
    assert_eq!(
        check(files(good_readme, doctest_item)),
        Vec::<String>::new()
    );
    assert_eq!(
        check(files("# core\n\n```rust,no_run\nloop {}\n```\n", good_lib)),
        Vec::<String>::new()
    );
    for readme in ["# core\n", "```rust,ignore\nx\n```\n", "```text\nx\n```\n"] {
        assert_eq!(
            check(files(readme, good_lib)),
            [
                "crates/core/README.md has no ```rust example (the library `shri-core` has one to show)"
            ]
        );
    }
    assert_eq!(
        check(files(good_readme, "//! Core.\n")),
        [
            "crates/core/src/lib.rs: no `#![doc = include_str!(\"../README.md\")]` (or the same on a \
          #[cfg(doctest)] item): the README's examples are not doctests"
        ]
    );
    assert_eq!(check(files("", good_lib)), ["crates/core: no README.md"]);
    let mut no_xtask_readme = files(good_readme, good_lib);
    no_xtask_readme.remove(Path::new("/ws/xtask/README.md"));
    assert_eq!(check(no_xtask_readme), ["xtask: no README.md"]);
}

#[test]
fn default_feature_tests_reuse_the_workspace_dependencies() {
    let problems = feature_union::problems(&workspace()).expect("cargo tree");
    assert_none("default-feature test runs", problems);
}

#[test]
fn the_feature_union_check_names_a_package_built_twice() {
    let set =
        |lines: &[&str]| -> BTreeSet<String> { lines.iter().map(|l| l.to_string()).collect() };
    let all = set(&[
        "syn v2.0.1 (proc-macro) [derive,full]",
        "serde v1.0.2 [std]",
        "serde v1.0.2 [alloc]",
    ]);
    // the same packages, a subset of the host/target variants: fine
    let run = "cargo test -p a";
    assert_eq!(
        feature_union::unshared(&all, &set(&["serde v1.0.2 [std]"]), run),
        Vec::<String>::new()
    );
    let problems = feature_union::unshared(
        &all,
        &set(&["syn v2.0.1 (proc-macro) [derive]", "libm v0.2.0 []"]),
        run,
    );
    assert_eq!(
        problems,
        [
            "`cargo test -p a` compiles `libm v0.2.0 []`, the all-features workspace has no such \
             package: add the missing features to crates/workspace-hack/Cargo.toml",
            "`cargo test -p a` compiles `syn v2.0.1 (proc-macro) [derive]`, the all-features \
             workspace has `syn v2.0.1 (proc-macro) [derive,full]`: add the missing features to \
             crates/workspace-hack/Cargo.toml",
        ]
    );
}
