//! The style map's file format: versioned JSON ([`MAP_FORMAT_VERSION`]), validated on
//! read the way the model is ([`crate::model::Model::from_json`]).
//!
//! ```json
//! {
//!   "format_version": 2,
//!   "kind": "sdmp-style-map",
//!   "model": { ...the learned model, its own format... },
//!   "arm": {"urdf": "<robot ...>", "base": "base_link", "tip": "racket", "label": "examples/arm4.urdf"},
//!   "situation": {"start": [..D], "goal": [..D], "duration": 0.74, "tau": 0.59, "dt": 0.0025},
//!   "build": {"box": {"min": [x, y, z], "max": [x, y, z]}, "points": 256, "seed": 1,
//!             "radius": 0.01, "samples": 4096, "rounds": 1,
//!             "grow": {"distance": 0.04, "spacing": 0.029}},
//!   "interpolant": "knn",
//!   "shard": {"index": 0, "count": 3},
//!   "balls": [{"index": 0, "position": [x, y, z], "style": [..J], "naturalness": 0.8}, ...],
//!   "grown": [{"cell": [i, j, k], "position": [x, y, z], "style": [..J], "naturalness": 1.1}, ...]
//! }
//! ```
//!
//! * Unknown keys anywhere are errors (`deny_unknown_fields`); the version is checked
//!   first, so a file of another version gets a version message.
//! * Every number must be finite; `start`/`goal` have one entry per model DoF, every
//!   `style` one per style dimension; `box.min < box.max`; `radius > 0`; ball indices
//!   are distinct, below `points`, and belong to the shard (`index % count == shard`).
//! * `style: null` (with `naturalness: null`) records "no hit": the full sweep found no
//!   style that meets that ball.
//! * `situation.duration / situation.dt <= MAX_STEPS`; `1 <= build.points <= MAX_POINTS`.
//! * The model is validated by the model reader, the arm is rebuilt from its URDF text.
//!   `situation` is in the model's own DoF order.
//! * `shard` is absent in a whole map; a part written with `--shard K/N` carries it, and
//!   [`super::shard::merge`] joins the parts.
//! * `build.grow` (optional) asks for growth past the box ([`super::grow`]); `grown` holds
//!   the grown hits (only hits), ordered by ring then cell, each in the grown region, at
//!   its cell's centre (to 1e-9 m), and next to a hit of the ring inside it
//!   ([`super::lattice::check_grown`]). A shard part holds no `grown` (the merge grows); a
//!   map without `build.grow` holds none either.
//! * **Versions**: 2 added `build.grow` and `grown`; version 1 files (neither key) are
//!   read as maps without growth and written back as version 2.

use std::path::Path;

use super::lattice;
use crate::model::Model;
use crate::{Error, Result};

pub use super::lattice::{BallBox, GrowSpec};

/// Map file format version (written; [`MAP_FORMAT_VERSIONS_READ`] are read).
pub const MAP_FORMAT_VERSION: u32 = 2;
/// The versions this build reads (1: before growth, [`super::grow`]).
pub const MAP_FORMAT_VERSIONS_READ: [u32; 2] = [1, 2];
/// Most steps (`duration / dt`) of a map's situation (a bound on the memory of its
/// affine form).
pub const MAX_STEPS: usize = 100_000;
/// Most balls of a map's box (`build.points`, `sdmp-sweep map --points`): 2^20, so the
/// answers stay under about 100 MB and a build under about a day on 16 cores.
pub const MAX_POINTS: u32 = 1 << 20;
/// The `kind` key's value.
pub const MAP_KIND: &str = "sdmp-style-map";

/// The arm a map was built for, as URDF text and the chain's end links.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSource {
    /// The URDF document.
    pub urdf: String,
    /// Base link of the chain.
    pub base: String,
    /// Tip link of the chain.
    pub tip: String,
    /// A label for people (the file it came from).
    pub label: String,
}

