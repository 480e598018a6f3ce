//! The structured solver at speed: the modes of a tuned, equally spaced gear at an
//! operating point from its rotational-axial, translational-tilting and planet
//! problems, each with its own gyroscopic and centripetal blocks; cost flat in p.
//!
//! **Why it splits.** G and C of [`crate::model::speed`] are block diagonal per body,
//! and every planet of a tuned gear has the same block (same inertia, same absolute
//! spin). In the symmetry-adapted basis `Y` of [`super::structured_basis`] (orthonormal,
//! `Y^T M Y = M_T` diagonal) an entry of `Y^T G Y` between two columns is the body
//! block's entry when both are DOFs of the same central member, the planet block's
//! `sum_i w_i w'_i G_p[d, d'] = delta(w, w') G_p[d, d']` when both are planet columns
//! (orthonormal patterns w, w'), and 0 otherwise; the same for C. So G and C keep the
//! block structure of K: the RA problem (central beta, z: no speed terms; the uniform
//! planet pattern: the planet blocks), the TT problem and one planet-mode problem per
//! pattern 3..p (all the same 6 x 6 problem: the planet block).
//!
//! **The TT pair at speed.** K, G and C commute with the quarter turn `J` of the
//! rotation-paired TT columns, so they have the form `[[A, -B], [B, A]]`, and in the
//! complex Fourier components (k = +1: `(x, -i x)`, k = -1: its conjugate) the 24 real
//! columns split into two conjugate 12-column complex problems `A + iB`. At speed the
//! +1 problem's eigenvalues `i omega` are not symmetric in omega: its positive ones are
//! the whirls of one sense, its negative ones (seen in the conjugate problem at
//! `-omega > 0`) those of the other, so the static double eigenvalue splits into a
//! forward and a backward whirl. The real 24-column problem is exact too (G couples
//! the pair's halves: `phi <-> theta`, `x <-> y`, cos <-> sin through the planets'
//! x, y and tilts) and is the one solved here: a real gyroscopic problem that the
//! kernels of the full spinning solve ([`super::spinning`]) take as they are, its 24
//! frequencies the 24 TT modes of the gear (forward and backward of each pair).
//!
//! **Algorithm**, per reduced problem T (RA, TT, planet; planet only for p > 3):
//! 1. the static factored solve of T ([`TypeFactor`]): eigenvalues to high relative
//!    accuracy, the structural zeros exact, M_T-orthonormal vectors; the rigid motions
//!    at speed, `null K_T ∩ null C_T`, counted from structure
//!    ([`TypeFactor::structural_zeros_pinned`], the columns C_T acts on pinned);
//! 2. the speed terms rotated into that eigenbasis ([`SpeedBasis::from_static`]), then
//!    the Hermitian 2n problem while `K_T - C_T` is positive semi-definite, the general
//!    state matrix otherwise ([`hermitian`], [`general`]): the rules, tolerances and
//!    rigid-mode handling of the full spinning solve, on 12, 24 and 6 columns;
//! 3. every reduced mode stands for its full modes (a planet-mode one for each pattern
//!    3..p), expanded `q = Y q_T`, mass-normalized `q^H M q = 1` with the entry of most
//!    kinetic energy real and positive, and all are sorted by frequency (ties: growth
//!    rate) as the full solve sorts them. The type of each mode is its problem's.
//!
//! Held DOFs: the held member's rotation (beta, an RA column) and any held central DOF
//! whose quarter-turn partner (phi/theta, x/y) is held too are columns left out of
//! their problem; a held planet DOF, or a TT DOF held without its partner, breaks the
//! symmetry ([`held_reason`]).

use crate::error::SolveError;
use crate::linalg::eigen::check_finite;
use crate::model::speed::{body_terms, write_centripetal_stiffness, write_gyroscopic};
use crate::model::{mass_diagonal, params, Held, Layout, DOFS, DOF_NAMES, FIRST_PLANET, PHI, THETA, X, Y};
use faer::{c64 as C64, Mat};

use super::factored::inverse_moment_arm;
use super::spinning::{general, hermitian, normalize_shape, SpinPath, SpinningModes};
use super::spinning_basis::SpeedBasis;
use super::structured::{not_tuned_reason, PLANET, RA, TT};
use super::structured_basis::{mass, patterns, Col, Virtual, OTHER};
use super::structured_factor::{type_columns, TypeFactor};

/// The modes of a tuned gear at speed: those of [`super::spinning::solve_spinning`]
/// and the type (RA, TT, PLANET) of each.
#[derive(Clone, Debug)]
pub struct StructuredSpinningModes {
    pub modes: SpinningModes,
    /// RA, TT or PLANET per mode
    pub types: Vec<u8>,
}

