//! Tests of the canonical basis (`modal::canonical`): the column-major pivoted
//! Gram-Schmidt is the row-by-row rule bit for bit, M-orthonormal and independent of the
//! input basis; the per-thread purity basis is a fresh one and follows the gear; and a
//! timing probe (ignored).

use super::*;
use crate::modal::purity::GROUP_RTOL;

/// An M-orthonormal group of g random vectors in n DOFs.
fn group(n: usize, g: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut s = seed;
    let mut rnd = || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let m: Vec<f64> = (0..n).map(|_| 0.1 + rnd().abs() * 4.0).collect();
    let a = DMatrix::from_fn(n, g, |_, _| rnd());
    let qr = a.qr().q();
    let u: Vec<f64> = (0..g).flat_map(|j| (0..n).map(move |d| (j, d))).map(|(j, d)| qr[(d, j)] / m[d].sqrt()).collect();
    (m, u)
}

#[test]
fn canonical_block_is_m_orthonormal_span_preserving_and_basis_independent() {
    let (n, g) = (30, 4);
    let (m, u) = group(n, g, 7);
    let sm: Vec<f64> = m.iter().map(|v| v.sqrt()).collect();
    let mut a = u.clone();
    Block::default().canonical(&mut a, &sm, g);
    // another basis of the same span (a rotation and a sign flip) gives the same vectors
    let (c, s) = (0.6f64, 0.8f64);
    let mut rot = u.clone();
    for d in 0..n {
        let (x, y) = (u[d], u[n + d]);
        rot[d] = c * x - s * y;
        rot[n + d] = -(s * x + c * y);
    }
    Block::default().canonical(&mut rot, &sm, g);
    for (x, y) in a.iter().zip(&rot) {
        assert!((x - y).abs() < 1e-12, "{x} vs {y}");
    }
    for i in 0..g {
        for j in 0..g {
            let dot: f64 = (0..n).map(|d| a[i * n + d] * m[d] * a[j * n + d]).sum();
            assert!((dot - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
        }
    }
}

/// The pivot rule row by row, as first written (row-major W and rest, the energies
/// summed per row): the definition `Block::canonical` must reproduce bit for bit.
fn row_block(u: &mut [f64], sm: &[f64], g: usize) {
    let n = sm.len();
    let mut w = vec![0.0; n * g];
    for j in 0..g {
        for d in 0..n {
            w[d * g + j] = sm[d] * u[j * n + d];
        }
    }
    let mut rest = w.clone();
    let (mut b, mut out, mut c) = (vec![0.0; g * g], vec![0.0; n * g], vec![0.0; g]);
    for k in 0..g {
        let energy: Vec<f64> = rest.chunks_exact(g).map(|row| row.iter().map(|x| x * x).sum()).collect();
        let top = energy.iter().fold(0.0f64, |a, &e| a.max(e));
        let piv = energy.iter().position(|&e| e >= top * (1.0 - TIE)).unwrap_or(0);
        let mut r = w[piv * g..(piv + 1) * g].to_vec();
        for _ in 0..2 {
            project_out(&mut r, &b[..k * g], &mut c[..k], g);
        }
        let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!(norm > 0.0, "the test groups have no round-off-only rests");
        r.iter_mut().for_each(|x| *x /= norm);
        b[k * g..(k + 1) * g].copy_from_slice(&r);
        for row in rest.chunks_exact_mut(g) {
            let c: f64 = row.iter().zip(&r).map(|(x, y)| x * y).sum();
            row.iter_mut().zip(&r).for_each(|(x, &y)| *x -= c * y);
        }
        for (j, &rj) in r.iter().enumerate() {
            for (o, &x) in out[k * n..(k + 1) * n].iter_mut().zip(&u[j * n..(j + 1) * n]) {
                *o += x * rj;
            }
        }
    }
    u.copy_from_slice(&out);
}

#[test]
fn canonical_block_is_the_row_by_row_rule_bit_for_bit() {
    let mut block = Block::default();
    for (g, seed) in (1..=10).zip(11..) {
        let (m, u) = group(37, g, seed);
        let sm: Vec<f64> = m.iter().map(|v| v.sqrt()).collect();
        let (mut got, mut want) = (u.clone(), u.clone());
        block.canonical(&mut got, &sm, g);
        row_block(&mut want, &sm, g);
        assert!(got.iter().zip(&want).all(|(x, y)| x.to_bits() == y.to_bits()), "g = {g}");
    }
    // ties: equal masses and entries equal by symmetry take the first DOF
    let sm = vec![1.0; 4];
    let h = 0.5f64;
    let mut u = vec![h, h, h, h, h, -h, h, -h];
    let mut want = u.clone();
    block.canonical(&mut u, &sm, 2);
    row_block(&mut want, &sm, 2);
    assert_eq!(u, want);
    assert!(u[0] > 0.0 && u[4].abs() < 1e-15, "{u:?}");
}

/// (alpha, masses, eigenvalues, shapes) of the Table 1 gear with p planets, planet 1's
/// mass (and inertias) scaled by `scale`.
fn solved(p: usize, scale: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    use crate::model::BodyField;
    let (layout, mut params) = crate::model::example_gear(p, 0.024);
    for f in [BodyField::Mass, BodyField::TiltInertia, BodyField::PolarInertia] {
        params[layout.body(Layout::planet_body(0), f)] *= scale;
    }
    let n = layout.n_dof();
    let mut m = vec![0.0; n];
    crate::model::mass_diagonal(&layout, &params, &mut m);
    let alpha = params[layout.planet_angles()].to_vec();
    let mut solver = crate::modal::factored::FactoredSolver::new(&layout);
    let (mut vals, mut vecs, mut bounds) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n]);
    solver.solve(&params, &mut vals, Some(&mut vecs), &mut bounds).unwrap();
    (alpha, m, vals, vecs)
}

