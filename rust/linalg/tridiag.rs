//! Dense symmetric eigensolver for the small matrices of gear models (n ~ 20..150).
//!
//! Classic and robust, tuned for matrices that live in L1/L2 cache:
//! * Householder tridiagonalization (LAPACK `dsytd2` algorithm) of the full
//!   symmetric matrix held in aligned 8-row lanes, with the rank-2 update of step k
//!   fused with the matrix-vector product of step k+1: every step is one pass over
//!   the trailing columns, lane by lane, with aligned loads and stores, and the
//!   product accumulates as a sum of columns in registers (no horizontal sums);
//! * implicit QL/QR with Wilkinson shifts as in LAPACK `dsteqr`, except that each
//!   shift drives two sweeps whose bulges are chased one row apart (the rotation
//!   chain is latency-bound: sqrt, division; two independent chains overlap); with vectors,
//!   Q is formed from the reflectors (`dorg2r`-style backward accumulation, in
//!   aligned lanes) and each rotation (or pair of rotations, [`Rot`]) is applied to
//!   it at once, which overlaps the chain's latency.
//! * eigenvalues only: the root-free QL/QR of LAPACK `dsterf` ([`crate::linalg::sterf`]),
//!   with the same two-bulge scheme; no sqrt on its chain, so about 20 % faster
//!   than the Givens iteration. Its eigenvalues agree with the vectors path's to
//!   rounding (a few eps * max|lambda|), not bit for bit, as in LAPACK `dsyev`.
//!
//! QL or QR is chosen per unreduced block by the size of its end entries (as
//! LAPACK does), which matters for the strongly graded matrices of stiff gears.
//! Both iterations are resumable ([`Steqr`]), so [`SymEigen::solve_pair`] can interleave
//! the sweeps of two independent problems (what the batch engine does, with or
//! without vectors): four rotation chains in flight instead of two, each problem
//! bit-identical to a solo solve.
//! The hot loops are compiled three times (AVX-512F + FMA, AVX2 + FMA, and the
//! baseline x86-64 / other targets) and picked once at run time; the choice
//! depends only on the CPU, so results are reproducible on one machine.
//!
//! [`SymEigen::solve`] reports `Err(Unsolved::NotConverged)` after 30 n iterations (never
//! seen in practice); the caller then falls back to faer.

/// `dsteqr` gave up (more than 30 n QL/QR iterations).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NotConverged;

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

pub(crate) const EPS: f64 = f64::EPSILON * 0.5; // LAPACK dlamch('E')
pub(crate) const SAFMIN: f64 = f64::MIN_POSITIVE; // dlamch('S')
pub(crate) const MAXIT: usize = 30;

/// Largest |entry| for which the unscaled algorithms are safe (no overflow of
/// squares, no underflow of the rotations); the caller checks the range.
pub const SAFE_MAX: f64 = 1e150;
pub const SAFE_MIN: f64 = 1e-150;

/// The power of two sigma that brings `x` (> 0) nearest to 1 (x sigma within about
/// [0.71, 1.42]; |log2 sigma| <= 1020, so sigma and 1 / sigma are normal): scaling by
/// it is exact. Used by `hermitian` (dsyev-style, out of range only) and `sterf`.
pub(crate) fn pow2_scale(x: f64) -> f64 {
    2f64.powi(-(x.log2().round() as i32).clamp(-1020, 1020))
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
}

