//! Configuration of the chapter-4 controller, validated before any run.

use shri_core::config::{Sign, check_gains as gains, check_scalar as scalar};
use shri_nn::NetworkConfig;

use crate::error::Error;

/// One value per task coordinate, finite, and `> 0` (`strict`) or `≥ 0`.
fn check_gains(name: &str, v: &[f64], n: usize, strict: bool) -> Result<(), Error> {
    let sign = if strict {
        Sign::Positive
    } else {
        Sign::NonNegative
    };
    Ok(gains(name, v, n, "task coordinates", sign)?)
}

/// A finite (and, if `positive`, `> 0`) scalar.
fn check_scalar(name: &str, x: f64, positive: bool) -> Result<(), Error> {
    Ok(scalar(
        name,
        x,
        if positive { Sign::Positive } else { Sign::Any },
    )?)
}

/// §4.4's networks: 20 Gaussian nodes of width `ρ` with centres evenly
/// spaced on the diagonal of the input box `[−1.5, 1.5]ⁿ` ("centres μ_i
/// evenly distributed in the span of input space [−1.5, 1.5]"; the diagonal
/// layout of ERRATA ch. 2), `h_j(Z) = exp(−‖Z − μ_j‖²/ρ²)` (1.2).
pub fn thesis_network(width: f64) -> NetworkConfig {
    NetworkConfig::diagonal(20, width, -1.5, 1.5)
}

/// Builds `network` on `n_inputs` inputs, naming it `which` in an error.
pub(crate) fn build_network(
    network: &NetworkConfig,
    which: &'static str,
    n_inputs: usize,
) -> Result<shri_nn::RbfNetwork, Error> {
    network
        .build(n_inputs)
        .map_err(|source| Error::Network { which, source })
}

/// The inner loop of §4.3.2: the control (4.10), or its barrier form (4.20)
/// when `kappa_e` is set, with the NN weight law (4.12).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct InnerLoopConfig {
    /// `K₁` of `e_s = ė₁ + K₁e₁` and `ẋ_r = ẋ_m + K₁e₁` (4.10), (4.11), one
    /// per task coordinate (1/s; §4.4: 10).
    pub k1: Vec<f64>,
    /// `K_s` of (4.10) (N·s/m; §4.4: 200). Theorem 4.1 needs `2K_s − I > 0`
    /// (ERRATA ch. 4, (4.18)).
    pub ks: Vec<f64>,
    /// `Γ` of (4.12), one per task coordinate (§4.4: 1).
    pub gamma: Vec<f64>,
    /// `σ` of (4.12) (§4.4: 0.02).
    pub sigma: Vec<f64>,
    /// `h₁(Z₁)`, `Z₁ = [e₁, e₂, ė₁, ẋ_r, ẍ_r, e_s] ∈ ℝ⁶ⁿ` (§4.4: 20 nodes,
    /// `ρ₁ = 1`, centres in [−1.5, 1.5]).
    pub network: NetworkConfig,
    /// `Ŵ₁(0)`, every entry (§4.4: 0).
    pub w0: f64,
    /// `κ_e` (m) of the barrier form (4.20), Theorem 4.2: `‖e₁(t)‖ < κ_e`;
    /// `None` runs the unconstrained (4.10).
    pub kappa_e: Option<f64>,
}

/// The outer loop of §4.3.3, Algorithm 4.1: damping by an RBF network
/// (4.26), `λ₂ = B̂/2`, `K̂ = λ₂²`, `M_r = 1` (4.25), weights by
/// backpropagation (4.27)–(4.30) with the projection `B̂ ≥ B_min` of
/// ERRATA ch. 4.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct OuterLoopConfig {
    /// Learning rates `η_i ∈ (0, 1)` of (4.28) (§4.4: 0.45).
    pub eta: Vec<f64>,
    /// `r₁` of (4.27), weight on `f_H²` (§4.4: 1).
    pub r1: f64,
    /// `r₂` of (4.27), weight on `e₂²` (§4.4: 5).
    pub r2: f64,
    /// Floor `B_min > 0` of the damping estimate (ERRATA ch. 4; N·s/m with
    /// `M_r = 1` kg). Thesis silent.
    pub b_min: f64,
    /// `h₂(Z₂)`, `Z₂ = [e₁, e₂, ẋ_b, ė₁, f_H] ∈ ℝ⁵ⁿ` (§4.4: 20 nodes,
    /// `ρ₂ = 10`, centres in [−1.5, 1.5]).
    pub network: NetworkConfig,
    /// `Ŵ₂(0)`, every entry (§4.4: 2).
    pub w0: f64,
}

