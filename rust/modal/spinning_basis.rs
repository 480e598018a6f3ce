//! The basis a spinning solve works in, built from the accurate static solve.
//!
//! `W = [V_P | V_N]`: the eigenvectors of `Kh0 = M^-1/2 K M^-1/2` on the free DOFs from
//! the factored solve ([`FactoredSolver`]: eigenvalues `Lambda_P` to high relative
//! accuracy, the `r0` structural zeros exact, `V_N` an orthonormal basis of the null
//! space of the springs). In it the speed terms are rotated, never the stiffness:
//! `Kw = W^T (Kh0 - Ch) W = diag(Lambda) - W^T Ch W`, `Gw = W^T Gh W`, so a stiffness
//! many orders below the largest keeps its digits, and the frame terms on the free
//! motions (`-W_N^T Ch W_N`, of order m Omega_c^2) are not lost beside it.
//!
//! `V_N` is rotated to the eigenvectors of `Ch_NN = V_N^T Ch V_N` (a small, well-scaled
//! matrix): its `r` of least magnitude span `null K ∩ null C`, the rigid motions at
//! speed, `r` counted from structure ([`FactoredSolver::structural_zeros_pinned`]); the
//! other `r0 - r` (columns C) are free motions the frame terms act on. Column order of
//! the final basis: P, C, then the r rigid ones; `kept = nf - r`.
//!
//! **Definiteness, without a threshold on the large scale.** `Kw` restricted to the kept
//! columns is positive semi-definite iff `Kp = Kw_PP` is positive definite (its Cholesky
//! factor `Kp = Lp Lp^T` exists: `Kp` is `Lambda_P` less small terms, graded, so
//! Cholesky is accurate) and the Schur complement
//! `Sn = Kw_CC - Kw_CP Kp^-1 Kw_PC` (of the scale of the frame terms, r0 - r square) has
//! no eigenvalue below minus its own round-off. Then `Kw = R^T R` with
//! `R = [[Lp^T, Lp^-1 Kw_PC, 0], [0, Sigma^1/2 Qs^T, 0]]` (`Sn = Qs Sigma Qs^T`), of
//! `nf - r` rows: the factor of the Hermitian path.

use crate::error::SolveError;
use crate::modal::factored::FactoredSolver;
use crate::model::{Held, Layout};
use faer::{Mat, Side};

/// The round-off of the spinning solves: a value within `ROUNDOFF_FACTOR * n * eps` of
/// the largest (of a matrix's eigenvalues, of the frequencies) is zero to working
/// precision.
pub const ROUNDOFF_FACTOR: f64 = 8.0;

/// The accurate static solve a spinning basis is built from: it does not depend on the
/// speeds, so a Campbell diagram, a run-up or a sweep over speed solves it once per gear
/// (the last gear of each thread is kept; the key is the exact bits of the parameters,
/// the layout, the held DOFs and the pinned set, so a hit is the same computation).
struct StaticSolve {
    layout: Layout,
    x: Vec<u64>,
    held: Held,
    pinned: Vec<usize>,
    /// ascending eigenvalues of `Kh0` on the free DOFs, the first `r0` structural zeros
    vals: Vec<f64>,
    /// their orthonormal eigenvectors, nf x nf
    v: Mat<f64>,
    r0: usize,
    /// the structural count of `null K ∩ null C`
    r: usize,
}

impl StaticSolve {
    fn new(layout: &Layout, x: &[f64], held: &Held, inv_sqrt_m: &[f64], pinned: &[usize]) -> Result<Self, SolveError> {
        let n = layout.n_dof();
        let free = held.free();
        let nf = free.len();
        let mut factored = FactoredSolver::with_held(layout, held);
        let (mut vals, mut bounds, mut q) = (vec![0.0; nf], vec![0.0; nf], vec![0.0; n * nf]);
        let r0 = factored.solve(x, &mut vals, Some(&mut q), &mut bounds)?;
        let r = if pinned.is_empty() { r0 } else { factored.structural_zeros_pinned(x, pinned)? };
        // u = M^1/2 q on the free DOFs: orthonormal eigenvectors of Kh0
        let v = Mat::<f64>::from_fn(nf, nf, |i, j| q[j * n + free[i]] / inv_sqrt_m[i]);
        Ok(StaticSolve { layout: layout.clone(), x: x.iter().map(|v| v.to_bits()).collect(), held: held.clone(), pinned: pinned.to_vec(), vals, v, r0, r })
    }

    fn is_for(&self, layout: &Layout, x: &[f64], held: &Held, pinned: &[usize]) -> bool {
        self.layout == *layout && self.held == *held && self.pinned == pinned && self.x.len() == x.len() && self.x.iter().zip(x).all(|(&a, b)| a == b.to_bits())
    }
}

thread_local! {
    static STATIC: std::cell::RefCell<Option<StaticSolve>> = const { std::cell::RefCell::new(None) };
}

/// The basis of a spinning solve and the problem in it (module docs).
pub(crate) struct SpeedBasis {
    /// orthonormal, nf x nf: columns P, C, rigid
    pub w: Mat<f64>,
    /// `Kw` on the kept columns, kept x kept (kept = nf - the rigid count)
    pub kw: Mat<f64>,
    /// `Gw`, nf x nf (skew)
    pub gw: Mat<f64>,
    /// the factor `R` (kept x nf) when `Kw` is positive semi-definite
    pub factor: Option<Mat<f64>>,
}

