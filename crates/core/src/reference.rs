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
        let mag = if self.rate == 0.0 {
            self.amplitude
        } else {
            self.amplitude * crate::math::exp(self.rate * t)
        };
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

impl<R: ReferenceSource + ?Sized> ReferenceSource for Box<R> {
    fn n_channels(&self) -> usize {
        (**self).n_channels()
    }
    fn order(&self) -> usize {
        (**self).order()
    }
    fn eval(&self, t: f64, r: &mut Reference) {
        (**self).eval(t, r);
    }
}

/// A reference tabulated on a uniform time grid `t_k = t₀ + k·Δt`, as a
/// planner produces it (chapter 5's optimal `q_d(t)`): between the nodes,
/// the position is the cubic Hermite interpolant of the tabulated positions
/// with the tabulated velocities as slopes, the velocity likewise with the
/// tabulated accelerations, and the acceleration is linear; before `t₀` and
/// after the last node the end values are held. Order 2: the jerk is zero.
///
/// ```
/// use shri_core::{Reference, ReferenceSource, reference::Tabulated};
///
/// // q(t) = t² on [0, 1], 11 nodes
/// let (n, dt) = (11, 0.1);
/// let t = |k: usize| k as f64 * dt;
/// let pos: Vec<f64> = (0..n).map(|k| t(k) * t(k)).collect();
/// let vel: Vec<f64> = (0..n).map(|k| 2.0 * t(k)).collect();
/// let acc = vec![2.0; n];
/// let table = Tabulated::new(0.0, dt, 1, pos, vel, acc)?;
/// let mut r = Reference::new(1);
/// table.eval(0.55, &mut r);
/// // cubic Hermite is exact on a parabola
/// assert!((r.pos[0] - 0.3025).abs() < 1e-12 && (r.vel[0] - 1.1).abs() < 1e-12);
/// # Ok::<(), shri_core::ConfigError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Tabulated {
    t0: f64,
    dt: f64,
    n: usize,
    pos: Vec<f64>,
    vel: Vec<f64>,
    acc: Vec<f64>,
}

impl Tabulated {
    /// A table of `n_channels` channels from `t0` in steps of `dt`; `pos`,
    /// `vel` and `acc` are row-major (node by node, channel by channel), of
    /// equal length, with at least two nodes.
    ///
    /// # Errors
    /// [`ConfigError`](crate::ConfigError) naming the field: a non-positive
    /// or non-finite step, a non-finite `t0` or entry, lengths that differ
    /// or are not whole nodes, fewer than two nodes.
    pub fn new(
        t0: f64,
        dt: f64,
        n_channels: usize,
        pos: Vec<f64>,
        vel: Vec<f64>,
        acc: Vec<f64>,
    ) -> Result<Self, crate::ConfigError> {
        use crate::config::{Sign, check_entries, check_scalar};
        check_scalar("t0", t0, Sign::Any)?;
        check_scalar("dt", dt, Sign::Positive)?;
        if n_channels == 0 || !pos.len().is_multiple_of(n_channels) || pos.len() / n_channels < 2 {
            return Err(crate::ConfigError::new(
                "pos",
                format!(
                    "{} entries are not two or more nodes of {n_channels} channels",
                    pos.len()
                ),
            ));
        }
        for (field, v) in [("vel", &vel), ("acc", &acc)] {
            if v.len() != pos.len() {
                return Err(crate::ConfigError::new(
                    field,
                    format!("{} entries, pos has {}", v.len(), pos.len()),
                ));
            }
        }
        check_entries("pos", &pos, Sign::Any)?;
        check_entries("vel", &vel, Sign::Any)?;
        check_entries("acc", &acc, Sign::Any)?;
        Ok(Self {
            t0,
            dt,
            n: n_channels,
            pos,
            vel,
            acc,
        })
    }

    /// Number of grid nodes.
    pub fn n_nodes(&self) -> usize {
        self.pos.len() / self.n
    }

