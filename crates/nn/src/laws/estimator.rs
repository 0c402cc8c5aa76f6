//! Bound estimators: (2.24) lines 3–4 and (3.22).
//!
//! The robust term `−D̂ tanh(e/η)` of (2.17), (2.21) and `−f̂ tanh(z/φ)` of
//! (3.20) needs the bound of what it dominates — `D_r` (disturbance plus NN
//! residual, (2.17)), `D_a` (actuator side, (2.21)), `f_M` (interaction force,
//! (3.6)). The estimate follows
//!
//! ```text
//! D̂̇_i = e_i tanh(e_i/η_i) − σ_i D̂_i                       (2.24), (3.22)
//! ```
//!
//! (2.24) line 3: `D̂_r` with `e = e₂`, `η = η₁`; line 4: `D̂_a` with `e = e₃`,
//! `η = η₃`; (3.22): `f̂` with `e = z`, `η = φ`, `σ = σ_f`.
//!
//! ERRATA ch. 3: (3.18) writes `f̃ = f − f̂` with a time-varying force `f`,
//! for which `f̃̇ = −f̂̇` is false. The estimate is of the constant **bound**,
//! `f̃ = f_M − f̂`: then `zᵀ(f − f̂ tanh(z/φ)) ≤ f_M(|z| − z tanh(z/φ)) + f̃ z
//! tanh(z/φ)`, the first part is at most `0.2785 φ f_M` (Lemma 3.3) and the
//! second is cancelled by `−f̃ f̂̇` from `½f̃²` — exactly (3.22) as printed.
//! The same holds for (2.24) with `D̃ = D̂ − D`.
//!
//! The law is even in `e`, so the error's sign convention does not matter,
//! and `e tanh(e/η) ≥ 0`: an estimate started at `D̂(0) ≥ 0` stays
//! non-negative. It is the descent `D̂̇ = −∂J/∂D̂` on
//! `J = −D̂ e tanh(e/η) + ½σD̂²` (the robust term's share of `V̇` plus the
//! leakage).

/// The bound estimator (2.24) lines 3–4, (3.22) (with ERRATA ch. 3: `f̂`
/// estimates the bound `f_M`):
///
/// ```text
/// dd[i] = err_i tanh(err_i/η_i) − σ_i d_hat[i]
/// ```
///
/// `η_i > 0` is the smoothing width of the robust term (err units);
/// `σ_i ≥ 0` the leakage (1/s). The thesis's law has no adaptation gain: an
/// implicit 1 in (bound units)/(err units · s), matching the unit weight of
/// `½D̃²` in (2.22) and `½f̃²` in (3.18). Gains are the caller's to ensure.
/// Allocates nothing.
///
/// # Panics
/// When `eta`, `sigma`, `err`, `d_hat` and `dd` are not all of one length.
#[inline]
pub fn bound_estimator(eta: &[f64], sigma: &[f64], err: &[f64], d_hat: &[f64], dd: &mut [f64]) {
    let n = err.len();
    assert_eq!(eta.len(), n, "bound_estimator: eta.len() != err.len()");
    assert_eq!(sigma.len(), n, "bound_estimator: sigma.len() != err.len()");
    assert_eq!(d_hat.len(), n, "bound_estimator: d_hat.len() != err.len()");
    assert_eq!(dd.len(), n, "bound_estimator: dd.len() != err.len()");
    for i in 0..n {
        dd[i] = err[i] * shri_core::math::tanh(err[i] / eta[i]) - sigma[i] * d_hat[i];
    }
}

/// [`bound_estimator`] with its `tanh(err_i/η_i)` already computed (`th`),
/// for a controller whose robust control term uses the same factor
/// (e.g. (2.17)–(2.21)): `dd[i] = err_i th_i − σ_i d_hat[i]`, the same bits
/// as [`bound_estimator`] when `th[i] = shri_core::math::tanh(err[i]/eta[i])`.
/// Allocates nothing.
///
/// # Panics
/// When `th`, `sigma`, `err`, `d_hat` and `dd` are not all of one length.
#[inline]
pub fn bound_estimator_given_tanh(
    th: &[f64],
    sigma: &[f64],
    err: &[f64],
    d_hat: &[f64],
    dd: &mut [f64],
) {
    let n = err.len();
    assert_eq!(
        th.len(),
        n,
        "bound_estimator_given_tanh: th.len() != err.len()"
    );
    assert_eq!(
        sigma.len(),
        n,
        "bound_estimator_given_tanh: sigma.len() != err.len()"
    );
    assert_eq!(
        d_hat.len(),
        n,
        "bound_estimator_given_tanh: d_hat.len() != err.len()"
    );
    assert_eq!(
        dd.len(),
        n,
        "bound_estimator_given_tanh: dd.len() != err.len()"
    );
    for i in 0..n {
        dd[i] = err[i] * th[i] - sigma[i] * d_hat[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_given_tanh_form_is_the_same_law_to_the_bit() {
        let (eta, sigma) = ([0.1, 0.5, 2.0], [0.05, 0.0, 1.0]);
        let (err, d_hat) = ([0.03, -1.7, 4.0], [0.2, 1.0, -0.3]);
        let th: Vec<f64> = (0..3)
            .map(|i| shri_core::math::tanh(err[i] / eta[i]))
            .collect();
        let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
        bound_estimator(&eta, &sigma, &err, &d_hat, &mut a);
        bound_estimator_given_tanh(&th, &sigma, &err, &d_hat, &mut b);
        assert_eq!(a, b);
    }

    #[test]
    fn hand_computation() {
        let mut dd = [0.0; 3];
        bound_estimator(
            &[0.1, 0.5, 1.0],
            &[0.05, 0.05, 0.0],
            &[0.2, -1.0, 0.0],
            &[1.0, 2.0, 3.0],
            &mut dd,
        );
        let want = [0.2 * (2.0f64).tanh() - 0.05, -(-2.0f64).tanh() - 0.1, 0.0];
        for i in 0..3 {
            assert!((dd[i] - want[i]).abs() < 1e-15, "{i}");
        }
    }
}
