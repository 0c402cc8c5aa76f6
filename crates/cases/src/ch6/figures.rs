//! The chapter-6 figures, in the style of Figs. 6.1–6.6.

use crate::figures::{figure, per_joint, with_limits};

/// The figures; `error_bound` is the bound the claims test on `|e|`,
/// `patient_limit` the simulated patient's torque limit per joint.
pub fn figures(
    name: &str,
    names: &[String],
    error_bound: f64,
    patient_limit: Option<&[f64]>,
) -> Vec<(String, shri_plot::PlotSpec)> {
    let n = names.len();
    let desired: Vec<(String, String)> = (0..n)
        .map(|i| (format!("r[{i}]"), format!("q_d{}", i + 1)))
        .collect();
    vec![
        (
            "positions.png".into(),
            figure(
                format!("{name}: desired (dashed) and real positions (Fig. 6.1)"),
                "q (rad)",
                per_joint(names, "q", "q"),
                desired,
            ),
        ),
        (
            "velocities.png".into(),
            figure(
                format!("{name}: desired (dashed) and real velocities (Fig. 6.2)"),
                "dq/dt (rad/s)",
                velocity_labels(names, "qd", ""),
                velocity_labels(names, "qd_d", "_d"),
            ),
        ),
        (
            "errors.png".into(),
            figure(
                format!("{name}: position tracking errors e = q - q_d (Fig. 6.3)"),
                "e (rad)",
                per_joint(names, "e", "e"),
                vec![],
            )
            .with_limit(
                error_bound,
                format!("±{error_bound} rad (the claims' bound)"),
            ),
        ),
        (
            "velocity_errors.png".into(),
            figure(
                format!("{name}: velocity tracking errors (Fig. 6.4)"),
                "e_dot (rad/s)",
                per_joint(names, "ed", "e_dot"),
                vec![],
            ),
        ),
        (
            "uncertainty.png".into(),
            figure(
                format!(
                    "{name}: true uncertainty f of (6.8) and its estimate f_hat (dashed) (Fig. 6.5)"
                ),
                "f (rad/s^2)",
                per_joint(names, "f", "f"),
                per_joint(names, "fhat", "f_hat"),
            ),
        ),
        (
            "control.png".into(),
            figure(
                format!("{name}: control inputs (Fig. 6.6)"),
                "tau (N m)",
                per_joint(names, "u", "tau"),
                vec![],
            ),
        ),
        (
            "human.png".into(),
            with_limits(
                figure(
                    format!("{name}: human torque f_h"),
                    "f_h (N m)",
                    per_joint(names, "fh", "f_h"),
                    vec![],
                ),
                &patient_limit
                    .unwrap_or_default()
                    .iter()
                    .map(|v| Some(*v))
                    .collect::<Vec<_>>(),
                "patient's limit",
                "N m",
                "f_h",
            ),
        ),
        (
            "weights.png".into(),
            figure(
                format!("{name}: Frobenius norm of the NN weights |w_hat|_F"),
                "|w_hat|_F (-)",
                vec![("norm_w".into(), "|w_hat|_F".into())],
                vec![],
            ),
        ),
        (
            "error_norm.png".into(),
            figure(
                format!("{name}: tracking error norm |E| = |[e; e_dot]|"),
                "|E| (rad, rad/s)",
                vec![("norm_E".into(), "|E|".into())],
                vec![],
            ),
        ),
    ]
}

/// `prefix[J]` of every joint, labelled `dqJ/dt` (`dq_dJ/dt` with
/// `sub = "_d"`): "qd" would read as a desired position.
fn velocity_labels(names: &[String], prefix: &str, sub: &str) -> Vec<(String, String)> {
    names
        .iter()
        .enumerate()
        .map(|(j, n)| (format!("{prefix}[{n}]"), format!("dq{sub}{}/dt", j + 1)))
        .collect()
}
