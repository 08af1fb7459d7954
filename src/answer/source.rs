//! Where a search's model and arm come from: a built-in demonstration set
//! (`examples/demos/swing` for balls, `examples/demos/reach` for obstacles), a folder or
//! JSON file of demonstrations, a model file, or a style map, each learned (where it is
//! learned) with the default settings ([`LearnConfig::default`]) once; and the check that
//! a `--model`/`--arm` given beside a map is the map's own.
//!
//! A model drives the arm through [`Fitted`]: its DoFs permuted into the arm's joint order.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::arm::collision::CollisionModel;
use crate::arm::dynamics::{Dynamics, Loads};
use crate::arm::limits::Rnea;
use crate::arm::{Arm, Execution};
use crate::io;
use crate::learn::{self, LearnConfig};
use crate::map::{self, StyleMap};
use crate::model::Model;
use crate::sweep::{Fitted, Inputs};
use crate::task::Target;
use crate::{Error, Result};
use std::sync::Arc;

/// The folder of a built-in demonstration set: `examples/demos/<kind>` under the current
/// directory, else under the source tree this crate was built from.
pub fn builtin_demos(kind: &str) -> Result<PathBuf> {
    let rel = Path::new("examples").join("demos").join(kind);
    if rel.is_dir() {
        return Ok(rel);
    }
    let abs = Path::new(env!("CARGO_MANIFEST_DIR")).join(&rel);
    if abs.is_dir() {
        return Ok(abs);
    }
    Err(Error::invalid(
        "demonstrations",
        format!("the built-in set `{}` was not found (looked in ./{} and {}); pass --demos DIR or --model FILE", kind, rel.display(), abs.display()),
    ))
}

/// The built-in demonstration set of a target's kind: `swing` for a ball, `reach` for an
/// obstacle.
pub fn builtin_kind(target: &Target) -> &'static str {
    if matches!(target, Target::Ball(_)) {
        "swing"
    } else {
        "reach"
    }
}

/// The model learned with the default settings from the demonstrations at `path` (a
/// folder of CSV or a JSON file, [`io::demos::load`]).
pub fn learn_default(path: &Path) -> Result<Model> {
    let demos = io::demos::load(path)?;
    Ok(learn::learn(&demos, &LearnConfig::default())?.0)
}

/// `p` as an absolute path (made so against the current folder when it is relative), as
/// text for a result's [`Inputs`].
pub fn absolute(p: &Path) -> String {
    std::path::absolute(p)
        .unwrap_or_else(|_| p.to_path_buf())
        .display()
        .to_string()
}

/// The arm flags: a URDF with an optional chain `base -> tip`, or the built-in arm; and
/// what makes a motion executable on it ([`ArmSpec::execution`]).
#[derive(Debug, Clone, Default)]
pub struct ArmSpec {
    /// The URDF (`None`: the built-in arm, where one is optional).
    pub urdf: Option<PathBuf>,
    /// The chain's base link (default: the URDF's root link).
    pub base: Option<String>,
    /// The chain's tip link (default: the URDF's only leaf link).
    pub tip: Option<String>,
    /// Execution limits ([`crate::arm::limits`]); all `None`: the arm is measured on its
    /// position limits only, as before.
    pub execution: ExecutionSpec,
}

/// The execution flags (`--limits`, `--velocity-scale`, `--acceleration-scale`,
/// `--collision-margin`, `--gravity`, `--payload`, `--spheres`, `--srdf`). When any is
/// given, the arm gets an [`Execution`]: the URDF's `<limit velocity effort>`, then the
/// `joint_limits.yaml`, then the scales ([`crate::arm::limits`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExecutionSpec {
    /// A MoveIt `joint_limits.yaml` ([`io::joint_limits`]).
    pub limits: Option<PathBuf>,
    /// Velocity scaling factor in (0, 1] (default 1).
    pub velocity_scale: Option<f64>,
    /// Acceleration scaling factor in (0, 1] (default 1; jerk is not scaled).
    pub acceleration_scale: Option<f64>,
    /// Smallest allowed distance between links and to the obstacle, m (default 0).
    pub collision_margin: Option<f64>,
    /// Gravity in the base frame, m/s² (default `[0, 0, -9.81]`), for the torques.
    pub gravity: Option<[f64; 3]>,
    /// A payload at the tip frame's origin, kg (the racket), for the torques.
    pub payload: Option<f64>,
    /// Collision spheres in cuRobo's format.
    pub spheres: Option<PathBuf>,
    /// An SRDF whose `<disable_collisions>` pairs are skipped.
    pub srdf: Option<PathBuf>,
}

