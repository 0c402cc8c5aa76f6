//! Deriving the workspace-geometry intervals for one time step of the
//! 7-DoF arm with three regions (an allowed ball, a forbidden box and a
//! forbidden ball) and two tracked bodies (end-effector sphere, forearm
//! capsule), on 32 seeded configurations near a nominal one. Target (issue
//! 7): ≤ 20 µs.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use shri_blf::workspace::*;
use shri_core::rng::SplitMix64;
use shri_dynamics::{Data, Model, forward_kinematics, frame_placement, robots};

fn bench(c: &mut Criterion) {
    let model = Model::from_urdf_str(robots::ARM7).unwrap();
    let last = model.joints().last().unwrap().child_link.clone();
    let ee = model.deepest_leaf().unwrap();
    let ee_name = model.frames()[ee.0].name.clone();
    let q0 = [0.1, 0.4, -0.2, -1.0, 0.3, 0.5, 0.0];
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &q0).unwrap();
    let p = frame_placement(&model, &data, ee).unwrap().trans;
    let tracked = vec![
        Tracked {
            name: "ee".into(),
            frame: ee_name,
            a: [0.0; 3],
            b: None,
            radius: 0.03,
        },
        Tracked {
            name: "forearm".into(),
            frame: last,
            a: [0.0; 3],
            b: Some([0.0, 0.0, 0.1]),
            radius: 0.04,
        },
    ];
    let allowed = vec![Region::ball("reach", [0.0, 0.0, 0.3], 1.6)];
    let forbidden = vec![
        Region::cuboid("torso", [p.x + 0.5, p.y, p.z], [0.2, 0.3, 0.4]),
        Region::ball("head", [p.x, p.y + 0.6, p.z + 0.3], 0.15),
    ];
    let mut ws = WorkspaceLimits::new(&model, tracked, allowed, forbidden, 0.02, 1.0).unwrap();
    let mut rng = SplitMix64::new(3);
    let qs: Vec<Vec<f64>> = (0..32)
        .map(|_| q0.iter().map(|q| q + rng.range(-0.05, 0.05)).collect())
        .collect();
    let (mut lo, mut hi) = (vec![0.0; 7], vec![0.0; 7]);
    for q in &qs {
        ws.derive(q, &mut lo, &mut hi).unwrap();
    }
    let mut k = 0;
    c.bench_function("workspace_derive_arm7_3_regions", |b| {
        b.iter(|| {
            ws.derive(&qs[k % qs.len()], &mut lo, &mut hi).unwrap();
            k += 1;
            std::hint::black_box((&lo, &hi));
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
