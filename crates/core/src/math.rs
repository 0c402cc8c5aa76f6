//! `exp` and `tanh` for the controllers' inner loops, within 2 ulp of the
//! correctly rounded result, in plain multiplications and additions.
//!
//! Why not the platform's: a thesis controller calls them dozens of times per
//! evaluation (the RBF bases (1.2), the robust terms `tanh(e/η)` of (2.17)–
//! (2.21), the saturation `T tanh(u/T)`), and an adaptive integrator
//! evaluates it ~10⁵ times per simulated 10 s: the profile of §2.4.1 put a
//! third of a run in libm (issue 17). [`exp`] is branch-free, so that a loop
//! of it over a basis vector compiles to SIMD, and neither uses fused
//! multiply–adds, so every build (native or portable, debug or release)
//! gives the same bits.
//!
//! Accuracy (the unit tests measure it against the platform's libm over 10⁶
//! seeded arguments per range): [`exp`] within 1 ulp, [`tanh`] within 2 ulp.
//! Special values follow IEEE: `exp(−∞) = 0`, `exp(+∞) = +∞`, NaN in gives
//! NaN out, overflow gives `+∞` and underflow a subnormal or 0.

/// `1.5 · 2⁵²`: adding it rounds a `|x| < 2⁵¹` to an integer held in the low
/// mantissa bits.
const SHIFT: f64 = 6_755_399_441_055_744.0;
/// `32 / ln 2`.
const INV_LN2_32: f64 = 32.0 * std::f64::consts::LOG2_E;
// ln 2 / 32 split (fdlibm's ln2_hi = 6.93147180369123816490e-01 and
// ln2_lo = 1.90821492927058770002e-10, over 32): the high part has 32
// significant bits, so `k · LN2_32_HI` is exact for |k| < 2²¹
const LN2_32_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000) / 32.0;
const LN2_32_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76) / 32.0;

/// `2^{j/32}` for `j = 0 … 31` as the nearest double plus the remainder
/// (`hi + lo` is exact to ~1e-33), computed with Python's `decimal` at 60
/// digits.
#[allow(clippy::approx_constant)] // 2^{16/32} is √2, in the table's form
const EXP2_32: [(f64, f64); 32] = [
    (1.0, 0.0),
    (1.0218971486541166, 5.109225028973444e-17),
    (1.0442737824274138, 8.551889705537965e-17),
    (1.0671404006768237, -7.899853966841582e-17),
    (1.0905077326652577, -3.046782079812471e-17),
    (1.1143867425958924, 1.0410278456845571e-16),
    (1.1387886347566916, 8.912812676025408e-17),
    (1.1637248587775775, 3.8292048369240935e-17),
    (1.189207115002721, 3.982015231465646e-17),
    (1.215247359980469, -7.712630692681488e-17),
    (1.241857812073484, 4.658027591836937e-17),
    (1.2690509571917332, 2.667932131342186e-18),
    (1.2968395546510096, 2.5382502794888315e-17),
    (1.3252366431597413, -2.8587312100388614e-17),
    (1.3542555469368927, 7.70094837980299e-17),
    (1.383909881963832, -6.770511658794786e-17),
    (1.4142135623730951, -9.667293313452913e-17),
    (1.4451808069770467, -3.0237581349939873e-17),
    (1.4768261459394993, -3.483994556892796e-17),
    (1.5091644275934228, -1.016455327754295e-16),
    (1.5422108254079407, 7.949834809697621e-17),
    (1.5759808451078865, -1.0136916471278304e-17),
    (1.6104903319492543, 2.4707192569797888e-17),
    (1.645755478153965, -1.0125679913674773e-16),
    (1.681792830507429, 8.199010020581497e-17),
    (1.718619298122478, -1.851380418263111e-17),
    (1.7562521603732995, 2.960140695448873e-17),
    (1.7947090750031072, 1.8227458427912087e-17),
    (1.8340080864093424, 3.283107224245627e-17),
    (1.8741676341103, -6.122763413004143e-17),
    (1.9152065613971474, -1.0619946056195963e-16),
    (1.9571441241754002, 8.960767791036668e-17),
];

