//! The chapter-4 controller: inner loop (4.10)/(4.20) with the NN (4.11),
//! (4.12), the reference model (4.2) integrated in the controller's state,
//! and the impedance law (Algorithm 4.1 or fixed).

use shri_core::{
    ControlError, Controller, Reference, StepMemo, check_finite_output, check_step_inputs,
};
use shri_nn::{RbfNetwork, sigma_modification};

use crate::config::{ImpedanceConfig, ImpedanceLaw};
use crate::error::Error;
use crate::outer::ImpedanceAdaptation;

/// The impedance law inside the controller.
#[derive(Debug, Clone)]
enum Law {
    Adaptive(Box<ImpedanceAdaptation>),
    Fixed { b: Vec<f64>, k: Vec<f64> },
}

/// Every intermediate signal of the last evaluation, per task coordinate
/// (read them after [`Controller::output`] for traces and checks).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ImpedanceSignals {
    /// Model-following error `e₁ = x_m − x` (m).
    pub e1: Vec<f64>,
    /// `ė₁ = ẋ_m − ẋ` (m/s).
    pub e1_dot: Vec<f64>,
    /// Trajectory-following error `e₂ = x_b = x_m − x_d` (m).
    pub e2: Vec<f64>,
    /// `e_s = ė₁ + K₁e₁` (m/s).
    pub es: Vec<f64>,
    /// Reference trajectory `x_m = x_d + x_b` (m).
    pub xm: Vec<f64>,
    /// `ẋ_m` (m/s).
    pub xm_dot: Vec<f64>,
    /// `ẍ_b = f_H − B̂ẋ_b − K̂x_b` of (4.2), `M_r = 1` (m/s²).
    pub xb_ddot: Vec<f64>,
    /// `ẋ_r = ẋ_m + K₁e₁` (m/s).
    pub xr_dot: Vec<f64>,
    /// `ẍ_r = ẍ_m + K₁ė₁` (m/s²).
    pub xr_ddot: Vec<f64>,
    /// Damping `B̂_r` (N·s/m).
    pub b: Vec<f64>,
    /// Stiffness `K̂_r` (N/m).
    pub k: Vec<f64>,
    /// The NN's estimate `Ŵ₁ᵀh₁` of `Mẍ_r + Cẋ_r + G` (4.11) (N).
    pub f_hat: Vec<f64>,
    /// The error term of the control: `e₁` (4.10) or `e₁/(κ_e² − ‖e₁‖²)`
    /// (4.20).
    pub error_term: Vec<f64>,
    /// The command `τ` (task force, N).
    pub tau: Vec<f64>,
    /// `‖e₁‖` (m).
    pub e1_norm: f64,
    /// `‖Ŵ₁‖_F`.
    pub w1_norm: f64,
}

impl ImpedanceSignals {
    fn new(n: usize) -> Self {
        let v = || vec![0.0; n];
        Self {
            e1: v(),
            e1_dot: v(),
            e2: v(),
            es: v(),
            xm: v(),
            xm_dot: v(),
            xb_ddot: v(),
            xr_dot: v(),
            xr_ddot: v(),
            b: v(),
            k: v(),
            f_hat: v(),
            error_term: v(),
            tau: v(),
            e1_norm: 0.0,
            w1_norm: 0.0,
        }
    }
}

