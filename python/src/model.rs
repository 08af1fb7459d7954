//! `sdmp.Model`: a discrete SDMP learned by [`crate::learn`] (paper II.C, steps
//! (i)-(iv)), the model JSON of the CLI, style inference, the f64 reference rollout and
//! batched f32 rollouts.
//!
//! A rollout's situation is resolved as the CLI's `rollout` does
//! ([`sdmp::sweep::situation`]): the demonstrations' mean start and goal and the nominal
//! duration by default, replaced by `start`, `goal`, `duration`, `tau`; `dt` replaces the
//! model's sample interval; `steps = max(1, round(duration / dt))`, so a result has
//! `T = steps + 1` samples.
//!
//! Batched rollouts are the library's [`SetupBatch`] (the f32 step of `ARCHITECTURE.md`,
//! the arithmetic of the CPU and GPU engines), run with the GIL released and writing
//! straight into the returned numpy array: full trajectories with the f32 twin per row,
//! final states with the lane integrator.
//!
//! Learning itself is [`crate::learn`].

use std::f64::consts::TAU;

use numpy::ndarray::{Array1, Array2};
use numpy::ndarray::{Ix1, Ix2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sdmp::learn::{self as sdmp_learn, Demonstration};
use sdmp::rollout::batch::SetupBatch;
use sdmp::rollout::{self as ro, RolloutSpec, StyleSchedule};
use sdmp::sweep::situation::{Situation, SituationSpec, FLAGS};
use sdmp::{Error, Result};

use crate::IntoPy;

/// A learned SDMP (the library's `Model`, the JSON of `sdmp-sweep learn`).
#[pyclass(module = "sdmp", frozen)]
pub struct Model {
    pub(crate) inner: sdmp::model::Model,
}

/// A rolled-out trajectory: `t` (T,), `q`, `qd`, `qdd` (T, D), rad, rad/s, rad/s^2;
/// unpacks as `t, q, qd, qdd = rollout`. A rhythmic rollout also has `phase` and
/// `period` (T,) (`None` for a discrete one).
#[pyclass(module = "sdmp", frozen)]
pub struct Rollout {
    t: Py<PyArray1<f64>>,
    q: Py<PyArray2<f64>>,
    qd: Py<PyArray2<f64>>,
    qdd: Py<PyArray2<f64>>,
    phase: Option<Py<PyArray1<f64>>>,
    period: Option<Py<PyArray1<f64>>>,
}

#[pymethods]
impl Rollout {
    /// Sample times `t_k = k dt`, s, shape (T,).
    #[getter]
    fn t(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.t.clone_ref(py)
    }
    /// Positions, shape (T, D).
    #[getter]
    fn q(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.q.clone_ref(py)
    }
    /// Velocities, shape (T, D).
    #[getter]
    fn qd(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.qd.clone_ref(py)
    }
    /// Accelerations, shape (T, D).
    #[getter]
    fn qdd(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.qdd.clone_ref(py)
    }
    /// A rhythmic rollout's phase at each sample, rad in [0, 2 pi) (the CLI's `phase`
    /// column); `None` for a discrete rollout.
    #[getter]
    fn phase(&self, py: Python<'_>) -> Option<Py<PyArray1<f64>>> {
        self.phase.as_ref().map(|a| a.clone_ref(py))
    }
    /// A rhythmic rollout's period at each sample, s (the CLI's `period` column); `None`
    /// for a discrete rollout.
    #[getter]
    fn period(&self, py: Python<'_>) -> Option<Py<PyArray1<f64>>> {
        self.period.as_ref().map(|a| a.clone_ref(py))
    }
    /// `t, q, qd, qdd = rollout`.
    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let parts = (
            self.t.clone_ref(py),
            self.q.clone_ref(py),
            self.qd.clone_ref(py),
            self.qdd.clone_ref(py),
        );
        parts
            .into_pyobject(py)?
            .into_any()
            .try_iter()
            .map(|i| i.into_any())
    }
    fn __repr__(&self, py: Python<'_>) -> String {
        let s = self.q.bind(py).shape();
        format!("Rollout(T={}, D={})", s[0], s[1])
    }
}

/// `rows x cols` row-major values as a numpy array (moved, not copied).
pub(crate) fn array2<'py>(
    py: Python<'py>,
    v: Vec<f64>,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows = v.len().checked_div(cols).unwrap_or(0);
    Array2::from_shape_vec((rows, cols), v)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

impl Rollout {
    pub(crate) fn from_trajectory(py: Python<'_>, tr: ro::Trajectory) -> PyResult<Rollout> {
        let d = tr.dofs();
        Ok(Rollout {
            t: Array1::from_vec(tr.t).into_pyarray(py).unbind(),
            q: array2(py, tr.positions, d)?.unbind(),
            qd: array2(py, tr.velocities, d)?.unbind(),
            qdd: array2(py, tr.accelerations, d)?.unbind(),
            phase: None,
            period: None,
        })
    }

