//! The QP kernels of the most natural hit's SQP: the cone step, `min |c + d|^2` s.t.
//! `|pe + G d| <= rho` in closed form up to one multiplier ([`cone_step`]), and
//! Hildreth's dual coordinate ascent for the point of `{w : rows_i . w <= b_i}` nearest
//! the origin ([`project_origin`]).

/// `a . b` of 3-vectors.
pub(super) fn dot3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `min |c + d|^2  s.t.  |pe + G d| <= rho`, `G` given by its columns (`3 x J`): the
/// point nearest `-c` of the linearised miss cone. While the unconstrained `d = -c`
/// misses, the optimum is `d = -c - lambda G^T m` with `m = (I + lambda G G^T)^-1 b`,
/// `b = pe - G c`, and `lambda > 0` the root of `|m(lambda)| = rho`, found by Newton on
/// `1/|m| - 1/rho` (concave in `lambda`, so the iterates rise monotonically to it) in the
/// eigenbasis of `G G^T`. When no `lambda` reaches `rho` (a part of `b` that no style
/// moves), the step stops at `lambda <= 1e12`.
pub(super) fn cone_step(c: &[f64], pe: [f64; 3], gcols: &[[f64; 3]], rho: f64) -> Vec<f64> {
    let mut b = nalgebra::Vector3::from(pe);
    let mut gm = nalgebra::Matrix3::zeros();
    for (g, cj) in gcols.iter().zip(c) {
        let g = nalgebra::Vector3::from(*g);
        b -= g * *cj;
        gm += g * g.transpose();
    }
    let free: Vec<f64> = c.iter().map(|v| -v).collect();
    if b.norm() <= rho || b.norm().is_nan() {
        return free;
    }
    let eig = nalgebra::SymmetricEigen::new(gm);
    let mu = eig.eigenvalues;
    let beta = eig.eigenvectors.transpose() * b;
    let mut lam = 0.0f64;
    for _ in 0..50 {
        let (mut n2, mut dn2) = (0.0, 0.0);
        for i in 0..3 {
            let den = 1.0 + lam * mu[i].max(0.0);
            n2 += beta[i] * beta[i] / (den * den);
            dn2 += -2.0 * beta[i] * beta[i] * mu[i].max(0.0) / (den * den * den);
        }
        let nm = n2.sqrt();
        if (nm - rho).abs() <= 1e-10 * rho {
            break;
        }
        // phi = 1/|m| - 1/rho, phi' = -(d|m|/dlambda) / |m|^2, d|m|/dlambda = dn2 / (2|m|).
        let phi = 1.0 / nm - 1.0 / rho;
        let dphi = -dn2 / (2.0 * nm * n2);
        if dphi.is_nan() || dphi <= 0.0 {
            break;
        }
        let next = (lam - phi / dphi).clamp(0.0, 1e12);
        if next == lam {
            break;
        }
        lam = next;
    }
    let mut m = nalgebra::Vector3::zeros();
    for i in 0..3 {
        m += eig.eigenvectors.column(i) * (beta[i] / (1.0 + lam * mu[i].max(0.0)));
    }
    if !m.iter().all(|v| v.is_finite()) {
        return free;
    }
    free.iter()
        .zip(gcols)
        .map(|(f, g)| f - lam * dot3(g, &[m[0], m[1], m[2]]))
        .collect()
}

