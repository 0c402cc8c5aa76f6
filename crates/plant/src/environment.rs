//! The environment of chapter 5, (5.4): a time-varying mass–damper–spring in
//! task coordinates,
//!
//! ```text
//! M_e(t) ẍ + C_e(t) ẋ + G_e(t) x = −f_e
//! ```
//!
//! with `f_e` the interaction force of (5.3) (the force on the robot; the
//! environment feels `−f_e`). Each matrix entry is an [`Analytic`] expression
//! of time (constant plus sin/cos/exp terms), row-major, so (5.33) is written
//! exactly.
//!
//! Two uses:
//! * as a [`Plant`] with state `X = [x, ẋ]` and input `U = f_e`: the
//!   state-space form (5.24), **with the ERRATA correction** (the printed `A`
//!   has its lower blocks swapped):
//!   `A = [[0, I], [−M_e⁻¹G_e, −M_e⁻¹C_e]]`, `B = [0; −M_e⁻¹]`
//!   ([`Environment::state_space`] fills them for a Riccati planner);
//! * as a massless contact on an arm's end effector
//!   ([`Environment::into_contact_wrench`]), when `M_e ≡ 0`. An environment
//!   with inertia cannot be attached to an arm as a force law: its mass would
//!   add `Jᵀ M_e J` to `M(q)`, and (5.33)'s `M_e` is indefinite
//!   (`det = 0.3 sin²t − 25 < 0`), so that sum need not even be invertible.
//!   Chapter 5 uses the model for planning only, as here.
//!
//! `M_e(t)` need not be symmetric or definite, only invertible: the
//! accelerations come from an LU factorisation with partial pivoting in
//! preallocated buffers. A singular `M_e(t)` makes the derivative non-finite,
//! which ends a [`Simulation`](crate::Simulation) with an error naming the
//! signal and the time; [`Environment::last_error`] says which matrix.

use shri_core::{Analytic, Plant, Term};

use crate::SimError;
use crate::arm::{FrameMotion, WrenchSignal};

/// Relative pivot below which `M_e(t)` counts as singular.
const SINGULAR_PIVOT: f64 = 1e-12;

/// The environment model (5.4) in `n` task coordinates.
#[derive(Debug, Clone)]
pub struct Environment {
    n: usize,
    mass: Analytic,
    damping: Analytic,
    stiffness: Analytic,
    me: Vec<f64>,
    ce: Vec<f64>,
    ge: Vec<f64>,
    lu: Vec<f64>,
    piv: Vec<usize>,
    rhs: Vec<f64>,
    last_error: Option<String>,
}

/// `v` as a constant entry.
fn constant(v: f64) -> (f64, Vec<Term>) {
    (v, Vec::new())
}

/// `a sin(t)`.
fn sine(a: f64) -> (f64, Vec<Term>) {
    (
        0.0,
        vec![Term {
            sine: true,
            amplitude: a,
            omega: 1.0,
            phase: 0.0,
            rate: 0.0,
        }],
    )
}

/// The value of channel `k` of `a` at `t`.
fn entry(a: &Analytic, k: usize, t: f64) -> f64 {
    let (c, terms) = &a.channels[k];
    *c + terms.iter().map(|term| term.eval(t)[0]).sum::<f64>()
}

/// Values of every channel of `a` at `t`, into `out`.
fn eval_entries(a: &Analytic, t: f64, out: &mut [f64]) {
    for (k, o) in out.iter_mut().enumerate() {
        *o = entry(a, k, t);
    }
}

impl Environment {
    /// An environment of dimension `n` with `M_e`, `C_e`, `G_e` given as
    /// `n²` row-major entries each.
    ///
    /// # Errors
    /// `n = 0`, a matrix without `n²` entries, or a non-finite coefficient
    /// ([`SimError::Config`] naming the matrix and entry).
    pub fn new(
        n: usize,
        mass: Analytic,
        damping: Analytic,
        stiffness: Analytic,
    ) -> Result<Self, SimError> {
        if n == 0 {
            return Err(SimError::Config(shri_core::ConfigError::new(
                "environment.n",
                "the dimension must be at least 1",
            )));
        }
        for (name, m) in [
            ("mass", &mass),
            ("damping", &damping),
            ("stiffness", &stiffness),
        ] {
            if m.channels.len() != n * n {
                return Err(SimError::Config(shri_core::ConfigError::new(
                    format!("environment.{name}"),
                    format!(
                        "{} entries, expected {} ({n} × {n}, row-major)",
                        m.channels.len(),
                        n * n
                    ),
                )));
            }
            for (k, (c, terms)) in m.channels.iter().enumerate() {
                let finite = c.is_finite()
                    && terms.iter().all(|t| {
                        t.amplitude.is_finite()
                            && t.omega.is_finite()
                            && t.phase.is_finite()
                            && t.rate.is_finite()
                    });
                if !finite {
                    return Err(SimError::Config(shri_core::ConfigError::new(
                        format!("environment.{name}[{}][{}]", k / n, k % n),
                        "non-finite coefficient",
                    )));
                }
            }
        }
        Ok(Self {
            n,
            mass,
            damping,
            stiffness,
            me: vec![0.0; n * n],
            ce: vec![0.0; n * n],
            ge: vec![0.0; n * n],
            lu: vec![0.0; n * n],
            piv: vec![0; n],
            rhs: vec![0.0; n],
            last_error: None,
        })
    }

