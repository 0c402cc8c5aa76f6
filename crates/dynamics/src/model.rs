//! The immutable robot description and the builder that makes one in code.
//!
//! A [`Model`] is a tree of **bodies** connected by one-degree-of-freedom
//! joints. Body 0 is the world (the URDF root link, welded to the world: fixed
//! base); body `i ≥ 1` is moved by joint `i − 1`, whose coordinate is `q[i − 1]`.
//! Parents always precede their children (`parent(i) < i`). Links attached by
//! fixed joints are not bodies: their inertia is merged into the body they
//! ride on, and their frame is kept as a [`Frame`] with a constant placement
//! on that body.

use crate::Error;
use crate::mimic::MimicMode;
use crate::spatial::{Inertia, Mat3, Motion, Transform, Vec3};

/// The motion a joint allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// Rotation about the axis, `q` in rad, limited.
    Revolute,
    /// Rotation about the axis, `q` a plain angle in rad (no cos/sin pair, no
    /// wrapping), unlimited.
    Continuous,
    /// Translation along the axis, `q` in m.
    Prismatic,
}

impl JointType {
    /// The URDF spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Continuous => "continuous",
            JointType::Prismatic => "prismatic",
        }
    }
}

/// Joint limits as the URDF gives them; absent limits are infinite.
/// Never enforced by the dynamics algorithms; controllers and IK read them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Velocity limit (rad/s or m/s), `≥ 0`.
    pub velocity: f64,
    /// Effort limit (N·m or N), `≥ 0`.
    pub effort: f64,
}

impl JointLimits {
    /// No limits at all.
    pub const NONE: Self = Self {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        velocity: f64::INFINITY,
        effort: f64::INFINITY,
    };
}

impl Default for JointLimits {
    fn default() -> Self {
        Self::NONE
    }
}

/// A URDF `<mimic>` tag: `q = multiplier · q_joint + offset`. Information
/// only under [`MimicMode::Independent`]; the coupling under
/// [`MimicMode::Coupled`].
#[derive(Debug, Clone, PartialEq)]
pub struct Mimic {
    /// The joint mimicked.
    pub joint: String,
    /// `q = multiplier · q_joint + offset`.
    pub multiplier: f64,
    /// See `multiplier`.
    pub offset: f64,
}

/// One moving joint (and the body it moves).
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Joint name.
    pub name: String,
    /// Joint type.
    pub joint_type: JointType,
    /// Unit axis in the joint frame (normalised from the URDF; may point any way).
    pub axis: Vec3,
    /// The parent body (0 = world).
    pub parent: usize,
    /// Placement of the joint frame in the parent body frame at `q = 0`.
    pub placement: Transform,
    /// Limits.
    pub limits: JointLimits,
    /// `<mimic>` tag, if any (see [`MimicMode`]).
    pub mimic: Option<Mimic>,
    /// Name of the link this joint moves (the body's own frame).
    pub child_link: String,
}

/// A named frame rigidly attached to a body: every URDF link is one.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Frame (link) name.
    pub name: String,
    /// The body it rides on (0 = world).
    pub body: usize,
    /// Its placement in the body frame.
    pub placement: Transform,
    /// The frame of the link's parent link (`None` for the root link).
    pub parent_frame: Option<usize>,
}

/// Index of a [`Frame`] in a [`Model`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FrameId(pub usize);

/// An immutable robot description. Build one with
/// [`Model::from_urdf_str`] or [`ModelBuilder`]; compute with a
/// [`Data`](crate::Data) made from it.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub(crate) name: String,
    pub(crate) gravity: Vec3,
    pub(crate) joints: Vec<Joint>,
    /// Per body (index 0 = world): parent body.
    pub(crate) parents: Vec<usize>,
    /// Per body: placement of the joint frame in the parent body frame.
    pub(crate) placements: Vec<Transform>,
    /// Per body: motion subspace `S` in the body frame (`(0, a)` revolute, `(a, 0)` prismatic).
    pub(crate) subspaces: Vec<Motion>,
    /// Per body: whether the joint is prismatic.
    pub(crate) prismatic: Vec<bool>,
    /// Per body: `Some((k, sign))` when the axis is `sign · e_k`, for the
    /// specialised joint transforms.
    pub(crate) axis_aligned: Vec<Option<(usize, f64)>>,
    /// Per body: spatial inertia in the body frame (fixed children merged).
    pub(crate) inertias: Vec<Inertia>,
    pub(crate) frames: Vec<Frame>,
    /// The coordinate names: every moving joint, or the degrees of
    /// freedom of a coupled model.
    pub(crate) joint_names: Vec<String>,
    pub(crate) fixed_joints: Vec<String>,
    /// The mimic coupling, `None` unless [`MimicMode::Coupled`] and some
    /// joint mimics another.
    pub(crate) coupling: Option<crate::mimic::Coupling>,
}

