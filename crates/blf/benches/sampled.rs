//! One step of the sampled-data safety filter for 3 joints with position
//! bounds that move (as (2.45)), on 64 seeded states near their bounds so
//! that the clamp is active in most of them. Targets (issue 16): ≤ 1 µs
//! given `M(q)` and the bias forces (`filter_torque`, which also factors
//! `M`), and the acceleration path alone; ≤ 2 µs with `M(q)` (CRBA) and
//! `h(q, q̇)` (RNEA) evaluated on the §2.4 RRP arm's model in the step
//! (`safety_filter_with_model_rrp`, what `shri_cases::safety::Filtered`
//! does each sample); behind DC motors, given `M` and `h`, without and
//! with the time-delay estimates (`motor_filter_voltage_estimated_n3`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use shri_blf::{JointBounds, PositionBound, SafetyConfig, SafetyFilter};
use shri_core::rng::SplitMix64;

struct Sample {
    q: [f64; 3],
    qd: [f64; 3],
    bounds: [JointBounds; 3],
    tau: [f64; 3],
}

fn bench(c: &mut Criterion) {
    let mut rng = SplitMix64::new(16);
    let mut f = SafetyFilter::new(SafetyConfig {
        period: 1e-3,
        authority: vec![40.0; 3],
        relative_margin: 0.25,
        absolute_margin: vec![0.5; 3],
        bound_accel_max: vec![1.0; 3],
        torque_limits: vec![(-200.0, 200.0); 3],
    })
    .unwrap();
    let samples: Vec<Sample> = (0..64)
        .map(|_| {
            let mut s = Sample {
                q: [0.0; 3],
                qd: [0.0; 3],
                bounds: [JointBounds::default(); 3],
                tau: [0.0; 3],
            };
            for i in 0..3 {
                let (lo, hi) = (rng.range(-1.0, -0.5), rng.range(0.5, 1.0));
                s.q[i] = rng.range(0.3, 0.49);
                s.qd[i] = rng.range(0.0, 3.0);
                s.bounds[i].position = Some(PositionBound {
                    lower: lo,
                    upper: hi,
                    d_lower: rng.range(-0.3, 0.3),
                    d_upper: rng.range(-0.3, 0.3),
                    accel_bound: 1.0,
                });
                s.tau[i] = rng.range(-100.0, 100.0);
            }
            s
        })
        .collect();
    let m = [2.0, 0.3, 0.1, 0.3, 1.5, 0.2, 0.1, 0.2, 0.8];
    let h = [1.0, -3.0, 0.5];
    let mut k = 0;
    let mut tau = [0.0; 3];
    c.bench_function("safety_filter_torque_n3", |b| {
        b.iter(|| {
            let s = &samples[k % samples.len()];
            k += 1;
            let st = f
                .filter_torque(&s.q, &s.qd, &s.bounds, &m, &h, &s.tau, &mut tau)
                .unwrap();
            std::hint::black_box((st, &tau));
        })
    });
    let mut a = [0.0; 3];
    c.bench_function("safety_filter_acceleration_n3", |b| {
        b.iter(|| {
            let s = &samples[k % samples.len()];
            k += 1;
            let st = f
                .filter_acceleration(&s.q, &s.qd, &s.bounds, &s.tau, &mut a)
                .unwrap();
            std::hint::black_box((st, &a));
        })
    });
    let model = shri_dynamics::Model::from_urdf_str(shri_dynamics::robots::RRP).unwrap();
    let mut data = shri_dynamics::Data::new(&model);
    let (mut mm, mut hh) = ([0.0; 9], [0.0; 3]);
    c.bench_function("safety_filter_with_model_rrp", |b| {
        b.iter(|| {
            let s = &samples[k % samples.len()];
            k += 1;
            let m = shri_dynamics::crba(&model, &mut data, &s.q).unwrap();
            for i in 0..3 {
                for j in 0..3 {
                    mm[3 * i + j] = m[(i, j)];
                }
            }
            let h = shri_dynamics::nonlinear_effects(&model, &mut data, &s.q, &s.qd).unwrap();
            hh.copy_from_slice(h);
            let st = f
                .filter_torque(&s.q, &s.qd, &s.bounds, &mm, &hh, &s.tau, &mut tau)
                .unwrap();
            std::hint::black_box((st, &tau));
        })
    });
    // behind §2.4's motors (L/R = 3 ms, 20 V tanh limit): the voltage path,
    // given M and h
    let motor = shri_blf::Motor {
        inductance: 0.0048,
        resistance: 1.6,
        back_emf: 0.19,
        torque_constant: 30.0,
        limit: shri_blf::InputLimit::Tanh { max: 20.0 },
    };
    let mut cfg = f.config().clone();
    cfg.torque_limits.clear();
    let mut mf =
        shri_blf::MotorFilter::new(cfg, vec![motor; 3], vec![4e4; 3], vec![0.2; 3]).unwrap();
    let current: Vec<[f64; 3]> = (0..64)
        .map(|_| std::array::from_fn(|_| rng.range(-0.5, 0.5)))
        .collect();
    let mut u = [0.0; 3];
    c.bench_function("motor_filter_voltage_n3", |b| {
        b.iter(|| {
            let i = k % samples.len();
            let s = &samples[i];
            k += 1;
            let st = mf
                .filter_voltage(&s.q, &s.qd, &current[i], &s.bounds, &m, &h, &s.tau, &mut u)
                .unwrap();
            std::hint::black_box((st, &u));
        })
    });
    // the same on the time-delay estimates: both residuals measured, the
    // bias forces compensated, the voltage offset set, then the filter
    // (what `Filtered` does each sample with `estimate = "time-delay"`)
    let mut res = shri_blf::ResidualEstimate::new(3, 1e-3).unwrap();
    let mut volt = shri_blf::VoltageEstimate::new(&[motor; 3], 1e-3).unwrap();
    let (wa, wb) = shri_blf::ResidualEstimate::exponential_weights(mf.decay()).unwrap();
    let (mut hc, mut acc, mut mean) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    res.update(&samples[0].qd, &[0.0; 3], &m, &h).unwrap();
    volt.update(&current[0], &samples[0].qd, None).unwrap();
    volt.sent(&[0.0; 3]).unwrap();
    c.bench_function("motor_filter_voltage_estimated_n3", |b| {
        b.iter(|| {
            let i = k % samples.len();
            let (s, prev) = (&samples[i], &current[(i + 63) % 64]);
            k += 1;
            for j in 0..3 {
                mean[j] = 30.0 * (wa * prev[j] + wb * current[i][j]);
            }
            res.update(&s.qd, &mean, &m, &h).unwrap();
            res.compensate(&m, &h, &mut hc).unwrap();
            for j in 0..3 {
                acc[j] = 30.0 * current[i][j] - hc[j];
            }
            res.solve(&mut acc).unwrap();
            volt.update(&current[i], &s.qd, Some(&acc)).unwrap();
            mf.set_voltage_offset(volt.offset()).unwrap();
            let st = mf
                .filter_voltage(&s.q, &s.qd, &current[i], &s.bounds, &m, &hc, &s.tau, &mut u)
                .unwrap();
            volt.sent(&u).unwrap();
            std::hint::black_box((st, &u));
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
