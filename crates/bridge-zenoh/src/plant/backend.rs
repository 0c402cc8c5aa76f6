//! What the plant node drives: a [`Backend`], either a [`Simulated`]
//! [`shri_core::Plant`] (RK4 under a zero-order hold) or [`Real`]
//! [`Hardware`].

use shri_core::Plant;

use crate::error::{Error, HardwareError};

/// Real hardware: read the measurement, write the command.
pub trait Hardware {
    /// Number of measured outputs `y`.
    fn n_outputs(&self) -> usize;
    /// Number of inputs `u`.
    fn n_inputs(&self) -> usize;
    /// Reads the current measurement into `y`.
    ///
    /// # Errors
    /// A sensor or bus failure.
    fn read(&mut self, y: &mut [f64]) -> Result<(), HardwareError>;
    /// Writes the command `u` to the actuators.
    ///
    /// # Errors
    /// An actuator or bus failure.
    fn write(&mut self, u: &[f64]) -> Result<(), HardwareError>;
}

/// What the plant node drives: a simulated plant ([`Simulated`]) or
/// hardware ([`Real`]).
pub trait Backend {
    /// Number of measured outputs `y`.
    fn n_outputs(&self) -> usize;
    /// Number of inputs `u`.
    fn n_inputs(&self) -> usize;
    /// Entries of the telemetry published beside `y` (a simulated plant's
    /// full state; 0 for hardware).
    fn n_telemetry(&self) -> usize;
    /// Whether time is simulated (lockstep needs it).
    fn simulated(&self) -> bool;
    /// The measurement at plant time `t` into `y` and the telemetry.
    ///
    /// # Errors
    /// A hardware failure.
    fn sample(&mut self, t: f64, y: &mut [f64], telemetry: &mut [f64]) -> Result<(), Error>;
    /// Applies `u` from plant time `t` for `dt` seconds: a simulated plant
    /// integrates, hardware writes `u` (its time passes by itself).
    ///
    /// # Errors
    /// A non-finite simulated state, a hardware failure.
    fn hold(&mut self, t: f64, dt: f64, u: &[f64]) -> Result<(), Error>;
}

/// A simulated [`Plant`] with its state, integrated by RK4.
#[derive(Debug, Clone)]
pub struct Simulated<P: Plant> {
    plant: P,
    x: Vec<f64>,
    substeps: usize,
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
}

impl<P: Plant> Simulated<P> {
    /// `plant` from state `x0`, with `substeps` RK4 steps per hold.
    ///
    /// # Errors
    /// [`Error::Size`] for an `x0` of the wrong length, [`Error::Config`]
    /// for zero substeps or a non-finite `x0`.
    pub fn new(plant: P, x0: Vec<f64>, substeps: usize) -> Result<Self, Error> {
        let n = plant.n_states();
        if x0.len() != n {
            return Err(Error::Size {
                what: "x0",
                expected: n,
                found: x0.len(),
            });
        }
        if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
            return Err(Error::Config(shri_core::ConfigError::new(
                format!("x0[{i}]"),
                "not finite",
            )));
        }
        if substeps == 0 {
            return Err(Error::Config(shri_core::ConfigError::new(
                "substeps",
                "must be at least 1",
            )));
        }
        Ok(Self {
            plant,
            x: x0,
            substeps,
            k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            tmp: vec![0.0; n],
        })
    }

    /// The current state.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    fn check(what: &'static str, t: f64, v: &[f64]) -> Result<(), Error> {
        match v.iter().position(|x| !x.is_finite()) {
            Some(index) => Err(Error::PlantNonFinite { what, index, t }),
            None => Ok(()),
        }
    }

    /// One classical RK4 step, with exactly the operations of
    /// `shri_plant::Rk4::step` (so a lockstep run is bit-identical).
    #[allow(clippy::needless_range_loop)] // indexed as in shri_plant::Rk4, on purpose
    fn rk4(&mut self, t: f64, h: f64, u: &[f64]) -> Result<(), Error> {
        let n = self.x.len();
        let [k1, k2, k3, k4] = &mut self.k;
        self.plant.derivative(t, &self.x, u, k1);
        Self::check("dx", t, k1)?;
        for i in 0..n {
            self.tmp[i] = self.x[i] + 0.5 * h * k1[i];
        }
        self.plant.derivative(t + 0.5 * h, &self.tmp, u, k2);
        Self::check("dx", t + 0.5 * h, k2)?;
        for i in 0..n {
            self.tmp[i] = self.x[i] + 0.5 * h * k2[i];
        }
        self.plant.derivative(t + 0.5 * h, &self.tmp, u, k3);
        Self::check("dx", t + 0.5 * h, k3)?;
        for i in 0..n {
            self.tmp[i] = self.x[i] + h * k3[i];
        }
        self.plant.derivative(t + h, &self.tmp, u, k4);
        Self::check("dx", t + h, k4)?;
        for i in 0..n {
            self.x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        Self::check("x", t + h, &self.x)
    }
}

impl<P: Plant> Backend for Simulated<P> {
    fn n_outputs(&self) -> usize {
        self.plant.n_outputs()
    }
    fn n_inputs(&self) -> usize {
        self.plant.n_inputs()
    }
    fn n_telemetry(&self) -> usize {
        self.x.len()
    }
    fn simulated(&self) -> bool {
        true
    }
    fn sample(&mut self, t: f64, y: &mut [f64], telemetry: &mut [f64]) -> Result<(), Error> {
        self.plant.output(t, &self.x, y);
        telemetry.copy_from_slice(&self.x);
        Self::check("y", t, y)
    }
    fn hold(&mut self, t: f64, dt: f64, u: &[f64]) -> Result<(), Error> {
        if dt <= 0.0 {
            return Ok(());
        }
        let h = dt / self.substeps as f64;
        for s in 0..self.substeps {
            self.rk4(t + s as f64 * h, h, u)?;
        }
        Ok(())
    }
}

/// Hardware as a [`Backend`].
#[derive(Debug, Clone)]
pub struct Real<H: Hardware>(pub H);

impl<H: Hardware> Backend for Real<H> {
    fn n_outputs(&self) -> usize {
        self.0.n_outputs()
    }
    fn n_inputs(&self) -> usize {
        self.0.n_inputs()
    }
    fn n_telemetry(&self) -> usize {
        0
    }
    fn simulated(&self) -> bool {
        false
    }
    fn sample(&mut self, _t: f64, y: &mut [f64], _telemetry: &mut [f64]) -> Result<(), Error> {
        Ok(self.0.read(y)?)
    }
    fn hold(&mut self, _t: f64, _dt: f64, u: &[f64]) -> Result<(), Error> {
        Ok(self.0.write(u)?)
    }
}