impl SymEigen {
    pub fn new(n: usize, vectors: bool) -> Self {
        let ld = n.div_ceil(8) * 8;
        SymEigen {
            n,
            ld,
            a: vec![Lane([0.0; 8]); ld / 8 * n],
            d: vec![0.0; n],
            e: vec![0.0; n],
            tau: vec![0.0; n],
            vv: vec![Lane([0.0; 8]); ld / 8],
            ww: vec![Lane([0.0; 8]); ld / 8],
            vn: vec![Lane([0.0; 8]); ld / 8],
            y: vec![Lane([0.0; 8]); ld / 8],
            z: vec![Lane([0.0; 8]); if vectors { n * ld / 8 } else { 0 }],
            zv: vec![Lane([0.0; 8]); if vectors { ld / 8 } else { 0 }],
            perm: vec![0; n],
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

    /// Ascending order (stable), then gather the eigenvalues and vectors.
    fn gather(&mut self, vals: &mut [f64], vecs: Option<&mut [f64]>) {
        let n = self.n;
        let d = &self.d;
        let Some(v) = vecs else {
            // eigenvalues only: the values themselves, no permutation needed
            vals.copy_from_slice(d);
            vals.sort_unstable_by(f64::total_cmp);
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

/// Eigenvectors of a symmetric tridiagonal problem of size n ([`tridiagonal_eigen`]),
/// in 8-row lanes as the QL/QR rotations want them.
pub(crate) struct TriVectors {
    n: usize,
    lanes: usize,
    z: Vec<Lane>,
}

impl TriVectors {
    pub(crate) fn new(n: usize) -> Self {
        let lanes = n.div_ceil(8);
        TriVectors { n, lanes, z: vec![Lane([0.0; 8]); n * lanes] }
    }

    /// Column j (n entries): the eigenvector of `d[j]` after [`tridiagonal_eigen`].
    pub(crate) fn column(&self, j: usize) -> &[f64] {
        let at = j * self.lanes * 8;
        &lanes_as_f64_ref(&self.z)[at..at + self.n]
    }
}

/// Eigenvalues (left in `d`, unordered) of the symmetric tridiagonal matrix with
/// diagonal `d` and subdiagonal `e[..n-1]` (`e` has length n, overwritten); with `z`
/// (built for n = d.len()) also its eigenvectors, the rotations applied to the
/// identity. For [`crate::linalg::hermitian`].
pub(crate) fn tridiagonal_eigen(d: &mut [f64], e: &mut [f64], z: Option<&mut TriVectors>) -> Result<(), NotConverged> {
    let n = d.len();
    assert_eq!(e.len(), n);
    let Some(z) = z else {
        return crate::linalg::sterf::sterf(n, d, e);
    };
    assert_eq!(z.n, n, "TriVectors of another size");
    z.z.fill(Lane([0.0; 8]));
    let zf = lanes_as_f64(&mut z.z);
    for i in 0..n {
        zf[i * z.lanes * 8 + i] = 1.0;
    }
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the features were detected at run time.
            return unsafe { tridiagonal_vectors_fma(n, d, e, z) };
        }
    }
    steqr(n, d, e, &mut Apply::<false> { z: &mut z.z, lanes: z.lanes })
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn tridiagonal_vectors_fma(n: usize, d: &mut [f64], e: &mut [f64], z: &mut TriVectors) -> Result<(), NotConverged> {
    steqr(n, d, e, &mut Apply::<true> { z: &mut z.z, lanes: z.lanes })
}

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
    reduce::<F>(s, vectors);
    if vectors {
        let mut sink = Apply::<F> { z: &mut s.z, lanes: s.ld / 8 };
        steqr(s.n, &mut s.d, &mut s.e, &mut sink)?;
    } else {
        crate::linalg::sterf::sterf(s.n, &mut s.d, &mut s.e)?;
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
    if !(in_range(&a.a) && in_range(&b.a)) {
        return [run::<F>(a, vectors), run::<F>(b, vectors)];
    }
    reduce::<F>(a, vectors);
    reduce::<F>(b, vectors);
    let r = if vectors {
        let mut za = Apply::<F> { z: &mut a.z, lanes: a.ld / 8 };
        let mut zb = Apply::<F> { z: &mut b.z, lanes: b.ld / 8 };
        steqr_pair((a.n, &mut a.d, &mut a.e, &mut za), (b.n, &mut b.d, &mut b.e, &mut zb))
    } else {
        crate::linalg::sterf::sterf_pair((a.n, &mut a.d, &mut a.e), (b.n, &mut b.d, &mut b.e))
    };
    r.map(|x| x.map_err(Unsolved::from))
}

/// a * b + c, fused when the target has FMA.
#[inline(always)]
fn fma<const F: bool>(a: f64, b: f64, c: f64) -> f64 {
    if F {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

#[inline(always)]
fn hsum(acc: [f64; 8]) -> f64 {
    // the tree of a vector reduction (halves, then quarters): the other pairing,
    // (b0 + b1) + (b2 + b3), makes the SLP vectorizer split lanes into even and odd
    ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]))
}

/// A = Q T Q^T, `a` holding the full symmetric matrix in `la` aligned 8-row lanes per
/// column (rows n.. zero): diagonal d, subdiagonal e[..n-1], reflector k in rows k+2..n
/// of column k with tau[k] (v[k+1] = 1). The rank-2 update of step k is fused with the
/// product of step k+1 in one pass over the trailing columns, lane by lane
/// ([`update_lanes`]): all loads and stores are aligned lanes, and the product y = A v
/// accumulates in registers as a sum of columns times v_j (no horizontal sums). The
/// reflector and w are formed in whole lanes with 0/1 masks. `vo`, `wo`, `vn`, `y`
/// (la lanes) are scratch.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn tridiagonalize_lanes<const F: bool>(n: usize, la: usize, a: &mut [Lane], d: &mut [f64], e: &mut [f64], tau: &mut [f64], vo: &mut [Lane], wo: &mut [Lane], vn: &mut [Lane], y: &mut [Lane]) {
    const ZERO: Lane = Lane([0.0; 8]);
    let (mut vo, mut vn) = (vo, vn);
    vo.fill(ZERO);
    vn.fill(ZERO);
    wo.fill(ZERO);
    e.fill(0.0);
    tau.fill(0.0);
    let ld = la * 8;
    for s in 0..n {
        // column s: the pending update of step s-1 (zero for s = 0), and the squares of
        // its rows below s+1 (the reflector's norm), all in whole lanes
        let (l0, r1) = (s / 8, s + 1);
        // a scalar sum of per-lane sums: an [f64; 8] accumulator carried across lanes
        // gets vectorized across lanes instead (deinterleaving shuffles), 3x slower
        let mut ss = 0.0;
        {
            let (vs, ws) = (lanes_as_f64_ref(vo)[s], lanes_as_f64_ref(wo)[s]);
            for l in l0..la {
                // on local copies: the vectorizer cannot tell that a, vo, wo do not alias
                let (v, w, mut c) = (vo[l].0, wo[l].0, a[s * la + l].0);
                for k in 0..8 {
                    c[k] = fma::<F>(w[k], -vs, fma::<F>(v[k], -ws, c[k]));
                }
                a[s * la + l].0 = c;
            }
            // a loop of its own: fused into the one above, the lanes get split in two
            for l in l0..la {
                let (c, below) = (&a[s * la + l].0, rows_from(r1 + 1, l));
                ss += hsum(std::array::from_fn(|k| c[k] * below[k] * c[k]));
            }
        }
        let af = lanes_as_f64(a);
        d[s] = af[s * ld + s];
        if s + 1 == n {
            break;
        }
        // Householder reflector of rows s+1.. (LAPACK dlarfg): v (v[s+1] = 1) into vn
        // and into the column below beta
        let alpha = af[s * ld + r1];
        let (t, beta, scale) = if ss == 0.0 {
            (0.0, alpha, 0.0)
        } else {
            let beta = -(alpha * alpha + ss).sqrt().copysign(alpha);
            ((beta - alpha) / beta, beta, 1.0 / (alpha - beta))
        };
        tau[s] = t;
        e[s] = beta;
        for l in l0..la {
            // 0/1 masks: exact selects (the entries are finite), each applied before any
            // scaling, so that rows outside the reflector cannot overflow into NaN
            let (mut c, mut v, below, from) = (a[s * la + l].0, [0.0f64; 8], rows_from(r1 + 1, l), rows_from(r1, l));
            for k in 0..8 {
                let (x, at) = ((c[k] * below[k]) * scale, from[k] - below[k]);
                v[k] = x + at;
                c[k] = fma::<F>(c[k], 1.0 - from[k], fma::<F>(beta, at, x));
            }
            vn[l].0 = v;
            a[s * la + l].0 = c;
        }
        // columns s+1..n: update of step s-1, then y += A_j v_j (v of step s); rows
        // of y above s+1 are not used
        update_lanes::<F>(a, la, n, s + 1, l0, vo, wo, vn, y);
        // next pending update: v, w = tau y - (tau^2 / 2) (y . v) v, rows s+1.. (zero
        // when tau = 0); v is zero above s+1, so the lanes' other rows add nothing
        if t == 0.0 {
            wo[l0..la].fill(ZERO);
        } else {
            let mut yv = 0.0;
            for l in l0..la {
                let p: [f64; 8] = std::array::from_fn(|k| y[l].0[k] * vn[l].0[k]);
                yv += hsum(p);
            }
            let alpha = -0.5 * t * t * yv;
            for l in l0..la {
                let (yl, vl) = (y[l].0, vn[l].0);
                let (mut w, from) = ([0.0f64; 8], rows_from(r1, l));
                for k in 0..8 {
                    w[k] = fma::<F>(alpha, vl[k], t * (yl[k] * from[k]));
                }
                wo[l].0 = w;
            }
        }
        // v of step s becomes the pending one (the buffers trade places, no copy)
        std::mem::swap(&mut vo, &mut vn);
        if t == 0.0 {
            vo.fill(ZERO);
        }
    }
}

/// 1.0 for the rows >= r of lane l (rows 8l..8l+8), else 0.0: a mask that selects by
/// multiplication, which vectorizes (index compares do not, here).
#[inline(always)]
fn rows_from(r: usize, l: usize) -> [f64; 8] {
    const STEP: [[f64; 8]; 9] = {
        let mut t = [[0.0; 8]; 9];
        let mut m = 0;
        while m < 9 {
            let mut k = m;
            while k < 8 {
                t[m][k] = 1.0;
                k += 1;
            }
            m += 1;
        }
        t
    };
    STEP[r.saturating_sub(8 * l).min(8)]
}

/// Columns j0..n of `a`, lane by lane from l0: c -= vo w_c + wo v_c with (v_c, w_c)
/// the entries of vo, wo at row c, and y = sum_c c vn_c. Lane-major, so that each
/// lane's sum stays in registers (four partial sums, a short chain).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn update_lanes<const F: bool>(a: &mut [Lane], la: usize, n: usize, j0: usize, l0: usize, vo: &[Lane], wo: &[Lane], vn: &[Lane], y: &mut [Lane]) {
    let (vf, wf, pf) = (&lanes_as_f64_ref(vo)[..n], &lanes_as_f64_ref(wo)[..n], &lanes_as_f64_ref(vn)[..n]);
    // checked once here, so that the loops below (front-end bound) have no bounds checks
    assert!(l0 <= la && la <= vo.len() && la <= wo.len() && la <= y.len() && n * la <= a.len());
    let base = a.as_mut_ptr();
    for l in l0..la {
        let (v, w) = (vo[l].0, wo[l].0);
        let mut acc = [[0.0f64; 8]; 4];
        let column = |j: usize, acc: &mut [f64; 8]| {
            // SAFETY: j < n <= the lengths of vf, wf, pf; j * la + l < n * la <= a.len()
            let (nv, nw, p, col) = unsafe { (-*vf.get_unchecked(j), -*wf.get_unchecked(j), *pf.get_unchecked(j), &mut (*base.add(j * la + l)).0) };
            for k in 0..8 {
                let x = fma::<F>(w[k], nv, fma::<F>(v[k], nw, col[k]));
                col[k] = x;
                acc[k] = fma::<F>(x, p, acc[k]);
            }
        };
        let mut j = j0;
        while j + 4 <= n {
            // unrolled by hand: indexing acc by j % 4 would keep it in memory
            let [a0, a1, a2, a3] = &mut acc;
            column(j, a0);
            column(j + 1, a1);
            column(j + 2, a2);
            column(j + 3, a3);
            j += 4;
        }
        while j < n {
            column(j, &mut acc[0]);
            j += 1;
        }
        y[l].0 = std::array::from_fn(|k| (acc[0][k] + acc[1][k]) + (acc[2][k] + acc[3][k]));
    }
}

/// Q = H_0 H_1 ... H_{n-3} into z (`lanes` 8-row lanes per column, rows n.. zero),
/// backward accumulation (`dorg2r`). `v` (`lanes` long) is scratch for the reflector,
/// zero-padded so that every column is processed in whole aligned lanes.
#[inline(always)]
fn form_q<const F: bool>(n: usize, ld: usize, a: &[f64], tau: &[f64], z: &mut [Lane], lanes: usize, v: &mut [Lane]) {
    z.fill(Lane([0.0; 8]));
    let zf = lanes_as_f64(z);
    for i in 0..n {
        zf[i * lanes * 8 + i] = 1.0;
    }
    if n < 3 {
        return;
    }
    v.fill(Lane([0.0; 8]));
    for s in (0..n - 2).rev() {
        let t = tau[s];
        let refl = &a[s * ld + s + 2..s * ld + n];
        {
            // v = [1, reflector] on rows s+1..n (row s+2 of the last step's v is overwritten)
            let vf = lanes_as_f64(v);
            vf[s + 1] = 1.0;
            vf[s + 2..n].copy_from_slice(refl);
        }
        if t != 0.0 {
            // columns s+2..n of the block: z_j -= t (v . z_j) v, four columns at a time
            let l0 = (s + 1) / 8;
            let mut j = s + 2;
            while j + 4 <= n {
                reflect_columns::<F, 4>(z, lanes, j, l0, v, t);
                j += 4;
            }
            while j < n {
                reflect_columns::<F, 1>(z, lanes, j, l0, v, t);
                j += 1;
            }
        }
        // column s+1 of the block was e_0: becomes e_0 - tau v
        let col = &mut lanes_as_f64(z)[(s + 1) * lanes * 8 + s + 1..(s + 1) * lanes * 8 + n];
        col[0] = 1.0 - t;
        for (r, &vi) in col[1..].iter_mut().zip(refl) {
            *r = -t * vi;
        }
        lanes_as_f64(v)[s + 1] = 0.0;
    }
}

/// Columns j..j+G of z: z_c -= t (v . z_c) v over lanes l0.. (v zero outside its rows).
#[inline(always)]
fn reflect_columns<const F: bool, const G: usize>(z: &mut [Lane], lanes: usize, j: usize, l0: usize, v: &[Lane], t: f64) {
    let mut acc = [[0.0f64; 8]; G];
    for l in l0..lanes {
        let vl = v[l].0;
        for (c, a) in acc.iter_mut().enumerate() {
            let zl = z[(j + c) * lanes + l].0;
            for k in 0..8 {
                a[k] = fma::<F>(vl[k], zl[k], a[k]);
            }
        }
    }
    let h: [f64; G] = std::array::from_fn(|c| -t * hsum(acc[c]));
    for l in l0..lanes {
        let vl = v[l].0;
        for (c, &hc) in h.iter().enumerate() {
            let mut zl = z[(j + c) * lanes + l].0;
            for k in 0..8 {
                zl[k] = fma::<F>(hc, vl[k], zl[k]);
            }
            z[(j + c) * lanes + l].0 = zl;
        }
    }
}

/// Eigenvalues of [[a, b], [b, c]], |rt1| >= |rt2| (LAPACK dlae2), and its square-root term rt.
pub(crate) fn lae2_rt(a: f64, b: f64, c: f64) -> (f64, f64, f64) {
    let sm = a + c;
    let df = a - c;
    let adf = df.abs();
    let tb = b + b;
    let ab = tb.abs();
    let (acmx, acmn) = if a.abs() > c.abs() { (a, c) } else { (c, a) };
    let rt = if adf > ab {
        adf * (1.0 + (ab / adf).powi(2)).sqrt()
    } else if adf < ab {
        ab * (1.0 + (adf / ab).powi(2)).sqrt()
    } else {
        ab * std::f64::consts::SQRT_2
    };
    if sm < 0.0 {
        let rt1 = 0.5 * (sm - rt);
        (rt1, (acmx / rt1) * acmn - (b / rt1) * b, rt)
    } else if sm > 0.0 {
        let rt1 = 0.5 * (sm + rt);
        (rt1, (acmx / rt1) * acmn - (b / rt1) * b, rt)
    } else {
        (0.5 * rt, -0.5 * rt, rt)
    }
}

/// dlae2 plus the unit eigenvector (cs1, sn1) of rt1 (LAPACK dlaev2).
fn laev2(a: f64, b: f64, c: f64) -> (f64, f64, f64, f64) {
    let sm = a + c;
    let df = a - c;
    let tb = b + b;
    let ab = tb.abs();
    let (rt1, rt2, rt) = lae2_rt(a, b, c);
    let sgn1 = if sm < 0.0 { -1.0 } else { 1.0 };
    let (cs, sgn2) = if df >= 0.0 { (df + rt, 1.0) } else { (df - rt, -1.0) };
    let (mut cs1, mut sn1);
    if cs.abs() > ab {
        let ct = -tb / cs;
        sn1 = 1.0 / (1.0 + ct * ct).sqrt();
        cs1 = ct * sn1;
    } else if ab == 0.0 {
        cs1 = 1.0;
        sn1 = 0.0;
    } else {
        let tn = -cs / tb;
        cs1 = 1.0 / (1.0 + tn * tn).sqrt();
        sn1 = tn * cs1;
    }
    if sgn1 == sgn2 {
        let tn = cs1;
        cs1 = -sn1;
        sn1 = tn;
    }
    (rt1, rt2, cs1, sn1)
}

/// Plane rotation (c, s, r) with [c s; -s c] [f; g] = [r; 0] (LAPACK dlartg, unscaled:
/// entries are in the safe range).
#[inline(always)]
fn lartg(f: f64, g: f64) -> (f64, f64, f64) {
    if g == 0.0 {
        (1.0, 0.0, f)
    } else if f == 0.0 {
        (0.0, 1.0f64.copysign(g), g.abs())
    } else {
        // sqrt and reciprocal in parallel (not in series): 1/d = d / d^2
        let dd = f * f + g * g;
        let d = dd.sqrt();
        let inv = d * (1.0 / dd);
        (f.abs() * inv, g * inv.copysign(f), d.copysign(f))
    }
}

/// sqrt(x^2 + 1) (dlapy2(x, 1)) without overflow.
#[inline(always)]
pub(crate) fn pythag1(x: f64) -> f64 {
    let ax = x.abs();
    if ax > 1e150 {
        ax
    } else {
        (ax * ax + 1.0).sqrt()
    }
}

/// State of one implicit QL/QR bulge chase (LAPACK dsteqr inner loop).
struct Bulge {
    g: f64,
    p: f64,
    c: f64,
    s: f64,
}

impl Bulge {
    #[inline(always)]
    fn new(g: f64) -> Self {
        Bulge { g, p: 0.0, c: 1.0, s: 1.0 }
    }

