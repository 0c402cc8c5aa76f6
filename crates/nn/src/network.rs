//! The Gaussian RBF network [`RbfNetwork`]: the basis (1.2), the output
//! (1.3) and the basis-norm bound of Lemma 3.5.

use crate::{Error, Layout, norm_bound::kurdila_bound};

/// The Gaussian radial-basis-function network of (1.1)–(1.3), (2.17) and
/// (3.4):
///
/// ```text
/// h_j(Z) = exp(−(Z − ϑ_j)ᵀ(Z − ϑ_j) / ψ_j²),   j = 1 … l          (1.2)
/// f̂(Z)  = Ŵᵀ h(Z),   Ŵ ∈ ℝ^{l×n}                               (1.3)
/// ```
///
/// with `l` nodes (`n_nodes`), input dimension `m` (`n_inputs`), centres
/// `ϑ_j ∈ ℝᵐ` and widths `ψ_j > 0` (the thesis's `ρ_i` in (1.2), `ψ_i` in
/// (2.17), one common `ψ` in (3.4)). The network holds only the centres and
/// widths: the weights `Ŵ` are a state of the controller that adapts them
/// (they live in its integrated state vector `ξ`), so [`RbfNetwork::output`]
/// takes them as a slice, row-major `l × n` (ERRATA ch. 2: `Ŵ ∈ ℝ^{l×n}`,
/// column `i` is the weight vector `Ŵ_i` of output `i`).
///
/// Units: `Z`, `ϑ_j` and `ψ_j` share the units of the input (the thesis mixes
/// rad, rad/s, A and N in one `Z`, so in practice they are the numbers of the
/// SI values); `h` is dimensionless; `Ŵᵀh` has the units of the weights.
#[derive(Debug, Clone, PartialEq)]
pub struct RbfNetwork {
    n_inputs: usize,
    n_nodes: usize,
    /// Row-major `n_nodes × n_inputs`.
    centres: Vec<f64>,
    /// The same, input-major in blocks of [`LANES`] nodes (block `b` holds
    /// `n_inputs × LANES` entries, input by input; the last block padded
    /// with zeros): the basis keeps one block's sums in registers.
    centres_by_input: Vec<f64>,
    /// `ψ_j`, one per node.
    widths: Vec<f64>,
    /// `1/ψ_j²`, one per node (the hot loop multiplies).
    inv_width_sq: Vec<f64>,
}

/// Nodes per block of the basis computation (one AVX-512 register).
const LANES: usize = 8;

/// The most centre components (`n_nodes × n_inputs`, `n_nodes` rounded up
/// to a multiple of 8) a network may have: 80 MB of centres, held twice
/// (node-major and input-major), so at most 160 MB.
pub const MAX_CENTRE_ENTRIES: usize = 10_000_000;

impl RbfNetwork {
    /// `n_nodes` Gaussian nodes on `n_inputs` inputs, centres from `layout`,
    /// the same width `ψ = width` for every node.
    ///
    /// # Errors
    /// * [`Error::Zero`] when `n_inputs` or `n_nodes` is 0;
    /// * [`Error::Width`] when `width` is not finite and positive;
    /// * [`Error::TooLarge`] when `n_nodes × n_inputs`, with `n_nodes`
    ///   rounded up to a multiple of 8, exceeds [`MAX_CENTRE_ENTRIES`];
    /// * the layout's errors: [`Error::Size`] (`lo`/`hi` not of length
    ///   `n_inputs`, or not `n_nodes` explicit centres),
    ///   [`Error::NonFiniteBound`], [`Error::EmptyBox`] (`lo > hi`),
    ///   [`Error::Zero`] (`per_dim = 0`), [`Error::LatticeSize`] (`n_nodes ≠
    ///   per_dim^n_inputs`), [`Error::LatticeOverflow`],
    ///   [`Error::CentreSize`], [`Error::NonFiniteCentre`].
    pub fn new(
        n_inputs: usize,
        n_nodes: usize,
        layout: &Layout,
        width: f64,
    ) -> Result<Self, Error> {
        if n_inputs == 0 {
            return Err(Error::Zero { what: "n_inputs" });
        }
        if n_nodes == 0 {
            return Err(Error::Zero { what: "n_nodes" });
        }
        if !(width.is_finite() && width > 0.0) {
            return Err(Error::Width { value: width });
        }
        // counted as the basis stores them: nodes padded to whole blocks
        let entries = n_nodes
            .div_ceil(LANES)
            .saturating_mul(LANES)
            .saturating_mul(n_inputs);
        if entries > MAX_CENTRE_ENTRIES {
            return Err(Error::TooLarge {
                what: "n_nodes × n_inputs",
                value: entries,
                max: MAX_CENTRE_ENTRIES,
            });
        }
        let centres = layout.centres(n_inputs, n_nodes)?;
        debug_assert_eq!(centres.len(), n_inputs * n_nodes);
        let blocks = n_nodes.div_ceil(LANES);
        let mut centres_by_input = vec![0.0; blocks * LANES * n_inputs];
        for (j, c) in centres.chunks_exact(n_inputs).enumerate() {
            let (b, k) = (j / LANES, j % LANES);
            for (d, v) in c.iter().enumerate() {
                centres_by_input[(b * n_inputs + d) * LANES + k] = *v;
            }
        }
        Ok(Self {
            n_inputs,
            n_nodes,
            centres,
            centres_by_input,
            widths: vec![width; n_nodes],
            inv_width_sq: vec![1.0 / (width * width); n_nodes],
        })
    }

