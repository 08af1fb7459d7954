//! Target files (JSON), parsed and validated into [`crate::task::Target`]s.
//!
//! A file holds one target object or a JSON array of them; all lengths in metres, times
//! in seconds, in the arm's base frame:
//!
//! ```json
//! {"ball": {"position": [0.45, -0.30, -0.05], "radius": 0.02, "window": [0.2, 0.9]}}
//! {"obstacle": {"height": -0.10, "floor": -1.45, "footprint": {"min": [0.25, -0.15], "max": [0.40, 0.05]}, "margin": 0.02}}
//! ```
//!
//! * `ball`: `radius` (> 0) required, and where the ball is: exactly one of
//!   * `position` (3 finite numbers): a ball at rest, or
//!   * `trajectory`: a flying ball, on the motion's clock (the motion starts at `t = 0`),
//!     in the base frame ([`crate::task::track`]); either ballistic,
//!     `{"time": t0, "position": [x, y, z], "velocity": [vx, vy, vz], "gravity": [gx, gy, gz]}`
//!     (the ball's state at time `t0`, s, any finite number; `time`, `position` and
//!     `velocity` required, `gravity` optional, default `[0, 0, -9.81]` m/s²,
//!     [`crate::task::track::DEFAULT_GRAVITY`]), or a predicted track
//!     `{"samples": [[t, x, y, z], ...]}` (at least 4, `t` strictly increasing; a cubic
//!     spline through them, the ball known on `[t_first, t_last]` only). The
//!     [`crate::task::Ball`]'s `position` is then the track's at its reference time
//!     (ballistic: `position`; samples: the first sample's), a label only.
//!
//!   `window` (`[t0, t1]`, `0 <= t0 <= t1`) optional. Optionally the tip velocity at the
//!   closest approach ([`crate::task::HitVelocity`]): `velocity` (`[vx, vy, vz]`, m/s) with
//!   `velocity_tolerance` (> 0, m/s, required with `velocity` and only with it), or
//!   `speed` (`[min, max]`, `0 <= min <= max`, m/s); not both. Optionally the racket's
//!   face at the hit ([`crate::task::ball::RacketNormal`]): `racket_normal` (`[nx, ny, nz]`,
//!   base frame, finite and nonzero, normalised) with `racket_normal_tolerance` (degrees,
//!   `0 < tol <= 180`, required with it), and `racket_axis` (`[ax, ay, az]`, the axis of
//!   the tip link's own frame that is the racket's normal, finite and nonzero,
//!   normalised; default `[0, 0, 1]`); the tolerance and the axis only with
//!   `racket_normal`.
//! * `obstacle`: `height` and `footprint` (`min`, `max`: 2 numbers each, `min < max`)
//!   required; `floor` (< height, default -1.45, [`crate::task::obstacle::DEFAULT_FLOOR`])
//!   and `margin` (>= 0, default 0) optional.
//!
//! An incoming ball, passing `[0.38, -0.34, -0.17]` at `t = 0.42` s, to be met with the
//! racket's `z` axis within 30° of `-y`, the search choosing the duration in 0.6-0.9 s
//! (as in `examples/moving_ball.json` and `examples/incoming.json`), and a predicted track:
//!
//! ```json
//! {"ball": {"trajectory": {"time": 0.0, "position": [0.17, -1.81, -0.61524], "velocity": [0.5, 3.5, 3.1202]},
//!           "radius": 0.015, "racket_normal": [0, -1, 0], "racket_normal_tolerance": 30},
//!  "duration": [0.6, 0.9]}
//! {"ball": {"trajectory": {"samples": [[0.0, 0.23, -1.65, -0.5448], [0.1, 0.27, -1.35, -0.28145],
//!           [0.2, 0.31, -1.05, -0.1162], [0.3, 0.35, -0.75, -0.04905], [0.4, 0.39, -0.45, -0.08]]},
//!           "radius": 0.015}}
//! ```
//!
//! Next to `ball` or `obstacle`, a target object may carry its own situation
//! ([`crate::sweep::situation`]): `"start": [q1, ..., qD]`, `"start_velocity": [v1, ...,
//! vD]` (rad/s), `"goal": [q1, ..., qD]` (one finite number per DoF of the model, in its
//! DoF order), `"duration"`: `T` (s, > 0) or a
//! range `[min, max]` (`0 < min <= max`, s: the search chooses the duration in it,
//! [`crate::task::SituationSpec::duration_range`]), and `"tau"` (s, > 0; not with a
//! duration range, which sets tau):
//!
//! ```json
//! {"ball": {"position": [0.72, -0.2, 1.0], "radius": 0.01}, "start": [0.1, 0.2, 0.3, 0.4], "duration": 0.6}
//! ```
//!
//! [`load_entries`] returns them with the target ([`Entry`]); their lengths are checked
//! against the model when the situation is resolved (the error names the field, e.g.
//! `[1].start`). Flags given on the command line win over these keys.
//!
//! Unknown keys, wrong lengths, wrong types, non-positive radius, non-finite numbers
//! (JSON has no NaN; a bare `NaN`/`Infinity` token is reported with the key before it)
//! give [`Error::Parse`] naming the field, e.g. `field "[1].ball.radius"` or
//! `field "ball.trajectory.samples"`.

