//! Actuator saturation, per channel.

/// How one command channel is limited.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Saturation {
    /// No limit.
    None,
    /// Smooth: `T_max · tanh(u / T_max)` (thesis (3.7) and §2.3): differentiable,
    /// slope 1 at 0, bounded by `±T_max` (reached in floating point only for
    /// `|u| ≳ 19 T_max`).
    Tanh {
        /// `T_max > 0`.
        max: f64,
    },
    /// Hard clamp to `[−max, max]`.
    Clamp {
        /// `max > 0`.
        max: f64,
    },
}

impl Saturation {
    /// The limited value of `u`.
    #[inline]
    pub fn apply(&self, u: f64) -> f64 {
        match *self {
            Saturation::None => u,
            Saturation::Tanh { max } => max * shri_core::math::tanh(u / max),
            Saturation::Clamp { max } => u.clamp(-max, max),
        }
    }

    /// Applies per channel: `limits[i]` to `u[i]`, in place.
    pub fn apply_all(limits: &[Saturation], u: &mut [f64]) {
        for (l, v) in limits.iter().zip(u.iter_mut()) {
            *v = l.apply(*v);
        }
    }

    /// Checks one limit per channel, each valid.
    ///
    /// # Errors
    /// [`crate::SimError::Config`] naming `field` (and the channel).
    pub fn validate_all(
        limits: &[Saturation],
        n: usize,
        field: &str,
    ) -> Result<(), crate::SimError> {
        if limits.len() != n {
            return Err(crate::SimError::Config(shri_core::ConfigError::new(
                field,
                format!("{} limits for {n} channels", limits.len()),
            )));
        }
        if let Some(i) = limits.iter().position(|l| !l.is_valid()) {
            return Err(crate::SimError::Config(shri_core::ConfigError::new(
                format!("{field}[{i}]"),
                "a limit must be positive and finite",
            )));
        }
        Ok(())
    }

    /// Whether the parameters are valid (`max` positive and finite).
    pub fn is_valid(&self) -> bool {
        match *self {
            Saturation::None => true,
            Saturation::Tanh { max } | Saturation::Clamp { max } => max > 0.0 && max.is_finite(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tanh_is_smooth_and_bounded_clamp_is_exact() {
        let s = Saturation::Tanh { max: 2.0 };
        assert!((s.apply(1e-6) - 1e-6).abs() < 1e-15);
        assert!(s.apply(1e6) <= 2.0 && s.apply(1e6) > 1.999_999);
        assert!(s.apply(10.0) < 2.0);
        assert!((s.apply(-3.0) + s.apply(3.0)).abs() < 1e-15);
        let c = Saturation::Clamp { max: 2.0 };
        assert_eq!(c.apply(3.0), 2.0);
        assert_eq!(c.apply(-1.5), -1.5);
        let mut u = [5.0, -5.0, 0.5];
        Saturation::apply_all(&[c, s, Saturation::None], &mut u);
        assert_eq!(u[0], 2.0);
        assert!((u[1] - 2.0 * (-2.5f64).tanh()).abs() < 1e-15);
        assert_eq!(u[2], 0.5);
        assert!(!Saturation::Clamp { max: 0.0 }.is_valid());
    }
}
