//! Algorithm 4.1 as one type: the outer loop that adapts the robot's target
//! impedance.

use shri_nn::{ImpedanceGains, RbfNetwork, impedance_backprop, impedance_estimate};

use crate::config::OuterLoopConfig;
use crate::error::Error;

/// Algorithm 4.1 (§4.3.3), "Updating of impedance parameters", with the
/// projection of ERRATA ch. 4:
///
/// ```text
/// input   ẋ_b, f_H, Z₂ = [e₁, e₂, ẋ_b, ė₁, f_H]
/// h₂ = h₂(Z₂)                                            (1.2)
/// B̂_{r,i} = max(Ŵ_{2i}ᵀh₂, B_min)                         (4.26), projected
/// λ_{2,i} = B̂_{r,i}/2,  K̂_{r,i} = λ_{2,i}²,  M_{r,i} = 1   (4.25)
/// Ŵ̇_{2i} = −η_i ẋ_{b,i}(r₁ f_{H,i} − r₂ e_{2,i}/K̂_{r,i}) h₂  (4.29), projected
/// output  B̂_r, K̂_r
/// ```
///
/// (4.30) is the integral of (4.29): the weights `Ŵ₂` live in the
/// controller's state and the simulator integrates them. The laws are
/// [`shri_nn::impedance_estimate`] and [`shri_nn::impedance_backprop`]; this
/// type owns the network and the scratch buffers so that a step allocates
/// nothing.
#[derive(Debug, Clone)]
pub struct ImpedanceAdaptation {
    net: RbfNetwork,
    gains: ImpedanceGains,
    w0: f64,
    h: Vec<f64>,
    b: Vec<f64>,
    k: Vec<f64>,
}

impl ImpedanceAdaptation {
    /// The outer loop for `n` task coordinates (`n = cfg.eta.len()`).
    ///
    /// # Errors
    /// [`Error::Config`] or [`Error::Network`] naming the field.
    pub fn new(cfg: &OuterLoopConfig) -> Result<Self, Error> {
        let n = cfg.eta.len();
        let net = crate::config::build_network(&cfg.network, "outer.network", 5 * n)?;
        let gains =
            ImpedanceGains::new(cfg.eta.clone(), cfg.r1, cfg.r2, cfg.b_min).map_err(|source| {
                Error::Network {
                    which: "outer",
                    source,
                }
            })?;
        let l = net.n_nodes();
        Ok(Self {
            net,
            gains,
            w0: cfg.w0,
            h: vec![0.0; l],
            b: vec![0.0; n],
            k: vec![0.0; n],
        })
    }

    /// Task coordinates `n`.
    pub fn n_task(&self) -> usize {
        self.b.len()
    }

    /// Number of weights `l·n` (`Ŵ₂` row-major `l × n`).
    pub fn n_weights(&self) -> usize {
        self.h.len() * self.b.len()
    }

    /// `Ŵ₂(0)`: every entry the configured `w0`.
    pub fn initial_weights(&self) -> Vec<f64> {
        vec![self.w0; self.n_weights()]
    }

    /// The network `h₂`.
    pub fn network(&self) -> &RbfNetwork {
        &self.net
    }

    /// Evaluates `h₂(Z₂)` and the impedance `B̂_r`, `K̂_r` (returned) for
    /// weights `w2`. `z2` has length `5n`.
    ///
    /// # Panics
    /// On slices of the wrong length (a caller bug).
    pub fn evaluate(&mut self, z2: &[f64], w2: &[f64]) -> (&[f64], &[f64]) {
        self.net.basis(z2, &mut self.h);
        impedance_estimate(&self.gains, w2, &self.h, &mut self.b, &mut self.k);
        (&self.b, &self.k)
    }

    /// The weight rate (4.29) at the basis of the last [`evaluate`](Self::evaluate).
    ///
    /// # Panics
    /// On slices of the wrong length (a caller bug).
    pub fn rate(&self, f_h: &[f64], e2: &[f64], xb_dot: &[f64], w2: &[f64], dw2: &mut [f64]) {
        impedance_backprop(&self.gains, f_h, e2, xb_dot, &self.h, w2, dw2);
    }

    /// `B̂_r` of the last evaluation.
    pub fn damping(&self) -> &[f64] {
        &self.b
    }

    /// `K̂_r` of the last evaluation.
    pub fn stiffness(&self) -> &[f64] {
        &self.k
    }
}
