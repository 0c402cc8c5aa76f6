//! The solve: input checks, the automatic step, the storage budget, the
//! refinement loop (substeps doubled while the Richardson estimate of
//! λ(t₀), then the end-point error, is above the tolerance) and the
//! optional full Richardson check.

use super::backward::{backward_n, lambda0_from};
use super::forward::forward_n;
use super::{
    FixedEndpointProblem, FixedEndpointSolution, MAX_STEPS, MAX_STORED, RichardsonEstimate,
    SolveOptions,
};
use crate::Error;
use crate::coeffs::{Consts, hamiltonian_scale};
use crate::dense::{norm_inf, norm2};
use crate::system::{LtvSystem, check_dims, check_finite_vec};

/// Solves the fixed end-point problem (5.5)–(5.7) for `system` by the iDRE
/// (see the [module docs](super) for the method and its accuracy).
pub fn solve_fixed_endpoint<S: LtvSystem + ?Sized>(
    system: &S,
    problem: &FixedEndpointProblem,
    options: &SolveOptions,
) -> Result<FixedEndpointSolution, Error> {
    crate::system::check_horizon(problem.t0, problem.tf, problem.n_steps)?;
    let (n, m) = check_dims(system, true)?;
    problem.weights.check_dims(n, m)?;
    for (field, v) in [("x0", &problem.x0), ("xf", &problem.xf)] {
        if v.len() != n {
            return Err(Error::Length {
                field,
                expected: n,
                actual: v.len(),
            });
        }
        check_finite_vec(field, v)?;
    }
    if options.substeps == Some(0) {
        return Err(Error::Zero { field: "substeps" });
    }
    if !(options.step_scale.is_finite() && options.step_scale > 0.0) {
        return Err(Error::Invalid {
            field: "step_scale",
            value: options.step_scale,
            requirement: "finite and > 0",
        });
    }
    if options.tolerance.is_nan() || options.tolerance <= 0.0 {
        return Err(Error::Invalid {
            field: "tolerance",
            value: options.tolerance,
            requirement: "> 0 (infinity: no refinement)",
        });
    }
    // The solver proper is compiled once, for `dyn LtvSystem` (one indirect
    // call per evaluation of A(t), B(t)), not once per system type and n:
    // its inner loops come in nine const-n versions, and instantiating them
    // for every caller's system type cost half a minute of compile time per
    // test binary (43 → 22 s for shri-riccati's tests, one job). The price,
    // measured with the `section_5_5_solve_2000_points` bench (release,
    // AMD EPYC 2-core VM): 1.96 ms against 1.89 ms, +4 %.
    let system: &dyn LtvSystem = &system;
    let c = Consts::new(&problem.weights);
    let layout = Layout::new(n, m, problem.n_steps);
    let factor = if options.richardson { 2 } else { 1 };
    let (substeps, max_substeps) = match options.substeps {
        Some(s) => (s, s),
        None => {
            let rho = hamiltonian_scale(system, &c, problem.t0, problem.tf, problem.n_steps)?;
            let (s, max) = auto_substeps(
                rho,
                problem.tf - problem.t0,
                problem.n_steps,
                options.step_scale,
                |s| layout.stored(s.saturating_mul(factor)) <= MAX_STORED,
            )?;
            (s, max)
        }
    };
    if layout.stored(substeps.saturating_mul(factor)) > MAX_STORED {
        return Err(Error::TooLarge {
            field: if options.substeps.is_some() {
                "n_steps × substeps"
            } else {
                "n_steps"
            },
            value: problem
                .n_steps
                .saturating_mul(substeps.saturating_mul(factor)),
            max: MAX_STORED,
        });
    }
    let sol = solve_refined(
        system,
        &c,
        problem,
        &layout,
        substeps,
        max_substeps,
        options.tolerance,
    )?;
    if !options.richardson {
        return Ok(sol);
    }
    let s2 = sol.substeps.saturating_mul(2);
    let fine = solve_refined(system, &c, problem, &layout, s2, s2, f64::INFINITY)?;
    let coarse = sol;
    let rel = |fine: &[f64], coarse: &[f64]| {
        let d: Vec<f64> = fine.iter().zip(coarse).map(|(a, b)| a - b).collect();
        norm2(&d) / (15.0 * norm2(fine).max(f64::MIN_POSITIVE))
    };
    let rel_inf = |fine: &[f64], coarse: &[f64]| {
        let d = fine
            .iter()
            .zip(coarse)
            .fold(0.0f64, |mx, (a, b)| mx.max((a - b).abs()));
        d / (15.0 * norm_inf(fine).max(f64::MIN_POSITIVE))
    };
    let est = RichardsonEstimate {
        lambda0: rel(&fine.lambda0, &coarse.lambda0),
        cost: (fine.cost - coarse.cost).abs() / (15.0 * fine.cost.abs().max(f64::MIN_POSITIVE)),
        x: rel_inf(&fine.x, &coarse.x),
        u: rel_inf(&fine.u, &coarse.u),
    };
    Ok(FixedEndpointSolution {
        richardson: Some(est),
        ..fine
    })
}

