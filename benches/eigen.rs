//! Criterion bench of the generalized eigen-solve at the sizes of typical
//! planetary gear models (6 DOF per body: 3 + p bodies, p = 3..12).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use planetmodes::eigen::{solve_scaled, EigenWorkspace};
use std::hint::black_box;

/// Random SPD K = B^T B + n I and masses in [0.5, 2.5), from a fixed LCG (no rand crate).
fn random_problem(n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut state = seed;
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let b: Vec<f64> = (0..n * n).map(|_| next() - 0.5).collect();
    let mut k = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            let dot: f64 = (0..n).map(|l| b[l + i * n] * b[l + j * n]).sum();
            k[i + j * n] = dot + if i == j { n as f64 } else { 0.0 };
        }
    }
    let m = (0..n).map(|_| 0.5 + 2.0 * next()).collect();
    (k, m)
}

fn bench_eigen(c: &mut Criterion) {
    let mut group = c.benchmark_group("solve_scaled");
    for n in [36usize, 42, 54, 66, 90] {
        let (k, m) = random_problem(n, n as u64);
        for vectors in [false, true] {
            let mut ws = EigenWorkspace::new(n, vectors);
            let mut vals = vec![0.0; n];
            let mut vecs = vec![0.0; n * n];
            let name = if vectors { "vectors" } else { "values" };
            group.bench_with_input(BenchmarkId::new(name, n), &n, |bch, _| {
                bch.iter(|| {
                    let v = if vectors {
                        Some(vecs.as_mut_slice())
                    } else {
                        None
                    };
                    solve_scaled(black_box(&k), black_box(&m), &mut ws, &mut vals, v).unwrap();
                    black_box(vals[0])
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_eigen);
criterion_main!(benches);
