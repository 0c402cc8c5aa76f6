//! General Q, R, S on random controllable LTI systems (n ≤ 8): the iDRE
//! agrees with shooting on the Hamiltonian (5.11) through the matrix
//! exponential of G, in λ(t₀), the cost and the trajectories.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use crate::common::{
    controllable_pair, hamiltonian, random_vec, random_weights, rel, shooting_lambda0,
};
use shri_core::rng::SplitMix64;
use shri_riccati::nalgebra::DVector;
use shri_riccati::{FixedEndpointProblem, Lti, SolveOptions, expm, solve_fixed_endpoint};

#[test]
fn idre_agrees_with_hamiltonian_shooting() {
    let mut rng = SplitMix64::new(7);
    let mut worst = [0.0f64; 5];
    let mut rejected = 0;
    for case in 0..24usize {
        let n = 1 + case % 8;
        let m = (1 + (case / 8) % 3).min(n).max(n.div_ceil(3));
        let rank = 1 + case % (n + m);
        let with_s = case % 2 == 1;
        let (t0, tf) = (-0.5, 1.5);
        let (a, b, gram_rcond, rej) = controllable_pair(&mut rng, n, m, tf - t0, 1e-6);
        rejected += rej;
        let weights = random_weights(&mut rng, n, m, rank, with_s);
        let x0 = random_vec(&mut rng, n);
        let xf = random_vec(&mut rng, n);
        let sys = Lti::new(a.clone(), b.clone()).unwrap();
        let g = hamiltonian(&a, &b, &weights);
        let p = FixedEndpointProblem {
            t0,
            tf,
            n_steps: 300,
            x0: x0.clone(),
            xf: xf.clone(),
            weights: weights.clone(),
        };
        let sol = solve_fixed_endpoint(&sys, &p, &SolveOptions::default()).unwrap();

        let lam0 = shooting_lambda0(&g, tf - t0, &x0, &xf);
        let e_lam = rel(&sol.lambda0, lam0.as_slice());
        // trajectories at every 10th output point: Y(t) = e^{G(t−t₀)}Y₀
        let y0 = DVector::from_iterator(2 * n, x0.iter().copied().chain(lam0.iter().copied()));
        let (mut dx, mut xmax, mut du, mut umax, mut dl, mut lmax) =
            (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut y_end = y0.clone();
        for k in (0..sol.n_points()).step_by(10).chain([sol.n_points() - 1]) {
            let y = expm(&(&g * (sol.t[k] - t0))).unwrap() * &y0;
            let x = y.rows(0, n).clone_owned();
            let l = y.rows(n, n).clone_owned();
            let u = -weights.r_inv() * (weights.s().transpose() * &x + b.transpose() * &l);
            for i in 0..n {
                dx = dx.max((sol.x(k)[i] - x[i]).abs());
                xmax = xmax.max(x[i].abs());
                dl = dl.max((sol.lambda(k)[i] - l[i]).abs());
                lmax = lmax.max(l[i].abs());
            }
            for i in 0..m {
                du = du.max((sol.u(k)[i] - u[i]).abs());
                umax = umax.max(u[i].abs());
            }
            y_end = y;
        }
        // exact cost at the optimum: ½(λ(t₀)ᵀX₀ − λ(t_f)ᵀX_f)
        let lf = y_end.rows(n, n).clone_owned();
        let cost_ref = 0.5
            * (lam0.dot(&DVector::from_column_slice(&x0))
                - lf.dot(&DVector::from_column_slice(&xf)));
        let e_cost = (sol.cost - cost_ref).abs() / cost_ref.abs();
        let scale = 1f64.max(DVector::from_column_slice(&xf).norm());
        let e_end = sol.endpoint_error / scale;
        let errs = [e_lam, e_cost, dx / xmax, du / umax, e_end];
        eprintln!(
            "case {case}: n = {n}, m = {m}, rank [[Q,S],[Sᵀ,R−½I]] = {rank}, S: {with_s}: λ0 {:.2e}, cost {:.2e}, x {:.2e}, u {:.2e}, \
             λ {:.2e}, end point {:.2e}; rcond Gramian {gram_rcond:.1e}, Ξ(t0) {:.1e}; substeps {}, λ0 estimate {:.1e}",
            e_lam,
            e_cost,
            dx / xmax,
            du / umax,
            dl / lmax,
            e_end,
            sol.xi0_rcond,
            sol.substeps,
            sol.lambda0_error_estimate
        );
        for (w, e) in worst.iter_mut().zip(errs) {
            *w = w.max(e);
        }
        assert!(errs.iter().all(|&e| e <= 1e-8), "case {case}: {errs:?}");
        assert!(dl / lmax <= 1e-8);
    }
    eprintln!("{rejected} random pairs rejected for a reachability Gramian rcond < 1e-6");
    eprintln!(
        "worst over 24 cases: λ0 {:.2e}, cost {:.2e}, x {:.2e}, u {:.2e}, end point {:.2e}",
        worst[0], worst[1], worst[2], worst[3], worst[4]
    );
}

/// Near-uncontrollable pairs (single input, n = 4–6, short horizon) lose
/// digits in proportion to 1/rcond of Ξ(t₀), like any method: measured, and
/// bounded loosely.
#[test]
fn ill_conditioned_pairs_degrade_gracefully() {
    let mut rng = SplitMix64::new(99);
    for (n, t) in [(4usize, 1.0), (5, 1.0), (6, 1.5)] {
        let (a, b, gram_rcond, _) = controllable_pair(&mut rng, n, 1, t, 1e-12);
        let weights = random_weights(&mut rng, n, 1, n + 1, false);
        let x0 = random_vec(&mut rng, n);
        let xf = random_vec(&mut rng, n);
        let g = hamiltonian(&a, &b, &weights);
        let p = FixedEndpointProblem {
            t0: 0.0,
            tf: t,
            n_steps: 200,
            x0: x0.clone(),
            xf: xf.clone(),
            weights,
        };
        match solve_fixed_endpoint(&Lti::new(a, b).unwrap(), &p, &SolveOptions::default()) {
            Ok(sol) => {
                let lam0 = shooting_lambda0(&g, t, &x0, &xf);
                let e_lam = rel(&sol.lambda0, lam0.as_slice());
                let scale = 1f64.max(DVector::from_column_slice(&xf).norm());
                eprintln!(
                    "ill-conditioned n = {n}, m = 1, T = {t}: Gramian rcond {gram_rcond:.1e}, Ξ(t0) rcond {:.1e}: \
                     λ0 vs shooting {e_lam:.2e}, end point {:.2e}, substeps {}, λ0 estimate {:.1e}",
                    sol.xi0_rcond,
                    sol.endpoint_error / scale,
                    sol.substeps,
                    sol.lambda0_error_estimate
                );
                // digits lost ∝ 1/rcond: within 1e-14/rcond
                assert!(e_lam < 1e-14 / sol.xi0_rcond);
                assert!(sol.endpoint_error / scale < 1e-14 / sol.xi0_rcond);
            }
            Err(e) => eprintln!("ill-conditioned n = {n}: refused: {e}"),
        }
    }
}
