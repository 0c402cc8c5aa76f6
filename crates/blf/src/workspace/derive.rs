//! The certified box at one reference configuration
//! ([`WorkspaceLimits::derive`]): the box scaled along a lever-weighted
//! direction, then along asymmetric ones sparing the sides the binding
//! certificate penalises, the largest log-volume kept; the largest scale
//! each certificate allows, from the bounds `D(w)` and `Rem(w)` of the
//! module docs.

use super::certificates::{Kind, Part};
use super::{WorkspaceError, WorkspaceLimits};

/// The room of each side as `base + t·dir`.
#[derive(Debug, Clone)]
pub(super) struct Sides {
    pub(super) a0: Vec<f64>,
    pub(super) b0: Vec<f64>,
    pub(super) da: Vec<f64>,
    pub(super) db: Vec<f64>,
}

impl Sides {
    pub(super) fn new(n: usize) -> Self {
        Self {
            a0: vec![0.0; n],
            b0: vec![0.0; n],
            da: vec![0.0; n],
            db: vec![0.0; n],
        }
    }
    pub(super) fn w0(&self, j: usize) -> f64 {
        self.a0[j].max(self.b0[j])
    }
    pub(super) fn wd(&self, j: usize) -> f64 {
        self.da[j].max(self.db[j])
    }
}

impl WorkspaceLimits {
    /// The certified intervals at one reference configuration `q_d`:
    /// `lower[i] < q_d[i] < upper[i]`, every `q` in the box safe by the
    /// margin. Allocates nothing.
    ///
    /// # Errors
    /// [`WorkspaceError::OutsideAllowed`] / [`WorkspaceError::TooCloseToForbidden`]
    /// naming the tracked body (and region) and its distance when the bodies
    /// at `q_d` are not inside by more than radius + margin (then no
    /// non-empty box exists); [`WorkspaceError::Input`] for a wrong `q_d`.
    pub fn derive(
        &mut self,
        q_d: &[f64],
        lower: &mut [f64],
        upper: &mut [f64],
    ) -> Result<(), WorkspaceError> {
        self.check_q("q_d", q_d)?;
        let n = self.n_joints();
        if lower.len() != n || upper.len() != n {
            return Err(WorkspaceError::Input {
                what: "lower/upper",
                reason: format!("lengths {}/{}, expected {n}", lower.len(), upper.len()),
            });
        }
        self.kinematics(q_d)?;
        self.build_certificates()?;
        // per-side caps: the URDF limits and max_room
        for j in 0..n {
            self.cap_a[j] = (q_d[j] - self.lower_limit[j]).min(self.max_room);
            self.cap_b[j] = (self.upper_limit[j] - q_d[j]).min(self.max_room);
        }
        let (cap_a, cap_b) = (
            std::mem::take(&mut self.cap_a),
            std::mem::take(&mut self.cap_b),
        );
        let cap =
            |j: usize, upper_side: bool| -> f64 { if upper_side { cap_b[j] } else { cap_a[j] } };
        for j in 0..n {
            if cap(j, true) <= 0.0 || cap(j, false) <= 0.0 {
                self.cap_a = cap_a;
                self.cap_b = cap_b;
                return Err(WorkspaceError::Input {
                    what: "q_d",
                    reason: format!(
                        "joint {j} at {} is on or outside its limits [{}, {}]",
                        q_d[j], self.lower_limit[j], self.upper_limit[j]
                    ),
                });
            }
        }
        // the symmetric direction, weighted by lever
        self.lever_max.fill(0.0);
        for (p, s) in self.points.iter().zip(&self.state) {
            for (c, &j) in p.joints.iter().enumerate() {
                self.lever_max[j] = self.lever_max[j].max(s.lever[c]);
            }
        }
        let lmax = self.lever_max.iter().fold(0.0f64, |a, &b| a.max(b));
        for j in 0..n {
            self.u[j] = if lmax > 0.0 {
                lmax / self.lever_max[j].max(0.25 * lmax) / 4.0
            } else {
                1.0
            };
        }
        // symmetric first, then directions sparing the sides the binding
        // certificate penalises
        let mut best_score = f64::NEG_INFINITY;
        let mut binding = None;
        for (trial, theta) in [1.0, 0.5, 0.25, 0.1].into_iter().enumerate() {
            if trial > 0 && binding.is_none() {
                break;
            }
            for j in 0..n {
                let (mut da, mut db) = (self.u[j], self.u[j]);
                if let Some(bp) = binding {
                    let part: Part = self.parts[bp];
                    let p = &self.points[part.point];
                    if let Some(c) = p.joints.iter().position(|&jj| jj == j) {
                        let g = self.pool[part.off + c];
                        // Half: g > 0 penalises the lower side; Ball: the upper
                        let lower_bad = match part.kind {
                            Kind::Half => g > 0.0,
                            Kind::Ball { .. } => g < 0.0,
                            Kind::Lipschitz => false,
                        };
                        let upper_bad = match part.kind {
                            Kind::Half => g < 0.0,
                            Kind::Ball { .. } => g > 0.0,
                            Kind::Lipschitz => false,
                        };
                        if lower_bad {
                            da *= theta;
                        }
                        if upper_bad {
                            db *= theta;
                        }
                    }
                }
                self.sides.a0[j] = 0.0;
                self.sides.b0[j] = 0.0;
                self.sides.da[j] = da;
                self.sides.db[j] = db;
                self.fixed[j] = false;
            }
            // scale, fixing joints as they reach their caps
            for _ in 0..=n {
                let (t, bind) = self.max_scale();
                let mut t_cap = f64::INFINITY;
                for j in 0..n {
                    if self.fixed[j] {
                        continue;
                    }
                    if self.sides.da[j] > 0.0 {
                        t_cap = t_cap.min((cap(j, false) - self.sides.a0[j]) / self.sides.da[j]);
                    }
                    if self.sides.db[j] > 0.0 {
                        t_cap = t_cap.min((cap(j, true) - self.sides.b0[j]) / self.sides.db[j]);
                    }
                }
                let geometric = t <= t_cap;
                if trial == 0 && geometric {
                    binding = bind.and_then(|pi| self.directional_part(pi));
                }
                let tt = t.min(t_cap);
                for j in 0..n {
                    if self.fixed[j] {
                        continue;
                    }
                    self.sides.a0[j] =
                        (self.sides.a0[j] + tt * self.sides.da[j]).min(cap(j, false));
                    self.sides.b0[j] = (self.sides.b0[j] + tt * self.sides.db[j]).min(cap(j, true));
                }
                if geometric || !tt.is_finite() {
                    break;
                }
                // the joints at a cap stop; the others go on scaling
                for j in 0..n {
                    if self.fixed[j] {
                        continue;
                    }
                    let at_cap = self.sides.a0[j] >= cap(j, false) * (1.0 - 1e-12)
                        || self.sides.b0[j] >= cap(j, true) * (1.0 - 1e-12);
                    if at_cap {
                        self.fixed[j] = true;
                        self.sides.da[j] = 0.0;
                        self.sides.db[j] = 0.0;
                    }
                }
            }
            // the log-volume of the box: a side shrunk to almost nothing
            // costs as much as it gives elsewhere
            let score: f64 = (0..n)
                .map(|j| self.sides.a0[j].ln() + self.sides.b0[j].ln())
                .sum();
            if score > best_score {
                best_score = score;
                self.best_a.copy_from_slice(&self.sides.a0);
                self.best_b.copy_from_slice(&self.sides.b0);
            }
        }
        for j in 0..n {
            lower[j] = q_d[j] - self.best_a[j];
            upper[j] = q_d[j] + self.best_b[j];
        }
        self.cap_a = cap_a;
        self.cap_b = cap_b;
        Ok(())
    }

