//! The 3-D page of a sweep (`sdmp-sweep view`, `--view`): one self-contained HTML file
//! that opens from disk with no network and no server.
//!
//! The page is `view/view.html` with `view/view.css`, `view/view.js` (hand-written, no
//! library) and the data inlined. Every point it draws is computed here, in f64, by the
//! arm's forward kinematics ([`Arm::frames`], [`Arm::joint_frames`]); the JavaScript only
//! projects and draws. Per target the data hold: the frame times; per frame the stick
//! figure's points (every link origin of the URDF chain, base to tip, coincident
//! neighbours merged; for a chain without URDF links the base, the joint origins and the
//! tip), the last point being the tip; the joint angles and velocities; the closest
//! approach (frame, time, point); the ball or box; the demonstrations' and the top
//! candidates' tip paths; the measures panel's rows. A flying ball (issue 22) adds its
//! centre at every frame time drawn (`target.track`: the page flies the ball in step
//! with the arm and dashes its track), and a strike's hit adds `hit.strike` (the hit
//! time between samples, the tip and the racket's normal then, the wanted normal, the
//! ball's centre then) and the panel rows hit time, racket speed and normal error; a
//! ball at rest keeps exactly the data it had. A rhythmic gait over a step-over obstacle
//! ([`Scene::Step`], [`step`]) adds its cycles, its swing samples and the heel per frame,
//! and draws the ground and the obstacle. Numbers are rounded (positions to
//! 0.1 mm, angles to 1e-4 rad, velocities to 1e-3 rad/s), which keeps a 7-DoF,
//! 1000-sample motion at a few hundred kB.
//!
//! **Camera** (the page's projection, [`project`]): orthographic, z up. With yaw `ψ`,
//! pitch `θ`, scale `s` (px/m), centre `c` and a canvas of `W x H` CSS pixels, a point
//! `p` is drawn at
//!
//! ```text
//! right = (-sin ψ, cos ψ, 0),   up = (-sin θ cos ψ, -sin θ sin ψ, cos θ),
//! px = W/2 + s (p - c)·right,   py = H/2 - s (p - c)·up.
//! ```
//!
//! Front view: `ψ = 0, θ = 0` (looking along -x); side: `ψ = -90°, θ = 0` (x to the
//! right); top: `ψ = -90°, θ = 90°` (x right, y up). `window.sdmpView.state()` reports
//! the camera, the time, the frame and the tip's pixel, so a test can check the drawing
//! against this formula.

use std::path::Path;

use serde_json::{json, Value};

use crate::arm::Arm;
use crate::measure::{racket_normal, Measures, Motion};
use crate::task::ball::DEFAULT_RACKET_AXIS;
use crate::task::{Ball, Outcome, Target};
use crate::{Error, Result};

pub mod step;

pub use step::StepScene;

const HTML: &str = include_str!("view/view.html");
const CSS: &str = include_str!("view/view.css");
const JS: &str = include_str!("view/view.js");

/// Frames kept per motion at most (longer motions are strided; the closest-approach
/// sample is always kept).
pub const MAX_FRAMES: usize = 2000;
/// Points kept per faded path (demonstrations, top candidates).
pub const PATH_POINTS: usize = 200;

/// What a target's motion is drawn against.
#[derive(Debug, Clone)]
pub enum Scene {
    /// A discrete task: a ball (at rest, flying, a strike) or an obstacle.
    Task(Target),
    /// A rhythmic gait over a step-over obstacle ([`step`]).
    Step(StepScene),
}

impl From<Target> for Scene {
    fn from(t: Target) -> Scene {
        Scene::Task(t)
    }
}

