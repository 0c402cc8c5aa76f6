//! Shared helpers of the integration tests.
#![allow(dead_code)]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::DMatrix;
use shri_core::rng::SplitMix64;
use shri_dynamics::{MimicMode, Model, UrdfOptions, robots};

/// Every bundled robot, and the tree robot again with its mimic joint
/// coupled (`tree-coupled`, one degree of freedom fewer): every property
/// test runs on a coupled model too.
pub fn all_models() -> Vec<(&'static str, Model)> {
    let mut all: Vec<(&'static str, Model)> = robots::ALL
        .iter()
        .map(|(name, urdf)| {
            (
                *name,
                Model::from_urdf_str(urdf).unwrap_or_else(|e| panic!("{name}: {e}")),
            )
        })
        .collect();
    all.push(("tree-coupled", coupled_tree()));
    all
}

/// The bundled tree robot with `r_wrist_1` coupled to `r_elbow`.
pub fn coupled_tree() -> Model {
    let options = UrdfOptions::default().with_mimic(MimicMode::Coupled);
    let loaded = Model::load_urdf_str(robots::TREE, options).expect("the tree robot loads");
    assert_eq!(loaded.model.nv() + 1, loaded.model.n_joints());
    loaded.model
}

/// A random state: q within the limits (or ±π), qd, qdd, tau in ±2.
pub struct State {
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    pub tau: Vec<f64>,
}

pub fn random_state(model: &Model, rng: &mut SplitMix64) -> State {
    let q = model.sample_configuration(|lo, hi| rng.range(lo, hi));
    let n = model.nv();
    let mut v = |k: f64| (0..n).map(|_| rng.range(-k, k)).collect::<Vec<f64>>();
    State {
        q,
        qd: v(2.0),
        qdd: v(2.0),
        tau: v(2.0),
    }
}

/// `max |a − b| / max(1, max |b|)`.
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

pub fn mat_rel_err(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    rel_err(a.as_slice(), b.as_slice())
}

/// `x + h·d`.
pub fn axpy(x: &[f64], h: f64, d: &[f64]) -> Vec<f64> {
    x.iter().zip(d).map(|(a, b)| a + h * b).collect()
}
