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
//!
//! The TT columns come in rotation pairs, so the 24x24 TT matrix is the real form
//! `[[A, -B], [B, A]]` of the 12x12 Hermitian `A + iB` and is solved as that
//! (`hermitian.rs`): a quarter of the QL/QR work, and each complex eigenvector
//! gives a TT pair (v, Rv) at once.
//!
//! Eigenvalues only, the three problems are reduced to tridiagonal form together
//! ([`reduce_together`]) and iterated in one paired root-free QL/QR run
//! (`sterf::sterf_pair`: RA and planet end to end, uncoupled, beside TT), so the small
//! problems' dependency chains overlap instead of running one after another.

use crate::model::assembly::BlockMatrix;
use crate::model::elements::{for_each_element, Coupling, Element};
use crate::linalg::eigen::{check_finite, solve_scaled, stability_tol, EigenWorkspace, ZERO_TOL};
use crate::linalg::hermitian::{reduce_together, HermEigen};
use crate::linalg::sterf::sterf_pair;
use crate::error::SolveError;
use crate::model::{mass_diagonal, Layout, MeshField, BETA, CENTRAL, DOFS, FIRST_PLANET, PHI, THETA, X, Y, Z};
use std::f64::consts::PI;

/// Mode type codes, shared with Python (`classify.py`).
pub const RA: u8 = 0;
pub const TT: u8 = 1;
pub const PLANET: u8 = 2;

/// Relative tolerance of "identical" planet parameters and of equal spacing (rad).
pub const TUNED_TOL: f64 = 1e-12;

/// Why a gear does not qualify for the structured solver, or None if it does: the
/// parameters ([`parameter_reason`]) and the couplings of its elements
/// ([`unsupported_coupling`]).
pub fn not_tuned_reason(l: &Layout, x: &[f64]) -> Option<String> {
    not_tuned_reason_with(l, x, &[])
}

/// [`not_tuned_reason`] of the gear `x` with `extra` elements (`assemble_with`): the
/// structured solver reduces the gear's own elements only, so any extra element is a
/// reason (the one of its coupling if the reduction has no place for it).
pub fn not_tuned_reason_with(l: &Layout, x: &[f64], extra: &[Element]) -> Option<String> {
    if let Some(why) = parameter_reason(l, x) {
        return Some(why);
    }
    let mut why = None;
    for_each_element(l, x, |e| {
        if why.is_none() {
            why = unsupported_coupling(&e);
        }
    });
    why.or_else(|| {
        extra.first().map(|e| unsupported_coupling(e).unwrap_or_else(|| format!("reduces the gear's own elements only, not the extra element {}", e.tag.name())))
    })
}

/// "sun", "ring", "carrier", "planet 2".
fn body_label(b: usize) -> String {
    match Layout::planet_of(b) {
        None => crate::model::params::body_table(b).0.to_string(),
        Some(i) => format!("planet {}", i + 1),
    }
}

/// Why the reduction has no place for element `e`, or None: it holds springs from a
/// central member to ground and between a central member and a planet (Eq. 18),
/// nothing else (`Virtual::entry` has no central-central term).
pub fn unsupported_coupling(e: &Element) -> Option<String> {
    let central = |b: usize| Layout::planet_of(b).is_none();
    let what = match e.coupling() {
        Coupling::Ground(b) if central(b) => return None,
        Coupling::Pair(a, b) if central(a) != central(b) => return None,
        Coupling::Ground(b) => format!("{} to ground", body_label(b)),
        Coupling::Pair(a, b) => format!("{} to {}", body_label(a), body_label(b)),
    };
    Some(format!("cannot reduce element {}, which couples {what} (it models central members joined to ground and to the planets only)", e.tag.name()))
}

