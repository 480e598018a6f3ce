//! The reduced problems of the structured solver, each factored: every mode of a
//! tuned gear to the accurate path's relative accuracy ([`crate::modal::factored`]).
//!
//! Algorithm. With one row per spring, `K = B^T diag(k) B`, so the reduced stiffness of
//! a type with basis `Y_T` ([`super::structured_basis`]) is
//! `Y_T^T K Y_T = (B Y_T)^T diag(k) (B Y_T)`: a sum of spring rows projected on the
//! type's columns. Its mass-scaled form is `F_T^T F_T` with the factor
//! `F_T = diag(sqrt k) B Y_T M_T^-1/2` (`M_T` the diagonal reduced masses), and its
//! eigenvalues are the squared singular values of `F_T`, computed by the Jacobi SVD of
//! [`crate::linalg::jacobi`] as the full accurate path does. The rows are those of the
//! virtual gear ([`Virtual`]): central bearings, and the elements of one virtual planet
//! (rotational-axial, planet modes) or of all three (translational-tilting), each
//! weighted so that `F_T^T F_T` is the reduced K of the p-planet gear: `sqrt p`, `1`
//! and `sqrt(p / 3)` respectively; rows with no entry in the type's columns are left out.
//! Structural zeros, condition and bounds follow `factored.rs` with the same helpers
//! ([`RankCache`], [`zeros_and_bounds`]): the geometry `G_T` is the projected rows with
//! the rotation columns scaled by `1 / L` and each row normalized, its rank-revealing
//! QR gives the structural rank `r_T` (`n_T - r_T` exact zeros) and `kappa(G_T)`, and
//! each other eigenvalue has the bound `BOUND_FACTOR n_T eps kappa(G_T) + eps^2
//! lambda_max,T / lambda`. The exact p-planet rows and the exact virtual rows have the
//! same Gram matrix, hence the same singular values, and the computed rows of either
//! differ from their exact ones by the rounding of the geometry, so the structured
//! and the full accurate solve agree to their bounds.
//!
//! Translational-tilting: the TT problem is Hermitian, `A + iB` with the real form
//! `[[A, -B], [B, A]]` in the rotation-paired columns (24 real columns: phi, x, cos and
//! their quarter-turn partners theta, y, sin), every eigenvalue double. Its real rows
//! come in quarter-turn pairs `f = [a, b]`, `J f = [-b, a]` (up to sign): a central
//! bearing's x and y rows, a planet element's rows on the two virtual planets a quarter
//! turn apart, the merged single-entry rows of partner columns. So `F_T` is the real
//! embedding `[[Re, -Im], [Im, Re]]` of the complex factor `C_T` with one row `a - i b`
//! per pair (12 columns, half the rows), `F_T^T F_T` the real form of `C_T^H C_T`, and
//! the problem is solved by the complex one-sided Jacobi SVD of `C_T`
//! ([`crate::linalg::jacobi_complex`], the accuracy class of the real one): each complex
//! singular value is one double eigenvalue (the multiplicity exact by construction),
//! each right singular vector `z` gives the pair `[Re z; Im z]`, `[-Im z; Re z]`. The
//! pairs are found on G once per geometry ([`TypeFactor::pair_rows`]) and checked on
//! the rows of F at every solve ([`TypeFactor::complex_rows`], to [`PAIR_TOL`]; the
//! lead row of each pair stands for both, a perturbation inside the SVD's row-wise
//! backward error); when they do not pair, the real Jacobi SVD of the 24 columns
//! solves, and the singular values of each pair (equal to rounding, in descending
//! order after the structural zeros, whose count must be even) are given the one value
//! `lambda = sigma_2j sigma_2j+1`. The values-only and the vectors paths run the same
//! SVD, so their values are the same bits. Structural zeros, `kappa` and the bounds
//! stay on the real geometry G (24 columns). The canonical basis inside each pair's
//! eigenspace is chosen later ([`super::structured_canonical`]).

use crate::error::SolveError;
use crate::linalg::jacobi::JacobiSvd;
use crate::linalg::jacobi_complex::ComplexJacobiSvd;
use crate::model::elements::Coupling;
use crate::model::{Layout, FIRST_PLANET};

use super::factored::{normalize, pinned_zeros, zeros_and_bounds, RankCache};
use super::structured_basis::{mass, planet_columns, ra_columns, tt_columns, Col, Virtual, COS, SIN};
use std::f64::consts::PI;

/// Relative tolerance of the first-harmonic test of the TT rows
/// ([`TypeFactor::collect_tt`]): `|r(alpha) + r(alpha + pi)| <= HARMONIC_TOL max |r|`
/// entry by entry. The rows are evaluated by trigonometry at angles half a turn apart,
/// so a first harmonic passes at a few eps; a constant part is of the order of the row.
const HARMONIC_TOL: f64 = 1e-12;

/// Relative tolerance of the quarter-turn pairing of the TT rows
/// ([`TypeFactor::pair_rows`], [`TypeFactor::complex_rows`]): a row `r'` is the partner
/// of `r = [a, b]` when `|r' -+ [-b, a]| <= PAIR_TOL max |r|` entry by entry. The
/// partner of a planet row is the row of the planet a quarter turn on, evaluated by
/// trigonometry (a few eps off), and the complex factor keeps the lead row only: a
/// row-wise perturbation of at most `PAIR_TOL` relative, inside the Jacobi SVD's own
/// row-wise backward error (`n_T eps`, n_T = 24).
const PAIR_TOL: f64 = 16.0 * f64::EPSILON;
use super::structured::{RA, TT};

