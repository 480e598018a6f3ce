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
//! Arithmetic: fixed-order sums, no FMA (the one-column kernels of
//! [`crate::linalg::jacobi_kernels`] and the product kernel), so the bits depend on the
//! input only (the same with or without AVX2). The pivots and `R` agree with the
//! unblocked factorization to rounding: the same reflectors, applied in another order.

use crate::linalg::jacobi_gemm::{panel, Inner};
use crate::linalg::jacobi_kernels::{axpy, dot, dots};

/// Columns per panel.
pub(crate) const NB: usize = 12;

/// Buffers of the blocked QR (grown to the largest problem seen, never shrunk).
pub(crate) struct QrBuffers {
    /// `F` of the panel, `(n - j) x NB` column-major
    f: Vec<f64>,
    /// the row update of step i and the `V^T v` of the incremental `F`
    w: Vec<f64>,
    aux: Vec<f64>,
    /// one packed panel of `-F^T` for the trailing product
    bq: Vec<f64>,
    /// columns whose norms are recomputed at the end of the panel, and the step's flags
    marked: Vec<usize>,
    redo: Vec<bool>,
}

impl QrBuffers {
    pub(crate) fn new() -> Self {
        QrBuffers { f: Vec::new(), w: Vec::new(), aux: Vec::new(), bq: Vec::new(), marked: Vec::new(), redo: Vec::new() }
    }
}

/// `A P = Q R` of the `m x n` column-major `a`: R in the upper triangle (below it the
/// reflectors, which the caller does not use), the permutation in `perm` (column j of
/// `A P` is column `perm[j]` of `A`); `cn`, `cn0` (n) are scratch for the column norms.
#[inline(always)]
pub(crate) fn qr_pivoted(a: &mut [f64], m: usize, n: usize, perm: &mut [usize], cn: &mut [f64], cn0: &mut [f64], b: &mut QrBuffers) {
    let a = &mut a[..m * n];
    let tol3z = f64::EPSILON.sqrt();
    for j in 0..n {
        perm[j] = j;
        let c = &a[j * m..(j + 1) * m];
        cn[j] = dot(c, c).sqrt();
        cn0[j] = cn[j];
    }
    b.f.resize(n * NB, 0.0);
    b.w.resize(n, 0.0);
    b.redo.resize(n, false);
    b.aux.resize(NB, 0.0);
    b.bq.resize(4 * NB, 0.0);
    let kmax = m.min(n);
    let mut j = 0;
    while j < kmax {
        let nf = n - j;
        let width = NB.min(kmax - j);
        let f = &mut b.f[..nf * NB];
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
            {
                let (panel_cols, col) = left[j * m..].split_at_mut(kb * m);
                let col = &mut col[i..m];
                for t in 0..kb {
                    axpy(-f[t * nf + (i - j)], &panel_cols[t * m + i..(t + 1) * m], col);
                }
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
                for t in 0..kb {
                    b.aux[t] = -tau * dot(&left[(j + t) * m + i..(j + t + 1) * m], v);
                }
                let (done, fk) = f.split_at_mut(kb * nf);
                let fk = &mut fk[i + 1 - j..nf];
                for t in 0..kb {
                    axpy(b.aux[t], &done[t * nf + (i + 1 - j)..(t + 1) * nf], fk);
                }
            }
            // row i of the trailing columns: a[i, c] -= sum_t a[i, j + t] F[c, t] (t ascending, a[i, i] = 1)
            let w = &mut b.w[..n - i - 1];
            w.fill(0.0);
            for t in 0..=kb {
                axpy(left[(j + t) * m + i], &f[t * nf + (i + 1 - j)..(t + 1) * nf], w);
            }
            // (w becomes the updated row i, contiguous for the downdate below)
            for (c, w) in w.iter_mut().enumerate() {
                right[c * m + i] -= *w;
                *w = right[c * m + i];
            }
            left[i * m + i] = akk;
            // downdate the norms (dlaqp2), marking those that must be recomputed: one
            // branch-free pass over the trailing columns (the same arithmetic per column),
            // then the marks
            if i + 1 < m {
                let (cn, cn0, row) = (&mut cn[i + 1..n], &cn0[i + 1..n], &b.w[..n - i - 1]);
                let redo = &mut b.redo[..n - i - 1];
                for c in 0..n - i - 1 {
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
            let vs = &left[j * m..];
            for c0 in (r0..n).step_by(4) {
                let nc = (n - c0).min(4);
                for t in 0..kb {
                    for e in 0..4 {
                        b.bq[4 * t + e] = if e < nc { -f[t * nf + (c0 + e - j)] } else { 0.0 };
                    }
                }
                panel(&mut right[(c0 - r0) * m..], m, nc, r0, m, vs, m, &b.bq, Inner::Range(0, kb), false);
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
    let mut pvt = i;
    for c in i + 1..n {
        if cn[c] > cn[pvt] {
            pvt = c;
        }
    }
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

#[cfg(test)]
#[path = "jacobi_qr_tests.rs"]
mod tests;
