//! The paper's synthetic experiment (Section II.D, Fig. 4), with the default regressor:
//! ten demos `y_m(t) = (1 + 0.25 m) sin(2 pi t - pi/2) + (1 + 0.25 m)`, m = 1..10, on
//! [0, 2] s, `alpha_z = beta_z = 1.5`, `alpha_x = 0.2`, tau such that x(2 s) < 0.05.

use sdmp::dmp::DmpConstants;
use sdmp::learn::{learn, Demonstration, Demonstrations, LearnConfig, LearnOptions, TauRule};
use sdmp::model::Model;
use sdmp::rollout::{rollout, RolloutSpec, StyleSchedule};

const SAMPLES: usize = 1001;

fn amplitude(m: usize) -> f64 {
    1.0 + 0.25 * m as f64
}

fn demos() -> Demonstrations {
    let demos = (1..=10)
        .map(|m| {
            let t: Vec<f64> = (0..SAMPLES)
                .map(|c| 2.0 * c as f64 / (SAMPLES - 1) as f64)
                .collect();
            let a = amplitude(m);
            let y = t
                .iter()
                .map(|t| {
                    a * (2.0 * std::f64::consts::PI * t - std::f64::consts::FRAC_PI_2).sin() + a
                })
                .collect();
            Demonstration::new(format!("demo_{m:02}"), 1, t, y).unwrap()
        })
        .collect();
    Demonstrations::new(vec!["y".into()], demos).unwrap()
}

fn model() -> Model {
    // tau = 0.13 s gives x(2 s) = exp(-0.2 * 2 / 0.13) = 0.046 < 0.05.
    let cfg = LearnConfig {
        constants: DmpConstants {
            alpha_z: 1.5,
            beta_z: 1.5,
            alpha_x: 0.2,
            tau: 0.13,
            form: sdmp::dmp::DmpForm::Paper,
            start: sdmp::dmp::StartTerm::Linear,
        },
        options: LearnOptions {
            // the paper's experiment, in the paper's form (eq 7)
            form: sdmp::learn::FormRule::Fixed(sdmp::dmp::DmpForm::Paper),
            tau_rule: TauRule::Fixed,
            ..Default::default()
        },
        ..Default::default()
    };
    let (model, report) = learn(&demos(), &cfg).unwrap();
    assert_eq!(
        report.styles, 1,
        "the default energy rule must pick one style"
    );
    model
}

fn spec(model: &Model, s: f64, goal: f64, tau: f64, duration: f64) -> RolloutSpec {
    RolloutSpec {
        style: StyleSchedule::Constant(vec![s]),
        y0: vec![0.0],
        v0: Vec::new(),
        goal: vec![goal],
        tau,
        dt: model.dt,
        duration,
    }
}

#[test]
fn one_dominant_singular_value() {
    let m = model();
    let s = &m.singular_values;
    assert_eq!(s.len(), 10);
    assert!(s[1] / s[0] < 1e-6, "sigma2/sigma1 = {}", s[1] / s[0]);
    assert!(m.constants.phase(2.0, m.constants.tau) < 0.05);
}

#[test]
fn each_demo_is_reproduced_from_its_own_style() {
    let model = model();
    let demos = demos();
    for (k, demo) in demos.demos().iter().enumerate() {
        let traj = rollout(&model, &RolloutSpec::for_demo(&model, k).unwrap()).unwrap();
        assert_eq!(traj.len(), SAMPLES);
        let se: f64 = (0..SAMPLES)
            .map(|c| (traj.positions[c] - demo.positions()[c]).powi(2))
            .sum();
        let rmse = (se / SAMPLES as f64).sqrt();
        assert!(
            rmse < 0.01 * amplitude(k + 1),
            "demo {}: rmse {rmse}",
            k + 1
        );
        // the bimodal shape: peaks of 2A near t = 0.5 s and 1.5 s, back near 0 at t = 1 s
        let y = |t: f64| traj.positions[(t / model.dt).round() as usize];
        let a = amplitude(k + 1);
        assert!(
            (y(0.5) - 2.0 * a).abs() < 0.03 * a
                && (y(1.5) - 2.0 * a).abs() < 0.03 * a
                && y(1.0).abs() < 0.03 * a
        );
    }
}

