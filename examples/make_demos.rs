//! The virtual demonstrator: writes the two built-in demonstration sets of the built-in
//! arm (`examples/arm4.urdf`) into `examples/demos/swing/` and `examples/demos/reach/`,
//! and a third set shaped like recorded strikes of a 7-DoF WAM (`examples/arm7.urdf`)
//! into `examples/demos/strikes/`.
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
//! * **strikes**: 34 table-tennis strikes in four recording sessions (9, 8, 9, 8) with
//!   different start postures, 500 Hz from `t = 0`, durations 0.36-0.94 s, named joint
//!   columns `wam_j1..wam_j7`. Latent factors: the ball (3-D, stratified over a region that
//!   shifts a little per session) and the tempo (duration, backswing length, timing). Each
//!   strike is, per joint, a stretched minimum-jerk profile through three via postures:
//!   rest at the session start -> rest at the backswing (phase `u_b`) -> the hit (phase
//!   `u_h`, velocity `1.875 (q_h - q_b) / (u_h - u_b)`, zero acceleration) -> rest at the
//!   follow-through `q_e = q_h + 0.8 v_h (1 - u_h) / 1.875` (quintic Hermite segments, C2).
//!   `q_h` and `q_b` come from position IK nearest a preferred posture that is affine in
//!   the latents (`min |q - r|^2` s.t. `tip(q) = p`, smooth in `p` and `r`), plus small
//!   per-strike jitter (<= 15 mrad) and smooth noise modes. The recorded values are
//!   encoder readings (white noise of half a count, quantised to the WAM's resolution,
//!   6 decimals); seven files carry one irregular interval (a dropped sample, two dropped
//!   samples, or a sample stamped 0.7 ms late). The manifest's `ball` of a strike is the
//!   racket position at its peak racket speed (`hit_time`); `hitting_region` bounds them.
//!   Next to it, the racket at the hit: `racket_velocity = J_pos(q_h) qdot_h` (m/s, base
//!   frame, `qdot` by a central difference of the planned path) and `racket_frame`, the
//!   tip frame's axes `R_tip e_x`, `R_tip e_y`, `R_tip e_z` in the base frame
//!   (`measure::racket_normal`; `z` is the normal of the default `racket_axis`).
//!   `STRIKES_DEBUG=1` prints each strike's plan instead of enforcing the checks.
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

// ---------------------------------------------------------------- strikes

/// Seed of the strikes set (its own stream, so swing/ and reach/ stay byte-identical).
const STRIKE_SEED: u64 = 0x5d3e_2026_0009;
/// Sample interval of the strikes (500 Hz).
const STRIKE_DT: f64 = 0.002;
/// Strikes per recording session.
const SESSION_SIZES: [usize; 4] = [9, 8, 9, 8];
/// Each session's start (ready) posture, as a joint offset from the backswing posture of
/// the region centre (rad), and a task offset of the racket from that backswing (m): the
/// sessions differ mostly in elbow swivel and wrist posture.
const SESSION_START_OFFSETS: [([f64; 7], [f64; 3]); 4] = [
    (
        [0.04, 0.0, -0.05, 0.0, 0.06, -0.04, 0.05],
        [-0.02, -0.01, -0.03],
    ),
    (
        [-0.08, 0.0, 0.12, 0.0, -0.10, 0.08, -0.12],
        [-0.03, 0.0, -0.04],
    ),
    (
        [0.10, 0.0, -0.22, 0.0, 0.25, 0.12, 0.20],
        [-0.01, -0.02, -0.05],
    ),
    (
        [-0.12, 0.0, 0.25, 0.0, -0.30, -0.15, -0.28],
        [-0.04, 0.01, -0.02],
    ),
];
/// Ball-region centre of each session (the ball machine was moved a little), m.
const SESSION_BALL_SHIFT: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [0.02, 0.03, -0.02],
    [-0.02, -0.04, 0.03],
    [0.01, 0.02, 0.02],
];
/// Centre of the design hitting region, m (world frame of examples/arm7.urdf).
const STRIKE_BALL_CENTRE: [f64; 3] = [0.72, -0.22, 1.02];
/// Half-widths of the design hitting region, m.
const STRIKE_BALL_HALF: [f64; 3] = [0.06, 0.12, 0.09];
/// Guessed hitting posture at the region centre (seed of the IK).
const STRIKE_HIT_GUESS: [f64; 7] = [-0.30, 0.55, 0.20, 1.35, 0.10, 0.45, 0.30];
/// The demonstrator's wrist cocking at the backswing, rad per metre of backswing.
const BACK_COCK: [f64; 7] = [0.0, 0.0, 0.0, 0.0, -0.6, -0.5, -0.8];
/// Swing direction in task space (back-right-low to front-left-high), normalised in use.
const SWING_DIR: [f64; 3] = [0.70, 0.60, 0.38];
/// Follow-through length relative to a mirrored swing (1: the second half of a minimum-jerk profile).
const FOLLOW: f64 = 0.8;
/// Velocity limits of examples/arm7.urdf, rad/s (the strikes stay under 80 % of them).
const ARM7_VELOCITY: [f64; 7] = [4.0, 4.0, 5.0, 5.0, 8.0, 8.0, 10.0];
/// Encoder resolution per joint, rad (4096 counts per motor turn over the WAM's gear ratios).
const ENCODER_RES: [f64; 7] = [
    3.65e-5, 5.43e-5, 5.43e-5, 8.52e-5, 1.58e-4, 1.58e-4, 1.03e-4,
];

