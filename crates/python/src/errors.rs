//! Python exceptions with the Rust API's messages.
//!
//! * `ValueError`: an argument wrong in itself — a shape or length, a
//!   non-finite value (shri-dynamics' `InputSize` and `NonFiniteInput`, a
//!   `Data` of another model, a `y` or `u` of the wrong length), a number
//!   out of range, an unknown option, bundled robot or frame index;
//!   (`TypeError` for a wrong type, `OSError` for a file, as Python has
//!   them);
//! * `shri.ShriError` (an `Exception`) for the rest, in subclasses:
//!   `UrdfError` (a URDF refused), `DynamicsError` (an unknown frame, a
//!   singular mass matrix, …), `ScenarioError` (a scenario refused, naming
//!   the field), `ControlError` (a controller step refused, e.g. a state at
//!   a barrier), `SimulationError` (a run that stopped; the Python layer
//!   attaches the partial run as `.run`).

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;

create_exception!(
    shri,
    ShriError,
    PyException,
    "The base of shri's errors (shapes and non-finite values are ValueError)."
);
create_exception!(shri, UrdfError, ShriError, "A URDF that shri refuses.");
create_exception!(
    shri,
    DynamicsError,
    ShriError,
    "A dynamics call refused for another reason than its arguments' shape."
);
create_exception!(
    shri,
    ScenarioError,
    ShriError,
    "A scenario refused, naming the file, table and field."
);
create_exception!(
    shri,
    ControlError,
    ShriError,
    "A controller step refused (e.g. a state at or beyond a barrier)."
);
create_exception!(
    shri,
    SimulationError,
    ShriError,
    "A run that stopped before its end (`.run` holds it up to then)."
);

/// Adds the exception types to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ShriError", py.get_type::<ShriError>())?;
    m.add("UrdfError", py.get_type::<UrdfError>())?;
    m.add("DynamicsError", py.get_type::<DynamicsError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("ControlError", py.get_type::<ControlError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    Ok(())
}

/// A `ValueError` with `msg`.
pub(crate) fn value_error(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// A shri-dynamics error as the Python exception its kind calls for.
pub(crate) fn dynamics_error(e: shri_dynamics::Error) -> PyErr {
    let msg = e.to_string();
    dynamics_error_with(e, msg)
}

/// [`dynamics_error`] with `context` (e.g. the file) before the message.
pub(crate) fn dynamics_error_in(e: shri_dynamics::Error, context: &str) -> PyErr {
    let msg = format!("{context}: {e}");
    dynamics_error_with(e, msg)
}

fn dynamics_error_with(e: shri_dynamics::Error, msg: String) -> PyErr {
    use shri_dynamics::Error as E;
    match e {
        E::InputSize { .. } | E::NonFiniteInput { .. } | E::DataMismatch { .. } => {
            PyValueError::new_err(msg)
        }
        E::Xml { .. }
        | E::Urdf { .. }
        | E::UnknownJointType { .. }
        | E::Unsupported { .. }
        | E::NonFinite { .. }
        | E::MissingLink { .. }
        | E::DuplicateName { .. }
        | E::MultipleParents { .. }
        | E::Cycle { .. }
        | E::MultipleRoots { .. }
        | E::NoRoot
        | E::NegativeMass { .. }
        | E::InvalidInertia { .. }
        | E::ZeroAxis { .. }
        | E::InvalidLimits { .. }
        | E::InvalidMimic { .. } => UrdfError::new_err(msg),
        _ => DynamicsError::new_err(msg),
    }
}

/// A scenario or case error (shri-cases' messages name file and field).
pub(crate) fn scenario_error(e: impl std::fmt::Display) -> PyErr {
    ScenarioError::new_err(e.to_string())
}
