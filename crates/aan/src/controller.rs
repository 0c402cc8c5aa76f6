//! [`AanController`]: the computed-torque neural controller (6.10) with the
//! weight law (6.14) or (6.19), as a [`shri_core::Controller`].

use shri_core::{
    ControlError, Controller, Reference, StepMemo, check_finite_output, check_step_inputs,
};
use shri_dynamics::{Data, Model, rnea};
use shri_nn::{RbfNetwork, aan_learning_signal, assist_as_needed};

use crate::Error;
use crate::config::{AanConfig, Law};

/// The chapter-6 controller for an `n`-joint arm `M q̈ + C q̇ + G = τ + f_h`
/// (6.1), built on the nominal model `M₀, C₀, G₀` of (6.2):
///
/// ```text
/// e = q − q_d,  ė = q̇ − q̇_d,  E = Z = [e; ė]                       §6.3, §6.6
/// f̂ = ω̂ᵀ h(Z)                                                      (6.9)
/// τ = M₀(q)(q̈_d − k_v ė − k_p e + f̂) + C₀(q, q̇) q̇ + G₀(q)          (6.10)
/// ω̂̇ = γ(h sᵀ − σω̂)                               (6.14) + σ, or
/// ω̂̇ = γ(h sᵀ − (‖E‖/ι) Ωω̂ − σω̂),  Ωω̂ = h(hᵀω̂)/(hᵀh)    (6.19) corrected
/// s = (EᵀPΓ)ᵀ,  Γ = [0; −I] (ERRATA ch. 6),  PΠ + ΠᵀP = −Q,  Π = [[0, I], [−k_p, −k_v]]
/// ```
///
/// * **State** `ξ = ω̂`, `l × n` row-major, node-major (`ξ[j·n + k]` is the
///   weight of node `j` for joint `k`), as in shri-nn.
/// * **Measurement** `y = [q; q̇]` (`2n`); reference `r` with `n` channels
///   (position, velocity and acceleration are read).
/// * **Command** `u = τ` (`n`, N·m).
///
/// `M₀ a + C₀ q̇ + G₀` is evaluated as one RNEA pass `rnea(q, q̇, a)` with
/// `a = q̈_d − k_v ė − k_p e + f̂` — exactly `crba(q)·a + rnea(q, q̇, 0)`,
/// at the cost of one pass (checked in the tests). `P` is computed once, in
/// [`AanController::new`]. `output` and `derivative` allocate nothing (all
/// scratch is preallocated; a counting-allocator test checks it), and when
/// they are called with the same arguments (as the simulator and a sampled
/// loop do) the second reuses the first's basis and estimate.
///
/// A measurement, state or reference with a wrong length or a non-finite
/// entry is refused with a [`ControlError`] (`derivative` writes NaN into
/// `ξ̇` then, so a simulator stops on it); the command is never non-finite.
#[derive(Debug, Clone)]
pub struct AanController {
    model: Model,
    data: Data,
    cfg: AanConfig,
    n: usize,
    law: Law,
    network: RbfNetwork,
    /// `P`, row-major `2n × 2n`.
    p: Vec<f64>,
    lambda_max_p: f64,
    lambda_min_q: f64,
    /// The arguments of the last successful [`AanController::prepare`]: the
    /// simulator (and a sampled loop) calls `output` and `derivative` with
    /// the same arguments, so the second reuses `z`, `h` and `f̂`.
    memo: StepMemo,
    // scratch
    z: Vec<f64>,
    h: Vec<f64>,
    f_hat: Vec<f64>,
    acc: Vec<f64>,
    s: Vec<f64>,
}

impl AanController {
    /// The controller on the nominal `model` (`M₀, C₀, G₀`).
    ///
    /// # Errors
    /// Everything [`AanConfig::validate`] refuses, for `n = model.nv()`
    /// joints, naming the field.
    pub fn new(model: Model, cfg: AanConfig) -> Result<Self, Error> {
        let n = model.nv();
        let v = cfg.check(n)?;
        let two_n = 2 * n;
        let mut p = vec![0.0; two_n * two_n];
        for r in 0..two_n {
            for c in 0..two_n {
                p[r * two_n + c] = v.p[(r, c)];
            }
        }
        let lambda_max_p = v.p.clone().symmetric_eigenvalues().max();
        let lambda_min_q = v.q.clone().symmetric_eigenvalues().min();
        let l = v.network.n_nodes();
        let data = Data::new(&model);
        Ok(Self {
            model,
            data,
            cfg,
            n,
            law: v.law,
            network: v.network,
            p,
            lambda_max_p,
            lambda_min_q,
            memo: StepMemo::new(l * n, two_n, n),
            z: vec![0.0; two_n],
            h: vec![0.0; l],
            f_hat: vec![0.0; n],
            acc: vec![0.0; n],
            s: vec![0.0; n],
        })
    }

    /// `ω̂(0)`: every weight [`AanConfig::initial_weight`].
    pub fn initial_state(&self) -> Vec<f64> {
        vec![self.cfg.initial_weight; self.network.n_nodes() * self.n]
    }

    /// Number of joints `n`.
    pub fn n_joints(&self) -> usize {
        self.n
    }

    /// Number of nodes `l`.
    pub fn n_nodes(&self) -> usize {
        self.network.n_nodes()
    }

    /// The configuration.
    pub fn config(&self) -> &AanConfig {
        &self.cfg
    }

    /// The nominal model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The network `h(Z)`.
    pub fn network(&self) -> &RbfNetwork {
        &self.network
    }

