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
/// state and applied there and at the state one `period` later (moved
/// along `q̇`, the speed moved by the largest realised acceleration, signs
/// drawn per state: the zero-order hold, `M(q)` and `h` move under a held
/// torque). A sampled check, not a proof: it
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
    let n = model.nv();
    if let Some(j) = qd_max.iter().position(|v| !v.is_finite()) {
        return Err(CaseError(format!(
            "assumption check: joint {j} has no finite speed bound to sample"
        )));
    }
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
        // one period later: moved along q̇, and q̇ itself moved by up to the
        // largest realised acceleration (a corner of signs drawn per state)
        let q_next: Vec<f64> = q.iter().zip(&qd).map(|(q, v)| q + v * period).collect();
        let qd_next: Vec<f64> = (0..n)
            .map(|j| {
                let d = spec.authority[j] * (1.0 + spec.relative_margin) + spec.absolute_margin[j];
                qd[j] + if rng.uniform() < 0.5 { -d } else { d } * period
            })
            .collect();
        let mut truths = Vec::with_capacity(2);
        for (qq, vv) in [(&q, &qd), (&q_next, &qd_next)] {
            let m_true = crba(truth, &mut dt, qq).map_err(err)?.clone();
            let h_true = nonlinear_effects(truth, &mut dt, qq, vv)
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
                        tau - l * shri_core::math::tanh(tau / l)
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
    let n = truth.nv();
    finite_box("disturbance margin", q_box, qd_max, n)?;
    let mut data = Data::new(truth);
    let mut rng = shri_core::rng::SplitMix64::new(seed);
    let mut need = vec![0.0f64; n];
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    for _ in 0..samples {
        draw_state(&mut rng, q_box, qd_max, &mut q, &mut qd);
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
/// `u = R I₀ + R (I₁ − I₀) / (1 − e^{−T/τₑ}) + K_e q̇`, plus the filter's
/// compensation of the back-EMF's drift, `R (K_e/L) A G[s] / (1 − e^{−T/τₑ})`
/// at most.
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
    let zero = vec![0.0; model.nv()];
    let none = |_: &[f64], _: &[f64]| zero.clone();
    let box_ = (q_box, qd_max);
    motor_authority_slack_compensating(
        model, motors, authority, slew, period, box_, &none, &zero, samples, seed,
    )
}

/// [`motor_authority_slack`] for a filter on the time-delay estimate
/// (`estimate = "time-delay"`), whose currents also cancel the measured
/// residual: the torque box widened by the disturbance torques' bound
/// `torque(q, q̇)` (N m: `K_N I = M a + h − d`, the disturbance itself, not
/// through `M⁻¹`), the voltage by `voltage` (V per motor, the voltage
/// disturbance the voltage estimate cancels). `box_` is `(q_box, qd_max)`.
///
/// # Errors
/// As [`motor_authority_slack`].
#[allow(clippy::too_many_arguments)]
pub fn motor_authority_slack_compensating(
    model: &Model,
    motors: &[shri_blf::Motor],
    authority: &[f64],
    slew: &[f64],
    period: f64,
    (q_box, qd_max): (&[(f64, f64)], &[f64]),
    torque: &DisturbanceBound<'_>,
    voltage: &[f64],
    samples: usize,
    seed: u64,
) -> Result<Vec<f64>, CaseError> {
    let n = model.nv();
    if voltage.len() != n {
        return Err(CaseError(format!(
            "motor authority: {} voltage entries for {n} joints",
            voltage.len()
        )));
    }
    finite_box("motor authority", q_box, qd_max, n)?;
    for (what, v) in [("authority", authority), ("slew", slew)] {
        if v.len() != n || v.iter().any(|x| !x.is_finite()) {
            return Err(CaseError(format!(
                "motor authority: {what}: {} finite entries needed, one per joint",
                n
            )));
        }
    }
    if motors.len() != n {
        return Err(CaseError(format!(
            "motor authority: {} motors for {n} joints",
            motors.len()
        )));
    }
    let mut data = Data::new(model);
    let mut rng = shri_core::rng::SplitMix64::new(seed);
    let mut slack = vec![f64::INFINITY; n];
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    for _ in 0..samples {
        draw_state(&mut rng, q_box, qd_max, &mut q, &mut qd);
        let err = |e: shri_dynamics::Error| CaseError(format!("motor authority: {e}"));
        let m = crba(model, &mut data, &q).map_err(err)?.clone();
        let h = nonlinear_effects(model, &mut data, &q, &qd)
            .map_err(err)?
            .to_vec();
        let d = torque(&q, &qd);
        for i in 0..n {
            let mo = &motors[i];
            let max = match mo.limit {
                shri_blf::InputLimit::None => continue,
                shri_blf::InputLimit::Clamp { max } | shri_blf::InputLimit::Tanh { max } => max,
            };
            let tau = mo.inductance / mo.resistance;
            let e = (-period / tau).exp();
            // the filter's own back-EMF compensation: R (K_e/L) G[v] / (1 − e)
            // with |G[v]| ≤ A·G[s], G[s] = τT − τ²(1 − e)
            let drift = mo.resistance * mo.back_emf / mo.inductance
                * authority[i]
                * (tau * period - tau * tau * (1.0 - e))
                / (1.0 - e);
            let i0: f64 = (h[i].abs()
                + d[i].abs()
                + (0..n).map(|j| m[(i, j)].abs() * authority[j]).sum::<f64>())
                / mo.torque_constant;
            let di: f64 = (0..n)
                .map(|j| m[(i, j)].abs() * slew[j] * period)
                .sum::<f64>()
                / mo.torque_constant;
            let u = mo.resistance * (i0 + di / (1.0 - e))
                + mo.back_emf * qd[i].abs()
                + drift
                + voltage[i].abs();
            slack[i] = slack[i].min(max - u);
        }
    }
    Ok(slack)
}

/// The sampled box of an offline check is finite (a NaN draw would hide a
/// failed check: `f64::max` drops NaN).
fn finite_box(what: &str, q_box: &[(f64, f64)], qd_max: &[f64], n: usize) -> Result<(), CaseError> {
    if q_box.len() != n || qd_max.len() != n {
        return Err(CaseError(format!(
            "{what}: the box needs one entry per joint ({n})"
        )));
    }
    for (j, (&(lo, hi), &v)) in q_box.iter().zip(qd_max).enumerate() {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi && v.is_finite() && v >= 0.0) {
            return Err(CaseError(format!(
                "{what}: joint {j}'s box [{lo}, {hi}] × |q̇| ≤ {v} is not finite"
            )));
        }
    }
    Ok(())
}

