//! The classical tools: CARE (closed form and residuals), DRE → CARE over
//! a long horizon, Lyapunov residuals, the matrix exponential against
//! closed forms, transition matrices and the ordered Schur form.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use crate::common::{random_matrix, random_weights};
use shri_core::rng::SplitMix64;
use shri_riccati::nalgebra::DMatrix;
use shri_riccati::{
    DreProblem, FnSystem, Lti, RealSchur, SolveOptions, Weights, care, expm, lyapunov, solve_dre,
    transition_matrix,
};

fn spectral_abscissa(a: &DMatrix<f64>) -> f64 {
    RealSchur::new(a)
        .unwrap()
        .eigenvalues()
        .iter()
        .fold(f64::NEG_INFINITY, |m, e| m.max(e.0))
}

#[test]
fn care_matches_the_double_integrator_closed_form() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    for (q1, q2, r) in [
        (1.0, 1.0, 1.0),
        (4.0, 0.5, 0.2),
        (1.0, 0.0, 2.0),
        (100.0, 3.0, 0.01),
    ] {
        let w = Weights::new(
            DMatrix::from_row_slice(2, 2, &[q1, 0.0, 0.0, q2]),
            DMatrix::from_element(1, 1, r),
            None,
        )
        .unwrap();
        let sol = care(&a, &b, &w).unwrap();
        // X = [[bc/r, b], [b, c]], b = √(q1 r), c = √(r(q2 + 2b))
        let bb = (q1 * r).sqrt();
        let cc = (r * (q2 + 2.0 * bb)).sqrt();
        let exact = DMatrix::from_row_slice(2, 2, &[bb * cc / r, bb, bb, cc]);
        let err = (&sol.x - &exact).norm() / exact.norm();
        eprintln!(
            "CARE double integrator q = ({q1}, {q2}), r = {r}: relative error {err:.2e}, residual {:.2e}, \
             closed-loop abscissa {:.3}, refinement steps {}",
            sol.residual, sol.closed_loop_abscissa, sol.refinement_steps
        );
        assert!(err < 1e-13);
        assert!(sol.closed_loop_abscissa < 0.0);
    }
}

#[test]
fn care_residual_on_random_systems() {
    let mut rng = SplitMix64::new(11);
    let mut worst = 0.0f64;
    for case in 0..24usize {
        let n = 1 + case % 8;
        let m = 1 + case % 3;
        let a =
            random_matrix(&mut rng, n, n, 1.0 / (n as f64).sqrt()) + DMatrix::identity(n, n) * 0.3;
        let b = random_matrix(&mut rng, n, m, 1.0);
        // Q ≻ 0 makes every pair detectable; S on odd cases
        let mut weights = random_weights(&mut rng, n, m, n + m, case % 2 == 1);
        if case % 4 == 0 {
            let q = weights.q() + DMatrix::identity(n, n) * 0.1;
            weights = Weights::new(q, weights.r().clone(), Some(weights.s().clone())).unwrap();
        }
        let sol = care(&a, &b, &weights).unwrap();
        let sym = (&sol.x - sol.x.transpose()).norm();
        let min_eig = sol.x.clone().symmetric_eigenvalues().min();
        eprintln!(
            "CARE case {case}: n = {n}, m = {m}: relative residual {:.2e}, closed-loop abscissa {:.3}, \
             refinement steps {}, λ_min(X) {min_eig:.2e}",
            sol.residual, sol.closed_loop_abscissa, sol.refinement_steps
        );
        assert!(sol.residual < 1e-13, "{}", sol.residual);
        assert!(sol.closed_loop_abscissa < 0.0);
        assert!(sym == 0.0 && min_eig > -1e-10);
        worst = worst.max(sol.residual);
    }
    eprintln!("CARE worst relative residual {worst:.2e}");
}

