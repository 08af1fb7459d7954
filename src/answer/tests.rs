use super::*;
use crate::sweep::shared::SharedCover;
use crate::task::Ball;

#[test]
fn strategy_is_map_with_a_map_else_as_asked() {
    use BackendChoice::{Auto, Cpu, Gpu};
    assert_eq!(strategy(true, Search::Sweep, 5, Cpu), Strategy::Map);
    assert_eq!(strategy(true, Search::Shared, 5, Cpu), Strategy::Map);
    assert_eq!(strategy(false, Search::Shared, 0, Gpu), Strategy::Shared);
    assert_eq!(strategy(false, Search::Sweep, 9, Cpu), Strategy::Sweep);
    assert_eq!(strategy(false, Search::Auto, 2, Auto), Strategy::Shared);
    assert_eq!(strategy(false, Search::Auto, 2, Cpu), Strategy::Shared);
    assert_eq!(strategy(false, Search::Auto, 1, Cpu), Strategy::Sweep);
    assert_eq!(strategy(false, Search::Auto, 2, Gpu), Strategy::Sweep);
}

/// Collects every answer (errors as text).
#[derive(Default)]
struct Collect {
    got: Vec<(usize, std::result::Result<SweepResult, String>)>,
    stop_after: Option<usize>,
}

impl Sink for Collect {
    fn interrupted(&self) -> bool {
        self.stop_after.is_some_and(|n| self.got.len() >= n)
    }
    fn answer(&mut self, index: usize, answer: Result<Answered<'_>>) -> Result<()> {
        self.got
            .push((index, answer.map(|a| a.result).map_err(|e| e.to_string())));
        Ok(())
    }
}

fn ball(position: [f64; 3]) -> Entry {
    Entry {
        target: Target::Ball(Ball {
            position,
            radius: 0.02,
            window: None,
            hit_velocity: None,
            track: None,
            racket: None,
        }),
        situation: SituationSpec::default(),
        field: String::new(),
    }
}

fn small_cfg() -> SweepConfig {
    SweepConfig {
        samples: 512,
        min_samples: 256,
        rounds: 1,
        top: 2,
        ..SweepConfig::default()
    }
}

fn swing() -> Source {
    let arm = Arm::builtin();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/demos/swing");
    Source::new(learn_default(&dir).unwrap(), &arm, "swing".into(), None).unwrap()
}

/// The same searches' answers, but for the wall times.
fn same(a: &SweepResult, b: &SweepResult) {
    assert_eq!(a.best, b.best);
    assert_eq!(a.top, b.top);
    assert_eq!(a.met, b.met);
    assert_eq!(a.rollouts, b.rollouts);
}

/// The shared strategy answers every ball as its situation's cover table does directly,
/// in target order, skipping the done ones, and labels them; the sweep strategy as the
/// sweep on the CPU engine does.
#[test]
fn answers_are_the_searches_own() {
    let src = swing();
    let arm = Arm::builtin();
    let entries = situated(
        vec![
            ball([0.40, -0.30, -0.20]),
            ball([0.36, -0.42, -0.29]),
            ball([0.30, -0.35, -0.25]),
        ],
        "test",
    );
    let flags = SituationSpec::default();
    let cfg = small_cfg();
    let setup = src.fit.setup(&Situation::default_for(&src.user).unwrap());
    let table = SharedCover::new(&src.fit.fitted, &arm, &setup, &cfg, 256, false).unwrap();
    let mut eng = crate::engine::cpu::CpuEngine::new();
    for search in [Search::Auto, Search::Sweep] {
        let q = Question {
            entries: &entries,
            flags: &flags,
            map: None,
            sources: Sources::one(src.clone()),
            arm: (arm.clone(), "arm".into()),
            arm_inputs: Inputs::default(),
        };
        let opts = Options {
            cfg: cfg.clone(),
            search,
            backend: BackendChoice::Cpu,
            ..Options::default()
        };
        let (mut run, note) = Answerer::new(q, opts).unwrap();
        assert!(note.is_none());
        let mut sink = Collect::default();
        let stopped = run.run(&[false, true, false], &mut sink).unwrap();
        assert!(!stopped);
        assert_eq!(sink.got.iter().map(|g| g.0).collect::<Vec<_>>(), [0, 2]);
        for (ti, r) in &sink.got {
            let r = r.as_ref().unwrap();
            let t = &entries[*ti].0.target;
            let want = match search {
                Search::Auto => {
                    assert_eq!(run.strategy(), Strategy::Shared);
                    table.sweep(&src.fit.fitted, &arm, t, &cfg).unwrap()
                }
                _ => {
                    assert_eq!(run.strategy(), Strategy::Sweep);
                    sweep::sweep(
                        &mut eng,
                        &src.fit.fitted,
                        &arm,
                        t,
                        &setup,
                        &cfg,
                        &mut |_| {},
                    )
                    .unwrap()
                }
            };
            same(r, &want);
            assert_eq!((r.model.as_str(), r.arm.as_str()), ("swing", "arm"));
            assert!(r.situation.is_some() && r.inputs.is_none());
        }
    }
}

/// An interrupting sink stops the run before the next target; a situation that does not
/// fit the model is that target's error, not the run's.
#[test]
fn interruption_and_errors_per_target() {
    let src = swing();
    let arm = Arm::builtin();
    let mut bad = ball([0.4, -0.3, -0.2]);
    bad.situation.start = Some(vec![0.0]);
    let entries = situated(
        vec![bad, ball([0.36, -0.42, -0.29]), ball([0.3, -0.3, -0.3])],
        "t",
    );
    let flags = SituationSpec::default();
    let q = Question {
        entries: &entries,
        flags: &flags,
        map: None,
        sources: Sources::one(src),
        arm: (arm, "arm".into()),
        arm_inputs: Inputs::default(),
    };
    let opts = Options {
        cfg: small_cfg(),
        search: Search::Shared,
        backend: BackendChoice::Cpu,
        ..Options::default()
    };
    let (mut run, _) = Answerer::new(q, opts).unwrap();
    let mut sink = Collect {
        stop_after: Some(2),
        ..Collect::default()
    };
    assert!(run.run(&[false; 3], &mut sink).unwrap());
    assert_eq!(sink.got.len(), 2);
    assert!(
        sink.got[0].1.as_ref().is_err_and(|e| e.contains("t: ")),
        "{:?}",
        sink.got[0].1.as_ref().err()
    );
    assert!(sink.got[1].1.is_ok());
}

/// The shared cover's size is checked only when the shared search runs.
#[test]
fn shared_samples_are_checked_for_the_shared_search() {
    let arm = Arm::builtin();
    let entries = situated(vec![ball([0.4, -0.3, -0.2]), ball([0.3, -0.3, -0.3])], "t");
    let flags = SituationSpec::default();
    for (search, ok) in [(Search::Shared, false), (Search::Sweep, true)] {
        let q = Question {
            entries: &entries,
            flags: &flags,
            map: None,
            sources: Sources::builtin(),
            arm: (arm.clone(), "arm".into()),
            arm_inputs: Inputs::default(),
        };
        let opts = Options {
            search,
            backend: BackendChoice::Cpu,
            shared_samples: Some(0),
            ..Options::default()
        };
        let r = Answerer::new(q, opts);
        assert_eq!(r.is_ok(), ok);
        if let Err(e) = r {
            assert!(e.to_string().contains("--shared-samples"), "{e}");
        }
    }
}
