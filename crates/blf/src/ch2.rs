//! The chapter-2 controller: neural adaptive backstepping through DC-motor
//! actuators under time-varying asymmetric joint-position constraints,
//! (2.10)–(2.24) with the ERRATA ch. 2 corrections.
//!
//! Plant: (2.4), `x₁ = q`, `x₂ = q̇`, `x₃ = I` (armature currents); the
//! controller reads `y = [q, q̇, I]` and commands the armature voltages `u`
//! (the plant applies its own limiter `U(u) = u_M tanh(u/u_M)`).
//!
//! Per joint `i`, with the interval `k̲_o < q < k̄_o` of a [`BoundSource`]:
//!
//! ```text
//! e₁ = q − x_d;  k_hi = k̄_o − x_d, k_lo = x_d − k̲_o  (ERRATA: two positive distances)
//! k_b = k_hi if e₁ ≥ 0 else k_lo;  ξ = e₁ / k_b ∈ (−1, 1)            (2.6)
//! α  = ẋ_d − k₁ e₁ + (k̇_b/k_b) e₁ (1 − sinc(π ξ²))                    (2.10), removable form (ERRATA)
//! e₂ = q̇ − α;  Ξ = e₁ sec²(π ξ²/2)
//! τ_l = Ŵ₁ᵀh₁(Z₁) − D̂_r tanh(e₂/η₁) − f̄ tanh(e₂/η₂),  Z₁ = [q, q̇, α] ∈ ℝ³ⁿ   (2.17)
//! τ_d = K_N⁻¹ (τ_l − k₂ e₂ − Ξ)                                         (2.16)
//! T_d = τ_M tanh(τ_d/τ_M)  (or T_d = τ_d without saturation);  e₃ = I − T_d
//! u  = Ŵ₂ᵀh₂(Z₂) − D̂_a tanh(e₃/η₃) − k₃ e₃ − K_N e₂,  Z₂ = [q, q̇, I, α, T_d] ∈ ℝ⁵ⁿ  (2.20)–(2.21)
//! ```
//!
//! and the adaptive laws (2.24) (ERRATA: `Ŵ ∈ ℝ^{l×n}`, per joint):
//! `Ŵ̇₁ᵢ = −Γ₁ᵢ(e₂ᵢ h₁ + σ₁ᵢ Ŵ₁ᵢ)`, `Ŵ̇₂ᵢ = −Γ₂ᵢ(e₃ᵢ h₂ + σ₂ᵢ Ŵ₂ᵢ)`,
//! `D̂̇_rᵢ = e₂ᵢ tanh(e₂ᵢ/η₁ᵢ) − σ_rᵢ D̂_rᵢ`, `D̂̇_aᵢ = e₃ᵢ tanh(e₃ᵢ/η₃ᵢ) − σ_aᵢ D̂_aᵢ`.
//!
//! **Units (ERRATA (2.16)–(2.21)):** `τ_d`, `T_d` and `τ_M` are armature
//! *current* references (A), despite their names; `K_N τ_d` is a torque.
//!
//! **Where the guarantee ends (ERRATA ch. 2):** the first network's target
//! `Cα + G + Mα̇ − K_N Δτ_d` contains `Δτ_d = T_d − τ_d`, which is unbounded
//! near the barrier, so the proof does not cover the saturated loop near the
//! constraint; the case studies measure the closest approach instead.
//!
//! The controller state is `ξ = [Ŵ₁ (l·n), Ŵ₂ (l·n), D̂_r (n), D̂_a (n)]`,
//! the weights node-major (`Ŵ[j·n + i]`: node `j`, joint `i`).

use shri_core::{ControlError, Controller, Reference, check_finite_output};
use shri_nn::{NetworkConfig, RbfNetwork};

use crate::BlfError;
use crate::barrier::sinc_of_double;
use crate::bounds::{BoundSource, Bounds, Interval};

