//! The extension point `assemble_with`: a spring the gear's parameters do not
//! describe (a bearing between the sun and the carrier, central-central), held
//! against dense references, and refused where it is not modelled.

use nalgebra::{DMatrix, SymmetricEigen, Vector3};

use crate::error::SolveError;
use crate::modal::full::FullSolver;
use crate::modal::structured::{not_tuned_reason, not_tuned_reason_with, StructuredSolver};
use crate::model::assembly::{assemble, assemble_with, BlockMatrix};
use crate::model::elements::{elements, Coupling, Element, Tag};
use crate::model::kinematics::{point_along, rotation_about, Frame};
use crate::model::{example_gear, mass_diagonal, BodyField, Layout, CARRIER, SUN};

/// A bearing between the sun and the carrier at axial position `z` (m): radial and
/// axial stiffness `kt` (N/m), tilt and torsion `kr` (N m/rad); deflection = sun minus
/// carrier. `pair` lists the bodies in the order the rows are given.
fn sun_carrier_bearing(l: &Layout, x: &[f64], z: f64, kt: f64, kr: f64, pair: (usize, usize)) -> Vec<Element> {
    const NAMES: [&str; 6] = ["sun_carrier.x", "sun_carrier.y", "sun_carrier.z", "sun_carrier.phi", "sun_carrier.theta", "sun_carrier.beta"];
    let rho = |b: usize| Vector3::new(0.0, 0.0, z - x[l.body(b, BodyField::MassCenter)]);
    (0..6)
        .map(|c| {
            let dir = [Vector3::x(), Vector3::y(), Vector3::z()][c % 3];
            let row = |b: usize| if c < 3 { point_along(Frame::fixed(), rho(b), dir) } else { rotation_about(Frame::fixed(), dir) };
            let (sun, carrier) = (row(SUN), -row(CARRIER));
            let (row_a, row_b) = if pair.0 == SUN { (sun, carrier) } else { (carrier, sun) };
            let stiffness = if c < 3 { kt } else { kr } * (1.0 + 0.1 * c as f64);
            Element { tag: Tag::Custom { name: NAMES[c], coupling: Coupling::Pair(pair.0, pair.1) }, stiffness, row_a, row_b }
        })
        .collect()
}

/// Dense `sum_e k_e a_e a_e^T` (n x n), `a_e` the element's rows placed at its bodies.
fn dense_reference(l: &Layout, els: &[Element]) -> DMatrix<f64> {
    let n = l.n_dof();
    let mut k = DMatrix::zeros(n, n);
    for e in els {
        let mut a = nalgebra::DVector::zeros(n);
        let (first, second) = e.coupling().bodies();
        a.rows_mut(Layout::dof(first, 0), 6).copy_from(&e.row_a);
        if let Some(b) = second {
            a.rows_mut(Layout::dof(b, 0), 6).copy_from(&e.row_b);
        }
        k += &a * a.transpose() * e.stiffness;
    }
    k
}

fn dense_blocks(l: &Layout, x: &[f64], extra: &[Element]) -> Result<DMatrix<f64>, SolveError> {
    let n = l.n_dof();
    let mut k = BlockMatrix::zeros(l.planets);
    assemble_with(l, x, extra, &mut k)?;
    let mut out = vec![0.0; n * n];
    k.write_dense(&mut out);
    Ok(DMatrix::from_column_slice(n, n, &out))
}

#[test]
fn central_central_element_assembles_as_the_dense_reference() {
    let (l, x) = example_gear(4, 0.024);
    for pair in [(SUN, CARRIER), (CARRIER, SUN)] {
        let extra = sun_carrier_bearing(&l, &x, 0.01, 2e8, 3e6, pair);
        let k = dense_blocks(&l, &x, &extra).unwrap();
        let mut all = elements(&l, &x);
        all.extend_from_slice(&extra);
        let want = dense_reference(&l, &all);
        let scale = want.amax();
        assert!((&k - &want).amax() <= 1e-13 * scale, "{pair:?}: {:e}", (&k - &want).amax() / scale);
        // the extra element does fill the sun-carrier block, and K stays exactly symmetric
        let block = k.view((Layout::dof(SUN, 0), Layout::dof(CARRIER, 0)), (6, 6));
        assert!(block.amax() > 1e-3 * 2e8);
        assert_eq!(k, k.transpose());
        // the block product agrees with the dense matrix
        let mut blocks = BlockMatrix::zeros(l.planets);
        assemble_with(&l, &x, &extra, &mut blocks).unwrap();
        let q: Vec<f64> = (0..l.n_dof()).map(|i| (0.37 * i as f64).sin()).collect();
        let mut kq = vec![0.0; l.n_dof()];
        blocks.mul_vec(&q, &mut kq);
        let dense_kq = &k * nalgebra::DVector::from_column_slice(&q);
        assert!((nalgebra::DVector::from_vec(kq) - dense_kq).amax() <= 1e-12 * scale);
    }
}

