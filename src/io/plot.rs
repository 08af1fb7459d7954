//! The sweep's picture: the best motion's tip path in task space with the target drawn
//! and the demonstrations' tip paths faded behind it, plus its joint angles over time.
//!
//! Three panels: side view (x forward, z up), top view (x forward, y left) and the joint
//! angles over time. The ball is drawn as its circle in each view (centre marked); the
//! obstacle as its box (side view: `[min_x, max_x] x [floor, height]`, with the margin as
//! a dashed line above the top; top view: the footprint), and the forearm (elbow -> tip)
//! at the time the measure was attained. The format follows the extension: `.svg` (with
//! titles and axis labels) or `.png` (the same drawing without text: this build has no
//! font rasteriser).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::measure::Motion;
use crate::task::Target;
use crate::{Error, Result};

/// What to draw.
#[derive(Debug, Clone, Copy)]
pub struct PlotInput<'a> {
    /// The target.
    pub target: &'a Target,
    /// The best motion.
    pub best: &'a Motion,
    /// The demonstrations' motions (faded).
    pub demos: &'a [Motion],
    /// Joint names, one per DoF.
    pub joint_names: &'a [String],
    /// Time at which the measure was attained (s), if any.
    pub measure_time: Option<f64>,
}

/// Picture size in pixels.
pub const SIZE: (u32, u32) = (1200, 900);

/// Draws [`PlotInput`] to `path` (`.png` or `.svg`).
/// Written to a temporary sibling and renamed into place ([`crate::io::atomic`]); `-`
/// writes the SVG text (or PNG bytes) to standard output.
pub fn plot(path: impl AsRef<Path>, input: &PlotInput<'_>) -> Result<()> {
    let path = path.as_ref();
    if crate::io::atomic::is_stdout(path) {
        return Err(Error::invalid(
            "--plot",
            "`-` (stdout) has no extension; name a .png or .svg file",
        ));
    }
    crate::io::atomic::replace_with(path, |tmp| plot_to(tmp, path, input))
}

/// Draws to `tmp`, naming `path` in errors.
fn plot_to(tmp: &Path, path: &Path, input: &PlotInput<'_>) -> Result<()> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let fail = |e: String| Error::io(path, std::io::Error::other(e));
    match ext.as_str() {
        "svg" => {
            let root = SVGBackend::new(tmp, SIZE).into_drawing_area();
            draw(&root, input, true).map_err(fail)?;
            root.present().map_err(|e| fail(e.to_string()))
        }
        "png" => {
            let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
            draw(&root, input, false).map_err(fail)?;
            root.present().map_err(|e| fail(e.to_string()))
        }
        _ => Err(Error::invalid(
            "--plot",
            format!("{}: expected a .png or .svg file name", path.display()),
        )),
    }
}

type Fallible = std::result::Result<(), String>;

fn s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Range of values with 8% padding (and a floor on the width).
fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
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

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    input: &PlotInput<'_>,
    text: bool,
) -> Fallible {
    root.fill(&WHITE).map_err(s)?;
    let (upper, lower) = root.split_vertically(SIZE.1 * 55 / 100);
    let views = upper.split_evenly((1, 2));
    // Side view (x, z), top view (x, y).
    for (panel, (axis, name)) in views.iter().zip([
        (2usize, "side view: x forward, z up (m)"),
        (1, "top view: x forward, y left (m)"),
    ]) {
        view(panel, input, axis, name, text)?;
    }
    joints(&lower, input, text)
}

fn target_points(target: &Target, axis: usize) -> Vec<(f64, f64)> {
    match target {
        Target::Ball(b) => {
            let c = b.position;
            vec![
                (c[0] - b.radius, c[axis] - b.radius),
                (c[0] + b.radius, c[axis] + b.radius),
            ]
        }
        Target::Obstacle(o) => {
            if axis == 2 {
                vec![
                    (o.footprint_min[0], o.height + o.margin),
                    (o.footprint_max[0], (o.height - 0.1).max(o.floor)),
                ]
            } else {
                vec![
                    (o.footprint_min[0], o.footprint_min[1]),
                    (o.footprint_max[0], o.footprint_max[1]),
                ]
            }
        }
    }
}

