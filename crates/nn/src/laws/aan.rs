//! The assist-as-needed (AAN) weight law of §6.5, (6.19) as corrected in
//! ERRATA ch. 6.
//!
//! The chapter-6 controller (6.10) adds `M₀ f̂`, `f̂ = ω̂ᵀh` (6.9), to a
//! computed-torque law; the tracking error `E = [e; ė]` then obeys (6.12)
//! `Ė = ΠE + Γ(ε − ω̃ᵀh)` with, per ERRATA ch. 6, `Γ = [0; −I]` (the printed
//! `[0; −M₀⁻¹]` counts `M₀⁻¹` twice: `f` of (6.8) already contains it). The
//! plain adaptive law (6.14) is `ω̂̇ = γ h EᵀPΓ`, `PΠ + ΠᵀP = −Q`.
//!
//! As printed, (6.19) adds the forgetting term with a `+`, which is
//! anti-damping. Corrected (ERRATA ch. 6), and with the σ-modification the
//! errata add after (6.20) (because `tr(ω̂ᵀΩω̃) = tr(ω̂ᵀω̃)` is false — `Ω` has
//! rank one — the forgetting term alone does not bound the weights):
//!
//! ```text
//! ω̂̇ = γ h EᵀPΓ − (γ/ι) ‖E‖ Ω ω̂ − γ σ ω̂,     Ω ω̂ = h (hᵀω̂)/(hᵀh)
//! ```
//!
//! `ι` is the thesis's time constant (printed `τ` in (6.19), `ι = 100` in
//! §6.6), `1/ι` the forgetting rate. `Ω = h(hᵀh)⁻¹hᵀ` (Wolbrecht et al.
//! 2008) is the orthogonal projector onto the current basis vector: it
//! **keeps only the component of each weight column along `h`** — the weights
//! of the RBFs active now — so the forgetting is local in the input space and
//! the rest of the learned map is untouched. It is applied as the rank-one
//! product, never as an inverse or an `l × l` matrix. `σ = 0` gives the
//! corrected (6.19) without the errata's σ-term.
//!
//! The law is the descent `ω̂̇ = −γ ∂J/∂ω̂` on
//! `J = −Σ_k s_k (ω̂ᵀh)_k + (‖E‖/2ι) Σ_k (hᵀω̂_k)²/(hᵀh) + (σ/2)‖ω̂‖²`,
//! `s = (EᵀPΓ)ᵀ`. With `σ > 0` it bounds the weights: `Ω` is a projector,
//! so `d/dt ½‖ω̂‖²_F ≤ γ‖ω̂‖_F(‖h‖‖s‖ − σ‖ω̂‖_F)`, and if `‖h‖‖s‖ ≤ c` along
//! the run then `‖ω̂(t)‖_F ≤ max(‖ω̂(0)‖_F, c/σ)` (`‖h‖ ≤ σ_rbf`, Lemma 6.1).

use crate::Error;

/// Gains of the AAN law (6.19): `γ` (6.14), the time constant `ι` of the
/// forgetting rate `1/ι` (§6.6: `γ = 10`, `ι = 100`) and the σ-modification
/// leakage `σ` that ERRATA ch. 6 adds after (6.20).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AanGains {
    gamma: f64,
    iota: f64,
    sigma: f64,
}

impl AanGains {
    /// Validated gains.
    ///
    /// # Errors
    /// [`Error::Gain`] naming `gamma` or `iota` unless finite and `> 0`,
    /// `sigma` unless finite and `≥ 0`.
    pub fn new(gamma: f64, iota: f64, sigma: f64) -> Result<Self, Error> {
        for (name, value) in [("gamma", gamma), ("iota", iota)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::Gain {
                    name,
                    index: None,
                    value,
                    requirement: "finite and > 0",
                });
            }
        }
        if !(sigma.is_finite() && sigma >= 0.0) {
            return Err(Error::Gain {
                name: "sigma",
                index: None,
                value: sigma,
                requirement: "finite and >= 0",
            });
        }
        Ok(Self { gamma, iota, sigma })
    }

    /// The adaptation gain `γ` of (6.14), (6.19) (weight units per
    /// (s · signal units)).
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// The time constant `ι` (s·‖E‖ units): the forgetting rate is `‖E‖/ι`
    /// times `γ`.
    pub fn iota(&self) -> f64 {
        self.iota
    }

    /// The σ-modification leakage `σ` (ERRATA ch. 6, after (6.20)).
    pub fn sigma(&self) -> f64 {
        self.sigma
    }
}

