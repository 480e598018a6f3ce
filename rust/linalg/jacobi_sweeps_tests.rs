//! The preconditioned Jacobi step (`X V0`) against the plain one (`V0 = I`): the same
//! singular values to the accuracy bound on graded matrices and on the factors
//! `F = diag(sqrt k) B M^-1/2` of the example gear, in fewer sweeps; the values and the
//! vectors paths bit-identical; the plain fallback above the fast solver's limit.

use crate::linalg::eigen::FAST_MAX_N;
use crate::linalg::jacobi::dot;
use crate::linalg::jacobi::tests::{graded, max_rel, orthogonal, orthonormality, sorted_desc, Lcg};
use crate::linalg::jacobi::{JacobiSvd, SvdInfo};
use crate::model::elements::for_each_element;
use crate::model::{example_gear, mass_diagonal, MeshField};

const EPS: f64 = f64::EPSILON;

/// Singular values and right singular vectors of the row-major `m x n` matrix `a`, with
/// or without the preconditioner.
fn solve(a: &[f64], m: usize, n: usize, pre: bool) -> (Vec<f64>, Vec<f64>, SvdInfo) {
    let mut ws = JacobiSvd::new(n);
    ws.set_preconditioning(pre);
    let (mut s, mut v) = (vec![0.0; n], vec![0.0; n * n]);
    let info = ws.with_vectors(a, m, &mut s, &mut v).unwrap();
    (s, v, info)
}

/// The factor `F` (row-major, one row per spring with k > 0) of the example gear with
/// `p` planets (the benches' sun radius), planet 1's sun mesh 5 % stiffer if `mistuned`.
pub(crate) fn gear_factor(p: usize, mistuned: bool) -> (Vec<f64>, usize, usize) {
    let rs = if p <= 6 { 0.024 } else { (1.15 * 0.016 * (1.0 / (std::f64::consts::PI / p as f64).sin() - 1.0)).max(0.024) };
    let (l, mut x) = example_gear(p, rs);
    if mistuned {
        x[l.sun_mesh(1, MeshField::Stiffness)] *= 1.05;
    }
    let n = l.n_dof();
    let mut m = vec![0.0; n];
    mass_diagonal(&l, &x, &mut m);
    let mut f = Vec::new();
    for_each_element(&l, &x, |e| {
        if e.stiffness <= 0.0 {
            return;
        }
        let mut row = vec![0.0; n];
        let (a, b) = e.coupling().bodies();
        for (body, r) in [(Some(a), &e.row_a), (b, &e.row_b)] {
            let Some(body) = body else { continue };
            for d in 0..6 {
                row[6 * body + d] = (e.stiffness.sqrt() * r[d]) / m[6 * body + d].sqrt();
            }
        }
        f.extend(row);
    });
    let rows = f.len() / n;
    (f, rows, n)
}

/// The 2-norm condition number of the row-major `m x n` matrix `c` (full column rank).
fn kappa(c: &[f64], m: usize, n: usize) -> f64 {
    let (s, _, _) = solve(c, m, n, false);
    s[0] / s[n - 1]
}

#[test]
fn preconditioned_and_plain_agree_on_graded_matrices() {
    let mut rng = Lcg(21);
    for n in [12, 24, 42, 90] {
        let q = orthogonal(n, &mut rng);
        let d = graded(n, 1e13, &mut rng);
        let exact = sorted_desc(d.clone());
        // rows graded (D1 Q) and columns graded (Q D2): singular values |d| to O(n eps)
        for (rows_graded, a) in [(true, (0..n * n).map(|e| d[e / n] * q[e]).collect::<Vec<_>>()), (false, (0..n * n).map(|e| q[e] * d[e % n]).collect())] {
            let (s0, _, plain) = solve(&a, n, n, false);
            let (s1, v1, pre) = solve(&a, n, n, true);
            assert!(!plain.preconditioned);
            // Q D2: the pivoted QR leaves X = R1^T orthogonal already, no V0 (one sweep)
            assert_eq!(pre.preconditioned, rows_graded, "n={n}");
            assert!(pre.sweeps <= plain.sweeps, "n={n}: {} sweeps preconditioned, {} plain", pre.sweeps, plain.sweeps);
            assert!(pre.sweeps <= 3, "n={n}: {} sweeps preconditioned", pre.sweeps);
            let bound = 4.0 * n as f64 * EPS;
            for (what, s) in [("plain", &s0), ("preconditioned", &s1)] {
                let err = max_rel(s, &exact);
                assert!(err < bound, "n={n} {what}: relative error {err:e} > {bound:e}");
            }
            assert!(orthonormality(&v1, n) < 4.0 * n as f64 * EPS);
        }
        // D1 C D2 with a random C (kappa(C) moderate): the two paths within c n eps kappa(C)
        let c: Vec<f64> = (0..n * n).map(|_| rng.next()).collect();
        let d2 = graded(n, 1e10, &mut rng);
        let a: Vec<f64> = (0..n * n).map(|e| d[e / n] * c[e] * d2[e % n]).collect();
        let (s0, _, _) = solve(&a, n, n, false);
        let (s1, _, _) = solve(&a, n, n, true);
        let bound = 4.0 * n as f64 * EPS * kappa(&c, n, n);
        let diff = max_rel(&s1, &s0);
        assert!(diff < bound, "n={n}: D1 C D2 paths differ by {diff:e} > {bound:e}");
    }
}

