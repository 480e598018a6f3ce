//! The structured solver against the full solvers: the factored reduced problems
//! against the accurate full solve (`FactoredSolver`) to 1e-12, the fast path's
//! against the dense fast solve, and the properties of the reduction.

use super::*;
use crate::modal::factored::FactoredSolver;
use crate::modal::full::FullSolver;
use crate::model::assembly::{assemble, BlockMatrix};
use crate::model::{example_gear, BearingField, BodyField, GearAngle, MeshField, CARRIER, RING, SUN};
use std::f64::consts::PI;

/// The example gear with `p` planets (a wider sun above 6, as the benches).
fn gear(p: usize) -> (Layout, Vec<f64>) {
    let rs = if p <= 6 { 0.024 } else { 1.15 * 0.016 * (1.0 / (PI / p as f64).sin() - 1.0) };
    example_gear(p, rs)
}

/// Tuned variants of the example gear: plain, meshes and a turned carrier, graded
/// (ring held by 5e12 N m/rad, soft carrier shaft), free (no torsional support of ring
/// and carrier: two rigid rotations), a sun without bearings, and floating (no central
/// bearings: the six rigid-body motions of the whole gear, two of them TT pairs).
fn variants(p: usize) -> Vec<(&'static str, Layout, Vec<f64>)> {
    let (l, x) = gear(p);
    let mut out = vec![("plain", l.clone(), x.clone())];
    let mut v = x.clone();
    for i in 0..p {
        v[l.sun_mesh(i, MeshField::Stiffness)] *= 1.3;
        v[l.ring_mesh(i, MeshField::TiltStiffness)] *= 0.2;
        v[l.planet_angle(i)] += 0.2;
    }
    out.push(("turned", l.clone(), v));
    let mut v = x.clone();
    v[l.body(RING, BodyField::PolarInertia)] = 7.9e-3;
    v[l.body(RING, BodyField::TiltInertia)] = 4e-3;
    for k in 0..2 {
        v[l.bearing(RING, k, BearingField::Torsional)] = 5e12;
        v[l.bearing(CARRIER, k, BearingField::Torsional)] = 250.0;
    }
    out.push(("graded", l.clone(), v));
    let mut v = x.clone();
    for k in 0..2 {
        v[l.bearing(RING, k, BearingField::Torsional)] = 0.0;
        v[l.bearing(CARRIER, k, BearingField::Torsional)] = 0.0;
    }
    out.push(("free", l.clone(), v));
    // the same gear without the bearings of some central members
    let without = |bodies: &[usize]| {
        let mut counts = l.bearing_counts.clone();
        bodies.iter().for_each(|&b| counts[b] = 0);
        let l0 = Layout::new(p, &counts).unwrap();
        let names = l.names();
        let v = l0.names().iter().map(|name| x[names.iter().position(|m| m == name).expect("the slots of the gear less some bearings")]).collect();
        (l0, v)
    };
    let (l0, v) = without(&[SUN]);
    out.push(("no sun bearings", l0, v));
    let (l0, v) = without(&[SUN, RING, CARRIER]);
    out.push(("floating", l0, v));
    out
}

#[test]
fn factored_structured_matches_the_accurate_full_solve() {
    for p in 3..=12 {
        for (what, l, x) in variants(p) {
            assert!(not_tuned_reason(&l, &x).is_none(), "{what} p={p}");
            let s = StructuredSolver::new(&l).modes(&x, false).unwrap();
            let f = FactoredSolver::new(&l).modes(&x, false).unwrap();
            assert_eq!(s.n_zero, f.n_zero, "{what} p={p}");
            for j in 0..l.n_dof() {
                let (a, b) = (s.eigenvalues[j], f.eigenvalues[j]);
                if j < s.n_zero {
                    assert!(a == 0.0 && b == 0.0 && s.bounds[j] == 0.0, "{what} p={p} mode {j}");
                    continue;
                }
                let rel = (a - b).abs() / b;
                assert!(rel <= 1e-12, "{what} p={p} mode {j}: {a} vs {b}, relative {rel:e}");
                assert!(rel <= s.bounds[j] + f.bounds[j], "{what} p={p} mode {j}: {rel:e} above the bounds");
                assert!(s.bounds[j] > 0.0 && s.bounds[j] < 1e-11, "{what} p={p} mode {j}: bound {:e}", s.bounds[j]);
            }
        }
    }
}

