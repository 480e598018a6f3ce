//! Generalized symmetric eigenproblem `K q = lambda M q` with a diagonal,
//! positive mass matrix `M`: LAPACK `dsygv`'s contract (itype = 1, B = M; ascending
//! eigenvalues, M-orthonormal eigenvectors), plus the conventions below.
//!
//! Because `M` is diagonal the problem reduces exactly (no Cholesky needed) to the
//! standard symmetric problem `A u = lambda u` with `A = M^-1/2 K M^-1/2`, solved
//! by the small dense solver of [`crate::linalg::symmetric`] (Householder tridiagonalization,
//! then implicit QL/QR with Wilkinson shifts: LAPACK dsteqr with vectors, the
//! root-free dsterf for eigenvalues only) for n <= [`FAST_MAX_N`]; faer's
//! self-adjoint EVD handles larger n, entries outside the unscaled safe range and
//! the (never observed) non-convergence of QL/QR. The modes are `q = M^-1/2 u`,
//! so `Q^T M Q = I`.
//!
//! All matrices are flat column-major `n*n` slices. One [`EigenWorkspace`] per
//! thread: it owns every buffer the solve needs, so repeated solves of the same
//! size do not allocate (faer's scratch, for n <= FAST_MAX_N only needed by the
//! fallback, is allocated on the first fallback). faer runs sequentially
//! (`Par::Seq`); parallelism is across samples in the batch engine.
//!
//! Conventions of the output:
//! * eigenvalues are ascending (rad^2/s^2);
//! * `|lambda| <= ZERO_TOL * max|lambda|` is set to exactly `0.0` (rigid-body
//!   modes), `lambda < -ZERO_TOL * max|lambda|` is [`SolveError::NotStable`];
//! * sign rule: in each eigenvector `q` (the M-orthonormal, physical one) the
//!   first entry whose magnitude is within a relative `1e-8` of the largest
//!   magnitude is made positive. The tolerance makes the choice independent of
//!   rounding when several entries are equal in magnitude (common by symmetry).
//!   Within a repeated eigenvalue the basis itself is not unique; no rule can fix
//!   that.

use faer::diag::DiagMut;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::{MatMut, MatRef, Par};

use crate::error::SolveError;
use crate::linalg::symmetric::SymEigen;

/// Largest n solved by [`SymEigen`]; faer above (blocked, divide and conquer).
pub const FAST_MAX_N: usize = 192;

/// Relative zero threshold for eigenvalues, relative to the largest |eigenvalue|.
pub const ZERO_TOL: f64 = 1e-11;

/// Relative asymmetry of `k` accepted by [`solve_scaled`] (relative to max|k_ij|):
/// loose enough for assembly round-off, tight enough to catch a wrong matrix.
pub const SYM_TOL: f64 = 1e-10;

/// Relative tolerance of the "largest entry" in the sign rule (see module docs).
pub(crate) const SIGN_TOL: f64 = 1e-8;

/// Preallocated buffers for solves of one size `n`.
pub struct EigenWorkspace {
    n: usize,
    vectors: bool,
    /// The scaled matrix A = M^-1/2 K M^-1/2, column-major n*n (faer reads the lower triangle).
    a: Vec<f64>,
    /// M^-1/2 of the last `solve_scaled`, n.
    m_inv_sqrt: Vec<f64>,
    /// faer's scratch, sized by `self_adjoint_evd_scratch`: built at once above
    /// FAST_MAX_N, on the first fallback below (so small workspaces are cheap to make).
    buf: Option<MemBuffer>,
    /// the small-n solver (None above FAST_MAX_N)
    fast: Option<SymEigen>,
    /// the gear conventions of the module docs (zero threshold, stability check); off
    /// for [`EigenWorkspace::plain`], LAPACK's contract for any symmetric matrix
    gear: bool,
}

impl EigenWorkspace {
    /// Workspace for `n x n` problems; `vectors = false` sizes it for eigenvalues only
    /// (smaller scratch, and then `vecs` must be `None`).
    pub fn new(n: usize, vectors: bool) -> Self {
        Self::build(n, vectors, (n <= FAST_MAX_N).then(|| SymEigen::new(n, vectors)), true)
    }

