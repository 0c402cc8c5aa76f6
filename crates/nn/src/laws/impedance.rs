//! The outer loop of chapter 4 (§4.3.3): the damping of the robot's target
//! impedance (4.2), `M_r ẍ_b + B_r ẋ_b + K_r x_b = f_H`, learned by an RBF
//! network and adapted by backpropagation to make the interaction force
//! `f_H` and the trajectory-following error `e₂ = x_b` small.
//!
//! Per task-space component `i` (Alg. 4.1):
//!
//! ```text
//! B̂_{r,i} = Ŵ_{2i}ᵀ h₂                                   (4.26)
//! λ_{2,i} = B̂_{r,i}/2,  K̂_{r,i} = λ_{2,i}² = B̂_{r,i}²/4,  M_{r,i} = 1    (4.25)
//! Ξ_i = ½ r₁ f_{H,i}² + ½ r₂ e_{2,i}²                      (4.27)
//! Ŵ̇_{2i} = −η_i ∂Ξ_i/∂Ŵ_{2i}                               (4.28)
//!        = −η_i ẋ_{b,i} (r₁ f_{H,i} − r₂ e_{2,i}/K̂_{r,i}) h₂   (4.29)
//! ```
//!
//! and (4.30) is that rate integrated — here the controller keeps `Ŵ₂` in
//! its state `ξ`. The partial derivatives of (4.29) come from (4.2):
//! `∂f_H/∂B_r = ẋ_b` (holding `x_b`, `ẍ_b`) and `∂e₂/∂B_r = −ẋ_b/K_r`
//! (holding `f_H`, `ẍ_b`), with `∂B_r/∂Ŵ₂ = h₂`. The thesis holds `K_r` fixed
//! in the chain rule although `K̂_r = B̂_r²/4` moves with `B̂_r`; this crate
//! implements (4.29) as printed (that is the law the thesis analyses and
//! simulates), and its finite-difference test freezes `K̂_r` the same way.
//!
//! ERRATA ch. 4: (4.29)–(4.30) divide by `K̂_r = B̂²/4`, and nothing keeps
//! `B̂ > 0` (a non-positive damping also makes (4.24) non-Hurwitz). So:
//!
//! * the estimate is projected, `B̂_{r,i} = max(Ŵ_{2i}ᵀh₂, B_min)` with
//!   `B_min > 0`, hence `K̂_{r,i} ≥ B_min²/4 > 0` and the reference model
//!   stays a critically damped, stable one;
//! * the weight rate is projected onto the constraint `Ŵ_{2i}ᵀh₂ ≥ B_min`
//!   (the standard parameter projection, e.g. Ioannou & Sun 1996 §8.5): when
//!   the raw `Ŵ_{2i}ᵀh₂ ≤ B_min` and the rate would lower it further, the
//!   rate's component along the constraint normal `h₂` is removed. The
//!   gradient (4.29) is itself parallel to `h₂`, so the projected rate is 0:
//!   the weights do not wind up while the estimate sits at its floor, and
//!   they move again as soon as the gradient points back up.
//!
//! The first item is what guarantees the bound (the basis `h₂(Z₂(t))`
//! changes with time, so the raw `Ŵᵀh₂` can dip below `B_min` even with a
//! frozen `Ŵ`); the second keeps the weights from drifting away.
//!
//! With one network shared by all components (the thesis: one `Z₂`, one
//! `h₂`), `w` is row-major `l × n`, column `i` = `Ŵ_{2i}`; with a separate
//! network per component, call the functions once per component with
//! one-output gains.

use crate::Error;

/// Gains of the impedance backpropagation (4.27)–(4.29) and the damping floor
/// `B_min` of the projection (ERRATA ch. 4). §4.4: `r₁ = 1`, `r₂ = 5`,
/// `η_i = 0.45`.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpedanceGains {
    eta: Vec<f64>,
    r1: f64,
    r2: f64,
    b_min: f64,
}

