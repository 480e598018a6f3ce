//! The structured solver's fast path ([`super::structured::StructuredSolver::solve_fast`]):
//! the reduced K formed in floating point, so eigenvalues to `eps * lambda_max`
//! absolutely, as the full fast path.
//!
//! The reduced matrices are `Y^T K Y` ([`super::structured_basis`]) from the 6x6 blocks
//! of the virtual gear (`BlockMatrix`, its planets' blocks weighted by p / 3). The TT
//! columns come in rotation pairs, so the 24x24 TT matrix is the real form
//! `[[A, -B], [B, A]]` of the 12x12 Hermitian `A + iB` and is solved as that
//! (`hermitian.rs`): a quarter of the QL/QR work, and each complex eigenvector `z`
//! gives a TT pair `([Re z; Im z], [-Im z; Re z])` at once.
//!
//! Eigenvalues only, the three problems are reduced to tridiagonal form together
//! ([`reduce_together`]) and iterated in one paired root-free QL/QR run
//! (`sterf::sterf_pair`: RA and planet end to end, uncoupled, beside TT), so the small
//! problems' dependency chains overlap instead of running one after another. Zero
//! eigenvalues: those within `ZERO_TOL * max |lambda|` of 0, as the full fast path.

use crate::error::SolveError;
use crate::linalg::eigen::{check_finite, solve_scaled, stability_tol, EigenWorkspace, ZERO_TOL};
use crate::linalg::hermitian::{reduce_together, HermEigen};
use crate::linalg::sterf::sterf_pair;
use crate::model::assembly::BlockMatrix;
use crate::model::elements::Coupling;
use crate::model::{Layout, FIRST_PLANET};

use super::structured::ReducedModes;
use super::structured_basis::{mass, ra_columns, tt_columns, Col, Virtual, COS, ONE, SIN};

/// The stiffness blocks of the virtual gear, from which the reduced K are formed.
pub(super) struct ReducedK {
    /// central bearings only (to ground)
    bearings: BlockMatrix,
    /// every element of the three virtual planets (meshes and planet bearings)
    planets: BlockMatrix,
    /// pats[w][v]: pattern w (ONE, COS, SIN) at virtual planet v, times p / 3
    pats: [[f64; 3]; 3],
    /// p / 3
    scale: f64,
}

impl ReducedK {
    /// The blocks of the virtual gear `virt` (filled).
    pub(super) fn fill(&mut self, virt: &Virtual) -> Result<(), SolveError> {
        self.bearings.clear();
        self.planets.clear();
        let (bearings, planets) = (&mut self.bearings, &mut self.planets);
        let mut status = Ok(());
        virt.for_each_element(|e| {
            let added = if matches!(e.coupling(), Coupling::Ground(_)) { bearings.add(e) } else { planets.add(e) };
            if let Err(err) = added {
                status = Err(err);
            }
        })?;
        status?;
        let scale = self.scale;
        self.pats = [ONE, COS, SIN].map(|w| virt.pats[w].map(|v| scale * v));
        Ok(())
    }

    /// Reduced K (column-major r*r, r = cols.len()) and diagonal M of the columns `cols`.
    pub(super) fn reduce(&self, m: &[f64], cols: &[Col], kr: &mut [f64], mr: &mut [f64]) {
        let r = cols.len();
        for (a, &ca) in cols.iter().enumerate() {
            for (b, &cb) in cols.iter().enumerate() {
                kr[b * r + a] = self.entry(ca, cb);
            }
            mr[a] = mass(m, ca);
        }
    }

