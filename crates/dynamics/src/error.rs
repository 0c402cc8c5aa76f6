//! The crate's error type.

/// Everything that can go wrong building a model or calling an algorithm.
///
/// Every variant names the offending element (link, joint, field, argument,
/// index) so that a user can find it in the URDF or in their code.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The text is not well-formed XML, or not a URDF document.
    #[error("malformed URDF at {position}: {message}")]
    Xml {
        /// `line:column` in the text, or `"document"`.
        position: String,
        /// What the parser said.
        message: String,
    },
    /// An element misses what it must have (a link's name, a joint's
    /// `<parent>`, an `<inertial>`'s `<mass>`, …) or has something it must
    /// not.
    #[error("invalid URDF: {element}: {message}")]
    Urdf {
        /// The element and its line, e.g. `joint 'j1' (line 7)`.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A `<mimic>` that cannot be coupled ([`MimicMode::Coupled`](crate::MimicMode)).
    #[error("joint '{joint}': <mimic> cannot be coupled: {reason}")]
    InvalidMimic {
        /// The joint with the tag.
        joint: String,
        /// Why.
        reason: String,
    },
    /// A `<joint type="...">` that URDF does not define.
    #[error(
        "joint '{joint}' has unknown type '{joint_type}' (expected revolute, continuous, prismatic, fixed, floating or planar)"
    )]
    UnknownJointType {
        /// Joint name.
        joint: String,
        /// The type given.
        joint_type: String,
    },
    /// A URDF feature this crate does not model (floating and planar joints:
    /// fixed-base robots only, for now).
    #[error("joint '{joint}' of type '{joint_type}' is not supported: {reason}")]
    Unsupported {
        /// Joint name.
        joint: String,
        /// Its type.
        joint_type: String,
        /// Why.
        reason: &'static str,
    },
    /// A number that is NaN, infinite, or not a number at all.
    #[error("{element}: attribute '{attribute}' = '{value}' is not a finite number")]
    NonFinite {
        /// The element, e.g. `link 'base' <inertial><origin>`.
        element: String,
        /// The attribute, e.g. `xyz`.
        attribute: String,
        /// The text or value found.
        value: String,
    },
    /// A joint names a link that does not exist.
    #[error("joint '{joint}': {role} link '{link}' does not exist")]
    MissingLink {
        /// Joint name.
        joint: String,
        /// `"parent"` or `"child"`.
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// Two links or two joints share a name.
    #[error("duplicate {kind} name '{name}'")]
    DuplicateName {
        /// `"link"` or `"joint"`.
        kind: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A link is the child of more than one joint (the structure is not a tree).
    #[error("link '{link}' is the child of both joint '{first}' and joint '{second}'")]
    MultipleParents {
        /// The link.
        link: String,
        /// First joint.
        first: String,
        /// Second joint.
        second: String,
    },
    /// The joints form a loop.
    #[error("kinematic cycle through link '{link}'")]
    Cycle {
        /// A link on the cycle.
        link: String,
    },
    /// More than one link has no parent joint.
    #[error("several root links (links with no parent joint): {roots:?}")]
    MultipleRoots {
        /// Their names.
        roots: Vec<String>,
    },
    /// The document has no links.
    #[error("the robot has no links")]
    NoRoot,
    /// A negative mass.
    #[error("link '{link}': negative mass {mass}")]
    NegativeMass {
        /// Link name.
        link: String,
        /// The mass.
        mass: f64,
    },
    /// A rotational inertia that is not positive semi-definite.
    #[error(
        "link '{link}': inertia tensor is not positive semi-definite (smallest eigenvalue {min_eigenvalue:.3e} kg m², below the tolerance {tolerance:.3e})"
    )]
    InvalidInertia {
        /// Link name.
        link: String,
        /// Its smallest eigenvalue (kg m²).
        min_eigenvalue: f64,
        /// The most negative eigenvalue accepted (kg m²;
        /// [`INERTIA_TOLERANCE`](crate::INERTIA_TOLERANCE)).
        tolerance: f64,
    },
    /// A moving joint whose axis has zero length.
    #[error("joint '{joint}': axis has zero length")]
    ZeroAxis {
        /// Joint name.
        joint: String,
    },
    /// Position limits with `lower > upper`, or negative velocity/effort limits.
    #[error("joint '{joint}': invalid limits: {reason}")]
    InvalidLimits {
        /// Joint name.
        joint: String,
        /// What is wrong.
        reason: String,
    },
    /// A builder call named a body that does not exist.
    #[error(
        "body index {index} does not exist (the model has {n_bodies} bodies including the world)"
    )]
    UnknownBody {
        /// The index given.
        index: usize,
        /// Bodies so far.
        n_bodies: usize,
    },
    /// A frame name that the model does not have.
    #[error("no frame named '{name}'")]
    UnknownFrame {
        /// The name asked for.
        name: String,
    },
    /// A joint name that the model does not have.
    #[error("no joint named '{name}'")]
    UnknownJoint {
        /// The name asked for.
        name: String,
    },
    /// An argument slice of the wrong length.
    #[error("argument '{argument}' has length {actual}, expected {expected}")]
    InputSize {
        /// Argument name (`q`, `qd`, `qdd`, `tau`, …).
        argument: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        actual: usize,
    },
    /// A non-finite entry in an argument.
    #[error("argument '{argument}'[{index}] (joint '{joint}') is not finite: {value}")]
    NonFiniteInput {
        /// Argument name.
        argument: &'static str,
        /// Entry index.
        index: usize,
        /// The joint of that entry (or the task coordinate).
        joint: String,
        /// The value.
        value: f64,
    },
    /// A `Data` built for another model.
    #[error(
        "Data was built for a model with {data_joints} moving joints, {data_dofs} degrees of freedom and {data_frames} frames, this model has {model_joints}, {model_dofs} and {model_frames}"
    )]
    DataMismatch {
        /// Moving joints of the data's model.
        data_joints: usize,
        /// Degrees of freedom of the data's model.
        data_dofs: usize,
        /// Frames of the data's model.
        data_frames: usize,
        /// Moving joints of this model.
        model_joints: usize,
        /// Degrees of freedom of this model.
        model_dofs: usize,
        /// Frames of this model.
        model_frames: usize,
    },
    /// A solver (`TaskSpace`, `DlsIk`) used with a model other than the one it
    /// was built for.
    #[error("{solver} was built for a model with {built_for} joints, this one has {model_joints}")]
    SolverMismatch {
        /// Which solver.
        solver: &'static str,
        /// Joints of the model it was built for.
        built_for: usize,
        /// Joints of the model passed.
        model_joints: usize,
    },
    /// Forward dynamics met a joint whose articulated inertia about its axis
    /// is zero or not finite (a massless subtree): `M(q)` is singular.
    #[error(
        "joint '{joint}': articulated inertia about the axis is {value} (a massless subtree): M(q) is singular"
    )]
    SingularMassMatrix {
        /// The joint.
        joint: String,
        /// `Sᵀ Iᴬ S`.
        value: f64,
    },
    /// The mass matrix is not positive definite: its Cholesky factorisation
    /// met a pivot that is not positive (or not finite).
    #[error(
        "M(q) is not positive definite: Cholesky pivot {pivot} (joint '{joint}') is not positive"
    )]
    MassNotPositiveDefinite {
        /// The joint of the pivot.
        joint: String,
        /// The pivot's index.
        pivot: usize,
    },
    /// The task Jacobian is (near) singular.
    #[error(
        "task Jacobian of frame '{frame}' is singular: smallest singular value {sigma_min:e} < {threshold:e}"
    )]
    SingularJacobian {
        /// Frame name.
        frame: String,
        /// Its smallest singular value.
        sigma_min: f64,
        /// The threshold in force.
        threshold: f64,
    },
    /// An invalid task-space selection.
    #[error("invalid task-space selection: {reason}")]
    InvalidTask {
        /// What is wrong.
        reason: String,
    },
    /// Closed-form inverse kinematics: the target is out of reach.
    #[error(
        "target at distance {distance} m is out of reach (reachable {min_reach}..{max_reach} m)"
    )]
    Unreachable {
        /// Distance of the target from the shoulder.
        distance: f64,
        /// Smallest reachable distance.
        min_reach: f64,
        /// Largest reachable distance.
        max_reach: f64,
    },
    /// Numerical inverse kinematics did not reach the tolerance.
    #[error(
        "inverse kinematics did not converge in {iterations} iterations (residual {residual:e})"
    )]
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// Final error norm.
        residual: f64,
    },
}

/// Checks that `x` has `expected` entries, all finite, naming the joint of a
/// bad entry.
pub(crate) fn check_input(
    names: &[String],
    argument: &'static str,
    x: &[f64],
) -> Result<(), Error> {
    if x.len() != names.len() {
        return Err(Error::InputSize {
            argument,
            expected: names.len(),
            actual: x.len(),
        });
    }
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::NonFiniteInput {
            argument,
            index,
            joint: names[index].clone(),
            value: x[index],
        }),
    }
}
