//! The entries of a target file: each target with its own situation keys ([`Entry`]),
//! and the top-level parse ([`load_entries`], [`parse_entries`]) with its JSON syntax
//! errors. Re-exported from [`crate::io::target`], whose docs describe the format.
//!
//! An array is read one element at a time ([`crate::io::json_array`]): each element's
//! `Value` is validated into its [`Entry`] and dropped, so a file of `n` targets holds
//! its text and `n` small typed entries (a ball at rest with no situation keys: the
//! `Entry` itself plus its `"[i]."` field label), never a `Value` of the whole file.

use std::path::Path;

use serde_json::Value;

use super::json_array;
use super::target::{join, kind, Ctx};
use crate::task::{SituationSpec, Target};
use crate::{Error, Result};

/// One target of a file with its own situation keys (empty when the file gives none).
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The target.
    pub target: Target,
    /// Its `start`, `goal`, `duration` (a number, or `[min, max]`: `duration_range`) and
    /// `tau` keys.
    pub situation: SituationSpec,
    /// The field prefix of this target in error messages: `""` for a single object,
    /// `"[i]."` for the i-th (0-based) of an array.
    pub field: String,
}

/// Loads a target file with every target's situation keys.
pub fn load_entries(path: impl AsRef<Path>) -> Result<Vec<Entry>> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_entries(&text, path)
}

/// Parses target JSON text with every target's situation keys; `path` labels errors.
pub fn parse_entries(text: &str, path: impl AsRef<Path>) -> Result<Vec<Entry>> {
    let p = Ctx {
        path: path.as_ref().to_path_buf(),
    };
    let text = crate::io::json::strip_bom(text);
    if json_array::is_array(text) {
        return p.entries_of_array(text);
    }
    let value: Value = serde_json::from_str(text).map_err(|e| p.syntax(text, &e))?;
    match value {
        v @ Value::Object(_) => Ok(vec![p.entry(&v, "")?]),
        _ => Err(p.err(
            "(top level)",
            "expected a target object such as {\"ball\": {...}} or an array of them",
        )),
    }
}

impl Ctx {
    /// A top-level array, one element at a time ([`json_array::each_element`]): each
    /// validated into an [`Entry`] as it is read and its `Value` dropped. As with the
    /// whole-file parse, a syntax error anywhere wins over the first invalid target.
    fn entries_of_array(&self, text: &str) -> Result<Vec<Entry>> {
        let mut entries = Vec::new();
        let mut invalid = None;
        json_array::each_element(text, |i, v| {
            if invalid.is_none() {
                match self.entry(&v, &format!("[{i}]")) {
                    Ok(e) => entries.push(e),
                    Err(e) => invalid = Some(e),
                }
            }
        })
        .map_err(|e| self.syntax(text, &json_array::whole_file_error(text, e)))?;
        if let Some(e) = invalid {
            return Err(e);
        }
        if entries.is_empty() {
            return Err(self.err("(top level)", "the array holds no target"));
        }
        entries.shrink_to_fit();
        Ok(entries)
    }

    fn syntax(&self, text: &str, e: &serde_json::Error) -> Error {
        crate::io::json::syntax_error_with(&self.path, text, e, crate::io::json::TARGET_TOKENS)
    }

    fn entry(&self, v: &Value, prefix: &str) -> Result<Entry> {
        let target = self.target(v, prefix)?;
        let field = if prefix.is_empty() {
            String::new()
        } else {
            format!("{prefix}.")
        };
        let mut situation = SituationSpec::default();
        if let Value::Object(m) = v {
            for key in ["start", "start_velocity", "goal"] {
                let f = join(prefix, key);
                let value = match m.get(key) {
                    None | Some(Value::Null) => continue,
                    Some(Value::Array(a)) => {
                        if a.is_empty() {
                            return Err(self.err(&f, "expected one number per DoF, got none"));
                        }
                        a.iter()
                            .enumerate()
                            .map(|(i, x)| self.number(Some(x), &format!("{f}[{i}]")))
                            .collect::<Result<Vec<f64>>>()?
                    }
                    Some(other) => {
                        return Err(self.err(
                            &f,
                            format!(
                                "expected an array of numbers (one per DoF, rad or rad/s), got {}",
                                kind(other)
                            ),
                        ))
                    }
                };
                match key {
                    "start" => situation.start = Some(value),
                    "start_velocity" => situation.start_velocity = Some(value),
                    _ => situation.goal = Some(value),
                }
            }
            let f = join(prefix, "duration");
            match m.get("duration") {
                None | Some(Value::Null) => {}
                Some(d @ Value::Array(_)) => {
                    let [min, max] = self.array::<2>(Some(d), &f)?;
                    if !(min > 0.0 && min <= max) {
                        return Err(self.err(
                            &f,
                            format!(
                                "expected a range [min, max] with 0 < min <= max (seconds), got [{min}, {max}]"
                            ),
                        ));
                    }
                    situation.duration_range = Some((min, max));
                }
                Some(d @ Value::Number(_)) => {
                    let t = self.number(Some(d), &f)?;
                    if t <= 0.0 {
                        return Err(self.err(&f, format!("must be > 0 (seconds), got {t}")));
                    }
                    situation.duration = Some(t);
                }
                Some(other) => {
                    return Err(self.err(
                        &f,
                        format!(
                            "expected a number (seconds) or a range [min, max], got {}",
                            kind(other)
                        ),
                    ))
                }
            }
            match m.get("tau") {
                None | Some(Value::Null) => {}
                v => {
                    let f = join(prefix, "tau");
                    if situation.duration_range.is_some() {
                        return Err(self.err(
                            &f,
                            "not allowed with a duration range: the search chooses the duration \
                             in `duration` [min, max] and tau follows it",
                        ));
                    }
                    let tau = self.number(v, &f)?;
                    if tau <= 0.0 {
                        return Err(self.err(&f, format!("must be > 0 (seconds), got {tau}")));
                    }
                    situation.tau = Some(tau);
                }
            }
        }
        Ok(Entry {
            target,
            situation,
            field,
        })
    }
}
