//! The rhythmic halves of `learn`, `rollout` and `style`: flags -> validated config ->
//! one call of `sdmp::rhythmic` -> writers.

use std::f64::consts::TAU;
use std::process::ExitCode;

use sdmp::report::trajectory::{write_csv, ExtraColumns};
use sdmp::rhythmic::{
    self, PeriodKeyframe, PeriodSchedule, RhythmicModel, RhythmicSettings, RhythmicSpec,
};
use sdmp::rollout::StyleSchedule;
use sdmp::{Error, Result};

use crate::common::parse_list;

/// The rhythmic model of a model file (`is_file`; a discrete one is refused, naming the
/// file) or learned with the default settings from a folder of periodic demonstrations.
pub fn load_or_learn(is_file: bool, path: &std::path::Path) -> Result<RhythmicModel> {
    if is_file {
        RhythmicModel::load(path)
    } else {
        let demos = sdmp::io::demos::load(path)?;
        Ok(rhythmic::learn(&demos, &rhythmic::RhythmicConfig::default())?.0)
    }
}

/// `sdmp-sweep learn --rhythmic`.
pub fn learn(a: &crate::learn::Args) -> Result<ExitCode> {
    crate::output::check_output("--out", &a.out, &[Some(a.demos.as_path())])?;
    let s = a.settings();
    let cfg = RhythmicSettings {
        styles: a.styles,
        energy: a.energy,
        kernels: a.kernels,
        regressor: s.regressor,
        alpha_z: a.alpha_z,
        beta_z: a.beta_z,
        skip_cycles: a.skip_cycles,
        phase_origin: a.phase_origin.clone(),
        width_factor: a.kernel_width,
    }
    .config()?;
    let demos = sdmp::io::demos::load(&a.demos)?;
    let (model, report) = rhythmic::learn(&demos, &cfg)?;
    model.save(&a.out)?;
    if sdmp::io::atomic::is_stdout(&a.out) {
        eprintln!(
            "learned a rhythmic model from {} demonstrations, J = {}",
            demos.len(),
            report.styles
        );
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "rhythmic: {} demonstrations, {} DoFs ({}), nominal: {} (period {:.4} s)",
        demos.len(),
        demos.dofs(),
        demos.dof_names().join(","),
        model.demos[report.nominal].name,
        model.period
    );
    println!(
        "  {:>3}  {:<24} {:>10} {:>12} {:>10} {:>7} {:>16} {:>10}",
        "k",
        "demo",
        "period (s)",
        "phase (rad)",
        "skipped",
        "cycles",
        "error (% range)",
        "peak q''"
    );
    for (k, d) in report.demos.iter().enumerate() {
        let worst = d.error.iter().fold(0.0f64, |m, v| m.max(*v));
        println!(
            "  {:>3}  {:<24} {:>10.4} {:>12.4} {:>9.3}s {:>7} {:>15.3}% {:>9.2}x",
            k + 1,
            d.name,
            d.period,
            d.phase,
            d.skipped,
            d.cycles,
            100.0 * worst,
            d.acceleration_ratio
        );
    }
    println!("  (phase: at the demo's first sample; error: the worst joint's RMS over the steady cycles, reproduced from its own style, period and phase; peak q'': the reproduction's over the demo's)");
    crate::learn::print_spectrum(&report.singular_values, report.styles);
    println!(
        "chosen J = {} ({}); regressor {}, {} periodic kernels",
        report.styles,
        report.styles_reason,
        model.regressor,
        model.n_kernels()
    );
    println!("wrote {}", a.out.display());
    Ok(ExitCode::SUCCESS)
}

/// `--period-keyframe T:P` as a period keyframe.
fn period_keyframe(text: &str) -> Result<PeriodKeyframe> {
    let v = text
        .split_once(':')
        .and_then(|(t, p)| Some((t.trim().parse().ok()?, p.trim().parse().ok()?)));
    let (time, period) = v.ok_or_else(|| {
        Error::invalid(
            "--period-keyframe",
            format!("`{text}` is not TIME:PERIOD (s, e.g. 2.0:1.4)"),
        )
    })?;
    Ok(PeriodKeyframe { time, period })
}

