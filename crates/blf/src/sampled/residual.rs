//! The last period's realisation residual, measured (time-delay
//! estimation): what the filter's model got wrong, lumped.
//!
//! The filter's margins must cover everything its model leaves out — model
//! error, disturbance torques, saturation — at its worst over the whole
//! state space. Where that is large, the margins exceed the authority and
//! no command is admissible: §2.4's disturbances at their full bounds need
//! [225, 794, 234] rad/s² of absolute margin (and [122, 373, 46] of
//! current margin) on the RRP arm, against the 110 to 240 its motors can
//! swing in a period. Most of that is slow: the disturbance and
//! the model error at one sample are close to those of the last.
//!
//! [`ResidualEstimate`] measures the residual of the last period,
//!
//! `r̂ₖ = (q̇ₖ − q̇ₖ₋₁)/T − ½ [M̂ₖ⁻¹(τ̄ − ĥₖ) + M̂ₖ₋₁⁻¹(τ̄ − ĥₖ₋₁)]`,
//!
//! the realised mean acceleration less the one the model predicts for the
//! mean torque `τ̄` that acted (the model at both ends of the period,
//! averaged: at one end alone `r̂` would carry half a period of the
//! model's own drift) (a held torque; for DC motors, whose current
//! is continuous, the mean of the current's exponential path from its two
//! ends, [`ResidualEstimate::exponential_weights`]: the trapezoid would be
//! off by 2.8 % of the current's change at `T/τₑ = 1/3`). Given to the filter as the bias
//! forces `ĥ − M̂ r̂ₖ` ([`compensate`](ResidualEstimate::compensate)), it
//! shifts every acceleration the filter predicts by `r̂ₖ`. The filter's
//! `absolute_margin` then covers the residual's **change**: the pointwise
//! residual over the coming period against the last period's mean, not
//! the residual itself. In the filter's own terms the robot is then a
//! double integrator whose per-period realisation error is that change, so
//! the braking envelope's argument holds as it is, with two further
//! assumptions:
//!
//! * the actuators realise the compensated command (the authority plus
//!   `|r̂|`), which the caller checks offline and the filter reports at
//!   run time ([`Status::Saturated`](super::Status::Saturated));
//! * the first period runs without an estimate (`r̂ = 0`): the start must
//!   stay inside, and viable, under the residual itself for one period
//!   (not checked offline: a run's substep metrics and its non-viable
//!   samples show it);
//! * each estimate covers the period just before the sample (a loop that
//!   skips or repeats a sample must [`reset`](ResidualEstimate::reset) and
//!   start again; `shri_cases` does, and counts it), with the command sent
//!   at a sample acting over the next period (a lockstep or local loop; in
//!   real time a late command breaks it).
//!
//! For DC motors the voltage side has its residual too: the voltage
//! disturbance `d_a` of `L İ + R I + K_e q̇ + d_a = U(u)` moves the current
//! away from the one the filter predicts. [`VoltageEstimate`] measures it
//! from the last period's currents,
//!
//! `ôₖ = R (Iₖ − e Iₖ₋₁)/(1 − e) − U(uₖ₋₁) + K_e v̄`,
//!
//! exact for a held voltage (`e = e^{−T/τₑ}`), with `v̄` the speed path
//! weighed as the current weighs it, `∫₀ᵀ e^{−(T−s)/τₑ} q̇(s) ds / (τₑ(1 − e))`:
//! of the cubic (Hermite) path through the two speeds and, given, the two
//! accelerations, else of the straight line (`α q̇ₖ₋₁ + β q̇ₖ`). Without
//! the accelerations the line misses the current lag's curve in the speed,
//! and the estimate takes on the filter's own back-EMF residual of the
//! last period, which the next period does not repeat. Given to
//! [`MotorFilter::set_voltage_offset`](super::motor::MotorFilter::set_voltage_offset)
//! the `current_margin` then covers the residual's change over a period.
//!
//! A time-delay estimate differentiates the measured speed: sensor noise
//! `σ` on `q̇` enters `r̂` as about `√2 σ / T`, and current noise enters
//! `ô` as about `R √(1 + e²) / (1 − e)` times it (6.9 Ω at §2.4's 1 kHz),
//! which the margins would have to cover: `[safety]` refuses `[noise]`
//! with the estimate. It needs the torque that acted, not the one
//! commanded, where a limit or a lag comes between them — for DC motors,
//! the measured currents.
//!
//! Allocates nothing per step: its scratch is sized at construction.

use super::motor::Motor;
use super::{chol_solve, cholesky, len_ok, signal_err};
use crate::BlfError;

/// The last period's realisation residual (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct ResidualEstimate {
    n: usize,
    period: f64,
    qd: Vec<f64>,
    r: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    chol: Vec<f64>,
    /// The last sample's factor of `M` and its `h`.
    prev_chol: Vec<f64>,
    prev_h: Vec<f64>,
    /// `chol` holds the factor of the last update's `M`.
    factored: bool,
    ready: bool,
}

