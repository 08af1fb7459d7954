//! The step-over sweep (issue 24 item 5) through the CLI: `sdmp-sweep --target step.json
//! --model gait.json --arm examples/leg3.urdf`. Ten held-out heights spread over the gait
//! demos' range are cleared with the margin, re-measured on the **written** trajectory
//! with the planar FK of leg3.urdf's numbers (`tests/common/leg3.rs`, not the library's);
//! every returned gait meets the smoothness bars; a height above the demos' reach exits 2
//! saying why; a step target with a discrete model is exit 1.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use sdmp::io::{target, target_file};
use sdmp::rhythmic::{self, RhythmicConfig};
use sdmp::smoothness;

use crate::common::{self, leg3::planar};

/// The margin of every target here, m.
const MARGIN: f64 = 0.01;
/// The band of the gait manifest (`band`), m.
const BAND: [f64; 2] = [0.0, 0.1];

/// The gait model, learned once from examples/demos/gait with the defaults and saved in a
/// temp folder: 50 periodic kernels of width factor 0.5 (`sdmp-sweep learn --rhythmic`).
/// With 40 kernels crossing at half height (the defaults before the step sweep) the
/// reproductions of the demos themselves measured jerk ripple 0.16-1.19 (median 0.86),
/// so none of its gaits could meet the 0.10 bar; these reproduce the walks as closely
/// (worst 0.51 % of a joint's range against 0.52 %), with peak q'' 1.01x the demos' (1.49x).
pub(crate) fn gait_model() -> &'static Path {
    static MODEL: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &MODEL
        .get_or_init(|| {
            let dir = tempfile::tempdir().unwrap();
            let demos = sdmp::io::demos::load(common::root().join("examples/demos/gait")).unwrap();
            let cfg = RhythmicConfig::default();
            let (model, _) = rhythmic::learn(&demos, &cfg).unwrap();
            let path = dir.path().join("gait.json");
            model.save(&path).unwrap();
            (dir, path)
        })
        .1
}

fn manifest() -> serde_json::Value {
    let text =
        std::fs::read_to_string(common::root().join("examples/demos/gait/manifest.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Runs the sweep for a height (the CSV goes to `<name>.csv`); returns (exit code,
/// stderr, result path).
fn sweep(dir: &Path, name: &str, height: f64, model: &Path) -> (Option<i32>, String, PathBuf) {
    let target = dir.join(format!("{name}.json"));
    std::fs::write(
        &target,
        format!(
            r#"{{"step_over": {{"height": {height}, "x": [{}, {}], "margin": {MARGIN}}}}}"#,
            BAND[0], BAND[1]
        ),
    )
    .unwrap();
    let out = dir.join(format!("{name}-result.json"));
    let csv = dir.join(format!("{name}.csv"));
    let o = common::bin()
        .args(["--target", target.to_str().unwrap()])
        .args(["--model", model.to_str().unwrap()])
        .args([
            "--arm",
            common::root().join("examples/leg3.urdf").to_str().unwrap(),
        ])
        .args(["--min-samples", "1024", "--out", out.to_str().unwrap()])
        .args(["--trajectory", csv.to_str().unwrap()])
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out,
    )
}

/// The columns of a CSV with a header: (names, rows).
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (head, rows)
}

/// The clearance over `BAND` of the samples from `from` on, re-measured with the planar
/// FK: the swing is the toe's forward speed (central differences over the measured
/// samples, one-sided at their ends) above 0.1 m/s; per sample the lowest point of the
/// segments knee-ankle, ankle-toe, ankle-heel, heel-toe over the band, minus `height`.
fn remeasure(t: &[f64], q: &[[f64; 3]], from: f64, height: f64) -> f64 {
    let k0 = t.iter().position(|&x| x >= from).unwrap();
    let (t, q) = (&t[k0..], &q[k0..]);
    let pts: Vec<[[f64; 2]; 4]> = q.iter().map(|q| planar(q)).collect();
    let n = t.len();
    let low = |a: [f64; 2], b: [f64; 2]| -> Option<f64> {
        // z along the segment at the clipped ends (z is linear in x along it).
        let (xa, xb) = (a[0].min(b[0]), a[0].max(b[0]));
        let (lo, hi) = (xa.max(BAND[0]), xb.min(BAND[1]));
        if lo > hi {
            return None;
        }
        if a[0] == b[0] {
            return Some(a[1].min(b[1]));
        }
        let z = |x: f64| a[1] + (x - a[0]) / (b[0] - a[0]) * (b[1] - a[1]);
        Some(z(lo).min(z(hi)))
    };
    let mut worst = f64::INFINITY;
    for k in 0..n {
        let (i, j) = (k.saturating_sub(1), (k + 1).min(n - 1));
        let v = (pts[j][2][0] - pts[i][2][0]) / (t[j] - t[i]);
        if v <= 0.1 {
            continue;
        }
        let [knee, ankle, toe, heel] = pts[k];
        for (a, b) in [(knee, ankle), (ankle, toe), (ankle, heel), (heel, toe)] {
            if let Some(z) = low(a, b) {
                worst = worst.min(z - height);
            }
        }
    }
    worst
}

/// The largest peak |q''| of the gait demos (SG second derivative of their positions,
/// the standing ramps and the files with an irregular interval left out), each scaled to
/// `period` (`(P_demo / P)^2`: a cycle's shape is the same at every period).
fn demos_peak_acceleration(period: f64) -> f64 {
    let man = manifest();
    let dir = common::root().join("examples/demos/gait");
    let mut peak: f64 = 0.0;
    for d in man["demos"].as_array().unwrap() {
        if d["irregular"] != "none" {
            continue;
        }
        let (_, rows) = read_csv(&dir.join(d["file"].as_str().unwrap()));
        let p = d["period"].as_f64().unwrap();
        let from = if d["standing_start"] == true { p } else { 0.0 };
        let rows: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] >= rows[0][0] + from).collect();
        let dt = (rows[rows.len() - 1][0] - rows[0][0]) / (rows.len() - 1) as f64;
        let pos: Vec<f64> = rows.iter().flat_map(|r| r[1..4].to_vec()).collect();
        let a = smoothness::demo_peak_acceleration(&pos, 3, dt).unwrap();
        peak = peak.max(a * (p / period).powi(2));
    }
    peak
}

