//! The adaptive laws: finite-difference checks of the gradients they are,
//! closed-form solutions, the invariants their projections keep.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use shri_core::rng::SplitMix64;
use shri_nn::*;

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn random_vec(rng: &mut SplitMix64, n: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..n).map(|_| rng.range(lo, hi)).collect()
}

/// Central-difference gradient of `f` at `x`.
fn fd_gradient(f: impl Fn(&[f64]) -> f64, x: &[f64]) -> Vec<f64> {
    let mut x = x.to_vec();
    (0..x.len())
        .map(|i| {
            let x0 = x[i];
            let step = 1e-6 * (1.0 + x0.abs());
            x[i] = x0 + step;
            let up = f(&x);
            x[i] = x0 - step;
            let down = f(&x);
            x[i] = x0;
            (up - down) / (2.0 * step)
        })
        .collect()
}

fn assert_close(got: &[f64], want: &[f64], tol: f64, what: &str) {
    assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol * (1.0 + w.abs()),
            "{what}[{i}]: {g} vs {w}"
        );
    }
}

/// `(Wᵀh)_k` for row-major `l × n` weights.
fn output(w: &[f64], h: &[f64], k: usize, n: usize) -> f64 {
    h.iter().enumerate().map(|(j, hj)| w[j * n + k] * hj).sum()
}

fn thesis_basis(rng: &mut SplitMix64, m: usize) -> (RbfNetwork, Vec<f64>) {
    let net = RbfNetwork::new(m, 10, &Layout::Diagonal { lo: -3.0, hi: 3.0 }, 2.0).unwrap();
    let z = random_vec(rng, m, -3.0, 3.0);
    let mut h = vec![0.0; 10];
    net.basis(&z, &mut h);
    (net, h)
}

// ---------------------------------------------------------------- σ-modification

#[test]
fn sigma_modification_is_the_gradient_of_its_cost() {
    let mut rng = SplitMix64::new(1);
    let (l, n) = (10, 3);
    let (_, h) = thesis_basis(&mut rng, 9);
    let gamma = random_vec(&mut rng, n, 1.0, 100.0);
    let sigma = random_vec(&mut rng, n, 0.01, 0.5);
    let err = random_vec(&mut rng, n, -1.0, 1.0);
    let w = random_vec(&mut rng, l * n, -2.0, 2.0);
    // J(W) = Σ_k err_k (Wᵀh)_k + ½ Σ_k σ_k ‖W_k‖²
    let cost = |w: &[f64]| -> f64 {
        (0..n)
            .map(|k| {
                err[k] * output(w, &h, k, n)
                    + 0.5 * sigma[k] * (0..l).map(|j| w[j * n + k].powi(2)).sum::<f64>()
            })
            .sum()
    };
    let grad = fd_gradient(cost, &w);
    let want: Vec<f64> = (0..l * n).map(|i| -gamma[i % n] * grad[i]).collect();
    let mut dw = vec![0.0; l * n];
    sigma_modification(&gamma, &sigma, &err, &h, &w, &mut dw);
    assert_close(&dw, &want, 1e-7, "dw");

    // matrix gain: dW_k = −Γ_k ∇_{W_k} J with Γ_k = A Aᵀ + I
    let mut gmat = vec![0.0; n * l * l];
    for k in 0..n {
        let a = random_vec(&mut rng, l * l, -1.0, 1.0);
        for r in 0..l {
            for c in 0..l {
                let aat: f64 = (0..l).map(|i| a[r * l + i] * a[c * l + i]).sum();
                gmat[k * l * l + r * l + c] = aat + if r == c { 1.0 } else { 0.0 };
            }
        }
    }
    let want: Vec<f64> = (0..l * n)
        .map(|i| {
            let (a, k) = (i / n, i % n);
            -(0..l)
                .map(|b| gmat[k * l * l + a * l + b] * grad[b * n + k])
                .sum::<f64>()
        })
        .collect();
    sigma_modification_matrix_gain(&gmat, &sigma, &err, &h, &w, &mut dw);
    assert_close(&dw, &want, 1e-7, "dw (matrix gain)");
}

