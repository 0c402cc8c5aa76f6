//! Certified intervals along a trajectory: the boxes derived on a time
//! grid ([`WorkspaceLimits::tabulate`]) and smoothed into a
//! [`WorkspaceBounds`], the [`BoundSource`] of the chapter-2 controller.

use shri_core::{Reference, ReferenceSource};

use super::{WorkspaceError, WorkspaceLimits};
use crate::bounds::{BoundLaw, BoundSource, Interval};

impl WorkspaceLimits {
    /// Derives the intervals on a grid along `reference` over `[t0, tf]`
    /// with spacing `dt`, and smooths them into a [`WorkspaceBounds`]
    /// (`window ≥ 1` cells each side for the sliding extremum), optionally
    /// intersected with (2.45) laws per joint (`funnel`, centred on the
    /// reference).
    ///
    /// # Errors
    /// As [`derive`](Self::derive) at any grid point (naming the time);
    /// [`WorkspaceError::Grid`] when the reference leaves its own smoothed
    /// interval (a grid too coarse for the motion); `Config` for bad
    /// `t0, tf, dt, window` or a funnel of the wrong size.
    pub fn tabulate(
        &mut self,
        reference: &dyn ReferenceSource,
        t0: f64,
        tf: f64,
        dt: f64,
        window: usize,
        funnel: Option<Vec<BoundLaw>>,
    ) -> Result<WorkspaceBounds, WorkspaceError> {
        let n = self.n_joints();
        let cfg = |field: &str, reason: String| {
            WorkspaceError::Config(shri_core::ConfigError::new(field, reason))
        };
        if !(t0.is_finite() && tf.is_finite() && tf > t0 && dt.is_finite() && dt > 0.0) {
            return Err(cfg("grid", format!("t0 = {t0}, tf = {tf}, dt = {dt}")));
        }
        if window == 0 {
            return Err(cfg("window", "at least 1 cell".into()));
        }
        if reference.n_channels() != n {
            return Err(cfg(
                "reference",
                format!("{} channels for {n} joints", reference.n_channels()),
            ));
        }
        if let Some(f) = &funnel
            && f.len() != n
        {
            return Err(cfg("funnel", format!("{} laws for {n} joints", f.len())));
        }
        let cells = ((tf - t0) / dt).ceil() as usize;
        let nodes = cells + 1;
        let mut r = Reference::new(n);
        let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
        let mut node_lo = vec![vec![0.0; nodes]; n];
        let mut node_hi = vec![vec![0.0; nodes]; n];
        for k in 0..nodes {
            let t = t0 + k as f64 * dt;
            reference.eval(t, &mut r);
            self.derive(&r.pos, &mut lo, &mut hi)
                .map_err(|e| WorkspaceError::Along {
                    t,
                    source: Box::new(e),
                })?;
            for i in 0..n {
                node_lo[i][k] = lo[i];
                node_hi[i][k] = hi[i];
            }
        }
        // cells: the intersection of the boxes at their two ends
        let mut m_lo = vec![vec![0.0; nodes]; n];
        let mut m_hi = vec![vec![0.0; nodes]; n];
        for i in 0..n {
            let cell_lo: Vec<f64> = (0..cells)
                .map(|k| node_lo[i][k].max(node_lo[i][k + 1]))
                .collect();
            let cell_hi: Vec<f64> = (0..cells)
                .map(|k| node_hi[i][k].min(node_hi[i][k + 1]))
                .collect();
            for k in 0..nodes {
                let from = k.saturating_sub(window);
                let to = (k + window).min(cells); // exclusive
                let (mut a, mut b) = (f64::NEG_INFINITY, f64::INFINITY);
                for c in from..to {
                    a = a.max(cell_lo[c]);
                    b = b.min(cell_hi[c]);
                }
                m_lo[i][k] = a;
                m_hi[i][k] = b;
            }
        }
        let bounds = WorkspaceBounds {
            t0,
            dt,
            lower: m_lo,
            upper: m_hi,
            funnel,
        };
        // the reference must stay strictly inside: nodes and cell midpoints
        let mut out = vec![Interval::default(); n];
        for k in 0..2 * cells + 1 {
            let t = (t0 + 0.5 * k as f64 * dt).min(tf);
            reference.eval(t, &mut r);
            bounds.eval(t, &r, &mut out);
            for (i, iv) in out.iter().enumerate() {
                if !iv.contains(r.pos[i]) {
                    return Err(WorkspaceError::Grid {
                        t,
                        joint: i,
                        q_d: r.pos[i],
                        lower: iv.lower,
                        upper: iv.upper,
                    });
                }
            }
        }
        Ok(bounds)
    }
}

/// Certified joint intervals along a trajectory, smoothed (C¹) and never
/// outside the certified boxes; optionally intersected with (2.45) laws.
/// A [`BoundSource`] for the chapter-2 controller. Evaluating allocates
/// nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkspaceBounds {
    t0: f64,
    dt: f64,
    /// Per joint, node values of the lower ends.
    lower: Vec<Vec<f64>>,
    /// Per joint, node values of the upper ends.
    upper: Vec<Vec<f64>>,
    funnel: Option<Vec<BoundLaw>>,
}

impl WorkspaceBounds {
    /// The geometric interval alone (no funnel) of joint `i` at `t`:
    /// `(lower, upper, d_lower, d_upper)`.
    pub fn geometric(&self, i: usize, t: f64) -> (f64, f64, f64, f64) {
        let nodes = self.lower[i].len();
        let s = ((t - self.t0) / self.dt).clamp(0.0, (nodes - 1) as f64);
        let k = (s.floor() as usize).min(nodes.saturating_sub(2));
        let f = s - k as f64;
        let (sm, dsm) = (f * f * (3.0 - 2.0 * f), 6.0 * f * (1.0 - f) / self.dt);
        let inside = t > self.t0 && t < self.t0 + (nodes - 1) as f64 * self.dt;
        let blend = |v: &[f64]| {
            if nodes < 2 {
                return (v[0], 0.0);
            }
            let (a, b) = (v[k], v[k + 1]);
            (a + (b - a) * sm, if inside { (b - a) * dsm } else { 0.0 })
        };
        let (lo, dlo) = blend(&self.lower[i]);
        let (hi, dhi) = blend(&self.upper[i]);
        (lo, hi, dlo, dhi)
    }

    /// Number of grid nodes.
    pub fn n_nodes(&self) -> usize {
        self.lower.first().map_or(0, Vec::len)
    }
}

impl BoundSource for WorkspaceBounds {
    fn n_channels(&self) -> usize {
        self.lower.len()
    }
    fn eval(&self, t: f64, r: &Reference, out: &mut [Interval]) {
        for (i, o) in out.iter_mut().enumerate() {
            let (mut lo, mut hi, mut dlo, mut dhi) = self.geometric(i, t);
            if let Some(f) = &self.funnel {
                let (flo, fhi, fdlo, fdhi) = f[i].offsets(t);
                let (c, cd) = (r.pos[i], r.vel[i]);
                if c + flo > lo {
                    lo = c + flo;
                    dlo = cd + fdlo;
                }
                if c + fhi < hi {
                    hi = c + fhi;
                    dhi = cd + fdhi;
                }
            }
            *o = Interval {
                lower: lo,
                upper: hi,
                d_lower: dlo,
                d_upper: dhi,
            };
        }
    }
}
