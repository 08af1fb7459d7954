//! One walk of the virtual gait demonstrator: the joint paths of a planar leg as smooth
//! periodic functions of the cycle fraction `p` (`p = 0`: heel strike), affine in the
//! latent style factors, and the leg's own planar kinematics (the demonstrator's check on
//! the library's FK and measures).
//!
//! With Winter's normal gait as Fourier templates `H(p)`, `K(p)`, `A(p)` ([`HIP`]: 3, 4
//! and 5 harmonics), the periodic bump `b(p; c, k) = exp(k (cos 2 pi (p - c) - 1))` (a von
//! Mises bump: C-infinity and periodic), and the factors speed `v`, step height `e`,
//! stiffness `s` (all in [0, 1]):
//!
//! ```text
//! hip(p)   = H_0 + (0.8 + 0.4 v)(H(p) - H_0) + (0.04 + 0.26 e + 0.12 s) b(p; 0.75, 3)
//! knee(p)  = 0.08 + (0.9 + 0.25 v)(1 - 0.3 s)(K(p) - 0.08) + (0.06 + 0.32 e) b(p; 0.72, 3)
//! ankle(p) = (0.85 + 0.3 v)(1 - 0.3 s) A(p) + 0.10 e b(p; 0.80, 4) + 0.22 s b(p; 0.68, 4)
//! ```
//!
//! Faster walks swing wider; a higher step flexes hip, knee and ankle in mid swing (the
//! foot's clearance grows with `e`); a stiffer knee bends less and is compensated, as
//! people do, by more hip flexion and an earlier dorsiflexion in swing. Over the written
//! set: hip -0.24..0.73, knee 0.05..1.47 (the standing start from 0.05), ankle
//! -0.27..0.22 rad; the middle walk (`v = e = s = 0.5`) hip -0.17..0.56, knee 0.10..1.17,
//! ankle -0.14..0.17.
//!
//! Each joint gets a per-walk offset (the person's posture, <= 15 mrad). A standing
//! start blends from the standing posture `q_s` into the cycle over the first period:
//! `q(t) = q_s + m(t / T) (q_cycle(t) - q_s)` with the minimum-jerk ramp
//! `m(u) = 10u^3 - 15u^4 + 6u^5` (C2: velocity and acceleration continuous at `t = T`).

use std::f64::consts::TAU;

/// Hip height above the ground, m (examples/leg3.urdf).
pub const HIP_Z: f64 = 0.93;
/// Thigh (hip to knee), m.
pub const THIGH: f64 = 0.44;
/// Shank (knee to ankle), m.
pub const SHANK: f64 = 0.42;
/// The toe in the foot frame (x forward, z up), m.
pub const TOE: [f64; 2] = [0.17, -0.07];
/// The heel in the foot frame, m.
pub const HEEL: [f64; 2] = [-0.05, -0.07];
/// Swing: the toe moves forward in the base (hip-fixed) frame faster than this, m/s
/// (`sdmp::task::step_over::DEFAULT_SWING_SPEED`).
pub const SWING_SPEED: f64 = sdmp::task::step_over::DEFAULT_SWING_SPEED;

/// The standing posture (hip, knee, ankle), rad.
pub const STANDING: [f64; 3] = [0.0, 0.05, 0.0];

/// The latent style of one walk.
#[derive(Clone, Copy, Debug)]
pub struct Walk {
    /// Speed factor in [0, 1] (`period = 1.6 - 0.8 v`).
    pub speed: f64,
    /// Step-height factor in [0, 1].
    pub step: f64,
    /// Stiffness factor in [0, 1].
    pub stiffness: f64,
    /// Per-joint posture offsets, rad.
    pub offset: [f64; 3],
    /// Period, s.
    pub period: f64,
    /// Cycle fraction at `t = 0`, in [0, 1).
    pub p0: f64,
    /// Whether the walk starts from standing.
    pub standing: bool,
}

fn bump(p: f64, c: f64, k: f64) -> f64 {
    (k * ((TAU * (p - c)).cos() - 1.0)).exp()
}

/// Hip, knee and ankle templates: `c_0 + sum_h (c_{2h-1} cos 2 pi h p + c_{2h} sin 2 pi h p)`,
/// least-squares fits (3, 4 and 5 harmonics, within 0.012, 0.018, 0.021 rad) of Winter's
/// normal sagittal gait angles ("Biomechanics and Motor Control of Human Movement", 4th
/// ed., appendix A; read off at 5 % steps), rad.
const HIP: [f64; 7] = [0.1472, 0.2768, -0.0449, -0.0575, -0.0368, -0.0057, 0.0168];
/// See [`HIP`].
const KNEE: [f64; 9] = [
    0.4161, -0.0387, -0.3568, -0.2476, 0.1218, -0.0132, 0.0666, -0.0178, 0.0114,
];
/// See [`HIP`].
const ANKLE: [f64; 11] = [
    -0.0010, -0.0281, 0.1006, 0.0290, -0.1163, -0.0513, 0.0201, 0.0351, -0.0058, -0.0045, -0.0212,
];
/// The knee template's flexion at mid-stance, about its minimum, rad.
const KNEE_MIN: f64 = 0.08;

