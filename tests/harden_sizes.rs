//! Hardening 2 (issue 25, item 1): every size flag has a stated cap, refused with exit 1
//! before any work, stated by `--help`; at each cap the memory stays under an address
//! space of 4 GB (`ulimit -v 4000000`: no abort on an allocation, exit 134).

use std::process::{Command, Output};
use std::time::{Duration, Instant};

use crate::common;
use common::{bin, root};

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Three balls (the issue's `--shared-samples` case).
const THREE: &str = r#"[{"ball": {"position": [0.40, -0.30, -0.20], "radius": 0.02}},
    {"ball": {"position": [0.41, -0.30, -0.20], "radius": 0.02}},
    {"ball": {"position": [0.42, -0.30, -0.20], "radius": 0.02}}]"#;

#[test]
fn size_flags_over_their_caps_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let three = dir.path().join("three.json");
    std::fs::write(&three, THREE).unwrap();
    let three = three.to_str().unwrap();
    let out = dir.path().join("out.json");
    let out = out.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["map", "--points", "1000000000"], "--points"),
        (&["map", "--points", "100000000"], "2^20"),
        (&["map", "--points", "1e8"], "2^20"),
        (&["map", "--points", "5000000000"], "2^20"),
        (
            &["map", "--points", "1048576", "--samples", "1000000"],
            "2^36",
        ),
        (&["map", "--samples", "16777217"], "--samples"),
        (&["map", "--rounds", "1000"], "--rounds"),
        (
            &["map", "--grow", "0.05", "--grow-spacing", "1e-6"],
            "lattice cells",
        ),
        (
            &[
                "--target",
                three,
                "--search",
                "shared",
                "--shared-samples",
                "16777216",
            ],
            "--shared-samples",
        ),
        (
            &["--target", three, "--export", "e.json", "--rate", "1e9"],
            "--rate",
        ),
    ];
    for (args, says) in cases {
        let t = Instant::now();
        let o = bin()
            .current_dir(dir.path())
            .args(*args)
            .args(["--out", out])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o));
        assert!(
            t.elapsed() < Duration::from_secs(2),
            "{args:?} took {:?}",
            t.elapsed()
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!std::path::Path::new(out).exists(), "{args:?}");
    }
}

#[test]
fn help_states_the_caps() {
    for (sub, wants) in [
        (
            &["map", "--help"][..],
            &["2^20 (1048576)", "2^36", "lattice cells"][..],
        ),
        (
            &["sweep", "--help"][..],
            &[
                "1..=2^24",
                "1..=2^20 (1048576)",
                "at most 1 GiB",
                "at most 100000",
            ][..],
        ),
    ] {
        let o = bin().args(sub).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        // clap wraps the help text: compare with the line breaks folded
        let help = String::from_utf8_lossy(&o.stdout)
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        for w in wants {
            assert!(help.contains(w), "{sub:?} lacks {w:?}");
        }
    }
}

/// Runs `args` under a 4 GB address space and a wall-clock `limit` (GNU `timeout`):
/// the exit code, 124 when it was still working at the limit.
fn bounded(args: &[&str], dir: &std::path::Path, limit: u32) -> Output {
    let cmd = format!(
        "ulimit -v 4000000 && exec timeout {limit} {} {}",
        env!("CARGO_BIN_EXE_sdmp-sweep"),
        args.join(" ")
    );
    Command::new("sh")
        .arg("-c")
        .arg(cmd)
        .current_dir(dir)
        .env("MALLOC_ARENA_MAX", "2")
        .env("RAYON_NUM_THREADS", "2")
        .output()
        .unwrap()
}

/// At each cap the run either works in bounded memory (still working when the test's
/// time is up: 124), finishes, or refuses with exit 1 naming the flag: never an abort on
/// an allocation (134) or a panic (101). The shared table at 2^20 styles is over its
/// 1 GiB bound for the built-in swing (about 300 samples a style), so it is refused,
/// naming `--shared-samples` and the most styles that fit.
#[test]
fn memory_stays_bounded_at_each_cap() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("three.json"), THREE).unwrap();
    let swing = root().join("examples/demos/swing");
    let swing = swing.to_str().unwrap();
    let cases: &[(&[&str], &[i32])] = &[
        (
            &[
                "map",
                "--demos",
                swing,
                "--points",
                "1048576",
                "--samples",
                "64",
            ],
            &[124],
        ),
        (
            &[
                "--target",
                "three.json",
                "--demos",
                swing,
                "--search",
                "shared",
                "--shared-samples",
                "1048576",
                "--samples",
                "16777216",
                "--backend",
                "cpu",
            ],
            &[1],
        ),
        (
            &[
                "--target",
                "three.json",
                "--demos",
                swing,
                "--search",
                "sweep",
                "--samples",
                "16777216",
                "--min-samples",
                "16777216",
                "--backend",
                "cpu",
            ],
            &[124],
        ),
    ];
    for (args, want) in cases {
        let o = bounded(args, dir.path(), 20);
        let code = o.status.code();
        assert!(
            code.is_some_and(|c| want.contains(&c)),
            "{args:?}: {}",
            text(&o)
        );
        if code == Some(1) {
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(
                err.contains("--shared-samples") && err.contains("at most"),
                "{err}"
            );
        }
    }
}
