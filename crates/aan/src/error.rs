//! Configuration errors of shri-aan.
//!
//! Only building a controller can fail with an [`Error`]: a control step
//! returns a [`shri_core::ControlError`] instead (non-finite measurement,
//! wrong slice length, a command that would be non-finite).

/// Why an [`AanConfig`](crate::AanConfig) was refused. Every variant names the
/// offending field (and entry, where there is one), so a bad scenario file is
/// rejected before any run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A list has the wrong number of entries.
    #[error("{field} has {actual} entries, expected {expected}")]
    Size {
        /// The field: `"kp"`, `"kv"`, `"q"`, `"model"` (joints).
        field: &'static str,
        /// The length it must have.
        expected: usize,
        /// The length it has.
        actual: usize,
    },
    /// An entry is NaN or infinite.
    #[error("{field}[{index}] = {value} is not finite")]
    NonFinite {
        /// The field: `"kp"`, `"kv"`, `"q"`, `"initial_weight"`, …
        field: &'static str,
        /// Entry index (row-major for matrices).
        index: usize,
        /// The value.
        value: f64,
    },
    /// A scalar gain is out of its range.
    #[error("{field} = {value} is invalid: it must be {requirement}")]
    Gain {
        /// The field: `"law.gamma"`, `"law.iota"`, `"law.sigma"`.
        field: &'static str,
        /// The value.
        value: f64,
        /// What it must be, e.g. `"finite and > 0"`.
        requirement: &'static str,
    },
    /// `Π = [[0, I], [−k_p, −k_v]]` of (6.12) has an eigenvalue with a
    /// non-negative real part, so (6.6) is not asymptotically stable and the
    /// Lyapunov equation of (6.14) has no positive definite solution.
    #[error(
        "kp, kv: Π = [[0, I], [−k_p, −k_v]] is not Hurwitz (eigenvalue {re} {im:+}i); s² + k_v s + k_p of (6.7) must be Hurwitz — for diagonal gains every k_p,i > 0 and k_v,i > 0"
    )]
    NotHurwitz {
        /// Real part of the offending eigenvalue.
        re: f64,
        /// Its imaginary part.
        im: f64,
    },
    /// A matrix that must be symmetric is not.
    #[error(
        "{field} is not symmetric: entry ({row}, {col}) = {upper} but ({col}, {row}) = {lower}"
    )]
    NotSymmetric {
        /// The field (`"q"`).
        field: &'static str,
        /// Row of the first asymmetric pair.
        row: usize,
        /// Column.
        col: usize,
        /// `m[row][col]`.
        upper: f64,
        /// `m[col][row]`.
        lower: f64,
    },
    /// A symmetric matrix that must be positive definite is not (its
    /// Cholesky factorisation fails).
    #[error("{field} is not positive definite (Cholesky factorisation fails)")]
    NotPositiveDefinite {
        /// The field (`"q"`; `"P"` for the computed Lyapunov solution).
        field: &'static str,
    },
    /// The RBF network was refused by shri-nn.
    #[error("network: {0}")]
    Network(#[from] shri_nn::Error),
    /// The Lyapunov equation `PΠ + ΠᵀP = −Q` could not be solved.
    #[error("P from PΠ + ΠᵀP = −Q (6.14): {0}")]
    Lyapunov(#[from] shri_riccati::Error),
}