    /// QL step at row i of a sweep that started at m (dsteqr loop 70).
    #[inline(always)]
    fn ql<S: Sink>(&mut self, d: &mut [f64], e: &mut [f64], z: &mut S, i: usize, m: usize) {
        let (c, s) = self.ql_step(d, e, i, m);
        // dlasr('R', 'V', 'B') with (c, -s) on columns i, i+1
        z.push(Rot::One { i: i as u32, c, s: -s });
    }

    /// The QL step without the rotation of z; returns the rotation (c, s).
    #[inline(always)]
    fn ql_step(&mut self, d: &mut [f64], e: &mut [f64], i: usize, m: usize) -> (f64, f64) {
        let f = self.s * e[i];
        let b = self.c * e[i];
        let (c, s, r) = lartg(self.g, f);
        self.c = c;
        self.s = s;
        if i != m - 1 {
            e[i + 1] = r;
        }
        let g = d[i + 1] - self.p;
        let r = (d[i] - g) * s + 2.0 * c * b;
        self.p = s * r;
        d[i + 1] = g + self.p;
        self.g = c * r - b;
        (c, s)
    }

    /// QR step at row i of a sweep that started at m (dsteqr loop 120).
    #[inline(always)]
    fn qr<S: Sink>(&mut self, d: &mut [f64], e: &mut [f64], z: &mut S, i: usize, m: usize) {
        let (c, s) = self.qr_step(d, e, i, m);
        // dlasr('R', 'V', 'F') with (c, s) on columns i, i+1
        z.push(Rot::One { i: i as u32, c, s });
    }