/// The columns of problem `ty` (RA, TT or PLANET), `structured_basis`'s.
pub(super) fn type_columns(ty: u8) -> Vec<Col> {
    match ty {
        RA => ra_columns(),
        TT => tt_columns(),
        _ => planet_columns(),
    }
}

/// The factor of one reduced problem and its buffers.
pub(super) struct TypeFactor {
    ty: u8,
    pub(super) cols: Vec<Col>,
    /// row-major F and G of the active projected rows (capacity `cap` rows)
    f: Vec<f64>,
    g: Vec<f64>,
    cap: usize,
    /// M_T^-1/2 of the columns
    s: Vec<f64>,
    svd: JacobiSvd,
    /// TT: the complex factor (one row per quarter-turn pair of rows, `n / 2` columns),
    /// its SVD and outputs; `pairs` the (lead, partner) rows of the last geometry, empty
    /// when the rows do not pair (then the real SVD solves); `complex` false forces
    /// the real SVD (tests and comparisons)
    complex: bool,
    pairs: Vec<(usize, usize)>,
    csvd: ComplexJacobiSvd,
    cre: Vec<f64>,
    cim: Vec<f64>,
    csigma: Vec<f64>,
    cvr: Vec<f64>,
    cvi: Vec<f64>,
    rank: RankCache,
    sigma: Vec<f64>,
    v: Vec<f64>,
    /// the rows of the last geometry: per row the slot of its stiffness k in the virtual
    /// gear and its weight w, and the projected row `a` (row-major, entries flushed in G
    /// zero), so that a row of F is `sqrt(k) w a M_T^-1/2`
    rows: Vec<(usize, f64)>,
    a: Vec<f64>,
    /// the merged single-entry rows after `rows` ([`TypeFactor::merge_single`]): per row
    /// its column and its springs `members[from..to]`, each (slot of k, w a)
    merged: Vec<(usize, usize, usize)>,
    members: Vec<(usize, f64)>,
    /// (geometry id, bits of 1 / L) of `rows`, `a`, `g`, and their (rank, kappa) once known
    built: Option<(u64, u64)>,
    rank_kappa: Option<(usize, f64)>,
}

impl TypeFactor {
    /// The factor of problem `ty` (RA, TT or PLANET) of gears whose virtual gear has layout `lv`.
    pub(super) fn new(ty: u8, lv: &Layout) -> Self {
        Self::with_columns(ty, type_columns(ty), lv)
    }

    /// The factor of problem `ty` on the columns `cols` (the type's columns less some
    /// held central ones: [`super::structured_speed`]; a TT column and its quarter-turn
    /// partner are kept or left out together, so the pairs survive).
    pub(super) fn with_columns(ty: u8, cols: Vec<Col>, lv: &Layout) -> Self {
        let n = cols.len();
        let planet_rows = 6 * lv.bearing_counts[FIRST_PLANET] + 4;
        let cap = 6 * lv.bearing_counts[..3].iter().sum::<usize>() + 3 * planet_rows;
        TypeFactor {
            ty,
            cols,
            f: vec![0.0; cap * n],
            g: vec![0.0; cap * n],
            cap,
            s: vec![0.0; n],
            svd: JacobiSvd::new(n),
            complex: ty == TT && n.is_multiple_of(2),
            pairs: Vec::with_capacity(cap / 2),
            csvd: ComplexJacobiSvd::new(n / 2),
            cre: vec![0.0; cap * n / 2],
            cim: vec![0.0; cap * n / 2],
            csigma: vec![0.0; n / 2],
            cvr: vec![0.0; n * n / 4],
            cvi: vec![0.0; n * n / 4],
            rank: RankCache::new(),
            sigma: vec![0.0; n],
            v: vec![0.0; n * n],
            rows: Vec::with_capacity(cap),
            a: vec![0.0; cap * n],
            merged: Vec::with_capacity(n),
            members: Vec::with_capacity(cap),
            built: None,
            rank_kappa: None,
        }
    }

