//! `kind = "computed-torque-pd"`: the computed-torque PD baseline
//! ([`ComputedTorquePd`], with a current loop on a DC-motor arm) on the
//! joint-space plant: the controller-free reference the thesis's
//! controllers are compared with, and the plain loop a user's own scenario
//! starts from.
//!
//! Metrics ([`tracking_metrics`]): per joint the largest tracking error,
//! the largest over the last 20 % of the run, the RMS error and the largest
//! command; with finite URDF position limits, `max_joint_limit_ratio`
//! (`|q − c|/w` for the limits' centre `c` and half-width `w`, over every
//! integrator step: above 1 is outside); with `[safety]`, the filter's
//! counters ([`crate::safety::FilterStats`]); figures: positions against references, and the commands.

use shri_core::Controller;
use shri_dynamics::{JointType, Model};
use shri_plant::{ComputedTorquePd, Metrics, Trace};
use shri_plot::PlotSpec;

use crate::CaseError;
use crate::run::{CaseRun, outcome_metrics};
use crate::scenario::{ControllerSpec, JOINT_PLANT, Scenario};
use crate::substeps::Worst;
use crate::system::{self, System, sized};

/// The baseline's closed loop.
///
/// # Errors
/// Sizes, negative gains, a current gain without motors (or motors without
/// one), and the joint-space plant's errors, naming the field.
pub fn system(sc: &Scenario, model: &Model) -> Result<System, CaseError> {
    let ControllerSpec::ComputedTorquePd {
        kp,
        kd,
        current_gain,
    } = &sc.controller
    else {
        return Err(sc.err("not a computed-torque-pd scenario"));
    };
    sc.only(JOINT_PLANT)?;
    sc.case.only(&[]).map_err(|e| sc.err(e))?;
    let n = model.nv();
    sized(sc, "controller.kp", kp, n)?;
    sized(sc, "controller.kd", kd, n)?;
    if let Some(i) = kp.iter().chain(kd).position(|g| *g < 0.0) {
        let field = if i < n {
            format!("controller.kp[{i}]")
        } else {
            format!("controller.kd[{}]", i - n)
        };
        return Err(sc.err(format!("{field}: gains must be non-negative")));
    }
    let c = ComputedTorquePd::new(model.clone(), kp.clone(), kd.clone())
        .map_err(|e| sc.err(format!("controller: {e}")))?;
    let c = match (&sc.motors, current_gain) {
        (Some(_), Some(k)) => c
            .with_motors(system::motor_params(sc)?, *k)
            .map_err(|e| sc.err(format!("controller: {e}")))?,
        (Some(_), None) => {
            return Err(sc.err("controller.current_gain: required when the plant has motors"));
        }
        (None, Some(_)) => {
            return Err(sc.err("controller.current_gain: given, but the plant has no motors"));
        }
        (None, None) => c,
    };
    let xi0 = vec![0.0; c.n_states()];
    let plant = system::joint_plant(sc, model, None)?;
    system::joint_system(sc, model, plant, c, xi0)
}

/// Runs the baseline (see the module docs).
///
/// # Errors
/// As [`system()`].
pub fn run(sc: &Scenario, model: &Model) -> Result<CaseRun, CaseError> {
    let n = model.nv();
    let sys = system(sc, model)?;
    let safety = sys.safety.clone();
    // |q − c|/w over every integrator step for each joint with finite
    // URDF position limits (centre c, half-width w: 1 is the limit)
    let limits: Vec<(f64, f64)> = model
        .joints()
        .iter()
        .map(|j| {
            let l = j.limits;
            if l.lower.is_finite() && l.upper.is_finite() {
                (0.5 * (l.lower + l.upper), 0.5 * (l.upper - l.lower))
            } else {
                (0.0, f64::INFINITY)
            }
        })
        .collect();
    let limited = limits.iter().any(|(_, w)| w.is_finite());
    let worst = Worst::new(n);
    let mut sim = sys.simulation()?;
    if limited {
        sim = sim.with_monitor(worst.monitor(move |_, x, out| {
            for (j, (c, w)) in limits.iter().enumerate() {
                out[j] = (x[j] - c) / w;
            }
        }));
    }
    let outcome = sim.run();
    let trace = sim.trace().clone();
    let mut metrics = tracking_metrics(&trace, n);
    if limited {
        worst.fold_into(&mut metrics, "max_joint_limit_ratio");
    }
    if let Some(s) = &safety {
        s.insert_into(&mut metrics);
    }
    if let Ok(stats) = &outcome {
        metrics.insert("controller_calls", stats.controller_calls as f64);
    }
    if outcome.is_err() {
        // how it stopped (a completed run's metrics are the tracking ones)
        let mut m = Metrics::default();
        outcome_metrics(&mut m, &trace, &outcome);
        for k in ["completed", "stopped_at", "stop_value"] {
            if let Some(v) = m.get(k) {
                metrics.insert(k, v);
            }
        }
    }
    Ok(CaseRun {
        name: sc.name.clone(),
        figures: figures(sc, model),
        trace,
        metrics,
        outcome,
    })
}

