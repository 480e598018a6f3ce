//! [`DivideConquer`] (`dstedc`) on hard tridiagonals (equal eigenvalues, Wilkinson's
//! and glued Wilkinson matrices, clusters at 1e-14, zero and graded off-diagonals,
//! every size around the leaf size), the secular root finder's guarantees, and
//! [`SymEigen`]'s vectors path above [`DC_MIN_N`] (the contract, the QL/QR fallback).

use super::Lcg;
use crate::linalg::lapack2::EPS;
use crate::linalg::sterf::sterf;
use crate::linalg::symmetric::{SymEigen, DC_MIN_N};
use crate::linalg::tridiag_dc::{secular_root, DivideConquer, SMLSIZ};

/// max |T v_j - lambda_j v_j| and max |V^T V - I| (entrywise), in units of n eps ||T||
/// (largest |entry|) and n eps; and max |lambda_j - sterf's|, in units of eps max |lambda|.
fn check(d: &[f64], e: &[f64], vals: &[f64], z: &[f64]) -> (f64, f64, f64) {
    let n = d.len();
    let norm = d.iter().chain(&e[..n.saturating_sub(1)]).fold(0.0f64, |a, &x| a.max(x.abs())).max(f64::MIN_POSITIVE);
    let mut res = 0.0f64;
    for j in 0..n {
        let v = &z[j * n..(j + 1) * n];
        for i in 0..n {
            let mut t = d[i] * v[i] - vals[j] * v[i];
            if i > 0 {
                t += e[i - 1] * v[i - 1];
            }
            if i + 1 < n {
                t += e[i] * v[i + 1];
            }
            res = res.max(t.abs());
        }
    }
    let mut orth = 0.0f64;
    for p in 0..n {
        for q in p..n {
            let s: f64 = (0..n).map(|i| z[p * n + i] * z[q * n + i]).sum();
            orth = orth.max((s - if p == q { 1.0 } else { 0.0 }).abs());
        }
    }
    let (mut sd, mut se) = (d.to_vec(), e.to_vec());
    sd.resize(n, 0.0);
    se.resize(n, 0.0);
    sterf(n, &mut sd, &mut se).unwrap();
    sd.sort_by(f64::total_cmp);
    let agree = vals.iter().zip(&sd).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    let top = sd.iter().fold(0.0f64, |a, x| a.max(x.abs())).max(f64::MIN_POSITIVE);
    let ne = n as f64 * EPS;
    (res / (ne * norm), orth / ne, agree / (EPS * top))
}

/// Solves (d, e) by divide and conquer and checks the contract: ascending, residual and
/// orthogonality within 4 n eps, eigenvalues within 2 n eps max |lambda| of `dsterf`'s
/// (measured: up to 0.35 n; a leaf alone, i.e. the QL/QR itself, is at that level too).
fn solve_and_check(name: &str, d: &[f64], e: &[f64]) {
    let n = d.len();
    let mut dc = DivideConquer::new(n);
    let (mut vals, mut ee) = (d.to_vec(), e.to_vec());
    ee.resize(n.max(1), 0.0);
    dc.solve::<false>(&mut vals, &mut ee).unwrap_or_else(|_| panic!("{name}: not converged"));
    assert!(vals.windows(2).all(|w| w[0] <= w[1]), "{name}: not ascending");
    assert!(vals.iter().chain(dc.z()).all(|x| x.is_finite()), "{name}: not finite");
    let (res, orth, agree) = check(d, e, &vals, dc.z());
    assert!(res <= 4.0 && orth <= 4.0 && agree <= (2.0 * n as f64).max(8.0), "{name} (n={n}): residual {res:.2}, orthogonality {orth:.2} (n eps), eigenvalues {agree:.2} eps ||T|| from dsterf's");
}

fn wilkinson(m: usize) -> (Vec<f64>, Vec<f64>) {
    let n = 2 * m + 1;
    ((0..n).map(|i| (i as f64 - m as f64).abs()).collect(), vec![1.0; n - 1])
}

