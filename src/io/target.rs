//! Target files (JSON), parsed and validated into [`crate::task::Target`]s.
//!
//! A file holds one target object or a JSON array of them; all lengths in metres, times
//! in seconds, in the arm's base frame:
//!
//! ```json
//! {"ball": {"position": [0.45, -0.30, -0.05], "radius": 0.02, "window": [0.2, 0.9]}}
//! {"obstacle": {"height": -0.10, "floor": -1.45, "footprint": {"min": [0.25, -0.15], "max": [0.40, 0.05]}, "margin": 0.02}}
//! ```
//!
//! * `ball`: `position` (3 finite numbers) and `radius` (> 0) required; `window`
//!   (`[t0, t1]`, `0 <= t0 <= t1`) optional.
//! * `obstacle`: `height` and `footprint` (`min`, `max`: 2 numbers each, `min < max`)
//!   required; `floor` (< height, default -1.45, [`crate::task::obstacle::DEFAULT_FLOOR`])
//!   and `margin` (>= 0, default 0) optional.
//!
//! Unknown keys, wrong lengths, wrong types, non-positive radius, non-finite numbers
//! (JSON has no NaN; a bare `NaN`/`Infinity` token is reported with the key before it)
//! give [`Error::Parse`] naming the field, e.g. `field "[1].ball.radius"`.

use crate::task::obstacle::DEFAULT_FLOOR;
use crate::task::{Ball, Obstacle, Target};
use crate::{Error, Result};
use serde_json::{Map, Value};
use std::path::{Path, PathBuf};

/// Loads a target file: one target object or an array of them (at least one).
pub fn load(path: impl AsRef<Path>) -> Result<Vec<Target>> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_str(&text, path)
}

/// Parses target JSON text; `path` labels errors.
pub fn parse_str(text: &str, path: impl AsRef<Path>) -> Result<Vec<Target>> {
    let p = Ctx {
        path: path.as_ref().to_path_buf(),
    };
    let text = crate::io::json::strip_bom(text);
    let value: Value = serde_json::from_str(text).map_err(|e| p.syntax(text, &e))?;
    match value {
        Value::Array(items) => {
            if items.is_empty() {
                return Err(p.err("(top level)", "the array holds no target"));
            }
            items
                .iter()
                .enumerate()
                .map(|(i, v)| p.target(v, &format!("[{i}]")))
                .collect()
        }
        v @ Value::Object(_) => Ok(vec![p.target(&v, "")?]),
        _ => Err(p.err(
            "(top level)",
            "expected a target object such as {\"ball\": {...}} or an array of them",
        )),
    }
}

struct Ctx {
    path: PathBuf,
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

impl Ctx {
    fn err(&self, field: &str, message: impl Into<String>) -> Error {
        Error::parse(&self.path, Some(format!("field \"{field}\"")), message)
    }

    fn syntax(&self, text: &str, e: &serde_json::Error) -> Error {
        let (line, col) = (e.line(), e.column());
        // Locate the offending byte and, for NaN/Infinity tokens, name the key before it.
        let offset: usize = text
            .split_inclusive('\n')
            .take(line.saturating_sub(1))
            .map(str::len)
            .sum::<usize>()
            + col.saturating_sub(1);
        let rest = text.get(offset.min(text.len())..).unwrap_or("");
        let rest = rest.trim_start_matches([' ', ':']);
        let before = text.get(..offset.min(text.len())).unwrap_or("");
        let token = ["NaN", "nan", "Infinity", "-Infinity", "inf", "-inf"]
            .iter()
            .find(|t| rest.starts_with(**t) || before.ends_with(**t));
        if let Some(t) = token {
            if let Some(key) = last_key(before) {
                return Error::parse(
                    &self.path,
                    Some(format!("field \"{key}\", line {line}")),
                    format!("`{t}` is not a finite number (JSON has no NaN or infinity)"),
                );
            }
        }
        Error::parse(
            &self.path,
            Some(format!("line {line}, column {col}")),
            format!("invalid JSON: {e}"),
        )
    }

