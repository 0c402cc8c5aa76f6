//! The workspace as `cargo metadata --no-deps` describes it: its members,
//! their folders, targets, `[features]` and dependencies on each other.
//! Nothing here knows a crate by name.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use cargo_metadata::{DependencyKind, MetadataCommand, TargetKind};

use crate::Result;

/// The workspace: its root, Cargo's target folder and its members.
pub(crate) struct Workspace {
    pub(crate) root: PathBuf,
    pub(crate) target_dir: PathBuf,
    /// Sorted by path.
    pub(crate) members: Vec<Member>,
}

/// One workspace member.
#[derive(Clone, Debug)]
pub(crate) struct Member {
    /// The package name (`shri-core`).
    pub(crate) package: String,
    /// The manifest's folder relative to the workspace root, `/`-separated
    /// (`crates/core`).
    pub(crate) path: String,
    /// The manifest's folder.
    pub(crate) dir: PathBuf,
    /// The lib target's root file (a library crate can have doctests).
    #[cfg_attr(
        not(test),
        allow(dead_code, reason = "read by the tidy checks (tests)")
    )]
    pub(crate) lib: Option<PathBuf>,
    /// The names of the bin targets.
    pub(crate) bins: Vec<String>,
    /// Whether the package has bench targets.
    pub(crate) benches: bool,
    /// `[features]`, as Cargo reports them (implicit features of optional
    /// dependencies included).
    pub(crate) features: BTreeMap<String, Vec<String>>,
    /// Dependencies on other members.
    pub(crate) deps: Vec<Dep>,
}

/// A dependency of a member on another member.
#[derive(Clone, Debug)]
pub(crate) struct Dep {
    /// The package depended on.
    pub(crate) package: String,
    /// The name the dependent uses for it (its `rename`, or the package),
    /// which is what its `[features]` name.
    #[cfg_attr(
        not(test),
        allow(dead_code, reason = "read by the tidy checks (tests)")
    )]
    pub(crate) key: String,
    #[cfg_attr(
        not(test),
        allow(dead_code, reason = "read by the tidy checks (tests)")
    )]
    pub(crate) kind: DepKind,
    #[cfg_attr(
        not(test),
        allow(dead_code, reason = "read by the tidy checks (tests)")
    )]
    pub(crate) optional: bool,
    /// Whether the dependent keeps the dependency's default features.
    pub(crate) default_features: bool,
    /// The features the dependent turns on in it.
    pub(crate) features: Vec<String>,
}

/// `[dependencies]`, `[dev-dependencies]` or `[build-dependencies]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum DepKind {
    Normal,
    Dev,
    Build,
}

/// A feature selection on Cargo's command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Features {
    /// The package's default features (no flag).
    Default,
    /// `--no-default-features`.
    None,
    /// `--all-features`.
    All,
}

impl Features {
    /// The Cargo flags of this selection.
    pub(crate) fn flags(self) -> &'static [&'static str] {
        match self {
            Features::Default => &[],
            Features::None => &["--no-default-features"],
            Features::All => &["--all-features"],
        }
    }
}

impl Workspace {
    /// Reads the workspace of this xtask from `cargo metadata --no-deps`
    /// (no network, no registry).
    pub(crate) fn load() -> Result<Workspace> {
        let meta = MetadataCommand::new()
            .no_deps()
            .current_dir(crate::root())
            .exec()
            .map_err(|e| format!("cargo metadata: {e}"))?;
        let root = meta.workspace_root.clone().into_std_path_buf();
        let packages = meta.workspace_packages();
        let names: BTreeSet<&str> = packages.iter().map(|p| p.name.as_str()).collect();
        let mut members = Vec::new();
        for p in &packages {
            let dir = p
                .manifest_path
                .parent()
                .ok_or_else(|| format!("{}: a manifest without a folder", p.manifest_path))?
                .as_std_path()
                .to_path_buf();
            let path = relative(&root, &dir)?;
            let lib = p
                .targets
                .iter()
                .find(|t| {
                    t.kind.iter().any(|k| {
                        matches!(
                            k,
                            TargetKind::Lib | TargetKind::RLib | TargetKind::ProcMacro
                        )
                    })
                })
                .map(|t| t.src_path.clone().into_std_path_buf());
            let bins = p
                .targets
                .iter()
                .filter(|t| t.is_bin())
                .map(|t| t.name.clone())
                .collect();
            let deps = p
                .dependencies
                .iter()
                .filter(|d| d.path.is_some() && names.contains(d.name.as_str()))
                .map(|d| Dep {
                    package: d.name.clone(),
                    key: d.rename.clone().unwrap_or_else(|| d.name.clone()),
                    kind: match d.kind {
                        DependencyKind::Development => DepKind::Dev,
                        DependencyKind::Build => DepKind::Build,
                        _ => DepKind::Normal,
                    },
                    optional: d.optional,
                    default_features: d.uses_default_features,
                    features: d.features.clone(),
                })
                .collect();
            members.push(Member {
                package: p.name.to_string(),
                path,
                dir,
                lib,
                bins,
                benches: p.targets.iter().any(|t| t.is_bench()),
                features: p.features.clone(),
                deps,
            });
        }
        members.sort_by(|a, b| a.path.cmp(&b.path));
        Ok(Workspace {
            root,
            target_dir: meta.target_directory.into_std_path_buf(),
            members,
        })
    }

