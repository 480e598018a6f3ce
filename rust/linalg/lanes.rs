//! Column storage in aligned 8-row lanes, and the arithmetic of the lane kernels.
//!
//! The real symmetric solver keeps its matrix, Q and the eigenvectors column by
//! column in [`Lane`]s: eight rows of one column, 64-byte aligned (one AVX-512
//! register, two AVX2 registers), with the rows past n zero, so that every kernel
//! runs over whole aligned lanes with no remainder loop. The kernels are compiled
//! with and without FMA ([`fma`] with `F` chosen once at run time by the callers'
//! dispatch), so each build gives reproducible results on one machine.

/// Eight rows of one column, 64-byte aligned (one AVX-512 register).
#[derive(Clone, Copy)]
#[repr(C, align(64))]
pub(crate) struct Lane(pub(crate) [f64; 8]);

/// A lane of zeros.
pub(crate) const ZERO: Lane = Lane([0.0; 8]);

/// The lanes as one column-major f64 slice (read only).
#[inline(always)]
pub(crate) fn lanes_as_f64_ref(z: &[Lane]) -> &[f64] {
    // SAFETY: as in lanes_as_f64.
    unsafe { std::slice::from_raw_parts(z.as_ptr().cast::<f64>(), z.len() * 8) }
}

/// The lanes as one column-major f64 slice.
#[inline(always)]
pub(crate) fn lanes_as_f64(z: &mut [Lane]) -> &mut [f64] {
    // SAFETY: Lane is repr(C) over [f64; 8] (size 64, no padding), so the lanes are
    // 8 * len contiguous, initialized f64s; the borrow is carried over.
    unsafe { std::slice::from_raw_parts_mut(z.as_mut_ptr().cast::<f64>(), z.len() * 8) }
}

/// a * b + c, fused when the target has FMA.
#[inline(always)]
pub(crate) fn fma<const F: bool>(a: f64, b: f64, c: f64) -> f64 {
    if F {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// `a . b` in eight independent lanes (vectorizes), the lanes summed by [`hsum`], then
/// the tail past the last whole lane in order.
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let (ac, bc) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f64 = ac.remainder().iter().zip(bc.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ac.zip(bc) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    hsum(acc) + tail
}

/// Whether every entry of `x` is finite: `x * 0` is 0 for a finite `x` and NaN otherwise,
/// summed in eight lanes (vectorizes; no branch per entry).
#[inline(always)]
pub(crate) fn all_finite(x: &[f64]) -> bool {
    let mut acc = [0.0f64; 8];
    let chunks = x.chunks_exact(8);
    let tail = chunks.remainder().iter().fold(0.0, |s, &v| s + v * 0.0);
    for c in chunks {
        for l in 0..8 {
            acc[l] += c[l] * 0.0;
        }
    }
    hsum(acc) + tail == 0.0
}

/// The sum of one lane's eight partial sums.
#[inline(always)]
pub(crate) fn hsum(acc: [f64; 8]) -> f64 {
    // the tree of a vector reduction (halves, then quarters): the other pairing,
    // (b0 + b1) + (b2 + b3), makes the SLP vectorizer split lanes into even and odd
    ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]))
}
