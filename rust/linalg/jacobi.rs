//! Singular values (and right singular vectors) of a dense `m x n` matrix `A` with
//! high relative accuracy for row- and column-graded matrices: the preconditioned
//! one-sided Jacobi SVD of Drmac and Veselic (LAPACK's `dgejsv`, here in its basic form).
//!
//! Algorithm:
//! 1. scaling by a power of two (exact) so that `max |a_ij|` is about 1;
//! 2. the rows sorted by decreasing Euclidean norm (Cox and Higham), copied column-major
//!    (the norms eight rows at a time, one sequential sum per row; one integer key per
//!    row for the sort; the copy by 4 x 4 transposes);
//! 3. Householder QR with column pivoting `A P = Q R`, blocked as LAPACK `dgeqp3` /
//!    `dlaqps` (panels of [`crate::linalg::jacobi_qr::NB`] columns, the trailing update
//!    one matrix product; the Drmac-Bujanovic test for recomputing the downdated column
//!    norms), in [`crate::linalg::jacobi_qr`];
//! 4. preconditioning of `X = R^T` (`n x k`, `k = min(m, n)`): `X <- X V0`, `V0` the
//!    eigenvectors of `X^T X = R R^T` from the fast dense symmetric solver, so that the
//!    columns are orthogonal to the resolution of that solve before any rotation (`V0 = I`
//!    above its size limit, when it declines, or when the columns of `X` are orthogonal
//!    already). It takes the place of dgejsv's further QR factorizations of `R^T`
//!    (which only speed up the convergence of the sweeps) and does more: a gear factor
//!    needs two or three sweeps, one of them with rotations, instead of five to seven;
//!    then one sweep of the tiny rotations that `V0` leaves, their angles all read off
//!    one Gram matrix of `X V0`, and the Gram matrix after it as the first sweep's
//!    tests (the guided sweep and seed of [`crate::linalg::jacobi_sweeps`]);
//! 5. one-sided (Hestenes) Jacobi on the columns of `X V0`: cyclic sweeps over the pairs
//!    (p, q) with de Rijk's pivoting, a rotation whenever
//!    `|x_p . x_q| > tol ||x_p|| ||x_q||` with `tol = sqrt(n) eps`, stopping after a sweep
//!    without rotation (steps 4 and 5 in [`crate::linalg::jacobi_sweeps`], which states
//!    why step 4 keeps the accuracy below). Then `X V0 J = U S` (`J` the rotations, never
//!    formed) with orthogonal columns, so `A P = Q R = (Q V0 J) S U^T`: the singular values
//!    of `A` are the column norms and its right singular vectors `P U`, the normalized
//!    columns (dgejsv's path for almost orthogonal columns, `dgesvj` with `jobu = 'U'` on
//!    `R^T`). The values-only and the vectors paths run the same steps, so their values
//!    are the same bits; the vectors cost one normalization more.
//!
//! Accuracy (Demmel-Veselic 1992, Drmac 1997, Drmac-Veselic 2008): write `A = D1 C D2`
//! with `D1`, `D2` diagonal and `C` of full column rank. The QR step is backward stable
//! row-wise (sorted rows, pivoted columns) and the Jacobi step on `X`, preconditioner
//! included, row-wise, so the computed singular values satisfy
//! `|sigma~_i - sigma_i| <= c n eps kappa(C) sigma_i` (c a modest constant, kappa the
//! 2-norm condition number) however large the spread of `D1` and `D2`. A solver
//! that forms `A^T A`, or any normwise backward stable SVD, only guarantees
//! `eps sigma_max` absolutely. When `A` has a null space, the computed singular
//! values of the null directions are of order `eps sigma_max` (not 0) and the others keep
//! their relative accuracy; telling them apart is the caller's business (structure).
//! The right singular vectors are orthonormal to about `sqrt(n) eps` (the sweeps' stopping
//! test on the columns); each is accurate to about `n eps kappa(C)` divided by its
//! relative gap to the other singular values (the left singular vectors of a one-sided
//! Jacobi are as accurate as the right ones: the computed `U S` is the exact rotation of
//! a row-wise perturbed `X`).
//!
//! Range: entries below `1e-150` times the largest are lost to underflow of their squares.
//!
//! Reproducibility: the QR, the products of the preconditioner
//! ([`crate::linalg::jacobi_gemm`]: each entry one sequential sum) and the sweeps use no
//! FMA (the same bits with or without AVX2); `V0` comes from a solver compiled per instruction set, so the bits
//! are those of one machine (the values agree across machines to the bound).
//!
//! A [`JacobiSvd`] owns every buffer (rows up to a capacity that grows only when a
//! larger matrix is given), so repeated solves do not allocate.

