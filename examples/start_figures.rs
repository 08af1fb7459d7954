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
use sdmp::task::{Ball, Obstacle, Target};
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

/// `(median, max)` of each figure, plus of the analytic start acceleration and the
/// acceleration ripple ([`sdmp::smoothness::measure`]) when given.
fn row(name: &str, f: &[JerkFigures], a0: &[f64], acc: &[f64]) {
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
    let ar = stat(acc.to_vec());
    println!(
        "| {name} | {} | {:.3} / {:.3} | {:.3} / {:.3} | {:.0} / {:.0} | {:.0} / {:.0} | {:.3} / {:.3} | {:.3} / {:.3} |",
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
        rp.1,
        ar.0,
        ar.1
    );
}

fn max_abs_start(t: &Trajectory, dn: usize) -> f64 {
    t.accelerations[..dn]
        .iter()
        .fold(0.0, |m, v| m.max(v.abs()))
}

/// The figures of a motion: jerk figures, exact `|q̈(0)|`, acceleration ripple.
fn figures(t: &Trajectory, dn: usize, dt: f64) -> Result<(JerkFigures, f64, f64)> {
    Ok((
        jerk_figures(&t.positions, dn, dt)?,
        max_abs_start(t, dn),
        sdmp::smoothness::measure(&t.velocities, dn, dt)?.ripple,
    ))
}

type Figs = (Vec<JerkFigures>, Vec<f64>, Vec<f64>);

fn push(figs: &mut Figs, f: (JerkFigures, f64, f64)) {
    figs.0.push(f.0);
    figs.1.push(f.1);
    figs.2.push(f.2);
}

fn swept(model: &Model, arm: &Arm, targets: &[Target]) -> Result<Figs> {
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
    let mut figs = Figs::default();
    for target in targets {
        let res = sweep::sweep(&mut engine, model, arm, target, &setup, &cfg, &mut |_| {})?;
        let t = rollout(model, &setup.spec(&res.best.style))?;
        push(&mut figs, figures(&t, model.dofs(), setup.dt)?);
    }
    Ok(figs)
}

/// The first `k` targets of a set's manifest: its balls, or (reach) obstacles halfway
/// between neighbouring demos' heights.
fn targets(set: &str, k: usize) -> Result<Vec<Target>> {
    let text = std::fs::read_to_string(format!("examples/demos/{set}/manifest.json"))
        .map_err(|e| sdmp::Error::invalid("manifest", e.to_string()))?;
    let man: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| sdmp::Error::invalid("manifest", e.to_string()))?;
    let demos = man["demos"].as_array().cloned().unwrap_or_default();
    let num = |v: &serde_json::Value| v.as_f64().unwrap_or(0.0);
    if set == "reach" {
        let fp = &man["footprint"];
        return Ok(demos
            .windows(2)
            .take(k)
            .map(|p| {
                Target::Obstacle(Obstacle {
                    height: 0.5 * (num(&p[0]["height"]) + num(&p[1]["height"])),
                    floor: -1.45,
                    footprint_min: [num(&fp["min"][0]), num(&fp["min"][1])],
                    footprint_max: [num(&fp["max"][0]), num(&fp["max"][1])],
                    margin: num(&man["margin"]),
                })
            })
            .collect());
    }
    Ok(demos
        .iter()
        .take(k)
        .map(|d| {
            Target::Ball(Ball {
                position: std::array::from_fn(|i| num(&d["ball"][i])),
                radius: 0.01,
                window: None,
                hit_velocity: None,
                track: None,
                racket: None,
            })
        })
        .collect())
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
                cfg.kernels.smooth_count = None; // a count asked for is kept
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
    println!("| motions | n | q̈(0) SG rad/s² med / max | q̈(0) exact | first jerk rad/s³ | peak jerk | jerk ripple | acc. ripple |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut sets: Vec<(String, Demonstrations, Option<Arm>)> = Vec::new();
    for s in ["swing", "reach", "strikes"] {
        let demos = io::demos::load(format!("examples/demos/{s}"))?;
        let arm = match s {
            "swing" | "reach" => Some(Arm::builtin()),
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
        let mut fr = Figs::default();
        for (k, d) in demos.demos().iter().enumerate() {
            let (q, dt) = uniform(d);
            fd.push(jerk_figures(&q, dn, dt)?);
            let spec = RolloutSpec::for_demo(&model, k)?;
            let t = rollout(&model, &spec)?;
            push(&mut fr, figures(&t, dn, spec.dt)?);
        }
        let worst = report.demos.iter().map(|r| r.rmse).fold(0.0, f64::max);
        println!(
            "| **{name}** ({} form, J = {}, N = {}, gate {:?}, {} start, worst RMSE {worst:.4} rad) | | | | | | | |",
            report.form,
            report.styles,
            model.kernels.len(),
            model.kernels.gate,
            model.constants.start.name()
        );
        row("demos", &fd, &[], &[]);
        row("repro", &fr.0, &fr.1, &fr.2);
        if let (Some(arm), true) = (arm, balls > 0) {
            let set = name.split(' ').next().unwrap_or(name);
            let fs = swept(&model, arm, &targets(set, balls)?)?;
            row("swept", &fs.0, &fs.1, &fs.2);
        }
    }
    Ok(())
}
