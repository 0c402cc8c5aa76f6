//! The weights and system coefficients as row-major buffers, shared by the
//! integrators of [`crate::fixed_endpoint`], [`crate::dre`] and
//! [`crate::transition`].

use crate::dense::{dot, mul};
use crate::system::{LtvSystem, eval_checked, row_major};
use crate::{Error, Weights};

/// The weights as row-major buffers.
pub(crate) struct Consts {
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) q: Vec<f64>,
    pub(crate) r: Vec<f64>,
    pub(crate) s: Vec<f64>,
    pub(crate) has_s: bool,
    pub(crate) r_inv: Vec<f64>,
    pub(crate) r_inv_st: Vec<f64>,
    pub(crate) q_bar: Vec<f64>,
    pub(crate) q_bar_zero: bool,
    /// The diagonal of Q̄ if Q̄ is diagonal (the common `Q = qI`, S = 0).
    pub(crate) q_bar_diag: Option<Vec<f64>>,
}

impl Consts {
    pub(crate) fn new(w: &Weights) -> Self {
        let q_bar = row_major(w.q_bar());
        Self {
            n: w.n_states(),
            m: w.n_inputs(),
            q: row_major(w.q()),
            r: row_major(w.r()),
            s: row_major(w.s()),
            has_s: w.has_s(),
            r_inv: row_major(w.r_inv()),
            r_inv_st: row_major(w.r_inv_st()),
            q_bar_zero: q_bar.iter().all(|&v| v == 0.0),
            q_bar_diag: {
                let n = w.n_states();
                let diagonal = (0..n).all(|i| (0..n).all(|j| i == j || q_bar[i * n + j] == 0.0));
                diagonal.then(|| (0..n).map(|i| q_bar[i * n + i]).collect())
            },
            q_bar,
        }
    }
}

/// `A`, `B`, `Ā = A − BR⁻¹Sᵀ`, `W = BR⁻¹Bᵀ` at one time.
pub(crate) struct Coeffs {
    pub(crate) a: Vec<f64>,
    pub(crate) b: Vec<f64>,
    pub(crate) abar: Vec<f64>,
    pub(crate) w: Vec<f64>,
    pub(crate) rbt: Vec<f64>,
}

impl Coeffs {
    pub(crate) fn new(n: usize, m: usize) -> Self {
        Self {
            a: vec![0.0; n * n],
            b: vec![0.0; n * m],
            abar: vec![0.0; n * n],
            w: vec![0.0; n * n],
            rbt: vec![0.0; m * n],
        }
    }

    /// `Ā = A − BR⁻¹Sᵀ` (A itself when S = 0).
    #[inline(always)]
    pub(crate) fn abar<'a>(&'a self, c: &Consts) -> &'a [f64] {
        if c.has_s { &self.abar } else { &self.a }
    }

    pub(crate) fn eval<S: LtvSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        c: &Consts,
    ) -> Result<(), Error> {
        self.eval_n::<0, S>(sys, t, c)
    }

    /// [`Self::eval`] with the state dimension fixed at compile time
    /// (`N = 0`: dynamic).
    #[inline(always)]
    pub(crate) fn eval_n<const N: usize, S: LtvSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        c: &Consts,
    ) -> Result<(), Error> {
        let (n, m) = (dim::<N>(c.n), c.m);
        eval_checked(sys, t, &mut self.a, &mut self.b)?;
        if c.has_s {
            mul(n, m, n, &self.b, &c.r_inv_st, &mut self.abar);
            for (o, &a) in self.abar.iter_mut().zip(&self.a) {
                *o = a - *o;
            }
        }
        // rbt = R⁻¹Bᵀ (m×n)
        for i in 0..m {
            for j in 0..n {
                self.rbt[i * n + j] =
                    dot(&c.r_inv[i * m..(i + 1) * m], &self.b[j * m..(j + 1) * m]);
            }
        }
        // W = B·R⁻¹Bᵀ, assembled symmetric
        for i in 0..n {
            for j in i..n {
                let mut s = 0.0;
                for l in 0..m {
                    s += self.b[i * m + l] * self.rbt[l * n + j];
                }
                self.w[i * n + j] = s;
                self.w[j * n + i] = s;
            }
        }
        Ok(())
    }
}

/// `ρ = max ‖G(t)‖_∞` over (up to 65) output-grid times.
pub(crate) fn hamiltonian_scale<S: LtvSystem + ?Sized>(
    sys: &S,
    c: &Consts,
    t0: f64,
    tf: f64,
    n_steps: usize,
) -> Result<f64, Error> {
    let n = c.n;
    let mut co = Coeffs::new(c.n, c.m);
    let samples = n_steps.min(64);
    let mut rho = 0.0f64;
    for j in 0..=samples {
        let k = j * n_steps / samples;
        co.eval(sys, grid_time(t0, tf, k, n_steps), c)?;
        for i in 0..n {
            let mut top = 0.0;
            let mut bottom = 0.0;
            for l in 0..n {
                let abar = co.abar(c);
                top += abar[i * n + l].abs() + co.w[i * n + l].abs();
                bottom += c.q_bar[i * n + l].abs() + abar[l * n + i].abs();
            }
            rho = rho.max(top).max(bottom);
        }
    }
    Ok(rho)
}

pub(crate) fn grid_time(t0: f64, tf: f64, k: usize, n: usize) -> f64 {
    if k == n {
        tf
    } else {
        t0 + (tf - t0) * (k as f64 / n as f64)
    }
}

/// `N` if fixed at compile time, else the runtime `n`.
#[inline(always)]
pub(crate) fn dim<const N: usize>(n: usize) -> usize {
    if N == 0 { n } else { N }
}