/// The point of `{w : rows_i . w <= b_i}` nearest to the origin, by Hildreth's dual
/// coordinate ascent: `w = -sum_i lambda_i rows_i`, `lambda >= 0`, each sweep updating
/// `lambda_i <- max(0, lambda_i + (rows_i . w - b_i) / |rows_i|^2)`. Stops after `sweeps`
/// or when no `lambda_i` moved by more than `tol`. On an infeasible set it returns the
/// last iterate (the caller checks the point).
///
/// A row that is a signed unit vector `+-e_j` (the trust region's) reads and moves only
/// `w_j`: the same bits as the full dot product and update while `w` is finite (the
/// other terms are exact zeros), so it takes the short path only then.
pub fn project_origin(rows: &[Vec<f64>], b: &[f64], sweeps: usize, tol: f64) -> Vec<f64> {
    let n = rows.first().map_or(0, |r| r.len());
    let mut w = vec![0.0; n];
    let mut lambda = vec![0.0; rows.len()];
    let sq: Vec<f64> = rows
        .iter()
        .map(|r| r.iter().map(|v| v * v).sum::<f64>())
        .collect();
    let unit: Vec<Option<(usize, bool)>> = rows.iter().map(|r| unit_axis(r)).collect();
    // `w` is finite while every applied step is (the rows of finite `|row|^2` are).
    let mut finite = true;
    for _ in 0..sweeps {
        let mut moved = 0.0f64;
        for (i, row) in rows.iter().enumerate() {
            if sq[i].is_nan() || sq[i] <= 0.0 {
                continue;
            }
            let axis = unit[i].filter(|_| finite);
            let dot = match axis {
                Some((j, true)) => w[j],
                Some((j, false)) => -w[j],
                None => row.iter().zip(&w).map(|(x, y)| x * y).sum::<f64>(),
            };
            let viol = dot - b[i];
            let new = (lambda[i] + viol / sq[i]).max(0.0);
            let dl = new - lambda[i];
            if dl != 0.0 {
                match axis {
                    Some((j, true)) if dl.is_finite() => w[j] -= dl,
                    Some((j, false)) if dl.is_finite() => w[j] += dl,
                    _ => {
                        for (wj, rj) in w.iter_mut().zip(row) {
                            *wj -= dl * rj;
                        }
                        finite &= dl.is_finite() && sq[i].is_finite();
                    }
                }
                lambda[i] = new;
                moved = moved.max(dl.abs() * sq[i].sqrt());
            }
        }
        if moved <= tol {
            break;
        }
    }
    w
}

