//! The safety filter on chapter 2's DC-motor arm (issue 16): §2.4.1's and
//! §2.4.2's loops with their time-varying constraint (2.45), sampled at
//! 500 Hz, 1 kHz and 2 kHz, the filter commanding volts behind the motors'
//! 3 ms current lag ([`shri_blf::MotorFilter`]). Filtered, every
//! integrator substep stays inside; unfiltered (`enabled = false`), the
//! loops cross. `safety-rrp-motors-*` carry 3 % of §2.4's disturbances and
//! a plant 15 % heavier, the margins covering both; `ch2-case1-1khz` and
//! `ch2-case2-1khz` are the thesis's own loops, disturbances in full, the
//! filter on the time-delay estimate (`estimate = "time-delay"`).

use crate::common::{load, metric, run, shared};
use shri_cases::safety;

/// The share of §2.4's disturbances the file applies.
const SCALE: f64 = 0.03;

/// The scenario `name` at `rate` Hz, filtered or not.
fn at(name: &str, rate: f64, filtered: bool) -> (shri_cases::Scenario, shri_dynamics::Model) {
    let (mut s, model) = load(name);
    s.mode = shri_cases::scenario::ModeSpec::Sampled {
        period: 1.0 / rate,
        substeps: 4,
    };
    s.safety.as_mut().expect("a [safety] table").enabled = filtered;
    (s, model)
}

/// The offline checks of a `[safety]` file on §2.4's motor arm: the model
/// error's and the disturbances' shares of `abs` (§2.4's d_r, f, d_a at
/// their bounds times [`SCALE`], and in full for the record) and the
/// voltage authority of the slew at 500 Hz, 1 kHz and 2 kHz.
fn offline_checks(name: &str, slowest_period: f64) {
    let (s, model) = load(name);
    let n = model.nv();
    let spec = s.safety.clone().unwrap();
    let vmax = spec.velocity_limit.clone().unwrap();
    let q_box = safety::plan_box(&s, &safety::plan(&s, &model).unwrap(), n).unwrap();
    let motors = shri_cases::system::motor_params(&s).unwrap();
    // §2.4's disturbances at their bounds: d_r = [2 sin t, 3‖q‖, 6‖q̇‖] and
    // f = [2 sin q0, 2 cos q1, sin q2] as joint torques (for abs), d_a =
    // [e^{−2t}, 0.2 sin t, 0.5 e^{−5t}] as the current error of one period,
    // K_N |d_a| (1 − e^{−T/τₑ}) / R at the slowest rate (for the current
    // margin)
    let d_bound = |scale: f64| {
        move |q: &[f64], qd: &[f64]| {
            let nq = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            let nv = qd.iter().map(|v| v * v).sum::<f64>().sqrt();
            [2.0 + 2.0, 3.0 * nq + 2.0, 6.0 * nv + 1.0]
                .iter()
                .map(|d| d * scale)
                .collect::<Vec<f64>>()
        }
    };
    let d_current = |scale: f64| {
        let motors = motors.clone();
        move |_: &[f64], _: &[f64]| {
            [1.0, 0.2, 0.5]
                .iter()
                .zip(&motors)
                .map(|(d, m)| {
                    let e = (-slowest_period * m.resistance / m.inductance).exp();
                    scale * m.torque_constant * d * (1.0 - e) / m.resistance
                })
                .collect::<Vec<f64>>()
        }
    };
    let full = safety::disturbance_margin(&model, &q_box, &vmax, &d_bound(1.0), 2000, 3).unwrap();
    let full_c =
        safety::disturbance_margin(&model, &q_box, &vmax, &d_current(1.0), 2000, 3).unwrap();
    let need = safety::disturbance_margin(&model, &q_box, &vmax, &d_bound(SCALE), 2000, 3).unwrap();
    let need_c =
        safety::disturbance_margin(&model, &q_box, &vmax, &d_current(SCALE), 2000, 3).unwrap();
    let given_c = spec.current_margin.clone().unwrap_or(vec![0.0; n]);
    // the model's own drift over a period at the slowest rate: the
    // same torque read with the model at the next state
    let drift = safety::model_drift_margin(
        &model,
        &spec.authority,
        slowest_period,
        &q_box,
        &vmax,
        400,
        9,
    )
    .unwrap();
    let limits = shri_cases::system::filter_motors(&s).unwrap();
    let slew = spec.slew.clone().unwrap();
    // the authority at each rate of the tests (the slew's voltage tends to
    // R Σ|M| J τₑ / K_N as the period shrinks)
    let slack: Vec<Vec<f64>> = [2e-3, 1e-3, 5e-4]
        .iter()
        .map(|&t| {
            safety::motor_authority_slack(
                &model,
                &limits,
                &spec.authority,
                &slew,
                t,
                &q_box,
                &vmax,
                2000,
                4,
            )
            .unwrap()
        })
        .collect();
    // the model error's share (the plant 15 % heavier), as for arm7
    let truth = shri_cases::system::truth(&s, &model).unwrap();
    let box_bounds: Vec<shri_blf::JointBounds> = q_box
        .iter()
        .zip(&vmax)
        .map(|(&(lo, hi), &v)| shri_blf::JointBounds {
            position: Some(shri_blf::PositionBound::constant(lo, hi)),
            velocity: Some(shri_blf::VelocityBound::constant(-v, v)),
        })
        .collect();
    let c = safety::check_assumptions(
        &model,
        &truth,
        &box_bounds,
        &vmax,
        &[],
        false,
        &spec,
        1e-3,
        400,
        7,
    )
    .unwrap();
    eprintln!(
        "{name} checks: q box {q_box:.3?}; abs needed for the model error {:.2?}, 3 % of §2.4's torque disturbances {need:.2?} (given {:?}); current margin needed for 3 % of d_a {need_c:.2?} and the model's drift {drift:.2?} (given {given_c:?}); for all of §2.4's disturbances {full:.1?} and {full_c:.1?}; voltage slack at 500 Hz, 1 kHz, 2 kHz {slack:.2?} V",
        c.abs_needed, spec.absolute_margin
    );
    for j in 0..n {
        assert!(
            need[j] + c.abs_needed[j] <= spec.absolute_margin[j],
            "{name} joint {j}: disturbances {need:?} + model error {:?}",
            c.abs_needed
        );
        assert!(
            need_c[j] <= given_c[j],
            "{name} joint {j}: current margin {need_c:?}"
        );
        for s in &slack {
            assert!(s[j] >= 0.0, "{name} joint {j}: voltage authority {slack:?}");
        }
    }
}

