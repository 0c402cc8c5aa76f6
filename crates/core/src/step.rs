//! Helpers every controller's step shares: the input checks it starts with
//! ([`check_step_inputs`]), and the reuse of a step's evaluation between
//! `output` and `derivative` ([`StepMemo`]): the simulator (and a sampled
//! loop) calls both with the same arguments, so the second call can skip
//! the bases, networks and barriers.

use crate::{ControlError, Reference};

/// The arguments of the last successful evaluation (bit equality is the
/// key; a refused input is never stored, so it is always re-checked).
#[derive(Debug, Clone, Default)]
pub struct StepMemo {
    valid: bool,
    t: f64,
    xi: Vec<f64>,
    y: Vec<f64>,
    pos: Vec<f64>,
    vel: Vec<f64>,
    acc: Vec<f64>,
}

impl StepMemo {
    /// Buffers for `n_xi` controller states, `n_y` measurements and `n_r`
    /// reference channels; nothing stored yet.
    pub fn new(n_xi: usize, n_y: usize, n_r: usize) -> Self {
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
    /// (the same bits).
    #[inline]
    pub fn hit(&self, t: f64, xi: &[f64], y: &[f64], r: &Reference) -> bool {
        use crate::math::same_bits;
        // bit equality: the same bits in give the same evaluation out (a
        // NaN in a checked signal never gets stored; one in `t` or an
        // unchecked `r.acc` matches only itself); −0 against +0 only costs a
        // re-evaluation
        self.valid
            && t.to_bits() == self.t.to_bits()
            && same_bits(y, &self.y)
            && same_bits(&r.pos, &self.pos)
            && same_bits(&r.vel, &self.vel)
            && same_bits(&r.acc, &self.acc)
            && same_bits(xi, &self.xi)
    }

    /// Records the arguments of a successful evaluation (sizes already
    /// checked by the caller, e.g. with [`check_step_inputs`]).
    #[inline]
    pub fn store(&mut self, t: f64, xi: &[f64], y: &[f64], r: &Reference) {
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
    pub fn invalidate(&mut self) {
        self.valid = false;
    }
}

/// The input checks every control step starts with: lengths of `y`, `ξ`,
/// `r`, and finiteness of `y`, `ξ`, `r.pos`, `r.vel` (and `r.acc` when the
/// law reads it).
pub fn check_step_inputs(
    t: f64,
    (xi, n_xi): (&[f64], usize),
    (y, n_y): (&[f64], usize),
    (r, n_r): (&Reference, usize),
    uses_acc: bool,
) -> Result<(), ControlError> {
    for (signal, expected, actual) in [
        ("y", n_y, y.len()),
        ("xi", n_xi, xi.len()),
        ("r", n_r, r.len()),
    ] {
        if expected != actual {
            return Err(ControlError::Size {
                signal,
                expected,
                actual,
            });
        }
    }
    let acc: &[f64] = if uses_acc { &r.acc } else { &[] };
    for (signal, v) in [
        ("y", y),
        ("xi", xi),
        ("r.pos", &r.pos[..]),
        ("r.vel", &r.vel[..]),
        ("r.acc", acc),
    ] {
        if let Some(index) = crate::math::first_non_finite(v) {
            return Err(ControlError::NonFiniteInput {
                signal,
                index,
                value: v[index],
                t,
            });
        }
    }
    Ok(())
}
