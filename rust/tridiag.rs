//! Dense symmetric eigensolver for the small matrices of gear models (n ~ 20..150).
//!
//! Classic and robust, tuned for matrices that live in L1/L2 cache:
//! * Householder tridiagonalization of the lower triangle (LAPACK `dsytd2`
//!   algorithm), with the rank-2 update of step k fused with the symmetric
//!   matrix-vector product of step k+1, so every step is one pass over the
//!   trailing triangle (column-major, contiguous);
//! * implicit QL/QR with Wilkinson shifts as in LAPACK `dsteqr`, except that each
//!   shift drives two sweeps whose bulges are chased one row apart (the rotation
//!   chain is latency-bound: sqrt, division; two independent chains overlap); with vectors,
//!   Q is formed from the reflectors (`dorg2r`-style backward accumulation) and
//!   each rotation is applied at once to two contiguous columns of Q.
//!   Eigenvalues only runs the very same iteration without the rotations, so
//!   both paths give bit-identical eigenvalues (the root-free `dsterf` variant
//!   was measured no faster here, and its eigenvalues differ in the last digits).
//!
//! QL or QR is chosen per unreduced block by the size of its end entries (as
//! LAPACK does), which matters for the strongly graded matrices of stiff gears.
//! The iteration is resumable ([`Steqr`]), so [`SymEigen::solve_pair`] can interleave
//! the sweeps of two independent problems (the batch engine's frequencies path):
//! four rotation chains in flight instead of two, each problem bit-identical to a
//! solo solve.
//! The hot loops are compiled three times (AVX-512F + FMA, AVX2 + FMA, and the
//! baseline x86-64 / other targets) and picked once at run time; the choice
//! depends only on the CPU, so results are reproducible on one machine.
//!
//! [`SymEigen::solve`] reports `Err(NotConverged)` after 30 n iterations (never
//! seen in practice); the caller then falls back to faer.

/// `dsteqr` gave up (more than 30 n QL/QR iterations).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NotConverged;

const EPS: f64 = f64::EPSILON * 0.5; // LAPACK dlamch('E')
const SAFMIN: f64 = f64::MIN_POSITIVE; // dlamch('S')
const MAXIT: usize = 30;

/// Largest |entry| for which the unscaled algorithms are safe (no overflow of
/// squares, no underflow of the rotations); the caller checks the range.
pub const SAFE_MAX: f64 = 1e150;
pub const SAFE_MIN: f64 = 1e-150;

/// Buffers for one size n (allocation-free once built).
pub struct SymEigen {
    n: usize,
    /// leading dimension of `a` and length of the vectors: n + 7 rounded up to 8, the
    /// rows n..ld zero, so the fused kernel runs on whole chunks of 8 with no tail
    ld: usize,
    /// working copy of the lower triangle (ld x n); reflectors end up below the subdiagonal
    a: Vec<f64>,
    d: Vec<f64>,
    e: Vec<f64>,
    tau: Vec<f64>,
    /// v, w of the pending rank-2 update; next v; next y = A22 v
    vv: Vec<f64>,
    ww: Vec<f64>,
    vn: Vec<f64>,
    y: Vec<f64>,
    /// Q, then the eigenvectors in iteration order (n*n when vectors are wanted)
    z: Vec<f64>,
    perm: Vec<usize>,
}

impl SymEigen {
    pub fn new(n: usize, vectors: bool) -> Self {
        let ld = (n + 7).div_ceil(8) * 8;
        SymEigen {
            n,
            ld,
            a: vec![0.0; ld * n],
            d: vec![0.0; n],
            e: vec![0.0; n],
            tau: vec![0.0; n],
            vv: vec![0.0; ld],
            ww: vec![0.0; ld],
            vn: vec![0.0; ld],
            y: vec![0.0; ld],
            z: vec![0.0; if vectors { n * n } else { 0 }],
            perm: vec![0; n],
        }
    }

    pub fn n(&self) -> usize {
        self.n
    }

