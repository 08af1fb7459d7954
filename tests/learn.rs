//! Learning: regressors against each other and analytic cases, style inference, model
//! files, configuration errors.

use sdmp::dmp::ForcingScale;
use sdmp::learn::{
    infer_style, learn, Demonstration, Demonstrations, DofScaling, KernelConfig, LearnConfig,
    LearnOptions, Nominal, Regressor, StyleCount,
};
use sdmp::model::Model;
use sdmp::rollout::{rollout, RolloutSpec};

/// M demos `w0 B1 + w1 B2 + B3` (two weighted shapes plus one shared shape), 2 DoFs,
/// different durations and sample counts: three styles explain them exactly.
fn two_style_demos() -> (Demonstrations, Vec<[f64; 2]>) {
    let weights: Vec<[f64; 2]> = vec![[1.0, 0.2], [0.8, -0.5], [1.3, 0.4], [0.6, 0.9], [1.1, -0.2]];
    let demos = weights
        .iter()
        .enumerate()
        .map(|(m, w)| {
            let dur = 1.0 + 0.3 * m as f64;
            let c = 300 + 50 * m;
            let t: Vec<f64> = (0..c)
                .map(|i| 0.5 + dur * i as f64 / (c - 1) as f64)
                .collect();
            let mut y = Vec::new();
            for &tt in &t {
                let u = (tt - 0.5) / dur;
                let b1 = (std::f64::consts::PI * u).sin().powi(2);
                let b2 = (2.0 * std::f64::consts::PI * u).sin() * (1.0 - u);
                y.push(w[0] * b1 + w[1] * b2 + u);
                y.push(-0.5 * w[0] * b2 + w[1] * b1 + 2.0 * u);
            }
            Demonstration::new(format!("m{m}"), 2, t, y).unwrap()
        })
        .collect();
    (
        Demonstrations::new(vec!["a".into(), "b".into()], demos).unwrap(),
        weights,
    )
}

fn rmse_rel(report: &sdmp::learn::LearnReport) -> f64 {
    report
        .demos
        .iter()
        .map(|d| d.rmse / d.range)
        .fold(0.0, f64::max)
}

/// Three underlying shapes: three significant singular values, the rest at the level of
/// the alignment's interpolation error, and every regressor reproduces every demo.
#[test]
fn rank_three_data_gives_three_styles_and_every_regressor_fits() {
    let (demos, _) = two_style_demos();
    for reg in [Regressor::Lwr, Regressor::Ls, Regressor::Gpr] {
        let cfg = LearnConfig {
            regressor: reg,
            styles: StyleCount::Energy(0.99999),
            ..Default::default()
        };
        let (model, report) = learn(&demos, &cfg).unwrap();
        let s = &report.singular_values;
        assert!(s[2] / s[0] > 1e-2, "{reg}: sigma3/sigma1 = {}", s[2] / s[0]);
        assert!(s[3] / s[0] < 1e-3, "{reg}: sigma4/sigma1 = {}", s[3] / s[0]);
        assert_eq!(report.styles, 3, "{reg}");
        let tol = if reg == Regressor::Lwr { 0.02 } else { 0.005 }; // LWR is the least accurate fit
        assert!(
            rmse_rel(&report) < tol,
            "{reg}: worst relative rmse {}",
            rmse_rel(&report)
        );
        assert_eq!(model.regressor, reg);
    }
}

/// LS and GPR agree with each other closely (GPR = smoothed targets projected by LS).
#[test]
fn ls_and_gpr_agree() {
    let (demos, _) = two_style_demos();
    let ls = learn(
        &demos,
        &LearnConfig {
            regressor: Regressor::Ls,
            styles: StyleCount::Fixed(3),
            ..Default::default()
        },
    )
    .unwrap()
    .0;
    let gp = learn(
        &demos,
        &LearnConfig {
            regressor: Regressor::Gpr,
            styles: StyleCount::Fixed(3),
            ..Default::default()
        },
    )
    .unwrap()
    .0;
    let sp = RolloutSpec::for_demo(&ls, 1).unwrap();
    let a = rollout(&ls, &sp).unwrap();
    let b = rollout(&gp, &sp).unwrap();
    let diff = a
        .positions
        .iter()
        .zip(&b.positions)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(diff < 5e-3, "max |LS - GPR| = {diff}");
}

