//! The `workspace-limits` case (issue 7): the chapter-2 controller with
//! joint intervals derived from a capsule workspace and a forbidden torso
//! box keeps the arm inside the geometry.

use crate::common::{out_dir, scenario};

fn path() -> std::path::PathBuf {
    scenario("workspace-limits")
}

#[test]
fn the_arm_stays_inside_the_workspace_and_out_of_the_torso() {
    let _cpu = crate::common::shared();
    let r = shri_cases::run_file(&path()).unwrap();
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    let m = |k: &str| r.metrics.get(k).unwrap();
    eprintln!(
        "workspace-limits: max |ξ| {:.6}, min allowed clearance {:.4} m, min forbidden clearance {:.4} m (margin {}), \
         narrowest interval {:.4}, largest side ratio {:.2}, max |e1| after 2 s {:.4}",
        m("max_abs_xi"),
        m("min_allowed_clearance"),
        m("min_forbidden_clearance"),
        m("margin"),
        m("min_interval_width"),
        m("max_asymmetry"),
        m("max_abs_e1_after_2s"),
    );
    // the joint constraints are never violated …
    assert!(m("max_abs_xi") < 1.0);
    // … so, by the certificate, the bodies keep the margin (measured exactly)
    assert!(m("min_allowed_clearance") >= m("margin"));
    assert!(m("min_forbidden_clearance") >= m("margin"));
    // the geometry is asymmetric (the torso is below the elbow): so are the intervals
    assert!(m("max_asymmetry") > 1.5);
}

#[test]
fn a_reference_through_the_torso_is_refused_naming_the_body() {
    let _cpu = crate::common::shared();
    let text = std::fs::read_to_string(path()).unwrap();
    // raise the torso into the arm's path
    let bad = text.replace("centre = [0.3, 0.0, -0.40]", "centre = [0.3, 0.0, -0.25]");
    assert_ne!(bad, text);
    let p = out_dir("workspace").join("workspace-limits.toml");
    std::fs::write(&p, bad).unwrap();
    let e = shri_cases::run_file(&p).unwrap_err().to_string();
    // the first body found too close, the region, its distance and the time
    assert!(
        e.contains("'torso'") && e.contains("tracked '") && e.contains("at t = "),
        "{e}"
    );
}