    /// The QR step without the rotation of z; returns the rotation (c, s).
    #[inline(always)]
    fn qr_step(&mut self, d: &mut [f64], e: &mut [f64], i: usize, m: usize) -> (f64, f64) {
        let f = self.s * e[i];
        let b = self.c * e[i];
        let (c, s, r) = lartg(self.g, f);
        self.c = c;
        self.s = s;
        if i != m {
            e[i - 1] = r;
        }
        let g = d[i] - self.p;
        let r = (d[i + 1] - g) * s + 2.0 * c * b;
        self.p = s * r;
        d[i] = g + self.p;
        self.g = c * r - b;
        (c, s)
    }
}

/// The next unreduced block of rows l1.. (the splitting of LAPACK dsteqr and dsterf):
/// zeroes e[l1-1] and the first negligible e after it, skips blocks of one row or all
/// zeros, and advances `l1` past the block. Returns its ends oriented for QL (l, lend)
/// with lend > l, or for QR (lend < l) when |d| is smaller at the far end; None when
/// no rows are left. Only e of the returned block and before it is touched.
pub(crate) fn next_block(d: &[f64], e: &mut [f64], l1: &mut usize, n: usize) -> Option<(usize, usize)> {
    loop {
        let start = *l1;
        if start >= n {
            return None;
        }
        if start > 0 {
            e[start - 1] = 0.0;
        }
        let mut m = n - 1;
        for mm in start..n - 1 {
            let tst = e[mm].abs();
            if tst == 0.0 {
                m = mm;
                break;
            }
            if tst <= (d[mm].abs().sqrt() * d[mm + 1].abs().sqrt()) * EPS {
                e[mm] = 0.0;
                m = mm;
                break;
            }
        }
        *l1 = m + 1;
        if m == start || d[start..=m].iter().chain(&e[start..m]).all(|&x| x == 0.0) {
            continue;
        }
        return Some(if d[m].abs() < d[start].abs() { (m, start) } else { (start, m) });
    }
}

/// Where a [`Steqr`] (or [`crate::linalg::sterf`]) iteration stands.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Phase {
    NewBlock,
    Ql,
    Qr,
    BlockDone,
    Done,
}

