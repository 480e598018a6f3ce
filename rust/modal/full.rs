//! One gear, assembled and solved: the per-sample path shared by single solves and batches.

use crate::model::assembly::{assemble_with, BlockMatrix};
use crate::model::elements::Element;
use crate::linalg::eigen::{solve_in_place, solve_in_place_pair, EigenWorkspace};
use crate::error::SolveError;
use crate::model::{mass_diagonal, Layout};

/// Reusable buffers for full solves of gears of one layout (one per thread).
pub struct FullSolver {
    layout: Layout,
    k: BlockMatrix,
    m: Vec<f64>,
    m_inv_sqrt: Vec<f64>,
    ws: EigenWorkspace,
}

impl FullSolver {
    pub fn new(layout: &Layout, vectors: bool) -> Self {
        let n = layout.n_dof();
        FullSolver {
            layout: layout.clone(),
            k: BlockMatrix::zeros(layout.planets),
            m: vec![0.0; n],
            m_inv_sqrt: vec![0.0; n],
            ws: EigenWorkspace::new(n, vectors),
        }
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The K blocks of the last solve.
    pub fn stiffness(&self) -> &BlockMatrix {
        &self.k
    }

    /// The diagonal masses M of the last solve (n).
    pub fn masses(&self) -> &[f64] {
        &self.m
    }

    /// Assemble and solve gear `x`: ascending eigenvalues into `vals` (n) and, if
    /// given, M-orthonormal modes into `vecs` (n*n column-major).
    pub fn solve(&mut self, x: &[f64], vals: &mut [f64], vecs: Option<&mut [f64]>) -> Result<(), SolveError> {
        self.solve_with(x, &[], vals, vecs)
    }

    /// [`FullSolver::solve`] of gear `x` plus the `extra` elements (`assemble_with`).
    pub fn solve_with(&mut self, x: &[f64], extra: &[Element], vals: &mut [f64], vecs: Option<&mut [f64]>) -> Result<(), SolveError> {
        self.prepare(x, extra)?;
        solve_in_place(&self.m_inv_sqrt, &mut self.ws, vals, vecs)
    }

    /// [`FullSolver::solve`] of gear `x` (into `vals`, `vecs`) and of gear `y` (same
    /// layout, with `other`, into `vals_y`, `vecs_y`), the two QL/QR iterations
    /// interleaved ([`solve_in_place_pair`]); bit-identical to two `solve` calls.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_pair(&mut self, x: &[f64], vals: &mut [f64], vecs: Option<&mut [f64]>, other: &mut FullSolver, y: &[f64], vals_y: &mut [f64], vecs_y: Option<&mut [f64]>) -> [Result<(), SolveError>; 2] {
        match (self.prepare(x, &[]), other.prepare(y, &[])) {
            (Ok(()), Ok(())) => solve_in_place_pair((&self.m_inv_sqrt, &mut self.ws, vals, vecs), (&other.m_inv_sqrt, &mut other.ws, vals_y, vecs_y)),
            (a, b) => [
                a.and_then(|_| solve_in_place(&self.m_inv_sqrt, &mut self.ws, vals, vecs)),
                b.and_then(|_| solve_in_place(&other.m_inv_sqrt, &mut other.ws, vals_y, vecs_y)),
            ],
        }
    }

    /// Checks `x`, assembles K (with `extra`) and M, and writes the scaled matrix (K
    /// symmetric and M diagonal by construction: `model::assembly`).
    fn prepare(&mut self, x: &[f64], extra: &[Element]) -> Result<(), SolveError> {
        self.layout.check(x)?;
        assemble_with(&self.layout, x, extra, &mut self.k)?;
        mass_diagonal(&self.layout, x, &mut self.m);
        for (s, &m) in self.m_inv_sqrt.iter_mut().zip(&self.m) {
            *s = 1.0 / m.sqrt();
        }
        // only the lower triangle (what the solvers read); this workspace receives
        // nothing else, so its structural zeros stay zero
        self.k.write_scaled_lower(&self.m_inv_sqrt, self.ws.scaled_mut());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::assembly::tests::sample_gear;

    #[test]
    fn table2_four_planets() {
        let (l, x) = sample_gear(4);
        let mut s = FullSolver::new(&l, false);
        let mut vals = vec![0.0; l.n_dof()];
        s.solve(&x, &mut vals, None).unwrap();
        let f: Vec<f64> = vals.iter().map(|v| v.sqrt() / (2.0 * std::f64::consts::PI)).collect();
        let table2 = [953.0, 3120.0, 3120.0, 3251.0, 3743.0, 5426.0, 5426.0, 8177.0, 8537.0, 8537.0];
        for (a, b) in f.iter().zip(table2) {
            assert!((a - b).abs() / b < 1e-3, "{a} vs {b}");
        }
    }

    #[test]
    fn structured_equals_full() {
        for p in [3, 4, 5, 8] {
            let (l, x) = sample_gear(p);
            let mut s = FullSolver::new(&l, false);
            let mut vals = vec![0.0; l.n_dof()];
            s.solve(&x, &mut vals, None).unwrap();
            let st = crate::modal::structured::solve_structured(&l, &x, false).unwrap();
            // a dense solve resolves eigenvalues to about eps * max|lambda| (absolute)
            let top = vals[vals.len() - 1];
            for (a, b) in vals.iter().zip(&st.eigenvalues) {
                assert!((a - b).abs() <= 1e-10 * a.abs() + 1e-13 * top, "p={p}: {a} vs {b}");
            }
            let count = |t| st.types.iter().filter(|&&x| x == t).count();
            assert_eq!((count(crate::modal::structured::RA), count(crate::modal::structured::TT), count(crate::modal::structured::PLANET)), (12, 24, 6 * (p - 3)));
        }
    }

    #[test]
    fn bad_parameters_are_errors_not_panics() {
        let (l, mut x) = sample_gear(3);
        x[l.body(crate::model::SUN, crate::model::BodyField::Mass)] = f64::NAN;
        let mut s = FullSolver::new(&l, false);
        let mut vals = vec![0.0; l.n_dof()];
        assert!(s.solve(&x, &mut vals, None).is_err());
        assert!(s.solve(&x[1..], &mut vals, None).is_err());
    }
}
