//! Structured solver for tuned gears with equally spaced planets (Section 3.3), at
//! the accurate path's relative accuracy.
//!
//! Algorithm:
//! 1. the gear must qualify (`tuned.rs`: p >= 3 identical, equally spaced planets);
//!    it is seen through three virtual planets, and in the symmetry-adapted basis `Y`
//!    of [`super::structured_basis`] K splits into three small problems:
//!    rotational-axial (12, Eq. 57), translational-tilting (24, Eq. 78, every
//!    eigenvalue double) and planet modes (6, Eq. 86, each eigenvalue (p - 3)-fold);
//! 2. each problem is factored, `F_T = diag(sqrt k) B Y_T M_T^-1/2`, and solved by the
//!    Jacobi SVD with a structural zero count and an error bound per eigenvalue
//!    ([`super::structured_factor`], the rules of `factored.rs`), so every eigenvalue
//!    agrees with the full accurate solve to its bound (`n_T eps kappa(G_T)`, about
//!    1e-13 on the paper's gear); [`StructuredSolver::solve_fast`] forms the reduced K
//!    instead (the fast path's `eps lambda_max` accuracy, [`super::structured_fast`]);
//! 3. the reduced eigenvalues are merged in ascending order by (value, type); each
//!    stands for its full modes (an RA mode one, a TT value two, a planet-mode value
//!    one per pattern 3..p, equal values interleaved by pattern), expanded to the
//!    M-orthonormal `q = Y u` with the sign rule of the full solvers. The zero count is
//!    `z_RA + z_TT + (p - 3) z_P`, the structural zeros of the three problems.

use crate::error::SolveError;
use crate::model::{mass_diagonal, Layout, DOFS, FIRST_PLANET};

use crate::linalg::eigen::{amax_finite, apply_sign_rule};
use super::structured_basis::{patterns, Col, Virtual, OTHER};
use super::canonical::canonical_modes_known;
use super::structured_canonical::{Known, PatternCanon};
use super::structured_factor::TypeFactor;
use super::structured_fast::FastReduction;
use super::tuned::parameter_reason;

/// Mode type codes, shared with Python (`classify.py`).
pub const RA: u8 = 0;
pub const TT: u8 = 1;
pub const PLANET: u8 = 2;

pub use super::tuned::{not_tuned_reason, not_tuned_reason_with};

/// Modes of a tuned, equally spaced gear, ascending.
pub struct StructuredModes {
    /// rad^2/s^2, n; the first `n_zero` are exactly 0.0
    pub eigenvalues: Vec<f64>,
    /// M-orthonormal shapes, n x n column-major (None when `vectors` is false)
    pub shapes: Option<Vec<f64>>,
    /// RA, TT or PLANET per mode
    pub types: Vec<u8>,
    /// the structural zero count (rigid-body modes)
    pub n_zero: usize,
    /// relative error bound of each eigenvalue (0 for the structural zeros)
    pub bounds: Vec<f64>,
}

/// The reduced modes of the three problems (RA, TT, planet): eigenvalues (12, 24, 6:
/// a TT pair as two equal entries), their bounds, and reduced M-orthonormal vectors
/// (column-major, one column per entry, in the columns of `structured_basis`).
pub(super) struct ReducedModes {
    pub(super) vals: [Vec<f64>; 3],
    pub(super) bounds: [Vec<f64>; 3],
    pub(super) vecs: [Vec<f64>; 3],
}

/// One reduced eigenvalue in the merged order.
#[derive(Clone, Copy)]
struct Pick {
    value: f64,
    ty: u8,
    /// index of the eigenvalue in its reduced problem
    j: usize,
}

/// How the reduced vectors of one problem expand to modes, `q = Y u`: each central
/// column is one DOF of q; the planet columns come in groups of one pattern, one
/// column per planet DOF, so the block of planet i is `sum_groups pattern_i u_group`, a
/// structured product (never the dense n x n_T `Y`).
struct Expansion {
    /// (column, DOF of q) of each central column
    central: Vec<(usize, usize)>,
    /// per group, in column order: its pattern and the column of each planet DOF
    groups: Vec<(usize, [usize; DOFS])>,
}

