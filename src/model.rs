//! The learned SDMP ([`Model`]) and its JSON file format.
//!
//! A model holds everything a rollout needs, in the one runtime form of eq (9):
//! kernel weights `w_dji` (flat, row-major `[d][j][i]`) on shared kernels, whatever
//! regressor produced them. It also keeps every singular value of `F_target^all`, every
//! demonstration's style (the rows of S) and each demonstration's start, goal, duration
//! and tau, so that `rollout --demo K` can reproduce demonstration K.
//!
//! The JSON file carries `format_version` ([`FORMAT_VERSION`]); [`Model::load`] rejects
//! other versions and validates every dimension and value (finite numbers, sizes that
//! agree), naming the field that is wrong.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::dmp::{DmpConstants, ForcingScale, Kernels};
use crate::{Error, Result};

/// The model file format this build reads and writes.
pub const FORMAT_VERSION: u32 = 1;

/// Which primitive a model file holds: its `"kind"` field, `"discrete"` (the paper's
/// point-to-point SDMP, [`Model`]; a file without `kind` is one) or `"rhythmic"` (the
/// periodic SDMP, `crate::rhythmic::RhythmicModel`). Each loader refuses the other kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// A discrete (point-to-point) model; the default when `kind` is missing.
    #[default]
    Discrete,
    /// A rhythmic (periodic) model.
    Rhythmic,
}

impl ModelKind {
    /// The kind named by a parsed model file's `"kind"` field (missing: discrete); an
    /// unknown kind is an error naming the field and `path`.
    pub fn of_value(value: &serde_json::Value, path: &Path) -> Result<ModelKind> {
        match value.get("kind") {
            None => Ok(ModelKind::Discrete),
            Some(v) => match v.as_str() {
                Some("discrete") => Ok(ModelKind::Discrete),
                Some("rhythmic") => Ok(ModelKind::Rhythmic),
                _ => Err(Error::parse(
                    path,
                    Some("field \"kind\"".into()),
                    format!("expected \"discrete\" or \"rhythmic\", got {v}"),
                )),
            },
        }
    }

    /// The kind of the model file at `path` (read and parsed as JSON, nothing validated).
    pub fn of_file(path: impl AsRef<Path>) -> Result<ModelKind> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let text = crate::io::json::strip_bom(&text);
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| crate::io::json::syntax_error(path, text, &e))?;
        ModelKind::of_value(&value, path)
    }

    /// The error of a loader given a model of this (the wrong) kind.
    pub fn refusal(self, path: &Path) -> Error {
        let message = match self {
            ModelKind::Rhythmic => "this is a rhythmic model (\"kind\": \"rhythmic\"), and this command takes a discrete one; a rhythmic model is rolled out with `sdmp-sweep rollout --model FILE --style S --period P --cycles N` and its style inferred with `sdmp-sweep style`",
            ModelKind::Discrete => "this is a discrete model (no \"kind\", or \"kind\": \"discrete\"), and this command takes a rhythmic one (`sdmp-sweep learn --rhythmic`)",
        };
        Error::parse(path, Some("field \"kind\"".into()), message)
    }
}

/// The checks every model kind makes of its DoF scales (`d` finite positive values) and
/// its nominal demonstration (an index below `m`): the field and the message of the first
/// that fails.
pub(crate) fn check_scale_and_nominal(
    dof_scale: &[f64],
    d: usize,
    nominal: usize,
    m: usize,
) -> std::result::Result<(), (&'static str, String)> {
    if dof_scale.len() != d || dof_scale.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(("dof_scale", format!("expected {d} finite positive values")));
    }
    if nominal >= m {
        return Err(("nominal", format!("index {nominal} out of range (M = {m})")));
    }
    Ok(())
}

/// The regressor of learning step (iv) that produced a model's weights (see
/// [`crate::learn::regress`]); stored in the model file as `"lwr"`, `"ls"` or `"gpr"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Regressor {
    /// Locally weighted regression.
    Lwr,
    /// Regularised least squares on the normalised kernel features.
    Ls,
    /// Gaussian-process regression projected on the kernel form (default; the paper's choice).
    #[default]
    Gpr,
}

impl std::fmt::Display for Regressor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Regressor::Lwr => "lwr",
            Regressor::Ls => "ls",
            Regressor::Gpr => "gpr",
        })
    }
}