/// The rollout spec of the flags for a rhythmic model.
fn spec(a: &crate::rollout::Args, model: &RhythmicModel) -> Result<RhythmicSpec> {
    let sit = &a.situation;
    for (given, flag) in [
        (sit.goal.is_some(), "--goal"),
        (sit.duration.is_some(), "--duration"),
        (sit.tau.is_some(), "--tau"),
        (a.arm.arm.is_some(), "--arm"),
    ] {
        if given {
            return Err(Error::invalid(flag, "is for a discrete model; a rhythmic model takes --period, --cycles, --phase, --start and --anchor"));
        }
    }
    let mut sp = match a.demo {
        Some(k) if k >= 1 => RhythmicSpec::for_demo(model, k - 1)?,
        Some(_) => {
            return Err(Error::invalid(
                "--demo",
                "demonstrations are numbered from 1",
            ))
        }
        None => RhythmicSpec::nominal(model),
    };
    if let Some(s) = &a.style {
        sp.style = StyleSchedule::Constant(parse_list("--style", s)?);
    } else if !a.keyframe.is_empty() {
        sp.style = StyleSchedule::Keyframes(
            a.keyframe
                .iter()
                .map(|k| crate::rollout::parse_keyframe(k))
                .collect::<Result<_>>()?,
        );
    } else if a.demo.is_none() {
        return Err(Error::invalid(
            "--style",
            "give --style S1,..., --keyframe T:S1,... or --demo K",
        ));
    }
    sp.style_filter = a.style_filter;
    if let Some(p) = a.period {
        sp.period = PeriodSchedule::Constant(p);
    }
    if !a.period_keyframe.is_empty() {
        sp.period = PeriodSchedule::Keyframes(
            a.period_keyframe
                .iter()
                .map(|k| period_keyframe(k))
                .collect::<Result<_>>()?,
        );
    }
    if let Some(c) = a.cycles {
        sp.cycles = c;
    }
    if let Some(p) = a.phase {
        sp.phase = p;
    }
    if let Some(q) = &sit.start {
        sp.start = Some(parse_list("--start", q)?);
        if let Some(v) = &sit.start_velocity {
            sp.start_velocity = parse_list("--start-velocity", v)?;
        }
    } else if sit.start_velocity.is_some() {
        return Err(Error::invalid(
            "--start-velocity",
            "needs --start (without it the motion starts on the cycle)",
        ));
    }
    if let Some(g) = &a.anchor {
        sp.anchor = parse_list("--anchor", g)?;
    }
    if let Some(dt) = a.dt {
        sp.dt = dt;
    }
    sp.validate(model)?;
    Ok(sp)
}

/// Writes a rhythmic rollout as CSV: the trajectory's columns, then `phase` (rad, wrapped
/// to `[0, 2 pi)`) and `period` (s) per sample.
pub fn write_rhythmic_csv(path: &std::path::Path, r: &rhythmic::RhythmicTrajectory) -> Result<()> {
    let extra = ExtraColumns {
        names: vec!["phase".into(), "period".into()],
        values: r
            .phase
            .iter()
            .zip(&r.period)
            .flat_map(|(p, q)| [p.rem_euclid(TAU), *q])
            .collect(),
    };
    write_csv(path, &r.trajectory, Some(&extra))
}

/// `sdmp-sweep rollout` of a rhythmic model: the f64 reference (`--backend cpu`).
pub fn rollout(a: &crate::rollout::Args) -> Result<ExitCode> {
    crate::output::check_output("--out", &a.out, &[Some(a.model.as_path())])?;
    let model = RhythmicModel::load(&a.model)?;
    if a.backend != crate::common::BackendChoice::Cpu {
        return Err(Error::invalid("--backend", "a rhythmic rollout is written from the f64 reference path (--backend cpu); the engines run it in the library (sdmp::rhythmic::tables)"));
    }
    let sp = spec(a, &model)?;
    let r = rhythmic::rollout(&model, &sp)?;
    write_rhythmic_csv(&a.out, &r)?;
    if !sdmp::io::atomic::is_stdout(&a.out) {
        println!(
            "wrote {} samples ({} cycles, dt {} s) to {}",
            r.trajectory.len(),
            sp.cycles,
            sp.dt,
            a.out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `sdmp-sweep style` of a rhythmic model.
pub fn style(a: &crate::style::Args) -> Result<ExitCode> {
    let model = RhythmicModel::load(&a.model)?;
    let demo = sdmp::io::trajectory::read_motion(&a.motion, &model.dof_names)?;
    let s = rhythmic::infer(&model, &demo)?;
    if a.json {
        let v = serde_json::json!({"style": s.style, "period": s.period, "phase": s.phase});
        println!("{v}");
    } else {
        let text: Vec<String> = s.style.iter().map(|v| format!("{v}")).collect();
        println!("{}", text.join(","));
    }
    eprintln!(
        "period {:.4} s, phase {:.4} rad at the first sample, {} steady cycles after {:.3} s",
        s.period, s.phase, s.cycles, s.skipped
    );
    Ok(ExitCode::SUCCESS)
}
