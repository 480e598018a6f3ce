//! Tests of the Jacobi SVD on matrices whose singular values are known exactly:
//! `D1 Q` (rows graded) and `Q D2` (columns graded) with `Q` orthogonal have the
//! singular values `|d|` up to a relative `O(n eps)` (the rounding of `Q` is a
//! multiplicative perturbation), however wide the spread of `d`.

use super::*;

/// Deterministic pseudo-random numbers in (-1, 1) (64-bit LCG, top bits).
pub(crate) struct Lcg(pub(crate) u64);
impl Lcg {
    pub(crate) fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// A random orthogonal n x n matrix (row-major): the product of n Householder reflectors.
pub(crate) fn orthogonal(n: usize, rng: &mut Lcg) -> Vec<f64> {
    let mut q = vec![0.0; n * n];
    for i in 0..n {
        q[i * n + i] = 1.0;
    }
    for _ in 0..n {
        let v: Vec<f64> = (0..n).map(|_| rng.next()).collect();
        let vv: f64 = v.iter().map(|x| x * x).sum();
        for r in 0..n {
            let row = &mut q[r * n..(r + 1) * n];
            let h: f64 = row.iter().zip(&v).map(|(a, b)| a * b).sum::<f64>() * 2.0 / vv;
            row.iter_mut().zip(&v).for_each(|(a, b)| *a -= h * b);
        }
    }
    q
}

/// Spread `spread` over n values, geometric, in a shuffled order.
pub(crate) fn graded(n: usize, spread: f64, rng: &mut Lcg) -> Vec<f64> {
    let mut d: Vec<f64> = (0..n).map(|i| spread.powf(i as f64 / (n - 1) as f64)).collect();
    for i in (1..n).rev() {
        let j = ((rng.next() + 1.0) * 0.5 * (i + 1) as f64) as usize % (i + 1);
        d.swap(i, j);
    }
    d
}

pub(crate) fn sorted_desc(mut d: Vec<f64>) -> Vec<f64> {
    d.iter_mut().for_each(|x| *x = x.abs());
    d.sort_by(|a, b| b.total_cmp(a));
    d
}

pub(crate) fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| ((x - y) / y).abs()).fold(0.0, f64::max)
}

pub(crate) fn svd(a: &[f64], m: usize, n: usize) -> (Vec<f64>, Vec<f64>, SvdInfo) {
    let mut ws = JacobiSvd::new(n);
    let (mut s, mut v) = (vec![0.0; n], vec![0.0; n * n]);
    let info = ws.with_vectors(a, m, &mut s, &mut v).unwrap();
    (s, v, info)
}

/// max |V^T V - I|
pub(crate) fn orthonormality(v: &[f64], n: usize) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            let d = dot(&v[i * n..(i + 1) * n], &v[j * n..(j + 1) * n]) - if i == j { 1.0 } else { 0.0 };
            worst = worst.max(d.abs());
        }
    }
    worst
}

#[test]
fn row_graded_spread_1e13_is_relatively_accurate() {
    let mut rng = Lcg(7);
    for n in [5, 24, 42] {
        let q = orthogonal(n, &mut rng);
        let d = graded(n, 1e13, &mut rng);
        let a: Vec<f64> = (0..n * n).map(|e| d[e / n] * q[e]).collect();
        let (s, v, info) = svd(&a, n, n);
        let exact = sorted_desc(d.clone());
        let err = max_rel(&s, &exact);
        assert!(err < 1e-13, "n={n}: relative error {err:e}");
        assert!(info.sweeps <= 12, "n={n}: {} sweeps", info.sweeps);
        assert!(orthonormality(&v, n) < 1e-13);
        // right singular vectors of D1 Q: the rows of Q, in the order of |d|
        for (j, &sj) in s.iter().enumerate() {
            let i = d.iter().position(|&x| x == exact[j]).unwrap();
            let c = dot(&v[j * n..(j + 1) * n], &q[i * n..(i + 1) * n]).abs();
            assert!((1.0 - c).abs() < 1e-12, "n={n}: vector {j} (sigma {sj:e}): |cos| = {c}");
        }
    }
}

