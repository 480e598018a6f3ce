//! [`SymEigen::lowest`] (inverse iteration, `dstein`, and the back-transformation of a
//! few columns): LAPACK's contract on the matrices of `symmetric.rs`'s cases (random,
//! graded, with repeated eigenvalues, diagonal, zero) and on a tuned gear's scaled
//! matrix (degenerate pairs): residual and orthogonality at round-off, the eigenvalues
//! those of the eigenvalues-only solve, and the vectors spanning what QL/QR's span.

use super::symmetric::cases;
use crate::linalg::symmetric::{SymEigen, Unsolved};

const EPS: f64 = f64::EPSILON;

/// max_j ||A u_j - lambda_j u_j|| / (n eps ||A||_1) and max |U^T U - I| / (n eps).
fn scaled_errors(a: &[f64], n: usize, vals: &[f64], u: &[f64]) -> (f64, f64) {
    let k = u.len() / n.max(1);
    let norm = (0..n).map(|j| (0..n).map(|i| a[i + j * n].abs()).sum::<f64>()).fold(0.0f64, f64::max).max(f64::MIN_POSITIVE);
    let mut res = 0.0f64;
    for j in 0..k {
        let uj = &u[j * n..(j + 1) * n];
        let r = (0..n).map(|i| ((0..n).map(|c| a[i + c * n] * uj[c]).sum::<f64>() - vals[j] * uj[i]).powi(2)).sum::<f64>().sqrt();
        res = res.max(r / (n as f64 * EPS * norm));
    }
    let mut orth = 0.0f64;
    for i in 0..k {
        for j in 0..k {
            let d: f64 = (0..n).map(|r| u[i * n + r] * u[j * n + r]).sum();
            orth = orth.max((d - if i == j { 1.0 } else { 0.0 }).abs() / (n as f64 * EPS));
        }
    }
    (res, orth)
}

fn tuned_gear() -> (usize, Vec<f64>) {
    gear_matrix(4, None)
}

/// The scaled matrix (full, symmetric) of the p-planet example gear, its 2p mesh
/// stiffnesses mistuned +-5 % with `seed` (tuned without).
fn gear_matrix(p: usize, seed: Option<u64>) -> (usize, Vec<f64>) {
    let (l, mut x) = crate::model::assembly::tests::sample_gear(p);
    if let Some(seed) = seed {
        let mut r = super::Lcg(seed);
        for i in 0..p {
            for s in [l.sun_mesh(i, crate::model::MeshField::Stiffness), l.ring_mesh(i, crate::model::MeshField::Stiffness)] {
                x[s] *= 0.95 + 0.1 * r.next();
            }
        }
    }
    let n = l.n_dof();
    let mut k = crate::model::assembly::BlockMatrix::zeros(l.planets);
    crate::model::assembly::assemble_with(&l, &x, &[], &mut k).unwrap();
    let mut m = vec![0.0; n];
    crate::model::mass_diagonal(&l, &x, &mut m);
    let s: Vec<f64> = m.iter().map(|v| 1.0 / v.sqrt()).collect();
    let mut a = vec![0.0; n * n];
    k.write_scaled_lower(&s, &mut a);
    for j in 0..n {
        for i in j + 1..n {
            a[j + i * n] = a[i + j * n];
        }
    }
    (n, a)
}

#[test]
fn lowest_vectors_meet_lapack_contract() {
    let mut all = cases();
    let (n, a) = tuned_gear();
    all.push(("tuned gear p = 4".into(), n, a));
    for (name, n, a) in all {
        let mut s = SymEigen::new(n, false);
        let mut vals = vec![0.0; n];
        s.solve(&a, &mut vals, None).unwrap();
        let mut full = SymEigen::new(n, true);
        let (mut fv, mut fq) = (vec![0.0; n], vec![0.0; n * n]);
        full.solve(&a, &mut fv, Some(&mut fq)).unwrap();
        for k in [n, n.min(5), n.min(1)] {
            let mut u = vec![0.0; n * k];
            s.lowest(k, &mut u).unwrap_or_else(|e| panic!("{name}, k = {k}: {e:?}"));
            let (res, orth) = scaled_errors(&a, n, &vals, &u);
            assert!(res < 10.0 && orth < 10.0, "{name}, k = {k}: residual {res:.2}, orthogonality {orth:.2} (n eps units)");
            // every vector in the span of QL/QR's vectors of its eigenvalue's cluster
            // (eigenvalues within 1e-6 ||A||; sensitive to round-off only over the gap)
            let top = fv.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
            for j in 0..k {
                let near: Vec<usize> = (0..n).filter(|&c| (fv[c] - vals[j]).abs() <= 1e-6 * top).collect();
                let inside: f64 = near.iter().map(|&c| (0..n).map(|r| fq[c * n + r] * u[j * n + r]).sum::<f64>().powi(2)).sum();
                assert!((inside - 1.0).abs() < 1e-6, "{name}, k = {k}, mode {j}: {inside} of the vector in QL/QR's subspace");
            }
        }
    }
}

