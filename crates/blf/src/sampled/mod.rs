//! A sampled-data safety filter: the constraint guarantee kept between
//! samples, under a zero-order hold, with model error.
//!
//! The thesis's barrier-Lyapunov guarantees ((2.5), (3.1)) are
//! continuous-time. Sampled with a zero-order hold they break: §2.4.1 at
//! 1 kHz crosses its constraint. [`SafetyFilter`] sits between any
//! controller and the actuators. At each sample it takes the nominal
//! command as joint accelerations (or torques, with the mass matrix and
//! the bias forces, [`SafetyFilter::filter_torque`]) and returns the
//! closest command that keeps every bounded coordinate inside its bounds
//! **for the whole coming period and afterwards** — the state at the next
//! sample can still stop in time — and the nominal command unchanged when
//! that already holds.
//!
//! # Construction
//!
//! Per joint `i` and bound, with the gap `g = b(t) − qᵢ` to the upper
//! position bound (and its mirror `qᵢ − b̲(t)` to the lower one), a
//! realised acceleration within `±(rel·|a| + abs)` of the command `a`, and
//! a bound `B` on `|b̈|` over the period:
//!
//! 1. the worst-case parabola of the gap over `[t_k, t_k + T]` stays
//!    `≥ 0`: its exact minimum, at the period's end or at its vertex when
//!    that is inside the period;
//! 2. at `t_k + T` the gap can still be kept from closing by braking with
//!    the net authority `A(1 − rel) − abs − B > 0` (Del Prete, "Joint
//!    position and velocity bounds in discrete-time acceleration/torque
//!    control of robot manipulators", RA-L 2018, here on the gap so that
//!    a time-varying bound such as (2.45) is the same problem);
//! 3. a velocity bound `w(t)` (chapter 3) is kept over the period:
//!    `q̇ᵢ + (a + rel·|a| + abs)·T ≤ w(t_k) − ρT`, with `ρ` a bound on
//!    `|ẇ|` (and its mirror).
//!
//! Each condition is an upper (or, mirrored, a lower) bound on `aᵢ`, so
//! the admissible commands form a box `[a̲ᵢ, āᵢ]` per joint. The filter
//! returns the **Euclidean projection of the nominal acceleration onto
//! that box** — a clamp of each joint — the closest command in the
//! acceleration norm. That norm, not the inertia-weighted one, because the
//! bounds are per joint: in the inertia-weighted norm the projection onto
//! a box is a quadratic programme, in the Euclidean norm it is exact and
//! costs a comparison per joint. With torques, `τ = M a + h` afterwards.
//!
//! # Assumptions, and where each is checked
//!
//! * **Authority**: the actuators can realise `|aᵢ| ≤ A` at every state the
//!   robot can reach (torque limits against `M(q)` and `h(q, q̇)`): the
//!   caller's to check offline; at run time [`SafetyFilter::filter_torque`]
//!   reports a torque beyond its limit ([`Status::Saturated`]).
//! * **Margins**: the net braking authority `A(1 − rel) − abs − B` is
//!   positive, and so is `A(1 − rel) − abs − ρ` for a velocity bound:
//!   checked by [`SafetyFilter::new`].
//! * **Model error**: the realised acceleration lies within
//!   `rel·|a| + abs` of the command over the whole period — `rel` covers a
//!   relative inertia error (`0.25` for `M` within ±20 % of the model's:
//!   `‖M⁻¹M̂ − I‖ ≤ 0.2/0.8`), `abs` the bias-force error, the variation
//!   of `M(q)` and of the disturbance within one period and, for
//!   voltage-driven motors, the current lag. Not checkable by the filter:
//!   the Monte-Carlo classes of `shri sim --monte-carlo` draw inside and
//!   outside it.
//! * **Non-conflicting bounds**: where a joint has both a position and a
//!   velocity bound, the filter intersects their boxes. A necessary
//!   condition for them never to conflict is that each position bound
//!   moves slower than the velocity bound allows (`|ḃ| < w`: the gap to a
//!   closing bound can be kept by matching its speed), with the net
//!   braking authority above the bounds' acceleration: the caller's to
//!   check offline over the run (for a scenario, shri-cases'
//!   `bounds_compatible`, on a 1 ms grid, which `[safety]` runs before
//!   anything starts). It is not shown sufficient under sampling and a
//!   lag: a conflict left shows as an empty box ([`Status::NotViable`]).
//! * **A viable start**: the initial state can stop inside its bounds
//!   ([`SafetyFilter::viable`]). When a state is not viable (an assumption
//!   failed) the box is empty; the filter then commands the box's midpoint
//!   (the least predicted violation) and says so ([`Status::NotViable`]).
//!
//! The filter allocates nothing per step: its scratch is sized at
//! construction.

