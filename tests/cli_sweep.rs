//! `sdmp-sweep` end to end on a synthetic demonstration folder (CPU backend, modest
//! sample counts): exit codes, result JSON, motion CSV, plots, many targets, determinism,
//! and a reported hit re-checked on the f64 reference path.

use std::path::{Path, PathBuf};
use std::process::Command;

use sdmp::arm::Arm;
use sdmp::task::{Ball, Target};

fn exe() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_sdmp-sweep"))
}

/// 12 smooth 4-DoF motions of the built-in arm, bent by three bump shapes.
fn write_demos(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    let qs = [0.3, 0.4, -0.5, 0.8];
    let qe = [1.4, 0.6, 0.6, 0.5];
    let mix = [
        [1.0, 0.3, 0.0],
        [0.2, 1.0, 0.4],
        [0.0, 0.5, 1.0],
        [0.6, 0.0, 0.8],
    ];
    let mut rng = sdmp::sweep::rng::Rng::new(3);
    for m in 0..12 {
        let a: Vec<f64> = (0..3).map(|_| 0.5 * (rng.uniform() - 0.5)).collect();
        let dur = 1.0 + 0.1 * (rng.uniform() - 0.5);
        let mut text = String::from("t,q1,q2,q3,q4\n");
        for i in 0..=200 {
            let t = dur * i as f64 / 200.0;
            let u = t / dur;
            let mj = 10.0 * u.powi(3) - 15.0 * u.powi(4) + 6.0 * u.powi(5);
            let pi = std::f64::consts::PI;
            let b = [
                (pi * u).sin().powi(2),
                (2.0 * pi * u).sin() * (pi * u).sin(),
                (pi * u).sin().powi(4),
            ];
            text.push_str(&t.to_string());
            for d in 0..4 {
                let v = qs[d]
                    + (qe[d] - qs[d]) * mj
                    + (0..3).map(|k| a[k] * mix[d][k] * b[k]).sum::<f64>();
                text.push_str(&format!(",{v}"));
            }
            text.push('\n');
        }
        std::fs::write(dir.join(format!("demo{m:02}.csv")), text).unwrap();
    }
}

struct Fixture {
    _tmp: tempfile::TempDir,
    root: PathBuf,
    demos: PathBuf,
}

fn fixture() -> Fixture {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().to_path_buf();
    let demos = root.join("demos");
    write_demos(&demos);
    Fixture {
        _tmp: tmp,
        root,
        demos,
    }
}

/// A ball on the tip path of the demos' mean style (reachable with a natural style).
fn reachable_ball(f: &Fixture) -> [f64; 3] {
    let demos = sdmp::io::demos::load(&f.demos).unwrap();
    let model = sdmp::learn::learn(&demos, &sdmp::learn::LearnConfig::default())
        .unwrap()
        .0;
    let setup = sdmp::sweep::default_setup(&model).unwrap();
    let j = model.n_styles();
    let mean: Vec<f64> = (0..j)
        .map(|i| model.styles.iter().map(|s| s[i]).sum::<f64>() / model.styles.len() as f64)
        .collect();
    let m = sdmp::measure::motion(&model, &Arm::builtin(), &setup, &mean).unwrap();
    m.tip[m.tip.len() / 2]
}