impl ExecutionSpec {
    /// Whether no execution flag is given.
    pub fn is_empty(&self) -> bool {
        *self == ExecutionSpec::default()
    }

    /// Attaches the execution these flags describe to `arm` (nothing when none is given).
    ///
    /// The torques: the URDF's `<inertial>`s by [`crate::arm::dynamics`] (RNEA) under
    /// `--gravity` and `--payload`, whenever the arm has inertials (`--gravity` or
    /// `--payload` on an arm without them is an error). The distances: the URDF's
    /// `<collision>` elements ([`crate::arm::collision`]), or `--spheres`, with the pairs
    /// of `--srdf`'s `<disable_collisions>` skipped (no geometry: none measured).
    pub fn apply(&self, arm: &mut Arm) -> Result<()> {
        if self.is_empty() {
            return Ok(());
        }
        let mut exec = Execution::from_urdf(arm);
        if let Some(p) = &self.limits {
            io::joint_limits::load(p)?.apply(arm, &mut exec)?;
        }
        exec.scale(
            self.velocity_scale.unwrap_or(1.0),
            self.acceleration_scale.unwrap_or(1.0),
        )?;
        exec.margin = self.collision_margin.unwrap_or(0.0);
        let loads = self.loads()?;
        match Dynamics::from_arm(arm)? {
            Some(dynamics) => exec.torques = Some(Arc::new(Rnea { dynamics, loads })),
            None if self.gravity.is_some() || self.payload.is_some() => {
                return Err(Error::invalid(
                    if self.payload.is_some() {
                        "--payload"
                    } else {
                        "--gravity"
                    },
                    format!(
                        "the arm `{}` has no <inertial> elements, so no torques to load",
                        arm.name()
                    ),
                ))
            }
            None => {}
        }
        let read = |p: &Path| std::fs::read_to_string(p).map_err(|e| Error::io(p, e));
        // The sphere file's links never read their meshes (a mesh they lack is no error).
        let mut cm = match &self.spheres {
            Some(p) => CollisionModel::from_arm_with_spheres(arm, &read(p)?, Some(p))?,
            None => CollisionModel::from_arm(arm)?,
        };
        if let Some(p) = &self.srdf {
            cm = cm.with_srdf(&read(p)?, Some(p))?;
        }
        if !cm.is_empty() {
            exec.distances = Some(Arc::new(cm));
        }
        arm.set_execution(exec)
    }
}

impl ExecutionSpec {
    /// Gravity (default `[0, 0, -9.81]`) and payload (default 0 kg), checked finite
    /// (payload `>= 0`).
    pub fn loads(&self) -> Result<Loads> {
        let mut loads = Loads::default();
        if let Some(g) = self.gravity {
            if !g.iter().all(|v| v.is_finite()) {
                return Err(Error::invalid("--gravity", format!("{g:?} is not finite")));
            }
            loads.gravity = g;
        }
        if let Some(m) = self.payload {
            if !(m.is_finite() && m >= 0.0) {
                return Err(Error::invalid(
                    "--payload",
                    format!("expected a mass >= 0 (kg), got {m}"),
                ));
            }
            loads.payload = m;
        }
        Ok(loads)
    }
}

impl ArmSpec {
    /// The arm and a label for it (`None` without a URDF).
    pub fn load(&self) -> Result<Option<(Arm, String)>> {
        let Some(p) = &self.urdf else { return Ok(None) };
        let mut arm = Arm::from_urdf_file(p, self.base.as_deref(), self.tip.as_deref())?;
        self.execution.apply(&mut arm)?;
        let label = if self.base.is_some() || self.tip.is_some() {
            format!(
                "{} ({} -> {})",
                p.display(),
                arm.base_link(),
                arm.tip_link()
            )
        } else {
            p.display().to_string()
        };
        Ok(Some((arm, label)))
    }

    /// The arm and its label, the built-in arm without a URDF.
    pub fn load_or_builtin(&self) -> Result<(Arm, String)> {
        if let Some(a) = self.load()? {
            return Ok(a);
        }
        let mut arm = Arm::builtin();
        self.execution.apply(&mut arm)?;
        let label = format!("built-in {} (examples/arm4.urdf)", arm.name());
        Ok((arm, label))
    }

    /// The arm's part of a result's [`Inputs`] (absolute URDF path, base, tip).
    pub fn inputs(&self) -> Inputs {
        Inputs {
            arm_file: self.urdf.as_deref().map(absolute),
            base: self.base.clone(),
            tip: self.tip.clone(),
            ..Default::default()
        }
    }
}

