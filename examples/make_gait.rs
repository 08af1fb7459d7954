//! The virtual gait demonstrator: writes `examples/demos/gait/`, walks of the planar leg
//! `examples/leg3.urdf` for the rhythmic SDMPs (issue 24).
//!
//! ```text
//! cargo run --release --example make_gait [-- OUT_DIR] [--check]
//! ```
//!
//! Deterministic (a seeded xorshift, no external RNG). 24 walks; three latent style
//! factors per walk, stratified over [0, 1]: speed `v` (period `T = 1.6 - 0.8 v` s, so
//! 0.8..1.6 s), step height `e` and stiffness `s`; the joint paths are the smooth periodic
//! functions of [`walk`] (C-infinity in the cycle fraction, affine in the factors). Each
//! walk has 3..6 whole periods, a random phase at its first sample (`phase`, rad: the
//! cycle fraction at `t = 0` times 2 pi; 0 is heel strike), and every third walk starts
//! from standing (a C2 minimum-jerk ramp from the standing posture into the cycle over the
//! first period). Sample rates differ between walks (100..200 Hz); four files carry one
//! irregular interval (a dropped sample, or a sample taken 2 ms late and stamped so).
//! The values are encoder readings: white noise of half a count (sd), quantised to
//! `2 pi / 2^15` rad, written with 6 decimals. CSV columns `t,hip,knee,ankle` (s, rad).
//!
//! The manifest records per walk the file, period, phase, sample rate, cycles, the
//! standing flag, the factors, and two measures of its steady cycles by the leg's planar
//! FK (standing ramp excluded), on the written sample times without the noise:
//! `step_height`, the toe's highest point in the swing phase, and `band_low`, the lowest
//! height of the shank (knee-ankle) and the foot (the triangle ankle, heel, toe) over the
//! band `x in [0.0, 0.1]` m in the swing. Swing: the toe moves forward in the hip-fixed
//! base frame faster than 0.1 m/s (central differences of the samples).
//!
//! `--check` re-reads the written set and checks it against the manifest: the rate and
//! sample count, the period (from the hip's mean crossings), the library's FK of
//! `examples/leg3.urdf` against the demonstrator's planar FK, the step height and band
//! clearance re-measured on the written (noisy) samples, the joint speeds (at most 80 % of
//! the leg's velocity limits) and the position limits.
//!
//! Motion (noise-free paths, over the corners of the factor cube, standing starts
//! included): peak |q'| hip 7.6, knee 11.4, ankle 6.1 rad/s, peak |q''| 111, 184, 155
//! rad/s^2 (the fastest high steps); the middle walk (`v = e = s = 0.5`, T = 1.2 s):
//! 3.6, 5.5, 2.4 rad/s and 31, 56, 44 rad/s^2, as in human walking.

#[path = "make_gait/walk.rs"]
mod walk;

use sdmp::arm::Arm;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use walk::Walk;

const SEED: u64 = 0x5d3e_2026_0024;
/// Number of walks.
const WALKS: usize = 24;
/// Encoder resolution, rad (2^15 counts per turn).
const RES: f64 = std::f64::consts::TAU / 32768.0;
/// Sample rates a walk is recorded at, Hz.
const RATES: [f64; 6] = [100.0, 120.0, 125.0, 150.0, 180.0, 200.0];
/// The band of x (m, base frame) whose clearance the manifest records.
const BAND: [f64; 2] = [0.0, 0.1];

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
    /// A permutation of `0..n` (Fisher-Yates).
    fn permutation(&mut self, n: usize) -> Vec<usize> {
        let mut p: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let j = (self.uniform() * (i + 1) as f64) as usize;
            p.swap(i, j.min(i));
        }
        p
    }
}

/// Which irregular interval walk `m` carries.
#[derive(Clone, Copy, PartialEq)]
enum Irregular {
    None,
    Dropped,
    Late,
}

fn irregular(m: usize) -> Irregular {
    match m {
        4 | 15 => Irregular::Dropped,
        9 | 20 => Irregular::Late,
        _ => Irregular::None,
    }
}

/// One planned walk and how it is recorded.
struct Recorded {
    walk: Walk,
    rate: f64,
    cycles: usize,
    times: Vec<f64>,
}

/// The latent factors, stratified (a Latin hypercube over the walks), and the recording.
fn plan(rng: &mut XorShift) -> Vec<Recorded> {
    let strata: Vec<Vec<usize>> = (0..3).map(|_| rng.permutation(WALKS)).collect();
    (0..WALKS)
        .map(|m| {
            let f =
                |d: usize, rng: &mut XorShift| (strata[d][m] as f64 + rng.uniform()) / WALKS as f64;
            let speed = f(0, rng);
            let step = f(1, rng);
            let stiffness = f(2, rng);
            let offset = [
                rng.range(-0.015, 0.015),
                rng.range(-0.01, 0.01),
                rng.range(-0.015, 0.015),
            ];
            let walk = Walk {
                speed,
                step,
                stiffness,
                offset,
                period: 1.6 - 0.8 * speed,
                p0: rng.uniform(),
                standing: m % 3 == 1,
            };
            let rate = RATES[(rng.uniform() * RATES.len() as f64) as usize % RATES.len()];
            let cycles = 3 + (rng.uniform() * 4.0) as usize % 4;
            let count = (cycles as f64 * walk.period * rate).floor() as usize;
            let mut times: Vec<f64> = (0..=count).map(|k| k as f64 / rate).collect();
            let mid = count / 2 + (rng.uniform() * 20.0) as usize;
            match irregular(m) {
                Irregular::Dropped => {
                    times.remove(mid);
                }
                Irregular::Late => times[mid] += 0.002,
                Irregular::None => {}
            }
            Recorded {
                walk,
                rate,
                cycles,
                times,
            }
        })
        .collect()
}