    /// The modes of this problem for the virtual gear `virt` (filled), `m` the mass
    /// diagonal of the real gear and `inv_l` the scale of its rotation columns
    /// ([`super::factored::inverse_moment_arm`]): ascending eigenvalues into `vals` (n_T),
    /// their bounds into `bounds` and, if given, the reduced M-orthonormal vectors into
    /// `vecs` (n_T x n_T column-major, column j for `vals[j]`). Returns the structural
    /// zero count (the first ones, exactly 0.0).
    pub(super) fn solve(&mut self, virt: &Virtual, m: &[f64], inv_l: f64, vals: &mut [f64], bounds: &mut [f64], vecs: Option<&mut [f64]>) -> Result<usize, SolveError> {
        let n = self.cols.len();
        for (s, &c) in self.s.iter_mut().zip(&self.cols) {
            *s = 1.0 / mass(m, c).sqrt();
        }
        let rows = self.build_rows(virt, inv_l)?;
        let (rank, kappa) = match self.rank_kappa {
            Some(rk) => rk,
            None => *self.rank_kappa.insert(self.rank.rank_and_condition(&mut self.svd, &self.g[..rows * n], rows, n)?),
        };
        let n_zero = n - rank;
        if self.ty == TT && n_zero % 2 == 1 {
            return Err(SolveError::Eigen(format!("the translational-tilting problem has an odd structural zero count {n_zero} (its modes come in pairs); use method=\"full\"")));
        }
        let complex_rows = self.complex_rows(rows);
        let f = &self.f[..rows * n];
        match vecs {
            Some(q) => {
                match complex_rows {
                    Some(rc) => {
                        let h = n / 2;
                        self.csvd.with_vectors(&self.cre[..rc * h], &self.cim[..rc * h], rc, &mut self.csigma, &mut self.cvr, &mut self.cvi)?;
                        // singular vector z of the complex factor: the pair [Re z; Im z], [-Im z; Re z]
                        for i in 0..h {
                            self.sigma[2 * i] = self.csigma[i];
                            self.sigma[2 * i + 1] = self.csigma[i];
                            let (zr, zi) = (&self.cvr[i * h..(i + 1) * h], &self.cvi[i * h..(i + 1) * h]);
                            let (v0, v1) = self.v[2 * i * n..(2 * i + 2) * n].split_at_mut(n);
                            v0[..h].copy_from_slice(zr);
                            v0[h..].copy_from_slice(zi);
                            for (d, &a) in v1[..h].iter_mut().zip(zi) {
                                *d = -a;
                            }
                            v1[h..].copy_from_slice(zr);
                        }
                    }
                    None => {
                        self.svd.with_vectors(f, rows, &mut self.sigma, &mut self.v)?;
                    }
                }
                // ascending: column j of q is right singular vector n-1-j, u = M_T^-1/2 v
                for j in 0..n {
                    let src = &self.v[(n - 1 - j) * n..(n - j) * n];
                    for ((d, &a), &w) in q[j * n..(j + 1) * n].iter_mut().zip(src).zip(&self.s) {
                        *d = a * w;
                    }
                }
            }
            None => match complex_rows {
                Some(rc) => {
                    let h = n / 2;
                    self.csvd.values(&self.cre[..rc * h], &self.cim[..rc * h], rc, &mut self.csigma)?;
                    for i in 0..h {
                        self.sigma[2 * i] = self.csigma[i];
                        self.sigma[2 * i + 1] = self.csigma[i];
                    }
                }
                None => {
                    self.svd.values(f, rows, &mut self.sigma)?;
                }
            },
        }
        let sigma = |j: usize| self.sigma[n - 1 - j];
        for (j, v) in vals.iter_mut().enumerate() {
            *v = sigma(j) * sigma(j);
        }
        if self.ty == TT {
            // the pairs, each one value: the geometric mean of its two singular values
            for a in (n_zero..n).step_by(2) {
                let lambda = sigma(a) * sigma(a + 1);
                vals[a] = lambda;
                vals[a + 1] = lambda;
            }
        }
        zeros_and_bounds(vals, n_zero, kappa, self.sigma[0] * self.sigma[0], bounds)?;
        Ok(n_zero)
    }

    /// Whether the real Jacobi SVD of this problem starts from the eigen preconditioner
    /// (`JacobiSvd::set_preconditioning`); for comparisons.
    #[cfg(test)]
    pub(super) fn set_preconditioning(&mut self, on: bool) {
        self.svd.set_preconditioning(on);
    }

    /// Whether the real SVD (`false`) or, for TT rows that pair, the complex SVD of the
    /// Hermitian factor (`true`, the default) solves the TT problem; for comparisons.
    #[cfg(test)]
    pub(super) fn set_complex(&mut self, on: bool) {
        self.complex = on && self.ty == TT && self.cols.len().is_multiple_of(2);
    }

    /// TT: pairs the rows of G of the last geometry by the quarter turn `J [a, b] =
    /// [-b, a]` (the columns' halves, `structured_basis::tt_columns`): each row with the
    /// first later row equal to `+- J` of it to [`PAIR_TOL`] (G's rows are normalized).
    /// Into `pairs`, the first of each as its lead; empty if a row has no partner.
    fn pair_rows(&mut self) {
        self.pairs.clear();
        let n = self.cols.len();
        if !self.complex {
            return;
        }
        let rows = self.rows.len() + self.merged.len();
        let g = &self.g[..rows * n];
        let mut taken = vec![false; rows];
        for r in 0..rows {
            if taken[r] {
                continue;
            }
            let lead = &g[r * n..(r + 1) * n];
            match (r + 1..rows).find(|&q| !taken[q] && quarter_partner(lead, &g[q * n..(q + 1) * n]).is_some()) {
                Some(q) => {
                    taken[q] = true;
                    self.pairs.push((r, q));
                }
                None => {
                    self.pairs.clear();
                    return;
                }
            }
        }
    }

