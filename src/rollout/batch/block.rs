//! One block of [`LANES`] rollouts: the step loops of the batch integrator (a generic one
//! and one with D and J fixed at compile time), the per-lane forcing and the FOH step.

use super::{BatchObserver, GoalSpec, LANES, MAX_DOFS, MAX_STYLES};
use crate::dmp::{ForcingScale, StepCoeffsF32};
use crate::rollout::twin::forcing_factors_f32;
use crate::rollout::PhaseTable;

/// One block of up to LANES rollouts starting at rollout `first`.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub(super) fn run_block<O: BatchObserver>(
    table: &PhaseTable,
    c: &StepCoeffsF32,
    styles: &[f32],
    goals: GoalSpec<'_>,
    y0: &[f32],
    scale: ForcingScale,
    observer: &O,
    first: usize,
    out: &mut [O::Output],
) {
    let (dn, jn) = (table.dofs, table.styles);
    let lanes = out.len();
    let mut s = [[0.0f32; LANES]; MAX_STYLES];
    let mut g = [[0.0f32; LANES]; MAX_DOFS];
    let mut kd = [[1.0f32; LANES]; MAX_DOFS];
    let mut e = [[0.0f32; LANES]; MAX_DOFS];
    let mut z = [[0.0f32; LANES]; MAX_DOFS];
    let mut f = [[0.0f32; LANES]; MAX_DOFS];
    let mut y = [[0.0f32; LANES]; MAX_DOFS];
    for lane in 0..LANES {
        // padding lanes repeat the last valid rollout's goal with style 0
        let r = first + lane.min(lanes - 1);
        let goal = match goals {
            GoalSpec::Shared(gl) => gl,
            GoalSpec::PerRollout(gl) => &gl[r * dn..(r + 1) * dn],
        };
        let k = forcing_factors_f32(scale, y0, goal);
        for d in 0..dn {
            g[d][lane] = goal[d];
            kd[d][lane] = k[d];
        }
        if lane < lanes {
            for j in 0..jn {
                s[j][lane] = styles[r * jn + j];
            }
        }
    }
    // k_d = 1 exactly in the unit scale, and 1 * x == x bit for bit: the forcing is
    // always multiplied (as in the twin), so the step loop has no per-step scale branch
    let offset = table.offset_gain != 0.0;
    let mut o = [[0.0f32; LANES]; MAX_DOFS];
    // sample 0
    let row0 = table.row(0);
    for d in 0..dn {
        let fd = forcing(&s, &row0[d * jn..(d + 1) * jn]);
        for l in 0..LANES {
            e[d][l] = y0[d] - g[d][l];
            z[d][l] = table.z0[d];
            f[d][l] = kd[d][l] * fd[l];
            if offset {
                o[d][l] = table.offset_gain * e[d][l];
                f[d][l] += o[d][l] * table.x[0];
            }
            y[d][l] = g[d][l] + e[d][l];
        }
    }
    let mut state = observer.init(lanes);
    observe_at(
        observer,
        &mut state,
        0,
        &y[..dn],
        &e[..dn],
        &z[..dn],
        &f[..dn],
    );
    for k in 0..table.steps {
        let row = table.row(k + 1);
        for d in 0..dn {
            let mut fnv = forcing(&s, &row[d * jn..(d + 1) * jn]);
            for l in 0..LANES {
                fnv[l] *= kd[d][l];
            }
            if offset {
                let x = table.x[k + 1];
                for l in 0..LANES {
                    fnv[l] += o[d][l] * x;
                }
            }
            step(c, &mut e[d], &mut z[d], &mut f[d], &fnv);
        }
        if O::EVERY_STEP || k + 1 == table.steps {
            for d in 0..dn {
                for l in 0..LANES {
                    y[d][l] = g[d][l] + e[d][l];
                }
            }
            observe_at(
                observer,
                &mut state,
                k + 1,
                &y[..dn],
                &e[..dn],
                &z[..dn],
                &f[..dn],
            );
        }
    }
    observer.finish(state, out);
}

