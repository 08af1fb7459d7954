//! `sdmp-sweep bench --validate`: the differences of a backend's scores from the CPU f32
//! backend and from the f64 reference ([`sdmp::measure`]), and their tolerances.

use rayon::prelude::*;
use sdmp::arm::Arm;
use sdmp::engine::cpu::CpuEngine;
use sdmp::engine::{Batch, Engine, Problem, Score};
use sdmp::measure;
use sdmp::model::Model;
use sdmp::task::{Naturalness, Target};
use sdmp::Result;

/// Differences found by `--validate`.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub(crate) struct Validation {
    /// Largest |a - b| / max(|b|, 1e-6) of the measure vs the CPU f32 backend.
    pub(crate) vs_cpu_f32_max_rel: f64,
    /// Largest |a - b| of the measure vs the CPU f32 backend.
    pub(crate) vs_cpu_f32_max_abs: f64,
    /// Rollouts outside the tolerance |a - b| <= 1e-5 |b| + 1e-6.
    pub(crate) vs_cpu_f32_outside_tolerance: usize,
    /// Largest |a - b| of the limit margin vs the CPU f32 backend.
    pub(crate) vs_cpu_f32_margin_max_abs: f64,
    /// Rollouts whose divergence flag differs from the CPU f32 backend.
    pub(crate) vs_cpu_f32_flag_mismatches: usize,
    /// Whether the best (smallest-measure, non-diverged) style is the same.
    pub(crate) same_best_style: bool,
    /// Largest |a - b| of the measure vs the f64 reference (m for ball/obstacle, rad for joint).
    pub(crate) vs_f64_max_abs: f64,
    /// Rollouts compared against the f64 reference.
    pub(crate) f64_rollouts: usize,
}

/// f64 reference measure of one style ([`sdmp::measure`]): the task measure against the
/// workload's target (a strike: [`sdmp::task::track::closest_approach`] on the f64
/// tips), or the final goal error for `joint`.
fn reference(
    model: &Model,
    arm: &Arm,
    p: &Problem,
    target: Option<&Target>,
    stats: &Naturalness,
    style: &[f32],
) -> Result<f64> {
    let style: Vec<f64> = style.iter().map(|&v| v as f64).collect();
    Ok(match target {
        None => measure::goal_error(
            &measure::trajectory(model, p.setup(), &style)?,
            &p.setup().goal,
        ),
        // a strike: the closest approach at the same time on the f64 tips (the f64 step
        // the engines' per-segment minimum approximates, task::track)
        Some(Target::Ball(b)) if b.is_strike() => {
            let m = measure::motion(model, arm, p.setup(), &style)?;
            let window = sdmp::engine::problem::ball_window(p.setup(), b.window)?;
            sdmp::task::track::closest_approach(&b.flight(), &m.tip, p.dt(), window).distance
        }
        Some(t) => measure::reference_measures(model, arm, t, p.setup(), stats, &style).measure(),
    })
}

/// Compares `scores` with the CPU f32 scores `cpu` of the same rollouts and the first
/// `refs.len()` with the f64 references; `same_best_style` is left to the caller (it is a
/// property of the whole stream).
pub(crate) fn compare(scores: &[Score], cpu: &[Score], refs: &[f64]) -> Validation {
    let mut v = Validation {
        same_best_style: true,
        f64_rollouts: refs.len(),
        ..Default::default()
    };
    for (a, b) in scores.iter().zip(cpu) {
        if a.flags != b.flags {
            v.vs_cpu_f32_flag_mismatches += 1;
            continue;
        }
        if a.diverged() {
            continue;
        }
        if a.measure != b.measure {
            let (x, y) = (a.measure as f64, b.measure as f64);
            let abs = (x - y).abs();
            // inf vs finite (or NaN) is outside every tolerance
            let abs = if abs.is_finite() { abs } else { f64::INFINITY };
            let rel = (abs - 1e-6).max(0.0) / y.abs().max(1e-6);
            v.vs_cpu_f32_max_rel = v.vs_cpu_f32_max_rel.max(rel);
            v.vs_cpu_f32_max_abs = v.vs_cpu_f32_max_abs.max(abs);
            if abs > 1e-5 * y.abs() + 1e-6 {
                v.vs_cpu_f32_outside_tolerance += 1;
            }
        }
        if a.limit_margin != b.limit_margin {
            v.vs_cpu_f32_margin_max_abs = v
                .vs_cpu_f32_margin_max_abs
                .max((a.limit_margin - b.limit_margin).abs() as f64);
        }
    }
    for (a, r) in scores.iter().zip(refs) {
        if a.diverged() || (a.measure.is_infinite() && r.is_infinite()) {
            continue;
        }
        let d = (a.measure as f64 - r).abs();
        v.vs_f64_max_abs = v
            .vs_f64_max_abs
            .max(if d.is_nan() { f64::INFINITY } else { d });
    }
    v
}

