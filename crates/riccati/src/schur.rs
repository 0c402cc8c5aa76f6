//! Ordered real Schur decomposition.
//!
//! `A = U T Uᵀ` with U orthogonal and T upper quasi-triangular: 1×1 blocks
//! for real eigenvalues, 2×2 blocks for complex-conjugate pairs. nalgebra's
//! `Schur` computes the decomposition (implicit double-shift QR, bounded
//! here to `100·n` sweeps); this module cleans it up (every 2×2 block with
//! real eigenvalues is split by a rotation, everything below the
//! subdiagonal is exactly zero) and reorders it: [`RealSchur::reorder`]
//! moves the blocks whose eigenvalues satisfy a predicate to the top left by
//! swapping adjacent blocks, each swap the direct method of Bai & Demmel
//! (1993): solve the small Sylvester equation `T₁₁X − XT₂₂ = −T₁₂`, take the
//! orthogonal factor of the QR decomposition of `[X; I]`, and refuse the
//! swap if the new subdiagonal block is not negligible. The leading columns
//! of `U` then span the selected invariant subspace, which is what the
//! Hamiltonian method for the algebraic Riccati equation needs.

use nalgebra::DMatrix;
use nalgebra::linalg::Schur;

use crate::Error;
use crate::system::check_finite;
use crate::weights::check_square;

/// A real Schur decomposition `A = U T Uᵀ`.
#[derive(Debug, Clone, PartialEq)]
pub struct RealSchur {
    /// The orthogonal factor U.
    pub u: DMatrix<f64>,
    /// The upper quasi-triangular factor T (2×2 blocks only for
    /// complex-conjugate pairs).
    pub t: DMatrix<f64>,
}

impl RealSchur {
    /// Decomposes a square, finite `a` (field `"A"` in errors).
    pub fn new(a: &DMatrix<f64>) -> Result<Self, Error> {
        check_finite("A", a)?;
        check_square("A", a)?;
        let n = a.nrows();
        let schur = Schur::try_new(a.clone(), f64::EPSILON, 100 * n.max(10)).ok_or(
            Error::NoConvergence {
                algorithm: "real Schur decomposition",
            },
        )?;
        let (u, t) = schur.unpack();
        let mut s = Self { u, t };
        for i in 0..n {
            for j in 0..i.saturating_sub(1) {
                s.t[(i, j)] = 0.0;
            }
        }
        // an unreduced 3×3 (or larger) bump means the iteration stopped early
        for i in 0..n.saturating_sub(2) {
            if s.t[(i + 1, i)] != 0.0 && s.t[(i + 2, i + 1)] != 0.0 {
                return Err(Error::NoConvergence {
                    algorithm: "real Schur decomposition",
                });
            }
        }
        let mut i = 0;
        while i + 1 < n {
            if s.t[(i + 1, i)] != 0.0 {
                s.split_if_real(i);
                i += 2;
            } else {
                i += 1;
            }
        }
        if !(s.t.iter().all(|v| v.is_finite()) && s.u.iter().all(|v| v.is_finite())) {
            return Err(Error::NoConvergence {
                algorithm: "real Schur decomposition",
            });
        }
        Ok(s)
    }

    /// The diagonal blocks as `(start, size)`, size 1 or 2, top to bottom.
    pub fn blocks(&self) -> Vec<(usize, usize)> {
        let n = self.t.nrows();
        let mut out = Vec::new();
        let mut i = 0;
        while i < n {
            let size = self.block_size(i);
            out.push((i, size));
            i += size;
        }
        out
    }

    /// The eigenvalues `(re, im)` in the order of the diagonal of T.
    pub fn eigenvalues(&self) -> Vec<(f64, f64)> {
        let mut out = Vec::with_capacity(self.t.nrows());
        for (i, size) in self.blocks() {
            if size == 1 {
                out.push((self.t[(i, i)], 0.0));
            } else {
                let (re, im) = self.block_eig(i);
                out.push((re, im));
                out.push((re, -im));
            }
        }
        out
    }

