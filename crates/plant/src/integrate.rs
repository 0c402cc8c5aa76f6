//! ODE integrators working in preallocated buffers: fixed-step classical
//! Runge–Kutta (RK4) and adaptive Dormand–Prince 5(4) with error control.
//!
//! A right-hand side is any `FnMut(t, x, dx) -> Result<(), SimError>`; a
//! non-finite derivative ends the integration with an error naming the
//! entry and the time.

use crate::error::{SimError, check_finite};

/// Classical fourth-order Runge–Kutta; local error O(h⁵), global O(h⁴).
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
    /// Buffers for a state of dimension `n`.
    pub fn new(n: usize) -> Self {
        Self {
            k1: vec![0.0; n],
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            tmp: vec![0.0; n],
        }
    }

    /// Advances `x` from `t` to `t + h` in place.
    ///
    /// # Errors
    /// Whatever `f` returns, and [`SimError::NonFinite`] for a non-finite
    /// derivative (`"dx"`) or result (`"x"`).
    pub fn step<F>(&mut self, f: &mut F, t: f64, h: f64, x: &mut [f64]) -> Result<(), SimError>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), SimError>,
    {
        let n = x.len();
        f(t, x, &mut self.k1)?;
        check_finite("dx", t, &self.k1)?;
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k1[i];
        }
        f(t + 0.5 * h, &self.tmp, &mut self.k2)?;
        check_finite("dx", t + 0.5 * h, &self.k2)?;
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k2[i];
        }
        f(t + 0.5 * h, &self.tmp, &mut self.k3)?;
        check_finite("dx", t + 0.5 * h, &self.k3)?;
        for i in 0..n {
            self.tmp[i] = x[i] + h * self.k3[i];
        }
        f(t + h, &self.tmp, &mut self.k4)?;
        check_finite("dx", t + h, &self.k4)?;
        for i in 0..n {
            x[i] += h / 6.0 * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
        check_finite("x", t + h, x)
    }
}

/// Settings of [`DormandPrince54`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DormandPrinceConfig {
    /// Relative tolerance per component.
    pub rtol: f64,
    /// Absolute tolerance per component.
    pub atol: f64,
    /// First trial step (s).
    pub h_init: f64,
    /// Smallest step before giving up (s).
    pub h_min: f64,
    /// Largest step (s).
    pub h_max: f64,
}

impl DormandPrinceConfig {
    /// Tolerances `rtol`, `atol` with `h_init = 1e-4`, `h_min = 1e-12`, `h_max = 0.1` s.
    pub fn with_tolerances(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol,
            h_init: 1e-4,
            h_min: 1e-12,
            h_max: 0.1,
        }
    }

    fn validate(&self) -> Result<(), SimError> {
        let bad = |field: &str, v: f64| {
            SimError::Config(shri_core::ConfigError::new(
                field,
                format!("{v} must be positive and finite"),
            ))
        };
        for (field, v) in [
            ("rtol", self.rtol),
            ("atol", self.atol),
            ("h_init", self.h_init),
            ("h_min", self.h_min),
            ("h_max", self.h_max),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(bad(field, v));
            }
        }
        if self.h_min > self.h_max {
            return Err(SimError::Config(shri_core::ConfigError::new(
                "h_min",
                format!("{} > h_max {}", self.h_min, self.h_max),
            )));
        }
        Ok(())
    }
}

// Dormand & Prince (1980), RK5(4)7M: nodes, coefficients, 5th-order weights
// (= last row, FSAL) and the difference to the embedded 4th-order weights.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Counters of an adaptive integration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
}

/// Adaptive Dormand–Prince 5(4) with the usual mixed error norm
/// `‖e_i / (atol + rtol·max(|x_i|, |x̂_i|))‖_rms ≤ 1` and step control
/// `h ← h · clamp(0.9 err^(−1/5), 0.2, 5)`; first-same-as-last.
#[derive(Debug, Clone)]
pub struct DormandPrince54 {
    cfg: DormandPrinceConfig,
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    x5: Vec<f64>,
    h: f64,
    /// Counters since construction.
    pub stats: Stats,
}