/// The automatic substeps: the fewest with `h·ρ ≤ step_scale`, clamped to
/// what `fits` in storage, and the most the refinement may double to (6
/// doublings, within storage and [`MAX_STEPS`]).
pub(crate) fn auto_substeps(
    rho: f64,
    horizon: f64,
    n_steps: usize,
    step_scale: f64,
    fits: impl Fn(usize) -> bool,
) -> Result<(usize, usize), Error> {
    let need = (horizon * rho / step_scale).ceil();
    if !need.is_finite() || need > MAX_STEPS as f64 {
        return Err(Error::Stiff {
            time_scale: 1.0 / rho,
            horizon,
            steps: need,
            max: MAX_STEPS,
        });
    }
    let mut s = ((need as usize).div_ceil(n_steps)).max(1);
    while s > 1 && !fits(s) {
        s /= 2;
    }
    let mut max = s;
    for _ in 0..6 {
        let next = max * 2;
        if !fits(next) || n_steps.saturating_mul(next) > MAX_STEPS {
            break;
        }
        max = next;
    }
    Ok((s, max))
}

/// What a solve stores, per internal grid point and per output point.
struct Layout {
    n_steps: usize,
    per_internal: usize,
    per_output: usize,
    /// Coefficients `[A, B, Ā]` per half step (cached for the forward pass).
    per_coeff: usize,
    cache_enabled: bool,
}

impl Layout {
    fn new(n: usize, m: usize, n_steps: usize) -> Self {
        Self {
            n_steps,
            per_internal: 2 * (n * n + n),
            per_output: n * n + 4 * n + m,
            per_coeff: 2 * n * n + n * m, // at most (Ā is dropped when S = 0)
            cache_enabled: true,
        }
    }

    /// Whether the coefficients are cached (at most a quarter of the limit).
    fn cache(&self, substeps: usize) -> bool {
        let half_steps = self
            .n_steps
            .saturating_mul(substeps)
            .saturating_mul(2)
            .saturating_add(1);
        self.cache_enabled && half_steps.saturating_mul(self.per_coeff) <= MAX_STORED / 4
    }

    /// Numbers stored by a solve with `substeps`.
    fn stored(&self, substeps: usize) -> usize {
        let n_int = self.n_steps.saturating_mul(substeps);
        let sweep = n_int.saturating_add(1).saturating_mul(self.per_internal);
        let out = (self.n_steps + 1).saturating_mul(self.per_output);
        // the coefficient cache is dropped rather than refused
        sweep.saturating_add(out)
    }
}

