//! The certificates at the current `q_d` (module docs): per tracked body,
//! one constraint for the allowed set (alternatives over its components)
//! and one per forbidden region, each alternative a set of Lipschitz,
//! half-space or ball parts.

use parry3d_f64::math::Vector;

use super::geometry::{ShapePose, depth_in, face_plane, separation};
use super::{RegionShape, WorkspaceError, WorkspaceLimits};

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Kind {
    /// `s0 − Σ bad·side − Rem`, `g` in the pool (per ancestor).
    Half,
    /// `s0 − D`.
    Lipschitz,
    /// `s0 − √(vv + 2G + S²) − Rem`, `g`, `c` in the pool.
    Ball { vv: f64 },
}

#[derive(Debug, Clone, Copy)]
pub(super) struct Part {
    pub(super) kind: Kind,
    pub(super) point: usize,
    pub(super) s0: f64,
    /// Offset of `g` (and, for balls, `c` right after it) in the pool.
    pub(super) off: usize,
}

impl WorkspaceLimits {
    /// Fills `parts`, `alts`, `cons`, `pool` for the current point states.
    pub(super) fn build_certificates(&mut self) -> Result<(), WorkspaceError> {
        self.parts.clear();
        self.alts.clear();
        self.cons.clear();
        self.pool.clear();
        let m = self.margin;
        for k in 0..self.tracked.len() {
            let (ia, ib) = self.tracked_points[k];
            let r = self.tracked[k].radius;
            let pts = [Some(ia), ib];
            // allowed: one constraint, alternatives over components
            let alt_start = self.alts.len();
            let mut best_depth = f64::NEG_INFINITY;
            for reg in 0..self.allowed.len() {
                let xa = self.state[ia].x;
                let xb = ib.map(|i| self.state[i].x);
                let da = depth_in(&self.allowed[reg], xa);
                let depth = xb.map_or(da, |xb| da.min(depth_in(&self.allowed[reg], xb)));
                best_depth = best_depth.max(depth);
                if depth <= r + m {
                    continue;
                }
                self.allowed_alternatives(reg, &pts, r + m, depth);
            }
            if self.alts.len() == alt_start {
                return Err(WorkspaceError::OutsideAllowed {
                    tracked: self.tracked[k].name.clone(),
                    depth: best_depth - r,
                    needed: m,
                });
            }
            self.cons.push((alt_start, self.alts.len() - alt_start));
            // forbidden: one constraint each
            for reg in 0..self.forbidden.len() {
                let xa = self.state[ia].x;
                let xb = ib.map(|i| self.state[i].x);
                let (dist, n_sep, c_near) = separation(&self.forbidden[reg], xa, xb);
                if dist <= r + m {
                    return Err(WorkspaceError::TooCloseToForbidden {
                        tracked: self.tracked[k].name.clone(),
                        region: self.forbidden[reg].name.clone(),
                        distance: dist - r,
                        needed: m,
                    });
                }
                let alt_start = self.alts.len();
                // half-space: n·x ≥ n·c + r + m for each end point
                let first = self.parts.len();
                for &pt in pts.iter().flatten() {
                    let h = n_sep.dot(c_near) + r + m;
                    self.push_half(pt, n_sep, h);
                }
                self.alts.push((first, self.parts.len() - first));
                // Lipschitz
                let first = self.parts.len();
                for &pt in pts.iter().flatten() {
                    self.push_lip(pt, dist - r - m);
                }
                self.alts.push((first, self.parts.len() - first));
                self.cons.push((alt_start, self.alts.len() - alt_start));
            }
        }
        Ok(())
    }

    fn push_half(&mut self, pt: usize, n: Vector, h: f64) {
        let s = &self.state[pt];
        let off = self.pool.len();
        for col in &s.jac {
            self.pool.push(col.dot(n));
        }
        self.parts.push(Part {
            kind: Kind::Half,
            point: pt,
            s0: n.dot(s.x) - h,
            off,
        });
    }

    fn push_lip(&mut self, pt: usize, budget: f64) {
        self.parts.push(Part {
            kind: Kind::Lipschitz,
            point: pt,
            s0: budget,
            off: 0,
        });
    }

