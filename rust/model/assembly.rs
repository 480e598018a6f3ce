//! Sparse-block assembly of K from the elements: each adds `k a a^T` into the
//! 6x6 blocks of the bodies its [`Coupling`] names.
//!
//! Structure of K (Eq. 18): the gear's own elements couple central members to each
//! other only through the planets, so K has a central part (3 diagonal blocks, and
//! 3 central-central blocks that only extra elements fill), a 6x6 coupling block per
//! (central member, planet), and a block-diagonal planet part. A planet-planet
//! coupling has no block: [`BlockMatrix::add`] refuses it with a `SolveError`.
//!
//! Invariant (what the eigen-solvers assume): K is real and exactly symmetric. Each
//! diagonal block receives `k a a^T` (entries `(a_i a_j) k`, the same product either
//! way round), and a block below the diagonal is never stored: it is the transpose
//! of the one above. M is diagonal ([`crate::model::mass_diagonal`]).

use crate::error::SolveError;
use crate::model::elements::{for_each_element, Coupling, Element};
use crate::model::{Layout, FIRST_PLANET};
use nalgebra::{Matrix6, Vector6};

#[derive(Clone, Debug)]
pub struct BlockMatrix {
    /// K_s, K_r, K_c
    pub central: [Matrix6<f64>; 3],
    /// K_{s,r}, K_{s,c}, K_{r,c} (rows the first member): zero unless an extra
    /// element joins two central members
    pub central_pairs: [Matrix6<f64>; 3],
    /// coupling[i][h] = K_{h,i}: rows central member h, columns planet i
    pub coupling: Vec<[Matrix6<f64>; 3]>,
    /// K_i
    pub planet: Vec<Matrix6<f64>>,
}

/// Index into `central_pairs` of central members `h < g`.
const fn pair_index(h: usize, g: usize) -> usize {
    h + g - 1
}

impl BlockMatrix {
    pub fn zeros(planets: usize) -> Self {
        BlockMatrix { central: [Matrix6::zeros(); 3], central_pairs: [Matrix6::zeros(); 3], coupling: vec![[Matrix6::zeros(); 3]; planets], planet: vec![Matrix6::zeros(); planets] }
    }

    pub fn clear(&mut self) {
        self.central.iter_mut().chain(self.central_pairs.iter_mut()).for_each(|m| m.fill(0.0));
        self.coupling.iter_mut().flatten().for_each(|m| m.fill(0.0));
        self.planet.iter_mut().for_each(|m| m.fill(0.0));
    }

    pub fn planets(&self) -> usize {
        self.planet.len()
    }

    fn bodies(&self) -> usize {
        FIRST_PLANET + self.planets()
    }

    /// Block (row body, column body); None where K is structurally zero.
    pub fn block(&self, r: usize, c: usize) -> Option<Matrix6<f64>> {
        match (Layout::planet_of(r), Layout::planet_of(c)) {
            (None, None) if r == c => Some(self.central[r]),
            (None, None) if r < c => Some(self.central_pairs[pair_index(r, c)]),
            (None, None) => Some(self.central_pairs[pair_index(c, r)].transpose()),
            (None, Some(i)) => Some(self.coupling[i][r]),
            (Some(i), None) => Some(self.coupling[i][c].transpose()),
            (Some(i), Some(j)) => (i == j).then(|| self.planet[i]),
        }
    }

    fn diagonal_mut(&mut self, b: usize) -> &mut Matrix6<f64> {
        match Layout::planet_of(b) {
            None => &mut self.central[b],
            Some(i) => &mut self.planet[i],
        }
    }

