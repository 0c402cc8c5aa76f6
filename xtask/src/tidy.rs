//! Tidy checks, as rust-analyzer's `tidy.rs`: ordinary tests that hold the
//! repository to its own rules. Each check is a plain function returning
//! the problems it found (empty: fine), tested against the real repository
//! and against small inputs that show it fails when it should.
//!
//! * the code map of ARCHITECTURE.md has a bullet per workspace member;
//! * its `deps` block states exactly the normal dependencies between
//!   members, optional ones with the feature that enables them;
//! * no `.rs` file is longer than [`MAX_LINES`];
//! * every member has a README, and every library's README has a Rust
//!   example compiled as a doctest of the library;
//! * the default-feature test runs of CI compile no dependency that the
//!   all-features build did not ([`feature_union`]).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::workspace::{DepKind, Member, Workspace};

/// The longest a `.rs` file may be.
const MAX_LINES: usize = 800;

/// Files exempt from [`MAX_LINES`], relative to the workspace root: only
/// generated code belongs here (none today); hand-written code is split.
const GENERATED: &[&str] = &[];

/// Libraries whose README has no Rust example to show: `workspace-hack`
/// (no items: a crate for its dependencies' features) and `shri-python`
/// (its API is Python's: its README's examples are Python, run by its
/// pytest suite, `tests/test_docs.py`).
const NO_EXAMPLE: &[&str] = &["workspace-hack", "shri-python"];

/// The lines of the markdown section `## {title}`, up to the next heading of
/// level one or two (headings inside fenced blocks do not count).
fn section<'a>(md: &'a str, title: &str) -> Option<Vec<&'a str>> {
    let heading = format!("## {title}");
    let mut lines = md.lines().skip_while(|l| l.trim_end() != heading);
    lines.next()?;
    let mut fenced = false;
    let mut out = Vec::new();
    for line in lines {
        if line.starts_with("```") {
            fenced = !fenced;
        }
        if !fenced && (line.starts_with("# ") || line.starts_with("## ")) {
            break;
        }
        out.push(line);
    }
    Some(out)
}

/// A top-level bullet of the code map that starts with a backticked path.
#[derive(Debug, PartialEq)]
enum Bullet<'a> {
    /// `` * `path` (`package`) … ``
    Crate { path: &'a str, package: &'a str },
    /// `` * `path` … `` with no package after the path (a folder or file
    /// that is not a crate, or a crate's bullet written wrongly).
    Other { path: &'a str },
}

fn bullet(line: &str) -> Option<Bullet<'_>> {
    let rest = line.strip_prefix("* `")?;
    let (path, rest) = rest.split_once('`')?;
    let package = rest
        .strip_prefix(" (`")
        .and_then(|r| r.split_once("`)"))
        .map(|(package, _)| package)
        .filter(|p| !p.contains('`'));
    Some(match package {
        Some(package) => Bullet::Crate { path, package },
        None => Bullet::Other { path },
    })
}

/// ARCHITECTURE.md's `## Code map` has one top-level bullet per member,
/// starting exactly with `` * `<path>` (`<package>`) ``, `<path>` the
/// member's folder relative to the workspace root; bullets for other
/// folders and files start with a backticked path and no package.
fn code_map_problems(architecture: &str, members: &[Member]) -> Vec<String> {
    let Some(lines) = section(architecture, "Code map") else {
        return vec!["ARCHITECTURE.md has no `## Code map` section".into()];
    };
    let mut problems = Vec::new();
    let by_path: BTreeMap<&str, &Member> = members.iter().map(|m| (m.path.as_str(), m)).collect();
    let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
    let mut others = BTreeSet::new();
    for b in lines.iter().filter_map(|l| bullet(l)) {
        match b {
            Bullet::Other { path } => {
                others.insert(path);
            }
            Bullet::Crate { path, package } => match by_path.get(path) {
                Some(m) if m.package == package => *seen.entry(path).or_default() += 1,
                Some(m) => problems.push(format!(
                    "code map: `{path}` is the package `{}`, not `{package}`",
                    m.package
                )),
                None => match members.iter().find(|m| m.package == package) {
                    Some(m) => problems.push(format!(
                        "code map: the package `{package}` is in `{}`, not `{path}`",
                        m.path
                    )),
                    None => problems.push(format!(
                        "code map: `{path}` (`{package}`) is not a workspace member"
                    )),
                },
            },
        }
    }
    for m in members {
        match seen.get(m.path.as_str()) {
            Some(1) => {}
            Some(n) => problems.push(format!(
                "code map: {n} bullets for `{}` (`{}`); one is enough",
                m.path, m.package
            )),
            None => {
                let hint = if others.contains(m.path.as_str()) {
                    " (its bullet does not start with exactly that)"
                } else {
                    ""
                };
                problems.push(format!(
                    "code map: no bullet starting with * `{}` (`{}`){hint}",
                    m.path, m.package
                ));
            }
        }
    }
    problems
}

