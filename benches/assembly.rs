//! Criterion bench of the assembly: K blocks from the elements (`assemble`), the
//! mass diagonal, and the dense scaled matrix A = M^-1/2 K M^-1/2 the eigen-solve
//! reads (what `FullSolver::solve` does before solving), p = 3, 4, 6, 8, 12.

mod common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use planetmodes::{assemble, BlockMatrix};
use planetmodes::mass_diagonal;
use std::hint::black_box;
use std::time::Duration;

fn bench_assembly(c: &mut Criterion) {
    let mut group = c.benchmark_group("assembly");
    for p in common::PLANETS {
        let (l, x) = common::sample_gear(p);
        let n = l.n_dof();
        let mut k = BlockMatrix::zeros(p);
        let mut m = vec![0.0; n];
        let mut s = vec![0.0; n];
        let mut a = vec![0.0; n * n];
        group.bench_with_input(BenchmarkId::new("k_and_m", n), &n, |bch, _| {
            bch.iter(|| {
                assemble(&l, black_box(&x), &mut k).expect("the example gear assembles");
                mass_diagonal(&l, black_box(&x), &mut m);
                black_box((&k, &m));
            })
        });
        group.bench_with_input(BenchmarkId::new("k_m_scaled_dense", n), &n, |bch, _| {
            bch.iter(|| {
                assemble(&l, black_box(&x), &mut k).expect("the example gear assembles");
                mass_diagonal(&l, black_box(&x), &mut m);
                for (si, &mi) in s.iter_mut().zip(&m) {
                    *si = 1.0 / mi.sqrt();
                }
                k.write_scaled_dense(&s, &mut a);
                black_box(a[0])
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2)).sample_size(50);
    targets = bench_assembly
}
criterion_main!(benches);
