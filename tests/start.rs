//! Start velocity (issue 23, section 5): the acceleration form starts with a given
//! velocity, `z(0) = tau dy/dt(0)`, in every engine.
//!
//! * Demonstrations that start moving (the strikes set with its first [`CUT`] of every
//!   strike cut off, so each starts mid-swing) learn in the acceleration form by default;
//!   the model keeps their mean start velocity, each demo's own, and reproduces them
//!   starting from it.
//! * A robot replanning from a moving state: the rollout's first sample has the given
//!   velocity (f64 `q̇(0) = v0` to round-off, the first step's finite difference within
//!   `|q̈| dt / 2` of it), the f32 twin, the CPU lanes, the affine form and per-rollout taus
//!   agree with the f64 reference, and the start acceleration is no spike.
//! * The flags and the target key: `--start-velocity` on `rollout` moves the first row of
//!   the CSV; a wrong length or a non-finite value is an error naming the field.

#![allow(clippy::needless_range_loop)]

use sdmp::dmp::DmpForm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::engine::{Batch, Engine, Objective, Problem, RolloutSetup};
use sdmp::learn::{self, Demonstration, Demonstrations, LearnConfig};
use sdmp::model::Model;
use sdmp::rollout::{rollout, rollout_f32, AffineRollout, RolloutSpec};
use sdmp::smoothness::savitzky_golay;

/// Fraction of every strike cut off at its start, so that the demos start moving.
const CUT: f64 = 0.12;

/// The strikes set, each strike without its first [`CUT`] of samples.
fn moving_strikes() -> Demonstrations {
    let demos = sdmp::io::demos::load("examples/demos/strikes").unwrap();
    let dn = demos.dofs();
    let cut: Vec<Demonstration> = demos
        .demos()
        .iter()
        .map(|d| {
            let c0 = (CUT * d.samples() as f64) as usize;
            let t0 = d.times()[c0];
            let times: Vec<f64> = d.times()[c0..].iter().map(|t| t - t0).collect();
            let positions = d.positions()[c0 * dn..].to_vec();
            Demonstration::new(d.name(), dn, times, positions).unwrap()
        })
        .collect();
    Demonstrations::new(demos.dof_names().to_vec(), cut).unwrap()
}