use crate::task::obstacle::DEFAULT_FLOOR;
use crate::task::{HitVelocity, Obstacle, Target};
use crate::{Error, Result};
use serde_json::{Map, Value};
use std::path::{Path, PathBuf};

pub use super::target_entries::{load_entries, parse_entries, Entry};

/// Loads a target file: one target object or an array of them (at least one).
pub fn load(path: impl AsRef<Path>) -> Result<Vec<Target>> {
    Ok(load_entries(path)?.into_iter().map(|e| e.target).collect())
}

/// Parses target JSON text; `path` labels errors.
pub fn parse_str(text: &str, path: impl AsRef<Path>) -> Result<Vec<Target>> {
    Ok(parse_entries(text, path)?
        .into_iter()
        .map(|e| e.target)
        .collect())
}

pub(super) struct Ctx {
    pub(super) path: PathBuf,
}

pub(super) fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

impl Ctx {
    pub(super) fn err(&self, field: &str, message: impl Into<String>) -> Error {
        Error::parse(&self.path, Some(format!("field \"{field}\"")), message)
    }

    pub(super) fn object<'a>(
        &self,
        v: &'a Value,
        field: &str,
        allowed: &[&str],
    ) -> Result<&'a Map<String, Value>> {
        let Value::Object(m) = v else {
            return Err(self.err(field, format!("expected an object, got {}", kind(v))));
        };
        for k in m.keys() {
            if !allowed.contains(&k.as_str()) {
                return Err(self.err(
                    &join(field, k),
                    format!("unknown key (expected one of: {})", allowed.join(", ")),
                ));
            }
        }
        Ok(m)
    }

    pub(super) fn number(&self, v: Option<&Value>, field: &str) -> Result<f64> {
        match v {
            None => Err(self.err(field, "missing (a number is required)")),
            Some(Value::Number(n)) => match n.as_f64() {
                Some(x) if x.is_finite() => Ok(x),
                _ => Err(self.err(field, "not a finite number")),
            },
            Some(other) => Err(self.err(field, format!("expected a number, got {}", kind(other)))),
        }
    }

    pub(super) fn array<const N: usize>(&self, v: Option<&Value>, field: &str) -> Result<[f64; N]> {
        let Some(v) = v else {
            return Err(self.err(
                field,
                format!("missing (an array of {N} numbers is required)"),
            ));
        };
        let Value::Array(a) = v else {
            return Err(self.err(
                field,
                format!("expected an array of {N} numbers, got {}", kind(v)),
            ));
        };
        if a.len() != N {
            return Err(self.err(field, format!("expected {N} numbers, got {}", a.len())));
        }
        let mut out = [0.0; N];
        for (i, x) in a.iter().enumerate() {
            out[i] = self.number(Some(x), &format!("{field}[{i}]"))?;
        }
        Ok(out)
    }

    /// One target object at field `prefix` (empty: the top level): its keys checked, then
    /// exactly one of `ball` ([`Ctx::ball`]) or `obstacle` ([`Ctx::obstacle`]).
    pub(super) fn target(&self, v: &Value, prefix: &str) -> Result<Target> {
        let here = if prefix.is_empty() {
            "(top level)"
        } else {
            prefix
        };
        let m = self
            .object(
                v,
                here,
                &[
                    "ball",
                    "obstacle",
                    "start",
                    "start_velocity",
                    "goal",
                    "duration",
                    "tau",
                ],
            )
            .map_err(|e| match (e, prefix.is_empty()) {
                (
                    Error::Parse {
                        location, message, ..
                    },
                    true,
                ) => Error::parse(
                    &self.path,
                    location.map(|l| l.replace("(top level).", "")),
                    message,
                ),
                (e, _) => e,
            })?;
        let kinds = ["ball", "obstacle"]
            .iter()
            .filter(|k| m.contains_key(**k))
            .count();
        if kinds != 1 {
            return Err(self.err(
                here,
                format!("expected exactly one of `ball` or `obstacle`, got {kinds}"),
            ));
        }
        if let Some(b) = m.get("ball") {
            return self.ball(b, &join(prefix, "ball")).map(Target::Ball);
        }
        let o = m.get("obstacle").expect("one key, not ball");
        self.obstacle(o, &join(prefix, "obstacle"))
            .map(Target::Obstacle)
    }

    /// An `obstacle` object at field `f`: `height`, optional `floor` (below the height)
    /// and `margin` (`>= 0`), and the `footprint` `{min, max}` (min below max).
    fn obstacle(&self, o: &Value, f: &str) -> Result<Obstacle> {
        let o = self.object(o, f, &["height", "floor", "footprint", "margin"])?;
        let height = self.number(o.get("height"), &join(f, "height"))?;
        let floor = match o.get("floor") {
            None => DEFAULT_FLOOR,
            v => self.number(v, &join(f, "floor"))?,
        };
        if floor >= height {
            return Err(self.err(
                &join(f, "floor"),
                format!("must be below height {height}, got {floor}"),
            ));
        }
        let margin = match o.get("margin") {
            None => 0.0,
            v => self.number(v, &join(f, "margin"))?,
        };
        if margin < 0.0 {
            return Err(self.err(
                &join(f, "margin"),
                format!("must be >= 0 (metres), got {margin}"),
            ));
        }
        let ff = join(f, "footprint");
        let Some(fp) = o.get("footprint") else {
            return Err(self.err(
                &ff,
                "missing (an object {\"min\": [x, y], \"max\": [x, y]} is required)",
            ));
        };
        let fp = self.object(fp, &ff, &["min", "max"])?;
        let footprint_min = self.array::<2>(fp.get("min"), &join(&ff, "min"))?;
        let footprint_max = self.array::<2>(fp.get("max"), &join(&ff, "max"))?;
        for a in 0..2 {
            if footprint_min[a] >= footprint_max[a] {
                return Err(self.err(
                    &ff,
                    format!("min {footprint_min:?} must be below max {footprint_max:?} in x and y"),
                ));
            }
        }
        Ok(Obstacle {
            height,
            floor,
            footprint_min,
            footprint_max,
            margin,
        })
    }
}

