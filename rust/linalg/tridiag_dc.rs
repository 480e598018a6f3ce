//! Divide and conquer for the eigenvalues and eigenvectors of a symmetric tridiagonal
//! matrix (LAPACK `dstedc` with `compz = 'I'`, the algorithm of `dlaed0`..`dlaed4`:
//! Cuppen's splitting, Gu and Eisenstat's eigenvectors). Contract: the eigenvalues
//! ascending into d, the orthonormal eigenvectors of T into [`DivideConquer::z`]
//! (column j for d[j]); e destroyed. Used by [`crate::linalg::symmetric`] for the
//! vectors of the larger matrices, followed by one product with the Householder Q.
//!
//! The algorithm:
//! * T is scaled by a power of two (exact) to a largest |entry| near 1.
//! * Tears: T = diag(T1, T2) + |rho| v v^T with rho = e[m-1] at the middle row m,
//!   v = e_{m-1} + sign(rho) e_m, d[m-1] and d[m] each lowered by |rho|; recursively
//!   until the blocks have at most [`SMLSIZ`] rows. Each leaf is solved by the implicit
//!   QL/QR with its rotations applied to the identity ([`crate::linalg::steqr`]) and its
//!   eigenpairs sorted.
//! * Merge of two solved halves (Q1, D1), (Q2, D2): diag(Q1, Q2)^T T diag(Q1, Q2) =
//!   D + rho z z^T with z = (last row of Q1, sign(rho) first row of Q2) / sqrt(2) (unit)
//!   and rho = 2 |e[m-1]|. The poles are sorted, then deflated by `dlaed2`'s rules with
//!   tol = 8 eps max(|d|max, |z|max): a pole whose rho |z_i| <= tol is an eigenvalue
//!   with its column as it is; two poles whose Givens rotation (zeroing one z entry
//!   into the other) leaves an off-diagonal |t c s| <= tol are rotated (the two columns
//!   of Q with them) and the first is deflated. The kept poles are then at least 2 tol
//!   apart.
//! * The secular equation 1 + rho sum_i z_i^2 / (d_i - lambda) = 0 of the k kept poles
//!   ([`secular_root`]): root j lies in (d_j, d_{j+1}) (the last in (d_k, d_k + rho
//!   |z|^2]); its origin is the pole nearer to it (chosen by the sign of f at the
//!   middle of the interval), the unknown is tau = lambda - origin, and every
//!   d_i - lambda is formed as (d_i - origin) - tau, so the differences to the nearest
//!   poles keep full relative accuracy (never a division by zero: tau stays strictly
//!   inside a bracket that excludes the poles). Each step solves the two-pole rational
//!   model of f (the near pole on each side exact, the rest matched in value and slope,
//!   Bunch-Nielsen-Sorensen; the last root: one pole), falls back to Newton when the
//!   model points the wrong way and to bisection when it leaves the bracket, and stops
//!   at `dlaed4`'s test |f| <= eps (8 (phi - psi) + 2 + 3 |f| + |tau| f') or when the
//!   bracket cannot shrink; a root not found in [`DivideConquer::max_iter`] steps makes
//!   the whole solve fail (the caller then uses the QL/QR path).
//! * Gu-Eisenstat: z is recomputed from the roots (Lowner's formula,
//!   z_i^2 = -prod_j (d_i - lambda_j) / (rho prod_{j != i} (d_i - d_j)), as a product of
//!   positive ratios), so that the computed roots are the exact eigenvalues of a nearby
//!   D + rho z' z'^T, and the vectors u_j = (z'_i / (d_i - lambda_j))_i / norm are
//!   orthogonal to working precision.
//! * The merged eigenvectors diag(Q1, Q2) U as matrix products
//!   ([`crate::linalg::jacobi_gemm::panel`]): the kept columns are grouped by where they
//!   are non-zero (upper block only, both after a deflating rotation, lower only, as
//!   `dlaed3`), so the upper rows take the first two groups and the lower rows the last
//!   two: about half the flops of a dense product.
//!
//! All scratch is allocated once per size n ([`DivideConquer::new`]).

use crate::linalg::jacobi_gemm::{panel, Inner};
use crate::linalg::lanes::{all_finite, lanes_as_f64, lanes_as_f64_ref, Lane, ZERO};
use crate::linalg::lapack2::{pow2_scale, EPS};
use crate::linalg::qlqr::NotConverged;
use crate::linalg::steqr::{steqr, Apply};

/// Largest block solved by the QL/QR iteration (leaves of the tearing).
pub(crate) const SMLSIZ: usize = 24;

