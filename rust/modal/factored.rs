//! Every mode to high relative accuracy, from the springs themselves: K is never formed.
//!
//! With one row per spring, `K = B^T diag(k) B`, so `A = M^-1/2 K M^-1/2 = F^T F` with
//! the factor `F = diag(sqrt k) B M^-1/2` (the rows of the springs with `k > 0`). The
//! eigenvalues are `lambda = sigma^2` of the singular values of `F`, the M-orthonormal
//! shapes `q = M^-1/2 v` of its right singular vectors, computed by the Jacobi SVD of
//! [`crate::linalg::jacobi`], which keeps the relative accuracy of the small singular
//! values of a row- and column-graded factor. Forming K, as the fast path does, loses
//! everything below `eps * lambda_max`.
//!
//! Rigid-body modes come from structure, not from a threshold on eigenvalues: the zero
//! modes are the null space of `F`, whose dimension does not depend on the stiffnesses.
//! `F = D1 G D2` with `D1 = diag(sqrt(k_e) ||a_e S||)`, `D2 = S^-1 M^-1/2` positive
//! diagonal and the geometry matrix `G` of the active rows `a_e S` normalized, where `S`
//! scales the rotation columns by `1/L`, `L` the largest moment arm among the active
//! rows (so `G` is O(1) and dimensionless). The structural rank `r` comes from the
//! rank-revealing QR of `G` (sorted rows, column pivoting): the number of `|r_ii|` above
//! `RANK_TOL_FACTOR * max(m, n) * eps * |r_11|` (the structural zeros are of order eps,
//! the others geometric quantities, far apart);
//! exactly `n - r` eigenvalues are reported as `0.0` (the `n - r` smallest computed,
//! which are of order `eps sigma_max`), with their shapes an M-orthonormal basis of the
//! free motions, and every other mode keeps its computed value however small.
//!
//! Error bound, per eigenvalue: `F = D1 G D2` with `G` well conditioned on its row
//! space, and the Jacobi SVD is accurate to `c n eps kappa(G)` relatively, with
//! `kappa(G) = sigma_1(G) / sigma_r(G)` bounded above by `||G||_F ||R11^-1||_F` from the
//! same QR ([`JacobiSvd::rank_and_condition`]); `lambda = sigma^2` doubles it. The rounding
//! of the null directions couples to a mode at second order, at most
//! `(eps sigma_max)^2 / lambda`. So for a non-zero eigenvalue
//! `|lambda~ - lambda| / lambda <= BOUND_FACTOR * n * eps * kappa(G) + eps^2 lambda_max / lambda`,
//! and the zero eigenvalues are exact (bound 0). The fast path's bound is
//! [`fast_path_bound`], `eps lambda_max / lambda`.
//!
//! Held DOFs ([`Held`]): their columns of `F` (and `G`) are dropped, and rows left
//! without an entry (springs that only touch held DOFs) with them; the SVD, the
//! structural rank, the zero count and the bounds are those of the reduced factor
//! (`n` above is then `n_free`). The n_free shapes come back on the full DOF list,
//! exact zeros at the held DOFs.

use crate::error::SolveError;
use crate::linalg::jacobi::JacobiSvd;
use crate::model::elements::for_each_element;
use crate::model::{mass_diagonal, Held, Layout};

#[path = "factored_rows.rs"]
mod rows;
use rows::RowCache;

/// Structural rank threshold: pivots of the QR of `G` at most
/// `RANK_TOL_FACTOR * max(m, n) * eps * |r_11|` are structural zeros.
pub const RANK_TOL_FACTOR: f64 = 16.0;

