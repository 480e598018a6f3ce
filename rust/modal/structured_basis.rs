//! The symmetry-adapted basis of the structured solver and the virtual gear its
//! reduced problems are built from (Section 3.3).
//!
//! Basis: a column of the reduction `Y` is one central DOF, or one planet DOF `d`
//! times a pattern `w` over the planets (`Y[planet i, d] = w_i`). The patterns are the
//! real DFT of the p equally spaced planets, orthonormal ([`patterns`]): uniform
//! (`1 / sqrt p`), `sqrt(2/p) cos(alpha_i)`, `sqrt(2/p) sin(alpha_i)`, then the higher
//! harmonics. `Y` is orthonormal and, the planets being identical, `Y^T M Y` is
//! diagonal (the mass of a planet column is that of planet 1, [`mass`]), so a reduced
//! vector `u` (M-orthonormal in the reduced masses) expands to the M-orthonormal mode
//! `q = Y u`. The three problems:
//!
//! * rotational-axial ([`ra_columns`], 12): central beta, z and the uniform pattern;
//! * translational-tilting ([`tt_columns`], 24): central phi, x, the cos pattern, then
//!   their partners under a quarter turn about the axis (theta, y, the sin pattern);
//!   every eigenvalue double;
//! * planet modes ([`planet_columns`], 6): one planet's DOFs; each eigenvalue stands for
//!   the `p - 3` patterns orthogonal to 1, cos and sin.
//!
//! Virtual planets: every entry of the reduced stiffness is a sum over the planets of a
//! trigonometric polynomial of degree <= 2 in the planet angle (central rows of the
//! elements are linear in cos(alpha_i), sin(alpha_i), planet rows do not depend on
//! it; the patterns 1, cos, sin are of degree <= 1), and such a sum over p >= 3
//! equally spaced planets is p / 3 times its sum over any three equally spaced
//! angles. So the reduced problems come from a 3-planet copy of the gear whose
//! planets sit at `alpha_1 + 2 pi k / 3` ([`Virtual`]), and their cost does not grow
//! with p. The rotational-axial and planet rows do not depend on the angle at all:
//! one virtual planet stands for all of them.

use crate::error::SolveError;
use crate::model::elements::{for_each_element, Element};
use crate::model::{Layout, MeshField, BETA, CENTRAL, DOFS, FIRST_PLANET, PHI, THETA, X, Y, Z};
use std::f64::consts::PI;
use std::sync::atomic::{AtomicU64, Ordering};

use super::factored::inverse_moment_arm;
use super::geometry_key::GeometryKey;
use super::tuned::unsupported_coupling;

/// A column of the reduction Y: one central DOF, or one planet DOF times a pattern over planets.
#[derive(Clone, Copy, Debug)]
pub(super) enum Col {
    Central { body: usize, dof: usize },
    Planet { pattern: usize, dof: usize },
}

impl Col {
    /// Whether the column moves a rotation DOF (phi, theta, beta).
    pub(super) fn is_rotation(self) -> bool {
        match self {
            Col::Central { dof, .. } | Col::Planet { dof, .. } => dof < 3,
        }
    }
}

/// The planet patterns of the reduction: uniform, cos(alpha_i), sin(alpha_i), and
/// (planet-mode problem) a unit pattern orthogonal to those three, of which the
/// reduced factor sees a single planet with weight 1.
pub(super) const ONE: usize = 0;
pub(super) const COS: usize = 1;
pub(super) const SIN: usize = 2;
pub(super) const OTHER: usize = 3;

/// Orthonormal planet patterns over the p planets at angles `alpha` (rad): [1, cos,
/// sin, then the rest of the real DFT]; `p` vectors of `p` entries.
pub(super) fn patterns(alpha: &[f64]) -> Vec<Vec<f64>> {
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
    if p.is_multiple_of(2) && p >= 4 {
        out.push((0..p).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 } / pf.sqrt()).collect());
    }
    debug_assert_eq!(out.len(), p);
    out
}

/// The columns of the rotational-axial problem: central beta, z, then planet pattern 1.
pub(super) fn ra_columns() -> Vec<Col> {
    let mut cols: Vec<Col> = CENTRAL.into_iter().flat_map(|h| [BETA, Z].map(|d| Col::Central { body: h, dof: d })).collect();
    cols.extend((0..DOFS).map(|d| Col::Planet { pattern: ONE, dof: d }));
    cols
}

/// The columns of the translational-tilting problem in rotation pairs: first
/// (phi, x of each central member, planet pattern cos), then their partners under
/// a quarter turn about the axis (theta, y, pattern sin), in the same order. A
/// quarter turn maps (first, partner) to (-partner, first) in every pair and
/// commutes with K, so K = [[A, -B], [B, A]] in these columns.
pub(super) fn tt_columns() -> Vec<Col> {
    let half = |(rot, trans, pattern): (usize, usize, usize)| {
        let mut cols: Vec<Col> = CENTRAL.into_iter().flat_map(|h| [rot, trans].map(|d| Col::Central { body: h, dof: d })).collect();
        cols.extend((0..DOFS).map(|d| Col::Planet { pattern, dof: d }));
        cols
    };
    let mut cols = half((PHI, X, COS));
    cols.extend(half((THETA, Y, SIN)));
    cols
}

/// The columns of the planet-mode problem: the six DOFs of one planet.
pub(super) fn planet_columns() -> Vec<Col> {
    (0..DOFS).map(|d| Col::Planet { pattern: OTHER, dof: d }).collect()
}