impl DormandPrince54 {
    /// Buffers for a state of dimension `n`.
    ///
    /// # Errors
    /// [`SimError::Config`] for a non-positive tolerance or step bound.
    pub fn new(n: usize, cfg: DormandPrinceConfig) -> Result<Self, SimError> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            k: std::array::from_fn(|_| vec![0.0; n]),
            tmp: vec![0.0; n],
            x5: vec![0.0; n],
            h: cfg.h_init,
            stats: Stats::default(),
        })
    }

    /// Advances `x` from `t0` to exactly `t1` (the last step is shortened).
    ///
    /// # Errors
    /// Whatever `f` returns, [`SimError::NonFinite`], and
    /// [`SimError::StepTooSmall`] when the error cannot be controlled.
    pub fn integrate<F>(
        &mut self,
        f: &mut F,
        t0: f64,
        t1: f64,
        x: &mut [f64],
    ) -> Result<(), SimError>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), SimError>,
    {
        self.integrate_observed(f, t0, t1, x, &mut |_, _| {})
    }

    /// As [`integrate`](Self::integrate), calling `on_step(t, x)` after
    /// every accepted step (the state between output times, e.g. to judge
    /// a constraint between samples).
    ///
    /// # Errors
    /// As [`integrate`](Self::integrate).
    pub fn integrate_observed<F, O>(
        &mut self,
        f: &mut F,
        t0: f64,
        t1: f64,
        x: &mut [f64],
        on_step: &mut O,
    ) -> Result<(), SimError>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), SimError>,
        O: FnMut(f64, &[f64]),
    {
        let n = x.len();
        let mut t = t0;
        f(t, x, &mut self.k[0])?;
        self.stats.evaluations += 1;
        check_finite("dx", t, &self.k[0])?;
        while t < t1 {
            let mut h = self.h.min(self.cfg.h_max);
            let last = t + h >= t1;
            if last {
                h = t1 - t;
            }
            for s in 1..7 {
                for i in 0..n {
                    let mut acc = 0.0;
                    for (j, a) in A[s].iter().enumerate().take(s) {
                        acc += a * self.k[j][i];
                    }
                    self.tmp[i] = x[i] + h * acc;
                }
                f(t + C[s] * h, &self.tmp, &mut self.k[s])?;
                self.stats.evaluations += 1;
                check_finite("dx", t + C[s] * h, &self.k[s])?;
                if s == 6 {
                    self.x5.copy_from_slice(&self.tmp);
                }
            }
            // the 7th stage was evaluated at the 5th-order solution (FSAL)
            let mut err2 = 0.0;
            for i in 0..n {
                let mut e = 0.0;
                for (j, ej) in E.iter().enumerate() {
                    e += ej * self.k[j][i];
                }
                let sc = self.cfg.atol + self.cfg.rtol * x[i].abs().max(self.x5[i].abs());
                err2 += (h * e / sc).powi(2);
            }
            let err = (err2 / n.max(1) as f64).sqrt();
            let factor = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            if err <= 1.0 {
                t = if last { t1 } else { t + h };
                x.copy_from_slice(&self.x5);
                self.k.swap(0, 6);
                self.stats.accepted += 1;
                on_step(t, x);
                if !last {
                    self.h = h * factor;
                }
            } else {
                self.stats.rejected += 1;
                self.h = h * factor.min(1.0);
                if self.h < self.cfg.h_min {
                    return Err(SimError::StepTooSmall {
                        t,
                        h: self.h,
                        h_min: self.cfg.h_min,
                    });
                }
            }
        }
        check_finite("x", t1, x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ẋ = [x₂, −x₁]: x(t) = [cos t, −sin t].
    fn oscillator(_t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), SimError> {
        dx[0] = x[1];
        dx[1] = -x[0];
        Ok(())
    }

    #[test]
    fn rk4_converges_at_fourth_order() {
        let mut errs = Vec::new();
        for steps in [50usize, 100, 200, 400] {
            let h = 5.0 / steps as f64;
            let mut rk = Rk4::new(2);
            let mut x = [1.0, 0.0];
            for k in 0..steps {
                rk.step(&mut oscillator, k as f64 * h, h, &mut x).unwrap();
            }
            errs.push(((x[0] - 5f64.cos()).powi(2) + (x[1] + 5f64.sin()).powi(2)).sqrt());
        }
        for w in errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(
                (order - 4.0).abs() < 0.1,
                "observed order {order} ({errs:?})"
            );
        }
    }

    #[test]
    fn dormand_prince_meets_its_tolerance_and_lands_on_t1() {
        for tol in [1e-6, 1e-9, 1e-12] {
            let mut dp =
                DormandPrince54::new(2, DormandPrinceConfig::with_tolerances(tol, tol)).unwrap();
            let mut x = [1.0, 0.0];
            dp.integrate(&mut oscillator, 0.0, 10.0, &mut x).unwrap();
            let err = ((x[0] - 10f64.cos()).powi(2) + (x[1] + 10f64.sin()).powi(2)).sqrt();
            // global error accumulates over ~steps; allow two decades
            assert!(
                err < 100.0 * tol,
                "tol {tol}: error {err:e}, {:?}",
                dp.stats
            );
        }
    }

    #[test]
    fn non_finite_derivatives_are_named() {
        let mut blow = |t: f64, _x: &[f64], dx: &mut [f64]| -> Result<(), SimError> {
            dx[0] = if t > 0.5 { f64::NAN } else { 1.0 };
            Ok(())
        };
        let mut rk = Rk4::new(1);
        let mut x = [0.0];
        let mut res = Ok(());
        for k in 0..100 {
            res = rk.step(&mut blow, k as f64 * 0.01, 0.01, &mut x);
            if res.is_err() {
                break;
            }
        }
        assert!(matches!(
            res,
            Err(SimError::NonFinite {
                signal: "dx",
                index: 0,
                ..
            })
        ));
        let mut dp =
            DormandPrince54::new(1, DormandPrinceConfig::with_tolerances(1e-8, 1e-8)).unwrap();
        let mut x = [0.0];
        assert!(matches!(
            dp.integrate(&mut blow, 0.0, 1.0, &mut x),
            Err(SimError::NonFinite { .. })
        ));
        assert!(matches!(
            DormandPrince54::new(1, DormandPrinceConfig::with_tolerances(-1.0, 1e-8)),
            Err(SimError::Config(_))
        ));
    }
}