/// Builds `network` on `n_inputs` inputs, the error naming the field.
pub(crate) fn build_network(
    network: &NetworkConfig,
    n_inputs: usize,
) -> Result<RbfNetwork, BlfError> {
    network
        .build(n_inputs)
        .map_err(|e| BlfError::Config(shri_core::ConfigError::new("network", e.to_string())))
}

/// Gains and constants of the chapter-2 controller, one entry per joint.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct TanBlfConfig {
    /// `k₁ > 0` of (2.10) (1/s).
    pub k1: Vec<f64>,
    /// `k₂ > 0` of (2.16).
    pub k2: Vec<f64>,
    /// `k₃ > 0` of (2.20) (V/A).
    pub k3: Vec<f64>,
    /// `Γ₁ > 0` of (2.24).
    pub gamma1: Vec<f64>,
    /// `Γ₂ > 0` of (2.24).
    pub gamma2: Vec<f64>,
    /// `σ₁ ≥ 0` of (2.24).
    pub sigma1: Vec<f64>,
    /// `σ₂ ≥ 0` of (2.24).
    pub sigma2: Vec<f64>,
    /// `σ_r ≥ 0` of (2.24).
    pub sigma_r: Vec<f64>,
    /// `σ_a ≥ 0` of (2.24).
    pub sigma_a: Vec<f64>,
    /// `η₁ > 0` of (2.17) (rad/s).
    pub eta1: Vec<f64>,
    /// `η₂ > 0` of (2.17) (rad/s).
    pub eta2: Vec<f64>,
    /// `η₃ > 0` of (2.21) (A).
    pub eta3: Vec<f64>,
    /// `f̄ ≥ 0`, the known bound of the interaction force (Assumption 2.1) (N·m).
    pub f_bar: Vec<f64>,
    /// `K_N > 0`, the motors' torque constants (N·m/A), known to the controller.
    pub torque_constant: Vec<f64>,
    /// `τ_M > 0`, the bound of the current reference `T_d` (A; ERRATA: a
    /// current); `None` removes the saturation (§2.4.2).
    pub current_limit: Option<Vec<f64>>,
    /// The two networks.
    pub network: NetworkConfig,
    /// Initial `Ŵ₁`, `Ŵ₂`, `D̂_r`, `D̂_a` entries (§2.4: all 0.1).
    pub initial_estimate: f64,
}

impl TanBlfConfig {
    /// The §2.4 values for `n` joints: `k₁ = 3`, `k₂ = k₃ = 1`,
    /// `Γ₁ = Γ₂ = 100`, all `σ = 0.05`, all `η = 0.1`, 10 nodes per network
    /// centred on the diagonal of `[−3, 3]` with width 10, initial estimates
    /// 0.1; `f̄`, `K_N` and `τ_M` are the caller's (§2.4: `f̄ = [2, 2, 1]`,
    /// `K_N = 30`, `τ_M = [30, 30, 20]`).
    pub fn thesis_2_4(
        f_bar: Vec<f64>,
        torque_constant: Vec<f64>,
        current_limit: Option<Vec<f64>>,
    ) -> Self {
        let n = f_bar.len();
        Self {
            k1: vec![3.0; n],
            k2: vec![1.0; n],
            k3: vec![1.0; n],
            gamma1: vec![100.0; n],
            gamma2: vec![100.0; n],
            sigma1: vec![0.05; n],
            sigma2: vec![0.05; n],
            sigma_r: vec![0.05; n],
            sigma_a: vec![0.05; n],
            eta1: vec![0.1; n],
            eta2: vec![0.1; n],
            eta3: vec![0.1; n],
            f_bar,
            torque_constant,
            current_limit,
            network: NetworkConfig::diagonal(10, 10.0, -3.0, 3.0),
            initial_estimate: 0.1,
        }
    }

    /// Number of joints (the length of `k1`).
    pub fn n_joints(&self) -> usize {
        self.k1.len()
    }

