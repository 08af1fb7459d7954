//! The step-over target of a walking leg (issue 24), the rhythmic twin of the reach over
//! a box ([`super::obstacle`]): while walking, the foot and the shank clear an obstacle of
//! height `h` lying over `x0 <= x <= x1` by the margin `m` in every swing.
//!
//! **Frame.** The leg's base frame (`examples/leg3.urdf`): on the ground under the hip, x
//! forward, z up, so `z` is a height above the ground. The hip is fixed in it (a treadmill
//! frame), so the band `x0..x1` is where the obstacle is relative to the hip while the foot
//! passes over it; the leg is planar, `y` is ignored.
//!
//! **Bodies** of a sample (points from the arm's FK): the *shank*, the segment knee -> ankle
//! (the elbow point and the origin of the ankle joint), and the *foot*, the triangle ankle,
//! heel, toe (the tip; the heel is [`Leg::heel`] in the tip link's frame), measured along
//! its three edges (the lowest point of a triangle over a band lies on an edge). Points and
//! segments, not the collision capsules: the capsules' radii would only shift every height
//! by a constant, which the margin expresses.
//!
//! **Swing phase**: the samples where the toe moves forward in the base frame faster than
//! `swing_speed` (default [`DEFAULT_SWING_SPEED`]), with the velocity by central
//! differences of the samples (one-sided at the ends):
//! `v_k = (x_{k+1} - x_{k-1}) / (t_{k+1} - t_{k-1})`, swing when `v_k > swing_speed`.
//! Why the velocity and not the height: in the hip-fixed frame the stance foot moves
//! backward (it stands on the ground while the body moves forward) and the swing foot
//! forward, whatever the ground's height; the fixed hip has no vertical motion, so the
//! stance foot's height varies by a few cm over the stance and a height threshold would
//! cut swings or count stances. The threshold (0.1 m/s, a tenth of a slow walk's speed)
//! leaves out a standing foot and the turning points at the ends of the swing, where the
//! foot is far behind or in front of the hip.
//!
//! **Measure.** Over the band, a segment `a -> b` is clipped to `x0 <= x <= x1`; its lowest
//! height over the band is the lower of the clipped ends (z is linear along it; a vertical
//! segment inside the band: its lower end). The sample's clearance is the lowest over the
//! bodies minus `h`; the motion's clearance is the minimum over the swing samples (the
//! first sample on ties), `+inf` when nothing passes over the band in a swing. Cleared when
//! `clearance >= m`.

use super::Obstacle;
use crate::arm::Arm;
use crate::{Error, Result};

/// Default swing threshold: the toe's forward speed in the base frame, m/s.
pub const DEFAULT_SWING_SPEED: f64 = 0.1;
/// Half the drawn obstacle's extent across the walking plane, m: pictures only (the leg is
/// planar and the measure ignores y).
pub const DRAWN_HALF_WIDTH: f64 = 0.15;
/// examples/leg3.urdf's heel in the frame of its tip link `toe`, m.
pub const LEG3_HEEL: [f64; 3] = [-0.22, 0.0, 0.0];

/// A step-over target (metres, the leg's base frame). Serialises to the target file's
/// `step_over` object ([`crate::io::target_step`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StepOver {
    /// The obstacle's height above the ground.
    pub height: f64,
    /// `[x0, x1]`, `x0 < x1`: where it lies along the walking direction.
    pub x: [f64; 2],
    /// Required clearance above it (>= 0).
    pub margin: f64,
    /// Swing threshold, m/s (> 0; [`DEFAULT_SWING_SPEED`]).
    pub swing_speed: f64,
}

impl StepOver {
    /// A validated target with the default swing threshold.
    pub fn new(height: f64, x: [f64; 2], margin: f64) -> Result<StepOver> {
        let s = StepOver {
            height,
            x,
            margin,
            swing_speed: DEFAULT_SWING_SPEED,
        };
        s.validate()?;
        Ok(s)
    }

    /// The obstacle as the box a picture draws: `x0..x1` by `±`[`DRAWN_HALF_WIDTH`] in y,
    /// from the ground (`z = 0`) to the height, with the margin (drawing only: the measure
    /// is [`clearance`]'s).
    pub fn drawn_box(&self) -> Obstacle {
        Obstacle {
            height: self.height,
            floor: 0.0_f64.min(self.height - 1e-3),
            footprint_min: [self.x[0], -DRAWN_HALF_WIDTH],
            footprint_max: [self.x[1], DRAWN_HALF_WIDTH],
            margin: self.margin,
        }
    }