    /// The entry of the reduced K in the columns `ca`, `cb`.
    #[inline(always)]
    fn entry(&self, ca: Col, cb: Col) -> f64 {
        let coupling = |h: usize, w: usize, d: usize, e: usize| (0..3).map(|v| self.pats[w][v] * self.planets.coupling[v][h][(d, e)]).sum::<f64>();
        match (ca, cb) {
            // central members couple only through the planets: the virtual gear has no
            // element that would join two of them (`unsupported_coupling`)
            (Col::Central { body: h, dof: d }, Col::Central { body: g, dof: e }) => {
                if h == g { self.bearings.central[h][(d, e)] + self.scale * self.planets.central[h][(d, e)] } else { 0.0 }
            }
            (Col::Central { body: h, dof: d }, Col::Planet { pattern: w, dof: e }) => coupling(h, w, d, e),
            (Col::Planet { pattern: w, dof: d }, Col::Central { body: h, dof: e }) => coupling(h, w, e, d),
            // orthonormal patterns, identical planet blocks: sum_i w_i v_i K_i = delta_wv K_1
            (Col::Planet { pattern: w, dof: d }, Col::Planet { pattern: v, dof: e }) => {
                if w == v { self.planets.planet[0][(d, e)] } else { 0.0 }
            }
        }
    }

    /// The Hermitian form `re + i im` (12x12, lower triangles) of the scaled reduced
    /// TT matrix `[[A, -B], [B, A]]` in the rotation-paired columns `cols` (24):
    /// A and B from the first block column; the second one equals it by symmetry
    /// (test `tt_matrix_is_rotation_paired`). Returns M^-1/2 of the columns.
    pub(super) fn tt_hermitian(&self, m: &[f64], cols: &[Col], re: &mut [f64], im: &mut [f64]) -> [f64; 24] {
        let h = 12;
        let s: [f64; 24] = std::array::from_fn(|i| 1.0 / mass(m, cols[i]).sqrt());
        for j in 0..h {
            for i in j..h {
                let sij = s[i] * s[j];
                re[j * h + i] = self.entry(cols[i], cols[j]) * sij;
                im[j * h + i] = self.entry(cols[i + h], cols[j]) * (s[i + h] * s[j]);
            }
        }
        s
    }
}

/// The formed reduced matrices of the virtual gear and the small eigen-solvers.
pub(super) struct FastReduction {
    pub(super) k: ReducedK,
    pub(super) ra: Vec<Col>,
    pub(super) tt: Vec<Col>,
    ws_ra: EigenWorkspace,
    ws_p: EigenWorkspace,
    herm: HermEigen,
    /// values only: the RA and planet reductions, and their tridiagonals end to end
    /// (RA 0..12, planet 12..18, uncoupled) for one QL/QR run paired with TT's
    herm_ra: HermEigen,
    herm_p: HermEigen,
    td: [f64; 18],
    te: [f64; 18],
    /// RA (12x12) and planet (6x6) K, scaled in place for values only
    ka: Vec<f64>,
    kp: Vec<f64>,
    /// RA masses
    mr: Vec<f64>,
    /// H = re + i im (12x12 each), TT scaled; its eigenvalues and vectors
    re: Vec<f64>,
    im: Vec<f64>,
    tt_vals: Vec<f64>,
    vr: Vec<f64>,
    vi: Vec<f64>,
}

impl FastReduction {
    pub(super) fn new(l: &Layout) -> Self {
        FastReduction {
            k: ReducedK { bearings: BlockMatrix::zeros(0), planets: BlockMatrix::zeros(3), pats: [[0.0; 3]; 3], scale: l.planets as f64 / 3.0 },
            ra: ra_columns(),
            tt: tt_columns(),
            ws_ra: EigenWorkspace::new(12, true),
            ws_p: EigenWorkspace::new(6, true),
            herm: HermEigen::new(12),
            herm_ra: HermEigen::new(12),
            herm_p: HermEigen::new(6),
            td: [0.0; 18],
            te: [0.0; 18],
            ka: vec![0.0; 144],
            kp: vec![0.0; 36],
            mr: vec![0.0; 12],
            re: vec![0.0; 144],
            im: vec![0.0; 144],
            tt_vals: vec![0.0; 12],
            vr: vec![0.0; 144],
            vi: vec![0.0; 144],
        }
    }