/// The situation a map was built in (model DoF order).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapSituation {
    /// Start posture, rad.
    pub start: Vec<f64>,
    /// Goal posture, rad.
    pub goal: Vec<f64>,
    /// Duration, s.
    pub duration: f64,
    /// Temporal scale, s.
    pub tau: f64,
    /// Step, s.
    pub dt: f64,
}

/// How a map was built.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BuildSpec {
    /// The box the balls fill.
    #[serde(rename = "box")]
    pub ball_box: BallBox,
    /// Balls in the whole map (indices `0..points` of the scrambled Sobol sequence).
    pub points: u32,
    /// Seed of the Sobol scrambling of the ball positions and of every ball's sweep.
    pub seed: u64,
    /// Radius of every map ball, m.
    pub radius: f64,
    /// Cover samples of every ball's sweep.
    pub samples: usize,
    /// Refine rounds of every ball's sweep.
    pub rounds: usize,
    /// Growth past the box where it hits (absent: none; [`super::grow`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grow: Option<GrowSpec>,
}

/// A ball grown past the box: its lattice cell, centre and most natural hitting style
/// (grown balls are hits only).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrownBall {
    /// Cell of the growth lattice ([`super::lattice::Lattice`]).
    pub cell: [i32; 3],
    /// Centre, m (the cell's).
    pub position: [f64; 3],
    /// The most natural style that meets it.
    pub style: Vec<f64>,
    /// That style's naturalness.
    pub naturalness: f64,
}

/// Which interpolant a map answers with ([`super::interp`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InterpolantKind {
    /// Inverse-distance weighted mean of the k nearest hit balls' styles.
    #[default]
    Knn,
    /// Polyharmonic (linear) radial basis functions with an affine tail.
    Rbf,
}

/// Which part of a sharded build a file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    /// `K`, `0 <= K < N`.
    pub index: u32,
    /// `N`.
    pub count: u32,
}

impl Shard {
    /// Parses `K/N` (`0 <= K < N`).
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = || {
            Error::invalid(
                "--shard",
                format!("`{text}`: expected K/N with 0 <= K < N, e.g. 0/4"),
            )
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let index: u32 = k.trim().parse().map_err(|_| bad())?;
        let count: u32 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether ball `i` belongs to this shard (round-robin: `i % N == K`).
    pub fn owns(&self, i: u32) -> bool {
        i % self.count == self.index
    }
}

/// One swept ball: its position and its most natural hitting style, or "no hit".
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapBall {
    /// Index in the Sobol sequence.
    pub index: u32,
    /// Centre, m.
    pub position: [f64; 3],
    /// The most natural style that meets it (`None`: no hit).
    pub style: Option<Vec<f64>>,
    /// That style's naturalness (`None`: no hit).
    pub naturalness: Option<f64>,
}

/// The map file's content (see the module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapFile {
    /// [`MAP_FORMAT_VERSION`].
    pub format_version: u32,
    /// [`MAP_KIND`].
    pub kind: String,
    /// The model the map was built with (user DoF order).
    pub model: Model,
    /// The arm.
    pub arm: ArmSource,
    /// The situation of every map ball.
    pub situation: MapSituation,
    /// Build settings.
    pub build: BuildSpec,
    /// The interpolant queries use.
    pub interpolant: InterpolantKind,
    /// Which part of a sharded build (absent: the whole map).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// The balls, by increasing index.
    pub balls: Vec<MapBall>,
    /// The hits grown past the box (empty: none grown; [`super::grow`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub grown: Vec<GrownBall>,
}

fn finite(path: &Path, field: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(Error::parse(
            path,
            Some(format!("field \"{field}\"")),
            format!("entry {i} is not a finite number"),
        )),
        None => Ok(()),
    }
}