    /// Eigenvalues (ascending) of the symmetric `a` (n*n column-major, only the
    /// lower triangle is read) into `vals`, and if `vecs` is given the orthonormal
    /// eigenvectors (column j for `vals[j]`). `a` is not modified. Entries must be
    /// finite and within [`SAFE_MIN`, `SAFE_MAX`] in magnitude (or zero).
    pub fn solve(&mut self, a: &[f64], vals: &mut [f64], vecs: Option<&mut [f64]>) -> Result<(), NotConverged> {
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
    pub fn solve_pair(&mut self, a: &[f64], vals: &mut [f64], vecs: Option<&mut [f64]>, other: &mut SymEigen, b: &[f64], vals_b: &mut [f64], vecs_b: Option<&mut [f64]>) -> [Result<(), NotConverged>; 2] {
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
            assert_eq!(self.z.len(), n * n, "SymEigen built without vectors");
        }
        let ld = self.ld;
        for j in 0..n {
            self.a[j * ld + j..j * ld + n].copy_from_slice(&a[j * n + j..(j + 1) * n]);
        }
        n > 0
    }

    /// Ascending order (stable), then gather the eigenvalues and vectors.
    fn gather(&mut self, vals: &mut [f64], vecs: Option<&mut [f64]>) {
        let n = self.n;
        let d = &self.d;
        let perm = &mut self.perm;
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        perm.sort_by(|&x, &y| d[x].total_cmp(&d[y]));
        for (v, &p) in vals.iter_mut().zip(perm.iter()) {
            *v = d[p];
        }
        if let Some(v) = vecs {
            for (col, &p) in v.chunks_exact_mut(n).zip(perm.iter()) {
                col.copy_from_slice(&self.z[p * n..(p + 1) * n]);
            }
        }
    }
}

