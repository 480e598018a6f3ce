//! Singular values (and right singular vectors) of a dense `m x n` matrix `A` with
//! high relative accuracy for row- and column-graded matrices: the preconditioned
//! one-sided Jacobi SVD of Drmac and Veselic (LAPACK's `dgejsv`, here in its basic form).
//!
//! Algorithm:
//! 1. scaling by a power of two (exact) so that `max |a_ij|` is about 1;
//! 2. the rows sorted by decreasing Euclidean norm (Cox and Higham), copied column-major;
//! 3. Householder QR with column pivoting `A P = Q R` (LAPACK `dlaqp2`, with the
//!    Drmac-Bujanovic test for recomputing the downdated column norms);
//! 4. one-sided (Hestenes) Jacobi on the columns of `X = R^T` (`n x k`, `k = min(m, n)`):
//!    cyclic sweeps over the pairs (p, q), de Rijk's pivoting (before each p the column of
//!    largest norm among p..k moves to p), a rotation whenever
//!    `|x_p . x_q| > tol ||x_p|| ||x_q||` with `tol = sqrt(n) eps`, stopping after a sweep
//!    without rotation. Then `X J = U S` with orthogonal columns, and since
//!    `A P = Q R = Q J S^T U^T`, the singular values of `A` are the column norms of `X J`
//!    and its right singular vectors are `P U`: no rotation is accumulated.
//!
//! Accuracy (Demmel-Veselic 1992, Drmac 1997, Drmac-Veselic 2008): write `A = D1 C D2`
//! with `D1`, `D2` diagonal and `C` of full column rank. The QR step is backward stable
//! row-wise (sorted rows, pivoted columns) and column-wise, Jacobi on `X` is backward
//! stable column-wise, so the computed singular values satisfy
//! `|sigma~_i - sigma_i| <= c n eps kappa(C) sigma_i` (c a modest constant, kappa the
//! 2-norm condition number) however large the spread of `D1` and `D2`. A solver
//! that forms `A^T A`, or any normwise backward stable SVD, only guarantees
//! `eps sigma_max` absolutely. When `A` has a null space, the computed singular
//! values of the null directions are of order `eps sigma_max` (not 0) and the others keep
//! their relative accuracy; telling them apart is the caller's business (structure).
//! The right singular vectors are orthonormal to about `n eps`; each is accurate to
//! about `n eps kappa(C)` divided by its relative gap to the other singular values.
//!
//! Range: entries below `1e-150` times the largest are lost to underflow of their squares.
//!
//! A [`JacobiSvd`] owns every buffer (rows up to a capacity that grows only when a
//! larger matrix is given), so repeated solves do not allocate.

use crate::error::SolveError;

/// At most this many Jacobi sweeps (about 5 to 10 are typical after the QR step).
pub const MAX_SWEEPS: usize = 40;

/// Reusable buffers of the Jacobi SVD of matrices with `n` columns.
pub struct JacobiSvd {
    n: usize,
    /// the sorted, scaled matrix and then its QR factor in the upper triangle, column-major, `cap x n`
    a: Vec<f64>,
    cap: usize,
    /// `X = R^T`, column-major `n x n` (the first `k` columns used)
    x: Vec<f64>,
    /// column permutation of the QR: column j of `A P` is column `perm[j]` of `A`
    perm: Vec<usize>,
    /// row order (sorting) and row norms
    order: Vec<usize>,
    rnorm: Vec<f64>,
    /// partial and reference column norms of the QR
    cn: Vec<f64>,
    cn0: Vec<f64>,
    /// squared column norms of X during Jacobi
    sq: Vec<f64>,
}