#[test]
fn paper_gear_first_mode_agrees_to_1e12() {
    // 952.7743975 Hz (structured, K formed) against 952.77435685 Hz (full) before
    // the reduced problems were factored
    let (l, x) = gear(4);
    let s = StructuredSolver::new(&l).modes(&x, false).unwrap();
    let f = FactoredSolver::new(&l).modes(&x, false).unwrap();
    let hz = |lam: f64| lam.sqrt() / (2.0 * PI);
    let (a, b) = (hz(s.eigenvalues[0]), hz(f.eigenvalues[0]));
    assert!((a - 952.774).abs() < 1e-3, "{a}");
    assert!((a - b).abs() <= 1e-12 * b, "{a} vs {b}");
}

#[test]
fn values_only_equal_vectors_and_tt_pairs_are_exact() {
    for p in [3, 4, 7] {
        for (what, l, x) in variants(p) {
            let mut st = StructuredSolver::new(&l);
            let with = st.modes(&x, true).unwrap();
            let without = st.modes(&x, false).unwrap();
            assert_eq!(with.eigenvalues, without.eigenvalues, "{what} p={p}");
            assert_eq!(with.bounds, without.bounds, "{what} p={p}");
            assert_eq!(with.n_zero, without.n_zero);
            assert!(without.shapes.is_none());
            // every TT value exactly twice (or a multiple), every planet value p - 3 times
            for (ty, mult) in [(TT, 2), (PLANET, p - 3)] {
                let v: Vec<f64> = with.eigenvalues.iter().zip(&with.types).filter(|(_, &t)| t == ty).map(|(&v, _)| v).collect();
                let mut i = 0;
                while i < v.len() {
                    let same = v[i..].iter().take_while(|&&w| w == v[i]).count();
                    assert_eq!(same % mult.max(1), 0, "{what} p={p} type {ty}: {} x {}", same, v[i]);
                    i += same;
                }
            }
        }
    }
}

#[test]
fn shapes_are_m_orthonormal_eigenvectors() {
    for p in [3, 4, 5, 8] {
        for (what, l, x) in variants(p) {
            let n = l.n_dof();
            let r = StructuredSolver::new(&l).modes(&x, true).unwrap();
            let q = r.shapes.unwrap();
            let mut m = vec![0.0; n];
            mass_diagonal(&l, &x, &mut m);
            let mut k = BlockMatrix::zeros(p);
            assemble(&l, &x, &mut k).unwrap();
            let lam_max = r.eigenvalues[n - 1];
            let mut y = vec![0.0; n];
            for a in 0..n {
                let qa = &q[a * n..(a + 1) * n];
                for b in 0..n {
                    let dot: f64 = (0..n).map(|i| qa[i] * m[i] * q[b * n + i]).sum();
                    assert!((dot - if a == b { 1.0 } else { 0.0 }).abs() < 1e-12, "{what} p={p} ({a}, {b}): {dot}");
                }
                // K q = lambda M q, residual relative to lambda_max (K's norm) and |q| = O(1/sqrt(m))
                k.mul_vec(qa, &mut y);
                let res = (0..n).map(|i| (y[i] - r.eigenvalues[a] * m[i] * qa[i]).powi(2)).sum::<f64>().sqrt();
                let scale = lam_max * (0..n).map(|i| (m[i] * qa[i]).powi(2)).sum::<f64>().sqrt();
                assert!(res <= 1e-12 * scale, "{what} p={p} mode {a}: residual {:e}", res / scale);
            }
        }
    }
}

#[test]
fn fast_path_agrees_with_the_dense_fast_solve() {
    for p in [3, 4, 6, 12] {
        for (what, l, x) in variants(p).into_iter().take(3) {
            let n = l.n_dof();
            let mut st = StructuredSolver::new(&l);
            let (mut a, mut ta, mut b) = (vec![0.0; n], vec![0u8; n], vec![0.0; n]);
            let mut q = vec![0.0; n * n];
            st.solve_fast(&x, &mut a, &mut ta, Some(&mut q)).unwrap();
            let (mut a2, mut ta2) = (vec![0.0; n], vec![0u8; n]);
            st.solve_fast(&x, &mut a2, &mut ta2, None).unwrap();
            FullSolver::new(&l, false).solve(&x, &mut b, None).unwrap();
            let top = b[n - 1];
            for j in 0..n {
                assert!((a[j] - b[j]).abs() <= 1e-12 * top, "{what} p={p} mode {j}: {} vs {}", a[j], b[j]);
                assert!((a2[j] - b[j]).abs() <= 1e-12 * top, "{what} p={p} mode {j} (values only)");
            }
            assert_eq!(ta, ta2);
            assert_eq!(ta.iter().filter(|&&t| t == TT).count(), 24);
        }
    }
}

