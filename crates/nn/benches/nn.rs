//! The control-path kernels at the thesis's sizes (§2.4: 10 nodes on
//! 9- and 15-dimensional inputs, 3 joints), with seeded inputs:
//! `basis` + `output`, the σ-modification law (2.24), and for comparison the
//! AAN law (6.19) and the impedance backpropagation (4.29).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use shri_core::rng::SplitMix64;
use shri_nn::*;

const N_OUT: usize = 3;
const N_NODES: usize = 10;

struct Case {
    net: RbfNetwork,
    z: Vec<f64>,
    w: Vec<f64>,
    err: Vec<f64>,
}

fn case(m: usize, seed: u64) -> Case {
    let mut rng = SplitMix64::new(seed);
    let net = RbfNetwork::new(m, N_NODES, &Layout::Diagonal { lo: -3.0, hi: 3.0 }, 10.0).unwrap();
    Case {
        net,
        z: (0..m).map(|_| rng.range(-3.0, 3.0)).collect(),
        w: (0..N_NODES * N_OUT).map(|_| rng.range(-1.0, 1.0)).collect(),
        err: (0..N_OUT).map(|_| rng.range(-0.1, 0.1)).collect(),
    }
}

fn bench(c: &mut Criterion) {
    for m in [9, 15] {
        let Case { net, z, w, err } = case(m, 2026 + m as u64);
        let (mut h, mut y, mut dw) = (
            vec![0.0; N_NODES],
            vec![0.0; N_OUT],
            vec![0.0; N_NODES * N_OUT],
        );
        c.bench_function(&format!("basis+output {N_NODES}x{m}x{N_OUT}"), |b| {
            b.iter(|| {
                net.basis(black_box(&z), &mut h);
                net.output(black_box(&w), &h, &mut y);
                black_box(&y);
            })
        });
        c.bench_function(&format!("basis {N_NODES}x{m}"), |b| {
            b.iter(|| {
                net.basis(black_box(&z), &mut h);
                black_box(&h);
            })
        });
        net.basis(&z, &mut h);
        let (gamma, sigma) = ([100.0; N_OUT], [0.05; N_OUT]);
        c.bench_function(&format!("sigma_modification {N_NODES}x{m}x{N_OUT}"), |b| {
            b.iter(|| {
                sigma_modification(
                    &gamma,
                    &sigma,
                    black_box(&err),
                    black_box(&h),
                    black_box(&w),
                    &mut dw,
                );
                black_box(&dw);
            })
        });
        let aan = AanGains::new(10.0, 100.0, 0.01).unwrap();
        c.bench_function(&format!("assist_as_needed {N_NODES}x{m}x{N_OUT}"), |b| {
            b.iter(|| {
                assist_as_needed(
                    &aan,
                    0.5,
                    black_box(&err),
                    black_box(&h),
                    black_box(&w),
                    &mut dw,
                );
                black_box(&dw);
            })
        });
        let imp = ImpedanceGains::new(vec![0.45; N_OUT], 1.0, 5.0, 0.1).unwrap();
        let w_pos: Vec<f64> = w.iter().map(|v| v.abs() + 0.5).collect();
        c.bench_function(&format!("impedance_backprop {N_NODES}x{m}x{N_OUT}"), |b| {
            b.iter(|| {
                impedance_backprop(
                    &imp,
                    black_box(&err),
                    black_box(&err),
                    black_box(&err),
                    black_box(&h),
                    black_box(&w_pos),
                    &mut dw,
                );
                black_box(&dw);
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
