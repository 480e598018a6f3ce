//! The Householder QR with column pivoting of the Jacobi SVD ([`crate::linalg::jacobi`]),
//! blocked as LAPACK's `dgeqp3` / `dlaqps`.
//!
//! Algorithm, on the `m x n` column-major `A` (lda = m): panels of up to [`NB`] columns.
//! Within a panel, step `i` picks the column of largest (downdated) norm among `i..n`,
//! brings column `i` up to date with the panel's earlier reflectors (`a_i -= V F_i^T`),
//! forms its reflector `H_i = I - tau v v^T`, and appends to `F` (`(n - j) x NB`, `j` the
//! panel's first column) the column `tau (A^T v - F V^T v)`, so that the trailing block,
//! left as it was at the start of the panel, is `A - V F^T` up to date; only row `i` of
//! the trailing columns is updated at each step (it is needed for the norms), the rest
//! at the end of the panel by one matrix product (`A22 -= V F^T`,
//! [`crate::linalg::jacobi_gemm`]), which carries about half of the flops. The column
//! norms are downdated with `dlaqp2`'s formula; a norm whose downdate would lose more
//! than half its digits (the Drmac-Bujanovic test `t (cn / cn0)^2 <= sqrt(eps)`) ends the
//! panel after the step, and is computed afresh from the updated column (the downdate
//! one branch-free pass over the updated row, copied contiguous, then the marks). A pivot of
//! norm exactly zero means the rest of the block is exactly zero: R's remaining rows are
//! zero.
//!
//! The per-step work other than the dot products `A^T v`: the updates of column `i`,
//! of `F`'s new column and of row `i` by the panel's earlier reflectors are each one
//! many-columns-into-one axpy ([`axpy_cols`], the target loaded and stored once per
//! block instead of once per reflector; the bits of the axpys one at a time), the
//! norms' downdate and the pivot search four columns per vector; the trailing product
//! reads `V` packed ([`crate::linalg::jacobi_gemm::panel_packed`]).
//!
//! Arithmetic: fixed-order sums, no FMA (the one-column kernels of
//! [`crate::linalg::jacobi_kernels`] and the product kernel), so the bits depend on the
//! input only (the same with or without AVX2). The pivots and `R` agree with the
//! unblocked factorization to rounding: the same reflectors, applied in another order.

use crate::linalg::jacobi_gemm::{pack_rows, panel_packed, Inner};
use crate::linalg::jacobi_kernels::{axpy_cols, dot, dots};

/// Columns per panel.
pub(crate) const NB: usize = 12;

/// Buffers of the blocked QR (grown to the largest problem seen, never shrunk).
pub(crate) struct QrBuffers {
    /// `F` of the panel, `(n - j) x NB` column-major
    f: Vec<f64>,
    /// the row update of step i and the `V^T v` of the incremental `F`
    w: Vec<f64>,
    aux: Vec<f64>,
    /// one packed panel of `-F^T` and the packed `V` for the trailing product
    bq: Vec<f64>,
    vp: Vec<f64>,
    /// columns whose norms are recomputed at the end of the panel, and the step's flags
    marked: Vec<usize>,
    redo: Vec<bool>,
}

impl QrBuffers {
    pub(crate) fn new() -> Self {
        QrBuffers { f: Vec::new(), w: Vec::new(), aux: Vec::new(), bq: Vec::new(), vp: Vec::new(), marked: Vec::new(), redo: Vec::new() }
    }
}

/// `A P = Q R` of the `m x n` column-major `a`: R in the upper triangle (below it the
/// reflectors, which the caller does not use), the permutation in `perm` (column j of
/// `A P` is column `perm[j]` of `A`); `cn`, `cn0` (n) are scratch for the column norms.
#[inline(always)]
pub(crate) fn qr_pivoted(a: &mut [f64], m: usize, n: usize, perm: &mut [usize], cn: &mut [f64], cn0: &mut [f64], b: &mut QrBuffers) {
    qr_pivoted_nb::<NB>(a, m, n, perm, cn, cn0, b)
}

