//! The chapter-3 controller: neural adaptive tracking under joint-velocity
//! constraints with a secant (3.13) or log (3.35) barrier on the velocity
//! error, symmetric constant (3.20) or asymmetric time-varying (3.33)
//! bounds, for a torque-driven arm `M q̈ + C q̇ + G = T(τ) + f` (3.6); ERRATA
//! ch. 3 applied.
//!
//! Per joint `i`:
//!
//! ```text
//! e = q − x_d;  α = −c₁ tanh(e) + ẋ_d   (3.11), so |α| ≤ ᾱ = c₁ + x̄_d1
//! z = q̇ − α;   α̇ = −c₁ sech²(e)(q̇ − ẋ_d) + ẍ_d   (3.16)
//! Z = [e, z, α, Λ] ∈ ℝ⁴ⁿ, Λ = πz²/(2k²)      (3.17)
//! τ = −ω̂ᵀh(Z) − f̂ tanh(z/φ) − c₂ z − k₁ e/√(1 + e²) + τ_b
//! ω̂̇ᵢ = Πᵢ(hᵢ zᵢ − σ_ω ω̂ᵢ)   (3.21);   f̂̇ᵢ = zᵢ tanh(zᵢ/φ) − σ_f f̂ᵢ   (3.22, ERRATA: f̂ estimates the bound f_M)
//! ```
//!
//! The barrier term `τ_b` cancels the barrier's share of `V̇`. With the
//! barrier `V_b(z; k)` of [`crate::barrier`] and `g_z = (∂V_b/∂z)/z`,
//! `g_k = (∂V_b/∂k)/z` (both finite at `z = 0`):
//! `τ_b = −g_z (c₃ z + a − α̇) − g_k k̇` — for the secant barrier with a
//! constant `k_c` this is (3.20)'s `−(π/k_c²)(c₃z + a − α̇) Υ`, for the log
//! barrier (3.37)'s `−(c₃z + a − α̇)/(k_c² − z²)`, and with a time-varying
//! `k_w` (3.33). The bound switches on `sign(z)` (ERRATA (3.31)).
//!
//! **The acceleration `a = q̈` (ERRATA (3.20), (3.33), (3.37)).** The law
//! needs the joint acceleration, which depends on the control itself. Two
//! options:
//! * [`Acceleration::Filtered`] (the thesis): `a` from a first-order
//!   filtered derivative of `q̇` with time constant `τ_f`, a controller
//!   state `v` with `v̇ = (q̇ − v)/τ_f`, `a ≈ (q̇ − v)/τ_f`; in sampled mode
//!   with `τ_f` equal to the period it is the previous-sample difference. The
//!   estimate lags the true acceleration, so the guarantee can be lost near
//!   the barrier.
//! * [`Acceleration::InertiaWeighted`] (ERRATA, derivation (D)): one barrier
//!   on the inertia-weighted error, `V₂ = V₁ + ½zᵀMz + sec(π zᵀMz/(2k_m²)) − 1`,
//!   whose derivative `(1 + g) zᵀ(τ + Δτ + f − Cα − G − Mα̇)`,
//!   `g = (π/k_m²) sec u tan u`, `u = π zᵀMz/(2k_m²)`, needs no
//!   acceleration. The controller then uses
//!   `τ = −ω̂ᵀh − f̂ tanh(z/φ) − c₂ z − c₃ g z − k₁ e/((1 + g)√(1 + e²))`
//!   (the `c₃ g z` term, ours, plays the part of (3.20)'s `c₃` term: it adds
//!   `−(1 + g) c₃ g zᵀz` to `V̇`, growing without bound at the barrier, so
//!   that the push-back beats the bounded unmodelled terms) and the laws
//!   `ω̂̇ᵢ = Πᵢ((1 + g) hᵢ zᵢ − σ_ω ω̂ᵢ)`, `f̂̇ᵢ = (1 + g) zᵢ tanh(zᵢ/φ) − σ_f f̂ᵢ`.
//!   The cost: it needs `M(q)` (a model, supplied as a closure), and the
//!   bound is an ellipsoid, `zᵀMz < k_m²`, so each `|zᵢ| < k_m/√λ_min(M)`.
//!
//! **Where the guarantee holds (ERRATA (3.24)):** `V̇ ≤ −ᾱV + β̄` holds on
//! `|e| ≤ ē`, not globally. The feasibility conditions (3.27) are checked
//! by [`crate::feasibility`].
//!
//! Controller state `ξ = [ω̂ (l·n, node-major), f̂ (n), v (n)]`.

