//! The matrix-product kernel of the Jacobi SVD ([`crate::linalg::jacobi`]): the Gram
//! matrix `X^T X` and the product `X V0` of its preconditioner, and the trailing update
//! of its blocked pivoted QR, all as `C (+)= A B` on panels of four columns of `C`.
//!
//! Arithmetic: every entry is one sequential sum in the order of the inner index,
//! `c_rj <- (((c_rj + a_r,l0 b_l0,j) + a_r,l0+1 b_l0+1,j) + ...)` (from 0 when the
//! panel is overwritten), each product rounded before its addition (no FMA). So the
//! bits of an entry depend on its operands and the range of the inner index only, not
//! on the blocking, the instruction set or the thread. The speed comes from the
//! register block: eight rows by four columns of `C` in sixteen accumulators (two
//! 4-wide vectors per column), each loaded element of `A` used four times and each of
//! `B` eight times, which makes the product bound by the floating-point units rather
//! than by loads and stores as the one-column axpys and dots are.
//!
//! The last rows of a block (fewer than eight): a panel that overwrites `C` with the
//! same inner range for every row computes the last eight rows as one more block (rows
//! it repeats get the same bits again); otherwise one row at a time with its four
//! columns' sums in flight together (the rows of one sum in order, as everywhere).
//! Before, each of those sums ran alone, a chain of dependent additions, and the tails
//! took about a fifth of the kernel's time at 90 columns.
//!
//! `B` is packed by the caller, one panel at a time: `bq[4 l + c] = B[l, j0 + c]`
//! (columns past the end of `B` zero), so the four values of one inner step are
//! adjacent.
//!
//! [`panel_packed`] is the same product with `A` packed too ([`pack_rows`]: blocks of
//! eight rows, the eight entries of one inner step adjacent, row blocks padded with
//! zeros), used by the Jacobi SVD's Grams, `X V0` and the QR's trailing update: the
//! kernel then streams `A` sequentially (one cache line per inner step instead of one
//! or two strided ones), the last rows of a panel are one more padded block instead of
//! a row-at-a-time tail, and a Gram matrix `X^T X` needs one packing only (the packed
//! `X^T` holds `B = X` too, read at stride 8). The inner loop is then at the machine's
//! rate for separate multiplies and additions (two of each per cycle: 8 multiply-adds
//! per cycle, about 25 G/s on the test machine, measured in isolation); what remains
//! of the products' time is the packing and the short inner ranges of the triangles.

/// How far the inner index runs for a block of rows.
#[derive(Clone, Copy)]
pub(crate) enum Inner {
    /// `l0..l1` for every row
    Range(usize, usize),
    /// `l0..min(l1, r_end)` for the rows `..r_end` of a block: `A[r, l] = 0` for `l > r`
    /// (a lower-trapezoidal `A`, whose stored zeros above the diagonal are skipped
    /// eight rows at a time: each skipped term is an exact zero)
    Lower(usize, usize),
    /// `max(l0, r_start)..l1` for a block of rows from `r_start`: `A[r, l] = 0` for
    /// `l < r` (an upper-trapezoidal `A`, such as `X^T` of the lower-trapezoidal `X`
    /// of a Gram matrix); the skipped terms lead each sum and are exact zeros, and a sum
    /// from `+0.0` stays `+0.0` through them, so the bits are those of the full range
    Upper(usize, usize),
}

