//! The one network configuration every controller and scenario file uses:
//! [`NetworkConfig`] — nodes, width, and where the centres go
//! ([`CentreLayout`]) — turned into an [`RbfNetwork`] once the input
//! dimension is known ([`NetworkConfig::build`]). With the feature `serde`
//! it reads from a scenario file:
//!
//! ```toml
//! network = { n_nodes = 10, width = 10.0, layout = { kind = "diagonal", lo = -3.0, hi = 3.0 } }
//! ```
//!
//! ```
//! use shri_nn::{CentreLayout, NetworkConfig};
//!
//! let cfg = NetworkConfig { n_nodes: 10, width: 10.0, layout: CentreLayout::Diagonal { lo: -3.0, hi: 3.0 } };
//! let net = cfg.build(9)?; // the §2.4 network on 9 inputs
//! assert_eq!((net.n_inputs(), net.n_nodes()), (9, 10));
//! // a size read from a file is bounded before anything is allocated
//! let huge = NetworkConfig { n_nodes: 100_000_000, ..cfg };
//! assert!(huge.build(9).is_err());
//! # Ok::<(), shri_nn::Error>(())
//! ```

use crate::{Error, Layout, RbfNetwork};

/// A box bound of a layout: one value for every input, or one per input.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(untagged))]
pub enum Bound {
    /// The same bound on every input.
    All(f64),
    /// One bound per input.
    Each(Vec<f64>),
}

impl Bound {
    fn per_input(&self, n_inputs: usize) -> Vec<f64> {
        match self {
            Bound::All(v) => vec![*v; n_inputs],
            Bound::Each(v) => v.clone(),
        }
    }
}

/// Where the centres go ([`Layout`] before the input dimension is known).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(deny_unknown_fields, rename_all = "snake_case", tag = "kind")
)]
pub enum CentreLayout {
    /// ERRATA ch. 2: node `j` has every component `lo + (hi − lo) j/(l − 1)`
    /// (the thesis's "uniformly distributed in [−3, 3]"), [`Layout::Diagonal`].
    Diagonal {
        /// First node's components.
        lo: f64,
        /// Last node's components.
        hi: f64,
    },
    /// Seeded uniform random centres in the box `[lo, hi)`,
    /// [`Layout::Random`].
    Random {
        /// Lower corner.
        lo: Bound,
        /// Upper corner.
        hi: Bound,
        /// Generator seed.
        seed: u64,
    },
    /// The full tensor lattice, `per_dim` points per input
    /// (`n_nodes = per_dim^n_inputs`), [`Layout::Lattice`].
    Lattice {
        /// Lower corner.
        lo: Bound,
        /// Upper corner.
        hi: Bound,
        /// Points per input dimension.
        per_dim: usize,
    },
    /// Explicit centres, one per node, [`Layout::Explicit`].
    Explicit {
        /// The centres.
        centres: Vec<Vec<f64>>,
    },
}

/// An RBF network's shape: `n_nodes` Gaussians of width `width` (1.2) at
/// the centres of `layout`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct NetworkConfig {
    /// Number of nodes `l` (at most [`MAX_NODES`]).
    pub n_nodes: usize,
    /// Common Gaussian width `ψ` of (1.2), in the units of the inputs.
    pub width: f64,
    /// Where the centres go.
    pub layout: CentreLayout,
}

/// The most nodes a configuration may ask for.
pub const MAX_NODES: usize = 100_000;

impl NetworkConfig {
    /// `n_nodes` Gaussians of width `width` on the diagonal `[lo, hi]`.
    pub fn diagonal(n_nodes: usize, width: f64, lo: f64, hi: f64) -> Self {
        Self {
            n_nodes,
            width,
            layout: CentreLayout::Diagonal { lo, hi },
        }
    }

    /// The layout for `n_inputs` inputs.
    pub fn layout(&self, n_inputs: usize) -> Layout {
        match &self.layout {
            CentreLayout::Diagonal { lo, hi } => Layout::Diagonal { lo: *lo, hi: *hi },
            CentreLayout::Random { lo, hi, seed } => Layout::Random {
                lo: lo.per_input(n_inputs),
                hi: hi.per_input(n_inputs),
                seed: *seed,
            },
            CentreLayout::Lattice { lo, hi, per_dim } => Layout::Lattice {
                lo: lo.per_input(n_inputs),
                hi: hi.per_input(n_inputs),
                per_dim: *per_dim,
            },
            CentreLayout::Explicit { centres } => Layout::Explicit(centres.clone()),
        }
    }

    /// The network on `n_inputs` inputs.
    ///
    /// # Errors
    /// [`Error::TooLarge`] for more than [`MAX_NODES`] nodes, and the errors
    /// of [`RbfNetwork::new`] (zero nodes, bad width, bad layout box).
    pub fn build(&self, n_inputs: usize) -> Result<RbfNetwork, Error> {
        if self.n_nodes > MAX_NODES {
            return Err(Error::TooLarge {
                what: "n_nodes",
                value: self.n_nodes,
                max: MAX_NODES,
            });
        }
        RbfNetwork::new(n_inputs, self.n_nodes, &self.layout(n_inputs), self.width)
    }
}
