//! The 3-D page (`sdmp-sweep view`, `--view`): its size and provenance, and — in a real
//! headless chromium driven over W3C WebDriver (`chromedriver`) — that it loads from
//! disk without console errors, that its animation runs, and that at the hit time the
//! tip is drawn where the f64 forward kinematics puts it, projected through the page's
//! camera ([`sdmp::report::view::project`]), in the front, side and top views: both the
//! pixel the page reports and the centroid of the tip colour's pixels read back from the
//! canvas. The checker is shown to fail on a page that throws, on a page whose tip is
//! displaced by 5 cm, and on a page whose projection is flipped. A flying ball (issue
//! 22): its page carries the ball's centre at every frame (the track's own position at
//! the frame's time), the racket's normal and the ball at the hit, the strike's panel
//! rows; in chromium the ball is drawn where the track puts it, and moves.
//!
//! The browser test is `#[ignore]`d like the GPU tests (CI runs `--include-ignored`);
//! under `CI=true` a missing chromium or chromedriver FAILS it, elsewhere it prints
//! `SKIPPED: ...` to stderr. Screenshots go to
//! `target/view-artifacts/`; with `SDMP_WRITE_DOCS=1` the README's images in `docs/img/`
//! are rewritten too.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use sdmp::report::view::{project, Camera};
use serde_json::{json, Value};

use crate::common;

/// One sweep shared by the tests here: the built-in ball with the swing demonstrations
/// (given as a folder) and the arm given as a URDF, so that `inputs` records both.
struct Run {
    _dir: tempfile::TempDir,
    dir: PathBuf,
    result: PathBuf,
    html: PathBuf,
    csv: PathBuf,
}

fn run() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().to_path_buf();
        let r = Run {
            result: dir.join("r.json"),
            html: dir.join("swing.html"),
            csv: dir.join("best.csv"),
            dir,
            _dir: tmp,
        };
        let root = common::root();
        let o = common::bin()
            .args([
                "--target",
                root.join("examples/ball.json").to_str().unwrap(),
                "--demos",
                root.join("examples/demos/swing").to_str().unwrap(),
                "--arm",
                root.join("examples/arm4.urdf").to_str().unwrap(),
                "--backend",
                "cpu",
                "--samples",
                "1024",
                "--rounds",
                "1",
                "--top",
                "3",
                "--quiet",
                "--out",
                r.result.to_str().unwrap(),
                "--trajectory",
                r.csv.to_str().unwrap(),
                "--view",
                r.html.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(
            matches!(o.status.code(), Some(0 | 2)),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        r
    })
}

fn result_json(r: &Run) -> Value {
    serde_json::from_str(&std::fs::read_to_string(&r.result).unwrap()).unwrap()
}

