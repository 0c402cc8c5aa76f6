//! The safety filter one state deeper: DC-motor-driven joints commanded in
//! volts (chapter 2's plant (2.1)–(2.2): `L İ + R I + K_e q̇ = u + d_a`,
//! `τ = K_N I`).
//!
//! A voltage held over the period does not set the torque: the current
//! lags it with the electrical time constant `τₑ = L/R` (3 ms in §2.4,
//! three periods at 1 kHz). [`MotorFilter`] therefore filters the
//! acceleration the command produces **at the end of the period**:
//!
//! * with the voltage held, `I(s) = I₀ + (I₁ − I₀) φ(s)` with
//!   `φ(s) = (1 − e^{−s/τₑ}) / (1 − e^{−T/τₑ})` rising from 0 to 1, so
//!   the model's acceleration `M⁻¹(K_N I − h)` moves monotonically from
//!   the present `a₀` (the current already flowing) to the end value `a₁`
//!   — per joint, because every motor has the same `τₑ` (checked);
//! * the admissible `a₁` form a box ([`SafetyFilter::admissible_lagged`]):
//!   within one period's slew `J·T` of `a₀` (what the voltage can always
//!   swing the current by); over the period the closing is at most the
//!   larger of the present and the commanded one, and the state it leaves
//!   must still be safe while the acceleration ramps at `J·T` per period to
//!   full braking, which is then kept (Del Prete's viability with the lag's
//!   ramp: the shortest ramp that reaches braking from `a₁` is the horizon);
//! * the nominal voltage's end acceleration is projected onto the box (a
//!   per-joint clamp, as for torques), mapped to the end current
//!   `I₁ = K_N⁻¹(M a₁ + h)` and to the voltage that reaches it in one
//!   period against the back-EMF of the speed the model's acceleration
//!   path predicts: `u = R (I₁ − I₀ e^{−T/τₑ} + (K_e/L) G[v]) /
//!   (1 − e^{−T/τₑ}) + K_e q̇`, with `v(s) = a₀ s + (a₁ − a₀) Φ(s)` the
//!   speed's drift and `G` its exponential weight over the period (the
//!   nominal's end acceleration is predicted the same way);
//! * the plant's voltage limit, a clamp or the smooth `u_M tanh(u/u_M)`
//!   of (2.3), is inverted, so that the voltage applied is the one
//!   computed; a voltage the limit cannot deliver is saturated and
//!   reported ([`Status::Saturated`]).
//!
//! # Assumptions, besides those of the torque filter
//!
//! * **One electrical time constant** `L/R` for all motors (checked by
//!   [`MotorFilter::new`]).
//! * **Voltage authority**: from any present current of the authority box
//!   `|a| ≤ A`, one period's voltage can move the commanded acceleration
//!   of every joint by up to `J·T` at once, at every reachable speed (the
//!   back-EMF): the caller's to check offline (shri-cases'
//!   `motor_authority_slack`); at run time a voltage beyond the limit is
//!   reported. With `J` rather than a full swing per period, a faster loop
//!   needs no more voltage: `J·T/(1 − e^{−T/τₑ})` tends to `J τₑ`.
//! * **The realisation margins** cover, besides model error, the
//!   disturbance torques and voltages (here unmeasured: `d_a` moves the
//!   current by up to `|d_a| (1 − e^{−T/τₑ}) / R` per period), and the
//!   change of `M(q)`, `h` within a period, and the back-EMF's drift
//!   within the period (the speed moves while the voltage is held):
//!   [`back_emf_margin`] bounds that share at a state; it scales with `T²`.
//!   A constant margin over the reachable states, not a per-sample one:
//!   viability decided at one sample must hold with the margins of the
//!   next.
//! * **The path within the period**: the realised acceleration moves
//!   monotonically from `a₀` to `a₁` up to the realisation margins. With
//!   the back-EMF compensation the current meets `I₁` at the period's end
//!   but departs from the pure `φ` shape in between, by about a quarter of
//!   the compensated drift (a few per mille of the command here): inside
//!   the relative margin, not bounded separately.
//! * **The nominal's prediction**: its end acceleration, with the back-EMF
//!   of its own speed path, is solved by three fixed-point steps whose gain
//!   is `K_N K_e G[Φ] M⁻¹ / L` (about 10⁻³ for §2.4's motors): a nominal
//!   voltage passes unchanged on that prediction.

