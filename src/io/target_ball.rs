//! The parts of a ball target that a flying ball adds (issue 22): where the ball is (a
//! resting `position` or a flying `trajectory`) and the racket's face at the hit
//! (`racket_normal`, `racket_normal_tolerance`, `racket_axis`). Part of
//! [`crate::io::target`], whose docs describe the format.

use serde_json::{Map, Value};

use super::target::{join, kind, Ctx};
use crate::task::ball::{RacketNormal, DEFAULT_RACKET_AXIS};
use crate::task::track::{BallTrack, Ballistic, SplineTrack, DEFAULT_GRAVITY};
use crate::task::Ball;
use crate::{Error, Result};

/// The keys of a ballistic `trajectory`.
const BALLISTIC_KEYS: [&str; 4] = ["time", "position", "velocity", "gravity"];

/// Whether `m` gives `key` (a `null` counts as absent).
pub(super) fn present(m: &Map<String, Value>, key: &str) -> bool {
    !matches!(m.get(key), None | Some(Value::Null))
}

impl Ctx {
    /// A `ball` object at field `f`: where it is ([`Ctx::ball_place`]), its `radius`
    /// (`> 0`), an optional time `window` `[t0, t1]`, the hit velocity and the racket face.
    pub(super) fn ball(&self, b: &Value, f: &str) -> Result<Ball> {
        let b = self.object(
            b,
            f,
            &[
                "position",
                "trajectory",
                "radius",
                "window",
                "velocity",
                "velocity_tolerance",
                "speed",
                "racket_normal",
                "racket_normal_tolerance",
                "racket_axis",
            ],
        )?;
        let (position, track) = self.ball_place(b, f)?;
        let radius = self.number(b.get("radius"), &join(f, "radius"))?;
        if radius <= 0.0 {
            return Err(self.err(
                &join(f, "radius"),
                format!("must be > 0 (metres), got {radius}"),
            ));
        }
        let window = match b.get("window") {
            None | Some(Value::Null) => None,
            w => {
                let [t0, t1] = self.array::<2>(w, &join(f, "window"))?;
                if t0 < 0.0 || t1 < t0 {
                    return Err(self.err(
                        &join(f, "window"),
                        format!("expected [t0, t1] with 0 <= t0 <= t1 (seconds), got [{t0}, {t1}]"),
                    ));
                }
                Some((t0, t1))
            }
        };
        let hit_velocity = self.hit_velocity(b, f)?;
        let racket = self.racket(b, f)?;
        Ok(Ball {
            position,
            radius,
            window,
            hit_velocity,
            track,
            racket,
        })
    }

    /// A ball's centre and track from its `position` (at rest) or `trajectory` (flying):
    /// exactly one of them. A flying ball's `position` is the track's at its reference
    /// time (ballistic: `time`; samples: the first), for labels only.
    pub(super) fn ball_place(
        &self,
        b: &Map<String, Value>,
        f: &str,
    ) -> Result<([f64; 3], Option<BallTrack>)> {
        match (present(b, "position"), present(b, "trajectory")) {
            (true, true) => Err(self.err(
                &join(f, "trajectory"),
                "give either `position` (a ball at rest) or `trajectory` (a flying ball), not both",
            )),
            (false, true) => {
                let track = self.trajectory(&b["trajectory"], &join(f, "trajectory"))?;
                let position = match &track {
                    BallTrack::Ballistic(t) => t.position,
                    BallTrack::Spline(s) => s.position(s.span().0).expect("inside its span"),
                };
                Ok((position, Some(track)))
            }
            (true, false) => Ok((
                self.array::<3>(b.get("position"), &join(f, "position"))?,
                None,
            )),
            (false, false) => Err(self.err(
                &join(f, "position"),
                "missing (a ball needs `position` [x, y, z] at rest, or a `trajectory`: \
                 {\"time\", \"position\", \"velocity\"[, \"gravity\"]} or {\"samples\": [[t, x, y, z], ...]})",
            )),
        }
    }

    /// A `trajectory` object: ballistic or predicted samples.
    fn trajectory(&self, v: &Value, f: &str) -> Result<BallTrack> {
        if !matches!(v, Value::Object(_)) {
            return Err(self.err(
                f,
                format!(
                    "expected an object {{\"time\": t0, \"position\": [x, y, z], \"velocity\": [vx, vy, vz]}} \
                     or {{\"samples\": [[t, x, y, z], ...]}}, got {}",
                    kind(v)
                ),
            ));
        }
        let mut allowed = BALLISTIC_KEYS.to_vec();
        allowed.push("samples");
        let m = self.object(v, f, &allowed)?;
        if present(m, "samples") {
            if let Some(k) = BALLISTIC_KEYS.iter().find(|k| m.contains_key(**k)) {
                return Err(self.err(
                    &join(f, k),
                    "give either `samples` (a predicted track) or the ballistic `time`, \
                     `position`, `velocity` (and `gravity`), not both",
                ));
            }
            return self.samples(&m["samples"], &join(f, "samples"));
        }
        let time = self.number(m.get("time"), &join(f, "time"))?;
        let position = self.array::<3>(m.get("position"), &join(f, "position"))?;
        let velocity = self.array::<3>(m.get("velocity"), &join(f, "velocity"))?;
        let gravity = if present(m, "gravity") {
            self.array::<3>(m.get("gravity"), &join(f, "gravity"))?
        } else {
            DEFAULT_GRAVITY
        };
        Ok(BallTrack::Ballistic(Ballistic {
            t0: time,
            position,
            velocity,
            gravity,
        }))
    }

