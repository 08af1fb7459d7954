//! `sdmp-sweep bench --workload query`: the latency of one style-map query
//! ([`sdmp::map::StyleMap::query`]: warm start, polish, f64 confirmation, and the local
//! search when needed), in process, on one core.
//!
//! The queries are 200 held-out balls: points of a scrambled Sobol set (seed 991, not the
//! map's) in the map's box, radius the map's. With `--query-outside M` the Sobol set
//! fills the box grown by `M` metres on every side and the points inside the box itself
//! are skipped: balls just outside the map's box (where `map --grow` helps). Each is timed alone (after one untimed
//! warm-up query); the p50, p99 and max, the fraction met and which stage answered are
//! printed. Without `--map` a small map (64 balls of the built-in swing set over its
//! manifest's hitting region, 1024 cover samples per ball) is built first, untimed.
//!
//! Then incoming balls ([`sdmp::map::StyleMap::query_strike`], no fallback): for each of
//! [`STRIKES`] points `p` of another scrambled Sobol set (seed 4242) in the map's box, a
//! ballistic ball (1.5 cm radius, 2-6 m/s, arriving from +x within about 35 degrees,
//! gravity -z) passes `p` at `t_c = u t_p`, `u` uniform in [0.9, 1.1] and `t_p` the hit
//! time of the map's static answer at `p` (untimed; a point that answer does not meet is
//! still asked, at the map's mid-swing time, and counted apart), the duration free in
//! [0.8, 1.2] times the map's. The p50, p99 and max per incoming ball, the fraction met
//! (all, and of those whose crossing point the map meets at rest) are printed.

use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use sdmp::arm::{Arm, BUILTIN_URDF};
use sdmp::io;
use sdmp::map::{
    self, ArmSource, BallBox, BuildInput, BuildSpec, InterpolantKind, QueryOptions, StyleMap,
};
use sdmp::sweep::lowdisc::Sobol;
use sdmp::sweep::rng::Rng;
use sdmp::sweep::situation::{Situation, SituationSpec};
use sdmp::task::track::{BallTrack, Ballistic, DEFAULT_GRAVITY};
use sdmp::task::{Ball, Target};
use sdmp::{Error, Result};

/// Held-out queries.
const QUERIES: usize = 200;
/// Incoming balls.
const STRIKES: usize = 200;

fn builtin_map() -> Result<StyleMap> {
    let dir = sdmp::answer::builtin_demos("swing")?;
    let model = sdmp::answer::learn_default(&dir)?;
    let arm = Arm::builtin();
    let input = BuildInput {
        model: &model,
        arm: &arm,
        arm_source: ArmSource {
            urdf: BUILTIN_URDF.into(),
            base: arm.base_link().into(),
            tip: arm.tip_link().into(),
            label: "built-in".into(),
        },
        situation: Situation::default_for(&model)?,
        spec: BuildSpec {
            ball_box: BallBox {
                min: [0.3454, -0.4925, -0.3123],
                max: [0.4191, -0.1908, -0.0249],
            },
            points: 64,
            seed: 1,
            radius: 0.01,
            samples: 1024,
            rounds: 1,
            grow: None,
        },
        interpolant: InterpolantKind::Knn,
        shard: None,
    };
    let file = map::build(&input, &|_, _| {})?;
    StyleMap::from_file(file, Path::new("(built in process)"))
}