    /// TT with paired rows whose rows of F (the `rows` just built) are pairs `f`, `+- J f`
    /// to [`PAIR_TOL`]: the complex factor into `cre`, `cim`, one row `a - i b` per
    /// lead row `f = [a, b]` (the real embedding `[[Re, -Im], [Im, Re]]` of that
    /// factor has the rows `[a, b]` and `[-b, a]`: F with each partner row replaced by
    /// `+- J` of its lead, the same Gram to `PAIR_TOL` row by row). Returns its row
    /// count, or None (the real SVD solves).
    fn complex_rows(&mut self, rows: usize) -> Option<usize> {
        let n = self.cols.len();
        if !self.complex || self.pairs.is_empty() || 2 * self.pairs.len() != rows {
            return None;
        }
        let h = n / 2;
        let f = &self.f[..rows * n];
        if !self.pairs.iter().all(|&(r, q)| quarter_partner(&f[r * n..(r + 1) * n], &f[q * n..(q + 1) * n]).is_some()) {
            return None;
        }
        for (i, &(r, _)) in self.pairs.iter().enumerate() {
            let fr = &f[r * n..(r + 1) * n];
            self.cre[i * h..(i + 1) * h].copy_from_slice(&fr[..h]);
            for (d, &b) in self.cim[i * h..(i + 1) * h].iter_mut().zip(&fr[h..]) {
                *d = -b;
            }
        }
        Some(self.pairs.len())
    }

    /// The structural zero count of this problem when, besides the springs, the columns
    /// with `pinned[k]` are constrained to zero: `n_T` less the rank of the geometry
    /// `G_T` with one unit row per pinned column appended, by the one rule of
    /// [`crate::modal::factored::pinned_zeros`]. At speed
    /// the pinned columns are those the centripetal stiffness acts on, and this is the
    /// dimension of `null K_T ∩ null C_T`.
    /// Only G enters (the masses do not): the rows of F are not rebuilt.
    pub(super) fn structural_zeros_pinned(&mut self, virt: &Virtual, inv_l: f64, pinned: &[bool]) -> Result<usize, SolveError> {
        let n = self.cols.len();
        let rows = self.geometry(virt, inv_l)?;
        let cols: Vec<usize> = pinned.iter().enumerate().filter(|(_, &b)| b).map(|(k, _)| k).collect();
        pinned_zeros(&mut self.svd, &self.g[..rows * n], rows, n, &cols)
    }

    /// The projected rows and G of the geometry of `virt` (and `inv_l`), made unless they
    /// are those of the last call; returns the number of rows.
    fn geometry(&mut self, virt: &Virtual, inv_l: f64) -> Result<usize, SolveError> {
        let id = (virt.geometry(), inv_l.to_bits());
        if self.built != Some(id) {
            self.built = None;
            self.rank_kappa = None;
            self.project(virt, inv_l)?;
            self.pair_rows();
            self.built = Some(id);
        }
        Ok(self.rows.len() + self.merged.len())
    }

    /// Writes the rows of F of the active springs that enter this problem, and G with
    /// them when the geometry of `virt` (or `inv_l`) is not that of the last call;
    /// returns their number. F is `sqrt(k) w a M_T^-1/2` either way (a merged row:
    /// `sqrt(sum_i (sqrt(k_i) w_i a_i)^2) M_T^-1/2` in its one column), so a kept geometry
    /// gives the rows of a fresh one bit for bit.
    fn build_rows(&mut self, virt: &Virtual, inv_l: f64) -> Result<usize, SolveError> {
        self.geometry(virt, inv_l)?;
        let n = self.cols.len();
        for (r, &(slot, w)) in self.rows.iter().enumerate() {
            let sk = virt.x[slot].sqrt() * w;
            let (fr, ar) = (&mut self.f[r * n..(r + 1) * n], &self.a[r * n..(r + 1) * n]);
            for ((f, &a), &s) in fr.iter_mut().zip(ar).zip(&self.s) {
                *f = (sk * a) * s;
            }
        }
        let plain = self.rows.len();
        for (r, &(c, from, to)) in self.merged.iter().enumerate() {
            let sum: f64 = self.members[from..to].iter().map(|&(slot, wa)| (virt.x[slot].sqrt() * wa).powi(2)).sum();
            let fr = &mut self.f[(plain + r) * n..(plain + r + 1) * n];
            fr.fill(0.0);
            fr[c] = sum.sqrt() * self.s[c];
        }
        Ok(plain + self.merged.len())
    }

    /// The active springs that enter this problem, their projections on the columns and
    /// the rows of G ([`TypeFactor::collect`]): the rows of one virtual planet (RA,
    /// planet) or, TT, of two at a quarter turn ([`TypeFactor::collect_tt`]); then the
    /// rows with a single entry merged per column ([`TypeFactor::merge_single`]).
    fn project(&mut self, virt: &Virtual, inv_l: f64) -> Result<(), SolveError> {
        let p = virt.planets as f64;
        if self.ty != TT || !self.collect_tt(virt, inv_l)? {
            // which virtual planets enter, and the weight of their rows
            let (planets, weight, central) = match self.ty {
                RA => (1, p.sqrt(), true),
                TT => (3, (p / 3.0).sqrt(), true),
                _ => (1, 1.0, false),
            };
            self.collect(virt, &virt.x, &virt.pats, planets, weight, central, inv_l)?;
        }
        self.merge_single();
        Ok(())
    }