#[test]
fn dre_converges_to_care_over_a_long_horizon() {
    let mut rng = SplitMix64::new(5);
    for case in 0..6usize {
        let n = 2 + case % 4;
        let m = 1 + case % 2;
        let a = random_matrix(&mut rng, n, n, 1.0 / (n as f64).sqrt());
        let b = random_matrix(&mut rng, n, m, 1.0);
        let weights = random_weights(&mut rng, n, m, n + m, case % 2 == 0);
        let weights = Weights::new(
            weights.q() + DMatrix::identity(n, n) * 0.2,
            weights.r().clone(),
            Some(weights.s().clone()),
        )
        .unwrap();
        let x = care(&a, &b, &weights).unwrap();
        // P(t₀) − X decays like e^{2αT}, α the closed-loop abscissa
        let horizon = 18.0 / -x.closed_loop_abscissa;
        let problem = DreProblem {
            t0: 0.0,
            tf: horizon,
            n_steps: 400,
            weights,
            terminal: DMatrix::zeros(n, n),
        };
        let sys = Lti::new(a, b).unwrap();
        let sol = solve_dre(
            &sys,
            &problem,
            &SolveOptions::default().with_richardson(true),
        )
        .unwrap();
        let err = (&sol.p[0] - &x.x).norm() / x.x.norm();
        let gain_err = (&sol.k[0] - &x.k).norm() / x.k.norm();
        eprintln!(
            "DRE case {case}: n = {n}, m = {m}, horizon {horizon:.1} s: ‖P(t0) − X‖/‖X‖ = {err:.2e}, \
             gain {gain_err:.2e}, substeps {}, Richardson estimate {:.1e}",
            sol.substeps,
            sol.richardson.unwrap()
        );
        assert!(err < 1e-10 && gain_err < 1e-10);
        assert_eq!(sol.p[400], DMatrix::zeros(n, n));
    }
}

#[test]
fn scalar_dre_matches_its_closed_form() {
    // ẋ = a x + b u, q, r, F = f: −ṗ = 2ap − b²p²/r + q, p(T) = f.
    // With β = √(a² + b²q/r): p(t) = (r/b²)(a + β·(φ + tanh(β(T − t)))/(1 + φ·tanh(β(T − t)))),
    // φ = (b²f/r − a)/β.
    let (a, b, q, r, f, t_end): (f64, f64, f64, f64, f64, f64) = (0.7, 1.3, 2.0, 0.5, 0.4, 3.0);
    let beta = (a * a + b * b * q / r).sqrt();
    let phi = (b * b * f / r - a) / beta;
    let exact = |t: f64| {
        let th = (beta * (t_end - t)).tanh();
        r / (b * b) * (a + beta * (phi + th) / (1.0 + phi * th))
    };
    let sys = Lti::new(
        DMatrix::from_element(1, 1, a),
        DMatrix::from_element(1, 1, b),
    )
    .unwrap();
    let problem = DreProblem {
        t0: 0.0,
        tf: t_end,
        n_steps: 300,
        weights: Weights::new(
            DMatrix::from_element(1, 1, q),
            DMatrix::from_element(1, 1, r),
            None,
        )
        .unwrap(),
        terminal: DMatrix::from_element(1, 1, f),
    };
    let sol = solve_dre(&sys, &problem, &SolveOptions::default()).unwrap();
    let err = sol
        .t
        .iter()
        .zip(&sol.p)
        .map(|(&t, p)| (p[(0, 0)] - exact(t)).abs() / exact(t))
        .fold(0.0, f64::max);
    eprintln!(
        "scalar DRE vs closed form: max relative error {err:.2e} (substeps {})",
        sol.substeps
    );
    assert!(err < 1e-10);
}