use super::{
    JointBounds, Lagged, SafetyConfig, SafetyFilter, Status, chol_solve, cholesky, len_ok, project,
    signal_err,
};
use crate::BlfError;

/// What stands between a computed voltage and the motor's terminals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InputLimit {
    /// No limit.
    None,
    /// `clamp(u, −max, max)`.
    Clamp {
        /// The limit (> 0).
        max: f64,
    },
    /// `max · tanh(u / max)`, the smooth saturation of (2.3) and (3.7).
    Tanh {
        /// The limit (> 0).
        max: f64,
    },
}

/// `tanh` is inverted up to this fraction of its limit (beyond it the
/// inverse is `max · atanh(0.999 999)`, about 7.25 `max`, and reported).
const TANH_REACH: f64 = 0.999_999;

impl InputLimit {
    /// The value delivered for command `x`.
    pub fn apply(&self, x: f64) -> f64 {
        match *self {
            InputLimit::None => x,
            InputLimit::Clamp { max } => x.clamp(-max, max),
            InputLimit::Tanh { max } => max * shri_core::math::tanh(x / max),
        }
    }

    /// The command that delivers `y`, and whether `y` was beyond reach
    /// (then the command delivers the nearest reachable value).
    pub fn invert(&self, y: f64) -> (f64, bool) {
        match *self {
            InputLimit::None => (y, false),
            InputLimit::Clamp { max } => (y.clamp(-max, max), y.abs() > max),
            InputLimit::Tanh { max } => {
                let r = y / max;
                let beyond = r.abs() > TANH_REACH;
                (max * r.clamp(-TANH_REACH, TANH_REACH).atanh(), beyond)
            }
        }
    }

    fn valid(&self) -> bool {
        match *self {
            InputLimit::None => true,
            InputLimit::Clamp { max } | InputLimit::Tanh { max } => max.is_finite() && max > 0.0,
        }
    }
}

/// One joint's DC motor as the filter models it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motor {
    /// `L` (H, > 0).
    pub inductance: f64,
    /// `R` (Ω, > 0).
    pub resistance: f64,
    /// `K_e` (V s/rad, ≥ 0).
    pub back_emf: f64,
    /// `K_N` (N m/A, > 0).
    pub torque_constant: f64,
    /// The voltage limit the plant applies.
    pub limit: InputLimit,
}

/// The safety filter for voltage-commanded DC-motor joints (see the
/// [module docs](self)).
#[derive(Debug, Clone)]
pub struct MotorFilter {
    filter: SafetyFilter,
    motors: Vec<Motor>,
    /// `e^{−T/τₑ}`.
    decay: f64,
    /// Per joint, `J·T`: one period's change of the commanded acceleration.
    step: Vec<f64>,
    /// Per joint, the current's tracking margin (rad/s², [`Lagged`]).
    current_margin: Vec<f64>,
    /// `(G[s], G[Φ])`: the period's exponential weights of the speed's
    /// drift, `G[f] = ∫₀ᵀ e^{−(T−s)/τₑ} f(s) ds` with `Φ(s) = ∫₀ˢ φ`.
    drift: (f64, f64),
    base: Vec<f64>,
    chol: Vec<f64>,
    a0: Vec<f64>,
    a_nominal: Vec<f64>,
    a1: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Per joint, a voltage known to add to the terminals' (V): the
    /// measured residual of [`VoltageEstimate`](super::residual::VoltageEstimate).
    offset: Vec<f64>,
}

