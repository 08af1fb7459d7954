//! A step-over gait on the page ([`super`]): the leg walks its cycles over the obstacle.
//!
//! The data a step scene adds to a target's (every point from the leg's f64 FK, the
//! motion re-derived by [`crate::sweep::step::step_motion`]):
//!
//! * `target`: `kind: "step"`, the obstacle drawn as a box `x0..x1` by
//!   `±`[`DRAWN_HALF_WIDTH`](crate::task::step_over::DRAWN_HALF_WIDTH) in y (the leg is planar and the measure ignores y: the width is
//!   drawing only) from the ground (`floor: 0`) to the height, the margin above it, and
//!   `ground`, the x extent of the ground line (the foot's and the heel's reach, 10 cm
//!   more each side);
//! * `hit`: the measured lowest pass over the obstacle: its sample, the lowest point
//!   `(x, 0, h + clearance)` and the knee then;
//! * `cycle`: the period `P`, the number of cycles rolled out (the motion ends at the
//!   last sample within `cycles P`) and the first measured time (one
//!   period: the first cycle is rolled out but not measured);
//! * `swing`: per frame drawn, 1 where the sample is measured as a swing, else 0;
//! * `heel`: per frame drawn, the heel (the foot is drawn as the triangle ankle, heel,
//!   toe).

use serde_json::{json, Value};

use super::{round, rounded, MM10};
use crate::sweep::step::StepMotion;
use crate::task::step_over::{StepClearance, StepOver};

/// What a step scene draws besides the motion (module docs).
#[derive(Debug, Clone)]
pub struct StepScene {
    /// The target.
    pub target: StepOver,
    /// The heel per sample, m.
    pub heel: Vec<[f64; 3]>,
    /// Whether each sample is measured as a swing.
    pub swing: Vec<bool>,
    /// The measured clearance (`index` from sample 0).
    pub clearance: StepClearance,
    /// The period, s.
    pub period: f64,
    /// The cycles rolled out.
    pub cycles: f64,
    /// The first measured sample.
    pub first: usize,
}

impl StepScene {
    /// The scene of `target` and a motion measured against it.
    pub fn of(target: &StepOver, m: &StepMotion) -> StepScene {
        StepScene {
            target: target.clone(),
            heel: m.heel.clone(),
            swing: m.swing.clone(),
            clearance: m.clearance,
            period: m.period,
            cycles: m.cycles,
            first: m.first,
        }
    }

    /// The selector's label.
    pub fn label(&self) -> String {
        label(&self.target)
    }
}

/// A step-over target in words.
pub fn label(t: &StepOver) -> String {
    format!(
        "step over {:.3} m at x {:.3}..{:.3} m, margin {:.1} mm",
        t.height,
        t.x[0],
        t.x[1],
        t.margin * 1e3
    )
}

/// The target's part of the data; `reach` is the motion's toe and heel x range.
pub(super) fn target_json(s: &StepScene, reach: [f64; 2]) -> Value {
    let t = &s.target;
    let b = t.drawn_box();
    json!({
        "kind": "step",
        "min": rounded(b.footprint_min, MM10),
        "max": rounded(b.footprint_max, MM10),
        "floor": round(b.floor, MM10),
        "height": round(b.height, MM10),
        "margin": round(b.margin, MM10),
        "ground": rounded([reach[0].min(t.x[0]) - 0.1, reach[1].max(t.x[1]) + 0.1], MM10),
    })
}

/// The measured lowest pass: `(sample, lowest point)`.
pub(super) fn hit(s: &StepScene) -> Option<(usize, [f64; 3])> {
    let k = s.clearance.index?;
    let c = &s.clearance;
    Some((k, [c.x, 0.0, s.target.height + c.clearance]))
}

/// The fields a step scene adds to the target's data, at the frames `ks` of a motion
/// whose times are `t` (module docs).
pub(super) fn fields(s: &StepScene, t: &[f64], ks: &[usize]) -> Vec<(&'static str, Value)> {
    let t0 = t[0];
    vec![
        (
            "cycle",
            json!({
                "period": round(s.period, 1e6),
                "count": round(s.cycles, 1e6),
                "measuredFrom": round(t.get(s.first).copied().unwrap_or(t0) - t0, 1e6),
            }),
        ),
        (
            "swing",
            Value::from(
                ks.iter()
                    .map(|&k| u8::from(s.swing.get(k).copied().unwrap_or(false)))
                    .collect::<Vec<u8>>(),
            ),
        ),
        (
            "heel",
            rounded(
                ks.iter().flat_map(|&k| s.heel[k.min(s.heel.len() - 1)]),
                MM10,
            ),
        ),
    ]
}

/// The x range of the toe path `tip` and the heels.
pub(super) fn reach(s: &StepScene, tip: &[[f64; 3]]) -> [f64; 2] {
    tip.iter()
        .chain(&s.heel)
        .fold([f64::INFINITY, f64::NEG_INFINITY], |r, p| {
            [r[0].min(p[0]), r[1].max(p[0])]
        })
}
