//! Joint intervals derived from workspace geometry (feature
//! `workspace-limits`): the time-varying constraints `k̲_o(t) < q(t) < k̄_o(t)`
//! of chapter 2, computed from regions a therapist can describe, with a
//! guarantee that staying inside the intervals keeps the robot inside the
//! geometry.
//!
//! **Input.** A shri-dynamics model; [`Tracked`] points and link capsules
//! (a point or segment rigidly attached to a frame, with a radius); allowed
//! [`Region`]s (their union is where the tracked bodies may be) and forbidden
//! ones (each must be avoided); a margin `m`; a reference `q_d`.
//!
//! **Output.** Per joint the room `a_i, b_i > 0` such that every `q` in the
//! box `∏ᵢ [q_d,i − a_i, q_d,i + b_i]` keeps every tracked body inside the
//! allowed set and outside every forbidden region by at least `m` —
//! [`WorkspaceLimits::derive`] — and, along a trajectory, a smooth
//! [`WorkspaceBounds`] usable as the [`BoundSource`] of the chapter-2
//! controller ([`WorkspaceLimits::tabulate`]).
//!
//! # Soundness by construction
//!
//! For a tracked point `p(q)` and the box `B`, write `Δ = q − q_d`,
//! `w_i = max(a_i, b_i)`. Along the segment from `q_d` to `q` (inside the
//! convex box):
//!
//! * the rate of `p` along joint `i` is `‖ω_i × (p − o_i)‖` (revolute, the
//!   distance to the axis) or 1 (prismatic). The distance to axis `i` changes
//!   only through the joints distal to `i`, each by at most its own rate
//!   bound `ρ_j` (revolute: a chain length, the sum of the link offsets from
//!   joint `j` to the point plus the prismatic travels between; prismatic: 1).
//!   Hence `‖p(q) − p(q_d)‖ ≤ D(w) = Σᵢ ℓᵢ wᵢ + Σ_{j} ρ_j w_j Σ_{i<j, i rev} wᵢ`,
//!   `ℓᵢ = ‖Jᵢ(q_d)‖` — a Lipschitz bound of the forward kinematics over the
//!   box, not a sample;
//! * the second derivatives are bounded the same way
//!   (`‖∂²p/∂q_i∂q_j‖ ≤ ρ_max(i,j)` for revolute `i`, 0 for prismatic `i`), so
//!   `p(q) = p(q_d) + JΔ + r`, `‖r‖ ≤ Rem(w) = D(w) − Σᵢ ℓᵢwᵢ + ½Σ_{j rev} ρ_j w_j²`.
//!
//! Each region gives **certificates**, each sufficient on its own:
//!
//! * *Lipschitz* (any region): the clearance at `q_d` minus `D(w)` stays
//!   above radius + margin (symmetric in each joint);
//! * *half-space* (a forbidden convex shape: the separating plane through the
//!   closest points; an allowed cuboid or convex hull: its faces; the axial
//!   ends of an allowed capsule): `n·p(q) ≥ h` holds if
//!   `n·p(q_d) − h + min_B(gᵀΔ) − Rem(w) ≥ 0`, `g = Jᵀn` — asymmetric: moving
//!   away from the plane costs nothing at first order;
//! * *ball* (an allowed ball, the cylinder of an allowed capsule, with a
//!   projector `P`): `‖P(p(q) − c)‖ ≤ R'` holds if
//!   `√(‖v‖² + 2 max_B(gᵀΔ) + (Σ‖PJᵢ‖wᵢ)²) + Rem(w) ≤ R'`, `v = P(p(q_d) − c)`,
//!   `g = (PJ)ᵀv` — asymmetric again.
//!
//! A link capsule is a segment: for convex allowed regions and half-space
//! certificates both end points suffice (convexity); for Lipschitz
//! certificates every point of the moved segment is within `max(D_a, D_b)`
//! of the unmoved one. A union of allowed regions is certified when one
//! component certifies the whole body. The box is then chosen inside the
//! certified set: scaled along a direction weighted by each joint's lever,
//! then along asymmetric directions that spare the sides the binding
//! certificate penalises; the box of largest log-volume `Σ ln(a_i b_i)` is
//! kept (a side shrunk to almost nothing costs as much as it gives), clipped
//! to the URDF limits and to `max_room`. Sampling is only the test (`tests/workspace.rs`: 10⁵
//! samples per box, seeded robots and regions).
//!
//! Along a trajectory the geometry is static, so any `q` in a certified box
//! is safe at any time: [`WorkspaceBounds`] keeps, on each grid cell, the
//! intersection of the boxes at its two ends, takes a sliding minimum (upper
//! ends) / maximum (lower ends) over neighbouring cells and blends node values
//! with a smoothstep — C¹, with exact derivatives, and never outside the
//! certified boxes.

