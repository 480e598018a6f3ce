//! Modes at speed: the gyroscopic eigenproblem `(lambda^2 M + lambda G + K - C) q = 0`
//! (G, C of [`crate::model::speed`]) on the free DOFs ([`Held`] removed).
//!
//! With `u = M^1/2 q` on the free DOFs, `Kh = M^-1/2 (K - C) M^-1/2` (symmetric) and
//! `Gh = M^-1/2 G M^-1/2` (skew), the state matrix of `x = (u, u')` is
//! `A = [[0, I], [-Kh, -Gh]]`.
//!
//! **Rigid directions, from structure.** The rigid motions that stay rigid at speed are
//! `null K ∩ null C`: their number r is the structural count of the factored solver
//! ([`FactoredSolver::structural_zeros_pinned`]: the rank-revealing QR of the springs'
//! geometry with a unit row for every DOF C acts on), never a threshold on eigenvalues.
//! With the carrier at rest C = 0, and `Kh = F^T F` is solved by the factored path itself
//! (Jacobi SVD of the spring factor: every eigenvalue to high relative accuracy, the r
//! structural zeros exact, V from its singular vectors); with the carrier turning,
//! Kh = V diag(l) V^T by faer's self-adjoint solve. Either way the r eigenvalues of least
//! magnitude are the rigid directions and every other one keeps its value, however small.
//!
//! **Hermitian path** (Kh positive semi-definite: no non-rigid eigenvalue below
//! `-ROUNDOFF_FACTOR n eps max|l|`, the round-off of the dense solve). In the eigenbasis
//! w = V^T u, with R = diag(sqrt l) on the other directions P,
//! `y = (R w_P, w')` obeys `y' = S y` with the real skew-symmetric
//! `S = [[0, R E_P^T], [-E_P R, -V^T Gh V]]` of size 2 n_free - r, which has the
//! characteristic polynomial `det(lambda^2 + lambda Gh + Kh)` of A (up to the factor
//! lambda^r of the r rigid directions). `i S` is Hermitian: its real eigenvalues
//! (the complex Hermitian QL/QR of `linalg::hermitian`) are the frequencies, with the
//! accuracy of a symmetric solve, and come in +- pairs. The n_free frequencies are the
//! n_free largest of {the r exact zeros} and {eig(i S)} (the rigid velocities that G
//! couples, a free spinning tilt, give a real nutation frequency; those it does not give
//! zeros of i S). Only a frequency within the round-off `ROUNDOFF_FACTOR (2 n_free - r)
//! eps` of the largest is reported as exactly 0. Growth rates are exactly 0: this
//! spectrum is purely imaginary.
//! The shape of frequency omega is from the eigenvector z of i S for +omega: y = conj(z)
//! solves `S y = i omega y`, its velocity part is `i omega w`; rigid modes are the null
//! vectors of Kh.
//!
//! **General path** (Kh clearly indefinite: past a divergence speed). In the same
//! eigenbasis, the r rigid directions are exact zeros (their
//! positions do not enter the equations); the state of the other positions (scaled by
//! sqrt|l_i|, which balances the matrix) and all velocities has the real state matrix
//! `[[0, R E_Q^T], [-E_Q sign(l_Q) R, -V^T Gh V]]` (2 n_free - r; the spectrum of A
//! without the r zeros; for l > 0 the S of the Hermitian path), solved by faer's general
//! eigen-decomposition (real Schur form). The
//! spectrum is symmetric under conjugation and negation; the n_free modes are those of
//! largest imaginary part (ties, the real pairs of divergence: the growing one).
//! Frequency = Im lambda, growth rate = Re lambda (1/s); a growth rate within
//! `GROWTH_TOL max|lambda|` of 0 is reported as 0 (the round-off of a non-symmetric solve,
//! which decides stability), a frequency only within the round-off
//! `ROUNDOFF_FACTOR (2 n_free - r) eps max|lambda|`.
//!
//! Shapes (both paths): complex, on the full DOF list (zeros at held DOFs),
//! mass-normalized `q^H M q = 1`, the entry of most kinetic energy real and positive.
//! Modes are sorted by frequency, ascending (ties: growth rate ascending).

use crate::error::SolveError;
use crate::linalg::eigen::check_finite;
use crate::linalg::hermitian::HermEigen;
use crate::model::speed::{body_terms, write_centripetal_stiffness, write_gyroscopic};
use crate::modal::spinning_basis::{SpeedBasis, ROUNDOFF_FACTOR};
use crate::model::{mass_diagonal, Held, Layout};
use faer::linalg::matmul::matmul;
use faer::{c64 as C64, Accum, Mat, Par, Side};