    /// Moves every block whose eigenvalue `(re, im)` (for a pair, the one
    /// with `im > 0`) satisfies `select` to the top left, keeping the
    /// relative order of the others. Returns how many eigenvalues were
    /// selected: the first that many columns of U span their invariant
    /// subspace.
    pub fn reorder(&mut self, select: impl Fn(f64, f64) -> bool) -> Result<usize, Error> {
        let n = self.t.nrows();
        let mut ilst = 0;
        let mut swaps = 0usize;
        loop {
            // the first selected block at or below ilst (all above are selected)
            let mut pos = ilst;
            let mut found = None;
            while pos < n {
                let size = self.block_size(pos);
                let (re, im) = if size == 1 {
                    (self.t[(pos, pos)], 0.0)
                } else {
                    self.block_eig(pos)
                };
                if select(re, im) {
                    found = Some((pos, size));
                    break;
                }
                pos += size;
            }
            let Some((pos, mut size)) = found else {
                return Ok(ilst);
            };
            let mut k = pos;
            while k > ilst {
                let above = if k >= 2 && self.t[(k - 1, k - 2)] != 0.0 {
                    2
                } else {
                    1
                };
                self.swap(k - above, above, size)?;
                k -= above;
                // a pair that became numerically real was split: carry on
                // with its first half (the scan finds the second)
                size = self.block_size(k);
                swaps += 1;
                if swaps > 4 * n * n + 16 {
                    return Err(Error::NoConvergence {
                        algorithm: "Schur reordering",
                    });
                }
            }
            ilst += self.block_size(ilst);
        }
    }

    fn block_size(&self, i: usize) -> usize {
        if i + 1 < self.t.nrows() && self.t[(i + 1, i)] != 0.0 {
            2
        } else {
            1
        }
    }

    /// `(re, im ≥ 0)` of the 2×2 block at `i`.
    fn block_eig(&self, i: usize) -> (f64, f64) {
        let (a, b, c, d) = (
            self.t[(i, i)],
            self.t[(i, i + 1)],
            self.t[(i + 1, i)],
            self.t[(i + 1, i + 1)],
        );
        let p = 0.5 * (a - d);
        let disc = p * p + b * c;
        (0.5 * (a + d), (-disc).max(0.0).sqrt())
    }

    /// Splits the 2×2 block at `i` into two 1×1 blocks if its eigenvalues
    /// are real.
    fn split_if_real(&mut self, i: usize) {
        let (a, b, c, d) = (
            self.t[(i, i)],
            self.t[(i, i + 1)],
            self.t[(i + 1, i)],
            self.t[(i + 1, i + 1)],
        );
        let p = 0.5 * (a - d);
        let disc = p * p + b * c;
        if disc < 0.0 {
            return;
        }
        let lambda = 0.5 * (a + d) + if p >= 0.0 { disc.sqrt() } else { -disc.sqrt() };
        // eigenvector of the block for λ, from the better-scaled row
        let (v1, v2) = {
            let r1 = (b, lambda - a);
            let r2 = (lambda - d, c);
            if r1.0.hypot(r1.1) >= r2.0.hypot(r2.1) {
                r1
            } else {
                r2
            }
        };
        let nv = v1.hypot(v2);
        if nv == 0.0 {
            return;
        }
        let (cs, sn) = (v1 / nv, v2 / nv);
        self.rotate(i, cs, sn);
        self.t[(i + 1, i)] = 0.0;
    }

    /// `T ← GᵀTG`, `U ← UG` with `G = [[c, −s], [s, c]]` on indices i, i+1.
    fn rotate(&mut self, i: usize, c: f64, s: f64) {
        let n = self.t.nrows();
        for j in 0..n {
            let (x, y) = (self.t[(i, j)], self.t[(i + 1, j)]);
            self.t[(i, j)] = c * x + s * y;
            self.t[(i + 1, j)] = -s * x + c * y;
        }
        for j in 0..n {
            let (x, y) = (self.t[(j, i)], self.t[(j, i + 1)]);
            self.t[(j, i)] = c * x + s * y;
            self.t[(j, i + 1)] = -s * x + c * y;
            let (x, y) = (self.u[(j, i)], self.u[(j, i + 1)]);
            self.u[(j, i)] = c * x + s * y;
            self.u[(j, i + 1)] = -s * x + c * y;
        }
    }