    /// The one member with a bin target named `bin`.
    pub(crate) fn bin_owner(&self, bin: &str) -> Result<&Member> {
        let mut owners = self
            .members
            .iter()
            .filter(|m| m.bins.iter().any(|b| b == bin));
        match (owners.next(), owners.next()) {
            (Some(m), None) => Ok(m),
            (None, _) => Err(format!("no workspace member has a bin target `{bin}`")),
            (Some(a), Some(b)) => Err(format!(
                "both {} and {} have a bin target `{bin}`",
                a.package, b.package
            )),
        }
    }
}

/// `dir` relative to `root`, `/`-separated (`.` for the root itself).
fn relative(root: &Path, dir: &Path) -> Result<String> {
    let rel = dir.strip_prefix(root).map_err(|_| {
        format!(
            "{} is outside the workspace {}",
            dir.display(),
            root.display()
        )
    })?;
    let parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    Ok(if parts.is_empty() {
        ".".into()
    } else {
        parts.join("/")
    })
}

impl Member {
    /// A member with no targets, features or dependencies, in `root/path`.
    #[cfg(test)]
    pub(crate) fn new(package: &str, path: &str) -> Member {
        Member {
            package: package.into(),
            path: path.into(),
            dir: PathBuf::from("/ws").join(path),
            lib: None,
            bins: Vec::new(),
            benches: false,
            features: BTreeMap::new(),
            deps: Vec::new(),
        }
    }

    /// Whether this member asks `other` (through a normal or dev
    /// dependency) for features `other`'s default does not give: then a
    /// run that builds both tests `other` with those features on.
    pub(crate) fn widens(&self, other: &Member) -> bool {
        let default = other.default_features();
        self.deps.iter().any(|d| {
            d.package == other.package
                && (!d.default_features || d.features.iter().any(|f| !default.contains(f.as_str())))
        })
    }

