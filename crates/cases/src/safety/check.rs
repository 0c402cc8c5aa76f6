//! The offline check of the filter's authority and margin assumptions at
//! sampled states ([`check_assumptions`]).

use shri_blf::JointBounds;
use shri_dynamics::{Data, Model, crba, nonlinear_effects};

use super::SafetySpec;
use crate::CaseError;

/// What [`check_assumptions`] found over its sampled states.
#[derive(Debug, Clone, PartialEq)]
pub struct AssumptionCheck {
    /// States sampled.
    pub samples: usize,
    /// Per joint, the least torque slack `τ_max − |h| − Σⱼ |M_ij| A_j`
    /// (N m): `≥ 0` means the authority `A` was deliverable at every
    /// sampled state whatever the other joints commanded.
    pub authority_slack: Vec<f64>,
    /// Per joint, the largest realisation error left after `rel·|a|` over
    /// the sampled states and every command of the authority box
    /// (rad/s²), the other joints' commands included: the `abs` the margin
    /// must cover.
    pub abs_needed: Vec<f64>,
}

/// Checks the filter's authority and margin assumptions at `samples`
/// seeded random states inside the bounds (positions within finite
/// position limits, velocities within the velocity bounds or `qd_max`):
/// the controller's model `model` against the plant's `truth`, for every
/// command in the authority box `|a_j| ≤ A_j` (the realisation error is
/// affine in the command: its worst case over the box is exact), plus the
/// torque the plant's limit (`T tanh(τ/T)`, (3.7), when `smooth_limits`;
/// else a clamp at `T`) takes away from the largest torque the box can
/// command (a bound), the torque computed at the sampled
/// state and applied there and at the state one `period` later along `q̇`
/// (the zero-order hold: `M(q)` and `h` move under a held torque). A sampled check, not a proof: it
/// tells whether the numbers of a `[safety]` table are plausible, and the
/// Monte-Carlo classes test them in the loop.
///
/// # Errors
/// A dynamics error (sizes), or a non-positive-definite mass matrix.
#[allow(clippy::too_many_arguments)]
pub fn check_assumptions(
    model: &Model,
    truth: &Model,
    bounds: &[JointBounds],
    qd_max: &[f64],
    torque_limits: &[f64],
    smooth_limits: bool,
    spec: &SafetySpec,
    period: f64,
    samples: usize,
    seed: u64,
) -> Result<AssumptionCheck, CaseError> {
    let n = model.n_joints();
    let err = |e: shri_dynamics::Error| CaseError(format!("assumption check: {e}"));
    let (mut dm, mut dt) = (Data::new(model), Data::new(truth));
    let mut rng = shri_core::rng::SplitMix64::new(seed);
    let mut slack = vec![f64::INFINITY; n];
    let mut abs_needed = vec![0.0f64; n];
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    for _ in 0..samples {
        for j in 0..n {
            let (lo, hi) = bounds[j]
                .position
                .map_or((-std::f64::consts::PI, std::f64::consts::PI), |p| {
                    (p.lower, p.upper)
                });
            q[j] = rng.range(lo, hi);
            let v = bounds[j]
                .velocity
                .map_or(qd_max[j], |v| v.upper.min(qd_max[j]));
            qd[j] = rng.range(-v, v);
        }
        let m_hat = crba(model, &mut dm, &q).map_err(err)?.clone();
        let h_hat = nonlinear_effects(model, &mut dm, &q, &qd)
            .map_err(err)?
            .to_vec();
        // the truth at the sample and one period later
        let q_next: Vec<f64> = q.iter().zip(&qd).map(|(q, v)| q + v * period).collect();
        let mut truths = Vec::with_capacity(2);
        for qq in [&q, &q_next] {
            let m_true = crba(truth, &mut dt, qq).map_err(err)?.clone();
            let h_true = nonlinear_effects(truth, &mut dt, qq, &qd)
                .map_err(err)?
                .to_vec();
            let chol = m_true
                .cholesky()
                .ok_or_else(|| CaseError("assumption check: M(q) not positive definite".into()))?;
            truths.push((chol, h_true));
        }
        for i in 0..n {
            let need: f64 = (0..n)
                .map(|j| m_hat[(i, j)].abs() * spec.authority[j])
                .sum();
            let limit = torque_limits.get(i).copied().unwrap_or(f64::INFINITY);
            slack[i] = slack[i].min(limit - h_hat[i].abs() - need);
        }
        // τ = M̂ a + ĥ applied to the truth: a_real − a = C a + c with
        // C = M⁻¹M̂ − I and c = M⁻¹(ĥ − h). The largest |e_i| − rel·|a_i|
        // over the whole box |a_j| ≤ A_j: the other joints at the corner
        // that aligns their terms, a_i at −A_i, 0 or A_i (the function is
        // piecewise linear in a_i with its kinks there)
        // a command |τ_j| up to |ĥ_j| + Σ_k |M̂_jk| A_k loses at most
        // D_j = τ − T tanh(τ/T) to a smooth torque limit (3.7), τ − T to a
        // clamp
        let deficit: Vec<f64> = (0..n)
            .map(|j| {
                let tau: f64 = h_hat[j].abs()
                    + (0..n)
                        .map(|k| m_hat[(j, k)].abs() * spec.authority[k])
                        .sum::<f64>();
                match torque_limits.get(j) {
                    Some(&l) if smooth_limits && l.is_finite() && l > 0.0 => {
                        tau - l * (tau / l).tanh()
                    }
                    Some(&l) => (tau - l).max(0.0),
                    None => 0.0,
                }
            })
            .collect();
        for (chol, h_true) in &truths {
            let m_inv = chol.inverse();
            let c_mat = chol.solve(&m_hat);
            let c_vec = chol.solve(&nalgebra::DVector::from_iterator(
                n,
                (0..n).map(|i| h_hat[i] - h_true[i]),
            ));
            for i in 0..n {
                let others: f64 = (0..n)
                    .filter(|&j| j != i)
                    .map(|j| c_mat[(i, j)].abs() * spec.authority[j])
                    .sum();
                let saturation: f64 = (0..n).map(|j| m_inv[(i, j)].abs() * deficit[j]).sum();
                let others = others + saturation;
                let cii = c_mat[(i, i)] - 1.0;
                let a_i = spec.authority[i];
                let worst = [-a_i, 0.0, a_i]
                    .iter()
                    .map(|a| (c_vec[i] + cii * a).abs() + others - spec.relative_margin * a.abs())
                    .fold(f64::NEG_INFINITY, f64::max);
                abs_needed[i] = abs_needed[i].max(worst);
            }
        }
    }
    Ok(AssumptionCheck {
        samples,
        authority_slack: slack,
        abs_needed,
    })
}