#[test]
fn gear_factors_need_at_most_three_sweeps() {
    for (p, mistuned) in [(3, false), (4, false), (4, true), (12, false), (12, true)] {
        let (f, rows, n) = gear_factor(p, mistuned);
        let (s0, _, plain) = solve(&f, rows, n, false);
        let (s1, v1, pre) = solve(&f, rows, n, true);
        assert!(pre.preconditioned, "p={p}");
        assert!(pre.sweeps <= 3, "p={p} mistuned={mistuned}: {} sweeps (plain {})", pre.sweeps, plain.sweeps);
        assert!(plain.sweeps > pre.sweeps, "p={p}: plain {} sweeps, preconditioned {}", plain.sweeps, pre.sweeps);
        // the gear's factor is well conditioned once graded out (kappa(G) ~ 10): every
        // value agrees to a few n eps (lambda = sigma^2 spans 1e5 here)
        let diff = max_rel(&s1, &s0);
        assert!(diff < 4.0 * n as f64 * EPS, "p={p} mistuned={mistuned}: {diff:e}");
        assert!(orthonormality(&v1, n) < 4.0 * n as f64 * EPS);
        // ||F v_j|| = sigma_j: the vectors belong to the values
        for j in 0..n {
            let fv = (0..rows).map(|i| dot(&f[i * n..(i + 1) * n], &v1[j * n..(j + 1) * n]).powi(2)).sum::<f64>().sqrt();
            assert!((fv - s1[j]).abs() <= 1e-13 * s1[0], "p={p}: ||F v_{j}|| = {fv:e}, sigma = {:e}", s1[j]);
        }
    }
}

#[test]
fn values_and_vectors_bitwise_when_preconditioned() {
    for (p, mistuned) in [(4, true), (12, false), (12, true)] {
        let (f, rows, n) = gear_factor(p, mistuned);
        let (s, _, info) = solve(&f, rows, n, true);
        let mut ws = JacobiSvd::new(n);
        let mut s2 = vec![0.0; n];
        let info2 = ws.values(&f, rows, &mut s2).unwrap();
        assert!(info.preconditioned && info2.preconditioned);
        assert_eq!(info, info2);
        assert_eq!(s, s2, "p={p}");
        // reused workspace, after a solve of another size (the fast solver is rebuilt)
        ws.values(&f[..20 * n], 20, &mut s2).unwrap();
        ws.values(&f, rows, &mut s2).unwrap();
        assert_eq!(s, s2, "p={p}: reused workspace");
    }
}

#[test]
fn plain_fallback_above_the_fast_limit_and_when_forced() {
    // k > FAST_MAX_N: V0 = I, still relatively accurate on a graded matrix
    let mut rng = Lcg(33);
    let n = FAST_MAX_N + 8;
    let q = orthogonal(n, &mut rng);
    let d = graded(n, 1e12, &mut rng);
    let a: Vec<f64> = (0..n * n).map(|e| d[e / n] * q[e]).collect();
    let (s, v, info) = solve(&a, n, n, true);
    assert!(!info.preconditioned);
    assert!(max_rel(&s, &sorted_desc(d)) < 4.0 * n as f64 * EPS);
    assert!(orthonormality(&v, n) < 4.0 * n as f64 * EPS);
    // forced off: the plain path on a gear factor, values and vectors paths alike
    let (f, rows, n) = gear_factor(4, true);
    let mut ws = JacobiSvd::new(n);
    ws.set_preconditioning(false);
    let (mut s0, mut s1, mut v) = (vec![0.0; n], vec![0.0; n], vec![0.0; n * n]);
    let i0 = ws.values(&f, rows, &mut s0).unwrap();
    let i1 = ws.with_vectors(&f, rows, &mut s1, &mut v).unwrap();
    assert!(!i0.preconditioned && !i1.preconditioned);
    assert_eq!(s0, s1);
    let (s_pre, _, _) = solve(&f, rows, n, true);
    assert!(max_rel(&s_pre, &s0) < 4.0 * n as f64 * EPS);
}

