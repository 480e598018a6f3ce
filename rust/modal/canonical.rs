//! The canonical basis of one gear's modes: a deterministic M-orthonormal basis inside
//! every degenerate group, the rule of `classify.canonical_shapes` (python/planetmodes/
//! classify.py states it; `classify.canonical_shapes_reference` is its readable numpy
//! definition, which the tests hold this code to).
//!
//! Algorithm, per degenerate group (ascending eigenvalues; neighbours within `rtol |l| +
//! GROUP_ATOL max|l|` belong together, the rule of [`purity::group_end`]):
//!
//! 1. Pivoted Gram-Schmidt in the group's coordinates: with W = sqrt(M) U (orthonormal
//!    columns) and B the unit coefficient rows chosen so far, the energy of DOF d in what
//!    remains of the group is |W[d] (I - B^T B)|^2, summed afresh at every step from the
//!    deflated rest (modified Gram-Schmidt, O(n g) a step). The
//!    pivot is the first DOF within [`TIE`] of the largest energy; its residual
//!    r = W[d] (I - B^T B) (projected twice), normalized, is the next row of B and U r the
//!    next vector (the group's projection of e_d, its entry d positive). A single mode
//!    gets the sign that makes its largest-energy entry positive. O(n g^2) per group.
//! 2. The type purities of the new shapes ([`PurityBasis::purities`], the batch engine's).
//! 3. Every pair whose two vectors are both translational-tilting (best purity) is turned
//!    to the (v, R v) form of Eq. (34): v1 . M J v0 >= 0, J the partner map (central
//!    w = R v, planet pattern rotated by the least-squares cos / sin fit).
//!
//! A group that is not of one type by its summed purities (any type's sum within
//! `SPLIT_TOL / 2` of the group size: then no type split applies) would first need the
//! split of an accidental degeneracy into its type parts; [`canonical_modes`] returns None
//! for it and the caller takes the numpy path, which has that split.
//!
//! The modes of a structured solve ([`canonical_modes_known`]): a group that is one whole
//! reduced eigenspace takes the unit purities of its type in step 2, and a planet-mode
//! group step 1 on its pattern block (`structured_canonical`, the same rule's results
//! to round-off); every other group runs as above.

use std::cell::RefCell;

use nalgebra::DMatrix;

use crate::linalg::eigen::amax_finite;
use crate::modal::purity::{argmax, group_end_rtol, PurityBasis, GROUP_ATOL, SPLIT_TOL};
use crate::modal::structured::PLANET;
use crate::modal::structured_canonical::Known;
use crate::model::{Layout, CENTRAL, DOFS, FIRST_PLANET, PHI, THETA, X, Y};

/// Entries within this relative distance of the largest energy count as tied (the first
/// of them is the pivot); Python reads it as `_core.TIE` (`schema.TIE`).
pub const TIE: f64 = 1e-6;

/// The canonical modes of one gear: the shapes turned in place and, per mode, the size of
/// its degenerate group and its purities [RA, TT, P].
pub struct Canonical {
    pub multiplicity: Vec<usize>,
    pub purities: Vec<[f64; 3]>,
}

/// What [`canonical_modes`] keeps per thread between calls: the purity basis and TT fit
/// of the last gear (the small eigen-solves and pseudo-inverses of `PurityBasis::new`,
/// `TtFit::new`), keyed by the exact bits of its planet angles and planet masses (all
/// they depend on), and the buffers. The batch engine rebuilds its basis on the same rule
/// (`batch::post_process`); a cached basis is the one `new` would build, bit for bit.
struct Shared {
    alpha: Vec<u64>,
    masses: Vec<u64>,
    basis: PurityBasis,
    fit: Option<TtFit>,
    block: Block,
    scratch: Vec<f64>,
}

thread_local! {
    static SHARED: RefCell<Option<Shared>> = const { RefCell::new(None) };
}

