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

/// Where a reader looks for a non-finite token at a syntax error: the characters it skips
/// after the error's byte, and the spellings it tries, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NonFiniteTokens {
    /// Skipped after the error's byte before a token is looked for.
    pub skip: &'static [char],
    /// The spellings tried, in order (one also counts when the text before the error
    /// ends with it).
    pub tokens: &'static [&'static str],
}

/// Model, map and demonstration files ([`syntax_error`]).
pub const VALUE_TOKENS: NonFiniteTokens = NonFiniteTokens {
    skip: &[' ', ':', ',', '['],
    tokens: &["NaN", "nan", "-NaN", "Infinity", "-Infinity", "inf", "-inf"],
};

/// Target files ([`crate::io::target`]): no `-NaN`, and only spaces and colons skipped.
pub const TARGET_TOKENS: NonFiniteTokens = NonFiniteTokens {
    skip: &[' ', ':'],
    tokens: &["NaN", "nan", "Infinity", "-Infinity", "inf", "-inf"],
};

/// The byte offset in `text` of serde_json's 1-based `line` and `column`, at most
/// `text.len()`:
///
/// ```text
/// offset = min(len(line 1) + ... + len(line L-1) + (C - 1), len(text))
/// ```
///
/// with each line's length counting its `\n`.
pub fn error_offset(text: &str, line: usize, column: usize) -> usize {
    let offset: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum::<usize>()
        + column.saturating_sub(1);
    offset.min(text.len())
}

/// A readable parse error for a serde_json syntax error in `text`: `field "key", line L`
/// with "not a finite number" for NaN / infinity tokens ([`VALUE_TOKENS`]), else
/// `line L, column C`.
pub fn syntax_error(path: &Path, text: &str, e: &serde_json::Error) -> Error {
    syntax_error_with(path, text, e, VALUE_TOKENS)
}

/// [`syntax_error`] with the reader's own token set `scan`.
pub fn syntax_error_with(
    path: &Path,
    text: &str,
    e: &serde_json::Error,
    scan: NonFiniteTokens,
) -> Error {
    let (line, col) = (e.line(), e.column());
    let offset = error_offset(text, line, col);
    let (before, rest) = match (text.get(..offset), text.get(offset..)) {
        (Some(b), Some(r)) => (b, r),
        _ => ("", ""),
    };
    let rest = rest.trim_start_matches(scan.skip);
    let token = scan
        .tokens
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
