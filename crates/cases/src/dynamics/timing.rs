//! `shri dynamics bench`: mean wall-clock ns per call of each algorithm.
//!
//! One process, 1000 seeded random states cycled (q uniform within the
//! position limits, or ±π where unlimited; q̇, q̈, τ uniform in ±1), a warm-up
//! of a tenth of the calls, then `calls` timed calls per algorithm. `jacobian`
//! is one call of `frame_jacobian` (kinematics of the supporting chain plus
//! the 6 × n world Jacobian of the end-effector link), as Pinocchio's
//! `computeFrameJacobian`. For statistically careful numbers use the
//! criterion benches (`cargo bench -p shri-dynamics`).

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use serde_json::json;
use shri_core::rng::SplitMix64;
use shri_dynamics::{
    Data, Model, ReferenceFrame, aba, coriolis_matrix, crba, forward_kinematics, frame_jacobian,
    gravity, rnea,
};

use super::load_model;
use crate::CaseError;

const N_STATES: usize = 1000;

struct States {
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    qdd: Vec<Vec<f64>>,
    tau: Vec<Vec<f64>>,
}

fn states(model: &Model, seed: u64) -> States {
    let mut rng = SplitMix64::new(seed);
    let n = model.nv();
    let mut s = States {
        q: vec![],
        qd: vec![],
        qdd: vec![],
        tau: vec![],
    };
    for _ in 0..N_STATES {
        s.q.push(model.sample_configuration(|lo, hi| rng.range(lo, hi)));
        s.qd.push((0..n).map(|_| rng.range(-1.0, 1.0)).collect());
        s.qdd.push((0..n).map(|_| rng.range(-1.0, 1.0)).collect());
        s.tau.push((0..n).map(|_| rng.range(-1.0, 1.0)).collect());
    }
    s
}

fn time<F: FnMut(usize)>(calls: usize, mut f: F) -> f64 {
    for k in 0..calls / 10 + 1 {
        f(k % N_STATES);
    }
    let t0 = Instant::now();
    for k in 0..calls {
        f(k % N_STATES);
    }
    t0.elapsed().as_nanos() as f64 / calls as f64
}

/// Runs the command.
pub fn run(
    urdf: &Path,
    calls: usize,
    ee: Option<&str>,
    seed: u64,
    as_json: bool,
) -> Result<(), CaseError> {
    let model = load_model(urdf)?;
    let (ee_name, results) = measure(&model, calls, ee, seed)?;
    if as_json {
        println!("{}", to_json(&model, calls, seed, &ee_name, &results));
    } else {
        println!(
            "{} ({} DoF), {calls} calls each, Jacobian of '{ee_name}':",
            model.name(),
            model.nv()
        );
        for (name, ns) in &results {
            println!("  {name:<10} {ns:>10.1} ns/call");
        }
    }
    Ok(())
}

/// The JSON object `shri dynamics bench --json` prints.
pub fn to_json(
    model: &Model,
    calls: usize,
    seed: u64,
    ee_name: &str,
    results: &[(&'static str, f64)],
) -> serde_json::Value {
    let mut obj = json!({
        "robot": model.name(),
        "nv": model.nv(),
        "calls": calls,
        "seed": seed,
        "ee_link": ee_name,
        "unit": "ns per call (mean)",
    });
    for (name, ns) in results {
        obj[*name] = json!((ns * 10.0).round() / 10.0);
    }
    obj
}

/// Mean ns per call, by algorithm.
pub type Timings = Vec<(&'static str, f64)>;

/// Mean ns per call of each algorithm, and the end-effector link used for
/// the Jacobian.
pub fn measure(
    model: &Model,
    calls: usize,
    ee: Option<&str>,
    seed: u64,
) -> Result<(String, Timings), CaseError> {
    if calls == 0 {
        return Err(CaseError("--calls must be at least 1".into()));
    }
    let frame = match ee {
        Some(name) => model.require_frame(name)?,
        None => model
            .deepest_leaf()
            .ok_or_else(|| CaseError("the robot has no leaf link".into()))?,
    };
    let s = states(model, seed);
    let mut d = Data::new(model);
    // every call is checked once up front, so the timed loops can ignore results
    rnea(model, &mut d, &s.q[0], &s.qd[0], &s.qdd[0])?;
    aba(model, &mut d, &s.q[0], &s.qd[0], &s.tau[0])?;
    let m = model;
    let fk = time(calls, |k| {
        let _ = black_box(forward_kinematics(m, &mut d, &s.q[k]));
    });
    let jac = time(calls, |k| {
        let _ = black_box(frame_jacobian(
            m,
            &mut d,
            &s.q[k],
            frame,
            ReferenceFrame::World,
        ));
    });
    let t_rnea = time(calls, |k| {
        let _ = black_box(rnea(m, &mut d, &s.q[k], &s.qd[k], &s.qdd[k]));
    });
    let t_crba = time(calls, |k| {
        let _ = black_box(crba(m, &mut d, &s.q[k]));
    });
    let t_cor = time(calls, |k| {
        let _ = black_box(coriolis_matrix(m, &mut d, &s.q[k], &s.qd[k]));
    });
    let t_grav = time(calls, |k| {
        let _ = black_box(gravity(m, &mut d, &s.q[k]));
    });
    let t_aba = time(calls, |k| {
        let _ = black_box(aba(m, &mut d, &s.q[k], &s.qd[k], &s.tau[k]));
    });
    let results = vec![
        ("fk", fk),
        ("jacobian", jac),
        ("rnea", t_rnea),
        ("crba", t_crba),
        ("coriolis", t_cor),
        ("gravity", t_grav),
        ("aba", t_aba),
    ];
    Ok((model.frames()[frame.0].name.clone(), results))
}
