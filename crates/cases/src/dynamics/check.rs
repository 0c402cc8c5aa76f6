//! `shri dynamics check`: self-consistency of a robot's dynamics on seeded
//! random states — the checks a user runs on a new URDF before trusting a
//! controller with it.
//!
//! * `min_mass_eigen_ratio`: smallest over the samples of `λ_min(M)/λ_max(M)`
//!   (`M` must be positive definite; a tiny ratio flags a near-massless chain);
//! * `max_rnea_aba_rel`: `max |RNEA(q, q̇, ABA(q, q̇, τ)) − τ| / max(1, |τ|)`;
//! * `max_skew_rel`: `max |(Ṁ − 2C) + (Ṁ − 2C)ᵀ| / max(1, |Ṁ|)`, `Ṁ` by
//!   central differences (`h = 1e-6`), so about 1e-9 is the floor;
//! * `max_power_rel`: `|d(T + V)/dt − q̇ᵀτ| / max(1, |q̇ᵀτ|)` along the motion,
//!   by central differences.

use std::path::Path;

use nalgebra::DMatrix;
use serde_json::json;
use shri_core::rng::SplitMix64;
use shri_dynamics::{
    Data, Model, aba, coriolis_matrix, crba, kinetic_energy, mass_matrix_solve, potential_energy,
    rnea,
};

use super::load_model;
use crate::CaseError;

/// Runs the command.
pub fn run(urdf: &Path, samples: usize, seed: u64, as_json: bool) -> Result<(), CaseError> {
    let model = load_model(urdf)?;
    let report = report(&model, samples, seed)
        .map_err(|e| CaseError(format!("{}: {}", urdf.display(), e.0)))?;
    if as_json {
        println!("{report}");
    } else {
        println!("{}", serde_json::to_string_pretty(&report)?);
    }
    Ok(())
}

/// The checks on `samples` seeded states, as the JSON object `run` prints.
pub fn report(model: &Model, samples: usize, seed: u64) -> Result<serde_json::Value, CaseError> {
    let n = model.nv();
    if n == 0 {
        return Err(CaseError(
            "the robot has no moving joints: nothing to check".into(),
        ));
    }
    if samples == 0 {
        return Err(CaseError("--samples must be at least 1".into()));
    }
    let mut d = Data::new(model);
    let mut rng = SplitMix64::new(seed);
    let (mut min_ratio, mut rnea_aba, mut skew, mut power) =
        (f64::INFINITY, 0.0f64, 0.0f64, 0.0f64);
    let h = 1e-6;
    for _ in 0..samples {
        let q = model.sample_configuration(|lo, hi| rng.range(lo, hi));
        let qd: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        let tau: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        let m = crba(model, &mut d, &q)?.clone();
        let eig = m.clone().symmetric_eigenvalues();
        min_ratio = min_ratio.min(eig.min() / eig.max());
        let mut x = vec![0.0; n];
        if let Err(e) = mass_matrix_solve(model, &mut d, &q, &mut x) {
            return Err(CaseError(format!("{e} at q = {q:?}")));
        }
        let qdd = aba(model, &mut d, &q, &qd, &tau)?.to_vec();
        let back = rnea(model, &mut d, &q, &qd, &qdd)?;
        let scale = tau.iter().fold(1.0f64, |a, t| a.max(t.abs()));
        rnea_aba = rnea_aba.max(
            back.iter()
                .zip(&tau)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                / scale,
        );
        let c = coriolis_matrix(model, &mut d, &q, &qd)?.clone();
        let shifted = |s: f64| {
            q.iter()
                .zip(&qd)
                .map(|(a, b)| a + s * h * b)
                .collect::<Vec<f64>>()
        };
        let mp = crba(model, &mut d, &shifted(1.0))?.clone();
        let mm = crba(model, &mut d, &shifted(-1.0))?.clone();
        let mdot: DMatrix<f64> = (mp - mm) / (2.0 * h);
        let k = &mdot - &c * 2.0;
        skew = skew.max((&k + k.transpose()).amax() / mdot.amax().max(1.0));
        let mut energy = |s: f64| -> Result<f64, CaseError> {
            let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * h * b).collect();
            let vs: Vec<f64> = qd.iter().zip(&qdd).map(|(a, b)| a + s * h * b).collect();
            Ok(kinetic_energy(model, &mut d, &qs, &vs)? + potential_energy(model, &mut d, &qs)?)
        };
        let de = (energy(1.0)? - energy(-1.0)?) / (2.0 * h);
        let p: f64 = qd.iter().zip(&tau).map(|(a, b)| a * b).sum();
        power = power.max((de - p).abs() / p.abs().max(1.0));
    }
    Ok(json!({
        "robot": model.name(),
        "nv": n,
        "samples": samples,
        "seed": seed,
        "min_mass_eigen_ratio": min_ratio,
        "max_rnea_aba_rel": rnea_aba,
        "max_skew_rel": skew,
        "max_power_rel": power,
    }))
}
