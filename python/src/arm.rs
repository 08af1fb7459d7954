//! `sdmp.Arm`: a serial revolute chain (the built-in 4-DoF arm or one from a URDF) and
//! its forward kinematics, tip and elbow points in the base frame, m.

use numpy::ndarray::{Array2, Ix2};
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use sdmp::Error;

use crate::IntoPy;

/// `(tip, elbow)` paths, each (T, 3).
type Points<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// A serial revolute arm.
#[pyclass(module = "sdmp", frozen)]
pub struct Arm {
    pub(crate) inner: sdmp::arm::Arm,
    /// How the CLI labels it in `result.json` (`arm`).
    pub(crate) label: String,
    /// The URDF document it was read from (a style map embeds it).
    pub(crate) urdf: String,
}

#[pymethods]
impl Arm {
    /// The arm of a URDF file, from `base` (default: the root link) to `tip` (default:
    /// the only leaf link), as `sdmp-sweep --arm URDF [--base LINK] [--tip LINK]`.
    #[staticmethod]
    #[pyo3(signature = (path, base=None, tip=None))]
    fn from_urdf(path: std::path::PathBuf, base: Option<&str>, tip: Option<&str>) -> PyResult<Arm> {
        let inner = sdmp::arm::Arm::from_urdf_file(&path, base, tip).py()?;
        let urdf = std::fs::read_to_string(&path)
            .map_err(|e| sdmp::Error::io(&path, e))
            .py()?;
        let label = if base.is_some() || tip.is_some() {
            format!(
                "{} ({} -> {})",
                path.display(),
                inner.base_link(),
                inner.tip_link()
            )
        } else {
            path.display().to_string()
        };
        Ok(Arm { inner, label, urdf })
    }

    /// The built-in 4-DoF arm (`examples/arm4.urdf`), the CLI's default.
    #[staticmethod]
    fn builtin() -> Arm {
        let inner = sdmp::arm::Arm::builtin();
        let label = format!("built-in {} (examples/arm4.urdf)", inner.name());
        Arm {
            inner,
            label,
            urdf: sdmp::arm::BUILTIN_URDF.to_string(),
        }
    }

    /// The joint names, in chain order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names().to_vec()
    }

    /// The number of joints D.
    #[getter]
    fn dofs(&self) -> usize {
        self.inner.dof()
    }

    /// Joint limits, shape (D, 2): lower, upper (rad).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let l = self.inner.limits();
        Array2::from_shape_fn((l.len(), 2), |(i, k)| if k == 0 { l[i].0 } else { l[i].1 })
            .into_pyarray(py)
    }

    /// Forward kinematics of postures `q` (T, D) in joint order: `(tip, elbow)`, each
    /// of shape (T, 3), m, base frame.
    fn fk<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Points<'py>> {
        let q = crate::array::<f64, Ix2>(q, "q", "(T, D)")?;
        let q = q.as_array();
        let d = self.inner.dof();
        if q.ncols() != d {
            return Err(crate::to_py(Error::Dimension {
                what: "postures q (T x D, one column per joint)".into(),
                expected: d,
                got: q.ncols(),
            }));
        }
        if let Some(bad) = q.iter().find(|v| !v.is_finite()) {
            return Err(crate::to_py(Error::invalid(
                "q",
                format!("`{bad}` is not finite"),
            )));
        }
        let t = q.nrows();
        let mut tip = Array2::<f64>::zeros((t, 3));
        let mut elbow = Array2::<f64>::zeros((t, 3));
        let mut row = vec![0.0; d];
        for (k, qk) in q.outer_iter().enumerate() {
            for (r, v) in row.iter_mut().zip(qk.iter()) {
                *r = *v;
            }
            let p = self.inner.fk(&row);
            for c in 0..3 {
                tip[(k, c)] = p.tip[c];
                elbow[(k, c)] = p.elbow[c];
            }
        }
        Ok((tip.into_pyarray(py), elbow.into_pyarray(py)))
    }

    fn __repr__(&self) -> String {
        format!(
            "Arm({}, D={}, joints={:?})",
            self.label,
            self.inner.dof(),
            self.inner.joint_names()
        )
    }
}
