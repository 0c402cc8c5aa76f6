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

/// One term `A e^{λt} sin(ωt + φ)` or `A e^{λt} cos(ωt + φ)` of an
/// [`Analytic`] reference (with `ω = 0`, `cos` and `φ = 0` it is a pure
/// exponential; with `λ = 0` a pure harmonic).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Term {
    /// `true` for `sin`, `false` for `cos`.
    pub sine: bool,
    /// Amplitude `A`.
    pub amplitude: f64,
    /// Angular frequency `ω` (rad/s).
    pub omega: f64,
    /// Phase `φ` (rad).
    pub phase: f64,
    /// Exponential rate `λ` (1/s; negative decays).
    pub rate: f64,
}

impl Term {
    /// The value and first three time derivatives at `t`: with `s = λ + iω`,
    /// the term is the imaginary (sin) or real (cos) part of
    /// `A e^{st + iφ}`, and its k-th derivative that of `A sᵏ e^{st + iφ}`.
    pub fn eval(&self, t: f64) -> [f64; 4] {
        let mag = self.amplitude * (self.rate * t).exp();
        let (sn, cs) = (self.omega * t + self.phase).sin_cos();
        // z = mag·(cs + i sn); multiply by s = (λ + iω) repeatedly
        let (mut re, mut im) = (mag * cs, mag * sn);
        let mut out = [0.0; 4];
        for d in &mut out {
            *d = if self.sine { im } else { re };
            let (r2, i2) = (
                re * self.rate - im * self.omega,
                re * self.omega + im * self.rate,
            );
            re = r2;
            im = i2;
        }
        out
    }
}

/// A desired trajectory per channel `x_d,i(t) = c_i + Σ_k term_ik(t)`, with
/// exact velocity, acceleration and jerk: the sums of sin/cos/exp terms the
/// thesis's case studies use (e.g. §2.4: `sin(2t) e^{−0.2t}`, `0.5 sin t`).
#[derive(Debug, Clone, PartialEq)]
pub struct Analytic {
    /// Per channel: the constant `c_i` and its terms.
    pub channels: Vec<(f64, Vec<Term>)>,
}

impl ReferenceSource for Analytic {
    fn n_channels(&self) -> usize {
        self.channels.len()
    }
    fn eval(&self, t: f64, r: &mut Reference) {
        r.t = t;
        for (i, (c, terms)) in self.channels.iter().enumerate() {
            let mut d = [*c, 0.0, 0.0, 0.0];
            for term in terms {
                let v = term.eval(t);
                for k in 0..4 {
                    d[k] += v[k];
                }
            }
            r.pos[i] = d[0];
            r.vel[i] = d[1];
            r.acc[i] = d[2];
            r.jerk[i] = d[3];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_derivatives_match_finite_differences() {
        // §2.4's first channel, sin(2t) e^{−0.2t}, plus a phase-shifted cosine
        let src = Analytic {
            channels: vec![(
                0.1,
                vec![
                    Term {
                        sine: true,
                        amplitude: 1.0,
                        omega: 2.0,
                        phase: 0.0,
                        rate: -0.2,
                    },
                    Term {
                        sine: false,
                        amplitude: -0.3,
                        omega: 0.7,
                        phase: 0.4,
                        rate: 0.0,
                    },
                ],
            )],
        };
        let mut r = Reference::new(1);
        let mut at = |t: f64| {
            src.eval(t, &mut r);
            [r.pos[0], r.vel[0], r.acc[0], r.jerk[0]]
        };
        let t = 1.3;
        let x = at(t);
        assert!(
            (x[0]
                - (0.1 + (2.0f64 * t).sin() * (-0.2f64 * t).exp()
                    - 0.3 * (0.7 * t + 0.4f64).cos()))
            .abs()
                < 1e-15
        );
        let h = 1e-5;
        let (p, m) = (at(t + h), at(t - h));
        for k in 0..3 {
            let fd = (p[k] - m[k]) / (2.0 * h);
            assert!(
                (fd - x[k + 1]).abs() < 1e-8,
                "derivative {}: {fd} vs {}",
                k + 1,
                x[k + 1]
            );
        }
    }
}
