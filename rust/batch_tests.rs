//! Tests of the batch engine (`rust/batch.rs`).

use super::*;
use crate::model::assembly::tests::sample_gear;
use crate::model::MeshField;

#[test]
fn batch_equals_single_solves_and_flags_bad_samples() {
    let (l, x) = sample_gear(4);
    let slot = l.sun_mesh(1, MeshField::Stiffness);
    let values = [6.19e9, 7.0e9, -1.0, 5.0e9];
    let opts = BatchOptions { shapes: false, purity: true, track: None, threads: Some(2), ..Default::default() };
    let out = solve_batch(&l, &x, &[slot], &values, &opts).unwrap();
    assert_eq!(out.status, vec![OK, OK, INVALID, OK]);
    assert_eq!(out.messages.len(), 1);
    assert!(out.messages[0].1.contains("sun_mesh.stiffness@2: must be >= 0, got -1.0"), "{}", out.messages[0].1);
    let n = l.n_dof();
    // purity needs the vectors: the batch ran the vectors path, so compare with it
    let mut s = FullSolver::new(&l, true);
    let mut vecs = vec![0.0; n * n];
    for (r, &v) in values.iter().enumerate().filter(|(r, _)| *r != 2) {
        let mut xs = x.clone();
        xs[slot] = v;
        let mut vals = vec![0.0; n];
        s.solve(&xs, &mut vals, Some(&mut vecs)).unwrap();
        assert_eq!(&out.eigenvalues[r * n..(r + 1) * n], &vals[..]);
    }
    // the tuned sample is pure
    assert!(out.purity[..n].iter().all(|&p| p > 1.0 - 1e-9));
}

#[test]
fn paired_frequencies_equal_single_solves() {
    // pairs (0, 1), (2, 3) with a bad sample in the second, then a single one
    let (l, x) = sample_gear(4);
    let slot = l.ring_mesh(2, MeshField::Stiffness);
    let values = [20e9, 21e9, 22e9, -5.0, 23e9];
    let opts = BatchOptions { shapes: false, purity: false, track: None, threads: Some(1), ..Default::default() };
    let out = solve_batch(&l, &x, &[slot], &values, &opts).unwrap();
    assert_eq!(out.status, vec![OK, OK, OK, INVALID, OK]);
    assert_eq!(out.messages.iter().map(|m| m.0).collect::<Vec<_>>(), vec![3]);
    let n = l.n_dof();
    let mut s = FullSolver::new(&l, false);
    for (r, &v) in values.iter().enumerate() {
        let mut vals = vec![0.0; n];
        let mut xs = x.clone();
        xs[slot] = v;
        if r != 3 {
            s.solve(&xs, &mut vals, None).unwrap();
        }
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&out.eigenvalues[r * n..(r + 1) * n]), bits(&vals), "sample {r}");
    }
}

#[test]
fn paired_shapes_equal_single_solves() {
    // with vectors: pairs (0, 1), (2, 3), then a single one; shapes bit-identical
    let (l, x) = sample_gear(4);
    let slot = l.sun_mesh(3, MeshField::Stiffness);
    let values = [5.5e9, 6.0e9, 6.5e9, 7.0e9, 7.5e9];
    let opts = BatchOptions { shapes: true, purity: false, track: None, threads: Some(1), ..Default::default() };
    let out = solve_batch(&l, &x, &[slot], &values, &opts).unwrap();
    assert!(out.status.iter().all(|&s| s == OK));
    let n = l.n_dof();
    let mut s = FullSolver::new(&l, true);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (r, &v) in values.iter().enumerate() {
        let mut xs = x.clone();
        xs[slot] = v;
        let (mut vals, mut vecs) = (vec![0.0; n], vec![0.0; n * n]);
        s.solve(&xs, &mut vals, Some(&mut vecs)).unwrap();
        assert_eq!(bits(&out.eigenvalues[r * n..(r + 1) * n]), bits(&vals), "sample {r}");
        assert_eq!(bits(&out.shapes[r * n * n..(r + 1) * n * n]), bits(&vecs), "sample {r}");
    }
}

