//! Eigenvectors of a symmetric tridiagonal matrix for given eigenvalues by inverse
//! iteration: LAPACK `dstein`'s algorithm and contract (orthonormal vectors, residual
//! and orthogonality at round-off), for the few lowest modes a study asks for.
//!
//! For each eigenvalue w_j (ascending): T - w_j I is factored by Gaussian elimination
//! with partial pivoting (`dlagtf`, on T normalized by a power of two to ||T||_1 ~ 1);
//! from a pseudo-random start the system is solved (`dlagts` with job = -1: pivots
//! below eps max|U| perturbed to it, as in EISPACK's `tinvit`) up to [`MAXITS`] times, the
//! iterate rescaled each time, until its largest entry has grown past
//! `sqrt(0.1 / n)` on [`EXTRA`] + 1 solves. Eigenvalues closer than `pertol = 10 eps
//! |w_j|` are first separated by that much (so exactly repeated eigenvalues, the
//! degenerate pairs of tuned gears, factor differently). A cluster is a chain of
//! consecutive eigenvalues within `ortol = 1e-3 ||T||_1`; vectors outside a cluster are
//! orthogonal to round-off over the gap (at least 1e-3 ||T||). The start vectors come
//! from a fixed-seed generator reset on every call: the result depends on the input only.
//!
//! Lanes, then re-orthogonalization: the factorizations and solves of [`LANES`]
//! eigenvalues run together, one per SIMD lane (the same recurrences, pivots chosen per
//! lane by selects: each lane's iterate is bit for bit the one a single-vector loop
//! computes), without `dstein`'s Gram-Schmidt inside the iteration, which would chain the
//! vectors of a cluster one after the other (the lowest eigenvalues of a gear are all one
//! cluster: they are below 1e-6 ||T||). Each converged iterate, normalized, is then
//! orthogonalized against the cluster's earlier vectors by classical Gram-Schmidt, twice
//! when the first pass removes more than 1 - 1/sqrt(2) of it ("twice is enough"). It is kept when at least [`KEEP`] of its norm survives: an inverse
//! iterate's component along eigenvector u_i is at most its residual over |lambda_i -
//! w_j|, so the orthogonalized vector's residual is within about 1 / KEEP (times the
//! iterates' own) of round-off and its orthogonality at round-off. When less than
//! [`KEEP`] survives (often, not always, in a degenerate pair: two independent iterates
//! span the eigenspace at a random angle, so the second keeps a random part of its
//! norm), or when its lane did not converge, the vector is computed again by `dstein`'s
//! own loop: Gram-Schmidt against the cluster's earlier vectors after every solve, from
//! the same start.
//!
//! A vector that does not converge is reported ([`NotConverged`]); the callers then
//! fall back to a solver that computes every vector (QL/QR or the factored path).

use crate::linalg::lapack2::EPS;
use crate::linalg::stein_lanes::{factor_lanes, solve_lanes, Lanes, LANES, ZERO};
use crate::linalg::qlqr::NotConverged;

/// Solves per vector (LAPACK's MAXITS).
const MAXITS: usize = 5;
/// Extra solves after the growth criterion is met (LAPACK's EXTRA).
const EXTRA: usize = 2;
/// Relative width of a cluster re-orthogonalized by Gram-Schmidt (dstein's 1e-3).
const ORTOL: f64 = 1e-3;
/// The part of a normalized lane iterate's norm that must survive its re-orthogonalization
/// for it to be kept (see the module doc); below it the vector is computed again.
const KEEP: f64 = 0.5;

/// A Gram-Schmidt pass that leaves at least this part of the norm needs no second pass
/// (Daniel, Gragg, Kaufman and Stewart's criterion, 1 / sqrt(2)); otherwise one more.
const ONE_PASS: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// Reusable buffers of inverse iteration for tridiagonal matrices of size n.
pub(crate) struct Stein {
    n: usize,
    /// T normalized by a power of two (exact): diagonal, off-diagonal
    td: Vec<f64>,
    te: Vec<f64>,
    /// the LU factors of T - w I: 1 / U's diagonal (tiny pivots perturbed), U's first and
    /// second superdiagonal, L's multipliers, the pivots
    r: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    piv: Vec<bool>,
    x: Vec<f64>,
    /// the same factors for [`LANES`] shifts (row-major: one lane per shift), the iterates
    lr: Vec<Lanes>,
    lb: Vec<Lanes>,
    lc: Vec<Lanes>,
    ld: Vec<Lanes>,
    lpiv: Vec<[bool; LANES]>,
    lx: Vec<Lanes>,
    /// per vector of a call: its shift, its cluster's first vector, its start (n each), its
    /// lane iterate (n each) and whether that converged
    shift: Vec<f64>,
    first: Vec<usize>,
    start: Vec<f64>,
    iterate: Vec<f64>,
    converged: Vec<bool>,
    /// the projections of one Gram-Schmidt pass
    dots: Vec<f64>,
    /// vectors computed again by the single-vector loop in the last call
    redone: usize,
    /// every vector by the single-vector loop (`dstein` itself; the tests' reference)
    pub(crate) sequential: bool,
}

