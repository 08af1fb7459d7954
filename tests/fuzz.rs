//! Fuzzing every reader (demos CSV and JSON, model, target, URDF) with proptest: the
//! committed seed corpus in `tests/fuzz_corpus/<reader>/` is parsed as is, then mutated
//! (byte flips, cuts, splices, inserted tokens such as `NaN`, `1e308`, a BOM, invalid
//! UTF-8). A reader may refuse any input, but must never panic, and its error must be a
//! readable message (no Rust debug dump).
//!
//! Bounded: `SDMP_FUZZ_CASES` mutations per reader (default 64, about a second in all);
//! `.ci/run` sets 2000 under a 3-minute timeout.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, TestRunner};

fn corpus(reader: &str) -> Vec<Vec<u8>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz_corpus")
        .join(reader);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "empty corpus {}", dir.display());
    files.iter().map(|f| std::fs::read(f).unwrap()).collect()
}

fn cases() -> u32 {
    std::env::var("SDMP_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

const TOKENS: &[&[u8]] = &[
    b"NaN",
    b"1e308",
    b"-1e308",
    b"\xef\xbb\xbf",
    b"\xff\xfe",
    b",",
    b"\n",
    b"\"",
    b"{",
    b"}",
    b"[",
    b"]",
    b":",
    b"0",
    b"-",
    b"<",
    b">",
    b"/>",
    b"\"x\": 1,",
    b"inf",
    b"\r\n",
    b"",
];

/// One mutation of a seed.
#[derive(Debug, Clone)]
enum Edit {
    Flip(usize, u8),
    Cut(usize),
    Insert(usize, usize),
    Splice(usize, usize),
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let e = prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        any::<usize>().prop_map(Edit::Cut),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(i, t)| Edit::Insert(i, t)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Edit::Splice(a, b)),
    ];
    prop::collection::vec(e, 1..4)
}

fn apply(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for e in edits {
        let n = v.len().max(1);
        match *e {
            Edit::Flip(i, b) => {
                if !v.is_empty() {
                    let k = i % v.len();
                    v[k] = b;
                }
            }
            Edit::Cut(i) => v.truncate(i % n),
            Edit::Insert(i, t) => {
                let k = i % (v.len() + 1);
                v.splice(k..k, TOKENS[t].iter().copied());
            }
            Edit::Splice(a, b) => {
                let (a, b) = (a % n, b % n);
                let (a, b) = (a.min(b), a.max(b));
                if b <= v.len() {
                    v.drain(a..b);
                }
            }
        }
    }
    v
}

fn readable(e: &sdmp::Error) {
    let s = e.to_string();
    assert!(!s.is_empty());
    for dump in ["Utf8Error {", "ErrorKind::", "Error {", "Some(", "kind: "] {
        assert!(!s.contains(dump), "debug dump in error: {s}");
    }
}

/// Runs `read` on every seed of `reader`, then on `cases()` mutations of them.
fn fuzz(reader: &str, ext: &str, read: impl Fn(&Path, &[u8]) -> sdmp::Result<()>) {
    let seeds = corpus(reader);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join(format!("input.{ext}"));
    let check = |bytes: &[u8]| {
        std::fs::write(&file, bytes).unwrap();
        if let Err(e) = read(&file, bytes) {
            readable(&e);
        }
    };
    for s in &seeds {
        check(s);
    }
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..Config::default()
    });
    runner
        .run(&(0..seeds.len(), edits()), |(k, ed)| {
            check(&apply(&seeds[k], &ed));
            Ok(())
        })
        .unwrap();
}

#[test]
fn fuzz_demos_csv() {
    fuzz("csv", "csv", |p, _| {
        sdmp::io::demos::load_csv(p).map(|_| ())
    });
}

#[test]
fn fuzz_demos_json() {
    fuzz("demos_json", "json", |p, _| {
        sdmp::io::demos::load_json(p).map(|_| ())
    });
}

#[test]
fn fuzz_model() {
    fuzz("model", "json", |p, _| {
        sdmp::model::Model::load(p).map(|_| ())
    });
}

#[test]
fn fuzz_target() {
    fuzz("target", "json", |p, _| {
        sdmp::io::target::load(p).map(|_| ())
    });
}

#[test]
fn fuzz_map() {
    fuzz("map", "json", |p, _| {
        sdmp::map::StyleMap::load(p).map(|_| ())
    });
}

#[test]
fn fuzz_urdf() {
    fuzz("urdf", "urdf", |_, bytes| {
        let text = String::from_utf8_lossy(bytes);
        sdmp::arm::Arm::from_urdf_str(&text, None, None).map(|_| ())
    });
}

/// The corpus's `bad_*` target seeds (issue 22's moving balls) are refused with the field
/// and the reason; every other target seed parses.
#[test]
fn target_seeds_parse_or_say_why() {
    let expected: &[(&str, &str, &str)] = &[
        (
            "bad_both.json",
            "ball.trajectory",
            "either `position` (a ball at rest) or `trajectory`",
        ),
        ("bad_nan_velocity.json", "velocity", "not a finite number"),
        (
            "bad_racket_zero.json",
            "ball.racket_normal",
            "must be nonzero",
        ),
        (
            "bad_range_tau.json",
            "[1].tau",
            "not allowed with a duration range",
        ),
        (
            "bad_three_samples.json",
            "ball.trajectory.samples",
            "needs at least 4 samples",
        ),
        (
            "bad_time_order.json",
            "ball.trajectory.samples",
            "sample times must increase: sample 2",
        ),
    ];
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_corpus/target");
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let got = sdmp::io::target::load_entries(&path);
        if !name.starts_with("bad_") {
            // the other seeds: valid ones, and nan.json / unknown.json (older bad seeds)
            if let Err(e) = got {
                readable(&e);
            }
            continue;
        }
        let (_, field, why) = expected
            .iter()
            .find(|(f, _, _)| *f == name)
            .unwrap_or_else(|| panic!("no expected message for {name}"));
        let e = got.expect_err(&name).to_string();
        assert!(
            e.contains(&name) && e.contains(&format!("field \"{field}\"")) && e.contains(why),
            "{name}: {e}"
        );
    }
    for good in ["ball.json", "many.json", "moving.json", "obstacle.json"] {
        sdmp::io::target::load_entries(dir.join(good)).unwrap();
    }
}