/// Per joint, the disturbance torques at `(t, q, q̇)`.
pub type DisturbanceValue<'a> = dyn Fn(f64, &[f64], &[f64]) -> Vec<f64> + 'a;

/// The `abs` a filter on the time-delay estimate needs for a disturbance
/// ([`shri_blf::ResidualEstimate`], `estimate = "time-delay"`): the
/// residual a joint-torque disturbance `d` causes, `−M⁻¹(q) d(t, q, q̇)`,
/// changes between the last period's mean (estimated at `t_k`) and any
/// instant of the coming period: for a residual with rate `ρ`,
/// `|r(s) − mean| ≤ ρ (s − t_k + T/2) ≤ 1.5 ρT`, so the change over
/// `1.5 T` bounds it. Over `samples` seeded `(t, q, q̇)` (t in
/// `[0, t_max]`, the box) and accelerations at a random corner of
/// `±accel` (the largest the loop realises), the largest
/// `|M⁻¹(x′) d(x′) − M⁻¹(x) d(x)|` per joint with `x′` the state `1.5 T`
/// later under that acceleration (rad/s²). The model's own drift over a
/// period is not in it (the current margin's [`model_drift_margin`]). A
/// sampled check, not a proof, as [`check_assumptions`].
///
/// # Errors
/// A dynamics error, a box that is not finite.
#[allow(clippy::too_many_arguments)]
pub fn residual_change_margin(
    truth: &Model,
    q_box: &[(f64, f64)],
    qd_max: &[f64],
    d: &DisturbanceValue<'_>,
    accel: &[f64],
    period: f64,
    t_max: f64,
    samples: usize,
    seed: u64,
) -> Result<Vec<f64>, CaseError> {
    let n = truth.nv();
    finite_box("residual change", q_box, qd_max, n)?;
    let mut data = Data::new(truth);
    let mut rng = shri_core::rng::SplitMix64::new(seed);
    let mut need = vec![0.0f64; n];
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    let h = 1.5 * period;
    let mut residual = |t: f64, q: &[f64], qd: &[f64]| -> Result<Vec<f64>, CaseError> {
        let m = crba(truth, &mut data, q)
            .map_err(|e| CaseError(format!("residual change: {e}")))?
            .clone();
        let chol = m
            .cholesky()
            .ok_or_else(|| CaseError("residual change: M(q) not positive definite".into()))?;
        let r = chol.solve(&nalgebra::DVector::from_vec(d(t, q, qd)));
        Ok(r.iter().copied().collect())
    };
    for _ in 0..samples {
        draw_state(&mut rng, q_box, qd_max, &mut q, &mut qd);
        let t = rng.range(0.0, t_max);
        let a: Vec<f64> = accel
            .iter()
            .map(|a| if rng.uniform() < 0.5 { -a } else { *a })
            .collect();
        let q2: Vec<f64> = (0..n)
            .map(|j| q[j] + qd[j] * h + 0.5 * a[j] * h * h)
            .collect();
        let qd2: Vec<f64> = (0..n).map(|j| qd[j] + a[j] * h).collect();
        let r0 = residual(t, &q, &qd)?;
        let r1 = residual(t + h, &q2, &qd2)?;
        for i in 0..n {
            need[i] = need[i].max((r1[i] - r0[i]).abs());
        }
    }
    Ok(need)
}

