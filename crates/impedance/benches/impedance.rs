//! One control step (output + state derivative, what a sampled loop calls
//! each period) of the chapter-4 controller with §4.4's sizes (n = 2 task
//! coordinates, two networks of 20 nodes on Z₁ ∈ ℝ¹², Z₂ ∈ ℝ¹⁰), with the
//! adaptive and the fixed impedance, on 64 seeded measurement vectors.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use shri_core::rng::SplitMix64;
use shri_core::{Controller, Reference};
use shri_impedance::*;

fn bench(c: &mut Criterion) {
    let mut rng = SplitMix64::new(11);
    let mut r = Reference::new(2);
    r.pos.copy_from_slice(&[1.5, 1.0]);
    r.vel.copy_from_slice(&[0.0, 0.5]);
    r.acc.copy_from_slice(&[-0.5, 0.0]);
    let ys: Vec<[f64; 6]> = (0..64)
        .map(|_| {
            [
                1.5 + rng.range(-0.1, 0.1),
                1.0 + rng.range(-0.1, 0.1),
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
                rng.range(-3.0, 3.0),
                rng.range(-3.0, 3.0),
            ]
        })
        .collect();
    let adaptive = ImpedanceConfig::thesis_4_4(Some(0.8), 0.5);
    let mut fixed = adaptive.clone();
    fixed.impedance = ImpedanceLaw::Fixed {
        b: vec![36.0, 36.0],
        k: vec![324.0, 324.0],
    };
    for (name, cfg) in [
        ("ch4_impedance_step_adaptive", adaptive),
        ("ch4_impedance_step_fixed", fixed),
    ] {
        let mut ctrl = ImpedanceController::new(cfg).unwrap();
        let mut xi = ctrl
            .initial_state(&ys[0], &r, &[0.0, 0.0], &[0.0, 0.0])
            .unwrap();
        for v in &mut xi {
            *v += rng.range(-0.01, 0.01);
        }
        let mut dxi = vec![0.0; xi.len()];
        let mut u = [0.0; 2];
        let mut k = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                let y = &ys[k % ys.len()];
                k += 1;
                ctrl.output(0.4, &xi, y, &r, &mut u).unwrap();
                ctrl.derivative(0.4, &xi, y, &r, &mut dxi);
                std::hint::black_box((&u, &dxi));
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