/// Workspace of the divide and conquer for one size n.
pub(crate) struct DivideConquer {
    n: usize,
    /// the eigenvectors of T (n x n, column-major, leading dimension n)
    z: Vec<f64>,
    /// one leaf's eigenvectors in 8-row lanes, and its d, e
    leaf: Vec<Lane>,
    ld: Vec<f64>,
    le: Vec<f64>,
    perm: Vec<usize>,
    /// a merge's z (by block column), and its poles and weights in sorted order with
    /// their columns
    zv: Vec<f64>,
    dd: Vec<f64>,
    zz: Vec<f64>,
    col: Vec<usize>,
    /// per block column: non-zero in the upper rows (1), the lower rows (2), or both
    mask: Vec<u8>,
    /// the kept poles, weights, columns; the deflated values and columns
    pl: Vec<f64>,
    w: Vec<f64>,
    kcol: Vec<usize>,
    dval: Vec<f64>,
    dcol: Vec<usize>,
    /// roots, the recomputed z, the differences d_i - lambda_j then U (k x k)
    lam: Vec<f64>,
    zhat: Vec<f64>,
    u: Vec<f64>,
    /// kept columns packed by group, the product, one packed panel of U
    qp: Vec<f64>,
    prod: Vec<f64>,
    bq: Vec<f64>,
    ord: Vec<usize>,
    /// the merged order (value, source column of `prod`)
    out: Vec<(f64, usize)>,
    /// the columns of z by their rows' support: (column, first row, last row + 1)
    support: Vec<(usize, usize, usize)>,
    /// the leaves (lo, hi) and the merges (lo, m, hi), children first
    leaves: Vec<(usize, usize)>,
    merges: Vec<(usize, usize, usize)>,
    /// most steps of the root finder for one root
    pub(crate) max_iter: usize,
}

impl DivideConquer {
    pub(crate) fn new(n: usize) -> Self {
        let lanes = SMLSIZ.div_ceil(8);
        let (mut leaves, mut merges) = (Vec::new(), Vec::new());
        if n > 0 {
            Self::schedule(0, n, &mut leaves, &mut merges);
        }
        DivideConquer {
            leaves,
            merges,
            support: Vec::with_capacity(n),
            n,
            z: vec![0.0; n * n],
            leaf: vec![ZERO; SMLSIZ * lanes],
            ld: vec![0.0; SMLSIZ],
            le: vec![0.0; SMLSIZ],
            perm: vec![0; n],
            zv: vec![0.0; n],
            dd: vec![0.0; n],
            zz: vec![0.0; n],
            col: vec![0; n],
            mask: vec![0; n],
            pl: Vec::with_capacity(n),
            w: Vec::with_capacity(n),
            kcol: Vec::with_capacity(n),
            dval: Vec::with_capacity(n),
            dcol: Vec::with_capacity(n),
            lam: vec![0.0; n],
            zhat: vec![0.0; n],
            u: vec![0.0; n * n],
            qp: vec![0.0; n * n],
            prod: vec![0.0; n * n],
            bq: vec![0.0; 4 * n],
            ord: Vec::with_capacity(n),
            out: Vec::with_capacity(n),
            max_iter: 200,
        }
    }

    /// The eigenvectors of the last successful [`DivideConquer::solve`] (n x n,
    /// column-major, column j for d[j]; tests: `SymEigen` reads the buffer itself).
    #[cfg(test)]
    pub(crate) fn z(&self) -> &[f64] {
        &self.z
    }

    /// The columns of [`DivideConquer::z`] with the rows where they are not zero,
    /// (column, first, last + 1), sorted by (first, last): a deflated column stays within
    /// its block of the tearing, so a product with z can skip the zero rows of groups
    /// of neighbouring columns.
    /// Returned with z itself.
    pub(crate) fn support(&mut self) -> (&[(usize, usize, usize)], &[f64]) {
        let n = self.n;
        self.support.clear();
        for j in 0..n {
            let col = &self.z[j * n..(j + 1) * n];
            let first = col.iter().position(|&x| x != 0.0).unwrap_or(0);
            let last = col.iter().rposition(|&x| x != 0.0).map_or(first, |l| l + 1);
            self.support.push((j, first, last));
        }
        self.support.sort_unstable_by_key(|&(j, f, l)| (f, l, j));
        (&self.support, &self.z)
    }

