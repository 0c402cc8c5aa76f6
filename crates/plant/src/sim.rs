//! The closed loop: plant + controller + reference over a duration, in
//! continuous time (plant and controller states integrated together, as the
//! thesis's simulations) or sampled (controller at its own period with
//! zero-order hold, as on hardware and across the network).
//!
//! Sampled mode, period `T`, at `t_k = kT`: `y_k = h(t_k, x) (+ noise)`,
//! `u_k = g(t_k, ξ_k, y_k, r(t_k))` held over `[t_k, t_k + T)`, the plant
//! integrated by RK4 with `substeps` steps, and the controller state advanced
//! by forward Euler `ξ_{k+1} = ξ_k + T φ(t_k, ξ_k, y_k, r(t_k))` (what a
//! digital implementation does).
//!
//! Every buffer, the trace included, is allocated by [`Simulation::new`];
//! [`Simulation::run`] allocates nothing.

use shri_core::rng::SplitMix64;
use shri_core::{Controller, Plant, Reference, ReferenceSource};

use crate::error::{SimError, check_finite};
use crate::integrate::{DormandPrince54, DormandPrinceConfig, Rk4};
use crate::trace::Trace;

/// How continuous-time runs are integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Fixed-step RK4 with step `h` (s).
    Rk4 {
        /// Step (s).
        h: f64,
    },
    /// Adaptive Dormand–Prince 5(4).
    DormandPrince(DormandPrinceConfig),
}

/// Continuous or sampled execution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// Plant and controller states integrated together; a trace row every
    /// `output_period` seconds.
    Continuous {
        /// The integrator.
        integrator: Integrator,
        /// Time between trace rows (s).
        output_period: f64,
    },
    /// The controller every `period` seconds with zero-order hold; the plant
    /// by RK4 with `substeps` steps per period; a trace row every period.
    Sampled {
        /// Controller period (s).
        period: f64,
        /// RK4 steps per period, `≥ 1`.
        substeps: usize,
    },
}

/// Seeded Gaussian measurement noise on the outputs (sampled mode only).
#[derive(Debug, Clone, PartialEq)]
pub struct Noise {
    /// Standard deviation per output channel (output units).
    pub sigma: Vec<f64>,
    /// Seed of the generator.
    pub seed: u64,
}

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Duration (s), `> 0`.
    pub duration: f64,
    /// Execution mode.
    pub mode: Mode,
    /// Initial plant state.
    pub x0: Vec<f64>,
    /// Initial controller state.
    pub xi0: Vec<f64>,
    /// Measurement noise (sampled mode).
    pub noise: Option<Noise>,
    /// Trace names and units of the plant states (default `x[i]`, unit `-`).
    pub state_names: Option<Vec<(String, String)>>,
    /// Trace names and units of the commands (default `u[i]`, unit `-`).
    pub input_names: Option<Vec<(String, String)>>,
}

/// A run's counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RunStats {
    /// Controller output evaluations.
    pub controller_calls: usize,
    /// Trace rows written.
    pub rows: usize,
}

/// The closed loop.
pub struct Simulation<P: Plant, C: Controller, R: ReferenceSource> {
    /// The plant.
    pub plant: P,
    /// The controller.
    pub controller: C,
    /// The reference.
    pub reference: R,
    cfg: SimConfig,
    nx: usize,
    z: Vec<f64>,
    /// A state between integrator steps, for a row.
    z_row: Vec<f64>,
    /// A plant state between integrator steps, for the monitor.
    z_mon: Vec<f64>,
    y: Vec<f64>,
    u: Vec<f64>,
    dxi: Vec<f64>,
    row: Vec<f64>,
    r: Reference,
    rk_plant: Rk4,
    rk_all: Rk4,
    dp: Option<DormandPrince54>,
    rng: SplitMix64,
    trace: Trace,
    probe: Option<(usize, Probe)>,
    monitor: Option<Monitor>,
    /// The probe's columns would have made the trace too large.
    oversize: Option<SimError>,
}

/// A Dormand–Prince step is shown to the [`Monitor`] at this many evenly
/// spaced times (its end and the interior ones): a smooth maximum between
/// steps of length `h` is then missed by `O((h/8)²)`, not `O((h/2)²)`.
pub const MONITOR_POINTS: usize = 4;