/// The model's own drift over a period, for the current margin of
/// [`shri_blf::MotorFilter`]: the filter plans the end acceleration `a₁` for
/// a torque with `M̂(q)`, `ĥ(q, q̇)` at the sample, and reads the next
/// sample's present acceleration for the same torque with the model at the
/// next state. Over `samples` seeded states of the box and commands of the
/// authority box (random corners), the largest
/// `|M̂(q′)⁻¹(τ − ĥ(q′, q̇′)) − a|` per joint, `τ = M̂(q) a + ĥ(q, q̇)`,
/// `q′ = q + q̇T + ½aT²`, `q̇′ = q̇ + aT` (rad/s²).
///
/// # Errors
/// A dynamics error, a box that is not finite.
#[allow(clippy::too_many_arguments)]
pub fn model_drift_margin(
    model: &Model,
    authority: &[f64],
    period: f64,
    q_box: &[(f64, f64)],
    qd_max: &[f64],
    samples: usize,
    seed: u64,
) -> Result<Vec<f64>, CaseError> {
    let n = model.nv();
    finite_box("model drift", q_box, qd_max, n)?;
    let err = |e: shri_dynamics::Error| CaseError(format!("model drift: {e}"));
    let mut data = Data::new(model);
    let mut rng = shri_core::rng::SplitMix64::new(seed);
    let mut need = vec![0.0f64; n];
    let (mut q, mut qd, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for _ in 0..samples {
        draw_state(&mut rng, q_box, qd_max, &mut q, &mut qd);
        let m = crba(model, &mut data, &q).map_err(err)?.clone();
        let h = nonlinear_effects(model, &mut data, &q, &qd)
            .map_err(err)?
            .to_vec();
        for _ in 0..4 {
            for j in 0..n {
                a[j] = if rng.uniform() < 0.5 {
                    -authority[j]
                } else {
                    authority[j]
                };
            }
            let tau: Vec<f64> = (0..n)
                .map(|i| h[i] + (0..n).map(|j| m[(i, j)] * a[j]).sum::<f64>())
                .collect();
            let q2: Vec<f64> = (0..n)
                .map(|j| q[j] + qd[j] * period + 0.5 * a[j] * period * period)
                .collect();
            let qd2: Vec<f64> = (0..n).map(|j| qd[j] + a[j] * period).collect();
            let m2 = crba(model, &mut data, &q2).map_err(err)?.clone();
            let h2 = nonlinear_effects(model, &mut data, &q2, &qd2)
                .map_err(err)?
                .to_vec();
            let rhs = nalgebra::DVector::from_iterator(n, (0..n).map(|i| tau[i] - h2[i]));
            let a2 = m2
                .cholesky()
                .ok_or_else(|| CaseError("model drift: M(q) not positive definite".into()))?
                .solve(&rhs);
            for i in 0..n {
                need[i] = need[i].max((a2[i] - a[i]).abs());
            }
        }
    }
    Ok(need)
}

/// A seeded state of the box: positions uniform in `q_box`, speeds in
/// `±qd_max`.
fn draw_state(
    rng: &mut shri_core::rng::SplitMix64,
    q_box: &[(f64, f64)],
    qd_max: &[f64],
    q: &mut [f64],
    qd: &mut [f64],
) {
    for j in 0..q.len() {
        q[j] = rng.range(q_box[j].0, q_box[j].1);
        qd[j] = rng.range(-qd_max[j], qd_max[j]);
    }
}