use shri_core::{ControlError, Controller, Reference, check_finite_output};
use shri_nn::RbfNetwork;

use crate::BlfError;
use crate::bounds::{BoundSource, Bounds, Interval};
use shri_nn::NetworkConfig;

/// Which barrier bounds the velocity error `z`. With asymmetric bounds the
/// log barrier's gain `1/(k² − z²)` jumps at `z = 0` between `1/k_hi²` and
/// `1/k_lo²` (the secant's vanishes there and does not): prefer `Sec` with
/// [`SecBlfController::with_bounds`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum VelocityBarrier {
    /// The secant barrier (3.1), (3.13), control (3.20) / (3.33).
    Sec,
    /// The log barrier (3.35), control (3.37).
    Log,
}

/// Where the acceleration in the barrier term comes from (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(deny_unknown_fields, rename_all = "snake_case", tag = "kind")
)]
pub enum Acceleration {
    /// Filtered derivative of `q̇` with time constant `time_constant` (s).
    Filtered {
        /// `τ_f > 0` (s).
        time_constant: f64,
    },
    /// The inertia-weighted barrier with level `k_m` (needs `M(q)`).
    InertiaWeighted {
        /// `k_m > 0`, the bound on `√(zᵀMz)`.
        k_m: f64,
    },
}

/// Gains of the chapter-3 controller, one entry per joint.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct SecBlfConfig {
    /// `k₁ > 0` of (3.9).
    pub k1: Vec<f64>,
    /// `c₁ > 0` of (3.11) (rad/s).
    pub c1: Vec<f64>,
    /// `c₂ > ½` of (3.20) (N m s/rad).
    pub c2: Vec<f64>,
    /// `c₃ > 0` of (3.20) (ERRATA: `c₃ > 0` suffices) (1/s).
    pub c3: Vec<f64>,
    /// `k_c > 0`, the bound on `|z|` of (3.13) (rad/s); used when the
    /// controller has no time-varying bounds.
    pub k_c: Vec<f64>,
    /// `Π > 0` of (3.21).
    pub pi_gain: Vec<f64>,
    /// `σ_ω ≥ 0` of (3.21).
    pub sigma_w: Vec<f64>,
    /// `σ_f ≥ 0` of (3.22).
    pub sigma_f: Vec<f64>,
    /// `φ > 0` of (3.20) (rad/s).
    pub phi: Vec<f64>,
    /// The barrier.
    pub barrier: VelocityBarrier,
    /// The acceleration option.
    pub acceleration: Acceleration,
    /// The network (§3.6.1: 50 nodes, centres in `[−1.5, 1.5]`, width 10).
    pub network: NetworkConfig,
    /// Initial `ω̂` and `f̂` entries (§3.6.1: 0).
    #[cfg_attr(feature = "serde", serde(default))]
    pub initial_estimate: f64,
}

impl SecBlfConfig {
    /// The §3.6.1 values for 2 joints with the given `c₁` and `k_c`: `k₁ = 1`,
    /// `c₂ = c₃ = 1`, `Π = 200`, `σ_ω = σ_f = 0.05`, `φ = 0.5`, 50 nodes on the
    /// diagonal of `[−1.5, 1.5]` with width 10, the secant barrier, the
    /// filtered acceleration with `τ_f = 1 ms`, initial estimates 0.
    pub fn thesis_3_6_1(c1: f64, k_c: f64) -> Self {
        let v = |x: f64| vec![x; 2];
        Self {
            k1: v(1.0),
            c1: v(c1),
            c2: v(1.0),
            c3: v(1.0),
            k_c: v(k_c),
            pi_gain: v(200.0),
            sigma_w: v(0.05),
            sigma_f: v(0.05),
            phi: v(0.5),
            barrier: VelocityBarrier::Sec,
            acceleration: Acceleration::Filtered {
                time_constant: 1e-3,
            },
            network: NetworkConfig::diagonal(50, 10.0, -1.5, 1.5),
            initial_estimate: 0.0,
        }
    }

    /// Number of joints.
    pub fn n_joints(&self) -> usize {
        self.k1.len()
    }

