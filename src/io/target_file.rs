//! What a target file holds, by kind: the discrete tasks' targets (`ball`, `obstacle`,
//! [`crate::io::target`]: for a discrete model) or step-over targets (`step_over`,
//! [`crate::io::target_step`]: for a rhythmic model). One object or a JSON array, as for
//! the discrete targets; an array holds one kind only:
//!
//! ```json
//! [{"step_over": {"height": 0.05, "x": [0.0, 0.1], "margin": 0.01}},
//!  {"step_over": {"height": 0.08, "x": [0.0, 0.1], "margin": 0.01}}]
//! ```
//!
//! A file without `step_over` reads exactly as [`crate::io::target::load_entries`] reads
//! it (the same entries, the same errors).

use std::path::Path;

use serde_json::Value;

use super::target::{parse_entries, Entry};
use super::target_step;
use crate::task::step_over::StepOver;
use crate::{Error, Result};

/// The targets of one file, of one kind.
#[derive(Debug, Clone, PartialEq)]
pub enum TargetFile {
    /// Ball and obstacle targets with their situation keys (a discrete model's).
    Discrete(Vec<Entry>),
    /// Step-over targets (a rhythmic model's).
    Step(Vec<StepOver>),
}

impl TargetFile {
    /// `"ball/obstacle"` or `"step_over"`.
    pub fn kind(&self) -> &'static str {
        match self {
            TargetFile::Discrete(_) => "ball/obstacle",
            TargetFile::Step(_) => "step_over",
        }
    }
}

/// Whether `v` is a step-over target object (it has the key `step_over`).
fn is_step(v: &Value) -> bool {
    matches!(v, Value::Object(m) if m.contains_key("step_over"))
}

/// Reads a target file of either kind.
pub fn load_any(path: impl AsRef<Path>) -> Result<TargetFile> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_any(&text, path)
}

/// Parses target JSON text of either kind; `path` labels errors.
pub fn parse_any(text: &str, path: impl AsRef<Path>) -> Result<TargetFile> {
    let path = path.as_ref();
    let body = crate::io::json::strip_bom(text);
    // Not JSON, or no step target: the discrete reader says what is wrong, as before.
    let Ok(value) = serde_json::from_str::<Value>(body) else {
        return parse_entries(text, path).map(TargetFile::Discrete);
    };
    let items: Vec<&Value> = match &value {
        Value::Array(a) => a.iter().collect(),
        v => vec![v],
    };
    let steps = items.iter().filter(|v| is_step(v)).count();
    if steps == 0 {
        return parse_entries(text, path).map(TargetFile::Discrete);
    }
    match &value {
        Value::Array(a) => {
            if steps < a.len() {
                let i = a.iter().position(|v| !is_step(v)).unwrap_or(0);
                return Err(Error::parse(
                    path,
                    Some(format!("field \"[{i}]\"")),
                    "a target file holds either step_over targets (for a rhythmic model) or \
                     ball/obstacle targets (for a discrete model), not both",
                ));
            }
            a.iter()
                .enumerate()
                .map(|(i, v)| target_step::target_at(v, path, &format!("[{i}]")))
                .collect::<Result<Vec<_>>>()
                .map(TargetFile::Step)
        }
        v => target_step::target(v, path).map(|s| TargetFile::Step(vec![s])),
    }
}
