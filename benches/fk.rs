//! FK throughput of the built-in arm (examples/arm4.urdf), one core:
//! * `fk_f64`: `Arm::fk` (elbow + tip, f64), evaluations/s;
//! * `fk_f32_lanes16`: `arm::fk_lanes` (structure of arrays, 16 configurations per call).
//!
//! `cargo bench --bench fk`; criterion reports elements/s (= FK evaluations/s).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sdmp::arm::{fk_lanes, Arm, FkPlan};
use std::hint::black_box;

const N: usize = 4096;

fn postures() -> Vec<[f64; 4]> {
    let mut s = 0x1234_5678_9abc_def0u64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..N)
        .map(|_| {
            [
                next() * 2.0 - 0.5,
                next() * 1.5,
                next() * 2.0 - 1.0,
                next() * 2.0,
            ]
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let arm = Arm::builtin();
    let qs = postures();
    let mut g = c.benchmark_group("fk");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("fk_f64", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for q in &qs {
                let p = arm.fk(black_box(q));
                acc += p.tip[0] + p.elbow[2];
            }
            black_box(acc)
        })
    });
    let plan = FkPlan::new(&arm.zchain_f32());
    let lanes: Vec<[[f32; 16]; 4]> = qs
        .chunks(16)
        .map(|c| std::array::from_fn(|d| std::array::from_fn(|l| c[l][d] as f32)))
        .collect();
    g.bench_function("fk_f32_lanes16", |b| {
        let mut e = [[0.0f32; 16]; 3];
        let mut t = [[0.0f32; 16]; 3];
        b.iter(|| {
            let mut acc = 0.0f32;
            for q in &lanes {
                fk_lanes(&plan, black_box(q), &mut e, &mut t);
                acc += t[0][0] + e[2][15];
            }
            black_box(acc)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
