//! Small dense complex Hermitian eigensolver, for the translational-tilting
//! problem of tuned gears.
//!
//! In the rotation-paired basis of `structured.rs` the real 24x24 TT matrix is
//! `[[A, -B], [B, A]]` (A symmetric, B antisymmetric), the real form of the
//! Hermitian `H = A + iB`. Each eigenvalue of H is one (double) TT eigenvalue, and
//! an eigenvector `z` of H gives the pair `[Re z; Im z]`, `[-Im z; Re z]`. Solving
//! the 12x12 H instead of the 24x24 real matrix does a quarter of the QL/QR work.
//!
//! Unblocked LAPACK algorithms (the matrices are tiny): `zhetd2` (lower) reduces H
//! to a real symmetric tridiagonal T = Q^H H Q (each reflector chosen so that the
//! subdiagonal is real), the real QL/QR of [`crate::tridiag`] diagonalizes T, and
//! the eigenvectors are Q times the real eigenvectors of T.

use crate::tridiag::{tridiagonal_eigen, NotConverged, TriVectors};
use nalgebra::Complex;

type C = Complex<f64>;

/// Buffers for n x n Hermitian problems (allocation-free once built).
pub struct HermEigen {
    n: usize,
    /// working copy, column-major n*n; the reflectors end up below the subdiagonal
    a: Vec<C>,
    d: Vec<f64>,
    e: Vec<f64>,
    tau: Vec<C>,
    w: Vec<C>,
    /// eigenvectors of T
    z: TriVectors,
    /// Q, n*n complex
    q: Vec<C>,
    perm: Vec<usize>,
}

impl HermEigen {
    pub fn new(n: usize) -> Self {
        HermEigen {
            n,
            a: vec![C::new(0.0, 0.0); n * n],
            d: vec![0.0; n],
            e: vec![0.0; n],
            tau: vec![C::new(0.0, 0.0); n],
            w: vec![C::new(0.0, 0.0); n],
            z: TriVectors::new(n),
            q: vec![C::new(0.0, 0.0); n * n],
            perm: vec![0; n],
        }
    }

    /// Eigenvalues (ascending) of `H = re + i im` (n*n column-major each, only the
    /// lower triangle read; `re` symmetric, `im` antisymmetric) into `vals`, and with
    /// `vecs = Some((vr, vi))` the orthonormal eigenvectors, column j for `vals[j]`,
    /// real and imaginary parts (n*n each). Entries must be finite.
    pub fn solve(&mut self, re: &[f64], im: &[f64], vals: &mut [f64], vecs: Option<(&mut [f64], &mut [f64])>) -> Result<(), NotConverged> {
        let n = self.n;
        assert!(re.len() == n * n && im.len() == n * n && vals.len() == n);
        if n == 0 {
            return Ok(());
        }
        for j in 0..n {
            for i in j..n {
                self.a[j * n + i] = C::new(re[j * n + i], im[j * n + i]);
            }
        }
        self.tridiagonalize();
        tridiagonal_eigen(&mut self.d, &mut self.e, vecs.is_some().then_some(&mut self.z))?;
        let d = &self.d;
        for (i, p) in self.perm.iter_mut().enumerate() {
            *p = i;
        }
        self.perm.sort_by(|&x, &y| d[x].total_cmp(&d[y]));
        for (v, &p) in vals.iter_mut().zip(&self.perm) {
            *v = d[p];
        }
        if let Some((vr, vi)) = vecs {
            assert!(vr.len() == n * n && vi.len() == n * n);
            self.form_q();
            // column j of the output = Q z_p
            for (j, &p) in self.perm.iter().enumerate() {
                let zc = self.z.column(p);
                for i in 0..n {
                    let mut s = C::new(0.0, 0.0);
                    for (k, &zk) in zc.iter().enumerate() {
                        s += self.q[k * n + i] * zk;
                    }
                    vr[j * n + i] = s.re;
                    vi[j * n + i] = s.im;
                }
            }
        }
        Ok(())
    }

