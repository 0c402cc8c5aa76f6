//! The chapter-6 controller against hand computations and closed-form
//! closed loops: `P` of (6.14), the command (6.10), the laws (6.14) and
//! (6.19), the error dynamics (6.6), and every configuration refusal.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use proptest::prelude::*;
use shri_aan::*;
use shri_core::{Analytic, ControlError, Controller, Reference, Term};
use shri_dynamics::{Model, crba, rnea, robots};
use shri_nn::{Bound, CentreLayout, NetworkConfig};
use shri_plant::{DormandPrinceConfig, Integrator, Mode, RigidArm, SimConfig, Simulation};

fn model() -> Model {
    Model::from_urdf_str(robots::TWO_LINK_CH6).unwrap()
}

fn network() -> NetworkConfig {
    NetworkConfig {
        n_nodes: 30,
        width: 1.0,
        layout: CentreLayout::Diagonal { lo: -1.0, hi: 1.0 },
    }
}

fn aan(iota: f64) -> WeightLaw {
    WeightLaw::AssistAsNeeded {
        gamma: 10.0,
        iota,
        sigma: 1e-3,
    }
}

fn plain() -> WeightLaw {
    WeightLaw::Plain {
        gamma: 10.0,
        sigma: 1e-3,
    }
}

fn cfg(law: WeightLaw) -> AanConfig {
    AanConfig::with_scalar_gains(2, 3.0, 50.0, law, network())
}

fn reference(t: f64) -> Reference {
    let mut r = Reference::new(2);
    r.t = t;
    for i in 0..2 {
        r.pos[i] = t.sin();
        r.vel[i] = t.cos();
        r.acc[i] = -t.sin();
    }
    r
}

#[test]
fn p_solves_the_lyapunov_equation_and_matches_the_closed_form() {
    let c = AanController::new(model(), cfg(plain())).unwrap();
    let p = c.p();
    let n = 2;
    // PΠ + ΠᵀP + Q = 0 with Π = [[0, I], [−9I, −6I]], Q = 50 I
    let mut pi = [[0.0; 4]; 4];
    for i in 0..n {
        pi[i][n + i] = 1.0;
        pi[n + i][i] = -9.0;
        pi[n + i][n + i] = -6.0;
    }
    let mut worst = 0.0f64;
    for r in 0..4 {
        for col in 0..4 {
            let mut v = if r == col { 50.0 } else { 0.0 };
            for k in 0..4 {
                v += p[r * 4 + k] * pi[k][col] + pi[k][r] * p[k * 4 + col];
            }
            worst = worst.max(v.abs());
        }
    }
    assert!(worst < 1e-12, "Lyapunov residual {worst}");
    // per joint (scalar case, by hand): p12 = q/(2k²), p22 = (q + 2p12)/(4k),
    // p11 = 2k p12 + k² p22; k = 3, q = 50
    let p12 = 50.0 / 18.0;
    let p22 = (50.0 + 2.0 * p12) / 12.0;
    let p11 = 6.0 * p12 + 9.0 * p22;
    for i in 0..n {
        assert!((p[i * 4 + i] - p11).abs() < 1e-11);
        assert!((p[i * 4 + n + i] - p12).abs() < 1e-11);
        assert!((p[(n + i) * 4 + i] - p12).abs() < 1e-11);
        assert!((p[(n + i) * 4 + n + i] - p22).abs() < 1e-11);
        // joints decouple: no cross-joint entries
        let j = 1 - i;
        assert!(p[i * 4 + j].abs() < 1e-12);
        assert!(p[i * 4 + n + j].abs() < 1e-12);
    }
    // ζ = 2 λ_max(P)/λ_min(Q): λ_max of [[p11, p12], [p12, p22]]
    let (tr, det) = (p11 + p22, p11 * p22 - p12 * p12);
    let lmax = 0.5 * (tr + (tr * tr - 4.0 * det).sqrt());
    assert!((c.zeta() - 2.0 * lmax / 50.0).abs() < 1e-10);
}