    /// Checks sizes and signs, naming the field.
    ///
    /// # Errors
    /// [`BlfError::Config`].
    pub fn validate(&self) -> Result<(), BlfError> {
        let n = self.n_joints();
        if n == 0 {
            return Err(BlfError::Config(shri_core::ConfigError::new(
                "k1",
                "no joints",
            )));
        }
        let check =
            |name: &str, v: &Vec<f64>, strict: bool| crate::error::joint_gains(name, v, n, strict);
        for (name, v) in [
            ("k1", &self.k1),
            ("c1", &self.c1),
            ("c2", &self.c2),
            ("c3", &self.c3),
            ("k_c", &self.k_c),
            ("pi_gain", &self.pi_gain),
            ("phi", &self.phi),
        ] {
            check(name, v, true)?;
        }
        check("sigma_w", &self.sigma_w, false)?;
        check("sigma_f", &self.sigma_f, false)?;
        match self.acceleration {
            Acceleration::Filtered { time_constant }
                if !(time_constant > 0.0 && time_constant.is_finite()) =>
            {
                return Err(BlfError::Config(shri_core::ConfigError::new(
                    "acceleration.time_constant",
                    "must be positive and finite",
                )));
            }
            Acceleration::InertiaWeighted { k_m } if !(k_m > 0.0 && k_m.is_finite()) => {
                return Err(BlfError::Config(shri_core::ConfigError::new(
                    "acceleration.k_m",
                    "must be positive and finite",
                )));
            }
            _ => {}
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

/// `M(q)` (row-major `n × n`) for [`Acceleration::InertiaWeighted`].
pub type InertiaFn = Box<dyn FnMut(&[f64], &mut [f64]) + Send>;

/// Internal signals of the last control step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SecBlfSignals {
    /// `e = q − x_d`.
    pub e: Vec<f64>,
    /// `α` (3.11).
    pub alpha: Vec<f64>,
    /// `α̇` (3.16).
    pub alpha_dot: Vec<f64>,
    /// `z = q̇ − α`.
    pub z: Vec<f64>,
    /// The active bound on `z` (`k_c`, or `k_hi`/`k_lo` by the sign of `z`).
    pub k: Vec<f64>,
    /// The room below: `z > −k_lo` (`k_c` for constant bounds).
    pub k_lo: Vec<f64>,
    /// The room above: `z < k_hi`.
    pub k_hi: Vec<f64>,
    /// `z / k`, in `(−1, 1)` for the per-joint barriers.
    pub z_ratio: Vec<f64>,
    /// The barrier term `τ_b` of the control (Figs. 3.9, 3.10).
    pub barrier_term: Vec<f64>,
    /// The acceleration used (filtered estimate; zero for the
    /// inertia-weighted option).
    pub accel: Vec<f64>,
    /// `√(zᵀMz)/k_m` for the inertia-weighted option (0 otherwise).
    pub weighted_ratio: f64,
}

/// The chapter-3 controller (module docs). `B` gives time-varying bounds on
/// `z` ((3.34) with [`crate::Centre::Zero`]); without it, the constant
/// `k_c`.
pub struct SecBlfController<B = Bounds> {
    cfg: SecBlfConfig,
    bounds: Option<B>,
    inertia: Option<InertiaFn>,
    net: RbfNetwork,
    intervals: Vec<Interval>,
    zin: Vec<f64>,
    h: Vec<f64>,
    nn: Vec<f64>,
    m: Vec<f64>,
    d_k: Vec<f64>,
    gain: f64,
    sig: SecBlfSignals,
    memo: shri_core::StepMemo,
}

impl<B> std::fmt::Debug for SecBlfController<B> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SecBlfController")
            .field("config", &self.cfg)
            .finish()
    }
}

impl<B: BoundSource> SecBlfController<B> {
    /// A controller with the constant symmetric bounds `k_c` ((3.20), (3.37)).
    ///
    /// # Errors
    /// An invalid configuration.
    pub fn new(cfg: SecBlfConfig) -> Result<Self, BlfError> {
        Self::build(cfg, None)
    }

    /// A controller with time-varying asymmetric bounds on `z` ((3.33)).
    ///
    /// # Errors
    /// An invalid configuration, or bounds with another number of channels.
    pub fn with_bounds(cfg: SecBlfConfig, bounds: B) -> Result<Self, BlfError> {
        if bounds.n_channels() != cfg.n_joints() {
            return Err(BlfError::Config(shri_core::ConfigError::new(
                "bounds",
                format!(
                    "{} channels for {} joints",
                    bounds.n_channels(),
                    cfg.n_joints()
                ),
            )));
        }
        Self::build(cfg, Some(bounds))
    }