#[test]
fn lyapunov_residual_on_random_stable_systems() {
    let mut rng = SplitMix64::new(3);
    let (mut worst, mut worst_kron) = (0.0f64, 0.0f64);
    for case in 0..30usize {
        let n = 1 + case % 12;
        let m0 = random_matrix(&mut rng, n, n, 1.0);
        let a = &m0 - DMatrix::identity(n, n) * (spectral_abscissa(&m0) + 0.1 + rng.uniform());
        let c = random_matrix(&mut rng, n, n, 1.0);
        let q = &c * c.transpose() + DMatrix::identity(n, n) * 0.1;
        let p = lyapunov(&a, &q).unwrap();
        let res = a.transpose() * &p + &p * &a + &q;
        let rel_q = res.norm() / q.norm();
        let rel_scaled = res.norm() / (2.0 * a.norm() * p.norm() + q.norm());
        // Kronecker reference: (I ⊗ Aᵀ + Aᵀ ⊗ I) vec P = −vec Q
        let mut k = DMatrix::zeros(n * n, n * n);
        let at = a.transpose();
        for i in 0..n {
            for j in 0..n {
                for l in 0..n {
                    k[(j * n + i, j * n + l)] += at[(i, l)];
                    k[(j * n + i, l * n + i)] += at[(j, l)];
                }
            }
        }
        let vq = DMatrix::from_column_slice(n * n, 1, (-&q).as_slice());
        let vp = k.lu().solve(&vq).unwrap();
        let pk = DMatrix::from_column_slice(n, n, vp.as_slice());
        let kron = (&p - &pk).norm() / pk.norm();
        worst = worst.max(rel_q);
        worst_kron = worst_kron.max(kron);
        eprintln!(
            "Lyapunov case {case}: n = {n}: ‖AᵀP + PA + Q‖/‖Q‖ = {rel_q:.2e} (/(2‖A‖‖P‖ + ‖Q‖): {rel_scaled:.2e}), \
             vs Kronecker {kron:.2e}"
        );
        assert!(rel_q <= 1e-10 && kron <= 1e-10);
        assert!((&p - p.transpose()).norm() == 0.0);
    }
    eprintln!("Lyapunov worst residual {worst:.2e}, worst vs Kronecker {worst_kron:.2e}");
}

#[test]
fn expm_matches_closed_forms() {
    // rotation: e^{[[0, −θ], [θ, 0]]} = [[cos θ, −sin θ], [sin θ, cos θ]]
    for theta in [1e-3, 0.1, 1.0, 3.0, 10.0, 100.0] {
        let e = expm(&DMatrix::from_row_slice(2, 2, &[0.0, -theta, theta, 0.0])).unwrap();
        let exact =
            DMatrix::from_row_slice(2, 2, &[theta.cos(), -theta.sin(), theta.sin(), theta.cos()]);
        let err = (&e - &exact).amax();
        eprintln!("expm rotation θ = {theta}: max error {err:.2e}");
        assert!(err < 1e-14 * theta.max(1.0));
    }
    // nilpotent: N strictly upper triangular 5×5, e^N = Σ_{k<5} N^k/k!
    let mut rng = SplitMix64::new(1);
    for scale in [0.1, 1.0, 10.0] {
        let n = DMatrix::from_fn(5, 5, |i, j| if j > i { scale * rng.normal() } else { 0.0 });
        let mut exact = DMatrix::identity(5, 5);
        let mut p = DMatrix::identity(5, 5);
        let mut fact = 1.0;
        for k in 1..5 {
            p = &p * &n;
            fact *= k as f64;
            exact += &p / fact;
        }
        let e = expm(&n).unwrap();
        let err = (&e - &exact).norm() / exact.norm();
        eprintln!("expm nilpotent (scale {scale}): relative error {err:.2e}");
        assert!(err < 1e-13);
    }
    // diagonal and e^A e^{−A} = I on random 8×8
    let d = DMatrix::from_diagonal(&shri_riccati::nalgebra::DVector::from_vec(vec![
        -3.0, 0.5, 2.0,
    ]));
    let e = expm(&d).unwrap();
    let diag_err =
        ((e[(0, 0)] / (-3f64).exp() - 1.0).abs()).max((e[(2, 2)] / 2f64.exp() - 1.0).abs());
    eprintln!("expm diagonal: relative error {diag_err:.2e}");
    assert!(diag_err < 1e-14);
    let mut worst = 0.0f64;
    let mut worst_na = 0.0f64;
    for _ in 0..10 {
        let a = random_matrix(&mut rng, 8, 8, 0.6);
        let e = expm(&a).unwrap();
        let id = &e * expm(&(-&a)).unwrap();
        worst = worst.max((id - DMatrix::identity(8, 8)).amax());
        worst_na = worst_na.max((&e - a.clone().exp()).norm() / e.norm());
    }
    eprintln!(
        "expm random 8×8: max |e^A e^−A − I| = {worst:.2e}; vs nalgebra's exp {worst_na:.2e}"
    );
    assert!(worst < 1e-13 && worst_na < 1e-12);
}

