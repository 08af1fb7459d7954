//! The rhythmic SDMP on synthetic periodic demonstrations with known truth: sums of
//! harmonics with a period, a phase, encoder-like noise, irregular sampling and standing
//! starts, generated here (and used by `rhythmic_rollout.rs` and `rhythmic_cli.rs`).
//!
//! Measured: period and phase estimation against the truth; reproduction within 1 % of
//! each joint's range (RMS over the steady cycles) and peak |q''| within 1.5x the demo's;
//! a new walk's style, period and phase inferred and its motion reproduced.

use std::f64::consts::TAU;

use sdmp::demo::{Demonstration, Demonstrations};
use sdmp::rhythmic::{self, PeriodSchedule, RhythmicConfig, RhythmicModel, RhythmicSpec};
use sdmp::rollout::StyleSchedule;

/// A small deterministic PRNG in [-0.5, 0.5).
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }
}

/// One synthetic walk: its truth and how it is recorded.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Walk {
    /// Period, s.
    pub period: f64,
    /// Phase at t = 0 (the first sample), rad.
    pub phase: f64,
    /// Style factors: stride, step height, stiffness.
    pub factors: [f64; 3],
    /// Cycles recorded.
    pub cycles: f64,
    /// Sample rate, Hz.
    pub rate: f64,
    /// Noise amplitude, rad (uniform, +-half).
    pub noise: f64,
    /// Standing time before the first step, s (0: none).
    pub standing: f64,
    /// Sampling jitter, fraction of the sample interval.
    pub jitter: f64,
}

impl Walk {
    pub(crate) fn new(period: f64, phase: f64, factors: [f64; 3]) -> Walk {
        Walk {
            period,
            phase,
            factors,
            cycles: 4.0,
            rate: 150.0,
            noise: 0.0,
            standing: 0.0,
            jitter: 0.0,
        }
    }
}

pub(crate) const JOINTS: [&str; 3] = ["hip", "knee", "ankle"];

/// The steady cycle of a walk at phase theta: 3 joints, harmonics 1-3, linear in the factors.
pub(crate) fn cycle(f: &[f64; 3], theta: f64) -> [f64; 3] {
    let [a, h, k] = *f;
    [
        0.1 + a * 0.35 * theta.cos() + 0.08 * k * (2.0 * theta).sin(),
        0.45 + h * 0.25 * (theta - 0.8).cos()
            + 0.1 * h * (2.0 * theta - 0.3).cos()
            + 0.05 * k * (3.0 * theta).sin(),
        -0.05 + 0.12 * a * (theta + 1.9).cos() + 0.1 * k * (2.0 * theta + 0.4).cos() + 0.05 * h,
    ]
}

/// Records a walk (see [`Walk`]); a standing start holds the cycle's first posture, then
/// fades the motion in over one period (smoothstep on the deviation from it).
pub(crate) fn record(name: &str, w: &Walk, seed: u64) -> Demonstration {
    let mut rng = Rng(seed);
    let duration = w.standing + w.cycles * w.period;
    let n = (duration * w.rate).floor() as usize + 1;
    let mut times = Vec::with_capacity(n);
    let mut pos = Vec::with_capacity(n * 3);
    let still = cycle(&w.factors, w.phase);
    for k in 0..n {
        let mut t = k as f64 / w.rate;
        if k > 0 && k + 1 < n {
            t += w.jitter * rng.next() / w.rate;
        }
        times.push(t);
        let tm = (t - w.standing).max(0.0);
        let theta = w.phase + TAU * tm / w.period;
        let y = cycle(&w.factors, theta);
        let u = if w.standing > 0.0 {
            (tm / w.period).min(1.0)
        } else {
            1.0
        };
        let s = u * u * (3.0 - 2.0 * u);
        for d in 0..3 {
            pos.push(still[d] + s * (y[d] - still[d]) + w.noise * rng.next());
        }
    }
    Demonstration::new(name, 3, times, pos).unwrap()
}

/// Twelve walks: periods 0.8-1.6 s, every phase, factors spread, noise, jitter, and a
/// standing start on every third.
pub(crate) fn walks() -> Vec<Walk> {
    (0..12)
        .map(|m| {
            let u = m as f64 / 11.0;
            let mut w = Walk::new(
                0.8 + 0.8 * ((m * 5) % 12) as f64 / 11.0,
                (m as f64 * 2.3) % TAU,
                [
                    0.7 + 0.6 * u,
                    1.3 - 0.5 * ((m * 7) % 12) as f64 / 11.0,
                    0.5 + ((m * 3) % 5) as f64 / 4.0,
                ],
            );
            w.cycles = 3.0 + (m % 4) as f64;
            w.rate = [100.0, 150.0, 200.0][m % 3];
            w.noise = 1e-3;
            w.jitter = 0.2;
            if m % 3 == 2 {
                w.standing = 0.5;
            }
            w
        })
        .collect()
}

pub(crate) fn demos_of(walks: &[Walk]) -> Demonstrations {
    let d = walks
        .iter()
        .enumerate()
        .map(|(m, w)| record(&format!("walk{m:02}"), w, 17 + m as u64))
        .collect();
    Demonstrations::new(JOINTS.iter().map(|s| s.to_string()).collect(), d).unwrap()
}

pub(crate) fn learned() -> (Vec<Walk>, RhythmicModel, rhythmic::RhythmicReport) {
    let w = walks();
    let (m, r) = rhythmic::learn(&demos_of(&w), &RhythmicConfig::default()).unwrap();
    (w, m, r)
}

/// The phase difference a - b wrapped to (-pi, pi].
fn wrap(a: f64) -> f64 {
    let x = a.rem_euclid(TAU);
    if x > std::f64::consts::PI {
        x - TAU
    } else {
        x
    }
}

