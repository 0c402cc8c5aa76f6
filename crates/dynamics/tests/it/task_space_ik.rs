//! Task-space dynamics and inverse kinematics.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common::*;
use nalgebra::{DMatrix, DVector};
use shri_core::rng::SplitMix64;
use shri_dynamics::ik::{DlsConfig, DlsIk, Elbow, IkTarget, two_link_ik};
use shri_dynamics::task_space::TaskSpace;
use shri_dynamics::*;

fn two_link() -> (Model, FrameId) {
    let model = Model::from_urdf_str(robots::TWO_LINK_CH4).unwrap();
    let ee = model.require_frame("ee").unwrap();
    (model, ee)
}

#[test]
fn square_task_space_matches_the_corrected_4_1_and_the_equation_of_motion() {
    let (model, ee) = two_link();
    let mut data = Data::new(&model);
    let mut ts = TaskSpace::new(&model, ee, &[0, 2], 1e-6).unwrap();
    let mut rng = SplitMix64::new(11);
    let mut checked = 0;
    while checked < 25 {
        let s = random_state(&model, &mut rng);
        if s.q[1].sin().abs() < 0.2 {
            continue; // keep away from the stretched/folded singularity
        }
        let td = ts.compute(&model, &mut data, &s.q, &s.qd).unwrap();
        let (j, jd) = (td.jacobian.clone(), td.jacobian_dot.clone());
        let (mx, cx, gx, xd) = (
            td.mass.clone(),
            td.coriolis.clone(),
            td.gravity.clone(),
            td.xd.clone(),
        );
        let m = crba(&model, &mut data, &s.q).unwrap().clone();
        let c = coriolis_matrix(&model, &mut data, &s.q, &s.qd)
            .unwrap()
            .clone();
        let g = DVector::from_column_slice(gravity(&model, &mut data, &s.q).unwrap());
        let ji = j.clone().try_inverse().unwrap();
        let jit = ji.transpose();
        // ERRATA (4.1): M = J⁻ᵀ M̄ J⁻¹, C = J⁻ᵀ (C̄ − M̄ J⁻¹ J̇) J⁻¹, G = J⁻ᵀ Ḡ
        let mx_ref = &jit * &m * &ji;
        let cx_ref = &jit * (&c - &m * &ji * &jd) * &ji;
        let gx_ref = &jit * &g;
        assert!(mat_rel_err(&mx, &mx_ref) < 1e-10, "M_x {mx} vs {mx_ref}");
        assert!(mat_rel_err(&cx, &cx_ref) < 1e-10, "C_x {cx} vs {cx_ref}");
        assert!(rel_err(gx.as_slice(), gx_ref.as_slice()) < 1e-10);
        // F = M_x ẍ + C_x ẋ + G_x with τ = Jᵀ F, ẍ = J q̈ + J̇ q̇
        let tau = DVector::from_column_slice(rnea(&model, &mut data, &s.q, &s.qd, &s.qdd).unwrap());
        let qdd = DVector::from_column_slice(&s.qdd);
        let qd = DVector::from_column_slice(&s.qd);
        let xdd = &j * &qdd + &jd * &qd;
        let f = &jit * &tau;
        let f_model = &mx * &xdd + &cx * &xd + &gx;
        assert!(rel_err(f_model.as_slice(), f.as_slice()) < 1e-9);
        checked += 1;
    }
}

#[test]
fn task_space_mdot_minus_two_c_is_skew() {
    let (model, ee) = two_link();
    let mut data = Data::new(&model);
    let mut ts = TaskSpace::new(&model, ee, &[0, 2], 1e-6).unwrap();
    let h = 1e-6;
    let s = random_state(&model, &mut SplitMix64::new(12));
    let mut mx_at = |q: &[f64]| {
        ts.compute(&model, &mut data, q, &s.qd)
            .unwrap()
            .mass
            .clone()
    };
    let mdot = (mx_at(&axpy(&s.q, h, &s.qd)) - mx_at(&axpy(&s.q, -h, &s.qd))) / (2.0 * h);
    let cx = ts
        .compute(&model, &mut data, &s.q, &s.qd)
        .unwrap()
        .coriolis
        .clone();
    let k = &mdot - cx * 2.0;
    let err = (&k + k.transpose()).amax() / mdot.amax().max(1.0);
    assert!(err < 1e-6, "Ṁ_x − 2C_x not skew: {err:e}");
}

#[test]
fn redundant_task_space_is_consistent() {
    // 3-D position task of the 7-DoF arm: M_x⁻¹ = J M⁻¹ Jᵀ, and J J̄ = I.
    let model = Model::from_urdf_str(robots::ARM7).unwrap();
    let ee = model.require_frame("tool0").unwrap();
    let mut data = Data::new(&model);
    let mut ts = TaskSpace::new(&model, ee, &[0, 1, 2], 1e-6).unwrap();
    let s = random_state(&model, &mut SplitMix64::new(13));
    let td = ts.compute(&model, &mut data, &s.q, &s.qd).unwrap();
    let (j, mx) = (td.jacobian.clone(), td.mass.clone());
    let m = crba(&model, &mut data, &s.q).unwrap().clone();
    let lambda_inv = &j * m.try_inverse().unwrap() * j.transpose();
    assert!(mat_rel_err(&(&mx * &lambda_inv), &DMatrix::identity(3, 3)) < 1e-10);
}

