//! What can go wrong setting up or solving the §3.4 problem
//! ([`FeasibilityError`]).

use super::{ConstraintValue, DesignPoint, Solver};

fn list_constraints(list: &[ConstraintValue]) -> String {
    list.iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

/// What can go wrong setting up or solving the §3.4 problem. Every input
/// error names the offending field, e.g. `kv[1]` or `fixed.kc[0]`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FeasibilityError {
    /// A per-joint vector with no entries (`kv` fixes the joint count).
    #[error("field '{field}' is empty: at least one joint is needed")]
    Empty {
        /// The field.
        field: String,
    },
    /// A per-joint vector whose length differs from `kv`'s.
    #[error("field '{field}' has {len} entries, expected {expected} (one per joint, as 'kv')")]
    LengthMismatch {
        /// The field.
        field: String,
        /// Its length.
        len: usize,
        /// The number of joints.
        expected: usize,
    },
    /// A NaN or infinite value.
    #[error("field '{field}' = {value} is not finite")]
    NonFinite {
        /// The field, with the joint index, e.g. `"kb[0]"`.
        field: String,
        /// The value.
        value: f64,
    },
    /// A value outside its admissible range (a non-positive bound, …).
    #[error("field '{field}' = {value} is out of range: {requirement}")]
    OutOfRange {
        /// The field, with the joint index.
        field: String,
        /// The value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// An empty interval: `k_bi ≤ 0` (no `−k_bi < a_i < b_i < k_bi`, §3.4),
    /// or fixed `a_i ≥ b_i`.
    #[error("field '{field}': empty interval [{lower}, {upper}]")]
    EmptyInterval {
        /// The field, with the joint index.
        field: String,
        /// Lower end.
        lower: f64,
        /// Upper end.
        upper: f64,
    },
    /// No design satisfies the constraints: the best point found (smallest
    /// weighted violation, phase I) and every constraint it violates.
    #[error(
        "the §3.4 feasibility problem has no solution; best point found violates: {}",
        list_constraints(violated)
    )]
    Infeasible {
        /// The constraints violated at `best`, with their (negative) margins.
        violated: Vec<ConstraintValue>,
        /// The least-violating design found.
        best: DesignPoint,
    },
    /// A solver panicked (caught; the transpiled C code is not ours).
    #[error("solver {solver} failed on joint {joint}: {reason}")]
    SolverFailed {
        /// The solver.
        solver: Solver,
        /// The joint.
        joint: usize,
        /// What happened.
        reason: String,
    },
}

impl FeasibilityError {
    /// The offending field for an input error, `None` otherwise.
    pub fn field(&self) -> Option<&str> {
        match self {
            Self::Empty { field }
            | Self::LengthMismatch { field, .. }
            | Self::NonFinite { field, .. }
            | Self::OutOfRange { field, .. }
            | Self::EmptyInterval { field, .. } => Some(field),
            Self::Infeasible { .. } | Self::SolverFailed { .. } => None,
        }
    }
}