use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::{ClosestPoints, closest_points};
use parry3d_f64::shape::{Ball, Capsule, ConvexPolyhedron, Cuboid, Segment, Shape};
use shri_core::{Reference, ReferenceSource};
use shri_dynamics::{Data, JointType, Model, Vec3, forward_kinematics};

use crate::bounds::{BoundLaw, BoundSource, Interval};

pub use parry3d_f64;

/// Why limits could not be derived, naming the tracked body, region or field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WorkspaceError {
    /// An invalid configuration value.
    #[error("invalid workspace configuration '{field}': {reason}")]
    Config {
        /// The field, e.g. `"tracked[1].frame"`.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A tracked body at `q_d` is not inside the allowed set by more than
    /// its radius plus the margin.
    #[error(
        "tracked '{tracked}' at q_d is not inside the allowed region by more than radius + margin = {needed} m: its depth is {depth} m"
    )]
    OutsideAllowed {
        /// The tracked body.
        tracked: String,
        /// Its depth in the best allowed component (m; negative = outside).
        depth: f64,
        /// Radius plus margin (m).
        needed: f64,
    },
    /// A tracked body at `q_d` is not farther from a forbidden region than
    /// its radius plus the margin.
    #[error(
        "tracked '{tracked}' at q_d is {distance} m from forbidden region '{region}', needs more than radius + margin = {needed} m"
    )]
    TooCloseToForbidden {
        /// The tracked body.
        tracked: String,
        /// The region.
        region: String,
        /// Its distance (m; 0 when touching or inside).
        distance: f64,
        /// Radius plus margin (m).
        needed: f64,
    },
    /// A configuration of the wrong size or with a non-finite entry.
    #[error("'{what}': {reason}")]
    Input {
        /// `"q_d"`, `"q"`, …
        what: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Deriving failed at a time of the reference (see [`WorkspaceLimits::tabulate`]).
    #[error("at t = {t} s on the reference: {source}")]
    Along {
        /// Time (s).
        t: f64,
        /// What failed there.
        source: Box<WorkspaceError>,
    },
    /// The reference leaves its own derived interval between grid points.
    #[error(
        "the reference leaves its derived interval at t = {t} s on joint {joint} (q_d = {q_d}, interval [{lower}, {upper}]): use a finer grid"
    )]
    Grid {
        /// Time (s).
        t: f64,
        /// Joint index.
        joint: usize,
        /// `q_d,i(t)`.
        q_d: f64,
        /// Lower end.
        lower: f64,
        /// Upper end.
        upper: f64,
    },
}

/// A region's shape (parry3d-f64 0.31).
#[derive(Debug, Clone)]
pub enum RegionShape {
    /// A ball about the pose's origin.
    Ball(Ball),
    /// A box about the pose's origin.
    Cuboid(Cuboid),
    /// A capsule (segment in the pose's frame, radius).
    Capsule(Capsule),
    /// A convex polyhedron, e.g. from `ConvexPolyhedron::from_convex_hull`.
    ConvexHull(ConvexPolyhedron),
}

/// A shape placed in the world.
#[derive(Debug, Clone)]
pub struct Region {
    /// Name used in errors.
    pub name: String,
    /// The shape.
    pub shape: RegionShape,
    /// Its pose in the world.
    pub pose: Pose,
}

fn v3(p: [f64; 3]) -> Vector {
    Vector::new(p[0], p[1], p[2])
}

impl Region {
    /// A ball of `radius` about `centre` (m).
    pub fn ball(name: &str, centre: [f64; 3], radius: f64) -> Self {
        Self {
            name: name.into(),
            shape: RegionShape::Ball(Ball::new(radius)),
            pose: Pose::from_translation(v3(centre)),
        }
    }

    /// An axis-aligned box of `half_extents` about `centre` (m).
    pub fn cuboid(name: &str, centre: [f64; 3], half_extents: [f64; 3]) -> Self {
        Self {
            name: name.into(),
            shape: RegionShape::Cuboid(Cuboid::new(v3(half_extents))),
            pose: Pose::from_translation(v3(centre)),
        }
    }

    /// A capsule around the world segment `a`–`b` (m).
    pub fn capsule(name: &str, a: [f64; 3], b: [f64; 3], radius: f64) -> Self {
        Self {
            name: name.into(),
            shape: RegionShape::Capsule(Capsule::new(v3(a), v3(b), radius)),
            pose: Pose::IDENTITY,
        }
    }