/// The structural zero count `n - rank [G; E]` of the row-major `rows x n` geometry `g`
/// with one unit row `e_c` appended per column `c` of `pinned`: the dimension of the
/// springs' null space intersected with `q_c = 0`. The unit rows are O(1) like the
/// normalized rows of `G`, so the rank rule is that of the plain count
/// (`RANK_TOL_FACTOR * max(m, n) * eps`, [`JacobiSvd::rank_and_condition`]). The one
/// rule of the full ([`FactoredSolver::structural_zeros_pinned`]) and the structured
/// solves at speed.
pub(crate) fn pinned_zeros(svd: &mut JacobiSvd, g: &[f64], rows: usize, n: usize, pinned: &[usize]) -> Result<usize, SolveError> {
    let mut a = Vec::with_capacity((rows + pinned.len()) * n);
    a.extend_from_slice(&g[..rows * n]);
    for &c in pinned {
        a.extend((0..n).map(|j| if j == c { 1.0 } else { 0.0 }));
    }
    let m = rows + pinned.len();
    let tol = RANK_TOL_FACTOR * m.max(n) as f64 * f64::EPSILON;
    Ok(n - svd.rank_and_condition(&a, m, tol)?.0)
}

/// The constant `c` of the error bound `c n eps kappa(G)` (relative, on lambda).
pub const BOUND_FACTOR: f64 = 4.0;


/// Modes of one gear by the factored path.
#[derive(Clone, Debug)]
pub struct FactoredModes {
    /// ascending, rad^2/s^2, n_free (n when nothing is held); the first `n_zero` are exactly 0.0
    pub eigenvalues: Vec<f64>,
    /// M-orthonormal shapes, n x n_free column-major (column j belongs to eigenvalue j;
    /// zeros at the held DOFs)
    pub shapes: Option<Vec<f64>>,
    /// the dimension of the null space of the springs (rigid-body modes)
    pub n_zero: usize,
    /// relative error bound of each eigenvalue (0 for the structural zeros)
    pub bounds: Vec<f64>,
}

impl FactoredModes {
    /// For comparison, the fast path's bound of the same eigenvalues ([`fast_path_bound`]).
    pub fn fast_bounds(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.eigenvalues.len()];
        fast_path_bound(&self.eigenvalues, &mut out);
        out
    }
}

/// Reusable buffers for factored solves of gears of one layout (one per thread).
pub struct FactoredSolver {
    layout: Layout,
    held: Held,
    /// column of F of each DOF, `usize::MAX` for a held one
    col: Vec<usize>,
    m: Vec<f64>,
    m_inv_sqrt: Vec<f64>,
    /// F and G, row-major (n_free columns), one row per active spring
    f: Vec<f64>,
    g: Vec<f64>,
    svd: JacobiSvd,
    sigma: Vec<f64>,
    v: Vec<f64>,
    /// the structural rank of the last G, reused by a gear with the same G
    rank: RankCache,
    /// the rows of the last geometry, reused by a gear with the same geometry key
    kept: RowCache,
}

impl FactoredSolver {
    pub fn new(layout: &Layout) -> Self {
        Self::with_held(layout, &Held::none(layout))
    }

    /// A solver of the gears of `layout` with the DOFs `held` held (their columns of
    /// F dropped: n_free modes). `held` must be of this layout (n entries).
    pub fn with_held(layout: &Layout, held: &Held) -> Self {
        let n = layout.n_dof();
        assert_eq!(held.n(), n, "held mask of another layout");
        let nf = held.n_free();
        let mut col = vec![usize::MAX; n];
        for (c, &d) in held.free().iter().enumerate() {
            col[d] = c;
        }
        let rows = 6 * layout.bearing_counts.iter().sum::<usize>() + 4 * layout.planets;
        FactoredSolver {
            layout: layout.clone(),
            held: held.clone(),
            col,
            m: vec![0.0; n],
            m_inv_sqrt: vec![0.0; n],
            f: vec![0.0; rows * nf],
            g: vec![0.0; rows * nf],
            svd: JacobiSvd::new(nf),
            sigma: vec![0.0; nf],
            v: vec![0.0; nf * nf],
            rank: RankCache::new(),
            kept: RowCache::new(layout),
        }
    }

