//! Writes `N` ball targets spread over a demonstration set's hitting region: the
//! many-target benchmark of BENCHMARKS.md ("Many targets in one process").
//!
//! ```text
//! cargo run --release --example ball_targets -- [N] [DEMOS_DIR] [RADIUS] > balls.json
//! ```
//!
//! Defaults: `N = 1000`, `examples/demos/swing`, radius 0.01 m. The balls are the first
//! `N` points of the scrambled Sobol sequence of [`sdmp::sweep::lowdisc`] (seed 10) mapped
//! onto the manifest's `hitting_region` box `[min, max]`, `c_i = min + u_i (max - min)`,
//! rounded to 0.1 mm; the output is a JSON array of `{"ball": {...}}` targets (the format
//! `sdmp-sweep --targets` reads). Deterministic.

use std::path::PathBuf;
use std::process::ExitCode;

use sdmp::sweep::lowdisc::Sobol;

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = match args.first() {
        Some(a) => a
            .parse()
            .map_err(|_| format!("N: expected a count, got `{a}`"))?,
        None => 1000,
    };
    if n == 0 || n > 1 << 24 {
        return Err(format!("N must be in 1..=2^24, got {n}"));
    }
    let dir = args
        .get(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("examples/demos/swing"));
    let radius: f64 = match args.get(2) {
        Some(a) => a
            .parse()
            .map_err(|_| format!("RADIUS: expected metres, got `{a}`"))?,
        None => 0.01,
    };
    if !(radius.is_finite() && radius > 0.0) {
        return Err(format!("RADIUS must be finite and > 0, got {radius}"));
    }
    let path = dir.join("manifest.json");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let manifest: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let corner = |key: &str| -> Result<[f64; 3], String> {
        let v = manifest["hitting_region"][key]
            .as_array()
            .ok_or_else(|| format!("{}: no hitting_region.{key}", path.display()))?;
        let mut out = [0.0; 3];
        if v.len() != 3 {
            return Err(format!(
                "{}: hitting_region.{key} needs 3 values",
                path.display()
            ));
        }
        for (o, x) in out.iter_mut().zip(v) {
            *o = x
                .as_f64()
                .ok_or_else(|| format!("{}: hitting_region.{key}: not a number", path.display()))?;
        }
        Ok(out)
    };
    let (lo, hi) = (corner("min")?, corner("max")?);
    let sobol = Sobol::new(3, 10).map_err(|e| e.to_string())?;
    let mut u = [0.0; 3];
    let mut balls = Vec::with_capacity(n);
    for i in 0..n {
        sobol.point(i as u32, &mut u);
        let c: Vec<f64> = (0..3)
            .map(|a| ((lo[a] + u[a] * (hi[a] - lo[a])) * 1e4).round() / 1e4)
            .collect();
        balls.push(serde_json::json!({"ball": {"position": c, "radius": radius}}));
    }
    let out = serde_json::to_string(&balls).map_err(|e| e.to_string())?;
    println!("{out}");
    Ok(())
}