/// Relative size below which a frequency or growth rate of the general path is 0.
pub const GROWTH_TOL: f64 = 1e-9;


/// Which formulation solved a spinning problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpinPath {
    /// K - C positive semi-definite on the free DOFs: the Hermitian 2n problem
    Hermitian,
    /// K - C indefinite: the general real eigenproblem of the state matrix
    General,
}

/// The modes of a gear at speed (see the module docs).
#[derive(Clone, Debug)]
pub struct SpinningModes {
    /// Number of DOFs n of the gear (rows of the shapes).
    pub n: usize,
    /// Frequencies (Im lambda), rad/s, ascending, >= 0, n_free entries.
    pub frequencies: Vec<f64>,
    /// Growth rates (Re lambda), 1/s, n_free entries (0 on the Hermitian path).
    pub growth: Vec<f64>,
    /// Real and imaginary parts of the shapes, n x n_free column-major each (empty
    /// without vectors).
    pub shapes_re: Vec<f64>,
    pub shapes_im: Vec<f64>,
    pub path: SpinPath,
}

/// The dense G and C (n*n column-major each) of a gear at speed.
fn speed_parts(layout: &Layout, x: &[f64], body_speeds: &[f64], carrier_speed: f64) -> (Vec<f64>, Vec<f64>) {
    let n = layout.n_dof();
    let t = body_terms(layout, x, body_speeds, carrier_speed);
    let (mut g, mut c) = (vec![0.0; n * n], vec![0.0; n * n]);
    write_gyroscopic(&t, &mut g);
    write_centripetal_stiffness(&t, &mut c);
    (g, c)
}

/// The modes of the gear `x` of `layout` with the DOFs `held` held, each body spinning
/// at `body_speeds` (rad/s about E3, body order) and the coordinates in the frame of
/// the carrier turning at `carrier_speed` (rad/s).
pub fn solve_spinning(layout: &Layout, x: &[f64], held: &Held, body_speeds: &[f64], carrier_speed: f64, vectors: bool) -> Result<SpinningModes, SolveError> {
    if body_speeds.len() != layout.bodies() {
        return Err(SolveError::InvalidInput(format!("body_speeds: expected {} entries (one per body), got {}", layout.bodies(), body_speeds.len())));
    }
    check_finite("body_speeds", body_speeds)?;
    check_finite("carrier_speed", &[carrier_speed])?;
    let n = layout.n_dof();
    layout.check(x)?;
    let mut m = vec![0.0; n];
    mass_diagonal(layout, x, &mut m);
    let (g, c) = speed_parts(layout, x, body_speeds, carrier_speed);
    check_finite("G", &g)?;
    check_finite("C", &c)?;
    let free = held.free();
    let nf = free.len();
    let s: Vec<f64> = free.iter().map(|&d| 1.0 / m[d].sqrt()).collect();
    let gh = Mat::<f64>::from_fn(nf, nf, |i, j| g[free[j] * n + free[i]] * s[i] * s[j]);
    let ch = Mat::<f64>::from_fn(nf, nf, |i, j| c[free[j] * n + free[i]] * s[i] * s[j]);
    // the DOFs C acts on (a whole body block: translations and tilts of a turning frame)
    let pinned: Vec<usize> = free.iter().copied().filter(|&d| (0..n).any(|e| c[d * n + e] != 0.0)).collect();
    let basis = SpeedBasis::new(layout, x, held, &s, &gh, &ch, &pinned)?;
    let (mut out, w) = match &basis.factor {
        Some(r) => hermitian(r, &basis.gw, vectors)?,
        None => general(&basis.kw, &basis.gw, vectors)?,
    };
    if vectors {
        // u = W w
        let wc = Mat::<C64>::from_fn(nf, nf, |i, j| C64::new(basis.w[(i, j)], 0.0));
        let u = wc * w;
        out.shapes_re = (0..nf).flat_map(|j| (0..nf).map(move |i| (j, i))).map(|(j, i)| u[(i, j)].re).collect();
        out.shapes_im = (0..nf).flat_map(|j| (0..nf).map(move |i| (j, i))).map(|(j, i)| u[(i, j)].im).collect();
    }
    out.n = n;
    // shapes: u on the free DOFs -> q = M^-1/2 u on the full list, phase of the largest entry
    if vectors {
        let (ur, ui) = (std::mem::take(&mut out.shapes_re), std::mem::take(&mut out.shapes_im));
        let (mut qr, mut qi) = (vec![0.0; n * nf], vec![0.0; n * nf]);
        let mut q = vec![C64::new(0.0, 0.0); n];
        for j in 0..nf {
            for (i, &d) in free.iter().enumerate() {
                q[d] = C64::new(ur[j * nf + i], ui[j * nf + i]) * s[i];
            }
            normalize_shape(&mut q, &m, j)?;
            for (d, v) in q.iter().enumerate() {
                qr[j * n + d] = v.re;
                qi[j * n + d] = v.im;
            }
        }
        out.shapes_re = qr;
        out.shapes_im = qi;
    }
    check_finite("spinning frequencies", &out.frequencies)?;
    check_finite("spinning growth rates", &out.growth)?;
    Ok(out)
}

