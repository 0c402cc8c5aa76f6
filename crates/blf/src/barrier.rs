//! Barrier Lyapunov functions `V(χ; k)`: positive definite on `|χ| < k`,
//! growing without bound as `|χ| → k`, with their derivatives with respect
//! to the constrained variable `χ` and to the bound `k` (a time-varying bound
//! enters `V̇` through `∂V/∂k · k̇`).
//!
//! | barrier | `V(χ; k)` | where |
//! |---|---|---|
//! | [`LogBarrier`] | `½ ln(k² / (k² − χ²))` | Tee et al. 2009; (3.37), (4.20) |
//! | [`TanBarrier`] | `(k²/π) tan(πχ²/(2k²))` | (2.5) |
//! | [`SecBarrier`] | `sec(πχ²/(2k²)) − 1` | (3.1), Lemma 3.1 |
//! | [`QuadBarrier`] | `½ χ²` (no bound) | the unconstrained limit |
//!
//! The tangent barrier tends to the quadratic one as `k → ∞` ((2.5) and the
//! remark after it: `V = χ²/2 + π²χ⁶/(24k⁴) + …`); the log barrier does not,
//! it vanishes like `χ²/(2k²)`, and the secant one like `π²χ⁴/(8k⁴)`, so
//! neither is a drop-in for the quadratic.
//!
//! Asymmetric bounds (ERRATA ch. 2, Assumption 2.3 and (2.6) corrected) are
//! [`Asymmetric`]: two **positive** distances, `k_hi` for `χ ≥ 0` and
//! `k_lo` for `χ < 0`, so that the feasible set is `−k_lo < χ < k_hi`.

use crate::BlfError;

/// Value and first derivatives of a barrier at `(χ, k)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BarrierValue {
    /// `V(χ; k)`.
    pub value: f64,
    /// `∂V/∂χ`.
    pub d_chi: f64,
    /// `∂V/∂k`.
    pub d_k: f64,
}

/// A symmetric barrier `V(χ; k)` on `|χ| < k`.
pub trait Barrier {
    /// The barrier's name (for errors and reports).
    fn name(&self) -> &'static str;

    /// `V`, `∂V/∂χ`, `∂V/∂k` with no feasibility check: the caller has
    /// checked `k > 0` and `|χ| < k` (outside, the values are meaningless or
    /// non-finite).
    fn eval_unchecked(&self, chi: f64, k: f64) -> BarrierValue;

    /// [`Barrier::eval_unchecked`] after checking `k > 0`, `|χ| < k` and
    /// finiteness.
    ///
    /// # Errors
    /// [`BlfError::OutsideBarrier`] when `|χ| ≥ k`; [`BlfError::InvalidBound`]
    /// when `k` is not positive and finite or `χ` is not finite.
    fn eval(&self, chi: f64, k: f64) -> Result<BarrierValue, BlfError> {
        if !(k.is_finite() && k > 0.0 && chi.is_finite()) {
            return Err(BlfError::InvalidBound {
                barrier: self.name(),
                chi,
                k,
            });
        }
        if chi.abs() >= k {
            return Err(BlfError::OutsideBarrier {
                barrier: self.name(),
                chi,
                k,
            });
        }
        Ok(self.eval_unchecked(chi, k))
    }
}

/// `V = ½ ln(k² / (k² − χ²))` (Tee, Ge and Tay 2009), the log-type barrier
/// of (3.37) and (4.20): `∂V/∂χ = χ / (k² − χ²)`,
/// `∂V/∂k = −χ² / (k (k² − χ²))`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LogBarrier;

impl Barrier for LogBarrier {
    fn name(&self) -> &'static str {
        "log"
    }
    #[inline]
    fn eval_unchecked(&self, chi: f64, k: f64) -> BarrierValue {
        let (k2, c2) = (k * k, chi * chi);
        let gap = k2 - c2;
        BarrierValue {
            // ln(k²/(k² − χ²)) = −ln(1 − ξ²), accurate for small ξ
            value: -0.5 * (-(c2 / k2)).ln_1p(),
            d_chi: chi / gap,
            d_k: -c2 / (k * gap),
        }
    }
}

