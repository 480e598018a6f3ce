//! [`HermEigen`]: the real reduction against [`SymEigen`], extreme scales, masked
//! reflectors, and the complex solve against the real doubled form.

use super::Lcg;
use crate::linalg::hermitian::HermEigen;
use crate::linalg::sterf::sterf;
use crate::linalg::symmetric::SymEigen;
use nalgebra::Complex;

type C = Complex<f64>;

/// Random Hermitian A + iB graded by `scale(i) scale(j)`.
fn random_hermitian(n: usize, seed: u64, graded: bool) -> (Vec<f64>, Vec<f64>) {
    let mut r = Lcg(seed);
    let scale = |i: usize| if graded { 10f64.powf((i % 5) as f64) } else { 1.0 };
    let (mut a, mut b) = (vec![0.0; n * n], vec![0.0; n * n]);
    for j in 0..n {
        for i in j..n {
            let g = scale(i) * scale(j);
            let (x, y) = ((r.next() - 0.5) * g, if i == j { 0.0 } else { (r.next() - 0.5) * g });
            a[j * n + i] = x;
            a[i * n + j] = x;
            b[j * n + i] = y;
            b[i * n + j] = -y;
        }
    }
    (a, b)
}

#[test]
fn real_reduction_keeps_the_eigenvalues() {
    for (n, seed) in [(1, 1), (2, 2), (5, 3), (6, 4), (8, 5), (9, 6), (12, 7), (20, 8)] {
        for graded in [false, true] {
            let (mut a, _) = random_hermitian(n, seed, graded);
            // zero couplings, as in the block-sparse reduced matrices of tuned gears
            for j in 0..n {
                for i in 0..n {
                    if (i + 2 * j) % 3 == 1 && i != j {
                        a[j * n + i] = 0.0;
                        a[i * n + j] = 0.0;
                    }
                }
            }
            let mut want = vec![0.0; n];
            SymEigen::new(n, false).solve(&a, &mut want, None).unwrap();
            let big = want.iter().fold(0.0f64, |x, v| x.max(v.abs()));
            let mut h = HermEigen::new(n);
            let sigma = h.reduce(&a, None).unwrap();
            let (d, e) = h.tridiagonal();
            sterf(n, d, e).unwrap();
            let mut got: Vec<f64> = d.iter().map(|v| v / sigma).collect();
            got.sort_by(f64::total_cmp);
            for (x, y) in got.iter().zip(&want) {
                assert!((x - y).abs() <= 1e-14 * n as f64 * big, "n={n} graded={graded}: {x} vs {y}");
            }
        }
    }
}

/// Entries far outside SAFE_MIN..SAFE_MAX are scaled by a power of two, not squared
/// into overflow or underflow: the eigenvalues scale exactly with the matrix.
#[test]
fn extreme_scales_are_exact() {
    for n in [5, 12, 20] {
        let (a, b) = random_hermitian(n, 40 + n as u64, false);
        let mut h = HermEigen::new(n);
        let mut want = vec![0.0; n];
        h.solve(&a, &b, &mut want, None).unwrap();
        let big = want.iter().fold(0.0f64, |x, v| x.max(v.abs()));
        for f in [2f64.powi(700), 2f64.powi(-700)] {
            let (fa, fb): (Vec<f64>, Vec<f64>) = (a.iter().map(|x| x * f).collect(), b.iter().map(|x| x * f).collect());
            let (mut got, mut vr, mut vi) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n * n]);
            h.solve(&fa, &fb, &mut got, Some((&mut vr, &mut vi))).unwrap();
            for (x, y) in got.iter().zip(&want) {
                assert!((x / f - y).abs() <= 1e-13 * big, "n={n} f={f:e}: {x:e} vs {y:e}");
            }
            // and the real path
            let sigma = h.reduce(&fa, None).unwrap();
            assert!(sigma != 1.0, "n={n}: no scaling at f={f:e}");
            let (d, e) = h.tridiagonal();
            sterf(n, d, e).unwrap();
            assert!(d.iter().all(|v| v.is_finite()), "n={n} f={f:e}");
        }
    }
}

