//! The checks of [`super::Problem::from_parts`]: the setup's sizes and values, the arm's
//! chain against the model, and the objective's tables (the ball's sample window, a
//! strike's ball per sample and racket axis; see the parent module's docs).

use super::{ChainF32, Objective, RolloutSetup, MAX_DOFS, MAX_STEPS, MAX_STYLES};
use crate::{Error, Result};

/// Every entry of `v` finite, else an error naming `what` and the entry.
pub(super) fn finite_all(what: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(Error::invalid(
            what,
            format!("entry {i} is {} (expected a finite number)", v[i]),
        )),
        None => Ok(()),
    }
}

/// The setup's sizes (`dofs`, `n_styles`, `y0`, `goal`, start velocity) and values
/// (finite, `tau > 0`, `dt > 0`, `1 <= steps <= MAX_STEPS`).
pub(super) fn setup(dofs: usize, n_styles: usize, setup: &RolloutSetup) -> Result<()> {
    if dofs == 0 || dofs > MAX_DOFS {
        return Err(Error::invalid(
            "dofs",
            format!("{dofs} DoFs (expected 1..={MAX_DOFS})"),
        ));
    }
    if n_styles == 0 || n_styles > MAX_STYLES {
        return Err(Error::invalid(
            "styles",
            format!("{n_styles} style dimensions (expected 1..={MAX_STYLES})"),
        ));
    }
    if setup.y0.len() != dofs {
        return Err(Error::Dimension {
            what: "y0".into(),
            expected: dofs,
            got: setup.y0.len(),
        });
    }
    if setup.goal.len() != dofs {
        return Err(Error::Dimension {
            what: "goal".into(),
            expected: dofs,
            got: setup.goal.len(),
        });
    }
    finite_all("y0", &setup.y0)?;
    finite_all("goal", &setup.goal)?;
    if !setup.v0.is_empty() && setup.v0.len() != dofs {
        return Err(Error::Dimension {
            what: "start_velocity".into(),
            expected: dofs,
            got: setup.v0.len(),
        });
    }
    finite_all("start_velocity", &setup.v0)?;
    if !(setup.tau.is_finite() && setup.tau > 0.0) {
        return Err(Error::invalid(
            "tau",
            format!("{} (expected a finite tau > 0)", setup.tau),
        ));
    }
    if !(setup.dt.is_finite() && setup.dt > 0.0) {
        return Err(Error::invalid(
            "dt",
            format!("{} (expected a finite dt > 0)", setup.dt),
        ));
    }
    // sample indices are carried in f32 lanes on the CPU backend: exact up to 2^24
    if setup.steps == 0 || setup.steps > MAX_STEPS {
        return Err(Error::invalid(
            "steps",
            format!("{} (expected 1..={MAX_STEPS})", setup.steps),
        ));
    }
    Ok(())
}

/// The chain has one joint per DoF, limits for each, and its elbow among them.
pub(super) fn chain(c: &ChainF32, dofs: usize) -> Result<()> {
    if c.joints() != dofs {
        return Err(Error::Dimension {
            what: "arm joints (must equal the model's DoFs)".into(),
            expected: dofs,
            got: c.joints(),
        });
    }
    if c.lo.len() != dofs || c.hi.len() != dofs {
        return Err(Error::Dimension {
            what: "joint limits".into(),
            expected: dofs,
            got: c.lo.len().min(c.hi.len()),
        });
    }
    if c.elbow() >= dofs {
        return Err(Error::invalid(
            "elbow",
            format!("elbow joint {} of a {dofs}-joint arm", c.elbow()),
        ));
    }
    Ok(())
}

/// Execution tables fit the chain: one limit row per joint, shapes on existing bodies,
/// pairs of existing links.
pub(super) fn exec(t: &crate::engine::execution::ExecTables, c: &ChainF32) -> Result<()> {
    let dofs = c.joints();
    if t.limits.len() != dofs {
        return Err(Error::Dimension {
            what: "execution limits (one per joint)".into(),
            expected: dofs,
            got: t.limits.len(),
        });
    }
    let n = t.shapes.len() as u32;
    let links = t.ranges.len() as u32;
    if let Some(r) = t
        .ranges
        .iter()
        .find(|r| r.0 > r.1 || r.1 > n || r.2 as usize > dofs)
    {
        return Err(Error::invalid(
            "execution shapes",
            format!("link range {r:?} (expected shapes within {n}, body <= {dofs})"),
        ));
    }
    if let Some(p) = t.pairs.iter().find(|p| p.0 >= links || p.1 >= links) {
        return Err(Error::invalid(
            "execution pairs",
            format!("pair {p:?} of {links} links"),
        ));
    }
    Ok(())
}

