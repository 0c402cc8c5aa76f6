//! The one-dimensional envelopes behind the filter: for a gap that must
//! stay non-negative, the largest constant closing acceleration a period
//! may have; for a realised acceleration known up to a relative and an
//! absolute error, the largest command whose worst case stays below a
//! limit.

/// The largest constant closing acceleration `c` of a gap `g ≥ 0` over one
/// period `T`, where closing means `g̈ = −c` (for the upper position bound
/// `b(t)` of a coordinate `x`, `g = b − x` and `c = ẍ − b̈`):
///
/// * **the period**: `g(s) = g₀ + ġ₀ s − ½ c s² ≥ 0` for every `s ∈ [0, T]`
///   — the exact minimum of the parabola, at `s = T` or, for an opening
///   (`c < 0`) parabola whose vertex `s* = ġ₀/c` falls inside the period, at
///   the vertex (`g₀ + ġ₀²/(2c) ≥ 0`);
/// * **viability**: at `t + T` the gap can still be stopped from closing
///   with the net opening acceleration `brake` (`> 0`) before it reaches
///   zero: `g(T) − max(0, −ġ(T))² / (2 brake) ≥ 0` (Del Prete, RA-L 2018,
///   for constant bounds; here for the gap, so that a moving bound is the
///   same problem).
///
/// Both conditions fall as `c` grows, so the admissible set is `c ≤` the
/// returned value. `−∞` when no `c` is admissible: the gap is already
/// negative, or the state cannot stop in time whatever the command (it was
/// not viable).
pub(crate) fn max_closing(g0: f64, gd0: f64, period: f64, brake: f64) -> f64 {
    if g0.is_nan() || gd0.is_nan() || g0 < 0.0 {
        return f64::NEG_INFINITY;
    }
    let t = period;
    let c_period = period_max_closing(g0, gd0, t);
    // viability at the period's end. With u = cT − ġ₀ the closing speed at
    // T and K = g₀ + ½ġ₀T, g(T) = K − ½uT; for u > 0 the condition is
    // u² + brake·T·u − 2·brake·K ≤ 0, for u ≤ 0 only g(T) ≥ 0.
    let k = g0 + 0.5 * gd0 * t;
    let u_max = if k >= 0.0 {
        // the positive root, in the form without cancellation
        let bt = brake * t;
        4.0 * brake * k / (bt + (bt * bt + 8.0 * brake * k).sqrt())
    } else {
        2.0 * k / t
    };
    let c_viable = (u_max + gd0) / t;
    c_period.min(c_viable)
}

/// The period part of [`max_closing`] alone: the largest constant closing
/// `c` with `g₀ + ġ₀ s − ½ c s² ≥ 0` on `[0, T]` (`g₀ ≥ 0`) — the end
/// point, or the vertex when it is inside the period.
fn period_max_closing(g0: f64, gd0: f64, t: f64) -> f64 {
    let c_end = 2.0 * (g0 + gd0 * t) / (t * t);
    if c_end >= gd0 / t {
        c_end
    } else if g0 > 0.0 {
        // c < ġ₀/T < 0: the vertex s* = ġ₀/c lies in (0, T)
        -gd0 * gd0 / (2.0 * g0)
    } else {
        f64::NEG_INFINITY
    }
}

/// [`max_closing`] behind a first-order actuator lag (a DC motor's
/// current, `L/R`): the closing acceleration cannot jump. Over the period
/// it moves monotonically from its present value `c0` (set by the current
/// already flowing) to the commanded end value `c1`; over the next `k ≥ 1`
/// periods it ramps down, at most, from `c1` to the braking value
/// `−brake`, which it then keeps. The largest admissible `c1`:
///
/// * if a closing held at `c1 ≥ c0` for `1 + k` periods and braking after
///   is safe, `c1` up to `max_closing(g₀, ġ₀, (1 + k)T, brake)` is
///   admissible (the closing is at most `c1` over all of them);
/// * otherwise only `c1 < c0`: the period closes at most at `c0` (the gap
///   must stay `≥ 0` over it), and from the state that leaves, `k` periods
///   at `max(c1, −brake)` and braking after must be safe.
///
/// `c0` below `−brake` is taken as `−brake` (closing less is only safer).
/// `−∞` when nothing is admissible.
pub(crate) fn max_closing_lagged(
    g0: f64,
    gd0: f64,
    c0: f64,
    period: f64,
    k: f64,
    brake: f64,
) -> f64 {
    if g0.is_nan() || gd0.is_nan() || c0.is_nan() || g0 < 0.0 {
        return f64::NEG_INFINITY;
    }
    let c0 = c0.max(-brake);
    let held = max_closing(g0, gd0, (1.0 + k) * period, brake);
    if held >= c0 {
        return held;
    }
    // the period at c0 must keep its own minimum ≥ 0
    let t = period;
    let c_period = period_max_closing(g0, gd0, t);
    if c_period.is_nan() || c_period < c0 {
        return f64::NEG_INFINITY;
    }
    let (g1, gd1) = (g0 + gd0 * t - 0.5 * c0 * t * t, gd0 - c0 * t);
    let c = max_closing(g1.max(0.0), gd1, k * t, brake);
    if c >= -brake { c } else { f64::NEG_INFINITY }
}

