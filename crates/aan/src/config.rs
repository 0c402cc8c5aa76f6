//! The controller's configuration: [`AanConfig`], the weight law
//! [`WeightLaw`] and the network shape [`NetworkConfig`] (shri-nn's).
//!
//! Plain data (optionally `serde::Deserialize`), validated once by
//! [`AanConfig::validate`] — which [`AanController::new`](crate::AanController::new)
//! calls — so that a bad scenario file is refused, naming the field, before
//! any run. There is no `Default`: no gain is safe for every robot.

use nalgebra::DMatrix;
use shri_nn::{AanGains, NetworkConfig, RbfNetwork};

use crate::Error;

/// Which adaptive law tunes the weights `ω̂` (the controller state).
///
/// With `s = (EᵀPΓ)ᵀ`, `Γ = [0; −I]` (ERRATA ch. 6) and `h = h(Z)`:
///
/// ```text
/// Plain:          ω̂̇ = γ (h sᵀ − σ ω̂)                              (6.14) + σ-modification
/// AssistAsNeeded: ω̂̇ = γ (h sᵀ − (‖E‖/ι) Ω ω̂ − σ ω̂),  Ωω̂ = h(hᵀω̂)/(hᵀh)   (6.19) corrected
/// ```
///
/// `Plain` has **no** forgetting term at all (it is not `AssistAsNeeded`
/// with a large `ι`); both carry the σ-modification that ERRATA ch. 6 adds
/// after (6.20), so that the two differ only by the AAN term.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(deny_unknown_fields, rename_all = "snake_case", tag = "kind")
)]
pub enum WeightLaw {
    /// The adaptive law (6.14) with σ-modification.
    Plain {
        /// Adaptation gain `γ > 0` of (6.13), (6.14) (§6.6: 10).
        gamma: f64,
        /// σ-modification leakage `σ ≥ 0` (ERRATA ch. 6, after (6.20)); the
        /// leak rate is `γσ` (1/s).
        sigma: f64,
    },
    /// The assist-as-needed law (6.19) as corrected in ERRATA ch. 6 (minus
    /// sign on the forgetting term, `Ωω̂` as a rank-one projection) with
    /// σ-modification; evaluated by [`shri_nn::assist_as_needed`].
    AssistAsNeeded {
        /// Adaptation gain `γ > 0` of (6.14), (6.19) (§6.6: 10).
        gamma: f64,
        /// Time constant `ι > 0` of the forgetting rate `1/ι` of (6.19)
        /// (printed `τ` there; §6.6: `ι = 100`). Units s·‖E‖ (the rate is
        /// `γ‖E‖/ι`).
        iota: f64,
        /// σ-modification leakage `σ ≥ 0` (ERRATA ch. 6).
        sigma: f64,
    },
}

impl WeightLaw {
    /// `γ`.
    pub fn gamma(&self) -> f64 {
        match *self {
            WeightLaw::Plain { gamma, .. } | WeightLaw::AssistAsNeeded { gamma, .. } => gamma,
        }
    }

    /// `σ`.
    pub fn sigma(&self) -> f64 {
        match *self {
            WeightLaw::Plain { sigma, .. } | WeightLaw::AssistAsNeeded { sigma, .. } => sigma,
        }
    }

    /// `ι` of the AAN law, `None` for the plain law.
    pub fn iota(&self) -> Option<f64> {
        match *self {
            WeightLaw::Plain { .. } => None,
            WeightLaw::AssistAsNeeded { iota, .. } => Some(iota),
        }
    }

    /// The same law without the AAN term: `Plain` with the same `γ`, `σ`.
    pub fn without_aan(&self) -> Self {
        WeightLaw::Plain {
            gamma: self.gamma(),
            sigma: self.sigma(),
        }
    }

