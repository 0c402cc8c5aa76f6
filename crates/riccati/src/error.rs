//! Errors.
//!
//! Every solver validates its input and returns an [`Error`] naming the
//! offending field (`"A"`, `"Q"`, `"x0"`, `"n_steps"`, …), entry or time;
//! none returns NaN and none panics on bad input. A buffer of the wrong
//! length handed to a user's [`crate::LtvSystem`] would be a bug of this
//! crate, not of the caller.

/// Why a problem was refused or a solver failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A matrix or vector has no entries.
    #[error("{field} is empty")]
    Empty {
        /// `"A"`, `"B"`, `"x0"`, …
        field: &'static str,
    },
    /// A matrix that must be square is not.
    #[error("{field} is {rows}×{cols}, but it must be square")]
    NotSquare {
        /// `"A"`, `"Q"`, `"R"`, …
        field: &'static str,
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
    },
    /// A matrix has the wrong shape for the problem.
    #[error("{field} is {rows}×{cols}, expected {expected_rows}×{expected_cols}")]
    Shape {
        /// `"B"`, `"Q"`, `"R"`, `"S"`, …
        field: &'static str,
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
        /// The rows it must have.
        expected_rows: usize,
        /// The columns it must have.
        expected_cols: usize,
    },
    /// A vector has the wrong length.
    #[error("{field} has {actual} entries, expected {expected}")]
    Length {
        /// `"x0"`, `"xf"`.
        field: &'static str,
        /// The length it must have (the number of states n).
        expected: usize,
        /// Its length.
        actual: usize,
    },
    /// A matrix given as rows (JSON) has rows of unequal length.
    #[error("row {row} of {field} has {actual} entries, but row 0 has {expected}")]
    Ragged {
        /// `"A"`, `"B"`, `"Q"`, `"R"`, `"S"`.
        field: &'static str,
        /// The first offending row (0-based).
        row: usize,
        /// The length of row 0.
        expected: usize,
        /// The length of this row.
        actual: usize,
    },
    /// An input number is NaN or infinite.
    #[error("{field}{location} = {value} is not finite")]
    NonFinite {
        /// `"A"`, `"x0"`, `"t0"`, …
        field: &'static str,
        /// The entry, e.g. `"[1][2]"` (row, column; 0-based), `"[3]"`, or
        /// `""` for a scalar.
        location: String,
        /// The value.
        value: f64,
    },
    /// A weight matrix is not symmetric (beyond rounding: a relative
    /// difference above 1e-10).
    #[error(
        "{field} is not symmetric: entries [{row}][{col}] and [{col}][{row}] differ by {difference}"
    )]
    NotSymmetric {
        /// `"Q"`, `"R"`, `"F"`.
        field: &'static str,
        /// Row of the worst pair (0-based).
        row: usize,
        /// Column of the worst pair (0-based).
        col: usize,
        /// `|M[row][col] − M[col][row]|`.
        difference: f64,
    },
    /// `R` (or another matrix that must be) is not positive definite.
    #[error("{field} must be positive definite, but its smallest eigenvalue is {min_eigenvalue}")]
    NotPositiveDefinite {
        /// `"R"`.
        field: &'static str,
        /// Its smallest eigenvalue.
        min_eigenvalue: f64,
    },
    /// A matrix that must be positive semidefinite is not (ERRATA ch. 5 for
    /// (5.6): `[[Q, S], [Sᵀ, R]] ⪰ 0`).
    #[error(
        "{field} must be positive semidefinite, but its smallest eigenvalue is {min_eigenvalue}"
    )]
    NotPositiveSemidefinite {
        /// `"[[Q, S], [Sᵀ, R]]"`, `"F"`.
        field: &'static str,
        /// Its smallest eigenvalue (below `−1e-12·λ_max`).
        min_eigenvalue: f64,
    },
    /// The horizon is empty or reversed.
    #[error("the horizon is empty: tf = {tf} must exceed t0 = {t0}")]
    Horizon {
        /// Initial time t₀ (s).
        t0: f64,
        /// Final time t_f (s).
        tf: f64,
    },
    /// A numeric option is out of its range.
    #[error("{field} = {value} is invalid: it must be {requirement}")]
    Invalid {
        /// `"step_scale"`.
        field: &'static str,
        /// The value.
        value: f64,
        /// What it must be, e.g. `"finite and > 0"`.
        requirement: &'static str,
    },
    /// A count that must be at least 1 was 0.
    #[error("{field} must be at least 1, got 0")]
    Zero {
        /// `"n_steps"`, `"substeps"`.
        field: &'static str,
    },
    /// A grid is too fine to store.
    #[error("{field} = {value} is too large: the solver would store more than {max} numbers")]
    TooLarge {
        /// `"n_steps"`.
        field: &'static str,
        /// The value asked for.
        value: usize,
        /// The storage limit (numbers of 8 bytes).
        max: usize,
    },
    /// The system is too fast for its horizon: the automatic RK4 step would
    /// need more than [`crate::MAX_STEPS`] internal steps.
    #[error(
        "the system is too stiff for the horizon: its time scale 1/ρ = {time_scale:e} s over {horizon} s would need about {steps:e} RK4 steps (at most {max})"
    )]
    Stiff {
        /// `1/ρ`, `ρ = max_t ‖G(t)‖_∞` (s).
        time_scale: f64,
        /// `t_f − t₀` (s).
        horizon: f64,
        /// The steps needed.
        steps: f64,
        /// [`crate::MAX_STEPS`].
        max: usize,
    },
    /// The fixed end point cannot be reached: `Ξ(t₀)` of (5.17) is singular
    /// to working precision, so `λ(t₀) = Ξ(t₀)⁻¹(X₀ − Ψ(t₀))` does not exist.
    /// `Ξ(t₀)` is a (weighted) controllability Gramian: the pair `(A, B)` is
    /// not controllable on `[t₀, t_f]`.
    #[error(
        "the end point is unreachable: Ξ(t0) is singular to working precision (reciprocal condition number {rcond:e} < {threshold:e}); (A, B) is not controllable on [t0, tf]"
    )]
    Unreachable {
        /// `λ_min(Ξ(t₀)) / λ_max(Ξ(t₀))` (may be ≤ 0 for a numerically
        /// singular matrix).
        rcond: f64,
        /// The smallest accepted value, [`crate::RCOND_MIN`].
        threshold: f64,
    },
    /// A user's [`crate::LtvSystem`] returned a non-finite entry.
    #[error("the system matrix {matrix}(t = {t})[{row}][{col}] = {value} is not finite")]
    SystemNonFinite {
        /// `"A"` or `"B"`.
        matrix: &'static str,
        /// The time asked for (s).
        t: f64,
        /// Row (0-based).
        row: usize,
        /// Column (0-based).
        col: usize,
        /// The value.
        value: f64,
    },
    /// An integration produced a non-finite value (the solution escapes, or
    /// the step is far too coarse for the system's time scales).
    #[error("the integration of {what} diverged (non-finite value) at t = {t}")]
    Diverged {
        /// `"Xi, Psi"` (the backward pass), `"X, lambda"` (the forward pass),
        /// `"P"`, `"Phi"`, `"W"`.
        what: &'static str,
        /// Where (s).
        t: f64,
    },
    /// A result overflowed (e.g. `e^A` for a huge `‖A‖`).
    #[error("{what} overflowed")]
    Overflow {
        /// `"expm"`.
        what: &'static str,
    },
    /// An iterative decomposition did not converge.
    #[error("{algorithm} did not converge")]
    NoConvergence {
        /// `"real Schur decomposition"`, `"Schur reordering"`.
        algorithm: &'static str,
    },
    /// The algebraic Riccati equation has no stabilising solution.
    #[error("the algebraic Riccati equation has no stabilising solution: {reason}")]
    NoStabilizingSolution {
        /// Why: eigenvalues of the Hamiltonian on the imaginary axis, or a
        /// singular `U₁₁` (the pair is not stabilisable/detectable).
        reason: String,
    },
    /// The Lyapunov equation `AᵀP + PA = −Q` is singular: two eigenvalues of
    /// `A` sum to zero (to working precision).
    #[error(
        "the Lyapunov equation is singular: eigenvalues {lambda_i} and {lambda_j} of A sum to (nearly) zero"
    )]
    SingularLyapunov {
        /// One eigenvalue of A (real part when complex).
        lambda_i: f64,
        /// Another (real part when complex).
        lambda_j: f64,
    },
    /// The problem file is not valid JSON for [`crate::json::Problem`]
    /// (feature `json`); serde's message names the field.
    #[error("invalid problem JSON: {message}")]
    Json {
        /// serde_json's message, e.g. ``missing field `tf` at line 1 column 9``.
        message: String,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_field() {
        let e = Error::NonFinite {
            field: "A",
            location: "[1][0]".into(),
            value: f64::NAN,
        };
        assert_eq!(e.to_string(), "A[1][0] = NaN is not finite");
        let e = Error::Shape {
            field: "S",
            rows: 2,
            cols: 2,
            expected_rows: 4,
            expected_cols: 2,
        };
        assert_eq!(e.to_string(), "S is 2×2, expected 4×2");
        let e = Error::Zero { field: "n_steps" };
        assert_eq!(e.to_string(), "n_steps must be at least 1, got 0");
    }
}