    /// Eigenvalues ascending into `d` and eigenvectors into [`DivideConquer::z`] of the
    /// tridiagonal (d, e[..n-1]); `e` (length >= n - 1) destroyed. `Err` when a leaf's
    /// QL/QR or a secular root did not converge, or a result is not finite (d and e
    /// are then garbage: the caller keeps a copy).
    #[inline(always)]
    pub(crate) fn solve<const F: bool>(&mut self, d: &mut [f64], e: &mut [f64]) -> Result<(), NotConverged> {
        let n = self.n;
        assert!(d.len() == n && e.len() + 1 >= n);
        self.z.fill(0.0);
        if n == 0 {
            return Ok(());
        }
        let anorm = d.iter().chain(&e[..n - 1]).fold(0.0f64, |a, &x| a.max(x.abs()));
        if anorm == 0.0 {
            for i in 0..n {
                self.z[i * n + i] = 1.0;
            }
            return Ok(());
        }
        let down = pow2_scale(anorm);
        d.iter_mut().for_each(|x| *x *= down);
        e[..n - 1].iter_mut().for_each(|x| *x *= down);
        // every tear first (each changes its own two rows), then the leaves, then the
        // merges children first (the schedule of `dlaed0`, without recursion so that the
        // leaves' QL/QR inlines into the caller's instruction set)
        for &(_, m, _) in &self.merges {
            let rho = e[m - 1].abs();
            d[m - 1] -= rho;
            d[m] -= rho;
        }
        for t in 0..self.leaves.len() {
            let (lo, hi) = self.leaves[t];
            self.leaf::<F>(d, e, lo, hi)?;
        }
        for t in 0..self.merges.len() {
            let (lo, m, hi) = self.merges[t];
            self.merge(d, lo, m, hi, e[m - 1])?;
        }
        let up = 1.0 / down;
        d.iter_mut().for_each(|x| *x *= up);
        if all_finite(d) && all_finite(&self.z) {
            Ok(())
        } else {
            Err(NotConverged)
        }
    }

    /// The tearing of rows lo..hi: halves until at most [`SMLSIZ`] rows; leaves in order,
    /// merges (lo, m, hi) children first.
    fn schedule(lo: usize, hi: usize, leaves: &mut Vec<(usize, usize)>, merges: &mut Vec<(usize, usize, usize)>) {
        if hi - lo <= SMLSIZ {
            leaves.push((lo, hi));
            return;
        }
        let m = lo + (hi - lo) / 2;
        Self::schedule(lo, m, leaves, merges);
        Self::schedule(m, hi, leaves, merges);
        merges.push((lo, m, hi));
    }

    /// A leaf: QL/QR with the rotations applied to the identity, eigenpairs sorted
    /// ascending into d[lo..hi] and the diagonal block of z.
    #[inline(always)]
    fn leaf<const F: bool>(&mut self, d: &mut [f64], e: &[f64], lo: usize, hi: usize) -> Result<(), NotConverged> {
        let (n, m) = (self.n, hi - lo);
        let lanes = m.div_ceil(8);
        let leaf = &mut self.leaf[..m * lanes];
        leaf.fill(ZERO);
        let lf = lanes_as_f64(leaf);
        for i in 0..m {
            lf[i * lanes * 8 + i] = 1.0;
        }
        let (ld, le) = (&mut self.ld[..m], &mut self.le[..m]);
        ld.copy_from_slice(&d[lo..hi]);
        le[..m - 1].copy_from_slice(&e[lo..hi - 1]);
        le[m - 1] = 0.0;
        steqr(m, ld, le, &mut Apply::<F>::new(leaf, lanes))?;
        let perm = &mut self.perm[..m];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        perm.sort_unstable_by(|&x, &y| ld[x].total_cmp(&ld[y]).then(x.cmp(&y)));
        let lf = lanes_as_f64_ref(leaf);
        for (c, &p) in perm.iter().enumerate() {
            d[lo + c] = ld[p];
            self.z[(lo + c) * n + lo..(lo + c) * n + hi].copy_from_slice(&lf[p * lanes * 8..p * lanes * 8 + m]);
        }
        Ok(())
    }

