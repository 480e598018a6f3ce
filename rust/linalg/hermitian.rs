//! Small dense complex Hermitian eigensolver, for the translational-tilting
//! problem of tuned gears.
//!
//! In the rotation-paired basis of `structured.rs` the real 24x24 TT matrix is
//! `[[A, -B], [B, A]]` (A symmetric, B antisymmetric), the real form of the
//! Hermitian `H = A + iB`. Each eigenvalue of H is one (double) TT eigenvalue, and
//! an eigenvector `z` of H gives the pair `[Re z; Im z]`, `[-Im z; Re z]`. Solving
//! the 12x12 H instead of the 24x24 real matrix does a quarter of the QL/QR work.
//!
//! Unblocked LAPACK algorithms (the matrices are tiny): `zhetd2` (lower) reduces H
//! to a real symmetric tridiagonal T = Q^H H Q (each reflector chosen so that the
//! subdiagonal is real), the real QL/QR of [`crate::linalg::tridiag`] diagonalizes T, and
//! the eigenvectors are Q times the real eigenvectors of T.
//!
//! The same reduction serves real symmetric matrices (`dsytd2`, the imaginary parts
//! compiled out), and for n <= 12 it runs on the full matrix zero-padded to 8 or 12
//! rows: fixed-length loops that vectorize, since at these sizes a step is bound by
//! its latency, not by the padded flops. The structured solver's eigenvalues-only
//! path reduces its three problems this way, interleaved ([`reduce_together`]).

use crate::linalg::eigen::amax_finite;
use crate::linalg::tridiag::{pow2_scale, tridiagonal_eigen, NotConverged, TriVectors, SAFE_MAX, SAFE_MIN};
use nalgebra::Complex;

type C = Complex<f64>;

/// Buffers for n x n Hermitian problems (allocation-free once built).
pub struct HermEigen {
    n: usize,
    /// column stride of the working copy: n, or for n <= 12 the fixed 8 or 12 of the
    /// padded full-matrix steps ([`HermEigen::step_fixed`])
    ld: usize,
    /// working copy, column-major n*n, real and imaginary parts apart (the loops
    /// vectorize); the reflectors end up below the subdiagonal
    ar: Vec<f64>,
    ai: Vec<f64>,
    d: Vec<f64>,
    e: Vec<f64>,
    tau: Vec<C>,
    wr: Vec<f64>,
    wi: Vec<f64>,
    /// eigenvectors of T
    z: TriVectors,
    /// Q, n*n complex
    q: Vec<C>,
    perm: Vec<usize>,
}

impl HermEigen {
    pub fn new(n: usize) -> Self {
        let ld = match n {
            0..=8 => 8,
            9..=12 => 12,
            _ => n,
        };
        HermEigen {
            n,
            ld,
            ar: vec![0.0; ld * ld],
            ai: vec![0.0; ld * ld],
            d: vec![0.0; n],
            e: vec![0.0; n],
            tau: vec![C::new(0.0, 0.0); n],
            wr: vec![0.0; n],
            wi: vec![0.0; n],
            z: TriVectors::new(n),
            q: vec![C::new(0.0, 0.0); n * n],
            perm: vec![0; n],
        }
    }

    /// Eigenvalues (ascending) of `H = re + i im` (n*n column-major each, only the
    /// lower triangle read; `re` symmetric, `im` antisymmetric) into `vals`, and with
    /// `vecs = Some((vr, vi))` the orthonormal eigenvectors, column j for `vals[j]`,
    /// real and imaginary parts (n*n each). An entry that is not finite is an Err.
    pub fn solve(&mut self, re: &[f64], im: &[f64], vals: &mut [f64], vecs: Option<(&mut [f64], &mut [f64])>) -> Result<(), NotConverged> {
        let n = self.n;
        assert!(vals.len() == n);
        if n == 0 {
            return Ok(());
        }
        let sigma = self.reduce(re, Some(im)).ok_or(NotConverged)?;
        tridiagonal_eigen(&mut self.d, &mut self.e, vecs.is_some().then_some(&mut self.z))?;
        let d = &self.d;
        for (i, p) in self.perm.iter_mut().enumerate() {
            *p = i;
        }
        self.perm.sort_by(|&x, &y| d[x].total_cmp(&d[y]));
        for (v, &p) in vals.iter_mut().zip(&self.perm) {
            *v = d[p] / sigma;
        }
        if let Some((vr, vi)) = vecs {
            assert!(vr.len() == n * n && vi.len() == n * n);
            self.form_q();
            // column j of the output = Q z_p
            for (j, &p) in self.perm.iter().enumerate() {
                let zc = self.z.column(p);
                for i in 0..n {
                    let mut s = C::new(0.0, 0.0);
                    for (k, &zk) in zc.iter().enumerate() {
                        s += self.q[k * n + i] * zk;
                    }
                    vr[j * n + i] = s.re;
                    vi[j * n + i] = s.im;
                }
            }
        }
        Ok(())
    }