/// Runs the query benchmark.
pub fn run(map_path: Option<&Path>, outside: Option<f64>, json: Option<&Path>) -> Result<ExitCode> {
    if let Some(m) = outside {
        if !(m.is_finite() && m > 0.0) {
            return Err(Error::invalid(
                "--query-outside",
                format!("must be a finite number > 0 (m), got {m}"),
            ));
        }
    }
    let t = Instant::now();
    let m = match map_path {
        Some(p) => StyleMap::load(p)?,
        None => builtin_map()?,
    };
    println!(
        "map: {} ({} balls + {} grown, {} hit); {:.2} s to load or build",
        map_path.map_or("built in process".into(), |p| p.display().to_string()),
        m.file().balls.len(),
        m.file().grown.len(),
        m.hits(),
        t.elapsed().as_secs_f64()
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| Error::invalid("thread pool", e.to_string()))?;
    let inner = m.file().build.ball_box;
    let grown = outside.unwrap_or(0.0);
    let b = BallBox {
        min: inner.min.map(|v| v - grown),
        max: inner.max.map(|v| v + grown),
    };
    let sobol = Sobol::new(3, 991)?;
    let targets: Vec<Target> = (0..u32::MAX)
        .map(|i| {
            let mut u = [0.0; 3];
            sobol.point(i, &mut u);
            b.at(&u)
        })
        .filter(|p| outside.is_none() || !inner.contains(*p))
        .take(QUERIES)
        .map(|position| {
            Target::Ball(Ball {
                position,
                radius: m.file().build.radius,
                window: None,
                hit_velocity: None,
                track: None,
                racket: None,
            })
        })
        .collect();
    let opts = QueryOptions::default();
    let setup = m.setup().clone();
    let (mut times, mut met, mut stages) = (Vec::new(), 0usize, std::collections::BTreeMap::new());
    let (mut map_times, mut nat) = (Vec::new(), Vec::new());
    pool.install(|| -> Result<()> {
        m.query(&targets[0], &setup, &opts)?;
        for t in &targets {
            let t0 = Instant::now();
            let r = m.query(t, &setup, &opts)?;
            let dt = t0.elapsed().as_secs_f64();
            times.push(dt);
            met += r.met as usize;
            if r.met {
                nat.push(r.best.measures.naturalness);
            }
            if r.best.stage == map::query::STAGE_MAP {
                map_times.push(dt);
            }
            *stages.entry(r.best.stage.clone()).or_insert(0usize) += 1;
        }
        Ok(())
    })?;
    let (p50, p99, max) = (
        quantile(&times, 0.5),
        quantile(&times, 0.99),
        quantile(&times, 1.0),
    );
    println!(
        "query: {QUERIES} held-out balls{}, one core: p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms, mean {:.3} ms; met {met}/{QUERIES}; answered by {stages:?}",
        outside.map_or(String::new(), |m| format!(" within {m} m outside the box")),
        p50 * 1e3,
        p99 * 1e3,
        max * 1e3,
        times.iter().sum::<f64>() / times.len() as f64 * 1e3
    );
    println!(
        "  the {} answered by stage map: p50 {:.3} ms, p99 {:.3} ms; median naturalness of the met answers {:.3}",
        map_times.len(),
        quantile(&map_times, 0.5) * 1e3,
        quantile(&map_times, 0.99) * 1e3,
        quantile(&nat, 0.5)
    );
    let strike = pool.install(|| strikes(&m))?;
    if let Some(j) = json {
        let v = serde_json::json!({
            "workload": "query", "queries": QUERIES, "outside_m": outside, "p50_s": p50, "p99_s": p99, "max_s": max,
            "met": met, "stages": stages, "strike": strike,
        });
        io::atomic::write_bytes(j, format!("{v}\n").as_bytes())?;
    }
    Ok(ExitCode::SUCCESS)
}

/// The `p` quantile of `v` (nearest rank; NaN for none).
fn quantile(v: &[f64], p: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s.get(((s.len().max(1) - 1) as f64 * p).round() as usize)
        .copied()
        .unwrap_or(f64::NAN)
}

/// The incoming balls (module docs), on the current (one-thread) pool: prints the line
/// and returns its JSON.
fn strikes(m: &StyleMap) -> Result<serde_json::Value> {
    let opts = QueryOptions::default();
    let setup = m.setup().clone();
    let t_m = m.situation().duration;
    let sobol = Sobol::new(3, 4242)?;
    let mut rng = Rng::new(22);
    let mut balls = Vec::new();
    for i in 0..STRIKES {
        let mut u = [0.0; 3];
        sobol.point(i as u32, &mut u);
        let p = m.file().build.ball_box.at(&u);
        let at_rest = m.query(
            &Target::Ball(Ball::at(p, m.file().build.radius)),
            &setup,
            &opts,
        )?;
        let t_p = match (at_rest.met, at_rest.best.measures.miss_time) {
            (true, Some(t)) => t,
            _ => 0.55 * t_m,
        };
        let tc = t_p * (0.9 + 0.2 * rng.uniform());
        let speed = 2.0 + 4.0 * rng.uniform();
        let d = [-1.0, 1.4 * rng.uniform() - 0.7, 1.4 * rng.uniform() - 0.7];
        let dn = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let g = DEFAULT_GRAVITY;
        let vc: [f64; 3] = std::array::from_fn(|k| speed * d[k] / dn);
        let ball = Ball::flying(
            BallTrack::Ballistic(Ballistic::through(p, vc, tc, g)),
            0.015,
        );
        balls.push((Target::Ball(ball), at_rest.met));
    }
    let spec = SituationSpec {
        duration_range: Some((0.8 * t_m, 1.2 * t_m)),
        ..Default::default()
    };
    let situation = m.situation().with(&spec, "bench", "")?;
    m.query_strike(&balls[0].0, &situation, &opts)?;
    let (mut times, mut met, mut hittable, mut met_hittable) = (Vec::new(), 0, 0, 0);
    for (t, at_rest) in &balls {
        let t0 = Instant::now();
        let (r, _) = m.query_strike(t, &situation, &opts)?;
        times.push(t0.elapsed().as_secs_f64());
        met += r.met as usize;
        hittable += *at_rest as usize;
        met_hittable += (r.met && *at_rest) as usize;
    }
    let (p50, p99, max) = (
        quantile(&times, 0.5),
        quantile(&times, 0.99),
        quantile(&times, 1.0),
    );
    println!(
        "strike: {STRIKES} incoming balls through the box, duration free in [{:.3}, {:.3}] s, one core: p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms; met {met}/{STRIKES} from the map (no fallback); {met_hittable}/{hittable} of those through a point the map meets at rest",
        0.8 * t_m,
        1.2 * t_m,
        p50 * 1e3,
        p99 * 1e3,
        max * 1e3,
    );
    Ok(serde_json::json!({
        "balls": STRIKES, "p50_s": p50, "p99_s": p99, "max_s": max, "met": met,
        "hittable_at_rest": hittable, "met_hittable": met_hittable,
    }))
}