type Out = (Vec<u64>, Vec<usize>, Vec<u64>);

fn run((alpha, m, vals, vecs): &(Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>)) -> Out {
    let mut q = vecs.clone();
    let c = canonical_modes(alpha, m, vals, &mut q, GROUP_RTOL).expect("of one type");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect();
    (bits(&q), c.multiplicity, bits(&c.purities.concat()))
}

#[test]
fn the_per_thread_basis_is_a_fresh_one_and_follows_the_gear() {
    let tuned = solved(4, 1.0);
    let heavy = solved(4, 1.3);
    let mut turned = tuned.clone();
    turned.0[1] += 1e-3;   // other planet angles, the same masses and shapes
    let cases = [tuned.clone(), heavy, turned, tuned];
    // each case computed alone on a fresh thread (nothing cached)
    let fresh: Vec<Out> = cases.iter().map(|c| {
        let c = c.clone();
        std::thread::spawn(move || run(&c)).join().unwrap()
    }).collect();
    // one after the other on one thread: every call after the first finds the basis
    // of the call before
    let reused: Vec<Out> = std::thread::spawn(move || cases.iter().map(run).collect()).join().unwrap();
    assert_eq!(reused, fresh);
    // and the cases differ: a stale basis would have shown
    assert_ne!(fresh[0].2, fresh[1].2);
    assert_ne!(fresh[0].2, fresh[2].2);
}

#[test]
fn groups_follow_the_tolerance() {
    assert_eq!(groups(&[0.0, 0.0, 1.0, 1.0 + 1e-10, 2.0], 1e-8), vec![(0, 2), (2, 4), (4, 5)]);
    assert_eq!(groups(&[], 1e-8), vec![]);
}

