//! `sdmp.StyleMap`: the style map of `sdmp-sweep map` (ball position -> most natural
//! hitting style), built offline and answered in about a millisecond ([`sdmp::map`]).
//!
//! The files are the CLI's: a map saved here is read by `sdmp-sweep --map`, and a map
//! built by `sdmp-sweep map` loads here. A query returns `result.json`'s content as a
//! dict, like [`crate::sweep::sweep`], with stage `"map"` (or `"map-local"`, or the full
//! sweep's stages after a fallback).

use std::path::PathBuf;

use pyo3::prelude::*;

use sdmp::answer;
use sdmp::map::{self, ArmSource, BallBox, BuildInput, BuildSpec, InterpolantKind};
use sdmp::sweep::situation::{Situation, SituationSpec};
use sdmp::sweep::SweepResult;
use sdmp::{engine, io, Error, Result};

use crate::arm::Arm;
use crate::model::{vec1, Model};
use crate::sweep::{backend_choice, entries, to_py, Collect};
use crate::IntoPy;

/// A style map: balls through a box, each with its most natural hitting style (or no
/// hit), and an interpolant between them. `StyleMap.build(...)` or `StyleMap.load(path)`.
#[pyclass(module = "sdmp", frozen)]
pub struct StyleMap {
    inner: map::StyleMap,
    /// Where it came from, for `result.json`'s `model` label.
    label: String,
}

#[pymethods]
impl StyleMap {
    /// Reads and validates a map file (written by `sdmp-sweep map` or `save`).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<StyleMap> {
        let inner = map::StyleMap::load(&path).py()?;
        Ok(StyleMap {
            inner,
            label: format!("the model of the map {}", path.display()),
        })
    }

    /// Builds a map as `sdmp-sweep map --model M --arm URDF --box ...`: `points` balls of
    /// a scrambled Sobol set through `box` (`[xmin, ymin, zmin, xmax, ymax, zmax]`, m),
    /// each swept with `samples` cover samples and `rounds` refine rounds (the CLI's
    /// defaults when None), all cores, without the GIL. `interpolant`: `"knn"` or
    /// `"rbf"`; `start`, `goal`, `duration`, `tau` set the situation like the CLI's flags.
    #[staticmethod]
    #[pyo3(signature = (model, arm, r#box, points=256, seed=1, radius=None, samples=None,
        rounds=None, interpolant="knn", start=None, goal=None, duration=None, tau=None))]
    #[allow(clippy::too_many_arguments)]
    fn build(
        py: Python<'_>,
        model: &Model,
        arm: &Arm,
        r#box: Vec<f64>,
        points: u32,
        seed: u64,
        radius: Option<f64>,
        samples: Option<usize>,
        rounds: Option<usize>,
        interpolant: &str,
        start: Option<&Bound<'_, PyAny>>,
        goal: Option<&Bound<'_, PyAny>>,
        duration: Option<f64>,
        tau: Option<f64>,
    ) -> PyResult<StyleMap> {
        let ball_box = ball_box(&r#box).py()?;
        let interpolant = match interpolant.to_ascii_lowercase().as_str() {
            "knn" => InterpolantKind::Knn,
            "rbf" => InterpolantKind::Rbf,
            other => {
                return Err(Error::invalid(
                    "--interpolant",
                    format!("`{other}` is not one of knn, rbf"),
                ))
                .py()
            }
        };
        let flags = SituationSpec {
            start: vec1(start, "start")?,
            goal: vec1(goal, "goal")?,
            duration,
            tau,
            duration_range: None,
            start_velocity: None,
        };
        let (m, a) = (&model.inner, &arm.inner);
        let situation = Situation::default_for(m)
            .and_then(|s| s.resolve(None, &flags))
            .py()?;
        let input = BuildInput {
            model: m,
            arm: a,
            arm_source: ArmSource {
                urdf: arm.urdf.clone(),
                base: a.base_link().to_string(),
                tip: a.tip_link().to_string(),
                label: arm.label.clone(),
            },
            situation,
            spec: BuildSpec {
                ball_box,
                points,
                seed,
                radius: radius.unwrap_or(map::build::DEFAULT_MAP_RADIUS),
                samples: samples.unwrap_or(map::build::DEFAULT_MAP_SAMPLES),
                rounds: rounds.unwrap_or(map::build::DEFAULT_MAP_ROUNDS),
                grow: None,
            },
            interpolant,
            shard: None,
        };
        let inner = py
            .detach(|| {
                let file = map::build(&input, &|_, _| {})?;
                map::StyleMap::from_file(file, std::path::Path::new("<built in Python>"))
            })
            .py()?;
        Ok(StyleMap {
            inner,
            label: "the model of a map built in Python".into(),
        })
    }

    /// Writes the map file (the format `sdmp-sweep --map` reads; atomically).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.inner.file().save(&path).py()
    }

    /// Balls in the map.
    #[getter]
    fn n_balls(&self) -> usize {
        self.inner.file().balls.len()
    }

    /// Balls with a hit.
    #[getter]
    fn n_hits(&self) -> usize {
        self.inner
            .file()
            .balls
            .iter()
            .filter(|b| b.style.is_some())
            .count()
    }

    /// The model the map was built with (embedded in the file).
    #[getter]
    fn model(&self) -> Model {
        Model {
            inner: self.inner.model().clone(),
        }
    }

    /// Answers `target` (a ball dict such as `{"ball": {"position": [x, y, z], "radius":
    /// r}}`, a list of them, or a target file) as `sdmp-sweep --target T --map M`: the
    /// interpolant's warm start, the most natural hit on the exact affine form of the
    /// query's own situation, the f64 confirmation; when that does not meet the target
    /// and `fallback` is true, the local search and then the full sweep on `backend`.
    /// Returns `result.json`'s content as a dict (a list for several targets).
    #[pyo3(signature = (target, start=None, goal=None, duration=None, tau=None,
        fallback=true, backend="auto"))]
    #[allow(clippy::too_many_arguments)]
    fn query<'py>(
        &self,
        py: Python<'py>,
        target: &Bound<'py, PyAny>,
        start: Option<&Bound<'py, PyAny>>,
        goal: Option<&Bound<'py, PyAny>>,
        duration: Option<f64>,
        tau: Option<f64>,
        fallback: bool,
        backend: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (entries, source) = entries(py, target)?;
        let choice = backend_choice(backend).py()?;
        let flags = SituationSpec {
            start: vec1(start, "start")?,
            goal: vec1(goal, "goal")?,
            duration,
            tau,
            duration_range: None,
            start_velocity: None,
        };
        let (results, note) = py
            .detach(|| self.answer(entries, &source, &flags, fallback, choice))
            .py()?;
        to_py(py, &results, note.as_deref())
    }

    fn __repr__(&self) -> String {
        format!(
            "StyleMap({} balls, {} hit, arm {})",
            self.n_balls(),
            self.n_hits(),
            self.inner.file().arm.label
        )
    }
}

