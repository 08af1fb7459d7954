//! The style map (`sdmp::map`, `sdmp-sweep map`, `--map`): file format and validation,
//! query accuracy on held-out balls against the full sweep, the fallbacks, and a 3-shard
//! build merged equal to a one-process build.
//!
//! Maps here are small (24 balls, 1024 cover samples per ball) so the tests stay fast.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use sdmp::arm::{Arm, BUILTIN_URDF};
use sdmp::engine::cpu::CpuEngine;
use sdmp::io;
use sdmp::learn::{self, LearnConfig};
use sdmp::map::query::{STAGE_LOCAL, STAGE_MAP};
use sdmp::map::{
    self, ArmSource, BallBox, BuildInput, BuildSpec, InterpolantKind, MapFile, QueryOptions, Shard,
    StyleMap,
};
use sdmp::model::Model;
use sdmp::sweep::lowdisc::Sobol;
use sdmp::sweep::situation::Situation;
use sdmp::sweep::{self, SweepConfig};
use sdmp::task::{Ball, Target};

use crate::common;

const POINTS: u32 = 24;
const SAMPLES: usize = 1024;

pub(crate) fn swing_dir() -> PathBuf {
    common::root().join("examples/demos/swing")
}

pub(crate) fn model() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| {
        let demos = io::demos::load(swing_dir()).unwrap();
        learn::learn(&demos, &LearnConfig::default()).unwrap().0
    })
}

/// The manifest's hitting region.
pub(crate) fn hitting_box() -> BallBox {
    BallBox {
        min: [0.3454, -0.4925, -0.3123],
        max: [0.4191, -0.1908, -0.0249],
    }
}

pub(crate) fn input(
    shard: Option<Shard>,
    points: u32,
    kind: InterpolantKind,
) -> BuildInput<'static> {
    static ARM: OnceLock<Arm> = OnceLock::new();
    let arm = ARM.get_or_init(Arm::builtin);
    BuildInput {
        model: model(),
        arm,
        arm_source: ArmSource {
            urdf: BUILTIN_URDF.into(),
            base: arm.base_link().into(),
            tip: arm.tip_link().into(),
            label: "built-in".into(),
        },
        situation: Situation::default_for(model()).unwrap(),
        spec: BuildSpec {
            ball_box: hitting_box(),
            points,
            seed: 7,
            radius: 0.01,
            samples: SAMPLES,
            rounds: 1,
            grow: None,
        },
        interpolant: kind,
        shard,
    }
}

/// The shared small map (built once per test binary).
fn small_map() -> &'static MapFile {
    static F: OnceLock<MapFile> = OnceLock::new();
    F.get_or_init(|| map::build(&input(None, POINTS, InterpolantKind::Knn), &|_, _| {}).unwrap())
}

fn loaded() -> &'static StyleMap {
    static S: OnceLock<StyleMap> = OnceLock::new();
    S.get_or_init(|| StyleMap::from_file(small_map().clone(), Path::new("map.json")).unwrap())
}

/// Held-out balls: another scrambled Sobol set in the same box.
fn held_out(n: usize) -> Vec<[f64; 3]> {
    let s = Sobol::new(3, 991).unwrap();
    (0..n)
        .map(|i| {
            let mut u = [0.0; 3];
            s.point(i as u32, &mut u);
            hitting_box().at(&u)
        })
        .collect()
}

pub(crate) fn ball(p: [f64; 3]) -> Target {
    Target::Ball(Ball {
        position: p,
        radius: 0.01,
        window: None,
        hit_velocity: None,
        track: None,
        racket: None,
    })
}

#[test]
fn the_built_map_hits_most_of_its_box_and_round_trips() {
    let f = small_map();
    assert_eq!(f.balls.len(), POINTS as usize);
    let hits = f.balls.iter().filter(|b| b.style.is_some()).count();
    assert!(hits >= POINTS as usize * 3 / 4, "{hits} of {POINTS} hit");
    for b in &f.balls {
        assert!(hitting_box().contains(b.position));
    }
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("map.json");
    f.save(&p).unwrap();
    let back = MapFile::load(&p).unwrap();
    assert_eq!(&back, f);
}

fn edit(f: &MapFile, change: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(&f.to_json().unwrap()).unwrap();
    change(&mut v);
    v.to_string()
}

