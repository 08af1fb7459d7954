//! The step_over task (issue 24): the measure on analytic cases, on examples/leg3.urdf's
//! FK, on the gait demonstrations against their manifest, and the target JSON.

use sdmp::arm::Arm;
use sdmp::io::target_step;
use sdmp::task::step_over::{self, Body, Leg, LegPoints, StepOver};
use std::path::{Path, PathBuf};

use crate::common::leg3::planar;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn leg3() -> Arm {
    Arm::from_urdf_file(root().join("examples/leg3.urdf"), None, None).unwrap()
}

fn pts(knee: [f64; 2], ankle: [f64; 2], toe: [f64; 2], heel: [f64; 2]) -> LegPoints {
    let p = |a: [f64; 2]| [a[0], 0.0, a[1]];
    LegPoints {
        knee: p(knee),
        ankle: p(ankle),
        toe: p(toe),
        heel: p(heel),
    }
}

#[test]
fn a_sloping_shank_over_the_band_and_the_swing_gate() {
    // The shank from (-0.2, 0.5) to (0.2, 0.1) crosses x 0..0.1 between u = 1/2 (z 0.3)
    // and u = 3/4 (z 0.2); the foot lies in front of the band (x 0.15..0.35).
    let s = StepOver::new(0.15, [0.0, 0.1], 0.02).unwrap();
    let p = pts([-0.2, 0.5], [0.2, 0.1], [0.35, 0.05], [0.15, 0.05]);
    let (z, body, x) = step_over::sample_low(&p, s.x).unwrap();
    assert!(
        (z - 0.2).abs() < 1e-12 && (x - 0.1).abs() < 1e-12,
        "{z} {x}"
    );
    assert_eq!(body, Body::Shank);
    // A motion: the same shape moving forward at 1 m/s (swing); then backward (stance),
    // where nothing counts.
    let shift = |p: LegPoints, dx: f64, dz: f64| {
        let m = |a: [f64; 3]| [a[0] + dx, a[1], a[2] + dz];
        LegPoints {
            knee: m(p.knee),
            ankle: m(p.ankle),
            toe: m(p.toe),
            heel: m(p.heel),
        }
    };
    let times = [0.0, 0.01, 0.02];
    let fwd: Vec<LegPoints> = (0..3).map(|k| shift(p, 0.01 * k as f64, 0.0)).collect();
    let c = step_over::clearance(&s, &times, &fwd);
    assert_eq!(c.swing_samples, 3);
    // Shifted by dx the shank's low end over the band is at x 0.1, z 0.2 + dx: sample 0.
    assert_eq!(c.index, Some(0));
    assert!((c.clearance - 0.05).abs() < 1e-12, "{}", c.clearance);
    assert!(c.met && c.body == Some(Body::Shank));
    let back: Vec<LegPoints> = (0..3).map(|k| shift(p, -0.01 * k as f64, 0.0)).collect();
    let c = step_over::clearance(&s, &times, &back);
    assert_eq!((c.swing_samples, c.index), (0, None));
    assert_eq!(c.clearance, f64::INFINITY);
    assert!(c.time.is_nan() && c.met);
    // A vertical shank inside the band: its lower end; a flat foot under it is lower.
    let v = pts([0.05, 0.5], [0.05, 0.1], [0.2, 0.03], [0.0, 0.03]);
    let (z, body, _) = step_over::sample_low(&v, s.x).unwrap();
    assert!((z - 0.03).abs() < 1e-12 && body == Body::Foot);
    let v = pts([0.05, 0.5], [0.05, 0.1], [0.3, 0.05], [0.15, 0.05]);
    let (z, body, x) = step_over::sample_low(&v, s.x).unwrap();
    // The foot's edge ankle -> heel crosses x 0.1 at z 0.1 - (0.05/0.1) 0.05 = 0.075.
    assert!(
        (z - 0.075).abs() < 1e-12 && body == Body::Foot && (x - 0.1).abs() < 1e-12,
        "{z} {x}"
    );
}