    /// A workspace for any real symmetric problem with LAPACK's contract (`dsyev`,
    /// `dsygv` with a diagonal B): every computed eigenvalue as it is, negative ones
    /// included, no zero threshold and no stability check; the ordering, the scaling
    /// and the sign rule of the module docs are kept.
    pub fn plain(n: usize, vectors: bool) -> Self {
        // any symmetric matrix: with vectors, divide and conquer from `DC_MIN_N` (faster
        // than the QL/QR on general spectra; the gear workspace keeps the QL/QR, faster on
        // the scaled gear matrices of mistuned samples)
        let fast = (n <= FAST_MAX_N).then(|| if vectors { SymEigen::with_divide_and_conquer(n) } else { SymEigen::new(n, false) });
        Self::build(n, vectors, fast, false)
    }

    /// The workspace around a small-n solver (`fast`, None above FAST_MAX_N: then faer's
    /// scratch is built at once), with or without the gear conventions.
    fn build(n: usize, vectors: bool, fast: Option<SymEigen>, gear: bool) -> Self {
        EigenWorkspace {
            n,
            vectors,
            a: vec![0.0; n * n],
            m_inv_sqrt: vec![0.0; n],
            buf: fast.is_none().then(|| faer_scratch(n, vectors)),
            fast,
            gear,
        }
    }

    pub fn n(&self) -> usize {
        self.n
    }

    /// Whether this workspace can compute eigenvectors.
    pub fn vectors(&self) -> bool {
        self.vectors
    }

    /// The scaled matrix A (n*n column-major), for assembling straight into it
    /// before [`solve_in_place`]. At least the lower triangle must be filled.
    pub fn scaled_mut(&mut self) -> &mut [f64] {
        &mut self.a
    }
}

fn faer_scratch(n: usize, vectors: bool) -> MemBuffer {
    let compute = if vectors {
        ComputeEigenvectors::Yes
    } else {
        ComputeEigenvectors::No
    };
    MemBuffer::new(evd::self_adjoint_evd_scratch::<f64>(n, compute, Par::Seq, Default::default()))
}

fn check_len(what: &str, got: usize, want: usize) -> Result<(), SolveError> {
    if got == want {
        Ok(())
    } else {
        Err(SolveError::InvalidInput(format!(
            "{what}: expected length {want}, got {got}"
        )))
    }
}

/// The zero threshold `ZERO_TOL * max|lambda|` of ascending eigenvalues `vals`, or
/// NotStable for the first (the most negative) clearly below zero.
pub(crate) fn stability_tol(vals: &[f64]) -> Result<f64, SolveError> {
    let tol = ZERO_TOL * vals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    match vals.iter().position(|&l| l < -tol) {
        Some(index) => Err(SolveError::NotStable {
            index,
            eigenvalue: vals[index],
        }),
        None => Ok(tol),
    }
}

pub(crate) fn check_finite(what: &str, x: &[f64]) -> Result<(), SolveError> {
    if x.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(SolveError::NonFinite {
            what: what.to_string(),
        })
    }
}

/// Check the sizes shared by both entry points.
fn check_outputs(
    ws: &EigenWorkspace,
    vals: &[f64],
    vecs: &Option<&mut [f64]>,
) -> Result<(), SolveError> {
    let n = ws.n;
    check_len("vals", vals.len(), n)?;
    if let Some(v) = vecs {
        if !ws.vectors {
            return Err(SolveError::InvalidInput(
                "eigenvectors requested from a workspace created with vectors = false".into(),
            ));
        }
        check_len("vecs", v.len(), n * n)?;
    }
    Ok(())
}

