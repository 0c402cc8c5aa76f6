//! `shri.Model`, `shri.Data`, `shri.Transform` and the rigid-body
//! algorithms as free functions, in Pinocchio's idiom:
//!
//! ```python
//! model = shri.Model.from_urdf("robot.urdf")   # or from_urdf_string, bundled
//! data = model.create_data()
//! tau = shri.rnea(model, data, q, v, a)
//! ```
//!
//! Each function checks its arguments (shape, length, finite values, a
//! `Data` of this model) with the Rust API's messages and returns a new
//! array. Conventions are shri-dynamics' (`M q̈ + C q̇ + G = τ`, `C` in
//! Christoffel form, fixed base, one plain angle per continuous joint: `nq
//! == nv`).

use std::path::{Path, PathBuf};

use numpy::{PyArray1, PyArray2, ToPyArray};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError};
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyString};
use shri_dynamics as dy;
use shri_dynamics::{FrameId, ReferenceFrame};

use crate::arrays::{array1, vector};
use crate::errors::{dynamics_error, dynamics_error_in, value_error};

/// A robot model: the immutable description built from a URDF (fixed
/// base: the root link is the world). Make a `Data` with `create_data()`.
#[pyclass(name = "Model", module = "shri", frozen)]
pub struct Model(pub(crate) dy::Model);

/// The preallocated workspace of one model's algorithms (Pinocchio's
/// `Data`): pass it with its model to every function; it is checked
/// against the model by shape.
#[pyclass(name = "Data", module = "shri")]
pub struct Data(pub(crate) dy::Data);

/// A rigid placement: `rotation` (3×3, the frame's axes in the parent as
/// columns) and `translation` (3), as Pinocchio's `SE3`.
#[pyclass(name = "Transform", module = "shri", frozen)]
pub struct Transform(pub(crate) dy::Transform);

fn read(path: &Path) -> PyResult<String> {
    std::fs::read_to_string(path).map_err(|e| {
        let msg = format!("{}: {e}", path.display());
        match e.kind() {
            std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(msg),
            _ => PyOSError::new_err(msg),
        }
    })
}

/// Reads URDF text with the loader's options, each of its warnings a
/// Python `UserWarning` (prefixed with `place`, the file, if any).
fn load(
    py: Python<'_>,
    text: &str,
    place: Option<&str>,
    mimic: &str,
    inertia_tolerance: f64,
) -> PyResult<Model> {
    let mode: dy::MimicMode = mimic.parse().map_err(value_error)?;
    if inertia_tolerance.is_nan() || inertia_tolerance < 0.0 {
        return Err(value_error(format!(
            "argument 'inertia_tolerance' = {inertia_tolerance}: expected a number ≥ 0 (or inf)"
        )));
    }
    let options = dy::UrdfOptions::default()
        .with_mimic(mode)
        .with_inertia_tolerance(inertia_tolerance);
    let loaded = dy::Model::load_urdf_str(text, options).map_err(|e| match place {
        Some(p) => dynamics_error_in(e, p),
        None => dynamics_error(e),
    })?;
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    for w in &loaded.warnings {
        let msg = match place {
            Some(p) => format!("{p}: {w}"),
            None => w.to_string(),
        };
        let msg = std::ffi::CString::new(msg.replace('\0', " ")).unwrap_or_default();
        PyErr::warn(py, &category, &msg, 1)?;
    }
    Ok(Model(loaded.model))
}

#[pymethods]
impl Model {
    /// The model of the URDF file at `path` (a `str` or `os.PathLike`).
    /// `mimic`: `"independent"` (the default, as Pinocchio's) or
    /// `"coupled"` (a mimic joint follows the joint it mimics, as
    /// Pinocchio's `buildModelFromUrdf(path, mimic=True)`: `nv` counts
    /// the degrees of freedom). `inertia_tolerance`: the relative tolerance
    /// on negative inertia eigenvalues, of the robot's largest principal
    /// inertia (`inf` accepts every tensor). What was ignored or accepted
    /// within a tolerance comes as `UserWarning`s. Raises
    /// `FileNotFoundError`/`OSError`, or `shri.UrdfError` naming the
    /// element.
    #[staticmethod]
    #[pyo3(signature = (path, mimic = "independent", inertia_tolerance = dy::INERTIA_TOLERANCE))]
    fn from_urdf(
        py: Python<'_>,
        path: PathBuf,
        mimic: &str,
        inertia_tolerance: f64,
    ) -> PyResult<Self> {
        let text = read(&path)?;
        let place = path.display().to_string();
        load(py, &text, Some(&place), mimic, inertia_tolerance)
    }

