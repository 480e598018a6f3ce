//! Types and purities of complex (spinning) mode shapes: the batch engine's copy of
//! `spinning.complex_type_purities` (python/planetmodes/spinning.py), same definitions.
//!
//! The R-A and T-T subspaces are real, so a complex mode's energy in them is that of its
//! real part plus that of its imaginary part (central RA: beta, z; central TT: phi,
//! theta, x, y; planets: the W-orthogonal projections per planet DOF onto the pattern 1,
//! or onto cos, sin). The P energy is that of the best complex rank-one planet motion
//! left after projecting off span{1, cos, sin}: the largest squared singular value of the
//! weighted complex residual R (p x 6), the top eigenvalue of the 6 x 6 Hermitian
//! R^H R, computed as the top eigenvalue of its real 12 x 12 embedding
//! `[[A, -B], [B, A]]` (every eigenvalue of A + iB twice). Fractions of the total
//! kinetic energy, clipped to [0, 1]; the best type is the first largest (numpy's argmax).

use nalgebra::{DMatrix, SMatrix, SymmetricEigen};

use crate::model::{Layout, BETA, CENTRAL, DOFS, FIRST_PLANET, PHI, THETA, X, Y, Z};

const RA_CENTRAL: [usize; 2] = [BETA, Z];
const TT_CENTRAL: [usize; 4] = [PHI, THETA, X, Y];
/// Relative cut of the pseudo-inverse of the pattern Gram matrices (numpy.linalg.pinv's
/// rcond in `classify._cached_projectors`).
const PINV_RCOND: f64 = 1e-12;

/// The planet projectors of one gear (planet angles and masses): per planet DOF d the
/// W-orthogonal projectors `P_d = B pinv(B^T W_d B) B^T` (p x p, row-major) of the
/// patterns RA = [1], TT = [cos sin] and ALL = [1 cos sin].
pub struct ComplexPurity {
    p: usize,
    /// planet i, DOF d at [6 i + d]: the (masked) masses
    w: Vec<f64>,
    ra: Vec<Vec<f64>>,
    tt: Vec<Vec<f64>>,
    all: Vec<Vec<f64>>,
    /// the inputs it was built from (rebuilt when they change)
    alpha: Vec<f64>,
}

fn projector(alpha: &[f64], w: &[f64], d: usize, ks: &[usize]) -> Vec<f64> {
    let p = alpha.len();
    let pat = |k: usize, i: usize| match k {
        0 => 1.0,
        1 => alpha[i].cos(),
        _ => alpha[i].sin(),
    };
    let b = DMatrix::from_fn(p, ks.len(), |i, c| pat(ks[c], i));
    let wd = DMatrix::from_fn(p, p, |i, j| if i == j { w[DOFS * i + d] } else { 0.0 });
    let gram = b.transpose() * &wd * &b;
    let e = SymmetricEigen::new(gram);
    let top = e.eigenvalues.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let inv = e.eigenvalues.map(|v| if v.abs() > PINV_RCOND * top { 1.0 / v } else { 0.0 });
    let pinv = &e.eigenvectors * DMatrix::from_diagonal(&inv) * e.eigenvectors.transpose();
    let proj = &b * pinv * b.transpose();
    (0..p * p).map(|k| proj[(k / p, k % p)]).collect()
}

impl ComplexPurity {
    /// `alpha`: planet angles (rad); `m`: the n masses of the gear, zero at held DOFs.
    pub fn new(alpha: &[f64], m: &[f64]) -> Self {
        let p = alpha.len();
        let w = m[Layout::dof(FIRST_PLANET, PHI)..Layout::dof(FIRST_PLANET + p, PHI)].to_vec();
        let make = |ks: &[usize]| (0..DOFS).map(|d| projector(alpha, &w, d, ks)).collect();
        ComplexPurity { p, ra: make(&[0]), tt: make(&[1, 2]), all: make(&[0, 1, 2]), w, alpha: alpha.to_vec() }
    }

    /// Whether this basis is the one of planet angles `alpha` and masses `m`.
    pub fn fits(&self, alpha: &[f64], m: &[f64]) -> bool {
        self.alpha[..] == alpha[..] && self.w[..] == m[Layout::dof(FIRST_PLANET, PHI)..]
    }