fn fourier(c: &[f64], p: f64) -> f64 {
    let mut f = c[0];
    for h in 1..=c.len() / 2 {
        let (s, co) = (TAU * h as f64 * p).sin_cos();
        f += c[2 * h - 1] * co + c[2 * h] * s;
    }
    f
}

fn min_jerk(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

impl Walk {
    /// The steady cycle's posture at cycle fraction `p`.
    pub fn cycle(&self, p: f64) -> [f64; 3] {
        let (v, e, s) = (self.speed, self.step, self.stiffness);
        let hip = HIP[0]
            + (0.8 + 0.4 * v) * (fourier(&HIP, p) - HIP[0])
            + (0.04 + 0.26 * e + 0.12 * s) * bump(p, 0.75, 3.0);
        let knee = KNEE_MIN
            + (0.9 + 0.25 * v) * (1.0 - 0.3 * s) * (fourier(&KNEE, p) - KNEE_MIN)
            + (0.06 + 0.32 * e) * bump(p, 0.72, 3.0);
        let ankle = (0.85 + 0.3 * v) * (1.0 - 0.3 * s) * fourier(&ANKLE, p)
            + 0.10 * e * bump(p, 0.80, 4.0)
            + 0.22 * s * bump(p, 0.68, 4.0);
        [
            hip + self.offset[0],
            knee + self.offset[1],
            ankle + self.offset[2],
        ]
    }

    /// The cycle fraction at time `t` (in [0, 1)).
    pub fn phase(&self, t: f64) -> f64 {
        (self.p0 + t / self.period).rem_euclid(1.0)
    }

    /// The posture at time `t` (the standing ramp over the first period included).
    pub fn at(&self, t: f64) -> [f64; 3] {
        let q = self.cycle(self.phase(t));
        if !self.standing {
            return q;
        }
        let m = min_jerk(t / self.period);
        std::array::from_fn(|d| STANDING[d] + m * (q[d] - STANDING[d]))
    }
}

/// Knee, ankle, toe and heel `[x, z]` of a posture (the planar FK of examples/leg3.urdf).
pub fn points(q: &[f64; 3]) -> [[f64; 2]; 4] {
    let a1 = q[0];
    let a2 = q[0] - q[1];
    let a3 = a2 + q[2];
    let knee = [THIGH * a1.sin(), HIP_Z - THIGH * a1.cos()];
    let ankle = [knee[0] + SHANK * a2.sin(), knee[1] - SHANK * a2.cos()];
    let (s, c) = a3.sin_cos();
    let on_foot = |f: [f64; 2]| {
        [
            ankle[0] + f[0] * c - f[1] * s,
            ankle[1] + f[0] * s + f[1] * c,
        ]
    };
    [knee, ankle, on_foot(TOE), on_foot(HEEL)]
}

/// Lowest height of the segment `a -> b` over `x0 <= x <= x1` (`None`: not over it).
fn segment_low(a: [f64; 2], b: [f64; 2], x0: f64, x1: f64) -> Option<f64> {
    let (lo, hi) = (a[0].min(b[0]), a[0].max(b[0]));
    if hi < x0 || lo > x1 {
        return None;
    }
    let z_at = |x: f64| {
        if b[0] == a[0] {
            a[1].min(b[1])
        } else {
            a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0])
        }
    };
    let (xa, xb) = (lo.max(x0), hi.min(x1));
    Some(z_at(xa).min(z_at(xb)))
}

/// What the demonstrator measures of a walk's steady cycles on the given sample times:
/// the toe's highest point during the swing, and the lowest height of the shank and foot
/// over the band `x0..x1` during the swing.
pub struct Measured {
    /// Max toe height in swing, m.
    pub step_height: f64,
    /// Min height of shank (knee-ankle) and foot (ankle, heel, toe) over the band, m.
    pub band_low: f64,
}

/// Measures the noise-free path at `times` (samples of the standing ramp left out).
pub fn measure(w: &Walk, times: &[f64], band: [f64; 2]) -> Measured {
    let q: Vec<[f64; 3]> = times.iter().map(|&t| w.at(t)).collect();
    let from = if w.standing {
        w.period
    } else {
        f64::NEG_INFINITY
    };
    measure_rows(times, &q, from, band)
}

/// Measures sampled postures `q` at `times`, counting only the samples at `t >= from`.
pub fn measure_rows(times: &[f64], q: &[[f64; 3]], from: f64, band: [f64; 2]) -> Measured {
    let pts: Vec<[[f64; 2]; 4]> = q.iter().map(points).collect();
    let n = times.len();
    let mut m = Measured {
        step_height: f64::NEG_INFINITY,
        band_low: f64::INFINITY,
    };
    for k in 0..n {
        if times[k] < from {
            continue;
        }
        let (i, j) = (k.saturating_sub(1), (k + 1).min(n - 1));
        let vx = (pts[j][2][0] - pts[i][2][0]) / (times[j] - times[i]);
        if vx <= SWING_SPEED {
            continue;
        }
        let [knee, ankle, toe, heel] = pts[k];
        m.step_height = m.step_height.max(toe[1]);
        for (a, b) in [(knee, ankle), (ankle, toe), (ankle, heel), (heel, toe)] {
            if let Some(z) = segment_low(a, b, band[0], band[1]) {
                m.band_low = m.band_low.min(z);
            }
        }
    }
    m
}
