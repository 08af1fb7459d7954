//! examples/demos/gait/ is what its manifest says: the sample counts and rates, the
//! irregular intervals, the periods (from the hip's mean crossings), the phases at the
//! first sample, the standing starts, and the encoder quantisation.

use std::path::PathBuf;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/demos/gait")
}

struct Walk {
    t: Vec<f64>,
    q: Vec<[f64; 3]>,
}

fn read(file: &str) -> Walk {
    let text = std::fs::read_to_string(dir().join(file)).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,hip,knee,ankle"), "{file}");
    let (mut t, mut q) = (Vec::new(), Vec::new());
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(v.len(), 4, "{file}: {l}");
        t.push(v[0]);
        q.push([v[1], v[2], v[3]]);
    }
    Walk { t, q }
}

/// Upward crossings of the hip's mean (after dipping 0.05 rad below it), interpolated.
fn hip_crossings(w: &Walk, from: f64) -> Vec<f64> {
    let k0 = w.t.iter().position(|&t| t >= from).unwrap();
    let hip: Vec<f64> = w.q[k0..].iter().map(|r| r[0]).collect();
    let mean = hip.iter().sum::<f64>() / hip.len() as f64;
    let (mut armed, mut ups) = (false, Vec::new());
    for k in 1..hip.len() {
        let (a, b) = (hip[k - 1] - mean, hip[k] - mean);
        armed |= b < -0.05;
        if armed && a < 0.0 && b >= 0.0 {
            let (t0, t1) = (w.t[k0 + k - 1], w.t[k0 + k]);
            ups.push(t0 + (t1 - t0) * a / (a - b));
            armed = false;
        }
    }
    ups
}

#[test]
fn the_gait_set_is_what_its_manifest_says() {
    let man: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir().join("manifest.json")).unwrap())
            .unwrap();
    let res = man["encoder_resolution"].as_f64().unwrap();
    let standing = man["standing_posture"].as_array().unwrap();
    let demos = man["demos"].as_array().unwrap();
    assert!(demos.len() >= 20, "{} walks", demos.len());
    let (mut n_standing, mut crossing_phases) = (0, Vec::new());
    let mut rates = std::collections::BTreeSet::new();
    for d in demos {
        let file = d["file"].as_str().unwrap();
        let w = read(file);
        let f = |k: &str| d[k].as_f64().unwrap();
        let (period, rate, cycles, phase) = (f("period"), f("rate_hz"), f("cycles"), f("phase"));
        assert!((0.8..=1.6).contains(&period), "{file}: period {period}");
        assert!((100.0..=200.0).contains(&rate), "{file}: rate {rate}");
        assert!((3.0..=6.0).contains(&cycles), "{file}: cycles {cycles}");
        rates.insert(rate as u64);
        // Samples: every 1/rate from 0 over `cycles` periods; a dropped sample leaves one
        // interval of 2/rate, a late one an interval 2 ms long and one 2 ms short.
        let irregular = d["irregular"].as_str().unwrap();
        let expect = (cycles * period * rate).floor() as usize + 1;
        let dropped = usize::from(irregular == "dropped");
        assert_eq!(w.t.len() + dropped, expect, "{file}: samples");
        assert_eq!(w.t[0], 0.0);
        let odd: Vec<f64> =
            w.t.windows(2)
                .map(|p| p[1] - p[0] - 1.0 / rate)
                .filter(|e| e.abs() > 1.5e-6)
                .collect();
        match irregular {
            "none" => assert!(odd.is_empty(), "{file}: {odd:?}"),
            "dropped" => assert!(
                odd.len() == 1 && (odd[0] - 1.0 / rate).abs() < 2e-6,
                "{file}: {odd:?}"
            ),
            "late" => assert!(
                odd.len() == 2 && (odd[0] - 0.002).abs() < 2e-6 && (odd[1] + 0.002).abs() < 2e-6,
                "{file}: {odd:?}"
            ),
            other => panic!("{file}: irregular {other}"),
        }
        // Encoder readings: multiples of the resolution (to the 6 written decimals).
        for r in &w.q {
            for v in r {
                let c = v / res;
                assert!(
                    (c - c.round()).abs() * res < 6e-7,
                    "{file}: {v} is not a multiple of {res}"
                );
            }
        }
        // The period: the median interval of the hip's crossings of its mean, 0.5 %.
        let from = if d["standing_start"] == true {
            period
        } else {
            0.0
        };
        let ups = hip_crossings(&w, from);
        let mut dt: Vec<f64> = ups.windows(2).map(|p| p[1] - p[0]).collect();
        dt.sort_by(f64::total_cmp);
        let measured = dt[dt.len() / 2];
        assert!(
            (measured / period - 1.0).abs() < 5e-3,
            "{file}: period {measured} vs {period}"
        );
        // Whole cycles: one hip crossing per period.
        let steady = cycles
            - if d["standing_start"] == true {
                1.0
            } else {
                0.0
            };
        assert!(
            (ups.len() as f64 - steady).abs() <= 1.0,
            "{file}: {} crossings, {steady} cycles",
            ups.len()
        );
        // The phase: where in the cycle (from the manifest's phase) the hip crosses.
        let p = (phase / std::f64::consts::TAU + ups[0] / period).rem_euclid(1.0);
        crossing_phases.push(p);
        if d["standing_start"] == true {
            n_standing += 1;
            // It starts at rest in the standing posture (the ramp is C2: zero velocity).
            for (j, s) in standing.iter().enumerate() {
                let s = s.as_f64().unwrap();
                assert!(
                    (w.q[0][j] - s).abs() < 3.0 * res,
                    "{file}: joint {j} starts at {}",
                    w.q[0][j]
                );
                assert!(
                    (w.q[2][j] - w.q[0][j]).abs() < 4.0 * res,
                    "{file}: joint {j} moves at once"
                );
            }
        }
    }
    assert!(
        n_standing >= 4 && n_standing < demos.len(),
        "{n_standing} standing starts"
    );
    assert!(rates.len() >= 4, "rates {rates:?}");
    // The hip crosses its mean upward at the same cycle fraction in every walk (the
    // manifest's phases share one origin), within 0.03 of a cycle.
    let mut sorted = crossing_phases.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let worst = crossing_phases
        .iter()
        .map(|p| (p - median).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.03, "crossing phases {crossing_phases:?}");
}

#[test]
fn the_gait_set_loads_as_demonstrations() {
    let d = sdmp::io::demos::load(dir()).unwrap();
    assert_eq!(d.dof_names(), ["hip", "knee", "ankle"]);
    assert_eq!(d.len(), 24);
}
