//! The chapter-6 human models: the §6.6 interaction torque, the saturated
//! lagged PD patient and the arm that carries it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_core::testing::allocations;
use shri_core::{Analytic, ControlError, Controller, Plant, Reference, Term};
use shri_dynamics::{Data, Model, aba, gravity, robots};
use shri_plant::patient::{ErrorNormTorque, Patient, PatientArm, PatientError};
use shri_plant::*;

fn sines() -> Analytic {
    let s = Term {
        sine: true,
        amplitude: 1.0,
        omega: 1.0,
        phase: 0.0,
        rate: 0.0,
    };
    Analytic {
        channels: vec![(0.0, vec![s]), (0.0, vec![s])],
    }
}

fn constant(a: f64, b: f64) -> Analytic {
    Analytic {
        channels: vec![(a, vec![]), (b, vec![])],
    }
}

fn model() -> Model {
    Model::from_urdf_str(robots::TWO_LINK_CH6).unwrap()
}

#[test]
fn thesis_torque_is_the_same_on_every_joint_and_enters_with_the_thesis_sign() {
    let h = ErrorNormTorque::thesis_6_6(sines()).unwrap();
    let t: f64 = 0.4;
    let (q, qd) = ([0.2, 0.5], [0.8, 1.5]);
    let mut f = [0.0; 2];
    h.torque(t, &q, &qd, &mut f);
    // e = q − sin t, ė = q̇ − cos t
    let e = [q[0] - t.sin(), q[1] - t.sin()];
    let ed = [qd[0] - t.cos(), qd[1] - t.cos()];
    let want = 2.0 + 4.0 * e[0].hypot(e[1]) + 3.0 * ed[0].hypot(ed[1]);
    assert!(
        (f[0] - want).abs() < 1e-14 && f[0] == f[1],
        "{f:?} vs {want}"
    );
    // on the reference it is the bias alone
    h.torque(t, &[t.sin(); 2], &[t.cos(); 2], &mut f);
    assert_eq!(f, [2.0, 2.0]);
    // attached to a RigidArm, (6.1) M q̈ + C q̇ + G = τ + f_h
    let m = model();
    let mut arm = RigidArm::new(m.clone()).with_joint_force(h.into_joint_force());
    let tau = [10.0, -4.0];
    let mut dx = [0.0; 4];
    arm.derivative(t, &[q[0], q[1], qd[0], qd[1]], &tau, &mut dx);
    let mut data = Data::new(&m);
    let want = aba(&m, &mut data, &q, &qd, &[tau[0] + want, tau[1] + want]).unwrap();
    for i in 0..2 {
        assert!((dx[2 + i] - want[i]).abs() < 1e-12);
    }
}

#[test]
fn patient_demand_is_a_saturated_pd_toward_the_intention() {
    let p = Patient::new(
        sines(),
        vec![100.0, 50.0],
        vec![20.0, 10.0],
        vec![30.0, 1000.0],
        0.0,
    )
    .unwrap();
    let t: f64 = 1.1;
    let mut d = [0.0; 2];
    // small error: linear PD, pushing back toward q_d
    let (q, qd) = (
        [t.sin() + 0.05, t.sin() - 0.1],
        [t.cos() - 0.2, t.cos() + 0.3],
    );
    p.demand(t, &q, &qd, &mut d);
    assert!((d[0] - (100.0 * -0.05 + 20.0 * 0.2)).abs() < 1e-12, "{d:?}");
    assert!((d[1] - (50.0 * 0.1 + 10.0 * -0.3)).abs() < 1e-12, "{d:?}");
    // large error: clamped at the limit, with the PD's sign
    p.demand(t, &[t.sin() - 1.0, t.sin() + 2.0], &[t.cos(); 2], &mut d);
    assert_eq!(d[0], 30.0);
    assert!((d[1] - -100.0).abs() < 1e-12);
    p.demand(t, &[t.sin() + 1.0, t.sin() + 30.0], &[t.cos(); 2], &mut d);
    assert_eq!(d, [-30.0, -1000.0]);
    // without lag the acting torque is the demand, computed from the state
    let mut f = [0.0; 2];
    p.torque(t, &[q[0], q[1], qd[0], qd[1]], &mut f);
    p.demand(t, &q, &qd, &mut d);
    assert_eq!(f, d);
}

