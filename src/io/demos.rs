//! Reading demonstrations: a folder of CSV files or one JSON file, validated on read.
//!
//! * **Folder**: every `*.csv` in it (file-name order; other files such as a
//!   `manifest.json` are ignored), one demonstration per file, named by the file stem.
//!   Header `t,q1,...,qD` or `t,<name>,...` (the first column is the time, named `t` or
//!   `time`); a file whose first row is all numbers has no header and its DoFs are
//!   named `q1..qD`. Every file must have the same DoF columns.
//! * **JSON file**: `{"dof_names": ["x", "y"], "demos": [{"name": "a", "t": [...],
//!   "positions": [[x0, y0], [x1, y1], ...]}, ...]}` (`dof_names` optional: `q1..qD`).
//!
//! Checks: at least 2 demonstrations, the same DoFs in each (distinct, non-empty names in
//! CSV and JSON alike), at least 10 samples, strictly increasing finite times, finite
//! values. A UTF-8 byte-order mark is accepted in both formats; text that is not UTF-8 is
//! refused with its line (CSV) or byte (JSON). Every error names the file and the
//! line, column or field.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::demo::{Demonstration, Demonstrations};
use crate::{Error, Result};

/// Loads demonstrations from a folder of CSV files or a JSON file.
pub fn load(path: impl AsRef<Path>) -> Result<Demonstrations> {
    let path = path.as_ref();
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        load_folder(path)
    } else if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    {
        load_json(path)
    } else {
        Err(Error::parse(
            path,
            None,
            "expected a folder of *.csv demonstrations or a .json file",
        ))
    }
}

/// Every `*.csv` of a folder, in file-name order.
pub fn load_folder(dir: &Path) -> Result<Demonstrations> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")))
        .collect();
    files.sort();
    if files.len() < 2 {
        return Err(Error::parse(
            dir,
            None,
            format!(
                "found {} *.csv file(s); at least 2 demonstrations are needed",
                files.len()
            ),
        ));
    }
    let mut names: Option<(Vec<String>, PathBuf)> = None;
    let mut demos = Vec::with_capacity(files.len());
    for file in &files {
        let (dof_names, demo) = load_csv(file)?;
        match &names {
            None => names = Some((dof_names, file.clone())),
            Some((first, first_file)) => {
                if *first != dof_names {
                    return Err(Error::parse(
                        file,
                        Some("line 1".into()),
                        format!(
                            "DoF columns {:?} differ from {:?} in {}",
                            dof_names,
                            first,
                            first_file.display()
                        ),
                    ));
                }
            }
        }
        demos.push(demo);
    }
    let (dof_names, _) = names.expect("at least 2 files");
    Demonstrations::new(dof_names, demos).map_err(|e| Error::parse(dir, None, e.to_string()))
}

/// One CSV demonstration: its DoF names and the validated demonstration.
pub fn load_csv(file: &Path) -> Result<(Vec<String>, Demonstration)> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_path(file)
        .map_err(|e| csv_err(file, e))?;
    let mut records = reader.records();
    let first = match records.next() {
        None => {
            return Err(Error::parse(
                file,
                None,
                "empty file; expected a header `t,q1,...` and samples",
            ))
        }
        Some(r) => r.map_err(|e| csv_err(file, e))?,
    };
    if first.len() < 2 {
        return Err(Error::parse(
            file,
            Some("line 1".into()),
            "expected at least 2 columns: t and one DoF",
        ));
    }
    let is_numeric = first.iter().all(|f| f.parse::<f64>().is_ok());
    let width = first.len();
    let dof_names: Vec<String> = if is_numeric {
        (1..width).map(|i| format!("q{i}")).collect()
    } else {
        let t = first.get(0).unwrap_or("");
        if !(t.eq_ignore_ascii_case("t") || t.eq_ignore_ascii_case("time")) {
            return Err(Error::parse(
                file,
                Some("line 1, column 1".into()),
                format!("first column must be the time `t`, found `{t}`"),
            ));
        }
        let names: Vec<String> = first.iter().skip(1).map(|s| s.to_string()).collect();
        for (i, n) in names.iter().enumerate() {
            if n.is_empty() {
                return Err(Error::parse(
                    file,
                    Some(format!("line 1, column {}", i + 2)),
                    "empty column name",
                ));
            }
            if names[..i].contains(n) {
                return Err(Error::parse(
                    file,
                    Some(format!("line 1, column {}", i + 2)),
                    format!("duplicate column `{n}`"),
                ));
            }
        }
        names
    };
    let d = width - 1;
    let mut times = Vec::new();
    let mut positions = Vec::new();
    let mut push = |rec: &csv::StringRecord, line: u64| -> Result<()> {
        if rec.len() != width {
            return Err(Error::parse(
                file,
                Some(format!("line {line}")),
                format!("expected {width} values, found {}", rec.len()),
            ));
        }
        for (col, field) in rec.iter().enumerate() {
            let v: f64 = field.parse().map_err(|_| {
                Error::parse(
                    file,
                    Some(format!("line {line}, column {}", col + 1)),
                    format!("`{field}` is not a number"),
                )
            })?;
            if !v.is_finite() {
                return Err(Error::parse(
                    file,
                    Some(format!("line {line}, column {}", col + 1)),
                    format!("`{field}` is not finite"),
                ));
            }
            if col == 0 {
                if let Some(prev) = times.last() {
                    if v <= *prev {
                        return Err(Error::parse(
                            file,
                            Some(format!("line {line}, column 1")),
                            format!("times must increase strictly: t = {v} after t = {prev}"),
                        ));
                    }
                }
                times.push(v);
            } else {
                positions.push(v);
            }
        }
        Ok(())
    };
    if is_numeric {
        push(&first, 1)?;
    }
    for rec in records {
        let rec = rec.map_err(|e| csv_err(file, e))?;
        let line = rec.position().map_or(0, |p| p.line());
        if rec.len() == 1 && rec.get(0) == Some("") {
            continue; // blank line
        }
        push(&rec, line)?;
    }
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let demo = Demonstration::new(name, d, times, positions)
        .map_err(|e| Error::parse(file, None, e.to_string()))?;
    Ok((dof_names, demo))
}