/// A largest entry at the top of the safe range and a first column of 1e-160 below
/// the subdiagonal: the reflector's scale is about 3e159, and rows outside the
/// reflector must be masked before they are scaled (inf * 0 would be NaN).
#[test]
fn tiny_coupling_beside_a_huge_diagonal_stays_finite() {
    let n = 12;
    let (mut a, b) = (vec![0.0; n * n], vec![0.0; n * n]);
    for i in 0..n {
        a[i * (n + 1)] = 1.0;
    }
    a[0] = 1e150;
    for i in 2..n {
        (a[i], a[i * n]) = (1e-160, 1e-160);
    }
    let mut h = HermEigen::new(n);
    let (mut v, mut vr, mut vi) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n * n]);
    h.solve(&a, &b, &mut v, Some((&mut vr, &mut vi))).unwrap();
    assert!(v.iter().chain(&vr).chain(&vi).all(|x| x.is_finite()), "{v:?}");
    assert!(v.contains(&1e150), "{v:?}");
    h.reduce(&a, None).unwrap();
    let (d, e) = h.tridiagonal();
    sterf(n, d, e).unwrap();
    assert!(d.iter().all(|x| x.is_finite()), "{d:?}");
}

#[test]
fn matches_the_real_doubled_form() {
    for (n, seed) in [(1, 1), (2, 2), (3, 3), (6, 4), (12, 5), (12, 6), (20, 7)] {
        for graded in [false, true] {
            let (a, b) = random_hermitian(n, seed, graded);
            // real form [[A, -B], [B, A]]: every eigenvalue of H twice
            let r = 2 * n;
            let mut m = vec![0.0; r * r];
            for j in 0..n {
                for i in 0..n {
                    m[j * r + i] = a[j * n + i];
                    m[(j + n) * r + i + n] = a[j * n + i];
                    m[(j + n) * r + i] = -b[j * n + i];
                    m[j * r + i + n] = b[j * n + i];
                }
            }
            let mut full = vec![0.0; r];
            SymEigen::new(r, false).solve(&m, &mut full, None).unwrap();
            let big = full.iter().fold(0.0f64, |x, v| x.max(v.abs()));
            let mut h = HermEigen::new(n);
            let (mut vals, mut vr, mut vi) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n * n]);
            h.solve(&a, &b, &mut vals, Some((&mut vr, &mut vi))).unwrap();
            let mut only = vec![0.0; n];
            h.solve(&a, &b, &mut only, None).unwrap();
            // values only run the root-free iteration (crate::linalg::sterf): equal to rounding
            for (x, y) in vals.iter().zip(&only) {
                assert!((x - y).abs() <= 1e-14 * r as f64 * big, "n={n} graded={graded}: values-only {y} vs {x}");
            }
            for (j, &lambda) in vals.iter().enumerate() {
                for c in [2 * j, 2 * j + 1] {
                    assert!((lambda - full[c]).abs() <= 1e-14 * r as f64 * big, "n={n} graded={graded} j={j}: {} vs {}", lambda, full[c]);
                }
            }
            // H z = lambda z and Z^H Z = I
            for j in 0..n {
                for i in 0..n {
                    let mut hz = C::new(0.0, 0.0);
                    for k in 0..n {
                        hz += C::new(a[k * n + i], b[k * n + i]) * C::new(vr[j * n + k], vi[j * n + k]);
                    }
                    let res = hz - C::new(vr[j * n + i], vi[j * n + i]) * vals[j];
                    assert!(res.norm() <= 1e-13 * n as f64 * big, "n={n} residual {}", res.norm());
                }
                for l in 0..n {
                    let dot: C = (0..n).map(|k| C::new(vr[l * n + k], -vi[l * n + k]) * C::new(vr[j * n + k], vi[j * n + k])).sum();
                    let want = if l == j { 1.0 } else { 0.0 };
                    assert!((dot - want).norm() < 1e-12, "n={n} Z^H Z [{l},{j}] = {dot}");
                }
            }
        }
    }
}
