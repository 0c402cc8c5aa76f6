//! 10 s of the §2.4 RRP arm with DC motors under computed-torque control,
//! controller at 1 kHz (zero-order hold), plant by RK4 with 4 substeps per
//! period. Target (issue 3): ≤ 20 ms per simulated 10 s.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use shri_core::{Reference, ReferenceSource};
use shri_dynamics::{Model, robots};
use shri_plant::*;

/// The §2.4 reference: x_d = [sin(2t) e^{−0.2t}, 0.5 sin t, 0.2 sin t].
struct Rrp;
impl ReferenceSource for Rrp {
    fn n_channels(&self) -> usize {
        3
    }
    fn eval(&self, t: f64, r: &mut Reference) {
        r.t = t;
        let (s2, c2) = (2.0 * t).sin_cos();
        let e = (-0.2 * t).exp();
        r.pos[0] = s2 * e;
        r.vel[0] = (2.0 * c2 - 0.2 * s2) * e;
        r.acc[0] = (-4.0 * s2 - 0.8 * c2 + 0.04 * s2) * e;
        let (s, c) = t.sin_cos();
        for (i, a) in [(1usize, 0.5), (2, 0.2)] {
            r.pos[i] = a * s;
            r.vel[i] = a * c;
            r.acc[i] = -a * s;
        }
    }
}

fn simulation() -> Simulation<MotorArm, ComputedTorquePd, Rrp> {
    let model = Model::from_urdf_str(robots::RRP).unwrap();
    let m = MotorParams::THESIS_2_4;
    let plant = MotorArm::new(
        RigidArm::new(model.clone()),
        vec![m; 3],
        vec![Saturation::Tanh { max: 300.0 }; 3],
    )
    .unwrap();
    let ctrl = ComputedTorquePd::new(model, vec![100.0; 3], vec![20.0; 3])
        .unwrap()
        .with_motors(vec![m; 3], 2.0)
        .unwrap();
    let cfg = SimConfig {
        duration: 10.0,
        mode: Mode::Sampled {
            period: 1e-3,
            substeps: 4,
        },
        x0: vec![-1.8, 0.8, -0.6, 0.0, 0.0, 0.0, 0.1, 0.1, 0.1],
        xi0: vec![],
        noise: None,
        state_names: None,
        input_names: None,
    };
    Simulation::new(plant, ctrl, Rrp, cfg).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut sim = simulation();
    c.bench_function("rrp_motors_computed_torque_1khz_rk4x4_10s", |b| {
        b.iter(|| sim.run().unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(5));
    targets = bench
}
criterion_main!(benches);