impl Model {
    /// Robot name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of moving joints (= moving bodies). Equal to [`nv`](Self::nv)
    /// unless the model couples mimic joints ([`MimicMode::Coupled`]).
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }

    /// Number of degrees of freedom, Pinocchio's name: the length of `q`,
    /// `q̇`, `τ` in every algorithm (`nq == nv`: continuous joints are one
    /// plain angle). The moving joints minus the coupled mimic joints.
    pub fn nv(&self) -> usize {
        self.joint_names.len()
    }

    /// The moving joints, in body order (mimic joints included). Joint `k`
    /// is coordinate `k` unless the model couples mimic joints; see
    /// [`coordinate_joint`](Self::coordinate_joint).
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The joint of coordinate `k` (`k < nv()`).
    pub fn coordinate_joint(&self, k: usize) -> Option<&Joint> {
        match &self.coupling {
            None => self.joints.get(k),
            Some(c) => c.dof_joints.get(k).map(|&j| &self.joints[j]),
        }
    }

    /// How the model treats mimic joints: [`MimicMode::Coupled`] only when
    /// it was asked for and some joint mimics another.
    pub fn mimic_mode(&self) -> MimicMode {
        if self.coupling.is_some() {
            MimicMode::Coupled
        } else {
            MimicMode::Independent
        }
    }

    /// For each moving joint (body order), the coordinate it follows and
    /// how: `q_joint = multiplier · q[coordinate] + offset`. The identity
    /// `(k, 1, 0)` for joint `k` of a model without coupling.
    pub fn joint_coordinates(&self) -> Vec<(usize, f64, f64)> {
        match &self.coupling {
            None => (0..self.joints.len()).map(|k| (k, 1.0, 0.0)).collect(),
            Some(c) => c.map.clone(),
        }
    }

    /// Coordinate names (the degrees of freedom), in coordinate order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Names of the URDF fixed joints (merged away).
    pub fn fixed_joints(&self) -> &[String] {
        &self.fixed_joints
    }

    /// Coordinate index of a joint (`None` for a coupled mimic joint).
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joint_names.iter().position(|n| n == name)
    }

    /// Every frame (one per URDF link); `FrameId(0)` is the root link.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// The frame of a link.
    pub fn frame_id(&self, name: &str) -> Option<FrameId> {
        self.frames.iter().position(|f| f.name == name).map(FrameId)
    }

    /// Like [`frame_id`](Self::frame_id), as an error naming the frame.
    ///
    /// # Errors
    /// [`Error::UnknownFrame`].
    pub fn require_frame(&self, name: &str) -> Result<FrameId, Error> {
        self.frame_id(name).ok_or_else(|| Error::UnknownFrame {
            name: name.to_owned(),
        })
    }

    /// The root link's name (the world frame).
    pub fn root_link(&self) -> &str {
        &self.frames[0].name
    }

    /// Links that are no other link's parent, in frame order.
    pub fn leaf_links(&self) -> Vec<FrameId> {
        let mut is_parent = vec![false; self.frames.len()];
        for f in &self.frames {
            if let Some(p) = f.parent_frame {
                is_parent[p] = true;
            }
        }
        (0..self.frames.len())
            .filter(|&i| !is_parent[i])
            .map(FrameId)
            .collect()
    }

    /// Number of joints that move `frame` (the depth of its body in the tree).
    ///
    /// # Panics
    /// If `frame` is not a frame of this model.
    pub fn support_depth(&self, frame: FrameId) -> usize {
        let mut b = self.frames[frame.0].body;
        let mut d = 0;
        while b != 0 {
            d += 1;
            b = self.parents[b];
        }
        d
    }

    /// The leaf link moved by the most joints (the first such in frame
    /// order): the natural end effector to benchmark or test a Jacobian on.
    pub fn deepest_leaf(&self) -> Option<FrameId> {
        self.leaf_links()
            .into_iter()
            .rev()
            .max_by_key(|&f| self.support_depth(f))
    }

    /// Gravity acceleration in world coordinates (m/s²), `[0, 0, −9.81]` by default.
    pub fn gravity(&self) -> Vec3 {
        self.gravity
    }

    /// Sets the gravity vector (world coordinates, m/s²).
    pub fn set_gravity(&mut self, g: Vec3) {
        self.gravity = g;
    }

    /// Parent body of body `i` (body `i ≥ 1` is moved by joint `i − 1`).
    ///
    /// # Panics
    /// If `body > n_joints()`.
    pub fn parent_body(&self, body: usize) -> usize {
        self.parents[body]
    }

    /// Spatial inertia of body `i` in its own frame (fixed children merged).
    ///
    /// # Panics
    /// If `body > n_joints()`.
    pub fn body_inertia(&self, body: usize) -> &Inertia {
        &self.inertias[body]
    }

    /// Scales body `body`'s spatial inertia (mass, first moment and
    /// rotational inertia) by `factor`, as a uniform change of density: the
    /// centre of mass stays, the mass becomes `factor · m` (e.g. a ±20 % mass
    /// error in a robustness sweep).
    ///
    /// # Errors
    /// [`Error::UnknownBody`] for the world (0) or a body past the last;
    /// [`Error::NegativeMass`] for a factor that is not positive and finite.
    pub fn scale_body_inertia(&mut self, body: usize, factor: f64) -> Result<(), Error> {
        if body == 0 || body >= self.inertias.len() {
            return Err(Error::UnknownBody {
                index: body,
                n_bodies: self.inertias.len(),
            });
        }
        if !(factor.is_finite() && factor > 0.0) {
            return Err(Error::NegativeMass {
                link: self.joints[body - 1].child_link.clone(),
                mass: factor * self.inertias[body].mass,
            });
        }
        let i = &mut self.inertias[body];
        i.mass *= factor;
        i.first_moment *= factor;
        i.rot_origin *= factor;
        Ok(())
    }

    /// Total mass of the moving bodies (kg).
    pub fn moving_mass(&self) -> f64 {
        self.inertias[1..].iter().fold(0.0, |sum, i| sum + i.mass)
    }

    /// A configuration drawn with `uniform(lo, hi)` per joint: within the
    /// position limits; where a side is unlimited the range extends 2π rad
    /// (revolute) or 2 m (prismatic) from the other side, and is `[−π, π]` /
    /// `[−1, 1]` when both are. For seeded test inputs, benchmarks and
    /// sampling-based checks.
    pub fn sample_configuration(&self, mut uniform: impl FnMut(f64, f64) -> f64) -> Vec<f64> {
        (0..self.nv())
            .filter_map(|k| self.coordinate_joint(k))
            .map(|j| {
                let wide = if j.joint_type == JointType::Prismatic {
                    1.0
                } else {
                    std::f64::consts::PI
                };
                let (lo, hi) = match (j.limits.lower.is_finite(), j.limits.upper.is_finite()) {
                    (true, true) => (j.limits.lower, j.limits.upper),
                    (true, false) => (j.limits.lower, j.limits.lower + 2.0 * wide),
                    (false, true) => (j.limits.upper - 2.0 * wide, j.limits.upper),
                    (false, false) => (-wide, wide),
                };
                uniform(lo, hi)
            })
            .collect()
    }

    /// Position limits as `(lower, upper)` vectors, per coordinate (a
    /// coupled mimic joint's own limits are not among them).
    pub fn position_limits(&self) -> (Vec<f64>, Vec<f64>) {
        let joints = || (0..self.nv()).filter_map(|k| self.coordinate_joint(k));
        (
            joints().map(|j| j.limits.lower).collect(),
            joints().map(|j| j.limits.upper).collect(),
        )
    }
}

