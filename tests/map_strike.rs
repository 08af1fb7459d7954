//! A style map answers incoming balls (issue 22 item 5): a small map of the built-in
//! swings (balls at rest), then 20 seeded incoming ballistic balls whose tracks cross the
//! map's box (the generator of `tests/strike.rs`, here through points of the map's box),
//! 1.5 cm radius, the duration free in [0.6, 0.9] s, answered by
//! [`StyleMap::query_strike`] with no fallback: at least 95 % met, every met answer
//! re-measured on the f64 motion of its chosen style and duration against the ball's own
//! track at the motion's own times, every chosen duration inside the range. Through the
//! answering layer the same balls route to the map (stage `map-strike`).

use std::path::Path;
use std::sync::OnceLock;

use sdmp::arm::Arm;
use sdmp::io::target::Entry;
use sdmp::map::strike::STAGE_STRIKE;
use sdmp::map::{self, InterpolantKind, QueryOptions, StyleMap};
use sdmp::measure;
use sdmp::sweep::{Situation, SituationSpec};
use sdmp::task::track::{closest_approach_at, BallTrack, Ballistic};
use sdmp::task::{Ball, Target};

use crate::map::{hitting_box, input};
use crate::strike::incoming;

/// Map balls: more than `tests/map.rs`'s 24, so the warm starts are near.
const POINTS: u32 = 48;

fn loaded() -> &'static StyleMap {
    static S: OnceLock<StyleMap> = OnceLock::new();
    S.get_or_init(|| {
        let f = map::build(&input(None, POINTS, InterpolantKind::Knn), &|_, _| {}).unwrap();
        StyleMap::from_file(f, Path::new("map.json")).unwrap()
    })
}

fn free(m: &StyleMap, range: (f64, f64)) -> Situation {
    let spec = SituationSpec {
        duration_range: Some(range),
        ..Default::default()
    };
    m.situation().with(&spec, "test", "").unwrap()
}

/// The miss of `style` at `situation`, re-measured on the f64 motion against the ball's
/// track at the motion's own times.
fn remeasured(m: &StyleMap, ball: &Ball, situation: &Situation, style: &[f64]) -> f64 {
    let setup = m.setup_for(situation);
    let mo = measure::motion(m.fitted_model(), m.arm(), &setup, style).unwrap();
    closest_approach_at(
        ball.track.as_ref().unwrap(),
        &mo.trajectory.t,
        &mo.tip,
        (0, mo.tip.len() - 1),
    )
    .distance
}

#[test]
fn incoming_balls_are_answered_from_the_map() {
    let m = loaded();
    let situation = free(m, (0.6, 0.9));
    let opts = QueryOptions::default();
    let balls = incoming(20, 22);
    let mut met = 0;
    let mut times = Vec::new();
    for (i, ball) in balls.iter().enumerate() {
        let target = Target::Ball(ball.clone());
        let t = std::time::Instant::now();
        let (r, chosen) = m.query_strike(&target, &situation, &opts).unwrap();
        times.push(t.elapsed().as_secs_f64());
        assert_eq!(chosen.source.duration, "search");
        assert!(
            (0.6..=0.9).contains(&chosen.duration),
            "ball {i}: {}",
            chosen.duration
        );
        assert_eq!(r.best.stage, STAGE_STRIKE);
        let miss = remeasured(m, ball, &chosen, &r.best.style);
        eprintln!(
            "ball {i}: met {} miss {miss:.4}, duration {:.3}, naturalness {:.2}, {:.2} ms",
            r.met,
            chosen.duration,
            r.best.measures.naturalness,
            times[i] * 1e3
        );
        if r.met {
            assert!(miss <= ball.radius, "ball {i}: {miss}");
            met += 1;
        }
    }
    assert!(
        met * 100 >= balls.len() * 95,
        "{met} of {} met",
        balls.len()
    );
}

#[test]
fn a_fixed_duration_is_kept_and_the_answer_re_measures() {
    let m = loaded();
    let situation = m.situation();
    let opts = QueryOptions::default();
    for (i, ball) in incoming(6, 5).iter().enumerate() {
        let target = Target::Ball(ball.clone());
        let (r, chosen) = m.query_strike(&target, &situation, &opts).unwrap();
        assert_eq!(chosen.duration.to_bits(), situation.duration.to_bits());
        assert_eq!(chosen.source.duration, situation.source.duration);
        if r.met {
            let miss = remeasured(m, ball, &chosen, &r.best.style);
            assert!(miss <= ball.radius, "ball {i}: {miss}");
        }
    }
}

