//! # shri-python
//!
//! The Python module `shri` (this library is its native part, `shri._shri`;
//! `python/shri/__init__.py` re-exports it and adds what is plain Python).
//! Built by maturin (`pip install ./crates/python`); its tests are pytest's
//! (`crates/python/tests`), its README's examples are Python and run by
//! them.
//!
//! * [`dynamics`]: `Model`, `Data`, `Transform` and the algorithms as free
//!   functions in Pinocchio's idiom (`shri.rnea(model, data, q, v, a)`),
//!   float64 numpy arrays in and out;
//! * [`control`]: `Controller` and `Plant`, each built from a scenario (a
//!   file, a TOML string or a dict of its tables) by the same system
//!   builder as `shri sim`, for sampled loops written in Python;
//! * [`scenario`]: a scenario from a path, TOML text or a dict, and
//!   `load_scenario` (a file as a dict);
//! * [`sim`]: `simulate` and `monte_carlo`, the GIL released while they
//!   run;
//! * [`errors`]: the `shri.ShriError` hierarchy; shapes and non-finite
//!   values are `ValueError`s, with the Rust API's messages.
//!
//! Bad input raises, never crashes the interpreter: every argument is
//! checked by the Rust API before use, and a panic in Rust (a bug) reaches
//! Python as pyo3's `PanicException`.

use pyo3::prelude::*;

pub mod arrays;
pub mod control;
pub mod dynamics;
pub mod errors;
pub mod scenario;
pub mod sim;

/// shri's native module (`shri._shri`): import `shri`, which re-exports it.
#[pymodule]
#[pyo3(name = "_shri")]
fn shri_native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    dynamics::register(m)?;
    control::register(m)?;
    scenario::register(m)?;
    sim::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