/// Makes a [`Model`] in code, link by link, the way a URDF describes it.
///
/// ```
/// use shri_dynamics::{ModelBuilder, JointType, Transform, Inertia, Vec3, Mat3};
/// // a planar 2R arm in the world x–z plane; joint axes −y, so positive
/// // angles are counter-clockwise seen with x right and z up (they lift the arm)
/// let rod = |m: f64, l: f64| Inertia::from_com(m, Vec3::new(l / 2.0, 0.0, 0.0),
///     Mat3::from_diagonal(&Vec3::new(0.0, m * l * l / 12.0, m * l * l / 12.0)));
/// let mut b = ModelBuilder::new("two_link", "base");
/// b.add_joint("base", "j1", JointType::Revolute, Transform::IDENTITY, -Vec3::y(), "link1", rod(1.0, 1.0))?;
/// b.add_joint("link1", "j2", JointType::Revolute,
///     Transform::new(Mat3::identity(), Vec3::new(1.0, 0.0, 0.0)), -Vec3::y(), "link2", rod(1.0, 1.0))?;
/// b.add_fixed_link("link2", "tip", Transform::new(Mat3::identity(), Vec3::new(1.0, 0.0, 0.0)), None)?;
/// let model = b.build()?;
/// assert_eq!(model.nv(), 2);
/// # Ok::<(), shri_dynamics::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct ModelBuilder {
    model: Model,
    mimic_mode: MimicMode,
    /// Negative inertia eigenvalues down to `−inertia_slack` (kg m²) are
    /// accepted (the URDF loader's robot-scale tolerance).
    pub(crate) inertia_slack: f64,
}

