//! Chapter 3 case studies (§3.6.1–§3.6.3): the velocity constraints hold,
//! with the measured margins printed (`--nocapture`).

use shri_blf::Acceleration;
use shri_cases::Scenario;
use shri_cases::ch3::sec_over_log_gain;
use shri_cases::scenario::{ControllerSpec, ModeSpec};

use crate::common::{load, metric, out_dir, run, scenario, shri};

#[test]
fn case1_keeps_the_velocity_below_k_v() {
    let _cpu = crate::common::shared();
    let (s, model) = load("ch3-case1");
    let r = run(&s, &model);
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    let v = metric(&r, "max_velocity_ratio");
    eprintln!(
        "ch3-case1: max|q̇|/k_v = {v:.4} (|q̇| ≤ {:.4}, {:.4} rad/s), max|z|/k_c = {:.4}, max|e| over the last 2 s = {:.4} rad, max‖ω̂‖ = {:.3}, peak |τ| = {:.1} N m",
        metric(&r, "max_abs_qd_0"),
        metric(&r, "max_abs_qd_1"),
        metric(&r, "max_abs_z_ratio"),
        metric(&r, "max_abs_e_last_20pct"),
        metric(&r, "max_weight_norm"),
        metric(&r, "peak_input")
    );
    assert!(v < 1.0, "max |q̇|/k_v = {v}");
    assert!(metric(&r, "max_abs_z_ratio") < 1.0);
    assert!(metric(&r, "max_weight_norm") < 1e3 && metric(&r, "max_f_hat") < 1e3);
}

#[test]
fn case2_stays_inside_the_time_varying_velocity_bounds() {
    let _cpu = crate::common::shared();
    let (s, model) = load("ch3-case2");
    let r = run(&s, &model);
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    let v = metric(&r, "max_velocity_ratio");
    eprintln!(
        "ch3-case2: max |z|/k_w = {v:.4} (joints {:.4}, {:.4}); max|e| over the last 2 s = {:.4} rad; peak |τ| = {:.1} N m",
        metric(&r, "max_velocity_ratio_0"),
        metric(&r, "max_velocity_ratio_1"),
        metric(&r, "max_abs_e_last_20pct"),
        metric(&r, "peak_input")
    );
    assert_eq!(metric(&r, "time_varying_bounds"), 1.0);
    assert!(v < 1.0, "q̇ left [k̲_v, k̄_v]: {v}");
}

#[test]
fn case3_reports_the_secant_to_log_barrier_ratio() {
    let _cpu = crate::common::shared();
    // the pointwise gain ratio crosses 1 at |z| ≈ 0.486 k_c (ERRATA ch. 3)
    assert!(sec_over_log_gain(0.48) < 1.0 && sec_over_log_gain(0.49) > 1.0);
    let (s, model) = load("ch3-case3");
    let r = run(&s, &model);
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    assert_eq!(metric(&r, "cmp_completed"), 1.0, "the log-barrier run");
    let peak = metric(&r, "barrier_term_peak_ratio");
    let zr = metric(&r, "max_abs_z_ratio");
    eprintln!(
        "ch3-case3: peak |sBLF term| / peak |log-BLF term| = {peak:.4} (joints {:.4}, {:.4}); max |z|/k_c = {zr:.4} (sBLF), {:.4} (log); largest pointwise sec/log gain ratio {:.4}; max|q̇|/k_v = {:.4} (sBLF), {:.4} (log)",
        metric(&r, "barrier_term_peak_ratio_0"),
        metric(&r, "barrier_term_peak_ratio_1"),
        metric(&r, "cmp_max_abs_z_ratio"),
        metric(&r, "max_sec_over_log_gain_0").max(metric(&r, "max_sec_over_log_gain_1")),
        metric(&r, "max_velocity_ratio"),
        metric(&r, "cmp_max_velocity_ratio")
    );
    assert!(metric(&r, "max_velocity_ratio") < 1.0 && metric(&r, "cmp_max_velocity_ratio") < 1.0);
    // consistent with the crossover: below 0.486 k_c the secant gain is the smaller
    if zr < 0.486 {
        assert_eq!(metric(&r, "fraction_sec_gain_below_log_0"), 1.0);
        assert_eq!(metric(&r, "fraction_sec_gain_below_log_1"), 1.0);
    }
    let files = shri_cases::write(&r, &out_dir("ch3-case3")).unwrap();
    assert!(
        files
            .iter()
            .any(|f| f.ends_with("compare_barrier_term_1.png"))
    );
}

/// The scenario's controller with another acceleration option.
fn with_acceleration(s: &Scenario, acceleration: Acceleration) -> Scenario {
    let mut s = s.clone();
    if let ControllerSpec::SecBlf(cfg) = &mut s.controller {
        cfg.acceleration = acceleration;
    }
    s
}

fn sampled(s: &Scenario, rate: f64, acceleration: Acceleration) -> Scenario {
    let mut s = with_acceleration(s, acceleration);
    s.mode = ModeSpec::Sampled {
        period: 1.0 / rate,
        substeps: 4,
    };
    s
}

