//! URDF to [`Model`].
//!
//! Parsing is done on the text (never the file system: the caller reads the
//! file) in two steps:
//!
//! 1. [`parse`] reads the document with `roxmltree`, as the ROS URDF parser
//!    reads it: malformed XML is an error with its line and column; a
//!    missing attribute that carries kinematics or dynamics and a number
//!    that is NaN, infinite or not a number are errors naming the element
//!    and its line; an unknown joint type names the joint; elements that
//!    carry neither
//!    (unknown ones where links and joints have their children, repeated
//!    ones) are ignored with a [`UrdfWarning`] naming them.
//! 2. The tree is checked (missing links, several parents, cycles, several
//!    roots: these errors name the joints and links, whose names are
//!    unique in a valid document, not lines), the inertias validated against the robot's scale
//!    ([`INERTIA_TOLERANCE`]), the mimic joints resolved
//!    ([`MimicMode`]), and the model built with fixed joints merged.
//!
//! Conventions: the root link is welded to the world; links without
//! `<inertial>` are massless; `continuous` joints use a plain angle and have no
//! position limits; an absent limit attribute is infinite (a revolute joint
//! with no `<limit>` is unlimited); `<mimic>` joints are independent
//! coordinates unless [`UrdfOptions::mimic`] says
//! [`MimicMode::Coupled`]; `floating`, `planar` and `spherical` joints are
//! [`Error::Unsupported`] (fixed base only); `<dynamics>` (damping,
//! friction), transmissions and geometry are not modelled.

mod parse;

use std::collections::HashMap;
use std::fmt;

use crate::Error;
use crate::mimic::MimicMode;
use crate::model::{JointLimits, JointType, Mimic, Model, ModelBuilder, check_inertia};
use crate::spatial::Inertia;

/// Relative tolerance on an inertia tensor's negative eigenvalues, relative
/// to the **robot's** scale: the largest principal moment of inertia of the
/// links that move (the root link and what is welded to it never move, so
/// a heavy base does not widen it; all links when none moves).
///
/// A tensor whose smallest eigenvalue `λ` is negative but not below
/// `−INERTIA_TOLERANCE · λ_robot` is accepted with
/// [`UrdfWarning::InertiaNotPositive`] and used as written (as Pinocchio
/// and the ROS tools use it, so that results still match theirs): its
/// non-physical part is a millionth of the robot's moving inertia or less.
/// Where it still makes `M(q)` indefinite (a light leaf link whose only
/// inertia about its joint axis is that tensor), forward dynamics say so
/// ([`Error::SingularMassMatrix`], [`Error::MassNotPositiveDefinite`]).
/// Below the tolerance it is [`Error::InvalidInertia`]. (TIAGo's antenna
/// links, mass 1 mg, welded to its base, have `λ = −3.5e-8 kg m²` against
/// the `0.25 kg m²` of its moving links: accepted. A tensor off by a
/// percent of the robot's scale: refused.) Rounding-level negatives
/// (`−1e-12` of the tensor's own scale) are accepted silently.
pub const INERTIA_TOLERANCE: f64 = 1e-6;

/// How to read a URDF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UrdfOptions {
    /// How `<mimic>` joints are modelled; [`MimicMode::Independent`] by
    /// default (Pinocchio's default too).
    pub mimic: MimicMode,
    /// The relative tolerance on negative inertia eigenvalues,
    /// [`INERTIA_TOLERANCE`] by default. `f64::INFINITY` accepts every
    /// tensor with a warning (to reproduce another tool's results on a
    /// robot file whose inertias are wrong; the dynamics are then not
    /// physical).
    pub inertia_tolerance: f64,
}

impl Default for UrdfOptions {
    fn default() -> Self {
        Self {
            mimic: MimicMode::Independent,
            inertia_tolerance: INERTIA_TOLERANCE,
        }
    }
}

impl UrdfOptions {
    /// These options with `mimic` set.
    pub fn with_mimic(mut self, mimic: MimicMode) -> Self {
        self.mimic = mimic;
        self
    }

    /// These options with `inertia_tolerance` set (NaN or negative values
    /// count as 0: no negative eigenvalue beyond rounding accepted).
    pub fn with_inertia_tolerance(mut self, tolerance: f64) -> Self {
        self.inertia_tolerance = if tolerance >= 0.0 { tolerance } else { 0.0 };
        self
    }
}