/// The eigenvalues-only solve of `a`, then its `k` lowest vectors (every one by `dstein`'s
/// own loop when `sequential`): (vals, vectors, redone).
fn lowest_of(n: usize, a: &[f64], k: usize, sequential: bool) -> (Vec<f64>, Vec<f64>, usize) {
    let mut s = SymEigen::new(n, false);
    if sequential {
        s.set_sequential();
    }
    let mut vals = vec![0.0; n];
    s.solve(a, &mut vals, None).unwrap();
    let mut u = vec![0.0; n * k];
    s.lowest(k, &mut u).unwrap();
    (vals, u, s.redone())
}

#[test]
fn mistuned_gears_keep_every_lane_iterate() {
    // the Monte Carlo case: the lowest eigenvalues one dstein cluster (all below 1e-3
    // ||T||), split pairs 1e-11 ||T|| apart; every lane iterate of the lowest modes
    // survives its re-orthogonalization (no vector computed again), and residual and
    // orthogonality are those of dstein's own loop (within 1.5x, or below 10 n eps: the
    // p = 6 gear's residual is 22 n eps ||A||_1 both ways, and over all modes, where
    // clusters end at 1e-3 ||T||, dstein's orthogonality is 1e3 n eps at p = 6 and 12)
    for (p, seed) in [(3, 1), (4, 2), (4, 3), (6, 4), (12, 5)] {
        let (n, a) = gear_matrix(p, Some(seed));
        for k in [13, 16, 17, n] {
            let (vals, u, redone) = lowest_of(n, &a, k, false);
            let (res, orth) = scaled_errors(&a, n, &vals, &u);
            let (_, v, _) = lowest_of(n, &a, k, true);
            let (res0, orth0) = scaled_errors(&a, n, &vals, &v);
            let msg = format!("p = {p}, k = {k}: residual {res:.2}, orthogonality {orth:.2} against dstein's {res0:.2}, {orth0:.2} (n eps units)");
            assert!(res <= (1.5 * res0).max(10.0) && orth <= (1.5 * orth0).max(10.0), "{msg}");
            if k <= 17 {
                assert!(orth < 10.0, "{msg}");
                assert_eq!(redone, 0, "p = {p}, k = {k}");
            }
        }
    }
}

#[test]
fn exactly_repeated_eigenvalues_take_dsteins_loop() {
    // the identity and a block-diagonal matrix with a 4-fold eigenvalue: independent lane
    // iterates span each eigenspace at random angles, so some are computed again with
    // Gram-Schmidt inside the iteration; the contract holds either way
    let n = 12;
    let eye: Vec<f64> = (0..n * n).map(|i| if i % (n + 1) == 0 { 1.0 } else { 0.0 }).collect();
    let mut blocks = vec![0.0; n * n];
    for b in 0..n / 3 {
        // [[2, 1, 0], [1, 2, 1], [0, 1, 2]] on the diagonal: eigenvalues 2 - sqrt 2, 2, 2 + sqrt 2, each 4 times
        for i in 0..3usize {
            for j in 0..3usize {
                let v = if i == j { 2.0 } else if i.abs_diff(j) == 1 { 1.0 } else { 0.0 };
                blocks[(3 * b + i) * n + 3 * b + j] = v;
            }
        }
    }
    for (name, a) in [("identity", eye), ("blocks", blocks)] {
        let (vals, u, redone) = lowest_of(n, &a, n, false);
        let (res, orth) = scaled_errors(&a, n, &vals, &u);
        assert!(res < 10.0 && orth < 10.0, "{name}: residual {res:.2}, orthogonality {orth:.2} (n eps units)");
        assert!(redone > 0, "{name}: no vector computed again");
    }
}

#[test]
fn lowest_needs_an_eigenvalues_only_solve() {
    let (n, a) = tuned_gear();
    let mut s = SymEigen::new(n, false);
    let mut u = vec![0.0; n * 3];
    assert_eq!(s.lowest(3, &mut u), Err(Unsolved::NotConverged));
    let mut vals = vec![0.0; n];
    s.solve(&a, &mut vals, None).unwrap();
    assert!(s.lowest(3, &mut u).is_ok());
    // a pair keeps both tridiagonals: the vectors are those of two solo solves, bit for bit
    let b: Vec<f64> = a.iter().enumerate().map(|(i, x)| if i % (n + 1) == 0 { x * 1.01 } else { *x }).collect();
    let (mut t, mut vb) = (SymEigen::new(n, false), vec![0.0; n]);
    let [ra, rb] = s.solve_pair(&a, &mut vals, None, &mut t, &b, &mut vb, None);
    ra.unwrap();
    rb.unwrap();
    for (ws, m) in [(&mut s, &a), (&mut t, &b)] {
        let mut paired = vec![0.0; n * 3];
        ws.lowest(3, &mut paired).unwrap();
        let (mut solo, mut v, mut u) = (SymEigen::new(n, false), vec![0.0; n], vec![0.0; n * 3]);
        solo.solve(m, &mut v, None).unwrap();
        solo.lowest(3, &mut u).unwrap();
        assert!(paired.iter().zip(&u).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}