    fn build(cfg: SecBlfConfig, bounds: Option<B>) -> Result<Self, BlfError> {
        cfg.validate()?;
        let n = cfg.n_joints();
        let net = crate::ch2::build_network(&cfg.network, 4 * n)?;
        let l = cfg.network.n_nodes;
        let v = || vec![0.0; n];
        Ok(Self {
            bounds,
            inertia: None,
            net,
            intervals: vec![Interval::default(); n],
            zin: vec![0.0; 4 * n],
            h: vec![0.0; l],
            nn: v(),
            m: vec![0.0; n * n],
            d_k: v(),
            gain: 0.0,
            sig: SecBlfSignals {
                e: v(),
                alpha: v(),
                alpha_dot: v(),
                z: v(),
                k: v(),
                k_lo: v(),
                k_hi: v(),
                z_ratio: v(),
                barrier_term: v(),
                accel: v(),
                weighted_ratio: 0.0,
            },
            memo: shri_core::StepMemo::new(l * n + 2 * n, 2 * n, n),
            cfg,
        })
    }

    /// Supplies `M(q)` for [`Acceleration::InertiaWeighted`].
    pub fn with_inertia(mut self, m: InertiaFn) -> Self {
        self.inertia = Some(m);
        self
    }

    /// The configuration.
    pub fn config(&self) -> &SecBlfConfig {
        &self.cfg
    }

    /// Internal signals of the last [`Controller::output`] call.
    pub fn signals(&self) -> &SecBlfSignals {
        &self.sig
    }

    /// Offsets of `ω̂`, `f̂`, `v` in the state, and the size of `ω̂`.
    pub fn state_layout(&self) -> (usize, usize, usize, usize) {
        let n = self.cfg.n_joints();
        let w = self.cfg.network.n_nodes * n;
        (0, w, w + n, w)
    }

    /// The initial state: estimates at `initial_estimate`, the velocity
    /// filter at `qd0`.
    pub fn initial_state(&self, qd0: &[f64]) -> Vec<f64> {
        let (_, _, o_v, _) = self.state_layout();
        let mut x = vec![self.cfg.initial_estimate; self.n_states()];
        for (i, v) in qd0.iter().enumerate().take(self.cfg.n_joints()) {
            x[o_v + i] = *v;
        }
        x
    }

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
        shri_core::check_step_inputs(t, (xi, self.n_states()), (y, 2 * n), (r, n), true)?;
        let (q, qd) = y.split_at(n);
        let (_, _, o_v, w) = self.state_layout();
        if let Some(b) = &self.bounds {
            b.eval(t, r, &mut self.intervals);
        }
        for i in 0..n {
            let e = q[i] - r.pos[i];
            let th = shri_core::math::tanh(e);
            let alpha = -self.cfg.c1[i] * th + r.vel[i];
            let alpha_dot = -self.cfg.c1[i] * (1.0 - th * th) * (qd[i] - r.vel[i]) + r.acc[i];
            let z = qd[i] - alpha;
            let (k_lo, k_hi, dk_lo, dk_hi) = match &self.bounds {
                None => (self.cfg.k_c[i], self.cfg.k_c[i], 0.0, 0.0),
                Some(_) => {
                    let d = self.intervals[i].distances(0.0, 0.0);
                    (d.k_lo, d.k_hi, d.d_k_lo, d.d_k_hi)
                }
            };
            // ERRATA (3.31): switch on the sign of z
            let (k, k_dot) = if z >= 0.0 {
                (k_hi, dk_hi)
            } else {
                (k_lo, dk_lo)
            };
            self.sig.k_lo[i] = k_lo;
            self.sig.k_hi[i] = k_hi;
            self.sig.e[i] = e;
            self.sig.alpha[i] = alpha;
            self.sig.alpha_dot[i] = alpha_dot;
            self.sig.z[i] = z;
            self.sig.k[i] = k;
            self.sig.z_ratio[i] = z / k;
            self.d_k[i] = k_dot;
            self.zin[i] = e;
            self.zin[n + i] = z;
            self.zin[2 * n + i] = alpha;
            self.zin[3 * n + i] = std::f64::consts::FRAC_PI_2 * z * z / (k * k);
        }
        match self.cfg.acceleration {
            Acceleration::Filtered { time_constant } => {
                for i in 0..n {
                    let (z, k) = (self.sig.z[i], self.sig.k[i]);
                    if k.is_nan() || k <= 0.0 || z.abs() >= k {
                        return Err(ControlError::Infeasible {
                            what: format!("z[{i}] = q̇ − α"),
                            value: z,
                            bound: if z >= 0.0 { k } else { -k },
                            t,
                        });
                    }
                    self.sig.accel[i] = (qd[i] - xi[o_v + i]) / time_constant;
                }
                self.gain = 0.0;
                self.sig.weighted_ratio = 0.0;
            }
            Acceleration::InertiaWeighted { k_m } => {
                let Some(inertia) = &mut self.inertia else {
                    return Err(ControlError::Infeasible {
                        what: "M(q) for the inertia-weighted barrier (none supplied)".into(),
                        value: 0.0,
                        bound: 0.0,
                        t,
                    });
                };
                inertia(q, &mut self.m);
                let mut s = 0.0;
                for a in 0..n {
                    for b in 0..n {
                        s += self.sig.z[a] * self.m[a * n + b] * self.sig.z[b];
                    }
                }
                let ratio = s.max(0.0).sqrt() / k_m;
                self.sig.weighted_ratio = ratio;
                if ratio.is_nan() || ratio >= 1.0 {
                    return Err(ControlError::Infeasible {
                        what: "√(zᵀMz)/k_m".into(),
                        value: ratio,
                        bound: 1.0,
                        t,
                    });
                }
                let u = std::f64::consts::FRAC_PI_2 * ratio * ratio;
                let (sn, cs) = u.sin_cos();
                self.gain = std::f64::consts::PI / (k_m * k_m) * sn / (cs * cs);
                self.sig.accel.fill(0.0);
            }
        }
        self.net.basis(&self.zin, &mut self.h);
        self.net.output(&xi[..w], &self.h, &mut self.nn);
        self.memo.store(t, xi, y, r);
        Ok(())
    }

    /// `(g_z, g_k) = ((∂V_b/∂z)/z, (∂V_b/∂k)/z)` of the per-joint barrier.
    #[inline]
    fn barrier_gains(&self, z: f64, k: f64) -> (f64, f64) {
        match self.cfg.barrier {
            VelocityBarrier::Sec => {
                let u = std::f64::consts::FRAC_PI_2 * z * z / (k * k);
                let (s, c) = u.sin_cos();
                let st = s / (c * c);
                let g = std::f64::consts::PI / (k * k) * st;
                (g, -g * z / k)
            }
            VelocityBarrier::Log => {
                let gap = k * k - z * z;
                (1.0 / gap, -z / (k * gap))
            }
        }
    }
}