#[cfg(test)]
impl Stein {
    /// [`Stein::factor`] of T (`diag`, `off`, unscaled) - lambda I: (1 / U's diagonal, U's
    /// superdiagonals, L's multipliers, pivots, |u_nn|), for the lanes' tests.
    #[allow(clippy::type_complexity)]
    pub(crate) fn scalar_factors(&mut self, diag: &[f64], off: &[f64], lambda: f64) -> ([Vec<f64>; 4], Vec<bool>, f64) {
        self.td.copy_from_slice(diag);
        self.te[..self.n - 1].copy_from_slice(off);
        let last = self.factor(lambda);
        ([self.r.clone(), self.b.clone(), self.c.clone(), self.d.clone()], self.piv.clone(), last)
    }

    /// [`Stein::solve`] of `x` with the factors of the last [`Stein::scalar_factors`].
    pub(crate) fn scalar_solve(&mut self, x: &[f64]) -> Vec<f64> {
        self.x.copy_from_slice(x);
        self.solve();
        self.x.clone()
    }
}

impl Stein {
    pub(crate) fn new(n: usize) -> Self {
        let z = || vec![0.0; n];
        let lz = || vec![ZERO; n];
        Stein {
            n,
            td: z(),
            te: z(),
            r: z(),
            b: z(),
            c: z(),
            d: z(),
            piv: vec![false; n],
            x: z(),
            lr: lz(),
            lb: lz(),
            lc: lz(),
            ld: lz(),
            lpiv: vec![[false; LANES]; n],
            lx: lz(),
            shift: Vec::new(),
            first: Vec::new(),
            start: Vec::new(),
            iterate: Vec::new(),
            converged: Vec::new(),
            dots: Vec::new(),
            redone: 0,
            sequential: false,
        }
    }