#[test]
fn leg_points_are_the_planar_fk_heel_included() {
    let arm = leg3();
    let leg = Leg::from_arm(&arm).unwrap();
    assert_eq!((leg.knee, leg.ankle), (1, 2));
    let mut worst = 0.0f64;
    for i in 0..100 {
        let f = i as f64 / 100.0;
        let q = [
            -0.4 + 1.2 * f,
            1.4 * (5.0 * f).sin().abs(),
            -0.3 + 0.6 * (3.0 * f).cos(),
        ];
        let p = leg.points(&arm, &q);
        let mine = planar(&q);
        for (lib, m) in [
            (p.knee, mine[0]),
            (p.ankle, mine[1]),
            (p.toe, mine[2]),
            (p.heel, mine[3]),
        ] {
            worst = worst
                .max((lib[0] - m[0]).abs())
                .max(lib[1].abs())
                .max((lib[2] - m[1]).abs());
        }
    }
    assert!(worst < 1e-12, "{worst:e}");
    let arm4 = Arm::builtin();
    let e = Leg::from_arm(&arm4).unwrap_err().to_string();
    assert!(e.contains("knee") && e.contains("shoulder_flexion"), "{e}");
}

#[test]
fn a_straight_shank_with_a_flat_foot_swinging_forward() {
    // q = (th, th, 0): the shank vertical, the foot flat at z = 0.44 (1 - cos th); the toe
    // moves forward at 0.44 cos th m/s (th = 0.1 + t), so every sample is in the swing. The
    // band x 0.1..0.2 is under the foot (heel x = 0.44 sin th - 0.05 < 0.1 < 0.2 < toe).
    let arm = leg3();
    let leg = Leg::from_arm(&arm).unwrap();
    let times: Vec<f64> = (0..=20).map(|k| k as f64 * 0.01).collect();
    let q: Vec<Vec<f64>> = times.iter().map(|t| vec![0.1 + t, 0.1 + t, 0.0]).collect();
    let s = StepOver::new(0.0, [0.1, 0.2], 0.001).unwrap();
    let c = step_over::measure(&s, &leg, &arm, &times, &q).unwrap();
    let expect = 0.44 * (1.0 - 0.1f64.cos());
    assert_eq!(
        (c.index, c.body, c.swing_samples),
        (Some(0), Some(Body::Foot), 21)
    );
    assert!(
        (c.clearance - expect).abs() < 1e-12,
        "{} vs {expect}",
        c.clearance
    );
    assert!(c.met);
    let s = StepOver::new(0.01, [0.1, 0.2], 0.0).unwrap();
    let c = step_over::measure(&s, &leg, &arm, &times, &q).unwrap();
    assert!(!c.met && (c.clearance - (expect - 0.01)).abs() < 1e-12);
    // Bad input is an error, not a panic.
    assert!(step_over::measure(&s, &leg, &arm, &times[..3], &q).is_err());
    let mut bad = q.clone();
    bad[4].pop();
    let e = step_over::measure(&s, &leg, &arm, &times, &bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("sample 4"), "{e}");
    let mut t2 = times.clone();
    t2[7] = t2[6];
    assert!(step_over::measure(&s, &leg, &arm, &t2, &q).is_err());
}

fn read_walk(path: &Path) -> (Vec<f64>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,hip,knee,ankle"));
    let (mut t, mut q) = (Vec::new(), Vec::new());
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        t.push(v[0]);
        q.push(v[1..].to_vec());
    }
    (t, q)
}

