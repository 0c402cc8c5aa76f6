//! The human limb of (4.4) and its coupling to an arm.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_core::{Analytic, Plant, Reference, Term};
use shri_dynamics::{Data, Model, Vec3, forward_kinematics, frame_placement, robots};
use shri_plant::*;

fn constant(x: f64, z: f64) -> Analytic {
    Analytic {
        channels: vec![(x, vec![]), (z, vec![])],
    }
}

#[test]
fn ramp_and_force_follow_4_4() {
    let limb = HumanLimb::thesis_4_4(vec![0, 2], constant(1.5, 1.0));
    assert_eq!(limb.ramp_gain(0.0), 0.0);
    assert!((limb.ramp_gain(2.0) - (1.0 - (-0.09f64 * 4.0).exp())).abs() < 1e-15);
    assert!((limb.ramp_gain(100.0) - 1.0).abs() < 1e-15);
    // at rest away from the intention: f_H = −K_in G_h (x − x_d), G_h = 201 − 200 sin 0
    let mut f = [0.0; 2];
    limb.force(3.0, &[1.1, 0.6], &[0.0, 0.0], &mut f);
    let k = limb.ramp_gain(3.0);
    assert!(
        (f[0] - k * 201.0 * 0.4).abs() < 1e-12 && (f[1] - k * 201.0 * 0.4).abs() < 1e-12,
        "{f:?}"
    );
    // moving along x at 0.5 m/s with a moving intention: relative damping
    let moving = Analytic {
        channels: vec![
            (
                1.0,
                vec![Term {
                    sine: true,
                    amplitude: 0.5,
                    omega: 1.0,
                    phase: 0.0,
                    rate: 0.0,
                }],
            ),
            (1.0, vec![]),
        ],
    };
    let limb = HumanLimb::thesis_4_4(vec![0, 2], moving.clone());
    limb.force(0.0, &[1.0, 1.0], &[0.5, 0.0], &mut f);
    assert_eq!(f, [0.0, 0.0]); // K_in(0) = 0
    limb.force(10.0, &[1.0 + 0.5 * 10f64.sin(), 1.0], &[0.5, 0.0], &mut f);
    let k = limb.ramp_gain(10.0);
    let c = k * (21.0 - 20.0 * 0.5f64.sin());
    assert!(
        (f[0] + c * (0.5 - 0.5 * 10f64.cos())).abs() < 1e-12,
        "{f:?}"
    );
    let printed = HumanLimb {
        relative_damping: false,
        ..HumanLimb::thesis_4_4(vec![0, 2], moving)
    };
    printed.force(10.0, &[1.0 + 0.5 * 10f64.sin(), 1.0], &[0.5, 0.0], &mut f);
    assert!((f[0] + c * 0.5).abs() < 1e-12);
}

#[test]
fn the_limb_pulls_a_passive_arm_to_its_intention() {
    // no gravity, no robot torque: the limb's spring and damper alone move
    // the end effector of the §4.4 arm (x–z plane) to the intended point
    let mut model = Model::from_urdf_str(robots::TWO_LINK_CH4).unwrap();
    model.set_gravity(Vec3::zeros());
    let ee = model.require_frame("ee").unwrap();
    let limb = HumanLimb::thesis_4_4(vec![0, 2], constant(1.2, 0.8));
    let arm = RigidArm::new(model.clone()).with_wrench(ee, limb.into_wrench());
    let cfg = SimConfig {
        duration: 15.0,
        mode: Mode::Continuous {
            integrator: Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(1e-9, 1e-9)),
            output_period: 0.05,
        },
        x0: vec![0.3, 1.2, 0.0, 0.0],
        xi0: vec![],
        noise: None,
        state_names: None,
        input_names: None,
    };
    let reference = Analytic {
        channels: vec![(0.0, vec![]), (0.0, vec![])],
    };
    let mut sim = Simulation::new(arm, Passive { n_outputs: 2 }, reference, cfg).unwrap();
    sim.run().unwrap();
    let q = sim.final_state()[..2].to_vec();
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &q).unwrap();
    let p = frame_placement(&model, &data, ee).unwrap().trans;
    let miss = ((p.x - 1.2).powi(2) + (p.z - 0.8).powi(2)).sqrt();
    eprintln!(
        "passive arm under the limb: end effector {:.2e} m from the intention after 15 s",
        miss
    );
    assert!(
        miss < 1e-3,
        "end effector at ({}, {}), {miss} m from the intention",
        p.x,
        p.z
    );
}

