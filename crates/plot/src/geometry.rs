//! Pixel geometry: ranges widened by reference lines, clipping, dashing
//! along the drawn length, data-to-pixel mappings and clipped strokes.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::render::{Chart, HGroup};

/// The pixel rectangle of a panel's plotting area, `(x0, y0, x1, y1)`.
pub(crate) type Rect = (f64, f64, f64, f64);

/// `[lo, hi]` widened by the reference lines near it (within 1.5 spans);
/// the lines further away are reported as off scale.
pub(crate) fn with_hlines(lo: f64, hi: f64, groups: &[HGroup]) -> (f64, f64) {
    let span = (hi - lo).max(lo.abs().max(hi.abs()) * 1e-3).max(1e-12);
    let (mut a, mut b) = (lo, hi);
    for v in groups.iter().flat_map(|g| &g.values) {
        if *v >= lo - 1.5 * span && *v <= hi + 1.5 * span {
            a = a.min(*v);
            b = b.max(*v);
        }
    }
    (a, b)
}

/// `[lo, hi]` padded by `frac` of the span (or around a constant).
pub(crate) fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    if hi > lo {
        let p = frac * (hi - lo);
        (lo - p, hi + p)
    } else {
        let p = lo.abs().max(1.0) * frac;
        (lo - p, hi + p)
    }
}

/// Clips the segment `a`–`b` to `r` (Liang–Barsky).
pub(crate) fn clip(a: (f64, f64), b: (f64, f64), r: Rect) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - r.0),
        (dx, r.2 - a.0),
        (-dy, a.1 - r.1),
        (dy, r.3 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// The visible runs of a pixel polyline inside `r`.
pub(crate) fn clip_runs(pts: &[(f64, f64)], r: Rect) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    if pts.len() == 1 {
        let p = pts[0];
        if p.0 >= r.0 && p.0 <= r.2 && p.1 >= r.1 && p.1 <= r.3 {
            runs.push(vec![p]);
        }
        return runs;
    }
    for w in pts.windows(2) {
        match clip(w[0], w[1], r) {
            Some((a, b)) => {
                let joined = cur
                    .last()
                    .is_some_and(|l| (l.0 - a.0).abs() < 1e-9 && (l.1 - a.1).abs() < 1e-9);
                if !joined {
                    if cur.len() >= 2 {
                        runs.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(a);
                }
                cur.push(b);
            }
            None => {
                if cur.len() >= 2 {
                    runs.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() >= 2 {
        runs.push(cur);
    }
    runs
}

/// The "on" pieces of `run` under the dash pattern `(on, off)` (pixels,
/// measured along the drawn length).
pub(crate) fn dash_run(run: &[(f64, f64)], (on, off): (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let period = on + off;
    let mut out = Vec::new();
    let Some(&first) = run.first() else {
        return out;
    };
    let mut cur = vec![first];
    let mut s = 0.0f64;
    for w in run.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let mut u = 0.0f64;
        while u < len - 1e-12 {
            let in_on = s < on;
            let to_boundary = if in_on { on - s } else { period - s };
            let step = to_boundary.min(len - u);
            u += step;
            s += step;
            let f = u / len;
            let p = (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
            if in_on {
                cur.push(p);
                if s >= on - 1e-9 {
                    out.push(std::mem::take(&mut cur));
                }
            } else if s >= period - 1e-9 {
                s = 0.0;
                cur = vec![p];
            }
        }
    }
    if cur.len() >= 2 {
        out.push(cur);
    }
    out
}

/// Maps data to pixels in a panel.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Mapping {
    pub(crate) rect: Rect,
    x: (f64, f64),
    y: (f64, f64),
}

impl Mapping {
    pub(crate) fn of(chart: &Chart<'_>, x: (f64, f64), y: (f64, f64)) -> Mapping {
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        Mapping {
            rect: (
                f64::from(xr.start),
                f64::from(yr.start),
                f64::from(xr.end - 1),
                f64::from(yr.end - 1),
            ),
            x,
            y,
        }
    }

    pub(crate) fn px(&self, (x, y): (f64, f64)) -> (f64, f64) {
        let r = self.rect;
        (
            r.0 + (x - self.x.0) / (self.x.1 - self.x.0) * (r.2 - r.0),
            r.3 - (y - self.y.0) / (self.y.1 - self.y.0) * (r.3 - r.1),
        )
    }
}

/// Pixel samples (every ≤ 3 px) of the visible part of a curve, for
/// scoring legend positions.
pub(crate) fn samples(m: &Mapping, pts: &[(f64, f64)], out: &mut Vec<(f64, f64)>) {
    let px: Vec<(f64, f64)> = pts.iter().map(|p| m.px(*p)).collect();
    for run in clip_runs(&px, m.rect) {
        out.push(run[0]);
        for w in run.windows(2) {
            let (a, b) = (w[0], w[1]);
            let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
            let k = (len / 3.0).ceil().max(1.0) as usize;
            for i in 1..=k {
                let f = i as f64 / k as f64;
                out.push((a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1)));
            }
        }
    }
}

pub(crate) fn to_i32(pts: &[(f64, f64)]) -> Vec<(i32, i32)> {
    pts.iter()
        .map(|p| (p.0.round() as i32, p.1.round() as i32))
        .collect()
}

/// Draws a pixel polyline clipped to `rect`, solid or dashed.
pub(crate) fn stroke(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    px: &[(f64, f64)],
    rect: Rect,
    style: ShapeStyle,
    dash: Option<(f64, f64)>,
) -> Result<(), String> {
    for run in clip_runs(px, rect) {
        let pieces = match dash {
            Some(d) if run.len() >= 2 => dash_run(&run, d),
            _ => vec![run],
        };
        for p in pieces {
            if p.len() >= 2 {
                root.draw(&PathElement::new(to_i32(&p), style))
                    .map_err(|e| e.to_string())?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dashes_follow_the_drawn_length_and_clipping_keeps_the_inside() {
        // a densely sampled line of length 26 px: dashes 8 on, 5 off
        let run: Vec<(f64, f64)> = (0..=260).map(|k| (k as f64 * 0.1, 0.0)).collect();
        let d = dash_run(&run, (8.0, 5.0));
        assert_eq!(d.len(), 2);
        assert!((d[0].last().unwrap().0 - 8.0).abs() < 1e-9);
        assert!((d[1][0].0 - 13.0).abs() < 1e-9);
        let r = clip_runs(
            &[(-10.0, 5.0), (20.0, 5.0), (30.0, 50.0)],
            (0.0, 0.0, 10.0, 10.0),
        );
        assert_eq!(r, vec![vec![(0.0, 5.0), (10.0, 5.0)]]);
    }
}
