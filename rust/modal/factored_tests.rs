//! The factored path on the example gear and on the graded gears the fast path gets
//! wrong. Reference frequencies: the same spring rows in 40-digit arithmetic
//! (tests/test_accuracy.py computes them with mpmath).

use super::*;
use crate::model::{example_gear, BearingField, BodyField, MeshField, CARRIER, RING, SUN};
use crate::modal::full::FullSolver;

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

/// The example gear with the ring held by 5e12 N m/rad bearings and a 250 N m/rad
/// carrier shaft (ring inertias 7.9e-3, 4e-3 kg m^2): first mode 10.143 Hz.
pub(crate) fn ring_held() -> (Layout, Vec<f64>) {
    let (l, mut x) = example_gear(4, 0.024);
    x[l.body(RING, BodyField::PolarInertia)] = 7.9e-3;
    x[l.body(RING, BodyField::TiltInertia)] = 4e-3;
    for k in 0..2 {
        x[l.bearing(RING, k, BearingField::Torsional)] = 5e12;
        x[l.bearing(CARRIER, k, BearingField::Torsional)] = 250.0;
    }
    (l, x)
}

/// The example gear, 5 planets, with the sun held by 1e13 N/m (radial and axial)
/// bearings and a 10 N m/rad carrier shaft: first mode 2.021 Hz.
pub(crate) fn sun_held() -> (Layout, Vec<f64>) {
    let (l, mut x) = example_gear(5, 0.024);
    for k in 0..2 {
        x[l.bearing(SUN, k, BearingField::Radial)] = 1e13;
        x[l.bearing(SUN, k, BearingField::Axial)] = 1e13;
        x[l.bearing(CARRIER, k, BearingField::Torsional)] = 10.0;
    }
    (l, x)
}

fn hz(l: f64) -> f64 {
    l.sqrt() / TWO_PI
}

fn factored(l: &Layout, x: &[f64], vectors: bool) -> FactoredModes {
    FactoredSolver::new(l).modes(x, vectors).unwrap()
}

#[test]
fn graded_gears_keep_their_low_modes() {
    // 40-digit references of the same rows (tests/test_accuracy.py)
    for ((l, x), f0, f1) in [(ring_held(), 10.143291225759715, 2749.9952932876513), (sun_held(), 2.020620668629156, 2754.690106199102)] {
        let r = factored(&l, &x, false);
        assert_eq!(r.n_zero, 0);
        let (a, b) = (hz(r.eigenvalues[0]), hz(r.eigenvalues[1]));
        assert!((a - f0).abs() < 1e-10 * f0, "{a} vs {f0}");
        assert!((b - f1).abs() < 1e-10 * f1, "{b} vs {f1}");
        assert!(r.bounds[0] < 1e-11, "bound {:e}", r.bounds[0]);
        // the fast path reports 0 Hz for the same mode
        let mut full = FullSolver::new(&l, false);
        let mut vals = vec![0.0; l.n_dof()];
        full.solve(&x, &mut vals, None).unwrap();
        assert_eq!(vals[0], 0.0);
    }
}

#[test]
fn table2_unchanged_and_fast_path_agrees() {
    let (l, x) = example_gear(4, 0.024);
    let r = factored(&l, &x, true);
    let table2 = [953.0, 3120.0, 3120.0, 3251.0, 3743.0, 5426.0, 5426.0, 8177.0, 8537.0, 8537.0];
    for (a, b) in r.eigenvalues.iter().map(|&v| hz(v)).zip(table2) {
        assert!((a - b).abs() / b < 1e-3, "{a} vs {b}");
    }
    let mut full = FullSolver::new(&l, false);
    let mut vals = vec![0.0; l.n_dof()];
    full.solve(&x, &mut vals, None).unwrap();
    let mut fast = vec![0.0; l.n_dof()];
    fast_path_bound(&vals, &mut fast);
    for ((a, b), (fb, bb)) in r.eigenvalues.iter().zip(&vals).zip(fast.iter().zip(&r.bounds)) {
        // both within their bounds of each other
        assert!((a - b).abs() <= 4.0 * (fb + bb) * b, "{a} vs {b}");
    }
}

