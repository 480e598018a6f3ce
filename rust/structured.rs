//! Structured solver for tuned gears with equally spaced planets (Section 3.3).
//!
//! In a symmetry-adapted planet basis K splits into three small problems:
//! rotational-axial (12x12, Eq. 57: central beta, z and the planet pattern 1),
//! translational-tilting (24x24, Eq. 78: central phi, theta, x, y and the planet
//! patterns cos(alpha_i), sin(alpha_i); every eigenvalue double) and planet
//! modes (6x6, Eq. 86: K_1, each eigenvalue (p - 3)-fold, patterns orthogonal
//! to 1, cos, sin). The reduced matrices are Y^T K Y with orthonormal planet
//! patterns, so Y^T M Y is diagonal and the reduced vectors expand to
//! M-orthonormal full modes by q = Y u.

use crate::assembly::BlockMatrix;
use crate::elements::for_each_element;
use crate::eigen::{solve_scaled, EigenWorkspace, ZERO_TOL};
use crate::error::SolveError;
use crate::model::{mass_diagonal, Layout, BEARING_FIELDS, BODY_FIELDS, MESH_FIELDS};
use std::f64::consts::PI;

/// Mode type codes, shared with Python (`classify.py`).
pub const RA: u8 = 0;
pub const TT: u8 = 1;
pub const PLANET: u8 = 2;

/// Relative tolerance of "identical" planet parameters and of equal spacing (rad).
pub const TUNED_TOL: f64 = 1e-12;

/// Why a gear does not qualify for the structured solver, or None if it does.
pub fn not_tuned_reason(l: &Layout, x: &[f64]) -> Option<String> {
    let p = l.planets;
    if p < 3 {
        return Some(format!("needs at least 3 planets, got {p}"));
    }
    let same = |a: f64, b: f64| (a - b).abs() <= TUNED_TOL * a.abs().max(b.abs()).max(1e-300);
    let nb = l.bearing_counts[3];
    for i in 1..p {
        let b = 3 + i;
        if l.bearing_counts[b] != nb {
            return Some(format!("planet {} has {} bearings, planet 1 has {nb}", i + 1, l.bearing_counts[b]));
        }
        let pairs = (0..BODY_FIELDS.len())
            .map(|f| (l.body(3, f), l.body(b, f)))
            .chain((0..nb).flat_map(|k| (0..BEARING_FIELDS.len()).map(move |f| (l.bearing(3, k, f), l.bearing(b, k, f)))))
            .chain((0..MESH_FIELDS.len()).flat_map(|f| [(l.sun_mesh(0, f), l.sun_mesh(i, f)), (l.ring_mesh(0, f), l.ring_mesh(i, f))]));
        for (s0, si) in pairs {
            if !same(x[s0], x[si]) {
                return Some(format!("planet {} differs from planet 1 (mistuned)", i + 1));
            }
        }
        let gap = x[l.planet_angle(i)] - x[l.planet_angle(0)] - 2.0 * PI * i as f64 / p as f64;
        let wrapped = gap - 2.0 * PI * (gap / (2.0 * PI)).round();
        if wrapped.abs() > 1e-9 {
            return Some(format!("planet {} is not equally spaced", i + 1));
        }
    }
    None
}

/// A column of the reduction Y: one central DOF, or one planet DOF times a pattern over planets.
#[derive(Clone, Copy)]
enum Col {
    Central { body: usize, dof: usize },
    Planet { pattern: usize, dof: usize },
}

/// Orthonormal planet patterns over the p planets: [1, cos, sin, then the rest of the real DFT].
fn patterns(alpha: &[f64]) -> Vec<Vec<f64>> {
    let p = alpha.len();
    let pf = p as f64;
    let mut out = vec![vec![1.0 / pf.sqrt(); p]];
    let harmonic = |k: usize, trig: fn(f64) -> f64| alpha.iter().map(|&a| (2.0 / pf).sqrt() * trig(k as f64 * a)).collect::<Vec<_>>();
    out.push(harmonic(1, f64::cos));
    out.push(harmonic(1, f64::sin));
    for k in 2..p.div_ceil(2) {
        out.push(harmonic(k, f64::cos));
        out.push(harmonic(k, f64::sin));
    }
    if p % 2 == 0 && p >= 4 {
        out.push((0..p).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 } / pf.sqrt()).collect());
    }
    debug_assert_eq!(out.len(), p);
    out
}