impl Expansion {
    /// The expansion of the columns `cols` (a problem's full set: every planet
    /// pattern with all six DOFs).
    fn new(cols: &[Col]) -> Self {
        let mut central = Vec::new();
        let mut groups: Vec<(usize, [Option<usize>; DOFS])> = Vec::new();
        for (k, &c) in cols.iter().enumerate() {
            match c {
                Col::Central { body, dof } => central.push((k, Layout::dof(body, dof))),
                Col::Planet { pattern, dof } => match groups.iter_mut().find(|(w, _)| *w == pattern) {
                    Some((_, at)) => at[dof] = Some(k),
                    None => {
                        let mut at = [None; DOFS];
                        at[dof] = Some(k);
                        groups.push((pattern, at));
                    }
                },
            }
        }
        let groups = groups.into_iter().map(|(w, at)| (w, at.map(|k| k.expect("a planet pattern has a column for each planet DOF")))).collect();
        Expansion { central, groups }
    }
}

/// The structured solver with its buffers, for repeated solves of one layout.
pub struct StructuredSolver {
    layout: Layout,
    virt: Virtual,
    m: Vec<f64>,
    /// the factored problems RA, TT, planet, and the expansion of their vectors
    factors: [TypeFactor; 3],
    expansions: [Expansion; 3],
    fast: FastReduction,
    reduced: ReducedModes,
    order: Vec<Pick>,
    /// the planet patterns (`structured_basis::patterns`, p x p row-major: pattern w
    /// at planet i is `pats[w * p + i]`) of the planet angles whose bits are `pat_angles`
    pats: Vec<f64>,
    pat_angles: Vec<u64>,
    /// max |pattern w| of each
    pat_max: Vec<f64>,
    /// the pattern part of the canonical basis of planet-mode groups, of `pats`
    canon: PatternCanon,
    /// per mode of the last solve with shapes: which reduced eigenvector and pattern it
    /// is ([`ModeColumn`]; empty after a solve without shapes)
    columns: Vec<ModeColumn>,
}

/// What one mode of a structured solve is: the type `ty`, the eigenspace `id` of its
/// reduced eigenvalue (the index of the reduced eigenvector `j`, a TT pair counted once:
/// the modes of one id span one eigenspace lying in the type's subspace), `j`, and the
/// planet pattern `w` of a planet mode (0 otherwise).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ModeColumn {
    pub(crate) ty: u8,
    pub(crate) id: usize,
    pub(crate) j: usize,
    pub(crate) w: usize,
}

/// The sizes of the three reduced problems.
const SIZES: [usize; 3] = [12, 24, 6];

