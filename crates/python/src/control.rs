//! `shri.Controller` and `shri.Plant`: the two halves of a scenario's loop,
//! each built by shri-cases' system builder (the one `shri sim`, the
//! reproduction and the bridge nodes use), for loops written in Python.
//!
//! A thesis controller is more than its `[controller]` table: the robot
//! model, the constraint laws, the motors, the reference it prefilters and
//! the plant's output layout all come from the rest of the scenario. So a
//! controller is built from a whole scenario (a file, TOML text or a dict
//! of tables, see [`crate::scenario`]), with the `[controller]` table
//! (and `[safety]`, the sampled-data safety filter) as the file says.
//!
//! The sampled loop of `shri sim` on a `kind = "sampled"` scenario, period
//! `T` and `substeps` RK4 steps, is, written with these two:
//!
//! ```python
//! y = plant.output(t)
//! u = controller.step(t, y, T)   # u = g(t, ξ, y, r(t)); ξ += T φ(t, ξ, y, r(t))
//! plant.step(t, u, T, substeps)  # RK4 with u held
//! ```
//!
//! with the same arithmetic (the tests compare the trace bit for bit).

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyAny, PyDict};
use shri_cases::System;
use shri_core::{Controller as _, Plant as _, Reference, ReferenceSource};
use shri_plant::Rk4;

use crate::arrays::{array1, check, vector_of};
use crate::errors::{ControlError, SimulationError, scenario_error, value_error};
use crate::scenario::{Loaded, scenario_arg};

/// The system a scenario builds, its sizes checked as `Simulation::new`
/// checks them (a mismatch is a bug of the builder, reported, not a panic
/// inside a plant).
fn build(l: &Loaded) -> PyResult<System> {
    let sys = shri_cases::build(&l.scenario, &l.model)
        .map_err(|e| scenario_error(format!("{}: {e}", l.source)))?;
    let (p, c) = (&sys.plant, &sys.controller);
    let sizes = [
        ("the initial plant state", sys.x0.len(), p.n_states()),
        ("the initial controller state", sys.xi0.len(), c.n_states()),
        ("the controller's command", c.n_outputs(), p.n_inputs()),
        ("the state names", sys.state_names.len(), p.n_states()),
        ("the command names", sys.input_names.len(), p.n_inputs()),
    ];
    for (what, found, expected) in sizes {
        if found != expected {
            return Err(scenario_error(format!(
                "{}: {what} has {found} entries, the loop needs {expected}",
                l.source
            )));
        }
    }
    Ok(sys)
}

fn finite_time(t: f64, name: &str) -> PyResult<()> {
    if t.is_finite() {
        Ok(())
    } else {
        Err(value_error(format!("argument '{name}' is not finite: {t}")))
    }
}

fn positive_step(dt: f64, name: &str) -> PyResult<()> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(value_error(format!(
            "argument '{name}' must be a positive finite step (s), got {dt}"
        )))
    }
}

/// A scenario's controller with its own state `ξ` and reference, for a
/// sampled loop written in Python: `output`, `derivative`, `step`.
#[pyclass(name = "Controller", module = "shri", unsendable)]
pub struct Controller {
    loaded: Loaded,
    controller: Box<dyn shri_core::Controller + Send>,
    reference: Box<dyn ReferenceSource + Send>,
    xi: Vec<f64>,
    ny: usize,
    r: Reference,
    u: Vec<f64>,
    dxi: Vec<f64>,
    output_names: Vec<String>,
    safety: Option<std::sync::Arc<shri_cases::safety::FilterStats>>,
}

impl Controller {
    fn from_loaded(loaded: Loaded) -> PyResult<Self> {
        let sys = build(&loaded)?;
        let ny = sys.plant.n_outputs();
        let nu = sys.controller.n_outputs();
        let nxi = sys.controller.n_states();
        let r = Reference::new(sys.reference.n_channels());
        Ok(Controller {
            loaded,
            controller: sys.controller,
            reference: sys.reference,
            xi: sys.xi0,
            ny,
            r,
            u: vec![0.0; nu],
            dxi: vec![0.0; nxi],
            output_names: sys.input_names.into_iter().map(|(n, _)| n).collect(),
            safety: sys.safety,
        })
    }