impl Validation {
    /// Folds the validation of another block into this one.
    pub(crate) fn merge(&mut self, o: &Validation) {
        self.vs_cpu_f32_max_rel = self.vs_cpu_f32_max_rel.max(o.vs_cpu_f32_max_rel);
        self.vs_cpu_f32_max_abs = self.vs_cpu_f32_max_abs.max(o.vs_cpu_f32_max_abs);
        self.vs_cpu_f32_outside_tolerance += o.vs_cpu_f32_outside_tolerance;
        self.vs_cpu_f32_margin_max_abs = self
            .vs_cpu_f32_margin_max_abs
            .max(o.vs_cpu_f32_margin_max_abs);
        self.vs_cpu_f32_flag_mismatches += o.vs_cpu_f32_flag_mismatches;
        self.vs_f64_max_abs = self.vs_f64_max_abs.max(o.vs_f64_max_abs);
        self.f64_rollouts += o.f64_rollouts;
        self.same_best_style &= o.same_best_style;
    }

    /// Whether the differences are within the stated tolerances (1e-5 relative + 1e-6
    /// vs CPU f32, 1e-4 vs f64, same flags, same best style).
    pub(crate) fn passed(&self) -> bool {
        self.vs_cpu_f32_outside_tolerance == 0
            && self.vs_cpu_f32_flag_mismatches == 0
            && self.same_best_style
            && self.vs_f64_max_abs <= 1e-4
    }

    /// Prints the `validate:` line (and a `FAILED` line when the tolerances are not met);
    /// returns [`Validation::passed`].
    pub(crate) fn report(&self) -> bool {
        let v = self;
        println!(
            "    validate: vs CPU f32: measure max rel {:.3e} max abs {:.3e} ({} outside 1e-5 rel + 1e-6), margin max abs {:.3e}, flag mismatches {}, same best style {}; vs f64 ({} rollouts): max abs {:.3e}",
            v.vs_cpu_f32_max_rel,
            v.vs_cpu_f32_max_abs,
            v.vs_cpu_f32_outside_tolerance,
            v.vs_cpu_f32_margin_max_abs,
            v.vs_cpu_f32_flag_mismatches,
            v.same_best_style,
            v.f64_rollouts,
            v.vs_f64_max_abs
        );
        if !v.passed() {
            println!("    validate: FAILED (tolerances: 1e-5 relative vs CPU f32, 1e-4 vs f64)");
            return false;
        }
        true
    }
}

/// The validation of one block of a stream (first rollout `i0`): its `scores` against the
/// CPU f32 backend and, in the first block, its first 64 rollouts against the f64 reference.
#[allow(clippy::too_many_arguments)]
pub(crate) fn block(
    cpu: &mut CpuEngine,
    model: &Model,
    arm: &Arm,
    p: &Problem,
    target: Option<&Target>,
    stats: &Naturalness,
    i0: usize,
    styles: &[f32],
    scores: &[Score],
) -> Result<Validation> {
    let cs = cpu.score(p, &Batch::new(styles))?;
    let m = if i0 == 0 { scores.len().min(64) } else { 0 };
    let refs: Vec<f64> = (0..m)
        .into_par_iter()
        .map(|i| {
            reference(
                model,
                arm,
                p,
                target,
                stats,
                &styles[i * p.n_styles()..(i + 1) * p.n_styles()],
            )
        })
        .collect::<Result<_>>()?;
    Ok(compare(scores, &cs, &refs))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::test_score as score;

    #[test]
    fn compare_fails_a_perturbed_result() {
        let cpu: Vec<Score> = (0..8).map(|i| score(0.1 + i as f32 * 0.01)).collect();
        let same = compare(&cpu, &cpu, &[0.1]);
        assert!(same.passed(), "{same:?}");
        let mut bad = cpu.clone();
        bad[3].measure += 1e-3;
        let v = compare(&bad, &cpu, &[0.1]);
        assert_eq!(v.vs_cpu_f32_outside_tolerance, 1, "{v:?}");
        assert!((v.vs_cpu_f32_max_abs - 1e-3).abs() < 1e-6, "{v:?}");
        assert!(!v.passed());
        let mut inf = cpu.clone();
        inf[0].measure = f32::INFINITY;
        assert!(!compare(&inf, &cpu, &[]).passed());
        let far = compare(&cpu, &cpu, &[0.5]);
        assert!(!far.passed(), "{far:?}");
    }
}