impl SpeedBasis {
    /// The basis of gear `x` with `held` held, `gh` and `ch` the mass-scaled gyroscopic
    /// and centripetal matrices on the free DOFs (`free` order, `inv_sqrt_m` = 1 / sqrt m
    /// there), `pinned` the free DOFs (full indices) `C` acts on. The static solve is
    /// that of the thread's last gear when the gear is the same ([`StaticSolve`]).
    pub(crate) fn new(layout: &Layout, x: &[f64], held: &Held, inv_sqrt_m: &[f64], gh: &Mat<f64>, ch: &Mat<f64>, pinned: &[usize]) -> Result<Self, SolveError> {
        STATIC.with(|cell| {
            let mut cache = cell.borrow_mut();
            if !cache.as_ref().is_some_and(|c| c.is_for(layout, x, held, pinned)) {
                *cache = Some(StaticSolve::new(layout, x, held, inv_sqrt_m, pinned)?);
            }
            let c = cache.as_ref().expect("filled above");
            Self::from_static(&c.vals, &c.v, c.r0, c.r, gh, ch)
        })
    }

    /// The basis from a static solve in mass-scaled coordinates: `vals` ascending (the
    /// first `r0` exact structural zeros, the others to high relative accuracy), `v`
    /// their orthonormal eigenvectors (columns, same order), `r <= r0` the structural
    /// count of `null K ∩ null C`, `gh` and `ch` the mass-scaled speed terms in the same
    /// coordinates. Used by [`SpeedBasis::new`] and by the structured solve at speed on
    /// each reduced problem.
    pub(crate) fn from_static(vals: &[f64], v: &Mat<f64>, r0: usize, r: usize, gh: &Mat<f64>, ch: &Mat<f64>) -> Result<Self, SolveError> {
        let nf = v.nrows();
        let r = r.min(r0);
        // rotate the null block to the eigenvectors of Ch_NN, least magnitude last
        let vn = v.subcols(0, r0);
        let cnn = vn.transpose() * ch * vn;
        let vn_rot = if r0 > 0 {
            let evd = cnn.self_adjoint_eigen(Side::Lower).map_err(|e| SolveError::Eigen(format!("frame terms on the free motions: {e:?}")))?;
            let mut idx: Vec<usize> = (0..r0).collect();
            idx.sort_by(|&a, &b| evd.S()[b].abs().total_cmp(&evd.S()[a].abs()).then(a.cmp(&b)));
            vn * Mat::<f64>::from_fn(r0, r0, |i, j| evd.U()[(i, idx[j])])
        } else {
            Mat::<f64>::zeros(nf, 0)
        };
        let np = nf - r0;
        let w = Mat::<f64>::from_fn(nf, nf, |i, j| if j < np { v[(i, r0 + j)] } else { vn_rot[(i, j - np)] });
        let kept = nf - r;
        let cw = w.transpose() * ch * &w;
        let gw = w.transpose() * gh * &w;
        let kw = Mat::<f64>::from_fn(kept, kept, |i, j| if i == j && i < np { vals[r0 + i] - cw[(i, j)] } else { -cw[(i, j)] });
        let factor = psd_factor(&kw, np, nf, &cw)?;
        Ok(SpeedBasis { w, kw, gw, factor })
    }
}

/// `R` with `R^T R = kw` (kept x nf, zero rigid columns) when `kw` is positive
/// semi-definite (module docs), `None` when it is indefinite.
fn psd_factor(kw: &Mat<f64>, np: usize, nf: usize, cw: &Mat<f64>) -> Result<Option<Mat<f64>>, SolveError> {
    let kept = kw.nrows();
    let nc = kept - np;
    let lp = if np > 0 {
        match kw.subrows(0, np).subcols(0, np).to_owned().llt(Side::Lower) {
            Ok(llt) => Some(llt.L().to_owned()),
            Err(_) => return Ok(None),
        }
    } else {
        None
    };
    let mut r = Mat::<f64>::zeros(kept, nf);
    let mut b = Mat::<f64>::zeros(np, nc); // Lp^-1 Kw_PC
    if let Some(lp) = &lp {
        for i in 0..np {
            for j in 0..=i {
                r[(j, i)] = lp[(i, j)];
            }
        }
        b = kw.subrows(0, np).subcols(np, nc).to_owned();
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(lp.as_ref(), b.as_mut(), faer::Par::Seq);
        for i in 0..np {
            for j in 0..nc {
                r[(i, np + j)] = b[(i, j)];
            }
        }
    }
    if nc > 0 {
        // Sn = Kw_CC - B^T B
        let sn = kw.subrows(np, nc).subcols(np, nc) - b.transpose() * &b;
        let evd = sn.self_adjoint_eigen(Side::Lower).map_err(|e| SolveError::Eigen(format!("frame terms: {e:?}")))?;
        let scale = (0..nc).fold(0.0f64, |a, i| a.max(evd.S()[i].abs()));
        let cscale = (0..cw.nrows()).fold(0.0f64, |a, i| (0..cw.ncols()).fold(a, |a, j| a.max(cw[(i, j)].abs())));
        let tol = ROUNDOFF_FACTOR * nf as f64 * f64::EPSILON * scale.max(cscale);
        if (0..nc).any(|i| evd.S()[i] < -tol) {
            return Ok(None);
        }
        for k in 0..nc {
            let sq = evd.S()[k].max(0.0).sqrt();
            for j in 0..nc {
                r[(np + k, np + j)] = sq * evd.U()[(j, k)];
            }
        }
    }
    Ok(Some(r))
}
