//! The JSON entry point of `shri riccati solve` (feature `json`).
#![cfg(feature = "json")]
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use shri_riccati::json::{Problem, Solution};
use shri_riccati::{Error, solve_json};

const DOUBLE_INTEGRATOR: &str = r#"{
    "t0": 0.0, "tf": 2.0, "n_steps": 100,
    "A": [[0, 1], [0, 0]], "B": [[0], [1]],
    "Q": [[0, 0], [0, 0]], "R": [[1]],
    "x0": [1, 0], "xf": [0, 0]
}"#;

fn with(field: &str, value: &str) -> String {
    let mut v: serde_json::Value = serde_json::from_str(DOUBLE_INTEGRATOR).unwrap();
    v[field] = serde_json::from_str(value).unwrap();
    v.to_string()
}

#[test]
fn solves_the_double_integrator() {
    let s: Solution = serde_json::from_str(&solve_json(DOUBLE_INTEGRATOR).unwrap()).unwrap();
    assert_eq!(s.t.len(), 101);
    assert_eq!(s.t[0], 0.0);
    assert_eq!(*s.t.last().unwrap(), 2.0);
    assert!(s.x.iter().all(|x| x.len() == 2) && s.u.iter().all(|u| u.len() == 1));
    assert_eq!(s.x.len(), 101);
    // minimum energy from rest at 1 to rest at 0 in T = 2: u = −1.5(1 − t), cost 0.75
    let err =
        s.t.iter()
            .zip(&s.u)
            .map(|(t, u)| (u[0] + 1.5 * (1.0 - t)).abs())
            .fold(0.0, f64::max);
    eprintln!(
        "JSON double integrator: max |u − u_exact| = {err:.2e}, cost − 0.75 = {:.2e}, endpoint error {:.2e}, λ0 = {:?}",
        s.cost - 0.75,
        s.endpoint_error,
        s.lambda0
    );
    assert!(err < 1e-12 && (s.cost - 0.75).abs() < 1e-12 && s.endpoint_error < 1e-12);
    // u(t₀) = −R⁻¹Bᵀλ(t₀) = −λ₀[1] = −1.5
    assert!((s.lambda0[1] - 1.5).abs() < 1e-12);
}

#[test]
fn s_is_optional_and_used() {
    // with S = 0 given explicitly: the same answer
    let a: Solution = serde_json::from_str(&solve_json(DOUBLE_INTEGRATOR).unwrap()).unwrap();
    let b: Solution = serde_json::from_str(&solve_json(&with("S", "[[0], [0]]")).unwrap()).unwrap();
    assert_eq!(a, b);
    // a cross weight changes the answer
    let p = with("Q", "[[1, 0], [0, 1]]");
    let mut v: serde_json::Value = serde_json::from_str(&p).unwrap();
    v["S"] = serde_json::from_str("[[0.5], [0.2]]").unwrap();
    let c: Solution = serde_json::from_str(&solve_json(&v.to_string()).unwrap()).unwrap();
    assert!(c.cost.is_finite() && c.endpoint_error < 1e-9);
    // the problem round-trips through the typed struct
    let typed: Problem = serde_json::from_str(&v.to_string()).unwrap();
    let back: Problem = serde_json::from_str(&serde_json::to_string(&typed).unwrap()).unwrap();
    assert_eq!(typed, back);
}

fn err(json: &str) -> Error {
    let e = solve_json(json).unwrap_err();
    eprintln!("{e}");
    e
}

#[test]
fn malformed_json() {
    assert!(matches!(err("{"), Error::Json { .. }));
    let mut v: serde_json::Value = serde_json::from_str(DOUBLE_INTEGRATOR).unwrap();
    v.as_object_mut().unwrap().remove("tf");
    let e = err(&v.to_string());
    assert!(matches!(&e, Error::Json { message } if message.contains("tf")));
    let e = err(&with("extra", "1"));
    assert!(matches!(&e, Error::Json { message } if message.contains("extra")));
    let e = err(&with("n_steps", "-3"));
    assert!(matches!(e, Error::Json { .. }));
    let e = err(&DOUBLE_INTEGRATOR.replace("\"tf\": 2.0", "\"tf\": 1e999"));
    assert!(matches!(e, Error::Json { .. }));
}

#[test]
fn ragged_and_empty_matrices() {
    assert_eq!(
        err(&with("A", "[[0, 1], [0]]")),
        Error::Ragged {
            field: "A",
            row: 1,
            expected: 2,
            actual: 1
        }
    );
    assert_eq!(err(&with("B", "[]")), Error::Empty { field: "B" });
    assert_eq!(err(&with("B", "[[], []]")), Error::Empty { field: "B" });
}

#[test]
fn shapes() {
    assert_eq!(
        err(&with("A", "[[0, 1, 0], [0, 0, 1]]")),
        Error::NotSquare {
            field: "A",
            rows: 2,
            cols: 3
        }
    );
    assert_eq!(
        err(&with("Q", "[[1, 0]]")),
        Error::NotSquare {
            field: "Q",
            rows: 1,
            cols: 2
        }
    );
    assert!(matches!(
        err(&with("Q", "[[1]]")),
        Error::Shape { field: "Q", .. }
    ));
    assert!(matches!(
        err(&with("B", "[[0], [1], [2]]")),
        Error::Shape { field: "B", .. }
    ));
    assert!(matches!(
        err(&with("R", "[[1, 0], [0, 1]]")),
        Error::Shape { field: "R", .. }
    ));
    assert!(matches!(
        err(&with("S", "[[0, 0]]")),
        Error::Shape { field: "S", .. }
    ));
    assert!(matches!(
        err(&with("x0", "[1, 0, 0]")),
        Error::Length { field: "x0", .. }
    ));
}

#[test]
fn weights() {
    assert!(matches!(
        err(&with("R", "[[0]]")),
        Error::NotPositiveDefinite { field: "R", .. }
    ));
    assert!(matches!(
        err(&with("R", "[[-1]]")),
        Error::NotPositiveDefinite { field: "R", .. }
    ));
    assert!(matches!(
        err(&with("S", "[[3], [0]]").replace("\"Q\":[[0,0],[0,0]]", "\"Q\":[[1,0],[0,1]]")),
        Error::NotPositiveSemidefinite { .. }
    ));
    assert!(matches!(
        err(&with("Q", "[[1, 2], [0, 1]]")),
        Error::NotSymmetric { field: "Q", .. }
    ));
}

#[test]
fn unreachable_horizon_steps() {
    // B = [1; 0] and A = 0: the velocity cannot be steered
    assert!(matches!(
        err(&with("B", "[[1], [0]]")),
        Error::Unreachable { .. }
    ));
    assert!(matches!(err(&with("tf", "0")), Error::Horizon { .. }));
    assert!(matches!(err(&with("tf", "-1")), Error::Horizon { .. }));
    assert_eq!(err(&with("n_steps", "0")), Error::Zero { field: "n_steps" });
}
