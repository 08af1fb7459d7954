//! The cover table of one situation ([`SharedCover`]): the styles, their tips on the f64
//! affine path kept as f32, their limit margins and naturalness, and the tip boxes that
//! bound a ball's miss from below.
//!
//! ```text
//! styles:   s_i = the cover's Sobol points in the region (f32), then the demonstrations'
//! tips:     tip_ik   = FK(base_k + gain_k s_i)               k = 0..=T
//! margin:   margin_i = min_k min_d min(q_kd - lo_d, hi_d - q_kd)
//! nat:      n_i      = |L^-1 (s_i - mu)|
//! boxes:    box_ib   = [min, max] per axis of tip_ik over k in block b (TIP_BLOCK samples)
//! miss:     miss_i   = min_{k0 <= k <= k1} |tip_ik - c|      (f32, eight lanes)
//! bound:    miss_i  >= sqrt(sum_a max(lo_a - c_a, c_a - hi_a, 0)^2)   over the blocks of k0..=k1
//! ```
//!
//! `LazyOrder` turns those lower bounds into the exact order of a key that grows with
//! the miss, scanning a style's tips only when it reaches the front.

use std::time::Instant;

use rayon::prelude::*;

use crate::arm::Arm;
use crate::engine::RolloutSetup;
use crate::model::Model;
use crate::rollout::{self, AffineRollout};
use crate::sweep::lowdisc::Sobol;
use crate::sweep::natural_hit;
use crate::sweep::region::Region;
use crate::sweep::SweepConfig;
use crate::task::Naturalness;
use crate::{Error, Result};

/// Samples per tip box of the table ([`SharedCover::starts`]' lower bounds).
pub(super) const TIP_BLOCK: usize = 16;

/// Most bytes of one table (1 GiB): its tip paths (3 x f32 per rollout sample), tip
/// boxes, styles, naturalness and margins, checked before any is allocated.
pub const MAX_TABLE_BYTES: usize = 1 << 30;

/// The bytes a table of `styles` styles (`j` components, `ns` samples each) takes; an
/// error naming `--shared-samples` above [`MAX_TABLE_BYTES`].
fn check_table_bytes(styles: usize, ns: usize, j: usize) -> Result<()> {
    let per_style = 12 * ns + 24 * ns.div_ceil(TIP_BLOCK) + 8 * j + 16;
    let bytes = styles as u128 * per_style as u128;
    if bytes > MAX_TABLE_BYTES as u128 {
        return Err(Error::invalid(
            "--shared-samples",
            format!(
                "a cover table of {styles} styles x {ns} samples takes {:.2} GiB, more than \
                 its cap of 1 GiB: use at most {} styles",
                bytes as f64 / (1u64 << 30) as f64,
                MAX_TABLE_BYTES / per_style
            ),
        ));
    }
    Ok(())
}

/// Indices in increasing order of an exact key (ties by index), from lower bounds of it:
/// a min-heap of `(key, index, exact)`; a popped bound is replaced by its exact key, a
/// popped exact key is next, since every other entry's key is a lower bound of its own
/// exact one. Non-finite keys are left out.
pub(super) struct LazyOrder {
    heap: std::collections::BinaryHeap<std::cmp::Reverse<(Key, usize, bool)>>,
}

/// An f64 ordered by `total_cmp` (the keys here are never NaN).
#[derive(Clone, Copy, PartialEq)]
struct Key(f64);

impl Eq for Key {}

impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Key {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

impl LazyOrder {
    /// The order of the indices of `bounds` (`(lower bound of the key, index)`).
    pub(super) fn new(bounds: impl Iterator<Item = (f64, usize)>) -> LazyOrder {
        LazyOrder {
            heap: bounds
                .filter(|(k, _)| k.is_finite())
                .map(|(k, i)| std::cmp::Reverse((Key(k), i, false)))
                .collect(),
        }
    }

    /// The next index, `exact(i)` giving index `i`'s exact key (never below its bound).
    pub(super) fn next(&mut self, mut exact: impl FnMut(usize) -> f64) -> Option<usize> {
        while let Some(std::cmp::Reverse((_, i, is_exact))) = self.heap.pop() {
            if is_exact {
                return Some(i);
            }
            let k = exact(i);
            if k.is_finite() {
                self.heap.push(std::cmp::Reverse((Key(k), i, true)));
            }
        }
        None
    }
}

/// The cover table of one situation (see the [`super`] module docs).
pub struct SharedCover {
    pub(super) setup: RolloutSetup,
    pub(super) positions: AffineRollout,
    /// `positions`' bounds on the table's arm, shared by every ball's searches.
    pub(super) bounds: natural_hit::LimitBounds,
    pub(super) velocities: Option<AffineRollout>,
    /// The f64 reference rollout's basis forcing for the situation (for the ranking).
    pub(super) basis: rollout::ReferenceBasis,
    pub(super) region: Region,
    pub(super) stats: Naturalness,
    /// J.
    pub(super) styles_dim: usize,
    /// `[i][j]`, the f32 values the engines would see, widened.
    pub(super) styles: Vec<f64>,
    pub(super) nat: Vec<f64>,
    pub(super) margin: Vec<f64>,
    /// Samples per style, `T + 1`.
    pub(super) samples: usize,
    /// `[i][k]` per axis.
    pub(super) tip_x: Vec<f32>,
    pub(super) tip_y: Vec<f32>,
    pub(super) tip_z: Vec<f32>,
    /// `[a][b][i]`: the box of style `i`'s tips over block `b` ([`TIP_BLOCK`] samples),
    /// `a` = lo_x, lo_y, lo_z, hi_x, hi_y, hi_z (block-major, so a ball's bound runs over
    /// the styles in SIMD lanes), for a lower bound of its miss.
    pub(super) boxes: [Vec<f32>; 6],
    /// Seconds the table took.
    pub(super) seconds: f64,
}

impl std::fmt::Debug for SharedCover {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SharedCover")
            .field("styles", &self.len())
            .field("samples", &self.samples)
            .field("setup", &self.setup)
            .finish_non_exhaustive()
    }
}

impl SharedCover {
    /// The table for `model` (DoFs in the arm's order) on `arm` under `setup`: the first
    /// `samples` cover styles of `cfg`'s seed and region, then (with `cfg.warm_start`) the
    /// demonstrations' styles. `with_velocity` also builds the affine joint velocities
    /// (needed by balls with a hit-velocity constraint; built on first need otherwise).
    pub fn new(
        model: &Model,
        arm: &Arm,
        setup: &RolloutSetup,
        cfg: &SweepConfig,
        samples: usize,
        with_velocity: bool,
    ) -> Result<SharedCover> {
        cfg.validate()?;
        let t = Instant::now();
        if arm.dof() != model.dofs() {
            return Err(Error::Dimension {
                what: "arm joints (must equal the model's DoFs)".into(),
                expected: model.dofs(),
                got: arm.dof(),
            });
        }
        if samples == 0 || samples > cfg.samples.max(1) {
            return Err(Error::invalid(
                "shared cover samples",
                format!("must be in 1..={}, got {samples}", cfg.samples),
            ));
        }
        let j = model.n_styles();
        check_table_bytes(samples + model.styles.len(), setup.steps + 1, j)?;
        let demo_styles: Vec<f64> = model.styles.iter().flatten().copied().collect();
        let region = Region::from_styles(&demo_styles, j, cfg.growth)?;
        let stats = Naturalness::from_styles(&model.styles)?;
        let positions = rollout::AffineRollout::positions(model, setup)?;
        let velocities = if with_velocity {
            Some(rollout::AffineRollout::velocities(model, setup)?)
        } else {
            None
        };
        let styles = table_styles(model, cfg, &region, samples)?;
        let nat: Vec<f64> = styles.chunks_exact(j).map(|s| stats.distance(s)).collect();
        let ns = setup.steps + 1;
        let Tips {
            margin,
            tip_x,
            tip_y,
            tip_z,
        } = Tips::trace(&positions, arm, &styles, j, ns);
        let boxes = tip_boxes([&tip_x, &tip_y, &tip_z], nat.len(), ns);
        Ok(SharedCover {
            bounds: natural_hit::LimitBounds::new(&positions, arm),
            boxes,
            basis: rollout::ReferenceBasis::new(model, setup.tau, setup.dt, setup.steps),
            setup: setup.clone(),
            positions,
            velocities,
            region,
            stats,
            styles_dim: j,
            styles,
            nat,
            margin,
            samples: ns,
            tip_x,
            tip_y,
            tip_z,
            seconds: t.elapsed().as_secs_f64(),
        })
    }

    /// Styles in the table (cover and demonstrations).
    pub fn len(&self) -> usize {
        self.nat.len()
    }

    /// Whether the table holds no style.
    pub fn is_empty(&self) -> bool {
        self.nat.is_empty()
    }

