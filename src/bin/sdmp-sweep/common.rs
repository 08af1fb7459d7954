//! Flag types and parsers shared by several subcommands: the backend, the situation
//! flags (`--start`, `--start-velocity`, `--goal`, `--duration`, `--tau`) and the arm flags (`--arm`,
//! `--base`, `--tip`), and fitting a model's DoFs to an arm's joints by name.

use std::path::PathBuf;

use sdmp::answer::{ArmSpec, ExecutionSpec};
use sdmp::arm::Arm;
use sdmp::sweep::situation::SituationSpec;
use sdmp::{Error, Result};

/// The situation flags: where the motion starts and ends and how long it takes.
#[derive(clap::Args, Debug, Default, Clone)]
pub struct SituationArgs {
    /// Start posture y0, one value per DoF of the model in its DoF order (rad), e.g.
    /// 0.1,-0.2,0.3,0.4. Default: the demonstrations' mean start (with --demo K: demo K's).
    #[arg(long, value_name = "Q1,...,QD", allow_hyphen_values = true)]
    pub start: Option<String>,
    /// Start velocity, one value per DoF in the model's DoF order (rad/s), e.g.
    /// 0.4,0,-0.2,0.1: a robot replanning from the state it is in. Default: the
    /// demonstrations' mean start velocity (0 when they start at rest or the model is in
    /// the paper form, which takes none; with --demo K: demo K's).
    #[arg(long, value_name = "V1,...,VD", allow_hyphen_values = true)]
    pub start_velocity: Option<String>,
    /// Goal posture g, one value per DoF (rad). Default: the demonstrations' mean goal
    /// (with --demo K: demo K's).
    #[arg(long, value_name = "Q1,...,QD", allow_hyphen_values = true)]
    pub goal: Option<String>,
    /// Duration of the motion, s (> 0). Default: the nominal demonstration's (with --demo
    /// K: demo K's). Sets tau too: tau = tau_nominal * duration / nominal duration (the
    /// same motion, time-scaled); with --tau as well, both are taken as given. For the
    /// search, MIN,MAX (0 < MIN <= MAX) lets it choose the duration in that range as well
    /// as the style (tau follows the chosen duration; not with --tau).
    #[arg(long, value_name = "SECONDS|MIN,MAX", allow_hyphen_values = true)]
    pub duration: Option<String>,
    /// Temporal scale tau, s (> 0), instead of --duration: duration = nominal duration *
    /// tau / tau_nominal. Default: the model's (nominal) tau.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub tau: Option<f64>,
}

/// The error of a duration range given to a command that does not search.
pub const DURATION_RANGE_HERE: &str = "--duration takes one number here: a range is for the search";

impl SituationArgs {
    /// The flags as a situation spec (numbers checked; lengths are checked against the
    /// model), for the search: `--duration` is one number or a range `MIN,MAX`.
    pub fn spec(&self) -> Result<SituationSpec> {
        let (duration, duration_range) = match self.duration.as_deref() {
            None => (None, None),
            Some(text) => {
                match parse_list("--duration", text)?[..] {
                    [t] => (Some(t), None),
                    [min, max] => {
                        if !(min > 0.0 && min <= max) {
                            return Err(Error::invalid(
                            "--duration",
                            format!("expected a range MIN,MAX with 0 < MIN <= MAX (s), got {min},{max}"),
                        ));
                        }
                        if self.tau.is_some() {
                            return Err(Error::invalid(
                            "--duration",
                            "a range MIN,MAX is not allowed with --tau: the search chooses the duration and tau follows it",
                        ));
                        }
                        (None, Some((min, max)))
                    }
                    ref other => {
                        return Err(Error::invalid(
                            "--duration",
                            format!(
                                "expected one number (s) or a range MIN,MAX, got {} numbers",
                                other.len()
                            ),
                        ))
                    }
                }
            }
        };
        Ok(SituationSpec {
            start: self
                .start
                .as_deref()
                .map(|t| parse_list("--start", t))
                .transpose()?,
            start_velocity: self
                .start_velocity
                .as_deref()
                .map(|t| parse_list("--start-velocity", t))
                .transpose()?,
            goal: self
                .goal
                .as_deref()
                .map(|t| parse_list("--goal", t))
                .transpose()?,
            duration,
            tau: self.tau,
            duration_range,
        })
    }

    /// [`SituationArgs::spec`] for a command that does not search (rollout, eval, map):
    /// a duration range is an error.
    pub fn spec_one(&self) -> Result<SituationSpec> {
        let spec = self.spec()?;
        if spec.duration_range.is_some() {
            return Err(Error::invalid("--duration", DURATION_RANGE_HERE));
        }
        Ok(spec)
    }
}

