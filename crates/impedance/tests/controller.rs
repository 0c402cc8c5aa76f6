//! The chapter-4 controller on small plants whose closed loop is known, its
//! error handling, and its allocation-free control path.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_core::testing::allocations;
use shri_core::{Analytic, ControlError, Controller, Plant, Reference, Term};
use shri_impedance::*;
use shri_plant::{DormandPrinceConfig, Integrator, Mode, SimConfig, Simulation};

#[global_allocator]
static GLOBAL: shri_core::testing::CountingAllocator = shri_core::testing::CountingAllocator;

/// `n` unit masses with gravity `g` on each, `ẍ = τ + f_H − g`, and a
/// constant measured human force `f_H` (the sensor reads what acts).
struct Masses {
    n: usize,
    g: f64,
    f_h: Vec<f64>,
}

impl Plant for Masses {
    fn n_states(&self) -> usize {
        2 * self.n
    }
    fn n_inputs(&self) -> usize {
        self.n
    }
    fn n_outputs(&self) -> usize {
        3 * self.n
    }
    fn derivative(&mut self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            dx[i] = x[n + i];
            dx[n + i] = u[i] + self.f_h[i] - self.g;
        }
    }
    fn output(&mut self, _t: f64, x: &[f64], y: &mut [f64]) {
        let n = self.n;
        y[..2 * n].copy_from_slice(x);
        y[2 * n..].copy_from_slice(&self.f_h);
    }
}

fn circle() -> Analytic {
    let term = |sine| Term {
        sine,
        amplitude: 0.5,
        omega: 1.0,
        phase: 0.0,
        rate: 0.0,
    };
    Analytic {
        channels: vec![(1.0, vec![term(false)]), (1.0, vec![term(true)])],
    }
}

fn run(
    cfg: ImpedanceConfig,
    plant: Masses,
    x0: Vec<f64>,
    duration: f64,
) -> (Simulation<Masses, ImpedanceController, Analytic>, usize) {
    let reference = circle();
    let mut p = plant;
    let mut y0 = vec![0.0; 6];
    p.output(0.0, &x0, &mut y0);
    let mut r0 = Reference::new(2);
    shri_core::ReferenceSource::eval(&reference, 0.0, &mut r0);
    let c = ImpedanceController::new(cfg).unwrap();
    let xi0 = c.initial_state(&y0, &r0, &[0.0, 0.0], &[0.0, 0.0]).unwrap();
    let (_, o_xb, _, _) = c.state_layout();
    let sim_cfg = SimConfig {
        duration,
        mode: Mode::Continuous {
            integrator: Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(1e-9, 1e-9)),
            output_period: 0.01,
        },
        x0,
        xi0,
        noise: None,
        state_names: None,
        input_names: None,
    };
    let mut sim = Simulation::new(p, c, reference, sim_cfg).unwrap();
    sim.run().unwrap();
    (sim, o_xb)
}

#[test]
fn inner_loop_tracks_the_reference_model_on_unknown_masses_with_gravity() {
    // Theorem 4.1/4.2 on ẍ = τ − g (g = 9.81 unknown to the controller),
    // no human: x_b stays 0, x_m = x_d; the barrier form keeps ‖e₁‖ < κ_e
    // from ‖e₁(0)‖ = 0.566 and the error ends in a small residual set
    let cfg = ImpedanceConfig::thesis_4_4(Some(0.8), 0.5);
    let plant = Masses {
        n: 2,
        g: 9.81,
        f_h: vec![0.0, 0.0],
    };
    let (sim, o_xb) = run(cfg, plant, vec![1.1, 0.6, 0.0, 0.0], 10.0);
    let tr = sim.trace();
    let (t, x1, x2, r0, r1) = (
        tr.column(tr.column_index("t").unwrap()).collect::<Vec<_>>(),
        tr.column(tr.column_index("x[0]").unwrap())
            .collect::<Vec<_>>(),
        tr.column(tr.column_index("x[1]").unwrap())
            .collect::<Vec<_>>(),
        tr.column(tr.column_index("r[0]").unwrap())
            .collect::<Vec<_>>(),
        tr.column(tr.column_index("r[1]").unwrap())
            .collect::<Vec<_>>(),
    );
    let e = |k: usize| (r0[k] - x1[k]).hypot(r1[k] - x2[k]);
    let max_e = (0..t.len()).map(e).fold(0.0, f64::max);
    let tail = (0..t.len())
        .filter(|&k| t[k] >= 5.0)
        .map(e)
        .fold(0.0, f64::max);
    println!("max ‖e1‖ = {max_e:.4} m (κ_e = 0.8), max ‖e1‖ for t ≥ 5 s = {tail:.3e} m");
    assert!(max_e < 0.8);
    // steady state of ė_s = −K_s e_s − … with the gravity g unlearned:
    // |e_s| ≈ g/K_s ≈ 0.05, |e₁| ≈ g/(K_s K₁) ≈ 5e-3; the NN takes part of it
    assert!(tail < 9.81 / (200.0 * 10.0) * 2.0, "{tail}");
    // no human force: the reference model stays at rest
    let xi = sim.final_controller_state();
    assert!(xi[o_xb..o_xb + 4].iter().all(|v| v.abs() < 1e-12));
}

