//! The spinning solve: the static limit, the rigid rotor (carrier held and carrier
//! turning), mass normalization, and the general path past divergence.

use super::*;
use crate::modal::factored::FactoredSolver;
use crate::model::{example_gear, MeshField, BearingField, SUN, RING};

fn ring_beta_held(l: &Layout) -> Held {
    let mut mask = vec![false; l.n_dof()];
    mask[Layout::dof(RING, crate::model::BETA)] = true;
    Held::from_mask(l, &mask).unwrap()
}

#[test]
fn zero_speed_is_the_static_solve() {
    let (l, x) = example_gear(4, 0.024);
    let held = ring_beta_held(&l);
    let nf = held.n_free();
    // the accurate static solve; the spinning one is a symmetric solve of the scaled
    // K - C: frequencies within 1e-12 of the largest
    let vals = FactoredSolver::with_held(&l, &held).modes(&x, false).unwrap().eigenvalues;
    let r = solve_spinning(&l, &x, &held, &vec![0.0; l.bodies()], 0.0, true).unwrap();
    assert_eq!(r.path, SpinPath::Hermitian);
    let wmax = vals[nf - 1].sqrt();
    for (w, lam) in r.frequencies.iter().zip(&vals) {
        let want = lam.sqrt();
        assert!((w - want).abs() <= 1e-12 * wmax, "{w} vs {want}");
    }
    assert!(r.growth.iter().all(|&g| g == 0.0));
    // mass-normalized: q^H M q = 1
    let mut m = vec![0.0; l.n_dof()];
    mass_diagonal(&l, &x, &mut m);
    let n = l.n_dof();
    for j in 0..nf {
        let e: f64 = (0..n).map(|i| m[i] * (r.shapes_re[j * n + i].powi(2) + r.shapes_im[j * n + i].powi(2))).sum();
        assert!((e - 1.0).abs() < 1e-12, "mode {j}: {e}");
    }
}