/// Scales the full shape `q` of mode `j` to `q^H M q = 1` with its entry of most kinetic
/// energy (`m |q|^2`, `m` the mass diagonal) real and positive: the shapes of the full
/// and the structured spinning solves.
pub(crate) fn normalize_shape(q: &mut [C64], m: &[f64], j: usize) -> Result<(), SolveError> {
    let e = |d: usize| m[d] * q[d].norm_sqr();
    let norm = (0..q.len()).map(e).sum::<f64>().sqrt();
    let big = (0..q.len()).max_by(|&a, &b| e(a).total_cmp(&e(b))).unwrap_or(0);
    if norm == 0.0 || !norm.is_finite() {
        return Err(SolveError::NonFinite { what: format!("shape of spinning mode {}", j + 1) });
    }
    let phase = q[big].conj() / (q[big].norm() * norm);
    for v in q.iter_mut() {
        *v *= phase;
    }
    Ok(())
}

/// The Hermitian path: `Kw = R^T R` with `r` the kept x nf factor (the last nf - kept
/// columns rigid, zero), `gw` the gyroscopic matrix in the basis. Returns the modes and
/// their shapes in the basis (nf x nf, complex, columns).
pub(crate) fn hermitian(r: &Mat<f64>, gw: &Mat<f64>, vectors: bool) -> Result<(SpinningModes, Mat<C64>), SolveError> {
    let (np, nf) = (r.nrows(), r.ncols());
    let n2 = np + nf;
    // i S with S = [[0, R], [-R^T, -Gw]] (real skew): the imaginary part, column-major
    let mut im = vec![0.0; n2 * n2];
    for j in 0..nf {
        for kk in 0..np {
            im[(np + j) * n2 + kk] = r[(kk, j)];
            im[kk * n2 + np + j] = -r[(kk, j)];
        }
        for i in 0..nf {
            im[(np + j) * n2 + np + i] = -gw[(i, j)];
        }
    }
    let re = vec![0.0; n2 * n2];
    let mut vals = vec![0.0; n2];
    let (mut zr, mut zi) = (vec![0.0; if vectors { n2 * n2 } else { 0 }], vec![0.0; if vectors { n2 * n2 } else { 0 }]);
    let mut he = HermEigen::new(n2);
    he.solve(&re, &im, &mut vals, vectors.then_some((zr.as_mut_slice(), zi.as_mut_slice())))
        .map_err(|_| SolveError::Eigen("the Hermitian spinning eigenproblem did not converge".into()))?;
    let wmax = vals.iter().fold(0.0f64, |a, &w| a.max(w.abs()));
    // round-off of the Hermitian solve: |w| within it of 0 is 0 (only the zero eigenvalues
    // of i S from rigid velocities that G does not couple come out there)
    let zero = ROUNDOFF_FACTOR * n2 as f64 * f64::EPSILON * wmax;
    // candidates: (value, rigid?, index); the top nf, exact rigid zeros preferred among zeros
    let mut cand: Vec<(f64, bool, usize)> = (np..nf).map(|i| (0.0, true, i)).collect();
    cand.extend(vals.iter().enumerate().map(|(j, &w)| (if w.abs() <= zero { 0.0 } else { w }, false, j)));
    cand.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let top = &cand[cand.len() - nf..];
    let frequencies: Vec<f64> = top.iter().map(|c| c.0).collect();
    let mut w = Mat::<C64>::zeros(if vectors { nf } else { 0 }, if vectors { nf } else { 0 });
    if vectors {
        for (col, &(_, is_rigid, idx)) in top.iter().enumerate() {
            if is_rigid {
                w[(idx, col)] = C64::new(1.0, 0.0);
                continue;
            }
            let (cr, ci) = (&zr[idx * n2..(idx + 1) * n2], &zi[idx * n2..(idx + 1) * n2]);
            // velocity part of y = conj(z) is i omega w (the factor goes with the normalization)
            let mut any = false;
            for i in 0..nf {
                w[(i, col)] = C64::new(cr[np + i], -ci[np + i]);
                any |= cr[np + i] != 0.0 || ci[np + i] != 0.0;
            }
            if !any {
                // no velocity part (a zero frequency): w from R w = y_P, least squares
                let yr = Mat::<f64>::from_fn(np, 1, |kk, _| cr[kk]);
                let yi = Mat::<f64>::from_fn(np, 1, |kk, _| -ci[kk]);
                let (xr, xi) = (least_squares(r, &yr)?, least_squares(r, &yi)?);
                for i in 0..nf {
                    w[(i, col)] = C64::new(xr[(i, 0)], xi[(i, 0)]);
                }
            }
        }
    }
    Ok((SpinningModes { n: 0, growth: vec![0.0; nf], frequencies, shapes_re: Vec::new(), shapes_im: Vec::new(), path: SpinPath::Hermitian }, w))
}