    /// The model of URDF text, with the options of `from_urdf`. Raises
    /// `shri.UrdfError` naming the element.
    #[staticmethod]
    #[pyo3(signature = (text, mimic = "independent", inertia_tolerance = dy::INERTIA_TOLERANCE))]
    fn from_urdf_string(
        py: Python<'_>,
        text: &str,
        mimic: &str,
        inertia_tolerance: f64,
    ) -> PyResult<Self> {
        load(py, text, None, mimic, inertia_tolerance)
    }

    /// One of the robots bundled with shri (`shri.bundled_robots()`), e.g.
    /// `"arm7"` or `"two_link_ch6"`.
    #[staticmethod]
    fn bundled(name: &str) -> PyResult<Self> {
        let (_, urdf) = dy::robots::ALL
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| {
                let names: Vec<&str> = dy::robots::ALL.iter().map(|(n, _)| *n).collect();
                value_error(format!(
                    "no bundled robot '{name}' (bundled: {})",
                    names.join(", ")
                ))
            })?;
        dy::Model::from_urdf_str(urdf)
            .map(Model)
            .map_err(dynamics_error)
    }

    /// A new `Data` for this model.
    fn create_data(&self) -> Data {
        Data(dy::Data::new(&self.0))
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> &str {
        self.0.name()
    }

    /// Number of configuration coordinates (one per moving joint, or per
    /// degree of freedom with `mimic="coupled"`; `nq == nv`).
    #[getter]
    fn nq(&self) -> usize {
        self.0.nv()
    }

    /// Number of velocity coordinates.
    #[getter]
    fn nv(&self) -> usize {
        self.0.nv()
    }

    /// The coordinates' joint names, in the order of `q` (the coupled
    /// mimic joints are not among them).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.0.joint_names().to_vec()
    }

    /// Every frame's name (one per URDF link), in index order.
    #[getter]
    fn frames(&self) -> Vec<String> {
        self.0.frames().iter().map(|f| f.name.clone()).collect()
    }

    /// The URDF root link (the world frame).
    #[getter]
    fn root_link(&self) -> &str {
        self.0.root_link()
    }

    /// Gravity in world coordinates (m/s²).
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.0.gravity().as_slice())
    }

    /// `(lower, upper)` position limits per coordinate (±inf where the URDF has none).
    #[getter]
    fn position_limits<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let (lo, hi) = self.0.position_limits();
        (array1(py, &lo), array1(py, &hi))
    }

    /// The index of the frame named `name` (raises `shri.DynamicsError`).
    fn frame_id(&self, name: &str) -> PyResult<usize> {
        self.0
            .require_frame(name)
            .map(|f| f.0)
            .map_err(dynamics_error)
    }

    fn __repr__(&self) -> String {
        format!(
            "Model('{}', nq={}, nv={}, frames={})",
            self.0.name(),
            self.0.nv(),
            self.0.nv(),
            self.0.frames().len()
        )
    }
}

#[pymethods]
impl Data {
    fn __repr__(&self) -> String {
        "Data(...)".to_string()
    }
}

#[pymethods]
impl Transform {
    /// The rotation (3×3).
    #[getter]
    fn rotation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.0.rot.to_pyarray(py)
    }

    /// The translation (3), in metres.
    #[getter]
    fn translation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.0.trans.as_slice())
    }

    /// The 4×4 homogeneous matrix.
    #[getter]
    fn homogeneous<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let mut h = dy::nalgebra::Matrix4::<f64>::identity();
        h.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.0.rot);
        h.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.0.trans);
        h.to_pyarray(py)
    }

    fn __repr__(&self) -> String {
        let (r, p) = (&self.0.rot, &self.0.trans);
        format!(
            "Transform(rotation=[[{:.6}, {:.6}, {:.6}], [{:.6}, {:.6}, {:.6}], [{:.6}, {:.6}, {:.6}]], translation=[{:.6}, {:.6}, {:.6}])",
            r[(0, 0)],
            r[(0, 1)],
            r[(0, 2)],
            r[(1, 0)],
            r[(1, 1)],
            r[(1, 2)],
            r[(2, 0)],
            r[(2, 1)],
            r[(2, 2)],
            p[0],
            p[1],
            p[2]
        )
    }
}

/// The `Data` borrowed for writing (a `ValueError` if Python holds it elsewhere).
fn data_mut<'py>(data: &Bound<'py, Data>) -> PyResult<PyRefMut<'py, Data>> {
    data.try_borrow_mut()
        .map_err(|e| value_error(format!("argument 'data': {e}")))
}