/// Solve `K q = lambda M q`. `k`: n*n column-major symmetric; `m`: the n diagonal
/// masses (> 0). Writes ascending eigenvalues to `vals` and, if `vecs` is given,
/// the M-orthonormal eigenvectors (column j is mode j) to `vecs`.
pub fn solve_scaled(
    k: &[f64],
    m: &[f64],
    ws: &mut EigenWorkspace,
    vals: &mut [f64],
    vecs: Option<&mut [f64]>,
) -> Result<(), SolveError> {
    let n = ws.n;
    check_len("k", k.len(), n * n)?;
    check_len("m", m.len(), n)?;
    check_outputs(ws, vals, &vecs)?;
    let (kmax, finite) = amax_finite(k);
    if !finite {
        check_finite("k", k)?;
    }
    check_finite("m", m)?;
    if let Some(i) = m.iter().position(|&v| v <= 0.0) {
        return Err(SolveError::InvalidInput(format!(
            "m[{i}] must be > 0, got {}",
            m[i]
        )));
    }
    for (s, &mi) in ws.m_inv_sqrt.iter_mut().zip(m) {
        *s = 1.0 / mi.sqrt();
    }
    // the solvers only read the lower triangle (so only it is scaled): an asymmetric K
    // would be silently wrong, so the check runs in the same pass
    let tol = SYM_TOL * kmax;
    let s = &ws.m_inv_sqrt;
    let mut bad = false;
    for j in 0..n {
        // column j below the diagonal against row j right of it: one contiguous and
        // one strided iterator (no bounds checks), and the scaling in its own loop,
        // which vectorizes
        let (col, sj) = (&k[j * n..(j + 1) * n], s[j]);
        let row = k[j + j * n..].iter().step_by(n);
        bad |= col[j..].iter().zip(row).any(|(lo, up)| (lo - up).abs() > tol);
        for ((o, &x), &si) in ws.a[j * n + j..(j + 1) * n].iter_mut().zip(&col[j..]).zip(&s[j..]) {
            *o = x * si * sj;
        }
    }
    if bad {
        for j in 0..n {
            for i in j + 1..n {
                let (lo, up) = (k[i + j * n], k[j + i * n]);
                if (lo - up).abs() > tol {
                    return Err(SolveError::InvalidInput(format!(
                        "k is not symmetric: k[{i},{j}] = {lo:e} but k[{j},{i}] = {up:e}"
                    )));
                }
            }
        }
    }
    solve_core(ws, None, vals, vecs)
}

/// Same as [`solve_scaled`], but the caller has already written
/// `A = M^-1/2 K M^-1/2` into `ws.scaled_mut()` (lower triangle at least) and
/// passes `m_inv_sqrt = M^-1/2` (n entries, > 0) to scale the vectors back.
pub fn solve_in_place(
    m_inv_sqrt: &[f64],
    ws: &mut EigenWorkspace,
    vals: &mut [f64],
    vecs: Option<&mut [f64]>,
) -> Result<(), SolveError> {
    check_in_place(m_inv_sqrt, ws, vals, &vecs)?;
    solve_core(ws, Some(m_inv_sqrt), vals, vecs)
}

/// One prepared problem of [`solve_in_place_pair`]: M^-1/2, workspace, eigenvalues
/// and (optionally) eigenvectors, as the arguments of [`solve_in_place`].
pub type Prepared<'a> = (&'a [f64], &'a mut EigenWorkspace, &'a mut [f64], Option<&'a mut [f64]>);

/// Two prepared problems (each as [`solve_in_place`]; both with or both without
/// vectors), their QL/QR iterations interleaved ([`SymEigen::solve_pair`]); results
/// are bit-identical to two `solve_in_place` calls. The batch engine's path.
pub fn solve_in_place_pair(first: Prepared, second: Prepared) -> [Result<(), SolveError>; 2] {
    let ((sa, wa, va, mut qa), (sb, wb, vb, mut qb)) = (first, second);
    let ready = |s: &[f64], w: &mut EigenWorkspace, v: &mut [f64], q: &Option<&mut [f64]>| -> Result<bool, SolveError> {
        check_in_place(s, w, v, q)?;
        // the range is checked by the fast solver itself (an Err below: solved alone)
        Ok(w.n > 0 && w.fast.is_some())
    };
    let same = qa.is_some() == qb.is_some();
    match (ready(sa, wa, va, &qa), ready(sb, wb, vb, &qb)) {
        (Ok(true), Ok(true)) if same => {}
        // a check failed, a problem needs faer, or only one wants vectors: no interleaving
        _ => return [solve_in_place(sa, wa, va, qa), solve_in_place(sb, wb, vb, qb)],
    }
    let (fa, fb) = (wa.fast.as_mut().expect("ready"), wb.fast.as_mut().expect("ready"));
    let [ra, rb] = fa.solve_pair(&wa.a, va, qa.as_deref_mut(), fb, &wb.a, vb, qb.as_deref_mut());
    let done = |r: Result<(), _>, s: &[f64], w: &mut EigenWorkspace, v: &mut [f64], q: Option<&mut [f64]>| if r.is_ok() { finish(w, Some(s), v, q) } else { solve_in_place(s, w, v, q) };
    [done(ra, sa, wa, va, qa), done(rb, sb, wb, vb, qb)]
}

