//! The one-sided Jacobi sweeps of [`crate::linalg::jacobi`] and their preconditioner.
//!
//! Algorithm, on the lower-trapezoidal `X = R^T` (`n x k`, column-major, `n >= k`) of the
//! pivoted QR `A P = Q R`:
//! 1. preconditioner ([`Preconditioner::apply`]): the Gram matrix `G = X^T X` (lower
//!    triangle, each entry one sequential sum, by the register-blocked product of
//!    [`crate::linalg::jacobi_gemm`]; the sums of an eight-row block start at its first
//!    row, skipping the zeros of the trapezoidal `X`), its eigenvectors `V0` by the
//!    crate's fast dense symmetric solver ([`SymEigen`], Householder tridiagonalization
//!    and implicit QL/QR), ordered by decreasing eigenvalue, and `X <- X V0` (the same
//!    product kernel, each entry a sequential sum over the rows of `V0`, so the bits
//!    depend only on the inputs and the CPU). When no pair of columns of `X` is beyond the sweeps'
//!    rotation tolerance (read off `G`), `V0 = I`: the plain sweep rotates nothing and
//!    `V0` could only mix the columns. `X V0` has columns orthogonal up to the
//!    resolution of the fast solve (`eps ||G||` on `G`), so the sweeps that finish the
//!    job rotate few pairs: on the factor of the example gear one sweep with rotations
//!    and one or two without, instead of five to seven sweeps that rotate almost every
//!    pair. Above [`FAST_MAX_N`] columns, or when the fast solver declines `G` (out of
//!    its range, not converged), `V0 = I`: the plain path.
//! 2. guided sweep ([`Preconditioner::guided_sweep`], after `X V0`): the first sweep's
//!    rotations are tiny (`V0` resolves `G`'s small eigenvalues only to `eps ||G||`, so
//!    about a quarter of the pairs of `X V0` fail the test, all by angles far below
//!    `sqrt(eps)`), and their angles hardly depend on each other. So they all come from
//!    one Gram matrix `G1 = (X V0)^T (X V0)` (the product kernel, a fraction of the cost
//!    of a dot product per pair): every pair failing the test on `G1` whose rotation,
//!    from `g1_pp`, `g1_qq`, `g1_pq`, has `|t| <=` [`GUIDED_MAX_T`] is rotated, in cyclic
//!    order, each rotation applied to the columns exactly as the sweeps apply theirs.
//!    Then the Gram matrix `G2` of the columns as they are seeds the sweeps: a pair that
//!    passes the test on `G2` counts as tested, so the first fresh sweep forms dot
//!    products only for the few pairs that fail there and for those whose columns it
//!    rotates. On the p = 12 mistuned gear factor: 1012 guided rotations, then 4 in the
//!    first fresh sweep and none in the second (before: 1012 and 2 rotations in three
//!    fresh sweeps).
//! 3. sweeps ([`sweeps`]): cyclic over the pairs (p, q), de Rijk's pivoting (before each
//!    p the column of largest norm among p..k moves to p), a rotation whenever
//!    `|x_p . x_q| > tol ||x_p|| ||x_q||` with `tol = sqrt(n) eps`, stopping after a
//!    sweep without rotation. The rotations are not accumulated: the right singular
//!    vectors of `A` are the normalized columns (see [`crate::linalg::jacobi`]), so the
//!    values-only and the vectors paths run the same arithmetic and their singular
//!    values are bit-identical. A pair whose columns are unchanged since it last passed
//!    the test with exact norms is not tested again ([`SweepMarks`]: the test would
//!    repeat itself bit for bit), and the dot products of `x_p` are formed four at a time
//!    ([`crate::linalg::jacobi_kernels`], the one-column arithmetic): the same operations
//!    and bits as testing every pair afresh, one at a time.
//!
//! Accuracy of the preconditioner. The computed `X V0` is `(X + dX) W` with `W` exactly
//! orthogonal (the nearest orthogonal matrix to the computed `V0`, which is orthonormal
//! to `O(k eps)`) and `dX` small row by row: row `i` of the product is the row `x_i` of
//! `X` times `V0`, so its error is at most `k eps ||x_i||` (fixed-order sums), and the
//! departure of `V0` from `W` adds `O(k eps) ||x_i||` more. That is the class of error
//! the Jacobi rotations themselves commit (each rotation of two columns changes every
//! row by `O(eps)` times that row's norm), so the whole Jacobi step, preconditioner
//! included, is row-wise backward stable, and the dgejsv bound
//! `|sigma~_i - sigma_i| <= c n eps kappa(C) sigma_i` of [`crate::linalg::jacobi`] stands
//! with a slightly larger `c`. Nothing of the accuracy rests on the quality of `V0`:
//! for a graded matrix the fast solve resolves the eigenvectors of `G`'s small
//! eigenvalues poorly (`eps ||G||` absolutely), which leaves `X V0`'s small columns
//! mixed, and the sweeps then rotate them apart as they would have without `V0`; a
//! poor `V0` costs sweeps, never accuracy. Measured (jacobi_sweeps tests, factored and
//! structured tests, the 40-digit references of tests/test_accuracy.py): the singular
//! values of the preconditioned and the plain paths agree to a few `k eps` relatively on
//! graded random matrices with spreads up to 1e13 and on the gear factors.
//!
//! The guided sweep changes nothing of this: its rotations are exact rotations of two
//! columns (row-wise backward stable, as any rotation of the sweeps), only their angles
//! come from `G1` instead of fresh dot products, and an angle affects convergence, never
//! accuracy. Its bound `|t| <= sqrt(eps)` keeps it to the regime where the angles are
//! those a fresh sweep would compute up to second order: a rotation of `(p, q)`
//! changes a later `x_p . x_r` by `t x_q . x_r`, a product of two relative
//! non-orthogonalities that is far below the test; larger angles (nearly equal
//! columns) are left to the fresh sweeps. The seed changes which inner products the
//! stopping test reads: a pair passes when `|g2_pq| <= tol sqrt(g2_pp g2_qq)` with
//! `G2`'s entries (each one sequential sum) instead of [`dot`]'s (eight partial sums),
//! the same inner products rounded differently, so the final columns are orthogonal
//! to the same `sqrt(n) eps` up to that rounding (measured on the gear factors: the
//! worst pair at 1.01 tol by fresh dot products, test
//! `guided_sweep_leaves_the_sweeps_little_to_do`). The sweeps' result is what the
//! singular values and vectors are read from, so the values-only and the vectors
//! paths still run the same arithmetic.