impl ModelBuilder {
    /// A robot with only its root link (welded to the world).
    pub fn new(name: &str, root_link: &str) -> Self {
        Self {
            model: Model {
                name: name.to_owned(),
                gravity: Vec3::new(0.0, 0.0, -9.81),
                joints: Vec::new(),
                parents: vec![0],
                placements: vec![Transform::IDENTITY],
                subspaces: vec![Motion::ZERO],
                prismatic: vec![false],
                axis_aligned: vec![None],
                inertias: vec![Inertia::ZERO],
                frames: vec![Frame {
                    name: root_link.to_owned(),
                    body: 0,
                    placement: Transform::IDENTITY,
                    parent_frame: None,
                }],
                joint_names: Vec::new(),
                fixed_joints: Vec::new(),
                coupling: None,
            },
            mimic_mode: MimicMode::Independent,
            inertia_slack: 0.0,
        }
    }

    fn link(&self, name: &str) -> Result<usize, Error> {
        self.model
            .frames
            .iter()
            .position(|f| f.name == name)
            .ok_or_else(|| Error::UnknownFrame {
                name: name.to_owned(),
            })
    }

    fn check_new_link(&self, name: &str) -> Result<(), Error> {
        if self.model.frames.iter().any(|f| f.name == name) {
            return Err(Error::DuplicateName {
                kind: "link",
                name: name.to_owned(),
            });
        }
        Ok(())
    }

    /// Adds a moving joint from `parent_link` to a new link `child_link` with
    /// inertia `inertia` (in the child link frame). `origin` places the joint
    /// frame in the parent link frame at `q = 0`; `axis` (joint-frame
    /// coordinates, any non-zero length) is normalised. Returns the child's
    /// frame.
    ///
    /// # Errors
    /// Unknown parent, duplicate names, a zero or non-finite axis, a non-finite
    /// origin, an invalid inertia.
    #[allow(clippy::too_many_arguments)]
    pub fn add_joint(
        &mut self,
        parent_link: &str,
        joint: &str,
        joint_type: JointType,
        origin: Transform,
        axis: Vec3,
        child_link: &str,
        inertia: Inertia,
    ) -> Result<FrameId, Error> {
        let parent_frame = self.link(parent_link)?;
        self.check_new_link(child_link)?;
        if self
            .model
            .joint_names
            .iter()
            .chain(&self.model.fixed_joints)
            .any(|n| n == joint)
        {
            return Err(Error::DuplicateName {
                kind: "joint",
                name: joint.to_owned(),
            });
        }
        check_transform(&origin, &format!("joint '{joint}' <origin>"))?;
        check_vec(&axis, &format!("joint '{joint}' <axis>"), "xyz")?;
        // scale by the largest entry first: no overflow for 1e308, no
        // underflow for 1e-320
        let largest = axis.amax();
        if largest == 0.0 {
            return Err(Error::ZeroAxis {
                joint: joint.to_owned(),
            });
        }
        let scaled = axis / largest;
        let axis = scaled / scaled.norm();
        check_inertia(&inertia, child_link, self.inertia_slack)?;
        let pf = &self.model.frames[parent_frame];
        let parent = pf.body;
        let placement = pf.placement.compose(&origin);
        let body = self.model.parents.len();
        let prismatic = joint_type == JointType::Prismatic;
        let limits = JointLimits::NONE;
        self.model.joints.push(Joint {
            name: joint.to_owned(),
            joint_type,
            axis,
            parent,
            placement,
            limits,
            mimic: None,
            child_link: child_link.to_owned(),
        });
        self.model.joint_names.push(joint.to_owned());
        self.model.parents.push(parent);
        self.model.placements.push(placement);
        self.model.subspaces.push(if prismatic {
            Motion::new(axis, Vec3::zeros())
        } else {
            Motion::new(Vec3::zeros(), axis)
        });
        self.model.prismatic.push(prismatic);
        let aligned = (0..3).find_map(|k| {
            let others_zero = (0..3).all(|i| i == k || axis[i] == 0.0);
            (others_zero && axis[k].abs() == 1.0).then_some((k, axis[k]))
        });
        self.model.axis_aligned.push(aligned);
        self.model.inertias.push(inertia);
        self.model.frames.push(Frame {
            name: child_link.to_owned(),
            body,
            placement: Transform::IDENTITY,
            parent_frame: Some(parent_frame),
        });
        Ok(FrameId(self.model.frames.len() - 1))
    }