/// The minimum-norm solution of `r x = y` (`r` of full row rank): `x = r^T (r r^T)^-1 y`.
fn least_squares(r: &Mat<f64>, y: &Mat<f64>) -> Result<Mat<f64>, SolveError> {
    let rrt = r * r.transpose();
    let llt = rrt.llt(Side::Lower).map_err(|e| SolveError::Eigen(format!("shape of a zero-frequency spinning mode: {e:?}")))?;
    use faer::linalg::solvers::Solve;
    let z: Mat<f64> = llt.solve(y);
    Ok(r.transpose() * z)
}

/// The general path: `kw` (kept x kept) the stiffness at speed on the kept columns of
/// the basis, `gw` the gyroscopic matrix (nf x nf; the last nf - kept columns rigid,
/// exact zeros). The state `(D x_K, x')`, `D = diag(sqrt|kw_ii|)` (balanced: every entry
/// of the order of a frequency), has the real state matrix
/// `[[0, D E_K^T], [-E_K kw D^-1, -gw]]`.
pub(crate) fn general(kw: &Mat<f64>, gw: &Mat<f64>, vectors: bool) -> Result<(SpinningModes, Mat<C64>), SolveError> {
    let (nq, nf) = (kw.nrows(), gw.nrows());
    let n2 = nq + nf;
    let d: Vec<f64> = (0..nq).map(|i| if kw[(i, i)] != 0.0 { kw[(i, i)].abs().sqrt() } else { 1.0 }).collect();
    let mut a = Mat::<f64>::zeros(n2, n2);
    for kk in 0..nq {
        a[(kk, nq + kk)] = d[kk];
        for i in 0..nq {
            a[(nq + i, kk)] = -kw[(i, kk)] / d[kk];
        }
    }
    for j in 0..nf {
        for i in 0..nf {
            a[(nq + i, nq + j)] = -gw[(i, j)];
        }
    }
    let evd = a.eigen().map_err(|e| SolveError::Eigen(format!("spinning state matrix: {e:?}")))?;
    let s = evd.S();
    let lmax = (0..n2).fold(0.0f64, |m, k| m.max(s[k].re.hypot(s[k].im)));
    // growth rates within GROWTH_TOL of the largest |lambda| are round-off of the
    // non-symmetric solve (stable); frequencies only at round-off
    let (zero_re, zero_im) = (GROWTH_TOL * lmax, ROUNDOFF_FACTOR * n2 as f64 * f64::EPSILON * lmax);
    let clean = |v: f64, zero: f64| if v.abs() <= zero { 0.0 } else { v };
    // (Im, Re, rigid?, index): the nf of largest Im (then Re; exact rigid zeros preferred)
    let mut cand: Vec<(f64, f64, bool, usize)> = (nq..nf).map(|i| (0.0, 0.0, true, i)).collect();
    cand.extend((0..n2).map(|k| (clean(s[k].im, zero_im), clean(s[k].re, zero_re), false, k)));
    cand.sort_by(|x, y| y.0.total_cmp(&x.0).then(y.1.total_cmp(&x.1)).then(y.2.cmp(&x.2)));
    cand.truncate(nf);
    cand.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
    let frequencies: Vec<f64> = cand.iter().map(|c| c.0.max(0.0)).collect();
    let growth: Vec<f64> = cand.iter().map(|c| c.1).collect();
    let mut w = Mat::<C64>::zeros(if vectors { nf } else { 0 }, if vectors { nf } else { 0 });
    if vectors {
        let u = evd.U();
        let anorm = a.norm_l2();
        // the eigenvector; where the real Schur back-substitution broke down (not finite:
        // a defective eigenvalue, the free motions seen from a turning frame) or lost
        // accuracy (residual above round-off: seen for one vector of a semisimple double
        // eigenvalue), the null space of A - lambda I from its SVD, one basis for every
        // candidate within sqrt(eps) of lambda (a multiple eigenvalue's vectors together)
        let mut z: Vec<Option<Vec<C64>>> = cand
            .iter()
            .map(|&(_, _, is_rigid, k)| {
                let zk: Vec<C64> = (0..n2).map(|i| u[(i, k)]).collect();
                (!is_rigid && zk.iter().all(|v| v.re.is_finite() && v.im.is_finite())).then_some(zk)
            })
            .collect();
        let lambdas: Vec<C64> = cand.iter().map(|c| s[c.3]).collect();
        let tol = RESIDUAL_FACTOR * n2 as f64 * f64::EPSILON * anorm;
        let res = residuals(&a, &lambdas, &z.iter().map(|v| v.as_deref()).collect::<Vec<_>>());
        for (zk, r) in z.iter_mut().zip(res) {
            if r > tol {
                *zk = None;
            }
        }
        for col in 0..cand.len() {
            let (_, _, is_rigid, k) = cand[col];
            if is_rigid || z[col].is_some() {
                continue;
            }
            let l = s[k];
            let group: Vec<usize> = (0..cand.len()).filter(|&c| !cand[c].2 && (s[cand[c].3] - l).norm() <= f64::EPSILON.sqrt() * lmax).collect();
            let basis = match inverse_iteration(&a, l, anorm, group.len(), tol) {
                Some(b) => b,
                None => null_space(&a, l, group.len())?,
            };
            for (v, &c) in basis.into_iter().zip(&group) {
                z[c] = Some(v);
            }
        }
        for (col, &(_, _, is_rigid, k)) in cand.iter().enumerate() {
            if is_rigid {
                w[(k, col)] = C64::new(1.0, 0.0);
                continue;
            }
            let l = s[k];
            let z = z[col].as_ref().expect("every non-rigid candidate has its vector");
            if l.re != 0.0 || l.im != 0.0 {
                // w = w' / lambda
                for i in 0..nf {
                    w[(i, col)] = z[nq + i] / l;
                }
            } else {
                for kk in 0..nq {
                    w[(kk, col)] = z[kk] / d[kk];
                }
            }
        }
    }
    Ok((SpinningModes { n: 0, frequencies, growth, shapes_re: Vec::new(), shapes_im: Vec::new(), path: SpinPath::General }, w))
}

