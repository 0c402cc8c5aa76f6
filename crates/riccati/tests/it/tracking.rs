//! The chapter-5 position controller (5.28), ERRATA: it tracks a joint
//! trajectory while the arm feels the planned force, because the force is
//! fed forward with the right sign (`−Jᵀf_e`); a step allocates nothing;
//! bad gains and axes are refused.
#![cfg(feature = "tracking")]
#![allow(clippy::unwrap_used)]

use shri_core::testing::allocations;
use shri_core::{Analytic, Controller, Reference, ReferenceSource, Term};
use shri_dynamics::{Model, robots};
use shri_plant::{
    DormandPrinceConfig, FrameMotion, Integrator, Mode, RigidArm, SimConfig, Simulation,
};
use shri_riccati::tracking::{PositionController, PositionGains};

const GAINS: PositionGains = PositionGains {
    mu: 100.0,
    kappa_p: 10.0,
    kappa_i: 0.2,
};

fn reference() -> Analytic {
    let sin = |a: f64| Term {
        sine: true,
        amplitude: a,
        omega: 1.0,
        phase: 0.0,
        rate: 0.0,
    };
    Analytic {
        channels: vec![(0.5, vec![sin(0.2)]), (1.0, vec![sin(-0.1)])],
    }
}

/// `f_e(t)` in the world x–z plane (N).
fn planned(t: f64, f: &mut [f64]) {
    f[0] = 20.0 * t.sin();
    f[1] = -30.0;
}

/// The largest joint error over 3 s on the §5.5 arm, which feels `f_e`
/// at its end effector; the controller feeds `f_e` forward, or nothing.
fn max_error(feed_forward: bool) -> f64 {
    let model = Model::from_urdf_str(robots::TWO_LINK_CH5).unwrap();
    let frame = model.require_frame("ee").unwrap();
    let arm = RigidArm::new(model.clone()).with_wrench(
        frame,
        Box::new(|t: f64, _m: &FrameMotion| {
            let mut f = [0.0; 2];
            planned(t, &mut f);
            [-f[0], 0.0, -f[1], 0.0, 0.0, 0.0]
        }),
    );
    let force: shri_riccati::tracking::ForcePlan = if feed_forward {
        Box::new(planned)
    } else {
        Box::new(|_, f: &mut [f64]| f.fill(0.0))
    };
    let ctrl = PositionController::new(model, frame, vec![0, 2], GAINS, force).unwrap();
    let r = reference();
    let mut r0 = Reference::new(2);
    r.eval(0.0, &mut r0);
    let cfg = SimConfig {
        duration: 3.0,
        mode: Mode::Continuous {
            integrator: Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(1e-9, 1e-9)),
            output_period: 0.01,
        },
        x0: vec![r0.pos[0], r0.pos[1], r0.vel[0], r0.vel[1]],
        xi0: vec![0.0; 2],
        noise: None,
        state_names: None,
        input_names: None,
    };
    let mut sim = Simulation::new(arm, ctrl, r, cfg).unwrap();
    sim.run().unwrap();
    let tr = sim.trace();
    let c = ["x[0]", "x[1]", "r[0]", "r[1]"].map(|c| {
        tr.column_index(c)
            .unwrap_or_else(|| panic!("{c} in {:?}", tr.names()))
    });
    let (q1, q2, r1, r2) = (c[0], c[1], c[2], c[3]);
    (0..tr.n_rows())
        .map(|k| {
            let row = tr.row(k);
            (row[q1] - row[r1]).abs().max((row[q2] - row[r2]).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_planned_force_fed_forward_keeps_the_arm_on_its_trajectory() {
    let with = max_error(true);
    let without = max_error(false);
    eprintln!("max |e| with the force fed forward {with:.3e} rad, without {without:.3e} rad");
    // on the exact model the feedforward cancels the force: only the
    // integrator's error is left
    assert!(with < 1e-6, "{with}");
    // without it the 30 N push is a visible error (the sign matters: a
    // wrong-signed feedforward would double it)
    assert!(
        without > 1e-3 && without > 1e3 * with,
        "{without} vs {with}"
    );
}

#[test]
fn a_step_allocates_nothing() {
    let model = Model::from_urdf_str(robots::TWO_LINK_CH5).unwrap();
    let frame = model.require_frame("ee").unwrap();
    let mut ctrl =
        PositionController::new(model, frame, vec![0, 2], GAINS, Box::new(planned)).unwrap();
    let mut r = Reference::new(2);
    reference().eval(0.3, &mut r);
    let (y, xi) = ([0.4, 1.1, 0.1, -0.2], [0.01, -0.02]);
    let (mut u, mut dxi) = ([0.0; 2], [0.0; 2]);
    ctrl.output(0.3, &xi, &y, &r, &mut u).unwrap();
    let n = allocations(|| {
        for k in 0..100 {
            let t = 0.3 + 1e-3 * k as f64;
            ctrl.output(t, &xi, &y, &r, &mut u).unwrap();
            ctrl.derivative(t, &xi, &y, &r, &mut dxi);
        }
    });
    assert_eq!(n, 0);
    assert!(u.iter().chain(&dxi).all(|v| v.is_finite()));
}

#[test]
fn bad_gains_and_axes_are_refused() {
    let model = Model::from_urdf_str(robots::TWO_LINK_CH5).unwrap();
    let frame = model.require_frame("ee").unwrap();
    let make = |gains: PositionGains, axes: Vec<usize>| {
        PositionController::new(model.clone(), frame, axes, gains, Box::new(planned))
    };
    let bad = PositionGains { mu: -1.0, ..GAINS };
    assert!(
        make(bad, vec![0, 2])
            .unwrap_err()
            .to_string()
            .contains("mu")
    );
    let bad = PositionGains {
        kappa_i: f64::NAN,
        ..GAINS
    };
    assert!(
        make(bad, vec![0, 2])
            .unwrap_err()
            .to_string()
            .contains("kappa_i")
    );
    assert!(
        make(GAINS, vec![0, 3])
            .unwrap_err()
            .to_string()
            .contains("axes")
    );
    assert!(
        make(GAINS, vec![])
            .unwrap_err()
            .to_string()
            .contains("axes")
    );
}
