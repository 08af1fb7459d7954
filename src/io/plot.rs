//! The sweep's picture: the best motion's tip path in task space with the target drawn
//! and the demonstrations' tip paths faded behind it, plus its joint angles over time.
//!
//! Three panels: side view (x forward, z up), top view (x forward, y left), both at
//! **equal aspect** (one metre is as long across as up), and the joint angles over time.
//! The ball is drawn as its circle in each view (centre marked); the obstacle as its box
//! (side view: `[min_x, max_x] x [floor, height]`, with the margin as a dashed line above
//! the top; top view: its footprint). At the time the measure was attained the arm is
//! drawn: the upper arm (every link from the base to the elbow point, when the arm is
//! given) and the forearm (elbow to tip). A legend row under the two views names every
//! mark (path, start, end, ball or box, the hit or least clearance, upper arm and
//! forearm then, the demonstrations); the joints' legend sits to the right of their curves, off them. Tick
//! labels never read `-0.0`. The format follows the extension: `.svg`, or `.png` with the
//! same text, rasterised from the embedded DejaVu Sans subset (`src/io/fonts/`, its
//! licence beside it). With several targets the caller writes one figure per target.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::arm::Arm;
use crate::measure::Motion;
use crate::task::Target;
use crate::{Error, Result};

/// The embedded font (DejaVu Sans, subset; `src/io/fonts/README`).
const FONT: &[u8] = include_bytes!("fonts/DejaVuSans-subset.ttf");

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
    /// The arm, to draw every link of the upper arm at the hit (`None`: the forearm only).
    pub arm: Option<&'a Arm>,
}

/// Picture size in pixels.
pub const SIZE: (u32, u32) = (1200, 900);

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The embedded file is a valid TrueType font (a unit test loads it).
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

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
    register_font();
    match ext.as_str() {
        "svg" => {
            let root = SVGBackend::new(tmp, SIZE).into_drawing_area();
            draw(&root, input).map_err(fail)?;
            root.present().map_err(|e| fail(e.to_string()))
        }
        "png" => {
            let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
            draw(&root, input).map_err(fail)?;
            root.present().map_err(|e| fail(e.to_string()))
        }
        _ => Err(Error::invalid(
            "--plot",
            format!("{}: expected a .png or .svg file name", path.display()),
        )),
    }
}

/// The SVG text of the figure (for tests and callers that embed it).
pub fn svg_string(input: &PlotInput<'_>) -> Result<String> {
    register_font();
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, SIZE).into_drawing_area();
        draw(&root, input).map_err(|e| Error::invalid("plot", e))?;
        root.present()
            .map_err(|e| Error::invalid("plot", e.to_string()))?;
    }
    Ok(out)
}

/// The figure as RGB pixels, `SIZE.0 * SIZE.1 * 3` bytes (what a `.png` holds).
pub fn rgb_pixels(input: &PlotInput<'_>) -> Result<Vec<u8>> {
    register_font();
    let mut buf = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        draw(&root, input).map_err(|e| Error::invalid("plot", e))?;
        root.present()
            .map_err(|e| Error::invalid("plot", e.to_string()))?;
    }
    Ok(buf)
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

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, input: &PlotInput<'_>) -> Fallible {
    root.fill(&WHITE).map_err(s)?;
    let (upper, lower) = root.split_vertically(SIZE.1 * 57 / 100);
    let (views_area, legend_area) = upper.split_vertically(SIZE.1 * 57 / 100 - 46);
    let views = views_area.split_evenly((1, 2));
    // Side view (x, z), top view (x, y).
    for (panel, (axis, name)) in views.iter().zip([
        (2usize, "side view: x forward, z up (m)"),
        (1, "top view: x forward, y left (m)"),
    ]) {
        view(panel, input, axis, name)?;
    }
    legend_row(&legend_area, input)?;
    joints(&lower, input)
}