/// One target's part of the page.
#[derive(Debug, Clone)]
pub struct ViewTarget {
    /// The selector's label.
    pub label: String,
    /// What the motion is drawn against.
    pub target: Scene,
    /// The best motion (joints in the arm's order).
    pub best: Motion,
    /// The other distinct candidates, best first, with a label each.
    pub top: Vec<(String, Motion)>,
    /// The demonstrations' motions in the same situation.
    pub demos: Vec<Motion>,
    /// The measures panel: `(name, value)` rows, already formatted.
    pub measures: Vec<(String, String)>,
}

/// The page's camera (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Yaw ψ about z, rad.
    pub yaw: f64,
    /// Pitch θ (elevation), rad.
    pub pitch: f64,
    /// Pixels per metre.
    pub scale: f64,
    /// The point at the canvas centre, m.
    pub center: [f64; 3],
    /// Canvas width, CSS px.
    pub width: f64,
    /// Canvas height, CSS px.
    pub height: f64,
}

/// Where the page draws `p` under `cam`, in CSS pixels from the canvas's top left.
pub fn project(cam: &Camera, p: [f64; 3]) -> [f64; 2] {
    let (sy, cy) = cam.yaw.sin_cos();
    let (sp, cp) = cam.pitch.sin_cos();
    let d = [
        p[0] - cam.center[0],
        p[1] - cam.center[1],
        p[2] - cam.center[2],
    ];
    let right = -sy * d[0] + cy * d[1];
    let up = -sp * cy * d[0] - sp * sy * d[1] + cp * d[2];
    [
        cam.width / 2.0 + cam.scale * right,
        cam.height / 2.0 - cam.scale * up,
    ]
}

/// `x` rounded to `decimals` places, never `-0`.
fn round(x: f64, scale: f64) -> f64 {
    if !x.is_finite() {
        return 0.0;
    }
    (x * scale).round() / scale + 0.0
}

fn rounded(v: impl IntoIterator<Item = f64>, scale: f64) -> Value {
    Value::from(v.into_iter().map(|x| round(x, scale)).collect::<Vec<f64>>())
}

const MM10: f64 = 1e4;

/// The stick figure of `arm` at posture `q`: the points drawn, base to tip (module
/// docs); `keep` selects the link origins (see [`stick_links`]).
pub fn stick_points(arm: &Arm, q: &[f64], keep: &[usize]) -> Vec<[f64; 3]> {
    let frames = arm.frames(q);
    if frames.len() <= 1 || keep.is_empty() {
        let z = arm.joint_frames(q);
        let mut pts = Vec::with_capacity(z.len() + 1);
        if let Some(b) = frames.first() {
            let t = b.translation.vector;
            pts.push([t[0], t[1], t[2]]);
        }
        pts.extend(z.iter().map(|f| f.trans));
        return pts;
    }
    let mut pts: Vec<[f64; 3]> = keep
        .iter()
        .map(|&i| {
            let t = frames[i].translation.vector;
            [t[0], t[1], t[2]]
        })
        .collect();
    // The tip is the tip link's origin, which is the last link; the FK's own tip keeps
    // the figure's end exactly on the path the measures used.
    if let Some(last) = pts.last_mut() {
        *last = arm.fk(q).tip;
    }
    pts
}

/// The link origins the stick figure keeps: every link whose origin does not coincide
/// with the one kept before it, at a generic posture (coincidence is posture-free: a
/// revolute joint turns about its own origin). Empty for a chain without URDF links.
pub fn stick_links(arm: &Arm) -> Vec<usize> {
    let q: Vec<f64> = (0..arm.dof())
        .map(|i| {
            let (lo, hi) = arm.limits()[i];
            let g = 0.37 + 0.11 * i as f64;
            if lo.is_finite() && hi.is_finite() {
                lo + (hi - lo) * 0.5 * (1.0 + g.sin())
            } else {
                g
            }
        })
        .collect();
    let frames = arm.frames(&q);
    if frames.len() <= 1 {
        return Vec::new();
    }
    let mut keep: Vec<usize> = Vec::new();
    for (i, f) in frames.iter().enumerate() {
        let p = f.translation.vector;
        let same = keep.last().is_some_and(|&j| {
            let r = frames[j].translation.vector;
            (p - r).norm() < 1e-9
        });
        if !same {
            keep.push(i);
        } else if i == frames.len() - 1 {
            // the tip link stays the last point
            if let Some(l) = keep.last_mut() {
                *l = i;
            }
        }
    }
    if keep.len() < 2 {
        keep.push(frames.len() - 1);
    }
    keep
}

