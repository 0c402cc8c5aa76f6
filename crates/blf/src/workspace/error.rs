//! Why limits could not be derived ([`WorkspaceError`]).

/// Why limits could not be derived, naming the tracked body, region or field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WorkspaceError {
    /// An invalid configuration value.
    #[error("workspace: {0}")]
    Config(#[from] shri_core::ConfigError),
    /// A tracked body at `q_d` is not inside the allowed set by more than
    /// its radius plus the margin.
    #[error(
        "tracked '{tracked}' at q_d is not inside the allowed region by more than radius + margin = {needed} m: its depth is {depth} m"
    )]
    OutsideAllowed {
        /// The tracked body.
        tracked: String,
        /// Its depth in the best allowed component (m; negative = outside).
        depth: f64,
        /// Radius plus margin (m).
        needed: f64,
    },
    /// A tracked body at `q_d` is not farther from a forbidden region than
    /// its radius plus the margin.
    #[error(
        "tracked '{tracked}' at q_d is {distance} m from forbidden region '{region}', needs more than radius + margin = {needed} m"
    )]
    TooCloseToForbidden {
        /// The tracked body.
        tracked: String,
        /// The region.
        region: String,
        /// Its distance (m; 0 when touching or inside).
        distance: f64,
        /// Radius plus margin (m).
        needed: f64,
    },
    /// A configuration of the wrong size or with a non-finite entry.
    #[error("'{what}': {reason}")]
    Input {
        /// `"q_d"`, `"q"`, …
        what: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Deriving failed at a time of the reference (see [`WorkspaceLimits::tabulate`]).
    ///
    /// [`WorkspaceLimits::tabulate`]: super::WorkspaceLimits::tabulate
    #[error("at t = {t} s on the reference: {source}")]
    Along {
        /// Time (s).
        t: f64,
        /// What failed there.
        source: Box<WorkspaceError>,
    },
    /// The reference leaves its own derived interval between grid points.
    #[error(
        "the reference leaves its derived interval at t = {t} s on joint {joint} (q_d = {q_d}, interval [{lower}, {upper}]): use a finer grid"
    )]
    Grid {
        /// Time (s).
        t: f64,
        /// Joint index.
        joint: usize,
        /// `q_d,i(t)`.
        q_d: f64,
        /// Lower end.
        lower: f64,
        /// Upper end.
        upper: f64,
    },
}