use crate::error::SolveError;
use crate::linalg::eigen::FAST_MAX_N;
use crate::linalg::jacobi_gemm::{pack_rows, panel_packed, Inner};
use crate::linalg::jacobi_kernels::{dot, dots};
use crate::linalg::symmetric::SymEigen;

/// At most this many Jacobi sweeps (2 or 3 are typical with the preconditioner, 5 or 6
/// without).
pub const MAX_SWEEPS: usize = 40;

/// Buffers of the preconditioner: the fast symmetric solver (built for the size of the
/// first `X` it meets, rebuilt only when the size changes), `G` and scratch.
pub(crate) struct Preconditioner {
    /// off: always `V0 = I` (the plain path; tests and comparisons)
    pub(crate) enabled: bool,
    eig: Option<SymEigen>,
    /// `G = X^T X` (k x k, column-major, lower triangle)
    g: Vec<f64>,
    /// eigenvalues of `G` (ascending), then the eigenvectors before reordering
    vals: Vec<f64>,
    vecs: Vec<f64>,
    /// the left factor of a product packed in blocks of eight rows (`X^T` for a Gram
    /// matrix, `X` for `X V0`) and one packed panel of the right factor
    xt: Vec<f64>,
    bq: Vec<f64>,
    /// the guided sweep's pairs `(p, q, g1_pq)` and their rotations `(t, c, s)`
    pairs: Vec<(u32, u32, f64)>,
    rots: Vec<(f64, f64, f64)>,
    /// `Some(k)` while `g` holds the Gram matrix of the `k` columns `apply` returned
    gram_of: Option<usize>,
}