/// The tangent barrier (2.5), `V = (k²/π) tan(π ξ²/2)` with `ξ = χ/k`:
/// `∂V/∂χ = χ sec²(πξ²/2)`, `∂V/∂k = (2k/π) tan(πξ²/2) − k ξ² sec²(πξ²/2)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TanBarrier;

impl Barrier for TanBarrier {
    fn name(&self) -> &'static str {
        "tan"
    }
    #[inline]
    fn eval_unchecked(&self, chi: f64, k: f64) -> BarrierValue {
        let xi = chi / k;
        let u = std::f64::consts::FRAC_PI_2 * xi * xi;
        let (s, c) = u.sin_cos();
        let tan = s / c;
        let sec2 = 1.0 / (c * c);
        BarrierValue {
            value: k * k / std::f64::consts::PI * tan,
            d_chi: chi * sec2,
            d_k: 2.0 * k / std::f64::consts::PI * tan - k * xi * xi * sec2,
        }
    }
}

/// The secant barrier (3.1), `V = sec(π χ²/(2k²)) − 1`:
/// `∂V/∂χ = (π χ/k²) sec u tan u`, `∂V/∂k = −(π χ²/k³) sec u tan u`,
/// `u = πχ²/(2k²)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SecBarrier;

impl Barrier for SecBarrier {
    fn name(&self) -> &'static str {
        "sec"
    }
    #[inline]
    fn eval_unchecked(&self, chi: f64, k: f64) -> BarrierValue {
        let k2 = k * k;
        let u = std::f64::consts::FRAC_PI_2 * chi * chi / k2;
        let (s, c) = u.sin_cos();
        let sec = 1.0 / c;
        let st = sec * s / c;
        BarrierValue {
            // sec u − 1 = (1 − cos u)/cos u = 2 sin²(u/2)/cos u, accurate for small u
            value: 2.0 * (0.5 * u).sin().powi(2) * sec,
            d_chi: std::f64::consts::PI * chi / k2 * st,
            d_k: -std::f64::consts::PI * chi * chi / (k2 * k) * st,
        }
    }
}

/// The quadratic Lyapunov function `V = ½ χ²` (no constraint; `k` is ignored
/// and may be anything, even infinite).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct QuadBarrier;

impl Barrier for QuadBarrier {
    fn name(&self) -> &'static str {
        "quadratic"
    }
    #[inline]
    fn eval_unchecked(&self, chi: f64, _k: f64) -> BarrierValue {
        BarrierValue {
            value: 0.5 * chi * chi,
            d_chi: chi,
            d_k: 0.0,
        }
    }
    fn eval(&self, chi: f64, k: f64) -> Result<BarrierValue, BlfError> {
        if !chi.is_finite() {
            return Err(BlfError::InvalidBound {
                barrier: self.name(),
                chi,
                k,
            });
        }
        Ok(self.eval_unchecked(chi, k))
    }
}

/// Value and derivatives of an asymmetric barrier at `(χ, k_lo, k_hi)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AsymmetricValue {
    /// `V`.
    pub value: f64,
    /// `∂V/∂χ`.
    pub d_chi: f64,
    /// `∂V/∂k_lo` (zero when `χ ≥ 0`).
    pub d_k_lo: f64,
    /// `∂V/∂k_hi` (zero when `χ < 0`).
    pub d_k_hi: f64,
    /// The active distance `k_b` (`k_hi` for `χ ≥ 0`, `k_lo` otherwise).
    pub k_b: f64,
    /// The normalised error `ξ = χ / k_b`, in `(−1, 1)`.
    pub xi: f64,
}

/// An asymmetric barrier (ERRATA ch. 2: (2.5)–(2.6) corrected): `B(χ; k_hi)`
/// for `χ ≥ 0` and `B(χ; k_lo)` for `χ < 0`, with both distances positive,
/// e.g. `k_hi = k̄_o − x_d` and `k_lo = x_d − k̲_o`. Continuous and `C¹` in `χ`
/// at `χ = 0` for every barrier here (all are even with `V(0) = V'(0) = 0`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Asymmetric<B>(pub B);