/// `Some((j, positive))` when `row` is `e_j` (`positive`) or `-e_j`: one entry `+-1`, the
/// others zeros.
fn unit_axis(row: &[f64]) -> Option<(usize, bool)> {
    let mut axis = None;
    for (j, &v) in row.iter().enumerate() {
        if v == 0.0 {
            continue;
        }
        if axis.is_some() || (v != 1.0 && v != -1.0) {
            return None;
        }
        axis = Some((j, v == 1.0));
    }
    axis
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::natural_hit::test_support::uniform;

    /// Hildreth exactly as before the unit-row short path: every row's full dot product
    /// and update.
    fn project_origin_full(rows: &[Vec<f64>], b: &[f64], sweeps: usize, tol: f64) -> Vec<f64> {
        let n = rows.first().map_or(0, |r| r.len());
        let mut w = vec![0.0; n];
        let mut lambda = vec![0.0; rows.len()];
        let sq: Vec<f64> = rows
            .iter()
            .map(|r| r.iter().map(|v| v * v).sum::<f64>())
            .collect();
        for _ in 0..sweeps {
            let mut moved = 0.0f64;
            for (i, row) in rows.iter().enumerate() {
                if sq[i].is_nan() || sq[i] <= 0.0 {
                    continue;
                }
                let viol = row.iter().zip(&w).map(|(x, y)| x * y).sum::<f64>() - b[i];
                let new = (lambda[i] + viol / sq[i]).max(0.0);
                let dl = new - lambda[i];
                if dl != 0.0 {
                    for (wj, rj) in w.iter_mut().zip(row) {
                        *wj -= dl * rj;
                    }
                    lambda[i] = new;
                    moved = moved.max(dl.abs() * sq[i].sqrt());
                }
            }
            if moved <= tol {
                break;
            }
        }
        w
    }

    /// The unit rows' short path gives the full path's bits: random dense rows (a miss
    /// row, limit rows) with the trust box's `+-e_j` rows, as the SQP builds them.
    #[test]
    fn project_origin_unit_rows_match_the_full_update_bit_for_bit() {
        let mut rnd = uniform(987654321);
        for case in 0..300 {
            let n = 1 + case % 5;
            let (mut rows, mut b) = (Vec::new(), Vec::new());
            for _ in 0..(case % 4) + 1 {
                rows.push((0..n).map(|_| rnd() * 2.0 - 1.0).collect::<Vec<f64>>());
                b.push(rnd() * 2.0 - 1.5);
            }
            let trust = 0.01 + rnd();
            for j in 0..n {
                let mut e = vec![0.0; n];
                e[j] = 1.0;
                rows.push(e.clone());
                b.push(trust);
                e[j] = -1.0;
                rows.push(e);
                b.push(trust);
            }
            let got = project_origin(&rows, &b, 400, 1e-12);
            let want = project_origin_full(&rows, &b, 400, 1e-12);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want), "case {case}");
        }
    }

    #[test]
    fn projection_onto_a_half_plane_and_a_corner() {
        // u . (0.6, 0.8) >= 1.5  <=>  -(0.6, 0.8) . w <= -1.5: nearest point 1.5 (0.6, 0.8).
        let w = project_origin(&[vec![-0.6, -0.8]], &[-1.5], 100, 1e-14);
        assert!(
            (w[0] - 0.9).abs() < 1e-9 && (w[1] - 1.2).abs() < 1e-9,
            "{w:?}"
        );
        // x >= 1 and y >= 2: the corner (1, 2).
        let w = project_origin(
            &[vec![-1.0, 0.0], vec![0.0, -1.0]],
            &[-1.0, -2.0],
            100,
            1e-14,
        );
        assert!(
            (w[0] - 1.0).abs() < 1e-9 && (w[1] - 2.0).abs() < 1e-9,
            "{w:?}"
        );
        // The origin itself is feasible: it stays.
        let w = project_origin(&[vec![1.0, 1.0]], &[3.0], 100, 1e-14);
        assert_eq!(w, vec![0.0, 0.0]);
        // Two non-orthogonal rows: x + y >= 2 and x - y <= 0 -> (1, 1).
        let w = project_origin(
            &[vec![-1.0, -1.0], vec![1.0, -1.0]],
            &[-2.0, 0.0],
            2000,
            1e-15,
        );
        assert!(
            (w[0] - 1.0).abs() < 1e-6 && (w[1] - 1.0).abs() < 1e-6,
            "{w:?}"
        );
    }

    /// The cone step is the optimum of `min |c + d|^2 s.t. |pe + G d| <= rho`: it meets
    /// the KKT conditions (on the cone's surface, `c + d = -lambda G^T m` with
    /// `lambda >= 0`), is no worse than Hildreth's projection on 60 Kelley cuts, and
    /// returns `-c` when that already lies inside. Random full-rank, rank-2 (projected)
    /// and rank-1 (parallel columns) `G`.
    #[test]
    fn the_cone_step_is_the_cones_optimum() {
        let mut draw = uniform(24680);
        let mut rnd = || draw() * 2.0 - 1.0;
        let (mut active, mut inside) = (0, 0);
        for case in 0..300 {
            let jn = 2 + case % 5;
            let mut gcols: Vec<[f64; 3]> = (0..jn)
                .map(|_| [0.05 * rnd(), 0.05 * rnd(), 0.05 * rnd()])
                .collect();
            match case % 3 {
                // the plane normal to a direction of travel projected out
                1 => {
                    let t = [0.6, 0.0, 0.8];
                    for g in gcols.iter_mut() {
                        let along = g[0] * t[0] + g[2] * t[2];
                        g[0] -= along * t[0];
                        g[2] -= along * t[2];
                    }
                }
                // every column along one direction
                2 => {
                    let g0 = gcols[0];
                    for g in gcols.iter_mut() {
                        let f = rnd();
                        *g = [g0[0] * f, g0[1] * f, g0[2] * f];
                    }
                }
                _ => {}
            }
            let rho = 0.005 + 0.005 * rnd().abs();
            // Every seventh: the unconstrained point already inside.
            let (cs, ps) = if case % 7 == 0 {
                (0.01, 0.5 * rho)
            } else {
                (3.0, 0.02)
            };
            let c: Vec<f64> = (0..jn).map(|_| cs * rnd()).collect();
            let pe = [ps * rnd(), ps * rnd(), ps * rnd()];
            let d = cone_step(&c, pe, &gcols, rho);
            let image = |d: &[f64]| -> [f64; 3] {
                let mut m = pe;
                for (g, dj) in gcols.iter().zip(d) {
                    for i in 0..3 {
                        m[i] += g[i] * dj;
                    }
                }
                m
            };
            let len = |m: [f64; 3]| (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
            let free: Vec<f64> = c.iter().map(|v| -v).collect();
            if len(image(&free)) <= rho {
                assert_eq!(d, free, "case {case}");
                inside += 1;
                continue;
            }
            let m = image(&d);
            let gtm: Vec<f64> = gcols
                .iter()
                .map(|g| g[0] * m[0] + g[1] * m[1] + g[2] * m[2])
                .collect();
            let cd: Vec<f64> = c.iter().zip(&d).map(|(a, b)| a + b).collect();
            let g2: f64 = gtm.iter().map(|v| v * v).sum();
            let lam = -cd.iter().zip(&gtm).map(|(a, b)| a * b).sum::<f64>() / g2;
            let resid = cd
                .iter()
                .zip(&gtm)
                .map(|(a, b)| (a + lam * b).powi(2))
                .sum::<f64>()
                .sqrt();
            let obj = |d: &[f64]| c.iter().zip(d).map(|(a, b)| (a + b).powi(2)).sum::<f64>();
            // Hildreth on Kelley's cuts: an outer approximation, so its optimum is no
            // worse than the cone's; once its point is (nearly) inside, not better.
            let (mut rows, mut rhs) = (Vec::new(), Vec::new());
            let mut dh = free.clone();
            for _ in 0..60 {
                let mh = image(&dh);
                let mn = len(mh);
                if mn <= rho * (1.0 + 1e-9) {
                    break;
                }
                let n = [mh[0] / mn, mh[1] / mn, mh[2] / mn];
                rows.push(
                    gcols
                        .iter()
                        .map(|g| n[0] * g[0] + n[1] * g[1] + n[2] * g[2])
                        .collect::<Vec<f64>>(),
                );
                rhs.push(rho - (n[0] * pe[0] + n[1] * pe[1] + n[2] * pe[2]));
                let shifted: Vec<f64> = rows
                    .iter()
                    .zip(&rhs)
                    .map(|(row, b): (&Vec<f64>, &f64)| {
                        b - row.iter().zip(&c).map(|(x, y)| x * y).sum::<f64>()
                    })
                    .collect();
                let w = project_origin(&rows, &shifted, 5_000, 1e-15);
                dh = w.iter().zip(&c).map(|(a, b)| a - b).collect();
            }
            if (len(m) - rho).abs() <= 1e-8 * rho {
                // Reached the surface: KKT.
                assert!(
                    lam >= -1e-9 * (1.0 + lam.abs()),
                    "case {case}: lambda {lam}"
                );
                assert!(
                    resid <= 1e-7 * (1.0 + cd.iter().map(|v| v.abs()).sum::<f64>()),
                    "case {case}: stationarity residual {resid}"
                );
                if len(image(&dh)) <= rho * (1.0 + 1e-6) {
                    assert!(
                        obj(&d) <= obj(&dh) * (1.0 + 1e-5) + 1e-12,
                        "case {case}: {} vs Hildreth {}",
                        obj(&d),
                        obj(&dh)
                    );
                }
                active += 1;
            } else {
                // The cone is out of reach (rank-deficient G): the step moves as far in
                // as the cap on lambda allows, and is finite.
                assert!(
                    case % 3 != 0 || jn < 3,
                    "case {case}: a G of rank 3 missed the surface"
                );
                assert!(d.iter().all(|v| v.is_finite()), "case {case}");
                assert!(len(m) <= len(image(&free)), "case {case}");
            }
        }
        assert!(
            active > 90 && inside > 20,
            "active {active}, inside {inside}"
        );
    }
}
