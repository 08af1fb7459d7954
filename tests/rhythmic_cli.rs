//! `sdmp-sweep learn --rhythmic`, `rollout` and `style --json` on synthetic walks, and
//! each command's refusal of a model of the wrong kind.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::rhythmic::{demos_of, walks, JOINTS};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sdmp-sweep"))
}

fn run(args: &[&str]) -> std::process::Output {
    bin().args(args).output().unwrap()
}

fn ok(o: &std::process::Output) -> String {
    assert!(
        o.status.success(),
        "stdout: {}\nstderr: {}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn fails(o: &std::process::Output) -> String {
    assert_eq!(
        o.status.code(),
        Some(1),
        "stdout: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The walks as CSV files `t,hip,knee,ankle` in `dir`.
fn write_demos(dir: &Path) -> PathBuf {
    let demos = dir.join("gait");
    std::fs::create_dir_all(&demos).unwrap();
    for d in demos_of(&walks()).demos() {
        let mut text = format!("t,{}\n", JOINTS.join(","));
        for (c, t) in d.times().iter().enumerate() {
            let p = d.position(c);
            text.push_str(&format!("{t},{},{},{}\n", p[0], p[1], p[2]));
        }
        std::fs::write(demos.join(format!("{}.csv", d.name())), text).unwrap();
    }
    demos
}

/// The rows of a CSV with a header.
fn rows(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().split(',').map(String::from).collect();
    (
        head,
        lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect(),
    )
}

#[test]
fn learn_rollout_and_style_of_a_rhythmic_model() {
    let dir = tempfile::tempdir().unwrap();
    let demos = write_demos(dir.path());
    let model = dir.path().join("gait.json");
    let out = ok(&run(&[
        "learn",
        "--demos",
        demos.to_str().unwrap(),
        "--rhythmic",
        "--out",
        model.to_str().unwrap(),
    ]));
    for needle in [
        "period (s)",
        "phase (rad)",
        "cycles",
        "singular spectrum",
        "chosen J",
        "walk00",
        "% range",
    ] {
        assert!(out.contains(needle), "{needle} missing from\n{out}");
    }
    let text = std::fs::read_to_string(&model).unwrap();
    assert!(text.contains("\"kind\": \"rhythmic\""));
    let m = sdmp::rhythmic::RhythmicModel::load(&model).unwrap();
    let style: Vec<String> = m.styles[3].iter().map(|v| v.to_string()).collect();
    let csv = dir.path().join("walk.csv");
    ok(&run(&[
        "rollout",
        "--model",
        model.to_str().unwrap(),
        "--style",
        &style.join(","),
        "--period",
        "1.2",
        "--cycles",
        "4",
        "--phase",
        "0.5",
        "--out",
        csv.to_str().unwrap(),
    ]));
    let (head, data) = rows(&csv);
    assert!(
        head.contains(&"phase".to_string()) && head.contains(&"hip_ddot".to_string()),
        "{head:?}"
    );
    let dt = data[1][0] - data[0][0];
    let end = data.last().unwrap()[0];
    assert!(
        (end - 4.8).abs() < 0.5 * dt,
        "{} samples, last at {end} s",
        data.len()
    );
    // its style, period and phase, inferred back
    let s = ok(&run(&[
        "style",
        "--model",
        model.to_str().unwrap(),
        "--motion",
        csv.to_str().unwrap(),
        "--json",
    ]));
    let v: serde_json::Value = serde_json::from_str(s.trim()).unwrap();
    let period = v["period"].as_f64().unwrap();
    let phase = v["phase"].as_f64().unwrap();
    assert!((period - 1.2).abs() < 2e-3, "{v}");
    assert!((phase - 0.5).abs() < 0.02, "{v}");
    let inferred: Vec<f64> = v["style"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let dist = inferred
        .iter()
        .zip(&m.styles[3])
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    let norm = m.styles[3].iter().map(|a| a * a).sum::<f64>().sqrt();
    eprintln!(
        "style inferred back within {:.3} % of its norm; period {period}, phase {phase}",
        100.0 * dist / norm
    );
    assert!(dist < 0.01 * norm);
    // from a posture off the cycle, with a filtered style change and a period change
    let other: Vec<String> = m.styles[8].iter().map(|v| v.to_string()).collect();
    let start: Vec<String> = m.anchor.iter().map(|v| v.to_string()).collect();
    ok(&run(&[
        "rollout",
        "--model",
        model.to_str().unwrap(),
        "--keyframe",
        &format!("1:{}", style.join(",")),
        "--keyframe",
        &format!("2.2:{}", other.join(",")),
        "--style-filter",
        "0.1",
        "--period-keyframe",
        "2:1.2",
        "--period-keyframe",
        "3:1.0",
        "--cycles",
        "5",
        "--start",
        &start.join(","),
        "--out",
        csv.to_str().unwrap(),
    ]));
    // wrong kinds and wrong flags
    let e = fails(&run(&[
        "rollout",
        "--model",
        model.to_str().unwrap(),
        "--style",
        &style.join(","),
        "--goal",
        "0,0,0",
        "--out",
        csv.to_str().unwrap(),
    ]));
    assert!(e.contains("--goal") && e.contains("rhythmic"), "{e}");
    let e = fails(&run(&[
        "eval",
        "--model",
        model.to_str().unwrap(),
        "--style",
        &style.join(","),
        "--target",
        "examples/ball.json",
    ]));
    assert!(e.contains("rhythmic model"), "{e}");
    let swing = dir.path().join("swing.json");
    ok(&run(&[
        "learn",
        "--demos",
        "examples/demos/swing",
        "--out",
        swing.to_str().unwrap(),
    ]));
    let e = fails(&run(&[
        "rollout",
        "--model",
        swing.to_str().unwrap(),
        "--style",
        "0.1,0.1,0.1",
        "--period",
        "1",
        "--out",
        csv.to_str().unwrap(),
    ]));
    assert!(e.contains("--period") && e.contains("discrete"), "{e}");
    // the discrete model's style --json
    let first = std::fs::read_dir("examples/demos/swing")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .min()
        .unwrap();
    let s = ok(&run(&[
        "style",
        "--model",
        swing.to_str().unwrap(),
        "--motion",
        first.to_str().unwrap(),
        "--json",
    ]));
    let v: serde_json::Value = serde_json::from_str(s.trim()).unwrap();
    assert!(v["style"].is_array() && v.get("period").is_none(), "{v}");
}
