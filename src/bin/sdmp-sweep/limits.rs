//! Size flags: counts written as integers or in `1e8` notation, and the stated maxima
//! every size flag is checked against before any work.

use sdmp::{Error, Result};

/// Parses a count: `65536`, `1_000_000` or `1e8` (an exact non-negative integer).
pub fn parse_count(text: &str) -> std::result::Result<usize, String> {
    let t = text.trim().replace('_', "");
    if let Ok(v) = t.parse::<usize>() {
        return Ok(v);
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < 1.8e19 => Ok(v as usize),
        Ok(v) if v.is_finite() && v >= 1.8e19 => Err(format!("`{text}` is too large")),
        _ => Err(format!(
            "`{text}` is not a whole number of at least 0 (e.g. 65536 or 1e8)"
        )),
    }
}

/// `Ok` when `lo <= v <= hi`, else an error naming `flag` and the range.
pub fn check_range(flag: &str, v: usize, lo: usize, hi: usize) -> Result<()> {
    if v < lo || v > hi {
        return Err(Error::invalid(
            flag,
            format!("must be in {lo}..={hi}, got {v}"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts() {
        assert_eq!(parse_count("65536"), Ok(65536));
        assert_eq!(parse_count("1e8"), Ok(100_000_000));
        assert_eq!(parse_count("1_000"), Ok(1000));
        assert!(parse_count("1.5").is_err());
        assert!(parse_count("-3").is_err());
        assert!(parse_count("1e300").is_err());
        assert!(parse_count("abc").is_err());
        assert!(check_range("--x", 0, 1, 5).is_err());
        assert!(check_range("--x", 3, 1, 5).is_ok());
    }
}
