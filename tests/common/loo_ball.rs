//! The flying ball of a left-out strike of the strikes set (issue 22's leave-one-out):
//! shared by `tests/strikes_loo.rs` and `examples/strikes_loo.rs` (which includes this
//! file by `#[path]`).

use sdmp::task::track::{BallTrack, Ballistic, DEFAULT_GRAVITY};
use sdmp::task::{Ball, HitVelocity, RacketNormal};

/// The ball's velocity at the hit: 4 m/s along the unit direction `d`.
fn v_hit(d: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| 4.0 * d[i])
}

/// The flying ball of strike `k` (0-based) from its manifest entry (`tests/strikes_loo.rs`
/// and `examples/strikes_loo.rs` share it; see the test's module docs).
pub fn incoming(entry: &serde_json::Value, k: usize) -> Ball {
    let v3 =
        |v: &serde_json::Value| -> [f64; 3] { std::array::from_fn(|i| v[i].as_f64().unwrap()) };
    let norm = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let unit = |a: [f64; 3]| a.map(|x| x / norm(a));
    let (p_h, t_h, v_r) = (
        v3(&entry["ball"]),
        entry["hit_time"].as_f64().unwrap(),
        v3(&entry["racket_velocity"]),
    );
    let w = unit(v_r);
    let least = (0..3)
        .min_by(|&i, &j| w[i].abs().total_cmp(&w[j].abs()))
        .unwrap();
    let mut e = [0.0; 3];
    e[least] = 1.0;
    let e1 = unit(cross(w, e));
    let e2 = cross(w, e1);
    let frac = |x: f64| x - x.floor();
    let psi = 2.0 * std::f64::consts::PI * frac(k as f64 * std::f64::consts::SQRT_2);
    let a: [f64; 3] = std::array::from_fn(|i| psi.cos() * e1[i] + psi.sin() * e2[i]);
    let theta = (20.0 + 10.0 * frac(k as f64 * 0.5 * (1.0 + 5f64.sqrt()))).to_radians();
    let back = w.map(|x| -x);
    let axb = cross(a, back);
    let d: [f64; 3] = std::array::from_fn(|i| theta.cos() * back[i] + theta.sin() * axb[i]);
    // the construction: 4 m/s, theta off the line of v_r
    let off = (d[0] * back[0] + d[1] * back[1] + d[2] * back[2])
        .acos()
        .to_degrees();
    assert!(
        (norm(d) - 1.0).abs() < 1e-12 && (20.0 - 1e-9..=30.0).contains(&off),
        "{off}"
    );
    let mut axis = [0.0; 3];
    axis[k % 3] = 1.0;
    let mut ball = Ball::flying(
        BallTrack::Ballistic(Ballistic::through(p_h, v_hit(d), t_h, DEFAULT_GRAVITY)),
        0.01,
    );
    ball.hit_velocity = Some(HitVelocity::Velocity {
        velocity: v_r,
        tolerance: 0.5,
    });
    ball.racket = Some(RacketNormal {
        normal: unit(v3(&entry["racket_frame"][["x", "y", "z"][k % 3]])),
        axis,
        tolerance_deg: 15.0,
    });
    ball
}
