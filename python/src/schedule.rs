//! Style and period schedules from Python arguments: a list of `(t, value)` pairs as the
//! library's keyframes ([`sdmp::rollout::StyleSchedule`],
//! [`sdmp::rhythmic::PeriodSchedule`]), the Python form of the CLI's repeated
//! `--keyframe T:S1,...` and `--period-keyframe T:P`.
//!
//! A schedule blends its keyframes linearly and holds the first and last value outside
//! them:
//!
//! ```text
//! v(t) = v_i + (t - t_i) (v_{i+1} - v_i) / (t_{i+1} - t_i)   for t_i <= t < t_{i+1}
//! v(t) = v_0 for t <= t_0,   v(t) = v_last for t >= t_last
//! ```
//!
//! Only the shapes are checked here (a pair per item, a number and a 1-D array); the
//! values (increasing times, a period > 0, a style of length J) are checked by the
//! library's `validate`, whose message names the keyframe, as the CLI's does.

use numpy::ndarray::Ix1;
use pyo3::prelude::*;
use sdmp::rhythmic::{PeriodKeyframe, PeriodSchedule};
use sdmp::rollout::{Keyframe, StyleSchedule};

use crate::model::to_py_invalid;

/// `obj`, an iterable of `(t, value)` pairs (tuples, lists or rows), as its pairs; any
/// other shape is a `ValueError` naming `what` and the item.
fn pairs<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Vec<(f64, Bound<'py, PyAny>)>> {
    let not_pairs = || to_py_invalid(what, "expected a list of (t, value) pairs".into());
    let mut out = Vec::new();
    for (i, item) in obj.try_iter().map_err(|_| not_pairs())?.enumerate() {
        let item = item?;
        let bad = |why: String| to_py_invalid(what, format!("item {i}: {why}"));
        match item.len() {
            Ok(2) => {}
            Ok(n) => return Err(bad(format!("expected a (t, value) pair, got {n} values"))),
            Err(_) => return Err(bad("expected a (t, value) pair".into())),
        }
        let t = item
            .get_item(0)?
            .extract::<f64>()
            .map_err(|_| bad("the time t is not a number (s)".into()))?;
        out.push((t, item.get_item(1)?));
    }
    Ok(out)
}

/// The style schedule of `style` (J,) or `keyframes`, a list of `(t, style (J,))`: exactly
/// one of the two (else a `ValueError` naming both).
pub(crate) fn style_schedule(
    style: Option<&Bound<'_, PyAny>>,
    keyframes: Option<&Bound<'_, PyAny>>,
) -> PyResult<StyleSchedule> {
    match (style, keyframes) {
        (Some(s), None) => {
            let s = crate::array::<f64, Ix1>(s, "style", "(J,)")?;
            Ok(StyleSchedule::Constant(s.as_array().to_vec()))
        }
        (None, Some(k)) => {
            let frames = pairs(k, "keyframes")?
                .into_iter()
                .enumerate()
                .map(|(i, (time, s))| {
                    let what = format!("keyframes (item {i}'s style)");
                    let s = crate::array::<f64, Ix1>(&s, &what, "(J,)")?;
                    Ok(Keyframe {
                        time,
                        style: s.as_array().to_vec(),
                    })
                })
                .collect::<PyResult<_>>()?;
            Ok(StyleSchedule::Keyframes(frames))
        }
        (given, _) => Err(to_py_invalid(
            "style / keyframes",
            format!(
                "give exactly one of style (J,) and keyframes [(t, style), ...], got {}",
                if given.is_some() { "both" } else { "neither" }
            ),
        )),
    }
}

/// The period schedule of `period` (s) or `period_keyframes`, a list of `(t, period)`; at
/// most one of the two (both is a `ValueError` naming both); `None` when neither is given.
pub(crate) fn period_schedule(
    period: Option<f64>,
    period_keyframes: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<PeriodSchedule>> {
    match (period, period_keyframes) {
        (None, None) => Ok(None),
        (Some(p), None) => Ok(Some(PeriodSchedule::Constant(p))),
        (None, Some(k)) => {
            let frames = pairs(k, "period_keyframes")?
                .into_iter()
                .enumerate()
                .map(|(i, (time, p))| {
                    let period = p.extract::<f64>().map_err(|_| {
                        to_py_invalid(
                            "period_keyframes",
                            format!("item {i}: the period is not a number (s)"),
                        )
                    })?;
                    Ok(PeriodKeyframe { time, period })
                })
                .collect::<PyResult<_>>()?;
            Ok(Some(PeriodSchedule::Keyframes(frames)))
        }
        (Some(_), Some(_)) => Err(to_py_invalid(
            "period / period_keyframes",
            "give at most one of period (s) and period_keyframes [(t, period), ...], got both"
                .into(),
        )),
    }
}