#[test]
fn sizes_around_the_leaf_and_random() {
    let mut r = Lcg(11);
    for n in [1, 2, 3, SMLSIZ - 1, SMLSIZ, SMLSIZ + 1, 2 * SMLSIZ, 2 * SMLSIZ + 1, 42, 90, 129, 192] {
        let d: Vec<f64> = (0..n).map(|_| r.next() - 0.5).collect();
        let e: Vec<f64> = (0..n.saturating_sub(1)).map(|_| r.next() - 0.5).collect();
        solve_and_check(&format!("random {n}"), &d, &e);
        // tridiag(-1, 2, -1): lambda_k = 2 - 2 cos(k pi / (n + 1))
        let (d, e) = (vec![2.0; n], vec![-1.0; n.saturating_sub(1)]);
        solve_and_check(&format!("toeplitz {n}"), &d, &e);
        let mut vals = d.clone();
        let mut ee = vec![-1.0; n];
        DivideConquer::new(n).solve::<false>(&mut vals, &mut ee).unwrap();
        for (k, x) in vals.iter().enumerate() {
            let want = 2.0 - 2.0 * ((k + 1) as f64 * std::f64::consts::PI / (n + 1) as f64).cos();
            assert!((x - want).abs() <= 8.0 * EPS * 4.0, "toeplitz {n}: {k}: {x} vs {want}");
        }
    }
}

#[test]
fn equal_eigenvalues_and_zero_couplings() {
    for n in [SMLSIZ + 1, 60, 128] {
        // the identity, and identity blocks of a few values: everything deflates
        solve_and_check("identity", &vec![1.0; n], &vec![0.0; n - 1]);
        let d: Vec<f64> = (0..n).map(|i| (i % 3) as f64).collect();
        solve_and_check("blocks of equal values", &d, &vec![0.0; n - 1]);
        // zero couplings at and around the tears, the rest coupled
        let mut e: Vec<f64> = (0..n - 1).map(|i| 0.3 + (i % 5) as f64 * 0.1).collect();
        for i in [n / 2 - 1, n / 4 - 1, n / 2, 3 * n / 4] {
            e[i] = 0.0;
        }
        solve_and_check("zero couplings", &vec![1.0; n], &e);
        // a constant diagonal coupled by a tiny e: a cluster of width ~1e-300
        solve_and_check("tiny couplings", &vec![1.0; n], &vec![1e-300; n - 1]);
    }
}

#[test]
fn wilkinson_and_glued_wilkinson() {
    // W21+ and larger: pairs of eigenvalues equal to many digits
    for m in [10, 25, 50, 95] {
        let (d, e) = wilkinson(m);
        solve_and_check(&format!("W{}+", 2 * m + 1), &d, &e);
    }
    // glued: copies of W21+ coupled by delta; every eigenvalue nearly as many times as copies
    for (copies, delta) in [(4, 1e-14), (6, 1e-10), (9, 1e-7), (5, 0.0)] {
        let (w, _) = wilkinson(10);
        let d: Vec<f64> = (0..copies).flat_map(|_| w.iter().copied()).collect();
        let e: Vec<f64> = (0..d.len() - 1).map(|i| if i % 21 == 20 { delta } else { 1.0 }).collect();
        solve_and_check(&format!("glued W21+ x{copies}, {delta:e}"), &d, &e);
    }
}

#[test]
fn clustered_and_graded() {
    let mut r = Lcg(4);
    for n in [50, 90, 192] {
        // eigenvalues 1 + k 1e-14 (nearly diagonal: the couplings well below the gaps
        // and well above them)
        let d: Vec<f64> = (0..n).map(|k| 1.0 + k as f64 * 1e-14).collect();
        for c in [1e-16, 1e-14, 1e-12] {
            let e: Vec<f64> = (0..n - 1).map(|_| c * (r.next() + 0.5)).collect();
            solve_and_check(&format!("cluster 1 + k 1e-14, e ~ {c:e}, n={n}"), &d, &e);
        }
        // graded from 1 down to 1e-8 (and upwards), couplings of the geometric mean
        let g: Vec<f64> = (0..n).map(|i| 10f64.powf(-8.0 * i as f64 / (n - 1) as f64)).collect();
        let e: Vec<f64> = (0..n - 1).map(|i| 0.5 * (g[i] * g[i + 1]).sqrt()).collect();
        solve_and_check(&format!("graded down {n}"), &g, &e);
        let (gr, er): (Vec<f64>, Vec<f64>) = (g.iter().rev().copied().collect(), e.iter().rev().copied().collect());
        solve_and_check(&format!("graded up {n}"), &gr, &er);
        // scaled far from 1 (the power-of-two scaling), negative definite
        let dn: Vec<f64> = (0..n).map(|_| -1e120 * (2.0 + r.next())).collect();
        let en: Vec<f64> = (0..n - 1).map(|_| 1e120 * (r.next() - 0.5)).collect();
        solve_and_check(&format!("scaled 1e120 {n}"), &dn, &en);
    }
}

