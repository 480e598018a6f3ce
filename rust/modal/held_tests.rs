//! Held DOFs in both solvers: the constraint is the limit of ever stiffer springs, the
//! fast and accurate paths agree on the reduced problem, shapes vanish at held DOFs.

use crate::modal::factored::FactoredSolver;
use crate::modal::factored::tests::ring_held;
use crate::modal::full::FullSolver;
use crate::model::{mass_diagonal, BearingField, Held, Layout, CARRIER, RING};

fn ring_mask(l: &Layout) -> Held {
    let mut mask = vec![false; l.n_dof()];
    Layout::body_dofs(RING).for_each(|d| mask[d] = true);
    Held::from_mask(l, &mask).unwrap()
}

#[test]
fn held_ring_is_the_limit_of_stiff_bearings() {
    let (l, mut x) = ring_held();
    let held = ring_mask(&l);
    let c = FactoredSolver::with_held(&l, &held).modes(&x, false).unwrap();
    assert_eq!((c.eigenvalues.len(), c.n_zero), (l.n_dof() - 6, 0));
    let mut last = f64::INFINITY;
    for e in [9, 11, 13, 15, 17, 19] {
        let k = 10f64.powi(e);
        for b in 0..2 {
            for f in [BearingField::Radial, BearingField::Axial, BearingField::Tilt, BearingField::Torsional] {
                x[l.bearing(RING, b, f)] = k;
            }
        }
        let r = FactoredSolver::new(&l).modes(&x, false).unwrap();
        let err = c.eigenvalues.iter().zip(&r.eigenvalues).map(|(a, b)| ((a - b) / a).abs()).fold(0.0, f64::max);
        assert!(err < last, "1e{e}: {err:e} after {last:e}");
        last = err;
    }
    assert!(last < 1e-8, "{last:e}");
}

#[test]
fn both_paths_solve_the_free_block() {
    let (l, x) = ring_held();
    let mut mask = vec![false; l.n_dof()];
    for d in [Layout::dof(RING, 0), Layout::dof(RING, 5), Layout::dof(CARRIER, 2), Layout::dof(4, 3)] {
        mask[d] = true;
    }
    let held = Held::from_mask(&l, &mask).unwrap();
    let (n, nf) = (l.n_dof(), held.n_free());
    let acc = FactoredSolver::with_held(&l, &held).modes(&x, true).unwrap();
    let mut full = FullSolver::with_held(&l, true, &held);
    let (mut vals, mut vecs) = (vec![0.0; nf], vec![0.0; n * nf]);
    full.solve(&x, &mut vals, Some(&mut vecs)).unwrap();
    let top = vals[nf - 1];
    for (a, b) in acc.eigenvalues.iter().zip(&vals) {
        assert!((a - b).abs() <= 1e-12 * top, "{a} vs {b}");
    }
    let mut m = vec![0.0; n];
    mass_diagonal(&l, &x, &mut m);
    for q in [acc.shapes.as_ref().unwrap(), &vecs] {
        for j in 0..nf {
            let c = &q[j * n..(j + 1) * n];
            assert!((0..n).filter(|&d| mask[d]).all(|d| c[d] == 0.0));
            let norm: f64 = (0..n).map(|d| c[d] * c[d] * m[d]).sum();
            assert!((norm - 1.0).abs() < 1e-12, "{norm}");
        }
    }
    // a pair of solves is bit-identical to two single ones
    let mut other = FullSolver::with_held(&l, true, &held);
    let (mut va, mut qa, mut vb, mut qb) = (vec![0.0; nf], vec![0.0; n * nf], vec![0.0; nf], vec![0.0; n * nf]);
    let [a, b] = full.solve_pair(&x, &mut va, Some(&mut qa), &mut other, &x, &mut vb, Some(&mut qb));
    a.unwrap();
    b.unwrap();
    assert!(va == vals && vb == vals && qa == vecs && qb == vecs);
    // wrong output sizes are errors
    assert!(full.solve(&x, &mut vals, Some(&mut vec![0.0; n * n])).is_err());
    assert!(FactoredSolver::with_held(&l, &held).solve(&x, &mut vec![0.0; n], None, &mut vec![0.0; n]).is_err());
}
