//! Acceptance tests of the simulation core.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use shri_core::testing::{allocations, allocations_with};
use shri_core::{ControlError, Controller, Reference, ReferenceSource};
use shri_dynamics::{Data, Model, kinetic_energy, potential_energy, robots};
use shri_plant::*;

/// `q_d,i(t) = a_i + b_i sin(w t)`, with exact derivatives.
struct Sines {
    a: Vec<f64>,
    b: Vec<f64>,
    w: f64,
}
impl ReferenceSource for Sines {
    fn n_channels(&self) -> usize {
        self.a.len()
    }
    fn eval(&self, t: f64, r: &mut Reference) {
        r.t = t;
        let (s, c) = (self.w * t).sin_cos();
        for i in 0..self.a.len() {
            r.pos[i] = self.a[i] + self.b[i] * s;
            r.vel[i] = self.b[i] * self.w * c;
            r.acc[i] = -self.b[i] * self.w * self.w * s;
            r.jerk[i] = -self.b[i] * self.w.powi(3) * c;
        }
    }
}

fn still(n: usize) -> Sines {
    Sines {
        a: vec![0.0; n],
        b: vec![0.0; n],
        w: 0.0,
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

#[test]
fn free_arm_conserves_energy_under_dormand_prince() {
    // the RRP arm of §2.4 (3 DoF, a prismatic joint): 10 s free motion
    let model = Model::from_urdf_str(robots::RRP).unwrap();
    let n = model.nv();
    let arm = RigidArm::new(model.clone());
    let mut x0 = vec![0.3; n];
    x0.extend(vec![0.5; n]);
    let mut sim = Simulation::new(
        arm,
        Passive { n_outputs: n },
        still(n),
        continuous(10.0, x0, 1e-12),
    )
    .unwrap();
    sim.run().unwrap();
    let mut data = Data::new(&model);
    let tr = sim.trace();
    let mut e0 = None;
    let (mut drift, mut t_max) = (0.0f64, 0.0f64);
    for k in 0..tr.n_rows() {
        let row = tr.row(k);
        let (q, qd) = (&row[1..1 + n], &row[1 + n..1 + 2 * n]);
        let t = kinetic_energy(&model, &mut data, q, qd).unwrap();
        let e = t + potential_energy(&model, &mut data, q).unwrap();
        let e0 = *e0.get_or_insert(e);
        drift = drift.max((e - e0).abs());
        t_max = t_max.max(t);
    }
    assert!(tr.row(tr.n_rows() - 1)[0] == 10.0);
    // relative to the energy exchanged (the largest kinetic energy)
    eprintln!(
        "free RRP arm, 10 s, DP5(4) at 1e-12: energy drift {:.2e} of max T",
        drift / t_max
    );
    assert!(
        drift / t_max < 1e-8,
        "energy drift {:e} relative ({drift:e} J of {t_max} J)",
        drift / t_max
    );
}

#[test]
fn dc_motor_current_matches_the_locked_rotor_response() {
    // K_e = 0 decouples the armature from the motion: L İ + R I = V, the
    // locked-rotor equation, I(t) = V/R (1 − e^{−R t / L}).
    let model = Model::from_urdf_str(robots::TWO_LINK_CH4).unwrap();
    let m = MotorParams {
        back_emf: 0.0,
        ..MotorParams::THESIS_2_4
    };
    let arm = MotorArm::new(RigidArm::new(model), vec![m, m], vec![Saturation::None; 2]).unwrap();
    let volts = FnController::new(2, |_t: f64, _y: &[f64], _r: &Reference, u: &mut [f64]| {
        u.copy_from_slice(&[2.0, -1.0]);
        Ok(())
    });
    let mut cfg = continuous(0.02, vec![0.0; 6], 1e-11);
    cfg.mode = Mode::Continuous {
        integrator: Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(1e-11, 1e-11)),
        output_period: 1e-4,
    };
    let mut sim = Simulation::new(arm, volts, still(2), cfg).unwrap();
    sim.run().unwrap();
    let tr = sim.trace();
    let tau = m.inductance / m.resistance;
    let mut worst = 0.0f64;
    for k in 0..tr.n_rows() {
        let row = tr.row(k);
        let t = row[0];
        for (j, v) in [2.0, -1.0].iter().enumerate() {
            let analytic = v / m.resistance * (1.0 - (-t / tau).exp());
            worst = worst.max((row[1 + 4 + j] - analytic).abs());
        }
    }
    eprintln!("locked-rotor current: max error {worst:.2e} A");
    assert!(worst < 1e-9, "current error {worst:e} A");
}

#[test]
fn computed_torque_pd_reproduces_the_analytic_error_decay() {
    // exact model: ë + 2ω ė + ω² e = 0 per joint, e(t) = (e0 + (ė0 + ω e0) t) e^{−ωt}
    let model = Model::from_urdf_str(robots::TWO_LINK_CH4).unwrap();
    let w = 4.0;
    let ctrl = ComputedTorquePd::new(model.clone(), vec![w * w; 2], vec![2.0 * w; 2]).unwrap();
    let reference = Sines {
        a: vec![0.6, -0.4],
        b: vec![0.0; 2],
        w: 0.0,
    };
    let x0 = vec![0.1, 0.2, 0.5, -0.3];
    let mut sim = Simulation::new(
        RigidArm::new(model),
        ctrl,
        reference,
        continuous(3.0, x0.clone(), 1e-11),
    )
    .unwrap();
    sim.run().unwrap();
    let tr = sim.trace();
    let mut worst = 0.0f64;
    for k in 0..tr.n_rows() {
        let row = tr.row(k);
        let t = row[0];
        for j in 0..2 {
            let (e0, ed0) = ([0.6, -0.4][j] - x0[j], -x0[2 + j]);
            let analytic = (e0 + (ed0 + w * e0) * t) * (-w * t).exp();
            let e = [0.6, -0.4][j] - row[1 + j];
            worst = worst.max((e - analytic).abs());
        }
    }
    eprintln!("computed-torque PD: max deviation from the analytic decay {worst:.2e} rad");
    assert!(worst < 1e-8, "error-decay mismatch {worst:e} rad");
}

fn tracking_run(mode: Mode) -> Trace {
    let model = Model::from_urdf_str(robots::TWO_LINK_CH4).unwrap();
    let ctrl = ComputedTorquePd::new(model.clone(), vec![25.0; 2], vec![10.0; 2]).unwrap();
    let reference = Sines {
        a: vec![0.5, 0.8],
        b: vec![0.4, -0.3],
        w: 1.5,
    };
    let cfg = SimConfig {
        duration: 2.0,
        mode,
        x0: vec![0.3, 1.0, 0.0, 0.0],
        xi0: vec![],
        noise: None,
        state_names: None,
        input_names: None,
    };
    let mut sim = Simulation::new(RigidArm::new(model), ctrl, reference, cfg).unwrap();
    sim.run().unwrap();
    sim.trace().clone()
}

#[test]
fn sampled_runs_converge_to_the_continuous_one_at_first_order() {
    let cont = tracking_run(Mode::Continuous {
        integrator: Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(1e-11, 1e-11)),
        output_period: 0.01,
    });
    // compare q at the continuous run's 10 ms grid
    let diff = |period: f64| -> f64 {
        let s = tracking_run(Mode::Sampled {
            period,
            substeps: 4,
        });
        let stride = (0.01 / period).round() as usize;
        let mut worst = 0.0f64;
        for k in 0..cont.n_rows() {
            let (a, b) = (cont.row(k), s.row(k * stride));
            assert!(
                (a[0] - b[0]).abs() < 1e-9,
                "time grids differ: {} vs {}",
                a[0],
                b[0]
            );
            worst = worst.max((a[1] - b[1]).abs()).max((a[2] - b[2]).abs());
        }
        worst
    };
    let (d1, d2) = (diff(1e-3), diff(1e-4));
    let ratio = d1 / d2;
    eprintln!("sampled vs continuous: 1 kHz {d1:.3e} rad, 10 kHz {d2:.3e} rad, ratio {ratio:.2}");
    assert!(
        d1 > 1e-6,
        "1 kHz should differ visibly from continuous time: {d1:e}"
    );
    assert!(
        (7.0..14.0).contains(&ratio),
        "O(h): 1 kHz differs by {d1:e}, 10 kHz by {d2:e}, ratio {ratio}"
    );
}