#[test]
fn a_set_cancel_flag_stops_the_batch() {
    let (l, x) = sample_gear(3);
    let slot = l.ring_mesh(0, MeshField::Stiffness);
    let values: Vec<f64> = (0..70).map(|i| 20e9 + 1e8 * i as f64).collect();
    let opts = BatchOptions { shapes: false, purity: false, track: None, threads: Some(2), ..Default::default() };
    let err = solve_batch_cancellable(&l, &x, &[slot], &values, &opts, &AtomicBool::new(true)).err();
    assert_eq!(err, Some(SolveError::InvalidInput(CANCELLED.into())));
    // a huge thread count is capped at the machine's cores
    let opts = BatchOptions { threads: Some(1 << 40), ..opts };
    assert_eq!(solve_batch(&l, &x, &[slot], &values, &opts).unwrap().status, vec![OK; 70]);
}

#[test]
fn each_sample_takes_the_path_its_bound_allows() {
    // the ring held by stiff torsional bearings beside a soft carrier shaft: the fast
    // path cannot resolve the 10.14 Hz mode (its bound is far above rtol), the stock
    // gear it resolves to ~1e-10
    use crate::model::{BearingField, BodyField, CARRIER, RING};
    let (l, mut x) = sample_gear(4);
    x[l.body(RING, BodyField::PolarInertia)] = 7.9e-3;
    x[l.body(RING, BodyField::TiltInertia)] = 4e-3;
    for k in 0..l.bearing_counts[RING] {
        x[l.bearing(RING, k, BearingField::Torsional)] = 5e12;
    }
    let slots: Vec<usize> = (0..l.bearing_counts[CARRIER]).map(|k| l.bearing(CARRIER, k, BearingField::Torsional)).collect();
    let stock = x[slots[0]];
    let c = slots.len();
    let values: Vec<f64> = [250.0, stock, 250.0].iter().flat_map(|&v| std::iter::repeat_n(v, c)).collect();
    let n = l.n_dof();
    for shapes in [false, true] {
        let opts = BatchOptions { shapes, threads: Some(1), ..Default::default() };
        let out = solve_batch(&l, &x, &slots, &values, &opts).unwrap();
        assert_eq!(out.status, vec![OK; 3]);
        assert_eq!(out.path, vec![ACCURATE, FAST, ACCURATE]);
        let hz = |v: f64| v.sqrt() / (2.0 * std::f64::consts::PI);
        let first = |r: usize| out.eigenvalues[r * n..(r + 1) * n].iter().position(|&v| v > 0.0).unwrap();
        let r0 = first(0);
        assert!((hz(out.eigenvalues[r0]) - 10.143).abs() < 5e-4, "{}", hz(out.eigenvalues[r0]));
        assert!(out.bound[0] < 1e-10 && out.bound[1] <= DEFAULT_RTOL && out.bound[1] > 0.0, "{:?}", out.bound);
        // the accurate samples are the accurate path's own solve, bit for bit
        let mut xs = x.clone();
        slots.iter().for_each(|&s| xs[s] = 250.0);
        let m = FactoredSolver::new(&l).modes(&xs, shapes).unwrap();
        assert_eq!(&out.eigenvalues[2 * n..3 * n], &m.eigenvalues[..]);
        if let Some(q) = m.shapes {
            assert_eq!(&out.shapes[2 * n * n..3 * n * n], &q[..]);
        }
        // the structural zeros are exact in both paths (none here: every body is held)
        assert_eq!(out.eigenvalues[n..2 * n].iter().filter(|&&v| v == 0.0).count(), m.n_zero);
    }
    // a study that demands more than the fast path gives solves everything accurately
    let opts = BatchOptions { rtol: 1e-14, threads: Some(1), ..Default::default() };
    assert_eq!(solve_batch(&l, &x, &slots, &values, &opts).unwrap().path, vec![ACCURATE; 3]);
    let opts = BatchOptions { rtol: 0.0, ..Default::default() };
    assert!(solve_batch(&l, &x, &slots, &values, &opts).is_err());
}

#[test]
fn the_zero_count_follows_the_samples_that_free_a_member() {
    // a stiffness study (the count is cached by the zero pattern of its slots): the
    // samples without carrier torsional support have one exact zero, the others none
    use crate::model::{BearingField, CARRIER};
    let (l, x) = sample_gear(4);
    let slots: Vec<usize> = (0..l.bearing_counts[CARRIER]).map(|k| l.bearing(CARRIER, k, BearingField::Torsional)).collect();
    let c = slots.len();
    let rows = [1e6, 0.0, 0.0, 1e6, 0.0];
    let values: Vec<f64> = rows.iter().flat_map(|&v| std::iter::repeat_n(v, c)).collect();
    let n = l.n_dof();
    for threads in [1, 2] {
        let out = solve_batch(&l, &x, &slots, &values, &BatchOptions { threads: Some(threads), ..Default::default() }).unwrap();
        for (r, &v) in rows.iter().enumerate() {
            let zeros = out.eigenvalues[r * n..(r + 1) * n].iter().filter(|&&e| e == 0.0).count();
            assert_eq!(zeros, usize::from(v == 0.0), "sample {r}");
            let mut xs = x.clone();
            slots.iter().for_each(|&s| xs[s] = v);
            assert_eq!(FactoredSolver::new(&l).structural_zeros(&xs).unwrap(), zeros);
        }
    }
    // a geometry study has no cache key
    assert!(RankKey::new(&l, &[l.planet_angle(1)]).is_none());
    assert!(RankKey::new(&l, &[l.body(crate::model::SUN, crate::model::BodyField::Mass), slots[0]]).is_some());
}

