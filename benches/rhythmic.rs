//! Rhythmic learning time: the first 20 walks of `examples/demos/gait` (hip, knee, ankle;
//! 3-6 cycles at 100-200 Hz each), default settings, per regressor. The done-when bar of
//! issue 24 is GPR <= 1 s. The set is read from `SDMP_GAIT_DIR` when set.
//!
//! `cargo bench --bench rhythmic`.

use criterion::{criterion_group, criterion_main, Criterion};
use sdmp::demo::Demonstrations;
use sdmp::learn::Regressor;
use sdmp::rhythmic::{learn, RhythmicConfig};

fn gait() -> Demonstrations {
    let dir = std::env::var("SDMP_GAIT_DIR")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/examples/demos/gait").into());
    let all = sdmp::io::demos::load(std::path::Path::new(&dir))
        .expect("the gait demonstrations (examples/demos/gait or SDMP_GAIT_DIR)");
    Demonstrations::new(
        all.dof_names().to_vec(),
        all.demos()[..20.min(all.len())].to_vec(),
    )
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let demos = gait();
    let mut g = c.benchmark_group("rhythmic_learn_20_walks");
    g.sample_size(10);
    for reg in [Regressor::Lwr, Regressor::Ls, Regressor::Gpr] {
        let cfg = RhythmicConfig {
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