impl ResidualEstimate {
    /// An estimate for `n` joints sampled at `period` (s, finite, > 0).
    ///
    /// # Errors
    /// `period` not finite and positive, `n = 0`.
    pub fn new(n: usize, period: f64) -> Result<Self, BlfError> {
        if !(period.is_finite() && period > 0.0) {
            return Err(super::cfg_err("period", "must be finite and > 0"));
        }
        if n == 0 {
            return Err(super::cfg_err("joints", "at least one"));
        }
        Ok(Self {
            n,
            period,
            qd: vec![0.0; n],
            r: vec![0.0; n],
            a: vec![0.0; n],
            b: vec![0.0; n],
            chol: vec![0.0; n * n],
            prev_chol: vec![0.0; n * n],
            prev_h: vec![0.0; n],
            factored: false,
            ready: false,
        })
    }

    /// Forgets the history: the next [`update`](Self::update) starts it
    /// again, and the estimate is zero until the one after.
    pub fn reset(&mut self) {
        self.ready = false;
        self.factored = false;
        self.r.iter_mut().for_each(|r| *r = 0.0);
    }

    /// Takes sample `k`: the measured speed `qd`, the mean joint torque
    /// `tau_mean` over the period that just ended (the held torque, or the
    /// mean of `K_N I` at its two ends), and the model's `m` (row-major
    /// n·n) and `h` at the sample. Returns whether the estimate is ready
    /// (from the second sample on; before, it is zero). Allocates nothing.
    ///
    /// # Errors
    /// Lengths, a non-finite input (naming the joint), a mass matrix that
    /// is not positive definite. The history is kept as it was.
    pub fn update(
        &mut self,
        qd: &[f64],
        tau_mean: &[f64],
        m: &[f64],
        h: &[f64],
    ) -> Result<bool, BlfError> {
        let n = self.n;
        len_ok("length of qd", qd.len(), n)?;
        len_ok("length of tau_mean", tau_mean.len(), n)?;
        len_ok("length of m (n·n)", m.len(), n * n)?;
        len_ok("length of h", h.len(), n)?;
        for i in 0..n {
            if !(qd[i].is_finite() && tau_mean[i].is_finite() && h[i].is_finite()) {
                return Err(signal_err("non-finite qd, tau_mean or h", i));
            }
        }
        self.factored = false;
        cholesky(m, n, &mut self.chol)?;
        self.factored = true;
        if !self.ready {
            self.qd.copy_from_slice(qd);
            self.prev_chol.copy_from_slice(&self.chol);
            self.prev_h.copy_from_slice(h);
            self.ready = true;
            return Ok(false);
        }
        // the model's acceleration for the mean torque at both ends of the
        // period, averaged: the trapezoid of its path (at one end alone the
        // estimate would carry half a period of the model's own drift)
        for i in 0..n {
            self.a[i] = tau_mean[i] - h[i];
            self.b[i] = tau_mean[i] - self.prev_h[i];
        }
        chol_solve(&self.chol, n, &mut self.a);
        chol_solve(&self.prev_chol, n, &mut self.b);
        for i in 0..n {
            self.r[i] = (qd[i] - self.qd[i]) / self.period - 0.5 * (self.a[i] + self.b[i]);
        }
        self.qd.copy_from_slice(qd);
        self.prev_chol.copy_from_slice(&self.chol);
        self.prev_h.copy_from_slice(h);
        Ok(true)
    }

    /// The weights `(α, β)` of the mean `α I₀ + β I₁` of an exponential
    /// path over a period, from its ends `I₀`, `I₁`, with `decay =
    /// e^{−T/τₑ}` (a held voltage against a constant back-EMF gives exactly
    /// such a path): with `x = T/τₑ`, `α = 1/x − e/(1 − e)`,
    /// `β = 1/(1 − e) − 1/x` (`α + β = 1`; `½, ½` as `x → 0`).
    ///
    /// # Errors
    /// `decay` outside `(0, 1)`.
    pub fn exponential_weights(decay: f64) -> Result<(f64, f64), BlfError> {
        if !(decay > 0.0 && decay < 1.0) {
            return Err(super::cfg_err("decay", "must be in (0, 1)"));
        }
        let x = -decay.ln();
        // series near x = 0, where 1/x − 1/(1 − e) cancels
        let beta = if x < 1e-4 {
            0.5 + x / 12.0
        } else {
            1.0 / (1.0 - decay) - 1.0 / x
        };
        Ok((1.0 - beta, beta))
    }

