//! The environment model (5.4)/(5.24) of chapter 5.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_core::{Analytic, ControlError, Plant, Reference, ReferenceSource, Term};
use shri_plant::*;

fn constant(v: f64) -> (f64, Vec<Term>) {
    (v, Vec::new())
}

/// No reference (the environment plants below are driven open loop).
struct Nothing;
impl ReferenceSource for Nothing {
    fn n_channels(&self) -> usize {
        0
    }
    fn eval(&self, t: f64, r: &mut Reference) {
        r.t = t;
    }
}

fn continuous(duration: f64, x0: Vec<f64>, tol: f64) -> SimConfig {
    SimConfig {
        duration,
        mode: Mode::Continuous {
            integrator: Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(tol, tol)),
            output_period: 0.01,
        },
        x0,
        xi0: vec![],
        noise: None,
        state_names: None,
        input_names: None,
    }
}

/// The test trajectory `x(t) = [0.3 sin 1.3t + 0.1, 0.2 cos 0.7t]` and its
/// first two derivatives.
fn path(t: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let (s1, c1) = (1.3 * t).sin_cos();
    let (s2, c2) = (0.7 * t).sin_cos();
    (
        [0.3 * s1 + 0.1, 0.2 * c2],
        [0.39 * c1, -0.14 * s2],
        [-0.507 * s1, -0.098 * c2],
    )
}

#[test]
fn state_space_is_the_corrected_5_24_and_matches_the_derivative() {
    let mut env = Environment::thesis_5_5();
    for &t in &[0.0, 0.7, 2.3, 5.9] {
        let st = f64::sin(t);
        // (5.33) by hand, and the 2 × 2 inverse in closed form
        let m = [[st, -5.0], [-5.0, 0.3 * st]];
        let c = [[0.5 * st, -15.0], [-5.5, -1.5 * st]];
        let g = [[0.5 * st, -3.5], [-3.5, -0.5 * st]];
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let mi = [
            [m[1][1] / det, -m[0][1] / det],
            [-m[1][0] / det, m[0][0] / det],
        ];
        let mul = |a: [[f64; 2]; 2], b: [[f64; 2]; 2]| {
            let mut r = [[0.0; 2]; 2];
            for i in 0..2 {
                for j in 0..2 {
                    r[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j];
                }
            }
            r
        };
        let (mig, mic) = (mul(mi, g), mul(mi, c));
        let (mut a, mut b) = (vec![0.0; 16], vec![0.0; 8]);
        env.state_space(t, &mut a, &mut b).unwrap();
        for i in 0..2 {
            for j in 0..2 {
                assert_eq!(a[i * 4 + j], 0.0);
                assert_eq!(a[i * 4 + 2 + j], if i == j { 1.0 } else { 0.0 });
                // lower blocks in the ERRATA order: −M⁻¹G on x, −M⁻¹C on ẋ
                assert!((a[(2 + i) * 4 + j] + mig[i][j]).abs() < 1e-14, "t = {t}");
                assert!(
                    (a[(2 + i) * 4 + 2 + j] + mic[i][j]).abs() < 1e-14,
                    "t = {t}"
                );
                assert_eq!(b[i * 2 + j], 0.0);
                assert!((b[(2 + i) * 2 + j] + mi[i][j]).abs() < 1e-14, "t = {t}");
            }
        }
        // the plant's derivative is A X + B U
        let x = [0.3, -0.2, 0.5, 0.1];
        let u = [1.5, -0.7];
        let mut dx = [0.0; 4];
        env.derivative(t, &x, &u, &mut dx);
        for r in 0..4 {
            let ax: f64 = (0..4).map(|k| a[r * 4 + k] * x[k]).sum::<f64>()
                + (0..2).map(|k| b[r * 2 + k] * u[k]).sum::<f64>();
            assert!(
                (dx[r] - ax).abs() < 1e-13,
                "t = {t}, row {r}: {} vs {ax}",
                dx[r]
            );
        }
    }
}

#[test]
fn a_constant_1d_environment_is_the_analytic_damped_oscillator() {
    // 2 ẍ + 0.8 ẋ + 18 x = −f_e with f_e = 0, x(0) = 1: x = e^{−αt}(cos βt + α/β sin βt)
    let env = Environment::new(
        1,
        Analytic {
            channels: vec![constant(2.0)],
        },
        Analytic {
            channels: vec![constant(0.8)],
        },
        Analytic {
            channels: vec![constant(18.0)],
        },
    )
    .unwrap();
    let (alpha, beta) = (0.2f64, (9.0f64 - 0.04).sqrt());
    let mut sim = Simulation::new(
        env,
        Passive { n_outputs: 1 },
        Nothing,
        continuous(5.0, vec![1.0, 0.0], 1e-11),
    )
    .unwrap();
    sim.run().unwrap();
    let tr = sim.trace();
    let (ti, xi) = (
        tr.column_index("t").unwrap(),
        tr.column_index("x[0]").unwrap(),
    );
    let ts: Vec<f64> = tr.column(ti).collect();
    let xs: Vec<f64> = tr.column(xi).collect();
    let mut worst = 0.0f64;
    for (t, x) in ts.iter().zip(&xs) {
        let exact = (-alpha * t).exp() * ((beta * t).cos() + alpha / beta * (beta * t).sin());
        worst = worst.max((x - exact).abs());
    }
    assert!(ts.len() > 400);
    eprintln!("damped oscillator: worst deviation {worst:e}");
    assert!(
        worst < 1e-8,
        "worst deviation from the closed form {worst:e}"
    );
}

