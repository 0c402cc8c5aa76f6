//! Baseline controllers.

use shri_core::{ControlError, Controller, Reference, check_finite_output};
use shri_dynamics::{Data, Model, crba, nonlinear_effects};

use crate::motor::MotorParams;

/// Computed-torque PD control on a known model:
///
/// ```text
/// τ = M(q) (q̈_d + K_d ė + K_p e) + C(q, q̇) q̇ + G(q),   e = q_d − q
/// ```
///
/// On the exact model the closed loop is `ë + K_d ė + K_p e = 0` per joint.
/// With motors (plant output `[q; q̇; I]`), the torque becomes the current
/// reference `I* = τ / K_N` and the voltage `u = R I* + K_e q̇ + k_I (I* − I)`
/// (a proportional current loop with feed-forward; `L dI*/dt` neglected).
pub struct ComputedTorquePd {
    model: Model,
    data: Data,
    kp: Vec<f64>,
    kd: Vec<f64>,
    motors: Option<(Vec<MotorParams>, f64)>,
    acc: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
}

impl std::fmt::Debug for ComputedTorquePd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ComputedTorquePd")
            .field("kp", &self.kp)
            .field("kd", &self.kd)
            .finish()
    }
}

impl ComputedTorquePd {
    /// Gains `K_p`, `K_d` per joint (1/s², 1/s).
    ///
    /// # Errors
    /// [`ControlError::Size`] for gain vectors of the wrong length.
    pub fn new(model: Model, kp: Vec<f64>, kd: Vec<f64>) -> Result<Self, ControlError> {
        let n = model.nv();
        for (signal, v) in [("kp", &kp), ("kd", &kd)] {
            if v.len() != n {
                return Err(ControlError::Size {
                    signal,
                    expected: n,
                    actual: v.len(),
                });
            }
        }
        let data = Data::new(&model);
        Ok(Self {
            model,
            data,
            kp,
            kd,
            motors: None,
            acc: vec![0.0; n],
            q: vec![0.0; n],
            qd: vec![0.0; n],
        })
    }

    /// Drive DC motors: output voltages with the current-loop gain `k_i` (Ω).
    ///
    /// # Errors
    /// [`ControlError::Size`] for a wrong number of motors.
    pub fn with_motors(mut self, motors: Vec<MotorParams>, k_i: f64) -> Result<Self, ControlError> {
        if motors.len() != self.model.nv() {
            return Err(ControlError::Size {
                signal: "motors",
                expected: self.model.nv(),
                actual: motors.len(),
            });
        }
        self.motors = Some((motors, k_i));
        Ok(self)
    }
}

impl Controller for ComputedTorquePd {
    fn n_states(&self) -> usize {
        0
    }
    fn n_outputs(&self) -> usize {
        self.model.nv()
    }
    fn output(
        &mut self,
        t: f64,
        _xi: &[f64],
        y: &[f64],
        r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        let n = self.model.nv();
        if let Some(index) = y.iter().position(|v| !v.is_finite()) {
            return Err(ControlError::NonFiniteInput {
                signal: "y",
                index,
                value: y[index],
                t,
            });
        }
        self.q.copy_from_slice(&y[..n]);
        self.qd.copy_from_slice(&y[n..2 * n]);
        for i in 0..n {
            let e = r.pos[i] - self.q[i];
            let ed = r.vel[i] - self.qd[i];
            self.acc[i] = r.acc[i] + self.kd[i] * ed + self.kp[i] * e;
        }
        let dynamics = |e: shri_dynamics::Error| ControlError::Infeasible {
            what: format!("dynamics: {e}"),
            value: f64::NAN,
            bound: f64::NAN,
            t,
        };
        let m = crba(&self.model, &mut self.data, &self.q).map_err(dynamics)?;
        for (i, ui) in u.iter_mut().enumerate().take(n) {
            let mut s = 0.0;
            for j in 0..n {
                s += m[(i, j)] * self.acc[j];
            }
            *ui = s;
        }
        let b =
            nonlinear_effects(&self.model, &mut self.data, &self.q, &self.qd).map_err(dynamics)?;
        for i in 0..n {
            u[i] += b[i];
        }
        if let Some((motors, k_i)) = &self.motors {
            for i in 0..n {
                let m = &motors[i];
                let i_ref = u[i] / m.torque_constant;
                let current = y[2 * n + i];
                u[i] = m.resistance * i_ref + m.back_emf * self.qd[i] + k_i * (i_ref - current);
            }
        }
        check_finite_output(t, u)
    }
    fn derivative(&mut self, _t: f64, _xi: &[f64], _y: &[f64], _r: &Reference, _dxi: &mut [f64]) {}
}

/// Commands zero on every channel: the plant runs passively (free motion,
/// or driven only by disturbances and interaction forces).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Passive {
    /// Number of commands.
    pub n_outputs: usize,
}

impl Controller for Passive {
    fn n_states(&self) -> usize {
        0
    }
    fn n_outputs(&self) -> usize {
        self.n_outputs
    }
    fn output(
        &mut self,
        _t: f64,
        _xi: &[f64],
        _y: &[f64],
        _r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        u.fill(0.0);
        Ok(())
    }
    fn derivative(&mut self, _t: f64, _xi: &[f64], _y: &[f64], _r: &Reference, _dxi: &mut [f64]) {}
}

/// A controller without state from a closure `(t, y, r, u) -> Result`: for
/// quick experiments and tests (open-loop voltages, a task-space PD, …).
pub struct FnController<F> {
    n_outputs: usize,
    law: F,
}

impl<F> FnController<F>
where
    F: FnMut(f64, &[f64], &Reference, &mut [f64]) -> Result<(), ControlError>,
{
    /// `law` writes `n_outputs` commands.
    pub fn new(n_outputs: usize, law: F) -> Self {
        Self { n_outputs, law }
    }
}

impl<F> std::fmt::Debug for FnController<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FnController")
            .field("n_outputs", &self.n_outputs)
            .finish()
    }
}

impl<F> Controller for FnController<F>
where
    F: FnMut(f64, &[f64], &Reference, &mut [f64]) -> Result<(), ControlError>,
{
    fn n_states(&self) -> usize {
        0
    }
    fn n_outputs(&self) -> usize {
        self.n_outputs
    }
    fn output(
        &mut self,
        t: f64,
        _xi: &[f64],
        y: &[f64],
        r: &Reference,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        (self.law)(t, y, r, u)
    }
    fn derivative(&mut self, _t: f64, _xi: &[f64], _y: &[f64], _r: &Reference, _dxi: &mut [f64]) {}
}