/// An edge of the dependency map: `dep <- dependent`, by folder names.
type Edge = (String, String);

/// The lines of every fenced block whose info string is `info`.
fn fenced_blocks<'a>(md: &'a str, info: &str) -> Vec<Vec<(usize, &'a str)>> {
    let mut blocks = Vec::new();
    let mut current: Option<Vec<(usize, &str)>> = None;
    let mut open = false;
    for (i, line) in md.lines().enumerate() {
        let Some(tag) = line.trim_start().strip_prefix("```") else {
            if let Some(b) = current.as_mut() {
                b.push((i + 1, line));
            }
            continue;
        };
        if open {
            open = false;
            blocks.extend(current.take());
        } else {
            open = true;
            if tag.trim() == info {
                current = Some(Vec::new());
            }
        }
    }
    blocks
}

/// One dependent of a `deps` line: `name` or `name (feature f)`.
fn dependent(text: &str) -> Option<(&str, Option<&str>)> {
    let text = text.trim();
    match text.split_once('(') {
        None => Some((text, None)).filter(|(n, _)| !n.is_empty() && !n.contains(' ')),
        Some((name, rest)) => {
            let feature = rest
                .strip_suffix(')')?
                .trim()
                .strip_prefix("feature ")?
                .trim();
            let name = name.trim();
            let ok = !name.is_empty() && !name.contains(' ') && !feature.is_empty();
            ok.then_some((name, Some(feature)))
        }
    }
}

/// A dependent as a `deps` line writes it.
fn dependent_text(dependent: &str, feature: Option<&str>) -> String {
    match feature {
        Some(f) => format!("{dependent} (feature {f})"),
        None => dependent.to_string(),
    }
}

fn edge_text((dep, dependent): &Edge, feature: Option<&str>) -> String {
    format!("{dep} <- {}", dependent_text(dependent, feature))
}