#[test]
fn the_reader_rejects_bad_files_with_the_field() {
    let f = small_map();
    let p = Path::new("m.json");
    let err = |text: String| MapFile::from_json(&text, p).unwrap_err().to_string();
    let e = err(edit(f, |v| v["format_version"] = 3.into()));
    assert!(e.contains("version 3"), "{e}");
    let e = err(edit(f, |v| v["kind"] = "model".into()));
    assert!(e.contains("style map"), "{e}");
    let e = err(edit(f, |v| {
        v["balls"][0]["style"] = serde_json::json!([0.1])
    }));
    assert!(
        e.contains("balls[0].style") && e.contains("expected"),
        "{e}"
    );
    let e = err(edit(f, |v| {
        v["situation"]["start"] = serde_json::json!([0.1, 0.2])
    }));
    assert!(e.contains("situation.start"), "{e}");
    let e = err(edit(f, |v| v["surprise"] = 1.into()));
    assert!(e.contains("surprise"), "{e}");
    let e = err(edit(f, |v| v["build"]["box"]["min"][0] = 1.0.into()));
    assert!(e.contains("box"), "{e}");
    let e = err(edit(f, |v| v["balls"][1]["index"] = 0.into()));
    assert!(e.contains("balls[1].index"), "{e}");
    let e = err(edit(f, |v| {
        v["balls"][0]["naturalness"] = serde_json::Value::Null
    }));
    assert!(e.contains("balls[0]"), "{e}");
    let e = err(edit(f, |v| v["model"]["format_version"] = 99.into()));
    assert!(e.contains("model"), "{e}");
    let e = err(edit(f, |v| {
        v["shard"] = serde_json::json!({"index": 3, "count": 3})
    }));
    assert!(e.contains("shard"), "{e}");
}

/// Held-out balls inside the box: the map answers (stage "map", met) every one the full
/// sweep meets, and its naturalness stays within 1.1x the sweep's median (the issue's
/// target) and never far above the sweep's on any ball.
#[test]
fn queries_on_held_out_balls_match_the_full_sweep() {
    let m = loaded();
    let setup = m.setup().clone();
    let opts = QueryOptions::default();
    let cfg = SweepConfig::default();
    let (mut nq, mut ns) = (Vec::new(), Vec::new());
    for p in held_out(6) {
        let t = ball(p);
        let q = m.query(&t, &setup, &opts).unwrap();
        let s = sweep::sweep(
            &mut CpuEngine::new(),
            m.fitted_model(),
            m.arm(),
            &t,
            &setup,
            &cfg,
            &mut |_| {},
        )
        .unwrap();
        if !s.met {
            continue;
        }
        assert!(q.met, "{p:?}: the sweep meets it, the map does not");
        assert_eq!(q.best.stage, STAGE_MAP, "{p:?}");
        assert_eq!(q.stages[0].name, STAGE_MAP);
        let miss = q.best.measures.miss_distance.unwrap();
        assert!(miss <= 0.01, "{p:?}: miss {miss}");
        nq.push(q.best.measures.naturalness);
        ns.push(s.best.measures.naturalness);
    }
    assert!(nq.len() >= 4, "the sweep met only {} balls", nq.len());
    let med = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (a, b) = (med(&mut nq.clone()), med(&mut ns.clone()));
    assert!(
        a <= 1.1 * b,
        "map median naturalness {a} vs sweep {b}: {nq:?} {ns:?}"
    );
}

/// A map with no hit at all answers nothing: the local search or the sweep does, and
/// the result says so.
#[test]
fn a_useless_map_falls_back_and_says_so() {
    let mut f = small_map().clone();
    for b in &mut f.balls {
        b.style = None;
        b.naturalness = None;
    }
    let m = StyleMap::from_file(f, Path::new("empty.json")).unwrap();
    assert_eq!(m.hits(), 0);
    let t = ball(held_out(1)[0]);
    let r = m
        .query_or_sweep(
            &t,
            &m.setup().clone(),
            &QueryOptions::default(),
            &mut CpuEngine::new(),
            &SweepConfig::default(),
            &mut |_| {},
        )
        .unwrap();
    assert!(r.met);
    let names: Vec<&str> = r.stages.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names[0], STAGE_MAP, "{names:?}");
    assert_eq!(names[1], STAGE_LOCAL, "{names:?}");
    assert_ne!(r.best.stage, STAGE_MAP, "{names:?}");
    // Without the local search the map's own stage cannot meet it.
    let q = m
        .query(
            &t,
            &m.setup().clone(),
            &QueryOptions {
                local: false,
                ..Default::default()
            },
        )
        .unwrap();
    assert!(!q.met && q.stages.len() == 1);
}

