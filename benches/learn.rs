//! Learning time: 15 demos x 1000 samples x 4 DoF, J = 3, default kernels, per regressor.
//!
//! `cargo bench --bench learn`; throughput is reported in demo samples per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sdmp::learn::{learn, LearnConfig, Regressor, StyleCount};

mod common;
use common::synthetic_demos as demos;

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