    /// Attaches a new link rigidly to `parent_link` at `origin` (a URDF fixed
    /// joint; pass its name as `joint` through [`add_fixed_joint`](Self::add_fixed_joint)
    /// to record it). Its inertia (in its own frame), if any, is merged into
    /// the body it rides on.
    ///
    /// # Errors
    /// As [`add_joint`](Self::add_joint).
    pub fn add_fixed_link(
        &mut self,
        parent_link: &str,
        link: &str,
        origin: Transform,
        inertia: Option<Inertia>,
    ) -> Result<FrameId, Error> {
        let parent_frame = self.link(parent_link)?;
        self.check_new_link(link)?;
        check_transform(&origin, &format!("link '{link}' fixed <origin>"))?;
        let pf = &self.model.frames[parent_frame];
        let body = pf.body;
        let placement = pf.placement.compose(&origin);
        if let Some(inertia) = inertia {
            check_inertia(&inertia, link, self.inertia_slack)?;
            let merged = inertia.transformed(&placement);
            self.model.inertias[body] += merged;
        }
        self.model.frames.push(Frame {
            name: link.to_owned(),
            body,
            placement,
            parent_frame: Some(parent_frame),
        });
        Ok(FrameId(self.model.frames.len() - 1))
    }

    /// [`add_fixed_link`](Self::add_fixed_link), recording the fixed joint's name.
    ///
    /// # Errors
    /// As [`add_fixed_link`](Self::add_fixed_link), and a duplicate joint name.
    pub fn add_fixed_joint(
        &mut self,
        parent_link: &str,
        joint: &str,
        origin: Transform,
        child_link: &str,
        inertia: Option<Inertia>,
    ) -> Result<FrameId, Error> {
        if self
            .model
            .joint_names
            .iter()
            .chain(&self.model.fixed_joints)
            .any(|n| n == joint)
        {
            return Err(Error::DuplicateName {
                kind: "joint",
                name: joint.to_owned(),
            });
        }
        let id = self.add_fixed_link(parent_link, child_link, origin, inertia)?;
        self.model.fixed_joints.push(joint.to_owned());
        Ok(id)
    }

    /// Sets the limits of a joint added before.
    ///
    /// # Errors
    /// Unknown joint, NaN, `lower > upper`, negative velocity or effort.
    pub fn set_limits(&mut self, joint: &str, limits: JointLimits) -> Result<(), Error> {
        let idx = self
            .model
            .joint_names
            .iter()
            .position(|n| n == joint)
            .ok_or_else(|| Error::UnknownJoint {
                name: joint.to_owned(),
            })?;
        let bad = |reason: String| Error::InvalidLimits {
            joint: joint.to_owned(),
            reason,
        };
        let JointLimits {
            lower,
            upper,
            velocity,
            effort,
        } = limits;
        if [lower, upper, velocity, effort].iter().any(|v| v.is_nan()) {
            return Err(bad("a limit is NaN".into()));
        }
        if lower > upper {
            return Err(bad(format!("lower {lower} > upper {upper}")));
        }
        if velocity < 0.0 || effort < 0.0 {
            return Err(bad(format!(
                "negative velocity {velocity} or effort {effort} limit"
            )));
        }
        self.model.joints[idx].limits = limits;
        Ok(())
    }