    /// Adds `k a a^T` of one element into the blocks of its bodies. Refused (K left
    /// unchanged): a body out of range, a pair of one body twice, two planets.
    #[inline(always)]
    pub fn add(&mut self, e: &Element) -> Result<(), SolveError> {
        let coupling = e.coupling();
        let (first, second) = coupling.bodies();
        let nb = self.bodies();
        let refuse = |why: &str| Err(SolveError::InvalidInput(format!("element {}: {why} ({coupling:?}, {nb} bodies)", e.tag.name())));
        if first >= nb || second.is_some_and(|b| b >= nb) {
            return refuse("couples a body the gear does not have");
        }
        let k = e.stiffness;
        if k == 0.0 {
            return Ok(());
        }
        // dense 6x6 outer products with constant bounds: the compiler unrolls and
        // vectorizes them, which beats skipping the zeros (data-dependent loops)
        let (a, b) = (e.row_a.as_slice(), e.row_b.as_slice());
        match coupling {
            Coupling::Ground(body) => outer_into(self.diagonal_mut(body), a, a, k),
            Coupling::Pair(p, q) if p == q => return refuse("a pair must join two different bodies"),
            Coupling::Pair(p, q) => {
                // the off-diagonal block has rows the lower body: K_{pq} = k a b^T
                let ((lo, row_lo), (hi, row_hi)) = if p < q { ((p, a), (q, b)) } else { ((q, b), (p, a)) };
                let off = match (Layout::planet_of(lo), Layout::planet_of(hi)) {
                    (None, None) => &mut self.central_pairs[pair_index(lo, hi)],
                    (None, Some(i)) => &mut self.coupling[i][lo],
                    (Some(_), _) => return refuse("planet-planet couplings have no block in K"),
                };
                outer_into(off, row_lo, row_hi, k);
                outer_into(self.diagonal_mut(p), a, a, k);
                outer_into(self.diagonal_mut(q), b, b, k);
            }
        }
        Ok(())
    }

    /// Writes the dense n x n matrix, column-major, into `out` (len n*n).
    pub fn write_dense(&self, out: &mut [f64]) {
        self.write_blocks::<false>(out, |_| 1.0);
    }

    /// Dense `D K D` with D = diag(s), column-major (assembly straight into the scaled
    /// matrix), each entry `(k_ij s_i) s_j`.
    pub fn write_scaled_dense(&self, s: &[f64], out: &mut [f64]) {
        assert_eq!(s.len(), 6 * self.bodies(), "scale has the wrong size");
        self.write_blocks::<false>(out, |i| s[i]);
    }

    /// [`BlockMatrix::write_scaled_dense`] of the blocks on and below the diagonal only
    /// (what the eigen-solvers read), without zeroing: structural zeros and the blocks
    /// above are left as they are, so `out` must hold zeros there (a buffer that only
    /// ever receives this call for one layout: the batch engine's).
    pub fn write_scaled_lower(&self, s: &[f64], out: &mut [f64]) {
        assert_eq!(s.len(), 6 * self.bodies(), "scale has the wrong size");
        self.write_blocks::<true>(out, |i| s[i]);
    }

    /// One pass over the blocks: entry (i, j) of K times `scale(i) scale(j)` into `out`
    /// (n*n column-major; structural zeros written as 0 unless LOWER, which also skips
    /// the blocks above the diagonal). A scale of 1.0 is exact.
    #[inline(always)]
    fn write_blocks<const LOWER: bool>(&self, out: &mut [f64], scale: impl Fn(usize) -> f64) {
        let nb = self.bodies();
        let n = 6 * nb;
        assert_eq!(out.len(), n * n, "dense buffer has the wrong size");
        if !LOWER {
            out.fill(0.0);
        }
        for c in 0..nb {
            for r in 0..nb {
                // (block, transposed): below the diagonal K holds the transposed block above
                let (m, t) = match (Layout::planet_of(r), Layout::planet_of(c)) {
                    (None, None) if r == c => (&self.central[r], false),
                    _ if LOWER && r < c => continue,
                    (None, None) if r < c => (&self.central_pairs[pair_index(r, c)], false),
                    (None, None) => (&self.central_pairs[pair_index(c, r)], true),
                    (None, Some(i)) => (&self.coupling[i][r], false),
                    (Some(i), None) => (&self.coupling[i][c], true),
                    (Some(i), Some(j)) if i == j => (&self.planet[i], false),
                    _ => continue,
                };
                for j in 0..6 {
                    let sj = scale(6 * c + j);
                    for i in 0..6 {
                        let k = if t { m[(j, i)] } else { m[(i, j)] };
                        out[(6 * c + j) * n + 6 * r + i] = k * scale(6 * r + i) * sj;
                    }
                }
            }
        }
    }

