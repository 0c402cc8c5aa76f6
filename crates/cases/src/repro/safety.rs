//! The report's "Safety when sampled" section.

use std::collections::BTreeMap;
use std::path::Path;

use super::{Done, JobOutput};
use crate::claims::CaseSpec;

/// The report's "Safety when sampled" section: the filtered arm7 case
/// beside its unfiltered control (every number over the integrator
/// substeps), and the Monte-Carlo classes of [`crate::safety::safety_sweep`]
/// at 500 Hz, 1 kHz and 2 kHz (200 runs each, 3 s), each written to
/// `out/safety-sweep/<rate>hz/{runs.csv, metrics.json}`.
pub(super) fn safety_section(
    scenarios: &Path,
    out: &Path,
    specs: &[CaseSpec],
    done: &[Done],
) -> String {
    let metrics = |name: &str| -> Option<&BTreeMap<String, f64>> {
        let i = specs.iter().position(|s| s.name == name)?;
        match &done[i].output {
            Ok(JobOutput::Case(c)) => Some(&c.metrics),
            _ => None,
        }
    };
    let mut md = String::from(
        "## Safety when sampled\n\n\
         The thesis's barrier guarantees are continuous-time. `shri_blf::sampled::SafetyFilter` keeps \
         position and velocity limits between the samples of a zero-order-hold loop, under stated \
         margins for model error (ARCHITECTURE.md, \"Sampled-data safety\"); `[safety]` puts it between \
         a torque-commanding controller and its plant. Here: computed-torque PD on the 7-DoF arm7, \
         plant 15 % heavier than the model, told to track past the URDF limits of joints 2 and 6 \
         (`safety-arm7-1khz`), and the same loop unfiltered. `max |q − c|/w` is taken over every \
         integrator substep (1 is the limit).\n\n",
    );
    let (Some(f), Some(u)) = (
        metrics("safety-arm7-1khz"),
        metrics("safety-arm7-1khz-unfiltered"),
    ) else {
        md.push_str("**The safety cases did not run** (see their sections).\n\n");
        return md;
    };
    let rms = |m: &BTreeMap<String, f64>| {
        let v: Vec<f64> = (0..)
            .map_while(|j| m.get(&format!("rms_e_{j}")).copied())
            .collect();
        (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
    };
    let g = |m: &BTreeMap<String, f64>, k: &str| m.get(k).copied().unwrap_or(f64::NAN);
    md.push_str(
        "| 1 kHz | max \\|q − c\\|/w (substeps) | filter active | not viable | saturated | RMS error (rad) |\n|---|---|---|---|---|---|\n",
    );
    for (label, m) in [("filtered", f), ("unfiltered", u)] {
        md.push_str(&format!(
            "| {label} | {:.6} | {} | {:.4} |\n",
            g(m, "max_joint_limit_ratio"),
            filter_cells(m),
            rms(m),
        ));
    }
    md.push_str(
        "\nThe RMS error of the filtered run includes the part of the reference it refuses to follow \
         past the limits. Monte-Carlo classes (`shri sim scenarios/safety-arm7-1khz.toml --monte-carlo N`; \
         per-body inertia factors in [1, 1.15], 30 % of the runs in [0.6, 1.6]; a run is *within* the \
         filter's assumptions when `check_assumptions` passes on its plant):\n\n\
         | rate | runs | within | crossed within | largest within | outside | crossed outside | largest outside |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    sweep_rows(
        &mut md,
        &scenarios.join("safety-arm7-1khz.toml"),
        &out.join("safety-sweep"),
        "max_joint_limit_ratio",
    );
    // the thesis's own loops behind the motors' current lag, on the estimates
    md.push_str(
        "\n§2.4.1's and §2.4.2's own loops sampled at 1 kHz behind the DC motors' current lag \
         (`MotorFilter`, volts through `L/R` = 3 ms), their disturbances in full, plant = model \
         (`ch2-case1-1khz`, `ch2-case2-1khz`), and their unfiltered controls. At their bounds §2.4's \
         disturbances need [225, 794, 234] rad/s² of absolute margin and [122, 373, 46] of current margin, beyond any braking the motors can \
         swing; the filter runs on the time-delay estimates (`estimate = \"time-delay\"`: the last \
         period's measured acceleration and voltage residuals correct its model), and its margins \
         cover their change over a period. The last two columns are the largest measured change \
         over its margin (`filter_residual_change_ratio`, `filter_current_error_ratio`); max |ξ| of \
         (2.45) over every substep:\n\n\
         | 1 kHz | max \\|ξ\\| (substeps) | filter active | not viable | saturated | completed | max \\|e₁\\| after 2 s | residual change / margin | current error / margin |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for (label, name) in [
        ("§2.4.1 filtered", "ch2-case1-1khz"),
        ("§2.4.1 unfiltered", "ch2-case1-1khz-unfiltered"),
        ("§2.4.2 filtered", "ch2-case2-1khz"),
        ("§2.4.2 unfiltered", "ch2-case2-1khz-unfiltered"),
    ] {
        match metrics(name) {
            Some(m) => md.push_str(&format!(
                "| {label} | {:.6} | {} | {} | {} | {} | {} |\n",
                g(m, "max_abs_xi"),
                filter_cells(m),
                completed(m),
                cell(m, "max_abs_e1_after_2s", 4),
                cell(m, "filter_residual_change_ratio", 3),
                cell(m, "filter_current_error_ratio", 3),
            )),
            None => md.push_str(&format!("| {label} | did not run | | | | | | | |\n")),
        }
    }
    // the tracking cost of safety: §2.4.1 filtered at 1 kHz against the
    // thesis's continuous run and the unfiltered loop at 5 kHz, the
    // slowest rate at which it holds (ERRATA ch. 2)
    md.push_str(
        "\nThe tracking cost of safety on §2.4.1: RMS of e₁ over the rows of the run, and its largest \
         value after 2 s, filtered at 1 kHz, unfiltered at 5 kHz (the slowest of 1, 2 and 5 kHz at which \
         the unfiltered loop holds) and in continuous time (`ch2-case1`):\n\n\
         | §2.4.1 | RMS e₁ joint 1 (rad) | joint 2 (rad) | joint 3 (m) | max \\|e₁\\| after 2 s |\n|---|---|---|---|---|\n",
    );
    let fast = crate::load(&scenarios.join("ch2-case1-1khz.toml")).and_then(|(mut s, model)| {
        if let crate::scenario::ModeSpec::Sampled { period, .. } = &mut s.mode {
            *period = 2e-4;
        }
        if let Some(f) = &mut s.safety {
            f.enabled = false;
        }
        Ok(crate::run(&s, &model)?.metrics)
    });
    let fast = fast.ok().map(|m| m.0);
    for (label, m) in [
        ("filtered, 1 kHz", metrics("ch2-case1-1khz")),
        ("unfiltered, 5 kHz", fast.as_ref()),
        ("continuous (the thesis's run)", metrics("ch2-case1")),
    ] {
        match m {
            Some(m) => md.push_str(&format!(
                "| {label} | {} | {} | {} | {} |\n",
                cell(m, "rms_e1_0", 4),
                cell(m, "rms_e1_1", 4),
                cell(m, "rms_e1_2", 4),
                cell(m, "max_abs_e1_after_2s", 4),
            )),
            None => md.push_str(&format!("| {label} | did not run | | | |\n")),
        }
    }
    md.push_str(
        "\nThe Monte-Carlo classes of `ch2-case1-1khz` (the disturbances at a share in [0, 1] of the \
         thesis's, plant = model; 30 % of the runs with inertias in [0.6, 1.6] and disturbances at 1 \
         to 20 times; *within* when the residual's change, the voltage residual's and the compensated \
         voltage authority pass their checks on the run's plant and disturbances, with model error \
         counted twice plus `rel·A`, as the estimate carries it from one period to the next):\n\n\
         | rate | runs | within | crossed within | largest within | outside | crossed outside | largest outside |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    sweep_rows(
        &mut md,
        &scenarios.join("ch2-case1-1khz.toml"),
        &out.join("safety-sweep").join("ch2-case1-1khz"),
        "max_abs_xi",
    );
    // behind the DC motors' current lag: §2.4.1's loop with 3 % of its disturbances
    md.push_str(
        "\nWithout the estimates, the margins must cover the disturbances themselves: the same loops \
         at 1 kHz with a plant 15 % heavier than the model and 3 % of §2.4's disturbances \
         (`safety-rrp-motors-1khz`, `safety-rrp-motors-case2-1khz`) and their unfiltered controls, \
         max |ξ| of (2.45) over every substep:\n\n| 1 kHz | max \\|ξ\\| (substeps) | filter active | not viable | saturated | completed |\n|---|---|---|---|---|---|\n",
    );
    for (label, name) in [
        ("§2.4.1 filtered", "safety-rrp-motors-1khz"),
        ("§2.4.1 unfiltered", "safety-rrp-motors-1khz-unfiltered"),
        ("§2.4.2 filtered", "safety-rrp-motors-case2-1khz"),
        (
            "§2.4.2 unfiltered",
            "safety-rrp-motors-case2-1khz-unfiltered",
        ),
    ] {
        match metrics(name) {
            Some(m) => md.push_str(&format!(
                "| {label} | {:.6} | {} | {} |\n",
                g(m, "max_abs_xi"),
                filter_cells(m),
                completed(m),
            )),
            None => md.push_str(&format!("| {label} | did not run | | | | |\n")),
        }
    }
    md.push_str(
        "\nIts Monte-Carlo classes (`shri sim scenarios/safety-rrp-motors-1khz.toml --monte-carlo N`; \
         per-body inertia factors in [1, 1.15] and the disturbances at a share in [0, 1] of the file's, \
         30 % of the runs with inertias in [0.6, 1.6] and disturbances at 1 to 20 times the file's; \
         *within* when the model-error, disturbance and voltage-authority checks pass on the run's \
         plant), max |ξ| over every substep:\n\n\
         | rate | runs | within | crossed within | largest within | outside | crossed outside | largest outside |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    sweep_rows(
        &mut md,
        &scenarios.join("safety-rrp-motors-1khz.toml"),
        &out.join("safety-sweep").join("rrp-motors"),
        "max_abs_xi",
    );
    md.push_str(
        "\nNot in this section: `ch3-case1` sampled. At 1 kHz its loop keeps the velocity limit \
         unfiltered (max |q̇|/k_v = 0.40, max |z|/k_c = 0.31); where it stops (200 Hz and 10 kHz with \
         the previous-sample acceleration, 1 kHz with the inertia-weighted option, ERRATA ch. 3) it is \
         on the controller's own barrier on z = q̇ − α (or √(zᵀMz)), at speed ratios of 0.36 to 0.72. \
         Keeping that tube needs braking faster than α can move (its bound c₁(k_v + ẋ̄_d) + ẍ̄_d = \
         5.3 rad/s²), and the torque limit T = 50 N m leaves \
         joint 1 about 1 rad/s² against gravity at the speeds the loop reaches and none at |q̇| = 3 \
         (`check_assumptions`; the loop commands up to 83 N m into the saturation (3.7)): no margins \
         make that a guarantee. The 10⁴-run sweeps per rate (`cargo xtask sweep`) are run for the \
         notes. Through the zenoh bridge at 1 kHz: `bridge-ch2-case1-1khz`.\n\n",
    );
    md
}

/// "yes", or why not.
fn completed(m: &BTreeMap<String, f64>) -> &'static str {
    if m.get("completed").is_some_and(|c| *c > 0.5) {
        "yes"
    } else {
        "no (stopped at the crossing)"
    }
}