    /// Checks the gains, naming the field (`law.gamma`, `law.iota`,
    /// `law.sigma`).
    ///
    /// # Errors
    /// [`Error::Gain`].
    pub fn validate(&self) -> Result<(), Error> {
        let gain = |field, value: f64, strict: bool| {
            let ok = value.is_finite() && (value > 0.0 || (!strict && value == 0.0));
            if ok {
                Ok(())
            } else {
                Err(Error::Gain {
                    field,
                    value,
                    requirement: if strict {
                        "finite and > 0"
                    } else {
                        "finite and >= 0"
                    },
                })
            }
        };
        gain("law.gamma", self.gamma(), true)?;
        if let Some(iota) = self.iota() {
            gain("law.iota", iota, true)?;
        }
        gain("law.sigma", self.sigma(), false)
    }
}

/// Gains of the chapter-6 controller (6.10) with the law (6.14) or (6.19)
/// for an `n`-joint arm. Matrices are row-major.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct AanConfig {
    /// Proportional gain matrix `k_p` of (6.5), (6.10), `n × n` (1/s²);
    /// §6.6: `k_p = k² I` with `k = 3`.
    pub kp: Vec<f64>,
    /// Derivative gain matrix `k_v` of (6.5), (6.10), `n × n` (1/s);
    /// §6.6: `k_v = 2k I`. `k_p`, `k_v` must make (6.7) Hurwitz, i.e.
    /// `Π = [[0, I], [−k_p, −k_v]]` of (6.12) Hurwitz.
    pub kv: Vec<f64>,
    /// `Q` of `PΠ + ΠᵀP = −Q` (6.14), `2n × 2n`, symmetric positive definite
    /// (the thesis writes `Q ≥ 0`; a positive definite `Q` is what gives
    /// `P > 0` and the bound of (6.18)); §6.6: `Q = 50 I`.
    pub q: Vec<f64>,
    /// The weight law: (6.14) or (6.19), both with σ-modification.
    pub law: WeightLaw,
    /// The network `h(Z)`, `Z = [e; ė]` (§6.6: 30 nodes).
    pub network: NetworkConfig,
    /// Initial value of every weight `ω̂(0)` (the thesis gives none; 0 is the
    /// natural choice: no learned compensation at the start).
    #[cfg_attr(feature = "serde", serde(default))]
    pub initial_weight: f64,
}

/// `value · I_n`, row-major.
pub fn scaled_identity(n: usize, value: f64) -> Vec<f64> {
    let mut m = vec![0.0; n * n];
    for i in 0..n {
        m[i * n + i] = value;
    }
    m
}

/// What [`AanConfig::validate`] computes on the way: `Π`, `P` and the
/// network.
#[derive(Debug, Clone)]
pub(crate) struct Validated {
    pub(crate) p: DMatrix<f64>,
    pub(crate) q: DMatrix<f64>,
    pub(crate) network: RbfNetwork,
    pub(crate) law: Law,
}

/// The law with its gains checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Law {
    Plain { gamma: f64, sigma: f64 },
    Aan(AanGains),
}

impl AanConfig {
    /// The §6.6 structure for `n` joints: `k_p = k² I`, `k_v = 2k I`
    /// (a double pole at `s = −k` of (6.7)), `Q = q_weight · I₂ₙ`.
    pub fn with_scalar_gains(
        n: usize,
        k: f64,
        q_weight: f64,
        law: WeightLaw,
        network: NetworkConfig,
    ) -> Self {
        Self {
            kp: scaled_identity(n, k * k),
            kv: scaled_identity(n, 2.0 * k),
            q: scaled_identity(2 * n, q_weight),
            law,
            network,
            initial_weight: 0.0,
        }
    }