#[test]
fn the_gait_demos_clearance_and_step_height_match_their_manifest() {
    // The manifest's band_low and step_height are the demonstrator's own planar FK on the
    // noise-free paths; re-measured here by the library on the written (encoder) samples.
    // 2 mm: the encoder noise (sd 0.1 mrad) moves the foot by < 0.3 mm; the rest is the
    // swing gate's edge samples (the toe's speed by differences of noisy samples).
    let dir = root().join("examples/demos/gait");
    let man: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    let band = [
        man["band"][0].as_f64().unwrap(),
        man["band"][1].as_f64().unwrap(),
    ];
    let arm = leg3();
    let leg = Leg::from_arm(&arm).unwrap();
    let s = StepOver::new(0.0, band, 0.0).unwrap();
    let demos = man["demos"].as_array().unwrap();
    assert!(demos.len() >= 20);
    let mut worst = (0.0f64, 0.0f64);
    for d in demos {
        let (t, q) = read_walk(&dir.join(d["file"].as_str().unwrap()));
        let period = d["period"].as_f64().unwrap();
        let from = if d["standing_start"] == true {
            period
        } else {
            f64::NEG_INFINITY
        };
        let k0 = t.iter().position(|&x| x >= from).unwrap();
        let c = step_over::measure(&s, &leg, &arm, &t[k0..], &q[k0..]).unwrap();
        let db = c.clearance - d["band_low"].as_f64().unwrap();
        let points: Vec<LegPoints> = q[k0..].iter().map(|r| leg.points(&arm, r)).collect();
        let toe_x: Vec<f64> = points.iter().map(|p| p.toe[0]).collect();
        let swing = step_over::swing(&t[k0..], &toe_x, s.swing_speed);
        let top = points
            .iter()
            .zip(&swing)
            .filter(|(_, &w)| w)
            .map(|(p, _)| p.toe[2])
            .fold(f64::NEG_INFINITY, f64::max);
        let dh = top - d["step_height"].as_f64().unwrap();
        // The swing is about a third of the cycle (0.28..0.45 of the samples).
        let frac = c.swing_samples as f64 / points.len() as f64;
        assert!(
            (0.28..0.45).contains(&frac),
            "{}: swing fraction {frac}",
            d["file"]
        );
        worst = (worst.0.max(db.abs()), worst.1.max(dh.abs()));
    }
    assert!(
        worst.0 < 2e-3 && worst.1 < 2e-3,
        "band low / step height off by {worst:?} m"
    );
}

#[test]
fn step_over_json_reads_and_names_the_field() {
    let p = Path::new("step.json");
    let v: serde_json::Value =
        serde_json::from_str(r#"{"step_over": {"height": 0.12, "x": [0.0, 0.1], "margin": 0.02}}"#)
            .unwrap();
    let s = target_step::target(&v, p).unwrap();
    assert_eq!(s, StepOver::new(0.12, [0.0, 0.1], 0.02).unwrap());
    // Written back (serde) and read again: equal.
    let back = serde_json::json!({ "step_over": serde_json::to_value(&s).unwrap() });
    assert_eq!(target_step::target(&back, p).unwrap(), s);
    for (text, field, what) in [
        (
            r#"{"step_over": {"x": [0.0, 0.1]}}"#,
            "step_over.height",
            "missing",
        ),
        (
            r#"{"step_over": {"height": 0.1, "x": [0.2, 0.1]}}"#,
            "step_over.x",
            "x0 < x1",
        ),
        (
            r#"{"step_over": {"height": 0.1, "x": [0.1]}}"#,
            "step_over.x",
            "an array of 1",
        ),
        (
            r#"{"step_over": {"height": 0.1, "x": [0, 1], "margin": -1}}"#,
            "step_over.margin",
            ">= 0",
        ),
        (
            r#"{"step_over": {"height": "a", "x": [0, 1]}}"#,
            "step_over.height",
            "a string",
        ),
        (
            r#"{"step_over": {"height": 0.1, "x": [0, 1], "hieght": 1}}"#,
            "step_over.hieght",
            "unknown key",
        ),
        (
            r#"{"step_over": {"height": 0.1, "x": [0, 1], "swing_speed": 0}}"#,
            "step_over.swing_speed",
            "> 0",
        ),
        (r#"{"step_over": 3}"#, "step_over", "expected an object"),
        (r#"{"ball": {}}"#, "ball", "step_over"),
    ] {
        let v: serde_json::Value = serde_json::from_str(text).unwrap();
        let e = target_step::target(&v, p).unwrap_err().to_string();
        assert!(
            e.contains("step.json") && e.contains(&format!("\"{field}\"")) && e.contains(what),
            "{text}: {e}"
        );
    }
    assert!(StepOver::new(f64::NAN, [0.0, 1.0], 0.0).is_err());
}
