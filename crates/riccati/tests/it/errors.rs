//! Bad problems give typed errors naming the field — never NaN, never a
//! panic. One test per error.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use proptest::prelude::*;
use shri_riccati::nalgebra::DMatrix;
use shri_riccati::{
    DreProblem, Error, FixedEndpointProblem, FnSystem, Lti, SolveOptions, Weights, care, expm,
    lyapunov, solve_dre, solve_fixed_endpoint,
};

fn double_integrator() -> Lti {
    Lti::new(
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]),
        DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
    )
    .unwrap()
}

fn weights() -> Weights {
    Weights::new(DMatrix::identity(2, 2), DMatrix::identity(1, 1), None).unwrap()
}

fn problem() -> FixedEndpointProblem {
    FixedEndpointProblem {
        t0: 0.0,
        tf: 1.0,
        n_steps: 50,
        x0: vec![1.0, 0.0],
        xf: vec![0.0, 0.0],
        weights: weights(),
    }
}

fn solve(sys: &Lti, p: &FixedEndpointProblem) -> Result<(), Error> {
    solve_fixed_endpoint(sys, p, &SolveOptions::default()).map(|_| ())
}

fn report(what: &str, e: &Error) {
    eprintln!("{what}: {e}");
}

#[test]
fn non_square_q() {
    let e = Weights::new(DMatrix::zeros(2, 3), DMatrix::identity(1, 1), None).unwrap_err();
    report("non-square Q", &e);
    assert_eq!(
        e,
        Error::NotSquare {
            field: "Q",
            rows: 2,
            cols: 3
        }
    );
}

#[test]
fn q_of_the_wrong_size() {
    let mut p = problem();
    p.weights = Weights::new(DMatrix::identity(3, 3), DMatrix::identity(1, 1), None).unwrap();
    let e = solve(&double_integrator(), &p).unwrap_err();
    report("Q 3×3 for n = 2", &e);
    assert!(matches!(
        e,
        Error::Shape {
            field: "Q",
            rows: 3,
            expected_rows: 2,
            ..
        }
    ));
}

#[test]
fn r_of_the_wrong_size() {
    let mut p = problem();
    p.weights = Weights::new(DMatrix::identity(2, 2), DMatrix::identity(2, 2), None).unwrap();
    let e = solve(&double_integrator(), &p).unwrap_err();
    report("R 2×2 for m = 1", &e);
    assert!(matches!(e, Error::Shape { field: "R", .. }));
}

#[test]
fn s_of_the_wrong_size() {
    let e = Weights::new(
        DMatrix::identity(2, 2),
        DMatrix::identity(1, 1),
        Some(DMatrix::zeros(1, 2)),
    )
    .unwrap_err();
    report("S 1×2 for n = 2, m = 1", &e);
    assert_eq!(
        e,
        Error::Shape {
            field: "S",
            rows: 1,
            cols: 2,
            expected_rows: 2,
            expected_cols: 1
        }
    );
}

#[test]
fn b_of_the_wrong_size() {
    let e = Lti::new(DMatrix::identity(2, 2), DMatrix::zeros(3, 1)).unwrap_err();
    report("B 3×1 for n = 2", &e);
    assert!(matches!(
        e,
        Error::Shape {
            field: "B",
            rows: 3,
            expected_rows: 2,
            ..
        }
    ));
    let e = Lti::new(DMatrix::zeros(2, 3), DMatrix::zeros(2, 1)).unwrap_err();
    assert!(matches!(e, Error::NotSquare { field: "A", .. }));
    let e = Lti::new(DMatrix::identity(2, 2), DMatrix::zeros(2, 0)).unwrap_err();
    assert_eq!(e, Error::Empty { field: "B" });
}

