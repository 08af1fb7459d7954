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
//! same text, rasterised from the embedded DejaVu Sans subset (`src/report/plot/fonts/`, its
//! licence beside it). With several targets the caller writes one figure per target.
//!
//! One file per part of the figure: this one lays the panels out and writes the file;
//! [`task_view`](self) draws the side and top views, [`legend`](self) their legend row,
//! [`joints`](self) the joint-angle panel, and [`axes`](self) holds the padded ranges, the
//! equal-aspect rule and the tick labels they share.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::arm::Arm;
use crate::measure::Motion;
use crate::task::Target;
use crate::{Error, Result};

mod axes;
mod joints;
mod legend;
mod task_view;

/// The embedded font (DejaVu Sans, subset; `src/report/plot/fonts/README`).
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
    /// What the chain is, for the legend's names ([`Limb`]).
    pub limb: Limb,
}

/// What the chain drawn is: the legend names its path and its two parts by it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Limb {
    /// An arm: the tip path, the upper arm (base to elbow) and the forearm.
    #[default]
    Arm,
    /// A leg (a step-over gait, [`crate::task::step_over`]): the toe path, the thigh (base
    /// to knee, the elbow point) and the shank and foot (knee, ankle, toe).
    Leg,
}

impl Limb {
    /// The legend's names of the path, the part up to the elbow point and the rest.
    pub fn names(self) -> (&'static str, &'static str, &'static str) {
        match self {
            Limb::Arm => ("tip path", "upper arm", "forearm"),
            Limb::Leg => ("toe path", "thigh", "shank and foot"),
        }
    }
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

/// What a drawing step returns: its error as text.
type Fallible = std::result::Result<(), String>;

/// An error as text.
fn s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// The whole figure: the two views side by side, their legend row, the joints below.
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
        task_view::view(panel, input, axis, name)?;
    }
    legend::legend_row(&legend_area, input)?;
    joints::joints(&lower, input)
}

// The marks' colours, shared by the views and their legend.
const BLUE: RGBColor = RGBColor(20, 80, 200);
const BALL: RGBColor = RGBColor(220, 100, 0);
const BOX: RGBColor = RGBColor(120, 80, 40);
const UPPER: RGBColor = RGBColor(30, 150, 70);
const FOREARM: RGBColor = RGBColor(210, 20, 30);
const DEMO: RGBColor = RGBColor(150, 150, 150);

/// The sample where the measure was attained.
fn hit_index(input: &PlotInput<'_>) -> Option<usize> {
    let t = input.measure_time.filter(|t| t.is_finite())?;
    let tr = &input.best.trajectory.t;
    (0..tr.len()).min_by(|&a, &b| (tr[a] - t).abs().total_cmp(&(tr[b] - t).abs()))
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
            track: None,
            racket: None,
        });
        let input = PlotInput {
            target: &target,
            best: &m,
            demos: std::slice::from_ref(&m),
            joint_names: arm.joint_names(),
            measure_time: Some(m.trajectory.t[120]),
            arm: Some(&arm),
            limb: Limb::Arm,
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
    fn the_embedded_font_loads() {
        assert!(plotters::style::register_font("sdmp-test", FontStyle::Normal, FONT).is_ok());
    }
}
