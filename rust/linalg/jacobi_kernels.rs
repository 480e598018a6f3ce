//! Multi-column kernels of the Jacobi SVD ([`crate::linalg::jacobi`] and its sweeps):
//! the dot products of one column with `C` others and the axpys of one column into `C`
//! others, each column with exactly the arithmetic of the one-column [`dot`] and
//! [`axpy`] (same products, same accumulators, same order of the sums), only
//! interleaved. So every result is the same bits as the one-column kernel gives, and
//! the callers' numbers do not change; the speed comes from `C` independent
//! accumulator chains in flight (a single dot of a 90-row column is bound by the
//! latency of its additions) and from loading the shared column once for `C`.
//!
//! No FMA (the products are rounded before the sums, as in [`dot`]): the same bits with
//! or without AVX2. The callers inline these into their AVX2 builds.

/// Dot product with eight accumulators (two 4-wide vectors, `lo` for the entries 8i..8i+4
/// and `hi` for 8i+4..8i+8: halves the latency chain), in a fixed order:
/// `((lo0 + hi0) + (lo2 + hi2)) + ((lo1 + hi1) + (lo3 + hi3)) + tail`, the tail (the last
/// `len % 8` entries) summed in order. With AVX2 in explicit 256-bit vectors (the
/// compiler's own vectorization of the portable loop used 128-bit ones), the same bits.
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    dots(a, [b])[0]
}

/// `y += alpha x`.
#[inline(always)]
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    axpys([alpha], x, [y]);
}

/// `[dot(v, cols[0]), .., dot(v, cols[C - 1])]`, bit for bit (every column as long as `v`).
#[inline(always)]
pub(crate) fn dots<const C: usize>(v: &[f64], cols: [&[f64]; C]) -> [f64; C] {
    for c in &cols {
        assert_eq!(c.len(), v.len(), "dots: columns of unequal length");
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the feature was detected at run time; the lengths were checked.
        return unsafe { avx2::dots(v, cols) };
    }
    portable::dots(v, cols)
}

/// `axpy(alpha[c], x, ys[c])` for every c, bit for bit (every column as long as `x`).
#[inline(always)]
pub(crate) fn axpys<const C: usize>(alpha: [f64; C], x: &[f64], ys: [&mut [f64]; C]) {
    for y in ys.iter() {
        assert_eq!(y.len(), x.len(), "axpys: columns of unequal length");
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the feature was detected at run time; the lengths were checked.
        return unsafe { avx2::axpys(alpha, x, ys) };
    }
    portable::axpys(alpha, x, ys)
}

/// `axpy(alpha[t], x_t, y)` for `t = 0, 1, ..` in that order, `x_t = x[t ldx..t ldx +
/// y.len()]`, bit for bit: every entry of `y` gets its products added one after another
/// in the order of `t`, each rounded first, as the axpys one at a time give; but `y` is
/// loaded and stored once per block of sixteen rows instead of once per axpy, and four
/// vectors of rows are in flight together (the many-columns-into-one of the blocked QR's
/// updates: a column, a column of `F` and a row brought up to date by the panel's
/// earlier reflectors).
#[inline(always)]
pub(crate) fn axpy_cols(alpha: &[f64], x: &[f64], ldx: usize, y: &mut [f64]) {
    if alpha.is_empty() {
        return;
    }
    assert!((alpha.len() - 1) * ldx + y.len() <= x.len() && ldx >= y.len(), "axpy_cols: x out of range");
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the feature was detected at run time; the ranges were checked.
        return unsafe { avx2::axpy_cols(alpha, x, ldx, y) };
    }
    for (t, &a) in alpha.iter().enumerate() {
        portable::axpys([a], &x[t * ldx..t * ldx + y.len()], [&mut *y]);
    }
}

