//! The page of a step-over sweep's result (`"task": "step_over"`): each record's gait is
//! re-derived from the rhythmic model and the leg the result records (or `--model`,
//! `--demos`, `--arm`), at its recorded period, cycles and step, by the library's own
//! measure ([`sdmp::sweep::step::step_motion`]); the demonstrations' styles are rolled out
//! on the same clock for their toe paths. The page plays every cycle, marks the cycles and
//! the unmeasured first one, the swing samples and the lowest pass over the obstacle.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use sdmp::arm::Arm;
use sdmp::measure::Motion;
use sdmp::report::view::{self, Scene, StepScene, ViewTarget};
use sdmp::rhythmic::RhythmicModel;
use sdmp::sweep::step::{step_motion, StepClock, StepSweep};
use sdmp::task::step_over::StepOver;
use sdmp::{Error, Result};
use serde_json::Value;

use super::{mm, numbers, Overrides};

/// Whether a result record is a step-over sweep's.
pub(super) fn is_step(entry: &Value) -> bool {
    entry["task"].as_str() == Some("step_over")
}

/// The rhythmic models read so far, by source.
pub(super) type Models = HashMap<(bool, PathBuf), RhythmicModel>;

fn number(entry: &Value, key: &str) -> Result<f64> {
    entry[key]
        .as_f64()
        .ok_or_else(|| Error::invalid("view", format!("the result's `{key}` is missing")))
}

/// The clock a record was measured on.
fn clock_of(entry: &Value) -> Result<StepClock> {
    Ok(StepClock {
        period: number(entry, "period")?,
        cycles: number(entry, "cycles")?,
        dt: number(entry, "dt")?,
    })
}

/// Record `i` of a step-over result as a page target (`many`: the label is numbered).
pub(super) fn view_target(
    entry: &Value,
    i: usize,
    many: bool,
    over: &Overrides,
    arm: &Arm,
    models: &mut Models,
) -> Result<ViewTarget> {
    let key = super::model_source(entry, over)?;
    if !models.contains_key(&key) {
        let m = crate::rhythmic::load_or_learn(key.0, &key.1)?;
        models.insert(key.clone(), m);
    }
    let target = sdmp::io::target_step::step_over(&entry["target"], &over.result_file, "target")?;
    let style = numbers(&entry["best"]["style"], "best.style")?;
    let (vt, got) = page_target(&models[&key], arm, &target, &style, entry, i, many)?;
    if let Some(rec) = entry["best"]["measures"]["clearance"].as_f64() {
        if got.is_finite() && (got - rec).abs() > 1e-6 {
            eprintln!(
                "warning: target {}: the re-derived gait's clearance is {:.3} mm, the result records {:.3} mm: the model or leg changed since the sweep",
                i + 1,
                got * 1e3,
                rec * 1e3
            );
        }
    }
    Ok(vt)
}

/// The page target of `style`'s gait over `target` on the clock of `entry` (record `i`),
/// and the re-derived clearance.
fn page_target(
    model: &RhythmicModel,
    arm: &Arm,
    target: &StepOver,
    style: &[f64],
    entry: &Value,
    i: usize,
    many: bool,
) -> Result<(ViewTarget, f64)> {
    let clock = clock_of(entry)?;
    let (best, demos) = gait_motions(model, arm, target, &clock, style)?;
    let scene = StepScene::of(target, &best);
    let label = if many {
        format!("target {}: {}", i + 1, scene.label())
    } else {
        scene.label()
    };
    let got = best.clearance.clearance;
    Ok((
        ViewTarget {
            label,
            measures: rows(entry, target, &clock),
            target: Scene::Step(scene),
            best: best.motion,
            top: Vec::new(),
            demos,
        },
        got,
    ))
}

/// `style`'s gait measured against `target` on `clock`, and the demonstrations' styles'
/// motions on the same clock (their toe paths).
fn gait_motions(
    model: &RhythmicModel,
    arm: &Arm,
    target: &StepOver,
    clock: &StepClock,
    style: &[f64],
) -> Result<(sdmp::sweep::step::StepMotion, Vec<Motion>)> {
    let best = step_motion(model, arm, target, clock, style)?;
    let demos = model
        .styles
        .iter()
        .filter_map(|s| step_motion(model, arm, target, clock, s).ok())
        .map(|d| d.motion)
        .collect();
    Ok((best, demos))
}

/// `--plot` of a step sweep's record `r`: the static picture (`sdmp::report::plot`) of its
/// gait, the obstacle as its drawn box, the leg at the lowest pass, the demos' toe paths.
pub fn plot(path: &Path, r: &StepSweep, model: &RhythmicModel, arm: &Arm) -> Result<()> {
    let clock = StepClock {
        period: r.period,
        cycles: r.cycles,
        dt: r.dt,
    };
    let (best, demos) = gait_motions(model, arm, &r.target, &clock, &r.best.style)?;
    let target = sdmp::task::Target::Obstacle(r.target.drawn_box());
    let input = sdmp::report::plot::PlotInput {
        target: &target,
        best: &best.motion,
        demos: &demos,
        joint_names: arm.joint_names(),
        measure_time: best.clearance.index.map(|k| best.motion.trajectory.t[k]),
        arm: Some(arm),
        limb: sdmp::report::plot::Limb::Leg,
    };
    sdmp::report::plot::plot(path, &input)
}

/// The measures panel of a step-over record.
fn rows(entry: &Value, target: &StepOver, clock: &StepClock) -> Vec<(String, String)> {
    let m = &entry["best"]["measures"];
    let met = entry["met"].as_bool().unwrap_or(false);
    let mut rows = vec![
        ("target".to_string(), view::step::label(target)),
        (
            "verdict".into(),
            if met { "CLEARED" } else { "not met" }.to_string(),
        ),
        (
            "clearance".into(),
            format!(
                "{} by the {} at t = {}, x = {}",
                mm(&m["clearance"]),
                m["body"].as_str().unwrap_or("-"),
                m["time"]
                    .as_f64()
                    .map_or("n/a".into(), |t| format!("{t:.3} s")),
                m["x"]
                    .as_f64()
                    .map_or("n/a".into(), |x| format!("{x:.3} m"))
            ),
        ),
        (
            "gait".into(),
            format!(
                "period {:.3} s, {} cycles (the first not measured)",
                clock.period, clock.cycles
            ),
        ),
    ];
    if let (Some(p), Some(b)) = (
        m["peak_acceleration"].as_f64(),
        m["acceleration_bar"].as_f64(),
    ) {
        rows.push(("peak |q''|".into(), format!("{p:.1} rad/s² (bar {b:.1})")));
    }
    if let Some(r) = m["jerk_ripple"].as_f64() {
        rows.push(("jerk ripple".into(), format!("{r:.3} (bar 0.10)")));
    }
    rows.extend(super::style_rows(entry, &entry["demo_range"], false));
    if let Some(r) = entry["reason"].as_str() {
        rows.push(("why not".into(), r.to_string()));
    }
    rows
}

/// `--view` of a step sweep: the page of the first `results` of its `total` records.
pub fn page_of_run(
    path: &Path,
    results: &[StepSweep],
    total: usize,
    model: &RhythmicModel,
    arm: &Arm,
) -> Result<()> {
    let many = total > 1;
    let mut out = Vec::new();
    for (i, r) in results.iter().enumerate() {
        let entry = serde_json::to_value(r)
            .map_err(|e| Error::invalid("view", format!("could not serialise: {e}")))?;
        out.push(page_target(model, arm, &r.target, &r.best.style, &entry, i, many)?.0);
    }
    super::left_out_note(out.len(), total);
    view::write(path, arm, &out)
}
