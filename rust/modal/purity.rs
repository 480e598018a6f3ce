//! Best mode type and its purity per mode, the batch engine's copy of
//! `python/planetmodes/classify.py` (same definitions, same numbers).
//!
//! Purity of a type = fraction of the mode's kinetic energy in the M-orthogonal
//! projection onto the type's subspace: RA (central beta, z; planet pattern 1),
//! TT (central phi, theta, x, y; patterns cos, sin), P (central still; the best
//! rank-one part of the planet motion orthogonal to 1, cos, sin).

use nalgebra::{DMatrix, Matrix2, Matrix3, Matrix6, SymmetricEigen, Vector2, Vector3};

use crate::modal::structured::{PLANET, RA, TT};
use crate::model::{Layout, BETA, CENTRAL, DOFS, FIRST_PLANET, PHI, THETA, X, Y, Z};

const RA_CENTRAL: [usize; 2] = [BETA, Z];
const TT_CENTRAL: [usize; 4] = [PHI, THETA, X, Y];

/// Per-gear data for the projections: patterns and per-DOF pseudo-inverse Gram matrices.
pub struct PurityBasis {
    p: usize,
    /// m of planet i, DOF d at [6 i + d]
    w: Vec<f64>,
    /// sqrt(w)
    sqrt_w: Vec<f64>,
    /// patterns 1, cos, sin: [k][i]
    pats: [Vec<f64>; 3],
    /// per DOF: pinv(B^T W B) for B = [1], [cos sin], [1 cos sin]
    pinv_ra: [f64; 6],
    pinv_tt: [Matrix2<f64>; 6],
    pinv_all: [Matrix3<f64>; 6],
}

/// numpy.linalg.pinv(g, rcond=1e-12) for a symmetric positive semi-definite g.
fn pinv_psd(g: DMatrix<f64>) -> DMatrix<f64> {
    let e = SymmetricEigen::new(g);
    let top = e.eigenvalues.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut inv = e.eigenvalues.clone();
    for v in inv.iter_mut() {
        *v = if v.abs() > 1e-12 * top { 1.0 / *v } else { 0.0 };
    }
    &e.eigenvectors * DMatrix::from_diagonal(&inv) * e.eigenvectors.transpose()
}

impl PurityBasis {
    /// `alpha`: planet angles (rad); `m`: the n diagonal masses of the gear.
    pub fn new(alpha: &[f64], m: &[f64]) -> Self {
        let p = alpha.len();
        let w = m[Layout::dof(FIRST_PLANET, PHI)..Layout::dof(FIRST_PLANET + p, PHI)].to_vec();
        let pats = [vec![1.0; p], alpha.iter().map(|a| a.cos()).collect(), alpha.iter().map(|a| a.sin()).collect()];
        let gram = |d: usize, ks: &[usize]| {
            DMatrix::from_fn(ks.len(), ks.len(), |a, b| (0..p).map(|i| pats[ks[a]][i] * pats[ks[b]][i] * w[DOFS * i + d]).sum())
        };
        let pinv_ra = std::array::from_fn(|d| pinv_psd(gram(d, &[0]))[(0, 0)]);
        let pinv_tt = std::array::from_fn(|d| pinv_psd(gram(d, &[1, 2])).fixed_view::<2, 2>(0, 0).into_owned());
        let pinv_all = std::array::from_fn(|d| pinv_psd(gram(d, &[0, 1, 2])).fixed_view::<3, 3>(0, 0).into_owned());
        let sqrt_w = w.iter().map(|v| v.sqrt()).collect();
        PurityBasis { p, pinv_ra, pinv_tt, pinv_all, w, sqrt_w, pats }
    }

    /// Kinetic-energy fractions of mode `q` in the RA subspace, the TT subspace and the
    /// (linear) complement of both. Per planet DOF the three W-orthogonal projections
    /// share their right-hand sides r = B^T W v: the energy of a projection is
    /// r^T pinv(B^T W B) r, and the complement's is v^T W v minus that of [1 cos sin].
    fn fractions(&self, q: &[f64], m: &[f64]) -> (f64, [f64; 3]) {
        self.fractions_and_residual(q, m, None)
    }