#[test]
fn x0_of_the_wrong_length() {
    let mut p = problem();
    p.x0 = vec![1.0];
    let e = solve(&double_integrator(), &p).unwrap_err();
    report("x0 of length 1", &e);
    assert_eq!(
        e,
        Error::Length {
            field: "x0",
            expected: 2,
            actual: 1
        }
    );
    let mut p = problem();
    p.xf = vec![0.0; 3];
    assert!(matches!(
        solve(&double_integrator(), &p).unwrap_err(),
        Error::Length { field: "xf", .. }
    ));
}

#[test]
fn r_not_positive_definite() {
    for r in [
        DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]),
        DMatrix::zeros(2, 2),
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1e-3]),
    ] {
        let e = Weights::new(DMatrix::identity(2, 2), r, None).unwrap_err();
        report("R not positive definite", &e);
        assert!(matches!(e, Error::NotPositiveDefinite { field: "R", .. }));
    }
}

#[test]
fn weight_block_not_positive_semidefinite() {
    // Q = I, R = I, S = 2I: Q − SR⁻¹Sᵀ = −3I
    let e = Weights::new(
        DMatrix::identity(2, 2),
        DMatrix::identity(2, 2),
        Some(DMatrix::identity(2, 2) * 2.0),
    )
    .unwrap_err();
    report("[[Q, S], [Sᵀ, R]] indefinite", &e);
    assert!(matches!(
        e,
        Error::NotPositiveSemidefinite {
            field: "[[Q, S], [Sᵀ, R]]",
            ..
        }
    ));
    // and Q itself indefinite
    let e = Weights::new(-DMatrix::identity(2, 2), DMatrix::identity(1, 1), None).unwrap_err();
    assert!(matches!(e, Error::NotPositiveSemidefinite { .. }));
}

#[test]
fn q_not_symmetric() {
    let e = Weights::new(
        DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]),
        DMatrix::identity(1, 1),
        None,
    )
    .unwrap_err();
    report("Q not symmetric", &e);
    assert!(matches!(
        e,
        Error::NotSymmetric {
            field: "Q",
            row: 0,
            col: 1,
            ..
        }
    ));
}

#[test]
fn uncontrollable_pair_is_unreachable() {
    // ẋ₂ = 2x₂ is untouched by u: Ξ(t₀) is singular
    let sys = Lti::new(
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.0]),
        DMatrix::from_row_slice(2, 1, &[1.0, 0.0]),
    )
    .unwrap();
    let e = solve(&sys, &problem()).unwrap_err();
    report("uncontrollable (A, B)", &e);
    assert!(matches!(e, Error::Unreachable { .. }));
    // the same after a change of coordinates (no structural zeros)
    let t = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, -1.0, 3.0]);
    let ti = t.clone().try_inverse().unwrap();
    let a = &t * DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.0]) * &ti;
    let b = &t * DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
    let e = solve(&Lti::new(a, b).unwrap(), &problem()).unwrap_err();
    report("uncontrollable (A, B), rotated", &e);
    assert!(matches!(e, Error::Unreachable { .. }));
}

#[test]
fn empty_or_reversed_horizon() {
    for (t0, tf) in [(1.0, 1.0), (2.0, 1.0)] {
        let mut p = problem();
        (p.t0, p.tf) = (t0, tf);
        let e = solve(&double_integrator(), &p).unwrap_err();
        report("tf ≤ t0", &e);
        assert_eq!(e, Error::Horizon { t0, tf });
    }
}

#[test]
fn zero_steps() {
    let mut p = problem();
    p.n_steps = 0;
    let e = solve(&double_integrator(), &p).unwrap_err();
    report("n_steps = 0", &e);
    assert_eq!(e, Error::Zero { field: "n_steps" });
    let e = solve_fixed_endpoint(
        &double_integrator(),
        &problem(),
        &SolveOptions::default().with_substeps(0),
    )
    .unwrap_err();
    assert_eq!(e, Error::Zero { field: "substeps" });
}