/// An eigenvector of the general path is kept when `||A z - lambda z|| <= RESIDUAL_FACTOR
/// n eps ||A||_F ||z||` (a backward stable eigenvector's residual is a modest multiple of
/// n eps ||A||).
const RESIDUAL_FACTOR: f64 = 64.0;

/// `||a z - l z|| / ||z||` of every given vector `z[c]` with its eigenvalue `l[c]`
/// (0 for a missing one): `a Z` as two real products (the real and imaginary parts of
/// the vectors side by side), each a matrix product, not one matrix-vector product per vector.
fn residuals(a: &Mat<f64>, l: &[C64], z: &[Option<&[C64]>]) -> Vec<f64> {
    let n = a.nrows();
    let cols: Vec<usize> = (0..z.len()).filter(|&c| z[c].is_some()).collect();
    let k = cols.len();
    // [Re Z, Im Z] (n x 2k)
    let parts = Mat::<f64>::from_fn(n, 2 * k, |i, j| {
        let v = z[cols[j % k]].expect("kept above")[i];
        if j < k { v.re } else { v.im }
    });
    let mut az = Mat::<f64>::zeros(n, 2 * k);
    matmul(az.as_mut(), Accum::Replace, a.as_ref(), parts.as_ref(), 1.0, Par::Seq);
    let mut out = vec![0.0; z.len()];
    for (j, &c) in cols.iter().enumerate() {
        let zc = z[c].expect("kept above");
        let r = (0..n).map(|i| (C64::new(az[(i, j)], az[(i, k + j)]) - l[c] * zc[i]).norm_sqr()).sum::<f64>().sqrt();
        out[c] = r / zc.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
    }
    out
}