impl MotorFilter {
    /// A filter for `motors.len()` joints whose commanded acceleration may
    /// change by `slew[i]·T` per period (`J`, rad/s³: what one period's
    /// voltage can always swing the current by, checked offline), with
    /// `current_margin[i]` (rad/s²) for the acceleration the current's
    /// tracking error over a period can cause (the voltage disturbance and
    /// the back-EMF residual, [`back_emf_margin`]; [`Lagged`]). Refuses
    /// what [`SafetyFilter::new`] refuses, torque limits (a motor is
    /// limited in volts), non-positive or non-finite motor constants and
    /// slews, a slew step `J·T` not above the current margin, a slew so
    /// small that braking from full authority takes more than
    /// [`super::MAX_RAMP`] periods, margins that leave no braking authority
    /// (`A(1 − rel) − abs − current_margin − B ≤ 0`), and motors whose
    /// `L/R` differ (naming the field).
    pub fn new(
        cfg: SafetyConfig,
        motors: Vec<Motor>,
        slew: Vec<f64>,
        current_margin: Vec<f64>,
    ) -> Result<Self, BlfError> {
        let bad = |f: String, why: &str| BlfError::Config(shri_core::ConfigError::new(f, why));
        if !cfg.torque_limits.is_empty() {
            return Err(bad(
                "torque_limits".into(),
                "a motor-driven joint is limited by its voltage (Motor::limit)",
            ));
        }
        let n = cfg.authority.len();
        if motors.len() != n {
            return Err(bad(
                "motors".into(),
                &format!("{} motors for {n} joints", motors.len()),
            ));
        }
        for (i, m) in motors.iter().enumerate() {
            for (f, v, strict) in [
                ("inductance", m.inductance, true),
                ("resistance", m.resistance, true),
                ("back_emf", m.back_emf, false),
                ("torque_constant", m.torque_constant, true),
            ] {
                if !(v.is_finite() && (v > 0.0 || (!strict && v == 0.0))) {
                    return Err(bad(
                        format!("motors[{i}].{f}"),
                        if strict {
                            "must be finite and > 0"
                        } else {
                            "must be finite and ≥ 0"
                        },
                    ));
                }
            }
            if !m.limit.valid() {
                return Err(bad(format!("motors[{i}].limit"), "must be finite and > 0"));
            }
        }
        let tau_e = motors[0].inductance / motors[0].resistance;
        for (i, m) in motors.iter().enumerate().skip(1) {
            let t = m.inductance / m.resistance;
            if (t - tau_e).abs() > 1e-9 * tau_e {
                return Err(bad(
                    format!("motors[{i}].inductance"),
                    &format!(
                        "L/R = {t} s differs from motors[0]'s {tau_e} s: the filter's lag model needs one electrical time constant"
                    ),
                ));
            }
        }
        if slew.len() != n {
            return Err(bad(
                "slew".into(),
                &format!("{} entries for {n} joints", slew.len()),
            ));
        }
        if current_margin.len() != n {
            return Err(bad(
                "current_margin".into(),
                &format!("{} entries for {n} joints", current_margin.len()),
            ));
        }
        for (i, (&j, &a)) in slew.iter().zip(&cfg.authority).enumerate() {
            let cm = current_margin[i];
            if !(cm.is_finite() && cm >= 0.0) {
                return Err(bad(
                    format!("current_margin[{i}]"),
                    "must be finite and ≥ 0",
                ));
            }
            if !(j.is_finite() && j > 0.0) {
                return Err(bad(format!("slew[{i}]"), "must be finite and > 0"));
            }
            let net = a * (1.0 - cfg.relative_margin)
                - cfg.absolute_margin.get(i).copied().unwrap_or(0.0)
                - cm
                - cfg.bound_accel_max.get(i).copied().unwrap_or(0.0);
            if net <= 0.0 {
                return Err(bad(
                    format!("authority[{i}]"),
                    &format!(
                        "leaves no braking authority with the current margin: A(1 − rel) − abs − current_margin − B = {net}"
                    ),
                ));
            }
            let step = j * cfg.period - cm;
            if step <= 0.0 {
                return Err(bad(
                    format!("slew[{i}]"),
                    &format!(
                        "one period's step J·T = {} does not exceed current_margin {cm}",
                        j * cfg.period
                    ),
                ));
            }
            if 2.0 * a / step > super::MAX_RAMP as f64 {
                return Err(bad(
                    format!("slew[{i}]"),
                    &format!(
                        "braking from the authority {a} takes {:.0} periods at this slew (at most {})",
                        2.0 * a / step,
                        super::MAX_RAMP
                    ),
                ));
            }
        }
        let step: Vec<f64> = slew.iter().map(|j| j * cfg.period).collect();

        let decay = (-cfg.period / tau_e).exp();
        let (tt, te) = (cfg.period, tau_e);
        let g1 = te * tt - te * te * (1.0 - decay);
        let gphi = (te * tt * (1.0 + decay) - 2.0 * te * te * (1.0 - decay)) / (1.0 - decay);
        let filter = SafetyFilter::new(cfg)?;
        Ok(Self {
            filter,
            motors,
            decay,
            step,
            current_margin,
            drift: (g1, gphi),
            base: vec![0.0; n],
            chol: vec![0.0; n * n],
            a0: vec![0.0; n],
            a_nominal: vec![0.0; n],
            a1: vec![0.0; n],
            lo: vec![0.0; n],
            hi: vec![0.0; n],
            offset: vec![0.0; n],
        })
    }