    /// The held DOFs of this solver.
    pub fn held(&self) -> &Held {
        &self.held
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Modes of gear `x`: ascending eigenvalues into `vals` (n_free), relative error
    /// bounds into `bounds` (n_free) and, if given, M-orthonormal shapes into `vecs`
    /// (n*n_free column-major, zeros at the held DOFs, sign rule of
    /// [`crate::linalg::eigen`]). Returns the number of structural zero eigenvalues
    /// (the first ones, exactly 0.0). n_free = n when nothing is held.
    pub fn solve(&mut self, x: &[f64], vals: &mut [f64], vecs: Option<&mut [f64]>, bounds: &mut [f64]) -> Result<usize, SolveError> {
        let full = self.layout.n_dof();
        // from here on n is the size of the (reduced) problem
        let n = self.held.n_free();
        for (what, len, want) in [("vals", vals.len(), n), ("bounds", bounds.len(), n), ("vecs", vecs.as_deref().map_or(full * n, |v| v.len()), full * n)] {
            if len != want {
                return Err(SolveError::InvalidInput(format!("{what}: expected length {want}, got {len}")));
            }
        }
        self.layout.check(x)?;
        mass_diagonal(&self.layout, x, &mut self.m);
        for (s, &m) in self.m_inv_sqrt.iter_mut().zip(&self.m) {
            *s = 1.0 / m.sqrt();
        }
        let rows = self.build_rows(x);

        // structural rank and conditioning from the geometry alone
        let (rank, kappa) = self.rank_and_condition(rows)?;
        let n_zero = n - rank;

        // the modes from the stiffness-weighted factor
        match vecs {
            Some(q) => {
                self.svd.with_vectors(&self.f[..rows * n], rows, &mut self.sigma, &mut self.v)?;
                // ascending: column j of q is right singular vector n-1-j, q = M^-1/2 v
                // on the free DOFs (zeros at the held ones)
                for j in 0..n {
                    let src = &self.v[(n - 1 - j) * n..(n - j) * n];
                    let dst = &mut q[j * full..(j + 1) * full];
                    if n == full {
                        // nothing held: the free DOFs are 0..n in order
                        for ((o, &s), &w) in dst.iter_mut().zip(src).zip(&self.m_inv_sqrt) {
                            *o = s * w;
                        }
                    } else {
                        dst.fill(0.0);
                        for (&s, &d) in src.iter().zip(self.held.free()) {
                            dst[d] = s * self.m_inv_sqrt[d];
                        }
                    }
                    fix_sign(dst);
                }
            }
            None => {
                self.svd.values(&self.f[..rows * n], rows, &mut self.sigma)?;
            }
        }
        for (j, v) in vals.iter_mut().enumerate() {
            *v = self.sigma[n - 1 - j] * self.sigma[n - 1 - j];
        }
        zeros_and_bounds(vals, n_zero, kappa, self.sigma[0] * self.sigma[0], bounds)?;
        Ok(n_zero)
    }

    /// The number of structural zero eigenvalues of gear `x` (the dimension of the null
    /// space of its springs on the free DOFs, the rigid-body modes), from the geometry alone and without
    /// a solve: what [`FactoredSolver::solve`] returns. Cached like the solve's rank, so
    /// a study that keeps the geometry pays only for writing the rows.
    pub fn structural_zeros(&mut self, x: &[f64]) -> Result<usize, SolveError> {
        self.layout.check(x)?;
        mass_diagonal(&self.layout, x, &mut self.m);
        for (s, &m) in self.m_inv_sqrt.iter_mut().zip(&self.m) {
            *s = 1.0 / m.sqrt();
        }
        let rows = self.build_rows(x);
        Ok(self.held.n_free() - self.rank_and_condition(rows)?.0)
    }

    /// The number of structural zero modes of gear `x` when, besides the springs, the
    /// free DOFs `pinned` (indices into the full DOF list) are constrained to zero: the
    /// dimension of the null space of the springs intersected with `q_d = 0` for every
    /// `d` in `pinned`. The rank-revealing QR of the geometry `G` with one unit row per
    /// pinned DOF appended (the same rank rule as [`FactoredSolver::structural_zeros`];
    /// the unit rows are O(1) like the normalized rows of `G`). At speed the pinned DOFs
    /// are those of the centripetal stiffness `C`, and this is the dimension of
    /// `null K ∩ null C`, the rigid motions that stay rigid at speed.
    pub fn structural_zeros_pinned(&mut self, x: &[f64], pinned: &[usize]) -> Result<usize, SolveError> {
        self.layout.check(x)?;
        let rows = self.build_rows(x);
        let n = self.held.n_free();
        let mut cols = Vec::with_capacity(pinned.len());
        for &d in pinned {
            let c = *self.col.get(d).ok_or_else(|| SolveError::InvalidInput(format!("pinned: DOF {d} out of range")))?;
            if c != usize::MAX {
                cols.push(c);
            }
        }
        pinned_zeros(&mut self.svd, &self.g[..rows * n], rows, n, &cols)
    }

    /// [`FactoredSolver::solve`] into new buffers.
    pub fn modes(&mut self, x: &[f64], vectors: bool) -> Result<FactoredModes, SolveError> {
        let n = self.held.n_free();
        let (mut vals, mut bounds) = (vec![0.0; n], vec![0.0; n]);
        let mut shapes = vectors.then(|| vec![0.0; self.layout.n_dof() * n]);
        let n_zero = self.solve(x, &mut vals, shapes.as_deref_mut(), &mut bounds)?;
        Ok(FactoredModes { eigenvalues: vals, shapes, n_zero, bounds })
    }

    /// Writes the rows of F and G of the active springs (their free columns; a row
    /// without a free entry is left out); returns their number. G and the unit rows are
    /// kept ([`RowCache`]): for a gear of the last geometry only F's entries are written
    /// again (the same bits).
    fn build_rows(&mut self, x: &[f64]) -> usize {
        if self.kept.same_geometry(x) {
            self.kept.write_f(x, &self.m_inv_sqrt, &mut self.f);
            return self.kept.rows;
        }
        self.kept.build(&self.layout, x, &self.col, &self.m_inv_sqrt, &mut self.f, &mut self.g)
    }

    /// (rank, kappa) of the geometry of the last [`Self::build_rows`] (`rows` rows),
    /// computed once per geometry.
    fn rank_and_condition(&mut self, rows: usize) -> Result<(usize, f64), SolveError> {
        if let Some(r) = self.kept.rank {
            return Ok(r);
        }
        let n = self.held.n_free();
        let r = self.rank.rank_and_condition(&mut self.svd, &self.g[..rows * n], rows, n)?;
        self.kept.rank = Some(r);
        Ok(r)
    }
}

/// The fast path's relative error bound `eps * lambda_max / lambda` of each of the
/// eigenvalues `vals` (infinite for a zero eigenvalue).
pub fn fast_path_bound(vals: &[f64], out: &mut [f64]) {
    let top = vals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for (o, &l) in out.iter_mut().zip(vals) {
        *o = f64::EPSILON * top / l.abs();
    }
}

// ---- shared with the structured solver's reduced factors (`structured_factor`) ----

/// `1 / L`, `L` the largest moment arm of the active springs of gear `x` (the rotation
/// entries of the rows that move a point; 1 if there is none): the scale `S` of the
/// rotation columns of the geometry `G`.
pub(crate) fn inverse_moment_arm(layout: &Layout, x: &[f64]) -> f64 {
    let mut arm = 0.0f64;
    for_each_element(layout, x, |e| {
        if e.stiffness > 0.0 {
            for r in [&e.row_a, &e.row_b] {
                if r[3] != 0.0 || r[4] != 0.0 || r[5] != 0.0 {
                    arm = arm.max(r[0].abs()).max(r[1].abs()).max(r[2].abs());
                }
            }
        }
    });
    if arm > 0.0 { 1.0 / arm } else { 1.0 }
}

/// Entries of a normalized row of `G` below this (eps^2) are zero, in `G` and `F`: a
/// perturbation of `G` far below its eps-level backward error (so the relative accuracy
/// of the factored solve is untouched), and the SVD never meets entries hundreds of
/// orders of magnitude apart within one row (a helix angle of 1e-141 deg left entries
/// of 1e-143 beside 1 that kept the Jacobi sweeps from converging).
pub(crate) const ROW_FLUSH: f64 = f64::EPSILON * f64::EPSILON;

/// A row of `G` scaled to unit Euclidean norm, with its entries below [`ROW_FLUSH`] set
/// to zero there and in the same row `f` of `F`; false (and the rows left as they are)
/// for a zero row.
pub(crate) fn normalize(row: &mut [f64], f: &mut [f64]) -> bool {
    let norm = row.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm > 0.0 {
        for (g, f) in row.iter_mut().zip(f.iter_mut()) {
            *g /= norm;
            if g.abs() < ROW_FLUSH {
                *g = 0.0;
                *f = 0.0;
            }
        }
    }
    norm > 0.0
}

/// The structural rank and `kappa(G)` of a geometry matrix, kept for the next call: a
/// gear with the same geometry (a stiffness or mass study) reuses them.
pub(crate) struct RankCache {
    /// G of the last rank computation and its (rows, rank, kappa)
    g_last: Vec<f64>,
    last: Option<(usize, usize, f64)>,
}

impl RankCache {
    pub(crate) fn new() -> Self {
        RankCache { g_last: Vec::new(), last: None }
    }

