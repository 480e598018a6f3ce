//! Eigenvalues only of a symmetric tridiagonal matrix: the root-free QL/QR iteration
//! of Pal, Walker and Kahan (LAPACK `dsterf`), on the squared off-diagonal, with
//! Wilkinson shifts, QL or QR chosen per block as in `dsteqr`.
//!
//! Why not `dsteqr` without vectors: a Givens rotation costs a sqrt and a division in
//! series on the step's critical path (about 50 cycles); the root-free step has no
//! sqrt, and written as in [`Bulge::step`] its two divisions (1/r and u/p) start
//! together, so the chain is about 26 cycles (38 in dsterf's order). Each block is
//! first normalized by a power of two (exact), which keeps that form's intermediate
//! u ~ entry^3 in range. As in [`crate::linalg::tridiag`], each shift drives two sweeps whose bulges are
//! chased one row apart (two chains in flight), and [`sterf_pair`] interleaves two
//! problems (four chains), bit-identical to two solo runs.
//!
//! The eigenvalues agree with the `dsteqr` iteration of the vectors path to rounding
//! (the two are different, equally backward-stable algorithms, as LAPACK's `dsyev`
//! with and without vectors), not bit for bit.

use crate::linalg::tridiag::{lae2_rt, next_block, pow2_scale, pythag1, NotConverged, Phase, EPS, MAXIT, SAFMIN};

/// One double sweep: QL or QR, block ends, shift.
#[derive(Clone, Copy)]
struct Sweep {
    ql: bool,
    l: usize,
    m: usize,
    sigma: f64,
}

/// dsterf's control logic (splitting, squaring a block's e, deflation, 2x2 blocks,
/// shifts) as a resumable iteration: `advance` runs it up to the next double sweep.
struct Sterf {
    n: usize,
    nmaxit: usize,
    jtot: usize,
    l1: usize,
    l: usize,
    lend: usize,
    phase: Phase,
    // the current block's rows and the power of two that undoes its normalization
    lo: usize,
    hi: usize,
    up: f64,
}

impl Sterf {
    fn new(n: usize) -> Self {
        Sterf { n, nmaxit: n * MAXIT, jtot: 0, l1: 0, l: 0, lend: 0, phase: if n <= 1 { Phase::Done } else { Phase::NewBlock }, lo: 0, hi: 0, up: 1.0 }
    }