/// The neural adaptive impedance controller of chapter 4 (Theorems 4.1,
/// 4.2 and Algorithm 4.1), model-free: it needs neither `M`, `C`, `G` nor
/// the human's impedance.
///
/// Task space, `n` coordinates; the plant is (4.1) corrected (ERRATA ch. 4),
/// e.g. `shri_plant::TaskSpaceArm` with a human limb attached.
///
/// * **Measurement** `y = [x; ẋ; f_H]` (m, m/s, N: the force sensor's
///   reading of the human's force).
/// * **Reference** `r`: `x_d`, `ẋ_d`, `ẍ_d` (the human's intended motion).
/// * **State** `ξ = [Ŵ₁ (l₁×n); x_b (n); ẋ_b (n); Ŵ₂ (l₂×n, adaptive only)]`:
///   the inner NN's weights, the reference model (4.2) `ẍ_b + B̂ẋ_b + K̂x_b
///   = f_H` (`M_r = 1`), and the outer NN's weights.
/// * **Command** `τ` (task force, N), (4.20) with a barrier or (4.10):
///
/// ```text
/// e₁ = x_m − x,  x_m = x_d + x_b,  e₂ = x_b,  e_s = ė₁ + K₁e₁
/// ẋ_r = ẋ_m + K₁e₁,  ẍ_r = ẍ_d + ẍ_b + K₁ė₁
/// Z₁ = [e₁, e₂, ė₁, ẋ_r, ẍ_r, e_s]
/// τ  = −f_H + Ŵ₁ᵀh₁(Z₁) + K_s e_s + e₁/(κ_e² − ‖e₁‖²)      (4.20)
///      (the last term is e₁ in (4.10))
/// Ŵ̇₁ = Γ(h₁e_sᵀ − σŴ₁)                                      (4.12)
/// ```
///
/// With a barrier, `‖e₁‖ ≥ κ_e` is outside the set where (4.20) is defined:
/// `output` returns [`ControlError::Infeasible`] (Theorem 4.2 says it cannot
/// happen in continuous time from `‖e₁(0)‖ < κ_e`;
/// [`initial_state`](Self::initial_state) refuses a start outside).
/// Nothing on the control path allocates.
#[derive(Debug, Clone)]
pub struct ImpedanceController {
    cfg: ImpedanceConfig,
    n: usize,
    net1: RbfNetwork,
    law: Law,
    z1: Vec<f64>,
    z2: Vec<f64>,
    h1: Vec<f64>,
    neg_es: Vec<f64>,
    s: ImpedanceSignals,
    memo: StepMemo,
}