/// Something in a URDF that was accepted but not used as written, or not
/// used at all. The model is still built; show these to the user.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum UrdfWarning {
    /// An element the URDF format does not define where it stands
    /// (e.g. `<sensor>` inside a `<link>`), ignored.
    UnknownElement {
        /// The element and its line, e.g. `link 'l1' <sensor> (line 12)`.
        element: String,
    },
    /// A second `<inertial>`, `<origin>`, `<axis>`, … of the same parent,
    /// ignored (the first one counts, as in the ROS URDF parser).
    Repeated {
        /// The element and its line.
        element: String,
    },
    /// An attribute not read (`quat_xyzw` in a version-1.0 document).
    IgnoredAttribute {
        /// The element and its line.
        element: String,
        /// The attribute.
        attribute: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// An inertia tensor with a negative eigenvalue, within the
    /// tolerance ([`INERTIA_TOLERANCE`] of the robot's scale by default),
    /// used as written.
    InertiaNotPositive {
        /// The link.
        link: String,
        /// Its smallest eigenvalue (kg m²).
        min_eigenvalue: f64,
        /// The most negative eigenvalue accepted for this robot (kg m²).
        tolerance: f64,
        /// The relative tolerance in force.
        relative: f64,
    },
    /// A `<mimic>` joint modelled as an independent degree of freedom
    /// ([`MimicMode::Independent`]): nothing keeps it at
    /// `multiplier · q_mimicked + offset`.
    MimicIndependent {
        /// The mimic joint.
        joint: String,
        /// The joint it mimics.
        mimics: String,
    },
    /// A `<mimic>` that cannot be applied (it names a joint that does not
    /// exist or does not move, or it sits on a fixed joint), ignored in
    /// [`MimicMode::Independent`].
    MimicIgnored {
        /// The joint with the tag.
        joint: String,
        /// Why it is ignored.
        reason: String,
    },
}

impl fmt::Display for UrdfWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UnknownElement { element } => {
                write!(f, "{element}: unknown element, ignored")
            }
            Self::Repeated { element } => {
                write!(f, "{element}: repeated element, ignored (the first counts)")
            }
            Self::IgnoredAttribute {
                element,
                attribute,
                reason,
            } => write!(f, "{element}: attribute '{attribute}' ignored: {reason}"),
            Self::InertiaNotPositive {
                link,
                min_eigenvalue,
                relative,
                ..
            } if relative.is_infinite() => write!(
                f,
                "link '{link}': inertia tensor has a negative eigenvalue {min_eigenvalue:.3e} kg m² \
                 (accepted: the inertia tolerance is set to inf), used as written"
            ),
            Self::InertiaNotPositive {
                link,
                min_eigenvalue,
                tolerance,
                relative,
            } => write!(
                f,
                "link '{link}': inertia tensor has a negative eigenvalue {min_eigenvalue:.3e} kg m² \
                 (within the tolerance {tolerance:.3e}: {relative:e} of the largest principal \
                 inertia of a moving link), used as written"
            ),
            Self::MimicIndependent { joint, mimics } => write!(
                f,
                "joint '{joint}' mimics '{mimics}': modelled as an independent degree of freedom \
                 (mimic = \"independent\"; \"coupled\" makes it follow '{mimics}')"
            ),
            Self::MimicIgnored { joint, reason } => {
                write!(f, "joint '{joint}': <mimic> ignored: {reason}")
            }
        }
    }
}

/// A model read from a URDF and what was noticed on the way.
#[derive(Debug, Clone)]
pub struct LoadedUrdf {
    /// The model.
    pub model: Model,
    /// Everything accepted but not used as written, in document order
    /// (parsing first, then inertias, then mimic joints).
    pub warnings: Vec<UrdfWarning>,
}

/// The largest and smallest eigenvalue of an `<inertia>` as written.
fn tensor_extremes(i: &parse::Inertial) -> (f64, f64) {
    let eig = i.tensor_matrix().symmetric_eigenvalues();
    (eig.max(), eig.min())
}

/// The inertia of a URDF `<inertial>` in its link's frame.
fn inertia(i: &parse::Inertial) -> Inertia {
    let o = i.origin;
    let i_c = o.rot * i.tensor_matrix() * o.rot.transpose();
    Inertia::from_com(i.mass, o.trans, i_c)
}

impl Model {
    /// Builds a model from URDF text, with the default [`UrdfOptions`]
    /// (mimic joints independent) and its warnings dropped: see
    /// [`Model::load_urdf_str`] to read them.
    ///
    /// ```
    /// let urdf = shri_dynamics::robots::TWO_LINK_CH4;
    /// let model = shri_dynamics::Model::from_urdf_str(urdf)?;
    /// assert_eq!(model.nv(), 2);
    /// # Ok::<(), shri_dynamics::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`Model::load_urdf_str`].
    pub fn from_urdf_str(text: &str) -> Result<Model, Error> {
        Ok(Self::load_urdf_str(text, UrdfOptions::default())?.model)
    }

