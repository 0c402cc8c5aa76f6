//! Q = 0, S = 0 on LTI systems: the iDRE's control is the minimum-energy
//! control of the reachability Gramian,
//! `u(t) = R⁻¹Bᵀe^{Aᵀ(t_f−t)}W⁻¹(X_f − e^{A(t_f−t₀)}X₀)`,
//! `W = ∫₀^T e^{As}BR⁻¹Bᵀe^{Aᵀs} ds` (Van Loan), and `Ξ(t₀) = e^{−AT}We^{−AᵀT}`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use crate::common::{controllable_pair, random_matrix, random_vec};
use shri_core::rng::SplitMix64;
use shri_riccati::nalgebra::{DMatrix, DVector};
use shri_riccati::{
    FixedEndpointProblem, Lti, SolveOptions, Weights, expm, reachability_gramian,
    reachability_gramian_lti, solve_fixed_endpoint,
};

#[test]
fn control_is_the_minimum_energy_control() {
    let mut rng = SplitMix64::new(2024);
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    let mut rejected = 0;
    for case in 0..16usize {
        let n = 1 + case % 8;
        let m = (1 + case % 3).min(n).max(n.div_ceil(3));
        let (t0, tf) = (0.3, 0.3 + 1.0 + rng.uniform());
        let (a, b, _, rej) = controllable_pair(&mut rng, n, m, tf - t0, 1e-6);
        rejected += rej;
        let l = random_matrix(&mut rng, m, m, 0.5);
        let r = &l * l.transpose() + DMatrix::identity(m, m);
        let x0 = random_vec(&mut rng, n);
        let xf = random_vec(&mut rng, n);
        let sys = Lti::new(a.clone(), b.clone()).unwrap();
        let weights = Weights::new(DMatrix::zeros(n, n), r.clone(), None).unwrap();
        let p = FixedEndpointProblem {
            t0,
            tf,
            n_steps: 400,
            x0: x0.clone(),
            xf: xf.clone(),
            weights,
        };
        let sol = solve_fixed_endpoint(&sys, &p, &SolveOptions::default()).unwrap();

        // reference
        let big_t = tf - t0;
        let r_inv = r.clone().cholesky().unwrap().inverse();
        let lt_inv = r
            .clone()
            .cholesky()
            .unwrap()
            .l()
            .try_inverse()
            .unwrap()
            .transpose(); // L⁻ᵀ
        let w = reachability_gramian_lti(&a, &(&b * &lt_inv), big_t).unwrap();
        let w_ode = reachability_gramian(
            &Lti::new(a.clone(), &b * &lt_inv).unwrap(),
            0.0,
            big_t,
            4000,
        )
        .unwrap();
        let gram_diff = (&w - &w_ode).norm() / w.norm();
        let eat = expm(&(&a * big_t)).unwrap();
        let target = DVector::from_column_slice(&xf) - &eat * DVector::from_column_slice(&x0);
        let nu = w.clone().lu().solve(&target).unwrap();
        let (mut du, mut umax) = (0.0f64, 0.0f64);
        for k in 0..sol.n_points() {
            let t = sol.t[k];
            let u_ref = &r_inv * b.transpose() * expm(&(a.transpose() * (tf - t))).unwrap() * &nu;
            for i in 0..m {
                du = du.max((sol.u(k)[i] - u_ref[i]).abs());
                umax = umax.max(u_ref[i].abs());
            }
        }
        let u_err = du / umax;
        // Ξ(t₀) = e^{−AT} W e^{−AᵀT}
        let emt = expm(&(&a * -big_t)).unwrap();
        let xi_ref = &emt * &w * emt.transpose();
        let xi0 = DMatrix::from_row_slice(n, n, sol.xi(0));
        let xi_err = (&xi0 - &xi_ref).norm() / xi_ref.norm();
        let scale = 1f64.max(DVector::from_column_slice(&xf).norm());
        eprintln!(
            "case {case}: n = {n}, m = {m}, T = {big_t:.3}: u rel err {u_err:.2e}, Ξ(t0) rel err {xi_err:.2e}, \
             ‖X(tf) − Xf‖/scale {:.2e}, Gramian ODE vs Van Loan {gram_diff:.2e}, substeps {}, rcond {:.1e}",
            sol.endpoint_error / scale,
            sol.substeps,
            sol.xi0_rcond
        );
        assert!(u_err <= 1e-8, "case {case}: {u_err}");
        assert!(xi_err <= 1e-8, "case {case}: {xi_err}");
        assert!(sol.endpoint_error / scale <= 1e-8);
        assert!(gram_diff <= 1e-10);
        worst = (
            worst.0.max(u_err),
            worst.1.max(xi_err),
            worst.2.max(sol.endpoint_error / scale),
        );
    }
    eprintln!("{rejected} random pairs rejected for a reachability Gramian rcond < 1e-6");
    eprintln!(
        "worst: u {:.2e}, Ξ(t0) {:.2e}, end point {:.2e}",
        worst.0, worst.1, worst.2
    );
}