fn len(path: &Path, field: &str, v: &[f64], want: usize) -> Result<()> {
    if v.len() != want {
        return Err(Error::parse(
            path,
            Some(format!("field \"{field}\"")),
            format!("expected {want} numbers, got {}", v.len()),
        ));
    }
    finite(path, field, v)
}

impl MapFile {
    /// Reads and validates a map file.
    pub fn load(path: impl AsRef<Path>) -> Result<MapFile> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        MapFile::from_json(&text, path)
    }

    /// Parses and validates map JSON text; `path` labels errors.
    pub fn from_json(text: &str, path: &Path) -> Result<MapFile> {
        let text = crate::io::json::strip_bom(text);
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| crate::io::json::syntax_error(path, text, &e))?;
        if value.get("kind").and_then(|v| v.as_str()) != Some(MAP_KIND) {
            return Err(Error::parse(
                path,
                Some("field \"kind\"".into()),
                format!("missing or not \"{MAP_KIND}\"; is this an sdmp style map?"),
            ));
        }
        let version = match value.get("format_version").and_then(|v| v.as_u64()) {
            Some(v) if MAP_FORMAT_VERSIONS_READ.iter().any(|&r| r as u64 == v) => v,
            Some(v) => {
                return Err(Error::parse(
                    path,
                    Some("field \"format_version\"".into()),
                    format!("unsupported map format version {v} (this build reads versions {MAP_FORMAT_VERSIONS_READ:?})"),
                ))
            }
            None => {
                return Err(Error::parse(
                    path,
                    Some("field \"format_version\"".into()),
                    "missing or not an integer",
                ))
            }
        };
        if version == 1 {
            let grow = value.get("build").and_then(|b| b.get("grow")).is_some();
            if grow || value.get("grown").is_some() {
                return Err(Error::parse(
                    path,
                    Some(
                        if grow {
                            "field \"build.grow\""
                        } else {
                            "field \"grown\""
                        }
                        .into(),
                    ),
                    "not in format version 1 (growth came with version 2)",
                ));
            }
        }
        // The embedded model goes through the model reader (its version, its checks).
        let model_text = value
            .get("model")
            .map(|m| m.to_string())
            .ok_or_else(|| Error::parse(path, Some("field \"model\"".into()), "missing"))?;
        let model = Model::from_json(&model_text, &path.join("model"))?;
        let mut file: MapFile =
            serde_json::from_value(value).map_err(|e| Error::parse(path, None, e.to_string()))?;
        file.model = model;
        file.format_version = MAP_FORMAT_VERSION;
        file.validate(path)?;
        Ok(file)
    }

    /// Checks everything the module docs list except the model (checked by its reader).
    pub fn validate(&self, path: &Path) -> Result<()> {
        let (d, j) = (self.model.dofs(), self.model.n_styles());
        let s = &self.situation;
        len(path, "situation.start", &s.start, d)?;
        len(path, "situation.goal", &s.goal, d)?;
        for (f, v) in [
            ("situation.duration", s.duration),
            ("situation.tau", s.tau),
            ("situation.dt", s.dt),
            ("build.radius", self.build.radius),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::parse(
                    path,
                    Some(format!("field \"{f}\"")),
                    format!("must be a finite number > 0, got {v}"),
                ));
            }
        }
        if s.duration / s.dt > MAX_STEPS as f64 {
            return Err(Error::parse(
                path,
                Some("field \"situation.duration\"".into()),
                format!(
                    "{} s at dt {} s is more than {MAX_STEPS} steps",
                    s.duration, s.dt
                ),
            ));
        }
        self.build
            .ball_box
            .validate("box")
            .map_err(|e| Error::parse(path, Some("field \"build.box\"".into()), e.to_string()))?;
        if self.build.points == 0 || self.build.points > MAX_POINTS {
            return Err(Error::parse(
                path,
                Some("field \"build.points\"".into()),
                format!(
                    "must be in 1..={MAX_POINTS} (2^20), got {}",
                    self.build.points
                ),
            ));
        }
        if let Some(sh) = self.shard {
            if sh.count == 0 || sh.index >= sh.count {
                return Err(Error::parse(
                    path,
                    Some("field \"shard\"".into()),
                    format!("expected 0 <= index < count, got {}/{}", sh.index, sh.count),
                ));
            }
        }
        let mut prev: Option<u32> = None;
        for (i, b) in self.balls.iter().enumerate() {
            let field = format!("balls[{i}]");
            if b.index >= self.build.points || prev.is_some_and(|p| b.index <= p) {
                return Err(Error::parse(
                    path,
                    Some(format!("field \"{field}.index\"")),
                    format!(
                        "{} (indices must increase and stay below build.points = {})",
                        b.index, self.build.points
                    ),
                ));
            }
            if let Some(sh) = self.shard {
                if !sh.owns(b.index) {
                    return Err(Error::parse(
                        path,
                        Some(format!("field \"{field}.index\"")),
                        format!("ball {} is not in shard {}/{}", b.index, sh.index, sh.count),
                    ));
                }
            }
            prev = Some(b.index);
            finite(path, &format!("{field}.position"), &b.position)?;
            match (&b.style, b.naturalness) {
                (Some(st), Some(n)) => {
                    len(path, &format!("{field}.style"), st, j)?;
                    finite(path, &format!("{field}.naturalness"), &[n])?;
                }
                (None, None) => {}
                _ => {
                    return Err(Error::parse(
                        path,
                        Some(format!("field \"{field}\"")),
                        "style and naturalness are both numbers (a hit) or both null (no hit)",
                    ))
                }
            }
        }
        self.validate_grown(path)
    }

    fn validate_grown(&self, path: &Path) -> Result<()> {
        let b = &self.build.ball_box;
        let Some(g) = &self.build.grow else {
            if self.grown.is_empty() {
                return Ok(());
            }
            return Err(Error::parse(
                path,
                Some("field \"grown\"".into()),
                "grown balls in a map built without build.grow",
            ));
        };
        lattice::check_spec(b, g, "grow")
            .map_err(|e| Error::parse(path, Some("field \"build.grow\"".into()), e.to_string()))?;
        if self.shard.is_some() && !self.grown.is_empty() {
            return Err(Error::parse(
                path,
                Some("field \"grown\"".into()),
                "a shard part holds no grown balls (map merge grows the merged map)",
            ));
        }
        let j = self.model.n_styles();
        for (i, gb) in self.grown.iter().enumerate() {
            let field = format!("grown[{i}]");
            finite(path, &format!("{field}.position"), &gb.position)?;
            len(path, &format!("{field}.style"), &gb.style, j)?;
            finite(path, &format!("{field}.naturalness"), &[gb.naturalness])?;
        }
        let box_hits = self
            .balls
            .iter()
            .filter(|b| b.style.is_some())
            .map(|b| b.position);
        let grown = self.grown.iter().map(|g| (g.cell, g.position));
        lattice::check_grown(b, g, box_hits, grown)
            .map_err(|(i, m)| Error::parse(path, Some(format!("field \"grown[{i}]\"")), m))
    }

    /// Every hit, box balls first (by index) then grown balls: position and style.
    pub fn hits(&self) -> impl Iterator<Item = ([f64; 3], &[f64])> + '_ {
        let boxed = self
            .balls
            .iter()
            .filter_map(|b| b.style.as_deref().map(|s| (b.position, s)));
        boxed.chain(self.grown.iter().map(|g| (g.position, g.style.as_slice())))
    }

    /// Writes the map as JSON (compact: maps hold thousands of balls), atomically.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let text = self.to_json()?;
        crate::io::atomic::write_bytes(path.as_ref(), format!("{text}\n").as_bytes())
    }

    /// The map as JSON text.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string(self).map_err(|e| Error::invalid("map", e.to_string()))
    }
}
