//! The block control of the implicit QL/QR iteration of a symmetric tridiagonal
//! matrix, shared by the Givens iteration ([`crate::linalg::steqr`], LAPACK `dsteqr`)
//! and the root-free one ([`crate::linalg::sterf`], `dsterf`).
//!
//! The control is LAPACK's (the outer loops of `dsteqr` and `dsterf`, which are the
//! same): split off the next unreduced block at a negligible off-diagonal entry
//! ([`next_block`]), choose QL or QR for it by the size of its end entries (|d| smaller
//! at the far end: QR, which matters for strongly graded matrices), deflate at the
//! first negligible e from the working end, take a 2x2 block's eigenvalues directly,
//! otherwise pick Wilkinson's shift from the end 2x2 and run a sweep; give up after
//! 30 n sweeps ([`NotConverged`]). What differs between the two iterations (their
//! bulge chase, how e is stored, what becomes of the rotations) is a [`Sweep`].
//!
//! Each shift drives two sweeps whose bulges are chased one row apart ([`Run`]): the
//! rotation chain of a sweep is latency-bound (divisions, square roots), and two
//! independent chains overlap. The control is resumable ([`QlQr::advance`] stops at
//! each double sweep), so [`iterate_pair`] interleaves two independent problems step
//! by step (four chains in flight); each problem sees exactly the operations of a
//! solo run ([`iterate`]), so the results are bit-identical.

use crate::linalg::lapack2::{pythag1, EPS, SAFMIN};

/// The QL/QR iteration gave up (more than 30 n sweeps; never seen in practice).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NotConverged;

/// Sweeps allowed per row (LAPACK's MAXIT).
const MAXIT: usize = 30;

/// What one QL/QR variant plugs into the common control: its bulge chase, how it
/// stores the off-diagonal, and where the rotations go.
pub(crate) trait Sweep {
    type Bulge: Bulge;
    /// A new unreduced block, rows lo..=hi with off-diagonal e[lo..hi] (dsterf
    /// normalizes it and squares e).
    fn begin_block(&mut self, d: &mut [f64], e: &mut [f64], lo: usize, hi: usize);
    /// The block is done or given up (dsterf undoes its normalization).
    fn end_block(&mut self, d: &mut [f64]);
    /// e_i^2 from the stored e_i.
    fn squared(e: f64) -> f64;
    /// e_i from the stored e_i.
    fn offdiag(e: f64) -> f64;
    /// The eigenvalues of the 2x2 block at rows (i, i+1) into d (QL: l = i, QR: l = i + 1);
    /// the control then zeroes e[i].
    fn split2(&mut self, d: &mut [f64], e: &[f64], i: usize, ql: bool);
    /// The rotation of a single bulge step at row i (the first and last of a double sweep).
    fn one(&mut self, i: usize, r: <Self::Bulge as Bulge>::Rot, ql: bool);
    /// The two rotations of a middle step, the first bulge at row i and the second
    /// one row behind.
    fn two(&mut self, i: usize, r1: <Self::Bulge as Bulge>::Rot, r2: <Self::Bulge as Bulge>::Rot, ql: bool);
}

/// The state of one bulge chase (the inner loop of dsteqr or dsterf).
pub(crate) trait Bulge: Sized {
    /// What a step hands to [`Sweep::one`] and [`Sweep::two`].
    type Rot;
    /// A chase starting from g = d[m] - sigma.
    fn new(g: f64) -> Self;
    /// QL step at row i of a sweep that started at m.
    fn ql(&mut self, d: &mut [f64], e: &mut [f64], sigma: f64, i: usize, m: usize) -> Self::Rot;
    /// QR step at row i of a sweep that started at m.
    fn qr(&mut self, d: &mut [f64], e: &mut [f64], sigma: f64, i: usize, m: usize) -> Self::Rot;
    /// The end of a sweep at row l (d[l] and its off-diagonal).
    fn end(&self, d: &mut [f64], e: &mut [f64], sigma: f64, l: usize, ql: bool);
}

/// The next unreduced block of rows l1.. (the splitting of LAPACK dsteqr and dsterf):
/// zeroes e[l1-1] and the first negligible e after it, skips blocks of one row or all
/// zeros, and advances `l1` past the block. Returns its ends oriented for QL (l, lend)
/// with lend > l, or for QR (lend < l) when |d| is smaller at the far end; None when
/// no rows are left. Only e of the returned block and before it is touched.
fn next_block(d: &[f64], e: &mut [f64], l1: &mut usize, n: usize) -> Option<(usize, usize)> {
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

/// Where a [`QlQr`] iteration stands.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Phase {
    NewBlock,
    Ql,
    Qr,
    BlockDone,
    Done,
}