/// Solves with `substeps`, doubling them (up to `max_substeps`) while the
/// estimated relative error of λ(t₀) exceeds `tolerance`.
fn solve_refined(
    sys: &dyn LtvSystem,
    c: &Consts,
    p: &FixedEndpointProblem,
    layout: &Layout,
    substeps: usize,
    max_substeps: usize,
    tolerance: f64,
) -> Result<FixedEndpointSolution, Error> {
    match c.n {
        1 => refined_n::<1, dyn LtvSystem>(sys, c, p, layout, substeps, max_substeps, tolerance),
        2 => refined_n::<2, dyn LtvSystem>(sys, c, p, layout, substeps, max_substeps, tolerance),
        3 => refined_n::<3, dyn LtvSystem>(sys, c, p, layout, substeps, max_substeps, tolerance),
        4 => refined_n::<4, dyn LtvSystem>(sys, c, p, layout, substeps, max_substeps, tolerance),
        5 => refined_n::<5, dyn LtvSystem>(sys, c, p, layout, substeps, max_substeps, tolerance),
        6 => refined_n::<6, dyn LtvSystem>(sys, c, p, layout, substeps, max_substeps, tolerance),
        7 => refined_n::<7, dyn LtvSystem>(sys, c, p, layout, substeps, max_substeps, tolerance),
        8 => refined_n::<8, dyn LtvSystem>(sys, c, p, layout, substeps, max_substeps, tolerance),
        _ => refined_n::<0, dyn LtvSystem>(sys, c, p, layout, substeps, max_substeps, tolerance),
    }
}

/// The inner loops are compiled for fixed n ≤ 8 (`N`, unrolled) and for a
/// runtime n (`N = 0`).
fn refined_n<const N: usize, S: LtvSystem + ?Sized>(
    sys: &S,
    c: &Consts,
    p: &FixedEndpointProblem,
    layout: &Layout,
    mut substeps: usize,
    max_substeps: usize,
    tolerance: f64,
) -> Result<FixedEndpointSolution, Error> {
    let mut previous: Option<(Vec<f64>, usize, f64)> = None; // (λ₀, n_int, estimate)
    let mut previous_endpoint: Option<f64> = None;
    let scale = norm2(&p.x0).max(norm2(&p.xf)).max(1.0);
    loop {
        let n_int = p.n_steps * substeps;
        let can_refine = 2 * substeps <= max_substeps;
        let sweep = backward_n::<N, S>(sys, c, p, n_int, true, layout.cache(substeps))?;
        let (lambda0, rcond) = lambda0_from(c.n, &sweep.y0, &p.x0)?;
        // the coarse λ₀: the previous (half as fine) grid, or a fresh pass
        let (coarse, n_coarse, previous_estimate) = match previous.take() {
            Some((l, ni, e)) if 2 * ni == n_int => (Ok(l), ni, Some(e)),
            _ => {
                let nc = if n_int >= 2 { n_int.div_ceil(2) } else { 2 };
                let y0 = backward_n::<N, S>(sys, c, p, nc, false, false).map(|s| s.y0);
                (
                    y0.and_then(|y0| lambda0_from(c.n, &y0, &p.x0).map(|l| l.0)),
                    nc,
                    None,
                )
            }
        };
        let estimate = match coarse {
            Ok(lc) => {
                let ratio = n_int as f64 / n_coarse as f64; // H/h
                let d: Vec<f64> = lambda0.iter().zip(&lc).map(|(a, b)| a - b).collect();
                norm2(&d) / ((ratio.powi(4) - 1.0).abs() * norm2(&lambda0).max(f64::MIN_POSITIVE))
            }
            Err(_) => f64::INFINITY,
        };
        // 1. λ(t₀) not yet converged: refine before the forward pass
        let stagnated = previous_estimate.is_some_and(|e| estimate > 0.25 * e);
        if estimate > tolerance && !stagnated && can_refine {
            previous = Some((lambda0, n_int, estimate));
            substeps *= 2;
            continue;
        }
        // 2. the end point is the direct measure: refine while it is above
        //    the tolerance (scaled) and still improving
        let sol = forward_n::<N, S>(
            sys,
            c,
            p,
            &sweep,
            substeps,
            lambda0.clone(),
            rcond,
            estimate,
        )?;
        let endpoint = sol.endpoint_error / scale;
        let end_stagnated = previous_endpoint.is_some_and(|e| endpoint > 0.25 * e);
        if endpoint <= tolerance || end_stagnated || !can_refine {
            return Ok(sol);
        }
        previous = Some((lambda0, n_int, estimate));
        previous_endpoint = Some(endpoint);
        substeps *= 2;
    }
}
