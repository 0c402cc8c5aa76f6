//! Where the Gaussian centres go: [`Layout`] (diagonal per ERRATA ch. 2,
//! lattice, seeded random, explicit).

use shri_core::rng::SplitMix64;

use crate::Error;

/// A rule for the centres `ϑ_j` (`μ_j` in (1.2), `𝒢_j` in (2.17)) of an
/// [`RbfNetwork`](crate::RbfNetwork).
///
/// The thesis places the centres "evenly" or "uniformly distributed in
/// [−3, 3]" (§2.4, §3.6, §4.4) without saying how a 9- or 15-dimensional
/// input is covered by 10 nodes. ERRATA ch. 2 fixes the reading: the
/// **diagonal** layout. A full tensor lattice and seeded random centres are
/// offered too, and any explicit set.
#[derive(Debug, Clone, PartialEq)]
pub enum Layout {
    /// ERRATA ch. 2: node `j = 1 … l` has every component equal to
    /// `lo + (hi − lo)(j − 1)/(l − 1)` — the thesis's "uniformly distributed
    /// in [−3, 3]" for a 9-D input is `Diagonal { lo: -3.0, hi: 3.0 }`.
    /// A single node (`l = 1`) sits at the midpoint `(lo + hi)/2`.
    /// Requires `lo ≤ hi`, both finite.
    Diagonal {
        /// First node's components.
        lo: f64,
        /// Last node's components.
        hi: f64,
    },
    /// The full tensor lattice: `per_dim` evenly spaced points per input
    /// dimension `d`, from `lo[d]` to `hi[d]` inclusive (the midpoint when
    /// `per_dim = 1`), so `n_nodes` must equal `per_dim^n_inputs` (an error
    /// otherwise; [`Layout::node_count`] gives it). Nodes are numbered
    /// row-major, the **last** input dimension varying fastest:
    /// `j = Σ_d i_d · per_dim^(m−1−d)`.
    Lattice {
        /// Lower corner, one entry per input dimension.
        lo: Vec<f64>,
        /// Upper corner, one entry per input dimension.
        hi: Vec<f64>,
        /// Points per input dimension (≥ 1).
        per_dim: usize,
    },
    /// Independent uniform centres in the box `[lo, hi)`, drawn node by node
    /// and, within a node, dimension by dimension from
    /// [`SplitMix64::new(seed)`](shri_core::rng::SplitMix64): the seed fixes
    /// the network.
    Random {
        /// Lower corner, one entry per input dimension.
        lo: Vec<f64>,
        /// Upper corner, one entry per input dimension.
        hi: Vec<f64>,
        /// Generator seed.
        seed: u64,
    },
    /// Explicit centres, one `Vec` of length `n_inputs` per node
    /// (`n_nodes` of them).
    Explicit(Vec<Vec<f64>>),
}

impl Layout {
    /// The node count this layout forces in `n_inputs` dimensions:
    /// `per_dim^n_inputs` for [`Layout::Lattice`] (`None` on overflow), the
    /// number of centres for [`Layout::Explicit`], `None` for the layouts
    /// that take any `n_nodes` ([`Layout::Diagonal`], [`Layout::Random`]).
    pub fn node_count(&self, n_inputs: usize) -> Option<usize> {
        match self {
            Layout::Lattice { per_dim, .. } => u32::try_from(n_inputs)
                .ok()
                .and_then(|m| per_dim.checked_pow(m)),
            Layout::Explicit(c) => Some(c.len()),
            Layout::Diagonal { .. } | Layout::Random { .. } => None,
        }
    }

