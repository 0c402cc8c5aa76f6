//! `shri riccati solve`: the JSON problem/solution files of issue 5.

fn solve(problem: &str, name: &str) -> (bool, String, Option<serde_json::Value>) {
    let dir = std::env::temp_dir();
    let p = dir.join(format!("shri-riccati-{name}.json"));
    let out = dir.join(format!("shri-riccati-{name}.out.json"));
    let _ = std::fs::remove_file(&out);
    std::fs::write(&p, problem).unwrap();
    let o = crate::common::shri()
        .args([
            "riccati",
            "solve",
            "--problem",
            p.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let v = std::fs::read_to_string(&out)
        .ok()
        .map(|t| serde_json::from_str(&t).unwrap());
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        v,
    )
}

#[test]
fn minimum_energy_double_integrator_matches_its_closed_form() {
    let _cpu = crate::common::shared();
    // x'' = u from rest at 0 to rest at 1 in T = 2 s: u = 6/T² − 12t/T³, cost ½∫u² = 6/T³
    let (ok, err, v) = solve(
        r#"{"t0": 0.0, "tf": 2.0, "n_steps": 200, "A": [[0.0, 1.0], [0.0, 0.0]], "B": [[0.0], [1.0]],
            "Q": [[0.0, 0.0], [0.0, 0.0]], "R": [[1.0]], "x0": [0.0, 0.0], "xf": [1.0, 0.0]}"#,
        "min-energy",
    );
    assert!(ok, "{err}");
    let v = v.unwrap();
    let t: Vec<f64> = v["t"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(t.len(), 201);
    assert_eq!(*t.last().unwrap(), 2.0);
    let worst = t
        .iter()
        .zip(v["u"].as_array().unwrap())
        .map(|(t, u)| (u[0].as_f64().unwrap() - (1.5 - 1.5 * t)).abs())
        .fold(0.0f64, f64::max);
    let cost = v["cost"].as_f64().unwrap();
    eprintln!(
        "min-energy: max |u − u*| = {worst:e}, cost {cost} (exact 0.75), end-point error {}",
        v["endpoint_error"]
    );
    assert!(worst < 1e-9 && (cost - 0.75).abs() < 1e-9);
    assert!(v["endpoint_error"].as_f64().unwrap() < 1e-9);
}

#[test]
fn bad_problems_are_clear_errors() {
    let _cpu = crate::common::shared();
    for (name, problem, needle) in [
        (
            "r-not-pd",
            r#"{"t0": 0.0, "tf": 1.0, "n_steps": 10, "A": [[0.0]], "B": [[1.0]], "Q": [[0.0]], "R": [[-1.0]], "x0": [0.0], "xf": [1.0]}"#,
            "R",
        ),
        (
            "horizon",
            r#"{"t0": 1.0, "tf": 1.0, "n_steps": 10, "A": [[0.0]], "B": [[1.0]], "Q": [[0.0]], "R": [[1.0]], "x0": [0.0], "xf": [1.0]}"#,
            "t",
        ),
        (
            "uncontrollable",
            r#"{"t0": 0.0, "tf": 1.0, "n_steps": 10, "A": [[0.0, 0.0], [0.0, 0.0]], "B": [[1.0], [0.0]], "Q": [[0.0, 0.0], [0.0, 0.0]], "R": [[1.0]], "x0": [0.0, 0.0], "xf": [1.0, 1.0]}"#,
            "reach",
        ),
        ("unknown-field", r#"{"t0": 0.0, "tff": 1.0}"#, "tff"),
    ] {
        let (ok, err, v) = solve(problem, name);
        assert!(!ok && v.is_none(), "{name}: should fail");
        assert!(
            err.to_lowercase().contains(&needle.to_lowercase()),
            "{name}: {err}"
        );
    }
}
