//! The 3-D page of a step-over sweep plays the gait's cycles (issue 24 item 7): the sweep's
//! `--view` and `sdmp-sweep view` of its result write the same page, and the page draws
//! the motion the **written** trajectory holds, checked with leg3.urdf's planar FK
//! (`tests/common/leg3.rs`, not the library's): every frame's knee, ankle, toe and heel,
//! the cycles (period, count, the unmeasured first), the swing samples by the measure's
//! own rule re-applied to the CSV, and the lowest pass over the obstacle. The chromium test
//! in `tests/view.rs` plays the same page in a browser. The sweep's `--plot` names the leg's
//! parts and marks the lowest pass at its recorded time.

use std::path::PathBuf;
use std::sync::OnceLock;

use serde_json::Value;

use crate::common::{self, leg3::planar};

/// One step sweep with `--view` and `--trajectory`, shared by the tests here and the
/// chromium test.
pub struct StepRun {
    _dir: tempfile::TempDir,
    /// The sweep's result.
    pub result: PathBuf,
    /// The sweep's `--view` page.
    pub html: PathBuf,
    /// The `--trajectory` CSV.
    pub csv: PathBuf,
    /// `sdmp-sweep view RESULT --out` of the result.
    pub reviewed: PathBuf,
    /// The sweep's `--plot` (SVG).
    pub svg: PathBuf,
}

/// The height of the obstacle here, m (inside the gait demos' range).
const HEIGHT: f64 = 0.05;

pub fn step_run() -> &'static StepRun {
    static RUN: OnceLock<StepRun> = OnceLock::new();
    RUN.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let d = tmp.path();
        let target = d.join("step.json");
        std::fs::write(
            &target,
            format!(r#"{{"step_over": {{"height": {HEIGHT}, "x": [0.0, 0.1], "margin": 0.01}}}}"#),
        )
        .unwrap();
        let r = StepRun {
            result: d.join("r.json"),
            html: d.join("gait.html"),
            csv: d.join("gait.csv"),
            reviewed: d.join("again.html"),
            svg: d.join("gait.svg"),
            _dir: tmp,
        };
        let leg = common::root().join("examples/leg3.urdf");
        let o = common::bin()
            .args(["--target", target.to_str().unwrap()])
            .args(["--model", crate::step_sweep::gait_model().to_str().unwrap()])
            .args(["--arm", leg.to_str().unwrap()])
            .args(["--min-samples", "1024", "--quiet"])
            .args(["--out", r.result.to_str().unwrap()])
            .args(["--trajectory", r.csv.to_str().unwrap()])
            .args(["--view", r.html.to_str().unwrap()])
            .args(["--plot", r.svg.to_str().unwrap()])
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let o = common::bin()
            .args(["view", r.result.to_str().unwrap()])
            .args(["--out", r.reviewed.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        r
    })
}

/// The data a page embeds.
pub fn page_data(html: &std::path::Path) -> Value {
    let page = std::fs::read_to_string(html).unwrap();
    let tag = "<script id=\"sdmp-data\" type=\"application/json\">";
    let a = page.find(tag).unwrap() + tag.len();
    let b = a + page[a..].find("</script>").unwrap();
    serde_json::from_str(&page[a..b].replace("<\\/", "</")).unwrap()
}