use crate::error::SolveError;
use crate::linalg::eigen::amax_finite;
pub(crate) use crate::linalg::jacobi_kernels::{axpy, dot};
use crate::linalg::jacobi_qr::{qr_pivoted, QrBuffers};
use crate::linalg::jacobi_sweeps::{sort_desc, sweeps, Preconditioner, SweepMarks};

/// Reusable buffers of the Jacobi SVD of matrices with `n` columns.
pub struct JacobiSvd {
    n: usize,
    /// the sorted, scaled matrix and then its QR factor in the upper triangle, column-major, `cap x n`
    a: Vec<f64>,
    cap: usize,
    /// `X = R^T V0` (n x k, column-major) and a scratch column
    x: Vec<f64>,
    w: Vec<f64>,
    /// column permutation of the QR: column j of `A P` is column `perm[j]` of `A`
    perm: Vec<usize>,
    /// row order (sorting), its sort keys and the row norms
    order: Vec<usize>,
    keys: Vec<u128>,
    rnorm: Vec<f64>,
    /// partial and reference column norms of the QR
    cn: Vec<f64>,
    cn0: Vec<f64>,
    /// squared column norms of X during Jacobi
    sq: Vec<f64>,
    /// `V0` (step 4) and its buffers
    pre: Preconditioner,
    /// what the sweeps know of the pairs of columns
    marks: SweepMarks,
    /// the blocked QR's panel
    qr: QrBuffers,
}

/// What a solve did, for tests and diagnostics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SvdInfo {
    /// Jacobi sweeps, the last one without rotation included
    pub sweeps: usize,
    /// whether the columns were preconditioned by the eigenvectors of `X^T X` (false:
    /// `V0 = I`, the plain dgejsv path)
    pub preconditioned: bool,
}

impl JacobiSvd {
    /// Workspace for matrices with `n` columns (and, without reallocation, up to `2 n` rows).
    pub fn new(n: usize) -> Self {
        let cap = 2 * n;
        JacobiSvd {
            n,
            a: vec![0.0; cap * n],
            cap,
            x: vec![0.0; n * n],
            w: vec![0.0; n],
            perm: vec![0; n],
            order: Vec::with_capacity(cap),
            keys: Vec::with_capacity(cap),
            rnorm: vec![0.0; cap],
            cn: vec![0.0; n],
            cn0: vec![0.0; n],
            sq: vec![0.0; n],
            pre: Preconditioner::new(),
            marks: SweepMarks::new(),
            qr: QrBuffers::new(),
        }
    }

    /// Whether the Jacobi step starts from `X V0` (the default, `true`) or from `X`
    /// itself (`V0 = I`, the plain dgejsv path: for comparisons and tests). Both give the
    /// singular values to the same bound; the preconditioned path in fewer sweeps.
    pub fn set_preconditioning(&mut self, on: bool) {
        self.pre.enabled = on;
    }

    /// Singular values of the row-major `m x n` matrix `a`, descending, into `sigma` (n;
    /// entries past `min(m, n)` are 0).
    pub fn values(&mut self, a: &[f64], m: usize, sigma: &mut [f64]) -> Result<SvdInfo, SolveError> {
        self.solve(a, m, sigma, None)
    }