#[test]
fn column_graded_and_tall_spread_1e13() {
    let mut rng = Lcg(11);
    let n = 30;
    let q = orthogonal(n, &mut rng);
    let d = graded(n, 1e13, &mut rng);
    let a: Vec<f64> = (0..n * n).map(|e| q[e] * d[e % n]).collect();
    let (s, _, _) = svd(&a, n, n);
    assert!(max_rel(&s, &sorted_desc(d.clone())) < 1e-13);
    // tall: a graded row-major stack [D1 Q; D1' Q] has the singular values sqrt(d^2 + d'^2)
    let d2 = graded(n, 1e13, &mut rng);
    let mut tall: Vec<f64> = (0..n * n).map(|e| d[e / n] * q[e]).collect();
    tall.extend((0..n * n).map(|e| d2[e / n] * q[e]));
    let mut ws = JacobiSvd::new(n);
    let mut s = vec![0.0; n];
    ws.values(&tall, 2 * n, &mut s).unwrap();
    // rows i and n + i are both multiples of row i of Q: singular values hypot(d_i, d2_i)
    let exact = sorted_desc(d.iter().zip(&d2).map(|(a, b)| a.hypot(*b)).collect());
    assert!(max_rel(&s, &exact) < 1e-13, "{:e}", max_rel(&s, &exact));
}

#[test]
fn rank_deficient_graded_matrix() {
    // [D1 Q, D1 Q] (n x 2n): singular values sqrt(2) |d| and n exact-structure zeros
    let mut rng = Lcg(3);
    let n = 20;
    let q = orthogonal(n, &mut rng);
    let d = graded(n, 1e12, &mut rng);
    let mut a = vec![0.0; n * 2 * n];
    for r in 0..n {
        for c in 0..n {
            a[r * 2 * n + c] = d[r] * q[r * n + c];
            a[r * 2 * n + n + c] = d[r] * q[r * n + c];
        }
    }
    let (s, v, _) = svd(&a, n, 2 * n);
    let exact: Vec<f64> = sorted_desc(d.clone()).iter().map(|x| x * 2f64.sqrt()).collect();
    assert!(max_rel(&s[..n], &exact) < 1e-13);
    assert!(s[n..].iter().all(|&x| x <= 1e-14 * s[0]), "{:?}", &s[n..]);
    assert!(orthonormality(&v, 2 * n) < 1e-13);
    // the null space is {(u, -u)}: its vectors have equal and opposite halves
    for j in n..2 * n {
        let c = &v[j * 2 * n..(j + 1) * 2 * n];
        let asym = (0..n).map(|i| (c[i] + c[n + i]).abs()).fold(0.0, f64::max);
        assert!(asym < 1e-12, "null vector {j}: {asym:e}");
    }
    // the rank-revealing QR sees rank n whatever the grading, and bounds the condition
    let unit: Vec<f64> = (0..n * 2 * n).map(|e| q[(e / (2 * n)) * n + e % (2 * n) % n]).collect();
    let mut ws = JacobiSvd::new(2 * n);
    let (rank, kappa) = ws.rank_and_condition(&unit, n, 1e-12).unwrap();
    assert_eq!(rank, n);
    assert!((1.0..=2.0 * n as f64).contains(&kappa), "{kappa}");
    assert_eq!(ws.rank_and_condition(&a, n, 1e-12).unwrap().0, n);
    // fewer rows than columns: the basis is completed, the missing values are 0
    let wide: Vec<f64> = a[..3 * 2 * n].to_vec();
    let (s, v, _) = svd(&wide, 3, 2 * n);
    assert!(s[3..].iter().all(|&x| x == 0.0));
    assert!(orthonormality(&v, 2 * n) < 1e-13);
}

#[test]
fn values_and_vectors_paths_agree_bitwise() {
    let mut rng = Lcg(5);
    let (m, n) = (50, 18);
    let a: Vec<f64> = (0..m * n).map(|e| rng.next() * 10f64.powi((e / n % 9) as i32)).collect();
    let (s, _, _) = svd(&a, m, n);
    let mut ws = JacobiSvd::new(n);
    let mut s2 = vec![0.0; n];
    ws.values(&a, m, &mut s2).unwrap();
    assert_eq!(s, s2);
    // a reused workspace gives the same bits
    ws.values(&a, m, &mut s2).unwrap();
    assert_eq!(s, s2);
}