/// Why the structured solve at speed does not take the held DOFs `held`, or None.
pub fn held_reason(layout: &Layout, held: &Held) -> Option<String> {
    let name = |d: usize| {
        let b = d / DOFS;
        let body = match Layout::planet_of(b) {
            None => params::body_table(b).0.to_string(),
            Some(i) => format!("planet{}", i + 1),
        };
        format!("{body}.{}", DOF_NAMES[d % DOFS])
    };
    (0..layout.n_dof()).filter(|&d| held.is_held(d)).find_map(|d| {
        let (b, dof) = (d / DOFS, d % DOFS);
        if b >= FIRST_PLANET {
            return Some(format!("does not reduce a gear with a held planet DOF ({})", name(d)));
        }
        let partner = match dof {
            PHI => Some(THETA),
            THETA => Some(PHI),
            X => Some(Y),
            Y => Some(X),
            _ => None,
        };
        partner.filter(|&e| !held.is_held(Layout::dof(b, e))).map(|e| format!("does not reduce a gear with {} held and {} free (the quarter-turn pair of the translational-tilting modes)", name(d), name(Layout::dof(b, e))))
    })
}

/// The reduced modes of one problem at speed.
struct Reduced {
    spin: SpinningModes,
    /// the reduced shapes `q_T` (n_T x n_T, columns; not normalized), when asked for
    q: Mat<C64>,
    cols: Vec<Col>,
}

/// The modes of the tuned gear `x` of `layout` with `held` held (see [`held_reason`]),
/// each body spinning at `body_speeds` (rad/s about E3, body order) and the coordinates
/// in the frame of the carrier turning at `carrier_speed` (rad/s): n_free modes as
/// [`super::spinning::solve_spinning`] returns them (frequencies rad/s ascending,
/// growth rates 1/s, complex shapes n x n_free), with their types.
pub fn solve_structured_spinning(layout: &Layout, x: &[f64], held: &Held, body_speeds: &[f64], carrier_speed: f64, vectors: bool) -> Result<StructuredSpinningModes, SolveError> {
    if body_speeds.len() != layout.bodies() {
        return Err(SolveError::InvalidInput(format!("body_speeds: expected {} entries (one per body), got {}", layout.bodies(), body_speeds.len())));
    }
    check_finite("body_speeds", body_speeds)?;
    check_finite("carrier_speed", &[carrier_speed])?;
    layout.check(x)?;
    if let Some(why) = not_tuned_reason(layout, x).or_else(|| held_reason(layout, held)) {
        return Err(SolveError::InvalidInput(format!("the structured solver {why}; use method=\"full\"")));
    }
    let p = layout.planets;
    let w1 = body_speeds[Layout::planet_body(0)];
    if let Some(i) = (1..p).find(|&i| body_speeds[Layout::planet_body(i)] != w1) {
        return Err(SolveError::InvalidInput(format!("the structured solver needs every planet at one spin speed: body_speeds[{}] = {} but planet 1 spins at {w1}; use method=\"full\"", Layout::planet_body(i), body_speeds[Layout::planet_body(i)])));
    }
    let n = layout.n_dof();
    let mut virt = Virtual::new(layout);
    virt.fill(layout, x);
    let mut m = vec![0.0; n];
    mass_diagonal(layout, x, &mut m);
    let inv_l = inverse_moment_arm(&virt.layout, &virt.x);
    // one 6 x 6 G and C block per body (column-major), from the full solve's writers
    let terms = body_terms(layout, x, body_speeds, carrier_speed);
    let blocks: Vec<([f64; 36], [f64; 36])> = terms
        .iter()
        .map(|t| {
            let (mut g, mut c) = ([0.0; 36], [0.0; 36]);
            write_gyroscopic(std::slice::from_ref(t), &mut g);
            write_centripetal_stiffness(std::slice::from_ref(t), &mut c);
            (g, c)
        })
        .collect();
    check_finite("G", &blocks.iter().flat_map(|b| b.0).collect::<Vec<_>>())?;
    check_finite("C", &blocks.iter().flat_map(|b| b.1).collect::<Vec<_>>())?;
    let free_col = |c: &Col| match *c {
        Col::Central { body, dof } => !held.is_held(Layout::dof(body, dof)),
        Col::Planet { .. } => true,
    };
    let types: &[u8] = if p > 3 { &[RA, TT, PLANET] } else { &[RA, TT] };
    let mut reduced = Vec::with_capacity(3);
    for &t in types {
        let cols: Vec<Col> = type_columns(t).into_iter().filter(free_col).collect();
        let mut factor = TypeFactor::with_columns(t, cols.clone(), &virt.layout);
        reduced.push(solve_reduced(&mut factor, cols, &virt, &m, inv_l, &blocks, vectors)?);
    }

    // every reduced mode with the pattern it stands for, sorted as the full solve sorts
    let mut picks: Vec<(f64, f64, usize, usize, usize)> = Vec::with_capacity(n);
    for (k, r) in reduced.iter().enumerate() {
        let pats = if types[k] == PLANET { 3..p } else { 0..1 };
        for w in pats {
            picks.extend((0..r.spin.frequencies.len()).map(|j| (r.spin.frequencies[j], r.spin.growth[j], k, j, w)));
        }
    }
    picks.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let nf = picks.len();
    debug_assert_eq!(nf, held.n_free());
    let path = if reduced.iter().any(|r| r.spin.path == SpinPath::General) { SpinPath::General } else { SpinPath::Hermitian };
    let (mut shapes_re, mut shapes_im) = (Vec::new(), Vec::new());
    if vectors {
        let pats = patterns(&(0..p).map(|i| x[layout.planet_angle(i)]).collect::<Vec<_>>());
        shapes_re = vec![0.0; n * nf];
        shapes_im = vec![0.0; n * nf];
        let mut q = vec![C64::new(0.0, 0.0); n];
        for (out, &(_, _, k, j, w)) in picks.iter().enumerate() {
            let r = &reduced[k];
            q.fill(C64::new(0.0, 0.0));
            for (i, &c) in r.cols.iter().enumerate() {
                let v = r.q[(i, j)];
                match c {
                    Col::Central { body, dof } => q[Layout::dof(body, dof)] += v,
                    Col::Planet { pattern, dof } => {
                        let pat = &pats[if pattern == OTHER { w } else { pattern }];
                        for (pl, &wi) in pat.iter().enumerate() {
                            q[Layout::dof(Layout::planet_body(pl), dof)] += v * wi;
                        }
                    }
                }
            }
            normalize_shape(&mut q, &m, out)?;
            for d in 0..n {
                shapes_re[out * n + d] = q[d].re;
                shapes_im[out * n + d] = q[d].im;
            }
        }
    }
    let modes = SpinningModes {
        n,
        frequencies: picks.iter().map(|pk| pk.0).collect(),
        growth: picks.iter().map(|pk| pk.1).collect(),
        shapes_re,
        shapes_im,
        path,
    };
    check_finite("spinning frequencies", &modes.frequencies)?;
    check_finite("spinning growth rates", &modes.growth)?;
    Ok(StructuredSpinningModes { modes, types: picks.iter().map(|pk| types[pk.2]).collect() })
}