    /// Swaps the adjacent blocks of sizes `p` (at `j`) and `q` (at `j + p`).
    fn swap(&mut self, j: usize, p: usize, q: usize) -> Result<(), Error> {
        let k = p + q;
        let t11 = self.t.view((j, j), (p, p)).clone_owned();
        let t22 = self.t.view((j + p, j + p), (q, q)).clone_owned();
        let t12 = self.t.view((j, j + p), (p, q)).clone_owned();
        let refused = Error::NoConvergence {
            algorithm: "Schur reordering (block swap)",
        };
        // T₁₁X − XT₂₂ = −T₁₂: [X; I] spans the invariant subspace of T₂₂
        let x = small_sylvester(&t11, &(-t22), &(-t12)).ok_or(refused.clone())?;
        let mut z = DMatrix::zeros(k, q + k);
        z.view_mut((0, 0), (p, q)).copy_from(&x);
        for i in 0..q {
            z[(p + i, i)] = 1.0;
        }
        for i in 0..k {
            z[(i, q + i)] = 1.0;
        }
        let qm = z.qr().q();
        let scale = self.t.view((j, j), (k, k)).norm().max(f64::MIN_POSITIVE);
        let rows = self.t.rows(j, k).clone_owned();
        self.t.rows_mut(j, k).copy_from(&(qm.transpose() * rows));
        let cols = self.t.columns(j, k).clone_owned();
        self.t.columns_mut(j, k).copy_from(&(cols * &qm));
        let ucols = self.u.columns(j, k).clone_owned();
        self.u.columns_mut(j, k).copy_from(&(ucols * &qm));
        // the new (2,1) block must vanish
        let low = self.t.view((j + q, j), (p, q)).norm();
        if low.is_nan() || low > 1e-10 * scale {
            return Err(refused);
        }
        self.t.view_mut((j + q, j), (p, q)).fill(0.0);
        if q == 2 && p == 2 {
            // nothing below the subdiagonal inside the window
            self.t[(j + 2, j)] = 0.0;
            self.t[(j + 3, j)] = 0.0;
            self.t[(j + 3, j + 1)] = 0.0;
        }
        // a block may have become numerically real: split it
        if q == 2 && self.t[(j + 1, j)] != 0.0 {
            self.split_if_real(j);
        }
        if p == 2 && self.t[(j + q + 1, j + q)] != 0.0 {
            self.split_if_real(j + q);
        }
        Ok(())
    }
}

/// Solves `AX + XB = C` for small `A` (p×p), `B` (q×q), `p, q ≤ 2`, by the
/// Kronecker form with complete pivoting; `None` if singular (an eigenvalue
/// of A plus one of B is zero to working precision).
pub(crate) fn small_sylvester(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let (p, q) = (a.nrows(), b.nrows());
    let k = p * q;
    debug_assert!(k <= 4);
    // (I_q ⊗ A + Bᵀ ⊗ I_p) vec(X) = vec(C), column-major vec
    let mut m = [[0.0f64; 4]; 4];
    let mut rhs = [0.0f64; 4];
    for jc in 0..q {
        for ir in 0..p {
            let row = jc * p + ir;
            rhs[row] = c[(ir, jc)];
            for lc in 0..q {
                for kr in 0..p {
                    let col = lc * p + kr;
                    let mut v = 0.0;
                    if lc == jc {
                        v += a[(ir, kr)];
                    }
                    if kr == ir {
                        v += b[(lc, jc)];
                    }
                    m[row][col] = v;
                }
            }
        }
    }
    let sol = solve_complete_pivot(&mut m, &mut rhs, k)?;
    let mut x = DMatrix::zeros(p, q);
    for jc in 0..q {
        for ir in 0..p {
            x[(ir, jc)] = sol[jc * p + ir];
        }
    }
    Some(x)
}

/// Gaussian elimination with complete pivoting on the leading `k×k` block.
fn solve_complete_pivot(m: &mut [[f64; 4]; 4], rhs: &mut [f64; 4], k: usize) -> Option<[f64; 4]> {
    let scale = (0..k)
        .flat_map(|i| (0..k).map(move |j| (i, j)))
        .fold(0.0f64, |s, (i, j)| s.max(m[i][j].abs()));
    if scale == 0.0 {
        return None;
    }
    let mut perm = [0usize, 1, 2, 3];
    for s in 0..k {
        let (mut pi, mut pj, mut best) = (s, s, 0.0);
        for i in s..k {
            for j in s..k {
                if m[i][j].abs() > best {
                    best = m[i][j].abs();
                    pi = i;
                    pj = j;
                }
            }
        }
        if best <= 1e3 * f64::EPSILON * scale {
            return None;
        }
        m.swap(s, pi);
        rhs.swap(s, pi);
        if pj != s {
            for row in m.iter_mut() {
                row.swap(s, pj);
            }
            perm.swap(s, pj);
        }
        for i in s + 1..k {
            let f = m[i][s] / m[s][s];
            if f != 0.0 {
                for j in s..k {
                    m[i][j] -= f * m[s][j];
                }
                rhs[i] -= f * rhs[s];
            }
        }
    }
    let mut y = [0.0f64; 4];
    for s in (0..k).rev() {
        let mut v = rhs[s];
        for j in s + 1..k {
            v -= m[s][j] * y[j];
        }
        y[s] = v / m[s][s];
    }
    let mut x = [0.0f64; 4];
    for s in 0..k {
        x[perm[s]] = y[s];
    }
    Some(x)
}