    /// Symmetric product y = K x over the blocks (x, y of length n).
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        let nb = self.bodies();
        y.fill(0.0);
        for r in 0..nb {
            for c in 0..nb {
                if let Some(m) = self.block(r, c) {
                    let xv = Vector6::from_column_slice(&x[Layout::body_dofs(c)]);
                    let yv = m * xv;
                    for (yi, v) in y[Layout::body_dofs(r)].iter_mut().zip(yv.iter()) {
                        *yi += v;
                    }
                }
            }
        }
    }
}

/// m[(i, j)] += (a_i b_j) k: the same product in every entry, so zero rows add exact zeros.
#[inline(always)]
fn outer_into(m: &mut Matrix6<f64>, a: &[f64], b: &[f64], k: f64) {
    let a: &[f64; 6] = a.try_into().expect("6-vector");
    let m = m.as_mut_slice();
    for (j, &bj) in b.iter().enumerate().take(6) {
        if bj == 0.0 {
            continue; // most element rows have 2 or 3 non-zeros; a zero column adds nothing
        }
        let col = &mut m[6 * j..6 * j + 6];
        for i in 0..6 {
            col[i] += (a[i] * bj) * k;
        }
    }
}

/// Assembles K of the gear `x` (flat parameters of `layout`) into `k`.
pub fn assemble(layout: &Layout, x: &[f64], k: &mut BlockMatrix) -> Result<(), SolveError> {
    assemble_with(layout, x, &[], k)
}

/// [`assemble`] plus `extra` elements (given, not generated from `x`): the extension
/// point for a spring the gear's parameters do not describe. Each extra element must
/// have a finite stiffness >= 0 and finite rows and couple bodies K has blocks for
/// (ground or any pair but two planets); otherwise a `SolveError` naming it, and `k`
/// is not to be used.
pub fn assemble_with(layout: &Layout, x: &[f64], extra: &[Element], k: &mut BlockMatrix) -> Result<(), SolveError> {
    if k.planets() != layout.planets {
        return Err(SolveError::InvalidInput(format!("blocks: made for {} planets, the layout has {}", k.planets(), layout.planets)));
    }
    for e in extra {
        let finite = e.row_a.iter().chain(e.row_b.iter()).all(|v| v.is_finite());
        let stiffness_ok = e.stiffness.is_finite() && e.stiffness >= 0.0;
        if !stiffness_ok || !finite {
            return Err(SolveError::InvalidInput(format!("element {}: stiffness must be finite and >= 0 and rows finite, got k = {:?}", e.tag.name(), e.stiffness)));
        }
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the feature was detected at run time.
        return unsafe { assemble_avx2(layout, x, extra, k) };
    }
    assemble_any(layout, x, extra, k)
}

/// The same code with 4-wide vectors. No FMA is enabled (Rust never contracts
/// a * b + c anyway), so both paths give bit-identical matrices.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn assemble_avx2(layout: &Layout, x: &[f64], extra: &[Element], k: &mut BlockMatrix) -> Result<(), SolveError> {
    assemble_any(layout, x, extra, k)
}