    /// The modes of the three problems of the virtual gear `virt` into `out` (TT pairs
    /// as two columns; `m` the mass diagonal of the real gear, `p` its planet count).
    pub(super) fn solve(&mut self, virt: &Virtual, m: &[f64], p: usize, vectors: bool, out: &mut ReducedModes) -> Result<(), SolveError> {
        self.k.fill(virt)?;
        if vectors {
            self.solve_each(m, p, out)?;
        } else {
            self.solve_values(m, p, out)?;
        }
        for (j, &v) in self.tt_vals.iter().enumerate() {
            out.vals[1][2 * j] = v;
            out.vals[1][2 * j + 1] = v;
        }
        // one zero threshold over the whole spectrum, as the full solve does
        let counts = [12, 24, if p > 3 { 6 } else { 0 }];
        let big = (0..3).flat_map(|t| out.vals[t][..counts[t]].iter()).fold(0.0f64, |a, v| a.max(v.abs()));
        let tol = ZERO_TOL * big;
        for (t, &count) in counts.iter().enumerate() {
            for v in &mut out.vals[t][..count] {
                if v.abs() <= tol {
                    *v = 0.0;
                }
            }
        }
        Ok(())
    }

    /// The reduced matrices: RA K and M (`ka`, `mr`), planet K (`kp`; its M is that
    /// of planet 1) and TT's Hermitian form (`re`, `im`, scaled); returns TT's M^-1/2.
    fn build(&mut self, m: &[f64]) -> [f64; 24] {
        self.k.reduce(m, &self.ra, &mut self.ka, &mut self.mr);
        // planet modes: K_1 and M_1 directly (sum_i w_i^2 K_i = K_1 for a unit pattern of a tuned gear)
        for a in 0..6 {
            for b in 0..6 {
                self.kp[b * 6 + a] = self.k.planets.planet[0][(a, b)];
            }
        }
        self.k.tt_hermitian(m, &self.tt, &mut self.re, &mut self.im)
    }

    /// The three reduced problems with vectors, each solved alone.
    fn solve_each(&mut self, m: &[f64], p: usize, out: &mut ReducedModes) -> Result<(), SolveError> {
        let scale = self.build(m);
        solve_scaled(&self.ka, &self.mr, &mut self.ws_ra, &mut out.vals[0], Some(&mut out.vecs[0][..]))?;
        // translational-tilting: 24x24 real = 12x12 Hermitian
        hermitian_tt(&scale, &self.re, &self.im, &mut self.herm, &mut self.tt_vals, Some((&mut self.vr[..], &mut self.vi[..])))?;
        let (h, q) = (12, &mut out.vecs[1]);
        for j in 0..h {
            let (zr, zi) = (&self.vr[j * h..(j + 1) * h], &self.vi[j * h..(j + 1) * h]);
            // column 2j: [Re z; Im z]; column 2j+1, its quarter turn: [-Im z; Re z]
            for k in 0..h {
                q[2 * j * 24 + k] = zr[k];
                q[2 * j * 24 + k + h] = zi[k];
                q[(2 * j + 1) * 24 + k] = -zi[k];
                q[(2 * j + 1) * 24 + k + h] = zr[k];
            }
        }
        if p > 3 {
            solve_scaled(&self.kp, &m[Layout::body_dofs(FIRST_PLANET)], &mut self.ws_p, &mut out.vals[2], Some(&mut out.vecs[2][..]))?;
        }
        Ok(())
    }