    /// Runs the control logic up to the next sweep; None when done.
    #[inline(always)]
    fn advance(&mut self, d: &mut [f64], e: &mut [f64]) -> Result<Option<Sweep>, NotConverged> {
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
                    // each block scaled by a power of two to a largest entry near 1
                    // (exact): Bulge::step forms u ~ entry^3, which would leave the
                    // range that dsterf's own scaling keeps squares in
                    let (lo, hi) = (l.min(lend), l.max(lend));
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
                    self.l = l;
                    self.lend = lend;
                    self.phase = if lend > l { Phase::Ql } else { Phase::Qr };
                }
                Phase::Ql => {
                    let (l, lend) = (self.l, self.lend);
                    let mut m = lend;
                    for mm in l..lend {
                        if e[mm] <= (eps2 * d[mm].abs()) * d[mm + 1].abs() + SAFMIN {
                            m = mm;
                            break;
                        }
                    }
                    if m < lend {
                        e[m] = 0.0;
                    }
                    let p = d[l];
                    if m == l || m == l + 1 {
                        if m == l + 1 {
                            let (rt1, rt2, _) = lae2_rt(d[l], e[l].sqrt(), d[l + 1]);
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
                    let rte = e[l].sqrt();
                    let g0 = (d[l + 1] - p) / (2.0 * rte);
                    let sigma = p - rte / (g0 + pythag1(g0).copysign(g0));
                    return Ok(Some(Sweep { ql: true, l, m, sigma }));
                }
                Phase::Qr => {
                    let (l, lend) = (self.l, self.lend);
                    let mut m = lend;
                    for mm in (lend + 1..=l).rev() {
                        if e[mm - 1] <= (eps2 * d[mm].abs()) * d[mm - 1].abs() + SAFMIN {
                            m = mm;
                            break;
                        }
                    }
                    if m > lend {
                        e[m - 1] = 0.0;
                    }
                    let p = d[l];
                    if m == l || m + 1 == l {
                        if m + 1 == l {
                            let (rt1, rt2, _) = lae2_rt(d[l], e[l - 1].sqrt(), d[l - 1]);
                            d[l] = rt1;
                            d[l - 1] = rt2;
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
                    let rte = e[l - 1].sqrt();
                    let g0 = (d[l - 1] - p) / (2.0 * rte);
                    let sigma = p - rte / (g0 + pythag1(g0).copysign(g0));
                    return Ok(Some(Sweep { ql: false, l, m, sigma }));
                }
                Phase::BlockDone => {
                    if self.up != 1.0 {
                        d[self.lo..=self.hi].iter_mut().for_each(|x| *x *= self.up);
                        self.up = 1.0;
                    }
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
    #[inline(always)]
    fn new(gamma: f64) -> Self {
        Bulge { c: 1.0, s: 0.0, gamma, p: gamma * gamma }
    }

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

/// A double sweep in progress: two bulges with one shift, one row apart.
struct Run {
    sw: Sweep,
    b1: Bulge,
    b2: Bulge,
    i: usize,
    left: usize,
}

impl Run {
    #[inline(always)]
    fn start(sw: Sweep, d: &mut [f64], e: &mut [f64]) -> Run {
        let (l, m, sigma) = (sw.l, sw.m, sw.sigma);
        let mut b1 = Bulge::new(d[m] - sigma);
        if sw.ql {
            b1.ql(d, e, sigma, m - 1, m);
            Run { sw, b1, b2: Bulge::new(d[m] - sigma), i: m - 1, left: m - 1 - l }
        } else {
            b1.qr(d, e, sigma, m, m);
            Run { sw, b1, b2: Bulge::new(d[m] - sigma), i: m + 1, left: l - m - 1 }
        }
    }

    #[inline(always)]
    fn step(&mut self, d: &mut [f64], e: &mut [f64]) {
        let (m, sigma) = (self.sw.m, self.sw.sigma);
        if self.sw.ql {
            let i = self.i - 1;
            self.i = i;
            self.b1.ql(d, e, sigma, i, m);
            self.b2.ql(d, e, sigma, i + 1, m);
        } else {
            let i = self.i;
            self.i = i + 1;
            self.b1.qr(d, e, sigma, i, m);
            self.b2.qr(d, e, sigma, i - 1, m);
        }
        self.left -= 1;
    }

    #[inline(always)]
    fn finish(mut self, d: &mut [f64], e: &mut [f64]) {
        let (l, m, sigma, ql) = (self.sw.l, self.sw.m, self.sw.sigma, self.sw.ql);
        self.b1.end(d, e, sigma, l, ql);
        if ql {
            self.b2.ql(d, e, sigma, l, m);
        } else {
            self.b2.qr(d, e, sigma, l - 1, m);
        }
        self.b2.end(d, e, sigma, l, ql);
    }
}

/// Eigenvalues (unsorted, into `d`) of the tridiagonal (d, e[..n-1]); e is destroyed.
#[inline(always)]
pub(crate) fn sterf(n: usize, d: &mut [f64], e: &mut [f64]) -> Result<(), NotConverged> {
    let mut s = Sterf::new(n);
    while let Some(sw) = s.advance(d, e)? {
        let mut r = Run::start(sw, d, e);
        while r.left > 0 {
            r.step(d, e);
        }
        r.finish(d, e);
    }
    Ok(())
}

/// [`sterf`] of two independent problems (n, d, e), their sweeps interleaved step by
/// step; bit-identical to two solo runs.
#[inline(always)]
pub(crate) fn sterf_pair(a: (usize, &mut [f64], &mut [f64]), b: (usize, &mut [f64], &mut [f64])) -> [Result<(), NotConverged>; 2] {
    let (na, da, ea) = a;
    let (nb, db, eb) = b;
    let (mut sa, mut sb) = (Sterf::new(na), Sterf::new(nb));
    let mut res = [Ok(()), Ok(())];
    let next = |s: &mut Sterf, r: &mut Result<(), NotConverged>, d: &mut [f64], e: &mut [f64]| {
        if r.is_err() {
            return None;
        }
        s.advance(d, e).unwrap_or_else(|x| {
            *r = Err(x);
            None
        })
    };
    loop {
        let [ra, rb] = &mut res;
        let wa = next(&mut sa, ra, da, ea);
        let wb = next(&mut sb, rb, db, eb);
        match (wa, wb) {
            (None, None) => return res,
            (x, y) => {
                let mut pa = x.map(|x| Run::start(x, da, ea));
                let mut pb = y.map(|y| Run::start(y, db, eb));
                if let (Some(p), Some(q)) = (&mut pa, &mut pb) {
                    while p.left > 0 && q.left > 0 {
                        p.step(da, ea);
                        q.step(db, eb);
                    }
                }
                for (p, d, e) in [(pa, &mut *da, &mut *ea), (pb, &mut *db, &mut *eb)] {
                    if let Some(mut p) = p {
                        while p.left > 0 {
                            p.step(d, e);
                        }
                        p.finish(d, e);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toeplitz_eigenvalues_and_splits() {
        // tridiag(-1, 2, -1): lambda_k = 2 - 2 cos(k pi / (n + 1)); then the same with
        // a zero in e (two blocks) and a graded diagonal (QR chosen for some blocks)
        for n in [1, 2, 3, 10, 42, 90] {
            let (mut d, mut e) = (vec![2.0; n], vec![-1.0; n]);
            sterf(n, &mut d, &mut e).unwrap();
            d.sort_by(f64::total_cmp);
            for (k, x) in d.iter().enumerate() {
                let want = 2.0 - 2.0 * ((k + 1) as f64 * std::f64::consts::PI / (n + 1) as f64).cos();
                assert!((x - want).abs() < 1e-14 * 4.0 * n as f64, "n={n} k={k}: {x} vs {want}");
            }
        }
        let n = 12;
        let (mut d, mut e) = (vec![2.0; n], vec![-1.0; n]);
        e[4] = 0.0;
        sterf(n, &mut d, &mut e).unwrap();
        d.sort_by(f64::total_cmp);
        let mut want: Vec<f64> = [5usize, 7]
            .iter()
            .flat_map(|&m| (1..=m).map(move |k| 2.0 - 2.0 * (k as f64 * std::f64::consts::PI / (m + 1) as f64).cos()))
            .collect();
        want.sort_by(f64::total_cmp);
        for (x, w) in d.iter().zip(&want) {
            assert!((x - w).abs() < 1e-14 * 50.0, "{x} vs {w}");
        }
        // near the ends of the range the callers allow (entries up to 1e150, down to
        // 1e-150): u ~ entry^3 in Bulge::step only stays finite because each block is
        // normalized first
        for scale in [1e-150, 1e-140, 1e140, 1e150] {
            let n = 42;
            let (mut d, mut e) = (vec![2.0 * scale; n], vec![-scale; n]);
            sterf(n, &mut d, &mut e).unwrap();
            d.sort_by(f64::total_cmp);
            for (k, x) in d.iter().enumerate() {
                let want = scale * (2.0 - 2.0 * ((k + 1) as f64 * std::f64::consts::PI / (n + 1) as f64).cos());
                assert!((x - want).abs() < 1e-14 * 4.0 * n as f64 * scale, "scale={scale:e} k={k}: {x:e} vs {want:e}");
            }
        }
        // graded, both orientations: trace and sum of squares are kept
        for rev in [false, true] {
            let mut d: Vec<f64> = (0..n).map(|i| 10f64.powi(i as i32 % 7)).collect();
            let mut e: Vec<f64> = (0..n).map(|i| 0.3 * 10f64.powf((i % 7) as f64 / 2.0)).collect();
            e[n - 1] = 0.0;
            if rev {
                d.reverse();
                e[..n - 1].reverse();
            }
            let trace: f64 = d.iter().sum();
            let frob: f64 = d.iter().map(|x| x * x).sum::<f64>() + 2.0 * e.iter().map(|x| x * x).sum::<f64>();
            sterf(n, &mut d, &mut e).unwrap();
            assert!((d.iter().sum::<f64>() - trace).abs() < 1e-13 * trace);
            assert!((d.iter().map(|x| x * x).sum::<f64>() - frob).abs() < 1e-13 * frob);
        }
    }
}
