//! The two continuous-time system traits.

use crate::{ControlError, Reference};

/// A continuous-time plant: `ẋ = f(t, x, u)`, `y = h(t, x)`.
///
/// `x` has [`Plant::n_states`] entries, `u` [`Plant::n_inputs`], `y`
/// [`Plant::n_outputs`]. Implementations write into the caller's buffers and
/// must not allocate: the simulator calls them many times per step.
/// Slices of the wrong length are a caller bug and may panic.
///
/// `&mut self` is for scratch buffers only (a rigid-body plant needs a
/// dynamics workspace to evaluate `M(q)⁻¹(τ − C q̇ − G)`): calling either
/// method twice with the same arguments must give the same result. (The
/// first design had `&self`; the first real plant showed the workspace needs
/// to live in the plant, as it does in a controller.)
pub trait Plant {
    /// Number of states `x`.
    fn n_states(&self) -> usize;
    /// Number of inputs `u`.
    fn n_inputs(&self) -> usize;
    /// Number of measured outputs `y`.
    fn n_outputs(&self) -> usize;
    /// The state derivative `ẋ = f(t, x, u)`, written into `dx`.
    fn derivative(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]);
    /// The output `y = h(t, x)`, written into `y`.
    fn output(&mut self, t: f64, x: &[f64], y: &mut [f64]);
}

/// A continuous-time controller with its own state `ξ`:
/// `u = g(t, ξ, y, r)`, `ξ̇ = φ(t, ξ, y, r)`.
///
/// `ξ` holds everything that matters between calls: adaptive weights, bound
/// estimates, filter and integrator states. The thesis's adaptive laws are
/// differential equations like the plant's, so the simulator can integrate
/// plant and controller together (continuous mode) or hold `u` over a sample
/// and advance `ξ` across it (sampled mode); the same object serves both.
///
/// `&mut self` is for scratch buffers only: calling `output` twice with the
/// same arguments must give the same `u`.
pub trait Controller {
    /// Number of controller states `ξ` (may be zero).
    fn n_states(&self) -> usize;
    /// Number of commands `u`.
    fn n_outputs(&self) -> usize;
    /// The command `u = g(t, ξ, y, r)`.
    ///
    /// # Errors
    /// Returns an error instead of writing a non-finite command, and when the
    /// measurement or the state is outside the set on which the control law is
    /// defined (for instance an error outside its barrier). The runtime then
    /// applies its configured safe action.
    fn output(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError>;
    /// The controller-state derivative `ξ̇ = φ(t, ξ, y, r)`.
    fn derivative(&mut self, t: f64, xi: &[f64], y: &[f64], r: &Reference, dxi: &mut [f64]);
}

/// A boxed plant (e.g. `Box<dyn Plant>`, chosen at run time) is a plant.
impl<P: Plant + ?Sized> Plant for Box<P> {
    fn n_states(&self) -> usize {
        (**self).n_states()
    }
    fn n_inputs(&self) -> usize {
        (**self).n_inputs()
    }
    fn n_outputs(&self) -> usize {
        (**self).n_outputs()
    }
    fn derivative(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        (**self).derivative(t, x, u, dx)
    }
    fn output(&mut self, t: f64, x: &[f64], y: &mut [f64]) {
        (**self).output(t, x, y)
    }
}

/// A boxed controller (e.g. `Box<dyn Controller>`) is a controller.
impl<C: Controller + ?Sized> Controller for Box<C> {
    fn n_states(&self) -> usize {
        (**self).n_states()
    }
    fn n_outputs(&self) -> usize {
        (**self).n_outputs()
    }
    fn output(
        &mut self,
        t: f64,
        xi: &[f64],
        y: &[f64],
        r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        (**self).output(t, xi, y, r, u)
    }
    fn derivative(&mut self, t: f64, xi: &[f64], y: &[f64], r: &Reference, dxi: &mut [f64]) {
        (**self).derivative(t, xi, y, r, dxi)
    }
}