/// A tick label with as many decimals as a step of `step` needs, never `-0`.
fn tick(v: f64, step: f64) -> String {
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

const BLUE: RGBColor = RGBColor(20, 80, 200);
const BALL: RGBColor = RGBColor(220, 100, 0);
const BOX: RGBColor = RGBColor(120, 80, 40);
const UPPER: RGBColor = RGBColor(30, 150, 70);
const FOREARM: RGBColor = RGBColor(210, 20, 30);
const DEMO: RGBColor = RGBColor(150, 150, 150);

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

/// The sample where the measure was attained.
fn hit_index(input: &PlotInput<'_>) -> Option<usize> {
    let t = input.measure_time.filter(|t| t.is_finite())?;
    let tr = &input.best.trajectory.t;
    (0..tr.len()).min_by(|&a, &b| (tr[a] - t).abs().total_cmp(&(tr[b] - t).abs()))
}

/// The arm at sample `k`: `(upper arm points base..elbow, forearm elbow..tip)`.
fn arm_at(input: &PlotInput<'_>, k: usize) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let (e, p) = (input.best.elbow[k], input.best.tip[k]);
    let Some(arm) = input
        .arm
        .filter(|a| a.dof() == input.best.trajectory.dofs())
    else {
        return (Vec::new(), vec![e, p]);
    };
    let pts = crate::io::view::stick_points(
        arm,
        input.best.trajectory.position(k),
        &crate::io::view::stick_links(arm),
    );
    let near = |a: &[f64; 3]| (0..3).all(|i| (a[i] - e[i]).abs() < 1e-9);
    match pts.iter().position(near) {
        Some(i) => (pts[..=i].to_vec(), pts[i..].to_vec()),
        None => (pts, vec![e, p]),
    }
}

/// Ranges around `pts` with equal metres per pixel on a `w x h` px plotting area.
fn equal_aspect(pts: &[(f64, f64)], w: f64, h: f64) -> ((f64, f64), (f64, f64)) {
    let xr = range(pts.iter().map(|p| p.0));
    let yr = range(pts.iter().map(|p| p.1));
    let per_px = ((xr.1 - xr.0) / w).max((yr.1 - yr.0) / h);
    let (cx, cy) = (0.5 * (xr.0 + xr.1), 0.5 * (yr.0 + yr.1));
    (
        (cx - 0.5 * per_px * w, cx + 0.5 * per_px * w),
        (cy - 0.5 * per_px * h, cy + 0.5 * per_px * h),
    )
}

const MARGIN: u32 = 12;
const X_LABELS: u32 = 30;
const Y_LABELS: u32 = 52;

fn view<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    input: &PlotInput<'_>,
    axis: usize,
    name: &str,
) -> Fallible {
    let area = area.titled(name, ("sans-serif", 18)).map_err(s)?;
    let hit = hit_index(input);
    let (upper, forearm) = hit.map(|k| arm_at(input, k)).unwrap_or_default();
    let mut pts: Vec<(f64, f64)> = input.best.tip.iter().map(|p| (p[0], p[axis])).collect();
    pts.extend(input.best.elbow.iter().map(|p| (p[0], p[axis])));
    pts.extend(upper.iter().map(|p| (p[0], p[axis])));
    for d in input.demos {
        pts.extend(d.tip.iter().map(|p| (p[0], p[axis])));
    }
    pts.extend(target_points(input.target, axis));
    let (w, h) = area.dim_in_pixel();
    let pw = (w.saturating_sub(2 * MARGIN + Y_LABELS)).max(10) as f64;
    let ph = (h.saturating_sub(2 * MARGIN + X_LABELS)).max(10) as f64;
    let (xr, yr) = equal_aspect(&pts, pw, ph);
    let mut chart = ChartBuilder::on(&area)
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(s)?;
    let (xs, ys) = ((xr.1 - xr.0) / 8.0, (yr.1 - yr.0) / 8.0);
    let xf = move |v: &f64| tick(*v, xs);
    let yf = move |v: &f64| tick(*v, ys);
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(s)?;
    let faded = DEMO.mix(0.45);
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
                .draw_series(std::iter::once(Polygon::new(circle.clone(), BALL.mix(0.3))))
                .map_err(s)?;
            chart
                .draw_series(LineSeries::new(circle, BALL.stroke_width(2)))
                .map_err(s)?;
            chart
                .draw_series(std::iter::once(Cross::new(
                    (c[0], c[axis]),
                    5,
                    BALL.stroke_width(2),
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
                    BOX.mix(0.35).filled(),
                )))
                .map_err(s)?;
            chart
                .draw_series(LineSeries::new(
                    vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)],
                    BOX.stroke_width(2),
                ))
                .map_err(s)?;
            if axis == 2 && o.margin > 0.0 {
                let m = o.height + o.margin;
                let n = 12;
                for i in (0..n).step_by(2) {
                    let a = x0 + (x1 - x0) * i as f64 / n as f64;
                    let e = x0 + (x1 - x0) * (i + 1) as f64 / n as f64;
                    chart
                        .draw_series(LineSeries::new(vec![(a, m), (e, m)], BOX.stroke_width(1)))
                        .map_err(s)?;
                }
            }
        }
    }
    // Best path, start and end marks, the arm at the measure time.
    chart
        .draw_series(LineSeries::new(
            input.best.tip.iter().map(|p| (p[0], p[axis])),
            BLUE.stroke_width(3),
        ))
        .map_err(s)?;
    if let (Some(first), Some(last)) = (input.best.tip.first(), input.best.tip.last()) {
        chart
            .draw_series(std::iter::once(Circle::new(
                (first[0], first[axis]),
                5,
                BLUE.filled(),
            )))
            .map_err(s)?;
        chart
            .draw_series(std::iter::once(TriangleMarker::new(
                (last[0], last[axis]),
                7,
                BLUE.filled(),
            )))
            .map_err(s)?;
    }
    if hit.is_some() {
        for (pts, color) in [(&upper, UPPER), (&forearm, FOREARM)] {
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| (p[0], p[axis])),
                    color.stroke_width(3),
                ))
                .map_err(s)?;
            chart
                .draw_series(
                    pts.iter()
                        .map(|p| Circle::new((p[0], p[axis]), 3, color.filled())),
                )
                .map_err(s)?;
        }
        if let Some(p) = forearm.last() {
            chart
                .draw_series(std::iter::once(Cross::new(
                    (p[0], p[axis]),
                    7,
                    BLACK.stroke_width(2),
                )))
                .map_err(s)?;
        }
    }
    Ok(())
}

