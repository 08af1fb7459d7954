//! The virtual demonstrator: writes the two built-in demonstration sets of the built-in
//! arm (`examples/arm4.urdf`) into `examples/demos/swing/` and `examples/demos/reach/`.
//!
//! ```text
//! cargo run --release --example make_demos [-- OUT_DIR] [--check]
//! ```
//!
//! Deterministic (a seeded xorshift, no external RNG). Every demonstration is a joint path
//!
//! ```text
//! q(u) = q_s + (q_e - q_s) m(u) + (q_v - q_s - (q_e - q_s) m(u_v)) b(u) + n(u),   u = t / T
//! ```
//!
//! with the minimum-jerk profile `m(u) = 10u^3 - 15u^4 + 6u^5`, a via-point bump
//! `b(u) = (u/u_v)^a ((1-u)/(1-u_v))^c` (`a = 4`, `c = a (1-u_v)/u_v`, so `b(u_v) = 1`
//! is its peak and `b` starts and ends with zero velocity and acceleration), the
//! via posture `q_v` from position IK at the via point (seeded and null-space-pulled
//! toward the unbent path at `u_v`), and a small smooth noise `n(u)` (three random sine
//! modes of at most 1.5 mrad per joint, shaped by `16 u^2 (1-u)^2` and cancelled at `u_v`
//! so the via point itself is exact). Durations vary, so learning has to align them.
//! Every file has the same number of samples (301), so the sample rate is 301/T.
//!
//! * **swing**: 15 forehand swings from one backswing posture to one follow-through
//!   posture; each passes the racket centre through a different ball on the hitting
//!   region at `u_v = 0.55`: a 5 x 3 jittered grid of offsets on the design plane
//!   `x = 0.42`, `y in [-0.51, -0.17]`, `z in [-0.35, 0.03]` goes through the first-order
//!   IK; the elbow swivel bends the balls actually passed off that plane, so the
//!   manifest's `hitting_region` is their bounding box (about x 0.35..0.42,
//!   y -0.49..-0.19, z -0.31..-0.02).
//! * **reach**: 15 reaches from one start posture to one goal posture over a box with a
//!   fixed footprint and 15 heights spread evenly over `[-0.50, -0.20]`; the via point
//!   (u = 0.5) is one lift above each box top over the footprint centre, the smallest lift
//!   with which every demonstration's forearm clears its box by twice the manifest's
//!   margin plus 1 cm.
//!
//! `--check` learns an SDMP from each written set with the learner's defaults and prints
//! the singular values, the chosen J, and each demo's own-style rollout measure.

use sdmp::arm::{ik, Arm};
use sdmp::task::{obstacle, Ball, Obstacle, Target};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const SAMPLES: usize = 301;
const SEED: u64 = 0x5d3e_2026_0001;

