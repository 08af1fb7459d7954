//! Degenerate demonstrations are refused with a reason (issue "hardening", item 6), through
//! the library and through `sdmp-sweep learn` (exit 1, no 300-digit numbers).

use crate::common;

use sdmp::learn::{self, Demonstration, Demonstrations, LearnConfig};

fn demo(name: &str, amp: f64, still: bool) -> Demonstration {
    let n = 100;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let y: Vec<f64> = t
        .iter()
        .flat_map(|&u| {
            let p = if still {
                0.3
            } else {
                0.3 + amp * (std::f64::consts::PI * u).sin().powi(2) + u
            };
            [p, -p]
        })
        .collect();
    Demonstration::new(name, 2, t, y).unwrap()
}

fn set(demos: Vec<Demonstration>) -> Demonstrations {
    Demonstrations::new(vec!["a".into(), "b".into()], demos).unwrap()
}

#[test]
fn motionless_demonstrations_are_refused() {
    let d = set(vec![
        demo("m1", 0.0, true),
        demo("m2", 0.0, true),
        demo("m3", 0.0, true),
    ]);
    let e = learn::learn(&d, &LearnConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("does not move"), "{e}");
    assert!(e.len() < 300, "{e}");
}

#[test]
fn identical_demonstrations_are_refused() {
    let d = set(vec![
        demo("i1", 0.2, false),
        demo("i2", 0.2, false),
        demo("i3", 0.2, false),
    ]);
    let e = learn::learn(&d, &LearnConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("same motion"), "{e}");
    // different demonstrations learn
    let d = set(vec![
        demo("d1", 0.1, false),
        demo("d2", 0.2, false),
        demo("d3", 0.3, false),
    ]);
    assert!(learn::learn(&d, &LearnConfig::default()).is_ok());
}

#[test]
fn the_cli_exits_1_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    for k in 0..3 {
        let mut text = String::from("t,a,b\n");
        for i in 0..50 {
            text.push_str(&format!("{},0.5,0.25\n", i as f64 * 0.01));
        }
        std::fs::write(dir.path().join(format!("s{k}.csv")), text).unwrap();
    }
    let out = common::bin()
        .args(["learn", "--demos"])
        .arg(dir.path())
        .arg("--out")
        .arg(dir.path().join("m.json"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("does not move"), "{err}");
}