    /// [`Self::fractions`], and the weighted complement residual of [`Self::residual`]
    /// into `resid` (6 p) when given, from the same right-hand sides (the same numbers
    /// as computing them apart).
    #[inline(always)]
    fn fractions_and_residual(&self, q: &[f64], m: &[f64], resid: Option<&mut [f64]>) -> (f64, [f64; 3]) {
        // 8 independent partial sums (a serial sum would be a 4-cycle add chain per entry)
        let mut acc = [0.0f64; 8];
        for (qs, ms) in q.chunks(8).zip(m.chunks(8)) {
            for ((a, &x), &w) in acc.iter_mut().zip(qs).zip(ms) {
                *a += x * x * w;
            }
        }
        let total: f64 = acc.iter().sum();
        let total = if total > 0.0 { total } else { 1.0 };
        let central = |dofs: &[usize]| CENTRAL.iter().map(|&h| dofs.iter().map(|&d| q[Layout::dof(h, d)].powi(2) * m[Layout::dof(h, d)]).sum::<f64>()).sum::<f64>();
        let (mut e_ra, mut e_tt) = (central(&RA_CENTRAL), central(&TT_CENTRAL));
        let mut e_rest = 0.0;
        let (rs, vwvs) = self.rhs_all(q);
        let mut cs = [Vector3::zeros(); DOFS];
        for d in 0..DOFS {
            let (r, vwv) = (rs[d], vwvs[d]);
            let rt = Vector2::new(r.y, r.z);
            e_ra += r.x * r.x * self.pinv_ra[d];
            e_tt += rt.dot(&(self.pinv_tt[d] * rt));
            let c = self.pinv_all[d] * r;
            e_rest += (vwv - r.dot(&c)).max(0.0);
            cs[d] = c;
        }
        if let Some(resid) = resid {
            self.residual_all(q, &cs, resid);
        }
        (total, [e_ra / total, e_tt / total, e_rest / total])
    }

    /// r = B^T W v for the planet column v of DOF `d` of mode `q` (B = [1 cos sin]),
    /// and v^T W v.
    #[inline(always)]
    fn rhs(&self, q: &[f64], d: usize) -> (Vector3<f64>, f64) {
        let (mut r, mut vwv) = (Vector3::zeros(), 0.0);
        for i in 0..self.p {
            let v = q[Layout::dof(Layout::planet_body(i), d)];
            let wv = self.w[DOFS * i + d] * v;
            r += Vector3::new(self.pats[0][i], self.pats[1][i], self.pats[2][i]) * wv;
            vwv += wv * v;
        }
        (r, vwv)
    }

    /// [`Self::rhs`] of every DOF in one pass over the planets (each DOF's sums in the
    /// same order: the same numbers).
    #[inline(always)]
    fn rhs_all(&self, q: &[f64]) -> ([Vector3<f64>; DOFS], [f64; DOFS]) {
        let (mut r, mut vwv) = ([Vector3::zeros(); DOFS], [0.0; DOFS]);
        for i in 0..self.p {
            let at = Layout::dof(Layout::planet_body(i), 0);
            let (v, w) = (&q[at..at + DOFS], &self.w[DOFS * i..DOFS * (i + 1)]);
            let pat = Vector3::new(self.pats[0][i], self.pats[1][i], self.pats[2][i]);
            for d in 0..DOFS {
                let wv = w[d] * v[d];
                r[d] += pat * wv;
                vwv[d] += wv * v[d];
            }
        }
        (r, vwv)
    }

    /// The weighted complement residual of mode `q` (DOF-major 6 x p) into `resid`.
    fn residual(&self, q: &[f64], resid: &mut [f64]) {
        for d in 0..DOFS {
            let c = self.pinv_all[d] * self.rhs(q, d).0;
            self.residual_row(q, d, &c, resid);
        }
    }