impl Ctx {
    /// The optional `velocity` + `velocity_tolerance` or `speed` of a ball object `b`
    /// (field prefix `f`).
    pub(super) fn hit_velocity(
        &self,
        b: &Map<String, Value>,
        f: &str,
    ) -> Result<Option<HitVelocity>> {
        let present = |k: &str| !matches!(b.get(k), None | Some(Value::Null));
        let (vel, tol, speed) = (
            present("velocity"),
            present("velocity_tolerance"),
            present("speed"),
        );
        if vel && speed {
            return Err(self.err(
                &join(f, "speed"),
                "give either `velocity` (with `velocity_tolerance`) or `speed`, not both",
            ));
        }
        if tol && !vel {
            return Err(self.err(
                &join(f, "velocity_tolerance"),
                "only allowed together with `velocity` ([vx, vy, vz], m/s)",
            ));
        }
        if vel {
            let velocity = self.array::<3>(b.get("velocity"), &join(f, "velocity"))?;
            let tf = join(f, "velocity_tolerance");
            if !tol {
                return Err(self.err(&tf, "missing (required with `velocity`, m/s, > 0)"));
            }
            let tolerance = self.number(b.get("velocity_tolerance"), &tf)?;
            if tolerance <= 0.0 {
                return Err(self.err(&tf, format!("must be > 0 (m/s), got {tolerance}")));
            }
            return Ok(Some(HitVelocity::Velocity {
                velocity,
                tolerance,
            }));
        }
        if speed {
            let sf = join(f, "speed");
            let [min, max] = self.array::<2>(b.get("speed"), &sf)?;
            if min < 0.0 || max < min || max <= 0.0 {
                return Err(self.err(
                    &sf,
                    format!("expected [min, max] with 0 <= min <= max, max > 0 (m/s), got [{min}, {max}]"),
                ));
            }
            return Ok(Some(HitVelocity::Speed { min, max }));
        }
        Ok(None)
    }
}