#[test]
fn reference_model_settles_at_f_over_k_and_the_robot_yields_to_the_human() {
    // a fixed impedance B = 4, K = 4 and a constant human force [2, −1] N:
    // (4.2) at rest gives x_b = f_H/K = [0.5, −0.25] m, and the robot
    // follows x_m = x_d + x_b
    let mut cfg = ImpedanceConfig::thesis_4_4(None, 0.5);
    cfg.impedance = ImpedanceLaw::Fixed {
        b: vec![4.0, 4.0],
        k: vec![4.0, 4.0],
    };
    let plant = Masses {
        n: 2,
        g: 0.0,
        f_h: vec![2.0, -1.0],
    };
    let (sim, o_xb) = run(cfg, plant, vec![1.5, 1.0, 0.0, 0.5], 20.0);
    let xi = sim.final_controller_state();
    let xb = &xi[o_xb..o_xb + 2];
    println!("x_b(20 s) = {xb:?} (expected [0.5, −0.25])");
    // critically damped, double root at −2: e^{−40}·poly(20) < 1e-12
    assert!((xb[0] - 0.5).abs() < 1e-9 && (xb[1] + 0.25).abs() < 1e-9);
}

#[test]
fn adaptive_impedance_stays_above_its_floor_and_bounded() {
    // a floor B_min = 34 N s/m close to B̂(0) ≈ 36 and a fast learning
    // rate: along the run B̂ ≥ B_min, K̂ = B̂²/4, both finite
    let mut cfg = ImpedanceConfig::thesis_4_4(Some(0.8), 34.0);
    if let ImpedanceLaw::Adaptive(o) = &mut cfg.impedance {
        o.eta = vec![0.9, 0.9];
    }
    let reference = circle();
    let mut plant = Masses {
        n: 2,
        g: 9.81,
        f_h: vec![1.0, -1.0],
    };
    let x0 = vec![1.1, 0.6, 0.0, 0.0];
    let mut y0 = vec![0.0; 6];
    plant.output(0.0, &x0, &mut y0);
    let mut r0 = Reference::new(2);
    shri_core::ReferenceSource::eval(&reference, 0.0, &mut r0);
    let c = ImpedanceController::new(cfg).unwrap();
    let xi0 = c.initial_state(&y0, &r0, &[0.0, 0.0], &[0.0, 0.0]).unwrap();
    let mut pc = c.clone();
    let mut pp = Masses {
        n: 2,
        g: 9.81,
        f_h: vec![1.0, -1.0],
    };
    let (mut py, mut pu) = ([0.0; 6], [0.0; 2]);
    let probe: shri_plant::Probe = Box::new(move |t, x, xi, _u, r, out| {
        pp.output(t, x, &mut py);
        pc.output(t, xi, &py, r, &mut pu).unwrap();
        let s = pc.signals();
        out[..2].copy_from_slice(&s.b);
        out[2] = (s.k[0] - s.b[0] * s.b[0] / 4.0).abs();
    });
    let sim_cfg = SimConfig {
        duration: 10.0,
        mode: Mode::Continuous {
            integrator: Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(1e-9, 1e-9)),
            output_period: 0.01,
        },
        x0,
        xi0,
        noise: None,
        state_names: None,
        input_names: None,
    };
    let cols = ["b1", "b2", "k_err"].map(|n| (n.to_string(), String::new()));
    let mut sim = Simulation::new(plant, c, reference, sim_cfg)
        .unwrap()
        .with_probe(cols.to_vec(), probe);
    sim.run().unwrap();
    let tr = sim.trace();
    let col = |n: &str| tr.column(tr.column_index(n).unwrap()).collect::<Vec<_>>();
    let b: Vec<f64> = col("b1").into_iter().chain(col("b2")).collect();
    let (lo, hi) = b
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, z), &v| {
            (a.min(v), z.max(v))
        });
    println!("B̂ in [{lo:.3}, {hi:.3}] N s/m (floor 34)");
    assert!(lo >= 34.0 && hi.is_finite(), "[{lo}, {hi}]");
    assert!(lo < hi, "the impedance adapts");
    assert!(col("k_err").iter().all(|&e| e < 1e-9));
}