    /// How many vectors of the last [`Stein::vectors`] call were computed again by the
    /// single-vector loop (their lane iterate not converged or not kept).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) fn redone(&self) -> usize {
        self.redone
    }

    /// The orthonormal eigenvectors of the tridiagonal (`diag` n, `off` n-1 entries at
    /// least) for the ascending eigenvalues `w`: vector j into `z[j * ld..j * ld + n]`
    /// (`ld` >= n; rows n..ld are left alone). Sign: the largest |entry| positive.
    pub(crate) fn vectors(&mut self, diag: &[f64], off: &[f64], w: &[f64], z: &mut [f64], ld: usize) -> Result<(), NotConverged> {
        let n = self.n;
        assert!(diag.len() >= n && off.len() + 1 >= n && z.len() >= w.len() * ld && ld >= n);
        self.redone = 0;
        if n == 0 {
            return Ok(());
        }
        if n == 1 {
            for j in 0..w.len() {
                z[j * ld] = 1.0;
            }
            return Ok(());
        }
        let mut onenrm = (diag[0].abs() + off[0].abs()).max(diag[n - 1].abs() + off[n - 2].abs());
        for i in 1..n - 1 {
            onenrm = onenrm.max(diag[i].abs() + off[i - 1].abs() + off[i].abs());
        }
        if onenrm == 0.0 || !onenrm.is_finite() {
            // T = 0: any orthonormal basis, the unit vectors (not finite: no vectors)
            for j in 0..w.len() {
                z[j * ld..j * ld + n].fill(0.0);
                z[j * ld + j.min(n - 1)] = 1.0;
            }
            return if onenrm == 0.0 { Ok(()) } else { Err(NotConverged) };
        }
        // ||T||_1 near 1 (a power of two: exact), so that no scaled iterate can overflow
        let down = crate::linalg::lapack2::pow2_scale(onenrm);
        for i in 0..n {
            self.td[i] = diag[i] * down;
            self.te[i] = if i + 1 < n { off[i] * down } else { 0.0 };
        }
        let onenrm = onenrm * down;
        let ortol = ORTOL * onenrm;
        // the shifts (separated by pertol), the clusters and the start vectors, in order
        let k = w.len();
        if self.start.len() < k * n {
            // the generator's stream is the same on every call: drawn once, kept
            let mut rng = Uniform::new();
            self.start.clear();
            self.start.extend((0..k * n).map(|_| rng.next()));
        }
        let (mut xjm, mut first) = (0.0, 0);
        self.shift.clear();
        self.first.clear();
        for (j, &wj) in w.iter().enumerate() {
            let mut xj = wj * down;
            if j > 0 {
                let pertol = 10.0 * (EPS * xj).abs();
                if xj - xjm < pertol {
                    xj = xjm + pertol;
                }
                if (xj - xjm).abs() > ortol {
                    first = j;
                }
            }
            self.shift.push(xj);
            self.first.push(first);
            xjm = xj;
        }
        self.iterate.resize(k * n, 0.0);
        self.converged.clear();
        self.converged.resize(k, false);
        if dispatch(self, onenrm, z, ld) {
            Ok(())
        } else {
            Err(NotConverged)
        }
    }

    /// The lane iterations, then each vector orthogonalized or computed again, into `z`;
    /// false if a vector did not converge.
    #[inline(always)]
    fn iterate_all(&mut self, onenrm: f64, z: &mut [f64], ld: usize) -> bool {
        run_lanes(self, onenrm);
        let mut ok = true;
        for j in 0..self.shift.len() {
            if self.sequential || !(self.converged[j] && self.orthogonalize(j, z, ld)) {
                self.redone += 1;
                ok &= self.single(j, onenrm, z, ld);
            }
            self.store(j, z, ld);
        }
        ok
    }

    /// Lane iterate j, normalized, into `x` and orthogonalized against the earlier vectors
    /// of its cluster in `z` by classical Gram-Schmidt (all the projections of one pass
    /// from the same `x`: independent dot products), a second pass when the first removed
    /// more than [`ONE_PASS`] of it ("twice is enough"): true when at least [`KEEP`] of it
    /// is left.
    #[inline(always)]
    fn orthogonalize(&mut self, j: usize, z: &[f64], ld: usize) -> bool {
        let n = self.n;
        let (x, dots) = (&mut self.x[..n], &mut self.dots);
        x.copy_from_slice(&self.iterate[j * n..(j + 1) * n]);
        let norm = dot4(x, x).sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            return false;
        }
        x.iter_mut().for_each(|v| *v /= norm);
        let earlier = self.first[j]..j;
        let mut left = 1.0;
        for _ in 0..2 {
            dots.clear();
            dots.extend(earlier.clone().map(|i| dot4(x, &z[i * ld..i * ld + n])));
            for (i, &dot) in earlier.clone().zip(dots.iter()) {
                x.iter_mut().zip(&z[i * ld..i * ld + n]).for_each(|(a, &b)| *a -= dot * b);
            }
            let after = dot4(x, x).sqrt();
            if after >= ONE_PASS * left {
                return after >= KEEP;
            }
            left = after;
        }
        left >= KEEP
    }

    /// `dstein`'s loop for vector j alone, into `x`: from its start, up to [`MAXITS`]
    /// solves, each followed by modified Gram-Schmidt against the earlier vectors of its
    /// cluster in `z`. False when it did not converge.
    #[inline(always)]
    fn single(&mut self, j: usize, onenrm: f64, z: &[f64], ld: usize) -> bool {
        let n = self.n;
        let dtpcrt = (0.1 / n as f64).sqrt();
        self.x.copy_from_slice(&self.start[j * n..(j + 1) * n]);
        let last = self.factor(self.shift[j]);
        let mut checks = 0;
        for _ in 0..MAXITS {
            let sum: f64 = self.x.iter().map(|v| v.abs()).sum();
            let scl = n as f64 * onenrm * EPS.max(last) / if sum > 0.0 { sum } else { 1.0 };
            self.x.iter_mut().for_each(|v| *v *= scl);
            self.solve();
            for i in self.first[j]..j {
                let zi = &z[i * ld..i * ld + n];
                let dot = dot4(&self.x, zi);
                self.x.iter_mut().zip(zi).for_each(|(a, &b)| *a -= dot * b);
            }
            let big = self.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if !big.is_finite() {
                return false;
            }
            if big < dtpcrt {
                continue;
            }
            checks += 1;
            if checks > EXTRA {
                return true;
            }
        }
        false
    }

    /// `x` normalized, the largest |entry| made positive, into column j of `z`.
    #[inline(always)]
    fn store(&self, j: usize, z: &mut [f64], ld: usize) {
        let n = self.n;
        let norm = dot4(&self.x, &self.x).sqrt();
        let jmax = self.x.iter().enumerate().fold((0, -1.0), |(k, m), (i, v)| if v.abs() > m { (i, v.abs()) } else { (k, m) }).0;
        let scl = if norm > 0.0 && norm.is_finite() { 1.0 / norm } else { 0.0 };
        let scl = if self.x[jmax] < 0.0 { -scl } else { scl };
        for (o, &v) in z[j * ld..j * ld + n].iter_mut().zip(&self.x) {
            *o = v * scl;
        }
    }

    /// LU of T - lambda I with partial pivoting (`dlagtf`'s choice: the row of the
    /// larger entry relative to its row's scale, compared without divisions), then each
    /// pivot of |u| below tol = eps max|U| replaced by tol (its sign kept; the
    /// perturbation of `dlagts` with job = -1, applied once per factorization) and
    /// inverted. Returns |u_nn| (of the unperturbed factor).
    #[inline(always)]
    fn factor(&mut self, lambda: f64) -> f64 {
        let n = self.n;
        let (td, te) = (&self.td, &self.te);
        let (a, b, c, d, piv) = (&mut self.r, &mut self.b, &mut self.c, &mut self.d, &mut self.piv);
        a[0] = td[0] - lambda;
        b[..n - 1].copy_from_slice(&te[..n - 1]);
        c[..n - 1].copy_from_slice(&te[..n - 1]);
        d.fill(0.0);
        let mut scale1 = a[0].abs() + b[0].abs();
        for k in 0..n - 1 {
            a[k + 1] = td[k + 1] - lambda;
            let scale2 = c[k].abs() + a[k + 1].abs() + if k + 2 < n { b[k + 1].abs() } else { 0.0 };
            // |c| / scale2 > |a| / scale1 (dlagtf's piv2 > piv1), with c != 0
            let swap = c[k] != 0.0 && c[k].abs() * scale1 > a[k].abs() * scale2;
            piv[k] = swap;
            if !swap {
                scale1 = scale2;
                if c[k] != 0.0 {
                    c[k] /= a[k];
                    a[k + 1] -= c[k] * b[k];
                }
            } else {
                let mult = a[k] / c[k];
                a[k] = c[k];
                let temp = a[k + 1];
                a[k + 1] = b[k] - mult * temp;
                if k + 2 < n {
                    d[k] = b[k + 1];
                    b[k + 1] = -mult * d[k];
                }
                b[k] = temp;
                c[k] = mult;
            }
        }
        let last = a[n - 1].abs();
        let mut t = 0.0f64;
        for k in 0..n {
            t = t.max(a[k].abs()).max(b[k].abs()).max(d[k].abs());
        }
        let tol = if t * EPS > 0.0 { t * EPS } else { EPS };
        for x in a.iter_mut() {
            let u = if x.abs() < tol { tol.copysign(*x) } else { *x };
            *x = 1.0 / u;
        }
        last
    }

    /// x <- (T - lambda I)^-1 x from the factors (`dlagts`, job = -1).
    #[inline(always)]
    fn solve(&mut self) {
        let n = self.n;
        let (r, b, c, d, piv, y) = (&self.r, &self.b[..n], &self.c[..n], &self.d[..n], &self.piv[..n], &mut self.x[..n]);
        for k in 1..n {
            let (p, q) = (y[k - 1], y[k]);
            let (lo, hi) = if piv[k - 1] { (q, p - c[k - 1] * q) } else { (p, q - c[k - 1] * p) };
            y[k - 1] = lo;
            y[k] = hi;
        }
        let (mut y1, mut y2) = (0.0, 0.0);
        for k in (0..n).rev() {
            let v = (y[k] - b[k] * y1 - d[k] * y2) * r[k];
            y[k] = v;
            (y1, y2) = (v, y1);
        }
    }
}

