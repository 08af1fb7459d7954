//! Learning time: 15 demos x 1000 samples x 4 DoF, J = 3, default kernels, per regressor.
//!
//! `cargo bench --bench learn`; throughput is reported in demo samples per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sdmp::learn::{learn, Demonstration, Demonstrations, LearnConfig, Regressor, StyleCount};

fn demos() -> Demonstrations {
    let demos = (0..15)
        .map(|m| {
            let dur = 1.0 + 0.05 * m as f64;
            let t: Vec<f64> = (0..1000).map(|c| dur * c as f64 / 999.0).collect();
            let mut y = Vec::with_capacity(4000);
            for &tt in &t {
                let u = tt / dur;
                for d in 0..4 {
                    let a = 0.3 + 0.05 * ((m * (d + 1)) % 7) as f64;
                    y.push(
                        a * (std::f64::consts::PI * u * (1.0 + d as f64)).sin() * (1.0 - u)
                            + 0.2 * d as f64 * u,
                    );
                }
            }
            Demonstration::new(format!("d{m}"), 4, t, y).unwrap()
        })
        .collect();
    Demonstrations::new((1..=4).map(|d| format!("q{d}")).collect(), demos).unwrap()
}

fn bench(c: &mut Criterion) {
    let demos = demos();
    let mut g = c.benchmark_group("learn_15x1000x4");
    g.throughput(Throughput::Elements(15 * 1000));
    g.sample_size(10);
    for reg in [Regressor::Lwr, Regressor::Ls, Regressor::Gpr] {
        let cfg = LearnConfig {
            styles: StyleCount::Fixed(3),
            regressor: reg,
            ..Default::default()
        };
        g.bench_function(reg.to_string(), |b| {
            b.iter(|| std::hint::black_box(learn(&demos, &cfg).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