#[test]
fn non_finite_inputs() {
    let mut p = problem();
    p.x0[1] = f64::NAN;
    let e = solve(&double_integrator(), &p).unwrap_err();
    report("x0 NaN", &e);
    assert!(matches!(&e, Error::NonFinite { field: "x0", location, .. } if location == "[1]"));
    let mut p = problem();
    p.tf = f64::INFINITY;
    assert!(matches!(
        solve(&double_integrator(), &p).unwrap_err(),
        Error::NonFinite { field: "tf", .. }
    ));
    let e = Lti::new(
        DMatrix::from_row_slice(2, 2, &[0.0, f64::INFINITY, 0.0, 0.0]),
        DMatrix::zeros(2, 1),
    )
    .unwrap_err();
    report("A inf", &e);
    assert!(matches!(&e, Error::NonFinite { field: "A", location, .. } if location == "[0][1]"));
    let e = Weights::new(
        DMatrix::identity(2, 2) * f64::NAN,
        DMatrix::identity(1, 1),
        None,
    )
    .unwrap_err();
    assert!(matches!(e, Error::NonFinite { field: "Q", .. }));
}

#[test]
fn system_returning_nan() {
    let sys = FnSystem::new(2, 1, |t: f64, a: &mut [f64], b: &mut [f64]| {
        a.copy_from_slice(&[0.0, 1.0, 0.0, if t > 0.5 { f64::NAN } else { 0.0 }]);
        b.copy_from_slice(&[0.0, 1.0]);
    });
    let e = solve_fixed_endpoint(&sys, &problem(), &SolveOptions::default()).unwrap_err();
    report("A(t) NaN for t > 0.5", &e);
    assert!(matches!(e, Error::SystemNonFinite { matrix: "A", row: 1, col: 1, t, .. } if t > 0.5));
}

#[test]
fn bad_options() {
    let e = solve_fixed_endpoint(
        &double_integrator(),
        &problem(),
        &SolveOptions::default().with_step_scale(-1.0),
    )
    .unwrap_err();
    report("step_scale = −1", &e);
    assert!(matches!(
        e,
        Error::Invalid {
            field: "step_scale",
            ..
        }
    ));
    let e = solve_fixed_endpoint(
        &double_integrator(),
        &problem(),
        &SolveOptions::default().with_tolerance(0.0),
    )
    .unwrap_err();
    assert!(matches!(
        e,
        Error::Invalid {
            field: "tolerance",
            ..
        }
    ));
}

#[test]
fn too_large_or_too_stiff() {
    let mut p = problem();
    p.n_steps = 100_000_000;
    let e = solve(&double_integrator(), &p).unwrap_err();
    report("n_steps = 1e8", &e);
    assert!(matches!(
        e,
        Error::TooLarge {
            field: "n_steps",
            ..
        }
    ));
    let stiff = Lti::new(
        DMatrix::from_element(1, 1, -1e9),
        DMatrix::from_element(1, 1, 1.0),
    )
    .unwrap();
    let p = FixedEndpointProblem {
        t0: 0.0,
        tf: 1.0,
        n_steps: 10,
        x0: vec![1.0],
        xf: vec![0.0],
        weights: Weights::new(DMatrix::identity(1, 1), DMatrix::identity(1, 1), None).unwrap(),
    };
    let e = solve(&stiff, &p).unwrap_err();
    report("ẋ = −1e9 x + u on [0, 1]", &e);
    assert!(matches!(e, Error::Stiff { .. }));
    // with a fixed (far too coarse) step the integration overflows instead
    let big = Lti::new(
        DMatrix::from_element(1, 1, 1e200),
        DMatrix::from_element(1, 1, 1.0),
    )
    .unwrap();
    let e = solve_fixed_endpoint(&big, &p, &SolveOptions::default().with_substeps(1)).unwrap_err();
    report("ẋ = 1e200 x + u, one substep", &e);
    assert!(matches!(
        e,
        Error::Diverged { .. } | Error::Unreachable { .. }
    ));
}

