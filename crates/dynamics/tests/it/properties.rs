//! Cross-checks of the dynamics algorithms against each other, against finite
//! differences and against energy balance, for every bundled robot on seeded
//! random states.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common::*;
use nalgebra::{DMatrix, DVector};
use shri_core::rng::SplitMix64;
use shri_dynamics::*;

const SAMPLES: usize = 25;

fn crba_owned(model: &Model, data: &mut Data, q: &[f64]) -> DMatrix<f64> {
    crba(model, data, q).unwrap().clone()
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    for (name, model) in all_models() {
        let mut data = Data::new(&model);
        let mut rng = SplitMix64::new(1);
        for _ in 0..SAMPLES {
            let s = random_state(&model, &mut rng);
            let m = crba_owned(&model, &mut data, &s.q);
            assert!(
                mat_rel_err(&m, &m.transpose()) == 0.0,
                "{name}: M not symmetric"
            );
            let eig = m.clone().symmetric_eigenvalues();
            assert!(
                eig.min() > 0.0,
                "{name}: M not positive definite, eigenvalues {eig}"
            );
            // kinetic energy agrees with ½ q̇ᵀ M q̇
            let qd = DVector::from_column_slice(&s.qd);
            let t = kinetic_energy(&model, &mut data, &s.q, &s.qd).unwrap();
            let t_m = 0.5 * qd.dot(&(&m * &qd));
            assert!(
                (t - t_m).abs() <= 1e-12 * t_m.abs().max(1.0),
                "{name}: T {t} vs {t_m}"
            );
        }
    }
}

/// `mass_matrix_solve` inverts `M(q)`: `M x = b` to rounding, and it
/// agrees with ABA (`q̈ = M⁻¹(τ − b(q, q̇))`); a wrongly sized `b` is an
/// error naming it.
#[test]
fn mass_matrix_solve_inverts_m_and_agrees_with_aba() {
    for (name, model) in all_models() {
        let mut data = Data::new(&model);
        let mut rng = SplitMix64::new(5);
        for _ in 0..10 {
            let s = random_state(&model, &mut rng);
            let m = crba_owned(&model, &mut data, &s.q);
            let mut x = s.tau.clone();
            mass_matrix_solve(&model, &mut data, &s.q, &mut x).unwrap();
            let r = &m * DVector::from_column_slice(&x) - DVector::from_column_slice(&s.tau);
            let scale = s.tau.iter().fold(1.0f64, |a, t| a.max(t.abs()));
            assert!(
                r.amax() < 1e-9 * scale * m.amax().max(1.0),
                "{name}: {}",
                r.amax()
            );
            // ABA: q̈ = M⁻¹(τ − nle)
            let nle = nonlinear_effects(&model, &mut data, &s.q, &s.qd)
                .unwrap()
                .to_vec();
            let mut rhs: Vec<f64> = s.tau.iter().zip(&nle).map(|(t, b)| t - b).collect();
            mass_matrix_solve(&model, &mut data, &s.q, &mut rhs).unwrap();
            let qdd = aba(&model, &mut data, &s.q, &s.qd, &s.tau).unwrap();
            for (a, b) in rhs.iter().zip(qdd) {
                assert!((a - b).abs() < 1e-8 * (1.0 + b.abs()), "{name}: {a} vs {b}");
            }
        }
        let mut short = vec![0.0; model.nv() + 1];
        let q = vec![0.0; model.nv()];
        assert!(matches!(
            mass_matrix_solve(&model, &mut data, &q, &mut short),
            Err(Error::InputSize { .. })
        ));
    }
}