#[test]
fn a_ball_at_rest_is_not_a_strike_query() {
    let m = loaded();
    let target = Target::Ball(Ball::at(hitting_box().at(&[0.5; 3]), 0.01));
    let err = m
        .query_strike(&target, &m.situation(), &QueryOptions::default())
        .unwrap_err();
    assert!(err.to_string().contains("at rest"), "{err}");
}

#[test]
fn a_track_that_misses_the_box_is_not_met_without_fallback() {
    let m = loaded();
    // far above the arm, flying sideways
    let mut ball = Ball::at([0.0, 0.0, 3.0], 0.015);
    ball.track = Some(BallTrack::Ballistic(Ballistic {
        t0: 0.0,
        position: [0.0, -2.0, 3.0],
        velocity: [0.0, 4.0, 0.0],
        gravity: [0.0; 3],
    }));
    let target = Target::Ball(ball);
    let (r, chosen) = m
        .query_strike(&target, &free(m, (0.6, 0.9)), &QueryOptions::default())
        .unwrap();
    assert!(!r.met);
    assert!((0.6..=0.9).contains(&chosen.duration));
}

#[test]
fn the_answering_layer_routes_a_flying_ball_to_the_map() {
    let m = loaded();
    let ball = incoming(1, 22).remove(0);
    let entries = vec![Entry {
        target: Target::Ball(ball),
        situation: SituationSpec {
            duration_range: Some((0.6, 0.9)),
            ..Default::default()
        },
        field: String::new(),
    }];
    let entries = sdmp::answer::situated(entries, "targets.json");
    let arm: Arm = m.arm().clone();
    let src = sdmp::answer::Source::of_map(m, Path::new("map.json"), &arm).unwrap();
    let q = sdmp::answer::Question {
        entries: &entries,
        flags: &SituationSpec::default(),
        map: Some(m),
        sources: sdmp::answer::Sources::one(src),
        arm: (arm, "built-in".into()),
        arm_inputs: Default::default(),
    };
    let opts = sdmp::answer::Options {
        no_fallback: true,
        ..Default::default()
    };
    let (mut run, _) = sdmp::answer::Answerer::new(q, opts).unwrap();
    struct Keep(Vec<(String, bool, Situation)>);
    impl sdmp::answer::Sink for Keep {
        fn answer(
            &mut self,
            _: usize,
            a: sdmp::Result<sdmp::answer::Answered<'_>>,
        ) -> sdmp::Result<()> {
            let a = a?;
            let r = a.result;
            self.0
                .push((r.best.stage.clone(), r.met, r.situation.clone().unwrap()));
            Ok(())
        }
    }
    let mut sink = Keep(Vec::new());
    run.run(&[false], &mut sink).unwrap();
    let (stage, _, situation) = &sink.0[0];
    assert_eq!(stage, STAGE_STRIKE);
    assert_eq!(situation.source.duration, "search");
    assert!((0.6..=0.9).contains(&situation.duration));
}

/// A flying ball the map cannot answer (its track never crosses the box) falls back to
/// the timing sweep: the map's stage first, then the sweep's durations; the duration
/// chosen is in the range.
#[test]
fn an_unanswered_flying_ball_falls_back_to_the_timing_sweep() {
    let m = loaded();
    let mut ball = Ball::at([0.0, 0.0, 3.0], 0.015);
    ball.track = Some(BallTrack::Ballistic(Ballistic {
        t0: 0.0,
        position: [0.0, -2.0, 3.0],
        velocity: [0.0, 4.0, 0.0],
        gravity: [0.0; 3],
    }));
    let target = Target::Ball(ball);
    let mut cfg = sdmp::sweep::SweepConfig {
        samples: 1024,
        rounds: 1,
        ..Default::default()
    };
    cfg.cem.per_mode = 256;
    let mut lazy = map::LazyEngine::new(|| {
        Ok(Box::new(sdmp::engine::cpu::CpuEngine::new()) as Box<dyn sdmp::engine::Engine>)
    });
    let (r, chosen) = m
        .query_strike_or_sweep(
            &target,
            &free(m, (0.6, 0.9)),
            &QueryOptions::default(),
            &mut lazy,
            &cfg,
            &mut |_| {},
        )
        .unwrap();
    assert!(lazy.is_made());
    assert!(!r.met);
    assert_eq!(r.stages[0].name, STAGE_STRIKE);
    // the ball stays 3 m up, out of the arm's reach over the whole range: the timing
    // sweep makes its one reduced search at the longest duration (no timing grid)
    assert!(r.stages.iter().any(|s| s.name == "cover"), "{:?}", r.stages);
    assert!(r.unreachable_reason.is_some());
    assert_eq!(chosen.duration, 0.9);
    assert_eq!(chosen.source.duration, "search");
}
