//! Criterion bench of the factored solve (`FactoredSolver`: spring rows, structural
//! rank, pivoted QR and one-sided Jacobi) against the fast full solve (`FullSolver`:
//! assembly + scaling + tridiagonal QL/QR) of the example gear, p = 4 and 12, values
//! only and with vectors. Both reuse their buffers across iterations. The `mistuned`
//! cases (planet 1's sun mesh 5 % stiffer, the gear of benches/single_gear.py that takes
//! this solve at the API) time the factored solve alone.

mod common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use planetmodes::{FactoredSolver, FullSolver, MeshField};
use std::hint::black_box;
use std::time::Duration;

fn bench_factored(c: &mut Criterion) {
    let mut group = c.benchmark_group("factored");
    for p in [4, 12] {
        let (l, x) = common::sample_gear(p);
        let n = l.n_dof();
        let (mut vals, mut bounds, mut vecs) = (vec![0.0; n], vec![0.0; n], vec![0.0; n * n]);
        for vectors in [false, true] {
            let mut s = FactoredSolver::new(&l);
            let name = if vectors { "factored_vectors" } else { "factored_values" };
            group.bench_with_input(BenchmarkId::new(name, p), &p, |bch, _| {
                bch.iter(|| black_box(s.solve(black_box(&x), &mut vals, vectors.then_some(vecs.as_mut_slice()), &mut bounds).unwrap()))
            });
            let mut f = FullSolver::new(&l, vectors);
            let name = if vectors { "full_vectors" } else { "full_values" };
            group.bench_with_input(BenchmarkId::new(name, p), &p, |bch, _| {
                bch.iter(|| {
                    f.solve(black_box(&x), &mut vals, vectors.then_some(vecs.as_mut_slice())).unwrap();
                    black_box(vals[0])
                })
            });
        }
    }
    for p in [4, 12] {
        let (l, mut x) = common::sample_gear(p);
        x[l.sun_mesh(1, MeshField::Stiffness)] *= 1.05;
        let n = l.n_dof();
        let (mut vals, mut bounds, mut vecs) = (vec![0.0; n], vec![0.0; n], vec![0.0; n * n]);
        for vectors in [false, true] {
            let mut s = FactoredSolver::new(&l);
            let name = if vectors { "mistuned_vectors" } else { "mistuned_values" };
            group.bench_with_input(BenchmarkId::new(name, p), &p, |bch, _| {
                bch.iter(|| black_box(s.solve(black_box(&x), &mut vals, vectors.then_some(vecs.as_mut_slice()), &mut bounds).unwrap()))
            });
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2)).sample_size(30);
    targets = bench_factored
}
criterion_main!(benches);
