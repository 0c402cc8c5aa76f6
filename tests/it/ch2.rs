//! Chapter 2 case studies (§2.4.1, §2.4.2): the properties the thesis claims,
//! asserted with the measured margins printed (`--nocapture`).

use shri_cases::scenario::ModeSpec;

use crate::common::{load, metric, out_dir, run};

#[test]
fn case1_never_crosses_the_constraints_and_converges_within_2s() {
    let _cpu = crate::common::shared();
    let (s, model) = load("ch2-case1");
    let r = run(&s, &model);
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    let xi = metric(&r, "max_abs_xi");
    let e = metric(&r, "max_abs_e1_after_2s");
    eprintln!(
        "ch2-case1: max|ξ| = {xi:.6}, max|e1| after 2 s = {e:.5}, max‖Ŵ‖ = {:.3}, max D̂r = {:.4}, max D̂a = {:.4}, peak |u| = {:.1} V",
        metric(&r, "max_weight_norm"),
        metric(&r, "max_dr_hat"),
        metric(&r, "max_da_hat"),
        metric(&r, "peak_input")
    );
    // q stays strictly inside (k̲_o, k̄_o) over the whole run
    assert!(xi < 1.0, "max |ξ| = {xi}");
    for j in 0..3 {
        assert!(metric(&r, &format!("min_margin_{j}")) > 0.0);
    }
    // "all errors converge to near zero within 2 seconds" (§2.4.1)
    assert!(e <= 0.05, "max |e1| after 2 s = {e}");
    // the estimates stay bounded (finite and moderate over the run)
    assert!(metric(&r, "max_weight_norm") < 1e3);
    assert!(metric(&r, "max_dr_hat") < 1e3 && metric(&r, "max_da_hat") < 1e3);
    // the outputs a user reads: trace, metrics, readable PNGs
    let files = shri_cases::write(&r, &out_dir("ch2-case1")).unwrap();
    assert!(files.len() >= 12, "{files:?}");
    for f in files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "png"))
    {
        let bytes = std::fs::read(f).unwrap();
        assert!(
            bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000,
            "{}",
            f.display()
        );
    }
}

#[test]
fn case2_stays_inside_the_tight_time_varying_bound() {
    let _cpu = crate::common::shared();
    let (s, model) = load("ch2-case2");
    let r = run(&s, &model);
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    let xi = metric(&r, "max_abs_xi");
    let settle: Vec<f64> = (0..3)
        .map(|j| metric(&r, &format!("settle_time_{j}")))
        .collect();
    eprintln!(
        "ch2-case2: max|ξ| = {xi:.6} (per joint {:.6} {:.6} {:.6}); |e1| < a_o for good after {:.3} s, {:.3} s, {:.3} s; max‖Ŵ‖ = {:.3}",
        metric(&r, "max_abs_xi_0"),
        metric(&r, "max_abs_xi_1"),
        metric(&r, "max_abs_xi_2"),
        settle[0],
        settle[1],
        settle[2],
        metric(&r, "max_weight_norm")
    );
    assert!(xi < 1.0, "max |ξ| = {xi}");
    // the error enters |e1| < a_o after the relaxation decays, well before the end
    for (j, t) in settle.iter().enumerate() {
        assert!(*t > 0.0 && *t < 20.0, "joint {j}: {t}");
    }
}

/// The slowest controller rate that keeps §2.4.1's constraint, sampled with
/// zero-order hold (RK4, 4 substeps per period).
#[test]
fn case1_sampled_needs_a_fast_loop() {
    let _cpu = crate::common::shared();
    let (s, model) = load("ch2-case1");
    let mut holds = Vec::new();
    for rate in [1000.0, 2000.0, 5000.0] {
        let mut s = s.clone();
        s.mode = ModeSpec::Sampled {
            period: 1.0 / rate,
            substeps: 4,
        };
        let r = run(&s, &model);
        let ok = r.outcome.is_ok();
        eprintln!(
            "ch2-case1 sampled at {rate} Hz: {}",
            match &r.outcome {
                Ok(_) => format!("holds, max|ξ| = {:.6}", metric(&r, "max_abs_xi")),
                Err(e) => format!("crosses: {e}"),
            }
        );
        holds.push((rate, ok));
    }
    // the closed loop's fastest mode is above a 1 kHz loop's Nyquist limit
    // (ERRATA ch. 2): 1 and 2 kHz cross the barrier, 5 kHz holds
    assert_eq!(
        holds,
        vec![(1000.0, false), (2000.0, false), (5000.0, true)]
    );
}

