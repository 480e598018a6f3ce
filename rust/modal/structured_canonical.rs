//! The canonical basis ([`super::canonical`]) of a structured solve's modes, on the
//! solve's factors instead of the dense n x g groups.
//!
//! A structured mode is a reduced eigenvector `u` expanded by the symmetry-adapted basis
//! ([`super::structured_basis`]): an RA mode, a TT pair or, for a planet-mode eigenvalue,
//! the p - 3 modes `q_w[planet i, d] = P[i, w] u_d` (patterns w = 3..p, central DOFs 0).
//! What that gives the canonical basis (same rule, same results to round-off):
//!
//! * Purities. Every mode of one reduced eigenspace lies in its type's subspace (the
//!   columns of an RA or TT problem span exactly the RA or TT subspace of `purity.rs`;
//!   a planet mode is orthogonal to the patterns 1, cos, sin and, in any basis of one
//!   planet-mode eigenspace, of rank one over (planet, DOF)), so its purities are the
//!   unit vector of its type exactly (to the tuning tolerances of `tuned.rs`, 1e-12): the
//!   dense evaluation gives them to round-off.
//! * Planet-mode groups. With `W = sqrt(M) U` of the group, DOF (i, d)'s row is
//!   `sqrt(m_d) u_d P[i, :]` (the planets' masses equal), so its energy in what remains
//!   is `m_d u_d^2 e_i` with `e_i = |P[i, :] (I - B^T B)|^2`, and each chosen row is
//!   `sign(u_d) P[i, :] (I - B^T B)` normalized: the pivoted Gram-Schmidt of the module
//!   doc of `canonical.rs` runs on the p x g pattern block (the pivot the first (planet,
//!   DOF) within `TIE` of the largest product, DOFs planet by planet as in the layout),
//!   and the new mode k is `q[planet i, d] = u_d (P r_k)_i`. O(p g^2 + n g) a group
//!   instead of O(n g^2).
//!
//! Any group that is not one whole reduced eigenspace (an accidental degeneracy, equal
//! reduced eigenvalues, the rigid-body zeros) takes the dense rule and its purities.

use super::canonical::TIE;
use super::structured::{ModeColumn, PLANET, RA, TT};
use crate::model::{Layout, DOFS, FIRST_PLANET};

/// The structure of the modes of the last structured solve (`StructuredSolver::known`).
pub(crate) struct Known<'a> {
    /// per mode: type, eigenspace id, reduced index and pattern
    pub(crate) columns: &'a [ModeColumn],
    /// the reduced planet-mode vectors, 6 x 6 column-major (column j: the M-orthonormal
    /// `u` of planet eigenvalue j)
    pub(crate) planet_vecs: &'a [f64],
    /// the planet patterns, p x p row-major (pattern w at planet i: `pats[w * p + i]`)
    pub(crate) pats: &'a [f64],
    pub(crate) p: usize,
}

/// Buffers of [`Known::planet_canonical`] (reused between groups and calls).
#[derive(Default)]
pub(crate) struct PatternBlock {
    /// the group's patterns P (p x g row-major: planet i's row at i g) and what remains
    /// of them, P (I - B^T B)
    pats: Vec<f64>,
    rest: Vec<f64>,
    /// chosen rows, g x g row-major
    b: Vec<f64>,
    r: Vec<f64>,
    c: Vec<f64>,
    energy: Vec<f64>,
    v: Vec<f64>,
}