    /// [`JacobiSvd::values`] plus the right singular vectors into `v` (n x n, column-major,
    /// column j belongs to `sigma[j]`, orthonormal). Columns of singular value exactly 0
    /// (beyond the rank of the QR factor) complete the basis. The values are
    /// bit-identical to those of [`JacobiSvd::values`].
    pub fn with_vectors(&mut self, a: &[f64], m: usize, sigma: &mut [f64], v: &mut [f64]) -> Result<SvdInfo, SolveError> {
        self.solve(a, m, sigma, Some(v))
    }

    /// Numerical rank and a condition bound of the row-major `m x n` matrix `a` from the
    /// same sorted-row pivoted QR `A P = Q R`: `rank` = the number of `|r_ii|` above
    /// `tol * |r_11|`, and `kappa >= sigma_1(A) / sigma_rank(A)` computed as
    /// `||A||_F ||R11^-1||_F` (`R11` the leading `rank x rank` block: `sigma_rank(A) >=
    /// sigma_min(R11)` up to the size of the discarded block, and the Frobenius norms
    /// overestimate by at most `sqrt(rank) sqrt(n)`). For a rank gap as wide as that of a
    /// structural null space (`|r_ii|` of order eps beyond the rank) this is reliable.
    pub fn rank_and_condition(&mut self, a: &[f64], m: usize, tol: f64) -> Result<(usize, f64), SolveError> {
        check_len("a", a.len(), m * self.n)?;
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the feature was detected at run time.
            return unsafe { self.rank_avx2(a, m, tol) };
        }
        self.rank_core(a, m, tol)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn rank_avx2(&mut self, a: &[f64], m: usize, tol: f64) -> Result<(usize, f64), SolveError> {
        self.rank_core(a, m, tol)
    }

    #[inline(always)]
    fn rank_core(&mut self, a: &[f64], m: usize, tol: f64) -> Result<(usize, f64), SolveError> {
        let n = self.n;
        let (amax, finite) = amax_finite(a);
        if !finite {
            return Err(SolveError::NonFinite { what: "the matrix of the rank-revealing QR".into() });
        }
        let k = m.min(n);
        if amax == 0.0 || k == 0 {
            return Ok((0, 1.0));
        }
        let scale = 2f64.powi(-amax.log2().ceil() as i32);
        self.sort_rows(a, m, scale);
        let frob = self.a[..m * n].iter().map(|e| e * e).sum::<f64>().sqrt();
        self.qr_pivoted(m);
        let r = &self.a[..m * n];
        let r11 = r[0].abs();
        let rank = (0..k).take_while(|&i| r[i * m + i].abs() > tol * r11).count();
        // ||R11^-1||_F by back substitution, one column of the inverse at a time
        let z = &mut self.w;
        let mut inv2 = 0.0;
        for j in 0..rank {
            z[..rank].fill(0.0);
            z[j] = 1.0;
            for i in (0..=j).rev() {
                let mut t = z[i];
                for c in i + 1..=j {
                    t -= r[c * m + i] * z[c];
                }
                z[i] = t / r[i * m + i];
            }
            inv2 += z[..=j].iter().map(|x| x * x).sum::<f64>();
        }
        Ok((rank, if rank == 0 { 1.0 } else { frob * inv2.sqrt() }))
    }

