//! The basis-norm bound of Lemma 3.5 (Kurdila, Narcowich & Ward 1995;
//! restated as Lemma 6.1, (6.4)).
//!
//! ```text
//! ‖h(Z)‖ ≤ σ_rbf = Σ_{k=0}^{∞} 3m (k+2)^{m−1} exp(−2ρ²k²/ψ²)        (3.5)
//! ρ = ½ min_{i≠j} ‖ϑ_i − ϑ_j‖
//! ```
//!
//! The series converges by the ratio test (Remark 3.1). Here it is summed
//! exactly up to the point where a geometric bound on the remaining tail is
//! below 1e-16 of the partial sum, and that tail bound is added, so the value
//! returned is never below the true series: `log` of the terms is concave in
//! `k`, hence the ratio `r_k = t_{k+1}/t_k` is non-increasing and, once
//! `r_k < 1`, `Σ_{i>k} t_i ≤ t_k r_k/(1 − r_k)`.

/// Most terms summed before giving up with `+∞` (reached only when
/// `ρ/ψ < ~1e-6`, a network whose centres nearly coincide at its width).
const MAX_TERMS: u64 = 20_000_000;

/// Relative margin added to the sum to cover floating-point rounding of the
/// terms, so that the value returned stays an upper bound.
const ROUNDING: f64 = 1e-12;

/// `σ_rbf(m, ρ, ψ)` of Lemma 3.5, (3.5): the series
/// `Σ_{k≥0} 3m (k+2)^{m−1} exp(−2ρ²k²/ψ²)` for input dimension `m = n_inputs`,
/// half the minimum centre separation `ρ` and width `ψ`.
///
/// Special values: `ρ = +∞` (a single node) leaves the `k = 0` term
/// `3m·2^{m−1}`; `ρ = 0` (coincident centres), `ψ = +∞`, `m = 0` or a NaN
/// argument give `+∞` (no finite bound), as does a series needing more than
/// 2·10⁷ terms. The value returned is an upper bound on the exact series:
/// the terms are summed until a geometric bound on the rest — valid because
/// `ln t_k` is concave in `k`, so the ratio `t_{k+1}/t_k` only shrinks — is
/// below 1e-16 of the sum; that tail bound is added, and the total rounded up
/// by a relative 1e-12 for floating-point error.
///
/// ```
/// // one dimension, spacing 2ρ = 2, width 1: 3 (1 + e⁻² + e⁻⁸ + e⁻¹⁸ + …)
/// let s = shri_nn::kurdila_bound(1, 1.0, 1.0);
/// let want = 3.0 * (1.0 + (-2.0f64).exp() + (-8.0f64).exp() + (-18.0f64).exp());
/// assert!(s >= want && s - want < 1e-10);
/// ```
pub fn kurdila_bound(m: usize, rho: f64, psi: f64) -> f64 {
    if m == 0 || rho.is_nan() || psi.is_nan() || !(rho >= 0.0 && psi > 0.0) {
        return f64::INFINITY;
    }
    let mf = m as f64;
    let ln_c = (3.0 * mf).ln();
    let p = mf - 1.0; // exponent of (k + 2)
    let a = 2.0 * (rho / psi) * (rho / psi); // exp(−a k²)
    if a.is_nan() || a <= 0.0 {
        return f64::INFINITY;
    }
    let ln_term = |k: f64| ln_c + p * (k + 2.0).ln() - a * k * k;
    // k = 0 exactly (so that ρ = ∞ gives 3m·2^{m−1} rather than NaN)
    let mut sum = 3.0 * mf * 2f64.powi(i32::try_from(m - 1).unwrap_or(i32::MAX));
    if a.is_infinite() || sum.is_infinite() {
        return sum;
    }
    let mut k = 0.0;
    let mut ln_t = ln_term(0.0);
    for _ in 0..MAX_TERMS {
        let ln_next = ln_term(k + 1.0);
        let next = ln_next.exp();
        sum += next;
        let ln_ratio = ln_next - ln_t;
        if ln_ratio < 0.0 {
            // past the peak: geometric tail bound from term k+1 on
            let r = ln_ratio.exp();
            // the ratio keeps shrinking, so r bounds every later ratio
            let tail = next * r / (1.0 - r);
            if tail <= 1e-16 * sum || next == 0.0 {
                // round up: the log-domain terms carry ~1e-14 relative error
                return (sum + tail) * (1.0 + ROUNDING);
            }
        }
        k += 1.0;
        ln_t = ln_next;
    }
    f64::INFINITY
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute-force partial sums to a fixed large K.
    fn brute(m: usize, rho: f64, psi: f64, terms: usize) -> f64 {
        (0..terms)
            .map(|k| {
                let k = k as f64;
                3.0 * m as f64
                    * (k + 2.0).powi(m as i32 - 1)
                    * (-2.0 * rho * rho * k * k / (psi * psi)).exp()
            })
            .sum()
    }

    #[test]
    fn matches_brute_force_and_bounds_it() {
        for (m, rho, psi) in [
            (1, 1.0, 1.0),
            (1, 0.1, 3.0),
            (2, 0.5, 2.0),
            (9, 1.0, 10.0),
            (15, 0.3, 10.0),
            (4, 0.05, 1.0),
        ] {
            let s = kurdila_bound(m, rho, psi);
            let b = brute(m, rho, psi, 200_000);
            assert!(s >= b, "m={m} ρ={rho} ψ={psi}: {s} < {b}");
            assert!((s - b) <= 3e-12 * b, "m={m} ρ={rho} ψ={psi}: {s} vs {b}");
        }
    }

    #[test]
    fn special_values() {
        assert_eq!(kurdila_bound(9, f64::INFINITY, 1.0), 27.0 * 256.0);
        assert_eq!(kurdila_bound(2, 0.0, 1.0), f64::INFINITY);
        assert_eq!(kurdila_bound(0, 1.0, 1.0), f64::INFINITY);
        assert_eq!(kurdila_bound(2, f64::NAN, 1.0), f64::INFINITY);
        assert_eq!(kurdila_bound(2, 1.0, f64::INFINITY), f64::INFINITY);
        assert_eq!(kurdila_bound(2, 1e-9, 1.0), f64::INFINITY);
    }

    #[test]
    fn grows_as_the_centres_crowd() {
        let mut last = 0.0;
        for rho in [2.0, 1.0, 0.5, 0.25, 0.1] {
            let s = kurdila_bound(3, rho, 1.0);
            assert!(s > last);
            last = s;
        }
    }
}