fn filtered(rate: f64) -> Acceleration {
    // the previous-sample difference: τ_f = one period
    Acceleration::Filtered {
        time_constant: 1.0 / rate,
    }
}

fn weighted(k_m: f64) -> Acceleration {
    Acceleration::InertiaWeighted { k_m }
}

/// The slowest controller rates that keep §3.6.1's barrier, for both
/// acceleration options (ERRATA ch. 3).
#[test]
fn case1_sampled_rates_for_both_acceleration_options() {
    let _cpu = crate::common::shared();
    let (s, model) = load("ch3-case1");
    let mut seen = Vec::new();
    for (option, rate, acc) in [
        ("filtered", 200.0, filtered(200.0)),
        ("filtered", 500.0, filtered(500.0)),
        // faster is not safer with option (a): ERRATA's independent run
        // crosses at 10 kHz near t = 0.045 s too
        ("filtered", 10000.0, filtered(10000.0)),
        ("inertia-weighted k_m = 1", 2000.0, weighted(1.0)),
        ("inertia-weighted k_m = 1", 5000.0, weighted(1.0)),
    ] {
        let r = run(&sampled(&s, rate, acc), &model);
        eprintln!(
            "ch3-case1 sampled at {rate} Hz, {option}: {}",
            match &r.outcome {
                Ok(_) => format!(
                    "holds, max|q̇|/k_v = {:.4}",
                    metric(&r, "max_velocity_ratio")
                ),
                Err(e) => format!("crosses: {e}"),
            }
        );
        seen.push(r.outcome.is_ok());
    }
    assert_eq!(seen, vec![false, true, false, false, true]);
    // continuous, the inertia-weighted option holds too
    let r = run(&with_acceleration(&s, weighted(1.0)), &model);
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    eprintln!(
        "ch3-case1 continuous, inertia-weighted k_m = 1: max|q̇|/k_v = {:.4}, max|e| last 2 s = {:.4}",
        metric(&r, "max_velocity_ratio"),
        metric(&r, "max_abs_e_last_20pct")
    );
}

/// `shri feasibility` on the §3.6.1 scenario's `[feasibility]` table: the
/// corrected optimum, the printed thesis optimum and case 3's k_c reported
/// infeasible; the table is the library's §3.6.1 problem; the scenario's
/// controller uses the optimum.
#[test]
fn feasibility_cli_and_the_case1_design() {
    let _cpu = crate::common::shared();
    use shri_blf::feasibility::FeasibilityProblem;
    let file = scenario("ch3-case1");
    let out = out_dir("feasibility").join("feasibility.json");
    let o = shri()
        .args([
            "feasibility",
            file.to_str().unwrap(),
            "--check=-1.2931,1.2931,1.0704,1.0820",
            "--check=-1.2931,1.2931,2,2.5",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    eprintln!("{}", String::from_utf8_lossy(&o.stdout));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["feasible"], true);
    let c1 = v["c1"][0].as_f64().unwrap();
    let kc = v["kc"][0].as_f64().unwrap();
    // ERRATA (D): c1 = 2/(1 + tanh 1.2931), k_c = c1 tanh 1.2931
    let t = 1.2931f64.tanh();
    assert!(
        (c1 - 2.0 / (1.0 + t)).abs() < 1e-6 && (kc - 2.0 * t / (1.0 + t)).abs() < 1e-6,
        "{c1} {kc}"
    );
    let printed = &v["checks"][0]["violated"];
    assert_eq!(printed[0]["constraint"], "velocity_bound[0]");
    assert!((printed[0]["margin"].as_f64().unwrap() + 0.1524).abs() < 1e-9);
    assert!((v["checks"][1]["violated"][0]["margin"].as_f64().unwrap() + 2.5).abs() < 1e-9);
    // the scenario's table is the library's §3.6.1 problem
    let (s, _) = load("ch3-case1");
    let problem = s.feasibility.clone().unwrap();
    assert_eq!(problem, FeasibilityProblem::thesis_3_6_1());
    // the case-1 scenario runs a point strictly inside the feasible set,
    // within 1e-3 of the optimum
    let ControllerSpec::SecBlf(cfg) = &s.controller else {
        panic!("ch3-case1 is a sec-blf scenario");
    };
    assert!((cfg.c1[0] - c1).abs() < 1e-3 && (cfg.k_c[0] - kc).abs() < 1e-3);
    let point = shri_blf::feasibility::DesignPoint::uniform(2, -1.29, 1.29, cfg.c1[0], cfg.k_c[0]);
    let values = problem.check(&point).unwrap();
    let worst = values.iter().map(|c| c.value).fold(f64::INFINITY, f64::min);
    eprintln!("ch3-case1 design: smallest constraint value {worst:.3e}");
    assert!(values.iter().all(|c| c.value > 0.0), "{values:?}");
}