    /// The §5.5 environment, (5.33):
    /// `M_e = [[sin t, −5], [−5, 0.3 sin t]]`,
    /// `C_e = [[0.5 sin t, −15], [−5.5, −1.5 sin t]]`,
    /// `G_e = [[0.5 sin t, −3.5], [−3.5, −0.5 sin t]]`.
    pub fn thesis_5_5() -> Self {
        let mass = Analytic {
            channels: vec![sine(1.0), constant(-5.0), constant(-5.0), sine(0.3)],
        };
        let damping = Analytic {
            channels: vec![sine(0.5), constant(-15.0), constant(-5.5), sine(-1.5)],
        };
        let stiffness = Analytic {
            channels: vec![sine(0.5), constant(-3.5), constant(-3.5), sine(-0.5)],
        };
        // the coefficients above are finite and 2 × 2
        match Self::new(2, mass, damping, stiffness) {
            Ok(e) => e,
            Err(_) => unreachable!("(5.33) is a valid 2 × 2 environment"),
        }
    }

    /// The task dimension `n`.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// `(M_e(t), C_e(t), G_e(t))`, each `n²` row-major.
    pub fn matrices(&mut self, t: f64) -> (&[f64], &[f64], &[f64]) {
        eval_entries(&self.mass, t, &mut self.me);
        eval_entries(&self.damping, t, &mut self.ce);
        eval_entries(&self.stiffness, t, &mut self.ge);
        (&self.me, &self.ce, &self.ge)
    }