/// The Savitzky-Golay start velocity and acceleration of a demo at its own mean interval
/// (cubic, the learner's 30 ms window).
fn demo_start(d: &Demonstration) -> (Vec<f64>, Vec<f64>) {
    let dn = d.dofs();
    let n = d.samples();
    let dt = d.duration() / (n - 1) as f64;
    let w = ((0.03 / dt).ceil() as usize).max(7) | 1;
    let (mut v, mut a) = (vec![0.0; dn], vec![0.0; dn]);
    for j in 0..dn {
        let q: Vec<f64> = (0..n).map(|c| d.position(c)[j]).collect();
        v[j] = savitzky_golay(&q, w, 3, 1, dt).unwrap()[0];
        a[j] = savitzky_golay(&q, w, 3, 2, dt).unwrap()[0];
    }
    (v, a)
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn learned() -> (Demonstrations, Model, learn::LearnReport) {
    let demos = moving_strikes();
    let (model, report) = learn::learn(&demos, &LearnConfig::default()).unwrap();
    (demos, model, report)
}

#[test]
fn moving_demos_learn_in_the_acceleration_form_with_their_start_velocity() {
    let (demos, model, report) = learned();
    assert_eq!(
        model.constants.form,
        DmpForm::Acceleration,
        "{}",
        report.form_reason
    );
    assert!(
        report.form_reason.contains("starts moving"),
        "{}",
        report.form_reason
    );
    let dn = demos.dofs();
    let m = demos.len() as f64;
    // the demos' own start velocities, independently estimated at their own sample rate
    let mut mean = vec![0.0; dn];
    let mut peak_speed: f64 = 0.0;
    for (k, d) in demos.demos().iter().enumerate() {
        let (v, _) = demo_start(d);
        for j in 0..dn {
            mean[j] += v[j] / m;
        }
        let own = &model.demos[k].v0;
        assert_eq!(own.len(), dn);
        // the model's comes from the demo resampled onto the nominal grid (linear
        // interpolation of the irregular, 1e-6 rad quantised samples; the window's span
        // scaled by T_m / T_n): an edge estimate, measured within 3.3 % of the speed
        let diff: Vec<f64> = own.iter().zip(&v).map(|(a, b)| a - b).collect();
        assert!(
            norm(&diff) <= 0.05 * norm(&v),
            "demo {k}: model {own:?} vs demo {v:?}"
        );
        peak_speed = peak_speed.max(norm(&v));
    }
    assert!(norm(&mean) > 0.1, "the cut strikes start moving: {mean:?}");
    let diff: Vec<f64> = model
        .start_velocity
        .iter()
        .zip(&mean)
        .map(|(a, b)| a - b)
        .collect();
    assert!(
        norm(&diff) <= 0.05 * norm(&mean),
        "{:?} vs {mean:?}",
        model.start_velocity
    );
    // each demo is reproduced from its own start velocity at least as closely as the
    // whole strikes, which start at rest, are (measured: worst 0.0368 against 0.0451 rad)
    let worst = report.demos.iter().map(|r| r.rmse).fold(0.0, f64::max);
    let whole = sdmp::io::demos::load("examples/demos/strikes").unwrap();
    let (_, at_rest) = learn::learn(&whole, &LearnConfig::default()).unwrap();
    let worst_rest = at_rest.demos.iter().map(|r| r.rmse).fold(0.0, f64::max);
    assert!(
        worst <= worst_rest,
        "worst reconstruction RMSE {worst} rad, at rest {worst_rest} rad"
    );
    for (k, r) in report.demos.iter().enumerate() {
        let spec = RolloutSpec::for_demo(&model, k).unwrap();
        let t = rollout(&model, &spec).unwrap();
        for j in 0..dn {
            let v = t.velocities[j];
            assert!(
                (v - model.demos[k].v0[j]).abs() <= 1e-12 * (1.0 + v.abs()),
                "demo {k} DoF {j}: {v} vs {}",
                model.demos[k].v0[j]
            );
        }
        assert!(r.rmse.is_finite());
    }
}

#[test]
fn a_rollout_starts_with_the_given_velocity_in_every_engine() {
    let (demos, model, _) = learned();
    let dn = demos.dofs();
    let sit = sdmp::sweep::situation::Situation::default_for(&model).unwrap();
    assert_eq!(sit.start_velocity, model.start_velocity);
    // a robot replanning from a moving state: a velocity unlike the demos'
    let v0: Vec<f64> = (0..dn)
        .map(|j| 0.3 * ((j as f64) - 3.0) / 3.0 + 0.1)
        .collect();
    let mut setup = sit.setup();
    setup.v0 = v0.clone();
    let style = model.styles[2].clone();
    let spec = setup.spec(&style);
    let t = rollout(&model, &spec).unwrap();
    let mut peak_acc: f64 = 0.0;
    for k in 0..3 {
        for j in 0..dn {
            peak_acc = peak_acc.max(t.accelerations[k * dn + j].abs());
        }
    }
    for j in 0..dn {
        let v = t.velocities[j];
        assert!((v - v0[j]).abs() <= 1e-12, "DoF {j}: {v} vs {}", v0[j]);
        let fd = (t.positions[dn + j] - t.positions[j]) / spec.dt;
        assert!(
            (fd - v0[j]).abs() <= 0.5 * peak_acc * spec.dt * 1.01 + 1e-9,
            "DoF {j}: first-step difference {fd} vs {} (|a| <= {peak_acc})",
            v0[j]
        );
    }
    // the affine form's base carries the start velocity
    let aff = AffineRollout::positions(&model, &setup).unwrap();
    let y = aff.eval(&style);
    let worst = y
        .iter()
        .zip(&t.positions)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "affine vs reference: {worst}");
    // the f32 twin and the CPU lanes: within f32 round-off of the f64 reference
    let twin = rollout_f32(&model, &spec).unwrap();
    let worst = twin
        .iter()
        .zip(&t.positions)
        .map(|(a, b)| (*a as f64 - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-5, "f32 twin vs f64: {worst} rad");
    let problem = Problem::new(&model, None, Objective::Joint, setup.clone()).unwrap();
    let s32: Vec<f32> = style.iter().map(|v| *v as f32).collect();
    let mut cpu = CpuEngine::new();
    let lanes = cpu.trajectories(&problem, &Batch::new(&s32), &[0]).unwrap();
    assert_eq!(lanes[0], twin, "CPU lanes = f32 twin bit for bit");
    // per-rollout tau: z(0) = tau_r v0, so the start velocity stays v0 at any tempo
    let tau_r = (setup.tau * 1.2) as f32;
    let taus = [tau_r];
    let batch = Batch {
        taus: Some(&taus),
        ..Batch::new(&s32)
    };
    let slow = cpu.trajectories(&problem, &batch, &[0]).unwrap();
    let mut spec_r = spec.clone();
    spec_r.tau = tau_r as f64;
    let t_r = rollout(&model, &spec_r).unwrap();
    let worst = slow[0]
        .iter()
        .zip(&t_r.positions)
        .map(|(a, b)| (*a as f64 - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-5, "per-rollout tau vs f64: {worst} rad");
    for j in 0..dn {
        assert!((t_r.velocities[j] - v0[j]).abs() <= 1e-12);
    }
}

#[test]
fn a_paper_form_model_refuses_a_start_velocity() {
    let demos = moving_strikes();
    let mut cfg = LearnConfig::default();
    cfg.options.form = learn::FormRule::Fixed(DmpForm::Paper);
    cfg.regressor = learn::Regressor::Ls;
    let (model, _) = learn::learn(&demos, &cfg).unwrap();
    assert!(model.start_velocity.is_empty());
    let sit = sdmp::sweep::situation::Situation::default_for(&model).unwrap();
    assert!(sit.start_velocity.iter().all(|v| *v == 0.0));
    let mut spec = sit.setup().spec(&model.styles[0]);
    spec.v0 = vec![0.1; model.dofs()];
    let e = rollout(&model, &spec).unwrap_err().to_string();
    assert!(e.contains("start_velocity") && e.contains("paper"), "{e}");
    spec.v0 = vec![0.0; model.dofs()];
    rollout(&model, &spec).unwrap();
}

#[test]
fn a_setup_with_a_bad_start_velocity_is_an_error_naming_it() {
    let (_, model, _) = learned();
    let sit = sdmp::sweep::situation::Situation::default_for(&model).unwrap();
    let mut setup: RolloutSetup = sit.setup();
    setup.v0 = vec![0.1; 3];
    let e = Problem::new(&model, None, Objective::Joint, setup.clone())
        .unwrap_err()
        .to_string();
    assert!(e.contains("start_velocity"), "{e}");
    setup.v0 = vec![f64::NAN; model.dofs()];
    let e = rollout(&model, &setup.spec(&model.styles[0]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("start_velocity"), "{e}");
}

/// The GPU engine starts from the same state: on lavapipe its strike scores are the CPU
/// lanes' bit for bit (as `tests/gpu.rs` has them at rest), shared and per-rollout tau,
/// and its trajectories within 1e-5 rad of the CPU's, from a moving start.
#[test]
#[ignore = "needs a Vulkan adapter"]
fn gpu_starts_with_the_given_velocity_like_the_cpu() {
    use sdmp::engine::gpu::GpuConfig;
    let mut g = crate::common::require_gpu(GpuConfig::default());
    let (model, arm) = crate::engine::swing();
    let n = 96;
    let styles = crate::engine::strike_styles(&model, n);
    let taus: Vec<f32> = (0..n).map(|i| [1.0f32, 0.95, 1.05][i % 3]).collect();
    let mut c = CpuEngine::new();
    let lavapipe = g.info().device_type == "Cpu";
    for (name, at_rest) in crate::engine::strike_problems(300) {
        let mut setup = at_rest.setup().clone();
        setup.v0 = vec![0.3, -0.2, 0.1, 0.4];
        let p = Problem::new(&model, Some(&arm), at_rest.objective().clone(), setup).unwrap();
        for batch in [
            Batch::new(&styles),
            Batch {
                taus: Some(&taus),
                ..Batch::new(&styles)
            },
        ] {
            let sg = g.score(&p, &batch).unwrap();
            let sc = c.score(&p, &batch).unwrap();
            let same = sg
                .iter()
                .zip(&sc)
                .filter(|(a, b)| bytemuck::bytes_of(*a) == bytemuck::bytes_of(*b))
                .count();
            eprintln!("moving strike {name}: {same} of {n} scores bitwise equal GPU vs CPU");
            if lavapipe {
                assert_eq!(same, n, "{name}: GPU and CPU scores bitwise on lavapipe");
            }
            crate::gpu::assert_scores_close(&sg, &sc, 1e-5, p.dt() as f32, name);
            let which: Vec<usize> = (0..6).collect();
            let tg = g.trajectories(&p, &batch, &which).unwrap();
            let tc = c.trajectories(&p, &batch, &which).unwrap();
            for (a, b) in tg.iter().zip(&tc) {
                let worst = a
                    .iter()
                    .zip(b)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0f32, f32::max);
                assert!(worst < 1e-5, "{name}: GPU vs CPU trajectory {worst} rad");
            }
        }
    }
}

mod cli {
    use std::path::{Path, PathBuf};
    use std::process::Command;

    fn bin() -> Command {
        Command::new(env!("CARGO_BIN_EXE_sdmp-sweep"))
    }

    fn ok(o: &std::process::Output) {
        assert!(
            o.status.success(),
            "exit {:?}\n{}",
            o.status.code(),
            String::from_utf8_lossy(&o.stderr)
        );
    }

    /// The built-in swing set learned into `dir`.
    fn swing_model(dir: &Path) -> PathBuf {
        let model = dir.join("swing.json");
        ok(&bin()
            .args(["learn", "--demos", "examples/demos/swing", "--out"])
            .arg(&model)
            .output()
            .unwrap());
        model
    }

    /// The first two rows of a trajectory CSV: `(header, rows)`.
    fn rows(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .take(2)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        (header, rows)
    }

    fn roll(model: &Path, v0: &str, csv: &Path) -> std::process::Output {
        bin()
            .args(["rollout", "--model"])
            .arg(model)
            .args(["--demo", "3", "--start-velocity", v0, "--out"])
            .arg(csv)
            .output()
            .unwrap()
    }

    #[test]
    fn rollout_flag_sets_the_first_velocity_and_bad_values_are_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let model = swing_model(tmp.path());
        let csv = tmp.path().join("t.csv");
        ok(&roll(&model, "0.5,-0.25,0.125,1.0", &csv));
        let (h, r) = rows(&csv);
        let want = [0.5, -0.25, 0.125, 1.0];
        let names = [
            "shoulder_flexion",
            "shoulder_abduction",
            "shoulder_rotation",
            "elbow",
        ];
        for (name, w) in names.iter().zip(want) {
            let i = h
                .iter()
                .position(|c| c == &format!("{name}_dot"))
                .unwrap_or_else(|| panic!("no {name}_dot in {h:?}"));
            assert!((r[0][i] - w).abs() < 1e-9, "{name}: {} vs {w}", r[0][i]);
        }
        for bad in ["0.5,0.5", "0.5,nan,0,0"] {
            let o = roll(&model, bad, &csv);
            assert!(!o.status.success(), "{bad} accepted");
            let e = String::from_utf8_lossy(&o.stderr);
            assert!(e.contains("--start-velocity"), "{bad}: {e}");
        }
    }

    #[test]
    fn target_file_start_velocity_of_the_wrong_length_names_the_field() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("t.json");
        std::fs::write(
            &target,
            r#"{"ball": {"position": [0.36, -0.3, -0.15], "radius": 0.01}, "start_velocity": [0.1, 0.2]}"#,
        )
        .unwrap();
        let o = bin()
            .args(["--backend", "cpu", "--samples", "256", "--target"])
            .arg(&target)
            .arg("--out")
            .arg(tmp.path().join("out.json"))
            .output()
            .unwrap();
        assert!(!o.status.success());
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains("start_velocity"), "{e}");
    }
}

