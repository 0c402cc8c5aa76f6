//! URDF text to a typed document, with the line of every element.
//!
//! What is read, as the ROS URDF parser (urdfdom) reads it: `<robot name>`;
//! per `<link>` its name and first `<inertial>` (`<origin>`, `<mass
//! value>`, `<inertia ixx … izz>`); per `<joint>` its name, type, `<origin>`,
//! `<parent link>`, `<child link>`, `<axis>`, `<limit>` and `<mimic>`. A
//! missing attribute that carries kinematics or dynamics (a link's name, a
//! joint's parent, a mass) is an [`Error::Urdf`] naming the element and its
//! line.
//!
//! Where it is stricter than urdfdom (whose XML reader is tinyxml2): a
//! `<!DOCTYPE>` and an undeclared namespace prefix (`xacro:` without its
//! `xmlns`) are XML errors; an `<axis>` without `xyz` is refused (urdfdom
//! keeps a zero axis). `quat_xyzw` in an `<origin>` is read in documents of
//! `<robot version="1.1">` or later, and ignored with a warning before, as
//! urdfdom and urdf-rs do.
//!
//! What is ignored: `<visual>`, `<collision>`, `<material>`,
//! `<transmission>`, `<gazebo>`, `<ros2_control>` and a joint's
//! `<dynamics>`, `<calibration>`, `<safety_controller>` (none is modelled,
//! and their contents are not checked beyond the numbers: a NaN anywhere is
//! still an error). Any other element where a link, a joint or an
//! `<inertial>` has its children, and a repeated `<inertial>`, `<origin>`,
//! … (the first one counts, as in urdfdom), is ignored with a
//! [`UrdfWarning`] naming it and its line.

use roxmltree::{Document, Node};

use super::UrdfWarning;
use crate::Error;
use crate::spatial::{Mat3, Transform, Vec3, rpy};

/// The `<inertial>` of a link: mass, centre-of-mass frame, the six
/// entries of the tensor as written (`ixx ixy ixz iyy iyz izz`, about the
/// centre of mass, in the `<origin>` frame).
#[derive(Debug, Clone)]
pub(super) struct Inertial {
    pub(super) origin: Transform,
    pub(super) mass: f64,
    pub(super) tensor: [f64; 6],
}

impl Inertial {
    /// The rotational inertia about the centre of mass in the `<origin>` frame.
    pub(super) fn tensor_matrix(&self) -> Mat3 {
        let [xx, xy, xz, yy, yz, zz] = self.tensor;
        Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
    }
}

#[derive(Debug, Clone)]
pub(super) struct Link {
    pub(super) name: String,
    pub(super) inertial: Option<Inertial>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Kind {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
    Floating,
    Planar,
    Spherical,
}

impl Kind {
    pub(super) fn as_str(self) -> &'static str {
        match self {
            Kind::Revolute => "revolute",
            Kind::Continuous => "continuous",
            Kind::Prismatic => "prismatic",
            Kind::Fixed => "fixed",
            Kind::Floating => "floating",
            Kind::Planar => "planar",
            Kind::Spherical => "spherical",
        }
    }
}

/// `<limit>` attributes; `None` where the text does not give one.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Limit {
    pub(super) lower: Option<f64>,
    pub(super) upper: Option<f64>,
    pub(super) velocity: Option<f64>,
    pub(super) effort: Option<f64>,
}

#[derive(Debug, Clone)]
pub(super) struct MimicTag {
    pub(super) joint: String,
    pub(super) multiplier: f64,
    pub(super) offset: f64,
}

#[derive(Debug, Clone)]
pub(super) struct Joint {
    pub(super) name: String,
    pub(super) kind: Kind,
    pub(super) origin: Transform,
    pub(super) parent: String,
    pub(super) child: String,
    pub(super) axis: Vec3,
    pub(super) limit: Limit,
    pub(super) mimic: Option<MimicTag>,
}

