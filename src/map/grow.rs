//! Growing a map past its box where it hits (`sdmp-sweep map --grow L`): points only
//! where a hit exists.
//!
//! The box `[min, max]` is cut into a lattice of `n_a = ceil((max_a - min_a) / spacing)`
//! cells per axis `a` (cell size `h_a = (max_a - min_a) / n_a <= spacing`), and the
//! lattice goes on past the box. Cell `k in Z^3` has its centre at
//!
//! ```text
//! p_a(k) = min_a + (k_a + 1/2) h_a,         ring(k) = max_a max(-k_a, k_a - (n_a - 1), 0)
//! ```
//!
//! ring 0 being the box's own cells, ring `r >= 1` the `r`-th shell of cells around it.
//! A box ball `c` lies in cell `floor((c_a - min_a) / h_a)` (clamped to `0..n_a`).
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

use std::collections::{BTreeSet, HashSet};
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::file::{BallBox, GrowSpec, GrownBall, MapBall};
use crate::{Error, Result};

/// Most cells per axis of a growth lattice, and most rings (bounds the cell indices and
/// the work a file can ask for).
pub const MAX_CELLS: i64 = 1 << 20;

/// The growth lattice of a box (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lattice {
    min: [f64; 3],
    max: [f64; 3],
    /// Cell size per axis, m.
    h: [f64; 3],
    /// Cells per axis inside the box.
    n: [i64; 3],
}

/// A hit found by the per-ball rule: the most natural style and its naturalness.
#[derive(Debug, Clone, PartialEq)]
pub struct BallHit {
    /// The style.
    pub style: Vec<f64>,
    /// Its naturalness (Mahalanobis distance to the demonstrations' styles).
    pub naturalness: f64,
}

/// The Euclidean distance from `p` to the box (0 inside).
pub fn outside_distance(b: &BallBox, p: [f64; 3]) -> f64 {
    (0..3)
        .map(|a| (b.min[a] - p[a]).max(p[a] - b.max[a]).max(0.0).powi(2))
        .sum::<f64>()
        .sqrt()
}

impl Lattice {
    /// The lattice of `b` at `spacing` (checked: finite, > 0, at most [`MAX_CELLS`]
    /// cells per axis). `what` labels errors.
    pub fn new(b: &BallBox, spacing: f64, what: &str) -> Result<Lattice> {
        b.validate(what)?;
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(Error::invalid(
                what,
                format!("spacing must be a finite number > 0 (m), got {spacing}"),
            ));
        }
        let mut n = [0i64; 3];
        let mut h = [0.0; 3];
        for a in 0..3 {
            let e = b.max[a] - b.min[a];
            let cells = (e / spacing).ceil().max(1.0);
            if cells > MAX_CELLS as f64 {
                return Err(Error::invalid(
                    what,
                    format!(
                        "spacing {spacing} m cuts axis {a} ({e} m) into more than {MAX_CELLS} cells"
                    ),
                ));
            }
            n[a] = cells as i64;
            h[a] = e / cells;
        }
        Ok(Lattice {
            min: b.min,
            max: b.max,
            h,
            n,
        })
    }

    /// The centre of cell `k`.
    pub fn position(&self, k: [i32; 3]) -> [f64; 3] {
        [0, 1, 2].map(|a| self.min[a] + (k[a] as f64 + 0.5) * self.h[a])
    }

    /// The ring of cell `k` (0: inside the box).
    pub fn ring(&self, k: [i32; 3]) -> u32 {
        (0..3)
            .map(|a| {
                let k = k[a] as i64;
                (-k).max(k - (self.n[a] - 1)).max(0)
            })
            .max()
            .unwrap_or(0) as u32
    }

    /// The box cell a ball inside the box lies in.
    pub fn cell_of(&self, p: [f64; 3]) -> [i32; 3] {
        [0, 1, 2].map(|a| {
            let k = ((p[a] - self.min[a]) / self.h[a]).floor();
            (k.max(0.0) as i64).min(self.n[a] - 1) as i32
        })
    }

    /// Whether cell `k` is in the grown region: outside the box, its centre within
    /// `distance` of it.
    pub fn in_region(&self, k: [i32; 3], distance: f64) -> bool {
        let b = BallBox {
            min: self.min,
            max: self.max,
        };
        self.ring(k) >= 1 && outside_distance(&b, self.position(k)) <= distance
    }

    /// The most rings `distance` can reach (a cell of ring `r` lies at least
    /// `(r - 1/2) min_a h_a` outside the box).
    pub fn max_ring(&self, distance: f64) -> u32 {
        let h = self.h[0].min(self.h[1]).min(self.h[2]);
        (distance / h + 0.5).floor().clamp(0.0, MAX_CELLS as f64) as u32
    }
}