/// The mass of a reduced column (tuned planets: sum_i w_i^2 m_i = m_1 for a unit
/// pattern); `m` the mass diagonal of the gear.
pub(super) fn mass(m: &[f64], c: Col) -> f64 {
    match c {
        Col::Central { body, dof } => m[Layout::dof(body, dof)],
        Col::Planet { dof, .. } => m[Layout::dof(FIRST_PLANET, dof)],
    }
}

/// A tuned, equally spaced gear of p planets seen through three virtual planets at
/// `alpha_1 + 2 pi k / 3` (k = 0, 1, 2), each a copy of planet 1 and its meshes.
///
/// [`Virtual::fill`] also names the gear's geometry, what its element rows, the
/// activity of its elements (`k > 0`) and the pattern values depend on: the exact bits
/// of every geometry slot (angles, radii, positions) and whether each stiffness slot is
/// positive ([`GeometryKey`]; masses do not enter). A gear with the same geometry (a
/// stiffness or mass study, a repeated solve) keeps its [`Virtual::geometry`] id, so
/// the reduced factors keep their projected rows and structural ranks; any other
/// geometry gets a fresh id, unique across all solvers.
pub(super) struct Virtual {
    /// the 3-planet layout and parameters
    pub(super) layout: Layout,
    pub(super) x: Vec<f64>,
    /// pats[w][v]: orthonormal planet pattern w (ONE, COS, SIN) of the p planets,
    /// evaluated at virtual planet v; pats[OTHER] = 1
    pub(super) pats: [[f64; 3]; 4],
    /// the number of planets of the real gear
    pub(super) planets: usize,
    /// the geometry key of the last fill, its id and its `1 / L` ([`inverse_moment_arm`])
    key: GeometryKey,
    geometry: u64,
    inv_l: f64,
}

/// The next geometry id (0: none yet).
static NEXT_GEOMETRY: AtomicU64 = AtomicU64::new(1);

impl Virtual {
    pub(super) fn new(l: &Layout) -> Self {
        let nb = l.bearing_counts[FIRST_PLANET];
        let counts = [l.bearing_counts[0], l.bearing_counts[1], l.bearing_counts[2], nb, nb, nb];
        let layout = Layout::new(3, &counts).expect("3 planets");
        let x = vec![0.0; layout.len()];
        let key = GeometryKey::new(&layout);
        Virtual { layout, x, pats: [[0.0; 3]; 4], planets: l.planets, key, geometry: 0, inv_l: 1.0 }
    }

    /// Builds the virtual gear of `x` (a tuned gear of layout `l`) and its pattern values.
    pub(super) fn fill(&mut self, l: &Layout, x: &[f64]) {
        let lv = &self.layout;
        let xv = &mut self.x;
        xv[lv.gear_angles()].copy_from_slice(&x[l.gear_angles()]);
        let a0 = x[l.planet_angle(0)];
        let alpha = [a0, a0 + 2.0 * PI / 3.0, a0 + 4.0 * PI / 3.0];
        for (k, &a) in alpha.iter().enumerate() {
            xv[lv.planet_angle(k)] = a;
        }
        // a body's fields and bearings are contiguous slots; the virtual planets copy planet 1
        for b in 0..lv.bodies() {
            xv[lv.body_slots(b)].copy_from_slice(&x[l.body_slots(b.min(FIRST_PLANET))]);
        }
        for k in 0..3 {
            for f in MeshField::ALL {
                xv[lv.sun_mesh(k, f)] = x[l.sun_mesh(0, f)];
                xv[lv.ring_mesh(k, f)] = x[l.ring_mesh(0, f)];
            }
        }
        let pf = l.planets as f64;
        self.pats = [ONE, COS, SIN, OTHER].map(|w| {
            alpha.map(|a| match w {
                ONE => 1.0 / pf.sqrt(),
                COS => (2.0 / pf).sqrt() * a.cos(),
                SIN => (2.0 / pf).sqrt() * a.sin(),
                _ => 1.0,
            })
        });
        self.name_geometry();
    }

    /// The id of the geometry of the last [`Virtual::fill`]: equal ids, equal element
    /// rows, activities and pattern values, bit for bit.
    pub(super) fn geometry(&self) -> u64 {
        self.geometry
    }

    /// `1 / L` of the virtual gear ([`inverse_moment_arm`]), kept with its geometry.
    pub(super) fn inverse_moment_arm(&self) -> f64 {
        self.inv_l
    }

    /// The geometry key of the filled gear; a fresh id and `1 / L` if it changed.
    fn name_geometry(&mut self) {
        if !self.key.update(&self.x) {
            self.geometry = NEXT_GEOMETRY.fetch_add(1, Ordering::Relaxed);
            self.inv_l = inverse_moment_arm(&self.layout, &self.x);
        }
    }

    /// Calls `f` on every element of the virtual gear; an error for an element the
    /// reduction has no place for ([`unsupported_coupling`]: none of the gear's own).
    pub(super) fn for_each_element(&self, f: impl FnMut(&Element)) -> Result<(), SolveError> {
        self.for_each_element_of(&self.x, f)
    }

    /// [`Virtual::for_each_element`] of the parameters `x` of the virtual layout (the
    /// virtual gear with its planets moved, `structured_factor`'s TT rows).
    pub(super) fn for_each_element_of(&self, x: &[f64], mut f: impl FnMut(&Element)) -> Result<(), SolveError> {
        let mut status = Ok(());
        for_each_element(&self.layout, x, |e| match unsupported_coupling(&e) {
            Some(why) => status = Err(SolveError::InvalidInput(format!("the structured solver {why}; use method=\"full\""))),
            None => f(&e),
        });
        status
    }
}