/// `2ᵏ` for `k ∈ [−1022, 1023]`, from its bits.
#[inline(always)]
fn pow2(k: i64) -> f64 {
    f64::from_bits((((k.wrapping_add(1023)) & 0x7ff) as u64) << 52)
}

/// `eˣ`, within 1 ulp.
///
/// Tang's method: `x = (32 n + j) ln2/32 + r` with `|r| ≤ ln2/64`, so
/// `eˣ = 2ⁿ · 2^{j/32} · eʳ`, the table entry in two parts, `eʳ − 1` by its
/// Taylor polynomial to degree 6 (remainder below 4e-18), and `2ⁿ` applied
/// in two exact halves so that results down to the subnormals round once
/// more at most. No branch: the compiler vectorises a loop of these.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    // beyond these e^x is 0 or ∞ anyway; NaN passes (clamp keeps it)
    let x = x.clamp(-746.0, 710.0);
    let kf = x * INV_LN2_32 + SHIFT;
    let k = kf - SHIFT;
    let ki = (kf.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
    let r = (x - k * LN2_32_HI) - k * LN2_32_LO;
    // eʳ − 1
    let p = r + r
        * r
        * (1.0 / 2.0 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0)))));
    let (hi, lo) = EXP2_32[(ki & 31) as usize];
    let m = hi + (hi * p + lo);
    let n = ki >> 5;
    let n1 = n >> 1;
    m * pow2(n1) * pow2(n.wrapping_sub(n1))
}

/// `tanh x`, within 2 ulp.
///
/// `|x| < 0.625`: Cephes' rational approximation `x + x³ P(x²)/Q(x²)`
/// (S. Moshier's `tanh.c`); beyond, `1 − 2/(e^{2|x|} + 1)` with [`exp`],
/// whose result is at least 0.55 so the subtraction loses nothing (and is
/// exactly `±1` from `|x| ≈ 19.1`, `55 ln2 / 2`). NaN in, NaN out.
#[inline]
#[allow(clippy::excessive_precision)] // the published coefficients, digit for digit
pub fn tanh(x: f64) -> f64 {
    const P: [f64; 3] = [
        -9.643_991_794_250_522_386_28e-1,
        -9.928_772_310_019_185_865_64e1,
        -1.614_687_684_417_084_479_52e3,
    ];
    const Q: [f64; 3] = [
        1.128_116_784_916_329_314_02e2,
        2.235_488_390_601_004_485_83e3,
        4.844_063_053_251_254_860_48e3,
    ];
    let a = x.abs();
    if a < 0.625 {
        let z = x * x;
        let p = (P[0] * z + P[1]) * z + P[2];
        let q = ((z + Q[0]) * z + Q[1]) * z + Q[2];
        // x + x³ P/Q, with the sign of x (also for −0)
        (a + a * z * (p / q)).copysign(x)
    } else {
        // exp saturates to +∞ beyond 710, where 2/∞ = 0 gives exactly 1;
        // NaN stays NaN
        (1.0 - 2.0 / (exp(2.0 * a) + 1.0)).copysign(x)
    }
}

/// The index of the first entry of `v` that is not finite (NaN or ±∞).
///
/// The common case, every entry finite, is one vectorised pass over the
/// exponent bits with no early exit; only a failing slice is scanned again
/// for the index. The input checks of every controller step and simulator
/// stage use it.
#[inline]
pub fn first_non_finite(v: &[f64]) -> Option<usize> {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    let bad = v
        .iter()
        .fold(false, |acc, x| acc | (x.to_bits() & EXP == EXP));
    if bad {
        v.iter().position(|x| !x.is_finite())
    } else {
        None
    }
}