/// The 26 neighbours of `k` (`|k' - k|_inf = 1`), in a fixed order.
fn neighbours(k: [i32; 3]) -> impl Iterator<Item = [i32; 3]> {
    (-1..=1).flat_map(move |dx| {
        (-1..=1).flat_map(move |dy| {
            (-1..=1)
                .filter(move |&dz| (dx, dy, dz) != (0, 0, 0))
                .map(move |dz| [k[0] + dx, k[1] + dy, k[2] + dz])
        })
    })
}

/// Checks a growth spec against the box: `distance` and `spacing` finite and > 0, the
/// lattice not too fine, at most [`MAX_CELLS`] rings.
pub fn check_spec(b: &BallBox, g: &GrowSpec, what: &str) -> Result<Lattice> {
    if !(g.distance.is_finite() && g.distance > 0.0) {
        return Err(Error::invalid(
            what,
            format!(
                "distance must be a finite number > 0 (m), got {}",
                g.distance
            ),
        ));
    }
    let lat = Lattice::new(b, g.spacing, what)?;
    if g.distance / lat.h.iter().copied().fold(f64::INFINITY, f64::min) > MAX_CELLS as f64 {
        return Err(Error::invalid(
            what,
            format!(
                "distance {} m is more than {MAX_CELLS} cells of {} m",
                g.distance, g.spacing
            ),
        ));
    }
    Ok(lat)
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

/// Checks that `grown` is what [`grow`] can produce from `balls` (up to the per-ball
/// rule): every cell in the grown region, the position its centre (to 1e-9 m), cells
/// distinct and ordered by ring then cell, and every ball of ring `r` next to a hit of
/// ring `r - 1` (a box hit ball for ring 1). The error names the first bad entry
/// (`grown[i]`).
pub fn check_grown(
    ball_box: &BallBox,
    spec: &GrowSpec,
    balls: &[MapBall],
    grown: &[GrownBall],
) -> std::result::Result<(), (usize, String)> {
    let lat = check_spec(ball_box, spec, "build.grow").map_err(|e| (0, e.to_string()))?;
    let mut hits: HashSet<[i32; 3]> = balls
        .iter()
        .filter(|b| b.style.is_some())
        .map(|b| lat.cell_of(b.position))
        .collect();
    let mut prev: Option<(u32, [i32; 3])> = None;
    for (i, g) in grown.iter().enumerate() {
        let r = lat.ring(g.cell);
        if !lat.in_region(g.cell, spec.distance) {
            return Err((
                i,
                format!(
                    "cell {:?} is not outside the box within {} m",
                    g.cell, spec.distance
                ),
            ));
        }
        let p = lat.position(g.cell);
        if (0..3).any(|a| (p[a] - g.position[a]).abs() > 1e-9) {
            return Err((
                i,
                format!(
                    "position {:?} is not the centre {p:?} of cell {:?}",
                    g.position, g.cell
                ),
            ));
        }
        if prev.is_some_and(|q| (r, g.cell) <= q) {
            return Err((
                i,
                "grown balls must be distinct and ordered by ring, then cell".into(),
            ));
        }
        let seeded = neighbours(g.cell).any(|k| lat.ring(k) + 1 == r && hits.contains(&k));
        if !seeded {
            return Err((
                i,
                format!(
                    "cell {:?} (ring {r}) has no hit neighbour in ring {}",
                    g.cell,
                    r - 1
                ),
            ));
        }
        prev = Some((r, g.cell));
        hits.insert(g.cell);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit() -> BallBox {
        BallBox {
            min: [0.0; 3],
            max: [1.0, 2.0, 0.5],
        }
    }

    #[test]
    fn lattice_cells_rings_and_centres() {
        let lat = Lattice::new(&unit(), 0.3, "t").unwrap();
        assert_eq!(lat.n, [4, 7, 2]);
        assert!((lat.h[0] - 0.25).abs() < 1e-15);
        assert_eq!(lat.ring([0, 0, 0]), 0);
        assert_eq!(lat.ring([3, 6, 1]), 0);
        assert_eq!(lat.ring([-1, 3, 1]), 1);
        assert_eq!(lat.ring([4, 7, 2]), 1);
        assert_eq!(lat.ring([5, -2, 0]), 2);
        let p = lat.position([-1, 0, 0]);
        assert!((p[0] + 0.125).abs() < 1e-15);
        assert_eq!(lat.cell_of([0.99, 1.99, 0.49]), [3, 6, 1]);
        assert_eq!(lat.cell_of([1.0, 2.0, 0.5]), [3, 6, 1]);
        assert!(lat.in_region([-1, 0, 0], 0.2) && !lat.in_region([-1, 0, 0], 0.1));
        assert!(!lat.in_region([0, 0, 0], 1.0));
        assert_eq!(neighbours([0, 0, 0]).count(), 26);
        assert!(Lattice::new(&unit(), 0.0, "t").is_err());
        assert!(Lattice::new(&unit(), 1e-12, "t").is_err());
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