/// Eigenvalues (left in `d`, unordered) of the symmetric tridiagonal matrix with
/// diagonal `d` and subdiagonal `e[..n-1]` (`e` has length n, overwritten); with
/// `z` (n*n column-major, n = d.len()), its columns are rotated alike, so starting
/// from the identity they end as the eigenvectors. For [`crate::hermitian`].
pub(crate) fn tridiagonal_eigen(d: &mut [f64], e: &mut [f64], z: Option<&mut [f64]>) -> Result<(), NotConverged> {
    let n = d.len();
    assert_eq!(e.len(), n);
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the features were detected at run time.
            return unsafe { tridiagonal_fma(n, d, e, z) };
        }
    }
    match z {
        Some(z) => steqr::<false, true>(n, d, e, z),
        None => steqr::<false, false>(n, d, e, &mut []),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn tridiagonal_fma(n: usize, d: &mut [f64], e: &mut [f64], z: Option<&mut [f64]>) -> Result<(), NotConverged> {
    match z {
        Some(z) => steqr::<true, true>(n, d, e, z),
        None => steqr::<true, false>(n, d, e, &mut []),
    }
}

fn dispatch(s: &mut SymEigen, vectors: bool) -> Result<(), NotConverged> {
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
unsafe fn run_avx512(s: &mut SymEigen, vectors: bool) -> Result<(), NotConverged> {
    run::<true>(s, vectors)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2(s: &mut SymEigen, vectors: bool) -> Result<(), NotConverged> {
    run::<true>(s, vectors)
}

/// Householder reduction to tridiagonal form, and Q when vectors are wanted.
#[inline(always)]
fn reduce<const F: bool>(s: &mut SymEigen, vectors: bool) {
    let n = s.n;
    tridiagonalize::<F>(n, s.ld, &mut s.a, &mut s.d, &mut s.e, &mut s.tau, &mut s.vv, &mut s.ww, &mut s.vn, &mut s.y);
    if vectors {
        form_q::<F>(n, s.ld, &s.a, &s.tau, &mut s.z);
    }
}

#[inline(always)]
fn run<const F: bool>(s: &mut SymEigen, vectors: bool) -> Result<(), NotConverged> {
    reduce::<F>(s, vectors);
    if vectors {
        steqr::<F, true>(s.n, &mut s.d, &mut s.e, &mut s.z)
    } else {
        steqr::<F, false>(s.n, &mut s.d, &mut s.e, &mut [])
    }
}

fn dispatch_pair(a: &mut SymEigen, b: &mut SymEigen, vectors: bool) -> [Result<(), NotConverged>; 2] {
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
unsafe fn run_pair_avx512(a: &mut SymEigen, b: &mut SymEigen, vectors: bool) -> [Result<(), NotConverged>; 2] {
    run_pair::<true>(a, b, vectors)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_pair_avx2(a: &mut SymEigen, b: &mut SymEigen, vectors: bool) -> [Result<(), NotConverged>; 2] {
    run_pair::<true>(a, b, vectors)
}

#[inline(always)]
fn run_pair<const F: bool>(a: &mut SymEigen, b: &mut SymEigen, vectors: bool) -> [Result<(), NotConverged>; 2] {
    reduce::<F>(a, vectors);
    reduce::<F>(b, vectors);
    if vectors {
        steqr_pair::<F, true>((a.n, &mut a.d, &mut a.e, &mut a.z), (b.n, &mut b.d, &mut b.e, &mut b.z))
    } else {
        steqr_pair::<F, false>((a.n, &mut a.d, &mut a.e, &mut []), (b.n, &mut b.d, &mut b.e, &mut []))
    }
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
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]))
}

/// sum x_i y_i with 8 independent accumulators (vectorizes without fast-math).
#[inline(always)]
fn dot<const F: bool>(x: &[f64], y: &[f64]) -> f64 {
    let len = x.len();
    let y = &y[..len];
    let body = len - len % 8;
    let mut acc = [0.0f64; 8];
    for (a, b) in x[..body].chunks_exact(8).zip(y[..body].chunks_exact(8)) {
        let a: &[f64; 8] = a.try_into().unwrap();
        let b: &[f64; 8] = b.try_into().unwrap();
        for l in 0..8 {
            acc[l] = fma::<F>(a[l], b[l], acc[l]);
        }
    }
    let mut tail = 0.0;
    for (a, b) in x[body..].iter().zip(&y[body..]) {
        tail = fma::<F>(*a, *b, tail);
    }
    hsum(acc) + tail
}

/// One column of the fused pass: col -= v wj + w vj (rank-2 update), then
/// y += col vpj and returns col . vp (the symmetric product with the next v).
/// The length is a multiple of 8 (zero padding rows beyond n).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn update_symv<const F: bool>(col: &mut [f64], v: &[f64], w: &[f64], vp: &[f64], y: &mut [f64], vj: f64, wj: f64, vpj: f64) -> f64 {
    let len = col.len();
    debug_assert_eq!(len % 8, 0);
    let (v, w, vp, y) = (&v[..len], &w[..len], &vp[..len], &mut y[..len]);
    let (nwj, nvj) = (-wj, -vj);
    let mut acc = [0.0f64; 8];
    for ((((c, yy), a), b), p) in col
        .chunks_exact_mut(8)
        .zip(y.chunks_exact_mut(8))
        .zip(v.chunks_exact(8))
        .zip(w.chunks_exact(8))
        .zip(vp.chunks_exact(8))
    {
        let c: &mut [f64; 8] = c.try_into().unwrap();
        let yy: &mut [f64; 8] = yy.try_into().unwrap();
        let a: &[f64; 8] = a.try_into().unwrap();
        let b: &[f64; 8] = b.try_into().unwrap();
        let p: &[f64; 8] = p.try_into().unwrap();
        for l in 0..8 {
            let x = fma::<F>(b[l], nvj, fma::<F>(a[l], nwj, c[l]));
            c[l] = x;
            yy[l] = fma::<F>(x, vpj, yy[l]);
            acc[l] = fma::<F>(x, p[l], acc[l]);
        }
    }
    hsum(acc)
}

/// [`update_symv`] for two neighbouring columns a, b over the same rows (a multiple of 8):
/// `ja`, `jb` = (v_j, w_j, v'_j) of each column; returns (col_a . v', col_b . v').
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn update_symv2<const F: bool>(ca: &mut [f64], cb: &mut [f64], v: &[f64], w: &[f64], vp: &[f64], y: &mut [f64], ja: [f64; 3], jb: [f64; 3]) -> (f64, f64) {
    let len = ca.len();
    debug_assert_eq!(len % 8, 0);
    let (cb, v, w, vp, y) = (&mut cb[..len], &v[..len], &w[..len], &vp[..len], &mut y[..len]);
    let (nva, nwa, pa) = (-ja[0], -ja[1], ja[2]);
    let (nvb, nwb, pb) = (-jb[0], -jb[1], jb[2]);
    let mut acc_a = [0.0f64; 8];
    let mut acc_b = [0.0f64; 8];
    for (((((c1, c2), yy), a), b), p) in ca
        .chunks_exact_mut(8)
        .zip(cb.chunks_exact_mut(8))
        .zip(y.chunks_exact_mut(8))
        .zip(v.chunks_exact(8))
        .zip(w.chunks_exact(8))
        .zip(vp.chunks_exact(8))
    {
        let c1: &mut [f64; 8] = c1.try_into().unwrap();
        let c2: &mut [f64; 8] = c2.try_into().unwrap();
        let yy: &mut [f64; 8] = yy.try_into().unwrap();
        let a: &[f64; 8] = a.try_into().unwrap();
        let b: &[f64; 8] = b.try_into().unwrap();
        let p: &[f64; 8] = p.try_into().unwrap();
        for l in 0..8 {
            let x1 = fma::<F>(b[l], nva, fma::<F>(a[l], nwa, c1[l]));
            let x2 = fma::<F>(b[l], nvb, fma::<F>(a[l], nwb, c2[l]));
            c1[l] = x1;
            c2[l] = x2;
            yy[l] = fma::<F>(x2, pb, fma::<F>(x1, pa, yy[l]));
            acc_a[l] = fma::<F>(x1, p[l], acc_a[l]);
            acc_b[l] = fma::<F>(x2, p[l], acc_b[l]);
        }
    }
    (hsum(acc_a), hsum(acc_b))
}

/// y += h x (same length).
#[inline(always)]
fn axpy<const F: bool>(h: f64, x: &[f64], y: &mut [f64]) {
    for (yy, xx) in y.iter_mut().zip(x) {
        *yy = fma::<F>(h, *xx, *yy);
    }
}

/// Householder reflector of x (LAPACK dlarfg): on return x[0] = beta, x[1..] = v[1..]
/// (v[0] = 1 implied); returns tau. tau = 0 when x[1..] is zero.
#[inline(always)]
fn reflector<const F: bool>(x: &mut [f64]) -> f64 {
    let alpha = x[0];
    let rest = &mut x[1..];
    let ss = dot::<F>(rest, rest);
    if ss == 0.0 {
        return 0.0;
    }
    let beta = -(alpha * alpha + ss).sqrt().copysign(alpha);
    let tau = (beta - alpha) / beta;
    let scale = 1.0 / (alpha - beta);
    for r in rest.iter_mut() {
        *r *= scale;
    }
    x[0] = beta;
    tau
}

/// A = Q T Q^T (lower triangle of `a`, column-major with leading dimension ld):
/// diagonal d, subdiagonal e[..n-1], reflector k in a[k+2.., k] with tau[k] (v[k+1] = 1).
/// Rows n..ld of `a` and entries n..ld of the vectors are zero and stay zero.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn tridiagonalize<const F: bool>(n: usize, ld: usize, a: &mut [f64], d: &mut [f64], e: &mut [f64], tau: &mut [f64], vv: &mut [f64], ww: &mut [f64], vn: &mut [f64], y: &mut [f64]) {
    vv.fill(0.0);
    ww.fill(0.0);
    vn.fill(0.0);
    e.fill(0.0);
    tau.fill(0.0);
    for s in 0..n {
        // column s: pending update of step s-1 (zero for s = 0) on rows s..n
        {
            let col = &mut a[s * ld + s..s * ld + n];
            let (vs, ws) = (vv[s], ww[s]);
            let (v, w) = (&vv[s..n], &ww[s..n]);
            for i in 0..col.len() {
                col[i] = fma::<F>(w[i], -vs, fma::<F>(v[i], -ws, col[i]));
            }
            d[s] = col[0];
        }
        if s + 1 == n {
            break;
        }
        let t = reflector::<F>(&mut a[s * ld + s + 1..s * ld + n]);
        tau[s] = t;
        e[s] = a[s * ld + s + 1];
        vn[s + 1] = 1.0;
        vn[s + 2..n].copy_from_slice(&a[s * ld + s + 2..s * ld + n]);
        y[s + 1..ld].fill(0.0);
        // one pass over the trailing triangle: update of step s-1, product with v of step s
        // columns in pairs (the shared loads of v, w, v', y are reused), the odd one alone
        let mut j = s + 1;
        while j + 1 < n {
            let len = (n - j - 2).div_ceil(8) * 8;
            let (left, right) = a.split_at_mut((j + 1) * ld);
            let ca = &mut left[j * ld + j..j * ld + j + 2 + len];
            let cb = &mut right[j + 1..j + 2 + len];
            let (va, wa, pa) = (vv[j], ww[j], vn[j]);
            let (vb, wb, pb) = (vv[j + 1], ww[j + 1], vn[j + 1]);
            let x0 = fma::<F>(wa, -va, fma::<F>(va, -wa, ca[0]));
            let x1 = fma::<F>(ww[j + 1], -va, fma::<F>(vb, -wa, ca[1]));
            let x2 = fma::<F>(wb, -vb, fma::<F>(vb, -wb, cb[0]));
            ca[0] = x0;
            ca[1] = x1;
            cb[0] = x2;
            let rows = j + 2..j + 2 + len;
            let (ra, rb) = update_symv2::<F>(&mut ca[2..], &mut cb[1..], &vv[rows.clone()], &ww[rows.clone()], &vn[rows.clone()], &mut y[rows], [va, wa, pa], [vb, wb, pb]);
            y[j] = fma::<F>(x1, pb, fma::<F>(x0, pa, y[j])) + ra;
            y[j + 1] = fma::<F>(x1, pa, y[j + 1]);
            y[j + 1] = fma::<F>(x2, pb, y[j + 1]) + rb;
            j += 2;
        }
        if j < n {
            let len = (n - j - 1).div_ceil(8) * 8;
            let col = &mut a[j * ld + j..j * ld + j + 1 + len];
            let (vj, wj, vpj) = (vv[j], ww[j], vn[j]);
            let x = fma::<F>(wj, -vj, fma::<F>(vj, -wj, col[0]));
            col[0] = x;
            let r = (j + 1..j + 1 + len, vpj);
            let r = update_symv::<F>(&mut col[1..], &vv[r.0.clone()], &ww[r.0.clone()], &vn[r.0.clone()], &mut y[r.0], vj, wj, r.1);
            y[j] = fma::<F>(x, vpj, y[j]) + r;
        }
        // w = tau y - (tau^2 / 2) (y . v) v
        let range = s + 1..n;
        if t == 0.0 {
            vv[range.clone()].fill(0.0);
            ww[range].fill(0.0);
        } else {
            let yv = dot::<F>(&y[range.clone()], &vn[range.clone()]);
            let alpha = -0.5 * t * t * yv;
            for i in range {
                ww[i] = fma::<F>(alpha, vn[i], t * y[i]);
                vv[i] = vn[i];
            }
        }
    }
}

