//! Chapter 6 (§6.6, ERRATA ch. 6): the assist-as-needed controller on the
//! printed example and with a simulated patient; the ι sweep; refusals.
//! Run with `-- --nocapture` to see the measured values.

use shri_cases::ch6;

use crate::common::{metric, out_dir, run_text, text};

/// The ι sweep of a scenario's text.
fn iota_sweep(text: &str, iotas: &[f64]) -> Result<Vec<ch6::SweepRow>, shri_cases::CaseError> {
    let (s, model) = shri_cases::parse(text)?;
    ch6::iota_sweep(&s, &model, iotas)
}

#[test]
fn thesis_6_6_error_enters_its_bound_and_the_aan_term_changes_nothing() {
    let _cpu = crate::common::shared();
    let t0 = std::time::Instant::now();
    let r = run_text(&text("ch6")).unwrap();
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    let m = |k: &str| metric(&r, k);
    eprintln!(
        "ch6 (§6.6, ι = {}): max|e| last 5 s {:.3e} rad (‖E‖ {:.3e}); bound {} rad first entered at {:.3} s, kept from {:.3} s ({} exits); \
         Theorem 6.1 radius ζ·ε* = {:.3} · {:.3e} = {:.3e}; corr(f, f̂) {:.4} (whole run), {:.5} (last 5 s); \
         max|τ| {:.1} N m, max‖ω̂‖ {:.3}",
        m("iota"),
        m("max_abs_e_last_5s"),
        m("max_norm_E_last_5s"),
        m("error_bound"),
        m("error_bound_first_entry"),
        m("error_bound_entered_at"),
        m("error_bound_exits_after_entry"),
        m("zeta"),
        m("epsilon_star_last_5s"),
        m("theory_radius_last_5s"),
        m("uncertainty_correlation"),
        m("uncertainty_correlation_last_5s"),
        m("max_abs_tau"),
        m("max_weight_norm"),
    );
    eprintln!(
        "ch6 robot work share: AAN {:.9}, plain (6.14) {:.9}, change {:+.3e}; effort share {:.9} vs {:.9}; \
         max|e| last 5 s AAN {:.4e} vs plain {:.4e}; W_r {:.2} J, W_h {:.2} J",
        m("robot_work_share"),
        m("robot_work_share_no_aan"),
        m("robot_work_share_change"),
        m("robot_effort_share"),
        m("robot_effort_share_no_aan"),
        m("max_abs_e_last_5s"),
        m("max_abs_e_last_5s_no_aan"),
        m("robot_work"),
        m("human_work"),
    );
    // the error enters the tube and stays: inside over (at least) the
    // last 5 s, no exit after the first entry
    assert_eq!(m("error_bound_kept"), 1.0);
    assert_eq!(m("error_bound_exits_after_entry"), 0.0);
    assert!(m("error_bound_entered_at") <= m("duration") - 5.0);
    assert!(m("max_abs_e_last_5s") <= m("error_bound"));
    // Theorem 6.1 (i): ‖E‖ ends inside the residue of radius ζ‖ε*‖
    assert!(m("max_norm_E_last_5s") <= m("theory_radius_last_5s"));
    // Fig. 6.5: the estimate follows the practical uncertainty once learned
    assert!(m("uncertainty_correlation_last_5s") > 0.9);
    // ERRATA: the AAN term does not change the robot's share here (the
    // forgetting rate γ‖E‖/ι is ~1e-3 1/s): no effect at the 0.1 % level
    assert!(m("robot_work_share_change").abs() < 1e-3);
    assert!(m("max_abs_e_last_5s_change").abs() < 1e-3);
    // the plain-law file gives the same numbers as the twin
    let plain = run_text(&text("ch6-no-aan")).unwrap();
    assert!(plain.outcome.is_ok());
    assert_eq!(plain.metrics.get("aan"), Some(0.0));
    assert!(plain.metrics.get("robot_work_share_no_aan").is_none());
    for k in ["robot_work_share", "max_abs_e_last_5s", "robot_work"] {
        assert_eq!(metric(&plain, k), m(&format!("{k}_no_aan")), "{k}");
    }
    let dir = out_dir("ch6");
    let files = shri_cases::write(&r, &dir).unwrap();
    for f in [
        "positions.png",
        "velocities.png",
        "errors.png",
        "velocity_errors.png",
        "uncertainty.png",
        "control.png",
        "human.png",
        "metrics.json",
        "trace.csv",
    ] {
        assert!(files.iter().any(|p| p.ends_with(f)), "{f}");
    }
    let csv = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "u[joint1] [N m]",
        "fh[joint2] [N m]",
        "f[joint1] [rad/s^2]",
        "e[joint2] [rad]",
    ] {
        assert!(header.contains(col), "{col} in {header}");
    }
    eprintln!("ch6 + ch6-no-aan: {:.2?}", t0.elapsed());
}