impl<B: Barrier> Asymmetric<B> {
    /// The barrier at `χ` between `−k_lo` and `k_hi`.
    ///
    /// # Errors
    /// [`BlfError::OutsideBarrier`] unless `−k_lo < χ < k_hi` (strictly);
    /// [`BlfError::InvalidBound`] for a non-positive or non-finite distance.
    pub fn eval(&self, chi: f64, k_lo: f64, k_hi: f64) -> Result<AsymmetricValue, BlfError> {
        if chi >= 0.0 {
            let v = self.0.eval(chi, k_hi)?;
            Ok(AsymmetricValue {
                value: v.value,
                d_chi: v.d_chi,
                d_k_lo: 0.0,
                d_k_hi: v.d_k,
                k_b: k_hi,
                xi: chi / k_hi,
            })
        } else {
            let v = self.0.eval(chi, k_lo)?;
            Ok(AsymmetricValue {
                value: v.value,
                d_chi: v.d_chi,
                d_k_lo: v.d_k,
                d_k_hi: 0.0,
                k_b: k_lo,
                xi: chi / k_lo,
            })
        }
    }
}

/// `sin(y)/y`, exact at 0 and accurate near it (Taylor series below
/// `|y| < 1e-3`, where the direct form loses digits): used by the removable
/// form of (2.10) (ERRATA ch. 2).
#[inline]
pub(crate) fn sinc(y: f64) -> f64 {
    if y.abs() < 1e-3 {
        let y2 = y * y;
        1.0 - y2 / 6.0 * (1.0 - y2 / 20.0)
    } else {
        y.sin() / y
    }
}

/// `sinc(2u) = sin(2u)/(2u)` from `sin u` and `cos u`, which the caller
/// already has (`sin 2u = 2 sin u cos u`): `sin` and `cos` of one argument
/// (which LLVM merges into one `sincos` call on glibc) for both the
/// `sec²(πξ²/2)` and the `sinc(πξ²)` of (2.10), where `sin(πξ²)` and
/// `cos(πξ²/2)` took two. The same series as [`sinc`] near 0; elsewhere
/// within a few ulp of it.
#[inline]
pub(crate) fn sinc_of_double(u: f64, sin_u: f64, cos_u: f64) -> f64 {
    if (2.0 * u).abs() < 1e-3 {
        sinc(2.0 * u)
    } else {
        sin_u * cos_u / u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinc_of_double_is_sinc_of_twice() {
        for u in [
            -2.0, -0.7, -4.9e-4, -1e-9, 0.0, 3e-4, 5.1e-4, 0.01, 1.3, 1.5,
        ] {
            let (s, c) = f64::sin_cos(u);
            let want = sinc(2.0 * u);
            assert!(
                (sinc_of_double(u, s, c) - want).abs() <= 4e-16,
                "{u}: {} against {want}",
                sinc_of_double(u, s, c)
            );
        }
    }

    #[test]
    fn sinc_is_smooth_across_its_series_switch() {
        for &y in &[0.0, 1e-8, 9.99e-4, 1e-3, 1.001e-3, 0.5, 3.0] {
            let direct = if y == 0.0 { 1.0 } else { f64::sin(y) / y };
            assert!((sinc(y) - direct).abs() < 1e-15, "{y}");
            assert_eq!(sinc(-y), sinc(y));
        }
    }

    #[test]
    fn barriers_refuse_points_outside_and_bad_bounds() {
        for b in [&LogBarrier as &dyn Barrier, &TanBarrier, &SecBarrier] {
            assert!(matches!(
                b.eval(1.0, 1.0),
                Err(BlfError::OutsideBarrier { .. })
            ));
            assert!(matches!(
                b.eval(-1.5, 1.0),
                Err(BlfError::OutsideBarrier { .. })
            ));
            assert!(matches!(
                b.eval(0.1, 0.0),
                Err(BlfError::InvalidBound { .. })
            ));
            assert!(matches!(
                b.eval(0.1, f64::NAN),
                Err(BlfError::InvalidBound { .. })
            ));
            assert!(matches!(
                b.eval(f64::INFINITY, 1.0),
                Err(BlfError::InvalidBound { .. })
            ));
        }
        let a = Asymmetric(TanBarrier);
        assert!(a.eval(0.3, 0.1, 0.5).is_ok());
        assert!(a.eval(-0.1, 0.1, 0.5).is_err());
        assert!(a.eval(0.5, 0.1, 0.5).is_err());
        assert!(a.eval(0.2, 0.1, -0.5).is_err());
    }
}