impl Preconditioner {
    pub(crate) fn new() -> Self {
        Preconditioner { enabled: true, eig: None, g: Vec::new(), vals: Vec::new(), vecs: Vec::new(), xt: Vec::new(), bq: Vec::new(), pairs: Vec::new(), rots: Vec::new(), gram_of: None }
    }

    /// `X <- X V0` for the lower-trapezoidal `x` (`rows x cols`, column-major, `rows >=
    /// cols`: column `i` is zero above row `i`, which the Gram matrix and the product
    /// skip), `V0` the orthonormal eigenvectors of `X^T X` by decreasing eigenvalue.
    /// Returns false, with `x` untouched, when the preconditioner is off, `cols` exceeds
    /// [`FAST_MAX_N`], the columns are already orthogonal to the sweeps' tolerance or the
    /// fast solver declines `X^T X`: then `V0 = I`. Inlined into the caller's code for
    /// its instruction set (the Jacobi SVD's AVX2 build).
    #[inline(always)]
    pub(crate) fn apply(&mut self, x: &mut [f64], rows: usize, cols: usize) -> bool {
        let (n, k) = (rows, cols);
        self.gram_of = None;
        if !self.enabled || !(2..=FAST_MAX_N).contains(&k) {
            return false;
        }
        if self.eig.as_ref().is_none_or(|e| e.n() != k) {
            self.eig = Some(SymEigen::with_divide_and_conquer(k));
            self.vals.resize(k, 0.0);
            self.vecs.resize(k * k, 0.0);
        }
        self.g.resize(self.g.len().max(k * k), 0.0);
        let (g, vals, vecs) = (&mut self.g[..k * k], &mut self.vals[..k], &mut self.vecs[..k * k]);
        // G = X^T X, lower triangle (and a little above), each entry one sequential sum
        // over the rows from the first that is not an exact zero of both columns
        gram(x, n, k, g, &mut self.xt, true);
        // columns already orthogonal to the sweeps' tolerance: the plain sweep rotates
        // nothing, V0 would only mix them (a column-graded Q D2, for example)
        let tol = rotation_tol(n);
        let orthogonal = (0..k).all(|j| (j + 1..k).all(|i| g[j * k + i].abs() <= tol * (g[j * k + j].sqrt() * g[i * k + i].sqrt())));
        if orthogonal {
            return false;
        }
        let Some(eig) = self.eig.as_mut() else { return false };
        if eig.solve(g, vals, Some(vecs)).is_err() {
            return false;
        }
        // X <- X V0, column j = sum_l V0[l, j] x_l (x_l zero above row l), l ascending;
        // V0's columns by decreasing eigenvalue, the order de Rijk's pivoting would pick
        pack_rows(x, n, false, 0, n, k, &mut self.xt);
        let bq = &mut self.bq;
        bq.resize(4 * k, 0.0);
        for j0 in (0..k).step_by(4) {
            let nc = (k - j0).min(4);
            if nc == 4 {
                let cols: [&[f64]; 4] = std::array::from_fn(|c| &vecs[(k - 1 - (j0 + c)) * k..][..k]);
                for (l, b) in bq.chunks_exact_mut(4).enumerate() {
                    for c in 0..4 {
                        b[c] = cols[c][l];
                    }
                }
            } else {
                for l in 0..k {
                    for c in 0..4 {
                        bq[4 * l + c] = if c < nc { vecs[(k - 1 - (j0 + c)) * k + l] } else { 0.0 };
                    }
                }
            }
            panel_packed(&mut x[j0 * n..n * k], n, nc, 0, n, &self.xt, 0, k, bq, 4, Inner::Lower(0, k), true);
        }
        self.guided_sweep(x, n, k);
        true
    }