/// Runs `f` on this thread's [`Shared`] for the planet angles `alpha` and masses `m`
/// (rebuilt unless both match bit for bit).
fn with_shared<R>(alpha: &[f64], m: &[f64], f: impl FnOnce(&mut Shared) -> R) -> R {
    let planet = &m[Layout::dof(FIRST_PLANET, PHI).min(m.len())..];
    let same = |a: &[u64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| *x == y.to_bits());
    SHARED.with(|cell| {
        let mut cell = cell.borrow_mut();
        if !cell.as_ref().is_some_and(|s| same(&s.alpha, alpha) && same(&s.masses, planet)) {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect();
            let (block, scratch) = cell.take().map_or_else(Default::default, |s| (s.block, s.scratch));
            *cell = Some(Shared { alpha: bits(alpha), masses: bits(planet), basis: PurityBasis::new(alpha, m), fit: None, block, scratch });
        }
        f(cell.as_mut().expect("made above"))
    })
}

/// The canonical basis of the modes `q` (n x N column-major, n = `m.len()`, overwritten)
/// with eigenvalues `vals` (N, ascending): see the module documentation. `alpha`: the p
/// planet angles (rad); `m`: the n diagonal masses, 0 at the held DOFs; `rtol`: the
/// relative group tolerance. None (and `q` unchanged) when a degenerate group is not of
/// one type. The per-gear data is kept per thread ([`Shared`]).
pub fn canonical_modes(alpha: &[f64], m: &[f64], vals: &[f64], q: &mut [f64], rtol: f64) -> Option<Canonical> {
    with_shared(alpha, m, |s| canonical_with(s, alpha, m, vals, q, rtol, None))
}

/// [`canonical_modes`] of the modes of the last structured solve, `known` their
/// structure (`StructuredSolver::known`): each group that is one whole reduced eigenspace
/// gets the unit purities of its type and, a planet-mode group, the pivot rule on its
/// pattern block ([`super::structured_canonical`]); the same rule's results to round-off.
pub fn canonical_modes_known(alpha: &[f64], m: &[f64], vals: &[f64], q: &mut [f64], rtol: f64, known: &Known) -> Option<Canonical> {
    with_shared(alpha, m, |s| canonical_with(s, alpha, m, vals, q, rtol, Some(known)))
}

fn canonical_with(s: &mut Shared, alpha: &[f64], m: &[f64], vals: &[f64], q: &mut [f64], rtol: f64, known: Option<&Known>) -> Option<Canonical> {
    let n = m.len();
    let count = vals.len();
    debug_assert_eq!(q.len(), n * count);
    let groups = groups(vals, rtol);
    let sm: Vec<f64> = m.iter().map(|v| v.sqrt()).collect();
    let mut multiplicity = vec![1; count];
    // the input of the groups of several modes, to give back unchanged (a single mode
    // only changes sign)
    let mut input = Vec::new();
    let mut flipped = Vec::new();
    // per group, the type of the whole reduced eigenspace it is (its unit purities are
    // exact, and it passes the one-type test below): when every group of several modes
    // is one, the input need not be kept
    let spaces: Vec<Option<u8>> = groups.iter().map(|&(a, b)| known.and_then(|k| k.eigenspace(a, b))).collect();
    let keep = groups.iter().zip(&spaces).any(|(&(a, b), s)| b - a > 1 && s.is_none());
    let mut exact = vec![None; count];
    for (&(a, b), &space) in groups.iter().zip(&spaces) {
        multiplicity[a..b].fill(b - a);
        if b - a > 1 {
            if keep {
                input.extend_from_slice(&q[a * n..b * n]);
            }
            let done = match (space, known) {
                (Some(PLANET), Some(k)) => k.planet_canonical(a, b, m, &mut q[a * n..b * n]),
                _ => false,
            };
            if !done {
                s.block.canonical(&mut q[a * n..b * n], &sm, b - a);
            }
        } else if single(&mut q[a * n..b * n], &sm) {
            flipped.push(a);
        }
        exact[a..b].fill(space);
    }
    let purities = s.basis.purities_of(q, m, &exact, &mut s.scratch);
    // every group of several modes must be of one type (else: the caller's type split).
    // The summed RA and TT purities of a group are traces of its projected Grams, the
    // same in every basis; a summed P purity this close to g puts the P Gram's trace, and
    // so all its eigenvalues, within SPLIT_TOL of 1 in any basis: the test of the input
    // basis (`classify._one_type`) decides the same.
    for &(a, b) in &groups {
        let g = b - a;
        if g > 1 {
            let mut sum = [0.0; 3];
            for f in &purities[a..b] {
                for t in 0..3 {
                    sum[t] += f[t];
                }
            }
            if !sum.iter().any(|&s| s >= g as f64 - 0.5 * SPLIT_TOL) {
                restore(q, &input, &flipped, &groups, n);
                return None;
            }
        }
    }
    for &(a, b) in &groups {
        if b - a != 2 || argmax(&purities[a]) != 1 || argmax(&purities[a + 1]) != 1 {
            continue;
        }
        let fit = s.fit.get_or_insert_with(|| TtFit::new(alpha));
        let (v0, v1) = q[a * n..b * n].split_at_mut(n);
        let partner = &mut s.scratch;
        fit.partner(v0, partner);
        if m_dot(v1, m, partner) < 0.0 {
            v1.iter_mut().for_each(|x| *x = -*x);
        }
    }
    Some(Canonical { multiplicity, purities })
}

