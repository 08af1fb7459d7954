//! The smooth start options (issue 23, section 5): the start weight `w(x) = x (1 - ln x)`
//! ([`StartTerm::Smooth`]), the forcing's onset gate ([`KernelConfig::gate`]) and 100
//! kernels, measured against the demos of the swing set, and run by every engine.

use sdmp::dmp::StartTerm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::engine::{Batch, Engine, Objective, Problem};
use sdmp::learn::{self, Demonstrations, KernelConfig, LearnConfig};
use sdmp::model::Model;
use sdmp::rollout::{rollout, rollout_f32, AffineRollout, RolloutSpec};
use sdmp::smoothness::jerk_figures;

fn swing() -> Demonstrations {
    sdmp::io::demos::load("examples/demos/swing").unwrap()
}

fn smooth_config() -> LearnConfig {
    let mut cfg = LearnConfig::default();
    cfg.constants.start = StartTerm::Smooth;
    cfg.kernels = KernelConfig {
        count: 100,
        width_factor: 1.0,
        gate: 0.02,
        smooth_count: None,
    };
    cfg.options.gpr_length = 1.0; // the same length in time as 0.5 of the 50-kernel spacing
    cfg
}

/// The defaults before the smoothness rule: 50 kernels, no gate.
fn ungated_50() -> LearnConfig {
    let mut cfg = LearnConfig::default();
    cfg.kernels.gate = 0.0;
    cfg.kernels.smooth_count = None;
    cfg
}

/// Worst jerk ripple over the demos, resampled uniformly.
fn demos_ripple(demos: &Demonstrations) -> f64 {
    demos.demos().iter().map(demo_ripple).fold(0.0, f64::max)
}

/// The jerk ripple of one demo, resampled uniformly.
fn demo_ripple(d: &sdmp::learn::Demonstration) -> f64 {
    let (n, dn) = (d.samples(), d.dofs());
    let dt = d.duration() / (n - 1) as f64;
    let mut q = vec![0.0; n * dn];
    for c in 0..n {
        d.interpolate(d.times()[0] + c as f64 * dt, &mut q[c * dn..(c + 1) * dn]);
    }
    jerk_figures(&q, dn, dt).unwrap().ripple
}

/// (worst reproduction jerk ripple, worst exact |q̈(0)|, worst RMSE) of `model`.
fn reproductions(model: &Model, report: &learn::LearnReport, m: usize) -> (f64, f64, f64) {
    let dn = model.dofs();
    let (mut ripple, mut a0) = (0.0f64, 0.0f64);
    for k in 0..m {
        let spec = RolloutSpec::for_demo(model, k).unwrap();
        let t = rollout(model, &spec).unwrap();
        ripple = ripple.max(jerk_figures(&t.positions, dn, spec.dt).unwrap().ripple);
        a0 = t.accelerations[..dn].iter().fold(a0, |m, v| m.max(v.abs()));
    }
    let rmse = report.demos.iter().map(|r| r.rmse).fold(0.0, f64::max);
    (ripple, a0, rmse)
}

#[test]
fn the_smooth_options_bring_the_swing_start_and_jerk_ripple_to_the_demos() {
    let demos = swing();
    let worst_demo = demos_ripple(&demos);
    let (base, base_report) = learn::learn(&demos, &ungated_50()).unwrap();
    let (model, report) = learn::learn(&demos, &smooth_config()).unwrap();
    assert_eq!(model.constants.start, StartTerm::Smooth);
    assert!(
        model.kernels.gate.is_some(),
        "the swings start at rest: gated"
    );
    let (r0, a00, rmse0) = reproductions(&base, &base_report, demos.len());
    let (r1, a01, rmse1) = reproductions(&model, &report, demos.len());
    // measured: ripple 0.69 -> 0.028 (demos' worst 0.066); |q̈(0)| 1.36 -> 0 rad/s²
    // (the demos are minimum-jerk from rest: 0); RMSE 0.0007 both
    assert!(
        r0 > 5.0 * worst_demo,
        "50 ungated: {r0} vs demos {worst_demo}"
    );
    assert!(r1 <= 1.5 * worst_demo, "smooth: {r1} vs demos {worst_demo}");
    assert!(a00 > 0.5, "ungated start acceleration {a00}");
    // the gate makes the forcing 0 at x = 1, and the start term cancels the spring there
    assert!(a01 < 1e-9, "gated start acceleration {a01}");
    assert!(rmse1 <= 1.1 * rmse0, "{rmse1} vs {rmse0}");
}

