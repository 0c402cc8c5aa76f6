//! Barrier properties and the technical lemmas of chapters 2 and 3.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;
use shri_blf::*;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 2000,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x05ee_db1f),
        ..ProptestConfig::default()
    }
}

const BARRIERS: [(&str, &dyn Barrier); 3] = [
    ("log", &LogBarrier),
    ("tan", &TanBarrier),
    ("sec", &SecBarrier),
];

proptest! {
    #![proptest_config(config())]

    /// Positive definite on (−k, k): V(0) = 0, V > 0 elsewhere, even, and
    /// increasing in |χ|.
    #[test]
    fn barriers_are_positive_definite(xi in -0.999f64..0.999, k in 0.01f64..100.0) {
        for (name, b) in BARRIERS {
            let chi = xi * k;
            let v = b.eval(chi, k).unwrap();
            prop_assert!(b.eval(0.0, k).unwrap().value == 0.0, "{name}");
            if xi != 0.0 {
                prop_assert!(v.value > 0.0, "{name}: V({chi}; {k}) = {}", v.value);
            }
            prop_assert!((b.eval(-chi, k).unwrap().value - v.value).abs() <= 1e-14 * v.value.max(1.0));
            // halfway to 0.999 k on the same side: never lower
            let further = b.eval(0.5 * chi + 0.5 * 0.999 * k * xi.signum(), k).unwrap();
            prop_assert!(further.value >= v.value * (1.0 - 1e-14), "{name}: not increasing in |χ|");
            // ∂V/∂χ has the sign of χ
            prop_assert!(v.d_chi * chi >= 0.0);
        }
        // a larger bound lowers V (∂V/∂k ≤ 0) for log and sec; for tan,
        // (2k/π) tan u − k ξ² sec² u ≤ 0 is Lemma 2.1 in disguise
        for (name, b) in BARRIERS {
            let v = b.eval(xi * k, k).unwrap();
            prop_assert!(v.d_k <= 1e-12 * (1.0 + v.value), "{name}: ∂V/∂k = {}", v.d_k);
        }
    }

    /// Analytic derivatives match central differences (away from the
    /// barrier, where the second derivative stays moderate).
    #[test]
    fn barrier_derivatives_match_finite_differences(xi in -0.95f64..0.95, k in 0.05f64..20.0) {
        for (name, b) in BARRIERS.iter().copied().chain([("quadratic", &QuadBarrier as &dyn Barrier)]) {
            let chi = xi * k;
            let v = b.eval(chi, k).unwrap();
            let h = 1e-6 * k;
            let dchi = (b.eval(chi + h, k).unwrap().value - b.eval(chi - h, k).unwrap().value) / (2.0 * h);
            let dk = (b.eval(chi, k + h).unwrap().value - b.eval(chi, k - h).unwrap().value) / (2.0 * h);
            let scale = 1.0 + v.d_chi.abs() + v.d_k.abs() + v.value.abs() / k;
            prop_assert!((dchi - v.d_chi).abs() <= 1e-5 * scale, "{name} ∂χ: fd {dchi} vs {}", v.d_chi);
            prop_assert!((dk - v.d_k).abs() <= 1e-5 * scale, "{name} ∂k: fd {dk} vs {}", v.d_k);
        }
    }

    /// The asymmetric form is continuous and C¹ at 0 and uses the active side.
    #[test]
    fn asymmetric_barrier_uses_the_active_side(xi in -0.99f64..0.99, k_lo in 0.01f64..5.0, k_hi in 0.01f64..5.0) {
        let a = Asymmetric(TanBarrier);
        let chi = if xi >= 0.0 { xi * k_hi } else { xi * k_lo };
        let v = a.eval(chi, k_lo, k_hi).unwrap();
        prop_assert!((v.xi - xi).abs() < 1e-12);
        let k = if xi >= 0.0 { k_hi } else { k_lo };
        prop_assert_eq!(v.value, TanBarrier.eval(chi, k).unwrap().value);
        let inactive = if xi >= 0.0 { v.d_k_lo } else { v.d_k_hi };
        prop_assert!(inactive == 0.0);
        // feasible iff −k_lo < χ < k_hi
        prop_assert!(a.eval(k_hi, k_lo, k_hi).is_err());
        prop_assert!(a.eval(-k_lo, k_lo, k_hi).is_err());
        let tiny = 1e-9 * k_lo.min(k_hi);
        let (vp, vm) = (a.eval(tiny, k_lo, k_hi).unwrap(), a.eval(-tiny, k_lo, k_hi).unwrap());
        prop_assert!(vp.value < 1e-15 && vm.value < 1e-15 && vp.d_chi.abs() < 1e-8 && vm.d_chi.abs() < 1e-8);
    }

    /// Lemma 2.1 (2.3): tan(πξ²/2) ≤ πξ² sec²(πξ²/2) on |ξ| < 1.
    #[test]
    fn lemma_2_1(xi in -0.9999f64..0.9999) {
        let u = std::f64::consts::FRAC_PI_2 * xi * xi;
        let lhs = u.tan();
        let rhs = std::f64::consts::PI * xi * xi / (u.cos() * u.cos());
        prop_assert!(lhs <= rhs * (1.0 + 1e-14) + 1e-300, "ξ = {xi}: {lhs} > {rhs}");
    }

    /// Lemma 2.3 / Lemma 3.3: 0 ≤ |φ| − φ tanh(φ/ς) ≤ 0.2785 ς.
    #[test]
    fn lemma_2_3(phi in -1e3f64..1e3, sigma in 1e-3f64..1e2) {
        let g = phi.abs() - phi * (phi / sigma).tanh();
        prop_assert!(g >= -1e-12 * phi.abs(), "negative: {g}");
        prop_assert!(g <= 0.2785 * sigma, "φ = {phi}, ς = {sigma}: {g} > {}", 0.2785 * sigma);
    }

    /// Lemma 3.2 (a) (3.2): √(1 + x²) − 1 ≤ x²/√(1 + x²) for all x.
    #[test]
    fn lemma_3_2_a(x in -1e6f64..1e6) {
        let s = (1.0 + x * x).sqrt();
        prop_assert!(s - 1.0 <= x * x / s * (1.0 + 1e-15) + 1e-300);
    }

    /// Lemma 3.2 (b) (3.3): sec(πx²/2) − 1 ≤ πx² tan(πx²/2) sec(πx²/2) on |x| < 1.
    #[test]
    fn lemma_3_2_b(x in -0.9999f64..0.9999) {
        let u = std::f64::consts::FRAC_PI_2 * x * x;
        let lhs = 1.0 / u.cos() - 1.0;
        let rhs = std::f64::consts::PI * x * x * u.tan() / u.cos();
        prop_assert!(lhs <= rhs * (1.0 + 1e-12) + 1e-300, "x = {x}: {lhs} > {rhs}");
    }
}