    /// Reduces `H = re + i im` (as in [`HermEigen::solve`]; `im = None`: a real
    /// symmetric `re`, reduced as LAPACK `dsytd2` at a quarter of the work) to the
    /// real symmetric tridiagonal `T = sigma Q^H H Q` ([`HermEigen::tridiagonal`]).
    /// `sigma` is a power of two, 1 unless the largest |entry| is outside
    /// [`SAFE_MIN`, `SAFE_MAX`] (as LAPACK `dsyev` scales, so no square overflows or
    /// underflows); the eigenvalues of H are those of T divided by sigma. Returns
    /// sigma, or None if an entry is not finite.
    pub fn reduce(&mut self, re: &[f64], im: Option<&[f64]>) -> Option<f64> {
        let sigma = self.load(re, im)?;
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
                // SAFETY: the features were detected at run time.
                unsafe {
                    match im {
                        Some(_) => tridiagonalize_fma::<true>(self),
                        None => tridiagonalize_fma::<false>(self),
                    }
                }
                return Some(sigma);
            }
        }
        match im {
            Some(_) => self.tridiagonalize::<true>(),
            None => self.tridiagonalize::<false>(),
        }
        Some(sigma)
    }

    /// The lower triangle of `re + i im` into the working copy, scaled by the
    /// returned sigma (see [`HermEigen::reduce`]); None if an entry is not finite.
    fn load(&mut self, re: &[f64], im: Option<&[f64]>) -> Option<f64> {
        let n = self.n;
        assert!(re.len() == n * n && im.is_none_or(|im| im.len() == n * n));
        let ld = self.ld;
        self.ar.fill(0.0);
        self.ai.fill(0.0);
        for j in 0..n {
            self.ar[j * ld + j..j * ld + n].copy_from_slice(&re[j * n + j..(j + 1) * n]);
            if let Some(im) = im {
                self.ai[j * ld + j..j * ld + n].copy_from_slice(&im[j * n + j..(j + 1) * n]);
            }
        }
        // only the lower triangle is loaded so far: the whole arrays
        let ((rmax, rfinite), (imax, ifinite)) = (amax_finite(&self.ar), amax_finite(&self.ai));
        if !(rfinite && ifinite) {
            return None;
        }
        let amax = rmax.max(imax);
        let mut sigma = 1.0;
        if amax > SAFE_MAX || (amax > 0.0 && amax < SAFE_MIN) {
            sigma = pow2_scale(amax);
            for x in self.ar.iter_mut().chain(self.ai.iter_mut()) {
                *x *= sigma;
            }
        }
        if n <= 12 {
            // the padded steps keep the full matrix
            for j in 0..n {
                for i in j + 1..n {
                    self.ar[i * ld + j] = self.ar[j * ld + i];
                    self.ai[i * ld + j] = -self.ai[j * ld + i];
                }
            }
        }
        Some(sigma)
    }

    /// Diagonal and off-diagonal of the last [`HermEigen::reduce`] (n each; the last
    /// off-diagonal entry is unused), for the caller to iterate on.
    pub fn tridiagonal(&mut self) -> (&mut [f64], &mut [f64]) {
        (&mut self.d, &mut self.e)
    }

    /// `zhetd2` with uplo = 'L' (`dsytd2` when not `CPLX`: the imaginary parts are
    /// zero and stay so): d, e (real), reflector k in a[k+2.., k], tau[k].
    #[inline(always)]
    fn tridiagonalize<const CPLX: bool>(&mut self) {
        for k in 0..self.n.saturating_sub(1) {
            match self.ld {
                8 => self.step_fixed::<CPLX, 8>(k),
                12 => self.step_fixed::<CPLX, 12>(k),
                _ => self.step::<CPLX>(k),
            }
        }
        self.last();
    }

    /// Step k of [`HermEigen::tridiagonalize`] on the full Hermitian matrix, zero-padded
    /// to L x L: the same reflector as [`HermEigen::step`], but every loop runs over
    /// whole columns of fixed length L (the reflector and w are zero outside rows
    /// k+1..n), so the loops vectorize and w stays in registers; for tiny n the
    /// steps are bound by latency, not by the padded flops. In three phases, so that
    /// [`reduce_together`] can interleave problems.
    #[inline(always)]
    fn step_fixed<const CPLX: bool, const L: usize>(&mut self, k: usize) {
        let mut st = self.reflect::<CPLX, L>(k);
        self.multiply::<CPLX, L>(k, &mut st);
        self.update::<CPLX, L>(k, &mut st);
    }

    /// Phase 1 of [`HermEigen::step_fixed`]: the reflector of column k (zlarfg), into
    /// e[k], tau[k], d[k] and below the subdiagonal.
    #[inline(always)]
    fn reflect<const CPLX: bool, const L: usize>(&mut self, k: usize) -> Reflector<L> {
        let (xr, xi) = (column::<L>(&self.ar, k), column::<L>(&self.ai, k));
        let (alr, ali) = (xr[k + 1], if CPLX { xi[k + 1] } else { 0.0 });
        let mut xx = 0.0;
        for i in 0..L {
            let below = if i > k + 1 { 1.0 } else { 0.0 };
            xx += below * (xr[i] * xr[i] + if CPLX { xi[i] * xi[i] } else { 0.0 });
        }
        let mut r = Reflector { vr: [0.0; L], vi: [0.0; L], wr: [0.0; L], wi: [0.0; L], tau: C::new(0.0, 0.0) };
        self.d[k] = xr[k];
        if xx == 0.0 && ali == 0.0 {
            self.e[k] = alr;
        } else {
            // no hypot: load() brought the entries within SAFE_MIN..SAFE_MAX
            let beta = -(alr * alr + ali * ali + xx).sqrt().copysign(alr);
            let sc = C::new(1.0, 0.0) / C::new(alr - beta, ali);
            for i in 0..L {
                // masked before scaling: a row outside the reflector times a huge sc
                // could overflow, and inf * 0 is NaN
                let below = if i > k + 1 { 1.0 } else { 0.0 };
                let (br, bi) = (below * xr[i], if CPLX { below * xi[i] } else { 0.0 });
                r.vr[i] = if CPLX { br * sc.re - bi * sc.im } else { br * sc.re };
                if CPLX {
                    r.vi[i] = br * sc.im + bi * sc.re;
                }
            }
            r.vr[k + 1] = 1.0;
            // the reflector below the subdiagonal, for form_q (whole columns, as above)
            let (cr, ci): (&mut [f64; L], &mut [f64; L]) = ((&mut self.ar[k * L..(k + 1) * L]).try_into().expect("L"), (&mut self.ai[k * L..(k + 1) * L]).try_into().expect("L"));
            for i in 0..L {
                if i > k + 1 {
                    cr[i] = r.vr[i];
                    ci[i] = r.vi[i];
                }
            }
            self.e[k] = beta;
            r.tau = C::new((beta - alr) / beta, -ali / beta);
        }
        self.tau[k] = r.tau;
        r
    }

    /// Phase 2: w = A22 v over whole columns (rows outside k+1.. are masked in phase 3).
    #[inline(always)]
    fn multiply<const CPLX: bool, const L: usize>(&self, k: usize, r: &mut Reflector<L>) {
        if r.tau == C::new(0.0, 0.0) {
            return;
        }
        for j in k + 1..self.n {
            let (cr, ci) = (column::<L>(&self.ar, j), column::<L>(&self.ai, j));
            let (vjr, vji) = (r.vr[j], r.vi[j]);
            for i in 0..L {
                if CPLX {
                    r.wr[i] += cr[i] * vjr - ci[i] * vji;
                    r.wi[i] += cr[i] * vji + ci[i] * vjr;
                } else {
                    r.wr[i] += cr[i] * vjr;
                }
            }
        }
    }

    /// Phase 3: w = tau A22 v - (tau (w^H v) / 2) v, then A22 -= v w^H + w v^H.
    #[inline(always)]
    fn update<const CPLX: bool, const L: usize>(&mut self, k: usize, r: &mut Reflector<L>) {
        let tau = r.tau;
        if tau == C::new(0.0, 0.0) {
            if CPLX {
                self.ai[(k + 1) * L + k + 1] = 0.0;
            }
            return;
        }
        let (vr, vi, wr, wi) = (&r.vr, &r.vi, &mut r.wr, &mut r.wi);
        let (mut dr, mut di) = (0.0, 0.0);
        for i in 0..L {
            let below = if i > k { 1.0 } else { 0.0 };
            let (x, y) = (below * wr[i], below * wi[i]);
            if CPLX {
                wr[i] = tau.re * x - tau.im * y;
                wi[i] = tau.re * y + tau.im * x;
                dr += wr[i] * vr[i] + wi[i] * vi[i];
                di += wr[i] * vi[i] - wi[i] * vr[i];
            } else {
                wr[i] = tau.re * x;
                dr += wr[i] * vr[i];
            }
        }
        let alpha = -0.5 * tau * C::new(dr, di);
        for i in 0..L {
            if CPLX {
                wr[i] += alpha.re * vr[i] - alpha.im * vi[i];
                wi[i] += alpha.re * vi[i] + alpha.im * vr[i];
            } else {
                wr[i] += alpha.re * vr[i];
            }
        }
        for j in k + 1..self.n {
            let (wjr, wji, vjr, vji) = (wr[j], wi[j], vr[j], vi[j]);
            let cr: &mut [f64; L] = (&mut self.ar[j * L..(j + 1) * L]).try_into().expect("L");
            for i in 0..L {
                if CPLX {
                    cr[i] -= vr[i] * wjr + wr[i] * vjr + vi[i] * wji + wi[i] * vji;
                } else {
                    cr[i] -= vr[i] * wjr + wr[i] * vjr;
                }
            }
            if CPLX {
                let ci: &mut [f64; L] = (&mut self.ai[j * L..(j + 1) * L]).try_into().expect("L");
                for i in 0..L {
                    // the diagonal stays real; masked in the vector, not stored alone (a
                    // narrow store under the next step's wide load would stall it)
                    let off = if i == j { 0.0 } else { 1.0 };
                    ci[i] = off * (ci[i] - (vi[i] * wjr - vr[i] * wji + wi[i] * vjr - wr[i] * vji));
                }
            }
        }
    }

    #[inline(always)]
    fn last(&mut self) {
        let n = self.n;
        if n > 0 {
            self.d[n - 1] = self.ar[(n - 1) * self.ld + n - 1];
        }
    }

    /// Step k (< n - 1) of [`HermEigen::tridiagonalize`].
    #[inline(always)]
    fn step<const CPLX: bool>(&mut self, k: usize) {
        let n = self.n;
        let (ar, ai) = (&mut self.ar, &mut self.ai);
        {
            let m = n - k - 1;
            let top = k * n + k + 1;
            // zlarfg on x = a[k+1.., k]: H^H x = (beta, 0, ..), beta real
            let (alr, ali) = (ar[top], if CPLX { ai[top] } else { 0.0 });
            let tail = top + 1..(k + 1) * n;
            let mut xx = ar[tail.clone()].iter().map(|v| v * v).sum::<f64>();
            if CPLX {
                xx += ai[tail.clone()].iter().map(|v| v * v).sum::<f64>();
            }
            let xnorm = xx.sqrt();
            let tau = if xnorm == 0.0 && ali == 0.0 {
                self.e[k] = alr;
                C::new(0.0, 0.0)
            } else {
                // no hypot: reduce() brought the entries within SAFE_MIN..SAFE_MAX
                let beta = -(alr * alr + ali * ali + xx).sqrt().copysign(alr);
                let sc = C::new(1.0, 0.0) / C::new(alr - beta, ali);
                for i in tail.clone() {
                    let (x, y) = (ar[i], ai[i]);
                    if CPLX {
                        ar[i] = x * sc.re - y * sc.im;
                        ai[i] = x * sc.im + y * sc.re;
                    } else {
                        ar[i] = x * sc.re;
                    }
                }
                self.e[k] = beta;
                C::new((beta - alr) / beta, -ali / beta)
            };
            self.tau[k] = tau;
            if tau != C::new(0.0, 0.0) {
                ar[top] = 1.0;
                ai[top] = 0.0;
                let (hr, rr) = ar.split_at_mut((k + 1) * n);
                let (hi, ri) = ai.split_at_mut((k + 1) * n);
                let (vr, vi) = (&hr[top..(k + 1) * n], &hi[top..(k + 1) * n]);
                // w = A22 v (A22 Hermitian, lower triangle stored)
                let (wr, wi) = (&mut self.wr[..m], &mut self.wi[..m]);
                wr.fill(0.0);
                wi.fill(0.0);
                for j in 0..m {
                    let c = j * n + k + 1;
                    let (cr, ci) = (&rr[c..c + m], &ri[c..c + m]);
                    let (vjr, vji) = (vr[j], vi[j]);
                    let (mut sr, mut si) = (0.0, 0.0);
                    for i in j + 1..m {
                        if CPLX {
                            wr[i] += cr[i] * vjr - ci[i] * vji;
                            wi[i] += cr[i] * vji + ci[i] * vjr;
                            sr += cr[i] * vr[i] + ci[i] * vi[i];
                            si += cr[i] * vi[i] - ci[i] * vr[i];
                        } else {
                            wr[i] += cr[i] * vjr;
                            sr += cr[i] * vr[i];
                        }
                    }
                    wr[j] += cr[j] * vjr + sr;
                    if CPLX {
                        wi[j] += cr[j] * vji + si;
                    }
                }
                // w = tau A22 v, then w += alpha v with alpha = -tau (w^H v) / 2
                let (mut dr, mut di) = (0.0, 0.0);
                for i in 0..m {
                    let (x, y) = (wr[i], wi[i]);
                    if CPLX {
                        wr[i] = tau.re * x - tau.im * y;
                        wi[i] = tau.re * y + tau.im * x;
                        dr += wr[i] * vr[i] + wi[i] * vi[i];
                        di += wr[i] * vi[i] - wi[i] * vr[i];
                    } else {
                        wr[i] = tau.re * x;
                        dr += wr[i] * vr[i];
                    }
                }
                let alpha = -0.5 * tau * C::new(dr, di);
                for i in 0..m {
                    if CPLX {
                        wr[i] += alpha.re * vr[i] - alpha.im * vi[i];
                        wi[i] += alpha.re * vi[i] + alpha.im * vr[i];
                    } else {
                        wr[i] += alpha.re * vr[i];
                    }
                }
                // A22 -= v w^H + w v^H (lower triangle)
                for j in 0..m {
                    let c = j * n + k + 1;
                    let (cr, ci) = (&mut rr[c..c + m], &mut ri[c..c + m]);
                    let (wjr, wji, vjr, vji) = (wr[j], wi[j], vr[j], vi[j]);
                    for i in j..m {
                        if CPLX {
                            cr[i] -= vr[i] * wjr + wr[i] * vjr + vi[i] * wji + wi[i] * vji;
                            ci[i] -= vi[i] * wjr - vr[i] * wji + wi[i] * vjr - wr[i] * vji;
                        } else {
                            cr[i] -= vr[i] * wjr + wr[i] * vjr;
                        }
                    }
                    ci[j] = 0.0;
                }
            } else {
                ai[(k + 1) * n + k + 1] = 0.0;
            }
            self.d[k] = ar[k * n + k];
        }
    }

    /// Q = H(0) H(1) ... H(n-2) (`zung2l`-free form: Q e_0 = e_0, backward accumulation).
    fn form_q(&mut self) {
        let n = self.n;
        let q = &mut self.q;
        q.fill(C::new(0.0, 0.0));
        for i in 0..n {
            q[i * n + i] = C::new(1.0, 0.0);
        }
        for k in (0..n.saturating_sub(1)).rev() {
            let t = self.tau[k];
            if t == C::new(0.0, 0.0) {
                continue;
            }
            // H(k) = I - tau v v^H on rows k+1.., v = [1, a[k+2.., k]]; apply to columns k+1..
            let ld = self.ld;
            let v = |i: usize| C::new(self.ar[k * ld + k + 1 + i], self.ai[k * ld + k + 1 + i]);
            for j in k + 1..n {
                let col = &mut q[j * n + k + 1..(j + 1) * n];
                let mut s = col[0];
                for (i, c) in col.iter().enumerate().skip(1) {
                    s += v(i).conj() * c;
                }
                let h = -t * s;
                col[0] += h;
                for (i, c) in col.iter_mut().enumerate().skip(1) {
                    *c += h * v(i);
                }
            }
        }
    }
}