/// Extra trace columns computed at every recorded row from
/// `(t, x, ξ, u, r)` into the columns' slice (e.g. an adaptive controller's
/// weight norms, or the constraint bounds for a plot). Must not allocate.
pub type Probe = Box<dyn FnMut(f64, &[f64], &[f64], &[f64], &Reference, &mut [f64]) + Send>;

/// Called with `(t, x)` at the start of a run and after **every integrator
/// step of the plant**: each RK4 substep in sampled mode, each step of
/// continuous RK4, each accepted Dormand–Prince step — and, for
/// Dormand–Prince, at [`MONITOR_POINTS`]` − 1` evenly spaced times inside
/// each step as well, from its continuous extension (in time order). The trace holds a row
/// per sample (or output period); a constraint crossed and left again
/// between two rows shows only here. Must not allocate.
pub type Monitor = Box<dyn FnMut(f64, &[f64]) + Send>;

impl<P: Plant, C: Controller, R: ReferenceSource> std::fmt::Debug for Simulation<P, C, R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("config", &self.cfg)
            .finish()
    }
}

fn cfg_err(field: &str, reason: String) -> SimError {
    SimError::Config(shri_core::ConfigError::new(field, reason))
}

/// The most values (rows × columns) a run's trace may hold: 800 MB. A file
/// asking for more (a long duration at a fine output period) is refused
/// before anything is allocated, naming the fields to change.
pub const MAX_TRACE_VALUES: usize = 100_000_000;

fn check_trace_size(rows: usize, columns: usize) -> Result<(), SimError> {
    let values = rows.saturating_mul(columns);
    if values > MAX_TRACE_VALUES {
        return Err(SimError::Config(shri_core::ConfigError::new(
            "duration",
            format!(
                "the trace would hold {rows} rows × {columns} columns, more than {MAX_TRACE_VALUES} values: shorten the run or raise output_period (or period)"
            ),
        )));
    }
    Ok(())
}

fn positive(field: &str, v: f64) -> Result<(), SimError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(cfg_err(field, format!("{v} must be positive and finite")))
    }
}

impl<P: Plant, C: Controller, R: ReferenceSource> Simulation<P, C, R> {
    /// Checks the configuration and allocates every buffer.
    ///
    /// # Errors
    /// [`SimError::Config`] naming the field: sizes that do not match the
    /// plant, controller or reference; non-positive durations, periods or
    /// steps; zero substeps; non-finite initial states or noise levels.
    pub fn new(plant: P, controller: C, reference: R, cfg: SimConfig) -> Result<Self, SimError> {
        let (nx, nu, ny, nxi) = (
            plant.n_states(),
            plant.n_inputs(),
            plant.n_outputs(),
            controller.n_states(),
        );
        positive("duration", cfg.duration)?;
        if cfg.x0.len() != nx {
            return Err(cfg_err(
                "x0",
                format!("has {} entries, the plant has {nx} states", cfg.x0.len()),
            ));
        }
        if cfg.xi0.len() != nxi {
            return Err(cfg_err(
                "xi0",
                format!(
                    "has {} entries, the controller has {nxi} states",
                    cfg.xi0.len()
                ),
            ));
        }
        if controller.n_outputs() != nu {
            return Err(cfg_err(
                "controller",
                format!(
                    "outputs {} commands, the plant takes {nu}",
                    controller.n_outputs()
                ),
            ));
        }
        if let Some(i) = cfg.x0.iter().position(|v| !v.is_finite()) {
            return Err(cfg_err(&format!("x0[{i}]"), "not finite".into()));
        }
        if let Some(i) = cfg.xi0.iter().position(|v| !v.is_finite()) {
            return Err(cfg_err(&format!("xi0[{i}]"), "not finite".into()));
        }
        let (rows, dp) = match cfg.mode {
            Mode::Continuous {
                integrator,
                output_period,
            } => {
                positive("output_period", output_period)?;
                let dp = match integrator {
                    Integrator::Rk4 { h } => {
                        positive("h", h)?;
                        None
                    }
                    Integrator::DormandPrince(c) => Some(DormandPrince54::new(nx + nxi, c)?),
                };
                ((cfg.duration / output_period).ceil() as usize + 2, dp)
            }
            Mode::Sampled { period, substeps } => {
                positive("period", period)?;
                if substeps == 0 {
                    return Err(cfg_err("substeps", "must be at least 1".into()));
                }
                ((cfg.duration / period).ceil() as usize + 2, None)
            }
        };
        if let Some(noise) = &cfg.noise {
            if matches!(cfg.mode, Mode::Continuous { .. }) {
                return Err(cfg_err(
                    "noise",
                    "measurement noise needs the sampled mode".into(),
                ));
            }
            if noise.sigma.len() != ny {
                return Err(cfg_err(
                    "noise.sigma",
                    format!(
                        "has {} entries, the plant has {ny} outputs",
                        noise.sigma.len()
                    ),
                ));
            }
            if let Some(i) = noise
                .sigma
                .iter()
                .position(|s| !(s.is_finite() && *s >= 0.0))
            {
                return Err(cfg_err(
                    &format!("noise.sigma[{i}]"),
                    "must be finite and non-negative".into(),
                ));
            }
        }
        let nr = reference.n_channels();
        let names = |given: &Option<Vec<(String, String)>>,
                     n: usize,
                     prefix: &str,
                     field: &str|
         -> Result<Vec<(String, String)>, SimError> {
            match given {
                Some(v) if v.len() == n => Ok(v.clone()),
                Some(v) => Err(cfg_err(field, format!("{} names for {n} signals", v.len()))),
                None => Ok((0..n)
                    .map(|i| (format!("{prefix}[{i}]"), "-".into()))
                    .collect()),
            }
        };
        let mut columns = vec![("t".to_string(), "s".to_string())];
        columns.extend(names(&cfg.state_names, nx, "x", "state_names")?);
        columns.extend(names(&cfg.input_names, nu, "u", "input_names")?);
        columns.extend((0..nr).map(|i| (format!("r[{i}]"), "-".to_string())));
        let n_cols = columns.len();
        check_trace_size(rows, n_cols)?;
        let seed = cfg.noise.as_ref().map(|n| n.seed).unwrap_or(0);
        Ok(Self {
            plant,
            controller,
            reference,
            nx,
            z: vec![0.0; nx + nxi],
            z_row: vec![0.0; nx + nxi],
            z_mon: vec![0.0; nx],
            y: vec![0.0; ny],
            u: vec![0.0; nu],
            dxi: vec![0.0; nxi],
            row: vec![0.0; n_cols],
            r: Reference::new(nr),
            rk_plant: Rk4::new(nx),
            rk_all: Rk4::new(nx + nxi),
            dp,
            rng: SplitMix64::new(seed),
            trace: Trace::new(columns, rows),
            probe: None,
            monitor: None,
            oversize: None,
            cfg,
        })
    }