mod envelope;
pub mod motor;
pub mod residual;

use shri_core::ConfigError;

use crate::BlfError;
use envelope::{largest_command, max_closing, max_closing_lagged, max_rate_lagged};

/// A position bound on one joint at a sample: `lower ≤ q ≤ upper`, the
/// bounds' rates, and a bound on their accelerations over the period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionBound {
    /// `b̲(t_k)`.
    pub lower: f64,
    /// `b̄(t_k)`.
    pub upper: f64,
    /// `db̲/dt` at `t_k`.
    pub d_lower: f64,
    /// `db̄/dt` at `t_k`.
    pub d_upper: f64,
    /// A bound on `|b̈|` (both bounds) over `[t_k, t_k + T]`; 0 for bounds
    /// that are constant or move at a constant rate.
    pub accel_bound: f64,
}

impl PositionBound {
    /// Constant bounds `[lower, upper]`.
    pub fn constant(lower: f64, upper: f64) -> Self {
        Self {
            lower,
            upper,
            d_lower: 0.0,
            d_upper: 0.0,
            accel_bound: 0.0,
        }
    }
}

/// A velocity bound on one joint at a sample: `lower ≤ q̇ ≤ upper`, with a
/// bound on the rate of either over the period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityBound {
    /// `w̲(t_k)`.
    pub lower: f64,
    /// `w̄(t_k)`.
    pub upper: f64,
    /// A bound on `|ẇ|` over the period (0 for constant bounds).
    pub rate_bound: f64,
}

impl VelocityBound {
    /// Constant bounds `[lower, upper]`.
    pub fn constant(lower: f64, upper: f64) -> Self {
        Self {
            lower,
            upper,
            rate_bound: 0.0,
        }
    }
}

/// The bounds of one joint at a sample (either may be absent).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointBounds {
    /// Position bounds.
    pub position: Option<PositionBound>,
    /// Velocity bounds.
    pub velocity: Option<VelocityBound>,
}

/// What [`SafetyFilter::admissible_lagged`] needs besides the state: the
/// lag's present acceleration, one period's slew step, and the margin for
/// the current's tracking error.
#[derive(Debug, Clone, Copy)]
pub struct Lagged<'a> {
    /// Per joint, the acceleration the present currents produce (the
    /// model's `M⁻¹(K_N I − h)`).
    pub a_now: &'a [f64],
    /// Per joint, `J·T`: the change of the commanded acceleration one
    /// period can always deliver.
    pub step: &'a [f64],
    /// Per joint, the acceleration the current's tracking error over a
    /// period can cause (voltage disturbance, back-EMF residual; rad/s²):
    /// part of the commanded acceleration's realisation error, but not of
    /// the present one's, which the measured current already shows. So
    /// that one sample's plan nests in the next's, the ramp to braking is
    /// planned at `step − current_margin`.
    pub current_margin: &'a [f64],
}

