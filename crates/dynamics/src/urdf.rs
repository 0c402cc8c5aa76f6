//! URDF to [`Model`].
//!
//! Parsing is in two passes over the text (never the file system: the caller
//! reads the file):
//!
//! 1. a strict scan with `roxmltree` that reports malformed XML with its
//!    line and column, unknown joint types with the joint's name, and any
//!    number that is NaN, infinite or not a number, naming the element and
//!    attribute (urdf-rs alone silently drops unparsable vector entries);
//! 2. urdf-rs builds the typed document, and the tree is checked (missing
//!    links, several parents, cycles, several roots) and turned into a model
//!    with fixed joints merged.
//!
//! Conventions: the root link is welded to the world; links without
//! `<inertial>` are massless; `continuous` joints use a plain angle and have no
//! position limits; an absent limit attribute is infinite (a revolute joint
//! with no `<limit>` is unlimited); `<mimic>` joints are independent
//! coordinates ([`Mimic`](crate::Mimic)); `floating` and `planar` joints are
//! [`Error::Unsupported`] (fixed base only); `<dynamics>` (damping, friction),
//! transmissions and geometry are not modelled.

use std::collections::{HashMap, HashSet};

use crate::Error;
use crate::model::{JointLimits, JointType, Mimic, Model, ModelBuilder, check_inertia};
use crate::spatial::{Inertia, Mat3, Transform, Vec3, rpy};

/// Which limit attributes each joint's `<limit>` gives in the text.
#[derive(Default, Clone, Copy)]
struct LimitAttrs {
    lower: bool,
    upper: bool,
    velocity: bool,
    effort: bool,
}

/// Numeric attributes and their number of entries, per element name.
fn numeric_attributes(element: &str) -> &'static [(&'static str, usize)] {
    match element {
        "origin" => &[("xyz", 3), ("rpy", 3), ("quat_xyzw", 4)],
        "axis" => &[("xyz", 3)],
        "mass" => &[("value", 1)],
        "inertia" => &[
            ("ixx", 1),
            ("ixy", 1),
            ("ixz", 1),
            ("iyy", 1),
            ("iyz", 1),
            ("izz", 1),
        ],
        "limit" => &[
            ("lower", 1),
            ("upper", 1),
            ("effort", 1),
            ("velocity", 1),
            ("acceleration", 1),
            ("deceleration", 1),
            ("jerk", 1),
        ],
        "mimic" => &[("multiplier", 1), ("offset", 1)],
        "dynamics" => &[("damping", 1), ("friction", 1)],
        "safety_controller" => &[
            ("soft_lower_limit", 1),
            ("soft_upper_limit", 1),
            ("k_position", 1),
            ("k_velocity", 1),
        ],
        "calibration" => &[("rising", 1), ("falling", 1)],
        "box" => &[("size", 3)],
        "cylinder" | "capsule" => &[("radius", 1), ("length", 1)],
        "sphere" => &[("radius", 1)],
        "mesh" => &[("scale", 3)],
        "color" => &[("rgba", 4)],
        _ => &[],
    }
}

/// `joint 'j1' <origin>` style description of where an element sits.
fn describe(node: roxmltree::Node<'_, '_>, doc: &roxmltree::Document<'_>) -> String {
    let mut parts = Vec::new();
    let mut n = Some(node);
    while let Some(e) = n {
        if !e.is_element() {
            break;
        }
        let tag = e.tag_name().name();
        if tag == "robot" {
            break;
        }
        match (tag, e.attribute("name")) {
            ("link" | "joint", Some(name)) => parts.push(format!("{tag} '{name}'")),
            _ => parts.push(format!("<{tag}>")),
        }
        n = e.parent();
    }
    parts.reverse();
    let pos = doc.text_pos_at(node.range().start);
    format!("{} (line {})", parts.join(" "), pos.row)
}