#[test]
fn the_motor_filter_numbers_pass_the_offline_checks() {
    let _cpu = shared();
    // at the slowest rate each file is run at (the period's effects grow with it)
    offline_checks("safety-rrp-motors-1khz", 2e-3);
    offline_checks("safety-rrp-motors-case2-1khz", 1e-3);
}

/// Filtered at `rate`, the file keeps (2.45) at every substep with no
/// failed assumption and its speeds inside the filter's velocity limits;
/// unfiltered, its max |ξ| is returned.
fn holds_filtered(name: &str, rate: f64) -> f64 {
    let vmax = load(name).0.safety.unwrap().velocity_limit.unwrap();
    let (s, model) = at(name, rate, true);
    let f = run(&s, &model);
    let (s, model) = at(name, rate, false);
    let u = run(&s, &model);
    eprintln!(
        "{name} at {rate} Hz: filtered max |ξ| = {:.6} (active {:.1} %, not viable {}, saturated {}), max |e₁| after 2 s {:.4}; unfiltered max |ξ| = {:.6} (stopped at {:.3} s)",
        metric(&f, "max_abs_xi"),
        100.0 * metric(&f, "filter_active_fraction"),
        metric(&f, "filter_not_viable"),
        metric(&f, "filter_saturated"),
        metric(&f, "max_abs_e1_after_2s"),
        metric(&u, "max_abs_xi"),
        u.trace.column(0).last().unwrap_or(f64::NAN),
    );
    assert!(
        f.outcome.is_ok(),
        "{name} {rate} Hz filtered: {:?}",
        f.outcome
    );
    assert!(metric(&f, "max_abs_xi") < 1.0, "{name} {rate} Hz filtered");
    assert_eq!(metric(&f, "filter_not_viable"), 0.0, "{name} {rate} Hz");
    assert_eq!(metric(&f, "filter_saturated"), 0.0, "{name} {rate} Hz");
    // on the time-delay estimates: their measured changes stayed inside
    // the margins they replace the disturbances by
    if s_estimated(name) {
        for key in ["filter_residual_change_ratio", "filter_current_error_ratio"] {
            let r = metric(&f, key);
            eprintln!("{name} at {rate} Hz: {key} = {r:.3}");
            assert!(r < 1.0, "{name} {rate} Hz: {key} = {r}");
        }
    }
    // the disturbance margin's assumption: the speeds stayed within the
    // filter's velocity limits (at the rows)
    for (j, &vmax) in vmax.iter().enumerate() {
        let c = f
            .trace
            .column_index(&format!("qd[{}]", model.joints()[j].name))
            .unwrap();
        let peak = f.trace.column(c).fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            peak <= vmax,
            "{name} {rate} Hz joint {j}: |q̇| {peak} > {vmax}"
        );
    }
    metric(&u, "max_abs_xi")
}