/// The learning signal `s = (EᵀPΓ)ᵀ ∈ ℝⁿ` of (6.14), (6.19) with
/// `Γ = [0; −I]` (ERRATA ch. 6): `s_k = −Σ_i E_i P[i, n + k]`.
///
/// `e_big = E = [e; ė]` has length `2n` (position errors then velocity
/// errors, `e = q − q_d`), `p` is the Lyapunov matrix `P = Pᵀ > 0`,
/// row-major `2n × 2n`, solving `PΠ + ΠᵀP = −Q`; `s` has length `n`.
/// Allocates nothing.
///
/// # Panics
/// When `e_big.len() != 2 s.len()` or `p.len() != e_big.len()²`.
pub fn aan_learning_signal(e_big: &[f64], p: &[f64], s: &mut [f64]) {
    let n = s.len();
    let two_n = 2 * n;
    assert_eq!(
        e_big.len(),
        two_n,
        "aan_learning_signal: e_big.len() != 2 s.len()"
    );
    assert_eq!(
        p.len(),
        two_n * two_n,
        "aan_learning_signal: p.len() != e_big.len()²"
    );
    s.fill(0.0);
    for (ei, row) in e_big.iter().zip(p.chunks_exact(two_n)) {
        for (sk, pik) in s.iter_mut().zip(&row[n..]) {
            *sk -= ei * pik;
        }
    }
}

/// The rank-one projection `Ω ω̂ = h (hᵀω̂)/(hᵀh)` of (6.19), column by column
/// (`w`, `out` row-major `l × n`, `n = w.len()/h.len()`), computed without
/// an inverse and scaled by `max_j |h_j|` so that a nearly vanishing basis
/// (far from every centre) keeps full precision. `h = 0` — no basis function
/// active, `Ω` undefined — projects to 0; a NaN in `h` gives NaN. Allocates
/// nothing.
///
/// # Panics
/// When `h` is empty, `w.len()` is not a multiple of `h.len()`, or
/// `out.len() != w.len()`.
pub fn basis_projection(h: &[f64], w: &[f64], out: &mut [f64]) {
    let l = h.len();
    assert!(l > 0, "basis_projection: h is empty");
    assert_eq!(
        w.len() % l,
        0,
        "basis_projection: w.len() is not a multiple of h.len()"
    );
    assert_eq!(out.len(), w.len(), "basis_projection: out.len() != w.len()");
    let n = w.len() / l;
    let (inv_scale, inv_uu) = projection_scale(h);
    for k in 0..n {
        let c = column_coefficient(h, w, n, k, inv_scale, inv_uu);
        for j in 0..l {
            out[j * n + k] = h[j] * inv_scale * c;
        }
    }
}

/// The AAN weight law, (6.19) as corrected in ERRATA ch. 6 with its
/// σ-modification:
///
/// ```text
/// dw[j·n + k] = γ (h_j s_k − (‖E‖/ι) (Ω ω̂)[j, k] − σ w[j·n + k])
/// ```
///
/// `s = (EᵀPΓ)ᵀ` from [`aan_learning_signal`] (length `n`), `e_norm = ‖E‖ ≥ 0`
/// (Euclidean norm of `[e; ė]`), `h` the basis (length `l`), `w = ω̂` and
/// `dw` row-major `l × n`. `Ω ω̂` as in [`basis_projection`]. Allocates
/// nothing.
///
/// # Panics
/// When `w.len() != h.len() · s.len()`, `dw.len() != w.len()` or `h` is empty.
pub fn assist_as_needed(
    gains: &AanGains,
    e_norm: f64,
    s: &[f64],
    h: &[f64],
    w: &[f64],
    dw: &mut [f64],
) {
    let (n, l) = (s.len(), h.len());
    assert!(l > 0, "assist_as_needed: h is empty");
    assert_eq!(
        w.len(),
        l * n,
        "assist_as_needed: w.len() != h.len() * s.len()"
    );
    assert_eq!(dw.len(), w.len(), "assist_as_needed: dw.len() != w.len()");
    debug_assert!(
        e_norm >= 0.0 || e_norm.is_nan(),
        "assist_as_needed: e_norm = {e_norm} < 0"
    );
    let AanGains { gamma, iota, sigma } = *gains;
    let forget = e_norm / iota;
    let (inv_scale, inv_uu) = projection_scale(h);
    for k in 0..n {
        let c = forget * column_coefficient(h, w, n, k, inv_scale, inv_uu);
        for j in 0..l {
            let i = j * n + k;
            dw[i] = gamma * (h[j] * s[k] - h[j] * inv_scale * c - sigma * w[i]);
        }
    }
}