    /// Records a `<mimic>` tag (a coupling under [`MimicMode::Coupled`],
    /// information only otherwise).
    ///
    /// # Errors
    /// Unknown joint.
    pub fn set_mimic(&mut self, joint: &str, mimic: Mimic) -> Result<(), Error> {
        let idx = self
            .model
            .joint_names
            .iter()
            .position(|n| n == joint)
            .ok_or_else(|| Error::UnknownJoint {
                name: joint.to_owned(),
            })?;
        self.model.joints[idx].mimic = Some(mimic);
        Ok(())
    }

    /// Sets gravity (world coordinates, m/s²).
    pub fn set_gravity(&mut self, g: Vec3) -> &mut Self {
        self.model.gravity = g;
        self
    }

    /// The model as built so far.
    pub fn model_ref(&self) -> &Model {
        &self.model
    }

    /// How [`build`](Self::build) treats the mimic tags; independent by
    /// default.
    pub fn set_mimic_mode(&mut self, mode: MimicMode) -> &mut Self {
        self.mimic_mode = mode;
        self
    }

    /// The finished model.
    ///
    /// # Errors
    /// Under [`MimicMode::Coupled`], [`Error::InvalidMimic`] for a mimic tag
    /// naming a joint that is not a moving joint of the model, or a loop
    /// of mimic tags (every other check is done as links are added).
    pub fn build(self) -> Result<Model, Error> {
        let mut model = self.model;
        if self.mimic_mode == MimicMode::Coupled {
            model.coupling = crate::mimic::Coupling::resolve(&model.joints)?;
            if let Some(c) = &model.coupling {
                model.joint_names = c
                    .dof_joints
                    .iter()
                    .map(|&j| model.joints[j].name.clone())
                    .collect();
            }
        }
        Ok(model)
    }
}

pub(crate) fn check_vec(v: &Vec3, element: &str, attribute: &str) -> Result<(), Error> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFinite {
            element: element.to_owned(),
            attribute: attribute.to_owned(),
            value: format!("{} {} {}", v.x, v.y, v.z),
        })
    }
}

fn check_transform(x: &Transform, element: &str) -> Result<(), Error> {
    check_vec(&x.trans, element, "xyz")?;
    if x.rot.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFinite {
            element: element.to_owned(),
            attribute: "rpy".into(),
            value: format!("{:?}", x.rot),
        })
    }
}

/// Mass must be finite and `≥ 0`; the rotational inertia about the centre of
/// mass symmetric positive semi-definite: its smallest eigenvalue not below
/// `−max(1e-12 · its own largest, slack)` (`slack` in kg m²: the URDF
/// loader's robot-scale tolerance, [`crate::INERTIA_TOLERANCE`]).
pub(crate) fn check_inertia(i: &Inertia, link: &str, slack: f64) -> Result<(), Error> {
    let element = format!("link '{link}' <inertial>");
    if !i.mass.is_finite() {
        return Err(Error::NonFinite {
            element,
            attribute: "mass".into(),
            value: i.mass.to_string(),
        });
    }
    if i.mass < 0.0 {
        return Err(Error::NegativeMass {
            link: link.to_owned(),
            mass: i.mass,
        });
    }
    check_vec(&i.first_moment, &element, "origin")?;
    if !i.rot_origin.iter().all(|v| v.is_finite()) {
        return Err(Error::NonFinite {
            element,
            attribute: "inertia".into(),
            value: format!("{:?}", i.rot_origin),
        });
    }
    let ic: Mat3 = i.rot_com();
    let sym = (ic + ic.transpose()) * 0.5;
    let eig = sym.symmetric_eigenvalues();
    let min = eig.min();
    let scale = eig.amax().max(f64::MIN_POSITIVE);
    let tolerance = (1e-12 * scale).max(slack);
    if min < -tolerance {
        return Err(Error::InvalidInertia {
            link: link.to_owned(),
            min_eigenvalue: min,
            tolerance: -tolerance,
        });
    }
    Ok(())
}