    /// The same network with per-node widths `ψ_j` ((1.2), (2.17)).
    ///
    /// # Errors
    /// [`Error::Size`] unless `widths.len() == n_nodes`; [`Error::NodeWidth`]
    /// naming the first width that is not finite and positive.
    pub fn with_widths(mut self, widths: Vec<f64>) -> Result<Self, Error> {
        if widths.len() != self.n_nodes {
            return Err(Error::Size {
                what: "widths",
                expected: self.n_nodes,
                actual: widths.len(),
            });
        }
        if let Some(node) = widths.iter().position(|w| !(w.is_finite() && *w > 0.0)) {
            return Err(Error::NodeWidth {
                node,
                value: widths[node],
            });
        }
        self.inv_width_sq = widths.iter().map(|w| 1.0 / (w * w)).collect();
        self.widths = widths;
        Ok(self)
    }

    /// Input dimension `m`.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Node count `l`.
    pub fn n_nodes(&self) -> usize {
        self.n_nodes
    }

    /// The centres `ϑ_j`, row-major `n_nodes × n_inputs` (node `j` is
    /// `centres()[j * n_inputs .. (j + 1) * n_inputs]`).
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }

    /// Centre `ϑ_j` of node `j`.
    ///
    /// # Panics
    /// When `j ≥ n_nodes`.
    pub fn centre(&self, j: usize) -> &[f64] {
        &self.centres[j * self.n_inputs..(j + 1) * self.n_inputs]
    }

    /// The widths `ψ_j`, one per node.
    pub fn widths(&self) -> &[f64] {
        &self.widths
    }

    /// The basis vector (1.2): `h[j] = exp(−|z − ϑ_j|² / ψ_j²)`.
    ///
    /// Every `h[j]` is in `[0, 1]`: it is 1 at the centre, positive wherever
    /// `|z − ϑ_j|²/ψ_j² < 745` (below that `exp` underflows to 0), with
    /// [`shri_core::math::exp`] (within 1 ulp; vectorised over the nodes). A
    /// non-finite entry in `z` (NaN or ±∞) makes every `h[j]` NaN, so the
    /// controller's own output check sees it. Allocates nothing.
    ///
    /// # Panics
    /// When `z.len() != n_inputs` or `h.len() != n_nodes` (a caller bug: size
    /// the buffers once, from [`RbfNetwork::n_inputs`] and
    /// [`RbfNetwork::n_nodes`]).
    #[inline]
    pub fn basis(&self, z: &[f64], h: &mut [f64]) {
        assert_eq!(
            z.len(),
            self.n_inputs,
            "RbfNetwork::basis: z.len() != n_inputs"
        );
        assert_eq!(
            h.len(),
            self.n_nodes,
            "RbfNetwork::basis: h.len() != n_nodes"
        );
        // 0 when z is finite, NaN otherwise: an infinite z would give
        // exp(−∞) = 0, a finite-looking basis; poison it instead.
        let poison: f64 = z.iter().map(|v| v * 0.0).sum();
        // |z − ϑ_j|² for LANES nodes at a time, their sums in registers, one
        // input after the other; each node's sum still runs in input order
        // from 0, so the result is the naive one to the bit
        let m = self.n_inputs;
        for (hb, cb) in h
            .chunks_mut(LANES)
            .zip(self.centres_by_input.chunks_exact(m * LANES))
        {
            let mut acc = [0.0f64; LANES];
            for (zd, c) in z.iter().zip(cb.chunks_exact(LANES)) {
                for k in 0..LANES {
                    let e = zd - c[k];
                    acc[k] += e * e;
                }
            }
            hb.copy_from_slice(&acc[..hb.len()]);
        }
        // the exponentials in one vectorised pass
        for (hj, inv) in h.iter_mut().zip(&self.inv_width_sq) {
            *hj = shri_core::math::exp(-*hj * inv) + poison;
        }
    }

    /// The network output (1.3), `y = Ŵᵀh`:
    /// `y[k] = Σ_j weights[j * n_out + k] · h[j]`, with `n_out = y.len()` and
    /// `weights` row-major `n_nodes × n_out` (column `k` is the weight vector
    /// of output `k`). Allocates nothing.
    ///
    /// # Panics
    /// When `h.len() != n_nodes` or `weights.len() != n_nodes * y.len()`.
    #[inline]
    pub fn output(&self, weights: &[f64], h: &[f64], y: &mut [f64]) {
        assert_eq!(
            h.len(),
            self.n_nodes,
            "RbfNetwork::output: h.len() != n_nodes"
        );
        weighted_sum(weights, h, y);
    }

    /// [`RbfNetwork::basis`] then [`RbfNetwork::output`]: `h = h(z)`,
    /// `y = Ŵᵀh`.
    ///
    /// # Panics
    /// As those two.
    #[inline]
    pub fn evaluate(&self, weights: &[f64], z: &[f64], h: &mut [f64], y: &mut [f64]) {
        self.basis(z, h);
        self.output(weights, h, y);
    }

    /// `ρ = ½ min_{i≠j} ‖ϑ_i − ϑ_j‖` of Lemma 3.5: half the smallest distance
    /// between two centres; `+∞` for a single node, 0 when two centres
    /// coincide. Costs `O(l² m)`.
    pub fn rho(&self) -> f64 {
        let mut min_sq = f64::INFINITY;
        for i in 0..self.n_nodes {
            for j in i + 1..self.n_nodes {
                min_sq = min_sq.min(squared_distance(self.centre(i), self.centre(j)));
            }
        }
        0.5 * min_sq.sqrt()
    }

    /// The bound `σ_rbf` of Lemma 3.5 (Kurdila et al. 1995; also Lemma 6.1,
    /// (6.4)): for every input `Z`,
    ///
    /// ```text
    /// ‖h(Z)‖ ≤ σ_rbf = Σ_{k=0}^{∞} 3m (k+2)^{m−1} exp(−2ρ²k²/ψ²)        (3.5)
    /// ```
    ///
    /// with `m` the input dimension, `ρ` = [`RbfNetwork::rho`] and `ψ` the
    /// width. The lemma is stated for one common width (3.4); with per-node
    /// widths this uses the largest, `ψ = max_j ψ_j`, which is still a bound
    /// because every `h_j(Z)` grows with `ψ_j`. Independent of `Z` and of the
    /// node count (Remark 3.1). The series is summed to relative precision
    /// 1e-16 with a rigorous geometric bound on its tail, see
    /// [`kurdila_bound`]; `+∞` when two centres coincide (`ρ = 0`).
    ///
    /// The bound is loose for small networks — its `k = 0` term alone is
    /// `3m·2^{m−1}` (6912 for `m = 9`) — and the trivial `‖h‖ ≤ √l`
    /// ([`RbfNetwork::basis_norm_bound`]) is then much smaller. Costs
    /// `O(l² m)` for `ρ`.
    pub fn sigma_rbf(&self) -> f64 {
        let psi = self.widths.iter().copied().fold(0.0, f64::max);
        kurdila_bound(self.n_inputs, self.rho(), psi)
    }

    /// The tightest bound on `‖h(Z)‖` this crate knows: `min(σ_rbf, √l)`
    /// (each `h_j ≤ 1`).
    pub fn basis_norm_bound(&self) -> f64 {
        self.sigma_rbf().min((self.n_nodes as f64).sqrt())
    }
}