fn scan(text: &str) -> Result<HashMap<String, LimitAttrs>, Error> {
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let p = e.pos();
        Error::Xml {
            position: format!("{}:{}", p.row, p.col),
            message: e.to_string(),
        }
    })?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(Error::Xml {
            position: "document".into(),
            message: format!(
                "root element is <{}>, expected <robot>",
                root.tag_name().name()
            ),
        });
    }
    let mut limits = HashMap::new();
    for node in root.descendants().filter(|n| n.is_element()) {
        let tag = node.tag_name().name();
        for &(attr, count) in numeric_attributes(tag) {
            let Some(value) = node.attribute(attr) else {
                continue;
            };
            let tokens: Vec<&str> = value.split_whitespace().collect();
            let ok = tokens.len() == count
                && tokens
                    .iter()
                    .all(|t| t.parse::<f64>().is_ok_and(f64::is_finite));
            if !ok {
                return Err(Error::NonFinite {
                    element: describe(node, &doc),
                    attribute: attr.to_owned(),
                    value: value.to_owned(),
                });
            }
        }
        if tag == "joint" && node.parent().is_some_and(|p| p == root) {
            let name = node.attribute("name").unwrap_or("").to_owned();
            let jt = node.attribute("type").unwrap_or("");
            if !matches!(
                jt,
                "revolute"
                    | "continuous"
                    | "prismatic"
                    | "fixed"
                    | "floating"
                    | "planar"
                    | "spherical"
            ) {
                return Err(Error::UnknownJointType {
                    joint: name,
                    joint_type: jt.to_owned(),
                });
            }
            let mut la = LimitAttrs::default();
            if let Some(l) = node.children().find(|c| c.has_tag_name("limit")) {
                la = LimitAttrs {
                    lower: l.has_attribute("lower"),
                    upper: l.has_attribute("upper"),
                    velocity: l.has_attribute("velocity"),
                    effort: l.has_attribute("effort"),
                };
            }
            limits.insert(name, la);
        }
    }
    Ok(limits)
}

fn pose(p: &urdf_rs::Pose) -> Transform {
    Transform::new(
        rpy(p.rpy[0], p.rpy[1], p.rpy[2]),
        Vec3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
    )
}

/// The inertia of a URDF `<inertial>` in its link's frame.
fn inertia(i: &urdf_rs::Inertial) -> Inertia {
    let o = pose(&i.origin);
    let t = &i.inertia;
    let i_frame = Mat3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    let i_c = o.rot * i_frame * o.rot.transpose();
    Inertia::from_com(i.mass.value, o.trans, i_c)
}