/// The arm flags.
#[derive(clap::Args, Debug, Default, Clone)]
pub struct ArmArgs {
    /// URDF of the arm (default: the built-in 4-DoF arm, examples/arm4.urdf). The
    /// model's DoFs drive its joints by name (by order when the model's are q1..qD).
    #[arg(long, value_name = "URDF")]
    pub arm: Option<PathBuf>,
    /// Base link of the chain in the URDF (default: its root link).
    #[arg(long, value_name = "LINK", requires = "arm")]
    pub base: Option<String>,
    /// Tip link of the chain in the URDF (default: its only leaf link).
    #[arg(long, value_name = "LINK", requires = "arm")]
    pub tip: Option<String>,
    /// A MoveIt-style joint_limits.yaml (velocity, acceleration, jerk, effort limits per
    /// joint, over the URDF's `<limit velocity effort>`). Any of the limit flags makes
    /// every motion checked against all of them (exit 2, naming the binding limit, when
    /// no feasible motion is found).
    #[arg(long, value_name = "FILE")]
    pub limits: Option<PathBuf>,
    /// Scale every velocity limit by this factor in (0, 1] (MoveIt's velocity scaling).
    #[arg(long, value_name = "S")]
    pub velocity_scale: Option<f64>,
    /// Scale every acceleration limit by this factor in (0, 1] (jerk is not scaled, as
    /// in MoveIt).
    #[arg(long, value_name = "S")]
    pub acceleration_scale: Option<f64>,
    /// Smallest allowed distance between two links and between a link and the
    /// obstacle, m (default 0).
    #[arg(long, value_name = "M")]
    pub collision_margin: Option<f64>,
    /// Gravity in the base frame for the torques, m/s² (default 0,0,-9.81).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub gravity: Option<String>,
    /// A payload at the tip frame's origin (the racket), kg.
    #[arg(long, value_name = "KG")]
    pub payload: Option<f64>,
    /// Collision spheres per link (cuRobo's `collision_spheres` yaml).
    #[arg(long, value_name = "FILE")]
    pub spheres: Option<PathBuf>,
    /// An SRDF: its `<disable_collisions>` pairs are not checked. Default, when any other
    /// execution flag is given: `<stem>.srdf` beside the `--arm` URDF, if it exists.
    #[arg(long, value_name = "FILE")]
    pub srdf: Option<PathBuf>,
}

/// Whether the discovered SRDF was already announced on stderr (once per process).
static SRDF_SAID: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

impl ArmArgs {
    /// The flags as the library's arm spec (`--gravity` checked: three finite numbers).
    pub fn spec(&self) -> Result<ArmSpec> {
        let gravity = match self.gravity.as_deref() {
            None => None,
            Some(t) => match parse_list("--gravity", t)?[..] {
                [x, y, z] => Some([x, y, z]),
                ref v => {
                    return Err(Error::invalid(
                        "--gravity",
                        format!("expected three numbers X,Y,Z (m/s²), got {}", v.len()),
                    ))
                }
            },
        };
        let mut execution = ExecutionSpec {
            limits: self.limits.clone(),
            velocity_scale: self.velocity_scale,
            acceleration_scale: self.acceleration_scale,
            collision_margin: self.collision_margin,
            gravity,
            payload: self.payload,
            spheres: self.spheres.clone(),
            srdf: self.srdf.clone(),
        };
        execution.srdf = self.srdf_or_beside(&execution);
        Ok(ArmSpec {
            urdf: self.arm.clone(),
            base: self.base.clone(),
            tip: self.tip.clone(),
            execution,
        })
    }

    /// `--srdf`, else (when another execution flag is on) the URDF's `<stem>.srdf`
    /// ([`sdmp::arm::collision::srdf::beside`]), said on stderr once.
    fn srdf_or_beside(&self, execution: &ExecutionSpec) -> Option<PathBuf> {
        if self.srdf.is_some() || execution.is_empty() {
            return self.srdf.clone();
        }
        let found = sdmp::arm::collision::srdf::beside(self.arm.as_deref()?)?;
        if !SRDF_SAID.swap(true, std::sync::atomic::Ordering::Relaxed) {
            eprintln!(
                "srdf: using {} (beside the URDF; --srdf FILE to choose another)",
                found.display()
            );
        }
        Some(found)
    }

    /// The arm and a label for it (`None` without `--arm`, for commands whose arm is optional).
    pub fn load(&self) -> Result<Option<(Arm, String)>> {
        self.spec()?.load()
    }

    /// The arm and its label, the built-in arm without `--arm`.
    pub fn load_or_builtin(&self) -> Result<(Arm, String)> {
        self.spec()?.load_or_builtin()
    }
}

pub use sdmp::sweep::Fitted;

/// Which engine rolls the styles out.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BackendChoice {
    /// A GPU adapter when one exists, else the CPU backend (says which).
    #[default]
    Auto,
    /// The GPU (WGSL) engine; an error when no adapter exists.
    Gpu,
    /// The multi-threaded CPU backend.
    Cpu,
}

impl From<BackendChoice> for sdmp::engine::BackendChoice {
    fn from(c: BackendChoice) -> Self {
        match c {
            BackendChoice::Auto => sdmp::engine::BackendChoice::Auto,
            BackendChoice::Gpu => sdmp::engine::BackendChoice::Gpu,
            BackendChoice::Cpu => sdmp::engine::BackendChoice::Cpu,
        }
    }
}

/// Parses a comma-separated list of finite numbers such as `0.1,-0.2,0.3`.
///
/// `what` names the flag in the error message.
pub fn parse_list(what: &str, text: &str) -> Result<Vec<f64>> {
    text.split(',')
        .map(|item| {
            let item = item.trim();
            let v: f64 = item.parse().map_err(|_| {
                Error::invalid(
                    what,
                    format!(
                        "`{item}` is not a number (expected a comma-separated list like 0.1,-0.2)"
                    ),
                )
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(Error::invalid(what, format!("`{item}` is not finite")))
            }
        })
        .collect()
}
