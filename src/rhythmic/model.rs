//! The learned rhythmic SDMP ([`RhythmicModel`]) and its JSON file format.
//!
//! The file is a model file with `"kind": "rhythmic"` (the discrete [`crate::model::Model`]
//! refuses it, and [`RhythmicModel::load`] refuses a discrete one). It holds the kernel
//! weights `w_dji` (flat `[d][j][i]`) on the periodic kernels, every singular value, each
//! demonstration's style, period, phase and cycle centre, the anchor `g` and the nominal
//! demonstration's period.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::PeriodicKernels;
use crate::model::{check_scale_and_nominal, ModelKind, Regressor, FORMAT_VERSION};
use crate::{Error, Result};

/// Where phase 0 is (learning step (i)).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseOrigin {
    /// The nominal demonstration's cycle: phase 0 where the fundamental of its DoF of
    /// largest fundamental amplitude peaks; every other demonstration (and a new motion)
    /// is shifted to the largest cross-correlation with the nominal's cycle (default).
    #[default]
    Correlation,
    /// A landmark: phase 0 at the maximum (or minimum) of one DoF's cycle, in every demo.
    Landmark {
        /// The DoF's name.
        dof: String,
        /// `true`: its maximum; `false`: its minimum.
        max: bool,
    },
}

/// What the model remembers of one periodic demonstration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RhythmicDemo {
    /// Name (file stem of the CSV).
    pub name: String,
    /// Its period, s.
    pub period: f64,
    /// Its phase at its first sample, rad in [0, 2 pi).
    pub phase: f64,
    /// Time from its first sample to its first steady cycle, s.
    pub skipped: f64,
    /// Whole steady cycles used.
    pub cycles: usize,
    /// Its cycle centre: each DoF's mean over the steady cycles.
    pub centre: Vec<f64>,
    /// Each DoF's range (max - min) over the steady cycles.
    pub range: Vec<f64>,
    /// Its (median) sample interval, s.
    pub dt: f64,
}

/// A learned rhythmic stylistic DMP (see [`super`] for the equations).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RhythmicModel {
    /// File format version, [`FORMAT_VERSION`].
    pub format_version: u32,
    /// Always [`ModelKind::Rhythmic`].
    pub kind: ModelKind,
    /// DoF names in column order.
    pub dof_names: Vec<String>,
    /// `alpha_z` of the transformation system (dimensionless).
    pub alpha_z: f64,
    /// `beta_z` (dimensionless).
    pub beta_z: f64,
    /// The nominal demonstration's period, s (the default rollout period).
    pub period: f64,
    /// The anchor `g` per DoF: the mean of the demonstrations' cycle centres.
    pub anchor: Vec<f64>,
    /// The periodic kernels.
    pub kernels: PeriodicKernels,
    /// Kernel weights, flat row-major `[d][j][i]`, length D * J * N.
    pub weights: Vec<f64>,
    /// Every singular value of `F_target^all`, non-increasing.
    pub singular_values: Vec<f64>,
    /// The demonstrations' styles, M rows of length J.
    pub styles: Vec<Vec<f64>>,
    /// The demonstrations, in learning order.
    pub demos: Vec<RhythmicDemo>,
    /// The regressor that produced the weights.
    pub regressor: Regressor,
    /// Per-DoF scale applied to the targets before the SVD (1 when none).
    pub dof_scale: Vec<f64>,
    /// Index of the nominal demonstration (0-based).
    pub nominal: usize,
    /// Points of the phase grid the targets were folded onto, C.
    pub samples: usize,
    /// Where phase 0 is.
    pub phase_origin: PhaseOrigin,
}

impl RhythmicModel {
    /// D.
    pub fn dofs(&self) -> usize {
        self.dof_names.len()
    }

    /// J.
    pub fn n_styles(&self) -> usize {
        self.styles.first().map_or(0, |s| s.len())
    }

    /// N.
    pub fn n_kernels(&self) -> usize {
        self.kernels.len()
    }

    /// The nominal demonstration's style.
    pub fn nominal_style(&self) -> &[f64] {
        &self.styles[self.nominal]
    }

    /// `out[d*J + j] = sum_i n_i(phi) w_dji` with a caller's scratch `feat` of N values.
    pub fn basis_with(&self, phi: f64, feat: &mut [f64], out: &mut [f64]) {
        self.kernels.normalized(phi, feat);
        let n = self.n_kernels();
        for (o, w) in out.iter_mut().zip(self.weights.chunks_exact(n)) {
            *o = w.iter().zip(feat.iter()).map(|(a, b)| a * b).sum();
        }
    }