    /// The centres, row-major `n_nodes × n_inputs`, after validating the
    /// layout against the sizes (which the caller has checked are ≥ 1).
    pub(crate) fn centres(&self, n_inputs: usize, n_nodes: usize) -> Result<Vec<f64>, Error> {
        let mut c = Vec::with_capacity(n_nodes * n_inputs);
        match self {
            Layout::Diagonal { lo, hi } => {
                check_box(std::slice::from_ref(lo), std::slice::from_ref(hi), 1)?;
                for j in 0..n_nodes {
                    let v = even(*lo, *hi, j, n_nodes);
                    c.extend(std::iter::repeat_n(v, n_inputs));
                }
            }
            Layout::Lattice { lo, hi, per_dim } => {
                check_box(lo, hi, n_inputs)?;
                if *per_dim == 0 {
                    return Err(Error::Zero { what: "per_dim" });
                }
                let lattice_nodes = self.node_count(n_inputs).ok_or(Error::LatticeOverflow {
                    per_dim: *per_dim,
                    n_inputs,
                })?;
                if lattice_nodes != n_nodes {
                    return Err(Error::LatticeSize {
                        per_dim: *per_dim,
                        n_inputs,
                        lattice_nodes,
                        n_nodes,
                    });
                }
                for j in 0..n_nodes {
                    // digits of j in base per_dim, most significant first
                    let mut rest = j;
                    let start = c.len();
                    c.resize(start + n_inputs, 0.0);
                    for d in (0..n_inputs).rev() {
                        let i = rest % per_dim;
                        rest /= per_dim;
                        c[start + d] = even(lo[d], hi[d], i, *per_dim);
                    }
                }
            }
            Layout::Random { lo, hi, seed } => {
                check_box(lo, hi, n_inputs)?;
                let mut rng = SplitMix64::new(*seed);
                for _ in 0..n_nodes {
                    for d in 0..n_inputs {
                        c.push(rng.range(lo[d], hi[d]));
                    }
                }
            }
            Layout::Explicit(centres) => {
                if centres.len() != n_nodes {
                    return Err(Error::Size {
                        what: "centres",
                        expected: n_nodes,
                        actual: centres.len(),
                    });
                }
                for (node, centre) in centres.iter().enumerate() {
                    if centre.len() != n_inputs {
                        return Err(Error::CentreSize {
                            node,
                            expected: n_inputs,
                            actual: centre.len(),
                        });
                    }
                    if let Some(dim) = centre.iter().position(|v| !v.is_finite()) {
                        return Err(Error::NonFiniteCentre {
                            node,
                            dim,
                            value: centre[dim],
                        });
                    }
                    c.extend_from_slice(centre);
                }
            }
        }
        Ok(c)
    }
}

/// Point `i` of `n` evenly spaced points from `lo` to `hi` inclusive; the
/// midpoint when `n = 1`.
fn even(lo: f64, hi: f64, i: usize, n: usize) -> f64 {
    if n == 1 {
        0.5 * (lo + hi)
    } else if i + 1 == n {
        hi // exact end point
    } else {
        lo + (hi - lo) * (i as f64 / (n - 1) as f64)
    }
}

fn check_box(lo: &[f64], hi: &[f64], n: usize) -> Result<(), Error> {
    for (what, v) in [("lo", lo), ("hi", hi)] {
        if v.len() != n {
            return Err(Error::Size {
                what,
                expected: n,
                actual: v.len(),
            });
        }
        if let Some(dim) = v.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFiniteBound {
                what,
                dim,
                value: v[dim],
            });
        }
    }
    if let Some(dim) = (0..n).find(|&d| lo[d] > hi[d]) {
        return Err(Error::EmptyBox {
            dim,
            lo: lo[dim],
            hi: hi[dim],
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_matches_errata_formula() {
        let c = Layout::Diagonal { lo: -3.0, hi: 3.0 }
            .centres(9, 10)
            .unwrap();
        assert_eq!(c.len(), 90);
        for j in 0..10 {
            // 1-based formula of ERRATA ch. 2
            let want = -3.0 + 6.0 * ((j + 1 - 1) as f64) / 9.0;
            for d in 0..9 {
                assert!((c[j * 9 + d] - want).abs() < 1e-15, "node {j} dim {d}");
            }
        }
        assert_eq!(c[0], -3.0);
        assert_eq!(c[89], 3.0);
        let one = Layout::Diagonal { lo: -3.0, hi: 1.0 }
            .centres(2, 1)
            .unwrap();
        assert_eq!(one, vec![-1.0, -1.0]);
    }

    #[test]
    fn lattice_is_row_major_last_dimension_fastest() {
        let l = Layout::Lattice {
            lo: vec![0.0, 10.0],
            hi: vec![1.0, 12.0],
            per_dim: 3,
        };
        assert_eq!(l.node_count(2), Some(9));
        let c = l.centres(2, 9).unwrap();
        let want = [
            [0.0, 10.0],
            [0.0, 11.0],
            [0.0, 12.0],
            [0.5, 10.0],
            [0.5, 11.0],
            [0.5, 12.0],
            [1.0, 10.0],
            [1.0, 11.0],
            [1.0, 12.0],
        ];
        for (j, w) in want.iter().enumerate() {
            assert_eq!(&c[2 * j..2 * j + 2], w, "node {j}");
        }
    }

    #[test]
    fn random_is_seeded_and_inside_the_box() {
        let l = Layout::Random {
            lo: vec![-1.0, 5.0],
            hi: vec![1.0, 6.0],
            seed: 42,
        };
        let a = l.centres(2, 50).unwrap();
        assert_eq!(a, l.centres(2, 50).unwrap());
        for p in a.chunks(2) {
            assert!((-1.0..1.0).contains(&p[0]) && (5.0..6.0).contains(&p[1]));
        }
        let other = Layout::Random {
            lo: vec![-1.0, 5.0],
            hi: vec![1.0, 6.0],
            seed: 43,
        };
        assert_ne!(a, other.centres(2, 50).unwrap());
    }
}