    /// One Jacobi sweep over the columns of `X V0` (`rows x cols`, full) whose angles
    /// all come from one Gram matrix `G1 = (X V0)^T (X V0)` (product kernel, lower
    /// triangle) instead of a fresh dot product per pair: a pair (p, q) is rotated when
    /// `|g1_pq| > tol sqrt(g1_pp g1_qq)` (the sweeps' test on `G1`) and its rotation,
    /// computed from `g1_pp`, `g1_qq` and `g1_pq`, has `|t| <=` [`GUIDED_MAX_T`]; the
    /// rotations are applied to the columns in cyclic order (p ascending, then q), each
    /// as in [`sweeps`]. Returns the number of rotations.
    #[inline(always)]
    fn guided_sweep(&mut self, x: &mut [f64], rows: usize, cols: usize) -> usize {
        let (n, k) = (rows, cols);
        self.g.resize(self.g.len().max(k * k), 0.0);
        self.vals.resize(self.vals.len().max(k), 0.0);
        gram(x, n, k, &mut self.g[..k * k], &mut self.xt, false);
        let g = &self.g[..k * k];
        let tol = rotation_tol(n);
        let r = &mut self.vals[..k];
        for j in 0..k {
            r[j] = g[j * k + j].sqrt();
        }
        // the pairs to rotate, then their rotations (independent of each other: no
        // chain of divisions and roots from one rotation to the next)
        let pairs = &mut self.pairs;
        pairs.clear();
        for p in 0..k.saturating_sub(1) {
            let col = &g[p * k..(p + 1) * k];
            for q in p + 1..k {
                if col[q].abs() > tol * (r[p] * r[q]) && r[p] != 0.0 && r[q] != 0.0 {
                    pairs.push((p as u32, q as u32, col[q]));
                }
            }
        }
        let rots = &mut self.rots;
        rots.clear();
        // four at a time in vectors (the same operations, correctly rounded: the bits of
        // [`rotation`] one at a time), the rest one at a time
        let quads = pairs.len() / 4 * 4;
        for four in pairs[..quads].chunks_exact(4) {
            let (mut al, mut be, mut gg) = ([0.0; 4], [0.0; 4], [0.0; 4]);
            for (e, &(p, q, gpq)) in four.iter().enumerate() {
                (al[e], be[e], gg[e]) = (g[p as usize * k + p as usize], g[q as usize * k + q as usize], gpq);
            }
            rots.extend(rotations4(al, be, gg));
        }
        rots.extend(pairs[quads..].iter().map(|&(p, q, gpq)| rotation(g[p as usize * k + p as usize], g[q as usize * k + q as usize], gpq)));
        let mut count = 0;
        for (&(p, q, _), &(t, c, s)) in pairs.iter().zip(rots.iter()) {
            if !(t.abs() <= GUIDED_MAX_T) {
                continue;
            }
            count += 1;
            let (p, q) = (p as usize, q as usize);
            let (lo, hi) = x.split_at_mut(q * n);
            let (xp, xq) = (&mut lo[p * n..(p + 1) * n], &mut hi[..n]);
            if c == 1.0 {
                rotate_small(xp, xq, s);
            } else {
                rotate(xp, xq, c, s);
            }
        }
        // the Gram matrix of the columns as they are now, for the sweeps' first tests
        if count > 0 {
            gram(x, n, k, &mut self.g[..k * k], &mut self.xt, false);
        }
        self.gram_of = Some(k);
        count
    }

    /// The Gram matrix (`cols x cols`, column-major, lower triangle) of the columns the
    /// last [`Preconditioner::apply`] returned, when it returned true (then the product
    /// kernel's `X^T X` of those columns exactly as they are), for [`sweeps`]' seed.
    pub(crate) fn gram(&self, cols: usize) -> Option<&[f64]> {
        (self.gram_of == Some(cols)).then(|| &self.g[..cols * cols])
    }
}