/// The TT matrix in `tt_columns` has the form [[A, -B], [B, A]] to rounding, for
/// any planet count and for mistuned-free gears with unequal central members.
#[test]
fn tt_matrix_is_rotation_paired() {
    for p in 3..=12 {
        let (_, l, x) = variants(p).swap_remove(1);
        let mut st = StructuredSolver::new(&l);
        st.virt.fill(&l, &x);
        st.fast.k.fill(&st.virt).unwrap();
        mass_diagonal(&l, &x, &mut st.m);
        let (r, h) = (24, 12);
        let mut kr = vec![0.0; r * r];
        let mut mr = vec![0.0; r];
        st.fast.k.reduce(&st.m, &st.fast.tt, &mut kr, &mut mr);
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
        let s = st.fast.k.tt_hermitian(&st.m, &st.fast.tt, &mut re, &mut im);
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

/// Every output of a solve: eigenvalues, types, bounds and shapes (bits), zero count.
type Outputs = (Vec<u64>, Vec<u8>, Vec<u64>, Vec<u64>, usize);

fn outputs(st: &mut StructuredSolver, x: &[f64]) -> Outputs {
    let r = st.modes(x, true).unwrap();
    let bits = |v: &[f64]| v.iter().map(|a| a.to_bits()).collect::<Vec<_>>();
    (bits(&r.eigenvalues), r.types, bits(&r.bounds), bits(r.shapes.as_deref().unwrap()), r.n_zero)
}

/// `x` with every planet's mesh stiffnesses, planet bearing radial stiffness and planet
/// mass scaled, and a central bearing and mass changed: a tuned gear of the same geometry.
fn stiffness_and_mass_study(l: &Layout, x: &[f64], f: f64) -> Vec<f64> {
    let mut v = x.to_vec();
    for i in 0..l.planets {
        v[l.sun_mesh(i, MeshField::Stiffness)] *= f;
        v[l.ring_mesh(i, MeshField::TiltStiffness)] *= 1.0 / f;
        let b = Layout::planet_body(i);
        v[l.body(b, BodyField::Mass)] *= f;
        v[l.bearing(b, 0, BearingField::Radial)] *= f * f;
    }
    v[l.body(SUN, BodyField::PolarInertia)] *= f;
    if l.bearing_counts[CARRIER] > 0 {
        v[l.bearing(CARRIER, 0, BearingField::Axial)] *= 1.0 / f;
    }
    v
}

/// A stiffness or mass study and a repeated solve keep the geometry: the solver keeps
/// its projected rows and structural ranks, and every output equals that of a fresh
/// solver bit for bit.
#[test]
fn a_kept_geometry_is_reused_and_gives_a_fresh_solve_bit_for_bit() {
    for p in [3, 4, 12] {
        for (what, l, x) in variants(p) {
            let mut st = StructuredSolver::new(&l);
            let first = outputs(&mut st, &x);
            let id = st.virt.geometry();
            assert_eq!(first, outputs(&mut StructuredSolver::new(&l), &x), "{what} p={p}");
            for f in [1.3, 0.7] {
                let v = stiffness_and_mass_study(&l, &x, f);
                assert!(not_tuned_reason(&l, &v).is_none());
                let kept = outputs(&mut st, &v);
                assert_eq!(st.virt.geometry(), id, "{what} p={p}: a stiffness and mass study keeps the geometry");
                assert_eq!(kept, outputs(&mut StructuredSolver::new(&l), &v), "{what} p={p} f={f}");
                assert_ne!(kept.0, first.0, "{what} p={p}: the study changes the eigenvalues");
            }
            assert_eq!(outputs(&mut st, &x), first, "{what} p={p}: back to the first gear");
        }
    }
}

/// A changed geometry (a spring switched off or on, a turned carrier, a moved bearing
/// or mass centre) gets a new geometry id, and the solve is the fresh solve of the new
/// gear: never the old structural rank or rows.
#[test]
fn a_changed_geometry_is_never_served_the_old_rank() {
    for p in [3, 4, 12] {
        let all = variants(p);
        let (_, l, plain) = &all[0];
        let free = &all[3].2;
        let mut turned = plain.clone();
        for i in 0..p {
            turned[l.planet_angle(i)] += 0.2;
        }
        let mut moved = plain.clone();
        moved[l.bearing(RING, 0, BearingField::AxialPosition)] += 1e-3;
        moved[l.body(CARRIER, BodyField::MassCenter)] += 1e-3;
        let gears = [("plain", plain), ("free", free), ("plain", plain), ("turned", &turned), ("moved", &moved), ("free", free)];
        let mut st = StructuredSolver::new(l);
        let mut ids = Vec::new();
        let mut zeros = Vec::new();
        for (what, v) in gears {
            let kept = outputs(&mut st, v);
            assert_eq!(kept, outputs(&mut StructuredSolver::new(l), v), "p={p} {what} after another geometry");
            ids.push(st.virt.geometry());
            zeros.push(kept.4);
        }
        assert!(ids.windows(2).all(|w| w[0] != w[1]), "p={p}: every change of geometry gets a new id: {ids:?}");
        // the free gear has the two rigid rotations the others have not
        assert_eq!((zeros[1], zeros[5]), (zeros[0] + 2, zeros[0] + 2), "p={p}: {zeros:?}");
    }
}

/// The structured expansion of every reduced vector equals its product with the dense
/// reduction Y (built here from the columns and `patterns`), sums in column order, and
/// the largest entry it reports for the sign rule is that of the column.
#[test]
fn expansion_is_the_product_with_the_dense_basis() {
    for p in [3, 4, 5, 12] {
        let (l, x) = gear(p);
        let n = l.n_dof();
        let mut st = StructuredSolver::new(&l);
        st.modes(&x, true).unwrap();
        let pats = patterns(&(0..p).map(|i| x[l.planet_angle(i)]).collect::<Vec<_>>());
        let mut col = vec![0.0; n];
        for t in 0..if p > 3 { 3 } else { 2 } {
            let cols = st.factors[t].cols.clone();
            let nt = cols.len();
            for w in if t == PLANET as usize { 3..p } else { 0..1 } {
                // Y (n x nt, column-major)
                let mut y = vec![0.0; n * nt];
                for (k, &c) in cols.iter().enumerate() {
                    match c {
                        Col::Central { body, dof } => y[k * n + Layout::dof(body, dof)] = 1.0,
                        Col::Planet { pattern, dof } => {
                            for i in 0..p {
                                y[k * n + Layout::dof(Layout::planet_body(i), dof)] = pats[if pattern == OTHER { w } else { pattern }][i];
                            }
                        }
                    }
                }
                for j in 0..nt {
                    let u = &st.reduced.vecs[t][j * nt..(j + 1) * nt];
                    let big = st.expand(&Pick { value: 0.0, ty: t as u8, j }, w, &mut col);
                    assert_eq!(big, col.iter().fold(0.0f64, |m, q| m.max(q.abs())), "p={p} type {t} vector {j} pattern {w}: max |q|");
                    for (d, &q) in col.iter().enumerate() {
                        let dense = (0..nt).fold(0.0, |acc, k| acc + y[k * n + d] * u[k]);
                        assert_eq!(q, dense, "p={p} type {t} vector {j} pattern {w} DOF {d}");
                    }
                }
            }
        }
    }
}

/// (multiplicity, purities) of the canonical basis of `shapes` by the dense rule
/// (`canonical::canonical_modes`), the shapes turned in place.
fn dense_canonical(l: &Layout, x: &[f64], vals: &[f64], shapes: &mut [f64]) -> Option<(Vec<usize>, Vec<[f64; 3]>)> {
    let mut m = vec![0.0; l.n_dof()];
    mass_diagonal(l, x, &mut m);
    let c = crate::modal::canonical::canonical_modes(&x[l.planet_angles()], &m, vals, shapes, crate::modal::purity::GROUP_RTOL)?;
    Some((c.multiplicity, c.purities))
}

#[test]
fn canonical_basis_on_the_factors_is_the_dense_rule() {
    // every variant (rigid-body zeros and spur gears included: their groups take the
    // dense rule, or both decline) and both solves: the same multiplicities, the shapes
    // to 1e-12 of the largest entry, the purities to 1e-13
    use crate::modal::purity::GROUP_RTOL;
    let mut checked = [0usize; 2];
    for p in [3, 4, 5, 6, 8, 12] {
        let mut cases = variants(p);
        let (l, mut x) = gear(p);
        x[l.gear_angles()][GearAngle::Helix as usize] = 0.0;
        cases.push(("spur", l, x));
        for (what, l, x) in cases {
            let n = l.n_dof();
            let mut st = StructuredSolver::new(&l);
            for fast in [false, true] {
                let (mut vals, mut types, mut q, mut bounds) = (vec![0.0; n], vec![0u8; n], vec![0.0; n * n], vec![0.0; n]);
                if fast {
                    st.solve_fast(&x, &mut vals, &mut types, Some(&mut q)).unwrap();
                } else {
                    st.solve(&x, &mut vals, &mut types, Some(&mut q), &mut bounds).unwrap();
                }
                let (mut got, mut want) = (q.clone(), q.clone());
                let a = st.canonical(&x, &vals, &mut got, GROUP_RTOL);
                let b = dense_canonical(&l, &x, &vals, &mut want);
                let ((ma, pa), (mb, pb)) = match (a, b) {
                    (Some(a), Some(b)) => (a, b),
                    (None, None) => {
                        assert_eq!(got, q, "{what} p={p}: declined, q unchanged");
                        checked[1] += 1;
                        continue;
                    }
                    (a, b) => panic!("{what} p={p} fast={fast}: {} vs {}", a.is_some(), b.is_some()),
                };
                assert_eq!(ma, mb, "{what} p={p} fast={fast}");
                let scale = want.iter().fold(0.0f64, |s, v| s.max(v.abs()));
                for (k, (u, v)) in got.iter().zip(&want).enumerate() {
                    assert!((u - v).abs() <= 1e-12 * scale, "{what} p={p} fast={fast} mode {}: {u} vs {v}", k / n);
                }
                for (j, (u, v)) in pa.iter().zip(&pb).enumerate() {
                    assert!(u.iter().zip(v).all(|(s, t)| (s - t).abs() <= 1e-13), "{what} p={p} fast={fast} mode {j}: {u:?} vs {v:?}");
                }
                checked[0] += 1;
            }
        }
    }
    assert!(checked[0] > 40 && checked[1] > 0, "{checked:?}");
}

#[test]
fn the_kept_pattern_rule_is_a_fresh_one_bit_for_bit() {
    // one solver through gears of other planet angles and back: the canonical basis of
    // each is that of a fresh solver, bit for bit
    use crate::modal::purity::GROUP_RTOL;
    let (l, x) = gear(8);
    let mut turned = x.clone();
    for i in 0..8 {
        turned[l.planet_angle(i)] += 0.3;
    }
    let n = l.n_dof();
    let run = |st: &mut StructuredSolver, x: &[f64]| {
        let (mut vals, mut types, mut q, mut bounds) = (vec![0.0; n], vec![0u8; n], vec![0.0; n * n], vec![0.0; n]);
        st.solve(x, &mut vals, &mut types, Some(&mut q), &mut bounds).unwrap();
        let (mult, pur) = st.canonical(x, &vals, &mut q, GROUP_RTOL).expect("of one type");
        (q.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), mult, pur.concat().iter().map(|v| v.to_bits()).collect::<Vec<_>>())
    };
    let fresh: Vec<_> = [&x, &turned].iter().map(|x| run(&mut StructuredSolver::new(&l), x)).collect();
    let mut st = StructuredSolver::new(&l);
    for (k, x) in [&x, &turned, &x, &turned].into_iter().enumerate() {
        assert!(run(&mut st, x) == fresh[k % 2], "call {k}");
    }
    assert_ne!(fresh[0].0, fresh[1].0);
    // a solve without shapes leaves nothing to canonicalize
    let (mut vals, mut types, mut bounds) = (vec![0.0; n], vec![0u8; n], vec![0.0; n]);
    st.solve(&x, &mut vals, &mut types, None, &mut bounds).unwrap();
    assert!(st.canonical(&x, &vals, &mut vec![0.0; n * n], GROUP_RTOL).is_none());
}

/// Wall time (best of many, microseconds) of the steps of the accurate structured solve
/// with shapes at p = 12 and of the canonical basis after it. For the profile
/// (`--ignored --nocapture`).
#[test]
#[ignore]
fn structured_steps_timing() {
    use std::time::Instant;
    let (l, x) = gear(12);
    let n = l.n_dof();
    let mut st = StructuredSolver::new(&l);
    let (mut vals, mut types, mut bounds, mut q) = (vec![0.0; n], vec![0u8; n], vec![0.0; n], vec![0.0; n * n]);
    st.solve(&x, &mut vals, &mut types, Some(&mut q), &mut bounds).unwrap();
    let mut best = [f64::INFINITY; 8];
    for _ in 0..3000 {
        let mut t = [0.0; 8];
        let t0 = Instant::now();
        st.prepare(&x, &vals, &types, &Some(&mut q[..])).unwrap();
        t[0] = t0.elapsed().as_secs_f64();
        let inv_l = st.virt.inverse_moment_arm();
        let r = &mut st.reduced;
        for (k, f) in st.factors.iter_mut().enumerate() {
            f.solve(&st.virt, &st.m, inv_l, &mut r.vals[k], &mut r.bounds[k], Some(&mut r.vecs[k][..])).unwrap();
            t[1 + k] = t0.elapsed().as_secs_f64();
        }
        st.finish(&x, &mut vals, &mut types, Some(&mut q[..]), Some(&mut bounds[..])).unwrap();
        t[4] = t0.elapsed().as_secs_f64();
        let mut q2 = q.clone();
        t[5] = t0.elapsed().as_secs_f64();
        st.canonical(&x, &vals, &mut q2, 1e-6).unwrap();
        t[6] = t0.elapsed().as_secs_f64();
        let mut prev = 0.0;
        for (b, &v) in best.iter_mut().zip(&t[..7]) {
            *b = b.min((v - prev) * 1e6);
            prev = v;
        }
    }
    println!("prepare {:.1} | RA {:.1} | TT {:.1} | planet {:.1} | finish {:.1} | (copy {:.1}) | canonical {:.1} us", best[0], best[1], best[2], best[3], best[4], best[5], best[6]);
}

/// The real reduced SVDs (RA, planet) with and without the eigen preconditioner at p = 12:
/// best times and the largest relative difference of the eigenvalues (`--ignored --nocapture`).
#[test]
#[ignore]
fn reduced_preconditioning_timing() {
    use std::time::Instant;
    let (l, x) = gear(12);
    let n = l.n_dof();
    let mut st = StructuredSolver::new(&l);
    let (mut vals, mut types, mut bounds, mut q) = (vec![0.0; n], vec![0u8; n], vec![0.0; n], vec![0.0; n * n]);
    st.solve(&x, &mut vals, &mut types, Some(&mut q), &mut bounds).unwrap();
    st.prepare(&x, &vals, &types, &Some(&mut q[..])).unwrap();
    let inv_l = st.virt.inverse_moment_arm();
    for k in 0..st.factors.len() {
        let mut out = Vec::new();
        for on in [true, false] {
            let f = &mut st.factors[k];
            f.set_preconditioning(on);
            let nt = f.cols.len();
            let (mut v, mut b, mut u) = (vec![0.0; nt], vec![0.0; nt], vec![0.0; nt * nt]);
            let mut best = f64::INFINITY;
            for _ in 0..2000 {
                let t0 = Instant::now();
                f.solve(&st.virt, &st.m, inv_l, &mut v, &mut b, Some(&mut u[..])).unwrap();
                best = best.min(t0.elapsed().as_secs_f64() * 1e6);
            }
            f.set_preconditioning(true);
            out.push((best, v));
        }
        let top = out[0].1.iter().fold(0.0f64, |a, &v| a.max(v.abs()));
        let diff = out[0].1.iter().zip(&out[1].1).map(|(a, b)| (a - b).abs() / a.abs().max(1e-300 * top).max(f64::MIN_POSITIVE)).fold(0.0f64, f64::max);
        println!("factor {k} (n_T {}): preconditioned {:.1} us, plain {:.1} us, max rel diff of values {diff:.1e}", out[0].1.len(), out[0].0, out[1].0);
    }
}