    /// `self.r` at `t`: the scenario's reference, or the one given.
    fn set_reference(&mut self, t: f64, given: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        match given {
            None => {
                self.reference.eval(t, &mut self.r);
                Ok(())
            }
            Some(d) => {
                let d = d.cast::<PyDict>().map_err(|_| {
                    value_error(
                        "argument 'reference' must be a dict with 'position' and optionally \
                         'velocity', 'acceleration', 'jerk'",
                    )
                })?;
                let n = self.r.len();
                self.r.t = t;
                let keys = ["position", "velocity", "acceleration", "jerk"];
                for (k, key) in keys.iter().enumerate() {
                    let dst = match k {
                        0 => &mut self.r.pos,
                        1 => &mut self.r.vel,
                        2 => &mut self.r.acc,
                        _ => &mut self.r.jerk,
                    };
                    match d.get_item(key)? {
                        Some(v) => {
                            let v = vector_of(&v, &format!("reference['{key}']"), n, None)?;
                            dst.copy_from_slice(v.as_slice());
                        }
                        None if k == 0 => {
                            return Err(value_error("argument 'reference' has no 'position'"));
                        }
                        None => dst.fill(0.0),
                    }
                }
                for key in d.keys() {
                    let k: String = key.extract().unwrap_or_default();
                    if !keys.contains(&k.as_str()) {
                        return Err(value_error(format!(
                            "argument 'reference' has an unknown key {key} (expected {keys:?})"
                        )));
                    }
                }
                Ok(())
            }
        }
    }

    /// What `want` asks for at `t`: the command into `self.u`, the state's
    /// rate into `self.dxi`, or both (a sampled period).
    fn compute(
        &mut self,
        t: f64,
        y: &Bound<'_, PyAny>,
        reference: Option<&Bound<'_, PyAny>>,
        want: Want,
    ) -> PyResult<()> {
        finite_time(t, "t")?;
        let y = vector_of(y, "y", self.ny, None)?;
        self.set_reference(t, reference)?;
        if want != Want::Rate {
            self.controller
                .output(t, &self.xi, y.as_slice(), &self.r, &mut self.u)
                .map_err(|e| ControlError::new_err(format!("t = {t} s: {e}")))?;
            check(
                &self.u,
                "u",
                self.u.len(),
                Some(self.output_names.as_slice()),
            )
            .map_err(|e| ControlError::new_err(format!("t = {t} s: the command: {e}")))?;
        }
        if want == Want::Output {
            return Ok(());
        }
        self.controller
            .derivative(t, &self.xi, y.as_slice(), &self.r, &mut self.dxi);
        check(&self.dxi, "dxi", self.dxi.len(), None)
            .map_err(|e| ControlError::new_err(format!("t = {t} s: the state's rate: {e}")))
    }
}

/// What [`Controller::compute`] evaluates.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Want {
    Output,
    Rate,
    Both,
}

#[pymethods]
impl Controller {
    /// The controller of `scenario` (a path, TOML text or a dict of
    /// tables) at its initial state.
    #[new]
    fn new(scenario: &Bound<'_, PyAny>) -> PyResult<Self> {
        Controller::from_loaded(scenario_arg(scenario)?)
    }

    /// Back to the initial state: the controller is built again from its
    /// scenario (every internal cache and counter with it).
    fn reset(&mut self) -> PyResult<()> {
        *self = Controller::from_loaded(self.loaded.clone())?;
        Ok(())
    }