/// After an eigenvalues-only [`solve_in_place`] or [`solve_in_place_pair`] of `ws` that
/// succeeded: the M-orthonormal modes of its `k` lowest eigenvalues into `vecs` (n*k
/// column-major, the sign rule of the module docs), by inverse iteration and the
/// back-transformation of k columns only ([`SymEigen::lowest`]). `m_inv_sqrt`: the
/// M^-1/2 of that solve. An error when that solve did not run the small-n solver or a
/// vector did not converge: then solve again with vectors.
pub fn lowest_in_place(m_inv_sqrt: &[f64], ws: &mut EigenWorkspace, k: usize, vecs: &mut [f64]) -> Result<(), SolveError> {
    let n = ws.n;
    check_len("m_inv_sqrt", m_inv_sqrt.len(), n)?;
    if k > n {
        return Err(SolveError::InvalidInput(format!("modes: must be at most {n}, got {k}")));
    }
    check_len("vecs", vecs.len(), n * k)?;
    if k == 0 {
        return Ok(());
    }
    let Some(fast) = ws.fast.as_mut() else {
        return Err(SolveError::Eigen("no tridiagonal kept for the lowest modes".into()));
    };
    fast.lowest(k, vecs).map_err(|_| SolveError::Eigen("inverse iteration did not converge".into()))?;
    if scale_columns(vecs, m_inv_sqrt, n) {
        Ok(())
    } else {
        Err(SolveError::NonFinite { what: "the computed eigenvectors".to_string() })
    }
}

/// The input checks of [`solve_in_place`].
fn check_in_place(m_inv_sqrt: &[f64], ws: &EigenWorkspace, vals: &[f64], vecs: &Option<&mut [f64]>) -> Result<(), SolveError> {
    check_len("m_inv_sqrt", m_inv_sqrt.len(), ws.n)?;
    check_outputs(ws, vals, vecs)?;
    check_finite("m_inv_sqrt", m_inv_sqrt)?;
    if let Some(i) = m_inv_sqrt.iter().position(|&v| v <= 0.0) {
        return Err(SolveError::InvalidInput(format!(
            "m_inv_sqrt[{i}] must be > 0, got {}",
            m_inv_sqrt[i]
        )));
    }
    Ok(())
}

/// An error if the lower triangle of the scaled matrix `a` (n*n; what faer reads) is not
/// finite. The fast solver checks its own range and finiteness; this runs only when it
/// declined or is not used (n > FAST_MAX_N).
fn check_lower_finite(a: &[f64], n: usize) -> Result<(), SolveError> {
    if (0..n).all(|j| a[j * n + j..(j + 1) * n].iter().all(|v| v.is_finite())) {
        Ok(())
    } else {
        Err(SolveError::NonFinite {
            what: "the scaled stiffness matrix".into(),
        })
    }
}

/// (max |entry|, all finite) of `x`, in 8 independent lanes (vectorizes).
pub(crate) fn amax_finite(x: &[f64]) -> (f64, bool) {
    let (mut m, mut z) = ([0.0f64; 8], [0.0f64; 8]);
    let body = x.len() - x.len() % 8;
    for c in x[..body].chunks_exact(8) {
        for l in 0..8 {
            m[l] = m[l].max(c[l].abs());
            z[l] += c[l] * 0.0;
        }
    }
    let mut out = m.iter().fold(0.0f64, |a, &b| a.max(b));
    let mut zero = z.iter().sum::<f64>();
    for &v in &x[body..] {
        out = out.max(v.abs());
        zero += v * 0.0;
    }
    (out, zero == 0.0)
}

/// EVD of `ws.a`, then ordering, thresholding, back-scaling and sign fixing.
/// `m_inv_sqrt = None` means "use `ws.m_inv_sqrt`".
fn solve_core(
    ws: &mut EigenWorkspace,
    m_inv_sqrt: Option<&[f64]>,
    vals: &mut [f64],
    mut vecs: Option<&mut [f64]>,
) -> Result<(), SolveError> {
    let n = ws.n;
    if n == 0 {
        return Ok(());
    }
    // small n: the dedicated solver; it declines entries outside its unscaled safe range
    // (and non-finite ones, reported below)
    let mut done = false;
    if let Some(fast) = ws.fast.as_mut() {
        done = fast.solve(&ws.a, vals, vecs.as_deref_mut()).is_ok();
    }
    if !done {
        check_lower_finite(&ws.a, n)?;
        let a = MatRef::from_column_major_slice(&ws.a, n, n);
        let u = vecs
            .as_deref_mut()
            .map(|v| MatMut::from_column_major_slice_mut(v, n, n));
        let buf = ws.buf.get_or_insert_with(|| faer_scratch(n, ws.vectors));
        let stack = MemStack::new(buf);
        evd::self_adjoint_evd(
            a,
            DiagMut::from_slice_mut(vals),
            u,
            Par::Seq,
            stack,
            Default::default(),
        )
        .map_err(|e| SolveError::Eigen(format!("{e:?}")))?;
    }
    finish(ws, m_inv_sqrt, vals, vecs)
}

