//! Dense real symmetric eigensolver for the small matrices of gear models (n ~ 20..200):
//! the driver of LAPACK `dsyev`'s contract (eigenvalues ascending, optionally the
//! orthonormal eigenvectors; only the lower triangle is read), one matrix or two
//! interleaved.
//!
//! The steps, each in its own module:
//! * Householder tridiagonalization and, with vectors, Q ([`crate::linalg::householder`],
//!   `dsytd2` and `dorg2r`), on a copy of the full symmetric matrix in aligned lanes;
//! * with vectors ([`SymEigen::new`], and below [`DC_MIN_N`] always): the implicit QL/QR
//!   with Givens rotations applied to Q as they come ([`crate::linalg::steqr`], `dsteqr`
//!   with compz = 'V');
//! * with vectors from [`SymEigen::with_divide_and_conquer`] (the Jacobi SVD's
//!   preconditioner) and n >= [`DC_MIN_N`]: divide and conquer for the eigenpairs of T
//!   ([`crate::linalg::tridiag_dc`], `dstedc` with compz = 'I'), then Q formed blocked
//!   (`dorgqr`, [`crate::linalg::householder::form_q_blocked`]: ~20 % faster than the
//!   unblocked accumulation at n = 90) and the eigenvectors Q Z_T as matrix products
//!   that skip Z_T's zero rows (deflated columns stay in their block of the tearing).
//!   The QL/QR path keeps the unblocked Q (its bits unchanged). A tridiagonal graded beyond 1 / eps keeps the
//!   QL/QR (better vectors at the small end, which the Jacobi SVD's preconditioner
//!   needs), and a divide and conquer that fails is redone by the QL/QR;
//! * eigenvalues only: the root-free QL/QR ([`crate::linalg::sterf`], `dsterf`); no
//!   sqrt on its chain, so about 20 % faster than the Givens iteration. Its eigenvalues
//!   agree with the vectors path's to rounding (a few eps * max|lambda|), not bit for
//!   bit, as in LAPACK `dsyev`.
//!
//! Unlike `dsyev` there is no scaling: a matrix whose largest |entry| is outside
//! [`SAFE_MIN`, `SAFE_MAX`] (or that is not finite) is declined
//! ([`Unsolved::OutOfRange`]) and the caller falls back (to faer, in
//! [`crate::linalg::eigen`]), as it does on [`Unsolved::NotConverged`] (more than 30 n
//! sweeps, never seen in practice).
//!
//! Both iterations are resumable, so [`SymEigen::solve_pair`] interleaves the sweeps
//! of two independent problems (what the batch engine does, with or without vectors):
//! four rotation chains in flight instead of two, each problem bit-identical to a solo
//! solve. A pair with vectors where either size takes divide and conquer is two solo
//! solves (bit-identical too). The hot loops are compiled three times (AVX-512F + FMA,
//! AVX2 + FMA, and the baseline x86-64 / other targets) and picked once at run time;
//! the choice depends only on the CPU, so results are reproducible on one machine.

use crate::linalg::householder::{apply_q, form_q, form_q_blocked, tridiagonalize_lanes, BlockScratch, QB};
use crate::linalg::jacobi_gemm::{panel, Inner};
use crate::linalg::lanes::{lanes_as_f64, lanes_as_f64_ref, Lane, ZERO};
use crate::linalg::lapack2::{EPS, SAFE_MAX, SAFE_MIN};
use crate::linalg::qlqr::NotConverged;
use crate::linalg::steqr::{steqr, steqr_pair, Apply};
use crate::linalg::stein::Stein;
use crate::linalg::sterf::{sterf, sterf_pair};
use crate::linalg::tridiag_dc::DivideConquer;

/// From this n on, a [`SymEigen::with_divide_and_conquer`] takes divide and conquer
/// ([`DivideConquer`]) for the tridiagonal's eigenvectors, then one product with Q; below
/// it, the QL/QR with the rotations applied to Q (measured: at n = 64 the QL/QR path is
/// ~8 % faster; at n = 90 the divide and conquer ~7-10 % on random spectra and on the Gram
/// matrix of the Jacobi SVD's preconditioner, but ~30 % slower on the scaled gear matrices
/// of mistuned samples, so [`SymEigen::new`] keeps the QL/QR).
pub(crate) const DC_MIN_N: usize = 72;

