//! What the filter did over a run, and the time-delay estimate of the
//! realisation residual it can run on (`estimate = "time-delay"`,
//! [`shri_blf::ResidualEstimate`]).

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use serde::Deserialize;
use shri_blf::{BlfError, Motor, ResidualEstimate, Status, VoltageEstimate};

/// What the filter's model is corrected by, `[safety] estimate`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Estimate {
    /// Nothing: the margins cover the whole realisation error (default).
    #[default]
    None,
    /// The last period's measured residual ([`ResidualEstimate`]): the
    /// margins cover its change from one period to the next.
    TimeDelay,
}

/// What the filter did over a run (shared with the runner, which reads it
/// into the metrics).
#[derive(Debug, Default)]
pub struct FilterStats {
    /// With motors, the back-EMF's share added to each absolute margin.
    pub(super) back_emf: std::sync::OnceLock<Vec<f64>>,
    calls: AtomicU64,
    active: AtomicU64,
    not_viable: AtomicU64,
    saturated: AtomicU64,
    /// With the time-delay estimate: per joint, the largest change of the
    /// estimate from one sample to the next, the largest estimate, and the
    /// absolute margins they are judged against.
    residual: Mutex<Option<Residuals>>,
}

#[derive(Debug, Clone)]
struct Residuals {
    /// Samples not one period after the last (the history was restarted).
    restarts: u64,
    change: Vec<f64>,
    peak: Vec<f64>,
    margin: Vec<f64>,
    /// With motors, the voltage side.
    voltage: Option<VoltageRecord>,
}

/// The voltage residual's largest change (V), what it does to the
/// acceleration through the current over a period (rad/s²), its largest
/// magnitude (V), and the current margins.
#[derive(Debug, Clone)]
struct VoltageRecord {
    change: Vec<f64>,
    effect: Vec<f64>,
    peak: Vec<f64>,
    margin: Vec<f64>,
}

impl Residuals {
    /// Copies the maxima into `dst` (of the same shape) without allocating.
    fn copy_into(&self, dst: &mut Residuals) {
        dst.restarts = self.restarts;
        dst.change.copy_from_slice(&self.change);
        dst.peak.copy_from_slice(&self.peak);
        if let (Some(a), Some(b)) = (&self.voltage, &mut dst.voltage) {
            b.change.copy_from_slice(&a.change);
            b.effect.copy_from_slice(&a.effect);
            b.peak.copy_from_slice(&a.peak);
        }
    }
}

impl FilterStats {
    pub(super) fn count(&self, s: Status) {
        self.calls.fetch_add(1, Ordering::Relaxed);
        if s.active() {
            self.active.fetch_add(1, Ordering::Relaxed);
        }
        match s {
            Status::NotViable(_) => {
                self.not_viable.fetch_add(1, Ordering::Relaxed);
            }
            Status::Saturated(_) => {
                self.saturated.fetch_add(1, Ordering::Relaxed);
            }
            _ => {}
        }
    }

    /// `filter_active_fraction` (the share of controller outputs the filter
    /// changed), `filter_calls`, `filter_not_viable` and `filter_saturated`
    /// (samples where an assumption failed) into `m`; with the time-delay
    /// estimate, `filter_residual_change_<j>` (the largest change of the
    /// estimate between samples, rad/s²), `filter_residual_peak_<j>` (its
    /// largest magnitude) and `filter_residual_change_ratio` (the largest
    /// change over its joint's `absolute_margin`: above 1, the margin's
    /// assumption failed somewhere in the run; below 1 is necessary, not
    /// sufficient: it compares consecutive periods' means, the assumption
    /// is pointwise), `filter_estimate_restarts` (samples not one period
    /// after the last, where the estimates started again); with motors also
    /// `filter_voltage_residual_change_<j>` (V), `filter_voltage_residual_peak_<j>`,
    /// `filter_current_error_<j>` (the change's share of the current's
    /// tracking error over a period, `K_N |Δô| (1 − e^{−T/τₑ}) / R` through
    /// `|M⁻¹|`, rad/s²) and `filter_current_error_ratio` (over
    /// `current_margin`, which covers the model's drift besides: a ratio
    /// below 1 is necessary, not sufficient).
    pub fn insert_into(&self, m: &mut shri_plant::Metrics) {
        let calls = self.calls.load(Ordering::Relaxed);
        let active = self.active.load(Ordering::Relaxed);
        m.insert("filter_calls", calls as f64);
        m.insert(
            "filter_active_fraction",
            if calls == 0 {
                0.0
            } else {
                active as f64 / calls as f64
            },
        );
        m.insert(
            "filter_not_viable",
            self.not_viable.load(Ordering::Relaxed) as f64,
        );
        m.insert(
            "filter_saturated",
            self.saturated.load(Ordering::Relaxed) as f64,
        );
        for (j, e) in self.back_emf.get().into_iter().flatten().enumerate() {
            m.insert(format!("filter_back_emf_margin_{j}"), *e);
        }
        let residual = self.residual.lock().map(|r| r.clone()).ok().flatten();
        if let Some(r) = residual {
            let mut ratio = 0.0f64;
            for j in 0..r.change.len() {
                m.insert(format!("filter_residual_change_{j}"), r.change[j]);
                m.insert(format!("filter_residual_peak_{j}"), r.peak[j]);
                ratio = ratio.max(over(r.change[j], r.margin[j]));
            }
            m.insert("filter_residual_change_ratio", ratio);
            m.insert("filter_estimate_restarts", r.restarts as f64);
            if let Some(v) = &r.voltage {
                let mut ratio = 0.0f64;
                for j in 0..v.change.len() {
                    m.insert(format!("filter_voltage_residual_change_{j}"), v.change[j]);
                    m.insert(format!("filter_voltage_residual_peak_{j}"), v.peak[j]);
                    m.insert(format!("filter_current_error_{j}"), v.effect[j]);
                    ratio = ratio.max(over(v.effect[j], v.margin[j]));
                }
                m.insert("filter_current_error_ratio", ratio);
            }
        }
    }
}

