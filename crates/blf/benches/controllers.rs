//! One control step (output + state derivative, what a sampled loop calls
//! each period) of the chapter-2 and chapter-3 controllers with the
//! thesis's network sizes, on seeded inputs. Target (issue 4): ≤ 1 µs.
//!
//! Each iteration takes the next of 64 seeded measurement vectors, so that
//! `output` evaluates afresh (as at a new sample) and `derivative` reuses
//! that evaluation (same arguments), exactly as in the simulator.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use shri_blf::*;
use shri_core::rng::SplitMix64;
use shri_core::{Controller, Reference};

fn reference(n: usize, t: f64) -> Reference {
    let mut r = Reference::new(n);
    r.t = t;
    for i in 0..n {
        r.pos[i] = 0.3 * (t + i as f64).sin();
        r.vel[i] = 0.3 * (t + i as f64).cos();
        r.acc[i] = -r.pos[i];
    }
    r
}

fn bench(c: &mut Criterion) {
    let mut rng = SplitMix64::new(7);
    // chapter 2: n = 3, l = 10 nodes, Z1 ∈ ℝ⁹, Z2 ∈ ℝ¹⁵
    let cfg = TanBlfConfig::thesis_2_4(
        vec![2.0, 2.0, 1.0],
        vec![30.0; 3],
        Some(vec![30.0, 30.0, 20.0]),
    );
    let laws = [(-1.8, 0.2), (0.8, 0.2), (-0.6, 0.2)]
        .iter()
        .map(|&(e0, a_o)| BoundLaw::relaxed_from_initial_error(e0, a_o))
        .collect();
    let mut c2 =
        TanBlfController::new(cfg, Bounds::new(laws, Centre::ReferencePosition).unwrap()).unwrap();
    let xi: Vec<f64> = (0..c2.n_states()).map(|_| rng.range(-0.5, 0.5)).collect();
    let mut dxi = vec![0.0; xi.len()];
    let r = reference(3, 0.4);
    let y: Vec<f64> = (0..9)
        .map(|k| {
            if k < 3 {
                r.pos[k] + rng.range(-0.1, 0.1)
            } else {
                rng.range(-1.0, 1.0)
            }
        })
        .collect();
    let mut u = [0.0; 3];
    c.bench_function("ch2_tan_blf_step_n3_l10", |b| {
        b.iter(|| {
            c2.output(0.4, &xi, &y, &r, &mut u).unwrap();
            c2.derivative(0.4, &xi, &y, &r, &mut dxi);
            std::hint::black_box((&u, &dxi));
        })
    });
    // chapter 3: n = 2, l = 50 nodes, Z ∈ ℝ⁸
    for (name, acceleration) in [
        (
            "ch3_sec_blf_step_n2_l50_filtered",
            Acceleration::Filtered {
                time_constant: 1e-3,
            },
        ),
        (
            "ch3_sec_blf_step_n2_l50_inertia_weighted",
            Acceleration::InertiaWeighted { k_m: 2.0 },
        ),
    ] {
        let cfg = SecBlfConfig {
            acceleration,
            ..SecBlfConfig::thesis_3_6_1(1.075, 0.925)
        };
        let mut c3 = SecBlfController::<Bounds>::new(cfg)
            .unwrap()
            .with_inertia(Box::new(|_q: &[f64], m: &mut [f64]| {
                m.copy_from_slice(&[4.2, 0.7, 0.7, 0.33])
            }));
        let xi: Vec<f64> = (0..c3.n_states()).map(|_| rng.range(-0.5, 0.5)).collect();
        let mut dxi = vec![0.0; xi.len()];
        let r = reference(2, 0.4);
        let y = [
            r.pos[0] + 0.05,
            r.pos[1] - 0.05,
            r.vel[0] + 0.1,
            r.vel[1] - 0.1,
        ];
        let mut u = [0.0; 2];
        c.bench_function(name, |b| {
            b.iter(|| {
                c3.output(0.4, &xi, &y, &r, &mut u).unwrap();
                c3.derivative(0.4, &xi, &y, &r, &mut dxi);
                std::hint::black_box((&u, &dxi));
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = bench
}
criterion_main!(benches);
