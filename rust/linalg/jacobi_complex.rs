//! Singular values (and right singular vectors) of a dense complex `m x n` matrix `C`
//! with high relative accuracy for row- and column-graded matrices: the complex
//! counterpart of [`crate::linalg::jacobi`] (the preconditioned one-sided Jacobi SVD of
//! Drmac and Veselic, LAPACK's `zgejsv` in its basic form), for the Hermitian
//! translational-tilting problem of tuned gears (`C^H C = A + iB`, whose real form
//! `[[A, -B], [B, A]]` has every eigenvalue double: one complex singular value is one
//! double eigenvalue, with its multiplicity exact by construction).
//!
//! Algorithm:
//! 1. scaling by a power of two (exact) so that `max(|re c_ij|, |im c_ij|)` is about 1;
//! 2. the rows sorted by decreasing Euclidean norm (ties by index), copied column-major;
//! 3. complex Householder QR with column pivoting `C P = Q R` (LAPACK `zgeqp3`
//!    unblocked: at step j the remaining column of largest norm over rows j..m, the
//!    norms recomputed exactly at every step, first index on ties; reflectors as
//!    `zlarfg`, `R` with a real diagonal, `H^H` applied as `zlarf` with `conj(tau)`);
//! 4. preconditioning of `X = R^H` (`n x k`, `k = min(m, n)`): `X <- X V0`, `V0` the
//!    eigenvectors of the Hermitian `X^H X = R R^H` from the crate's small Hermitian
//!    solver ([`HermEigen`], `zhetd2` and implicit QL/QR), by decreasing eigenvalue; `V0 = I`
//!    when the columns of `X` are orthogonal to the sweeps' tolerance already or the
//!    solver does not converge. As in the real SVD this only speeds the sweeps up
//!    (the accuracy argument of [`crate::linalg::jacobi_sweeps`] holds word for word:
//!    row `i` of the product is the row `x_i` of `X` times `V0`, its error `O(k eps)
//!    ||x_i||`, and `V0` is unitary to `O(k eps)`);
//! 5. one-sided (Hestenes) Jacobi on the columns of `X V0`: cyclic sweeps over the pairs
//!    (p, q) with de Rijk's pivoting (before each p the column of largest norm among
//!    p..k moves to p), a rotation whenever `|x_p^H x_q| > tol ||x_p|| ||x_q||` with
//!    `tol = sqrt(2n) eps` (the real SVD's tolerance for the 2n real entries), stopping after a sweep without rotation. With
//!    `g = x_p^H x_q = |g| e^(i phi)` the rotation is the real Rutishauser rotation of
//!    `x_p` and `e^(-i phi) x_q` (whose product `|g|` is real), its second column then
//!    multiplied by `e^(i phi)`: `x_p <- c x_p - conj(s') x_q`, `x_q <- s' x_p + c x_q`,
//!    `s' = s g / |g|`; the squared norms are updated by `alpha - t |g|`,
//!    `beta + t |g|` (recomputed when one halves). Then `X V0 J = U S` with orthogonal
//!    columns (`J` unitary, never formed), and `C P = Q R = (Q V0 J) S U^H`: the
//!    singular values of `C` are the column norms and its right singular vectors
//!    `P U`, the normalized columns. The values-only and the vectors paths run the same
//!    steps, so their values are the same bits.
//!
//! Storage: a complex column of length `l` is `2 l` reals, its real parts then its
//! imaginary parts, so `Re(x^H y)` and `||x||^2` are real dot products of length
//! `2 l` ([`dot`], fixed order) and `Im(x^H y) = re(x) . im(y) - im(x) . re(y)`.
//!
//! Accuracy: as [`crate::linalg::jacobi`] (Demmel-Veselic 1992, Drmac 1997,
//! Drmac-Veselic 2008), every step is a unitary transformation that is backward stable
//! row by row (sorted rows, pivoted columns, rotations of two columns at a time), so
//! with `C = D1 B D2` (`D1`, `D2` real diagonal, `B` of full column rank) the computed
//! singular values satisfy `|sigma~_i - sigma_i| <= c n eps kappa(B) sigma_i`, however
//! wide the spread of `D1` and `D2`. A null direction gets a singular value of order
//! `eps sigma_max` (not 0); telling it apart is the caller's business (structure). The
//! right singular vectors are orthonormal to about `sqrt(2n) eps`, each accurate to
//! about `n eps kappa(B)` over its relative gap.
//!
//! Range: entries below `1e-150` times the largest are lost to underflow of their squares.
//!
//! Reproducibility: the QR, the Gram matrix, the product by `V0` and the sweeps are
//! fixed-order sums without FMA (the same bits with or without AVX2); `V0` comes from
//! [`HermEigen`], which uses FMA when the CPU has it, so as for the real SVD the bits
//! are those of one machine (the values agree across machines to the bound). Same input,
//! same bits.
//!
//! A [`ComplexJacobiSvd`] owns every buffer (rows up to a capacity that grows only when
//! a larger matrix is given), so repeated solves do not allocate.