    /// Sets the voltage `o` known to add to each motor's terminals (V,
    /// default zero) until set again: the filter predicts the currents of
    /// `U(u) + o` and inverts the limit at `v − o`. With the measured
    /// residual of [`VoltageEstimate`](super::residual::VoltageEstimate)
    /// the `current_margin` covers the residual's change over a period
    /// instead of the whole voltage disturbance. Allocates nothing.
    ///
    /// # Errors
    /// A length, a non-finite value (naming the joint).
    pub fn set_voltage_offset(&mut self, offset: &[f64]) -> Result<(), BlfError> {
        len_ok("length of offset", offset.len(), self.offset.len())?;
        if let Some(i) = offset.iter().position(|o| !o.is_finite()) {
            return Err(signal_err("non-finite voltage offset", i));
        }
        self.offset.copy_from_slice(offset);
        Ok(())
    }

    /// The acceleration filter inside (its configuration and margins).
    pub fn inner(&self) -> &SafetyFilter {
        &self.filter
    }

    /// The motors.
    pub fn motors(&self) -> &[Motor] {
        &self.motors
    }

    /// `e^{−T/τₑ}`: the share of the present current left after a period.
    pub fn decay(&self) -> f64 {
        self.decay
    }

    /// `a0 = M⁻¹(K_N I − h)` with the factor of `m` (after checks).
    fn present(&mut self, current: &[f64], m: &[f64], h: &[f64]) -> Result<(), BlfError> {
        let n = self.motors.len();
        len_ok("length of m (n·n)", m.len(), n * n)?;
        len_ok("length of h", h.len(), n)?;
        len_ok("length of current", current.len(), n)?;
        for i in 0..n {
            if !(h[i].is_finite() && current[i].is_finite()) {
                return Err(signal_err("non-finite h or current", i));
            }
        }
        cholesky(m, n, &mut self.chol)?;
        for i in 0..n {
            self.a0[i] = self.motors[i].torque_constant * current[i] - h[i];
        }
        chol_solve(&self.chol, n, &mut self.a0);
        Ok(())
    }

    /// The admissible box of the end acceleration into `lo`, `hi`, after
    /// [`present`](Self::present).
    fn admissible_box(
        &mut self,
        q: &[f64],
        qd: &[f64],
        bounds: &[JointBounds],
    ) -> Result<(), BlfError> {
        self.filter.admissible_lagged(
            q,
            qd,
            bounds,
            Lagged {
                a_now: &self.a0,
                step: &self.step,
                current_margin: &self.current_margin,
            },
            &mut self.lo,
            &mut self.hi,
        )
    }