#[test]
fn patient_arm_dynamics_without_and_with_lag() {
    let m = model();
    let t = 0.7;
    let (q, qd, tau) = ([0.3, -0.2], [0.1, 0.4], [50.0, 20.0]);
    for lag in [0.0, 0.15] {
        let p = Patient::new(sines(), vec![100.0; 2], vec![20.0; 2], vec![40.0; 2], lag).unwrap();
        let mut arm = PatientArm::new(m.clone(), p.clone()).unwrap();
        assert_eq!(arm.n_inputs(), 2);
        assert_eq!(arm.n_outputs(), 4);
        let x = if lag > 0.0 {
            assert_eq!(arm.n_states(), 6);
            assert_eq!(
                arm.initial_state(&q, &qd),
                vec![q[0], q[1], qd[0], qd[1], 0.0, 0.0]
            );
            vec![q[0], q[1], qd[0], qd[1], 12.0, -7.0]
        } else {
            assert_eq!(arm.n_states(), 4);
            vec![q[0], q[1], qd[0], qd[1]]
        };
        let mut dx = vec![0.0; x.len()];
        arm.derivative(t, &x, &tau, &mut dx);
        let mut f_h = [0.0; 2];
        arm.human_torque(t, &x, &mut f_h);
        let mut demand = [0.0; 2];
        p.demand(t, &q, &qd, &mut demand);
        if lag > 0.0 {
            // the acting torque is the lag state; it relaxes toward the demand
            assert_eq!(f_h, [12.0, -7.0]);
            for i in 0..2 {
                assert!((dx[4 + i] - (demand[i] - x[4 + i]) / lag).abs() < 1e-12);
            }
        } else {
            assert_eq!(f_h, demand);
        }
        let mut data = Data::new(&m);
        let want = aba(&m, &mut data, &q, &qd, &[tau[0] + f_h[0], tau[1] + f_h[1]]).unwrap();
        assert_eq!(&dx[..2], &qd);
        for i in 0..2 {
            assert!((dx[2 + i] - want[i]).abs() < 1e-12);
        }
        let mut y = [0.0; 4];
        arm.output(t, &x, &mut y);
        assert_eq!(&y, &x[..4]);
        // allocation-free
        let n = allocations(|| {
            for _ in 0..100 {
                arm.derivative(t, &x, &tau, &mut dx);
                arm.human_torque(t, &x, &mut f_h);
            }
        });
        assert_eq!(n, 0);
    }
}

/// The robot only compensates gravity (exactly); the patient moves the arm.
struct GravityOnly(Model, Data);

impl Controller for GravityOnly {
    fn n_states(&self) -> usize {
        0
    }
    fn n_outputs(&self) -> usize {
        2
    }
    fn output(
        &mut self,
        _t: f64,
        _xi: &[f64],
        y: &[f64],
        _r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        let g = gravity(&self.0, &mut self.1, &y[..2]).unwrap();
        u.copy_from_slice(g);
        Ok(())
    }
    fn derivative(&mut self, _: f64, _: &[f64], _: &[f64], _: &Reference, _: &mut [f64]) {}
}

fn run_patient(limit: f64, lag: f64) -> (Trace, Patient) {
    let m = model();
    let goal = constant(0.5, -0.3);
    let p = Patient::new(
        goal.clone(),
        vec![100.0; 2],
        vec![60.0; 2],
        vec![limit; 2],
        lag,
    )
    .unwrap();
    let arm = PatientArm::new(m.clone(), p.clone()).unwrap();
    let x0 = arm.initial_state(&[0.0, 0.0], &[0.0, 0.0]);
    let cfg = SimConfig {
        duration: 15.0,
        mode: Mode::Continuous {
            integrator: Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(1e-9, 1e-9)),
            output_period: 0.01,
        },
        x0,
        xi0: vec![],
        noise: None,
        state_names: None,
        input_names: None,
    };
    let data = Data::new(&m);
    let mut sim = Simulation::new(arm, GravityOnly(m, data), goal, cfg).unwrap();
    sim.run().unwrap();
    (sim.trace().clone(), p)
}

