//! `sdmp-sweep map`: build a style map offline ([`sdmp::map`]), and `sdmp-sweep map
//! merge` to join the parts of a sharded build.
//!
//! ```text
//! sdmp-sweep map [--demos DIR | --model M] [--arm URDF] [--box x0,y0,z0,x1,y1,z1] [--points N]
//!                [--start ...] [--goal ...] [--duration ...] [--grow L] [--grow-spacing H]
//!                [--shard K/N] --out map.json
//! sdmp-sweep map merge part-0.json part-1.json ... --out map.json
//! ```
//!
//! The default box is the demonstration folder's `manifest.json` `hitting_region`, else
//! the box of its demos' `ball` points; with `--model` (no folder) `--box` is needed.
//! Without `--demos` and `--model`: the built-in swing set. `--grow L` (metres) grows the
//! map past its box where it hits ([`sdmp::map::grow`]); a sharded build records it and
//! `map merge` grows the merged map. Exit 0 on success, 1 on bad input.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sdmp::answer;
use sdmp::arm::BUILTIN_URDF;
use sdmp::io;
use sdmp::map::build::{DEFAULT_MAP_RADIUS, DEFAULT_MAP_ROUNDS, DEFAULT_MAP_SAMPLES};
use sdmp::map::file::MAX_POINTS;
use sdmp::map::{
    self, ArmSource, BallBox, BuildInput, BuildSpec, GrowSpec, InterpolantKind, MapFile, Shard,
};
use sdmp::model::Model;
use sdmp::sweep::situation::Situation;
use sdmp::{Error, Result};

use crate::common::{parse_list, ArmArgs, SituationArgs};

/// The interpolant choice.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum InterpChoice {
    /// Inverse-distance weighted k nearest neighbours (default; see `sdmp::map::interp`).
    Knn,
    /// Polyharmonic radial basis functions with an affine tail.
    Rbf,
}

/// Flags of `sdmp-sweep map`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    pub command: Option<MapCommand>,
    /// Demonstrations (folder of CSV, or a JSON file) to learn from (default: the built-in swing set).
    #[arg(long, value_name = "DIR", conflicts_with = "model")]
    pub demos: Option<PathBuf>,
    /// A learned model (JSON) instead of learning from demonstrations (needs --box).
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// The arm: --arm URDF [--base LINK] [--tip LINK].
    #[command(flatten)]
    pub arm: ArmArgs,
    /// The situation every map ball is swept in.
    #[command(flatten)]
    pub situation: SituationArgs,
    /// Ball box, m: xmin,ymin,zmin,xmax,ymax,zmax (default: the manifest's hitting region).
    #[arg(
        long = "box",
        value_name = "X0,Y0,Z0,X1,Y1,Z1",
        allow_hyphen_values = true
    )]
    pub ball_box: Option<String>,
    /// Balls in the map (a scrambled Sobol set in the box): 1..=2^20 (1048576), and
    /// --points x --samples at most 2^36 rollouts.
    #[arg(long, value_name = "N", default_value_t = 256, value_parser = points_parser)]
    pub points: u32,
    /// Radius of every map ball, m.
    #[arg(long, value_name = "M", default_value_t = DEFAULT_MAP_RADIUS)]
    pub radius: f64,
    /// Cover samples of every ball's sweep (1..=2^24).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_MAP_SAMPLES)]
    pub samples: usize,
    /// Refine rounds of every ball's sweep (at most 100).
    #[arg(long, value_name = "K", default_value_t = DEFAULT_MAP_ROUNDS)]
    pub rounds: usize,
    /// Seed of the ball positions and of every ball's sweep.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// The interpolant queries use.
    #[arg(long, value_enum, default_value_t = InterpChoice::Knn)]
    pub interpolant: InterpChoice,
    /// Grow the map past its box where it hits, up to L metres out (0: no growth): rings
    /// of lattice cells next to the hit balls near the box's faces, kept where they hit.
    /// The region grown may hold at most 2^20 (1048576) lattice cells.
    #[arg(long, value_name = "L", default_value_t = DEFAULT_GROW)]
    pub grow: f64,
    /// Cell size of the growth lattice, m (default: the box balls' mean spacing,
    /// (box volume / points)^(1/3)); at most 2^20 cells in the region grown.
    #[arg(long, value_name = "H")]
    pub grow_spacing: Option<f64>,
    /// Build only part K of N (balls i with i % N == K); join the parts with `map merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// The map file to write.
    #[arg(long, value_name = "FILE", default_value = "map.json")]
    pub out: PathBuf,
    /// No progress bar and no summary on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Default `--grow`, m.
