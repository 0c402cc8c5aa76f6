//! Drawing a figure: curves and reference lines from the trace, the
//! optional zoom panel, the legend's placement, and the PNG.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::geometry::{Mapping, padded, samples, stroke, with_hlines};
use crate::ticks::{TickAxis, TickFormat, format_tick, nice_ticks, short, tick_format};
use crate::{PlotError, PlotSpec, Trace};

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

const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
];

/// Colours of the reference-line groups.
const HLINE_COLORS: [RGBColor; 4] = [
    RGBColor(60, 60, 60),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
];

/// Dash pattern (on, off) in pixels of dashed series, of solid series drawn
/// over an identical earlier one, and of reference lines.
const DASH: (f64, f64) = (8.0, 5.0);
const DASH_OVER: (f64, f64) = (10.0, 7.0);
const DASH_HLINE: (f64, f64) = (4.0, 4.0);

pub(crate) type Chart<'a> = ChartContext<'a, BitMapBackend<'a>, Cartesian2d<TickAxis, TickAxis>>;

/// A curve to draw, in data coordinates.
struct Curve {
    pts: Vec<(f64, f64)>,
    label: String,
    color: RGBColor,
    width: u32,
    dash: Option<(f64, f64)>,
    start_marker: bool,
}

/// One group of reference lines (same label).
pub(crate) struct HGroup {
    pub(crate) values: Vec<f64>,
    label: String,
    color: RGBColor,
}

/// One panel: its y range, ticks and optional caption.
struct Panel {
    y: (f64, f64),
    caption: Option<String>,
    x_desc: bool,
}

/// One legend entry: its label and sample.
enum Sample {
    Line(RGBColor, u32, Option<(f64, f64)>),
    Marker,
}

const LEGEND_FONT: u32 = 14;
const LEGEND_ROW: i32 = 19;
const LEGEND_SAMPLE: i32 = 28;

