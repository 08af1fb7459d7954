//! Hardening 2 (issue 25, item 4): `.jsonl` streams. `--resume` repairs a torn last line
//! (cut off, or finished when it is a whole record without its newline) instead of
//! gluing the next record onto it; `view` of a torn `.jsonl` draws the whole records and
//! says what it skipped; a second run streaming into the same `.jsonl` is refused while
//! the first holds its lock. Every line of every stream stays valid JSON.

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

const FAST: [&str; 6] = ["--samples", "512", "--rounds", "0", "--backend", "cpu"];

fn three_targets(dir: &Path) -> PathBuf {
    let t = dir.join("targets.json");
    std::fs::write(
        &t,
        r#"[{"ball": {"position": [0.40, -0.30, -0.20], "radius": 0.02}},
            {"ball": {"position": [0.41, -0.30, -0.20], "radius": 0.02}},
            {"ball": {"position": [0.42, -0.30, -0.20], "radius": 0.02}}]"#,
    )
    .unwrap();
    t
}

/// Every line of `path` parses as a JSON object; their `target_index`es.
fn valid_lines(path: &Path) -> Vec<u64> {
    let s = std::fs::read_to_string(path).unwrap();
    assert!(s.ends_with('\n'), "no final newline: {s}");
    s.lines()
        .map(|l| {
            let v: serde_json::Value =
                serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}"));
            v["target_index"].as_u64().unwrap()
        })
        .collect()
}

fn sweep(t: &Path, out: &Path, extra: &[&str]) -> Output {
    bin()
        .current_dir(root())
        .args(["--target", p(t), "--out", p(out)])
        .args(FAST)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn resume_repairs_a_torn_last_line() {
    let dir = tempfile::tempdir().unwrap();
    let t = three_targets(dir.path());
    let out = dir.path().join("r.jsonl");
    let o = sweep(&t, &out, &[]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    assert_eq!(valid_lines(&out), [0, 1, 2]);
    let full = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = full.lines().collect();
    // a kill in the middle of record 3: half of it, no newline
    let torn = format!(
        "{}\n{}\n{}",
        lines[0],
        lines[1],
        &lines[2][..lines[2].len() / 2]
    );
    std::fs::write(&out, torn).unwrap();
    let o = sweep(&t, &out, &["--resume"]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("dropped the torn last line"));
    assert_eq!(valid_lines(&out), [0, 1, 2]);
    // a kill between record 3 and its newline: the record is whole, finished, not rerun
    std::fs::write(&out, full.trim_end()).unwrap();
    let o = sweep(&t, &out, &["--resume"]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("finished it"));
    assert_eq!(valid_lines(&out), [0, 1, 2]);
}

#[test]
fn view_of_a_torn_jsonl_draws_the_whole_records_and_says_what_it_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let t = three_targets(dir.path());
    let out = dir.path().join("r.jsonl");
    let o = sweep(&t, &out, &[]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    let full = std::fs::read_to_string(&out).unwrap();
    std::fs::write(&out, &full[..full.len() - 40]).unwrap();
    let page = dir.path().join("page.html");
    let o = bin()
        .current_dir(root())
        .args(["view", p(&out), "--out", p(&page)])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("skipped 1 line") && err.contains("line 3"),
        "{err}"
    );
    assert!(err.contains("2 target(s) drawn"), "{err}");
    assert!(std::fs::metadata(&page).unwrap().len() > 1000);
}

/// A long run (200 balls, the per-target sweep) streams into `r.jsonl`; a second run
/// naming the same file is refused at once while the first holds the lock, and the
/// first's lines stay whole.
#[test]
fn a_second_run_into_the_same_jsonl_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("t.json");
    let many: Vec<String> = (0..200)
        .map(|i| {
            format!(
                r#"{{"ball": {{"position": [0.40, {:.4}, -0.20], "radius": 0.02}}}}"#,
                -0.30 + 0.0002 * i as f64
            )
        })
        .collect();
    std::fs::write(&t, format!("[{}]", many.join(","))).unwrap();
    let out = dir.path().join("r.jsonl");
    let mut first = bin()
        .current_dir(root())
        .args(["--target", p(&t), "--out", p(&out), "--search", "sweep"])
        .args([
            "--samples",
            "16384",
            "--rounds",
            "1",
            "--backend",
            "cpu",
            "--quiet",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // wait for its first line (the lock is taken before any work)
    let t0 = Instant::now();
    while std::fs::read_to_string(&out).map_or(true, |s| s.is_empty()) {
        assert!(t0.elapsed() < Duration::from_secs(60), "no line after 60 s");
        std::thread::sleep(Duration::from_millis(50));
    }
    let started = Instant::now();
    let o = sweep(&t, &out, &[]);
    let second_took = started.elapsed();
    let _ = Command::new("kill")
        .args(["-INT", &first.id().to_string()])
        .status();
    let status = first.wait().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("another run is streaming into"), "{err}");
    assert!(second_took < Duration::from_secs(2), "{second_took:?}");
    assert_eq!(status.code(), Some(130), "{status:?}");
    let idx = valid_lines(&out);
    assert!(!idx.is_empty() && idx.len() < 200, "{idx:?}");
    assert!(
        idx.iter().enumerate().all(|(i, &k)| k == i as u64),
        "{idx:?}"
    );
}

/// A `.jsonl` `--out` that is a FIFO is streamed into in place (a reader gets every
/// line, the FIFO stays); without a reader it is exit 1 at once, not a hang.
#[test]
fn a_jsonl_fifo_is_streamed_into_and_one_without_a_reader_is_refused() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let t = three_targets(dir.path());
    let fifo = dir.path().join("r.jsonl");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let t0 = Instant::now();
    let o = sweep(&t, &fifo, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no reader"));
    let reader = {
        let f = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(f).unwrap())
    };
    // the reader is waiting in its open before the run looks for it (at once)
    std::thread::sleep(Duration::from_millis(300));
    let o = sweep(&t, &fifo, &[]);
    let got = reader.join().unwrap();
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    let idx: Vec<u64> = got
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["target_index"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert_eq!(idx, [0, 1, 2]);
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
}
