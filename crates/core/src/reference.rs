//! Desired trajectories.

/// The desired motion at one instant: position, velocity, acceleration and
/// jerk of each of `n` channels (joints or task-space coordinates).
///
/// Preallocated once and refilled by a [`ReferenceSource`] every step, so
/// evaluating a reference allocates nothing. Backstepping designs (chapter 2
/// of the thesis) differentiate the virtual control and need the jerk; a
/// source that cannot provide a derivative must say so through
/// [`ReferenceSource::order`] rather than leave zeros.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Time `t` (s) at which the reference was evaluated.
    pub t: f64,
    /// Desired position `x_d(t)`.
    pub pos: Vec<f64>,
    /// Desired velocity `ẋ_d(t)`.
    pub vel: Vec<f64>,
    /// Desired acceleration `ẍ_d(t)`.
    pub acc: Vec<f64>,
    /// Desired jerk `x_d⁽³⁾(t)`.
    pub jerk: Vec<f64>,
}

impl Reference {
    /// A zero reference with `n` channels at `t = 0`.
    pub fn new(n: usize) -> Self {
        Self {
            t: 0.0,
            pos: vec![0.0; n],
            vel: vec![0.0; n],
            acc: vec![0.0; n],
            jerk: vec![0.0; n],
        }
    }

    /// Number of channels.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether the reference has no channels.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
}

/// A desired trajectory `t ↦ (x_d, ẋ_d, ẍ_d, x_d⁽³⁾)`.
pub trait ReferenceSource {
    /// Number of channels.
    fn n_channels(&self) -> usize;
    /// Highest derivative this source provides exactly (0 = position only,
    /// 3 = up to jerk). Entries above it are left as zero by [`eval`](Self::eval).
    fn order(&self) -> usize {
        3
    }
    /// Fills `r` with the reference at time `t` (and sets `r.t = t`).
    fn eval(&self, t: f64, r: &mut Reference);
}