/// What the model remembers of one demonstration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemoInfo {
    /// Name (file stem of the CSV, or the JSON entry's name).
    pub name: String,
    /// First sample, one value per DoF.
    pub y0: Vec<f64>,
    /// Last sample (the goal g), one value per DoF.
    pub goal: Vec<f64>,
    /// Duration `T_m` (last time minus first time), s.
    pub duration: f64,
    /// The demo's own temporal scale `tau_m = tau T_m / T_n`, s.
    pub tau: f64,
    /// Number of samples of the original demonstration.
    pub samples: usize,
    /// Its start velocity (Savitzky-Golay, units/s), one value per DoF; absent (empty) when
    /// the demos start at rest, in paper-form models and files written before it existed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub v0: Vec<f64>,
}

/// Everything needed to reproduce one demonstration (see [`Model::demo_setup`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DemoSetup {
    /// Its style, the demo's row of S (length J).
    pub style: Vec<f64>,
    /// Its start.
    pub y0: Vec<f64>,
    /// Its start velocity, units/s (empty: at rest).
    pub v0: Vec<f64>,
    /// Its goal.
    pub goal: Vec<f64>,
    /// Its tau, s.
    pub tau: f64,
    /// Its duration, s.
    pub duration: f64,
    /// Its sample interval `duration / (samples - 1)`, s.
    pub dt: f64,
}

/// A learned stylistic DMP. Unknown keys in a model file are refused (as for targets).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// File format version, [`FORMAT_VERSION`].
    pub format_version: u32,
    /// DoF names in column order.
    pub dof_names: Vec<String>,
    /// The DMP constants; `constants.tau` is the nominal demonstration's tau.
    pub constants: DmpConstants,
    /// The shared kernels.
    pub kernels: Kernels,
    /// Kernel weights, flat row-major `[d][j][i]`, length D * J * N.
    pub weights: Vec<f64>,
    /// Every singular value of `F_target^all`, non-increasing.
    pub singular_values: Vec<f64>,
    /// The styles of the demonstrations, M rows of S (each of length J).
    pub styles: Vec<Vec<f64>>,
    /// The demonstrations, in learning order.
    pub demos: Vec<DemoInfo>,
    /// The regressor that produced the weights.
    pub regressor: Regressor,
    /// How the forcing term is scaled per DoF (`k_d`).
    pub forcing_scale: ForcingScale,
    /// Per-DoF scale applied to the targets before the SVD (1 when none); used by style inference.
    pub dof_scale: Vec<f64>,
    /// Index of the nominal demonstration (0-based).
    pub nominal: usize,
    /// Number of samples of the aligned (nominal) time grid.
    pub samples: usize,
    /// Sample interval of the nominal grid, s (the default rollout dt).
    pub dt: f64,
    /// The demonstrations' mean start velocity, units/s, one per DoF: the default start
    /// velocity of a situation. Absent (empty) when the demos start at rest, in
    /// paper-form models and in files written before it existed: at rest.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub start_velocity: Vec<f64>,
}

/// A start velocity in a model file: empty, or `d` finite values.
fn check_velocity(v: &[f64], d: usize) -> std::result::Result<(), String> {
    if !v.is_empty() && v.len() != d {
        return Err(format!(
            "expected {d} values (or none: at rest), got {}",
            v.len()
        ));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err("non-finite value".into());
    }
    Ok(())
}

impl Model {
    /// Number of DoFs D.
    pub fn dofs(&self) -> usize {
        self.dof_names.len()
    }

    /// Style dimension J.
    pub fn n_styles(&self) -> usize {
        self.styles.first().map_or(0, |s| s.len())
    }

    /// Number of kernels N.
    pub fn n_kernels(&self) -> usize {
        self.kernels.len()
    }

    /// The default start velocity per DoF ([`Model::start_velocity`], zeros when absent).
    pub fn mean_start_velocity(&self) -> Vec<f64> {
        if self.start_velocity.is_empty() {
            vec![0.0; self.dofs()]
        } else {
            self.start_velocity.clone()
        }
    }

    /// The nominal duration `T_n`, s.
    pub fn nominal_duration(&self) -> f64 {
        self.demos[self.nominal].duration
    }

    /// `out[d*J + j] = x sum_i psi_i(x) w_dji / sum_i psi_i(x)` (eq 9 without s and k_d).
    pub fn basis_forcing(&self, x: f64, out: &mut [f64]) {
        let n = self.n_kernels();
        let mut feat = vec![0.0; n];
        self.basis_forcing_with(x, &mut feat, out);
    }

    /// [`Model::basis_forcing`] with a caller's scratch of `N` features (no allocation:
    /// for per-step use).
    pub fn basis_forcing_with(&self, x: f64, feat: &mut [f64], out: &mut [f64]) {
        self.kernels.features(x, feat);
        self.basis_from_features(feat, out);
    }

