//! The two task-space views of the figure: side (x forward, z up) and top (x forward, y
//! left), both at equal aspect. Each holds the demonstrations' tip paths (faded), the
//! target (the ball's circle or the obstacle's box; a flying ball's track over the
//! motion, dashed, with the ball's circle where it is at the hit), the best tip path with
//! its start and end marks, and the arm at the time the measure was attained: the upper arm
//! (every link from the base to the elbow point, when the arm is given) and the forearm.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::axes::{draw_mesh, equal_aspect, Chart, MARGIN, X_LABELS, Y_LABELS};
use super::{hit_index, s, Fallible, PlotInput, BALL, BLUE, BOX, DEMO, FOREARM, UPPER};
use crate::task::{Ball, Target};

/// Where the ball is drawn: a ball at rest at its position; a flying one where it is at
/// the measure's time (the hit), else at its start.
fn ball_centre(b: &Ball, input: &PlotInput<'_>) -> [f64; 3] {
    input
        .measure_time
        .filter(|t| t.is_finite())
        .and_then(|t| b.centre_at(t))
        .unwrap_or(b.position)
}

/// A flying ball's track at the motion's sample times, in runs where it has a position
/// (a predicted track has none outside its span); empty for a ball at rest.
fn track_runs(b: &Ball, input: &PlotInput<'_>, axis: usize) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    if b.track.is_none() {
        return runs;
    }
    let mut open = false;
    for &t in &input.best.trajectory.t {
        let Some(c) = b.centre_at(t) else {
            open = false;
            continue;
        };
        if !open {
            runs.push(Vec::new());
            open = true;
        }
        if let Some(r) = runs.last_mut() {
            r.push((c[0], c[axis]));
        }
    }
    runs
}

/// The points of the target that the view's range must hold.
fn target_points(input: &PlotInput<'_>, axis: usize) -> Vec<(f64, f64)> {
    match input.target {
        Target::Ball(b) => {
            let c = ball_centre(b, input);
            let mut pts = vec![
                (c[0] - b.radius, c[axis] - b.radius),
                (c[0] + b.radius, c[axis] + b.radius),
            ];
            pts.extend(track_runs(b, input, axis).into_iter().flatten());
            pts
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

/// The arm at sample `k`: `(upper arm points base..elbow, forearm elbow..tip)`.
fn arm_at(input: &PlotInput<'_>, k: usize) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let (e, p) = (input.best.elbow[k], input.best.tip[k]);
    let Some(arm) = input
        .arm
        .filter(|a| a.dof() == input.best.trajectory.dofs())
    else {
        return (Vec::new(), vec![e, p]);
    };
    let pts = crate::report::view::stick_points(
        arm,
        input.best.trajectory.position(k),
        &crate::report::view::stick_links(arm),
    );
    let near = |a: &[f64; 3]| (0..3).all(|i| (a[i] - e[i]).abs() < 1e-9);
    match pts.iter().position(near) {
        Some(i) => (pts[..=i].to_vec(), pts[i..].to_vec()),
        None => (pts, vec![e, p]),
    }
}

/// One view (`axis` 2: side, x and z; 1: top, x and y) titled `name`: the faded
/// demonstrations, the target, the best tip path with its marks, the arm at the hit.
pub(super) fn view<DB: DrawingBackend>(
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
    pts.extend(target_points(input, axis));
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
    draw_mesh(&mut chart, xs, ys)?;
    let faded = DEMO.mix(0.45);
    for d in input.demos {
        chart
            .draw_series(LineSeries::new(
                d.tip.iter().map(|p| (p[0], p[axis])),
                faded.stroke_width(1),
            ))
            .map_err(s)?;
    }
    draw_target(&mut chart, input, axis)?;
    draw_best(&mut chart, input, axis, hit.is_some(), &upper, &forearm)
}

/// The ball as its circle (filled, outlined, centre crossed; a flying ball's track
/// dashed, the circle where it is at the hit), or the obstacle box (in the side view
/// with its margin dashed above the top, in the top view its footprint).
fn draw_target<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    input: &PlotInput<'_>,
    axis: usize,
) -> Fallible {
    match input.target {
        Target::Ball(bl) => {
            for run in track_runs(bl, input, axis) {
                chart
                    .draw_series(DashedLineSeries::new(run, 6, 4, BALL.stroke_width(1)))
                    .map_err(s)?;
            }
            let c = ball_centre(bl, input);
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
    Ok(())
}

/// The best tip path with its start and end marks, and, when the measure has a time
/// (`hit`), the upper arm and forearm then with the tip crossed.
fn draw_best<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    input: &PlotInput<'_>,
    axis: usize,
    hit: bool,
    upper: &[[f64; 3]],
    forearm: &[[f64; 3]],
) -> Fallible {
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
    if hit {
        for (pts, color) in [(upper, UPPER), (forearm, FOREARM)] {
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