/// The sample window `(k_lo, k_hi)`, the strike's ball per sample and its racket axis.
pub(super) type ObjectiveTables = ((u32, u32), Vec<[f32; 4]>, [f32; 3]);

/// The objective's sample window, ball table and racket axis (an arm where it needs one).
pub(super) fn objective(
    objective: &Objective,
    chain: Option<&ChainF32>,
    setup: &RolloutSetup,
) -> Result<ObjectiveTables> {
    let mut k_window = (0u32, setup.steps as u32);
    let mut ball_table = Vec::new();
    let mut racket_axis = [0.0f32; 3];
    match objective {
        Objective::Joint => {}
        Objective::Ball(b) => {
            if chain.is_none() {
                return Err(Error::invalid("target", "a ball target needs an arm"));
            }
            finite_all("ball position", &b.position)?;
            if !(b.radius.is_finite() && b.radius >= 0.0) {
                return Err(Error::invalid(
                    "ball radius",
                    format!("{} (expected >= 0)", b.radius),
                ));
            }
            let (k0, k1) = ball_window(setup, b.window)?;
            k_window = (k0 as u32, k1 as u32);
            if let (Some(st), Some(c)) = (&b.strike, chain) {
                ball_table = strike_table(&st.track, setup)?;
                racket_axis = tip_axis(c, st.axis)?;
            }
        }
        Objective::Obstacle(o) => {
            if chain.is_none() {
                return Err(Error::invalid("target", "an obstacle target needs an arm"));
            }
            finite_all("obstacle", &[o.x.0, o.x.1, o.y.0, o.y.1, o.top, o.margin])?;
            if !(o.x.0 < o.x.1 && o.y.0 < o.y.1) {
                return Err(Error::invalid(
                    "obstacle footprint",
                    "expected x_lo < x_hi and y_lo < y_hi",
                ));
            }
        }
    }
    Ok((k_window, ball_table, racket_axis))
}

/// A strike's ball per sample, `[x, y, z, valid]` in f32 from the f64 track (see the
/// module docs); a non-finite position where the track has one is an error.
fn strike_table(
    track: &crate::task::track::BallTrack,
    setup: &RolloutSetup,
) -> Result<Vec<[f32; 4]>> {
    (0..=setup.steps)
        .map(|k| {
            let t = k as f64 * setup.dt;
            match track.position(t) {
                None => Ok([0.0; 4]),
                Some(b) if b.iter().all(|v| v.is_finite()) => {
                    Ok([b[0] as f32, b[1] as f32, b[2] as f32, 1.0])
                }
                Some(b) => Err(Error::invalid(
                    "ball track",
                    format!("position {b:?} at t = {t} s (sample {k}) is not finite"),
                )),
            }
        })
        .collect()
}

/// `a' = F_tip.R axis` (axis normalised in f64; it must be finite and within 1e-3 of
/// unit length), rounded to f32.
fn tip_axis(chain: &ChainF32, axis: [f64; 3]) -> Result<[f32; 3]> {
    let len = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if !(len.is_finite() && (len - 1.0).abs() <= 1e-3) {
        return Err(Error::invalid(
            "racket axis",
            format!("{axis:?} (expected a finite unit vector)"),
        ));
    }
    let a = axis.map(|v| v / len);
    let rot = match chain.zchain.fixed.last() {
        Some(f) => f.rot,
        None => return Err(Error::invalid("arm", "a chain without a tip frame")),
    };
    Ok(std::array::from_fn(|r| {
        (rot[r][0] as f64 * a[0] + rot[r][1] as f64 * a[1] + rot[r][2] as f64 * a[2]) as f32
    }))
}

/// The samples `(k0, k1)` (inclusive) a ball with time `window` `[t0, t1]` (s) scores
/// under `setup`: those with `t0 <= k dt <= t1` (a slack of `1e-9 dt`, so that
/// `k dt == t0` counts); no window: every sample; an empty window: `(1, 0)` (no sample
/// scored, measure `+inf`). An invalid window (non-finite, `t0 > t1`) is an error.
pub fn ball_window(setup: &RolloutSetup, window: Option<(f64, f64)>) -> Result<(usize, usize)> {
    let Some((t0, t1)) = window else {
        return Ok((0, setup.steps));
    };
    if !(t0.is_finite() && t1.is_finite() && t0 <= t1) {
        return Err(Error::invalid(
            "ball window",
            format!("[{t0}, {t1}] (expected finite t0 <= t1)"),
        ));
    }
    let eps = 1e-9 * setup.dt;
    let lo = ((t0 - eps) / setup.dt).ceil().max(0.0);
    let hi = ((t1 + eps) / setup.dt).floor().min(setup.steps as f64);
    if hi < lo {
        Ok((1, 0))
    } else {
        Ok((lo as usize, hi as usize))
    }
}