/// Quintic Hermite segment with zero end accelerations: position at `s` in [0, 1] of a
/// segment of phase length `h` from `(p0, v0)` to `(p1, v1)` (velocities per unit phase).
fn hermite5(p0: f64, v0: f64, p1: f64, v1: f64, h: f64, s: f64) -> f64 {
    let (s2, s3) = (s * s, s * s * s);
    let (s4, s5) = (s3 * s, s3 * s2);
    let h0 = 1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5;
    let h1 = s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5;
    let h4 = -4.0 * s3 + 7.0 * s4 - 3.0 * s5;
    let h5 = 10.0 * s3 - 15.0 * s4 + 6.0 * s5;
    p0 * h0 + h * v0 * h1 + h * v1 * h4 + p1 * h5
}

/// Position IK nearest a preferred posture: the Gauss-Newton iteration of
/// `min |q - r|^2 s.t. tip(q) = target`, `q <- q + J^+ e + (I - J^+ J)(r - q)`; smooth in
/// `target` and `r`, so strikes built from it vary smoothly with their latent factors.
fn ik_near(arm: &Arm, target: [f64; 3], r: &[f64]) -> Result<Vec<f64>, String> {
    let n = arm.dof();
    let mut q = r.to_vec();
    for _ in 0..200 {
        let tip = arm.fk(&q).tip;
        let e = nalgebra::Vector3::new(target[0] - tip[0], target[1] - tip[1], target[2] - tip[2]);
        let j = arm.position_jacobian(&q);
        let inv = (&j * j.transpose())
            .try_inverse()
            .ok_or("singular Jacobian")?;
        let pinv = j.transpose() * inv;
        let proj = nalgebra::DMatrix::<f64>::identity(n, n) - &pinv * &j;
        let pull = nalgebra::DVector::from_iterator(n, (0..n).map(|i| r[i] - q[i]));
        let dq = &pinv * e + proj * pull;
        let m = dq.amax();
        let scale = if m > 0.3 { 0.3 / m } else { 1.0 };
        for i in 0..n {
            q[i] += scale * dq[i];
        }
        if e.norm() < 1e-11 && m < 1e-10 {
            return Ok(q);
        }
    }
    let tip = arm.fk(&q).tip;
    let err = (0..3)
        .map(|a| (tip[a] - target[a]).powi(2))
        .sum::<f64>()
        .sqrt();
    if err < 1e-8 {
        Ok(q)
    } else {
        Err(format!("IK to {target:?} left {err:.2e} m"))
    }
}