/// How the target impedance (4.2) `M_r ẍ_b + B_r ẋ_b + K_r x_b = f_H` is
/// set, with `M_r = 1`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(deny_unknown_fields, rename_all = "snake_case", tag = "kind")
)]
pub enum ImpedanceLaw {
    /// Adapted online by the outer loop (Algorithm 4.1).
    Adaptive(OuterLoopConfig),
    /// Constant damping and stiffness (the baseline the thesis lacks).
    Fixed {
        /// `B_r` per task coordinate (N·s/m), `> 0`.
        b: Vec<f64>,
        /// `K_r` per task coordinate (N/m), `> 0`.
        k: Vec<f64>,
    },
}

/// The whole chapter-4 controller: inner loop plus reference model plus the
/// impedance law, for `n` task coordinates.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct ImpedanceConfig {
    /// §4.3.2.
    pub inner: InnerLoopConfig,
    /// §4.3.3, or fixed.
    pub impedance: ImpedanceLaw,
}

impl ImpedanceConfig {
    /// The §4.4 controller for the two task coordinates of the planar arm:
    /// `K₁ = 10`, `K_s = 200`, `Γ = 1`, `σ = 0.02`, `r₁ = 1`, `r₂ = 5`,
    /// `η = 0.45`, 20 nodes per network, `ρ₁ = 1`, `ρ₂ = 10`,
    /// `Ŵ₁(0) = 0`, `Ŵ₂(0) = 2`, with the barrier `κ_e` and the floor
    /// `B_min` the thesis does not give.
    pub fn thesis_4_4(kappa_e: Option<f64>, b_min: f64) -> Self {
        let two = |v: f64| vec![v, v];
        Self {
            inner: InnerLoopConfig {
                k1: two(10.0),
                ks: two(200.0),
                gamma: two(1.0),
                sigma: two(0.02),
                network: thesis_network(1.0),
                w0: 0.0,
                kappa_e,
            },
            impedance: ImpedanceLaw::Adaptive(OuterLoopConfig {
                eta: two(0.45),
                r1: 1.0,
                r2: 5.0,
                b_min,
                network: thesis_network(10.0),
                w0: 2.0,
            }),
        }
    }

    /// Number of task coordinates `n` (the length of `k1`).
    pub fn n_task(&self) -> usize {
        self.inner.k1.len()
    }

    /// Checks every field; the error names the first bad one.
    ///
    /// # Errors
    /// [`Error::Config`]: a size that is not `n`, a gain that is not finite
    /// and positive (`σ ≥ 0`), `2K_s − I` not positive definite (Theorem
    /// 4.1, ERRATA (4.18)), `κ_e ≤ 0`, `η ∉ (0, 1)` ((4.28)), `B_min ≤ 0`,
    /// a fixed impedance that is not positive (then (4.24) is not Hurwitz),
    /// an empty or inverted network box.
    pub fn validate(&self) -> Result<(), Error> {
        let n = self.n_task();
        if n == 0 {
            return Err(Error::Config(shri_core::ConfigError::new(
                "inner.k1",
                "no task coordinates",
            )));
        }
        let i = &self.inner;
        check_gains("inner.k1", &i.k1, n, true)?;
        check_gains("inner.ks", &i.ks, n, true)?;
        for (j, &ks) in i.ks.iter().enumerate() {
            if 2.0 * ks - 1.0 <= 0.0 {
                return Err(Error::Config(shri_core::ConfigError::new(
                    format!("inner.ks[{j}]"),
                    format!("2 K_s − 1 = {} must be > 0 (Theorem 4.1)", 2.0 * ks - 1.0),
                )));
            }
        }
        check_gains("inner.gamma", &i.gamma, n, true)?;
        check_gains("inner.sigma", &i.sigma, n, false)?;
        build_network(&i.network, "inner.network", 6 * n)?;
        check_scalar("inner.w0", i.w0, false)?;
        if let Some(k) = i.kappa_e {
            check_scalar("inner.kappa_e", k, true)?;
        }
        match &self.impedance {
            ImpedanceLaw::Adaptive(o) => {
                check_gains("outer.eta", &o.eta, n, true)?;
                for (j, &eta) in o.eta.iter().enumerate() {
                    if eta >= 1.0 {
                        return Err(Error::Config(shri_core::ConfigError::new(
                            format!("outer.eta[{j}]"),
                            format!("{eta} must lie in (0, 1) (4.28)"),
                        )));
                    }
                }
                check_scalar("outer.r1", o.r1, false)?;
                check_scalar("outer.r2", o.r2, false)?;
                if o.r1 < 0.0 || o.r2 < 0.0 {
                    return Err(Error::Config(shri_core::ConfigError::new(
                        if o.r1 < 0.0 { "outer.r1" } else { "outer.r2" },
                        "weights of (4.27) must be ≥ 0",
                    )));
                }
                check_scalar("outer.b_min", o.b_min, true)?;
                build_network(&o.network, "outer.network", 5 * n)?;
                check_scalar("outer.w0", o.w0, false)?;
            }
            ImpedanceLaw::Fixed { b, k } => {
                check_gains("impedance.b", b, n, true)?;
                check_gains("impedance.k", k, n, true)?;
            }
        }
        Ok(())
    }
}
