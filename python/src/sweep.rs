//! `sdmp.sweep`: the style search of `sdmp-sweep --target T.json --model M`, returning
//! the content of `result.json`.
//!
//! One call of the answering layer the CLI calls ([`sdmp::answer`]), with the sweep for
//! every target: the model's DoFs are fitted to the arm's joints by name
//! ([`sdmp::arm::Arm::joint_order`], by order for q1..qD), each target is swept in its
//! situation (defaults < the target's own `start`/`goal`/`duration` keys < the keyword
//! arguments, [`sdmp::sweep::Situation::resolve`]), with [`sdmp::sweep::sweep`] and a
//! [`SweepConfig`] of `samples`, `rounds`, `top`, `seed` (the CLI's defaults), and the
//! result gets the CLI's labels. So with the same seed and backend the best style is
//! the CLI's (`--search sweep`), to the last bit of the JSON.
//!
//! One addition to the JSON: `best["trajectory"]`, the best style's f64 reference motion
//! as numpy arrays (`t`, `q`, `qd`, `qdd` in the model's DoF order, `tip`, `elbow`),
//! what `--trajectory best.csv` writes.

use std::path::PathBuf;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use sdmp::answer;
use sdmp::engine::BackendChoice;
use sdmp::io;
use sdmp::sweep::situation::SituationSpec;
use sdmp::sweep::{SweepConfig, SweepResult};
use sdmp::{Error, Result};

use crate::arm::Arm;
use crate::model::Model;
use crate::IntoPy;

/// Label of a dict target in error messages (the place of a file name).
const DICT_LABEL: &str = "<target dict>";

/// The target entries of a dict (or list of dicts), a `str`/`PathLike` path, or JSON text
/// passed as a path that does not exist is still a path: OSError.
pub(crate) fn entries(
    py: Python<'_>,
    target: &Bound<'_, PyAny>,
) -> PyResult<(Vec<io::target::Entry>, String)> {
    if target.is_instance_of::<PyDict>() || target.is_instance_of::<PyList>() {
        let json = py.import("json")?;
        let text: String = json.call_method1("dumps", (target,))?.extract()?;
        let e = io::target::parse_entries(&text, DICT_LABEL).py()?;
        return Ok((e, DICT_LABEL.to_string()));
    }
    let path: PathBuf = if target.is_instance_of::<PyString>() {
        PathBuf::from(target.extract::<String>()?)
    } else {
        target.extract::<PathBuf>().map_err(|_| {
            PyValueError::new_err(
                "invalid target: expected a dict such as {\"ball\": {...}}, a list of them, or a path to a target file",
            )
        })?
    };
    let e = io::target::load_entries(&path).py()?;
    Ok((e, path.display().to_string()))
}

pub(crate) fn backend_choice(name: &str) -> Result<BackendChoice> {
    match name.to_ascii_lowercase().as_str() {
        "auto" => Ok(BackendChoice::Auto),
        "cpu" => Ok(BackendChoice::Cpu),
        "gpu" => Ok(BackendChoice::Gpu),
        other => Err(Error::invalid(
            "--backend",
            format!("`{other}` is not one of auto, gpu, cpu"),
        )),
    }
}

/// Collects the answers of [`sdmp::answer`] in target order, each best motion's
/// trajectory in the model's DoF order (what `best["trajectory"]` holds); the first
/// error stops the run with it.
#[derive(Default)]
pub(crate) struct Collect(pub(crate) Vec<SweepResult>);

impl answer::Sink for Collect {
    fn answer(&mut self, _index: usize, a: Result<answer::Answered<'_>>) -> Result<()> {
        let mut a = a?;
        if let Some(m) = a.result.best_motion.as_mut() {
            m.trajectory = sdmp::rollout::reordered(&m.trajectory, &a.source.user.dof_names)?;
        }
        self.0.push(a.result);
        Ok(())
    }
}

/// Sweeps every target (the Rust work, without the GIL) through the answering layer,
/// always with the sweep (as `sdmp-sweep --search sweep`): results in target order and
/// the backend note of `auto`.
#[allow(clippy::too_many_arguments)]
fn run(
    model: &sdmp::model::Model,
    arm: &sdmp::arm::Arm,
    arm_label: &str,
    entries: Vec<io::target::Entry>,
    source: &str,
    flags: &SituationSpec,
    cfg: &SweepConfig,
    backend: BackendChoice,
) -> Result<(Vec<SweepResult>, Option<String>)> {
    cfg.validate()?;
    let label = "sdmp.Model (Python)".to_string();
    let entries = answer::situated(entries, source);
    let question = answer::Question {
        entries: &entries,
        flags,
        map: None,
        sources: answer::Sources::one(answer::Source::new(model.clone(), arm, label, None)?),
        arm: (arm.clone(), arm_label.to_string()),
        arm_inputs: Default::default(),
    };
    let options = answer::Options {
        cfg: cfg.clone(),
        search: answer::Search::Sweep,
        backend,
        ..answer::Options::default()
    };
    let (mut answerer, note) = answer::Answerer::new(question, options)?;
    let mut out = Collect::default();
    answerer.run(&vec![false; entries.len()], &mut out)?;
    Ok((out.0, note))
}

