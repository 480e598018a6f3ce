//! Criterion bench of the structured solver for tuned gears (12, 24 and 6-column
//! RA, TT and planet problems) against the full solves of the same gear, p = 3, 4, 6,
//! 8, 12: `structured` (factored reduced problems, `StructuredSolver::solve`, the
//! accurate path), `structured_fast` (reduced K formed, `solve_fast`), `factored` (the
//! accurate full solve, `FactoredSolver::solve`, what `method="full"` runs) and `full`
//! (the fast path, `FullSolver::solve`: assembly + scaling + eigen-solve), and
//! `structured_canonical` (the accurate structured solve with vectors followed by the
//! canonical basis of its modes on the solve's factors, `StructuredSolver::canonical`).
//! All reuse their buffers across iterations.

mod common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use planetmodes::{FactoredSolver, FullSolver};
use planetmodes::{StructuredSolver, GROUP_RTOL};
use std::hint::black_box;
use std::time::Duration;

fn bench_structured(c: &mut Criterion) {
    let mut group = c.benchmark_group("structured");
    for p in common::PLANETS {
        let (l, x) = common::sample_gear(p);
        let n = l.n_dof();
        for vectors in [false, true] {
            let name = if vectors { "structured_vectors" } else { "structured_values" };
            let mut st = StructuredSolver::new(&l);
            let mut vals = vec![0.0; n];
            let mut types = vec![0u8; n];
            let mut vecs = vec![0.0; n * n];
            let mut bounds = vec![0.0; n];
            group.bench_with_input(BenchmarkId::new(name, n), &n, |bch, _| {
                bch.iter(|| {
                    st.solve(black_box(&x), &mut vals, &mut types, vectors.then_some(vecs.as_mut_slice()), &mut bounds).unwrap();
                    black_box(vals[0])
                })
            });
            let name = if vectors { "structured_fast_vectors" } else { "structured_fast_values" };
            group.bench_with_input(BenchmarkId::new(name, n), &n, |bch, _| {
                bch.iter(|| {
                    st.solve_fast(black_box(&x), &mut vals, &mut types, vectors.then_some(vecs.as_mut_slice())).unwrap();
                    black_box(vals[0])
                })
            });
            if vectors {
                // the solve with the canonical basis of its modes on the factors (what
                // `gear.modes()` runs on a tuned gear)
                let mut q = vec![0.0; n * n];
                group.bench_with_input(BenchmarkId::new("structured_canonical", n), &n, |bch, _| {
                    bch.iter(|| {
                        st.solve(black_box(&x), &mut vals, &mut types, Some(q.as_mut_slice()), &mut bounds).unwrap();
                        black_box(st.canonical(&x, &vals, &mut q, GROUP_RTOL).is_some())
                    })
                });
            }
            let mut f = FactoredSolver::new(&l);
            let name = if vectors { "factored_vectors" } else { "factored_values" };
            group.bench_with_input(BenchmarkId::new(name, n), &n, |bch, _| {
                bch.iter(|| {
                    f.solve(black_box(&x), &mut vals, vectors.then_some(vecs.as_mut_slice()), &mut bounds).unwrap();
                    black_box(vals[0])
                })
            });
            let mut s = FullSolver::new(&l, vectors);
            let name = if vectors { "full_vectors" } else { "full_values" };
            group.bench_with_input(BenchmarkId::new(name, n), &n, |bch, _| {
                bch.iter(|| {
                    s.solve(black_box(&x), &mut vals, vectors.then_some(vecs.as_mut_slice())).unwrap();
                    black_box(vals[0])
                })
            });
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2)).sample_size(50);
    targets = bench_structured
}
criterion_main!(benches);