#[test]
fn sigma_modification_with_zero_error_decays_exponentially() {
    // err = 0: Ŵ_k(t) = Ŵ_k(0) e^{−Γ_k σ_k t}; RK4, 2 s in 1 ms steps
    let (l, n) = (10, 3);
    let gamma = [100.0, 10.0, 1.0];
    let sigma = [0.05, 0.2, 0.5];
    let mut rng = SplitMix64::new(2);
    let (_, h) = thesis_basis(&mut rng, 15);
    let w0 = random_vec(&mut rng, l * n, -1.0, 1.0);
    let err = [0.0; 3];
    let mut w = w0.clone();
    let (dt, steps) = (1e-3, 2000);
    let mut k = [
        vec![0.0; l * n],
        vec![0.0; l * n],
        vec![0.0; l * n],
        vec![0.0; l * n],
    ];
    let mut tmp = vec![0.0; l * n];
    for _ in 0..steps {
        sigma_modification(&gamma, &sigma, &err, &h, &w, &mut k[0]);
        for (stage, c) in [(1, 0.5), (2, 0.5), (3, 1.0)] {
            for i in 0..l * n {
                tmp[i] = w[i] + c * dt * k[stage - 1][i];
            }
            let (_, rest) = k.split_at_mut(stage);
            sigma_modification(&gamma, &sigma, &err, &h, &tmp, &mut rest[0]);
        }
        for i in 0..l * n {
            w[i] += dt / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
        }
    }
    let t = dt * steps as f64;
    for i in 0..l * n {
        let want = w0[i] * (-gamma[i % n] * sigma[i % n] * t).exp();
        assert!(
            (w[i] - want).abs() <= 1e-10 * w0[i].abs(),
            "w[{i}] = {} vs {want}",
            w[i]
        );
    }
}

#[test]
fn chapter_sign_conventions_are_one_law() {
    // (3.21) ω̂̇ = Π(h z − σ ω̂) and (4.12) Ŵ̇ = Γ(h e_sᵀ − σŴ) are
    // sigma_modification with err = −z, −e_s.
    let mut rng = SplitMix64::new(3);
    let (_, h) = thesis_basis(&mut rng, 9);
    let (pi, sigma) = ([200.0, 200.0], [0.05, 0.05]);
    let z = [0.3, -0.7];
    let w = random_vec(&mut rng, 20, -1.0, 1.0);
    let mut dw = vec![0.0; 20];
    sigma_modification(&pi, &sigma, &[-z[0], -z[1]], &h, &w, &mut dw);
    for j in 0..10 {
        for i in 0..2 {
            let printed = pi[i] * (h[j] * z[i] - sigma[i] * w[j * 2 + i]);
            assert!((dw[j * 2 + i] - printed).abs() < 1e-12);
        }
    }
}

// ---------------------------------------------------------------- bound estimator

