//! Chapter 4 (§4.4): the barrier keeps the model-following error inside
//! κ_e, the impedance stays positive and bounded, and the human's force with
//! the adapted impedance against the fixed-impedance baseline.

use crate::common::{run_text, text};

#[test]
fn ch4_keeps_e1_inside_its_barrier_and_the_adapted_impedance_lowers_the_human_force() {
    let _cpu = crate::common::shared();
    let r = run_text(&text("ch4")).unwrap();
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
    // (‖e1(0)‖ = 0.566 m, |e_s(0)| = 4.5 m/s); Ŵ1 and the impedance settle
    // only over a longer run (see the 300 s test below)
    assert!(m("max_e1_norm_last_quarter") < 0.1 * m("max_e1_norm"));
    assert!(m("max_abs_es_last_quarter") < 0.1 * m("max_abs_es"));
    // the impedance stays positive (B̂ ≥ B_min = 0.5, K̂ = B̂²/4)
    assert!(m("min_damping") >= 0.5 && m("min_stiffness") >= 0.0625);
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
    let _cpu = crate::common::shared();
    let fixed = run_text(&text("ch4-fixed-impedance")).unwrap();
    let adaptive = run_text(&text("ch4")).unwrap();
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
    let _cpu = crate::common::shared();
    let small = text("ch4").replace("kappa_e = 0.8 ", "kappa_e = 0.5 ");
    let e = run_text(&small).unwrap_err().to_string();
    assert!(e.contains("kappa_e = 0.5") && e.contains("0.5656"), "{e}");
    let weak = text("ch4").replace("ks = [200.0, 200.0]", "ks = [200.0, 0.3]");
    let e = run_text(&weak).unwrap_err().to_string();
    assert!(e.contains("inner.ks[1]"), "{e}");
    let typo = text("ch4").replace("r2 = 5.0", "r_2 = 5.0");
    let e = run_text(&typo).unwrap_err().to_string();
    assert!(e.contains("r_2"), "{e}");
    let unreachable = text("ch4").replace("x = [1.1, 0.6]", "x = [2.5, 0.6]");
    let e = run_text(&unreachable).unwrap_err().to_string();
    assert!(e.contains("initial.x"), "{e}");
}

/// "Ŵ₁ bounded, the impedance bounded" over a run long enough to see it:
/// with Γ = 1 and σ = 0.02 the σ-modification's own time constant is
/// 1/(Γσ) = 50 s, longer than the 20 s case (where ‖Ŵ₁‖ still grows), so
/// the §4.4 scenario runs 300 s here. The weights settle (their norm moves
/// by less than 1 % over the last 30 s; over the last 5 s of the 20 s case
/// it grows 22 %), e₁ stays inside κ_e, and B̂ never leaves the range it
/// takes in the first 20 s. The human force per 30 s window is printed.
#[test]
fn over_300_s_the_weights_settle_and_the_impedance_stays_in_its_range() {
    let _cpu = crate::common::shared();
    let long = text("ch4")
        .replace("duration = 20.0 ", "duration = 300.0 ")
        .replace("compare_fixed = true ", "compare_fixed = false ");
    assert!(long.contains("duration = 300.0") && long.contains("compare_fixed = false"));
    let r = run_text(&long).unwrap();
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    let col = |name: &str| -> Vec<f64> {
        let i = r
            .trace
            .column_index(name)
            .unwrap_or_else(|| panic!("{name}"));
        r.trace.column(i).collect()
    };
    let (t, w) = (col("t"), col("w1_norm"));
    assert!(t.last().copied().unwrap() >= 300.0 - 1e-9);
    let window = |v: &[f64], a: f64, b: f64| -> Vec<f64> {
        t.iter()
            .zip(v)
            .filter(|(t, _)| (a..b).contains(*t) || (b >= 300.0 && **t >= a))
            .map(|(_, x)| *x)
            .collect()
    };
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let tail = window(&w, 270.0, 300.0);
    let (w_lo, w_hi) = (min(&tail), max(&tail));
    let fh = col("fh_norm");
    let per_window: Vec<String> = (0..10)
        .map(|k| {
            format!(
                "{:.3}",
                rms(&window(&fh, 30.0 * k as f64, 30.0 * (k + 1) as f64))
            )
        })
        .collect();
    let m = |k: &str| r.metrics.get(k).unwrap();
    eprintln!(
        "ch4 over 300 s: ‖Ŵ1‖ max {:.4}, over the last 30 s {w_lo:.4}..{w_hi:.4}; \
         max‖e1‖/κ_e {:.4}; B̂ in [{:.4}, {:.4}]; human force RMS per 30 s: [{}] N",
        max(&w),
        m("max_e1_over_kappa"),
        m("min_damping"),
        m("max_damping"),
        per_window.join(", ")
    );
    assert!(w_hi - w_lo < 0.01 * w_hi, "{w_lo}..{w_hi}");
    assert!(m("max_e1_over_kappa") < 1.0);
    // the impedance: inside its range of the first 20 s throughout
    let first = run_text(&text("ch4")).unwrap();
    let f = |k: &str| first.metrics.get(k).unwrap();
    for j in ["1", "2"] {
        let b = col(&format!("B[{j}]"));
        assert!(
            min(&b) >= f("min_damping") && max(&b) <= f("max_damping"),
            "B[{j}]"
        );
    }
}
