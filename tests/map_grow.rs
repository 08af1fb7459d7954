//! Growing a style map past its box (`build.grow`, `sdmp-sweep map --grow L`,
//! `sdmp::map::grow`): only hits are added, all outside the box and next to the hits
//! inside it; the file round-trips, version-1 files still load and a tampered `grown` is
//! refused; a ball outside the box near a grown hit is answered by stage `map` from it;
//! shards merged (the merge grows) equal one process, in the library and through the CLI.
//!
//! The maps are small (24 balls, 1024 cover samples, a coarse 8 cm growth lattice out to
//! 5 cm: one ring of face cells) so the tests stay fast.

use std::path::Path;
use std::sync::OnceLock;

use sdmp::map::build::BallSolver;
use sdmp::map::grow::{outside_distance, Lattice};
use sdmp::map::query::STAGE_MAP;
use sdmp::map::{
    self, BallBox, BuildInput, GrowSpec, InterpolantKind, MapFile, QueryOptions, Shard, StyleMap,
};
use sdmp::measure;
use sdmp::sweep::situation::Situation;

use crate::common;
use crate::map::{ball, hitting_box, input, model};

const POINTS: u32 = 24;
const GROW: GrowSpec = GrowSpec {
    distance: 0.05,
    spacing: 0.08,
};

fn grown_input(shard: Option<Shard>, points: u32) -> BuildInput<'static> {
    let mut i = input(shard, points, InterpolantKind::Knn);
    i.spec.grow = Some(GROW);
    i
}

fn grown_map() -> &'static MapFile {
    static F: OnceLock<MapFile> = OnceLock::new();
    F.get_or_init(|| map::build(&grown_input(None, POINTS), &|_, _| {}).unwrap())
}

/// The tip's closest approach to `c` on the f64 reference rollout of `style` in the
/// map's situation.
fn reference_miss(m: &StyleMap, style: &[f64], c: [f64; 3]) -> f64 {
    let motion = measure::motion(m.fitted_model(), m.arm(), m.setup(), style).unwrap();
    motion
        .tip
        .iter()
        .map(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt())
        .fold(f64::INFINITY, f64::min)
}

/// Growth keeps the box balls as they are and adds only hits, every one outside the box
/// within the distance, at a lattice cell's centre next to a box hit ball's cell, whose
/// style meets its ball on the f64 reference path and is the per-ball rule's answer.
#[test]
fn growth_adds_only_hits_outside_the_box() {
    let f = grown_map();
    let plain = map::build(&input(None, POINTS, InterpolantKind::Knn), &|_, _| {}).unwrap();
    assert_eq!(f.balls, plain.balls, "growth changed the box balls");
    assert!(plain.grown.is_empty());
    assert!(
        f.grown.len() >= 8,
        "only {} grown hits (the box hits {} of {POINTS})",
        f.grown.len(),
        f.balls.iter().filter(|b| b.style.is_some()).count()
    );
    let b = hitting_box();
    let lat = Lattice::new(&b, GROW.spacing, "test").unwrap();
    let m = StyleMap::from_file(f.clone(), Path::new("grown.json")).unwrap();
    assert_eq!(
        m.hits(),
        f.balls.iter().filter(|b| b.style.is_some()).count() + f.grown.len()
    );
    let arm = sdmp::arm::Arm::builtin();
    let solver = BallSolver::new(
        model(),
        &arm,
        &Situation::default_for(model()).unwrap(),
        &f.build,
    )
    .unwrap();
    for (i, g) in f.grown.iter().enumerate() {
        assert!(
            !b.contains(g.position),
            "grown[{i}] {:?} is inside",
            g.position
        );
        let d = outside_distance(&b, g.position);
        assert!(d > 0.0 && d <= GROW.distance, "grown[{i}]: {d} m out");
        assert_eq!(lat.ring(g.cell), 1, "grown[{i}]: 5 cm reach only ring 1");
        assert_eq!(lat.position(g.cell), g.position);
        let miss = reference_miss(&m, &g.style, g.position);
        assert!(miss <= f.build.radius, "grown[{i}] misses by {miss} m");
        if i < 2 {
            let again = solver.solve(g.position).unwrap().expect("a hit");
            assert_eq!(again.style, g.style);
            assert_eq!(again.naturalness, g.naturalness);
        }
    }
}