    /// The trace of the last run.
    pub fn trace(&self) -> &Trace {
        &self.trace
    }

    /// The plant (e.g. to ask a plant why its derivative became non-finite).
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The controller (e.g. its adaptive parameters after a run).
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// Plant state at the end of the last run.
    pub fn final_state(&self) -> &[f64] {
        &self.z[..self.nx]
    }

    /// Controller state at the end of the last run.
    pub fn final_controller_state(&self) -> &[f64] {
        &self.z[self.nx..]
    }

    /// Appends `columns` to every trace row, filled by `probe`.
    pub fn with_probe(mut self, columns: Vec<(String, String)>, probe: Probe) -> Self {
        let extra = columns.len();
        let mut all: Vec<(String, String)> = self
            .trace
            .names()
            .iter()
            .cloned()
            .zip(self.trace.units().iter().cloned())
            .collect();
        all.extend(columns);
        let rows = self.trace.capacity_rows();
        if let Err(e) = check_trace_size(rows, all.len()) {
            // the probe's columns would make the trace too large: keep the run
            // as it was (its own size was accepted) and say so at `run`
            self.oversize = Some(e);
            return self;
        }
        self.row = vec![0.0; all.len()];
        self.trace = Trace::new(all, rows);
        self.probe = Some((extra, probe));
        self
    }

    /// Calls `monitor` with the plant state after every integrator step
    /// (see [`Monitor`]).
    pub fn with_monitor(mut self, monitor: Monitor) -> Self {
        self.monitor = Some(monitor);
        self
    }

    fn record(&mut self, t: f64) {
        let (nx, nu, nr) = (self.nx, self.u.len(), self.r.len());
        self.row[0] = t;
        self.row[1..1 + nx].copy_from_slice(&self.z[..nx]);
        self.row[1 + nx..1 + nx + nu].copy_from_slice(&self.u);
        let base = 1 + nx + nu + nr;
        self.row[1 + nx + nu..base].copy_from_slice(&self.r.pos);
        if let Some((_, probe)) = &mut self.probe {
            let (x, xi) = self.z.split_at(nx);
            probe(t, x, xi, &self.u, &self.r, &mut self.row[base..]);
        }
        self.trace.push_row(&self.row);
    }