/// A first-order gap behind the lag — a velocity bound's `γ = w − q̇`,
/// whose closing rate is the acceleration — with the present closing rate
/// `r0`: the largest admissible end rate `r1`, the rate moving from `r0` to
/// `r1` over the period and ramping from `r1` to braking over the next `k`,
/// so that the gap, piecewise linear between the samples, stays `≥ 0`:
/// `γ₀/((1 + k)T)` when that is `≥ r0` (the rate held at `r1` throughout),
/// else `(γ₀/T − r0)/k` (the period at `r0`, the next `k` at `r1`), `−∞`
/// when even the period at `r0` closes the gap.
pub(crate) fn max_rate_lagged(gap: f64, r0: f64, period: f64, k: f64) -> f64 {
    if gap.is_nan() || r0.is_nan() || gap < 0.0 {
        return f64::NEG_INFINITY;
    }
    let held = gap / ((1.0 + k) * period);
    if held >= r0 {
        held
    } else if gap >= r0 * period {
        (gap / period - r0) / k
    } else {
        f64::NEG_INFINITY
    }
}

/// The largest command `a` whose realisation, anywhere in
/// `[a − rel·|a| − abs, a + rel·|a| + abs]`, stays `≤ limit`: the inverse of
/// the increasing map `a ↦ a + rel·|a| + abs` (`0 ≤ rel < 1`).
pub(crate) fn largest_command(limit: f64, rel: f64, abs: f64) -> f64 {
    let r = limit - abs;
    if r >= 0.0 {
        r / (1.0 + rel)
    } else {
        r / (1.0 - rel)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The worst-case realised value of command `a` toward an upper limit.
    fn worst_realised(a: f64, rel: f64, abs: f64) -> f64 {
        a + rel * a.abs() + abs
    }

    /// The minimum over a dense grid of [0, T] of the worst-case parabola.
    fn dense_min(g0: f64, gd0: f64, c: f64, t: f64) -> f64 {
        (0..=10_000)
            .map(|i| {
                let s = t * f64::from(i) / 10_000.0;
                g0 + gd0 * s - 0.5 * c * s * s
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn the_bound_is_tight_for_the_period_and_for_viability() {
        let (t, brake) = (1e-3, 50.0);
        for &(g0, gd0) in &[
            (0.1, 0.0),
            (0.1, -1.0),
            (0.01, -0.5),
            (0.02, 0.7),
            (1e-4, -0.01),
        ] {
            let c = max_closing(g0, gd0, t, brake);
            assert!(c.is_finite(), "{g0} {gd0}");
            // at the bound: inside the period the gap stays ≥ 0 …
            assert!(dense_min(g0, gd0, c, t) >= -1e-12, "{g0} {gd0} {c}");
            // … and the end state can still brake
            let (g1, gd1) = (g0 + gd0 * t - 0.5 * c * t * t, gd0 - c * t);
            let v = g1 - (-gd1).max(0.0).powi(2) / (2.0 * brake);
            assert!(v >= -1e-12, "{g0} {gd0}: {v}");
            // a little more closing breaks one of the two
            let c2 = c + 1e-6 * c.abs().max(1.0);
            let (g1, gd1) = (g0 + gd0 * t - 0.5 * c2 * t * t, gd0 - c2 * t);
            let v2 = g1 - (-gd1).max(0.0).powi(2) / (2.0 * brake);
            assert!(v2 < 0.0 || dense_min(g0, gd0, c2, t) < 0.0);
        }
    }

    #[test]
    fn an_interior_vertex_is_the_binding_minimum() {
        // closing fast (ġ₀ = −2), a small gap: the opening parabola must turn
        // inside the period; the end point alone would allow a crossing
        let (g0, gd0, t) = (5e-4, -2.0, 1e-3);
        let c = max_closing(g0, gd0, t, 1e9);
        assert!((c - (-gd0 * gd0 / (2.0 * g0))).abs() < 1e-9 * c.abs());
        assert!(dense_min(g0, gd0, c, t) >= -1e-15);
        let end_only = 2.0 * (g0 + gd0 * t) / (t * t);
        assert!(end_only > c && dense_min(g0, gd0, end_only, t) < -1e-4);
    }

    #[test]
    fn outside_or_unstoppable_admits_nothing() {
        assert_eq!(max_closing(-1e-9, 0.0, 1e-3, 10.0), f64::NEG_INFINITY);
        assert_eq!(max_closing(0.0, -1.0, 1e-3, 10.0), f64::NEG_INFINITY);
        assert_eq!(max_closing(f64::NAN, 0.0, 1e-3, 10.0), f64::NEG_INFINITY);
    }

    #[test]
    fn the_largest_command_inverts_the_worst_realisation() {
        for &(limit, rel, abs) in &[(5.0, 0.2, 0.5), (-3.0, 0.2, 0.5), (0.1, 0.0, 0.0)] {
            let a = largest_command(limit, rel, abs);
            assert!((worst_realised(a, rel, abs) - limit).abs() < 1e-12);
        }
    }

    /// The least gap of the worst-case lagged future: the closing held at
    /// `max(c0, c1)` for a period, `max(c1, −brake)` for the next `k`, then
    /// `−brake` until the gap opens (exact piecewise parabolas, densely).
    fn lagged_worst_min(g0: f64, gd0: f64, c0: f64, c1: f64, t: f64, k: usize, brake: f64) -> f64 {
        let mut least = f64::INFINITY;
        let (mut g, mut gd) = (g0, gd0);
        let closings = std::iter::once(c0.max(c1)).chain(std::iter::repeat_n(c1.max(-brake), k));
        for c in closings {
            least = least.min(dense_min(g, gd, c, t));
            g += gd * t - 0.5 * c * t * t;
            gd -= c * t;
        }
        // braking: the vertex, if the gap still closes
        if gd < 0.0 {
            least = least.min(g - gd * gd / (2.0 * brake));
        }
        least.min(g)
    }

    #[test]
    fn the_lagged_bound_is_safe_and_tight() {
        let (t, brake) = (1e-3, 80.0);
        let mut rng = shri_core::rng::SplitMix64::new(16);
        let mut finite = 0;
        for n in 0..4000 {
            let k = 1 + n % 4;
            let g0 = rng.range(0.0, 0.05);
            let gd0 = rng.range(-2.0, 2.0);
            let c0 = rng.range(-100.0, 300.0);
            let c = max_closing_lagged(g0, gd0, c0, t, k as f64, brake);
            if c == f64::NEG_INFINITY {
                // nothing admissible: even the best command (braking at once)
                // crosses in the worst case
                assert!(
                    lagged_worst_min(g0, gd0, c0, -brake, t, k, brake) < 1e-12,
                    "{g0} {gd0} {c0}"
                );
                continue;
            }
            finite += 1;
            assert!(
                lagged_worst_min(g0, gd0, c0, c, t, k, brake) >= -1e-12,
                "{g0} {gd0} {c0} {c}"
            );
            let c2 = c + 1e-6 * c.abs().max(1.0);
            assert!(
                lagged_worst_min(g0, gd0, c0, c2, t, k, brake) < 0.0,
                "{g0} {gd0} {c0}: not tight"
            );
        }
        assert!(finite > 1000, "{finite}");
    }

    #[test]
    fn the_lagged_rate_bound_keeps_the_gap_at_both_samples() {
        let t = 1e-3;
        let mut rng = shri_core::rng::SplitMix64::new(17);
        for n in 0..4000 {
            let k = (1 + n % 4) as f64;
            let (gap, r0) = (rng.range(0.0, 0.1), rng.range(-100.0, 200.0));
            let r1 = max_rate_lagged(gap, r0, t, k);
            let ends = |r1: f64| {
                let g1 = gap - r0.max(r1) * t;
                (g1, g1 - r1.max(0.0) * k * t)
            };
            if r1 == f64::NEG_INFINITY {
                assert!(gap - r0 * t < 0.0);
                continue;
            }
            let (g1, g2) = ends(r1);
            assert!(g1 >= -1e-12 && g2 >= -1e-12, "{gap} {r0} {r1}");
            let (g1, g2) = ends(r1 + 1e-6 * r1.abs().max(1.0));
            assert!(g1 < 0.0 || g2 < 0.0, "{gap} {r0}: not tight");
        }
    }
}