/// [`qr_pivoted`] with panels of `NB_` columns (the probes compare panel widths).
#[inline(always)]
pub(crate) fn qr_pivoted_nb<const NB_: usize>(a: &mut [f64], m: usize, n: usize, perm: &mut [usize], cn: &mut [f64], cn0: &mut [f64], b: &mut QrBuffers) {
    let a = &mut a[..m * n];
    let tol3z = f64::EPSILON.sqrt();
    for j in 0..n {
        perm[j] = j;
        let c = &a[j * m..(j + 1) * m];
        cn[j] = dot(c, c).sqrt();
        cn0[j] = cn[j];
    }
    b.f.resize(n * NB_, 0.0);
    b.w.resize(n, 0.0);
    b.redo.resize(n, false);
    b.aux.resize(NB_ + 1, 0.0);
    b.bq.resize(4 * NB_, 0.0);
    let kmax = m.min(n);
    let mut j = 0;
    while j < kmax {
        let nf = n - j;
        let width = NB_.min(kmax - j);
        let f = &mut b.f[..nf * NB_];
        b.marked.clear();
        let mut kb = 0;
        let mut zero = false;
        while kb < width && b.marked.is_empty() {
            let i = j + kb;
            if let Some(pvt) = pivot(a, m, n, i, perm, cn, cn0) {
                for t in 0..kb {
                    f.swap(t * nf + (pvt - j), t * nf + (i - j));
                }
            }
            if cn[i] == 0.0 {
                zero = true;
                break;
            }
            let (left, right) = a.split_at_mut((i + 1) * m);
            // column i up to date: a_i -= sum_t F[i, t] v_t (t ascending)
            if kb > 0 {
                let (panel_cols, col) = left[j * m..].split_at_mut(kb * m);
                let col = &mut col[i..m];
                for t in 0..kb {
                    b.aux[t] = -f[t * nf + (i - j)];
                }
                axpy_cols(&b.aux[..kb], &panel_cols[i..], m, col);
            }
            let col = &mut left[i * m + i..(i + 1) * m];
            let tau = reflector(col);
            let akk = col[0];
            col[0] = 1.0;
            let v = &left[i * m + i..(i + 1) * m];
            // F[c, kb] = tau a_c . v for the trailing columns c (as they were at the panel's start)
            let fk = &mut f[kb * nf..(kb + 1) * nf];
            let mut quads = right.chunks_exact(4 * m);
            let mut c = i + 1 - j;
            for q in quads.by_ref() {
                let d = dots(v, [&q[i..m], &q[m + i..2 * m], &q[2 * m + i..3 * m], &q[3 * m + i..4 * m]]);
                for (e, d) in d.into_iter().enumerate() {
                    fk[c + e] = tau * d;
                }
                c += 4;
            }
            for q in quads.remainder().chunks_exact(m) {
                fk[c] = tau * dot(v, &q[i..m]);
                c += 1;
            }
            // F[., kb] -= tau F V^T v (the earlier reflectors' part of the trailing columns)
            if kb > 0 {
                // four dot products at a time (each the bits of one dot: the products commute)
                let vcol = |t: usize| &left[(j + t) * m + i..(j + t + 1) * m];
                let mut t = 0;
                while t + 4 <= kb {
                    let d = dots(v, [vcol(t), vcol(t + 1), vcol(t + 2), vcol(t + 3)]);
                    for (e, d) in d.into_iter().enumerate() {
                        b.aux[t + e] = -tau * d;
                    }
                    t += 4;
                }
                for t in t..kb {
                    b.aux[t] = -tau * dot(vcol(t), v);
                }
                let (done, fk) = f.split_at_mut(kb * nf);
                let fk = &mut fk[i + 1 - j..nf];
                axpy_cols(&b.aux[..kb], &done[i + 1 - j..], nf, fk);
            }
            // row i of the trailing columns: a[i, c] -= sum_t a[i, j + t] F[c, t] (t ascending, a[i, i] = 1)
            let w = &mut b.w[..n - i - 1];
            w.fill(0.0);
            for t in 0..=kb {
                b.aux[t] = left[(j + t) * m + i];
            }
            axpy_cols(&b.aux[..=kb], &f[i + 1 - j..], nf, w);
            // (w becomes the updated row i, contiguous for the downdate below)
            for (c, w) in w.iter_mut().enumerate() {
                right[c * m + i] -= *w;
                *w = right[c * m + i];
            }
            left[i * m + i] = akk;
            // downdate the norms (dlaqp2), marking those that must be recomputed: one
            // branch-free pass over the trailing columns (the same arithmetic per column,
            // four columns per vector), then the marks
            if i + 1 < m {
                let (cn, cn0, row) = (&mut cn[i + 1..n], &cn0[i + 1..n], &b.w[..n - i - 1]);
                let redo = &mut b.redo[..n - i - 1];
                downdate(cn, cn0, row, redo, tol3z);
                for (c, &mark) in redo.iter().enumerate() {
                    if mark {
                        b.marked.push(i + 1 + c);
                    }
                }
            }
            kb += 1;
        }
        let r0 = j + kb;
        // the trailing block: A22 -= V F^T (rows r0.., columns r0..)
        if kb > 0 && r0 < m && r0 < n {
            let (left, right) = a.split_at_mut(r0 * m);
            // V's rows r0.. packed in blocks of eight (sequential loads in the kernel)
            pack_rows(&left[j * m..], m, false, r0, m, kb, &mut b.vp);
            for c0 in (r0..n).step_by(4) {
                let nc = (n - c0).min(4);
                for t in 0..kb {
                    for e in 0..4 {
                        b.bq[4 * t + e] = if e < nc { -f[t * nf + (c0 + e - j)] } else { 0.0 };
                    }
                }
                panel_packed(&mut right[(c0 - r0) * m..], m, nc, r0, m, &b.vp, r0, kb, &b.bq, 4, Inner::Range(0, kb), false);
            }
        }
        for &c in &b.marked {
            let tail = &a[c * m + r0..(c + 1) * m];
            cn[c] = dot(tail, tail).sqrt();
            cn0[c] = cn[c];
        }
        if zero {
            // the trailing block is exactly zero: R's remaining rows are zero
            for c in r0..n {
                a[c * m + r0..(c + 1) * m].fill(0.0);
            }
            break;
        }
        j = r0;
    }
}