    /// Checks, then the core compiled for AVX2 when the CPU has it (no FMA: the same
    /// bits either way).
    fn solve(&mut self, a: &[f64], m: usize, sigma: &mut [f64], v: Option<&mut [f64]>) -> Result<SvdInfo, SolveError> {
        let n = self.n;
        check_len("a", a.len(), m * n)?;
        check_len("sigma", sigma.len(), n)?;
        if let Some(v) = v.as_deref() {
            check_len("v", v.len(), n * n)?;
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the feature was detected at run time.
            return unsafe { self.solve_avx2(a, m, sigma, v) };
        }
        self.solve_core(a, m, sigma, v)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn solve_avx2(&mut self, a: &[f64], m: usize, sigma: &mut [f64], v: Option<&mut [f64]>) -> Result<SvdInfo, SolveError> {
        self.solve_core(a, m, sigma, v)
    }

    #[inline(always)]
    fn solve_core(&mut self, a: &[f64], m: usize, sigma: &mut [f64], v: Option<&mut [f64]>) -> Result<SvdInfo, SolveError> {
        let n = self.n;
        let (amax, finite) = amax_finite(a);
        if !finite {
            return Err(SolveError::NonFinite { what: "the matrix of the Jacobi SVD".into() });
        }
        sigma.fill(0.0);
        if n == 0 {
            return Ok(SvdInfo { sweeps: 0, preconditioned: false });
        }
        let k = m.min(n);
        if amax == 0.0 || k == 0 {
            if let Some(v) = v {
                identity(v, n);
            }
            return Ok(SvdInfo { sweeps: 0, preconditioned: false });
        }
        // a power of two near 1/amax: exact scaling, squares far from overflow
        let scale = 2f64.powi(-amax.log2().ceil() as i32);
        self.sort_rows(a, m, scale);
        self.qr_pivoted(m);
        self.r_transposed(m, k);
        let x = &mut self.x[..n * k];
        // X <- X V0 (or V0 = I), the same in both paths; then the sweeps
        let preconditioned = self.pre.apply(x, n, k);
        let sweeps = sweeps(x, n, k, &mut self.sq[..k], &mut self.marks, self.pre.gram(k))?;
        // sigma = exact column norms, then sorted descending with the columns
        for j in 0..k {
            let c = &x[j * n..(j + 1) * n];
            self.sq[j] = dot(c, c);
        }
        sort_desc(&mut self.sq[..k], x, n);
        for (s, &sq) in sigma[..k].iter_mut().zip(&self.sq[..k]) {
            *s = sq.sqrt() / scale;
        }
        if let Some(v) = v {
            // R^T V0 J = U S and A P = Q R = Q (U S (V0 J)^T)^T = (Q V0 J) S U^T: the
            // right singular vectors are P U, the normalized columns
            let filled = self.sq[..k].iter().take_while(|&&s| s > 0.0).count();
            for j in 0..filled {
                let norm = self.sq[j].sqrt();
                let out = &mut v[j * n..(j + 1) * n];
                // permuted, then divided in place (vector divisions: the same quotients
                // as one at a time)
                for (r, &e) in x[j * n..(j + 1) * n].iter().enumerate() {
                    out[self.perm[r]] = e;
                }
                out.iter_mut().for_each(|o| *o /= norm);
            }
            complete_basis(v, n, filled);
        }
        Ok(SvdInfo { sweeps, preconditioned })
    }

    /// Row norms, the order by decreasing norm, and the scaled sorted copy (column-major).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // j: the column, the same entry of four or eight rows
    fn sort_rows(&mut self, a: &[f64], m: usize, scale: f64) {
        let n = self.n;
        if m > self.cap {
            self.cap = m;
            self.a.resize(m * n, 0.0);
            self.rnorm.resize(m, 0.0);
            self.order.reserve(m);
        }
        // each norm one sequential sum of the scaled squares; eight rows at a time (with
        // AVX2 two vectors of four rows, each lane one row's sum), so that several
        // addition chains are in flight (the same bits as one row at a time)
        let mut body = 0;
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the feature was detected at run time; `a` holds m rows of n.
            body = unsafe { avx2::row_norms(a, m, n, scale, &mut self.rnorm[..m]) };
        }
        let quads = body + (m - body) / 4 * 4;
        for i in (body..quads).step_by(4) {
            let rows: [&[f64]; 4] = std::array::from_fn(|r| &a[(i + r) * n..(i + r + 1) * n]);
            let mut s = [0.0f64; 4];
            for j in 0..n {
                for r in 0..4 {
                    let e = rows[r][j] * scale;
                    s[r] += e * e;
                }
            }
            self.rnorm[i..i + 4].copy_from_slice(&s);
        }
        for i in quads..m {
            let row = &a[i * n..(i + 1) * n];
            let s: f64 = row.iter().map(|&e| (e * scale) * (e * scale)).sum();
            self.rnorm[i] = s;
        }
        // by decreasing norm, ties by index, so the result does not depend on the sort's
        // internals: the norms are non-negative and not NaN, so their bits order them as
        // their values do, and one integer key (complemented bits, then the index) sorts
        // them in that order
        self.keys.clear();
        self.keys.extend(self.rnorm[..m].iter().enumerate().map(|(i, r)| (u128::from(!r.to_bits()) << 64) | i as u128));
        self.keys.sort_unstable();
        self.order.clear();
        self.order.extend(self.keys.iter().map(|&k| k as u64 as usize));
        // the copy eight sorted rows at a time: eight adjacent entries of every column
        // (with AVX2 four columns of four rows per 4 x 4 transpose)
        let body = m - m % 8;
        for d0 in (0..body).step_by(8) {
            let rows: [&[f64]; 8] = std::array::from_fn(|r| &a[self.order[d0 + r] * n..(self.order[d0 + r] + 1) * n]);
            let mut j0 = 0;
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the feature was detected at run time; every row has n entries
                // and self.a holds m x n.
                j0 = unsafe { avx2::copy_rows8(rows, n, scale, &mut self.a[..m * n], m, d0) };
            }
            for j in j0..n {
                let col = &mut self.a[j * m + d0..j * m + d0 + 8];
                for r in 0..8 {
                    col[r] = rows[r][j] * scale;
                }
            }
        }
        for dst in body..m {
            let src = self.order[dst];
            let row = &a[src * n..(src + 1) * n];
            for (j, &e) in row.iter().enumerate() {
                self.a[j * m + dst] = e * scale;
            }
        }
    }

    /// `X = R^T` (n x k) into `self.x`: column i of X is row i of R (zero above row i),
    /// eight rows of R at a time (each column of R read as eight adjacent entries).
    #[inline(always)]
    fn r_transposed(&mut self, m: usize, k: usize) {
        let n = self.n;
        let (x, a) = (&mut self.x[..n * k], &self.a[..m * n]);
        x.fill(0.0);
        for i0 in (0..k).step_by(8) {
            let ie = (i0 + 8).min(k);
            for j in i0..n {
                let col = &a[j * m..j * m + m];
                for i in i0..ie.min(j + 1) {
                    x[i * n + j] = col[i];
                }
            }
        }
    }

    /// Householder QR with column pivoting of the `m x n` column-major `self.a` (lda = m):
    /// R in the upper triangle, the permutation in `self.perm` ([`crate::linalg::jacobi_qr`]).
    #[inline(always)]
    fn qr_pivoted(&mut self, m: usize) {
        qr_pivoted(&mut self.a[..m * self.n], m, self.n, &mut self.perm, &mut self.cn, &mut self.cn0, &mut self.qr);
    }
}

