//! Small dense complex Hermitian eigensolver, for the translational-tilting
//! problem of tuned gears: LAPACK `zheev`'s contract (eigenvalues ascending,
//! optionally orthonormal eigenvectors, only the lower triangle read, entries
//! outside the safe range scaled by a power of two) for tiny n.
//!
//! In the rotation-paired basis of `structured.rs` the real 24x24 TT matrix is
//! `[[A, -B], [B, A]]` (A symmetric, B antisymmetric), the real form of the
//! Hermitian `H = A + iB`. Each eigenvalue of H is one (double) TT eigenvalue, and
//! an eigenvector `z` of H gives the pair `[Re z; Im z]`, `[-Im z; Re z]`. Solving
//! the 12x12 H instead of the 24x24 real matrix does a quarter of the QL/QR work.
//!
//! Unblocked LAPACK algorithms (the matrices are tiny): `zhetd2` (lower) reduces H
//! to a real symmetric tridiagonal T = Q^H H Q (each reflector chosen so that the
//! subdiagonal is real: [`larfg`], then the rank-2 update [`rank2_w`], [`her2_column`]),
//! the real QL/QR diagonalizes T ([`tridiagonal_eigen`]: `dsterf` without vectors,
//! `dsteqr` with them), and the eigenvectors are Q times the real eigenvectors of T.
//!
//! The same reduction serves real symmetric matrices (`dsytd2`, the imaginary parts
//! compiled out), and for n <= 12 it runs on the full matrix zero-padded to 8 or 12
//! rows: fixed-length loops that vectorize, since at these sizes a step is bound by
//! its latency, not by the padded flops. The structured solver's eigenvalues-only
//! path reduces its three problems this way, interleaved ([`reduce_together`]).

use crate::linalg::eigen::amax_finite;
use crate::linalg::lapack2::{pow2_scale, SAFE_MAX, SAFE_MIN, TINY, UP};
use crate::linalg::qlqr::NotConverged;
use crate::linalg::steqr::{tridiagonal_eigen, TriVectors};
use nalgebra::Complex;

type C = Complex<f64>;

