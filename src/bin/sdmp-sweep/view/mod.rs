//! `sdmp-sweep view RESULT.json [--out swing.html]`: the 3-D page of a sweep's result
//! ([`sdmp::report::view`]), and the sweep's `--view` and `--export` outputs.
//!
//! The page is re-derived, not read from the result: every recorded target's best style
//! (and its top candidates) is rolled out again on the f64 path with the model and the arm
//! that the result's `inputs` record (the model file, else the demonstrations learned with
//! the default settings; the URDF with its base and tip, else the built-in arm), in the
//! recorded `setup`; each file is looked for relative to the result's folder first
//! (`inputs.relative`, so a folder of results and inputs can move), then at its absolute
//! path. The page shows the model's and arm's file names, never their folders. `--model`/`--demos` and `--arm`/`--base`/`--tip` replace them (a
//! result that has lost its files, or one written before `inputs` was recorded, says
//! which flag to give). When the re-derived motion's miss or clearance differs from the
//! recorded one by more than 1 µm, a warning says the model or arm changed since.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use sdmp::arm::Arm;
use sdmp::engine::RolloutSetup;
use sdmp::io;
use sdmp::map::{MapFile, StyleMap};
use sdmp::measure::{self, Motion};
use sdmp::model::Model;
use sdmp::report::{self, view::ViewTarget};
use sdmp::task::Target;
use sdmp::{Error, Result};
use serde_json::Value;

use crate::common::{ArmArgs, Fitted};

mod export;
mod step;

pub use export::{export, velocity_limits};
pub use step::{page_of_run as step_page_of_run, plot as step_plot};

/// Flags of `sdmp-sweep view`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The sweep's result (`--out` of a sweep: `.json` object or array, or `.jsonl`).
    #[arg(value_name = "RESULT")]
    pub result: PathBuf,
    /// The page to write (`-`: stdout).
    #[arg(long, value_name = "FILE", default_value = "swing.html")]
    pub out: PathBuf,
    /// The learned model, instead of the one the result records.
    #[arg(long, value_name = "FILE", conflicts_with = "demos")]
    pub model: Option<PathBuf>,
    /// The demonstrations to learn the model from, instead of the ones the result records.
    #[arg(long, value_name = "DIR")]
    pub demos: Option<PathBuf>,
    /// The arm, instead of the one the result records.
    #[command(flatten)]
    pub arm: ArmArgs,
    /// Draw at most the first N records (1..=500; default 200): each drawn target costs
    /// about 3 MB of memory while the page is built and about 90 KB of page. The records
    /// past the cap are left out, and stderr says how many.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_MAX_TARGETS)]
    pub max_targets: usize,
    /// Nothing on stderr but warnings and errors.
    #[arg(long)]
    pub quiet: bool,
}

/// The records a page draws by default (`--max-targets`; the sweep's `--view` draws as
/// many): the first 200, about 0.6 GB while the page is built and an 18 MB page.
pub const DEFAULT_MAX_TARGETS: usize = 200;
/// The largest `--max-targets`: 500 targets, about 1.5 GB while the page is built (a
/// drawn target re-derives its best motion, its candidates and every demonstration's
/// motion), inside a 4 GB address-space limit.
pub const MAX_MAX_TARGETS: usize = 500;

/// Checks `--max-targets`.
fn check_max_targets(n: usize) -> Result<()> {
    if n == 0 || n > MAX_MAX_TARGETS {
        return Err(Error::invalid(
            "--max-targets",
            format!("must be in 1..={MAX_MAX_TARGETS}, got {n}"),
        ));
    }
    Ok(())
}

/// Says on stderr which records the page left out: those past the first `drawn` of
/// `total` (nothing when none was).
fn left_out_note(drawn: usize, total: usize) {
    if total > drawn {
        eprintln!(
            "view: drew the first {drawn} of {total} records; left out {} (targets {}-{total}); \
             --max-targets N draws up to {MAX_MAX_TARGETS}",
            total - drawn,
            drawn + 1
        );
    }
}