#[test]
fn bad_inputs_give_errors_and_never_a_non_finite_command() {
    let mut c = ImpedanceController::new(ImpedanceConfig::thesis_4_4(Some(0.8), 0.5)).unwrap();
    let mut r = Reference::new(2);
    r.pos.copy_from_slice(&[1.5, 1.0]);
    let y = [1.1, 0.6, 0.0, 0.0, 0.0, 0.0];
    let xi = c.initial_state(&y, &r, &[0.0, 0.0], &[0.0, 0.0]).unwrap();
    let mut u = [7.0; 2];
    // a NaN force reading
    let bad = [1.1, 0.6, 0.0, 0.0, f64::NAN, 0.0];
    match c.output(0.1, &xi, &bad, &r, &mut u) {
        Err(ControlError::NonFiniteInput { signal, index, .. }) => {
            assert_eq!((signal, index), ("y", 4));
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(u, [7.0; 2], "the command is not touched");
    // outside the barrier during a run
    let far = [0.4, 0.2, 0.0, 0.0, 0.0, 0.0];
    match c.output(0.2, &xi, &far, &r, &mut u) {
        Err(ControlError::Infeasible { value, bound, .. }) => {
            assert!(value >= bound && bound == 0.8);
        }
        other => panic!("{other:?}"),
    }
    // the derivative of a failed evaluation is NaN, so an integrator stops
    let mut dxi = vec![0.0; xi.len()];
    c.derivative(0.2, &xi, &far, &r, &mut dxi);
    assert!(dxi.iter().all(|v| v.is_nan()));
    // a start outside the barrier is refused before the run
    assert_eq!(
        c.initial_state(&far, &r, &[0.0, 0.0], &[0.0, 0.0]),
        Err(Error::Infeasible {
            e1_norm: (1.1f64.powi(2) + 0.8f64.powi(2)).sqrt(),
            kappa_e: 0.8
        })
    );
    // wrong sizes
    assert!(matches!(
        c.output(0.0, &xi[1..], &y, &r, &mut u),
        Err(ControlError::Size { signal: "xi", .. })
    ));
}

#[test]
fn configurations_are_checked_and_name_the_field() {
    let field = |cfg: ImpedanceConfig| match ImpedanceController::new(cfg) {
        Err(Error::Config(shri_core::ConfigError { field, .. })) => field,
        other => panic!("{other:?}"),
    };
    let base = ImpedanceConfig::thesis_4_4(Some(0.8), 0.5);
    let mut c = base.clone();
    c.inner.ks[1] = 0.4; // 2K_s − 1 < 0
    assert_eq!(field(c), "inner.ks[1]");
    let mut c = base.clone();
    c.inner.kappa_e = Some(0.0);
    assert_eq!(field(c), "inner.kappa_e");
    let mut c = base.clone();
    c.inner.sigma = vec![0.1];
    assert_eq!(field(c), "inner.sigma");
    let mut c = base.clone();
    if let ImpedanceLaw::Adaptive(o) = &mut c.impedance {
        o.eta[0] = 1.5;
    }
    assert_eq!(field(c), "outer.eta[0]");
    let mut c = base.clone();
    if let ImpedanceLaw::Adaptive(o) = &mut c.impedance {
        o.b_min = 0.0;
    }
    assert_eq!(field(c), "outer.b_min");
    let mut c = base.clone();
    c.impedance = ImpedanceLaw::Fixed {
        b: vec![1.0, -1.0],
        k: vec![1.0, 1.0],
    };
    assert_eq!(field(c), "impedance.b[1]");
    // an empty centre box is refused by shri-nn, naming the network
    let mut c = base;
    c.inner.network.layout = shri_nn::CentreLayout::Diagonal { lo: 2.0, hi: 1.5 };
    match ImpedanceController::new(c) {
        Err(Error::Network { which, source }) => {
            assert_eq!(which, "inner.network");
            assert!(
                matches!(source, shri_nn::Error::EmptyBox { .. }),
                "{source}"
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_control_step_allocates_nothing() {
    for kappa in [Some(0.8), None] {
        let mut c = ImpedanceController::new(ImpedanceConfig::thesis_4_4(kappa, 0.5)).unwrap();
        let mut r = Reference::new(2);
        r.pos.copy_from_slice(&[1.5, 1.0]);
        r.vel.copy_from_slice(&[0.0, 0.5]);
        r.acc.copy_from_slice(&[-0.5, 0.0]);
        let y = [1.2, 0.8, 0.1, -0.2, 1.5, -0.7];
        let mut xi = c
            .initial_state(&y, &r, &[0.01, -0.02], &[0.0, 0.1])
            .unwrap();
        for (k, v) in xi.iter_mut().enumerate() {
            *v += 0.001 * (k % 7) as f64;
        }
        let mut u = [0.0; 2];
        let mut dxi = vec![0.0; xi.len()];
        c.output(0.0, &xi, &y, &r, &mut u).unwrap();
        let n = allocations(|| {
            for k in 0..100 {
                let t = 0.001 * k as f64;
                c.output(t, &xi, &y, &r, &mut u).unwrap();
                c.derivative(t, &xi, &y, &r, &mut dxi);
            }
        });
        assert_eq!(n, 0, "κ_e = {kappa:?}");
        assert!(u.iter().chain(&dxi).all(|v| v.is_finite()));
    }
}