    /// (rank, kappa) of the row-major `rows x n` geometry `g` (`n` the columns of `svd`):
    /// the pivots of its rank-revealing QR above `RANK_TOL_FACTOR * max(rows, n) * eps *
    /// |r_11|` ([`JacobiSvd::rank_and_condition`]).
    pub(crate) fn rank_and_condition(&mut self, svd: &mut JacobiSvd, g: &[f64], rows: usize, n: usize) -> Result<(usize, f64), SolveError> {
        if let Some((r, rank, kappa)) = self.last {
            if r == rows && same_bits(&self.g_last, g) {
                return Ok((rank, kappa));
            }
        }
        let tol = RANK_TOL_FACTOR * rows.max(n) as f64 * f64::EPSILON;
        let (rank, kappa) = svd.rank_and_condition(g, rows, tol)?;
        self.g_last.clear();
        self.g_last.extend_from_slice(g);
        self.last = Some((rows, rank, kappa));
        Ok((rank, kappa))
    }
}

/// The structural zeros and error bounds of the eigenvalues `vals` (ascending,
/// `sigma^2` of a factor with `n = vals.len()` columns whose geometry has condition
/// `kappa`; `lambda_max` its largest): the first `n_zero` become exactly 0.0 with bound
/// 0, every other one keeps its value with the bound
/// `BOUND_FACTOR * n * eps * kappa + eps^2 lambda_max / lambda` (the second term only
/// with a null space). An error for a non-finite eigenvalue.
pub(crate) fn zeros_and_bounds(vals: &mut [f64], n_zero: usize, kappa: f64, lambda_max: f64, bounds: &mut [f64]) -> Result<(), SolveError> {
    let rel = BOUND_FACTOR * vals.len() as f64 * f64::EPSILON * kappa;
    for (j, (v, b)) in vals.iter_mut().zip(bounds.iter_mut()).enumerate() {
        if j < n_zero {
            *v = 0.0;
            *b = 0.0;
        } else {
            let null = if n_zero > 0 { f64::EPSILON * f64::EPSILON * lambda_max / *v } else { 0.0 };
            *b = rel + null;
        }
    }
    if vals.iter().any(|v| !v.is_finite()) {
        return Err(SolveError::NonFinite { what: "the computed eigenvalues".into() });
    }
    Ok(())
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// The sign rule of [`crate::linalg::eigen`] on one shape.
pub(crate) fn fix_sign(q: &mut [f64]) {
    // the largest |entry| in independent lanes (the same maximum as a serial fold)
    let big = crate::linalg::eigen::amax_finite(q).0;
    crate::linalg::eigen::apply_sign_rule(q, big);
}

#[cfg(test)]
#[path = "factored_tests.rs"]
pub(crate) mod tests;

#[cfg(test)]
#[path = "held_tests.rs"]
mod held_tests;