#[test]
fn bound_estimator_is_the_gradient_of_its_cost_and_stays_non_negative() {
    let mut rng = SplitMix64::new(4);
    let n = 3;
    let eta = random_vec(&mut rng, n, 0.05, 1.0);
    let sigma = random_vec(&mut rng, n, 0.01, 0.5);
    let err = random_vec(&mut rng, n, -2.0, 2.0);
    let d = random_vec(&mut rng, n, 0.0, 3.0);
    // J(D̂) = Σ −D̂_i e_i tanh(e_i/η_i) + ½ σ_i D̂_i²
    let cost = |d: &[f64]| -> f64 {
        (0..n)
            .map(|i| -d[i] * err[i] * (err[i] / eta[i]).tanh() + 0.5 * sigma[i] * d[i] * d[i])
            .sum()
    };
    let grad = fd_gradient(cost, &d);
    let want: Vec<f64> = grad.iter().map(|g| -g).collect();
    let mut dd = vec![0.0; n];
    bound_estimator(&eta, &sigma, &err, &d, &mut dd);
    assert_close(&dd, &want, 1e-7, "dd");

    // e tanh(e/η) ≥ 0: from D̂(0) = 0 the estimate never goes negative
    let mut d = vec![0.0; n];
    let dt = 1e-3;
    for step in 0..20_000 {
        let t = step as f64 * dt;
        let err: Vec<f64> = (0..n)
            .map(|i| (3.0 * t + i as f64).sin() * (-0.1 * t).exp())
            .collect();
        bound_estimator(&eta, &sigma, &err, &d, &mut dd);
        for i in 0..n {
            d[i] += dt * dd[i];
            assert!(d[i] >= 0.0, "D̂[{i}] = {} at t = {t}", d[i]);
        }
    }
}

// ---------------------------------------------------------------- assist-as-needed

#[test]
fn aan_law_is_the_gradient_of_its_cost() {
    let mut rng = SplitMix64::new(5);
    let (l, n) = (10, 2);
    let (_, h) = thesis_basis(&mut rng, 4);
    let gains = AanGains::new(10.0, 100.0, 0.02).unwrap();
    let s = random_vec(&mut rng, n, -1.0, 1.0);
    let e_norm = 0.7;
    let w = random_vec(&mut rng, l * n, -1.0, 1.0);
    let hh: f64 = h.iter().map(|x| x * x).sum();
    // J = −Σ s_k (Wᵀh)_k + (‖E‖/2ι) Σ (hᵀW_k)²/(hᵀh) + (σ/2)‖W‖²
    let cost = |w: &[f64]| -> f64 {
        let mut j = 0.5 * gains.sigma() * w.iter().map(|x| x * x).sum::<f64>();
        for k in 0..n {
            let y = output(w, &h, k, n);
            j += -s[k] * y + e_norm / (2.0 * gains.iota()) * y * y / hh;
        }
        j
    };
    let grad = fd_gradient(cost, &w);
    let want: Vec<f64> = grad.iter().map(|g| -gains.gamma() * g).collect();
    let mut dw = vec![0.0; l * n];
    assist_as_needed(&gains, e_norm, &s, &h, &w, &mut dw);
    assert_close(&dw, &want, 1e-7, "dw");
}

#[test]
fn aan_learning_signal_matches_e_transpose_p_gamma() {
    // EᵀPΓ with Γ = [0; −I] built explicitly, n = 2
    let mut rng = SplitMix64::new(6);
    let n = 2;
    let e_big = random_vec(&mut rng, 2 * n, -1.0, 1.0);
    let a = random_vec(&mut rng, 16, -1.0, 1.0);
    let p: Vec<f64> = (0..16)
        .map(|i| {
            let (r, c) = (i / 4, i % 4);
            (0..4).map(|k| a[r * 4 + k] * a[c * 4 + k]).sum::<f64>()
                + if r == c { 1.0 } else { 0.0 }
        })
        .collect();
    let mut gamma = [0.0; 8]; // 4 × 2
    gamma[2 * 2] = -1.0; // row 2, col 0
    gamma[3 * 2 + 1] = -1.0; // row 3, col 1
    let mut want = [0.0; 2];
    for k in 0..n {
        for i in 0..4 {
            for r in 0..4 {
                want[k] += e_big[i] * p[i * 4 + r] * gamma[r * 2 + k];
            }
        }
    }
    let mut s = [0.0; 2];
    aan_learning_signal(&e_big, &p, &mut s);
    assert_close(&s, &want, 1e-14, "s");
}

