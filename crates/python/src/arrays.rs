//! Arguments as float64 slices, results as numpy arrays.
//!
//! A contiguous float64 `numpy.ndarray` is read in place (no copy: the
//! fast path of every call); anything else array-like — a list, a tuple, a
//! strided view, an int or float32 array — goes through
//! `numpy.asarray(x, dtype=float64)` once. A result is a new array (the
//! caller owns it, as Pinocchio's bindings return copies of `data`'s
//! buffers); matrices come back in Fortran order, as nalgebra stores them.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyAny;

use crate::errors::value_error;

/// A 1-D float64 argument: borrowed from a contiguous numpy array, or a
/// converted copy.
pub enum Vector<'py> {
    /// A contiguous float64 array, read in place.
    Array(PyReadonlyArray1<'py, f64>),
    /// Anything else, converted.
    Owned(Vec<f64>),
}

impl Vector<'_> {
    /// The values.
    pub fn as_slice(&self) -> &[f64] {
        match self {
            // a contiguous array (checked when the `Vector` was made)
            Vector::Array(a) => a.as_slice().unwrap_or(&[]),
            Vector::Owned(v) => v,
        }
    }
}

static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// `numpy.asarray(obj, dtype="float64")`, its errors as `ValueError`s that
/// name the argument.
fn asarray<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    let py = obj.py();
    let asarray = ASARRAY.import(py, "numpy", "asarray")?;
    asarray
        .call1((obj, "float64"))
        .map_err(|e| value_error(format!("argument '{name}': not an array of numbers ({e})")))
}

/// The shape of an array-like as numpy sees it, for messages.
fn shape_of(a: &Bound<'_, PyAny>) -> String {
    a.getattr("shape")
        .and_then(|s| s.str().map(|s| s.to_string()))
        .unwrap_or_else(|_| "?".into())
}

/// `obj` as a 1-D float64 vector; a `ValueError` naming `name` when it is
/// not one (another dimension, not numbers, an array being written).
pub fn vector<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Vector<'py>> {
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        let ro = a
            .try_readonly()
            .map_err(|e| value_error(format!("argument '{name}': {e}")))?;
        if ro.as_slice().is_ok() {
            return Ok(Vector::Array(ro));
        }
        return Ok(Vector::Owned(ro.as_array().to_vec()));
    }
    let arr = asarray(obj, name)?;
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    if ndim != 1 {
        return Err(value_error(format!(
            "argument '{name}' must be a 1-D array, got shape {}",
            shape_of(&arr)
        )));
    }
    let a = arr
        .cast::<PyArray1<f64>>()
        .map_err(|e| value_error(format!("argument '{name}': {e}")))?;
    let ro = a
        .try_readonly()
        .map_err(|e| value_error(format!("argument '{name}': {e}")))?;
    Ok(Vector::Owned(ro.as_array().to_vec()))
}

/// [`vector`], also checked for length `n` and finite values (the names of
/// `labels`, e.g. joint names, in the message).
pub fn vector_of<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    n: usize,
    labels: Option<&[String]>,
) -> PyResult<Vector<'py>> {
    let v = vector(obj, name)?;
    check(v.as_slice(), name, n, labels)?;
    Ok(v)
}

/// A length and finiteness check with shri's message forms.
pub fn check(x: &[f64], name: &str, n: usize, labels: Option<&[String]>) -> PyResult<()> {
    if x.len() != n {
        return Err(value_error(format!(
            "argument '{name}' has length {}, expected {n}",
            x.len()
        )));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        let label = labels
            .and_then(|l| l.get(i))
            .map(|l| format!(" ({l})"))
            .unwrap_or_default();
        return Err(value_error(format!(
            "argument '{name}'[{i}]{label} is not finite: {}",
            x[i]
        )));
    }
    Ok(())
}

/// A new 1-D array holding `x`.
pub fn array1<'py>(py: Python<'py>, x: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, x)
}