#[test]
fn singular_jacobian_is_an_error_naming_the_frame() {
    let (model, ee) = two_link();
    let mut data = Data::new(&model);
    let mut ts = TaskSpace::new(&model, ee, &[0, 2], 1e-3).unwrap();
    // stretched arm: q2 = 0
    match ts.compute(&model, &mut data, &[0.4, 0.0], &[0.0, 0.0]) {
        Err(Error::SingularJacobian {
            frame, sigma_min, ..
        }) => {
            assert_eq!(frame, "ee");
            assert!(sigma_min < 1e-7, "σ_min = {sigma_min}"); // √ of a round-off-level eigenvalue
        }
        other => panic!("expected SingularJacobian, got {other:?}"),
    }
    // just inside the threshold: σ_min ≈ l1 l2 |sin q2| / ‖…‖ is small but positive
    assert!(matches!(
        ts.compute(&model, &mut data, &[0.4, 1e-4], &[0.0, 0.0]),
        Err(Error::SingularJacobian { .. })
    ));
    assert!(
        ts.compute(&model, &mut data, &[0.4, 0.5], &[0.0, 0.0])
            .is_ok()
    );
    assert!(matches!(
        TaskSpace::new(&model, ee, &[0, 1, 2], 1e-3),
        Err(Error::InvalidTask { .. })
    ));
    assert!(matches!(
        TaskSpace::new(&model, ee, &[0, 0], 1e-3),
        Err(Error::InvalidTask { .. })
    ));
    assert!(matches!(
        TaskSpace::new(&model, ee, &[0, 7], 1e-3),
        Err(Error::InvalidTask { .. })
    ));
}

#[test]
fn two_link_ik_both_branches_reproduce_the_target() {
    let (model, ee) = two_link();
    let mut data = Data::new(&model);
    let mut rng = SplitMix64::new(14);
    for _ in 0..50 {
        // targets inside the annulus 0 < r < 2 (l1 = l2 = 1)
        let (r, th) = (rng.range(0.05, 1.999), rng.range(-3.1, 3.1));
        let (x, z) = (r * th.cos(), r * th.sin());
        let qp = two_link_ik(1.0, 1.0, x, z, Elbow::Positive).unwrap();
        let qn = two_link_ik(1.0, 1.0, x, z, Elbow::Negative).unwrap();
        assert!(qp[1] >= 0.0 && qn[1] <= 0.0);
        for q in [qp, qn] {
            forward_kinematics(&model, &mut data, &q).unwrap();
            let p = frame_placement(&model, &data, ee).unwrap().trans;
            assert!(
                (p.x - x).abs() < 1e-12 && (p.z - z).abs() < 1e-12,
                "FK(IK) = {p} vs ({x}, {z})"
            );
        }
    }
    assert!(matches!(
        two_link_ik(1.0, 1.0, 2.5, 0.0, Elbow::Positive),
        Err(Error::Unreachable { .. })
    ));
    assert!(matches!(
        two_link_ik(1.0, 0.5, 0.1, 0.0, Elbow::Positive),
        Err(Error::Unreachable { .. })
    ));
    assert!(matches!(
        two_link_ik(1.0, 1.0, f64::NAN, 0.0, Elbow::Positive),
        Err(Error::NonFiniteInput { .. })
    ));
}

#[test]
fn dls_ik_reaches_reachable_poses_of_the_7_dof_arm() {
    let model = Model::from_urdf_str(robots::ARM7).unwrap();
    let ee = model.require_frame("tool0").unwrap();
    let mut data = Data::new(&model);
    let mut rng = SplitMix64::new(15);
    for orientation in [false, true] {
        let mut ik = DlsIk::new(
            &model,
            DlsConfig {
                orientation,
                max_iterations: 500,
                ..DlsConfig::default()
            },
        );
        for _ in 0..10 {
            // a target made by FK of a random configuration is reachable
            let goal = random_state(&model, &mut rng).q;
            forward_kinematics(&model, &mut data, &goal).unwrap();
            let target = frame_placement(&model, &data, ee).unwrap();
            let q0: Vec<f64> = goal.iter().map(|g| g + rng.range(-0.3, 0.3)).collect();
            let q0: Vec<f64> = q0
                .iter()
                .zip(model.joints())
                .map(|(q, j)| q.clamp(j.limits.lower, j.limits.upper))
                .collect();
            let mut q = vec![0.0; model.nv()];
            let goal_pose = IkTarget {
                frame: ee,
                position: target.trans,
                rotation: Some(target.rot),
            };
            let rep = ik
                .solve(&model, &mut data, &goal_pose, &q0, &mut q)
                .unwrap();
            forward_kinematics(&model, &mut data, &q).unwrap();
            let got = frame_placement(&model, &data, ee).unwrap();
            assert!(
                (got.trans - target.trans).norm() < 1e-9,
                "position residual {}",
                rep.residual
            );
            if orientation {
                assert!((got.rot - target.rot).norm() < 1e-8);
            }
            for (qk, j) in q.iter().zip(model.joints()) {
                assert!(*qk >= j.limits.lower && *qk <= j.limits.upper);
            }
        }
    }
    // out of reach: an error with the residual, not a panic
    let mut ik = DlsIk::new(&model, DlsConfig::default());
    let mut q = vec![0.0; model.nv()];
    let far = Vec3::new(10.0, 0.0, 0.0);
    assert!(matches!(
        ik.solve(
            &model,
            &mut data,
            &IkTarget {
                frame: ee,
                position: far,
                rotation: None
            },
            &vec![0.1; model.nv()],
            &mut q
        ),
        Err(Error::NotConverged { .. })
    ));
}