/// Sweeps and the two paths' difference on the gear factors (`--ignored --nocapture`).
#[test]
#[ignore]
fn report_sweeps() {
    for (p, mistuned) in [(3, false), (4, false), (4, true), (12, false), (12, true)] {
        let (f, rows, n) = gear_factor(p, mistuned);
        let (s0, _, plain) = solve(&f, rows, n, false);
        let (s1, _, pre) = solve(&f, rows, n, true);
        println!("p={p} mistuned={mistuned}: {rows}x{n}, sweeps plain {} preconditioned {}, max rel diff {:e}, sigma range {:e}", plain.sweeps, pre.sweeps, max_rel(&s1, &s0), s0[n - 1] / s0[0]);
    }
}

/// Sweeps of the two paths on graded matrices (`--ignored --nocapture`).
#[test]
#[ignore]
fn report_graded_sweeps() {
    let mut rng = Lcg(5);
    for n in [24, 42, 90] {
        for spread in [1e1, 1e3, 1e6, 1e9, 1e13] {
            let q = orthogonal(n, &mut rng);
            let c: Vec<f64> = (0..n * n).map(|_| rng.next()).collect();
            let d = graded(n, spread, &mut rng);
            let d2 = graded(n, spread, &mut rng);
            let cases: [(&str, Vec<f64>); 4] = [
                ("D1 Q", (0..n * n).map(|e| d[e / n] * q[e]).collect()),
                ("Q D2", (0..n * n).map(|e| q[e] * d[e % n]).collect()),
                ("D1 C", (0..n * n).map(|e| d[e / n] * c[e]).collect()),
                ("D1 C D2", (0..n * n).map(|e| d[e / n] * c[e] * d2[e % n]).collect()),
            ];
            for (what, a) in cases {
                let (s0, _, plain) = solve(&a, n, n, false);
                let (s1, _, pre) = solve(&a, n, n, true);
                println!("n={n} spread={spread:e} {what}: sweeps plain {} pre {} diff {:e}", plain.sweeps, pre.sweeps, max_rel(&s1, &s0));
            }
        }
    }
}

/// CPU time per solve of the gear factors, plain and preconditioned, values and vectors
/// (`--ignored --nocapture`; thread CPU time from /proc, so other load matters little).
#[test]
#[ignore]
fn report_cpu_time() {
    fn cpu_ticks() -> u64 {
        let s = std::fs::read_to_string("/proc/thread-self/stat").unwrap_or_default();
        let f: Vec<&str> = s.rsplit(')').next().unwrap_or("").split_whitespace().collect();
        f.get(11).and_then(|u| u.parse().ok()).unwrap_or(0) + f.get(12).and_then(|u| u.parse().ok()).unwrap_or(0)
    }
    for (p, mistuned) in [(4, true), (12, true)] {
        let (f, rows, n) = gear_factor(p, mistuned);
        for pre in [false, true] {
            for vectors in [false, true] {
                let mut ws = JacobiSvd::new(n);
                ws.set_preconditioning(pre);
                let (mut s, mut v) = (vec![0.0; n], vec![0.0; n * n]);
                let reps = if p == 4 { 2000 } else { 300 };
                let t0 = cpu_ticks();
                for _ in 0..reps {
                    if vectors {
                        ws.with_vectors(&f, rows, &mut s, &mut v).unwrap();
                    } else {
                        ws.values(&f, rows, &mut s).unwrap();
                    }
                }
                let us = (cpu_ticks() - t0) as f64 * 1e4 / reps as f64;
                println!("p={p} preconditioned={pre} vectors={vectors}: {us:.0} us CPU per SVD");
            }
        }
    }
}

