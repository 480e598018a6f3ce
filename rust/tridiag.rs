//! Dense symmetric eigensolver for the small matrices of gear models (n ~ 20..150).
//!
//! Classic and robust, tuned for matrices that live in L1/L2 cache:
//! * Householder tridiagonalization of the lower triangle (LAPACK `dsytd2`
//!   algorithm), with the rank-2 update of step k fused with the symmetric
//!   matrix-vector product of step k+1, so every step is one pass over the
//!   trailing triangle (column-major, contiguous);
//! * eigenvalues only: the root-free Pal-Walker-Kahan QL/QR iteration of
//!   LAPACK `dsterf`;
//! * with vectors: Q formed from the reflectors (`dorg2l`-style backward
//!   accumulation), then implicit QL/QR with Wilkinson shifts as in LAPACK
//!   `dsteqr`, each rotation applied at once to two contiguous columns of Q.
//!
//! QL or QR is chosen per unreduced block by the size of its end entries (as
//! LAPACK does), which matters for the strongly graded matrices of stiff gears.
//! The hot loops are compiled three times (AVX-512F + FMA, AVX2 + FMA, and the
//! baseline x86-64 / other targets) and picked once at run time; the choice
//! depends only on the CPU, so results are reproducible on one machine.
//!
//! [`SymEigen::solve`] reports `Err(NotConverged)` after 30 n iterations (never
//! seen in practice); the caller then falls back to faer.

/// `dsterf`/`dsteqr` gave up (more than 30 n QL/QR iterations).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NotConverged;