    /// The TT rows from two virtual planets at `alpha_1` and `alpha_1 + pi / 2`, weight
    /// `sqrt(p / 2)`: every TT-projected row of a planet's element is a pure first
    /// harmonic of the planet angle, `r(alpha) = a cos alpha + b sin alpha` (central x, y,
    /// phi, theta turn with the planet as vectors; planet DOFs, in the planet's frame,
    /// times the cos / sin pattern), so `sum_i r(alpha_i)^T r(alpha_i)` over p equally
    /// spaced planets is `p / 2 (a^T a + b^T b)`, which the two planets a quarter turn
    /// apart give exactly, with two thirds of the three virtual planets' rows. Checked on
    /// the rows themselves (a constant part would show as `r(alpha + pi) != -r(alpha)`):
    /// false, nothing kept, when a row is not a first harmonic to `HARMONIC_TOL`.
    fn collect_tt(&mut self, virt: &Virtual, inv_l: f64) -> Result<bool, SolveError> {
        let lv = &virt.layout;
        let pf = virt.planets as f64;
        let a0 = virt.x[lv.planet_angle(0)];
        let alpha = [a0, a0 + 0.5 * PI, a0 + PI];
        let mut x = virt.x.clone();
        for (k, &a) in alpha.iter().enumerate() {
            x[lv.planet_angle(k)] = a;
        }
        let mut pats = virt.pats;
        for (v, &a) in alpha.iter().enumerate() {
            pats[COS][v] = (2.0 / pf).sqrt() * a.cos();
            pats[SIN][v] = (2.0 / pf).sqrt() * a.sin();
        }
        // the rows of planet 3 (at alpha + pi) against those of planet 1
        self.collect(virt, &x, &pats, 3, 1.0, false, inv_l)?;
        let n = self.cols.len();
        let rows = self.rows.len();
        let per = rows / 3;
        let harmonic = (0..per).all(|r| {
            let (r0, r2) = (&self.a[r * n..(r + 1) * n], &self.a[(2 * per + r) * n..(2 * per + r + 1) * n]);
            let big = r0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            r0.iter().zip(r2).all(|(u, v)| (u + v).abs() <= HARMONIC_TOL * big)
        });
        if !harmonic || 3 * per != rows {
            return Ok(false);
        }
        self.collect(virt, &x, &pats, 2, (pf / 2.0).sqrt(), true, inv_l)?;
        Ok(true)
    }

    /// Into `rows`, `a` and `g`: the active springs of the gear `x` (the virtual layout)
    /// that enter this problem (central bearings when `central`, the elements of the
    /// virtual planets `0..planets` with weight `weight`), their projections on the
    /// columns with the planet patterns `pats`, and the rows of G: the rotation columns
    /// scaled by `inv_l`, each row normalized, entries below
    /// [`super::factored::ROW_FLUSH`] zero in G and `a`.
    #[allow(clippy::too_many_arguments)]
    fn collect(&mut self, virt: &Virtual, x: &[f64], pats: &[[f64; 3]; 4], planets: usize, weight: f64, central: bool, inv_l: f64) -> Result<(), SolveError> {
        let n = self.cols.len();
        let (cols, cap) = (&self.cols, self.cap);
        let (rows, a, g) = (&mut self.rows, &mut self.a, &mut self.g);
        rows.clear();
        let lv = &virt.layout;
        let mut status = Ok(());
        virt.for_each_element_of(x, |e| {
            if e.stiffness <= 0.0 {
                return;
            }
            let (body_a, body_b) = e.coupling().bodies();
            let planet = body_b.and_then(Layout::planet_of);
            let w = match (e.coupling(), planet) {
                (Coupling::Ground(_), _) if central => 1.0,
                (Coupling::Pair(..), Some(v)) if v < planets => weight,
                _ => return,
            };
            let r = rows.len();
            debug_assert!(r < cap);
            let (ar, gr) = (&mut a[r * n..(r + 1) * n], &mut g[r * n..(r + 1) * n]);
            let mut any = false;
            for ((ac, gc), &c) in ar.iter_mut().zip(gr.iter_mut()).zip(cols) {
                *ac = match c {
                    Col::Central { body, dof } if body == body_a => e.row_a[dof],
                    Col::Central { body, dof } if Some(body) == body_b => e.row_b[dof],
                    Col::Central { .. } => 0.0,
                    Col::Planet { pattern, dof } => planet.map_or(0.0, |v| e.row_b[dof] * pats[pattern][v]),
                };
                *gc = if c.is_rotation() { *ac * inv_l } else { *ac };
                any |= *ac != 0.0;
            }
            if any {
                normalize(gr, ar);
                match e.tag.stiffness_slot(lv) {
                    Some(slot) => rows.push((slot, w)),
                    None => status = Err(SolveError::InvalidInput(format!("the structured solver reduces the gear's own elements only, not {}", e.tag.name()))),
                }
            }
        })?;
        status
    }