/// The frames shown of a motion of `n` samples: every sample up to [`MAX_FRAMES`], else
/// a stride that keeps the first, the last and `must`.
fn frame_indices(n: usize, must: Option<usize>) -> Vec<usize> {
    if n <= MAX_FRAMES {
        return (0..n).collect();
    }
    let stride = n.div_ceil(MAX_FRAMES - 2).max(1);
    let mut ks: Vec<usize> = (0..n).step_by(stride).collect();
    if ks.last() != Some(&(n - 1)) {
        ks.push(n - 1);
    }
    if let Some(m) = must.filter(|&m| m < n) {
        if let Err(pos) = ks.binary_search(&m) {
            ks.insert(pos, m);
        }
    }
    ks
}

fn tip_path(m: &Motion) -> Value {
    let n = m.tip.len();
    let stride = n.div_ceil(PATH_POINTS).max(1);
    let mut ks: Vec<usize> = (0..n).step_by(stride).collect();
    if n > 0 && ks.last() != Some(&(n - 1)) {
        ks.push(n - 1);
    }
    rounded(ks.iter().flat_map(|&k| m.tip[k]), MM10)
}

/// The target's part of the data; a flying ball ([`Ball::track`]) adds `track`, its
/// centre at every frame time drawn (`times`, the motion's clock; `null` where a
/// predicted track has no position).
fn target_json(t: &Target, times: &[f64]) -> Value {
    match t {
        Target::Ball(b) => {
            let mut v = json!({
                "kind": "ball",
                "center": rounded(b.position, MM10),
                "radius": round(b.radius, 1e5),
            });
            if b.track.is_some() {
                let track: Vec<Value> = times
                    .iter()
                    .map(|&t| b.centre_at(t).map_or(Value::Null, |c| rounded(c, MM10)))
                    .collect();
                v["track"] = Value::from(track);
            }
            v
        }
        Target::Obstacle(o) => json!({
            "kind": "obstacle",
            "min": rounded(o.footprint_min, MM10),
            "max": rounded(o.footprint_max, MM10),
            "floor": round(o.floor, MM10),
            "height": round(o.height, MM10),
            "margin": round(o.margin, MM10),
        }),
    }
}

/// A strike's hit ([`Ball::is_strike`]) for the page: the hit time (between samples),
/// the tip then, the racket's normal then (unit; [`racket_normal`] of the segment's two
/// samples, interpolated as the measures do), the wanted normal and its tolerance when
/// the ball asks for one (else `null`), and the ball's centre then (`ball_at_hit`).
fn strike_json(arm: &Arm, b: &Ball, m: &Motion, o: &Outcome, k: usize) -> Value {
    let tr = &m.trajectory;
    let (w, k1) = crate::measure::hit_segment(tr, k, o.time);
    let lerp = |a: [f64; 3], c: [f64; 3]| -> [f64; 3] {
        std::array::from_fn(|i| a[i] + w * (c[i] - a[i]))
    };
    let axis = b.racket.map_or(DEFAULT_RACKET_AXIS, |r| r.axis);
    let n = |k: usize| racket_normal(arm, tr.position(k), axis);
    let normal = lerp(n(k), n(k1));
    let len = normal.iter().map(|x| x * x).sum::<f64>().sqrt();
    let unit = normal.map(|x| if len > 0.0 { x / len } else { 0.0 });
    let time = if o.time.is_finite() { o.time } else { tr.t[k] };
    json!({
        "time": round(time - tr.t[0], 1e6),
        "tip": rounded(lerp(m.tip[k], m.tip[k1]), MM10),
        "normal": rounded(unit, 1e4),
        "wanted": b.racket.map_or(Value::Null, |r| rounded(r.normal, 1e4)),
        "tolerance": b.racket.map_or(Value::Null, |r| Value::from(round(r.tolerance_deg, 1e3))),
        "ball": b.centre_at(time).map_or(Value::Null, |c| rounded(c, MM10)),
    })
}

