//! Constraint metrics between samples. The trace has a row per sample (or
//! output period); a joint that crosses its constraint and comes back
//! between two rows shows only in the plant's integrator steps. A
//! [`Worst`] keeps, per joint, the largest value of a constraint ratio
//! (`|ξ|`, `|q̇|/k_v`: 1 is the constraint) over every integrator step of
//! the run, through a [`shri_plant::Monitor`].

use std::sync::{Arc, Mutex, PoisonError};

use shri_plant::{Metrics, Monitor};

/// The per-joint maxima a [`Worst::monitor`] collects.
#[derive(Debug, Clone)]
pub struct Worst {
    max: Arc<Mutex<Vec<f64>>>,
}

impl Worst {
    /// For `n` joints, all maxima 0.
    pub fn new(n: usize) -> Self {
        Self {
            max: Arc::new(Mutex::new(vec![0.0; n])),
        }
    }

    /// A monitor that calls `ratio(t, x, out)` at every integrator step
    /// (`out`: one ratio per joint) and keeps each joint's largest. A
    /// non-finite ratio is kept as `f64::MAX` (a constraint no longer
    /// measurable is not held; JSON has no ∞). Allocates only here, not per step.
    pub fn monitor<F>(&self, mut ratio: F) -> Monitor
    where
        F: FnMut(f64, &[f64], &mut [f64]) + Send + 'static,
    {
        let max = Arc::clone(&self.max);
        let n = self.values().len();
        let mut out = vec![0.0; n];
        Box::new(move |t, x| {
            ratio(t, x, &mut out);
            let mut m = max.lock().unwrap_or_else(PoisonError::into_inner);
            for (m, v) in m.iter_mut().zip(&out) {
                let v = if v.is_finite() { v.abs() } else { f64::MAX };
                *m = m.max(v);
            }
        })
    }

    /// Each joint's largest ratio so far.
    pub fn values(&self) -> Vec<f64> {
        self.max
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    /// Folds the step maxima into `metrics`: `{key}_{j}` and `{key}` become
    /// the larger of what the rows gave and what the steps gave, and the
    /// rows' own values stay as `{key}_at_rows` (so that a report can show
    /// what sampling the trace alone would have missed).
    pub fn fold_into(&self, metrics: &mut Metrics, key: &str) {
        let steps = self.values();
        if let Some(rows) = metrics.get(key) {
            metrics.insert(format!("{key}_at_rows"), rows);
        }
        let mut all = metrics.get(key).unwrap_or(0.0);
        for (j, s) in steps.iter().enumerate() {
            let k = format!("{key}_{j}");
            let v = metrics.get(&k).unwrap_or(0.0).max(*s);
            metrics.insert(k, v);
            all = all.max(v);
        }
        metrics.insert(
            format!("{key}_over_steps"),
            steps.iter().copied().fold(0.0, f64::max),
        );
        metrics.insert(key, all);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_ratio_per_joint_is_kept_and_folded() {
        let w = Worst::new(2);
        let mut m = w.monitor(|t, x, out| {
            out[0] = x[0] * t;
            out[1] = if t > 1.5 { f64::NAN } else { -x[1] };
        });
        m(1.0, &[0.5, 0.2]);
        m(0.5, &[0.9, -0.4]);
        assert_eq!(w.values(), [0.5, 0.4]);
        let mut metrics = Metrics::default();
        metrics.insert("r_0", 0.7);
        metrics.insert("r_1", 0.1);
        metrics.insert("r", 0.7);
        w.fold_into(&mut metrics, "r");
        assert_eq!(metrics.get("r_0"), Some(0.7));
        assert_eq!(metrics.get("r_1"), Some(0.4));
        assert_eq!(metrics.get("r_at_rows"), Some(0.7));
        assert_eq!(metrics.get("r_over_steps"), Some(0.5));
        assert_eq!(metrics.get("r"), Some(0.7));
        // a ratio that stopped being finite reads as crossed
        m(2.0, &[0.0, 0.0]);
        w.fold_into(&mut metrics, "r");
        assert_eq!(metrics.get("r"), Some(f64::MAX));
    }
}