/// §2.4.1 started where it cannot stay inside (q(0) = [−1.9, 0.9, −0.7],
/// q̇(0) = [−20, 20, −10]): the run stops at its barrier within
/// milliseconds, and its metrics and claims say so — the constraint metric
/// includes the value that stopped the run, the window after 2 s that it
/// never reached has no metric, and no claim of the case holds.
#[test]
fn a_run_stopped_at_its_barrier_never_reads_as_holding() {
    let _cpu = crate::common::shared();
    let (mut s, model) = load("ch2-case1");
    s.initial.q = vec![-1.9, 0.9, -0.7];
    s.initial.qd = vec![-20.0, 20.0, -10.0];
    let r = run(&s, &model);
    assert!(r.outcome.is_err(), "the run was expected to stop");
    let m = &r.metrics;
    assert_eq!(m.get("completed"), Some(0.0));
    let stopped_at = metric(&r, "stopped_at");
    let xi = metric(&r, "max_abs_xi");
    eprintln!(
        "ch2-case1 from a non-viable start: stopped at t = {stopped_at:.4} s, max |ξ| = {xi:.6}"
    );
    assert!(stopped_at < 2.0);
    assert!(
        xi >= 1.0,
        "max |ξ| = {xi} leaves out the value that stopped the run"
    );
    assert_eq!(m.get("max_abs_e1_after_2s"), None);
    let spec = shri_cases::claims::case_specs()
        .into_iter()
        .find(|c| c.name == "ch2-case1")
        .unwrap();
    let (_, tally) = shri_cases::claims::claims_table(&spec.claims, &m.0);
    assert_eq!(tally.held, 0, "{tally:?}");
    assert!(!tally.failed.is_empty());
}

/// 200 seeded runs of §2.4.1: initial states inside Ω_q, disturbances and
/// the interaction force scaled by [0, 1.5], ±20 % link inertias. Within
/// the thesis's assumptions (force within the known bound f̄: factor ≤ 1)
/// no run may cross a barrier; the others are counted and reported.
#[test]
fn case1_robustness_sweep() {
    let _cpu = crate::common::shared();
    use shri_cases::ch2::{RobustnessConfig, robustness};
    let (s, model) = load("ch2-case1");
    let cfg = RobustnessConfig::default();
    let runs = robustness(&s, &model, cfg, |_| {}).unwrap();
    assert_eq!(runs.len(), 200);
    let (inside, outside): (Vec<_>, Vec<_>) = runs.iter().partition(|r| r.within_assumptions);
    let stats = |v: &[&shri_cases::ch2::RobustRun]| {
        let crossed = v.iter().filter(|r| !r.completed).count();
        // over every run, stopped ones included (their max |ξ| holds the
        // value that stopped them)
        let worst = v.iter().map(|r| r.max_abs_xi).fold(0.0f64, f64::max);
        (v.len(), crossed, worst)
    };
    let (ni, ci, wi) = stats(&inside);
    let (no, co, wo) = stats(&outside);
    eprintln!(
        "ch2-case1 robustness (seed {}): within the assumptions {ni} runs, {ci} crossed, largest |ξ| {wi:.6}; outside (force beyond f̄) {no} runs, {co} crossed, largest |ξ| {wo:.6} (stopped runs included)",
        cfg.seed
    );
    for r in runs.iter().filter(|r| !r.completed) {
        eprintln!(
            "  stopped: scale {:.3}, masses {:?}, q0 {:?}: {}",
            r.disturbance_scale,
            r.mass_factors,
            r.q0,
            r.stop.as_deref().unwrap_or("")
        );
    }
    assert_eq!(ci, 0, "a run within the assumptions crossed a barrier");
    assert!(wi < 1.0);
}
