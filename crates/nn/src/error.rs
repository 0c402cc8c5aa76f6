//! Construction errors.
//!
//! Only building a network or a gain set can fail: the evaluation and the
//! adaptive laws take preallocated slices and treat a length mismatch as a
//! caller bug (a documented panic), as the `Data` buffers of shri-dynamics do.

/// Why a network, a layout or a gain set was refused. Every variant names the
/// offending field and, where there is one, the node, dimension or index.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A size above what the network accepts (a file asking for 10⁸ nodes
    /// is refused before anything is allocated).
    #[error("{what} = {value} is above the limit {max}")]
    TooLarge {
        /// `"n_nodes"`, or `"n_nodes × n_inputs"`.
        what: &'static str,
        /// The size asked for.
        value: usize,
        /// The limit.
        max: usize,
    },
    /// A count that must be at least 1 was 0.
    #[error("{what} must be at least 1, got 0")]
    Zero {
        /// `"n_inputs"`, `"n_nodes"` or `"per_dim"`.
        what: &'static str,
    },
    /// A list had the wrong length.
    #[error("{what} has length {actual}, expected {expected}")]
    Size {
        /// Which list: `"lo"`, `"hi"`, `"widths"`, `"centres"`, `"eta"`.
        what: &'static str,
        /// The length it must have.
        expected: usize,
        /// The length it has.
        actual: usize,
    },
    /// An explicit centre has the wrong number of components.
    #[error("centre of node {node} has {actual} components, expected n_inputs = {expected}")]
    CentreSize {
        /// Node index (0-based).
        node: usize,
        /// `n_inputs`.
        expected: usize,
        /// Its length.
        actual: usize,
    },
    /// A centre component is NaN or infinite.
    #[error("centre of node {node}, component {dim} = {value} is not finite")]
    NonFiniteCentre {
        /// Node index (0-based).
        node: usize,
        /// Input dimension (0-based).
        dim: usize,
        /// The value.
        value: f64,
    },
    /// A layout box bound is NaN or infinite.
    #[error("layout bound {what}[{dim}] = {value} is not finite")]
    NonFiniteBound {
        /// `"lo"` or `"hi"`.
        what: &'static str,
        /// Input dimension (0-based; 0 for the scalar bounds of `Diagonal`).
        dim: usize,
        /// The value.
        value: f64,
    },
    /// A layout box is empty: `lo > hi` in some dimension.
    #[error("layout box is empty in dimension {dim}: lo = {lo} > hi = {hi}")]
    EmptyBox {
        /// Input dimension (0-based; 0 for `Diagonal`).
        dim: usize,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// `n_nodes` disagrees with the lattice `per_dim^n_inputs`.
    #[error(
        "a lattice of {per_dim} points per dimension in {n_inputs} dimensions has {lattice_nodes} nodes, but n_nodes = {n_nodes}"
    )]
    LatticeSize {
        /// Points per input dimension.
        per_dim: usize,
        /// Input dimension m.
        n_inputs: usize,
        /// `per_dim^n_inputs`.
        lattice_nodes: usize,
        /// The `n_nodes` asked for.
        n_nodes: usize,
    },
    /// `per_dim^n_inputs` does not fit in a `usize`.
    #[error("a lattice of {per_dim} points per dimension in {n_inputs} dimensions is too large")]
    LatticeOverflow {
        /// Points per input dimension.
        per_dim: usize,
        /// Input dimension m.
        n_inputs: usize,
    },
    /// The common width ψ of [`crate::RbfNetwork::new`] is not finite and positive.
    #[error("width ψ = {value} must be finite and positive")]
    Width {
        /// The value.
        value: f64,
    },
    /// A per-node width of [`crate::RbfNetwork::with_widths`] is not finite and positive.
    #[error("width ψ of node {node} = {value} must be finite and positive")]
    NodeWidth {
        /// Node index (0-based).
        node: usize,
        /// The value.
        value: f64,
    },
    /// A gain of an adaptive law is out of its range.
    #[error("gain {name}{} = {value} is invalid: it must be {requirement}", index_suffix(*.index))]
    Gain {
        /// The thesis symbol, e.g. `"gamma"`, `"iota"`, `"eta"`, `"b_min"`.
        name: &'static str,
        /// Entry index for a per-output gain, `None` for a scalar.
        index: Option<usize>,
        /// The value.
        value: f64,
        /// What it must be, e.g. `"finite and > 0"`.
        requirement: &'static str,
    },
}

fn index_suffix(index: Option<usize>) -> String {
    index.map(|i| format!("[{i}]")).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_field_and_index() {
        let e = Error::Gain {
            name: "eta",
            index: Some(1),
            value: -0.5,
            requirement: "finite and > 0",
        };
        assert_eq!(
            e.to_string(),
            "gain eta[1] = -0.5 is invalid: it must be finite and > 0"
        );
        let e = Error::Gain {
            name: "iota",
            index: None,
            value: 0.0,
            requirement: "finite and > 0",
        };
        assert_eq!(
            e.to_string(),
            "gain iota = 0 is invalid: it must be finite and > 0"
        );
        let e = Error::NonFiniteCentre {
            node: 3,
            dim: 2,
            value: f64::NAN,
        };
        assert_eq!(
            e.to_string(),
            "centre of node 3, component 2 = NaN is not finite"
        );
    }
}