/// The stiffness of a tuned, equally spaced gear seen through three virtual planets.
///
/// Every entry of the reduced matrices is a sum over the planets of a trigonometric
/// polynomial of degree <= 2 in the planet angle (Eqs. 28 and 31: central rows are
/// linear in cos(alpha_i), sin(alpha_i), planet rows do not depend on it), and such a
/// sum over p >= 3 equally spaced planets is p times its mean over any three equally
/// spaced angles. So the reduced matrices come from a 3-planet copy of the gear, and
/// the cost of the eigenvalues does not grow with p.
struct Virtual {
    /// central bearings only (to ground)
    bearings: BlockMatrix,
    /// every element of the three virtual planets (meshes and planet bearings)
    planets: BlockMatrix,
    /// pats[w][v]: orthonormal planet pattern w (0: 1, 1: cos, 2: sin) of p planets,
    /// evaluated at virtual planet v, times p / 3
    pats: [[f64; 3]; 3],
    /// p / 3
    scale: f64,
}

impl Virtual {
    fn new(l: &Layout, x: &[f64]) -> Self {
        let nb = l.bearing_counts[3];
        let counts = [l.bearing_counts[0], l.bearing_counts[1], l.bearing_counts[2], nb, nb, nb];
        let lv = Layout::new(3, &counts).expect("3 planets");
        let mut xv = vec![0.0; lv.len()];
        xv[..3].copy_from_slice(&x[..3]);
        let a0 = x[l.planet_angle(0)];
        let alpha = [a0, a0 + 2.0 * PI / 3.0, a0 + 4.0 * PI / 3.0];
        for (k, &a) in alpha.iter().enumerate() {
            xv[lv.planet_angle(k)] = a;
        }
        // a body's fields and bearings are contiguous slots
        let block = |b: usize| BODY_FIELDS.len() + BEARING_FIELDS.len() * counts[b.min(3)];
        for b in 0..6 {
            let src = l.body(b.min(3), 0);
            xv[lv.body(b, 0)..lv.body(b, 0) + block(b)].copy_from_slice(&x[src..src + block(b)]);
        }
        for k in 0..3 {
            for f in 0..MESH_FIELDS.len() {
                xv[lv.sun_mesh(k, f)] = x[l.sun_mesh(0, f)];
                xv[lv.ring_mesh(k, f)] = x[l.ring_mesh(0, f)];
            }
        }
        let (mut bearings, mut planets) = (BlockMatrix::zeros(0), BlockMatrix::zeros(3));
        for_each_element(&lv, &xv, |e| {
            if e.body_b.is_none() && e.body_a < 3 {
                bearings.add(&e)
            } else {
                planets.add(&e)
            }
        });
        let (pf, scale) = (l.planets as f64, l.planets as f64 / 3.0);
        let pats = [0, 1, 2].map(|w| {
            alpha.map(|a| {
                scale * match w {
                    0 => 1.0 / pf.sqrt(),
                    1 => (2.0 / pf).sqrt() * a.cos(),
                    _ => (2.0 / pf).sqrt() * a.sin(),
                }
            })
        });
        Virtual { bearings, planets, pats, scale }
    }

    /// Reduced K (column-major) and diagonal M of the columns `cols`.
    fn reduce(&self, m: &[f64], cols: &[Col]) -> (Vec<f64>, Vec<f64>) {
        let r = cols.len();
        let mut kr = vec![0.0; r * r];
        let mut mr = vec![0.0; r];
        let coupling = |h: usize, w: usize, d: usize, e: usize| {
            (0..3).map(|v| self.pats[w][v] * self.planets.coupling[v][h][(d, e)]).sum::<f64>()
        };
        for (a, ca) in cols.iter().enumerate() {
            for (b, cb) in cols.iter().enumerate() {
                kr[b * r + a] = match (*ca, *cb) {
                    (Col::Central { body: h, dof: d }, Col::Central { body: g, dof: e }) => {
                        if h == g { self.bearings.central[h][(d, e)] + self.scale * self.planets.central[h][(d, e)] } else { 0.0 }
                    }
                    (Col::Central { body: h, dof: d }, Col::Planet { pattern: w, dof: e }) => coupling(h, w, d, e),
                    (Col::Planet { pattern: w, dof: d }, Col::Central { body: h, dof: e }) => coupling(h, w, e, d),
                    // orthonormal patterns, identical planet blocks: sum_i w_i v_i K_i = delta_wv K_1
                    (Col::Planet { pattern: w, dof: d }, Col::Planet { pattern: v, dof: e }) => {
                        if w == v { self.planets.planet[0][(d, e)] } else { 0.0 }
                    }
                };
            }
            mr[a] = match *ca {
                Col::Central { body, dof } => m[6 * body + dof],
                // tuned planets: sum_i w_i^2 m_i = m_1 for a unit pattern
                Col::Planet { dof, .. } => m[18 + dof],
            };
        }
        (kr, mr)
    }
}

/// Modes of a tuned, equally spaced gear. Shapes are n*n column-major (None when
/// `vectors` is false); types per mode are RA, TT or PLANET.
pub struct StructuredModes {
    pub eigenvalues: Vec<f64>,
    pub shapes: Option<Vec<f64>>,
    pub types: Vec<u8>,
}

