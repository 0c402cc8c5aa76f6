//! The σ-modification gradient law of the NN weights: (2.24) lines 1–2,
//! (3.21) and (4.12).
//!
//! The three are **one law**, `Ŵ̇_k = −Γ_k (err_k h + σ_k Ŵ_k)` for each
//! output `k` (column `Ŵ_k` of the `l × n` weight matrix, ERRATA ch. 2), the
//! gradient descent `Ŵ̇ = −Γ ∂J/∂Ŵ` on
//!
//! ```text
//! J(Ŵ) = Σ_k err_k (Ŵᵀh)_k + ½ Σ_k σ_k ‖Ŵ_k‖²
//! ```
//!
//! They differ only in the sign with which the error enters, which follows
//! from how each chapter's control uses `Ŵᵀh` and how it signs its error —
//! a property of the closed loop, so the controller supplies `err`:
//!
//! | equation | as printed (corrected) | call with |
//! |---|---|---|
//! | (2.24) line 1 | `Ŵ̇_{1i} = −Γ_{1i}(e_{2i} h₁ + σ_{1i} Ŵ_{1i})` | `err = e₂`, `h = h₁(Z₁)` |
//! | (2.24) line 2 | `Ŵ̇_{2i} = −Γ_{2i}(e_{3i} h₂ + σ_{2i} Ŵ_{2i})` | `err = e₃`, `h = h₂(Z₂)` |
//! | (3.21) | `ω̂̇_i = Π_i(h z_i − σ_{ωi} ω̂_i)` | `gamma = Π`, `err = −z` |
//! | (4.12) | `Ŵ̇₁ = Γ(h₁ e_sᵀ − σ Ŵ₁)` | `err = −e_s` |
//!
//! Why: (2.17) adds `Ŵ₁ᵀh₁` to the control with `W̃ = Ŵ − W*` and
//! `e₂ = q̇ − α`; (3.20) subtracts `ω̂ᵀh` with `ω̃ = ω* − ω̂`; (4.10) adds
//! `Ŵ₁ᵀh₁` but its errors are desired-minus-actual (`e₁ = x_m − x`). In each
//! proof the update cancels the cross term `err·W̃ᵀh` of `V̇`.
//!
//! Gains: the thesis writes `Γ_{1i} = Γ_{1i}ᵀ > 0`, `Π_i` and `Γ = Γᵀ > 0` as
//! matrices but uses scalars in every simulation (`Γ = 100`, `Π = 200`,
//! `Γ = 1`); [`sigma_modification`] takes one scalar per output,
//! [`sigma_modification_matrix_gain`] one symmetric positive definite
//! `l × l` matrix per output. `σ_k > 0` keeps the weights bounded: with
//! `err = 0`, `Ŵ_k(t) = Ŵ_k(0) e^{−Γ_k σ_k t}`.

/// The σ-modification law (2.24) lines 1–2, (3.21), (4.12) with a scalar
/// gain per output:
///
/// ```text
/// dw[j·n + k] = −Γ_k (err_k h_j + σ_k w[j·n + k]),   j < l, k < n
/// ```
///
/// with `n = err.len()` outputs and `l = h.len()` nodes; `w` and `dw` are
/// row-major `l × n`. See the [module docs](self) for the sign of `err` in
/// each chapter (ERRATA ch. 2: `Ŵ ∈ ℝ^{l×n}`, per joint
/// `Ŵ̇_{1i} = −Γ_i(e_{2i} h₁ + σ_i Ŵ_{1i})`). Units (`h` is
/// dimensionless): `Γ_k` in weight units/(err units · s), so that `dw` is in
/// weight units per second; `σ_k` in err units per weight unit, so that
/// `Γ_k σ_k` is a rate (1/s). `Γ_k > 0`, `σ_k ≥ 0` are the caller's
/// to ensure. Allocates nothing.
///
/// # Panics
/// When `gamma`, `sigma` and `err` differ in length, or `w`, `dw` are not of
/// length `h.len() · err.len()`.
#[inline]
pub fn sigma_modification(
    gamma: &[f64],
    sigma: &[f64],
    err: &[f64],
    h: &[f64],
    w: &[f64],
    dw: &mut [f64],
) {
    let n = err.len();
    assert_eq!(
        gamma.len(),
        n,
        "sigma_modification: gamma.len() != err.len()"
    );
    assert_eq!(
        sigma.len(),
        n,
        "sigma_modification: sigma.len() != err.len()"
    );
    assert_eq!(
        w.len(),
        h.len() * n,
        "sigma_modification: w.len() != h.len() * err.len()"
    );
    assert_eq!(dw.len(), w.len(), "sigma_modification: dw.len() != w.len()");
    if n == 0 {
        return;
    }
    for ((wrow, dwrow), &hj) in w.chunks_exact(n).zip(dw.chunks_exact_mut(n)).zip(h) {
        let gains = gamma.iter().zip(sigma).zip(err);
        for ((dwk, wk), ((g, s), e)) in dwrow.iter_mut().zip(wrow).zip(gains) {
            *dwk = -g * (e * hj + s * wk);
        }
    }
}