#[test]
fn with_a_patient_the_aan_term_lowers_the_robots_share_at_the_cost_of_error() {
    let _cpu = crate::common::shared();
    let t0 = std::time::Instant::now();
    let r = run_text(&text("ch6-patient")).unwrap();
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    let m = |k: &str| metric(&r, k);
    eprintln!(
        "ch6-patient (ι = {}): robot work share AAN {:.4} vs plain {:.4} (change {:+.4}); effort share {:.5} vs {:.5}; \
         max|e| last 5 s {:.4} vs {:.4} rad; max|e| {:.3} vs {:.3}; W_r {:.1} vs {:.1} J; W_h {:.1} vs {:.1} J \
         (braking {:.1} vs {:.1}); patient limits [{:.1}, {:.1}] N m (40 % of [{:.1}, {:.1}]), max|f_h| {:.2}, near limit {:.3} of the time; \
         error bound {} rad kept from {:.2} s",
        m("iota"),
        m("robot_work_share"),
        m("robot_work_share_no_aan"),
        m("robot_work_share_change"),
        m("robot_effort_share"),
        m("robot_effort_share_no_aan"),
        m("max_abs_e_last_5s"),
        m("max_abs_e_last_5s_no_aan"),
        m("max_abs_e"),
        m("max_abs_e_no_aan"),
        m("robot_work"),
        m("robot_work_no_aan"),
        m("human_work"),
        m("human_work_no_aan"),
        m("human_negative_work"),
        m("human_negative_work_no_aan"),
        m("patient_torque_limit_1"),
        m("patient_torque_limit_2"),
        m("peak_torque_needed_1"),
        m("peak_torque_needed_2"),
        m("max_abs_fh"),
        m("patient_near_limit_fraction"),
        m("error_bound"),
        m("error_bound_entered_at"),
    );
    // the trade-off: less of the work by the robot, more tracking error
    assert!(m("robot_work_share") < m("robot_work_share_no_aan"));
    assert!(m("max_abs_e_last_5s") > m("max_abs_e_last_5s_no_aan"));
    // the patient's strength is what the file says
    assert!((m("patient_torque_limit_1") - 0.4 * m("peak_torque_needed_1")).abs() < 1e-12);
    assert!(m("max_abs_fh") <= m("patient_torque_limit_1").max(m("patient_torque_limit_2")));
    // the plain-law file is the twin
    let plain = run_text(&text("ch6-patient-no-aan")).unwrap();
    assert!(plain.outcome.is_ok());
    assert_eq!(
        metric(&plain, "robot_work_share"),
        m("robot_work_share_no_aan")
    );
    shri_cases::write(&r, &out_dir("ch6-patient")).unwrap();

    // the ι sweep (∞ = the plain law (6.14))
    let iotas = [f64::INFINITY, 100.0, 1.0, 0.3, 0.1, 0.03, 0.01];
    let rows = iota_sweep(&text("ch6-patient"), &iotas).unwrap();
    eprintln!("ch6-patient ι sweep:\n{}", ch6::sweep_table(&rows));
    assert!(rows.iter().all(|r| r.completed));
    // the row at ι of the file is the case itself
    let at = rows.iter().find(|r| r.iota == m("iota")).unwrap();
    assert_eq!(at.robot_work_share, m("robot_work_share"));
    // the trade-off over ι ≤ 0.3 (where γ‖E‖/ι is no longer negligible):
    // as ι decreases the share falls and the error grows, and every such ι
    // gives a smaller share and a larger error than the plain law
    let plain_row = rows[0];
    let range: Vec<_> = rows.iter().filter(|r| r.iota <= 0.3).collect();
    assert!(range.len() >= 3);
    for w in range.windows(2) {
        assert!(
            w[1].robot_work_share < w[0].robot_work_share,
            "share at ι = {} vs {}",
            w[1].iota,
            w[0].iota
        );
        assert!(
            w[1].max_abs_e_last_5s > w[0].max_abs_e_last_5s,
            "error at ι = {} vs {}",
            w[1].iota,
            w[0].iota
        );
    }
    for r in &range {
        assert!(r.robot_work_share < plain_row.robot_work_share);
        assert!(r.max_abs_e_last_5s > plain_row.max_abs_e_last_5s);
    }
    // and the error grows as ι decreases over the whole sweep
    for w in rows[1..].windows(2) {
        assert!(w[1].max_abs_e_last_5s >= w[0].max_abs_e_last_5s);
    }
    eprintln!("ch6-patient + no-aan + sweep: {:.2?}", t0.elapsed());
}

