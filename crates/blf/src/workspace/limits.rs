//! [`WorkspaceLimits`]: the configuration checked and the kinematic
//! constants of every tracked point precomputed (chain, rate bounds `ρ_j`),
//! the forward kinematics at a configuration (positions, Jacobian columns,
//! levers) and the exact clearances.

use parry3d_f64::math::Vector;
use shri_dynamics::{Data, JointType, Model, Vec3, forward_kinematics};

use super::certificates::Part;
use super::derive::Sides;
use super::geometry::{check_region, depth_in, distance_to};
use super::{Region, RegionShape, Tracked, WorkspaceError};

/// A point of a tracked body: where it rides and its kinematic constants.
#[derive(Debug, Clone)]
pub(super) struct PointDef {
    pub(super) body: usize,
    pub(super) offset: Vec3,
    /// Ancestor joints, root to leaf.
    pub(super) joints: Vec<usize>,
    /// Per ancestor: revolute (or continuous).
    pub(super) rev: Vec<bool>,
    /// Per ancestor: rate bound `ρ_j` over any configuration in the limits.
    pub(super) rho: Vec<f64>,
}

/// Per point at the current `q_d`: position, Jacobian columns, levers.
#[derive(Debug, Clone)]
pub(super) struct PointState {
    pub(super) x: Vector,
    /// `J_j` per ancestor.
    pub(super) jac: Vec<Vector>,
    /// `ℓ_j = ‖J_j‖`.
    pub(super) lever: Vec<f64>,
}

/// The certified interval derivation for one model, its tracked bodies and
/// its regions. Allocation-free after construction.
#[derive(Debug, Clone)]
pub struct WorkspaceLimits {
    pub(super) model: Model,
    pub(super) data: Data,
    pub(super) tracked: Vec<Tracked>,
    /// Point indices of each tracked body (1 or 2).
    pub(super) tracked_points: Vec<(usize, Option<usize>)>,
    pub(super) points: Vec<PointDef>,
    pub(super) state: Vec<PointState>,
    pub(super) allowed: Vec<Region>,
    pub(super) forbidden: Vec<Region>,
    pub(super) margin: f64,
    pub(super) max_room: f64,
    pub(super) lower_limit: Vec<f64>,
    pub(super) upper_limit: Vec<f64>,
    // certificates at the current q_d
    pub(super) parts: Vec<Part>,
    pub(super) alts: Vec<(usize, usize)>,
    pub(super) cons: Vec<(usize, usize)>,
    pub(super) pool: Vec<f64>,
    // solver scratch
    pub(super) sides: Sides,
    pub(super) fixed: Vec<bool>,
    pub(super) u: Vec<f64>,
    pub(super) best_a: Vec<f64>,
    pub(super) best_b: Vec<f64>,
    pub(super) lever_max: Vec<f64>,
    pub(super) cap_a: Vec<f64>,
    pub(super) cap_b: Vec<f64>,
    // per point quadratic coefficients in t of D (and Rem = D + extra − linear)
    pub(super) dcoef: Vec<[f64; 3]>,
    pub(super) remcoef: Vec<[f64; 3]>,
}

