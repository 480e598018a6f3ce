//! Eigenvalues only of a symmetric tridiagonal matrix: the root-free QL/QR iteration
//! of Pal, Walker and Kahan (LAPACK `dsterf`'s contract: eigenvalues into d,
//! unordered, e destroyed), on the squared off-diagonal, with Wilkinson shifts, QL or
//! QR chosen per block ([`crate::linalg::qlqr`], the control it shares with `dsteqr`).
//!
//! Why not `dsteqr` without vectors: a Givens rotation costs a sqrt and a division in
//! series on the step's critical path (about 50 cycles); the root-free step has no
//! sqrt, and written as in [`Bulge::step`] its two divisions (1/r and u/p) start
//! together, so the chain is about 26 cycles (38 in dsterf's order). Each block is
//! first normalized by a power of two (exact), which keeps that form's intermediate
//! u ~ entry^3 in range. As in [`crate::linalg::steqr`], each shift drives two sweeps
//! whose bulges are chased one row apart (two chains in flight), and [`sterf_pair`]
//! interleaves two problems (four chains), bit-identical to two solo runs.
//!
//! The eigenvalues agree with the `dsteqr` iteration of the vectors path to rounding
//! (the two are different, equally backward-stable algorithms, as LAPACK's `dsyev`
//! with and without vectors), not bit for bit.

use crate::linalg::lapack2::{lae2_rt, pow2_scale};
use crate::linalg::qlqr::{self, NotConverged, Sweep};

/// dsterf's part of the control: each block normalized by a power of two and its e
/// squared, the 2x2 blocks by dlae2, no rotations kept.
struct RootFree {
    /// the current block's rows and the power of two that undoes its normalization
    lo: usize,
    hi: usize,
    up: f64,
}

impl RootFree {
    fn new() -> Self {
        RootFree { lo: 0, hi: 0, up: 1.0 }
    }
}

impl Sweep for RootFree {
    type Bulge = Bulge;

    #[inline(always)]
    fn begin_block(&mut self, d: &mut [f64], e: &mut [f64], lo: usize, hi: usize) {
        // each block scaled by a power of two to a largest entry near 1 (exact):
        // Bulge::step forms u ~ entry^3, which would leave the range that dsterf's
        // own scaling keeps squares in
        let anorm = d[lo..=hi].iter().chain(&e[lo..hi]).fold(0.0f64, |a, &x| a.max(x.abs()));
        let down = pow2_scale(anorm);
        (self.lo, self.hi, self.up) = (lo, hi, 1.0 / down);
        if down != 1.0 {
            d[lo..=hi].iter_mut().for_each(|x| *x *= down);
            e[lo..hi].iter_mut().for_each(|x| *x *= down);
        }
        // dsterf works on the squared off-diagonal, block by block
        for x in &mut e[lo..hi] {
            *x *= *x;
        }
    }

    #[inline(always)]
    fn end_block(&mut self, d: &mut [f64]) {
        if self.up != 1.0 {
            d[self.lo..=self.hi].iter_mut().for_each(|x| *x *= self.up);
            self.up = 1.0;
        }
    }

    #[inline(always)]
    fn squared(e: f64) -> f64 {
        e
    }

    #[inline(always)]
    fn offdiag(e: f64) -> f64 {
        e.sqrt()
    }

    #[inline(always)]
    fn split2(&mut self, d: &mut [f64], e: &[f64], i: usize, ql: bool) {
        // dsterf's order: the working end l first
        let (l, k) = if ql { (i, i + 1) } else { (i + 1, i) };
        let (rt1, rt2, _) = lae2_rt(d[l], e[i].sqrt(), d[k]);
        d[l] = rt1;
        d[k] = rt2;
    }

    #[inline(always)]
    fn one(&mut self, _: usize, _: (), _: bool) {}

    #[inline(always)]
    fn two(&mut self, _: usize, _: (), _: (), _: bool) {}
}

/// State of one root-free bulge chase (dsterf's inner loop): c, s of the last
/// rotation, gamma, and p = gamma^2 / c.
#[derive(Clone, Copy)]
struct Bulge {
    c: f64,
    s: f64,
    gamma: f64,
    p: f64,
}

impl Bulge {
    /// One step at row i: e[i] (squared) and d[far] in, e[ew] (unless first) and
    /// d[near] out; QL: far = i, near = i + 1, ew = i + 1; QR: far = i + 1, near = i,
    /// ew = i - 1.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn step(&mut self, d: &mut [f64], e: &mut [f64], sigma: f64, i: usize, far: usize, near: usize, ew: Option<usize>) {
        let bb = e[i];
        let r = self.p + bb;
        if let Some(w) = ew {
            e[w] = self.s * r;
        }
        let (oldc, oldgam, p) = (self.c, self.gamma, self.p);
        let alpha = d[far];
        // dsterf's gamma' = c (alpha - sigma) - s gamma with c = p / r and s = bb / r is
        // u / r with u = p (alpha - sigma) - bb gamma, and its p' = gamma'^2 / c is
        // gamma' (u / p): the two divisions start from p and u, not one after the
        // other, so the chain from p to p' is about 26 cycles, not 38. The magnitudes
        // are dsterf's (u / p = gamma' r / p), so the same range is safe.
        let u = p * (alpha - sigma) - bb * oldgam;
        let (rinv, up) = (1.0 / r, u / p);
        self.c = p * rinv;
        self.s = bb * rinv;
        self.gamma = u * rinv;
        d[near] = oldgam + (alpha - self.gamma);
        self.p = if p != 0.0 { self.gamma * up } else { oldc * bb };
    }
}

impl qlqr::Bulge for Bulge {
    type Rot = ();

    #[inline(always)]
    fn new(gamma: f64) -> Self {
        Bulge { c: 1.0, s: 0.0, gamma, p: gamma * gamma }
    }

    #[inline(always)]
    fn ql(&mut self, d: &mut [f64], e: &mut [f64], sigma: f64, i: usize, m: usize) {
        self.step(d, e, sigma, i, i, i + 1, (i != m - 1).then_some(i + 1));
    }

    #[inline(always)]
    fn qr(&mut self, d: &mut [f64], e: &mut [f64], sigma: f64, i: usize, m: usize) {
        self.step(d, e, sigma, i, i + 1, i, (i != m).then(|| i - 1));
    }

    /// The end of a sweep at row l (dsterf: e(l) = s p, d(l) = sigma + gamma).
    #[inline(always)]
    fn end(&self, d: &mut [f64], e: &mut [f64], sigma: f64, l: usize, ql: bool) {
        e[if ql { l } else { l - 1 }] = self.s * self.p;
        d[l] = sigma + self.gamma;
    }
}

/// Eigenvalues (unsorted, into `d`) of the tridiagonal (d, e[..n-1]); e is destroyed.
#[inline(always)]
pub(crate) fn sterf(n: usize, d: &mut [f64], e: &mut [f64]) -> Result<(), NotConverged> {
    qlqr::iterate(n, d, e, RootFree::new())
}

/// [`sterf`] of two independent problems (n, d, e), their sweeps interleaved step by
/// step; bit-identical to two solo runs.
#[inline(always)]
pub(crate) fn sterf_pair(a: (usize, &mut [f64], &mut [f64]), b: (usize, &mut [f64], &mut [f64])) -> [Result<(), NotConverged>; 2] {
    qlqr::iterate_pair((a.0, a.1, a.2, RootFree::new()), (b.0, b.1, b.2, RootFree::new()))
}