/// Why the robot's share falls: the forgetting term pulls `f̂` to 0, i.e.
/// the robot back to its nominal computed torque. §6.6's nominal model is
/// 1/0.8 = 1.25 times the true arm, so the robot then does *more* work
/// than it needs and the patient's PD works against the error (much of
/// `W_h` is braking); with a nominal model lighter than the arm (true =
/// 1.25 × nominal) the same term makes the robot do less. Measured, both
/// ways, at ι = 0.01.
#[test]
fn the_robots_own_work_falls_only_when_the_nominal_model_is_too_light() {
    let _cpu = crate::common::shared();
    let mut seen = vec![];
    for scale in ["0.8", "1.25"] {
        let t = text("ch6-patient").replace(
            "plant_inertia_scale = 0.8",
            &format!("plant_inertia_scale = {scale}"),
        );
        let rows = iota_sweep(&t, &[f64::INFINITY, 0.01]).unwrap();
        let (plain, aan) = (rows[0], rows[1]);
        eprintln!(
            "true inertia = {scale} × nominal: W_r plain {:.1} J, AAN (ι = 0.01) {:.1} J ({:+.2} %); W_h {:.1} → {:.1} J \
             (braking {:.1} → {:.1}); share {:.4} → {:.4}; max|e| last 5 s {:.4} → {:.4}",
            plain.robot_work,
            aan.robot_work,
            100.0 * (aan.robot_work / plain.robot_work - 1.0),
            plain.human_work,
            aan.human_work,
            plain.human_negative_work,
            aan.human_negative_work,
            plain.robot_work_share,
            aan.robot_work_share,
            plain.max_abs_e_last_5s,
            aan.max_abs_e_last_5s,
        );
        assert!(plain.completed && aan.completed);
        seen.push((plain, aan));
    }
    // §6.6 (nominal too heavy): the share falls, but the robot works more
    let (p, a) = seen[0];
    assert!(a.robot_work_share < p.robot_work_share && a.robot_work > p.robot_work);
    // nominal too light: the robot's own work falls
    let (p, a) = seen[1];
    assert!(a.robot_work_share < p.robot_work_share && a.robot_work < p.robot_work);
}

#[test]
fn bad_configurations_are_refused_before_the_run() {
    let _cpu = crate::common::shared();
    let good = text("ch6");
    let patient = text("ch6-patient");
    let variants: [(&str, &str, &str, &str); 14] = [
        ("k = 3.0", "k = -3.0", "Hurwitz", "thesis"),
        ("k = 3.0", "k = 0.0", "Hurwitz", "thesis"),
        (
            "q_weight = 50.0",
            "q_weight = -50.0",
            "positive definite",
            "thesis",
        ),
        (
            "q = [0.2, 0.1]",
            "q = [0.2, 0.1, 0.0]",
            "initial.q has 3 entries",
            "thesis",
        ),
        (
            "qd = [0.8, 0.6]",
            "qd = [0.8]",
            "initial.qd has 1 entries",
            "thesis",
        ),
        ("q = [0.2, 0.1]", "q = [nan, 0.1]", "initial.q[0]", "thesis"),
        ("gamma = 10.0", "gamma = nan", "law.gamma", "thesis"),
        ("iota = 100.0", "iota = 0.0", "law.iota", "thesis"),
        ("sigma = 1e-3", "sigma = -1e-3", "law.sigma", "thesis"),
        (
            "duration = 20.0",
            "duration = 20.0\ntypo = 1",
            "unknown field",
            "thesis",
        ),
        (
            "limit_fraction = 0.4",
            "limit_fraction = 0.0",
            "limit_fraction",
            "patient",
        ),
        (
            "kp = [100.0, 100.0]",
            "kp = [100.0]",
            "kp has 1 entries",
            "patient",
        ),
        // sizes read from a file are bounded before anything is allocated
        (
            "network = { n_nodes = 30,",
            "network = { n_nodes = 100000000,",
            "n_nodes = 100000000 is above the limit",
            "thesis",
        ),
        (
            "duration = 20.0",
            "duration = 2e7",
            "more than 100000000 values",
            "thesis",
        ),
    ];
    for (from, to, says, which) in variants {
        let src = if which == "thesis" { &good } else { &patient };
        // whole lines only (the headers quote some of these settings)
        let (from, to) = (format!("\n{from}"), format!("\n{to}"));
        assert!(src.contains(&from), "{from}");
        let t0 = std::time::Instant::now();
        let Err(e) = run_text(&src.replacen(&from, &to, 1)) else {
            panic!("{to}: accepted");
        };
        let took = t0.elapsed();
        eprintln!("{:?}: {e} ({took:.1?})", to.trim());
        assert!(e.to_string().contains(says), "{to}: {e}");
    }
    // the sweep refuses a bad ι before running anything
    let e = iota_sweep(&patient, &[0.1, -1.0]).unwrap_err();
    assert!(e.to_string().contains("law.iota"), "{e}");
}