/// `C[r, c] (+)= sum_l A[r, l] bq[4 l + c]` for the rows `r0..r1` and the columns
/// `c < nc <= 4` of the column-major `c` (leading dimension `ldc`), `A` column-major
/// (`lda`), the inner index as `inner` says; `C` overwritten (from 0) when `zero`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn panel(c: &mut [f64], ldc: usize, nc: usize, r0: usize, r1: usize, a: &[f64], lda: usize, bq: &[f64], inner: Inner, zero: bool) {
    assert!(nc <= 4 && r1 <= ldc && r1 <= lda && (nc == 0 || (nc - 1) * ldc + r1 <= c.len()), "gemm panel: C out of range");
    let l1 = match inner {
        Inner::Range(_, l1) | Inner::Lower(_, l1) | Inner::Upper(_, l1) => l1,
    };
    assert!(bq.len() >= 4 * l1 && (l1 == 0 || (l1 - 1) * lda + r1 <= a.len()), "gemm panel: A or B out of range");
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the feature was detected at run time; the ranges were checked.
        return unsafe { avx2::panel(c, ldc, nc, r0, r1, a, lda, bq, inner, zero) };
    }
    let mut r = r0;
    while r < r1 {
        let re = (r + 8).min(r1);
        let (l0, le) = bounds(inner, r + 8);
        for rr in r..re {
            for j in 0..nc {
                let mut s = if zero { 0.0 } else { c[j * ldc + rr] };
                for l in l0..le {
                    s += a[l * lda + rr] * bq[4 * l + j];
                }
                c[j * ldc + rr] = s;
            }
        }
        r = re;
    }
}

/// The inner range of a block of rows ending before `r_end` (blocks of eight rows from
/// `r0`, the same in both builds).
#[inline(always)]
fn bounds(inner: Inner, r_end: usize) -> (usize, usize) {
    match inner {
        Inner::Range(l0, l1) => (l0, l1),
        Inner::Lower(l0, l1) => (l0, l1.min(r_end)),
        Inner::Upper(l0, l1) => (l0.max(r_end - 8), l1),
    }
}

/// Rows `r0..r1` of `A` packed in blocks of eight rows for [`panel_packed`]:
/// `ap[8 len b + 8 l + i] = A[r0 + 8 b + i, l]` for `l < len` (rows past `r1` zero), `A`
/// column-major (`lda`) or, with `transposed`, given by its transpose (`A[r, l] =
/// a[r lda + l]`). The eight entries of one inner step of a block are adjacent, and
/// the steps one after another: the kernel streams a block with sequential loads
/// instead of one strided column segment per step. A transposed packing of `X^T` is
/// also the packed right factor of `X^T X` (block `b` holds `X[l, 8 b..8 b + 8]`, the
/// `B` rows of two panels of four columns at stride 8).
#[inline(always)]
pub(crate) fn pack_rows(a: &[f64], lda: usize, transposed: bool, r0: usize, r1: usize, len: usize, ap: &mut Vec<f64>) {
    let blocks = (r1 - r0).div_ceil(8);
    ap.clear();
    ap.resize(blocks * 8 * len, 0.0);
    for (b, dst) in ap.chunks_exact_mut(8 * len).enumerate() {
        let rows = (r1 - r0 - 8 * b).min(8);
        let first = r0 + 8 * b;
        if transposed && rows == 8 {
            let src: [&[f64]; 8] = std::array::from_fn(|i| &a[(first + i) * lda..][..len]);
            for (l, d) in dst.chunks_exact_mut(8).enumerate() {
                for i in 0..8 {
                    d[i] = src[i][l];
                }
            }
        } else if transposed {
            for i in 0..rows {
                let src = &a[(first + i) * lda..][..len];
                for (d, &e) in dst.chunks_exact_mut(8).zip(src) {
                    d[i] = e;
                }
            }
        } else if rows == 8 {
            for (l, d) in dst.chunks_exact_mut(8).enumerate() {
                let src: &[f64; 8] = a[l * lda + first..][..8].try_into().expect("eight rows");
                d.copy_from_slice(src);
            }
        } else {
            for (l, d) in dst.chunks_exact_mut(8).enumerate() {
                d[..rows].copy_from_slice(&a[l * lda + first..][..rows]);
            }
        }
    }
}