pub const DEFAULT_GROW: f64 = 0.0;

/// Largest `--points` x `--samples` (2^36 rollouts, about a day on 16 cores): a bound on
/// the build's time.
pub const MAX_BUILD_ROLLOUTS: u128 = 1 << 36;

/// `--points` (1..=[`MAX_POINTS`]), `--points x --samples` (at most
/// [`MAX_BUILD_ROLLOUTS`]) and `--samples`, `--rounds` (the sweep's caps), before any work.
fn check_sizes(args: &Args) -> Result<()> {
    if args.points == 0 || args.points > MAX_POINTS {
        return Err(Error::invalid(
            "--points",
            format!("must be in 1..={MAX_POINTS} (2^20), got {}", args.points),
        ));
    }
    sdmp::sweep::SweepConfig {
        samples: args.samples,
        rounds: args.rounds,
        ..sdmp::sweep::SweepConfig::default()
    }
    .validate()?;
    let work = args.points as u128 * args.samples as u128;
    if work > MAX_BUILD_ROLLOUTS {
        return Err(Error::invalid(
            "--points",
            format!(
                "{} balls x {} samples is {work} rollouts, more than the build's cap of 2^36 \
                 ({MAX_BUILD_ROLLOUTS}); use fewer balls or samples, or --shard K/N",
                args.points, args.samples
            ),
        ));
    }
    Ok(())
}

/// Subcommands of `sdmp-sweep map`.
#[derive(clap::Subcommand, Debug)]
pub enum MapCommand {
    /// Join the parts of a sharded build (`--shard K/N`) into one map.
    Merge(MergeArgs),
}

/// Flags of `sdmp-sweep map merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The part files, one per shard, any order.
    #[arg(required = true, value_name = "PART")]
    pub parts: Vec<PathBuf>,
    /// The merged map file.
    #[arg(long, value_name = "FILE", default_value = "map.json")]
    pub out: PathBuf,
    /// Merge even when a part lacks some of its balls (a shard cut short); the merged map
    /// then lacks them too, and the merge says how many. Without it such a merge is
    /// refused (exit 1).
    #[arg(long)]
    pub allow_incomplete: bool,
}

/// The default box of a demonstration folder: the manifest's `hitting_region`, else the
/// box of its demos' `ball` points.
#[allow(clippy::needless_range_loop)] // the 3 axes
fn manifest_box(dir: &Path) -> Result<Option<BallBox>> {
    let path = dir.join("manifest.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(None);
    };
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| io::json::syntax_error(&path, &text, &e))?;
    let triple = |x: &serde_json::Value| -> Option<[f64; 3]> {
        let a = x.as_array()?;
        if a.len() != 3 {
            return None;
        }
        Some([a[0].as_f64()?, a[1].as_f64()?, a[2].as_f64()?])
    };
    if let Some(r) = v.get("hitting_region") {
        let bad = || {
            Error::parse(
                &path,
                Some("field \"hitting_region\"".into()),
                "expected {\"min\": [x, y, z], \"max\": [x, y, z]}",
            )
        };
        let b = BallBox {
            min: r.get("min").and_then(triple).ok_or_else(bad)?,
            max: r.get("max").and_then(triple).ok_or_else(bad)?,
        };
        return Ok(Some(b));
    }
    let balls: Vec<[f64; 3]> = v
        .get("demos")
        .and_then(|d| d.as_array())
        .map(|d| {
            d.iter()
                .filter_map(|e| e.get("ball").and_then(triple))
                .collect()
        })
        .unwrap_or_default();
    if balls.len() < 2 {
        return Ok(None);
    }
    let mut b = BallBox {
        min: [f64::INFINITY; 3],
        max: [f64::NEG_INFINITY; 3],
    };
    for p in &balls {
        for i in 0..3 {
            b.min[i] = b.min[i].min(p[i]);
            b.max[i] = b.max[i].max(p[i]);
        }
    }
    Ok(Some(b))
}

