//! The §5.5 fixed end-point solve (thesis (5.33) with ERRATA's corrected
//! (5.24), Q = I, R = 10I, t ∈ [0, 2π]) on 2000 output points, default
//! options. Target: ≤ 5 ms.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use shri_riccati::nalgebra::DMatrix;
use shri_riccati::{FixedEndpointProblem, FnSystem, SolveOptions, Weights, solve_fixed_endpoint};

fn environment(t: f64, a: &mut [f64], b: &mut [f64]) {
    let s = t.sin();
    let me = [[s, -5.0], [-5.0, 0.3 * s]];
    let ce = [[0.5 * s, -15.0], [-5.5, -1.5 * s]];
    let ge = [[0.5 * s, -3.5], [-3.5, -0.5 * s]];
    let det = me[0][0] * me[1][1] - me[0][1] * me[1][0];
    let mi = [
        [me[1][1] / det, -me[0][1] / det],
        [-me[1][0] / det, me[0][0] / det],
    ];
    a.fill(0.0);
    b.fill(0.0);
    a[2] = 1.0;
    a[7] = 1.0;
    for i in 0..2 {
        for j in 0..2 {
            let mg = mi[i][0] * ge[0][j] + mi[i][1] * ge[1][j];
            let mc = mi[i][0] * ce[0][j] + mi[i][1] * ce[1][j];
            a[(2 + i) * 4 + j] = -mg;
            a[(2 + i) * 4 + 2 + j] = -mc;
            b[(2 + i) * 2 + j] = -mi[i][j];
        }
    }
}

fn bench(c: &mut Criterion) {
    let sys = FnSystem::new(4, 2, environment);
    let problem = FixedEndpointProblem {
        t0: 0.0,
        tf: 2.0 * std::f64::consts::PI,
        n_steps: 1999,
        x0: vec![0.5, 1.2, 0.0, 0.0],
        xf: vec![-0.5, 0.866, 0.0, 0.0],
        weights: Weights::new(
            DMatrix::identity(4, 4),
            DMatrix::identity(2, 2) * 10.0,
            None,
        )
        .unwrap(),
    };
    let options = SolveOptions::default();
    let sol = solve_fixed_endpoint(&sys, &problem, &options).unwrap();
    eprintln!(
        "§5.5: 2000 points, {} RK4 substeps per interval, λ(t0) = {:?}, cost = {:.6}",
        sol.substeps, sol.lambda0, sol.cost
    );
    c.bench_function("section_5_5_solve_2000_points", |bch| {
        bch.iter(|| solve_fixed_endpoint(black_box(&sys), black_box(&problem), &options).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