/// A frame given by name or index.
fn frame_of(model: &dy::Model, frame: &Bound<'_, PyAny>) -> PyResult<FrameId> {
    if let Ok(name) = frame.cast::<PyString>() {
        return model.require_frame(name.to_str()?).map_err(dynamics_error);
    }
    let i: i64 = frame
        .extract()
        .map_err(|_| value_error("argument 'frame' must be a frame name (str) or index (int)"))?;
    let n = model.frames().len();
    usize::try_from(i)
        .ok()
        .filter(|&i| i < n)
        .map(FrameId)
        .ok_or_else(|| {
            value_error(format!(
                "frame index {i} is out of range (the model has {n} frames)"
            ))
        })
}

fn reference_of(reference: &str) -> PyResult<ReferenceFrame> {
    match reference {
        "world" => Ok(ReferenceFrame::World),
        "local" => Ok(ReferenceFrame::Local),
        "local_world_aligned" => Ok(ReferenceFrame::LocalWorldAligned),
        other => Err(value_error(format!(
            "reference '{other}' is not one of 'world', 'local', 'local_world_aligned'"
        ))),
    }
}

/// Inverse dynamics (RNEA): `τ = M(q) a + C(q, v) v + G(q)`.
#[pyfunction]
fn rnea<'py>(
    model: &Bound<'py, Model>,
    data: &Bound<'py, Data>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
    a: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (q, v, a) = (vector(q, "q")?, vector(v, "v")?, vector(a, "a")?);
    let mut d = data_mut(data)?;
    let tau = dy::rnea(
        &model.get().0,
        &mut d.0,
        q.as_slice(),
        v.as_slice(),
        a.as_slice(),
    )
    .map_err(dynamics_error)?;
    Ok(array1(model.py(), tau))
}

/// Forward dynamics (ABA): `a = M(q)⁻¹ (τ − C(q, v) v − G(q))`.
#[pyfunction]
fn aba<'py>(
    model: &Bound<'py, Model>,
    data: &Bound<'py, Data>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
    tau: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (q, v, tau) = (vector(q, "q")?, vector(v, "v")?, vector(tau, "tau")?);
    let mut d = data_mut(data)?;
    let a = dy::aba(
        &model.get().0,
        &mut d.0,
        q.as_slice(),
        v.as_slice(),
        tau.as_slice(),
    )
    .map_err(dynamics_error)?;
    Ok(array1(model.py(), a))
}

/// The joint-space mass matrix `M(q)` (CRBA), both triangles filled
/// (Pinocchio's `crba` fills the upper one).
#[pyfunction]
fn crba<'py>(
    model: &Bound<'py, Model>,
    data: &Bound<'py, Data>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let q = vector(q, "q")?;
    let mut d = data_mut(data)?;
    let m = dy::crba(&model.get().0, &mut d.0, q.as_slice()).map_err(dynamics_error)?;
    Ok(m.to_pyarray(model.py()))
}

/// The Coriolis matrix `C(q, v)` in Christoffel form (Pinocchio's
/// `computeCoriolisMatrix`).
#[pyfunction]
fn coriolis_matrix<'py>(
    model: &Bound<'py, Model>,
    data: &Bound<'py, Data>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (q, v) = (vector(q, "q")?, vector(v, "v")?);
    let mut d = data_mut(data)?;
    let c = dy::coriolis_matrix(&model.get().0, &mut d.0, q.as_slice(), v.as_slice())
        .map_err(dynamics_error)?;
    Ok(c.to_pyarray(model.py()))
}

/// Generalized gravity `G(q)` (Pinocchio's `computeGeneralizedGravity`).
#[pyfunction]
fn gravity<'py>(
    model: &Bound<'py, Model>,
    data: &Bound<'py, Data>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let q = vector(q, "q")?;
    let mut d = data_mut(data)?;
    let g = dy::gravity(&model.get().0, &mut d.0, q.as_slice()).map_err(dynamics_error)?;
    Ok(array1(model.py(), g))
}

/// Nonlinear effects `C(q, v) v + G(q)` (Pinocchio's `nonLinearEffects`).
#[pyfunction]
fn nonlinear_effects<'py>(
    model: &Bound<'py, Model>,
    data: &Bound<'py, Data>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (q, v) = (vector(q, "q")?, vector(v, "v")?);
    let mut d = data_mut(data)?;
    let h = dy::nonlinear_effects(&model.get().0, &mut d.0, q.as_slice(), v.as_slice())
        .map_err(dynamics_error)?;
    Ok(array1(model.py(), h))
}