/// One reduced problem at speed (module docs, steps 1-2): its modes and, with
/// `vectors`, its shapes `q_T` in the columns `cols`.
fn solve_reduced(factor: &mut TypeFactor, cols: Vec<Col>, virt: &Virtual, m: &[f64], inv_l: f64, blocks: &[([f64; 36], [f64; 36])], vectors: bool) -> Result<Reduced, SolveError> {
    let nt = cols.len();
    let (mut vals, mut bounds, mut vecs) = (vec![0.0; nt], vec![0.0; nt], vec![0.0; nt * nt]);
    let r0 = factor.solve(virt, m, inv_l, &mut vals, &mut bounds, Some(&mut vecs))?;
    let s: Vec<f64> = cols.iter().map(|&c| 1.0 / mass(m, c).sqrt()).collect();
    // (block, dof, coupling key): central columns couple within their body, planet
    // columns within their pattern
    let key = |c: Col| match c {
        Col::Central { body, dof } => (body, dof, body),
        Col::Planet { pattern, dof } => (FIRST_PLANET, dof, usize::MAX - pattern),
    };
    let entry = |which: usize, i: usize, j: usize| {
        let ((bi, di, ki), (_, dj, kj)) = (key(cols[i]), key(cols[j]));
        if ki != kj {
            return 0.0;
        }
        let blk = if which == 0 { &blocks[bi].0 } else { &blocks[bi].1 };
        blk[dj * DOFS + di] * s[i] * s[j]
    };
    let gh = Mat::<f64>::from_fn(nt, nt, |i, j| entry(0, i, j));
    let ch = Mat::<f64>::from_fn(nt, nt, |i, j| entry(1, i, j));
    let pinned: Vec<bool> = (0..nt).map(|i| (0..nt).any(|j| ch[(i, j)] != 0.0)).collect();
    let r = if pinned.iter().any(|&b| b) { factor.structural_zeros_pinned(virt, inv_l, &pinned)? } else { r0 };
    // v = M_T^1/2 q_T: orthonormal eigenvectors of the mass-scaled reduced K
    let v = Mat::<f64>::from_fn(nt, nt, |i, j| vecs[j * nt + i] / s[i]);
    let basis = SpeedBasis::from_static(&vals, &v, r0, r, &gh, &ch)?;
    let (spin, w) = match &basis.factor {
        Some(f) => hermitian(f, &basis.gw, vectors)?,
        None => general(&basis.kw, &basis.gw, vectors)?,
    };
    let q = if vectors {
        let wc = Mat::<C64>::from_fn(nt, nt, |i, j| C64::new(basis.w[(i, j)] * s[i], 0.0));
        wc * w
    } else {
        Mat::<C64>::zeros(0, 0)
    };
    Ok(Reduced { spin, q, cols })
}

#[cfg(test)]
#[path = "structured_speed_tests.rs"]
mod tests;