/// Entries of a matrix below `FLUSH` times its largest are set to zero on load
/// (2^-500: their squares stay above the underflow threshold for any largest entry
/// within the safe range).
const FLUSH: f64 = 3.054936363499605e-151;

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
    /// Q, n*n row-major (entry (i, j) at `i n + j`), real and imaginary parts apart, and
    /// the eigenvectors of T in the output order, row-major (`zp[k n + j]` is entry k of
    /// the vector of output column j): the loops of [`HermEigen::form_q`] and of the
    /// product `Q Z` run along rows, over independent columns
    qr: Vec<f64>,
    qi: Vec<f64>,
    zp: Vec<f64>,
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
            qr: vec![0.0; n * n],
            qi: vec![0.0; n * n],
            zp: vec![0.0; n * n],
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
            self.times_z(vr, vi);
        }
        Ok(())
    }

    /// Column j of `vr + i vi` = Q z_perm[j] (Q of [`HermEigen::form_q`]): entry i is
    /// `0 + sum_k Q[i, k] z[k]`, k ascending, each product a complex times a real; the
    /// sums of one row i run side by side over the n output columns.
    fn times_z(&mut self, vr: &mut [f64], vi: &mut [f64]) {
        let n = self.n;
        for (j, &p) in self.perm.iter().enumerate() {
            for (k, &zk) in self.z.column(p).iter().enumerate() {
                self.zp[k * n + j] = zk;
            }
        }
        // w is free after the reduction: the sums of one row
        let (sr, si) = (&mut self.wr[..n], &mut self.wi[..n]);
        for i in 0..n {
            sr.fill(0.0);
            si.fill(0.0);
            let (qr, qi) = (&self.qr[i * n..(i + 1) * n], &self.qi[i * n..(i + 1) * n]);
            for k in 0..n {
                let (a, b) = (qr[k], qi[k]);
                let z = &self.zp[k * n..(k + 1) * n];
                for ((r, m), &zk) in sr.iter_mut().zip(si.iter_mut()).zip(z) {
                    *r += a * zk;
                    *m += b * zk;
                }
            }
            for j in 0..n {
                vr[j * n + i] = sr[j];
                vi[j * n + i] = si[j];
            }
        }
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
        // entries below FLUSH times the largest are zero: a perturbation far below the
        // eps-level backward error of the reduction, and no square of what is left
        // underflows (the reduction can still make tiny columns: `larfg` rescales them)
        let floor = FLUSH * amax * sigma;
        for x in self.ar.iter_mut().chain(self.ai.iter_mut()) {
            if x.abs() < floor {
                *x = 0.0;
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

    /// Phase 1 of [`HermEigen::step_fixed`]: the reflector of column k ([`larfg`]), into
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
        let rescaled = || {
            let mut s = 0.0;
            for i in k + 2..self.n {
                let (a, b) = (xr[i] * UP, if CPLX { xi[i] * UP } else { 0.0 });
                s += a * a + b * b;
            }
            s
        };
        match larfg(alr, ali, xx, rescaled) {
            None => self.e[k] = alr,
            Some((beta, tau, sc, pre)) => {
                for i in 0..L {
                    // masked before scaling: a row outside the reflector times a huge sc
                    // could overflow, and inf * 0 is NaN
                    let below = if i > k + 1 { 1.0 } else { 0.0 };
                    let (br, bi) = (below * xr[i] * pre, if CPLX { below * xi[i] * pre } else { 0.0 });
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
                r.tau = tau;
            }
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

    /// Phase 3: the rank-2 update of A22 ([`rank2_w`], then [`her2_column`] on whole columns).
    #[inline(always)]
    fn update<const CPLX: bool, const L: usize>(&mut self, k: usize, r: &mut Reflector<L>) {
        let tau = r.tau;
        if tau == C::new(0.0, 0.0) {
            if CPLX {
                self.ai[(k + 1) * L + k + 1] = 0.0;
            }
            return;
        }
        rank2_w::<CPLX>(tau, (&r.vr, &r.vi), &mut r.wr, &mut r.wi, |i| if i > k { 1.0 } else { 0.0 });
        let (v, w) = ((&r.vr[..], &r.vi[..]), (&r.wr[..], &r.wi[..]));
        for j in k + 1..self.n {
            let cr: &mut [f64; L] = (&mut self.ar[j * L..(j + 1) * L]).try_into().expect("L");
            let ci: &mut [f64; L] = (&mut self.ai[j * L..(j + 1) * L]).try_into().expect("L");
            her2_column::<CPLX>(cr, ci, 0, j, v, w, (w.0[j], w.1[j], v.0[j], v.1[j]));
        }
    }

    #[inline(always)]
    fn last(&mut self) {
        let n = self.n;
        if n > 0 {
            self.d[n - 1] = self.ar[(n - 1) * self.ld + n - 1];
        }
    }

    /// Step k (< n - 1) of [`HermEigen::tridiagonalize`] on the lower triangle (stride n).
    #[inline(always)]
    fn step<const CPLX: bool>(&mut self, k: usize) {
        let n = self.n;
        let (ar, ai) = (&mut self.ar, &mut self.ai);
        let m = n - k - 1;
        let top = k * n + k + 1;
        // zlarfg on x = a[k+1.., k]: H^H x = (beta, 0, ..), beta real
        let (alr, ali) = (ar[top], if CPLX { ai[top] } else { 0.0 });
        let tail = top + 1..(k + 1) * n;
        let mut xx = ar[tail.clone()].iter().map(|v| v * v).sum::<f64>();
        if CPLX {
            xx += ai[tail.clone()].iter().map(|v| v * v).sum::<f64>();
        }
        let rescaled = || {
            let sq = |v: &f64| (v * UP) * (v * UP);
            ar[tail.clone()].iter().map(sq).sum::<f64>() + if CPLX { ai[tail.clone()].iter().map(sq).sum::<f64>() } else { 0.0 }
        };
        let tau = match larfg(alr, ali, xx, rescaled) {
            None => {
                self.e[k] = alr;
                C::new(0.0, 0.0)
            }
            Some((beta, tau, sc, pre)) => {
                for i in tail {
                    let (x, y) = (ar[i] * pre, ai[i] * pre);
                    if CPLX {
                        ar[i] = x * sc.re - y * sc.im;
                        ai[i] = x * sc.im + y * sc.re;
                    } else {
                        ar[i] = x * sc.re;
                    }
                }
                self.e[k] = beta;
                tau
            }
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
            rank2_w::<CPLX>(tau, (vr, vi), wr, wi, |_| 1.0);
            // the lower triangle: rows j.. of column j
            for j in 0..m {
                let c = j * n + k + 1;
                her2_column::<CPLX>(&mut rr[c..c + m], &mut ri[c..c + m], j, j, (vr, vi), (wr, wi), (wr[j], wi[j], vr[j], vi[j]));
            }
        } else {
            ai[(k + 1) * n + k + 1] = 0.0;
        }
        self.d[k] = ar[k * n + k];
    }

    /// Q = H(0) H(1) ... H(n-2) (`zung2l`-free form: Q e_0 = e_0, backward accumulation)
    /// into `qr + i qi`, row-major. H(k) = I - tau v v^H, v = [1, a[k+2.., k]], acts on
    /// rows k+1.. of the columns k+1..: for each column `s = y_0 + sum_i conj(v_i) y_i`
    /// (rows ascending), then `y += (-tau s) v`; the columns' sums run side by side
    /// along the rows.
    fn form_q(&mut self) {
        let (n, ld) = (self.n, self.ld);
        let (qr, qi) = (&mut self.qr[..n * n], &mut self.qi[..n * n]);
        qr.fill(0.0);
        qi.fill(0.0);
        for i in 0..n {
            qr[i * n + i] = 1.0;
        }
        // w is free after the reduction: the columns' sums
        let (hr, hi) = (&mut self.wr[..n], &mut self.wi[..n]);
        for k in (0..n.saturating_sub(1)).rev() {
            let t = self.tau[k];
            if t == C::new(0.0, 0.0) {
                continue;
            }
            let (vr, vi) = (&self.ar[k * ld..k * ld + n], &self.ai[k * ld..k * ld + n]);
            // s of the columns k+1..n (their entries of row k+1 first)
            let cols = k + 1..n;
            let (sr, si) = (&mut hr[cols.clone()], &mut hi[cols.clone()]);
            sr.copy_from_slice(&qr[(k + 1) * n + k + 1..(k + 2) * n]);
            si.copy_from_slice(&qi[(k + 1) * n + k + 1..(k + 2) * n]);
            for r in k + 2..n {
                let (a, b) = (vr[r], vi[r]);
                let (yr, yi) = (&qr[r * n + k + 1..(r + 1) * n], &qi[r * n + k + 1..(r + 1) * n]);
                // conj(v) y = (a cr + b ci) + i (a ci - b cr)
                for (((s, u), &cr), &ci) in sr.iter_mut().zip(si.iter_mut()).zip(yr).zip(yi) {
                    *s += a * cr - (-b) * ci;
                    *u += a * ci + (-b) * cr;
                }
            }
            // h = -tau s
            let (tr, ti) = (-t.re, -t.im);
            for (s, u) in sr.iter_mut().zip(si.iter_mut()) {
                let (a, b) = (*s, *u);
                *s = tr * a - ti * b;
                *u = tr * b + ti * a;
            }
            for (y, &h) in qr[(k + 1) * n + k + 1..(k + 2) * n].iter_mut().zip(sr.iter()) {
                *y += h;
            }
            for (y, &h) in qi[(k + 1) * n + k + 1..(k + 2) * n].iter_mut().zip(si.iter()) {
                *y += h;
            }
            for r in k + 2..n {
                let (a, b) = (vr[r], vi[r]);
                let (yr, yi) = (&mut qr[r * n + k + 1..(r + 1) * n], &mut qi[r * n + k + 1..(r + 1) * n]);
                // y += h v = (hr a - hi b) + i (hr b + hi a)
                for (((cr, ci), &h), &g) in yr.iter_mut().zip(yi.iter_mut()).zip(sr.iter()).zip(si.iter()) {
                    *cr += h * a - g * b;
                    *ci += h * b + g * a;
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

/// The Householder reflector H = I - tau v v^H with H^H (alpha, x) = (beta, 0) and
/// beta real (LAPACK zlarfg, or dlarfg when alpha is real and x real), from alpha =
/// (alr, ali), xx = |x|^2 and `rescaled`, which gives |UP x|^2 (called only for a
/// tiny column, see [`crate::linalg::lapack2::TINY`]): None when H = I (x = 0, alpha real), else (beta, tau,
/// 1 / (alpha' - beta'), pre), where v = (1, (pre x) / (alpha' - beta')): pre = 1 and
/// the primes dropped for an ordinary column, pre = UP and alpha' = UP alpha,
/// beta' = UP beta for a tiny one (so no factor overflows).
#[inline(always)]
fn larfg(alr: f64, ali: f64, xx: f64, rescaled: impl FnOnce() -> f64) -> Option<(f64, C, C, f64)> {
    if xx < TINY * TINY && alr.abs() < TINY && ali.abs() < TINY {
        let (ar, ai, xx) = (alr * UP, ali * UP, rescaled());
        if xx == 0.0 && ai == 0.0 {
            return None;
        }
        let beta = -ar.hypot(ai).hypot(xx.sqrt()).copysign(ar);
        return Some((beta / UP, C::new((beta - ar) / beta, -ai / beta), C::new(1.0, 0.0) / C::new(ar - beta, ai), UP));
    }
    if xx == 0.0 && ali == 0.0 {
        return None;
    }
    // load() brought the largest entry within SAFE_MIN..SAFE_MAX, and an ordinary column
    // has an entry of at least TINY, so its norm is exact to rounding (squares below the
    // underflow threshold are under 2^-400 of |x|^2 + |alpha|^2); hypot keeps a small alpha
    let beta = -alr.hypot(ali).hypot(xx.sqrt()).copysign(alr);
    Some((beta, C::new((beta - alr) / beta, -ali / beta), C::new(1.0, 0.0) / C::new(alr - beta, ali), 1.0))
}

/// zhetd2 between its zhemv and zher2: w (A22 v on entry, each row times `keep(i)`, 1 or
/// 0) becomes tau w + alpha v with alpha = -tau ((tau w)^H v) / 2, the second vector of
/// the rank-2 update. `v` and `w` are on the same rows (w's length).
#[inline(always)]
fn rank2_w<const CPLX: bool>(tau: C, (vr, vi): (&[f64], &[f64]), wr: &mut [f64], wi: &mut [f64], keep: impl Fn(usize) -> f64) {
    let len = wr.len();
    let (vr, vi, wi) = (&vr[..len], &vi[..len], &mut wi[..len]);
    let (mut dr, mut di) = (0.0, 0.0);
    for i in 0..len {
        let (x, y) = (keep(i) * wr[i], keep(i) * wi[i]);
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
    for i in 0..len {
        if CPLX {
            wr[i] += alpha.re * vr[i] - alpha.im * vi[i];
            wi[i] += alpha.re * vi[i] + alpha.im * vr[i];
        } else {
            wr[i] += alpha.re * vr[i];
        }
    }
}

/// One column of zher2's rank-2 update c -= v w_j^H + w v_j^H, on its rows from..:
/// (cr, ci) the column, v and w on the same rows, (w_j, v_j) = (wjr, wji, vjr, vji)
/// their entries at the column's diagonal row `diag`, whose imaginary part is kept zero.
#[inline(always)]
fn her2_column<const CPLX: bool>(cr: &mut [f64], ci: &mut [f64], from: usize, diag: usize, (vr, vi): (&[f64], &[f64]), (wr, wi): (&[f64], &[f64]), (wjr, wji, vjr, vji): (f64, f64, f64, f64)) {
    let len = cr.len();
    let (vr, vi, wr, wi) = (&vr[..len], &vi[..len], &wr[..len], &wi[..len]);
    for i in from..len {
        if CPLX {
            cr[i] -= vr[i] * wjr + wr[i] * vjr + vi[i] * wji + wi[i] * vji;
        } else {
            cr[i] -= vr[i] * wjr + wr[i] * vjr;
        }
    }
    if CPLX {
        let ci = &mut ci[..len];
        for i in from..len {
            // the diagonal stays real; masked in the vector, not stored alone (a
            // narrow store under the next step's wide load would stall it)
            let off = if i == diag { 0.0 } else { 1.0 };
            ci[i] = off * (ci[i] - (vi[i] * wjr - vr[i] * wji + wi[i] * vjr - wr[i] * vji));
        }
    }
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
mod reflector_tests {
    use super::*;

    /// The eigenvectors as first written, one output entry at a time: Q formed column by
    /// column in complex arithmetic, then each entry of Q z a serial sum.
    fn vectors_entry_by_entry(h: &HermEigen) -> (Vec<f64>, Vec<f64>) {
        let (n, ld) = (h.n, h.ld);
        let mut q = vec![C::new(0.0, 0.0); n * n];
        for i in 0..n {
            q[i * n + i] = C::new(1.0, 0.0);
        }
        for k in (0..n.saturating_sub(1)).rev() {
            let t = h.tau[k];
            if t == C::new(0.0, 0.0) {
                continue;
            }
            let v = |i: usize| C::new(h.ar[k * ld + k + 1 + i], h.ai[k * ld + k + 1 + i]);
            for j in k + 1..n {
                let col = &mut q[j * n + k + 1..(j + 1) * n];
                let mut s = col[0];
                for (i, c) in col.iter().enumerate().skip(1) {
                    s += v(i).conj() * c;
                }
                let g = -t * s;
                col[0] += g;
                for (i, c) in col.iter_mut().enumerate().skip(1) {
                    *c += g * v(i);
                }
            }
        }
        let (mut vr, mut vi) = (vec![0.0; n * n], vec![0.0; n * n]);
        for (j, &p) in h.perm.iter().enumerate() {
            let zc = h.z.column(p);
            for i in 0..n {
                let mut s = C::new(0.0, 0.0);
                for (k, &zk) in zc.iter().enumerate() {
                    s += q[k * n + i] * zk;
                }
                vr[j * n + i] = s.re;
                vi[j * n + i] = s.im;
            }
        }
        (vr, vi)
    }

    /// The row-wise `form_q` and `Q Z` (sums side by side over the columns) do each
    /// entry's arithmetic in the order of the entry-by-entry definition: the same bits,
    /// for the padded sizes (n <= 12) and the plain ones, graded and with zero couplings.
    #[test]
    fn row_wise_vectors_are_the_entry_by_entry_ones_bit_for_bit() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for n in [1, 2, 3, 5, 8, 9, 12, 13, 20] {
            for graded in [false, true] {
                let scale = |i: usize| if graded { 10f64.powi((i % 4) as i32 * 3) } else { 1.0 };
                let (mut a, mut b) = (vec![0.0; n * n], vec![0.0; n * n]);
                for j in 0..n {
                    for i in j..n {
                        let zero = (i + 2 * j) % 5 == 3 && i != j;
                        let (x, y) = if zero { (0.0, 0.0) } else { (next() * scale(i) * scale(j), if i == j { 0.0 } else { next() * scale(i) * scale(j) }) };
                        a[j * n + i] = x;
                        a[i * n + j] = x;
                        b[j * n + i] = y;
                        b[i * n + j] = -y;
                    }
                }
                let mut h = HermEigen::new(n);
                let (mut vals, mut vr, mut vi) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n * n]);
                h.solve(&a, &b, &mut vals, Some((&mut vr, &mut vi))).unwrap();
                let (wr, wi) = vectors_entry_by_entry(&h);
                let same = |x: &[f64], y: &[f64]| x.iter().zip(y).all(|(u, v)| u.to_bits() == v.to_bits());
                assert!(same(&vr, &wr) && same(&vi, &wi), "n = {n}, graded = {graded}");
            }
        }
    }

    /// H = I - tau v v^H is unitary iff 2 Re(tau) = |tau|^2 |v|^2, and H^H (alpha, x) =
    /// (beta, 0): both to rounding, for ordinary columns and for columns so small that
    /// the squares of their entries are subnormal or 0 (the case a gear at nearly zero
    /// speed met: a reflector far from unitary corrupted a frequency by 6e-7).
    #[test]
    fn reflectors_are_unitary_at_every_scale() {
        let shape: [(f64, f64); 5] = [(0.3, -1.1), (-0.7, 0.2), (1.3, 0.9), (-0.05, 0.4), (0.6, -0.6)];
        for scale in [1.0, 1e-100, 1e-150, 1e-155, 1e-158, 1e-160, 1e-300] {
            for (alr, ali) in [(0.8, 0.0), (0.0, 0.0), (0.0, 0.5), (-2.0, 0.3), (1e-30, 0.0)] {
                let (alr, ali) = (alr * scale, ali * scale);
                let x: Vec<C> = shape.iter().map(|&(a, b)| C::new(a * scale, b * scale)).collect();
                let xx: f64 = x.iter().map(|z| z.re * z.re + z.im * z.im).sum();
                let rescaled = || x.iter().map(|z| (z.re * UP) * (z.re * UP) + (z.im * UP) * (z.im * UP)).sum::<f64>();
                let (beta, tau, sc, pre) = larfg(alr, ali, xx, rescaled).expect("a reflector");
                let v: Vec<C> = std::iter::once(C::new(1.0, 0.0)).chain(x.iter().map(|z| (*z * pre) * sc)).collect();
                let vv: f64 = v.iter().map(|z| z.norm_sqr()).sum();
                let unitary = (2.0 * tau.re - tau.norm_sqr() * vv).abs();
                assert!(unitary <= 8.0 * f64::EPSILON, "scale {scale:e}, alpha ({alr:e}, {ali:e}): 2 Re tau - |tau|^2 |v|^2 = {unitary:e}");
                // H^H y = y - conj(tau) v (v^H y), y = (alpha, x): (beta, 0, ..)
                let y: Vec<C> = std::iter::once(C::new(alr, ali)).chain(x.iter().copied()).collect();
                let vhy: C = v.iter().zip(&y).map(|(a, b)| a.conj() * b).sum();
                let norm = y.iter().map(|z| z.norm()).fold(0.0f64, f64::max);
                for (i, (vi, yi)) in v.iter().zip(&y).enumerate() {
                    let hy = yi - tau.conj() * vi * vhy;
                    let want = if i == 0 { C::new(beta, 0.0) } else { C::new(0.0, 0.0) };
                    assert!((hy - want).norm() <= 16.0 * f64::EPSILON * norm, "scale {scale:e}: entry {i} of H^H y is {hy}, want {want}");
                }
            }
        }
    }
}