const EPS: f64 = f64::EPSILON * 0.5; // LAPACK dlamch('E')
const SAFMIN: f64 = f64::MIN_POSITIVE; // dlamch('S')
const MAXIT: usize = 30;
pub static ITERS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
pub static STEPS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Largest |entry| for which the unscaled algorithms are safe (no overflow of
/// squares, no underflow of the rotations); the caller checks the range.
pub const SAFE_MAX: f64 = 1e150;
pub const SAFE_MIN: f64 = 1e-150;

/// Buffers for one size n (allocation-free once built).
pub struct SymEigen {
    n: usize,
    /// working copy of the lower triangle; reflectors end up below the subdiagonal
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
        SymEigen {
            n,
            a: vec![0.0; n * n],
            d: vec![0.0; n],
            e: vec![0.0; n],
            tau: vec![0.0; n],
            vv: vec![0.0; n],
            ww: vec![0.0; n],
            vn: vec![0.0; n],
            y: vec![0.0; n],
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
        let n = self.n;
        assert_eq!(a.len(), n * n);
        assert_eq!(vals.len(), n);
        if let Some(v) = &vecs {
            assert_eq!(v.len(), n * n);
            assert_eq!(self.z.len(), n * n, "SymEigen built without vectors");
        }
        if n == 0 {
            return Ok(());
        }
        for j in 0..n {
            self.a[j * n + j..(j + 1) * n].copy_from_slice(&a[j * n + j..(j + 1) * n]);
        }
        dispatch(self, vecs.is_some())?;
        // ascending order (stable), then gather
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
        Ok(())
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

#[inline(always)]
fn run<const F: bool>(s: &mut SymEigen, vectors: bool) -> Result<(), NotConverged> {
    let n = s.n;
    tridiagonalize::<F>(n, &mut s.a, &mut s.d, &mut s.e, &mut s.tau, &mut s.vv, &mut s.ww, &mut s.vn, &mut s.y);
    if vectors {
        form_q::<F>(n, &s.a, &s.tau, &mut s.z);
        steqr::<F, true>(n, &mut s.d, &mut s.e, &mut s.z)
    } else if std::env::var_os("PM_TRI").is_some() {
        Ok(())
    } else if std::env::var_os("PM_PWK").is_some() {
        sterf(n, &mut s.d, &mut s.e)
    } else {
        steqr::<F, false>(n, &mut s.d, &mut s.e, &mut [])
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
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn update_symv<const F: bool>(col: &mut [f64], v: &[f64], w: &[f64], vp: &[f64], y: &mut [f64], vj: f64, wj: f64, vpj: f64) -> f64 {
    let len = col.len();
    let (v, w, vp, y) = (&v[..len], &w[..len], &vp[..len], &mut y[..len]);
    let (nwj, nvj) = (-wj, -vj);
    let body = len - len % 8;
    let mut acc = [0.0f64; 8];
    {
        let (cb, yb) = (&mut col[..body], &mut y[..body]);
        for ((((c, yy), a), b), p) in cb
            .chunks_exact_mut(8)
            .zip(yb.chunks_exact_mut(8))
            .zip(v[..body].chunks_exact(8))
            .zip(w[..body].chunks_exact(8))
            .zip(vp[..body].chunks_exact(8))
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
    }
    let mut tail = 0.0;
    for i in body..len {
        let x = fma::<F>(w[i], nvj, fma::<F>(v[i], nwj, col[i]));
        col[i] = x;
        y[i] = fma::<F>(x, vpj, y[i]);
        tail = fma::<F>(x, vp[i], tail);
    }
    hsum(acc) + tail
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

/// A = Q T Q^T (lower triangle of `a`, column-major): diagonal d, subdiagonal e[..n-1],
/// reflector k in a[k+2.., k] with tau[k] (v[k+1] = 1).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn tridiagonalize<const F: bool>(n: usize, a: &mut [f64], d: &mut [f64], e: &mut [f64], tau: &mut [f64], vv: &mut [f64], ww: &mut [f64], vn: &mut [f64], y: &mut [f64]) {
    vv.fill(0.0);
    ww.fill(0.0);
    e.fill(0.0);
    tau.fill(0.0);
    for s in 0..n {
        // column s: pending update of step s-1 (zero for s = 0) on rows s..n
        {
            let col = &mut a[s * n + s..(s + 1) * n];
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
        let t = reflector::<F>(&mut a[s * n + s + 1..(s + 1) * n]);
        tau[s] = t;
        e[s] = a[s * n + s + 1];
        vn[s + 1] = 1.0;
        vn[s + 2..n].copy_from_slice(&a[s * n + s + 2..(s + 1) * n]);
        y[s + 1..n].fill(0.0);
        // one pass over the trailing triangle: update of step s-1, product with v of step s
        for j in s + 1..n {
            let col = &mut a[j * n + j..(j + 1) * n];
            let (vj, wj, vpj) = (vv[j], ww[j], vn[j]);
            let x = fma::<F>(wj, -vj, fma::<F>(vj, -wj, col[0]));
            col[0] = x;
            let r = update_symv::<F>(&mut col[1..], &vv[j + 1..n], &ww[j + 1..n], &vn[j + 1..n], &mut y[j + 1..n], vj, wj, vpj);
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
fn form_q<const F: bool>(n: usize, a: &[f64], tau: &[f64], z: &mut [f64]) {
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
        let v = &a[s * n + s + 2..(s + 1) * n];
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

/// Eigenvalues of [[a, b], [b, c]], |rt1| >= |rt2| (LAPACK dlae2).
fn lae2(a: f64, b: f64, c: f64) -> (f64, f64) {
    let (rt1, rt2, _) = lae2_rt(a, b, c);
    (rt1, rt2)
}

/// dlae2 and its square-root term rt.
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
        let d = (f * f + g * g).sqrt();
        let r = d.copysign(f);
        let inv = 1.0 / r;
        (f.abs() / d, g * inv, r)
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

/// Eigenvalues of the tridiagonal (d, e) in place (any order), LAPACK dsterf.
fn sterf(n: usize, d: &mut [f64], e: &mut [f64]) -> Result<(), NotConverged> {
    if n <= 1 {
        return Ok(());
    }
    let eps2 = EPS * EPS;
    let nmaxit = n * MAXIT;
    let mut jtot = 0;
    let mut l1 = 0;
    loop {
        if l1 >= n {
            ITERS.fetch_add(jtot, std::sync::atomic::Ordering::Relaxed);
            return Ok(());
        }
        if l1 > 0 {
            e[l1 - 1] = 0.0;
        }
        let mut m = n - 1;
        for mm in l1..n - 1 {
            if e[mm].abs() <= (d[mm].abs().sqrt() * d[mm + 1].abs().sqrt()) * EPS {
                e[mm] = 0.0;
                m = mm;
                break;
            }
        }
        let (mut l, lsv) = (l1, l1);
        let (mut lend, lendsv) = (m, m);
        l1 = m + 1;
        if lend == l {
            continue;
        }
        if d[l..=lend].iter().chain(&e[l..lend]).all(|&x| x == 0.0) {
            continue;
        }
        for x in &mut e[l..lend] {
            *x *= *x;
        }
        if d[lend].abs() < d[l].abs() {
            lend = lsv;
            l = lendsv;
        }
        if lend >= l {
            // QL
            'ql: loop {
                let mut m = lend;
                if l != lend {
                    for mm in l..lend {
                        if e[mm].abs() <= eps2 * (d[mm] * d[mm + 1]).abs() {
                            m = mm;
                            break;
                        }
                    }
                }
                if m < lend {
                    e[m] = 0.0;
                }
                let mut p = d[l];
                if m == l {
                    d[l] = p;
                    l += 1;
                    if l <= lend {
                        continue 'ql;
                    }
                    break 'ql;
                }
                if m == l + 1 {
                    let rte = e[l].sqrt();
                    let (rt1, rt2) = lae2(d[l], rte, d[l + 1]);
                    d[l] = rt1;
                    d[l + 1] = rt2;
                    e[l] = 0.0;
                    l += 2;
                    if l <= lend {
                        continue 'ql;
                    }
                    break 'ql;
                }
                if jtot == nmaxit {
                    break 'ql;
                }
                jtot += 1;
                let rte = e[l].sqrt();
                let mut sigma = (d[l + 1] - p) / (2.0 * rte);
                let r = pythag1(sigma);
                sigma = p - rte / (sigma + r.copysign(sigma));
                let (mut c, mut s) = (1.0, 0.0);
                let mut gamma = d[m] - sigma;
                p = gamma * gamma;
                for i in (l..m).rev() {
                    let bb = e[i];
                    let r = p + bb;
                    if i != m - 1 {
                        e[i + 1] = s * r;
                    }
                    let oldc = c;
                    c = p / r;
                    s = bb / r;
                    let oldgam = gamma;
                    let alpha = d[i];
                    gamma = c * (alpha - sigma) - s * oldgam;
                    d[i + 1] = oldgam + (alpha - gamma);
                    p = if c != 0.0 { (gamma * gamma) / c } else { oldc * bb };
                }
                e[l] = s * p;
                d[l] = sigma + gamma;
            }
        } else {
            // QR
            'qr: loop {
                let mut m = lend;
                for mm in (lend + 1..=l).rev() {
                    if e[mm - 1].abs() <= eps2 * (d[mm] * d[mm - 1]).abs() {
                        m = mm;
                        break;
                    }
                }
                if m > lend {
                    e[m - 1] = 0.0;
                }
                let mut p = d[l];
                if m == l {
                    d[l] = p;
                    if l == lend {
                        break 'qr;
                    }
                    l -= 1;
                    continue 'qr;
                }
                if m + 1 == l {
                    let rte = e[l - 1].sqrt();
                    let (rt1, rt2) = lae2(d[l], rte, d[l - 1]);
                    d[l] = rt1;
                    d[l - 1] = rt2;
                    e[l - 1] = 0.0;
                    if l < lend + 2 {
                        break 'qr;
                    }
                    l -= 2;
                    continue 'qr;
                }
                if jtot == nmaxit {
                    break 'qr;
                }
                jtot += 1;
                let rte = e[l - 1].sqrt();
                let mut sigma = (d[l - 1] - p) / (2.0 * rte);
                let r = pythag1(sigma);
                sigma = p - rte / (sigma + r.copysign(sigma));
                let (mut c, mut s) = (1.0, 0.0);
                let mut gamma = d[m] - sigma;
                p = gamma * gamma;
                for i in m..l {
                    let bb = e[i];
                    let r = p + bb;
                    if i != m {
                        e[i - 1] = s * r;
                    }
                    let oldc = c;
                    c = p / r;
                    s = bb / r;
                    let oldgam = gamma;
                    let alpha = d[i + 1];
                    gamma = c * (alpha - sigma) - s * oldgam;
                    d[i] = oldgam + (alpha - gamma);
                    p = if c != 0.0 { (gamma * gamma) / c } else { oldc * bb };
                }
                e[l - 1] = s * p;
                d[l] = sigma + gamma;
            }
        }
        if jtot >= nmaxit {
            return if e[..n - 1].iter().any(|&x| x != 0.0) { Err(NotConverged) } else { Ok(()) };
        }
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

/// Eigenvalues and vectors of the tridiagonal (d, e), rotations applied to z (LAPACK dsteqr, compz = 'V').
#[inline(always)]
fn steqr<const F: bool, const V: bool>(n: usize, d: &mut [f64], e: &mut [f64], z: &mut [f64]) -> Result<(), NotConverged> {
    if n <= 1 {
        return Ok(());
    }
    let eps2 = EPS * EPS;
    let nmaxit = n * MAXIT;
    let mut jtot = 0;
    let mut l1 = 0;
    loop {
        if l1 >= n {
            ITERS.fetch_add(jtot, std::sync::atomic::Ordering::Relaxed);
            return Ok(());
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
        l1 = m + 1;
        if lend == l {
            continue;
        }
        if d[l..=lend].iter().chain(&e[l..lend]).all(|&x| x == 0.0) {
            continue;
        }
        if d[lend].abs() < d[l].abs() {
            lend = lsv;
            l = lendsv;
        }
        if lend > l {
            // QL
            'ql: loop {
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
                let mut p = d[l];
                if m == l {
                    d[l] = p;
                    l += 1;
                    if l <= lend {
                        continue 'ql;
                    }
                    break 'ql;
                }
                if m == l + 1 {
                    let (rt1, rt2, c, s) = laev2(d[l], e[l], d[l + 1]);
                    if V { rotate::<F>(z, n, l, c, s); }
                    d[l] = rt1;
                    d[l + 1] = rt2;
                    e[l] = 0.0;
                    l += 2;
                    if l <= lend {
                        continue 'ql;
                    }
                    break 'ql;
                }
                if jtot == nmaxit {
                    break 'ql;
                }
                jtot += 1;
                STEPS.fetch_add(m - l, std::sync::atomic::Ordering::Relaxed);
                let mut g = (d[l + 1] - p) / (2.0 * e[l]);
                let r = pythag1(g);
                g = d[m] - p + e[l] / (g + r.copysign(g));
                let (mut s, mut c) = (1.0, 1.0);
                p = 0.0;
                for i in (l..m).rev() {
                    let f = s * e[i];
                    let b = c * e[i];
                    let (cc, ss, r) = lartg(g, f);
                    c = cc;
                    s = ss;
                    if i != m - 1 {
                        e[i + 1] = r;
                    }
                    g = d[i + 1] - p;
                    let r = (d[i] - g) * s + 2.0 * c * b;
                    p = s * r;
                    d[i + 1] = g + p;
                    g = c * r - b;
                    // dlasr('R', 'V', 'B') with (c, -s) on columns i, i+1
                    if V { rotate::<F>(z, n, i, c, -s); }
                }
                d[l] -= p;
                e[l] = g;
            }
        } else {
            // QR
            'qr: loop {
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
                let mut p = d[l];
                if m == l {
                    d[l] = p;
                    if l == lend {
                        break 'qr;
                    }
                    l -= 1;
                    continue 'qr;
                }
                if m + 1 == l {
                    let (rt1, rt2, c, s) = laev2(d[l - 1], e[l - 1], d[l]);
                    if V { rotate::<F>(z, n, l - 1, c, s); }
                    d[l - 1] = rt1;
                    d[l] = rt2;
                    e[l - 1] = 0.0;
                    if l < lend + 2 {
                        break 'qr;
                    }
                    l -= 2;
                    continue 'qr;
                }
                if jtot == nmaxit {
                    break 'qr;
                }
                jtot += 1;
                STEPS.fetch_add(l - m, std::sync::atomic::Ordering::Relaxed);
                let mut g = (d[l - 1] - p) / (2.0 * e[l - 1]);
                let r = pythag1(g);
                g = d[m] - p + e[l - 1] / (g + r.copysign(g));
                let (mut s, mut c) = (1.0, 1.0);
                p = 0.0;
                for i in m..l {
                    let f = s * e[i];
                    let b = c * e[i];
                    let (cc, ss, r) = lartg(g, f);
                    c = cc;
                    s = ss;
                    if i != m {
                        e[i - 1] = r;
                    }
                    g = d[i] - p;
                    let r = (d[i + 1] - g) * s + 2.0 * c * b;
                    p = s * r;
                    d[i] = g + p;
                    g = c * r - b;
                    // dlasr('R', 'V', 'F') with (c, s) on columns i, i+1
                    if V { rotate::<F>(z, n, i, c, s); }
                }
                d[l] -= p;
                e[l - 1] = g;
            }
        }
        if jtot >= nmaxit {
            return if e[..n - 1].iter().any(|&x| x != 0.0) { Err(NotConverged) } else { Ok(()) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::diag::DiagMut;
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{self, ComputeEigenvectors};
    use faer::{MatMut, MatRef, Par};

    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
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
