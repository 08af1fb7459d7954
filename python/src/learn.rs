//! `sdmp.learn`: the demonstrations and the learning options -> one call of the library's
//! learning, discrete ([`sdmp::learn::learn`], paper II.C steps (i)-(iv)) or rhythmic
//! ([`sdmp::rhythmic::learn`], `rhythmic=True`).
//!
//! The options are the library's [`LearnSettings`] and [`RhythmicSettings`], checked there
//! with the messages of `sdmp-sweep learn` (and `learn --rhythmic`). An option of the
//! other kind (`form` with `rhythmic=True`, `skip_cycles` without) is a `ValueError`.

use pyo3::prelude::*;
use sdmp::learn::{self as sdmp_learn, form_from_name, regressor_from_name, LearnSettings};
use sdmp::rhythmic::RhythmicSettings;

use crate::demos::Demos;
use crate::model::{to_py_invalid, Model};
use crate::rhythmic::RhythmicModel;
use crate::IntoPy;

/// Learns one SDMP from the demonstrations (paper II.C). Every `None` is the library's
/// (and `sdmp-sweep learn`'s) default: J by leave-one-out (`styles` = J or `energy` = E
/// instead), 50 kernels, GPR (`"lwr"`, `"ls"`), the form by the rest rule (`"paper"`,
/// `"acceleration"`), alpha_z = 25, beta_z = alpha_z / 4, alpha_x = 3, tau such that
/// x = 0.05 at the end of the nominal demonstration.
///
/// With `rhythmic=True` a rhythmic SDMP ([`RhythmicModel`], the CLI's
/// `learn --rhythmic`): `None` is then the library's rhythmic default (50 periodic
/// kernels, the rhythmic J rule), `skip_cycles` and `phase_origin` (`"JOINT:max|min"`)
/// are its options, and the discrete-only `form`, `alpha_x`, `tau`, `goal_scaling` are
/// refused.
#[pyfunction]
#[pyo3(signature = (demos, styles=None, energy=None, kernels=None, regressor=None, form=None,
    alpha_z=None, beta_z=None, alpha_x=None, tau=None, goal_scaling=false, rhythmic=false,
    skip_cycles=None, phase_origin=None))]
#[allow(clippy::too_many_arguments)]
pub fn learn(
    py: Python<'_>,
    demos: &Demos,
    styles: Option<usize>,
    energy: Option<f64>,
    kernels: Option<usize>,
    regressor: Option<String>,
    form: Option<String>,
    alpha_z: Option<f64>,
    beta_z: Option<f64>,
    alpha_x: Option<f64>,
    tau: Option<f64>,
    goal_scaling: bool,
    rhythmic: bool,
    skip_cycles: Option<usize>,
    phase_origin: Option<String>,
) -> PyResult<Py<PyAny>> {
    let d = &demos.inner;
    let defaults = LearnSettings::default();
    let regressor = regressor
        .as_deref()
        .map_or(Ok(defaults.regressor), regressor_from_name)
        .py()?;
    let alpha_z = alpha_z.unwrap_or(defaults.alpha_z);
    if rhythmic {
        for (given, name) in [
            (form.is_some(), "form"),
            (alpha_x.is_some(), "alpha_x"),
            (tau.is_some(), "tau"),
            (goal_scaling, "goal_scaling"),
        ] {
            if given {
                return Err(to_py_invalid(
                    name,
                    "is for a discrete model; a rhythmic one takes styles, energy, kernels, regressor, alpha_z, beta_z, skip_cycles and phase_origin".into(),
                ));
            }
        }
        let settings = RhythmicSettings {
            styles,
            energy,
            kernels,
            regressor,
            alpha_z,
            beta_z,
            skip_cycles,
            phase_origin,
            width_factor: None,
        };
        let m = RhythmicModel::learn(py, d, &settings)?;
        return Ok(Py::new(py, m)?.into_any());
    }
    for (given, name) in [
        (skip_cycles.is_some(), "skip_cycles"),
        (phase_origin.is_some(), "phase_origin"),
    ] {
        if given {
            return Err(to_py_invalid(
                name,
                "is for a rhythmic model (rhythmic=True)".into(),
            ));
        }
    }
    let settings = LearnSettings {
        styles,
        energy,
        kernels: kernels.unwrap_or(defaults.kernels),
        regressor,
        form: form
            .as_deref()
            .map_or(Ok(defaults.form), form_from_name)
            .py()?,
        alpha_z,
        beta_z,
        alpha_x: alpha_x.unwrap_or(defaults.alpha_x),
        tau,
        goal_scaling,
    };
    let cfg = settings.config_for(d).py()?;
    let (model, _report) = py.detach(|| sdmp_learn::learn(d, &cfg)).py()?;
    Ok(Py::new(py, Model { inner: model })?.into_any())
}