    /// `out = |M⁻¹| x` (entry by entry), with the mass matrix of the last
    /// [`update`](Self::update): what a per-joint torque (or current)
    /// error `x` can do to each joint's acceleration at most. Allocates
    /// nothing.
    ///
    /// # Errors
    /// Lengths, no update since the last reset.
    pub fn through_inverse(&mut self, x: &[f64], out: &mut [f64]) -> Result<(), BlfError> {
        let n = self.n;
        self.factor_ok()?;
        len_ok("length of x", x.len(), n)?;
        len_ok("length of out", out.len(), n)?;
        out.iter_mut().for_each(|o| *o = 0.0);
        for j in 0..n {
            self.a.iter_mut().for_each(|a| *a = 0.0);
            self.a[j] = 1.0;
            chol_solve(&self.chol, n, &mut self.a);
            for i in 0..n {
                out[i] += self.a[i].abs() * x[j];
            }
        }
        Ok(())
    }

    /// In place, `x ← M⁻¹ x` with the mass matrix of the last
    /// [`update`](Self::update). Allocates nothing.
    ///
    /// # Errors
    /// A length, no update since the last reset.
    pub fn solve(&self, x: &mut [f64]) -> Result<(), BlfError> {
        len_ok("length of x", x.len(), self.n)?;
        self.factor_ok()?;
        chol_solve(&self.chol, self.n, x);
        Ok(())
    }

    fn factor_ok(&self) -> Result<(), BlfError> {
        if self.factored {
            Ok(())
        } else {
            Err(signal_err(
                "no mass matrix factored yet (no ready update)",
                0,
            ))
        }
    }

    /// The estimate `r̂` (rad/s², zero until ready).
    pub fn residual(&self) -> &[f64] {
        &self.r
    }

    /// `h_c = h − M r̂`: the bias forces to give the filter in place of
    /// `h`, so that its model's accelerations are shifted by `r̂`.
    ///
    /// # Errors
    /// Lengths.
    pub fn compensate(&self, m: &[f64], h: &[f64], h_c: &mut [f64]) -> Result<(), BlfError> {
        let n = self.n;
        len_ok("length of m (n·n)", m.len(), n * n)?;
        len_ok("length of h", h.len(), n)?;
        len_ok("length of h_c", h_c.len(), n)?;
        for i in 0..n {
            h_c[i] = h[i] - (0..n).map(|j| m[i * n + j] * self.r[j]).sum::<f64>();
        }
        Ok(())
    }
}

/// The last period's voltage residual of DC motors (see the
/// [module docs](self)).
#[derive(Debug, Clone)]
pub struct VoltageEstimate {
    motors: Vec<Motor>,
    decay: f64,
    /// The Hermite path's kernel weights on `q̇₀, q̇₁, T a₀, T a₁`.
    hermite: [f64; 4],
    /// The straight line's, `α, β`.
    weights: (f64, f64),
    period: f64,
    current: Vec<f64>,
    qd: Vec<f64>,
    accel: Vec<f64>,
    has_accel: bool,
    sent: Vec<f64>,
    offset: Vec<f64>,
    /// An update has stored currents and speeds.
    history: bool,
    /// A voltage was sent since the last update.
    ready: bool,
}

impl VoltageEstimate {
    /// An estimate for `motors` (one `L/R`, as the filter's) sampled at
    /// `period`.
    ///
    /// # Errors
    /// No motors, a non-positive `L` or `R`, motors whose `L/R` differ, a
    /// period that is not finite and positive.
    pub fn new(motors: &[Motor], period: f64) -> Result<Self, BlfError> {
        if motors.is_empty() {
            return Err(super::cfg_err("motors", "at least one"));
        }
        if !(period.is_finite() && period > 0.0) {
            return Err(super::cfg_err("period", "must be finite and > 0"));
        }
        let lr = |m: &Motor| m.inductance / m.resistance;
        if motors
            .iter()
            .any(|m| !(m.inductance > 0.0 && m.resistance > 0.0 && lr(m).is_finite()))
        {
            return Err(super::cfg_err("motors", "L and R must be finite and > 0"));
        }
        let tau = lr(&motors[0]);
        if motors.iter().any(|m| (lr(m) - tau).abs() > 1e-9 * tau) {
            return Err(super::cfg_err("motors", "all motors need the same L/R"));
        }
        let decay = (-period / tau).exp();
        let n = motors.len();
        Ok(Self {
            motors: motors.to_vec(),
            decay,
            hermite: hermite_weights(period / tau),
            weights: ResidualEstimate::exponential_weights(decay)?,
            period,
            current: vec![0.0; n],
            qd: vec![0.0; n],
            accel: vec![0.0; n],
            has_accel: false,
            sent: vec![0.0; n],
            offset: vec![0.0; n],
            history: false,
            ready: false,
        })
    }

