//! Hardening 2 (issue 25, item 7): demonstrations as recorders make them. Demos at very
//! different rates (50 Hz beside 5 kHz) learn with the default kernel count, which
//! adapts to the phase resolution of the nominal demo's grid (every demo is resampled
//! onto it); a count asked for explicitly that the grid cannot carry is refused, naming
//! the grid. The swing set is resampled by interpolation in the test.

use sdmp::demo::{Demonstration, Demonstrations};
use sdmp::learn::{self, LearnSettings};

use crate::common::root;

/// `d` resampled at about `hz` over its whole duration (a recorder that records from its
/// first to its last sample), by its linear interpolation. The rate is rounded so that the
/// last sample is the demo's last: cut at a multiple of 1/hz, a 50 Hz copy loses up to
/// 20 ms of the follow-through and ends moving, another motion than the demo's.
fn resample(d: &Demonstration, hz: f64) -> Demonstration {
    let t0 = d.times()[0];
    let n = (d.duration() * hz).round() as usize + 1;
    let mut times = Vec::with_capacity(n);
    let mut pos = Vec::with_capacity(n * d.dofs());
    let mut q = vec![0.0; d.dofs()];
    for c in 0..n {
        let t = t0 + d.duration() * c as f64 / (n - 1) as f64;
        d.interpolate(t, &mut q);
        times.push(t);
        pos.extend_from_slice(&q);
    }
    Demonstration::new(d.name(), d.dofs(), times, pos).unwrap()
}

fn swing() -> Demonstrations {
    sdmp::io::demos::load(root().join("examples/demos/swing")).unwrap()
}

/// The swing set with demo `k` at `hz_k` (the others unchanged, or at `others`).
fn mixed(rates: &[(usize, f64)], others: Option<f64>) -> Demonstrations {
    let s = swing();
    let demos = s
        .demos()
        .iter()
        .enumerate()
        .map(|(k, d)| match rates.iter().find(|(i, _)| *i == k) {
            Some((_, hz)) => resample(d, *hz),
            None => others.map_or_else(|| d.clone(), |hz| resample(d, hz)),
        })
        .collect();
    Demonstrations::new(s.dof_names().to_vec(), demos).unwrap()
}

fn worst_rmse(r: &learn::LearnReport) -> f64 {
    r.demos.iter().map(|d| d.rmse).fold(0.0, f64::max)
}

#[test]
fn demos_at_50_hz_and_5_khz_learn_with_the_default_kernels() {
    let base = swing();
    let cfg = LearnSettings::default().config_for(&base).unwrap();
    let (_, r0) = learn::learn(&base, &cfg).unwrap();
    // demo 0 at 50 Hz (about 37 samples), demo 1 at 5 kHz: before, "--kernels: at most
    // the 37 samples of the shortest demonstration" although no count was asked for.
    let d = mixed(&[(0, 50.0), (1, 5000.0)], None);
    let cfg = LearnSettings::default().config_for(&d).unwrap();
    let (model, r) = learn::learn(&d, &cfg).unwrap();
    assert!(model.n_kernels() >= 2, "{}", r.kernels_reason);
    // the reproductions of the resampled set stay as close to their demos as those of
    // the original set (the 50 Hz demo loses its detail between samples: 2 mrad more).
    let (w0, w) = (worst_rmse(&r0), worst_rmse(&r));
    let each: Vec<String> = r
        .demos
        .iter()
        .zip(&r0.demos)
        .map(|(a, b)| format!("{:.5}/{:.5}", a.rmse, b.rmse))
        .collect();
    assert!(
        w <= w0 + 2e-3,
        "worst RMSE {w} rad against {w0} rad unresampled; each (now/before): {}",
        each.join(" ")
    );
}

#[test]
fn a_50_hz_nominal_grid_caps_the_default_kernels_and_refuses_an_asked_count() {
    // every demo at 50 Hz but one at 5 kHz: the nominal grid has about 37 samples
    let d = mixed(&[(3, 5000.0)], Some(50.0));
    let grid = d.demos()[0].samples();
    assert!(grid < 50, "{grid} samples at 50 Hz");
    let cfg = LearnSettings::default().config_for(&d).unwrap();
    let (model, r) = learn::learn(&d, &cfg).unwrap();
    assert!(model.n_kernels() <= grid, "{} kernels", model.n_kernels());
    assert!(r.kernels_reason.contains("capped"), "{}", r.kernels_reason);
    let asked = LearnSettings {
        kernels: 60,
        ..Default::default()
    };
    let e = asked.config_for(&d).unwrap_err().to_string();
    assert!(
        e.contains("--kernels") && e.contains("nominal demonstration") && e.contains("60"),
        "{e}"
    );
}

#[test]
fn a_demo_of_a_million_rows_learns_in_seconds_and_reproduces_as_before() {
    let base = swing();
    let (_, r0) =
        learn::learn(&base, &LearnSettings::default().config_for(&base).unwrap()).unwrap();
    // demo 2 at 10^6 rows over its duration (about 1.4 MHz)
    let hz = 1e6 / base.demos()[2].duration();
    let d = mixed(&[(2, hz)], None);
    assert!(d.demos()[2].samples() >= 1_000_000);
    let t = std::time::Instant::now();
    let cfg = LearnSettings::default().config_for(&d).unwrap();
    let (_, r) = learn::learn(&d, &cfg).unwrap();
    let took = t.elapsed();
    assert!(took.as_secs_f64() <= 5.0, "learning took {took:?}");
    // the dense demo's reproduction matches the one of its original within 1 mrad
    // (the same motion, interpolated; its figures come from a 20 001-sample grid)
    assert!(
        (r.demos[2].rmse - r0.demos[2].rmse).abs() <= 1e-3,
        "RMSE {} rad against {} rad",
        r.demos[2].rmse,
        r0.demos[2].rmse
    );
    assert!((worst_rmse(&r) - worst_rmse(&r0)).abs() <= 1e-3);
}