#[test]
fn goal_is_reached() {
    let model = model();
    for k in [0, 9] {
        let s = model.styles[k][0];
        let traj = rollout(&model, &spec(&model, s, 0.0, model.constants.tau, 8.0)).unwrap();
        let last = *traj.positions.last().unwrap();
        assert!(
            last.abs() < 1e-3 * amplitude(k + 1),
            "demo {}: y(8 s) = {last}",
            k + 1
        );
    }
}

#[test]
fn other_goals_shift_the_attractor_independently_of_style() {
    let model = model();
    let tau = model.constants.tau;
    let (s1, s2) = (model.styles[0][0], model.styles[7][0]);
    for g in [-2.0, 1.0, 3.0] {
        let a0 = rollout(&model, &spec(&model, s1, 0.0, tau, 8.0)).unwrap();
        let ag = rollout(&model, &spec(&model, s1, g, tau, 8.0)).unwrap();
        let b0 = rollout(&model, &spec(&model, s2, 0.0, tau, 8.0)).unwrap();
        let bg = rollout(&model, &spec(&model, s2, g, tau, 8.0)).unwrap();
        assert!(
            (ag.positions.last().unwrap() - g).abs() < 1e-3 * g.abs(),
            "goal {g} not reached"
        );
        // the goal's effect (a spring-damper step response) does not depend on the style
        for k in 0..ag.len() {
            let da = ag.positions[k] - a0.positions[k];
            let db = bg.positions[k] - b0.positions[k];
            assert!(
                (da - db).abs() < 1e-9 * (1.0 + da.abs()),
                "k={k}: {da} vs {db}"
            );
        }
    }
}

#[test]
fn tau_scales_time() {
    let model = model();
    let tau = model.constants.tau;
    let s = model.styles[4][0];
    let base = rollout(&model, &spec(&model, s, 0.0, tau, 2.0)).unwrap();
    for factor in [0.5, 2.0, 3.0] {
        // tau' = factor tau with dt' = factor dt: the same path, `factor` times slower
        let mut sp = spec(&model, s, 0.0, tau * factor, 2.0 * factor);
        sp.dt = model.dt * factor;
        let slow = rollout(&model, &sp).unwrap();
        assert_eq!(slow.len(), base.len());
        for k in 0..base.len() {
            assert!(
                (slow.positions[k] - base.positions[k]).abs() < 1e-9,
                "factor {factor}, k={k}"
            );
            assert!(
                (slow.velocities[k] * factor - base.velocities[k]).abs()
                    < 1e-7 * (1.0 + base.velocities[k].abs())
            );
        }
    }
}

#[test]
fn amplitude_is_linear_in_style_between_and_beyond_the_demos() {
    let model = model();
    let tau = model.constants.tau;
    let styles: Vec<f64> = model.styles.iter().map(|r| r[0]).collect();
    // the demos' styles are affine in their amplitudes: s_m = c A_m (y0 = g = 0, no offset)
    let c = styles[0] / amplitude(1);
    for (m, s) in styles.iter().enumerate() {
        assert!(
            (s / amplitude(m + 1) - c).abs() < 1e-6 * c.abs(),
            "style of demo {} not proportional to its amplitude",
            m + 1
        );
    }
    let peak = |s: f64| {
        let t = rollout(&model, &spec(&model, s, 0.0, tau, 2.0)).unwrap();
        let (lo, hi) = t
            .positions
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        hi - lo
    };
    let per_unit = peak(styles[0]) / styles[0];
    // between demos, beyond the largest, below the smallest, and zero
    for s in [
        0.5 * (styles[2] + styles[3]),
        1.7 * styles[9],
        0.3 * styles[0],
        4.0 * styles[9],
    ] {
        let p = peak(s);
        assert!(
            (p / s - per_unit).abs() < 1e-9 * per_unit,
            "s = {s}: amplitude {p} vs {}",
            per_unit * s
        );
        // and it is the amplitude the demos' relation predicts: 2 A with A = s / c
        assert!(
            (p - 2.0 * s / c).abs() < 0.02 * p,
            "s = {s}: {p} vs {}",
            2.0 * s / c
        );
    }
    assert!(peak(0.0).abs() < 1e-12);
}