/// Per joint, a bound on the disturbance torques at a state `(q, q̇)`.
pub type DisturbanceBound<'a> = dyn Fn(&[f64], &[f64]) -> Vec<f64> + 'a;

/// The realisation error an unmeasured joint-torque disturbance causes:
/// over `samples` seeded states of the box `q ∈ [q_lo, q_hi]`,
/// `|q̇| ≤ qd_max`, the largest `Σⱼ |M⁻¹(q)|ᵢⱼ d̄ⱼ(q, q̇)` per joint, with
/// `d_bound` the per-joint bound of the disturbance torques at a state
/// (for motors, a voltage disturbance `d_a` enters as `K_N |d_a| / R`).
/// The `abs` of `[safety]` must cover this, besides model error.
///
/// # Errors
/// A dynamics error, a non-positive-definite mass matrix.
pub fn disturbance_margin(
    truth: &Model,
    q_box: &[(f64, f64)],
    qd_max: &[f64],
    d_bound: &DisturbanceBound<'_>,
    samples: usize,
    seed: u64,
) -> Result<Vec<f64>, CaseError> {
    let n = truth.n_joints();
    let mut data = Data::new(truth);
    let mut rng = shri_core::rng::SplitMix64::new(seed);
    let mut need = vec![0.0f64; n];
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    for _ in 0..samples {
        for j in 0..n {
            q[j] = rng.range(q_box[j].0, q_box[j].1);
            qd[j] = rng.range(-qd_max[j], qd_max[j]);
        }
        let m = crba(truth, &mut data, &q)
            .map_err(|e| CaseError(format!("disturbance margin: {e}")))?
            .clone();
        let inv = m
            .cholesky()
            .ok_or_else(|| CaseError("disturbance margin: M(q) not positive definite".into()))?
            .inverse();
        let d = d_bound(&q, &qd);
        for i in 0..n {
            let e: f64 = (0..n).map(|j| inv[(i, j)].abs() * d[j]).sum();
            need[i] = need[i].max(e);
        }
    }
    Ok(need)
}

/// The voltage authority of DC motors behind the filter
/// ([`shri_blf::MotorFilter`]): over `samples` seeded states of the box,
/// per joint, the least `u_M − |u|` for the voltage `u` that, from any
/// present current of the authority box (`I₀ = (M a₀ + h)/K_N`,
/// `|a₀ⱼ| ≤ Aⱼ`), moves every joint's commanded acceleration by its slew
/// step `Jⱼ T` in one period (`I₁ − I₀ = M Δa / K_N`, the other joints at
/// the corner that aligns their terms):
/// `u = R I₀ + R (I₁ − I₀) / (1 − e^{−T/τₑ}) + K_e q̇`.
/// `≥ 0`: every such step is deliverable (`+∞` for an unlimited motor).
///
/// # Errors
/// A dynamics error.
#[allow(clippy::too_many_arguments)]
pub fn motor_authority_slack(
    model: &Model,
    motors: &[shri_blf::Motor],
    authority: &[f64],
    slew: &[f64],
    period: f64,
    q_box: &[(f64, f64)],
    qd_max: &[f64],
    samples: usize,
    seed: u64,
) -> Result<Vec<f64>, CaseError> {
    let n = model.n_joints();
    let mut data = Data::new(model);
    let mut rng = shri_core::rng::SplitMix64::new(seed);
    let mut slack = vec![f64::INFINITY; n];
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    for _ in 0..samples {
        for j in 0..n {
            q[j] = rng.range(q_box[j].0, q_box[j].1);
            qd[j] = rng.range(-qd_max[j], qd_max[j]);
        }
        let err = |e: shri_dynamics::Error| CaseError(format!("motor authority: {e}"));
        let m = crba(model, &mut data, &q).map_err(err)?.clone();
        let h = nonlinear_effects(model, &mut data, &q, &qd)
            .map_err(err)?
            .to_vec();
        for i in 0..n {
            let mo = &motors[i];
            let max = match mo.limit {
                shri_blf::InputLimit::None => continue,
                shri_blf::InputLimit::Clamp { max } | shri_blf::InputLimit::Tanh { max } => max,
            };
            let e = (-period * mo.resistance / mo.inductance).exp();
            let i0: f64 = (h[i].abs()
                + (0..n).map(|j| m[(i, j)].abs() * authority[j]).sum::<f64>())
                / mo.torque_constant;
            let di: f64 = (0..n)
                .map(|j| m[(i, j)].abs() * slew[j] * period)
                .sum::<f64>()
                / mo.torque_constant;
            let u = mo.resistance * (i0 + di / (1.0 - e)) + mo.back_emf * qd[i].abs();
            slack[i] = slack[i].min(max - u);
        }
    }
    Ok(slack)
}