impl StructuredSolver {
    pub fn new(l: &Layout) -> Self {
        let virt = Virtual::new(l);
        let factors = [RA, TT, PLANET].map(|t| TypeFactor::new(t, &virt.layout));
        let expansions = [0, 1, 2].map(|t| Expansion::new(&factors[t].cols));
        StructuredSolver {
            layout: l.clone(),
            m: vec![0.0; l.n_dof()],
            factors,
            expansions,
            pats: vec![0.0; l.planets * l.planets],
            pat_angles: Vec::with_capacity(l.planets),
            pat_max: vec![0.0; l.planets],
            canon: PatternCanon::new(&[], 0),
            columns: Vec::with_capacity(l.n_dof()),
            fast: FastReduction::new(l),
            virt,
            reduced: ReducedModes { vals: SIZES.map(|n| vec![0.0; n]), bounds: SIZES.map(|n| vec![0.0; n]), vecs: SIZES.map(|n| vec![0.0; n * n]) },
            order: Vec::with_capacity(42),
        }
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The structure of the modes of the last solve with shapes (which reduced
    /// eigenvector and pattern each mode is), for the canonical basis on the factors
    /// ([`super::structured_canonical`]); None after a solve without shapes.
    fn known(&self) -> Option<Known<'_>> {
        let n = self.layout.n_dof();
        (self.columns.len() == n).then(|| Known { columns: &self.columns, planet_vecs: &self.reduced.vecs[2], canon: &self.canon, p: self.layout.planets })
    }

    /// The canonical basis (`modal::canonical`, the rule of `classify.canonical_shapes`)
    /// of the modes of the last solve with shapes: `x` the gear solved, `vals` and `q`
    /// (n x n column-major, overwritten) its eigenvalues and shapes as returned, `rtol`
    /// the relative group tolerance. Returns per mode the size of its degenerate group
    /// and its purities [RA, TT, P], or None (`q` unchanged) when a group is not of one
    /// type or the last solve had no shapes. On the solve's factors
    /// ([`super::structured_canonical`]): the same results as the dense rule to round-off.
    pub fn canonical(&self, x: &[f64], vals: &[f64], q: &mut [f64], rtol: f64) -> Option<(Vec<usize>, Vec<[f64; 3]>)> {
        let n = self.layout.n_dof();
        if vals.len() != n || q.len() != n * n {
            return None;
        }
        let known = self.known()?;
        let c = canonical_modes_known(&x[self.layout.planet_angles()], &self.m, vals, q, rtol, &known)?;
        Some((c.multiplicity, c.purities))
    }

    /// [`StructuredSolver::solve`] into newly allocated outputs.
    pub fn modes(&mut self, x: &[f64], vectors: bool) -> Result<StructuredModes, SolveError> {
        let n = self.layout.n_dof();
        let (mut vals, mut types, mut bounds) = (vec![0.0; n], vec![0u8; n], vec![0.0; n]);
        let mut shapes = vectors.then(|| vec![0.0; n * n]);
        let n_zero = self.solve(x, &mut vals, &mut types, shapes.as_deref_mut(), &mut bounds)?;
        Ok(StructuredModes { eigenvalues: vals, shapes, types, n_zero, bounds })
    }

    /// Every mode of the tuned gear `x` from the factored reduced problems: ascending
    /// eigenvalues (rad^2/s^2) and types into `vals` and `types`, relative error bounds
    /// into `bounds` (n each) and, with `shapes` (n*n column-major), the M-orthonormal
    /// modes. Returns the structural zero count (the first eigenvalues, exactly 0.0).
    pub fn solve(&mut self, x: &[f64], vals: &mut [f64], types: &mut [u8], shapes: Option<&mut [f64]>, bounds: &mut [f64]) -> Result<usize, SolveError> {
        self.prepare(x, vals, types, &shapes)?;
        if bounds.len() != vals.len() {
            return Err(SolveError::InvalidInput(format!("bounds: expected length {}, got {}", vals.len(), bounds.len())));
        }
        let p = self.layout.planets;
        let inv_l = self.virt.inverse_moment_arm();
        let mut zeros = [0usize; 3];
        let vectors = shapes.is_some();
        let r = &mut self.reduced;
        for (t, f) in self.factors.iter_mut().enumerate().take(if p > 3 { 3 } else { 2 }) {
            zeros[t] = f.solve(&self.virt, &self.m, inv_l, &mut r.vals[t], &mut r.bounds[t], vectors.then_some(&mut r.vecs[t][..]))?;
        }
        self.finish(x, vals, types, shapes, Some(bounds))?;
        Ok(zeros[0] + zeros[1] + (p - 3) * zeros[2])
    }

    /// [`StructuredSolver::solve`] with the reduced K formed in floating point: the
    /// fast path's accuracy (`eps lambda_max` absolute; zeros within
    /// `ZERO_TOL lambda_max` of 0 set to 0), about five times faster.
    pub fn solve_fast(&mut self, x: &[f64], vals: &mut [f64], types: &mut [u8], shapes: Option<&mut [f64]>) -> Result<(), SolveError> {
        self.prepare(x, vals, types, &shapes)?;
        self.fast.solve(&self.virt, &self.m, self.layout.planets, shapes.is_some(), &mut self.reduced)?;
        self.finish(x, vals, types, shapes, None)?;
        Ok(())
    }

    /// Checks the gear and the output lengths; builds the virtual gear and the masses.
    fn prepare(&mut self, x: &[f64], vals: &[f64], types: &[u8], shapes: &Option<&mut [f64]>) -> Result<(), SolveError> {
        let l = &self.layout;
        let n = l.n_dof();
        l.check(x)?;
        // the couplings are checked on the virtual gear's elements
        if let Some(why) = parameter_reason(l, x) {
            return Err(SolveError::InvalidInput(format!("the structured solver {why}; use method=\"full\"")));
        }
        if vals.len() != n || types.len() != n || shapes.as_ref().is_some_and(|s| s.len() != n * n) {
            return Err(SolveError::InvalidInput(format!("vals, types, shapes: expected lengths {n}, {n}, {}", n * n)));
        }
        self.virt.fill(l, x);
        mass_diagonal(l, x, &mut self.m);
        Ok(())
    }

    /// Merges the reduced modes into `vals`, `types`, `bounds` and `shapes` (with the
    /// sign rule of the full solvers); an error for a non-finite reduced shape. Compiled
    /// for AVX2 when the CPU has it (the same bits: no FMA, the same operations).
    fn finish(&mut self, x: &[f64], vals: &mut [f64], types: &mut [u8], shapes: Option<&mut [f64]>, bounds: Option<&mut [f64]>) -> Result<(), SolveError> {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the feature was detected at run time.
                return unsafe { self.finish_avx2(x, vals, types, shapes, bounds) };
            }
        }
        self.finish_any(x, vals, types, shapes, bounds)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn finish_avx2(&mut self, x: &[f64], vals: &mut [f64], types: &mut [u8], shapes: Option<&mut [f64]>, bounds: Option<&mut [f64]>) -> Result<(), SolveError> {
        self.finish_any(x, vals, types, shapes, bounds)
    }