    /// The three reduced problems, eigenvalues only: the RA, TT and planet matrices
    /// reduced to tridiagonal form ([`HermEigen::reduce`]), then RA and planet (one
    /// tridiagonal of two uncoupled blocks) and TT in one interleaved root-free QL/QR
    /// run ([`sterf_pair`]), so that their dependency chains overlap.
    fn solve_values(&mut self, m: &[f64], p: usize, out: &mut ReducedModes) -> Result<(), SolveError> {
        let nonfinite = || SolveError::NonFinite { what: "a reduced stiffness matrix".into() };
        let unconverged = || SolveError::Eigen("the structured QL/QR iteration did not converge".into());
        self.build(m);
        scale_by_masses(&mut self.ka, &self.mr);
        scale_by_masses(&mut self.kp, &m[Layout::body_dofs(FIRST_PLANET)]);
        let planet = (p > 3).then_some((&mut self.herm_p, &self.kp[..]));
        let [s_tt, s_ra, s_p] = reduce_together((&mut self.herm, &self.re, &self.im), (&mut self.herm_ra, &self.ka), planet).ok_or_else(nonfinite)?;
        let len = if p > 3 { 18 } else { 12 };
        let (d, e) = self.herm_ra.tridiagonal();
        self.td[..12].copy_from_slice(d);
        self.te[..12].copy_from_slice(e);
        self.te[11] = 0.0;
        if p > 3 {
            let (d, e) = self.herm_p.tridiagonal();
            self.td[12..].copy_from_slice(d);
            self.te[12..].copy_from_slice(e);
        }
        let (dt, et) = self.herm.tridiagonal();
        let [r1, r2] = sterf_pair((len, &mut self.td[..len], &mut self.te[..len]), (12, dt, et));
        r1.map_err(|_| unconverged())?;
        r2.map_err(|_| unconverged())?;
        let [ra, _, pl] = &mut out.vals;
        let parts: [(&[f64], f64, &mut [f64]); 3] = [(&self.td[..12], s_ra, &mut ra[..]), (dt, s_tt, &mut self.tt_vals[..]), (&self.td[12..len], s_p, &mut pl[..len - 12])];
        for (d, sigma, v) in parts {
            for (x, &y) in v.iter_mut().zip(d) {
                *x = y / sigma;
            }
            v.sort_by(f64::total_cmp);
            check_stable(v)?;
        }
        Ok(())
    }
}

/// `k[i, j] / sqrt(m[i] m[j])` in place (r*r column-major, r = m.len()).
fn scale_by_masses(k: &mut [f64], m: &[f64]) {
    let r = m.len();
    let mut s = [0.0; 12];
    for (s, &mi) in s.iter_mut().zip(m) {
        *s = 1.0 / mi.sqrt();
    }
    for j in 0..r {
        for i in 0..r {
            k[j * r + i] *= s[i] * s[j];
        }
    }
}

/// An error for a non-finite eigenvalue, and NotStable for one clearly below zero
/// (relative to the largest |eigenvalue| of its problem), as the full solve's checks;
/// `vals` ascending.
fn check_stable(vals: &[f64]) -> Result<(), SolveError> {
    check_finite("the computed eigenvalues", vals)?;
    stability_tol(vals).map(|_| ())
}

/// TT eigenvalues (and vectors) of the Hermitian form `re + i im` of the scaled
/// reduced matrix ([`ReducedK::tt_hermitian`]; `s`: M^-1/2 of its columns).
fn hermitian_tt(s: &[f64; 24], re: &[f64], im: &[f64], herm: &mut HermEigen, vals: &mut [f64], vecs: Option<(&mut [f64], &mut [f64])>) -> Result<(), SolveError> {
    let h = 12;
    let vectors = vecs.is_some();
    let (vr, vi) = match vecs {
        Some((vr, vi)) => (vr, vi),
        None => (&mut [][..], &mut [][..]),
    };
    herm.solve(re, im, vals, vectors.then_some((&mut vr[..], &mut vi[..])))
        .map_err(|_| SolveError::Eigen("the Hermitian QL/QR iteration did not converge".into()))?;
    check_stable(vals)?;
    if vectors {
        for j in 0..h {
            let (cr, ci) = (&mut vr[j * h..(j + 1) * h], &mut vi[j * h..(j + 1) * h]);
            // fix the phase: the first entry within 1e-8 of the largest modulus is real, > 0
            let m2 = cr.iter().zip(ci.iter()).map(|(a, b)| a * a + b * b).fold(0.0f64, f64::max);
            let k = cr.iter().zip(ci.iter()).position(|(a, b)| a * a + b * b >= m2 * (1.0 - 2e-8)).unwrap_or(0);
            let rho = (cr[k] * cr[k] + ci[k] * ci[k]).sqrt();
            let (c, sn) = (cr[k] / rho, -ci[k] / rho);
            for (a, b) in cr.iter_mut().zip(ci.iter_mut()) {
                let (x, y) = (*a, *b);
                *a = x * c - y * sn;
                *b = x * sn + y * c;
            }
            // M-orthonormal reduced vectors: q = M^-1/2 u
            for i in 0..h {
                cr[i] *= s[i];
                ci[i] *= s[i + h];
            }
        }
    }
    Ok(())
}