    /// Whether every joint has an admissible command at `(q, q̇, I)`: the
    /// check of a start (`m`, `h` as for [`filter_voltage`](Self::filter_voltage)).
    pub fn viable(
        &mut self,
        q: &[f64],
        qd: &[f64],
        current: &[f64],
        bounds: &[JointBounds],
        m: &[f64],
        h: &[f64],
    ) -> Result<bool, BlfError> {
        self.present(current, m, h)?;
        self.admissible_box(q, qd, bounds)?;
        Ok(self.lo.iter().zip(&self.hi).all(|(l, h)| l <= h))
    }

    /// Filters a nominal voltage `u_nominal` into `u` at the state
    /// `(q, q̇)` with armature currents `current`, for a robot with
    /// `M(q) q̈ + h(q, q̇) = K_N I` (`m` row-major n·n, `h` the bias forces,
    /// from the caller's model). Returns `u_nominal` unchanged when its end
    /// acceleration is admissible. Allocates nothing.
    #[allow(clippy::too_many_arguments)]
    pub fn filter_voltage(
        &mut self,
        q: &[f64],
        qd: &[f64],
        current: &[f64],
        bounds: &[JointBounds],
        m: &[f64],
        h: &[f64],
        u_nominal: &[f64],
        u: &mut [f64],
    ) -> Result<Status, BlfError> {
        let n = self.motors.len();
        len_ok("length of u_nominal", u_nominal.len(), n)?;
        len_ok("length of u", u.len(), n)?;
        len_ok("length of qd", qd.len(), n)?;
        self.present(current, m, h)?;
        let (e, t) = (self.decay, 1.0 - self.decay);
        let (g1, gphi) = self.drift;
        // the nominal voltage's end current and acceleration, with the
        // back-EMF of the speed the model's acceleration path predicts:
        // I₁ = base − (K_e/L) G_Φ a₁, a₁ = M⁻¹(K_N I₁ − h), solved by
        // iteration (its gain K_N K_e G_Φ M⁻¹ / L is a few per cent)
        for i in 0..n {
            let mo = &self.motors[i];
            if !(u_nominal[i].is_finite() && qd[i].is_finite()) {
                return Err(signal_err("non-finite u_nominal or qd", i));
            }
            let v = mo.limit.apply(u_nominal[i]) + self.offset[i];
            self.base[i] = current[i] * e + (v - mo.back_emf * qd[i]) * t / mo.resistance
                - mo.back_emf / mo.inductance * self.a0[i] * (g1 - gphi);
            self.a_nominal[i] = mo.torque_constant * self.base[i] - h[i];
        }
        chol_solve(&self.chol, n, &mut self.a_nominal);
        for _ in 0..3 {
            for i in 0..n {
                let mo = &self.motors[i];
                let i1 = self.base[i] - mo.back_emf / mo.inductance * gphi * self.a_nominal[i];
                self.a1[i] = mo.torque_constant * i1 - h[i];
            }
            chol_solve(&self.chol, n, &mut self.a1);
            self.a_nominal.copy_from_slice(&self.a1);
        }
        self.admissible_box(q, qd, bounds)?;
        let mut status = project(
            &self.a_nominal,
            &self.lo,
            &self.hi,
            &self.filter.config().authority,
            &mut self.a1,
        )?;
        if status == Status::Nominal {
            u.copy_from_slice(u_nominal);
            return Ok(status);
        }
        // a₁ → I₁ = K_N⁻¹(M a₁ + h) → the voltage reaching it in a period,
        // against the back-EMF of the predicted speed path:
        // u = R (I₁ − I₀ e^{−T/τₑ} + (K_e/L) G[v]) / (1 − e^{−T/τₑ}) + K_e q̇
        for i in 0..n {
            let mo = &self.motors[i];
            let tau = h[i] + (0..n).map(|j| m[i * n + j] * self.a1[j]).sum::<f64>();
            let i1 = tau / mo.torque_constant;
            let drift = self.a0[i] * (g1 - gphi) + self.a1[i] * gphi;
            let v = mo.resistance * (i1 - current[i] * e + mo.back_emf / mo.inductance * drift) / t
                + mo.back_emf * qd[i];
            let (x, beyond) = mo.limit.invert(v - self.offset[i]);
            u[i] = x;
            if beyond && !matches!(status, Status::NotViable(_)) {
                status = Status::Saturated(i);
            }
        }
        Ok(status)
    }
}