/// `g = X^T X` (lower triangle and a little above: every entry of the panels of four
/// columns from the diagonal down), each entry one sequential sum over the rows by the
/// product kernel, of the full column-major `rows x cols` `x`; `xp` scratch (`X^T` packed
/// in blocks of eight of its rows by [`pack_rows`], which is also the packed right
/// factor `X`: no other copy). With
/// `lower_trapezoidal` (`x_i` zero above row `i`, as `X = R^T`), row `i` of `X^T` is
/// zero before column `i`, and the sums of an eight-row block start at its first row
/// ([`Inner::Upper`]): the terms skipped lead each sum and are exact zeros, so every
/// entry has the bits of the sum over all rows at about half the multiplications (the
/// blocks are those of the packing, from row 0: a panel from row `j0` starts in the
/// block of `j0`, and the exact zeros its sums add in front change no bit either).
#[inline(always)]
fn gram(x: &[f64], rows: usize, cols: usize, g: &mut [f64], xp: &mut Vec<f64>, lower_trapezoidal: bool) {
    let (n, k) = (rows, cols);
    pack_rows(x, n, true, 0, k, n, xp);
    let inner = if lower_trapezoidal { Inner::Upper(0, n) } else { Inner::Range(0, n) };
    for j0 in (0..k).step_by(4) {
        let nc = (k - j0).min(4);
        // B's rows: X[l, j0..j0 + 4], half of the packed block of j0 (stride 8)
        let b = &xp[8 * n * (j0 / 8) + j0 % 8..];
        panel_packed(&mut g[j0 * k..], k, nc, j0, k, xp, 0, n, b, 8, inner, true);
    }
}

/// The largest rotation (`|tan|`) of [`Preconditioner::guided_sweep`]: `sqrt(eps)`, the
/// angles whose cosine rounds to 1 (about). The angles come from one Gram matrix, so a
/// rotation of `x_p` changes the later `x_p . x_r` by `t x_q . x_r`; below this bound
/// that second-order change is far below the rotation test for every pair, so the
/// sweep does what a fresh sweep would do (the larger angles, of nearly equal columns,
/// are left to [`sweeps`], which computes them afresh).
pub(crate) const GUIDED_MAX_T: f64 = 1.4901161193847656e-8;

/// The rotation `(t, c, s)` (tangent, cosine, sine) of the smaller angle that makes
/// `x_p . x_q` zero, from `alpha = ||x_p||^2`, `beta = ||x_q||^2` and `g = x_p . x_q`
/// (Hestenes / Rutishauser).
#[inline(always)]
pub(crate) fn rotation(alpha: f64, beta: f64, g: f64) -> (f64, f64, f64) {
    let zeta = (beta - alpha) / (2.0 * g);
    let t = if zeta.abs() > 1e150 {
        0.5 / zeta
    } else {
        zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt())
    };
    let c = 1.0 / (1.0 + t * t).sqrt();
    (t, c, c * t)
}

/// [`rotation`] of four pairs, in AVX2 vectors when the CPU has them (the same
/// operations in the same order, each correctly rounded: the same bits).
#[inline(always)]
fn rotations4(alpha: [f64; 4], beta: [f64; 4], g: [f64; 4]) -> [(f64, f64, f64); 4] {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the feature was detected at run time.
        return unsafe { rotations4_avx2(alpha, beta, g) };
    }
    std::array::from_fn(|e| rotation(alpha[e], beta[e], g[e]))
}