/// max |Q^T M Q - I| and max ||K q - lambda M q|| / (||K|| ||q||) over the modes.
fn checks(l: &Layout, x: &[f64], r: &FactoredModes) -> (f64, f64) {
    let n = l.n_dof();
    let q = r.shapes.as_ref().unwrap();
    let mut m = vec![0.0; n];
    mass_diagonal(l, x, &mut m);
    let mut k = crate::model::assembly::BlockMatrix::zeros(l.planets);
    crate::model::assembly::assemble(l, x, &mut k).unwrap();
    let mut dense = vec![0.0; n * n];
    k.write_dense(&mut dense);
    let knorm = dense.iter().fold(0.0f64, |a, v| a.max(v.abs())) * n as f64;
    let (mut orth, mut res) = (0.0f64, 0.0f64);
    let mut kq = vec![0.0; n];
    for i in 0..n {
        let qi = &q[i * n..(i + 1) * n];
        for j in 0..n {
            let qj = &q[j * n..(j + 1) * n];
            let d: f64 = (0..n).map(|t| qi[t] * m[t] * qj[t]).sum();
            orth = orth.max((d - if i == j { 1.0 } else { 0.0 }).abs());
        }
        k.mul_vec(qi, &mut kq);
        let qn = qi.iter().map(|v| v * v).sum::<f64>().sqrt();
        let rn = (0..n).map(|t| (kq[t] - r.eigenvalues[i] * m[t] * qi[t]).powi(2)).sum::<f64>().sqrt();
        res = res.max(rn / (knorm * qn));
    }
    (orth, res)
}

#[test]
fn free_gear_has_structural_zeros_and_orthonormal_shapes() {
    // no torsional bearing anywhere: a differential, two rotations are free (the fast
    // path's threshold finds the same two here)
    let (l, mut x) = example_gear(4, 0.024);
    for b in [RING, CARRIER] {
        for k in 0..2 {
            x[l.bearing(b, k, BearingField::Torsional)] = 0.0;
        }
    }
    let r = factored(&l, &x, true);
    assert_eq!(r.n_zero, 2);
    assert_eq!(r.eigenvalues[..2], [0.0, 0.0]);
    assert!(r.eigenvalues[2] > 1e5);
    let mut full = FullSolver::new(&l, false);
    let mut vals = vec![0.0; l.n_dof()];
    full.solve(&x, &mut vals, None).unwrap();
    assert_eq!(vals.iter().filter(|&&v| v == 0.0).count(), 2);
    let (orth, res) = checks(&l, &x, &r);
    assert!(orth < 1e-12 && res < 1e-13, "{orth:e} {res:e}");
    // no bearing at all: 6 rigid motions of the whole gear, at least
    let l0 = Layout::new(3, &[0; 6]).unwrap();
    let (lf, xf) = example_gear(3, 0.024);
    let mut x0 = vec![0.0; l0.len()];
    for (s, name) in l0.names().iter().enumerate() {
        x0[s] = xf[lf.names().iter().position(|t| t == name).unwrap()];
    }
    let r = factored(&l0, &x0, true);
    assert!(r.n_zero >= 6, "{}", r.n_zero);
    assert!(r.eigenvalues[r.n_zero] > 1.0);
    let (orth, res) = checks(&l0, &x0, &r);
    assert!(orth < 1e-12 && res < 1e-13, "{orth:e} {res:e}");
    // the same count whatever the stiffnesses
    let mut x1 = x0.clone();
    for i in 0..3 {
        x1[l0.sun_mesh(i, MeshField::Stiffness)] *= 1e6;
        x1[l0.ring_mesh(i, MeshField::TiltStiffness)] *= 1e-6;
    }
    assert_eq!(factored(&l0, &x1, false).n_zero, r.n_zero);
}

#[test]
fn values_and_vectors_agree_and_solver_is_reusable() {
    let (l, x) = ring_held();
    let a = factored(&l, &x, false);
    let mut s = FactoredSolver::new(&l);
    let b = s.modes(&x, true).unwrap();
    assert_eq!(a.eigenvalues, b.eigenvalues);
    assert_eq!(s.modes(&x, true).unwrap().shapes, b.shapes);
    let (orth, res) = checks(&l, &x, &b);
    assert!(orth < 1e-12 && res < 1e-13, "{orth:e} {res:e}");
    // another geometry through the same solver (its rank cache) and back
    let (_, other) = example_gear(4, 0.024);
    assert_eq!(s.modes(&other, false).unwrap().eigenvalues, factored(&l, &other, false).eigenvalues);
    assert_eq!(s.modes(&x, false).unwrap().eigenvalues, a.eigenvalues);
    let mut bad = x.clone();
    bad[l.body(SUN, BodyField::Mass)] = -1.0;
    assert!(s.modes(&bad, true).is_err());
}

