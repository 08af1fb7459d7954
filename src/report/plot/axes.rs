//! The axes every panel shares: a padded range around the values, the equal-aspect
//! ranges of the two task-space views (one metre as long across as up), the tick labels
//! and the grid.
//!
//! Range of values `lo..hi` (finite ones): width `w = max(hi - lo, 0.05)`, drawn as
//! `mid -+ 0.54 w` (8% padding each side). Equal aspect on a `W x H` px area: metres per
//! pixel `m = max(w_x / W, w_y / H)`, each axis `centre -+ m W / 2` (resp. `H`). A tick at
//! step `h` gets `clamp(ceil(-log10 h), 0, 4)` decimals and never reads `-0`.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::{s, Fallible};

/// Margin around a chart, px.
pub(super) const MARGIN: u32 = 12;
/// Height of the x tick-label band, px.
pub(super) const X_LABELS: u32 = 30;
/// Width of the y tick-label band, px.
pub(super) const Y_LABELS: u32 = 52;

/// A chart with f64 axes, as every panel draws it.
pub(super) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Range of values with 8% padding (and a floor on the width).
pub(super) fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let w = (hi - lo).max(0.05);
    let mid = 0.5 * (lo + hi);
    (mid - 0.54 * w, mid + 0.54 * w)
}

/// A tick label with as many decimals as a step of `step` needs, never `-0`.
pub(super) fn tick(v: f64, step: f64) -> String {
    let dec = if step > 0.0 && step.is_finite() {
        (-step.log10()).ceil().clamp(0.0, 4.0) as usize
    } else {
        2
    };
    let t = format!("{v:.dec$}");
    if t.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        t.trim_start_matches('-').to_string()
    } else {
        t
    }
}

/// Ranges around `pts` with equal metres per pixel on a `w x h` px plotting area.
pub(super) fn equal_aspect(pts: &[(f64, f64)], w: f64, h: f64) -> ((f64, f64), (f64, f64)) {
    let xr = range(pts.iter().map(|p| p.0));
    let yr = range(pts.iter().map(|p| p.1));
    let per_px = ((xr.1 - xr.0) / w).max((yr.1 - yr.0) / h);
    let (cx, cy) = (0.5 * (xr.0 + xr.1), 0.5 * (yr.0 + yr.1));
    (
        (cx - 0.5 * per_px * w, cx + 0.5 * per_px * w),
        (cy - 0.5 * per_px * h, cy + 0.5 * per_px * h),
    )
}

/// The light grid and the tick labels (`xs`, `ys`: the label steps their decimals follow).
pub(super) fn draw_mesh<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    xs: f64,
    ys: f64,
) -> Fallible {
    let xf = move |v: &f64| tick(*v, xs);
    let yf = move |v: &f64| tick(*v, ys);
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_never_read_minus_zero() {
        assert_eq!(tick(-0.0001, 0.05), "0.00");
        assert_eq!(tick(-0.0, 0.5), "0.0");
        assert_eq!(tick(-0.25, 0.05), "-0.25");
        assert_eq!(tick(3.0, 2.0), "3");
    }

    #[test]
    fn equal_aspect_has_one_scale() {
        let (x, y) = equal_aspect(&[(0.0, 0.0), (1.0, 0.1)], 400.0, 200.0);
        let (sx, sy) = ((x.1 - x.0) / 400.0, (y.1 - y.0) / 200.0);
        assert!((sx - sy).abs() < 1e-12 && x.0 <= 0.0 && x.1 >= 1.0);
    }
}