/// Splits `area` into the panels and builds their charts (nothing drawn);
/// each with the area of its caption, if any.
#[allow(clippy::type_complexity)]
fn build_charts<'a>(
    area: &DrawingArea<BitMapBackend<'a>, Shift>,
    panels: &[Panel],
    x: (f64, f64),
    x_ticks: &(Vec<f64>, Vec<f64>, f64),
    y_ticks: &[(Vec<f64>, Vec<f64>, f64)],
    y_area: u32,
) -> Result<Vec<(Chart<'a>, Option<DrawingArea<BitMapBackend<'a>, Shift>>)>, String> {
    let areas = if panels.len() == 2 {
        let h = area.dim_in_pixel().1;
        let (a, b) = area.split_vertically((f64::from(h) * 0.42) as i32);
        vec![a, b]
    } else {
        vec![area.clone()]
    };
    let mut out = Vec::new();
    for ((p, a), yt) in panels.iter().zip(areas).zip(y_ticks) {
        let (cap, rest) = if p.caption.is_some() {
            let (c, r) = a.split_vertically(26);
            (Some(c), r)
        } else {
            (None, a)
        };
        let chart = ChartBuilder::on(&rest)
            .margin(10)
            .margin_right(18)
            .x_label_area_size(if p.x_desc { 44 } else { 26 })
            .y_label_area_size(y_area)
            .build_cartesian_2d(
                TickAxis {
                    lo: x.0,
                    hi: x.1,
                    bold: x_ticks.0.clone(),
                    light: x_ticks.1.clone(),
                },
                TickAxis {
                    lo: p.y.0,
                    hi: p.y.1,
                    bold: yt.0.clone(),
                    light: yt.1.clone(),
                },
            )
            .map_err(|e| e.to_string())?;
        out.push((chart, cap));
    }
    Ok(out)
}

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
    let points = |k: usize, c: usize| -> Vec<(f64, f64)> {
        trace
            .column(x_cols[k])
            .zip(trace.column(c))
            .filter(|(x, v)| x.is_finite() && v.is_finite())
            .collect()
    };
    let is_path = spec.x_axis.is_some();
    let mut curves: Vec<Curve> = Vec::new();
    for (k, &(c, label)) in solid.iter().enumerate() {
        curves.push(Curve {
            pts: points(k, c),
            label: label.to_owned(),
            color: COLORS[k % COLORS.len()],
            width: 2,
            dash: None,
            start_marker: is_path,
        });
    }
    // dashed curves that pair one-to-one with the solid ones (references of
    // a time plot) share their colours; other dashed curves (bounds, and
    // every curve of a path plot) take the next ones
    let offset = if !is_path && dashed.len() == solid.len() {
        0
    } else {
        solid.len()
    };
    for (k, &(c, label)) in dashed.iter().enumerate() {
        curves.push(Curve {
            pts: points(solid.len() + k, c),
            label: label.to_owned(),
            color: COLORS[(k + offset) % COLORS.len()],
            width: 2,
            dash: Some(DASH),
            start_marker: false,
        });
    }
    let mut groups: Vec<HGroup> = Vec::new();
    for (v, l) in spec.hlines.iter().filter(|(v, _)| v.is_finite()) {
        if let Some(g) = groups.iter_mut().find(|g| g.label == *l) {
            g.values.push(*v);
        } else {
            let color = HLINE_COLORS[groups.len() % HLINE_COLORS.len()];
            groups.push(HGroup {
                values: vec![*v],
                label: l.clone(),
                color,
            });
        }
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in curves.iter().flat_map(|c| &c.pts) {
        lo = lo.min(p.1);
        hi = hi.max(p.1);
        t0 = t0.min(p.0);
        t1 = t1.max(p.0);
    }
    if !(lo.is_finite() && hi.is_finite() && t0.is_finite()) || t1 <= t0 {
        return Err(PlotError::Empty { plot });
    }
    if is_path {
        let xpad = 0.05 * (t1 - t0);
        t0 -= xpad;
        t1 += xpad;
    }
    let (flo, fhi) = with_hlines(lo, hi, &groups);
    let full = padded(flo, fhi, 0.05);
    // a start-up spike: the values after the first 5 % of the run span
    // less than a fifth of the full range
    let zoom = if is_path || hi <= lo {
        None
    } else {
        let cut = t0 + 0.05 * (t1 - t0);
        let (mut rlo, mut rhi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in curves.iter().flat_map(|c| &c.pts).filter(|p| p.0 >= cut) {
            rlo = rlo.min(p.1);
            rhi = rhi.max(p.1);
        }
        if rlo.is_finite() && rhi - rlo < 0.2 * (hi - lo) {
            let (a, b) = with_hlines(rlo, rhi, &groups);
            let z = padded(a, b, 0.08);
            let t_out = curves
                .iter()
                .flat_map(|c| &c.pts)
                .filter(|p| p.1 < z.0 || p.1 > z.1)
                .fold(t0, |m, p| m.max(p.0));
            (z.1 - z.0 < 0.5 * (full.1 - full.0)).then(|| {
                (
                    z,
                    format!(
                        "zoom: y clipped to [{}, {}]; the start-up spike (t ≤ {} s) is off scale here, full range above",
                        short(z.0),
                        short(z.1),
                        short(t_out)
                    ),
                )
            })
        } else {
            None
        }
    };
    let mut panels = vec![Panel {
        y: full,
        caption: None,
        x_desc: zoom.is_none(),
    }];
    let mut size = spec.size;
    if let Some((z, caption)) = zoom {
        panels.push(Panel {
            y: z,
            caption: Some(caption),
            x_desc: true,
        });
        size.1 = (f64::from(size.1) * 1.6) as u32;
    }
    let x_label = spec.x_axis.as_ref().map_or("t (s)", |a| a.label.as_str());
    let backend_err = |e: String| PlotError::Backend {
        plot: plot.clone(),
        message: e,
    };
    // drawn into memory and written by `png` (plotters' own file output
    // goes through the `image` crate and its decoders, which a plot writer
    // does not need)
    let mut pixels = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| backend_err(e.to_string()))?;
        // the title, shrunk to fit
        let mut title_size = 22;
        while title_size > 13
            && root
                .estimate_text_size(
                    &spec.title,
                    &("sans-serif", title_size).into_text_style(&root),
                )
                .map_or(0, |s| s.0)
                + 24
                > size.0
        {
            title_size -= 1;
        }
        let area = root
            .titled(&spec.title, ("sans-serif", title_size))
            .map_err(|e| backend_err(e.to_string()))?;
        // ticks
        let x_ticks = nice_ticks(t0, t1, 10);
        let x_fmt = tick_format(&x_ticks.0, x_ticks.2);
        let panel_h = |p: &Panel| {
            let total = f64::from(area.dim_in_pixel().1);
            let h = if panels.len() == 2 {
                if p.caption.is_some() {
                    total * 0.58 - 26.0
                } else {
                    total * 0.42
                }
            } else {
                total
            };
            h - if p.x_desc { 64.0 } else { 46.0 }
        };
        let y_ticks: Vec<(Vec<f64>, Vec<f64>, f64)> = panels
            .iter()
            .map(|p| nice_ticks(p.y.0, p.y.1, ((panel_h(p) / 42.0) as usize).clamp(3, 10)))
            .collect();
        let y_fmts: Vec<TickFormat> = y_ticks.iter().map(|t| tick_format(&t.0, t.2)).collect();
        let tick_style = ("sans-serif", 14).into_text_style(&root);
        let mut tick_w = 0;
        for (t, f) in y_ticks.iter().zip(&y_fmts) {
            for v in &t.0 {
                let s = format_tick(*v, t.2, *f);
                tick_w = tick_w.max(root.estimate_text_size(&s, &tick_style).map_or(0, |s| s.0));
            }
        }
        let y_area = tick_w + 36;
        // the legend's entries and size
        let mut entries: Vec<(String, Sample)> = Vec::new();
        for g in groups.iter().filter(|g| !g.label.is_empty()) {
            let off = g.values.iter().all(|v| *v < full.0 || *v > full.1);
            let label = if off {
                format!("{} (off scale)", g.label)
            } else {
                g.label.clone()
            };
            entries.push((label, Sample::Line(g.color, 1, Some(DASH_HLINE))));
        }
        // coincident solid series: the later one dashed over the earlier one;
        // "coincident" = within 1.5 px for half of the samples, at the finest
        // panel's scale
        {
            let p = panels.last().map_or(full, |p| p.y);
            let h = panel_h(panels.last().unwrap_or(&panels[0])).max(50.0);
            let w = f64::from(size.0) - f64::from(y_area) - 30.0;
            let (tx, ty) = (1.5 * (t1 - t0) / w, 1.5 * (p.1 - p.0) / h);
            for k in 1..solid.len() {
                for j in 0..k {
                    let (a, b) = (&curves[j].pts, &curves[k].pts);
                    if a.len() != b.len() || a.is_empty() || curves[j].dash.is_some() {
                        continue;
                    }
                    let close = a
                        .iter()
                        .zip(b)
                        .filter(|(p, q)| (p.0 - q.0).abs() <= tx && (p.1 - q.1).abs() <= ty)
                        .count();
                    if 2 * close >= a.len() {
                        let over = curves[j].label.clone();
                        curves[j].width = 4;
                        let c = &mut curves[k];
                        c.dash = Some(DASH_OVER);
                        if !c.label.is_empty() {
                            c.label = format!("{} (dashed: overlaps {over})", c.label);
                        }
                        break;
                    }
                }
            }
        }
        let mut curve_entries: Vec<(String, Sample)> = curves
            .iter()
            .filter(|c| !c.label.is_empty())
            .map(|c| {
                (
                    c.label.clone(),
                    Sample::Line(c.color, c.width.min(3), c.dash),
                )
            })
            .collect();
        curve_entries.append(&mut entries);
        let mut entries = curve_entries;
        if is_path && !solid.is_empty() {
            entries.push(("start of each path".into(), Sample::Marker));
        }
        let legend_style = ("sans-serif", LEGEND_FONT).into_text_style(&root);
        let text_w = entries
            .iter()
            .map(|(l, _)| root.estimate_text_size(l, &legend_style).map_or(0, |s| s.0))
            .max()
            .unwrap_or(0);
        let lw = 8.0 + f64::from(LEGEND_SAMPLE) + 8.0 + f64::from(text_w) + 10.0;
        let lh = 8.0 + f64::from(LEGEND_ROW) * entries.len() as f64;
        let mut charts = build_charts(&area, &panels, (t0, t1), &x_ticks, &y_ticks, y_area)
            .map_err(&backend_err)?;
        let maps = |charts: &[(Chart<'_>, Option<DrawingArea<BitMapBackend<'_>, Shift>>)]| {
            charts
                .iter()
                .zip(&panels)
                .map(|((c, _), p)| Mapping::of(c, (t0, t1), p.y))
                .collect::<Vec<_>>()
        };
        let mut mappings = maps(&charts);
        // where the legend hides the fewest samples
        let mut legend_at: Option<(f64, f64)> = None;
        if !entries.is_empty() {
            let mut best: Option<(usize, (f64, f64))> = None;
            let mut total = 0;
            for m in &mappings {
                let mut s = Vec::new();
                for c in &curves {
                    samples(m, &c.pts, &mut s);
                }
                // reference lines are constant: the legend may cover a piece
                total += s.len();
                let r = m.rect;
                if lw > r.2 - r.0 - 12.0 || lh > r.3 - r.1 - 12.0 {
                    continue;
                }
                let mid = 0.5 * (r.0 + r.2 - lw);
                for pos in [
                    (r.2 - lw - 6.0, r.1 + 6.0),
                    (r.0 + 6.0, r.1 + 6.0),
                    (r.2 - lw - 6.0, r.3 - lh - 6.0),
                    (r.0 + 6.0, r.3 - lh - 6.0),
                    (mid, r.1 + 6.0),
                    (mid, r.3 - lh - 6.0),
                    // the middle (the inside of a closed path)
                    (mid, 0.5 * (r.1 + r.3 - lh)),
                ] {
                    let hidden = s
                        .iter()
                        .filter(|p| {
                            p.0 >= pos.0 - 3.0
                                && p.0 <= pos.0 + lw + 3.0
                                && p.1 >= pos.1 - 3.0
                                && p.1 <= pos.1 + lh + 3.0
                        })
                        .count();
                    if best.is_none_or(|(b, _)| hidden < b) {
                        best = Some((hidden, pos));
                    }
                }
            }
            match best {
                Some((hidden, pos)) if hidden as f64 <= 0.004 * total as f64 => {
                    legend_at = Some(pos);
                }
                _ => {
                    // beside the plot: rebuild the panels narrower
                    let w = area.dim_in_pixel().0;
                    let keep = (f64::from(w) - lw - 14.0).max(f64::from(w) * 0.5);
                    let (left, _) = area.split_horizontally(keep as i32);
                    charts = build_charts(&left, &panels, (t0, t1), &x_ticks, &y_ticks, y_area)
                        .map_err(&backend_err)?;
                    mappings = maps(&charts);
                    legend_at = Some((keep + 2.0, mappings[0].rect.1));
                }
            }
        }
        // axes, grid and captions
        let fx = move |v: &f64| format_tick(*v, x_ticks.2, x_fmt);
        for (((chart, cap), p), (yt, yf)) in charts
            .iter_mut()
            .zip(&panels)
            .zip(y_ticks.iter().zip(&y_fmts))
        {
            let (step, f) = (yt.2, *yf);
            let fy = move |v: &f64| format_tick(*v, step, f);
            let mut mesh = chart.configure_mesh();
            mesh.y_desc(spec.y_label.as_str())
                .label_style(("sans-serif", 14))
                .axis_desc_style(("sans-serif", 15))
                .x_label_formatter(&fx)
                .y_label_formatter(&fy)
                .light_line_style(RGBColor(232, 232, 232))
                .bold_line_style(RGBColor(200, 200, 200));
            if p.x_desc {
                mesh.x_desc(x_label);
            }
            mesh.draw().map_err(|e| backend_err(e.to_string()))?;
            if let (Some(cap), Some(text)) = (cap, &p.caption) {
                cap.titled(text, ("sans-serif", 15))
                    .map_err(|e| backend_err(e.to_string()))?;
            }
        }
        // curves, then reference lines, then markers
        for m in &mappings {
            for c in &curves {
                let px: Vec<(f64, f64)> = c.pts.iter().map(|p| m.px(*p)).collect();
                stroke(&root, &px, m.rect, c.color.stroke_width(c.width), c.dash)
                    .map_err(&backend_err)?;
            }
            for g in &groups {
                for v in &g.values {
                    let px = [m.px((t0, *v)), m.px((t1, *v))];
                    stroke(
                        &root,
                        &px,
                        m.rect,
                        g.color.stroke_width(1),
                        Some(DASH_HLINE),
                    )
                    .map_err(&backend_err)?;
                }
            }
            for c in curves.iter().filter(|c| c.start_marker) {
                if let Some(p) = c.pts.first().map(|p| m.px(*p)) {
                    let q = (p.0.round() as i32, p.1.round() as i32);
                    root.draw(&Circle::new(q, 5, c.color.filled()))
                        .map_err(|e| backend_err(e.to_string()))?;
                    root.draw(&Circle::new(q, 5, BLACK.stroke_width(1)))
                        .map_err(|e| backend_err(e.to_string()))?;
                }
            }
        }
        // the legend
        if let Some((x, y)) = legend_at {
            let (xi, yi) = (x.round() as i32, y.round() as i32);
            let (wi, hi) = (lw.round() as i32, lh.round() as i32);
            root.draw(&Rectangle::new(
                [(xi, yi), (xi + wi, yi + hi)],
                WHITE.mix(0.9).filled(),
            ))
            .map_err(|e| backend_err(e.to_string()))?;
            root.draw(&Rectangle::new(
                [(xi, yi), (xi + wi, yi + hi)],
                RGBColor(80, 80, 80).stroke_width(1),
            ))
            .map_err(|e| backend_err(e.to_string()))?;
            let everywhere = (0.0, 0.0, f64::from(size.0), f64::from(size.1));
            for (i, (label, sample)) in entries.iter().enumerate() {
                let cy = yi + 4 + LEGEND_ROW * i as i32 + LEGEND_ROW / 2;
                let sx = xi + 8;
                match sample {
                    Sample::Line(color, w, dash) => {
                        let px = [
                            (f64::from(sx), f64::from(cy)),
                            (f64::from(sx + LEGEND_SAMPLE), f64::from(cy)),
                        ];
                        stroke(&root, &px, everywhere, color.stroke_width(*w), *dash)
                            .map_err(&backend_err)?;
                    }
                    Sample::Marker => {
                        let q = (sx + LEGEND_SAMPLE / 2, cy);
                        root.draw(&Circle::new(q, 5, RGBColor(150, 150, 150).filled()))
                            .map_err(|e| backend_err(e.to_string()))?;
                        root.draw(&Circle::new(q, 5, BLACK.stroke_width(1)))
                            .map_err(|e| backend_err(e.to_string()))?;
                    }
                }
                root.draw(&Text::new(
                    label.clone(),
                    (sx + LEGEND_SAMPLE + 8, cy),
                    ("sans-serif", LEGEND_FONT)
                        .into_font()
                        .color(&BLACK)
                        .pos(Pos::new(HPos::Left, VPos::Center)),
                ))
                .map_err(|e| backend_err(e.to_string()))?;
            }
        }
        root.present().map_err(|e| backend_err(e.to_string()))?;
    }
    write_png(path, size, &pixels).map_err(backend_err)
}

