//! PNG plots of a [`Trace`], in the style of the thesis's
//! figures: signals against time, optional bound curves (dashed), constant
//! reference lines, a title, axis labels with units and a legend. Text uses
//! DejaVu Sans embedded in the binary (the `dejavu` crate), so no system
//! font library is needed.
//!
//! Drawing rules applied to every figure:
//! - the legend goes where it hides the fewest drawn samples (a corner of a
//!   panel), or beside the plot when every corner would hide data;
//! - a time plot whose values after the first 5 % of the run span less than
//!   a fifth of the full range (a start-up spike) gets a second panel below,
//!   zoomed to that range and saying so; the top panel keeps the full range;
//! - a solid series that coincides with an earlier one is drawn dashed on
//!   top of it (the earlier one wider), so neither hides the other;
//! - tick labels take their precision from the tick step (scientific
//!   notation for tiny or huge steps), never "-0";
//! - dashed curves are dashed in the legend too; dashes follow the drawn
//!   length, so densely sampled curves are dashed evenly.
//!
//! ```no_run
//! use shri_plant::Trace;
//! use shri_plot::{PlotSpec, plot_png};
//!
//! let mut trace = Trace::new(vec![("t".into(), "s".into()), ("q".into(), "rad".into())], 100);
//! for k in 0..100 {
//!     let t = 0.01 * k as f64;
//!     trace.push_row(&[t, t.sin()]);
//! }
//! let spec = PlotSpec {
//!     title: "q(t)".into(),
//!     y_label: "q (rad)".into(),
//!     series: vec![("q".into(), "q".into())],
//!     ..PlotSpec::default()
//! }
//! .with_limit(1.0, "±1 rad");
//! plot_png(&trace, &spec, std::path::Path::new("q.png"))?;
//! # Ok::<(), shri_plot::PlotError>(())
//! ```

mod geometry;
mod render;
mod ticks;

pub use render::plot_png;

use shri_plant::Trace;

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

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
    /// Size in pixels (a figure with a zoom panel is drawn taller).
    pub size: (u32, u32),
    /// The horizontal axis: time (`None`) or trace columns, for a path plot
    /// such as an end-effector trajectory in the plane.
    pub x_axis: Option<XAxis>,
    /// Constant horizontal reference lines (value, legend label), drawn thin
    /// and dashed: limits such as `±u_M`. Lines sharing a label share one
    /// legend entry and colour; an empty label gives no legend entry.
    pub hlines: Vec<(f64, String)>,
}

impl Default for PlotSpec {
    fn default() -> Self {
        PlotSpec {
            title: String::new(),
            y_label: String::new(),
            series: Vec::new(),
            dashed: Vec::new(),
            size: (900, 450),
            x_axis: None,
            hlines: Vec::new(),
        }
    }
}

impl PlotSpec {
    /// `±value` as two reference lines sharing `label`.
    #[must_use]
    pub fn with_limit(mut self, value: f64, label: impl Into<String>) -> Self {
        let label = label.into();
        self.hlines.push((value, label.clone()));
        self.hlines.push((-value, label));
        self
    }

    /// One reference line at `value`.
    #[must_use]
    pub fn with_hline(mut self, value: f64, label: impl Into<String>) -> Self {
        self.hlines.push((value, label.into()));
        self
    }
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
