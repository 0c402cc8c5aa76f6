//! The chapter-2 and chapter-3 controllers as `Controller`s: a control step
//! allocates nothing, bad inputs are typed errors, a state beyond the
//! barrier is refused, and the commands are never non-finite.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_blf::*;
use shri_core::testing::allocations;
use shri_core::{ControlError, Controller, Reference};

/// The §2.4.1 controller with its (2.45) bounds.
pub fn ch2() -> TanBlfController {
    let cfg = TanBlfConfig::thesis_2_4(
        vec![2.0, 2.0, 1.0],
        vec![30.0; 3],
        Some(vec![30.0, 30.0, 20.0]),
    );
    let laws = [(-1.8, 0.2), (0.8, 0.2), (-0.6, 0.2)]
        .iter()
        .map(|&(e0, a_o)| BoundLaw::relaxed_from_initial_error(e0, a_o))
        .collect();
    TanBlfController::new(cfg, Bounds::new(laws, Centre::ReferencePosition).unwrap()).unwrap()
}

/// The §3.6.1 controller (50 nodes).
pub fn ch3(acceleration: Acceleration) -> SecBlfController {
    let cfg = SecBlfConfig {
        acceleration,
        ..SecBlfConfig::thesis_3_6_1(1.075, 0.925)
    };
    let c = SecBlfController::new(cfg).unwrap();
    // a constant SPD inertia stands in for M(q)
    c.with_inertia(Box::new(|_q: &[f64], m: &mut [f64]| {
        m.copy_from_slice(&[4.2, 0.7, 0.7, 0.33])
    }))
}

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

#[test]
fn a_control_step_allocates_nothing() {
    let mut c2 = ch2();
    let xi = c2.initial_state();
    let mut dxi = vec![0.0; xi.len()];
    let r = reference(3, 0.4);
    let y = [
        r.pos[0] - 0.5,
        r.pos[1] + 0.3,
        r.pos[2] - 0.2,
        0.1,
        -0.2,
        0.3,
        1.0,
        -2.0,
        0.5,
    ];
    let mut u = [0.0; 3];
    c2.output(0.4, &xi, &y, &r, &mut u).unwrap();
    let n = allocations(|| {
        for _ in 0..100 {
            c2.output(0.4, &xi, &y, &r, &mut u).unwrap();
            c2.derivative(0.4, &xi, &y, &r, &mut dxi);
        }
    });
    assert_eq!(n, 0, "chapter 2");
    assert!(u.iter().chain(&dxi).all(|v| v.is_finite()));
    for acc in [
        Acceleration::Filtered {
            time_constant: 1e-3,
        },
        Acceleration::InertiaWeighted { k_m: 2.0 },
    ] {
        let mut c3 = ch3(acc);
        let xi = c3.initial_state(&[0.0, 0.0]);
        let mut dxi = vec![0.0; xi.len()];
        let r = reference(2, 0.4);
        let y = [r.pos[0] + 0.2, r.pos[1] - 0.1, r.vel[0] + 0.1, r.vel[1]];
        let mut u = [0.0; 2];
        c3.output(0.4, &xi, &y, &r, &mut u).unwrap();
        let n = allocations(|| {
            for _ in 0..100 {
                c3.output(0.4, &xi, &y, &r, &mut u).unwrap();
                c3.derivative(0.4, &xi, &y, &r, &mut dxi);
            }
        });
        assert_eq!(n, 0, "chapter 3, {acc:?}");
        assert!(u.iter().chain(&dxi).all(|v| v.is_finite()));
    }
}

