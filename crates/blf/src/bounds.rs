//! Time-varying, asymmetric constraint intervals `k̲(t) < v(t) < k̄(t)` and
//! their time derivatives, for the barriers of [`crate::barrier`].
//!
//! A [`BoundSource`] gives, per channel and at time `t`, the absolute
//! interval ([`Interval`]); [`Interval::distances`] turns it into the two
//! positive distances of ERRATA ch. 2 (`k_hi = k̄ − c`, `k_lo = c − k̲` from a
//! centre `c`, e.g. the desired trajectory `x_d`). [`Bounds`] implements the
//! generators of the thesis:
//!
//! * (2.45): `k̄_o = x_d + a_u e^{−t} + a_o`, `k̲_o = x_d − a_l e^{−t} − a_o`
//!   (joint positions around the reference; [`Centre::ReferencePosition`]);
//! * (3.34), ERRATA ch. 3: `k̄_z = a_u e^{−t} + a_o`, `k̲_z = −(a_l e^{−t} + a_o)`
//!   (the velocity error `z`; [`Centre::Zero`]);
//! * constant intervals, e.g. the symmetric velocity limit `|q̇| < k_v` of §3.6.1.
//!
//! The relaxation rate is 1/s in the thesis; [`BoundLaw::Relaxed::rate`]
//! generalises it.

use shri_core::Reference;

use crate::BlfError;

/// An interval and its time derivative at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Interval {
    /// `k̲(t)`.
    pub lower: f64,
    /// `k̄(t)`.
    pub upper: f64,
    /// `dk̲/dt`.
    pub d_lower: f64,
    /// `dk̄/dt`.
    pub d_upper: f64,
}

/// The two positive distances of a value's centre to an interval's ends,
/// and their rates (ERRATA ch. 2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Distances {
    /// `k_lo = c − k̲ > 0`, the room below the centre.
    pub k_lo: f64,
    /// `k_hi = k̄ − c > 0`, the room above it.
    pub k_hi: f64,
    /// `dk_lo/dt`.
    pub d_k_lo: f64,
    /// `dk_hi/dt`.
    pub d_k_hi: f64,
}

impl Interval {
    /// The distances from a centre `c` (moving at `ċ`) to the ends.
    pub fn distances(&self, c: f64, c_dot: f64) -> Distances {
        Distances {
            k_lo: c - self.lower,
            k_hi: self.upper - c,
            d_k_lo: c_dot - self.d_lower,
            d_k_hi: self.d_upper - c_dot,
        }
    }

    /// Whether `v` lies strictly inside.
    pub fn contains(&self, v: f64) -> bool {
        self.lower < v && v < self.upper
    }
}

/// Interval laws that a controller reads every step.
pub trait BoundSource {
    /// Number of channels.
    fn n_channels(&self) -> usize;
    /// The intervals at `t` (the reference `r` supplies a moving centre
    /// where the law needs one), into `out` (`n_channels` long). No
    /// allocation.
    fn eval(&self, t: f64, r: &Reference, out: &mut [Interval]);
}

/// One channel's interval law.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(deny_unknown_fields, rename_all = "snake_case")
)]
pub enum BoundLaw {
    /// `k̲ = c + lower`, `k̄ = c + upper` (absolute when the centre is zero).
    Constant {
        /// Lower offset from the centre.
        lower: f64,
        /// Upper offset from the centre.
        upper: f64,
    },
    /// (2.45) / (3.34): `k̄ = c + a_u e^{−λt} + a_o`, `k̲ = c − a_l e^{−λt} − a_o`.
    Relaxed {
        /// `a_u ≥ 0`: initial extra room above.
        a_u: f64,
        /// `a_l ≥ 0`: initial extra room below.
        a_l: f64,
        /// `a_o > 0`: the room left as `t → ∞`.
        a_o: f64,
        /// `λ > 0` (1/s); the thesis uses 1.
        rate: f64,
    },
}

impl BoundLaw {
    /// The (2.45) law whose initial room just covers an initial error `e0`
    /// (the thesis's choice "taken from the initial conditions":
    /// `a_u = max(e0, 0)`, `a_l = max(−e0, 0)`) plus `a_o`, at rate 1/s.
    pub fn relaxed_from_initial_error(e0: f64, a_o: f64) -> Self {
        BoundLaw::Relaxed {
            a_u: e0.max(0.0),
            a_l: (-e0).max(0.0),
            a_o,
            rate: 1.0,
        }
    }

    /// Offsets from the centre and their rates at `t`:
    /// `(lower, upper, d_lower, d_upper)`.
    #[inline]
    pub fn offsets(&self, t: f64) -> (f64, f64, f64, f64) {
        match *self {
            BoundLaw::Constant { lower, upper } => (lower, upper, 0.0, 0.0),
            BoundLaw::Relaxed {
                a_u,
                a_l,
                a_o,
                rate,
            } => {
                let e = shri_core::math::exp(-rate * t);
                (
                    -a_l * e - a_o,
                    a_u * e + a_o,
                    rate * a_l * e,
                    -rate * a_u * e,
                )
            }
        }
    }