fn view<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    input: &PlotInput<'_>,
    axis: usize,
    name: &str,
    text: bool,
) -> Fallible {
    let mut pts: Vec<(f64, f64)> = input.best.tip.iter().map(|p| (p[0], p[axis])).collect();
    pts.extend(input.best.elbow.iter().map(|p| (p[0], p[axis])));
    for d in input.demos {
        pts.extend(d.tip.iter().map(|p| (p[0], p[axis])));
    }
    pts.extend(target_points(input.target, axis));
    let xr = range(pts.iter().map(|p| p.0));
    let yr = range(pts.iter().map(|p| p.1));
    let mut b = ChartBuilder::on(area);
    b.margin(12);
    if text {
        b.caption(name, ("sans-serif", 18))
            .x_label_area_size(30)
            .y_label_area_size(45);
    }
    let mut chart = b.build_cartesian_2d(xr.0..xr.1, yr.0..yr.1).map_err(s)?;
    if text {
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(s)?;
    } else {
        frame(&mut chart, xr, yr)?;
    }
    let faded = RGBColor(150, 150, 150).mix(0.35);
    for d in input.demos {
        chart
            .draw_series(LineSeries::new(
                d.tip.iter().map(|p| (p[0], p[axis])),
                faded.stroke_width(1),
            ))
            .map_err(s)?;
    }
    // Target.
    match input.target {
        Target::Ball(bl) => {
            let c = bl.position;
            let circle: Vec<(f64, f64)> = (0..=64)
                .map(|i| {
                    let a = i as f64 / 64.0 * std::f64::consts::TAU;
                    (c[0] + bl.radius * a.cos(), c[axis] + bl.radius * a.sin())
                })
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    circle.clone(),
                    RGBColor(255, 140, 0).mix(0.3),
                )))
                .map_err(s)?;
            chart
                .draw_series(LineSeries::new(
                    circle,
                    RGBColor(220, 100, 0).stroke_width(2),
                ))
                .map_err(s)?;
            chart
                .draw_series(std::iter::once(Cross::new(
                    (c[0], c[axis]),
                    5,
                    RGBColor(220, 100, 0).stroke_width(2),
                )))
                .map_err(s)?;
        }
        Target::Obstacle(o) => {
            let (x0, x1) = (o.footprint_min[0], o.footprint_max[0]);
            let (y0, y1) = if axis == 2 {
                (o.floor, o.height)
            } else {
                (o.footprint_min[1], o.footprint_max[1])
            };
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, y0), (x1, y1)],
                    RGBColor(120, 80, 40).mix(0.35).filled(),
                )))
                .map_err(s)?;
            chart
                .draw_series(LineSeries::new(
                    vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)],
                    RGBColor(120, 80, 40).stroke_width(2),
                ))
                .map_err(s)?;
            if axis == 2 && o.margin > 0.0 {
                let m = o.height + o.margin;
                let n = 12;
                for i in (0..n).step_by(2) {
                    let a = x0 + (x1 - x0) * i as f64 / n as f64;
                    let e = x0 + (x1 - x0) * (i + 1) as f64 / n as f64;
                    chart
                        .draw_series(LineSeries::new(
                            vec![(a, m), (e, m)],
                            RGBColor(120, 80, 40).stroke_width(1),
                        ))
                        .map_err(s)?;
                }
            }
        }
    }
    // Best path, start and end marks, forearm at the measure time.
    let blue = RGBColor(20, 80, 200);
    chart
        .draw_series(LineSeries::new(
            input.best.tip.iter().map(|p| (p[0], p[axis])),
            blue.stroke_width(3),
        ))
        .map_err(s)?;
    if let (Some(first), Some(last)) = (input.best.tip.first(), input.best.tip.last()) {
        chart
            .draw_series(std::iter::once(Circle::new(
                (first[0], first[axis]),
                5,
                blue.filled(),
            )))
            .map_err(s)?;
        chart
            .draw_series(std::iter::once(TriangleMarker::new(
                (last[0], last[axis]),
                7,
                blue.filled(),
            )))
            .map_err(s)?;
    }
    if let Some(t) = input.measure_time.filter(|t| t.is_finite()) {
        let tr = &input.best.trajectory.t;
        if let Some(k) =
            (0..tr.len()).min_by(|&a, &b| (tr[a] - t).abs().total_cmp(&(tr[b] - t).abs()))
        {
            let (e, p) = (input.best.elbow[k], input.best.tip[k]);
            chart
                .draw_series(LineSeries::new(
                    vec![(e[0], e[axis]), (p[0], p[axis])],
                    RED.stroke_width(3),
                ))
                .map_err(s)?;
            chart
                .draw_series(std::iter::once(Circle::new(
                    (e[0], e[axis]),
                    4,
                    RED.filled(),
                )))
                .map_err(s)?;
        }
    }
    Ok(())
}