    /// Runs from the initial state for the configured duration, recording the
    /// trace; allocates nothing.
    ///
    /// # Errors
    /// [`SimError::Control`] when the controller refuses (with the time),
    /// [`SimError::NonFinite`] naming the signal, [`SimError::StepTooSmall`];
    /// [`SimError::Config`] when a probe's columns made the trace larger than
    /// [`MAX_TRACE_VALUES`].
    pub fn run(&mut self) -> Result<RunStats, SimError> {
        if let Some(e) = &self.oversize {
            return Err(e.clone());
        }
        self.trace.clear();
        self.rng = SplitMix64::new(self.cfg.noise.as_ref().map(|n| n.seed).unwrap_or(0));
        let nx = self.nx;
        self.z[..nx].copy_from_slice(&self.cfg.x0);
        self.z[nx..].copy_from_slice(&self.cfg.xi0);
        if let Some(m) = &mut self.monitor {
            m(0.0, &self.z[..nx]);
        }
        let mut stats = RunStats::default();
        match self.cfg.mode {
            Mode::Sampled { period, substeps } => self.run_sampled(period, substeps, &mut stats)?,
            Mode::Continuous {
                integrator,
                output_period,
            } => self.run_continuous(integrator, output_period, &mut stats)?,
        }
        stats.rows = self.trace.n_rows();
        Ok(stats)
    }

    /// The command at `t` for the current state (y, r and u buffers filled).
    fn command(&mut self, t: f64, noisy: bool) -> Result<(), SimError> {
        let nx = self.nx;
        self.plant.output(t, &self.z[..nx], &mut self.y);
        if let (true, Some(noise)) = (noisy, &self.cfg.noise) {
            for (y, s) in self.y.iter_mut().zip(&noise.sigma) {
                *y += s * self.rng.normal();
            }
        }
        check_finite("y", t, &self.y)?;
        self.reference.eval(t, &mut self.r);
        self.controller
            .output(t, &self.z[nx..], &self.y, &self.r, &mut self.u)
            .map_err(|source| SimError::Control { t, source })?;
        check_finite("u", t, &self.u)
    }

    fn run_sampled(
        &mut self,
        period: f64,
        substeps: usize,
        stats: &mut RunStats,
    ) -> Result<(), SimError> {
        let nx = self.nx;
        let n_periods = (self.cfg.duration / period - 1e-9).ceil().max(1.0) as usize;
        let h = period / substeps as f64;
        for k in 0..n_periods {
            let t = k as f64 * period;
            self.command(t, true)?;
            stats.controller_calls += 1;
            self.record(t);
            // controller state: forward Euler over the period
            self.controller
                .derivative(t, &self.z[nx..], &self.y, &self.r, &mut self.dxi);
            check_finite("dxi", t, &self.dxi)?;
            for (xi, d) in self.z[nx..].iter_mut().zip(&self.dxi) {
                *xi += period * d;
            }
            check_finite("xi", t + period, &self.z[nx..])?;
            // plant: RK4 substeps with u held
            let (plant, u) = (&mut self.plant, &self.u);
            let mut f = |tt: f64, x: &[f64], dx: &mut [f64]| -> Result<(), SimError> {
                plant.derivative(tt, x, u, dx);
                Ok(())
            };
            for s in 0..substeps {
                self.rk_plant
                    .step(&mut f, t + s as f64 * h, h, &mut self.z[..nx])?;
                if let Some(m) = &mut self.monitor {
                    m(t + (s + 1) as f64 * h, &self.z[..nx]);
                }
            }
        }
        let t_end = n_periods as f64 * period;
        self.command(t_end, false)?;
        self.record(t_end);
        Ok(())
    }