fn weights(seed: u64, n: usize) -> Vec<f64> {
    let mut g = shri_core::rng::SplitMix64::new(seed);
    (0..n).map(|_| g.range(-2.0, 2.0)).collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// (6.10) by hand: `τ = crba(q)(q̈_d − k_v ė − k_p e + ω̂ᵀh) + rnea(q, q̇, 0)`,
    /// with `h` evaluated by hand from the centres and the width.
    #[test]
    fn command_is_computed_torque_plus_network(
        t in 0.0f64..20.0,
        de in proptest::array::uniform4(-0.5f64..0.5),
        seed in 0u64..1000,
    ) {
        let m = model();
        let mut c = AanController::new(m.clone(), cfg(aan(100.0))).unwrap();
        let r = reference(t);
        let y = [r.pos[0] + de[0], r.pos[1] + de[1], r.vel[0] + de[2], r.vel[1] + de[3]];
        let xi = weights(seed, c.n_states());
        let mut u = [0.0; 2];
        c.output(t, &xi, &y, &r, &mut u).unwrap();
        // by hand
        let z = de;
        let net = c.network();
        let mut f_hat = [0.0; 2];
        for j in 0..net.n_nodes() {
            let d2: f64 = net.centre(j).iter().zip(&z).map(|(c, z)| (z - c) * (z - c)).sum();
            let hj = (-d2 / 1.0).exp();
            for k in 0..2 {
                f_hat[k] += xi[j * 2 + k] * hj;
            }
        }
        let a: Vec<f64> = (0..2).map(|i| r.acc[i] - 6.0 * z[2 + i] - 9.0 * z[i] + f_hat[i]).collect();
        let mut data = shri_dynamics::Data::new(&m);
        let mass = crba(&m, &mut data, &y[..2]).unwrap().clone();
        let b = rnea(&m, &mut data, &y[..2], &y[2..], &[0.0, 0.0]).unwrap().to_vec();
        for i in 0..2 {
            let want = mass[(i, 0)] * a[0] + mass[(i, 1)] * a[1] + b[i];
            prop_assert!((u[i] - want).abs() < 1e-9 * (1.0 + want.abs()), "{i}: {} vs {want}", u[i]);
        }
        let mut est = [0.0; 2];
        c.estimate(t, &xi, &y, &r, &mut est).unwrap();
        for k in 0..2 {
            prop_assert!((est[k] - f_hat[k]).abs() < 1e-12 * (1.0 + f_hat[k].abs()));
        }
    }

    /// The laws by hand: plain `γ(h_j s_k − σω̂)`, `s = −Σ_i E_i P[i, n+k]`;
    /// the AAN law is the plain one minus `(γ/ι)‖E‖ h (hᵀω̂_k)/(hᵀh)`.
    #[test]
    fn laws_match_hand_computation(
        t in 0.0f64..20.0,
        de in proptest::array::uniform4(-0.5f64..0.5),
        seed in 0u64..1000,
        iota in 0.01f64..100.0,
    ) {
        let mut cp = AanController::new(model(), cfg(plain())).unwrap();
        let mut ca = AanController::new(model(), cfg(aan(iota))).unwrap();
        let r = reference(t);
        let y = [r.pos[0] + de[0], r.pos[1] + de[1], r.vel[0] + de[2], r.vel[1] + de[3]];
        let xi = weights(seed, cp.n_states());
        let (mut dp, mut da) = (vec![0.0; xi.len()], vec![0.0; xi.len()]);
        cp.derivative(t, &xi, &y, &r, &mut dp);
        ca.derivative(t, &xi, &y, &r, &mut da);
        let p = cp.p().to_vec();
        let s: Vec<f64> = (0..2).map(|k| -(0..4).map(|i| de[i] * p[i * 4 + 2 + k]).sum::<f64>()).collect();
        let net = cp.network();
        let h: Vec<f64> = (0..net.n_nodes()).map(|j| {
            let d2: f64 = net.centre(j).iter().zip(&de).map(|(c, z)| (z - c) * (z - c)).sum();
            (-d2).exp()
        }).collect();
        let hh: f64 = h.iter().map(|v| v * v).sum();
        let e_norm = de.iter().map(|v| v * v).sum::<f64>().sqrt();
        for k in 0..2 {
            let hw: f64 = (0..h.len()).map(|j| h[j] * xi[j * 2 + k]).sum();
            for j in 0..h.len() {
                let i = j * 2 + k;
                let plain = 10.0 * (h[j] * s[k] - 1e-3 * xi[i]);
                prop_assert!((dp[i] - plain).abs() < 1e-10 * (1.0 + plain.abs()));
                let forget = 10.0 / iota * e_norm * h[j] * hw / hh;
                let want = plain - forget;
                prop_assert!((da[i] - want).abs() < 1e-9 * (1.0 + want.abs()), "{i}: {} vs {want}", da[i]);
            }
        }
    }
}

