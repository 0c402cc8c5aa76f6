//! The control path allocates nothing: `basis`, `output`, `evaluate` and
//! every adaptive law, counted by a global allocator.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_core::testing::allocations;
use shri_nn::*;

#[test]
fn control_path_allocates_nothing() {
    let (m, l, n) = (15, 10, 3);
    let net = RbfNetwork::new(m, l, &Layout::Diagonal { lo: -3.0, hi: 3.0 }, 10.0)
        .unwrap()
        .with_widths((0..l).map(|j| 5.0 + j as f64).collect())
        .unwrap();
    let z: Vec<f64> = (0..m).map(|i| 0.1 * i as f64 - 0.7).collect();
    let w: Vec<f64> = (0..l * n).map(|i| 0.01 * i as f64).collect();
    let (mut h, mut y, mut dw) = (vec![0.0; l], vec![0.0; n], vec![0.0; l * n]);
    let (gamma, sigma, err) = (vec![100.0; n], vec![0.05; n], vec![0.1, -0.2, 0.3]);
    let gamma_mat: Vec<f64> = (0..n * l * l)
        .map(|i| {
            if (i % (l * l)) % (l + 1) == 0 {
                2.0
            } else {
                0.0
            }
        })
        .collect();
    let (eta, d_hat, mut dd) = (vec![0.1; n], vec![1.0; n], vec![0.0; n]);
    let aan = AanGains::new(10.0, 100.0, 0.01).unwrap();
    let e_big = vec![0.1, -0.2, 0.3, 0.05, 0.0, -0.1];
    let p: Vec<f64> = (0..36)
        .map(|i| if i % 7 == 0 { 1.0 } else { 0.0 })
        .collect();
    let mut s = vec![0.0; n];
    let mut proj = vec![0.0; l * n];
    let imp = ImpedanceGains::new(vec![0.45; n], 1.0, 5.0, 0.1).unwrap();
    let (mut b, mut k) = (vec![0.0; n], vec![0.0; n]);
    let (f_h, e2, xb_dot) = (
        vec![1.0, -2.0, 0.5],
        vec![0.01, 0.0, -0.02],
        vec![0.3, -0.1, 0.2],
    );

    let count = allocations(|| {
        for _ in 0..100 {
            net.basis(&z, &mut h);
            net.output(&w, &h, &mut y);
            net.evaluate(&w, &z, &mut h, &mut y);
            sigma_modification(&gamma, &sigma, &err, &h, &w, &mut dw);
            sigma_modification_matrix_gain(&gamma_mat, &sigma, &err, &h, &w, &mut dw);
            bound_estimator(&eta, &sigma, &err, &d_hat, &mut dd);
            aan_learning_signal(&e_big, &p, &mut s);
            basis_projection(&h, &w, &mut proj);
            assist_as_needed(&aan, 0.5, &s, &h, &w, &mut dw);
            impedance_estimate(&imp, &w, &h, &mut b, &mut k);
            impedance_backprop(&imp, &f_h, &e2, &xb_dot, &h, &w, &mut dw);
        }
    });
    assert_eq!(count, 0, "the control path allocated {count} times");
    // and the counter does count
    assert!(allocations(|| drop(std::hint::black_box(vec![0u8; 16]))) > 0);
    assert!(
        y.iter()
            .chain(&dw)
            .chain(&dd)
            .chain(&s)
            .chain(&b)
            .all(|v| v.is_finite())
    );
}