/// CPU time per solve of small graded matrices of the structured solver's shapes, plain
/// and preconditioned (`--ignored --nocapture`).
#[test]
#[ignore]
fn report_cpu_time_small() {
    fn cpu_ticks() -> u64 {
        let s = std::fs::read_to_string("/proc/thread-self/stat").unwrap_or_default();
        let f: Vec<&str> = s.rsplit(')').next().unwrap_or("").split_whitespace().collect();
        f.get(11).and_then(|u| u.parse().ok()).unwrap_or(0) + f.get(12).and_then(|u| u.parse().ok()).unwrap_or(0)
    }
    let mut rng = Lcg(77);
    for (m, n) in [(14, 6), (24, 12), (40, 16), (66, 24), (76, 36)] {
        let c: Vec<f64> = (0..m * n).map(|_| rng.next()).collect();
        let d1 = graded(m, 1e3, &mut rng);
        let d2 = graded(n, 1e2, &mut rng);
        let a: Vec<f64> = (0..m * n).map(|e| d1[e / n] * c[e] * d2[e % n]).collect();
        for pre in [false, true] {
            let mut ws = JacobiSvd::new(n);
            ws.set_preconditioning(pre);
            let mut s = vec![0.0; n];
            let reps = 200_000 / n;
            let mut info = None;
            let t0 = cpu_ticks();
            for _ in 0..reps {
                info = Some(ws.values(&a, m, &mut s).unwrap());
            }
            let us = (cpu_ticks() - t0) as f64 * 1e4 / reps as f64;
            println!("{m}x{n} preconditioned={pre}: {us:.1} us CPU per SVD, {:?}", info.unwrap());
        }
    }
}

/// Wall time of the SVD's steps on the mistuned gear factors (`--ignored --nocapture`).
#[test]
#[ignore]
fn report_steps() {
    for (p, reps) in [(4, 2000), (12, 300)] {
        let (f, rows, n) = gear_factor(p, true);
        let t = crate::linalg::jacobi::tests::probe_steps(&f, rows, n, reps);
        println!("p={p} {rows}x{n}: sort {:.1} qr {:.1} x {:.1} pre {:.1} (eig {:.1}) sweeps {:.1} us ({} sweeps; best of {reps})", t[0], t[1], t[2], t[3], t[5], t[4], t[6]);
    }
}

/// The sweeps as they were before [`SweepMarks`] and the four-at-a-time dot products:
/// every pair tested with a fresh dot product, one at a time.
fn sweeps_reference(x: &mut [f64], n: usize, k: usize, sq: &mut [f64]) -> usize {
    let tol = (n as f64).sqrt() * EPS;
    for sweep in 1..=super::MAX_SWEEPS {
        for j in 0..k {
            sq[j] = dot(&x[j * n..(j + 1) * n], &x[j * n..(j + 1) * n]);
        }
        let mut rotated = false;
        for p in 0..k.saturating_sub(1) {
            let mut big = p;
            for q in p + 1..k {
                if sq[q] > sq[big] {
                    big = q;
                }
            }
            if big != p {
                super::swap_cols(x, n, p, big);
                sq.swap(p, big);
            }
            if sq[p] == 0.0 {
                break;
            }
            for q in p + 1..k {
                if sq[q] == 0.0 {
                    continue;
                }
                let (lo, hi) = x.split_at_mut(q * n);
                let (xp, xq) = (&mut lo[p * n..(p + 1) * n], &mut hi[..n]);
                let g = dot(xp, xq);
                let (alpha, beta) = (sq[p], sq[q]);
                if g.abs() <= tol * (alpha.sqrt() * beta.sqrt()) {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * g);
                let t = if zeta.abs() > 1e150 { 0.5 / zeta } else { zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt()) };
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                if c == 1.0 {
                    super::rotate_small(xp, xq, s);
                } else {
                    super::rotate(xp, xq, c, s);
                }
                let (new_p, new_q) = (alpha - t * g, beta + t * g);
                sq[p] = if new_p < 0.5 * alpha { dot(xp, xp) } else { new_p };
                sq[q] = if new_q < 0.5 * beta { dot(xq, xq) } else { new_q };
            }
        }
        if !rotated {
            return sweep;
        }
    }
    panic!("reference sweeps did not converge");
}

