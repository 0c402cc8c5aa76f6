//! Closed-loop throughput of the thesis's §2.4.1 (issue 17): one 10 s run
//! of the case as `shri sim` runs it, without writing files — the trace
//! and metrics are built, as every run builds them. Seeded by the scenario
//! files themselves (no randomness). Three variants:
//! * `ch2_case1_continuous_10s`: the thesis's continuous loop
//!   (Dormand–Prince, 1e-8), `scenarios/ch2-case1.toml`;
//! * `ch2_case1_1khz_filtered_10s`: sampled at 1 kHz × 4 RK4 substeps with
//!   the safety filter on the time-delay estimates,
//!   `scenarios/ch2-case1-1khz.toml`;
//! * `ch2_case1_5khz_unfiltered_10s`: the same file unfiltered at 5 kHz, the
//!   slowest rate at which the unfiltered loop keeps (2.45).
//!
//! * `ch2_case1_monte_carlo_8_runs_{1,2}_threads`: `shri sim
//!   scenarios/ch2-case1.toml --monte-carlo 8` (the §2.4.1 robustness
//!   sweep, continuous) on a pool of one thread and of two: runs per second
//!   are `8 / time`, the speed-up from one thread to two the ratio.
//!
//! Targets (issue 17): ≤ 100 ms continuous, ≤ 40 ms sampled at 1 kHz with
//! the filter; 10⁴ Monte-Carlo runs in ≤ 10 min on two cores, ≥ 1.8× from
//! one thread to two.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use shri_cases::scenario::ModeSpec;

fn scenario(name: &str) -> (shri_cases::Scenario, shri_dynamics::Model) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(format!("{name}.toml"));
    shri_cases::load(&path).unwrap()
}

/// One 10 s run of `s`, which must complete.
fn run(s: &shri_cases::Scenario, model: &shri_dynamics::Model) -> Option<f64> {
    let r = shri_cases::run(s, model).unwrap();
    assert!(r.outcome.is_ok());
    r.metrics.get("max_abs_xi")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("loops");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    let (cont, model) = scenario("ch2-case1");
    g.bench_function("ch2_case1_continuous_10s", |b| {
        b.iter(|| std::hint::black_box(run(&cont, &model)))
    });
    let (filtered, model) = scenario("ch2-case1-1khz");
    g.bench_function("ch2_case1_1khz_filtered_10s", |b| {
        b.iter(|| std::hint::black_box(run(&filtered, &model)))
    });
    let mut fast = filtered.clone();
    fast.mode = ModeSpec::Sampled {
        period: 2e-4,
        substeps: 4,
    };
    fast.safety.as_mut().unwrap().enabled = false;
    g.bench_function("ch2_case1_5khz_unfiltered_10s", |b| {
        b.iter(|| std::hint::black_box(run(&fast, &model)))
    });
    g.finish();
    let mut g = c.benchmark_group("monte_carlo");
    g.sample_size(10).measurement_time(Duration::from_secs(30));
    let (cont, model) = scenario("ch2-case1");
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_function(
            format!("ch2_case1_monte_carlo_8_runs_{threads}_threads"),
            |b| {
                b.iter(|| {
                    pool.install(|| {
                        let s =
                            shri_cases::sweep::scenario_sweep(&cont, &model, 8, 1, |_| {}).unwrap();
                        std::hint::black_box(s.summary.get("runs"))
                    })
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