    /// The scenario's controller kind (e.g. `"tan-blf"`).
    #[getter]
    fn kind(&self) -> &'static str {
        self.loaded.scenario.kind()
    }

    /// Length of the controller state `ξ`.
    #[getter]
    fn n_states(&self) -> usize {
        self.xi.len()
    }

    /// Length of the command `u`.
    #[getter]
    fn n_outputs(&self) -> usize {
        self.u.len()
    }

    /// Length of the measurement `y` it reads (the plant's outputs).
    #[getter]
    fn n_measurements(&self) -> usize {
        self.ny
    }

    /// The names of the command's entries (the trace's columns).
    #[getter]
    fn output_names(&self) -> Vec<String> {
        self.output_names.clone()
    }

    /// The controller state `ξ` (a copy; assign an array to set it).
    #[getter]
    fn get_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.xi)
    }

    #[setter]
    fn set_state(&mut self, xi: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = vector_of(xi, "state", self.xi.len(), None)?;
        self.xi.copy_from_slice(v.as_slice());
        Ok(())
    }

    /// With a `[safety]` table, what the sampled-data safety filter did so
    /// far, as `shri sim` reports it (`filter_active_fraction`,
    /// `filter_calls`, …); `None` without one.
    fn safety_stats<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(stats) = &self.safety else {
            return Ok(None);
        };
        let mut m = shri_plant::Metrics::default();
        stats.insert_into(&mut m);
        let d = PyDict::new(py);
        for (k, v) in &m.0 {
            d.set_item(k, v)?;
        }
        Ok(Some(d))
    }

    /// The scenario's reference at `t`: a dict of `position`, `velocity`,
    /// `acceleration`, `jerk`.
    fn reference<'py>(&mut self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyDict>> {
        finite_time(t, "t")?;
        self.reference.eval(t, &mut self.r);
        let d = PyDict::new(py);
        d.set_item("position", array1(py, &self.r.pos))?;
        d.set_item("velocity", array1(py, &self.r.vel))?;
        d.set_item("acceleration", array1(py, &self.r.acc))?;
        d.set_item("jerk", array1(py, &self.r.jerk))?;
        Ok(d)
    }

    /// The command `u = g(t, ξ, y, r)` (ξ unchanged). `reference`: `None`
    /// for the scenario's at `t`, or a dict as `reference()` returns.
    /// Raises `shri.ControlError` for a refused step (e.g. a state at a
    /// barrier), `ValueError` for a `y` of the wrong length or not finite.
    #[pyo3(signature = (t, y, reference = None))]
    fn output<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        y: &Bound<'py, PyAny>,
        reference: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.compute(t, y, reference, Want::Output)?;
        Ok(array1(py, &self.u))
    }

    /// The rate `dξ/dt = φ(t, ξ, y, r)` (ξ unchanged), for an integrator of
    /// your own.
    #[pyo3(signature = (t, y, reference = None))]
    fn derivative<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        y: &Bound<'py, PyAny>,
        reference: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.compute(t, y, reference, Want::Rate)?;
        Ok(array1(py, &self.dxi))
    }

    /// One sampled period: returns `u = g(t, ξ, y, r)` and advances
    /// `ξ += dt φ(t, ξ, y, r)` (forward Euler, as `shri sim` and the bridge
    /// do). On an error ξ is left as it was.
    #[pyo3(signature = (t, y, dt, reference = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        y: &Bound<'py, PyAny>,
        dt: f64,
        reference: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        positive_step(dt, "dt")?;
        self.compute(t, y, reference, Want::Both)?;
        // ξ is changed only when every entry of the step is finite
        let bad = self
            .xi
            .iter()
            .zip(&self.dxi)
            .position(|(xi, d)| !(xi + dt * d).is_finite());
        if let Some(i) = bad {
            return Err(ControlError::new_err(format!(
                "t = {t} s: argument 'state'[{i}] is not finite: {}",
                self.xi[i] + dt * self.dxi[i]
            )));
        }
        for (xi, d) in self.xi.iter_mut().zip(&self.dxi) {
            *xi += dt * d;
        }
        Ok(array1(py, &self.u))
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(kind='{}', scenario='{}', n_states={}, n_outputs={}, n_measurements={})",
            self.kind(),
            self.loaded.scenario.name,
            self.xi.len(),
            self.u.len(),
            self.ny
        )
    }
}

/// The most RK4 steps `Plant.step` takes in one call (the GIL is held).
const MAX_SUBSTEPS: usize = 100_000;

/// A scenario's plant (robot, motors, human, environment as the file
/// says) with its state `x`, integrated by RK4 with the command held.
#[pyclass(name = "Plant", module = "shri", unsendable)]
pub struct Plant {
    loaded: Loaded,
    plant: Box<dyn shri_core::Plant>,
    x: Vec<f64>,
    rk: Rk4,
    /// The state being stepped (`x` is replaced only by a finished step).
    next: Vec<f64>,
    y: Vec<f64>,
    dx: Vec<f64>,
    state_names: Vec<String>,
    input_names: Vec<String>,
}