    #[inline(always)]
    fn finish_any(&mut self, x: &[f64], vals: &mut [f64], types: &mut [u8], mut shapes: Option<&mut [f64]>, mut bounds: Option<&mut [f64]>) -> Result<(), SolveError> {
        let l = &self.layout;
        let (n, p) = (l.n_dof(), l.planets);
        let counts = [12, 24, if p > 3 { 6 } else { 0 }];
        // order by (value, type), ties in problem order: a merge of the three ascending
        // lists; expanded below to (value, type, pattern)
        self.order.clear();
        let mut next = [0usize; 3];
        for _ in 0..counts.iter().sum::<usize>() {
            let mut pick: Option<(f64, usize)> = None;
            for t in 0..3 {
                if next[t] < counts[t] {
                    let v = self.reduced.vals[t][next[t]];
                    if pick.is_none_or(|(best, _)| v < best) {
                        pick = Some((v, t));
                    }
                }
            }
            let (value, t) = pick.expect("one list has entries left");
            self.order.push(Pick { value, ty: t as u8, j: next[t] });
            next[t] += 1;
        }

        if shapes.is_some() {
            self.fill_patterns(x);
            // finite reduced vectors give finite shapes (products with patterns <= 1, sums of two)
            if self.reduced.vecs.iter().take(if p > 3 { 3 } else { 2 }).any(|v| !amax_finite(v).1) {
                return Err(SolveError::NonFinite { what: "the reduced mode shapes".into() });
            }
        }
        let mut out = 0;
        let mut g = 0;
        // stale columns would describe another solve's shapes
        self.columns.clear();
        while g < self.order.len() {
            let head = self.order[g];
            let mut end = g + 1;
            while end < self.order.len() && self.order[end].value == head.value && self.order[end].ty == head.ty {
                end += 1;
            }
            // every planet-mode eigenvalue stands for the patterns 3..p; equal ones interleave by pattern
            let patterns_of = if head.ty == PLANET { 3..p } else { 0..1 };
            for w in patterns_of {
                for r in &self.order[g..end] {
                    vals[out] = r.value;
                    types[out] = r.ty;
                    if let Some(b) = bounds.as_deref_mut() {
                        b[out] = self.reduced.bounds[r.ty as usize][r.j];
                    }
                    if let Some(q) = shapes.as_deref_mut() {
                        let col = &mut q[out * n..(out + 1) * n];
                        let big = self.expand(r, w, col);
                        apply_sign_rule(col, big);
                        let id = if r.ty == TT { r.j / 2 } else { r.j };
                        self.columns.push(ModeColumn { ty: r.ty, id, j: r.j, w: if r.ty == PLANET { w } else { 0 } });
                    }
                    out += 1;
                }
            }
            g = end;
        }
        debug_assert_eq!(out, n);
        Ok(())
    }