impl StyleMap {
    /// Every target through the answering layer, as the CLI's `--map` (without the
    /// GIL): the results in target order and the backend note of a fallback's `auto`.
    fn answer(
        &self,
        entries: Vec<io::target::Entry>,
        source: &str,
        flags: &SituationSpec,
        fallback: bool,
        choice: engine::BackendChoice,
    ) -> Result<(Vec<SweepResult>, Option<String>)> {
        let m = &self.inner;
        let entries = answer::situated(entries, source);
        let src = answer::Source::new(m.model().clone(), m.arm(), self.label.clone(), None)?;
        let question = answer::Question {
            entries: &entries,
            flags,
            map: Some(m),
            sources: answer::Sources::one(src),
            arm: (m.arm().clone(), m.file().arm.label.clone()),
            arm_inputs: Default::default(),
        };
        let options = answer::Options {
            backend: choice,
            no_fallback: !fallback,
            ..answer::Options::default()
        };
        let (mut answerer, _) = answer::Answerer::new(question, options)?;
        let mut out = Collect::default();
        answerer.run(&vec![false; entries.len()], &mut out)?;
        Ok((out.0, answerer.fallback_note()))
    }
}

/// `[xmin, ymin, zmin, xmax, ymax, zmax]` as a box (finite, min < max).
fn ball_box(v: &[f64]) -> Result<BallBox> {
    if v.len() != 6 {
        return Err(Error::Dimension {
            what: "box (xmin, ymin, zmin, xmax, ymax, zmax)".into(),
            expected: 6,
            got: v.len(),
        });
    }
    if v.iter().any(|x| !x.is_finite()) || (0..3).any(|i| v[i] >= v[i + 3]) {
        return Err(Error::invalid(
            "box",
            format!("needs finite corners with min < max on every axis, got {v:?}"),
        ));
    }
    Ok(BallBox {
        min: [v[0], v[1], v[2]],
        max: [v[3], v[4], v[5]],
    })
}