/// The forgetting term of (6.19) decays the estimate itself:
/// `d f̂/dt|_forget = hᵀ(−(γ/ι)‖E‖Ωω̂) = −(γ/ι)‖E‖ f̂` (h held fixed).
#[test]
fn forgetting_decays_the_estimate_at_rate_gamma_norm_e_over_iota() {
    let iota = 2.0;
    let mut cp = AanController::new(model(), cfg(plain())).unwrap();
    let mut ca = AanController::new(model(), cfg(aan(iota))).unwrap();
    let r = reference(0.7);
    let de = [0.1, -0.05, 0.2, 0.3];
    let y = [
        r.pos[0] + de[0],
        r.pos[1] + de[1],
        r.vel[0] + de[2],
        r.vel[1] + de[3],
    ];
    let xi = weights(3, cp.n_states());
    let (mut dp, mut da) = (vec![0.0; xi.len()], vec![0.0; xi.len()]);
    cp.derivative(0.7, &xi, &y, &r, &mut dp);
    ca.derivative(0.7, &xi, &y, &r, &mut da);
    let mut h = vec![0.0; 30];
    let z = de;
    cp.network().basis(&z, &mut h);
    let mut f_hat = [0.0; 2];
    cp.estimate(0.7, &xi, &y, &r, &mut f_hat).unwrap();
    let e_norm = de.iter().map(|v| v * v).sum::<f64>().sqrt();
    for k in 0..2 {
        let rate: f64 = (0..30)
            .map(|j| h[j] * (da[j * 2 + k] - dp[j * 2 + k]))
            .sum();
        let want = -(10.0 / iota) * e_norm * f_hat[k];
        assert!((rate - want).abs() < 1e-10 * want.abs(), "{rate} vs {want}");
    }
}

/// Freezes the weights at 0: the controller is then plain computed torque.
struct Frozen(AanController);

impl Controller for Frozen {
    fn n_states(&self) -> usize {
        self.0.n_states()
    }
    fn n_outputs(&self) -> usize {
        self.0.n_outputs()
    }
    fn output(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        self.0.output(t, xi, y, r, u)
    }
    fn derivative(&mut self, _t: f64, _xi: &[f64], _y: &[f64], _r: &Reference, dxi: &mut [f64]) {
        dxi.fill(0.0);
    }
}

fn sine_reference() -> Analytic {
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

fn sim_config(n_xi: usize, duration: f64) -> SimConfig {
    SimConfig {
        duration,
        mode: Mode::Continuous {
            integrator: Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(
                1e-10, 1e-10,
            )),
            output_period: 0.01,
        },
        // §6.6: q(0) = [0.2, 0.1], q̇(0) = [0.8, 0.6]; q_d(0) = 0, q̇_d(0) = 1
        x0: vec![0.2, 0.1, 0.8, 0.6],
        xi0: vec![0.0; n_xi],
        noise: None,
        state_names: None,
        input_names: None,
    }
}

/// With the exact model, no interaction force and zero weights, (6.10) is
/// (6.5) with `F = f_h = 0`, and the error obeys (6.6)
/// `ë + k_v ė + k_p e = 0`: with `k_p = k²`, `k_v = 2k`,
/// `e(t) = (e₀ + (ė₀ + k e₀) t) e^{−kt}` per joint.
#[test]
fn known_dynamics_and_zero_weights_give_the_closed_loop_6_6() {
    let m = model();
    let c = Frozen(AanController::new(m.clone(), cfg(plain())).unwrap());
    let n_xi = c.n_states();
    let mut sim =
        Simulation::new(RigidArm::new(m), c, sine_reference(), sim_config(n_xi, 3.0)).unwrap();
    sim.run().unwrap();
    let tr = sim.trace();
    let k = 3.0;
    let (e0, ed0) = ([0.2, 0.1], [0.8 - 1.0, 0.6 - 1.0]);
    let mut worst = 0.0f64;
    for row in 0..tr.n_rows() {
        let v = tr.row(row);
        let t = v[0];
        for i in 0..2 {
            let e = v[1 + i] - t.sin();
            let want = (e0[i] + (ed0[i] + k * e0[i]) * t) * (-k * t).exp();
            worst = worst.max((e - want).abs());
        }
    }
    eprintln!("(6.6) closed loop: max |e − e_analytic| = {worst:.2e} rad over 3 s");
    assert!(worst < 1e-7, "{worst}");
}