    /// `samples`: `[[t, x, y, z], ...]`, at least 4, `t` strictly increasing.
    fn samples(&self, v: &Value, f: &str) -> Result<BallTrack> {
        let Value::Array(a) = v else {
            return Err(self.err(
                f,
                format!(
                    "expected an array of samples [t, x, y, z] (at least 4), got {}",
                    kind(v)
                ),
            ));
        };
        let samples = a
            .iter()
            .enumerate()
            .map(|(i, s)| self.array::<4>(Some(s), &format!("{f}[{i}]")))
            .collect::<Result<Vec<[f64; 4]>>>()?;
        let track = SplineTrack::new(&samples, f).map_err(|e| match e {
            Error::Invalid { message, .. } => self.err(f, message),
            e => e,
        })?;
        Ok(BallTrack::Spline(track))
    }

    /// The optional racket face at the hit: `racket_normal` with
    /// `racket_normal_tolerance` (required with it, degrees in (0, 180]) and
    /// `racket_axis` (default [`DEFAULT_RACKET_AXIS`]); both only with `racket_normal`.
    pub(super) fn racket(&self, b: &Map<String, Value>, f: &str) -> Result<Option<RacketNormal>> {
        let (nf, tf, af) = (
            join(f, "racket_normal"),
            join(f, "racket_normal_tolerance"),
            join(f, "racket_axis"),
        );
        if !present(b, "racket_normal") {
            for (key, field) in [("racket_normal_tolerance", &tf), ("racket_axis", &af)] {
                if present(b, key) {
                    return Err(self.err(
                        field,
                        "only allowed together with `racket_normal` ([nx, ny, nz], base frame)",
                    ));
                }
            }
            return Ok(None);
        }
        let normal = self.unit(self.array::<3>(b.get("racket_normal"), &nf)?, &nf)?;
        if !present(b, "racket_normal_tolerance") {
            return Err(self.err(
                &tf,
                "missing (required with `racket_normal`, degrees, > 0 and <= 180)",
            ));
        }
        let tolerance_deg = self.number(b.get("racket_normal_tolerance"), &tf)?;
        if !(tolerance_deg > 0.0 && tolerance_deg <= 180.0) {
            return Err(self.err(
                &tf,
                format!("must be > 0 and <= 180 (degrees), got {tolerance_deg}"),
            ));
        }
        let axis = if present(b, "racket_axis") {
            self.unit(self.array::<3>(b.get("racket_axis"), &af)?, &af)?
        } else {
            DEFAULT_RACKET_AXIS
        };
        Ok(Some(RacketNormal {
            normal,
            axis,
            tolerance_deg,
        }))
    }

    /// `v` (finite) as a unit vector; zero is an error. A vector this function returned
    /// comes back unchanged, so a written target reads back bit for bit.
    fn unit(&self, v: [f64; 3], field: &str) -> Result<[f64; 3]> {
        let scale = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        if scale == 0.0 {
            return Err(self.err(
                field,
                "must be nonzero (a direction: any length, normalised)",
            ));
        }
        Ok(unit(v))
    }
}

/// `v / |v|` for a finite nonzero `v`; a `v` already of unit length (`|v . v - 1| <= 8
/// eps`) comes back unchanged, so that `unit(unit(v)) == unit(v)` and a written normal
/// reads back bit for bit. Scaled first so that huge or tiny components neither overflow
/// nor underflow.
pub(super) fn unit(v: [f64; 3]) -> [f64; 3] {
    let sq = |u: [f64; 3]| u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    if (sq(v) - 1.0).abs() <= 8.0 * f64::EPSILON {
        return v;
    }
    let scale = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let u = v.map(|x| x / scale);
    let n = sq(u).sqrt();
    u.map(|x| x / n)
}

#[cfg(test)]
mod tests {
    use super::unit;

    #[test]
    fn unit_is_idempotent_and_safe_at_the_extremes() {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..20000 {
            let v = [rnd(), rnd(), rnd()];
            if v == [0.0; 3] {
                continue;
            }
            let u = unit(v);
            assert_eq!(unit(u), u, "{v:?}");
            let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
            assert!((n - 1.0).abs() < 1e-15, "{v:?}: {n}");
        }
        for v in [[1e308, 1e308, -1e308], [5e-324, 0.0, 0.0], [0.0, 3.0, 4.0]] {
            let u = unit(v);
            assert!(u.iter().all(|x| x.is_finite()), "{v:?}: {u:?}");
            assert_eq!(unit(u), u);
        }
        assert_eq!(unit([0.0, 3.0, 4.0]), [0.0, 0.6, 0.8]);
        assert_eq!(unit([0.0, -2.0, 0.0]), [0.0, -1.0, 0.0]);
    }
}