/// Q = H_0 H_1 ... H_{n-3} into z (n*n column-major).
#[inline(always)]
fn form_q<const F: bool>(n: usize, ld: usize, a: &[f64], tau: &[f64], z: &mut [f64]) {
    z.fill(0.0);
    for i in 0..n {
        z[i * n + i] = 1.0;
    }
    if n < 3 {
        return;
    }
    for s in (0..n - 2).rev() {
        let t = tau[s];
        if t == 0.0 {
            continue;
        }
        // v = [1, a[s+2.., s]] on rows s+1..n; columns s+2..n of the block
        let v = &a[s * ld + s + 2..s * ld + n];
        for j in s + 2..n {
            let col = &mut z[j * n + s + 1..(j + 1) * n];
            let (head, rest) = col.split_first_mut().unwrap();
            let h = -t * (*head + dot::<F>(v, rest));
            *head += h;
            axpy::<F>(h, v, rest);
        }
        // column s+1 of the block was e_0: becomes e_0 - tau v
        let col = &mut z[(s + 1) * n + s + 1..(s + 2) * n];
        col[0] = 1.0 - t;
        for (r, &vi) in col[1..].iter_mut().zip(v) {
            *r = -t * vi;
        }
    }
}

/// Eigenvalues of [[a, b], [b, c]], |rt1| >= |rt2| (LAPACK dlae2), and its square-root term rt.
fn lae2_rt(a: f64, b: f64, c: f64) -> (f64, f64, f64) {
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
fn pythag1(x: f64) -> f64 {
    let ax = x.abs();
    if ax > 1e150 {
        ax
    } else {
        (ax * ax + 1.0).sqrt()
    }
}

/// Columns i, i+1 of z (n rows): z_i' = c z_i + s z_{i+1}, z_{i+1}' = c z_{i+1} - s z_i.
#[inline(always)]
fn rotate<const F: bool>(z: &mut [f64], n: usize, i: usize, c: f64, s: f64) {
    let (left, right) = z[i * n..(i + 2) * n].split_at_mut(n);
    let ns = -s;
    for (x, y) in left.iter_mut().zip(right.iter_mut()) {
        let (a, b) = (*x, *y);
        *x = fma::<F>(c, a, s * b);
        *y = fma::<F>(c, b, ns * a);
    }
}

/// `first` on columns (i, i+1) of z, then `second` on (i+1, i+2), in one pass over
/// the rows: three loads and stores per row instead of four, and no store-to-load
/// wait between the two. Each entry sees the same operations in the same order as
/// two calls of [`rotate`], so the result is bit-identical.
#[inline(always)]
fn rotate_pair<const F: bool>(z: &mut [f64], n: usize, i: usize, first: (f64, f64), second: (f64, f64)) {
    let ((c1, s1), (c2, s2)) = (first, second);
    three_columns(z, n, i, |x: &mut f64, y: &mut f64, w: &mut f64| {
        let (p, q, r) = (*x, *y, *w);
        *x = fma::<F>(c1, p, s1 * q);
        let q1 = fma::<F>(c1, q, -s1 * p);
        *y = fma::<F>(c2, q1, s2 * r);
        *w = fma::<F>(c2, r, -s2 * q1);
    });
}

/// `first` on columns (i+1, i+2), then `second` on (i, i+1), in one pass (bit-identical
/// to two calls of [`rotate`]).
#[inline(always)]
fn rotate_pair_down<const F: bool>(z: &mut [f64], n: usize, i: usize, first: (f64, f64), second: (f64, f64)) {
    let ((c1, s1), (c2, s2)) = (first, second);
    three_columns(z, n, i, |x: &mut f64, y: &mut f64, w: &mut f64| {
        let (p, q, r) = (*x, *y, *w);
        let q1 = fma::<F>(c1, q, s1 * r);
        *w = fma::<F>(c1, r, -s1 * q);
        *x = fma::<F>(c2, p, s2 * q1);
        *y = fma::<F>(c2, q1, -s2 * p);
    });
}

/// Runs `f` on the rows of columns i, i+1, i+2 of z (n rows), 8 rows at a time on
/// local copies (so that it vectorizes whatever the surrounding code), then the tail.
#[inline(always)]
fn three_columns(z: &mut [f64], n: usize, i: usize, f: impl Fn(&mut f64, &mut f64, &mut f64)) {
    let (a, rest) = z[i * n..(i + 3) * n].split_at_mut(n);
    let (b, c) = rest.split_at_mut(n);
    let body = n - n % 8;
    for ((xa, xb), xc) in a[..body].chunks_exact_mut(8).zip(b[..body].chunks_exact_mut(8)).zip(c[..body].chunks_exact_mut(8)) {
        let (xa, xb, xc): (&mut [f64; 8], &mut [f64; 8], &mut [f64; 8]) = (xa.try_into().unwrap(), xb.try_into().unwrap(), xc.try_into().unwrap());
        // on local copies: no aliasing between the columns for the vectorizer to fear
        let (mut u, mut v, mut w) = (*xa, *xb, *xc);
        for l in 0..8 {
            f(&mut u[l], &mut v[l], &mut w[l]);
        }
        (*xa, *xb, *xc) = (u, v, w);
    }
    for ((x, y), w) in a[body..].iter_mut().zip(b[body..].iter_mut()).zip(c[body..].iter_mut()) {
        f(x, y, w);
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
    fn ql<const F: bool, const V: bool>(&mut self, d: &mut [f64], e: &mut [f64], z: &mut [f64], n: usize, i: usize, m: usize) {
        let (c, s) = self.ql_step(d, e, i, m);
        // dlasr('R', 'V', 'B') with (c, -s) on columns i, i+1
        if V {
            rotate::<F>(z, n, i, c, -s);
        }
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
    fn qr<const F: bool, const V: bool>(&mut self, d: &mut [f64], e: &mut [f64], z: &mut [f64], n: usize, i: usize, m: usize) {
        let (c, s) = self.qr_step(d, e, i, m);
        // dlasr('R', 'V', 'F') with (c, s) on columns i, i+1
        if V {
            rotate::<F>(z, n, i, c, s);
        }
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

/// Where a [`Steqr`] iteration stands.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Phase {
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
    fn advance<const F: bool, const V: bool>(&mut self, d: &mut [f64], e: &mut [f64], z: &mut [f64]) -> Result<Option<Sweep>, NotConverged> {
        let n = self.n;
        let eps2 = EPS * EPS;
        loop {
            match self.phase {
                Phase::Done => return Ok(None),
                Phase::NewBlock => {
                    let l1 = self.l1;
                    if l1 >= n {
                        self.phase = Phase::Done;
                        return Ok(None);
                    }
                    if l1 > 0 {
                        e[l1 - 1] = 0.0;
                    }
                    let mut m = n - 1;
                    for mm in l1..n - 1 {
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
                    let (mut l, lsv) = (l1, l1);
                    let (mut lend, lendsv) = (m, m);
                    self.l1 = m + 1;
                    if lend == l || d[l..=lend].iter().chain(&e[l..lend]).all(|&x| x == 0.0) {
                        continue;
                    }
                    if d[lend].abs() < d[l].abs() {
                        lend = lsv;
                        l = lendsv;
                    }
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
                            if V {
                                rotate::<F>(z, n, l, c, s);
                            }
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
                            if V {
                                rotate::<F>(z, n, l - 1, c, s);
                            }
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
    fn start<const F: bool, const V: bool>(sw: Sweep, d: &mut [f64], e: &mut [f64], z: &mut [f64], n: usize) -> Run {
        let (l, m) = (sw.l, sw.m);
        let mut b1 = Bulge::new(d[m] - sw.sigma);
        if sw.ql {
            b1.ql::<F, V>(d, e, z, n, m - 1, m);
            Run { sw, b1, b2: Bulge::new(d[m] - sw.sigma), i: m - 1, left: m - 1 - l }
        } else {
            b1.qr::<F, V>(d, e, z, n, m, m);
            Run { sw, b1, b2: Bulge::new(d[m] - sw.sigma), i: m + 1, left: l - m - 1 }
        }
    }

    /// One middle step: b1 at row i, b2 one row behind, both rotations in one pass over z.
    #[inline(always)]
    fn step<const F: bool, const V: bool>(&mut self, d: &mut [f64], e: &mut [f64], z: &mut [f64], n: usize) {
        let m = self.sw.m;
        if self.sw.ql {
            let i = self.i - 1;
            self.i = i;
            let (c1, s1) = self.b1.ql_step(d, e, i, m);
            let (c2, s2) = self.b2.ql_step(d, e, i + 1, m);
            if V {
                rotate_pair::<F>(z, n, i, (c1, -s1), (c2, -s2));
            }
        } else {
            let i = self.i;
            self.i = i + 1;
            let (c1, s1) = self.b1.qr_step(d, e, i, m);
            let (c2, s2) = self.b2.qr_step(d, e, i - 1, m);
            if V {
                rotate_pair_down::<F>(z, n, i - 1, (c1, s1), (c2, s2));
            }
        }
        self.left -= 1;
    }

    #[inline(always)]
    fn finish<const F: bool, const V: bool>(mut self, d: &mut [f64], e: &mut [f64], z: &mut [f64], n: usize) {
        let (l, m) = (self.sw.l, self.sw.m);
        if self.sw.ql {
            d[l] -= self.b1.p;
            e[l] = self.b1.g;
            self.b2.ql::<F, V>(d, e, z, n, l, m);
            d[l] -= self.b2.p;
            e[l] = self.b2.g;
        } else {
            d[l] -= self.b1.p;
            e[l - 1] = self.b1.g;
            self.b2.qr::<F, V>(d, e, z, n, l - 1, m);
            d[l] -= self.b2.p;
            e[l - 1] = self.b2.g;
        }
    }
}

/// Eigenvalues and vectors of the tridiagonal (d, e), rotations applied to z (LAPACK dsteqr, compz = 'V').
#[inline(always)]
fn steqr<const F: bool, const V: bool>(n: usize, d: &mut [f64], e: &mut [f64], z: &mut [f64]) -> Result<(), NotConverged> {
    let mut s = Steqr::new(n);
    while let Some(sw) = s.advance::<F, V>(d, e, z)? {
        let mut r = Run::start::<F, V>(sw, d, e, z, n);
        while r.left > 0 {
            r.step::<F, V>(d, e, z, n);
        }
        r.finish::<F, V>(d, e, z, n);
    }
    Ok(())
}

/// One tridiagonal problem of a pair: n, d, e, z.
type Tri<'a> = (usize, &'a mut [f64], &'a mut [f64], &'a mut [f64]);

/// [`steqr`] of two independent problems with their sweeps interleaved step by step
/// (four rotation chains in flight instead of two); bit-identical to two solo runs.
#[inline(always)]
fn steqr_pair<const F: bool, const V: bool>(a: Tri, b: Tri) -> [Result<(), NotConverged>; 2] {
    let (na, da, ea, za) = a;
    let (nb, db, eb, zb) = b;
    let (mut sa, mut sb) = (Steqr::new(na), Steqr::new(nb));
    let mut res = [Ok(()), Ok(())];
    loop {
        let next = |s: &mut Steqr, r: &mut Result<(), NotConverged>, d: &mut [f64], e: &mut [f64], z: &mut [f64]| {
            if r.is_err() {
                return None;
            }
            s.advance::<F, V>(d, e, z).unwrap_or_else(|x| {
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
                let mut pa = Run::start::<F, V>(x, da, ea, za, na);
                let mut pb = Run::start::<F, V>(y, db, eb, zb, nb);
                while pa.left > 0 && pb.left > 0 {
                    pa.step::<F, V>(da, ea, za, na);
                    pb.step::<F, V>(db, eb, zb, nb);
                }
                while pa.left > 0 {
                    pa.step::<F, V>(da, ea, za, na);
                }
                while pb.left > 0 {
                    pb.step::<F, V>(db, eb, zb, nb);
                }
                pa.finish::<F, V>(da, ea, za, na);
                pb.finish::<F, V>(db, eb, zb, nb);
            }
            (Some(x), None) => {
                let mut pa = Run::start::<F, V>(x, da, ea, za, na);
                while pa.left > 0 {
                    pa.step::<F, V>(da, ea, za, na);
                }
                pa.finish::<F, V>(da, ea, za, na);
            }
            (None, Some(y)) => {
                let mut pb = Run::start::<F, V>(y, db, eb, zb, nb);
                while pb.left > 0 {
                    pb.step::<F, V>(db, eb, zb, nb);
                }
                pb.finish::<F, V>(db, eb, zb, nb);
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