/// A metric with `digits` decimals, `—` where the run has none.
fn cell(m: &BTreeMap<String, f64>, k: &str, digits: usize) -> String {
    m.get(k)
        .map_or("—".to_string(), |v| format!("{v:.digits$}"))
}

/// The filter's columns of a safety table row: active share, not-viable
/// and saturated samples (`—` for an unfiltered run).
fn filter_cells(m: &BTreeMap<String, f64>) -> String {
    let cell = |k: &str, f: &dyn Fn(f64) -> String| m.get(k).map_or("—".to_string(), |v| f(*v));
    format!(
        "{} | {} | {}",
        cell("filter_active_fraction", &|a| format!("{:.1} %", 100.0 * a)),
        cell("filter_not_viable", &|v| format!("{v}")),
        cell("filter_saturated", &|v| format!("{v}")),
    )
}

/// The Monte-Carlo class rows of the `[safety]` file `path` at 500 Hz,
/// 1 kHz and 2 kHz (200 runs each, 3 s), each written to `dir/<rate>hz/`.
fn sweep_rows(md: &mut String, path: &Path, dir: &Path, ratio_key: &str) {
    for rate in [500.0, 1000.0, 2000.0] {
        let row = crate::load(path).and_then(|(mut s, model)| {
            if let crate::scenario::ModeSpec::Sampled { period, .. } = &mut s.mode {
                *period = 1.0 / rate;
            }
            s.duration = 3.0;
            let sw = crate::safety::safety_sweep(&s, &model, 200, 16, |_| {})?;
            sw.write(&dir.join(format!("{rate}hz")))?;
            Ok(sw)
        });
        match row {
            Ok(sw) => {
                let m = &sw.summary;
                let v = |k: &str| m.get(k).unwrap_or(f64::NAN);
                md.push_str(&format!(
                    "| {rate} Hz | {} | {} | {} | {:.6} | {} | {} | {:.3} |\n",
                    v("runs"),
                    v("runs_within_assumptions"),
                    v("crossed_within_assumptions"),
                    v(&format!("{ratio_key}_within_assumptions")),
                    v("runs_outside_assumptions"),
                    v("crossed_outside_assumptions"),
                    v(&format!("{ratio_key}_outside_assumptions")),
                ));
            }
            Err(e) => md.push_str(&format!("| {rate} Hz | could not run: {e} |||||||\n")),
        }
    }
}
