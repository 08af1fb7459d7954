//! `sdmp-sweep style`: the inferred style of a new motion under a learned model.

use std::path::PathBuf;
use std::process::ExitCode;

use sdmp::model::{Model, ModelKind};
use sdmp::Result;

/// Flags of `sdmp-sweep style`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The learned model (JSON from `sdmp-sweep learn`).
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// The motion: a CSV file with a time column `t` and one position column per DoF,
    /// named as the model's DoFs (a demonstration, or a trajectory CSV written by
    /// `rollout` or `--trajectory`: its `_dot`, `_ddot` and tip/elbow columns are ignored).
    #[arg(long, value_name = "FILE")]
    pub motion: PathBuf,
    /// Write JSON on stdout: `{"style": [...]}` (a rhythmic model: `{"style": [...],
    /// "period": P, "phase": PHI0}`, PHI0 the phase at the motion's first sample, rad).
    #[arg(long)]
    pub json: bool,
}

/// Runs `sdmp-sweep style`.
pub fn run(a: Args) -> Result<ExitCode> {
    if ModelKind::of_file(&a.model)? == ModelKind::Rhythmic {
        return crate::rhythmic::style(&a);
    }
    let model = Model::load(&a.model)?;
    let demo = sdmp::io::trajectory::read_motion(&a.motion, &model.dof_names)?;
    let s = sdmp::learn::infer_style(&model, &demo)?;
    if a.json {
        println!("{}", serde_json::json!({ "style": s }));
    } else {
        let text: Vec<String> = s.iter().map(|v| format!("{v}")).collect();
        println!("{}", text.join(","));
    }
    // nearest demonstration, for orientation
    if let Some((k, d)) = model
        .styles
        .iter()
        .enumerate()
        .map(|(k, r)| {
            (
                k,
                r.iter()
                    .zip(&s)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt(),
            )
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
    {
        eprintln!(
            "nearest demonstration: {} ({}), style distance {d:.6}",
            k + 1,
            model.demos[k].name
        );
    }
    Ok(ExitCode::SUCCESS)
}