/// Column pivoting at step `i`: the column of largest (downdated) norm among `i..n` of
/// the column-major `a` (lda = `m`; the first of equal norms) swapped to position `i`,
/// with its entries of `perm`, `cn` and `cn0`; returns its old position if it moved.
#[inline(always)]
pub(crate) fn pivot(a: &mut [f64], m: usize, n: usize, i: usize, perm: &mut [usize], cn: &mut [f64], cn0: &mut [f64]) -> Option<usize> {
    let pvt = i + first_max(&cn[i..n]);
    if pvt == i {
        return None;
    }
    let (lo, hi) = a.split_at_mut(pvt * m);
    lo[i * m..(i + 1) * m].swap_with_slice(&mut hi[..m]);
    perm.swap(pvt, i);
    cn.swap(pvt, i);
    cn0.swap(pvt, i);
    Some(pvt)
}

/// Householder reflector `H = I - tau v v^T`, `v = (1, col[1..])`, with `H col = beta e_1`:
/// `col` becomes `(beta, v[1..])`; returns tau (0 when `col[1..]` is zero).
#[inline(always)]
fn reflector(col: &mut [f64]) -> f64 {
    let alpha = col[0];
    let xnorm = dot(&col[1..], &col[1..]).sqrt();
    if xnorm == 0.0 {
        return 0.0;
    }
    let beta = -alpha.signum() * alpha.hypot(xnorm);
    let inv = 1.0 / (alpha - beta);
    col[1..].iter_mut().for_each(|e| *e *= inv);
    col[0] = beta;
    (beta - alpha) / beta
}

/// The index of the first largest of `cn` (non-negative norms, no NaN; `cn` not empty):
/// the first `c` with `cn[c] > cn[p]` for every earlier `p` of the scan, found as the
/// maximum (four lanes at a time) and then its first position.
#[inline(always)]
fn first_max(cn: &[f64]) -> usize {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the feature was detected at run time.
        return unsafe { avx2::first_max(cn) };
    }
    let mut p = 0;
    for c in 1..cn.len() {
        if cn[c] > cn[p] {
            p = c;
        }
    }
    p
}