use crate::error::SolveError;
use crate::linalg::eigen::amax_finite;
use crate::linalg::hermitian::HermEigen;
use crate::linalg::jacobi::check_len;
use crate::linalg::jacobi_kernels::{dot, dots};
use crate::linalg::jacobi_sweeps::{largest_from, rotation, sort_desc, MAX_SWEEPS};

/// Reusable buffers of the complex Jacobi SVD of matrices with `n` columns.
pub struct ComplexJacobiSvd {
    n: usize,
    /// the sorted, scaled matrix and then its QR factor in the upper triangle,
    /// column-major, column j at `2 m j` (m real parts, then m imaginary parts)
    a: Vec<f64>,
    /// `X = R^H V0` (n x k, columns of 2n reals)
    x: Vec<f64>,
    /// column permutation of the QR: column j of `C P` is column `perm[j]` of `C`
    perm: Vec<usize>,
    /// row order (sorting) and row norms
    order: Vec<usize>,
    rnorm: Vec<f64>,
    /// squared column norms (QR, then Jacobi) and their roots
    sq: Vec<f64>,
    norm: Vec<f64>,
    /// the preconditioner: switch, solver, `G = X^H X` (k x k column-major, real and
    /// imaginary parts), its eigenvalues and eigenvectors, a copy of X
    pre: bool,
    eig: Option<(usize, HermEigen)>,
    gr: Vec<f64>,
    gi: Vec<f64>,
    vals: Vec<f64>,
    vr: Vec<f64>,
    vi: Vec<f64>,
    copy: Vec<f64>,
}

/// What a solve did, for tests and diagnostics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ComplexSvdInfo {
    /// Jacobi sweeps, the last one without rotation included
    pub sweeps: usize,
    /// whether the columns were preconditioned by the eigenvectors of `X^H X`
    pub preconditioned: bool,
}

impl ComplexJacobiSvd {
    /// Workspace for matrices with `n` columns (and, without reallocation, up to `2 n` rows).
    pub fn new(n: usize) -> Self {
        let cap = 2 * n;
        ComplexJacobiSvd {
            n,
            a: vec![0.0; 2 * cap * n],
            x: vec![0.0; 2 * n * n],
            perm: vec![0; n],
            order: Vec::with_capacity(cap),
            rnorm: vec![0.0; cap],
            sq: vec![0.0; n],
            norm: vec![0.0; n],
            pre: true,
            eig: None,
            gr: vec![0.0; n * n],
            gi: vec![0.0; n * n],
            vals: vec![0.0; n],
            vr: vec![0.0; n * n],
            vi: vec![0.0; n * n],
            copy: vec![0.0; 2 * n * n],
        }
    }

