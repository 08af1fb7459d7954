//! The step-over target's JSON (issue 24): a target file
//!
//! ```json
//! {"step_over": {"height": 0.12, "x": [0.0, 0.1], "margin": 0.02}}
//! ```
//!
//! with `height` (m above the ground, finite), `x` (`[x0, x1]`, m along the walking
//! direction, `x0 < x1`), `margin` (m, >= 0; default 0) and an optional `swing_speed`
//! (m/s, > 0; default [`DEFAULT_SWING_SPEED`]), all in the leg's base frame
//! ([`crate::task::step_over`]). Errors name the file and the field
//! (`field "step_over.x"`) and say what was expected.

use serde_json::{Map, Value};
use std::path::Path;

use crate::task::step_over::{StepOver, DEFAULT_SWING_SPEED};
use crate::{Error, Result};

/// The keys of a `step_over` object.
const KEYS: [&str; 4] = ["height", "x", "margin", "swing_speed"];

/// Reads a target file holding one `{"step_over": {...}}`.
pub fn read(path: &Path) -> Result<StepOver> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let v: Value = serde_json::from_str(&text)
        .map_err(|e| Error::parse(path, Some(format!("line {}", e.line())), e.to_string()))?;
    target(&v, path)
}

/// A whole target value `{"step_over": {...}}`.
pub fn target(v: &Value, path: &Path) -> Result<StepOver> {
    target_at(v, path, "")
}

/// [`target`] for the value at field `prefix` of the file (`"[2]"` for the third of an
/// array; `""`: the top level), which prefixes the fields its errors name.
pub fn target_at(v: &Value, path: &Path, prefix: &str) -> Result<StepOver> {
    let at = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    let err = |f: &str, m: String| Error::parse(path, Some(format!("field \"{f}\"")), m);
    match v {
        Value::Object(m) if m.len() == 1 && m.contains_key("step_over") => {
            step_over(&m["step_over"], path, &at("step_over"))
        }
        Value::Object(m) => Err(err(
            &at(m
                .keys()
                .find(|k| *k != "step_over")
                .map_or("", |k| k.as_str())),
            "expected exactly one key, `step_over` (a step target takes no situation keys: \
             its period and cycles are flags)"
                .into(),
        )),
        _ => Err(err(
            prefix,
            format!(
                "expected an object {{\"step_over\": {{...}}}}, got {}",
                kind(v)
            ),
        )),
    }
}

/// The `step_over` object `v` found at `field` of the file `path` (for labels).
pub fn step_over(v: &Value, path: &Path, field: &str) -> Result<StepOver> {
    let at = |k: &str| format!("{field}.{k}");
    let err = |f: String, m: String| Error::parse(path, Some(format!("field \"{f}\"")), m);
    let Value::Object(m) = v else {
        return Err(err(
            field.into(),
            format!(
                "expected an object {{\"height\": h, \"x\": [x0, x1], \"margin\": m}}, got {}",
                kind(v)
            ),
        ));
    };
    if let Some(k) = m.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(err(
            at(k),
            format!("unknown key (expected one of: {})", KEYS.join(", ")),
        ));
    }
    let number = |m: &Map<String, Value>, k: &str| -> Result<Option<f64>> {
        match m.get(k) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::Number(n)) => match n.as_f64() {
                Some(x) if x.is_finite() => Ok(Some(x)),
                _ => Err(err(at(k), format!("expected a finite number, got {n}"))),
            },
            Some(other) => Err(err(
                at(k),
                format!("expected a number, got {}", kind(other)),
            )),
        }
    };
    let height = number(m, "height")?
        .ok_or_else(|| err(at("height"), "missing (the obstacle's height in m)".into()))?;
    let x = match m.get("x") {
        Some(Value::Array(a)) if a.len() == 2 => {
            let x0 = a[0].as_f64().filter(|x| x.is_finite());
            let x1 = a[1].as_f64().filter(|x| x.is_finite());
            match (x0, x1) {
                (Some(x0), Some(x1)) if x0 < x1 => [x0, x1],
                (Some(x0), Some(x1)) => {
                    return Err(err(at("x"), format!("expected x0 < x1, got [{x0}, {x1}]")))
                }
                _ => return Err(err(at("x"), "expected two finite numbers [x0, x1]".into())),
            }
        }
        None | Some(Value::Null) => {
            return Err(err(
                at("x"),
                "missing (where the obstacle lies: [x0, x1] in m)".into(),
            ))
        }
        Some(other) => {
            return Err(err(
                at("x"),
                format!("expected [x0, x1] (two numbers), got {}", describe(other)),
            ))
        }
    };
    let margin = number(m, "margin")?.unwrap_or(0.0);
    if margin < 0.0 {
        return Err(err(at("margin"), format!("expected >= 0 m, got {margin}")));
    }
    let swing_speed = number(m, "swing_speed")?.unwrap_or(DEFAULT_SWING_SPEED);
    if swing_speed <= 0.0 {
        return Err(err(
            at("swing_speed"),
            format!("expected > 0 m/s, got {swing_speed}"),
        ));
    }
    let s = StepOver {
        height,
        x,
        margin,
        swing_speed,
    };
    s.validate()?;
    Ok(s)
}

/// What kind of JSON value `v` is, for messages.
fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// `kind`, with an array's length.
fn describe(v: &Value) -> String {
    match v {
        Value::Array(a) => format!("an array of {}", a.len()),
        _ => kind(v).into(),
    }
}