    /// The force `f_e = −(M_e ẍ + C_e ẋ + G_e x)` of (5.4) along a motion
    /// `(x, ẋ, ẍ)` at `t`, into `f`.
    pub fn force(&self, t: f64, x: &[f64], xd: &[f64], xdd: &[f64], f: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            let mut s = 0.0;
            for j in 0..n {
                let k = i * n + j;
                s += entry(&self.mass, k, t) * xdd[j]
                    + entry(&self.damping, k, t) * xd[j]
                    + entry(&self.stiffness, k, t) * x[j];
            }
            f[i] = -s;
        }
    }

    /// Why the last derivative was non-finite, if it was.
    pub fn last_error(&self) -> Option<&str> {
        self.last_error.as_deref()
    }

    /// LU-factorises `M_e(t)` (already in `me`) into `lu`/`piv`.
    fn factor(&mut self, t: f64) -> Result<(), SimError> {
        let n = self.n;
        self.lu.copy_from_slice(&self.me);
        let scale = self.me.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for k in 0..n {
            let mut p = k;
            for r in k + 1..n {
                if self.lu[r * n + k].abs() > self.lu[p * n + k].abs() {
                    p = r;
                }
            }
            let pivot = self.lu[p * n + k];
            if pivot.is_nan() || pivot.abs() <= SINGULAR_PIVOT * scale || !pivot.is_finite() {
                return Err(SimError::Config(shri_core::ConfigError::new(
                    "environment.mass",
                    format!("M_e(t) is singular at t = {t} s (pivot {pivot:e})"),
                )));
            }
            self.piv[k] = p;
            if p != k {
                for c in 0..n {
                    self.lu.swap(k * n + c, p * n + c);
                }
            }
            for r in k + 1..n {
                let l = self.lu[r * n + k] / pivot;
                self.lu[r * n + k] = l;
                for c in k + 1..n {
                    self.lu[r * n + c] -= l * self.lu[k * n + c];
                }
            }
        }
        Ok(())
    }

    /// Solves `M_e y = rhs` in place with the last factorisation.
    fn solve_in_place(&self, y: &mut [f64]) {
        let n = self.n;
        for k in 0..n {
            y.swap(k, self.piv[k]);
        }
        for r in 0..n {
            for c in 0..r {
                y[r] -= self.lu[r * n + c] * y[c];
            }
        }
        for r in (0..n).rev() {
            for c in r + 1..n {
                y[r] -= self.lu[r * n + c] * y[c];
            }
            y[r] /= self.lu[r * n + r];
        }
    }

    /// The corrected (5.24) at `t`: `A` (`2n × 2n`) and `B` (`2n × n`),
    /// row-major, `A = [[0, I], [−M_e⁻¹G_e, −M_e⁻¹C_e]]`, `B = [0; −M_e⁻¹]`.
    ///
    /// # Errors
    /// Buffers of the wrong size, or `M_e(t)` singular.
    pub fn state_space(&mut self, t: f64, a: &mut [f64], b: &mut [f64]) -> Result<(), SimError> {
        let n = self.n;
        if a.len() != 4 * n * n || b.len() != 2 * n * n {
            return Err(SimError::Config(shri_core::ConfigError::new(
                "environment.state_space",
                format!(
                    "buffers of {} and {} entries, expected {} and {}",
                    a.len(),
                    b.len(),
                    4 * n * n,
                    2 * n * n
                ),
            )));
        }
        self.matrices(t);
        self.factor(t)?;
        a.fill(0.0);
        b.fill(0.0);
        let w = 2 * n;
        for i in 0..n {
            a[i * w + n + i] = 1.0;
        }
        // column j of M⁻¹G, M⁻¹C and M⁻¹ by solves against unit columns
        let mut col = std::mem::take(&mut self.rhs);
        for j in 0..n {
            for (src, off) in [(&self.ge, 0usize), (&self.ce, n)] {
                for i in 0..n {
                    col[i] = src[i * n + j];
                }
                self.solve_in_place(&mut col);
                for i in 0..n {
                    a[(n + i) * w + off + j] = -col[i];
                }
            }
            col.fill(0.0);
            col[j] = 1.0;
            self.solve_in_place(&mut col);
            for i in 0..n {
                b[(n + i) * n + j] = -col[i];
            }
        }
        self.rhs = col;
        Ok(())
    }

    /// The environment as a massless contact on an arm frame: the wrench
    /// `w = −f_e = C_e(t) ẋ + G_e(t) (x − x_rest)` on the chosen world axes
    /// (0 = x, 1 = y, 2 = z), in [`RigidArm`](crate::RigidArm)'s convention
    /// (`M q̈ + … + Jᵀ w = τ`).
    ///
    /// # Errors
    /// `M_e` not identically zero (see the module documentation), more than
    /// three axes or an axis above 2, or `axes`/`rest` not of length `n`.
    pub fn into_contact_wrench(
        self,
        axes: Vec<usize>,
        rest: Vec<f64>,
    ) -> Result<WrenchSignal, SimError> {
        let n = self.n;
        let massless = self
            .mass
            .channels
            .iter()
            .all(|(c, terms)| *c == 0.0 && terms.iter().all(|t| t.amplitude == 0.0));
        if !massless {
            return Err(SimError::Config(shri_core::ConfigError::new(
                "environment.mass",
                "an environment with inertia cannot act on an arm as a force law \
                         (its mass adds Jᵀ M_e J to M(q)); use M_e = 0 for a contact",
            )));
        }
        if n > 3 || axes.len() != n || axes.iter().any(|&a| a > 2) || rest.len() != n {
            return Err(SimError::Config(shri_core::ConfigError::new(
                "environment.axes",
                format!(
                    "{} axes and {} rest positions for a {n}-dimensional environment \
                     (at most 3 axes, each 0, 1 or 2)",
                    axes.len(),
                    rest.len()
                ),
            )));
        }
        let env = self;
        Ok(Box::new(move |t: f64, m: &FrameMotion| {
            let (mut x, mut xd) = ([0.0; 3], [0.0; 3]);
            for (i, &a) in axes.iter().enumerate() {
                x[i] = m.position[a] - rest[i];
                xd[i] = m.velocity[a];
            }
            let mut f = [0.0; 3];
            env.force(t, &x[..n], &xd[..n], &[0.0; 3][..n], &mut f[..n]);
            let mut w = [0.0; 6];
            for (i, &a) in axes.iter().enumerate() {
                w[a] = -f[i];
            }
            w
        }))
    }
}

impl Plant for Environment {
    fn n_states(&self) -> usize {
        2 * self.n
    }
    fn n_inputs(&self) -> usize {
        self.n
    }
    fn n_outputs(&self) -> usize {
        2 * self.n
    }
    /// `ẋ = ẋ`, `ẍ = M_e⁻¹(−f_e − C_e ẋ − G_e x)`; non-finite when `M_e(t)`
    /// is singular (see [`Environment::last_error`]).
    fn derivative(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let n = self.n;
        let (p, v) = x.split_at(n);
        let (dp, dv) = dx.split_at_mut(n);
        dp.copy_from_slice(v);
        self.matrices(t);
        if let Err(e) = self.factor(t) {
            if self.last_error.is_none() {
                self.last_error = Some(e.to_string());
            }
            dv.fill(f64::NAN);
            return;
        }
        for i in 0..n {
            let mut s = u[i];
            for j in 0..n {
                s += self.ce[i * n + j] * v[j] + self.ge[i * n + j] * p[j];
            }
            dv[i] = -s;
        }
        self.solve_in_place(dv);
    }
    fn output(&mut self, _t: f64, x: &[f64], y: &mut [f64]) {
        y.copy_from_slice(x);
    }
}