    /// The forcing `f_d(phi; s) = sum_j s_j B_dj(phi)` (summed in j order) into `f` (D).
    pub fn forcing(
        &self,
        phi: f64,
        style: &[f64],
        feat: &mut [f64],
        basis: &mut [f64],
        f: &mut [f64],
    ) {
        self.basis_with(phi, feat, basis);
        let jn = self.n_styles();
        for (d, fd) in f.iter_mut().enumerate() {
            let row = &basis[d * jn..(d + 1) * jn];
            let mut acc = style[0] * row[0];
            for j in 1..jn {
                acc += style[j] * row[j];
            }
            *fd = acc;
        }
    }

    /// Checks every dimension and value; `path` only labels errors.
    pub fn validate(&self, path: &Path) -> Result<()> {
        let bad =
            |field: &str, msg: String| Error::parse(path, Some(format!("field \"{field}\"")), msg);
        if self.format_version != FORMAT_VERSION {
            return Err(bad(
                "format_version",
                format!(
                    "unsupported version {} (this build reads {FORMAT_VERSION})",
                    self.format_version
                ),
            ));
        }
        if self.kind != ModelKind::Rhythmic {
            return Err(ModelKind::Discrete.refusal(path));
        }
        let d = self.dofs();
        if d == 0 {
            return Err(bad("dof_names", "no DoFs".into()));
        }
        for (name, v) in [
            ("alpha_z", self.alpha_z),
            ("beta_z", self.beta_z),
            ("period", self.period),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(name, format!("must be finite and > 0, got {v}")));
            }
        }
        self.kernels
            .validate()
            .map_err(|e| bad("kernels", e.to_string()))?;
        let finite_d = |v: &[f64]| v.len() == d && v.iter().all(|x| x.is_finite());
        if !finite_d(&self.anchor) {
            return Err(bad("anchor", format!("expected {d} finite values")));
        }
        let (m, j, n) = (self.styles.len(), self.n_styles(), self.n_kernels());
        if m == 0 || j == 0 {
            return Err(bad(
                "styles",
                "no styles (need M >= 1 rows of J >= 1)".into(),
            ));
        }
        if let Some(r) = self
            .styles
            .iter()
            .position(|row| row.len() != j || row.iter().any(|v| !v.is_finite()))
        {
            return Err(bad(
                &format!("styles[{r}]"),
                format!("expected {j} finite values"),
            ));
        }
        if self.weights.len() != d * j * n || self.weights.iter().any(|v| !v.is_finite()) {
            return Err(bad(
                "weights",
                format!(
                    "expected D*J*N = {} finite values, got {}",
                    d * j * n,
                    self.weights.len()
                ),
            ));
        }
        if self.singular_values.len() < j
            || self
                .singular_values
                .iter()
                .any(|v| !(v.is_finite() && *v >= 0.0))
        {
            return Err(bad(
                "singular_values",
                format!("expected at least J = {j} finite values >= 0"),
            ));
        }
        if self.demos.len() != m {
            return Err(bad(
                "demos",
                format!("expected {m} (one per style row), got {}", self.demos.len()),
            ));
        }
        for (k, demo) in self.demos.iter().enumerate() {
            let ok = finite_d(&demo.centre)
                && finite_d(&demo.range)
                && demo.period.is_finite()
                && demo.period > 0.0
                && demo.dt.is_finite()
                && demo.dt > 0.0
                && demo.phase.is_finite()
                && demo.skipped.is_finite();
            if !ok {
                return Err(bad(
                    &format!("demos[{k}]"),
                    format!("needs {d} finite centre and range values, a period and dt > 0, a finite phase"),
                ));
            }
        }
        check_scale_and_nominal(&self.dof_scale, d, self.nominal, m).map_err(|(f, e)| bad(f, e))?;
        if self.samples < 4 {
            return Err(bad("samples", "need at least 4 phase points".into()));
        }
        if let PhaseOrigin::Landmark { dof, .. } = &self.phase_origin {
            if !self.dof_names.contains(dof) {
                return Err(bad(
                    "phase_origin",
                    format!("DoF \"{dof}\" is not one of the model's"),
                ));
            }
        }
        Ok(())
    }

    /// Reads and validates a rhythmic model file (a discrete one is refused by name).
    pub fn load(path: impl AsRef<Path>) -> Result<RhythmicModel> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        RhythmicModel::from_json(&text, path)
    }

    /// Parses and validates rhythmic model JSON; `path` labels errors.
    pub fn from_json(text: &str, path: &Path) -> Result<RhythmicModel> {
        let text = crate::io::json::strip_bom(text);
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| crate::io::json::syntax_error(path, text, &e))?;
        if ModelKind::of_value(&value, path)? != ModelKind::Rhythmic {
            return Err(ModelKind::Discrete.refusal(path));
        }
        let model: RhythmicModel =
            serde_json::from_value(value).map_err(|e| Error::parse(path, None, e.to_string()))?;
        model.validate(path)?;
        Ok(model)
    }

    /// Writes the model as pretty JSON.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::invalid("model", e.to_string()))?;
        crate::io::atomic::write_bytes(path.as_ref(), format!("{text}\n").as_bytes())
    }
}