fn edit(f: &MapFile, change: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(&f.to_json().unwrap()).unwrap();
    change(&mut v);
    v.to_string()
}

/// The grown map round-trips; a version-1 file (written before growth, kept in
/// tests/data) loads and answers; the reader refuses a tampered `grown` naming the field.
#[test]
fn grown_files_round_trip_old_files_load_and_bad_ones_are_refused() {
    let f = grown_map();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("map.json");
    f.save(&p).unwrap();
    let back = MapFile::load(&p).unwrap();
    assert_eq!(&back, f);
    assert_eq!(back.format_version, map::MAP_FORMAT_VERSION);
    // Version 1: no grow, no grown; read as a map without growth.
    let old_path = common::root().join("tests/data/map-v1.json");
    let text = std::fs::read_to_string(&old_path).unwrap();
    assert!(text.starts_with("{\"format_version\":1,"));
    let old = MapFile::load(&old_path).unwrap();
    assert!(old.build.grow.is_none() && old.grown.is_empty());
    assert_eq!(old.balls.len(), 4);
    let m = StyleMap::from_file(old.clone(), &old_path).unwrap();
    assert_eq!(m.hits(), 4);
    // Written back, it is version 2 and reads the same.
    let p2 = dir.path().join("old.json");
    old.save(&p2).unwrap();
    assert_eq!(MapFile::load(&p2).unwrap(), old);
    let err = |text: String| {
        MapFile::from_json(&text, Path::new("m.json"))
            .unwrap_err()
            .to_string()
    };
    // Growth keys in a version-1 file.
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["grown"] = serde_json::json!([]);
    let e = err(v.to_string());
    assert!(e.contains("grown") && e.contains("version 1"), "{e}");
    // A grown ball moved off its cell's centre, one moved into the box, a repeated one,
    // grown balls without build.grow, a grown ball in a shard part.
    let e = err(edit(f, |v| {
        v["grown"][0]["position"][2] = (f.grown[0].position[2] + 0.01).into()
    }));
    assert!(e.contains("grown[0]") && e.contains("centre"), "{e}");
    let e = err(edit(f, |v| {
        v["grown"][0]["cell"] = serde_json::json!([0, 0, 0])
    }));
    assert!(e.contains("grown[0]") && e.contains("outside"), "{e}");
    let e = err(edit(f, |v| {
        let g = v["grown"][0].clone();
        v["grown"].as_array_mut().unwrap().insert(1, g);
    }));
    assert!(e.contains("grown[1]"), "{e}");
    let e = err(edit(f, |v| {
        v["build"].as_object_mut().unwrap().remove("grow");
    }));
    assert!(e.contains("grown") && e.contains("without"), "{e}");
    let e = err(edit(f, |v| {
        v["shard"] = serde_json::json!({"index": 0, "count": 1})
    }));
    assert!(e.contains("shard part"), "{e}");
    let e = err(edit(f, |v| {
        v["grown"][0]["style"] = serde_json::json!([1.0])
    }));
    assert!(e.contains("grown[0].style"), "{e}");
    let e = err(edit(f, |v| v["build"]["grow"]["spacing"] = 0.0.into()));
    assert!(e.contains("build.grow"), "{e}");
    // A grown ball with no hit next to it inside: drop the box's hits.
    let e = err(edit(f, |v| {
        for b in v["balls"].as_array_mut().unwrap() {
            b["style"] = serde_json::Value::Null;
            b["naturalness"] = serde_json::Value::Null;
        }
    }));
    assert!(
        e.contains("grown[0]") && e.contains("no hit neighbour"),
        "{e}"
    );
}