#[test]
fn matches_faer_on_well_conditioned_matrices() {
    let mut rng = Lcg(9);
    for (m, n) in [(8, 8), (40, 25), (90, 60)] {
        let a: Vec<f64> = (0..m * n).map(|_| rng.next()).collect();
        let (s, v, _) = svd(&a, m, n);
        let fa = faer::Mat::<f64>::from_fn(m, n, |i, j| a[i * n + j]);
        let fs = fa.singular_values().unwrap();
        assert!(max_rel(&s, &fs) < 1e-13, "{m}x{n}: {:e}", max_rel(&s, &fs));
        // ||A v_j|| = sigma_j
        for j in 0..n {
            let av: f64 = (0..m).map(|i| dot(&a[i * n..(i + 1) * n], &v[j * n..(j + 1) * n]).powi(2)).sum::<f64>().sqrt();
            assert!((av - s[j]).abs() < 1e-13 * s[0]);
        }
    }
}

#[test]
fn zero_and_non_finite_inputs() {
    let mut ws = JacobiSvd::new(3);
    let (mut s, mut v) = (vec![1.0; 3], vec![0.0; 9]);
    ws.with_vectors(&[0.0; 6], 2, &mut s, &mut v).unwrap();
    assert_eq!(s, vec![0.0; 3]);
    assert_eq!(orthonormality(&v, 3), 0.0);
    let bad = [1.0, f64::NAN, 0.0];
    assert!(matches!(ws.values(&bad, 1, &mut s), Err(SolveError::NonFinite { .. })));
    assert!(matches!(ws.values(&[1.0; 4], 1, &mut s), Err(SolveError::InvalidInput(_))));
    // huge and tiny entries: scaled by a power of two, no overflow
    let a = [3e200, 0.0, 0.0, 0.0, 4e80, 0.0, 0.0, 0.0, 5e100];
    ws.values(&a, 3, &mut s).unwrap();
    assert_eq!(s, vec![3e200, 5e100, 4e80]);
}

/// Wall time of the steps of one SVD of the row-major `m x n` matrix `a` (best of
/// `reps`, microseconds): sort, QR, X, preconditioner, sweeps; for the probes of
/// jacobi_sweeps_tests (`--ignored`).
pub(crate) fn probe_steps(a: &[f64], m: usize, n: usize, reps: usize) -> [f64; 7] {
    #[target_feature(enable = "avx2")]
    unsafe fn run(ws: &mut JacobiSvd, a: &[f64], m: usize, n: usize, t: &mut [f64; 7]) {
        use std::time::Instant;
        let (amax, _) = amax_finite(a);
        let scale = 2f64.powi(-amax.log2().ceil() as i32);
        let k = m.min(n);
        let t0 = Instant::now();
        ws.sort_rows(a, m, scale);
        let t1 = Instant::now();
        ws.qr_pivoted(m);
        let t2 = Instant::now();
        ws.r_transposed(m, k);
        let x = &mut ws.x[..n * k];
        let t3 = Instant::now();
        ws.pre.apply(x, n, k);
        let t4 = Instant::now();
        let sw = sweeps(x, n, k, &mut ws.sq[..k], &mut ws.marks, ws.pre.gram(k)).unwrap();
        let t5 = Instant::now();
        // the eigen-solve of the preconditioner alone, on X^T X of the final X
        let mut g = vec![0.0; k * k];
        for j in 0..k {
            for i in j..k {
                g[j * k + i] = dot(&x[i * n..(i + 1) * n], &x[j * n..(j + 1) * n]);
            }
        }
        let mut eig = crate::linalg::symmetric::SymEigen::with_divide_and_conquer(k);
        let (mut vals, mut vecs) = (vec![0.0; k], vec![0.0; k * k]);
        let t6 = Instant::now();
        eig.solve(&g, &mut vals, Some(&mut vecs)).unwrap();
        let t7 = Instant::now();
        t[6] = sw as f64;
        let d = [t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4, t7 - t6];
        for (b, d) in t.iter_mut().zip(d) {
            *b = b.min(d.as_secs_f64() * 1e6);
        }
    }
    let mut ws = JacobiSvd::new(n);
    let mut t = [f64::INFINITY; 7];
    for _ in 0..reps {
        // SAFETY: probes run on x86_64 machines with AVX2 only
        unsafe { run(&mut ws, a, m, n, &mut t) };
    }
    t
}

