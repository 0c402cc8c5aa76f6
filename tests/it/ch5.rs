//! Chapter 5 (§5.5): the iDRE plan against ERRATA's values, and the position
//! controller (5.28) tracking it.

use crate::common::{out_dir, run_text, text};

#[test]
fn plan_matches_errata_and_tracking_converges() {
    let _cpu = crate::common::shared();
    let r = run_text(&text("ch5")).unwrap();
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    let m = |k: &str| r.metrics.get(k).unwrap();
    let lambda0 = [
        m("lambda0_0"),
        m("lambda0_1"),
        m("lambda0_2"),
        m("lambda0_3"),
    ];
    eprintln!(
        "ch5: λ(t0) = {lambda0:?}, cost {:.6}, max|f_e| {:.6} (norm {:.6}), end-point error {:.2e}, max|e| {:.2e}, last 1 s {:.2e}",
        m("cost"),
        m("max_fe"),
        m("max_fe_norm"),
        m("endpoint_error"),
        m("max_abs_tracking_error"),
        m("max_abs_tracking_error_last_1s")
    );
    // ERRATA ch. 5 (the corrected A): λ(t0) ≈ [−8.80217, −139.40772, −1.30107, −50.85129],
    // max‖f_e‖ ≈ 3.81, cost ≈ 252.0 — to 1e-4 relative (the printed values' own rounding)
    for (got, want) in lambda0
        .iter()
        .zip([-8.80217, -139.40772, -1.30107, -50.85129])
    {
        assert!(((got - want) / want).abs() < 1e-4, "λ0 {got} vs {want}");
    }
    assert!(((m("max_fe") - 3.81) / 3.81).abs() < 1e-4);
    assert!(((m("cost") - 252.0) / 252.0).abs() < 1e-4);
    assert!(m("endpoint_error") < 1e-8);
    assert!(m("max_abs_tracking_error_last_1s") < 1e-6);
    let files = shri_cases::write(&r, &out_dir("ch5")).unwrap();
    assert!(files.iter().any(|f| f.ends_with("force.png")));

    // from an initial offset the error converges (Theorem 5.1)
    let offset = text("ch5").replace("[task]", "[initial]\noffset = [0.1, -0.1]\n\n[task]");
    let r = run_text(&offset).unwrap();
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    let first = r.metrics.get("max_abs_tracking_error").unwrap();
    let last = r.metrics.get("max_abs_tracking_error_last_1s").unwrap();
    eprintln!("ch5 from q_d(0) + [0.1, −0.1]: max|e| {first:.4}, over the last 1 s {last:.2e}");
    // σ decays at about κ_p/λ(M) (M ~ 20 kg m² here, κ_p = 10): a time
    // constant of seconds, so over 2π s the error falls by ~50× (1.83e-3
    // measured); require a 30× fall and a monotone envelope
    let mid = shri_cases::run::max_abs_from(&r.trace, "e[joint1]", 3.0)
        .max(shri_cases::run::max_abs_from(&r.trace, "e[joint2]", 3.0));
    assert!(
        first >= 0.1 && mid < first && last < mid && last < first / 30.0,
        "{first} {mid} {last}"
    );
}