/// One step's reflector v and w = A v between the phases of [`HermEigen::step_fixed`].
struct Reflector<const L: usize> {
    vr: [f64; L],
    vi: [f64; L],
    wr: [f64; L],
    wi: [f64; L],
    tau: C,
}

/// Column j (length L) of a column-major L x L matrix.
#[inline(always)]
fn column<const L: usize>(a: &[f64], j: usize) -> [f64; L] {
    a[j * L..(j + 1) * L].try_into().expect("L")
}

/// [`HermEigen::reduce`] of a 12x12 Hermitian `(solver, re, im)`, a 12x12 real
/// symmetric `(solver, a)` and optionally a real symmetric one of n <= 8 (the
/// structured solver's TT, RA and planet problems), their steps interleaved phase
/// by phase so that the three dependency chains overlap; the same results as three
/// `reduce` calls. Returns the three sigmas (1 for a missing third problem), or None
/// if an entry is not finite.
pub fn reduce_together(h: (&mut HermEigen, &[f64], &[f64]), r: (&mut HermEigen, &[f64]), q: Option<(&mut HermEigen, &[f64])>) -> Option<[f64; 3]> {
    let ((h, re, im), (r, a)) = (h, r);
    assert!(h.n == 12 && r.n == 12 && q.as_ref().is_none_or(|q| q.0.n <= 8), "reduce_together: sizes 12, 12, <= 8");
    let mut none = HermEigen::new(0);
    let (q, b) = q.unwrap_or((&mut none, &[]));
    let sigma = [h.load(re, Some(im))?, r.load(a, None)?, q.load(b, None)?];
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the features were detected at run time.
            unsafe { together_fma(h, r, q) };
            return Some(sigma);
        }
    }
    together(h, r, q);
    Some(sigma)
}