    /// The planet patterns of the angles of `x`, unless they are those of the last call.
    fn fill_patterns(&mut self, x: &[f64]) {
        let l = &self.layout;
        let p = l.planets;
        let angles = &x[l.planet_angles()];
        if self.pat_angles.len() == p && self.pat_angles.iter().zip(angles).all(|(&b, a)| b == a.to_bits()) {
            return;
        }
        for ((row, big), pat) in self.pats.chunks_exact_mut(p).zip(&mut self.pat_max).zip(patterns(angles)) {
            row.copy_from_slice(&pat);
            *big = max_abs(&pat);
        }
        self.canon = PatternCanon::new(&self.pats, p);
        self.pat_angles.clear();
        self.pat_angles.extend(angles.iter().map(|a| a.to_bits()));
    }

    /// Full mode `q = Y u` of the reduced eigenvector of `r` (planet-mode pattern `w`)
    /// into `col` ([`Expansion`]; each entry summed from 0 in column order, as the
    /// product with the dense `Y` would). Returns `max |q_i|` (`u` finite): the
    /// largest central entry or, one pattern per problem, `max |pattern| max |u_group|`
    /// (rounding is monotone, so that is the largest product exactly).
    #[inline(always)]
    fn expand(&self, r: &Pick, w: usize, col: &mut [f64]) -> f64 {
        let p = self.layout.planets;
        let t = r.ty as usize;
        let nt = self.factors[t].cols.len();
        let u = &self.reduced.vecs[t][r.j * nt..(r.j + 1) * nt];
        let e = &self.expansions[t];
        let (central, planets) = col.split_at_mut(DOFS * FIRST_PLANET);
        central.fill(0.0);
        for &(k, d) in &e.central {
            central[d] += u[k];
        }
        let pattern = |g: usize| {
            let row = if e.groups[g].0 == OTHER { w } else { e.groups[g].0 };
            (&self.pats[row * p..(row + 1) * p], e.groups[g].1.map(|k| u[k]))
        };
        let big = e.central.iter().fold(0.0, |m: f64, &(k, _)| m.max(u[k].abs()));
        let blocks = planets.chunks_exact_mut(DOFS);
        match e.groups.len() {
            1 => {
                let (pat, ug) = pattern(0);
                for (block, &a) in blocks.zip(pat) {
                    for (q, &g) in block.iter_mut().zip(&ug) {
                        *q = 0.0 + a * g;
                    }
                }
                let row = if e.groups[0].0 == OTHER { w } else { e.groups[0].0 };
                big.max(self.pat_max[row] * max_abs(&ug))
            }
            2 => {
                let ((pat0, ug0), (pat1, ug1)) = (pattern(0), pattern(1));
                for ((block, &a), &b) in blocks.zip(pat0).zip(pat1) {
                    for ((q, &g), &h) in block.iter_mut().zip(&ug0).zip(&ug1) {
                        *q = 0.0 + a * g + b * h;
                    }
                }
                big.max(max_abs(planets))
            }
            _ => {
                planets.fill(0.0);
                for g in 0..e.groups.len() {
                    let (pat, ug) = pattern(g);
                    for (block, &a) in planets.chunks_exact_mut(DOFS).zip(pat) {
                        for (q, &h) in block.iter_mut().zip(&ug) {
                            *q += a * h;
                        }
                    }
                }
                big.max(max_abs(planets))
            }
        }
    }
}

/// `max |x_i|` of finite `x`, in four lanes (the comparison form vectorizes).
#[inline(always)]
fn max_abs(x: &[f64]) -> f64 {
    let mut m = [0.0f64; 4];
    let mut chunks = x.chunks_exact(4);
    for c in &mut chunks {
        for (m, &v) in m.iter_mut().zip(c) {
            *m = if v.abs() > *m { v.abs() } else { *m };
        }
    }
    chunks.remainder().iter().fold(m[0].max(m[1]).max(m[2].max(m[3])), |a, v| a.max(v.abs()))
}

/// One-off structured solve (allocates a [`StructuredSolver`]).
pub fn solve_structured(l: &Layout, x: &[f64], vectors: bool) -> Result<StructuredModes, SolveError> {
    StructuredSolver::new(l).modes(x, vectors)
}

#[cfg(test)]
#[path = "structured_tests.rs"]
mod tests;
