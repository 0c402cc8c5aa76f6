//! The time-delay estimates the safety filter can run on
//! ([`shri_blf::ResidualEstimate`], [`shri_blf::VoltageEstimate`]): exact
//! where their models are exact, typed errors, no allocation. Their use in
//! the loop is in `motor.rs` (disturbances beyond the margins kept).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_blf::{ResidualEstimate, VoltageEstimate};
use shri_core::testing::allocations;

const M: [f64; 4] = [0.5, 0.1, 0.1, 0.3];
const H: [f64; 2] = [2.0, -1.0];

use crate::motor::motor;

/// `M⁻¹ x` for the 2×2 `M`.
fn solve(x: [f64; 2]) -> [f64; 2] {
    let det = M[0] * M[3] - M[1] * M[2];
    [
        (M[3] * x[0] - M[1] * x[1]) / det,
        (M[0] * x[1] - M[2] * x[0]) / det,
    ]
}

/// A held torque against a constant disturbance `d` on a robot whose `M`
/// and `h` are constant: the speed moves by `T M⁻¹(τ − h + d)` a period,
/// and the estimate is `M⁻¹ d` exactly, from the second sample on;
/// compensated, the bias forces are `h − d`.
#[test]
fn the_residual_of_a_constant_disturbance_is_measured_exactly() {
    let t = 1e-3;
    let d = [0.7, -1.3];
    let mut est = ResidualEstimate::new(2, t).unwrap();
    let mut qd = [0.1, -0.2];
    let mut tau = [3.0, 0.5];
    assert!(!est.update(&qd, &tau, &M, &H).unwrap());
    assert_eq!(est.residual(), &[0.0, 0.0]);
    let want = solve(d);
    for k in 0..5 {
        let a = solve([tau[0] - H[0] + d[0], tau[1] - H[1] + d[1]]);
        qd = [qd[0] + t * a[0], qd[1] + t * a[1]];
        assert!(est.update(&qd, &tau, &M, &H).unwrap());
        for (r, w) in est.residual().iter().zip(want) {
            assert!((r - w).abs() < 1e-9, "{k}: {:?}", est.residual());
        }
        tau = [tau[0] - 0.4, tau[1] + 0.3];
    }
    let mut hc = [0.0; 2];
    est.compensate(&M, &H, &mut hc).unwrap();
    for j in 0..2 {
        assert!((hc[j] - (H[j] - d[j])).abs() < 1e-9, "{hc:?}");
    }
    est.reset();
    assert_eq!(est.residual(), &[0.0, 0.0]);
    assert!(!est.update(&qd, &tau, &M, &H).unwrap());
}

/// The exponential path's mean from its ends: against the path's own
/// integral, at §2.4's `T/τₑ` of 500 Hz, 1 kHz and 2 kHz and near zero.
#[test]
fn the_exponential_weights_give_the_paths_mean() {
    for ratio in [2.0f64 / 3.0, 1.0 / 3.0, 1.0 / 6.0, 1e-6] {
        let e = (-ratio).exp();
        let (a, b) = ResidualEstimate::exponential_weights(e).unwrap();
        assert!((a + b - 1.0).abs() < 1e-12);
        // I(s) = I∞ + (I0 − I∞) e^{−s/τ}, I0 = 1, I∞ = 3
        let (i0, inf) = (1.0, 3.0);
        let i1 = inf + (i0 - inf) * e;
        let n = 10_000;
        let mean: f64 = (0..n)
            .map(|k| inf + (i0 - inf) * (-ratio * (k as f64 + 0.5) / n as f64).exp())
            .sum::<f64>()
            / n as f64;
        assert!((a * i0 + b * i1 - mean).abs() < 1e-7, "{ratio}: {a} {b}");
    }
    assert!(ResidualEstimate::exponential_weights(1.0).is_err());
    assert!(ResidualEstimate::exponential_weights(0.0).is_err());
}