#[test]
fn a_smooth_start_model_runs_the_same_in_every_engine() {
    let demos = swing();
    let (model, _) = learn::learn(&demos, &smooth_config()).unwrap();
    let sit = sdmp::sweep::situation::Situation::default_for(&model).unwrap();
    let setup = sit.setup();
    let style = model.styles[2].clone();
    let spec = setup.spec(&style);
    let t = rollout(&model, &spec).unwrap();
    let aff = AffineRollout::positions(&model, &setup).unwrap();
    let worst = aff
        .eval(&style)
        .iter()
        .zip(&t.positions)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "affine vs reference: {worst}");
    let twin = rollout_f32(&model, &spec).unwrap();
    let worst = twin
        .iter()
        .zip(&t.positions)
        .map(|(a, b)| (*a as f64 - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-5, "f32 twin vs f64: {worst} rad");
    let problem = Problem::new(&model, None, Objective::Joint, setup.clone()).unwrap();
    let s32: Vec<f32> = style.iter().map(|v| *v as f32).collect();
    let lanes = CpuEngine::new()
        .trajectories(&problem, &Batch::new(&s32), &[0])
        .unwrap();
    assert_eq!(lanes[0], twin, "CPU lanes = f32 twin bit for bit");
}

/// The shader reads the same start-weight column: GPU scores = CPU f32 bit for bit on
/// lavapipe, trajectories within 1e-5 rad.
#[test]
#[ignore = "needs a Vulkan adapter"]
fn a_smooth_start_model_runs_bitwise_on_the_gpu() {
    use sdmp::engine::gpu::GpuConfig;
    let mut g = crate::common::require_gpu(GpuConfig::default());
    let (model, _) = learn::learn(&swing(), &smooth_config()).unwrap();
    let setup = sdmp::sweep::situation::Situation::default_for(&model)
        .unwrap()
        .setup();
    let problem = Problem::new(&model, None, Objective::Joint, setup).unwrap();
    let styles: Vec<f32> = model
        .styles
        .iter()
        .flat_map(|s| s.iter().map(|v| *v as f32))
        .collect();
    let idx: Vec<usize> = (0..model.styles.len()).collect();
    let batch = Batch::new(&styles);
    let sg = g.score(&problem, &batch).unwrap();
    let sc = CpuEngine::new().score(&problem, &batch).unwrap();
    if g.info().device_type == "Cpu" {
        let same = sg
            .iter()
            .zip(&sc)
            .filter(|(a, b)| bytemuck::bytes_of(*a) == bytemuck::bytes_of(*b))
            .count();
        assert_eq!(same, sc.len(), "GPU and CPU scores bitwise on lavapipe");
    }
    // trajectories within 1e-5 rad of the CPU's (as tests/start.rs has them)
    let gt = g.trajectories(&problem, &batch, &idx).unwrap();
    let ct = CpuEngine::new()
        .trajectories(&problem, &batch, &idx)
        .unwrap();
    let worst = gt
        .iter()
        .flatten()
        .zip(ct.iter().flatten())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-5, "GPU vs CPU trajectories: {worst} rad");
}

/// The done-when of issue 23, section 5, with the defaults (the smoothness rule of
/// [`sdmp::learn::KernelConfig`]): on every built-in set, the most natural swept motions
/// for a few of its manifest's targets have
///
/// * `|q̈(0)|` within 0.1 rad/s² of the demos', compared exact with exact: the rollout's
///   analytic start acceleration against the demos' generator (`examples/make_demos.rs`:
///   minimum-jerk profiles, a bump `b(u) ~ u^4` and noise shaped by `u^2`, and, for the
///   strikes, quintic Hermite segments with zero end accelerations, so `q̈(0) = 0`).
///   The Savitzky-Golay estimate at the first sample is no measure of it: its edge bias
///   depends on the motion's higher derivatives (swing demos 0.29 rad/s², their gated
///   100-kernel reproductions 0.55, both exactly 0) and on the strikes it is encoder noise
///   (11 rad/s² median);
/// * a jerk ripple at most 1.5x the demos' median (the same Savitzky-Golay estimator on
///   both). On the strikes the demos' jerk is encoder noise (ripple ~1), so the bound is
///   loose there; the reproductions' acceleration ripple is bounded in
///   `tests/smoothness.rs`.
#[test]
fn the_defaults_meet_the_start_and_jerk_figures_on_the_built_in_sets() {
    use sdmp::arm::Arm;
    use sdmp::sweep::{self, SweepConfig};
    use sdmp::task::{Ball, Obstacle, Target};
    let ball = |p: [f64; 3]| {
        Target::Ball(Ball {
            position: p,
            radius: 0.01,
            window: None,
            hit_velocity: None,
            track: None,
            racket: None,
        })
    };
    let sets: [(&str, Arm, Vec<Target>); 3] = [
        (
            "swing",
            Arm::builtin(),
            vec![ball([0.3647, -0.4216, -0.2916]), ball([0.40, -0.30, -0.20])],
        ),
        (
            "reach",
            Arm::builtin(),
            [-0.45, -0.3]
                .iter()
                .map(|h| {
                    Target::Obstacle(Obstacle {
                        height: *h,
                        floor: -1.45,
                        footprint_min: [0.29, -0.26],
                        footprint_max: [0.41, -0.1],
                        margin: 0.02,
                    })
                })
                .collect(),
        ),
        (
            "strikes",
            Arm::from_urdf_file("examples/arm7.urdf", None, None).unwrap(),
            vec![ball([0.7385, -0.2953, 1.0071]), ball([0.72, -0.22, 1.02])],
        ),
    ];
    let mut cfg = SweepConfig {
        samples: 4096,
        rounds: 2,
        top: 4,
        seed: 3,
        ..SweepConfig::default()
    };
    cfg.cem.per_mode = 512;
    let mut report = Vec::new();
    for (set, arm, targets) in &sets {
        let demos = sdmp::io::demos::load(format!("examples/demos/{set}")).unwrap();
        let demo_ripple = demos_ripples(&demos);
        let (model, learned) = learn::learn(&demos, &LearnConfig::default()).unwrap();
        assert!(
            model.kernels.gate.is_some(),
            "{set}: {}",
            learned.kernels_reason
        );
        // the smoothness rule: the encoder strikes' jerk is noise, they keep 50 kernels
        let n = if *set == "strikes" { 50 } else { 100 };
        assert_eq!(model.n_kernels(), n, "{set}: {}", learned.kernels_reason);
        let setup = sweep::default_setup(&model).unwrap();
        for target in targets {
            let res = sweep::sweep(
                &mut CpuEngine::new(),
                &model,
                arm,
                target,
                &setup,
                &cfg,
                &mut |_| {},
            )
            .unwrap();
            let t = rollout(&model, &setup.spec(&res.best.style)).unwrap();
            let a0 = t.accelerations[..model.dofs()]
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()));
            let ripple = jerk_figures(&t.positions, model.dofs(), setup.dt)
                .unwrap()
                .ripple;
            report.push(format!(
                "{set}: N = {}, |q̈(0)| {a0:.2e}, jerk ripple {ripple:.3} (demos' median {demo_ripple:.3})",
                model.n_kernels()
            ));
            assert!(a0 <= 0.1, "{}", report.join("\n"));
            assert!(ripple <= 1.5 * demo_ripple, "{}", report.join("\n"));
        }
    }
    eprintln!("{}", report.join("\n"));
}