/// One double sweep: QL or QR, block ends, Wilkinson shift.
#[derive(Clone, Copy)]
struct Sweep {
    ql: bool,
    l: usize,
    m: usize,
    sigma: f64,
}

/// LAPACK dsteqr's control logic (splitting, deflation, QL or QR per block, shifts)
/// as a resumable iteration: `advance` runs it until the next double sweep is due.
/// The sweeps of two problems can then be interleaved ([`steqr_pair`]) so that their
/// latency-bound rotation chains overlap; each problem sees exactly the operations
/// of a solo run, so both give bit-identical results.
struct Steqr {
    n: usize,
    nmaxit: usize,
    jtot: usize,
    l1: usize,
    l: usize,
    lend: usize,
    phase: Phase,
}

impl Steqr {
    fn new(n: usize) -> Self {
        Steqr { n, nmaxit: n * MAXIT, jtot: 0, l1: 0, l: 0, lend: 0, phase: if n <= 1 { Phase::Done } else { Phase::NewBlock } }
    }

    /// Runs the control logic (deflations, 2x2 blocks) up to the next sweep; None when done.
    #[inline(always)]
    fn advance<S: Sink>(&mut self, d: &mut [f64], e: &mut [f64], z: &mut S) -> Result<Option<Sweep>, NotConverged> {
        let n = self.n;
        let eps2 = EPS * EPS;
        loop {
            match self.phase {
                Phase::Done => return Ok(None),
                Phase::NewBlock => {
                    let Some((l, lend)) = next_block(d, e, &mut self.l1, n) else {
                        self.phase = Phase::Done;
                        return Ok(None);
                    };
                    self.l = l;
                    self.lend = lend;
                    self.phase = if lend > l { Phase::Ql } else { Phase::Qr };
                }
                Phase::Ql => {
                    let (l, lend) = (self.l, self.lend);
                    let mut m = lend;
                    if l != lend {
                        for mm in l..lend {
                            let tst = e[mm].abs().powi(2);
                            if tst <= (eps2 * d[mm].abs()) * d[mm + 1].abs() + SAFMIN {
                                m = mm;
                                break;
                            }
                        }
                    }
                    if m < lend {
                        e[m] = 0.0;
                    }
                    let p = d[l];
                    if m == l || m == l + 1 {
                        if m == l + 1 {
                            let (rt1, rt2, c, s) = laev2(d[l], e[l], d[l + 1]);
                            z.push(Rot::One { i: l as u32, c, s });
                            d[l] = rt1;
                            d[l + 1] = rt2;
                            e[l] = 0.0;
                        }
                        self.l = m + 1;
                        if self.l > lend {
                            self.phase = Phase::BlockDone;
                        }
                        continue;
                    }
                    if self.jtot >= self.nmaxit {
                        self.phase = Phase::BlockDone;
                        continue;
                    }
                    self.jtot += 2;
                    // Wilkinson's shift from the leading 2x2, used for two sweeps (see Run)
                    let g0 = (d[l + 1] - p) / (2.0 * e[l]);
                    let sigma = p - e[l] / (g0 + pythag1(g0).copysign(g0));
                    return Ok(Some(Sweep { ql: true, l, m, sigma }));
                }
                Phase::Qr => {
                    let (l, lend) = (self.l, self.lend);
                    let mut m = lend;
                    if l != lend {
                        for mm in (lend + 1..=l).rev() {
                            let tst = e[mm - 1].abs().powi(2);
                            if tst <= (eps2 * d[mm].abs()) * d[mm - 1].abs() + SAFMIN {
                                m = mm;
                                break;
                            }
                        }
                    }
                    if m > lend {
                        e[m - 1] = 0.0;
                    }
                    let p = d[l];
                    if m == l || m + 1 == l {
                        if m + 1 == l {
                            let (rt1, rt2, c, s) = laev2(d[l - 1], e[l - 1], d[l]);
                            z.push(Rot::One { i: (l - 1) as u32, c, s });
                            d[l - 1] = rt1;
                            d[l] = rt2;
                            e[l - 1] = 0.0;
                        }
                        if m < lend + 1 {
                            self.phase = Phase::BlockDone;
                        } else {
                            self.l = m - 1;
                        }
                        continue;
                    }
                    if self.jtot >= self.nmaxit {
                        self.phase = Phase::BlockDone;
                        continue;
                    }
                    self.jtot += 2;
                    let g0 = (d[l - 1] - p) / (2.0 * e[l - 1]);
                    let sigma = p - e[l - 1] / (g0 + pythag1(g0).copysign(g0));
                    return Ok(Some(Sweep { ql: false, l, m, sigma }));
                }
                Phase::BlockDone => {
                    if self.jtot >= self.nmaxit {
                        self.phase = Phase::Done;
                        return if e[..n - 1].iter().any(|&x| x != 0.0) { Err(NotConverged) } else { Ok(None) };
                    }
                    self.phase = Phase::NewBlock;
                }
            }
        }
    }
}

/// A double sweep in progress: one shift drives two bulges chased one row apart,
/// so the two (latency-bound) rotation chains overlap. Exactly two dsteqr sweeps in
/// a row, except that the second one reuses the first shift (chosen before the sweep).
struct Run {
    sw: Sweep,
    b1: Bulge,
    b2: Bulge,
    /// next row of the middle steps
    i: usize,
    /// middle steps left
    left: usize,
}

impl Run {
    #[inline(always)]
    fn start<S: Sink>(sw: Sweep, d: &mut [f64], e: &mut [f64], z: &mut S) -> Run {
        let (l, m) = (sw.l, sw.m);
        let mut b1 = Bulge::new(d[m] - sw.sigma);
        if sw.ql {
            b1.ql(d, e, z, m - 1, m);
            Run { sw, b1, b2: Bulge::new(d[m] - sw.sigma), i: m - 1, left: m - 1 - l }
        } else {
            b1.qr(d, e, z, m, m);
            Run { sw, b1, b2: Bulge::new(d[m] - sw.sigma), i: m + 1, left: l - m - 1 }
        }
    }