/// SAFETY: AVX2 present.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn rotations4_avx2(alpha: [f64; 4], beta: [f64; 4], g: [f64; 4]) -> [(f64, f64, f64); 4] {
    use std::arch::x86_64::*;
    let (a, b, g) = (_mm256_loadu_pd(alpha.as_ptr()), _mm256_loadu_pd(beta.as_ptr()), _mm256_loadu_pd(g.as_ptr()));
    let one = _mm256_set1_pd(1.0);
    let sign = _mm256_set1_pd(-0.0);
    let zeta = _mm256_div_pd(_mm256_sub_pd(b, a), _mm256_mul_pd(_mm256_set1_pd(2.0), g));
    let abs = _mm256_andnot_pd(sign, zeta);
    // signum: 1 with the sign of zeta (zeta is never NaN here: g != 0)
    let signum = _mm256_or_pd(_mm256_and_pd(sign, zeta), one);
    let near = _mm256_div_pd(signum, _mm256_add_pd(abs, _mm256_sqrt_pd(_mm256_add_pd(one, _mm256_mul_pd(zeta, zeta)))));
    let far = _mm256_div_pd(_mm256_set1_pd(0.5), zeta);
    let t = _mm256_blendv_pd(near, far, _mm256_cmp_pd::<_CMP_GT_OQ>(abs, _mm256_set1_pd(1e150)));
    let c = _mm256_div_pd(one, _mm256_sqrt_pd(_mm256_add_pd(one, _mm256_mul_pd(t, t))));
    let s = _mm256_mul_pd(c, t);
    let (mut tt, mut cc, mut ss) = ([0.0; 4], [0.0; 4], [0.0; 4]);
    _mm256_storeu_pd(tt.as_mut_ptr(), t);
    _mm256_storeu_pd(cc.as_mut_ptr(), c);
    _mm256_storeu_pd(ss.as_mut_ptr(), s);
    [(tt[0], cc[0], ss[0]), (tt[1], cc[1], ss[1]), (tt[2], cc[2], ss[2]), (tt[3], cc[3], ss[3])]
}

/// The sweeps rotate a pair of columns (length `rows`) when
/// `|x_p . x_q| > rotation_tol(rows) ||x_p|| ||x_q||`: `sqrt(rows) eps`.
#[inline(always)]
fn rotation_tol(rows: usize) -> f64 {
    (rows as f64).sqrt() * f64::EPSILON
}

/// What the sweeps know of each pair of columns, so that a pair whose columns have not
/// changed since it last passed the test is not tested again: the test would compute
/// the same dot product from the same columns, compare it with the same exact norms and
/// pass again. Everything is kept by position and moves with the columns (de Rijk's
/// swaps, [`SweepMarks::swap`]); a column's `stamp` is the time of its last change, a
/// pair's `passed` the time of its last pass with both norms exact (`exact`: the norm is
/// `dot(c, c)` of the column as it is, not an update formula's). Skipping such a pair
/// changes no operation of the sweeps, so the results are the same bits; it saves most
/// of the dot products of the last sweeps, which rotate few pairs or none. The pairs of
/// one column `p` are read from row `p` of `passed` (both halves kept), contiguous: the
/// scan for the next pairs to test is a few loads and compares per pair.
pub(crate) struct SweepMarks {
    k: usize,
    stamp: Vec<u32>,
    exact: Vec<bool>,
    /// k x k by position (row p, column q and row q, column p alike)
    passed: Vec<u32>,
    time: u32,
    /// `sqrt(sq[j])` by position, kept with `sq` (the same bits as taking the root at
    /// every test, without a root per pair)
    norm: Vec<f64>,
}

impl SweepMarks {
    pub(crate) fn new() -> Self {
        SweepMarks { k: 0, stamp: Vec::new(), exact: Vec::new(), passed: Vec::new(), time: 0, norm: Vec::new() }
    }

    /// Nothing known, `k` columns.
    fn reset(&mut self, k: usize) {
        self.k = k;
        self.stamp.clear();
        self.stamp.resize(k, 1);
        self.exact.clear();
        self.exact.resize(k, true);
        self.passed.clear();
        self.passed.resize(k * k, 0);
        self.time = 1;
        self.norm.clear();
        self.norm.resize(k, 0.0);
    }

    /// Whether the pair at positions (p, q) passed with exact norms and neither column changed since.
    #[inline(always)]
    fn known(&self, p: usize, q: usize) -> bool {
        let t = self.passed[p * self.k + q];
        t > self.stamp[p] && t > self.stamp[q]
    }

    #[inline(always)]
    fn pass(&mut self, p: usize, q: usize) {
        if self.exact[p] && self.exact[q] {
            self.time += 1;
            self.mark(p, q, self.time);
        }
    }