    /// Every row of the residual ([`Self::residual_row`] for d = 0..6 with the
    /// coefficients `c[d]`), over slices cut to length once (no index checks in the
    /// loop): the same arithmetic per entry, the same numbers.
    #[inline(always)]
    fn residual_all(&self, q: &[f64], c: &[Vector3<f64>; DOFS], resid: &mut [f64]) {
        let p = self.p;
        let first = Layout::dof(Layout::planet_body(0), 0);
        let (q, sw) = (&q[first..first + DOFS * p], &self.sqrt_w[..DOFS * p]);
        let (p0, p1, p2) = (&self.pats[0][..p], &self.pats[1][..p], &self.pats[2][..p]);
        for (d, (row, c)) in resid[..DOFS * p].chunks_exact_mut(p.max(1)).zip(c).enumerate() {
            let (cx, cy, cz) = (c.x, c.y, c.z);
            for ((((o, (qi, wi)), &a), &b), &e) in row.iter_mut().zip(q.chunks_exact(DOFS).zip(sw.chunks_exact(DOFS))).zip(p0).zip(p1).zip(p2) {
                let proj = cx * a + cy * b + cz * e;
                *o = (qi[d] - proj) * wi[d];
            }
        }
    }

    /// Row `d` of the residual: the planet column of DOF `d` minus its projection with
    /// coefficients `c` on [1 cos sin], weighted by sqrt(m).
    #[inline(always)]
    fn residual_row(&self, q: &[f64], d: usize, c: &Vector3<f64>, resid: &mut [f64]) {
        let p = self.p;
        for i in 0..p {
            let proj = c.x * self.pats[0][i] + c.y * self.pats[1][i] + c.z * self.pats[2][i];
            resid[d * p + i] = (q[Layout::dof(Layout::planet_body(i), d)] - proj) * self.sqrt_w[DOFS * i + d];
        }
    }

    /// (best type, its purity) of one mode shape `q` (n) with masses `m` (n).
    /// Ties go to the first of RA, TT, P, as numpy's argmax does.
    /// `scratch` is reused between calls (no allocation once grown).
    pub fn best(&self, q: &[f64], m: &[f64], scratch: &mut Vec<f64>) -> (u8, f64) {
        let (total, [ra, tt, rest]) = self.fractions(q, m);
        let (ty, pur) = if tt > ra { (TT, tt) } else { (RA, ra) };
        // P purity (largest squared singular value of the residual) <= rest: only
        // worth the 6x6 eigen-solve when it can win
        if rest <= pur {
            return (ty, pur.clamp(0.0, 1.0));
        }
        let sigma1 = self.planet_fraction(q, total, scratch);
        if sigma1 > pur {
            (PLANET, sigma1.clamp(0.0, 1.0))
        } else {
            (ty, pur.clamp(0.0, 1.0))
        }
    }