/// The tail of a dot product: the products of the last `len % 8` entries summed in order.
#[inline(always)]
fn tail(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

/// The reference arithmetic (any target).
mod portable {
    use super::tail;

    #[inline(always)]
    pub(super) fn dots<const C: usize>(v: &[f64], cols: [&[f64]; C]) -> [f64; C] {
        let len = v.len();
        let full = len - len % 8;
        let (mut lo, mut hi) = ([[0.0f64; 4]; C], [[0.0f64; 4]; C]);
        let mut i = 0;
        while i < full {
            let x = &v[i..i + 8];
            for c in 0..C {
                let y = &cols[c][i..i + 8];
                for l in 0..4 {
                    lo[c][l] += x[l] * y[l];
                    hi[c][l] += x[4 + l] * y[4 + l];
                }
            }
            i += 8;
        }
        let mut out = [0.0; C];
        for c in 0..C {
            let (l, h) = (&lo[c], &hi[c]);
            let four = [l[0] + h[0], l[1] + h[1], l[2] + h[2], l[3] + h[3]];
            out[c] = (four[0] + four[2]) + (four[1] + four[3]) + tail(&v[full..], &cols[c][full..]);
        }
        out
    }

    #[inline(always)]
    pub(super) fn axpys<const C: usize>(alpha: [f64; C], x: &[f64], ys: [&mut [f64]; C]) {
        for r in 0..x.len() {
            let a = x[r];
            for c in 0..C {
                ys[c][r] += alpha[c] * a;
            }
        }
    }
}

/// The same arithmetic in explicit AVX2 vectors (no FMA: a product rounded, then added).
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::tail;
    use std::arch::x86_64::*;

    /// SAFETY: AVX2 present; every column as long as `v`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn dots<const C: usize>(v: &[f64], cols: [&[f64]; C]) -> [f64; C] {
        let len = v.len();
        let full = len - len % 8;
        let (mut lo, mut hi) = ([_mm256_setzero_pd(); C], [_mm256_setzero_pd(); C]);
        let pv = v.as_ptr();
        let mut pc = [pv; C];
        for c in 0..C {
            pc[c] = cols[c].as_ptr();
        }
        let mut i = 0;
        while i < full {
            let (x0, x1) = (_mm256_loadu_pd(pv.add(i)), _mm256_loadu_pd(pv.add(i + 4)));
            for c in 0..C {
                let (y0, y1) = (_mm256_loadu_pd(pc[c].add(i)), _mm256_loadu_pd(pc[c].add(i + 4)));
                lo[c] = _mm256_add_pd(lo[c], _mm256_mul_pd(x0, y0));
                hi[c] = _mm256_add_pd(hi[c], _mm256_mul_pd(x1, y1));
            }
            i += 8;
        }
        // a plain loop, not a closure: one that borrows the accumulators keeps them in
        // memory through the main loop
        let mut out = [0.0; C];
        for c in 0..C {
            // four = lo + hi; (four0 + four2) + (four1 + four3)
            let four = _mm256_add_pd(lo[c], hi[c]);
            let pair = _mm_add_pd(_mm256_castpd256_pd128(four), _mm256_extractf128_pd(four, 1));
            let s = _mm_cvtsd_f64(pair) + _mm_cvtsd_f64(_mm_unpackhi_pd(pair, pair));
            out[c] = s + tail(v.get_unchecked(full..), cols[c].get_unchecked(full..));
        }
        out
    }

    /// SAFETY: AVX2 present; every column as long as `x`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn axpys<const C: usize>(alpha: [f64; C], x: &[f64], ys: [&mut [f64]; C]) {
        let len = x.len();
        let full = len - len % 4;
        let mut a = [_mm256_setzero_pd(); C];
        let px = x.as_ptr();
        let mut py = [std::ptr::null_mut(); C];
        for c in 0..C {
            a[c] = _mm256_set1_pd(alpha[c]);
            py[c] = ys[c].as_mut_ptr();
        }
        let mut r = 0;
        while r < full {
            let xv = _mm256_loadu_pd(px.add(r));
            for c in 0..C {
                let y = _mm256_loadu_pd(py[c].add(r));
                _mm256_storeu_pd(py[c].add(r), _mm256_add_pd(y, _mm256_mul_pd(a[c], xv)));
            }
            r += 4;
        }
        while r < len {
            let xr = *px.add(r);
            for c in 0..C {
                *py[c].add(r) += alpha[c] * xr;
            }
            r += 1;
        }
    }

    /// SAFETY: AVX2 present; `x` holds `(alpha.len() - 1) ldx + y.len()` entries.
    #[allow(clippy::needless_range_loop)] // v: the same vector of y, its accumulator and x_t
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn axpy_cols(alpha: &[f64], x: &[f64], ldx: usize, y: &mut [f64]) {
        let len = y.len();
        let (px, py) = (x.as_ptr(), y.as_mut_ptr());
        let mut r = 0;
        while r + 16 <= len {
            let mut acc = [_mm256_setzero_pd(); 4];
            for v in 0..4 {
                acc[v] = _mm256_loadu_pd(py.add(r + 4 * v));
            }
            for (t, &a) in alpha.iter().enumerate() {
                let a = _mm256_set1_pd(a);
                let xt = px.add(t * ldx + r);
                for v in 0..4 {
                    acc[v] = _mm256_add_pd(acc[v], _mm256_mul_pd(a, _mm256_loadu_pd(xt.add(4 * v))));
                }
            }
            for v in 0..4 {
                _mm256_storeu_pd(py.add(r + 4 * v), acc[v]);
            }
            r += 16;
        }
        while r + 4 <= len {
            let mut acc = _mm256_loadu_pd(py.add(r));
            for (t, &a) in alpha.iter().enumerate() {
                acc = _mm256_add_pd(acc, _mm256_mul_pd(_mm256_set1_pd(a), _mm256_loadu_pd(px.add(t * ldx + r))));
            }
            _mm256_storeu_pd(py.add(r), acc);
            r += 4;
        }
        while r < len {
            let mut acc = *py.add(r);
            for (t, &a) in alpha.iter().enumerate() {
                acc += a * *px.add(t * ldx + r);
            }
            *py.add(r) = acc;
            r += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(len: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..len)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 10f64.powi((s % 7) as i32)
            })
            .collect()
    }

    #[test]
    fn dots_and_axpys_are_the_one_column_kernels_bit_for_bit() {
        for len in [0, 1, 7, 8, 9, 41, 90, 201] {
            let v = data(len, 1);
            let cols: Vec<Vec<f64>> = (0..4).map(|c| data(len, 10 + c)).collect();
            let d4 = dots(&v, [&cols[0], &cols[1], &cols[2], &cols[3]]);
            let d2 = dots(&v, [&cols[2], &cols[3]]);
            for c in 0..4 {
                assert_eq!(d4[c].to_bits(), dot(&v, &cols[c]).to_bits(), "len {len} col {c}");
                assert_eq!(d4[c].to_bits(), portable::dots(&v, [&cols[c]])[0].to_bits(), "len {len} col {c}: portable");
                // symmetric: the products commute
                assert_eq!(d4[c].to_bits(), dot(&cols[c], &v).to_bits());
            }
            assert_eq!(d2, [d4[2], d4[3]]);
            let alpha = [0.3, -1.7e3, 2.5e-4, 1.0];
            let (mut one, mut four) = (cols.clone(), cols.clone());
            for c in 0..4 {
                axpy(alpha[c], &v, &mut one[c]);
            }
            let [a, b, c, d] = &mut four[..] else { unreachable!() };
            axpys(alpha, &v, [a, b, c, d]);
            assert_eq!(one, four, "len {len}");
            let mut reference = cols.clone();
            for c in 0..4 {
                portable::axpys([alpha[c]], &v, [&mut reference[c]]);
            }
            assert_eq!(one, reference, "len {len}: portable");
        }
    }
    #[test]
    fn axpy_cols_is_the_axpys_one_at_a_time_bit_for_bit() {
        for (len, cols) in [(0, 3), (1, 1), (7, 2), (16, 5), (33, 13), (90, 12), (201, 4)] {
            let ldx = len + 5;
            let x = data(ldx * cols, 3);
            let alpha = data(cols, 4);
            let y0 = data(len, 5);
            let mut want = y0.clone();
            for t in 0..cols {
                axpy(alpha[t], &x[t * ldx..t * ldx + len], &mut want);
            }
            let mut got = y0.clone();
            axpy_cols(&alpha, &x, ldx, &mut got);
            assert_eq!(want, got, "len {len} cols {cols}");
            let mut portable = y0.clone();
            for t in 0..cols {
                super::portable::axpys([alpha[t]], &x[t * ldx..t * ldx + len], [&mut portable]);
            }
            assert_eq!(portable, got, "len {len} cols {cols}: portable");
        }
    }
}