    /// Merges the rows with a single nonzero entry (a tilt, torsion or axial spring of
    /// a body: `c_i e_j`) per column j, when there are several: their Gram
    /// `sum_i c_i^2 e_j e_j^T` is that of the one row `sqrt(sum_i c_i^2) e_j`, exactly
    /// parallel rows, so the singular values and the structural rank are those of the
    /// unmerged factor (the row is a unit row of G). The other rows keep their order;
    /// the merged ones follow them (`merged`, their springs in `members`).
    fn merge_single(&mut self) {
        let n = self.cols.len();
        self.merged.clear();
        self.members.clear();
        let single = |a: &[f64]| {
            let mut it = a.iter().enumerate().filter(|(_, v)| **v != 0.0);
            match (it.next(), it.next()) {
                (Some((c, &v)), None) => Some((c, v)),
                _ => None,
            }
        };
        let mut count = vec![0usize; n];
        for r in 0..self.rows.len() {
            if let Some((c, _)) = single(&self.a[r * n..(r + 1) * n]) {
                count[c] += 1;
            }
        }
        let mut keep = 0;
        let mut groups: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for r in 0..self.rows.len() {
            let (slot, w) = self.rows[r];
            match single(&self.a[r * n..(r + 1) * n]) {
                Some((c, v)) if count[c] > 1 => groups[c].push((slot, w * v)),
                _ => {
                    if keep != r {
                        self.a.copy_within(r * n..(r + 1) * n, keep * n);
                        self.g.copy_within(r * n..(r + 1) * n, keep * n);
                    }
                    self.rows[keep] = (slot, w);
                    keep += 1;
                }
            }
        }
        self.rows.truncate(keep);
        for (c, members) in groups.into_iter().enumerate().filter(|(_, m)| !m.is_empty()) {
            let r = keep + self.merged.len();
            let gr = &mut self.g[r * n..(r + 1) * n];
            gr.fill(0.0);
            gr[c] = 1.0;
            self.merged.push((c, self.members.len(), self.members.len() + members.len()));
            self.members.extend(members);
        }
    }
}

