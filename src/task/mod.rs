//! Targets and the measures of a motion against them (f64; the reference for every
//! engine, ARCHITECTURE.md "Scores").
//!
//! A motion is a sequence of samples `k = 0..=steps` at times `t_k`, with joint postures
//! `q_k` and (through [`crate::arm::Arm::fk`]) elbow and tip points. Every sample is scored,
//! the initial one included; ties go to the first sample.
//!
//! * [`ball::Ball`]: miss distance `min_k |tip_k - c|` (within the optional time window);
//!   hit when `<= radius`. An optional [`HitVelocity`] constrains the tip velocity at the
//!   closest sample; it needs the arm's Jacobian and is checked in [`crate::measure`]
//!   ([`Target::evaluate`] measures the miss only).
//! * [`obstacle::Obstacle`]: clearance = the lowest height above the box top of the
//!   forearm segment elbow->tip (tip included), counting only the part of the segment over
//!   the footprint; `+inf` when nothing ever passes over it; cleared when `>= margin`.
//! * [`Naturalness`]: the demonstrations' style statistics: the Mahalanobis distance of a
//!   style to them, and the whitening of style space the sweep searches in.
//! * [`SituationSpec`]: the start, goal, duration or tau a target file or the flags give
//!   (resolved into a motion's situation in [`crate::sweep::situation`]).
//!
//! The motion-level measures that combine these (and the joint-limit margin) are in
//! [`crate::measure`]. A [`Target`] serialises to the target-file format that
//! [`crate::io::target`] reads, so that a written target (`result.json`'s `target`) reads
//! back equal: `{"ball": {"position": .., "radius": .., "window": .., "velocity": ..,
//! "velocity_tolerance": .., "speed": ..}}` for a ball at rest; a flying ball writes
//! `"trajectory"` instead of `"position"`, as given (ballistic `{"time", "position",
//! "velocity", "gravity"}`, or `{"samples": [[t, x, y, z], ...]}`); a racket condition
//! adds `"racket_normal"`, `"racket_normal_tolerance"` and `"racket_axis"`:
//!
//! ```json
//! {"ball": {"trajectory": {"time": 0.0, "position": [0.17, -1.81, -0.61524], "velocity": [0.5, 3.5, 3.1202], "gravity": [0.0, 0.0, -9.81]},
//!           "radius": 0.015, "racket_normal": [0.0, -1.0, 0.0], "racket_normal_tolerance": 30.0, "racket_axis": [0.0, 0.0, 1.0]}}
//! {"obstacle": {"height": .., "floor": .., "footprint": {"min": .., "max": ..}, "margin": ..}}
//! ```

pub mod ball;
pub mod naturalness;
pub mod obstacle;
pub mod situation;
pub mod step_over;
pub mod track;

pub use ball::{Ball, HitVelocity, RacketNormal};
pub use naturalness::{DemoRange, Naturalness};
pub use obstacle::Obstacle;
pub use situation::SituationSpec;
use track::BallTrack;

/// A task target, all coordinates in metres in the arm's base frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// Pass the tip through a ball (a via-point).
    Ball(Ball),
    /// Pass over a box-shaped obstacle.
    Obstacle(Obstacle),
}

/// The measure of one motion against one target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// Ball: miss distance (m). Obstacle: clearance (m, `+inf` if never over the footprint).
    pub measure: f64,
    /// Time of the sample that gave `measure` (NaN when no sample counted); a strike's
    /// hit time between samples.
    pub time: f64,
    /// Index of that sample (a strike: the first sample of the hit's segment).
    pub index: Option<usize>,
    /// Whether the target is met (hit: `measure <= radius`; cleared: `measure >= margin`).
    pub met: bool,
}

impl Target {
    /// `"ball"` or `"obstacle"`.
    pub fn kind(&self) -> &'static str {
        match self {
            Target::Ball(_) => "ball",
            Target::Obstacle(_) => "obstacle",
        }
    }

    /// Measures a motion given its sample times and the elbow and tip points of each sample
    /// (all three slices of the same length).
    pub fn evaluate(&self, times: &[f64], elbow: &[[f64; 3]], tip: &[[f64; 3]]) -> Outcome {
        match self {
            Target::Ball(b) if b.is_strike() => {
                let a = ball::strike(b, times, tip);
                Outcome {
                    measure: a.distance,
                    time: a.time,
                    index: (a.segment != usize::MAX).then_some(a.segment),
                    met: a.distance <= b.radius,
                }
            }
            Target::Ball(b) => {
                let m = ball::miss(b, times, tip);
                Outcome {
                    measure: m.distance,
                    time: m.time,
                    index: m.index,
                    met: m.distance <= b.radius,
                }
            }
            Target::Obstacle(o) => {
                let c = obstacle::clearance(o, times, elbow, tip);
                Outcome {
                    measure: c.clearance,
                    time: c.time,
                    index: c.index,
                    met: c.clearance >= o.margin,
                }
            }
        }
    }
}