    /// Takes sample `k`: the measured currents and speeds and, if known,
    /// the accelerations (for the speed's cubic path over the period; the
    /// straight line when either end has none). Returns whether a new
    /// estimate was made: it needs an update, then a [`sent`](Self::sent),
    /// then this one; otherwise the estimate is kept (zero at first).
    /// Allocates nothing.
    ///
    /// # Errors
    /// Lengths, a non-finite input (naming the joint); the history is kept.
    pub fn update(
        &mut self,
        current: &[f64],
        qd: &[f64],
        accel: Option<&[f64]>,
    ) -> Result<bool, BlfError> {
        let n = self.motors.len();
        len_ok("length of current", current.len(), n)?;
        len_ok("length of qd", qd.len(), n)?;
        if let Some(a) = accel {
            len_ok("length of accel", a.len(), n)?;
            if let Some(i) = a.iter().position(|a| !a.is_finite()) {
                return Err(signal_err("non-finite accel", i));
            }
        }
        if let Some(i) = (0..n).find(|&i| !(current[i].is_finite() && qd[i].is_finite())) {
            return Err(signal_err("non-finite current or qd", i));
        }
        let ready = self.history && self.ready;
        if ready {
            let (e, (a, b), c, t) = (self.decay, self.weights, self.hermite, self.period);
            for i in 0..n {
                let mo = &self.motors[i];
                let speed = match accel {
                    Some(acc) if self.has_accel => {
                        c[0] * self.qd[i]
                            + c[1] * qd[i]
                            + c[2] * t * self.accel[i]
                            + c[3] * t * acc[i]
                    }
                    _ => a * self.qd[i] + b * qd[i],
                };
                self.offset[i] = mo.resistance * (current[i] - e * self.current[i]) / (1.0 - e)
                    - mo.limit.apply(self.sent[i])
                    + mo.back_emf * speed;
            }
        }
        self.current.copy_from_slice(current);
        self.qd.copy_from_slice(qd);
        match accel {
            Some(acc) => {
                self.accel.copy_from_slice(acc);
                self.has_accel = true;
            }
            None => self.has_accel = false,
        }
        self.history = true;
        // the next estimate needs the voltage sent after this sample
        self.ready = false;
        Ok(ready)
    }

    /// The voltage `u` commanded at this sample, held until the next.
    ///
    /// # Errors
    /// A length, a non-finite value.
    pub fn sent(&mut self, u: &[f64]) -> Result<(), BlfError> {
        len_ok("length of u", u.len(), self.sent.len())?;
        if let Some(i) = u.iter().position(|u| !u.is_finite()) {
            return Err(signal_err("non-finite u", i));
        }
        self.sent.copy_from_slice(u);
        self.ready = true;
        Ok(())
    }

    /// The estimate `ô` (V): the voltage that adds to `U(u)` at the
    /// terminals (zero until ready).
    pub fn offset(&self) -> &[f64] {
        &self.offset
    }

    /// In place, a voltage error `x` (V) per motor into the current's
    /// torque error at the end of a period, `K_N |x| (1 − e^{−T/τₑ}) / R`
    /// (N m; [`ResidualEstimate::through_inverse`] takes it to
    /// accelerations).
    ///
    /// # Errors
    /// A length.
    pub fn current_error(&self, x: &mut [f64]) -> Result<(), BlfError> {
        len_ok("length of x", x.len(), self.motors.len())?;
        for (x, m) in x.iter_mut().zip(&self.motors) {
            *x = m.torque_constant * x.abs() * (1.0 - self.decay) / m.resistance;
        }
        Ok(())
    }

    /// Forgets the history.
    pub fn reset(&mut self) {
        self.history = false;
        self.ready = false;
        self.offset.iter_mut().for_each(|o| *o = 0.0);
    }
}

/// The weights of `q̇₀, q̇₁, T a₀, T a₁` in the kernel mean
/// `∫₀¹ p(x) e^{−(1−x)X} dx / ∫₀¹ e^{−(1−x)X} dx` of the cubic Hermite
/// path `p` over a period, `X = T/τₑ` (Simpson's rule on 256 intervals:
/// the integrands are smooth).
fn hermite_weights(x_ratio: f64) -> [f64; 4] {
    const N: usize = 256;
    let mut w = [0.0; 4];
    let mut norm = 0.0;
    for k in 0..=N {
        let x = k as f64 / N as f64;
        let simpson = if k == 0 || k == N {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let kern = simpson * (-(1.0 - x) * x_ratio).exp();
        let (x2, x3) = (x * x, x * x * x);
        let h = [
            2.0 * x3 - 3.0 * x2 + 1.0,
            -2.0 * x3 + 3.0 * x2,
            x3 - 2.0 * x2 + x,
            x3 - x2,
        ];
        for (w, h) in w.iter_mut().zip(h) {
            *w += kern * h;
        }
        norm += kern;
    }
    w.map(|w| w / norm)
}