#[test]
fn filtered_the_motor_arm_keeps_2_45_at_every_substep_unfiltered_it_crosses() {
    let _cpu = shared();
    // §2.4.1's loop: the negative control crosses at the case's rate and
    // below; at 2 kHz it is reported (there it comes within 1 % of the bound)
    for rate in [500.0, 1000.0, 2000.0] {
        let unfiltered = holds_filtered("safety-rrp-motors-1khz", rate);
        if rate <= 1000.0 {
            assert!(unfiltered > 1.0, "{rate} Hz unfiltered: {unfiltered}");
        }
    }
}

#[test]
fn filtered_the_tight_tube_of_2_4_2_holds_at_1_and_2_khz_and_500_hz_is_refused() {
    tube_holds_fast_and_is_refused_at_500_hz("safety-rrp-motors-case2-1khz");
}

/// §2.4.2's file `name`: kept at 1 and 2 kHz, crossed unfiltered; at
/// 500 Hz no command keeps the first period, and the start is refused
/// before it runs.
fn tube_holds_fast_and_is_refused_at_500_hz(name: &str) {
    let _cpu = shared();
    for rate in [1000.0, 2000.0] {
        let unfiltered = holds_filtered(name, rate);
        assert!(unfiltered > 1.0, "{rate} Hz unfiltered: {unfiltered}");
    }
    let (s, model) = at(name, 500.0, true);
    let e = shri_cases::system::build(&s, &model)
        .err()
        .expect("refused");
    assert!(e.to_string().contains("initial state cannot stop"), "{e}");
}

/// Whether the file's filter runs on the time-delay estimate.
fn s_estimated(name: &str) -> bool {
    load(name).0.safety.unwrap().estimate == safety::Estimate::TimeDelay
}

/// The thesis's own §2.4.1 (its disturbances in full, plant = model) on
/// the time-delay estimate: kept at every substep at 500 Hz, 1 kHz and
/// 2 kHz; unfiltered it crosses at each (ξ = −1.07 at 0.493 s at 1 kHz).
#[test]
fn filtered_the_thesis_loop_of_2_4_1_keeps_2_45_at_every_rate_unfiltered_it_crosses() {
    let _cpu = shared();
    for rate in [500.0, 1000.0, 2000.0] {
        let unfiltered = holds_filtered("ch2-case1-1khz", rate);
        assert!(unfiltered > 1.0, "{rate} Hz unfiltered: {unfiltered}");
    }
}

/// The thesis's own §2.4.2 on the estimate: kept at 1 and 2 kHz, crossed
/// unfiltered; at 500 Hz the start is refused, as for the 3 % file.
#[test]
fn filtered_the_thesis_tube_of_2_4_2_holds_at_1_and_2_khz_and_500_hz_is_refused() {
    tube_holds_fast_and_is_refused_at_500_hz("ch2-case2-1khz");
}