/// The result JSON of one target as a Python dict, with the best motion's arrays.
pub(crate) fn to_dict<'py>(
    py: Python<'py>,
    r: &SweepResult,
    index: usize,
    note: Option<&str>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut v = serde_json::to_value(r)
        .map_err(|e| PyValueError::new_err(format!("invalid result: could not serialise: {e}")))?;
    if let serde_json::Value::Object(m) = &mut v {
        if let (Some(c), Some(serde_json::Value::Object(b))) = (note, m.get_mut("backend")) {
            b.insert("choice".into(), serde_json::Value::String(c.to_string()));
        }
        m.insert("target_index".into(), serde_json::Value::from(index));
    }
    let text = serde_json::to_string(&v)
        .map_err(|e| PyValueError::new_err(format!("invalid result: could not serialise: {e}")))?;
    let d = py.import("json")?.call_method1("loads", (text,))?;
    if let Some(m) = &r.best_motion {
        let tr = &m.trajectory;
        let n = tr.len();
        let dn = tr.dofs();
        let arr = |v: &[f64], cols: usize| -> PyResult<Bound<'py, PyAny>> {
            Ok(Array2::from_shape_vec((n, cols), v.to_vec())
                .map_err(|e| PyValueError::new_err(e.to_string()))?
                .into_pyarray(py)
                .into_any())
        };
        let pts = |p: &[[f64; 3]]| -> Bound<'py, PyAny> {
            Array2::from_shape_fn((p.len(), 3), |(k, c)| p[k][c])
                .into_pyarray(py)
                .into_any()
        };
        let t = PyDict::new(py);
        t.set_item("t", PyArray1::from_slice(py, &tr.t))?;
        t.set_item("q", arr(&tr.positions, dn)?)?;
        t.set_item("qd", arr(&tr.velocities, dn)?)?;
        t.set_item("qdd", arr(&tr.accelerations, dn)?)?;
        t.set_item("tip", pts(&m.tip))?;
        t.set_item("elbow", pts(&m.elbow))?;
        t.set_item("dof_names", tr.dof_names.clone())?;
        d.get_item("best")?.set_item("trajectory", t)?;
    }
    Ok(d)
}

/// Searches style space for the motion of `arm` under `model` that meets `target` (a
/// dict such as `{"ball": {"position": [x, y, z], "radius": r}}`, a list of them, or a
/// target file), as `sdmp-sweep --target T --model M`. Returns `result.json`'s content
/// as a dict (a list for several targets), plus `best["trajectory"]` (numpy arrays).
/// `backend`: `"auto"`, `"cpu"`, `"gpu"`; `samples`, `rounds`, `top`, `seed`: the CLI's
/// defaults when None (65536, 4, 5, 1); `start`, `goal`, `duration`, `tau` replace the
/// situation like the CLI's flags (`duration` a number, or `(min, max)` for the search to
/// choose it in, as `--duration MIN,MAX`).
#[pyfunction]
#[pyo3(signature = (model, arm, target, backend="auto", samples=None, seed=None, rounds=None,
    top=None, start=None, goal=None, duration=None, tau=None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep<'py>(
    py: Python<'py>,
    model: &Model,
    arm: &Arm,
    target: &Bound<'py, PyAny>,
    backend: &str,
    samples: Option<usize>,
    seed: Option<u64>,
    rounds: Option<usize>,
    top: Option<usize>,
    start: Option<&Bound<'py, PyAny>>,
    goal: Option<&Bound<'py, PyAny>>,
    duration: Option<&Bound<'py, PyAny>>,
    tau: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let (entries, source) = entries(py, target)?;
    let (duration, duration_range) = duration_arg(duration, tau.is_some())?;
    let choice = backend_choice(backend).py()?;
    let d = SweepConfig::default();
    let cfg = SweepConfig {
        samples: samples.unwrap_or(d.samples),
        rounds: rounds.unwrap_or(d.rounds),
        top: top.unwrap_or(d.top),
        seed: seed.unwrap_or(d.seed),
        ..d
    };
    let flags = SituationSpec {
        start: crate::model::vec1(start, "start")?,
        goal: crate::model::vec1(goal, "goal")?,
        duration,
        tau,
        duration_range,
        start_velocity: None,
    };
    let (m, a, label) = (&model.inner, &arm.inner, arm.label.as_str());
    let (results, note) = py
        .detach(|| run(m, a, label, entries, &source, &flags, &cfg, choice))
        .py()?;
    to_py(py, &results, note.as_deref())
}

/// A `duration` keyword's duration and duration range.
type DurationArg = (Option<f64>, Option<(f64, f64)>);

/// The `duration` keyword: a number (s), or `(min, max)` for the search to choose the
/// duration in (`0 < min <= max`; not with `tau`), as the CLI's `--duration MIN,MAX`.
fn duration_arg(d: Option<&Bound<'_, PyAny>>, tau: bool) -> PyResult<DurationArg> {
    let Some(d) = d else {
        return Ok((None, None));
    };
    if let Ok(t) = d.extract::<f64>() {
        return Ok((Some(t), None));
    }
    let Ok((min, max)) = d.extract::<(f64, f64)>() else {
        return Err(PyValueError::new_err(
            "invalid duration: expected a number (s) or a range (min, max)",
        ));
    };
    if !(min > 0.0 && min <= max && max.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "invalid duration: expected a range (min, max) with 0 < min <= max (s), got ({min}, {max})"
        )));
    }
    if tau {
        return Err(PyValueError::new_err(
            "invalid duration: a range (min, max) is not allowed with tau: the search chooses the duration and tau follows it",
        ));
    }
    Ok((None, Some((min, max))))
}

/// The answers as Python: one target's dict ([`to_dict`]), or a list of them for several.
pub(crate) fn to_py<'py>(
    py: Python<'py>,
    results: &[SweepResult],
    note: Option<&str>,
) -> PyResult<Bound<'py, PyAny>> {
    if results.len() == 1 {
        return to_dict(py, &results[0], 0, note);
    }
    let list = PyList::empty(py);
    for (i, r) in results.iter().enumerate() {
        list.append(to_dict(py, r, i, note)?)?;
    }
    Ok(list.into_any())
}
