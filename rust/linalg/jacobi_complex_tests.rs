//! Tests of the complex Jacobi SVD: matrices whose singular values are known exactly
//! (`D1 U`, `U D2` with `U` unitary: the values `|d|` to `O(n eps)` relatively, however
//! wide the spread), graded random factors against the real Jacobi SVD of their real
//! embedding `[[Re, -Im], [Im, Re]]` (every singular value of which is a complex one,
//! twice), the vectors, zeros and invalid input.

use super::*;
use crate::linalg::jacobi::tests::{graded, max_rel, sorted_desc, Lcg};
use crate::linalg::jacobi::JacobiSvd;

/// A complex matrix, row-major real and imaginary parts.
#[derive(Clone)]
struct Cm {
    m: usize,
    n: usize,
    re: Vec<f64>,
    im: Vec<f64>,
}

impl Cm {
    fn random(m: usize, n: usize, rng: &mut Lcg) -> Self {
        Cm { m, n, re: (0..m * n).map(|_| rng.next()).collect(), im: (0..m * n).map(|_| rng.next()).collect() }
    }

    /// The first `n` columns of a random `m x m` unitary matrix: the product of m
    /// complex Householder reflectors `I - 2 v v^H / v^H v`.
    fn unitary(m: usize, n: usize, rng: &mut Lcg) -> Self {
        let (mut re, mut im) = (vec![0.0; m * m], vec![0.0; m * m]);
        for i in 0..m {
            re[i * m + i] = 1.0;
        }
        for _ in 0..m {
            let (vr, vi): (Vec<f64>, Vec<f64>) = (0..m).map(|_| (rng.next(), rng.next())).unzip();
            let vv: f64 = vr.iter().chain(&vi).map(|x| x * x).sum();
            for r in 0..m {
                // row <- row (I - 2 v v^H / vv): h = row . v, row -= (2 h / vv) conj(v)
                let (row_r, row_i) = (&mut re[r * m..(r + 1) * m], &mut im[r * m..(r + 1) * m]);
                let (mut hr, mut hi) = (0.0, 0.0);
                for c in 0..m {
                    hr += row_r[c] * vr[c] - row_i[c] * vi[c];
                    hi += row_r[c] * vi[c] + row_i[c] * vr[c];
                }
                let (hr, hi) = (2.0 * hr / vv, 2.0 * hi / vv);
                for c in 0..m {
                    // (hr + i hi) (vr - i vi)
                    row_r[c] -= hr * vr[c] + hi * vi[c];
                    row_i[c] -= hi * vr[c] - hr * vi[c];
                }
            }
        }
        let take = |a: &[f64]| (0..m).flat_map(|r| a[r * m..r * m + n].to_vec()).collect();
        Cm { m, n, re: take(&re), im: take(&im) }
    }

    fn scale_rows(mut self, d: &[f64]) -> Self {
        let n = self.n;
        for part in [&mut self.re, &mut self.im] {
            for (row, &w) in part.chunks_exact_mut(n).zip(d) {
                row.iter_mut().for_each(|x| *x *= w);
            }
        }
        self
    }

    fn scale_cols(mut self, d: &[f64]) -> Self {
        let n = self.n;
        for part in [&mut self.re, &mut self.im] {
            for row in part.chunks_exact_mut(n) {
                row.iter_mut().zip(d).for_each(|(x, &w)| *x *= w);
            }
        }
        self
    }

    /// The real `2m x 2n` embedding `[[Re, -Im], [Im, Re]]`, row-major.
    fn embedding(&self) -> Vec<f64> {
        let (m, n) = (self.m, self.n);
        let mut e = vec![0.0; 4 * m * n];
        for r in 0..m {
            for c in 0..n {
                let (a, b) = (self.re[r * n + c], self.im[r * n + c]);
                e[r * 2 * n + c] = a;
                e[r * 2 * n + n + c] = -b;
                e[(m + r) * 2 * n + c] = b;
                e[(m + r) * 2 * n + n + c] = a;
            }
        }
        e
    }

    /// `C v` for the complex vector `v` (real and imaginary parts).
    fn apply(&self, vr: &[f64], vi: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = self.n;
        (0..self.m)
            .map(|r| {
                let (mut sr, mut si) = (0.0, 0.0);
                for c in 0..n {
                    let (a, b) = (self.re[r * n + c], self.im[r * n + c]);
                    sr += a * vr[c] - b * vi[c];
                    si += a * vi[c] + b * vr[c];
                }
                (sr, si)
            })
            .unzip()
    }
}

struct Out {
    s: Vec<f64>,
    vr: Vec<f64>,
    vi: Vec<f64>,
    info: ComplexSvdInfo,
}

fn csvd(c: &Cm) -> Out {
    let n = c.n;
    let mut ws = ComplexJacobiSvd::new(n);
    let (mut s, mut vr, mut vi) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n * n]);
    let info = ws.with_vectors(&c.re, &c.im, c.m, &mut s, &mut vr, &mut vi).unwrap();
    Out { s, vr, vi, info }
}