/// The σ-modification law with a matrix gain per output, the general form
/// of (2.24) (`Γ_{1i} = Γ_{1i}ᵀ > 0`), (3.21) (`Π_i = Π_iᵀ > 0`) and (4.12):
///
/// ```text
/// dŴ_k = −Γ_k (err_k h + σ_k Ŵ_k),   Γ_k ∈ ℝ^{l×l}
/// dw[a·n + k] = −Σ_b Γ_k[a, b] (err_k h_b + σ_k w[b·n + k])
/// ```
///
/// `gamma` holds the `n` matrices one after another, each row-major `l × l`
/// (`Γ_k[a, b] = gamma[k·l² + a·l + b]`). With `Γ_k = γ_k I` it equals
/// [`sigma_modification`]. Symmetry and positive definiteness are the
/// caller's to ensure. Costs `O(n l²)`; allocates nothing.
///
/// # Panics
/// When `sigma` and `err` differ in length, `gamma` is not of length
/// `n·l²`, or `w`, `dw` are not of length `l·n`.
pub fn sigma_modification_matrix_gain(
    gamma: &[f64],
    sigma: &[f64],
    err: &[f64],
    h: &[f64],
    w: &[f64],
    dw: &mut [f64],
) {
    let (n, l) = (err.len(), h.len());
    assert_eq!(
        sigma.len(),
        n,
        "sigma_modification_matrix_gain: sigma.len() != err.len()"
    );
    assert_eq!(
        gamma.len(),
        n * l * l,
        "sigma_modification_matrix_gain: gamma.len() != err.len() * h.len()²"
    );
    assert_eq!(
        w.len(),
        l * n,
        "sigma_modification_matrix_gain: w.len() != h.len() * err.len()"
    );
    assert_eq!(
        dw.len(),
        w.len(),
        "sigma_modification_matrix_gain: dw.len() != w.len()"
    );
    for k in 0..n {
        let g = &gamma[k * l * l..(k + 1) * l * l];
        for a in 0..l {
            let row = &g[a * l..(a + 1) * l];
            let mut s = 0.0;
            for b in 0..l {
                s += row[b] * (err[k] * h[b] + sigma[k] * w[b * n + k]);
            }
            dw[a * n + k] = -s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computation() {
        // l = 2 nodes, n = 2 outputs
        let (gamma, sigma, err) = ([2.0, 10.0], [0.5, 0.1], [1.0, -3.0]);
        let h = [0.25, 0.5];
        let w = [1.0, 2.0, 3.0, 4.0];
        let mut dw = [0.0; 4];
        sigma_modification(&gamma, &sigma, &err, &h, &w, &mut dw);
        let want = [
            -2.0 * (1.0 * 0.25 + 0.5 * 1.0),
            -10.0 * (-3.0 * 0.25 + 0.1 * 2.0),
            -2.0 * (1.0 * 0.5 + 0.5 * 3.0),
            -10.0 * (-3.0 * 0.5 + 0.1 * 4.0),
        ];
        for i in 0..4 {
            assert!(
                (dw[i] - want[i]).abs() < 1e-14,
                "{i}: {} vs {}",
                dw[i],
                want[i]
            );
        }
    }

    #[test]
    fn matrix_gain_hand_computation_and_scalar_case() {
        let (sigma, err, h, w) = ([0.5, 0.1], [1.0, -3.0], [0.25, 0.5], [1.0, 2.0, 3.0, 4.0]);
        // Γ_0 = [[2, 1], [1, 3]], Γ_1 = 10 I
        let gamma = [2.0, 1.0, 1.0, 3.0, 10.0, 0.0, 0.0, 10.0];
        let mut dw = [0.0; 4];
        sigma_modification_matrix_gain(&gamma, &sigma, &err, &h, &w, &mut dw);
        // column 0: v = err₀ h + σ₀ W₀ = [0.25 + 0.5, 0.5 + 1.5] = [0.75, 2.0]
        assert!((dw[0] + (2.0 * 0.75 + 2.0)).abs() < 1e-14);
        assert!((dw[2] + (0.75 + 3.0 * 2.0)).abs() < 1e-14);
        let mut scalar = [0.0; 4];
        sigma_modification(&[2.0, 10.0], &sigma, &err, &h, &w, &mut scalar);
        assert!((dw[1] - scalar[1]).abs() < 1e-14 && (dw[3] - scalar[3]).abs() < 1e-14);
    }

    #[test]
    fn zero_outputs_is_a_no_op() {
        sigma_modification(&[], &[], &[], &[0.5, 0.5], &[], &mut []);
    }

    #[test]
    #[should_panic(expected = "w.len() != h.len() * err.len()")]
    fn wrong_weight_length_panics() {
        sigma_modification(&[1.0], &[1.0], &[1.0], &[1.0, 1.0], &[0.0], &mut [0.0]);
    }
}
