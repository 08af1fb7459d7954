//! What every JSON reader shares: a UTF-8 byte-order mark is skipped (as the CSV reader
//! does), and a syntax error at a `NaN` / `Infinity` token names the key it follows.

use std::path::Path;

use crate::Error;

/// `text` without a leading UTF-8 byte-order mark (U+FEFF).
pub fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// The key of the last `"key":` before the end of `text`.
fn last_key(text: &str) -> Option<String> {
    let colon = text.rfind(':')?;
    let head = text[..colon].trim_end();
    let head = head.strip_suffix('"')?;
    let start = head.rfind('"')?;
    Some(head[start + 1..].to_string())
}

/// A readable parse error for a serde_json syntax error in `text`: `field "key", line L`
/// with "not a finite number" for NaN / infinity tokens, else `line L, column C`.
pub fn syntax_error(path: &Path, text: &str, e: &serde_json::Error) -> Error {
    let (line, col) = (e.line(), e.column());
    let offset: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum::<usize>()
        + col.saturating_sub(1);
    let offset = offset.min(text.len());
    let (before, rest) = match (text.get(..offset), text.get(offset..)) {
        (Some(b), Some(r)) => (b, r),
        _ => ("", ""),
    };
    let rest = rest.trim_start_matches([' ', ':', ',', '[']);
    let token = ["NaN", "nan", "-NaN", "Infinity", "-Infinity", "inf", "-inf"]
        .iter()
        .find(|t| rest.starts_with(**t) || before.ends_with(**t));
    if let (Some(t), Some(key)) = (token, last_key(before)) {
        return Error::parse(
            path,
            Some(format!("field \"{key}\", line {line}")),
            format!("`{t}` is not a finite number (JSON has no NaN or infinity)"),
        );
    }
    Error::parse(
        path,
        Some(format!("line {line}, column {col}")),
        format!("invalid JSON: {e}"),
    )
}
