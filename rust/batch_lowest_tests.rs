//! Tests of the lowest-modes path of the batch engine (`BatchOptions::modes`): its
//! outputs are the full run's first k entries (eigenvalues bit for bit those of the
//! eigenvalues-only run; shapes, purities and tracking to round-off), with and without
//! held DOFs, on mistuned and tuned samples; k is closed over the nominal groups.

use super::*;
use crate::model::assembly::tests::sample_gear;
use crate::model::MeshField;

/// Nominal modes of `x` (all n, degenerate groups by the purity rule) to track against.
fn nominal(l: &Layout, x: &[f64], held: &Held) -> Nominal {
    let (n, nf) = (l.n_dof(), held.n_free());
    let mut s = FullSolver::with_held(l, true, held);
    let (mut v, mut q) = (vec![0.0; nf], vec![0.0; n * nf]);
    s.solve(x, &mut v, Some(&mut q)).unwrap();
    let shapes = q.chunks_exact(n).flat_map(|c| held.free().iter().map(move |&d| c[d])).collect();
    let atol = GROUP_ATOL * v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let (mut group_of, mut start, mut g) = (vec![0; nf], 0, 0);
    while start < nf {
        let end = group_end(&v, start + 1, atol);
        group_of[start..end].fill(g);
        (start, g) = (end, g + 1);
    }
    Nominal { n: nf, shapes, group_of, groups: g }
}

/// Mistuned rows of the 2p mesh stiffnesses (+-5 %), and the nominal row itself.
fn mistuned(l: &Layout, x: &[f64], samples: usize) -> (Vec<usize>, Vec<f64>) {
    let slots: Vec<usize> = (0..l.planets).flat_map(|i| [l.sun_mesh(i, MeshField::Stiffness), l.ring_mesh(i, MeshField::Stiffness)]).collect();
    let mut r = crate::linalg::tests::Lcg(11);
    let mut values: Vec<f64> = slots.iter().map(|&s| x[s]).collect();
    for _ in 1..samples {
        values.extend(slots.iter().map(|&s| x[s] * (0.95 + 0.1 * r.next())));
    }
    (slots, values)
}

fn check_lowest_equals_full(p: usize, held: &Held, k: usize) {
    let (l, x) = sample_gear(p);
    let (nd, nf) = (l.n_dof(), held.n_free());
    let nom = nominal(&l, &x, held);
    let (slots, values) = mistuned(&l, &x, 9);
    let opts = BatchOptions { shapes: true, purity: true, track: Some(&nom), threads: Some(2), held: Some(held), ..Default::default() };
    let full = solve_batch(&l, &x, &slots, &values, &opts).unwrap();
    let low = solve_batch(&l, &x, &slots, &values, &BatchOptions { modes: Some(k), ..opts }).unwrap();
    let freq = solve_batch(&l, &x, &slots, &values, &BatchOptions { held: Some(held), threads: Some(1), ..Default::default() }).unwrap();
    let km = nom.closed(k);
    assert_eq!((full.modes, low.modes), (nf, km));
    assert!(km >= k && km < nf, "p = {p}, k = {k}: closed to {km}");
    assert_eq!(low.eigenvalues, freq.eigenvalues, "the eigenvalues of the eigenvalues-only run");
    assert_eq!(low.status, full.status);
    assert_eq!(low.path, full.path);
    let samples = low.status.len();
    assert_eq!((low.shapes.len(), low.purity.len(), low.order.len()), (samples * km * nd, samples * km, samples * km));
    for s in 0..samples {
        let (a, b) = (&full.eigenvalues[s * nf..(s + 1) * nf], &low.eigenvalues[s * nf..(s + 1) * nf]);
        let top = a[nf - 1];
        assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12 * top), "sample {s}");
        assert_eq!(&full.types[s * nf..s * nf + km], &low.types[s * km..(s + 1) * km], "sample {s}");
        // the same sample mode, or (in a tuned sample's degenerate group, whose basis is
        // arbitrary) one of the same group
        let atol = GROUP_ATOL * top;
        for j in 0..km {
            let (of, ol) = (full.order[s * nf + j] as usize, low.order[s * km + j] as usize);
            assert!(of == ol || (a[of] - a[ol]).abs() <= GROUP_RTOL * a[of].abs() + atol, "sample {s}, nominal mode {j}: {of} vs {ol}");
        }
        for j in 0..km {
            let (pf, pl) = (full.purity[s * nf + j], low.purity[s * km + j]);
            let (mf, ml) = (full.mac[s * nf + j], low.mac[s * km + j]);
            assert!((pf - pl).abs() < 1e-8 && (mf - ml).abs() < 1e-8, "sample {s}, mode {j}: purity {pf} vs {pl}, MAC {mf} vs {ml}");
        }
        // shapes: the same vectors (sign rule) where the eigenvalue is simple; a tuned
        // sample (s = 0) has degenerate pairs, whose basis is arbitrary: compare spans
        // by the M-weighted projection
        let m = {
            let mut m = vec![0.0; nd];
            let mut xs = x.clone();
            for (&sl, &v) in slots.iter().zip(&values[s * slots.len()..]) {
                xs[sl] = v;
            }
            crate::model::mass_diagonal(&l, &xs, &mut m);
            m
        };
        let col = |o: &BatchOutput, w: usize, j: usize| o.shapes[(s * w + j) * nd..(s * w + j + 1) * nd].to_vec();
        for j in 0..km {
            let (start, end) = ((0..=j).rev().take_while(|&i| i == j || group_end(a, i + 1, atol) > j).last().unwrap(), group_end(a, j + 1, atol));
            let qj = col(&low, km, j);
            let inside: f64 = (start..end).map(|c| col(&full, nf, c).iter().zip(&qj).zip(&m).map(|((u, v), w)| u * v * w).sum::<f64>().powi(2)).sum();
            assert!((inside - 1.0).abs() < 1e-8, "p = {p}, sample {s}, mode {j}: {inside}");
            if end - start == 1 {
                // both vectors within about eps lambda_max / gap of the exact one
                let gap = [j.checked_sub(1), (j + 1 < nf).then_some(j + 1)].into_iter().flatten().map(|i| (a[i] - a[j]).abs()).fold(f64::INFINITY, f64::min);
                let tol = (1e3 * f64::EPSILON * top / gap).max(1e-9);
                let qf = col(&full, nf, j);
                let big = qf.iter().fold(0.0f64, |a, b| a.max(b.abs()));
                let diff = qf.iter().zip(&qj).fold(0.0f64, |a, (u, v)| a.max((u - v).abs()));
                assert!(diff <= tol * big, "p = {p}, sample {s}, mode {j}: {diff:e} > {tol:e} of {big:e} (gap {gap:e}, top {top:e})");
            }
        }
    }
}