#[test]
fn held_dofs_give_n_free_modes_per_sample() {
    let (l, x) = sample_gear(4);
    let mut mask = vec![false; l.n_dof()];
    Layout::body_dofs(crate::model::RING).for_each(|d| mask[d] = true);
    let held = Held::from_mask(&l, &mask).unwrap();
    let (n, nf) = (l.n_dof(), held.n_free());
    let slot = l.sun_mesh(0, MeshField::Stiffness);
    let values = [6.0e9, 6.5e9, 7.0e9];
    // nominal modes over the free DOFs to track against
    let mut s = FullSolver::with_held(&l, true, &held);
    let (mut v0, mut q0) = (vec![0.0; nf], vec![0.0; n * nf]);
    s.solve(&x, &mut v0, Some(&mut q0)).unwrap();
    let shapes = q0.chunks_exact(n).flat_map(|c| held.free().iter().map(move |&d| c[d])).collect();
    let nom = Nominal { n: nf, shapes, group_of: (0..nf).collect(), groups: nf };
    let opts = BatchOptions { shapes: true, purity: true, track: Some(&nom), threads: Some(1), held: Some(&held), ..Default::default() };
    let out = solve_batch(&l, &x, &[slot], &values, &opts).unwrap();
    assert_eq!((out.eigenvalues.len(), out.shapes.len(), out.types.len(), out.order.len()), (3 * nf, 3 * n * nf, 3 * nf, 3 * nf));
    for (r, &v) in values.iter().enumerate() {
        let mut xs = x.clone();
        xs[slot] = v;
        let (mut vals, mut vecs) = (vec![0.0; nf], vec![0.0; n * nf]);
        s.solve(&xs, &mut vals, Some(&mut vecs)).unwrap();
        assert_eq!(&out.eigenvalues[r * nf..(r + 1) * nf], &vals[..]);
        assert_eq!(&out.shapes[r * n * nf..(r + 1) * n * nf], &vecs[..]);
    }
    assert!(out.mac.iter().all(|&m| m > 0.5));
    assert!(out.purity.iter().all(|&p| (0.0..=1.0).contains(&p)) && out.types.iter().all(|&t| t < 3));
    let wrong = Nominal { n, shapes: vec![0.0; n * n], group_of: vec![0; n], groups: 1 };
    assert!(solve_batch(&l, &x, &[slot], &values, &BatchOptions { track: Some(&wrong), ..opts }).is_err());
    // a soft member beside the held ring: the accurate path, n_free modes all the same
    let shaft = l.bearing(crate::model::CARRIER, 0, crate::model::BearingField::Torsional);
    let opts = BatchOptions { shapes: true, threads: Some(1), held: Some(&held), rtol: 1e-14, ..Default::default() };
    let out = solve_batch(&l, &x, &[shaft], &[250.0], &opts).unwrap();
    assert_eq!((out.path[0], out.eigenvalues.len(), out.shapes.len()), (ACCURATE, nf, n * nf));
}

#[test]
fn thread_count_does_not_change_results() {
    let (l, x) = sample_gear(3);
    let slot = l.ring_mesh(0, MeshField::Stiffness);
    let values: Vec<f64> = (0..70).map(|i| 20e9 + 1e8 * i as f64).collect();
    let one = solve_batch(&l, &x, &[slot], &values, &BatchOptions { shapes: false, purity: false, track: None, threads: Some(1), ..Default::default() }).unwrap();
    let two = solve_batch(&l, &x, &[slot], &values, &BatchOptions { shapes: false, purity: false, track: None, threads: Some(2), ..Default::default() }).unwrap();
    assert_eq!(one.eigenvalues, two.eigenvalues);
}