#[test]
fn secular_roots_stay_in_their_intervals() {
    // poles 1e-15 apart beside wide gaps, weights from 1e-8 to 1, rho small and large:
    // each root strictly inside its interval, delta consistent with the root, f ~ 0
    let mut r = Lcg(8);
    for case in 0..60 {
        let k = 2 + case % 13;
        let mut d = vec![0.0; k];
        let mut x = 0.0;
        for v in d.iter_mut() {
            x += if r.next() < 0.3 { 1e-15 * (1.0 + r.next()) } else { r.next() };
            *v = x;
        }
        let mut w: Vec<f64> = (0..k).map(|_| (r.next() + 0.1) * 10f64.powi(-((r.next() * 8.0) as i32))).collect();
        let nw = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        w.iter_mut().for_each(|x| *x /= nw);
        let rho = 10f64.powi((case % 7) as i32 - 3);
        let mut delta = vec![0.0; k];
        for j in 0..k {
            let lam = secular_root(j, &d, &w, rho, &mut delta, 200).expect("converged");
            let upper = if j + 1 < k { d[j + 1] } else { d[k - 1] + rho };
            assert!(lam >= d[j] && lam <= upper, "case {case} root {j}: {lam} outside ({}, {upper})", d[j]);
            // strictly: the nearest differences are not zero (no pole is hit)
            assert!(delta[j] < 0.0 && (j + 1 == k || delta[j + 1] > 0.0), "case {case} root {j}: {delta:?}");
            for i in 0..k {
                assert!((delta[i] - (d[i] - lam)).abs() <= 4.0 * EPS * (d[i].abs() + lam.abs()), "case {case}: delta {i}");
            }
            let f: f64 = 1.0 + rho * (0..k).map(|i| w[i] * w[i] / delta[i]).sum::<f64>();
            let scale: f64 = 1.0 + rho * (0..k).map(|i| (w[i] * w[i] / delta[i]).abs()).sum::<f64>();
            assert!(f.abs() <= 64.0 * EPS * scale * k as f64, "case {case} root {j}: f = {f:e} (scale {scale:e})");
        }
    }
}

/// Q diag(lam) Q^T with Q a product of three random reflectors.
fn with_spectrum(lam: &[f64], r: &mut Lcg) -> Vec<f64> {
    let n = lam.len();
    let mut q = vec![0.0; n * n];
    for i in 0..n {
        q[i * (n + 1)] = 1.0;
    }
    for _ in 0..3 {
        let v: Vec<f64> = (0..n).map(|_| r.next() - 0.5).collect();
        let vv: f64 = v.iter().map(|x| x * x).sum();
        for j in 0..n {
            let dv: f64 = (0..n).map(|i| v[i] * q[i + j * n]).sum();
            for i in 0..n {
                q[i + j * n] -= 2.0 * v[i] * dv / vv;
            }
        }
    }
    let mut a = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            a[i + j * n] = (0..n).map(|k| q[i + k * n] * lam[k] * q[j + k * n]).sum();
        }
    }
    a
}

/// ||A V - V L|| / (n eps ||A||) and ||V^T V - I|| / (n eps), entrywise maxima.
fn dense_check(a: &[f64], vals: &[f64], v: &[f64]) -> (f64, f64) {
    let n = vals.len();
    let norm = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let (mut res, mut orth) = (0.0f64, 0.0f64);
    for j in 0..n {
        for i in 0..n {
            let av: f64 = (0..n).map(|k| a[i + k * n] * v[k + j * n]).sum();
            res = res.max((av - vals[j] * v[i + j * n]).abs());
        }
        for q in j..n {
            let s: f64 = (0..n).map(|i| v[i + j * n] * v[i + q * n]).sum();
            orth = orth.max((s - if j == q { 1.0 } else { 0.0 }).abs());
        }
    }
    let ne = n as f64 * EPS;
    (res / (ne * norm), orth / ne)
}