/// What a solve did, for tests and diagnostics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SvdInfo {
    /// Jacobi sweeps, the last one without rotation included
    pub sweeps: usize,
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
            perm: vec![0; n],
            order: Vec::with_capacity(cap),
            rnorm: vec![0.0; cap],
            cn: vec![0.0; n],
            cn0: vec![0.0; n],
            sq: vec![0.0; n],
        }
    }

    pub fn n(&self) -> usize {
        self.n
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

    fn solve(&mut self, a: &[f64], m: usize, sigma: &mut [f64], v: Option<&mut [f64]>) -> Result<SvdInfo, SolveError> {
        let n = self.n;
        check_len("a", a.len(), m * n)?;
        check_len("sigma", sigma.len(), n)?;
        if let Some(v) = v.as_deref() {
            check_len("v", v.len(), n * n)?;
        }
        let mut amax = 0.0f64;
        for &e in a {
            if !e.is_finite() {
                return Err(SolveError::NonFinite { what: "the matrix of the Jacobi SVD".into() });
            }
            amax = amax.max(e.abs());
        }
        sigma.fill(0.0);
        if n == 0 {
            return Ok(SvdInfo { sweeps: 0 });
        }
        let k = m.min(n);
        if amax == 0.0 || k == 0 {
            if let Some(v) = v {
                identity(v, n);
            }
            return Ok(SvdInfo { sweeps: 0 });
        }
        // a power of two near 1/amax: exact scaling, squares far from overflow
        let scale = 2f64.powi(-amax.log2().ceil() as i32);
        self.sort_rows(a, m, scale);
        self.qr_pivoted(m);
        // X = R^T: column i of X is row i of R
        let x = &mut self.x;
        x.fill(0.0);
        for i in 0..k {
            for j in i..n {
                x[i * n + j] = self.a[j * m + i];
            }
        }
        let sweeps = jacobi(&mut self.x, n, k, &mut self.sq)?;
        // sigma = exact column norms, then sorted descending with the columns
        for j in 0..k {
            let c = &self.x[j * n..(j + 1) * n];
            self.sq[j] = dot(c, c);
        }
        sort_desc(&mut self.sq[..k], &mut self.x, n);
        for j in 0..k {
            sigma[j] = self.sq[j].sqrt() / scale;
        }
        if let Some(v) = v {
            let mut filled = 0;
            for j in 0..k {
                let s = self.sq[j].sqrt();
                if s == 0.0 {
                    break;
                }
                let col = &self.x[j * n..(j + 1) * n];
                let out = &mut v[j * n..(j + 1) * n];
                for (r, &e) in col.iter().enumerate() {
                    out[self.perm[r]] = e / s;
                }
                filled = j + 1;
            }
            complete_basis(v, n, filled);
        }
        Ok(SvdInfo { sweeps })
    }

    /// Row norms, the order by decreasing norm, and the scaled sorted copy (column-major).
    fn sort_rows(&mut self, a: &[f64], m: usize, scale: f64) {
        let n = self.n;
        if m > self.cap {
            self.cap = m;
            self.a.resize(m * n, 0.0);
            self.rnorm.resize(m, 0.0);
            self.order.reserve(m);
        }
        for i in 0..m {
            let row = &a[i * n..(i + 1) * n];
            let s: f64 = row.iter().map(|&e| (e * scale) * (e * scale)).sum();
            self.rnorm[i] = s;
        }
        self.order.clear();
        self.order.extend(0..m);
        let rn = &self.rnorm;
        // stable in ties, so the result does not depend on the sort's internals
        self.order.sort_unstable_by(|&i, &j| rn[j].total_cmp(&rn[i]).then(i.cmp(&j)));
        for (dst, &src) in self.order.iter().enumerate() {
            let row = &a[src * n..(src + 1) * n];
            for (j, &e) in row.iter().enumerate() {
                self.a[j * m + dst] = e * scale;
            }
        }
    }

    /// Householder QR with column pivoting of the `m x n` column-major `self.a` (lda = m):
    /// R in the upper triangle, the permutation in `self.perm`.
    fn qr_pivoted(&mut self, m: usize) {
        let n = self.n;
        let a = &mut self.a[..m * n];
        let tol3z = f64::EPSILON.sqrt();
        for j in 0..n {
            self.perm[j] = j;
            let c = &a[j * m..(j + 1) * m];
            self.cn[j] = dot(c, c).sqrt();
            self.cn0[j] = self.cn[j];
        }
        for i in 0..m.min(n) {
            let mut pvt = i;
            for j in i + 1..n {
                if self.cn[j] > self.cn[pvt] {
                    pvt = j;
                }
            }
            if pvt != i {
                for r in 0..m {
                    a.swap(pvt * m + r, i * m + r);
                }
                self.perm.swap(pvt, i);
                self.cn.swap(pvt, i);
                self.cn0.swap(pvt, i);
            }
            if self.cn[i] == 0.0 {
                // the trailing block is exactly zero: R's remaining rows are zero
                for j in i..n {
                    for r in i..m {
                        a[j * m + r] = 0.0;
                    }
                }
                break;
            }
            // reflector H = I - tau v v^T with v = (1, a[i+1..m, i]) and H x = beta e_1
            let (left, right) = a.split_at_mut((i + 1) * m);
            let col = &mut left[i * m + i..(i + 1) * m];
            let alpha = col[0];
            let xnorm = dot(&col[1..], &col[1..]).sqrt();
            let tau = if xnorm == 0.0 {
                0.0
            } else {
                let beta = -alpha.signum() * alpha.hypot(xnorm);
                let inv = 1.0 / (alpha - beta);
                col[1..].iter_mut().for_each(|e| *e *= inv);
                col[0] = beta;
                (beta - alpha) / beta
            };
            if tau != 0.0 {
                let v = &col[1..];
                for j in 0..n - i - 1 {
                    let c = &mut right[j * m + i..(j + 1) * m];
                    let w = tau * (c[0] + dot(v, &c[1..]));
                    c[0] -= w;
                    axpy(-w, v, &mut c[1..]);
                }
            }
            // downdate the column norms (dlaqp2), recomputing when cancellation threatens
            for j in i + 1..n {
                if self.cn[j] == 0.0 {
                    continue;
                }
                let c = &a[j * m..(j + 1) * m];
                let t = (c[i].abs() / self.cn[j]).powi(2);
                let t = (1.0 - t).max(0.0);
                let t2 = t * (self.cn[j] / self.cn0[j]).powi(2);
                if t2 <= tol3z {
                    let tail = &c[i + 1..];
                    self.cn[j] = dot(tail, tail).sqrt();
                    self.cn0[j] = self.cn[j];
                } else {
                    self.cn[j] *= t.sqrt();
                }
            }
        }
    }
}