/// Commands NaN from t = 0.5 s on (and says so, as a controller must).
fn nan_after_half_a_second() -> impl Controller {
    FnController::new(2, |t: f64, _y: &[f64], _r: &Reference, u: &mut [f64]| {
        u.fill(if t > 0.5 { f64::NAN } else { 0.0 });
        shri_core::check_finite_output(t, u)
    })
}

#[test]
fn non_finite_commands_and_bad_configurations_are_errors() {
    let model = Model::from_urdf_str(robots::TWO_LINK_CH4).unwrap();
    let cfg = SimConfig {
        duration: 1.0,
        mode: Mode::Sampled {
            period: 1e-3,
            substeps: 1,
        },
        x0: vec![0.0; 4],
        xi0: vec![],
        noise: None,
        state_names: None,
        input_names: None,
    };
    let mut sim = Simulation::new(
        RigidArm::new(model.clone()),
        nan_after_half_a_second(),
        still(2),
        cfg.clone(),
    )
    .unwrap();
    match sim.run() {
        Err(SimError::Control {
            t,
            source: ControlError::NonFiniteOutput { channel: 0, .. },
        }) => assert!(t > 0.5 && t < 0.502),
        other => panic!("expected a control error, got {other:?}"),
    }
    let bad = |c: SimConfig| {
        Simulation::new(
            RigidArm::new(model.clone()),
            Passive { n_outputs: 2 },
            still(2),
            c,
        )
        .err()
        .unwrap()
    };
    assert!(
        matches!(bad(SimConfig { x0: vec![0.0; 3], ..cfg.clone() }), SimError::Config(shri_core::ConfigError { ref field, .. }) if field == "x0")
    );
    assert!(
        matches!(bad(SimConfig { duration: -1.0, ..cfg.clone() }), SimError::Config(shri_core::ConfigError { ref field, .. }) if field == "duration")
    );
    assert!(
        matches!(bad(SimConfig { mode: Mode::Sampled { period: 0.0, substeps: 1 }, ..cfg.clone() }), SimError::Config(shri_core::ConfigError { ref field, .. }) if field == "period")
    );
    assert!(
        matches!(bad(SimConfig { mode: Mode::Sampled { period: 1e-3, substeps: 0 }, ..cfg.clone() }), SimError::Config(shri_core::ConfigError { ref field, .. }) if field == "substeps")
    );
    assert!(
        matches!(bad(SimConfig { x0: vec![0.0, f64::NAN, 0.0, 0.0], ..cfg.clone() }), SimError::Config(shri_core::ConfigError { ref field, .. }) if field == "x0[1]")
    );
    assert!(
        matches!(bad(SimConfig { noise: Some(Noise { sigma: vec![0.1], seed: 1 }), ..cfg.clone() }), SimError::Config(shri_core::ConfigError { ref field, .. }) if field == "noise.sigma")
    );
    // a year at 1 kHz: 3·10¹⁰ rows, refused before anything is allocated
    let year = SimConfig {
        duration: 3.2e7,
        mode: Mode::Sampled {
            period: 1e-3,
            substeps: 1,
        },
        ..cfg.clone()
    };
    let e = bad(year);
    assert!(
        matches!(&e, SimError::Config(shri_core::ConfigError { field, reason }) if field == "duration" && reason.contains("output_period")),
        "{e}"
    );
    let m = MotorParams {
        inductance: 0.0,
        resistance: 1.6,
        back_emf: 0.19,
        torque_constant: 30.0,
    };
    let e = MotorArm::new(RigidArm::new(model), vec![m, m], vec![Saturation::None; 2])
        .err()
        .unwrap();
    assert!(
        matches!(e, SimError::Config(shri_core::ConfigError { ref field, .. }) if field == "motors[0].inductance"),
        "{e}"
    );
}

