//! Criterion benchmarks of every algorithm, on seeded random states.
//!
//! Robots: the bundled synthetic 7-DoF arm (`arm7`), always; and every URDF
//! found in `SHRI_BENCH_ROBOTS` (a colon-separated list of paths), or, when
//! that is unset, the G1 humanoid (29 DoF) and iiwa14 of `../shared/robots`
//! if that folder exists next to the repository (those files are others'
//! work and are not copied into the project).
//!
//! `cargo bench -p shri-dynamics`; `cargo xtask bench` runs it with a
//! summary.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use shri_core::rng::SplitMix64;
use shri_dynamics::*;

const N_STATES: usize = 256;

struct States {
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    qdd: Vec<Vec<f64>>,
    tau: Vec<Vec<f64>>,
}

fn states(model: &Model) -> States {
    let mut rng = SplitMix64::new(42);
    let n = model.nv();
    let mut s = States {
        q: vec![],
        qd: vec![],
        qdd: vec![],
        tau: vec![],
    };
    for _ in 0..N_STATES {
        s.q.push(model.sample_configuration(|lo, hi| rng.range(lo, hi)));
        s.qd.push((0..n).map(|_| rng.range(-1.0, 1.0)).collect());
        s.qdd.push((0..n).map(|_| rng.range(-1.0, 1.0)).collect());
        s.tau.push((0..n).map(|_| rng.range(-1.0, 1.0)).collect());
    }
    s
}

fn robots() -> Vec<(String, Model)> {
    let mut out = vec![(
        "arm7".to_string(),
        Model::from_urdf_str(robots::ARM7).expect("bundled arm7"),
    )];
    let paths: Vec<PathBuf> = match std::env::var("SHRI_BENCH_ROBOTS") {
        Ok(list) => list
            .split(':')
            .filter(|s| !s.is_empty())
            .map(PathBuf::from)
            .collect(),
        Err(_) => {
            let shared = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/robots");
            ["iiwa14.urdf", "g1_29dof.urdf"]
                .iter()
                .map(|f| shared.join(f))
                .filter(|p| p.exists())
                .collect()
        }
    };
    for p in paths {
        let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let model = Model::from_urdf_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let name = p
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        out.push((name, model));
    }
    out
}

fn bench(c: &mut Criterion) {
    for (name, model) in robots() {
        let s = states(&model);
        let mut d = Data::new(&model);
        let ee = model.deepest_leaf().expect("a leaf link");
        let mut g = c.benchmark_group(format!("{name} ({} dof)", model.nv()));
        let mut k = 0usize;
        let mut next = || {
            k = (k + 1) % N_STATES;
            k
        };
        g.bench_function("fk", |b| {
            b.iter(|| forward_kinematics(&model, &mut d, black_box(&s.q[next()])).is_ok())
        });
        g.bench_function("jacobian", |b| {
            b.iter(|| {
                frame_jacobian(
                    &model,
                    &mut d,
                    black_box(&s.q[next()]),
                    ee,
                    ReferenceFrame::World,
                )
                .is_ok()
            })
        });
        g.bench_function("rnea", |b| {
            b.iter(|| {
                let i = next();
                rnea(&model, &mut d, black_box(&s.q[i]), &s.qd[i], &s.qdd[i]).is_ok()
            })
        });
        g.bench_function("crba", |b| {
            b.iter(|| crba(&model, &mut d, black_box(&s.q[next()])).is_ok())
        });
        g.bench_function("coriolis", |b| {
            b.iter(|| {
                let i = next();
                coriolis_matrix(&model, &mut d, black_box(&s.q[i]), &s.qd[i]).is_ok()
            })
        });
        g.bench_function("gravity", |b| {
            b.iter(|| gravity(&model, &mut d, black_box(&s.q[next()])).is_ok())
        });
        g.bench_function("aba", |b| {
            b.iter(|| {
                let i = next();
                aba(&model, &mut d, black_box(&s.q[i]), &s.qd[i], &s.tau[i]).is_ok()
            })
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