/// `sum_i x_i w_i y_i` in eight independent partial sums (the sign of a TT pair's
/// v1 . M J v0, which is +-1 for a pair: not one serial add chain over the DOFs).
fn m_dot(x: &[f64], w: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let (xc, wc, yc) = (x.chunks_exact(8), w.chunks_exact(8), y.chunks_exact(8));
    let (xr, wr, yr) = (xc.remainder(), wc.remainder(), yc.remainder());
    for ((xs, ws), ys) in xc.zip(wc).zip(yc) {
        for (((a, &u), &v), &z) in acc.iter_mut().zip(xs).zip(ws).zip(ys) {
            *a += u * v * z;
        }
    }
    for (((a, &u), &v), &z) in acc.iter_mut().zip(xr).zip(wr).zip(yr) {
        *a += u * v * z;
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]))
}

/// Undoes [`canonical_with`]'s changes to `q`: the saved `input` of the groups of several
/// modes back in place and the `flipped` single modes turned back.
fn restore(q: &mut [f64], input: &[f64], flipped: &[usize], groups: &[(usize, usize)], n: usize) {
    let mut at = 0;
    for &(a, b) in groups {
        if b - a > 1 {
            q[a * n..b * n].copy_from_slice(&input[at..at + (b - a) * n]);
            at += (b - a) * n;
        }
    }
    for &j in flipped {
        q[j * n..(j + 1) * n].iter_mut().for_each(|x| *x = -*x);
    }
}


/// The degenerate groups [a, b) of ascending `vals` (`classify.group_ids`).
fn groups(vals: &[f64], rtol: f64) -> Vec<(usize, usize)> {
    let atol = GROUP_ATOL * vals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut out = Vec::new();
    let mut start = 0;
    while start < vals.len() {
        let end = group_end_rtol(vals, start + 1, rtol, atol);
        out.push((start, end));
        start = end;
    }
    out
}

/// Buffers of the pivoted Gram-Schmidt of one group (reused between groups and, through
/// [`Shared`], between calls).
#[derive(Default)]
struct Block {
    /// W = sqrt(M) U, column-major n x g (entry d of column j: DOF d's coordinate j)
    w: Vec<f64>,
    /// what remains of W, R = W (I - B^T B), column-major n x g
    rest: Vec<f64>,
    /// chosen coefficient rows, g x g
    b: Vec<f64>,
    /// the new vectors, column-major n x g
    out: Vec<f64>,
    r: Vec<f64>,
    c: Vec<f64>,
    /// per DOF: |R[d]|^2 (the energies)
    energy: Vec<f64>,
}

