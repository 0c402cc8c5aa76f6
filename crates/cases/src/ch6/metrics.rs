//! The chapter-6 metrics: the tracking tube, Theorem 6.1's radius, `f̂`
//! against `f`, and the work and effort of robot and human.

use shri_plant::Metrics;

use super::{RunOut, Setup};
use crate::run::{column, max_abs_from, outcome_metrics};

/// Trapezoidal `∫ g dt` over the rows.
fn integral(t: &[f64], g: &[f64]) -> f64 {
    t.windows(2)
        .zip(g.windows(2))
        .map(|(t, g)| 0.5 * (g[0] + g[1]) * (t[1] - t[0]))
        .sum()
}

/// Pearson correlation; 0 when either side has no variance.
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()) as f64;
    if n < 2.0 {
        return 0.0;
    }
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa > 0.0 && sbb > 0.0 {
        sab / (saa * sbb).sqrt()
    } else {
        0.0
    }
}

/// The scalar results of one run (flat names; see the module docs).
pub(super) fn run_metrics(s: &Setup, out: &RunOut) -> Metrics {
    let (tr, n) = (&out.trace, s.n);
    let mut m = Metrics::default();
    outcome_metrics(&mut m, tr, &out.outcome);
    let t = column(tr, "t");
    let t_end = t.last().copied().unwrap_or(0.0);
    let names = s.nominal.joint_names();
    let joints = |prefix: &str| -> Vec<Vec<f64>> {
        names
            .iter()
            .map(|j| column(tr, &format!("{prefix}[{j}]")))
            .collect()
    };
    let max_over = |prefix: &str, from: f64| {
        names.iter().fold(0.0f64, |acc, j| {
            acc.max(max_abs_from(tr, &format!("{prefix}[{j}]"), from))
        })
    };
    m.insert("max_abs_e", max_over("e", 0.0));
    m.insert("max_abs_e_last_5s", max_over("e", t_end - 5.0));
    m.insert("max_abs_ed_last_5s", max_over("ed", t_end - 5.0));
    m.insert(
        "max_norm_E_last_5s",
        max_abs_from(tr, "norm_E", t_end - 5.0),
    );
    m.insert("max_abs_tau", max_over("u", 0.0));
    m.insert("max_abs_fh", max_over("fh", 0.0));
    m.insert("max_weight_norm", max_abs_from(tr, "norm_w", 0.0));
    m.insert(
        "final_weight_norm",
        column(tr, "norm_w").last().copied().unwrap_or(0.0),
    );
    // the tracking-error tube: first entry, and the time after which it is kept
    let e = joints("e");
    let bound = s.error_bound;
    let e_max: Vec<f64> = (0..t.len())
        .map(|k| e.iter().fold(0.0f64, |a, c| a.max(c[k].abs())))
        .collect();
    m.insert("error_bound", bound);
    let first_in = e_max.iter().position(|v| *v <= bound);
    let last_out = e_max.iter().rposition(|v| *v > bound);
    if let Some(k) = first_in {
        m.insert("error_bound_first_entry", t[k]);
    }
    let kept = match last_out {
        None => Some(0),
        Some(k) if k + 1 < t.len() => Some(k + 1),
        Some(_) => None,
    };
    match kept {
        Some(k) => {
            m.insert("error_bound_entered_at", t[k]);
            m.insert("error_bound_kept", 1.0);
        }
        None => m.insert("error_bound_kept", 0.0),
    }
    // exits after the first entry (0: it entered and stayed)
    if let Some(k0) = first_in {
        let exits = e_max[k0..]
            .windows(2)
            .filter(|w| w[0] <= bound && w[1] > bound)
            .count();
        m.insert("error_bound_exits_after_entry", exits as f64);
    }
    // Theorem 6.1 (i): ‖E‖ ends in the ball of radius ζ‖ε*‖, ε = f − f̂;
    // ε* measured over the last 5 s (after learning)
    let (f, fhat) = (joints("f"), joints("fhat"));
    let eps_last: f64 = (0..t.len())
        .filter(|&k| t[k] >= t_end - 5.0)
        .map(|k| {
            (0..n)
                .map(|i| (f[i][k] - fhat[i][k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    m.insert("zeta", out.zeta);
    m.insert("epsilon_star_last_5s", eps_last);
    m.insert("theory_radius_last_5s", out.zeta * eps_last);
    // f̂ against f (6.8), (6.9)
    let mut corr_min = f64::INFINITY;
    for i in 0..n {
        let c = correlation(&f[i], &fhat[i]);
        corr_min = corr_min.min(c);
        m.insert(format!("uncertainty_correlation_{}", i + 1), c);
    }
    m.insert("uncertainty_correlation", corr_min);
    let tail: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= t_end - 5.0).collect();
    let mut corr_tail = f64::INFINITY;
    for i in 0..n {
        let a: Vec<f64> = tail.iter().map(|&k| f[i][k]).collect();
        let b: Vec<f64> = tail.iter().map(|&k| fhat[i][k]).collect();
        corr_tail = corr_tail.min(correlation(&a, &b));
    }
    m.insert("uncertainty_correlation_last_5s", corr_tail);
    // work and effort
    let (tau, fh, qd) = (joints("u"), joints("fh"), joints("qd"));
    let power = |g: &dyn Fn(usize) -> f64| -> Vec<f64> { (0..t.len()).map(g).collect() };
    let w_r = integral(&t, &column(tr, "power_robot"));
    let w_h = integral(&t, &column(tr, "power_human"));
    let w_h_pos = integral(
        &t,
        &power(&|k| (0..n).map(|i| (fh[i][k] * qd[i][k]).max(0.0)).sum()),
    );
    let w_h_neg = integral(
        &t,
        &power(&|k| (0..n).map(|i| (-fh[i][k] * qd[i][k]).max(0.0)).sum()),
    );
    let effort_r = integral(&t, &power(&|k| (0..n).map(|i| tau[i][k].powi(2)).sum()));
    let effort_h = integral(&t, &power(&|k| (0..n).map(|i| fh[i][k].powi(2)).sum()));
    m.insert("robot_work", w_r);
    m.insert("human_work", w_h);
    m.insert("human_positive_work", w_h_pos);
    m.insert("human_negative_work", w_h_neg);
    let share = |a: f64, b: f64| if a + b > 0.0 { a / (a + b) } else { 1.0 };
    m.insert("robot_work_share", share(w_r, w_h));
    m.insert("robot_effort", effort_r);
    m.insert("human_effort", effort_h);
    m.insert("robot_effort_share", share(effort_r, effort_h));
    // the configuration, for the record
    m.insert("k", s.spec.k);
    m.insert("gamma", s.spec.gamma);
    m.insert("sigma", s.spec.sigma);
    for (i, p) in s.peak_needed.iter().enumerate() {
        m.insert(format!("peak_torque_needed_{}", i + 1), *p);
    }
    if let Some(limit) = &s.patient_limit {
        for (i, lim) in limit.iter().enumerate() {
            m.insert(format!("patient_torque_limit_{}", i + 1), *lim);
        }
        // rows where some joint's torque is within 1 % of the patient's limit
        let saturated = (0..t.len())
            .filter(|&k| (0..n).any(|i| fh[i][k].abs() >= 0.99 * limit[i]))
            .count();
        m.insert(
            "patient_near_limit_fraction",
            saturated as f64 / t.len().max(1) as f64,
        );
    }
    m
}
