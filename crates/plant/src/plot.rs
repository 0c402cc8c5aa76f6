//! PNG plots of a [`Trace`] (feature `plot`), in the style of the thesis's
//! figures: signals against time, optional bound curves (dashed), a title,
//! axis labels with units and a legend. Text uses DejaVu Sans embedded in
//! the binary (the `dejavu` crate), so no system font library is needed.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use crate::Trace;

/// One figure.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSpec {
    /// Title.
    pub title: String,
    /// y-axis label, with its unit, e.g. `"q (rad)"`.
    pub y_label: String,
    /// Trace columns drawn solid, with their legend labels.
    pub series: Vec<(String, String)>,
    /// Trace columns drawn dashed (references, constraint bounds).
    pub dashed: Vec<(String, String)>,
    /// Size in pixels.
    pub size: (u32, u32),
    /// The horizontal axis: time (`None`) or trace columns, for a path plot
    /// such as an end-effector trajectory in the plane.
    pub x_axis: Option<XAxis>,
}

/// The horizontal axis of a path plot: its label (with unit) and the
/// column each curve is drawn against — one column for every curve, or one
/// per curve in the order `series` then `dashed` (e.g. `x[1]` for the
/// actual path and `xd[1]` for the desired one).
#[derive(Debug, Clone, PartialEq)]
pub struct XAxis {
    /// Label, e.g. `"x (m)"`.
    pub label: String,
    /// One column, or one per curve.
    pub columns: Vec<String>,
}

/// Why a plot was not written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// A column the spec names is not in the trace.
    #[error("plot '{plot}': no column '{column}' in the trace")]
    UnknownColumn {
        /// The plot title.
        plot: String,
        /// The column.
        column: String,
    },
    /// Nothing to draw (no rows or only non-finite values).
    #[error("plot '{plot}': no finite data")]
    Empty {
        /// The plot title.
        plot: String,
    },
    /// The drawing backend failed (e.g. the file could not be written).
    #[error("plot '{plot}': {message}")]
    Backend {
        /// The plot title.
        plot: String,
        /// What failed.
        message: String,
    },
}

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // the bundled font parses; if it ever did not, text would be missing
        // from the plot, not the program aborted
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];

/// Draws `spec` from `trace` (x axis: the `t` column) into the PNG at `path`.
///
/// # Errors
/// [`PlotError`] naming the plot and the column or the failure.
pub fn plot_png(trace: &Trace, spec: &PlotSpec, path: &Path) -> Result<(), PlotError> {
    register_font();
    let plot = spec.title.clone();
    let col = |name: &str| {
        trace
            .column_index(name)
            .ok_or_else(|| PlotError::UnknownColumn {
                plot: plot.clone(),
                column: name.to_owned(),
            })
    };
    let n_curves = spec.series.len() + spec.dashed.len();
    let x_cols: Vec<usize> = match &spec.x_axis {
        None => vec![col("t")?; n_curves.max(1)],
        Some(ax) if ax.columns.len() == 1 => vec![col(&ax.columns[0])?; n_curves.max(1)],
        Some(ax) if ax.columns.len() == n_curves => ax
            .columns
            .iter()
            .map(|c| col(c))
            .collect::<Result<_, _>>()?,
        Some(ax) => {
            return Err(PlotError::Backend {
                plot,
                message: format!(
                    "x axis names {} columns for {n_curves} curves",
                    ax.columns.len()
                ),
            });
        }
    };
    let solid: Vec<(usize, &str)> = spec
        .series
        .iter()
        .map(|(c, l)| col(c).map(|i| (i, l.as_str())))
        .collect::<Result<_, _>>()?;
    let dashed: Vec<(usize, &str)> = spec
        .dashed
        .iter()
        .map(|(c, l)| col(c).map(|i| (i, l.as_str())))
        .collect::<Result<_, _>>()?;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(c, _) in solid.iter().chain(&dashed) {
        for v in trace.column(c).filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
    for &c in &x_cols {
        for v in trace.column(c).filter(|v| v.is_finite()) {
            t0 = t0.min(v);
            t1 = t1.max(v);
        }
    }
    if !(lo.is_finite() && hi.is_finite() && t0.is_finite()) || t1 <= t0 {
        return Err(PlotError::Empty { plot });
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.05
    };
    if spec.x_axis.is_some() {
        let xpad = 0.05 * (t1 - t0);
        t0 -= xpad;
        t1 += xpad;
    }
    let x_label = spec.x_axis.as_ref().map_or("t (s)", |a| a.label.as_str());
    let points = |k: usize, c: usize| -> Vec<(f64, f64)> {
        trace
            .column(x_cols[k])
            .zip(trace.column(c))
            .filter(|(x, v)| x.is_finite() && v.is_finite())
            .collect()
    };
    let backend_err = |e: String| PlotError::Backend {
        plot: plot.clone(),
        message: e,
    };
    let root = BitMapBackend::new(path, spec.size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| backend_err(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(&spec.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
        .map_err(|e| backend_err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(spec.y_label.as_str())
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| backend_err(e.to_string()))?;
    for (k, &(c, label)) in solid.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let pts = points(k, c);
        chart
            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
            .map_err(|e| backend_err(e.to_string()))?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    // dashed curves that pair one-to-one with the solid ones (references)
    // share their colours; other dashed curves (bounds) take the next ones
    let offset = if dashed.len() == solid.len() {
        0
    } else {
        solid.len()
    };
    for (k, &(c, label)) in dashed.iter().enumerate() {
        let color = COLORS[(k + offset) % COLORS.len()].mix(0.8);
        let pts = points(solid.len() + k, c);
        chart
            .draw_series(DashedLineSeries::new(pts, 6, 4, color.stroke_width(1)))
            .map_err(|e| backend_err(e.to_string()))?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(1))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(|e| backend_err(e.to_string()))?;
    root.present().map_err(|e| backend_err(e.to_string()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plots_a_trace_and_names_missing_columns() {
        let mut tr = Trace::new(
            vec![("t".into(), "s".into()), ("q".into(), "rad".into())],
            100,
        );
        for k in 0..100 {
            let t = k as f64 * 0.01;
            tr.push_row(&[t, t.sin()]);
        }
        let dir = std::env::temp_dir().join(format!("shri-plot-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let spec = PlotSpec {
            title: "sine".into(),
            y_label: "q (rad)".into(),
            series: vec![("q".into(), "q".into())],
            dashed: vec![],
            size: (400, 300),
            x_axis: None,
        };
        plot_png(&tr, &spec, &dir.join("sine.png")).unwrap();
        assert!(std::fs::metadata(dir.join("sine.png")).unwrap().len() > 1000);
        let bad = PlotSpec {
            series: vec![("nope".into(), "x".into())],
            ..spec.clone()
        };
        assert_eq!(
            plot_png(&tr, &bad, &dir.join("bad.png")).unwrap_err(),
            PlotError::UnknownColumn {
                plot: "sine".into(),
                column: "nope".into()
            }
        );
        // a path plot: q against the time column drawn as a curve
        let path = PlotSpec {
            x_axis: Some(XAxis {
                label: "t as x (s)".into(),
                columns: vec!["t".into()],
            }),
            ..spec.clone()
        };
        plot_png(&tr, &path, &dir.join("path.png")).unwrap();
        let wrong = PlotSpec {
            x_axis: Some(XAxis {
                label: "x".into(),
                columns: vec!["t".into(), "q".into()],
            }),
            ..spec
        };
        assert!(matches!(
            plot_png(&tr, &wrong, &dir.join("wrong.png")),
            Err(PlotError::Backend { .. })
        ));
    }
}