fn run(f: &Fixture, args: &[&str]) -> (i32, String, serde_json::Value) {
    let out = f.root.join("result.json");
    let mut all: Vec<&str> = vec![
        "--demos",
        f.demos.to_str().unwrap(),
        "--backend",
        "cpu",
        "--rounds",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    if !args.contains(&"--samples") {
        all.extend(["--samples", "4096"]);
    }
    all.extend(args);
    let o = Command::new(exe()).args(&all).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    let json = std::fs::read_to_string(&out)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(serde_json::Value::Null);
    let _ = std::fs::remove_file(&out);
    (o.status.code().unwrap_or(-1), stderr, json)
}

#[test]
fn hit_writes_result_csv_and_plots_and_is_confirmed_on_the_reference() {
    let f = fixture();
    let c = reachable_ball(&f);
    let target = f.root.join("ball.json");
    std::fs::write(
        &target,
        format!(
            r#"{{"ball": {{"position": [{}, {}, {}], "radius": 0.02}}}}"#,
            c[0], c[1], c[2]
        ),
    )
    .unwrap();
    let csv = f.root.join("best.csv");
    let png = f.root.join("best.png");
    let (code, stderr, r) = run(
        &f,
        &[
            "--target",
            target.to_str().unwrap(),
            "--trajectory",
            csv.to_str().unwrap(),
            "--plot",
            png.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains("HIT"), "summary on stderr: {stderr}");
    assert_eq!(r["met"], true);
    assert_eq!(r["format_version"], 1);
    assert_eq!(r["backend"]["backend"], "cpu");
    assert_eq!(r["seed"], 1);
    let names: Vec<&str> = r["stages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["cover", "refine", "polish"]);
    // 4096 cover styles (a fixed cover: --samples is the adaptive minimum) and the 12
    // demos' own styles (the warm start).
    assert_eq!(r["stages"][0]["rollouts"], 4096 + 12);
    let miss = r["best"]["measures"]["miss_distance"].as_f64().unwrap();
    assert!(miss <= 0.02, "miss {miss} (radius 2 cm)");
    assert!(!r["top"].as_array().unwrap().is_empty());
    assert!(r["model"].as_str().unwrap().contains("demos"));

    // The CSV: header and one row per sample; its tip passes within the radius.
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 4 + 4 + 4 + 6, "{header:?}");
    assert_eq!(
        &header[13..],
        ["tip_x", "tip_y", "tip_z", "elbow_x", "elbow_y", "elbow_z"]
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(
        rows.len(),
        r["setup"]["steps"].as_u64().unwrap() as usize + 1
    );
    let best_csv = rows
        .iter()
        .map(|row| {
            ((row[13] - c[0]).powi(2) + (row[14] - c[1]).powi(2) + (row[15] - c[2]).powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        (best_csv - miss).abs() < 1e-9,
        "csv {best_csv} vs json {miss}"
    );

    // Re-roll the reported style on the f64 reference path (independently learned model).
    let demos = sdmp::io::demos::load(&f.demos).unwrap();
    let model = sdmp::learn::learn(&demos, &sdmp::learn::LearnConfig::default())
        .unwrap()
        .0;
    let setup = sdmp::sweep::default_setup(&model).unwrap();
    let style: Vec<f64> = r["best"]["style"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let m = sdmp::measure::motion(&model, &Arm::builtin(), &setup, &style).unwrap();
    let o = Target::Ball(Ball {
        position: c,
        radius: 0.02,
        window: None,
        hit_velocity: None,
        track: None,
        racket: None,
    })
    .evaluate(&m.trajectory.t, &m.elbow, &m.tip);
    assert!(o.measure <= 0.02 && o.met, "reference miss {}", o.measure);

    // The PNG exists and is a PNG.
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.len() > 1000 && bytes.starts_with(&[0x89, b'P', b'N', b'G']));
}

#[test]
fn unreachable_ball_exits_2_with_the_true_distance_and_many_targets_give_many_results() {
    let f = fixture();
    let c = reachable_ball(&f);
    let targets = f.root.join("targets.json");
    std::fs::write(
        &targets,
        format!(r#"[{{"ball": {{"position": [{}, {}, {}], "radius": 0.02}}}}, {{"ball": {{"position": [3.0, 0.0, 0.0], "radius": 0.02}}}}]"#, c[0], c[1], c[2]),
    )
    .unwrap();
    let svg = f.root.join("p.svg");
    let (code, stderr, r) = run(
        &f,
        &[
            "--targets",
            targets.to_str().unwrap(),
            "--plot",
            svg.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 2, "{stderr}");
    let arr = r.as_array().expect("an array for several targets");
    assert_eq!(arr.len(), 2);
    assert_eq!(arr[0]["met"], true);
    let far = &arr[1];
    assert_eq!(far["met"], false);
    assert_eq!(far["reachable"], false);
    assert_eq!(far["best"]["measures"]["hit"], false);
    // (the miss distance of an out-of-reach ball is checked once, in tests/sweep_builtin.rs)
    assert!(far["best"]["measures"]["miss_distance"].as_f64().unwrap() > 2.0);
    assert!(stderr.contains("out of reach"), "{stderr}");
    assert!(f.root.join("p-1.svg").exists() && f.root.join("p-2.svg").exists());
    let svg_text = std::fs::read_to_string(f.root.join("p-1.svg")).unwrap();
    assert!(svg_text.contains("<svg") && svg_text.contains("joint angles"));
}

#[test]
fn same_seed_same_answer_and_bad_input_exits_1() {
    let f = fixture();
    let c = reachable_ball(&f);
    let target = f.root.join("ball.json");
    std::fs::write(
        &target,
        format!(
            r#"{{"ball": {{"position": [{}, {}, {}], "radius": 0.02}}}}"#,
            c[0] + 0.01,
            c[1],
            c[2]
        ),
    )
    .unwrap();
    let (c1, _, a) = run(
        &f,
        &[
            "--target",
            target.to_str().unwrap(),
            "--seed",
            "5",
            "--quiet",
        ],
    );
    let (c2, e2, b) = run(
        &f,
        &[
            "--target",
            target.to_str().unwrap(),
            "--seed",
            "5",
            "--quiet",
        ],
    );
    assert_eq!(c1, c2);
    assert_eq!(a["best"]["style"], b["best"]["style"]);
    assert!(e2.is_empty(), "--quiet prints nothing: {e2}");

    let bad = f.root.join("bad.json");
    std::fs::write(
        &bad,
        r#"{"ball": {"position": [0.4, 0.0, -0.3], "radius": -1}}"#,
    )
    .unwrap();
    let (code, stderr, _) = run(&f, &["--target", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(stderr.contains("radius"), "{stderr}");
    let (code, stderr, _) = run(
        &f,
        &["--target", target.to_str().unwrap(), "--plot", "x.gif"],
    );
    assert_eq!(code, 1);
    assert!(stderr.contains("--plot"), "{stderr}");
    let (code, stderr, _) = run(
        &f,
        &["--target", target.to_str().unwrap(), "--samples", "0"],
    );
    assert_eq!(code, 1);
    assert!(stderr.contains("--samples"), "{stderr}");
    let (code, stderr, _) = run(&f, &[]);
    assert_eq!(code, 1);
    assert!(stderr.contains("--target"), "{stderr}");
    // A usage error is bad input too (exit 1, not clap's 2, which means "not met").
    let (code, _, _) = run(
        &f,
        &["--target", target.to_str().unwrap(), "--no-such-flag"],
    );
    assert_eq!(code, 1);
}

#[test]
fn default_command_with_no_other_files_learns_the_builtin_swing_set() {
    // Run from the repository root (cargo sets the integration tests' working directory
    // there), so examples/demos/swing is found like a user in a checkout would.
    let tmp = tempfile::tempdir().unwrap();
    let target = tmp.path().join("ball.json");
    // Midway between two neighbouring demonstrated balls of the built-in set.
    let man: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/demos/swing/manifest.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let (a, b) = (&man["demos"][6]["ball"], &man["demos"][7]["ball"]);
    let c: Vec<f64> = (0..3)
        .map(|i| 0.5 * (a[i].as_f64().unwrap() + b[i].as_f64().unwrap()))
        .collect();
    std::fs::write(
        &target,
        format!(
            r#"{{"ball": {{"position": [{}, {}, {}], "radius": 0.02}}}}"#,
            c[0], c[1], c[2]
        ),
    )
    .unwrap();
    let out = tmp.path().join("r.json");
    let o = Command::new(exe())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "--target",
            target.to_str().unwrap(),
            "--backend",
            "cpu",
            "--samples",
            "8192",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert!(
        r["model"].as_str().unwrap().contains("swing"),
        "{}",
        r["model"]
    );
    assert!(r["arm"].as_str().unwrap().contains("built-in"));
    // The most natural hit: within the radius (2 cm).
    assert!(r["best"]["measures"]["miss_distance"].as_f64().unwrap() <= 0.02);
}

#[test]
fn a_saved_model_is_used_with_model_and_results_name_it() {
    let f = fixture();
    let c = reachable_ball(&f);
    let demos = sdmp::io::demos::load(&f.demos).unwrap();
    let model = sdmp::learn::learn(&demos, &sdmp::learn::LearnConfig::default())
        .unwrap()
        .0;
    let mp = f.root.join("model.json");
    model.save(&mp).unwrap();
    let target = f.root.join("ball.json");
    std::fs::write(
        &target,
        format!(
            r#"{{"ball": {{"position": [{}, {}, {}], "radius": 0.02}}}}"#,
            c[0], c[1], c[2]
        ),
    )
    .unwrap();
    let out = f.root.join("r.json");
    let o = Command::new(exe())
        .args([
            "sweep",
            "--target",
            target.to_str().unwrap(),
            "--model",
            mp.to_str().unwrap(),
            "--backend",
            "cpu",
            "--samples",
            "2048",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(r["model"].as_str().unwrap(), mp.to_str().unwrap());
    assert_eq!(r["met"], true);
    // --model and --demos together are refused.
    let o = Command::new(exe())
        .args([
            "--target",
            target.to_str().unwrap(),
            "--model",
            mp.to_str().unwrap(),
            "--demos",
            f.demos.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
}