impl serde::Serialize for Target {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        /// The target-file shape (see the module docs).
        #[derive(serde::Serialize)]
        #[serde(rename_all = "lowercase")]
        enum File<'a> {
            Ball {
                #[serde(skip_serializing_if = "Option::is_none")]
                position: Option<&'a [f64; 3]>,
                #[serde(skip_serializing_if = "Option::is_none")]
                trajectory: Option<Trajectory<'a>>,
                radius: f64,
                #[serde(skip_serializing_if = "Option::is_none")]
                window: Option<(f64, f64)>,
                #[serde(skip_serializing_if = "Option::is_none")]
                velocity: Option<[f64; 3]>,
                #[serde(skip_serializing_if = "Option::is_none")]
                velocity_tolerance: Option<f64>,
                #[serde(skip_serializing_if = "Option::is_none")]
                speed: Option<(f64, f64)>,
                #[serde(skip_serializing_if = "Option::is_none")]
                racket_normal: Option<&'a [f64; 3]>,
                #[serde(skip_serializing_if = "Option::is_none")]
                racket_normal_tolerance: Option<f64>,
                #[serde(skip_serializing_if = "Option::is_none")]
                racket_axis: Option<&'a [f64; 3]>,
            },
            Obstacle {
                height: f64,
                floor: f64,
                footprint: Footprint<'a>,
                margin: f64,
            },
        }
        /// A flying ball's `trajectory`, as the file gives it.
        #[derive(serde::Serialize)]
        #[serde(untagged)]
        enum Trajectory<'a> {
            Ballistic {
                time: f64,
                position: &'a [f64; 3],
                velocity: &'a [f64; 3],
                gravity: &'a [f64; 3],
            },
            Samples {
                samples: Vec<[f64; 4]>,
            },
        }
        #[derive(serde::Serialize)]
        struct Footprint<'a> {
            min: &'a [f64; 2],
            max: &'a [f64; 2],
        }
        let file = match self {
            Target::Ball(b) => {
                let (mut velocity, mut velocity_tolerance, mut speed) = (None, None, None);
                match b.hit_velocity {
                    Some(HitVelocity::Velocity {
                        velocity: v,
                        tolerance,
                    }) => {
                        velocity = Some(v);
                        velocity_tolerance = Some(tolerance);
                    }
                    Some(HitVelocity::Speed { min, max }) => speed = Some((min, max)),
                    None => {}
                }
                let trajectory = b.track.as_ref().map(|t| match t {
                    BallTrack::Ballistic(t) => Trajectory::Ballistic {
                        time: t.t0,
                        position: &t.position,
                        velocity: &t.velocity,
                        gravity: &t.gravity,
                    },
                    BallTrack::Spline(t) => Trajectory::Samples {
                        samples: spline_samples(t),
                    },
                });
                File::Ball {
                    position: trajectory.is_none().then_some(&b.position),
                    trajectory,
                    radius: b.radius,
                    window: b.window,
                    velocity,
                    velocity_tolerance,
                    speed,
                    racket_normal: b.racket.as_ref().map(|r| &r.normal),
                    racket_normal_tolerance: b.racket.map(|r| r.tolerance_deg),
                    racket_axis: b.racket.as_ref().map(|r| &r.axis),
                }
            }
            Target::Obstacle(o) => File::Obstacle {
                height: o.height,
                floor: o.floor,
                footprint: Footprint {
                    min: &o.footprint_min,
                    max: &o.footprint_max,
                },
                margin: o.margin,
            },
        };
        serde::Serialize::serialize(&file, s)
    }
}

/// The samples `[t, x, y, z]` a predicted track was built from, for writing it back.
fn spline_samples(s: &track::SplineTrack) -> Vec<[f64; 4]> {
    s.samples()
}
