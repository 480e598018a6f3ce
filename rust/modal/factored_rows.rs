//! The rows of the factor `F = diag(sqrt k) B M^-1/2` and of the geometry `G` of one
//! gear, kept between solves of gears of the same geometry (a stiffness or mass study,
//! the same gear solved again).
//!
//! What a row depends on: `G` (the normalized rows `a_e S`, the active set `k_e > 0`, the
//! moment-arm scale `S` and the flush of [`super::normalize`]) only on the slots of `x`
//! that are neither a stiffness nor a mass or inertia, and on which stiffnesses are
//! positive: the geometry key ([`GeometryKey`], the structured solver's too). `F`'s
//! entry of a row is
//! `(sqrt(k_e) a_e[d]) w_dof` (`w = M^-1/2`), or `+0.0` where `G`'s entry is flushed or
//! zero. When the key of `x` is that of the last build, only the entries of `F` that are
//! not `+0.0` are written again, from the kept `a_e[d]`, in the same arithmetic: the same
//! bits as building the rows afresh (a test holds this to bit equality), at the cost of
//! one multiply pair per entry instead of two passes over the elements. The structural
//! rank and `kappa(G)` of a kept geometry are kept with it.

use crate::model::elements::for_each_element;
use crate::model::Layout;

use super::super::geometry_key::GeometryKey;

/// The kept rows of one geometry (see the module documentation).
pub(super) struct RowCache {
    /// the geometry key of the last gear seen (every gear whose key differs from the one
    /// before is built: the kept rows are those of this key)
    key: GeometryKey,
    /// the number of rows of the last build
    pub(super) rows: usize,
    /// per kept row: the slot of its stiffness
    slot: Vec<usize>,
    /// per kept row r: its entries `start[r]..start[r + 1]` of `at` (index into F),
    /// `a` (the row's entry a_e[d]) and `dof` (the DOF, for `w`)
    start: Vec<usize>,
    at: Vec<usize>,
    a: Vec<f64>,
    dof: Vec<usize>,
    /// (rank, kappa) of the kept `G`, once computed
    pub(super) rank: Option<(usize, f64)>,
}

impl RowCache {
    pub(super) fn new(layout: &Layout) -> Self {
        RowCache { key: GeometryKey::new(layout), rows: 0, slot: Vec::new(), start: Vec::new(), at: Vec::new(), a: Vec::new(), dof: Vec::new(), rank: None }
    }

    /// Whether `x` has the geometry of the kept rows (false the first time); records the
    /// key of `x` either way: a false must be followed by [`RowCache::build`] of `x`.
    pub(super) fn same_geometry(&mut self, x: &[f64]) -> bool {
        self.key.update(x)
    }

    /// Writes the entries of F of the kept rows for gear `x` (of the kept geometry) with
    /// `w = M^-1/2` (per DOF); the other entries of F are the `+0.0` of the last build.
    pub(super) fn write_f(&self, x: &[f64], w: &[f64], f: &mut [f64]) {
        for (r, &slot) in self.slot.iter().enumerate() {
            let sk = x[slot].sqrt();
            for e in self.start[r]..self.start[r + 1] {
                f[self.at[e]] = (sk * self.a[e]) * w[self.dof[e]];
            }
        }
    }

    /// Builds the rows of F and G of gear `x` afresh (row-major, `n` free columns `col`
    /// of each DOF, `usize::MAX` for a held one; `w = M^-1/2`) and keeps them; returns
    /// their number. A row without a free entry (a spring between held DOFs) is left out.
    pub(super) fn build(&mut self, layout: &Layout, x: &[f64], col: &[usize], w: &[f64], f: &mut [f64], g: &mut [f64]) -> usize {
        let n = col.iter().filter(|&&c| c != usize::MAX).count();
        let inv_l = super::inverse_moment_arm(layout, x);
        self.slot.clear();
        self.start.clear();
        self.start.push(0);
        self.at.clear();
        self.a.clear();
        self.dof.clear();
        self.rank = None;
        let mut rows = 0;
        for_each_element(layout, x, |e| {
            let slot = e.tag.stiffness_slot(layout).expect("an element of the gear's parameters names its stiffness slot");
            if e.stiffness <= 0.0 {
                return;
            }
            let sk = e.stiffness.sqrt();
            let (fr, gr) = (&mut f[rows * n..(rows + 1) * n], &mut g[rows * n..(rows + 1) * n]);
            fr.fill(0.0);
            gr.fill(0.0);
            let (body_a, body_b) = e.coupling().bodies();
            let mut raw = [(usize::MAX, 0.0, 0); 12];
            let mut k = 0;
            for (body, a) in [(Some(body_a), &e.row_a), (body_b, &e.row_b)] {
                let Some(b) = body else { continue };
                for d in 0..6 {
                    let (dof, c) = (6 * b + d, col[6 * b + d]);
                    if c == usize::MAX {
                        continue; // held
                    }
                    fr[c] = (sk * a[d]) * w[dof];
                    gr[c] = if d < 3 { a[d] * inv_l } else { a[d] };
                    raw[k] = (c, a[d], dof);
                    k += 1;
                }
            }
            if super::normalize(gr, fr) {
                // the entries that are not flushed: F's only ones that are not +0.0
                for &(c, a, dof) in raw[..k].iter().filter(|&&(c, _, _)| gr[c] != 0.0) {
                    self.at.push(rows * n + c);
                    self.a.push(a);
                    self.dof.push(dof);
                }
                self.slot.push(slot);
                self.start.push(self.at.len());
                rows += 1;
            }
        });
        self.rows = rows;
        rows
    }
}