/// The sun alone (every other DOF held, meshes negligible): a rigid rotor on two
/// isotropic bearings symmetric about its mass centre, torsionally free.
/// The sun alone on its bearings (every other body held, the meshes removed: zero
/// stiffness, so its rotation is a structural rigid motion).
fn lone_sun() -> (Layout, Vec<f64>, Held) {
    let (l, mut x) = example_gear(3, 0.024);
    for i in 0..3 {
        for f in [MeshField::Stiffness, MeshField::TiltStiffness] {
            x[l.sun_mesh(i, f)] = 0.0;
            x[l.ring_mesh(i, f)] = 0.0;
        }
    }
    let mut mask = vec![true; l.n_dof()];
    Layout::body_dofs(SUN).for_each(|d| mask[d] = false);
    (l.clone(), x, Held::from_mask(&l, &mask).unwrap())
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

#[test]
fn rigid_rotor_whirl_and_the_turning_frame() {
    let (l, x, held) = lone_sun();
    let (jd, jp, m): (f64, f64, f64) = (5e-3, 10e-3, 0.3);
    let kr = 2.0 * x[l.bearing(SUN, 0, BearingField::Radial)];
    let kt = 2.0 * x[l.bearing(SUN, 0, BearingField::Tilt)] + kr * 0.02 * 0.02;
    let ka = 2.0 * x[l.bearing(SUN, 0, BearingField::Axial)];
    let spin: f64 = 2.0e4;
    // positive roots of J_d w^2 -/+ J_p Omega w - k_t = 0: forward, backward
    let fwd = (jp * spin + ((jp * spin).powi(2) + 4.0 * jd * kt).sqrt()) / (2.0 * jd);
    let bwd = (-jp * spin + ((jp * spin).powi(2) + 4.0 * jd * kt).sqrt()) / (2.0 * jd);
    let wr = (kr / m).sqrt();
    let wa = (ka / m).sqrt();
    for wc in [0.0, 700.0, -1500.0] {
        let mut speeds = vec![0.0; l.bodies()];
        speeds[SUN] = spin;
        speeds[crate::model::CARRIER] = wc;
        let r = solve_spinning(&l, &x, &held, &speeds, wc, true).unwrap();
        // seen from the carrier frame: forward whirl - Omega_c, backward + Omega_c
        let want = sorted(vec![0.0, wa, (fwd - wc).abs(), bwd + wc, (wr - wc).abs(), wr + wc]);
        for (got, w) in r.frequencies.iter().zip(&want) {
            assert!((got - w).abs() <= 1e-9 * w.max(1.0), "Omega_c {wc}: {got} vs {w} ({:?})", r.frequencies);
        }
        assert_eq!(r.frequencies[0], 0.0, "the free rotation stays an exact zero");
    }
}

#[test]
fn a_very_soft_mode_is_computed_not_zeroed() {
    // meshes of 1e-9 N/m instead of 0: the sun's rotation is a real mode at about
    // 1e-5 rad/s, 1e-10 of the largest frequency; at rest and with the sun spinning
    // (carrier at rest: C = 0) it is the factored solve's to high relative accuracy
    let (l, mut x, held) = lone_sun();
    for i in 0..3 {
        x[l.sun_mesh(i, MeshField::Stiffness)] = 1e-9;
    }
    let mut fs = FactoredSolver::with_held(&l, &held);
    let lam = fs.modes(&x, false).unwrap();
    assert_eq!(lam.n_zero, 0);
    let w0 = lam.eigenvalues[0].sqrt();
    for spin in [0.0, 2.0e4] {
        let mut speeds = vec![0.0; l.bodies()];
        speeds[SUN] = spin;
        let r = solve_spinning(&l, &x, &held, &speeds, 0.0, true).unwrap();
        assert_eq!(r.path, SpinPath::Hermitian);
        assert!(w0 > 0.0 && (r.frequencies[0] - w0).abs() <= 1e-6 * w0, "{} vs {w0}", r.frequencies[0]);
    }
}

#[test]
fn past_divergence_the_general_path_reports_growth() {
    let (l, x, held) = lone_sun();
    let kr = 2.0 * x[l.bearing(SUN, 0, BearingField::Radial)];
    // carrier frame turning faster than the radial natural frequency: K - C indefinite
    let wc = 1.5 * (kr / 0.3f64).sqrt();
    let mut speeds = vec![0.0; l.bodies()];
    speeds[crate::model::CARRIER] = wc;
    let r = solve_spinning(&l, &x, &held, &speeds, wc, true).unwrap();
    assert_eq!(r.path, SpinPath::General);
    // a rotor on isotropic bearings seen from a turning frame is still stable
    // (gyroscopic stabilization): no growth, translational frequencies wc -/+ w_r
    assert!(r.growth.iter().all(|&g| g == 0.0), "{:?}", r.growth);
    let w_r = (kr / 0.3f64).sqrt();
    for w in [wc - w_r, wc + w_r] {
        assert!(r.frequencies.iter().any(|f| (f - w).abs() < 1e-7 * w), "{w} in {:?}", r.frequencies);
    }
}

#[test]
fn anisotropic_support_diverges_between_its_critical_speeds() {
    // planet 1 alone (sun, ring, carrier, other planets held): stiff along the sun mesh's
    // line of action, soft across it (weak planet bearings, negligible ring mesh)
    let (l, mut x) = example_gear(3, 0.024);
    for i in 0..3 {
        for f in [MeshField::Stiffness, MeshField::TiltStiffness] {
            x[l.ring_mesh(i, f)] = 1e-9;
        }
    }
    let planet = Layout::planet_body(0);
    for b in 0..2 {
        x[l.bearing(planet, b, BearingField::Radial)] = 1e5;
    }
    let mut mask = vec![true; l.n_dof()];
    Layout::body_dofs(planet).for_each(|d| mask[d] = false);
    let held = Held::from_mask(&l, &mask).unwrap();
    let wc = 3000.0;
    let mut speeds = vec![0.0; l.bodies()];
    speeds[crate::model::CARRIER] = wc;
    let r = solve_spinning(&l, &x, &held, &speeds, wc, true).unwrap();
    assert_eq!(r.path, SpinPath::General);
    assert!(r.growth.iter().any(|&g| g > 0.0), "{:?}", r.growth);
    let slow = solve_spinning(&l, &x, &held, &speeds.iter().map(|s| s * 0.1).collect::<Vec<_>>(), wc * 0.1, false).unwrap();
    assert_eq!(slow.path, SpinPath::Hermitian);
}


#[test]
fn speeds_far_below_round_off_are_the_static_solve() {
    // frame terms whose squares underflow leave the solve converging to the static modes
    let (l, x) = example_gear(4, 0.024);
    let held = ring_beta_held(&l);
    let rest = solve_spinning(&l, &x, &held, &vec![0.0; l.bodies()], 0.0, false).unwrap();
    for wc in [1e-140, 1e-160, 1e-200, 1e-300] {
        let mut speeds = vec![3.0 * wc; l.bodies()];
        speeds[crate::model::CARRIER] = wc;
        let r = solve_spinning(&l, &x, &held, &speeds, wc, true).unwrap();
        let top = rest.frequencies[rest.frequencies.len() - 1];
        for (a, b) in r.frequencies.iter().zip(&rest.frequencies) {
            assert!((a - b).abs() <= 1e-12 * top, "{wc}: {a} vs {b}");
        }
    }
}

/// The static solve is kept per thread for the last gear: a solve after another gear's
/// is the same computation as on a fresh thread (bit for bit), and a changed parameter
/// is never served the old static solve.
#[test]
fn the_kept_static_solve_is_that_of_the_same_gear() {
    let (l, x) = example_gear(4, 0.024);
    let held = ring_beta_held(&l);
    let mut speeds = vec![0.0; l.bodies()];
    speeds[crate::model::CARRIER] = 300.0;
    let mut y = x.clone();
    y[l.sun_mesh(1, MeshField::Stiffness)] *= 1.05;
    let fresh = |x: Vec<f64>| {
        let (l, held, speeds) = (l.clone(), held.clone(), speeds.clone());
        std::thread::spawn(move || solve_spinning(&l, &x, &held, &speeds, 300.0, true).unwrap()).join().unwrap()
    };
    let (want_x, want_y) = (fresh(x.clone()), fresh(y.clone()));
    for (g, want) in [(&x, &want_x), (&y, &want_y), (&y, &want_y), (&x, &want_x)] {
        let r = solve_spinning(&l, g, &held, &speeds, 300.0, true).unwrap();
        assert_eq!(r.frequencies, want.frequencies);
        assert_eq!(r.shapes_re, want.shapes_re);
        assert_eq!(r.shapes_im, want.shapes_im);
    }
    assert_ne!(want_x.frequencies, want_y.frequencies);
}

/// A real matrix `S D S^T` (S orthogonal from a fixed QR) with the rotation block
/// `[[0, w], [-w, 0]]` (eigenvalues -/+ i w) repeated `copies` times beside distinct ones,
/// and, if `jordan`, the repeated pair made defective (a coupling between two copies).
fn repeated_pair(copies: usize, jordan: bool) -> (Mat<f64>, C64) {
    let n = 2 * copies + 4;
    let mut d = Mat::<f64>::zeros(n, n);
    for c in 0..copies {
        d[(2 * c, 2 * c + 1)] = 3.0;
        d[(2 * c + 1, 2 * c)] = -3.0;
    }
    if jordan {
        d[(0, 2)] = 1.0;
        d[(1, 3)] = 1.0;
    }
    for (k, w) in [5.0, 7.5].iter().enumerate() {
        let i = 2 * copies + 2 * k;
        d[(i, i + 1)] = *w;
        d[(i + 1, i)] = -*w;
        d[(i, i)] = -0.1 * (k as f64 + 1.0);
        d[(i + 1, i + 1)] = -0.1 * (k as f64 + 1.0);
    }
    let g = Mat::<f64>::from_fn(n, n, |i, j| ((i * 7 + j * 13) % 11) as f64 / 11.0 - 0.5 + if i == j { 1.0 } else { 0.0 });
    let q = g.qr().compute_Q();
    (&q * &d * q.transpose(), C64::new(0.0, 3.0))
}

#[test]
fn inverse_iteration_spans_a_semisimple_multiple_eigenvalue() {
    let (a, l) = repeated_pair(3, false);
    let n = a.nrows();
    let anorm = a.norm_l2();
    let tol = RESIDUAL_FACTOR * n as f64 * f64::EPSILON * anorm;
    let basis = inverse_iteration(&a, l, anorm, 3, tol).expect("three eigenvectors of i w");
    assert_eq!(basis.len(), 3);
    let z: Vec<Option<&[C64]>> = basis.iter().map(|c| Some(c.as_slice())).collect();
    for r in residuals(&a, &[l; 3], &z) {
        assert!(r <= tol, "residual {r} above {tol}");
    }
    for i in 0..3 {
        for j in 0..3 {
            let h = basis[i].iter().zip(&basis[j]).fold(C64::new(0.0, 0.0), |acc, (x, y)| acc + x.conj() * *y);
            let want = if i == j { 1.0 } else { 0.0 };
            assert!((h - C64::new(want, 0.0)).norm() < 1e-13, "<{i}, {j}> = {h:?}");
        }
    }
}

#[test]
fn inverse_iteration_declines_a_defective_eigenvalue() {
    // i w of algebraic multiplicity 3 and only two eigenvectors: three cannot all solve
    let (a, l) = repeated_pair(3, true);
    let n = a.nrows();
    let anorm = a.norm_l2();
    let tol = RESIDUAL_FACTOR * n as f64 * f64::EPSILON * anorm;
    assert!(inverse_iteration(&a, l, anorm, 3, tol).is_none());
}