    /// [`Self::purities`] of every column j of `q` (n x N column-major, n = `m.len()`,
    /// N = `exact.len()`), except that a column with `exact[j]` = Some(t) gets the unit
    /// purities of type t. Compiled for AVX2 when the CPU has it (the same numbers: no
    /// FMA, every sum in the same order).
    pub fn purities_of(&self, q: &[f64], m: &[f64], exact: &[Option<u8>], scratch: &mut Vec<f64>) -> Vec<[f64; 3]> {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the feature was detected at run time.
                return unsafe { self.purities_of_avx2(q, m, exact, scratch) };
            }
        }
        self.purities_of_any(q, m, exact, scratch)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn purities_of_avx2(&self, q: &[f64], m: &[f64], exact: &[Option<u8>], scratch: &mut Vec<f64>) -> Vec<[f64; 3]> {
        self.purities_of_any(q, m, exact, scratch)
    }

    #[inline(always)]
    fn purities_of_any(&self, q: &[f64], m: &[f64], exact: &[Option<u8>], scratch: &mut Vec<f64>) -> Vec<[f64; 3]> {
        // a plain loop: an iterator adapter's fold would be a function of its own,
        // compiled without the caller's features
        let n = m.len();
        let mut out = Vec::with_capacity(exact.len());
        for (j, e) in exact.iter().enumerate() {
            out.push(match *e {
                Some(t) => {
                    let mut unit = [0.0; 3];
                    unit[t as usize] = 1.0;
                    unit
                }
                None => self.purities(&q[j * n..(j + 1) * n], m, scratch),
            });
        }
        out
    }

    /// Purity of mode `q` for each type, [RA, TT, P] in [0, 1]: the numbers of
    /// `classify.type_purities` (the P purity always computed, unlike in `best`). Used by
    /// the binding `_core.type_purities` (the single-gear path).
    #[cfg_attr(not(feature = "python"), allow(dead_code))]
    #[inline(always)]
    pub fn purities(&self, q: &[f64], m: &[f64], scratch: &mut Vec<f64>) -> [f64; 3] {
        scratch.resize(DOFS * self.p, 0.0);
        let (total, [ra, tt, _]) = self.fractions_and_residual(q, m, Some(&mut scratch[..]));
        [ra, tt, self.residual_fraction(&scratch[..DOFS * self.p], total)].map(|v| v.clamp(0.0, 1.0))
    }

    /// The P purity of mode `q`: the largest squared singular value of its weighted
    /// complement residual (the top eigenvalue of its 6 x 6 Gram) over the mode's energy.
    fn planet_fraction(&self, q: &[f64], total: f64, scratch: &mut Vec<f64>) -> f64 {
        let p = self.p;
        scratch.resize(DOFS * p, 0.0);
        self.residual(q, scratch);
        self.residual_fraction(&scratch[..DOFS * p], total)
    }

    /// [`Self::planet_fraction`] of the residual `resid` (6 p, DOF-major). The Gram is
    /// symmetric: each off-diagonal sum is formed once (the same products, so the same
    /// matrix as summing both halves). The 21 sums run side by side over the planets
    /// (independent accumulators, not 21 serial chains one after the other); each still
    /// adds its products in planet order from the first, so its bits are those of the
    /// dot product (`Iterator::sum`'s start -0.0 adds nothing).
    #[inline(always)]
    fn residual_fraction(&self, resid: &[f64], total: f64) -> f64 {
        let p = self.p;
        let mut acc = [0.0f64; 21];
        if p > 0 {
            let col = |i: usize| -> [f64; DOFS] { std::array::from_fn(|a| resid[a * p + i]) };
            let x = col(0);
            let mut k = 0;
            for a in 0..DOFS {
                for b in a..DOFS {
                    acc[k] = x[a] * x[b];
                    k += 1;
                }
            }
            for i in 1..p {
                let x = col(i);
                let mut k = 0;
                for a in 0..DOFS {
                    for b in a..DOFS {
                        acc[k] += x[a] * x[b];
                        k += 1;
                    }
                }
            }
        }
        let mut g = Matrix6::<f64>::zeros();
        let mut k = 0;
        for a in 0..DOFS {
            for b in a..DOFS {
                g[(a, b)] = acc[k];
                g[(b, a)] = acc[k];
                k += 1;
            }
        }
        top_eigenvalue(&g) / total
    }

    /// Best type and purity of the modes of one gear (`vals` ascending, N of them;
    /// `vecs` n*N column-major, n = `m.len()` DOFs: N < n when DOFs are held), written
    /// to `types` and `purity`.
    ///
    /// A degenerate group (the rule of `classify.degenerate_groups`) that holds modes of
    /// several types (an accidental degeneracy, e.g. of a spur gear) has no meaningful
    /// per-vector purity in an arbitrary basis; when its summed type fractions split it
    /// cleanly (each within `SPLIT_TOL` of a whole number of modes) its members are
    /// labelled RA, TT, P in that order with the group's mean fraction per type, as
    /// `classify.canonical_shapes` orders the split basis.
    ///
    /// Only the `k` lowest modes are classified (`vecs`: their n*k shapes; `types`,
    /// `purity`: k; k = N for all), the group tolerance that of all the modes `vals`: `k`
    /// should end a group ([`group_end`]) for the labels of a split group to be those of
    /// the whole run.
    #[allow(clippy::too_many_arguments)]
    pub fn classify_lowest(&self, vals: &[f64], k: usize, vecs: &[f64], m: &[f64], types: &mut [u8], purity: &mut [f64], scratch: &mut Vec<f64>) {
        let dofs = m.len();
        let atol = GROUP_ATOL * vals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let (vals, n) = (&vals[..k], k);
        for j in 0..n {
            let (t, pu) = self.best(&vecs[j * dofs..(j + 1) * dofs], m, scratch);
            types[j] = t;
            purity[j] = pu;
        }
        let mut start = 0;
        while start < n {
            let end = group_end(vals, start + 1, atol);
            if end - start > 1 {
                self.split_group(start, end, vecs, m, types, purity);
            }
            start = end;
        }
    }

    fn split_group(&self, start: usize, end: usize, vecs: &[f64], m: &[f64], types: &mut [u8], purity: &mut [f64]) {
        let n = m.len();
        let mut sum = [0.0; 3];
        for j in start..end {
            let (_, f) = self.fractions(&vecs[j * n..(j + 1) * n], m);
            for t in 0..3 {
                sum[t] += f[t];
            }
        }
        let counts = sum.map(|s| s.round());
        let clean = sum.iter().zip(&counts).all(|(s, c)| (s - c).abs() <= SPLIT_TOL * (end - start) as f64);
        let kinds = counts.iter().filter(|&&c| c > 0.0).count();
        if !clean || kinds < 2 || counts.iter().sum::<f64>() as usize != end - start {
            return;
        }
        let mut j = start;
        for (t, code) in [RA, TT, PLANET].into_iter().enumerate() {
            for _ in 0..counts[t] as usize {
                types[j] = code;
                purity[j] = (sum[t] / counts[t]).clamp(0.0, 1.0);
                j += 1;
            }
        }
    }
}