/// The legend of the two views, in a row of its own under them.
fn legend_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    input: &PlotInput<'_>,
) -> Fallible {
    let font = ("sans-serif", 14).into_font().color(&BLACK);
    let t = hit_index(input).map(|k| input.best.trajectory.t[k]);
    let (target, hit, when) = match input.target {
        Target::Ball(_) => ("ball (its radius)", "closest approach", "at the hit"),
        Target::Obstacle(_) => (
            "obstacle box, margin dashed",
            "least clearance",
            "at least clearance",
        ),
    };
    let hit = match t {
        Some(t) => format!("{hit}, t = {t:.3} s"),
        None => hit.to_string(),
    };
    let mut items: Vec<(u8, RGBColor, String)> = vec![
        (0, BLUE, "tip path".into()),
        (1, BLUE, "start".into()),
        (2, BLUE, "end".into()),
        (
            3,
            if matches!(input.target, Target::Ball(_)) {
                BALL
            } else {
                BOX
            },
            target.into(),
        ),
        (4, BLACK, hit),
    ];
    if input.arm.is_some() {
        items.push((0, UPPER, format!("upper arm {when}")));
    }
    items.push((0, FOREARM, format!("forearm {when}")));
    if !input.demos.is_empty() {
        items.push((0, DEMO, "demonstrations".into()));
    }
    let (mut x, mut y) = (20i32, 8i32);
    let (w, _) = area.dim_in_pixel();
    for (kind, color, label) in items {
        let (tw, _) = area.estimate_text_size(&label, &font).map_err(s)?;
        if x + 34 + tw as i32 > w as i32 - 10 {
            x = 20;
            y += 20;
        }
        let c = (x + 12, y + 8);
        match kind {
            0 => area.draw(&PathElement::new(
                vec![(x, c.1), (x + 26, c.1)],
                color.stroke_width(3),
            )),
            1 => area.draw(&Circle::new(c, 5, color.filled())),
            2 => area.draw(&TriangleMarker::new(c, 7, color.filled())),
            3 => area.draw(&Circle::new(c, 7, color.stroke_width(2))),
            _ => area.draw(&Cross::new(c, 6, color.stroke_width(2))),
        }
        .map_err(s)?;
        area.draw_text(&label, &font, (x + 32, y)).map_err(s)?;
        x += 32 + tw as i32 + 22;
    }
    Ok(())
}