    /// Style `i` of the table (the first ones the cover's Sobol points, then the
    /// demonstrations'). Panics when `i >= len()`.
    pub fn style(&self, i: usize) -> &[f64] {
        &self.styles[i * self.styles_dim..(i + 1) * self.styles_dim]
    }

    /// The situation the table was built for.
    pub fn setup(&self) -> &RolloutSetup {
        &self.setup
    }

    /// Seconds the table took to build.
    pub fn build_seconds(&self) -> f64 {
        self.seconds
    }

    /// The search region (the sweep's).
    pub fn region(&self) -> &Region {
        &self.region
    }

    /// `miss_i` of every style for a ball at `c` over the samples `window` (inclusive; an
    /// empty window gives `+inf`), into `out`.
    pub fn misses(&self, c: [f64; 3], window: (usize, usize), out: &mut Vec<f64>) {
        out.clear();
        let ns = self.samples;
        let (k0, k1) = (window.0, window.1.min(ns - 1));
        if k0 > k1 {
            out.resize(self.len(), f64::INFINITY);
            return;
        }
        let c = [c[0] as f32, c[1] as f32, c[2] as f32];
        out.extend((0..self.len()).map(|i| self.miss_of(i, c, k0, k1)));
    }

    /// `miss_i` over the samples `k0..=k1` (inside the table), the f32 scan.
    pub(super) fn miss_of(&self, i: usize, c: [f32; 3], k0: usize, k1: usize) -> f64 {
        const L: usize = 8;
        let ns = self.samples;
        let r = i * ns + k0..i * ns + k1 + 1;
        let (x, y, z) = (
            &self.tip_x[r.clone()],
            &self.tip_y[r.clone()],
            &self.tip_z[r],
        );
        // eight independent running minima (vectorised), then the tail
        let mut best = [f32::INFINITY; L];
        let mut xs = x.chunks_exact(L);
        let mut ys = y.chunks_exact(L);
        let mut zs = z.chunks_exact(L);
        for ((xc, yc), zc) in (&mut xs).zip(&mut ys).zip(&mut zs) {
            for l in 0..L {
                let (dx, dy, dz) = (xc[l] - c[0], yc[l] - c[1], zc[l] - c[2]);
                let d2 = dx * dx + dy * dy + dz * dz;
                best[l] = if d2 < best[l] { d2 } else { best[l] };
            }
        }
        let mut b = f32::INFINITY;
        for ((xv, yv), zv) in xs
            .remainder()
            .iter()
            .zip(ys.remainder())
            .zip(zs.remainder())
        {
            let (dx, dy, dz) = (xv - c[0], yv - c[1], zv - c[2]);
            let d2 = dx * dx + dy * dy + dz * dz;
            b = if d2 < b { d2 } else { b };
        }
        for v in best {
            b = if v < b { v } else { b };
        }
        (b as f64).sqrt()
    }

    /// Lower bounds of [`Self::miss_of`] for every style, from the boxes of the blocks
    /// that hold `k0..=k1`: per axis the gap `max(lo - c, c - hi, 0)` is, in the same f32
    /// arithmetic, no larger than any tip's `|x - c|` in the box (rounding is monotone),
    /// and so is the sum of squares.
    pub(super) fn miss_lower_bounds(&self, c: [f32; 3], k0: usize, k1: usize) -> Vec<f64> {
        let n = self.len();
        let mut best = vec![f32::INFINITY; n];
        for b in k0 / TIP_BLOCK..=k1 / TIP_BLOCK {
            let r = b * n..(b + 1) * n;
            let [lx, ly, lz, hx, hy, hz] = &self.boxes;
            let rows = lx[r.clone()]
                .iter()
                .zip(&ly[r.clone()])
                .zip(&lz[r.clone()])
                .zip(&hx[r.clone()])
                .zip(&hy[r.clone()])
                .zip(&hz[r]);
            for (m, (((((lx, ly), lz), hx), hy), hz)) in best.iter_mut().zip(rows) {
                let dx = (lx - c[0]).max(c[0] - hx).max(0.0);
                let dy = (ly - c[1]).max(c[1] - hy).max(0.0);
                let dz = (lz - c[2]).max(c[2] - hz).max(0.0);
                let d2 = dx * dx + dy * dy + dz * dz;
                *m = if d2 < *m { d2 } else { *m };
            }
        }
        best.into_iter().map(|b| (b as f64).sqrt()).collect()
    }
}