    /// A rhythmic rollout, its phase wrapped to [0, 2 pi) as the CLI writes it.
    pub(crate) fn from_rhythmic(
        py: Python<'_>,
        r: sdmp::rhythmic::RhythmicTrajectory,
    ) -> PyResult<Rollout> {
        let phase: Vec<f64> = r.phase.iter().map(|p| p.rem_euclid(TAU)).collect();
        let mut out = Rollout::from_trajectory(py, r.trajectory)?;
        out.phase = Some(PyArray1::from_vec(py, phase).unbind());
        out.period = Some(PyArray1::from_vec(py, r.period).unbind());
        Ok(out)
    }
}

/// [`situation`] of the Python arguments (`start`, `goal`: 1-D arrays or `None`).
fn situation_py(
    model: &sdmp::model::Model,
    start: Option<&Bound<'_, PyAny>>,
    goal: Option<&Bound<'_, PyAny>>,
    duration: Option<f64>,
    tau: Option<f64>,
    dt: Option<f64>,
) -> PyResult<Situation> {
    let (start, goal) = (vec1(start, "start")?, vec1(goal, "goal")?);
    situation(model, start, goal, duration, tau, dt).py()
}

/// The situation of a rollout (see the module docs).
fn situation(
    model: &sdmp::model::Model,
    start: Option<Vec<f64>>,
    goal: Option<Vec<f64>>,
    duration: Option<f64>,
    tau: Option<f64>,
    dt: Option<f64>,
) -> Result<Situation> {
    let spec = SituationSpec {
        start,
        goal,
        duration,
        tau,
        duration_range: None,
        start_velocity: None,
    };
    let mut sit = Situation::default_for(model)?.with(&spec, FLAGS, "")?;
    if let Some(dt) = dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::invalid(
                "dt",
                format!("must be finite and > 0 s, got {dt}"),
            ));
        }
        sit.dt = dt;
    }
    Ok(sit)
}