/// dlaqp2's downdate of the partial column norms `cn` by the updated row `row` (`cn0`
/// the norms when last computed): `t = max(1 - (|row| / cn)^2, 0)`, and
/// `t (cn / cn0)^2 <= tol3z` marks a norm to recompute (`redo`); otherwise `cn sqrt(t)`.
/// Zero norms stay. The same arithmetic for every column, four per vector with AVX2
/// (each operation correctly rounded either way: the same bits).
#[inline(always)]
fn downdate(cn: &mut [f64], cn0: &[f64], row: &[f64], redo: &mut [bool], tol3z: f64) {
    let len = cn.len();
    assert!(cn0.len() == len && row.len() == len && redo.len() == len, "downdate: lengths");
    let mut c = 0;
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the feature was detected at run time; the lengths were checked.
        c = unsafe { avx2::downdate(cn, cn0, row, redo, tol3z) };
    }
    for c in c..len {
        let norm = cn[c];
        let t = row[c].abs() / norm;
        let t = (1.0 - t * t).max(0.0);
        let r = norm / cn0[c];
        let t2 = t * (r * r);
        let live = norm != 0.0;
        let mark = live && t2 <= tol3z;
        redo[c] = mark;
        cn[c] = if live && !mark { norm * t.sqrt() } else { norm };
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    /// SAFETY: AVX2 present; `cn` not empty.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn first_max(cn: &[f64]) -> usize {
        let len = cn.len();
        let p = cn.as_ptr();
        let full = len - len % 4;
        let mut best = cn[0];
        if full > 0 {
            let mut m = _mm256_loadu_pd(p);
            let mut c = 4;
            while c < full {
                m = _mm256_max_pd(m, _mm256_loadu_pd(p.add(c)));
                c += 4;
            }
            let h = _mm_max_pd(_mm256_castpd256_pd128(m), _mm256_extractf128_pd(m, 1));
            best = _mm_cvtsd_f64(_mm_max_sd(h, _mm_unpackhi_pd(h, h)));
        }
        for &e in &cn[full..] {
            if e > best {
                best = e;
            }
        }
        // the first position of the maximum (equal values compare equal, +0 and -0 too)
        let b = _mm256_set1_pd(best);
        let mut c = 0;
        while c < full {
            let mask = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_EQ_OQ>(_mm256_loadu_pd(p.add(c)), b));
            if mask != 0 {
                return c + mask.trailing_zeros() as usize;
            }
            c += 4;
        }
        while cn[c] != best {
            c += 1;
        }
        c
    }

    /// The downdate of [`super::downdate`] for the first multiple of four columns;
    /// returns how many were done.
    /// SAFETY: AVX2 present; equal lengths.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn downdate(cn: &mut [f64], cn0: &[f64], row: &[f64], redo: &mut [bool], tol3z: f64) -> usize {
        let len = cn.len();
        let full = len - len % 4;
        let (pc, p0, pr) = (cn.as_mut_ptr(), cn0.as_ptr(), row.as_ptr());
        let (one, zero, tol) = (_mm256_set1_pd(1.0), _mm256_setzero_pd(), _mm256_set1_pd(tol3z));
        let abs = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
        let mut c = 0;
        while c < full {
            let norm = _mm256_loadu_pd(pc.add(c));
            let t = _mm256_div_pd(_mm256_and_pd(_mm256_loadu_pd(pr.add(c)), abs), norm);
            // max(x, 0) gives 0 for a NaN x (a zero norm's lane), as f64::max does
            let t = _mm256_max_pd(_mm256_sub_pd(one, _mm256_mul_pd(t, t)), zero);
            let r = _mm256_div_pd(norm, _mm256_loadu_pd(p0.add(c)));
            let t2 = _mm256_mul_pd(t, _mm256_mul_pd(r, r));
            let live = _mm256_cmp_pd::<_CMP_NEQ_OQ>(norm, zero);
            let mark = _mm256_and_pd(live, _mm256_cmp_pd::<_CMP_LE_OQ>(t2, tol));
            let keep = _mm256_andnot_pd(mark, live);
            let new = _mm256_blendv_pd(norm, _mm256_mul_pd(norm, _mm256_sqrt_pd(t)), keep);
            _mm256_storeu_pd(pc.add(c), new);
            let bits = _mm256_movemask_pd(mark);
            for e in 0..4 {
                redo[c + e] = bits & (1 << e) != 0;
            }
            c += 4;
        }
        full
    }
}

#[cfg(test)]
#[path = "jacobi_qr_tests.rs"]
mod tests;