/// `max |V^H V - I|`.
fn unitarity(vr: &[f64], vi: &[f64], n: usize) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            let (mut sr, mut si) = (0.0, 0.0);
            for l in 0..n {
                let (ar, ai, br, bi) = (vr[i * n + l], vi[i * n + l], vr[j * n + l], vi[j * n + l]);
                sr += ar * br + ai * bi;
                si += ar * bi - ai * br;
            }
            let want = if i == j { 1.0 } else { 0.0 };
            worst = worst.max((sr - want).abs()).max(si.abs());
        }
    }
    worst
}

/// The vectors are right singular vectors: `(C v_i)^H (C v_j) = delta_ij sigma_i^2` to
/// `tol sigma_max max(sigma_i, sigma_j)` (the rounding of the products `C v` is
/// `eps sigma_max` absolutely), and `V` is unitary.
fn check_vectors(c: &Cm, o: &Out, tol: f64) {
    let n = c.n;
    assert!(unitarity(&o.vr, &o.vi, n) < 1e-13, "unitarity {:e}", unitarity(&o.vr, &o.vi, n));
    let images: Vec<(Vec<f64>, Vec<f64>)> = (0..n).map(|j| c.apply(&o.vr[j * n..(j + 1) * n], &o.vi[j * n..(j + 1) * n])).collect();
    for i in 0..n {
        for j in 0..=i {
            let (a, b) = (&images[i], &images[j]);
            let (mut sr, mut si) = (0.0, 0.0);
            for r in 0..c.m {
                sr += a.0[r] * b.0[r] + a.1[r] * b.1[r];
                si += a.0[r] * b.1[r] - a.1[r] * b.0[r];
            }
            let want = if i == j { o.s[i] * o.s[i] } else { 0.0 };
            // (an exact zero singular value: C v is rounding, far below 1e-4 sigma_max)
            let scale = o.s[0] * o.s[i].max(o.s[j]).max(1e-4 * o.s[0]);
            assert!((sr - want).abs() <= tol * scale && si.abs() <= tol * scale, "({i}, {j}): {sr:e} + {si:e} i vs {want:e}, scale {scale:e}");
        }
    }
}

#[test]
fn graded_unitary_matrices_have_their_exact_singular_values() {
    let mut rng = Lcg(17);
    for &(m, n, spread) in &[(12, 12, 1e12), (23, 12, 1e10), (8, 5, 1e14), (30, 20, 1e8)] {
        // U D2: columns graded (any m >= n)
        let d = graded(n, spread, &mut rng);
        let c = Cm::unitary(m, n, &mut rng).scale_cols(&d);
        let o = csvd(&c);
        let err = max_rel(&o.s, &sorted_desc(d.clone()));
        assert!(err < 1e-13, "U D2 {m}x{n}: {err:e}");
        assert!(o.info.sweeps <= 12, "{} sweeps", o.info.sweeps);
        check_vectors(&c, &o, 1e-13);
        // D1 U, square: rows graded
        let d = graded(n, spread, &mut rng);
        let c = Cm::unitary(n, n, &mut rng).scale_rows(&d);
        let o = csvd(&c);
        let err = max_rel(&o.s, &sorted_desc(d));
        assert!(err < 1e-13, "D1 U {n}x{n}: {err:e}");
        check_vectors(&c, &o, 1e-13);
    }
}

#[test]
fn graded_random_factors_match_the_real_svd_of_their_embedding() {
    let mut rng = Lcg(5);
    for &(m, n, s1, s2) in &[(23, 12, 1e6, 1e6), (46, 12, 1e10, 1.0), (12, 12, 1.0, 1e10), (5, 9, 1e3, 1e3), (40, 24, 1e8, 1e4)] {
        let (d1, d2) = (graded(m, s1, &mut rng), graded(n, s2, &mut rng));
        let c = Cm::random(m, n, &mut rng).scale_rows(&d1).scale_cols(&d2);
        let o = csvd(&c);
        let mut real = JacobiSvd::new(2 * n);
        let mut s = vec![0.0; 2 * n];
        real.values(&c.embedding(), 2 * m, &mut s).unwrap();
        let k = m.min(n);
        for i in 0..k {
            for r in [s[2 * i], s[2 * i + 1]] {
                assert!((o.s[i] - r).abs() <= 1e-12 * r, "{m}x{n} sigma {i}: {:e} vs {:e}", o.s[i], r);
            }
        }
        assert!(o.s[k..].iter().all(|&x| x == 0.0));
        check_vectors(&c, &o, 1e-12);
        // the plain path (V0 = I) to the same bound
        let mut plain = ComplexJacobiSvd::new(n);
        plain.set_preconditioning(false);
        let mut sp = vec![0.0; n];
        let info = plain.values(&c.re, &c.im, m, &mut sp).unwrap();
        assert!(!info.preconditioned);
        assert!(max_rel(&sp[..k], &o.s[..k]) < 1e-12, "{m}x{n}: {:e}", max_rel(&sp[..k], &o.s[..k]));
    }
}

