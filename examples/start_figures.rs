//! Start and jerk of the demonstrations against the motions the tool makes (issue 23,
//! section 5), on the built-in sets.
//!
//! `cargo run --release --example start_figures [-- --paper] [--width W] [--kernels N] [--smooth-start] [--gate F] [--balls K] [--cut F]`
//!
//! For each set (swing, reach, strikes; with `--cut F` also the strikes with their first
//! fraction F cut off, so that they start moving): learn with the defaults (or the given
//! form / kernel width / count / smooth start term / onset gate, see
//! [`sdmp::dmp::StartTerm`] and [`sdmp::learn::KernelConfig`]), then print, each the median and the worst over the motions
//! (see [`sdmp::smoothness::jerk_figures`]; every motion resampled onto a uniform grid and
//! measured by the same Savitzky-Golay estimator):
//!
//! * `demos`: the demonstrations;
//! * `repro`: every demo rolled out from its own style, start, start velocity, goal and
//!   duration (f64 reference), plus the analytic `|q̈(0)|` of the rollout;
//! * `swept`: the most natural hits of the first K manifest balls (swing and strikes;
//!   CPU engine, 4096 samples) at the default situation.

use sdmp::arm::Arm;
use sdmp::dmp::DmpForm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::learn::{self, Demonstration, Demonstrations, FormRule, LearnConfig};
use sdmp::model::Model;
use sdmp::rollout::{rollout, RolloutSpec, Trajectory};
use sdmp::smoothness::{jerk_figures, JerkFigures};
use sdmp::sweep::{self, SweepConfig};
use sdmp::task::{Ball, Target};
use sdmp::{io, Result};

fn uniform(d: &Demonstration) -> (Vec<f64>, f64) {
    let n = d.samples();
    let dt = d.duration() / (n - 1) as f64;
    let t0 = d.times()[0];
    let dn = d.dofs();
    let mut q = vec![0.0; n * dn];
    for c in 0..n {
        d.interpolate(t0 + c as f64 * dt, &mut q[c * dn..(c + 1) * dn]);
    }
    (q, dt)
}

fn cut(demos: &Demonstrations, frac: f64) -> Result<Demonstrations> {
    let dn = demos.dofs();
    let v = demos
        .demos()
        .iter()
        .map(|d| {
            let c0 = (frac * d.samples() as f64) as usize;
            let t0 = d.times()[c0];
            let times: Vec<f64> = d.times()[c0..].iter().map(|t| t - t0).collect();
            Demonstration::new(d.name(), dn, times, d.positions()[c0 * dn..].to_vec())
        })
        .collect::<Result<Vec<_>>>()?;
    Demonstrations::new(demos.dof_names().to_vec(), v)
}

/// `(median, max)` of each figure, plus of the analytic start acceleration when given.
fn row(name: &str, f: &[JerkFigures], a0: &[f64]) {
    let stat = |mut v: Vec<f64>| -> (f64, f64) {
        if v.is_empty() {
            return (f64::NAN, f64::NAN);
        }
        v.sort_by(f64::total_cmp);
        (v[(v.len() - 1) / 2], v[v.len() - 1])
    };
    let sa = stat(f.iter().map(|x| x.start_acceleration).collect());
    let fj = stat(f.iter().map(|x| x.first_jerk).collect());
    let pj = stat(f.iter().map(|x| x.peak_jerk).collect());
    let rp = stat(f.iter().map(|x| x.ripple).collect());
    let an = stat(a0.to_vec());
    println!(
        "| {name} | {} | {:.3} / {:.3} | {:.3} / {:.3} | {:.0} / {:.0} | {:.0} / {:.0} | {:.3} / {:.3} |",
        f.len(),
        sa.0,
        sa.1,
        an.0,
        an.1,
        fj.0,
        fj.1,
        pj.0,
        pj.1,
        rp.0,
        rp.1
    );
}

fn max_abs_start(t: &Trajectory, dn: usize) -> f64 {
    t.accelerations[..dn]
        .iter()
        .fold(0.0, |m, v| m.max(v.abs()))
}