/// The row kernels of [`JacobiSvd::sort_rows`] in AVX2 vectors (no FMA; each operation
/// the scalar one, so the same bits).
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    /// `[r0[c], r1[c], r2[c], r3[c]]` for c = 0..4 (a 4 x 4 transpose).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn transpose4(r: [__m256d; 4]) -> [__m256d; 4] {
        let t0 = _mm256_unpacklo_pd(r[0], r[1]);
        let t1 = _mm256_unpackhi_pd(r[0], r[1]);
        let t2 = _mm256_unpacklo_pd(r[2], r[3]);
        let t3 = _mm256_unpackhi_pd(r[2], r[3]);
        [_mm256_permute2f128_pd::<0x20>(t0, t2), _mm256_permute2f128_pd::<0x20>(t1, t3), _mm256_permute2f128_pd::<0x31>(t0, t2), _mm256_permute2f128_pd::<0x31>(t1, t3)]
    }

    /// `norm[i] = sum_j (a[i n + j] scale)^2` (j ascending, one sequential sum per row)
    /// for the rows of the first multiple of eight; returns how many.
    /// SAFETY: AVX2 present; `a` holds m rows of n, `norm` m entries.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn row_norms(a: &[f64], m: usize, n: usize, scale: f64, norm: &mut [f64]) -> usize {
        assert!(a.len() >= m * n && norm.len() >= m);
        let body = m - m % 8;
        let full = n - n % 4;
        let sc = _mm256_set1_pd(scale);
        let p = a.as_ptr();
        for i in (0..body).step_by(8) {
            let mut acc = [_mm256_setzero_pd(); 2];
            let mut j = 0;
            while j < full {
                for (g, acc) in acc.iter_mut().enumerate() {
                    let mut r = [_mm256_setzero_pd(); 4];
                    for (q, r) in r.iter_mut().enumerate() {
                        let e = _mm256_mul_pd(_mm256_loadu_pd(p.add((i + 4 * g + q) * n + j)), sc);
                        *r = _mm256_mul_pd(e, e);
                    }
                    for c in transpose4(r) {
                        *acc = _mm256_add_pd(*acc, c);
                    }
                }
                j += 4;
            }
            let mut s = [0.0f64; 8];
            _mm256_storeu_pd(s.as_mut_ptr(), acc[0]);
            _mm256_storeu_pd(s.as_mut_ptr().add(4), acc[1]);
            for (r, s) in s.iter_mut().enumerate() {
                for &e in &a[(i + r) * n + full..(i + r + 1) * n] {
                    let e = e * scale;
                    *s += e * e;
                }
            }
            norm[i..i + 8].copy_from_slice(&s);
        }
        body
    }

    /// Columns `0..` (a multiple of four) of the eight rows `rows` (n entries each),
    /// times `scale`, into rows `d0..d0 + 8` of the column-major `out` (`ld` rows);
    /// returns the columns done.
    /// SAFETY: AVX2 present; every row holds n entries, `out` holds n columns of `ld`
    /// and `d0 + 8 <= ld`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn copy_rows8(rows: [&[f64]; 8], n: usize, scale: f64, out: &mut [f64], ld: usize, d0: usize) -> usize {
        assert!(rows.iter().all(|r| r.len() >= n) && out.len() >= ld * n && d0 + 8 <= ld);
        let full = n - n % 4;
        let sc = _mm256_set1_pd(scale);
        let po = out.as_mut_ptr();
        let mut j = 0;
        while j < full {
            for g in 0..2 {
                let mut r = [_mm256_setzero_pd(); 4];
                for (q, r) in r.iter_mut().enumerate() {
                    *r = _mm256_mul_pd(_mm256_loadu_pd(rows[4 * g + q].as_ptr().add(j)), sc);
                }
                for (c, v) in transpose4(r).into_iter().enumerate() {
                    _mm256_storeu_pd(po.add((j + c) * ld + d0 + 4 * g), v);
                }
            }
            j += 4;
        }
        full
    }
}

