//! Criterion bench of the spinning solve (`solve_spinning`: the gyroscopic problem at
//! speed, the Hermitian 2n form below divergence) against the static solves of the same
//! gear (`FactoredSolver`, what `gear.modes()` runs for a mistuned gear, and the fast
//! `FullSolver`), p = 4 and 12, values only and with vectors. The speeds: ring held,
//! carrier at 3000 rpm, sun and planets in Table 1's ratios (3.333 and -2.5 times the
//! carrier), the ring's rotation held as at speed. `campbell_200` is 200 spinning solves
//! with vectors from 0 to 10000 rpm (a Campbell diagram without the tracking): one gear at
//! many speeds, whose static solve each thread keeps; `spinning_new_gear` alternates two
//! gears, so every call solves its static problem anew. `spinning_general` is the solve
//! past divergence (carrier at 2e5 rpm), where the general real-Schur path runs.
//! `structured_spinning` is the structured solve at speed (`solve_structured_spinning`:
//! the reduced RA, TT and planet problems) of the same tuned gear.

mod common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use planetmodes::{solve_spinning, solve_structured_spinning, FactoredSolver, FullSolver, Held, SpinPath};
use std::hint::black_box;
use std::time::Duration;

const RING_BETA: usize = 6 + 5; // body 1 (ring), DOF beta

fn speeds(p: usize, rpm: f64) -> (Vec<f64>, f64) {
    let wc = rpm * std::f64::consts::PI / 30.0;
    let mut b = vec![3.333 * wc, 0.0, wc];
    b.extend(std::iter::repeat(-2.5 * wc).take(p));
    (b, wc)
}

fn bench_spinning(c: &mut Criterion) {
    let mut group = c.benchmark_group("spinning");
    for p in [4, 12] {
        let (l, x) = common::sample_gear(p);
        let n = l.n_dof();
        let mut mask = vec![false; n];
        mask[RING_BETA] = true;
        let held = Held::from_mask(&l, &mask).unwrap();
        let (body, wc) = speeds(p, 3000.0);
        let (mut vals, mut bounds, mut vecs) = (vec![0.0; n], vec![0.0; n], vec![0.0; n * n]);
        for vectors in [false, true] {
            let suffix = if vectors { "vectors" } else { "values" };
            group.bench_with_input(BenchmarkId::new(format!("spinning_{suffix}"), p), &p, |bch, _| {
                bch.iter(|| black_box(solve_spinning(&l, black_box(&x), &held, &body, wc, vectors).unwrap().frequencies[0]))
            });
            // a new gear at every call (two gears alternating): the static solve is not
            // the thread's kept one, as in a study that draws a gear per sample
            let mut y = x.clone();
            y[l.sun_mesh(0, planetmodes::MeshField::Stiffness)] *= 1.05;
            let gears = [x.clone(), y];
            let mut k = 0usize;
            group.bench_with_input(BenchmarkId::new(format!("spinning_new_gear_{suffix}"), p), &p, |bch, _| {
                bch.iter(|| {
                    k += 1;
                    black_box(solve_spinning(&l, black_box(&gears[k % 2]), &held, &body, wc, vectors).unwrap().frequencies[0])
                })
            });
            group.bench_with_input(BenchmarkId::new(format!("structured_spinning_{suffix}"), p), &p, |bch, _| {
                bch.iter(|| black_box(solve_structured_spinning(&l, black_box(&x), &held, &body, wc, vectors).unwrap().modes.frequencies[0]))
            });
            // past divergence (carrier at 2e5 rpm): the general (real Schur) path
            let (body_g, wc_g) = speeds(p, 2.0e5);
            assert_eq!(solve_spinning(&l, &x, &held, &body_g, wc_g, false).unwrap().path, SpinPath::General);
            group.bench_with_input(BenchmarkId::new(format!("spinning_general_{suffix}"), p), &p, |bch, _| {
                bch.iter(|| black_box(solve_spinning(&l, black_box(&x), &held, &body_g, wc_g, vectors).unwrap().frequencies[0]))
            });
            let mut s = FactoredSolver::new(&l);
            group.bench_with_input(BenchmarkId::new(format!("static_factored_{suffix}"), p), &p, |bch, _| {
                bch.iter(|| black_box(s.solve(black_box(&x), &mut vals, vectors.then_some(vecs.as_mut_slice()), &mut bounds).unwrap()))
            });
            let mut f = FullSolver::new(&l, vectors);
            group.bench_with_input(BenchmarkId::new(format!("static_fast_{suffix}"), p), &p, |bch, _| {
                bch.iter(|| {
                    f.solve(black_box(&x), &mut vals, vectors.then_some(vecs.as_mut_slice())).unwrap();
                    black_box(vals[0])
                })
            });
        }
        let runs: Vec<(Vec<f64>, f64)> = (0..200).map(|i| speeds(p, 10000.0 * i as f64 / 199.0)).collect();
        group.bench_with_input(BenchmarkId::new("campbell_200", p), &p, |bch, _| {
            bch.iter(|| {
                let mut top = 0.0;
                for (body, wc) in &runs {
                    top += solve_spinning(&l, black_box(&x), &held, body, *wc, true).unwrap().frequencies[0];
                }
                black_box(top)
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2)).sample_size(10);
    targets = bench_spinning
}
criterion_main!(benches);