#[test]
fn aan_forgetting_damps_only_the_active_component() {
    // s = 0, σ = 0, fixed h: the component of each column along h decays as
    // e^{−γ‖E‖t/ι}; the orthogonal part is untouched (Ω keeps only the
    // component along h). The printed `+` sign would make it grow.
    let mut rng = SplitMix64::new(7);
    let (l, n) = (10, 2);
    let (_, h) = thesis_basis(&mut rng, 4);
    let gains = AanGains::new(10.0, 100.0, 0.0).unwrap();
    let e_norm = 2.0;
    let w0 = random_vec(&mut rng, l * n, -1.0, 1.0);
    let mut par0 = vec![0.0; l * n];
    basis_projection(&h, &w0, &mut par0);
    let mut w = w0.clone();
    let mut dw = vec![0.0; l * n];
    let (dt, steps) = (1e-3, 5000);
    let mut energy = f64::INFINITY;
    for _ in 0..steps {
        assist_as_needed(&gains, e_norm, &[0.0; 2], &h, &w, &mut dw);
        // d/dt ½‖ω̂‖² = −γ(‖E‖/ι)‖Ωω̂‖² ≤ 0
        let rate: f64 = w.iter().zip(&dw).map(|(a, b)| a * b).sum();
        assert!(rate <= 1e-15);
        // midpoint step: the law is linear and constant here
        let half: Vec<f64> = w.iter().zip(&dw).map(|(a, b)| a + 0.5 * dt * b).collect();
        assist_as_needed(&gains, e_norm, &[0.0; 2], &h, &half, &mut dw);
        for i in 0..l * n {
            w[i] += dt * dw[i];
        }
        let e: f64 = w.iter().map(|x| x * x).sum();
        assert!(e <= energy + 1e-15);
        energy = e;
    }
    let t = dt * steps as f64;
    let decay = (-gains.gamma() * e_norm / gains.iota() * t).exp();
    let mut par = vec![0.0; l * n];
    basis_projection(&h, &w, &mut par);
    for i in 0..l * n {
        assert!((par[i] - par0[i] * decay).abs() < 1e-6, "parallel[{i}]");
        let (perp, perp0) = (w[i] - par[i], w0[i] - par0[i]);
        assert!((perp - perp0).abs() < 1e-12, "orthogonal[{i}]");
    }
}

#[test]
fn aan_sigma_modification_keeps_the_weights_bounded() {
    // ERRATA ch. 6 after (6.20): with σ > 0 and ‖h‖‖s‖ ≤ c,
    // ‖ω̂‖_F ≤ max(‖ω̂(0)‖_F, c/σ), whatever h(t) and s(t) do.
    let mut rng = SplitMix64::new(8);
    let net = RbfNetwork::new(4, 30, &Layout::Diagonal { lo: -1.5, hi: 1.5 }, 1.0).unwrap();
    let (l, n) = (30, 2);
    let gains = AanGains::new(10.0, 100.0, 0.1).unwrap();
    let s_max = 1.0;
    let mut w = vec![0.0; l * n];
    let (mut h, mut dw) = (vec![0.0; l], vec![0.0; l * n]);
    let dt = 1e-4;
    let (mut peak, mut c): (f64, f64) = (0.0, 0.0);
    for step in 0..200_000 {
        let t = step as f64 * dt;
        // adversarial: an input that dwells, and a signal that always pushes
        // the weights of the active nodes the same way
        let z = [(0.3 * t).sin(), (0.2 * t).cos(), 0.5, -0.5];
        net.basis(&z, &mut h);
        let s = [s_max, -s_max * rng.uniform()];
        c = c.max(norm(&h) * norm(&s));
        assist_as_needed(&gains, 0.01, &s, &h, &w, &mut dw);
        for i in 0..l * n {
            w[i] += dt * dw[i];
        }
        peak = peak.max(norm(&w));
    }
    let bound = c / gains.sigma();
    assert!(
        peak <= bound * (1.0 + 1e-3),
        "‖ω̂‖ peaked at {peak} > {bound}"
    );
    // and it did get pushed: the bound is not vacuous here
    assert!(peak > 0.5 * bound, "peak {peak}, bound {bound}");
}