/// `x / margin`, `+∞` for a positive `x` over a zero margin (never NaN,
/// which `f64::max` would drop).
fn over(x: f64, margin: f64) -> f64 {
    if margin > 0.0 {
        x / margin
    } else if x > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// The estimate in the loop: the torque that acted, the compensated bias
/// forces, and the record of the estimate's changes.
#[derive(Debug)]
pub(super) struct Tde {
    est: ResidualEstimate,
    /// With motors: the voltage side, its last value, and scratch.
    volt: Option<(VoltageEstimate, Vec<f64>, Vec<f64>)>,
    /// The torque at the start of the period that is ending.
    tau_start: Vec<f64>,
    tau_mean: Vec<f64>,
    last: Vec<f64>,
    /// The mean torque's weights on the period's start and end.
    weights: (f64, f64),
    /// `h − M r̂`, for the filter.
    pub(super) h_c: Vec<f64>,
    record: Residuals,
    started: bool,
    period: f64,
    /// The last sample's time.
    last_t: Option<f64>,
}

impl Tde {
    /// `motors` with their filter's `decay = e^{−T/τₑ}` (the current's
    /// path is exponential) and current margins; `None` for a held torque.
    pub(super) fn new(
        n: usize,
        period: f64,
        margin: &[f64],
        motors: Option<(&[Motor], f64, &[f64])>,
    ) -> Result<Self, BlfError> {
        let weights = match motors {
            Some((_, d, _)) => ResidualEstimate::exponential_weights(d)?,
            None => (0.5, 0.5),
        };
        let volt = match motors {
            Some((m, ..)) => Some((VoltageEstimate::new(m, period)?, vec![0.0; n], vec![0.0; n])),
            None => None,
        };
        Ok(Self {
            est: ResidualEstimate::new(n, period)?,
            volt,
            tau_start: vec![0.0; n],
            tau_mean: vec![0.0; n],
            last: vec![0.0; n],
            weights,
            h_c: vec![0.0; n],
            record: Residuals {
                restarts: 0,
                change: vec![0.0; n],
                peak: vec![0.0; n],
                margin: margin.to_vec(),
                voltage: motors.map(|(_, _, c)| VoltageRecord {
                    change: vec![0.0; n],
                    effect: vec![0.0; n],
                    peak: vec![0.0; n],
                    margin: c.to_vec(),
                }),
            },
            started: false,
            period,
            last_t: None,
        })
    }

    /// Publishes the (empty) record into `stats`, once at setup: every
    /// later update copies into it without allocating.
    pub(super) fn publish(&self, stats: &FilterStats) {
        if let Ok(mut g) = stats.residual.lock() {
            *g = Some(self.record.clone());
        }
    }

    /// Sample `k` at `t`: the speed, the torque acting just before the sample
    /// (the held command, or `K_N I`), with motors the currents, the
    /// model's `m` and `h`; computes [`h_c`](Self::h_c) and the voltage
    /// offset and records the estimates' changes into `stats`. Allocates
    /// nothing.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn step(
        &mut self,
        t: f64,
        qd: &[f64],
        tau_before: &[f64],
        current: Option<&[f64]>,
        m: &[f64],
        h: &[f64],
        stats: &FilterStats,
    ) -> Result<(), BlfError> {
        let n = self.tau_mean.len();
        // the estimates assume one period since the last sample (a loop
        // that skipped or repeated a sample — a bridge's gap, a rerun —
        // restarts them: the next period runs without an estimate again)
        if let Some(t0) = self.last_t
            && ((t - t0) - self.period).abs() > 1e-6 * self.period
        {
            self.est.reset();
            if let Some((v, ..)) = &mut self.volt {
                v.reset();
            }
            self.started = false;
            self.record.restarts += 1;
        }
        self.last_t = Some(t);
        for i in 0..n {
            self.tau_mean[i] = self.weights.0 * self.tau_start[i] + self.weights.1 * tau_before[i];
        }
        let ready = self.est.update(qd, &self.tau_mean, m, h)?;
        self.est.compensate(m, h, &mut self.h_c)?;
        if let (Some((v, last, scratch)), Some(c)) = (&mut self.volt, current) {
            // the acceleration at the sample, for the speed's path: the
            // model's for the measured torque, corrected by the estimate
            if ready {
                for i in 0..n {
                    scratch[i] = tau_before[i] - self.h_c[i];
                }
                self.est.solve(scratch)?;
            }
            if v.update(c, qd, ready.then_some(&scratch[..]))? && ready {
                let o = v.offset();
                if let Some(rec) = &mut self.record.voltage {
                    for j in 0..n {
                        rec.peak[j] = rec.peak[j].max(o[j].abs());
                        scratch[j] = o[j] - last[j];
                    }
                    // the first voltage estimate is the residual itself,
                    // its change from zero: not a change over a period
                    if self.started {
                        v.current_error(scratch)?;
                        for j in 0..n {
                            rec.change[j] = rec.change[j].max((o[j] - last[j]).abs());
                        }
                        self.est.through_inverse(scratch, last)?;
                        for j in 0..n {
                            rec.effect[j] = rec.effect[j].max(last[j]);
                        }
                    }
                }
                last.copy_from_slice(o);
            }
        }
        if ready {
            let r = self.est.residual();
            for j in 0..r.len() {
                // the first estimate's change is the residual itself: the
                // first period ran without one (an assumption of its own)
                if self.started {
                    let c = (r[j] - self.last[j]).abs();
                    self.record.change[j] = self.record.change[j].max(c);
                }
                self.record.peak[j] = self.record.peak[j].max(r[j].abs());
            }
            self.last.copy_from_slice(r);
            self.started = true;
            if let Ok(mut g) = stats.residual.lock()
                && let Some(rec) = &mut *g
            {
                self.record.copy_into(rec);
            }
        }
        Ok(())
    }

    /// The voltage offset to give the filter (with motors).
    pub(super) fn offset(&self) -> Option<&[f64]> {
        self.volt.as_ref().map(|(v, ..)| v.offset())
    }

    /// The torque acting just after the sample (the new held command, or
    /// `K_N I` again: a current is continuous) and, with motors, the
    /// voltage sent.
    pub(super) fn applied(&mut self, tau_after: &[f64], sent: &[f64]) -> Result<(), BlfError> {
        self.tau_start.copy_from_slice(tau_after);
        match &mut self.volt {
            Some((v, ..)) => v.sent(sent),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sample not one period after the last restarts the estimates (and
    /// is counted); one period apart they run on.
    #[test]
    fn a_gap_between_samples_restarts_the_estimates() {
        let stats = FilterStats::default();
        let mut tde = Tde::new(2, 1e-3, &[1.0, 1.0], None).unwrap();
        tde.publish(&stats);
        let (m, h) = ([1.0, 0.0, 0.0, 1.0], [0.0, 0.0]);
        for (k, t) in [0.0, 1e-3, 2e-3, 4e-3, 5e-3].into_iter().enumerate() {
            let qd = [0.5 * t, 0.0];
            tde.step(t, &qd, &[0.0, 0.0], None, &m, &h, &stats).unwrap();
            tde.applied(&[0.0, 0.0], &[0.0, 0.0]).unwrap();
            // after the gap (t = 4 ms) the estimate is zero again
            if k == 3 {
                assert_eq!(tde.est.residual(), &[0.0, 0.0]);
            }
        }
        assert_eq!(tde.record.restarts, 1);
        // the history runs on after the restart: 0.5 rad/s² measured
        assert!(
            (tde.est.residual()[0] - 0.5).abs() < 1e-9,
            "{:?}",
            tde.est.residual()
        );
        let mut out = shri_plant::Metrics::default();
        stats.insert_into(&mut out);
        assert_eq!(out.get("filter_estimate_restarts"), Some(1.0));
    }
}