pub fn solve_structured(l: &Layout, x: &[f64], vectors: bool) -> Result<StructuredModes, SolveError> {
    l.check(x)?;
    if let Some(why) = not_tuned_reason(l, x) {
        return Err(SolveError::InvalidInput(format!("the structured solver {why}; use method=\"full\"")));
    }
    let p = l.planets;
    let n = l.n_dof();
    let virt = Virtual::new(l, x);
    let mut m = vec![0.0; n];
    mass_diagonal(l, x, &mut m);

    let central = |dofs: &[usize]| (0..3).flat_map(|h| dofs.iter().map(move |&d| Col::Central { body: h, dof: d })).collect::<Vec<_>>();
    let planet = |w: usize| (0..6).map(move |d| Col::Planet { pattern: w, dof: d });
    let mut ra = central(&[2, 5]);
    ra.extend(planet(0));
    let mut tt = central(&[0, 1, 3, 4]);
    tt.extend(planet(1));
    tt.extend(planet(2));

    // (eigenvalue, type, column set, reduced vector) for every full mode
    let mut found: Vec<(f64, u8, usize, Vec<f64>)> = Vec::with_capacity(n);
    for (ty, cols) in [(RA, &ra), (TT, &tt)] {
        let (kr, mr) = virt.reduce(&m, cols);
        let r = cols.len();
        let mut ws = EigenWorkspace::new(r, vectors);
        let mut vals = vec![0.0; r];
        let mut vecs = vec![0.0; if vectors { r * r } else { 0 }];
        solve_scaled(&kr, &mr, &mut ws, &mut vals, vectors.then_some(&mut vecs[..]))?;
        for j in 0..r {
            let u = if vectors { vecs[j * r..(j + 1) * r].to_vec() } else { Vec::new() };
            found.push((vals[j], ty, 0, u));
        }
    }
    if p > 3 {
        // K_1 and M_1 directly: sum_i w_i^2 K_i = K_1 for a unit pattern of a tuned gear
        let mut kr = vec![0.0; 36];
        for a in 0..6 {
            for b in 0..6 {
                kr[b * 6 + a] = virt.planets.planet[0][(a, b)];
            }
        }
        let mut ws = EigenWorkspace::new(6, vectors);
        let mut vals = vec![0.0; 6];
        let mut vecs = vec![0.0; if vectors { 36 } else { 0 }];
        solve_scaled(&kr, &m[18..24], &mut ws, &mut vals, vectors.then_some(&mut vecs[..]))?;
        for j in 0..6 {
            for w in 3..p {
                let u = if vectors { vecs[j * 6..(j + 1) * 6].to_vec() } else { Vec::new() };
                found.push((vals[j], PLANET, w, u));
            }
        }
    }

    // one zero threshold over the whole spectrum, as the full solve does
    let tol = ZERO_TOL * found.iter().fold(0.0f64, |a, f| a.max(f.0.abs()));
    for f in found.iter_mut() {
        if f.0.abs() <= tol {
            f.0 = 0.0;
        }
    }
    found.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));

    let shapes = vectors.then(|| {
        // expansion onto the real planets: O(p n) per mode, only when shapes are asked for
        let alpha: Vec<f64> = (0..p).map(|i| x[l.planet_angle(i)]).collect();
        let pats = patterns(&alpha);
        let mut q = vec![0.0; n * n];
        for (j, (_, ty, w, u)) in found.iter().enumerate() {
            let col = &mut q[j * n..(j + 1) * n];
            let cols: &[Col] = match *ty {
                RA => &ra,
                TT => &tt,
                _ => &[],
            };
            if *ty == PLANET {
                for i in 0..p {
                    for d in 0..6 {
                        col[6 * (3 + i) + d] = pats[*w][i] * u[d];
                    }
                }
            } else {
                for (c, &uc) in cols.iter().zip(u) {
                    match *c {
                        Col::Central { body, dof } => col[6 * body + dof] += uc,
                        Col::Planet { pattern, dof } => {
                            for i in 0..p {
                                col[6 * (3 + i) + dof] += pats[pattern][i] * uc;
                            }
                        }
                    }
                }
            }
        }
        q
    });
    Ok(StructuredModes { eigenvalues: found.iter().map(|f| f.0).collect(), types: found.iter().map(|f| f.1).collect(), shapes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_are_orthonormal() {
        for p in 3..=12 {
            let alpha: Vec<f64> = (0..p).map(|i| 0.3 + 2.0 * PI * i as f64 / p as f64).collect();
            let pats = patterns(&alpha);
            for a in 0..p {
                for b in 0..p {
                    let dot: f64 = (0..p).map(|i| pats[a][i] * pats[b][i]).sum();
                    assert!((dot - if a == b { 1.0 } else { 0.0 }).abs() < 1e-12, "p={p} a={a} b={b} dot={dot}");
                }
            }
        }
    }
}
