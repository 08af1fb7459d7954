//! Hardening 2 (issue 25, items 2, 3 and 8): two outputs naming one file are refused
//! before any work; outputs that are not regular files (devices, FIFOs, links into
//! `/proc/self/fd`, symbolic links) are written through or through their link, never
//! replaced by a regular file; a write cut by the file-size limit leaves no temporary
//! file; `--quiet` hides progress, not errors; the same seed gives the same `result.json`
//! but for its timing fields.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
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

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// A quick sweep of the example ball.
const FAST: [&str; 8] = [
    "--target",
    "examples/ball.json",
    "--samples",
    "512",
    "--rounds",
    "0",
    "--backend",
    "cpu",
];

fn sweep(extra: &[&str]) -> Output {
    bin()
        .current_dir(root())
        .args(FAST)
        .args(extra)
        .output()
        .unwrap()
}

/// The names in `dir` (to see that no temporary file is left).
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn is_char_device(p: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_char_device())
}

fn is_fifo(p: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_fifo())
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// Twins of `/dev/null` (1, 3) and `/dev/full` (1, 7) in `dir`, made with `mknod` (the
/// real nodes are never touched). `None` when not root (skipped with a printed reason
/// outside CI; under `CI=true` the tests run as root and this fails).
fn device_twins(dir: &Path) -> Option<(PathBuf, PathBuf)> {
    if !is_root() {
        common::skip_or_fail("making device nodes (mknod) needs root");
        return None;
    }
    let null = dir.join("null");
    let full = dir.join("full");
    for (path, minor) in [(&null, "3"), (&full, "7")] {
        let s = Command::new("mknod")
            .args([p(path), "c", "1", minor])
            .status()
            .unwrap();
        assert!(s.success(), "mknod {}", path.display());
    }
    Some((null, full))
}

// ---- item 2: two outputs, one file ----

#[test]
fn two_outputs_naming_one_file_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let x = dir.path().join("x.json");
    let link = dir.path().join("link.json");
    std::os::unix::fs::symlink(&x, &link).unwrap();
    let xs = p(&x);
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--export", xs, "--out", xs], "--out and --export"),
        (
            vec!["--trajectory", xs, "--out", xs],
            "--out and --trajectory",
        ),
        (vec!["--export", xs, "--view", xs], "--export and --view"),
        (vec!["--export", "-", "--out", "-"], "standard output"),
        (
            vec!["--out", xs, "--export", p(&link)],
            "--out and --export",
        ),
        (vec!["--plot", "-", "--out", "-"], "glued together"),
    ];
    for (args, says) in cases {
        let t = Instant::now();
        let o = sweep(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o));
        assert!(
            t.elapsed() < Duration::from_secs(2),
            "{args:?}: {:?}",
            t.elapsed()
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(o.stdout.is_empty(), "{args:?}: {}", text(&o));
        assert!(!x.exists(), "{args:?} wrote {}", x.display());
    }
}

// ---- item 3: outputs that are not regular files ----

#[test]
fn a_symlink_output_keeps_the_link_and_replaces_its_target() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("real.json");
    let link = dir.path().join("r.json");
    std::fs::write(&real, "old").unwrap();
    std::os::unix::fs::symlink("real.json", &link).unwrap();
    let traj_real = dir.path().join("t-real.csv");
    let traj = dir.path().join("t.csv");
    std::os::unix::fs::symlink(&traj_real, &traj).unwrap();
    let o = sweep(&["--out", p(&link), "--trajectory", p(&traj)]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    for (l, r) in [(&link, &real), (&traj, &traj_real)] {
        assert!(
            std::fs::symlink_metadata(l).unwrap().is_symlink(),
            "{} was replaced",
            l.display()
        );
        assert!(r.is_file(), "{}", r.display());
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&real).unwrap()).unwrap();
    assert!(v["best"].is_object(), "{v}");
    assert!(std::fs::read_to_string(&traj_real)
        .unwrap()
        .starts_with("t,"));
    assert_eq!(
        names(dir.path()),
        ["r.json", "real.json", "t-real.csv", "t.csv"]
    );
}

#[test]
fn a_link_to_proc_self_fd_1_writes_to_standard_output() {
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("out.json");
    std::os::unix::fs::symlink("/proc/self/fd/1", &link).unwrap();
    let o = sweep(&["--out", p(&link), "--quiet"]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["best"].is_object(), "{v}");
    assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
    assert_eq!(names(dir.path()), ["out.json"]);
}

#[test]
fn a_fifo_with_a_reader_gets_the_result_and_stays_a_fifo() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("r.json");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let reader = {
        let f = fifo.clone();
        std::thread::spawn(move || std::fs::read(f).unwrap())
    };
    let o = sweep(&["--out", p(&fifo)]);
    let got = reader.join().unwrap();
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&got).unwrap();
    assert!(v["best"].is_object(), "{v}");
    assert!(is_fifo(&fifo), "the FIFO was replaced");
    assert_eq!(names(dir.path()), ["r.json"]);
}

#[test]
fn a_fifo_without_a_reader_is_an_error_not_a_hang() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("t.csv");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let mut child = bin()
        .current_dir(root())
        .args(FAST)
        .args(["--out", "-", "--trajectory", p(&fifo)])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("hung on a FIFO without a reader");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("t.csv") && err.contains("no reader"), "{err}");
    assert!(is_fifo(&fifo));
}