    /// The last component of the member's path (`core` for `crates/core`).
    #[cfg_attr(
        not(test),
        allow(dead_code, reason = "read by the tidy checks (tests)")
    )]
    pub(crate) fn dir_name(&self) -> &str {
        self.path.rsplit('/').next().unwrap_or(&self.path)
    }

    /// Every feature but `default`: what `--all-features` turns on.
    pub(crate) fn all_features(&self) -> BTreeSet<&str> {
        self.features
            .keys()
            .map(String::as_str)
            .filter(|f| *f != "default")
            .collect()
    }

    /// The features `default` turns on, transitively.
    pub(crate) fn default_features(&self) -> BTreeSet<&str> {
        let mut on = BTreeSet::new();
        let mut todo = vec!["default"];
        while let Some(f) = todo.pop() {
            for entry in self.features.get(f).into_iter().flatten() {
                // `dep:x` turns on a dependency, not a feature; `x?/y` turns
                // on y of x only if x is on anyway; `x/y` turns on x too
                if entry.starts_with("dep:") {
                    continue;
                }
                let name = match entry.split_once('/') {
                    Some((x, _)) if x.ends_with('?') => continue,
                    Some((x, _)) => x,
                    None => entry.as_str(),
                };
                if let Some((key, _)) = self.features.get_key_value(name)
                    && on.insert(key.as_str())
                {
                    todo.push(key.as_str());
                }
            }
        }
        on
    }

    /// The distinct feature sets among default, `--no-default-features` and
    /// `--all-features` (a member without features has one, `default = []`
    /// with optional features two, a non-empty default three unless it
    /// turns on every feature).
    pub(crate) fn feature_sets(&self) -> Vec<Features> {
        let default = self.default_features();
        let all = self.all_features();
        let mut sets = vec![Features::Default];
        if !default.is_empty() {
            sets.push(Features::None);
        }
        if default != all {
            sets.push(Features::All);
        }
        sets
    }

    /// The features that turn on the optional dependency `key` themselves
    /// (`dep:key`, `key` or `key/feature` among their entries).
    #[cfg_attr(
        not(test),
        allow(dead_code, reason = "read by the tidy checks (tests)")
    )]
    pub(crate) fn features_enabling(&self, key: &str) -> BTreeSet<&str> {
        self.features
            .iter()
            .filter(|(_, entries)| {
                entries.iter().any(|e| {
                    e.strip_prefix("dep:") == Some(key)
                        || e == key
                        || e.split_once('/').is_some_and(|(x, _)| x == key)
                })
            })
            .map(|(f, _)| f.as_str())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_features(features: &[(&str, &[&str])]) -> Member {
        let mut m = Member::new("x", "crates/x");
        m.features = features
            .iter()
            .map(|(k, v)| (k.to_string(), v.iter().map(|s| s.to_string()).collect()))
            .collect();
        m
    }

    #[test]
    fn feature_sets_are_the_distinct_ones() {
        use Features::*;
        assert_eq!(with_features(&[]).feature_sets(), [Default]);
        assert_eq!(with_features(&[("default", &[])]).feature_sets(), [Default]);
        assert_eq!(
            with_features(&[("default", &[]), ("serde", &["dep:serde"])]).feature_sets(),
            [Default, All]
        );
        // an optional dependency's implicit feature is a feature too
        assert_eq!(
            with_features(&[("serde", &["dep:serde"])]).feature_sets(),
            [Default, All]
        );
        assert_eq!(
            with_features(&[("default", &["plot"]), ("plot", &[]), ("json", &[])]).feature_sets(),
            [Default, None, All]
        );
        // a default that turns on every feature (transitively): all = default
        assert_eq!(
            with_features(&[("default", &["a"]), ("a", &["b", "dep:z"]), ("b", &[])])
                .feature_sets(),
            [Default, None]
        );
        // `x?/f` does not turn x on; `x/f` does
        let weak = with_features(&[("default", &["x?/f"]), ("x", &["dep:x"])]);
        assert_eq!(weak.feature_sets(), [Default, All]);
        let strong = with_features(&[("default", &["x/f"]), ("x", &["dep:x"])]);
        assert_eq!(strong.feature_sets(), [Default, None]);
    }

    #[test]
    fn optional_dependencies_are_traced_to_their_features() {
        let m = with_features(&[
            ("default", &[]),
            ("a", &["dep:geo"]),
            ("b", &["geo/std"]),
            ("c", &["geo?/alloc"]),
            ("d", &["a"]),
            ("geo", &["dep:geo"]),
        ]);
        assert_eq!(
            m.features_enabling("geo").into_iter().collect::<Vec<_>>(),
            ["a", "b", "geo"]
        );
        assert!(m.features_enabling("other").is_empty());
    }

    #[test]
    fn the_real_workspace_is_read() {
        let ws = Workspace::load().unwrap();
        let xtask = ws.members.iter().find(|m| m.package == "xtask").unwrap();
        assert_eq!(xtask.path, "xtask");
        assert_eq!(xtask.dir_name(), "xtask");
        assert!(xtask.lib.is_none() && xtask.bins == ["xtask"] && !xtask.benches);
        assert_eq!(xtask.feature_sets(), [Features::Default]);
        assert!(ws.bin_owner("xtask").is_ok() && ws.bin_owner("no such bin").is_err());
        assert!(
            ws.bin_owner("shri").is_ok(),
            "no member builds the `shri` binary"
        );
        for m in &ws.members {
            assert!(m.dir.starts_with(&ws.root), "{}", m.package);
            for d in &m.deps {
                assert!(ws.members.iter().any(|o| o.package == d.package));
            }
        }
    }
}