#[test]
fn care_without_a_stabilising_solution() {
    // an unstable mode the input cannot reach
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.0]);
    let b = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
    let w = weights();
    let e = care(&a, &b, &w).unwrap_err();
    report("CARE, unstabilisable", &e);
    assert!(matches!(e, Error::NoStabilizingSolution { .. }));
    // undamped oscillator unseen by Q = 0: Hamiltonian eigenvalues ±i
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let w0 = Weights::new(DMatrix::zeros(2, 2), DMatrix::identity(1, 1), None).unwrap();
    let e = care(&a, &b, &w0).unwrap_err();
    report("CARE, eigenvalues on the imaginary axis", &e);
    assert!(matches!(e, Error::NoStabilizingSolution { .. }));
}

#[test]
fn singular_lyapunov() {
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    let e = lyapunov(&a, &DMatrix::identity(2, 2)).unwrap_err();
    report("Lyapunov, λ₁ + λ₂ = 0", &e);
    assert!(matches!(e, Error::SingularLyapunov { .. }));
    let e = lyapunov(&DMatrix::identity(2, 2), &DMatrix::identity(3, 3)).unwrap_err();
    assert!(matches!(e, Error::Shape { field: "Q", .. }));
}

#[test]
fn expm_refuses_bad_matrices() {
    assert!(matches!(
        expm(&DMatrix::zeros(2, 3)).unwrap_err(),
        Error::NotSquare { field: "A", .. }
    ));
    let e = expm(&DMatrix::from_element(1, 1, f64::NAN)).unwrap_err();
    assert!(matches!(e, Error::NonFinite { field: "A", .. }));
    let e = expm(&DMatrix::from_element(1, 1, 1e6)).unwrap_err();
    report("expm(1e6)", &e);
    assert_eq!(e, Error::Overflow { what: "expm" });
}

#[test]
fn dre_terminal_weight_must_be_psd() {
    let p = DreProblem {
        t0: 0.0,
        tf: 1.0,
        n_steps: 10,
        weights: weights(),
        terminal: -DMatrix::identity(2, 2),
    };
    let e = solve_dre(&double_integrator(), &p, &SolveOptions::default()).unwrap_err();
    report("DRE, F = −I", &e);
    assert!(matches!(
        e,
        Error::NotPositiveSemidefinite { field: "F", .. }
    ));
}

/// An entry: usually moderate, sometimes 0, NaN, ±∞ or huge.
fn entry() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -3.0..3.0f64,
        1 => Just(0.0),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e300),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, failure_persistence: None, ..ProptestConfig::default() })]

    /// Whatever the input: an error, or a solution with every number finite.
    #[test]
    fn never_nan_never_panic(
        n in 1usize..4,
        m in 1usize..3,
        vals in proptest::collection::vec(entry(), 64),
        t0 in -2.0..2.0f64,
        len in -0.5..3.0f64,
        n_steps in 0usize..40,
    ) {
        let mut it = vals.into_iter().cycle();
        let mut take = |k: usize| -> Vec<f64> { (0..k).map(|_| it.next().unwrap_or(0.0)).collect() };
        let a = DMatrix::from_row_slice(n, n, &take(n * n));
        let b = DMatrix::from_row_slice(n, m, &take(n * m));
        let cq = DMatrix::from_row_slice(n, n, &take(n * n));
        let q = &cq * cq.transpose();
        let cr = DMatrix::from_row_slice(m, m, &take(m * m));
        let r = &cr * cr.transpose() + DMatrix::identity(m, m) * 0.1;
        let x0 = take(n);
        let xf = take(n);
        let Ok(sys) = Lti::new(a, b) else { return Ok(()); };
        let Ok(weights) = Weights::new(q, r, None) else { return Ok(()); };
        let p = FixedEndpointProblem { t0, tf: t0 + len, n_steps, x0, xf, weights };
        if let Ok(sol) = solve_fixed_endpoint(&sys, &p, &SolveOptions::default()) {
            prop_assert!(sol.x.iter().chain(&sol.u).chain(&sol.lambda).chain(&sol.lambda0).all(|v| v.is_finite()));
            prop_assert!(sol.cost.is_finite() && sol.endpoint_error.is_finite());
        }
    }
}
