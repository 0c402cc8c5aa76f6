//! Shared fixtures: the §5.5 environment, seeded random matrices, the
//! shooting reference on the Hamiltonian (5.11).
#![allow(
    dead_code,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::needless_range_loop
)]

use shri_core::rng::SplitMix64;
use shri_riccati::nalgebra::{DMatrix, DVector};
use shri_riccati::{FixedEndpointProblem, FnSystem, LtvSystem, Weights, expm};

/// (5.33) with ERRATA's corrected (5.24):
/// `A = [[0, I], [−M_e⁻¹G_e, −M_e⁻¹C_e]]`, `B = [0; −M_e⁻¹]`.
pub fn environment_5_5() -> impl LtvSystem {
    FnSystem::new(4, 2, |t: f64, a: &mut [f64], b: &mut [f64]| {
        let s = t.sin();
        let me = [[s, -5.0], [-5.0, 0.3 * s]];
        let ce = [[0.5 * s, -15.0], [-5.5, -1.5 * s]];
        let ge = [[0.5 * s, -3.5], [-3.5, -0.5 * s]];
        let det = me[0][0] * me[1][1] - me[0][1] * me[1][0];
        let mi = [
            [me[1][1] / det, -me[0][1] / det],
            [-me[1][0] / det, me[0][0] / det],
        ];
        let mul = |x: &[[f64; 2]; 2], y: &[[f64; 2]; 2]| {
            let mut o = [[0.0; 2]; 2];
            for i in 0..2 {
                for j in 0..2 {
                    o[i][j] = x[i][0] * y[0][j] + x[i][1] * y[1][j];
                }
            }
            o
        };
        let mg = mul(&mi, &ge);
        let mc = mul(&mi, &ce);
        a.fill(0.0);
        a[2] = 1.0; // row 0: [0 0 1 0]
        a[7] = 1.0; // row 1: [0 0 0 1]
        for i in 0..2 {
            for j in 0..2 {
                a[(2 + i) * 4 + j] = -mg[i][j];
                a[(2 + i) * 4 + 2 + j] = -mc[i][j];
            }
        }
        b.fill(0.0);
        for i in 0..2 {
            for j in 0..2 {
                b[(2 + i) * 2 + j] = -mi[i][j];
            }
        }
    })
}

/// §5.5: X₀ = [0.5, 1.2, 0, 0] m (and m/s), X_f = [−0.5, 0.866, 0, 0],
/// t ∈ [0, 2π], Q = I₄, R = 10·I₂, S = 0.
pub fn problem_5_5(n_steps: usize) -> FixedEndpointProblem {
    FixedEndpointProblem {
        t0: 0.0,
        tf: 2.0 * std::f64::consts::PI,
        n_steps,
        x0: vec![0.5, 1.2, 0.0, 0.0],
        xf: vec![-0.5, 0.866, 0.0, 0.0],
        weights: Weights::new(
            DMatrix::identity(4, 4),
            DMatrix::identity(2, 2) * 10.0,
            None,
        )
        .unwrap(),
    }
}

pub fn random_matrix(rng: &mut SplitMix64, r: usize, c: usize, scale: f64) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| scale * rng.normal())
}

pub fn random_vec(rng: &mut SplitMix64, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.normal()).collect()
}

/// A random pair (A, B) whose reachability Gramian over `t` has
/// `λ_min/λ_max ≥ min_rcond` (numerically controllable with margin: the
/// iDRE, like any method, loses digits in proportion to 1/rcond); returns
/// the pair, its Gramian rcond and how many draws were rejected.
pub fn controllable_pair(
    rng: &mut SplitMix64,
    n: usize,
    m: usize,
    t: f64,
    min_rcond: f64,
) -> (DMatrix<f64>, DMatrix<f64>, f64, usize) {
    let mut rejected = 0;
    loop {
        let a = random_matrix(rng, n, n, 1.0 / (n as f64).sqrt());
        let b = random_matrix(rng, n, m, 1.0);
        let w = shri_riccati::reachability_gramian_lti(&a, &b, t).unwrap();
        let e = w.symmetric_eigenvalues();
        let rcond = e.min() / e.max();
        if rcond >= min_rcond {
            return (a, b, rcond, rejected);
        }
        rejected += 1;
        assert!(
            rejected < 1000,
            "no pair with rcond ≥ {min_rcond} for n = {n}, m = {m}, T = {t}"
        );
    }
}

/// Random weights with `[[Q, S], [Sᵀ, R]] = LLᵀ + diag(0, r_shift·I)`, where
/// L has `rank` columns (so Q̄ may be singular).
pub fn random_weights(
    rng: &mut SplitMix64,
    n: usize,
    m: usize,
    rank: usize,
    with_s: bool,
) -> Weights {
    let l = random_matrix(rng, n + m, rank, 1.0 / (rank as f64).sqrt());
    let mut blk = &l * l.transpose();
    for i in n..n + m {
        blk[(i, i)] += 0.5;
    }
    let q = blk.view((0, 0), (n, n)).clone_owned();
    let r = blk.view((n, n), (m, m)).clone_owned();
    let s = blk.view((0, n), (n, m)).clone_owned();
    if with_s {
        Weights::new(q, r, Some(s)).unwrap()
    } else {
        // drop S: Q and R alone are PSD/PD blocks of a PSD matrix
        Weights::new(q, r, None).unwrap()
    }
}

/// The Hamiltonian matrix G of (5.11) for constant A, B.
pub fn hamiltonian(a: &DMatrix<f64>, b: &DMatrix<f64>, w: &Weights) -> DMatrix<f64> {
    let n = a.nrows();
    let abar = a - b * w.r_inv_st();
    let ww = b * w.r_inv() * b.transpose();
    let mut g = DMatrix::zeros(2 * n, 2 * n);
    g.view_mut((0, 0), (n, n)).copy_from(&abar);
    g.view_mut((0, n), (n, n)).copy_from(&(-ww));
    g.view_mut((n, 0), (n, n)).copy_from(&(-w.q_bar()));
    g.view_mut((n, n), (n, n)).copy_from(&(-abar.transpose()));
    g
}

/// Shooting on (5.11) for an LTI problem: λ(t₀) from the blocks of
/// `e^{G(t_f − t₀)}`, `Φ₁₁X₀ + Φ₁₂λ₀ = X_f`.
pub fn shooting_lambda0(g: &DMatrix<f64>, t: f64, x0: &[f64], xf: &[f64]) -> DVector<f64> {
    let n = x0.len();
    let phi = expm(&(g * t)).unwrap();
    let p11 = phi.view((0, 0), (n, n)).clone_owned();
    let p12 = phi.view((0, n), (n, n)).clone_owned();
    let rhs = DVector::from_column_slice(xf) - p11 * DVector::from_column_slice(x0);
    p12.full_piv_lu().solve(&rhs).unwrap()
}

/// `‖a − b‖₂ / ‖b‖₂`.
pub fn rel(a: &[f64], b: &[f64]) -> f64 {
    let d: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let nb: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt();
    d / nb.max(f64::MIN_POSITIVE)
}