/// Encoder reading of a posture: white noise of sd half a count, then quantised.
fn encoder(q: &[f64; 3], rng: &mut XorShift) -> [f64; 3] {
    std::array::from_fn(|d| {
        // approximately normal: the sum of 4 uniforms, sd 0.5 RES
        let w: f64 = (0..4).map(|_| rng.uniform() - 0.5).sum::<f64>() * RES * 0.5 * 3f64.sqrt();
        ((q[d] + w) / RES).round() * RES
    })
}

fn write_csv(path: &Path, times: &[f64], rows: &[[f64; 3]]) -> std::io::Result<()> {
    let mut s = String::from("t,hip,knee,ankle\n");
    for (t, q) in times.iter().zip(rows) {
        writeln!(s, "{t:.6},{:.6},{:.6},{:.6}", q[0], q[1], q[2]).unwrap();
    }
    std::fs::write(path, s)
}

fn r4(x: f64) -> f64 {
    (x * 1e4).round() / 1e4
}

/// Writes the set and its manifest into `dir`.
fn make(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    let mut rng = XorShift(SEED);
    let walks = plan(&mut rng);
    let mut entries = Vec::new();
    for (m, r) in walks.iter().enumerate() {
        let file = format!("walk{:02}.csv", m + 1);
        let rows: Vec<[f64; 3]> = r
            .times
            .iter()
            .map(|&t| encoder(&r.walk.at(t), &mut rng))
            .collect();
        write_csv(&dir.join(&file), &r.times, &rows).map_err(|e| format!("{file}: {e}"))?;
        let meas = walk::measure(&r.walk, &r.times, BAND);
        let w = &r.walk;
        entries.push(format!(
            "    {{\"file\": \"{file}\", \"period\": {}, \"phase\": {}, \"rate_hz\": {}, \"cycles\": {}, \
             \"standing_start\": {}, \"step_height\": {}, \"band_low\": {}, \"stiffness\": {}, \
             \"factors\": {{\"speed\": {}, \"step\": {}, \"stiffness\": {}}}, \"offset\": [{}, {}, {}], \
             \"irregular\": \"{}\"}}",
            r4(w.period),
            r4(w.p0 * std::f64::consts::TAU),
            r.rate,
            r.cycles,
            w.standing,
            r4(meas.step_height),
            r4(meas.band_low),
            r4(w.stiffness),
            r4(w.speed),
            r4(w.step),
            r4(w.stiffness),
            r4(w.offset[0]),
            r4(w.offset[1]),
            r4(w.offset[2]),
            match irregular(m) {
                Irregular::None => "none",
                Irregular::Dropped => "dropped",
                Irregular::Late => "late",
            }
        ));
    }
    let manifest = format!(
        "{{\n  \"task\": \"gait\",\n  \"arm\": \"examples/leg3.urdf\",\n  \"description\": \"walks of a planar leg (hip, knee, ankle) in a hip-fixed frame; latent style factors speed (period = 1.6 - 0.8 speed), step height and stiffness, each in [0, 1]\",\n  \
         \"seed\": {SEED},\n  \"encoder_resolution\": {RES:.6e},\n  \"phase_origin\": \"heel strike (cycle fraction 0); phase = the cycle fraction at t = 0 times 2 pi, rad\",\n  \
         \"swing\": \"the toe moves forward in the base frame faster than {} m/s\",\n  \"band\": [{}, {}],\n  \
         \"standing_posture\": [{}, {}, {}],\n  \"demos\": [\n{}\n  ]\n}}\n",
        walk::SWING_SPEED,
        BAND[0],
        BAND[1],
        walk::STANDING[0],
        walk::STANDING[1],
        walk::STANDING[2],
        entries.join(",\n")
    );
    std::fs::write(dir.join("manifest.json"), manifest).map_err(|e| e.to_string())
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/demos/gait"))
        });
    make(&out)?;
    println!("wrote {}", out.display());
    if args.iter().any(|a| a == "--check") {
        let leg = Arm::from_urdf_file(
            concat!(env!("CARGO_MANIFEST_DIR"), "/examples/leg3.urdf"),
            None,
            None,
        )
        .map_err(|e| e.to_string())?;
        check::check(&leg, &out)?;
    }
    Ok(())
}

#[path = "make_gait/check.rs"]
mod check;