impl ImpedanceController {
    /// Validates the configuration and builds the networks.
    ///
    /// # Errors
    /// [`Error::Config`] / [`Error::Network`] naming the field.
    pub fn new(cfg: ImpedanceConfig) -> Result<Self, Error> {
        cfg.validate()?;
        let n = cfg.n_task();
        let net1 = crate::config::build_network(&cfg.inner.network, "inner.network", 6 * n)?;
        let law = match &cfg.impedance {
            ImpedanceLaw::Adaptive(o) => Law::Adaptive(Box::new(ImpedanceAdaptation::new(o)?)),
            ImpedanceLaw::Fixed { b, k } => Law::Fixed {
                b: b.clone(),
                k: k.clone(),
            },
        };
        let l1 = net1.n_nodes();
        let n_xi = l1 * n
            + 2 * n
            + match &law {
                Law::Adaptive(a) => a.n_weights(),
                Law::Fixed { .. } => 0,
            };
        let memo = StepMemo::new(n_xi, 3 * n, n);
        Ok(Self {
            memo,
            cfg,
            n,
            net1,
            law,
            z1: vec![0.0; 6 * n],
            z2: vec![0.0; 5 * n],
            h1: vec![0.0; l1],
            neg_es: vec![0.0; n],
            s: ImpedanceSignals::new(n),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &ImpedanceConfig {
        &self.cfg
    }

    /// Task coordinates `n`.
    pub fn n_task(&self) -> usize {
        self.n
    }

    /// The signals of the last evaluation.
    pub fn signals(&self) -> &ImpedanceSignals {
        &self.s
    }

    /// Offsets into `ξ`: `(Ŵ₁, x_b, ẋ_b, Ŵ₂)` start indices; `Ŵ₂` runs to
    /// the end (empty for a fixed impedance).
    pub fn state_layout(&self) -> (usize, usize, usize, usize) {
        let w1 = self.net1.n_nodes() * self.n;
        (0, w1, w1 + self.n, w1 + 2 * self.n)
    }

    /// `ξ(0)` for the reference model starting at `x_b(0)`, `ẋ_b(0)`, after
    /// checking that the start `y0 = [x(0); ẋ(0); f_H(0)]`, `x_d(0) = r0.pos`
    /// is inside the barrier: `‖e₁(0)‖ = ‖x_d(0) + x_b(0) − x(0)‖ < κ_e`.
    ///
    /// # Errors
    /// [`Error::Input`] for sizes or non-finite values, [`Error::Infeasible`]
    /// for a start on or outside the barrier.
    pub fn initial_state(
        &self,
        y0: &[f64],
        r0: &Reference,
        xb0: &[f64],
        xb_dot0: &[f64],
    ) -> Result<Vec<f64>, Error> {
        let n = self.n;
        for (what, v, len) in [
            ("y0", y0, 3 * n),
            ("r0.pos", &r0.pos[..], n),
            ("x_b0", xb0, n),
            ("xb_dot0", xb_dot0, n),
        ] {
            if v.len() != len {
                return Err(Error::Input {
                    what,
                    reason: format!("length {}, expected {len}", v.len()),
                });
            }
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(Error::Input {
                    what,
                    reason: format!("entry {i} = {} is not finite", v[i]),
                });
            }
        }
        if let Some(kappa_e) = self.cfg.inner.kappa_e {
            let e1_norm = (0..n)
                .map(|i| (r0.pos[i] + xb0[i] - y0[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            if e1_norm >= kappa_e {
                return Err(Error::Infeasible { e1_norm, kappa_e });
            }
        }
        let mut xi = vec![self.cfg.inner.w0; self.net1.n_nodes() * n];
        xi.extend_from_slice(xb0);
        xi.extend_from_slice(xb_dot0);
        if let Law::Adaptive(a) = &self.law {
            xi.extend(a.initial_weights());
        }
        Ok(xi)
    }

    fn check(&self, t: f64, xi: &[f64], y: &[f64], r: &Reference) -> Result<(), ControlError> {
        check_step_inputs(t, (xi, self.n_states()), (y, 3 * self.n), (r, self.n), true)
    }

    /// Evaluates every signal of the law at `(t, ξ, y, r)` into `self.s`
    /// (or reuses the last evaluation at the same arguments).
    fn evaluate(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
    ) -> Result<(), ControlError> {
        if self.memo.hit(t, xi, y, r) {
            return Ok(());
        }
        self.memo.invalidate();
        self.evaluate_fresh(t, xi, y, r)?;
        self.memo.store(t, xi, y, r);
        Ok(())
    }

    fn evaluate_fresh(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
    ) -> Result<(), ControlError> {
        self.check(t, xi, y, r)?;
        let n = self.n;
        let (_, o_xb, o_xbd, o_w2) = self.state_layout();
        let w1 = &xi[..o_xb];
        let xb = &xi[o_xb..o_xbd];
        let xbd = &xi[o_xbd..o_w2];
        let w2 = &xi[o_w2..];
        let (x, rest) = y.split_at(n);
        let (xd, fh) = rest.split_at(n);
        let k1 = &self.cfg.inner.k1;
        let s = &mut self.s;
        for i in 0..n {
            s.xm[i] = r.pos[i] + xb[i];
            s.xm_dot[i] = r.vel[i] + xbd[i];
            s.e1[i] = s.xm[i] - x[i];
            s.e1_dot[i] = s.xm_dot[i] - xd[i];
            s.e2[i] = xb[i];
            s.es[i] = s.e1_dot[i] + k1[i] * s.e1[i];
        }
        match &mut self.law {
            Law::Adaptive(a) => {
                let z2 = &mut self.z2;
                z2[..n].copy_from_slice(&s.e1);
                z2[n..2 * n].copy_from_slice(&s.e2);
                z2[2 * n..3 * n].copy_from_slice(xbd);
                z2[3 * n..4 * n].copy_from_slice(&s.e1_dot);
                z2[4 * n..5 * n].copy_from_slice(fh);
                let (b, k) = a.evaluate(z2, w2);
                s.b.copy_from_slice(b);
                s.k.copy_from_slice(k);
            }
            Law::Fixed { b, k } => {
                s.b.copy_from_slice(b);
                s.k.copy_from_slice(k);
            }
        }
        for i in 0..n {
            s.xb_ddot[i] = fh[i] - s.b[i] * xbd[i] - s.k[i] * xb[i];
            s.xr_dot[i] = s.xm_dot[i] + k1[i] * s.e1[i];
            s.xr_ddot[i] = r.acc[i] + s.xb_ddot[i] + k1[i] * s.e1_dot[i];
        }
        let z1 = &mut self.z1;
        for (c, v) in [&s.e1, &s.e2, &s.e1_dot, &s.xr_dot, &s.xr_ddot, &s.es]
            .into_iter()
            .enumerate()
        {
            z1[c * n..(c + 1) * n].copy_from_slice(v);
        }
        self.net1.basis(z1, &mut self.h1);
        self.net1.output(w1, &self.h1, &mut s.f_hat);
        s.w1_norm = w1.iter().map(|w| w * w).sum::<f64>().sqrt();
        s.e1_norm = s.e1.iter().map(|e| e * e).sum::<f64>().sqrt();
        match self.cfg.inner.kappa_e {
            Some(kappa) => {
                let d = kappa * kappa - s.e1_norm * s.e1_norm;
                if d <= 0.0 {
                    return Err(ControlError::Infeasible {
                        what: "|e1|".into(),
                        value: s.e1_norm,
                        bound: kappa,
                        t,
                    });
                }
                for i in 0..n {
                    s.error_term[i] = s.e1[i] / d;
                }
            }
            None => s.error_term.copy_from_slice(&s.e1),
        }
        let ks = &self.cfg.inner.ks;
        for i in 0..n {
            s.tau[i] = -fh[i] + s.f_hat[i] + ks[i] * s.es[i] + s.error_term[i];
        }
        check_finite_output(t, &s.tau)
    }
}

impl Controller for ImpedanceController {
    fn n_states(&self) -> usize {
        let extra = match &self.law {
            Law::Adaptive(a) => a.n_weights(),
            Law::Fixed { .. } => 0,
        };
        self.net1.n_nodes() * self.n + 2 * self.n + extra
    }

    fn n_outputs(&self) -> usize {
        self.n
    }

    fn output(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        if u.len() != self.n {
            return Err(ControlError::Size {
                signal: "u",
                expected: self.n,
                actual: u.len(),
            });
        }
        self.evaluate(t, xi, y, r)?;
        u.copy_from_slice(&self.s.tau);
        Ok(())
    }

    fn derivative(&mut self, t: f64, xi: &[f64], y: &[f64], r: &Reference, dxi: &mut [f64]) {
        if self.evaluate(t, xi, y, r).is_err() {
            dxi.fill(f64::NAN);
            return;
        }
        let n = self.n;
        let (_, o_xb, o_xbd, o_w2) = self.state_layout();
        for i in 0..n {
            self.neg_es[i] = -self.s.es[i];
        }
        let inner = &self.cfg.inner;
        sigma_modification(
            &inner.gamma,
            &inner.sigma,
            &self.neg_es,
            &self.h1,
            &xi[..o_xb],
            &mut dxi[..o_xb],
        );
        dxi[o_xb..o_xbd].copy_from_slice(&xi[o_xbd..o_w2]);
        dxi[o_xbd..o_w2].copy_from_slice(&self.s.xb_ddot);
        if let Law::Adaptive(a) = &self.law {
            let fh = &y[2 * n..3 * n];
            a.rate(
                fh,
                &xi[o_xb..o_xbd],
                &xi[o_xbd..o_w2],
                &xi[o_w2..],
                &mut dxi[o_w2..],
            );
        }
    }
}
