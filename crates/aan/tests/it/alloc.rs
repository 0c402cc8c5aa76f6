//! A control step (`output`, `derivative`, `estimate`) allocates nothing,
//! with either weight law, counted by a global allocator.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_aan::{AanConfig, AanController, WeightLaw};
use shri_core::testing::allocations;
use shri_core::{Controller, Reference};
use shri_dynamics::{Model, robots};
use shri_nn::{CentreLayout, NetworkConfig};

#[test]
fn a_control_step_allocates_nothing() {
    let model = Model::from_urdf_str(robots::TWO_LINK_CH6).unwrap();
    let network = NetworkConfig {
        n_nodes: 30,
        width: 1.0,
        layout: CentreLayout::Diagonal { lo: -1.0, hi: 1.0 },
    };
    for law in [
        WeightLaw::Plain {
            gamma: 10.0,
            sigma: 1e-3,
        },
        WeightLaw::AssistAsNeeded {
            gamma: 10.0,
            iota: 100.0,
            sigma: 1e-3,
        },
    ] {
        let cfg = AanConfig::with_scalar_gains(2, 3.0, 50.0, law, network.clone());
        let mut c = AanController::new(model.clone(), cfg).unwrap();
        let xi: Vec<f64> = (0..c.n_states()).map(|k| 0.01 * k as f64).collect();
        let mut dxi = vec![0.0; xi.len()];
        let mut r = Reference::new(2);
        let (mut u, mut f_hat) = ([0.0; 2], [0.0; 2]);
        let mut sum = 0.0;
        let n = allocations(|| {
            for k in 0..200 {
                let t = 0.01 * k as f64;
                for i in 0..2 {
                    r.pos[i] = t.sin();
                    r.vel[i] = t.cos();
                    r.acc[i] = -t.sin();
                }
                let y = [r.pos[0] + 0.1, r.pos[1] - 0.05, r.vel[0] + 0.2, r.vel[1]];
                c.output(t, &xi, &y, &r, &mut u).unwrap();
                c.derivative(t, &xi, &y, &r, &mut dxi);
                c.estimate(t, &xi, &y, &r, &mut f_hat).unwrap();
                // a refused step allocates nothing either
                let bad = [f64::NAN, 0.0, 0.0, 0.0];
                assert!(c.output(t, &xi, &bad, &r, &mut u).is_err());
                sum += u[0] + dxi[3] + f_hat[1];
            }
        });
        assert!(sum.is_finite());
        assert_eq!(n, 0, "{law:?}: {n} allocations in 200 control steps");
    }
}