/// ARCHITECTURE.md has one fenced block with the info string `deps`; its
/// lines (blank lines and `#` comments aside) are
/// `<dep> <- <dependent>, <dependent>, …` by folder name, a dependent
/// written `<name> (feature <f>)` when the dependency is optional and its
/// feature `<f>` enables it. It must state exactly the normal dependencies
/// between members (dev- and build-dependencies are not its subject).
fn deps_problems(architecture: &str, members: &[Member]) -> Vec<String> {
    let blocks = fenced_blocks(architecture, "deps");
    let [block] = blocks.as_slice() else {
        return vec![format!(
            "ARCHITECTURE.md has {} fenced blocks marked ```deps (one is wanted)",
            blocks.len()
        )];
    };
    let mut problems = Vec::new();
    let mut by_dir: BTreeMap<&str, &Member> = BTreeMap::new();
    for m in members {
        if let Some(other) = by_dir.insert(m.dir_name(), m) {
            problems.push(format!(
                "deps: `{}` and `{}` share the folder name `{}`, which the map cannot tell apart",
                other.path,
                m.path,
                m.dir_name()
            ));
        }
    }
    let known = |name: &str, line: usize, problems: &mut Vec<String>| {
        let ok = by_dir.contains_key(name);
        if !ok {
            problems.push(format!(
                "deps, line {line}: `{name}` is not the folder name of a workspace member"
            ));
        }
        ok
    };
    // what ARCHITECTURE.md says: edge → the feature named, if any
    let mut listed: BTreeMap<Edge, Option<String>> = BTreeMap::new();
    for &(n, line) in block {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let Some((dep, dependents)) = line.split_once("<-") else {
            problems.push(format!(
                "deps, line {n}: `{line}` is not `<dep> <- <dependent>, …`"
            ));
            continue;
        };
        let dep = dep.trim();
        if !known(dep, n, &mut problems) {
            continue;
        }
        for d in dependents.split(',') {
            let Some((name, feature)) = dependent(d) else {
                problems.push(format!(
                    "deps, line {n}: `{}` is not `<name>` or `<name> (feature <f>)`",
                    d.trim()
                ));
                continue;
            };
            if !known(name, n, &mut problems) {
                continue;
            }
            let edge = (dep.to_string(), name.to_string());
            if listed
                .insert(edge.clone(), feature.map(str::to_owned))
                .is_some()
            {
                problems.push(format!(
                    "deps, line {n}: `{}` is listed more than once",
                    edge_text(&edge, None)
                ));
            }
        }
    }
    let (actual, not_normal) = cargo_edges(members);
    for (edge, feature) in &listed {
        let text = edge_text(edge, feature.as_deref());
        match (actual.get(edge), feature) {
            (None, _) => {
                let hint = if not_normal.contains(edge) {
                    " (it is a dev- or build-dependency only)"
                } else {
                    ""
                };
                problems.push(format!(
                    "ARCHITECTURE.md names a dependency that Cargo.toml lacks: {text}{hint}"
                ));
            }
            (Some((false, _)), None) => {}
            (Some((true, enabling)), Some(f)) if enabling.contains(f.as_str()) => {}
            (Some((false, _)), Some(f)) => problems.push(format!(
                "feature mismatch: ARCHITECTURE.md has {text}, but in Cargo.toml the \
                 dependency is not optional (write `{}`, or make it optional under feature {f})",
                edge_text(edge, None)
            )),
            (Some((true, enabling)), _) => problems.push(format!(
                "feature mismatch: ARCHITECTURE.md has {text}, but in Cargo.toml the \
                 dependency is optional, enabled by feature {} (write `{}`)",
                names(enabling),
                edge_text(edge, enabling.iter().next().copied()),
            )),
        }
    }
    for (edge, (optional, enabling)) in &actual {
        if !listed.contains_key(edge) {
            let feature = if *optional {
                enabling.iter().next().copied()
            } else {
                None
            };
            problems.push(format!(
                "Cargo.toml has a dependency ARCHITECTURE.md does not name: {}",
                edge_text(edge, feature)
            ));
        }
    }
    problems
}

/// Normal dependencies: edge → (whether it is optional, the features of
/// the dependent that enable it).
type NormalEdges<'a> = BTreeMap<Edge, (bool, BTreeSet<&'a str>)>;

/// Cargo's dependencies between `members` by folder names: the normal ones
/// (edge → whether it is optional, the features that enable it), and the
/// edges that exist only as dev- or build-dependencies.
fn cargo_edges(members: &[Member]) -> (NormalEdges<'_>, BTreeSet<Edge>) {
    let mut normal = NormalEdges::new();
    let mut other = BTreeSet::new();
    for m in members {
        for d in &m.deps {
            let Some(target) = members.iter().find(|t| t.package == d.package) else {
                continue;
            };
            let edge = (target.dir_name().to_string(), m.dir_name().to_string());
            if d.kind != DepKind::Normal {
                other.insert(edge);
                continue;
            }
            // optional only if every entry is (a dependency can be listed
            // again for a target)
            let entry = normal.entry(edge).or_insert((true, BTreeSet::new()));
            entry.0 &= d.optional;
            if d.optional {
                entry.1.extend(m.features_enabling(&d.key));
            }
        }
    }
    other.retain(|e| !normal.contains_key(e));
    (normal, other)
}

/// The `deps` block that states Cargo's normal dependencies between
/// `members` (an optional one with the first feature that enables it).
fn cargo_deps_block(members: &[Member]) -> String {
    let mut lines: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for ((dep, dependent), (optional, enabling)) in cargo_edges(members).0 {
        let feature = enabling.iter().next().filter(|_| optional).copied();
        lines
            .entry(dep)
            .or_default()
            .push(dependent_text(&dependent, feature));
    }
    let mut block = String::from("```deps\n");
    for (dep, dependents) in lines {
        block.push_str(&format!("{dep} <- {}\n", dependents.join(", ")));
    }
    block + "```\n"
}