/// One double sweep due: QL or QR, block ends (l the working end, m where the
/// sweep starts), Wilkinson shift.
#[derive(Clone, Copy)]
struct Chase {
    ql: bool,
    l: usize,
    m: usize,
    sigma: f64,
}

/// The control logic (splitting, deflation, QL or QR per block, 2x2 blocks, shifts)
/// as a resumable iteration: [`QlQr::advance`] runs it until the next double sweep
/// is due. It owns its sweep (one struct with the sweep's block state, as LAPACK's
/// local variables: measured faster than a separate one, which the register
/// allocator then keeps live through the chase).
struct QlQr<S> {
    sweep: S,
    n: usize,
    nmaxit: usize,
    jtot: usize,
    l1: usize,
    l: usize,
    lend: usize,
    phase: Phase,
}

impl<S: Sweep> QlQr<S> {
    fn new(n: usize, sweep: S) -> Self {
        QlQr { sweep, n, nmaxit: n * MAXIT, jtot: 0, l1: 0, l: 0, lend: 0, phase: if n <= 1 { Phase::Done } else { Phase::NewBlock } }
    }

    /// Runs the control logic (deflations, 2x2 blocks) up to the next double sweep;
    /// None when done.
    #[inline(always)]
    fn advance(&mut self, d: &mut [f64], e: &mut [f64]) -> Result<Option<Chase>, NotConverged> {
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
                    self.sweep.begin_block(d, e, l.min(lend), l.max(lend));
                    self.l = l;
                    self.lend = lend;
                    self.phase = if lend > l { Phase::Ql } else { Phase::Qr };
                }
                Phase::Ql => {
                    let (l, lend) = (self.l, self.lend);
                    let mut m = lend;
                    for mm in l..lend {
                        if S::squared(e[mm]) <= (eps2 * d[mm].abs()) * d[mm + 1].abs() + SAFMIN {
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
                            self.sweep.split2(d, e, l, true);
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
                    let el = S::offdiag(e[l]);
                    let g0 = (d[l + 1] - p) / (2.0 * el);
                    let sigma = p - el / (g0 + pythag1(g0).copysign(g0));
                    return Ok(Some(Chase { ql: true, l, m, sigma }));
                }
                Phase::Qr => {
                    let (l, lend) = (self.l, self.lend);
                    let mut m = lend;
                    for mm in (lend + 1..=l).rev() {
                        if S::squared(e[mm - 1]) <= (eps2 * d[mm].abs()) * d[mm - 1].abs() + SAFMIN {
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
                            self.sweep.split2(d, e, l - 1, false);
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
                    let el = S::offdiag(e[l - 1]);
                    let g0 = (d[l - 1] - p) / (2.0 * el);
                    let sigma = p - el / (g0 + pythag1(g0).copysign(g0));
                    return Ok(Some(Chase { ql: false, l, m, sigma }));
                }
                Phase::BlockDone => {
                    self.sweep.end_block(d);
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
/// so the two (latency-bound) chains overlap. Exactly two LAPACK sweeps in a row,
/// except that the second one reuses the first shift (chosen before the sweep).
struct Run<B> {
    c: Chase,
    b1: B,
    b2: B,
    /// next row of the middle steps
    i: usize,
    /// middle steps left
    left: usize,
}

impl<B: Bulge> Run<B> {
    /// The first bulge's first step, and the second bulge from the updated d[m].
    #[inline(always)]
    fn start<S: Sweep<Bulge = B>>(c: Chase, s: &mut S, d: &mut [f64], e: &mut [f64]) -> Self {
        let (l, m, sigma) = (c.l, c.m, c.sigma);
        let mut b1 = B::new(d[m] - sigma);
        if c.ql {
            let r = b1.ql(d, e, sigma, m - 1, m);
            s.one(m - 1, r, true);
            Run { c, b1, b2: B::new(d[m] - sigma), i: m - 1, left: m - 1 - l }
        } else {
            let r = b1.qr(d, e, sigma, m, m);
            s.one(m, r, false);
            Run { c, b1, b2: B::new(d[m] - sigma), i: m + 1, left: l - m - 1 }
        }
    }

    /// One middle step: b1 at row i, b2 one row behind, both rotations handed over at once.
    #[inline(always)]
    fn step<S: Sweep<Bulge = B>>(&mut self, s: &mut S, d: &mut [f64], e: &mut [f64]) {
        let (m, sigma) = (self.c.m, self.c.sigma);
        if self.c.ql {
            let i = self.i - 1;
            self.i = i;
            let r1 = self.b1.ql(d, e, sigma, i, m);
            let r2 = self.b2.ql(d, e, sigma, i + 1, m);
            s.two(i, r1, r2, true);
        } else {
            let i = self.i;
            self.i = i + 1;
            let r1 = self.b1.qr(d, e, sigma, i, m);
            let r2 = self.b2.qr(d, e, sigma, i - 1, m);
            s.two(i, r1, r2, false);
        }
        self.left -= 1;
    }

    /// The end of the first sweep, the second bulge's last step and the end of the second sweep.
    #[inline(always)]
    fn finish<S: Sweep<Bulge = B>>(mut self, s: &mut S, d: &mut [f64], e: &mut [f64]) {
        let (l, m, sigma, ql) = (self.c.l, self.c.m, self.c.sigma, self.c.ql);
        self.b1.end(d, e, sigma, l, ql);
        if ql {
            let r = self.b2.ql(d, e, sigma, l, m);
            s.one(l, r, true);
        } else {
            let r = self.b2.qr(d, e, sigma, l - 1, m);
            s.one(l - 1, r, false);
        }
        self.b2.end(d, e, sigma, l, ql);
    }
}

/// The iteration on the tridiagonal (d, e[..n-1]) with the sweep `s`: the
/// eigenvalues (unordered) end up in d, e is destroyed.
#[inline(always)]
pub(crate) fn iterate<S: Sweep>(n: usize, d: &mut [f64], e: &mut [f64], s: S) -> Result<(), NotConverged> {
    let mut q = QlQr::new(n, s);
    while let Some(c) = q.advance(d, e)? {
        solo(c, &mut q.sweep, d, e);
    }
    Ok(())
}

/// One tridiagonal problem of a pair: n, d, e, and `X`: its sweep, or where its
/// rotations go.
pub(crate) type Tri<'a, X> = (usize, &'a mut [f64], &'a mut [f64], X);

/// [`iterate`] of two independent problems with their double sweeps interleaved
/// step by step (four chains in flight instead of two); bit-identical to two solo
/// runs. A problem that fails stops; the other one goes on.
#[inline(always)]
pub(crate) fn iterate_pair<S: Sweep>(a: Tri<S>, b: Tri<S>) -> [Result<(), NotConverged>; 2] {
    let (na, da, ea, sa) = a;
    let (nb, db, eb, sb) = b;
    let (mut qa, mut qb) = (QlQr::new(na, sa), QlQr::new(nb, sb));
    let mut res = [Ok(()), Ok(())];
    let next = |q: &mut QlQr<S>, r: &mut Result<(), NotConverged>, d: &mut [f64], e: &mut [f64]| {
        if r.is_err() {
            return None;
        }
        q.advance(d, e).unwrap_or_else(|x| {
            *r = Err(x);
            None
        })
    };
    loop {
        let [ra, rb] = &mut res;
        let ca = next(&mut qa, ra, da, ea);
        let cb = next(&mut qb, rb, db, eb);
        let (sa, sb) = (&mut qa.sweep, &mut qb.sweep);
        match (ca, cb) {
            (None, None) => return res,
            (Some(x), Some(y)) => {
                let mut pa = Run::start(x, sa, da, ea);
                let mut pb = Run::start(y, sb, db, eb);
                while pa.left > 0 && pb.left > 0 {
                    pa.step(sa, da, ea);
                    pb.step(sb, db, eb);
                }
                while pa.left > 0 {
                    pa.step(sa, da, ea);
                }
                while pb.left > 0 {
                    pb.step(sb, db, eb);
                }
                pa.finish(sa, da, ea);
                pb.finish(sb, db, eb);
            }
            (Some(x), None) => solo(x, sa, da, ea),
            (None, Some(y)) => solo(y, sb, db, eb),
        }
    }
}

/// One double sweep alone.
#[inline(always)]
fn solo<S: Sweep>(c: Chase, s: &mut S, d: &mut [f64], e: &mut [f64]) {
    let mut r = Run::start(c, s, d, e);
    while r.left > 0 {
        r.step(s, d, e);
    }
    r.finish(s, d, e);
}
