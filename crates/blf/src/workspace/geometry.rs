//! The geometry: allowed and forbidden [`Region`]s (parry3d-f64 shapes
//! placed in the world), the [`Tracked`] bodies, and the exact queries the
//! derivation needs (depth, distance, separating plane, a region's faces).

use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::{ClosestPoints, closest_points};
use parry3d_f64::shape::{Ball, Capsule, ConvexPolyhedron, Cuboid, Segment, Shape};

use super::WorkspaceError;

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
        let hull = ConvexPolyhedron::from_convex_hull(&pts).ok_or_else(|| {
            WorkspaceError::Config(shri_core::ConfigError::new(
                format!("region '{name}'"),
                "the convex hull of the points is degenerate",
            ))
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

/// A region's geometry in world terms, for the certificates.
pub(super) enum ShapePose {
    Ball { c: Vector, radius: f64 },
    Cuboid { pose: Pose, half: [f64; 3] },
    Hull { pose: Pose, n_faces: usize },
    Capsule { a: Vector, b: Vector, radius: f64 },
}

impl Region {
    pub(super) fn shape_pose(&self) -> ShapePose {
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
pub(super) fn face_plane(h: &ConvexPolyhedron, f: usize) -> (Vector, f64) {
    let face = &h.faces()[f];
    let v = h.vertices_adj_to_face()[face.first_vertex_or_edge as usize] as usize;
    let p = h.points()[v];
    (face.normal, face.normal.dot(p))
}

/// Signed depth of a world point in a region (positive inside).
pub(super) fn depth_in(reg: &Region, x: Vector) -> f64 {
    let proj = reg.as_shape().project_point(&reg.pose, x, false);
    let d = (proj.point - x).length();
    if proj.is_inside { d } else { -d }
}

/// Distance from a point or segment to a region (0 when touching or inside).
pub(super) fn distance_to(reg: &Region, xa: Vector, xb: Option<Vector>) -> f64 {
    separation(reg, xa, xb).0
}

/// Distance, separating normal (from the region towards the body) and the
/// region's closest point.
pub(super) fn separation(reg: &Region, xa: Vector, xb: Option<Vector>) -> (f64, Vector, Vector) {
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

pub(super) fn check_region(r: &Region) -> Result<(), String> {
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