impl JacobiSvd {
    /// The preconditioner of the last solve (its Gram matrix and guided sweep, for tests).
    pub(crate) fn preconditioner(&self) -> &crate::linalg::jacobi_sweeps::Preconditioner {
        &self.pre
    }

    /// The columns the sweeps start from (`X = R^T V0`, n x k column-major) for the
    /// row-major `m x n` matrix `a`, and k: the steps before the sweeps, for their tests.
    pub(crate) fn preconditioned_columns(&mut self, a: &[f64], m: usize) -> (Vec<f64>, usize) {
        let n = self.n;
        let (amax, _) = amax_finite(a);
        let scale = 2f64.powi(-amax.log2().ceil() as i32);
        let k = m.min(n);
        self.sort_rows(a, m, scale);
        self.qr_pivoted(m);
        let mut x = vec![0.0; n * k];
        for i in 0..k {
            for j in i..n {
                x[i * n + j] = self.a[j * m + i];
            }
        }
        self.pre.apply(&mut x, n, k);
        (x, k)
    }
}

/// The row sort (norms, order, scaled column-major copy) is the plain one, bit for bit:
/// each norm one sequential sum, decreasing norms with ties by index, every entry
/// scaled once (sizes not multiples of four or eight, repeated rows for ties, zero rows).
#[test]
fn sort_rows_is_the_plain_sort_bit_for_bit() {
    let mut rng = Lcg(17);
    for (m, n) in [(202, 90), (37, 13), (8, 4), (5, 3), (90, 42), (16, 7)] {
        let mut a: Vec<f64> = (0..m * n).map(|_| rng.next() * 10f64.powi((rng.next() * 8.0) as i32)).collect();
        // ties: row 3 repeats row 1 (m > 3), and a zero row
        if m > 3 {
            let (lo, hi) = a.split_at_mut(3 * n);
            hi[..n].copy_from_slice(&lo[n..2 * n]);
            a[(m - 1) * n..].fill(0.0);
        }
        let scale = 2f64.powi(-3);
        let mut ws = JacobiSvd::new(n);
        ws.sort_rows(&a, m, scale);
        let norm: Vec<f64> = (0..m).map(|i| a[i * n..(i + 1) * n].iter().fold(0.0, |s, &e| s + (e * scale) * (e * scale))).collect();
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&i, &j| norm[j].total_cmp(&norm[i]).then(i.cmp(&j)));
        assert_eq!(ws.order, order, "{m}x{n}: order");
        for (d, &src) in order.iter().enumerate() {
            for j in 0..n {
                assert_eq!(ws.a[j * m + d].to_bits(), (a[src * n + j] * scale).to_bits(), "{m}x{n}: entry ({d}, {j})");
            }
            assert_eq!(ws.rnorm[src].to_bits(), norm[src].to_bits(), "{m}x{n}: norm {src}");
        }
    }
}

/// `X = R^T` by eight rows of R at a time is the plain transpose of R's upper trapezoid.
#[test]
fn r_transposed_is_the_plain_transpose() {
    let mut rng = Lcg(23);
    for (m, n) in [(202, 90), (37, 13), (5, 9), (9, 9), (90, 42)] {
        let k = m.min(n);
        let mut ws = JacobiSvd::new(n);
        ws.a.resize(m * n, 0.0);
        ws.a[..m * n].iter_mut().for_each(|e| *e = rng.next());
        ws.x.fill(f64::NAN);
        ws.r_transposed(m, k);
        for i in 0..k {
            for j in 0..n {
                let want = if j >= i { ws.a[j * m + i] } else { 0.0 };
                assert_eq!(ws.x[i * n + j].to_bits(), want.to_bits(), "{m}x{n}: ({j}, {i})");
            }
        }
    }
}