    /// Checks sizes and signs, naming the field.
    ///
    /// # Errors
    /// [`BlfError::Config`] for a vector of the wrong length, a gain that
    /// must be positive and is not, a negative `σ` or `f̄`, or a non-finite
    /// value.
    pub fn validate(&self) -> Result<(), BlfError> {
        let n = self.n_joints();
        let positive: [(&str, &Vec<f64>); 9] = [
            ("k1", &self.k1),
            ("k2", &self.k2),
            ("k3", &self.k3),
            ("gamma1", &self.gamma1),
            ("gamma2", &self.gamma2),
            ("eta1", &self.eta1),
            ("eta2", &self.eta2),
            ("eta3", &self.eta3),
            ("torque_constant", &self.torque_constant),
        ];
        let non_negative: [(&str, &Vec<f64>); 5] = [
            ("sigma1", &self.sigma1),
            ("sigma2", &self.sigma2),
            ("sigma_r", &self.sigma_r),
            ("sigma_a", &self.sigma_a),
            ("f_bar", &self.f_bar),
        ];
        if n == 0 {
            return Err(BlfError::Config(shri_core::ConfigError::new(
                "k1",
                "no joints",
            )));
        }
        let check =
            |name: &str, v: &Vec<f64>, strict: bool| crate::error::joint_gains(name, v, n, strict);
        for (name, v) in positive {
            check(name, v, true)?;
        }
        for (name, v) in non_negative {
            check(name, v, false)?;
        }
        if let Some(m) = &self.current_limit {
            check("current_limit", m, true)?;
        }
        if !self.initial_estimate.is_finite() {
            return Err(BlfError::Config(shri_core::ConfigError::new(
                "initial_estimate",
                "must be finite",
            )));
        }
        Ok(())
    }
}

/// Internal signals of the last control step, for plots and metrics.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TanBlfSignals {
    /// `ξ = e₁/k_b` per joint, in `(−1, 1)`.
    pub xi: Vec<f64>,
    /// `e₁ = q − x_d`.
    pub e1: Vec<f64>,
    /// The virtual velocity `α` (2.10).
    pub alpha: Vec<f64>,
    /// `e₂ = q̇ − α`.
    pub e2: Vec<f64>,
    /// The current reference before saturation `τ_d` (A).
    pub tau_d: Vec<f64>,
    /// The saturated current reference `T_d` (A).
    pub t_d: Vec<f64>,
    /// `e₃ = I − T_d` (A).
    pub e3: Vec<f64>,
}

/// The chapter-2 controller as a [`Controller`] (see the module docs).
#[derive(Debug, Clone)]
pub struct TanBlfController<B = Bounds> {
    cfg: TanBlfConfig,
    bounds: B,
    net1: RbfNetwork,
    net2: RbfNetwork,
    intervals: Vec<Interval>,
    z1: Vec<f64>,
    z2: Vec<f64>,
    h1: Vec<f64>,
    h2: Vec<f64>,
    /// `tanh(e₂/η₁)` and `tanh(e₃/η₃)`: the robust terms' factors, which the
    /// control and the bound laws (2.24) share.
    th_r: Vec<f64>,
    th_a: Vec<f64>,
    nn1: Vec<f64>,
    nn2: Vec<f64>,
    sig: TanBlfSignals,
    memo: shri_core::StepMemo,
}