#[derive(Debug, Clone)]
pub(super) struct Robot {
    pub(super) name: String,
    pub(super) links: Vec<Link>,
    pub(super) joints: Vec<Joint>,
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
        "limit" => &[("lower", 1), ("upper", 1), ("effort", 1), ("velocity", 1)],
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

/// `joint 'j1' <origin> (line 12)`: where an element sits.
pub(super) fn describe(node: Node<'_, '_>, doc: &Document<'_>) -> String {
    let mut parts = Vec::new();
    let mut n = Some(node);
    while let Some(e) = n {
        if !e.is_element() {
            break;
        }
        let tag = e.tag_name().name();
        if tag == "robot" && e.parent().is_some_and(|p| p.is_root()) {
            if parts.is_empty() {
                parts.push("<robot>".to_owned());
            }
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

/// Every numeric attribute the ROS parser reads — in a `<link>`, a
/// `<joint>` or a `<material>` — is finite and has its number of entries
/// (urdf-rs, used before, silently dropped unparsable vector entries).
/// `<gazebo>`, `<transmission>` and unknown elements are not looked at.
fn check_numbers(doc: &Document<'_>) -> Result<(), Error> {
    let read = doc
        .root_element()
        .children()
        .filter(|c| matches!(c.tag_name().name(), "link" | "joint" | "material"));
    for node in read.flat_map(|c| c.descendants()).filter(Node::is_element) {
        for &(attr, count) in numeric_attributes(node.tag_name().name()) {
            let Some(value) = node.attribute(attr) else {
                continue;
            };
            let mut k = 0;
            let mut ok = true;
            for t in value.split_whitespace() {
                k += 1;
                ok &= t.parse::<f64>().is_ok_and(f64::is_finite);
            }
            if !(ok && k == count) {
                return Err(Error::NonFinite {
                    element: describe(node, doc),
                    attribute: attr.to_owned(),
                    value: value.to_owned(),
                });
            }
        }
    }
    Ok(())
}

/// The `N` numbers of an attribute already checked by [`check_numbers`].
fn numbers<const N: usize>(node: Node<'_, '_>, attr: &str) -> Option<[f64; N]> {
    let value = node.attribute(attr)?;
    let mut out = [0.0; N];
    for (o, t) in out.iter_mut().zip(value.split_whitespace()) {
        *o = t.parse().unwrap_or(f64::NAN);
    }
    Some(out)
}

fn number(node: Node<'_, '_>, attr: &str) -> Option<f64> {
    numbers::<1>(node, attr).map(|[v]| v)
}

struct Reader<'a, 'input> {
    doc: &'a Document<'input>,
    warnings: &'a mut Vec<UrdfWarning>,
    /// `<robot version>` is 1.1 or later: `quat_xyzw` is read.
    quaternions: bool,
}

impl<'a, 'input> Reader<'a, 'input> {
    fn missing(&self, node: Node<'_, '_>, what: &str) -> Error {
        Error::Urdf {
            element: describe(node, self.doc),
            message: format!("has no {what}"),
        }
    }

    fn required_attr(&self, node: Node<'a, 'input>, attr: &str) -> Result<&'a str, Error> {
        node.attribute(attr)
            .ok_or_else(|| self.missing(node, &format!("'{attr}' attribute")))
    }

    /// The children of `node`: the first of each tag in `known` (later
    /// ones warned about), unknown ones warned about, `ignored` ones
    /// skipped.
    fn children<const N: usize>(
        &mut self,
        node: Node<'a, 'input>,
        known: [&str; N],
        ignored: &[&str],
    ) -> [Option<Node<'a, 'input>>; N] {
        let mut found = [None; N];
        for c in node.children().filter(Node::is_element) {
            let tag = c.tag_name().name();
            if let Some(k) = known.iter().position(|&t| t == tag) {
                if found[k].is_none() {
                    found[k] = Some(c);
                } else {
                    self.warnings.push(UrdfWarning::Repeated {
                        element: describe(c, self.doc),
                    });
                }
            } else if !ignored.contains(&tag) {
                self.warnings.push(UrdfWarning::UnknownElement {
                    element: describe(c, self.doc),
                });
            }
        }
        found
    }

    fn origin(&mut self, node: Option<Node<'a, 'input>>) -> Result<Transform, Error> {
        let Some(node) = node else {
            return Ok(Transform::IDENTITY);
        };
        self.children(node, [], &[]);
        let xyz = numbers::<3>(node, "xyz").unwrap_or([0.0; 3]);
        let mut quat = numbers::<4>(node, "quat_xyzw");
        if quat.is_some() && !self.quaternions {
            // as urdfdom and urdf-rs: a version-1.0 document has no quaternions
            self.warnings.push(UrdfWarning::IgnoredAttribute {
                element: describe(node, self.doc),
                attribute: "quat_xyzw",
                reason: "read only in a <robot version=\"1.1\"> or later document",
            });
            quat = None;
        }
        let rot = match (numbers::<3>(node, "rpy"), quat) {
            (Some(_), Some(_)) => {
                return Err(Error::Urdf {
                    element: describe(node, self.doc),
                    message: "gives both 'rpy' and 'quat_xyzw'".into(),
                });
            }
            (Some([r, p, y]), None) => rpy(r, p, y),
            (None, Some([x, y, z, w])) => {
                // scaled by the largest entry first: no overflow or underflow
                let largest = [x, y, z, w].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                let q = nalgebra::Quaternion::new(w, x, y, z) / largest.max(f64::MIN_POSITIVE);
                if largest == 0.0 {
                    return Err(Error::Urdf {
                        element: describe(node, self.doc),
                        message: "'quat_xyzw' is the zero quaternion".into(),
                    });
                }
                *nalgebra::UnitQuaternion::from_quaternion(q)
                    .to_rotation_matrix()
                    .matrix()
            }
            (None, None) => Mat3::identity(),
        };
        Ok(Transform::new(rot, Vec3::new(xyz[0], xyz[1], xyz[2])))
    }

    fn inertial(&mut self, node: Node<'a, 'input>) -> Result<Inertial, Error> {
        let [origin, mass, inertia] = self.children(node, ["origin", "mass", "inertia"], &[]);
        let origin = self.origin(origin)?;
        let mass_node = mass.ok_or_else(|| self.missing(node, "<mass>"))?;
        let mass = number(mass_node, "value")
            .ok_or_else(|| self.missing(mass_node, "'value' attribute"))?;
        let inertia = inertia.ok_or_else(|| self.missing(node, "<inertia>"))?;
        let mut tensor = [0.0; 6];
        for (t, attr) in tensor
            .iter_mut()
            .zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"])
        {
            *t = number(inertia, attr)
                .ok_or_else(|| self.missing(inertia, &format!("'{attr}' attribute")))?;
        }
        Ok(Inertial {
            origin,
            mass,
            tensor,
        })
    }

    fn link(&mut self, node: Node<'a, 'input>) -> Result<Link, Error> {
        let name = self.required_attr(node, "name")?.to_owned();
        let [inertial] = self.children(node, ["inertial"], &["visual", "collision"]);
        let inertial = inertial.map(|i| self.inertial(i)).transpose()?;
        Ok(Link { name, inertial })
    }

    fn joint(&mut self, node: Node<'a, 'input>) -> Result<Joint, Error> {
        let name = self.required_attr(node, "name")?.to_owned();
        let type_ = self.required_attr(node, "type")?;
        let kind = match type_ {
            "revolute" => Kind::Revolute,
            "continuous" => Kind::Continuous,
            "prismatic" => Kind::Prismatic,
            "fixed" => Kind::Fixed,
            "floating" => Kind::Floating,
            "planar" => Kind::Planar,
            "spherical" => Kind::Spherical,
            other => {
                return Err(Error::UnknownJointType {
                    joint: name,
                    joint_type: other.to_owned(),
                });
            }
        };
        let [origin, parent, child, axis, limit, mimic] = self.children(
            node,
            ["origin", "parent", "child", "axis", "limit", "mimic"],
            &["dynamics", "calibration", "safety_controller"],
        );
        let origin = self.origin(origin)?;
        let mut link_of = |role: &str, n: Option<Node<'a, 'input>>| -> Result<String, Error> {
            let n = n.ok_or_else(|| self.missing(node, &format!("<{role}>")))?;
            self.children(n, [], &[]);
            Ok(self.required_attr(n, "link")?.to_owned())
        };
        let parent = link_of("parent", parent)?;
        let child = link_of("child", child)?;
        // urdfdom's default axis; an <axis> without xyz is refused (urdfdom
        // would keep a zero axis)
        let axis = match axis {
            None => Vec3::x(),
            Some(a) => {
                self.children(a, [], &[]);
                let [x, y, z] =
                    numbers::<3>(a, "xyz").ok_or_else(|| self.missing(a, "'xyz' attribute"))?;
                Vec3::new(x, y, z)
            }
        };
        let limit = limit.map_or_else(Limit::default, |l| Limit {
            lower: number(l, "lower"),
            upper: number(l, "upper"),
            velocity: number(l, "velocity"),
            effort: number(l, "effort"),
        });
        let mimic = match mimic {
            None => None,
            Some(m) => Some(MimicTag {
                joint: self.required_attr(m, "joint")?.to_owned(),
                multiplier: number(m, "multiplier").unwrap_or(1.0),
                offset: number(m, "offset").unwrap_or(0.0),
            }),
        };
        Ok(Joint {
            name,
            kind,
            origin,
            parent,
            child,
            axis,
            limit,
            mimic,
        })
    }
}

/// Reads the document, pushing what it ignores onto `warnings`.
pub(super) fn parse(text: &str, warnings: &mut Vec<UrdfWarning>) -> Result<Robot, Error> {
    // roxmltree's defaults: a <!DOCTYPE> is refused (no entity expansion
    // to bound), and so is an undeclared namespace prefix (`xacro:` without
    // its xmlns), which tinyxml2 would read
    let doc = Document::parse(text).map_err(|e| {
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
    check_numbers(&doc)?;
    let version = root.attribute("version").unwrap_or("1.0");
    let quaternions = version
        .split_once('.')
        .and_then(|(a, b)| Some((a.trim().parse::<u32>().ok()?, b.trim().parse::<u32>().ok()?)))
        .is_some_and(|v| v >= (1, 1));
    let mut r = Reader {
        doc: &doc,
        warnings,
        quaternions,
    };
    let name = r.required_attr(root, "name")?.to_owned();
    let mut robot = Robot {
        name,
        links: Vec::new(),
        joints: Vec::new(),
    };
    for c in root.children().filter(Node::is_element) {
        match c.tag_name().name() {
            "link" => robot.links.push(r.link(c)?),
            "joint" => robot.joints.push(r.joint(c)?),
            "material" | "transmission" | "gazebo" | "ros2_control" => {}
            _ => r.warnings.push(UrdfWarning::UnknownElement {
                element: describe(c, &doc),
            }),
        }
    }
    Ok(robot)
}