/// The §2.4 RRP arm with its DC motors under computed-torque control.
fn rrp_with_motors() -> (MotorArm, ComputedTorquePd) {
    let model = Model::from_urdf_str(robots::RRP).unwrap();
    let m = MotorParams::THESIS_2_4;
    let plant = MotorArm::new(
        RigidArm::new(model.clone()),
        vec![m; 3],
        vec![Saturation::Tanh { max: 300.0 }; 3],
    )
    .unwrap();
    let ctrl = ComputedTorquePd::new(model, vec![100.0; 3], vec![20.0; 3])
        .unwrap()
        .with_motors(vec![m; 3], 5.0)
        .unwrap();
    (plant, ctrl)
}

#[test]
fn a_run_allocates_nothing_after_setup() {
    for mode in [
        Mode::Sampled {
            period: 1e-3,
            substeps: 4,
        },
        Mode::Continuous {
            integrator: Integrator::Rk4 { h: 1e-4 },
            output_period: 1e-2,
        },
        Mode::Continuous {
            integrator: Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(1e-8, 1e-8)),
            output_period: 1e-2,
        },
    ] {
        let cfg = SimConfig {
            duration: 0.5,
            mode,
            x0: vec![0.1, -0.1, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            xi0: vec![],
            noise: if matches!(mode, Mode::Sampled { .. }) {
                Some(Noise {
                    sigma: vec![1e-4; 9],
                    seed: 3,
                })
            } else {
                None
            },
            state_names: None,
            input_names: None,
        };
        let (plant, ctrl) = rrp_with_motors();
        let reference = Sines {
            a: vec![0.0; 3],
            b: vec![0.5, 0.5, 0.2],
            w: 1.0,
        };
        let mut sim = Simulation::new(plant, ctrl, reference, cfg).unwrap();
        let (n, stats) = allocations_with(|| sim.run().unwrap());
        assert_eq!(n, 0, "{mode:?}: {n} allocations in run()");
        assert!(stats.rows > 10);
    }
    // the time-varying environment of (5.33): matrices, LU and solve in buffers
    let cfg = SimConfig {
        duration: 0.5,
        mode: Mode::Sampled {
            period: 1e-3,
            substeps: 4,
        },
        x0: vec![0.1, -0.1, 0.0, 0.0],
        xi0: vec![],
        noise: None,
        state_names: None,
        input_names: None,
    };
    let mut sim = Simulation::new(
        Environment::thesis_5_5(),
        Passive { n_outputs: 2 },
        still(0),
        cfg,
    )
    .unwrap();
    let n = allocations(|| {
        sim.run().unwrap();
    });
    assert_eq!(n, 0, "environment: {n} allocations in run()");
}