/// A ball outside the box at a grown hit (1 cm further out along the face normal): the
/// grown map answers it by stage `map`, met, and its nearest warm start is the grown ball.
#[test]
fn a_ball_outside_the_box_near_a_grown_hit_is_answered_by_the_map() {
    let f = grown_map();
    let m = StyleMap::from_file(f.clone(), Path::new("grown.json")).unwrap();
    let b: BallBox = hitting_box();
    // The grown ball furthest from every box ball.
    let far = |p: [f64; 3]| {
        f.balls
            .iter()
            .map(|x| {
                ((x.position[0] - p[0]).powi(2)
                    + (x.position[1] - p[1]).powi(2)
                    + (x.position[2] - p[2]).powi(2))
                .sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let g = f
        .grown
        .iter()
        .max_by(|a, c| far(a.position).total_cmp(&far(c.position)))
        .unwrap();
    let mut c = g.position;
    for (a, x) in c.iter_mut().enumerate() {
        if *x < b.min[a] {
            *x -= 0.01;
        } else if *x > b.max[a] {
            *x += 0.01;
        }
    }
    let r = m
        .query(&ball(c), m.setup(), &QueryOptions::default())
        .unwrap();
    assert!(r.met, "{c:?}: {:?}", r.stages);
    assert_eq!(r.best.stage, STAGE_MAP, "{c:?}");
    assert!(r.best.measures.miss_distance.unwrap() <= 0.01);
    // No box ball is near: the warm start that answers comes from the grown balls.
    assert!(
        far(c) > 0.02,
        "{c:?} is {} m from a box ball: not a test of growth",
        far(c)
    );
}

/// Three shards built separately (no growth in a part) and merged (the merge grows)
/// give the map one process builds, bitwise; a part itself cannot grow.
#[test]
fn shards_merged_and_grown_equal_one_process() {
    let points = 12;
    let whole = map::build(&grown_input(None, points), &|_, _| {}).unwrap();
    assert!(!whole.grown.is_empty());
    let parts: Vec<MapFile> = [1, 2, 0]
        .iter()
        .map(|&k| {
            let sh = Some(Shard { index: k, count: 3 });
            map::build(&grown_input(sh, points), &|_, _| {}).unwrap()
        })
        .collect();
    for p in &parts {
        assert!(p.grown.is_empty(), "a part grew");
        assert_eq!(p.build.grow, Some(GROW));
    }
    let mut part = parts[0].clone();
    assert!(map::build::grow_file(&mut part, &|_, _| {}).is_err());
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let merged = map::shard::merge(parts.clone(), false, &|_, _| {
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(merged.to_json().unwrap(), whole.to_json().unwrap());
    assert!(calls.into_inner() >= whole.grown.len());
    // A part that holds grown balls is refused.
    let mut bad = parts.clone();
    bad[0].grown = whole.grown.clone();
    assert!(map::shard::merge(bad, false, &|_, _| {}).is_err());
}

/// The CLI: `map --grow` in one process and as two shards joined by `map merge` write the
/// same file; `--grow-spacing` without `--grow` and a negative `--grow` are exit 1.
#[test]
fn cli_grows_in_one_process_and_in_merge_alike() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let flags = [
        "map",
        "--points",
        "6",
        "--samples",
        "256",
        "--grow",
        "0.05",
        "--grow-spacing",
        "0.08",
        "--quiet",
    ];
    let run = |extra: &[&str], out: &Path| {
        let o = common::bin()
            .args(flags)
            .args(extra)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&[], &d.join("whole.json"));
    run(&["--shard", "0/2"], &d.join("p0.json"));
    run(&["--shard", "1/2"], &d.join("p1.json"));
    let o = common::bin()
        .args(["map", "merge"])
        .arg(d.join("p1.json"))
        .arg(d.join("p0.json"))
        .arg("--out")
        .arg(d.join("merged.json"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("grown"));
    let whole = std::fs::read(d.join("whole.json")).unwrap();
    assert_eq!(whole, std::fs::read(d.join("merged.json")).unwrap());
    let f = MapFile::load(d.join("whole.json")).unwrap();
    assert!(!f.grown.is_empty());
    assert!(MapFile::load(d.join("p0.json")).unwrap().grown.is_empty());
    for bad in [
        &["map", "--grow-spacing", "0.05", "--points", "2"][..],
        &["map", "--grow=-0.01", "--points", "2"][..],
    ] {
        let o = common::bin()
            .args(bad)
            .arg("--out")
            .arg(d.join("bad.json"))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{bad:?}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("--grow"));
    }
}
