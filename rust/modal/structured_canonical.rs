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
//!   and the new mode k is `q[planet i, d] = sign(u_d*) u_d (P r_k)_i`. The pivot planet
//!   is the first whose `e_i` is within `TIE` of the largest (the DOF factor is common),
//!   so the pattern part is the same for every planet-mode eigenvalue and is done once
//!   per gear geometry ([`PatternCanon`]); each group costs O(n g) writes instead of
//!   O(n g^2).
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
    /// the pattern part of the rule on planet-mode groups
    pub(crate) canon: &'a PatternCanon,
    pub(crate) p: usize,
}

/// The pivoted Gram-Schmidt of the pattern block of a planet-mode eigenspace: its modes
/// are the patterns w = 3..p (`P`, p x g, g = p - 3, orthonormal columns) times one
/// reduced vector, the same patterns for every planet-mode eigenvalue of a gear, so the
/// pattern part of the rule is done once per set of planet angles. Per step k: the
/// pivot planet `i_k` (the first within `TIE` of the largest energy `e_i`), the ratio
/// `e_{i_k} / max e` (which DOF of that planet is the pivot depends on the reduced
/// vector) and the new pattern vector `v_k = P r_k` (p).
pub(crate) struct PatternCanon {
    steps: Vec<(usize, f64)>,
    /// v_k of step k at `v[k * p..(k + 1) * p]`
    v: Vec<f64>,
}

impl PatternCanon {
    /// The rule on the patterns 3..p of `pats` (p x p row-major, pattern w at planet i:
    /// `pats[w * p + i]`).
    pub(crate) fn new(pats: &[f64], p: usize) -> Self {
        let g = p.saturating_sub(3);
        let block: Vec<f64> = (0..p).flat_map(|i| (3..p).map(move |w| pats[w * p + i])).collect();
        let mut rest = block.clone();
        let (mut b, mut r, mut c) = (vec![0.0; g * g], vec![0.0; g], vec![0.0; g]);
        let mut energy: Vec<f64> = rest.chunks_exact(g.max(1)).map(|row| row.iter().map(|x| x * x).sum()).collect();
        let (mut steps, mut v) = (Vec::with_capacity(g), Vec::with_capacity(g * p));
        for k in 0..g {
            let emax = energy.iter().fold(0.0f64, |a, &e| a.max(e));
            let piv = energy.iter().position(|&e| e >= emax * (1.0 - TIE)).unwrap_or(0);
            steps.push((piv, if emax > 0.0 { energy[piv] / emax } else { 1.0 }));
            r.copy_from_slice(&block[piv * g..(piv + 1) * g]);
            for _ in 0..2 {
                project_out(&mut r, &b[..k * g], &mut c[..k], g);
            }
            let mut norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm.is_nan() || norm <= 0.0 {
                norm = rest_direction(&mut r, &b[..k * g], &mut c[..k], g);
            }
            r.iter_mut().for_each(|x| *x /= norm);
            b[k * g..(k + 1) * g].copy_from_slice(&r);
            for (row, e) in rest.chunks_exact_mut(g).zip(energy.iter_mut()) {
                let dot: f64 = row.iter().zip(&r).map(|(x, y)| x * y).sum();
                row.iter_mut().zip(&r).for_each(|(x, &y)| *x -= dot * y);
                *e = row.iter().map(|x| x * x).sum();
            }
            v.extend(block.chunks_exact(g).map(|row| row.iter().zip(&r).map(|(x, y)| x * y).sum::<f64>()));
        }
        PatternCanon { steps, v }
    }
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
    /// [`Known::eigenspace`]) into `q` (its n x g columns, n = `m.len()`), from the
    /// pattern part of the rule ([`PatternCanon`]) and the group's reduced vector `u`:
    /// at step k the pivot is DOF d of planet `i_k`, the first with `m_d u_d^2 ratio_k`
    /// within `TIE` of the largest `m_d u_d^2` (planet 1's masses are every planet's), and
    /// the new mode is `q[planet i, d] = sign(u_d*) u_d v_k[i]`. False (`q` unchanged)
    /// when the group's patterns are not 3..p in order.
    pub(crate) fn planet_canonical(&self, a: usize, b: usize, m: &[f64], q: &mut [f64]) -> bool {
        let (p, g, n) = (self.p, b - a, m.len());
        debug_assert!(self.columns[a].ty == PLANET && q.len() == n * g);
        if self.canon.steps.len() != g || self.columns[a..b].iter().enumerate().any(|(k, c)| c.w != 3 + k) {
            return false;
        }
        let j = self.columns[a].j;
        let u = &self.planet_vecs[j * DOFS..(j + 1) * DOFS];
        let first = Layout::dof(FIRST_PLANET, 0);
        // the DOF weights of the energies, m_d u_d^2
        let wt: [f64; DOFS] = std::array::from_fn(|d| {
            let x = m[first + d].sqrt() * u[d];
            x * x
        });
        let wmax = wt.iter().fold(0.0f64, |s, &x| s.max(x));
        for (k, (col, &(_, ratio))) in q.chunks_exact_mut(n).zip(&self.canon.steps).enumerate() {
            let pd = wt.iter().position(|&w| w * ratio >= wmax * (1.0 - TIE)).unwrap_or(0);
            let us: [f64; DOFS] = std::array::from_fn(|d| if u[pd] < 0.0 { -u[d] } else { u[d] });
            col[..first].fill(0.0);
            for (block, &v) in col[first..].chunks_exact_mut(DOFS).zip(&self.canon.v[k * p..(k + 1) * p]) {
                for (x, &ud) in block.iter_mut().zip(&us) {
                    *x = ud * v;
                }
            }
        }
        true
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