/// The back-EMF's share of the realisation error at one state, for the
/// `absolute_margin` of a [`MotorFilter`] with `cfg` and `motors` (add its
/// largest value over the states the robot can reach): the voltage is
/// computed against the speed the model's acceleration path predicts, and
/// the realised speed departs from it by up to `D s` (`D = rel·A + abs`,
/// the realisation error, this margin included), so each current falls
/// short by at most `K_e D T² / (2L)` at the period's end
/// (`L ε̇ = −R ε − K_e δ(s)`, `|δ(s)| ≤ D s`). Through the model's `M⁻¹` (`m` row-major n·n), times
/// `1 + rel` for the plant's, each joint's acceleration error (rad/s²;
/// an upper bound of the fixed point; refused when its gain is not small). It scales with `T²`: a faster
/// loop needs less. Allocates: an offline check.
///
/// # Errors
/// Lengths, a mass matrix that is not positive definite.
pub fn back_emf_margin(
    motors: &[Motor],
    cfg: &SafetyConfig,
    current_margin: &[f64],
    m: &[f64],
) -> Result<Vec<f64>, BlfError> {
    let n = motors.len();
    len_ok("length of m (n·n)", m.len(), n * n)?;
    len_ok("length of authority", cfg.authority.len(), n)?;
    len_ok("length of absolute_margin", cfg.absolute_margin.len(), n)?;
    len_ok("length of current_margin", current_margin.len(), n)?;
    let mut chol = vec![0.0; n * n];
    cholesky(m, n, &mut chol)?;
    let mut inv = vec![0.0; n * n];
    for j in 0..n {
        let col = &mut inv[j * n..(j + 1) * n];
        col[j] = 1.0;
        chol_solve(&chol, n, col);
    }
    let (t, rel) = (cfg.period, cfg.relative_margin);
    let gain: Vec<f64> = motors
        .iter()
        .map(|mo| mo.torque_constant * mo.back_emf * t * t / (2.0 * mo.inductance))
        .collect();
    // the map x ↦ G (D₀ + x) is affine with the row-sum norm k of G: a
    // contraction when k < 1; its fixed point from below after 8 steps,
    // plus the tail Σ_{m ≥ 8} Gᵐ b ≤ k⁸/(1 − k) ‖b‖∞ (b the first step)
    let k = (0..n)
        .map(|i| (1.0 + rel) * (0..n).map(|j| inv[j * n + i].abs() * gain[j]).sum::<f64>())
        .fold(0.0, f64::max);
    if k.is_nan() || k >= 0.5 {
        return Err(BlfError::FilterInput {
            what: "back-EMF drift gain ≥ 0.5: the margin's fixed point is not a safe contraction",
            joint: n,
        });
    }
    let mut x = vec![0.0; n];
    let mut b_max = 0.0f64;
    for step in 0..8 {
        let next: Vec<f64> = (0..n)
            .map(|i| {
                (1.0 + rel)
                    * (0..n)
                        .map(|j| {
                            let d = cfg.authority[j] * rel
                                + cfg.absolute_margin[j]
                                + current_margin[j]
                                + x[j];
                            inv[j * n + i].abs() * gain[j] * d
                        })
                        .sum::<f64>()
            })
            .collect();
        if step == 0 {
            b_max = next.iter().fold(0.0, |m: f64, v| m.max(*v));
        }
        x = next;
    }
    let tail = k.powi(8) / (1.0 - k) * b_max;
    Ok(x.into_iter().map(|v| v + tail).collect())
}