#[test]
fn full_solve_with_a_central_central_element_matches_a_dense_eigen_solve() {
    let (l, x) = example_gear(4, 0.024);
    let n = l.n_dof();
    let extra = sun_carrier_bearing(&l, &x, 0.01, 2e8, 3e6, (SUN, CARRIER));
    let mut all = elements(&l, &x);
    all.extend_from_slice(&extra);
    let k = dense_reference(&l, &all);
    let mut m = vec![0.0; n];
    mass_diagonal(&l, &x, &mut m);
    let s = nalgebra::DVector::from_iterator(n, m.iter().map(|v| 1.0 / v.sqrt()));
    let a = DMatrix::from_fn(n, n, |i, j| k[(i, j)] * s[i] * s[j]);
    let mut want: Vec<f64> = SymmetricEigen::new(a).eigenvalues.iter().copied().collect();
    want.sort_by(f64::total_cmp);

    let mut solver = FullSolver::new(&l, true);
    let (mut vals, mut vecs) = (vec![0.0; n], vec![0.0; n * n]);
    solver.solve_with(&x, &extra, &mut vals, Some(&mut vecs)).unwrap();
    let top = want[n - 1];
    for (i, (a, b)) in vals.iter().zip(&want).enumerate() {
        assert!((a - b).abs() <= 1e-10 * b.abs() + 1e-13 * top, "mode {i}: {a} vs {b}");
    }
    // each mode solves K q = lambda M q with the dense reference K
    for j in 0..n {
        let q = nalgebra::DVector::from_column_slice(&vecs[j * n..(j + 1) * n]);
        let resid = &k * &q - nalgebra::DVector::from_iterator(n, (0..n).map(|i| m[i] * q[i] * vals[j]));
        assert!(resid.amax() <= 1e-8 * top * q.amax() * m.iter().cloned().fold(0.0, f64::max), "mode {j}");
    }
    // and the element matters: the spectrum without it differs
    let mut plain = vec![0.0; n];
    solver.solve(&x, &mut plain, Some(&mut vecs)).unwrap();
    let moved = plain.iter().zip(&vals).map(|(a, b)| (a - b).abs() / b.abs().max(1.0)).fold(0.0, f64::max);
    assert!(moved > 1e-3, "the sun-carrier bearing changed no eigenvalue ({moved:e})");
}

#[test]
fn structured_solver_refuses_a_coupling_it_does_not_model() {
    let (l, x) = example_gear(4, 0.024);
    assert_eq!(not_tuned_reason(&l, &x), None, "the example gear is tuned");
    let extra = sun_carrier_bearing(&l, &x, 0.01, 2e8, 3e6, (SUN, CARRIER));
    let why = not_tuned_reason_with(&l, &x, &extra).expect("a central-central element is refused");
    assert!(why.contains("sun_carrier.x") && why.contains("sun to carrier"), "{why}");
    // an extra element of a coupling the reduction has is refused too (not checked for symmetry)
    let ground = Element { tag: Tag::Custom { name: "sun.extra", coupling: Coupling::Ground(SUN) }, ..extra[0] };
    let why = not_tuned_reason_with(&l, &x, &[ground]).unwrap();
    assert!(why.contains("own elements only") && why.contains("sun.extra"), "{why}");
    // the structured solve itself still runs on the gear without extras
    assert!(StructuredSolver::new(&l).modes(&x, false).is_ok());
}

#[test]
fn unsupported_or_invalid_extra_elements_are_errors_not_panics() {
    let (l, x) = example_gear(3, 0.024);
    let base = sun_carrier_bearing(&l, &x, 0.0, 1e8, 1e6, (SUN, CARRIER))[0];
    let with = |coupling: Coupling, stiffness: f64| Element { tag: Tag::Custom { name: "test", coupling }, stiffness, ..base };
    let planet = |i: usize| Layout::planet_body(i);
    for (e, what) in [
        (with(Coupling::Pair(planet(0), planet(1)), 1e8), "planet-planet"),
        (with(Coupling::Pair(SUN, SUN), 1e8), "two different bodies"),
        (with(Coupling::Ground(planet(3)), 1e8), "does not have"),
        (with(Coupling::Pair(SUN, 99), 1e8), "does not have"),
        (with(Coupling::Ground(SUN), -1.0), ">= 0"),
        (with(Coupling::Ground(SUN), f64::NAN), ">= 0"),
    ] {
        let msg = dense_blocks(&l, &x, &[e]).unwrap_err().to_string();
        assert!(msg.contains("element test") && msg.contains(what), "{msg}");
        let mut vals = vec![0.0; l.n_dof()];
        assert!(FullSolver::new(&l, false).solve_with(&x, &[e], &mut vals, None).is_err());
    }
    // a planet grounded by an extra element is a valid K (diagonal block only)
    let grounded = with(Coupling::Ground(planet(1)), 1e8);
    let k = dense_blocks(&l, &x, &[grounded]).unwrap();
    let mut plain = BlockMatrix::zeros(3);
    assemble(&l, &x, &mut plain).unwrap();
    let diff = &k - DMatrix::from_column_slice(l.n_dof(), l.n_dof(), &{
        let mut d = vec![0.0; l.n_dof() * l.n_dof()];
        plain.write_dense(&mut d);
        d
    });
    let p1 = Layout::dof(planet(1), 0);
    let added = base.row_a * base.row_a.transpose() * 1e8;
    assert!((diff.view((p1, p1), (6, 6)) - added).amax() <= 1e-15 * k.amax());
    let mut outside = diff.clone();
    outside.view_mut((p1, p1), (6, 6)).fill(0.0);
    assert_eq!(outside.amax(), 0.0, "a grounded planet touches its own block only");
}