    /// Like [`Model::basis_forcing`] with precomputed features `x psi_i / sum psi`.
    pub fn basis_from_features(&self, feat: &[f64], out: &mut [f64]) {
        let n = self.n_kernels();
        for (o, w) in out.iter_mut().zip(self.weights.chunks_exact(n)) {
            *o = w.iter().zip(feat).map(|(a, b)| a * b).sum();
        }
    }

    /// `d/dx` of [`Model::basis_forcing`], `out[d*J + j]`.
    pub fn basis_forcing_dx(&self, x: f64, out: &mut [f64]) {
        let n = self.n_kernels();
        let mut feat = vec![0.0; n];
        self.basis_forcing_dx_with(x, &mut feat, out);
    }

    /// [`Model::basis_forcing_dx`] with a caller's scratch of `N` features.
    pub fn basis_forcing_dx_with(&self, x: f64, feat: &mut [f64], out: &mut [f64]) {
        self.kernels.features_dx(x, feat);
        self.basis_from_features(feat, out);
    }

    /// Start, goal, style, tau and duration of demonstration `k` (0-based).
    pub fn demo_setup(&self, k: usize) -> Result<DemoSetup> {
        let demo = self.demos.get(k).ok_or_else(|| {
            Error::invalid(
                "demo",
                format!(
                    "demonstration {} does not exist (the model has {})",
                    k + 1,
                    self.demos.len()
                ),
            )
        })?;
        Ok(DemoSetup {
            style: self.styles[k].clone(),
            y0: demo.y0.clone(),
            v0: demo.v0.clone(),
            goal: demo.goal.clone(),
            tau: demo.tau,
            duration: demo.duration,
            dt: demo.duration / (self.samples.max(2) - 1) as f64,
        })
    }

    /// Per-DoF forcing factors `k_d` for a start and goal.
    pub fn forcing_factors(&self, y0: &[f64], goal: &[f64]) -> Vec<f64> {
        y0.iter()
            .zip(goal)
            .map(|(a, g)| self.forcing_scale.factor(*a, *g))
            .collect()
    }

    /// Checks every dimension and value; `path` only labels errors.
    pub fn validate(&self, path: &Path) -> Result<()> {
        let bad =
            |field: &str, msg: String| Error::parse(path, Some(format!("field \"{field}\"")), msg);
        if self.format_version != FORMAT_VERSION {
            return Err(bad(
                "format_version",
                format!("unsupported model format version {} (this build reads version {FORMAT_VERSION})", self.format_version),
            ));
        }
        let d = self.dofs();
        if d == 0 {
            return Err(bad("dof_names", "no DoFs".into()));
        }
        self.constants
            .validate()
            .map_err(|e| bad("constants", e.to_string()))?;
        self.kernels
            .validate()
            .map_err(|e| bad("kernels", e.to_string()))?;
        let m = self.styles.len();
        if m == 0 {
            return Err(bad("styles", "no demonstration styles".into()));
        }
        let j = self.n_styles();
        if j == 0 {
            return Err(bad("styles", "style dimension J is 0".into()));
        }
        for (r, row) in self.styles.iter().enumerate() {
            if row.len() != j {
                return Err(bad(
                    &format!("styles[{r}]"),
                    format!("expected {j} values, got {}", row.len()),
                ));
            }
            if row.iter().any(|v| !v.is_finite()) {
                return Err(bad(&format!("styles[{r}]"), "non-finite value".into()));
            }
        }
        let n = self.n_kernels();
        if self.weights.len() != d * j * n {
            return Err(bad(
                "weights",
                format!(
                    "expected D*J*N = {d}*{j}*{n} = {} values, got {}",
                    d * j * n,
                    self.weights.len()
                ),
            ));
        }
        if let Some(i) = self.weights.iter().position(|v| !v.is_finite()) {
            return Err(bad(&format!("weights[{i}]"), "non-finite value".into()));
        }
        if self.singular_values.len() < j
            || self
                .singular_values
                .iter()
                .any(|v| !(v.is_finite() && *v >= 0.0))
        {
            return Err(bad(
                "singular_values",
                format!("expected at least J = {j} finite non-negative values"),
            ));
        }
        if self.demos.len() != m {
            return Err(bad(
                "demos",
                format!(
                    "expected {m} demonstrations (one per style row), got {}",
                    self.demos.len()
                ),
            ));
        }
        for (k, demo) in self.demos.iter().enumerate() {
            if demo.y0.len() != d || demo.goal.len() != d {
                return Err(bad(
                    &format!("demos[{k}]"),
                    format!("y0 and goal need {d} values"),
                ));
            }
            if demo.y0.iter().chain(&demo.goal).any(|v| !v.is_finite())
                || !(demo.duration.is_finite()
                    && demo.duration > 0.0
                    && demo.tau.is_finite()
                    && demo.tau > 0.0)
            {
                return Err(bad(
                    &format!("demos[{k}]"),
                    "y0, goal must be finite; duration and tau finite and > 0".into(),
                ));
            }
            check_velocity(&demo.v0, d).map_err(|m| bad(&format!("demos[{k}].v0"), m))?;
        }
        check_velocity(&self.start_velocity, d).map_err(|m| bad("start_velocity", m))?;
        check_scale_and_nominal(&self.dof_scale, d, self.nominal, m).map_err(|(f, e)| bad(f, e))?;
        if self.samples < 2 {
            return Err(bad("samples", "need at least 2".into()));
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(bad("dt", "must be finite and > 0".into()));
        }
        Ok(())
    }