/// `(1/m, 1/(uᵀu))` with `m = max_j |h_j|`, `u = h/m`; `(0, 0)` for `h = 0`
/// (the projection is then 0); NaN propagates.
#[inline]
fn projection_scale(h: &[f64]) -> (f64, f64) {
    // a max that keeps a NaN once it meets one (f64::max would drop it)
    let m = h.iter().fold(0.0f64, |a, &x| {
        if a.is_nan() || x.is_nan() {
            f64::NAN
        } else {
            a.max(x.abs())
        }
    });
    if m == 0.0 {
        return (0.0, 0.0);
    }
    let inv = 1.0 / m;
    let uu: f64 = h.iter().map(|x| (x * inv) * (x * inv)).sum();
    (inv, 1.0 / uu)
}

/// `(uᵀ w_k)/(uᵀu)` for column `k` of the row-major `l × n` matrix `w`:
/// the projection of column `k` is `u` times this.
#[inline]
fn column_coefficient(
    h: &[f64],
    w: &[f64],
    n: usize,
    k: usize,
    inv_scale: f64,
    inv_uu: f64,
) -> f64 {
    let mut dot = 0.0;
    for (j, hj) in h.iter().enumerate() {
        dot += hj * inv_scale * w[j * n + k];
    }
    dot * inv_uu
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_are_validated() {
        assert!(AanGains::new(10.0, 100.0, 0.0).is_ok());
        for (g, i, s, name) in [
            (0.0, 1.0, 0.0, "gamma"),
            (1.0, -1.0, 0.0, "iota"),
            (1.0, f64::INFINITY, 0.0, "iota"),
            (1.0, 1.0, -0.1, "sigma"),
            (1.0, 1.0, f64::NAN, "sigma"),
        ] {
            match AanGains::new(g, i, s) {
                Err(Error::Gain { name: got, .. }) => assert_eq!(got, name),
                other => panic!("({g}, {i}, {s}): {other:?}"),
            }
        }
    }

    #[test]
    fn learning_signal_hand_computation() {
        // n = 1: E = [e, ė], P = [[p11, p12], [p12, p22]], Γ = [0; −1]
        // EᵀPΓ = −(e p12 + ė p22)
        let mut s = [0.0];
        aan_learning_signal(&[2.0, 3.0], &[5.0, 0.5, 0.5, 0.25], &mut s);
        assert_eq!(s[0], -(2.0 * 0.5 + 3.0 * 0.25));
    }

    #[test]
    fn law_hand_computation() {
        // l = 2, n = 1: h = [3, 4] (hᵀh = 25), ω̂ = [1, 2] (hᵀω̂ = 11)
        let g = AanGains::new(2.0, 10.0, 0.5).unwrap();
        let (h, w, s) = ([3.0, 4.0], [1.0, 2.0], [0.5]);
        let mut dw = [0.0; 2];
        assist_as_needed(&g, 5.0, &s, &h, &w, &mut dw);
        // Ωω̂ = h·11/25; forgetting rate ‖E‖/ι = 0.5
        for j in 0..2 {
            let want = 2.0 * (h[j] * 0.5 - 0.5 * h[j] * 11.0 / 25.0 - 0.5 * w[j]);
            assert!((dw[j] - want).abs() < 1e-14, "{j}: {} vs {want}", dw[j]);
        }
    }

    #[test]
    fn projection_is_an_orthogonal_projector_even_for_tiny_h() {
        for scale in [1.0, 1e-150, 1e-300] {
            let h = [3.0 * scale, 4.0 * scale, 0.0];
            let w = [1.0, -1.0, 2.0, 0.5, 7.0, 3.0]; // 3 × 2
            let mut p = [0.0; 6];
            basis_projection(&h, &w, &mut p);
            // column 0: hᵀw = 3 + 8 = 11 (× scale); Ωw = u·11/25 with u = [3, 4, 0]
            let want0 = [33.0 / 25.0, 44.0 / 25.0, 0.0];
            for j in 0..3 {
                assert!(
                    (p[j * 2] - want0[j]).abs() < 1e-12,
                    "scale {scale}, row {j}"
                );
            }
            // idempotent
            let mut pp = [0.0; 6];
            basis_projection(&h, &p, &mut pp);
            for i in 0..6 {
                assert!((pp[i] - p[i]).abs() < 1e-12);
            }
        }
        let mut p = [1.0; 2];
        basis_projection(&[0.0, 0.0], &[5.0, 6.0], &mut p);
        assert_eq!(p, [0.0, 0.0]);
        basis_projection(&[f64::NAN, 1.0], &[5.0, 6.0], &mut p);
        assert!(p.iter().all(|v| v.is_nan()));
    }
}
