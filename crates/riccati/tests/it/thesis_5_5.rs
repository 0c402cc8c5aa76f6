//! §5.5 of the thesis: the 2-D time-varying environment (5.33) with ERRATA's
//! corrected (5.24), Q = I, R = 10I, X₀ = [0.5, 1.2, 0, 0],
//! X_f = [−0.5, 0.866, 0, 0], t ∈ [0, 2π].
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use crate::common::{environment_5_5, problem_5_5, rel};
use shri_riccati::nalgebra::{DMatrix, DVector};
use shri_riccati::{FnSystem, LtvSystem, SolveOptions, solve_fixed_endpoint, transition_matrix};

/// ERRATA ch. 5, "known values for §5.5 with the corrected A (D)".
const LAMBDA0: [f64; 4] = [-8.80217, -139.40772, -1.30107, -50.85129];
const MAX_FE: f64 = 3.81;
const COST: f64 = 252.0;

#[test]
fn section_5_5_matches_the_errata_values() {
    let sys = environment_5_5();
    let p = problem_5_5(1999); // 2000 points, as the bench
    let sol = p.solve(&sys).unwrap();
    let fe_inf = sol.max_control_abs();
    let fe_2 = sol.max_control_norm();
    eprintln!(
        "§5.5 (default options): λ(t0) = {:?}\n  cost = {:.9} (from co-state {:.9}), max|f_e,i| = {:.6}, max‖f_e‖₂ = {:.6}\n  \
         ‖X(tf) − Xf‖ = {:.3e}, sweep defect = {:.3e}, Ξ(t0) rcond = {:.3e}, substeps = {}, λ0 error estimate {:.1e}",
        sol.lambda0,
        sol.cost,
        sol.cost_from_costate,
        fe_inf,
        fe_2,
        sol.endpoint_error,
        sol.sweep_defect,
        sol.xi0_rcond,
        sol.substeps,
        sol.lambda0_error_estimate,
    );
    for i in 0..4 {
        let r = (sol.lambda0[i] - LAMBDA0[i]).abs() / LAMBDA0[i].abs();
        eprintln!("  λ0[{i}] relative difference to ERRATA {r:.2e}");
        assert!(r < 1e-4, "λ0[{i}] = {} vs {}", sol.lambda0[i], LAMBDA0[i]);
    }
    // ERRATA's max‖f_e‖ ≈ 3.81 is the largest |component| (the 2-norm peaks at 4.487)
    let rc = (sol.cost - COST).abs() / COST;
    let rf = (fe_inf - MAX_FE).abs() / MAX_FE;
    eprintln!("  cost vs 252.0: {rc:.2e} relative; max|f_e,i| vs 3.81: {rf:.2e} relative");
    assert!(rc < 1e-4 && rf < 1e-4);
    assert!(sol.endpoint_error < 1e-9, "{}", sol.endpoint_error);
    assert!((sol.cost - sol.cost_from_costate).abs() < 1e-8 * sol.cost);
    assert!(sol.lambda0_error_estimate < 1e-9);
    // the last output point is t_f itself, Ξ(t_f) = 0, Ψ(t_f) = X_f
    assert_eq!(sol.t.len(), 2000);
    assert_eq!(*sol.t.last().unwrap(), p.tf);
    assert!(sol.xi(1999).iter().all(|&v| v == 0.0));
    assert_eq!(sol.psi(1999), &p.xf[..]);

    // the Richardson check on the halved step measures the accuracy
    let fine =
        solve_fixed_endpoint(&sys, &p, &SolveOptions::default().with_richardson(true)).unwrap();
    let est = fine.richardson.unwrap();
    let d_lam = rel(&sol.lambda0, &fine.lambda0);
    let d_cost = (sol.cost - fine.cost).abs() / fine.cost;
    let d_u = sol
        .u
        .iter()
        .zip(&fine.u)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / fe_inf;
    eprintln!(
        "  default vs halved step: λ0 {d_lam:.2e}, cost {d_cost:.2e}, u {d_u:.2e}; Richardson estimates of the halved-step \
         solution: {est:?}"
    );
    assert!(d_lam < 1e-8 && d_cost < 1e-8 && d_u < 1e-8);

    // without the coefficient cache: the same numbers
    let nc = solve_fixed_endpoint(
        &sys,
        &p,
        &SolveOptions::default().with_coefficient_cache(false),
    )
    .unwrap();
    assert_eq!(nc, sol);
}

/// Independent check: shooting on the time-varying Hamiltonian (5.11) with
/// its transition matrix Φ_G(t_f, t₀) (8×8, RK4 on a 4× finer grid).
#[test]
fn section_5_5_agrees_with_ltv_shooting() {
    let env = environment_5_5();
    let q = DMatrix::<f64>::identity(4, 4);
    let r_inv = 0.1;
    let ham = FnSystem::new(8, 0, |t: f64, g: &mut [f64], _b: &mut [f64]| {
        let (mut a, mut b) = ([0.0; 16], [0.0; 8]);
        env.matrices(t, &mut a, &mut b);
        g.fill(0.0);
        for i in 0..4 {
            for j in 0..4 {
                g[i * 8 + j] = a[i * 4 + j];
                g[(4 + i) * 8 + 4 + j] = -a[j * 4 + i];
                g[(4 + i) * 8 + j] = -q[(i, j)];
                let w: f64 = (0..2).map(|l| b[i * 2 + l] * b[j * 2 + l]).sum::<f64>() * r_inv;
                g[i * 8 + 4 + j] = -w;
            }
        }
    });
    let p = problem_5_5(1999);
    let phi = transition_matrix(&ham, p.t0, p.tf, 16000).unwrap();
    let p11 = phi.view((0, 0), (4, 4)).clone_owned();
    let p12 = phi.view((0, 4), (4, 4)).clone_owned();
    let rhs = DVector::from_column_slice(&p.xf) - p11 * DVector::from_column_slice(&p.x0);
    let lam_shoot = p12.full_piv_lu().solve(&rhs).unwrap();
    let sol = p.solve(&env).unwrap();
    let e = rel(&sol.lambda0, lam_shoot.as_slice());
    eprintln!(
        "§5.5 λ(t0): iDRE vs LTV shooting, relative {e:.2e}; shooting λ0 = {:?}",
        lam_shoot.as_slice()
    );
    assert!(e < 1e-8);
}