    /// The node `k` at or before `t` and the fraction `s ∈ [0, 1]` of the
    /// way to node `k + 1` (clamped to the table).
    pub fn locate(&self, t: f64) -> (usize, f64) {
        let last = self.n_nodes() - 1;
        let s = ((t - self.t0) / self.dt).clamp(0.0, last as f64);
        let k = (s.floor() as usize).min(last - 1);
        (k, s - k as f64)
    }

    /// The value and derivative at `s` of the cubic Hermite interpolant
    /// from `(p0, m0)` to `(p1, m1)` over a step `h`.
    fn hermite(p0: f64, p1: f64, m0: f64, m1: f64, h: f64, s: f64) -> (f64, f64) {
        let (s2, s3) = (s * s, s * s * s);
        let p = (2.0 * s3 - 3.0 * s2 + 1.0) * p0
            + (s3 - 2.0 * s2 + s) * h * m0
            + (-2.0 * s3 + 3.0 * s2) * p1
            + (s3 - s2) * h * m1;
        let dp = ((6.0 * s2 - 6.0 * s) * p0
            + (3.0 * s2 - 4.0 * s + 1.0) * h * m0
            + (-6.0 * s2 + 6.0 * s) * p1
            + (3.0 * s2 - 2.0 * s) * h * m1)
            / h;
        (p, dp)
    }
}

impl ReferenceSource for Tabulated {
    fn n_channels(&self) -> usize {
        self.n
    }
    fn order(&self) -> usize {
        2
    }
    fn eval(&self, t: f64, r: &mut Reference) {
        r.t = t;
        let (k, s) = self.locate(t);
        let (a, b) = (k * self.n, (k + 1) * self.n);
        for i in 0..self.n {
            let (p, _) = Self::hermite(
                self.pos[a + i],
                self.pos[b + i],
                self.vel[a + i],
                self.vel[b + i],
                self.dt,
                s,
            );
            let (v, _) = Self::hermite(
                self.vel[a + i],
                self.vel[b + i],
                self.acc[a + i],
                self.acc[b + i],
                self.dt,
                s,
            );
            r.pos[i] = p;
            r.vel[i] = v;
            r.acc[i] = self.acc[a + i] * (1.0 - s) + self.acc[b + i] * s;
            r.jerk[i] = 0.0;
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

    #[test]
    fn a_table_interpolates_holds_its_ends_and_refuses_bad_sizes() {
        // q = sin t on [0, 2] at 201 nodes
        let n = 201;
        let dt = 0.01;
        let tk = |k: usize| k as f64 * dt;
        let table = Tabulated::new(
            0.0,
            dt,
            1,
            (0..n).map(|k| tk(k).sin()).collect(),
            (0..n).map(|k| tk(k).cos()).collect(),
            (0..n).map(|k| -tk(k).sin()).collect(),
        )
        .unwrap();
        let mut r = Reference::new(1);
        for t in [0.0, 0.123, 1.005, 1.999] {
            table.eval(t, &mut r);
            assert!((r.pos[0] - t.sin()).abs() < 1e-9, "{t}");
            assert!((r.vel[0] - t.cos()).abs() < 1e-6, "{t}");
            assert!((r.acc[0] + t.sin()).abs() < 1e-4, "{t}");
            assert_eq!(r.jerk[0], 0.0);
        }
        table.eval(5.0, &mut r);
        assert!((r.pos[0] - 2.0f64.sin()).abs() < 1e-12);
        table.eval(-1.0, &mut r);
        assert_eq!(r.pos[0], 0.0);
        assert!(Tabulated::new(0.0, 0.0, 1, vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]).is_err());
        assert!(Tabulated::new(0.0, 0.1, 2, vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]).is_err());
        assert!(Tabulated::new(0.0, 0.1, 1, vec![0.0; 2], vec![0.0; 3], vec![0.0; 2]).is_err());
        assert_eq!(
            Tabulated::new(0.0, 0.1, 1, vec![0.0, f64::NAN], vec![0.0; 2], vec![0.0; 2])
                .unwrap_err()
                .field,
            "pos[1]"
        );
    }
}