/// The styles S are orthonormal columns (U of the SVD) with the sign convention sum >= 0,
/// and style inference recovers each demo's own style.
#[test]
fn styles_are_orthonormal_and_inference_recovers_them() {
    let (demos, _) = two_style_demos();
    let (model, _) = learn(
        &demos,
        &LearnConfig {
            styles: StyleCount::Fixed(3),
            ..Default::default()
        },
    )
    .unwrap();
    for j in 0..3 {
        let col: Vec<f64> = model.styles.iter().map(|r| r[j]).collect();
        assert!((col.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-10);
        assert!(col.iter().sum::<f64>() >= 0.0);
    }
    let dot: f64 = model.styles.iter().map(|r| r[0] * r[1]).sum();
    assert!(dot.abs() < 1e-10);
    for (k, demo) in demos.demos().iter().enumerate() {
        let s = infer_style(&model, demo).unwrap();
        for j in 0..3 {
            assert!(
                (s[j] - model.styles[k][j]).abs() < 2e-3,
                "demo {k}: {s:?} vs {:?}",
                model.styles[k]
            );
        }
    }
}

/// A new motion mixing the shapes with known weights gets the style that the affine
/// relation between weights and the demos' styles predicts: with `(w, 1) = sum_m l_m
/// (w_m, 1)` over demos 0..3, the style is `sum_m l_m s_m` (the targets are linear).
#[test]
fn inferred_style_of_a_new_mixture_is_the_affine_prediction() {
    let (demos, weights) = two_style_demos();
    let (model, _) = learn(
        &demos,
        &LearnConfig {
            styles: StyleCount::Fixed(3),
            ..Default::default()
        },
    )
    .unwrap();
    let w = [0.9, 0.1];
    // solve [w_0 w_1 w_2; 1 1 1] l = [w; 1] (Cramer)
    let m = [
        [weights[0][0], weights[1][0], weights[2][0]],
        [weights[0][1], weights[1][1], weights[2][1]],
        [1.0, 1.0, 1.0],
    ];
    let rhs = [w[0], w[1], 1.0];
    let det3 = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det3(m);
    let l: Vec<f64> = (0..3)
        .map(|c| {
            let mut a = m;
            for r in 0..3 {
                a[r][c] = rhs[r];
            }
            det3(a) / d
        })
        .collect();
    let dur = 1.7;
    let c = 420;
    let t: Vec<f64> = (0..c).map(|i| dur * i as f64 / (c - 1) as f64).collect();
    let mut y = Vec::new();
    for &tt in &t {
        let u = tt / dur;
        let b1 = (std::f64::consts::PI * u).sin().powi(2);
        let b2 = (2.0 * std::f64::consts::PI * u).sin() * (1.0 - u);
        y.push(w[0] * b1 + w[1] * b2 + u);
        y.push(-0.5 * w[0] * b2 + w[1] * b1 + 2.0 * u);
    }
    let demo = Demonstration::new("new", 2, t, y).unwrap();
    let s = infer_style(&model, &demo).unwrap();
    for (j, sj) in s.iter().enumerate() {
        let pred: f64 = (0..3).map(|k| l[k] * model.styles[k][j]).sum();
        assert!((sj - pred).abs() < 5e-3, "j={j}: {sj} vs {pred}");
    }
}

/// Options: goal-offset forcing scale, RMS DoF scaling and an explicit nominal all learn
/// models that still reproduce the demos.
#[test]
fn options_still_reproduce_the_demos() {
    let (demos, _) = two_style_demos();
    for options in [
        LearnOptions {
            forcing_scale: ForcingScale::GoalOffset,
            ..Default::default()
        },
        LearnOptions {
            dof_scaling: DofScaling::Rms,
            ..Default::default()
        },
        LearnOptions {
            nominal: Nominal::Index(4),
            ..Default::default()
        },
    ] {
        let cfg = LearnConfig {
            styles: StyleCount::Fixed(3),
            options,
            ..Default::default()
        };
        let (model, report) = learn(&demos, &cfg).unwrap();
        assert!(
            rmse_rel(&report) < 0.01,
            "{options:?}: {}",
            rmse_rel(&report)
        );
        if let Nominal::Index(k) = options.nominal {
            assert_eq!(model.nominal, k);
        }
    }
}

/// The model round-trips through JSON; bad files are errors naming the field.
#[test]
fn model_json_roundtrip_and_validation() {
    let (demos, _) = two_style_demos();
    let (model, _) = learn(&demos, &LearnConfig::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.json");
    model.save(&path).unwrap();
    assert_eq!(Model::load(&path).unwrap(), model);

    let text = std::fs::read_to_string(&path).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["format_version"] = 99.into();
    let e = Model::from_json(&v.to_string(), &path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("format_version") && e.contains("99"), "{e}");

    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["weights"].as_array_mut().unwrap().pop();
    let e = Model::from_json(&v.to_string(), &path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("weights"), "{e}");

    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["styles"][1] = serde_json::json!([1.0]);
    let e = Model::from_json(&v.to_string(), &path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("styles[1]"), "{e}");

    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v.as_object_mut().unwrap().remove("format_version");
    assert!(Model::from_json(&v.to_string(), &path)
        .unwrap_err()
        .to_string()
        .contains("format_version"));
    assert!(Model::from_json("{not json", &path)
        .unwrap_err()
        .to_string()
        .contains("line 1"));
    assert!(Model::load(dir.path().join("missing.json")).is_err());
}

/// Impossible configurations are errors, not panics.
#[test]
fn bad_configurations_are_errors() {
    let (demos, _) = two_style_demos();
    for cfg in [
        LearnConfig {
            styles: StyleCount::Fixed(0),
            ..Default::default()
        },
        LearnConfig {
            styles: StyleCount::Fixed(6),
            ..Default::default()
        },
        LearnConfig {
            styles: StyleCount::Energy(1.5),
            ..Default::default()
        },
        LearnConfig {
            kernels: KernelConfig {
                count: 1,
                width_factor: 1.0,
                gate: 0.0,
                smooth_count: None,
            },
            ..Default::default()
        },
        LearnConfig {
            options: LearnOptions {
                nominal: Nominal::Index(9),
                ..Default::default()
            },
            ..Default::default()
        },
        LearnConfig {
            options: LearnOptions {
                gpr_noise: 0.0,
                ..Default::default()
            },
            ..Default::default()
        },
    ] {
        assert!(learn(&demos, &cfg).is_err(), "{cfg:?}");
    }
    // goal-offset scaling with a DoF whose goal equals its start
    let flat: Vec<Demonstration> = (0..3)
        .map(|m| {
            let t: Vec<f64> = (0..20).map(|i| i as f64 * 0.1).collect();
            let y: Vec<f64> = t
                .iter()
                .map(|t| (m as f64 + 1.0) * (t * std::f64::consts::PI / 1.9).sin())
                .collect();
            Demonstration::new(format!("f{m}"), 1, t, y).unwrap()
        })
        .collect();
    let flat = Demonstrations::new(vec!["q".into()], flat).unwrap();
    let cfg = LearnConfig {
        options: LearnOptions {
            forcing_scale: ForcingScale::GoalOffset,
            ..Default::default()
        },
        ..Default::default()
    };
    // sin(pi) = 1.2e-16: g - y0 is zero to round-off, which the goal-offset form cannot divide by
    let e = learn(&flat, &cfg).unwrap_err().to_string();
    assert!(e.contains("g - y0"), "{e}");
    // demonstration validation
    assert!(Demonstration::new("x", 1, vec![0.0; 5], vec![0.0; 5]).is_err());
    assert!(Demonstration::new(
        "x",
        1,
        (0..10).map(|i| i as f64).collect(),
        vec![f64::NAN; 10]
    )
    .is_err());
    assert!(Demonstration::new(
        "x",
        1,
        (0..10).map(|i| (i % 5) as f64).collect(),
        vec![0.0; 10]
    )
    .is_err());
    assert!(
        Demonstration::new("x", 2, (0..10).map(|i| i as f64).collect(), vec![0.0; 10]).is_err()
    );
    let one =
        Demonstration::new("x", 1, (0..10).map(|i| i as f64).collect(), vec![0.0; 10]).unwrap();
    assert!(Demonstrations::new(vec!["q".into()], vec![one.clone()]).is_err());
    assert!(Demonstrations::new(vec!["q".into(), "r".into()], vec![one.clone(), one]).is_err());
}