#[test]
fn lowest_modes_are_the_full_runs_first_entries() {
    for (p, k) in [(4, 10), (4, 1), (5, 12)] {
        let (l, _) = sample_gear(p);
        check_lowest_equals_full(p, &Held::none(&l), k);
    }
}

#[test]
fn lowest_modes_with_held_dofs() {
    let (l, _) = sample_gear(4);
    let mut mask = vec![false; l.n_dof()];
    Layout::body_dofs(crate::model::RING).for_each(|d| mask[d] = true);
    check_lowest_equals_full(4, &Held::from_mask(&l, &mask).unwrap(), 8);
}

#[test]
fn lowest_modes_without_tracking_and_bad_counts() {
    let (l, x) = sample_gear(4);
    let n = l.n_dof();
    let (slots, values) = mistuned(&l, &x, 5);
    let opts = BatchOptions { purity: true, threads: Some(1), ..Default::default() };
    let full = solve_batch(&l, &x, &slots, &values, &opts).unwrap();
    // mode 1 and 2 of the tuned sample are a pair: without tracking k is not closed
    // over nominal groups, but the labels of the sample's pair are computed whole
    let low = solve_batch(&l, &x, &slots, &values, &BatchOptions { modes: Some(2), ..opts }).unwrap();
    assert_eq!(low.modes, 2);
    for s in 0..5 {
        assert_eq!(&full.types[s * n..s * n + 2], &low.types[s * 2..s * 2 + 2]);
        assert!((0..2).all(|j| (full.purity[s * n + j] - low.purity[s * 2 + j]).abs() < 1e-8));
    }
    // all modes: the usual vectors path, bit for bit
    let all = solve_batch(&l, &x, &slots, &values, &BatchOptions { modes: Some(n), ..opts }).unwrap();
    assert_eq!((all.purity, all.types), (full.purity, full.types));
    for bad in [0, n + 1] {
        let e = solve_batch(&l, &x, &slots, &values, &BatchOptions { modes: Some(bad), ..opts }).err().expect("an error");
        assert!(e.to_string().contains(&format!("modes: must be in [1, {n}], got {bad}")), "{e}");
    }
}

#[test]
fn closed_covers_whole_groups() {
    let nom = Nominal { n: 6, shapes: vec![0.0; 36], group_of: vec![0, 1, 1, 2, 3, 3], groups: 4 };
    assert_eq!([1, 2, 3, 4, 5, 6, 9].map(|k| nom.closed(k)), [1, 3, 3, 4, 6, 6, 6]);
}

/// A timing harness, not a test: `cargo test --release --lib lowest_timing -- --ignored --nocapture`.
#[test]
#[ignore]
fn lowest_timing() {
    let (l, x) = sample_gear(4);
    let held = Held::none(&l);
    let nom = nominal(&l, &x, &held);
    let (slots, values) = mistuned(&l, &x, 2048);
    let base = BatchOptions { threads: Some(1), ..Default::default() };
    let cases: [(&str, BatchOptions); 8] = [
        ("values", BatchOptions { ..base }),
        ("shapes all", BatchOptions { shapes: true, ..base }),
        ("shapes k12", BatchOptions { shapes: true, modes: Some(12), ..base }),
        ("purity all", BatchOptions { purity: true, ..base }),
        ("purity k12", BatchOptions { purity: true, modes: Some(12), ..base }),
        ("track k12", BatchOptions { track: Some(&nom), modes: Some(12), ..base }),
        ("classify all", BatchOptions { purity: true, track: Some(&nom), ..base }),
        ("classify k12", BatchOptions { purity: true, track: Some(&nom), modes: Some(12), ..base }),
    ];
    for _ in 0..2 {
        for (name, o) in &cases {
            let t = std::time::Instant::now();
            let out = solve_batch(&l, &x, &slots, &values, o).unwrap();
            let us = t.elapsed().as_secs_f64() * 1e6 / 2048.0;
            let acc = out.path.iter().filter(|&&p| p == ACCURATE).count();
            println!("{name:>14}: {us:7.1} us/sample, {acc} accurate, modes {}", out.modes);
        }
    }
}