    /// `‖P(x − c)‖ ≤ R'` with `P = I − uuᵀ` (`u = 0`: `P = I`).
    fn push_ball(&mut self, pt: usize, c: Vector, u: Vector, radius: f64) {
        let s = &self.state[pt];
        let proj = |v: Vector| v - u * u.dot(v);
        let v = proj(s.x - c);
        let off = self.pool.len();
        for col in &s.jac {
            self.pool.push(proj(*col).dot(v));
        }
        for col in &s.jac {
            self.pool.push(proj(*col).length());
        }
        self.parts.push(Part {
            kind: Kind::Ball {
                vv: v.length_squared(),
            },
            point: pt,
            s0: radius,
            off,
        });
    }

    /// The alternatives certifying the body (end points `pts`) inside the
    /// allowed component `reg`, whose depth at `q_d` is `depth > need`.
    fn allowed_alternatives(
        &mut self,
        reg: usize,
        pts: &[Option<usize>; 2],
        need: f64,
        depth: f64,
    ) {
        let region = self.allowed[reg].shape_pose();
        match region {
            ShapePose::Ball { c, radius } => {
                let first = self.parts.len();
                for &pt in pts.iter().flatten() {
                    self.push_ball(pt, c, Vector::ZERO, radius - need);
                }
                self.alts.push((first, self.parts.len() - first));
            }
            ShapePose::Cuboid { pose, half } => {
                let first = self.parts.len();
                for axis in 0..3 {
                    let dir = pose.rotation * Vector::AXES[axis];
                    let c = pose.translation;
                    for sign in [1.0, -1.0] {
                        // sign·(x − c)·dir ≤ e − need  ⟺  −sign dir·x ≥ −sign dir·c − (e − need)
                        let n = dir * (-sign);
                        let h = n.dot(c) - (half[axis] - need);
                        for &pt in pts.iter().flatten() {
                            self.push_half(pt, n, h);
                        }
                    }
                }
                self.alts.push((first, self.parts.len() - first));
            }
            ShapePose::Hull { pose, n_faces } => {
                let first = self.parts.len();
                for f in 0..n_faces {
                    let (nl, off) = match &self.allowed[reg].shape {
                        RegionShape::ConvexHull(h) => face_plane(h, f),
                        _ => continue,
                    };
                    // nl·y ≤ off − need (local) ⟺ −N·x ≥ −N·t − (off − need)
                    let nw = pose.rotation * nl;
                    let n = -nw;
                    let h = n.dot(pose.translation) - (off - need);
                    for &pt in pts.iter().flatten() {
                        self.push_half(pt, n, h);
                    }
                }
                self.alts.push((first, self.parts.len() - first));
            }
            ShapePose::Capsule { a, b, radius } => {
                let axis = b - a;
                let len = axis.length();
                let u = if len > 0.0 { axis / len } else { Vector::ZERO };
                // the cylinder between the caps, if every end point projects
                // onto the segment
                let inside_axially = pts.iter().flatten().all(|&pt| {
                    let s = u.dot(self.state[pt].x - a);
                    (0.0..=len).contains(&s)
                });
                if len > 0.0 && inside_axially {
                    let first = self.parts.len();
                    for &pt in pts.iter().flatten() {
                        self.push_ball(pt, a, u, radius - need);
                        self.push_half(pt, u, u.dot(a));
                        self.push_half(pt, -u, -u.dot(a) - len);
                    }
                    self.alts.push((first, self.parts.len() - first));
                }
                for c in [a, b] {
                    let fits = pts
                        .iter()
                        .flatten()
                        .all(|&pt| (self.state[pt].x - c).length() < radius - need);
                    if fits {
                        let first = self.parts.len();
                        for &pt in pts.iter().flatten() {
                            self.push_ball(pt, c, Vector::ZERO, radius - need);
                        }
                        self.alts.push((first, self.parts.len() - first));
                    }
                }
            }
        }
        // the Lipschitz alternative on the depth
        let first = self.parts.len();
        for &pt in pts.iter().flatten() {
            self.push_lip(pt, depth - need);
        }
        self.alts.push((first, self.parts.len() - first));
    }
}