#[test]
fn rnea_and_aba_are_inverse_and_match_m_c_g() {
    for (name, model) in all_models() {
        let mut data = Data::new(&model);
        let mut rng = SplitMix64::new(2);
        for _ in 0..SAMPLES {
            let s = random_state(&model, &mut rng);
            let qdd = aba(&model, &mut data, &s.q, &s.qd, &s.tau)
                .unwrap()
                .to_vec();
            let tau_back = rnea(&model, &mut data, &s.q, &s.qd, &qdd).unwrap().to_vec();
            assert!(
                rel_err(&tau_back, &s.tau) < 1e-10,
                "{name}: RNEA(ABA(τ)) ≠ τ: {}",
                rel_err(&tau_back, &s.tau)
            );
            let tau = rnea(&model, &mut data, &s.q, &s.qd, &s.qdd)
                .unwrap()
                .to_vec();
            let qdd_back = aba(&model, &mut data, &s.q, &s.qd, &tau).unwrap().to_vec();
            assert!(
                rel_err(&qdd_back, &s.qdd) < 1e-10,
                "{name}: ABA(RNEA(q̈)) ≠ q̈"
            );

            let m = crba_owned(&model, &mut data, &s.q);
            let c = coriolis_matrix(&model, &mut data, &s.q, &s.qd)
                .unwrap()
                .clone();
            let g = DVector::from_column_slice(gravity(&model, &mut data, &s.q).unwrap());
            let qd = DVector::from_column_slice(&s.qd);
            // M·ABA(τ) + C q̇ + G = τ
            let lhs = &m * DVector::from_column_slice(&qdd) + &c * &qd + &g;
            assert!(
                rel_err(lhs.as_slice(), &s.tau) < 1e-10,
                "{name}: M·ABA + Cq̇ + G ≠ τ: {}",
                rel_err(lhs.as_slice(), &s.tau)
            );
            // RNEA(q, q̇, 0) = C q̇ + G = nonlinear effects
            let zero = vec![0.0; model.nv()];
            let b = rnea(&model, &mut data, &s.q, &s.qd, &zero)
                .unwrap()
                .to_vec();
            let cg = &c * &qd + &g;
            assert!(
                rel_err(&b, cg.as_slice()) < 1e-10,
                "{name}: RNEA(q, q̇, 0) ≠ Cq̇ + G"
            );
            let nle = nonlinear_effects(&model, &mut data, &s.q, &s.qd)
                .unwrap()
                .to_vec();
            assert!(rel_err(&nle, &b) < 1e-12, "{name}: nle ≠ RNEA(q, q̇, 0)");
            // RNEA(q, 0, 0) = G
            let g_rnea = rnea(&model, &mut data, &s.q, &zero, &zero)
                .unwrap()
                .to_vec();
            assert!(
                rel_err(&g_rnea, g.as_slice()) < 1e-12,
                "{name}: gravity ≠ RNEA(q, 0, 0)"
            );
        }
    }
}

#[test]
fn mdot_minus_two_c_is_skew_and_c_is_christoffel() {
    let h = 1e-6;
    for (name, model) in all_models() {
        let n = model.nv();
        let mut data = Data::new(&model);
        let mut rng = SplitMix64::new(3);
        for _ in 0..SAMPLES {
            let s = random_state(&model, &mut rng);
            let c = coriolis_matrix(&model, &mut data, &s.q, &s.qd)
                .unwrap()
                .clone();
            let mp = crba_owned(&model, &mut data, &axpy(&s.q, h, &s.qd));
            let mm = crba_owned(&model, &mut data, &axpy(&s.q, -h, &s.qd));
            let mdot = (mp - mm) / (2.0 * h);
            let k = &mdot - &c * 2.0;
            let skew_err = (&k + k.transpose()).amax() / mdot.amax().max(1.0);
            assert!(skew_err < 1e-7, "{name}: Ṁ − 2C not skew: {skew_err:e}");
            // Christoffel symbols from central differences of M
            let mut dm = Vec::with_capacity(n);
            for kk in 0..n {
                let mut e = vec![0.0; n];
                e[kk] = 1.0;
                let mp = crba_owned(&model, &mut data, &axpy(&s.q, h, &e));
                let mm = crba_owned(&model, &mut data, &axpy(&s.q, -h, &e));
                dm.push((mp - mm) / (2.0 * h));
            }
            let mut c_ref = DMatrix::zeros(n, n);
            for i in 0..n {
                for j in 0..n {
                    for kk in 0..n {
                        let gamma = 0.5 * (dm[kk][(i, j)] + dm[j][(i, kk)] - dm[i][(j, kk)]);
                        c_ref[(i, j)] += gamma * s.qd[kk];
                    }
                }
            }
            let err = (&c - &c_ref).amax() / c_ref.amax().max(1.0);
            assert!(err < 1e-7, "{name}: C is not the Christoffel form: {err:e}");
        }
    }
}