    /// The convex hull of world points.
    ///
    /// # Errors
    /// [`WorkspaceError::Config`] when the hull is degenerate (parry builds
    /// none).
    pub fn convex_hull(name: &str, points: &[[f64; 3]]) -> Result<Self, WorkspaceError> {
        let pts: Vec<Vector> = points.iter().map(|&p| v3(p)).collect();
        let hull =
            ConvexPolyhedron::from_convex_hull(&pts).ok_or_else(|| WorkspaceError::Config {
                field: format!("region '{name}'"),
                reason: "the convex hull of the points is degenerate".into(),
            })?;
        Ok(Self {
            name: name.into(),
            shape: RegionShape::ConvexHull(hull),
            pose: Pose::IDENTITY,
        })
    }

    fn as_shape(&self) -> &dyn Shape {
        match &self.shape {
            RegionShape::Ball(s) => s,
            RegionShape::Cuboid(s) => s,
            RegionShape::Capsule(s) => s,
            RegionShape::ConvexHull(s) => s,
        }
    }
}

/// A body whose geometry is constrained: a point (`b = None`) or a link
/// capsule (segment `a`–`b`), in the frame's coordinates, with a radius.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracked {
    /// Name used in errors.
    pub name: String,
    /// The model frame (URDF link) it rides on.
    pub frame: String,
    /// A point in the frame (m).
    pub a: [f64; 3],
    /// The capsule's other end point, if a capsule.
    pub b: Option<[f64; 3]>,
    /// Radius (m, ≥ 0).
    pub radius: f64,
}

/// A point of a tracked body: where it rides and its kinematic constants.
#[derive(Debug, Clone)]
struct PointDef {
    body: usize,
    offset: Vec3,
    /// Ancestor joints, root to leaf.
    joints: Vec<usize>,
    /// Per ancestor: revolute (or continuous).
    rev: Vec<bool>,
    /// Per ancestor: rate bound `ρ_j` over any configuration in the limits.
    rho: Vec<f64>,
}

/// Per point at the current `q_d`: position, Jacobian columns, levers.
#[derive(Debug, Clone)]
struct PointState {
    x: Vector,
    /// `J_j` per ancestor.
    jac: Vec<Vector>,
    /// `ℓ_j = ‖J_j‖`.
    lever: Vec<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    /// `s0 − Σ bad·side − Rem`, `g` in the pool (per ancestor).
    Half,
    /// `s0 − D`.
    Lipschitz,
    /// `s0 − √(vv + 2G + S²) − Rem`, `g`, `c` in the pool.
    Ball { vv: f64 },
}

#[derive(Debug, Clone, Copy)]
struct Part {
    kind: Kind,
    point: usize,
    s0: f64,
    /// Offset of `g` (and, for balls, `c` right after it) in the pool.
    off: usize,
}

/// The room of each side as `base + t·dir`.
#[derive(Debug, Clone)]
struct Sides {
    a0: Vec<f64>,
    b0: Vec<f64>,
    da: Vec<f64>,
    db: Vec<f64>,
}

impl Sides {
    fn new(n: usize) -> Self {
        Self {
            a0: vec![0.0; n],
            b0: vec![0.0; n],
            da: vec![0.0; n],
            db: vec![0.0; n],
        }
    }
    fn w0(&self, j: usize) -> f64 {
        self.a0[j].max(self.b0[j])
    }
    fn wd(&self, j: usize) -> f64 {
        self.da[j].max(self.db[j])
    }
}

/// The certified interval derivation for one model, its tracked bodies and
/// its regions. Allocation-free after construction.
#[derive(Debug, Clone)]
pub struct WorkspaceLimits {
    model: Model,
    data: Data,
    tracked: Vec<Tracked>,
    /// Point indices of each tracked body (1 or 2).
    tracked_points: Vec<(usize, Option<usize>)>,
    points: Vec<PointDef>,
    state: Vec<PointState>,
    allowed: Vec<Region>,
    forbidden: Vec<Region>,
    margin: f64,
    max_room: f64,
    lower_limit: Vec<f64>,
    upper_limit: Vec<f64>,
    // certificates at the current q_d
    parts: Vec<Part>,
    alts: Vec<(usize, usize)>,
    cons: Vec<(usize, usize)>,
    pool: Vec<f64>,
    // solver scratch
    sides: Sides,
    fixed: Vec<bool>,
    u: Vec<f64>,
    best_a: Vec<f64>,
    best_b: Vec<f64>,
    lever_max: Vec<f64>,
    cap_a: Vec<f64>,
    cap_b: Vec<f64>,
    // per point quadratic coefficients in t of D (and Rem = D + extra − linear)
    dcoef: Vec<[f64; 3]>,
    remcoef: Vec<[f64; 3]>,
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
        let cfg = |field: String, reason: String| WorkspaceError::Config { field, reason };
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
        let n = model.n_joints();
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
        self.model.n_joints()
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