/// A readable CSV error (never a Rust debug dump): the line, and for text that is not
/// UTF-8 the column and a hint.
fn csv_err(file: &Path, e: csv::Error) -> Error {
    let loc = e.position().map(|p| format!("line {}", p.line()));
    if let csv::ErrorKind::Utf8 { pos, err } = e.kind() {
        let line = pos.as_ref().map_or(0, |p| p.line());
        return Error::parse(
            file,
            Some(format!("line {line}, column {}", err.field() + 1)),
            "not UTF-8 text (save the file as UTF-8)",
        );
    }
    let message = e.to_string();
    match e.into_kind() {
        csv::ErrorKind::Io(io) => Error::io(file, io),
        _ => Error::parse(file, loc, message),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonDemos {
    #[serde(default)]
    dof_names: Option<Vec<String>>,
    demos: Vec<JsonDemo>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonDemo {
    #[serde(default)]
    name: Option<String>,
    t: Vec<f64>,
    positions: Vec<Vec<f64>>,
}

/// One JSON file holding every demonstration.
pub fn load_json(file: &Path) -> Result<Demonstrations> {
    let bytes = std::fs::read(file).map_err(|e| Error::io(file, e))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        Error::parse(
            file,
            Some(format!("byte {}", e.utf8_error().valid_up_to())),
            "not UTF-8 text (save the file as UTF-8)",
        )
    })?;
    let text = crate::io::json::strip_bom(&text);
    let parsed: JsonDemos =
        serde_json::from_str(text).map_err(|e| crate::io::json::syntax_error(file, text, &e))?;
    if parsed.demos.len() < 2 {
        return Err(Error::parse(
            file,
            Some("field \"demos\"".into()),
            format!(
                "found {} demonstration(s); at least 2 are needed",
                parsed.demos.len()
            ),
        ));
    }
    let d = match (&parsed.dof_names, parsed.demos[0].positions.first()) {
        (Some(n), _) => n.len(),
        (None, Some(p)) => p.len(),
        (None, None) => 0,
    };
    if d == 0 {
        return Err(Error::parse(
            file,
            Some("field \"dof_names\"".into()),
            "no DoFs",
        ));
    }
    let dof_names = parsed
        .dof_names
        .clone()
        .unwrap_or_else(|| (1..=d).map(|i| format!("q{i}")).collect());
    for (i, n) in dof_names.iter().enumerate() {
        if n.is_empty() {
            return Err(Error::parse(
                file,
                Some(format!("field \"dof_names[{i}]\"")),
                "empty DoF name",
            ));
        }
        if dof_names[..i].contains(n) {
            return Err(Error::parse(
                file,
                Some(format!("field \"dof_names[{i}]\"")),
                format!("duplicate DoF name `{n}`"),
            ));
        }
    }
    let mut demos = Vec::new();
    for (k, jd) in parsed.demos.into_iter().enumerate() {
        let field = format!("demos[{k}]");
        if jd.positions.len() != jd.t.len() {
            return Err(Error::parse(
                file,
                Some(format!("field \"{field}.positions\"")),
                format!("{} rows but {} times", jd.positions.len(), jd.t.len()),
            ));
        }
        let mut flat = Vec::with_capacity(jd.t.len() * d);
        for (c, row) in jd.positions.iter().enumerate() {
            if row.len() != d {
                return Err(Error::parse(
                    file,
                    Some(format!("field \"{field}.positions[{c}]\"")),
                    format!("expected {d} values, found {}", row.len()),
                ));
            }
            flat.extend_from_slice(row);
        }
        let name = jd.name.unwrap_or_else(|| format!("demo_{}", k + 1));
        let demo = Demonstration::new(name, d, jd.t, flat)
            .map_err(|e| Error::parse(file, Some(format!("field \"{field}\"")), e.to_string()))?;
        demos.push(demo);
    }
    Demonstrations::new(dof_names, demos).map_err(|e| Error::parse(file, None, e.to_string()))
}