/// What the filter assumes of the robot and the loop.
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyConfig {
    /// The sample period `T` (s).
    pub period: f64,
    /// Per joint, the acceleration `A > 0` the actuators can always deliver
    /// in either direction (rad/s²).
    pub authority: Vec<f64>,
    /// The relative realisation error `rel ∈ [0, 1)`: the realised
    /// acceleration is within `rel·|a| + abs` of the command.
    pub relative_margin: f64,
    /// Per joint, the absolute realisation error `abs ≥ 0` (rad/s²).
    pub absolute_margin: Vec<f64>,
    /// Per joint, the bound `B` on the position bounds' accelerations and
    /// `ρ` on the velocity bounds' rates that the margins were checked
    /// against; a sample whose [`JointBounds`] exceed them is refused.
    pub bound_accel_max: Vec<f64>,
    /// Per joint, torque limits `[τ̲, τ̄]` for [`SafetyFilter::filter_torque`]
    /// (empty: none).
    pub torque_limits: Vec<(f64, f64)>,
}

/// What the filter did at a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The nominal command was already safe and is returned unchanged.
    Nominal,
    /// Some joints were clamped (how many).
    Filtered(usize),
    /// The joint's admissible set was empty: its state could not stop
    /// inside its bounds (an assumption failed). The command is the box's
    /// midpoint; the guarantee does not hold from here.
    NotViable(usize),
    /// The filtered command needs a torque beyond the joint's limit (the
    /// authority assumption failed); the torque was saturated.
    Saturated(usize),
}

impl Status {
    /// Whether the filter changed the command.
    pub fn active(&self) -> bool {
        !matches!(self, Status::Nominal)
    }
}

/// The sampled-data safety filter (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct SafetyFilter {
    cfg: SafetyConfig,
    n: usize,
    lo: Vec<f64>,
    hi: Vec<f64>,
    // scratch of filter_torque: Cholesky factor, accelerations
    chol: Vec<f64>,
    acc: Vec<f64>,
}