    /// Checks the fields: finite, `x0 < x1`, `margin >= 0`, `swing_speed > 0`.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: &str, msg: String| Err(Error::invalid(format!("step_over.{what}"), msg));
        if !self.height.is_finite() {
            return bad(
                "height",
                format!("expected a finite height in m, got {}", self.height),
            );
        }
        if !(self.x[0].is_finite() && self.x[1].is_finite() && self.x[0] < self.x[1]) {
            return bad(
                "x",
                format!("expected [x0, x1] finite with x0 < x1, got {:?}", self.x),
            );
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return bad(
                "margin",
                format!("expected a margin >= 0 m, got {}", self.margin),
            );
        }
        if !(self.swing_speed.is_finite() && self.swing_speed > 0.0) {
            return bad(
                "swing_speed",
                format!("expected a speed > 0 m/s, got {}", self.swing_speed),
            );
        }
        Ok(())
    }
}

/// The leg's measured points of one sample (base frame, m).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LegPoints {
    /// The knee joint's origin.
    pub knee: [f64; 3],
    /// The ankle joint's origin.
    pub ankle: [f64; 3],
    /// The toe (the tip).
    pub toe: [f64; 3],
    /// The heel.
    pub heel: [f64; 3],
}

/// Which body gave a clearance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Body {
    /// The segment knee -> ankle.
    Shank,
    /// The triangle ankle, heel, toe.
    Foot,
}

impl Body {
    /// `"shank"` or `"foot"`.
    pub fn name(self) -> &'static str {
        match self {
            Body::Shank => "shank",
            Body::Foot => "foot",
        }
    }
}

/// Where a leg's measured points are on its chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Leg {
    /// Index of the knee joint.
    pub knee: usize,
    /// Index of the ankle joint.
    pub ankle: usize,
    /// The heel in the tip link's frame, m.
    pub heel: [f64; 3],
}

impl Leg {
    /// The knee and the ankle by joint name (the joints named `knee` and `ankle`,
    /// case-insensitive; the knee before the ankle), the heel [`LEG3_HEEL`].
    pub fn from_arm(arm: &Arm) -> Result<Leg> {
        let find = |name: &str| {
            arm.joint_names()
                .iter()
                .position(|n| n.eq_ignore_ascii_case(name))
                .ok_or_else(|| {
                    Error::invalid(
                        "leg",
                        format!(
                            "the chain `{}` has no joint named `{name}` (joints: {}); step_over needs a leg with `knee` and `ankle` joints",
                            arm.name(),
                            arm.joint_names().join(", ")
                        ),
                    )
                })
        };
        let (knee, ankle) = (find("knee")?, find("ankle")?);
        if knee >= ankle {
            return Err(Error::invalid(
                "leg",
                format!("the knee (joint {knee}) must come before the ankle (joint {ankle})"),
            ));
        }
        Ok(Leg {
            knee,
            ankle,
            heel: LEG3_HEEL,
        })
    }

    /// The points of posture `q`. Panics if `q.len() != arm.dof()`.
    pub fn points(&self, arm: &Arm, q: &[f64]) -> LegPoints {
        let z = arm.joint_frames(q);
        let tip_z = z[z.len() - 1];
        // The tip link's URDF frame (its joint's z-form frame, then the link's offset; one
        // FK, no rotation round trip); a chain without a URDF: its z-form tip frame.
        let tip = match arm.links().last() {
            Some(l) if l.name == arm.tip_link() => match l.joint {
                Some(j) => z[j].then(&l.offset),
                None => l.offset,
            },
            _ => tip_z,
        };
        LegPoints {
            knee: z[self.knee].trans,
            ankle: z[self.ankle].trans,
            toe: tip_z.trans,
            heel: tip.apply(self.heel),
        }
    }
}

/// The result of [`clearance`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepClearance {
    /// Lowest height above the obstacle of a body over the band in a swing, m (`+inf`:
    /// nothing passed over it in a swing).
    pub clearance: f64,
    /// Time of that sample (NaN when none counted).
    pub time: f64,
    /// Its index.
    pub index: Option<usize>,
    /// The body (`None` when none counted).
    pub body: Option<Body>,
    /// x of the lowest point, m (NaN when none counted).
    pub x: f64,
    /// Number of swing samples.
    pub swing_samples: usize,
    /// `clearance >= margin`.
    pub met: bool,
}

/// The swing samples: the toe's forward velocity (central differences) `> speed`.
pub fn swing(times: &[f64], toe_x: &[f64], speed: f64) -> Vec<bool> {
    let n = times.len().min(toe_x.len());
    (0..n)
        .map(|k| {
            if n < 2 {
                return false;
            }
            let (i, j) = (k.saturating_sub(1), (k + 1).min(n - 1));
            let dt = times[j] - times[i];
            dt > 0.0 && (toe_x[j] - toe_x[i]) / dt > speed
        })
        .collect()
}