/// Why the parameters of `x` do not qualify (fewer than 3 planets, mistuned, not
/// equally spaced), or None.
fn parameter_reason(l: &Layout, x: &[f64]) -> Option<String> {
    let p = l.planets;
    if p < 3 {
        return Some(format!("needs at least 3 planets, got {p}"));
    }
    // branch-free over a whole planet; a == b == 0 is the same, NaN differs
    let differs = |a: &[f64], b: &[f64]| a.iter().zip(b).fold(false, |bad, (&u, &v)| bad | !((u - v).abs() <= TUNED_TOL * u.abs().max(v.abs())));
    let nb = l.bearing_counts[FIRST_PLANET];
    // a body's fields and then its bearings' fields are contiguous slots
    let first = &x[l.body_slots(FIRST_PLANET)];
    let (sun0, ring0) = (&x[l.sun_mesh_slots(0)], &x[l.ring_mesh_slots(0)]);
    for i in 1..p {
        let b = Layout::planet_body(i);
        if l.bearing_counts[b] != nb {
            return Some(format!("planet {} has {} bearings, planet 1 has {nb}", i + 1, l.bearing_counts[b]));
        }
        let body = &x[l.body_slots(b)];
        let sun = &x[l.sun_mesh_slots(i)];
        let ring = &x[l.ring_mesh_slots(i)];
        if differs(first, body) | differs(sun0, sun) | differs(ring0, ring) {
            return Some(format!("planet {} differs from planet 1 (mistuned)", i + 1));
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

/// The planet patterns of the reduction: uniform, cos(alpha_i), sin(alpha_i).
const ONE: usize = 0;
const COS: usize = 1;
const SIN: usize = 2;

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

/// The columns of the rotational-axial problem: central beta, z, then planet pattern 1.
fn ra_columns() -> Vec<Col> {
    let mut cols: Vec<Col> = CENTRAL.into_iter().flat_map(|h| [BETA, Z].map(|d| Col::Central { body: h, dof: d })).collect();
    cols.extend((0..DOFS).map(|d| Col::Planet { pattern: ONE, dof: d }));
    cols
}

/// The columns of the translational-tilting problem in rotation pairs: first
/// (phi, x of each central member, planet pattern cos), then their partners under
/// a quarter turn about the axis (theta, y, pattern sin), in the same order. A
/// quarter turn maps (first, partner) to (-partner, first) in every pair and
/// commutes with K, so K = [[A, -B], [B, A]] in these columns.
fn tt_columns() -> Vec<Col> {
    let half = |(rot, trans, pattern): (usize, usize, usize)| {
        let mut cols: Vec<Col> = CENTRAL.into_iter().flat_map(|h| [rot, trans].map(|d| Col::Central { body: h, dof: d })).collect();
        cols.extend((0..DOFS).map(|d| Col::Planet { pattern, dof: d }));
        cols
    };
    let mut cols = half((PHI, X, COS));
    cols.extend(half((THETA, Y, SIN)));
    cols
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
    layout: Layout,
    x: Vec<f64>,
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
    fn new(l: &Layout) -> Self {
        let nb = l.bearing_counts[FIRST_PLANET];
        let counts = [l.bearing_counts[0], l.bearing_counts[1], l.bearing_counts[2], nb, nb, nb];
        let layout = Layout::new(3, &counts).expect("3 planets");
        let x = vec![0.0; layout.len()];
        Virtual { layout, x, bearings: BlockMatrix::zeros(0), planets: BlockMatrix::zeros(3), pats: [[0.0; 3]; 3], scale: l.planets as f64 / 3.0 }
    }

    /// Builds the virtual gear of `x` (a gear of layout `l`, tuned) and its blocks;
    /// an error for an element the reduction has no place for ([`unsupported_coupling`]).
    fn fill(&mut self, l: &Layout, x: &[f64]) -> Result<(), SolveError> {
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
        self.bearings.clear();
        self.planets.clear();
        let (bearings, planets) = (&mut self.bearings, &mut self.planets);
        let mut status = Ok(());
        for_each_element(lv, xv, |e| {
            let added = match unsupported_coupling(&e) {
                Some(why) => Err(SolveError::InvalidInput(format!("the structured solver {why}; use method=\"full\""))),
                None if matches!(e.coupling(), Coupling::Ground(_)) => bearings.add(&e),
                None => planets.add(&e),
            };
            if let Err(err) = added {
                status = Err(err);
            }
        });
        status?;
        let (pf, scale) = (l.planets as f64, self.scale);
        self.pats = [ONE, COS, SIN].map(|w| {
            alpha.map(|a| {
                scale * match w {
                    ONE => 1.0 / pf.sqrt(),
                    COS => (2.0 / pf).sqrt() * a.cos(),
                    _ => (2.0 / pf).sqrt() * a.sin(),
                }
            })
        });
        Ok(())
    }

    /// Reduced K (column-major r*r, r = cols.len()) and diagonal M of the columns `cols`.
    fn reduce(&self, m: &[f64], cols: &[Col], kr: &mut [f64], mr: &mut [f64]) {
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
            // central members couple only through the planets: `fill` refuses any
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
    fn tt_hermitian(&self, m: &[f64], cols: &[Col], re: &mut [f64], im: &mut [f64]) -> [f64; 24] {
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

/// The mass of a reduced column (tuned planets: sum_i w_i^2 m_i = m_1 for a unit pattern).
fn mass(m: &[f64], c: Col) -> f64 {
    match c {
        Col::Central { body, dof } => m[Layout::dof(body, dof)],
        Col::Planet { dof, .. } => m[Layout::dof(FIRST_PLANET, dof)],
    }
}

/// Modes of a tuned, equally spaced gear. Shapes are n*n column-major (None when
/// `vectors` is false); types per mode are RA, TT or PLANET.
pub struct StructuredModes {
    pub eigenvalues: Vec<f64>,
    pub shapes: Option<Vec<f64>>,
    pub types: Vec<u8>,
}


/// One eigenvalue of a reduced problem and the full modes it stands for.
#[derive(Clone, Copy)]
struct Reduced {
    value: f64,
    ty: u8,
    /// index of the eigenvalue in its reduced problem
    j: usize,
}

/// The structured solver with its buffers, for repeated solves of one layout.
pub struct StructuredSolver {
    layout: Layout,
    virt: Virtual,
    m: Vec<f64>,
    ra: Vec<Col>,
    tt: Vec<Col>,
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
    /// H = re + i im (12x12 each), TT scaled
    re: Vec<f64>,
    im: Vec<f64>,
    vals: [Vec<f64>; 3],
    /// reduced vectors: RA 12x12 and P 6x6 (M-orthonormal), TT real and imaginary parts
    vecs: [Vec<f64>; 4],
    order: Vec<Reduced>,
}

impl StructuredSolver {
    pub fn new(l: &Layout) -> Self {
        StructuredSolver {
            layout: l.clone(),
            virt: Virtual::new(l),
            m: vec![0.0; l.n_dof()],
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
            vals: [vec![0.0; 12], vec![0.0; 12], vec![0.0; 6]],
            vecs: [vec![0.0; 144], vec![0.0; 36], vec![0.0; 144], vec![0.0; 144]],
            order: Vec::with_capacity(30),
        }
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// [`StructuredSolver::solve`] into newly allocated outputs.
    pub fn modes(&mut self, x: &[f64], vectors: bool) -> Result<StructuredModes, SolveError> {
        let n = self.layout.n_dof();
        let (mut vals, mut types) = (vec![0.0; n], vec![0u8; n]);
        let mut shapes = vectors.then(|| vec![0.0; n * n]);
        self.solve(x, &mut vals, &mut types, shapes.as_deref_mut())?;
        Ok(StructuredModes { eigenvalues: vals, shapes, types })
    }

    /// Eigenvalues (ascending) and types of the tuned gear `x` into `vals` and
    /// `types` (n each), and with `shapes` (n*n) the M-orthonormal modes.
    pub fn solve(&mut self, x: &[f64], vals: &mut [f64], types: &mut [u8], mut shapes: Option<&mut [f64]>) -> Result<(), SolveError> {
        let l = &self.layout;
        let n = l.n_dof();
        l.check(x)?;
        // the couplings are checked by `fill`, on the virtual gear's elements
        if let Some(why) = parameter_reason(l, x) {
            return Err(SolveError::InvalidInput(format!("the structured solver {why}; use method=\"full\"")));
        }
        if vals.len() != n || types.len() != n || shapes.as_ref().is_some_and(|s| s.len() != n * n) {
            return Err(SolveError::InvalidInput(format!("vals, types, shapes: expected lengths {n}, {n}, {}", n * n)));
        }
        let p = l.planets;
        let vectors = shapes.is_some();
        self.virt.fill(l, x)?;
        mass_diagonal(l, x, &mut self.m);

        if vectors {
            self.solve_each(p)?;
        } else {
            self.solve_values(p)?;
        }
        let l = &self.layout;

        // one zero threshold over the whole spectrum, as the full solve does
        let counts = [12, 12, if p > 3 { 6 } else { 0 }];
        let big = (0..3).flat_map(|t| self.vals[t][..counts[t]].iter()).fold(0.0f64, |a, v| a.max(v.abs()));
        let tol = ZERO_TOL * big;
        for (t, &count) in counts.iter().enumerate() {
            for v in &mut self.vals[t][..count] {
                if v.abs() <= tol {
                    *v = 0.0;
                }
            }
        }
        // order by (value, type), ties in problem order: a merge of the three ascending
        // lists (finite, and the threshold keeps them ascending); expanded below to
        // (value, type, pattern)
        self.order.clear();
        let mut next = [0usize; 3];
        for _ in 0..counts.iter().sum::<usize>() {
            let mut pick: Option<(f64, usize)> = None;
            for t in 0..3 {
                if next[t] < counts[t] {
                    let v = self.vals[t][next[t]];
                    if pick.is_none_or(|(best, _)| v < best) {
                        pick = Some((v, t));
                    }
                }
            }
            let (value, t) = pick.expect("one list has entries left");
            self.order.push(Reduced { value, ty: t as u8, j: next[t] });
            next[t] += 1;
        }

        let alpha: Vec<f64> = if vectors { (0..p).map(|i| x[l.planet_angle(i)]).collect() } else { Vec::new() };
        let pats = if vectors { patterns(&alpha) } else { Vec::new() };
        if let Some(q) = shapes.as_deref_mut() {
            q.fill(0.0);
        }
        let mut out = 0;
        let mut g = 0;
        while g < self.order.len() {
            let head = self.order[g];
            let mut end = g + 1;
            while end < self.order.len() && self.order[end].value == head.value && self.order[end].ty == head.ty {
                end += 1;
            }
            // every planet-mode eigenvalue stands for the patterns 3..p; equal ones interleave by pattern
            let (copies, patterns_of) = match head.ty {
                RA => (1, 0..1),
                TT => (2, 0..1),
                _ => (1, 3..p),
            };
            for w in patterns_of {
                for r in &self.order[g..end] {
                    for c in 0..copies {
                        vals[out] = r.value;
                        types[out] = r.ty;
                        if let Some(q) = shapes.as_deref_mut() {
                            self.expand(r, w, c, &pats, &mut q[out * n..(out + 1) * n]);
                        }
                        out += 1;
                    }
                }
            }
            g = end;
        }
        debug_assert_eq!(out, n);
        Ok(())
    }

    /// The reduced matrices: RA K and M (`ka`, `mr`), planet K (`kp`; its M is that
    /// of planet 1) and TT's Hermitian form (`re`, `im`, scaled); returns TT's M^-1/2.
    fn build(&mut self) -> Result<[f64; 24], SolveError> {
        self.virt.reduce(&self.m, &self.ra, &mut self.ka, &mut self.mr);
        // planet modes: K_1 and M_1 directly (sum_i w_i^2 K_i = K_1 for a unit pattern of a tuned gear)
        for a in 0..6 {
            for b in 0..6 {
                self.kp[b * 6 + a] = self.virt.planets.planet[0][(a, b)];
            }
        }
        Ok(self.virt.tt_hermitian(&self.m, &self.tt, &mut self.re, &mut self.im))
    }

    /// The three reduced problems with vectors, each solved alone.
    fn solve_each(&mut self, p: usize) -> Result<(), SolveError> {
        let scale = self.build()?;
        solve_scaled(&self.ka, &self.mr, &mut self.ws_ra, &mut self.vals[0], Some(&mut self.vecs[0][..]))?;
        // translational-tilting: 24x24 real = 12x12 Hermitian
        let [_, _, vr, vi] = &mut self.vecs;
        hermitian_tt(&scale, &self.re, &self.im, &mut self.herm, &mut self.vals[1], Some((&mut vr[..], &mut vi[..])))?;
        if p > 3 {
            solve_scaled(&self.kp, &self.m[Layout::body_dofs(FIRST_PLANET)], &mut self.ws_p, &mut self.vals[2], Some(&mut self.vecs[1][..]))?;
        }
        Ok(())
    }

    /// The three reduced problems, eigenvalues only: the RA, TT and planet matrices
    /// reduced to tridiagonal form ([`HermEigen::reduce`]), then RA and planet (one
    /// tridiagonal of two uncoupled blocks) and TT in one interleaved root-free QL/QR
    /// run ([`sterf_pair`]), so that their dependency chains overlap.
    fn solve_values(&mut self, p: usize) -> Result<(), SolveError> {
        let nonfinite = || SolveError::NonFinite { what: "a reduced stiffness matrix".into() };
        let unconverged = || SolveError::Eigen("the structured QL/QR iteration did not converge".into());
        self.build()?;
        scale_by_masses(&mut self.ka, &self.mr);
        scale_by_masses(&mut self.kp, &self.m[Layout::body_dofs(FIRST_PLANET)]);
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
        let parts: [(&[f64], f64); 3] = [(&self.td[..12], s_ra), (dt, s_tt), (&self.td[12..len], s_p)];
        for (t, (d, sigma)) in parts.into_iter().enumerate() {
            let v = &mut self.vals[t][..d.len()];
            for (x, &y) in v.iter_mut().zip(d) {
                *x = y / sigma;
            }
            v.sort_by(f64::total_cmp);
            check_stable(v)?;
        }
        Ok(())
    }

    /// Full mode of the reduced eigenvector `r` (planet pattern `w`, TT copy `c`) into `col` (zeroed).
    fn expand(&self, r: &Reduced, w: usize, c: usize, pats: &[Vec<f64>], col: &mut [f64]) {
        let p = self.layout.planets;
        let j = r.j;
        let mut put = |cols: &[Col], u: &dyn Fn(usize) -> f64| {
            for (k, cc) in cols.iter().enumerate() {
                let uc = u(k);
                match *cc {
                    Col::Central { body, dof } => col[Layout::dof(body, dof)] += uc,
                    Col::Planet { pattern, dof } => {
                        for i in 0..p {
                            col[Layout::dof(Layout::planet_body(i), dof)] += pats[pattern][i] * uc;
                        }
                    }
                }
            }
        };
        match r.ty {
            RA => put(&self.ra, &|k| self.vecs[0][j * 12 + k]),
            TT => {
                // copy 0: [Re z; Im z]; copy 1, its quarter turn: [-Im z; Re z]
                let (zr, zi) = (&self.vecs[2][j * 12..(j + 1) * 12], &self.vecs[3][j * 12..(j + 1) * 12]);
                put(&self.tt, &|k| match (c, k < 12) {
                    (0, true) => zr[k],
                    (0, false) => zi[k - 12],
                    (_, true) => -zi[k],
                    (_, false) => zr[k - 12],
                })
            }
            _ => {
                let u = &self.vecs[1][j * DOFS..(j + 1) * DOFS];
                for i in 0..p {
                    for d in 0..DOFS {
                        col[Layout::dof(Layout::planet_body(i), d)] = pats[w][i] * u[d];
                    }
                }
            }
        }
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
/// reduced matrix ([`Virtual::tt_hermitian`]; `s`: M^-1/2 of its columns).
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

/// One-off structured solve (allocates a [`StructuredSolver`]).
pub fn solve_structured(l: &Layout, x: &[f64], vectors: bool) -> Result<StructuredModes, SolveError> {
    StructuredSolver::new(l).modes(x, vectors)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The TT matrix in `tt_columns` has the form [[A, -B], [B, A]] to rounding, for
    /// any planet count and for mistuned-free gears with unequal central members.
    #[test]
    fn tt_matrix_is_rotation_paired() {
        for p in 3..=12 {
            let rs = if p <= 6 { 0.024 } else { 1.15 * 0.016 * (1.0 / (PI / p as f64).sin() - 1.0) };
            let (l, mut x) = crate::model::example_gear(p, rs);
            // a tuned variant: all planets' fields and meshes scaled alike, and a turned carrier
            for i in 0..p {
                x[l.sun_mesh(i, MeshField::Stiffness)] *= 1.3;
                x[l.planet_angle(i)] += 0.2;
            }
            assert!(not_tuned_reason(&l, &x).is_none(), "p={p}");
            let mut st = StructuredSolver::new(&l);
            st.virt.fill(&l, &x).unwrap();
            mass_diagonal(&l, &x, &mut st.m);
            let (r, h) = (24, 12);
            let mut kr = vec![0.0; r * r];
            let mut mr = vec![0.0; r];
            st.virt.reduce(&st.m, &st.tt, &mut kr, &mut mr);
            let (mut big, mut off) = (0.0f64, 0.0f64);
            for j in 0..h {
                for i in 0..h {
                    let a = |i: usize, j: usize| kr[j * r + i] / (mr[i] * mr[j]).sqrt();
                    let (a11, a22, a21, a12) = (a(i, j), a(i + h, j + h), a(i + h, j), a(i, j + h));
                    big = big.max(a11.abs()).max(a21.abs());
                    off = off.max((a11 - a22).abs()).max((a21 + a12).abs());
                }
            }
            assert!(off <= 1e-12 * big, "p={p}: relative departure {:e}", off / big);
            // and tt_hermitian is its first block column
            let (mut re, mut im) = (vec![0.0; h * h], vec![0.0; h * h]);
            let s = st.virt.tt_hermitian(&st.m, &st.tt, &mut re, &mut im);
            for j in 0..h {
                for i in j..h {
                    assert!((re[j * h + i] - kr[j * r + i] * s[i] * s[j]).abs() <= 1e-15 * big);
                    assert!((im[j * h + i] - kr[j * r + i + h] * s[i + h] * s[j]).abs() <= 1e-15 * big);
                }
            }
        }
    }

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