/// The RL circuit `L İ + R I + K_e q̇(s) + d_a = U(u)` under a held voltage,
/// its speed path cubic over the period (integrated finely): given the
/// speeds and accelerations at the ends, the voltage estimate is `−d_a` to
/// a few µV; with the straight line instead, it is off by the cubic's
/// back-EMF.
#[test]
fn the_voltage_residual_is_measured_from_the_currents() {
    let t = 1e-3;
    let mo = motor();
    let d_a = 0.37;
    let mut est = VoltageEstimate::new(&[mo], t).unwrap();
    // the speed over the period: v(s) = v0 + a0 s + c s² + k s³
    let (v0, a0, c, k) = (1.0, 40.0, -2.0e4, 5.0e6);
    let v = |s: f64| v0 + a0 * s + c * s * s + k * s * s * s;
    let acc = |s: f64| a0 + 2.0 * c * s + 3.0 * k * s * s;
    let (i0, u) = (0.2, 4.0);
    let di = |s: f64, i: f64| {
        (mo.limit.apply(u) - mo.resistance * i - mo.back_emf * v(s) - d_a) / mo.inductance
    };
    let n = 20_000;
    let h = t / n as f64;
    let mut i = i0;
    for step in 0..n {
        let s = step as f64 * h;
        let k1 = di(s, i);
        let k2 = di(s + 0.5 * h, i + 0.5 * h * k1);
        let k3 = di(s + 0.5 * h, i + 0.5 * h * k2);
        let k4 = di(s + h, i + h * k3);
        i += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    assert!(!est.update(&[i0], &[v(0.0)], Some(&[acc(0.0)])).unwrap());
    est.sent(&[u]).unwrap();
    let mut line = est.clone();
    assert!(est.update(&[i], &[v(t)], Some(&[acc(t)])).unwrap());
    assert!((est.offset()[0] + d_a).abs() < 1e-5, "{:?}", est.offset());
    assert!(line.update(&[i], &[v(t)], None).unwrap());
    let off = (line.offset()[0] + d_a).abs();
    assert!(off > 1e-4, "the straight line should miss the cubic: {off}");
    est.reset();
    assert_eq!(est.offset(), &[0.0]);
}

#[test]
fn the_estimates_refuse_what_is_wrong_and_allocate_nothing() {
    assert!(ResidualEstimate::new(2, 0.0).is_err());
    assert!(ResidualEstimate::new(0, 1e-3).is_err());
    let mut est = ResidualEstimate::new(2, 1e-3).unwrap();
    let e = est.update(&[0.0, f64::NAN], &[0.0; 2], &M, &H).unwrap_err();
    assert!(e.to_string().contains("non-finite"), "{e}");
    assert!(est.update(&[0.0], &[0.0; 2], &M, &H).is_err());
    // every update factors M, the first one too
    let e = est
        .update(&[0.0; 2], &[0.0; 2], &[1.0, 0.0, 0.0, -1.0], &H)
        .unwrap_err();
    assert!(e.to_string().contains("positive definite"), "{e}");
    assert!(!est.update(&[0.0; 2], &[0.0; 2], &M, &H).unwrap());
    let mut x = [1.0, 1.0];
    assert!(est.solve(&mut x).is_ok());
    est.reset();
    assert!(est.solve(&mut x).is_err(), "no factor after a reset");
    let mut other = motor();
    other.inductance = 0.006;
    let e = VoltageEstimate::new(&[motor(), other], 1e-3).unwrap_err();
    assert!(e.to_string().contains("L/R"), "{e}");
    let mut v = VoltageEstimate::new(&[motor(); 2], 1e-3).unwrap();
    assert!(v.sent(&[0.0, f64::INFINITY]).is_err());
    assert!(v.update(&[0.0, 0.0], &[0.0], None).is_err());
    // a voltage sent before any update has no currents to start from, and
    // an update without a voltage sent since the last one estimates nothing
    v.sent(&[1.0, 1.0]).unwrap();
    assert!(!v.update(&[0.1, 0.1], &[0.0; 2], None).unwrap());
    assert!(!v.update(&[0.1, 0.1], &[0.0; 2], None).unwrap());
    v.sent(&[1.0, 1.0]).unwrap();
    assert!(v.update(&[0.1, 0.1], &[0.0; 2], None).unwrap());

    let mut est = ResidualEstimate::new(2, 1e-3).unwrap();
    let mut v = VoltageEstimate::new(&[motor(); 2], 1e-3).unwrap();
    let (mut hc, mut acc, mut out) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    // before any update there is no mass matrix to solve with
    assert!(est.solve(&mut acc).is_err());
    est.update(&[0.0, 0.0], &[1.0, 2.0], &M, &H).unwrap();
    let n = allocations(|| {
        for k in 1..100 {
            let x = k as f64 * 1e-3;
            est.update(&[x, -x], &[1.0, 2.0], &M, &H).unwrap();
            est.compensate(&M, &H, &mut hc).unwrap();
            acc = [1.0 - hc[0], 2.0 - hc[1]];
            est.solve(&mut acc).unwrap();
            est.through_inverse(&[1.0, 1.0], &mut out).unwrap();
            v.update(&[0.1, 0.2], &[x, -x], Some(&acc)).unwrap();
            v.sent(&[1.0, -1.0]).unwrap();
            let mut x = [0.01, -0.02];
            v.current_error(&mut x).unwrap();
        }
    });
    assert_eq!(n, 0);
    assert!(v.offset().iter().chain(&out).all(|x| x.is_finite()));
}
