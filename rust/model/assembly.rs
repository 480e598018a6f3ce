//! Sparse-block assembly of K from the elements: each adds `k a a^T` into the
//! 6x6 blocks of its one or two bodies.
//!
//! Structure of K (Eq. 18): central members couple to each other only through
//! the planets, so K has a block-diagonal central part (3 blocks), a 6x6
//! coupling block per (central member, planet), and a block-diagonal planet part.

use crate::model::elements::{for_each_element, Element};
use crate::model::Layout;
use nalgebra::{Matrix6, Vector6};

#[derive(Clone, Debug)]
pub struct BlockMatrix {
    /// K_s, K_r, K_c
    pub central: [Matrix6<f64>; 3],
    /// coupling[i][h] = K_{h,i}: rows central member h, columns planet i
    pub coupling: Vec<[Matrix6<f64>; 3]>,
    /// K_i
    pub planet: Vec<Matrix6<f64>>,
}

impl BlockMatrix {
    pub fn zeros(planets: usize) -> Self {
        BlockMatrix { central: [Matrix6::zeros(); 3], coupling: vec![[Matrix6::zeros(); 3]; planets], planet: vec![Matrix6::zeros(); planets] }
    }

    pub fn clear(&mut self) {
        self.central.iter_mut().for_each(|m| m.fill(0.0));
        self.coupling.iter_mut().flatten().for_each(|m| m.fill(0.0));
        self.planet.iter_mut().for_each(|m| m.fill(0.0));
    }

    pub fn planets(&self) -> usize {
        self.planet.len()
    }

    /// Block (row body, column body); None where K is structurally zero.
    pub fn block(&self, r: usize, c: usize) -> Option<Matrix6<f64>> {
        match (r < 3, c < 3) {
            (true, true) => (r == c).then(|| self.central[r]),
            (true, false) => Some(self.coupling[c - 3][r]),
            (false, true) => Some(self.coupling[r - 3][c].transpose()),
            (false, false) => (r == c).then(|| self.planet[r - 3]),
        }
    }

    /// Adds `k a a^T` of one element into the blocks of its bodies.
    #[inline(always)]
    pub(crate) fn add(&mut self, e: &Element) {
        let k = e.stiffness;
        if k == 0.0 {
            return;
        }
        // dense 6x6 outer products with constant bounds: the compiler unrolls and
        // vectorizes them, which beats skipping the zeros (data-dependent loops)
        let (a, b) = (e.row_a.as_slice(), e.row_b.as_slice());
        let blk = if e.body_a < 3 { &mut self.central[e.body_a] } else { &mut self.planet[e.body_a - 3] };
        outer_into(blk, a, a, k);
        if let Some(body_b) = e.body_b {
            outer_into(&mut self.planet[body_b - 3], b, b, k);
            // elements with two bodies always join a central member (a) and a planet (b)
            outer_into(&mut self.coupling[body_b - 3][e.body_a], a, b, k);
        }
    }

    /// Writes the dense n x n matrix, column-major, into `out` (len n*n).
    pub fn write_dense(&self, out: &mut [f64]) {
        self.write_blocks::<false>(out, |_| 1.0);
    }

    /// Dense `D K D` with D = diag(s), column-major (assembly straight into the scaled
    /// matrix), each entry `(k_ij s_i) s_j`.
    pub fn write_scaled_dense(&self, s: &[f64], out: &mut [f64]) {
        assert_eq!(s.len(), 6 * (3 + self.planets()), "scale has the wrong size");
        self.write_blocks::<false>(out, |i| s[i]);
    }

    /// [`BlockMatrix::write_scaled_dense`] of the blocks on and below the diagonal only
    /// (what the eigen-solvers read), without zeroing: structural zeros and the blocks
    /// above are left as they are, so `out` must hold zeros there (a buffer that only
    /// ever receives this call for one layout: the batch engine's).
    pub fn write_scaled_lower(&self, s: &[f64], out: &mut [f64]) {
        assert_eq!(s.len(), 6 * (3 + self.planets()), "scale has the wrong size");
        self.write_blocks::<true>(out, |i| s[i]);
    }