/// What faer's SVD of the same factor gives for the low modes (printed, for the record).
#[test]
#[ignore]
fn faer_svd_of_the_factor() {
    for (name, (l, x), f0) in [("ring held", ring_held(), 10.143291225759715), ("sun held", sun_held(), 2.020620668629156), ("paper", example_gear(4, 0.024), 952.7743664488837)] {
        let mut s = FactoredSolver::new(&l);
        let n = l.n_dof();
        let r = s.modes(&x, false).unwrap();
        mass_diagonal(&l, &x, &mut s.m);
        for (w, &m) in s.m_inv_sqrt.iter_mut().zip(&s.m) {
            *w = 1.0 / m.sqrt();
        }
        let rows = s.build_rows(&x);
        let f = faer::Mat::<f64>::from_fn(rows, n, |i, j| s.f[i * n + j]);
        let sv = f.singular_values().unwrap();
        let faer0 = hz(sv[n - 1] * sv[n - 1]);
        let mut full = FullSolver::new(&l, false);
        let mut vals = vec![0.0; n];
        full.solve(&x, &mut vals, None).unwrap();
        println!("{name}: reference {f0} Hz; jacobi {} (rel {:.1e}); faer svd {} (rel {:.1e}); fast {} Hz; top {} Hz", hz(r.eigenvalues[0]), (hz(r.eigenvalues[0]) - f0).abs() / f0, faer0, (faer0 - f0).abs() / f0, hz(vals[0]), hz(vals[n - 1]));
    }
}

/// Mean time of the factored solve (printed; a profiling aid, no criterion).
#[test]
#[ignore]
fn profile_time() {
    for p in [4, 12] {
        let (l, x) = example_gear(p, if p > 6 { 0.05 } else { 0.024 });
        let n = l.n_dof();
        let mut s = FactoredSolver::new(&l);
        let (mut vals, mut bounds, mut q) = (vec![0.0; n], vec![0.0; n], vec![0.0; n * n]);
        for vectors in [false, true] {
            let reps = if p == 4 { 400 } else { 40 };
            let t = std::time::Instant::now();
            for _ in 0..reps {
                s.solve(&x, &mut vals, vectors.then_some(q.as_mut_slice()), &mut bounds).unwrap();
            }
            let tf = t.elapsed() / reps;
            let mut full = FullSolver::new(&l, vectors);
            let t = std::time::Instant::now();
            for _ in 0..reps {
                full.solve(&x, &mut vals, vectors.then_some(q.as_mut_slice())).unwrap();
            }
            let tq = t.elapsed() / reps;
            println!("p={p} vectors={vectors}: factored {tf:?}, full {tq:?} per solve, ratio {:.1}", tf.as_secs_f64() / tq.as_secs_f64());
        }
    }
}

#[test]
fn rank_cache_gives_the_fresh_result_and_never_another_geometrys() {
    let (l, x) = example_gear(4, 0.024);
    let n = l.n_dof();
    let mut s = FactoredSolver::new(&l);
    mass_diagonal(&l, &x, &mut s.m);
    for (w, &m) in s.m_inv_sqrt.iter_mut().zip(&s.m) {
        *w = 1.0 / m.sqrt();
    }
    let rows = s.build_rows(&x);
    let g = s.g[..rows * n].to_vec();
    let fresh = |g: &[f64], rows: usize| JacobiSvd::new(n).rank_and_condition(g, rows, RANK_TOL_FACTOR * rows.max(n) as f64 * f64::EPSILON).unwrap();
    let bits = |(r, k): (usize, f64)| (r, k.to_bits());
    let (mut cache, mut svd) = (RankCache::new(), JacobiSvd::new(n));
    let first = fresh(&g, rows);
    assert_eq!(first.0, n, "the example gear is held by its bearings");
    for _ in 0..2 {
        assert_eq!(bits(cache.rank_and_condition(&mut svd, &g, rows, n).unwrap()), bits(first));
    }
    // one entry one ulp away: recomputed, the fresh bits of that geometry
    let mut g1 = g.clone();
    let e = g1.iter().position(|&v| v != 0.0).unwrap();
    g1[e] = f64::from_bits(g1[e].to_bits() + 1);
    assert_eq!(bits(cache.rank_and_condition(&mut svd, &g1, rows, n).unwrap()), bits(fresh(&g1, rows)));
    // a geometry of lower rank (the first DOF free of every spring): its own rank
    let mut g2 = g.clone();
    (0..rows).for_each(|r| g2[r * n] = 0.0);
    let low = fresh(&g2, rows);
    assert!(low.0 < first.0);
    assert_eq!(bits(cache.rank_and_condition(&mut svd, &g2, rows, n).unwrap()), bits(low));
    // fewer rows (a prefix of the same buffer), then the first geometry again
    assert_eq!(bits(cache.rank_and_condition(&mut svd, &g[..(rows - 1) * n], rows - 1, n).unwrap()), bits(fresh(&g[..(rows - 1) * n], rows - 1)));
    assert_eq!(bits(cache.rank_and_condition(&mut svd, &g, rows, n).unwrap()), bits(first));
}

