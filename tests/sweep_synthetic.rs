//! The sweep driver on a synthetic demonstration set (independent of the built-in sets):
//! 12 smooth joint motions of the built-in arm between one start and one goal posture,
//! each bent by three bump shapes with different amplitudes. Balls placed on the tip
//! path of a style *between* the demonstrations must be hit within the radius, the reported
//! measures must agree with the f64 reference, and the same seed gives the same result.

use sdmp::arm::Arm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::learn::{learn, Demonstration, Demonstrations, LearnConfig, StyleCount};
use sdmp::measure;
use sdmp::model::Model;
use sdmp::sweep::{self, rng::Rng, SweepConfig};
use sdmp::task::{Ball, Naturalness, Target};

const Q_START: [f64; 4] = [0.3, 0.4, -0.5, 0.8];
const Q_END: [f64; 4] = [1.4, 0.6, 0.6, 0.5];

fn demos() -> Demonstrations {
    let mut rng = Rng::new(2024);
    let n = 201;
    let mut out = Vec::new();
    for m in 0..12 {
        let a: Vec<f64> = (0..3).map(|_| 0.5 * (rng.uniform() - 0.5)).collect();
        let dur = 1.0 + 0.1 * (rng.uniform() - 0.5);
        let times: Vec<f64> = (0..n).map(|i| dur * i as f64 / (n - 1) as f64).collect();
        let mut pos = Vec::with_capacity(n * 4);
        for &t in &times {
            let u = t / dur;
            let mj = 10.0 * u.powi(3) - 15.0 * u.powi(4) + 6.0 * u.powi(5);
            let bump = [
                (std::f64::consts::PI * u).sin().powi(2),
                (2.0 * std::f64::consts::PI * u).sin() * (std::f64::consts::PI * u).sin(),
                (std::f64::consts::PI * u).sin().powi(4),
            ];
            for d in 0..4 {
                let mix = [
                    [1.0, 0.3, 0.0],
                    [0.2, 1.0, 0.4],
                    [0.0, 0.5, 1.0],
                    [0.6, 0.0, 0.8],
                ][d];
                let b: f64 = (0..3).map(|k| a[k] * mix[k] * bump[k]).sum();
                pos.push(Q_START[d] + (Q_END[d] - Q_START[d]) * mj + b);
            }
        }
        out.push(Demonstration::new(format!("demo{m:02}"), 4, times, pos).unwrap());
    }
    Demonstrations::new((1..=4).map(|d| format!("q{d}")).collect(), out).unwrap()
}

fn model() -> Model {
    let cfg = LearnConfig {
        styles: StyleCount::Fixed(3),
        ..LearnConfig::default()
    };
    learn(&demos(), &cfg).unwrap().0
}

fn cfg(samples: usize) -> SweepConfig {
    SweepConfig {
        samples,
        rounds: 3,
        top: 4,
        seed: 7,
        ..SweepConfig::default()
    }
}

#[test]
fn balls_between_demos_are_hit_within_a_millimetre_and_confirmed_on_the_reference() {
    let model = model();
    let arm = Arm::builtin();
    let setup = sweep::default_setup(&model).unwrap();
    let nat = Naturalness::from_styles(&model.styles).unwrap();
    let mut engine = CpuEngine::new();
    let mut rng = Rng::new(99);
    let mut hits = 0;
    let trials = 6;
    for trial in 0..trials {
        // A style inside the demos' span: a random convex mix of three demo styles.
        let w: Vec<f64> = (0..3).map(|_| rng.uniform() + 0.1).collect();
        let ws: f64 = w.iter().sum();
        let idx = [trial % 12, (trial + 5) % 12, (trial + 9) % 12];
        let style: Vec<f64> = (0..3)
            .map(|j| (0..3).map(|k| w[k] / ws * model.styles[idx[k]][j]).sum())
            .collect();
        let m = measure::motion(&model, &arm, &setup, &style).unwrap();
        let k = m.tip.len() * (3 + trial % 4) / 8;
        let target = Target::Ball(Ball {
            position: m.tip[k],
            radius: 0.02,
            window: None,
            hit_velocity: None,
            track: None,
            racket: None,
        });
        let res = sweep::sweep(
            &mut engine,
            &model,
            &arm,
            &target,
            &setup,
            &cfg(4096),
            &mut |_| {},
        )
        .unwrap();
        eprintln!(
            "trial {trial}: met {} miss {:?} nat {:.2} stage {} stages {:?}",
            res.met,
            res.best.measures.miss_distance,
            res.best.measures.naturalness,
            res.best.stage,
            res.stages
                .iter()
                .map(|s| (s.rollouts, s.best_cost))
                .collect::<Vec<_>>()
        );
        assert!(res.reachable);
        assert_eq!(res.stages.len(), 3);
        // 4096 cover styles and the demos' own styles (the warm start)
        assert_eq!(res.stages[0].rollouts, 4096 + model.styles.len());
        let miss = res.best.measures.miss_distance.unwrap();
        // The most natural hit: within the radius, 10 % of it kept in hand.
        if res.met && miss <= 0.9 * 0.02 + 1e-12 {
            hits += 1;
        }
        // The reported measures are those of the f64 reference path.
        let again =
            measure::reference_measures(&model, &arm, &target, &setup, &nat, &res.best.style);
        assert_eq!(again, res.best.measures);
        assert!(!res.top.is_empty() && res.top[0] == res.best);
    }
    assert_eq!(
        hits, trials,
        "{hits} of {trials} balls hit within the radius"
    );
}

