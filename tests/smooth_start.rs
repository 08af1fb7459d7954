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
    };
    cfg.options.gpr_length = 1.0; // the same length in time as 0.5 of the 50-kernel spacing
    cfg
}

/// Worst jerk ripple over the demos, resampled uniformly.
fn demos_ripple(demos: &Demonstrations) -> f64 {
    let dn = demos.dofs();
    demos
        .demos()
        .iter()
        .map(|d| {
            let n = d.samples();
            let dt = d.duration() / (n - 1) as f64;
            let mut q = vec![0.0; n * dn];
            for c in 0..n {
                d.interpolate(d.times()[0] + c as f64 * dt, &mut q[c * dn..(c + 1) * dn]);
            }
            jerk_figures(&q, dn, dt).unwrap().ripple
        })
        .fold(0.0, f64::max)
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
    let (base, base_report) = learn::learn(&demos, &LearnConfig::default()).unwrap();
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
    assert!(r0 > 5.0 * worst_demo, "default: {r0} vs demos {worst_demo}");
    assert!(r1 <= 1.5 * worst_demo, "smooth: {r1} vs demos {worst_demo}");
    assert!(a00 > 0.5, "default start acceleration {a00}");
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