/// [`Stein::iterate_all`] compiled for the CPU's instruction set (no FMA: each lane's
/// arithmetic is that of [`Stein::factor`] and [`Stein::solve`], and the results do not
/// depend on the CPU).
fn dispatch(s: &mut Stein, onenrm: f64, z: &mut [f64], ld: usize) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the feature was detected at run time.
            return unsafe { iterate_avx512(s, onenrm, z, ld) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the feature was detected at run time.
            return unsafe { iterate_avx2(s, onenrm, z, ld) };
        }
    }
    s.iterate_all(onenrm, z, ld)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2")]
unsafe fn iterate_avx512(s: &mut Stein, onenrm: f64, z: &mut [f64], ld: usize) -> bool {
    s.iterate_all(onenrm, z, ld)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn iterate_avx2(s: &mut Stein, onenrm: f64, z: &mut [f64], ld: usize) -> bool {
    s.iterate_all(onenrm, z, ld)
}

/// For each group of [`LANES`] shifts: the factorizations, then `dstein`'s iteration
/// without Gram-Schmidt, one vector per lane; a lane's iterate is copied out (and
/// `converged` set) as soon as it meets the growth criterion [`EXTRA`] + 1 times. The
/// lanes past the last vector iterate zeros and are ignored.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // one index per lane, across several arrays
fn run_lanes(s: &mut Stein, onenrm: f64) {
    let (n, k) = (s.n, s.shift.len());
    let dtpcrt = (0.1 / n as f64).sqrt();
    for g in (0..k).step_by(LANES) {
        let m = (k - g).min(LANES);
        let lambda: [f64; LANES] = std::array::from_fn(|l| s.shift[g + l.min(m - 1)]);
        let last = factor_lanes(n, &s.td, &s.te, lambda, (&mut s.lr, &mut s.lb, &mut s.lc, &mut s.ld, &mut s.lpiv));
        for (i, x) in s.lx.iter_mut().enumerate() {
            x.0 = std::array::from_fn(|l| if l < m { s.start[(g + l) * n + i] } else { 0.0 });
        }
        let mut active: [bool; LANES] = std::array::from_fn(|l| l < m);
        let mut checks = [0usize; LANES];
        let scale: [f64; LANES] = std::array::from_fn(|l| n as f64 * onenrm * EPS.max(last[l]));
        for _ in 0..MAXITS {
            if !active.iter().any(|&a| a) {
                break;
            }
            let mut sum = [0.0f64; LANES];
            for x in s.lx.iter() {
                for l in 0..LANES {
                    sum[l] += x.0[l].abs();
                }
            }
            let scl: [f64; LANES] = std::array::from_fn(|l| scale[l] / if sum[l] > 0.0 { sum[l] } else { 1.0 });
            for x in s.lx.iter_mut() {
                for l in 0..LANES {
                    x.0[l] *= scl[l];
                }
            }
            solve_lanes(n, (&s.lr, &s.lb, &s.lc, &s.ld, &s.lpiv), &mut s.lx);
            let mut big = [0.0f64; LANES];
            for x in s.lx.iter() {
                for l in 0..LANES {
                    big[l] = big[l].max(x.0[l].abs());
                }
            }
            for l in 0..LANES {
                if !active[l] {
                    continue;
                }
                if !big[l].is_finite() {
                    active[l] = false;
                } else if big[l] >= dtpcrt {
                    checks[l] += 1;
                    if checks[l] > EXTRA {
                        active[l] = false;
                        s.converged[g + l] = true;
                        for (o, x) in s.iterate[(g + l) * n..(g + l + 1) * n].iter_mut().zip(s.lx.iter()) {
                            *o = x.0[l];
                        }
                    }
                }
            }
        }
    }
}

/// x . y with four partial sums.
#[inline(always)]
fn dot4(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let (xr, yr) = (xc.remainder(), yc.remainder());
    for (a, b) in xc.zip(yc) {
        for l in 0..4 {
            acc[l] += a[l] * b[l];
        }
    }
    let tail: f64 = xr.iter().zip(yr).map(|(a, b)| a * b).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Start vectors: uniform on (-1, 1) from a fixed-seed 64-bit generator (splitmix64).
struct Uniform(u64);

impl Uniform {
    fn new() -> Self {
        Uniform(0x2545_f491_4f6c_dd1d)
    }

    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        // 53 random bits in [0, 1), then (-1, 1)
        2.0 * ((z >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    }
}