impl ImpedanceGains {
    /// Validated gains: one learning rate `η_i > 0` per task-space component
    /// (the thesis says `η ∈ (0, 1)`; any positive rate is accepted), the
    /// cost weights `r₁, r₂ ≥ 0` of (4.27) and the damping floor
    /// `B_min > 0` (N·s/m for a translational component, with `M_r = 1`).
    ///
    /// # Errors
    /// [`Error::Zero`] when `eta` is empty; [`Error::Gain`] naming `eta[i]`
    /// unless finite and `> 0`, `r1` or `r2` unless finite and `≥ 0`, `b_min`
    /// unless finite and `> 0`.
    pub fn new(eta: Vec<f64>, r1: f64, r2: f64, b_min: f64) -> Result<Self, Error> {
        if eta.is_empty() {
            return Err(Error::Zero { what: "eta.len()" });
        }
        if let Some(i) = eta.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(Error::Gain {
                name: "eta",
                index: Some(i),
                value: eta[i],
                requirement: "finite and > 0",
            });
        }
        for (name, value) in [("r1", r1), ("r2", r2)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::Gain {
                    name,
                    index: None,
                    value,
                    requirement: "finite and >= 0",
                });
            }
        }
        if !(b_min.is_finite() && b_min > 0.0) {
            return Err(Error::Gain {
                name: "b_min",
                index: None,
                value: b_min,
                requirement: "finite and > 0",
            });
        }
        Ok(Self { eta, r1, r2, b_min })
    }

    /// Number of task-space components `n` (the length of `η`).
    pub fn n_outputs(&self) -> usize {
        self.eta.len()
    }

    /// Learning rates `η_i` of (4.28).
    pub fn eta(&self) -> &[f64] {
        &self.eta
    }

    /// Weight `r₁` of the interaction force in (4.27).
    pub fn r1(&self) -> f64 {
        self.r1
    }

    /// Weight `r₂` of the trajectory-following error in (4.27).
    pub fn r2(&self) -> f64 {
        self.r2
    }

    /// Damping floor `B_min > 0` of the projection (ERRATA ch. 4).
    pub fn b_min(&self) -> f64 {
        self.b_min
    }
}

/// `max(raw, B_min)`, NaN-preserving.
#[inline]
fn floor(raw: f64, b_min: f64) -> f64 {
    if raw < b_min { b_min } else { raw }
}

/// `Σ_j w[j·n + i] h_j`.
#[inline]
fn raw_damping(w: &[f64], h: &[f64], n: usize, i: usize) -> f64 {
    h.iter().enumerate().map(|(j, hj)| w[j * n + i] * hj).sum()
}

/// The impedance estimates of Alg. 4.1 with the projection of ERRATA ch. 4:
///
/// ```text
/// b_hat[i] = max(Σ_j w[j·n + i] h_j, B_min)       (4.26), projected
/// k_hat[i] = (b_hat[i]/2)² = b_hat[i]²/4           (4.25): λ₂ = B̂/2, K̂ = λ₂², M_r = 1
/// ```
///
/// `w = Ŵ₂` row-major `l × n`, `h = h₂(Z₂)`. `b_hat ≥ B_min` and
/// `k_hat ≥ B_min²/4` always (a NaN weight or basis gives NaN). Allocates
/// nothing.
///
/// # Panics
/// When `w.len() != h.len() · n`, or `b_hat`, `k_hat` are not of length `n`
/// (`n = gains.n_outputs()`).
pub fn impedance_estimate(
    gains: &ImpedanceGains,
    w: &[f64],
    h: &[f64],
    b_hat: &mut [f64],
    k_hat: &mut [f64],
) {
    let n = gains.n_outputs();
    assert_eq!(
        w.len(),
        h.len() * n,
        "impedance_estimate: w.len() != h.len() * n_outputs"
    );
    assert_eq!(
        b_hat.len(),
        n,
        "impedance_estimate: b_hat.len() != n_outputs"
    );
    assert_eq!(
        k_hat.len(),
        n,
        "impedance_estimate: k_hat.len() != n_outputs"
    );
    for i in 0..n {
        let b = floor(raw_damping(w, h, n, i), gains.b_min);
        b_hat[i] = b;
        k_hat[i] = 0.25 * b * b;
    }
}