impl SafetyFilter {
    /// A filter for `cfg.authority.len()` joints. Refuses a non-positive or
    /// non-finite period, authority or margin out of range, and margins
    /// that leave no net braking authority (naming the joint).
    pub fn new(cfg: SafetyConfig) -> Result<Self, BlfError> {
        let n = cfg.authority.len();
        if !(cfg.period.is_finite() && cfg.period > 0.0) {
            return Err(cfg_err("period", "must be finite and > 0"));
        }
        if n == 0 {
            return Err(cfg_err("authority", "one entry per joint, at least one"));
        }
        shri_core::config::check_len("absolute_margin", &cfg.absolute_margin, n, "joints")?;
        shri_core::config::check_len("bound_accel_max", &cfg.bound_accel_max, n, "joints")?;
        if !cfg.torque_limits.is_empty() && cfg.torque_limits.len() != n {
            return Err(cfg_err(
                "torque_limits",
                &format!("{} entries for {n} joints", cfg.torque_limits.len()),
            ));
        }
        if !(cfg.relative_margin.is_finite() && (0.0..1.0).contains(&cfg.relative_margin)) {
            return Err(cfg_err("relative_margin", "must be in [0, 1)"));
        }
        for i in 0..n {
            let (a, d, b) = (
                cfg.authority[i],
                cfg.absolute_margin[i],
                cfg.bound_accel_max[i],
            );
            if !(a.is_finite() && a > 0.0) {
                return Err(cfg_err(
                    &format!("authority[{i}]"),
                    "must be finite and > 0",
                ));
            }
            if !(d.is_finite() && d >= 0.0) {
                return Err(cfg_err(
                    &format!("absolute_margin[{i}]"),
                    "must be finite and ≥ 0",
                ));
            }
            if !(b.is_finite() && b >= 0.0) {
                return Err(cfg_err(
                    &format!("bound_accel_max[{i}]"),
                    "must be finite and ≥ 0",
                ));
            }
            let net = a * (1.0 - cfg.relative_margin) - d - b;
            if net <= 0.0 {
                return Err(cfg_err(
                    &format!("authority[{i}]"),
                    &format!(
                        "leaves no braking authority: A(1 − rel) − abs − B = {net} (A = {a}, rel = {}, abs = {d}, B = {b})",
                        cfg.relative_margin
                    ),
                ));
            }
            if let Some(&(lo, hi)) = cfg.torque_limits.get(i)
                && !(lo.is_finite() && hi.is_finite() && lo < hi)
            {
                return Err(cfg_err(
                    &format!("torque_limits[{i}]"),
                    "must be finite with lower < upper",
                ));
            }
        }
        Ok(Self {
            n,
            lo: vec![0.0; n],
            hi: vec![0.0; n],
            chol: vec![0.0; n * n],
            acc: vec![0.0; n],
            cfg,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SafetyConfig {
        &self.cfg
    }

    /// The net braking acceleration of joint `i`: `A(1 − rel) − abs − B`.
    pub fn net_brake(&self, i: usize) -> f64 {
        self.cfg.authority[i] * (1.0 - self.cfg.relative_margin)
            - self.cfg.absolute_margin[i]
            - self.cfg.bound_accel_max[i]
    }

    /// The admissible acceleration box `[a̲ᵢ, āᵢ]` of every joint at the
    /// state `(q, qd)` and `bounds` (one per joint), written into `lo` and
    /// `hi`; `lo[i] > hi[i]` when joint `i` is not viable. Errors: lengths,
    /// non-finite values, bounds moving faster than the configured
    /// `bound_accel_max`.
    pub fn admissible(
        &self,
        q: &[f64],
        qd: &[f64],
        bounds: &[JointBounds],
        lo: &mut [f64],
        hi: &mut [f64],
    ) -> Result<(), BlfError> {
        self.admissible_with(q, qd, bounds, None, lo, hi)
    }

    /// [`admissible`](Self::admissible) behind a first-order actuator lag
    /// (a DC motor's current): the box of the acceleration commanded for
    /// the **end** of the period, given [`Lagged`]: the acceleration the
    /// present currents already produce and the slew step `J·T`. Over the period the acceleration moves monotonically from
    /// `a_now` to the command; afterwards it can ramp by `step` per period
    /// to full braking (the assumptions of [`motor`]). `lo[i] > hi[i]` when
    /// joint `i` is not viable.
    pub fn admissible_lagged(
        &self,
        q: &[f64],
        qd: &[f64],
        bounds: &[JointBounds],
        lag: Lagged<'_>,
        lo: &mut [f64],
        hi: &mut [f64],
    ) -> Result<(), BlfError> {
        len_ok("length of a_now", lag.a_now.len(), self.n)?;
        len_ok("length of step", lag.step.len(), self.n)?;
        len_ok("length of current_margin", lag.current_margin.len(), self.n)?;
        for i in 0..self.n {
            if !lag.a_now[i].is_finite() {
                return Err(signal_err("non-finite a_now", i));
            }
            if !(lag.current_margin[i].is_finite() && lag.current_margin[i] >= 0.0) {
                return Err(signal_err("current_margin must be finite and ≥ 0", i));
            }
            if !(lag.step[i].is_finite() && lag.step[i] > lag.current_margin[i]) {
                return Err(signal_err("step must be finite and > current_margin", i));
            }
        }
        self.admissible_with(q, qd, bounds, Some(lag), lo, hi)
    }

    fn admissible_with(
        &self,
        q: &[f64],
        qd: &[f64],
        bounds: &[JointBounds],
        lag: Option<Lagged<'_>>,
        lo: &mut [f64],
        hi: &mut [f64],
    ) -> Result<(), BlfError> {
        let n = self.n;
        for (what, len) in [
            ("length of q", q.len()),
            ("length of qd", qd.len()),
            ("length of bounds", bounds.len()),
            ("length of lo", lo.len()),
            ("length of hi", hi.len()),
        ] {
            len_ok(what, len, n)?;
        }
        let (t, rel) = (self.cfg.period, self.cfg.relative_margin);
        for i in 0..n {
            if !(q[i].is_finite() && qd[i].is_finite()) {
                return Err(signal_err("non-finite q or qd", i));
            }
            // the commanded acceleration's realisation error adds the
            // current's tracking margin; the present one's does not
            let abs = self.cfg.absolute_margin[i];
            let cm = lag.map_or(0.0, |l| l.current_margin[i]);
            let abs_cmd = abs + cm;
            let a_max = self.cfg.authority[i];
            // the actuators' authority is a box too
            let (mut a_lo, mut a_hi) = (-a_max, a_max);
            if let Some(p) = bounds[i].position {
                if ![p.lower, p.upper, p.d_lower, p.d_upper, p.accel_bound]
                    .iter()
                    .all(|v| v.is_finite())
                {
                    return Err(signal_err("non-finite position bound", i));
                }
                if p.accel_bound > self.cfg.bound_accel_max[i] {
                    return Err(signal_err(
                        "position bound acceleration above bound_accel_max",
                        i,
                    ));
                }
                let brake = a_max * (1.0 - rel) - abs_cmd - p.accel_bound;
                if brake <= 0.0 {
                    // this sample's margins leave no braking authority
                    lo[i] = f64::INFINITY;
                    hi[i] = f64::NEG_INFINITY;
                    continue;
                }
                let (up, down) = (
                    (p.upper - q[i], p.d_upper - qd[i]),
                    (q[i] - p.lower, qd[i] - p.d_lower),
                );
                match lag {
                    None => {
                        let c_up = max_closing(up.0, up.1, t, brake);
                        let c_down = max_closing(down.0, down.1, t, brake);
                        // upper: g = b̄ − q, closing c = q̈ − b̈̄ ≤ a + rel|a| + abs + B
                        a_hi = a_hi.min(largest_command(c_up - p.accel_bound, rel, abs));
                        // lower: g = q − b̲, closing c = b̲̈ − q̈ ≤ −a + rel|a| + abs + B
                        a_lo = a_lo.max(-largest_command(c_down - p.accel_bound, rel, abs));
                    }
                    Some(l) => {
                        // the present closing, worst case, and the ramp to braking
                        let (a0, step) = (l.a_now[i], l.step[i] - cm);
                        let w = rel * a0.abs() + abs + p.accel_bound;
                        let side = |g: (f64, f64), c0: f64| {
                            ramped(a_max, step, |k| {
                                let c = max_closing_lagged(g.0, g.1, c0, t, k, brake);
                                largest_command(c - p.accel_bound, rel, abs_cmd)
                            })
                        };
                        a_hi = a_hi.min(side(up, a0 + w));
                        a_lo = a_lo.max(-side(down, -a0 + w));
                    }
                }
            }
            if let Some(v) = bounds[i].velocity {
                if ![v.lower, v.upper, v.rate_bound]
                    .iter()
                    .all(|x| x.is_finite())
                {
                    return Err(signal_err("non-finite velocity bound", i));
                }
                if v.rate_bound > self.cfg.bound_accel_max[i] {
                    return Err(signal_err("velocity bound rate above bound_accel_max", i));
                }
                // q̇ + (a + rel|a| + abs)T ≤ w̄ − ρT over the period (linear in s);
                // behind a lag, the rate of the velocity gap over the period
                // and the ramp to braking
                let (cmd_hi, cmd_lo) = match lag {
                    None => (
                        largest_command((v.upper - qd[i]) / t - v.rate_bound, rel, abs),
                        largest_command((qd[i] - v.lower) / t - v.rate_bound, rel, abs),
                    ),
                    Some(l) => {
                        let (a0, step) = (l.a_now[i], l.step[i] - cm);
                        let w = rel * a0.abs() + abs + v.rate_bound;
                        let side = |gap: f64, r0: f64| {
                            ramped(a_max, step, |k| {
                                let r = max_rate_lagged(gap, r0, t, k);
                                largest_command(r - v.rate_bound, rel, abs_cmd)
                            })
                        };
                        (
                            side(v.upper - qd[i], a0 + w),
                            side(qd[i] - v.lower, -a0 + w),
                        )
                    }
                };
                if qd[i] > v.upper || qd[i] < v.lower {
                    a_hi = f64::NEG_INFINITY;
                    a_lo = f64::INFINITY;
                } else {
                    a_hi = a_hi.min(cmd_hi);
                    a_lo = a_lo.max(-cmd_lo);
                }
            }
            if let Some(l) = lag {
                // one period's change of the current: |a₁ − a₀| ≤ J T
                a_hi = a_hi.min(l.a_now[i] + l.step[i]);
                a_lo = a_lo.max(l.a_now[i] - l.step[i]);
            }
            lo[i] = a_lo;
            hi[i] = a_hi;
        }
        Ok(())
    }

    /// Whether every joint has an admissible command at `(q, qd)`: the state
    /// can stop inside its bounds (the check of a start).
    pub fn viable(&self, q: &[f64], qd: &[f64], bounds: &[JointBounds]) -> Result<bool, BlfError> {
        // a check of a start, not of a control step: it may allocate
        let (mut lo, mut hi) = (vec![0.0; self.n], vec![0.0; self.n]);
        self.admissible(q, qd, bounds, &mut lo, &mut hi)?;
        Ok(lo.iter().zip(&hi).all(|(l, h)| l <= h))
    }

    /// Filters a nominal joint-acceleration command `a_nominal` into `a`.
    /// Errors for bad lengths or non-finite inputs; otherwise `a` is finite
    /// and the [`Status`] says what was done.
    pub fn filter_acceleration(
        &mut self,
        q: &[f64],
        qd: &[f64],
        bounds: &[JointBounds],
        a_nominal: &[f64],
        a: &mut [f64],
    ) -> Result<Status, BlfError> {
        len_ok("length of a_nominal", a_nominal.len(), self.n)?;
        len_ok("length of a", a.len(), self.n)?;
        let (mut lo, mut hi) = (std::mem::take(&mut self.lo), std::mem::take(&mut self.hi));
        let r = self.admissible(q, qd, bounds, &mut lo, &mut hi);
        let status = r.and_then(|()| project(a_nominal, &lo, &hi, &self.cfg.authority, a));
        self.lo = lo;
        self.hi = hi;
        status
    }

    /// Filters a nominal torque `tau_nominal` into `tau` for a robot with
    /// `M(q) q̈ + h(q, q̇) = τ`: `m` is `M` (n·n, row-major, symmetric
    /// positive definite) and `h` the bias forces, both from the caller's
    /// own model evaluation (the controller usually has them already). The
    /// nominal acceleration `M⁻¹(τ − h)` is projected onto the admissible
    /// box and mapped back; a torque beyond `torque_limits` is saturated
    /// and reported ([`Status::Saturated`]).
    #[allow(clippy::too_many_arguments)]
    pub fn filter_torque(
        &mut self,
        q: &[f64],
        qd: &[f64],
        bounds: &[JointBounds],
        m: &[f64],
        h: &[f64],
        tau_nominal: &[f64],
        tau: &mut [f64],
    ) -> Result<Status, BlfError> {
        let n = self.n;
        len_ok("length of m (n·n)", m.len(), n * n)?;
        len_ok("length of h", h.len(), n)?;
        len_ok("length of tau_nominal", tau_nominal.len(), n)?;
        len_ok("length of tau", tau.len(), n)?;
        for i in 0..n {
            if !(h[i].is_finite() && tau_nominal[i].is_finite()) {
                return Err(signal_err("non-finite h or tau_nominal", i));
            }
        }
        cholesky(m, n, &mut self.chol)?;
        // a_nominal = M⁻¹(τ − h), into tau as scratch
        for i in 0..n {
            tau[i] = tau_nominal[i] - h[i];
        }
        chol_solve(&self.chol, n, tau);
        let mut acc = std::mem::take(&mut self.acc);
        let status = self.filter_acceleration(q, qd, bounds, tau, &mut acc);
        let status = match status {
            Ok(s) => s,
            Err(e) => {
                self.acc = acc;
                return Err(e);
            }
        };
        let mut out = status;
        if status == Status::Nominal {
            tau.copy_from_slice(tau_nominal);
        } else {
            for i in 0..n {
                tau[i] = h[i] + (0..n).map(|j| m[i * n + j] * acc[j]).sum::<f64>();
            }
        }
        for (i, &(lo, hi)) in self.cfg.torque_limits.iter().enumerate() {
            if tau[i] < lo || tau[i] > hi {
                tau[i] = tau[i].clamp(lo, hi);
                if !matches!(out, Status::NotViable(_)) {
                    out = Status::Saturated(i);
                }
            }
        }
        self.acc = acc;
        Ok(out)
    }
}

/// The longest ramp to braking the lagged envelope considers (periods).
pub const MAX_RAMP: usize = 256;

/// The largest command behind a lag whose ramp to braking takes `k`
/// periods at `step` per period: over `k = 1, 2, …`, the bound of that
/// horizon (`bound(k)`, falling with `k`) capped by what ramps from the
/// command down to `−a_max` in `k` periods (`−a_max + k·step`, rising).
fn ramped(a_max: f64, step: f64, bound: impl Fn(f64) -> f64) -> f64 {
    let mut best = f64::NEG_INFINITY;
    for k in 1..=MAX_RAMP {
        let kf = k as f64;
        let a_k = bound(kf);
        let cap = -a_max + kf * step;
        best = best.max(a_k.min(cap));
        if cap >= a_k || cap >= a_max {
            break;
        }
    }
    best
}

/// The per-joint clamp of `nominal` onto `[lo, hi]`. Where the box is empty
/// the command is the least predicted violation within the authority
/// `[−A, A]`: full authority away from a side that cannot be kept at all
/// (its limit is infinite), else the middle of the two crossed limits.
fn project(
    nominal: &[f64],
    lo: &[f64],
    hi: &[f64],
    authority: &[f64],
    a: &mut [f64],
) -> Result<Status, BlfError> {
    let mut clamped = 0;
    let mut not_viable = None;
    for i in 0..nominal.len() {
        let x = nominal[i];
        if !x.is_finite() {
            return Err(signal_err("non-finite nominal command", i));
        }
        if lo[i] > hi[i] {
            not_viable.get_or_insert(i);
            let m = authority[i];
            a[i] = if hi[i] == f64::NEG_INFINITY {
                -m
            } else if lo[i] == f64::INFINITY {
                m
            } else {
                (0.5 * (lo[i] + hi[i])).clamp(-m, m)
            };
        } else if x > hi[i] {
            a[i] = hi[i];
            clamped += 1;
        } else if x < lo[i] {
            a[i] = lo[i];
            clamped += 1;
        } else {
            a[i] = x;
        }
    }
    Ok(match not_viable {
        Some(i) => Status::NotViable(i),
        None if clamped > 0 => Status::Filtered(clamped),
        None => Status::Nominal,
    })
}

/// The lower Cholesky factor of the n×n row-major `m` into `l`. Written
/// here on slices because the filter has no model (shri-dynamics'
/// `mass_matrix_solve` needs one and is an optional dependency of this
/// crate) and must not allocate (nalgebra's `DMatrix` factorisation does).
fn cholesky(m: &[f64], n: usize, l: &mut [f64]) -> Result<(), BlfError> {
    for i in 0..n {
        for j in 0..=i {
            let mut s = m[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                if !(s.is_finite() && s > 0.0) {
                    return Err(signal_err("mass matrix not positive definite", i));
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
        for j in i + 1..n {
            l[i * n + j] = 0.0;
        }
    }
    Ok(())
}

/// Solves `L Lᵀ x = b` in place.
fn chol_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

fn cfg_err(field: &str, reason: &str) -> BlfError {
    BlfError::Config(ConfigError::new(field, reason))
}

fn signal_err(what: &'static str, joint: usize) -> BlfError {
    BlfError::FilterInput { what, joint }
}

/// `len == n`, or an error naming the input (and `n` as its joint field).
fn len_ok(what: &'static str, len: usize, n: usize) -> Result<(), BlfError> {
    if len == n {
        Ok(())
    } else {
        Err(BlfError::FilterInput { what, joint: n })
    }
}