/// Largest eigenvalue of the positive semi-definite `g`. The residual of a planet
/// mode is nearly rank one, so power iteration converges in a few steps; it stops
/// when the Rayleigh quotient is certified to 1e-15 relative (its error is at most
/// res^2 / gap, and no other eigenvalue exceeds trace - lambda), otherwise the
/// dense symmetric eigenvalues decide.
///
/// Certification needs a Rayleigh quotient above trace / 2 (gap > 0), and no Rayleigh
/// quotient exceeds the largest absolute row sum (Gershgorin; the margin covers round-off).
/// When that bound is below trace / 2 (a spread spectrum: the round-off residual of a mode
/// of another type) no iteration can certify, and the dense solve decides after the first
/// step: the same number as after all the iterations.
#[inline(always)]
fn top_eigenvalue(g: &Matrix6<f64>) -> f64 {
    let trace = g.trace();
    if !(trace > 0.0) {
        return g.symmetric_eigenvalues().max();
    }
    let k = g.diagonal().imax();
    let mut x = g.column(k).into_owned();
    for it in 0..16 {
        let norm = x.norm();
        if !(norm > 0.0) {
            break;
        }
        x /= norm;
        let y = g * x;
        let rq = x.dot(&y);
        let res = (y - x * rq).norm();
        let gap = 2.0 * rq - trace - 2.0 * res;
        if gap > 0.0 && res * res <= 1e-15 * rq * gap {
            return rq;
        }
        // the Gershgorin test after the first step (which certifies most modes): an
        // iteration that cannot certify is not tried again (a certified first step is
        // above trace / 2, so the test would not have stopped it: the same numbers)
        if it == 0 {
            let rows = (0..6).map(|a| g.row(a).iter().map(|v| v.abs()).sum::<f64>()).fold(0.0f64, f64::max);
            if rows * (1.0 + 1e-10) < 0.5 * trace {
                return g.symmetric_eigenvalues().max();
            }
        }
        x = y;
    }
    g.symmetric_eigenvalues().max()
}