/// [`panel`] with `A` packed by [`pack_rows`] from row `rp` (blocks of eight rows from
/// `rp`, `len` inner steps each) and `B`'s row `l` at `bq[ldb l..ldb l + 4]` (`ldb = 4`
/// for a packed panel, 8 for half a block of [`pack_rows`]): the rows `r0..r1` of `C`
/// (`rp <= r0`; `r1` at most the packed rows' end), each entry the same sequential sum
/// as [`panel`] gives for blocks of eight rows from `rp`. Rows of a block before `r0` or
/// from `r1` on are computed and not stored; the padded rows past the packed end are
/// zeros, so the last rows of any panel are one block too (no row-at-a-time tail).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn panel_packed(c: &mut [f64], ldc: usize, nc: usize, r0: usize, r1: usize, ap: &[f64], rp: usize, len: usize, bq: &[f64], ldb: usize, inner: Inner, zero: bool) {
    let l1 = match inner {
        Inner::Range(_, l1) | Inner::Lower(_, l1) | Inner::Upper(_, l1) => l1,
    };
    assert!(nc <= 4 && rp <= r0 && r1 <= ldc && (nc == 0 || (nc - 1) * ldc + r1 <= c.len()), "gemm panel: C out of range");
    assert!(l1 <= len && ldb >= 4 && (l1 == 0 || bq.len() >= ldb * (l1 - 1) + 4) && ap.len() >= (r1 - rp).div_ceil(8) * 8 * len, "gemm panel: A or B out of range");
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the feature was detected at run time; the ranges were checked.
        return unsafe { avx2::panel_packed(c, ldc, nc, r0, r1, ap, rp, len, bq, ldb, inner, zero) };
    }
    let mut rb = rp + (r0 - rp) / 8 * 8;
    while rb < r1 {
        let (l0, le) = bounds(inner, rb + 8);
        let blk = &ap[8 * len * ((rb - rp) / 8)..];
        for rr in rb.max(r0)..(rb + 8).min(r1) {
            for j in 0..nc {
                let mut s = if zero { 0.0 } else { c[j * ldc + rr] };
                for l in l0..le {
                    s += blk[8 * l + rr - rb] * bq[ldb * l + j];
                }
                c[j * ldc + rr] = s;
            }
        }
        rb += 8;
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{bounds, Inner};
    use std::arch::x86_64::*;

    /// Rows r..r+8 of the panel: `acc` (C's entries or zeros) plus the sum over l in
    /// `l0..le` of A's column l times B's row l, each entry one sequential sum; stored.
    /// SAFETY: AVX2 present; the rows, columns and inner range in bounds.
    #[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn block8(pc: *mut f64, ldc: usize, nc: usize, r: usize, pa: *const f64, lda: usize, pb: *const f64, (l0, le): (usize, usize), mut acc: [[__m256d; 2]; 4]) {
        for l in l0..le {
            let col = pa.add(l * lda + r);
            let (x0, x1) = (_mm256_loadu_pd(col), _mm256_loadu_pd(col.add(4)));
            let b = pb.add(4 * l);
            for j in 0..4 {
                let bj = _mm256_broadcast_sd(&*b.add(j));
                acc[j][0] = _mm256_add_pd(acc[j][0], _mm256_mul_pd(x0, bj));
                acc[j][1] = _mm256_add_pd(acc[j][1], _mm256_mul_pd(x1, bj));
            }
        }
        for j in 0..nc {
            _mm256_storeu_pd(pc.add(j * ldc + r), acc[j][0]);
            _mm256_storeu_pd(pc.add(j * ldc + r + 4), acc[j][1]);
        }
    }

    /// SAFETY: AVX2 present; ranges checked by the caller.
    #[allow(clippy::too_many_arguments, clippy::needless_range_loop)] // j indexes C's columns and the accumulators
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn panel(c: &mut [f64], ldc: usize, nc: usize, r0: usize, r1: usize, a: &[f64], lda: usize, bq: &[f64], inner: Inner, zero: bool) {
        let (pc, pa, pb) = (c.as_mut_ptr(), a.as_ptr(), bq.as_ptr());
        let mut r = r0;
        while r + 8 <= r1 {
            let (l0, le) = bounds(inner, r + 8);
            let mut acc = [[_mm256_setzero_pd(); 2]; 4];
            if !zero {
                for j in 0..nc {
                    acc[j] = [_mm256_loadu_pd(pc.add(j * ldc + r)), _mm256_loadu_pd(pc.add(j * ldc + r + 4))];
                }
            }
            block8(pc, ldc, nc, r, pa, lda, pb, (l0, le), acc);
            r += 8;
        }
        // the last rows (fewer than eight): an overwritten panel with the same inner
        // range for every row recomputes the last eight rows as one block (the rows it
        // repeats get their own bits again); otherwise one row at a time, the four
        // columns' sums in flight together, each in the same order
        if r < r1 && zero && matches!(inner, Inner::Range(..)) && r1 - r0 >= 8 {
            let r = r1 - 8;
            let (l0, le) = bounds(inner, r1);
            let acc = [[_mm256_setzero_pd(); 2]; 4];
            block8(pc, ldc, nc, r, pa, lda, pb, (l0, le), acc);
            return;
        }
        let (l0, le) = bounds(inner, r + 8);
        for rr in r..r1 {
            let mut s = [0.0f64; 4];
            if !zero {
                for j in 0..nc {
                    s[j] = *pc.add(j * ldc + rr);
                }
            }
            for l in l0..le {
                let x = *pa.add(l * lda + rr);
                for j in 0..4 {
                    s[j] += x * *pb.add(4 * l + j);
                }
            }
            for j in 0..nc {
                *pc.add(j * ldc + rr) = s[j];
            }
        }
    }
    /// Rows `rb..rb+8` of a packed panel: as [`block8`], `A`'s block contiguous
    /// (`pa[8 l + i]`); only the rows `lo..hi` of the block (offsets) loaded and stored.
    /// SAFETY: AVX2 present; the rows, columns and inner range in bounds.
    #[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn block8_packed(pc: *mut f64, ldc: usize, nc: usize, rb: usize, (lo, hi): (usize, usize), pa: *const f64, (pb, ldb): (*const f64, usize), (l0, le): (usize, usize), zero: bool) {
        let full = lo == 0 && hi == 8;
        let mut acc = [[_mm256_setzero_pd(); 2]; 4];
        if !zero {
            for j in 0..nc {
                let col = pc.add(j * ldc + rb);
                if full {
                    acc[j] = [_mm256_loadu_pd(col), _mm256_loadu_pd(col.add(4))];
                } else {
                    let mut t = [0.0f64; 8];
                    for i in lo..hi {
                        t[i] = *col.add(i);
                    }
                    acc[j] = [_mm256_loadu_pd(t.as_ptr()), _mm256_loadu_pd(t.as_ptr().add(4))];
                }
            }
        }
        for l in l0..le {
            let col = pa.add(8 * l);
            let (x0, x1) = (_mm256_loadu_pd(col), _mm256_loadu_pd(col.add(4)));
            let b = pb.add(ldb * l);
            for j in 0..4 {
                let bj = _mm256_broadcast_sd(&*b.add(j));
                acc[j][0] = _mm256_add_pd(acc[j][0], _mm256_mul_pd(x0, bj));
                acc[j][1] = _mm256_add_pd(acc[j][1], _mm256_mul_pd(x1, bj));
            }
        }
        for j in 0..nc {
            let col = pc.add(j * ldc + rb);
            if full {
                _mm256_storeu_pd(col, acc[j][0]);
                _mm256_storeu_pd(col.add(4), acc[j][1]);
            } else {
                let mut t = [0.0f64; 8];
                _mm256_storeu_pd(t.as_mut_ptr(), acc[j][0]);
                _mm256_storeu_pd(t.as_mut_ptr().add(4), acc[j][1]);
                for i in lo..hi {
                    *col.add(i) = t[i];
                }
            }
        }
    }

    /// SAFETY: AVX2 present; ranges checked by the caller.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn panel_packed(c: &mut [f64], ldc: usize, nc: usize, r0: usize, r1: usize, ap: &[f64], rp: usize, len: usize, bq: &[f64], ldb: usize, inner: Inner, zero: bool) {
        let (pc, pa, pb) = (c.as_mut_ptr(), ap.as_ptr(), bq.as_ptr());
        let mut rb = rp + (r0 - rp) / 8 * 8;
        while rb < r1 {
            let rows = (r0.max(rb) - rb, (r1 - rb).min(8));
            block8_packed(pc, ldc, nc, rb, rows, pa.add(8 * len * ((rb - rp) / 8)), (pb, ldb), bounds(inner, rb + 8), zero);
            rb += 8;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panel_is_the_sequential_sum_bit_for_bit() {
        let mut s = 7u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 10f64.powi((s % 9) as i32 - 4)
        };
        for (rows, kd, nc) in [(21, 13, 4), (8, 5, 3), (37, 40, 1), (3, 2, 2), (90, 90, 4)] {
            let lda = rows + 3;
            let a: Vec<f64> = (0..lda * kd).map(|_| rnd()).collect();
            let bq: Vec<f64> = (0..4 * kd).map(|_| rnd()).collect();
            let c0: Vec<f64> = (0..lda * 4).map(|_| rnd()).collect();
            for (inner, zero) in [(Inner::Range(0, kd), true), (Inner::Range(2.min(kd), kd), false), (Inner::Lower(0, kd), true), (Inner::Upper(1, kd), true), (Inner::Upper(0, kd), false)] {
                let mut c = c0.clone();
                panel(&mut c, lda, nc, 1, rows, &a, lda, &bq, inner, zero);
                for j in 0..4 {
                    for r in 0..lda {
                        let want = if j >= nc || r < 1 || r >= rows {
                            c0[j * lda + r]
                        } else {
                            let (l0, le) = bounds(inner, 1 + (r - 1) / 8 * 8 + 8);
                            let mut t = if zero { 0.0 } else { c0[j * lda + r] };
                            for l in l0..le {
                                t += a[l * lda + r] * bq[4 * l + j];
                            }
                            t
                        };
                        assert_eq!(c[j * lda + r].to_bits(), want.to_bits(), "{rows}x{kd} col {j} row {r}");
                    }
                }
            }
        }
    }
    #[test]
    fn packed_panel_is_the_sequential_sum_bit_for_bit() {
        let mut s = 11u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 10f64.powi((s % 9) as i32 - 4)
        };
        for (rows, kd, nc) in [(21, 13, 4), (8, 5, 3), (37, 40, 1), (3, 2, 2), (90, 90, 4), (202, 12, 4)] {
            let lda = rows + 3;
            let a: Vec<f64> = (0..lda * kd).map(|_| rnd()).collect();
            let bq: Vec<f64> = (0..4 * kd).map(|_| rnd()).collect();
            let c0: Vec<f64> = (0..lda * 4).map(|_| rnd()).collect();
            let mut ap = Vec::new();
            // A packed from row 1 (as panel's blocks from r0 = 1): the same bits as panel
            pack_rows(&a, lda, false, 1, rows, kd, &mut ap);
            for (inner, zero) in [(Inner::Range(0, kd), true), (Inner::Range(2.min(kd), kd), false), (Inner::Lower(0, kd), true), (Inner::Upper(1, kd), true), (Inner::Upper(0, kd), false)] {
                let (mut want, mut got) = (c0.clone(), c0.clone());
                panel(&mut want, lda, nc, 1, rows, &a, lda, &bq, inner, zero);
                panel_packed(&mut got, lda, nc, 1, rows, &ap, 1, kd, &bq, 4, inner, zero);
                for (w, g) in want.iter().zip(&got) {
                    assert_eq!(w.to_bits(), g.to_bits(), "{rows}x{kd}");
                }
            }
            // A given by its transpose, packed from row 0, the panel from a later row
            let t: Vec<f64> = (0..rows * kd).map(|_| rnd()).collect(); // A[r, l] = t[r kd + l]
            pack_rows(&t, kd, true, 0, rows, kd, &mut ap);
            let r0 = rows / 3;
            let mut got = c0.clone();
            panel_packed(&mut got, lda, nc, r0, rows, &ap, 0, kd, &bq, 4, Inner::Range(0, kd), true);
            for j in 0..4 {
                for r in 0..lda {
                    let want = if j >= nc || r < r0 || r >= rows {
                        c0[j * lda + r]
                    } else {
                        let mut s = 0.0;
                        for l in 0..kd {
                            s += t[r * kd + l] * bq[4 * l + j];
                        }
                        s
                    };
                    assert_eq!(got[j * lda + r].to_bits(), want.to_bits(), "{rows}x{kd} transposed col {j} row {r}");
                }
            }
        }
    }
}