    /// One middle step: b1 at row i, b2 one row behind, both rotations in one pass over z.
    #[inline(always)]
    fn step<S: Sink>(&mut self, d: &mut [f64], e: &mut [f64], z: &mut S) {
        let m = self.sw.m;
        if self.sw.ql {
            let i = self.i - 1;
            self.i = i;
            let (c1, s1) = self.b1.ql_step(d, e, i, m);
            let (c2, s2) = self.b2.ql_step(d, e, i + 1, m);
            z.push(Rot::Up { i: i as u32, c1, s1: -s1, c2, s2: -s2 });
        } else {
            let i = self.i;
            self.i = i + 1;
            let (c1, s1) = self.b1.qr_step(d, e, i, m);
            let (c2, s2) = self.b2.qr_step(d, e, i - 1, m);
            z.push(Rot::Down { i: (i - 1) as u32, c1, s1, c2, s2 });
        }
        self.left -= 1;
    }

    #[inline(always)]
    fn finish<S: Sink>(mut self, d: &mut [f64], e: &mut [f64], z: &mut S) {
        let (l, m) = (self.sw.l, self.sw.m);
        if self.sw.ql {
            d[l] -= self.b1.p;
            e[l] = self.b1.g;
            self.b2.ql(d, e, z, l, m);
            d[l] -= self.b2.p;
            e[l] = self.b2.g;
        } else {
            d[l] -= self.b1.p;
            e[l - 1] = self.b1.g;
            self.b2.qr(d, e, z, l - 1, m);
            d[l] -= self.b2.p;
            e[l - 1] = self.b2.g;
        }
    }
}

/// One plane rotation of the iteration, or the two of a double-sweep step (on
/// columns i..i+3 of z), as the QL/QR chain hands them to a [`Sink`].
#[derive(Clone, Copy)]
pub(crate) enum Rot {
    /// (c, s) on columns (i, i+1): z_i' = c z_i + s z_{i+1}, z_{i+1}' = c z_{i+1} - s z_i
    One { i: u32, c: f64, s: f64 },
    /// (c1, s1) on (i, i+1), then (c2, s2) on (i+1, i+2)
    Up { i: u32, c1: f64, s1: f64, c2: f64, s2: f64 },
    /// (c1, s1) on (i+1, i+2), then (c2, s2) on (i, i+1)
    Down { i: u32, c1: f64, s1: f64, c2: f64, s2: f64 },
}

/// Where the iteration's rotations go (applied at once to Q in lanes: [`Apply`]).
pub(crate) trait Sink {
    fn push(&mut self, r: Rot);
}

/// Applies each rotation to z (`lanes` 8-row lanes per column, rows n.. zero) as it
/// comes, so that the rotations overlap the latency-bound chain. (Recording them and
/// applying them afterwards, 16 rows at a time with a sweep's shared columns kept in
/// registers, was measured slower: 57 against 50 us at n = 42, as the rotations then
/// no longer hide in the chain's latency.)
pub(crate) struct Apply<'a, const F: bool> {
    z: &'a mut [Lane],
    lanes: usize,
}

impl<const F: bool> Sink for Apply<'_, F> {
    #[inline(always)]
    fn push(&mut self, r: Rot) {
        let (z, lanes) = (&mut *self.z, self.lanes);
        let col = |j: usize| j * lanes;
        match r {
            Rot::One { i, c, s } => {
                let i = i as usize;
                for l in 0..lanes {
                    let (mut x, mut y) = (z[col(i) + l].0, z[col(i + 1) + l].0);
                    rot8::<F>(&mut x, &mut y, c, s);
                    z[col(i) + l].0 = x;
                    z[col(i + 1) + l].0 = y;
                }
            }
            Rot::Up { i, c1, s1, c2, s2 } => {
                let i = i as usize;
                for l in 0..lanes {
                    let (p, mut q, mut r) = (z[col(i) + l].0, z[col(i + 1) + l].0, z[col(i + 2) + l].0);
                    let mut w = [0.0; 8];
                    up8::<F>(&p, &mut q, &mut r, &mut w, (c1, s1, c2, s2));
                    // Up(i) leaves (i, i+1, i+2) = (q, r, w)
                    z[col(i) + l].0 = q;
                    z[col(i + 1) + l].0 = r;
                    z[col(i + 2) + l].0 = w;
                }
            }
            Rot::Down { i, c1, s1, c2, s2 } => {
                let i = i as usize;
                for l in 0..lanes {
                    let (mut p, mut q, r) = (z[col(i) + l].0, z[col(i + 1) + l].0, z[col(i + 2) + l].0);
                    let mut x = [0.0; 8];
                    down8::<F>(&mut p, &mut q, &r, &mut x, (c1, s1, c2, s2));
                    // Down(i) leaves (i, i+1, i+2) = (x, p, q)
                    z[col(i) + l].0 = x;
                    z[col(i + 1) + l].0 = p;
                    z[col(i + 2) + l].0 = q;
                }
            }
        }
    }
}

/// [`Rot::Up`] on 8 rows of columns (p, q, r) = (i, i+1, i+2): afterwards column i
/// is in q, i+1 in r, i+2 in w. The operand that a run of Up steps carries from one
/// step to the next (q, r) goes into the FMA, not the product.
#[inline(always)]
fn up8<const F: bool>(p: &[f64; 8], q: &mut [f64; 8], r: &mut [f64; 8], w: &mut [f64; 8], (c1, s1, c2, s2): (f64, f64, f64, f64)) {
    for l in 0..8 {
        let (pp, qq, rr) = (p[l], q[l], r[l]);
        let q1 = fma::<F>(c1, qq, -s1 * pp);
        q[l] = fma::<F>(s1, qq, c1 * pp);
        r[l] = fma::<F>(s2, rr, c2 * q1);
        w[l] = fma::<F>(c2, rr, -s2 * q1);
    }
}

/// [`Rot::Down`] on 8 rows of columns (p, q, r) = (i, i+1, i+2): afterwards column i
/// is in x, i+1 in p, i+2 in q.
#[inline(always)]
fn down8<const F: bool>(p: &mut [f64; 8], q: &mut [f64; 8], r: &[f64; 8], x: &mut [f64; 8], (c1, s1, c2, s2): (f64, f64, f64, f64)) {
    for l in 0..8 {
        let (pp, qq, rr) = (p[l], q[l], r[l]);
        let q1 = fma::<F>(c1, qq, s1 * rr);
        q[l] = fma::<F>(-s1, qq, c1 * rr);
        x[l] = fma::<F>(c2, pp, s2 * q1);
        p[l] = fma::<F>(-s2, pp, c2 * q1);
    }
}

/// Eight rows of one column of z, 64-byte aligned (one AVX-512 register).
#[derive(Clone, Copy)]
#[repr(C, align(64))]
pub(crate) struct Lane([f64; 8]);

