//! Axis ticks: a linear axis with chosen tick values, "nice" steps, and
//! labels whose precision follows the step.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};

/// A linear axis with its own tick values (bold grid lines and labels) and
/// light sub-ticks.
pub(crate) struct TickAxis {
    pub(crate) lo: f64,
    pub(crate) hi: f64,
    pub(crate) bold: Vec<f64>,
    pub(crate) light: Vec<f64>,
}

impl Ranged for TickAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let f = (value - self.lo) / (self.hi - self.lo);
        (f64::from(limit.0) + f * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Nice ticks covering `[lo, hi]`: the values, the light sub-ticks and the
/// step.
pub(crate) fn nice_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, Vec<f64>, f64) {
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let (mult, sub) = match raw / mag {
        r if r <= 1.0 => (1.0, 5),
        r if r <= 2.0 => (2.0, 4),
        r if r <= 5.0 => (5.0, 5),
        _ => (10.0, 5),
    };
    let step = mult * mag;
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let ticks: Vec<f64> = (first..=last).map(|k| k as f64 * step).collect();
    let sstep = step / f64::from(sub);
    let light: Vec<f64> = ((lo / sstep).ceil() as i64..=(hi / sstep).floor() as i64)
        .map(|k| k as f64 * sstep)
        .collect();
    (ticks, light, step)
}

/// How the tick labels of an axis are written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum TickFormat {
    /// Fixed point with this many decimals.
    Fixed(usize),
    /// `m.mmme±x`: mantissa decimals and the shared exponent.
    Sci(usize, i32),
}

/// The fewest decimals that write multiples of `step` exactly.
pub(crate) fn decimals(step: f64) -> usize {
    (0..12)
        .find(|&d| {
            let s = step * 10f64.powi(d as i32);
            (s - s.round()).abs() < 1e-6 * s.max(1.0)
        })
        .unwrap_or(12)
}

pub(crate) fn tick_format(ticks: &[f64], step: f64) -> TickFormat {
    let max = ticks.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(step);
    if step < 1e-3 || max >= 1e5 {
        let e = max.log10().floor() as i32;
        TickFormat::Sci(decimals(step / 10f64.powi(e)), e)
    } else {
        TickFormat::Fixed(decimals(step))
    }
}

pub(crate) fn format_tick(v: f64, step: f64, f: TickFormat) -> String {
    if v.abs() < step * 1e-6 {
        return "0".into();
    }
    match f {
        TickFormat::Fixed(d) => format!("{v:.d$}"),
        TickFormat::Sci(d, e) => format!("{:.d$}e{e}", v / 10f64.powi(e)),
    }
}

/// A number for a caption: three significant digits.
pub(crate) fn short(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.2e}");
    }
    let d = (2 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.d$}");
    if s.starts_with("-0") && s.trim_start_matches(['-', '0', '.']).is_empty() {
        s[1..].to_owned()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_take_their_precision_from_the_step() {
        let (t, _, step) = nice_ticks(-0.004, 0.006, 8);
        let f = tick_format(&t, step);
        let labels: Vec<String> = t.iter().map(|v| format_tick(*v, step, f)).collect();
        assert!(labels.contains(&"0".to_string()), "{labels:?}");
        assert!(
            labels
                .iter()
                .all(|l| l != "-0" && l != "-0.0" && l != "0.0")
        );
        assert!(labels.contains(&"0.002".to_string()), "{labels:?}");
        // a tiny range: scientific notation
        let (t, _, step) = nice_ticks(-4e-9, 6e-9, 8);
        let f = tick_format(&t, step);
        assert!(matches!(f, TickFormat::Sci(_, -9)), "{f:?}");
        assert_eq!(format_tick(2e-9, step, f), "2e-9");
    }
}