fn swept(model: &Model, arm: &Arm, balls: &[[f64; 3]]) -> Result<(Vec<JerkFigures>, Vec<f64>)> {
    let setup = sweep::default_setup(model)?;
    let mut cfg = SweepConfig {
        samples: 4096,
        rounds: 2,
        top: 4,
        seed: 3,
        ..SweepConfig::default()
    };
    cfg.cem.per_mode = 512;
    let mut engine = CpuEngine::new();
    let (mut f, mut a0) = (Vec::new(), Vec::new());
    for b in balls {
        let target = Target::Ball(Ball {
            position: *b,
            radius: 0.01,
            window: None,
            hit_velocity: None,
            track: None,
            racket: None,
        });
        let res = sweep::sweep(&mut engine, model, arm, &target, &setup, &cfg, &mut |_| {})?;
        let t = rollout(model, &setup.spec(&res.best.style))?;
        f.push(jerk_figures(&t.positions, model.dofs(), setup.dt)?);
        a0.push(max_abs_start(&t, model.dofs()));
    }
    Ok((f, a0))
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut cfg = LearnConfig::default();
    let (mut balls, mut cut_frac) = (5usize, 0.0f64);
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--paper" => cfg.options.form = FormRule::Fixed(DmpForm::Paper),
            "--width" => {
                i += 1;
                cfg.kernels.width_factor = args[i].parse().expect("--width W");
            }
            "--smooth-start" => cfg.constants.start = sdmp::dmp::StartTerm::Smooth,
            "--gate" => {
                i += 1;
                cfg.kernels.gate = args[i].parse().expect("--gate F");
            }
            "--kernels" => {
                i += 1;
                cfg.kernels.count = args[i].parse().expect("--kernels N");
            }
            "--balls" => {
                i += 1;
                balls = args[i].parse().expect("--balls K");
            }
            "--cut" => {
                i += 1;
                cut_frac = args[i].parse().expect("--cut F");
            }
            other => panic!("unknown argument {other}"),
        }
        i += 1;
    }
    println!("| motions | n | q̈(0) SG rad/s² med / max | q̈(0) exact | first jerk rad/s³ | peak jerk | jerk ripple |");
    println!("|---|---|---|---|---|---|---|");
    let mut sets: Vec<(String, Demonstrations, Option<Arm>)> = Vec::new();
    for s in ["swing", "reach", "strikes"] {
        let demos = io::demos::load(format!("examples/demos/{s}"))?;
        let arm = match s {
            "swing" => Some(Arm::builtin()),
            "strikes" => Some(Arm::from_urdf_file("examples/arm7.urdf", None, None)?),
            _ => None,
        };
        if s == "strikes" && cut_frac > 0.0 {
            sets.push((
                format!("strikes cut {cut_frac}"),
                cut(&demos, cut_frac)?,
                None,
            ));
        }
        sets.push((s.to_string(), demos, arm));
    }
    for (name, demos, arm) in &sets {
        let (model, report) = learn::learn(demos, &cfg)?;
        let dn = model.dofs();
        let mut fd = Vec::new();
        let (mut fr, mut ar) = (Vec::new(), Vec::new());
        for (k, d) in demos.demos().iter().enumerate() {
            let (q, dt) = uniform(d);
            fd.push(jerk_figures(&q, dn, dt)?);
            let spec = RolloutSpec::for_demo(&model, k)?;
            let t = rollout(&model, &spec)?;
            fr.push(jerk_figures(&t.positions, dn, spec.dt)?);
            ar.push(max_abs_start(&t, dn));
        }
        let worst = report.demos.iter().map(|r| r.rmse).fold(0.0, f64::max);
        println!(
            "| **{name}** ({} form, J = {}, worst RMSE {worst:.4} rad) | | | | | | |",
            report.form, report.styles
        );
        row("demos", &fd, &[]);
        row("repro", &fr, &ar);
        if let (Some(arm), true) = (arm, balls > 0) {
            let text = std::fs::read_to_string(format!(
                "examples/demos/{}/manifest.json",
                name.split(' ').next().unwrap_or(name)
            ))
            .map_err(|e| sdmp::Error::invalid("manifest", e.to_string()))?;
            let man: serde_json::Value = serde_json::from_str(&text)
                .map_err(|e| sdmp::Error::invalid("manifest", e.to_string()))?;
            let bs: Vec<[f64; 3]> = man["demos"]
                .as_array()
                .into_iter()
                .flatten()
                .take(balls)
                .map(|d| std::array::from_fn(|i| d["ball"][i].as_f64().unwrap_or(0.0)))
                .collect();
            let (fs, a0) = swept(&model, arm, &bs)?;
            row("swept", &fs, &a0);
        }
    }
    Ok(())
}