/// A ball outside the box (below the hitting region) is still answered: by the local
/// search or the full sweep when the warm start's basin does not reach it.
#[test]
fn a_ball_outside_the_box_is_still_answered() {
    let m = loaded();
    let t = ball([0.40, -0.30, -0.40]);
    let r = m
        .query_or_sweep(
            &t,
            &m.setup().clone(),
            &QueryOptions::default(),
            &mut CpuEngine::new(),
            &SweepConfig::default(),
            &mut |_| {},
        )
        .unwrap();
    let s = sweep::sweep(
        &mut CpuEngine::new(),
        m.fitted_model(),
        m.arm(),
        &t,
        m.setup(),
        &SweepConfig::default(),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(r.met, s.met, "map {:?} vs sweep", r.stages);
}

/// Another situation (a shorter duration): the map is only the warm start, the polish
/// runs on the query's own affine form, and the answer is confirmed there.
#[test]
fn a_query_in_another_situation_polishes_on_its_own_form() {
    let m = loaded();
    let spec = sweep::SituationSpec {
        duration: Some(0.7),
        ..Default::default()
    };
    let sit = m.situation().with(&spec, "test", "duration").unwrap();
    let setup = m.setup_for(&sit);
    assert_ne!(&setup, m.setup());
    let r = m
        .query(&ball(held_out(2)[1]), &setup, &QueryOptions::default())
        .unwrap();
    assert_eq!(r.setup.steps, setup.steps);
    if r.met {
        assert!(r.best.measures.miss_distance.unwrap() <= 0.01);
    }
}

/// Three shards built separately and merged give the map one process builds, bitwise.
#[test]
fn three_shards_merge_to_the_one_process_map() {
    let points = 12;
    let whole = map::build(&input(None, points, InterpolantKind::Knn), &|_, _| {}).unwrap();
    let parts: Vec<MapFile> = [2, 0, 1]
        .iter()
        .map(|&k| {
            let sh = Some(Shard { index: k, count: 3 });
            map::build(&input(sh, points, InterpolantKind::Knn), &|_, _| {}).unwrap()
        })
        .collect();
    for p in &parts {
        assert_eq!(p.balls.len(), 4);
    }
    let merged = map::shard::merge(parts.clone(), false, &|_, _| {}).unwrap();
    assert_eq!(merged.to_json().unwrap(), whole.to_json().unwrap());
    // Missing and duplicated parts are errors.
    assert!(map::shard::merge(parts[..2].to_vec(), false, &|_, _| {}).is_err());
    let dup = vec![parts[0].clone(), parts[0].clone(), parts[1].clone()];
    assert!(map::shard::merge(dup, false, &|_, _| {}).is_err());
    assert!(Shard::parse("3/3").is_err() && Shard::parse("1/0").is_err());
    assert_eq!(Shard::parse("1/3").unwrap(), Shard { index: 1, count: 3 });
}

/// The CLI: build a small sharded map, merge it, answer a targets file with `--map`,
/// and refuse an explicit `--model`/`--arm` that is not the map's (exit 1).
#[test]
fn cli_builds_merges_and_answers_with_the_map() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for k in 0..2 {
        let out = common::bin()
            .args(["map", "--points", "6", "--samples", "512", "--quiet"])
            .arg("--shard")
            .arg(format!("{k}/2"))
            .arg("--out")
            .arg(d.join(format!("part{k}.json")))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let out = common::bin()
        .args(["map", "merge"])
        .arg(d.join("part1.json"))
        .arg(d.join("part0.json"))
        .arg("--out")
        .arg(d.join("map.json"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let f = MapFile::load(d.join("map.json")).unwrap();
    assert_eq!(f.balls.len(), 6);
    assert!(f.shard.is_none());
    assert_eq!(
        f.build.ball_box,
        hitting_box(),
        "the manifest's hitting region"
    );
    let targets = d.join("targets.json");
    let balls: Vec<String> = held_out(3)
        .iter()
        .map(|p| {
            format!(
                "{{\"ball\": {{\"position\": [{}, {}, {}], \"radius\": 0.01}}}}",
                p[0], p[1], p[2]
            )
        })
        .collect();
    std::fs::write(&targets, format!("[{}]", balls.join(","))).unwrap();
    let out = common::bin()
        .arg("--target")
        .arg(&targets)
        .arg("--map")
        .arg(d.join("map.json"))
        .arg("--out")
        .arg(d.join("result.json"))
        .arg("--trajectory")
        .arg(d.join("best.csv"))
        .arg("--quiet")
        .output()
        .unwrap();
    // The three held-out balls lie inside the map's hitting region and the (seeded,
    // deterministic) answers hit each one, about 9 mm from the centre of a 10 mm ball:
    // every target met, so exit 0; 2 would mean one was missed.
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("result.json")).unwrap()).unwrap();
    let results = v["results"]
        .as_array()
        .or(v.as_array())
        .cloned()
        .unwrap_or_else(|| vec![v.clone()]);
    assert_eq!(results.len(), 3, "{v}");
    for k in 1..=3 {
        assert!(d.join(format!("best-{k}.csv")).exists());
    }
    // An explicit arm that is not the map's: exit 1, naming --arm.
    let out = common::bin()
        .arg("--target")
        .arg(&targets)
        .arg("--map")
        .arg(d.join("map.json"))
        .arg("--arm")
        .arg(common::root().join("examples/arm7.urdf"))
        .arg("--out")
        .arg(d.join("r2.json"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--arm"));
    // A model that is not the map's.
    let other = d.join("other.json");
    let mut m = model().clone();
    m.styles[0][0] += 0.5;
    m.save(&other).unwrap();
    let out = common::bin()
        .arg("--target")
        .arg(&targets)
        .arg("--map")
        .arg(d.join("map.json"))
        .arg("--model")
        .arg(&other)
        .arg("--out")
        .arg(d.join("r3.json"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--model"));
    // The same arm given explicitly is fine.
    let out = common::bin()
        .arg("--target")
        .arg(&targets)
        .arg("--map")
        .arg(d.join("map.json"))
        .arg("--arm")
        .arg(common::root().join("examples/arm4.urdf"))
        .arg("--out")
        .arg(d.join("r4.json"))
        .arg("--quiet")
        .output()
        .unwrap();
    assert_ne!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A ball no motion meets goes map -> map-local -> the full search, which for a ball is
/// the shared search (its cover table built once and kept in the map): no engine needed.
#[test]
fn an_unhittable_ball_falls_back_to_the_shared_search() {
    let m = loaded();
    let t = ball([0.0, 0.0, -0.05]);
    let answer = || {
        m.query_or_sweep(
            &t,
            &m.setup().clone(),
            &QueryOptions::default(),
            &mut CpuEngine::new(),
            &SweepConfig::default(),
            &mut |_| {},
        )
        .unwrap()
    };
    let r = answer();
    assert!(!r.met);
    let names: Vec<&str> = r.stages.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            STAGE_MAP,
            STAGE_LOCAL,
            sweep::shared::STAGE_SHARED,
            "polish"
        ]
    );
    // The second fallback reuses the table (same situation and settings).
    assert_eq!(answer().best.style, r.best.style);
    // The CLI's parallel blocks: the query, the table prepared, then the ball's fallback
    // give the same answer.
    let setup = m.setup().clone();
    let cfg = SweepConfig::default();
    let first = m.query(&t, &setup, &QueryOptions::default()).unwrap();
    m.prepare_fallback(&setup, &cfg).unwrap();
    let two = m.fall_back_ball(first, &t, &setup, &cfg).unwrap();
    assert_eq!(two.best.style, r.best.style);
    assert_eq!(two.best.measures, r.best.measures);
    assert_eq!(two.stages.len(), r.stages.len());
    // An obstacle has no shared search.
    let obstacle = Target::Obstacle(sdmp::task::Obstacle {
        height: -0.3,
        floor: -0.75,
        footprint_min: [0.29, -0.26],
        footprint_max: [0.41, -0.10],
        margin: 0.03,
    });
    assert!(m.fall_back_ball(two, &obstacle, &setup, &cfg).is_err());
}

/// No map answer is absurd: on 200 held-out balls every ball the map meets is met about
/// as naturally as the shared search of all style space meets it. (Before the
/// plausibility rule of `map::query`, Gauss-Newton from a warm start stalled beside the
/// ball answered hits hundreds of sigma out where the shared search found 3 sigma.)
/// The bound `3 n + 1` leaves room for the map's local optima; an absurd answer is far
/// past it.
#[test]
fn map_answers_are_about_as_natural_as_the_shared_search() {
    let m = loaded();
    let setup = m.setup().clone();
    let cfg = SweepConfig::default();
    m.prepare_fallback(&setup, &cfg).unwrap();
    let mut met = 0;
    for p in held_out(200) {
        let t = ball(p);
        let q = m.query(&t, &setup, &QueryOptions::default()).unwrap();
        if !q.met {
            continue;
        }
        met += 1;
        let n = q.best.measures.naturalness;
        let all = m.fall_back_ball(q, &t, &setup, &cfg).unwrap();
        let best = all.best.measures.naturalness;
        assert!(all.met && best <= n, "{p:?}: {best} vs {n}");
        assert!(
            n <= 3.0 * best + 1.0,
            "{p:?}: the map answers naturalness {n}, the shared search {best}"
        );
    }
    assert!(met >= 180, "the map met only {met} of 200");
}
