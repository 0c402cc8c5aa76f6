//! One control step (output + state derivative, what a sampled loop calls
//! each period) of the chapter-6 controller with the §6.6 sizes (2 joints,
//! 30 nodes on `Z ∈ ℝ⁴`), both weight laws, on seeded inputs.
//!
//! Each iteration takes the next of 64 seeded (measurement, weights)
//! pairs, so every step evaluates afresh, as at a new sample.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use shri_aan::{AanConfig, AanController, WeightLaw};
use shri_core::rng::SplitMix64;
use shri_core::{Controller, Reference};
use shri_dynamics::{Model, robots};
use shri_nn::{CentreLayout, NetworkConfig};

fn bench(c: &mut Criterion) {
    let model = Model::from_urdf_str(robots::TWO_LINK_CH6).unwrap();
    let network = NetworkConfig {
        n_nodes: 30,
        width: 1.0,
        layout: CentreLayout::Diagonal { lo: -1.0, hi: 1.0 },
    };
    for (name, law) in [
        (
            "ch6_aan_step_n2_l30_assist_as_needed",
            WeightLaw::AssistAsNeeded {
                gamma: 10.0,
                iota: 100.0,
                sigma: 1e-3,
            },
        ),
        (
            "ch6_aan_step_n2_l30_plain",
            WeightLaw::Plain {
                gamma: 10.0,
                sigma: 1e-3,
            },
        ),
    ] {
        let cfg = AanConfig::with_scalar_gains(2, 3.0, 50.0, law, network.clone());
        let mut ctrl = AanController::new(model.clone(), cfg).unwrap();
        let mut rng = SplitMix64::new(7);
        let n_xi = ctrl.n_states();
        let inputs: Vec<(Vec<f64>, Vec<f64>, Reference)> = (0..64)
            .map(|_| {
                let t = rng.range(0.0, 20.0);
                let mut r = Reference::new(2);
                r.t = t;
                for i in 0..2 {
                    r.pos[i] = t.sin();
                    r.vel[i] = t.cos();
                    r.acc[i] = -t.sin();
                }
                let y = vec![
                    r.pos[0] + rng.range(-0.2, 0.2),
                    r.pos[1] + rng.range(-0.2, 0.2),
                    r.vel[0] + rng.range(-0.5, 0.5),
                    r.vel[1] + rng.range(-0.5, 0.5),
                ];
                let xi: Vec<f64> = (0..n_xi).map(|_| rng.range(-1.0, 1.0)).collect();
                (y, xi, r)
            })
            .collect();
        let (mut u, mut dxi) = ([0.0; 2], vec![0.0; n_xi]);
        let mut k = 0usize;
        c.bench_function(name, |b| {
            b.iter(|| {
                let (y, xi, r) = &inputs[k & 63];
                k = k.wrapping_add(1);
                ctrl.output(r.t, xi, y, r, &mut u).unwrap();
                ctrl.derivative(r.t, xi, y, r, &mut dxi);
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