/// An optional 1-D array (any numeric dtype, or a list) as a Vec.
pub(crate) fn vec1(a: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<Vec<f64>>> {
    a.map(|a| {
        Ok(crate::array::<f64, Ix1>(a, what, "(D,)")?
            .as_array()
            .to_vec())
    })
    .transpose()
}

/// A new motion `t` (C,), `q` (C, D) with D = `dofs` as a validated demonstration
/// named "motion" (the CLI's `style --motion`).
pub(crate) fn motion(
    t: &Bound<'_, PyAny>,
    q: &Bound<'_, PyAny>,
    dofs: usize,
) -> PyResult<Demonstration> {
    let t = crate::array::<f64, Ix1>(t, "t", "(C,)")?;
    let q = crate::array::<f64, Ix2>(q, "q", "(C, D)")?;
    let (t, q) = (t.as_array(), q.as_array());
    if q.nrows() != t.len() {
        return Err(PyValueError::new_err(format!(
            "dimension mismatch in motion positions: expected {} rows (one per time), got {}",
            t.len(),
            q.nrows()
        )));
    }
    if q.ncols() != dofs {
        return Err(to_dim("motion DoFs", dofs, q.ncols()));
    }
    Demonstration::new(
        "motion",
        q.ncols(),
        t.iter().copied().collect(),
        q.iter().copied().collect(),
    )
    .py()
}

#[pymethods]
impl Model {
    /// Loads a model JSON (written by `sdmp-sweep learn` or `Model.save`).
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<Model> {
        Ok(Model {
            inner: sdmp::model::Model::load(&path).py()?,
        })
    }

    /// Parses model JSON text (what `to_json` gives), validated as `load` does; a
    /// rhythmic model's JSON is a `ValueError` saying so.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Model> {
        Ok(Model {
            inner: sdmp::model::Model::from_json(text, "<model json>".as_ref()).py()?,
        })
    }

    /// Writes the model JSON (the CLI's format), atomically.
    fn save(&self, path: std::path::PathBuf) -> PyResult<()> {
        self.inner.save(&path).py()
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

    /// Demonstration k's own setup (0-based): `style`, `start`, `goal`, `tau`,
    /// `duration`, `dt`.
    fn demo_setup<'py>(&self, py: Python<'py>, k: usize) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.demo_setup(k).py()?;
        let d = PyDict::new(py);
        d.set_item("style", PyArray1::from_vec(py, s.style))?;
        d.set_item("start", PyArray1::from_vec(py, s.y0))?;
        d.set_item("goal", PyArray1::from_vec(py, s.goal))?;
        d.set_item("tau", s.tau)?;
        d.set_item("duration", s.duration)?;
        d.set_item("dt", s.dt)?;
        Ok(d)
    }

    /// The model JSON text (what `save` writes).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.inner)
            .map_err(|e| PyValueError::new_err(format!("could not serialise the model: {e}")))
    }

    /// The style of a new motion (least squares on the learned basis): `t` (C,), `q`
    /// (C, D) in the model's DoF order. Returns shape (J,).
    fn infer_style<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let demo = motion(t, q, self.inner.dofs())?;
        let s = sdmp_learn::infer_style(&self.inner, &demo).py()?;
        Ok(PyArray1::from_vec(py, s))
    }

    /// The f64 reference rollout of one style (J,) in a situation (module docs).
    #[pyo3(signature = (style, start=None, goal=None, duration=None, dt=None, tau=None))]
    #[allow(clippy::too_many_arguments)]
    fn rollout(
        &self,
        py: Python<'_>,
        style: &Bound<'_, PyAny>,
        start: Option<&Bound<'_, PyAny>>,
        goal: Option<&Bound<'_, PyAny>>,
        duration: Option<f64>,
        dt: Option<f64>,
        tau: Option<f64>,
    ) -> PyResult<Rollout> {
        let m = &self.inner;
        let style = crate::array::<f64, Ix1>(style, "style", "(J,)")?
            .as_array()
            .to_vec();
        if style.len() != m.n_styles() {
            return Err(to_py_invalid(
                "style",
                format!("expected {} values, got {}", m.n_styles(), style.len()),
            ));
        }
        let sit = situation_py(m, start, goal, duration, tau, dt)?;
        let sp = RolloutSpec {
            style: StyleSchedule::Constant(style),
            y0: sit.start.clone(),
            v0: sit.start_velocity.clone(),
            goal: sit.goal.clone(),
            tau: sit.tau,
            dt: sit.dt,
            duration: sit.duration,
        };
        let tr = py.detach(|| ro::rollout(m, &sp)).py()?;
        Rollout::from_trajectory(py, tr)
    }

    /// Batched f32 rollouts of `styles` (N, J) in one situation: positions (N, T, D), or
    /// with `final_only=True` the final positions (N, D) (workload W1). float32.
    #[pyo3(signature = (styles, start=None, goal=None, duration=None, dt=None, tau=None, final_only=false))]
    #[allow(clippy::too_many_arguments)]
    fn rollout_batch<'py>(
        &self,
        py: Python<'py>,
        styles: &Bound<'py, PyAny>,
        start: Option<&Bound<'py, PyAny>>,
        goal: Option<&Bound<'py, PyAny>>,
        duration: Option<f64>,
        dt: Option<f64>,
        tau: Option<f64>,
        final_only: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        let (jn, dn) = (m.n_styles(), m.dofs());
        let styles = crate::array::<f32, Ix2>(styles, "styles", "(N, J)")?;
        let view = styles.as_array();
        if view.ncols() != jn {
            return Err(to_py_invalid(
                "styles",
                format!(
                    "expected shape (N, {jn}) (one style of J = {jn} per row), got (N, {})",
                    view.ncols()
                ),
            ));
        }
        let n = view.nrows();
        if let Some(bad) = view.iter().find(|v| !v.is_finite()) {
            return Err(to_py_invalid("styles", format!("`{bad}` is not finite")));
        }
        // the caller's buffer when it is C-contiguous float32, else one row-major copy
        let owned: Vec<f32>;
        let flat: &[f32] = match styles.as_slice() {
            Ok(s) => s,
            Err(_) => {
                owned = view.iter().copied().collect();
                &owned
            }
        };
        let sit = situation_py(m, start, goal, duration, tau, dt)?;
        let batch = SetupBatch::new(m, &sit.setup()).py()?;
        if final_only {
            let out = PyArray2::<f32>::zeros(py, [n, dn], false);
            {
                let mut rw = out.readwrite();
                let buf = rw
                    .as_slice_mut()
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
                py.detach(|| batch.final_positions(flat, buf)).py()?;
            }
            Ok(out.into_any())
        } else {
            let out = PyArray3::<f32>::zeros(py, [n, batch.samples(), dn], false);
            {
                let mut rw = out.readwrite();
                let buf = rw
                    .as_slice_mut()
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
                py.detach(|| batch.positions(flat, buf)).py()?;
            }
            Ok(out.into_any())
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(D={}, J={}, M={}, kernels={}, dof_names={:?})",
            self.inner.dofs(),
            self.inner.n_styles(),
            self.inner.demos.len(),
            self.inner.n_kernels(),
            self.inner.dof_names
        )
    }
}

pub(crate) fn to_py_invalid(what: &str, msg: String) -> PyErr {
    crate::to_py(Error::invalid(what, msg))
}

fn to_dim(what: &str, expected: usize, got: usize) -> PyErr {
    crate::to_py(Error::Dimension {
        what: what.into(),
        expected,
        got,
    })
}