/// Scalar results of a joint-space tracking run whose trace has the
/// columns `t`, the plant states (positions first), one command per joint
/// and one reference per joint: per joint the largest tracking error, the
/// largest error over the last 20 % of the run, the RMS error, and the
/// largest command.
pub fn tracking_metrics(trace: &Trace, n_joints: usize) -> Metrics {
    let mut m = Metrics::default();
    let rows = trace.n_rows();
    if rows == 0 {
        return m;
    }
    let t_end = trace.row(rows - 1)[0];
    let n_states = trace.n_columns() - 1 - 2 * n_joints; // t, x, u, r
    let u0 = 1 + n_states;
    let r0 = u0 + n_joints;
    for j in 0..n_joints {
        let (mut max_e, mut max_tail, mut sum2, mut max_u) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for k in 0..rows {
            let row = trace.row(k);
            let e = (row[r0 + j] - row[1 + j]).abs();
            max_e = max_e.max(e);
            if row[0] >= 0.8 * t_end {
                max_tail = max_tail.max(e);
            }
            sum2 += e * e;
            max_u = max_u.max(row[u0 + j].abs());
        }
        m.insert(format!("max_abs_e_{j}"), max_e);
        m.insert(format!("max_abs_e_last_20pct_{j}"), max_tail);
        m.insert(format!("rms_e_{j}"), (sum2 / rows as f64).sqrt());
        m.insert(format!("max_abs_u_{j}"), max_u);
    }
    m.insert("duration", t_end);
    m.insert("rows", rows as f64);
    m
}

/// `positions.png` (positions against their references) and `inputs.png`
/// (the commands), with units by joint type.
pub fn figures(sc: &Scenario, model: &Model) -> Vec<(String, PlotSpec)> {
    let names = model.joint_names();
    let prismatic = |j: usize| model.joints()[j].joint_type == JointType::Prismatic;
    let any_prismatic = (0..names.len()).any(prismatic);
    let all_prismatic = (0..names.len()).all(prismatic);
    let motors = sc.motors.is_some();
    vec![
        (
            "positions.png".into(),
            PlotSpec {
                title: format!("{}: joint positions and references", sc.name),
                y_label: if any_prismatic {
                    "q (rad, m)".into()
                } else {
                    "q (rad)".into()
                },
                series: names
                    .iter()
                    .map(|n| (format!("q[{n}]"), format!("q {n}")))
                    .collect(),
                dashed: (0..names.len())
                    .map(|j| (format!("r[{j}]"), format!("q_d {}", names[j])))
                    .collect(),
                size: (900, 500),
                ..PlotSpec::default()
            },
        ),
        (
            "inputs.png".into(),
            PlotSpec {
                title: format!("{}: control inputs", sc.name),
                y_label: if motors {
                    "u (V)".into()
                } else if all_prismatic {
                    "f (N)".into()
                } else if any_prismatic {
                    "τ (N m, N)".into()
                } else {
                    "τ (N m)".into()
                },
                series: names
                    .iter()
                    .enumerate()
                    .map(|(j, n)| {
                        let sym = if motors {
                            "u"
                        } else if prismatic(j) {
                            "f"
                        } else {
                            "τ"
                        };
                        (format!("u[{n}]"), format!("{sym} {n}"))
                    })
                    .collect(),
                size: (900, 500),
                ..PlotSpec::default()
            },
        ),
    ]
}