/// With the §6.6 uncertainty (true inertia 0.8 × nominal) the frozen
/// controller leaves a tracking error that the adaptive law removes.
#[test]
fn learning_reduces_the_error_left_by_the_model_mismatch() {
    let mut truth = model();
    for b in 1..=truth.n_joints() {
        truth.scale_body_inertia(b, 0.8).unwrap();
    }
    let tail = |adapt: bool| {
        let c = AanController::new(model(), cfg(aan(100.0))).unwrap();
        let n_xi = c.n_states();
        let cfg = sim_config(n_xi, 10.0);
        let tr = if adapt {
            let mut s =
                Simulation::new(RigidArm::new(truth.clone()), c, sine_reference(), cfg).unwrap();
            s.run().unwrap();
            s.trace().clone()
        } else {
            let mut s = Simulation::new(
                RigidArm::new(truth.clone()),
                Frozen(c),
                sine_reference(),
                cfg,
            )
            .unwrap();
            s.run().unwrap();
            s.trace().clone()
        };
        let mut worst = 0.0f64;
        for row in 0..tr.n_rows() {
            let v = tr.row(row);
            if v[0] >= 5.0 {
                for i in 0..2 {
                    worst = worst.max((v[1 + i] - v[0].sin()).abs());
                }
            }
        }
        worst
    };
    let (frozen, adaptive) = (tail(false), tail(true));
    eprintln!("max |e| over 5–10 s: zero weights {frozen:.3e}, adaptive (6.19) {adaptive:.3e}");
    assert!(adaptive < frozen / 10.0, "{adaptive} vs {frozen}");
}

#[test]
fn bad_configurations_are_refused_naming_the_field() {
    let m = model();
    let refuse = |c: AanConfig| AanController::new(m.clone(), c).unwrap_err();
    // k < 0: Π has eigenvalue +3 (double)
    match refuse(AanConfig::with_scalar_gains(
        2,
        -3.0,
        50.0,
        plain(),
        network(),
    )) {
        Error::NotHurwitz { re, .. } => assert!((re - 3.0).abs() < 1e-6, "{re}"),
        e => panic!("{e}"),
    }
    // k_p = 0: eigenvalue 0, (6.7) not Hurwitz
    let mut c = cfg(plain());
    c.kp = vec![0.0; 4];
    assert!(matches!(refuse(c), Error::NotHurwitz { .. }));
    // one negative diagonal gain
    let mut c = cfg(plain());
    c.kv[3] = -1.0;
    let e = refuse(c);
    assert!(matches!(e, Error::NotHurwitz { .. }), "{e}");
    assert!(e.to_string().contains("kp, kv"), "{e}");
    // Q not symmetric
    let mut c = cfg(plain());
    c.q[1] = 0.5;
    assert!(matches!(
        refuse(c),
        Error::NotSymmetric {
            field: "q",
            row: 0,
            col: 1,
            ..
        }
    ));
    // Q symmetric but indefinite, and singular (Q ≥ 0 is not enough)
    let mut c = cfg(plain());
    c.q[0] = -1.0;
    assert_eq!(refuse(c), Error::NotPositiveDefinite { field: "q" });
    let mut c = cfg(plain());
    c.q[5] = 0.0;
    assert_eq!(refuse(c), Error::NotPositiveDefinite { field: "q" });
    // sizes
    let mut c = cfg(plain());
    c.kp.pop();
    assert_eq!(
        refuse(c),
        Error::Size {
            field: "kp",
            expected: 4,
            actual: 3
        }
    );
    let mut c = cfg(plain());
    c.q = vec![1.0; 4];
    assert!(matches!(refuse(c), Error::Size { field: "q", .. }));
    // non-finite
    let mut c = cfg(plain());
    c.kv[0] = f64::NAN;
    assert!(matches!(
        refuse(c),
        Error::NonFinite {
            field: "kv",
            index: 0,
            ..
        }
    ));
    let mut c = cfg(plain());
    c.initial_weight = f64::INFINITY;
    assert!(matches!(
        refuse(c),
        Error::NonFinite {
            field: "initial_weight",
            ..
        }
    ));
    // the law's gains
    for (law, field) in [
        (
            WeightLaw::Plain {
                gamma: 0.0,
                sigma: 0.0,
            },
            "law.gamma",
        ),
        (
            WeightLaw::Plain {
                gamma: 1.0,
                sigma: -1.0,
            },
            "law.sigma",
        ),
        (aan(0.0), "law.iota"),
        (aan(f64::NAN), "law.iota"),
        (
            WeightLaw::AssistAsNeeded {
                gamma: -1.0,
                iota: 1.0,
                sigma: 0.0,
            },
            "law.gamma",
        ),
    ] {
        match refuse(cfg(law)) {
            Error::Gain { field: f, .. } => assert_eq!(f, field),
            e => panic!("{e}"),
        }
    }
    // the network
    let mut c = cfg(plain());
    c.network.width = 0.0;
    assert!(matches!(refuse(c), Error::Network(_)));
    let mut c = cfg(plain());
    c.network.layout = CentreLayout::Random {
        lo: Bound::Each(vec![-1.0; 3]),
        hi: Bound::Each(vec![1.0; 3]),
        seed: 1,
    };
    assert!(matches!(refuse(c), Error::Network(_)));
    // a 3-joint configuration on a 2-joint model
    let c3 = AanConfig::with_scalar_gains(3, 3.0, 50.0, plain(), network());
    assert!(matches!(refuse(c3), Error::Size { field: "kp", .. }));
    // and validate() says the same without a model
    assert!(cfg(plain()).validate(2).is_ok());
    assert!(cfg(plain()).validate(3).is_err());
}