    fn validate(&self, channel: usize) -> Result<(), BlfError> {
        let bad = |field: &str, reason: &str| {
            Err(BlfError::Config(shri_core::ConfigError::new(
                format!("bounds[{channel}].{field}"),
                reason,
            )))
        };
        match *self {
            BoundLaw::Constant { lower, upper } => {
                if !(lower.is_finite() && upper.is_finite()) {
                    return bad("lower", "bounds must be finite");
                }
                if lower >= upper {
                    return bad("lower", "lower must be below upper");
                }
            }
            BoundLaw::Relaxed {
                a_u,
                a_l,
                a_o,
                rate,
            } => {
                for (f, v) in [("a_u", a_u), ("a_l", a_l)] {
                    if !(v.is_finite() && v >= 0.0) {
                        return bad(f, "must be finite and ≥ 0");
                    }
                }
                if !(a_o.is_finite() && a_o > 0.0) {
                    return bad("a_o", "must be finite and > 0");
                }
                if !(rate.is_finite() && rate > 0.0) {
                    return bad("rate", "must be finite and > 0");
                }
            }
        }
        Ok(())
    }
}

/// What the offsets of a [`BoundLaw`] are measured from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Centre {
    /// Absolute intervals (offsets from 0): (3.34) on `z`, constant limits.
    Zero,
    /// Around the reference position `x_d(t)` (moving at `ẋ_d`): (2.45).
    ReferencePosition,
}

/// Per-channel interval laws around a common centre.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    laws: Vec<BoundLaw>,
    centre: Centre,
}

impl Bounds {
    /// Validated laws.
    ///
    /// # Errors
    /// [`BlfError::Config`] naming the channel and field: non-finite values,
    /// `lower ≥ upper`, negative `a_u`/`a_l`, non-positive `a_o` or rate.
    pub fn new(laws: Vec<BoundLaw>, centre: Centre) -> Result<Self, BlfError> {
        for (i, l) in laws.iter().enumerate() {
            l.validate(i)?;
        }
        Ok(Self { laws, centre })
    }

    /// The laws.
    pub fn laws(&self) -> &[BoundLaw] {
        &self.laws
    }

    /// The centre.
    pub fn centre(&self) -> Centre {
        self.centre
    }
}

impl BoundSource for Bounds {
    fn n_channels(&self) -> usize {
        self.laws.len()
    }
    fn eval(&self, t: f64, r: &Reference, out: &mut [Interval]) {
        for (i, (law, o)) in self.laws.iter().zip(out.iter_mut()).enumerate() {
            let (c, cd) = match self.centre {
                Centre::Zero => (0.0, 0.0),
                Centre::ReferencePosition => (r.pos[i], r.vel[i]),
            };
            let (lo, hi, dlo, dhi) = law.offsets(t);
            *o = Interval {
                lower: c + lo,
                upper: c + hi,
                d_lower: cd + dlo,
                d_upper: cd + dhi,
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relaxed_law_is_2_45_with_exact_rates() {
        let law = BoundLaw::relaxed_from_initial_error(-1.8, 0.2);
        let b = Bounds::new(vec![law], Centre::ReferencePosition).unwrap();
        let mut r = Reference::new(1);
        let mut out = [Interval::default()];
        let h = 1e-6;
        for &t in &[0.0, 0.5, 3.0] {
            let q = |t: f64| ((2.0 * t).sin() * (-0.2 * t).exp(), 0.0);
            r.pos[0] = q(t).0;
            r.vel[0] = (2.0 * (2.0 * t).cos() - 0.2 * (2.0 * t).sin()) * (-0.2 * t).exp();
            b.eval(t, &r, &mut out);
            let i = out[0];
            // (2.45) with a_u = 0, a_l = 1.8, a_o = 0.2
            assert!((i.upper - (r.pos[0] + 0.2)).abs() < 1e-15);
            assert!((i.lower - (r.pos[0] - 1.8 * (-t).exp() - 0.2)).abs() < 1e-15);
            let d = i.distances(r.pos[0], r.vel[0]);
            assert!((d.k_lo - (1.8 * (-t).exp() + 0.2)).abs() < 1e-15);
            assert!((d.d_k_lo + 1.8 * (-t).exp()).abs() < 1e-15);
            assert_eq!(d.d_k_hi, 0.0);
            // rates against central differences of the offsets
            let (lo_p, hi_p, _, _) = law.offsets(t + h);
            let (lo_m, hi_m, _, _) = law.offsets((t - h).max(0.0));
            let dt = t + h - (t - h).max(0.0);
            let (_, _, dlo, dhi) = law.offsets(t);
            assert!(((lo_p - lo_m) / dt - dlo).abs() < 1e-6);
            assert!(((hi_p - hi_m) / dt - dhi).abs() < 1e-6);
        }
        // t = 0 covers the initial error, strictly
        b.eval(0.0, &Reference::new(1), &mut out);
        assert!(out[0].contains(-1.8));
    }

    #[test]
    fn bad_laws_name_the_channel_and_field() {
        let e = Bounds::new(
            vec![
                BoundLaw::Constant {
                    lower: -1.0,
                    upper: 1.0,
                },
                BoundLaw::Relaxed {
                    a_u: 0.0,
                    a_l: 0.1,
                    a_o: 0.0,
                    rate: 1.0,
                },
            ],
            Centre::Zero,
        )
        .unwrap_err();
        assert!(e.to_string().contains("bounds[1].a_o"), "{e}");
        let e = Bounds::new(
            vec![BoundLaw::Constant {
                lower: 1.0,
                upper: 1.0,
            }],
            Centre::Zero,
        )
        .unwrap_err();
        assert!(e.to_string().contains("bounds[0].lower"), "{e}");
    }
}