/// Loads a style map for a search. The map supplies the model and the arm: an explicit
/// `model` file or `arm` must be the same (the same model, the same chain,
/// [`map::same_arm`]), else the error names the difference.
pub fn load_map(path: &Path, model: Option<&Path>, arm: &ArmSpec) -> Result<StyleMap> {
    let mut m = StyleMap::load(path)?;
    // The execution flags hold for the map's answers too.
    if !arm.execution.is_empty() {
        let mut a = m.arm().clone();
        arm.execution.apply(&mut a)?;
        m.set_execution_of(&a)?;
    }
    if let Some(p) = model {
        if &Model::load(p)? != m.model() {
            return Err(Error::invalid(
                "--model",
                format!(
                    "{} is not the model the map {} was built with; leave --model out (the map supplies it) or rebuild the map",
                    p.display(),
                    path.display()
                ),
            ));
        }
    }
    if let Some((a, label)) = arm.load()? {
        if !map::same_arm(&a, m.arm()) {
            return Err(Error::invalid(
                "--arm",
                format!(
                    "{label} is not the arm the map {} was built for ({}); leave --arm out (the map supplies it) or rebuild the map",
                    path.display(),
                    m.file().arm.label
                ),
            ));
        }
    }
    Ok(m)
}

/// A model ready to search with, and how it was obtained.
#[derive(Debug, Clone)]
pub struct Source {
    /// The model as given (the user's DoF order): situations are read in it.
    pub user: Model,
    /// The model fitted to the arm's joints.
    pub fit: Fitted,
    /// What a result's `model` says.
    pub label: String,
    /// Where the model came from (`map_file`, `model_file` or `demos`), for the result's
    /// `inputs` (`None`: not recorded).
    pub inputs: Option<Inputs>,
}

impl Source {
    /// `user` fitted to `arm`.
    pub fn new(user: Model, arm: &Arm, label: String, inputs: Option<Inputs>) -> Result<Source> {
        let fit = Fitted::new(&user, arm)?;
        Ok(Source {
            user,
            fit,
            label,
            inputs,
        })
    }

    /// The model of the map at `path`.
    pub fn of_map(m: &StyleMap, path: &Path, arm: &Arm) -> Result<Source> {
        let label = format!("the model of the map {}", path.display());
        let inputs = Inputs {
            map_file: Some(absolute(path)),
            ..Default::default()
        };
        Source::new(m.model().clone(), arm, label, Some(inputs))
    }

    /// The model file at `path`.
    pub fn model_file(path: &Path, arm: &Arm) -> Result<Source> {
        let inputs = Inputs {
            model_file: Some(absolute(path)),
            ..Default::default()
        };
        Source::new(
            Model::load(path)?,
            arm,
            path.display().to_string(),
            Some(inputs),
        )
    }

    /// The model learned from the demonstrations at `path` ([`learn_default`]).
    pub fn demos(path: &Path, arm: &Arm) -> Result<Source> {
        let inputs = Inputs {
            demos: Some(absolute(path)),
            ..Default::default()
        };
        let label = format!("learned from {}", path.display());
        Source::new(learn_default(path)?, arm, label, Some(inputs))
    }

    /// The model learned from the built-in set `kind` ([`builtin_demos`]).
    pub fn builtin(kind: &str, arm: &Arm) -> Result<Source> {
        let dir = builtin_demos(kind)?;
        let model = learn_default(&dir)?;
        let inputs = Inputs {
            demos: Some(absolute(&dir)),
            ..Default::default()
        };
        let label = format!("learned from the built-in `{kind}` set ({})", dir.display());
        Source::new(model, arm, label, Some(inputs))
    }
}

/// The models of a run: one for every target (a map, a model file, demonstrations), or
/// one per built-in set, learned on first use and kept.
#[derive(Debug, Default)]
pub struct Sources {
    fixed: Option<Source>,
    builtin: HashMap<&'static str, Source>,
}

impl Sources {
    /// One model for every target.
    pub fn one(source: Source) -> Sources {
        Sources {
            fixed: Some(source),
            builtin: HashMap::new(),
        }
    }

    /// The built-in set of each target's kind ([`builtin_kind`]).
    pub fn builtin() -> Sources {
        Sources::default()
    }

    /// The model source of `target`: the one given for every target, else the built-in
    /// set of the target's kind (learned on first use).
    pub fn for_target(&mut self, arm: &Arm, target: &Target) -> Result<&Source> {
        if let Some(s) = &self.fixed {
            return Ok(s);
        }
        let kind = builtin_kind(target);
        if !self.builtin.contains_key(kind) {
            self.builtin.insert(kind, Source::builtin(kind, arm)?);
        }
        self.builtin
            .get(kind)
            .ok_or_else(|| Error::invalid("demonstrations", "built-in set missing"))
    }
}
