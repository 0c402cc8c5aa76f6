//! A rigid arm driven by armature-controlled DC motors (thesis (2.2)–(2.4)).
//!
//! Per joint, with the armature current `I` as the third state block:
//!
//! ```text
//! M(q) q̈ + C q̇ + G + d_r + f = τ = K_N I
//! L İ + R I + K_e q̇ + d_a(t) = U(u)
//! ```
//!
//! `x = [q; q̇; I]`, `u` = voltage (V), `y = [q; q̇; I]`; `U` is the voltage
//! limiter ([`Saturation`]). Units: L in H, R in Ω, K_e in V·s/rad, K_N in
//! N·m/A (ERRATA ch. 2: the thesis's τ_d, T_d, τ_M are currents).

use shri_core::Plant;

use crate::arm::RigidArm;
use crate::error::SimError;
use crate::saturation::Saturation;

/// Motor constants of one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorParams {
    /// Armature inductance L (H), `> 0`.
    pub inductance: f64,
    /// Armature resistance R (Ω), `> 0`.
    pub resistance: f64,
    /// Back-EMF constant K_e (V·s/rad or V·s/m), `≥ 0`.
    pub back_emf: f64,
    /// Torque constant K_N (N·m/A or N/A), `> 0`.
    pub torque_constant: f64,
}

impl MotorParams {
    /// The DC motors of thesis §2.4: R = 1.6 Ω, L = 0.0048 H,
    /// K_e = 0.19 V·s/rad, K_N = 30 N·m/A.
    pub const THESIS_2_4: MotorParams = MotorParams {
        inductance: 0.0048,
        resistance: 1.6,
        back_emf: 0.19,
        torque_constant: 30.0,
    };
}

/// A time signal `d(t, out)` (e.g. the voltage disturbance `d_a`).
pub type TimeSignal = Box<dyn Fn(f64, &mut [f64]) + Send + Sync>;

/// The arm with its motors.
pub struct MotorArm {
    arm: RigidArm,
    motors: Vec<MotorParams>,
    limiter: Vec<Saturation>,
    voltage_disturbance: Option<TimeSignal>,
    tau: Vec<f64>,
    volt: Vec<f64>,
    da: Vec<f64>,
}

impl std::fmt::Debug for MotorArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MotorArm")
            .field("arm", &self.arm)
            .field("motors", &self.motors)
            .finish()
    }
}

impl MotorArm {
    /// `arm` driven by `motors[i]` on joint `i`, voltages limited by `limiter[i]`.
    ///
    /// # Errors
    /// [`SimError::Config`] naming the joint and constant for a wrong count,
    /// a non-positive L, R or K_N, a negative K_e, or an invalid limiter.
    pub fn new(
        arm: RigidArm,
        motors: Vec<MotorParams>,
        limiter: Vec<Saturation>,
    ) -> Result<Self, SimError> {
        let n = arm.model().nv();
        let cfg = |field: String, reason: String| {
            SimError::Config(shri_core::ConfigError::new(field, reason))
        };
        if motors.len() != n || limiter.len() != n {
            return Err(cfg(
                "motors".into(),
                format!(
                    "{} motors and {} limiters for {n} joints",
                    motors.len(),
                    limiter.len()
                ),
            ));
        }
        for (i, m) in motors.iter().enumerate() {
            for (name, v, strict) in [
                ("inductance", m.inductance, true),
                ("resistance", m.resistance, true),
                ("back_emf", m.back_emf, false),
                ("torque_constant", m.torque_constant, true),
            ] {
                let ok = v.is_finite() && if strict { v > 0.0 } else { v >= 0.0 };
                if !ok {
                    return Err(cfg(
                        format!("motors[{i}].{name}"),
                        format!(
                            "{v} must be {}",
                            if strict { "positive" } else { "non-negative" }
                        ),
                    ));
                }
            }
            if !limiter[i].is_valid() {
                return Err(cfg(
                    format!("limiter[{i}]"),
                    format!("{:?}: the limit must be positive", limiter[i]),
                ));
            }
        }
        Ok(Self {
            arm,
            motors,
            limiter,
            voltage_disturbance: None,
            tau: vec![0.0; n],
            volt: vec![0.0; n],
            da: vec![0.0; n],
        })
    }

    /// Adds the voltage disturbance `d_a(t)` (V).
    pub fn with_voltage_disturbance(mut self, d: TimeSignal) -> Self {
        self.voltage_disturbance = Some(d);
        self
    }

    /// The rigid arm.
    pub fn arm(&self) -> &RigidArm {
        &self.arm
    }

    /// The motor constants.
    pub fn motors(&self) -> &[MotorParams] {
        &self.motors
    }
}

impl Plant for MotorArm {
    fn n_states(&self) -> usize {
        3 * self.motors.len()
    }
    fn n_inputs(&self) -> usize {
        self.motors.len()
    }
    fn n_outputs(&self) -> usize {
        3 * self.motors.len()
    }
    fn derivative(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let n = self.motors.len();
        let (q, rest) = x.split_at(n);
        let (qd, current) = rest.split_at(n);
        let (dq, drest) = dx.split_at_mut(n);
        let (dqd, dcur) = drest.split_at_mut(n);
        for i in 0..n {
            self.tau[i] = self.motors[i].torque_constant * current[i];
        }
        dq.copy_from_slice(qd);
        self.arm.accelerations(t, q, qd, &self.tau, dqd);
        self.volt.copy_from_slice(u);
        Saturation::apply_all(&self.limiter, &mut self.volt);
        if let Some(d) = &self.voltage_disturbance {
            d(t, &mut self.da);
        }
        for i in 0..n {
            let m = &self.motors[i];
            let da = if self.voltage_disturbance.is_some() {
                self.da[i]
            } else {
                0.0
            };
            dcur[i] =
                (self.volt[i] - m.resistance * current[i] - m.back_emf * qd[i] - da) / m.inductance;
        }
    }
    fn output(&mut self, _t: f64, x: &[f64], y: &mut [f64]) {
        y.copy_from_slice(x);
    }
}
