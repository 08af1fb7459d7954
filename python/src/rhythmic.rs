//! `sdmp.RhythmicModel`: a rhythmic SDMP (one periodic primitive whose style is learned
//! from many periodic demonstrations, [`sdmp::rhythmic`]), the model file of
//! `sdmp-sweep learn --rhythmic`, its f64 reference rollout and style inference.
//!
//! Its own class, not the discrete `Model` with a kind flag: the two share no method
//! with the same meaning and arguments (a rhythmic rollout takes a period, cycles and a
//! phase instead of a goal and a duration, inference also finds a period and a phase,
//! and a rhythmic model has no batched rollouts, sweep or style map), so each class
//! keeps one signature per method and a discrete-only call on a rhythmic model is a
//! `TypeError` of the argument, not a branch inside every method. The model file names
//! its kind (`"kind": "rhythmic"`); each class's `load` refuses the other kind with the
//! library's message (`ValueError`).
//!
//! The equations (per DoF d, phase `phi`, `tau = P / 2 pi`, anchor `g`, style `s`):
//!
//! ```text
//! tau dz/dt   = alpha_z (beta_z (g - y) - z) + f_d(phi; s),   tau dy/dt = z
//! tau dphi/dt = 1,   f_d(phi; s) = sum_j s_j sum_i psi_i(phi) w_dji / sum_i psi_i(phi)
//! psi_i(phi)  = exp(h_i (cos(phi - c_i) - 1))
//! ```
//!
//! The style and the period may change while moving ([`crate::schedule`]): `s(t)` and
//! `P(t)` blended linearly between keyframes, and with a style filter of time constant
//! `T` the forcing sees `s_f`, `T^2 s_f'' + 2 T s_f' + s_f = s(t)` (critically damped,
//! unit gain, from `s_f(0) = s(0)` at rest), so a style change costs no acceleration spike.
//!
//! A rollout starts from [`RhythmicSpec::nominal`] (the CLI's `rollout` defaults: the
//! nominal period, phase 0, on the cycle, about the anchor, at the nominal demo's sample
//! interval, 3 cycles), replaced by the keyword arguments, then one call of
//! [`sdmp::rhythmic::rollout`]: the same numbers as `sdmp-sweep rollout`'s CSV, with
//! `keyframes`, `style_filter` and `period_keyframes` those of `--keyframe`,
//! `--style-filter` and `--period-keyframe`.

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sdmp::rhythmic::{self as rh, RhythmicReport, RhythmicSettings, RhythmicSpec};

use crate::model::{array2, motion, to_py_invalid, vec1, Rollout};
use crate::schedule;
use crate::IntoPy;

/// Label of model JSON given as text (the place of a file name in messages).
const TEXT_LABEL: &str = "<model json>";

/// A learned rhythmic SDMP (the library's `RhythmicModel`, the JSON of
/// `sdmp-sweep learn --rhythmic`).
#[pyclass(module = "sdmp", frozen)]
pub struct RhythmicModel {
    inner: rh::RhythmicModel,
    /// The learning report (`None` for a model loaded from a file).
    report: Option<RhythmicReport>,
}

impl RhythmicModel {
    /// Learns with the GIL released ([`sdmp::rhythmic::learn`]).
    pub(crate) fn learn(
        py: Python<'_>,
        demos: &sdmp::learn::Demonstrations,
        settings: &RhythmicSettings,
    ) -> PyResult<RhythmicModel> {
        let cfg = settings.config().py()?;
        let (inner, report) = py.detach(|| rh::learn(demos, &cfg)).py()?;
        Ok(RhythmicModel {
            inner,
            report: Some(report),
        })
    }

    /// A per-demonstration value as a 1-D array.
    fn per_demo<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&rh::RhythmicDemo) -> f64,
    ) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.demos.iter().map(f).collect())
    }
}