/// Lemma 2.3's constant is tight: the supremum of |φ| − φ tanh φ is 0.2785 (rounded up).
#[test]
fn lemma_2_3_constant_is_tight() {
    let sup = (0..200_000)
        .map(|i| {
            let x = i as f64 * 1e-5;
            x - x * x.tanh()
        })
        .fold(0.0f64, f64::max);
    assert!(sup > 0.27846 && sup <= 0.2785, "sup = {sup}");
}

/// Each barrier grows without bound at its limit: V(k(1 − 10⁻ᵐ)) increases
/// with m at least as fast as its leading singular term.
#[test]
fn barriers_grow_without_bound_at_the_limit() {
    for (name, b) in BARRIERS {
        let mut prev = 0.0;
        for m in 1..=12 {
            let v = b.eval(1.0 - 10f64.powi(-m), 1.0).unwrap().value;
            // log: ½ ln(1/(2δ)) gains ½ ln 10 ≈ 1.15 per decade; tan, sec: ~ 1/δ, ×10 per decade
            if m > 2 {
                let ok = if name == "log" {
                    v - prev > 1.1
                } else {
                    v / prev > 9.0
                };
                assert!(ok, "{name}: m = {m}, V = {v}, previous {prev}");
            }
            prev = v;
        }
        assert!(
            prev > if name == "log" { 13.0 } else { 1e11 },
            "{name}: {prev}"
        );
    }
}

/// (2.5) and the remark after it: the tangent barrier tends to ½χ² as
/// k → ∞, with the error π²χ⁶/(24k⁴) of its series; the log barrier only
/// after scaling by k².
#[test]
fn tangent_barrier_tends_to_the_quadratic() {
    let chi = 0.7f64;
    for &k in &[10.0f64, 100.0, 1000.0] {
        let q = 0.5 * chi * chi;
        let tan = TanBarrier.eval(chi, k).unwrap().value;
        let predicted = std::f64::consts::PI.powi(2) * chi.powi(6) / (24.0 * k.powi(4));
        assert!(
            ((tan - q) - predicted).abs() <= 1e-2 * predicted + 1e-16,
            "k = {k}: V − χ²/2 = {:e}, series {predicted:e}",
            tan - q
        );
        // the log barrier does not (the remark after (2.5)): it vanishes like
        // χ²/(2k²), so k²·V tends to ½χ² with the error χ⁴/(4k²)
        let log = LogBarrier.eval(chi, k).unwrap().value * k * k;
        let predicted = chi.powi(4) / (4.0 * k * k);
        assert!(
            ((log - q) - predicted).abs() <= 1e-2 * predicted,
            "log, k = {k}"
        );
        // the gradient converges too
        let d = TanBarrier.eval(chi, k).unwrap();
        assert!((d.d_chi - chi).abs() < 10.0 * chi.powi(5) / k.powi(4));
    }
}
