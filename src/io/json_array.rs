//! A top-level JSON array read one element at a time, so a file of many records costs
//! one element's `serde_json::Value` at once, not a `Value` of the whole file.
//!
//! [`each_element`] walks `[e0, e1, ..., e(n-1)]` with serde's `SeqAccess`: element
//! `i` is parsed alone into a `Value`, handed to the callback and dropped before
//! element `i + 1` is read; trailing text after the closing `]` is an error as in
//! `serde_json::from_str`. The peak is then `O(text + largest element)` instead of
//! `O(text + ~10 x text)` for the whole-file `Value` (a `Value` object costs about ten
//! times its compact text: a map node, a key `String` and a boxed number per field).
//!
//! A syntax error anywhere is reported by [`whole_file_error`]: the error of parsing the
//! whole text the old way, so every reader's messages (line, column, the key before a
//! `NaN` token) stay exactly what they were.

use std::fmt;

use serde::de::{Deserializer, SeqAccess, Visitor};
use serde_json::Value;

/// Calls `each(i, element)` for every element of the top-level JSON array `text`, in
/// order, each parsed alone (see the module docs); returns the number of elements.
/// `text` must start (after whitespace) with `[`; a syntax error is returned as
/// serde_json's (report it through [`whole_file_error`] for the whole-file message).
pub fn each_element(
    text: &str,
    each: impl FnMut(usize, Value),
) -> std::result::Result<usize, serde_json::Error> {
    struct Elements<F>(F);
    impl<'de, F: FnMut(usize, Value)> Visitor<'de> for Elements<F> {
        type Value = usize;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("an array")
        }
        fn visit_seq<A: SeqAccess<'de>>(mut self, mut seq: A) -> Result<usize, A::Error> {
            let mut i = 0;
            while let Some(v) = seq.next_element::<Value>()? {
                (self.0)(i, v);
                i += 1;
            }
            Ok(i)
        }
    }
    let mut de = serde_json::Deserializer::from_str(text);
    let n = (&mut de).deserialize_seq(Elements(each))?;
    de.end()?;
    Ok(n)
}

/// Whether `text` holds a top-level array (its first non-whitespace character is `[`).
pub fn is_array(text: &str) -> bool {
    text.trim_start().starts_with('[')
}

/// The syntax error of `text` parsed whole into a `Value` (the message every reader gave
/// before [`each_element`]); `streamed` when the whole parse succeeds after all.
pub fn whole_file_error(text: &str, streamed: serde_json::Error) -> serde_json::Error {
    serde_json::from_str::<Value>(text)
        .err()
        .unwrap_or(streamed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elements_come_one_at_a_time_in_order() {
        let mut seen = Vec::new();
        let n = each_element(" [1, {\"a\": [2]}, \"x\"] ", |i, v| seen.push((i, v))).unwrap();
        assert_eq!(n, 3);
        assert_eq!(seen[1], (1, serde_json::json!({"a": [2]})));
        assert_eq!(seen[2], (2, serde_json::json!("x")));
        assert_eq!(each_element("[]", |_, _| panic!("no element")).unwrap(), 0);
    }

    #[test]
    fn syntax_errors_are_the_whole_parse_errors() {
        for bad in ["[1, 2", "[1, 2] x", "[1, NaN]", "[1,, 2]"] {
            let e = each_element(bad, |_, _| {}).unwrap_err();
            let whole = serde_json::from_str::<Value>(bad).unwrap_err();
            assert_eq!(
                whole_file_error(bad, e).to_string(),
                whole.to_string(),
                "{bad}"
            );
        }
    }
}