/// A kernel count asked for (`learn --kernels N`, `LearnSettings::kernels`) is kept on
/// smooth demos; the default count follows the smoothness rule.
#[test]
fn an_asked_kernel_count_is_kept() {
    let demos = swing();
    for (asked, got) in [(30, 30), (50, 100)] {
        let settings = sdmp::learn::LearnSettings {
            kernels: asked,
            ..Default::default()
        };
        let (model, report) = learn::learn(&demos, &settings.config().unwrap()).unwrap();
        assert_eq!(model.n_kernels(), got, "{}", report.kernels_reason);
    }
}

/// The demos' median jerk ripple, each resampled uniformly.
fn demos_ripples(demos: &Demonstrations) -> f64 {
    let mut r: Vec<f64> = demos.demos().iter().map(demo_ripple).collect();
    r.sort_by(f64::total_cmp);
    r[(r.len() - 1) / 2]
}

/// A model file written before the start term and the gate existed (the model inside
/// `tests/data/map-v1.json`: no `constants.start`, no `kernels.gate`) loads with the
/// linear start term and no gate, and rolls out as before: the start-weight column of the
/// phase table is the phase itself, bit for bit, and the rollout's positions are those
/// pinned from this code path, which for the linear term and no gate is main's
/// (`w(x) = x`, gate factor 1) unchanged.
#[test]
fn old_model_files_load_and_roll_out_as_before() {
    let text = std::fs::read_to_string("tests/data/map-v1.json").unwrap();
    let map: serde_json::Value = serde_json::from_str(&text).unwrap();
    let model_text = map["model"].to_string();
    assert!(!model_text.contains("\"gate\"") && !model_text.contains("\"start\""));
    let model = Model::from_json(&model_text, std::path::Path::new("map-v1.json")).unwrap();
    assert_eq!(model.constants.start, StartTerm::Linear);
    assert_eq!(model.kernels.gate, None);
    let spec = RolloutSpec::for_demo(&model, 0).unwrap();
    let steps = (spec.duration / spec.dt).round() as usize;
    let table = sdmp::rollout::PhaseTable::from_model(&model, spec.tau, spec.dt, steps);
    for (k, w) in table.x.iter().enumerate() {
        let x = model.constants.phase(k as f64 * spec.dt, spec.tau) as f32;
        assert_eq!(w.to_bits(), x.to_bits(), "sample {k}");
    }
    let t = rollout(&model, &spec).unwrap();
    let n = t.positions.len();
    let probe = [
        t.positions[4 * 50],
        t.positions[4 * 150 + 3],
        t.positions[n - 2],
    ];
    assert_eq!(probe, PINNED_OLD_ROLLOUT);
}

/// Positions of the old model's demo-0 rollout (samples 50 / DoF 0, 150 / DoF 3, last /
/// DoF 2), from the linear start term and no gate.
const PINNED_OLD_ROLLOUT: [f64; 3] = [-0.08678585945033457, 0.7774045654976024, 0.6501428703317103];