#[test]
fn states_beyond_the_barrier_and_bad_inputs_are_refused() {
    let mut c2 = ch2();
    let xi = c2.initial_state();
    let r = reference(3, 0.0);
    let mut u = [0.0; 3];
    // joint 2's upper room at t = 0 is a_u + a_o = 1.0 above x_d
    let mut y = [
        r.pos[0],
        r.pos[1] + 1.0,
        r.pos[2],
        0.0,
        0.0,
        0.0,
        0.1,
        0.1,
        0.1,
    ];
    let e = c2.output(0.0, &xi, &y, &r, &mut u).unwrap_err();
    assert!(
        matches!(&e, ControlError::Infeasible { what, .. } if what.starts_with("xi[1]")),
        "{e}"
    );
    y[1] = r.pos[1] + 0.999;
    c2.output(0.0, &xi, &y, &r, &mut u).unwrap();
    assert!(u.iter().all(|v| v.is_finite()));
    y[4] = f64::NAN;
    assert!(matches!(
        c2.output(0.0, &xi, &y, &r, &mut u),
        Err(ControlError::NonFiniteInput {
            signal: "y",
            index: 4,
            ..
        })
    ));
    assert!(matches!(
        c2.output(0.0, &xi, &y[..6], &r, &mut u),
        Err(ControlError::Size { signal: "y", .. })
    ));
    // a derivative outside the domain is NaN (the simulator stops on it)
    let mut dxi = vec![0.0; xi.len()];
    c2.derivative(0.0, &xi, &y, &r, &mut dxi);
    assert!(dxi.iter().all(|v| v.is_nan()));

    let mut c3 = ch3(Acceleration::Filtered {
        time_constant: 1e-3,
    });
    let xi = c3.initial_state(&[0.0, 0.0]);
    let r = reference(2, 0.0);
    let mut u = [0.0; 2];
    // z = q̇ − α with e = 0: α = ẋ_d, so q̇ = ẋ_d + k_c is on the barrier
    let y = [r.pos[0], r.pos[1], r.vel[0] + 0.925, r.vel[1]];
    assert!(matches!(
        c3.output(0.0, &xi, &y, &r, &mut u),
        Err(ControlError::Infeasible { .. })
    ));
    // bad configurations name the field
    let mut cfg = c3.config().clone();
    cfg.c2[1] = -1.0;
    let e = SecBlfController::<Bounds>::new(cfg).unwrap_err();
    assert!(e.to_string().contains("c2[1]"), "{e}");
    let mut cfg = ch2().config().clone();
    cfg.eta3.pop();
    let e = TanBlfController::new(cfg, Bounds::new(vec![], Centre::Zero).unwrap()).unwrap_err();
    assert!(e.to_string().contains("eta3"), "{e}");
}

/// The removable form of (2.10) is continuous through e₁ = 0 and equals the
/// printed form away from it (ERRATA ch. 2).
#[test]
fn alpha_is_the_printed_2_10_without_its_singularity() {
    let mut c2 = ch2();
    let xi = c2.initial_state();
    let t: f64 = 0.3;
    let r = reference(3, t);
    let mut u = [0.0; 3];
    let (k1, kb, kbd) = {
        // joint 0: k_lo = 1.8 e^{−t} + 0.2, k̇_lo = −1.8 e^{−t}
        (3.0, 1.8 * (-t).exp() + 0.2, -1.8 * (-t).exp())
    };
    for e1 in [-0.5, -1e-3, -1e-9] {
        let y = [
            r.pos[0] + e1,
            r.pos[1],
            r.pos[2],
            0.0,
            0.0,
            0.0,
            0.1,
            0.1,
            0.1,
        ];
        c2.output(t, &xi, &y, &r, &mut u).unwrap();
        let xi_n = e1 / kb;
        let printed = r.vel[0]
            - 2.0 * kb * kbd / (std::f64::consts::PI * e1)
                * (std::f64::consts::FRAC_PI_2 * xi_n * xi_n).sin()
                * (std::f64::consts::FRAC_PI_2 * xi_n * xi_n).cos()
            - k1 * e1
            + e1 * kbd / kb;
        let got = c2.signals().alpha[0];
        assert!(
            (got - printed).abs() < 1e-12 * (1.0 + printed.abs()),
            "e1 = {e1}: {got} vs {printed}"
        );
    }
    let y = [r.pos[0], r.pos[1], r.pos[2], 0.0, 0.0, 0.0, 0.1, 0.1, 0.1];
    c2.output(t, &xi, &y, &r, &mut u).unwrap();
    assert_eq!(c2.signals().alpha[0], r.vel[0]);
}
