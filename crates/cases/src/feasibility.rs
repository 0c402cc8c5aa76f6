//! `shri feasibility FILE.toml`: the design-parameter feasibility check of
//! §3.4 ([`shri_blf::feasibility`]) on a scenario file's `[feasibility]`
//! table (`scenarios/ch3-case1.toml` carries §3.6.1's).

use std::path::Path;

use shri_blf::feasibility::{DesignPoint, FeasibilityProblem, Solver};

use crate::CaseError as CliError;

fn parse_point(s: &str, n: usize) -> Result<DesignPoint, CliError> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| CliError(format!("--check '{s}': {e} (expected A,B,C1,KC)")))?;
    if v.len() != 4 {
        return Err(CliError(format!(
            "--check '{s}': {} numbers, expected A,B,C1,KC",
            v.len()
        )));
    }
    Ok(DesignPoint::uniform(n, v[0], v[1], v[2], v[3]))
}

/// Solves the problem and checks the given points; prints a report and, with
/// `out`, writes it as JSON.
pub fn run(
    path: &Path,
    solver: &str,
    checks: &[String],
    out: Option<&Path>,
) -> Result<(), CliError> {
    let (scenario, _) = crate::load(path)?;
    let problem: FeasibilityProblem = scenario
        .feasibility
        .clone()
        .ok_or_else(|| CliError(format!("{}: no [feasibility] table", path.display())))?;
    let solver = match solver {
        "slsqp" => Solver::Slsqp,
        "cobyla" => Solver::Cobyla,
        other => {
            return Err(CliError(format!(
                "--solver '{other}' (expected slsqp or cobyla)"
            )));
        }
    };
    let n = problem.n_joints();
    let mut json = serde_json::Map::new();
    match problem.solve_with(solver) {
        Ok(r) => {
            println!(
                "feasible: J = {:.6} ({}; {} evaluations in {} solver runs)",
                r.objective, r.solver, r.evaluations, r.solver_runs
            );
            for i in 0..n {
                println!(
                    "  joint {i}: a = {:.6}, b = {:.6}, c1 = {:.6}, k_c = {:.6}  (ᾱ = {:.6}, Z = {:.6})",
                    r.point.a[i],
                    r.point.b[i],
                    r.point.c1[i],
                    r.point.kc[i],
                    r.alpha_bar[i],
                    r.z_max[i]
                );
            }
            println!("  smallest margin {:.3e}", r.min_margin());
            json.insert("feasible".into(), true.into());
            json.insert("objective".into(), r.objective.into());
            json.insert("solver".into(), r.solver.to_string().into());
            for (k, v) in [
                ("a", &r.point.a),
                ("b", &r.point.b),
                ("c1", &r.point.c1),
                ("kc", &r.point.kc),
            ] {
                json.insert(k.into(), serde_json::json!(v));
            }
            let margins: serde_json::Map<String, serde_json::Value> = r
                .constraints
                .iter()
                .map(|c| (c.name(), serde_json::json!(c.margin)))
                .collect();
            json.insert("margins".into(), margins.into());
        }
        Err(e) => {
            println!("infeasible: {e}");
            json.insert("feasible".into(), false.into());
            json.insert("error".into(), e.to_string().into());
        }
    }
    let mut checked = Vec::new();
    for s in checks {
        let point = parse_point(s, n)?;
        let values = problem
            .check(&point)
            .map_err(|e| CliError(format!("--check '{s}': {e}")))?;
        let violated: Vec<_> = values.iter().filter(|c| !c.is_satisfied()).collect();
        if violated.is_empty() {
            println!("check {s}: satisfies every constraint");
        } else {
            println!("check {s}: violates");
            for c in &violated {
                println!("  {c}");
            }
        }
        checked.push(serde_json::json!({
            "point": s,
            "violated": violated.iter().map(|c| serde_json::json!({"constraint": c.name(), "margin": c.margin})).collect::<Vec<_>>(),
        }));
    }
    json.insert("checks".into(), checked.into());
    if let Some(out) = out {
        let text = serde_json::to_string_pretty(&serde_json::Value::Object(json))
            .map_err(|e| CliError(e.to_string()))?;
        std::fs::write(out, text).map_err(|e| CliError(format!("{}: {e}", out.display())))?;
    }
    Ok(())
}