impl Model {
    /// Builds a model from URDF text.
    ///
    /// ```
    /// let urdf = shri_dynamics::robots::TWO_LINK_CH4;
    /// let model = shri_dynamics::Model::from_urdf_str(urdf)?;
    /// assert_eq!(model.nv(), 2);
    /// # Ok::<(), shri_dynamics::Error>(())
    /// ```
    ///
    /// # Errors
    /// A typed [`Error`] naming the element for: malformed XML, unknown or
    /// unsupported joint types, NaN/infinite/unparsable numbers, missing
    /// parent or child links, duplicate names, a link with several parents, a
    /// cycle, several roots, negative mass, an inertia that is not positive
    /// semi-definite, a zero axis on a moving joint, invalid limits.
    pub fn from_urdf_str(text: &str) -> Result<Model, Error> {
        let limit_attrs = scan(text)?;
        let robot = urdf_rs::read_from_string(text).map_err(|e| Error::Urdf {
            message: e.to_string(),
        })?;

        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(Error::DuplicateName {
                    kind: "link",
                    name: l.name.clone(),
                });
            }
        }
        let mut joint_names = HashSet::new();
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
        for (j, joint) in robot.joints.iter().enumerate() {
            if !joint_names.insert(joint.name.as_str()) {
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
            let p = find("parent", &joint.parent.link)?;
            let c = find("child", &joint.child.link)?;
            if let Some(first) = parent_joint[c] {
                return Err(Error::MultipleParents {
                    link: joint.child.link.clone(),
                    first: robot.joints[first].name.clone(),
                    second: joint.name.clone(),
                });
            }
            parent_joint[c] = Some(j);
            children[p].push(j);
            match joint.joint_type {
                urdf_rs::JointType::Floating
                | urdf_rs::JointType::Planar
                | urdf_rs::JointType::Spherical => {
                    let jt = match joint.joint_type {
                        urdf_rs::JointType::Floating => "floating",
                        urdf_rs::JointType::Planar => "planar",
                        _ => "spherical",
                    };
                    return Err(Error::Unsupported {
                        joint: joint.name.clone(),
                        joint_type: jt.to_owned(),
                        reason: "only fixed-base trees of revolute, continuous, prismatic and fixed joints are modelled",
                    });
                }
                _ => {}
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

        let root_link = &robot.links[root];
        // the root is welded to the world: its inertia never moves, but a bad
        // one is still a bad document
        if text_has_inertial(root_link) {
            check_inertia(&inertia(&root_link.inertial), &root_link.name)?;
        }
        let mut b = ModelBuilder::new(&robot.name, &root_link.name);
        // depth-first, children in document order: parents precede children
        let mut stack: Vec<usize> = children[root].iter().rev().copied().collect();
        let mut visited = 1usize;
        while let Some(j) = stack.pop() {
            let joint = &robot.joints[j];
            let child = link_index[joint.child.link.as_str()];
            visited += 1;
            let link = &robot.links[child];
            let origin = pose(&joint.origin);
            let has_inertial = text_has_inertial(link);
            match joint.joint_type {
                urdf_rs::JointType::Fixed => {
                    b.add_fixed_joint(
                        &joint.parent.link,
                        &joint.name,
                        origin,
                        &link.name,
                        has_inertial.then(|| inertia(&link.inertial)),
                    )?;
                }
                _ => {
                    let jt = match joint.joint_type {
                        urdf_rs::JointType::Revolute => JointType::Revolute,
                        urdf_rs::JointType::Continuous => JointType::Continuous,
                        _ => JointType::Prismatic,
                    };
                    let a = Vec3::new(joint.axis.xyz[0], joint.axis.xyz[1], joint.axis.xyz[2]);
                    b.add_joint(
                        &joint.parent.link,
                        &joint.name,
                        jt,
                        origin,
                        a,
                        &link.name,
                        inertia(&link.inertial),
                    )?;
                    let given = limit_attrs.get(&joint.name).copied().unwrap_or_default();
                    let l = &joint.limit;
                    let pick =
                        |present: bool, v: f64, absent: f64| if present { v } else { absent };
                    let limits = if jt == JointType::Continuous {
                        JointLimits {
                            lower: f64::NEG_INFINITY,
                            upper: f64::INFINITY,
                            velocity: pick(given.velocity, l.velocity, f64::INFINITY),
                            effort: pick(given.effort, l.effort, f64::INFINITY),
                        }
                    } else {
                        JointLimits {
                            lower: pick(given.lower, l.lower, f64::NEG_INFINITY),
                            upper: pick(given.upper, l.upper, f64::INFINITY),
                            velocity: pick(given.velocity, l.velocity, f64::INFINITY),
                            effort: pick(given.effort, l.effort, f64::INFINITY),
                        }
                    };
                    b.set_limits(&joint.name, limits)?;
                    if let Some(m) = &joint.mimic {
                        b.set_mimic(
                            &joint.name,
                            Mimic {
                                joint: m.joint.clone(),
                                multiplier: m.multiplier.unwrap_or(1.0),
                                offset: m.offset.unwrap_or(0.0),
                            },
                        )?;
                    }
                }
            }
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
        b.build()
    }
}

/// urdf-rs gives a zero `Inertial` for a link without `<inertial>`.
fn text_has_inertial(link: &urdf_rs::Link) -> bool {
    let i = &link.inertial;
    let t = &i.inertia;
    i.mass.value != 0.0
        || [t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz]
            .iter()
            .any(|&v| v != 0.0)
}