/// The negative control is its scenario but for the name and `enabled`;
/// the thesis-named files are the thesis's but for the mode and `[safety]`.
#[test]
fn the_unfiltered_motor_file_differs_only_in_its_name_and_the_switch() {
    for (name, thesis) in [
        ("ch2-case1-1khz", "ch2-case1"),
        ("ch2-case2-1khz", "ch2-case2"),
    ] {
        let strip = |s: &str| -> Vec<String> {
            let s = s.split("\n[mode]").collect::<Vec<_>>();
            let (head, rest) = (s[0], s.get(1).copied().unwrap_or(""));
            let body = rest.split_once("\n\n").map_or("", |(_, b)| b);
            let body = body.split("\n[safety]").next().unwrap_or("");
            head.lines()
                .chain(body.lines())
                .filter(|l| !l.starts_with('#') && !l.starts_with("name =") && !l.trim().is_empty())
                .map(String::from)
                .collect()
        };
        let (a, b) = (crate::common::text(name), crate::common::text(thesis));
        assert_eq!(strip(&a), strip(&b), "{name} against {thesis}");
    }
    for name in [
        "safety-rrp-motors-1khz",
        "safety-rrp-motors-case2-1khz",
        "ch2-case1-1khz",
        "ch2-case2-1khz",
    ] {
        let a = crate::common::text(name);
        let b = crate::common::text(&format!("{name}-unfiltered"));
        let strip = |s: &str| -> Vec<String> {
            s.lines()
                .filter(|l| {
                    !l.starts_with('#') && !l.starts_with("name =") && *l != "enabled = false"
                })
                .map(String::from)
                .collect()
        };
        assert_eq!(strip(&a), strip(&b), "{name}");
    }
}

/// The non-conflicting-bounds check: the file's velocity limits leave every
/// position bound of (2.45) room to be followed; a limit below the speed of
/// the first joint's (joint 0's) relaxing lower bound (1.8 e^{−t} + ẋ_d,
/// 3.8 rad/s at t = 0)
/// is refused before anything runs, naming the joint.
#[test]
fn velocity_limits_that_conflict_with_the_moving_bounds_are_refused() {
    let (s, model) = load("safety-rrp-motors-1khz");
    let plan = safety::plan(&s, &model).unwrap();
    let slack = safety::bounds_compatible(&s, &plan, model.nv()).unwrap();
    eprintln!("least velocity room over the moving bounds: {slack:.3?}");
    assert!(slack.iter().all(|s| *s > 0.0), "{slack:?}");
    let mut bad = s.clone();
    bad.safety.as_mut().unwrap().velocity_limit = Some(vec![3.0, 4.0, 1.5]);
    let e = shri_cases::system::build(&bad, &model)
        .err()
        .expect("refused");
    assert!(
        e.to_string().contains("joint 0's position bound moves at"),
        "{e}"
    );
}