/// The learning report as plain Python values (`json.loads` of its JSON).
fn to_python<'py>(py: Python<'py>, v: &RhythmicReport) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v)
        .map_err(|e| to_py_invalid("report", format!("could not serialise: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

#[pymethods]
impl RhythmicModel {
    /// Loads a rhythmic model file (written by `sdmp-sweep learn --rhythmic` or
    /// `RhythmicModel.save`); a discrete model file is a `ValueError` saying so.
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<RhythmicModel> {
        Ok(RhythmicModel {
            inner: rh::RhythmicModel::load(&path).py()?,
            report: None,
        })
    }

    /// Parses rhythmic model JSON text (what `to_json` gives), validated as `load` does.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<RhythmicModel> {
        Ok(RhythmicModel {
            inner: rh::RhythmicModel::from_json(text, TEXT_LABEL.as_ref()).py()?,
            report: None,
        })
    }

    /// Writes the model JSON (the CLI's format), atomically.
    fn save(&self, path: std::path::PathBuf) -> PyResult<()> {
        self.inner.save(&path).py()
    }

    /// The model JSON text (what `save` writes, without the final newline).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.inner)
            .map_err(|e| to_py_invalid("model", format!("could not serialise the model: {e}")))
    }

    /// What learning found, as plain Python values (`None` for a loaded model):
    /// `singular_values` (all M), `styles` (J), `styles_reason`, `nominal` (0-based), and
    /// `demos`, one dict per demonstration: `name`, `period` (s), `phase` (rad at its
    /// first sample), `skipped` (s of start transient), `cycles` (whole steady cycles
    /// used), `error` (per DoF: the RMS of its reproduction from its own style, period
    /// and phase over its steady cycles, as a fraction of the DoF's range),
    /// `acceleration_ratio` (peak |q''| of the reproduction over the demo's).
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.report.as_ref().map(|r| to_python(py, r)).transpose()
    }

    /// The singular values of the stacked forcing targets (all M), shape (M,).
    #[getter]
    fn singular_values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.singular_values)
    }

    /// The demonstrations' styles, the rows of S: shape (M, J).
    #[getter]
    fn styles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self.inner.styles.iter().flatten().copied().collect();
        array2(py, flat, self.inner.n_styles())
    }

    /// Each demonstration's period, s, shape (M,).
    #[getter]
    fn periods<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_demo(py, |d| d.period)
    }

    /// Each demonstration's phase at its first sample (its phase shift), rad in
    /// [0, 2 pi), shape (M,).
    #[getter]
    fn phases<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_demo(py, |d| d.phase)
    }

    /// Each demonstration's whole steady cycles used for learning.
    #[getter]
    fn cycles(&self) -> Vec<usize> {
        self.inner.demos.iter().map(|d| d.cycles).collect()
    }

    /// The demonstrations' names, in learning order.
    #[getter]
    fn demo_names(&self) -> Vec<String> {
        self.inner.demos.iter().map(|d| d.name.clone()).collect()
    }

    /// The nominal demonstration's period, s (the default rollout period).
    #[getter]
    fn period(&self) -> f64 {
        self.inner.period
    }

    /// The anchor g (the mean of the demonstrations' cycle centres), shape (D,).
    #[getter]
    fn anchor<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.anchor)
    }

    /// The DoF names, in column order.
    #[getter]
    fn dof_names(&self) -> Vec<String> {
        self.inner.dof_names.clone()
    }

    /// D.
    #[getter]
    fn dofs(&self) -> usize {
        self.inner.dofs()
    }

    /// J, the number of styles.
    #[getter]
    fn n_styles(&self) -> usize {
        self.inner.n_styles()
    }

    /// Index of the nominal demonstration (0-based).
    #[getter]
    fn nominal(&self) -> usize {
        self.inner.nominal
    }

    /// Demonstration k's own rollout (0-based; the CLI's `rollout --demo k+1`): `style`,
    /// `period`, `phase` (at its first steady sample), `cycles` (its steady cycles), `dt`,
    /// `skipped` (s from its first sample to that phase).
    fn demo_setup<'py>(&self, py: Python<'py>, k: usize) -> PyResult<Bound<'py, PyDict>> {
        let sp = RhythmicSpec::for_demo(&self.inner, k).py()?;
        let d = PyDict::new(py);
        d.set_item("style", PyArray1::from_slice(py, &self.inner.styles[k]))?;
        d.set_item("period", self.inner.demos[k].period)?;
        d.set_item("phase", sp.phase)?;
        d.set_item("cycles", sp.cycles)?;
        d.set_item("dt", sp.dt)?;
        d.set_item("skipped", self.inner.demos[k].skipped)?;
        Ok(d)
    }

    /// The f64 reference rollout (module docs): one `style` (J,), or a style schedule
    /// `keyframes`, a list of `(t, style (J,))` pairs (t in s, blended linearly, held
    /// outside; the CLI's `--keyframe T:S1,...`), exactly one of the two; `style_filter`
    /// (s), the time constant of a critically damped filter on the style (`--style-filter`);
    /// `period` (s), or a period schedule `period_keyframes`, a list of `(t, period)` pairs
    /// (`--period-keyframe T:P`), at most one of the two; `cycles`, `phase` (rad at t = 0),
    /// `start` (D,) a posture to settle from (default: on the cycle) with `start_velocity`
    /// (D,) (default at rest), `anchor` (D,), `dt` (s). Returns a `Rollout` with `t`, `q`,
    /// `qd`, `qdd`, `phase`, `period`.
    #[pyo3(signature = (style=None, period=None, cycles=None, phase=None, start=None,
        start_velocity=None, anchor=None, dt=None, keyframes=None, style_filter=None,
        period_keyframes=None))]
    #[allow(clippy::too_many_arguments)]
    fn rollout(
        &self,
        py: Python<'_>,
        style: Option<&Bound<'_, PyAny>>,
        period: Option<f64>,
        cycles: Option<f64>,
        phase: Option<f64>,
        start: Option<&Bound<'_, PyAny>>,
        start_velocity: Option<&Bound<'_, PyAny>>,
        anchor: Option<&Bound<'_, PyAny>>,
        dt: Option<f64>,
        keyframes: Option<&Bound<'_, PyAny>>,
        style_filter: Option<f64>,
        period_keyframes: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Rollout> {
        let m = &self.inner;
        let mut sp = RhythmicSpec::nominal(m);
        sp.style = schedule::style_schedule(style, keyframes)?;
        sp.style_filter = style_filter;
        if let Some(p) = schedule::period_schedule(period, period_keyframes)? {
            sp.period = p;
        }
        sp.cycles = cycles.unwrap_or(sp.cycles);
        sp.phase = phase.unwrap_or(sp.phase);
        sp.start = vec1(start, "start")?;
        sp.start_velocity = vec1(start_velocity, "start_velocity")?.unwrap_or_default();
        if sp.start.is_none() && !sp.start_velocity.is_empty() {
            return Err(to_py_invalid(
                "start_velocity",
                "needs start (without it the motion starts on the cycle)".into(),
            ));
        }
        if let Some(g) = vec1(anchor, "anchor")? {
            sp.anchor = g;
        }
        sp.dt = dt.unwrap_or(sp.dt);
        let r = py.detach(|| rh::rollout(m, &sp)).py()?;
        Rollout::from_rhythmic(py, r)
    }

    /// The style, period and phase of a new periodic motion, `t` (C,), `q` (C, D) in the
    /// model's DoF order (the CLI's `style --json`): returns `(style (J,), period s,
    /// phase rad at its first sample)`.
    fn infer_style<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64, f64)> {
        let demo = motion(t, q, self.inner.dofs())?;
        let s = py.detach(|| rh::infer(&self.inner, &demo)).py()?;
        Ok((PyArray1::from_vec(py, s.style), s.period, s.phase))
    }

    fn __repr__(&self) -> String {
        format!(
            "RhythmicModel(D={}, J={}, M={}, kernels={}, period={:.4}, dof_names={:?})",
            self.inner.dofs(),
            self.inner.n_styles(),
            self.inner.demos.len(),
            self.inner.n_kernels(),
            self.inner.period,
            self.inner.dof_names
        )
    }
}