impl Known<'_> {
    /// The type of the modes `a..b` when they are one whole reduced eigenspace (all of
    /// one id, as many as it has modes), else None.
    pub(crate) fn eigenspace(&self, a: usize, b: usize) -> Option<u8> {
        let head = self.columns.get(a)?;
        let size = match head.ty {
            RA => 1,
            TT => 2,
            _ => self.p.saturating_sub(3),
        };
        let same = self.columns.get(a..b)?.iter().all(|c| c.ty == head.ty && c.id == head.id);
        (same && b - a == size).then_some(head.ty)
    }

    /// The canonical basis of the planet-mode group `a..b` (one whole eigenspace,
    /// [`Known::eigenspace`]) into `q` (its n x g columns, n = `m.len()`), on the pattern
    /// block (module documentation). `m`: the mass diagonal (planet 1's masses are those
    /// of every planet).
    pub(crate) fn planet_canonical(&self, a: usize, b: usize, m: &[f64], q: &mut [f64], ws: &mut PatternBlock) {
        let (p, g, n) = (self.p, b - a, m.len());
        debug_assert!(self.columns[a].ty == PLANET && q.len() == n * g);
        let j = self.columns[a].j;
        let u = &self.planet_vecs[j * DOFS..(j + 1) * DOFS];
        let first = Layout::dof(FIRST_PLANET, 0);
        // the DOF weights of the energies, m_d u_d^2
        let wt: [f64; DOFS] = std::array::from_fn(|d| {
            let x = m[first + d].sqrt() * u[d];
            x * x
        });
        let wmax = wt.iter().fold(0.0f64, |s, &x| s.max(x));
        ws.pats.clear();
        for i in 0..p {
            ws.pats.extend(self.columns[a..b].iter().map(|c| self.pats[c.w * p + i]));
        }
        ws.rest.clear();
        ws.rest.extend_from_slice(&ws.pats);
        ws.b.clear();
        ws.b.resize(g * g, 0.0);
        ws.r.resize(g, 0.0);
        ws.c.resize(g, 0.0);
        ws.v.resize(p, 0.0);
        ws.energy.clear();
        ws.energy.extend(ws.rest.chunks_exact(g).map(|row| row.iter().map(|x| x * x).sum::<f64>()));
        q.fill(0.0);
        for k in 0..g {
            let emax = ws.energy.iter().fold(0.0f64, |s, &e| s.max(e));
            let cut = emax * wmax * (1.0 - TIE);
            // the first (planet, DOF) within TIE of the largest energy
            let (pi, pd) = (0..p)
                .flat_map(|i| (0..DOFS).map(move |d| (i, d)))
                .find(|&(i, d)| wt[d] * ws.energy[i] >= cut)
                .unwrap_or((0, 0));
            ws.r.copy_from_slice(&ws.pats[pi * g..(pi + 1) * g]);
            for _ in 0..2 {
                project_out(&mut ws.r, &ws.b[..k * g], &mut ws.c[..k], g);
            }
            let mut norm = ws.r.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm.is_nan() || norm <= 0.0 {
                norm = rest_direction(&mut ws.r, &ws.b[..k * g], &mut ws.c[..k], g);
            }
            let scale = if u[pd] < 0.0 { -1.0 / norm } else { 1.0 / norm };
            ws.r.iter_mut().for_each(|x| *x *= scale);
            ws.b[k * g..(k + 1) * g].copy_from_slice(&ws.r);
            // deflate the rest and its energies
            for (row, e) in ws.rest.chunks_exact_mut(g).zip(ws.energy.iter_mut()) {
                let c: f64 = row.iter().zip(&ws.r).map(|(x, y)| x * y).sum();
                row.iter_mut().zip(&ws.r).for_each(|(x, &y)| *x -= c * y);
                *e = row.iter().map(|x| x * x).sum();
            }
            // the new mode: q[planet i, d] = u_d (P r)_i
            for (v, row) in ws.v.iter_mut().zip(ws.pats.chunks_exact(g)) {
                *v = row.iter().zip(&ws.r).map(|(x, y)| x * y).sum();
            }
            let col = &mut q[k * n..(k + 1) * n];
            for (block, &v) in col[first..].chunks_exact_mut(DOFS).zip(&ws.v) {
                for (x, &ud) in block.iter_mut().zip(u) {
                    *x = ud * v;
                }
            }
        }
    }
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

/// Writes into `r` the longest column of I - B^T B (B: k x g rows) and returns its norm
/// (round-off only: the chosen rest vanished; as `canonical.rs`).
fn rest_direction(r: &mut [f64], b: &[f64], c: &mut [f64], g: usize) -> f64 {
    let mut best = (0.0, 0);
    for j in 0..g {
        r.fill(0.0);
        r[j] = 1.0;
        project_out(r, b, c, g);
        let nrm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
        if nrm > best.0 {
            best = (nrm, j);
        }
    }
    r.fill(0.0);
    r[best.1] = 1.0;
    project_out(r, b, c, g);
    if best.0 > 0.0 {
        best.0
    } else {
        r[0] = 1.0;
        1.0
    }
}