/// Why [`SymEigen::solve`] did not solve: the iteration gave up, or an entry is not
/// finite or outside the unscaled safe range (the caller then checks and falls back).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unsolved {
    NotConverged,
    OutOfRange,
}

impl From<NotConverged> for Unsolved {
    fn from(_: NotConverged) -> Self {
        Unsolved::NotConverged
    }
}

/// Buffers for one size n (allocation-free once built).
pub struct SymEigen {
    n: usize,
    /// rows of `a` and `z`, and length of the vectors: n rounded up to 8 (whole aligned
    /// lanes, rows n..ld zero)
    ld: usize,
    /// working copy of the full symmetric matrix (ld x n, in lanes); reflectors end up
    /// below the subdiagonal
    a: Vec<Lane>,
    d: Vec<f64>,
    e: Vec<f64>,
    tau: Vec<f64>,
    /// v, w of the pending rank-2 update; next v; next y = A22 v
    vv: Vec<Lane>,
    ww: Vec<Lane>,
    vn: Vec<Lane>,
    y: Vec<Lane>,
    /// Q, then the eigenvectors in iteration order (when vectors are wanted): column j
    /// is `z[j * ld / 8..(j + 1) * ld / 8]`
    z: Vec<Lane>,
    /// one reflector in lanes (scratch of [`form_q`])
    zv: Vec<Lane>,
    perm: Vec<usize>,
    /// the eigenvalues-only path's tridiagonal (d, e before the iteration) and its
    /// sorted eigenvalues, kept for [`SymEigen::lowest`]; `kept` while they are those of
    /// the last solve
    td: Vec<f64>,
    te: Vec<f64>,
    raw: Vec<f64>,
    kept: bool,
    /// inverse iteration and its vectors (lanes, built on the first [`SymEigen::lowest`])
    stein: Option<Stein>,
    low: Vec<Lane>,
    /// divide and conquer (vectors, n >= [`DC_MIN_N`]), Q formed for its product, the
    /// product's packed panel, and the number of its solves that fell back to QL/QR
    dc: Option<DivideConquer>,
    q: Vec<Lane>,
    bq: Vec<f64>,
    dc_fallbacks: usize,
    /// scratch of [`form_q_blocked`] (divide and conquer only)
    blk: BlockScratch,
}

impl SymEigen {
    /// Buffers for size n, with or without vectors; the vectors by the QL/QR with its
    /// rotations applied to Q at every n (what the batch engine and `pm.linalg.eigh` take:
    /// on the scaled gear matrices of mistuned samples it is faster than divide and
    /// conquer, docs/performance.md).
    pub fn new(n: usize, vectors: bool) -> Self {
        Self::build(n, vectors, false)
    }

    /// Buffers for size n with vectors, which come from divide and conquer from n =
    /// [`DC_MIN_N`] on (the QL/QR below it): the eigen-solve of the Jacobi SVD's
    /// preconditioner, where it is measured faster.
    pub fn with_divide_and_conquer(n: usize) -> Self {
        Self::build(n, true, true)
    }

    fn build(n: usize, vectors: bool, divide_and_conquer: bool) -> Self {
        let ld = n.div_ceil(8) * 8;
        let dc = divide_and_conquer && vectors && n >= DC_MIN_N;
        SymEigen {
            n,
            ld,
            a: vec![ZERO; ld / 8 * n],
            d: vec![0.0; n],
            e: vec![0.0; n],
            tau: vec![0.0; n],
            vv: vec![ZERO; ld / 8],
            ww: vec![ZERO; ld / 8],
            vn: vec![ZERO; ld / 8],
            y: vec![ZERO; ld / 8],
            z: vec![ZERO; if vectors { n * ld / 8 } else { 0 }],
            zv: vec![ZERO; if vectors { ld / 8 } else { 0 }],
            perm: vec![0; n],
            td: vec![0.0; n],
            te: vec![0.0; n],
            raw: vec![0.0; n],
            kept: false,
            stein: None,
            low: Vec::new(),
            dc: dc.then(|| DivideConquer::new(n)),
            q: vec![ZERO; if dc { n * ld / 8 } else { 0 }],
            bq: vec![0.0; if dc { 4 * n } else { 0 }],
            dc_fallbacks: 0,
            blk: BlockScratch::new(if dc { n } else { 0 }, QB),
        }
    }