    /// Whether the Jacobi step starts from `X V0` (the default) or from `X` (`V0 = I`).
    #[cfg(test)]
    pub fn set_preconditioning(&mut self, on: bool) {
        self.pre = on;
    }

    /// Singular values of `C = re + i im` (row-major `m x n` each), descending, into
    /// `sigma` (n; entries past `min(m, n)` are 0). A non-finite entry is an error.
    pub fn values(&mut self, re: &[f64], im: &[f64], m: usize, sigma: &mut [f64]) -> Result<ComplexSvdInfo, SolveError> {
        self.solve(re, im, m, sigma, None)
    }

    /// [`ComplexJacobiSvd::values`] plus the right singular vectors into `vr + i vi`
    /// (n x n column-major each, column j for `sigma[j]`, orthonormal). Columns of
    /// singular value exactly 0 complete the basis. The values are bit-identical to
    /// those of [`ComplexJacobiSvd::values`].
    pub fn with_vectors(&mut self, re: &[f64], im: &[f64], m: usize, sigma: &mut [f64], vr: &mut [f64], vi: &mut [f64]) -> Result<ComplexSvdInfo, SolveError> {
        self.solve(re, im, m, sigma, Some((vr, vi)))
    }

    fn solve(&mut self, re: &[f64], im: &[f64], m: usize, sigma: &mut [f64], v: Option<(&mut [f64], &mut [f64])>) -> Result<ComplexSvdInfo, SolveError> {
        let n = self.n;
        check_len("re", re.len(), m * n)?;
        check_len("im", im.len(), m * n)?;
        check_len("sigma", sigma.len(), n)?;
        if let Some((vr, vi)) = v.as_ref() {
            check_len("vr", vr.len(), n * n)?;
            check_len("vi", vi.len(), n * n)?;
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the feature was detected at run time.
            return unsafe { self.solve_avx2(re, im, m, sigma, v) };
        }
        self.solve_core(re, im, m, sigma, v)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn solve_avx2(&mut self, re: &[f64], im: &[f64], m: usize, sigma: &mut [f64], v: Option<(&mut [f64], &mut [f64])>) -> Result<ComplexSvdInfo, SolveError> {
        self.solve_core(re, im, m, sigma, v)
    }

    #[inline(always)]
    fn solve_core(&mut self, re: &[f64], im: &[f64], m: usize, sigma: &mut [f64], v: Option<(&mut [f64], &mut [f64])>) -> Result<ComplexSvdInfo, SolveError> {
        let n = self.n;
        let ((rmax, rfin), (imax, ifin)) = (amax_finite(re), amax_finite(im));
        if !(rfin && ifin) {
            return Err(SolveError::NonFinite { what: "the matrix of the complex Jacobi SVD".into() });
        }
        let amax = rmax.max(imax);
        sigma.fill(0.0);
        let none = ComplexSvdInfo { sweeps: 0, preconditioned: false };
        if n == 0 {
            return Ok(none);
        }
        let k = m.min(n);
        if amax == 0.0 || k == 0 {
            if let Some((vr, vi)) = v {
                vr.fill(0.0);
                vi.fill(0.0);
                for i in 0..n {
                    vr[i * n + i] = 1.0;
                }
            }
            return Ok(none);
        }
        let scale = 2f64.powi(-amax.log2().ceil() as i32);
        self.sort_rows(re, im, m, scale);
        self.qr_pivoted(m);
        // X = R^H (n x k): column i of X is the conjugate of row i of R (zero above row i)
        let x = &mut self.x[..2 * n * k];
        x.fill(0.0);
        for i in 0..k {
            for j in i..n {
                x[2 * n * i + j] = self.a[2 * m * j + i];
                x[2 * n * i + n + j] = -self.a[2 * m * j + m + i];
            }
        }
        let preconditioned = self.pre && k >= 2 && self.precondition(k);
        let sweeps = sweeps(&mut self.x[..2 * n * k], n, k, &mut self.sq[..k], &mut self.norm[..k])?;
        let x = &mut self.x[..2 * n * k];
        for j in 0..k {
            let c = &x[2 * n * j..2 * n * (j + 1)];
            self.sq[j] = dot(c, c);
        }
        sort_desc(&mut self.sq[..k], x, 2 * n);
        for (s, &sq) in sigma[..k].iter_mut().zip(&self.sq[..k]) {
            *s = sq.sqrt() / scale;
        }
        if let Some((vr, vi)) = v {
            // R^H V0 J = U S, C P = Q R = (Q V0 J) S U^H: the right singular vectors are
            // P U, the normalized columns
            let filled = self.sq[..k].iter().take_while(|&&s| s > 0.0).count();
            for j in 0..filled {
                let norm = self.sq[j].sqrt();
                let c = &x[2 * n * j..2 * n * (j + 1)];
                for r in 0..n {
                    vr[j * n + self.perm[r]] = c[r] / norm;
                    vi[j * n + self.perm[r]] = c[n + r] / norm;
                }
            }
            complete_basis(vr, vi, n, filled);
        }
        Ok(ComplexSvdInfo { sweeps, preconditioned })
    }

    /// Row norms, the order by decreasing norm (ties by index), and the scaled sorted
    /// copy (column-major, real parts then imaginary parts per column).
    #[inline(always)]
    fn sort_rows(&mut self, re: &[f64], im: &[f64], m: usize, scale: f64) {
        let n = self.n;
        if 2 * m * n > self.a.len() {
            self.a.resize(2 * m * n, 0.0);
        }
        if m > self.rnorm.len() {
            self.rnorm.resize(m, 0.0);
        }
        for i in 0..m {
            let (r, s) = (&re[i * n..(i + 1) * n], &im[i * n..(i + 1) * n]);
            self.rnorm[i] = r.iter().zip(s).map(|(&a, &b)| (a * scale) * (a * scale) + (b * scale) * (b * scale)).sum();
        }
        self.order.clear();
        self.order.extend(0..m);
        let rn = &self.rnorm;
        self.order.sort_unstable_by(|&i, &j| rn[j].total_cmp(&rn[i]).then(i.cmp(&j)));
        for (dst, &src) in self.order.iter().enumerate() {
            for j in 0..n {
                self.a[2 * m * j + dst] = re[src * n + j] * scale;
                self.a[2 * m * j + m + dst] = im[src * n + j] * scale;
            }
        }
    }

    /// Householder QR with column pivoting of the `m x n` column-major `self.a`: R in
    /// the upper triangle (real diagonal), the permutation in `self.perm`.
    #[inline(always)]
    fn qr_pivoted(&mut self, m: usize) {
        let n = self.n;
        let a = &mut self.a[..2 * m * n];
        for (j, p) in self.perm.iter_mut().enumerate() {
            *p = j;
        }
        for j in 0..m.min(n) {
            // the remaining column of largest norm over rows j..m (first on ties)
            let mut best = (j, -1.0);
            for c in j..n {
                let col = &a[2 * m * c..2 * m * (c + 1)];
                let (re, im) = (&col[j..m], &col[m + j..2 * m]);
                let s = dot(re, re) + dot(im, im);
                if s > best.1 {
                    best = (c, s);
                }
            }
            if best.0 != j {
                let (lo, hi) = a.split_at_mut(2 * m * best.0);
                lo[2 * m * j..2 * m * (j + 1)].swap_with_slice(&mut hi[..2 * m]);
                self.perm.swap(j, best.0);
            }
            // the reflector H = I - tau v v^H (v_j = 1) with H^H x = (beta, 0, ..), beta real
            let (head, tail) = a.split_at_mut(2 * m * (j + 1));
            let col = &mut head[2 * m * j..];
            let (cr, ci) = col.split_at_mut(m);
            let (ar, ai) = (cr[j], ci[j]);
            let (br, bi) = (&cr[j + 1..m], &ci[j + 1..m]);
            let xnorm2 = dot(br, br) + dot(bi, bi);
            if xnorm2 == 0.0 && ai == 0.0 {
                continue; // H = I
            }
            let norm = (ar * ar + ai * ai + xnorm2).sqrt();
            let beta = if ar >= 0.0 { -norm } else { norm };
            let (tr, ti) = ((beta - ar) / beta, -ai / beta);
            // v = x / (alpha - beta) below the diagonal
            let (dr, di) = (ar - beta, ai);
            let dd = dr * dr + di * di;
            let (sr, si) = (dr / dd, -di / dd);
            for (xr, xi) in cr[j + 1..m].iter_mut().zip(ci[j + 1..m].iter_mut()) {
                let (a, b) = (*xr, *xi);
                *xr = a * sr - b * si;
                *xi = a * si + b * sr;
            }
            cr[j] = beta;
            ci[j] = 0.0;
            // the trailing columns: y <- y - conj(tau) (v^H y) v
            for c in 0..n - j - 1 {
                let y = &mut tail[2 * m * c..2 * m * (c + 1)];
                let (yr, yi) = y.split_at_mut(m);
                // w = v^H y = y_j + sum_r conj(v_r) y_r
                let (vr, vi) = (&cr[j + 1..m], &ci[j + 1..m]);
                let [a, b] = dots(vr, [&yr[j + 1..m], &yi[j + 1..m]]);
                let [c, d] = dots(vi, [&yi[j + 1..m], &yr[j + 1..m]]);
                let (wr, wi) = (yr[j] + (a + c), yi[j] + (b - d));
                // f = conj(tau) w
                let (fr, fi) = (tr * wr + ti * wi, tr * wi - ti * wr);
                yr[j] -= fr;
                yi[j] -= fi;
                // (element-wise, so it vectorizes: the same operations as row by row)
                for (((y, z), &vr), &vi) in yr[j + 1..m].iter_mut().zip(yi[j + 1..m].iter_mut()).zip(&cr[j + 1..m]).zip(&ci[j + 1..m]) {
                    *y -= fr * vr - fi * vi;
                    *z -= fr * vi + fi * vr;
                }
            }
        }
    }

    /// `X <- X V0` (step 4 of the module doc) for the lower-trapezoidal `X` (n x k);
    /// false, `X` untouched, when its columns are orthogonal to the sweeps' tolerance
    /// already or the Hermitian solver does not converge.
    #[inline(always)]
    fn precondition(&mut self, k: usize) -> bool {
        let n = self.n;
        let x = &self.x[..2 * n * k];
        let (gr, gi) = (&mut self.gr[..k * k], &mut self.gi[..k * k]);
        // G = X^H X, lower triangle: g_ij = sum over rows l >= i of conj(x_i[l]) x_j[l]
        for j in 0..k {
            let (xjr, xji) = (&x[2 * n * j..2 * n * j + n], &x[2 * n * j + n..2 * n * (j + 1)]);
            for i in j..k {
                let (xir, xii) = (&x[2 * n * i + i..2 * n * i + n], &x[2 * n * i + n + i..2 * n * (i + 1)]);
                let [a, b] = dots(xir, [&xjr[i..], &xji[i..]]);
                let [c, d] = dots(xii, [&xji[i..], &xjr[i..]]);
                gr[j * k + i] = a + c;
                gi[j * k + i] = b - d;
            }
        }
        let tol = rotation_tol(n);
        let orthogonal = (0..k).all(|j| (j + 1..k).all(|i| cabs(gr[j * k + i], gi[j * k + i]) <= tol * (gr[j * k + j].sqrt() * gr[i * k + i].sqrt())));
        if orthogonal {
            return false;
        }
        if self.eig.as_ref().is_none_or(|e| e.0 != k) {
            self.eig = Some((k, HermEigen::new(k)));
        }
        let Some((_, eig)) = self.eig.as_mut() else { return false };
        let (vals, vr, vi) = (&mut self.vals[..k], &mut self.vr[..k * k], &mut self.vi[..k * k]);
        if eig.solve(gr, gi, vals, Some((vr, vi))).is_err() {
            return false;
        }
        // column j of X V0 = sum_l V0[l, j] x_l (x_l zero above row l), l ascending;
        // V0's columns by decreasing eigenvalue
        let copy = &mut self.copy[..2 * n * k];
        copy.copy_from_slice(&self.x[..2 * n * k]);
        let x = &mut self.x[..2 * n * k];
        for j in 0..k {
            let src = k - 1 - j;
            let (vjr, vji) = (&vr[src * k..(src + 1) * k], &vi[src * k..(src + 1) * k]);
            let (outr, outi) = x[2 * n * j..2 * n * (j + 1)].split_at_mut(n);
            outr.fill(0.0);
            outi.fill(0.0);
            // each entry a sum over l ascending (rows r >= l), as axpys that vectorize
            for l in 0..k {
                let (vr, vi) = (vjr[l], vji[l]);
                let (xr, xi) = (&copy[2 * n * l + l..2 * n * l + n], &copy[2 * n * l + n + l..2 * n * (l + 1)]);
                for (((or, oi), &a), &b) in outr[l..].iter_mut().zip(outi[l..].iter_mut()).zip(xr).zip(xi) {
                    *or += a * vr - b * vi;
                    *oi += a * vi + b * vr;
                }
            }
        }
        true
    }
}

/// The sweeps rotate a pair of columns (`rows` complex entries) when
/// `|x_p^H x_q| > rotation_tol(rows) ||x_p|| ||x_q||`: `sqrt(2 rows) eps`, the real
/// SVD's `sqrt(rows) eps` for the `2 rows` real entries of a column.
#[inline(always)]
fn rotation_tol(rows: usize) -> f64 {
    ((2 * rows) as f64).sqrt() * f64::EPSILON
}

/// `|re + i im|`: the root of the sum of squares, `hypot` only when that underflows.
#[inline(always)]
fn cabs(re: f64, im: f64) -> f64 {
    let s = re * re + im * im;
    if s >= f64::MIN_POSITIVE {
        s.sqrt()
    } else if re == 0.0 && im == 0.0 {
        0.0 // hypot's value, without the call (structurally orthogonal columns)
    } else {
        re.hypot(im)
    }
}

#[inline(always)]
fn sq_norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

/// `(Re, Im)` of `x^H y` for complex columns of `n` entries (2n reals each).
#[inline(always)]
fn cdot(x: &[f64], y: &[f64], n: usize) -> (f64, f64) {
    let re = dot(x, y);
    let im = dot(&x[..n], &y[n..]) - dot(&x[n..], &y[..n]);
    (re, im)
}

/// One-sided complex Jacobi on the `k` columns (n complex rows, 2n reals each) of `x`
/// (step 5 of the module doc); `sq` and `norm` receive the squared column norms and
/// their roots. Returns the number of sweeps.
#[inline(always)]
fn sweeps(x: &mut [f64], n: usize, k: usize, sq: &mut [f64], norm: &mut [f64]) -> Result<usize, SolveError> {
    let tol = rotation_tol(n);
    let w = 2 * n;
    for sweep in 1..=MAX_SWEEPS {
        for j in 0..k {
            let c = &x[w * j..w * (j + 1)];
            sq[j] = dot(c, c);
            norm[j] = sq[j].sqrt();
        }
        let mut rotated = false;
        for p in 0..k.saturating_sub(1) {
            let big = largest_from(&sq[..k], p);
            if big != p {
                let (lo, hi) = x.split_at_mut(w * big);
                lo[w * p..w * (p + 1)].swap_with_slice(&mut hi[..w]);
                sq.swap(p, big);
                norm.swap(p, big);
            }
            if sq[p] == 0.0 {
                break; // every remaining column is zero
            }
            for q in p + 1..k {
                if sq[q] == 0.0 {
                    continue;
                }
                let (lo, hi) = x.split_at_mut(w * q);
                let (xp, xq) = (&mut lo[w * p..w * (p + 1)], &mut hi[..w]);
                let (gr, gi) = cdot(xp, xq, n);
                let g = cabs(gr, gi);
                if g <= tol * (norm[p] * norm[q]) {
                    continue;
                }
                rotated = true;
                let (alpha, beta) = (sq[p], sq[q]);
                let (t, c, s) = rotation(alpha, beta, g);
                // s' = s g / |g|: x_p <- c x_p - conj(s') x_q, x_q <- s' x_p + c x_q
                let (sr, si) = (s * (gr / g), s * (gi / g));
                let (pr, pi) = xp.split_at_mut(n);
                let (qr, qi) = xq.split_at_mut(n);
                for (((ar, ai), br), bi) in pr.iter_mut().zip(pi.iter_mut()).zip(qr.iter_mut()).zip(qi.iter_mut()) {
                    let (ur, ui, vr, vi) = (*ar, *ai, *br, *bi);
                    *ar = c * ur - (sr * vr + si * vi);
                    *ai = c * ui - (sr * vi - si * vr);
                    *br = (sr * ur - si * ui) + c * vr;
                    *bi = (sr * ui + si * ur) + c * vi;
                }
                let (new_p, new_q) = (alpha - t * g, beta + t * g);
                sq[p] = if new_p < 0.5 * alpha { dot(xp, xp) } else { new_p };
                sq[q] = if new_q < 0.5 * beta { dot(xq, xq) } else { new_q };
                norm[p] = sq[p].sqrt();
                norm[q] = sq[q].sqrt();
            }
        }
        if !rotated {
            return Ok(sweep);
        }
    }
    Err(SolveError::Eigen(format!("complex one-sided Jacobi did not converge in {MAX_SWEEPS} sweeps")))
}

/// Columns `filled..n` of `vr + i vi` (n x n column-major) become an orthonormal
/// completion of the orthonormal columns `0..filled`: each new column is the unit
/// vector with the largest component outside the columns so far, orthogonalized twice
/// against them (complex Gram-Schmidt) and normalized.
fn complete_basis(vr: &mut [f64], vi: &mut [f64], n: usize, filled: usize) {
    for j in filled..n {
        let mut best = (0, f64::NEG_INFINITY);
        for i in 0..n {
            let inside: f64 = (0..j).map(|d| vr[d * n + i] * vr[d * n + i] + vi[d * n + i] * vi[d * n + i]).sum();
            if 1.0 - inside > best.1 {
                best = (i, 1.0 - inside);
            }
        }
        let (done_r, rest_r) = vr.split_at_mut(j * n);
        let (done_i, rest_i) = vi.split_at_mut(j * n);
        let (cr, ci) = (&mut rest_r[..n], &mut rest_i[..n]);
        cr.fill(0.0);
        ci.fill(0.0);
        cr[best.0] = 1.0;
        for _ in 0..2 {
            for d in 0..j {
                let (dr, di) = (&done_r[d * n..(d + 1) * n], &done_i[d * n..(d + 1) * n]);
                // h = d^H c; c -= h d
                let (mut hr, mut hi) = (0.0, 0.0);
                for i in 0..n {
                    hr += dr[i] * cr[i] + di[i] * ci[i];
                    hi += dr[i] * ci[i] - di[i] * cr[i];
                }
                for i in 0..n {
                    cr[i] -= hr * dr[i] - hi * di[i];
                    ci[i] -= hr * di[i] + hi * dr[i];
                }
            }
        }
        let norm = (sq_norm(cr) + sq_norm(ci)).sqrt();
        cr.iter_mut().chain(ci.iter_mut()).for_each(|x| *x /= norm);
    }
}

#[cfg(test)]
#[path = "jacobi_complex_tests.rs"]
mod tests;

/// Wall time of the steps of one SVD (best of `reps`, microseconds): sort, QR, X,
/// preconditioner, sweeps; and the sweep count. For the probes (`--ignored`).
#[cfg(test)]
pub(crate) fn probe_steps(re: &[f64], im: &[f64], m: usize, n: usize, reps: usize, pre: bool) -> ([f64; 5], usize) {
    use std::time::Instant;
    let mut ws = ComplexJacobiSvd::new(n);
    ws.set_preconditioning(pre);
    let mut best = [f64::INFINITY; 5];
    let mut count = 0;
    for _ in 0..reps {
        let mut t = [0.0; 6];
        let t0 = Instant::now();
        ws.sort_rows(re, im, m, 1.0);
        t[0] = t0.elapsed().as_secs_f64();
        ws.qr_pivoted(m);
        t[1] = t0.elapsed().as_secs_f64();
        let k = m.min(n);
        let x = &mut ws.x[..2 * n * k];
        x.fill(0.0);
        for i in 0..k {
            for j in i..n {
                x[2 * n * i + j] = ws.a[2 * m * j + i];
                x[2 * n * i + n + j] = -ws.a[2 * m * j + m + i];
            }
        }
        t[2] = t0.elapsed().as_secs_f64();
        if ws.pre {
            ws.precondition(k);
        }
        t[3] = t0.elapsed().as_secs_f64();
        count = sweeps(&mut ws.x[..2 * n * k], n, k, &mut ws.sq[..k], &mut ws.norm[..k]).unwrap();
        t[4] = t0.elapsed().as_secs_f64();
        let mut prev = 0.0;
        for (b, &v) in best.iter_mut().zip(&t[..5]) {
            *b = b.min((v - prev) * 1e6);
            prev = v;
        }
    }
    if pre {
        // the preconditioner's parts: G, the Hermitian eigen-solve, the product X V0
        let k = m.min(n);
        let mut part = [f64::INFINITY; 3];
        let mut eig = HermEigen::new(k);
        for _ in 0..reps {
            let t0 = Instant::now();
            let x = &ws.x[..2 * n * k];
            for j in 0..k {
                for i in j..k {
                    let (xjr, xji) = (&x[2 * n * j..2 * n * j + n], &x[2 * n * j + n..2 * n * (j + 1)]);
                    let (xir, xii) = (&x[2 * n * i + i..2 * n * i + n], &x[2 * n * i + n + i..2 * n * (i + 1)]);
                    let [a, b] = dots(xir, [&xjr[i..], &xji[i..]]);
                    let [c, d] = dots(xii, [&xji[i..], &xjr[i..]]);
                    ws.gr[j * k + i] = a + c;
                    ws.gi[j * k + i] = b - d;
                }
            }
            let t1 = Instant::now();
            eig.solve(&ws.gr[..k * k], &ws.gi[..k * k], &mut ws.vals[..k], Some((&mut ws.vr[..k * k], &mut ws.vi[..k * k]))).unwrap();
            let t2 = Instant::now();
            eig.solve(&ws.gr[..k * k], &ws.gi[..k * k], &mut ws.vals[..k], None).unwrap();
            let t3 = Instant::now();
            part[0] = part[0].min((t1 - t0).as_secs_f64() * 1e6);
            part[1] = part[1].min((t2 - t1).as_secs_f64() * 1e6);
            part[2] = part[2].min((t3 - t2).as_secs_f64() * 1e6);
        }
        println!("preconditioner parts: G {:.2} us, HermEigen with vectors {:.2} us, values only {:.2} us", part[0], part[1], part[2]);
    }
    (best, count)
}