#[test]
fn driving_5_33_with_the_force_of_a_path_reproduces_the_path() {
    // inverse then forward: f_e(t) = −(M_e ẍ + C_e ẋ + G_e x) along a path,
    // fed back open loop into the plant, must regenerate the path (the sign
    // conventions of force(), derivative() and (5.4) agree)
    let env = Environment::thesis_5_5();
    let law_env = env.clone();
    let ctrl = FnController::new(
        2,
        move |t: f64, _y: &[f64], _r: &Reference, u: &mut [f64]| {
            let (x, xd, xdd) = path(t);
            law_env.force(t, &x, &xd, &xdd, u);
            Ok::<(), ControlError>(())
        },
    );
    let (x0, v0, _) = path(0.0);
    let cfg = continuous(3.0, vec![x0[0], x0[1], v0[0], v0[1]], 1e-12);
    let mut sim = Simulation::new(env, ctrl, Nothing, cfg).unwrap();
    sim.run().unwrap();
    let tr = sim.trace();
    let ti = tr.column_index("t").unwrap();
    let ts: Vec<f64> = tr.column(ti).collect();
    let mut worst = 0.0f64;
    for k in 0..2 {
        let c = tr.column_index(&format!("x[{k}]")).unwrap();
        for (t, x) in ts.iter().zip(tr.column(c)) {
            worst = worst.max((x - path(*t).0[k]).abs());
        }
    }
    eprintln!("(5.33) path round trip: worst deviation {worst:e}");
    assert!(worst < 1e-7, "path reproduced to {worst:e}");
}

#[test]
fn a_singular_mass_matrix_ends_the_run_with_an_error() {
    // M_e = sin t is singular at t = 0
    let env = Environment::new(
        1,
        Analytic {
            channels: vec![(
                0.0,
                vec![Term {
                    sine: true,
                    amplitude: 1.0,
                    omega: 1.0,
                    phase: 0.0,
                    rate: 0.0,
                }],
            )],
        },
        Analytic {
            channels: vec![constant(0.0)],
        },
        Analytic {
            channels: vec![constant(1.0)],
        },
    )
    .unwrap();
    let mut sim = Simulation::new(
        env,
        Passive { n_outputs: 1 },
        Nothing,
        continuous(1.0, vec![0.1, 0.0], 1e-8),
    )
    .unwrap();
    let err = sim.run().unwrap_err();
    assert!(
        matches!(err, SimError::NonFinite { signal: "dx", t, .. } if t == 0.0),
        "{err}"
    );
    let why = sim.plant().last_error().unwrap();
    assert!(
        why.contains("environment.mass") && why.contains("singular"),
        "{why}"
    );
}

#[test]
fn bad_environments_are_errors_naming_the_field() {
    let two = Analytic {
        channels: vec![constant(1.0); 4],
    };
    let three = Analytic {
        channels: vec![constant(1.0); 3],
    };
    let e = Environment::new(2, two.clone(), three, two.clone()).unwrap_err();
    assert!(e.to_string().contains("environment.damping"), "{e}");
    let mut bad = two.clone();
    bad.channels[3].0 = f64::NAN;
    let e = Environment::new(2, two.clone(), two.clone(), bad).unwrap_err();
    assert!(e.to_string().contains("environment.stiffness[1][1]"), "{e}");
    assert!(Environment::new(0, two.clone(), two.clone(), two.clone()).is_err());
    // with inertia it is no contact; state-space buffers must fit
    let e = Environment::thesis_5_5()
        .into_contact_wrench(vec![0, 2], vec![0.0; 2])
        .err()
        .unwrap();
    assert!(e.to_string().contains("environment.mass"), "{e}");
    let e = Environment::thesis_5_5()
        .state_space(0.0, &mut [0.0; 4], &mut [0.0; 8])
        .unwrap_err();
    assert!(e.to_string().contains("state_space"), "{e}");
}

#[test]
fn a_massless_environment_is_a_spring_damper_contact_wrench() {
    let zero = Analytic {
        channels: vec![constant(0.0); 4],
    };
    let damping = Analytic {
        channels: vec![constant(3.0), constant(0.0), constant(0.0), constant(4.0)],
    };
    let stiffness = Analytic {
        channels: vec![
            constant(100.0),
            constant(10.0),
            constant(10.0),
            constant(200.0),
        ],
    };
    let env = Environment::new(2, zero, damping, stiffness).unwrap();
    let w = env.into_contact_wrench(vec![0, 2], vec![0.5, 0.1]).unwrap();
    let m = FrameMotion {
        position: [0.6, 9.0, 0.0],
        velocity: [0.2, 9.0, -0.1, 0.0, 0.0, 0.0],
    };
    let w = w(1.0, &m);
    // w = C ẋ + G (x − x_rest), x − x_rest = (0.1, −0.1), ẋ = (0.2, −0.1)
    assert!((w[0] - (3.0 * 0.2 + 100.0 * 0.1 - 10.0 * 0.1)).abs() < 1e-12);
    assert!((w[2] - (4.0 * -0.1 + 10.0 * 0.1 - 200.0 * 0.1)).abs() < 1e-12);
    assert_eq!([w[1], w[3], w[4], w[5]], [0.0; 4]);
}