impl Block {
    /// The pivot rule on the group `u` (n x g column-major, M-orthonormal), in place.
    /// The rest R = W (I - B^T B) is kept by deflation, R -= (R r) r^T per chosen row r
    /// (modified Gram-Schmidt: O(n g) a step), and the energies |R[d]|^2 are summed from
    /// it afresh at every step (no downdate of squared norms, whose cancellation would
    /// blur the tie rule), in the same pass. The deflation and the new vector U r run
    /// over blocks of DOFs kept in registers ([`WIDE`] at a time, column-major buffers:
    /// independent sums, not one serial chain per DOF, and not one pass through memory
    /// per coordinate); each DOF's sums still add the group's coordinates in their
    /// order, so the numbers are those of the row-by-row definition.
    ///
    /// Compiled for AVX-512 / AVX2 when the CPU has them (chosen per group; the same
    /// numbers either way: no FMA, each DOF's sums in the same order).
    fn canonical(&mut self, u: &mut [f64], sm: &[f64], g: usize) {
        if g == 1 {
            single(u, sm);
            return;
        }
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the feature was detected at run time.
                return unsafe { self.canonical_avx512(u, sm, g) };
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the feature was detected at run time.
                return unsafe { self.canonical_avx2(u, sm, g) };
            }
        }
        self.canonical_any(u, sm, g)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2")]
    unsafe fn canonical_avx512(&mut self, u: &mut [f64], sm: &[f64], g: usize) {
        self.canonical_any(u, sm, g)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn canonical_avx2(&mut self, u: &mut [f64], sm: &[f64], g: usize) {
        self.canonical_any(u, sm, g)
    }

    #[inline(always)]
    fn canonical_any(&mut self, u: &mut [f64], sm: &[f64], g: usize) {
        let n = sm.len();
        self.w.clear();
        for col in u.chunks_exact(n) {
            self.w.extend(col.iter().zip(sm).map(|(x, s)| s * x));
        }
        self.rest.clear();
        self.rest.extend_from_slice(&self.w);
        self.b.clear();
        self.b.resize(g * g, 0.0);
        self.out.clear();
        self.out.resize(n * g, 0.0);
        self.r.resize(g, 0.0);
        self.c.resize(g, 0.0);
        self.energy.clear();
        self.energy.resize(n, 0.0);
        for col in self.rest.chunks_exact(n) {
            for (e, x) in self.energy.iter_mut().zip(col) {
                *e += x * x;
            }
        }
        for k in 0..g {
            // the largest energy in lanes (max is exact: the serial fold's value; NaNs ignored)
            let top = amax_finite(&self.energy).0;
            let cut = top * (1.0 - TIE);
            let piv = self.energy.iter().position(|&e| e >= cut).unwrap_or(0);
            for (j, r) in self.r.iter_mut().enumerate() {
                *r = self.w[j * n + piv];
            }
            for _ in 0..2 {
                project_out(&mut self.r, &self.b[..k * g], &mut self.c[..k], g);
            }
            let mut norm = self.r.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm.is_nan() || norm <= 0.0 {
                // round-off only: the longest column of I - B^T B, a unit vector of the rest
                norm = self.rest_direction(k, g);
            }
            for x in self.r.iter_mut() {
                *x /= norm;
            }
            self.b[k * g..(k + 1) * g].copy_from_slice(&self.r);
            if k + 1 < g {
                self.deflate();
            }
            combine(&mut self.out[k * n..(k + 1) * n], u, &self.r);
        }
        u.copy_from_slice(&self.out);
    }

    /// R -= (R r) r^T for the new row r, and the energies |R[d]|^2 of the new rest.
    /// [`WIDE`] DOFs at a time, their sums R[d] . r and energies kept in registers over the
    /// g coordinates (then the DOFs left one by one): each DOF's sums add the
    /// coordinates in their order from 0, the numbers of the column-by-column passes.
    #[inline(always)]
    fn deflate(&mut self) {
        let n = self.energy.len();
        let (r, rest, energy) = (&self.r[..], &mut self.rest[..], &mut self.energy[..]);
        let mut d0 = 0;
        while d0 + WIDE <= n {
            deflate_dofs::<WIDE>(rest, n, d0, r, energy);
            d0 += WIDE;
        }
        while d0 + NARROW <= n {
            deflate_dofs::<NARROW>(rest, n, d0, r, energy);
            d0 += NARROW;
        }
        for d0 in d0..n {
            deflate_dofs::<1>(rest, n, d0, r, energy);
        }
    }

    /// Writes into `r` the longest column of I - B^T B (B: the first k rows) and returns
    /// its norm (1 when there is none, k = 0).
    fn rest_direction(&mut self, k: usize, g: usize) -> f64 {
        let mut best = (0.0, 0);
        for j in 0..g {
            self.r.fill(0.0);
            self.r[j] = 1.0;
            project_out(&mut self.r, &self.b[..k * g], &mut self.c[..k], g);
            let nrm = self.r.iter().map(|x| x * x).sum::<f64>().sqrt();
            if nrm > best.0 {
                best = (nrm, j);
            }
        }
        self.r.fill(0.0);
        self.r[best.1] = 1.0;
        project_out(&mut self.r, &self.b[..k * g], &mut self.c[..k], g);
        if best.0 > 0.0 {
            best.0
        } else {
            self.r[0] = 1.0;
            1.0
        }
    }
}