/// [`run_block`] with D and J known at compile time, so the block state stays in
/// registers (the same arithmetic, bit for bit).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub(super) fn run_block_fixed<O: BatchObserver, const D: usize, const J: usize>(
    table: &PhaseTable,
    c: &StepCoeffsF32,
    styles: &[f32],
    goals: GoalSpec<'_>,
    y0: &[f32],
    scale: ForcingScale,
    observer: &O,
    first: usize,
    out: &mut [O::Output],
) {
    let lanes = out.len();
    let mut s_a = [[0.0f32; LANES]; J];
    let mut g_a = [[0.0f32; LANES]; D];
    let mut kd_a = [[1.0f32; LANES]; D];
    for lane in 0..LANES {
        let r = first + lane.min(lanes - 1);
        let goal = match goals {
            GoalSpec::Shared(gl) => gl,
            GoalSpec::PerRollout(gl) => &gl[r * D..(r + 1) * D],
        };
        for d in 0..D {
            g_a[d][lane] = goal[d];
            kd_a[d][lane] = match scale {
                ForcingScale::Unit => 1.0,
                ForcingScale::GoalOffset => goal[d] - y0[d],
            };
        }
        if lane < lanes {
            for j in 0..J {
                s_a[j][lane] = styles[r * J + j];
            }
        }
    }
    let s: [V; J] = std::array::from_fn(|j| V::from(s_a[j]));
    let g: [V; D] = std::array::from_fn(|d| V::from(g_a[d]));
    let kd: [V; D] = std::array::from_fn(|d| V::from(kd_a[d]));
    let (p00, p01, p10, p11) = (
        V::splat(c.p00),
        V::splat(c.p01),
        V::splat(c.p10),
        V::splat(c.p11),
    );
    let (a0, a1, b0, b1) = (
        V::splat(c.a0),
        V::splat(c.a1),
        V::splat(c.b0),
        V::splat(c.b1),
    );
    // k_d = 1 exactly in the unit scale (see run_block): no per-step scale branch
    let offset = table.offset_gain != 0.0;
    let gain = V::splat(table.offset_gain);
    let rows = &table.data;
    let mut e = [V::splat(0.0); D];
    let mut z = [V::splat(0.0); D];
    let mut f = [V::splat(0.0); D];
    let mut o = [V::splat(0.0); D];
    let mut y = [[0.0f32; LANES]; D];
    for d in 0..D {
        let fd = forcing_simd::<J>(&s, &rows[d * J..(d + 1) * J]);
        e[d] = V::splat(y0[d]) - g[d];
        z[d] = V::splat(table.z0[d]);
        f[d] = kd[d] * fd;
        if offset {
            o[d] = gain * e[d];
            f[d] += o[d] * V::splat(table.x[0]);
        }
        y[d] = (g[d] + e[d]).to_array();
    }
    let mut state = observer.init(lanes);
    if O::STATE {
        observer.observe_state(&mut state, 0, &y, &e, &z, &f);
    } else {
        observer.observe(&mut state, 0, &y);
    }
    for (k, row) in rows.chunks_exact(D * J).skip(1).enumerate() {
        for d in 0..D {
            let mut fnv = kd[d] * forcing_simd::<J>(&s, &row[d * J..(d + 1) * J]);
            if offset {
                fnv += o[d] * V::splat(table.x[k + 1]);
            }
            let (e0, z0, f0) = (e[d], z[d], f[d]);
            e[d] = p00 * e0 + p01 * z0 + a0 * f0 + a1 * fnv;
            z[d] = p10 * e0 + p11 * z0 + b0 * f0 + b1 * fnv;
            f[d] = fnv;
        }
        if O::EVERY_STEP || k + 1 == table.steps {
            for d in 0..D {
                y[d] = (g[d] + e[d]).to_array();
            }
            if O::STATE {
                observer.observe_state(&mut state, k + 1, &y, &e, &z, &f);
            } else {
                observer.observe(&mut state, k + 1, &y);
            }
        }
    }
    observer.finish(state, out);
}

/// The generic path's hand-over: `observe`, or `observe_state` with the state as SIMD
/// registers when the observer asks for it (`O::STATE`, compiled away otherwise).
#[inline(always)]
fn observe_at<O: BatchObserver>(
    observer: &O,
    state: &mut O::State,
    k: usize,
    y: &[[f32; LANES]],
    e: &[[f32; LANES]],
    z: &[[f32; LANES]],
    f: &[[f32; LANES]],
) {
    if O::STATE {
        let v = |a: &[[f32; LANES]]| -> [V; MAX_DOFS] {
            std::array::from_fn(|d| V::from(a.get(d).copied().unwrap_or([0.0; LANES])))
        };
        let (ev, zv, fv) = (v(e), v(z), v(f));
        let n = y.len();
        observer.observe_state(state, k, y, &ev[..n], &zv[..n], &fv[..n]);
    } else {
        observer.observe(state, k, y);
    }
}

/// One SIMD register of lanes (`wide::f32x16`: AVX-512 when the target has it; separate
/// multiply and add, never fused, so the result equals the scalar twin bit for bit).
type V = wide::f32x16;

/// [`forcing`] on SIMD registers for a compile-time J.
#[inline(always)]
fn forcing_simd<const J: usize>(s: &[V; J], row: &[f32]) -> V {
    let mut acc = s[0] * V::splat(row[0]);
    for j in 1..J {
        acc += s[j] * V::splat(row[j]);
    }
    acc
}

/// `s_0 B_0 + s_1 B_1 + ...` per lane, summed in j order.
#[inline(always)]
fn forcing(s: &[[f32; LANES]; MAX_STYLES], row: &[f32]) -> [f32; LANES] {
    let mut acc = [0.0f32; LANES];
    let b0 = row[0];
    for l in 0..LANES {
        acc[l] = s[0][l] * b0;
    }
    for (j, &b) in row.iter().enumerate().skip(1) {
        for l in 0..LANES {
            acc[l] += s[j][l] * b;
        }
    }
    acc
}

/// The FOH step for one DoF across the lanes (left-to-right sums, as in the twin).
#[inline(always)]
fn step(
    c: &StepCoeffsF32,
    e: &mut [f32; LANES],
    z: &mut [f32; LANES],
    f: &mut [f32; LANES],
    fnv: &[f32; LANES],
) {
    for l in 0..LANES {
        let (e0, z0, f0, f1) = (e[l], z[l], f[l], fnv[l]);
        e[l] = c.p00 * e0 + c.p01 * z0 + c.a0 * f0 + c.a1 * f1;
        z[l] = c.p10 * e0 + c.p11 * z0 + c.b0 * f0 + c.b1 * f1;
        f[l] = f1;
    }
}