/// The end of the degenerate group (the rule of `classify.degenerate_groups`: a chain of
/// ascending eigenvalues each within `GROUP_RTOL |lambda| + atol` of the previous one)
/// that holds mode `end - 1` of `vals`, scanning from `end`; `atol` = `GROUP_ATOL` times
/// the largest |eigenvalue| (of all the sample's modes).
pub fn group_end(vals: &[f64], end: usize, atol: f64) -> usize {
    group_end_rtol(vals, end, GROUP_RTOL, atol)
}

/// [`group_end`] with the relative tolerance `rtol` in place of `GROUP_RTOL`.
pub fn group_end_rtol(vals: &[f64], mut end: usize, rtol: f64, atol: f64) -> usize {
    while end < vals.len() && (vals[end] - vals[end - 1]).abs() <= rtol * vals[end].abs() + atol {
        end += 1;
    }
    end
}

/// The code of "mixed" in the type codes of [`mode_class`] (after RA, TT, P: the index of
/// `MIXED` in `classify.CLASS_NAMES`, `schema.TYPES` then "mixed").
#[cfg_attr(not(feature = "python"), allow(dead_code))]
pub const MIXED: u8 = 3;

/// Index of the largest of the purities `p` [RA, TT, P], the first on ties and the first
/// NaN if any: numpy's argmax, the rule of `classify.classify`.
pub fn argmax(p: &[f64; 3]) -> usize {
    let mut k = 0;
    for t in 1..3 {
        if p[k].is_nan() {
            return k;
        }
        if p[t] > p[k] || p[t].is_nan() {
            k = t;
        }
    }
    k
}

/// The classification of one mode from its purities `p` [RA, TT, P] (`classify.classify`'s
/// rule, the one the single-gear path takes in the core): (type code, best purity, best
/// type code), the best type by [`argmax`], and the type [`MIXED`] where the best purity is
/// below `min_purity` (or NaN), else the best type. Used by the bindings
/// (`_core.mode_classes`, `_core.gear_modes`).
#[cfg_attr(not(feature = "python"), allow(dead_code))]
pub fn mode_class(p: &[f64; 3], min_purity: f64) -> (u8, f64, u8) {
    let best = argmax(p);
    let purity = p[best];
    let ty = if purity >= min_purity { best as u8 } else { MIXED };
    (ty, purity, best as u8)
}