    /// `zhetd2` with uplo = 'L': d, e (real), reflector k in a[k+2.., k], tau[k].
    fn tridiagonalize(&mut self) {
        let n = self.n;
        let a = &mut self.a;
        for k in 0..n.saturating_sub(1) {
            // zlarfg on x = a[k+1.., k]: H^H x = (beta, 0, ..), beta real
            let alpha = a[k * n + k + 1];
            let xnorm = a[k * n + k + 2..(k + 1) * n].iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
            let tau = if xnorm == 0.0 && alpha.im == 0.0 {
                self.e[k] = alpha.re;
                C::new(0.0, 0.0)
            } else {
                let beta = -(alpha.re.hypot(alpha.im).hypot(xnorm)).copysign(alpha.re);
                let scale = C::new(1.0, 0.0) / (alpha - beta);
                for v in a[k * n + k + 2..(k + 1) * n].iter_mut() {
                    *v *= scale;
                }
                self.e[k] = beta;
                C::new((beta - alpha.re) / beta, -alpha.im / beta)
            };
            self.tau[k] = tau;
            let m = n - k - 1;
            if tau != C::new(0.0, 0.0) {
                a[k * n + k + 1] = C::new(1.0, 0.0);
                let (head, rest) = a.split_at_mut((k + 1) * n);
                let v = &head[k * n + k + 1..(k + 1) * n];
                // w = tau A22 v (A22 Hermitian, lower triangle stored)
                let w = &mut self.w[..m];
                w.fill(C::new(0.0, 0.0));
                for j in 0..m {
                    let col = &rest[j * n + k + 1..(j + 1) * n];
                    let vj = v[j];
                    let mut acc = C::new(0.0, 0.0);
                    w[j] += col[j].re * vj;
                    for i in j + 1..m {
                        w[i] += col[i] * vj;
                        acc += col[i].conj() * v[i];
                    }
                    w[j] += acc;
                }
                for wi in w.iter_mut() {
                    *wi *= tau;
                }
                // w += alpha v with alpha = -tau (w^H v) / 2
                let wv: C = w.iter().zip(v).map(|(wi, vi)| wi.conj() * vi).sum();
                let alpha = -0.5 * tau * wv;
                for (wi, &vi) in w.iter_mut().zip(v) {
                    *wi += alpha * vi;
                }
                // A22 -= v w^H + w v^H (lower triangle)
                for j in 0..m {
                    let col = &mut rest[j * n + k + 1..(j + 1) * n];
                    let (wj, vj) = (w[j].conj(), v[j].conj());
                    for i in j..m {
                        col[i] -= v[i] * wj + w[i] * vj;
                    }
                    col[j].im = 0.0;
                }
            } else {
                let c = &mut a[(k + 1) * n + k + 1];
                c.im = 0.0;
            }
            self.d[k] = a[k * n + k].re;
        }
        self.d[n - 1] = a[(n - 1) * n + n - 1].re;
    }