    /// One pass over the blocks: entry (i, j) of K times `scale(i) scale(j)` into `out`
    /// (n*n column-major; structural zeros written as 0 unless LOWER, which also skips
    /// the blocks above the diagonal). A scale of 1.0 is exact.
    #[inline(always)]
    fn write_blocks<const LOWER: bool>(&self, out: &mut [f64], scale: impl Fn(usize) -> f64) {
        let nb = 3 + self.planets();
        let n = 6 * nb;
        assert_eq!(out.len(), n * n, "dense buffer has the wrong size");
        if !LOWER {
            out.fill(0.0);
        }
        for c in 0..nb {
            for r in 0..nb {
                // (block, transposed): below the central rows K holds the transposed coupling
                let (m, t) = match (r < 3, c < 3) {
                    (true, true) if r == c => (&self.central[r], false),
                    (true, false) if LOWER => continue,
                    (true, false) => (&self.coupling[c - 3][r], false),
                    (false, true) => (&self.coupling[r - 3][c], true),
                    (false, false) if r == c => (&self.planet[r - 3], false),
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
        let nb = 3 + self.planets();
        y.fill(0.0);
        for r in 0..nb {
            for c in 0..nb {
                if let Some(m) = self.block(r, c) {
                    let xv = Vector6::from_column_slice(&x[6 * c..6 * c + 6]);
                    let yv = m * xv;
                    for i in 0..6 {
                        y[6 * r + i] += yv[i];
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
pub fn assemble(layout: &Layout, x: &[f64], k: &mut BlockMatrix) {
    debug_assert_eq!(k.planets(), layout.planets);
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the feature was detected at run time.
        return unsafe { assemble_avx2(layout, x, k) };
    }
    assemble_any(layout, x, k)
}

/// The same code with 4-wide vectors. No FMA is enabled (Rust never contracts
/// a * b + c anyway), so both paths give bit-identical matrices.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn assemble_avx2(layout: &Layout, x: &[f64], k: &mut BlockMatrix) {
    assemble_any(layout, x, k)
}

#[inline(always)]
fn assemble_any(layout: &Layout, x: &[f64], k: &mut BlockMatrix) {
    k.clear();
    for_each_element(layout, x, |e| k.add(&e));
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::model::{mass_diagonal, Layout};

    /// The paper's example gear with `p` planets (flat parameters).
    pub(crate) fn sample_gear(p: usize) -> (Layout, Vec<f64>) {
        crate::model::example_gear(p, 0.024)
    }

    fn dense(l: &Layout, x: &[f64]) -> Vec<f64> {
        let mut k = BlockMatrix::zeros(l.planets);
        assemble(l, x, &mut k);
        let n = l.n_dof();
        let mut out = vec![0.0; n * n];
        k.write_dense(&mut out);
        out
    }

    #[test]
    fn vector_paths_are_bit_identical() {
        let (l, x) = sample_gear(5);
        let (mut fast, mut plain) = (BlockMatrix::zeros(5), BlockMatrix::zeros(5));
        assemble(&l, &x, &mut fast);
        assemble_any(&l, &x, &mut plain);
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
        assemble(&l, &x, &mut k);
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
        assemble(&l, &x, &mut k);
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
            let (frame, c) = if b < 3 {
                (Frame::FIXED, Vector3::new(0.0, 0.0, x[l.body(b, 4)]))
            } else {
                let d = x[l.body(0, 0)] + x[l.body(b, 0)];
                let f = Frame::turned(x[l.planet_angle(b - 3)]);
                (f, f.to_global(Vector3::new(d * x[0].tan(), -d, 0.0)) + Vector3::new(0.0, 0.0, x[l.body(b, 4)]))
            };
            let t = frame.to_local(t0 + w.cross(&c));
            let wl = frame.to_local(w);
            q[6 * b..6 * b + 6].copy_from_slice(&[wl.x, wl.y, wl.z, t.x, t.y, t.z]);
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
            x[l.body(3 + i, 4)] = 0.004 * i as f64; // planet mass centres off the datum
            x[l.sun_mesh(i, 2)] = 0.002;
        }
        let mut k = BlockMatrix::zeros(3);
        assemble(&l, &x, &mut k);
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
        assert_eq!(&m[0..6], &[5e-3, 5e-3, 10e-3, 0.3, 0.3, 0.3]);
        assert_eq!(&m[18..24], &[50e-6, 50e-6, 100e-6, 0.2, 0.2, 0.2]);
    }

    #[test]
    fn single_element_adds_k_a_at() {
        let (l, mut x) = sample_gear(1);
        // keep only the first sun-planet mesh
        for s in 0..l.len() {
            let name = &l.names()[s];
            if name.contains("bearings") && !name.ends_with("axial_position") || name.contains("tilt_stiffness") || name.starts_with("ring_mesh[0].stiffness") {
                x[s] = 0.0;
            }
        }
        let els = crate::model::elements::elements(&l, &x);
        let e = els.iter().find(|e| e.stiffness > 0.0 && e.tag == crate::model::elements::Tag::SunMesh { planet: 0 }).unwrap();
        let k = dense(&l, &x);
        let n = l.n_dof();
        let mut a = vec![0.0; n];
        a[..6].copy_from_slice(e.row_a.as_slice());
        a[18..24].copy_from_slice(e.row_b.as_slice());
        for i in 0..n {
            for j in 0..n {
                assert!((k[j * n + i] - e.stiffness * a[i] * a[j]).abs() < 1e-6);
            }
        }
    }
}
