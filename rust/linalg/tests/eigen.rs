//! The generalized solve K q = lambda M q: analytic cases, random SPD problems on
//! both sides of FAST_MAX_N, the sign rule, rigid modes, bad inputs, workspace reuse,
//! the faer fallback out of range, and the in-place entry point.

use super::Lcg;
use crate::error::SolveError;
use crate::linalg::eigen::{solve_in_place, solve_scaled, EigenWorkspace, SIGN_TOL};

/// Random SPD K = B^T B + n I (column-major) and masses in [0.5, 2.5).
fn random_problem(n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut r = Lcg(seed);
    let b: Vec<f64> = (0..n * n).map(|_| r.next() - 0.5).collect();
    let mut k = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            let dot: f64 = (0..n).map(|l| b[l + i * n] * b[l + j * n]).sum();
            k[i + j * n] = dot + if i == j { n as f64 } else { 0.0 };
        }
    }
    let m = (0..n).map(|_| 0.5 + 2.0 * r.next()).collect();
    (k, m)
}

fn solve(k: &[f64], m: &[f64]) -> Result<(Vec<f64>, Vec<f64>), SolveError> {
    let n = m.len();
    let mut ws = EigenWorkspace::new(n, true);
    let (mut vals, mut vecs) = (vec![0.0; n], vec![0.0; n * n]);
    solve_scaled(k, m, &mut ws, &mut vals, Some(&mut vecs))?;
    Ok((vals, vecs))
}

/// max |Q^T M Q - I| and max_j ||K q_j - lambda_j M q_j|| / max|lambda|.
fn errors(k: &[f64], m: &[f64], vals: &[f64], q: &[f64]) -> (f64, f64) {
    let n = m.len();
    let (mut orth, mut res) = (0.0f64, 0.0f64);
    let lmax = vals.iter().fold(1e-300f64, |a, v| a.max(v.abs()));
    for a in 0..n {
        for b in 0..n {
            let d: f64 = (0..n).map(|i| q[i + a * n] * m[i] * q[i + b * n]).sum();
            orth = orth.max((d - if a == b { 1.0 } else { 0.0 }).abs());
        }
        let r2: f64 = (0..n)
            .map(|i| {
                let kq: f64 = (0..n).map(|l| k[i + l * n] * q[l + a * n]).sum();
                (kq - vals[a] * m[i] * q[i + a * n]).powi(2)
            })
            .sum();
        res = res.max(r2.sqrt() / lmax);
    }
    (orth, res)
}

#[test]
fn diagonal_case() {
    // K = diag(3, 1, 8), M = diag(1, 1, 2): lambda = 1, 3, 4; q = e_i / sqrt(m_i).
    let k = [3.0, 0., 0., 0., 1.0, 0., 0., 0., 8.0];
    let m = [1.0, 1.0, 2.0];
    let (vals, q) = solve(&k, &m).unwrap();
    for (got, want) in vals.iter().zip([1.0, 3.0, 4.0]) {
        assert!((got - want).abs() < 1e-14, "{vals:?}");
    }
    let want_q = [0., 1., 0., 1., 0., 0., 0., 0., 0.5f64.sqrt()];
    for (a, b) in q.iter().zip(want_q) {
        assert!((a - b).abs() < 1e-14, "{q:?}");
    }
}

#[test]
fn two_mass_chain_analytic() {
    // ground -k1- m1 -k2- m2: m1 m2 l^2 - ((k1+k2) m2 + k2 m1) l + k1 k2 = 0.
    let (k1, k2, m1, m2) = (3.0e6, 1.5e6, 2.0, 0.7);
    let k = [k1 + k2, -k2, -k2, k2];
    let (vals, q) = solve(&k, &[m1, m2]).unwrap();
    let (a, b, c) = (m1 * m2, (k1 + k2) * m2 + k2 * m1, k1 * k2);
    let disc = (b * b - 4.0 * a * c).sqrt();
    let want = [(b - disc) / (2.0 * a), (b + disc) / (2.0 * a)];
    for (got, want) in vals.iter().zip(want) {
        assert!(((got - want) / want).abs() < 1e-13, "{got} vs {want}");
    }
    let (orth, res) = errors(&k, &[m1, m2], &vals, &q);
    assert!(orth < 1e-13 && res < 1e-13, "{orth} {res}");
    // First mode in phase, second out of phase; the larger entry is positive.
    assert!(q[0] > 0.0 && q[1] > 0.0 && q[2] * q[3] < 0.0);
}

#[test]
fn random_spd_orthonormal_and_residual() {
    for (n, seed) in [(3, 1), (17, 2), (54, 3), (140, 4), (200, 5)] {
        // n <= FAST_MAX_N: crate::linalg::symmetric; n = 200: faer (above its recursion
        // threshold: divide and conquer).
        let (k, m) = random_problem(n, seed);
        let (vals, q) = solve(&k, &m).unwrap();
        assert!(vals.windows(2).all(|w| w[0] <= w[1]));
        let (orth, res) = errors(&k, &m, &vals, &q);
        assert!(orth < 1e-12 && res < 1e-12, "n={n}: {orth} {res}");
        // Eigenvalues-only path agrees.
        let mut ws = EigenWorkspace::new(n, false);
        let mut v2 = vec![0.0; n];
        solve_scaled(&k, &m, &mut ws, &mut v2, None).unwrap();
        for (a, b) in vals.iter().zip(&v2) {
            assert!((a - b).abs() <= 1e-12 * vals[n - 1]);
        }
        // Sign rule holds.
        for col in q.chunks_exact(n) {
            let big = col.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            let p = col
                .iter()
                .position(|x| x.abs() >= big * (1.0 - SIGN_TOL))
                .unwrap();
            assert!(col[p] > 0.0);
        }
    }
}