    /// The largest `t ≥ 0` such that the box `base + t·dir` satisfies every
    /// constraint, and the binding part.
    fn max_scale(&mut self) -> (f64, Option<usize>) {
        // per point: D(t) and Rem(t) as quadratics in t
        for (k, p) in self.points.iter().enumerate() {
            let s = &self.state[k];
            let (mut d0, mut d1, mut d2) = (0.0, 0.0, 0.0);
            let (mut e0, mut e1, mut e2) = (0.0, 0.0, 0.0);
            let (mut pr0, mut pr1) = (0.0, 0.0); // revolute prefix of w
            for (c, &j) in p.joints.iter().enumerate() {
                let (w0, wd) = (self.sides.w0(j), self.sides.wd(j));
                d0 += s.lever[c] * w0;
                d1 += s.lever[c] * wd;
                // ρ_j w_j Pr_j
                let r = p.rho[c];
                d0 += r * w0 * pr0;
                d1 += r * (w0 * pr1 + wd * pr0);
                d2 += r * wd * pr1;
                e0 += r * w0 * pr0;
                e1 += r * (w0 * pr1 + wd * pr0);
                e2 += r * wd * pr1;
                if p.rev[c] {
                    e0 += 0.5 * r * w0 * w0;
                    e1 += r * w0 * wd;
                    e2 += 0.5 * r * wd * wd;
                    pr0 += w0;
                    pr1 += wd;
                }
            }
            self.dcoef[k] = [d0, d1, d2];
            self.remcoef[k] = [e0, e1, e2];
        }
        let mut t_all = f64::INFINITY;
        let mut bind = None;
        for &(ca, na) in &self.cons {
            let mut t_con = f64::NEG_INFINITY;
            let mut bind_con = None;
            for &(pa, np) in &self.alts[ca..ca + na] {
                let mut t_alt = f64::INFINITY;
                let mut bind_alt = None;
                for pi in pa..pa + np {
                    let t = self.part_max_t(pi);
                    if t < t_alt {
                        t_alt = t;
                        bind_alt = Some(pi);
                    }
                }
                if t_alt > t_con {
                    t_con = t_alt;
                    bind_con = bind_alt;
                }
            }
            if t_con < t_all {
                t_all = t_con;
                bind = bind_con;
            }
        }
        (t_all.max(0.0), bind)
    }