    /// Reads and validates a model JSON file.
    pub fn load(path: impl AsRef<Path>) -> Result<Model> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Model::from_json(&text, path)
    }

    /// Parses and validates model JSON text; `path` labels errors.
    pub fn from_json(text: &str, path: &Path) -> Result<Model> {
        // Check the version first so an old/new file gets a version message, not a field error.
        let text = crate::io::json::strip_bom(text);
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| crate::io::json::syntax_error(path, text, &e))?;
        match value.get("format_version").and_then(|v| v.as_u64()) {
            Some(v) if v == FORMAT_VERSION as u64 => {}
            Some(v) => {
                return Err(Error::parse(
                    path,
                    Some("field \"format_version\"".into()),
                    format!("unsupported model format version {v} (this build reads version {FORMAT_VERSION})"),
                ))
            }
            None => {
                return Err(Error::parse(path, Some("field \"format_version\"".into()), "missing or not an integer; is this an sdmp model file?"))
            }
        }
        let mut value = value;
        if ModelKind::of_value(&value, path)? == ModelKind::Rhythmic {
            return Err(ModelKind::Rhythmic.refusal(path));
        }
        if let Some(map) = value.as_object_mut() {
            // `"kind": "discrete"` is the default, written out or not
            map.remove("kind");
        }
        let model: Model =
            serde_json::from_value(value).map_err(|e| Error::parse(path, None, e.to_string()))?;
        model.validate(path)?;
        Ok(model)
    }

    /// The same model with its DoFs reordered: DoF `i` of the result is DoF `order[i]` of
    /// `self` (e.g. [`crate::arm::Arm::joint_order`], to drive an arm whose joints come in
    /// another order). The styles do not change: permuting the columns of `F_target^all`
    /// leaves `U` and `Σ` as they are and permutes the rows of the basis (the weights).
    pub fn with_dof_order(&self, order: &[usize]) -> Result<Model> {
        let d = self.dofs();
        let mut seen = vec![false; d];
        if order.len() != d
            || order
                .iter()
                .any(|&i| i >= d || std::mem::replace(&mut seen[i], true))
        {
            return Err(Error::invalid(
                "DoF order",
                format!("{order:?} is not a permutation of 0..{d}"),
            ));
        }
        // Every field listed, so that a new per-DoF field cannot be forgotten here.
        let Model {
            format_version,
            dof_names,
            constants,
            kernels,
            weights,
            singular_values,
            styles,
            demos,
            regressor,
            forcing_scale,
            dof_scale,
            nominal,
            samples,
            dt,
            start_velocity,
        } = self.clone();
        let pick = |v: &[f64]| order.iter().map(|&i| v[i]).collect::<Vec<f64>>();
        let block = weights.len() / d.max(1);
        Ok(Model {
            format_version,
            dof_names: order.iter().map(|&i| dof_names[i].clone()).collect(),
            constants,
            kernels,
            weights: order
                .iter()
                .flat_map(|&i| weights[i * block..(i + 1) * block].iter().copied())
                .collect(),
            singular_values,
            styles,
            demos: demos
                .into_iter()
                .map(|mut m| {
                    m.y0 = pick(&m.y0);
                    m.goal = pick(&m.goal);
                    if m.v0.len() == d {
                        m.v0 = pick(&m.v0);
                    }
                    m
                })
                .collect(),
            regressor,
            forcing_scale,
            dof_scale: if dof_scale.len() == d {
                pick(&dof_scale)
            } else {
                dof_scale
            },
            nominal,
            samples,
            dt,
            start_velocity: if start_velocity.len() == d {
                pick(&start_velocity)
            } else {
                start_velocity
            },
        })
    }

    /// Writes the model as pretty JSON.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::invalid("model", e.to_string()))?;
        crate::io::atomic::write_bytes(path, format!("{text}\n").as_bytes())
    }
}
