//! The claims table's unit tests (a file of their own: `claims.rs` holds
//! the case list).

use super::*;

fn metrics(pairs: &[(&str, f64)]) -> BTreeMap<String, f64> {
    pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect()
}

#[test]
fn a_negative_control_crosses_even_when_the_crossing_stops_the_run() {
    let c = [claim("x", "x", Check::Crosses(1.0)), below("y", "x", 2.0)];
    // the crossing counts; an ordinary claim of a stopped run does not
    let (_, t) = claims_table(&c, &metrics(&[("x", 1.07), ("completed", 0.0)]));
    assert_eq!((t.held, t.failed), (1, vec!["y".to_string()]));
    let (_, t) = claims_table(&c, &metrics(&[("x", 0.99), ("completed", 1.0)]));
    assert_eq!(t.failed, vec!["x".to_string()]);
}

#[test]
fn claims_are_checked_strictly_and_missing_metrics_are_named() {
    let claims = [
        below("a below 1", "a", 1.0),
        below("b below 1", "b", 1.0),
        above("c above 0", "c", 0.0),
        reported("d", "d"),
        below("e below 1", "e", 1.0),
        claim("a above c", "a", Check::AboveMetric("c")),
        claim("c above a", "c", Check::AboveMetric("a")),
        claim("a above f", "a", Check::AboveMetric("f")),
    ];
    let (md, tally) = claims_table(
        &claims,
        &metrics(&[("a", 0.5), ("b", 1.0), ("c", 2.0), ("d", 3.0)]),
    );
    assert_eq!(tally.held, 3);
    assert_eq!(
        tally.failed,
        vec!["b below 1".to_string(), "a above c".to_string()]
    );
    assert_eq!(tally.missing, vec!["e".to_string(), "f".to_string()]);
    assert_eq!(tally.reported, 1);
    assert!(md.contains("| b below 1 | `b` | 1 | ✗ |"), "{md}");
    assert!(md.contains("| e below 1 | `e` | — | missing |"), "{md}");
}

/// A run that stopped holds no claim, whatever its metrics say; its
/// reported values stay reported.
#[test]
fn a_stopped_run_holds_no_claim() {
    let claims = [below("a below 1", "a", 1.0), reported("d", "d")];
    let m = metrics(&[("a", 0.5), ("d", 3.0), ("completed", 0.0)]);
    let (md, tally) = claims_table(&claims, &m);
    assert_eq!(tally.held, 0);
    assert_eq!(tally.failed, vec!["a below 1".to_string()]);
    assert_eq!(tally.reported, 1);
    assert!(md.contains("| ✗ (the run stopped) |"), "{md}");
    let m = metrics(&[("a", 0.5), ("d", 3.0), ("completed", 1.0)]);
    assert_eq!(claims_table(&claims, &m).1.held, 1);
}

#[test]
fn every_case_has_a_scenario_file_and_unique_name() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let specs = case_specs();
    for s in &specs {
        let file = s.scenario_stem();
        assert!(
            dir.join(format!("{file}.toml")).exists(),
            "{}: no scenario file",
            s.name
        );
        assert!(!s.claims.is_empty(), "{}: no claims", s.name);
    }
    let mut names: Vec<&str> = specs.iter().map(|s| s.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), specs.len());
}
