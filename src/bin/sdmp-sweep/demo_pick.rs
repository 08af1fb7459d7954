//! `--demo K` and `--dt` of `eval` and `rollout`: demonstration K's own situation and
//! style (K 1-based, file-name order), checked against the model, and the integration
//! step override.

use sdmp::model::Model;
use sdmp::sweep::situation::Situation;
use sdmp::{Error, Result};

/// The base situation: demonstration K's own start, goal, tau, duration and step with
/// `--demo K` (an error for K = 0 or K > M), else the sweep's default
/// ([`Situation::default_for`]).
pub fn base_situation(demo: Option<usize>, model: &Model) -> Result<Situation> {
    match demo {
        Some(0) => Err(Error::invalid("--demo", "K is 1-based (1..=M)")),
        Some(k) if k > model.demos.len() => Err(Error::invalid(
            "--demo",
            format!(
                "K = {k} but the model has {} demonstrations",
                model.demos.len()
            ),
        )),
        Some(k) => Situation::for_demo(model, k - 1),
        None => Situation::default_for(model),
    }
}

/// Demonstration K's style (K 1-based, already checked by [`base_situation`]).
pub fn demo_style(model: &Model, k: usize) -> Vec<f64> {
    model.styles[k - 1].clone()
}

/// Sets `sit.dt` to `--dt` when given (finite and > 0 s, else an error).
pub fn apply_dt(dt: Option<f64>, sit: &mut Situation) -> Result<()> {
    if let Some(dt) = dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::invalid(
                "--dt",
                format!("must be finite and > 0 s, got {dt}"),
            ));
        }
        sit.dt = dt;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use sdmp::engine::workload::synthetic_model;

    #[test]
    fn demo_k_is_one_based_and_bounded() {
        let model = synthetic_model();
        let m = model.demos.len();
        let msg = |r: Result<Situation>| r.err().map(|e| e.to_string()).unwrap_or_default();
        assert!(msg(base_situation(Some(0), &model)).contains("K is 1-based (1..=M)"));
        let over = msg(base_situation(Some(m + 1), &model));
        assert!(over.contains(&format!(
            "K = {} but the model has {m} demonstrations",
            m + 1
        )));
        let last = base_situation(Some(m), &model).unwrap();
        assert_eq!(last.source.start, format!("demo {m}"));
        assert_eq!(demo_style(&model, m), model.styles[m - 1]);
        assert!(base_situation(None, &model).is_ok());
    }

    #[test]
    fn dt_must_be_finite_and_positive() {
        let mut sit = base_situation(None, &synthetic_model()).unwrap();
        let before = sit.dt;
        apply_dt(None, &mut sit).unwrap();
        assert_eq!(sit.dt, before);
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(apply_dt(Some(bad), &mut sit).is_err());
        }
        apply_dt(Some(0.004), &mut sit).unwrap();
        assert_eq!(sit.dt, 0.004);
    }
}