#[inline(always)]
fn together(h: &mut HermEigen, r: &mut HermEigen, q: &mut HermEigen) {
    for k in 0..h.n - 1 {
        let small = k + 1 < q.n;
        let mut sh = h.reflect::<true, 12>(k);
        let mut sr = r.reflect::<false, 12>(k);
        let mut sq = if small { Some(q.reflect::<false, 8>(k)) } else { None };
        h.multiply::<true, 12>(k, &mut sh);
        r.multiply::<false, 12>(k, &mut sr);
        if let Some(s) = sq.as_mut() {
            q.multiply::<false, 8>(k, s);
        }
        h.update::<true, 12>(k, &mut sh);
        r.update::<false, 12>(k, &mut sr);
        if let Some(s) = sq.as_mut() {
            q.update::<false, 8>(k, s);
        }
    }
    h.last();
    r.last();
    q.last();
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn together_fma(h: &mut HermEigen, r: &mut HermEigen, q: &mut HermEigen) {
    together(h, r, q)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn tridiagonalize_fma<const CPLX: bool>(h: &mut HermEigen) {
    h.tridiagonalize::<CPLX>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::tridiag::tests::Lcg;
    use crate::linalg::tridiag::SymEigen;

    /// Random Hermitian A + iB graded by `scale(i) scale(j)`.
    fn random_hermitian(n: usize, seed: u64, graded: bool) -> (Vec<f64>, Vec<f64>) {
        let mut r = Lcg(seed);
        let scale = |i: usize| if graded { 10f64.powf((i % 5) as f64) } else { 1.0 };
        let (mut a, mut b) = (vec![0.0; n * n], vec![0.0; n * n]);
        for j in 0..n {
            for i in j..n {
                let g = scale(i) * scale(j);
                let (x, y) = ((r.next() - 0.5) * g, if i == j { 0.0 } else { (r.next() - 0.5) * g });
                a[j * n + i] = x;
                a[i * n + j] = x;
                b[j * n + i] = y;
                b[i * n + j] = -y;
            }
        }
        (a, b)
    }

    #[test]
    fn real_reduction_keeps_the_eigenvalues() {
        for (n, seed) in [(1, 1), (2, 2), (5, 3), (6, 4), (8, 5), (9, 6), (12, 7), (20, 8)] {
            for graded in [false, true] {
                let (mut a, _) = random_hermitian(n, seed, graded);
                // zero couplings, as in the block-sparse reduced matrices of tuned gears
                for j in 0..n {
                    for i in 0..n {
                        if (i + 2 * j) % 3 == 1 && i != j {
                            a[j * n + i] = 0.0;
                            a[i * n + j] = 0.0;
                        }
                    }
                }
                let mut want = vec![0.0; n];
                SymEigen::new(n, false).solve(&a, &mut want, None).unwrap();
                let big = want.iter().fold(0.0f64, |x, v| x.max(v.abs()));
                let mut h = HermEigen::new(n);
                let sigma = h.reduce(&a, None).unwrap();
                let (d, e) = h.tridiagonal();
                crate::linalg::sterf::sterf(n, d, e).unwrap();
                let mut got: Vec<f64> = d.iter().map(|v| v / sigma).collect();
                got.sort_by(f64::total_cmp);
                for (x, y) in got.iter().zip(&want) {
                    assert!((x - y).abs() <= 1e-14 * n as f64 * big, "n={n} graded={graded}: {x} vs {y}");
                }
            }
        }
    }

    /// Entries far outside SAFE_MIN..SAFE_MAX are scaled by a power of two, not squared
    /// into overflow or underflow: the eigenvalues scale exactly with the matrix.
    #[test]
    fn extreme_scales_are_exact() {
        for n in [5, 12, 20] {
            let (a, b) = random_hermitian(n, 40 + n as u64, false);
            let mut h = HermEigen::new(n);
            let mut want = vec![0.0; n];
            h.solve(&a, &b, &mut want, None).unwrap();
            let big = want.iter().fold(0.0f64, |x, v| x.max(v.abs()));
            for f in [2f64.powi(700), 2f64.powi(-700)] {
                let (fa, fb): (Vec<f64>, Vec<f64>) = (a.iter().map(|x| x * f).collect(), b.iter().map(|x| x * f).collect());
                let (mut got, mut vr, mut vi) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n * n]);
                h.solve(&fa, &fb, &mut got, Some((&mut vr, &mut vi))).unwrap();
                for (x, y) in got.iter().zip(&want) {
                    assert!((x / f - y).abs() <= 1e-13 * big, "n={n} f={f:e}: {x:e} vs {y:e}");
                }
                // and the real path
                let sigma = h.reduce(&fa, None).unwrap();
                assert!(sigma != 1.0, "n={n}: no scaling at f={f:e}");
                let (d, e) = h.tridiagonal();
                crate::linalg::sterf::sterf(n, d, e).unwrap();
                assert!(d.iter().all(|v| v.is_finite()), "n={n} f={f:e}");
            }
        }
    }

    /// A largest entry at the top of the safe range and a first column of 1e-160 below
    /// the subdiagonal: the reflector's scale is about 3e159, and rows outside the
    /// reflector must be masked before they are scaled (inf * 0 would be NaN).
    #[test]
    fn tiny_coupling_beside_a_huge_diagonal_stays_finite() {
        let n = 12;
        let (mut a, b) = (vec![0.0; n * n], vec![0.0; n * n]);
        for i in 0..n {
            a[i * (n + 1)] = 1.0;
        }
        a[0] = 1e150;
        for i in 2..n {
            (a[i], a[i * n]) = (1e-160, 1e-160);
        }
        let mut h = HermEigen::new(n);
        let (mut v, mut vr, mut vi) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n * n]);
        h.solve(&a, &b, &mut v, Some((&mut vr, &mut vi))).unwrap();
        assert!(v.iter().chain(&vr).chain(&vi).all(|x| x.is_finite()), "{v:?}");
        assert!(v.contains(&1e150), "{v:?}");
        h.reduce(&a, None).unwrap();
        let (d, e) = h.tridiagonal();
        crate::linalg::sterf::sterf(n, d, e).unwrap();
        assert!(d.iter().all(|x| x.is_finite()), "{d:?}");
    }

    #[test]
    fn matches_the_real_doubled_form() {
        for (n, seed) in [(1, 1), (2, 2), (3, 3), (6, 4), (12, 5), (12, 6), (20, 7)] {
            for graded in [false, true] {
                let (a, b) = random_hermitian(n, seed, graded);
                // real form [[A, -B], [B, A]]: every eigenvalue of H twice
                let r = 2 * n;
                let mut m = vec![0.0; r * r];
                for j in 0..n {
                    for i in 0..n {
                        m[j * r + i] = a[j * n + i];
                        m[(j + n) * r + i + n] = a[j * n + i];
                        m[(j + n) * r + i] = -b[j * n + i];
                        m[j * r + i + n] = b[j * n + i];
                    }
                }
                let mut full = vec![0.0; r];
                SymEigen::new(r, false).solve(&m, &mut full, None).unwrap();
                let big = full.iter().fold(0.0f64, |x, v| x.max(v.abs()));
                let mut h = HermEigen::new(n);
                let (mut vals, mut vr, mut vi) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n * n]);
                h.solve(&a, &b, &mut vals, Some((&mut vr, &mut vi))).unwrap();
                let mut only = vec![0.0; n];
                h.solve(&a, &b, &mut only, None).unwrap();
                // values only run the root-free iteration (crate::linalg::sterf): equal to rounding
                for (x, y) in vals.iter().zip(&only) {
                    assert!((x - y).abs() <= 1e-14 * r as f64 * big, "n={n} graded={graded}: values-only {y} vs {x}");
                }
                for j in 0..n {
                    for c in [2 * j, 2 * j + 1] {
                        assert!((vals[j] - full[c]).abs() <= 1e-14 * r as f64 * big, "n={n} graded={graded} j={j}: {} vs {}", vals[j], full[c]);
                    }
                }
                // H z = lambda z and Z^H Z = I
                for j in 0..n {
                    for i in 0..n {
                        let mut hz = C::new(0.0, 0.0);
                        for k in 0..n {
                            hz += C::new(a[k * n + i], b[k * n + i]) * C::new(vr[j * n + k], vi[j * n + k]);
                        }
                        let res = hz - C::new(vr[j * n + i], vi[j * n + i]) * vals[j];
                        assert!(res.norm() <= 1e-13 * n as f64 * big, "n={n} residual {}", res.norm());
                    }
                    for l in 0..n {
                        let dot: C = (0..n).map(|k| C::new(vr[l * n + k], -vi[l * n + k]) * C::new(vr[j * n + k], vi[j * n + k])).sum();
                        let want = if l == j { 1.0 } else { 0.0 };
                        assert!((dot - want).norm() < 1e-12, "n={n} Z^H Z [{l},{j}] = {dot}");
                    }
                }
            }
        }
    }
}
