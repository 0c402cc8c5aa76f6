//! The sampled-data safety filter in the loop (`[safety]`, issue 16): a
//! controller that is not the thesis's (computed-torque PD on the 7-DoF
//! arm7, with its plant 15 % heavier than its model) told to track past its
//! URDF joint limits, at 500 Hz, 1 kHz and 2 kHz. With the filter every
//! joint stays inside at every integrator substep; without it (the same
//! file with `enabled = false`) the loop leaves them.

use crate::common::{load, metric, run, shared};
use shri_cases::safety;

/// The RMS tracking error over all joints (rad).
fn rms(r: &shri_cases::CaseRun, n: usize) -> f64 {
    ((0..n)
        .map(|j| metric(r, &format!("rms_e_{j}")).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt()
}

/// The scenario at `rate` Hz, filtered or not.
fn at(rate: f64, filtered: bool) -> (shri_cases::Scenario, shri_dynamics::Model) {
    let (mut s, model) = load("safety-arm7-1khz");
    s.mode = shri_cases::scenario::ModeSpec::Sampled {
        period: 1.0 / rate,
        substeps: 4,
    };
    s.safety.as_mut().expect("a [safety] table").enabled = filtered;
    (s, model)
}

#[test]
fn the_scenarios_numbers_pass_the_assumption_check() {
    let _cpu = shared();
    let (s, model) = load("safety-arm7-1khz");
    let truth = shri_cases::system::truth(&s, &model).unwrap();
    let spec = s.safety.clone().unwrap();
    let bounds = safety::bounds(&s, &model).unwrap();
    let qd_max: Vec<f64> = model.joints().iter().map(|j| j.limits.velocity).collect();
    let c = safety::check_assumptions(
        &model,
        &truth,
        &bounds,
        &qd_max,
        s.torque_limit.as_deref().unwrap(),
        false,
        &spec,
        1e-3,
        400,
        7,
    )
    .unwrap();
    eprintln!(
        "assumption check over {} states: torque slack {:.2?} N m, abs needed {:.3?} rad/s² (given {:?})",
        c.samples, c.authority_slack, c.abs_needed, spec.absolute_margin
    );
    for j in 0..model.nv() {
        assert!(
            c.authority_slack[j] >= 0.0,
            "joint {j}: authority not deliverable: {c:?}"
        );
        assert!(
            c.abs_needed[j] <= spec.absolute_margin[j],
            "joint {j}: the absolute margin does not cover the model error: {c:?}"
        );
    }
}

#[test]
fn filtered_the_joints_stay_inside_their_limits_at_every_substep_unfiltered_they_leave() {
    let _cpu = shared();
    for rate in [500.0, 1000.0, 2000.0] {
        let (s, model) = at(rate, true);
        let f = run(&s, &model);
        let (s, model) = at(rate, false);
        let u = run(&s, &model);
        eprintln!(
            "arm7 at {rate} Hz: filtered max |q−c|/w = {:.6} (filter active {:.1} % of samples, not viable {}, saturated {}), RMS error {:.4} rad; unfiltered {:.6}, RMS error {:.4} rad",
            metric(&f, "max_joint_limit_ratio"),
            100.0 * metric(&f, "filter_active_fraction"),
            metric(&f, "filter_not_viable"),
            metric(&f, "filter_saturated"),
            rms(&f, model.nv()),
            metric(&u, "max_joint_limit_ratio"),
            rms(&u, model.nv()),
        );
        assert!(f.outcome.is_ok(), "{rate} Hz: {:?}", f.outcome);
        assert!(
            metric(&f, "max_joint_limit_ratio") < 1.0,
            "{rate} Hz filtered"
        );
        assert_eq!(metric(&f, "filter_not_viable"), 0.0);
        assert!(metric(&f, "filter_active_fraction") > 0.0);
        assert!(
            metric(&u, "max_joint_limit_ratio") > 1.0,
            "{rate} Hz unfiltered"
        );
    }
}

/// The negative control is its scenario but for the name and `enabled`.
#[test]
fn the_unfiltered_file_differs_only_in_its_name_and_the_switch() {
    let a = crate::common::text("safety-arm7-1khz");
    let b = crate::common::text("safety-arm7-1khz-unfiltered");
    let strip = |s: &str| -> Vec<String> {
        s.lines()
            .filter(|l| !l.starts_with('#') && !l.starts_with("name =") && *l != "enabled = false")
            .map(String::from)
            .collect()
    };
    assert_eq!(strip(&a), strip(&b));
    assert!(b.contains("\nenabled = false\n"));
}

/// The filtered loop allocates nothing once built: the controller, the
/// model evaluation for `M(q)` and `h`, the filter, the substep monitor.
#[test]
fn a_filtered_run_allocates_nothing_after_setup() {
    let _cpu = shared();
    let (mut s, model) = at(1000.0, true);
    s.duration = 0.5;
    let (n, m) = crate::common::filtered_run_allocations(&s, &model);
    assert_eq!(n, 0, "{n} allocations in a filtered run");
    assert!(m.get("filter_calls").unwrap() > 500.0);
}

/// Where the reference stays inside the limits the filter costs little
/// tracking: the unfiltered loop holds there too, and the RMS errors are
/// compared (the tracking cost of safety).
#[test]
fn inside_the_limits_the_filter_costs_little_tracking() {
    let _cpu = shared();
    let inside = |filtered: bool| {
        let (mut s, model) = at(1000.0, filtered);
        // joint2 and joint6 to 90 % of their limits instead of past them
        s.reference[1].terms[0].amplitude = 1.8;
        s.reference[5].terms[0].amplitude = 1.7;
        let r = run(&s, &model);
        (r, model.nv())
    };
    let ((f, n), (u, _)) = (inside(true), inside(false));
    let (rf, ru) = (rms(&f, n), rms(&u, n));
    eprintln!(
        "arm7 at 1 kHz inside the limits: filtered RMS error {rf:.5} rad (active {:.1} % of samples, max |q−c|/w {:.4}), unfiltered {ru:.5} rad (max |q−c|/w {:.4})",
        100.0 * metric(&f, "filter_active_fraction"),
        metric(&f, "max_joint_limit_ratio"),
        metric(&u, "max_joint_limit_ratio"),
    );
    assert!(metric(&u, "max_joint_limit_ratio") < 1.0);
    assert!(metric(&f, "max_joint_limit_ratio") < 1.0);
    // measured 1.14 times the nominal RMS error on this machine: "little" is
    // below 1.5 times
    assert!(rf < 1.5 * ru, "the filter costs {rf} against {ru} rad RMS");
}

// The Monte-Carlo classes (200 runs per rate) run in the report's "Safety
// when sampled" section and are checked by
// `cli::repro_all_reports_every_case_with_its_claims_and_plots`.