/// DOFs kept in registers at a time by [`Block::deflate`] and [`combine`]: 24 (six
/// AVX2 vectors of independent add chains, enough to hide the add latency), then 8 for
/// what is left, then one by one.
const WIDE: usize = 24;
const NARROW: usize = 8;

/// [`Block::deflate`] of the `W` DOFs from `d0` (`rest`: n x g column-major, g = `r.len()`).
#[inline(always)]
fn deflate_dofs<const W: usize>(rest: &mut [f64], n: usize, d0: usize, r: &[f64], energy: &mut [f64]) {
    let mut c = [0.0f64; W];
    for (j, &rj) in r.iter().enumerate() {
        let col: &[f64; W] = rest[j * n + d0..j * n + d0 + W].try_into().expect("W entries");
        for (c, &x) in c.iter_mut().zip(col) {
            *c += x * rj;
        }
    }
    let mut e = [0.0f64; W];
    for (j, &rj) in r.iter().enumerate() {
        let col: &mut [f64; W] = (&mut rest[j * n + d0..j * n + d0 + W]).try_into().expect("W entries");
        for ((x, &c), e) in col.iter_mut().zip(&c).zip(e.iter_mut()) {
            *x -= c * rj;
            *e += *x * *x;
        }
    }
    energy[d0..d0 + W].copy_from_slice(&e);
}

/// `out` (n, zero on entry) = U r for the columns of `u` (n x g column-major) and the
/// coefficients `r` (g): [`WIDE`] DOFs at a time in registers, each DOF's sum in coordinate
/// order from 0 (the numbers of adding the columns one after the other into `out`).
#[inline(always)]
fn combine(out: &mut [f64], u: &[f64], r: &[f64]) {
    let n = out.len();
    let mut d0 = 0;
    while d0 + WIDE <= n {
        combine_dofs::<WIDE>(out, u, n, d0, r);
        d0 += WIDE;
    }
    while d0 + NARROW <= n {
        combine_dofs::<NARROW>(out, u, n, d0, r);
        d0 += NARROW;
    }
    for d0 in d0..n {
        combine_dofs::<1>(out, u, n, d0, r);
    }
}

#[inline(always)]
fn combine_dofs<const W: usize>(out: &mut [f64], u: &[f64], n: usize, d0: usize, r: &[f64]) {
    let mut acc = [0.0f64; W];
    for (j, &rj) in r.iter().enumerate() {
        let col: &[f64; W] = u[j * n + d0..j * n + d0 + W].try_into().expect("W entries");
        for (a, &x) in acc.iter_mut().zip(col) {
            *a += x * rj;
        }
    }
    out[d0..d0 + W].copy_from_slice(&acc);
}

/// [`Block::canonical`] of a single mode u (n), in place: the sign that makes its
/// largest-energy entry positive, by the same arithmetic (r = w_d / |w_d| = +-1).
/// True when it turned the sign.
fn single(u: &mut [f64], sm: &[f64]) -> bool {
    let w = |d: usize| sm[d] * u[d];
    // the largest energy in 8 independent lanes (the same maximum as a serial fold)
    let mut lanes = [0.0f64; 8];
    let (uc, sc) = (u.chunks_exact(8), sm.chunks_exact(8));
    let (ur, sr) = (uc.remainder(), sc.remainder());
    for (us, ss) in uc.zip(sc) {
        for ((l, &x), &s) in lanes.iter_mut().zip(us).zip(ss) {
            *l = l.max((s * x) * (s * x));
        }
    }
    for (&x, &s) in ur.iter().zip(sr) {
        lanes[0] = lanes[0].max((s * x) * (s * x));
    }
    let top = lanes.iter().fold(0.0f64, |a, &l| a.max(l));
    let cut = top * (1.0 - TIE);
    let piv = (0..u.len()).position(|d| w(d) * w(d) >= cut).unwrap_or(0);
    let x = w(piv);
    let norm = (x * x).sqrt();
    let r = if norm.is_nan() || norm <= 0.0 { 1.0 } else { x / norm };
    for v in u.iter_mut() {
        *v = 0.0 + *v * r;
    }
    r < 0.0
}

