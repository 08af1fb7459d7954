//! The smoothness of every demonstration's reproduction, on the built-in demo sets.
//!
//! `cargo run --release --example smoothness_table [-- DIR...] [--kernels N] [--width W] [--paper]`
//!
//! For each set: learn with the defaults (or the given kernel count / width / paper form),
//! roll every demo out from its own style, start, goal and duration (f64 reference), and
//! print the worst start speed `|q̇(0)|`, the worst acceleration ripple, the worst ratio of
//! the rollout's peak `|q̈|` to the demo's, and the mean position reconstruction error.
//! The figures are the ones the issue asks for (see `sdmp::smoothness`).

use sdmp::dmp::DmpForm;
use sdmp::learn::{self, LearnConfig};
use sdmp::{io, rollout, smoothness};

fn main() -> sdmp::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut dirs = Vec::new();
    let mut cfg = LearnConfig::default();
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--kernels" => {
                i += 1;
                cfg.kernels.count = args[i].parse().expect("--kernels N");
            }
            "--width" => {
                i += 1;
                cfg.kernels.width_factor = args[i].parse().expect("--width W");
            }
            "--styles" => {
                i += 1;
                cfg.styles = learn::StyleCount::Fixed(args[i].parse().expect("--styles J"));
            }
            "--paper" => cfg.constants.form = DmpForm::Paper,
            d => dirs.push(d.to_string()),
        }
        i += 1;
    }
    if dirs.is_empty() {
        dirs = ["swing", "reach", "strikes"]
            .iter()
            .map(|s| format!("examples/demos/{s}"))
            .collect();
    }
    println!("| set | form | J | worst q̇(0) rad/s | worst ripple | worst peak q̈ / demo | mean RMSE rad |");
    println!("|---|---|---|---|---|---|---|");
    for dir in &dirs {
        let demos = io::demos::load(dir)?;
        let (model, report) = learn::learn(&demos, &cfg)?;
        let (mut v0, mut ripple, mut ratio) = (0.0f64, 0.0f64, 0.0f64);
        for (k, demo) in demos.demos().iter().enumerate() {
            let spec = rollout::RolloutSpec::for_demo(&model, k)?;
            let tr = rollout::rollout(&model, &spec)?;
            let m = smoothness::measure(&tr.velocities, model.dofs(), spec.dt)?;
            let dt_demo = demo.duration() / (demo.samples() - 1) as f64;
            let peak = smoothness::demo_peak_acceleration(demo.positions(), demo.dofs(), dt_demo)?;
            v0 = v0.max(m.start_speed);
            ripple = ripple.max(m.ripple);
            ratio = ratio.max(m.peak_acceleration / peak);
        }
        let rmse = report.demos.iter().map(|d| d.rmse).sum::<f64>() / report.demos.len() as f64;
        println!(
            "| {dir} | {} | {} | {v0:.4} | {ripple:.3} | {ratio:.2} | {rmse:.4} |",
            report.form, report.styles
        );
    }
    Ok(())
}