#[test]
fn devices_are_written_through_and_a_full_one_is_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    let Some((null, full)) = device_twins(dir.path()) else {
        return;
    };
    let o = sweep(&[
        "--out",
        p(&null),
        "--trajectory",
        p(&dir.path().join("t.csv")),
    ]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    assert!(is_char_device(&null), "the null twin was replaced");
    for flag in ["--out", "--trajectory", "--export", "--view"] {
        let mut args = vec![flag, p(&full)];
        if flag != "--out" {
            args.extend(["--out", "-"]);
        }
        let o = sweep(&args);
        assert_eq!(o.status.code(), Some(1), "{flag}: {}", text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(p(&full)) && err.contains("No space left"),
            "{flag}: {err}"
        );
        assert!(is_char_device(&full), "{flag}: the full twin was replaced");
    }
    // the other writers: learn, map, and the plot (a twin with the .svg the flag needs)
    let full_svg = dir.path().join("full.svg");
    let s = Command::new("mknod")
        .args([p(&full_svg), "c", "1", "7"])
        .status()
        .unwrap();
    assert!(s.success());
    let plot = [&FAST[..], &["--out", "-", "--plot", p(&full_svg)]].concat();
    let others: [&[&str]; 3] = [
        &[
            "learn",
            "--demos",
            "examples/demos/swing",
            "--out",
            p(&full),
        ],
        &["map", "--points", "2", "--samples", "64", "--out", p(&full)],
        &plot,
    ];
    for args in others {
        let o = bin().current_dir(root()).args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("No space left"), "{args:?}: {err}");
        assert!(
            is_char_device(&full) && is_char_device(&full_svg),
            "{args:?}"
        );
    }
    let mut want = vec!["full", "full.svg", "null", "t.csv"];
    want.sort();
    assert_eq!(names(dir.path()), want);
}

// ---- item 8: a write cut by the file-size limit; --quiet; the same seed ----

#[test]
fn a_write_cut_by_the_file_size_limit_leaves_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.json");
    std::fs::write(&out, "old").unwrap();
    let o = Command::new("prlimit")
        .arg("--fsize=4096")
        .arg(env!("CARGO_BIN_EXE_sdmp-sweep"))
        .args(FAST)
        .args(["--out", p(&out)])
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("r.json") && err.contains("too large"), "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "old");
    assert_eq!(names(dir.path()), ["r.json"]);
}

fn two_balls(dir: &Path) -> PathBuf {
    let t = dir.join("targets.json");
    std::fs::write(
        &t,
        r#"[{"ball": {"position": [0.40, -0.30, -0.20], "radius": 0.02}},
            {"ball": {"position": [0.42, -0.30, -0.20], "radius": 0.02}}]"#,
    )
    .unwrap();
    t
}

#[test]
fn quiet_hides_progress_but_not_a_failed_target() {
    let dir = tempfile::tempdir().unwrap();
    let t = two_balls(dir.path());
    let go = |plot: &str| {
        bin()
            .current_dir(root())
            .args(["--target", p(&t), "--quiet", "--search", "sweep"])
            .args(&FAST[2..])
            .args(["--out", p(&dir.path().join("r.json"))])
            .args(["--plot", p(&dir.path().join(plot))])
            .output()
            .unwrap()
    };
    let o = go("p.svg");
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    assert!(o.stderr.is_empty(), "{}", text(&o));
    // target 2's plot cannot be written: its path is a folder
    std::fs::create_dir(dir.path().join("q-2.svg")).unwrap();
    let o = go("q.svg");
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("FAILED") && err.contains("q-2.svg"), "{err}");
}

/// Removes the timing fields of a result (`seconds` at the top and in each stage).
fn without_timings(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.remove("seconds");
            m.values_mut().for_each(without_timings);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(without_timings),
        _ => {}
    }
}

/// Two runs with the same seed (the shared search, whose `backend.adapter` carried the
/// table's build time) give the same `result.json` once the timing fields (`seconds`,
/// `stages[].seconds`) are set aside; the text outside them is byte-identical.
#[test]
fn the_same_seed_gives_the_same_result_but_for_the_timings() {
    let dir = tempfile::tempdir().unwrap();
    let t = two_balls(dir.path());
    let run = |name: &str| {
        let out = dir.path().join(name);
        let o = bin()
            .current_dir(root())
            .args(["--target", p(&t), "--search", "shared"])
            .args(["--shared-samples", "512", "--backend", "cpu", "--quiet"])
            .args(["--out", p(&out)])
            .output()
            .unwrap();
        assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
        std::fs::read_to_string(out).unwrap()
    };
    let (a, b) = (run("a.json"), run("b.json"));
    let mut va: serde_json::Value = serde_json::from_str(&a).unwrap();
    let mut vb: serde_json::Value = serde_json::from_str(&b).unwrap();
    let adapter = va[0]["backend"]["adapter"].as_str().unwrap().to_string();
    assert!(adapter.contains("shared cover table"), "{adapter}");
    assert!(
        !adapter.contains(" s)"),
        "a timing in the adapter: {adapter}"
    );
    without_timings(&mut va);
    without_timings(&mut vb);
    assert_eq!(
        serde_json::to_string_pretty(&va).unwrap(),
        serde_json::to_string_pretty(&vb).unwrap()
    );
}