/// The lanes as one column-major f64 slice (read only).
#[inline(always)]
fn lanes_as_f64_ref(z: &[Lane]) -> &[f64] {
    // SAFETY: as in lanes_as_f64.
    unsafe { std::slice::from_raw_parts(z.as_ptr().cast::<f64>(), z.len() * 8) }
}

/// The lanes as one column-major f64 slice.
#[inline(always)]
fn lanes_as_f64(z: &mut [Lane]) -> &mut [f64] {
    // SAFETY: Lane is repr(C) over [f64; 8] (size 64, no padding), so the lanes are
    // 8 * len contiguous, initialized f64s; the borrow is carried over.
    unsafe { std::slice::from_raw_parts_mut(z.as_mut_ptr().cast::<f64>(), z.len() * 8) }
}

/// (x, y) <- (c x + s y, c y - s x) on 8 rows.
#[inline(always)]
fn rot8<const F: bool>(x: &mut [f64; 8], y: &mut [f64; 8], c: f64, s: f64) {
    for l in 0..8 {
        let (a, b) = (x[l], y[l]);
        x[l] = fma::<F>(s, b, c * a);
        y[l] = fma::<F>(-s, a, c * b);
    }
}

/// Eigenvalues of the tridiagonal (d, e) (LAPACK dsteqr); with V the rotations for
/// the eigenvectors (compz = 'V') go to `sink`.
#[inline(always)]
fn steqr<S: Sink>(n: usize, d: &mut [f64], e: &mut [f64], sink: &mut S) -> Result<(), NotConverged> {
    let mut s = Steqr::new(n);
    while let Some(sw) = s.advance(d, e, sink)? {
        let mut r = Run::start(sw, d, e, sink);
        while r.left > 0 {
            r.step(d, e, sink);
        }
        r.finish(d, e, sink);
    }
    Ok(())
}

/// One tridiagonal problem of a pair: n, d, e, where its rotations go.
type Tri<'a, S> = (usize, &'a mut [f64], &'a mut [f64], &'a mut S);