/// Relative eigenvalue tolerance of a degenerate group (`planetmodes.schema.GROUP_RTOL`).
pub const GROUP_RTOL: f64 = 1e-8;
/// Absolute part of the group tolerance, relative to the largest |eigenvalue| (groups the
/// rigid-body zeros; `planetmodes.schema.GROUP_ATOL`).
pub const GROUP_ATOL: f64 = 1e-12;
/// How close to whole numbers a group's summed type fractions must be to split it.
pub const SPLIT_TOL: f64 = 1e-6;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn purities_agree_with_the_best_type() {
        // the Table 1 gear: every mode's best type and purity are those of `best`
        let (layout, params) = crate::model::example_gear(4, 0.024);
        let n = layout.n_dof();
        let mut m = vec![0.0; n];
        crate::model::mass_diagonal(&layout, &params, &mut m);
        let alpha: Vec<f64> = (0..4).map(|i| i as f64 * std::f64::consts::FRAC_PI_2).collect();
        let basis = PurityBasis::new(&alpha, &m);
        let mut solver = crate::modal::factored::FactoredSolver::new(&layout);
        let (mut vals, mut vecs, mut bounds) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n]);
        solver.solve(&params, &mut vals, Some(&mut vecs), &mut bounds).unwrap();
        let mut scratch = Vec::new();
        for j in 0..n {
            let q = &vecs[j * n..(j + 1) * n];
            let all = basis.purities(q, &m, &mut scratch);
            let (t, p) = basis.best(q, &m, &mut scratch);
            let top = all.iter().cloned().fold(0.0f64, f64::max);
            assert!((top - p).abs() < 1e-12 && (all[t as usize] - p).abs() < 1e-12, "mode {j}: {all:?} vs ({t}, {p})");
            // the fused residual of `purities` is `best`'s, bit for bit
            let (total, _) = basis.fractions(q, &m);
            assert_eq!(all[2].to_bits(), basis.planet_fraction(q, total, &mut scratch).clamp(0.0, 1.0).to_bits());
        }
    }

    #[test]
    fn mode_class_is_numpys_argmax_and_the_threshold() {
        let nan = f64::NAN;
        // the first on ties, the first NaN wherever it is
        assert_eq!(argmax(&[0.5, 0.5, 0.2]), 0);
        assert_eq!(argmax(&[0.1, 0.7, 0.7]), 1);
        assert_eq!(argmax(&[0.1, 0.2, 0.7]), 2);
        assert_eq!(argmax(&[nan, 0.95, 0.0]), 0);
        assert_eq!(argmax(&[0.5, nan, 0.9]), 1);
        assert_eq!(argmax(&[0.5, 0.9, nan]), 2);
        assert_eq!(mode_class(&[0.05, 0.95, 0.0], 0.9), (TT, 0.95, TT));
        assert_eq!(mode_class(&[0.3, 0.3, 0.4], 0.9), (MIXED, 0.4, PLANET));
        assert_eq!(mode_class(&[0.9, 0.1, 0.0], 0.9), (RA, 0.9, RA));   // at the threshold: typed
        let (ty, pu, best) = mode_class(&[0.5, nan, 0.9], 0.0);
        assert!(ty == MIXED && pu.is_nan() && best == TT);
    }

    #[test]
    fn residual_gram_is_the_dot_products_bit_for_bit() {
        // the side-by-side sums of `residual_fraction` against the dot products of the rows
        let (layout, params) = crate::model::example_gear(5, 0.024);
        let mut m = vec![0.0; layout.n_dof()];
        crate::model::mass_diagonal(&layout, &params, &mut m);
        let alpha: Vec<f64> = (0..5).map(|i| 0.3 + 1.2 * i as f64).collect();
        let basis = PurityBasis::new(&alpha, &m);
        let resid: Vec<f64> = (0..DOFS * 5).map(|k| ((k * 7919) % 23) as f64 / 7.0 - 1.5 + 1e-3 * k as f64).collect();
        let mut g = Matrix6::<f64>::zeros();
        for a in 0..DOFS {
            for b in 0..DOFS {
                g[(a, b)] = resid[a * 5..(a + 1) * 5].iter().zip(&resid[b * 5..(b + 1) * 5]).map(|(x, y)| x * y).sum::<f64>();
            }
        }
        assert_eq!(basis.residual_fraction(&resid, 2.0).to_bits(), (top_eigenvalue(&g) / 2.0).to_bits());
    }

    #[test]
    fn top_eigenvalue_matches_the_dense_solve() {
        // nearly rank one (a planet mode), spread (falls back), zero
        let u = nalgebra::Vector6::new(1.0, -2.0, 0.5, 3.0, 0.1, -1.0);
        let v = nalgebra::Vector6::new(0.3, 0.2, -1.0, 0.0, 2.0, 0.4);
        for (a, b) in [(1.0, 1e-6), (1.0, 0.3), (1.0, 1.0), (0.0, 0.0)] {
            let g: Matrix6<f64> = u * u.transpose() * a + v * v.transpose() * b + Matrix6::identity() * (b * 1e-3);
            let want = g.symmetric_eigenvalues().max();
            let got = top_eigenvalue(&g);
            assert!((got - want).abs() <= 1e-14 * want.abs().max(1e-300), "a={a} b={b}: {got} vs {want}");
        }
        // a spread spectrum (row sums below trace / 2): the dense solve's number exactly
        let g = Matrix6::<f64>::from_diagonal(&nalgebra::Vector6::new(1.0, 1.1, 0.9, 1.2, 0.8, 1.05)) + Matrix6::repeat(1e-3);
        assert_eq!(top_eigenvalue(&g).to_bits(), g.symmetric_eigenvalues().max().to_bits());
    }
}