/// Ordering, zero threshold, stability check, back-scaling and sign rule of a solve.
fn finish(ws: &EigenWorkspace, m_inv_sqrt: Option<&[f64]>, vals: &mut [f64], mut vecs: Option<&mut [f64]>) -> Result<(), SolveError> {
    let n = ws.n;
    check_finite("the computed eigenvalues", vals)?;

    // faer documents nondecreasing order; enforce it anyway (insertion sort, a
    // no-op pass when already sorted, allocation-free), permuting vectors alike.
    for i in 1..n {
        let mut j = i;
        while j > 0 && vals[j - 1] > vals[j] {
            vals.swap(j - 1, j);
            if let Some(v) = vecs.as_deref_mut() {
                let (left, right) = v.split_at_mut(j * n);
                left[(j - 1) * n..].swap_with_slice(&mut right[..n]);
            }
            j -= 1;
        }
    }

    if ws.gear {
        let tol = stability_tol(vals)?;
        for l in vals.iter_mut() {
            if l.abs() <= tol {
                *l = 0.0;
            }
        }
    }

    if let Some(v) = vecs {
        let s = m_inv_sqrt.unwrap_or(&ws.m_inv_sqrt);
        if !scale_columns(v, s, n) {
            return Err(SolveError::NonFinite { what: "the computed eigenvectors".to_string() });
        }
    }
    Ok(())
}

/// Every column q of `v` (n rows) becomes M^-1/2 u (`s` = M^-1/2) with the sign rule
/// of the module docs; false if an entry is not finite. Compiled for AVX-512 / AVX2
/// when the CPU has them (chosen once per call; the same results either way, no FMA).
fn scale_columns(v: &mut [f64], s: &[f64], n: usize) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the feature was detected at run time.
            return unsafe { scale_columns_avx512(v, s, n) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the feature was detected at run time.
            return unsafe { scale_columns_avx2(v, s, n) };
        }
    }
    scale_columns_any(v, s, n)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2")]
unsafe fn scale_columns_avx512(v: &mut [f64], s: &[f64], n: usize) -> bool {
    scale_columns_any(v, s, n)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn scale_columns_avx2(v: &mut [f64], s: &[f64], n: usize) -> bool {
    scale_columns_any(v, s, n)
}

#[inline(always)]
fn scale_columns_any(v: &mut [f64], s: &[f64], n: usize) -> bool {
    let body = n - n % 8;
    for col in v.chunks_exact_mut(n) {
        // q = M^-1/2 u, with the largest |entry| and finiteness (x * 0 is 0 unless
        // x is NaN or infinite) in the same pass, 8 independent lanes so it vectorizes
        let (mut big8, mut zero8) = ([0.0f64; 8], [0.0f64; 8]);
        for (xs, ss) in col[..body].chunks_exact_mut(8).zip(s[..body].chunks_exact(8)) {
            for l in 0..8 {
                xs[l] *= ss[l];
                big8[l] = big8[l].max(xs[l].abs());
                zero8[l] += xs[l] * 0.0;
            }
        }
        for (x, &si) in col[body..].iter_mut().zip(&s[body..]) {
            *x *= si;
            big8[0] = big8[0].max(x.abs());
            zero8[0] += *x * 0.0;
        }
        let big = big8.iter().fold(0.0f64, |a, &b| a.max(b));
        if zero8.iter().sum::<f64>() != 0.0 {
            return false;
        }
        apply_sign_rule(col, big);
    }
    true
}

/// The sign rule of the module docs on one vector `col` whose largest |entry| is `big`:
/// the first entry within SIGN_TOL of it is made positive (found a chunk of 8 at a time,
/// one branch per chunk). Every solver that returns shapes applies this one rule.
#[inline(always)]
pub(crate) fn apply_sign_rule(col: &mut [f64], big: f64) {
    let thr = big * (1.0 - SIGN_TOL);
    let first = col.chunks(8).enumerate().find_map(|(k, ch)| {
        let hit = ch.iter().fold(false, |a, x| a | (x.abs() >= thr));
        hit.then(|| 8 * k + ch.iter().position(|x| x.abs() >= thr).unwrap_or(0))
    });
    if let Some(p) = first {
        if col[p] < 0.0 {
            col.iter_mut().for_each(|x| *x = -*x);
        }
    }
}