/// First-order map of task displacements to joint displacements at `q` (`J^+`, n x 3).
fn pinv_at(arm: &Arm, q: &[f64]) -> Result<nalgebra::DMatrix<f64>, String> {
    let j = arm.position_jacobian(q);
    let inv = (&j * j.transpose())
        .try_inverse()
        .ok_or("singular Jacobian")?;
    Ok(nalgebra::DMatrix::from_fn(q.len(), 3, |r, c| {
        (j.transpose() * inv)[(r, c)]
    }))
}

fn affine_posture(q0: &[f64], pinv: &nalgebra::DMatrix<f64>, delta: [f64; 3]) -> Vec<f64> {
    (0..q0.len())
        .map(|i| q0[i] + (0..3).map(|a| pinv[(i, a)] * delta[a]).sum::<f64>())
        .collect()
}

/// One planned strike: a stretched minimum-jerk profile through three via postures.
struct Strike {
    qs: Vec<f64>,
    qb: Vec<f64>,
    qh: Vec<f64>,
    qe: Vec<f64>,
    /// dq/du at the hit
    vh: Vec<f64>,
    ub: f64,
    uh: f64,
    duration: f64,
    /// noise[d][m] amplitude of smooth mode m+1 of joint d
    noise: Vec<[f64; 3]>,
}

impl Strike {
    /// Posture at phase `u` in [0, 1].
    fn at(&self, u: f64) -> Vec<f64> {
        let u = u.clamp(0.0, 1.0);
        (0..self.qs.len())
            .map(|d| {
                let base = if u <= self.ub {
                    hermite5(self.qs[d], 0.0, self.qb[d], 0.0, self.ub, u / self.ub)
                } else if u <= self.uh {
                    let h = self.uh - self.ub;
                    hermite5(
                        self.qb[d],
                        0.0,
                        self.qh[d],
                        self.vh[d],
                        h,
                        (u - self.ub) / h,
                    )
                } else {
                    let h = 1.0 - self.uh;
                    hermite5(
                        self.qh[d],
                        self.vh[d],
                        self.qe[d],
                        0.0,
                        h,
                        (u - self.uh) / h,
                    )
                };
                let shape = 16.0 * u * u * (1.0 - u) * (1.0 - u);
                let n: f64 = (0..3)
                    .map(|m| self.noise[d][m] * ((m + 1) as f64 * std::f64::consts::PI * u).sin())
                    .sum();
                base + n * shape
            })
            .collect()
    }

    /// Tip speed (m/s) at phase u, by a central difference.
    fn tip_speed(&self, arm: &Arm, u: f64) -> f64 {
        let h = 1e-5;
        let a = arm.fk(&self.at(u - h)).tip;
        let b = arm.fk(&self.at(u + h)).tip;
        let d = (0..3).map(|k| (b[k] - a[k]).powi(2)).sum::<f64>().sqrt();
        d / (2.0 * h * self.duration)
    }

    /// Joint velocity `dq/dt` (rad/s) at phase u, by a central difference.
    fn qdot(&self, u: f64) -> Vec<f64> {
        let h = 1e-5;
        let (a, b) = (self.at(u - h), self.at(u + h));
        a.iter()
            .zip(&b)
            .map(|(a, b)| (b - a) / (2.0 * h * self.duration))
            .collect()
    }

    /// Phase of the peak tip speed (dense scan, then golden-section refinement).
    fn peak_speed_phase(&self, arm: &Arm) -> f64 {
        let n = 2000;
        let mut best = (0.0, 0.0);
        for k in 1..n {
            let u = k as f64 / n as f64;
            let v = self.tip_speed(arm, u);
            if v > best.1 {
                best = (u, v);
            }
        }
        let (mut a, mut b) = (best.0 - 1.0 / n as f64, best.0 + 1.0 / n as f64);
        let g = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..60 {
            let (c, d) = (b - g * (b - a), a + g * (b - a));
            if self.tip_speed(arm, c) > self.tip_speed(arm, d) {
                b = d;
            } else {
                a = c;
            }
        }
        (a + b) / 2.0
    }