fn identity(v: &mut [f64], n: usize) {
    v.fill(0.0);
    for i in 0..n {
        v[i * n + i] = 1.0;
    }
}

/// Columns `filled..n` of `v` (n x n column-major) become an orthonormal completion of
/// the orthonormal columns `0..filled`: each new column is the unit vector with the
/// largest component outside the columns so far (at least `1/sqrt(n)`), orthogonalized
/// twice against them (Gram-Schmidt) and normalized.
pub(crate) fn complete_basis(v: &mut [f64], n: usize, filled: usize) {
    for j in filled..n {
        let (done, rest) = v.split_at_mut(j * n);
        let mut best = (0, f64::NEG_INFINITY);
        for i in 0..n {
            let outside = 1.0 - done.chunks_exact(n).map(|d| d[i] * d[i]).sum::<f64>();
            if outside > best.1 {
                best = (i, outside);
            }
        }
        let c = &mut rest[..n];
        c.fill(0.0);
        c[best.0] = 1.0;
        for _ in 0..2 {
            for d in done.chunks_exact(n) {
                let h = dot(d, c);
                axpy(-h, d, c);
            }
        }
        let norm = dot(c, c).sqrt();
        c.iter_mut().for_each(|x| *x /= norm);
    }
}

/// `Ok` when a buffer `what` has the length `want`, else an error naming it.
pub(crate) fn check_len(what: &str, got: usize, want: usize) -> Result<(), SolveError> {
    if got == want {
        Ok(())
    } else {
        Err(SolveError::InvalidInput(format!("{what}: expected length {want}, got {got}")))
    }
}

#[cfg(test)]
#[path = "jacobi_tests.rs"]
pub(crate) mod tests;