/// The best (least loaded) time of `f` in microseconds per call: `reps` rounds of `inner` calls.
fn best_us(reps: usize, inner: usize, mut f: impl FnMut()) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t = std::time::Instant::now();
        for _ in 0..inner {
            f();
        }
        best = best.min(t.elapsed().as_secs_f64() * 1e6 / inner as f64);
    }
    best
}

/// A profile of one `modes=12` sample of the p = 4 mistuned study (one thread, best of
/// many rounds: robust to a loaded machine), not a test:
/// `cargo test --release --lib lowest_profile -- --ignored --nocapture`.
#[test]
#[ignore]
fn lowest_profile() {
    use crate::linalg::symmetric::SymEigen;
    let (l, x0) = sample_gear(4);
    let (n, held) = (l.n_dof(), Held::none(&l));
    let nom = nominal(&l, &x0, &held);
    let (slots, values) = mistuned(&l, &x0, 3);
    let mut x = x0.clone();
    load_sample(&l, &x0, &slots, &values[slots.len()..2 * slots.len()], &mut x).unwrap();
    let k = nom.closed(12);
    let mut s = FullSolver::new(&l, false);
    let (mut vals, mut q) = (vec![0.0; n], vec![0.0; n * k]);
    let t_vals = best_us(400, 20, || s.solve(&x, &mut vals, None).unwrap());
    let t_vecs = best_us(400, 20, || s.lowest(k, &mut q).unwrap());
    // the symmetric solver alone: inverse iteration against the back-transformation
    let mut a = vec![0.0; n * n];
    let mut kk = crate::model::assembly::BlockMatrix::zeros(l.planets);
    crate::model::assembly::assemble_with(&l, &x, &[], &mut kk).unwrap();
    let ms: Vec<f64> = s.masses().iter().map(|v| 1.0 / v.sqrt()).collect();
    kk.write_scaled_lower(&ms, &mut a);
    let mut se = SymEigen::new(n, false);
    let mut v2 = vec![0.0; n];
    se.solve(&a, &mut v2, None).unwrap();
    let mut u = vec![0.0; n * k];
    let t_sym = best_us(400, 20, || se.lowest(k, &mut u).unwrap());
    let t_apply = best_us(400, 20, || se.apply_only(k));
    println!("back-transformation of {k} columns: {t_apply:.2} us");
    let (td, te, raw) = se.kept();
    let (td, te, raw) = (td.to_vec(), te.to_vec(), raw.to_vec());
    let mut st = crate::linalg::stein::Stein::new(n);
    let ld = n.div_ceil(8) * 8;
    let mut z = vec![0.0; ld * k];
    let t_stein = best_us(400, 20, || st.vectors(&td, &te, &raw[..k], &mut z, ld).unwrap());
    for kq in [1, 4, 8, 9, 13] {
        let t = best_us(400, 20, || st.vectors(&td, &te, &raw[..kq], &mut z, ld).unwrap());
        println!("inverse iteration of {kq} vectors: {t:.2} us");
    }
    println!("vectors computed again by the single-vector loop: {} of {k}", st.redone());
    let m = s.masses().to_vec();
    let alpha = x[l.planet_angles()].to_vec();
    let basis = PurityBasis::new(&alpha, &m);
    let (mut types, mut pur, mut scratch) = (vec![0u8; k], vec![0.0; k], Vec::new());
    let t_pur = best_us(400, 20, || basis.classify_lowest(&vals, k, &q, &m, &mut types, &mut pur, &mut scratch));
    let mut tr = Tracker::new(&nom);
    let (mut order, mut mac) = (vec![0u32; k], vec![0.0; k]);
    let t_track = best_us(400, 20, || tr.track_lowest(&nom, k, &q, &m, &mut order, &mut mac));
    let top = raw[n - 1];
    let gaps: Vec<String> = raw[..k].windows(2).map(|w| format!("{:.1e}", (w[1] - w[0]) / top)).collect();
    println!("p = 4, k = {k}: eigenvalues (assembly, checks, sterf) {t_vals:.1} us; vectors {t_vecs:.1} us \
              (SymEigen::lowest {t_sym:.1} us: inverse iteration {t_stein:.1} us, the rest back-transformation); \
              purity {t_pur:.1} us; tracking {t_track:.1} us");
    println!("relative gaps of the kept eigenvalues (ortol 1e-3 of ||T||_1 >= lambda_max): {gaps:?}");
}
