//! `sdmp.Demos`: validated demonstrations, from files (`load_demos`, the CLI's readers)
//! or from numpy arrays (`Demos.from_arrays`).

use numpy::ndarray::{Ix1, Ix2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use sdmp::learn::{Demonstration, Demonstrations};

use crate::IntoPy;

/// A set of at least 2 demonstrations with the same DoFs (validated like the CLI's files).
#[pyclass(module = "sdmp", frozen)]
pub struct Demos {
    pub(crate) inner: Demonstrations,
}

/// Loads demonstrations: a folder of CSV files (file-name order) or one JSON file, the
/// formats of `sdmp-sweep learn --demos`.
#[pyfunction]
pub fn load_demos(path: std::path::PathBuf) -> PyResult<Demos> {
    Ok(Demos {
        inner: sdmp::io::demos::load(&path).py()?,
    })
}

#[pymethods]
impl Demos {
    /// Demonstrations from arrays: `times[m]` of shape (C_m,) in seconds, strictly
    /// increasing; `positions[m]` of shape (C_m, D). `dof_names` defaults to q1..qD
    /// (an arm is then driven by joint order); `names` to demo1..demoM.
    #[staticmethod]
    #[pyo3(signature = (times, positions, dof_names=None, names=None))]
    fn from_arrays(
        times: Vec<Bound<'_, PyAny>>,
        positions: Vec<Bound<'_, PyAny>>,
        dof_names: Option<Vec<String>>,
        names: Option<Vec<String>>,
    ) -> PyResult<Demos> {
        if times.len() != positions.len() {
            return Err(PyValueError::new_err(format!(
                "invalid demonstrations: {} time arrays but {} position arrays",
                times.len(),
                positions.len()
            )));
        }
        let times = times
            .iter()
            .map(|t| crate::array::<f64, Ix1>(t, "times", "(C,)"))
            .collect::<PyResult<Vec<_>>>()?;
        let positions = positions
            .iter()
            .map(|q| crate::array::<f64, Ix2>(q, "positions", "(C, D)"))
            .collect::<PyResult<Vec<_>>>()?;
        let dofs = positions.first().map_or(0, |p| p.as_array().ncols());
        let dof_names = dof_names.unwrap_or_else(|| (1..=dofs).map(|d| format!("q{d}")).collect());
        if let Some(n) = &names {
            if n.len() != times.len() {
                return Err(PyValueError::new_err(format!(
                    "invalid demonstrations: {} names for {} demonstrations",
                    n.len(),
                    times.len()
                )));
            }
        }
        let mut demos = Vec::with_capacity(times.len());
        for (m, (t, q)) in times.iter().zip(&positions).enumerate() {
            let name = names
                .as_ref()
                .map_or_else(|| format!("demo{}", m + 1), |n| n[m].clone());
            let q = q.as_array();
            let t = t.as_array();
            if q.nrows() != t.len() {
                return Err(PyValueError::new_err(format!(
                    "dimension mismatch in demonstration \"{name}\" positions: expected {} rows (one per time), got {}",
                    t.len(),
                    q.nrows()
                )));
            }
            // row-major [c][d], whatever the array's memory layout
            let flat: Vec<f64> = q.iter().copied().collect();
            demos
                .push(Demonstration::new(name, q.ncols(), t.iter().copied().collect(), flat).py()?);
        }
        Ok(Demos {
            inner: Demonstrations::new(dof_names, demos).py()?,
        })
    }

    /// M, the number of demonstrations.
    fn __len__(&self) -> usize {
        self.inner.len()
    }

    /// The DoF names, in column order.
    #[getter]
    fn dof_names(&self) -> Vec<String> {
        self.inner.dof_names().to_vec()
    }

    /// The demonstrations' names.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner
            .demos()
            .iter()
            .map(|d| d.name().to_string())
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Demos(M={}, D={}, dof_names={:?})",
            self.inner.len(),
            self.inner.dofs(),
            self.inner.dof_names()
        )
    }
}