struct XorShift(u64);
impl XorShift {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

fn min_jerk(u: f64) -> f64 {
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

fn bump(u: f64, uv: f64) -> f64 {
    if u <= 0.0 || u >= 1.0 {
        return 0.0;
    }
    let a = 4.0;
    let c = a * (1.0 - uv) / uv;
    (u / uv).powf(a) * ((1.0 - u) / (1.0 - uv)).powf(c)
}

/// Samples `(t, q)` of one demonstration.
type Rows = Vec<(f64, Vec<f64>)>;

/// One planned demonstration.
struct Plan {
    qs: Vec<f64>,
    qe: Vec<f64>,
    qv: Vec<f64>,
    uv: f64,
    duration: f64,
    /// noise[d][m] amplitude of mode m+1 of joint d.
    noise: Vec<[f64; 3]>,
}

impl Plan {
    fn at(&self, u: f64) -> Vec<f64> {
        let n = self.qs.len();
        let base = |u: f64, d: usize| self.qs[d] + (self.qe[d] - self.qs[d]) * min_jerk(u);
        let noise = |u: f64, d: usize| {
            let shape = 16.0 * u * u * (1.0 - u) * (1.0 - u);
            (0..3)
                .map(|m| self.noise[d][m] * ((m + 1) as f64 * std::f64::consts::PI * u).sin())
                .sum::<f64>()
                * shape
        };
        let b = bump(u, self.uv);
        (0..n)
            .map(|d| {
                base(u, d) + (self.qv[d] - base(self.uv, d)) * b + noise(u, d)
                    - noise(self.uv, d) * b
            })
            .collect()
    }

    fn samples(&self) -> Vec<(f64, Vec<f64>)> {
        (0..SAMPLES)
            .map(|k| {
                let u = k as f64 / (SAMPLES - 1) as f64;
                (u * self.duration, self.at(u))
            })
            .collect()
    }
}

fn random_noise(rng: &mut XorShift, dof: usize) -> Vec<[f64; 3]> {
    (0..dof)
        .map(|_| {
            [
                rng.range(-1.5e-3, 1.5e-3),
                rng.range(-1.0e-3, 1.0e-3),
                rng.range(-0.5e-3, 0.5e-3),
            ]
        })
        .collect()
}

fn write_csv(path: &Path, names: &[String], rows: &[(f64, Vec<f64>)]) -> std::io::Result<()> {
    let mut s = String::from("t");
    for n in names {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for (t, q) in rows {
        write!(s, "{t:.6}").unwrap();
        for v in q {
            write!(s, ",{v:.7}").unwrap();
        }
        s.push('\n');
    }
    std::fs::write(path, s)
}

fn r4(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

fn vec_json(v: &[f64]) -> String {
    format!(
        "[{}]",
        v.iter()
            .map(|x| format!("{}", r4(*x)))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

// ---------------------------------------------------------------- via postures

/// First-order IK around a centre posture: `q_v(delta) = q_c + (J^+ + n w^T) delta`, where
/// `J^+` is the pseudo-inverse of the position Jacobian at `q_c` restricted to the varied
/// directions, `n` the unit null-space direction of `J` (the elbow's swivel about the
/// shoulder-tip line; the elbow angle itself stays; sign: its largest component is
/// positive), and `w` the demonstrator's
/// habit of swivelling the elbow with the target (radians of swivel per metre).
/// Being affine in `delta`, it keeps the demonstration set exactly low-rank, as the
/// paper's styles presume; the via point actually passed is `fk(q_v)` (what the
/// manifest records); the map is first order (and the swivel a first-order null motion),
/// so that point drifts from `centre + delta` by a few centimetres at the region's corners.
struct ViaMap {
    qc: Vec<f64>,
    /// columns: one per varied direction
    cols: Vec<Vec<f64>>,
}

impl ViaMap {
    fn new(
        arm: &Arm,
        centre: [f64; 3],
        seed: &[f64],
        dirs: &[[f64; 3]],
        swivel: &[f64],
    ) -> Result<ViaMap, String> {
        let qc = ik::position_ik(arm, centre, seed, seed, &Default::default())
            .map_err(|e| e.to_string())?;
        let j = arm.position_jacobian(&qc);
        let jjt = &j * j.transpose();
        let pinv = j.transpose()
            * jjt
                .try_inverse()
                .ok_or("singular Jacobian at the centre posture")?;
        // Null-space direction: the largest column of the projector I - J^+ J (rank 1 for
        // a 4-DoF arm), normalised, its largest component made positive.
        let proj = nalgebra::DMatrix::<f64>::identity(4, 4) - &pinv * &j;
        let best = (0..4)
            .max_by(|&a, &b| proj[(a, a)].total_cmp(&proj[(b, b)]))
            .unwrap();
        let mut n: Vec<f64> = (0..4).map(|i| proj[(i, best)]).collect();
        let norm = n.iter().map(|v| v * v).sum::<f64>().sqrt();
        let big = n
            .iter()
            .copied()
            .max_by(|a, b| a.abs().total_cmp(&b.abs()))
            .unwrap();
        n.iter_mut().for_each(|v| *v *= big.signum() / norm);
        let a: Vec<Vec<f64>> = dirs
            .iter()
            .map(|d| {
                (0..4)
                    .map(|i| (0..3).map(|r| pinv[(i, r)] * d[r]).sum::<f64>())
                    .collect()
            })
            .collect();
        let cols = a
            .iter()
            .zip(swivel)
            .map(|(c, wk)| (0..4).map(|i| c[i] + n[i] * wk).collect())
            .collect();
        Ok(ViaMap { qc, cols })
    }

    fn at(&self, delta: &[f64]) -> Vec<f64> {
        (0..self.qc.len())
            .map(|i| {
                self.qc[i]
                    + self
                        .cols
                        .iter()
                        .zip(delta)
                        .map(|(c, d)| c[i] * d)
                        .sum::<f64>()
            })
            .collect()
    }
}

fn unbent(qs: &[f64], qe: &[f64], u: f64) -> Vec<f64> {
    qs.iter()
        .zip(qe)
        .map(|(a, b)| a + (b - a) * min_jerk(u))
        .collect()
}

// ---------------------------------------------------------------- swing

/// Backswing posture (flexion, abduction, rotation, elbow), rad.
pub const SWING_START: [f64; 4] = [-0.10, 0.80, -0.70, 1.10];
/// Follow-through posture.
pub const SWING_END: [f64; 4] = [1.00, 0.50, 0.65, 1.60];
const SWING_UV: f64 = 0.55;
const HIT_X: f64 = 0.42;
const HIT_Y: [f64; 2] = [-0.51, -0.17];
/// Elbow swivel per metre of ball displacement in y and z (rad/m).
const SWING_SWIVEL: [f64; 2] = [1.5, -3.0];
const HIT_Z: [f64; 2] = [-0.35, 0.03];

fn make_swing(arm: &Arm, dir: &Path, rng: &mut XorShift) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let names: Vec<String> = arm.joint_names().to_vec();
    let centre = [
        HIT_X,
        (HIT_Y[0] + HIT_Y[1]) / 2.0,
        (HIT_Z[0] + HIT_Z[1]) / 2.0,
    ];
    let via = ViaMap::new(
        arm,
        centre,
        &unbent(&SWING_START, &SWING_END, SWING_UV),
        &[[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        &SWING_SWIVEL,
    )
    .map_err(|e| format!("swing centre: {e}"))?;
    let mut entries = Vec::new();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let (ny, nz) = (5, 3);
    for m in 0..15 {
        let (iy, iz) = (m % ny, m / ny);
        let y = HIT_Y[0] + (HIT_Y[1] - HIT_Y[0]) * (iy as f64 + rng.range(0.2, 0.8)) / ny as f64;
        let z = HIT_Z[0] + (HIT_Z[1] - HIT_Z[0]) * (iz as f64 + rng.range(0.2, 0.8)) / nz as f64;
        let duration = r4(rng.range(0.60, 0.90));
        let qv = via.at(&[y - centre[1], z - centre[2]]);
        let ball = arm.fk(&qv).tip;
        for a in 0..3 {
            lo[a] = lo[a].min(ball[a]);
            hi[a] = hi[a].max(ball[a]);
        }
        let plan = Plan {
            qs: SWING_START.to_vec(),
            qe: SWING_END.to_vec(),
            qv,
            uv: SWING_UV,
            duration,
            noise: random_noise(rng, 4),
        };
        let rows = plan.samples();
        let margin = rows
            .iter()
            .map(|(_, q)| arm.limit_margin(q))
            .fold(f64::INFINITY, f64::min);
        if margin < 0.05 {
            return Err(format!(
                "swing {}: joint-limit margin {margin:.3} rad",
                m + 1
            ));
        }
        let file = format!("swing{:02}.csv", m + 1);
        write_csv(&dir.join(&file), &names, &rows).map_err(|e| e.to_string())?;
        entries.push(format!(
            "    {{\"file\": \"{file}\", \"ball\": {}, \"duration\": {duration}, \"hit_time\": {}, \"limit_margin\": {}}}",
            vec_json(&ball),
            r4(SWING_UV * duration),
            r4(margin)
        ));
    }
    let manifest = format!(
        "{{\n  \"task\": \"swing\",\n  \"arm\": \"examples/arm4.urdf\",\n  \"description\": \"forehand swings from one backswing to one follow-through posture, each through a different ball (via point at phase u = {SWING_UV} of the motion)\",\n  \"seed\": {SEED},\n  \"samples_per_demo\": {SAMPLES},\n  \"start_posture\": {},\n  \"end_posture\": {},\n  \"hitting_region\": {{\"min\": {}, \"max\": {}}},\n  \"design_grid\": {{\"x\": {HIT_X}, \"y\": {}, \"z\": {}, \"note\": \"5 x 3 jittered grid of ball offsets fed to the first-order IK; the balls actually passed (listed) spread over hitting_region\"}},\n  \"demos\": [\n{}\n  ]\n}}\n",
        vec_json(&SWING_START),
        vec_json(&SWING_END),
        vec_json(&lo),
        vec_json(&hi),
        vec_json(&HIT_Y),
        vec_json(&HIT_Z),
        entries.join(",\n")
    );
    std::fs::write(dir.join("manifest.json"), manifest).map_err(|e| e.to_string())
}

// ---------------------------------------------------------------- reach

/// Start posture of the reaches (hand low on the right).
pub const REACH_START: [f64; 4] = [-0.10, 0.56, -0.26, 0.52];
/// Goal posture (hand in front, to the left).
pub const REACH_GOAL: [f64; 4] = [0.63, 0.16, 0.63, 0.66];
const REACH_UV: f64 = 0.5;
const FOOT_MIN: [f64; 2] = [0.29, -0.26];
const FOOT_MAX: [f64; 2] = [0.41, -0.10];
const HEIGHTS: [f64; 2] = [-0.50, -0.20];
const REACH_MARGIN: f64 = 0.02;
/// Elbow swivel per metre of obstacle height (rad/m).
const REACH_SWIVEL: f64 = -1.0;

fn clearance_of(arm: &Arm, o: &Obstacle, rows: &[(f64, Vec<f64>)]) -> f64 {
    let times: Vec<f64> = rows.iter().map(|r| r.0).collect();
    let poses: Vec<_> = rows.iter().map(|(_, q)| arm.fk(q)).collect();
    let elbow: Vec<[f64; 3]> = poses.iter().map(|p| p.elbow).collect();
    let tip: Vec<[f64; 3]> = poses.iter().map(|p| p.tip).collect();
    obstacle::clearance(o, &times, &elbow, &tip).clearance
}

fn make_reach(arm: &Arm, dir: &Path, rng: &mut XorShift) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let names: Vec<String> = arm.joint_names().to_vec();
    let hc = (HEIGHTS[0] + HEIGHTS[1]) / 2.0;
    let heights: Vec<f64> = (0..15)
        .map(|m| r4(HEIGHTS[0] + (HEIGHTS[1] - HEIGHTS[0]) * m as f64 / 14.0))
        .collect();
    let durations: Vec<f64> = (0..15).map(|_| r4(rng.range(0.80, 1.20))).collect();
    let noises: Vec<_> = (0..15).map(|_| random_noise(rng, 4)).collect();
    let obstacle_of = |h: f64| Obstacle {
        height: h,
        floor: obstacle::DEFAULT_FLOOR,
        footprint_min: FOOT_MIN,
        footprint_max: FOOT_MAX,
        margin: REACH_MARGIN,
    };
    // One lift (via point above the box top) for every height, the smallest that clears
    // every box by 2 * margin + 1 cm.
    let centre_xy = [
        (FOOT_MIN[0] + FOOT_MAX[0]) / 2.0,
        (FOOT_MIN[1] + FOOT_MAX[1]) / 2.0,
    ];
    let mut lift = 0.06;
    let (via, plans) = loop {
        let via = ViaMap::new(
            arm,
            [centre_xy[0], centre_xy[1], hc + lift],
            &unbent(&REACH_START, &REACH_GOAL, REACH_UV),
            &[[0.0, 0.0, 1.0]],
            &[REACH_SWIVEL],
        )
        .map_err(|e| format!("reach centre: {e}"))?;
        let plans: Vec<(Rows, f64)> = (0..15)
            .map(|m| {
                let plan = Plan {
                    qs: REACH_START.to_vec(),
                    qe: REACH_GOAL.to_vec(),
                    qv: via.at(&[heights[m] - hc]),
                    uv: REACH_UV,
                    duration: durations[m],
                    noise: noises[m].clone(),
                };
                let rows = plan.samples();
                let c = clearance_of(arm, &obstacle_of(heights[m]), &rows);
                (rows, c)
            })
            .collect();
        if plans.iter().all(|(_, c)| *c >= 2.0 * REACH_MARGIN + 0.01) {
            break (via, plans);
        }
        lift += 0.005;
        if lift > 0.4 {
            return Err("reach: cannot clear the boxes".into());
        }
    };
    let _ = via;
    let mut entries = Vec::new();
    for (m, (rows, clear)) in plans.iter().enumerate() {
        let margin = rows
            .iter()
            .map(|(_, q)| arm.limit_margin(q))
            .fold(f64::INFINITY, f64::min);
        if margin < 0.05 {
            return Err(format!(
                "reach {}: joint-limit margin {margin:.3} rad",
                m + 1
            ));
        }
        let file = format!("reach{:02}.csv", m + 1);
        write_csv(&dir.join(&file), &names, rows).map_err(|e| e.to_string())?;
        entries.push(format!(
            "    {{\"file\": \"{file}\", \"height\": {}, \"footprint\": {{\"min\": {}, \"max\": {}}}, \"duration\": {}, \"clearance\": {}, \"limit_margin\": {}}}",
            heights[m],
            vec_json(&FOOT_MIN),
            vec_json(&FOOT_MAX),
            durations[m],
            r4(*clear),
            r4(margin)
        ));
    }
    let manifest = format!(
        "{{\n  \"task\": \"reach\",\n  \"arm\": \"examples/arm4.urdf\",\n  \"description\": \"reaches from one start to one goal posture over a box of 15 heights (via point {} m above the box top, over the footprint centre, at phase u = {REACH_UV})\",\n  \"seed\": {SEED},\n  \"samples_per_demo\": {SAMPLES},\n  \"start_posture\": {},\n  \"goal_posture\": {},\n  \"footprint\": {{\"min\": {}, \"max\": {}}},\n  \"height_range\": {},\n  \"margin\": {REACH_MARGIN},\n  \"demos\": [\n{}\n  ]\n}}\n",
        r4(lift),
        vec_json(&REACH_START),
        vec_json(&REACH_GOAL),
        vec_json(&FOOT_MIN),
        vec_json(&FOOT_MAX),
        vec_json(&HEIGHTS),
        entries.join(",\n")
    );
    std::fs::write(dir.join("manifest.json"), manifest).map_err(|e| e.to_string())
}

// ---------------------------------------------------------------- check

fn check(arm: &Arm, dir: &Path, targets: &[Target]) -> Result<(), String> {
    let demos = sdmp::io::demos::load(dir).map_err(|e| e.to_string())?;
    let (model, report) =
        sdmp::learn::learn(&demos, &Default::default()).map_err(|e| e.to_string())?;
    let sv = &report.singular_values;
    println!(
        "{}: J = {} (energy {:.5}); singular values {}",
        dir.display(),
        report.styles,
        report.energy,
        sv.iter()
            .map(|s| format!("{s:.4e}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    for (k, target) in targets.iter().enumerate() {
        let spec = sdmp::rollout::RolloutSpec::for_demo(&model, k).map_err(|e| e.to_string())?;
        let traj = sdmp::rollout::rollout(&model, &spec).map_err(|e| e.to_string())?;
        let poses: Vec<_> = (0..traj.len()).map(|i| arm.fk(traj.position(i))).collect();
        let elbow: Vec<[f64; 3]> = poses.iter().map(|p| p.elbow).collect();
        let tip: Vec<[f64; 3]> = poses.iter().map(|p| p.tip).collect();
        let out = target.evaluate(&traj.t, &elbow, &tip);
        println!(
            "  demo {:2}: {} measure {:.4} m at t = {:.3} s, met: {}",
            k + 1,
            target.kind(),
            out.measure,
            out.time,
            out.met
        );
    }
    Ok(())
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let check_after = args.iter().any(|a| a == "--check");
    let out = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/demos")));
    let arm = Arm::builtin();
    let mut rng = XorShift(SEED);
    make_swing(&arm, &out.join("swing"), &mut rng)?;
    make_reach(&arm, &out.join("reach"), &mut rng)?;
    println!("wrote {}/swing and {}/reach", out.display(), out.display());
    if check_after {
        let swing_targets = read_targets(&out.join("swing/manifest.json"));
        let reach_targets = read_targets(&out.join("reach/manifest.json"));
        check(&arm, &out.join("swing"), &swing_targets)?;
        check(&arm, &out.join("reach"), &reach_targets)?;
    }
    Ok(())
}

fn read_targets(manifest: &Path) -> Vec<Target> {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(manifest).unwrap()).unwrap();
    let margin = v["margin"].as_f64().unwrap_or(0.0);
    v["demos"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| {
            if let Some(b) = d["ball"].as_array() {
                let p: Vec<f64> = b.iter().map(|x| x.as_f64().unwrap()).collect();
                Target::Ball(Ball {
                    position: [p[0], p[1], p[2]],
                    radius: 0.01,
                    window: None,
                })
            } else {
                let f = |k: &str| -> [f64; 2] {
                    let a = d["footprint"][k].as_array().unwrap();
                    [a[0].as_f64().unwrap(), a[1].as_f64().unwrap()]
                };
                Target::Obstacle(Obstacle {
                    height: d["height"].as_f64().unwrap(),
                    floor: obstacle::DEFAULT_FLOOR,
                    footprint_min: f("min"),
                    footprint_max: f("max"),
                    margin,
                })
            }
        })
        .collect()
}