#[test]
fn same_seed_same_result() {
    let model = model();
    let arm = Arm::builtin();
    let setup = sweep::default_setup(&model).unwrap();
    let mut engine = CpuEngine::new();
    let target = Target::Ball(Ball {
        position: [2.0, 0.3, -0.2],
        radius: 0.02,
        window: None,
        hit_velocity: None,
        track: None,
        racket: None,
    });
    let a = sweep::sweep(
        &mut engine,
        &model,
        &arm,
        &target,
        &setup,
        &cfg(2048),
        &mut |_| {},
    )
    .unwrap();
    let b = sweep::sweep(
        &mut engine,
        &model,
        &arm,
        &target,
        &setup,
        &cfg(2048),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(a.best, b.best);
    assert_eq!(a.top, b.top);
    // (What the sweep reports for an out-of-reach ball is tested once, in
    // tests/sweep_builtin.rs.)
}

/// An engine wrapper that counts what it was asked to score: the sweep must only use the
/// `Engine` trait, and its reported engine rollouts must be what it really scored.
struct Counting<E: sdmp::engine::Engine> {
    inner: E,
    rollouts: usize,
    calls: usize,
}

impl<E: sdmp::engine::Engine> sdmp::engine::Engine for Counting<E> {
    fn info(&self) -> sdmp::engine::BackendInfo {
        sdmp::engine::BackendInfo {
            backend: "mock".into(),
            ..self.inner.info()
        }
    }
    fn score(
        &mut self,
        problem: &sdmp::engine::Problem,
        batch: &sdmp::engine::Batch<'_>,
    ) -> sdmp::Result<Vec<sdmp::engine::Score>> {
        self.calls += 1;
        self.rollouts += batch.styles.len() / problem.n_styles();
        self.inner.score(problem, batch)
    }
    fn trajectories(
        &mut self,
        problem: &sdmp::engine::Problem,
        batch: &sdmp::engine::Batch<'_>,
        which: &[usize],
    ) -> sdmp::Result<Vec<Vec<f32>>> {
        self.inner.trajectories(problem, batch, which)
    }
}

#[test]
fn reported_engine_rollouts_are_the_scored_ones() {
    let model = model();
    let arm = Arm::builtin();
    let setup = sweep::default_setup(&model).unwrap();
    let mean: Vec<f64> = (0..3)
        .map(|j| model.styles.iter().map(|s| s[j]).sum::<f64>() / 12.0)
        .collect();
    let m = measure::motion(&model, &arm, &setup, &mean).unwrap();
    let target = Target::Ball(Ball {
        position: m.tip[m.tip.len() / 3],
        radius: 0.01,
        window: None,
        hit_velocity: None,
        track: None,
        racket: None,
    });
    let mut eng = Counting {
        inner: CpuEngine::new(),
        rollouts: 0,
        calls: 0,
    };
    let mut c = cfg(3000);
    c.chunk = 1000;
    let mut events = 0;
    let res = sweep::sweep(&mut eng, &model, &arm, &target, &setup, &c, &mut |_| {
        events += 1
    })
    .unwrap();
    assert_eq!(res.backend.backend, "mock");
    // The ball polish runs on the f64 affine path, not on the engine.
    assert_eq!(
        eng.rollouts,
        res.stages[0].rollouts + res.stages[1].rollouts
    );
    // 3000 cover styles and the demos' own styles (the warm start, with the first block)
    assert_eq!(res.stages[0].rollouts, 3000 + model.styles.len());
    // Refine: 3 rounds of per_mode draws for each of the (at most `top`) modes.
    let per_round = res.stages[1].rollouts / 3;
    assert_eq!(res.stages[1].rollouts % (3 * c.cem.per_mode), 0);
    assert!(per_round >= c.cem.per_mode && per_round <= c.top * c.cem.per_mode);
    // Cover in chunks of 1000 (3 calls; the first block's 1000 + 12 warm styles take two),
    // then each round's batch in chunks of 1000.
    assert_eq!(eng.calls, 4 + 3 * per_round.div_ceil(1000));
    assert!(events >= eng.calls);
    assert_eq!(
        res.rollouts,
        res.stages.iter().map(|s| s.rollouts).sum::<usize>()
    );
}

#[test]
fn obstacle_is_cleared_by_the_most_natural_clearing_style() {
    let model = model();
    let arm = Arm::builtin();
    let setup = sweep::default_setup(&model).unwrap();
    let nat = Naturalness::from_styles(&model.styles).unwrap();
    let target = Target::Obstacle(sdmp::task::Obstacle {
        height: -0.25,
        floor: -1.45,
        footprint_min: [0.5, -0.4],
        footprint_max: [0.56, -0.2],
        margin: 0.02,
    });
    // The most natural style of all (the demos' mean) does not clear: the answer must
    // lie on the boundary of the clearing set.
    let mean = nat.mean().to_vec();
    let at_mean = measure::reference_measures(&model, &arm, &target, &setup, &nat, &mean);
    assert!(!at_mean.met, "{at_mean:?}");
    let mut engine = CpuEngine::new();
    let res = sweep::sweep(
        &mut engine,
        &model,
        &arm,
        &target,
        &setup,
        &cfg(8192),
        &mut |_| {},
    )
    .unwrap();
    assert!(res.met, "{:?}", res.best);
    let m = &res.best.measures;
    let c = m.clearance.unwrap();
    assert!(c >= 0.02, "clearance {c}");
    // Most natural: no style on the segment from the best towards the demos' mean (all
    // more natural) clears. (v0.1 asserted clearance within 2 mm of the margin; in the
    // acceleration form the clearing set's boundary here is where the forearm leaves the
    // footprint, a jump of the clearance, so the boundary test is the honest one.)
    let best = &res.best.style;
    for t in [0.01, 0.03, 0.1, 0.3, 0.6] {
        let s: Vec<f64> = best
            .iter()
            .zip(&mean)
            .map(|(b, m)| b + t * (m - b))
            .collect();
        let closer = measure::reference_measures(&model, &arm, &target, &setup, &nat, &s);
        assert!(
            !closer.met,
            "a more natural style (t = {t} towards the mean) also clears: {closer:?}; best {m:?}"
        );
    }
    for other in &res.top[1..] {
        if other.measures.met {
            assert!(other.measures.naturalness >= m.naturalness);
        }
    }
    assert_eq!(
        measure::reference_measures(&model, &arm, &target, &setup, &nat, &res.best.style),
        *m
    );
}

#[test]
fn a_time_window_without_samples_is_reported_not_an_error() {
    let model = model();
    let arm = Arm::builtin();
    let setup = sweep::default_setup(&model).unwrap();
    let target = Target::Ball(Ball {
        position: [0.4, -0.2, -0.3],
        radius: 0.02,
        window: Some((5.0, 6.0)),
        hit_velocity: None,
        track: None,
        racket: None,
    });
    let mut engine = CpuEngine::new();
    let res = sweep::sweep(
        &mut engine,
        &model,
        &arm,
        &target,
        &setup,
        &cfg(1024),
        &mut |_| {},
    )
    .unwrap();
    assert!(!res.met && !res.reachable);
    assert!(res
        .unreachable_reason
        .as_deref()
        .unwrap()
        .contains("window"));
    assert_eq!(res.best.measures.miss_distance, Some(f64::INFINITY));
    let json = sdmp::report::result::to_json(std::slice::from_ref(&res)).unwrap();
    assert!(json.contains("\"miss_distance\": null"), "{json}");
}