    /// Merges the solved blocks lo..m and m..hi torn at e[m-1] = `rho` (see the module
    /// doc): d[lo..hi] and the block lo..hi of z become the merged eigenpairs, ascending.
    #[inline(always)]
    fn merge(&mut self, d: &mut [f64], lo: usize, m: usize, hi: usize, rho: f64) -> Result<(), NotConverged> {
        let (n, nb, n1) = (self.n, hi - lo, m - lo);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let sgn = if rho < 0.0 { -s } else { s };
        for c in 0..nb {
            let at = (lo + c) * n;
            self.zv[c] = if c < n1 { s * self.z[at + m - 1] } else { sgn * self.z[at + m] };
            self.mask[c] = if c < n1 { 1 } else { 2 };
        }
        let rho = 2.0 * rho.abs();
        // the two sorted halves merged (stable: ties keep the upper half first)
        {
            let (mut i, mut j) = (0, n1);
            for t in 0..nb {
                let c = if j >= nb || (i < n1 && d[lo + i] <= d[lo + j]) {
                    i += 1;
                    i - 1
                } else {
                    j += 1;
                    j - 1
                };
                self.col[t] = c;
                self.dd[t] = d[lo + c];
                self.zz[t] = self.zv[c];
            }
        }
        let dmax = self.dd[0].abs().max(self.dd[nb - 1].abs());
        let zmax = self.zz[..nb].iter().fold(0.0f64, |a, &x| a.max(x.abs()));
        let tol = 8.0 * EPS * dmax.max(zmax);
        self.pl.clear();
        self.w.clear();
        self.kcol.clear();
        self.dval.clear();
        self.dcol.clear();
        if rho * zmax <= tol {
            // everything deflates: the sorted union of the halves
            self.dval.extend_from_slice(&self.dd[..nb]);
            self.dcol.extend_from_slice(&self.col[..nb]);
        } else {
            self.deflate(lo, nb, rho, tol);
        }
        let k = self.pl.len();
        self.secular(rho)?;
        self.product(lo, nb, n1, k);
        // merged order: the roots and the deflated values, sorted (stable); the deflated
        // columns join the product's columns
        for (t, &c) in self.dcol.iter().enumerate() {
            let from = (lo + c) * n + lo;
            self.prod[(k + t) * nb..(k + t + 1) * nb].copy_from_slice(&self.z[from..from + nb]);
        }
        self.out.clear();
        self.out.extend(self.lam[..k].iter().copied().zip(0..k));
        self.out.extend(self.dval.iter().copied().zip(k..nb));
        self.out.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        for (c, &(v, src)) in self.out.iter().enumerate() {
            d[lo + c] = v;
            let to = (lo + c) * n + lo;
            self.z[to..to + nb].copy_from_slice(&self.prod[src * nb..(src + 1) * nb]);
        }
        Ok(())
    }

    /// `dlaed2`'s deflation over the sorted poles `dd`, `zz` (columns `col`): fills the
    /// kept (pl, w, kcol) and deflated (dval, dcol) lists; close pairs are rotated in
    /// z's block columns (and their masks joined).
    #[inline(always)]
    fn deflate(&mut self, lo: usize, nb: usize, rho: f64, tol: f64) {
        let n = self.n;
        let mut pj: Option<usize> = None;
        for nj in 0..nb {
            if rho * self.zz[nj].abs() <= tol {
                self.dval.push(self.dd[nj]);
                self.dcol.push(self.col[nj]);
                continue;
            }
            let Some(p) = pj else {
                pj = Some(nj);
                continue;
            };
            let (s0, c0) = (self.zz[p], self.zz[nj]);
            let tau = c0.hypot(s0);
            let t = self.dd[nj] - self.dd[p];
            let (c, s) = (c0 / tau, -s0 / tau);
            if (t * c * s).abs() <= tol {
                self.zz[nj] = tau;
                self.zz[p] = 0.0;
                let (cp, cn) = (self.col[p], self.col[nj]);
                let (xa, ya) = ((lo + cp) * n + lo, (lo + cn) * n + lo);
                for r in 0..nb {
                    let (x, y) = (self.z[xa + r], self.z[ya + r]);
                    self.z[xa + r] = c * x + s * y;
                    self.z[ya + r] = c * y - s * x;
                }
                let joined = self.mask[cp] | self.mask[cn];
                self.mask[cp] = joined;
                self.mask[cn] = joined;
                let (dp, dn) = (self.dd[p], self.dd[nj]);
                self.dd[p] = dp * c * c + dn * s * s;
                self.dd[nj] = dp * s * s + dn * c * c;
                self.dval.push(self.dd[p]);
                self.dcol.push(cp);
            } else {
                self.pl.push(self.dd[p]);
                self.w.push(self.zz[p]);
                self.kcol.push(self.col[p]);
            }
            pj = Some(nj);
        }
        if let Some(p) = pj {
            self.pl.push(self.dd[p]);
            self.w.push(self.zz[p]);
            self.kcol.push(self.col[p]);
        }
    }