/// Whether `q = s J r` to [`PAIR_TOL`] `max |r|` entry by entry for a sign `s`
/// (`J [a, b] = [-b, a]`, the halves of the even-length rows); the sign, or None.
fn quarter_partner(r: &[f64], q: &[f64]) -> Option<f64> {
    let n = r.len();
    if n % 2 == 1 || q.len() != n {
        return None;
    }
    let h = n / 2;
    let (ra, rb) = r.split_at(h);
    let (qa, qb) = q.split_at(h);
    // the largest |r_i| (first on ties): J r has it at the partner position. The
    // maximum in lanes (`amax_finite`: max is exact, NaNs ignored), then its first
    // position: no chain of dependent compares
    let big = crate::linalg::eigen::amax_finite(r).0;
    if big == 0.0 {
        return None;
    }
    let at = r.iter().position(|v| v.abs() == big).unwrap_or(0);
    // (J r)_i = -r_(i+h) for i < h, r_(i-h) after: the sign from its largest entry
    let (jr, qv) = if at < h { (r[at], qb[at]) } else { (-r[at], qa[at - h]) };
    let s = if (qv >= 0.0) == (jr >= 0.0) { 1.0 } else { -1.0 };
    let tol = PAIR_TOL * big;
    // every entry tested (the and of all, without early exits: it vectorizes)
    let ok = qa.iter().zip(rb).fold(true, |ok, (&v, &b)| ok & ((v + s * b).abs() <= tol)) & qb.iter().zip(ra).fold(true, |ok, (&v, &a)| ok & ((v - s * a).abs() <= tol));
    ok.then_some(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{example_gear, mass_diagonal, BearingField, MeshField, CARRIER, RING};

    /// The pairing test as first written: the largest entry by a serial scan, the
    /// entries tested with early exits.
    fn quarter_partner_serial(r: &[f64], q: &[f64]) -> Option<f64> {
        let n = r.len();
        if n % 2 == 1 || q.len() != n {
            return None;
        }
        let h = n / 2;
        let (ra, rb) = r.split_at(h);
        let (qa, qb) = q.split_at(h);
        let (mut at, mut big) = (0, 0.0f64);
        for (i, v) in r.iter().enumerate() {
            if v.abs() > big {
                (at, big) = (i, v.abs());
            }
        }
        if big == 0.0 {
            return None;
        }
        let (jr, qv) = if at < h { (r[at], qb[at]) } else { (-r[at], qa[at - h]) };
        let s = if (qv >= 0.0) == (jr >= 0.0) { 1.0 } else { -1.0 };
        let tol = PAIR_TOL * big;
        let ok = qa.iter().zip(rb).all(|(&v, &b)| (v + s * b).abs() <= tol) && qb.iter().zip(ra).all(|(&v, &a)| (v - s * a).abs() <= tol);
        ok.then_some(s)
    }

    #[test]
    fn the_pairing_test_is_the_serial_rule() {
        // partners of both signs, near misses either side of the tolerance, ties of the
        // largest entry, zeros, NaNs, odd and unequal lengths
        let mut seed = 11u64;
        let mut next = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut decided = [0usize; 3];
        for n in [0, 1, 2, 3, 6, 12, 24, 25] {
            for case in 0..40 {
                let mut r: Vec<f64> = (0..n).map(|_| next()).collect();
                if case % 5 == 1 && n > 3 {
                    r[1] = 0.7;
                    r[n - 1] = -0.7; // a tie of the largest
                }
                if case % 7 == 2 {
                    r.iter_mut().for_each(|v| *v = 0.0);
                }
                let h = n / 2;
                let s = if case % 2 == 0 { 1.0 } else { -1.0 };
                let mut q: Vec<f64> = (0..n).map(|i| if n % 2 == 1 { r[i] } else if i < h { -s * r[i + h] } else { s * r[i - h] }).collect();
                let big = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                match case % 4 {
                    1 if n > 0 => q[n / 3] += 15.0 * f64::EPSILON * big,
                    2 if n > 0 => q[n / 3] += 17.0 * f64::EPSILON * big,
                    3 if n > 2 && case % 3 == 0 => r[2] = f64::NAN,
                    _ => {}
                }
                let got = quarter_partner(&r, &q);
                assert_eq!(got, quarter_partner_serial(&r, &q), "n = {n}, case {case}");
                decided[match got { None => 0, Some(v) if v > 0.0 => 1, _ => 2 }] += 1;
                assert_eq!(quarter_partner(&r, &q[..n.saturating_sub(1)]), None);
            }
        }
        // both signs and refusals were met
        assert!(decided.iter().all(|&c| c > 10), "{decided:?}");
    }

    /// F^T F (n x n, row-major) of the first `rows` rows of the factor.
    fn gram(f: &TypeFactor, rows: usize) -> Vec<f64> {
        let n = f.cols.len();
        let mut out = vec![0.0; n * n];
        for r in 0..rows {
            let row = &f.f[r * n..(r + 1) * n];
            for i in 0..n {
                for j in 0..n {
                    out[i * n + j] += row[i] * row[j];
                }
            }
        }
        out
    }

    /// The TT problem by the complex SVD of the Hermitian factor (the default: the rows
    /// pair) and by the real SVD of the 24-column factor: the same structural zeros,
    /// eigenvalues within the sum of their bounds, every pair spanning the same
    /// M_T-orthonormal eigenspace (for pairs apart from the others), each pair exactly
    /// one value; values-only and vectors paths the same bits.
    #[test]
    fn complex_and_real_tt_solves_agree() {
        for p in [3, 4, 5, 7, 12] {
            let rs = if p <= 6 { 0.024 } else { 1.15 * 0.016 * (1.0 / (PI / p as f64).sin() - 1.0) };
            let (l, x0) = example_gear(p, rs);
            let mut graded = x0.clone();
            for i in 0..p {
                graded[l.planet_angle(i)] += 0.3;
                graded[l.ring_mesh(i, MeshField::TiltStiffness)] *= 0.2;
            }
            graded[l.bearing(RING, 0, BearingField::Torsional)] = 5e12;
            graded[l.bearing(CARRIER, 1, BearingField::Torsional)] = 250.0;
            let mut free = x0.clone();
            for k in 0..2 {
                for b in [RING, CARRIER] {
                    free[l.bearing(b, k, BearingField::Radial)] = 0.0;
                }
            }
            for (what, x) in [("plain", &x0), ("graded", &graded), ("free", &free)] {
                let mut virt = Virtual::new(&l);
                virt.fill(&l, x);
                let mut m = vec![0.0; l.n_dof()];
                mass_diagonal(&l, x, &mut m);
                let inv_l = virt.inverse_moment_arm();
                let n = 24;
                let mut out = Vec::new();
                for complex in [true, false] {
                    let mut f = TypeFactor::new(TT, &virt.layout);
                    f.set_complex(complex);
                    let (mut vals, mut bounds, mut q) = (vec![0.0; n], vec![0.0; n], vec![0.0; n * n]);
                    let z = f.solve(&virt, &m, inv_l, &mut vals, &mut bounds, Some(&mut q)).unwrap();
                    let rows = f.rows.len() + f.merged.len();
                    assert_eq!(f.complex_rows(rows).is_some(), complex, "p = {p} {what}: the rows pair");
                    let (mut v2, mut b2) = (vec![0.0; n], vec![0.0; n]);
                    assert_eq!(f.solve(&virt, &m, inv_l, &mut v2, &mut b2, None).unwrap(), z);
                    assert_eq!(v2.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), vals.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
                    let mt: Vec<f64> = f.cols.iter().map(|&c| mass(&m, c)).collect();
                    out.push((z, vals, bounds, q, mt));
                }
                let ((z, vc, bc, qc, mt), (zr, vr, br, qr, _)) = (&out[0], &out[1]);
                assert_eq!(z, zr, "p = {p} {what}");
                assert_eq!(z % 2, 0);
                for j in 0..n {
                    assert!((vc[j] - vr[j]).abs() <= (bc[j] + br[j]) * vr[j], "p = {p} {what} {j}: {} vs {} (bounds {:e}, {:e})", vc[j], vr[j], bc[j], br[j]);
                }
                for a in (*z..n).step_by(2) {
                    assert_eq!(vc[a], vc[a + 1]);
                    let gap = |b: usize| ((vc[b] - vc[a]) / vc[a]).abs();
                    if (*z..n).filter(|&b| b != a && b != a + 1).any(|b| gap(b) < 1e-6) {
                        continue;
                    }
                    // C = A^T M_T B of the two pairs' columns, orthogonal when they span one space
                    let col = |q: &[f64], j: usize| q[j * n..(j + 1) * n].to_vec();
                    for i in [a, a + 1] {
                        let s: f64 = [a, a + 1].iter().map(|&j| (0..n).map(|r| col(qc, i)[r] * mt[r] * col(qr, j)[r]).sum::<f64>().powi(2)).sum();
                        assert!((s - 1.0).abs() < 1e-8, "p = {p} {what} pair {a}: {s}");
                    }
                }
            }
        }
    }

    /// The rows as built (TT from two virtual planets a quarter turn apart, single-entry
    /// rows merged) have the Gram of the three virtual planets' rows, unmerged, to
    /// round-off, and fewer rows: the same reduced K.
    #[test]
    fn reduced_rows_keep_the_gram_of_the_virtual_planets() {
        for p in [3, 4, 5, 7, 12] {
            let rs = if p <= 6 { 0.024 } else { 1.15 * 0.016 * (1.0 / (PI / p as f64).sin() - 1.0) };
            let (l, mut x) = example_gear(p, rs);
            for i in 0..p {
                x[l.planet_angle(i)] += 0.3;
                x[l.ring_mesh(i, MeshField::TiltStiffness)] *= 0.2;
            }
            x[l.bearing(RING, 0, BearingField::Torsional)] = 5e12;
            x[l.bearing(CARRIER, 1, BearingField::Torsional)] = 250.0;
            let mut virt = Virtual::new(&l);
            virt.fill(&l, &x);
            let mut m = vec![0.0; l.n_dof()];
            mass_diagonal(&l, &x, &mut m);
            let inv_l = virt.inverse_moment_arm();
            for t in [RA, TT, super::super::structured::PLANET] {
                let mut f = TypeFactor::new(t, &virt.layout);
                let n = f.cols.len();
                for (s, &c) in f.s.iter_mut().zip(&f.cols) {
                    *s = 1.0 / mass(&m, c).sqrt();
                }
                let rows = f.build_rows(&virt, inv_l).unwrap();
                let reduced = gram(&f, rows);
                // the plain rows: three virtual planets (TT), nothing merged
                let pf = p as f64;
                let (planets, weight, central) = match t {
                    RA => (1, pf.sqrt(), true),
                    TT => (3, (pf / 3.0).sqrt(), true),
                    _ => (1, 1.0, false),
                };
                let mut plain = TypeFactor::new(t, &virt.layout);
                plain.s.copy_from_slice(&f.s);
                plain.collect(&virt, &virt.x, &virt.pats, planets, weight, central, inv_l).unwrap();
                let count = plain.rows.len();
                for (r, &(slot, w)) in plain.rows.iter().enumerate() {
                    let sk = virt.x[slot].sqrt() * w;
                    for j in 0..n {
                        plain.f[r * n + j] = (sk * plain.a[r * n + j]) * plain.s[j];
                    }
                }
                let full = gram(&plain, count);
                assert!(rows < count, "p = {p}, type {t}: {rows} rows, {count} unreduced");
                if t == TT {
                    let mut q = TypeFactor::new(t, &virt.layout);
                    assert!(q.collect_tt(&virt, inv_l).unwrap(), "p = {p}: the TT rows are first harmonics");
                }
                for i in 0..n {
                    for j in 0..n {
                        let scale = (full[i * n + i] * full[j * n + j]).sqrt();
                        let d = (reduced[i * n + j] - full[i * n + j]).abs();
                        assert!(d <= 1e-13 * scale, "p = {p}, type {t}, ({i}, {j}): {} vs {}", reduced[i * n + j], full[i * n + j]);
                    }
                }
            }
        }
    }
}
#[cfg(test)]
mod probe {
    use super::*;
    use crate::model::{example_gear, mass_diagonal};
    /// Wall time of the TT solve (real vs complex SVD), p = 12, interleaved, best of.
    #[test]
    #[ignore]
    fn probe_tt_real_vs_complex() {
        let p = 12;
        let rs = 1.15 * 0.016 * (1.0 / (PI / p as f64).sin() - 1.0);
        let (l, x) = example_gear(p, rs);
        let mut virt = Virtual::new(&l);
        virt.fill(&l, &x);
        let mut m = vec![0.0; l.n_dof()];
        mass_diagonal(&l, &x, &mut m);
        let inv_l = virt.inverse_moment_arm();
        let mut fs = [TypeFactor::new(TT, &virt.layout), TypeFactor::new(TT, &virt.layout)];
        fs[0].set_complex(false);
        let (mut vals, mut bounds, mut vecs) = (vec![0.0; 24], vec![0.0; 24], vec![0.0; 576]);
        for vectors in [true, false] {
            let mut best = [f64::INFINITY; 2];
            for _ in 0..200 {
                for (k, f) in fs.iter_mut().enumerate() {
                    let t = std::time::Instant::now();
                    for _ in 0..20 {
                        f.solve(&virt, &m, inv_l, &mut vals, &mut bounds, vectors.then_some(&mut vecs[..])).unwrap();
                    }
                    best[k] = best[k].min(t.elapsed().as_secs_f64() / 20.0 * 1e6);
                }
            }
            println!("vectors {vectors}: real {:.1} us, complex {:.1} us", best[0], best[1]);
        }
        let f = &mut fs[1];
        let rc = f.complex_rows(f.rows.len() + f.merged.len()).unwrap();
        for pre in [true, false] {
            let (t, sw) = crate::linalg::jacobi_complex::probe_steps(&f.cre[..rc * 12], &f.cim[..rc * 12], rc, 12, 300, pre);
            println!("complex steps (sort, QR, X, pre, sweeps) {t:.2?} us, {sw} sweeps");
        }
        let t = std::time::Instant::now();
        for _ in 0..1000 {
            std::hint::black_box(f.complex_rows(rc * 2));
        }
        println!("complex_rows {:.2} us", t.elapsed().as_secs_f64() * 1e3);
    }
}