    #[inline(always)]
    fn mark(&mut self, p: usize, q: usize, t: u32) {
        let k = self.k;
        self.passed[p * k + q] = t;
        self.passed[q * k + p] = t;
    }

    #[inline(always)]
    fn changed(&mut self, p: usize, exact: bool) {
        self.time += 1;
        self.stamp[p] = self.time;
        self.exact[p] = exact;
    }

    /// The columns at positions p and q trade places (what is known of them with them).
    #[inline(always)]
    fn swap(&mut self, p: usize, q: usize) {
        let k = self.k;
        self.stamp.swap(p, q);
        self.exact.swap(p, q);
        self.norm.swap(p, q);
        let (lo, hi) = (p.min(q), p.max(q));
        let (a, b) = self.passed.split_at_mut(hi * k);
        a[lo * k..(lo + 1) * k].swap_with_slice(&mut b[..k]);
        for r in 0..k {
            self.passed.swap(r * k + p, r * k + q);
        }
    }
}

/// One-sided Jacobi on the `cols` columns (length `rows`) of `x` (column-major); `sq`
/// receives squared column norms (the rotations are not accumulated: the caller
/// normalizes the columns). Sweeps until every pair has
/// `|x_p . x_q| <= sqrt(rows) eps ||x_p|| ||x_q||`; returns their number. With `seed`,
/// the Gram matrix of the columns as they are (`cols x cols`, column-major, lower
/// triangle: [`Preconditioner::gram`]), the pairs that pass the test on it count as
/// tested before the first sweep (see the module doc). A pair is
/// tested with a fresh dot product unless `marks` shows that the test would repeat its
/// last pass ([`SweepMarks`]); the dot products of `x_p` with the pairs to test are
/// formed four at a time (the same bits as one at a time; after a rotation, which
/// changes `x_p`, the rest anew).
#[inline(always)]
pub(crate) fn sweeps(x: &mut [f64], rows: usize, cols: usize, sq: &mut [f64], marks: &mut SweepMarks, seed: Option<&[f64]>) -> Result<usize, SolveError> {
    let (n, k) = (rows, cols);
    let tol = rotation_tol(n);
    marks.reset(k);
    if let Some(g) = seed {
        // the pairs that pass the test on the Gram matrix of the columns as they are
        // count as tested (with exact norms: the Gram's diagonal)
        let r = &mut marks.norm;
        for j in 0..k {
            r[j] = g[j * k + j].sqrt();
        }
        marks.time = 2;
        for p in 0..k {
            for q in p + 1..k {
                if g[p * k + q].abs() <= tol * (marks.norm[p] * marks.norm[q]) {
                    marks.mark(p, q, 2);
                }
            }
        }
    }
    for sweep in 1..=MAX_SWEEPS {
        // exact norms at the start of every sweep (the updates below drift by ~eps)
        for j in 0..k {
            let c = &x[j * n..(j + 1) * n];
            sq[j] = dot(c, c);
        }
        marks.exact[..k].fill(true);
        for (r, &s) in marks.norm.iter_mut().zip(sq.iter()) {
            *r = s.sqrt();
        }
        let mut rotated = false;
        for p in 0..k.saturating_sub(1) {
            // de Rijk: the largest remaining column first
            let big = largest_from(&sq[..k], p);
            if big != p {
                swap_cols(x, n, p, big);
                sq.swap(p, big);
                marks.swap(p, big);
            }
            if sq[p] == 0.0 {
                break; // every remaining column is zero
            }
            let mut q0 = p + 1;
            while q0 < k {
                // the next (up to) four pairs to test and their dot products
                let (mut cand, mut nc, mut r) = ([0usize; 4], 0, q0);
                while r < k && nc < 4 {
                    if sq[r] != 0.0 && !marks.known(p, r) {
                        cand[nc] = r;
                        nc += 1;
                    }
                    r += 1;
                }
                let d = {
                    let (xp, col) = (&x[p * n..(p + 1) * n], |c: usize| &x[c * n..(c + 1) * n]);
                    if nc == 4 {
                        dots(xp, [col(cand[0]), col(cand[1]), col(cand[2]), col(cand[3])])
                    } else {
                        std::array::from_fn(|b| if b < nc { dot(xp, col(cand[b])) } else { 0.0 })
                    }
                };
                q0 = r;
                for (&q, &g) in cand[..nc].iter().zip(&d) {
                    let (alpha, beta) = (sq[p], sq[q]);
                    if g.abs() <= tol * (marks.norm[p] * marks.norm[q]) {
                        marks.pass(p, q);
                        continue;
                    }
                    rotated = true;
                    let (lo, hi) = x.split_at_mut(q * n);
                    let (xp, xq) = (&mut lo[p * n..(p + 1) * n], &mut hi[..n]);
                    // the smaller rotation annihilating x_p . x_q
                    let (t, c, s) = rotation(alpha, beta, g);
                    if c == 1.0 {
                        rotate_small(xp, xq, s);
                    } else {
                        rotate(xp, xq, c, s);
                    }
                    // norms by the update formulas (exact in exact arithmetic); the shrinking
                    // one is recomputed when cancellation could cost more than a few eps
                    let (new_p, new_q) = (alpha - t * g, beta + t * g);
                    let (redo_p, redo_q) = (new_p < 0.5 * alpha, new_q < 0.5 * beta);
                    sq[p] = if redo_p { dot(xp, xp) } else { new_p };
                    sq[q] = if redo_q { dot(xq, xq) } else { new_q };
                    marks.norm[p] = sq[p].sqrt();
                    marks.norm[q] = sq[q].sqrt();
                    marks.changed(p, redo_p);
                    marks.changed(q, redo_q);
                    // x_p changed: the pairs after q get fresh dot products
                    q0 = q + 1;
                    break;
                }
            }
        }
        if !rotated {
            return Ok(sweep);
        }
    }
    Err(SolveError::Eigen(format!("one-sided Jacobi did not converge in {MAX_SWEEPS} sweeps")))
}

