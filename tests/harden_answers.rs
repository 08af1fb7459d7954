//! Hardening 2 (issue 25, item 8): weak answers made plain. `map merge` of a part that
//! lost its balls is refused without `--allow-incomplete` and says the map is incomplete
//! with it; an RBF map of coplanar balls falls back to kNN and says so; demonstrations
//! whose times or values are out of f64's reach for two derivatives are refused naming
//! that scale, before any learning.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common;
use common::{bin, root};
use sdmp::map::MapFile;

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Builds part `k` of 2 of a 16-ball map (small sweeps) into `dir`.
fn part(dir: &Path, k: u32, extra: &[&str]) -> PathBuf {
    let out = dir.join(format!("part{k}.json"));
    let o = bin()
        .current_dir(root())
        .args(["map", "--points", "16", "--samples", "256", "--rounds", "0"])
        .args(["--shard", &format!("{k}/2"), "--quiet", "--out", p(&out)])
        .args(extra)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    out
}

#[test]
fn merging_a_part_that_lost_its_balls_is_refused_or_said_incomplete() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (a, b) = (part(d, 0, &[]), part(d, 1, &[]));
    // part 1 lost its balls (a shard cut short)
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&b).unwrap()).unwrap();
    assert_eq!(v["balls"].as_array().unwrap().len(), 8);
    v["balls"] = serde_json::json!([]);
    std::fs::write(&b, v.to_string()).unwrap();
    let merged = d.join("map.json");
    let merge = |extra: &[&str]| {
        bin()
            .args(["map", "merge", p(&a), p(&b), "--out", p(&merged)])
            .args(extra)
            .output()
            .unwrap()
    };
    let o = merge(&[]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("incomplete") && err.contains("part 2 (shard 1/2) lacks 8 of its 8 balls"),
        "{err}"
    );
    assert!(err.contains("--allow-incomplete"), "{err}");
    assert!(!merged.exists());
    let o = merge(&["--allow-incomplete"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("the merged map is incomplete: 8 of its 16 balls are missing"),
        "{err}"
    );
    let m = MapFile::load(&merged).unwrap();
    assert_eq!(m.balls.len(), 8);
    assert_eq!(
        sdmp::map::shard::missing_balls(&m),
        (0..16).filter(|i| i % 2 == 1).collect::<Vec<u32>>()
    );
}

/// A box 1 nm thick in z: its balls are coplanar to 1e-17 of their spread, the RBF's
/// affine tail singular. The build and every query say that kNN answers instead.
#[test]
fn an_rbf_map_of_coplanar_balls_falls_back_to_knn_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("map.json");
    let o = bin()
        .current_dir(root())
        .args(["map", "--points", "12", "--samples", "512", "--rounds", "0"])
        .args(["--box", "0.35,-0.45,-0.2,0.42,-0.2,-0.199999999"])
        .args(["--interpolant", "rbf", "--out", p(&map)])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("RBF interpolant") && err.contains("one plane") && err.contains("kNN"),
        "{err}"
    );
    let f = MapFile::load(&map).unwrap();
    let hits = f.hits().count();
    assert!(hits >= 4, "only {hits} hits: the fallback was not reached");
    let loaded = sdmp::map::StyleMap::load(&map).unwrap();
    assert!(loaded.interpolant_note().unwrap().contains("kNN"));
    let o = bin()
        .current_dir(root())
        .args([
            "--target",
            "examples/ball.json",
            "--map",
            p(&map),
            "--backend",
            "cpu",
        ])
        .args(["--out", p(&dir.path().join("r.json"))])
        .output()
        .unwrap();
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--map: RBF interpolant") && err.contains("kNN"),
        "{err}"
    );
}

/// A copy of the swing demonstrations with `change(column, value)` applied to every
/// number of demo `swing03.csv` (column 0 is the time).
fn swing_copy(dir: &Path, change: impl Fn(usize, f64) -> f64) -> PathBuf {
    let src = root().join("examples/demos/swing");
    let dst = dir.join("swing");
    std::fs::create_dir(&dst).unwrap();
    for e in std::fs::read_dir(&src).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(e.path()).unwrap();
        let text = if name == "swing03.csv" {
            let mut lines = text.lines();
            let mut out = vec![lines.next().unwrap().to_string()];
            for l in lines {
                let row: Vec<String> = l
                    .split(',')
                    .enumerate()
                    .map(|(c, v)| format!("{:e}", change(c, v.parse::<f64>().unwrap())))
                    .collect();
                out.push(row.join(","));
            }
            out.join("\n") + "\n"
        } else {
            text
        };
        std::fs::write(dst.join(name), text).unwrap();
    }
    dst
}

/// A change of one number of a demo: `(column, value) -> value`.
type Change = dyn Fn(usize, f64) -> f64;

#[test]
fn demos_out_of_scale_are_refused_naming_the_scale() {
    let cases: [(&str, &Change, &str); 3] = [
        (
            "times x 1e-300",
            &|c, v| if c == 0 { v * 1e-300 } else { v },
            "the scale of its times is too small",
        ),
        (
            "a value of 1.1e300",
            &|c, v| if c == 2 && v > 0.79 { 1.1e300 } else { v },
            "the scale of its values is too large",
        ),
        (
            "times x 1e12",
            &|c, v| if c == 0 { v * 1e12 } else { v },
            "the scale of its times is too large",
        ),
    ];
    for (what, change, says) in cases {
        let dir = tempfile::tempdir().unwrap();
        let demos = swing_copy(dir.path(), change);
        let o = bin()
            .args([
                "learn",
                "--demos",
                p(&demos),
                "--out",
                p(&dir.path().join("m.json")),
            ])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{what}: {}", text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(says) && err.contains("swing03"),
            "{what}: {err}"
        );
        assert!(
            !err.contains("SVD") && !err.contains("same motion"),
            "{what}: {err}"
        );
    }
}

/// The library's check, against its stated bounds (`MIN_INTERVAL` 1e-9 s, `MAX_VALUE`
/// 1e9): 10 samples 2 ns apart pass, 0.1 ns apart do not; `1e9` is a value,
/// `1.000001e9` is not.
#[test]
fn the_scale_bounds_are_the_stated_ones() {
    use sdmp::learn::Demonstration;
    let times = |dt: f64| (0..10).map(|k| k as f64 * dt).collect::<Vec<f64>>();
    let pos = |v: f64| (0..10).map(|k| v * (k as f64 / 9.0)).collect::<Vec<f64>>();
    assert!(Demonstration::new("a", 1, times(2e-9), pos(1.0)).is_ok());
    let e = Demonstration::new("a", 1, times(1e-10), pos(1.0)).unwrap_err();
    assert!(e.to_string().contains("times is too small"), "{e}");
    assert!(Demonstration::new("a", 1, times(0.01), pos(1e9)).is_ok());
    let e = Demonstration::new("a", 1, times(0.01), pos(1.000001e9)).unwrap_err();
    assert!(e.to_string().contains("values is too large"), "{e}");
}

/// A map file asking for more balls than the cap (`build.points` = 2^32 - 1, whose
/// missing-ball list alone would take 4 GB) is refused by the reader, naming the field.
#[test]
fn a_map_file_over_the_points_cap_is_refused() {
    let src = root().join("tests/fuzz_corpus/map/small.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(src).unwrap()).unwrap();
    v["build"]["points"] = serde_json::json!(4294967295u32);
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("m.json");
    std::fs::write(&f, v.to_string()).unwrap();
    let e = MapFile::load(&f).unwrap_err().to_string();
    assert!(e.contains("build.points") && e.contains("2^20"), "{e}");
}