/// [`steqr`] of two independent problems with their sweeps interleaved step by step
/// (four rotation chains in flight instead of two); bit-identical to two solo runs.
#[inline(always)]
fn steqr_pair<S: Sink>(a: Tri<S>, b: Tri<S>) -> [Result<(), NotConverged>; 2] {
    let (na, da, ea, za) = a;
    let (nb, db, eb, zb) = b;
    let (mut sa, mut sb) = (Steqr::new(na), Steqr::new(nb));
    let mut res = [Ok(()), Ok(())];
    loop {
        let next = |s: &mut Steqr, r: &mut Result<(), NotConverged>, d: &mut [f64], e: &mut [f64], z: &mut S| {
            if r.is_err() {
                return None;
            }
            s.advance(d, e, z).unwrap_or_else(|x| {
                *r = Err(x);
                None
            })
        };
        let [ra, rb] = &mut res;
        let wa = next(&mut sa, ra, da, ea, za);
        let wb = next(&mut sb, rb, db, eb, zb);
        match (wa, wb) {
            (None, None) => return res,
            (Some(x), Some(y)) => {
                let mut pa = Run::start(x, da, ea, za);
                let mut pb = Run::start(y, db, eb, zb);
                while pa.left > 0 && pb.left > 0 {
                    pa.step(da, ea, za);
                    pb.step(db, eb, zb);
                }
                while pa.left > 0 {
                    pa.step(da, ea, za);
                }
                while pb.left > 0 {
                    pb.step(db, eb, zb);
                }
                pa.finish(da, ea, za);
                pb.finish(db, eb, zb);
            }
            (Some(x), None) => {
                let mut pa = Run::start(x, da, ea, za);
                while pa.left > 0 {
                    pa.step(da, ea, za);
                }
                pa.finish(da, ea, za);
            }
            (None, Some(y)) => {
                let mut pb = Run::start(y, db, eb, zb);
                while pb.left > 0 {
                    pb.step(db, eb, zb);
                }
                pb.finish(db, eb, zb);
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use faer::diag::DiagMut;
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{self, ComputeEigenvectors};
    use faer::{MatMut, MatRef, Par};

    /// Deterministic LCG in [0, 1) for the tests (no rand crate).
    pub(crate) struct Lcg(pub(crate) u64);
    impl Lcg {
        pub(crate) fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn faer_eig(a: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
        let req = evd::self_adjoint_evd_scratch::<f64>(n, ComputeEigenvectors::Yes, Par::Seq, Default::default());
        let mut buf = MemBuffer::new(req);
        let (mut vals, mut vecs) = (vec![0.0; n], vec![0.0; n * n]);
        evd::self_adjoint_evd(
            MatRef::from_column_major_slice(a, n, n),
            DiagMut::from_slice_mut(&mut vals),
            Some(MatMut::from_column_major_slice_mut(&mut vecs, n, n)),
            Par::Seq,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .unwrap();
        (vals, vecs)
    }

    /// Symmetric test matrices: random, graded, with repeated eigenvalues, diagonal, zero.
    fn cases() -> Vec<(String, usize, Vec<f64>)> {
        let mut out = Vec::new();
        let mut r = Lcg(5);
        for n in [1, 2, 3, 4, 5, 7, 12, 17, 36, 42, 54, 66, 90, 129] {
            let mut a = vec![0.0; n * n];
            for j in 0..n {
                for i in j..n {
                    let x = r.next() - 0.5;
                    a[i + j * n] = x;
                    a[j + i * n] = x;
                }
            }
            out.push((format!("random {n}"), n, a.clone()));
            // graded: D A D with D spanning 8 decades (like a stiff gear's M^-1/2 K M^-1/2)
            let g: Vec<f64> = (0..n).map(|i| 10f64.powf(8.0 * ((i * 7) % n) as f64 / n as f64)).collect();
            let ga: Vec<f64> = (0..n * n).map(|k| a[k] * g[k % n] * g[k / n]).collect();
            out.push((format!("graded {n}"), n, ga));
            // Q diag(1,1,1,2,2,3,...) Q^T: repeated eigenvalues
            let mut q = vec![0.0; n * n];
            for (i, x) in q.iter_mut().enumerate() {
                *x = if i % (n + 1) == 0 { 1.0 } else { 0.0 };
            }
            for _ in 0..3 {
                let v: Vec<f64> = (0..n).map(|_| r.next() - 0.5).collect();
                let vv: f64 = v.iter().map(|x| x * x).sum();
                for j in 0..n {
                    let dotv: f64 = (0..n).map(|i| v[i] * q[i + j * n]).sum();
                    for i in 0..n {
                        q[i + j * n] -= 2.0 * v[i] * dotv / vv;
                    }
                }
            }
            let lam: Vec<f64> = (0..n).map(|i| (i / 3) as f64).collect();
            let mut rep = vec![0.0; n * n];
            for j in 0..n {
                for i in 0..n {
                    rep[i + j * n] = (0..n).map(|k| q[i + k * n] * lam[k] * q[j + k * n]).sum();
                }
            }
            out.push((format!("repeated {n}"), n, rep));
        }
        out.push(("diagonal".into(), 4, vec![3.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 2.0]));
        out.push(("zero".into(), 3, vec![0.0; 9]));
        out
    }

    #[test]
    fn pair_is_bit_identical_to_two_solves() {
        let cases = cases();
        // consecutive cases of one size: random with graded, graded with repeated spectra
        for w in cases.windows(2).filter(|w| w[0].1 == w[1].1) {
            let ((_, n, a), (_, _, b)) = (&w[0], &w[1]);
            let n = *n;
            for vectors in [false, true] {
                let (mut x, mut y) = (SymEigen::new(n, vectors), SymEigen::new(n, vectors));
                let (mut va, mut vb, mut qa, mut qb) = (vec![0.0; n], vec![0.0; n], vec![0.0; n * n], vec![0.0; n * n]);
                x.solve(a, &mut va, vectors.then_some(&mut qa[..])).unwrap();
                y.solve(b, &mut vb, vectors.then_some(&mut qb[..])).unwrap();
                let (mut pa, mut pb, mut ra, mut rb) = (vec![0.0; n], vec![0.0; n], vec![0.0; n * n], vec![0.0; n * n]);
                let res = x.solve_pair(a, &mut pa, vectors.then_some(&mut ra[..]), &mut y, b, &mut pb, vectors.then_some(&mut rb[..]));
                assert!(res.iter().all(|r| r.is_ok()));
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&va), bits(&pa), "n={n}");
                assert_eq!(bits(&vb), bits(&pb), "n={n}");
                if vectors {
                    assert_eq!(bits(&qa), bits(&ra), "n={n}");
                    assert_eq!(bits(&qb), bits(&rb), "n={n}");
                }
            }
        }
    }

    #[test]
    fn agrees_with_faer() {
        for (name, n, a) in cases() {
            let (fv, _) = faer_eig(&a, n);
            let top = fv.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
            let mut s = SymEigen::new(n, true);
            let (mut vals, mut vecs) = (vec![0.0; n], vec![0.0; n * n]);
            s.solve(&a, &mut vals, Some(&mut vecs)).unwrap();
            let mut s0 = SymEigen::new(n, false);
            let mut vals0 = vec![0.0; n];
            s0.solve(&a, &mut vals0, None).unwrap();
            for j in 0..n {
                assert!((vals[j] - fv[j]).abs() <= 4e-15 * n as f64 * top, "{name}: vals[{j}] {} vs faer {}", vals[j], fv[j]);
                assert!((vals0[j] - fv[j]).abs() <= 4e-15 * n as f64 * top, "{name}: values-only [{j}] {} vs faer {}", vals0[j], fv[j]);
            }
            assert!(vals.windows(2).all(|w| w[0] <= w[1]) && vals0.windows(2).all(|w| w[0] <= w[1]));
            // orthonormal and residual
            for p in 0..n {
                for q in 0..n {
                    let d: f64 = (0..n).map(|i| vecs[i + p * n] * vecs[i + q * n]).sum();
                    assert!((d - if p == q { 1.0 } else { 0.0 }).abs() < 1e-13, "{name}: Q^T Q [{p},{q}] = {d}");
                }
                let res: f64 = (0..n)
                    .map(|i| {
                        let av: f64 = (0..n).map(|k| a[i + k * n] * vecs[k + p * n]).sum();
                        (av - vals[p] * vecs[i + p * n]).powi(2)
                    })
                    .sum::<f64>()
                    .sqrt();
                assert!(res <= 1e-14 * n as f64 * top, "{name}: residual of {p}: {res}");
            }
        }
    }

    #[test]
    fn declines_what_is_out_of_range() {
        let n = 5;
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            a[i * (n + 1)] = 1.0 + i as f64;
        }
        let mut big = a.clone();
        big[1] = 1e200;
        let mut nan = a.clone();
        nan[2] = f64::NAN;
        let (mut x, mut y) = (SymEigen::new(n, false), SymEigen::new(n, false));
        let (mut v, mut w) = (vec![0.0; n], vec![0.0; n]);
        assert_eq!(x.solve(&big, &mut v, None), Err(Unsolved::OutOfRange));
        assert_eq!(x.solve(&nan, &mut v, None), Err(Unsolved::OutOfRange));
        // in a pair, the other problem is still solved
        let r = x.solve_pair(&a, &mut v, None, &mut y, &big, &mut w, None);
        assert_eq!(r, [Ok(()), Err(Unsolved::OutOfRange)]);
        assert_eq!(v, vec![1.0, 2.0, 3.0, 4.0, 5.0]);
    }

    #[test]
    fn tiny_coupling_beside_a_huge_diagonal_stays_finite() {
        // a largest entry at the top of the range (1e150) and a first column whose
        // entries below the subdiagonal are 1e-160: the reflector's scale is about
        // 3e159, so any row scaled before its mask would overflow and turn into NaN
        let n = 12;
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            a[i * (n + 1)] = 1.0;
        }
        a[0] = 1e150;
        for i in 2..n {
            (a[i], a[i * n]) = (1e-160, 1e-160);
        }
        for vectors in [false, true] {
            let mut s = SymEigen::new(n, vectors);
            let (mut v, mut q) = (vec![0.0; n], vec![0.0; n * n]);
            s.solve(&a, &mut v, vectors.then_some(q.as_mut_slice())).unwrap();
            assert!(v.iter().chain(&q).all(|x| x.is_finite()), "vectors={vectors}: {v:?}");
            assert_eq!(v[n - 1], 1e150);
        }
    }

    #[test]
    fn reads_only_the_lower_triangle() {
        let n = 9;
        let mut r = Lcg(3);
        let mut a = vec![0.0; n * n];
        for j in 0..n {
            for i in j..n {
                let x = r.next();
                a[i + j * n] = x;
                a[j + i * n] = x;
            }
        }
        let mut b = a.clone();
        for j in 0..n {
            for i in 0..j {
                b[i + j * n] = f64::NAN;
            }
        }
        let mut s = SymEigen::new(n, true);
        let (mut v1, mut q1, mut v2, mut q2) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n], vec![0.0; n * n]);
        s.solve(&a, &mut v1, Some(&mut q1)).unwrap();
        s.solve(&b, &mut v2, Some(&mut q2)).unwrap();
        assert_eq!(v1, v2);
        assert_eq!(q1, q2);
    }
}