/// r -= B^T (B r) for the rows B (k x g row-major; `c`: k scratch).
fn project_out(r: &mut [f64], b: &[f64], c: &mut [f64], g: usize) {
    for (ci, row) in c.iter_mut().zip(b.chunks_exact(g)) {
        *ci = row.iter().zip(r.iter()).map(|(x, y)| x * y).sum();
    }
    for (ci, row) in c.iter().zip(b.chunks_exact(g)) {
        for (x, &y) in r.iter_mut().zip(row) {
            *x -= ci * y;
        }
    }
}

/// The partner map J of translational-tilting modes (Eqs. 34-35): central members
/// (phi, theta, x, y) -> (theta, -phi, y, -x); the planet columns v_i = cos a_i a + sin a_i b
/// (least-squares fit, `numpy.linalg.pinv` with rcond eps max(p, 2)) -> cos a_i b - sin a_i a.
struct TtFit {
    cos: Vec<f64>,
    sin: Vec<f64>,
    /// the two rows of the pinv of the p x 2 basis [cos sin] (p each)
    pinv: [Vec<f64>; 2],
}

impl TtFit {
    fn new(alpha: &[f64]) -> Self {
        let p = alpha.len();
        let cos: Vec<f64> = alpha.iter().map(|a| a.cos()).collect();
        let sin: Vec<f64> = alpha.iter().map(|a| a.sin()).collect();
        let basis = DMatrix::from_fn(p, 2, |i, k| if k == 0 { cos[i] } else { sin[i] });
        let svd = basis.svd(true, true);
        let top = svd.singular_values.iter().fold(0.0f64, |a, &s| a.max(s));
        let cut = f64::EPSILON * p.max(2) as f64 * top;
        let (u, vt) = (svd.u.expect("u asked for"), svd.v_t.expect("v_t asked for"));
        let mut pinv = DMatrix::zeros(2, p);
        for (s, &sv) in svd.singular_values.iter().enumerate() {
            if sv > cut {
                pinv += vt.row(s).transpose() * u.column(s).transpose() / sv;
            }
        }
        let pinv = [0, 1].map(|k| (0..p).map(|i| pinv[(k, i)]).collect());
        TtFit { cos, sin, pinv }
    }

    /// J v of one mode shape v (n) into `out` (resized to n).
    fn partner(&self, v: &[f64], out: &mut Vec<f64>) {
        let p = self.cos.len();
        out.clear();
        out.resize(v.len(), 0.0);
        for &h in &CENTRAL {
            let at = |d| Layout::dof(h, d);
            out[at(PHI)] = v[at(THETA)];
            out[at(THETA)] = -v[at(PHI)];
            out[at(X)] = v[at(Y)];
            out[at(Y)] = -v[at(X)];
        }
        // per DOF d the fit's sums over the planets in planet order, the six DOFs side by side
        let first = Layout::dof(Layout::planet_body(0), 0);
        let (mut a, mut b) = ([0.0f64; DOFS], [0.0f64; DOFS]);
        for ((block, &p0), &p1) in v[first..first + DOFS * p].chunks_exact(DOFS).zip(&self.pinv[0]).zip(&self.pinv[1]) {
            for ((a, b), &x) in a.iter_mut().zip(b.iter_mut()).zip(block) {
                *a += p0 * x;
                *b += p1 * x;
            }
        }
        for ((block, &c), &s) in out[first..first + DOFS * p].chunks_exact_mut(DOFS).zip(&self.cos).zip(&self.sin) {
            for ((o, &a), &b) in block.iter_mut().zip(&a).zip(&b) {
                *o = c * b - s * a;
            }
        }
    }
}

#[cfg(test)]
#[path = "canonical_tests.rs"]
mod tests;
