//! Growing a map past its box where it hits (`sdmp-sweep map --grow L`): points only
//! where a hit exists.
//!
//! The box is cut into the lattice of [`super::lattice`]: cells `k in Z^3` with centres
//! `p(k)` and rings `ring(k)` (0: the box's own cells, `r >= 1`: the `r`-th shell
//! around it); a box ball lies in the cell that holds it.
//!
//! Growth goes ring by ring, `r = 1, 2, ...`:
//!
//! ```text
//! candidates_r = { k : ring(k) = r, dist(p(k), box) <= L, |k - k'|_inf = 1 for some hit k' of ring r - 1 }
//! ```
//!
//! (ring 0's hits are the box's hit balls: only those in its outer layer of cells have
//! ring-1 neighbours, the hit balls near its faces; the 26 neighbours count, so edges and
//! corners grow too). Each candidate's centre is solved with the map's per-ball rule
//! (the same function as the box's balls, [`super::build::BallSolver::solve`]); the hits
//! are kept ([`GrownBall`]), the misses dropped, and the next ring grows from the new
//! hits only, until a ring has no hit or no candidate within `L` of the box. `dist` is
//! the Euclidean distance to the box, 0 inside.
//!
//! The grown balls are a deterministic function of the box's hit balls (their cells) and
//! of the per-ball rule, so a sharded build grows once its parts are merged
//! ([`super::shard::merge`]) and equals the one-process map.

use std::collections::BTreeSet;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::file::{GrownBall, MapBall};
use super::lattice::{neighbours, BallBox, GrowSpec};
use crate::Result;

pub use super::lattice::{check_spec, outside_distance, Lattice, MAX_CELLS};

/// A hit found by the per-ball rule: the most natural style and its naturalness.
#[derive(Debug, Clone, PartialEq)]
pub struct BallHit {
    /// The style.
    pub style: Vec<f64>,
    /// Its naturalness (Mahalanobis distance to the demonstrations' styles).
    pub naturalness: f64,
}

/// The candidates of ring `r` grown from the hit cells `seeds` (of ring `r - 1`), in
/// lexicographic cell order.
fn candidates(lat: &Lattice, seeds: &[[i32; 3]], r: u32, distance: f64) -> Vec<[i32; 3]> {
    let mut out = BTreeSet::new();
    for &s in seeds {
        for k in neighbours(s) {
            if lat.ring(k) == r && lat.in_region(k, distance) {
                out.insert(k);
            }
        }
    }
    out.into_iter().collect()
}