    /// `Π = [[0, I], [−k_p, −k_v]]` of (6.12), `2n × 2n` (sizes unchecked).
    pub(crate) fn pi_matrix(&self, n: usize) -> DMatrix<f64> {
        let mut pi = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            pi[(i, n + i)] = 1.0;
            for j in 0..n {
                pi[(n + i, j)] = -self.kp[i * n + j];
                pi[(n + i, n + j)] = -self.kv[i * n + j];
            }
        }
        pi
    }

    /// Checks the configuration for an `n_joints` arm, naming the field:
    /// sizes, finiteness, `Π` Hurwitz, `Q` symmetric positive definite,
    /// the law's gains, the network.
    ///
    /// # Errors
    /// [`Error::Size`], [`Error::NonFinite`], [`Error::NotHurwitz`],
    /// [`Error::NotSymmetric`], [`Error::NotPositiveDefinite`],
    /// [`Error::Gain`], [`Error::Network`], [`Error::Lyapunov`].
    pub fn validate(&self, n_joints: usize) -> Result<(), Error> {
        self.check(n_joints).map(|_| ())
    }

    pub(crate) fn check(&self, n: usize) -> Result<Validated, Error> {
        if n == 0 {
            return Err(Error::Size {
                field: "model",
                expected: 1,
                actual: 0,
            });
        }
        for (field, v, len) in [
            ("kp", &self.kp, n * n),
            ("kv", &self.kv, n * n),
            ("q", &self.q, 4 * n * n),
        ] {
            if v.len() != len {
                return Err(Error::Size {
                    field,
                    expected: len,
                    actual: v.len(),
                });
            }
            if let Some(index) = v.iter().position(|x| !x.is_finite()) {
                return Err(Error::NonFinite {
                    field,
                    index,
                    value: v[index],
                });
            }
        }
        if !self.initial_weight.is_finite() {
            return Err(Error::NonFinite {
                field: "initial_weight",
                index: 0,
                value: self.initial_weight,
            });
        }
        self.law.validate()?;
        let law = match self.law {
            WeightLaw::Plain { gamma, sigma } => Law::Plain { gamma, sigma },
            WeightLaw::AssistAsNeeded { gamma, iota, sigma } => {
                Law::Aan(AanGains::new(gamma, iota, sigma).map_err(|e| match e {
                    shri_nn::Error::Gain {
                        name,
                        value,
                        requirement,
                        ..
                    } => Error::Gain {
                        field: match name {
                            "gamma" => "law.gamma",
                            "iota" => "law.iota",
                            _ => "law.sigma",
                        },
                        value,
                        requirement,
                    },
                    other => Error::Network(other),
                })?)
            }
        };
        // (6.7)/(6.12): Π Hurwitz
        let pi = self.pi_matrix(n);
        let scale = pi.amax().max(1.0);
        let eig = pi.complex_eigenvalues();
        if let Some(bad) = eig
            .iter()
            .filter(|z| z.re >= -1e-12 * scale || !z.re.is_finite())
            .max_by(|a, b| a.re.total_cmp(&b.re))
        {
            return Err(Error::NotHurwitz {
                re: bad.re,
                im: bad.im,
            });
        }
        // Q symmetric positive definite
        let two_n = 2 * n;
        let q = DMatrix::from_row_slice(two_n, two_n, &self.q);
        let q_scale = q.amax();
        for r in 0..two_n {
            for c in r + 1..two_n {
                let (a, b) = (q[(r, c)], q[(c, r)]);
                if (a - b).abs() > 1e-12 * q_scale {
                    return Err(Error::NotSymmetric {
                        field: "q",
                        row: r,
                        col: c,
                        upper: a,
                        lower: b,
                    });
                }
            }
        }
        if q.clone().cholesky().is_none() {
            return Err(Error::NotPositiveDefinite { field: "q" });
        }
        // (6.14): PΠ + ΠᵀP = −Q, i.e. AᵀP + PA = −Q with A = Π
        let p = shri_riccati::lyapunov(&pi, &q)?;
        if p.clone().cholesky().is_none() {
            // cannot happen for a Hurwitz Π and Q > 0 (P = ∫ e^{Πᵀt} Q e^{Πt} dt);
            // kept as a guard against an ill-conditioned solve
            return Err(Error::NotPositiveDefinite { field: "P" });
        }
        let network = self.network.build(two_n)?;
        Ok(Validated { p, q, network, law })
    }
}