fn names(set: &BTreeSet<&str>) -> String {
    if set.is_empty() {
        "(none)".into()
    } else {
        set.iter().copied().collect::<Vec<_>>().join(" or ")
    }
}

/// Every `.rs` file under `root`, skipping `.git`, `out/` at the root and
/// every folder named `target`.
fn rust_files(root: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let path = e.path();
            let Ok(kind) = e.file_type() else { continue };
            let name = e.file_name();
            if kind.is_dir() {
                let skip = name == "target" || name == ".git" || (dir == root && name == "out");
                if !skip {
                    stack.push(path);
                }
            } else if kind.is_file() && path.extension().is_some_and(|x| x == "rs") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

/// No `.rs` file under `root` has more than [`MAX_LINES`] lines, but those
/// in [`GENERATED`].
fn file_length_problems(root: &Path) -> Vec<String> {
    let mut problems = Vec::new();
    for path in rust_files(root) {
        let rel = path.strip_prefix(root).unwrap_or(&path);
        let rel_text = rel.to_string_lossy().replace('\\', "/");
        if GENERATED.contains(&rel_text.as_str()) {
            continue;
        }
        match std::fs::read_to_string(&path) {
            Ok(text) => {
                let n = text.lines().count();
                if n > MAX_LINES {
                    problems.push(format!("{rel_text}: {n} lines (at most {MAX_LINES})"));
                }
            }
            Err(e) => problems.push(format!("{rel_text}: {e}")),
        }
    }
    problems
}

/// Whether `md` has a fenced Rust block that rustdoc compiles (```` ```rust ````,
/// also with attributes such as `no_run`, but not `ignore`).
fn has_rust_example(md: &str) -> bool {
    md.lines().any(|l| {
        l.trim_start().strip_prefix("```").is_some_and(|info| {
            let mut attrs = info
                .split([',', ' '])
                .map(str::trim)
                .filter(|a| !a.is_empty());
            attrs.next() == Some("rust") && attrs.all(|a| a != "ignore")
        })
    })
}

/// Every member has a `README.md` beside its manifest; a member with a lib
/// target has a Rust example in it, and the lib's root file includes it as
/// docs (`#![doc = include_str!("../README.md")]`, or the same on a
/// `#[cfg(doctest)]` item), so the example is compiled as a doctest.
/// `read` gives a file's text (`None`: there is no such file).
fn readme_problems(members: &[Member], read: &dyn Fn(&Path) -> Option<String>) -> Vec<String> {
    let mut problems = Vec::new();
    for m in members {
        let Some(readme) = read(&m.dir.join("README.md")) else {
            problems.push(format!("{}: no README.md", m.path));
            continue;
        };
        let Some(lib) = &m.lib else { continue };
        if NO_EXAMPLE.contains(&m.package.as_str()) {
            continue;
        }
        if !has_rust_example(&readme) {
            problems.push(format!(
                "{}/README.md has no ```rust example (the library `{}` has one to show)",
                m.path, m.package
            ));
        }
        let Some(up) = lib
            .parent()
            .and_then(|d| d.strip_prefix(&m.dir).ok())
            .map(|d| d.components().count())
        else {
            problems.push(format!(
                "{}: the lib root {} is outside the package",
                m.path,
                lib.display()
            ));
            continue;
        };
        let include = format!("doc=include_str!(\"{}README.md\")", "../".repeat(up));
        let lib_rel = format!(
            "{}/{}",
            m.path,
            lib.strip_prefix(&m.dir).unwrap_or(lib).display()
        );
        match read(lib) {
            None => problems.push(format!("{lib_rel}: cannot be read")),
            Some(text) => {
                let squeezed: String = text.chars().filter(|c| !c.is_whitespace()).collect();
                if !squeezed.contains(&include) {
                    problems.push(format!(
                        "{lib_rel}: no `#![doc = include_str!(\"{}README.md\")]` (or the same \
                         on a #[cfg(doctest)] item): the README's examples are not doctests",
                        "../".repeat(up)
                    ));
                }
            }
        }
    }
    problems
}

mod feature_union;

#[cfg(test)]
mod tests;