/// The lowest point `(z, x)` of the segment `a -> b` over `x0 <= x <= x1`, if any part is
/// over it.
pub fn segment_low(a: [f64; 3], b: [f64; 3], band: [f64; 2]) -> Option<(f64, f64)> {
    let dx = b[0] - a[0];
    if dx == 0.0 {
        return (a[0] >= band[0] && a[0] <= band[1]).then_some((a[2].min(b[2]), a[0]));
    }
    let u0 = (band[0] - a[0]) / dx;
    let u1 = (band[1] - a[0]) / dx;
    let (lo, hi) = (u0.min(u1).max(0.0), u0.max(u1).min(1.0));
    if lo > hi {
        return None;
    }
    let at = |u: f64| (a[2] + u * (b[2] - a[2]), a[0] + u * dx);
    let (pa, pb) = (at(lo), at(hi));
    Some(if pb.0 < pa.0 { pb } else { pa })
}

/// The lowest body over the band in one sample: `(z, body, x)`.
pub fn sample_low(p: &LegPoints, band: [f64; 2]) -> Option<(f64, Body, f64)> {
    let segments = [
        (p.knee, p.ankle, Body::Shank),
        (p.ankle, p.toe, Body::Foot),
        (p.ankle, p.heel, Body::Foot),
        (p.heel, p.toe, Body::Foot),
    ];
    let mut best: Option<(f64, Body, f64)> = None;
    for (a, b, body) in segments {
        if let Some((z, x)) = segment_low(a, b, band) {
            if best.is_none_or(|(bz, _, _)| z < bz) {
                best = Some((z, body, x));
            }
        }
    }
    best
}

/// The clearance of a motion given its sample times and leg points (same lengths; with
/// different lengths the longer one's tail is left out).
pub fn clearance(s: &StepOver, times: &[f64], points: &[LegPoints]) -> StepClearance {
    let toe_x: Vec<f64> = points.iter().map(|p| p.toe[0]).collect();
    let in_swing = swing(times, &toe_x, s.swing_speed);
    let mut out = StepClearance {
        clearance: f64::INFINITY,
        time: f64::NAN,
        index: None,
        body: None,
        x: f64::NAN,
        swing_samples: in_swing.iter().filter(|&&w| w).count(),
        met: true,
    };
    // `in_swing` has the shorter length of the two (a mismatch never indexes past it).
    for (k, p) in points
        .iter()
        .zip(&in_swing)
        .enumerate()
        .filter(|(_, (_, w))| **w)
        .map(|(k, (p, _))| (k, p))
    {
        if let Some((z, body, x)) = sample_low(p, s.x) {
            let c = z - s.height;
            if c < out.clearance || out.index.is_none() {
                out = StepClearance {
                    clearance: c,
                    time: times[k],
                    index: Some(k),
                    body: Some(body),
                    x,
                    ..out
                };
            }
        }
    }
    out.met = out.clearance >= s.margin;
    out
}

/// The clearance of a joint trajectory of `arm` (postures `q[k]` at `times[k]`).
pub fn measure(
    s: &StepOver,
    leg: &Leg,
    arm: &Arm,
    times: &[f64],
    q: &[Vec<f64>],
) -> Result<StepClearance> {
    s.validate()?;
    if times.len() != q.len() {
        return Err(Error::Dimension {
            what: "step_over: samples (times vs postures)".into(),
            expected: times.len(),
            got: q.len(),
        });
    }
    if let Some(k) = q.iter().position(|r| r.len() != arm.dof()) {
        return Err(Error::invalid(
            "step_over: posture",
            format!(
                "sample {k} has {} joint values, the leg {}",
                q[k].len(),
                arm.dof()
            ),
        ));
    }
    if let Some(k) = times.iter().position(|t| !t.is_finite()) {
        return Err(Error::invalid(
            "step_over: times",
            format!(
                "sample {k}'s time is {}, expected a finite time in s",
                times[k]
            ),
        ));
    }
    if let Some(k) = (1..times.len()).find(|&k| times[k] <= times[k - 1]) {
        return Err(Error::invalid(
            "step_over: times",
            format!(
                "sample times must increase (sample {k}: {} after {})",
                times[k],
                times[k - 1]
            ),
        ));
    }
    let points: Vec<LegPoints> = q.iter().map(|r| leg.points(arm, r)).collect();
    Ok(clearance(s, times, &points))
}
