//! Hardening 2 (issue 25, item 5): Ctrl-C inside one long target's search ends the run
//! with exit 130 within 1 s of the signal, and the result file is written, valid JSON,
//! and says the target was interrupted; the step-over sweep of a rhythmic model likewise.

use std::process::Stdio;
use std::time::{Duration, Instant};

use crate::common;
use common::{bin, root};

#[cfg(unix)]
#[test]
fn ctrl_c_inside_one_long_search_exits_130_within_a_second_with_the_result_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("result.json");
    // A fixed cover of 2^24 styles: tens of seconds on the CPU, so the signal lands
    // inside the cover stage of the one target.
    let mut child = bin()
        .current_dir(root())
        .args([
            "sweep",
            "--target",
            "examples/ball.json",
            "--samples",
            "16777216",
            "--min-samples",
            "16777216",
            "--rounds",
            "0",
            "--backend",
            "cpu",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (status, took, err) = interrupt_after(&mut child, Duration::from_millis(1500));
    assert_eq!(status.code(), Some(130), "stderr: {err}");
    assert!(took < Duration::from_secs(1), "exit {took:?} after Ctrl-C");
    let text = std::fs::read_to_string(&out).expect("the result file is written");
    let v: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    assert_eq!(v["interrupted"], serde_json::Value::Bool(true), "{text}");
    assert_eq!(v["target_index"], 0, "{text}");
    assert!(
        v["error"].as_str().unwrap().contains("interrupted"),
        "{text}"
    );
    assert!(err.contains("interrupted (Ctrl-C)"), "stderr: {err}");
}

/// The step-over sweep of a rhythmic model likewise: Ctrl-C inside the cover of 2^20
/// gaits (about a minute and a half here) exits 130 within 1 s with the record written.
#[cfg(unix)]
#[test]
fn ctrl_c_inside_a_step_over_search_exits_130_within_a_second_with_the_result_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("result.json");
    let model = crate::step_sweep::gait_model();
    let mut child = bin()
        .current_dir(root())
        .args(["--target", "examples/step.json"])
        .args(["--model", model.to_str().unwrap()])
        .args(["--arm", "examples/leg3.urdf"])
        .args(["--samples", "1048576", "--min-samples", "1048576"])
        .args(["--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (status, took, err) = interrupt_after(&mut child, Duration::from_millis(1500));
    assert_eq!(status.code(), Some(130), "stderr: {err}");
    assert!(took < Duration::from_secs(1), "exit {took:?} after Ctrl-C");
    let text = std::fs::read_to_string(&out).expect("the result file is written");
    let v: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    assert_eq!(v["interrupted"], serde_json::Value::Bool(true), "{text}");
    assert_eq!(v["task"], "step_over", "{text}");
    assert_eq!(v["target_index"], 0, "{text}");
    assert_eq!(v["target"]["height"], 0.06, "{text}");
    assert!(err.contains("interrupted (Ctrl-C)"), "stderr: {err}");
}

/// Sends Ctrl-C (SIGINT) to `child` after `delay` (asserting it still runs then) and waits
/// for its exit (at most 10 s): its status, the time from the signal, its stderr.
#[cfg(unix)]
fn interrupt_after(
    child: &mut std::process::Child,
    delay: Duration,
) -> (std::process::ExitStatus, Duration, String) {
    std::thread::sleep(delay);
    assert!(
        child.try_wait().unwrap().is_none(),
        "the search ended before the signal: the test no longer measures anything"
    );
    // SAFETY: kill(2) on the child's pid, no memory passed.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            panic!("still running 10 s after Ctrl-C");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let took = t0.elapsed();
    let mut err = String::new();
    use std::io::Read;
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    (status, took, err)
}