#[test]
fn view_rederives_the_same_page_records_inputs_and_stays_small() {
    let r = run();
    let res = result_json(r);
    let inputs = &res["inputs"];
    assert!(
        inputs["demos"].as_str().unwrap().ends_with("swing"),
        "{inputs}"
    );
    assert!(inputs["arm_file"].as_str().unwrap().ends_with("arm4.urdf"));
    assert!(Path::new(inputs["demos"].as_str().unwrap()).is_absolute());
    // `view RESULT` re-derives the page the sweep's --view wrote, byte for byte.
    let again = r.dir.join("again.html");
    let o = common::bin()
        .args([
            "view",
            r.result.to_str().unwrap(),
            "--out",
            again.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let page = std::fs::read_to_string(&r.html).unwrap();
    assert_eq!(page, std::fs::read_to_string(&again).unwrap());
    // Self-contained: no URL to fetch anything from.
    for needle in ["http://", "https://", "src=", "href="] {
        assert!(!page.contains(needle), "the page refers to `{needle}`");
    }
    assert!(page.len() < 300_000, "{} bytes", page.len());
    // The inputs were given as absolute paths: the page shows their file names only.
    let root = common::root().to_str().unwrap();
    assert!(
        !page.contains(root),
        "the page shows the working folder {root}"
    );
    // The outputs' checks: output == input refused, a missing folder fails fast.
    let o = common::bin()
        .args([
            "view",
            r.result.to_str().unwrap(),
            "--out",
            r.result.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("also an input"));
    let o = common::bin()
        .args([
            "view",
            r.result.to_str().unwrap(),
            "--out",
            "/nonexistent-dir/x.html",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    // A result whose demonstrations are gone says which flag to give; the flag works.
    let mut gone = res.clone();
    gone["inputs"]["demos"] = json!(r.dir.join("no-such-demos").to_str().unwrap());
    gone["inputs"]["relative"]["demos"] = json!("no-such-demos");
    let gone_path = r.dir.join("gone.json");
    std::fs::write(&gone_path, gone.to_string()).unwrap();
    let o = common::bin()
        .args([
            "view",
            gone_path.to_str().unwrap(),
            "--out",
            again.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("is gone") && stderr.contains("--demos DIR"),
        "{stderr}"
    );
    let o = common::bin()
        .args([
            "view",
            gone_path.to_str().unwrap(),
            "--out",
            again.to_str().unwrap(),
        ])
        .args([
            "--demos",
            common::root()
                .join("examples/demos/swing")
                .to_str()
                .unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(page, std::fs::read_to_string(&again).unwrap());
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &dest);
        } else {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

/// A folder of results and their inputs moves as one: the result records its inputs
/// relative to its own folder too, `view` finds them there after the move (the absolute
/// paths are gone), and neither page shows an absolute path of the working folder.
#[test]
fn a_moved_result_folder_still_views_and_its_page_shows_no_absolute_path() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let root = common::root();
    copy_dir(&root.join("examples/demos/swing"), &a.join("demos/swing"));
    std::fs::copy(root.join("examples/arm4.urdf"), a.join("arm4.urdf")).unwrap();
    std::fs::create_dir_all(a.join("out")).unwrap();
    let o = common::bin()
        .args([
            "--target",
            root.join("examples/ball.json").to_str().unwrap(),
        ])
        .args(["--demos", a.join("demos/swing").to_str().unwrap()])
        .args(["--arm", a.join("arm4.urdf").to_str().unwrap()])
        .args([
            "--backend",
            "cpu",
            "--samples",
            "1024",
            "--rounds",
            "1",
            "--quiet",
        ])
        .args(["--out", a.join("out/r.json").to_str().unwrap()])
        .args(["--view", a.join("out/swing.html").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        matches!(o.status.code(), Some(0 | 2)),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let res: Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("out/r.json")).unwrap()).unwrap();
    let relative = &res["inputs"]["relative"];
    assert_eq!(relative["demos"], json!("../demos/swing"), "{relative}");
    assert_eq!(relative["arm_file"], json!("../arm4.urdf"), "{relative}");
    assert!(relative["model_file"].is_null() && relative["map_file"].is_null());
    let page = std::fs::read_to_string(a.join("out/swing.html")).unwrap();
    for folder in [tmp.path().to_str().unwrap(), root.to_str().unwrap()] {
        assert!(!page.contains(folder), "the page shows the folder {folder}");
    }
    // Move the folder: the absolute paths the result records are gone.
    std::fs::rename(&a, &b).unwrap();
    assert!(!Path::new(res["inputs"]["demos"].as_str().unwrap()).exists());
    let o = common::bin()
        .args(["view", b.join("out/r.json").to_str().unwrap()])
        .args([
            "--out",
            b.join("out/again.html").to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let again = std::fs::read_to_string(b.join("out/again.html")).unwrap();
    assert_eq!(page, again, "the moved folder's page differs");
}

/// A 7-DoF arm and a 1000-sample motion with 10 demonstrations stay a few hundred kB.
#[test]
fn a_seven_dof_thousand_sample_page_stays_small() {
    let arm = sdmp::arm::Arm::from_urdf_file(common::root().join("examples/arm7.urdf"), None, None)
        .unwrap();
    let d = arm.dof();
    assert_eq!(d, 7);
    let motion = |phase: f64| {
        let n = 1000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.001).collect();
        let w = |k: usize, j: usize| 0.8 * ((j as f64 + 1.0) * 3.0 * t[k] + phase).sin();
        let tr = sdmp::rollout::Trajectory {
            dof_names: arm.joint_names().to_vec(),
            positions: (0..n)
                .flat_map(|k| (0..d).map(move |j| (k, j)))
                .map(|(k, j)| w(k, j))
                .collect(),
            velocities: vec![0.123_456_7; n * d],
            accelerations: vec![0.0; n * d],
            t: t.clone(),
        };
        sdmp::measure::Motion::of_trajectory(&arm, tr)
    };
    let best = motion(0.0);
    let target = sdmp::task::Target::Ball(sdmp::task::Ball {
        position: best.tip[500],
        radius: 0.02,
        window: None,
        hit_velocity: None,
        track: None,
        racket: None,
    });
    let vt = sdmp::report::view::ViewTarget {
        label: "seven".into(),
        target: target.into(),
        top: (0..4)
            .map(|i| (format!("c{i}"), motion(0.1 * i as f64)))
            .collect(),
        demos: (0..10).map(|i| motion(0.2 * i as f64)).collect(),
        measures: vec![("miss".into(), "0.00 mm".into())],
        best,
    };
    // Several targets: one entry each, for the page's selector.
    let two = sdmp::report::view::page_data(&arm, &[vt.clone(), vt.clone()]).unwrap();
    assert_eq!(two["targets"].as_array().unwrap().len(), 2);
    assert_eq!(two["arm"]["joints"].as_array().unwrap().len(), 7);
    let page = sdmp::report::view::page(&arm, &[vt]).unwrap();
    eprintln!("7 DoF x 1000 samples: {} bytes", page.len());
    assert!(page.len() < 450_000, "{} bytes", page.len());
    assert!(!page.contains("-0,") && !page.contains("-0]"));
}

/// The sweep's best motion (its `--trajectory` CSV) on the arm the sweep used.
fn best_motion(r: &Run) -> (sdmp::arm::Arm, sdmp::measure::Motion) {
    let arm = sdmp::arm::Arm::from_urdf_file(common::root().join("examples/arm4.urdf"), None, None)
        .unwrap();
    let text = std::fs::read_to_string(&r.csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| *h == n)
            .unwrap_or_else(|| panic!("no column {n} in {header:?}"))
    };
    let names = arm.joint_names().to_vec();
    let (q, qd): (Vec<usize>, Vec<usize>) = names
        .iter()
        .map(|n| (col(n), col(&format!("{n}_dot"))))
        .unzip();
    let pick = |cols: &[usize]| -> Vec<f64> {
        rows.iter()
            .flat_map(|r| cols.iter().map(|&c| r[c]))
            .collect()
    };
    let tr = sdmp::rollout::Trajectory {
        dof_names: names.clone(),
        t: rows.iter().map(|r| r[0]).collect(),
        positions: pick(&q),
        velocities: pick(&qd),
        accelerations: vec![0.0; rows.len() * names.len()],
    };
    let m = sdmp::measure::Motion::of_trajectory(&arm, tr);
    (arm, m)
}

/// examples/ball.json's ball flying through its point at t = 0.45 s at [-3, 1, 0.5] m/s,
/// the racket's face asked to point up (within 15°).
fn flying_ball() -> sdmp::task::Ball {
    let position = [0.3647, -0.4216, -0.2916];
    sdmp::task::Ball {
        position,
        radius: 0.01,
        window: None,
        hit_velocity: None,
        track: Some(sdmp::task::track::BallTrack::Ballistic(
            sdmp::task::track::Ballistic {
                t0: 0.45,
                position,
                velocity: [-3.0, 1.0, 0.5],
                gravity: sdmp::task::track::DEFAULT_GRAVITY,
            },
        )),
        racket: Some(sdmp::task::RacketNormal {
            normal: [0.0, 0.0, 1.0],
            axis: sdmp::task::ball::DEFAULT_RACKET_AXIS,
            tolerance_deg: 15.0,
        }),
    }
}

/// The discrete task a page target is drawn against.
fn task(vt: &sdmp::report::view::ViewTarget) -> &sdmp::task::Target {
    match &vt.target {
        sdmp::report::view::Scene::Task(t) => t,
        sdmp::report::view::Scene::Step(_) => panic!("{}: a step scene", vt.label),
    }
}

fn flying_view(r: &Run) -> (sdmp::arm::Arm, sdmp::report::view::ViewTarget) {
    let (arm, best) = best_motion(r);
    let vt = sdmp::report::view::ViewTarget {
        label: "flying".into(),
        target: sdmp::task::Target::Ball(flying_ball()).into(),
        best,
        top: Vec::new(),
        demos: Vec::new(),
        measures: vec![("verdict".into(), "n/a".into())],
    };
    (arm, vt)
}

fn vec3(v: &Value) -> [f64; 3] {
    let a = v.as_array().unwrap_or_else(|| panic!("not a point: {v}"));
    std::array::from_fn(|i| a[i].as_f64().unwrap())
}

fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

/// The flying ball's centre at every frame the page draws is the track's own position
/// at that frame's time (to the data's 0.1 mm); the strike's hit carries the measures'
/// hit time and ball there, the racket's normal, the wanted one; the panel gains the
/// strike's rows. The sweep's page of a ball at rest has none of it.
#[test]
fn a_flying_balls_page_flies_the_ball_with_the_arm() {
    let r = run();
    let (arm, vt) = flying_view(r);
    let ball = flying_ball();
    let data = sdmp::report::view::page_data(&arm, std::slice::from_ref(&vt)).unwrap();
    let tg = &data["targets"][0];
    let times: Vec<f64> = tg["times"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let track = tg["target"]["track"]
        .as_array()
        .expect("a flying ball's track");
    assert_eq!(track.len(), times.len());
    let t0 = vt.best.trajectory.t[0];
    let mut worst = 0.0f64;
    for (f, c) in track.iter().enumerate() {
        // the JSON's times are rounded to 1 us: the ball moves < 4 um in that
        let want = ball.centre_at(times[f] + t0).unwrap();
        worst = worst.max(dist3(vec3(c), want));
    }
    assert!(
        worst <= 0.9e-4,
        "the page's centres are {worst} m off the track"
    );
    let (first, last) = (vec3(&track[0]), vec3(&track[track.len() - 1]));
    assert!(dist3(first, last) > 0.5, "{first:?} -> {last:?}");
    // the centre stays the label's position, as for a ball at rest
    assert_eq!(vec3(&tg["target"]["center"]), ball.position);
    // the hit: the measures' hit time and ball there, unit normals
    let ms = sdmp::measure::Measures::of_motion(Some(&vt.best), &arm, task(&vt), f64::NAN);
    let st = &tg["hit"]["strike"];
    let hit_time = ms.hit_time.flatten().unwrap();
    assert!(
        (st["time"].as_f64().unwrap() - (hit_time - t0)).abs() < 1e-6,
        "{st}"
    );
    assert!(
        dist3(vec3(&st["ball"]), ms.ball_at_hit.flatten().unwrap()) < 1e-4,
        "{st}"
    );
    assert_eq!(vec3(&st["wanted"]), [0.0, 0.0, 1.0]);
    assert_eq!(st["tolerance"], json!(15.0));
    let n = vec3(&st["normal"]);
    assert!((dist3(n, [0.0; 3]) - 1.0).abs() < 1e-3, "{n:?}");
    // within rounding of the normal the measures judge by
    let e = ms.normal_error_deg.flatten().unwrap();
    let e_page = n[2].clamp(-1.0, 1.0).acos().to_degrees();
    assert!((e - e_page).abs() < 0.05, "{e} vs {e_page}");
    let k = tg["hit"]["frame"].as_u64().unwrap() as usize;
    let p = tg["pointCount"].as_u64().unwrap() as usize;
    let tip_k = vec3(&json!(
        tg["points"].as_array().unwrap()[3 * (k * p + p - 1)..3 * (k * p + p)]
    ));
    assert!(
        dist3(vec3(&st["tip"]), tip_k) < 0.02,
        "the tip at the hit is off its sample"
    );
    let rows: Vec<String> = tg["measures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r[0].as_str().unwrap().to_string())
        .collect();
    for name in ["verdict", "hit time", "racket speed", "normal error"] {
        assert!(rows.iter().any(|r| r == name), "no row {name}: {rows:?}");
    }
    // the sweep's page of a ball at rest: the target as it always was, no strike
    let page = std::fs::read_to_string(&r.html).unwrap();
    let tag = "<script id=\"sdmp-data\" type=\"application/json\">";
    let a = page.find(tag).unwrap() + tag.len();
    let b = a + page[a..].find("</script>").unwrap();
    let still: Value = serde_json::from_str(&page[a..b].replace("<\\/", "</")).unwrap();
    let t = &still["targets"][0];
    let keys: Vec<&String> = t["target"].as_object().unwrap().keys().collect();
    assert_eq!(keys, ["kind", "center", "radius"]);
    assert!(t["hit"].get("strike").is_none(), "{}", t["hit"]);
}

/// The static figure (`--plot`) of a flying ball draws its track (dashed: many short
/// strokes the ball at rest has none of) and renders in both views.
#[test]
fn the_static_plot_draws_a_flying_balls_track() {
    let r = run();
    let (arm, vt) = flying_view(r);
    let svg = |target: &sdmp::task::Target| {
        let ms = sdmp::measure::Measures::of_motion(Some(&vt.best), &arm, target, f64::NAN);
        sdmp::report::plot::svg_string(&sdmp::report::plot::PlotInput {
            target,
            best: &vt.best,
            demos: &[],
            joint_names: arm.joint_names(),
            measure_time: ms.measure_time(),
            arm: Some(&arm),
            limb: sdmp::report::plot::Limb::Arm,
        })
        .unwrap()
    };
    let flying = svg(task(&vt));
    let mut still = flying_ball();
    still.track = None;
    still.racket = None;
    let still = svg(&sdmp::task::Target::Ball(still));
    let strokes = |s: &str| s.matches("<polyline").count() + s.matches("<line").count();
    let (a, b) = (strokes(&flying), strokes(&still));
    assert!(a > b + 20, "flying: {a} strokes, at rest: {b}");
}

// ---- a minimal W3C WebDriver client (HTTP/1.1 over a TCP socket, JSON bodies) ---------

struct Driver {
    child: Child,
    port: u16,
    session: String,
}

fn http(port: u16, method: &str, path: &str, body: Option<&Value>) -> Result<Value, String> {
    let mut s = TcpStream::connect(("127.0.0.1", port)).map_err(|e| e.to_string())?;
    s.set_read_timeout(Some(Duration::from_secs(60))).ok();
    let body = body.map(Value::to_string).unwrap_or_default();
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .map_err(|e| e.to_string())?;
    // chromedriver keeps the connection open: read the header, then Content-Length bytes.
    let mut raw = Vec::new();
    let mut buf = [0u8; 65536];
    let (head, body_start) = loop {
        let n = s.read(&mut buf).map_err(|e| e.to_string())?;
        if n == 0 {
            return Err("connection closed before the header ended".into());
        }
        raw.extend_from_slice(&buf[..n]);
        if let Some(i) = raw.windows(4).position(|w| w == b"\r\n\r\n") {
            break (String::from_utf8_lossy(&raw[..i]).into_owned(), i + 4);
        }
    };
    let len = head
        .lines()
        .find_map(|l| {
            let (k, v) = l.split_once(':')?;
            k.trim()
                .eq_ignore_ascii_case("content-length")
                .then(|| v.trim().parse::<usize>().ok())?
        })
        .ok_or_else(|| format!("no Content-Length in {head}"))?;
    while raw.len() < body_start + len {
        let n = s.read(&mut buf).map_err(|e| e.to_string())?;
        if n == 0 {
            return Err("connection closed inside the body".into());
        }
        raw.extend_from_slice(&buf[..n]);
    }
    let payload = String::from_utf8_lossy(&raw[body_start..body_start + len]).into_owned();
    let v: Value = serde_json::from_str(&payload).map_err(|e| format!("{e}: {payload}"))?;
    if head.starts_with("HTTP/1.1 2") {
        Ok(v["value"].clone())
    } else {
        Err(format!("{method} {path}: {}", v["value"]))
    }
}

impl Driver {
    fn start(chromium: &Path, chromedriver: &Path, profile: &Path) -> Driver {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let child = Command::new(chromedriver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("could not start {}: {e}", chromedriver.display()));
        let t0 = Instant::now();
        while http(port, "GET", "/status", None).is_err() {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "chromedriver did not start"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:loggingPrefs": {"browser": "ALL"},
            "goog:chromeOptions": {
                "binary": chromium.to_str().unwrap(),
                "args": ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                         "--no-first-run", "--disable-background-networking",
                         "--disable-component-update", "--disable-sync",
                         "--disable-dev-shm-usage", "--force-device-scale-factor=1",
                         "--window-size=1280,1300",
                         format!("--user-data-dir={}", profile.display())],
            }
        }}});
        let mut d = Driver {
            child,
            port,
            session: String::new(),
        };
        let v = http(port, "POST", "/session", Some(&caps)).expect("a chromium session");
        d.session = v["sessionId"].as_str().unwrap().to_string();
        d
    }

    fn cmd(&self, method: &str, what: &str, body: Option<&Value>) -> Result<Value, String> {
        http(
            self.port,
            method,
            &format!("/session/{}/{what}", self.session),
            body,
        )
    }

    fn exec(&self, script: &str, args: Value) -> Result<Value, String> {
        self.cmd(
            "POST",
            "execute/sync",
            Some(&json!({"script": script, "args": args})),
        )
    }

    fn screenshot(&self, path: &Path) {
        if let Ok(Value::String(b64)) = self.cmd("GET", "screenshot", None) {
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(path, base64_decode(&b64)).unwrap();
        }
    }

    /// The browser's console entries of level SEVERE since the last call.
    fn severe_logs(&self) -> Vec<String> {
        let body = json!({"type": "browser"});
        let v = self
            .cmd("POST", "se/log", Some(&body))
            .or_else(|_| self.cmd("POST", "log", Some(&body)))
            .unwrap_or(Value::Null);
        v.as_array()
            .into_iter()
            .flatten()
            .filter(|e| e["level"] == "SEVERE")
            .map(|e| e["message"].as_str().unwrap_or("").to_string())
            .collect()
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        if !self.session.is_empty() {
            let _ = http(
                self.port,
                "DELETE",
                &format!("/session/{}", self.session),
                None,
            );
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let mut out = Vec::with_capacity(s.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0);
    for v in s.bytes().filter_map(val) {
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    out
}

// ---- the checks --------------------------------------------------------------------------

/// What the page must show: the f64 FK tip at the hit sample, and its time.
struct Expect {
    hit_time: f64,
    tip: [f64; 3],
}

/// The centroid (CSS px) and count of the canvas pixels of the tip's colour.
const TIP_PIXELS: &str = r#"
var c = document.getElementById('scene'), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
var sx = 0, sy = 0, n = 0;
for (var i = 0; i < d.length; i += 4) {
  if (Math.abs(d[i] - 230) <= 14 && d[i + 1] <= 30 && Math.abs(d[i + 2] - 126) <= 24 && d[i + 3] >= 200) {
    var p = i / 4; sx += p % c.width; sy += Math.floor(p / c.width); n++;
  }
}
var r = window.devicePixelRatio || 1;
return {n: n, x: n ? (sx / n + 0.5) / r : null, y: n ? (sy / n + 0.5) / r : null};
"#;

fn camera(state: &Value) -> Camera {
    let c = &state["camera"];
    let f = |k: &str| c[k].as_f64().unwrap();
    let ce: Vec<f64> = c["center"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    Camera {
        yaw: f("yaw"),
        pitch: f("pitch"),
        scale: f("scale"),
        center: [ce[0], ce[1], ce[2]],
        width: f("width"),
        height: f("height"),
    }
}

/// Loads `page` and runs every check; `Err` says which one failed. `shots`: where to
/// save the screenshots (none when `None`).
fn check_page(
    drv: &Driver,
    page: &Path,
    want: &Expect,
    shots: Option<&Path>,
) -> Result<(), String> {
    drv.cmd(
        "POST",
        "url",
        Some(&json!({"url": format!("file://{}", page.display())})),
    )?;
    let t0 = Instant::now();
    let state = loop {
        let s = drv.exec(
            "return window.sdmpView ? window.sdmpView.state() : null;",
            json!([]),
        )?;
        if s["drawn"].as_u64().unwrap_or(0) > 0 {
            break s;
        }
        if t0.elapsed() > Duration::from_secs(10) {
            let errs = drv.exec("return window.sdmpErrors || [];", json!([]))?;
            return Err(format!("the page never drew a frame; errors: {errs}"));
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let errs = drv.exec("return window.sdmpErrors;", json!([]))?;
    let severe = drv.severe_logs();
    if errs.as_array().is_none_or(|a| !a.is_empty()) || !severe.is_empty() {
        return Err(format!("console errors: {errs} {severe:?}"));
    }
    // The animation runs.
    if state["playing"] != true {
        return Err("the animation does not start playing".into());
    }
    let ta = state["t"].as_f64().unwrap_or(-1.0);
    std::thread::sleep(Duration::from_millis(500));
    let tb = drv.exec("return window.sdmpView.state();", json!([]))?["t"]
        .as_f64()
        .unwrap_or(-1.0);
    // (or it wrapped round from the end to the start)
    let advanced = tb > ta || tb < ta - 0.1;
    if !advanced {
        return Err(format!(
            "the animation time does not advance ({ta} -> {tb})"
        ));
    }
    if let Some(dir) = shots {
        drv.screenshot(&dir.join("playing.png"));
    }
    // The slider to the hit time: the tip is drawn where the FK says, in every view.
    drv.exec(
        "var s = document.getElementById('time'); s.value = String(arguments[0]); \
         s.dispatchEvent(new Event('input', {bubbles: true})); return null;",
        json!([want.hit_time]),
    )?;
    for view in ["initial", "side", "top", "front"] {
        if view != "initial" {
            drv.exec(
                "document.querySelector('[data-view=' + arguments[0] + ']').click(); return null;",
                json!([view]),
            )?;
        }
        std::thread::sleep(Duration::from_millis(150));
        let s = drv.exec("return window.sdmpView.state();", json!([]))?;
        if s["playing"] != false || (s["t"].as_f64().unwrap_or(-1.0) - want.hit_time).abs() > 1e-9 {
            return Err(format!(
                "{view}: the slider did not stop at the hit time: {s}"
            ));
        }
        let expected = project(&camera(&s), want.tip);
        let reported = [
            s["tipPx"][0].as_f64().unwrap_or(-1e9),
            s["tipPx"][1].as_f64().unwrap_or(-1e9),
        ];
        let px = drv.exec(TIP_PIXELS, json!([]))?;
        let n = px["n"].as_u64().unwrap_or(0);
        let drawn = [
            px["x"].as_f64().unwrap_or(-1e9),
            px["y"].as_f64().unwrap_or(-1e9),
        ];
        let dist =
            |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        eprintln!(
            "{view}: FK tip at ({:.1}, {:.1}) px; page reports ({:.1}, {:.1}); {n} tip pixels centred at ({:.1}, {:.1})",
            expected[0], expected[1], reported[0], reported[1], drawn[0], drawn[1]
        );
        // Reported: the same f64 formula on data rounded to 0.1 mm (< 0.1 px here).
        if dist(expected, reported) > 0.5 {
            return Err(format!(
                "{view}: the page puts the tip at {reported:?}, the FK at {expected:?}"
            ));
        }
        // Drawn: a filled 6 px disc; antialiased edges and anything drawn over it shift
        // the centroid by at most a pixel or two.
        if n < 40 || dist(expected, drawn) > 3.0 {
            return Err(format!("{view}: the tip's pixels ({n}) are centred at {drawn:?}, the FK tip projects to {expected:?}"));
        }
        if let Some(dir) = shots {
            drv.screenshot(&dir.join(format!("hit-{view}.png")));
        }
    }
    Ok(())
}

/// Loads a flying ball's page and pauses it at two frames (the first and the hit's):
/// at each the ball is drawn where the page's track puts it, projected through the
/// page's camera, and it moved between the two.
fn check_flying(drv: &Driver, page: &Path, data: &Value, shots: &Path) -> Result<(), String> {
    drv.cmd(
        "POST",
        "url",
        Some(&json!({"url": format!("file://{}", page.display())})),
    )?;
    let t0 = Instant::now();
    while drv
        .exec(
            "return window.sdmpView ? window.sdmpView.state().drawn : 0;",
            json!([]),
        )?
        .as_u64()
        .unwrap_or(0)
        == 0
    {
        if t0.elapsed() > Duration::from_secs(10) {
            return Err("the flying page never drew a frame".into());
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let tg = &data["targets"][0];
    let hit = tg["hit"]["frame"].as_u64().unwrap_or(0) as usize;
    let mut drawn = Vec::new();
    for f in [0, hit] {
        let t = tg["times"][f].as_f64().unwrap();
        drv.exec(
            "window.sdmpView.seek(arguments[0]); return null;",
            json!([t]),
        )?;
        let s = drv.exec("return window.sdmpView.state();", json!([]))?;
        if s["frame"].as_u64() != Some(f as u64) {
            return Err(format!("seek({t}) shows frame {} not {f}", s["frame"]));
        }
        let want = project(&camera(&s), vec3(&tg["target"]["track"][f]));
        let got = [
            s["ballPx"][0].as_f64().unwrap_or(-1e9),
            s["ballPx"][1].as_f64().unwrap_or(-1e9),
        ];
        let d = ((want[0] - got[0]).powi(2) + (want[1] - got[1]).powi(2)).sqrt();
        eprintln!("flying ball, frame {f} (t = {t} s): drawn at {got:?}, the track at {want:?}");
        if d > 0.5 {
            return Err(format!(
                "frame {f}: the ball is drawn at {got:?}, its track puts it at {want:?}"
            ));
        }
        drawn.push(got);
        drv.screenshot(&shots.join(format!("flying-{f}.png")));
    }
    let moved = ((drawn[0][0] - drawn[1][0]).powi(2) + (drawn[0][1] - drawn[1][1]).powi(2)).sqrt();
    if moved < 10.0 {
        return Err(format!("the ball moved {moved} px between the frames"));
    }
    let errs = drv.exec("return window.sdmpErrors;", json!([]))?;
    let severe = drv.severe_logs();
    if errs.as_array().is_none_or(|a| !a.is_empty()) || !severe.is_empty() {
        return Err(format!("console errors: {errs} {severe:?}"));
    }
    Ok(())
}

fn find(env: &str, default: &str) -> Option<PathBuf> {
    let p = PathBuf::from(std::env::var(env).unwrap_or_else(|_| default.to_string()));
    p.is_file().then_some(p)
}

#[test]
#[ignore = "needs chromium and chromedriver (apt-get install chromium chromium-driver); CI runs it"]
fn the_page_runs_in_chromium_and_draws_the_tip_where_the_fk_says() {
    let (Some(chromium), Some(chromedriver)) = (
        find("SDMP_CHROMIUM", "/usr/bin/chromium"),
        find("SDMP_CHROMEDRIVER", "/usr/bin/chromedriver"),
    ) else {
        return common::skip_or_fail(
            "chromium or chromedriver is missing (apt-get install chromium chromium-driver)",
        );
    };
    let r = run();
    let res = result_json(r);
    let hit_time = res["best"]["measures"]["miss_time"].as_f64().unwrap();
    // The f64 FK tip of the hit sample, from the --trajectory CSV (tip_x, tip_y, tip_z).
    let text = std::fs::read_to_string(&r.csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let t0 = rows[0][0];
    let row = rows
        .iter()
        .min_by(|a, b| {
            ((a[0] - t0) - hit_time)
                .abs()
                .total_cmp(&((b[0] - t0) - hit_time).abs())
        })
        .unwrap();
    let want = Expect {
        hit_time,
        tip: [row[col("tip_x")], row[col("tip_y")], row[col("tip_z")]],
    };
    let profile = tempfile::tempdir().unwrap();
    let drv = Driver::start(&chromium, &chromedriver, profile.path());
    let shots = common::root().join("target/view-artifacts");
    check_page(&drv, &r.html, &want, Some(&shots)).unwrap();
    if std::env::var("SDMP_WRITE_DOCS").is_ok_and(|v| v == "1") {
        let docs = common::root().join("docs/img");
        std::fs::create_dir_all(&docs).unwrap();
        std::fs::copy(shots.join("hit-initial.png"), docs.join("view.png")).unwrap();
    }

    // The checker fails on broken pages.
    let page = std::fs::read_to_string(&r.html).unwrap();
    let broken = r.dir.join("broken.html");
    std::fs::write(
        &broken,
        page.replace("</body>", "<script>noSuchFunction();</script></body>"),
    )
    .unwrap();
    let e = check_page(&drv, &broken, &want, None).unwrap_err();
    assert!(
        e.contains("console errors") && e.contains("noSuchFunction"),
        "{e}"
    );
    // The tip of the hit frame moved by 5 cm in the embedded data.
    let tag = "<script id=\"sdmp-data\" type=\"application/json\">";
    let a = page.find(tag).unwrap() + tag.len();
    let b = a + page[a..].find("</script>").unwrap();
    let mut data: Value = serde_json::from_str(&page[a..b].replace("<\\/", "</")).unwrap();
    let tg = &mut data["targets"][0];
    let (p, f) = (
        tg["pointCount"].as_u64().unwrap() as usize,
        tg["hit"]["frame"].as_u64().unwrap() as usize,
    );
    let i = 3 * (f * p + p - 1);
    tg["points"][i] = json!(tg["points"][i].as_f64().unwrap() + 0.05);
    let moved = r.dir.join("moved.html");
    std::fs::write(&moved, format!("{}{}{}", &page[..a], data, &page[b..])).unwrap();
    let e = check_page(&drv, &moved, &want, None).unwrap_err();
    assert!(e.contains("the page puts the tip"), "{e}");
    // The projection flipped upside down.
    let flipped = r.dir.join("flipped.html");
    let js = page.replace(
        "return [W / 2 + S.scale * right, H / 2 - S.scale * up];",
        "return [W / 2 + S.scale * right, H / 2 + S.scale * up];",
    );
    assert_ne!(js, page);
    std::fs::write(&flipped, js).unwrap();
    let e = check_page(&drv, &flipped, &want, None).unwrap_err();
    assert!(e.contains("tip"), "{e}");

    // A flying ball moves with the arm, drawn where its track is.
    let (arm, vt) = flying_view(r);
    let flying = r.dir.join("flying.html");
    sdmp::report::view::write(&flying, &arm, std::slice::from_ref(&vt)).unwrap();
    let data = sdmp::report::view::page_data(&arm, &[vt]).unwrap();
    check_flying(&drv, &flying, &data, &shots).unwrap();

    // A step-over gait's page plays its cycles with the toe where the FK says.
    check_step(&drv, &shots).unwrap();
}

/// The step-over page of `tests/view_step.rs`: the toe is drawn where leg3's planar FK of
/// the written posture at the lowest pass puts it, in every view ([`check_page`]), and
/// the page says which cycle it plays and whether the foot is in a measured swing.
fn check_step(drv: &Driver, shots: &Path) -> Result<(), String> {
    let r = crate::view_step::step_run();
    let res: Value = serde_json::from_str(&std::fs::read_to_string(&r.result).unwrap()).unwrap();
    let m = &res["best"]["measures"];
    let (t, q) = crate::view_step::gait_csv(r);
    let hit_time = m["time"].as_f64().unwrap() - t[0];
    let k = (0..t.len())
        .min_by(|&a, &b| {
            (t[a] - t[0] - hit_time)
                .abs()
                .total_cmp(&(t[b] - t[0] - hit_time).abs())
        })
        .unwrap();
    let toe = common::leg3::planar(&q[k])[2];
    let want = Expect {
        hit_time,
        tip: [toe[0], 0.0, toe[1]],
    };
    let dir = shots.join("step");
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    check_page(drv, &r.html, &want, Some(&dir))?;
    if std::env::var("SDMP_WRITE_DOCS").is_ok_and(|v| v == "1") {
        let docs = common::root().join("docs/img");
        std::fs::create_dir_all(&docs).map_err(|e| e.to_string())?;
        std::fs::copy(dir.join("hit-side.png"), docs.join("gait-view.png"))
            .map_err(|e| e.to_string())?;
    }
    let period = res["period"].as_f64().unwrap();
    let cycles = res["cycles"].as_f64().unwrap() as u64;
    for c in 1..=cycles {
        let at = (c as f64 - 0.5) * period;
        drv.exec(
            "window.sdmpView.seek(arguments[0]); return null;",
            json!([at]),
        )?;
        let s = drv.exec("return window.sdmpView.state();", json!([]))?;
        let clock = drv.exec(
            "return document.getElementById('clock').textContent;",
            json!([]),
        )?;
        let said = format!("cycle {c} of {cycles}");
        if s["cycle"].as_u64() != Some(c) || !clock.as_str().is_some_and(|x| x.contains(&said)) {
            return Err(format!(
                "at t = {at:.3} s the page says cycle {} ({clock}), expected {said}",
                s["cycle"]
            ));
        }
    }
    for (at, swing) in [(hit_time, true), (0.05 * period, false)] {
        drv.exec(
            "window.sdmpView.seek(arguments[0]); return null;",
            json!([at]),
        )?;
        let s = drv.exec("return window.sdmpView.state();", json!([]))?;
        if s["swing"].as_bool() != Some(swing) {
            return Err(format!(
                "at t = {at:.3} s the page says swing {}, expected {swing}",
                s["swing"]
            ));
        }
    }
    Ok(())
}