    pub fn n(&self) -> usize {
        self.n
    }

    /// Eigenvalues (ascending) of the symmetric `a` (n*n column-major, only the
    /// lower triangle is read) into `vals`, and if `vecs` is given the orthonormal
    /// eigenvectors (column j for `vals[j]`). `a` is not modified. A matrix with a
    /// non-finite entry, or whose largest |entry| is outside [`SAFE_MIN`, `SAFE_MAX`]
    /// (and not zero), is declined: `Err(Unsolved::OutOfRange)`.
    pub fn solve(&mut self, a: &[f64], vals: &mut [f64], vecs: Option<&mut [f64]>) -> Result<(), Unsolved> {
        if self.load(a, vals, &vecs) {
            dispatch(self, vecs.is_some())?;
            self.gather(vals, vecs);
        }
        Ok(())
    }

    /// [`SymEigen::solve`] of two independent problems (`self` and `other`, each with
    /// its own matrix and outputs, both with or both without vectors) with their
    /// QL/QR iterations interleaved, which hides much of the iteration's latency.
    /// Results are bit-identical to two `solve` calls.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_pair(&mut self, a: &[f64], vals: &mut [f64], vecs: Option<&mut [f64]>, other: &mut SymEigen, b: &[f64], vals_b: &mut [f64], vecs_b: Option<&mut [f64]>) -> [Result<(), Unsolved>; 2] {
        assert_eq!(vecs.is_some(), vecs_b.is_some(), "solve_pair: both problems with vectors or both without");
        let (go_a, go_b) = (self.load(a, vals, &vecs), other.load(b, vals_b, &vecs_b));
        if !(go_a && go_b) {
            // an empty problem: nothing to interleave
            return [self.solve(a, vals, vecs), other.solve(b, vals_b, vecs_b)];
        }
        let res = dispatch_pair(self, other, vecs.is_some());
        if res[0].is_ok() {
            self.gather(vals, vecs);
        }
        if res[1].is_ok() {
            other.gather(vals_b, vecs_b);
        }
        res
    }

    /// Checks the sizes and copies `a` in; false when n = 0 (nothing to do).
    fn load(&mut self, a: &[f64], vals: &[f64], vecs: &Option<&mut [f64]>) -> bool {
        let n = self.n;
        self.kept = false;
        assert_eq!(a.len(), n * n);
        assert_eq!(vals.len(), n);
        if let Some(v) = vecs {
            assert_eq!(v.len(), n * n);
            assert!(!self.z.is_empty() || n == 0, "SymEigen built without vectors");
        }
        let ld = self.ld;
        for j in 0..n {
            // the lower triangle, mirrored: column j is row j
            let col = &mut lanes_as_f64(&mut self.a)[j * ld..j * ld + n];
            for (i, c) in col[..j].iter_mut().enumerate() {
                *c = a[i * n + j];
            }
            col[j..].copy_from_slice(&a[j * n + j..(j + 1) * n]);
        }
        n > 0
    }

    /// After an eigenvalues-only [`SymEigen::solve`] or [`SymEigen::solve_pair`] that
    /// succeeded: the orthonormal eigenvectors of its `k` lowest eigenvalues into `vecs`
    /// (n*k column-major, column j for `vals[j]`), by inverse iteration on the kept
    /// tridiagonal ([`crate::linalg::stein`], `dstein`) and the back-transformation of
    /// those k columns only (`dormtr`): about k/n of the work of the vectors path.
    /// `Err(NotConverged)` when the last solve was not such a solve or a vector did not
    /// converge (then solve again with vectors).
    pub fn lowest(&mut self, k: usize, vecs: &mut [f64]) -> Result<(), Unsolved> {
        let (n, ld) = (self.n, self.ld);
        assert!(k <= n && vecs.len() == n * k);
        if !self.kept {
            return Err(Unsolved::NotConverged);
        }
        if k == 0 {
            return Ok(());
        }
        self.low.resize(k * ld / 8, ZERO);
        self.low.fill(ZERO);
        if self.zv.len() < ld / 8 {
            self.zv = vec![ZERO; ld / 8];
        }
        let stein = self.stein.get_or_insert_with(|| Stein::new(n));
        stein.vectors(&self.td, &self.te, &self.raw[..k], lanes_as_f64(&mut self.low), ld)?;
        dispatch_apply(self, k);
        let z = lanes_as_f64_ref(&self.low);
        for (j, col) in vecs.chunks_exact_mut(n).enumerate() {
            col.copy_from_slice(&z[j * ld..j * ld + n]);
        }
        Ok(())
    }

    /// The kept tridiagonal (diagonal, off-diagonal) and sorted eigenvalues (tests, profiles).
    #[cfg(test)]
    pub(crate) fn kept(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.td, &self.te, &self.raw)
    }

    /// Vectors of the last [`SymEigen::lowest`] computed again by `dstein`'s own loop (tests).
    #[cfg(test)]
    pub(crate) fn redone(&self) -> usize {
        self.stein.as_ref().map_or(0, |s| s.redone())
    }

    /// Every vector of [`SymEigen::lowest`] by `dstein`'s own loop (the tests' reference).
    #[cfg(test)]
    pub(crate) fn set_sequential(&mut self) {
        self.stein.get_or_insert_with(|| Stein::new(self.n)).sequential = true;
    }

    /// Solves with vectors whose divide and conquer failed and that the QL/QR redid (tests).
    #[cfg(test)]
    pub(crate) fn dc_fallbacks(&self) -> usize {
        self.dc_fallbacks
    }

    /// The divide and conquer's workspace, when this size uses it (tests: its step limit).
    #[cfg(test)]
    pub(crate) fn dc_mut(&mut self) -> Option<&mut DivideConquer> {
        self.dc.as_mut()
    }

    /// The QL/QR with the rotations applied to Q at every size (tests, profiles).
    #[cfg(test)]
    pub(crate) fn without_divide_conquer(&mut self) {
        self.dc = None;
    }

    /// The divide and conquer path's steps timed one by one (profiles), in us:
    /// tridiagonalization, the tridiagonal's divide and conquer, Q formed unblocked, the
    /// back-transformation (Q blocked and Q Z_T); then Q blocked by 4, 8, 16, 32
    /// reflectors, and the largest entrywise difference of those to the unblocked Q
    /// (eps). AVX2 + FMA build only.
    #[cfg(all(test, target_arch = "x86_64"))]
    pub(crate) fn split(&mut self, a: &[f64], vals: &mut [f64]) -> [f64; 9] {
        #[target_feature(enable = "avx2,fma")]
        unsafe fn steps(s: &mut SymEigen) -> [f64; 9] {
            use std::time::Instant;
            let t0 = Instant::now();
            reduce::<true>(s, false);
            let t1 = Instant::now();
            let dc = s.dc.as_mut().unwrap();
            dc.solve::<true>(&mut s.d, &mut s.e).unwrap();
            let t2 = Instant::now();
            form_q::<true>(s.n, s.ld, lanes_as_f64_ref(&s.a), &s.tau, &mut s.q, s.ld / 8, &mut s.zv);
            let t3 = Instant::now();
            let q0: Vec<f64> = lanes_as_f64_ref(&s.q).to_vec();
            back_transform::<true>(s);
            let t4 = Instant::now();
            let mut out = [0.0; 9];
            for (i, d) in [t1 - t0, t2 - t1, t3 - t2, t4 - t3].iter().enumerate() {
                out[i] = d.as_secs_f64() * 1e6;
            }
            // the blocked Q for a few block sizes, and its largest difference to the unblocked one
            for (i, nb) in [4, 8, 16, 32].into_iter().enumerate() {
                let mut ws = BlockScratch::new(s.n, nb);
                let t = Instant::now();
                form_q_blocked::<true>(s.n, s.ld, lanes_as_f64_ref(&s.a), &s.tau, &mut s.q, s.ld / 8, &mut s.zv, &mut ws, nb);
                out[4 + i] = t.elapsed().as_secs_f64() * 1e6;
                let diff = lanes_as_f64_ref(&s.q).iter().zip(&q0).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
                out[8] = out[8].max(diff / f64::EPSILON);
            }
            out
        }
        assert!(self.dc.is_some() && std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma"));
        self.load(a, vals, &None);
        // SAFETY: the features were checked above.
        unsafe { steps(self) }
    }

    /// The back-transformation of [`SymEigen::lowest`] alone, on whatever `low` holds (profiles).
    #[cfg(test)]
    pub(crate) fn apply_only(&mut self, k: usize) {
        dispatch_apply(self, k);
    }

    /// Ascending order (stable), then gather the eigenvalues and vectors.
    fn gather(&mut self, vals: &mut [f64], vecs: Option<&mut [f64]>) {
        let n = self.n;
        let d = &self.d;
        let Some(v) = vecs else {
            // eigenvalues only: the values themselves, no permutation needed
            vals.copy_from_slice(d);
            vals.sort_unstable_by(f64::total_cmp);
            self.raw.copy_from_slice(vals);
            self.kept = true;
            return;
        };
        let perm = &mut self.perm;
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        perm.sort_by(|&x, &y| d[x].total_cmp(&d[y]));
        for (v, &p) in vals.iter_mut().zip(perm.iter()) {
            *v = d[p];
        }
        {
            let z = lanes_as_f64(&mut self.z);
            let ld = self.ld;
            for (col, &p) in v.chunks_exact_mut(n).zip(perm.iter()) {
                col.copy_from_slice(&z[p * ld..p * ld + n]);
            }
        }
    }
}