#[test]
fn step_over_ten_held_out_heights_are_cleared_on_the_written_gait() {
    let man = manifest();
    let lows: Vec<f64> = man["demos"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["band_low"].as_f64().unwrap())
        .collect();
    let (lo, hi) = lows
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    assert_eq!(
        [man["band"][0].as_f64(), man["band"][1].as_f64()],
        [Some(BAND[0]), Some(BAND[1])]
    );
    let dir = tempfile::tempdir().unwrap();
    let model = gait_model();
    let t0 = std::time::Instant::now();
    let mut bars = None;
    for i in 0..10 {
        // Spread over the demos' clearances, the margin left under the highest.
        let h = lo + (i as f64 + 0.5) / 10.0 * (hi - MARGIN - lo);
        let (code, err, out) = sweep(dir.path(), &format!("h{i}"), h, model);
        assert_eq!(code, Some(0), "height {h}: {err}");
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert_eq!(r["met"], true, "{r}");
        let (head, rows) = read_csv(&dir.path().join(format!("h{i}.csv")));
        assert_eq!(head[..4], ["t", "hip", "knee", "ankle"]);
        assert_eq!(head[head.len() - 2..], ["phase", "period"]);
        let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        let q: Vec<[f64; 3]> = rows.iter().map(|r| [r[1], r[2], r[3]]).collect();
        let period = rows[0][head.len() - 1];
        assert_eq!(r["period"].as_f64(), Some(period));
        // The result measures from one period on; so does the re-measure.
        let from = t.iter().copied().find(|&x| x >= period - 1e-9).unwrap();
        assert_eq!(r["measured_from"].as_f64(), Some(from));
        let c = remeasure(&t, &q, from, h);
        let lib = r["best"]["measures"]["clearance"].as_f64().unwrap();
        assert!(
            (c - lib).abs() < 1e-9,
            "height {h}: re-measured {c} vs the result's {lib}"
        );
        assert!(c >= MARGIN, "height {h}: clearance {c} < margin {MARGIN}");
        // Smoothness bars on the written gait.
        let dt = t[1] - t[0];
        let pos: Vec<f64> = q.iter().flatten().copied().collect();
        let jerk = smoothness::jerk_figures(&pos, 3, dt).unwrap();
        // The discrete primitive's bar: acceleration ripple <= 0.10, of the written
        // velocities (tests/smoothness.rs).
        let vel: Vec<f64> = rows.iter().flat_map(|r| [r[4], r[5], r[6]]).collect();
        assert_eq!(head[4..7], ["hip_dot", "knee_dot", "ankle_dot"]);
        let acc = smoothness::measure(&vel, 3, dt).unwrap();
        assert!(
            acc.ripple <= 0.10,
            "height {h}: acceleration ripple {}",
            acc.ripple
        );
        let peak = smoothness::demo_peak_acceleration(&pos, 3, dt).unwrap();
        let demos = *bars.get_or_insert_with(|| demos_peak_acceleration(period));
        eprintln!(
            "height {h:.4} m: clearance {c:.5} m, naturalness {:.3} ({}), jerk ripple {:.4}, acceleration ripple {:.4}, peak q'' {peak:.2} ({:.2}x the demos' largest {demos:.2})",
            r["best"]["measures"]["naturalness"],
            r["best"]["stage"],
            jerk.ripple,
            acc.ripple,
            peak / demos
        );
        assert!(
            jerk.ripple <= 0.10,
            "height {h}: jerk ripple {}",
            jerk.ripple
        );
        assert!(
            peak <= 1.5 * demos,
            "height {h}: peak q'' {peak} > 1.5 x {demos}"
        );
    }
    eprintln!("10 sweeps in {:.2} s", t0.elapsed().as_secs_f64());
}