/// Runs `sdmp-sweep map` (build) or `sdmp-sweep map merge`.
pub fn run(args: Args) -> Result<ExitCode> {
    if let Some(MapCommand::Merge(m)) = args.command {
        return merge(m);
    }
    let t0 = Instant::now();
    let inputs = [
        args.model.as_deref(),
        args.demos.as_deref(),
        args.arm.arm.as_deref(),
    ];
    crate::output::check_output("--out", &args.out, &inputs)?;
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
    let dir = match (&args.model, &args.demos) {
        (Some(_), _) => None,
        (None, Some(d)) => Some(d.clone()),
        (None, None) => Some(answer::builtin_demos("swing")?),
    };
    let ball_box = ball_box(&args, dir.as_deref())?;
    // Every size is checked before any work (learning included).
    check_sizes(&args)?;
    let grow = grow_spec(&args, &ball_box)?;
    let (model, model_label): (Model, String) = match (&args.model, &dir) {
        (Some(p), _) => (Model::load(p)?, p.display().to_string()),
        (None, d) => {
            let d = d.as_deref().unwrap_or(Path::new("."));
            (
                answer::learn_default(d)?,
                format!("learned from {}", d.display()),
            )
        }
    };
    let (arm, arm_label) = args.arm.load_or_builtin()?;
    let urdf = match &args.arm.arm {
        Some(p) => std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?,
        None => BUILTIN_URDF.to_string(),
    };
    let arm_source = ArmSource {
        urdf,
        base: arm.base_link().to_string(),
        tip: arm.tip_link().to_string(),
        label: arm_label,
    };
    let situation = Situation::default_for(&model)?.resolve(None, &args.situation.spec_one()?)?;
    let input = BuildInput {
        model: &model,
        arm: &arm,
        arm_source,
        situation,
        spec: BuildSpec {
            ball_box,
            points: args.points,
            seed: args.seed,
            radius: args.radius,
            samples: args.samples,
            rounds: args.rounds,
            grow,
        },
        interpolant: match args.interpolant {
            InterpChoice::Knn => InterpolantKind::Knn,
            InterpChoice::Rbf => InterpolantKind::Rbf,
        },
        shard,
    };
    let show = !args.quiet && std::io::stderr().is_terminal();
    let bar = if show {
        ProgressBar::with_draw_target(Some(1), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template("map [{bar:30}] {pos}/{len} balls {eta}") {
        bar.set_style(style.progress_chars("=> "));
    }
    let file = map::build(&input, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    file.save(&args.out)?;
    if file.interpolant == InterpolantKind::Rbf && !args.quiet {
        let fit = map::interp::Interpolant::fit(file.interpolant, file.hits(), model.n_styles())?;
        if let Some(n) = fit.note() {
            eprintln!("warning: {n} (queries of this map will do the same)");
        }
    }
    if !args.quiet {
        let hits = file.balls.iter().filter(|b| b.style.is_some()).count();
        let grown = match (grow, shard) {
            (None, _) => String::new(),
            (Some(g), Some(_)) => format!("; growth ({} m) left to map merge", g.distance),
            (Some(g), None) => format!(
                "; {} hits grown up to {} m past the box (cells of {:.4} m)",
                file.grown.len(),
                g.distance,
                g.spacing
            ),
        };
        eprintln!(
            "map: {} balls{} ({hits} hit, {} no hit) in [{:?}, {:?}]{grown}, model {model_label}, radius {} m; {:.1} s; wrote {}",
            file.balls.len(),
            shard.map(|s| format!(" (shard {}/{})", s.index, s.count)).unwrap_or_default(),
            file.balls.len() - hits,
            ball_box.min,
            ball_box.max,
            args.radius,
            t0.elapsed().as_secs_f64(),
            args.out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The box: `--box`, else the demonstration folder's default ([`manifest_box`]).
fn ball_box(args: &Args, dir: Option<&Path>) -> Result<BallBox> {
    if let Some(b) = args.ball_box.as_deref().map(parse_box).transpose()? {
        return Ok(b);
    }
    let found = match dir {
        Some(d) if d.is_dir() => manifest_box(d)?,
        _ => None,
    };
    found.ok_or_else(|| {
        Error::invalid(
            "--box",
            "no default box: the demonstrations have no manifest.json with a hitting_region or ball points; pass --box xmin,ymin,zmin,xmax,ymax,zmax",
        )
    })
}

/// `--box xmin,ymin,zmin,xmax,ymax,zmax`, checked.
fn parse_box(t: &str) -> Result<BallBox> {
    let v = parse_list("--box", t)?;
    if v.len() != 6 {
        return Err(Error::invalid(
            "--box",
            format!(
                "expected 6 numbers xmin,ymin,zmin,xmax,ymax,zmax, got {}",
                v.len()
            ),
        ));
    }
    let b = BallBox {
        min: [v[0], v[1], v[2]],
        max: [v[3], v[4], v[5]],
    };
    b.validate("--box")?;
    Ok(b)
}

/// `--points` as a count (`1e6` allowed), kept in `u32` range with the cap's message.
fn points_parser(text: &str) -> std::result::Result<u32, String> {
    let n = crate::limits::parse_count(text)?;
    u32::try_from(n).map_err(|_| format!("must be in 1..={MAX_POINTS} (2^20), got {n}"))
}

/// `--grow L [--grow-spacing S]`, checked (`None`: no growth; the lattice and its cell
/// count: [`map::grow::check_spec`]).
fn grow_spec(args: &Args, ball_box: &BallBox) -> Result<Option<GrowSpec>> {
    if !(args.grow.is_finite() && args.grow >= 0.0) {
        return Err(Error::invalid(
            "--grow",
            format!("must be a finite number >= 0 (m), got {}", args.grow),
        ));
    }
    if args.grow_spacing.is_some() && args.grow == 0.0 {
        return Err(Error::invalid(
            "--grow-spacing",
            "needs --grow L with L > 0",
        ));
    }
    let spec = (args.grow > 0.0).then(|| GrowSpec {
        distance: args.grow,
        spacing: args
            .grow_spacing
            .unwrap_or_else(|| GrowSpec::default_spacing(ball_box, args.points)),
    });
    if let Some(g) = &spec {
        map::grow::check_spec(ball_box, g, "--grow")?;
    }
    Ok(spec)
}

fn merge(args: MergeArgs) -> Result<ExitCode> {
    let inputs: Vec<Option<&Path>> = args.parts.iter().map(|p| Some(p.as_path())).collect();
    crate::output::check_output("--out", &args.out, &inputs)?;
    let parts = args
        .parts
        .iter()
        .map(MapFile::load)
        .collect::<Result<Vec<MapFile>>>()?;
    let t0 = Instant::now();
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(1), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template("grow [{bar:30}] {pos}/{len} balls {eta}") {
        bar.set_style(style.progress_chars("=> "));
    }
    let merged = map::shard::merge(parts, args.allow_incomplete, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    merged.save(&args.out)?;
    let grown = match merged.build.grow {
        Some(g) => format!(
            ", {} hits grown up to {} m past the box",
            merged.grown.len(),
            g.distance
        ),
        None => String::new(),
    };
    let missing = map::shard::missing_balls(&merged);
    eprintln!(
        "merged {} parts: {} balls{grown}; {:.1} s; wrote {}",
        args.parts.len(),
        merged.balls.len(),
        t0.elapsed().as_secs_f64(),
        args.out.display()
    );
    if !missing.is_empty() {
        eprintln!(
            "warning: the merged map is incomplete: {} of its {} balls are missing (--allow-incomplete)",
            missing.len(),
            merged.build.points
        );
    }
    Ok(ExitCode::SUCCESS)
}
