//! The geometry of a map's box and of its growth lattice: the box ([`BallBox`]), the
//! growth spec ([`GrowSpec`]) and the lattice of cells past the box ([`Lattice`]), which
//! the file format checks ([`super::file`]) and growth walks ([`super::grow`]).
//!
//! The box `[min, max]` is cut into a lattice of `n_a = ceil((max_a - min_a) / spacing)`
//! cells per axis `a` (cell size `h_a = (max_a - min_a) / n_a <= spacing`), and the
//! lattice goes on past the box. Cell `k in Z^3` has its centre at
//!
//! ```text
//! p_a(k) = min_a + (k_a + 1/2) h_a,         ring(k) = max_a max(-k_a, k_a - (n_a - 1), 0)
//! dist(p, box) = |max(min - p, p - max, 0)|                (Euclidean, 0 inside)
//! ```
//!
//! ring 0 being the box's own cells, ring `r >= 1` the `r`-th shell of cells around it.
//! A box ball `c` lies in cell `floor((c_a - min_a) / h_a)` (clamped to `0..n_a`); a cell
//! is in the grown region when its ring is `>= 1` and `dist(p(k), box) <= L`.

use std::collections::HashSet;

use crate::{Error, Result};

/// An axis-aligned box of ball positions, metres, base frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BallBox {
    /// Lower corner.
    pub min: [f64; 3],
    /// Upper corner.
    pub max: [f64; 3],
}

impl BallBox {
    /// Whether `p` lies inside (boundary included).
    pub fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|i| p[i] >= self.min[i] && p[i] <= self.max[i])
    }

    /// The point at unit coordinates `u in [0, 1)^3`.
    pub fn at(&self, u: &[f64]) -> [f64; 3] {
        [0, 1, 2].map(|i| self.min[i] + u[i] * (self.max[i] - self.min[i]))
    }

    /// Checks the corners: finite, `min < max` per axis.
    pub fn validate(&self, what: &str) -> Result<()> {
        for i in 0..3 {
            let (a, b) = (self.min[i], self.max[i]);
            if !(a.is_finite() && b.is_finite() && a < b) {
                return Err(Error::invalid(
                    what,
                    format!("axis {i}: expected finite min < max, got [{a}, {b}]"),
                ));
            }
        }
        Ok(())
    }
}
/// Growth of a map past its box ([`super::grow`]): how far and how fine.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrowSpec {
    /// Furthest a grown ball's centre lies outside the box, m (`L`).
    pub distance: f64,
    /// Largest cell size of the growth lattice, m.
    pub spacing: f64,
}

impl GrowSpec {
    /// The default spacing for `points` balls in `b`: their mean spacing,
    /// `(volume / points)^(1/3)`, so the grown balls are as dense as the box's.
    pub fn default_spacing(b: &BallBox, points: u32) -> f64 {
        let v: f64 = (0..3).map(|a| b.max[a] - b.min[a]).product();
        (v / points.max(1) as f64).cbrt()
    }
}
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
pub(super) fn neighbours(k: [i32; 3]) -> impl Iterator<Item = [i32; 3]> {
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
    let rings = (g.distance / lat.h.iter().copied().fold(f64::INFINITY, f64::min)).ceil();
    let cells = (0..3)
        .map(|a| lat.n[a] as f64 + 2.0 * rings)
        .product::<f64>()
        - (0..3).map(|a| lat.n[a] as f64).product::<f64>();
    if cells > MAX_GROW_CELLS as f64 {
        return Err(Error::invalid(
            what,
            format!(
                "growing {} m past the box in cells of {} m is about {cells:.3e} lattice cells, \
                 more than {MAX_GROW_CELLS} (each may be a ball's sweep): use a larger spacing \
                 or a shorter distance",
                g.distance, g.spacing
            ),
        ));
    }
    Ok(lat)
}

/// Most lattice cells in the region a growth may cover (outside the box, within its
/// distance): bounds the work and memory of growing, whatever the spacing.
pub const MAX_GROW_CELLS: usize = 1 << 20;

/// Checks that the grown balls `grown` (`(cell, position)`, in file order) are what
/// growth ([`super::grow::grow`]) can produce from the box's hit balls at `box_hits`
/// (up to the per-ball rule): every cell in the grown region, the position its centre
/// (to 1e-9 m), cells distinct and ordered by ring then cell, and every ball of ring `r`
/// next to a hit of ring `r - 1` (a box hit ball for ring 1). The error names the first
/// bad entry (`grown[i]`).
pub fn check_grown(
    ball_box: &BallBox,
    spec: &GrowSpec,
    box_hits: impl IntoIterator<Item = [f64; 3]>,
    grown: impl IntoIterator<Item = ([i32; 3], [f64; 3])>,
) -> std::result::Result<(), (usize, String)> {
    let lat = check_spec(ball_box, spec, "build.grow").map_err(|e| (0, e.to_string()))?;
    let mut hits: HashSet<[i32; 3]> = box_hits.into_iter().map(|p| lat.cell_of(p)).collect();
    let mut prev: Option<(u32, [i32; 3])> = None;
    for (i, (cell, position)) in grown.into_iter().enumerate() {
        let r = lat.ring(cell);
        if !lat.in_region(cell, spec.distance) {
            return Err((
                i,
                format!(
                    "cell {:?} is not outside the box within {} m",
                    cell, spec.distance
                ),
            ));
        }
        let p = lat.position(cell);
        if (0..3).any(|a| (p[a] - position[a]).abs() > 1e-9) {
            return Err((
                i,
                format!(
                    "position {:?} is not the centre {p:?} of cell {:?}",
                    position, cell
                ),
            ));
        }
        if prev.is_some_and(|q| (r, cell) <= q) {
            return Err((
                i,
                "grown balls must be distinct and ordered by ring, then cell".into(),
            ));
        }
        let seeded = neighbours(cell).any(|k| lat.ring(k) + 1 == r && hits.contains(&k));
        if !seeded {
            return Err((
                i,
                format!(
                    "cell {:?} (ring {r}) has no hit neighbour in ring {}",
                    cell,
                    r - 1
                ),
            ));
        }
        prev = Some((r, cell));
        hits.insert(cell);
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
}