impl WorkspaceLimits {
    /// Validates the configuration and precomputes the kinematic constants.
    ///
    /// `margin ≥ 0` (m); `max_room > 0` caps each side of every interval
    /// (rad or m), on top of the URDF limits.
    ///
    /// # Errors
    /// [`WorkspaceError::Config`]: an unknown frame, a negative radius or
    /// margin, a non-finite point, no allowed region, a prismatic joint
    /// without finite limits on a tracked chain, a region with non-positive
    /// or non-finite size.
    pub fn new(
        model: &Model,
        tracked: Vec<Tracked>,
        allowed: Vec<Region>,
        forbidden: Vec<Region>,
        margin: f64,
        max_room: f64,
    ) -> Result<Self, WorkspaceError> {
        let cfg = |field: String, reason: String| {
            WorkspaceError::Config(shri_core::ConfigError::new(field, reason))
        };
        if model.mimic_mode() == shri_dynamics::MimicMode::Coupled {
            return Err(cfg(
                "model".into(),
                "coupled mimic joints are not supported here: load the URDF with its mimic joints independent".into(),
            ));
        }
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(cfg(
                "margin".into(),
                format!("{margin} must be finite and ≥ 0"),
            ));
        }
        if !(max_room.is_finite() && max_room > 0.0) {
            return Err(cfg(
                "max_room".into(),
                format!("{max_room} must be finite and > 0"),
            ));
        }
        if allowed.is_empty() {
            return Err(cfg("allowed".into(), "at least one allowed region".into()));
        }
        if tracked.is_empty() {
            return Err(cfg("tracked".into(), "at least one tracked body".into()));
        }
        for (kind, regions) in [("allowed", &allowed), ("forbidden", &forbidden)] {
            for (k, r) in regions.iter().enumerate() {
                check_region(r)
                    .map_err(|reason| cfg(format!("{kind}[{k}] '{}'", r.name), reason))?;
            }
        }
        let (lower_limit, upper_limit) = model.position_limits();
        let joints = model.joints();
        let mut points = Vec::new();
        let mut tracked_points = Vec::new();
        for (k, t) in tracked.iter().enumerate() {
            if !(t.radius.is_finite() && t.radius >= 0.0) {
                return Err(cfg(
                    format!("tracked[{k}].radius"),
                    format!("{} must be finite and ≥ 0", t.radius),
                ));
            }
            let frame = model.frame_id(&t.frame).ok_or_else(|| {
                cfg(
                    format!("tracked[{k}].frame"),
                    format!("no frame '{}'", t.frame),
                )
            })?;
            let f = &model.frames()[frame.0];
            let mut ids = [None, None];
            for (e, p) in std::iter::once(t.a).chain(t.b).enumerate() {
                if p.iter().any(|v| !v.is_finite()) {
                    return Err(cfg(
                        format!("tracked[{k}]"),
                        format!("point {p:?} is not finite"),
                    ));
                }
                let local = Vec3::new(p[0], p[1], p[2]);
                let offset = f.placement.rot * local + f.placement.trans;
                // ancestors of the body, root first
                let mut chain = Vec::new();
                let mut b = f.body;
                while b != 0 {
                    chain.push(b - 1);
                    b = model.parent_body(b);
                }
                chain.reverse();
                let rev: Vec<bool> = chain
                    .iter()
                    .map(|&j| joints[j].joint_type != JointType::Prismatic)
                    .collect();
                // ρ_j: chain length from joint j to the point
                let mut rho = vec![0.0; chain.len()];
                let mut tail = offset.norm();
                for c in (0..chain.len()).rev() {
                    let j = chain[c];
                    rho[c] = if rev[c] { tail } else { 1.0 };
                    // going up one joint: add this joint's placement and, if
                    // prismatic, its travel
                    let travel = if rev[c] {
                        0.0
                    } else {
                        let m = lower_limit[j].abs().max(upper_limit[j].abs());
                        if !m.is_finite() {
                            return Err(cfg(
                                format!("joint '{}'", joints[j].name),
                                "a prismatic joint on a tracked chain needs finite limits".into(),
                            ));
                        }
                        m
                    };
                    tail += joints[j].placement.trans.norm() + travel;
                }
                ids[e] = Some(points.len());
                points.push(PointDef {
                    body: f.body,
                    offset,
                    joints: chain,
                    rev,
                    rho,
                });
            }
            tracked_points.push((ids[0].unwrap_or(0), ids[1]));
        }
        let n = model.nv();
        let n_points = points.len();
        let state = points
            .iter()
            .map(|p| PointState {
                x: Vector::ZERO,
                jac: vec![Vector::ZERO; p.joints.len()],
                lever: vec![0.0; p.joints.len()],
            })
            .collect();
        // capacity: per tracked body and region, the alternatives and parts
        let mut n_parts = 0;
        let mut n_alts = 0;
        for r in allowed.iter() {
            let (alts, parts) = match &r.shape {
                RegionShape::Ball(_) => (2, 2),
                RegionShape::Cuboid(_) => (2, 7),
                RegionShape::Capsule(_) => (4, 7),
                RegionShape::ConvexHull(h) => (2, h.faces().len() + 1),
            };
            n_alts += alts;
            n_parts += parts;
        }
        n_alts += 2 * forbidden.len();
        n_parts += 2 * forbidden.len();
        let cap_parts = tracked.len() * 2 * n_parts;
        let cap_alts = tracked.len() * n_alts;
        let n_cons = tracked.len() * (1 + forbidden.len());
        Ok(Self {
            data: Data::new(model),
            model: model.clone(),
            tracked,
            tracked_points,
            points,
            state,
            allowed,
            forbidden,
            margin,
            max_room,
            lower_limit,
            upper_limit,
            parts: Vec::with_capacity(cap_parts),
            alts: Vec::with_capacity(cap_alts),
            cons: Vec::with_capacity(n_cons),
            pool: Vec::with_capacity(cap_parts * 2 * n),
            sides: Sides::new(n),
            fixed: vec![false; n],
            u: vec![0.0; n],
            best_a: vec![0.0; n],
            best_b: vec![0.0; n],
            lever_max: vec![0.0; n],
            cap_a: vec![0.0; n],
            cap_b: vec![0.0; n],
            dcoef: vec![[0.0; 3]; n_points],
            remcoef: vec![[0.0; 3]; n_points],
        })
    }

    /// Number of joints.
    pub fn n_joints(&self) -> usize {
        self.model.nv()
    }

    /// The margin (m).
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// The tracked bodies.
    pub fn tracked(&self) -> &[Tracked] {
        &self.tracked
    }

    /// The allowed regions.
    pub fn allowed(&self) -> &[Region] {
        &self.allowed
    }

    /// The forbidden regions.
    pub fn forbidden(&self) -> &[Region] {
        &self.forbidden
    }

    pub(super) fn check_q(&self, what: &'static str, q: &[f64]) -> Result<(), WorkspaceError> {
        let n = self.n_joints();
        if q.len() != n {
            return Err(WorkspaceError::Input {
                what,
                reason: format!("length {}, expected {n}", q.len()),
            });
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(WorkspaceError::Input {
                what,
                reason: format!("entry {i} = {} is not finite", q[i]),
            });
        }
        Ok(())
    }

    /// Forward kinematics at `q` and the points' positions, Jacobian columns
    /// and levers.
    pub(super) fn kinematics(&mut self, q: &[f64]) -> Result<(), WorkspaceError> {
        forward_kinematics(&self.model, &mut self.data, q).map_err(|e| WorkspaceError::Input {
            what: "q",
            reason: e.to_string(),
        })?;
        let placements = self.data.body_placements();
        let joints = self.model.joints();
        for (p, s) in self.points.iter().zip(self.state.iter_mut()) {
            let pb = &placements[p.body];
            let x = pb.rot * p.offset + pb.trans;
            s.x = Vector::new(x.x, x.y, x.z);
            for (c, &j) in p.joints.iter().enumerate() {
                let bj = &placements[j + 1];
                let axis = bj.rot * joints[j].axis;
                let col = if p.rev[c] {
                    axis.cross(&(x - bj.trans))
                } else {
                    axis
                };
                s.jac[c] = Vector::new(col.x, col.y, col.z);
                s.lever[c] = if p.rev[c] { col.norm() } else { 1.0 };
            }
        }
        Ok(())
    }

    /// The signed clearances at `q` (m, positive = safe, the radii
    /// subtracted, the margin not): the smallest depth of a tracked body in
    /// the allowed set and its smallest distance to a forbidden region,
    /// computed exactly with parry (not a certificate).
    ///
    /// # Errors
    /// [`WorkspaceError::Input`] for a wrong or non-finite `q`.
    pub fn clearances(&mut self, q: &[f64]) -> Result<(f64, f64), WorkspaceError> {
        self.check_q("q", q)?;
        self.kinematics(q)?;
        let (mut allowed, mut forbidden) = (f64::INFINITY, f64::INFINITY);
        for (k, &(ia, ib)) in self.tracked_points.iter().enumerate() {
            let r = self.tracked[k].radius;
            let xa = self.state[ia].x;
            let xb = ib.map(|i| self.state[i].x);
            let depth = self
                .allowed
                .iter()
                .map(|reg| {
                    let da = depth_in(reg, xa);
                    xb.map_or(da, |xb| da.min(depth_in(reg, xb)))
                })
                .fold(f64::NEG_INFINITY, f64::max);
            allowed = allowed.min(depth - r);
            for reg in &self.forbidden {
                let d = distance_to(reg, xa, xb);
                forbidden = forbidden.min(d - r);
            }
        }
        Ok((allowed, forbidden))
    }
}