/// The monitor sees the plant after every integrator step: in sampled mode
/// each substep (so a swing between two trace rows shows), in continuous
/// mode each accepted step, the last at the end of the run.
#[test]
fn the_monitor_sees_every_integrator_step() {
    use std::sync::{Arc, Mutex};
    let model = Model::from_urdf_str(robots::TWO_LINK_CH4).unwrap();
    let run = |mode: Mode| -> (usize, f64, f64, f64) {
        let cfg = SimConfig {
            duration: 3.0,
            mode,
            x0: vec![0.3, 1.0, 0.0, 0.0],
            xi0: vec![],
            noise: None,
            state_names: None,
            input_names: None,
        };
        // (calls, last t, largest |q̇₁| seen, time never decreasing)
        let seen = Arc::new(Mutex::new((0usize, f64::NEG_INFINITY, 0.0f64, true)));
        let s = Arc::clone(&seen);
        let monitor: Monitor = Box::new(move |t, x| {
            let mut g = s.lock().unwrap();
            g.3 &= t >= g.1;
            g.0 += 1;
            g.1 = t;
            g.2 = g.2.max(x[2].abs());
        });
        let mut sim = Simulation::new(
            RigidArm::new(model.clone()),
            Passive { n_outputs: 2 },
            still(2),
            cfg,
        )
        .unwrap()
        .with_monitor(monitor);
        let (n, _) = allocations_with(|| sim.run().unwrap());
        assert_eq!(n, 0, "{mode:?}: the monitored run allocated {n} times");
        let trace_max = (0..sim.trace().n_rows())
            .map(|k| sim.trace().row(k)[3].abs())
            .fold(0.0, f64::max);
        let g = *seen.lock().unwrap();
        assert!(g.3, "{mode:?}: the monitor's time went backwards");
        (g.0, g.1, g.2, trace_max)
    };
    // a 10 Hz loop with 25 substeps: 1 + 30 × 25 calls, the last at 3 s
    let (calls, last, seen, rows) = run(Mode::Sampled {
        period: 0.1,
        substeps: 25,
    });
    assert_eq!(calls, 1 + 30 * 25);
    assert!((last - 3.0).abs() < 1e-12, "last call at {last}");
    eprintln!(
        "free swing, 10 Hz rows: largest |q̇₁| {rows:.4} at the rows, {seen:.4} over the substeps"
    );
    assert!(
        seen > rows * 1.01,
        "the substeps show a faster swing than the rows: {seen} vs {rows}"
    );
    for mode in [
        Mode::Continuous {
            integrator: Integrator::Rk4 { h: 1e-3 },
            output_period: 0.1,
        },
        Mode::Continuous {
            integrator: Integrator::DormandPrince(DormandPrinceConfig::with_tolerances(1e-9, 1e-9)),
            output_period: 0.1,
        },
    ] {
        let (calls, last, seen, rows) = run(mode);
        assert!(calls > 31, "{mode:?}: {calls} calls");
        assert!((last - 3.0).abs() < 1e-12, "{mode:?}: last call at {last}");
        assert!(seen >= rows, "{mode:?}: {seen} < {rows}");
    }
}
