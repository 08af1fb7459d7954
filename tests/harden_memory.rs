//! Hardening (issue 25, item 6): memory grows with the work, not with the answer.
//!
//! * A `.jsonl` run writes each record and drops it: its peak resident memory (`VmHWM`,
//!   read from `/proc/<pid>/status` while it runs) for 4N targets is within a stated
//!   bound of its peak for N, and every record is there and names its own target.
//! * A big target array is read one element at a time: its peak is a few times the
//!   file's size, not the ~36 times of a `Value` of the whole file plus the targets.
//! * `view` of many records draws the first `--max-targets` (200 by default), says on
//!   stderr how many it left out, and stays under a 4 GB address space.

#![cfg(target_os = "linux")]

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use crate::common;

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// `n` balls at rest spread through a box in front of the built-in arm (a fixed
/// low-discrepancy walk, so N and 4N files share their first N balls).
fn balls(n: usize) -> Vec<[f64; 3]> {
    (0..n)
        .map(|i| {
            let f = |a: f64| (i as f64 * a).fract();
            [
                0.30 + 0.15 * f(0.618_033_988_7),
                -0.40 + 0.15 * f(0.754_877_666_2),
                -0.25 + 0.15 * f(0.569_840_290_9),
            ]
        })
        .collect()
}

fn target_file(path: &Path, positions: &[[f64; 3]]) {
    let items: Vec<String> = positions
        .iter()
        .map(|p| {
            format!(
                r#"{{"ball": {{"position": [{}, {}, {}], "radius": 0.01}}}}"#,
                p[0], p[1], p[2]
            )
        })
        .collect();
    std::fs::write(path, format!("[{}]", items.join(",\n"))).unwrap();
}

/// Runs `sdmp-sweep args` in `dir` under a 4 GB address space (`ulimit -v 4000000`),
/// polling its `VmHWM` (peak resident set, kB) every 20 ms; returns the output and the
/// last peak read (the peak is monotone, so the last read before the exit is the run's
/// peak but for its last 20 ms, which only write the summary).
fn run_measured(args: &[&str], dir: &Path) -> (Output, u64) {
    let cmd = format!(
        "ulimit -v 4000000 && exec {} {}",
        env!("CARGO_BIN_EXE_sdmp-sweep"),
        args.join(" ")
    );
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(cmd)
        .current_dir(dir)
        .env("MALLOC_ARENA_MAX", "2")
        .env("RAYON_NUM_THREADS", "2")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    loop {
        if let Ok(s) = std::fs::read_to_string(&status) {
            // `sh` exec's the binary under the same pid; sh's own peak is far smaller.
            if let Some(kb) = s
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
            {
                peak = peak.max(kb);
            }
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    (child.wait_with_output().unwrap(), peak)
}

/// The flags of a cheap many-ball run: a 64-style shared table, no refine rounds, the
/// CPU engine, one line per target.
fn cheap_run<'a>(target: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "sweep",
        "--target",
        target,
        "--out",
        out,
        "--samples",
        "64",
        "--min-samples",
        "64",
        "--rounds",
        "0",
        "--backend",
        "cpu",
        "--search",
        "shared",
        "--quiet",
    ]
}

/// Every line of the `.jsonl` `out` is a whole record, one per target in order
/// (`target_index` 0..n), each naming the ball it was asked (compared with the input,
/// not with another output).
fn assert_complete(out: &Path, positions: &[[f64; 3]]) {
    let text = std::fs::read_to_string(out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), positions.len(), "{}", out.display());
    for (i, (l, p)) in lines.iter().zip(positions).enumerate() {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        assert_eq!(v["target_index"].as_u64(), Some(i as u64), "line {}", i + 1);
        assert!(v.get("error").is_none(), "line {}: {l}", i + 1);
        let got: Vec<f64> = v["target"]["ball"]["position"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(got, p.to_vec(), "line {}", i + 1);
        assert!(v["best"]["style"].is_array(), "line {}", i + 1);
    }
}

/// Growth bound for 3N more targets with a `.jsonl` output, in kB: 4 kB a target. What a
/// run still holds per target is its typed target (the entry with its situation keys and
/// field label, the sink's copy, an empty answer slot): under 1 kB; the rest of the
/// bound is allocator noise (`MALLOC_ARENA_MAX=2`). Before the records were dropped each
/// cost about 24 kB (issue 25: 276 MB for 10 000 targets), 72 MB here.
const GROWTH_KB_PER_TARGET: u64 = 4;