/// `rgb` (8-bit RGB rows, top first) as a PNG file at `path`.
fn write_png(path: &Path, (width, height): (u32, u32), rgb: &[u8]) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder
        .write_header()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    writer
        .write_image_data(rgb)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    writer
        .finish()
        .map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::XAxis;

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
            ..PlotSpec::default()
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

    #[test]
    fn a_start_up_spike_gets_a_zoom_panel_and_reference_lines_draw() {
        let mut tr = Trace::new(
            vec![
                ("t".into(), "s".into()),
                ("u".into(), "V".into()),
                ("v".into(), "V".into()),
            ],
            1000,
        );
        for k in 0..1000 {
            let t = k as f64 * 0.01;
            let u = 200.0 * (-20.0 * t).exp() + 0.5 * t.sin();
            tr.push_row(&[t, u, u]);
        }
        let dir = std::env::temp_dir().join(format!("shri-plot-zoom-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let spec = PlotSpec {
            title: "spike".into(),
            y_label: "u (V)".into(),
            series: vec![("u".into(), "u".into()), ("v".into(), "v".into())],
            ..PlotSpec::default()
        }
        .with_limit(30.0, "±u_M");
        plot_png(&tr, &spec, &dir.join("spike.png")).unwrap();
        let png = std::fs::read(dir.join("spike.png")).unwrap();
        // the PNG header's height: the zoom panel makes the figure taller
        let h = u32::from_be_bytes([png[20], png[21], png[22], png[23]]);
        assert_eq!(h, 720);
    }
}