    /// Peak joint speed over the motion divided by the velocity limit, worst joint.
    fn velocity_ratio(&self) -> f64 {
        let n = 1000;
        let mut worst: f64 = 0.0;
        let mut prev = self.at(0.0);
        for k in 1..=n {
            let q = self.at(k as f64 / n as f64);
            for d in 0..q.len() {
                let v = (q[d] - prev[d]).abs() * n as f64 / self.duration;
                worst = worst.max(v / ARM7_VELOCITY[d]);
            }
            prev = q;
        }
        worst
    }
}

/// Encoder reading of a posture: small white noise, then quantised to the resolution.
fn encoder(q: &[f64], rng: &mut XorShift) -> Vec<f64> {
    q.iter()
        .zip(ENCODER_RES)
        .map(|(v, res)| {
            // approximately normal: sum of 4 uniforms, sd 0.5 res
            let w: f64 = (0..4).map(|_| rng.uniform() - 0.5).sum::<f64>() * res * 0.5 * 3f64.sqrt();
            ((v + w) / res).round() * res
        })
        .collect()
}

fn write_csv6(path: &Path, names: &[String], rows: &[(f64, Vec<f64>)]) -> std::io::Result<()> {
    let mut s = String::from("t");
    for n in names {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for (t, q) in rows {
        write!(s, "{t:.6}").unwrap();
        for v in q {
            write!(s, ",{v:.6}").unwrap();
        }
        s.push('\n');
    }
    std::fs::write(path, s)
}

/// Which irregular sample interval strike `m` (0-based) carries.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Irregular {
    None,
    /// One sample lost (a 4 ms interval).
    Dropped,
    /// Two consecutive samples lost (a 6 ms interval).
    DroppedTwo,
    /// One sample stamped (and read) 0.7 ms late.
    Jittered,
}

fn irregular_of(m: usize) -> Irregular {
    match m {
        2 | 12 | 25 => Irregular::Dropped,
        17 => Irregular::DroppedTwo,
        6 | 21 | 31 => Irregular::Jittered,
        _ => Irregular::None,
    }
}