/// The jerk ripple at the kernel spacing (issue 23, section 5) comes from the kernels'
/// width: neighbours crossing at half height leave the normalised basis wiggling at the
/// kernel spacing, which the acceleration form passes into q̈ and its derivative. On the
/// built-in swing set (figures of `examples/start_figures.rs`, Savitzky-Golay jerk, see
/// `sdmp::smoothness::jerk_figures`): the demos' ripple is 0.026 median / 0.066 worst; the
/// reproductions' 0.37 / 0.69 at the default width, 0.046 / 0.054 at width factor 0.25,
/// with the same worst reconstruction RMSE (0.0007 rad). Measured at 50 kernels without
/// the onset gate (the defaults before the smoothness rule, which now learns smooth demos
/// on 100 kernels instead: `tests/smooth_start.rs`).
#[test]
fn wider_kernels_bring_the_jerk_ripple_to_the_demos() {
    let demos = sdmp::io::demos::load("examples/demos/swing").unwrap();
    let dn = demos.dofs();
    let worst_demo = demos
        .demos()
        .iter()
        .map(|d| {
            let n = d.samples();
            let dt = d.duration() / (n - 1) as f64;
            let mut q = vec![0.0; n * dn];
            for c in 0..n {
                d.interpolate(d.times()[0] + c as f64 * dt, &mut q[c * dn..(c + 1) * dn]);
            }
            sdmp::smoothness::jerk_figures(&q, dn, dt).unwrap().ripple
        })
        .fold(0.0, f64::max);
    let repro = |width: f64| {
        let mut cfg = LearnConfig::default();
        cfg.kernels.width_factor = width;
        cfg.kernels.smooth_count = None;
        cfg.kernels.gate = 0.0;
        let (model, report) = learn::learn(&demos, &cfg).unwrap();
        let ripple = (0..demos.len())
            .map(|k| {
                let spec = RolloutSpec::for_demo(&model, k).unwrap();
                let t = rollout(&model, &spec).unwrap();
                sdmp::smoothness::jerk_figures(&t.positions, dn, spec.dt)
                    .unwrap()
                    .ripple
            })
            .fold(0.0, f64::max);
        let rmse = report.demos.iter().map(|r| r.rmse).fold(0.0, f64::max);
        (ripple, rmse)
    };
    let (narrow, rmse_narrow) = repro(1.0);
    let (wide, rmse_wide) = repro(0.25);
    assert!(narrow > 5.0 * worst_demo, "{narrow} vs demos {worst_demo}");
    assert!(wide <= 1.5 * worst_demo, "{wide} vs demos {worst_demo}");
    assert!(
        rmse_wide <= rmse_narrow * 1.1,
        "{rmse_wide} vs {rmse_narrow}"
    );
}