/// Where the time of one call goes, p = 12 tuned (structured solve): `cargo test
/// --release --lib canonical_timing -- --ignored --nocapture`.
#[test]
#[ignore]
fn canonical_timing() {
    for (p, mis) in [(4, false), (12, false), (12, true)] {
        let (layout, mut params) = crate::model::example_gear(p, 0.024);
        if mis {
            let rs = 1.15 * 0.016 * (1.0 / (std::f64::consts::PI / p as f64).sin() - 1.0);
            let (_, x) = crate::model::example_gear(p, rs);
            params = x;
            params[layout.sun_mesh(1, crate::model::MeshField::Stiffness)] *= 1.05;
        }
        let n = layout.n_dof();
        let mut m = vec![0.0; n];
        crate::model::mass_diagonal(&layout, &params, &mut m);
        let alpha = params[layout.planet_angles()].to_vec();
        let mut s = crate::modal::structured::StructuredSolver::new(&layout);
        let (vals, vecs) = if mis {
            let mut f = crate::modal::factored::FactoredSolver::new(&layout);
            let (mut vals, mut vecs, mut bounds) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n]);
            f.solve(&params, &mut vals, Some(&mut vecs), &mut bounds).unwrap();
            (vals, vecs)
        } else {
            let r = s.modes(&params, true).unwrap();
            (r.eigenvalues, r.shapes.unwrap())
        };
        let best = |f: &mut dyn FnMut()| {
            let mut t = f64::MAX;
            for _ in 0..200 {
                let t0 = std::time::Instant::now();
                for _ in 0..10 {
                    f();
                }
                t = t.min(t0.elapsed().as_secs_f64() / 10.0);
            }
            t * 1e6
        };
        let all = best(&mut || {
            let mut q = vecs.clone();
            canonical_modes(&alpha, &m, &vals, &mut q, 1e-6).unwrap();
        });
        let basis = PurityBasis::new(&alpha, &m);
        let mut scratch = Vec::new();
        let none = vec![None; n];
        let pur = best(&mut || {
            std::hint::black_box(basis.purities_of(&vecs, &m, &none, &mut scratch));
        });
        let sm: Vec<f64> = m.iter().map(|v| v.sqrt()).collect();
        let gr = groups(&vals, 1e-6);
        let mut block = Block::default();
        let gs = best(&mut || {
            let mut q = vecs.clone();
            for &(a, b) in &gr {
                block.canonical(&mut q[a * n..b * n], &sm, b - a);
            }
        });
        let newb = best(&mut || {
            std::hint::black_box(PurityBasis::new(&alpha, &m));
        });
        let known = if mis { 0.0 } else { best(&mut || {
            let mut q = vecs.clone();
            s.canonical(&params, &vals, &mut q, GROUP_RTOL).unwrap();
        }) };
        let sizes: Vec<usize> = gr.iter().map(|&(a, b)| b - a).collect();
        println!("groups {sizes:?}");
        let copy = best(&mut || {
            std::hint::black_box(vecs.clone());
        });
        let (mut v, mut t, mut q, mut bd) = (vec![0.0; n], vec![0u8; n], vec![0.0; n * n], vec![0.0; n]);
        let solve = if mis { 0.0 } else { best(&mut || {
            s.solve(&params, &mut v, &mut t, Some(&mut q), &mut bd).unwrap();
        }) };
        println!("p={p} mis={mis}: canonical_modes {all:.1} us, purities {pur:.1}, Gram-Schmidt {gs:.1}, PurityBasis::new {newb:.1}; structured: solve {solve:.1}, canonical on the factors {known:.1} (copy of the shapes {copy:.1})");
    }
}


#[test]
fn the_lanes_maximum_is_the_serial_fold() {
    // every length around the lanes (remainders 0..7), NaNs anywhere, ties and zeros
    let mut seed = 7u64;
    for n in 0..40 {
        for case in 0..4 {
            let e: Vec<f64> = (0..n)
                .map(|i| {
                    seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    let x = (seed >> 11) as f64 / (1u64 << 53) as f64;
                    match case {
                        1 if i % 7 == 3 => f64::NAN,
                        2 => (x * 4.0).floor(),
                        3 => 0.0,
                        _ => x * 1e3,
                    }
                })
                .collect();
            let want = e.iter().fold(0.0f64, |a, &x| a.max(x));
            assert_eq!(crate::linalg::eigen::amax_finite(&e).0.to_bits(), want.to_bits(), "n = {n}, case {case}");
        }
    }
}

#[test]
fn the_tt_partner_is_the_dof_by_dof_fit_bit_for_bit() {
    // the fit's sums run over the planets in planet order for each DOF, as written one
    // DOF at a time; equal and unequal spacing
    for alpha in [vec![0.0, 1.5, 3.1, 4.6], (0..12).map(|i| i as f64 * std::f64::consts::PI / 6.0 + 0.01).collect()] {
        let p = alpha.len();
        let n = DOFS * (FIRST_PLANET + p);
        let fit = TtFit::new(&alpha);
        let v: Vec<f64> = (0..n).map(|i| ((i * 7919) % 97) as f64 / 97.0 - 0.4).collect();
        let mut got = Vec::new();
        fit.partner(&v, &mut got);
        for d in 0..DOFS {
            let (mut a, mut b) = (0.0, 0.0);
            for i in 0..p {
                let x = v[Layout::dof(Layout::planet_body(i), d)];
                a += fit.pinv[0][i] * x;
                b += fit.pinv[1][i] * x;
            }
            for i in 0..p {
                let want = fit.cos[i] * b - fit.sin[i] * a;
                assert_eq!(got[Layout::dof(Layout::planet_body(i), d)].to_bits(), want.to_bits(), "p = {p}, planet {i}, DOF {d}");
            }
        }
        for &h in &CENTRAL {
            assert_eq!(got[Layout::dof(h, PHI)], v[Layout::dof(h, THETA)]);
            assert_eq!(got[Layout::dof(h, Y)], -v[Layout::dof(h, X)]);
        }
    }
}