/// Writes the strikes set; returns nothing but the files.
fn make_strikes(arm: &Arm, dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut rng = XorShift(STRIKE_SEED);
    let names: Vec<String> = arm.joint_names().to_vec();
    let n = arm.dof();
    let norm = SWING_DIR.iter().map(|v| v * v).sum::<f64>().sqrt();
    let sdir = SWING_DIR.map(|v| v / norm);
    // Nominal hitting and backswing postures and their first-order task maps: the
    // demonstrator's preferred postures for a ball b (the IK then makes them exact).
    let b0 = STRIKE_BALL_CENTRE;
    let qh0 =
        ik_near(arm, b0, &STRIKE_HIT_GUESS).map_err(|e| format!("strikes hit centre: {e}"))?;
    let ph = pinv_at(arm, &qh0)?;
    // The backswing of the region centre, and the sessions' start postures around it.
    let back_of = |qh: &[f64], ball: [f64; 3], p_back: [f64; 3], extra: &[f64]| {
        let p = pinv_at(arm, qh)?;
        let d_back = (0..3)
            .map(|a| (p_back[a] - ball[a]).powi(2))
            .sum::<f64>()
            .sqrt();
        let mut rb = affine_posture(
            qh,
            &p,
            [
                p_back[0] - ball[0],
                p_back[1] - ball[1],
                p_back[2] - ball[2],
            ],
        );
        for d in 0..n {
            rb[d] += BACK_COCK[d] * d_back + extra[d];
        }
        ik_near(arm, p_back, &rb)
    };
    let d0 = 0.18;
    let pb0 = [
        b0[0] - d0 * sdir[0],
        b0[1] - d0 * sdir[1],
        b0[2] - d0 * sdir[2],
    ];
    let qb0 =
        back_of(&qh0, b0, pb0, &[0.0; 7]).map_err(|e| format!("strikes backswing centre: {e}"))?;
    let mut starts: Vec<Vec<f64>> = Vec::new();
    for (k, (dq, dp)) in SESSION_START_OFFSETS.iter().enumerate() {
        let r: Vec<f64> = (0..n).map(|d| qb0[d] + dq[d]).collect();
        let tip = [pb0[0] + dp[0], pb0[1] + dp[1], pb0[2] + dp[2]];
        let q = ik_near(arm, tip, &r).map_err(|e| format!("session {} start: {e}", k + 1))?;
        starts.push(q.iter().map(|v| r4(*v)).collect());
    }
    let qs_mean: Vec<f64> = (0..n)
        .map(|d| {
            starts
                .iter()
                .zip(SESSION_SIZES)
                .map(|(q, k)| q[d] * k as f64)
                .sum::<f64>()
                / SESSION_SIZES.iter().sum::<usize>() as f64
        })
        .collect();

    let mut entries = Vec::new();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut m = 0usize;
    for (session, &size) in SESSION_SIZES.iter().enumerate() {
        let qs = starts[session].clone();
        for k in 0..size {
            // latent factors: ball (stratified over the session's region) and tempo
            let cell = |i: usize, cells: usize, rng: &mut XorShift| {
                -1.0 + 2.0 * (i as f64 + rng.range(0.1, 0.9)) / cells as f64
            };
            let ball_design = [
                b0[0] + SESSION_BALL_SHIFT[session][0] + STRIKE_BALL_HALF[0] * rng.range(-1.0, 1.0),
                b0[1]
                    + SESSION_BALL_SHIFT[session][1]
                    + STRIKE_BALL_HALF[1] * cell(k % 3, 3, &mut rng),
                b0[2] + SESSION_BALL_SHIFT[session][2] + STRIKE_BALL_HALF[2] * rng.range(-1.0, 1.0),
            ];
            let tempo = (k as f64 + rng.range(0.0, 1.0)) / size as f64;
            let duration = r4(0.36 + 0.58 * tempo + rng.range(-0.01, 0.01));
            // backswing: longer for slower strikes, higher for higher balls
            let dz = ball_design[2] - b0[2];
            let d_back = 0.16 + 0.12 * tempo;
            let p_back = [
                ball_design[0] - d_back * sdir[0],
                ball_design[1] - d_back * sdir[1],
                ball_design[2] - d_back * sdir[2] - 0.25 * dz,
            ];
            let delta_h = [
                ball_design[0] - b0[0],
                ball_design[1] - b0[1],
                ball_design[2] - b0[2],
            ];
            // preferred hitting posture: first-order map plus habits (wrist roll with height,
            // base yaw with lateral position), then exact IK
            let mut rh = affine_posture(&qh0, &ph, delta_h);
            rh[6] += 1.5 * dz;
            rh[0] += 0.4 * delta_h[1];
            let jitter = |rng: &mut XorShift, s: f64| -> Vec<f64> {
                (0..n).map(|_| rng.range(-s, s)).collect()
            };
            let jh = jitter(&mut rng, 0.012);
            let jb = jitter(&mut rng, 0.015);
            let je = jitter(&mut rng, 0.015);
            for d in 0..n {
                rh[d] += jh[d];
            }
            let qh =
                ik_near(arm, ball_design, &rh).map_err(|e| format!("strike {}: {e}", m + 1))?;
            let extra: Vec<f64> = (0..n).map(|d| 0.2 * (qs[d] - qs_mean[d]) + jb[d]).collect();
            let qb = back_of(&qh, ball_design, p_back, &extra)
                .map_err(|e| format!("strike {}: {e}", m + 1))?;
            // the backswing phase: long enough that the approach stays under 60 % of
            // every velocity limit
            let need = (0..n)
                .map(|d| 1.875 * (qb[d] - qs[d]).abs() / (0.6 * ARM7_VELOCITY[d] * duration))
                .fold(0.0, f64::max);
            // ... and slow enough that its racket speed stays under 75 % of the hit's
            let span = 0.30 - 0.03 * tempo;
            let tip_b = arm.fk(&qb).tip;
            let tip_s = arm.fk(&qs).tip;
            let approach = (0..3)
                .map(|a| (tip_b[a] - tip_s[a]).powi(2))
                .sum::<f64>()
                .sqrt();
            let need_tip = approach * span / (0.75 * d_back);
            let ub = (0.30 - 0.04 * tempo).max(need).max(need_tip).min(0.45);
            let uh = ub + span;
            let vh: Vec<f64> = (0..n)
                .map(|d| 1.875 * (qh[d] - qb[d]) / (uh - ub))
                .collect();
            // the follow-through brakes a little harder than the swing accelerated
            let qe: Vec<f64> = (0..n)
                .map(|d| qh[d] + FOLLOW * vh[d] * (1.0 - uh) / 1.875 + je[d])
                .collect();
            let strike = Strike {
                qs: qs.clone(),
                qb,
                qh,
                qe,
                vh,
                ub,
                uh,
                duration,
                noise: random_noise(&mut rng, n),
            };
            // samples: 500 Hz from t = 0; a few irregular intervals
            let count = (duration / STRIKE_DT).round() as usize;
            let irregular = irregular_of(m);
            let mid = count / 2 + (rng.uniform() * 20.0) as usize;
            let mut rows = Vec::with_capacity(count + 1);
            for c in 0..=count {
                let mut t = c as f64 * STRIKE_DT;
                match irregular {
                    Irregular::Dropped if c == mid => continue,
                    Irregular::DroppedTwo if c == mid || c == mid + 1 => continue,
                    Irregular::Jittered if c == mid => t += 0.0007,
                    _ => {}
                }
                let t = (t * 1e6).round() / 1e6;
                let q = strike.at(t / (count as f64 * STRIKE_DT));
                rows.push((t, encoder(&q, &mut rng)));
            }
            let motion_t = count as f64 * STRIKE_DT;
            let strike = Strike {
                duration: motion_t,
                ..strike
            };
            let u_hit = strike.peak_speed_phase(arm);
            let q_hit = strike.at(u_hit);
            let ball = arm.fk(&q_hit).tip;
            let peak = strike.tip_speed(arm, u_hit);
            let racket_velocity = sdmp::measure::tip_velocity(arm, &q_hit, &strike.qdot(u_hit));
            let frame = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
                .map(|e| sdmp::measure::racket_normal(arm, &q_hit, e));
            let margin = (0..=400)
                .map(|i| arm.limit_margin(&strike.at(i as f64 / 400.0)))
                .fold(f64::INFINITY, f64::min);
            if margin < 0.1 && std::env::var_os("STRIKES_DEBUG").is_none() {
                return Err(format!(
                    "strike {}: joint-limit margin {margin:.3} rad",
                    m + 1
                ));
            }
            let vr = strike.velocity_ratio();
            if (u_hit - strike.uh).abs() > 0.08 && std::env::var_os("STRIKES_DEBUG").is_none() {
                return Err(format!(
                    "strike {}: peak racket speed at phase {u_hit:.3}, not near the hit ({:.3})",
                    m + 1,
                    strike.uh
                ));
            }
            if std::env::var_os("STRIKES_DEBUG").is_some() {
                eprintln!("strike {:2} s{} T {:.3} tempo {:.2} peak {:.2} m/s vr {:.2} margin {:.2} ball {:?} uhit {:.3} uh {:.3} ub {:.3} qb {:?} qh {:?} qe {:?}", m + 1, session + 1, duration, tempo, peak, vr, margin, ball.map(r4), u_hit, strike.uh, strike.ub, strike.qb.iter().map(|v| r4(*v)).collect::<Vec<_>>(), strike.qh.iter().map(|v| r4(*v)).collect::<Vec<_>>(), strike.qe.iter().map(|v| r4(*v)).collect::<Vec<_>>());
            } else if vr > 0.8 {
                return Err(format!(
                    "strike {}: joint speed {:.0} % of the limit",
                    m + 1,
                    vr * 100.0
                ));
            }
            for a in 0..3 {
                lo[a] = lo[a].min(ball[a]);
                hi[a] = hi[a].max(ball[a]);
            }
            let file = format!("strike{:02}.csv", m + 1);
            write_csv6(&dir.join(&file), &names, &rows).map_err(|e| e.to_string())?;
            let goal = &rows.last().expect("samples").1;
            let irregular_note = match irregular {
                Irregular::None => String::new(),
                Irregular::Dropped => {
                    format!(", \"irregular\": \"sample {mid} dropped (4 ms interval)\"")
                }
                Irregular::DroppedTwo => format!(
                    ", \"irregular\": \"samples {mid}-{} dropped (6 ms interval)\"",
                    mid + 1
                ),
                Irregular::Jittered => {
                    format!(", \"irregular\": \"sample {mid} stamped 0.7 ms late\"")
                }
            };
            entries.push(format!(
                "    {{\"file\": \"{file}\", \"session\": {}, \"ball\": {}, \"hit_time\": {}, \"racket_velocity\": {}, \"racket_frame\": {{\"x\": {}, \"y\": {}, \"z\": {}}}, \"peak_tip_speed\": {}, \"duration\": {}, \"samples\": {}, \"start\": {}, \"goal\": {}, \"tempo\": {}, \"limit_margin\": {}, \"velocity_ratio\": {}{irregular_note}}}",
                session + 1,
                vec_json(&ball),
                r4(u_hit * motion_t),
                vec_json(&racket_velocity),
                vec_json(&frame[0]),
                vec_json(&frame[1]),
                vec_json(&frame[2]),
                r4(peak),
                r4(motion_t),
                rows.len(),
                vec_json(&rows[0].1),
                vec_json(goal),
                r4(tempo),
                r4(margin),
                r4(vr),
            ));
            m += 1;
        }
    }
    let sessions: Vec<String> = starts
        .iter()
        .zip(SESSION_SIZES)
        .enumerate()
        .map(|(k, (q, size))| {
            let off = q.iter().zip(&qs_mean).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
            format!(
                "    {{\"session\": {}, \"strikes\": {size}, \"start_posture\": {}, \"distance_from_pooled_start\": {}}}",
                k + 1,
                vec_json(q),
                r4(off)
            )
        })
        .collect();
    let encoder_json = format!(
        "[{}]",
        ENCODER_RES
            .iter()
            .map(|v| format!("{v:e}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let manifest = format!(
        "{{\n  \"task\": \"strikes\",\n  \"arm\": \"examples/arm7.urdf\",\n  \"description\": \"table-tennis strikes of a WAM-like 7-DoF arm, four recording sessions with different start postures; each starts at rest, backswings, swings forward through the ball (ball = racket position at peak racket speed, at hit_time) and follows through to rest\",\n  \"seed\": {STRIKE_SEED},\n  \"rate_hz\": 500,\n  \"encoder_resolution\": {},\n  \"hitting_region\": {{\"min\": {}, \"max\": {}}},\n  \"design_region\": {{\"centre\": {}, \"half_width\": {}, \"note\": \"per-session centres shifted by up to 4 cm; latent factors: ball (3-D) and tempo (duration, backswing length, timing)\"}},\n  \"sessions\": [\n{}\n  ],\n  \"demos\": [\n{}\n  ]\n}}\n",
        encoder_json,
        vec_json(&lo),
        vec_json(&hi),
        vec_json(&STRIKE_BALL_CENTRE),
        vec_json(&STRIKE_BALL_HALF),
        sessions.join(",\n"),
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
    let arm7 = Arm::from_urdf_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/examples/arm7.urdf"),
        None,
        None,
    )
    .map_err(|e| e.to_string())?;
    make_strikes(&arm7, &out.join("strikes"))?;
    println!(
        "wrote {}/swing, {}/reach and {}/strikes",
        out.display(),
        out.display(),
        out.display()
    );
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
                    hit_velocity: None,
                    track: None,
                    racket: None,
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