#[test]
fn a_jsonl_run_stays_flat_in_the_number_of_targets() {
    let dir = tempfile::tempdir().unwrap();
    let n = 1000;
    let all = balls(4 * n);
    let mut peaks = Vec::new();
    for (k, count) in [n, 4 * n].into_iter().enumerate() {
        let t = format!("t{k}.json");
        let out = format!("r{k}.jsonl");
        target_file(&dir.path().join(&t), &all[..count]);
        let (o, peak) = run_measured(&cheap_run(&t, &out), dir.path());
        // 0: every ball met, 2: some not met; never a failure or an abort
        assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
        assert_complete(&dir.path().join(&out), &all[..count]);
        assert!(peak > 0, "no VmHWM read");
        peaks.push(peak);
    }
    let growth = peaks[1].saturating_sub(peaks[0]);
    let bound = GROWTH_KB_PER_TARGET * 3 * n as u64;
    eprintln!(
        "peak RSS {} kB for {n} targets, {} kB for {} (growth {growth} kB, bound {bound} kB)",
        peaks[0],
        peaks[1],
        4 * n
    );
    assert!(
        growth < bound,
        "peak RSS grew by {growth} kB from {n} to {} targets (bound {bound} kB): {peaks:?}",
        4 * n
    );
}

/// A 200 000-ball array (about 20 MB) is read whole and every target validated before
/// `--samples 0` is refused: the peak is under 20 times the file. Measured: 354 MB for a
/// 21 MB file (17 times; the same by `wait4`'s `ru_maxrss` from a small parent). The
/// polled `VmHWM` can read less when the run exits right after its peak (187 MB once,
/// which had set a bound of 12x that the true peak breaks), never more: the bound is on
/// the true peak. The text itself, and about 1.7 kB a ball of typed entries
/// (the entry with its situation keys and field label, the run's label and copy of the
/// target, and the vectors' doubling) next to its ~100 bytes of text. A `Value` of the
/// whole file plus the targets cost about 36 times (issue 25: 3.6 GB for 100 MB).
#[test]
fn a_big_target_array_is_read_one_element_at_a_time() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("big.json");
    target_file(&file, &balls(200_000));
    let size_kb = std::fs::metadata(&file).unwrap().len() / 1024;
    let (o, peak) = run_measured(
        &["sweep", "--target", "big.json", "--samples", "0", "--quiet"],
        dir.path(),
    );
    // the targets read and valid; then the flag refused, naming it
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("samples"), "{}", text(&o));
    eprintln!("peak RSS {peak} kB reading a {size_kb} kB target file");
    assert!(
        peak < 20 * size_kb,
        "peak RSS {peak} kB reading a {size_kb} kB target file (bound 20x)"
    );
    // an invalid ball deep in the array is still named by its index, as before
    let bad = dir.path().join("bad.json");
    let mut text_of = std::fs::read_to_string(&file).unwrap();
    text_of = text_of.replacen(r#""radius": 0.01}}]"#, r#""radius": -1}}]"#, 1);
    std::fs::write(&bad, text_of).unwrap();
    let e = sdmp::io::target::load(&bad).unwrap_err().to_string();
    assert!(e.contains("[199999].ball.radius"), "{e}");
}

/// A `.jsonl` result of 2000 records (one real record's line repeated with its index):
/// the page draws the first 200 (the default cap), names the 1800 left out, and stays
/// under a 4 GB address space; `--max-targets` outside 1..=500 is refused.
#[test]
fn view_of_many_targets_draws_the_cap_and_names_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let t = "three.json";
    let positions = balls(3);
    target_file(&dir.path().join(t), &positions);
    let (o, _) = run_measured(&cheap_run(t, "r.jsonl"), dir.path());
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    let text_r = std::fs::read_to_string(dir.path().join("r.jsonl")).unwrap();
    let first: serde_json::Value = serde_json::from_str(text_r.lines().next().unwrap()).unwrap();
    let mut many = String::new();
    for i in 0..2000 {
        let mut v = first.clone();
        v["target_index"] = i.into();
        many += &(v.to_string() + "\n");
    }
    std::fs::write(dir.path().join("many.jsonl"), many).unwrap();
    let (o, peak) = run_measured(&["view", "many.jsonl", "--out", "page.html"], dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("drew the first 200 of 2000 records; left out 1800"),
        "{err}"
    );
    assert!(err.contains("200 target(s) drawn"), "{err}");
    let page = std::fs::read_to_string(dir.path().join("page.html")).unwrap();
    assert!(page.contains("target 200: "), "the 200th target is drawn");
    assert!(!page.contains("target 201: "), "no target past the cap");
    eprintln!(
        "view of 2000 records: peak RSS {peak} kB, page {} kB",
        page.len() / 1024
    );
    for bad in ["0", "501"] {
        let o = common::bin()
            .args([
                "view",
                "many.jsonl",
                "--out",
                "p.html",
                "--max-targets",
                bad,
            ])
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(text(&o).contains("--max-targets"), "{}", text(&o));
        assert!(text(&o).contains("1..=500"), "{}", text(&o));
    }
    let help = common::bin().args(["view", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout)
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    assert!(help.contains("1..=500; default 200"), "{help}");
}
