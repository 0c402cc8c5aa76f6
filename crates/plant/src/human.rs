//! The human limb of chapter 4, (4.4): a time- and state-varying spring and
//! damper about the human's intended trajectory `x_d(t)`,
//!
//! ```text
//! C_H (ẋ − ẋ_d) + G_H (x − x_d) = −f_H        (default, ERRATA ch. 4)
//! C_H ẋ         + G_H (x − x_d) = −f_H        (as printed, `relative_damping = false`)
//! ```
//!
//! with `C_H = K_in(t) C_h(ẋ)`, `G_H = K_in(t) G_h(ẋ)` diagonal, the §4.4 ramp
//! `K_in(t) = (e^{m²t²} − 1)/e^{m²t²} = 1 − e^{−m²t²}` that lets the force grow
//! gradually, and per axis `C_h,i = c₀ − c₁ sin(ẋ_i)`, `G_h,i = g₀ − g₁ sin(ẋ_i)`
//! (§4.4: c = (21, 20), g = (201, 200), m = 0.3). `f_H` is the force the human
//! applies to the robot; it enters the arm as the wrench `w = −f_H` in
//! [`RigidArm`](crate::RigidArm)'s sign convention (`M q̈ + … + Jᵀ w = τ`).

use shri_core::Analytic;

use crate::arm::{FrameMotion, WrenchSignal};

/// The limb's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct HumanLimb {
    /// World axes (0 = x, 1 = y, 2 = z) of the task coordinates, e.g. `[0, 2]`
    /// for an arm in the world x–z plane.
    pub axes: Vec<usize>,
    /// The human's intended trajectory per task coordinate.
    pub intention: Analytic,
    /// `(c₀, c₁)` of `C_h,i = c₀ − c₁ sin(ẋ_i)` (N·s/m).
    pub damping: (f64, f64),
    /// `(g₀, g₁)` of `G_h,i = g₀ − g₁ sin(ẋ_i)` (N/m).
    pub stiffness: (f64, f64),
    /// Ramp rate `m` of `K_in(t) = 1 − e^{−m² t²}` (1/s).
    pub ramp: f64,
    /// Damp `ẋ − ẋ_d` (ERRATA default) instead of the printed `ẋ`.
    pub relative_damping: bool,
}

impl HumanLimb {
    /// The §4.4 limb: c = (21, 20), g = (201, 200), m = 0.3, relative damping.
    pub fn thesis_4_4(axes: Vec<usize>, intention: Analytic) -> Self {
        Self {
            axes,
            intention,
            damping: (21.0, 20.0),
            stiffness: (201.0, 200.0),
            ramp: 0.3,
            relative_damping: true,
        }
    }

    /// `K_in(t)`.
    pub fn ramp_gain(&self, t: f64) -> f64 {
        1.0 - shri_core::math::exp(-(self.ramp * self.ramp) * t * t)
    }

    /// `f_H` per task coordinate for position `x` and velocity `xd` (task
    /// coordinates) at time `t`, into `f`; allocation-free.
    pub fn force(&self, t: f64, x: &[f64], xd: &[f64], f: &mut [f64]) {
        let k = self.ramp_gain(t);
        for i in 0..x.len().min(self.intention.channels.len()) {
            let (c0, terms) = &self.intention.channels[i];
            let (mut pos, mut vel) = (*c0, 0.0);
            for term in terms {
                let v = term.eval(t);
                pos += v[0];
                vel += v[1];
            }
            let c = k * (self.damping.0 - self.damping.1 * xd[i].sin());
            let g = k * (self.stiffness.0 - self.stiffness.1 * xd[i].sin());
            let v = if self.relative_damping {
                xd[i] - vel
            } else {
                xd[i]
            };
            f[i] = -(c * v + g * (x[i] - pos));
        }
    }

    /// The limb as a wrench on the arm's end-effector frame (`w = −f_H` on
    /// the chosen linear axes, at most 3).
    pub fn into_wrench(self) -> WrenchSignal {
        let n = self.axes.len().min(3);
        Box::new(move |t: f64, m: &FrameMotion| {
            let (mut x, mut xd, mut f) = ([0.0; 3], [0.0; 3], [0.0; 3]);
            for (i, &a) in self.axes.iter().enumerate().take(n) {
                x[i] = m.position[a];
                xd[i] = m.velocity[a];
            }
            self.force(t, &x[..n], &xd[..n], &mut f[..n]);
            let mut w = [0.0; 6];
            for (i, &a) in self.axes.iter().enumerate().take(n) {
                w[a] = -f[i];
            }
            w
        })
    }
}