    /// The k roots into `lam`, and U (k x k, column j the unit eigenvector of
    /// diag(pl) + rho w' w'^T for lam[j], w' recomputed by Gu-Eisenstat) into `u`.
    #[inline(always)]
    fn secular(&mut self, rho: f64) -> Result<(), NotConverged> {
        let k = self.pl.len();
        if k == 0 {
            return Ok(());
        }
        if k == 1 {
            self.lam[0] = self.pl[0] + rho * self.w[0] * self.w[0];
            self.u[0] = 1.0;
            return Ok(());
        }
        let u = &mut self.u[..k * k];
        for j in 0..k {
            self.lam[j] = secular_root(j, &self.pl, &self.w, rho, &mut u[j * k..(j + 1) * k], self.max_iter).ok_or(NotConverged)?;
        }
        // Lowner: z_i^2 = (-(d_i - lambda_i) / rho) prod_{j != i} (d_i - lambda_j) / (d_i - d_j),
        // every factor positive by the interlacing
        for i in 0..k {
            let mut p = -u[i * k + i] / rho;
            for j in 0..k {
                if j != i {
                    p *= u[j * k + i] / (self.pl[i] - self.pl[j]);
                }
            }
            self.zhat[i] = p.sqrt().copysign(self.w[i]);
        }
        for j in 0..k {
            let col = &mut u[j * k..(j + 1) * k];
            for (x, &z) in col.iter_mut().zip(&self.zhat[..k]) {
                *x = z / *x;
            }
            let norm = col.iter().map(|x| x * x).sum::<f64>().sqrt();
            col.iter_mut().for_each(|x| *x /= norm);
        }
        Ok(())
    }

    /// The merged vectors of the k roots: diag(Q1, Q2) restricted to the kept columns,
    /// times U, into the first k columns of `prod` (nb rows each). The kept columns are
    /// packed by group (upper only, both, lower only) so that the upper rows take the
    /// first two groups and the lower rows the last two.
    #[inline(always)]
    fn product(&mut self, lo: usize, nb: usize, n1: usize, k: usize) {
        let n = self.n;
        self.ord.clear();
        for g in [1u8, 3, 2] {
            self.ord.extend((0..k).filter(|&i| self.mask[self.kcol[i]] == g));
        }
        let k1 = self.ord.iter().filter(|&&i| self.mask[self.kcol[i]] == 1).count();
        let k12 = k1 + self.ord.iter().filter(|&&i| self.mask[self.kcol[i]] == 3).count();
        for (p, &i) in self.ord.iter().enumerate() {
            let from = (lo + self.kcol[i]) * n + lo;
            self.qp[p * nb..(p + 1) * nb].copy_from_slice(&self.z[from..from + nb]);
        }
        let mut j0 = 0;
        while j0 < k {
            let nc = (k - j0).min(4);
            for (p, &i) in self.ord.iter().enumerate() {
                for c in 0..4 {
                    self.bq[4 * p + c] = if c < nc { self.u[(j0 + c) * k + i] } else { 0.0 };
                }
            }
            let out = &mut self.prod[j0 * nb..];
            panel(out, nb, nc, 0, n1, &self.qp, nb, &self.bq, Inner::Range(0, k12), true);
            panel(out, nb, nc, n1, nb, &self.qp, nb, &self.bq, Inner::Range(k1, k), true);
            j0 += 4;
        }
    }
}