impl<B: BoundSource> TanBlfController<B> {
    /// A controller for `cfg.n_joints()` joints constrained by `bounds`.
    ///
    /// # Errors
    /// An invalid configuration, or bounds with another number of channels.
    pub fn new(cfg: TanBlfConfig, bounds: B) -> Result<Self, BlfError> {
        cfg.validate()?;
        let n = cfg.n_joints();
        if bounds.n_channels() != n {
            return Err(BlfError::Config(shri_core::ConfigError::new(
                "bounds",
                format!("{} channels for {n} joints", bounds.n_channels()),
            )));
        }
        let net1 = build_network(&cfg.network, 3 * n)?;
        let net2 = build_network(&cfg.network, 5 * n)?;
        let l = cfg.network.n_nodes;
        let v = || vec![0.0; n];
        Ok(Self {
            bounds,
            net1,
            net2,
            intervals: vec![Interval::default(); n],
            z1: vec![0.0; 3 * n],
            z2: vec![0.0; 5 * n],
            h1: vec![0.0; l],
            h2: vec![0.0; l],
            th_r: v(),
            th_a: v(),
            nn1: v(),
            nn2: v(),
            sig: TanBlfSignals {
                xi: v(),
                e1: v(),
                alpha: v(),
                e2: v(),
                tau_d: v(),
                t_d: v(),
                e3: v(),
            },
            memo: shri_core::StepMemo::new(2 * l * n + 2 * n, 3 * n, n),
            cfg,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &TanBlfConfig {
        &self.cfg
    }

    /// The constraint source.
    pub fn bounds(&self) -> &B {
        &self.bounds
    }

    /// The initial controller state: every estimate at
    /// `cfg.initial_estimate`.
    pub fn initial_state(&self) -> Vec<f64> {
        vec![self.cfg.initial_estimate; self.n_states()]
    }

    /// Internal signals of the last [`Controller::output`] call.
    pub fn signals(&self) -> &TanBlfSignals {
        &self.sig
    }

    /// Offsets of `Ŵ₁`, `Ŵ₂`, `D̂_r`, `D̂_a` in the state vector, and the
    /// number of entries of each weight matrix.
    pub fn state_layout(&self) -> (usize, usize, usize, usize, usize) {
        let n = self.cfg.n_joints();
        let w = self.cfg.network.n_nodes * n;
        (0, w, 2 * w, 2 * w + n, w)
    }

    /// Everything both `output` and `derivative` need, into the scratch
    /// buffers: errors, `α`, bases, network outputs, current references.
    fn evaluate(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
    ) -> Result<(), ControlError> {
        if self.memo.hit(t, xi, y, r) {
            return Ok(());
        }
        self.memo.invalidate();
        let n = self.cfg.n_joints();
        shri_core::check_step_inputs(t, (xi, self.n_states()), (y, 3 * n), (r, n), false)?;
        let (o_w1, o_w2, o_dr, _o_da, _) = self.state_layout();
        let l = self.cfg.network.n_nodes;
        self.bounds.eval(t, r, &mut self.intervals);
        let (q, rest) = y.split_at(n);
        let (qd, cur) = rest.split_at(n);
        for i in 0..n {
            let d = self.intervals[i].distances(r.pos[i], r.vel[i]);
            let e1 = q[i] - r.pos[i];
            let (kb, kbd) = if e1 >= 0.0 {
                (d.k_hi, d.d_k_hi)
            } else {
                (d.k_lo, d.d_k_lo)
            };
            if kb.is_nan() || kb <= 0.0 {
                // the reference itself is outside its interval (Assumption 2.2)
                return Err(ControlError::Infeasible {
                    what: format!("x_d[{i}] inside its bounds (k_b)"),
                    value: kb,
                    bound: 0.0,
                    t,
                });
            }
            let x = e1 / kb;
            if x.abs() >= 1.0 {
                return Err(ControlError::Infeasible {
                    what: format!("xi[{i}] = e1/k_b"),
                    value: x,
                    bound: 1.0,
                    t,
                });
            }
            let u = std::f64::consts::FRAC_PI_2 * x * x;
            let (sin_u, c) = u.sin_cos();
            // sinc(πξ²) = sinc(2u)
            let alpha = r.vel[i] - self.cfg.k1[i] * e1
                + (kbd / kb) * e1 * (1.0 - sinc_of_double(u, sin_u, c));
            self.sig.xi[i] = x;
            self.sig.e1[i] = e1;
            self.sig.alpha[i] = alpha;
            self.sig.e2[i] = qd[i] - alpha;
            // Ξ = e₁ sec²(πξ²/2), kept in tau_d until the NN term is known
            self.sig.tau_d[i] = e1 / (c * c);
            self.z1[i] = q[i];
            self.z1[n + i] = qd[i];
            self.z1[2 * n + i] = alpha;
        }
        self.net1.basis(&self.z1, &mut self.h1);
        self.net1
            .output(&xi[o_w1..o_w1 + l * n], &self.h1, &mut self.nn1);
        for i in 0..n {
            let e2 = self.sig.e2[i];
            self.th_r[i] = shri_core::math::tanh(e2 / self.cfg.eta1[i]);
            let tau_l = self.nn1[i]
                - xi[o_dr + i] * self.th_r[i]
                - self.cfg.f_bar[i] * shri_core::math::tanh(e2 / self.cfg.eta2[i]);
            let big_xi = self.sig.tau_d[i];
            let tau_d = (tau_l - self.cfg.k2[i] * e2 - big_xi) / self.cfg.torque_constant[i];
            let t_d = match &self.cfg.current_limit {
                Some(m) => m[i] * shri_core::math::tanh(tau_d / m[i]),
                None => tau_d,
            };
            self.sig.tau_d[i] = tau_d;
            self.sig.t_d[i] = t_d;
            self.sig.e3[i] = cur[i] - t_d;
            self.th_a[i] = shri_core::math::tanh(self.sig.e3[i] / self.cfg.eta3[i]);
            self.z2[i] = q[i];
            self.z2[n + i] = qd[i];
            self.z2[2 * n + i] = cur[i];
            self.z2[3 * n + i] = self.sig.alpha[i];
            self.z2[4 * n + i] = t_d;
        }
        self.net2.basis(&self.z2, &mut self.h2);
        self.net2
            .output(&xi[o_w2..o_w2 + l * n], &self.h2, &mut self.nn2);
        self.memo.store(t, xi, y, r);
        Ok(())
    }
}

impl<B: BoundSource> Controller for TanBlfController<B> {
    fn n_states(&self) -> usize {
        let n = self.cfg.n_joints();
        2 * self.cfg.network.n_nodes * n + 2 * n
    }
    fn n_outputs(&self) -> usize {
        self.cfg.n_joints()
    }
    fn output(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        self.evaluate(t, xi, y, r)?;
        let n = self.cfg.n_joints();
        let (_, _, _, o_da, _) = self.state_layout();
        for i in 0..n {
            let e3 = self.sig.e3[i];
            // (2.20)–(2.21)
            u[i] = self.nn2[i]
                - xi[o_da + i] * self.th_a[i]
                - self.cfg.k3[i] * e3
                - self.cfg.torque_constant[i] * self.sig.e2[i];
        }
        check_finite_output(t, u)
    }
    fn derivative(&mut self, t: f64, xi: &[f64], y: &[f64], r: &Reference, dxi: &mut [f64]) {
        if self.evaluate(t, xi, y, r).is_err() {
            // outside the law's domain: the simulation stops on the NaN and
            // `output` names the reason
            dxi.fill(f64::NAN);
            return;
        }
        let n = self.cfg.n_joints();
        let (o_w1, o_w2, o_dr, o_da, w) = self.state_layout();
        let c = &self.cfg;
        // (2.24), ERRATA: per joint, Ŵ ∈ ℝ^{l×n}
        shri_nn::laws::sigma_modification(
            &c.gamma1,
            &c.sigma1,
            &self.sig.e2,
            &self.h1,
            &xi[o_w1..o_w1 + w],
            &mut dxi[o_w1..o_w1 + w],
        );
        shri_nn::laws::sigma_modification(
            &c.gamma2,
            &c.sigma2,
            &self.sig.e3,
            &self.h2,
            &xi[o_w2..o_w2 + w],
            &mut dxi[o_w2..o_w2 + w],
        );
        // (2.24) lines 3–4, with the tanh factors the control used
        shri_nn::laws::bound_estimator_given_tanh(
            &self.th_r,
            &c.sigma_r,
            &self.sig.e2,
            &xi[o_dr..o_dr + n],
            &mut dxi[o_dr..o_dr + n],
        );
        shri_nn::laws::bound_estimator_given_tanh(
            &self.th_a,
            &c.sigma_a,
            &self.sig.e3,
            &xi[o_da..o_da + n],
            &mut dxi[o_da..o_da + n],
        );
    }
}