    /// Builds a model from URDF text with `options`; the warnings say what
    /// was ignored or used with a tolerance.
    ///
    /// ```
    /// use shri_dynamics::{MimicMode, Model, UrdfOptions, robots};
    /// let independent = Model::load_urdf_str(robots::TREE, UrdfOptions::default())?;
    /// assert!(independent.warnings.iter().any(|w| w.to_string().contains("mimics")));
    /// let coupled = Model::load_urdf_str(robots::TREE, UrdfOptions::default().with_mimic(MimicMode::Coupled))?;
    /// assert_eq!(coupled.model.nv(), independent.model.nv() - 1);
    /// # Ok::<(), shri_dynamics::Error>(())
    /// ```
    ///
    /// # Errors
    /// A typed [`Error`] naming the element for: malformed XML, a missing
    /// required attribute or element ([`Error::Urdf`], with its line),
    /// unknown or unsupported joint types, NaN/infinite/unparsable numbers,
    /// missing parent or child links, duplicate names, a link with several
    /// parents, a cycle, several roots, negative mass, an inertia that is
    /// not positive semi-definite beyond [`INERTIA_TOLERANCE`], a zero axis
    /// on a moving joint, invalid limits; with [`MimicMode::Coupled`], a
    /// `<mimic>` that cannot be resolved ([`Error::InvalidMimic`]).
    pub fn load_urdf_str(text: &str, options: UrdfOptions) -> Result<LoadedUrdf, Error> {
        let mut warnings = Vec::new();
        let robot = parse::parse(text, &mut warnings)?;

        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(Error::DuplicateName {
                    kind: "link",
                    name: l.name.clone(),
                });
            }
        }
        let mut joint_index: HashMap<&str, usize> = HashMap::new();
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
        for (j, joint) in robot.joints.iter().enumerate() {
            if joint_index.insert(joint.name.as_str(), j).is_some() {
                return Err(Error::DuplicateName {
                    kind: "joint",
                    name: joint.name.clone(),
                });
            }
            let find = |role: &'static str, link: &str| {
                link_index
                    .get(link)
                    .copied()
                    .ok_or_else(|| Error::MissingLink {
                        joint: joint.name.clone(),
                        role,
                        link: link.to_owned(),
                    })
            };
            let p = find("parent", &joint.parent)?;
            let c = find("child", &joint.child)?;
            if let Some(first) = parent_joint[c] {
                return Err(Error::MultipleParents {
                    link: joint.child.clone(),
                    first: robot.joints[first].name.clone(),
                    second: joint.name.clone(),
                });
            }
            parent_joint[c] = Some(j);
            children[p].push(j);
            if matches!(
                joint.kind,
                parse::Kind::Floating | parse::Kind::Planar | parse::Kind::Spherical
            ) {
                return Err(Error::Unsupported {
                    joint: joint.name.clone(),
                    joint_type: joint.kind.as_str().to_owned(),
                    reason: "only fixed-base trees of revolute, continuous, prismatic and fixed joints are modelled",
                });
            }
        }
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&i| parent_joint[i].is_none())
            .collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] if robot.links.is_empty() => return Err(Error::NoRoot),
            [] => {
                return Err(Error::Cycle {
                    link: robot.links[0].name.clone(),
                });
            }
            many => {
                return Err(Error::MultipleRoots {
                    roots: many.iter().map(|&i| robot.links[i].name.clone()).collect(),
                });
            }
        };

        // inertias against the robot's scale, before any is used: the
        // largest principal inertia of a link that moves (the root and
        // what is welded to it never do; all links if none moves)
        // (at most one step per link: a cycle, refused below, ends the walk)
        let moves = |mut link: usize| {
            for _ in 0..robot.links.len() {
                let Some(j) = parent_joint[link] else { break };
                let joint = &robot.joints[j];
                if joint.kind != parse::Kind::Fixed {
                    return true;
                }
                link = link_index[joint.parent.as_str()];
            }
            false
        };
        let largest = |only_moving: bool| {
            (0..robot.links.len())
                .filter(|&l| !only_moving || moves(l))
                .filter_map(|l| robot.links[l].inertial.as_ref())
                .map(|i| tensor_extremes(i).0)
                .fold(0.0_f64, f64::max)
        };
        let scale = match largest(true) {
            s if s > 0.0 => s,
            _ => largest(false),
        };
        let relative = options.inertia_tolerance;
        let slack = if relative == f64::INFINITY {
            f64::INFINITY
        } else {
            relative * scale
        };
        for link in &robot.links {
            let Some(i) = &link.inertial else { continue };
            // the root is welded to the world: its inertia never moves, but
            // a bad one is still a bad document
            check_inertia(&inertia(i), &link.name, slack)?;
            let (max, min) = tensor_extremes(i);
            if min < -1e-12 * max.max(f64::MIN_POSITIVE) {
                warnings.push(UrdfWarning::InertiaNotPositive {
                    link: link.name.clone(),
                    min_eigenvalue: min,
                    tolerance: -slack,
                    relative,
                });
            }
        }

        let root_link = &robot.links[root];
        let mut b = ModelBuilder::new(&robot.name, &root_link.name);
        b.inertia_slack = slack;
        // depth-first, children in document order: parents precede children
        let mut stack: Vec<usize> = children[root].iter().rev().copied().collect();
        let mut visited = 1usize;
        while let Some(j) = stack.pop() {
            let joint = &robot.joints[j];
            let child = link_index[joint.child.as_str()];
            visited += 1;
            let link = &robot.links[child];
            let jt = match joint.kind {
                parse::Kind::Revolute => JointType::Revolute,
                parse::Kind::Continuous => JointType::Continuous,
                parse::Kind::Prismatic => JointType::Prismatic,
                _ => {
                    b.add_fixed_joint(
                        &joint.parent,
                        &joint.name,
                        joint.origin,
                        &link.name,
                        link.inertial.as_ref().map(inertia),
                    )?;
                    stack.extend(children[child].iter().rev().copied());
                    continue;
                }
            };
            b.add_joint(
                &joint.parent,
                &joint.name,
                jt,
                joint.origin,
                joint.axis,
                &link.name,
                link.inertial.as_ref().map_or(Inertia::ZERO, inertia),
            )?;
            let l = joint.limit;
            let (lower, upper) = if jt == JointType::Continuous {
                (f64::NEG_INFINITY, f64::INFINITY)
            } else {
                (
                    l.lower.unwrap_or(f64::NEG_INFINITY),
                    l.upper.unwrap_or(f64::INFINITY),
                )
            };
            b.set_limits(
                &joint.name,
                JointLimits {
                    lower,
                    upper,
                    velocity: l.velocity.unwrap_or(f64::INFINITY),
                    effort: l.effort.unwrap_or(f64::INFINITY),
                },
            )?;
            stack.extend(children[child].iter().rev().copied());
        }
        if visited != robot.links.len() {
            // every link has at most one parent and exactly one has none, so
            // the unreached ones hang on a loop
            let lost = (0..robot.links.len())
                .find(|&i| b.model_ref().frame_id(&robot.links[i].name).is_none())
                .unwrap_or(0);
            return Err(Error::Cycle {
                link: robot.links[lost].name.clone(),
            });
        }

        // mimic tags, in document order
        for joint in &robot.joints {
            let Some(m) = &joint.mimic else { continue };
            let moving = |name: &str| {
                joint_index
                    .get(name)
                    .is_some_and(|&k| robot.joints[k].kind != parse::Kind::Fixed)
            };
            if joint.kind == parse::Kind::Fixed {
                // nothing to couple: ignored in both modes, as Pinocchio does
                warnings.push(UrdfWarning::MimicIgnored {
                    joint: joint.name.clone(),
                    reason: "it is on a fixed joint".to_owned(),
                });
                continue;
            }
            let problem = if !joint_index.contains_key(m.joint.as_str()) {
                Some(format!("joint '{}' does not exist", m.joint))
            } else if !moving(&m.joint) {
                Some(format!("joint '{}' is fixed", m.joint))
            } else {
                None
            };
            match (problem, options.mimic) {
                (Some(reason), MimicMode::Independent) => {
                    warnings.push(UrdfWarning::MimicIgnored {
                        joint: joint.name.clone(),
                        reason,
                    });
                    continue;
                }
                (Some(reason), MimicMode::Coupled) => {
                    return Err(Error::InvalidMimic {
                        joint: joint.name.clone(),
                        reason,
                    });
                }
                (None, MimicMode::Independent) => warnings.push(UrdfWarning::MimicIndependent {
                    joint: joint.name.clone(),
                    mimics: m.joint.clone(),
                }),
                (None, MimicMode::Coupled) => {}
            }
            b.set_mimic(
                &joint.name,
                Mimic {
                    joint: m.joint.clone(),
                    multiplier: m.multiplier,
                    offset: m.offset,
                },
            )?;
        }
        b.set_mimic_mode(options.mimic);
        let model = b.build()?;
        Ok(LoadedUrdf { model, warnings })
    }
}