/// The worst period error (relative) and phase error (rad, relative to the nominal's:
/// the origin is common) of a learned set against its truth.
fn estimation_errors(walks: &[Walk], model: &RhythmicModel) -> (f64, f64) {
    let n = model.nominal;
    let first = |w: &Walk| w.phase - TAU * w.standing / w.period;
    let (mut worst_p, mut worst_phi) = (0.0f64, 0.0f64);
    for (m, (w, d)) in walks.iter().zip(&model.demos).enumerate() {
        let ep = (d.period - w.period).abs() / w.period;
        let ephi = wrap(d.phase - model.demos[n].phase - (first(w) - first(&walks[n]))).abs();
        eprintln!("  walk {m:2}: period {:.4} s (truth {:.4}), phase error {ephi:.4} rad, skipped {:.3} s of a {:.3} s stand, {} cycles", d.period, w.period, d.skipped, w.standing, d.cycles);
        worst_p = worst_p.max(ep);
        worst_phi = worst_phi.max(ephi);
        if w.standing > 0.0 {
            assert!(
                d.skipped >= w.standing,
                "{m}: skipped {} s of a {} s stand",
                d.skipped,
                w.standing
            );
        }
    }
    (worst_p, worst_phi)
}

/// Walks of one shape (so the phase truth is the generator's): every period, phase,
/// sample rate, with noise, jittered sampling and standing starts.
#[test]
fn periods_and_phases_are_found_to_their_truth() {
    let walks: Vec<Walk> = walks()
        .into_iter()
        .map(|w| Walk {
            factors: [1.0, 1.0, 1.0],
            ..w
        })
        .collect();
    let cfg = RhythmicConfig {
        styles: sdmp::learn::StyleCount::Fixed(1),
        ..RhythmicConfig::default()
    };
    let (model, _) = rhythmic::learn(&demos_of(&walks), &cfg).unwrap();
    let (p, phi) = estimation_errors(&walks, &model);
    eprintln!(
        "one shape: periods within {:.4} %, phases within {phi:.4} rad",
        100.0 * p
    );
    assert!(p < 1e-3, "period error {p}");
    // a standing start faded in over one period leaves its tail (< 2 % of a range) in
    // the steady cycles of a two-cycle walk: 0.06 % of period, 0.011 rad measured
    assert!(phi < 0.02, "phase error {phi} rad");
    // walks of different styles: the phase that best correlates with the nominal's cycle
    // is not the generator's phase exactly (their harmonics differ), and the difference
    // is a style direction, learned with the style
    let walks = walks_varied();
    let (model, report) = rhythmic::learn(&demos_of(&walks), &RhythmicConfig::default()).unwrap();
    let (p, phi) = estimation_errors(&walks, &model);
    eprintln!("styles differ: periods within {:.4} %, correlation phase within {phi:.4} rad of the generator's; J = {} ({})", 100.0 * p, report.styles, report.styles_reason);
    assert!(p < 1e-3, "period error {p}");
    assert!(phi < 0.1, "phase error {phi} rad");
}

fn walks_varied() -> Vec<Walk> {
    walks()
}

#[test]
fn every_walk_is_reproduced_within_one_percent_of_each_joint_range() {
    let (_, _, report) = learned();
    let mut worst: f64 = 0.0;
    for d in &report.demos {
        let e = d.error.iter().fold(0.0f64, |m, v| m.max(*v));
        eprintln!("{}: period {:.4} s, phase {:.3}, skipped {:.3} s, {} cycles, error {:.3} %, peak acc ratio {:.3}", d.name, d.period, d.phase, d.skipped, d.cycles, 100.0 * e, d.acceleration_ratio);
        worst = worst.max(e);
        assert!(
            d.acceleration_ratio < 1.5,
            "{}: peak |q''| {}x the demo's",
            d.name,
            d.acceleration_ratio
        );
    }
    assert!(
        worst < 0.01,
        "worst reproduction {:.3} % of a joint's range",
        100.0 * worst
    );
}

#[test]
fn the_style_of_a_new_walk_and_its_period_and_phase_are_inferred() {
    let (walks, model, _) = learned();
    let mut w = Walk::new(1.13, 2.0, [1.0, 1.05, 1.0]);
    w.noise = 1e-3;
    w.cycles = 2.3;
    let motion = record("new", &w, 99);
    let s = rhythmic::infer(&model, &motion).unwrap();
    eprintln!("inferred {s:?}");
    assert!(
        (s.period - w.period).abs() / w.period < 3e-3,
        "period {}",
        s.period
    );
    // the inferred style, period and phase reproduce it within 1 % of each range
    let spec = RhythmicSpec {
        style: StyleSchedule::Constant(s.style.clone()),
        style_filter: None,
        period: PeriodSchedule::Constant(s.period),
        phase: s.phase,
        start: None,
        start_velocity: Vec::new(),
        anchor: model.anchor.clone(),
        dt: 1.0 / 150.0,
        cycles: 2.0,
    };
    let r = rhythmic::rollout(&model, &spec).unwrap();
    let mut worst: f64 = 0.0;
    for d in 0..3 {
        let (mut ss, mut lo, mut hi) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
        for (k, t) in r.trajectory.t.iter().enumerate() {
            let truth = cycle(&w.factors, w.phase + TAU * t / w.period)[d];
            ss += (r.trajectory.positions[k * 3 + d] - truth).powi(2);
            lo = lo.min(truth);
            hi = hi.max(truth);
        }
        worst = worst.max((ss / r.trajectory.len() as f64).sqrt() / (hi - lo));
    }
    eprintln!(
        "new walk reproduced within {:.3} % of each joint's range",
        100.0 * worst
    );
    assert!(worst < 0.01);
    let _ = walks;
}