    /// `P = Pᵀ > 0` solving `PΠ + ΠᵀP = −Q` (6.14), row-major `2n × 2n`.
    pub fn p(&self) -> &[f64] {
        &self.p
    }

    /// `λ_max(P)`.
    pub fn lambda_max_p(&self) -> f64 {
        self.lambda_max_p
    }

    /// `λ_min(Q)`.
    pub fn lambda_min_q(&self) -> f64 {
        self.lambda_min_q
    }

    /// `ζ = 2λ_max(P)/λ_min(Q)`: the residue radius of Theorem 6.1 (i) is
    /// `r = ζ‖ε*‖` for the law (6.14). With ERRATA's `Γ = [0; −I]`,
    /// `‖PΓε‖ ≤ λ_max(P)‖ε‖` and the printed `1/m₀` factor of (6.18) is gone.
    /// A bound on `‖E‖ = ‖[e; ė]‖`.
    pub fn zeta(&self) -> f64 {
        2.0 * self.lambda_max_p / self.lambda_min_q
    }

    /// The Frobenius norm `‖ω̂‖_F` of a state.
    pub fn weight_norm(xi: &[f64]) -> f64 {
        xi.iter().map(|w| w * w).sum::<f64>().sqrt()
    }

    /// The estimate `f̂ = ω̂ᵀh(Z)` of (6.9) at this state and measurement,
    /// into `f_hat` (`n`, rad/s²: `f` of (6.8) is an acceleration).
    /// Allocates nothing.
    ///
    /// # Errors
    /// As [`Controller::output`] for the inputs; [`ControlError::Size`] for
    /// `f_hat`.
    pub fn estimate(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
        f_hat: &mut [f64],
    ) -> Result<(), ControlError> {
        self.prepare(t, xi, y, r)?;
        size("f_hat", self.n, f_hat.len())?;
        f_hat.copy_from_slice(&self.f_hat);
        Ok(())
    }

    /// Checks the inputs and fills `z = E`, `h` and `f̂`.
    fn prepare(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
    ) -> Result<(), ControlError> {
        let n = self.n;
        if self.memo.hit(t, xi, y, r) {
            return Ok(());
        }
        self.memo.invalidate();
        check_step_inputs(
            t,
            (xi, self.network.n_nodes() * n),
            (y, 2 * n),
            (r, n),
            true,
        )?;
        for i in 0..n {
            self.z[i] = y[i] - r.pos[i];
            self.z[n + i] = y[n + i] - r.vel[i];
        }
        self.network.basis(&self.z, &mut self.h);
        self.network.output(xi, &self.h, &mut self.f_hat);
        self.memo.store(t, xi, y, r);
        Ok(())
    }
}

fn size(signal: &'static str, expected: usize, actual: usize) -> Result<(), ControlError> {
    if expected == actual {
        Ok(())
    } else {
        Err(ControlError::Size {
            signal,
            expected,
            actual,
        })
    }
}

impl Controller for AanController {
    fn n_states(&self) -> usize {
        self.network.n_nodes() * self.n
    }

    fn n_outputs(&self) -> usize {
        self.n
    }

    /// (6.10): `τ = M₀(q̈_d − k_v ė − k_p e + f̂) + C₀q̇ + G₀`.
    fn output(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        self.prepare(t, xi, y, r)?;
        let n = self.n;
        size("u", n, u.len())?;
        let (kp, kv) = (&self.cfg.kp, &self.cfg.kv);
        for i in 0..n {
            let mut a = r.acc[i] + self.f_hat[i];
            for j in 0..n {
                a -= kv[i * n + j] * self.z[n + j] + kp[i * n + j] * self.z[j];
            }
            if !a.is_finite() {
                // finite inputs, but weights so large that f̂ overflowed
                return Err(ControlError::NonFiniteOutput {
                    channel: i,
                    value: a,
                    t,
                });
            }
            self.acc[i] = a;
        }
        let (q, qd) = y.split_at(n);
        let tau = rnea(&self.model, &mut self.data, q, qd, &self.acc).map_err(|e| {
            ControlError::Infeasible {
                what: format!("nominal dynamics: {e}"),
                value: f64::NAN,
                bound: 0.0,
                t,
            }
        })?;
        u.copy_from_slice(tau);
        check_finite_output(t, u)
    }

    /// (6.14) or (6.19), both with σ-modification (see [`crate::WeightLaw`]).
    fn derivative(&mut self, t: f64, xi: &[f64], y: &[f64], r: &Reference, dxi: &mut [f64]) {
        if self.prepare(t, xi, y, r).is_err() || dxi.len() != xi.len() {
            dxi.fill(f64::NAN);
            return;
        }
        // s = (EᵀPΓ)ᵀ with Γ = [0; −I]
        aan_learning_signal(&self.z, &self.p, &mut self.s);
        let n = self.n;
        match self.law {
            Law::Plain { gamma, sigma } => {
                // (6.14): ω̂̇ = γ h EᵀPΓ, plus the σ-modification −γσω̂
                for (j, hj) in self.h.iter().enumerate() {
                    for k in 0..n {
                        let i = j * n + k;
                        dxi[i] = gamma * (hj * self.s[k] - sigma * xi[i]);
                    }
                }
            }
            Law::Aan(gains) => {
                let e_norm = self.z.iter().map(|v| v * v).sum::<f64>().sqrt();
                assist_as_needed(&gains, e_norm, &self.s, &self.h, xi, dxi);
            }
        }
    }
}