impl Plant {
    fn from_loaded(loaded: Loaded) -> PyResult<Self> {
        let sys = build(&loaded)?;
        let nx = sys.plant.n_states();
        let ny = sys.plant.n_outputs();
        Ok(Plant {
            loaded,
            plant: sys.plant,
            x: sys.x0,
            rk: Rk4::new(nx),
            next: vec![0.0; nx],
            y: vec![0.0; ny],
            dx: vec![0.0; nx],
            state_names: sys.state_names.into_iter().map(|(n, _)| n).collect(),
            input_names: sys.input_names.into_iter().map(|(n, _)| n).collect(),
        })
    }
}

#[pymethods]
impl Plant {
    /// The plant of `scenario` (a path, TOML text or a dict of tables) at
    /// its initial state.
    #[new]
    fn new(scenario: &Bound<'_, PyAny>) -> PyResult<Self> {
        Plant::from_loaded(scenario_arg(scenario)?)
    }

    /// Back to the initial state (the plant built again from its scenario).
    fn reset(&mut self) -> PyResult<()> {
        *self = Plant::from_loaded(self.loaded.clone())?;
        Ok(())
    }

    /// Length of the state `x`.
    #[getter]
    fn n_states(&self) -> usize {
        self.x.len()
    }

    /// Length of the command `u`.
    #[getter]
    fn n_inputs(&self) -> usize {
        self.input_names.len()
    }

    /// Length of the output `y`.
    #[getter]
    fn n_outputs(&self) -> usize {
        self.y.len()
    }

    /// The names of the state's entries (the trace's columns).
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.state_names.clone()
    }

    /// The state `x` (a copy; assign an array to set it).
    #[getter]
    fn get_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.x)
    }

    #[setter]
    fn set_state(&mut self, x: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = vector_of(x, "state", self.x.len(), Some(self.state_names.as_slice()))?;
        self.x.copy_from_slice(v.as_slice());
        Ok(())
    }

    /// The output `y = h(t, x)` at the current state.
    fn output<'py>(&mut self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        finite_time(t, "t")?;
        self.plant.output(t, &self.x, &mut self.y);
        check(&self.y, "y", self.y.len(), None)
            .map_err(|e| SimulationError::new_err(format!("t = {t} s: the plant's output: {e}")))?;
        Ok(array1(py, &self.y))
    }

    /// The rate `dx/dt = f(t, x, u)` at the current state.
    fn derivative<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        finite_time(t, "t")?;
        let u = vector_of(
            u,
            "u",
            self.input_names.len(),
            Some(self.input_names.as_slice()),
        )?;
        self.plant
            .derivative(t, &self.x, u.as_slice(), &mut self.dx);
        Ok(array1(py, &self.dx))
    }

    /// Advances the state from `t` by `dt` with `u` held: `substeps` RK4
    /// steps of `dt / substeps` (the arithmetic of `shri sim`'s sampled
    /// mode). On an error (a non-finite rate) the state is left as it was.
    #[pyo3(signature = (t, u, dt, substeps = 1))]
    fn step(&mut self, t: f64, u: &Bound<'_, PyAny>, dt: f64, substeps: usize) -> PyResult<()> {
        finite_time(t, "t")?;
        positive_step(dt, "dt")?;
        if !(1..=MAX_SUBSTEPS).contains(&substeps) {
            return Err(value_error(format!(
                "argument 'substeps' must be in 1..={MAX_SUBSTEPS}, got {substeps}"
            )));
        }
        let u = vector_of(
            u,
            "u",
            self.input_names.len(),
            Some(self.input_names.as_slice()),
        )?;
        let h = dt / substeps as f64;
        let x = &mut self.next;
        x.copy_from_slice(&self.x);
        let plant = &mut self.plant;
        let mut f = |tt: f64, x: &[f64], dx: &mut [f64]| -> Result<(), shri_plant::SimError> {
            plant.derivative(tt, x, u.as_slice(), dx);
            Ok(())
        };
        for s in 0..substeps {
            self.rk
                .step(&mut f, t + s as f64 * h, h, x)
                .map_err(|e| SimulationError::new_err(e.to_string()))?;
        }
        std::mem::swap(&mut self.x, &mut self.next);
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!(
            "Plant(scenario='{}', n_states={}, n_inputs={}, n_outputs={})",
            self.loaded.scenario.name,
            self.x.len(),
            self.input_names.len(),
            self.y.len()
        )
    }
}

/// Adds the classes to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Controller>()?;
    m.add_class::<Plant>()?;
    Ok(())
}
