//! Chapter 4 (§4.4): the barrier keeps the model-following error inside
//! κ_e, the impedance stays positive and bounded, and the human's force with
//! the adapted impedance against the fixed-impedance baseline.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use shri::cases;

fn text(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.toml")),
    )
    .unwrap()
}

#[test]
fn ch4_keeps_e1_inside_its_barrier_and_the_adapted_impedance_lowers_the_human_force() {
    let r = cases::ch4::run(&text("ch4")).unwrap();
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    let m = |k: &str| r.metrics.get(k).unwrap();
    eprintln!(
        "ch4: max‖e1‖/κ_e = {:.6} (margin {:.6} m), ‖e1‖ last quarter {:.4e} m, |e_s| max {:.4} last quarter {:.4e}, max‖Ŵ1‖ {:.4}",
        m("max_e1_over_kappa"),
        m("min_barrier_margin"),
        m("max_e1_norm_last_quarter"),
        m("max_abs_es"),
        m("max_abs_es_last_quarter"),
        m("max_w1_norm"),
    );
    eprintln!(
        "ch4: B̂ in [{:.4}, {:.4}] N s/m, K̂ in [{:.4}, {:.4}] N/m; fixed B = {:.4}, K = {:.4}",
        m("min_damping"),
        m("max_damping"),
        m("min_stiffness"),
        m("max_stiffness"),
        m("min_damping_fixed"),
        m("min_stiffness_fixed"),
    );
    eprintln!(
        "ch4: human force RMS first quarter {:.4} N, last quarter {:.4} N (fixed impedance: {:.4}, {:.4}); max |x − x_d| last quarter {:.4e} m (fixed {:.4e})",
        m("human_force_rms_first_quarter"),
        m("human_force_rms_last_quarter"),
        m("human_force_rms_first_quarter_fixed"),
        m("human_force_rms_last_quarter_fixed"),
        m("max_tracking_error_last_quarter"),
        m("max_tracking_error_last_quarter_fixed"),
    );
    // Theorem 4.2: ‖e1(t)‖ < κ_e throughout (the run would stop otherwise)
    assert!(m("max_e1_over_kappa") < 1.0);
    // SGUUB: e1 and e_s end an order of magnitude below their start
    // (‖e1(0)‖ = 0.566 m, |e_s(0)| = 4.5 m/s), Ŵ1 bounded
    assert!(m("max_e1_norm_last_quarter") < 0.1 * m("max_e1_norm"));
    assert!(m("max_abs_es_last_quarter") < 0.1 * m("max_abs_es"));
    assert!(m("max_w1_norm").is_finite());
    // the impedance stays positive (B̂ ≥ B_min = 0.5, K̂ = B̂²/4) and bounded
    assert!(m("min_damping") >= 0.5 && m("min_stiffness") >= 0.0625);
    assert!(m("max_damping").is_finite() && m("max_stiffness").is_finite());
    // the fixed baseline really is fixed
    assert_eq!(m("min_damping_fixed"), m("max_damping_fixed"));
    // the claim against the baseline: less human force in the last quarter
    assert!(
        m("human_force_rms_last_quarter") < m("human_force_rms_last_quarter_fixed"),
        "adaptive {} vs fixed {}",
        m("human_force_rms_last_quarter"),
        m("human_force_rms_last_quarter_fixed")
    );
}

#[test]
fn the_fixed_impedance_case_matches_the_comparison_run() {
    let fixed = cases::ch4::run(&text("ch4-fixed-impedance")).unwrap();
    let adaptive = cases::ch4::run(&text("ch4")).unwrap();
    for k in ["human_force_rms_last_quarter", "max_e1_norm", "min_damping"] {
        assert_eq!(
            fixed.metrics.get(k).unwrap(),
            adaptive.metrics.get(&format!("{k}_fixed")).unwrap(),
            "{k}"
        );
    }
}

#[test]
fn a_start_outside_the_barrier_and_bad_gains_are_refused_before_the_run() {
    let small = text("ch4").replace("kappa_e = 0.8 ", "kappa_e = 0.5 ");
    let e = cases::ch4::run(&small).unwrap_err().to_string();
    assert!(e.contains("kappa_e = 0.5") && e.contains("0.5656"), "{e}");
    let weak = text("ch4").replace("ks = [200.0, 200.0]", "ks = [200.0, 0.3]");
    let e = cases::ch4::run(&weak).unwrap_err().to_string();
    assert!(e.contains("inner.ks[1]"), "{e}");
    let typo = text("ch4").replace("r2 = 5.0", "r_2 = 5.0");
    let e = cases::ch4::run(&typo).unwrap_err().to_string();
    assert!(e.contains("r_2"), "{e}");
    let unreachable = text("ch4").replace("x0 = [1.1, 0.6]", "x0 = [2.5, 0.6]");
    let e = cases::ch4::run(&unreachable).unwrap_err().to_string();
    assert!(e.contains("x0"), "{e}");
}