#[test]
fn transition_matrices_match_closed_forms() {
    // LTI: Φ(t1, t0) = e^{A(t1 − t0)}
    let mut rng = SplitMix64::new(9);
    let a = random_matrix(&mut rng, 4, 4, 0.7);
    let sys = Lti::new(a.clone(), DMatrix::zeros(4, 1)).unwrap();
    let phi = transition_matrix(&sys, 0.5, 2.0, 3000).unwrap();
    let e = expm(&(&a * 1.5)).unwrap();
    let err_lti = (&phi - &e).norm() / e.norm();
    // LTV commuting: A(t) = cos t·J, Φ(t1, t0) = rotation by sin t1 − sin t0
    let ltv = FnSystem::new(2, 0, |t: f64, a: &mut [f64], _b: &mut [f64]| {
        a.copy_from_slice(&[0.0, -t.cos(), t.cos(), 0.0]);
    });
    let (t0, t1) = (0.2, 5.0);
    let phi = transition_matrix(&ltv, t0, t1, 2000).unwrap();
    let th = t1.sin() - t0.sin();
    let exact = DMatrix::from_row_slice(2, 2, &[th.cos(), -th.sin(), th.sin(), th.cos()]);
    let err_ltv = (&phi - &exact).amax();
    // backward: Φ(t0, t1)Φ(t1, t0) = I
    let back = transition_matrix(&ltv, t1, t0, 2000).unwrap();
    let err_inv = (back * phi - DMatrix::identity(2, 2)).amax();
    eprintln!(
        "transition matrix: LTI vs expm {err_lti:.2e}, LTV vs closed form {err_ltv:.2e}, Φ(t0,t1)Φ(t1,t0) − I {err_inv:.2e}"
    );
    assert!(err_lti < 1e-12 && err_ltv < 1e-12 && err_inv < 1e-12);
}

#[test]
fn ordered_schur_puts_the_selected_eigenvalues_first() {
    let mut rng = SplitMix64::new(17);
    for n in [3usize, 6, 10, 16] {
        let a = random_matrix(&mut rng, n, n, 1.0);
        let mut s = RealSchur::new(&a).unwrap();
        let before: Vec<(f64, f64)> = s.eigenvalues();
        let k = s.reorder(|re, _| re < 0.0).unwrap();
        let after = s.eigenvalues();
        let n_stable = before.iter().filter(|e| e.0 < 0.0).count();
        assert_eq!(k, n_stable);
        assert!(after[..k].iter().all(|e| e.0 < 0.0) && after[k..].iter().all(|e| e.0 >= 0.0));
        let recon = (&s.u * &s.t * s.u.transpose() - &a).norm() / a.norm();
        let orth = (s.u.transpose() * &s.u - DMatrix::identity(n, n)).norm();
        // quasi-triangular: nothing below the subdiagonal, no two adjacent subdiagonals
        for i in 0..n {
            for j in 0..i.saturating_sub(1) {
                assert_eq!(s.t[(i, j)], 0.0);
            }
        }
        for i in 0..n.saturating_sub(2) {
            assert!(s.t[(i + 1, i)] == 0.0 || s.t[(i + 2, i + 1)] == 0.0);
        }
        // the eigenvalues are preserved (as a multiset)
        let mut b: Vec<f64> = before.iter().map(|e| e.0 + 1e3 * e.1.abs()).collect();
        let mut c: Vec<f64> = after.iter().map(|e| e.0 + 1e3 * e.1.abs()).collect();
        b.sort_by(f64::total_cmp);
        c.sort_by(f64::total_cmp);
        let eig_err = b
            .iter()
            .zip(&c)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "ordered Schur n = {n}: {k} stable first; ‖UTUᵀ − A‖/‖A‖ = {recon:.2e}, ‖UᵀU − I‖ = {orth:.2e}, eigenvalue drift {eig_err:.2e}"
        );
        assert!(recon < 1e-13 && orth < 1e-13 && eig_err < 1e-9);
    }
}