    /// The projection of planet column `v` (DOF `d`, p entries) by `proj` into `out`:
    /// `out_q = sum_i v_i w_i P[i, q]`.
    fn project(&self, proj: &[f64], v: &[f64], d: usize, out: &mut [f64]) {
        let p = self.p;
        out.fill(0.0);
        for i in 0..p {
            let wv = v[i] * self.w[DOFS * i + d];
            for q in 0..p {
                out[q] += wv * proj[i * p + q];
            }
        }
    }

    fn energy(&self, v: &[f64], d: usize) -> f64 {
        (0..self.p).map(|i| v[i] * v[i] * self.w[DOFS * i + d]).sum()
    }

    /// Purity of complex mode `re + i im` (n entries each) for RA, TT, P, in [0, 1];
    /// `m`: the n masses, zero at held DOFs.
    pub fn purities(&self, re: &[f64], im: &[f64], m: &[f64]) -> [f64; 3] {
        let p = self.p;
        let total: f64 = re.iter().zip(im).zip(m).map(|((a, b), w)| (a * a + b * b) * w).sum();
        let total = if total > 0.0 { total } else { 1.0 };
        let central = |dofs: &[usize]| -> f64 {
            CENTRAL.iter().flat_map(|&h| dofs.iter().map(move |&d| Layout::dof(h, d))).map(|k| (re[k] * re[k] + im[k] * im[k]) * m[k]).sum()
        };
        let (mut e_ra, mut e_tt) = (central(&RA_CENTRAL), central(&TT_CENTRAL));
        // residual R (p x 6) of the planet motion off span{1, cos, sin}, weighted by sqrt(w)
        let (mut rr, mut ri) = (vec![0.0; p * DOFS], vec![0.0; p * DOFS]);
        let (mut v, mut proj) = (vec![0.0; p], vec![0.0; p]);
        for d in 0..DOFS {
            for (part, res) in [(re, &mut rr), (im, &mut ri)] {
                for (i, vi) in v.iter_mut().enumerate() {
                    *vi = part[Layout::dof(Layout::planet_body(i), d)];
                }
                self.project(&self.ra[d], &v, d, &mut proj);
                e_ra += self.energy(&proj, d);
                self.project(&self.tt[d], &v, d, &mut proj);
                e_tt += self.energy(&proj, d);
                self.project(&self.all[d], &v, d, &mut proj);
                for i in 0..p {
                    res[i * DOFS + d] = (v[i] - proj[i]) * self.w[DOFS * i + d].sqrt();
                }
            }
        }
        // R^H R = A + i B (6 x 6): A = Rr^T Rr + Ri^T Ri, B = Rr^T Ri - Ri^T Rr
        let mut h = SMatrix::<f64, 12, 12>::zeros();
        for a in 0..DOFS {
            for b in 0..DOFS {
                let (mut sa, mut sb) = (0.0, 0.0);
                for i in 0..p {
                    let (xa, ya, xb, yb) = (rr[i * DOFS + a], ri[i * DOFS + a], rr[i * DOFS + b], ri[i * DOFS + b]);
                    sa += xa * xb + ya * yb;
                    sb += xa * yb - ya * xb;
                }
                h[(a, b)] = sa;
                h[(a + DOFS, b + DOFS)] = sa;
                h[(a + DOFS, b)] = sb;
                h[(a, b + DOFS)] = -sb;
            }
        }
        let e_p = if p > 0 { h.symmetric_eigenvalues().max() } else { 0.0 };
        [e_ra / total, e_tt / total, e_p / total].map(|f| f.clamp(0.0, 1.0))
    }

    /// (best type code 0 RA, 1 TT, 2 P; its purity): the first largest purity
    /// ([`crate::modal::purity::argmax`], the rule of the zero-speed classification).
    pub fn best(&self, re: &[f64], im: &[f64], m: &[f64]) -> (u8, f64) {
        let pur = self.purities(re, im, m);
        let k = crate::modal::purity::argmax(&pur);
        (k as u8, pur[k])
    }
}