#[test]
fn a_strong_patient_makes_the_movement_and_a_weak_one_saturates() {
    // with gravity compensated, a patient strong enough (the PD never
    // saturates for long) brings the arm to the goal, lag or not
    for lag in [0.0, 0.15] {
        let (tr, _) = run_patient(1000.0, lag);
        let last = tr.row(tr.n_rows() - 1);
        let err = [(last[1] - 0.5).abs(), (last[2] + 0.3).abs()];
        eprintln!("strong patient, T_r = {lag} s: final |e| = {err:?}");
        assert!(err[0] < 1e-3 && err[1] < 1e-3, "{err:?}");
    }
    // a weak patient: the torque never leaves ±limit (lag included) and is
    // at the limit while the error is large
    let limit = 5.0;
    let (tr, p) = run_patient(limit, 0.15);
    let mut peak = 0.0f64;
    for row in 0..tr.n_rows() {
        let v = tr.row(row);
        let mut f = [0.0; 2];
        p.torque(v[0], &v[1..7], &mut f);
        peak = peak.max(f[0].abs()).max(f[1].abs());
        // columns: t, x (6), u (2), r (2); τ_p are x[4], x[5]
        assert_eq!(f, [v[5], v[6]]);
    }
    eprintln!("weak patient (limit {limit} N m, T_r = 0.15 s): peak |f_h| = {peak:.6}");
    assert!(peak <= limit && peak > 0.99 * limit, "{peak}");
}

#[test]
fn bad_parameters_are_refused_naming_the_field() {
    let ok = || (vec![1.0; 2], vec![1.0; 2], vec![1.0; 2]);
    let (kp, kd, lim) = ok();
    assert!(Patient::new(sines(), kp, kd, lim, 0.1).is_ok());
    let (_, kd, lim) = ok();
    assert_eq!(
        Patient::new(sines(), vec![1.0], kd, lim, 0.1).unwrap_err(),
        PatientError::Size {
            field: "kp",
            expected: 2,
            actual: 1
        }
    );
    type Case = (
        Vec<f64>,
        Vec<f64>,
        Vec<f64>,
        f64,
        &'static str,
        Option<usize>,
    );
    let cases: Vec<Case> = vec![
        (
            vec![1.0, -1.0],
            vec![1.0; 2],
            vec![1.0; 2],
            0.0,
            "kp",
            Some(1),
        ),
        (
            vec![1.0; 2],
            vec![f64::NAN, 1.0],
            vec![1.0; 2],
            0.0,
            "kd",
            Some(0),
        ),
        (
            vec![1.0; 2],
            vec![1.0; 2],
            vec![0.0, 1.0],
            0.0,
            "limit",
            Some(0),
        ),
        (
            vec![1.0; 2],
            vec![1.0; 2],
            vec![1.0, f64::NAN],
            0.0,
            "limit",
            Some(1),
        ),
        (vec![1.0; 2], vec![1.0; 2], vec![1.0; 2], -0.1, "lag", None),
        (
            vec![1.0; 2],
            vec![1.0; 2],
            vec![1.0; 2],
            f64::INFINITY,
            "lag",
            None,
        ),
    ];
    for (kp, kd, lim, lag, field, index) in cases {
        match Patient::new(sines(), kp, kd, lim, lag).unwrap_err() {
            PatientError::Parameter {
                field: f, index: i, ..
            } => assert_eq!((f, i), (field, index)),
            e => panic!("{e}"),
        }
    }
    // unlimited strength is allowed
    assert!(
        Patient::new(
            sines(),
            vec![1.0; 2],
            vec![1.0; 2],
            vec![f64::INFINITY; 2],
            0.0
        )
        .is_ok()
    );
    // a 3-joint patient on a 2-joint arm
    let three = Analytic {
        channels: vec![(0.0, vec![]); 3],
    };
    let p3 = Patient::new(three, vec![1.0; 3], vec![1.0; 3], vec![1.0; 3], 0.0).unwrap();
    assert!(matches!(
        PatientArm::new(model(), p3).unwrap_err(),
        PatientError::Size {
            field: "intention",
            expected: 2,
            actual: 3
        }
    ));
    let e = ErrorNormTorque::new(sines(), 2.0, -4.0, 3.0).unwrap_err();
    assert!(e.to_string().contains("k_e"), "{e}");
    assert!(ErrorNormTorque::new(sines(), f64::NAN, 4.0, 3.0).is_err());
    assert!(ErrorNormTorque::new(Analytic { channels: vec![] }, 2.0, 4.0, 3.0).is_err());
}