/// The table's styles `[i][j]`: the first `samples` Sobol points of `cfg.seed` mapped
/// into `region`, then (with `cfg.warm_start`) the demonstrations' styles, each rounded
/// to the f32 the engines would see.
fn table_styles(
    model: &Model,
    cfg: &SweepConfig,
    region: &Region,
    samples: usize,
) -> Result<Vec<f64>> {
    let j = model.n_styles();
    let sobol = Sobol::new(j, cfg.seed)?;
    let n_warm = if cfg.warm_start {
        model.styles.len()
    } else {
        0
    };
    let n = samples + n_warm;
    let mut styles = vec![0.0; n * j];
    let (mut u, mut s) = (vec![0.0; j], vec![0.0; j]);
    for i in 0..samples {
        sobol.point(i as u32, &mut u);
        region.map_unit(&u, &mut s);
        for k in 0..j {
            styles[i * j + k] = s[k] as f32 as f64;
        }
    }
    for (m, st) in model.styles.iter().take(n_warm).enumerate() {
        for k in 0..j {
            styles[(samples + m) * j + k] = st[k] as f32 as f64;
        }
    }
    Ok(styles)
}

/// Every style's limit margin and tips, `[i][k]` per axis.
struct Tips {
    margin: Vec<f64>,
    tip_x: Vec<f32>,
    tip_y: Vec<f32>,
    tip_z: Vec<f32>,
}

impl Tips {
    /// Rolls every style of `styles` (`j` components each) out on the affine form
    /// `positions` over its `ns` samples (in parallel over the styles): `q_k = base_k +
    /// gain_k s`, its limit margin on `arm` (a NaN margin stays NaN) and its tip `FK(q_k)`.
    fn trace(positions: &AffineRollout, arm: &Arm, styles: &[f64], j: usize, ns: usize) -> Tips {
        let dn = positions.dofs;
        let limits = arm.limits();
        // Per style: (margin, tips [axis][k]).
        let rows: Vec<(f64, Vec<f32>)> = styles
            .par_chunks_exact(j)
            .map(|s| {
                let mut q = vec![0.0; dn];
                let mut tips = vec![0f32; 3 * ns];
                let mut margin = f64::INFINITY;
                for k in 0..ns {
                    for d in 0..dn {
                        let g = &positions.gain[(k * dn + d) * j..(k * dn + d + 1) * j];
                        q[d] = positions.base[k * dn + d]
                            + g.iter().zip(s).map(|(a, b)| a * b).sum::<f64>();
                    }
                    let m = crate::arm::limit_margin(limits, &q);
                    margin = if m.is_nan() { f64::NAN } else { margin.min(m) };
                    let p = arm.fk(&q).tip;
                    tips[k] = p[0] as f32;
                    tips[ns + k] = p[1] as f32;
                    tips[2 * ns + k] = p[2] as f32;
                }
                (margin, tips)
            })
            .collect();
        let n = rows.len();
        let mut out = Tips {
            margin: Vec::with_capacity(n),
            tip_x: Vec::with_capacity(n * ns),
            tip_y: Vec::with_capacity(n * ns),
            tip_z: Vec::with_capacity(n * ns),
        };
        for (m, tips) in rows {
            out.margin.push(m);
            out.tip_x.extend_from_slice(&tips[..ns]);
            out.tip_y.extend_from_slice(&tips[ns..2 * ns]);
            out.tip_z.extend_from_slice(&tips[2 * ns..]);
        }
        out
    }
}

/// The tip boxes `[a][b][i]` of `n` styles of `ns` samples each (see `SharedCover`'s
/// `boxes`).
fn tip_boxes(axes: [&[f32]; 3], n: usize, ns: usize) -> [Vec<f32>; 6] {
    let blocks = ns.div_ceil(TIP_BLOCK);
    let mut boxes: [Vec<f32>; 6] = std::array::from_fn(|_| vec![0.0; blocks * n]);
    for b in 0..blocks {
        for i in 0..n {
            let r = i * ns + b * TIP_BLOCK..i * ns + ((b + 1) * TIP_BLOCK).min(ns);
            // f32::min/max pass over NaN: the box holds the finite tips, and a block
            // with none is empty (lo = +inf), farther than anything.
            for (a, axis) in axes.into_iter().enumerate() {
                let (lo, hi) = axis[r.clone()]
                    .iter()
                    .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
                        (lo.min(v), hi.max(v))
                    });
                boxes[a][b * n + i] = lo;
                boxes[3 + a][b * n + i] = hi;
            }
        }
    }
    boxes
}