/// de Rijk's pivot: the index of the largest of `sq[p..]` (the first on ties; `sq` the
/// squared column norms).
#[inline(always)]
pub(crate) fn largest_from(sq: &[f64], p: usize) -> usize {
    let mut big = p;
    for q in p + 1..sq.len() {
        if sq[q] > sq[big] {
            big = q;
        }
    }
    big
}

#[inline(always)]
fn swap_cols(x: &mut [f64], n: usize, p: usize, q: usize) {
    let (lo, hi) = x.split_at_mut(q * n);
    lo[p * n..(p + 1) * n].swap_with_slice(&mut hi[..n]);
}

/// x_p <- c x_p - s x_q, x_q <- s x_p + c x_q.
#[inline(always)]
fn rotate(xp: &mut [f64], xq: &mut [f64], c: f64, s: f64) {
    for (a, b) in xp.iter_mut().zip(xq.iter_mut()) {
        let (u, w) = (*a, *b);
        *a = c * u - s * w;
        *b = s * u + c * w;
    }
}

/// [`rotate`] with `c == 1` (the rounded cosine of a tiny angle): two axpys.
#[inline(always)]
fn rotate_small(xp: &mut [f64], xq: &mut [f64], s: f64) {
    for (a, b) in xp.iter_mut().zip(xq.iter_mut()) {
        let (u, w) = (*a, *b);
        *a = u - s * w;
        *b = s * u + w;
    }
}

/// Insertion sort of `sq` descending, moving the columns (length n) of `x` alike.
pub(crate) fn sort_desc(sq: &mut [f64], x: &mut [f64], n: usize) {
    let k = sq.len();
    for i in 1..k {
        let mut j = i;
        while j > 0 && sq[j - 1] < sq[j] {
            sq.swap(j - 1, j);
            swap_cols(x, n, j - 1, j);
            j -= 1;
        }
    }
}

#[cfg(test)]
#[path = "jacobi_sweeps_tests.rs"]
pub(crate) mod tests;