#[test]
fn sweeps_skip_only_pairs_that_would_pass_again() {
    // the same rotations, sweeps and bits as testing every pair afresh, on X = R^T V0
    // of gear factors and on graded matrices (preconditioned and not)
    let mut rng = Lcg(21);
    let mut cases: Vec<(Vec<f64>, usize, usize)> = [(4, true), (12, true), (12, false)].iter().map(|&(p, m)| gear_factor(p, m)).collect();
    for (n, spread) in [(24, 1e6), (42, 1e12), (17, 1e3)] {
        let q = orthogonal(n, &mut rng);
        let d = graded(n, spread, &mut rng);
        cases.push(((0..n * n).map(|e| d[e / n] * q[e] * (1.0 + 0.3 * rng.next())).collect(), n, n));
    }
    for (a, m, n) in &cases {
        for pre in [true, false] {
            let mut ws = JacobiSvd::new(*n);
            ws.set_preconditioning(pre);
            let (x, k) = ws.preconditioned_columns(a, *m);
            let (mut x1, mut x2, mut sq) = (x.clone(), x, vec![0.0; k]);
            let mut marks = super::SweepMarks::new();
            let s1 = super::sweeps(&mut x1, *n, k, &mut sq, &mut marks, None).unwrap();
            let s2 = sweeps_reference(&mut x2, *n, k, &mut sq);
            assert_eq!(s1, s2, "{m}x{n} pre={pre}: sweeps");
            assert!(x1.iter().zip(&x2).all(|(a, b)| a.to_bits() == b.to_bits()), "{m}x{n} pre={pre}: columns differ");
        }
    }
}

/// Wall time of the sweeps alone against the reference sweeps, interleaved, on the
/// mistuned gear factors (`--ignored --nocapture`).
#[test]
#[ignore]
fn report_sweeps_against_reference() {
    #[target_feature(enable = "avx2")]
    unsafe fn both(x: &[f64], n: usize, k: usize, reps: usize) -> (f64, f64) {
        let (mut t_new, mut t_ref) = (f64::INFINITY, f64::INFINITY);
        let (mut sq, mut marks, mut y) = (vec![0.0; k], super::SweepMarks::new(), x.to_vec());
        for _ in 0..reps {
            y.copy_from_slice(x);
            let t0 = std::time::Instant::now();
            std::hint::black_box(super::sweeps(&mut y, n, k, &mut sq, &mut marks, None).unwrap());
            t_new = t_new.min(t0.elapsed().as_secs_f64() * 1e6);
            y.copy_from_slice(x);
            let t0 = std::time::Instant::now();
            std::hint::black_box(sweeps_reference(&mut y, n, k, &mut sq));
            t_ref = t_ref.min(t0.elapsed().as_secs_f64() * 1e6);
        }
        (t_new, t_ref)
    }
    for (p, reps) in [(4, 2000), (12, 300)] {
        let (f, rows, n) = gear_factor(p, true);
        let (x, k) = JacobiSvd::new(n).preconditioned_columns(&f, rows);
        // SAFETY: probes run on x86_64 machines with AVX2 only
        let (a, b) = unsafe { both(&x, n, k, reps) };
        println!("p={p}: sweeps {a:.1} us, reference {b:.1} us");
    }
}

/// Probe: V0 by QL/QR with vectors against values + inverse iteration + back-transform.
#[test]
#[ignore]
fn probe_v0_stein() {
    use crate::linalg::symmetric::SymEigen;
    use std::time::Instant;
    for (p, reps) in [(4, 2000), (12, 300)] {
        let (f, rows, n) = gear_factor(p, true);
        let mut ws = JacobiSvd::new(n);
        ws.set_preconditioning(false);
        let (x, k) = ws.preconditioned_columns(&f, rows);
        let mut g = vec![0.0; k * k];
        for j in 0..k {
            for i in j..k {
                g[j * k + i] = dot(&x[i * n..(i + 1) * n], &x[j * n..(j + 1) * n]);
            }
        }
        let mut e1 = SymEigen::with_divide_and_conquer(k);
        let mut e2 = SymEigen::new(k, false);
        let (mut vals, mut v1, mut v2) = (vec![0.0; k], vec![0.0; k * k], vec![0.0; k * k]);
        let (mut t1, mut t2) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..reps {
            let t0 = Instant::now();
            e1.solve(&g, &mut vals, Some(&mut v1)).unwrap();
            let ta = Instant::now();
            e2.solve(&g, &mut vals, None).unwrap();
            e2.lowest(k, &mut v2).unwrap();
            let tb = Instant::now();
            t1 = t1.min((ta - t0).as_secs_f64() * 1e6);
            t2 = t2.min((tb - ta).as_secs_f64() * 1e6);
        }
        println!("p={p} k={k}: ql {t1:.1} us, stein {t2:.1} us, orth ql {:e} stein {:e}, redone {}, range {:e}", orthonormality(&v1, k), orthonormality(&v2, k), e2.redone(), vals[0] / vals[k - 1]);
    }
}