/// The offline checks of a `[safety]` file on the time-delay estimate
/// (`estimate = "time-delay"`), on §2.4's motor arm with the thesis's
/// disturbances in full and plant = model: `abs` covers the disturbances'
/// residual change over 1.5 periods; `current_margin` the model's drift
/// over a period and `d_a`'s change over two; the slew's voltage the authority plus the
/// residual the estimate compensates (§2.4's torque disturbances through
/// `M⁻¹`, at their bounds), at 500 Hz, 1 kHz and 2 kHz.
fn offline_checks_estimated(name: &str, slowest_period: f64) {
    let (s, model) = load(name);
    let n = model.nv();
    let spec = s.safety.clone().unwrap();
    assert_eq!(spec.estimate, safety::Estimate::TimeDelay, "{name}");
    let vmax = spec.velocity_limit.clone().unwrap();
    let q_box = safety::plan_box(&s, &safety::plan(&s, &model).unwrap(), n).unwrap();
    let motors = shri_cases::system::motor_params(&s).unwrap();
    let norm = |v: &[f64]| v.iter().map(|v| v * v).sum::<f64>().sqrt();
    // d_r + f of §2.4 as joint torques, their values
    let d = |t: f64, q: &[f64], qd: &[f64]| {
        vec![
            2.0 * t.sin() + 2.0 * q[0].sin(),
            3.0 * norm(q) + 2.0 * q[1].cos(),
            6.0 * norm(qd) + q[2].sin(),
        ]
    };
    let given_c = spec.current_margin.clone().unwrap();
    // the largest acceleration the loop realises
    let accel: Vec<f64> = (0..n)
        .map(|j| {
            spec.authority[j] * (1.0 + spec.relative_margin) + spec.absolute_margin[j] + given_c[j]
        })
        .collect();
    let change = safety::residual_change_margin(
        &model,
        &q_box,
        &vmax,
        &d,
        &accel,
        slowest_period,
        s.duration,
        2000,
        5,
    )
    .unwrap();
    let drift = safety::model_drift_margin(
        &model,
        &spec.authority,
        slowest_period,
        &q_box,
        &vmax,
        400,
        9,
    )
    .unwrap();
    // d_a = [e^{−2t}, 0.2 sin t, 0.5 e^{−5t}]: |ḋ_a| ≤ [2, 0.2, 2.5] V/s,
    // over two periods, as the current's error at a period's end
    let da_change = {
        let motors = motors.clone();
        move |_: &[f64], _: &[f64]| {
            [2.0, 0.2, 2.5]
                .iter()
                .zip(&motors)
                .map(|(r, m)| {
                    let e = (-slowest_period * m.resistance / m.inductance).exp();
                    m.torque_constant * r * 2.0 * slowest_period * (1.0 - e) / m.resistance
                })
                .collect::<Vec<f64>>()
        }
    };
    let da = safety::disturbance_margin(&model, &q_box, &vmax, &da_change, 2000, 3).unwrap();
    // the residual the estimate compensates, at §2.4's bounds: the
    // currents cancel the disturbance torques (K_N I = M a + h − d) and the
    // voltages d_a
    let bound = |q: &[f64], qd: &[f64]| vec![4.0, 3.0 * norm(q) + 2.0, 6.0 * norm(qd) + 1.0];
    let residual = safety::disturbance_margin(&model, &q_box, &vmax, &bound, 2000, 3).unwrap();
    let limits = shri_cases::system::filter_motors(&s).unwrap();
    let slew = spec.slew.clone().unwrap();
    let slack: Vec<Vec<f64>> = [2e-3, 1e-3, 5e-4]
        .iter()
        .map(|&t| {
            safety::motor_authority_slack_compensating(
                &model,
                &limits,
                &spec.authority,
                &slew,
                t,
                (&q_box, &vmax),
                &bound,
                &[1.0, 0.2, 0.5],
                2000,
                4,
            )
            .unwrap()
        })
        .collect();
    eprintln!(
        "{name} checks (time-delay estimate, {:.0} Hz): abs needed for the residual's change {change:.2?} (given {:?}); current margin needed for the model's drift {drift:.2?} and d_a's change {da:.3?} (given {given_c:?}); the residual compensated {residual:.1?}; voltage slack with it at 500 Hz, 1 kHz, 2 kHz {slack:.2?} V",
        1.0 / slowest_period,
        spec.absolute_margin
    );
    for j in 0..n {
        assert!(
            change[j] <= spec.absolute_margin[j],
            "{name} joint {j}: residual change {change:?}"
        );
        assert!(
            drift[j] + da[j] <= given_c[j],
            "{name} joint {j}: current margin {drift:?} + {da:?}"
        );
        for s in &slack {
            assert!(s[j] >= 0.0, "{name} joint {j}: voltage authority {slack:?}");
        }
    }
}

#[test]
fn the_estimated_filter_numbers_pass_the_offline_checks() {
    let _cpu = shared();
    offline_checks_estimated("ch2-case1-1khz", 2e-3);
    offline_checks_estimated("ch2-case2-1khz", 1e-3);
}

/// The filtered loop on the time-delay estimates allocates nothing once
/// built: the tan-BLF controller, the model's `M(q)` and `h`, both
/// estimates, the motor filter, the plant with §2.4's disturbance
/// expressions, the substep monitor.
#[test]
fn a_run_on_the_estimates_allocates_nothing_after_setup() {
    let _cpu = shared();
    let (mut s, model) = at("ch2-case1-1khz", 1000.0, true);
    s.duration = 0.5;
    let (n, m) = crate::common::filtered_run_allocations(&s, &model);
    assert_eq!(n, 0, "{n} allocations in a run on the estimates");
    assert!(m.get("filter_calls").unwrap() > 400.0);
    assert!(m.get("filter_residual_change_ratio").unwrap() < 1.0);
    assert_eq!(m.get("filter_estimate_restarts"), Some(0.0));
}

/// The estimate differentiates the measured speed: with `[noise]` the file
/// is refused, naming the field.
#[test]
fn the_estimate_with_sensor_noise_is_refused() {
    let (mut s, model) = load("ch2-case1-1khz");
    s.noise = Some(
        toml::from_str("sigma = [0.0, 0.0, 0.0, 1e-3, 1e-3, 1e-3, 0.0, 0.0, 0.0]\nseed = 1")
            .unwrap(),
    );
    let e = shri_cases::system::build(&s, &model)
        .err()
        .expect("refused");
    assert!(e.to_string().contains("safety.estimate"), "{e}");
}