/// `y[k] = Σ_j w[j·n + k] h[j]`, `n = y.len()`: one register accumulator
/// per output, column by column (the independent sums overlap in the CPU;
/// accumulating row by row into `y` would chain every row through memory).
#[inline]
pub(crate) fn weighted_sum(w: &[f64], h: &[f64], y: &mut [f64]) {
    let n = y.len();
    assert_eq!(w.len(), h.len() * n, "weights.len() != n_nodes * n_out");
    for (k, yk) in y.iter_mut().enumerate() {
        let mut s = 0.0;
        for (j, hj) in h.iter().enumerate() {
            s += w[j * n + k] * hj;
        }
        *yk = s;
    }
}

/// `|a − b|²`, summed in order.
#[inline]
pub(crate) fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn net() -> RbfNetwork {
        RbfNetwork::new(
            2,
            3,
            &Layout::Explicit(vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![0.0, 2.0]]),
            2.0,
        )
        .unwrap()
    }

    #[test]
    fn basis_matches_hand_computation() {
        let n = net().with_widths(vec![1.0, 2.0, 4.0]).unwrap();
        let mut h = [0.0; 3];
        n.basis(&[1.0, 1.0], &mut h);
        // |z − ϑ|² = 2, 1, 2; ψ² = 1, 4, 16
        let want = [(-2.0f64).exp(), (-0.25f64).exp(), (-0.125f64).exp()];
        for j in 0..3 {
            assert!(
                (h[j] - want[j]).abs() < 1e-15,
                "node {j}: {} vs {}",
                h[j],
                want[j]
            );
        }
        n.basis(&[0.0, 2.0], &mut h);
        assert_eq!(h[2], 1.0);
    }

    #[test]
    fn output_is_w_transpose_h() {
        let n = net();
        let h = [0.5, 0.25, 1.0];
        // W row-major 3 × 2
        let w = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let mut y = [0.0; 2];
        n.output(&w, &h, &mut y);
        assert_eq!(y, [0.5 + 0.75 + 5.0, 1.0 + 1.0 + 6.0]);
    }

    #[test]
    fn non_finite_input_poisons_every_node() {
        let n = net();
        let mut h = [0.0; 3];
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            n.basis(&[0.0, bad], &mut h);
            assert!(h.iter().all(|v| v.is_nan()), "{bad}: {h:?}");
        }
        // a huge but finite input underflows to a true 0
        n.basis(&[1e200, 0.0], &mut h);
        assert_eq!(h, [0.0; 3]);
    }

    #[test]
    #[should_panic(expected = "z.len() != n_inputs")]
    fn wrong_input_length_panics() {
        net().basis(&[0.0], &mut [0.0; 3]);
    }

    #[test]
    #[should_panic(expected = "weights.len() != n_nodes * n_out")]
    fn wrong_weight_length_panics() {
        net().output(&[0.0; 5], &[0.0; 3], &mut [0.0; 2]);
    }

    #[test]
    fn rho_is_half_the_closest_pair() {
        assert_eq!(net().rho(), 0.5);
        let single = RbfNetwork::new(3, 1, &Layout::Diagonal { lo: 0.0, hi: 1.0 }, 1.0).unwrap();
        assert_eq!(single.rho(), f64::INFINITY);
        assert_eq!(single.sigma_rbf(), 3.0 * 3.0 * 4.0);
        assert_eq!(single.basis_norm_bound(), 1.0);
    }

    #[test]
    fn the_size_bound_counts_the_padded_blocks() {
        let lay = |m: usize| Layout::Random {
            lo: vec![0.0; m],
            hi: vec![1.0; m],
            seed: 1,
        };
        // one node on 2·10⁶ inputs: 16·10⁶ stored entries once padded to 8
        let err = RbfNetwork::new(2_000_000, 1, &lay(2_000_000), 1.0).unwrap_err();
        assert!(
            matches!(
                err,
                Error::TooLarge {
                    value: 16_000_000,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(RbfNetwork::new(1_000_000, 1, &lay(1_000_000), 1.0).is_ok());
    }

    #[test]
    fn blocked_kernel_equals_the_naive_sum_for_every_node_count() {
        // nodes in blocks of eight, the last one partly padding
        for l in 1..=9 {
            for m in [1, 2, 5, 9] {
                let layout = Layout::Random {
                    lo: vec![-2.0; m],
                    hi: vec![2.0; m],
                    seed: (l * 100 + m) as u64,
                };
                let widths: Vec<f64> = (0..l).map(|j| 0.5 + j as f64).collect();
                let net = RbfNetwork::new(m, l, &layout, 1.0)
                    .unwrap()
                    .with_widths(widths.clone())
                    .unwrap();
                let z: Vec<f64> = (0..m).map(|d| 0.3 * d as f64 - 0.5).collect();
                let mut h = vec![0.0; l];
                net.basis(&z, &mut h);
                for j in 0..l {
                    let d2 = squared_distance(&z, net.centre(j));
                    let inv = 1.0 / (widths[j] * widths[j]);
                    assert_eq!(h[j], shri_core::math::exp(-d2 * inv), "l {l} m {m} j {j}");
                }
            }
        }
    }
}