/// The measures panel's rows of a strike that the caller's rows lack: the hit time, the
/// racket's speed and the normal's error at the hit ([`Measures`]), each when present.
fn strike_rows(arm: &Arm, vt: &ViewTarget) -> Vec<(String, String)> {
    let Scene::Task(task @ Target::Ball(b)) = &vt.target else {
        return Vec::new();
    };
    if !b.is_strike() {
        return Vec::new();
    }
    let ms = Measures::of_motion(Some(&vt.best), arm, task, f64::NAN);
    let mut rows = Vec::new();
    if let Some(Some(t)) = ms.hit_time {
        rows.push(("hit time".to_string(), format!("{t:.3} s")));
    }
    if let Some(Some(v)) = ms.racket_speed {
        rows.push(("racket speed".to_string(), format!("{v:.2} m/s")));
    }
    if let (Some(Some(e)), Some(r)) = (ms.normal_error_deg, b.racket) {
        let tol = r.tolerance_deg;
        rows.push(("normal error".to_string(), format!("{e:.1}° (≤ {tol}°)")));
    }
    rows.retain(|(name, _)| vt.measures.iter().all(|(n, _)| n != name));
    rows
}

fn motion_json(arm: &Arm, keep: &[usize], vt: &ViewTarget) -> Result<Value> {
    let m = &vt.best;
    let tr = &m.trajectory;
    let (n, d) = (tr.len(), tr.dofs());
    if n == 0 || d != arm.dof() || m.tip.len() != n || m.elbow.len() != n {
        return Err(Error::invalid(
            "view",
            format!(
                "{}: the motion has {n} samples of {d} joints (arm: {} joints)",
                vt.label,
                arm.dof()
            ),
        ));
    }
    if let Scene::Step(st) = &vt.target {
        if st.heel.len() != n || st.swing.len() != n {
            return Err(Error::invalid(
                "view",
                format!(
                    "{}: the step scene does not match the motion's {n} samples",
                    vt.label
                ),
            ));
        }
    }
    // The marked sample: the task's closest approach, or the gait's lowest pass.
    let (hit, outcome) = match &vt.target {
        Scene::Task(t) => {
            let o = t.evaluate(&tr.t, &m.elbow, &m.tip);
            let k = o.index.filter(|&k| k < n);
            (k.map(|k| (k, m.tip[k], o.measure)), Some((t, o)))
        }
        Scene::Step(st) => (
            step::hit(st)
                .filter(|&(k, _)| k < n)
                .map(|(k, p)| (k, p, st.clearance.clearance)),
            None,
        ),
    };
    let ks = frame_indices(n, hit.map(|h| h.0));
    let mut points = Vec::new();
    let mut count = 0;
    for &k in &ks {
        let pts = stick_points(arm, tr.position(k), keep);
        count = pts.len();
        points.extend(pts.into_iter().flatten());
    }
    let t0 = tr.t[0];
    let hit_json = match hit {
        Some((k, point, measure)) => {
            let frame = ks.binary_search(&k).unwrap_or(0);
            let mut h = json!({
                "frame": frame,
                "time": round(tr.t[k] - t0, 1e6),
                "point": rounded(point, MM10),
                "elbow": rounded(m.elbow[k], MM10),
                "measure": round(measure, 1e6),
            });
            if let Some((Target::Ball(b), o)) = &outcome {
                if b.is_strike() {
                    h["strike"] = strike_json(arm, b, m, o, k);
                }
            }
            h
        }
        None => Value::Null,
    };
    let times: Vec<f64> = ks.iter().map(|&k| tr.t[k]).collect();
    let mut measures = vt.measures.clone();
    measures.extend(strike_rows(arm, vt));
    let target = match &vt.target {
        Scene::Task(t) => target_json(t, &times),
        Scene::Step(st) => step::target_json(st, step::reach(st, &m.tip)),
    };
    let mut out = json!({
        "label": vt.label,
        "target": target,
        "times": rounded(ks.iter().map(|&k| tr.t[k] - t0), 1e6),
        "pointCount": count,
        "points": rounded(points, MM10),
        "q": rounded(ks.iter().flat_map(|&k| tr.position(k).to_vec()), 1e4),
        "qd": rounded(ks.iter().flat_map(|&k| tr.velocities[k * d..(k + 1) * d].to_vec()), 1e3),
        "hit": hit_json,
        "demos": vt.demos.iter().map(tip_path).collect::<Vec<_>>(),
        "top": vt.top.iter().map(|(l, m)| json!({"label": l, "tip": tip_path(m)})).collect::<Vec<_>>(),
        "measures": measures.iter().map(|(a, b)| json!([a, b])).collect::<Vec<_>>(),
    });
    if let Scene::Step(st) = &vt.target {
        for (k, v) in step::fields(st, &tr.t, &ks) {
            out[k] = v;
        }
    }
    Ok(out)
}