pub(super) fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::Ball;

    #[test]
    fn a_serialised_target_parses_back_to_itself() {
        let text = r#"[{"ball": {"position": [0.45, -0.3, -0.05], "radius": 0.02, "window": [0.2, 0.9]}},
            {"ball": {"position": [0.1, 0.2, 0.3], "radius": 0.01}},
            {"ball": {"position": [0.1, 0.2, 0.3], "radius": 0.01, "velocity": [1.0, 0.5, 0.0], "velocity_tolerance": 0.3}},
            {"ball": {"position": [0.1, 0.2, 0.3], "radius": 0.01, "speed": [1.0, 2.5]}},
            {"obstacle": {"height": -0.1, "floor": -1.2, "footprint": {"min": [0.25, -0.15], "max": [0.4, 0.05]}, "margin": 0.02}}]"#;
        let targets = parse_str(text, "t.json").unwrap();
        let back = serde_json::to_string(&targets).unwrap();
        assert_eq!(parse_str(&back, "back.json").unwrap(), targets);
        assert_eq!(
            targets[3],
            Target::Ball(Ball {
                position: [0.1, 0.2, 0.3],
                radius: 0.01,
                window: None,
                hit_velocity: Some(HitVelocity::Speed { min: 1.0, max: 2.5 }),
                track: None,
                racket: None,
            })
        );
        let objective = crate::engine::Objective::from(&targets[4]);
        assert_eq!(
            objective,
            crate::engine::Objective::Obstacle(crate::engine::ObstacleSpec {
                x: (0.25, 0.4),
                y: (-0.15, 0.05),
                top: -0.1,
                margin: 0.02,
            })
        );
    }

    #[test]
    fn velocity_fields_are_checked_strictly() {
        let bad = |body: &str, field: &str| {
            let text = format!(r#"{{"ball": {{"position": [0, 0, 0], "radius": 0.01, {body}}}}}"#);
            let e = parse_str(&text, "t.json").unwrap_err().to_string();
            assert!(e.contains(field), "{body}: {e}");
        };
        bad(r#""velocity": [1, 0, 0]"#, "ball.velocity_tolerance");
        bad(
            r#""velocity": [1, 0], "velocity_tolerance": 0.1"#,
            "ball.velocity",
        );
        bad(
            r#""velocity": [1, 0, 0], "velocity_tolerance": 0"#,
            "ball.velocity_tolerance",
        );
        bad(r#""velocity_tolerance": 0.1"#, "ball.velocity_tolerance");
        bad(r#""speed": [2, 1]"#, "ball.speed");
        bad(r#""speed": [-1, 1]"#, "ball.speed");
        bad(
            r#""speed": [1, 2], "velocity": [1, 0, 0], "velocity_tolerance": 0.1"#,
            "ball.speed",
        );
        bad(r#""speed": "fast""#, "ball.speed");
        bad(
            r#""velocity": [1, 0, "x"], "velocity_tolerance": 0.1"#,
            "ball.velocity[2]",
        );
    }
}
