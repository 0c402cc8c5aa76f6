//! A scenario from Python: a file, TOML text or a dict of its tables.
//!
//! * `os.PathLike`, or a `str` without a newline and without `=`: a file.
//!   A robot URDF path in it is read relative to the file's folder, as
//!   `shri sim` reads it;
//! * a `str` with a newline or an `=`: TOML text;
//! * a `dict`: the tables as `tomllib` or `load_scenario` gives them
//!   (values may be numpy arrays or scalars; nested at most
//!   [`MAX_DEPTH`] deep).
//!
//! A robot path in text or a dict is read relative to the working
//! directory; `load_scenario` makes a file's robot path absolute so that
//! its dict can be changed and passed on.

use std::path::{Path, PathBuf};

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use shri_cases::Scenario;
use shri_dynamics::Model;

use crate::errors::{scenario_error, value_error};

/// A scenario, the robot it names, and where it came from (for messages).
#[derive(Clone)]
pub struct Loaded {
    /// The scenario.
    pub scenario: Scenario,
    /// Its robot's model.
    pub model: Model,
    /// The file, `"<text>"` or `"<dict>"`.
    pub source: String,
}

/// The scenario `obj` stands for (see the module docs).
pub fn scenario_arg(obj: &Bound<'_, PyAny>) -> PyResult<Loaded> {
    if let Ok(d) = obj.cast::<PyDict>() {
        let table = table_of(d, "", 0)?;
        let scenario: Scenario = toml::Value::Table(table)
            .try_into()
            .map_err(|e| scenario_error(format!("<dict>: scenario: {}", e.to_string().trim())))?;
        return with_model(scenario, Path::new("."), "<dict>".into());
    }
    if let Ok(s) = obj.cast::<PyString>() {
        let s = s.to_str()?;
        if s.contains('\n') || s.contains('=') {
            let scenario = Scenario::from_toml_str(s).map_err(scenario_error)?;
            return with_model(scenario, Path::new("."), "<text>".into());
        }
        return from_file(Path::new(s));
    }
    match obj.extract::<PathBuf>() {
        Ok(p) => from_file(&p),
        Err(_) => Err(PyTypeError::new_err(format!(
            "a scenario is a path, TOML text or a dict of tables, not {}",
            obj.get_type().name()?
        ))),
    }
}

fn from_file(path: &Path) -> PyResult<Loaded> {
    let (scenario, model) = shri_cases::load(path).map_err(scenario_error)?;
    Ok(Loaded {
        scenario,
        model,
        source: path.display().to_string(),
    })
}

fn with_model(scenario: Scenario, dir: &Path, source: String) -> PyResult<Loaded> {
    let model = shri_cases::scenario::robot_model(&scenario.robot, dir)
        .map_err(|e| scenario_error(format!("{source}: {e}")))?;
    Ok(Loaded {
        scenario,
        model,
        source,
    })
}

/// How deep tables and arrays may nest in a dict scenario (the scenario
/// schema needs 4; a dict or list that contains itself is refused here
/// instead of overflowing the stack).
pub const MAX_DEPTH: usize = 32;

/// A dict as a TOML table (`at`: the dotted path, for messages; `depth`:
/// how deep it is).
fn table_of(d: &Bound<'_, PyDict>, at: &str, depth: usize) -> PyResult<toml::Table> {
    if depth > MAX_DEPTH {
        return Err(value_error(format!(
            "scenario value at '{at}' is nested deeper than {MAX_DEPTH} levels"
        )));
    }
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| value_error(format!("scenario key {k} at '{at}' is not a string")))?;
        let path = if at.is_empty() {
            key.clone()
        } else {
            format!("{at}.{key}")
        };
        if v.is_none() {
            continue; // TOML has no null: an absent key
        }
        t.insert(key, value_of(&v, &path, depth + 1)?);
    }
    Ok(t)
}

/// A Python value as a TOML value.
fn value_of(v: &Bound<'_, PyAny>, at: &str, depth: usize) -> PyResult<toml::Value> {
    if depth > MAX_DEPTH {
        return Err(value_error(format!(
            "scenario value at '{at}' is nested deeper than {MAX_DEPTH} levels"
        )));
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_str()?.to_string()));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(table_of(d, at, depth)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, item) in v.try_iter()?.enumerate() {
            out.push(value_of(&item?, &format!("{at}[{i}]"), depth + 1)?);
        }
        return Ok(toml::Value::Array(out));
    }
    // numpy arrays and scalars: through their Python values
    if v.hasattr("tolist")? {
        return value_of(&v.call_method0("tolist")?, at, depth + 1);
    }
    Err(value_error(format!(
        "scenario value at '{at}' ({}) is not a bool, number, string, list or dict",
        v.get_type().name()?
    )))
}

/// A TOML value as a Python object.
fn to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => f.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(to_py(py, x)?)?;
            }
            l.into_any()
        }
        toml::Value::Table(t) => table_to_py(py, t)?.into_any(),
    })
}

fn table_to_py<'py>(py: Python<'py>, t: &toml::Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in t {
        d.set_item(k, to_py(py, v)?)?;
    }
    Ok(d)
}

/// The scenario file at `path` as a dict of its tables, checked (a bad
/// file raises `shri.ScenarioError` naming the field), its robot's path
/// made absolute: change it and pass it to `Controller`, `Plant` or
/// `simulate`.
#[pyfunction]
fn load_scenario(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyDict>> {
    from_file(&path)?;
    let text = std::fs::read_to_string(&path)
        .map_err(|e| scenario_error(format!("{}: {e}", path.display())))?;
    let mut table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| scenario_error(format!("{}: {e}", path.display())))?;
    if let Some(toml::Value::String(robot)) = table.get("robot") {
        let bundled = shri_dynamics::robots::ALL.iter().any(|(n, _)| n == robot);
        let p = Path::new(robot);
        if !bundled && p.is_relative() {
            let dir = path.parent().unwrap_or(Path::new("."));
            let abs = std::path::absolute(dir.join(p)).unwrap_or_else(|_| dir.join(p));
            table.insert(
                "robot".into(),
                toml::Value::String(abs.display().to_string()),
            );
        }
    }
    table_to_py(py, &table)
}

/// Adds the functions to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(load_scenario, m)?)?;
    Ok(())
}