/// Root j (0-based, of k = d.len() >= 2) of 1 + rho sum_i w_i^2 / (d_i - lambda) = 0,
/// d ascending with distinct entries, rho > 0, every w_i != 0: lambda_j in (d_j, d_{j+1})
/// (the last in (d_{k-1}, d_{k-1} + rho |w|^2]); `delta[i]` = d_i - lambda_j, formed from
/// the nearer pole (see the module doc). `None` when not converged in `max_iter` steps.
#[inline(always)]
pub(crate) fn secular_root(j: usize, d: &[f64], w: &[f64], rho: f64, delta: &mut [f64], max_iter: usize) -> Option<f64> {
    let k = d.len();
    let last = j + 1 == k;
    // f and its pieces at tau from the origin o: delta_i = (d_i - d_o) - tau
    let eval = |o: usize, tau: f64, delta: &mut [f64]| evaluate(j, d, w, rho, d[o], tau, delta);
    // origin and bracket (lo, hi) of tau, f(lo) < 0 <= f(hi); the evaluation at the
    // middle serves as the first step's when its origin is kept
    let (o, mut lo, mut hi, mut tau);
    let mut at = None;
    if last {
        let wsum: f64 = w.iter().map(|x| x * x).sum();
        (o, lo, hi) = (j, 0.0, rho * wsum);
        tau = 0.5 * hi;
    } else {
        let half = 0.5 * (d[j + 1] - d[j]);
        let mid = eval(j, half, delta);
        if mid.0 >= 0.0 {
            (o, lo, hi, tau) = (j, 0.0, half, half);
            at = Some(mid);
        } else {
            (o, lo, hi, tau) = (j + 1, -half, 0.0, -half);
        }
    }
    for _ in 0..max_iter {
        let (f, psi, dpsi, phi, dphi) = at.take().unwrap_or_else(|| eval(o, tau, delta));
        let df = dpsi + dphi;
        let err = 8.0 * (phi - psi) + 2.0 + 3.0 * f.abs() + tau.abs() * df;
        if f.abs() <= EPS * err {
            return Some(d[o] + tau);
        }
        if f > 0.0 {
            hi = tau;
        } else {
            lo = tau;
        }
        // the rational model: the near poles exact, the rest matched in value and slope
        let da = delta[j];
        let q = dpsi * da * da;
        let mut eta = if last {
            let c = f - dpsi * da;
            if c > 0.0 {
                da + q / c
            } else {
                f64::NAN
            }
        } else {
            let db = delta[j + 1];
            let s = dphi * db * db;
            let c = f - dpsi * da - dphi * db;
            let a = c * (da + db) + q + s;
            let b = c * da * db + q * db + s * da;
            let disc = (a * a - 4.0 * b * c).abs().sqrt();
            if c == 0.0 {
                b / a
            } else if a <= 0.0 {
                (a - disc) / (2.0 * c)
            } else {
                2.0 * b / (a + disc)
            }
        };
        // f increases with tau: a step against -f is Newton's instead
        if !(eta * f < 0.0) {
            eta = -f / df;
        }
        let mut next = tau + eta;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if !(next > lo && next < hi) || next == tau {
            // the bracket holds no float strictly inside, or the step is below tau's ulp
            eval(o, tau, delta);
            return Some(d[o] + tau);
        }
        tau = next;
    }
    None
}

/// sum_i w_i^2 / delta_i and sum_i (w_i / delta_i)^2 with delta_i = (d_i - origin) - tau
/// stored, four partial sums (the divisions vectorize).
#[inline(always)]
fn terms(d: &[f64], w: &[f64], origin: f64, tau: f64, delta: &mut [f64]) -> (f64, f64) {
    let (mut s, mut ds) = ([0.0f64; 4], [0.0f64; 4]);
    let (dc, wc) = (d.chunks_exact(4), w.chunks_exact(4));
    let (dr, wr) = (dc.remainder(), wc.remainder());
    let mut out = delta.chunks_exact_mut(4);
    for ((dq, wq), oq) in dc.zip(wc).zip(&mut out) {
        for l in 0..4 {
            let di = (dq[l] - origin) - tau;
            oq[l] = di;
            let t = wq[l] / di;
            s[l] += wq[l] * t;
            ds[l] += t * t;
        }
    }
    let (mut s1, mut ds1) = ((s[0] + s[1]) + (s[2] + s[3]), (ds[0] + ds[1]) + (ds[2] + ds[3]));
    for ((&x, &wi), o) in dr.iter().zip(wr).zip(out.into_remainder()) {
        let di = (x - origin) - tau;
        *o = di;
        let t = wi / di;
        s1 += wi * t;
        ds1 += t * t;
    }
    (s1, ds1)
}

/// f = 1 + psi + phi at tau from `origin` (psi: the poles 0..=j, phi: the others), with
/// the slopes dpsi, dphi; delta_i = (d_i - origin) - tau stored.
#[inline(always)]
fn evaluate(j: usize, d: &[f64], w: &[f64], rho: f64, origin: f64, tau: f64, delta: &mut [f64]) -> (f64, f64, f64, f64, f64) {
    let (psi, dpsi) = terms(&d[..=j], &w[..=j], origin, tau, &mut delta[..=j]);
    let (phi, dphi) = terms(&d[j + 1..], &w[j + 1..], origin, tau, &mut delta[j + 1..]);
    let (psi, dpsi, phi, dphi) = (rho * psi, rho * dpsi, rho * phi, rho * dphi);
    (1.0 + psi + phi, psi, dpsi, phi, dphi)
}
