//! `sdmp-sweep style`: the inferred style of a new motion under a learned model.

use std::path::PathBuf;
use std::process::ExitCode;

use sdmp::model::Model;
use sdmp::{Error, Result};

/// Flags of `sdmp-sweep style`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The learned model (JSON from `sdmp-sweep learn`).
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// The motion: one CSV file (header `t,<DoF names>`), same DoFs as the model.
    #[arg(long, value_name = "FILE")]
    pub demo: PathBuf,
}

/// Runs `sdmp-sweep style`.
pub fn run(a: Args) -> Result<ExitCode> {
    let model = Model::load(&a.model)?;
    let (names, demo) = sdmp::io::demos::load_csv(&a.demo)?;
    if names != model.dof_names {
        return Err(Error::parse(
            &a.demo,
            Some("line 1".into()),
            format!(
                "DoF columns {names:?} differ from the model's {:?}",
                model.dof_names
            ),
        ));
    }
    let s = sdmp::learn::infer_style(&model, &demo)?;
    let text: Vec<String> = s.iter().map(|v| format!("{v}")).collect();
    println!("{}", text.join(","));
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