/// `|x_p . x_q| <= sqrt(rows) eps ||x_p|| ||x_q||` for every pair of non-zero columns,
/// with fresh dot products: the sweeps' stopping test.
fn worst_pair(x: &[f64], n: usize, k: usize) -> f64 {
    let tol = (n as f64).sqrt() * EPS;
    let norm: Vec<f64> = (0..k).map(|j| dot(&x[j * n..(j + 1) * n], &x[j * n..(j + 1) * n]).sqrt()).collect();
    let mut worst = 0.0f64;
    for p in 0..k {
        for q in p + 1..k {
            if norm[p] > 0.0 && norm[q] > 0.0 {
                worst = worst.max(dot(&x[p * n..(p + 1) * n], &x[q * n..(q + 1) * n]).abs() / (tol * norm[p] * norm[q]));
            }
        }
    }
    worst
}

#[test]
fn gram_and_transpose_are_the_sequential_sums() {
    // every entry of the Gram (from each panel's diagonal down) the sequential sum over
    // the rows, bit for bit; tails of every length below eight rows
    let mut rng = Lcg(3);
    for (n, k) in [(90, 90), (17, 9), (8, 8), (5, 3), (33, 21), (1, 2)] {
        let x: Vec<f64> = (0..n * k).map(|_| rng.next() * 10f64.powi((rng.next() * 6.0) as i32)).collect();
        let mut xt = Vec::new();
        let mut g = vec![f64::NAN; k * k];
        super::gram(&x, n, k, &mut g, &mut xt, false);
        for i in 0..k {
            for l in 0..n {
                // X^T packed in blocks of eight of its rows
                assert_eq!(xt[8 * n * (i / 8) + 8 * l + i % 8].to_bits(), x[i * n + l].to_bits());
            }
        }
        for j in 0..k {
            for i in j / 4 * 4..k {
                let mut want = 0.0;
                for l in 0..n {
                    want += x[i * n + l] * x[j * n + l];
                }
                assert_eq!(g[j * k + i].to_bits(), want.to_bits(), "{n}x{k}: entry ({i}, {j})");
            }
        }
        // a lower-trapezoidal X (signed entries, so that the skipped products include
        // -0.0): the sums from each block's first row have the bits of the full sums
        let xl: Vec<f64> = (0..n * k).map(|e| if e % n < e / n { 0.0 } else { x[e] * if e % 3 == 0 { -1.0 } else { 1.0 } }).collect();
        let mut gl = vec![f64::NAN; k * k];
        super::gram(&xl, n, k, &mut g, &mut xt, false);
        super::gram(&xl, n, k, &mut gl, &mut xt, true);
        for j in 0..k {
            for i in j / 4 * 4..k {
                assert_eq!(gl[j * k + i].to_bits(), g[j * k + i].to_bits(), "{n}x{k} trapezoidal: entry ({i}, {j})");
            }
        }
    }
}