#[inline(always)]
fn assemble_any(layout: &Layout, x: &[f64], extra: &[Element], k: &mut BlockMatrix) -> Result<(), SolveError> {
    k.clear();
    let mut status = Ok(());
    for_each_element(layout, x, |e| {
        if let Err(err) = k.add(&e) {
            status = Err(err);
        }
    });
    status?;
    extra.iter().try_for_each(|e| k.add(e))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::model::{mass_diagonal, BodyField, Layout, MeshField, SUN};

    /// The paper's example gear with `p` planets (flat parameters).
    pub(crate) fn sample_gear(p: usize) -> (Layout, Vec<f64>) {
        crate::model::example_gear(p, 0.024)
    }

    fn dense(l: &Layout, x: &[f64]) -> Vec<f64> {
        let mut k = BlockMatrix::zeros(l.planets);
        assemble(l, x, &mut k).unwrap();
        let n = l.n_dof();
        let mut out = vec![0.0; n * n];
        k.write_dense(&mut out);
        out
    }

    #[test]
    fn vector_paths_are_bit_identical() {
        let (l, x) = sample_gear(5);
        let (mut fast, mut plain) = (BlockMatrix::zeros(5), BlockMatrix::zeros(5));
        assemble(&l, &x, &mut fast).unwrap();
        assemble_any(&l, &x, &[], &mut plain).unwrap();
        let bits = |k: &BlockMatrix| {
            let mut d = vec![0.0; l.n_dof() * l.n_dof()];
            k.write_dense(&mut d);
            d.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(bits(&fast), bits(&plain));
    }

    #[test]
    fn scaled_dense_is_d_k_d() {
        let (l, x) = sample_gear(4);
        let n = l.n_dof();
        let mut k = BlockMatrix::zeros(4);
        assemble(&l, &x, &mut k).unwrap();
        let s: Vec<f64> = (0..n).map(|i| 0.5 + i as f64 * 0.01).collect();
        let (mut plain, mut scaled) = (vec![0.0; n * n], vec![0.0; n * n]);
        k.write_dense(&mut plain);
        k.write_scaled_dense(&s, &mut scaled);
        for j in 0..n {
            for i in 0..n {
                assert_eq!(scaled[j * n + i], plain[j * n + i] * s[i] * s[j]);
            }
        }
    }

    #[test]
    fn scaled_lower_is_the_lower_triangle_of_d_k_d() {
        let (l, x) = sample_gear(5);
        let n = l.n_dof();
        let mut k = BlockMatrix::zeros(5);
        assemble(&l, &x, &mut k).unwrap();
        let s: Vec<f64> = (0..n).map(|i| 0.5 + i as f64 * 0.01).collect();
        let mut full = vec![0.0; n * n];
        k.write_scaled_dense(&s, &mut full);
        // zeros on and below the diagonal, anything above: only the lower part is written
        let mut lower: Vec<f64> = (0..n * n).map(|q| if q % n < q / n { f64::NAN } else { 0.0 }).collect();
        for _ in 0..2 {
            k.write_scaled_lower(&s, &mut lower);
            for j in 0..n {
                for i in j..n {
                    assert_eq!(lower[j * n + i].to_bits(), full[j * n + i].to_bits(), "({i}, {j})");
                }
            }
        }
    }

    #[test]
    fn k_is_symmetric() {
        let (l, x) = sample_gear(4);
        let k = dense(&l, &x);
        let n = l.n_dof();
        let scale = k.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..n {
            for j in 0..n {
                assert!((k[i * n + j] - k[j * n + i]).abs() <= 1e-14 * scale);
            }
        }
    }

    /// Rigid motion of the whole set: body b gets t = w x C_b + t0, rotation w.
    fn rigid(l: &Layout, x: &[f64], t0: [f64; 3], w: [f64; 3]) -> Vec<f64> {
        use crate::model::kinematics::Frame;
        use nalgebra::Vector3;
        let (t0, w) = (Vector3::from(t0), Vector3::from(w));
        let mut q = vec![0.0; l.n_dof()];
        for b in 0..l.bodies() {
            let e = Vector3::new(0.0, 0.0, x[l.body(b, BodyField::MassCenter)]);
            let (frame, c) = match Layout::planet_of(b) {
                None => (Frame::fixed(), e),
                Some(i) => {
                    let d = x[l.body(SUN, BodyField::BaseRadius)] + x[l.body(b, BodyField::BaseRadius)];
                    let f = Frame::turned(x[l.planet_angle(i)]);
                    (f, f.to_global(Vector3::new(d * l.pressure_and_helix_angles(x).0.tan(), -d, 0.0)) + e)
                }
            };
            let t = frame.to_local(t0 + w.cross(&c));
            let wl = frame.to_local(w);
            q[Layout::body_dofs(b)].copy_from_slice(&[wl.x, wl.y, wl.z, t.x, t.y, t.z]);
        }
        q
    }

    #[test]
    fn rigid_motion_without_bearings_has_no_strain_energy() {
        let (_, x0) = sample_gear(3);
        let l = Layout::new(3, &[0; 6]).unwrap();
        // rebuild the gear without bearings: copy the non-bearing slots by name
        let (l0, _) = sample_gear(3);
        let names0 = l0.names();
        let mut x = vec![0.0; l.len()];
        for (slot, name) in l.names().iter().enumerate() {
            x[slot] = x0[names0.iter().position(|n| n == name).unwrap()];
        }
        for i in 0..3 {
            x[l.body(Layout::planet_body(i), BodyField::MassCenter)] = 0.004 * i as f64; // planet mass centres off the datum
            x[l.sun_mesh(i, MeshField::StiffnessCenter)] = 0.002;
        }
        let mut k = BlockMatrix::zeros(3);
        assemble(&l, &x, &mut k).unwrap();
        let n = l.n_dof();
        let mut kq = vec![0.0; n];
        let kmax = k.central.iter().map(|m| m.amax()).fold(0.0, f64::max);
        for (t0, w) in [([1e-3, 0.0, 0.0], [0.0; 3]), ([0.0, 2e-3, -1e-3], [0.0; 3]), ([0.0; 3], [0.0, 0.0, 1e-3]), ([0.0; 3], [1e-3, 0.0, 0.0]), ([0.0; 3], [0.0, -2e-3, 0.0])] {
            let q = rigid(&l, &x, t0, w);
            k.mul_vec(&q, &mut kq);
            let energy: f64 = q.iter().zip(&kq).map(|(a, b)| a * b).sum();
            let qn: f64 = q.iter().map(|v| v * v).sum();
            assert!(energy.abs() <= 1e-12 * kmax * qn, "rigid motion {t0:?} {w:?} strains the gear: {energy}");
        }
    }

    #[test]
    fn mass_diagonal_order() {
        let (l, x) = sample_gear(1);
        let mut m = vec![0.0; l.n_dof()];
        mass_diagonal(&l, &x, &mut m);
        assert_eq!(&m[Layout::body_dofs(SUN)], &[5e-3, 5e-3, 10e-3, 0.3, 0.3, 0.3]);
        assert_eq!(&m[Layout::body_dofs(Layout::planet_body(0))], &[50e-6, 50e-6, 100e-6, 0.2, 0.2, 0.2]);
    }

    #[test]
    fn single_element_adds_k_a_at() {
        let (l, mut x) = sample_gear(1);
        // keep only the first sun-planet mesh
        for (v, name) in x.iter_mut().zip(l.names()) {
            if name.contains("bearings") && !name.contains("axial_position") || name.contains("tilt_stiffness") || name.starts_with("ring_mesh.stiffness@") {
                *v = 0.0;
            }
        }
        let els = crate::model::elements::elements(&l, &x);
        let e = els.iter().find(|e| e.stiffness > 0.0 && e.tag == crate::model::elements::Tag::SunMesh { planet: 0 }).unwrap();
        let k = dense(&l, &x);
        let n = l.n_dof();
        let mut a = vec![0.0; n];
        assert_eq!(e.coupling(), crate::model::elements::Coupling::Pair(SUN, Layout::planet_body(0)));
        a[Layout::body_dofs(SUN)].copy_from_slice(e.row_a.as_slice());
        a[Layout::body_dofs(Layout::planet_body(0))].copy_from_slice(e.row_b.as_slice());
        for i in 0..n {
            for j in 0..n {
                assert!((k[j * n + i] - e.stiffness * a[i] * a[j]).abs() < 1e-6);
            }
        }
    }
}