#[test]
fn values_only_and_vectors_are_the_same_bits_and_repeat() {
    let mut rng = Lcg(9);
    let c = Cm::random(23, 12, &mut rng).scale_rows(&graded(23, 1e7, &mut rng));
    let o = csvd(&c);
    let mut ws = ComplexJacobiSvd::new(12);
    let mut s = vec![0.0; 12];
    for _ in 0..2 {
        ws.values(&c.re, &c.im, 23, &mut s).unwrap();
        assert_eq!(s.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), o.s.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
    }
    let again = csvd(&c);
    assert_eq!(again.vr, o.vr);
    assert_eq!(again.vi, o.vi);
}

#[test]
fn null_directions_and_zero_columns() {
    // rank 3 of 6 columns: three values of order eps sigma_max, the basis unitary
    let mut rng = Lcg(3);
    let (m, n, r) = (10, 6, 3);
    let a = Cm::random(m, r, &mut rng);
    let b = Cm::random(r, n, &mut rng);
    let mut c = Cm { m, n, re: vec![0.0; m * n], im: vec![0.0; m * n] };
    for i in 0..m {
        for j in 0..n {
            for l in 0..r {
                let (x, y) = ((a.re[i * r + l], a.im[i * r + l]), (b.re[l * n + j], b.im[l * n + j]));
                c.re[i * n + j] += x.0 * y.0 - x.1 * y.1;
                c.im[i * n + j] += x.0 * y.1 + x.1 * y.0;
            }
        }
    }
    let o = csvd(&c);
    assert!(o.s[r..].iter().all(|&x| x <= 1e-14 * o.s[0]), "{:?}", o.s);
    assert!(o.s[r - 1] > 1e-3 * o.s[0]);
    assert!(unitarity(&o.vr, &o.vi, n) < 1e-13);
    // an exactly zero column and a zero row: one exact zero, the basis completed
    let mut z = Cm::random(4, 3, &mut rng);
    for i in 0..4 {
        z.re[i * 3 + 1] = 0.0;
        z.im[i * 3 + 1] = 0.0;
    }
    for j in 0..3 {
        z.re[2 * 3 + j] = 0.0;
        z.im[2 * 3 + j] = 0.0;
    }
    let o = csvd(&z);
    assert_eq!(o.s[2], 0.0);
    assert!(o.s[1] > 0.0);
    assert!(unitarity(&o.vr, &o.vi, 3) < 1e-14);
    // the null vector is e_1 (up to a phase)
    assert!((o.vr[2 * 3 + 1].hypot(o.vi[2 * 3 + 1]) - 1.0).abs() < 1e-14);
    // all zero: zeros and the identity
    let zero = Cm { m: 3, n: 3, re: vec![0.0; 9], im: vec![0.0; 9] };
    let o = csvd(&zero);
    assert_eq!(o.s, vec![0.0; 3]);
    assert_eq!(unitarity(&o.vr, &o.vi, 3), 0.0);
    // no rows
    let mut ws = ComplexJacobiSvd::new(3);
    let mut s = vec![1.0; 3];
    ws.values(&[], &[], 0, &mut s).unwrap();
    assert_eq!(s, vec![0.0; 3]);
    // a purely imaginary diagonal, beyond the range of squares of unscaled entries
    let d = Cm { m: 3, n: 3, re: vec![0.0; 9], im: vec![3e200, 0.0, 0.0, 0.0, 4e80, 0.0, 0.0, 0.0, 5e100] };
    let o = csvd(&d);
    assert_eq!(o.s, vec![3e200, 5e100, 4e80]);
}

#[test]
fn invalid_input_is_an_error() {
    let mut ws = ComplexJacobiSvd::new(2);
    let mut s = vec![0.0; 2];
    let good = [1.0, 2.0, 3.0, 4.0];
    for bad in [[f64::NAN, 0.0, 0.0, 0.0], [0.0, f64::INFINITY, 0.0, 0.0], [0.0, 0.0, f64::NEG_INFINITY, 0.0]] {
        assert!(matches!(ws.values(&bad, &good, 2, &mut s), Err(SolveError::NonFinite { .. })));
        assert!(matches!(ws.values(&good, &bad, 2, &mut s), Err(SolveError::NonFinite { .. })));
    }
    assert!(matches!(ws.values(&good, &good[..2], 2, &mut s), Err(SolveError::InvalidInput(_))));
    assert!(matches!(ws.values(&good, &good, 1, &mut s), Err(SolveError::InvalidInput(_))));
    let (mut vr, mut vi) = (vec![0.0; 4], vec![0.0; 3]);
    assert!(matches!(ws.with_vectors(&good, &good, 2, &mut s, &mut vr, &mut vi), Err(SolveError::InvalidInput(_))));
}