#[test]
fn kept_rows_give_the_bits_of_a_fresh_build() {
    // one solver through a study: stiffness, activity (a stiffness to 0 and back), mass
    // and geometry changes, then the first gear again; each solve bit for bit that of a
    // new solver (F and G built afresh), with and without held DOFs
    let (l, x0) = example_gear(4, 0.024);
    let mut steps = vec![x0.clone()];
    let mut x = x0.clone();
    x[l.sun_mesh(1, MeshField::Stiffness)] *= 1.05;
    steps.push(x.clone());
    x[l.bearing(RING, 0, BearingField::Torsional)] = 0.0;
    steps.push(x.clone());
    x[l.bearing(RING, 0, BearingField::Torsional)] = 3e8;
    steps.push(x.clone());
    x[l.body(Layout::planet_body(2), BodyField::Mass)] *= 1.1;
    x[l.body(SUN, BodyField::TiltInertia)] *= 0.9;
    steps.push(x.clone());
    x[l.planet_angle(3)] += 0.01;
    steps.push(x.clone());
    x[l.sun_mesh(0, MeshField::StiffnessCenter)] += 1e-3;
    steps.push(x.clone());
    steps.push(x0);
    let mut mask = vec![false; l.n_dof()];
    Layout::body_dofs(RING).for_each(|d| mask[d] = true);
    for held in [Held::none(&l), Held::from_mask(&l, &mask).unwrap()] {
        let mut kept = FactoredSolver::with_held(&l, &held);
        for (i, x) in steps.iter().enumerate() {
            let a = kept.modes(x, true).unwrap();
            let b = FactoredSolver::with_held(&l, &held).modes(x, true).unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(a.n_zero, b.n_zero, "step {i}");
            assert_eq!(bits(&a.eigenvalues), bits(&b.eigenvalues), "step {i}");
            assert_eq!(bits(&a.bounds), bits(&b.bounds), "step {i}");
            assert_eq!(bits(a.shapes.as_deref().unwrap()), bits(b.shapes.as_deref().unwrap()), "step {i}");
            assert_eq!(kept.structural_zeros(x).unwrap(), b.n_zero, "step {i}");
        }
    }
}

/// Probe: the factored solve of the p = 12 mistuned gear, its SVD alone, the canonical
/// basis (`--ignored --nocapture`).
#[test]
#[ignore]
fn probe_factored_steps() {
    use std::time::Instant;
    let p = 12;
    let rs = 1.15 * 0.016 * (1.0 / (std::f64::consts::PI / p as f64).sin() - 1.0);
    let (l, mut x) = example_gear(p, rs);
    x[l.sun_mesh(1, MeshField::Stiffness)] *= 1.05;
    let n = l.n_dof();
    let mut s = FactoredSolver::new(&l);
    let (mut vals, mut bounds, mut q) = (vec![0.0; n], vec![0.0; n], vec![0.0; n * n]);
    let mut m = vec![0.0; n];
    mass_diagonal(&l, &x, &mut m);
    let alpha = x[l.planet_angles()].to_vec();
    let mut svd = JacobiSvd::new(n);
    let (mut sig, mut v) = (vec![0.0; n], vec![0.0; n * n]);
    let mut t = [f64::INFINITY; 4];
    for _ in 0..300 {
        let t0 = Instant::now();
        s.solve(&x, &mut vals, Some(&mut q), &mut bounds).unwrap();
        let t1 = Instant::now();
        let rows = s.build_rows(&x);
        let t2 = Instant::now();
        svd.with_vectors(&s.f[..rows * n], rows, &mut sig, &mut v).unwrap();
        let t3 = Instant::now();
        let c = crate::modal::canonical::canonical_modes(&alpha, &m, &vals, &mut q, 1e-6);
        let t4 = Instant::now();
        assert!(c.is_some());
        for (b, d) in t.iter_mut().zip([t1 - t0, t2 - t1, t3 - t2, t4 - t3]) {
            *b = b.min(d.as_secs_f64() * 1e6);
        }
    }
    println!("p=12 mistuned: solve {:.1} build_rows {:.1} svd {:.1} canonical {:.1} us", t[0], t[1], t[2], t[3]);
}
