//! No algorithm allocates once its `Data` (or solver) exists: a counting
//! global allocator (per thread, so parallel tests do not interfere) sees
//! zero allocations inside every call.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common::*;
use shri_core::rng::SplitMix64;
use shri_core::testing::allocations_with as allocations;
use shri_dynamics::ik::{DlsConfig, DlsIk, IkTarget};
use shri_dynamics::task_space::TaskSpace;
use shri_dynamics::*;

#[test]
fn the_counter_counts() {
    let (n, v) = allocations(|| vec![1.0f64; 10]);
    assert_eq!(n, 1);
    drop(v);
}

#[test]
fn no_algorithm_allocates() {
    for (name, model) in all_models() {
        let mut data = Data::new(&model);
        let s = random_state(&model, &mut SplitMix64::new(21));
        let (q, qd, qdd, tau) = (&s.q[..], &s.qd[..], &s.qdd[..], &s.tau[..]);
        let ee = *model.leaf_links().last().unwrap();
        let mut check = |what: &str, f: &mut dyn FnMut(&mut Data) -> bool| {
            let (n, ok) = allocations(|| f(&mut data));
            assert!(ok, "{name}: {what} failed");
            assert_eq!(n, 0, "{name}: {what} allocated {n} times");
        };
        check("forward_kinematics", &mut |d| {
            forward_kinematics(&model, d, q).is_ok()
        });
        check("update_frame_placements", &mut |d| {
            update_frame_placements(&model, d).is_ok_and(|p| !p.is_empty())
        });
        for rf in [
            ReferenceFrame::World,
            ReferenceFrame::LocalWorldAligned,
            ReferenceFrame::Local,
        ] {
            check("frame_jacobian", &mut |d| {
                frame_jacobian(&model, d, q, ee, rf).is_ok()
            });
            check("frame_jacobian_time_variation", &mut |d| {
                frame_jacobian_time_variation(&model, d, q, qd, ee, rf).is_ok()
            });
        }
        check("rnea", &mut |d| rnea(&model, d, q, qd, qdd).is_ok());
        check("crba", &mut |d| crba(&model, d, q).is_ok());
        let mut b = tau.to_vec();
        check("mass_matrix_solve", &mut |d| {
            mass_matrix_solve(&model, d, q, &mut b).is_ok()
        });
        check("coriolis_matrix", &mut |d| {
            coriolis_matrix(&model, d, q, qd).is_ok()
        });
        check("gravity", &mut |d| gravity(&model, d, q).is_ok());
        check("nonlinear_effects", &mut |d| {
            nonlinear_effects(&model, d, q, qd).is_ok()
        });
        check("aba", &mut |d| aba(&model, d, q, qd, tau).is_ok());
        check("kinetic_energy", &mut |d| {
            kinetic_energy(&model, d, q, qd).is_ok()
        });
        check("potential_energy", &mut |d| {
            potential_energy(&model, d, q).is_ok()
        });
    }
}

#[test]
fn a_cloned_data_does_not_allocate_either() {
    let model = Model::from_urdf_str(robots::TREE).unwrap();
    let data = Data::new(&model);
    let mut copy = data.clone();
    let q = vec![0.1; model.nv()];
    let qd = vec![0.2; model.nv()];
    let ee = model.deepest_leaf().unwrap();
    let (n, ok) = allocations(|| {
        frame_jacobian(&model, &mut copy, &q, ee, ReferenceFrame::World).is_ok()
            && frame_jacobian_time_variation(&model, &mut copy, &q, &qd, ee, ReferenceFrame::Local)
                .is_ok()
            && aba(&model, &mut copy, &q, &qd, &qd).is_ok()
    });
    assert!(ok);
    assert_eq!(n, 0, "a cloned Data allocated {n} times");
}

#[test]
fn task_space_and_ik_do_not_allocate() {
    let model = Model::from_urdf_str(robots::TWO_LINK_CH4).unwrap();
    let ee = model.require_frame("ee").unwrap();
    let mut data = Data::new(&model);
    let mut ts = TaskSpace::new(&model, ee, &[0, 2], 1e-6).unwrap();
    let (n, ok) = allocations(|| {
        ts.compute(&model, &mut data, &[0.3, 0.9], &[0.1, -0.2])
            .is_ok()
    });
    assert!(ok);
    assert_eq!(n, 0, "TaskSpace::compute allocated {n} times");

    let model = Model::from_urdf_str(robots::ARM7).unwrap();
    let ee = model.require_frame("tool0").unwrap();
    let mut data = Data::new(&model);
    let goal = vec![0.2, -0.3, 0.4, 0.5, -0.2, 0.3, 0.1];
    forward_kinematics(&model, &mut data, &goal).unwrap();
    let target = frame_placement(&model, &data, ee).unwrap();
    let mut ik = DlsIk::new(
        &model,
        DlsConfig {
            orientation: true,
            ..DlsConfig::default()
        },
    );
    let q0 = vec![0.0; 7];
    let mut q = vec![0.0; 7];
    let (n, ok) = allocations(|| {
        ik.solve(
            &model,
            &mut data,
            &IkTarget {
                frame: ee,
                position: target.trans,
                rotation: Some(target.rot),
            },
            &q0,
            &mut q,
        )
        .is_ok()
    });
    assert!(ok);
    assert_eq!(n, 0, "DlsIk::solve allocated {n} times");
}
