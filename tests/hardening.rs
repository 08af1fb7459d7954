//! Hardening (issues 10.1 and 11): the default backend never picks a software adapter;
//! no panic (exit 101) on any input; bounded memory; outputs never half-written and never
//! clobbering inputs; many targets keeping their progress; honest verdicts; consistent
//! parsing. Every case here failed before its fix.

use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use crate::common;
use common::{bin, root};

fn run(args: &[&str]) -> Output {
    bin().current_dir(root()).args(args).output().unwrap()
}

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

// ---- issue 10.1: auto never picks a software adapter ----

#[test]
fn auto_treats_software_adapters_as_no_gpu() {
    use sdmp::engine::gpu::device::pick_hardware;
    use wgpu::DeviceType::*;
    let sw = [("llvmpipe (LLVM 15)".to_string(), Cpu)];
    let why = pick_hardware(&sw).unwrap_err();
    assert!(why.contains("only software adapters (llvmpipe"), "{why}");
    assert!(pick_hardware(&[]).is_err());
    let mixed = [
        ("llvmpipe".to_string(), Cpu),
        ("iGPU".to_string(), IntegratedGpu),
        ("dGPU".to_string(), DiscreteGpu),
    ];
    assert_eq!(pick_hardware(&mixed), Ok(2));
}

#[test]
fn auto_sweep_names_its_choice_and_keeps_mesa_quiet() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.json");
    let o = bin()
        .current_dir(root())
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("WGPU_ADAPTER_NAME")
        .args([
            "--target",
            "examples/ball.json",
            "--samples",
            "512",
            "--rounds",
            "0",
        ])
        .args(["--out", p(&out)])
        .output()
        .unwrap();
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let choice = v["backend"]["choice"].as_str().unwrap();
    assert!(choice.starts_with("backend auto: "), "{choice}");
    if sdmp::engine::gpu::device::hardware_probe().is_err() {
        assert_eq!(v["backend"]["backend"], "cpu", "{v}");
        assert!(choice.contains("because"), "{choice}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("XDG_RUNTIME_DIR"), "{err}");
    }
}

// ---- issue 11.1: no panics ----

#[test]
fn bench_with_a_7_dof_model_refuses_or_benches_without_the_arm() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m7.json");
    let o = run(&[
        "learn",
        "--demos",
        "examples/demos/strikes",
        "--kernels",
        "10",
        "--out",
        p(&m),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let small = [
        "--rollouts",
        "64",
        "--steps",
        "10",
        "--repeat",
        "1",
        "--backend",
        "cpu",
    ];
    let o = bin()
        .current_dir(root())
        .args(["bench", "--model", p(&m)])
        .args(small)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("joint workload only"));
    let o = bin()
        .current_dir(root())
        .args(["bench", "--model", p(&m), "--workload", "ball"])
        .args(small)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("7 DoFs"),
        "{}",
        text(&o)
    );
}

#[test]
fn learn_kernels_are_bounded_by_the_data() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.json");
    for k in ["100000", "999"] {
        let o = run(&[
            "learn",
            "--demos",
            "examples/demos/swing",
            "--kernels",
            k,
            "--out",
            p(&m),
        ]);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("--kernels"),
            "{}",
            text(&o)
        );
    }
}

// ---- issue 11.2: bounded memory, caps ----

#[test]
fn size_flags_are_capped_and_refused_at_once() {
    let cases: &[&[&str]] = &[
        &["--target", "examples/ball.json", "--samples", "16777217"],
        &["--target", "examples/ball.json", "--samples", "4294967295"],
        &["--target", "examples/ball.json", "--rounds", "1000000"],
        &["--target", "examples/ball.json", "--top", "100000"],
        &["bench", "--chunk", "0"],
        &["bench", "--rollouts", "1e13"],
        &["bench", "--steps", "1e9"],
        &["bench", "--repeat", "1000000"],
        &[
            "learn",
            "--demos",
            "examples/demos/swing",
            "--kernels",
            "100000",
            "--out",
            "-",
        ],
    ];
    for args in cases {
        let t = Instant::now();
        let o = run(args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o));
        assert!(
            t.elapsed() < Duration::from_secs(2),
            "{args:?} took {:?}",
            t.elapsed()
        );
    }
}