#[test]
fn gravity_is_gradient_of_potential_energy() {
    let h = 1e-6;
    for (name, model) in all_models() {
        let n = model.nv();
        let mut data = Data::new(&model);
        let mut rng = SplitMix64::new(4);
        for _ in 0..SAMPLES {
            let s = random_state(&model, &mut rng);
            let g = gravity(&model, &mut data, &s.q).unwrap().to_vec();
            let mut g_fd = vec![0.0; n];
            for (k, gk) in g_fd.iter_mut().enumerate() {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                let vp = potential_energy(&model, &mut data, &axpy(&s.q, h, &e)).unwrap();
                let vm = potential_energy(&model, &mut data, &axpy(&s.q, -h, &e)).unwrap();
                *gk = (vp - vm) / (2.0 * h);
            }
            assert!(
                rel_err(&g, &g_fd) < 1e-7,
                "{name}: G ≠ ∂V/∂q: {:e}",
                rel_err(&g, &g_fd)
            );
        }
    }
}

#[test]
fn power_balance_holds_along_the_motion() {
    // d(T + V)/dt = q̇ᵀτ, the derivative taken by central differences along
    // (q̇, q̈ = ABA(τ)).
    let h = 1e-6;
    for (name, model) in all_models() {
        let mut data = Data::new(&model);
        let mut rng = SplitMix64::new(5);
        for _ in 0..SAMPLES {
            let s = random_state(&model, &mut rng);
            let qdd = aba(&model, &mut data, &s.q, &s.qd, &s.tau)
                .unwrap()
                .to_vec();
            let mut energy = |sign: f64| {
                let q = axpy(&s.q, sign * h, &s.qd);
                let qd = axpy(&s.qd, sign * h, &qdd);
                kinetic_energy(&model, &mut data, &q, &qd).unwrap()
                    + potential_energy(&model, &mut data, &q).unwrap()
            };
            let de = (energy(1.0) - energy(-1.0)) / (2.0 * h);
            let power: f64 = s.qd.iter().zip(&s.tau).map(|(a, b)| a * b).sum();
            let scale = power.abs().max(1.0);
            assert!(
                (de - power).abs() < 1e-6 * scale,
                "{name}: dE/dt = {de}, q̇ᵀτ = {power}"
            );
        }
    }
}