/// Whether `a` and `b` hold the same bits, entry by entry (one vectorised
/// pass, no early exit). Stricter than `==` on `f64`: `−0` and `+0` differ,
/// and a NaN equals a NaN of the same bits, which is what a cache of
/// arguments needs.
#[inline]
pub fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .fold(0u64, |acc, (x, y)| acc | (x.to_bits() ^ y.to_bits()))
            == 0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64 as Rng;

    /// The distance from `got` to `want` in units in the last place of `want`.
    fn ulps(got: f64, want: f64) -> f64 {
        if got == want {
            return 0.0;
        }
        let ulp = if want == 0.0 || want.is_subnormal() {
            f64::from_bits(1)
        } else {
            let b = want.abs().to_bits();
            f64::from_bits(b + 1) - want.abs()
        };
        (got - want).abs() / ulp
    }

    fn worst(f: fn(f64) -> f64, g: fn(f64) -> f64, lo: f64, hi: f64, n: usize) -> (f64, f64) {
        let mut rng = Rng::new(7);
        let mut w = (0.0, 0.0);
        for _ in 0..n {
            let x = lo + (hi - lo) * rng.uniform();
            let e = ulps(f(x), g(x));
            // a NaN result counts as the worst (NaN > w is false)
            if e.is_nan() || e > w.0 {
                w = (e, x);
            }
        }
        w
    }

    #[test]
    fn exp_is_within_one_ulp_of_libm() {
        // the libm used as reference is itself within ~0.5 ulp
        for (lo, hi) in [
            (-1.0, 1.0),
            (-40.0, 40.0),
            (-700.0, 0.0),
            (0.0, 709.7),
            // n = 1024: finite only because 2ⁿ is applied in two halves
            (709.7, 709.782),
            (-1e-8, 1e-8),
        ] {
            let (e, x) = worst(exp, f64::exp, lo, hi, 1_000_000);
            assert!(e <= 1.0, "exp({x:e}) is {e} ulp off over [{lo}, {hi}]");
        }
    }

    #[test]
    fn exp_special_values_and_the_subnormal_range() {
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
        assert_eq!(exp(709.8), f64::INFINITY);
        assert_eq!(exp(709.782_712_893_384), 709.782_712_893_384f64.exp());
        assert!(exp(709.782_712_893_384) < f64::INFINITY);
        assert_eq!(exp(-800.0), 0.0);
        assert!(ulps(exp(1.0), std::f64::consts::E) <= 1.0);
        // results below f64::MIN_POSITIVE (rounded twice: the sum, then
        // the scaling into the subnormals) stay within 1 ulp of libm's
        let (e, x) = worst(exp, f64::exp, -745.0, -708.0, 100_000);
        assert!(e <= 1.0, "exp({x:e}) is {e} ulp off in the subnormals");
    }

    #[test]
    fn tanh_is_within_two_ulp_of_libm() {
        for (lo, hi) in [
            (-0.7, 0.7),
            (-1e-6, 1e-6),
            (0.6, 0.65),
            (-5.0, 5.0),
            (-25.0, 25.0),
        ] {
            let (e, x) = worst(tanh, f64::tanh, lo, hi, 1_000_000);
            assert!(e <= 2.0, "tanh({x:e}) is {e} ulp off over [{lo}, {hi}]");
        }
    }

    #[test]
    fn scans_find_what_the_plain_loops_find() {
        let mut v = vec![0.5; 37];
        assert_eq!(first_non_finite(&v), None);
        assert_eq!(first_non_finite(&[]), None);
        for (k, bad) in [(0, f64::NAN), (36, f64::INFINITY), (17, f64::NEG_INFINITY)] {
            let mut w = v.clone();
            w[k] = bad;
            w[30] = f64::NAN;
            assert_eq!(first_non_finite(&w), Some(k.min(30)));
        }
        v[3] = f64::MAX;
        v[4] = f64::MIN_POSITIVE / 4.0;
        assert_eq!(first_non_finite(&v), None);
        let w = v.clone();
        assert!(same_bits(&v, &w));
        assert!(!same_bits(&v, &w[1..]));
        let mut w2 = w.clone();
        w2[36] = -0.0;
        v[36] = 0.0;
        assert!(!same_bits(&v, &w2), "−0 and +0 differ");
        w2[36] = 1.0;
        assert!(!same_bits(&v, &w2));
    }

    #[test]
    fn tanh_special_values() {
        assert_eq!(tanh(0.0), 0.0);
        assert!(tanh(-0.0).is_sign_negative());
        assert_eq!(tanh(30.0), 1.0);
        assert_eq!(tanh(-1e300), -1.0);
        assert_eq!(tanh(f64::INFINITY), 1.0);
        assert_eq!(tanh(f64::NEG_INFINITY), -1.0);
        assert!(tanh(f64::NAN).is_nan());
        assert_eq!(tanh(1e-300), 1e-300);
        assert_eq!(tanh(-0.3), -tanh(0.3));
    }
}