/// `bench` streams styles and scores in blocks: 2e7 rollouts (whose styles and scores
/// alone took 560 MB at once before) run under an 800 MB address-space limit. The model
/// is a file, not learned: faer's matrix product reserves 2 x L3 of address space per
/// thread (about 1 GB on this host), which no address-space limit this small allows.
#[test]
fn bench_streams_in_bounded_memory() {
    let cmd = format!(
        "ulimit -v 800000 && exec {} bench --model tests/fuzz_corpus/model/swing5.json --rollouts 2e7 --steps 2 --repeat 1 --backend cpu --workload joint",
        env!("CARGO_BIN_EXE_sdmp-sweep")
    );
    let o = Command::new("sh")
        .arg("-c")
        .arg(cmd)
        .current_dir(root())
        .env("MALLOC_ARENA_MAX", "2")
        .env("RAYON_NUM_THREADS", "2")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

// ---- issue 11.3: outputs ----

#[test]
fn an_output_equal_to_an_input_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("ball.json");
    std::fs::copy(root().join("examples/ball.json"), &t).unwrap();
    let before = std::fs::read(&t).unwrap();
    let o = run(&["--target", p(&t), "--out", p(&t)]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert_eq!(std::fs::read(&t).unwrap(), before);
    let m = dir.path().join("m.json");
    std::fs::copy(root().join("tests/fuzz_corpus/model/swing5.json"), &m).unwrap();
    let o = run(&[
        "--target",
        "examples/ball.json",
        "--model",
        p(&m),
        "--out",
        p(&m),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let o = run(&["rollout", "--model", p(&m), "--demo", "1", "--out", p(&m)]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(sdmp::model::Model::load(&m).is_ok());
}

#[test]
fn a_missing_output_folder_fails_fast() {
    for args in [
        &[
            "--target",
            "examples/ball.json",
            "--out",
            "/nonexistent-sdmp/r.json",
        ][..],
        &[
            "--target",
            "examples/ball.json",
            "--plot",
            "/nonexistent-sdmp/p.svg",
        ][..],
        &[
            "learn",
            "--demos",
            "examples/demos/swing",
            "--out",
            "/nonexistent-sdmp/m.json",
        ][..],
    ] {
        let t = Instant::now();
        let o = run(args);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(
            t.elapsed() < Duration::from_millis(500),
            "{args:?}: {:?}",
            t.elapsed()
        );
        assert!(String::from_utf8_lossy(&o.stderr).contains("does not exist"));
    }
}

#[test]
fn dash_means_stdout_for_every_output() {
    let dir = tempfile::tempdir().unwrap();
    let m = root().join("tests/fuzz_corpus/model/swing5.json");
    let o = bin()
        .current_dir(dir.path())
        .args(["rollout", "--model", p(&m), "--demo", "1", "--out", "-"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("t,"));
    assert!(!dir.path().join("-").exists());
    let o = bin()
        .current_dir(dir.path())
        .args([
            "learn",
            "--demos",
            p(&root().join("examples/demos/swing")),
            "--kernels",
            "5",
            "--out",
            "-",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["format_version"], 1);
    assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());
}

#[test]
fn writes_leave_no_temporary_files_and_replace_atomically() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.json");
    std::fs::write(&out, "old").unwrap();
    let o = run(&[
        "--target",
        "examples/ball.json",
        "--samples",
        "512",
        "--rounds",
        "0",
        "--backend",
        "cpu",
        "--out",
        p(&out),
    ]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    let _: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

// ---- issue 11.4: many targets ----

fn three_targets(dir: &Path) -> std::path::PathBuf {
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

const FAST: [&str; 6] = ["--samples", "512", "--rounds", "0", "--backend", "cpu"];

#[test]
fn a_failed_target_keeps_the_others_and_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let t = three_targets(dir.path());
    let out = dir.path().join("r.json");
    // target 2's plot cannot be written: its path is a folder
    std::fs::create_dir(dir.path().join("p-2.svg")).unwrap();
    let o = bin()
        .current_dir(root())
        .args([
            "--target",
            p(&t),
            "--out",
            p(&out),
            "--plot",
            p(&dir.path().join("p.svg")),
        ])
        .args(FAST)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let a = v.as_array().unwrap();
    assert_eq!(a.len(), 3);
    assert_eq!(a[1]["met"], false);
    assert!(
        a[1]["error"].as_str().unwrap().contains("p-2.svg"),
        "{}",
        a[1]["error"]
    );
    assert!(a[0].get("error").is_none() && a[2].get("error").is_none());
    assert!(a[0]["best"].is_object() && a[2]["best"].is_object());
}

#[test]
fn jsonl_streams_and_resume_skips_what_is_done() {
    let dir = tempfile::tempdir().unwrap();
    let t = three_targets(dir.path());
    let out = dir.path().join("r.jsonl");
    let go = |extra: &[&str]| {
        bin()
            .current_dir(root())
            .args(["--target", p(&t), "--out", p(&out)])
            .args(FAST)
            .args(extra)
            .output()
            .unwrap()
    };
    let o = go(&[]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    let lines = std::fs::read_to_string(&out).unwrap();
    assert_eq!(lines.lines().count(), 3, "{lines}");
    for l in lines.lines() {
        let _: serde_json::Value = serde_json::from_str(l).unwrap();
    }
    // drop the last line and resume: only that target runs again
    let kept: Vec<&str> = lines.lines().take(2).collect();
    std::fs::write(&out, kept.join("\n") + "\n").unwrap();
    let o = go(&["--resume"]);
    assert!(matches!(o.status.code(), Some(0 | 2)), "{}", text(&o));
    let again = std::fs::read_to_string(&out).unwrap();
    assert_eq!(again.lines().count(), 3, "{again}");
    let last: serde_json::Value = serde_json::from_str(again.lines().last().unwrap()).unwrap();
    assert_eq!(last["target_index"], 2);
    // --resume needs .jsonl
    let o = bin()
        .current_dir(root())
        .args([
            "--target",
            p(&t),
            "--resume",
            "--out",
            p(&dir.path().join("r.json")),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
}

/// The per-target sweep (`--search sweep`, about 0.1 s a ball here), so that 200 balls
/// are still running when the signal comes: the shared search answers them in about a
/// second since the miss cone (2026-12-18), before the 1.5 s the test waits.
#[cfg(unix)]
#[test]
fn ctrl_c_writes_what_is_done_and_exits_130() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("t.json");
    let many: Vec<String> = (0..200)
        .map(|i| {
            format!(
                r#"{{"ball": {{"position": [0.40, -0.30, {:.3}], "radius": 0.02}}}}"#,
                -0.2 + 0.001 * i as f64
            )
        })
        .collect();
    std::fs::write(&t, format!("[{}]", many.join(","))).unwrap();
    let out = dir.path().join("r.json");
    let mut child = bin()
        .current_dir(root())
        .args([
            "--target",
            p(&t),
            "--out",
            p(&out),
            "--backend",
            "cpu",
            "--search",
            "sweep",
            "--samples",
            "16384",
            "--rounds",
            "1",
            "--quiet",
        ])
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{status:?}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let n = v.as_array().unwrap().len();
    assert!(n < 200, "{n}");
}

// ---- issue 11.5: honest verdicts ----

#[test]
fn an_obstacle_above_the_reach_is_not_met() {
    let dir = tempfile::tempdir().unwrap();
    for h in ["5", "1e308"] {
        let t = dir.path().join("o.json");
        std::fs::write(&t, format!(r#"{{"obstacle": {{"height": {h}, "footprint": {{"min": [0.29, -0.26], "max": [0.41, -0.10]}}, "margin": 0.02}}}}"#)).unwrap();
        let out = dir.path().join("r.json");
        let o = bin()
            .current_dir(root())
            .args(["--target", p(&t), "--out", p(&out)])
            .args(FAST)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert_eq!(v["met"], false);
        assert_eq!(v["reachable"], false);
        let reason = v["unreachable_reason"].as_str().unwrap();
        assert!(reason.len() < 300, "{reason}");
        assert!(!reason.contains("0000000000000"), "{reason}");
    }
}

// ---- issue 11.7: consistent parsing ----

#[test]
fn a_model_with_an_unknown_key_is_refused() {
    let text = std::fs::read_to_string(root().join("tests/fuzz_corpus/model/swing5.json")).unwrap();
    let bad = text.replacen('{', "{\"colour\": 3,", 1);
    let e = sdmp::model::Model::from_json(&bad, Path::new("m.json"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("colour"), "{e}");
    let bom = format!("\u{feff}{text}");
    sdmp::model::Model::from_json(&bom, Path::new("m.json")).unwrap();
}

#[test]
fn demo_readers_agree() {
    let c = root().join("tests/fuzz_corpus");
    // duplicate DoF names: refused in CSV and JSON alike
    let e = sdmp::io::demos::load_csv(&c.join("csv/dup.csv"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("duplicate"), "{e}");
    let e = sdmp::io::demos::load_json(&c.join("demos_json/dup.json"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("duplicate DoF name `a`"), "{e}");
    // a BOM: accepted in both, and in targets
    let (names, _) = sdmp::io::demos::load_csv(&c.join("csv/bom.csv")).unwrap();
    assert_eq!(names, ["a", "b"]);
    sdmp::io::demos::load_json(&c.join("demos_json/bom.json")).unwrap();
    sdmp::io::target::parse_str(
        "\u{feff}{\"ball\": {\"position\": [0, 0, 0], \"radius\": 0.1}}",
        "t.json",
    )
    .unwrap();
    // not UTF-8: readable
    let e = sdmp::io::demos::load_csv(&c.join("csv/latin1.csv"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not UTF-8") && !e.contains("Utf8Error"), "{e}");
    // NaN in JSON demos names its field
    let e = sdmp::io::demos::load_json(&c.join("demos_json/nan.json"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("field \"positions\"") && e.contains("NaN"),
        "{e}"
    );
}

// ---- issue 11.1: the CLI's validation never panics ----

mod cli_property {
    use super::*;
    use proptest::prelude::*;

    /// The exit code, or `None` when it still ran after `limit` (a valid, long request:
    /// killed, and fine) or ended by a signal other than a panic's abort.
    fn run_bounded(args: &[String], dir: &Path, limit: Duration) -> Option<i32> {
        let mut child = bin()
            .current_dir(dir)
            .args(args)
            .stdout(std::process::Stdio::null())
            .stderr(std::fs::File::create(dir.join("stderr.txt")).unwrap())
            .spawn()
            .unwrap();
        let t = Instant::now();
        loop {
            if let Some(s) = child.try_wait().unwrap() {
                if s.code() == Some(101) {
                    eprintln!(
                        "{}",
                        std::fs::read_to_string(dir.join("stderr.txt")).unwrap_or_default()
                    );
                }
                return s.code();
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
        "2",
        "7",
        "64",
        "1e3",
        "1e30",
        "4294967296",
        "18446744073709551616",
        "nan",
        "inf",
        "-inf",
        "0.5",
        "",
        "abc",
        ",",
        "1,2,3",
        "-0",
        "1e-320",
        "NaN,1",
    ];
    const FLAGS: &[(&str, &[&str])] = &[
        ("", &["--samples", "--rounds", "--top", "--seed"]),
        (
            "learn",
            &[
                "--kernels",
                "--styles",
                "--energy",
                "--alpha-z",
                "--beta-z",
                "--alpha-x",
                "--tau",
            ],
        ),
        ("bench", &["--rollouts", "--steps", "--repeat", "--chunk"]),
        (
            "rollout",
            &[
                "--style",
                "--demo",
                "--goal",
                "--start",
                "--tau",
                "--dt",
                "--duration",
            ],
        ),
        ("eval", &["--style", "--demo", "--dt"]),
    ];
    const FILES: &[&str] = &[
        "",
        "{}",
        "[]",
        "\u{feff}{\"ball\": {\"position\": [0.4, -0.3, -0.2], \"radius\": 0.02}}",
        "{\"obstacle\": {\"height\": 1e308, \"footprint\": {\"min\": [0, 0], \"max\": [1, 1]}, \"margin\": 1e6}}",
        "t,a\n0,1\n",
        "{\"format_version\": 1}",
        "\u{ff}\u{fe}garbage",
    ];

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]
        #[test]
        fn never_exit_101(cmd in 0..FLAGS.len(), picks in prop::collection::vec((0..7usize, 0..VALUES.len()), 1..4), file in 0..FILES.len()) {
            let dir = tempfile::tempdir().unwrap();
            let f = dir.path().join("in.json");
            std::fs::write(&f, FILES[file]).unwrap();
            let (sub, flags) = FLAGS[cmd];
            let mut args: Vec<String> = Vec::new();
            if !sub.is_empty() { args.push(sub.into()); }
            match sub {
                "" => args.extend(["--target".into(), p(&f).into(), "--backend".into(), "cpu".into(), "--quiet".into(), "--out".into(), p(&dir.path().join("r.json")).into()]),
                "learn" => args.extend(["--demos".into(), p(&f).into(), "--out".into(), p(&dir.path().join("m.json")).into()]),
                "bench" => args.extend(["--backend".into(), "cpu".into(), "--model".into(), p(&f).into()]),
                "rollout" => args.extend(["--model".into(), p(&f).into(), "--out".into(), p(&dir.path().join("o.csv")).into()]),
                _ => args.extend(["--model".into(), p(&f).into(), "--target".into(), p(&f).into(), "--backend".into(), "cpu".into()]),
            }
            for (k, v) in picks {
                args.push(flags[k % flags.len()].into());
                args.push(VALUES[v].into());
            }
            if (sub == "bench" || sub == "rollout" || sub == "eval") && file % 2 == 0 {
                let model = root().join("tests/fuzz_corpus/model/swing5.json");
                let i = args.iter().position(|a| a == "--model").unwrap();
                args[i + 1] = p(&model).into();
            }
            let code = run_bounded(&args, dir.path(), Duration::from_secs(8));
            prop_assert!(code != Some(101), "{args:?}: exit {code:?}");
        }
    }
}

// ---- issue 22: `--duration MIN,MAX` is for the search only ----

#[test]
fn a_duration_range_is_refused_outside_the_search_and_with_tau() {
    let swing = root().join("examples/demos/swing");
    let ball = root().join("examples/ball.json");
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("o.csv");
    let map = dir.path().join("map.json");
    let model = root().join("tests/fuzz_corpus/model/swing5.json");
    let model = p(&model);
    let (swing, ball, csv, map) = (p(&swing), p(&ball), p(&csv), p(&map));
    let here = "--duration takes one number here: a range is for the search";
    for args in [
        vec![
            "rollout",
            "--model",
            model,
            "--demo",
            "1",
            "--duration",
            "0.6,0.9",
            "--out",
            csv,
        ],
        vec![
            "eval",
            "--demos",
            swing,
            "--demo",
            "2",
            "--target",
            ball,
            "--duration",
            "0.6,0.9",
        ],
        vec!["map", "--duration", "0.6,0.9", "--out", map],
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}\n{}", text(&o));
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(here),
            "{args:?}\n{}",
            text(&o)
        );
    }
    // the search: a bad range, a range with --tau, three numbers
    for (range, extra, what) in [
        ("0.9,0.6", None, "0 < MIN <= MAX"),
        ("0,0.6", None, "0 < MIN <= MAX"),
        ("0.6,0.9", Some("0.7"), "not allowed with --tau"),
        ("0.6,0.7,0.9", None, "one number (s) or a range MIN,MAX"),
        ("0.6,abc", None, "`abc` is not a number"),
    ] {
        let mut args = vec![
            "--target",
            ball,
            "--duration",
            range,
            "--quiet",
            "--out",
            "-",
        ];
        if let Some(t) = extra {
            args.extend(["--tau", t]);
        }
        let o = run(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            o.status.code() == Some(1) && err.contains("--duration") && err.contains(what),
            "{args:?}\n{}",
            text(&o)
        );
    }
}