// ---------------------------------------------------------------- impedance

/// §4.4: Z₂ ∈ ℝ¹⁰ (n = 2), 20 nodes evenly in [−1.5, 1.5], ψ = 10.
fn impedance_network() -> RbfNetwork {
    RbfNetwork::new(10, 20, &Layout::Diagonal { lo: -1.5, hi: 1.5 }, 10.0).unwrap()
}

#[test]
fn impedance_backprop_is_the_gradient_of_xi_with_k_frozen() {
    let net = impedance_network();
    let mut rng = SplitMix64::new(9);
    let (l, n) = (20, 2);
    let gains = ImpedanceGains::new(vec![0.45, 0.3], 1.0, 5.0, 0.1).unwrap();
    let z = random_vec(&mut rng, 10, -1.0, 1.0);
    let mut h = vec![0.0; l];
    net.basis(&z, &mut h);
    let w = vec![2.0; l * n]; // Ŵ₂(0) = 2 (§4.4): B̂ well above B_min
    let (f_h, e2, xb_dot) = ([3.0, -1.5], [0.02, -0.05], [0.4, 0.7]);
    let (mut b0, mut k0) = ([0.0; 2], [0.0; 2]);
    impedance_estimate(&gains, &w, &h, &mut b0, &mut k0);
    assert!(b0.iter().all(|b| *b > gains.b_min()));
    // Ξ_i(W) = ½r₁ f_H(B)² + ½r₂ e₂(B)², linearised through (4.2) at B⁰:
    // f_H(B) = f_H⁰ + (B − B⁰) ẋ_b, e₂(B) = e₂⁰ − (B − B⁰) ẋ_b/K⁰
    let xi = |w: &[f64]| -> f64 {
        (0..n)
            .map(|i| {
                let db = output(w, &h, i, n) - b0[i];
                let f = f_h[i] + db * xb_dot[i];
                let e = e2[i] - db * xb_dot[i] / k0[i];
                0.5 * gains.r1() * f * f + 0.5 * gains.r2() * e * e
            })
            .sum()
    };
    let grad = fd_gradient(xi, &w);
    let want: Vec<f64> = (0..l * n).map(|i| -gains.eta()[i % n] * grad[i]).collect();
    let mut dw = vec![0.0; l * n];
    impedance_backprop(&gains, &f_h, &e2, &xb_dot, &h, &w, &mut dw);
    assert_close(&dw, &want, 1e-7, "dw");
}

/// A gradient that always pushes B̂ down: ẋ_b f_H > 0 and e₂ ẋ_b < 0.
fn adversarial(push: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
    ([push, -push], [-0.1 * push, 0.1 * push], [push, -push])
}

