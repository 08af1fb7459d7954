//! The joint-angle panel: every joint's angle (rad) over time (s), one colour each, with
//! the time the measure was attained as a vertical line; its legend sits to the right of
//! the curves, off them.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::axes::{draw_mesh, range, MARGIN, X_LABELS, Y_LABELS};
use super::{s, Fallible, PlotInput, SIZE};
use crate::task::Target;

/// The joint-angle panel, its legend (one line per joint, and the measure's time) to
/// the right of the curves.
pub(super) fn joints<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    input: &PlotInput<'_>,
) -> Fallible {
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
    draw_mesh(&mut chart, xs, ys)?;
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