/// Grows the map past `ball_box` from its hit `balls` (see the module docs) and returns
/// the grown hits, ring by ring, each ring in lexicographic cell order. `solve` is the
/// map's per-ball rule (`Ok(None)`: no hit); `progress(done, total)` is called after
/// every solved candidate, `total` counting the rings started so far.
pub fn grow(
    ball_box: &BallBox,
    spec: &GrowSpec,
    balls: &[MapBall],
    solve: &(dyn Fn([f64; 3]) -> Result<Option<BallHit>> + Sync),
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<GrownBall>> {
    let lat = check_spec(ball_box, spec, "--grow")?;
    let mut seeds: Vec<[i32; 3]> = balls
        .iter()
        .filter(|b| b.style.is_some())
        .map(|b| lat.cell_of(b.position))
        .collect();
    seeds.sort_unstable();
    seeds.dedup();
    let mut grown = Vec::new();
    let (done, mut total) = (AtomicUsize::new(0), 0usize);
    for r in 1..=lat.max_ring(spec.distance) {
        let cand = candidates(&lat, &seeds, r, spec.distance);
        if cand.is_empty() {
            break;
        }
        total += cand.len();
        let solved = cand
            .par_iter()
            .map(|&cell| -> Result<Option<GrownBall>> {
                let position = lat.position(cell);
                let hit = solve(position)?;
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                Ok(hit.map(|h| GrownBall {
                    cell,
                    position,
                    style: h.style,
                    naturalness: h.naturalness,
                }))
            })
            .collect::<Result<Vec<Option<GrownBall>>>>()?;
        let ring: Vec<GrownBall> = solved.into_iter().flatten().collect();
        if ring.is_empty() {
            break;
        }
        seeds = ring.iter().map(|g| g.cell).collect();
        grown.extend(ring);
    }
    Ok(grown)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The file's check of grown balls ([`crate::map::lattice::check_grown`]) on
    /// `balls` and `grown`.
    fn check_grown(
        b: &BallBox,
        spec: &GrowSpec,
        balls: &[MapBall],
        grown: &[GrownBall],
    ) -> std::result::Result<(), (usize, String)> {
        crate::map::lattice::check_grown(
            b,
            spec,
            balls
                .iter()
                .filter(|b| b.style.is_some())
                .map(|b| b.position),
            grown.iter().map(|g| (g.cell, g.position)),
        )
    }

    fn hit(i: u32, p: [f64; 3]) -> MapBall {
        MapBall {
            index: i,
            position: p,
            style: Some(vec![0.0]),
            naturalness: Some(0.0),
        }
    }

    /// A rule that hits only for x >= 0: growth goes out past the faces x = 1 (two
    /// rings within 0.3), and the x < 0 side stays empty; only the cells next to the box
    /// hit near its face grow in ring 1.
    #[test]
    fn growth_follows_the_hits_and_stops_where_they_stop() {
        let b = BallBox {
            min: [0.0; 3],
            max: [1.0; 3],
        };
        let spec = GrowSpec {
            distance: 0.3,
            spacing: 0.25,
        };
        // One hit ball near the face x = 1, one deep inside.
        let balls = vec![hit(0, [0.9, 0.6, 0.6]), hit(1, [0.4, 0.4, 0.4])];
        let solve = |p: [f64; 3]| -> Result<Option<BallHit>> {
            Ok((p[0] >= 0.0).then(|| BallHit {
                style: vec![p[0]],
                naturalness: 1.0,
            }))
        };
        let g = grow(&b, &spec, &balls, &solve, &|_, _| {}).unwrap();
        // Ring 1: the 9 cells at x index 4 around (3, 2, 2).
        let r1: Vec<_> = g.iter().filter(|x| x.cell[0] == 4).collect();
        assert_eq!(r1.len(), 9, "{g:?}");
        assert!(g.iter().all(|x| x.position[0] > 1.0));
        // Ring 2 (x index 5, centre 1.375 - 1 = 0.375 > 0.3 out): none within 0.3.
        assert!(g.iter().all(|x| x.cell[0] == 4), "{g:?}");
        assert!(check_grown(&b, &spec, &balls, &g).is_ok());
        // A rule that never hits grows nothing.
        let none = |_: [f64; 3]| -> Result<Option<BallHit>> { Ok(None) };
        assert!(grow(&b, &spec, &balls, &none, &|_, _| {})
            .unwrap()
            .is_empty());
        // Bigger distance: ring 2 grows from ring 1's hits (9 -> 25 cells).
        let far = GrowSpec {
            distance: 0.5,
            spacing: 0.25,
        };
        let g2 = grow(&b, &far, &balls, &solve, &|_, _| {}).unwrap();
        assert_eq!(g2.iter().filter(|x| x.cell[0] == 5).count(), 25, "{g2:?}");
        assert!(check_grown(&b, &far, &balls, &g2).is_ok());
        // The checker refuses a ball with no seed, a moved ball and a repeated one.
        let mut bad = g.clone();
        bad[0].position[1] += 1e-3;
        assert_eq!(check_grown(&b, &spec, &balls, &bad).unwrap_err().0, 0);
        let mut bad = g.clone();
        bad.push(g[0].clone());
        assert!(check_grown(&b, &spec, &balls, &bad).is_err());
        let lonely = vec![hit(1, [0.4, 0.4, 0.4])];
        assert!(check_grown(&b, &spec, &lonely, &g).is_err());
    }
}