/// Kinetic energy `½ vᵀ M(q) v` (J).
#[pyfunction]
fn kinetic_energy(
    model: &Bound<'_, Model>,
    data: &Bound<'_, Data>,
    q: &Bound<'_, PyAny>,
    v: &Bound<'_, PyAny>,
) -> PyResult<f64> {
    let (q, v) = (vector(q, "q")?, vector(v, "v")?);
    let mut d = data_mut(data)?;
    dy::kinetic_energy(&model.get().0, &mut d.0, q.as_slice(), v.as_slice()).map_err(dynamics_error)
}

/// Potential energy in gravity (J).
#[pyfunction]
fn potential_energy(
    model: &Bound<'_, Model>,
    data: &Bound<'_, Data>,
    q: &Bound<'_, PyAny>,
) -> PyResult<f64> {
    let q = vector(q, "q")?;
    let mut d = data_mut(data)?;
    dy::potential_energy(&model.get().0, &mut d.0, q.as_slice()).map_err(dynamics_error)
}

/// Forward kinematics: the world placement of every body at `q`, kept in
/// `data` for `frame_placement`.
#[pyfunction]
fn forward_kinematics(
    model: &Bound<'_, Model>,
    data: &Bound<'_, Data>,
    q: &Bound<'_, PyAny>,
) -> PyResult<()> {
    let q = vector(q, "q")?;
    let mut d = data_mut(data)?;
    dy::forward_kinematics(&model.get().0, &mut d.0, q.as_slice()).map_err(dynamics_error)
}

/// The world placement of `frame` (name or index) from the last
/// `forward_kinematics` (Pinocchio's `updateFramePlacement`).
#[pyfunction]
fn frame_placement(
    model: &Bound<'_, Model>,
    data: &Bound<'_, Data>,
    frame: &Bound<'_, PyAny>,
) -> PyResult<Transform> {
    let m = &model.get().0;
    let f = frame_of(m, frame)?;
    let d = data
        .try_borrow()
        .map_err(|e| value_error(format!("argument 'data': {e}")))?;
    dy::frame_placement(m, &d.0, f)
        .map(Transform)
        .map_err(dynamics_error)
}

/// The 6×nv Jacobian of `frame` (name or index) at `q`, rows `[linear;
/// angular]`, in `reference` coordinates: `"local"` (the default, as
/// Pinocchio's `computeFrameJacobian`), `"world"` or
/// `"local_world_aligned"`.
#[pyfunction]
#[pyo3(signature = (model, data, q, frame, reference = "local"))]
fn frame_jacobian<'py>(
    model: &Bound<'py, Model>,
    data: &Bound<'py, Data>,
    q: &Bound<'py, PyAny>,
    frame: &Bound<'py, PyAny>,
    reference: &str,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = &model.get().0;
    let (f, r) = (frame_of(m, frame)?, reference_of(reference)?);
    let q = vector(q, "q")?;
    let mut d = data_mut(data)?;
    let j = dy::frame_jacobian(m, &mut d.0, q.as_slice(), f, r).map_err(dynamics_error)?;
    Ok(j.to_pyarray(model.py()))
}

/// The names of the robots bundled with shri (`Model.bundled(name)`).
#[pyfunction]
fn bundled_robots() -> Vec<&'static str> {
    dy::robots::ALL.iter().map(|(n, _)| *n).collect()
}

/// Adds the classes and functions to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Model>()?;
    m.add_class::<Data>()?;
    m.add_class::<Transform>()?;
    m.add_function(wrap_pyfunction!(rnea, m)?)?;
    m.add_function(wrap_pyfunction!(aba, m)?)?;
    m.add_function(wrap_pyfunction!(crba, m)?)?;
    m.add_function(wrap_pyfunction!(coriolis_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(gravity, m)?)?;
    m.add_function(wrap_pyfunction!(nonlinear_effects, m)?)?;
    m.add_function(wrap_pyfunction!(kinetic_energy, m)?)?;
    m.add_function(wrap_pyfunction!(potential_energy, m)?)?;
    m.add_function(wrap_pyfunction!(forward_kinematics, m)?)?;
    m.add_function(wrap_pyfunction!(frame_placement, m)?)?;
    m.add_function(wrap_pyfunction!(frame_jacobian, m)?)?;
    m.add_function(wrap_pyfunction!(bundled_robots, m)?)?;
    Ok(())
}