fn joints<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, input: &PlotInput<'_>) -> Fallible {
    let tr = &input.best.trajectory;
    let d = tr.dofs();
    let t_end = tr.t.last().copied().unwrap_or(1.0).max(1e-6);
    let yr = range(tr.positions.iter().copied());
    let (plot, legend) = area.split_horizontally(SIZE.0 - 210);
    let mut chart = ChartBuilder::on(&plot)
        .caption("joint angles (rad) over time (s)", ("sans-serif", 18))
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(0.0..t_end, yr.0..yr.1)
        .map_err(s)?;
    let (xs, ys) = (t_end / 10.0, (yr.1 - yr.0) / 10.0);
    let xf = move |v: &f64| tick(*v, xs);
    let yf = move |v: &f64| tick(*v, ys);
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(s)?;
    let font = ("sans-serif", 14).into_font().color(&BLACK);
    for j in 0..d {
        let color = Palette99::pick(j).to_rgba();
        chart
            .draw_series(LineSeries::new(
                tr.t.iter()
                    .zip(tr.positions.iter().skip(j).step_by(d))
                    .map(|(&t, &q)| (t, q)),
                color.stroke_width(2),
            ))
            .map_err(s)?;
        let name = input
            .joint_names
            .get(j)
            .cloned()
            .unwrap_or_else(|| format!("q{}", j + 1));
        let y = 40 + 22 * j as i32;
        legend
            .draw(&PathElement::new(
                vec![(6, y + 8), (32, y + 8)],
                color.stroke_width(3),
            ))
            .map_err(s)?;
        legend.draw_text(&name, &font, (38, y)).map_err(s)?;
    }
    if let Some(t) = input.measure_time.filter(|t| t.is_finite()) {
        chart
            .draw_series(LineSeries::new(
                vec![(t, yr.0), (t, yr.1)],
                BLACK.mix(0.6).stroke_width(1),
            ))
            .map_err(s)?;
        let y = 40 + 22 * d as i32 + 6;
        legend
            .draw(&PathElement::new(
                vec![(6, y + 8), (32, y + 8)],
                BLACK.mix(0.6).stroke_width(1),
            ))
            .map_err(s)?;
        let label = match input.target {
            Target::Ball(_) => "the hit",
            Target::Obstacle(_) => "least clearance",
        };
        legend.draw_text(label, &font, (38, y)).map_err(s)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn swing() -> (Arm, Motion) {
        let arm = Arm::builtin();
        let n = 200;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.005).collect();
        let q = |k: usize, j: usize| 0.3 + 0.5 * ((j as f64 + 1.0) * t[k]).sin();
        let tr = crate::rollout::Trajectory {
            dof_names: arm.joint_names().to_vec(),
            positions: (0..n).flat_map(|k| (0..4).map(move |j| q(k, j))).collect(),
            velocities: vec![0.0; 4 * n],
            accelerations: vec![0.0; 4 * n],
            t,
        };
        let m = Motion::of_trajectory(&arm, tr);
        (arm, m)
    }

    #[test]
    fn figures_carry_text_and_legends() {
        let (arm, m) = swing();
        let target = Target::Ball(crate::task::Ball {
            position: m.tip[120],
            radius: 0.02,
            window: None,
            hit_velocity: None,
        });
        let input = PlotInput {
            target: &target,
            best: &m,
            demos: std::slice::from_ref(&m),
            joint_names: arm.joint_names(),
            measure_time: Some(m.trajectory.t[120]),
            arm: Some(&arm),
        };
        let svg = svg_string(&input).unwrap();
        for label in [
            "side view",
            "top view",
            "tip path",
            "start",
            "end",
            "ball (its radius)",
            "closest approach, t = 0.600 s",
            "upper arm at the hit",
            "forearm at the hit",
            "demonstrations",
            "shoulder_flexion",
            "the hit",
        ] {
            assert!(svg.contains(label), "no `{label}` in the SVG");
        }
        assert!(!svg.contains(">-0.0") && !svg.contains(">-0<"));
        // The PNG has the same text: dark pixels in the title band of the side view.
        let px = rgb_pixels(&input).unwrap();
        let dark = (0..24 * SIZE.0 as usize)
            .filter(|&i| px[3 * i] < 90 && px[3 * i + 1] < 90 && px[3 * i + 2] < 90)
            .count();
        assert!(dark > 300, "{dark} dark pixels in the title band");
    }

    #[test]
    fn ticks_never_read_minus_zero() {
        assert_eq!(tick(-0.0001, 0.05), "0.00");
        assert_eq!(tick(-0.0, 0.5), "0.0");
        assert_eq!(tick(-0.25, 0.05), "-0.25");
        assert_eq!(tick(3.0, 2.0), "3");
    }

    #[test]
    fn the_embedded_font_loads() {
        assert!(plotters::style::register_font("sdmp-test", FontStyle::Normal, FONT).is_ok());
    }

    #[test]
    fn equal_aspect_has_one_scale() {
        let (x, y) = equal_aspect(&[(0.0, 0.0), (1.0, 0.1)], 400.0, 200.0);
        let (sx, sy) = ((x.1 - x.0) / 400.0, (y.1 - y.0) / 200.0);
        assert!((sx - sy).abs() < 1e-12 && x.0 <= 0.0 && x.1 >= 1.0);
    }
}