impl<B: BoundSource> Controller for SecBlfController<B> {
    fn n_states(&self) -> usize {
        let n = self.cfg.n_joints();
        self.cfg.network.n_nodes * n + 2 * n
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
        let (_, o_f, _, _) = self.state_layout();
        let weighted = matches!(self.cfg.acceleration, Acceleration::InertiaWeighted { .. });
        for i in 0..n {
            let c = &self.cfg;
            let (e, z) = (self.sig.e[i], self.sig.z[i]);
            let position = c.k1[i] * e / (1.0 + e * e).sqrt();
            let barrier = if weighted {
                -c.c3[i] * self.gain * z
            } else {
                let (gz, gk) = self.barrier_gains(z, self.sig.k[i]);
                -gz * (c.c3[i] * z + self.sig.accel[i] - self.sig.alpha_dot[i]) - gk * self.d_k[i]
            };
            self.sig.barrier_term[i] = barrier;
            let coupling = if weighted {
                position / (1.0 + self.gain)
            } else {
                position
            };
            u[i] = -self.nn[i]
                - xi[o_f + i] * shri_core::math::tanh(z / c.phi[i])
                - c.c2[i] * z
                - coupling
                + barrier;
        }
        check_finite_output(t, u)
    }
    fn derivative(&mut self, t: f64, xi: &[f64], y: &[f64], r: &Reference, dxi: &mut [f64]) {
        if self.evaluate(t, xi, y, r).is_err() {
            dxi.fill(f64::NAN);
            return;
        }
        let n = self.cfg.n_joints();
        let (_, o_f, o_v, _) = self.state_layout();
        let scale = 1.0 + self.gain;
        let l = self.cfg.network.n_nodes;
        // (3.21): ω̂̇ = Π(h z − σ ω̂) (× (1 + g) on h z for the weighted barrier)
        for j in 0..l {
            for i in 0..n {
                let k = j * n + i;
                dxi[k] = self.cfg.pi_gain[i]
                    * (scale * self.h[j] * self.sig.z[i] - self.cfg.sigma_w[i] * xi[k]);
            }
        }
        for i in 0..n {
            let z = self.sig.z[i];
            // (3.22), ERRATA: f̂ estimates the bound
            dxi[o_f + i] = scale * z * shri_core::math::tanh(z / self.cfg.phi[i])
                - self.cfg.sigma_f[i] * xi[o_f + i];
            dxi[o_v + i] = match self.cfg.acceleration {
                Acceleration::Filtered { time_constant } => {
                    (y[n + i] - xi[o_v + i]) / time_constant
                }
                Acceleration::InertiaWeighted { .. } => 0.0,
            };
        }
    }
}