    /// The closed loop's right-hand side over `z = (x, ξ)`, counting
    /// controller calls into `calls`, beside the state, the monitor and the
    /// monitor's buffer.
    #[allow(clippy::type_complexity)]
    fn split<'a>(
        &'a mut self,
        calls: &'a mut usize,
    ) -> (
        impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), SimError> + 'a,
        &'a mut [f64],
        &'a mut Option<Monitor>,
        &'a mut [f64],
    ) {
        let nx = self.nx;
        let Self {
            plant,
            controller,
            reference,
            y,
            u,
            r,
            dxi,
            z,
            monitor,
            z_mon,
            ..
        } = self;
        let f = move |t: f64, z: &[f64], dz: &mut [f64]| -> Result<(), SimError> {
            let (x, xi) = z.split_at(nx);
            let (dx, dxi_out) = dz.split_at_mut(nx);
            plant.output(t, x, y);
            check_finite("y", t, y)?;
            reference.eval(t, r);
            controller
                .output(t, xi, y, r, u)
                .map_err(|source| SimError::Control { t, source })?;
            *calls += 1;
            check_finite("u", t, u)?;
            plant.derivative(t, x, u, dx);
            controller.derivative(t, xi, y, r, dxi);
            dxi_out.copy_from_slice(dxi);
            Ok(())
        };
        (f, z, monitor, z_mon)
    }

    /// Records the row at `t` of the state in `z_row` (a state between
    /// integrator steps).
    fn record_between(&mut self, t: f64) -> Result<(), SimError> {
        std::mem::swap(&mut self.z, &mut self.z_row);
        let res = self.command(t, false);
        if res.is_ok() {
            self.record(t);
        }
        std::mem::swap(&mut self.z, &mut self.z_row);
        res
    }

    fn run_continuous(
        &mut self,
        integrator: Integrator,
        output_period: f64,
        stats: &mut RunStats,
    ) -> Result<(), SimError> {
        let nx = self.nx;
        let duration = self.cfg.duration;
        let n_out = (duration / output_period - 1e-9).ceil().max(1.0) as usize;
        let row_time = |k: usize| (k as f64 * output_period).min(duration);
        self.command(0.0, false)?;
        self.record(0.0);
        match integrator {
            Integrator::Rk4 { h } => {
                for k in 0..n_out {
                    let (t0, t1) = (row_time(k), row_time(k + 1));
                    let steps = ((t1 - t0) / h - 1e-9).ceil().max(1.0) as usize;
                    let hh = (t1 - t0) / steps as f64;
                    let mut rk = std::mem::replace(&mut self.rk_all, Rk4::new(0));
                    let res = (|| -> Result<(), SimError> {
                        let (mut f, z, monitor, _) = self.split(&mut stats.controller_calls);
                        for s in 0..steps {
                            rk.step(&mut f, t0 + s as f64 * hh, hh, z)?;
                            if let Some(m) = monitor {
                                m(t0 + (s + 1) as f64 * hh, &z[..nx]);
                            }
                        }
                        Ok(())
                    })();
                    self.rk_all = rk;
                    res?;
                    self.command(t1, false)?;
                    self.record(t1);
                }
                Ok(())
            }
            Integrator::DormandPrince(_) => {
                // One integration over the whole run; the rows between steps
                // come from the continuous extension, so the step size is the
                // error control's alone (no step shortened to land on a row).
                let Some(mut dp) = self.dp.take() else {
                    return Ok(());
                };
                let res = self.run_dormand_prince(&mut dp, n_out, &row_time, stats);
                self.dp = Some(dp);
                res
            }
        }
    }

    fn run_dormand_prince(
        &mut self,
        dp: &mut DormandPrince54,
        n_out: usize,
        row_time: &dyn Fn(usize) -> f64,
        stats: &mut RunStats,
    ) -> Result<(), SimError> {
        let nx = self.nx;
        let duration = self.cfg.duration;
        {
            let (mut f, z, _, _) = self.split(&mut stats.controller_calls);
            dp.start(&mut f, 0.0, z)?;
        }
        let (mut t, mut k) = (0.0, 1);
        while k <= n_out {
            t = {
                let (mut f, z, monitor, z_mon) = self.split(&mut stats.controller_calls);
                let t_new = dp.step(&mut f, t, duration, z)?;
                if let Some(m) = monitor {
                    // the plant between the step's ends too, from the
                    // continuous extension: a maximum between steps is
                    // found to O(h²/64) instead of O(h²/4)
                    for j in 1..MONITOR_POINTS {
                        let tj = t + (t_new - t) * j as f64 / MONITOR_POINTS as f64;
                        dp.dense(tj, z, z_mon);
                        m(tj, z_mon);
                    }
                    m(t_new, &z[..nx]);
                }
                t_new
            };
            while k <= n_out && (row_time(k) <= t || t >= duration) {
                let tr = row_time(k);
                if tr < t {
                    dp.dense(tr, &self.z, &mut self.z_row);
                    self.record_between(tr)?;
                } else {
                    self.command(tr, false)?;
                    self.record(tr);
                }
                k += 1;
            }
        }
        Ok(())
    }
}