    fn check_q(&self, what: &'static str, q: &[f64]) -> Result<(), WorkspaceError> {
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
    fn kinematics(&mut self, q: &[f64]) -> Result<(), WorkspaceError> {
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

    /// Fills `parts`, `alts`, `cons`, `pool` for the current point states.
    fn build_certificates(&mut self) -> Result<(), WorkspaceError> {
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
        let cfg = |field: &str, reason: String| WorkspaceError::Config {
            field: field.into(),
            reason,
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

/// A region's geometry in world terms, for the certificates.
enum ShapePose {
    Ball { c: Vector, radius: f64 },
    Cuboid { pose: Pose, half: [f64; 3] },
    Hull { pose: Pose, n_faces: usize },
    Capsule { a: Vector, b: Vector, radius: f64 },
}

impl Region {
    fn shape_pose(&self) -> ShapePose {
        match &self.shape {
            RegionShape::Ball(b) => ShapePose::Ball {
                c: self.pose.translation,
                radius: b.radius,
            },
            RegionShape::Cuboid(c) => ShapePose::Cuboid {
                pose: self.pose,
                half: [c.half_extents.x, c.half_extents.y, c.half_extents.z],
            },
            RegionShape::ConvexHull(h) => ShapePose::Hull {
                pose: self.pose,
                n_faces: h.faces().len(),
            },
            RegionShape::Capsule(c) => ShapePose::Capsule {
                a: self.pose.transform_point(c.segment.a),
                b: self.pose.transform_point(c.segment.b),
                radius: c.radius,
            },
        }
    }
}

/// The outward normal (local) and offset `nᵀy ≤ off` of face `f`.
fn face_plane(h: &ConvexPolyhedron, f: usize) -> (Vector, f64) {
    let face = &h.faces()[f];
    let v = h.vertices_adj_to_face()[face.first_vertex_or_edge as usize] as usize;
    let p = h.points()[v];
    (face.normal, face.normal.dot(p))
}

/// Signed depth of a world point in a region (positive inside).
fn depth_in(reg: &Region, x: Vector) -> f64 {
    let proj = reg.as_shape().project_point(&reg.pose, x, false);
    let d = (proj.point - x).length();
    if proj.is_inside { d } else { -d }
}

/// Distance from a point or segment to a region (0 when touching or inside).
fn distance_to(reg: &Region, xa: Vector, xb: Option<Vector>) -> f64 {
    separation(reg, xa, xb).0
}

/// Distance, separating normal (from the region towards the body) and the
/// region's closest point.
fn separation(reg: &Region, xa: Vector, xb: Option<Vector>) -> (f64, Vector, Vector) {
    match xb {
        None => {
            let proj = reg.as_shape().project_point(&reg.pose, xa, true);
            if proj.is_inside {
                return (0.0, Vector::ZERO, xa);
            }
            let d = xa - proj.point;
            let len = d.length();
            if len == 0.0 {
                (0.0, Vector::ZERO, xa)
            } else {
                (len, d / len, proj.point)
            }
        }
        Some(xb) => {
            let seg = Segment::new(xa, xb);
            match closest_points(&Pose::IDENTITY, &seg, &reg.pose, reg.as_shape(), f64::MAX) {
                Ok(ClosestPoints::WithinMargin(p_body, p_reg)) => {
                    let d = p_body - p_reg;
                    let len = d.length();
                    if len == 0.0 {
                        (0.0, Vector::ZERO, p_reg)
                    } else {
                        (len, d / len, p_reg)
                    }
                }
                _ => (0.0, Vector::ZERO, xa),
            }
        }
    }
}

fn check_region(r: &Region) -> Result<(), String> {
    let t = r.pose.translation;
    if ![t.x, t.y, t.z].iter().all(|v| v.is_finite()) || !r.pose.rotation.is_finite() {
        return Err("pose is not finite".into());
    }
    let ok = |v: f64| v.is_finite() && v > 0.0;
    match &r.shape {
        RegionShape::Ball(b) if !ok(b.radius) => Err(format!("radius {} must be > 0", b.radius)),
        RegionShape::Cuboid(c)
            if ![c.half_extents.x, c.half_extents.y, c.half_extents.z]
                .into_iter()
                .all(ok) =>
        {
            Err(format!("half extents {:?} must be > 0", c.half_extents))
        }
        RegionShape::Capsule(c)
            if !ok(c.radius)
                || ![c.segment.a, c.segment.b]
                    .iter()
                    .all(|p| p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) =>
        {
            Err("capsule radius must be > 0 and its segment finite".into())
        }
        _ => Ok(()),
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