#[test]
fn step_over_above_the_demos_reach_exits_2_saying_why() {
    let dir = tempfile::tempdir().unwrap();
    let (code, err, out) = sweep(dir.path(), "high", 0.5, gait_model());
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("NOT CLEARED") && err.contains("highest clearance"),
        "{err}"
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(r["met"], false);
    let highest = r["highest_clearance"].as_f64().unwrap();
    assert!(highest < MARGIN, "{highest}");
    assert!(r["reason"].as_str().unwrap().contains("highest clearance"));
    // The written best is the f64 motion's own measure.
    let (head, rows) = read_csv(&dir.path().join("high.csv"));
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let q: Vec<[f64; 3]> = rows.iter().map(|r| [r[1], r[2], r[3]]).collect();
    let period = rows[0][head.len() - 1];
    let from = t.iter().copied().find(|&x| x >= period - 1e-9).unwrap();
    let c = remeasure(&t, &q, from, 0.5);
    let lib = r["best"]["measures"]["clearance"].as_f64().unwrap();
    assert!((c - lib).abs() < 1e-9, "{c} vs {lib}");
}

#[test]
fn step_over_wrong_model_kinds_are_exit_1_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let step = dir.path().join("step.json");
    std::fs::write(
        &step,
        r#"{"step_over": {"height": 0.05, "x": [0.0, 0.1], "margin": 0.01}}"#,
    )
    .unwrap();
    let out = dir.path().join("r.json");
    // The default (built-in, discrete) model.
    let o = common::bin()
        .args(["--target", step.to_str().unwrap(), "--arm"])
        .arg(common::root().join("examples/leg3.urdf"))
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("needs a rhythmic model") && e.contains("--model"),
        "{e}"
    );
    // A ball with the rhythmic model.
    let o = common::bin()
        .args(["--target"])
        .arg(common::root().join("examples/ball.json"))
        .args(["--model", gait_model().to_str().unwrap()])
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("needs a discrete model"), "{e}");
    // A step target with the built-in arm (not a leg).
    let o = common::bin()
        .args(["--target", step.to_str().unwrap()])
        .args(["--model", gait_model().to_str().unwrap()])
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("--arm") && e.contains("leg"), "{e}");
    assert!(!out.exists());
}

#[test]
fn step_over_and_discrete_target_files_read_by_kind() {
    let one = r#"{"step_over": {"height": 0.05, "x": [0.0, 0.1], "margin": 0.01}}"#;
    let f = target_file::parse_any(one, "s.json").unwrap();
    assert_eq!(
        f,
        target_file::TargetFile::Step(vec![sdmp::task::step_over::StepOver::new(
            0.05,
            [0.0, 0.1],
            0.01
        )
        .unwrap()])
    );
    let two = format!("[{one}, {}]", one.replace("0.05", "0.07"));
    let target_file::TargetFile::Step(s) = target_file::parse_any(&two, "s.json").unwrap() else {
        panic!("not read as step targets")
    };
    assert_eq!((s.len(), s[1].height), (2, 0.07));
    let e = target_file::parse_any(
        &two.replace("\"margin\": 0.01}}]", "\"margin\": -1}}]"),
        "s.json",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("\"[1].step_over.margin\""), "{e}");
    let ball = r#"{"ball": {"position": [0.1, 0.2, 0.3], "radius": 0.01}}"#;
    let mixed = format!("[{ball}, {one}]");
    let e = target_file::parse_any(&mixed, "m.json")
        .unwrap_err()
        .to_string();
    assert!(e.contains("\"[0]\"") && e.contains("not both"), "{e}");
    // A discrete file reads to exactly what the discrete reader gives, errors too.
    let d = target_file::parse_any(ball, "b.json").unwrap();
    assert_eq!(
        d,
        target_file::TargetFile::Discrete(target::parse_entries(ball, "b.json").unwrap())
    );
    for bad in ["{\"ball\": 3}", "[", "[]"] {
        assert_eq!(
            target_file::parse_any(bad, "b.json")
                .unwrap_err()
                .to_string(),
            target::parse_entries(bad, "b.json")
                .unwrap_err()
                .to_string()
        );
    }
}
