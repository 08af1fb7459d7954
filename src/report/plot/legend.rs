//! The legend of the two task-space views, in a row of its own under them: the tip path,
//! its start and end marks, the ball or the obstacle box, the hit or least clearance (with
//! its time), the upper arm and forearm drawn then, and the demonstrations. Items wrap to
//! a new line at the row's right edge.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{hit_index, s, Fallible, PlotInput, BALL, BLUE, BOX, DEMO, FOREARM, UPPER};
use crate::task::Target;

/// The legend of the two views, in a row of its own under them.
pub(super) fn legend_row<DB: DrawingBackend>(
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
    let (path, upper, lower) = input.limb.names();
    let mut items: Vec<(u8, RGBColor, String)> = vec![
        (0, BLUE, path.into()),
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
        items.push((0, UPPER, format!("{upper} {when}")));
    }
    items.push((0, FOREARM, format!("{lower} {when}")));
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