#[test]
fn impedance_projection_holds_the_floor_under_an_adversarial_gradient() {
    // Fixed basis, hard push down: the raw Ŵᵀh reaches the floor, overshoots
    // it by at most the one Euler step that crossed it, and from then on the
    // weights are frozen (no wind-up) while the estimate stays at B_min.
    let net = impedance_network();
    let (l, n) = (20, 2);
    let b_min = 0.5;
    let gains = ImpedanceGains::new(vec![0.45, 0.45], 1.0, 5.0, b_min).unwrap();
    let mut h = vec![0.0; l];
    net.basis(
        &[0.3, -0.2, 0.1, 0.0, 0.5, -0.5, 1.0, -1.0, 0.2, 0.4],
        &mut h,
    );
    let hh: f64 = h.iter().map(|x| x * x).sum();
    let mut rng = SplitMix64::new(10);
    let mut w = vec![2.0; l * n];
    let mut dw = vec![0.0; l * n];
    let (mut b, mut k) = ([0.0; 2], [0.0; 2]);
    let dt = 1e-3;
    let mut reached = [false; 2];
    for step in 0..20_000 {
        impedance_estimate(&gains, &w, &h, &mut b, &mut k);
        let push = 1.0 + 9.0 * rng.uniform();
        let (f_h, e2, xb_dot) = adversarial(push);
        impedance_backprop(&gains, &f_h, &e2, &xb_dot, &h, &w, &mut dw);
        for i in 0..n {
            assert!(b[i] >= b_min && k[i] >= 0.25 * b_min * b_min, "step {step}");
            let raw = output(&w, &h, i, n);
            let g = xb_dot[i] * (gains.r1() * f_h[i] - gains.r2() * e2[i] / k[i]);
            assert!(g > 0.0, "the push must be adversarial");
            if raw <= b_min {
                reached[i] = true;
                // at or below the floor and pushed down: no motion at all
                assert!((0..l).all(|j| dw[j * n + i] == 0.0), "step {step}");
            } else {
                // above it: the step lowers raw by exactly η g ‖h‖² dt
                let drop = -dt * (0..l).map(|j| dw[j * n + i] * h[j]).sum::<f64>();
                let want = gains.eta()[i] * g * hh * dt;
                assert!((drop - want).abs() <= 1e-12 * want);
                // so it lands at most one step below the floor
                assert!(raw - drop >= b_min - want * (1.0 + 1e-12));
            }
        }
        for i in 0..l * n {
            w[i] += dt * dw[i];
        }
    }
    assert_eq!(reached, [true, true], "the floor was never reached");
}

#[test]
fn impedance_estimate_floor_holds_while_the_basis_moves() {
    // Z₂ wanders, the gradient always pushes B̂ down. The estimate never goes
    // below B_min, K̂ never below B_min²/4, and the weights stop instead of
    // winding down like the unprojected law's.
    let net = impedance_network();
    let (l, n) = (20, 2);
    let b_min = 0.5;
    let gains = ImpedanceGains::new(vec![0.45, 0.45], 1.0, 5.0, b_min).unwrap();
    let mut rng = SplitMix64::new(11);
    let mut w = vec![2.0; l * n];
    let mut free = w.clone(); // the same law, never blocked
    let (mut h, mut dw, mut dfree) = (vec![0.0; l], vec![0.0; l * n], vec![0.0; l * n]);
    let (mut b, mut k) = ([0.0; 2], [0.0; 2]);
    let dt = 1e-3;
    for step in 0..50_000 {
        let t = step as f64 * dt;
        let z: Vec<f64> = (0..10).map(|d| 1.5 * (0.5 * t + d as f64).sin()).collect();
        net.basis(&z, &mut h);
        impedance_estimate(&gains, &w, &h, &mut b, &mut k);
        for i in 0..n {
            assert!(b[i] >= b_min, "B̂[{i}] = {} at t = {t}", b[i]);
            assert!(k[i] >= 0.25 * b_min * b_min);
        }
        let (f_h, e2, xb_dot) = adversarial(1.0 + 9.0 * rng.uniform());
        impedance_backprop(&gains, &f_h, &e2, &xb_dot, &h, &w, &mut dw);
        // unprojected: the (4.29) rate at the floored estimate, never blocked
        impedance_estimate(&gains, &free, &h, &mut b, &mut k);
        for i in 0..n {
            let g = xb_dot[i] * (gains.r1() * f_h[i] - gains.r2() * e2[i] / k[i]);
            for j in 0..l {
                dfree[j * n + i] = -gains.eta()[i] * g * h[j];
            }
        }
        for i in 0..l * n {
            w[i] += dt * dw[i];
            free[i] += dt * dfree[i];
        }
    }
    let w_min = w.iter().copied().fold(f64::INFINITY, f64::min);
    let free_min = free.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        free_min < -1e3,
        "the unprojected law should wind down: {free_min}"
    );
    assert!(w_min > -1.0, "projected weights wound down to {w_min}");
}
