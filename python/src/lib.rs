//! `sdmp` for Python: the library's learning (discrete and rhythmic), rollouts, arm
//! kinematics and style sweep
//! with numpy arrays in and out (module `sdmp._sdmp`, re-exported by `sdmp`).
//!
//! This crate only converts: arrays to the library's validated types and back, library
//! errors to Python exceptions ([`to_py`]). Every number comes from the `sdmp` library,
//! so a model learned here is the model `sdmp-sweep learn` writes, and a sweep with the
//! same seed finds the CLI's best style. Long computations (learning, batched rollouts,
//! the sweep) run with the GIL released ([`Python::detach`]).

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

mod arm;
mod demos;
mod learn;
mod map;
mod model;
mod rhythmic;
mod schedule;
mod sweep;

/// A library error as a Python exception, with the CLI's message (`sdmp-sweep` prints
/// `error: {message}`): `OSError` for files that cannot be read or written,
/// `ValueError` for bad input (arguments, file contents, shapes, robot descriptions),
/// `RuntimeError` for numerical and GPU failures.
pub(crate) fn to_py(e: sdmp::Error) -> PyErr {
    let msg = e.to_string();
    match e {
        sdmp::Error::Io { source, .. } => match source.raw_os_error() {
            Some(code) => PyOSError::new_err((code, msg)),
            None => PyOSError::new_err(msg),
        },
        sdmp::Error::Parse { .. }
        | sdmp::Error::Invalid { .. }
        | sdmp::Error::Dimension { .. }
        | sdmp::Error::Robot { .. } => PyValueError::new_err(msg),
        sdmp::Error::Numerical { .. } | sdmp::Error::Gpu { .. } => PyRuntimeError::new_err(msg),
    }
}

/// `.map_err(to_py)` for library results.
pub(crate) trait IntoPy<T> {
    /// The result with a library error turned into a Python exception.
    fn py(self) -> PyResult<T>;
}

impl<T> IntoPy<T> for sdmp::Result<T> {
    fn py(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}

/// The extension module.
#[pymodule]
fn _sdmp(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<demos::Demos>()?;
    m.add_class::<model::Model>()?;
    m.add_class::<model::Rollout>()?;
    m.add_class::<rhythmic::RhythmicModel>()?;
    m.add_class::<arm::Arm>()?;
    m.add_class::<map::StyleMap>()?;
    m.add_function(wrap_pyfunction!(demos::load_demos, m)?)?;
    m.add_function(wrap_pyfunction!(learn::learn, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

/// `obj` as an N-D float array (any numeric dtype or nested list converts); a wrong
/// number of dimensions or a non-numeric value is a `ValueError` naming `what` and the
/// expected `shape` (e.g. `"(T, D)"`).
pub(crate) fn array<'py, T, D>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    shape: &str,
) -> PyResult<numpy::PyArrayLike<'py, T, D, numpy::AllowTypeChange>>
where
    T: numpy::Element + 'py,
    D: numpy::ndarray::Dimension + 'py,
    for<'a> Vec<T>: FromPyObject<'a, 'py>,
{
    obj.extract().map_err(|e: PyErr| {
        let py = obj.py();
        let got = py
            .import("numpy")
            .and_then(|np| np.call_method1("ndim", (obj,)))
            .and_then(|n| n.extract::<usize>());
        let want = shape.matches(',').count() + 1;
        match got {
            Ok(n) if n != want => PyValueError::new_err(format!(
                "invalid {what}: expected a {want}-D array of shape {shape}, got a {n}-D one"
            )),
            _ => PyValueError::new_err(format!(
                "invalid {what}: expected an array of numbers of shape {shape} ({})",
                e.value(py)
            )),
        }
    })
}