/// The reduction and iteration, compiled for the best instruction set of the CPU.
fn dispatch(s: &mut SymEigen, vectors: bool) -> Result<(), Unsolved> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the features were detected at run time.
            return unsafe { run_avx512(s, vectors) };
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the features were detected at run time.
            return unsafe { run_avx2(s, vectors) };
        }
    }
    run::<false>(s, vectors)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn run_avx512(s: &mut SymEigen, vectors: bool) -> Result<(), Unsolved> {
    run::<true>(s, vectors)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2(s: &mut SymEigen, vectors: bool) -> Result<(), Unsolved> {
    run::<true>(s, vectors)
}

/// Householder reduction to tridiagonal form, and Q when vectors are wanted.
#[inline(always)]
fn reduce<const F: bool>(s: &mut SymEigen, vectors: bool) {
    let n = s.n;
    tridiagonalize_lanes::<F>(n, s.ld / 8, &mut s.a, &mut s.d, &mut s.e, &mut s.tau, &mut s.vv, &mut s.ww, &mut s.vn, &mut s.y);
    if vectors {
        form_q::<F>(n, s.ld, lanes_as_f64_ref(&s.a), &s.tau, &mut s.z, s.ld / 8, &mut s.zv);
    }
}

#[inline(always)]
fn run<const F: bool>(s: &mut SymEigen, vectors: bool) -> Result<(), Unsolved> {
    if !in_range(&s.a) {
        return Err(Unsolved::OutOfRange);
    }
    if vectors && s.dc.is_some() {
        reduce::<F>(s, false);
        return divide_conquer::<F>(s);
    }
    reduce::<F>(s, vectors);
    keep(s, vectors);
    if vectors {
        let mut sink = Apply::<F>::new(&mut s.z, s.ld / 8);
        steqr(s.n, &mut s.d, &mut s.e, &mut sink)?;
    } else {
        sterf(s.n, &mut s.d, &mut s.e)?;
    }
    Ok(())
}

/// Whether every entry (the loaded lanes: the full symmetric matrix, zero padding) is
/// finite and the largest |entry| within [`SAFE_MIN`, `SAFE_MAX`] (or zero), in 8 lanes
/// (x * 0 is 0 unless x is NaN or infinite). Checked here, in the dispatched code, on
/// the aligned copy: cheaper than a separate pass over the caller's matrix.
#[inline(always)]
fn in_range(a: &[Lane]) -> bool {
    let (mut m, mut z) = ([0.0f64; 8], [0.0f64; 8]);
    for x in a {
        for k in 0..8 {
            m[k] = m[k].max(x.0[k].abs());
            z[k] += x.0[k] * 0.0;
        }
    }
    let amax = m.iter().fold(0.0f64, |a, &b| a.max(b));
    z.iter().sum::<f64>() == 0.0 && amax <= SAFE_MAX && (amax == 0.0 || amax >= SAFE_MIN)
}

fn dispatch_pair(a: &mut SymEigen, b: &mut SymEigen, vectors: bool) -> [Result<(), Unsolved>; 2] {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the features were detected at run time.
            return unsafe { run_pair_avx512(a, b, vectors) };
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the features were detected at run time.
            return unsafe { run_pair_avx2(a, b, vectors) };
        }
    }
    run_pair::<false>(a, b, vectors)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn run_pair_avx512(a: &mut SymEigen, b: &mut SymEigen, vectors: bool) -> [Result<(), Unsolved>; 2] {
    run_pair::<true>(a, b, vectors)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_pair_avx2(a: &mut SymEigen, b: &mut SymEigen, vectors: bool) -> [Result<(), Unsolved>; 2] {
    run_pair::<true>(a, b, vectors)
}

#[inline(always)]
fn run_pair<const F: bool>(a: &mut SymEigen, b: &mut SymEigen, vectors: bool) -> [Result<(), Unsolved>; 2] {
    if !(in_range(&a.a) && in_range(&b.a)) || (vectors && (a.dc.is_some() || b.dc.is_some())) {
        // out of range, or divide and conquer (nothing to interleave): two solo solves
        return [run::<F>(a, vectors), run::<F>(b, vectors)];
    }
    reduce::<F>(a, vectors);
    reduce::<F>(b, vectors);
    keep(a, vectors);
    keep(b, vectors);
    let r = if vectors {
        let mut za = Apply::<F>::new(&mut a.z, a.ld / 8);
        let mut zb = Apply::<F>::new(&mut b.z, b.ld / 8);
        steqr_pair((a.n, &mut a.d, &mut a.e, &mut za), (b.n, &mut b.d, &mut b.e, &mut zb))
    } else {
        sterf_pair((a.n, &mut a.d, &mut a.e), (b.n, &mut b.d, &mut b.e))
    };
    r.map(|x| x.map_err(Unsolved::from))
}

/// The vectors by divide and conquer: the eigenpairs of T ([`DivideConquer`]), Q formed
/// from the reflectors (blocked), and the eigenvectors Q Z_T as one product (the crate's product
/// kernel, four columns of the result at a time). Should the divide and conquer fail
/// (a leaf's QL/QR or a secular root not converged, never seen), the QL/QR with the
/// rotations applied to Q solves the same tridiagonal again, and it is counted.
#[inline(always)]
fn divide_conquer<const F: bool>(s: &mut SymEigen) -> Result<(), Unsolved> {
    let (n, ld) = (s.n, s.ld);
    let dc = s.dc.as_mut().expect("divide and conquer workspace");
    s.td.copy_from_slice(&s.d);
    s.te.copy_from_slice(&s.e);
    let graded = graded_beyond_eps(&s.d, &s.e[..n - 1]);
    if graded || dc.solve::<F>(&mut s.d, &mut s.e).is_err() {
        s.dc_fallbacks += usize::from(!graded);
        s.d.copy_from_slice(&s.td);
        s.e.copy_from_slice(&s.te);
        form_q::<F>(n, ld, lanes_as_f64_ref(&s.a), &s.tau, &mut s.z, ld / 8, &mut s.zv);
        let mut sink = Apply::<F>::new(&mut s.z, ld / 8);
        steqr(n, &mut s.d, &mut s.e, &mut sink)?;
        return Ok(());
    }
    back_transform::<F>(s);
    Ok(())
}

/// The eigenvectors of A from those of T (in the divide and conquer's workspace): Q
/// formed blocked, then Q Z_T into `z`, eigenvalues in `d` following their columns.
#[inline(always)]
fn back_transform<const F: bool>(s: &mut SymEigen) {
    let (n, ld) = (s.n, s.ld);
    let dc = s.dc.as_mut().expect("divide and conquer workspace");
    form_q_blocked::<F>(n, ld, lanes_as_f64_ref(&s.a), &s.tau, &mut s.q, ld / 8, &mut s.zv, &mut s.blk, QB);
    // the columns of Z_T grouped by their non-zero rows, four at a time, each group's
    // product over the union of its rows only; the eigenvalues follow their columns
    // (gather sorts them again)
    s.td.copy_from_slice(&s.d);
    let (support, zt) = dc.support();
    let (q, out) = (lanes_as_f64_ref(&s.q), lanes_as_f64(&mut s.z));
    for (g, group) in support.chunks(4).enumerate() {
        let j0 = 4 * g;
        let (l0, l1) = group.iter().fold((n, 0), |(a, b), &(_, f, l)| (a.min(f), b.max(l)));
        for l in l0..l1 {
            for c in 0..4 {
                s.bq[4 * l + c] = group.get(c).map_or(0.0, |&(j, ..)| zt[j * n + l]);
            }
        }
        for (c, &(j, ..)) in group.iter().enumerate() {
            s.d[j0 + c] = s.td[j];
        }
        panel(&mut out[j0 * ld..], ld, group.len(), 0, n, q, ld, &s.bq, Inner::Range(l0, l1), true);
    }
}

/// Whether the local scale of the tridiagonal, max(|d_i|, |e_{i-1}|, |e_i|), spans more
/// than 1 / eps (or is zero somewhere). Divide and conquer resolves eigenvectors to
/// eps ||T|| (its deflation and secular equation are normwise), the QL/QR on such a
/// graded matrix in practice far better for the small end; the preconditioner of the
/// Jacobi SVD on a matrix graded by 1e13 (a Gram matrix spanning 1e26) needed 6
/// sweeps after divide and conquer, 3 after the QL/QR. So such matrices keep the QL/QR.
fn graded_beyond_eps(d: &[f64], e: &[f64]) -> bool {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for i in 0..d.len() {
        let mut s = d[i].abs();
        if i > 0 {
            s = s.max(e[i - 1].abs());
        }
        if i < e.len() {
            s = s.max(e[i].abs());
        }
        lo = lo.min(s);
        hi = hi.max(s);
    }
    !(lo > EPS * hi)
}

/// Without vectors, the tridiagonal is kept (the iteration destroys d and e) for
/// [`SymEigen::lowest`].
#[inline(always)]
fn keep(s: &mut SymEigen, vectors: bool) {
    if !vectors {
        s.td.copy_from_slice(&s.d);
        s.te.copy_from_slice(&s.e);
    }
}

/// The back-transformation of [`SymEigen::lowest`], compiled for the CPU's instruction set.
fn dispatch_apply(s: &mut SymEigen, k: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the features were detected at run time.
            return unsafe { apply_avx512(s, k) };
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the features were detected at run time.
            return unsafe { apply_avx2(s, k) };
        }
    }
    apply::<false>(s, k)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn apply_avx512(s: &mut SymEigen, k: usize) {
    apply::<true>(s, k)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn apply_avx2(s: &mut SymEigen, k: usize) {
    apply::<true>(s, k)
}

#[inline(always)]
fn apply<const F: bool>(s: &mut SymEigen, k: usize) {
    apply_q::<F>(s.n, s.ld, lanes_as_f64_ref(&s.a), &s.tau, &mut s.low, s.ld / 8, k, &mut s.zv);
}