/// The page's data object (what the HTML embeds).
pub fn page_data(arm: &Arm, targets: &[ViewTarget]) -> Result<Value> {
    if targets.is_empty() {
        return Err(Error::invalid("view", "no target to show"));
    }
    let keep = stick_links(arm);
    let names = arm.link_names();
    let points: Vec<&str> = if keep.is_empty() {
        Vec::new()
    } else {
        keep.iter().map(|&i| names[i]).collect()
    };
    let limits: Vec<Value> = arm
        .limits()
        .iter()
        .map(|&(lo, hi)| {
            let f = |x: f64| {
                if x.is_finite() {
                    Value::from(round(x, 1e4))
                } else {
                    Value::Null
                }
            };
            json!([f(lo), f(hi)])
        })
        .collect();
    let ts = targets
        .iter()
        .map(|t| motion_json(arm, &keep, t))
        .collect::<Result<Vec<_>>>()?;
    Ok(json!({
        "format": 1,
        "arm": {
            "name": arm.name(),
            "joints": arm.joint_names(),
            "limits": limits,
            "links": points,
            "elbow": arm.elbow_joint(),
        },
        "targets": ts,
    }))
}

/// The page: [`page_data`] inlined into the HTML with its style and script.
pub fn page(arm: &Arm, targets: &[ViewTarget]) -> Result<String> {
    let data = serde_json::to_string(&page_data(arm, targets)?)
        .map_err(|e| Error::invalid("view", format!("could not serialise: {e}")))?;
    // Inside <script>, `</` could end the element early.
    let data = data.replace("</", "<\\/");
    let title = match targets {
        [one] => format!("sdmp: {}", one.label),
        _ => format!("sdmp: {} targets", targets.len()),
    };
    Ok(HTML
        .replace("/*SDMP_CSS*/", CSS)
        .replace("SDMP_TITLE", &html_escape(&title))
        .replace("/*SDMP_JS*/", JS)
        .replace("\"SDMP_DATA\"", &data))
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// `text` with every path in it cut to its file name, for what the page displays (a
/// page is shared; the working folder it was made in is nobody's business): a word that
/// holds a `/` or `\\` (brackets, quotes and punctuation around it kept) becomes its last
/// component, so `learned from /home/u/demos/swing` reads `learned from swing` and
/// `built-in arm4 (examples/arm4.urdf)` reads `built-in arm4 (arm4.urdf)`.
pub fn file_names(text: &str) -> String {
    let edge = |c: char| "()[]{}`'\",;:".contains(c);
    let mut out = String::with_capacity(text.len());
    for word in text.split_inclusive(char::is_whitespace) {
        let body = word.trim_end_matches(char::is_whitespace);
        let start = body.len() - body.trim_start_matches(edge).len();
        let end = body.trim_end_matches(edge).len().max(start);
        let core = &body[start..end];
        if core.contains(['/', '\\']) {
            let name = core
                .split(['/', '\\'])
                .rfind(|c| !c.is_empty())
                .unwrap_or(core);
            out.push_str(&body[..start]);
            out.push_str(name);
            out.push_str(&word[end..]);
        } else {
            out.push_str(word);
        }
    }
    out
}

/// Writes [`page`] to `path` atomically ([`crate::io::atomic`]; `-`: stdout).
pub fn write(path: impl AsRef<Path>, arm: &Arm, targets: &[ViewTarget]) -> Result<()> {
    crate::io::atomic::write_bytes(path.as_ref(), page(arm, targets)?.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn displayed_paths_are_cut_to_file_names() {
        assert_eq!(
            file_names("learned from /home/u/demos/swing"),
            "learned from swing"
        );
        assert_eq!(
            file_names("learned from the built-in `swing` set (/w/examples/demos/swing/)"),
            "learned from the built-in `swing` set (swing)"
        );
        assert_eq!(
            file_names("/w/arm7.urdf (base -> tool0)"),
            "arm7.urdf (base -> tool0)"
        );
        assert_eq!(file_names("C:\\data\\model.json"), "model.json");
        assert_eq!(file_names("built-in arm4"), "built-in arm4");
    }

    #[test]
    fn projection_views() {
        let mut cam = Camera {
            yaw: -std::f64::consts::FRAC_PI_2,
            pitch: 0.0,
            scale: 100.0,
            center: [0.0; 3],
            width: 400.0,
            height: 300.0,
        };
        // side view: x to the right, z up
        let p = project(&cam, [1.0, 0.5, 0.25]);
        assert!(
            (p[0] - 300.0).abs() < 1e-9 && (p[1] - 125.0).abs() < 1e-9,
            "{p:?}"
        );
        cam.pitch = std::f64::consts::FRAC_PI_2;
        // top view: x right, y up
        let p = project(&cam, [1.0, 0.5, 0.25]);
        assert!(
            (p[0] - 300.0).abs() < 1e-9 && (p[1] - 100.0).abs() < 1e-9,
            "{p:?}"
        );
    }

    #[test]
    fn stick_figure_ends_at_the_tip_and_holds_every_link() {
        let arm = Arm::builtin();
        let keep = stick_links(&arm);
        assert!(keep.len() >= 3, "{keep:?} of {:?}", arm.link_names());
        let q = [0.3, 0.2, -0.1, 0.9];
        let pts = stick_points(&arm, &q, &keep);
        assert_eq!(*pts.last().unwrap(), arm.fk(&q).tip);
        // the elbow point is on the figure (the upper arm is drawn)
        let e = arm.fk(&q).elbow;
        assert!(pts
            .iter()
            .any(|p| (0..3).all(|i| (p[i] - e[i]).abs() < 1e-12)));
        assert_eq!(round(-0.00001, 1e4).to_string(), "0");
    }

    #[test]
    fn frames_keep_the_hit() {
        assert_eq!(frame_indices(5, Some(2)), vec![0, 1, 2, 3, 4]);
        let ks = frame_indices(10_001, Some(4_321));
        assert!(ks.len() <= MAX_FRAMES + 1 && ks.contains(&4_321) && ks[ks.len() - 1] == 10_000);
        assert!(ks.windows(2).all(|w| w[0] < w[1]));
    }
}