    /// The half-space or ball part that best describes the direction in
    /// which the constraint of part `pi` binds: `pi` itself if it is one,
    /// otherwise the constraint's most critical such part (smallest slack at
    /// `q_d` per unit rate along the symmetric direction).
    fn directional_part(&self, pi: usize) -> Option<usize> {
        if !matches!(self.parts[pi].kind, Kind::Lipschitz) {
            return Some(pi);
        }
        let &(ca, na) = self.cons.iter().find(|&&(ca, na)| {
            self.alts[ca..ca + na]
                .iter()
                .any(|&(pa, np)| (pa..pa + np).contains(&pi))
        })?;
        let mut best: Option<(f64, usize)> = None;
        for &(pa, np) in &self.alts[ca..ca + na] {
            for qi in pa..pa + np {
                let part = self.parts[qi];
                if matches!(part.kind, Kind::Lipschitz) {
                    continue;
                }
                let p = &self.points[part.point];
                let rate: f64 = p
                    .joints
                    .iter()
                    .enumerate()
                    .map(|(c, &j)| self.pool[part.off + c].abs() * self.u[j])
                    .sum();
                let slack = match part.kind {
                    Kind::Ball { vv } => part.s0 - vv.sqrt(),
                    _ => part.s0,
                };
                let crit = slack / (rate + 1e-12);
                if best.is_none_or(|(b, _)| crit < b) {
                    best = Some((crit, qi));
                }
            }
        }
        best.map(|(_, qi)| qi)
    }

    /// The largest `t` for one part (−∞ when it fails at `t = 0`).
    fn part_max_t(&self, pi: usize) -> f64 {
        let part = self.parts[pi];
        let p = &self.points[part.point];
        let d = self.dcoef[part.point];
        let e = self.remcoef[part.point];
        // linear "bad side" sum L(t) = l0 + l1 t
        let (mut l0, mut l1) = (0.0, 0.0);
        let (mut s0c, mut s1c) = (0.0, 0.0); // Σ c_j w_j for balls
        let m = p.joints.len();
        if !matches!(part.kind, Kind::Lipschitz) {
            for (c, &j) in p.joints.iter().enumerate() {
                let g = self.pool[part.off + c];
                let (side0, sided) = match part.kind {
                    Kind::Half => {
                        if g > 0.0 {
                            (self.sides.a0[j], self.sides.da[j])
                        } else {
                            (self.sides.b0[j], self.sides.db[j])
                        }
                    }
                    _ => {
                        if g > 0.0 {
                            (self.sides.b0[j], self.sides.db[j])
                        } else {
                            (self.sides.a0[j], self.sides.da[j])
                        }
                    }
                };
                l0 += g.abs() * side0;
                l1 += g.abs() * sided;
                if let Kind::Ball { .. } = part.kind {
                    let cc = self.pool[part.off + m + c];
                    s0c += cc * self.sides.w0(j);
                    s1c += cc * self.sides.wd(j);
                }
            }
        }
        match part.kind {
            Kind::Lipschitz => quad_max_t(part.s0 - d[0], d[1], d[2]),
            Kind::Half => quad_max_t(part.s0 - l0 - e[0], l1 + e[1], e[2]),
            Kind::Ball { vv } => {
                let slack = |t: f64| {
                    let a = vv + 2.0 * (l0 + l1 * t) + (s0c + s1c * t).powi(2);
                    part.s0 - a.max(0.0).sqrt() - (e[0] + e[1] * t + e[2] * t * t)
                };
                if slack(0.0) < 0.0 {
                    return f64::NEG_INFINITY;
                }
                // an upper end: the Lipschitz-like bound √ ≥ ‖v‖… grows at
                // least linearly unless every rate is 0
                let mut hi = 1.0;
                let mut k = 0;
                while slack(hi) >= 0.0 {
                    hi *= 2.0;
                    k += 1;
                    if k > 60 {
                        return f64::INFINITY;
                    }
                }
                let mut lo = 0.0;
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    if slack(mid) >= 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                lo
            }
        }
    }
}

/// The largest `t ≥ 0` with `k0 − p t − q t² ≥ 0` (`p, q ≥ 0`); −∞ when
/// `k0 < 0`.
fn quad_max_t(k0: f64, p: f64, q: f64) -> f64 {
    if k0 < 0.0 {
        return f64::NEG_INFINITY;
    }
    let (p, q) = (p.max(0.0), q.max(0.0));
    if q == 0.0 {
        if p == 0.0 { f64::INFINITY } else { k0 / p }
    } else {
        2.0 * k0 / (p + (p * p + 4.0 * q * k0).sqrt())
    }
}