#[test]
fn guided_sweep_leaves_the_sweeps_little_to_do() {
    // on X V0 of the gear factors the guided sweep rotates the pairs the first fresh
    // sweep would (tiny angles); the seeded sweeps then end with every pair passing the
    // fresh test, at most three sweeps, and the singular values of the unseeded sweeps
    // (and of the plain path) to the bound
    for (p, mistuned) in [(4, true), (12, true), (12, false)] {
        let (f, rows, n) = gear_factor(p, mistuned);
        let mut ws = JacobiSvd::new(n);
        let (x, k) = ws.preconditioned_columns(&f, rows);
        let gram = ws.preconditioner().gram(k).expect("preconditioned").to_vec();
        let (mut x1, mut x2, mut sq) = (x.clone(), x, vec![0.0; k]);
        let mut marks = super::SweepMarks::new();
        let seeded = super::sweeps(&mut x1, n, k, &mut sq, &mut marks, Some(&gram)).unwrap();
        let plain = super::sweeps(&mut x2, n, k, &mut sq, &mut marks, None).unwrap();
        assert!(seeded <= 3 && seeded <= plain, "p={p}: {seeded} seeded sweeps, {plain} unseeded");
        let (w1, w2) = (worst_pair(&x1, n, k), worst_pair(&x2, n, k));
        println!("p={p} mistuned={mistuned}: worst pair seeded {w1:.3} unseeded {w2:.3}");
        assert!(w1 <= 2.0, "p={p} mistuned={mistuned}: a pair fails the stopping test: {w1}");
        let sv = |x: &[f64]| sorted_desc((0..k).map(|j| dot(&x[j * n..(j + 1) * n], &x[j * n..(j + 1) * n]).sqrt()).collect());
        let diff = max_rel(&sv(&x1), &sv(&x2));
        assert!(diff < 4.0 * n as f64 * EPS, "p={p}: seeded and unseeded differ by {diff:e}");
        // against the plain path (V0 = I); the columns are of the matrix scaled by a
        // power of two, which the ratio of the largest values gives exactly
        let (s0, _, _) = solve(&f, rows, n, false);
        let s1 = sv(&x1);
        let scale = (s0[0] / s1[0]).log2().round().exp2();
        let diff = max_rel(&s1.iter().map(|s| s * scale).collect::<Vec<_>>(), &s0);
        assert!(diff < 4.0 * n as f64 * EPS, "p={p}: guided path and plain path differ by {diff:e}");
    }
}

#[test]
fn guided_sweep_only_tiny_rotations_and_zero_columns() {
    // a graded matrix with exact zero columns (spread 1e13): the preconditioned path
    // stays accurate and the zero columns give singular values 0 (the guided sweep and
    // the seed skip them)
    let mut rng = Lcg(8);
    let n = 30;
    let q = orthogonal(n, &mut rng);
    let d = graded(n, 1e13, &mut rng);
    let mut a: Vec<f64> = (0..n * n).map(|e| d[e / n] * q[e]).collect();
    for r in 0..n {
        a[r * n + 4] = 0.0;
        a[r * n + 17] = 0.0;
    }
    let (s0, _, _) = solve(&a, n, n, false);
    let (s1, v1, info) = solve(&a, n, n, true);
    assert!(info.preconditioned);
    assert_eq!((s1[n - 2], s1[n - 1]), (0.0, 0.0));
    assert!(max_rel(&s1[..n - 2], &s0[..n - 2]) < 4.0 * n as f64 * EPS);
    assert!(orthonormality(&v1, n) < 4.0 * n as f64 * EPS);
    // the bound itself: x0, x1 at 45 degrees from orthogonal (tan 1e-6 off, equal
    // norms: a large rotation), x0, x2 a tiny one; only the tiny one is applied
    let (n, k) = (6, 3);
    let mut x = vec![0.0; n * k];
    x[0] = 1.0;
    x[n] = 1e-6;
    x[n + 1] = 1.0;
    x[2 * n] = 1e-10;
    x[2 * n + 2] = 3.0;
    let before = x.clone();
    let mut pre = super::Preconditioner::new();
    assert_eq!(pre.guided_sweep(&mut x, n, k), 1);
    assert_eq!(&x[n..2 * n], &before[n..2 * n], "the large rotation was applied");
    assert!(dot(&x[..n], &x[2 * n..]).abs() <= (n as f64).sqrt() * EPS * 3.0, "x0 . x2 = {:e}", dot(&x[..n], &x[2 * n..]));
    assert_eq!(pre.gram(k).map(|g| g.len()), Some(k * k));
    // a NaN anywhere is an error before any of this
    a[7] = f64::NAN;
    assert!(JacobiSvd::new(n).values(&a, n, &mut vec![0.0; n]).is_err());
}

/// Probe: the preconditioner's steps one by one on the mistuned gear factors.
#[test]
#[ignore]
fn probe_preconditioner_steps() {
    // SAFETY: probes run on x86_64 machines with AVX2 only
    unsafe { preconditioner_steps() }
}