    /// Q = H(0) H(1) ... H(n-2) (`zung2l`-free form: Q e_0 = e_0, backward accumulation).
    fn form_q(&mut self) {
        let n = self.n;
        let q = &mut self.q;
        q.fill(C::new(0.0, 0.0));
        for i in 0..n {
            q[i * n + i] = C::new(1.0, 0.0);
        }
        for k in (0..n.saturating_sub(1)).rev() {
            let t = self.tau[k];
            if t == C::new(0.0, 0.0) {
                continue;
            }
            // H(k) = I - tau v v^H on rows k+1.., v = [1, a[k+2.., k]]; apply to columns k+1..
            let v = &self.a[k * n + k + 1..(k + 1) * n];
            for j in k + 1..n {
                let col = &mut q[j * n + k + 1..(j + 1) * n];
                let mut s = col[0];
                for (c, vi) in col[1..].iter().zip(&v[1..]) {
                    s += vi.conj() * c;
                }
                let h = -t * s;
                col[0] += h;
                for (c, vi) in col[1..].iter_mut().zip(&v[1..]) {
                    *c += h * vi;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tridiag::tests::Lcg;
    use crate::tridiag::SymEigen;

    /// Random Hermitian A + iB graded by `scale(i) scale(j)`.
    fn random_hermitian(n: usize, seed: u64, graded: bool) -> (Vec<f64>, Vec<f64>) {
        let mut r = Lcg(seed);
        let scale = |i: usize| if graded { 10f64.powf((i % 5) as f64) } else { 1.0 };
        let (mut a, mut b) = (vec![0.0; n * n], vec![0.0; n * n]);
        for j in 0..n {
            for i in j..n {
                let g = scale(i) * scale(j);
                let (x, y) = ((r.next() - 0.5) * g, if i == j { 0.0 } else { (r.next() - 0.5) * g });
                a[j * n + i] = x;
                a[i * n + j] = x;
                b[j * n + i] = y;
                b[i * n + j] = -y;
            }
        }
        (a, b)
    }

    #[test]
    fn matches_the_real_doubled_form() {
        for (n, seed) in [(1, 1), (2, 2), (3, 3), (6, 4), (12, 5), (12, 6), (20, 7)] {
            for graded in [false, true] {
                let (a, b) = random_hermitian(n, seed, graded);
                // real form [[A, -B], [B, A]]: every eigenvalue of H twice
                let r = 2 * n;
                let mut m = vec![0.0; r * r];
                for j in 0..n {
                    for i in 0..n {
                        m[j * r + i] = a[j * n + i];
                        m[(j + n) * r + i + n] = a[j * n + i];
                        m[(j + n) * r + i] = -b[j * n + i];
                        m[j * r + i + n] = b[j * n + i];
                    }
                }
                let mut full = vec![0.0; r];
                SymEigen::new(r, false).solve(&m, &mut full, None).unwrap();
                let big = full.iter().fold(0.0f64, |x, v| x.max(v.abs()));
                let mut h = HermEigen::new(n);
                let (mut vals, mut vr, mut vi) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n * n]);
                h.solve(&a, &b, &mut vals, Some((&mut vr, &mut vi))).unwrap();
                let mut only = vec![0.0; n];
                h.solve(&a, &b, &mut only, None).unwrap();
                // values only run the root-free iteration (crate::sterf): equal to rounding
                for (x, y) in vals.iter().zip(&only) {
                    assert!((x - y).abs() <= 1e-14 * r as f64 * big, "n={n} graded={graded}: values-only {y} vs {x}");
                }
                for j in 0..n {
                    for c in [2 * j, 2 * j + 1] {
                        assert!((vals[j] - full[c]).abs() <= 1e-14 * r as f64 * big, "n={n} graded={graded} j={j}: {} vs {}", vals[j], full[c]);
                    }
                }
                // H z = lambda z and Z^H Z = I
                for j in 0..n {
                    for i in 0..n {
                        let mut hz = C::new(0.0, 0.0);
                        for k in 0..n {
                            hz += C::new(a[k * n + i], b[k * n + i]) * C::new(vr[j * n + k], vi[j * n + k]);
                        }
                        let res = hz - C::new(vr[j * n + i], vi[j * n + i]) * vals[j];
                        assert!(res.norm() <= 1e-13 * n as f64 * big, "n={n} residual {}", res.norm());
                    }
                    for l in 0..n {
                        let dot: C = (0..n).map(|k| C::new(vr[l * n + k], -vi[l * n + k]) * C::new(vr[j * n + k], vi[j * n + k])).sum();
                        let want = if l == j { 1.0 } else { 0.0 };
                        assert!((dot - want).norm() < 1e-12, "n={n} Z^H Z [{l},{j}] = {dot}");
                    }
                }
            }
        }
    }
}
