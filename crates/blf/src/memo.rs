//! Reuse of a control step's evaluation between `output` and `derivative`:
//! the simulator (and a sampled loop) calls both with the same arguments,
//! so the second call skips the bases, networks and barriers.

use shri_core::Reference;

/// The arguments of the last successful evaluation.
#[derive(Debug, Clone, Default)]
pub(crate) struct Memo {
    valid: bool,
    t: f64,
    xi: Vec<f64>,
    y: Vec<f64>,
    pos: Vec<f64>,
    vel: Vec<f64>,
    acc: Vec<f64>,
}

impl Memo {
    pub(crate) fn new(n_xi: usize, n_y: usize, n_r: usize) -> Self {
        Self {
            valid: false,
            t: 0.0,
            xi: vec![0.0; n_xi],
            y: vec![0.0; n_y],
            pos: vec![0.0; n_r],
            vel: vec![0.0; n_r],
            acc: vec![0.0; n_r],
        }
    }

    /// Whether the scratch buffers hold the evaluation at these arguments
    /// (exact equality; NaN never matches).
    #[inline]
    pub(crate) fn hit(&self, t: f64, xi: &[f64], y: &[f64], r: &Reference) -> bool {
        self.valid
            && t == self.t
            && y == &self.y[..]
            && r.pos == self.pos
            && r.vel == self.vel
            && r.acc == self.acc
            && xi == &self.xi[..]
    }

    /// Records the arguments of a successful evaluation (sizes already
    /// checked by the caller).
    #[inline]
    pub(crate) fn store(&mut self, t: f64, xi: &[f64], y: &[f64], r: &Reference) {
        self.t = t;
        self.xi.copy_from_slice(xi);
        self.y.copy_from_slice(y);
        self.pos.copy_from_slice(&r.pos);
        self.vel.copy_from_slice(&r.vel);
        self.acc.copy_from_slice(&r.acc);
        self.valid = true;
    }

    /// Forgets the last evaluation.
    #[inline]
    pub(crate) fn invalidate(&mut self) {
        self.valid = false;
    }
}