#[test]
fn non_finite_or_missized_inputs_are_refused_never_commanded() {
    let mut c = AanController::new(model(), cfg(aan(100.0))).unwrap();
    let xi = c.initial_state();
    let r = reference(0.3);
    let y = [0.2, 0.1, 0.8, 0.6];
    let mut u = [0.0; 2];
    let mut dxi = vec![0.0; xi.len()];
    for (i, bad) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY]
        .iter()
        .enumerate()
    {
        let mut yb = y;
        yb[i] = *bad;
        u = [7.0; 2];
        match c.output(0.3, &xi, &yb, &r, &mut u) {
            Err(ControlError::NonFiniteInput {
                signal: "y", index, ..
            }) => assert_eq!(index, i),
            other => panic!("{other:?}"),
        }
        assert_eq!(u, [7.0; 2], "the command buffer is untouched");
        c.derivative(0.3, &xi, &yb, &r, &mut dxi);
        assert!(dxi.iter().all(|v| v.is_nan()));
    }
    let mut rb = r.clone();
    rb.acc[1] = f64::NAN;
    assert!(matches!(
        c.output(0.3, &xi, &y, &rb, &mut u),
        Err(ControlError::NonFiniteInput {
            signal: "r.acc",
            index: 1,
            ..
        })
    ));
    let mut xb = xi.clone();
    xb[5] = f64::NAN;
    assert!(matches!(
        c.output(0.3, &xb, &y, &r, &mut u),
        Err(ControlError::NonFiniteInput {
            signal: "xi",
            index: 5,
            ..
        })
    ));
    // weights so large that f̂ overflows: refused, not commanded
    let huge = vec![1e308; xi.len()];
    assert!(matches!(
        c.output(0.3, &huge, &y, &r, &mut u),
        Err(ControlError::NonFiniteOutput { .. })
    ));
    assert!(matches!(
        c.output(0.3, &xi, &y[..3], &r, &mut u),
        Err(ControlError::Size { signal: "y", .. })
    ));
    assert!(matches!(
        c.output(0.3, &xi[1..], &y, &r, &mut u),
        Err(ControlError::Size { signal: "xi", .. })
    ));
    // and a good step works
    c.output(0.3, &xi, &y, &r, &mut u).unwrap();
    assert!(u.iter().all(|v| v.is_finite()));
}