#[test]
fn task_space_view_outputs_the_end_effector_and_maps_forces_through_j_transpose() {
    // a task-space PD force F = K (x* − x) − D ẋ on the gravity-free §4.4 arm
    // brings the end effector to x* (a task-space controller sees only y)
    let mut model = Model::from_urdf_str(robots::TWO_LINK_CH4).unwrap();
    model.set_gravity(Vec3::zeros());
    let ee = model.require_frame("ee").unwrap();
    let plant = TaskSpaceArm::new(RigidArm::new(model.clone()), ee, vec![0, 2]).unwrap();
    let task_pd = FnController::new(2, |_t: f64, y: &[f64], r: &Reference, u: &mut [f64]| {
        for i in 0..2 {
            u[i] = 100.0 * (r.pos[i] - y[i]) - 20.0 * y[2 + i];
        }
        Ok(())
    });
    let cfg = SimConfig {
        duration: 10.0,
        mode: Mode::Sampled {
            period: 1e-3,
            substeps: 2,
        },
        x0: vec![0.3, 1.2, 0.0, 0.0],
        xi0: vec![],
        noise: None,
        state_names: None,
        input_names: None,
    };
    let mut sim = Simulation::new(plant, task_pd, constant(1.1, 0.6), cfg).unwrap();
    sim.run().unwrap();
    let q = sim.final_state()[..2].to_vec();
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &q).unwrap();
    let p = frame_placement(&model, &data, ee).unwrap().trans;
    assert!(
        (p.x - 1.1).abs() < 1e-6 && (p.z - 0.6).abs() < 1e-6,
        "end effector at ({}, {})",
        p.x,
        p.z
    );
    // the first trace row holds y-consistent task coordinates: x(0) = FK(q(0))
    forward_kinematics(&model, &mut data, &[0.3, 1.2]).unwrap();
    let p0 = frame_placement(&model, &data, ee).unwrap().trans;
    assert!((p0.x - (0.3f64.cos() + 1.5f64.cos())).abs() < 1e-12);
    assert!(TaskSpaceArm::new(RigidArm::new(model), ee, vec![4]).is_err());
}

#[test]
fn task_space_view_with_a_human_equals_the_arm_with_the_limb_wrench_and_reports_f_h() {
    // the same limb, once inside the task-space view and once as a wrench on
    // the joint-space arm: identical accelerations, and the view's extra
    // outputs are the limb's force at the measured task motion
    let model = Model::from_urdf_str(robots::TWO_LINK_CH4).unwrap();
    let ee = model.require_frame("ee").unwrap();
    let circle = Analytic {
        channels: vec![
            (
                1.0,
                vec![Term {
                    sine: false,
                    amplitude: 0.5,
                    omega: 1.0,
                    phase: 0.0,
                    rate: 0.0,
                }],
            ),
            (
                1.0,
                vec![Term {
                    sine: true,
                    amplitude: 0.5,
                    omega: 1.0,
                    phase: 0.0,
                    rate: 0.0,
                }],
            ),
        ],
    };
    let limb = HumanLimb::thesis_4_4(vec![0, 2], circle);
    let mut view = TaskSpaceArm::new(RigidArm::new(model.clone()), ee, vec![0, 2])
        .unwrap()
        .with_human(limb.clone())
        .unwrap();
    let mut arm = RigidArm::new(model.clone()).with_wrench(ee, limb.clone().into_wrench());
    assert_eq!(view.n_outputs(), 6);
    let x = [0.4, 1.1, -0.7, 0.9];
    let (t, f_task) = (4.0, [3.0, -2.0]);
    let (mut dx_view, mut dx_arm) = ([0.0f64; 4], [0.0f64; 4]);
    view.derivative(t, &x, &f_task, &mut dx_view);
    // τ = Jᵀ F for the arm alone
    let mut data = Data::new(&model);
    let j = shri_dynamics::frame_jacobian(
        &model,
        &mut data,
        &x[..2],
        ee,
        shri_dynamics::ReferenceFrame::LocalWorldAligned,
    )
    .unwrap()
    .clone();
    let tau: Vec<f64> = (0..2)
        .map(|c| j[(0, c)] * f_task[0] + j[(2, c)] * f_task[1])
        .collect();
    arm.derivative(t, &x, &tau, &mut dx_arm);
    for i in 0..4 {
        assert!(
            (dx_view[i] - dx_arm[i]).abs() < 1e-10,
            "dx[{i}]: view {} vs arm {}",
            dx_view[i],
            dx_arm[i]
        );
    }
    let mut y = [0.0; 6];
    view.output(t, &x, &mut y);
    let mut f = [0.0; 2];
    limb.force(t, &y[..2], &y[2..4], &mut f);
    assert!(f.iter().any(|v| v.abs() > 1.0), "a non-trivial force {f:?}");
    assert_eq!(&y[4..], &f[..]);
    // a limb with the wrong number of channels is refused
    let bad = HumanLimb::thesis_4_4(
        vec![0],
        Analytic {
            channels: vec![(1.0, vec![])],
        },
    );
    assert!(
        TaskSpaceArm::new(RigidArm::new(model), ee, vec![0, 2])
            .unwrap()
            .with_human(bad)
            .is_err()
    );
}