#[test]
fn symmetric_vectors_by_divide_and_conquer() {
    let mut r = Lcg(21);
    for n in [DC_MIN_N - 1, DC_MIN_N, 90, 192] {
        let random: Vec<f64> = (0..n).map(|_| r.next() - 0.5).collect();
        let repeated: Vec<f64> = (0..n).map(|i| (i / 7) as f64).collect();
        let cluster: Vec<f64> = (0..n).map(|k| 1.0 + k as f64 * 1e-14).collect();
        let graded: Vec<f64> = (0..n).map(|k| 10f64.powf(-8.0 * k as f64 / n as f64)).collect();
        for (name, lam) in [("random", random), ("repeated", repeated), ("cluster", cluster), ("graded", graded)] {
            let a = with_spectrum(&lam, &mut r);
            let mut s = SymEigen::with_divide_and_conquer(n);
            let (mut vals, mut v) = (vec![0.0; n], vec![0.0; n * n]);
            s.solve(&a, &mut vals, Some(&mut v)).unwrap();
            assert_eq!(s.dc_fallbacks(), 0);
            assert!(vals.windows(2).all(|w| w[0] <= w[1]), "{name} {n}: not ascending");
            let (res, orth) = dense_check(&a, &vals, &v);
            assert!(res <= 2.0 && orth <= 2.0, "{name} {n}: residual {res:.2}, orthogonality {orth:.2} (n eps)");
            // the eigenvalues agree with the values-only path's (dsterf) to a few eps ||A||
            let mut v0 = vec![0.0; n];
            SymEigen::new(n, false).solve(&a, &mut v0, None).unwrap();
            let top = vals.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for (x, y) in vals.iter().zip(&v0) {
                assert!((x - y).abs() <= 8.0 * (n as f64).sqrt() * EPS * top, "{name} {n}: {x} vs {y}");
            }
        }
    }
}

#[test]
fn a_secular_root_not_found_falls_back_to_qlqr() {
    // with no steps allowed the root finder gives up on every merge: each solve is
    // counted and redone by the QL/QR, with the same contract
    let n = 96;
    let mut r = Lcg(2);
    let lam: Vec<f64> = (0..n).map(|_| r.next()).collect();
    let a = with_spectrum(&lam, &mut r);
    let mut s = SymEigen::with_divide_and_conquer(n);
    s.dc_mut().expect("n = 96 uses divide and conquer").max_iter = 0;
    let (mut vals, mut v) = (vec![0.0; n], vec![0.0; n * n]);
    for round in 1..=2 {
        s.solve(&a, &mut vals, Some(&mut v)).unwrap();
        assert_eq!(s.dc_fallbacks(), round);
        let (res, orth) = dense_check(&a, &vals, &v);
        assert!(res <= 2.0 && orth <= 2.0 && vals.windows(2).all(|w| w[0] <= w[1]), "fallback: {res}, {orth}");
    }
    // a pair where one side falls back: each result is its solo solve's, bit for bit
    let b = with_spectrum(&(0..n).map(|i| i as f64).collect::<Vec<_>>(), &mut r);
    let mut t = SymEigen::with_divide_and_conquer(n);
    let (mut vb, mut qb) = (vec![0.0; n], vec![0.0; n * n]);
    t.solve(&b, &mut vb, Some(&mut qb)).unwrap();
    let (mut pa, mut ra, mut pb, mut rb) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n], vec![0.0; n * n]);
    let res = s.solve_pair(&a, &mut pa, Some(&mut ra), &mut t, &b, &mut pb, Some(&mut rb));
    assert!(res.iter().all(|x| x.is_ok()) && s.dc_fallbacks() == 3 && t.dc_fallbacks() == 0);
    assert!(pa == vals && ra == v && pb == vb && rb == qb);
}

/// Probe: the vectors path by divide and conquer against the QL/QR one (best of reps,
/// interleaved), random spectra, and the tridiagonal solves alone.
#[test]
#[ignore]
fn probe_divide_and_conquer() {
    use std::time::Instant;
    let mut r = Lcg(5);
    for (n, reps) in [(42, 400), (48, 400), (64, 300), (90, 300), (129, 100), (192, 60)] {
        let lam: Vec<f64> = (0..n).map(|_| r.next()).collect();
        let a = with_spectrum(&lam, &mut r);
        let (mut s1, mut s2) = (SymEigen::with_divide_and_conquer(n), SymEigen::with_divide_and_conquer(n));
        s2.without_divide_conquer();
        let (mut vals, mut v) = (vec![0.0; n], vec![0.0; n * n]);
        let d: Vec<f64> = (0..n).map(|_| r.next() - 0.5).collect();
        let e: Vec<f64> = (0..n).map(|_| r.next() - 0.5).collect();
        let mut dc = DivideConquer::new(n);
        let (mut t1, mut t2, mut t3) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for _ in 0..reps {
            let t0 = Instant::now();
            s1.solve(&a, &mut vals, Some(&mut v)).unwrap();
            let ta = Instant::now();
            s2.solve(&a, &mut vals, Some(&mut v)).unwrap();
            let tb = Instant::now();
            let (mut dd, mut ee) = (d.clone(), e.clone());
            dc.solve::<false>(&mut dd, &mut ee).unwrap();
            let tc = Instant::now();
            t1 = t1.min((ta - t0).as_secs_f64() * 1e6);
            t2 = t2.min((tb - ta).as_secs_f64() * 1e6);
            t3 = t3.min((tc - tb).as_secs_f64() * 1e6);
        }
        println!("n={n}: SymEigen vectors D&C {t1:.1} us, QL/QR {t2:.1} us; tridiagonal D&C alone {t3:.1} us");
    }
}