/// A plain frame and quarter grid for text-less (PNG) panels.
fn frame<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    xr: (f64, f64),
    yr: (f64, f64),
) -> Fallible {
    let grid = RGBColor(230, 230, 230);
    for i in 1..4 {
        let x = xr.0 + (xr.1 - xr.0) * i as f64 / 4.0;
        let y = yr.0 + (yr.1 - yr.0) * i as f64 / 4.0;
        chart
            .draw_series(LineSeries::new(vec![(x, yr.0), (x, yr.1)], grid))
            .map_err(s)?;
        chart
            .draw_series(LineSeries::new(vec![(xr.0, y), (xr.1, y)], grid))
            .map_err(s)?;
    }
    chart
        .draw_series(LineSeries::new(
            vec![
                (xr.0, yr.0),
                (xr.1, yr.0),
                (xr.1, yr.1),
                (xr.0, yr.1),
                (xr.0, yr.0),
            ],
            BLACK.stroke_width(1),
        ))
        .map_err(s)?;
    Ok(())
}

fn joints<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    input: &PlotInput<'_>,
    text: bool,
) -> Fallible {
    let tr = &input.best.trajectory;
    let d = tr.dofs();
    let t_end = tr.t.last().copied().unwrap_or(1.0).max(1e-6);
    let yr = range(tr.positions.iter().copied());
    let mut b = ChartBuilder::on(area);
    b.margin(12);
    if text {
        b.caption("joint angles (rad) over time (s)", ("sans-serif", 18))
            .x_label_area_size(30)
            .y_label_area_size(45);
    }
    let mut chart = b.build_cartesian_2d(0.0..t_end, yr.0..yr.1).map_err(s)?;
    if text {
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(s)?;
    } else {
        frame(&mut chart, (0.0, t_end), yr)?;
    }
    for j in 0..d {
        let color = Palette99::pick(j).to_rgba();
        let series = chart
            .draw_series(LineSeries::new(
                tr.t.iter()
                    .zip(tr.positions.iter().skip(j).step_by(d))
                    .map(|(&t, &q)| (t, q)),
                color.stroke_width(2),
            ))
            .map_err(s)?;
        if text {
            let name = input
                .joint_names
                .get(j)
                .cloned()
                .unwrap_or_else(|| format!("q{}", j + 1));
            series.label(name).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        }
    }
    if let Some(t) = input.measure_time.filter(|t| t.is_finite()) {
        chart
            .draw_series(LineSeries::new(
                vec![(t, yr.0), (t, yr.1)],
                RED.mix(0.6).stroke_width(1),
            ))
            .map_err(s)?;
    }
    if text {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(s)?;
    }
    Ok(())
}