fn rk4_step(model: &Model, data: &mut Data, q: &mut [f64], qd: &mut [f64], tau: &[f64], dt: f64) {
    let n = q.len();
    let f = |data: &mut Data, q: &[f64], qd: &[f64]| aba(model, data, q, qd, tau).unwrap().to_vec();
    let k1v = qd.to_vec();
    let k1a = f(data, q, qd);
    let q2 = axpy(q, dt / 2.0, &k1v);
    let v2 = axpy(qd, dt / 2.0, &k1a);
    let k2a = f(data, &q2, &v2);
    let q3 = axpy(q, dt / 2.0, &v2);
    let v3 = axpy(qd, dt / 2.0, &k2a);
    let k3a = f(data, &q3, &v3);
    let q4 = axpy(q, dt, &v3);
    let v4 = axpy(qd, dt, &k3a);
    let k4a = f(data, &q4, &v4);
    for i in 0..n {
        q[i] += dt / 6.0 * (k1v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
        qd[i] += dt / 6.0 * (k1a[i] + 2.0 * k2a[i] + 2.0 * k3a[i] + k4a[i]);
    }
}

#[test]
fn free_motion_conserves_energy() {
    // τ = 0, RK4 with dt = 5e-4 s for 0.5 s: the drift of T + V, relative to
    // the energy exchanged (max T), is at the integrator's level.
    for (name, model) in all_models() {
        let mut data = Data::new(&model);
        let mut rng = SplitMix64::new(6);
        let s = random_state(&model, &mut rng);
        let (mut q, mut qd) = (s.q.clone(), s.qd.clone());
        let tau = vec![0.0; model.nv()];
        let e = |data: &mut Data, q: &[f64], qd: &[f64]| {
            kinetic_energy(&model, data, q, qd).unwrap()
                + potential_energy(&model, data, q).unwrap()
        };
        let e0 = e(&mut data, &q, &qd);
        let mut t_max: f64 = 0.0;
        let mut drift: f64 = 0.0;
        for _ in 0..1000 {
            rk4_step(&model, &mut data, &mut q, &mut qd, &tau, 5e-4);
            t_max = t_max.max(kinetic_energy(&model, &mut data, &q, &qd).unwrap());
            drift = drift.max((e(&mut data, &q, &qd) - e0).abs());
        }
        assert!(
            drift < 1e-6 * t_max.max(1.0),
            "{name}: energy drift {drift:e} (max T {t_max})"
        );
    }
}

/// Angular velocity from `dR/dq · Rᵀ` (the skew part).
fn vee(w: &Mat3) -> Vec3 {
    Vec3::new(
        0.5 * (w[(2, 1)] - w[(1, 2)]),
        0.5 * (w[(0, 2)] - w[(2, 0)]),
        0.5 * (w[(1, 0)] - w[(0, 1)]),
    )
}

#[test]
fn jacobians_equal_central_differences_of_fk() {
    let h = 1e-6;
    for (name, model) in all_models() {
        let n = model.nv();
        let mut data = Data::new(&model);
        let mut rng = SplitMix64::new(7);
        for _ in 0..10 {
            let s = random_state(&model, &mut rng);
            for fid in 0..model.frames().len() {
                let frame = FrameId(fid);
                let j_lwa = frame_jacobian(
                    &model,
                    &mut data,
                    &s.q,
                    frame,
                    ReferenceFrame::LocalWorldAligned,
                )
                .unwrap()
                .clone();
                let j_w = frame_jacobian(&model, &mut data, &s.q, frame, ReferenceFrame::World)
                    .unwrap()
                    .clone();
                let j_l = frame_jacobian(&model, &mut data, &s.q, frame, ReferenceFrame::Local)
                    .unwrap()
                    .clone();
                forward_kinematics(&model, &mut data, &s.q).unwrap();
                let pose = frame_placement(&model, &data, frame).unwrap();
                let mut j_fd = DMatrix::zeros(6, n);
                for k in 0..n {
                    let mut e = vec![0.0; n];
                    e[k] = 1.0;
                    forward_kinematics(&model, &mut data, &axpy(&s.q, h, &e)).unwrap();
                    let xp = frame_placement(&model, &data, frame).unwrap();
                    forward_kinematics(&model, &mut data, &axpy(&s.q, -h, &e)).unwrap();
                    let xm = frame_placement(&model, &data, frame).unwrap();
                    let dp = (xp.trans - xm.trans) / (2.0 * h);
                    let w = vee(&((xp.rot - xm.rot) / (2.0 * h) * pose.rot.transpose()));
                    for r in 0..3 {
                        j_fd[(r, k)] = dp[r];
                        j_fd[(r + 3, k)] = w[r];
                    }
                }
                let err = mat_rel_err(&j_lwa, &j_fd);
                assert!(
                    err < 1e-8,
                    "{name} frame {}: LWA Jacobian vs FD {err:e}",
                    model.frames()[fid].name
                );
                // World = LWA with the linear part moved to the world origin
                let p = pose.trans;
                for k in 0..n {
                    let w = Vec3::new(j_lwa[(3, k)], j_lwa[(4, k)], j_lwa[(5, k)]);
                    let lin = Vec3::new(j_lwa[(0, k)], j_lwa[(1, k)], j_lwa[(2, k)]) + p.cross(&w);
                    for r in 0..3 {
                        assert!((j_w[(r, k)] - lin[r]).abs() < 1e-12, "{name}: world linear");
                        assert!(
                            (j_w[(r + 3, k)] - w[r]).abs() < 1e-15,
                            "{name}: world angular"
                        );
                    }
                    // Local = Rᵀ · LWA
                    let ll = pose.rot.transpose()
                        * Vec3::new(j_lwa[(0, k)], j_lwa[(1, k)], j_lwa[(2, k)]);
                    let la = pose.rot.transpose() * w;
                    for r in 0..3 {
                        assert!(
                            (j_l[(r, k)] - ll[r]).abs() < 1e-12
                                && (j_l[(r + 3, k)] - la[r]).abs() < 1e-12,
                            "{name}: local"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn jacobian_time_variation_equals_central_differences() {
    let h = 1e-6;
    for (name, model) in all_models() {
        let mut data = Data::new(&model);
        let mut rng = SplitMix64::new(8);
        for _ in 0..10 {
            let s = random_state(&model, &mut rng);
            for &frame in &model.leaf_links() {
                for rf in [
                    ReferenceFrame::World,
                    ReferenceFrame::LocalWorldAligned,
                    ReferenceFrame::Local,
                ] {
                    let (j, jd) =
                        frame_jacobian_time_variation(&model, &mut data, &s.q, &s.qd, frame, rf)
                            .unwrap();
                    let (j, jd) = (j.clone(), jd.clone());
                    let j0 = frame_jacobian(&model, &mut data, &s.q, frame, rf)
                        .unwrap()
                        .clone();
                    assert!(
                        mat_rel_err(&j, &j0) < 1e-15,
                        "{name}: J differs between the two functions"
                    );
                    let jp = frame_jacobian(&model, &mut data, &axpy(&s.q, h, &s.qd), frame, rf)
                        .unwrap()
                        .clone();
                    let jm = frame_jacobian(&model, &mut data, &axpy(&s.q, -h, &s.qd), frame, rf)
                        .unwrap()
                        .clone();
                    let jd_fd = (jp - jm) / (2.0 * h);
                    let err = mat_rel_err(&jd, &jd_fd);
                    assert!(err < 1e-7, "{name} {rf:?}: J̇ vs FD {err:e}");
                }
            }
        }
    }
}

/// Planar 2R in the world x–z plane (axes −y, counter-clockwise-positive):
/// `(m1, m2, l1, lc1, lc2, I1, I2)` with `I` about the COM.
fn check_two_link(name: &str, urdf: &str, p: [f64; 7]) {
    let [m1, m2, l1, lc1, lc2, i1, i2] = p;
    let g = 9.81;
    let model = Model::from_urdf_str(urdf).unwrap();
    let mut data = Data::new(&model);
    let mut rng = SplitMix64::new(9);
    for _ in 0..SAMPLES {
        let s = random_state(&model, &mut rng);
        let (q1, q2) = (s.q[0], s.q[1]);
        let (qd1, qd2) = (s.qd[0], s.qd[1]);
        let a = m1 * lc1 * lc1 + i1 + i2 + m2 * (l1 * l1 + lc2 * lc2);
        let b = m2 * l1 * lc2;
        let d = m2 * lc2 * lc2 + i2;
        let m_ref = DMatrix::from_row_slice(
            2,
            2,
            &[
                a + 2.0 * b * q2.cos(),
                d + b * q2.cos(),
                d + b * q2.cos(),
                d,
            ],
        );
        let hh = b * q2.sin();
        let c_ref = DMatrix::from_row_slice(2, 2, &[-hh * qd2, -hh * (qd1 + qd2), hh * qd1, 0.0]);
        let g_ref = [
            (m1 * lc1 + m2 * l1) * g * q1.cos() + m2 * lc2 * g * (q1 + q2).cos(),
            m2 * lc2 * g * (q1 + q2).cos(),
        ];
        let m = crba_owned(&model, &mut data, &s.q);
        assert!(mat_rel_err(&m, &m_ref) < 1e-13, "{name}: M {m} vs {m_ref}");
        let c = coriolis_matrix(&model, &mut data, &s.q, &s.qd)
            .unwrap()
            .clone();
        assert!(mat_rel_err(&c, &c_ref) < 1e-13, "{name}: C {c} vs {c_ref}");
        let gv = gravity(&model, &mut data, &s.q).unwrap().to_vec();
        assert!(
            rel_err(&gv, &g_ref) < 1e-13,
            "{name}: G {gv:?} vs {g_ref:?}"
        );
    }
}

#[test]
fn planar_two_link_arms_match_the_textbook_closed_form() {
    // parameters of crates/dynamics/robots/README.md (thesis §3.6, §4.4, §5.5, §6.6)
    check_two_link(
        "ch3",
        robots::TWO_LINK_CH3,
        [4.0, 2.0, 1.0, 0.5, 0.25, 0.2, 0.2],
    );
    check_two_link(
        "ch4",
        robots::TWO_LINK_CH4,
        [3.0, 3.0, 1.0, 0.5, 0.5, 0.25, 0.25],
    );
    check_two_link(
        "ch5",
        robots::TWO_LINK_CH5,
        [5.0, 5.0, 1.5, 0.75, 0.75, 0.9375, 0.9375],
    );
    check_two_link(
        "ch6",
        robots::TWO_LINK_CH6,
        [12.5, 8.75, 1.0, 0.5, 1.0, 1.455, 0.23],
    );
}

#[test]
fn chapter_6_arm_has_the_nominal_inertia_of_the_errata() {
    // ERRATA ch. 6: M₀ = [[v + q01 + 2 q02 cos q2, q01 + q02 cos q2], [·, q01]],
    // v = 13.33, q01 = 8.98, q02 = 8.75
    let model = Model::from_urdf_str(robots::TWO_LINK_CH6).unwrap();
    let mut data = Data::new(&model);
    let (v, q01, q02) = (13.33, 8.98, 8.75);
    let mut rng = SplitMix64::new(10);
    let mut m_min = f64::INFINITY;
    for _ in 0..SAMPLES {
        let q = random_state(&model, &mut rng).q;
        let c2 = q[1].cos();
        let m0 = DMatrix::from_row_slice(
            2,
            2,
            &[
                v + q01 + 2.0 * q02 * c2,
                q01 + q02 * c2,
                q01 + q02 * c2,
                q01,
            ],
        );
        let m = crba_owned(&model, &mut data, &q);
        assert!(mat_rel_err(&m, &m0) < 1e-13, "M {m} vs M₀ {m0}");
        m_min = m_min.min(m.symmetric_eigenvalues().min());
    }
    // ERRATA: m₀ ≈ 0.90 (the smallest eigenvalue over q2 is at q2 = ±π)
    assert!(m_min > 0.9, "smallest eigenvalue {m_min}");
}

#[test]
fn rrp_arm_matches_its_closed_form() {
    // §2.4: m = (2, 1, 0.2) kg, L1 = 0.35, L2 = 0.32 m; rods with COM at
    // mid-length, I = m L²/12; the prismatic rod (0.2 m) has its COM at
    // d = L2 + q3 from joint 2 (ERRATA ch. 2). Counter-clockwise angles in the
    // world x–z plane.
    let model = Model::from_urdf_str(robots::RRP).unwrap();
    let (m1, m2, m3, l1, l2, g) = (2.0, 1.0, 0.2, 0.35, 0.32, 9.81);
    let (lc1, lc2) = (l1 / 2.0, l2 / 2.0);
    let (i1, i2, i3) = (m1 * l1 * l1 / 12.0, m2 * l2 * l2 / 12.0, m3 * 0.04 / 12.0);
    let mut data = Data::new(&model);
    let mut rng = SplitMix64::new(11);
    for _ in 0..SAMPLES {
        let q = random_state(&model, &mut rng).q;
        let (c2, s2, c1, c12, s12) = (
            q[1].cos(),
            q[1].sin(),
            q[0].cos(),
            (q[0] + q[1]).cos(),
            (q[0] + q[1]).sin(),
        );
        let d = l2 + q[2];
        let m11 = m1 * lc1 * lc1
            + i1
            + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2)
            + i2
            + m3 * (l1 * l1 + d * d + 2.0 * l1 * d * c2)
            + i3;
        let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2 + m3 * (d * d + l1 * d * c2) + i3;
        let m22 = m2 * lc2 * lc2 + i2 + m3 * d * d + i3;
        let m13 = m3 * l1 * s2;
        let m_ref = DMatrix::from_row_slice(3, 3, &[m11, m12, m13, m12, m22, 0.0, m13, 0.0, m3]);
        let g_ref = [
            g * ((m1 * lc1 + (m2 + m3) * l1) * c1 + (m2 * lc2 + m3 * d) * c12),
            g * (m2 * lc2 + m3 * d) * c12,
            g * m3 * s12,
        ];
        let m = crba_owned(&model, &mut data, &q);
        assert!(mat_rel_err(&m, &m_ref) < 1e-13, "M {m} vs {m_ref}");
        let gv = gravity(&model, &mut data, &q).unwrap().to_vec();
        assert!(rel_err(&gv, &g_ref) < 1e-13, "G {gv:?} vs {g_ref:?}");
    }
}

#[test]
fn the_tree_has_every_joint_kind() {
    let model = Model::from_urdf_str(robots::TREE).unwrap();
    assert_eq!(model.n_joints(), 10);
    let count = |t: JointType| model.joints().iter().filter(|j| j.joint_type == t).count();
    assert_eq!(count(JointType::Continuous), 1);
    assert!(count(JointType::Prismatic) >= 1);
    assert_eq!(
        model.joints().iter().filter(|j| j.mimic.is_some()).count(),
        1
    );
    assert!(model.fixed_joints().len() >= 3);
    // several children per link: some body is the parent of two or more bodies
    let mut children = vec![0usize; model.n_joints() + 1];
    for j in model.joints() {
        children[j.parent] += 1;
    }
    assert!(children.iter().any(|&c| c >= 2));
    assert!(
        model
            .joints()
            .iter()
            .any(|j| j.axis.iter().any(|&a| a < 0.0))
    );
}

#[test]
fn scaling_every_body_scales_m_and_g_and_leaves_aba_unchanged() {
    let model = Model::from_urdf_str(robots::RRP).unwrap();
    let mut scaled = model.clone();
    for b in 1..=model.n_joints() {
        scaled.scale_body_inertia(b, 1.2).unwrap();
    }
    let (mut d0, mut d1) = (Data::new(&model), Data::new(&scaled));
    let q = [0.3, -0.7, 0.1];
    let qd = [0.2, 0.5, -0.3];
    let m0 = crba_owned(&model, &mut d0, &q);
    let m1 = crba_owned(&scaled, &mut d1, &q);
    assert!((m1 - m0 * 1.2).abs().max() < 1e-12);
    let g0 = gravity(&model, &mut d0, &q).unwrap().to_vec();
    let g1 = gravity(&scaled, &mut d1, &q).unwrap().to_vec();
    for (a, b) in g0.iter().zip(&g1) {
        assert!((b - 1.2 * a).abs() < 1e-12);
    }
    // τ scaled with the bodies gives the same accelerations
    let tau = [1.0, -2.0, 0.5];
    let a0 = aba(&model, &mut d0, &q, &qd, &tau).unwrap().to_vec();
    let tau1: Vec<f64> = tau.iter().map(|t| 1.2 * t).collect();
    let a1 = aba(&scaled, &mut d1, &q, &qd, &tau1).unwrap().to_vec();
    for (a, b) in a0.iter().zip(&a1) {
        assert!((a - b).abs() < 1e-12);
    }
    assert!(scaled.clone().scale_body_inertia(0, 1.0).is_err());
    assert!(scaled.clone().scale_body_inertia(1, -1.0).is_err());
    assert!(scaled.clone().scale_body_inertia(9, 1.0).is_err());
}