/// Runs `sdmp-sweep view`.
pub fn run(args: Args) -> Result<ExitCode> {
    let inputs = [
        Some(args.result.as_path()),
        args.model.as_deref(),
        args.demos.as_deref(),
        args.arm.arm.as_deref(),
    ];
    crate::output::check_output("--out", &args.out, &inputs)?;
    check_max_targets(args.max_targets)?;
    let (values, total) = crate::output::read_results(&args.result, args.max_targets)?;
    let over = Overrides {
        model: args.model.clone(),
        demos: args.demos.clone(),
        arm: args.arm.clone(),
        result: args.result.display().to_string(),
        result_file: args.result.clone(),
    };
    let n = write_page(&args.out, &values, total, &over)?;
    left_out_note(values.len(), total);
    if !args.quiet {
        eprintln!("{}: {n} target(s) drawn", args.out.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// `--view` of a sweep: the page of the first `values` of the `total` results just
/// recorded (the sweep keeps [`DEFAULT_MAX_TARGETS`]).
pub fn page_of_run(path: &Path, values: &[Value], total: usize, result: &Path) -> Result<()> {
    let over = Overrides {
        result: result.display().to_string(),
        result_file: result.to_path_buf(),
        ..Overrides::default()
    };
    write_page(path, values, total, &over)?;
    left_out_note(values.len(), total);
    Ok(())
}

#[derive(Default)]
struct Overrides {
    model: Option<PathBuf>,
    demos: Option<PathBuf>,
    arm: ArmArgs,
    /// The result file's name, for messages.
    result: String,
    /// The result file, whose folder its relative inputs are relative to.
    result_file: PathBuf,
}

impl Overrides {
    /// The input file the result records under `key`: relative to the result's folder
    /// when it is there, else the absolute path ([`report::result::recorded_input`]).
    fn recorded(&self, inputs: &Value, key: &str) -> Option<String> {
        report::result::recorded_input(inputs, key, &self.result_file)
            .map(|p| p.display().to_string())
    }
}

fn strings(v: &Value) -> Option<String> {
    v.as_str().map(str::to_string)
}

fn numbers(v: &Value, what: &str) -> Result<Vec<f64>> {
    v.as_array()
        .and_then(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>())
        .ok_or_else(|| {
            Error::invalid(
                "view",
                format!("the result's `{what}` is not a list of numbers"),
            )
        })
}

/// Where the model comes from: `(is_file, path)`; a style map counts as a model file
/// (see [`load_model`]).
fn model_source(entry: &Value, over: &Overrides) -> Result<(bool, PathBuf)> {
    if let Some(p) = &over.model {
        return Ok((true, p.clone()));
    }
    if let Some(p) = &over.demos {
        return Ok((false, p.clone()));
    }
    let inputs = &entry["inputs"];
    if let Some(p) = over.recorded(inputs, "map_file") {
        return existing_map(&p, over).map(|p| (true, p));
    }
    let (is_file, p) = match (
        over.recorded(inputs, "model_file"),
        over.recorded(inputs, "demos"),
    ) {
        (Some(p), _) => (true, p),
        (None, Some(p)) => (false, p),
        (None, None) => {
            return Err(Error::invalid(
                "view",
                format!(
                    "{} does not record where its model came from (written by an older sdmp-sweep?); give `sdmp-sweep view {} --model FILE` or `--demos DIR`",
                    over.result, over.result
                ),
            ))
        }
    };
    let path = PathBuf::from(&p);
    if !path.exists() {
        let flag = if is_file {
            "--model FILE"
        } else {
            "--demos DIR"
        };
        return Err(Error::invalid(
            "view",
            format!(
                "the {} {p} that {} records is gone; give `sdmp-sweep view {} {flag}`",
                if is_file { "model" } else { "demonstrations" },
                over.result,
                over.result
            ),
        ));
    }
    Ok((is_file, path))
}

fn arm_of(entry: &Value, over: &Overrides) -> Result<(Arm, String)> {
    if over.arm.arm.is_some() {
        return over.arm.load_or_builtin();
    }
    let inputs = &entry["inputs"];
    if inputs.is_null() {
        return if entry["arm"]
            .as_str()
            .is_some_and(|a| a.starts_with("built-in"))
        {
            ArmArgs::default().load_or_builtin()
        } else {
            Err(Error::invalid(
                "view",
                format!(
                    "{} does not record its arm's file; give `sdmp-sweep view {} --arm URDF` (with --base/--tip if the sweep had them)",
                    over.result, over.result
                ),
            ))
        };
    }
    if let Some(p) = over.recorded(inputs, "map_file") {
        let m = StyleMap::load(existing_map(&p, over)?)?;
        return Ok((m.arm().clone(), m.file().arm.label.clone()));
    }
    match over.recorded(inputs, "arm_file") {
        None => ArmArgs::default().load_or_builtin(),
        Some(p) => {
            if !Path::new(&p).exists() {
                return Err(Error::invalid(
                    "view",
                    format!(
                        "the arm {p} that {} records is gone; give `sdmp-sweep view {} --arm URDF`",
                        over.result, over.result
                    ),
                ));
            }
            ArmArgs {
                arm: Some(PathBuf::from(p)),
                base: strings(&inputs["base"]),
                tip: strings(&inputs["tip"]),
                ..ArmArgs::default()
            }
            .load_or_builtin()
        }
    }
}

/// The style map a result records (`--map`), if it is still there.
fn existing_map(p: &str, over: &Overrides) -> Result<PathBuf> {
    let path = PathBuf::from(p);
    if path.exists() {
        Ok(path)
    } else {
        Err(Error::invalid(
            "view",
            format!(
                "the style map {p} that {} records is gone; give `sdmp-sweep view {} --model FILE --arm URDF`",
                over.result, over.result
            ),
        ))
    }
}

/// The model of a model file, of a style map (which embeds it), or learned from demos.
fn load_model(is_file: bool, path: &Path) -> Result<Model> {
    if let (true, Ok(map)) = (is_file, MapFile::load(path)) {
        Ok(map.model)
    } else if is_file {
        Model::load(path)
    } else {
        sdmp::answer::learn_default(path)
    }
}

fn setup_of(entry: &Value, fit: &Fitted) -> Result<RolloutSetup> {
    let s = &entry["setup"];
    let mut setup = RolloutSetup {
        y0: numbers(&s["y0"], "setup.y0")?,
        v0: match s.get("v0") {
            Some(v) => numbers(v, "setup.v0")?,
            None => Vec::new(),
        },
        goal: numbers(&s["goal"], "setup.goal")?,
        tau: s["tau"]
            .as_f64()
            .ok_or_else(|| Error::invalid("view", "the result's `setup.tau` is missing"))?,
        dt: s["dt"]
            .as_f64()
            .ok_or_else(|| Error::invalid("view", "the result's `setup.dt` is missing"))?,
        steps: s["steps"]
            .as_u64()
            .ok_or_else(|| Error::invalid("view", "the result's `setup.steps` is missing"))?
            as usize,
    };
    if let Some(o) = &fit.order {
        let pick = |v: &[f64]| -> Result<Vec<f64>> {
            o.iter()
                .map(|&i| {
                    v.get(i).copied().ok_or_else(|| Error::Dimension {
                        what: "the result's setup postures".into(),
                        expected: o.len(),
                        got: v.len(),
                    })
                })
                .collect()
        };
        setup.y0 = pick(&setup.y0)?;
        setup.goal = pick(&setup.goal)?;
    }
    Ok(setup)
}

fn mm(v: &Value) -> String {
    match v.as_f64() {
        Some(x) => format!("{:.2} mm", x * 1e3),
        None => "n/a".into(),
    }
}

fn target_label(t: &Target) -> String {
    match t {
        Target::Ball(b) => format!(
            "ball at ({:.3}, {:.3}, {:.3}) m, radius {:.1} mm",
            b.position[0],
            b.position[1],
            b.position[2],
            b.radius * 1e3
        ),
        Target::Obstacle(o) => format!(
            "obstacle {:.3}..{:.3} x {:.3}..{:.3} m, top {:.3} m",
            o.footprint_min[0],
            o.footprint_max[0],
            o.footprint_min[1],
            o.footprint_max[1],
            o.height
        ),
    }
}

fn measure_rows(entry: &Value, target: &Target, motion: &Motion) -> Vec<(String, String)> {
    let m = &entry["best"]["measures"];
    let mut rows = vec![("target".to_string(), target_label(target))];
    let met = entry["met"].as_bool().unwrap_or(false);
    match target {
        Target::Ball(_) => {
            rows.push((
                "verdict".into(),
                if met { "HIT" } else { "not met" }.to_string(),
            ));
            rows.push((
                "miss".into(),
                format!(
                    "{} at t = {}",
                    mm(&m["miss_distance"]),
                    m["miss_time"]
                        .as_f64()
                        .map_or("n/a".into(), |t| format!("{t:.3} s"))
                ),
            ));
            if let Some(v) = m["hit_speed"].as_f64() {
                rows.push(("tip speed at the hit".into(), format!("{v:.2} m/s")));
            }
        }
        Target::Obstacle(_) => {
            rows.push((
                "verdict".into(),
                if met { "CLEARED" } else { "not met" }.to_string(),
            ));
            rows.push(("clearance".into(), mm(&m["clearance"])));
        }
    }
    let t = &motion.trajectory.t;
    rows.push((
        "motion time".into(),
        format!("{:.3} s", t.last().copied().unwrap_or(0.0) - t[0]),
    ));
    if let Some(v) = m["limit_margin"].as_f64() {
        rows.push(("limit margin".into(), format!("{v:.3} rad")));
    }
    rows.extend(style_rows(
        entry,
        &entry["naturalness_demos"],
        entry["naturalness_outside_demos"].as_bool() == Some(true),
    ));
    // The model and arm labels name their files: file names only on the page.
    for k in ["model", "arm"] {
        if let Some(v) = entry[k].as_str() {
            rows.push((k.to_string(), report::view::file_names(v)));
        }
    }
    rows
}

/// The naturalness row (with the demos' `range` `{min, max}`, and `outside` said) and the
/// style row of a record.
fn style_rows(entry: &Value, range: &Value, outside: bool) -> Vec<(String, String)> {
    let mut rows = Vec::new();
    if let Some(n) = entry["best"]["measures"]["naturalness"].as_f64() {
        let span = match (range["min"].as_f64(), range["max"].as_f64()) {
            (Some(a), Some(b)) => format!(" (demos {a:.2} to {b:.2})"),
            _ => String::new(),
        };
        let out = if outside {
            ", OUTSIDE the demos' range"
        } else {
            ""
        };
        rows.push(("naturalness".into(), format!("{n:.2}{span}{out}")));
    }
    if let Some(s) = entry["best"]["style"].as_array() {
        let s: Vec<String> = s
            .iter()
            .filter_map(Value::as_f64)
            .map(|v| format!("{v:.3}"))
            .collect();
        rows.push(("style".into(), format!("[{}]", s.join(", "))));
    }
    rows
}

/// Re-derives the motions of every target in `values` (the first of `total` records)
/// and writes the page; returns the number of targets drawn.
fn write_page(path: &Path, values: &[Value], total: usize, over: &Overrides) -> Result<usize> {
    let usable: Vec<(usize, &Value)> = values
        .iter()
        .enumerate()
        .filter(|(_, v)| v.get("best").is_some_and(|b| !b.is_null()))
        .collect();
    let Some((_, first)) = usable.first() else {
        return Err(Error::invalid(
            "view",
            format!("{} holds no finished target to draw", over.result),
        ));
    };
    let (arm, _) = arm_of(first, over)?;
    let mut models: HashMap<(bool, PathBuf), (Model, Fitted)> = HashMap::new();
    let mut gaits = step::Models::new();
    let mut out = Vec::with_capacity(usable.len());
    let many = total > 1;
    for (i, entry) in usable {
        if step::is_step(entry) {
            out.push(step::view_target(entry, i, many, over, &arm, &mut gaits)?);
            continue;
        }
        let key = model_source(entry, over)?;
        if !models.contains_key(&key) {
            let user = load_model(key.0, &key.1)?;
            let fit = Fitted::new(&user, &arm)?;
            models.insert(key.clone(), (user, fit));
        }
        let (_, fit) = &models[&key];
        let text = serde_json::to_string(&entry["target"])
            .map_err(|e| Error::invalid("view", e.to_string()))?;
        let target = io::target::parse_str(&text, &over.result)?
            .into_iter()
            .next()
            .ok_or_else(|| Error::invalid("view", "a result without its target"))?;
        let setup = setup_of(entry, fit)?;
        let style = numbers(&entry["best"]["style"], "best.style")?;
        let best = measure::motion(&fit.fitted, &arm, &setup, &style)?;
        let outcome = target.evaluate(&best.trajectory.t, &best.elbow, &best.tip);
        let m = &entry["best"]["measures"];
        if let Some(rec) = m["miss_distance"].as_f64().or(m["clearance"].as_f64()) {
            if outcome.measure.is_finite() && (outcome.measure - rec).abs() > 1e-6 {
                eprintln!(
                    "warning: target {}: the re-derived motion's {} is {:.3} mm, the result records {:.3} mm: the model or arm changed since the sweep",
                    i + 1,
                    if matches!(target, Target::Ball(_)) { "miss" } else { "clearance" },
                    outcome.measure * 1e3,
                    rec * 1e3
                );
            }
        }
        let mut top = Vec::new();
        for (k, c) in entry["top"].as_array().into_iter().flatten().enumerate() {
            let Ok(s) = numbers(&c["style"], "top.style") else {
                continue;
            };
            if s == style {
                continue;
            }
            if let Ok(mo) = measure::motion(&fit.fitted, &arm, &setup, &s) {
                top.push((format!("candidate {}", k + 1), mo));
            }
        }
        let demos: Vec<Motion> = fit
            .fitted
            .styles
            .iter()
            .filter_map(|s| measure::motion(&fit.fitted, &arm, &setup, s).ok())
            .collect();
        let label = if many {
            format!("target {}: {}", i + 1, target_label(&target))
        } else {
            target_label(&target)
        };
        out.push(ViewTarget {
            label,
            measures: measure_rows(entry, &target, &best),
            target: target.into(),
            best,
            top,
            demos,
        });
    }
    report::view::write(path, &arm, &out)?;
    Ok(out.len())
}
