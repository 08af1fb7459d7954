//! The LASA reconstruction table: for every shape and J = 1..7, the mean RMSE of the
//! demos rolled out from their own styles (learn's defaults otherwise), in % of the
//! shape's extent (largest per-coordinate range over its demos).
//!
//! `cargo run --release --example lasa_table [LASA_DIR] [--smooth]` (default
//! `$SDMP_LASA_DIR` or `target/lasa`; fetch with `bash ../shared/data/lasa/fetch.sh
//! target/lasa`). `--smooth`: the smooth start options of `tests/smooth_start.rs` (smooth
//! start term, 100 kernels, onset gate 0.02, GPR length 1.0).

use std::path::PathBuf;

use sdmp::learn::{learn, Demonstrations, LearnConfig, StyleCount};

fn extent(demos: &Demonstrations) -> f64 {
    let d = demos.dofs();
    (0..d)
        .map(|k| {
            let (lo, hi) = demos
                .demos()
                .iter()
                .flat_map(|dm| dm.positions().iter().skip(k).step_by(d))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(*v), b.max(*v))
                });
            hi - lo
        })
        .fold(0.0, f64::max)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let smooth = std::env::args().any(|a| a == "--smooth");
    let dir = PathBuf::from(
        std::env::args()
            .skip(1)
            .find(|a| a != "--smooth")
            .or_else(|| std::env::var("SDMP_LASA_DIR").ok())
            .unwrap_or_else(|| "target/lasa".into()),
    );
    let mut shapes: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| {
            format!(
                "{}: {e} (fetch with bash ../shared/data/lasa/fetch.sh {})",
                dir.display(),
                dir.display()
            )
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    shapes.sort();
    print!("{:<18}", "shape");
    for j in 1..=7 {
        print!(" {:>8}", format!("J={j}"));
    }
    println!("   (mean RMSE, % of extent)");
    let mut sums = [0.0; 7];
    for shape in &shapes {
        let demos = sdmp::io::demos::load(shape)?;
        let ext = extent(&demos);
        print!(
            "{:<18}",
            shape.file_name().unwrap_or_default().to_string_lossy()
        );
        for j in 1..=7usize {
            let mut cfg = LearnConfig {
                styles: StyleCount::Fixed(j.min(demos.len())),
                ..Default::default()
            };
            if smooth {
                cfg.constants.start = sdmp::dmp::StartTerm::Smooth;
                cfg.kernels.count = 100;
                cfg.kernels.gate = 0.02;
                cfg.options.gpr_length = 1.0;
            }
            let (_, report) = learn(&demos, &cfg)?;
            let mean = report.demos.iter().map(|d| d.rmse).sum::<f64>() / report.demos.len() as f64;
            let pct = 100.0 * mean / ext;
            sums[j - 1] += pct;
            print!(" {pct:>7.3}%");
        }
        println!();
    }
    print!("{:<18}", "mean");
    for s in sums {
        print!(" {:>7.3}%", s / shapes.len().max(1) as f64);
    }
    println!();
    Ok(())
}