/// The backpropagation weight rate (4.28)–(4.29) of the chapter-4 outer
/// loop, with the projection of ERRATA ch. 4:
///
/// ```text
/// g_i = ẋ_{b,i} (r₁ f_{H,i} − r₂ e_{2,i} / K̂_{r,i}),  K̂_{r,i} = B̂_{r,i}²/4
/// dw[j·n + i] = 0                 if Σ_j w[j·n+i] h_j ≤ B_min and g_i > 0
///             = −η_i g_i h_j      otherwise
/// ```
///
/// with `B̂_{r,i}` as in [`impedance_estimate`] (so the division is by at
/// least `B_min²/4`). `f_h = f_H` (N), `e2 = e₂ = x_b = x_m − x_d` (m),
/// `xb_dot = ẋ_b` (m/s), each of length `n`; `h = h₂(Z₂)`; `w = Ŵ₂`, `dw`
/// row-major `l × n`. Allocates nothing.
///
/// # Panics
/// When `f_h`, `e2`, `xb_dot` are not of length `n = gains.n_outputs()`, or
/// `w`, `dw` not of length `h.len() · n`.
pub fn impedance_backprop(
    gains: &ImpedanceGains,
    f_h: &[f64],
    e2: &[f64],
    xb_dot: &[f64],
    h: &[f64],
    w: &[f64],
    dw: &mut [f64],
) {
    let n = gains.n_outputs();
    assert_eq!(f_h.len(), n, "impedance_backprop: f_h.len() != n_outputs");
    assert_eq!(e2.len(), n, "impedance_backprop: e2.len() != n_outputs");
    assert_eq!(
        xb_dot.len(),
        n,
        "impedance_backprop: xb_dot.len() != n_outputs"
    );
    assert_eq!(
        w.len(),
        h.len() * n,
        "impedance_backprop: w.len() != h.len() * n_outputs"
    );
    assert_eq!(dw.len(), w.len(), "impedance_backprop: dw.len() != w.len()");
    let ImpedanceGains { eta, r1, r2, b_min } = gains;
    for i in 0..n {
        let raw = raw_damping(w, h, n, i);
        let b = floor(raw, *b_min);
        let k = 0.25 * b * b;
        let g = xb_dot[i] * (r1 * f_h[i] - r2 * e2[i] / k);
        // hᵀŴ̇_i = −η g ‖h‖²: g > 0 lowers B̂; stop it at the floor
        let blocked = raw <= *b_min && g > 0.0;
        let rate = if blocked { 0.0 } else { -eta[i] * g };
        for (j, hj) in h.iter().enumerate() {
            dw[j * n + i] = rate * hj;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_are_validated() {
        assert!(ImpedanceGains::new(vec![0.45, 0.45], 1.0, 5.0, 0.1).is_ok());
        assert_eq!(
            ImpedanceGains::new(vec![], 1.0, 5.0, 0.1),
            Err(Error::Zero { what: "eta.len()" })
        );
        for (eta, r1, r2, b_min, name, index) in [
            (vec![0.45, 0.0], 1.0, 5.0, 0.1, "eta", Some(1)),
            (vec![0.45], -1.0, 5.0, 0.1, "r1", None),
            (vec![0.45], 1.0, f64::NAN, 0.1, "r2", None),
            (vec![0.45], 1.0, 5.0, 0.0, "b_min", None),
        ] {
            match ImpedanceGains::new(eta, r1, r2, b_min) {
                Err(Error::Gain {
                    name: got,
                    index: got_index,
                    ..
                }) => assert_eq!((got, got_index), (name, index)),
                other => panic!("{name}: {other:?}"),
            }
        }
    }

    #[test]
    fn estimate_hand_computation_and_floor() {
        let g = ImpedanceGains::new(vec![0.45, 0.45], 1.0, 5.0, 0.5).unwrap();
        // l = 2, n = 2; column 0 raw = 2·0.5 + 4·0.25 = 2, column 1 raw = −1·0.5 + 0 = −0.5
        let (w, h) = ([2.0, -1.0, 4.0, 0.0], [0.5, 0.25]);
        let (mut b, mut k) = ([0.0; 2], [0.0; 2]);
        impedance_estimate(&g, &w, &h, &mut b, &mut k);
        assert_eq!(b, [2.0, 0.5]);
        assert_eq!(k, [1.0, 0.0625]);
    }

    #[test]
    fn backprop_hand_computation() {
        // l = 2, n = 1; raw B = 2·0.5 + 4·0.25 = 2 → K = 1
        let g = ImpedanceGains::new(vec![0.45], 1.0, 5.0, 0.1).unwrap();
        let (w, h) = ([2.0, 4.0], [0.5, 0.25]);
        let mut dw = [0.0; 2];
        impedance_backprop(&g, &[3.0], &[0.2], &[-0.5], &h, &w, &mut dw);
        // (4.29): −η r₁ f ẋ_b h + η r₂ e₂ (ẋ_b/K) h
        for j in 0..2 {
            let want = -0.45 * 1.0 * 3.0 * -0.5 * h[j] + 0.45 * 5.0 * 0.2 * (-0.5 / 1.0) * h[j];
            assert!((dw[j] - want).abs() < 1e-15, "{j}: {} vs {want}", dw[j]);
        }
    }

    #[test]
    fn backprop_stops_at_the_floor_only_when_pushing_down() {
        let g = ImpedanceGains::new(vec![1.0], 1.0, 0.0, 1.0).unwrap();
        let (w, h) = ([1.0, 1.0], [0.5, 0.5]); // raw B = 1 = B_min
        let mut dw = [9.0; 2];
        // g = ẋ_b r₁ f_H = 1 > 0: would lower B̂
        impedance_backprop(&g, &[1.0], &[0.0], &[1.0], &h, &w, &mut dw);
        assert_eq!(dw, [0.0, 0.0]);
        // g < 0: raises B̂, passes through
        impedance_backprop(&g, &[-1.0], &[0.0], &[1.0], &h, &w, &mut dw);
        assert_eq!(dw, [0.5, 0.5]);
    }
}
