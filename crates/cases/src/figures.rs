//! Figure helpers shared by the runners: the case figures' size, series
//! per joint, and limit lines with one legend entry per distinct value.

use shri_plot::PlotSpec;

/// Size of the case figures (px).
const FIGURE: (u32, u32) = (900, 450);

/// A figure of the case runners' size.
pub fn figure(
    title: String,
    y_label: impl Into<String>,
    series: Vec<(String, String)>,
    dashed: Vec<(String, String)>,
) -> PlotSpec {
    PlotSpec {
        title,
        y_label: y_label.into(),
        series,
        dashed,
        size: FIGURE,
        ..PlotSpec::default()
    }
}

/// `prefix[J]` of every joint, labelled `label1`, `label2`, ….
pub fn per_joint(names: &[String], prefix: &str, label: &str) -> Vec<(String, String)> {
    names
        .iter()
        .enumerate()
        .map(|(j, n)| (format!("{prefix}[{n}]"), format!("{label}{}", j + 1)))
        .collect()
}

/// `spec` with the reference lines `±limits[j]` of per-joint limits, one
/// legend entry per distinct value: `"±sym = v unit"`, naming the series
/// (`label1`, `label2`, …) it applies to when the values differ.
pub fn with_limits(
    mut spec: PlotSpec,
    limits: &[Option<f64>],
    sym: &str,
    unit: &str,
    label: &str,
) -> PlotSpec {
    let mut values: Vec<(f64, Vec<usize>)> = Vec::new();
    for (j, l) in limits.iter().enumerate() {
        // a zero or non-finite limit draws nothing (and has no digits to count)
        let Some(v) = l.filter(|v| v.is_finite() && *v != 0.0) else {
            continue;
        };
        match values.iter_mut().find(|(w, _)| *w == v) {
            Some((_, js)) => js.push(j + 1),
            None => values.push((v, vec![j + 1])),
        }
    }
    let several =
        values.len() > 1 || values.iter().map(|(_, js)| js.len()).sum::<usize>() < limits.len();
    for (v, js) in values {
        // four significant digits at most, no trailing zeros
        let d = (3 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
        let num = format!("{v:.d$}");
        let num = if num.contains('.') {
            num.trim_end_matches('0').trim_end_matches('.').to_owned()
        } else {
            num
        };
        let mut text = format!("±{sym} = {num} {unit}");
        if several {
            let names: Vec<String> = js.iter().map(|j| format!("{label}{j}")).collect();
            text = format!("{text} ({})", names.join(", "));
        }
        spec = spec.with_limit(v, text);
    }
    spec
}