/// One-sided Jacobi on the `k` columns (length `n`) of `x` (column-major); `sq` receives
/// squared column norms. Returns the number of sweeps.
fn jacobi(x: &mut [f64], n: usize, k: usize, sq: &mut [f64]) -> Result<usize, SolveError> {
    let tol = (n as f64).sqrt() * f64::EPSILON;
    for j in 0..k {
        let c = &x[j * n..(j + 1) * n];
        sq[j] = dot(c, c);
    }
    for sweep in 1..=MAX_SWEEPS {
        let mut rotated = false;
        for p in 0..k.saturating_sub(1) {
            // de Rijk: the largest remaining column first
            let mut big = p;
            for q in p + 1..k {
                if sq[q] > sq[big] {
                    big = q;
                }
            }
            if big != p {
                let (lo, hi) = x.split_at_mut(big * n);
                lo[p * n..(p + 1) * n].swap_with_slice(&mut hi[..n]);
                sq.swap(p, big);
            }
            if sq[p] == 0.0 {
                break; // every remaining column is zero
            }
            for q in p + 1..k {
                if sq[q] == 0.0 {
                    continue;
                }
                let (lo, hi) = x.split_at_mut(q * n);
                let xp = &mut lo[p * n..(p + 1) * n];
                let xq = &mut hi[..n];
                let g = dot(xp, xq);
                let (alpha, beta) = (sq[p], sq[q]);
                if g.abs() <= tol * alpha.sqrt() * beta.sqrt() {
                    continue;
                }
                rotated = true;
                // the smaller rotation annihilating x_p . x_q (Hestenes / Rutishauser)
                let zeta = (beta - alpha) / (2.0 * g);
                let t = if zeta.abs() > 1e150 {
                    0.5 / zeta
                } else {
                    zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt())
                };
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                rotate(xp, xq, c, s);
                // the growing norm by the update formula (no cancellation: t g > 0 for
                // the larger column), the other one recomputed
                if alpha >= beta {
                    sq[p] = alpha - t * g;
                    sq[q] = dot(xq, xq);
                } else {
                    sq[q] = beta + t * g;
                    sq[p] = dot(xp, xp);
                }
            }
        }
        if !rotated {
            return Ok(sweep);
        }
    }
    Err(SolveError::Eigen(format!("one-sided Jacobi did not converge in {MAX_SWEEPS} sweeps")))
}

/// x_p <- c x_p - s x_q, x_q <- s x_p + c x_q.
#[inline]
fn rotate(xp: &mut [f64], xq: &mut [f64], c: f64, s: f64) {
    for (a, b) in xp.iter_mut().zip(xq.iter_mut()) {
        let (u, w) = (*a, *b);
        *a = c * u - s * w;
        *b = s * u + c * w;
    }
}

/// Dot product with four accumulators (vectorizes without reassociation by the compiler).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    let mut acc = [0.0; 4];
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

#[inline]
fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (b, &a) in y.iter_mut().zip(x) {
        *b += alpha * a;
    }
}

/// Insertion sort of `sq` descending, moving the columns (length n) of `x` alike.
fn sort_desc(sq: &mut [f64], x: &mut [f64], n: usize) {
    for i in 1..sq.len() {
        let mut j = i;
        while j > 0 && sq[j - 1] < sq[j] {
            sq.swap(j - 1, j);
            let (lo, hi) = x.split_at_mut(j * n);
            lo[(j - 1) * n..].swap_with_slice(&mut hi[..n]);
            j -= 1;
        }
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

fn check_len(what: &str, got: usize, want: usize) -> Result<(), SolveError> {
    if got == want {
        Ok(())
    } else {
        Err(SolveError::InvalidInput(format!("{what}: expected length {want}, got {got}")))
    }
}

#[cfg(test)]
#[path = "jacobi_tests.rs"]
mod tests;