/// An orthonormal basis of the `r`-dimensional eigenspace of the (multiple) eigenvalue
/// `l` of `a`: inverse iteration with the shift `l + INVERSE_SHIFT n eps ||A||_F` (one LU
/// of the shifted matrix, at most two steps, each followed by Gram-Schmidt twice) from `r`
/// fixed pseudo-random start vectors (the group's Schur vectors are nearly dependent where
/// they failed, so they cannot span the eigenspace), kept only when every vector's
/// residual is within `tol`; None otherwise (a defective eigenvalue has fewer than `r`
/// eigenvectors: the caller takes the SVD's null space, [`null_space`]). About a tenth of
/// the cost of that SVD.
fn inverse_iteration(a: &Mat<f64>, l: C64, anorm: f64, r: usize, tol: f64) -> Option<Vec<Vec<C64>>> {
    let n = a.nrows();
    if r == 0 || r > n {
        return None;
    }
    let mu = l + C64::new(INVERSE_SHIFT * n as f64 * f64::EPSILON * anorm.max(f64::MIN_POSITIVE), 0.0);
    let shifted = Mat::<C64>::from_fn(n, n, |i, j| C64::new(a[(i, j)], 0.0) - if i == j { mu } else { C64::new(0.0, 0.0) });
    let lu = shifted.partial_piv_lu();
    // splitmix64: entries uniform in [-1, 1), the same for every call
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut v = state;
        v = (v ^ (v >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        v = (v ^ (v >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((v ^ (v >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    let mut x = Mat::<C64>::from_fn(n, r, |_, _| C64::new(next(), next()));
    let lambdas = vec![l; r];
    for _ in 0..2 {
        use faer::linalg::solvers::Solve;
        x = lu.solve(&x);
        let mut cols: Vec<Vec<C64>> = (0..r).map(|j| (0..n).map(|i| x[(i, j)]).collect()).collect();
        if !orthonormalize(&mut cols) {
            return None;
        }
        let z: Vec<Option<&[C64]>> = cols.iter().map(|c| Some(c.as_slice())).collect();
        if residuals(a, &lambdas, &z).iter().all(|&e| e <= tol) {
            return Some(cols);
        }
        x = Mat::<C64>::from_fn(n, r, |i, j| cols[j][i]);
    }
    None
}

/// The shift of [`inverse_iteration`] from the eigenvalue, in units of `n eps ||A||_F`:
/// far enough that the LU stays finite, close enough that one step removes the error of
/// a Schur vector (the amplification of the eigenspace is the gap over the shift).
const INVERSE_SHIFT: f64 = 16.0;

/// Modified Gram-Schmidt, twice, on the complex vectors `cols` in place; false when a
/// vector is not finite or (numerically) dependent on the ones before it.
fn orthonormalize(cols: &mut [Vec<C64>]) -> bool {
    for j in 0..cols.len() {
        let (done, rest) = cols.split_at_mut(j);
        let c = &mut rest[0];
        let before = c.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
        if !before.is_finite() || before == 0.0 {
            return false;
        }
        for _ in 0..2 {
            for d in done.iter() {
                // h = d^H c
                let h = d.iter().zip(c.iter()).fold(C64::new(0.0, 0.0), |acc, (x, y)| acc + x.conj() * *y);
                for (y, x) in c.iter_mut().zip(d) {
                    *y -= h * *x;
                }
            }
        }
        let norm = c.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
        if norm.is_nan() || norm <= 1e-8 * before {
            return false;
        }
        c.iter_mut().for_each(|v| *v /= norm);
    }
    true
}

/// The right singular vectors of the `r` smallest singular values of `a - l I`, smallest
/// first: an orthonormal basis of its (numerical) null space of dimension `r`.
fn null_space(a: &Mat<f64>, l: C64, r: usize) -> Result<Vec<Vec<C64>>, SolveError> {
    let n = a.nrows();
    let shifted = Mat::<C64>::from_fn(n, n, |i, j| C64::new(a[(i, j)], 0.0) - if i == j { l } else { C64::new(0.0, 0.0) });
    let svd = shifted.svd().map_err(|e| SolveError::Eigen(format!("spinning state matrix: {e:?}")))?;
    let v = svd.V();
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&x, &y| svd.S()[x].re.total_cmp(&svd.S()[y].re).then(x.cmp(&y)));
    Ok(idx[..r.min(n)].iter().map(|&c| (0..n).map(|i| v[(i, c)]).collect()).collect())
}

#[cfg(test)]
#[path = "spinning_tests.rs"]
mod tests;