#[test]
fn free_free_chain_has_exact_zero() {
    let n = 6;
    let m = [1.0, 2.0, 0.5, 3.0, 1.5, 1.0];
    let mut k = vec![0.0; n * n];
    for e in 0..n - 1 {
        let ks = 1.0e8 * (1.0 + e as f64);
        k[e + e * n] += ks;
        k[e + 1 + (e + 1) * n] += ks;
        k[e + (e + 1) * n] -= ks;
        k[e + 1 + e * n] -= ks;
    }
    let (vals, q) = solve(&k, &m).unwrap();
    assert_eq!(vals[0], 0.0);
    assert!(vals[1] > 1e6);
    // The rigid mode is uniform translation, normalized: 1/sqrt(sum m), positive.
    let want = 1.0 / m.iter().sum::<f64>().sqrt();
    assert!(
        q[..n].iter().all(|x| (x - want).abs() < 1e-10),
        "{:?}",
        &q[..n]
    );
}

#[test]
fn indefinite_is_not_stable() {
    let k = [1.0, 0., 0., 0., -1.0, 0., 0., 0., 2.0];
    match solve(&k, &[1.0, 1.0, 1.0]) {
        Err(SolveError::NotStable {
            index: 0,
            eigenvalue,
        }) => assert_eq!(eigenvalue, -1.0),
        other => panic!("expected NotStable, got {other:?}"),
    }
}

#[test]
fn bad_inputs_rejected() {
    let mut k = [2.0, 0.0, 0.0, 2.0];
    assert!(matches!(
        solve(&k, &[1.0, 0.0]),
        Err(SolveError::InvalidInput(_))
    ));
    assert!(matches!(
        solve(&k, &[1.0, f64::NAN]),
        Err(SolveError::NonFinite { .. })
    ));
    k[1] = f64::NAN;
    assert!(matches!(
        solve(&k, &[1.0, 1.0]),
        Err(SolveError::NonFinite { .. })
    ));
    k[1] = 1.0; // asymmetric: k[1,0] = 1, k[0,1] = 0
    assert!(matches!(
        solve(&k, &[1.0, 1.0]),
        Err(SolveError::InvalidInput(_))
    ));
    let mut ws = EigenWorkspace::new(2, false);
    let (mut vals, mut vecs) = ([0.0; 2], [0.0; 4]);
    let r = solve_scaled(
        &[1.0, 0.0, 0.0, 1.0],
        &[1.0, 1.0],
        &mut ws,
        &mut vals,
        Some(&mut vecs),
    );
    assert!(matches!(r, Err(SolveError::InvalidInput(_))));
}

#[test]
fn workspace_reuse_is_identical() {
    let n = 42;
    let mut ws = EigenWorkspace::new(n, true);
    let problems: Vec<_> = (0..3).map(|s| random_problem(n, 10 + s)).collect();
    let mut first = Vec::new();
    for round in 0..2 {
        for (idx, (k, m)) in problems.iter().enumerate() {
            let (mut vals, mut vecs) = (vec![0.0; n], vec![0.0; n * n]);
            solve_scaled(k, m, &mut ws, &mut vals, Some(&mut vecs)).unwrap();
            if round == 0 {
                first.push((vals, vecs));
            } else {
                assert_eq!(first[idx].0, vals);
                assert_eq!(first[idx].1, vecs);
            }
        }
    }
}

#[test]
fn out_of_range_entries_fall_back_to_faer() {
    // K scaled by 1e160 is beyond SymEigen's unscaled safe range: faer solves it
    let n = 12;
    let (k, m) = random_problem(n, 21);
    let (vals, q) = solve(&k, &m).unwrap();
    let big: Vec<f64> = k.iter().map(|v| v * 1e160).collect();
    let (vb, qb) = solve(&big, &m).unwrap();
    for (a, b) in vals.iter().zip(&vb) {
        assert!((a - b / 1e160).abs() <= 1e-12 * vals[n - 1], "{a} vs {}", b / 1e160);
    }
    let (orth, _) = errors(&big, &m, &vb, &qb);
    assert!(orth < 1e-12);
    // same modes up to the sign rule (eigenvalues are distinct here)
    for (a, b) in q.iter().zip(&qb) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
}

#[test]
fn in_place_matches_scaled() {
    let n = 12;
    let (k, m) = random_problem(n, 7);
    let (vals, q) = solve(&k, &m).unwrap();
    let s: Vec<f64> = m.iter().map(|x| 1.0 / x.sqrt()).collect();
    let mut ws = EigenWorkspace::new(n, true);
    // Fill only the lower triangle (upper left as garbage-free zeros).
    let a = ws.scaled_mut();
    for j in 0..n {
        for i in j..n {
            a[i + j * n] = k[i + j * n] * s[i] * s[j];
        }
    }
    let (mut v2, mut q2) = (vec![0.0; n], vec![0.0; n * n]);
    solve_in_place(&s, &mut ws, &mut v2, Some(&mut q2)).unwrap();
    assert_eq!(vals, v2);
    assert_eq!(q, q2);
}
