//! Property tests of the flags added since the first hardening pass (issue 25): `map`'s
//! sizes and growth, the shared search's table, `--rate`, and output pairs. Whatever the
//! values, the binary never panics (101) or aborts (134), and two outputs naming one
//! file are exit 1 before any work. (`tests/fuzz.rs` fuzzes the map file reader.)

use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use proptest::prelude::*;

use crate::common;
use common::{bin, root};

/// The exit code, or `None` when it still ran after `limit` (a valid, long request:
/// killed, and fine).
fn run_bounded(args: &[String], dir: &Path, limit: Duration) -> Option<i32> {
    let mut child = bin()
        .current_dir(dir)
        .args(args)
        .env("RAYON_NUM_THREADS", "2")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(dir.join("stderr.txt")).unwrap())
        .spawn()
        .unwrap();
    let t = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            if matches!(s.code(), Some(101 | 134) | None) {
                eprintln!(
                    "{:?}: {}",
                    s,
                    std::fs::read_to_string(dir.join("stderr.txt")).unwrap_or_default()
                );
            }
            // a signal (SIGABRT on an allocation failure) is reported as 134
            return Some(s.code().unwrap_or(134));
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

const VALUES: &[&str] = &[
    "0",
    "1",
    "-1",
    "3",
    "1e3",
    "1048576",
    "1048577",
    "1e9",
    "4294967296",
    "18446744073709551616",
    "nan",
    "inf",
    "1e-300",
    "0.05",
    "",
    "abc",
    "1/2",
    "2/2",
    "0,0,0,1,1,1",
    "1,1,1,0,0,0",
];

const MAP_FLAGS: &[&str] = &[
    "--points",
    "--grow",
    "--grow-spacing",
    "--radius",
    "--samples",
    "--rounds",
    "--shard",
    "--box",
];

const SWEEP_FLAGS: &[&str] = &["--shared-samples", "--rate", "--samples", "--min-samples"];

/// Output names; the same index twice names one file.
const OUTPUTS: &[&str] = &["-", "a.json", "a.jsonl", "b.csv", "./a.json"];
const OUTPUT_FLAGS: &[&str] = &["--out", "--trajectory", "--export", "--view"];

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn map_flags_never_panic(picks in prop::collection::vec((0..MAP_FLAGS.len(), 0..VALUES.len()), 1..4)) {
        let dir = tempfile::tempdir().unwrap();
        let mut args: Vec<String> = vec!["map".into(), "--quiet".into(), "--out".into(), "m.json".into()];
        for (f, v) in picks {
            args.push(MAP_FLAGS[f].into());
            args.push(VALUES[v].into());
        }
        args.push("--demos".into());
        args.push(root().join("examples/demos/swing").to_string_lossy().into_owned());
        let code = run_bounded(&args, dir.path(), Duration::from_secs(4));
        prop_assert!(!matches!(code, Some(101 | 134)), "{args:?}: exit {code:?}");
    }

    #[test]
    fn sweep_sizes_and_output_pairs_never_panic(
        picks in prop::collection::vec((0..SWEEP_FLAGS.len(), 0..VALUES.len()), 0..3),
        outs in prop::collection::vec((0..OUTPUT_FLAGS.len(), 0..OUTPUTS.len()), 1..4),
    ) {
        let dir = tempfile::tempdir().unwrap();
        let target = root().join("examples/ball.json");
        let mut args: Vec<String> = vec![
            "--target".into(), target.to_string_lossy().into_owned(),
            "--backend".into(), "cpu".into(), "--quiet".into(),
        ];
        let mut seen: Vec<(&str, &str)> = Vec::new();
        for (f, o) in outs {
            let flag = OUTPUT_FLAGS[f];
            if seen.iter().any(|(g, _)| *g == flag) {
                continue;
            }
            seen.push((flag, OUTPUTS[o]));
            args.push(flag.into());
            args.push(OUTPUTS[o].into());
        }
        if picks.iter().any(|(f, _)| SWEEP_FLAGS[*f] == "--rate") && !seen.iter().any(|(g, _)| *g == "--export") {
            args.extend(["--export".into(), "e.json".into()]);
            seen.push(("--export", "e.json"));
        }
        for (f, v) in picks {
            args.push(SWEEP_FLAGS[f].into());
            args.push(VALUES[v].into());
        }
        let canon = |s: &str| s.trim_start_matches("./").to_string();
        let clash = seen.iter().enumerate().any(|(i, (_, a))| {
            seen[i + 1..].iter().any(|(_, b)| canon(a) == canon(b))
        });
        let t = Instant::now();
        let code = run_bounded(&args, dir.path(), Duration::from_secs(4));
        prop_assert!(!matches!(code, Some(101 | 134)), "{args:?}: exit {code:?}");
        if clash {
            prop_assert_eq!(code, Some(1), "{:?}", args);
            prop_assert!(t.elapsed() < Duration::from_secs(2), "{:?}: {:?}", args, t.elapsed());
        }
    }
}