/// The probe's body, compiled for AVX2 as the solver's own code is.
#[target_feature(enable = "avx2")]
unsafe fn preconditioner_steps() {
    use crate::linalg::jacobi_gemm::{pack_rows, panel_packed, Inner};
    use crate::linalg::symmetric::SymEigen;
    use std::time::Instant;
    for (p, reps) in [(4, 2000), (12, 400)] {
        let (f, rows, n) = gear_factor(p, true);
        let mut ws = JacobiSvd::new(n);
        ws.set_preconditioning(false);
        let (x0, k) = ws.preconditioned_columns(&f, rows);
        let mut pre = super::Preconditioner::new();
        let mut eig = SymEigen::with_divide_and_conquer(k);
        let mut ql = SymEigen::new(k, true);
        let (mut g, mut xt, mut xp) = (vec![0.0; k * k], Vec::new(), Vec::new());
        let (mut vals, mut vecs) = (vec![0.0; k], vec![0.0; k * k]);
        let mut t = [f64::INFINITY; 7];
        let mut x = x0.clone();
        let mut xs = vec![0.0; n * k];
        let mut bqv = vec![0.0; 4 * k];
        for _ in 0..reps {
            x.copy_from_slice(&x0);
            let t0 = Instant::now();
            super::gram(&x, n, k, &mut g, &mut xt, true);
            let t1 = Instant::now();
            eig.solve(&g, &mut vals, Some(&mut vecs)).unwrap();
            xs.copy_from_slice(&x);
            let t2 = Instant::now();
            pack_rows(&xs, n, false, 0, n, k, &mut xp);
            for j0 in (0..k).step_by(4) {
                let nc = (k - j0).min(4);
                for l in 0..k {
                    for c in 0..4 {
                        bqv[4 * l + c] = if c < nc { vecs[(k - 1 - (j0 + c)) * k + l] } else { 0.0 };
                    }
                }
                panel_packed(&mut x[j0 * n..n * k], n, nc, 0, n, &xp, 0, k, &bqv, 4, Inner::Lower(0, k), true);
            }
            let t3 = Instant::now();
            super::gram(&x, n, k, &mut g, &mut xt, false);
            let t4 = Instant::now();
            x.copy_from_slice(&xs);
            let t5 = Instant::now();
            pre.apply(&mut x, n, k);
            let t6 = Instant::now();
            super::gram(&x0, n, k, &mut g, &mut xt, true);
            let t7 = Instant::now();
            ql.solve(&g, &mut vals, Some(&mut vecs)).unwrap();
            let t8 = Instant::now();
            for (b, d) in t.iter_mut().zip([t1 - t0, t2 - t1, t3 - t2, t4 - t3, t6 - t5, t8 - t7, t5 - t4]) {
                *b = b.min(d.as_secs_f64() * 1e6);
            }
        }
        println!("p={p} {n}x{k}: gram {:.1} eig(dc) {:.1} xv0 {:.1} gram_full {:.1} | apply total {:.1} | eig(ql) {:.1}", t[0], t[1], t[2], t[3], t[4], t[5]);
    }
}

/// The guided sweep's rotations four at a time are [`super::rotation`] one at a time,
/// bit for bit (equal norms of either sign of zeta, huge zeta, tiny and large angles).
#[test]
fn rotations_four_at_a_time_are_the_scalar_ones() {
    let mut rng = Lcg(5);
    let mut cases: Vec<(f64, f64, f64)> = vec![(1.0, 1.0, 1e-9), (1.0, 1.0, -1e-9), (1.0, 1e-300, 1e-170), (2.0, 1.0, -1e-200), (1e10, 1.0, 3.0)];
    for _ in 0..203 {
        let (a, b) = (rng.next().abs() * 10f64.powi((rng.next() * 10.0) as i32), rng.next().abs() * 10f64.powi((rng.next() * 10.0) as i32));
        cases.push((a, b, rng.next() * (a * b).sqrt() * 10f64.powi((rng.next() * 12.0) as i32 - 12)));
    }
    for four in cases.chunks_exact(4) {
        let got = super::rotations4(std::array::from_fn(|e| four[e].0), std::array::from_fn(|e| four[e].1), std::array::from_fn(|e| four[e].2));
        for (e, &(a, b, g)) in four.iter().enumerate() {
            let want = super::rotation(a, b, g);
            assert_eq!([got[e].0.to_bits(), got[e].1.to_bits(), got[e].2.to_bits()], [want.0.to_bits(), want.1.to_bits(), want.2.to_bits()], "{a} {b} {g}");
        }
    }
}
