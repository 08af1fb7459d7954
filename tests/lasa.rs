//! Real human data: the LASA handwriting shapes (7 demos each, 2-D). With `learn`'s
//! defaults and only J set, every shape's demos rolled out from their own styles come back
//! with mean RMSE <= 2.5% of the shape's extent at J = 3 and <= 0.3% at J = 7, and the
//! error falls as J grows.
//!
//! Data: `bash ../shared/data/lasa/fetch.sh target/lasa`; the folder is `SDMP_LASA_DIR`
//! (default `target/lasa`). Missing data fails under `CI=true`, else the test prints a
//! notice and returns.

use std::path::PathBuf;

use sdmp::learn::{learn, Demonstrations, LearnConfig, StyleCount};

const SHAPES: [&str; 20] = [
    "Angle",
    "BendedLine",
    "CShape",
    "DoubleBendedLine",
    "GShape",
    "JShape",
    "JShape_2",
    "Khamesh",
    "LShape",
    "Leaf_1",
    "Leaf_2",
    "Line",
    "Multi_Models_1",
    "Multi_Models_2",
    "Multi_Models_3",
    "Multi_Models_4",
    "NShape",
    "PShape",
    "RShape",
    "Saeghe",
];

fn lasa_dir() -> Option<PathBuf> {
    let dir =
        PathBuf::from(std::env::var("SDMP_LASA_DIR").unwrap_or_else(|_| "target/lasa".into()));
    if SHAPES.iter().all(|s| dir.join(s).is_dir()) {
        Some(dir)
    } else if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "LASA data missing in {} (run bash ../shared/data/lasa/fetch.sh {})",
            dir.display(),
            dir.display()
        );
    } else {
        eprintln!("notice: LASA data not found in {}; skipping (bash ../shared/data/lasa/fetch.sh target/lasa)", dir.display());
        None
    }
}

/// The largest per-coordinate range over all demos of a shape.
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

/// Mean reconstruction RMSE relative to the extent, for J.
fn relative_error(demos: &Demonstrations, j: usize) -> f64 {
    let cfg = LearnConfig {
        styles: StyleCount::Fixed(j),
        ..Default::default()
    };
    let (_, report) = learn(demos, &cfg).unwrap();
    let mean = report.demos.iter().map(|d| d.rmse).sum::<f64>() / report.demos.len() as f64;
    mean / extent(demos)
}

#[test]
fn lasa_reconstruction_falls_with_j_and_meets_the_bounds() {
    let Some(dir) = lasa_dir() else { return };
    let mut failures = Vec::new();
    for shape in SHAPES {
        let demos = sdmp::io::demos::load(dir.join(shape)).unwrap();
        assert_eq!(demos.len(), 7, "{shape}");
        let errs: Vec<f64> = (1..=7).map(|j| relative_error(&demos, j)).collect();
        let pct: Vec<String> = errs.iter().map(|e| format!("{:.4}%", e * 100.0)).collect();
        eprintln!("{shape:18} J=1..7: {}", pct.join(" "));
        if errs[2] > 0.025 {
            failures.push(format!("{shape}: J=3 error {:.3}% > 2.5%", errs[2] * 100.0));
        }
        if errs[6] > 0.003 {
            failures.push(format!("{shape}: J=7 error {:.3}% > 0.3%", errs[6] * 100.0));
        }
        if errs.windows(2).any(|w| w[1] >= w[0]) {
            failures.push(format!(
                "{shape}: error does not fall with every added style: {errs:?}"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The integrator on real data: at the default dt (each demo's own sample interval),
/// positions stay within 1e-3 of the motion's range of a 16x finer f64 solution.
#[test]
fn lasa_integrator_error_at_default_dt() {
    use sdmp::rollout::{rollout, RolloutSpec};
    let Some(dir) = lasa_dir() else { return };
    let mut worst = 0.0f64;
    for shape in SHAPES {
        let demos = sdmp::io::demos::load(dir.join(shape)).unwrap();
        let (model, _) = learn(
            &demos,
            &LearnConfig {
                styles: StyleCount::Fixed(7),
                ..Default::default()
            },
        )
        .unwrap();
        for k in [0, 6] {
            let sp = RolloutSpec::for_demo(&model, k).unwrap();
            let coarse = rollout(&model, &sp).unwrap();
            let mut fine = sp.clone();
            fine.dt /= 16.0;
            let fine = rollout(&model, &fine).unwrap();
            for d in 0..2 {
                let (yc, yf) = (coarse.dof(d), fine.dof(d));
                let (lo, hi) = yf
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                        (a.min(*v), b.max(*v))
                    });
                let err = yc
                    .iter()
                    .enumerate()
                    .map(|(i, v)| (v - yf[16 * i]).abs())
                    .fold(0.0, f64::max);
                assert!(
                    err <= 1e-3 * (hi - lo),
                    "{shape} demo {k} dof {d}: err {err}, range {}",
                    hi - lo
                );
                worst = worst.max(err / (hi - lo));
            }
        }
    }
    eprintln!("worst integrator error at default dt: {worst:.3e} of the range");
}