/// Probe: how many steps the secular root finder takes per root (random poles, k = 90).
#[test]
#[ignore]
fn probe_secular_steps() {
    let mut r = Lcg(5);
    let k = 90;
    let mut d: Vec<f64> = (0..k).map(|_| r.next()).collect();
    d.sort_by(f64::total_cmp);
    let mut w: Vec<f64> = (0..k).map(|_| r.next() - 0.5).collect();
    let nw = w.iter().map(|x| x * x).sum::<f64>().sqrt();
    w.iter_mut().for_each(|x| *x /= nw);
    let mut delta = vec![0.0; k];
    let mut hist = vec![0; 12];
    for j in 0..k {
        let mut it = 0;
        for m in 0..200 {
            if secular_root(j, &d, &w, 1.0, &mut delta, m).is_some() { it = m; break; }
        }
        hist[it.min(11)] += 1;
    }
    println!("steps histogram {hist:?}");
}

/// The Gram matrix `X^T X` (k x k, column-major) of the columns `X = R^T` the Jacobi
/// SVD's preconditioner starts from, for the example gear's factor with `p` planets
/// (planet 1's sun mesh 5 % stiffer): the matrix whose eigenvectors are its `V0`.
pub(crate) fn gear_gram(p: usize) -> (Vec<f64>, usize) {
    use crate::linalg::jacobi::JacobiSvd;
    let (f, rows, n) = crate::linalg::jacobi_sweeps::tests::gear_factor(p, true);
    let mut ws = JacobiSvd::new(n);
    ws.set_preconditioning(false);
    let (x, k) = ws.preconditioned_columns(&f, rows);
    let mut g = vec![0.0; k * k];
    for j in 0..k {
        for i in 0..k {
            g[j * k + i] = (0..n).map(|r| x[i * n + r] * x[j * n + r]).sum();
        }
    }
    (g, k)
}

/// Probe: the divide and conquer path's steps (tridiagonalization, D&C of T, Q formed,
/// back-transformation) and the whole solve against the QL/QR, best of reps, on the
/// gear Gram matrices (p = 12: n = 90) and a random spectrum at n = 90.
#[test]
#[ignore]
fn probe_divide_and_conquer_steps() {
    use std::time::Instant;
    let mut r = Lcg(5);
    let (g12, k12) = gear_gram(12);
    let lam: Vec<f64> = (0..90).map(|_| r.next()).collect();
    let rnd = with_spectrum(&lam, &mut r);
    let lam: Vec<f64> = (0..192).map(|_| r.next()).collect();
    let rnd192 = with_spectrum(&lam, &mut r);
    for (name, a, n) in [("gear p=12 gram", g12, k12), ("random spectrum", rnd, 90), ("random spectrum", rnd192, 192)] {
        let mut s = SymEigen::with_divide_and_conquer(n);
        let mut q = SymEigen::with_divide_and_conquer(n);
        q.without_divide_conquer();
        let (mut vals, mut v) = (vec![0.0; n], vec![0.0; n * n]);
        let mut best = [f64::INFINITY; 6];
        let (mut blocked, mut diff) = ([f64::INFINITY; 4], 0.0f64);
        for _ in 0..if n > 100 { 60 } else { 400 } {
            let t = s.split(&a, &mut vals);
            for (b, x) in blocked.iter_mut().zip(&t[4..8]) {
                *b = b.min(*x);
            }
            diff = diff.max(t[8]);
            let t0 = Instant::now();
            s.solve(&a, &mut vals, Some(&mut v)).unwrap();
            let t1 = Instant::now();
            q.solve(&a, &mut vals, Some(&mut v)).unwrap();
            let t2 = Instant::now();
            for (b, x) in best.iter_mut().zip(t[..4].iter().copied().chain([(t1 - t0).as_secs_f64() * 1e6, (t2 - t1).as_secs_f64() * 1e6])) {
                *b = b.min(x);
            }
        }
        println!("{name} n={n}: tridiag {:.1} dc {:.1} form_q {:.1} back {:.1} | solve {:.1} (QL/QR {:.1}) us; fallbacks {}", best[0], best[1], best[2], best[3], best[4], best[5], s.dc_fallbacks());
        println!("  form_q blocked nb = 4, 8, 16, 32: {:.1} {:.1} {:.1} {:.1} us; max |Q - unblocked Q| {diff:.1} eps", blocked[0], blocked[1], blocked[2], blocked[3]);
    }
}