    fn object<'a>(
        &self,
        v: &'a Value,
        field: &str,
        allowed: &[&str],
    ) -> Result<&'a Map<String, Value>> {
        let Value::Object(m) = v else {
            return Err(self.err(field, format!("expected an object, got {}", kind(v))));
        };
        for k in m.keys() {
            if !allowed.contains(&k.as_str()) {
                return Err(self.err(
                    &join(field, k),
                    format!("unknown key (expected one of: {})", allowed.join(", ")),
                ));
            }
        }
        Ok(m)
    }

    fn number(&self, v: Option<&Value>, field: &str) -> Result<f64> {
        match v {
            None => Err(self.err(field, "missing (a number is required)")),
            Some(Value::Number(n)) => match n.as_f64() {
                Some(x) if x.is_finite() => Ok(x),
                _ => Err(self.err(field, "not a finite number")),
            },
            Some(other) => Err(self.err(field, format!("expected a number, got {}", kind(other)))),
        }
    }

    fn array<const N: usize>(&self, v: Option<&Value>, field: &str) -> Result<[f64; N]> {
        let Some(v) = v else {
            return Err(self.err(
                field,
                format!("missing (an array of {N} numbers is required)"),
            ));
        };
        let Value::Array(a) = v else {
            return Err(self.err(
                field,
                format!("expected an array of {N} numbers, got {}", kind(v)),
            ));
        };
        if a.len() != N {
            return Err(self.err(field, format!("expected {N} numbers, got {}", a.len())));
        }
        let mut out = [0.0; N];
        for (i, x) in a.iter().enumerate() {
            out[i] = self.number(Some(x), &format!("{field}[{i}]"))?;
        }
        Ok(out)
    }

    fn target(&self, v: &Value, prefix: &str) -> Result<Target> {
        let here = if prefix.is_empty() {
            "(top level)"
        } else {
            prefix
        };
        let m = self.object(v, here, &["ball", "obstacle"]).map_err(|e| {
            match (e, prefix.is_empty()) {
                (
                    Error::Parse {
                        location, message, ..
                    },
                    true,
                ) => Error::parse(
                    &self.path,
                    location.map(|l| l.replace("(top level).", "")),
                    message,
                ),
                (e, _) => e,
            }
        })?;
        if m.len() != 1 {
            return Err(self.err(
                here,
                format!(
                    "expected exactly one of `ball` or `obstacle`, got {} keys",
                    m.len()
                ),
            ));
        }
        if let Some(b) = m.get("ball") {
            let f = join(prefix, "ball");
            let b = self.object(b, &f, &["position", "radius", "window"])?;
            let position = self.array::<3>(b.get("position"), &join(&f, "position"))?;
            let radius = self.number(b.get("radius"), &join(&f, "radius"))?;
            if radius <= 0.0 {
                return Err(self.err(
                    &join(&f, "radius"),
                    format!("must be > 0 (metres), got {radius}"),
                ));
            }
            let window = match b.get("window") {
                None | Some(Value::Null) => None,
                w => {
                    let [t0, t1] = self.array::<2>(w, &join(&f, "window"))?;
                    if t0 < 0.0 || t1 < t0 {
                        return Err(self.err(
                            &join(&f, "window"),
                            format!(
                                "expected [t0, t1] with 0 <= t0 <= t1 (seconds), got [{t0}, {t1}]"
                            ),
                        ));
                    }
                    Some((t0, t1))
                }
            };
            return Ok(Target::Ball(Ball {
                position,
                radius,
                window,
            }));
        }
        let o = m.get("obstacle").expect("one key, not ball");
        let f = join(prefix, "obstacle");
        let o = self.object(o, &f, &["height", "floor", "footprint", "margin"])?;
        let height = self.number(o.get("height"), &join(&f, "height"))?;
        let floor = match o.get("floor") {
            None => DEFAULT_FLOOR,
            v => self.number(v, &join(&f, "floor"))?,
        };
        if floor >= height {
            return Err(self.err(
                &join(&f, "floor"),
                format!("must be below height {height}, got {floor}"),
            ));
        }
        let margin = match o.get("margin") {
            None => 0.0,
            v => self.number(v, &join(&f, "margin"))?,
        };
        if margin < 0.0 {
            return Err(self.err(
                &join(&f, "margin"),
                format!("must be >= 0 (metres), got {margin}"),
            ));
        }
        let ff = join(&f, "footprint");
        let Some(fp) = o.get("footprint") else {
            return Err(self.err(
                &ff,
                "missing (an object {\"min\": [x, y], \"max\": [x, y]} is required)",
            ));
        };
        let fp = self.object(fp, &ff, &["min", "max"])?;
        let footprint_min = self.array::<2>(fp.get("min"), &join(&ff, "min"))?;
        let footprint_max = self.array::<2>(fp.get("max"), &join(&ff, "max"))?;
        for a in 0..2 {
            if footprint_min[a] >= footprint_max[a] {
                return Err(self.err(
                    &ff,
                    format!("min {footprint_min:?} must be below max {footprint_max:?} in x and y"),
                ));
            }
        }
        Ok(Target::Obstacle(Obstacle {
            height,
            floor,
            footprint_min,
            footprint_max,
            margin,
        }))
    }
}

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

/// The last `"key":` before `text`'s end.
fn last_key(text: &str) -> Option<String> {
    let colon = text.rfind(':')?;
    let head = text[..colon].trim_end();
    let head = head.strip_suffix('"')?;
    let start = head.rfind('"')?;
    Some(head[start + 1..].to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_serialised_target_parses_back_to_itself() {
        let text = r#"[{"ball": {"position": [0.45, -0.3, -0.05], "radius": 0.02, "window": [0.2, 0.9]}},
            {"ball": {"position": [0.1, 0.2, 0.3], "radius": 0.01}},
            {"obstacle": {"height": -0.1, "floor": -1.2, "footprint": {"min": [0.25, -0.15], "max": [0.4, 0.05]}, "margin": 0.02}}]"#;
        let targets = parse_str(text, "t.json").unwrap();
        let back = serde_json::to_string(&targets).unwrap();
        assert_eq!(parse_str(&back, "back.json").unwrap(), targets);
        let objective = crate::engine::Objective::from(&targets[2]);
        assert_eq!(
            objective,
            crate::engine::Objective::Obstacle(crate::engine::ObstacleSpec {
                x: (0.25, 0.4),
                y: (-0.15, 0.05),
                top: -0.1,
                margin: 0.02,
            })
        );
    }
}