/// The CSV's times and (hip, knee, ankle) postures.
pub fn gait_csv(r: &StepRun) -> (Vec<f64>, Vec<[f64; 3]>) {
    let text = std::fs::read_to_string(&r.csv).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (t, h, k, a) = (col("t"), col("hip"), col("knee"), col("ankle"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (
        rows.iter().map(|r| r[t]).collect(),
        rows.iter().map(|r| [r[h], r[k], r[a]]).collect(),
    )
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn the_step_page_draws_the_written_gait_cycle_by_cycle() {
    let r = step_run();
    assert_eq!(
        std::fs::read(&r.html).unwrap(),
        std::fs::read(&r.reviewed).unwrap(),
        "the sweep's --view and `view` of its result differ"
    );
    let res: Value = serde_json::from_str(&std::fs::read_to_string(&r.result).unwrap()).unwrap();
    let data = page_data(&r.html);
    let tg = &data["targets"][0];
    assert_eq!(tg["target"]["kind"], "step");
    assert_eq!(f(&tg["target"]["height"]), HEIGHT);
    let (t, q) = gait_csv(r);
    let n = t.len();
    let times = tg["times"].as_array().unwrap();
    // Every sample is a frame (n < MAX_FRAMES), at the CSV's times.
    assert_eq!(times.len(), n);
    for (k, v) in times.iter().enumerate() {
        assert!((f(v) - (t[k] - t[0])).abs() < 1e-6, "frame {k}");
    }

    // The cycles: the period, the count and the first measured time the result records.
    let (period, cycles) = (f(&res["period"]), f(&res["cycles"]));
    let cy = &tg["cycle"];
    assert!((f(&cy["period"]) - period).abs() < 1e-6, "{cy}");
    assert!((f(&cy["count"]) - cycles).abs() < 1e-3, "{cy}");
    assert!((f(&cy["measuredFrom"]) - f(&res["measured_from"])).abs() < 1e-6);
    assert!(
        (t[n - 1] - t[0] - cycles * period).abs() <= f(&res["dt"]),
        "the page plays {} s, the gait is {cycles} cycles of {period} s",
        t[n - 1] - t[0]
    );

    // Every frame's leg, against the planar FK of the written postures: the page's
    // points are rounded to 0.1 mm, so each lies within 0.05 mm (1e-4 m with margin).
    let p = tg["pointCount"].as_u64().unwrap() as usize;
    let pts = tg["points"].as_array().unwrap();
    let heel = tg["heel"].as_array().unwrap();
    let at = |a: &[Value], i: usize| [f(&a[3 * i]), f(&a[3 * i + 1]), f(&a[3 * i + 2])];
    let mut worst: f64 = 0.0;
    for (k, qk) in q.iter().enumerate() {
        let [knee, ankle, toe, hl] = planar(qk);
        let frame: Vec<[f64; 3]> = (0..p).map(|i| at(pts, k * p + i)).collect();
        let near = |w: [f64; 2]| {
            frame
                .iter()
                .map(|c| (c[0] - w[0]).hypot(c[2] - w[1]).max(c[1].abs()))
                .fold(f64::INFINITY, f64::min)
        };
        let e = near(knee).max(near(ankle)).max({
            let c = frame[p - 1];
            (c[0] - toe[0]).hypot(c[2] - toe[1])
        });
        let h = at(heel, k);
        worst = worst.max(e).max((h[0] - hl[0]).hypot(h[2] - hl[1]));
    }
    assert!(
        worst < 1e-4,
        "a frame's leg is {worst} m from the planar FK"
    );

    // The swing samples: the toe's forward speed by central differences over the
    // measured samples (one-sided at their ends) above 0.1 m/s, none in the first cycle.
    let from = f(&res["measured_from"]);
    let k0 = t.iter().position(|&x| x >= from - 1e-9).unwrap();
    let toe: Vec<f64> = q.iter().map(|q| planar(q)[2][0]).collect();
    let swing: Vec<u64> = tg["swing"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    for k in 0..n {
        let want = k >= k0 && {
            let (i, j) = (k.saturating_sub(1).max(k0), (k + 1).min(n - 1));
            (toe[j] - toe[i]) / (t[j] - t[i]) > 0.1
        };
        assert_eq!(swing[k] == 1, want, "sample {k} (t = {})", t[k]);
    }
    let counted = swing.iter().filter(|&&s| s == 1).count() as u64;
    assert_eq!(
        counted,
        res["best"]["measures"]["swing_samples"].as_u64().unwrap()
    );
    // Swings in every measured cycle, none before.
    for c in 1..cycles as usize {
        let (a, b) = (c as f64 * period, (c + 1) as f64 * period);
        assert!(
            (0..n).any(|k| swing[k] == 1 && t[k] >= a && t[k] < b),
            "no swing drawn in cycle {}",
            c + 1
        );
    }

    // The lowest pass: at the recorded time, the recorded clearance, a swing sample.
    let m = &res["best"]["measures"];
    let hit = &tg["hit"];
    assert!(
        (f(&hit["measure"]) - f(&m["clearance"])).abs() < 1e-6,
        "{hit}"
    );
    assert!(
        (f(&hit["time"]) - (f(&m["time"]) - t[0])).abs() < 1e-6,
        "{hit}"
    );
    assert!((f(&hit["point"][2]) - HEIGHT - f(&m["clearance"])).abs() < 1e-4);
    assert!((f(&hit["point"][0]) - f(&m["x"])).abs() < 1e-4);
    assert_eq!(swing[hit["frame"].as_u64().unwrap() as usize], 1);
    // The demonstrations' toe paths, one per walk of the model.
    let model: Value =
        serde_json::from_str(&std::fs::read_to_string(crate::step_sweep::gait_model()).unwrap())
            .unwrap();
    assert_eq!(
        tg["demos"].as_array().unwrap().len(),
        model["demos"].as_array().unwrap().len()
    );
}

#[test]
fn the_step_plot_names_the_legs_parts_and_the_lowest_pass() {
    let r = step_run();
    let res: Value = serde_json::from_str(&std::fs::read_to_string(&r.result).unwrap()).unwrap();
    let svg = std::fs::read_to_string(&r.svg).unwrap();
    let time = f(&res["best"]["measures"]["time"]);
    for label in [
        "toe path".to_string(),
        "thigh at least clearance".into(),
        "shank and foot at least clearance".into(),
        format!("least clearance, t = {time:.3} s"),
        "obstacle box, margin dashed".into(),
        "demonstrations".into(),
        "knee".into(),
        "ankle".into(),
    ] {
        assert!(svg.contains(&label), "no `{label}` in the step plot");
    }
    // An arm's names are not used for a leg.
    assert!(!svg.contains("forearm") && !svg.contains("upper arm") && !svg.contains("tip path"));
}
